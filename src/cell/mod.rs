//! The cell file (`*.cell.toml`): the line, its geometry and the robot (TORPL.md
//! sections 1 and 1a), loaded and validated.
//!
//! Loading goes in three steps, so that every problem of a file is a diagnostic
//! with a span on the TOML text:
//!
//! 1. the text is parsed as TOML (`toml::de::DeTable`, with recovery: every
//!    syntax error is reported, E0801);
//! 2. keys the format does not define are reported and dropped (E0802, with the
//!    allowed keys and a did-you-mean), then the table is deserialised with serde
//!    into the raw layer ([`raw`]), whose fields are `toml::Spanned` and almost
//!    all optional: a value of the wrong type stops here (E0803);
//! 3. the raw layer is validated into the typed [`Cell`] ([`validate`]), which
//!    collects every problem: missing keys, ranges, names, line order, the
//!    robot's shape.
//!
//! The format is documented key by key in `book/src/cell-file.md`.

pub mod dist;
mod raw;
pub mod ring;
mod validate;

#[cfg(test)]
mod tests;

use crate::diag::{Code, Diagnostic, FileId, Files, Span};
pub use dist::Dist;
use serde::Serialize;

/// Cell files larger than this are refused before they are parsed (E0809): a
/// parsed TOML document takes about a hundred times its text in memory.
pub const MAX_FILE_BYTES: usize = 1 << 20;
/// At most this many devices in a line (E0809).
pub const MAX_DEVICES: usize = 1000;
/// At most this many extra positions (E0809).
pub const MAX_POSITIONS: usize = 1000;
/// At most this many obstacles (E0809).
pub const MAX_OBSTACLES: usize = 1000;
/// At most this many part types (E0809).
pub const MAX_PARTS: usize = 1000;
/// At most this many bodies per device or obstacle (E0809).
pub const MAX_BODIES: usize = 1000;
/// At most this many vertices per convex body (E0809).
pub const MAX_VERTICES: usize = 10_000;
/// At most this many joints (E0809).
pub const MAX_JOINTS: usize = 16;
/// At most this many observed durations in one `empirical` distribution (E0809).
pub const MAX_EMPIRICAL: usize = 100_000;
/// At most this many move-time overrides (E0809).
pub const MAX_OVERRIDES: usize = 10_000;
/// A joint's range holds at most this many steps: `(max - min) / step` (E0803).
pub const MAX_JOINT_STEPS: f64 = 100_000.0;
/// How far from the robot's base any coordinate may lie, and how long any
/// length may be, in metres: a workcell is not a kilometre wide, and the
/// planner's grids and searches are sized by these numbers.
pub const MAX_METRES: f64 = 100.0;
/// At most this many diagnostics are reported for one file; the last one says
/// how many more there were.
pub const MAX_DIAGNOSTICS: usize = 100;

/// What a device does in the line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DeviceKind {
    /// `M[0]`: the feeder conveyor, always holding a part.
    Feeder,
    /// `M[1..N]`: a workcell, one operation with a tooling time.
    Machine,
    /// `M[N+1]` = `M[F]`: the output conveyor, always free.
    Output,
}

impl DeviceKind {
    /// The word the cell file uses for the kind.
    pub fn as_str(self) -> &'static str {
        match self {
            DeviceKind::Feeder => "feeder",
            DeviceKind::Machine => "machine",
            DeviceKind::Output => "output",
        }
    }
}

/// When a machine starts tooling (TORPL.md section 2, `START`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum StartMode {
    /// Tooling begins when a part is placed on the machine (the paper's model).
    #[default]
    Place,
    /// Tooling begins at the `START` signal after the place.
    Signal,
}

/// One device of the line.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Device {
    pub name: String,
    pub kind: DeviceKind,
    /// Where a part is placed on or picked from the device, in the base frame E0 (m).
    pub position: [f64; 3],
    /// tau_i (s); 0 for the feeder and the output.
    pub tooling_time: f64,
    /// tau_u at this device (s): the device's override, else the robot's default.
    pub pickup_time: f64,
    /// tau_p at this device (s): the device's override, else the robot's default.
    pub place_time: f64,
    /// Always [`StartMode::Place`] for the feeder and the output.
    pub start: StartMode,
    /// The distribution of τ_i when it varies; `tooling_time` is then its
    /// nominal value ([`Dist::nominal`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tooling_dist: Option<Dist>,
    /// The distribution of τ_u at this device when it varies.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pickup_dist: Option<Dist>,
    /// The distribution of τ_p at this device when it varies.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub place_dist: Option<Dist>,
    /// A machine's breakdowns, if it has any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<Breakdown>,
    /// Its signal and gripper delays: its own, else the robot's defaults
    /// (a latency is 0 on the feeder and the output).
    #[serde(skip_serializing_if = "Delays::is_none")]
    pub delays: Delays,
    pub bodies: Vec<Body>,
}

