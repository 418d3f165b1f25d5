//! The smoothed path (issue 18): shortcut, then shortened against the
//! effector's path length. On every move of the example, around the wall of
//! the planning tests at 1, 2 and 3 degree steps and through the clearance
//! test's slot, it is no longer than the A* path and collision-free by a
//! check of its own (the shapes at their true size, at points no joint moves
//! more than 0.1 degree apart); it keeps to the joint limits, and is the
//! same every time.

use super::plan_scenes::{EXAMPLE_MOVES, WALL, cell_text};
use torpl::cell::{Cell, Criterion};
use torpl::diag::{FileId, Files};
use torpl::plan::planned::{Motion, Planner};
use torpl::plan::smooth::effector_length;
use torpl::plan::trajectory::Spline;

fn mill_lathe() -> Cell {
    let mut files = Files::new();
    torpl::cell::load(&mut files, "programs/mill-lathe/mill-lathe.cell.toml")
        .expect("the example cell is valid")
        .0
}

fn wall(step: f64) -> Cell {
    torpl::cell::parse(FileId(0), &cell_text(step, "parking", WALL))
        .expect("the wall scene is valid")
}

fn index(cell: &Cell, name: &str) -> usize {
    cell.position_names()
        .position(|n| n == name)
        .expect("a position of the scene")
}

/// The move's A* path length and its motion, planned from the start
/// configuration `torpl plan --from` uses.
fn motion(cell: &Cell, planner: &Planner, from: &str, to: &str, holding: bool) -> (f64, Motion) {
    let (f, t) = (index(cell, from), index(cell, to));
    let c_init = planner.start_at(f).expect("a start configuration");
    let path = planner.plan(f, t, holding, &c_init).expect("a path").path;
    let m = planner
        .motion(f, t, holding, &path, Criterion::Time)
        .expect("feasible");
    (path.effector_length, m)
}

/// A scene's name, its cell and the moves tested on it.
type Scene = (String, Cell, Vec<(&'static str, &'static str, bool)>);

/// The example's moves, the wall's at three steps, and the slot's move
/// (empty: the part does not pass) through a slot 1 mm higher than the
/// link needs.
fn scenes() -> Vec<Scene> {
    let mut s = vec![(
        "mill-lathe".to_string(),
        mill_lathe(),
        EXAMPLE_MOVES.to_vec(),
    )];
    for step in [1.0, 2.0, 3.0] {
        s.push((
            format!("wall at {step} deg"),
            wall(step),
            vec![("A", "E", false), ("A", "E", true)],
        ));
    }
    let gap = super::clearance::critical_gap() + 1e-3;
    s.push((
        "slot".to_string(),
        super::clearance::load(&super::clearance::slot(gap)),
        vec![("I", "O", false)],
    ));
    s
}

#[test]
fn the_smoothed_effector_path_is_never_longer_than_the_a_star_path() {
    for (scene, cell, moves) in scenes() {
        let planner = Planner::new(&cell, FileId(0));
        for (from, to, holding) in moves {
            let (astar, m) = motion(&cell, &planner, from, to, holding);
            let spline = Spline::through(&m.waypoints).expect("a path");
            let smoothed = effector_length(&planner.arm, &spline);
            assert!(
                smoothed <= astar,
                "{scene} {from} -> {to} holding {holding}: {smoothed} against A*'s {astar}"
            );
            assert!(m.verified, "{scene} {from} -> {to} holding {holding}");
        }
    }
}

#[test]
fn smoothed_paths_are_free_at_a_tenth_of_a_degree_and_within_the_joint_limits() {
    let tenth = 0.1f64.to_radians();
    for (scene, cell, moves) in scenes() {
        let planner = Planner::new(&cell, FileId(0));
        let n = planner.arm.joints();
        for (from, to, holding) in moves {
            let (_, m) = motion(&cell, &planner, from, to, holding);
            let (f, t) = (index(&cell, from), index(&cell, to));
            let mut probe = planner.probe(f, t, holding);
            probe.margin = 0.0;
            let spline = Spline::through(&m.waypoints).expect("a path");
            // Points so close that no joint moves more than 0.1 degree
            // between two: the slope's largest entry bounds the motion.
            let slope = (0..=2000)
                .flat_map(|k| spline.eval(spline.length() * f64::from(k) / 2000.0).1)
                .fold(0.0f64, |a, v| a.max(v.abs()));
            let count = ((spline.length() * 1.1 * slope / tenth).ceil() as usize).max(2);
            let mut last = spline.eval(0.0).0;
            for k in 0..=count {
                let q = spline.eval(spline.length() * k as f64 / count as f64).0;
                let moved = q
                    .iter()
                    .zip(&last)
                    .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
                assert!(
                    moved <= tenth,
                    "{scene} {from} -> {to}: {moved} rad between samples"
                );
                for (i, v) in q.iter().enumerate().take(n) {
                    let (lo, hi) = planner.arm.limits(i);
                    assert!(
                        (lo..=hi).contains(v),
                        "{scene} {from} -> {to}: joint {} at {v} outside [{lo}, {hi}]",
                        i + 1
                    );
                }
                assert!(
                    planner.scene.collides(&planner.arm, &probe, &q).is_none(),
                    "{scene} {from} -> {to} holding {holding}: {q:?}"
                );
                last = q;
            }
        }
    }
}

#[test]
fn the_smoothed_path_is_the_same_every_time() {
    let cell = wall(3.0);
    let once = |_| {
        let planner = Planner::new(&cell, FileId(0));
        motion(&cell, &planner, "A", "E", true).1.waypoints
    };
    let (a, b) = (once(0), once(1));
    let bits = |w: &[Vec<f64>]| -> Vec<u64> { w.iter().flatten().map(|v| v.to_bits()).collect() };
    assert_eq!(bits(&a), bits(&b));
}
