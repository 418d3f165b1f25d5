//! Planned moves: the [`Planner`] of one cell (its workscene, its arm and the
//! A* search of [`super::path`]) and [`PlannedMoves`], the move-time source of
//! `torpl run` that plans each move and caches it.
//!
//! Start configurations (eq. 49, c_init = the previous move's c_final): the
//! robot starts in the parking configuration c_park: among the collision-free
//! grid configurations within ε of the parking position, the elbow-up one
//! (its inner joint points P_3..P_n highest), then the nearest, then the
//! lowest joint angles (joint 1 at -180 deg rather than +180); every move then
//! starts where the previous one ended. A move from a position the robot has
//! not reached by a planned move (`torpl plan --from P`, or after an
//! overridden move) starts in the configuration in which the EMPTY move from
//! parking to P ends.
//!
//! The move time of a planned move is the duration of its trajectory
//! ([`Motion`]): path* shortcut and splined ([`super::smooth`]), then the
//! time- or energy-optimal motion along it under the joints' torque limits
//! ([`super::trajectory`]), the arm's dynamics carrying the payload while
//! HOLDING (the heaviest of the cell's parts, as the held part's body is the
//! largest: a move does not know which part it holds).

use super::cache::{PlanCache, bits, hash_hex};
use super::dynamics;
use super::estimate::CellMoveTimes;
use super::kinematics::{Arm, Grid, Near};
use super::path::{Budget, EdgeCheck, Failure, PathStar, Search};
use super::scene::{Hit, Owner, Probe, Workscene};
use super::smooth::smooth;
use super::trajectory::{self, Trajectory};
use super::{MoveQuery, MoveSource, MoveTime, MoveTimeSource};
use crate::cell::{Body, Cell, Criterion, Shape};
use crate::diag::{Code, Diagnostic, FileId, Span};
use nalgebra::Vector3;
use rayon::prelude::*;
use rustc_hash::FxHashMap;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

/// The target-position scan of [`Arm::near`] is skipped for arms whose
/// planar grid (joints 2..n) is larger than this; the search then runs to its
/// budget for an unreachable position.
pub const NEAR_SCAN_LIMIT: u64 = 4_000_000;

/// One planned move.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedMove {
    pub path: PathStar,
    /// Wall time of the search (the target scan included).
    pub plan_time: Duration,
}

/// How the robot makes a planned move: the path it follows and the motion
/// along it.
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    /// The configurations the trajectory's spline passes through (rad):
    /// path* shortcut ([`super::smooth`]).
    pub waypoints: Vec<Vec<f64>>,
    /// Whether the whole spline passed the collision check ([`super::smooth::Smoothed::verified`]).
    pub verified: bool,
    /// Collision tests made while smoothing.
    pub collision_tests: u64,
    pub trajectory: Trajectory,
    /// Wall time of smoothing and the trajectory.
    pub plan_time: Duration,
}

/// Everything needed to plan the moves of one cell.
pub struct Planner {
    file: FileId,
    pub arm: Arm,
    pub scene: Workscene,
    /// Every position, devices first (the numbering of [`super`]).
    points: Vec<Vector3<f64>>,
    names: Vec<String>,
    spans: Vec<Span>,
    /// The device at each position, if it is one.
    devices: usize,
    /// Spans of the bodies' owners (device or obstacle names).
    device_spans: Vec<Span>,
    obstacle_spans: Vec<Span>,
    /// Half extents of the held part: per axis, the largest of the cell's parts.
    part_half: [f64; 3],
    pub edge_empty: EdgeCheck,
    pub edge_holding: EdgeCheck,
    /// ε, the terminal tolerance.
    pub tolerance: f64,
    /// Where ε comes from.
    pub tolerance_from: ToleranceFrom,
    /// The cell's `robot.clearance` (m): kept from every body of the scene
    /// on top of the edge margin ([`Probe::clearance`]).
    pub clearance: f64,
    /// The approach radius: a start or target device's bodies are left out
    /// while the effector is this near its position.
    pub approach: f64,
    parking: usize,
    pub budget: Budget,
    /// The weight of the searches (the cell's `motion.search_weight`; 1 for A*, whose paths
    /// are shortest). Part of the cache's keys.
    pub weight: f64,
    /// The arm's dynamics, EMPTY and HOLDING.
    pub dynamics_empty: dynamics::Arm,
    pub dynamics_holding: dynamics::Arm,
    near: Vec<OnceLock<Option<Near>>>,
    c_park: OnceLock<Result<Grid, Box<Diagnostic>>>,
    /// [`Planner::start_at`] of every position, once found.
    starts: Vec<OnceLock<Result<Grid, Box<Diagnostic>>>>,
    /// The plan cache on disk, if any, and the hash of everything about the
    /// cell that a plan depends on ([`SceneKey`]).
    cache: Option<Arc<PlanCache>>,
    scene_hash: String,
    /// Searches made (A* searches and scans for the parking configuration)
    /// and motions computed, not answered by the cache.
    searches: AtomicU64,
    motions: AtomicU64,
}

/// Where the goal tolerance ε comes from (serialised as `goal_tolerance`,
/// `one_degree_grid`, `grid`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ToleranceFrom {
    /// The cell's `motion.goal_tolerance`.
    GoalTolerance,
    /// Not stated: what a grid of 1-degree steps allows.
    OneDegreeGrid,
    /// Not stated, and the cell's finer grid's own ε is smaller.
    Grid,
}

/// The version of the planner in the cache's keys: torpl's version, the
/// machine's architecture and system, and the hash of the planner's source
/// code and of `Cargo.lock` (the versions of parry3d and nalgebra), so that a
/// torpl whose planner changed never reads an older one's plans.
pub fn planner_version() -> &'static str {
    static VERSION: OnceLock<String> = OnceLock::new();
    VERSION.get_or_init(|| {
        const SOURCES: &[&str] = &[
            include_str!("cache.rs"),
            include_str!("dynamics.rs"),
            include_str!("kinematics.rs"),
            include_str!("mod.rs"),
            include_str!("path.rs"),
            include_str!("planned.rs"),
            include_str!("scene.rs"),
            include_str!("smooth.rs"),
            include_str!("trajectory.rs"),
            include_str!("../../Cargo.lock"),
        ];
        let mut all = Vec::new();
        for s in SOURCES {
            all.extend_from_slice(s.as_bytes());
            all.push(0);
        }
        format!(
            "torpl {} {} {} {}",
            env!("CARGO_PKG_VERSION"),
            std::env::consts::ARCH,
            std::env::consts::OS,
            hash_hex(&all)
        )
    })
}

