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
use torpl::plan::trajectory::{Spline, TIME_GRID, time_optimal};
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
