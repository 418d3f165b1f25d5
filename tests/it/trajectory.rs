//! Trajectories along the example's planned moves (issue 5): the move time
//! of `torpl plan` and `torpl run` is the duration of the time- or
//! energy-optimal motion along the smoothed path, which keeps to the torque
//! limits, converges with the grid, and is collision-free; E5001 where the
//! arm cannot follow the path.

use torpl::cell::{Cell, Criterion};
use torpl::cli::Outcome;
use torpl::cli::plan::{PlanArgs, execute as plan};
use torpl::cli::run::{RunArgs, execute as run};
use torpl::diag::{FileId, Files};
use torpl::line::Stop;
use torpl::plan::path::PathStar;
use torpl::plan::planned::Planner;
use torpl::plan::trajectory::{Spline, TIME_GRID, Trajectory, time_collocated, time_optimal};
use torpl::plan::{MoveSource, dynamics};

const CELL: &str = "programs/mill-lathe/mill-lathe.cell.toml";

fn cell() -> (Cell, FileId) {
    let mut files = Files::new();
    torpl::cell::load(&mut files, CELL).expect("the example cell is valid")
}

/// The cheap moves of the example (a swing of about 80 degrees each), so
/// that the debug build plans them quickly.
const MOVES: &[(&str, &str, bool)] = &[("I", "A", true), ("A", "B", false), ("A", "B", true)];

fn index(cell: &Cell, name: &str) -> usize {
    cell.position_names()
        .position(|n| n == name)
        .expect("a position of the example")
}

/// Each of [`MOVES`] as (from, to, holding, position indices, path*),
/// planned from the start configuration `torpl plan --from` uses.
fn planned(
    cell: &Cell,
    planner: &Planner,
) -> Vec<(&'static str, &'static str, bool, usize, usize, PathStar)> {
    MOVES
        .iter()
        .map(|&(from, to, holding)| {
            let (f, t) = (index(cell, from), index(cell, to));
            let c_init = planner.start_at(f).expect("a start configuration");
            let path = planner.plan(f, t, holding, &c_init).expect("a path").path;
            (from, to, holding, f, t, path)
        })
        .collect()
}

#[test]
fn the_example_moves_keep_to_the_limits_converge_and_trade_time_for_energy() {
    let (cell, file) = cell();
    let planner = Planner::new(&cell, file);
    for (from, to, holding, f, t, path) in planned(&cell, &planner) {
        let fast = planner
            .motion(f, t, holding, &path, Criterion::Time)
            .expect("feasible");
        let thrifty = planner
            .motion(f, t, holding, &path, Criterion::Energy)
            .expect("feasible");
        let what = format!("{from} -> {to} holding={holding}");
        assert!(fast.verified && thrifty.verified, "{what}");
        // Shortcut: fewer waypoints than path*, both ends kept.
        assert!(fast.waypoints.len() < path.configs.len(), "{what}");
        assert_eq!(fast.waypoints[0], planner.arm.angles(&path.configs[0]));
        assert_eq!(
            fast.waypoints[fast.waypoints.len() - 1],
            planner.arm.angles(&path.c_final())
        );
        let (ft, et) = (&fast.trajectory, &thrifty.trajectory);
        assert!(
            ft.duration > 0.1 && ft.duration < 5.0,
            "{what}: {}",
            ft.duration
        );
        assert!(
            et.duration > ft.duration && et.energy < ft.energy,
            "{what}: energy optimum {} s {} vs time optimum {} s {}",
            et.duration,
            et.energy,
            ft.duration,
            ft.energy
        );
        // Re-evaluated by the inverse dynamics with the payload, the torques
        // stay within 2% of the limits (they are met at each segment's start).
        let arm = if holding {
            &planner.dynamics_holding
        } else {
            &planner.dynamics_empty
        };
        for traj in [ft, et] {
            let first = &traj.samples[0];
            let last = &traj.samples[traj.samples.len() - 1];
            assert_eq!((first.sdot, last.sdot), (0.0, 0.0), "{what}: rest to rest");
            assert!((last.t - traj.duration).abs() < 1e-9);
            for s in &traj.samples {
                let u = arm.inverse(&s.q, &s.qd, &s.qdd);
                for (i, (u, m)) in u.iter().zip(&arm.torque_max).enumerate() {
                    assert!(
                        u.abs() <= 1.02 * m,
                        "{what}: joint {} at {u} against {m} (s = {})",
                        i + 1,
                        s.s
                    );
                }
            }
        }
        // Doubling the grid changes the time optimum by under 0.5%.
        let spline = Spline::through(&fast.waypoints).expect("a path");
        let fine = time_optimal(arm, &spline, 2 * TIME_GRID).expect("feasible");
        let change = (fine.duration / ft.duration - 1.0).abs();
        assert!(change < 0.005, "{what}: {change}");
    }
}

