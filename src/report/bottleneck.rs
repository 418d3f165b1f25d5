//! The bottleneck of a run (the report's `bottleneck`): which resource binds
//! the cycle, the robot, a machine, or neither alone (a cycle of waits), and
//! by how much.
//!
//! Each resource's demand per delivered part is set against the run's cycle
//! time (the mean interval between deliveries over its second half):
//!
//! - the robot's share is its utilisation, the fraction of the run it spent
//!   moving, picking up and placing;
//! - machine M_i's share is its tooling τ_i (with its start and signal
//!   latencies, which lengthen its WORKING alike) plus the robot's least
//!   unload/reload window, over the cycle time. The window is the bound of
//!   the 1-unit-cycle model that `torpl synth` uses
//!   ([`crate::synth::cycles::reload_window`]): unload M_i and carry the part
//!   on, get back, fetch the next part and place it, with the run's own mean
//!   move times. A machine cannot take a new part sooner, whatever the
//!   robot's order.
//!
//! The resource with the largest share binds the cycle when that share is at
//! least [`BINDS`]: it is busy (or being served) for all of every cycle.
//! Below that no single resource explains the cycle: the robot and the
//! machines wait for each other in turn (a cycle of waits, set by the
//! program's order), and the resource named is the most loaded one.

use crate::line::bound::reload_window;
use crate::line::{Report, RobotTimes};
use serde::Serialize;

/// The share from which a resource binds the cycle alone.
pub const BINDS: f64 = 0.98;

/// What binds the cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    Robot,
    Machine,
    /// No resource alone: a cycle of waits of the robot and the machines.
    Waits,
}

/// The bottleneck of a run (see the module).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Bottleneck {
    /// The robot's name (`robot`) or the machine's; for [`Kind::Waits`], the
    /// most loaded resource.
    pub resource: String,
    pub kind: Kind,
    /// The resource's demand as a fraction of the cycle time.
    pub share: f64,
    /// The robot's busy fraction of the run.
    pub robot_utilisation: f64,
    /// For a machine: its tooling time τ_i with its start and signal
    /// latencies (s).
    pub tooling: Option<f64>,
    /// For a machine: the robot's least unload/reload window (s).
    pub reload_window: Option<f64>,
}

/// The plain data the bottleneck is found from.
pub struct Line<'a> {
    /// τ_i (with the machine's start and signal latencies), τ_u, τ_p per
    /// device, feeder first, output last.
    pub tooling: &'a [f64],
    pub pickup: &'a [f64],
    pub place: &'a [f64],
    /// The names of the devices.
    pub names: &'a [String],
}

/// The robot's busy fraction of `sim_time`.
pub fn utilisation(robot: &RobotTimes, sim_time: f64) -> f64 {
    if sim_time > 0.0 {
        ((robot.total() - robot.idle) / sim_time).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// The bottleneck of the run `report` on `line`; `None` without a cycle time.
pub fn of(line: &Line, report: &Report) -> Option<Bottleneck> {
    let cycle = report.cycle_time.filter(|&c| c > 0.0)?;
    let k = line.tooling.len();
    let robot_utilisation = utilisation(&report.robot, report.sim_time);
    let mut best = Bottleneck {
        resource: "robot".to_string(),
        kind: Kind::Robot,
        share: robot_utilisation,
        robot_utilisation,
        tooling: None,
        reload_window: None,
    };
    if k >= 3 {
        // The run's mean move times; a move it never made is unknown.
        let mut empty = vec![f64::INFINITY; k * k];
        let mut holding = vec![f64::INFINITY; k * k];
        for m in &report.moves {
            if m.from < k && m.to < k {
                let t = if m.holding { &mut holding } else { &mut empty };
                t[m.from * k + m.to] = m.duration;
            }
        }
        let work: Vec<f64> = (0..k - 1)
            .map(|i| line.pickup[i] + holding[i * k + i + 1] + line.place[i + 1])
            .collect();
        let empty_move = |a: usize, b: usize| if a == b { 0.0 } else { empty[a * k + b] };
        for i in 1..k - 1 {
            let window = reload_window(&work, empty_move, i);
            let share = (line.tooling[i] + window) / cycle;
            if window.is_finite() && share > best.share {
                best = Bottleneck {
                    resource: line
                        .names
                        .get(i)
                        .cloned()
                        .unwrap_or_else(|| format!("M[{i}]")),
                    kind: Kind::Machine,
                    share,
                    robot_utilisation,
                    tooling: Some(line.tooling[i]),
                    reload_window: Some(window),
                };
            }
        }
    }
    if best.share < BINDS {
        best.kind = Kind::Waits;
    }
    Some(best)
}

impl Bottleneck {
    /// One line for a person: what binds and why.
    pub fn sentence(&self) -> String {
        let pct = |x: f64| format!("{:.1} %", 100.0 * x);
        let demand = match (self.tooling, self.reload_window) {
            (Some(t), Some(w)) => format!(
                "its tooling {t:.3} s and the robot's least unload/reload window {w:.3} s take {} of the cycle",
                pct(self.share)
            ),
            _ => format!("it is busy {} of the run", pct(self.robot_utilisation)),
        };
        let what = match self.tooling {
            Some(_) => format!("the machine {}", self.resource),
            None => "the robot".to_string(),
        };
        match self.kind {
            Kind::Robot | Kind::Machine => format!("{what}: {demand}"),
            Kind::Waits => format!(
                "no resource alone, a cycle of waits (the robot and the machines wait for each \
                 other in the program's order); the most loaded is {what}: {demand}; the robot \
                 is busy {} of the run",
                pct(self.robot_utilisation)
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::line::{Generator, LineSpec, MoveMatrix, simulate_generator};

    fn names(k: usize) -> Vec<String> {
        (0..k).map(|j| format!("D{j}")).collect()
    }

    fn run(tooling: Vec<f64>, mv: f64) -> Option<Bottleneck> {
        let k = tooling.len();
        let spec = LineSpec::new(tooling.clone(), vec![1.0; k], vec![1.0; k]);
        let m = vec![mv; k * k];
        let moves = MoveMatrix::new(k, m.clone(), m).expect("square matrices");
        assert!(Generator::new(&spec, &moves).is_ok());
        let report =
            simulate_generator(&spec, &moves, crate::line::Stop::Parts(40)).expect("a valid line");
        let n = names(k);
        of(
            &Line {
                tooling: &spec.tooling,
                pickup: &spec.pickup,
                place: &spec.place,
                names: &n,
            },
            &report,
        )
    }

    #[test]
    fn a_long_tooling_time_names_its_machine() {
        let b = run(vec![0.0, 5.0, 400.0, 0.0], 2.0).expect("a cycle time");
        assert_eq!((b.resource.as_str(), b.kind), ("D2", Kind::Machine));
        assert_eq!(b.tooling, Some(400.0));
        assert!(b.share >= BINDS && b.share <= 1.0 + 1e-9, "{}", b.share);
        assert!(b.robot_utilisation < 0.2, "{}", b.robot_utilisation);
    }

    #[test]
    fn short_tooling_and_long_moves_name_the_robot() {
        let b = run(vec![0.0, 0.5, 0.5, 0.0], 30.0).expect("a cycle time");
        assert_eq!((b.resource.as_str(), b.kind), ("robot", Kind::Robot));
        assert!(b.share >= BINDS, "{}", b.share);
    }
}
