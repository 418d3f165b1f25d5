//! The `torpl` command line: argument parsing with clap and one module per
//! subcommand. Exit codes (TORPL.md section 3): 0 success, 1 the program has
//! errors, 2 bad usage or unreadable or invalid files.

pub mod check;
pub mod explore;
mod fmt;
mod lsp;
pub mod plan;
mod progress;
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
    /// For people: the report on standard output, diagnostics on standard error.
    #[default]
    Human,
    /// One JSON object on standard output, diagnostics included.
    Json,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Check programs and prove them safe: syntax, names, arity and index
    /// bounds, then verification against the cell's line for every timing
    /// (no reachable Failure, wrong effector state, deadlock or timeout).
    Check {
        /// The programs to check.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// The cell file; by default the program's `CELL` line, relative to the program.
        #[arg(long)]
        cell: Option<PathBuf>,
        #[arg(long, value_enum, default_value_t)]
        format: Format,
        /// Verification explores at most this many states (W0010 past it).
        #[arg(long, value_name = "N", default_value_t = 2_000_000, value_parser = clap::value_parser!(u64).range(1..))]
        max_states: u64,
        /// A safety net on verification's wall time, in seconds (W0011 past it).
        #[arg(long, value_name = "S", default_value_t = 60.0, value_parser = parse_seconds)]
        max_seconds: f64,
        /// Exit 0 even when verification stopped at its budget (W0010, W0011)
        /// and the program is not proved safe.
        #[arg(long)]
        allow_unproved: bool,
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
        /// Write a self-contained HTML page of the run's figures (Gantt chart, flow times,
        /// utilisation) to this file.
        #[arg(long, value_name = "F.html")]
        report: Option<PathBuf>,
        /// The Gantt chart's window, in seconds [default: two cycles of the run's second half].
        #[arg(long, value_name = "T0..T1", value_parser = parse_window, requires = "report")]
        window: Option<(f64, f64)>,
        /// Leave the per-part list `parts` out of the JSON report (for long runs).
        #[arg(long)]
        no_parts: bool,
        /// Plan every move afresh: neither read nor write the plan cache
        /// (`TORPL_CACHE_DIR`, else `$XDG_CACHE_HOME/torpl`, else `~/.cache/torpl`).
        #[arg(long)]
        no_cache: bool,
        /// Run R independent replications in parallel and report each statistic's mean
        /// with its 95% confidence interval.
        #[arg(long, value_name = "R", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=100_000), conflicts_with_all = ["trace", "window"])]
        replications: u64,
        /// The seed of the variable times [default: 1992].
        #[arg(long, value_name = "S")]
        seed: Option<u64>,
        /// The steady state starts after this many deliveries [default: half the details].
        #[arg(long, value_name = "W")]
        warmup_parts: Option<u64>,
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
        /// Start in this joint configuration, one angle in degrees per joint
        /// (`-90,30,-60`), instead of the parking rule's: on the joint grid,
        /// within the limits, free of collisions.
        #[arg(long, value_name = "Q1,Q2,..", allow_hyphen_values = true)]
        from_config: Option<String>,
        /// End in this joint configuration (degrees, as `--from-config`)
        /// instead of the first one within the goal tolerance of `--to`
        /// that the search reaches.
        #[arg(long, value_name = "Q1,Q2,..", allow_hyphen_values = true)]
        to_config: Option<String>,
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
        /// Also report the planning's wall times (`plan_ms`, "planned in N
        /// ms"), which vary from run to run; without it the output is the
        /// same on every run.
        #[arg(long)]
        timings: bool,
        /// Write a self-contained HTML page of the move's figures (the top view with its
        /// path, the phase plane, q(t) and the torques) to this file.
        #[arg(long, value_name = "F.html")]
        report: Option<PathBuf>,
    },
    /// Run every variant of an experiment (layouts, parameters, motion criteria,
    /// programs) and rank them: the table, the best variant, the Pareto front
    /// of cycle time against energy, and each factor's effect.
    Explore(explore::ExploreArgs),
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

fn parse_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a number of seconds > 0")),
    }
}

fn parse_window(s: &str) -> Result<(f64, f64), String> {
    let bad = || format!("`{s}` is not a window `T0..T1` of seconds with 0 <= T0 < T1");
    let (a, b) = s.split_once("..").ok_or_else(bad)?;
    match (a.trim().parse::<f64>(), b.trim().parse::<f64>()) {
        (Ok(t0), Ok(t1)) if t0.is_finite() && t1.is_finite() && 0.0 <= t0 && t0 < t1 => {
            Ok((t0, t1))
        }
        _ => Err(bad()),
    }
}

