//! The `torpl` command line: argument parsing with clap and one module per
//! subcommand. Exit codes (TORPL.md section 3): 0 success, 1 the program has
//! errors, 2 bad usage or unreadable or invalid files.

pub mod check;
mod fmt;
pub mod input;

use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "torpl",
    version,
    about = "A toolchain for TORPL, the task-oriented robot programming language"
)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// How diagnostics and reports are printed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Default)]
pub enum Format {
    /// For people: ariadne reports on standard error.
    #[default]
    Human,
    /// One JSON object on standard output.
    Json,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Parse and check programs: syntax, names, arity and index bounds against the cell.
    Check {
        /// The programs to check.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// The cell file; by default the program's `CELL` line, relative to the program.
        #[arg(long)]
        cell: Option<PathBuf>,
        #[arg(long, value_enum, default_value_t)]
        format: Format,
    },
    /// Rewrite programs in the canonical layout, keeping every comment.
    Fmt {
        /// The programs to format, in place.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Change nothing; exit 1 if a file is not formatted.
        #[arg(long)]
        check: bool,
    },
}

/// The exit codes of TORPL.md section 3.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Outcome {
    Ok = 0,
    ProgramErrors = 1,
    BadInput = 2,
}

impl From<Outcome> for ExitCode {
    fn from(o: Outcome) -> ExitCode {
        ExitCode::from(o as u8)
    }
}

/// Runs the command line.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let outcome = match cli.command {
        Command::Check {
            files,
            cell,
            format,
        } => check::run(&files, cell.as_deref(), format),
        Command::Fmt { files, check } => fmt::run(&files, check),
    };
    outcome.into()
}
