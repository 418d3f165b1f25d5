//! What the planner benchmarks share: the mill-lathe example and the moves
//! of its cycle.

pub const CELL: &str = "programs/mill-lathe/mill-lathe.cell.toml";

/// The paper's cycle: parking -> I, then I -> A holding, A -> B empty and
/// holding, B -> O holding, O -> A, A -> I, B -> I and O -> I empty (the last
/// two the long swings back across the line).
pub const MOVES: &[(&str, &str, bool)] = &[
    ("parking", "I", false),
    ("I", "A", true),
    ("A", "B", false),
    ("A", "B", true),
    ("B", "O", true),
    ("O", "A", false),
    ("A", "I", false),
    ("B", "I", false),
    ("O", "I", false),
];

/// The scenes of the planning tests (a three-device cell at any joint step,
/// and a wall to go around it).
#[allow(dead_code)] // Each bench binary includes this module; only the plan bench uses the scenes.
#[path = "../../tests/it/plan_scenes.rs"]
pub mod plan_scenes;