/// Everything about a cell that a plan depends on, floats by their bits (so
/// that the key's bytes are canonical): the arm and its dynamics, every body
/// of the scene with its owner, every position, the held part, the node
/// budget and the planner's version. Names, tooling times, overrides and the
/// other timings are not in it: changing them keeps the cache's plans.
#[derive(Serialize)]
struct SceneKey<'a> {
    planner: &'a str,
    cache_format: u32,
    base_height: u64,
    link_radius: u64,
    /// `robot.clearance`: every collision test grows by it.
    clearance: u64,
    /// min, max, step, torque_max, friction, rotor_inertia, velocity_max,
    /// and the motor's k_t and winding resistance (in the trajectories'
    /// copper losses).
    joints: Vec<JointKey>,
    /// length, mass, com, inertia.
    links: Vec<[u64; 4]>,
    /// Every position, devices first.
    positions: Vec<[u64; 3]>,
    devices: usize,
    /// The parking position's index: c_park depends on it.
    parking: usize,
    bodies: Vec<BodyKey>,
    part_half: [u64; 3],
    payload: u64,
    node_budget: u64,
    search_weight: u64,
    /// `motion.goal_tolerance` as stated (the default follows from the
    /// joints and links above): the terminal set depends on it.
    goal_tolerance: Option<u64>,
}

/// A joint in a cache key: its numbers, its speed limit, its motor.
type JointKey = ([u64; 6], Option<u64>, Option<[u64; 2]>);

/// A body of the scene in a cache key: (device index or none, obstacle
/// index or none, shape, pose).
type BodyKey = (Option<usize>, Option<usize>, ShapeKey, [u64; 6]);

#[derive(Serialize)]
enum ShapeKey {
    Box([u64; 3]),
    Convex(Vec<[u64; 3]>),
}

fn bits3(v: [f64; 3]) -> [u64; 3] {
    v.map(bits)
}

fn body_key(
    device: Option<usize>,
    obstacle: Option<usize>,
    b: &Body,
) -> (Option<usize>, Option<usize>, ShapeKey, [u64; 6]) {
    let shape = match &b.shape {
        Shape::Box { size } => ShapeKey::Box(bits3(*size)),
        Shape::Convex { points } => ShapeKey::Convex(points.iter().map(|p| bits3(*p)).collect()),
    };
    let [x, y, z] = bits3(b.pose.translation);
    let [r, p, w] = bits3(b.pose.rpy);
    (device, obstacle, shape, [x, y, z, r, p, w])
}

/// The key of one cache entry: the scene's hash and what the entry is.
#[derive(Serialize)]
struct EntryKey<'a> {
    scene: &'a str,
    /// The search's weight, by its bits.
    weight: u64,
    entry: Entry,
}

#[derive(Serialize)]
enum Entry {
    /// c_park.
    Park,
    /// The path of a move from its start configuration (to the given end
    /// configuration, `torpl plan --to-config`, if any).
    Path {
        from: usize,
        to: usize,
        holding: bool,
        c_init: Vec<i32>,
        #[serde(skip_serializing_if = "Option::is_none")]
        target: Option<Vec<i32>>,
    },
    /// The motion along that path under a criterion.
    Motion {
        from: usize,
        to: usize,
        holding: bool,
        c_init: Vec<i32>,
        #[serde(skip_serializing_if = "Option::is_none")]
        target: Option<Vec<i32>>,
        criterion: &'static str,
    },
}

/// A path as the cache stores it.
#[derive(Serialize, Deserialize)]
struct StoredPath {
    configs: Vec<Vec<i32>>,
    effector_length: f64,
    lower_bound: f64,
    nodes_expanded: u64,
    collision_checks: u64,
}

/// A motion as the cache stores it.
#[derive(Serialize, Deserialize)]
struct StoredMotion {
    waypoints: Vec<Vec<f64>>,
    verified: bool,
    collision_tests: u64,
    duration: f64,
    energy: f64,
    max_limit_ratio: f64,
    max_velocity_ratio: f64,
    samples: Vec<trajectory::Sample>,
}

/// The hash of everything about `cell` that a plan depends on
/// ([`SceneKey`]): two cells with the same hash have the same plans, which
/// [`super::planned::Plans`] of one may serve the other. Cheap next to
/// building a [`Planner`].
pub fn scene_hash(cell: &Cell) -> String {
    let points = points_of(cell);
    let part_half = part_half_of(cell);
    let payload = payload_of(cell);
    let budget = Budget::default();
    let key = SceneKey {
        planner: planner_version(),
        cache_format: super::cache::FORMAT,
        base_height: bits(cell.robot.base_height),
        link_radius: bits(cell.robot.link_radius),
        clearance: bits(cell.robot.clearance),
        goal_tolerance: cell.motion.goal_tolerance.map(bits),
        joints: cell
            .robot
            .joints
            .iter()
            .map(|j| {
                (
                    [
                        j.min,
                        j.max,
                        j.step,
                        j.torque_max,
                        j.friction,
                        j.rotor_inertia,
                    ]
                    .map(bits),
                    j.velocity_max.map(bits),
                    j.motor.map(|m| [m.k_t, m.winding_resistance].map(bits)),
                )
            })
            .collect(),
        links: cell
            .robot
            .links
            .iter()
            .map(|l| [l.length, l.mass, l.com, l.inertia].map(bits))
            .collect(),
        positions: points.iter().map(|p| [p.x, p.y, p.z].map(bits)).collect(),
        devices: cell.devices.len(),
        parking: parking_of(cell),
        bodies: cell
            .devices
            .iter()
            .enumerate()
            .flat_map(|(i, d)| d.bodies.iter().map(move |b| body_key(Some(i), None, b)))
            .chain(
                cell.obstacles
                    .iter()
                    .enumerate()
                    .flat_map(|(i, o)| o.bodies.iter().map(move |b| body_key(None, Some(i), b))),
            )
            .collect(),
        part_half: part_half.map(bits),
        payload: bits(payload),
        node_budget: budget.nodes,
        search_weight: bits(cell.motion.search_weight),
    };
    // Integers in a struct always serialise.
    hash_hex(&serde_json::to_vec(&key).unwrap_or_default())
}

/// Every position, devices first (the numbering of [`super`]).
fn points_of(cell: &Cell) -> Vec<Vector3<f64>> {
    cell.devices
        .iter()
        .map(|d| Vector3::from(d.position))
        .chain(cell.positions.iter().map(|p| Vector3::from(p.position)))
        .collect()
}

/// The parking position's index among [`points_of`]'s (0 if the cell's
/// `parking` names none, which validation rejects).
fn parking_of(cell: &Cell) -> usize {
    cell.position_names()
        .position(|n| n == cell.robot.parking)
        .unwrap_or(0)
}

/// Half extents of the held part: per axis, the largest of the cell's parts.
fn part_half_of(cell: &Cell) -> [f64; 3] {
    let mut part_half = [0.0f64; 3];
    for p in &cell.parts {
        for (h, size) in part_half.iter_mut().zip(p.size) {
            *h = h.max(size / 2.0);
        }
    }
    part_half
}