/// A delay of the signals or the gripper (s): its nominal value, and its
/// distribution when it varies.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Delay {
    pub seconds: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dist: Option<Dist>,
}

impl Delay {
    /// True for a fixed delay of 0 s.
    pub fn is_none(&self) -> bool {
        self.seconds == 0.0 && self.dist.is_none()
    }
}

/// The delays the paper's model leaves out (issue 15). None changes a
/// device's states or their order, only when the robot observes them:
/// `signal_latency` and `start_latency` lengthen the machine's WORKING (C)
/// at its end and its start, `grip_time` and `confirm_time` lengthen
/// PICKUP, `release_time` lengthens PLACE.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Delays {
    /// From a machine finishing its tooling to the robot seeing it READY.
    #[serde(skip_serializing_if = "Delay::is_none")]
    pub signal_latency: Delay,
    /// From the event that starts a machine (PLACE, or START under
    /// `start = "signal"`) to its tooling.
    #[serde(skip_serializing_if = "Delay::is_none")]
    pub start_latency: Delay,
    /// The gripper closing, added to every PICKUP.
    #[serde(skip_serializing_if = "Delay::is_none")]
    pub grip_time: Delay,
    /// The gripper opening, added to every PLACE.
    #[serde(skip_serializing_if = "Delay::is_none")]
    pub release_time: Delay,
    /// The gripper sensor's dwell after a PICKUP before the part counts as
    /// held, added to every PICKUP.
    #[serde(skip_serializing_if = "Delay::is_none")]
    pub confirm_time: Delay,
}

impl Delays {
    /// True when every delay is a fixed 0 s.
    pub fn is_none(&self) -> bool {
        self.all().iter().all(|d| d.is_none())
    }

    /// True when some delay is a distribution.
    pub fn varies(&self) -> bool {
        self.all().iter().any(|d| d.dist.is_some())
    }

    /// The five delays, in the order of the fields.
    pub fn all(&self) -> [&Delay; 5] {
        [
            &self.signal_latency,
            &self.start_latency,
            &self.grip_time,
            &self.release_time,
            &self.confirm_time,
        ]
    }
}

/// A machine's breakdowns (issue 15): operation-dependent, its time to
/// failure counts only while it is WORKING, and a failure lengthens the
/// tooling under way by the repair time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Breakdown {
    /// The mean WORKING time between failures (s).
    pub mtbf: f64,
    /// The WORKING time to the next failure: exponential with mean `mtbf`
    /// when `mtbf` is a number, else the distribution given.
    pub time_to_failure: Dist,
    /// The mean repair time (s).
    pub mttr: f64,
    /// The repair time's distribution; `None`: always `mttr`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub repair: Option<Dist>,
}

/// An extra named position, such as `parking`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Position {
    pub name: String,
    /// In the base frame E0 (m).
    pub position: [f64; 3],
}

/// Something in the work scene that is not a device.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Obstacle {
    pub name: String,
    /// At least one.
    pub bodies: Vec<Body>,
}

/// The solid of a body, in the body's own frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    /// A box centred on the frame's origin, its edges along the frame's axes;
    /// `size` holds the full extents (m).
    Box { size: [f64; 3] },
    /// The convex hull of at least 4 points, not all in one plane (m).
    Convex { points: Vec<[f64; 3]> },
}

/// One solid with its place in the scene.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Body {
    pub shape: Shape,
    /// H_0i of eq. 34: the body's frame in the base frame E0.
    pub pose: Pose,
}

/// A rigid transformation: first rotate (roll about x, then pitch about y, then
/// yaw about z, all about the fixed axes), then translate.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Pose {
    /// The frame's origin in E0 (m).
    pub translation: [f64; 3],
    /// Roll, pitch, yaw (rad), about the fixed x, y and z axes.
    pub rpy: [f64; 3],
}

/// A part type the robot can hold.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Part {
    pub name: String,
    /// kg; the payload at the effector while HOLDING.
    pub mass: f64,
    /// Full extents of the box the part is taken to be, held at the effector (m).
    pub size: [f64; 3],
}

