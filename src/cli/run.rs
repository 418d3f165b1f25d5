//! `torpl run FILE [--cell C] [--details N | --horizon S] [--criterion time|energy]
//! [--format human|json] [--trace F.csv] [--report F.html [--window T0..T1]] [--no-parts]`:
//! the program against the simulated line, and the timing report (TORPL.md
//! sections 3 and 5), with the HTML page of its figures
//! ([`crate::report::html`]; with `--replications R`, the page of the
//! replications' statistics). Move times come from the cell's overrides,
//! else from planned paths ([`PlannedMoves`]).

use super::check::print_diagnostics;
use super::{Format, Outcome, unwritable};
use crate::cell::Criterion;
use crate::check::{self, LineNames};
use crate::diag::{Code, Diagnostic, Files, Span, render};
use crate::driver::input::{Cells, cell_path, load_program};
use crate::interp::{self, Ending};
use crate::line::Stop;
use crate::plan::planned::PlannedMoves;
use crate::report::html::MoveSection;
use crate::report::html::motion::MoveFigures;
use crate::report::html::topview::TopView;
use crate::report::parts::PartLog;
use crate::report::replications::Replicated;
use crate::report::timeline::{Recorder, Window};
use crate::report::trace::Trace;
use crate::report::{RunEnd, RunReport};
use std::path::{Path, PathBuf};

/// What `torpl run` was asked.
#[derive(Clone, Debug)]
pub struct RunArgs {
    pub file: PathBuf,
    pub cell: Option<PathBuf>,
    pub stop: Stop,
    /// `--criterion`, else the cell's.
    pub criterion: Option<Criterion>,
    pub trace: Option<PathBuf>,
    /// `--report F.html`: the page of the run's figures (with replications,
    /// of their statistics).
    pub report: Option<PathBuf>,
    /// `--window T0..T1`: the Gantt chart's window; by default two cycles of
    /// the run's second half.
    pub window: Option<(f64, f64)>,
    /// `--no-parts`: leave the report's per-part list out.
    pub no_parts: bool,
    /// The plan cache's directory; none: every move is planned afresh.
    pub cache: Option<PathBuf>,
    /// `--replications R` (1: one run, reported as without the option).
    pub replications: u64,
    /// `--seed S`, else [`DEFAULT_SEED`].
    pub seed: Option<u64>,
    /// `--warmup-parts W`: the cycle-time window starts after delivery W.
    pub warmup_parts: Option<u64>,
}

impl RunArgs {
    /// `torpl run FILE` with every option at its default but `--no-parts`
    /// (the per-part list is for people reading JSON, and long).
    pub fn new(file: impl Into<PathBuf>) -> RunArgs {
        RunArgs {
            file: file.into(),
            cell: None,
            stop: Stop::Parts(1000),
            criterion: None,
            trace: None,
            report: None,
            window: None,
            no_parts: true,
            cache: None,
            replications: 1,
            seed: None,
            warmup_parts: None,
        }
    }
}

pub use crate::line::sample::DEFAULT_SEED;

/// What `torpl run` did, without printing.
pub struct RunResult {
    pub files: Files,
    pub diagnostics: Vec<Diagnostic>,
    pub report: Option<RunReport>,
    pub outcome: Outcome,
    /// Searches and motions planned (not answered by the plan cache).
    pub plans_made: u64,
    /// With `--replications R` for R > 1: the statistics over them (and no
    /// `report`).
    pub replicated: Option<Replicated>,
    /// The seed the variable times were drawn with, when the cell has some.
    pub seed: Option<u64>,
}

pub fn run(args: &RunArgs, format: Format) -> Outcome {
    let r = execute(args);
    match format {
        Format::Json => super::out(&format!("{}\n", json(&r))),
        Format::Human => {
            print_diagnostics(&r.files, &r.diagnostics, Format::Human);
            if let Some(report) = &r.report {
                super::out(&report.human());
                if let Some(seed) = r.seed {
                    super::out(&format!("variable times drawn with seed {seed}\n"));
                }
            }
            if let Some(rep) = &r.replicated {
                super::out(&rep.human());
            }
        }
    }
    r.outcome
}

