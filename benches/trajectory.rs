//! Trajectory speed: the time-optimal and energy-optimal motions along every
//! move of the mill-lathe example (the kinds of move its programs make, each
//! planned from where the previous one ended, eq. 49), at the default grids.
//! Each move's duration, effort and the time of smoothing plus trajectory
//! are printed once; criterion times the trajectory alone per move (the
//! spline is made once), and the whole `Planner::motion` (smoothing, its
//! collision check and the trajectory) for the set.
//!
//! `smoothing/...`: the smoothing alone (issue 18's target: at most 20 ms a
//! move), on each of the example's moves and on the wall scene of the
//! planning tests at 1 degree (A -> E, empty and holding).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Instant;
use torpl::cell::Criterion as Goal;
use torpl::diag::Files;
use torpl::plan::path::PathStar;
use torpl::plan::planned::Planner;
use torpl::plan::smooth::smooth;
use torpl::plan::trajectory::{ENERGY_GRID, Spline, TIME_GRID, optimal};

mod common;
use common::{CELL, MOVES, plan_scenes};

struct Planned {
    label: String,
    from: usize,
    to: usize,
    holding: bool,
    path: PathStar,
}

fn bench(c: &mut Criterion) {
    let mut files = Files::new();
    let (cell, file) = torpl::cell::load(&mut files, CELL).expect("the example cell");
    let planner = Planner::new(&cell, file);
    let idx = |n: &str| cell.position_names().position(|p| p == n).unwrap_or(0);
    let mut here = (planner.parking(), planner.c_park().ok());
    let mut moves = Vec::new();
    for &(from, to, holding) in MOVES {
        let (f, t) = (idx(from), idx(to));
        let c_init = match here {
            (p, Some(c)) if p == f => c,
            _ => planner.start_at(f).expect("a start configuration"),
        };
        let path = planner.plan(f, t, holding, &c_init).expect("a path").path;
        here = (t, Some(path.c_final()));
        let how = if holding { "holding" } else { "empty" };
        moves.push(Planned {
            label: format!("{from}->{to}-{how}"),
            from: f,
            to: t,
            holding,
            path,
        });
    }
    println!(
        "grids: time {TIME_GRID} segments, energy {} x {} levels",
        ENERGY_GRID.0,
        ENERGY_GRID.1 + 1
    );
    let mut splines = Vec::new();
    for m in &moves {
        for goal in [Goal::Time, Goal::Energy] {
            let started = Instant::now();
            let motion = planner
                .motion(m.from, m.to, m.holding, &m.path, goal)
                .expect("feasible");
            println!(
                "{:<18} {:<6}  {:.3} s  effort {:.3}  {} waypoints  smoothing + trajectory {:.2} ms",
                m.label,
                format!("{goal:?}"),
                motion.trajectory.duration,
                motion.trajectory.energy,
                motion.waypoints.len(),
                started.elapsed().as_secs_f64() * 1e3
            );
            if goal == Goal::Time {
                let arm = if m.holding {
                    planner.dynamics_holding.clone()
                } else {
                    planner.dynamics_empty.clone()
                };
                let spline = Spline::through(&motion.waypoints).expect("a path");
                splines.push((m.label.clone(), arm, spline));
            }
        }
    }
    let mut group = c.benchmark_group("trajectory/mill-lathe");
    group.sample_size(20);
    for (label, arm, spline) in &splines {
        for goal in [Goal::Time, Goal::Energy] {
            group.bench_function(format!("{label}/{goal:?}"), |b| {
                b.iter(|| black_box(optimal(arm, spline, goal).map(|t| t.duration)))
            });
        }
    }
    group.bench_function("every-move/motion/Time", |b| {
        b.iter(|| {
            for m in &moves {
                let r = planner.motion(m.from, m.to, m.holding, &m.path, Goal::Time);
                black_box(r.map(|t| t.trajectory.duration).ok());
            }
        })
    });
    group.finish();

    // The smoothing alone: the example's moves, then the wall's.
    let wall_text = plan_scenes::cell_text(1.0, "parking", plan_scenes::WALL);
    let wall = torpl::cell::parse(file, &wall_text).expect("the wall scene");
    let wall_planner = Planner::new(&wall, file);
    let widx = |n: &str| wall.position_names().position(|p| p == n).unwrap_or(0);
    let mut sets: Vec<(&Planner, Planned)> = moves.into_iter().map(|m| (&planner, m)).collect();
    for holding in [false, true] {
        let (f, t) = (widx("A"), widx("E"));
        let c_init = wall_planner.start_at(f).expect("a start configuration");
        let path = wall_planner
            .plan(f, t, holding, &c_init)
            .expect("a path")
            .path;
        let how = if holding { "holding" } else { "empty" };
        sets.push((
            &wall_planner,
            Planned {
                label: format!("wall-1deg-A->E-{how}"),
                from: f,
                to: t,
                holding,
                path,
            },
        ));
    }
    let smoothing = |p: &Planner, m: &Planned| {
        let arm = if m.holding {
            &p.dynamics_holding
        } else {
            &p.dynamics_empty
        };
        smooth(
            &p.arm,
            &p.scene,
            &p.probe(m.from, m.to, m.holding),
            p.edge(m.holding),
            &m.path.configs,
            &arm.velocity_max,
        )
    };
    for (p, m) in &sets {
        let started = Instant::now();
        let s = smoothing(p, m).expect("a path of two configurations or more");
        println!(
            "{:<26} smoothing {:.2} ms, {} waypoints, {} points checked",
            m.label,
            started.elapsed().as_secs_f64() * 1e3,
            s.waypoints.len(),
            s.collision_tests
        );
    }
    let mut group = c.benchmark_group("smoothing");
    group.sample_size(10);
    for (p, m) in &sets {
        group.bench_function(&m.label, |b| b.iter(|| black_box(smoothing(p, m))));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