/// The robot arm (eq. 35-48, TORPL.md section 1a).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Robot {
    /// Height of the base joint P1 above the origin of E0 (m).
    pub base_height: f64,
    /// Radius of the links for collision checks (m).
    pub link_radius: f64,
    /// `clearance` (m, 0 by default): the least distance the planned motion
    /// keeps between the arm (its links and the held part) and every body of
    /// the scene, at every instant of an edge, not only at grid points.
    pub clearance: f64,
    /// Default tau_u (s).
    pub pickup_time: f64,
    /// Default tau_p (s).
    pub place_time: f64,
    /// The distribution of the default tau_u when it varies.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pickup_dist: Option<Dist>,
    /// The distribution of the default tau_p when it varies.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub place_dist: Option<Dist>,
    /// The default signal and gripper delays of every device.
    #[serde(skip_serializing_if = "Delays::is_none")]
    pub delays: Delays,
    /// The device or position where the robot starts.
    pub parking: String,
    /// n >= 2 joints: joint 1 turns the arm plane about z, the others turn links
    /// inside the arm plane.
    pub joints: Vec<Joint>,
    /// n - 1 links; link i is moved by joint i + 1.
    pub links: Vec<Link>,
}

/// One joint of the arm. Angles in radians.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Joint {
    pub min: f64,
    pub max: f64,
    /// The discretisation step dq_i of the path planner (rad).
    pub step: f64,
    /// The largest torque the joint's actuator gives (N m).
    pub torque_max: f64,
    /// Viscous friction (N m s/rad).
    pub friction: f64,
    /// Largest joint speed (rad/s), if limited.
    pub velocity_max: Option<f64>,
    /// Rotor inertia about the joint's axis (kg m^2).
    pub rotor_inertia: f64,
    /// The joint's motor, if the cell gives its constants: for the copper
    /// losses of a motion.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motor: Option<Motor>,
}

/// A joint's motor as the joint sees it, for the copper losses
/// R i² = R (u / k_t)² of a joint torque u.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Motor {
    /// The torque constant seen at the joint (N m/A): the motor's constant
    /// times the gear ratio, so that the current is u / k_t.
    pub k_t: f64,
    /// The winding's resistance (Ω).
    pub winding_resistance: f64,
}

impl Motor {
    /// R / k_t² (W per (N m)²): the copper loss of a joint torque u is this
    /// times u².
    pub fn loss_per_torque_squared(&self) -> f64 {
        self.winding_resistance / (self.k_t * self.k_t)
    }
}

/// One link of the arm.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Link {
    /// m
    pub length: f64,
    /// kg
    pub mass: f64,
    /// Where the centre of mass lies, as a fraction of the length from the
    /// link's joint (1.0: at the link's far end).
    pub com: f64,
    /// Inertia about the centre of mass (kg m^2).
    pub inertia: f64,
}

/// What a planned move minimises.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Criterion {
    #[default]
    Time,
    Energy,
}

/// Motion defaults.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Motion {
    pub criterion: Criterion,
    /// `goal_tolerance` (m): how far from a position the effector may end a
    /// move; `None` (not stated): what a 1-degree grid allows
    /// (`Arm::tolerance_at_one_degree` of the path planner).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub goal_tolerance: Option<f64>,
    /// The effector's largest speed, for quick estimates (m/s).
    pub max_speed: f64,
    /// The effector's largest acceleration, for quick estimates (m/s^2).
    pub max_acceleration: f64,
    /// w of the path planner's weighted A*: a path costs at most w times the
    /// grid's shortest (1: A*, the shortest).
    pub search_weight: f64,
    pub overrides: Vec<MoveOverride>,
}

impl Default for Motion {
    fn default() -> Motion {
        Motion {
            criterion: Criterion::Time,
            goal_tolerance: None,
            max_speed: 1.0,
            max_acceleration: 2.0,
            search_weight: crate::cell::DEFAULT_SEARCH_WEIGHT,
            overrides: Vec::new(),
        }
    }
}

/// The default `motion.search_weight`: see `plan::path::PLANNER_WEIGHT`,
/// which is this value.
pub const DEFAULT_SEARCH_WEIGHT: f64 = 1.5;

/// The largest `motion.search_weight`: beyond it the bound says nothing.
pub const MAX_SEARCH_WEIGHT: f64 = 10.0;

/// A hand-given move time tau_m(from, to): the move is not planned.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MoveOverride {
    pub from: String,
    pub to: String,
    /// `Some(true)`: only moves HOLDING a part; `Some(false)`: only EMPTY moves;
    /// `None`: both.
    pub holding: Option<bool>,
    /// s; the nominal value when the time varies.
    pub time: f64,
    /// The distribution of the move's time when it varies.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_dist: Option<Dist>,
}