/// The payload while HOLDING: the heaviest of the cell's parts.
fn payload_of(cell: &Cell) -> f64 {
    cell.parts.iter().map(|p| p.mass).fold(0.0, f64::max)
}

impl Planner {
    /// The planner of `cell`, whose text is file `file` (for diagnostics).
    pub fn new(cell: &Cell, file: FileId) -> Planner {
        let arm = Arm::new(&cell.robot);
        let scene = Workscene::new(cell);
        let points = points_of(cell);
        let names: Vec<String> = cell.position_names().map(str::to_string).collect();
        let spans = (0..cell.devices.len())
            .map(|i| cell.device_position_span(i))
            .chain((0..cell.positions.len()).map(|i| cell.position_value_span(i)))
            .collect();
        let part_half = part_half_of(cell);
        let part_diag = Vector3::from(part_half).norm();
        let payload = payload_of(cell);
        let edge_empty = EdgeCheck::new(&arm, 0.0);
        let edge_holding = EdgeCheck::new(&arm, part_diag);
        // The goal tolerance the cell states, else a 1-degree grid's; the
        // grid's own ε when finer than that, so that a finer grid ends a
        // move nearer its position, as it always has.
        let (tolerance, tolerance_from) = match cell.motion.goal_tolerance {
            Some(t) => (t, ToleranceFrom::GoalTolerance),
            None if arm.tolerance_at_one_degree() <= arm.tolerance() => {
                (arm.tolerance_at_one_degree(), ToleranceFrom::OneDegreeGrid)
            }
            None => (arm.tolerance(), ToleranceFrom::Grid),
        };
        // The clearance grows the links as the margin does: the last link's
        // end left out near a device is as far from it as without one.
        let clearance = cell.robot.clearance;
        let approach = tolerance
            + arm.link_radius
            + edge_empty.margin.max(edge_holding.margin)
            + clearance
            + part_diag;
        let parking = parking_of(cell);
        let budget = Budget::default();
        let scene_hash = scene_hash(cell);
        Planner {
            file,
            near: (0..points.len()).map(|_| OnceLock::new()).collect(),
            starts: (0..points.len()).map(|_| OnceLock::new()).collect(),
            arm,
            scene,
            points,
            names,
            spans,
            devices: cell.devices.len(),
            device_spans: (0..cell.devices.len())
                .map(|i| cell.device_span(i))
                .collect(),
            obstacle_spans: cell.spans.obstacles.clone(),
            part_half,
            edge_empty,
            edge_holding,
            tolerance,
            tolerance_from,
            clearance,
            approach,
            parking,
            budget,
            weight: cell.motion.search_weight,
            dynamics_empty: dynamics::Arm::from_robot(&cell.robot, 0.0),
            dynamics_holding: dynamics::Arm::from_robot(&cell.robot, payload),
            c_park: OnceLock::new(),
            cache: None,
            scene_hash,
            searches: AtomicU64::new(0),
            motions: AtomicU64::new(0),
        }
    }

    /// The planner with the plan cache `cache` (none: every plan is made).
    pub fn with_cache(mut self, cache: Option<Arc<PlanCache>>) -> Planner {
        self.cache = cache;
        self
    }

    /// The maximum-velocity curve along `motion`'s spline, (s, ṡ_max), for
    /// the report's phase plane: on the time-optimal grid, with the arm's
    /// dynamics empty or `holding` the part; `None` for a motion without a
    /// spline (a move to where the robot is) or one the limits forbid.
    pub fn max_velocity_curve(&self, motion: &Motion, holding: bool) -> Option<Vec<(f64, f64)>> {
        let arm = self.dynamics(holding);
        let spline = trajectory::Spline::through(&motion.waypoints)?;
        trajectory::max_velocity_curve(arm, &spline, trajectory::TIME_GRID).ok()
    }

    /// The searches made so far (A* searches and scans for the parking
    /// configuration) that the plan cache did not answer.
    pub fn searches(&self) -> u64 {
        self.searches.load(Ordering::Relaxed)
    }

    /// The motions (smoothing and trajectory) computed so far that the plan
    /// cache did not answer.
    pub fn motions(&self) -> u64 {
        self.motions.load(Ordering::Relaxed)
    }

