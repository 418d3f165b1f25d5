//! Program synthesis (`torpl synth`, TORPL.md sections 3 and 6): a complete,
//! commented TORPL program for a cell's line.
//!
//! - `scan`: the paper's loop of section 3 (its typo corrected): the devices
//!   in index order.
//! - `nearest`: the generator's policy (eq. 28-33), `SELECT ... NEAREST`.
//! - `optimal`: the robot's best 1-unit cyclic schedule ([`cycles`]), as a
//!   straight-line program inside LOOP with a prologue ([`emit`]).
//!
//! The move times come from the [`MoveTimeSource`] that `torpl run` uses, so
//! that the cycle times stated in a program's header are the ones `torpl run`
//! measures. The scan and nearest policies' cycle times are measured by
//! running their programs with the interpreter ([`measure`]).

pub mod cycles;
pub mod emit;

use crate::cell::{Cell, Criterion};
use crate::check::{self, LineNames};
use crate::diag::{Diagnostic, FileId};
use crate::interp::{self, Ending};
use crate::line::{Deliveries, Stop};
use crate::plan::{MoveQuery, MoveTimeSource};
use cycles::{Best, CycleLine, Search};
use emit::Names;

/// What `--policy` asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Policy {
    Scan,
    Nearest,
    Optimal,
}

impl Policy {
    pub fn as_str(self) -> &'static str {
        match self {
            Policy::Scan => "scan",
            Policy::Nearest => "nearest",
            Policy::Optimal => "optimal",
        }
    }

    /// The synthesised program's name.
    pub fn program_name(self) -> &'static str {
        match self {
            Policy::Scan => "line_service",
            Policy::Nearest => "line_service_nearest",
            Policy::Optimal => "line_service_optimal",
        }
    }
}

/// How many parts a policy's program is run for to measure its cycle time
/// (the mean interval between deliveries over the second half).
/// Readies `moves` (the move times `torpl run` uses: the overrides, else
/// planned trajectories under the cell's criterion) for synthesis: one move
/// of every kind the synthesiser asks for is planned in parallel first, so
/// that the cycle times it states are the ones `torpl run` measures.
pub fn prepare(moves: &crate::plan::planned::PlannedMoves, cell: &Cell) {
    let k = cell.devices.len();
    let mut kinds: Vec<(usize, usize, bool)> = (0..k)
        .flat_map(|a| (0..k).filter(move |&b| b != a).map(move |b| (a, b, false)))
        .collect();
    kinds.extend((0..k.saturating_sub(1)).map(|i| (i, i + 1, true)));
    moves.prepare_from_starts(&kinds, cell.motion.criterion);
}

/// The parts each comparison run delivers.
pub const MEASURE_PARTS: u64 = 400;

/// The steady state's window is a multiple of this many delivery intervals:
/// 60 = lcm(1, ..., 6), a whole number of periods of any pattern of
/// intervals that repeats every 6 parts or fewer.
pub const STEADY_PERIODS: usize = 60;

/// How many of `intervals` delivery intervals [`steady_cycle_time`] averages.
pub fn steady_window(intervals: usize) -> usize {
    ((intervals / 2 / STEADY_PERIODS).max(1) * STEADY_PERIODS).min(intervals)
}

/// The mean delivery interval over the steady state: the last
/// [`STEADY_PERIODS`]·k intervals, for the largest k that keeps the window
/// in the second half of the run (at least [`STEADY_PERIODS`]). A line often
/// settles into intervals that repeat every few parts (40.45, 40.45, 40.76,
/// ... s), so the mean over the second half (`torpl run`'s cycle time) is off
/// the long-run rate by up to the pattern's spread over the window's length,
/// while a whole number of periods gives the rate itself. Infinite for fewer
/// than two deliveries.
pub fn steady_cycle_time(deliveries: &[f64]) -> f64 {
    let intervals = deliveries.len().saturating_sub(1);
    if intervals == 0 {
        return f64::INFINITY;
    }
    let window = steady_window(intervals);
    let last = deliveries.len() - 1;
    (deliveries[last] - deliveries[last - window]) / window as f64
}

