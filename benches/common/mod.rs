//! What the planner benchmarks share: the mill-lathe example and the moves
//! of its cycle.

pub const CELL: &str = "programs/mill-lathe/mill-lathe.cell.toml";

/// The paper's cycle ([`plan_scenes::EXAMPLE_MOVES`]).
pub use plan_scenes::EXAMPLE_MOVES as MOVES;

/// The scenes of the planning tests (a three-device cell at any joint step,
/// and a wall to go around it).
#[allow(dead_code)] // Each bench binary includes this module; only the plan bench uses the scenes.
#[path = "../../tests/it/plan_scenes.rs"]
pub mod plan_scenes;