    fn key(&self, entry: Entry) -> EntryKey<'_> {
        EntryKey {
            scene: &self.scene_hash,
            weight: self.weight.to_bits(),
            entry,
        }
    }

    /// Whether `c` is a configuration of the arm's grid.
    fn on_grid(&self, c: &[i32]) -> bool {
        c.len() == self.arm.joints()
            && c.iter()
                .enumerate()
                .all(|(i, &j)| (0..=self.arm.grid_max(i)).contains(&j))
    }

    fn grid(c: &[i32]) -> Grid {
        let mut g: Grid = [0; crate::cell::MAX_JOINTS];
        for (gi, ci) in g.iter_mut().zip(c) {
            *gi = *ci;
        }
        g
    }

    /// The number of positions.
    pub fn positions(&self) -> usize {
        self.points.len()
    }

    /// The index of the parking position.
    pub fn parking(&self) -> usize {
        self.parking
    }

    /// The position's coordinates.
    pub fn point(&self, i: usize) -> Vector3<f64> {
        self.points[i]
    }

    /// The motion of a planned move from `from` to `to` along `path` under
    /// `criterion`: E5001 where the arm cannot follow the path.
    /// The plan cache answers it if it can (the path's first configuration
    /// is its start).
    pub fn motion(
        &self,
        from: usize,
        to: usize,
        holding: bool,
        path: &PathStar,
        criterion: Criterion,
    ) -> Result<Motion, Box<Diagnostic>> {
        self.motion_to(from, to, holding, path, criterion, None)
    }

    /// [`Planner::motion`] of a path planned to the end configuration
    /// `target` ([`Planner::plan_to`]), if any.
    pub fn motion_to(
        &self,
        from: usize,
        to: usize,
        holding: bool,
        path: &PathStar,
        criterion: Criterion,
        target: Option<&Grid>,
    ) -> Result<Motion, Box<Diagnostic>> {
        let started = Instant::now();
        let n = self.arm.joints();
        let key = self.key(Entry::Motion {
            from,
            to,
            holding,
            c_init: path.configs[0][..n].to_vec(),
            target: target.map(|t| t[..n].to_vec()),
            criterion: match criterion {
                Criterion::Time => "time",
                Criterion::Energy => "energy",
            },
        });
        if let Some(cache) = &self.cache {
            let fits = |m: &StoredMotion| {
                !m.waypoints.is_empty()
                    && m.waypoints.iter().all(|w| w.len() == n)
                    && !m.samples.is_empty()
                    && m.samples.iter().all(|x| {
                        [&x.q, &x.qd, &x.qdd, &x.torque]
                            .iter()
                            .all(|v| v.len() == n)
                    })
                    && m.duration.is_finite()
                    && m.duration >= 0.0
            };
            if let Some(m) = cache.load::<StoredMotion>(&key, fits) {
                return Ok(Motion {
                    waypoints: m.waypoints,
                    verified: m.verified,
                    collision_tests: m.collision_tests,
                    trajectory: Trajectory::new(
                        criterion,
                        m.duration,
                        m.energy,
                        m.samples,
                        &self.dynamics(holding).copper,
                        (m.max_limit_ratio, m.max_velocity_ratio),
                    ),
                    plan_time: started.elapsed(),
                });
            }
        }
        self.motions.fetch_add(1, Ordering::Relaxed);
        let motion = self.compute_motion(from, to, holding, path, criterion)?;
        if let Some(cache) = &self.cache {
            let t = &motion.trajectory;
            cache.store(
                &key,
                &StoredMotion {
                    waypoints: motion.waypoints.clone(),
                    verified: motion.verified,
                    collision_tests: motion.collision_tests,
                    duration: t.duration,
                    energy: t.energy,
                    max_limit_ratio: t.max_limit_ratio,
                    max_velocity_ratio: t.max_velocity_ratio,
                    samples: t.samples.clone(),
                },
            );
        }
        Ok(motion)
    }

    fn compute_motion(
        &self,
        from: usize,
        to: usize,
        holding: bool,
        path: &PathStar,
        criterion: Criterion,
    ) -> Result<Motion, Box<Diagnostic>> {
        let started = Instant::now();
        let probe = self.probe(from, to, holding);
        let arm = self.dynamics(holding);
        let smoothed = smooth(
            &self.arm,
            &self.scene,
            &probe,
            self.edge(holding),
            &path.configs,
            &arm.velocity_max,
        );
        let Some(smoothed) = smoothed else {
            // A path of one configuration: the robot is where the move goes.
            let q = self.arm.angles(&path.c_final());
            let zero = vec![0.0; q.len()];
            let torque: Vec<f64> = arm.inverse(&q, &zero, &zero).iter().copied().collect();
            // At rest, the torques that hold the arm are the whole motion.
            let ratio = torque
                .iter()
                .zip(&arm.torque_max)
                .fold(0.0f64, |r, (u, m)| r.max(u.abs() / m));
            return Ok(Motion {
                waypoints: vec![q.clone()],
                verified: true,
                collision_tests: 0,
                trajectory: Trajectory::new(
                    criterion,
                    0.0,
                    0.0,
                    vec![trajectory::Sample {
                        t: 0.0,
                        s: 0.0,
                        sdot: 0.0,
                        q,
                        qd: zero.clone(),
                        qdd: zero,
                        torque,
                    }],
                    &arm.copper,
                    (ratio, 0.0),
                ),
                plan_time: started.elapsed(),
            });
        };
        match trajectory::optimal(arm, &smoothed.spline, criterion) {
            Ok(trajectory) => Ok(Motion {
                waypoints: smoothed.waypoints,
                verified: smoothed.verified,
                collision_tests: smoothed.collision_tests,
                trajectory,
                plan_time: started.elapsed(),
            }),
            Err(e) => {
                let deg: Vec<String> =
                    e.q.iter()
                        .map(|q| format!("{:.1}", q.to_degrees()))
                        .collect();
                Err(Box::new(
                    Diagnostic::new(
                        Code::E5001,
                        self.file,
                        self.spans[to],
                        format!(
                            "no torque within the limits moves the arm from `{}` to `{}` {}: joint {} needs {:.1} N m where its limit is {:.1} N m",
                            self.names[from],
                            self.names[to],
                            if holding { "holding a part" } else { "empty" },
                            e.joint + 1,
                            e.needed,
                            e.limit
                        ),
                    )
                    .label(self.spans[from], "the move starts here")
                    .note(format!(
                        "at s = {:.3} rad along the path, the joint angles ({}) deg",
                        e.s,
                        deg.join(", ")
                    )),
                ))
            }
        }
    }

    /// The arm's dynamics, EMPTY or `holding` the part.
    fn dynamics(&self, holding: bool) -> &dynamics::Arm {
        if holding {
            &self.dynamics_holding
        } else {
            &self.dynamics_empty
        }
    }

    /// What a move from `from` to `to` checks: the devices whose bodies are
    /// left out near their positions, the part, the edge margin.
    pub fn probe(&self, from: usize, to: usize, holding: bool) -> Probe {
        let near_devices = [from, to]
            .into_iter()
            .filter(|&p| p < self.devices)
            .collect();
        let edge = self.edge(holding);
        Probe {
            near_devices,
            approach: self.approach,
            part: holding.then_some(self.part_half),
            margin: edge.margin,
            clearance: self.clearance,
        }
    }

    /// The edge check of EMPTY or HOLDING moves.
    pub fn edge(&self, holding: bool) -> EdgeCheck {
        if holding {
            self.edge_holding
        } else {
            self.edge_empty
        }
    }

    fn near(&self, i: usize) -> Option<&Near> {
        self.near[i]
            .get_or_init(|| {
                self.arm
                    .near(&self.points[i], self.tolerance, NEAR_SCAN_LIMIT)
            })
            .as_ref()
    }

    /// c_park: the collision-free grid configuration nearest to the parking
    /// position.
    pub fn c_park(&self) -> Result<Grid, Box<Diagnostic>> {
        self.c_park
            .get_or_init(|| {
                let key = self.key(Entry::Park);
                if let Some(cache) = &self.cache
                    && let Some(c) = cache.load::<Vec<i32>>(&key, |c| self.on_grid(c))
                {
                    return Ok(Self::grid(&c));
                }
                self.searches.fetch_add(1, Ordering::Relaxed);
                let c = self.park_scan()?;
                if let Some(cache) = &self.cache {
                    cache.store(&key, &c[..self.arm.joints()].to_vec());
                }
                Ok(c)
            })
            .clone()
    }

    /// The scan for c_park.
    fn park_scan(&self) -> Result<Grid, Box<Diagnostic>> {
        {
            {
                let p = self.parking;
                let probe = self.probe(p, p, false);
                let near = self.reachable(p)?;
                // Elbow up: the free candidate whose inner joints P_3..P_n
                // stand highest, then the nearest.
                let mut first_hit = None;
                let mut best: Option<(f64, f64, Grid)> = None;
                let mut p3 = [Vector3::zeros(); crate::cell::MAX_JOINTS + 1];
                for (d, c) in &near.within {
                    match self.scene.collides_at(&self.arm, &probe, c) {
                        None => {
                            self.arm.skeleton(&self.arm.angles(c), &mut p3);
                            let n = self.arm.joints();
                            let height: f64 = p3[2..n].iter().map(|p| p.z).sum();
                            // Ties (equal within 1 nm, as joint 1 at -180
                            // and +180 deg are) go to the lower grid indices.
                            let better = best.is_none_or(|(h, bd, bc)| {
                                height > h + 1e-9
                                    || (height > h - 1e-9
                                        && (*d < bd - 1e-9 || (*d < bd + 1e-9 && *c < bc)))
                            });
                            if better {
                                best = Some((height, *d, *c));
                            }
                        }
                        Some(hit) => {
                            first_hit.get_or_insert(hit);
                        }
                    }
                }
                if let Some((_, _, c)) = best {
                    return Ok(c);
                }
                let Some(hit) = first_hit else {
                    // No candidate: the arm's grid was too large to scan.
                    return Err(Box::new(Diagnostic::new(
                        Code::E4005,
                        self.file,
                        self.spans[p],
                        format!(
                            "the arm's joints 2..n have more than {NEAR_SCAN_LIMIT} grid configurations: the parking configuration cannot be searched for"
                        ),
                    )));
                };
                Err(self.collision(
                    Code::E4002,
                    p,
                    hit,
                    format!(
                        "the robot cannot park at `{}`: every configuration there collides with {}",
                        self.names[p],
                        self.scene.describe(hit)
                    ),
                ))
            }
        }
    }

    /// The start configuration of a move from `from` when the robot did not
    /// get there by a planned move: c_park at the parking position, else where
    /// the EMPTY move from parking to `from` ends.
    pub fn start_at(&self, from: usize) -> Result<Grid, Box<Diagnostic>> {
        self.starts[from]
            .get_or_init(|| {
                let c_park = self.c_park()?;
                if from == self.parking {
                    return Ok(c_park);
                }
                Ok(self
                    .plan(self.parking, from, false, &c_park)?
                    .path
                    .c_final())
            })
            .clone()
    }

    /// The position's scan, or E4001 if it is out of reach.
    fn reachable(&self, to: usize) -> Result<Near, Box<Diagnostic>> {
        match self.near(to) {
            // In the arm's reach (the grid's own ε covers it) but no grid
            // configuration as near as the goal tolerance.
            Some(near)
                if near.within.is_empty() && near.nearest <= self.arm.tolerance() =>
            {
                Err(Box::new(
                    Diagnostic::new(
                        Code::E4011,
                        self.file,
                        self.spans[to],
                        format!(
                            "no configuration of the joint grid puts the effector within the goal tolerance of `{}`: the nearest is {:.4} m from it, the tolerance {:.4} m",
                            self.names[to], near.nearest, self.tolerance
                        ),
                    )
                    .primary(format!("{:.4} m from the nearest grid configuration", near.nearest))
                    .help(format!(
                        "state `motion.goal_tolerance` of at least {:.4} m, or make the joint steps finer (this grid reaches every point within {:.4} m)",
                        near.nearest,
                        self.arm.tolerance()
                    )),
                ))
            }
            Some(near) if near.within.is_empty() => Err(Box::new(
                Diagnostic::new(
                    Code::E4001,
                    self.file,
                    self.spans[to],
                    format!(
                        "`{}` is out of the arm's reach: the nearest configuration of the joint grid puts the effector {:.3} m from it",
                        self.names[to], near.nearest
                    ),
                )
                .primary(format!("{} m from the base joint", fmt_m(self.points[to].metric_distance(&self.arm.base()))))
                .note(format!(
                    "a position is reached when the effector comes within the terminal tolerance ε = {:.4} m (half a joint step's sweep); the arm's links reach {:.3} m from the base joint",
                    self.tolerance,
                    self.arm.reach()
                )),
            )),
            Some(near) => Ok(near.clone()),
            None => Ok(Near {
                nearest: 0.0,
                within: Vec::new(),
            }),
        }
    }

    /// Whether the arm can stand at position `to` under `probe`: some
    /// configuration of the joint grid within the terminal tolerance of it
    /// (else E4001) is free of collisions (else E4003, naming what blocks
    /// it).
    fn goal_free(&self, to: usize, probe: &Probe) -> Result<(), Box<Diagnostic>> {
        let near = self.reachable(to)?;
        if near.within.is_empty() {
            return Ok(());
        }
        // What the nearest configuration hits, but a body of another owner
        // than the target's own device if any configuration hits one: that
        // is what blocks the position (the device's own body is in the way
        // only of some of the arm's postures there).
        let mut first_hit = None;
        let mut first_other = None;
        for (_, c) in &near.within {
            match self.scene.collides_at(&self.arm, probe, c) {
                None => return Ok(()),
                Some(hit) => {
                    first_hit.get_or_insert(hit);
                    let own = matches!(hit, Hit::Body(i)
                        if self.scene.bodies[i].owner == Owner::Device(to));
                    if !own {
                        first_other.get_or_insert(hit);
                    }
                }
            }
        }
        match first_other.or(first_hit) {
            Some(hit) => Err(self.collision(
                Code::E4003,
                to,
                hit,
                format!(
                    "every configuration that reaches `{}` collides; {} is in the way",
                    self.names[to],
                    self.scene.describe(hit)
                ),
            )),
            None => Ok(()),
        }
    }

    /// Whether the arm, EMPTY, can stand at position `i` without a
    /// collision, the position's own device left out near it as in a move
    /// there ([`Planner::probe`]): E4001 or E4003 if not. The parking
    /// position is [`Planner::c_park`]'s to check.
    pub fn can_stand_at(&self, i: usize) -> Result<(), Box<Diagnostic>> {
        self.goal_free(i, &self.probe(i, i, false))
    }

    /// Plans the move from position `from` to position `to` starting in
    /// configuration `c_init`.
    /// The plan cache answers it if it can.
    pub fn plan(
        &self,
        from: usize,
        to: usize,
        holding: bool,
        c_init: &Grid,
    ) -> Result<PlannedMove, Box<Diagnostic>> {
        self.plan_to(from, to, holding, c_init, None)
    }

    /// [`Planner::plan`], ending in the configuration `target` if one is
    /// given (`torpl plan --to-config`) instead of the first configuration
    /// within the tolerance of `to` that the search reaches. The caller
    /// checks that `target` is on the grid and free of collisions.
    pub fn plan_to(
        &self,
        from: usize,
        to: usize,
        holding: bool,
        c_init: &Grid,
        target: Option<&Grid>,
    ) -> Result<PlannedMove, Box<Diagnostic>> {
        let started = Instant::now();
        let n = self.arm.joints();
        let key = self.key(Entry::Path {
            from,
            to,
            holding,
            c_init: c_init[..n].to_vec(),
            target: target.map(|t| t[..n].to_vec()),
        });
        if let Some(cache) = &self.cache {
            let goal = self.points[to];
            let fits = |p: &StoredPath| {
                p.configs.first().map(Vec::as_slice) == Some(&c_init[..n])
                    && p.configs.iter().all(|c| self.on_grid(c))
                    && p.configs
                        .windows(2)
                        .all(|w| w[0].iter().zip(&w[1]).all(|(a, b)| (a - b).abs() <= 1))
                    && p.configs.last().is_some_and(|c| match target {
                        Some(t) => c[..] == t[..n],
                        None => (self.arm.effector(&Self::grid(c)) - goal).norm() <= self.tolerance,
                    })
                    && p.effector_length.is_finite()
                    && (0.0..=p.effector_length).contains(&p.lower_bound)
            };
            if let Some(p) = cache.load::<StoredPath>(&key, fits) {
                return Ok(PlannedMove {
                    path: PathStar {
                        configs: p.configs.iter().map(|c| Self::grid(c)).collect(),
                        effector_length: p.effector_length,
                        lower_bound: p.lower_bound,
                        nodes_expanded: p.nodes_expanded,
                        collision_checks: p.collision_checks,
                    },
                    plan_time: started.elapsed(),
                });
            }
        }
        self.searches.fetch_add(1, Ordering::Relaxed);
        let planned = self.search_move(from, to, holding, c_init, target)?;
        if let Some(cache) = &self.cache {
            let p = &planned.path;
            cache.store(
                &key,
                &StoredPath {
                    configs: p.configs.iter().map(|c| c[..n].to_vec()).collect(),
                    effector_length: p.effector_length,
                    lower_bound: p.lower_bound,
                    nodes_expanded: p.nodes_expanded,
                    collision_checks: p.collision_checks,
                },
            );
        }
        Ok(planned)
    }

    fn search_move(
        &self,
        from: usize,
        to: usize,
        holding: bool,
        c_init: &Grid,
        target: Option<&Grid>,
    ) -> Result<PlannedMove, Box<Diagnostic>> {
        let started = Instant::now();
        let probe = self.probe(from, to, holding);
        // To a given configuration: the terminal set is that one, the
        // heuristic measures to its effector (less a nanometre's slack for
        // the rounding between the arm's two ways of computing it).
        let (goal, tolerance) = match target {
            Some(t) => (self.arm.effector(t), 1e-9),
            None => {
                self.goal_free(to, &probe)?;
                (self.points[to], self.tolerance)
            }
        };
        let search = |probe: &Probe| {
            let mut clear_probe = probe.clone();
            clear_probe.margin = self.edge(holding).clear_margin();
            Search {
                arm: &self.arm,
                scene: &self.scene,
                probe,
                clear_probe,
                edge: self.edge(holding),
                goal,
                tolerance,
                target: target.copied(),
                heuristic: true,
                weight: self.weight,
            }
            .run(c_init, self.budget)
        };
        let found = search(&probe);
        if let Err(Failure::NoPath { nodes_expanded, .. }) = found
            && self.clearance > 0.0
        {
            // Is it the clearance that blocks the move? The same search
            // without it says.
            let bare = Probe {
                clearance: 0.0,
                ..probe.clone()
            };
            if let Ok(path) = search(&bare) {
                return Err(self.clearance_blocks(from, to, holding, nodes_expanded, &path));
            }
        }
        match found {
            Ok(path)
                if target.is_none()
                    && path.configs.len() == 1
                    && self.points[from] != self.points[to] =>
            {
                Err(self.indistinguishable(from, to))
            }
            Ok(path) => Ok(PlannedMove {
                path,
                plan_time: started.elapsed(),
            }),
            Err(Failure::StartCollides(hit)) => Err(self.collision(
                Code::E4002,
                from,
                hit,
                format!(
                    "the move from `{}` to `{}` starts in a collision with {}",
                    self.names[from],
                    self.names[to],
                    self.scene.describe(hit)
                ),
            )),
            Err(Failure::TooLarge) => Err(Box::new(Diagnostic::new(
                Code::E4005,
                self.file,
                self.spans[to],
                format!(
                    "the arm has {} joints; the path planner takes at most {} joints, with at most 2^128 grid configurations",
                    self.arm.joints(),
                    super::path::MAX_PLAN_JOINTS
                ),
            ))),
            Err(Failure::TimeLimit {
                nodes_expanded,
                elapsed,
            }) => Err(Box::new(
                Diagnostic::new(
                    Code::E4006,
                    self.file,
                    self.spans[to],
                    format!(
                        "the search for a path from `{}` to `{}` {} ran into the planner's wall-clock limit of {} s",
                        self.names[from],
                        self.names[to],
                        if holding { "holding a part" } else { "empty" },
                        self.budget.time.as_secs_f64()
                    ),
                )
                .label(self.spans[from], "the move starts here")
                .note(format!(
                    "it was the clock, not the node budget: {nodes_expanded} of the {} nodes were expanded in {:.1} s; this verdict depends on the machine's speed and load",
                    self.budget.nodes,
                    elapsed.as_secs_f64()
                )),
            )),
            Err(Failure::NoPath {
                nodes_expanded,
                exhausted,
            }) => {
                let why = if exhausted {
                    format!(
                        "every one of the {nodes_expanded} configurations reachable from the start was expanded: `{}` is walled in",
                        self.names[to]
                    )
                } else {
                    format!(
                        "the search gave up after expanding {nodes_expanded} configurations, its node budget",
                    )
                };
                Err(Box::new(
                    Diagnostic::new(
                        Code::E4004,
                        self.file,
                        self.spans[to],
                        format!(
                            "no collision-free path from `{}` to `{}` {}",
                            self.names[from],
                            self.names[to],
                            if holding { "holding a part" } else { "empty" }
                        ),
                    )
                    .label(self.spans[from], "the move starts here")
                    .note(why),
                ))
            }
        }
    }

    /// E4012: no path keeps the clearance, but `bare` (found without it) does
    /// the move.
    fn clearance_blocks(
        &self,
        from: usize,
        to: usize,
        holding: bool,
        nodes_expanded: u64,
        bare: &PathStar,
    ) -> Box<Diagnostic> {
        Box::new(
            Diagnostic::new(
                Code::E4012,
                self.file,
                self.spans[to],
                format!(
                    "no path from `{}` to `{}` {} keeps the clearance of {} m from every body of the scene",
                    self.names[from],
                    self.names[to],
                    if holding { "holding a part" } else { "empty" },
                    fmt_m(self.clearance)
                ),
            )
            .label(self.spans[from], "the move starts here")
            .note(format!(
                "with the clearance the search expanded {nodes_expanded} configurations and found none; without it, a path of {} configurations ({} m for the effector) passes: somewhere on it the passage is narrower than the links' or the part's size plus twice the clearance",
                bare.configs.len(),
                fmt_m(bare.effector_length)
            ))
            .help("make `robot.clearance` smaller, or widen the passage"),
        )
    }

    /// E4007: the move between two distinct positions is a path of one
    /// configuration, because the start configuration already lies within
    /// the terminal tolerance ε of the target.
    fn indistinguishable(&self, from: usize, to: usize) -> Box<Diagnostic> {
        Box::new(
            Diagnostic::new(
                Code::E4007,
                self.file,
                self.spans[to],
                format!(
                    "the joint grid cannot tell `{}` from `{}`: the move's start configuration already puts the effector within the terminal tolerance ε = {:.4} m of `{}`, {} m from `{}`",
                    self.names[from],
                    self.names[to],
                    self.tolerance,
                    self.names[to],
                    fmt_m(self.points[from].metric_distance(&self.points[to])),
                    self.names[from]
                ),
            )
            .label(self.spans[from], "the move starts here")
            .note("ε is half the sweep of one step of every joint: make the joint steps smaller, or the positions farther apart"),
        )
    }

    fn collision(&self, code: Code, at: usize, hit: Hit, message: String) -> Box<Diagnostic> {
        let mut d = Diagnostic::new(code, self.file, self.spans[at], message);
        if self.clearance > 0.0 && matches!(hit, Hit::Body(_)) {
            d = d.note(format!(
                "the arm is tested {} m thicker for `robot.clearance`: a smaller clearance may let it stand here",
                fmt_m(self.clearance)
            ));
        }
        if let Hit::Body(i) = hit {
            let span = match self.scene.bodies[i].owner {
                Owner::Device(k) => self.device_spans.get(k),
                Owner::Obstacle(k) => self.obstacle_spans.get(k),
            };
            if let Some(&span) = span {
                d = d.label(span, "the robot collides with this");
            }
        }
        Box::new(d)
    }

    /// The position's name.
    pub fn name(&self, i: usize) -> &str {
        &self.names[i]
    }
}

