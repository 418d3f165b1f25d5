//! Whether a cell's workscene (eq. 34) can be built at all, checked when the
//! cell is loaded, before anything is planned or run: no two bodies occupy
//! the same space, no body stands in the robot's base column, and no body
//! reaches below the floor.
//!
//! - **Overlap** (E4008): a body of a device penetrates a body of another
//!   device or of an obstacle. A device's own bodies may overlap each other
//!   (a machine built of several boxes), and so may two obstacles' (a wall
//!   and a column through it): either way the union is what the arm must
//!   avoid, and nothing is impossible about it.
//! - **The base column** (E4009): the robot stands on a column from the floor
//!   up to its base joint P1 = (0, 0, `base_height`), taken to be a cylinder
//!   of the links' radius about the z axis (the path planner's links are
//!   capsules of that radius, and P1 is the first link's end). No body of a
//!   device or an obstacle may enter it.
//! - **The floor** (E4010): the base frame E0's origin is on the floor
//!   (z = 0, z up); no body may reach below it.
//!
//! **Touching is allowed, penetrating is not**: two bodies whose surfaces
//! meet (a machine standing against a wall, a box on the floor) are a
//! buildable scene. A penetration deeper than [`TOUCH_TOLERANCE`] is an
//! error; that tolerance is far below any workshop's accuracy and far above
//! the rounding of the decimal numbers of a cell file, so that bodies given
//! as touching (`at = [0, 0, 0.35]`, `box = [.., .., 0.7]` on the floor) are
//! never reported.
//!
//! **Reachability** ([`reachable`], E4001, E4002, E4003): the arm must be
//! able to stand, EMPTY and without a collision, at every device's position
//! and at its parking position, since the line sends it to all of them. The
//! path planner's own tests decide it (the joint-grid scan within the
//! terminal tolerance, the collision test of a move's goal, and the
//! parking configuration's scan), so that a cell this check accepts is never
//! refused by a run for these reasons at a device or parking; only the held
//! part, and the paths between, are left to the run. A scene that passed is
//! remembered by its plan hash for the rest of the process, so that an
//! experiment's variants that differ in timings only pay for it once.
//!
//! The depth of a penetration is parry's contact depth (the shortest
//! translation that separates the two bodies); pairs are first sorted and
//! swept on their bounding boxes along x, so that a scene of many bodies
//! apart from each other costs little more than sorting them.

use super::planned::{Planner, scene_hash};
use super::scene::{Owner, SceneBody, Workscene};
use crate::cell::{Cell, MAX_DIAGNOSTICS};
use crate::diag::{Code, Diagnostic, FileId, Span};
use parry3d_f64::math::{Pose, Rotation, Vector};
use parry3d_f64::query::contact;
use parry3d_f64::shape::{Cylinder, Shape as ParryShape};
use std::collections::HashSet;
use std::sync::{Mutex, OnceLock};

/// How many scenes [`reachable`] remembers as passed before it starts
/// afresh (a bound on its memory in a long-lived process: an editor's
/// session, an experiment of many layouts).
const REMEMBERED: usize = 4096;

/// Every position the line uses that the arm cannot stand at: the devices'
/// positions in file order (E4001 out of reach, E4003 every configuration
/// there collides, E4011 no grid configuration within the goal tolerance),
/// then the parking position (E4001 or E4011, or E4002 when every
/// configuration there collides). `file` is the cell file's text, for the
/// spans. Run once the scene can be built ([`check`] found nothing).
pub fn reachable(cell: &Cell, file: FileId) -> Vec<Diagnostic> {
    stand_at(
        cell,
        file,
        &(0..cell.devices.len()).collect::<Vec<_>>(),
        true,
    )
}

/// The extra `[[position]]`s among `named` (a program's places) that the arm
/// cannot stand at, as [`reachable`] reports the devices; the parking
/// position is [`reachable`]'s.
pub fn named_positions_reachable(
    cell: &Cell,
    file: FileId,
    named: &std::collections::HashSet<String>,
) -> Vec<Diagnostic> {
    let devices = cell.devices.len();
    let which: Vec<usize> = cell
        .positions
        .iter()
        .enumerate()
        .filter(|(_, p)| p.name != cell.robot.parking && named.contains(&p.name))
        .map(|(i, _)| devices + i)
        .collect();
    if which.is_empty() {
        return Vec::new();
    }
    stand_at(cell, file, &which, false)
}

