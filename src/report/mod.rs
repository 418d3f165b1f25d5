//! The timing report of `torpl run` (TORPL.md section 5): the line's figures
//! with the names of the program, the cell, its devices and positions, as a
//! human table and as the JSON object; and the `--trace` CSV ([`trace`]).

pub mod bottleneck;
pub mod html;
pub mod parts;
pub mod replications;
pub mod timeline;
pub mod trace;

use crate::cell::Criterion;
use crate::line::{End, FlowTime, LineSpec, PartTimes, Report, RobotTimes};
use crate::plan::{MoveQuery, MoveSource, MoveTimeSource};
use serde::Serialize;
use std::fmt::Write;

/// A long duration in days, hours and minutes (`7 d 8 h 2 min`), for a
/// person to read beside the seconds; `None` under a minute.
pub fn human_duration(seconds: f64) -> Option<String> {
    if !seconds.is_finite() || seconds < 60.0 {
        return None;
    }
    let total = seconds.round() as u64;
    let (d, h, m, s) = (
        total / 86_400,
        total / 3600 % 24,
        total / 60 % 60,
        total % 60,
    );
    Some(if d > 0 {
        format!("{d} d {h} h {m} min")
    } else if h > 0 {
        format!("{h} h {m} min")
    } else {
        format!("{m} min {s} s")
    })
}

/// One device's share of sim_time in each state.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DeviceRow {
    pub name: String,
    pub index: usize,
    pub free: f64,
    pub ready: f64,
    pub working: f64,
    /// A machine that breaks down: its failures, time DOWN and availability.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub breakdowns: Option<crate::line::DeviceBreakdowns>,
}

/// One kind of move: from, to, EMPTY or HOLDING.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MoveRow {
    pub from: String,
    pub to: String,
    pub holding: bool,
    pub count: u64,
    /// Mean seconds per move.
    pub duration: f64,
    /// The effector's path length (m): planned, else the straight line.
    pub path_length: f64,
    /// Mean effort per move, ∫ Σ_i (u_i / u_max,i)² dt (s), for planned
    /// moves; `null` otherwise.
    pub energy: Option<f64>,
    /// Mean mechanical work per move, ∫ Σ_i |u_i q̇_i| dt (J), for planned
    /// moves; `null` otherwise.
    pub work_j: Option<f64>,
    /// Mean copper losses per move, ∫ Σ_i R_i (u_i / k_t,i)² dt (J), for
    /// planned moves of a cell that gives motor constants; left out otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub copper_j: Option<f64>,
    /// Where the move time came from: `override`, `planned`, `estimate` (or `table`).
    pub source: MoveSource,
}

/// Why the run ended (the report's `end`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RunEnd {
    /// `--details N` parts were delivered.
    Details,
    /// The `--horizon` was reached.
    Horizon,
    /// The program ended (HALT or its last statement).
    Halted,
    /// A program error or a deadlock stopped the run (see the diagnostics).
    Error,
}

/// The JSON object of TORPL.md section 5, with `end` and `diagnostics`
/// added (the latter filled in by the caller).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunReport {
    pub program: String,
    pub cell: String,
    pub criterion: Criterion,
    pub details_completed: u64,
    pub sim_time: f64,
    pub cycle_time: Option<f64>,
    pub throughput_per_hour: Option<f64>,
    pub devices: Vec<DeviceRow>,
    pub robot: RobotTimes,
    pub flow_time: Option<FlowTime>,
    pub moves: Vec<MoveRow>,
    /// The energy of every move of the run over the details delivered (J):
    /// the mechanical work, plus the copper losses where the cell gives
    /// motor constants; `null` unless every move was planned and a detail
    /// was delivered.
    pub energy_per_part_j: Option<f64>,
    /// The copper losses in `energy_per_part_j` (J); left out when the cell
    /// gives no motor constants.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub copper_per_part_j: Option<f64>,
    pub events: u64,
    pub end: RunEnd,
    /// Every delivered part, in order of delivery; left out with `--no-parts`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub parts: Option<Vec<PartTimes>>,
    /// The parts after which the delivery intervals of the second half
    /// repeat (at most 64), and their pattern (s); `null` when they do not.
    pub cycle_period: Option<usize>,
    pub cycle_pattern: Option<Vec<f64>>,
    /// What binds the cycle ([`bottleneck`]); `None` without a cycle time.
    pub bottleneck: Option<bottleneck::Bottleneck>,
    /// `--warmup-parts W`: the cycle-time window opened at delivery W
    /// instead of the run's second half.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub warmup_parts: Option<u64>,
}