fn fmt_m(x: f64) -> String {
    format!("{x:.3}")
}

/// (from, to, holding, c_init).
type Key = (usize, usize, bool, Grid);
/// A planned move, or why it cannot be made.
type Planned = Result<Arc<PlannedMove>, Box<Diagnostic>>;
/// (from, to, holding): a kind of move.
type Kind = (usize, usize, bool);

/// A move's motion under one criterion, or why there is none.
type Moved = Result<Arc<Motion>, Box<Diagnostic>>;

/// Per (from, to, holding): the moves made, and their summed path length,
/// duration and energy.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Made {
    pub count: u64,
    pub path_length: f64,
    pub duration: f64,
    pub energy: f64,
    /// Joules ([`Trajectory::work`]).
    pub work: f64,
    /// Joules ([`Trajectory::copper`]), if the cell gives motor constants.
    pub copper: Option<f64>,
}

/// The move-time source of `torpl run`: the cell's overrides, else the
/// planned move's trajectory under the move's criterion. It follows the
/// robot's configuration from move to move (eq. 49), so the interpreter must
/// ask for the moves in the order it makes them; each (from, to, holding,
/// c_init) is planned once, and each trajectory computed once per criterion,
/// and cached in its [`Plans`], which several sources may share.
pub struct PlannedMoves {
    plans: Arc<Plans>,
    overrides: CellMoveTimes,
    /// Where the robot is and in which configuration, after the last planned move.
    current: Mutex<Option<(usize, Grid)>>,
    /// False when `current` holds `None` (it is written with the lock
    /// held, read without): an overridden move, which clears `current`,
    /// then takes no lock, nearly all the cost of a move of a line whose
    /// every move is overridden.
    current_set: AtomicBool,
    made: Mutex<FxHashMap<Kind, Made>>,
}

