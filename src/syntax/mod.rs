//! TORPL syntax: lexer, parser, AST and formatter. Knows nothing of cells or simulation.
