//! The TORPL interpreter: a program run against the line's DEVS model, the
//! robot as an atomic model in the generator's place (TORPL.md sections 2
//! and 3, `torpl run`).
//!
//! - [`compile`]: the checked program as flat instructions.
//! - [`machine`]: the [`Interpreter`] model and its state.
//!
//! [`interpreter`] builds the model for a program and its cell; [`run`] runs
//! it in the experimental frame and turns a program error, or a robot that
//! waits for ever, into a diagnostic at the statement, with the simulated time
//! and every device's state as notes.

pub mod compile;
pub mod machine;

use crate::cell::{Cell, Criterion, Dist, StartMode};
use crate::check::LineNames;
use crate::devs::Observer;
use crate::diag::{Code, Diagnostic, FileId, Span};
use crate::line::sample::{BadDist, Breakdowns};
use crate::line::{self, LineComponent, LineSpec, Report, Sampler, Stop, Variation};
use crate::plan::MoveTimeSource;
use crate::syntax::Program;
pub use machine::{Interpreter, Phase, RobotState, RuntimeError, Snapshot};

/// The line of `cell` in plain numbers. The gripper's delays join the
/// robot's operations: a PICKUP takes τ_u + `grip_time` + `confirm_time`, a
/// PLACE τ_p + `release_time`; the machines' latencies lengthen their
/// WORKING ([`LineSpec::start_latency`], [`LineSpec::signal_latency`]).
pub fn line_spec(cell: &Cell) -> LineSpec {
    let mut spec = LineSpec::new(
        cell.devices.iter().map(|d| d.tooling_time).collect(),
        cell.devices
            .iter()
            .map(|d| d.pickup_time + d.delays.grip_time.seconds + d.delays.confirm_time.seconds)
            .collect(),
        cell.devices
            .iter()
            .map(|d| d.place_time + d.delays.release_time.seconds)
            .collect(),
    );
    if cell
        .devices
        .iter()
        .any(|d| !(d.delays.start_latency.is_none() && d.delays.signal_latency.is_none()))
    {
        spec.start_latency = cell
            .devices
            .iter()
            .map(|d| d.delays.start_latency.seconds)
            .collect();
        spec.signal_latency = cell
            .devices
            .iter()
            .map(|d| d.delays.signal_latency.seconds)
            .collect();
    }
    spec.start = cell
        .devices
        .iter()
        .map(|d| match d.start {
            StartMode::Place => line::StartMode::Place,
            StartMode::Signal => line::StartMode::Signal,
        })
        .collect();
    spec
}

/// The line of `cell` with its variable times drawn from the streams of
/// replication `replication` under `seed`; a cell whose times are all fixed
/// gives [`line_spec`]'s line, whatever the seed.
pub fn variable_line_spec(cell: &Cell, seed: u64, replication: u64) -> Result<LineSpec, BadDist> {
    let mut spec = line_spec(cell);
    if !cell.varies() {
        return Ok(spec);
    }
    let samplers = |f: &dyn Fn(&crate::cell::Device) -> Option<&Dist>| {
        cell.devices
            .iter()
            .map(|d| f(d).map(Sampler::new).transpose())
            .collect::<Result<Vec<_>, _>>()
    };
    let positions: Vec<&str> = cell.position_names().collect();
    let index = |n: &str| positions.iter().position(|p| *p == n);
    let mut moves = rustc_hash::FxHashMap::default();
    for o in &cell.motion.overrides {
        let (Some(d), Some(from), Some(to)) = (&o.time_dist, index(&o.from), index(&o.to)) else {
            continue;
        };
        let sampler = Sampler::new(d)?;
        for holding in [false, true] {
            if o.holding.is_none_or(|h| h == holding) {
                moves.insert((from, to, holding), sampler.clone());
            }
        }
    }
    spec.variation = Some(Variation {
        seed,
        replication,
        tooling: samplers(&|d| d.tooling_dist.as_ref())?,
        pickup: cell
            .devices
            .iter()
            .map(|d| {
                let g = &d.delays;
                Sampler::sum(&[
                    (d.pickup_time, d.pickup_dist.as_ref()),
                    (g.grip_time.seconds, g.grip_time.dist.as_ref()),
                    (g.confirm_time.seconds, g.confirm_time.dist.as_ref()),
                ])
            })
            .collect::<Result<_, _>>()?,
        place: cell
            .devices
            .iter()
            .map(|d| {
                let g = &d.delays;
                Sampler::sum(&[
                    (d.place_time, d.place_dist.as_ref()),
                    (g.release_time.seconds, g.release_time.dist.as_ref()),
                ])
            })
            .collect::<Result<_, _>>()?,
        start_latency: samplers(&|d| d.delays.start_latency.dist.as_ref())?,
        signal_latency: samplers(&|d| d.delays.signal_latency.dist.as_ref())?,
        failures: cell
            .devices
            .iter()
            .map(|d| {
                d.failure
                    .as_ref()
                    .map(|f| {
                        Ok(Breakdowns {
                            to_failure: Sampler::new(&f.time_to_failure)?,
                            repair: match &f.repair {
                                Some(r) => Sampler::new(r)?,
                                None => Sampler::Constant(f.mttr),
                            },
                        })
                    })
                    .transpose()
            })
            .collect::<Result<Vec<_>, BadDist>>()?,
        moves,
    });
    Ok(spec)
}

