//! The `torpl` command line: argument parsing with clap and one module per
//! subcommand. Exit codes (TORPL.md section 3): 0 success, 1 the program has
//! errors, 2 bad usage or unreadable or invalid files.

pub mod check;
mod fmt;
mod lsp;
pub mod plan;
pub mod run;
pub mod synth;

use crate::cell::Criterion;
use crate::line;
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
    /// Run a program against the simulated line and print the timing report.
    Run {
        /// The program to run.
        file: PathBuf,
        /// The cell file; by default the program's `CELL` line, relative to the program.
        #[arg(long)]
        cell: Option<PathBuf>,
        /// End the run when this many details have reached the output [default: 1000].
        #[arg(long, value_name = "N", conflicts_with = "horizon")]
        details: Option<u64>,
        /// End the run at this simulated time, in seconds.
        #[arg(long, value_name = "S", value_parser = parse_horizon)]
        horizon: Option<f64>,
        /// What MOVEs without MINIMIZE optimise; by default the cell's `motion.criterion`.
        #[arg(long, value_enum)]
        criterion: Option<CriterionArg>,
        #[arg(long, value_enum, default_value_t)]
        format: Format,
        /// Write every event of the run to this CSV file (time, model, event, state).
        #[arg(long, value_name = "F.csv")]
        trace: Option<PathBuf>,
        /// Plan every move afresh: neither read nor write the plan cache
        /// (`TORPL_CACHE_DIR`, else `$XDG_CACHE_HOME/torpl`, else `~/.cache/torpl`).
        #[arg(long)]
        no_cache: bool,
    },
    /// Emit a complete, commented program for the cell's line: the paper's scan loop,
    /// the generator's nearest policy, or the optimal 1-unit cyclic schedule.
    Synth {
        /// The cell file.
        cell: PathBuf,
        #[arg(long, value_enum, default_value_t = PolicyArg::Nearest)]
        policy: PolicyArg,
        /// Write the program to this file instead of standard output.
        #[arg(short = 'o', long = "output", value_name = "F.torpl")]
        output: Option<PathBuf>,
        /// Plan every move afresh: neither read nor write the plan cache
        /// (`TORPL_CACHE_DIR`, else `$XDG_CACHE_HOME/torpl`, else `~/.cache/torpl`).
        #[arg(long)]
        no_cache: bool,
    },
    /// Plan one move: the collision-free path of the effector from one position to another (A*).
    Plan {
        /// The cell file.
        cell: PathBuf,
        /// The position the move starts at (a device or an extra position).
        #[arg(long, value_name = "P")]
        from: String,
        /// The position the move goes to.
        #[arg(long, value_name = "Q")]
        to: String,
        /// The robot holds a part (the largest of the cell's parts) during the move.
        #[arg(long)]
        holding: bool,
        /// What the move optimises; by default the cell's `motion.criterion`
        /// (the path is the shortest either way; the trajectory will differ).
        #[arg(long, value_enum)]
        criterion: Option<CriterionArg>,
        #[arg(long, value_enum, default_value_t)]
        format: Format,
        /// Plan every move afresh: neither read nor write the plan cache
        /// (`TORPL_CACHE_DIR`, else `$XDG_CACHE_HOME/torpl`, else `~/.cache/torpl`).
        #[arg(long)]
        no_cache: bool,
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
    /// Run the language server on standard input and output, for editors.
    Lsp,
}

/// `--criterion`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CriterionArg {
    /// The shortest move.
    Time,
    /// The least effort (squared torques over their limits).
    Energy,
}

/// `torpl synth --policy`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PolicyArg {
    /// The paper's loop: the devices in index order.
    Scan,
    /// The generator's policy: the nearest eligible device first.
    Nearest,
    /// The best 1-unit cyclic schedule, as a straight-line program.
    Optimal,
}

impl CriterionArg {
    fn criterion(self) -> Criterion {
        match self {
            CriterionArg::Time => Criterion::Time,
            CriterionArg::Energy => Criterion::Energy,
        }
    }
}

fn parse_horizon(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a number of seconds >= 0")),
    }
}

pub use crate::driver::Outcome;

/// The plan cache's directory, unless `--no-cache`.
fn cache_dir(no_cache: bool) -> Option<PathBuf> {
    if no_cache {
        None
    } else {
        crate::driver::cache::cache_dir()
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
        Command::Run {
            file,
            cell,
            details,
            horizon,
            criterion,
            format,
            trace,
            no_cache,
        } => {
            let stop = match horizon {
                Some(h) => line::Stop::Horizon(h),
                None => line::Stop::Parts(details.unwrap_or(1000)),
            };
            let args = run::RunArgs {
                file,
                cell,
                stop,
                criterion: criterion.map(CriterionArg::criterion),
                trace,
                cache: cache_dir(no_cache),
            };
            run::run(&args, format)
        }
        Command::Synth {
            cell,
            policy,
            output,
            no_cache,
        } => synth::run(&synth::SynthArgs {
            cell,
            policy: match policy {
                PolicyArg::Scan => crate::synth::Policy::Scan,
                PolicyArg::Nearest => crate::synth::Policy::Nearest,
                PolicyArg::Optimal => crate::synth::Policy::Optimal,
            },
            output,
            cache: cache_dir(no_cache),
        }),
        Command::Plan {
            cell,
            from,
            to,
            holding,
            criterion,
            format,
            no_cache,
        } => plan::run(
            &plan::PlanArgs {
                cell: &cell,
                from: &from,
                to: &to,
                holding,
                criterion: criterion.map(CriterionArg::criterion),
                cache: cache_dir(no_cache),
            },
            format,
        ),
        Command::Fmt { files, check } => fmt::run(&files, check),
        Command::Lsp => lsp::run(),
    };
    outcome.into()
}