/// A synthesised program and the figures its header states.
#[derive(Clone, Debug, PartialEq)]
pub struct Synthesis {
    pub policy: Policy,
    /// The program, in the canonical layout.
    pub text: String,
    /// The cycle time the program achieves (s per part): for `optimal` the
    /// exact steady state of its cycle (or, when a loop policy is faster,
    /// that policy's measured one), else the measured one.
    pub cycle_time: f64,
    /// The scan and nearest policies' measured cycle times, in the steady
    /// state ([`steady_cycle_time`] of a run of [`MEASURE_PARTS`] parts).
    pub scan: f64,
    pub nearest: f64,
    /// For `optimal`: the best 1-unit cycle, and the lower bound on every
    /// 1-unit cycle's time.
    pub best: Option<Best>,
    pub lower_bound: Option<f64>,
}

/// Why a program could not be synthesised: the diagnostic (a move the move
/// source cannot make, or a run that fails), and the program it arose in.
#[derive(Clone, Debug)]
pub struct SynthError {
    pub diagnostic: Box<Diagnostic>,
    /// The generated program the diagnostic's spans point into (as file `file`).
    pub program: String,
}

/// The names the programs use for `cell`, with `cell_file` as the `CELL` line.
pub fn names(cell: &Cell, cell_file: &str) -> Names {
    Names {
        // A validated cell has at least one part type.
        part: cell
            .parts
            .first()
            .map(|p| p.name.clone())
            .unwrap_or_default(),
        parking: cell.robot.parking.clone(),
        cell_file: cell_file.to_string(),
        devices: cell.devices.iter().map(|d| d.name.clone()).collect(),
    }
}

/// The line's times for the cycles: tooling, each activity's work and the
/// empty moves between devices, from `moves` with `criterion`.
pub fn cycle_line<M: MoveTimeSource>(
    cell: &Cell,
    moves: &M,
    criterion: Criterion,
) -> Result<CycleLine, Box<Diagnostic>> {
    let k = cell.devices.len();
    let time = |from: usize, to: usize, holding: bool| {
        moves
            .move_time(MoveQuery {
                from,
                to,
                holding,
                criterion,
            })
            .map(|t| t.duration)
    };
    let mut empty = Vec::with_capacity(k * k);
    for a in 0..k {
        for b in 0..k {
            empty.push(if a == b { 0.0 } else { time(a, b, false)? });
        }
    }
    // The line's times with the gripper's delays and the latencies, as the
    // run adds them (`interp::line_spec`).
    let spec = interp::line_spec(cell);
    let mut work = Vec::with_capacity(k - 1);
    for i in 0..k - 1 {
        work.push(spec.pickup[i] + time(i, i + 1, true)? + spec.place[i + 1]);
    }
    Ok(CycleLine {
        machines: k - 2,
        tooling: (0..k).map(|j| spec.working(j)).collect(),
        work,
        empty,
    })
}

/// A program's run of `parts` parts on `cell` with `moves`.
#[derive(Clone, Debug, PartialEq)]
pub struct Measured {
    /// The mean delivery interval over the second half (`torpl run`'s
    /// `cycle_time`).
    pub cycle_time: f64,
    /// The mean interval over whole periods of the steady state
    /// ([`steady_cycle_time`]).
    pub steady_cycle_time: f64,
    /// Every delivery's time.
    pub deliveries: Vec<f64>,
}

/// Runs the program `text` (as file `file`) on `cell` until `parts` parts
/// are delivered, as `torpl run --details parts` does.
pub fn measure<M: MoveTimeSource>(
    file: FileId,
    text: &str,
    cell: &Cell,
    moves: &M,
    criterion: Criterion,
    parts: u64,
) -> Result<Measured, SynthError> {
    let err = |d: Box<Diagnostic>| SynthError {
        diagnostic: d,
        program: text.to_string(),
    };
    let parse = crate::syntax::parse(file, text);
    let names = LineNames::from(cell);
    let mut diags = parse.diagnostics.clone();
    diags.extend(check::check(file, &parse.program, Some(&names)));
    if let Some(d) = diags.into_iter().find(Diagnostic::is_error) {
        return Err(err(Box::new(d)));
    }
    let interp = interp::interpreter(file, &parse.program, cell, moves, criterion).map_err(err)?;
    let spec = interp::line_spec(cell);
    let output = cell.devices.len() - 1;
    // A validated cell is a valid line (torpl run says the same).
    let out =
        interp::run(interp, &spec, Stop::Parts(parts), Deliveries::new(output)).map_err(|e| {
            err(Box::new(Diagnostic::new(
                crate::diag::Code::E0803,
                file,
                crate::diag::Span::new(0, 0),
                format!("the cell's line cannot be simulated: {e}"),
            )))
        })?;
    if let Ending::Error(d) = out.ending {
        return Err(err(d));
    }
    Ok(Measured {
        cycle_time: out.report.cycle_time.unwrap_or(f64::INFINITY),
        steady_cycle_time: steady_cycle_time(&out.observer.times),
        deliveries: out.observer.times,
    })
}