/// The interpreter of `program` (which passed [`crate::check::check`] against
/// `cell`) on `cell`'s line, with move times from `moves` and `criterion` for
/// the MOVEs without MINIMIZE. The robot starts at the cell's parking
/// position.
pub fn interpreter<M: MoveTimeSource>(
    file: FileId,
    program: &Program,
    cell: &Cell,
    moves: M,
    criterion: Criterion,
) -> Result<Interpreter<M>, Box<Diagnostic>> {
    interpreter_on(file, program, cell, &line_spec(cell), moves, criterion)
}

/// As [`interpreter`], on the line `spec` of `cell` (one of
/// [`variable_line_spec`]'s, whose robot times vary).
pub fn interpreter_on<M: MoveTimeSource>(
    file: FileId,
    program: &Program,
    cell: &Cell,
    spec: &LineSpec,
    moves: M,
    criterion: Criterion,
) -> Result<Interpreter<M>, Box<Diagnostic>> {
    let names = LineNames::from(cell);
    let start = cell
        .position_names()
        .position(|n| n == cell.robot.parking)
        .unwrap_or(0);
    moves.restart();
    Interpreter::new(file, program, &names, spec, moves, criterion, start)
}

impl<M: MoveTimeSource> Interpreter<M> {
    /// The interpreter of `program` on the line `spec` whose devices and
    /// positions are called `names` (positions are numbered devices first),
    /// starting at position `start`.
    pub fn new(
        file: FileId,
        program: &Program,
        names: &LineNames,
        spec: &LineSpec,
        moves: M,
        criterion: Criterion,
        start: usize,
    ) -> Result<Self, Box<Diagnostic>> {
        let code = compile::compile(file, program, names)?;
        let position_names: Vec<String> = names
            .devices
            .iter()
            .chain(&names.positions)
            .cloned()
            .collect();
        Ok(Interpreter {
            file,
            code,
            kinds: spec.kinds().collect(),
            tooling: spec.tooling.clone(),
            pickup: spec.pickup.clone(),
            place: spec.place.clone(),
            variation: spec.variation.clone(),
            zero_tooling: spec
                .variation
                .as_ref()
                .map(|v| {
                    v.tooling
                        .iter()
                        .map(|t| t.as_ref().is_some_and(|t| t.may_be_zero()))
                        .collect()
                })
                .unwrap_or_default(),
            moves,
            criterion,
            start: start.min(position_names.len().saturating_sub(1)) as u32,
            position_names,
            part_names: names.parts.clone(),
        })
    }
}

/// How a program's run ended, besides its report.
#[derive(Clone, Debug, PartialEq)]
pub enum Ending {
    /// The experiment ended it (`--details`, `--horizon`).
    Frame,
    /// The program ended: HALT at this span, or the end of the program.
    Halted(Span),
    /// A program error or a deadlock, as a diagnostic with its notes.
    Error(Box<Diagnostic>),
}