/// Positions `which` (the planner's numbering), and parking if `park`.
fn stand_at(cell: &Cell, file: FileId, which: &[usize], park: bool) -> Vec<Diagnostic> {
    static PASSED: OnceLock<Mutex<HashSet<String>>> = OnceLock::new();
    let passed = PASSED.get_or_init(Mutex::default);
    let key = format!("{} {which:?} {park}", scene_hash(cell));
    // A poisoned lock only means another thread panicked while holding it;
    // the set is still a set of checks that passed.
    let lock = || {
        passed
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    };
    if lock().contains(&key) {
        return Vec::new();
    }
    let planner = Planner::new(cell, file);
    let parking = planner.parking();
    let mut out: Vec<Diagnostic> = which
        .iter()
        .filter(|&&i| i != parking)
        .filter_map(|&i| planner.can_stand_at(i).err().map(|d| *d))
        .collect();
    // E4005 (an arm too large to scan for c_park) is left to the run, which
    // needs no c_park when every move is given a duration.
    if park
        && let Err(d) = planner.c_park()
        && matches!(d.code, Code::E4001 | Code::E4002 | Code::E4011)
    {
        out.push(*d);
    }
    if out.is_empty() {
        let mut set = lock();
        if set.len() >= REMEMBERED {
            set.clear();
        }
        set.insert(key);
    }
    out
}

/// How deep two bodies may overlap, or a body reach below the floor, and
/// still count as touching (m): 1 µm.
pub const TOUCH_TOLERANCE: f64 = 1e-6;

/// Every problem of `cell`'s workscene, in file order (at most
/// [`MAX_DIAGNOSTICS`]); `file` is the cell file's text, for the spans.
pub fn check(cell: &Cell, file: FileId) -> Vec<Diagnostic> {
    let scene = Workscene::new(cell);
    let mut out = Vec::new();
    let mut more = 0usize;
    let mut push = |d: Diagnostic, out: &mut Vec<Diagnostic>| {
        if out.len() < MAX_DIAGNOSTICS {
            out.push(d);
        } else {
            more += 1;
        }
    };
    let site = |b: &SceneBody| body_span(cell, b);
    for b in &scene.bodies {
        let low = b.aabb.min[2];
        if low < -TOUCH_TOLERANCE {
            let d = Diagnostic::new(
                Code::E4010,
                file,
                site(b),
                format!(
                    "{} reaches {} m below the floor",
                    describe(b),
                    fmt_m(-low)
                ),
            )
            .primary(format!("its lowest point is at z = {} m", fmt_m(low)))
            .note("the floor is the plane z = 0 of the base frame E0, whose origin is on the floor under the robot's axis");
            push(d, &mut out);
        }
    }
    if let Some((column, pose)) = base_column(cell) {
        let aabb = column.compute_aabb(&pose);
        let (lo, hi) = (aabb.mins.to_array(), aabb.maxs.to_array());
        for b in &scene.bodies {
            let apart = (0..3).any(|k| b.aabb.max[k] < lo[k] || hi[k] < b.aabb.min[k]);
            if apart {
                continue;
            }
            let Some(depth) = depth(&pose, &column, &b.pose, b.shape.as_ref()) else {
                continue;
            };
            let d = Diagnostic::new(
                Code::E4009,
                file,
                site(b),
                format!(
                    "{} stands in the robot's base column, {} m deep",
                    describe(b),
                    fmt_m(depth)
                ),
            )
            .primary("this body")
            .label(
                cell.spans.base_height,
                "the base column rises from the floor to the base joint",
            )
            .note(format!(
                "the robot stands on a column of the link radius ({} m) about the z axis, from the floor up to its base joint at z = {} m",
                fmt_m(cell.robot.link_radius),
                fmt_m(cell.robot.base_height)
            ));
            push(d, &mut out);
        }
    }
    // Sweep and prune along x: the bodies in order of their boxes' lower x;
    // a body is tested against those that start before its box ends. Once
    // as many problems as are shown have been found, the search stops, so
    // that a file of thousands of bodies piled on one spot costs no more
    // than [`MAX_DIAGNOSTICS`] exact tests past its first problems.
    let bodies = &scene.bodies;
    let mut order: Vec<usize> = (0..bodies.len()).collect();
    order.sort_by(|&a, &b| bodies[a].aabb.min[0].total_cmp(&bodies[b].aabb.min[0]));
    let mut stopped = false;
    'sweep: for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if out.len() >= MAX_DIAGNOSTICS {
                stopped = true;
                break 'sweep;
            }
            let (a, b) = (&bodies[i], &bodies[j]);
            if b.aabb.min[0] > a.aabb.max[0] {
                break;
            }
            let same_device = a.owner == b.owner;
            let two_obstacles =
                matches!((a.owner, b.owner), (Owner::Obstacle(_), Owner::Obstacle(_)));
            if same_device || two_obstacles || !a.aabb.overlaps(&b.aabb) {
                continue;
            }
            let Some(depth) = depth(&a.pose, a.shape.as_ref(), &b.pose, b.shape.as_ref()) else {
                continue;
            };
            // The primary span goes to a device rather than an obstacle, and
            // of two devices' bodies to the one later in the file.
            let (first, second) = match (a.owner, b.owner) {
                (Owner::Obstacle(_), _) => (a, b),
                (_, Owner::Obstacle(_)) => (b, a),
                _ if site(a).start <= site(b).start => (a, b),
                _ => (b, a),
            };
            let d = Diagnostic::new(
                Code::E4008,
                file,
                site(second),
                format!(
                    "{} overlaps {} by {} m",
                    describe(second),
                    describe(first),
                    fmt_m(depth)
                ),
            )
            .primary("this body")
            .label(site(first), format!("overlaps {}", describe(first)));
            push(d, &mut out);
        }
    }
    out.sort_by_key(|d| (d.loc.span.start, d.loc.span.end));
    if let Some(last) = out.last_mut() {
        if more > 0 {
            last.notes
                .push(format!("{more} more problems of the scene are not shown"));
        }
        if stopped {
            last.notes.push(format!(
                "the search for overlapping bodies stopped after {MAX_DIAGNOSTICS} problems: there may be more"
            ));
        }
    }
    out
}