fn seconds(t: f64) -> String {
    format!("{t:.3} s")
}

/// The line as the header describes it.
fn line_words(cell: &Cell) -> String {
    let n = cell.devices.len();
    let machines: Vec<String> = cell.devices[1..n - 1]
        .iter()
        .enumerate()
        .map(|(k, d)| format!("{} (M[{}])", d.name, k + 1))
        .collect();
    format!(
        "the line `{}`: feeder {} (M[0]), {} machine{} {}, output {} (M[{}]).",
        cell.name,
        cell.devices[0].name,
        machines.len(),
        if machines.len() == 1 { "" } else { "s" },
        machines.join(", "),
        cell.devices[n - 1].name,
        n - 1
    )
}

/// Synthesises the `policy` program for `cell`'s line; `cell_file` is its
/// `CELL` line, `moves` and `criterion` the move times `torpl run` uses.
/// Generated programs are parsed as file `file` (for the spans of a
/// [`SynthError`]).
pub fn synthesise<M: MoveTimeSource>(
    file: FileId,
    cell: &Cell,
    cell_file: &str,
    moves: &M,
    criterion: Criterion,
    policy: Policy,
) -> Result<Synthesis, SynthError> {
    let names = names(cell, cell_file);
    let line = line_words(cell);
    let by = |p: Policy| {
        format!(
            "Synthesised by `torpl synth --policy {}` for {line}",
            p.as_str()
        )
    };
    let scan_header = |t: &str| {
        format!(
            "{}\n\nThe paper's loop (section 3, its typo corrected): scan the line in index \
             order and move a finished part on when the next device is free.{t}",
            by(Policy::Scan)
        )
    };
    let nearest_header = |t: &str| {
        format!(
            "{}\n\nThe generator's policy (eq. 28-33): serve the eligible device nearest to the \
             robot, ties to the lowest index. A device i is eligible when it holds a finished \
             part and the next device is free (the acceptor, eq. 24).{t}",
            by(Policy::Nearest)
        )
    };
    let window = steady_window(MEASURE_PARTS as usize - 1);
    let measured = |t: f64| {
        format!(
            "\nCycle time: {} per part (measured by the interpreter: {MEASURE_PARTS} parts, \
             the mean over the last {window} intervals, whole periods of the steady state).",
            seconds(t)
        )
    };
    let run = |text: &str| measure(file, text, cell, moves, criterion, MEASURE_PARTS);
    let scan_text = emit::scan(&scan_header(""), Policy::Scan.program_name(), &names);
    let scan = run(&scan_text)?.steady_cycle_time;
    let nearest_text = emit::nearest(&nearest_header(""), Policy::Nearest.program_name(), &names);
    let nearest = run(&nearest_text)?.steady_cycle_time;
    let done = |text: String, cycle_time, best, lower_bound| Synthesis {
        policy,
        text: emit::canonical(&text),
        cycle_time,
        scan,
        nearest,
        best,
        lower_bound,
    };
    match policy {
        Policy::Scan => Ok(done(
            emit::scan(&scan_header(&measured(scan)), policy.program_name(), &names),
            scan,
            None,
            None,
        )),
        Policy::Nearest => Ok(done(
            emit::nearest(
                &nearest_header(&measured(nearest)),
                policy.program_name(),
                &names,
            ),
            nearest,
            None,
            None,
        )),
        Policy::Optimal => {
            let cl = cycle_line(cell, moves, criterion).map_err(|d| SynthError {
                diagnostic: d,
                program: String::new(),
            })?;
            let best = cycles::best_cycle(&cl);
            let bound = cycles::lower_bound(&cl);
            let n = cl.machines;
            let order: Vec<String> = best.cycle.order.iter().map(|a| format!("A_{a}")).collect();
            let search = match best.search {
                Search::Exhaustive { cycles } => format!(
                    "Search: all {n}! = {cycles} cycles, each one's steady state evaluated \
                     exactly (a max-plus pass and Karp's maximum cycle mean)."
                ),
                Search::Heuristic { evaluated } => format!(
                    "Search: {n} machines are more than the {} searched exhaustively, so a \
                     heuristic chose the cycle: local search (move one activity elsewhere in the \
                     order while that shortens the cycle) from the best of the forward, downhill \
                     and greedy cycles; {evaluated} cycles evaluated exactly. Bound: every \
                     1-unit cycle takes at least {}, so this one is at most {:.1} % longer than \
                     the optimal 1-unit cycle.",
                    cycles::EXHAUSTIVE_MACHINES,
                    seconds(bound),
                    (best.cycle_time / bound - 1.0).max(0.0) * 100.0
                ),
            };
            let compare = format!(
                "For comparison, measured by the interpreter ({MEASURE_PARTS} parts, the mean \
                 over the last {window} intervals): scan {}, nearest {}.",
                seconds(scan),
                seconds(nearest)
            );
            let intro = format!(
                "{}\n\nThe robot's best 1-unit cyclic schedule (after Sethi et al. 1992 and Crama \
                 and van de Klundert 1997). Activity A_i takes the part off M[i] and puts it on \
                 M[i+1]; a 1-unit cycle performs each activity once and delivers one part.\n{search}",
                by(Policy::Optimal)
            );
            let loop_best = scan.min(nearest);
            // A loop policy may settle into a multi-unit cycle that no 1-unit
            // cycle matches; then it is the better program.
            if loop_best < best.cycle_time * (1.0 - 1e-9) {
                let (p, t) = if nearest <= scan {
                    (Policy::Nearest, nearest)
                } else {
                    (Policy::Scan, scan)
                };
                let header = format!(
                    "{intro}\nThe best cycle, {}, takes {}, but the {} policy is faster on \
                     this line, so this is its program.\nCycle time: {} per part (measured).\n{compare}",
                    order.join(" "),
                    seconds(best.cycle_time),
                    p.as_str(),
                    seconds(t)
                );
                let text = match p {
                    Policy::Nearest => emit::nearest(&header, policy.program_name(), &names),
                    _ => emit::scan(&header, policy.program_name(), &names),
                };
                return Ok(done(text, t, Some(best), Some(bound)));
            }
            let header = format!(
                "{intro}\nCycle: {}, each pass of the LOOP.\nCycle time: {} per part in the \
                 steady state.\n{compare}\nA WAIT before each unload lets a machine finish; the \
                 prologue brings the empty line into the state the cycle starts in.",
                order.join(" "),
                seconds(best.cycle_time)
            );
            let text = emit::cycle_program(&header, policy.program_name(), &names, &best.cycle);
            let t = best.cycle_time;
            // Planned move times depend a little on the configuration a move
            // starts in; the evaluation takes one time per kind of move, so
            // the header says what the run itself measures where they differ.
            let measured = run(&text)?.steady_cycle_time;
            if (measured - t).abs() > 1e-6 * t {
                let header = format!(
                    "{header}\nMeasured by the interpreter: {} per part. The steady state above \
                     takes one time per kind of move (planned from where the robot stands after \
                     a first move to its start); a planned move's time depends a little on the \
                     configuration it starts in.",
                    seconds(measured)
                );
                let text = emit::cycle_program(&header, policy.program_name(), &names, &best.cycle);
                return Ok(done(text, t, Some(best), Some(bound)));
            }
            Ok(done(text, t, Some(best), Some(bound)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Intervals of 1, 1, 4 s repeating: the long-run rate is 2 s per part.
    /// The second half of 400 deliveries (199 intervals, not a multiple of
    /// 3) averages to something else; whole periods give 2 exactly.
    #[test]
    fn the_steady_cycle_time_averages_whole_periods() {
        let mut d = vec![0.0];
        for k in 0..399 {
            let last = d[d.len() - 1];
            d.push(last + [1.0, 1.0, 4.0][k % 3]);
        }
        assert_eq!(steady_window(d.len() - 1), 180);
        assert_eq!(steady_cycle_time(&d), 2.0);
        let half = (d[399] - d[200]) / 199.0;
        assert!((half - 2.0).abs() > 1e-3, "{half}");
        assert_eq!(steady_cycle_time(&[5.0]), f64::INFINITY);
        assert_eq!(steady_cycle_time(&[1.0, 3.0]), 2.0);
    }
}