#[test]
fn the_smoothed_path_is_collision_free_by_a_finer_check() {
    let (cell, file) = cell();
    let planner = Planner::new(&cell, file);
    for (from, to, holding, f, t, path) in planned(&cell, &planner) {
        let m = planner
            .motion(f, t, holding, &path, Criterion::Time)
            .expect("feasible");
        // Every trajectory sample, and 4,000 points of the spline, with the
        // shapes at their true size (no margin).
        let mut probe = planner.probe(f, t, holding);
        probe.margin = 0.0;
        let spline = Spline::through(&m.waypoints).expect("a path");
        let points = (0..=4000).map(|k| spline.eval(spline.length() * f64::from(k) / 4000.0).0);
        for q in m
            .trajectory
            .samples
            .iter()
            .map(|s| s.q.clone())
            .chain(points)
        {
            assert!(
                planner.scene.collides(&planner.arm, &probe, &q).is_none(),
                "{from} -> {to}: {q:?}"
            );
        }
    }
}

#[test]
fn torpl_plan_prints_the_trajectory_with_every_key() {
    let r = plan(&PlanArgs {
        cell: std::path::Path::new(CELL),
        from: "A",
        to: "B",
        holding: false,
        from_config: None,
        to_config: None,
        criterion: None,
        cache: None,
        timings: false,
        report: None,
    });
    assert_eq!(r.outcome, Outcome::Ok);
    let (json, human) = r.output.expect("a planned move");
    let t = &json["trajectory"];
    for key in ["duration", "energy", "samples", "waypoints", "criterion"] {
        assert!(!t[key].is_null(), "trajectory.{key}");
    }
    let samples = t["samples"].as_array().expect("samples");
    assert_eq!(samples.len(), TIME_GRID + 1);
    for key in ["t", "s", "sdot", "q", "qd", "qdd", "torque"] {
        assert!(!samples[1][key].is_null(), "samples[].{key}");
    }
    assert_eq!(samples[1]["q"].as_array().map(Vec::len), Some(3));
    let duration = t["duration"].as_f64().expect("a number");
    assert!(
        human.contains(&format!("trajectory     {duration:.3} s")),
        "{human}"
    );
}

#[test]
fn torpl_run_times_planned_moves_by_either_criterion() {
    let path = std::path::PathBuf::from("programs/mill-lathe/line_service.torpl");
    let report = |criterion| {
        let r = run(&RunArgs {
            file: path.clone(),
            cell: None,
            stop: Stop::Parts(3),
            criterion: Some(criterion),
            trace: None,
            report: None,
            window: None,
            no_parts: false,
            cache: None,
            replications: 1,
            seed: None,
            warmup_parts: None,
        });
        assert_eq!(r.outcome, Outcome::Ok, "{:?}", r.diagnostics);
        r.report.expect("a report")
    };
    let (fast, thrifty) = (report(Criterion::Time), report(Criterion::Energy));
    assert_eq!(fast.moves.len(), thrifty.moves.len());
    for (a, b) in fast.moves.iter().zip(&thrifty.moves) {
        assert_eq!((&a.from, &a.to, a.holding), (&b.from, &b.to, b.holding));
        assert_eq!(a.source, MoveSource::Planned);
        let (ea, eb) = (a.energy.expect("planned"), b.energy.expect("planned"));
        assert!(
            b.duration > a.duration && eb < ea,
            "{} -> {}: {} s {ea} vs {} s {eb}",
            a.from,
            a.to,
            a.duration,
            b.duration
        );
    }
}

