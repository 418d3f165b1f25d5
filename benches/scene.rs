//! The cost of checking a cell's work scene when it is loaded, which `torpl
//! check` and the language server pay on every keystroke (issue 14):
//!
//! - `scene check`: [`torpl::plan::scene_check::check`] (bodies overlapping,
//!   in the base column, below the floor), as every command runs it;
//! - `reach scan of every position`: what a check that every position has a
//!   collision-free configuration within the terminal tolerance would cost,
//!   done as the planner finds E4001 and E4003: the joint-grid scan of the
//!   configurations near each position ([`torpl::plan::kinematics::Arm::near`]),
//!   then the collision test of each until one is free. torpl does not run
//!   this at load time; the bench says why (its time per cell).
//!
//! Both for the mill-lathe (5 positions) and five-machine (8) examples.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use torpl::cell::{self, Cell};
use torpl::diag::{FileId, Files};
use torpl::plan::planned::{NEAR_SCAN_LIMIT, Planner};

const CELLS: &[(&str, &str)] = &[
    ("mill-lathe", "programs/mill-lathe/mill-lathe.cell.toml"),
    (
        "five-machine",
        "programs/five-machine/five-machine.cell.toml",
    ),
];

fn load(path: &str) -> (Cell, FileId) {
    let mut files = Files::new();
    match cell::load(&mut files, path) {
        Ok(ok) => ok,
        Err(d) => panic!("{path} is valid: {d:?}"),
    }
}

/// How many positions have a collision-free configuration within the
/// terminal tolerance (EMPTY, the position's own device left out near it).
fn reachable_positions(planner: &Planner) -> usize {
    (0..planner.positions())
        .filter(|&i| {
            let Some(near) =
                planner
                    .arm
                    .near(&planner.point(i), planner.tolerance, NEAR_SCAN_LIMIT)
            else {
                return false;
            };
            let probe = planner.probe(i, i, false);
            near.within
                .iter()
                .any(|(_, c)| planner.scene.collides_at(&planner.arm, &probe, c).is_none())
        })
        .count()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("scene");
    for (name, path) in CELLS {
        let (cell, file) = load(path);
        assert!(torpl::plan::scene_check::check(&cell, file).is_empty());
        g.bench_function(format!("scene check, {name}"), |b| {
            b.iter(|| black_box(torpl::plan::scene_check::check(&cell, file)))
        });
        let planner = Planner::new(&cell, file);
        assert_eq!(reachable_positions(&planner), planner.positions());
        g.bench_function(format!("reach scan of every position, {name}"), |b| {
            b.iter(|| black_box(reachable_positions(&planner)))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
