//! Semantic checks of a parsed program: name resolution against the cell, arity, index bounds.