/// The plans of one workscene: its [`Planner`], every path planned and every
/// trajectory computed, by move and start configuration. A plan depends only
/// on what the planner's [`SceneKey`] holds ([`Plans::scene_hash`]), so runs
/// of cells with equal keys (an experiment's variants that differ in their
/// tooling times) share one `Plans`. Each entry is computed once, even when
/// several threads ask for it at the same time.
pub struct Plans {
    pub planner: Planner,
    paths: Mutex<FxHashMap<Key, Slot<Planned>>>,
    motions: Mutex<FxHashMap<(Key, Criterion), Slot<Moved>>>,
}

/// An entry of [`Plans`], computed by the first thread that asks for it.
type Slot<T> = Arc<OnceLock<T>>;

impl Plans {
    /// The plans of `cell`'s workscene, with the plan cache `cache`.
    pub fn new(cell: &Cell, file: FileId, cache: Option<Arc<PlanCache>>) -> Plans {
        Plans {
            planner: Planner::new(cell, file).with_cache(cache),
            paths: Mutex::new(FxHashMap::default()),
            motions: Mutex::new(FxHashMap::default()),
        }
    }

    /// The hash of everything a plan of this workscene depends on: two cells
    /// with the same hash have the same plans.
    pub fn scene_hash(&self) -> &str {
        &self.planner.scene_hash
    }

