//! The paper's robot model (eq. 25-33), the generator of the experimental
//! frame, with the acceptor's set of serviceable devices (eq. 22-24).
//!
//! In state s_R^1 = (s_a, k, EMPTY) with s_a ≠ ∅ the robot takes the nearest
//! device i = argmin{|k − j| : j ∈ s_a} (ties to the lowest index, eq. 28),
//! moves empty to it and picks its part up (t_a = τ_m(k, i) + τ_u(i), eq. 29;
//! output e2_i, eq. 32); in s_R^2 = (s_a, k, HOLDING) it moves to k + 1 and
//! places the part (t_a = τ_m(k, k+1) + τ_p(k+1), eq. 30; output e1_{k+1},
//! eq. 33), and, for a device with a start signal, STARTs it.
//!
//! The set s_a is computed from the device states at the robot's decision
//! time, the moment it chooses i; it is not revised during the move. A robot
//! that is idle (s_a = ∅) and is told of a completion decides after 0 s, so
//! that every device change at that instant is seen first.

use super::device::{DeviceEvent, DeviceKind, DeviceState, LineView, StartMode};
use super::robot::{DeviceOp, Move, RobotInput, RobotModel, RobotOutput, RobotTimes};
use super::spec::{LineSpec, MoveTimes, SpecError};
use crate::devs::Atomic;

/// The acceptor's set s_a (eq. 24) at one instant: the devices i whose part
/// can go on, s_i = B and s_{i+1} = A, in increasing order.
pub fn acceptor_set(view: &LineView) -> impl Iterator<Item = usize> + '_ {
    (0..view.len().saturating_sub(1))
        .filter(|&i| view.state(i) == DeviceState::Ready && view.state(i + 1) == DeviceState::Free)
}

/// argmin{|k − j| : j ∈ set} with ties to the lowest j (eq. 28, 32).
pub fn nearest(k: usize, set: impl IntoIterator<Item = usize>) -> Option<usize> {
    let mut best: Option<(usize, usize)> = None;
    for j in set {
        let d = k.abs_diff(j);
        if best.is_none_or(|(bd, bj)| d < bd || (d == bd && j < bj)) {
            best = Some((d, j));
        }
    }
    best.map(|(_, j)| j)
}

/// What the generator is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GeneratorPhase {
    /// s_a = ∅ at the last decision: passive until a device completes.
    Idle,
    /// About to decide, after 0 s.
    Deciding,
    /// s_R^1: MOVE EMPTY to `device`, PICKUP there (eq. 29).
    Fetching { device: usize },
    /// s_R^2: MOVE HOLDING from `from` to `from + 1`, PLACE there (eq. 30).
    Delivering { from: usize },
    /// START of `device` after a PLACE, for a device with a start signal.
    Starting { device: usize },
}

/// The generator's state S_R = S_a × POSITIONS × HS (eq. 26), with the
/// effector's state in the phase, the device states it knows of, and σ.
#[derive(Clone, Debug, PartialEq)]
pub struct GeneratorState {
    pub phase: GeneratorPhase,
    /// k, the device at whose position the effector is.
    pub position: usize,
    /// The device states at the robot's knowledge (from which s_a follows).
    pub view: LineView,
    /// Time left in the current phase.
    pub sigma: f64,
    /// The current phase's whole duration.
    pub total: f64,
}

/// The generator model (eq. 25): the line's times, tabulated.
#[derive(Clone, Debug)]
pub struct Generator {
    kinds: Vec<DeviceKind>,
    tooling: Vec<f64>,
    pickup: Vec<f64>,
    place: Vec<f64>,
    /// τ_m(k, i) empty, row-major.
    empty: Vec<f64>,
    /// τ_m(k, k + 1) holding.
    holding: Vec<f64>,
    start: usize,
}

impl Generator {
    /// The generator for `spec` with move times from `moves`, starting at the
    /// feeder's position at time 0.
    pub fn new(spec: &LineSpec, moves: &impl MoveTimes) -> Result<Self, SpecError> {
        spec.validate()?;
        let n = spec.devices();
        let mut empty = Vec::with_capacity(n * n);
        for from in 0..n {
            for to in 0..n {
                empty.push(checked(moves, from, to, false)?);
            }
        }
        let holding = (0..n - 1)
            .map(|k| checked(moves, k, k + 1, true))
            .collect::<Result<_, _>>()?;
        Ok(Generator {
            kinds: spec.kinds().collect(),
            tooling: spec.tooling.clone(),
            pickup: spec.pickup.clone(),
            place: spec.place.clone(),
            empty,
            holding,
            start: 0,
        })
    }

    /// Starts the robot at device `position`'s position instead (clamped to
    /// the line).
    pub fn starting_at(mut self, position: usize) -> Self {
        self.start = position.min(self.kinds.len() - 1);
        self
    }

    #[inline]
    fn empty_move(&self, from: usize, to: usize) -> f64 {
        self.empty[from * self.kinds.len() + to]
    }