/// The JSON object of TORPL.md section 5, with the run's `diagnostics` (in
/// the form of section 4) as its last key; only the diagnostics when the
/// program did not run.
pub fn json(r: &RunResult) -> String {
    #[derive(serde::Serialize)]
    struct Out<'a> {
        #[serde(flatten)]
        report: Option<&'a RunReport>,
        #[serde(flatten)]
        replicated: Option<&'a Replicated>,
        #[serde(skip_serializing_if = "Option::is_none")]
        seed: Option<u64>,
        diagnostics: serde_json::Value,
    }
    let mut all = render::json_value(&r.files, &r.diagnostics);
    let out = Out {
        report: r.report.as_ref(),
        replicated: r.replicated.as_ref(),
        seed: r.seed.filter(|_| r.replicated.is_none()),
        diagnostics: all["diagnostics"].take(),
    };
    // Plain data (numbers, strings, lists) always serialises.
    serde_json::to_string(&out).unwrap_or_default()
}

/// Reads, checks and runs the program.
pub fn execute(args: &RunArgs) -> RunResult {
    let mut files = Files::new();
    let mut diagnostics = Vec::new();
    let done = |files, diagnostics, outcome| RunResult {
        files,
        diagnostics,
        report: None,
        outcome,
        plans_made: 0,
        replicated: None,
        seed: None,
    };
    let loaded = match load_program(&mut files, &args.file) {
        Ok(l) => l,
        Err(d) => return done(files, vec![*d], Outcome::BadInput),
    };
    diagnostics.extend(loaded.parse.diagnostics.iter().cloned());
    let Some(path) = cell_path(&args.file, &loaded.parse, args.cell.as_deref()) else {
        diagnostics.push(
            Diagnostic::new(
                Code::E0811,
                loaded.file,
                Span::new(0, 0),
                format!("`{}` names no cell", args.file.display()),
            )
            .help("give the cell with `--cell C`, or add a line `CELL \"file.cell.toml\"`"),
        );
        return done(files, diagnostics, Outcome::BadInput);
    };
    let mut cells = Cells::default();
    let Some(cell) = cells.get(&mut files, &path, &mut diagnostics).cloned() else {
        return done(files, diagnostics, Outcome::BadInput);
    };
    let names = LineNames::from(&cell);
    diagnostics.extend(check::check(
        loaded.file,
        &loaded.parse.program,
        Some(&names),
    ));
    diagnostics.sort_by_key(|d| (d.loc.span.start, d.loc.span.end));
    if diagnostics.iter().any(|d| d.code.unreadable_input()) {
        return done(files, diagnostics, Outcome::BadInput);
    }
    if diagnostics.iter().any(Diagnostic::is_error) {
        return done(files, diagnostics, Outcome::ProgramErrors);
    }
    let criterion = args.criterion.unwrap_or(cell.motion.criterion);
    let cell_file = cells.file(&path).unwrap_or_default();
    // Moves are planned as the interpreter first meets them (and cached): a
    // run whose every move is overridden searches nothing.
    let cache = crate::driver::cache::open(args.cache.as_deref());
    let moves = PlannedMoves::with_cache(&cell, cell_file, cache.clone());
    let varies = cell.varies();
    let seed = args.seed.unwrap_or(DEFAULT_SEED);
    let mut spec = match interp::variable_line_spec(&cell, seed, 0) {
        Ok(s) => s,
        Err(e) => {
            diagnostics.push(unsimulable(loaded.file, &e));
            return done(files, diagnostics, Outcome::BadInput);
        }
    };
    spec.warmup_parts = args.warmup_parts;
    if args.replications > 1 {
        let program_name = program_name_of(&args.file, &loaded.parse.program);
        let r = replicate(
            &Experiment {
                file: loaded.file,
                program: &loaded.parse.program,
                cell: &cell,
                cell_file,
                cache: cache.clone(),
                criterion,
                stop: args.stop,
                seed,
                warmup_parts: args.warmup_parts,
            },
            args.replications,
        );
        return match r {
            Ok(reports) => {
                let names: Vec<String> = cell.devices.iter().map(|d| d.name.clone()).collect();
                let warmup = args.warmup_parts.or(match args.stop {
                    Stop::Parts(p) => Some((p / 2).max(1)),
                    Stop::Horizon(_) => None,
                });
                let rep = Replicated::of(
                    program_name,
                    cell.name.clone(),
                    seed,
                    warmup,
                    &names,
                    &reports,
                );
                if let Some(page_path) = &args.report {
                    let cycles: Vec<Option<f64>> = reports.iter().map(|r| r.cycle_time).collect();
                    let page = crate::report::html::replications_page(&rep, &cycles);
                    if let Err(e) = std::fs::write(page_path, page) {
                        diagnostics.push(unwritable(&mut files, page_path, &e));
                        return done(files, diagnostics, Outcome::BadInput);
                    }
                }
                diagnostics.extend(crate::driver::cache::warnings(&mut files, cache.as_deref()));
                RunResult {
                    files,
                    diagnostics,
                    report: None,
                    outcome: Outcome::Ok,
                    plans_made: 0,
                    replicated: Some(rep),
                    seed: Some(seed),
                }
            }
            Err(d) => {
                diagnostics.push(*d);
                done(files, diagnostics, Outcome::ProgramErrors)
            }
        };
    }
    let interp = match interp::interpreter_on(
        loaded.file,
        &loaded.parse.program,
        &cell,
        &spec,
        &moves,
        criterion,
    ) {
        Ok(i) => i,
        Err(d) => {
            diagnostics.push(*d);
            return done(files, diagnostics, Outcome::ProgramErrors);
        }
    };
    let positions: Vec<String> = cell.position_names().map(str::to_string).collect();
    let parts: Vec<String> = cell.parts.iter().map(|p| p.name.clone()).collect();
    let program_name = program_name_of(&args.file, &loaded.parse.program);
    let trace = match &args.trace {
        None => None,
        Some(trace_path) => match std::fs::File::create(trace_path) {
            Ok(f) => Some(Trace::new(
                std::io::BufWriter::new(f),
                positions.clone(),
                parts,
                cell.devices.len(),
            )),
            Err(e) => {
                diagnostics.push(unwritable(&mut files, trace_path, &e));
                return done(files, diagnostics, Outcome::BadInput);
            }
        },
    };
    let recorder = args.report.as_ref().map(|_| {
        let window = match args.window {
            Some((t0, t1)) => Window::Times(t0, t1),
            None => Window::Steady,
        };
        Recorder::new(spec.kinds().collect(), positions.clone(), args.stop, window)
    });
    let progress = super::progress::RunProgress::new(cell.devices.len(), args.stop);
    let log = (!args.no_parts).then(PartLog::default);
    let observer = ((trace, recorder), (log, progress));
    let outcome = match interp::run(interp, &spec, args.stop, observer) {
        Ok(o) => {
            let ((trace, recorder), (log, progress)) = o.observer;
            if let Some(p) = progress {
                p.finish();
            }
            if let (Some(trace), Some(trace_path)) = (trace, &args.trace)
                && let Err(e) = trace.finish()
            {
                diagnostics.push(unwritable(&mut files, trace_path, &e));
                return done(files, diagnostics, Outcome::BadInput);
            }
            Ok((o.report, o.ending, (recorder, log)))
        }
        Err(e) => Err(e),
    };
    let (report, ending, (recorder, log)) = match outcome {
        Ok(r) => r,
        Err(e) => {
            // A validated cell gives a valid line; say so if it ever does not.
            diagnostics.push(Diagnostic::new(
                Code::E0803,
                loaded.file,
                Span::new(0, 0),
                format!("the cell's line cannot be simulated: {e}"),
            ));
            return done(files, diagnostics, Outcome::BadInput);
        }
    };
    let (end, outcome) = match ending {
        Ending::Frame => (RunReport::frame_end(&report), Outcome::Ok),
        Ending::Halted(_) => (RunEnd::Halted, Outcome::Ok),
        Ending::Error(d) => {
            diagnostics.push(*d);
            (RunEnd::Error, Outcome::ProgramErrors)
        }
    };
    let mut report = RunReport::new(
        program_name,
        cell.name.clone(),
        criterion,
        &positions,
        &spec,
        &report,
        &moves,
        end,
    );
    report.parts = log.map(|l| l.parts);
    if let (Some(rec), Some(page_path)) = (recorder, &args.report) {
        let timeline = rec.finish(report.sim_time);
        let made = moves.motions_made(criterion);
        let name = |i: usize| positions.get(i).map_or("?", String::as_str);
        let paths: Vec<(String, bool, &crate::plan::planned::Motion)> = made
            .iter()
            .map(|((f, t, h), m)| {
                let how = if *h { "holding" } else { "empty" };
                (
                    format!("{} -> {} {how}", name(*f), name(*t)),
                    *h,
                    m.as_ref(),
                )
            })
            .collect();
        let top = TopView::of(&cell, &moves.planner().arm, &paths);
        let limits: Vec<f64> = cell.robot.joints.iter().map(|j| j.torque_max).collect();
        let sections: Vec<MoveSection> = report
            .moves
            .iter()
            .map(|m| {
                let how = if m.holding { "holding" } else { "empty" };
                let label = format!("{} -> {} {how}", m.from, m.to);
                let figures =
                    paths
                        .iter()
                        .find(|(l, _, _)| *l == label)
                        .map(|(_, holding, motion)| {
                            let mvc = moves.max_velocity_curve(motion, *holding);
                            MoveFigures::of(
                                label.clone(),
                                &motion.trajectory,
                                &limits,
                                mvc.as_deref(),
                            )
                        });
                (label, figures)
            })
            .collect();
        let page = crate::report::html::run_page(&report, &timeline, Some(&top), &sections);
        if let Err(e) = std::fs::write(page_path, page) {
            diagnostics.push(unwritable(&mut files, page_path, &e));
            return done(files, diagnostics, Outcome::BadInput);
        }
    }
    diagnostics.extend(crate::driver::cache::warnings(&mut files, cache.as_deref()));
    let plans_made = moves.planner().searches() + moves.planner().motions();
    RunResult {
        files,
        diagnostics,
        report: Some(report),
        outcome,
        plans_made,
        replicated: None,
        seed: varies.then_some(seed),
    }
}