/// Where things are defined in the cell file, for diagnostics of later layers.
/// Each vector is parallel to the [`Cell`]'s vector of the same name.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CellSpans {
    /// The value of each device's `name`.
    pub devices: Vec<Span>,
    /// The value of each device's `position`.
    pub device_positions: Vec<Span>,
    /// The value of each extra position's `name`.
    pub positions: Vec<Span>,
    /// The value of each extra position's `position`.
    pub position_values: Vec<Span>,
    /// The value of each obstacle's `name`.
    pub obstacles: Vec<Span>,
    /// Where each body of each device is placed: its `at` value, else its
    /// `[[device.body]]` table.
    pub device_bodies: Vec<Vec<Span>>,
    /// The same for each obstacle's bodies.
    pub obstacle_bodies: Vec<Vec<Span>>,
    /// The value of each part's `name`.
    pub parts: Vec<Span>,
    /// Each `[[robot.joint]]` table.
    pub joints: Vec<Span>,
    /// Each `[[robot.link]]` table.
    pub links: Vec<Span>,
    /// Each `[[motion.override]]` table.
    pub overrides: Vec<Span>,
    /// The `[robot]` table.
    pub robot: Span,
    /// The value of `robot.base_height` (the `[robot]` table if it is missing).
    pub base_height: Span,
    /// The value of `robot.parking`.
    pub parking: Span,
}

/// A validated cell: one line, its work scene and its robot.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Cell {
    pub name: String,
    /// In line order: the feeder, the machines, the output.
    pub devices: Vec<Device>,
    /// Extra named positions.
    pub positions: Vec<Position>,
    pub obstacles: Vec<Obstacle>,
    /// At least one.
    pub parts: Vec<Part>,
    pub robot: Robot,
    pub motion: Motion,
    #[serde(skip)]
    pub spans: CellSpans,
    /// What the validator warns about in a cell that loads (W-codes): the
    /// commands show them with their own diagnostics.
    #[serde(skip)]
    pub warnings: Vec<Diagnostic>,
}

impl Cell {
    /// True when some duration of the cell is a distribution.
    pub fn varies(&self) -> bool {
        self.devices.iter().any(|d| {
            d.tooling_dist.is_some()
                || d.pickup_dist.is_some()
                || d.place_dist.is_some()
                || d.failure.is_some()
                || d.delays.varies()
        }) || self.motion.overrides.iter().any(|o| o.time_dist.is_some())
    }

    /// N: the number of machines (devices other than the feeder and the output).
    pub fn machines(&self) -> usize {
        self.devices.len().saturating_sub(2)
    }

    /// The device's index in line order: 0 for the feeder, 1..=N the machines,
    /// N + 1 the output.
    pub fn device_index(&self, name: &str) -> Option<usize> {
        self.devices.iter().position(|d| d.name == name)
    }

    /// The device called `name`.
    pub fn device(&self, name: &str) -> Option<&Device> {
        self.devices.iter().find(|d| d.name == name)
    }

    /// The position of a device or of an extra position (E0, m).
    pub fn position(&self, name: &str) -> Option<[f64; 3]> {
        self.device(name).map(|d| d.position).or_else(|| {
            self.positions
                .iter()
                .find(|p| p.name == name)
                .map(|p| p.position)
        })
    }

    /// Every name that stands for a position: the devices in line order, then
    /// the extra positions.
    pub fn position_names(&self) -> impl Iterator<Item = &str> {
        self.devices
            .iter()
            .map(|d| d.name.as_str())
            .chain(self.positions.iter().map(|p| p.name.as_str()))
    }

    /// The part type called `name`.
    pub fn part(&self, name: &str) -> Option<&Part> {
        self.parts.iter().find(|p| p.name == name)
    }

    /// The hand-given time of the move from `from` to `to` (in that direction),
    /// EMPTY or `holding` a part, if the cell overrides it.
    pub fn move_override(&self, from: &str, to: &str, holding: bool) -> Option<f64> {
        self.motion
            .overrides
            .iter()
            .find(|o| o.from == from && o.to == to && o.holding.is_none_or(|h| h == holding))
            .map(|o| o.time)
    }

    /// The span of device `i`'s name in the cell file (an empty span if there is
    /// no device `i`).
    pub fn device_span(&self, i: usize) -> Span {
        self.spans.devices.get(i).copied().unwrap_or_default()
    }

    /// The span of device `i`'s `position` value (an empty span if there is no
    /// device `i`).
    pub fn device_position_span(&self, i: usize) -> Span {
        self.spans
            .device_positions
            .get(i)
            .copied()
            .unwrap_or_default()
    }