    /// δ_R for s_R^1 (eq. 28): choose i from s_a at this instant.
    #[inline]
    fn decide(&self, s: &mut GeneratorState) {
        match nearest(s.position, acceptor_set(&s.view)) {
            None => {
                s.phase = GeneratorPhase::Idle;
                s.sigma = f64::INFINITY;
                s.total = 0.0;
            }
            Some(i) => {
                s.phase = GeneratorPhase::Fetching { device: i };
                s.total = self.empty_move(s.position, i) + self.pickup[i];
                s.sigma = s.total;
            }
        }
    }

    /// After an operation on `device` ends: decide now, unless the operation
    /// made the device complete at this very instant (zero tooling), which
    /// the decision must see first.
    #[inline]
    fn after_op(&self, s: &mut GeneratorState, device: usize) {
        if s.view.state(device) == DeviceState::Working && self.tooling[device] == 0.0 {
            s.phase = GeneratorPhase::Deciding;
            s.sigma = 0.0;
            s.total = 0.0;
        } else {
            self.decide(s);
        }
    }
}

fn checked(
    moves: &impl MoveTimes,
    from: usize,
    to: usize,
    holding: bool,
) -> Result<f64, SpecError> {
    let value = moves.move_time(from, to, holding);
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(SpecError::BadMoveTime {
            from,
            to,
            holding,
            value,
        })
    }
}

impl Atomic for Generator {
    type X = RobotInput;
    type Y = RobotOutput;
    type S = GeneratorState;

    fn initial_state(&self) -> GeneratorState {
        GeneratorState {
            phase: GeneratorPhase::Deciding,
            position: self.start,
            view: LineView::new(self.kinds.iter().copied()),
            sigma: 0.0,
            total: 0.0,
        }
    }

    #[inline]
    fn delta_int(&self, s: &mut GeneratorState) {
        match s.phase {
            GeneratorPhase::Idle | GeneratorPhase::Deciding => self.decide(s),
            GeneratorPhase::Fetching { device } => {
                // The device chosen was READY with a FREE successor, so this
                // cannot fail; if it did, the device fails too and the run ends.
                let _ = s.view.apply(device, DeviceEvent::Pickup);
                s.position = device;
                s.phase = GeneratorPhase::Delivering { from: device };
                s.total = self.holding[device] + self.place[device + 1];
                s.sigma = s.total;
            }
            GeneratorPhase::Delivering { from } => {
                let to = from + 1;
                let _ = s.view.apply(to, DeviceEvent::Place);
                s.position = to;
                if self.kinds[to] == DeviceKind::Machine(StartMode::Signal) {
                    s.phase = GeneratorPhase::Starting { device: to };
                    s.sigma = 0.0;
                    s.total = 0.0;
                } else {
                    self.after_op(s, to);
                }
            }
            GeneratorPhase::Starting { device } => {
                let _ = s.view.apply(device, DeviceEvent::Start);
                self.after_op(s, device);
            }
        }
    }

    #[inline]
    fn delta_ext(&self, s: &mut GeneratorState, elapsed: f64, x: &RobotInput) {
        let RobotInput::Ready(j) = *x;
        if j < s.view.len() {
            s.view.complete(j);
        }
        if s.phase == GeneratorPhase::Idle {
            s.phase = GeneratorPhase::Deciding;
            s.sigma = 0.0;
            s.total = 0.0;
        } else {
            s.sigma -= elapsed;
        }
    }

    #[inline]
    fn lambda(&self, s: &GeneratorState) -> Option<RobotOutput> {
        let k = s.position;
        let (moved, op) = match s.phase {
            GeneratorPhase::Idle | GeneratorPhase::Deciding => return None,
            GeneratorPhase::Fetching { device } => {
                let duration = self.empty_move(k, device);
                let moved = (device != k || duration > 0.0).then_some(Move {
                    from: k,
                    to: device,
                    holding: false,
                    duration,
                });
                (
                    moved,
                    DeviceOp {
                        event: DeviceEvent::Pickup,
                        device,
                        duration: self.pickup[device],
                    },
                )
            }
            GeneratorPhase::Delivering { from } => {
                let moved = Move {
                    from,
                    to: from + 1,
                    holding: true,
                    duration: self.holding[from],
                };
                (
                    Some(moved),
                    DeviceOp {
                        event: DeviceEvent::Place,
                        device: from + 1,
                        duration: self.place[from + 1],
                    },
                )
            }
            GeneratorPhase::Starting { device } => (
                None,
                DeviceOp {
                    event: DeviceEvent::Start,
                    device,
                    duration: 0.0,
                },
            ),
        };
        Some(RobotOutput {
            moved,
            op: Some(op),
        })
    }

    #[inline]
    fn ta(&self, s: &GeneratorState) -> f64 {
        s.sigma
    }
}

impl RobotModel for Generator {
    fn unreported(&self, s: &GeneratorState, elapsed: f64) -> RobotTimes {
        let done = (s.total - s.sigma + elapsed).clamp(0.0, s.total);
        let mut t = RobotTimes::default();
        match s.phase {
            GeneratorPhase::Fetching { device } => {
                let m = self.empty_move(s.position, device);
                t.move_empty = done.min(m);
                t.pickup = done - t.move_empty;
            }
            GeneratorPhase::Delivering { from } => {
                let m = self.holding[from];
                t.move_holding = done.min(m);
                t.place = done - t.move_holding;
            }
            _ => {}
        }
        t
    }
}