/// The program's name, else its file's stem.
fn program_name_of(file: &Path, program: &crate::syntax::Program) -> String {
    program
        .name
        .as_ref()
        .map(|n| n.text.to_string())
        .unwrap_or_else(|| stem(file))
}

/// What every replication shares.
pub struct Experiment<'a> {
    pub file: crate::diag::FileId,
    pub program: &'a crate::syntax::Program,
    pub cell: &'a crate::cell::Cell,
    pub cell_file: crate::diag::FileId,
    pub cache: Option<std::sync::Arc<crate::plan::cache::PlanCache>>,
    pub criterion: Criterion,
    pub stop: Stop,
    pub seed: u64,
    pub warmup_parts: Option<u64>,
}

/// Runs replications 0..r in parallel (rayon) and returns their reports in
/// replication order. Replication i draws from the streams of (seed, i)
/// alone, and each worker thread plans moves with its own planner, restarted
/// for each replication: the reports do not depend on the thread count. The
/// first replication (in order) that ends in a program error gives the error.
pub fn replicate(e: &Experiment, r: u64) -> Result<Vec<crate::line::Report>, Box<Diagnostic>> {
    use rayon::prelude::*;
    let results: Vec<Result<crate::line::Report, Box<Diagnostic>>> = (0..r)
        .into_par_iter()
        .map_init(
            || PlannedMoves::with_cache(e.cell, e.cell_file, e.cache.clone()),
            |moves, i| {
                let mut spec = interp::variable_line_spec(e.cell, e.seed, i)
                    .map_err(|err| Box::new(unsimulable(e.file, &err)))?;
                spec.warmup_parts = e.warmup_parts;
                let interp =
                    interp::interpreter_on(e.file, e.program, e.cell, &spec, &*moves, e.criterion)?;
                let o = interp::run(interp, &spec, e.stop, ())
                    .map_err(|err| Box::new(unsimulable(e.file, &err)))?;
                match o.ending {
                    Ending::Error(d) => Err(Box::new(
                        d.note(format!("in replication {i} of seed {}", e.seed)),
                    )),
                    Ending::Frame | Ending::Halted(_) => Ok(o.report),
                }
            },
        )
        .collect();
    results.into_iter().collect()
}

/// A validated cell always gives a simulable line: say so if it ever does not.
fn unsimulable(file: crate::diag::FileId, e: &dyn std::fmt::Display) -> Diagnostic {
    Diagnostic::new(
        Code::E0803,
        file,
        Span::new(0, 0),
        format!("the cell's line cannot be simulated: {e}"),
    )
}

fn stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}