#[test]
fn a_path_the_shoulder_cannot_hold_is_e5001_naming_the_joint() {
    let r = plan(&PlanArgs {
        cell: std::path::Path::new("tests/runtime/weak-shoulder.cell.toml"),
        from: "I",
        to: "A",
        holding: true,
        from_config: None,
        to_config: None,
        criterion: None,
        cache: None,
        timings: false,
        report: None,
    });
    assert_eq!(r.outcome, Outcome::ProgramErrors);
    let codes: Vec<&str> = r.diagnostics.iter().map(|d| d.code.as_str()).collect();
    assert_eq!(codes, ["E5001"]);
    assert!(r.diagnostics[0].message.contains("joint 2"));
    // The path is still there; the trajectory is null.
    let (json, _) = r.output.expect("the path");
    assert!(json["trajectory"].is_null());
    assert!(
        json["path"]["waypoints"]
            .as_array()
            .is_some_and(|w| w.len() > 1)
    );
    // EMPTY, the same arm moves.
    let empty = plan(&PlanArgs {
        cell: std::path::Path::new("tests/runtime/weak-shoulder.cell.toml"),
        from: "I",
        to: "A",
        holding: false,
        from_config: None,
        to_config: None,
        criterion: None,
        cache: None,
        timings: false,
        report: None,
    });
    assert_eq!(empty.outcome, Outcome::Ok);
    // Gravity alone: the payload's weight at the effector is what breaks it.
    let (cell, _) = {
        let mut files = Files::new();
        torpl::cell::load(&mut files, "tests/runtime/weak-shoulder.cell.toml").expect("valid")
    };
    let heavy = dynamics::Arm::from_robot(&cell.robot, cell.parts[0].mass);
    let light = dynamics::Arm::from_robot(&cell.robot, 0.0);
    let q = [-0.456, 1.066, -1.522];
    assert!(heavy.gravity(&q)[1].abs() > 50.0 && light.gravity(&q)[1].abs() < 50.0);
}

/// The motion a trajectory's samples define, resampled at `per` points a
/// segment: between two samples x = ṡ² linear in s and s̈ constant, the last
/// sample the end of the last segment (its s̈ the last segment's); the worst
/// torque and speed ratios to the limits by [`dynamics::Arm::inverse`], not
/// the planner's own check.
fn resampled_ratios(arm: &dynamics::Arm, sp: &Spline, t: &Trajectory, per: usize) -> (f64, f64) {
    let (mut torque, mut speed) = (0.0f64, 0.0f64);
    for w in t.samples.windows(2) {
        let (x0, x1) = (w[0].sdot.powi(2), w[1].sdot.powi(2));
        let ds = w[1].s - w[0].s;
        let sdd = (x1 - x0) / (2.0 * ds);
        for j in 0..=per {
            let f = j as f64 / per as f64;
            let x = x0 + (x1 - x0) * f;
            let (q, qs, qss) = sp.eval(w[0].s + ds * f);
            let qd: Vec<f64> = qs.iter().map(|v| v * x.sqrt()).collect();
            let qdd: Vec<f64> = qs.iter().zip(&qss).map(|(v, c)| v * sdd + c * x).collect();
            let u = arm.inverse(&q, &qd, &qdd);
            for i in 0..arm.joints() {
                torque = torque.max(u[i].abs() / arm.torque_max[i]);
                if let Some(v) = arm.velocity_max[i] {
                    speed = speed.max(qd[i].abs() / v);
                }
            }
        }
    }
    (torque, speed)
}

/// Both criteria's motions of a planned move keep to every torque and
/// joint speed limit at 20 points of every segment within 1e-6, and the
/// JSON's ratio is the worst of them; returns the time optimum's ratio and
/// its duration's relative excess over the brute force's.
fn keeps_to_the_limits(
    planner: &Planner,
    f: usize,
    t: usize,
    holding: bool,
    path: &PathStar,
    what: &str,
) -> (f64, f64) {
    let arm = if holding {
        &planner.dynamics_holding
    } else {
        &planner.dynamics_empty
    };
    let (mut worst, mut excess) = (0.0f64, 0.0);
    for criterion in [Criterion::Time, Criterion::Energy] {
        let m = planner
            .motion(f, t, holding, path, criterion)
            .expect("feasible");
        let Some(sp) = Spline::through(&m.waypoints) else {
            continue;
        };
        let (torque, speed) = resampled_ratios(arm, &sp, &m.trajectory, 20);
        assert!(
            torque <= 1.0 + 1e-6 && speed <= 1.0 + 1e-6,
            "{what} {criterion:?}: torque {torque}, speed {speed}"
        );
        assert!(m.trajectory.max_limit_ratio <= 1.0 + 1e-6, "{what}");
        assert!(
            (m.trajectory.max_limit_ratio - torque).abs() < 1e-6,
            "{what} {criterion:?}: {} vs {torque}",
            m.trajectory.max_limit_ratio
        );
        if criterion == Criterion::Time {
            worst = worst.max(torque);
            // Against the brute force: the limits met at 40,001 points,
            // where what lies between them is 100 times smaller.
            let brute = time_collocated(arm, &sp, 40_000)
                .expect("feasible")
                .duration;
            excess = m.trajectory.duration / brute - 1.0;
        }
    }
    (worst, excess)
}