/// How deep two shapes penetrate, if deeper than [`TOUCH_TOLERANCE`]. Every
/// pair of the shapes here (cuboid, convex polyhedron, cylinder) is
/// supported by parry; an unsupported pair would count as apart.
fn depth(p1: &Pose, s1: &dyn ParryShape, p2: &Pose, s2: &dyn ParryShape) -> Option<f64> {
    let c = contact(p1, s1, p2, s2, 0.0).ok().flatten()?;
    (-c.dist > TOUCH_TOLERANCE).then_some(-c.dist)
}

/// The robot's base column and its pose, if the base joint is above the
/// floor: parry's cylinders stand along y, turned here to stand along z.
fn base_column(cell: &Cell) -> Option<(Cylinder, Pose)> {
    let h = cell.robot.base_height;
    (h > 0.0).then(|| {
        let pose = Pose::from_parts(
            Vector::new(0.0, 0.0, h / 2.0),
            Rotation::from_rotation_x(std::f64::consts::FRAC_PI_2),
        );
        (Cylinder::new(h / 2.0, cell.robot.link_radius), pose)
    })
}

/// Where a body is placed in the cell file.
fn body_span(cell: &Cell, b: &SceneBody) -> Span {
    let list = match b.owner {
        Owner::Device(d) => cell.spans.device_bodies.get(d),
        Owner::Obstacle(o) => cell.spans.obstacle_bodies.get(o),
    };
    list.and_then(|l| l.get(b.index))
        .copied()
        .unwrap_or_default()
}

/// "body 1 of the device `A`".
fn describe(b: &SceneBody) -> String {
    let owner = match b.owner {
        Owner::Device(_) => "device",
        Owner::Obstacle(_) => "obstacle",
    };
    format!("body {} of the {owner} `{}`", b.index + 1, b.name)
}

