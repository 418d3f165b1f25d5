//! The scenes of the planning tests, shared with the planning benchmark
//! (`benches/plan.rs` includes this file): a cell of three devices around the
//! mill-lathe arm at any joint step, and a wall to go around.

/// A cell of three devices around a 3-joint arm (links 0.7 m and 0.6 m, the
/// shoulder 0.5 m up): I at yaw -90 deg, A at +90 deg, O at 180 deg, each
/// 0.9 m out at 0.8 m high, with no bodies; `extra` is appended (obstacles,
/// positions), `parking` is where the robot starts, `step` the joint step in
/// degrees. The goal tolerance is the grid's own terminal tolerance (half a
/// joint step's sweep, 1.6 m × the step in radians for these links), so that
/// at every step a move ends where the grid's nearest configuration is.
pub fn cell_text(step: f64, parking: &str, extra: &str) -> String {
    let tolerance = 0.5 * step.to_radians() * (1.3 + 1.3 + 0.6);
    format!(
        r#"
name = "plan-test"
[[part]]
name = "p"
mass = 1
size = [0.08, 0.08, 0.12]
[[device]]
name = "I"
kind = "feeder"
position = [0.0, -0.9, 0.8]
[[device]]
name = "A"
kind = "machine"
position = [0.0, 0.9, 0.8]
tooling_time = 60
[[device]]
name = "O"
kind = "output"
position = [-0.9, 0.0, 0.8]
[[position]]
name = "parking"
position = [0.3, 0.0, 1.3]
[[position]]
name = "E"
position = [0.9, 0.0, 0.8]
[motion]
goal_tolerance = {tolerance}
{extra}
[robot]
base_height = 0.5
link_radius = 0.04
pickup_time = 1
place_time = 1
parking = "{parking}"
[[robot.joint]]
min_deg = -180
max_deg = 180
step_deg = {step}
torque_max = 100
[[robot.joint]]
min_deg = -30
max_deg = 80
step_deg = {step}
torque_max = 200
[[robot.joint]]
min_deg = -160
max_deg = 160
step_deg = {step}
torque_max = 100
[[robot.link]]
length = 0.7
mass = 8
[[robot.link]]
length = 0.6
mass = 5
"#
    )
}

/// A wall across the straight line from A (yaw 90 deg) to E (yaw 0 deg):
/// 0.1 m thick, from 0.35 m to 1.15 m out along yaw 45 deg, 2 m high (the arm
/// reaches 1.8 m).
pub const WALL: &str = r#"
[[obstacle]]
name = "wall"
[[obstacle.body]]
box = [0.1, 0.8, 2.0]
at = [0.53, 0.53, 1.0]
rpy_deg = [0, 0, -45]
"#;

/// The mill-lathe example's cycle: parking -> I, then I -> A holding, A -> B
/// empty and holding, B -> O holding, O -> A, A -> I, B -> I and O -> I empty
/// (the last two the long swings back across the line).
pub const EXAMPLE_MOVES: &[(&str, &str, bool)] = &[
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
