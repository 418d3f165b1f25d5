//! What a command does before it prints: the pipeline shared by the command
//! line (`cli`) and the language server (`lsp`), which both sit on this layer
//! and never on each other (as rust-analyzer keeps its `ide` crate below both
//! its CLI and its server). It reads the files a command names, loads their
//! cells, and runs the checks; it prints nothing.

pub mod cache;
pub mod check;
pub mod input;

/// The exit codes of TORPL.md section 3.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Outcome {
    Ok = 0,
    ProgramErrors = 1,
    BadInput = 2,
}

impl From<Outcome> for std::process::ExitCode {
    fn from(o: Outcome) -> std::process::ExitCode {
        std::process::ExitCode::from(o as u8)
    }
}
