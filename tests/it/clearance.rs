//! `robot.clearance`: the planner keeps the arm at least that far from every
//! body of the scene. The scene is tests/plan/slot.cell.toml, an arm that
//! must pass a wall through a horizontal slot level with its shoulder. The
//! slot's height is 2 (clearance + link radius + edge margin) + ε: with ε > 0
//! the move is planned, and an independent distance check finds the link at
//! least the clearance from the wall all along the path; with ε < 0 it is
//! E4012, where a planner that ignored the clearance (or the margin) would
//! find the path. ε = 0.1 mm, far below what a 1-degree step of joint 2
//! moves the link at the wall (10 mm), so that only the level posture passes.

use torpl::cell::{self, Cell, MAX_JOINTS};
use torpl::diag::{Code, FileId, Files};
use torpl::plan::kinematics::Grid;
use torpl::plan::planned::Planner;

const SLOT: &str = include_str!("../plan/slot.cell.toml");
/// The wall's faces across the arm's swing (m), and its top.
const WALL_X: [f64; 2] = [0.6, 0.7];
const WALL_TOP: f64 = 1.2;
/// The shoulder's height: the slot's centre.
const SHOULDER: f64 = 0.3;
const EPSILON: f64 = 1e-4;

pub(crate) fn load(text: &str) -> Cell {
    let mut files = Files::new();
    let file = files.add("slot.cell.toml", text);
    match cell::parse(file, text) {
        Ok(c) => c,
        Err(d) => panic!("the slot cell is valid: {d:?}"),
    }
}

/// The wall's two boxes, (min, max) corners, around a slot of height `gap`.
fn boxes(gap: f64) -> [([f64; 3], [f64; 3]); 2] {
    let (lo, hi) = (SHOULDER - gap / 2.0, SHOULDER + gap / 2.0);
    [
        ([WALL_X[0], -1.0, 0.0], [WALL_X[1], 1.0, lo]),
        ([WALL_X[0], -1.0, hi], [WALL_X[1], 1.0, WALL_TOP]),
    ]
}

/// The slot cell with its wall, the slot `gap` high.
pub(crate) fn slot(gap: f64) -> String {
    let mut text = SLOT.to_string();
    for (k, (lo, hi)) in boxes(gap).iter().enumerate() {
        let size: Vec<String> = (0..3).map(|i| format!("{}", hi[i] - lo[i])).collect();
        let at: Vec<String> = (0..3)
            .map(|i| format!("{}", (hi[i] + lo[i]) / 2.0))
            .collect();
        text.push_str(&format!(
            "\n[[obstacle]]\nname = \"wall{k}\"\n[[obstacle.body]]\nbox = [{}]\nat = [{}]\n",
            size.join(", "),
            at.join(", ")
        ));
    }
    text
}

/// The slot height at which the level link just passes: twice the
/// clearance, the link radius and the edge margin of the planner of the
/// cell without its wall (the margin depends on the arm alone).
pub(crate) fn critical_gap() -> f64 {
    let cell = load(SLOT);
    let planner = Planner::new(&cell, FileId(0));
    let margin = planner.edge_empty.margin;
    assert!(margin > 0.0);
    2.0 * (cell.robot.clearance + cell.robot.link_radius + margin)
}

fn index(cell: &Cell, name: &str) -> usize {
    cell.position_names()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no position {name}"))
}

/// The move I -> O empty on the slot cell with a slot `gap` high.
fn plan(
    gap: f64,
) -> (
    Cell,
    Planner,
    Result<Vec<Grid>, Box<torpl::diag::Diagnostic>>,
) {
    plan_with_clearance(gap, 0.02)
}