    fn path(&self, key: &Key) -> Planned {
        let slot = lock(&self.paths).entry(*key).or_default().clone();
        slot.get_or_init(|| self.planner.plan(key.0, key.1, key.2, &key.3).map(Arc::new))
            .clone()
    }

    fn motion(&self, key: &Key, planned: &PlannedMove, criterion: Criterion) -> Moved {
        let slot = lock(&self.motions)
            .entry((*key, criterion))
            .or_default()
            .clone();
        slot.get_or_init(|| {
            self.planner
                .motion(key.0, key.1, key.2, &planned.path, criterion)
                .map(Arc::new)
        })
        .clone()
    }
}

impl PlannedMoves {
    pub fn new(cell: &Cell, file: FileId) -> PlannedMoves {
        PlannedMoves::with_cache(cell, file, None)
    }

    /// With the plan cache `cache` (none: every plan is made).
    pub fn with_cache(cell: &Cell, file: FileId, cache: Option<Arc<PlanCache>>) -> PlannedMoves {
        PlannedMoves::sharing(Arc::new(Plans::new(cell, file, cache)), cell)
    }

    /// The move-time source of `cell` on the plans `plans`, which must be
    /// those of a cell with `cell`'s workscene (the same [`Plans::scene_hash`]);
    /// the move-time overrides are `cell`'s own.
    pub fn sharing(plans: Arc<Plans>, cell: &Cell) -> PlannedMoves {
        PlannedMoves {
            plans,
            overrides: CellMoveTimes::new(cell),
            current: Mutex::new(None),
            current_set: AtomicBool::new(false),
            made: Mutex::new(FxHashMap::default()),
        }
    }

    /// The planner of the cell's workscene.
    pub fn planner(&self) -> &Planner {
        &self.plans.planner
    }

    fn overridden(&self, from: usize, to: usize, holding: bool) -> bool {
        self.overrides.override_time(from, to, holding).is_some()
    }

    fn cached(&self, key: &Key) -> Planned {
        self.plans.path(key)
    }

