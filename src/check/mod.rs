//! Semantic checks of a parsed program: name resolution against the cell,
//! arity, index bounds ([`names`]); the expansion of PICK-AND-PLACE ([`expand`]);
//! warnings that need no exploration ([`lints`]); the effector's state over
//! every control path ([`effector`]). Verification against the
//! line's model is [`crate::verify`].

pub mod effector;
pub mod expand;
pub mod lints;
pub mod names;

use crate::diag::{Diagnostic, FileId};
use crate::syntax::Program;

/// What the name checks need of a cell: its names, devices in line order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LineNames {
    /// `M[0]` (feeder) .. `M[F]` (output).
    pub devices: Vec<String>,
    /// Extra named positions such as `parking`.
    pub positions: Vec<String>,
    pub parts: Vec<String>,
}

/// Every check that needs no simulation; `names` comes from the program's cell.
pub fn check(file: FileId, program: &Program, names: Option<&LineNames>) -> Vec<Diagnostic> {
    names::check_names(file, program, names)
}

impl From<&crate::cell::Cell> for LineNames {
    fn from(cell: &crate::cell::Cell) -> LineNames {
        LineNames {
            devices: cell.devices.iter().map(|d| d.name.clone()).collect(),
            positions: cell.positions.iter().map(|p| p.name.clone()).collect(),
            parts: cell.parts.iter().map(|p| p.name.clone()).collect(),
        }
    }
}
