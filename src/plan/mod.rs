//! Layer 2 of the paper: the robot's moves between positions (section 4).
//! Planners know nothing of TORPL: they answer one question, how long the
//! move from one of the cell's positions to another takes, and how the time
//! was found ([`MoveTimeSource`]).
//!
//! Positions are numbered in the cell's order: the devices in line order
//! (index j is `M[j]`), then the extra positions (`parking`, ...).
//!
//! - [`estimate`]: the cell's override table τ_m(i, j) and, for the other
//!   pairs, a trapezoidal-profile estimate from the straight-line distance.
//!   `torpl run` uses the planners below instead of the estimate; the
//!   override table stays.
//! - [`kinematics`], [`scene`], [`path`]: the discrete kinematic model of the
//!   arm, the workscene and the A* collision-free path planner (eq. 34-53).
//! - [`scene_check`]: whether the workscene can be built at all (no bodies
//!   overlapping, none in the robot's base column or below the floor),
//!   checked when a cell is loaded.
//! - [`smooth`], [`dynamics`], [`trajectory`]: path* shortcut and splined
//!   (eq. 54), the arm's dynamics (eq. 55) and the time- or energy-optimal
//!   motion along the path in the phase plane (eq. 56-59).
//! - [`planned`]: the planner of a cell and the move-time source of planned
//!   moves: the path, then the trajectory, whose duration is τ_m.
//! - [`cache`]: the plan cache on disk, which answers a plan made before
//!   with the same inputs.

pub mod cache;
pub mod dynamics;
pub mod estimate;
pub mod kinematics;
pub mod path;
pub mod planned;
pub mod scene;
pub mod scene_check;
pub mod smooth;
pub mod trajectory;

pub use crate::cell::Criterion;
use crate::diag::Diagnostic;
use serde::Serialize;

/// Where a move's time came from (the report's `source`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MoveSource {
    /// The cell's `[[motion.override]]` table: a hand-given τ_m(i, j).
    Override,
    /// The trapezoidal estimate from the effector's straight-line distance
    /// and the cell's `max_speed` and `max_acceleration`.
    Estimate,
    /// A fixed table given by the caller (benchmarks, tests).
    Table,
    /// The planned collision-free path and its optimal trajectory
    /// ([`planned`]): the trajectory's duration under the move's criterion.
    Planned,
}

impl MoveSource {
    pub fn as_str(self) -> &'static str {
        match self {
            MoveSource::Override => "override",
            MoveSource::Estimate => "estimate",
            MoveSource::Table => "table",
            MoveSource::Planned => "planned",
        }
    }
}

/// One move a program asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MoveQuery {
    /// Position indices (see the module documentation).
    pub from: usize,
    pub to: usize,
    pub holding: bool,
    pub criterion: Criterion,
}

/// The answer to a [`MoveQuery`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MoveTime {
    /// τ_m, seconds.
    pub duration: f64,
    /// The effector's path length (m): the planned path, else the straight line.
    pub path_length: f64,
    /// The trajectory's effort ∫ Σ_i (u_i / u_max,i)² dt (s) for a planned
    /// move ([`trajectory::Trajectory::energy`]); `None` where no trajectory
    /// was planned.
    pub energy: Option<f64>,
    /// The trajectory's mechanical work ([`trajectory::Trajectory::work`],
    /// J); `None` where no trajectory was planned.
    pub work: Option<f64>,
    /// The trajectory's copper losses ([`trajectory::Trajectory::copper`],
    /// J); `None` where no trajectory was planned or the cell gives no
    /// motor constants.
    pub copper: Option<f64>,
    pub source: MoveSource,
}

/// A source of move times τ_m(i, j) over a cell's positions. The interpreter
/// asks it for every MOVE it runs; an `Err` (a move that cannot be made) stops
/// the run with that diagnostic at the MOVE.
pub trait MoveTimeSource {
    /// The number of positions the source knows.
    fn positions(&self) -> usize;

    fn move_time(&self, q: MoveQuery) -> Result<MoveTime, Box<Diagnostic>>;

    /// The duration of move `q` when the source has it at hand and asking
    /// [`MoveTimeSource::move_time`] instead would give the same duration
    /// and change nothing (a cell's override, with no planned configuration
    /// to forget); `None` otherwise, and by default. The interpreter asks
    /// this first: it needs the duration alone.
    #[inline]
    fn known_duration(&self, q: MoveQuery) -> Option<f64> {
        let _ = q;
        None
    }

    /// What the report shows for a kind of move after the run (its path
    /// length and source), without making the move: by default the answer
    /// to the query again. A source whose answer depends on the moves before
    /// (the planner follows the robot's configuration) gives its summary of
    /// the moves made; `None` if there is none.
    fn summary(&self, q: MoveQuery) -> Option<MoveTime> {
        self.move_time(q).ok()
    }

    /// A new run begins with the robot at its parking position: a source that
    /// follows the robot from move to move starts again there (and forgets
    /// the moves made). By default nothing to do.
    fn restart(&self) {}
}

impl<T: MoveTimeSource + ?Sized> MoveTimeSource for &T {
    fn positions(&self) -> usize {
        (**self).positions()
    }

    fn move_time(&self, q: MoveQuery) -> Result<MoveTime, Box<Diagnostic>> {
        (**self).move_time(q)
    }

    #[inline]
    fn known_duration(&self, q: MoveQuery) -> Option<f64> {
        (**self).known_duration(q)
    }

    fn summary(&self, q: MoveQuery) -> Option<MoveTime> {
        (**self).summary(q)
    }

    fn restart(&self) {
        (**self).restart()
    }
}