    /// The span of extra position `i`'s name (an empty span if there is no
    /// position `i`).
    pub fn position_span(&self, i: usize) -> Span {
        self.spans.positions.get(i).copied().unwrap_or_default()
    }

    /// The span of extra position `i`'s `position` value (an empty span if there
    /// is no position `i`).
    pub fn position_value_span(&self, i: usize) -> Span {
        self.spans
            .position_values
            .get(i)
            .copied()
            .unwrap_or_default()
    }

    /// The span of the name that defines `name` as a device or an extra
    /// position.
    pub fn position_name_span(&self, name: &str) -> Option<Span> {
        if let Some(i) = self.device_index(name) {
            return Some(self.device_span(i));
        }
        let i = self.positions.iter().position(|p| p.name == name)?;
        Some(self.position_span(i))
    }
}

/// Parses and validates the text of a cell file. On failure, every problem
/// found, in file order (at most [`MAX_DIAGNOSTICS`]).
pub fn parse(file: FileId, text: &str) -> Result<Cell, Vec<Diagnostic>> {
    if text.len() > MAX_FILE_BYTES {
        return Err(vec![too_large(file, text.len())]);
    }
    let mut diagnostics = Vec::new();
    let cell = raw::parse(file, text, &mut diagnostics)
        .map(|raw| validate::validate(file, text, raw, &mut diagnostics));
    match cell {
        // The validator builds a cell even from wrong values; it counts only
        // if no error was reported. Warnings travel with it.
        Some(mut cell) if !diagnostics.iter().any(Diagnostic::is_error) => {
            cell.warnings = finish(diagnostics);
            Ok(cell)
        }
        _ => Err(finish(diagnostics)),
    }
}

/// Reads the cell file at `path`, adds it to `files` and parses it. The file
/// gets a [`FileId`] even if it cannot be read (with empty text; E0001), is too
/// large (E0809) or is not UTF-8 (E0002, with its text decoded lossily).
pub fn load(files: &mut Files, path: &str) -> Result<(Cell, FileId), Vec<Diagnostic>> {
    use std::io::Read;

    let mut bytes = Vec::new();
    let read = std::fs::File::open(path)
        .and_then(|f| f.take(MAX_FILE_BYTES as u64 + 1).read_to_end(&mut bytes));
    if let Err(e) = read {
        let file = files.add(path, "");
        let d = Diagnostic::new(
            Code::E0001,
            file,
            Span::new(0, 0),
            format!("cannot read `{path}`: {e}"),
        );
        return Err(vec![d]);
    }
    if bytes.len() > MAX_FILE_BYTES {
        let file = files.add(path, "");
        let size = std::fs::metadata(path).map_or(bytes.len(), |m| m.len() as usize);
        return Err(vec![too_large(file, size)]);
    }
    match String::from_utf8(bytes) {
        Ok(text) => {
            let file = files.add(path, text);
            parse(file, &files.get(file).text).map(|cell| (cell, file))
        }
        Err(e) => {
            let at = e.utf8_error().valid_up_to();
            let text = String::from_utf8_lossy(e.as_bytes()).into_owned();
            let file = files.add(path, text);
            let d = Diagnostic::new(
                Code::E0002,
                file,
                // The lossy text equals the bytes up to the first invalid sequence,
                // which becomes one U+FFFD (3 bytes).
                Span::new(at, at + 3),
                format!("`{path}` is not valid UTF-8 (byte {at})"),
            )
            .note("cell files are TOML, which is UTF-8");
            Err(vec![d])
        }
    }
}

fn too_large(file: FileId, size: usize) -> Diagnostic {
    Diagnostic::new(
        Code::E0809,
        file,
        Span::new(0, 0),
        format!(
            "the cell file is {size} bytes; a cell file is at most {MAX_FILE_BYTES} bytes (1 MiB)"
        ),
    )
}

/// Sorts diagnostics into file order and caps their number.
fn finish(mut diagnostics: Vec<Diagnostic>) -> Vec<Diagnostic> {
    diagnostics.sort_by_key(|d| (d.loc.span.start, d.loc.span.end));
    if diagnostics.len() > MAX_DIAGNOSTICS {
        let more = diagnostics.len() - MAX_DIAGNOSTICS;
        diagnostics.truncate(MAX_DIAGNOSTICS);
        if let Some(last) = diagnostics.last_mut() {
            last.notes
                .push(format!("{more} more problems in this file are not shown"));
        }
    }
    diagnostics
}