/// A finished run of a program.
#[derive(Clone, Debug)]
pub struct Outcome<O> {
    pub report: Report,
    pub ending: Ending,
    pub observer: O,
}

/// Runs `interp` on `spec` until `stop`, reporting every transition to
/// `observer`.
pub fn run<M: MoveTimeSource, O: Observer<LineComponent<Interpreter<M>>>>(
    interp: Interpreter<M>,
    spec: &LineSpec,
    stop: Stop,
    observer: O,
) -> Result<Outcome<O>, line::SpecError> {
    let names = interp.position_names.clone();
    let parts = interp.part_names.clone();
    let file = interp.file;
    let code = interp.code.clone();
    let span_at = |pc| code.span_at(pc);
    let bound = line::NoDelivery::of(spec);
    let run = line::simulate_run(spec, interp, stop, observer)?;
    let robot = &run.robot;
    let ending = match (&robot.error, robot.phase) {
        (None, _) if run.report.end == line::End::NoDelivery => {
            let since = match run.report.details_completed {
                0 => "the start".to_string(),
                n => format!("delivery {n}"),
            };
            let d = Diagnostic::new(
                Code::E3009,
                file,
                span_at(robot.pc),
                "the run delivers nothing: it was stopped".to_string(),
            )
            .primary("the robot was here when the run was stopped")
            .note(format!(
                "no part reached the output since {since}: more than {} s of simulated time and {} events",
                bound.time, bound.events
            ))
            .help("the bound is 100 times the line's work on one part (tooling, pickup and place times), and 1000 events per device; `torpl check` verifies whether any run delivers");
            let at = robot.snapshot(robot.clock);
            Ending::Error(Box::new(with_snapshot(d, &at, &names, &parts)))
        }
        (Some(e), _) => Ending::Error(Box::new(with_snapshot(
            (*e.diagnostic).clone(),
            &e.at,
            &names,
            &parts,
        ))),
        (None, Phase::Halted) => Ending::Halted(span_at(robot.pc)),
        (None, Phase::Blocked | Phase::Waiting) if run.quiescent => {
            let what = match robot.phase {
                Phase::Waiting => "at this WAIT",
                _ => "for a device event here",
            };
            let d = Diagnostic::new(
                Code::E3005,
                file,
                span_at(robot.pc),
                "deadlock: the robot waits for ever".to_string(),
            )
            .primary(format!("the robot waits {what}, but no device is working"));
            let at = robot.snapshot(robot.waiting_since);
            Ending::Error(Box::new(with_snapshot(d, &at, &names, &parts)))
        }
        _ => Ending::Frame,
    };
    Ok(Outcome {
        report: run.report,
        ending,
        observer: run.observer,
    })
}

/// Adds the simulated time and the states of the devices and the robot to a
/// runtime diagnostic.
fn with_snapshot(d: Diagnostic, at: &Snapshot, names: &[String], parts: &[String]) -> Diagnostic {
    let here = name(names, at.position as usize);
    let hand = match at.hand {
        None => "empty".to_string(),
        Some(p) => format!("holding `{}`", name(parts, p as usize)),
    };
    d.note(format!("at simulated time {:.3} s", at.time))
        .note(format!("devices: {}", device_states(&at.devices, names)))
        .note(format!("robot: at `{here}`, {hand}"))
}

/// Every device's name and sensed state, `I READY, A WORKING, ...`; a part
/// never started shows as `READY (unprocessed)`.
pub fn device_states(states: &[line::DeviceState], names: &[String]) -> String {
    let shown: Vec<String> = states
        .iter()
        .enumerate()
        .map(|(j, s)| {
            let state = match s {
                line::DeviceState::Loaded => "READY (unprocessed)",
                s => s.torpl_name(),
            };
            format!("{} {state}", name(names, j))
        })
        .collect();
    shown.join(", ")
}

/// `names[i]`, or `?` past the end.
pub fn name(names: &[String], i: usize) -> &str {
    names.get(i).map_or("?", String::as_str)
}
