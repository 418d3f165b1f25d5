//! The interface between a robot model and the line's experimental frame, so
//! that any atomic model can take the generator's place in the coupled model
//! (the paper's generator, eq. 25-33, or a robot driven by a TORPL program).
//!
//! The contract:
//! - A robot is an [`Atomic`] model with input [`RobotInput`] and output
//!   [`RobotOutput`] that also implements [`RobotModel`].
//! - It emits an output at the END of each of its operations (λ comes at the
//!   end of its time advance, eq. 29-33). The output tells what it did during
//!   that time advance: an optional move followed by an optional device
//!   operation, ending at the output's time. The device operation reaches the
//!   device it names (Z_Rj, eq. 31-33); every other device gets e0. Time
//!   between outputs that no output accounts for is robot idle time.
//! - It receives [`RobotInput::Ready`] when a device finishes tooling (C → B),
//!   the one change it does not cause itself. The changes its own operations
//!   cause take effect when the operation ends, that is when it emits them;
//!   it tracks them with [`super::LineView::apply`], the same functions the
//!   devices use. An illegal operation makes the device fail and ends the run.
//! - At equal times, device completions come before the robot's own events
//!   (SELECT puts the devices first); a robot woken by an input that must see
//!   every device change of that instant before it decides should decide in
//!   an internal transition after 0 s.

use super::device::DeviceEvent;
use crate::devs::Atomic;

/// What the line tells a robot: `Ready(j)`, device j finished tooling (C → B).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RobotInput {
    Ready(usize),
}

/// A robot move between two positions (MOVE EMPTY / MOVE HOLDING). Device j's
/// position is position j; a robot's extra positions (such as `parking`)
/// follow the devices' (see [`RobotModel::positions`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Move {
    pub from: usize,
    pub to: usize,
    pub holding: bool,
    /// τ_m(from, to), seconds.
    pub duration: f64,
}

/// A robot operation on a device (PICKUP, PLACE, START).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeviceOp {
    pub event: DeviceEvent,
    pub device: usize,
    /// τ_u or τ_p, seconds; 0 for START.
    pub duration: f64,
}

/// What a robot did in the time advance that ends now: `moved`, then `op`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RobotOutput {
    pub moved: Option<Move>,
    pub op: Option<DeviceOp>,
}

impl RobotOutput {
    /// The seconds the output accounts for.
    pub fn duration(&self) -> f64 {
        self.moved.map_or(0.0, |m| m.duration) + self.op.map_or(0.0, |o| o.duration)
    }
}

/// Robot seconds by activity (TORPL.md section 5, `robot`).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct RobotTimes {
    pub move_empty: f64,
    pub move_holding: f64,
    pub pickup: f64,
    pub place: f64,
    pub idle: f64,
}

impl RobotTimes {
    /// The sum of all five.
    pub fn total(&self) -> f64 {
        self.move_empty + self.move_holding + self.pickup + self.place + self.idle
    }

    /// Adds `seconds` of a move.
    pub fn add_move(&mut self, holding: bool, seconds: f64) {
        if holding {
            self.move_holding += seconds;
        } else {
            self.move_empty += seconds;
        }
    }

    /// Adds `seconds` of a device operation (START takes none).
    pub fn add_op(&mut self, event: DeviceEvent, seconds: f64) {
        match event {
            DeviceEvent::Pickup => self.pickup += seconds,
            DeviceEvent::Place => self.place += seconds,
            DeviceEvent::Start => self.idle += seconds,
        }
    }
}

/// A robot model that can serve the line. See the module documentation.
pub trait RobotModel: Atomic<X = RobotInput, Y = RobotOutput> {
    /// The robot's busy time in its current time advance that no output has
    /// reported yet, `elapsed` seconds after its last transition: what a run
    /// cut at a horizon counts for the operation under way. `idle` is unused.
    fn unreported(&self, s: &Self::S, elapsed: f64) -> RobotTimes;

    /// How many positions the robot moves between, if more than the line's
    /// devices (whose positions are 0..=F; extra positions follow).
    fn positions(&self) -> Option<usize> {
        None
    }

    /// True when the robot will never act again and the run should end now
    /// (its program ended, or stopped at an error).
    fn stopped(&self, s: &Self::S) -> bool {
        let _ = s;
        false
    }
}