impl RunReport {
    /// Names the line's report: `positions` are the cell's position names,
    /// devices first; `moves` answers again for each move kind's path length
    /// and source; `spec` gives the devices' times for the bottleneck.
    #[allow(clippy::too_many_arguments)] // each is one part of the report; a struct would only rename them
    pub fn new(
        program: String,
        cell: String,
        criterion: Criterion,
        positions: &[String],
        spec: &LineSpec,
        report: &Report,
        moves: &impl MoveTimeSource,
        end: RunEnd,
    ) -> RunReport {
        let name = |i: usize| positions.get(i).cloned().unwrap_or_else(|| format!("#{i}"));
        let devices = report
            .devices
            .iter()
            .map(|d| DeviceRow {
                name: name(d.index),
                index: d.index,
                free: d.free,
                ready: d.ready,
                working: d.working,
                breakdowns: d.breakdowns,
            })
            .collect();
        let moves = report
            .moves
            .iter()
            .map(|m| {
                let answer = moves.summary(MoveQuery {
                    from: m.from,
                    to: m.to,
                    holding: m.holding,
                    criterion,
                });
                let (path_length, energy, work_j, copper_j, source) = match answer {
                    Some(t) => (t.path_length, t.energy, t.work, t.copper, t.source),
                    // The run made this move, so the source answered before.
                    None => (0.0, None, None, None, MoveSource::Estimate),
                };
                MoveRow {
                    from: name(m.from),
                    to: name(m.to),
                    holding: m.holding,
                    count: m.count,
                    duration: m.duration,
                    path_length,
                    energy,
                    work_j,
                    copper_j,
                    source,
                }
            })
            .collect::<Vec<_>>();
        let per_part = |of: &dyn Fn(&MoveRow) -> Option<f64>| {
            moves
                .iter()
                .map(|m| Some(of(m)? * m.count as f64))
                .sum::<Option<f64>>()
                .filter(|_| report.details_completed > 0 && !moves.is_empty())
                .map(|total| total / report.details_completed as f64)
        };
        let work_per_part = per_part(&|m| m.work_j);
        let copper_per_part_j = if moves.iter().any(|m| m.copper_j.is_some()) {
            per_part(&|m| m.work_j.map(|_| m.copper_j.unwrap_or(0.0)))
        } else {
            None
        };
        let energy_per_part_j = work_per_part.map(|w| w + copper_per_part_j.unwrap_or(0.0));
        // A machine's WORKING per part: its tooling and its latencies.
        let working: Vec<f64> = (0..spec.tooling.len()).map(|j| spec.working(j)).collect();
        RunReport {
            program,
            cell,
            criterion,
            details_completed: report.details_completed,
            sim_time: report.sim_time,
            cycle_time: report.cycle_time,
            throughput_per_hour: report.throughput_per_hour,
            devices,
            robot: report.robot,
            flow_time: report.flow_time,
            moves,
            energy_per_part_j,
            copper_per_part_j,
            events: report.events,
            end,
            parts: None,
            cycle_period: report.cycle_period.as_ref().map(|c| c.parts),
            cycle_pattern: report.cycle_period.as_ref().map(|c| c.intervals.clone()),
            bottleneck: bottleneck::of(
                &bottleneck::Line {
                    tooling: &working,
                    pickup: &spec.pickup,
                    place: &spec.place,
                    names: &positions[..spec.tooling.len().min(positions.len())],
                },
                report,
            ),
            warmup_parts: spec.warmup_parts,
        }
    }

    /// Where the cycle-time window lies, for a sentence: `the second half of
    /// the run`, or `the run after delivery W` with `--warmup-parts W`.
    pub fn window_words(&self) -> String {
        match self.warmup_parts {
            Some(w) => format!("the run after delivery {w} (the warm-up)"),
            None => "the second half of the run".to_string(),
        }
    }

