//! `torpl run FILE [--cell C] [--details N | --horizon S] [--criterion time|energy]
//! [--format human|json] [--trace F.csv] [--report F.html [--window T0..T1]] [--no-parts]`:
//! the program against the simulated line, and the timing report (TORPL.md
//! sections 3 and 5), with the HTML page of its figures
//! ([`crate::report::html`]). Move times come from the cell's overrides,
//! else from planned paths ([`PlannedMoves`]).

use super::check::print_diagnostics;
use super::{Format, Outcome};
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
    /// `--report F.html`: the page of the run's figures.
    pub report: Option<PathBuf>,
    /// `--window T0..T1`: the Gantt chart's window; by default two cycles of
    /// the run's second half.
    pub window: Option<(f64, f64)>,
    /// `--no-parts`: leave the report's per-part list out.
    pub no_parts: bool,
    /// The plan cache's directory; none: every move is planned afresh.
    pub cache: Option<PathBuf>,
}

/// What `torpl run` did, without printing.
pub struct RunResult {
    pub files: Files,
    pub diagnostics: Vec<Diagnostic>,
    pub report: Option<RunReport>,
    pub outcome: Outcome,
    /// Searches and motions planned (not answered by the plan cache).
    pub plans_made: u64,
}

pub fn run(args: &RunArgs, format: Format) -> Outcome {
    let r = execute(args);
    match format {
        Format::Json => super::out(&format!("{}\n", json(&r))),
        Format::Human => {
            print_diagnostics(&r.files, &r.diagnostics, Format::Human);
            if let Some(report) = &r.report {
                super::out(&report.human());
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
        diagnostics: serde_json::Value,
    }
    let mut all = render::json_value(&r.files, &r.diagnostics);
    let out = Out {
        report: r.report.as_ref(),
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
    let interp =
        match interp::interpreter(loaded.file, &loaded.parse.program, &cell, &moves, criterion) {
            Ok(i) => i,
            Err(d) => {
                diagnostics.push(*d);
                return done(files, diagnostics, Outcome::ProgramErrors);
            }
        };
    let spec = interp::line_spec(&cell);
    let positions: Vec<String> = cell.position_names().map(str::to_string).collect();
    let parts: Vec<String> = cell.parts.iter().map(|p| p.name.clone()).collect();
    let program_name = loaded
        .parse
        .program
        .name
        .as_ref()
        .map(|n| n.text.to_string())
        .unwrap_or_else(|| stem(&args.file));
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
        let top = TopView::of(&cell, &moves.planner.arm, &paths);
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
    let plans_made = moves.planner.searches() + moves.planner.motions();
    RunResult {
        files,
        diagnostics,
        report: Some(report),
        outcome,
        plans_made,
    }
}

fn stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

fn unwritable(files: &mut Files, path: &Path, e: &std::io::Error) -> Diagnostic {
    let shown = path.display().to_string();
    let file = files.add(shown.clone(), "");
    Diagnostic::new(
        Code::E0007,
        file,
        Span::new(0, 0),
        format!("cannot write `{shown}`: {e}"),
    )
}