/// Every move of the example cycle (the moves `tools/toppra` compares, the
/// long swings across the line among them) keeps to its limits between the
/// grid points, and the time optimum runs at a limit somewhere.
#[test]
fn every_example_move_keeps_to_the_limits_at_every_dense_point() {
    let (cell, file) = cell();
    let planner = Planner::new(&cell, file);
    // Every move of the cycle but the last, the long swing O -> I; each is
    // planned from its own start.
    let cycle = super::plan_scenes::EXAMPLE_MOVES;
    for &(from, to, holding) in &cycle[..cycle.len() - 1] {
        let (f, t) = (index(&cell, from), index(&cell, to));
        let c_init = planner.start_at(f).expect("a start configuration");
        let path = planner.plan(f, t, holding, &c_init).expect("a path").path;
        let what = format!("{from} -> {to} holding={holding}");
        let (worst, excess) = keeps_to_the_limits(&planner, f, t, holding, &path, &what);
        assert!(worst > 0.999, "{what}: no limit binds ({worst})");
        // Within 0.1 % of the brute force, and not faster than it.
        assert!((0.0..1e-3).contains(&excess), "{what}: {excess}");
    }
}

/// The wall scene of the planning tests at `step` degrees: its planner, A's
/// and E's indices, and the start configuration `torpl plan --from A` uses.
fn wall_scene(step: f64) -> (Planner, usize, usize, torpl::plan::kinematics::Grid) {
    use super::plan_scenes::{WALL, cell_text};
    let text = cell_text(step, "parking", WALL);
    let mut files = Files::new();
    let file = files.add("wall.cell.toml", text.clone());
    let cell = torpl::cell::parse(file, &text).expect("the wall scene is valid");
    let planner = Planner::new(&cell, file);
    let (f, t) = (index(&cell, "A"), index(&cell, "E"));
    let c_init = planner.start_at(f).expect("a start configuration");
    (planner, f, t, c_init)
}

/// The wall scene of the planning tests, A -> E around the wall, empty and
/// holding, at 1, 2 and 5 degree steps: the paths whose corners the old
/// collocated motion overshot by up to 17 % between grid points.
#[test]
fn the_moves_around_the_wall_keep_to_the_limits_at_every_dense_point() {
    for step in [1.0, 2.0, 5.0] {
        let (planner, f, t, c_init) = wall_scene(step);
        for holding in [false, true] {
            let path = planner.plan(f, t, holding, &c_init).expect("a path").path;
            let what = format!("wall at {step} deg holding={holding}");
            let (_, excess) = keeps_to_the_limits(&planner, f, t, holding, &path, &what);
            // Within 0.1 % of the brute force, as the example's moves, and
            // never faster: the grid divided by time where the motion is
            // slow (0.34 to 0.50 % on the even grid).
            eprintln!("{what}: {excess:.6} over the brute force");
            assert!((0.0..1e-3).contains(&excess), "{what}: {excess}");
        }
    }
}

/// The brute force is a fair reference for the wall's moves: the 1° EMPTY
/// move (the slowest of them against it on an even grid) refined on 40,000
/// segments, as fine as the brute force's grid, keeps to the limits and is
/// within 0.03 % of it; its default grid, divided by time where the motion
/// is slow, within 0.1 %.
#[test]
fn the_wall_move_refined_as_finely_as_the_brute_force_is_within_three_ten_thousandths_of_it() {
    use torpl::plan::trajectory::time_segments;
    let (planner, f, t, c_init) = wall_scene(1.0);
    let path = planner.plan(f, t, false, &c_init).expect("a path").path;
    let m = planner
        .motion(f, t, false, &path, Criterion::Time)
        .expect("feasible");
    let sp = Spline::through(&m.waypoints).expect("a path");
    let arm = &planner.dynamics_empty;
    let brute = time_collocated(arm, &sp, 40_000)
        .expect("feasible")
        .duration;
    let excess = |segments| {
        let t = time_optimal(arm, &sp, segments).expect("feasible");
        assert!(t.max_limit_ratio <= 1.0 + 1e-6, "{}", t.max_limit_ratio);
        t.duration / brute - 1.0
    };
    let (default, fine) = (excess(time_segments(&sp)), excess(40_000));
    assert!((0.0..3e-4).contains(&fine), "{fine}");
    assert!((0.0..1e-3).contains(&default), "{default}");
    eprintln!(
        "wall 1 deg EMPTY against the brute force: {default:.5} default grid, {fine:.6} on 40,000 segments"
    );
}