    fn moved(&self, key: &Key, planned: &PlannedMove, criterion: Criterion) -> Moved {
        self.plans.motion(key, planned, criterion)
    }

    /// Plans, in parallel, every move of `kinds` from the start configuration
    /// of a move from a position the robot has not reached by planning
    /// ([`Planner::start_at`]), with its trajectory under `criterion`: the
    /// moves `torpl synth` asks for, one of each kind, before it knows the
    /// order in which the robot makes them. Returns the number planned.
    pub fn prepare_from_starts(&self, kinds: &[Kind], criterion: Criterion) -> usize {
        let mut froms: Vec<usize> = kinds.iter().map(|k| k.0).collect();
        froms.sort_unstable();
        froms.dedup();
        // The start configurations first (each one plans a move from parking).
        froms.par_iter().for_each(|&f| {
            let _ = self.plans.planner.start_at(f);
        });
        let jobs: Vec<Key> = kinds
            .iter()
            .filter(|k| !self.overridden(k.0, k.1, k.2))
            .filter_map(|&(f, t, h)| Some((f, t, h, self.plans.planner.start_at(f).ok()?)))
            .collect();
        self.plan_in_parallel(&jobs, criterion);
        jobs.len()
    }

    /// Plans every move of `jobs` (cached) with its trajectory under
    /// `criterion`, in parallel; each job's c_final where it has a path.
    fn plan_in_parallel(&self, jobs: &[Key], criterion: Criterion) -> Vec<(Key, Option<Grid>)> {
        jobs.par_iter()
            .map(|k| {
                let planned = self.cached(k).ok();
                if let Some(p) = &planned {
                    // A move whose trajectory fails keeps its E5001 in the cache.
                    let _ = self.moved(k, p, criterion);
                }
                (*k, planned.map(|p| p.path.c_final()))
            })
            .collect()
    }

    /// The maximum-velocity curve along `motion`'s spline ([`Planner::max_velocity_curve`]).
    pub fn max_velocity_curve(&self, motion: &Motion, holding: bool) -> Option<Vec<(f64, f64)>> {
        self.plans.planner.max_velocity_curve(motion, holding)
    }

    /// One planned motion per kind of move made so far, (from, to, holding),
    /// for the report's figures: of the motions of a kind (one per start
    /// configuration and criterion), one under `criterion` if there is one,
    /// of the least start configuration (the same one run after run).
    pub fn motions_made(&self, criterion: Criterion) -> Vec<(Kind, Arc<Motion>)> {
        let made = self.made();
        let motions = lock(&self.plans.motions);
        made.into_iter()
            .filter_map(|(kind, _)| {
                motions
                    .iter()
                    .filter_map(|(kc, m)| Some((kc, m.get()?.as_ref().ok()?)))
                    .filter(|((k, _), _)| (k.0, k.1, k.2) == kind)
                    .min_by_key(|((k, c), _)| (*c != criterion, k.3))
                    .map(|(_, m)| m.clone())
                    .map(|m| (kind, m))
            })
            .collect()
    }

    /// The planned moves made so far, by (from, to, holding), with their sums.
    pub fn made(&self) -> Vec<(Kind, Made)> {
        let mut v: Vec<_> = lock(&self.made).iter().map(|(&k, &m)| (k, m)).collect();
        v.sort_by_key(|e| e.0);
        v
    }
}

/// A poisoned lock only means another thread panicked while planning; the
/// map itself is still whole.
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl MoveTimeSource for PlannedMoves {
    fn positions(&self) -> usize {
        self.plans.planner.positions()
    }

    /// An override's time, once no planned configuration is remembered
    /// (`move_time` would forget it first).
    #[inline]
    fn known_duration(&self, q: MoveQuery) -> Option<f64> {
        if self.current_set.load(Ordering::Relaxed) {
            return None;
        }
        self.overrides.override_time(q.from, q.to, q.holding)
    }

    fn move_time(&self, q: MoveQuery) -> Result<MoveTime, Box<Diagnostic>> {
        if let Some(duration) = self.overrides.override_time(q.from, q.to, q.holding) {
            // Where an overridden move ends is not planned: the next move from
            // there starts as a move from a position not reached by planning.
            if self.current_set.load(Ordering::Relaxed) {
                let mut current = lock(&self.current);
                *current = None;
                self.current_set.store(false, Ordering::Relaxed);
            }
            return Ok(self.overrides.overridden_move(q, duration));
        }
        if q.from == q.to {
            // The robot stays where it is, in its configuration: nothing to
            // plan (the path would be that one configuration).
            return Ok(MoveTime {
                duration: 0.0,
                path_length: 0.0,
                energy: Some(0.0),
                work: Some(0.0),
                copper: self
                    .plans
                    .planner
                    .dynamics_empty
                    .copper
                    .iter()
                    .any(Option::is_some)
                    .then_some(0.0),
                source: MoveSource::Planned,
            });
        }
        let here = *lock(&self.current);
        let c_init = match here {
            Some((p, c)) if p == q.from => c,
            _ => self.plans.planner.start_at(q.from)?,
        };
        let key = (q.from, q.to, q.holding, c_init);
        let planned = self.cached(&key)?;
        let motion = self.moved(&key, &planned, q.criterion)?;
        let length = planned.path.effector_length;
        {
            let mut current = lock(&self.current);
            *current = Some((q.to, planned.path.c_final()));
            self.current_set.store(true, Ordering::Relaxed);
        }
        let t = &motion.trajectory;
        let (duration, energy, work, copper) = (t.duration, t.energy, t.work, t.copper);
        let mut made = lock(&self.made);
        let e = made.entry((q.from, q.to, q.holding)).or_default();
        e.count += 1;
        e.path_length += length;
        e.duration += duration;
        e.energy += energy;
        e.work += work;
        if let Some(c) = copper {
            *e.copper.get_or_insert(0.0) += c;
        }
        Ok(MoveTime {
            duration,
            path_length: length,
            energy: Some(energy),
            work: Some(work),
            copper,
            source: MoveSource::Planned,
        })
    }

    fn restart(&self) {
        let mut current = lock(&self.current);
        *current = None;
        self.current_set.store(false, Ordering::Relaxed);
        drop(current);
        lock(&self.made).clear();
    }

    fn summary(&self, q: MoveQuery) -> Option<MoveTime> {
        if self.overridden(q.from, q.to, q.holding) {
            return self.overrides.move_time(q).ok();
        }
        let m = *lock(&self.made).get(&(q.from, q.to, q.holding))?;
        let n = m.count as f64;
        Some(MoveTime {
            duration: m.duration / n,
            path_length: m.path_length / n,
            energy: Some(m.energy / n),
            work: Some(m.work / n),
            copper: m.copper.map(|c| c / n),
            source: MoveSource::Planned,
        })
    }
}