/// The distance from point `p` to the axis-aligned box (lo, hi).
fn box_distance(p: &[f64; 3], (lo, hi): &([f64; 3], [f64; 3])) -> f64 {
    (0..3)
        .map(|i| (lo[i] - p[i]).max(p[i] - hi[i]).max(0.0).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn a_slot_of_twice_clearance_radius_and_margin_plus_epsilon_is_passed_keeping_the_clearance() {
    let gap = critical_gap() + EPSILON;
    let (cell, planner, path) = plan(gap);
    let path = path.unwrap_or_else(|d| panic!("the slot {gap} m high is passed: {d:?}"));
    let n = planner.arm.joints();
    // The link's least distance to the wall over the path, every edge at 32
    // points and the link at 400: by the wall's boxes themselves, not the
    // planner's test.
    let walls = boxes(gap);
    let mut least = f64::INFINITY;
    let mut crossed = false;
    let mut q = [0.0; MAX_JOINTS];
    let mut p = [nalgebra::Vector3::zeros(); MAX_JOINTS + 1];
    for w in path.windows(2) {
        for m in 0..=32 {
            planner
                .arm
                .between(&w[0], &w[1], f64::from(m) / 32.0, &mut q);
            planner.arm.skeleton(&q[..n], &mut p);
            let (a, b) = (p[1], p[2]);
            for k in 0..=400 {
                let x = a + (b - a) * (f64::from(k) / 400.0);
                let x = [x.x, x.y, x.z];
                crossed |= x[0] >= WALL_X[0] && x[0] <= WALL_X[1];
                for wall in &walls {
                    least = least.min(box_distance(&x, wall));
                }
            }
        }
    }
    assert!(crossed, "the path goes through the wall's slot");
    let kept = least - cell.robot.link_radius;
    assert!(
        kept >= cell.robot.clearance - 1e-9,
        "the link keeps {kept} m from the wall, less than the clearance {}",
        cell.robot.clearance
    );
}

#[test]
fn a_slot_epsilon_lower_is_e4012_where_no_clearance_would_pass() {
    let gap = critical_gap() - EPSILON;
    let (_, _, path) = plan(gap);
    let d = match path {
        Err(d) => d,
        Ok(p) => panic!(
            "the slot {gap} m high does not keep the clearance, yet a path of {} configurations was found",
            p.len()
        ),
    };
    assert_eq!(d.code, Code::E4012, "{d:?}");
    assert!(d.message.contains("clearance of 0.020 m"), "{}", d.message);
    // Without the clearance the same slot is passed: the E4012 is the
    // clearance's.
    let (_, _, bare) = plan_with_clearance(gap, 0.0);
    assert!(bare.is_ok(), "{bare:?}");
}

/// [`plan`] with the cell's clearance replaced.
fn plan_with_clearance(
    gap: f64,
    clearance: f64,
) -> (
    Cell,
    Planner,
    Result<Vec<Grid>, Box<torpl::diag::Diagnostic>>,
) {
    let text = slot(gap).replace("clearance = 0.02", &format!("clearance = {clearance}"));
    let cell = load(&text);
    assert_eq!(cell.robot.clearance, clearance);
    let planner = Planner::new(&cell, FileId(0));
    let (from, to) = (index(&cell, "I"), index(&cell, "O"));
    let path = planner
        .start_at(from)
        .and_then(|c| planner.plan(from, to, false, &c))
        .map(|m| m.path.configs);
    (cell, planner, path)
}

#[test]
fn the_clearance_is_in_the_scene_hash() {
    let a = load(SLOT);
    let b = load(&SLOT.replace("clearance = 0.02", "clearance = 0.03"));
    let c = load(&SLOT.replace("clearance = 0.02\n", ""));
    assert_eq!(c.robot.clearance, 0.0);
    let h = torpl::plan::planned::scene_hash;
    assert_ne!(h(&a), h(&b));
    assert_ne!(h(&a), h(&c));
    assert_eq!(h(&a), h(&load(SLOT)));
}

#[test]
fn a_clearance_that_leaves_no_room_to_park_is_e4002_saying_so() {
    // I's configurations hold the link along -y, 0.55 m from the wall's
    // face at x = 0.6 beyond its radius: a clearance of 0.6 m leaves none
    // of them free, 0.5 m leaves them free.
    let gap = critical_gap() + EPSILON;
    let park = |clearance: f64| {
        let text = slot(gap).replace("clearance = 0.02", &format!("clearance = {clearance}"));
        Planner::new(&load(&text), FileId(0)).c_park()
    };
    let d = park(0.6).expect_err("no room to park");
    assert_eq!(d.code, Code::E4002, "{d:?}");
    assert!(
        d.notes
            .iter()
            .any(|n| n.contains("0.600 m thicker for `robot.clearance`")),
        "{:?}",
        d.notes
    );
    assert!(park(0.5).is_ok());
    // Without a clearance the arm parks too.
    let cell = load(&slot(gap).replace("clearance = 0.02", "clearance = 0"));
    assert!(Planner::new(&cell, FileId(0)).c_park().is_ok());
}