    /// The end a frame's report states, for a run the frame ended.
    pub fn frame_end(report: &Report) -> RunEnd {
        match report.end {
            End::Horizon => RunEnd::Horizon,
            End::Parts => RunEnd::Details,
            End::Failure | End::Stalled | End::Stopped | End::NoDelivery => RunEnd::Error,
        }
    }

    /// The human table.
    pub fn human(&self) -> String {
        let mut o = String::new();
        let criterion = match self.criterion {
            Criterion::Time => "time",
            Criterion::Energy => "energy",
        };
        // Writing to a String cannot fail.
        let _ = writeln!(
            o,
            "{} on {} (criterion {criterion})",
            self.program, self.cell
        );
        let ended = match self.end {
            RunEnd::Details => "details delivered",
            RunEnd::Horizon => "horizon reached",
            RunEnd::Halted => "the program ended",
            RunEnd::Error => "stopped by an error",
        };
        let _ = writeln!(
            o,
            "  {} details in {}: {ended}, {} events",
            self.details_completed,
            seconds(self.sim_time),
            self.events
        );
        match (self.cycle_time, self.throughput_per_hour) {
            (Some(c), Some(t)) => {
                let _ = writeln!(o, "  cycle time {}, {t:.3} details per hour", seconds(c));
            }
            (Some(c), None) => {
                let _ = writeln!(o, "  cycle time {}", seconds(c));
            }
            _ => {
                let _ = writeln!(
                    o,
                    "  cycle time: too few deliveries in {}",
                    self.window_words()
                );
            }
        }
        if let Some(f) = self.flow_time {
            let _ = writeln!(
                o,
                "  flow time {} per detail = processing {:.3} + transfer {:.3} + waiting {:.3}",
                seconds(f.mean),
                f.processing,
                f.transfer,
                nonnegative(f.waiting)
            );
            let steady = f
                .steady_mean
                .map_or(String::new(), |m| match self.warmup_parts {
                    Some(w) => format!("; mean after delivery {w} {}", seconds(m)),
                    None => format!("; mean over the second half {}", seconds(m)),
                });
            let _ = writeln!(o, "    min {:.3} s, max {:.3} s{steady}", f.min, f.max);
        }
        if let Some(p) = self.cycle_period {
            let _ = writeln!(
                o,
                "  the delivery intervals repeat with a period of {p} detail{}",
                if p == 1 { "" } else { "s" }
            );
        }
        if let Some(b) = &self.bottleneck {
            let _ = writeln!(o, "  bottleneck {}", b.sentence());
        }
        let width = self
            .devices
            .iter()
            .map(|d| d.name.chars().count() + 5 + d.index.to_string().len())
            .max()
            .unwrap_or(0)
            .max(6);
        let _ = writeln!(
            o,
            "\n  {:<width$}  {:>7}  {:>7}  {:>7}",
            "device", "free", "ready", "working"
        );
        let pct = |x: f64| format!("{:.1}%", 100.0 * x);
        let mut feeder = false;
        for (j, d) in self.devices.iter().enumerate() {
            let label = format!("{} M[{}]", d.name, d.index);
            // The feeder is always READY: a part waits there for ever.
            let note = if j == 0 && d.ready >= 1.0 - 1e-12 {
                feeder = true;
                "  *"
            } else {
                ""
            };
            let _ = writeln!(
                o,
                "  {label:<width$}  {:>7}  {:>7}  {:>7}{note}",
                pct(d.free),
                pct(d.ready),
                pct(d.working)
            );
        }
        if feeder {
            let _ = writeln!(
                o,
                "  * the feeder always holds a part ready to pick up: READY all the run"
            );
        }
        for d in &self.devices {
            if let Some(b) = &d.breakdowns {
                let _ = writeln!(
                    o,
                    "  {} broke down {} times, DOWN {:.3} s (inside WORKING): availability {}",
                    d.name,
                    b.failures,
                    b.down,
                    pct(b.availability)
                );
            }
        }
        let r = &self.robot;
        let share = |x: f64| {
            if self.sim_time > 0.0 {
                pct(x / self.sim_time)
            } else {
                "-".to_string()
            }
        };
        let rows = [
            ("move empty", r.move_empty),
            ("move holding", r.move_holding),
            ("pickup", r.pickup),
            ("place", r.place),
            ("idle", r.idle),
        ];
        let cells: Vec<String> = rows
            .iter()
            .map(|(_, secs)| format!("{:.3}", nonnegative(*secs)))
            .collect();
        // As wide as the widest figure, whatever its magnitude.
        let sw = cells.iter().map(String::len).max().unwrap_or(0).max(7);
        let _ = writeln!(o, "\n  {:<12} {:>sw$}  {:>7}", "robot", "seconds", "share");
        for ((what, secs), cell) in rows.iter().zip(&cells) {
            let _ = writeln!(o, "  {what:<12} {cell:>sw$}  {:>7}", share(*secs));
        }
        if !self.moves.is_empty() {
            let w = self
                .moves
                .iter()
                .map(|m| m.from.chars().count() + m.to.chars().count() + 4)
                .max()
                .unwrap_or(0)
                .max(4);
            // A copper column only for a cell with motor constants, so that
            // the table of one without them is what it always was.
            let copper = self.copper_per_part_j.is_some();
            let copper_head = if copper { "  copper J" } else { "" };
            let _ = writeln!(
                o,
                "\n  {:<w$}  {:<7}  {:>7}  {:>8}  {:>7}  {:>8}  {:>8}{copper_head}  source",
                "move", "", "count", "mean s", "path m", "effort s", "work J"
            );
            let mut planned = false;
            for m in &self.moves {
                let label = format!("{} -> {}", m.from, m.to);
                let how = if m.holding { "holding" } else { "empty" };
                let effort = m.energy.map_or("-".to_string(), |e| format!("{e:.3}"));
                let work = m.work_j.map_or("-".to_string(), |e| format!("{e:.1}"));
                let losses = match (copper, m.copper_j) {
                    (false, _) => String::new(),
                    (true, Some(c)) => format!("  {c:>8.1}"),
                    (true, None) => format!("  {:>8}", "-"),
                };
                planned |= m.energy.is_some();
                let _ = writeln!(
                    o,
                    "  {label:<w$}  {how:<7}  {:>7}  {:>8.3}  {:>7.3}  {effort:>8}  {work:>8}{losses}  {}",
                    m.count,
                    m.duration,
                    m.path_length,
                    m.source.as_str()
                );
            }
            if planned {
                let _ = writeln!(
                    o,
                    "  effort: the mean over a move of ∫ Σ_i (u_i / u_max,i)² dt, each joint's \
                     torque over its limit, squared (s; a move at full torque on one joint \
                     for 1 s has effort 1)"
                );
                let _ = writeln!(
                    o,
                    "  work: the mean over a move of ∫ Σ_i |u_i q̇_i| dt, the mechanical work \
                     of the joints' motors, braking included (J)"
                );
                if copper {
                    let _ = writeln!(
                        o,
                        "  copper: the mean over a move of ∫ Σ_i R_i (u_i / k_t,i)² dt, the heat in \
                         the windings of the motors whose constants the cell gives (J)"
                    );
                }
            }
            if let (Some(e), Some(c)) = (self.energy_per_part_j, self.copper_per_part_j) {
                let _ = writeln!(
                    o,
                    "  the robot's energy per detail: {e:.1} J, of which {c:.1} J copper losses (every move of the run over the {} delivered)",
                    self.details_completed
                );
            } else if let Some(e) = self.energy_per_part_j {
                let _ = writeln!(
                    o,
                    "  the robot's work per detail: {e:.1} J (every move of the run over the {} delivered)",
                    self.details_completed
                );
            }
        }
        o
    }
}

/// `x`, or 0 when rounding left it an ulp below 0 (never `-0.000`).
fn nonnegative(x: f64) -> f64 {
    x.max(0.0) + 0.0
}

/// Seconds with 3 decimals, and days, hours and minutes beside long ones.
fn seconds(s: f64) -> String {
    match human_duration(s) {
        Some(h) => format!("{s:.3} s ({h})"),
        None => format!("{s:.3} s"),
    }
}