fn parse_horizon(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a number of seconds >= 0")),
    }
}

pub use crate::driver::Outcome;

/// Writes `text` to standard output. A closed pipe (`torpl run | head`)
/// ends the output quietly: what the reader did not take, it did not want.
pub(crate) fn out(text: &str) {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    match stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
    {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            err(&format!("torpl: cannot write to standard output: {e}\n"));
        }
        _ => {}
    }
}

/// Writes `text` to standard error; a closed standard error is no error.
pub(crate) fn err(text: &str) {
    use std::io::Write;
    let _ = std::io::stderr().lock().write_all(text.as_bytes());
}

/// E0007: an output file that cannot be written (exit code 2).
pub(crate) fn unwritable(
    files: &mut crate::diag::Files,
    path: &std::path::Path,
    e: &std::io::Error,
) -> crate::diag::Diagnostic {
    let shown = path.display().to_string();
    let file = files.add(shown.clone(), "");
    crate::diag::Diagnostic::new(
        crate::diag::Code::E0007,
        file,
        crate::diag::Span::new(0, 0),
        format!("cannot write `{shown}`: {e}"),
    )
}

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
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return usage_error(&e).into(),
    };
    let outcome = match cli.command {
        Command::Check {
            files,
            cell,
            format,
            max_states,
            max_seconds,
            allow_unproved,
        } => {
            let options = crate::driver::check::CheckOptions {
                budget: crate::verify::Budget {
                    states: usize::try_from(max_states).unwrap_or(usize::MAX),
                    time: std::time::Duration::try_from_secs_f64(max_seconds)
                        .unwrap_or(std::time::Duration::MAX),
                    cancel: None,
                },
                allow_unproved,
            };
            check::run(&files, cell.as_deref(), format, &options)
        }
        Command::Run {
            file,
            cell,
            details,
            horizon,
            criterion,
            format,
            trace,
            report,
            window,
            no_parts,
            no_cache,
            replications,
            seed,
            warmup_parts,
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
                report,
                window,
                no_parts,
                cache: cache_dir(no_cache),
                replications,
                seed,
                warmup_parts,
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
            from_config,
            to_config,
            criterion,
            format,
            no_cache,
            timings,
            report,
        } => plan::run(
            &plan::PlanArgs {
                cell: &cell,
                from: &from,
                to: &to,
                holding,
                from_config: from_config.as_deref(),
                to_config: to_config.as_deref(),
                criterion: criterion.map(CriterionArg::criterion),
                cache: cache_dir(no_cache),
                timings,
                report: report.as_deref(),
            },
            format,
        ),
        Command::Explore(args) => explore::run(args, crate::driver::cache::cache_dir()),
        Command::Fmt { files, check } => fmt::run(&files, check),
        Command::Lsp => lsp::run(),
    };
    outcome.into()
}

/// A command line clap rejects: clap's own report (help and version are no
/// errors), or with `--format json` the JSON form of TORPL.md section 4, a
/// diagnostic E0008 in the pseudo-file `command line`. Exit code 2.
fn usage_error(e: &clap::Error) -> Outcome {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        let _ = e.print();
        return if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
            Outcome::BadInput
        } else {
            Outcome::Ok
        };
    }
    let args: Vec<String> = std::env::args().skip(1).collect();
    let json = args
        .windows(2)
        .any(|w| w[0] == "--format" && w[1] == "json")
        || args.iter().any(|a| a == "--format=json");
    if !json {
        let _ = e.print();
        return Outcome::BadInput;
    }
    let line = args.join(" ");
    let mut files = crate::diag::Files::new();
    let file = files.add("command line", line.as_str());
    let rendered = e.render().to_string();
    let message = rendered
        .lines()
        .next()
        .unwrap_or("bad usage")
        .trim_start_matches("error: ")
        .to_string();
    let mut d = crate::diag::Diagnostic::new(
        crate::diag::Code::E0008,
        file,
        crate::diag::Span::new(0, line.len()),
        message,
    );
    for extra in rendered
        .lines()
        .skip(1)
        .map(str::trim)
        .filter(|l| !l.is_empty())
    {
        d = d.note(extra.to_string());
    }
    check::print_diagnostics(&files, &[d], Format::Json);
    Outcome::BadInput
}