fn fmt_m(x: f64) -> String {
    format!("{x:.3}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diag::Files;

    /// A cell with one feeder, one machine `A` and one output `O`: `a` is
    /// written after A's table (its bodies), `rest` after O's (O's bodies,
    /// then obstacles).
    fn cell(a: &str, rest: &str) -> Cell {
        let text = format!(
            r#"
name = "t"
[[part]]
name = "p"
mass = 1
size = [0.1, 0.1, 0.1]
[[device]]
name = "I"
kind = "feeder"
position = [0.8, 0, 0.3]
[[device]]
name = "A"
kind = "machine"
position = [0, 0.8, 0.3]
tooling_time = 1
{a}
[[device]]
name = "O"
kind = "output"
position = [-0.8, 0, 0.3]
{rest}
[robot]
base_height = 0.4
link_radius = 0.05
pickup_time = 1
place_time = 1
parking = "I"
[[robot.joint]]
min_deg = -180
max_deg = 180
step_deg = 1
torque_max = 50
[[robot.joint]]
min_deg = -90
max_deg = 90
step_deg = 1
torque_max = 80
[[robot.link]]
length = 0.9
mass = 4
"#
        );
        let mut files = Files::new();
        let file = files.add("t.cell.toml", text.as_str());
        match crate::cell::parse(file, &text) {
            Ok(c) => c,
            Err(d) => panic!("{d:?}"),
        }
    }

    fn found(a: &str, rest: &str) -> Vec<(Code, String)> {
        check(&cell(a, rest), FileId(0))
            .into_iter()
            .map(|d| (d.code, d.message))
            .collect()
    }

    /// A body of a 0.2 m cube centred at `at`, of a device (`device.body`)
    /// or of the obstacle `name`.
    fn cube(of: &str, at: [f64; 3]) -> String {
        let [x, y, z] = at;
        let head = if of == "device" {
            String::new()
        } else {
            format!("[[obstacle]]\nname = \"{of}\"\n")
        };
        let table = if of == "device" { "device" } else { "obstacle" };
        format!("{head}[[{table}.body]]\nbox = [0.2, 0.2, 0.2]\nat = [{x}, {y}, {z}]\n")
    }

    #[test]
    fn touching_bodies_pass_and_penetrating_ones_do_not() {
        let a = cube("device", [0.0, 0.8, 0.1]);
        // Side by side, faces touching.
        assert_eq!(found(&a, &cube("wall", [0.2, 0.8, 0.1])), []);
        // 1 cm in.
        assert_eq!(
            found(&a, &cube("wall", [0.19, 0.8, 0.1])),
            [(
                Code::E4008,
                "body 1 of the device `A` overlaps body 1 of the obstacle `wall` by 0.010 m"
                    .to_string()
            )]
        );
    }

    #[test]
    fn a_devices_own_bodies_and_two_obstacles_may_overlap() {
        let a = cube("device", [0.0, 0.8, 0.1]) + &cube("device", [0.05, 0.8, 0.1]);
        let rest = cube("wall", [0.5, 0.5, 0.1]) + &cube("post", [0.5, 0.55, 0.1]);
        assert_eq!(found(&a, &rest), []);
    }

    #[test]
    fn two_devices_overlapping_point_at_the_later_one() {
        let a = cube("device", [-0.7, 0.0, 0.1]);
        let o = cube("device", [-0.8, 0.0, 0.1]);
        let c = cell(&a, &o);
        let d = check(&c, FileId(0));
        assert_eq!(d.len(), 1, "{d:?}");
        assert_eq!(d[0].code, Code::E4008);
        assert_eq!(
            d[0].message,
            "body 1 of the device `O` overlaps body 1 of the device `A` by 0.100 m"
        );
        assert_eq!(d[0].loc.span, c.spans.device_bodies[2][0]);
        assert_eq!(d[0].labels[0].loc.span, c.spans.device_bodies[1][0]);
    }

    #[test]
    fn a_body_below_the_floor_and_one_on_it() {
        assert_eq!(found("", &cube("crate", [0.0, 0.8, 0.1])), []);
        assert_eq!(
            found("", &cube("crate", [0.0, 0.8, 0.05])),
            [(
                Code::E4010,
                "body 1 of the obstacle `crate` reaches 0.050 m below the floor".to_string()
            )]
        );
    }

    #[test]
    fn the_base_column_is_the_link_radius_up_to_the_base_joint() {
        // The cube's face 4 cm from the axis enters the column (radius 5 cm)
        // by 1 cm; at 6 cm it is clear, and so it is above the base joint
        // (0.4 m).
        assert_eq!(
            found("", &cube("crate", [0.14, 0.0, 0.1])),
            [(
                Code::E4009,
                "body 1 of the obstacle `crate` stands in the robot's base column, 0.010 m deep"
                    .to_string()
            )]
        );
        assert_eq!(found("", &cube("crate", [0.16, 0.0, 0.1])), []);
        assert_eq!(found("", &cube("crate", [0.0, 0.0, 0.51])), []);
    }

    #[test]
    fn the_search_stops_at_the_diagnostics_shown() {
        // 150 bodies of O on one spot, each in the same wall: 150 overlaps.
        let o = cube("device", [-0.8, 0.0, 0.1]).repeat(150);
        let d = check(
            &cell("", &(o + &cube("wall", [-0.8, 0.05, 0.1]))),
            FileId(0),
        );
        assert_eq!(d.len(), MAX_DIAGNOSTICS);
        assert!(d.iter().all(|d| d.code == Code::E4008));
        let notes = &d[MAX_DIAGNOSTICS - 1].notes;
        assert!(
            notes
                .iter()
                .any(|n| n.contains("stopped after 100 problems")),
            "{notes:?}"
        );
    }
}
