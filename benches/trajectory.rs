//! Trajectory speed: the time-optimal and energy-optimal motions of the
//! mill-lathe arm along a swing from the miller to the lathe (a path of 81
//! configurations, base, shoulder and elbow all moving), at the default grids.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use torpl::cell::Criterion as Goal;
use torpl::diag::Files;
use torpl::plan::dynamics::Arm;
use torpl::plan::trajectory::{ENERGY_GRID, Spline, TIME_GRID, optimal};

fn bench(c: &mut Criterion) {
    let mut files = Files::new();
    let (cell, _) = torpl::cell::load(&mut files, "programs/mill-lathe/mill-lathe.cell.toml")
        .expect("the example cell");
    let arm = Arm::from_robot(&cell.robot, cell.parts[0].mass);
    let path: Vec<Vec<f64>> = (0..=80)
        .map(|k| {
            let f = k as f64 / 80.0;
            vec![
                -0.44 + 1.4 * f,
                0.75 - 0.2 * (3.0 * f).sin(),
                -1.2 + 0.3 * f,
            ]
        })
        .collect();
    let spline = Spline::through(&path).expect("a path");
    for goal in [Goal::Time, Goal::Energy] {
        let t = optimal(&arm, &spline, goal).expect("feasible");
        println!(
            "{goal:?}: {:.3} s, effort {:.3}, grid {}",
            t.duration,
            t.energy,
            match goal {
                Goal::Time => format!("{TIME_GRID} segments"),
                Goal::Energy => format!("{} x {}", ENERGY_GRID.0, ENERGY_GRID.1),
            }
        );
    }
    let mut group = c.benchmark_group("trajectory/mill-lathe-swing");
    group.bench_function("time-optimal", |b| {
        b.iter(|| black_box(optimal(&arm, &spline, Goal::Time).map(|t| t.duration)))
    });
    group.bench_function("energy-optimal", |b| {
        b.iter(|| black_box(optimal(&arm, &spline, Goal::Energy).map(|t| t.duration)))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
