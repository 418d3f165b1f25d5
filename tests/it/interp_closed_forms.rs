//! The interpreter's timing against closed forms derived by hand, and the
//! report's accounting identities on every example program.
//!
//! Lines here: tooling per machine, pickup τ_u = `U` and place τ_p = `P` at
//! every device, and a move time τ(i, j) that differs for every pair and
//! direction (so that a formula using the wrong move is caught), 0 when the
//! robot stays where it is.

use torpl::cell::Criterion;
use torpl::check::LineNames;
use torpl::cli::Outcome;
use torpl::cli::run::{RunArgs, execute};
use torpl::diag::FileId;
use torpl::interp::{Ending, Interpreter, run};
use torpl::line::{LineSpec, Report, Stop};
use torpl::plan::estimate::MoveTable;
use torpl::report::{RunEnd, RunReport};

const U: f64 = 1.25;
const P: f64 = 1.75;

/// Empty moves e(i, j) and holding moves h(i, j), seconds.
fn e(i: usize, j: usize) -> f64 {
    if i == j {
        0.0
    } else {
        1.0 + 0.5 * i.abs_diff(j) as f64 + 0.125 * j as f64 + 0.0625 * i as f64
    }
}
fn h(i: usize, j: usize) -> f64 {
    if i == j {
        0.0
    } else {
        2.0 + 0.25 * j as f64 + 0.03125 * i as f64
    }
}

/// The paper's loop (TORPL.md section 2, without the parking move: the robot
/// starts at the feeder).
const SCAN: &str = "\
LOOP
  FOR i = 0 TO N
    IF M[i] EQ READY AND M[i+1] EQ FREE THEN
      MOVE EMPTY TO M[i]
      PICKUP part AT M[i]
      MOVE HOLDING part TO M[i+1]
      PLACE part ON M[i+1]
      START M[i+1]
    END IF
  END FOR
END LOOP
";

fn scan_report(tooling: &[f64], parts: u64) -> Report {
    let n = tooling.len() + 2;
    let mut t = vec![0.0];
    t.extend_from_slice(tooling);
    t.push(0.0);
    let spec = LineSpec::new(t, vec![U; n], vec![P; n]);
    let names = LineNames {
        devices: (0..n).map(|j| format!("D{j}")).collect(),
        positions: Vec::new(),
        parts: vec!["part".to_string()],
    };
    let parsed = torpl::syntax::parse(FileId(0), SCAN);
    let table = MoveTable::from_fn(n, |i, j, holding| if holding { h(i, j) } else { e(i, j) });
    let interp = Interpreter::new(
        FileId(0),
        &parsed.program,
        &names,
        &spec,
        table,
        Criterion::Time,
        0,
    )
    .expect("the program compiles");
    let out = run(interp, &spec, Stop::Parts(parts), ()).expect("a valid line");
    assert_eq!(out.ending, Ending::Frame);
    out.report
}

fn assert_close(got: f64, want: f64) {
    assert!(
        (got - want).abs() <= 1e-9 * want.abs().max(1.0),
        "got {got}, want {want}"
    );
}

/// One machine. From the robot's return to the feeder: pick the part up
/// (U), carry it to M1 (h01) and place it (P); with M1 WORKING nothing is
/// eligible, so the loop waits τ1; then unload M1 (it stands there: U),
/// carry the part to the output (h12), place it (P), and go back to the
/// feeder (e20):
///   C = e20 + U + h01 + P + τ1 + U + h12 + P.
/// With τ1 = 0 the robot alone sets the cycle (the machine finishes the
/// instant it is loaded, and the same FOR pass unloads it).
#[test]
fn one_machine_cycle_is_the_robots_round_plus_the_tooling() {
    for tau1 in [0.0, 3.0, 600.0] {
        let r = scan_report(&[tau1], 50);
        let want = e(2, 0) + U + h(0, 1) + P + tau1 + U + h(1, 2) + P;
        assert_close(r.cycle_time.expect("a cycle time"), want);
        // The first part: no return to the feeder yet.
        let first = U + h(0, 1) + P + tau1 + U + h(1, 2) + P;
        assert_close(r.sim_time, first + 49.0 * want);
    }
}

/// Two machines, robot-bound (τ1 = τ2 = 0): each pass of the FOR carries a
/// part from the feeder through M1 and M2 to the output, and the next pass
/// begins at the output:
///   C = e30 + 3 U + h01 + h12 + h23 + 3 P.
#[test]
fn two_machines_bound_by_the_robot() {
    let r = scan_report(&[0.0, 0.0], 40);
    let want = e(3, 0) + 3.0 * U + h(0, 1) + h(1, 2) + h(2, 3) + 3.0 * P;
    assert_close(r.cycle_time.expect("a cycle time"), want);
}

/// Two machines, bound by M1 (τ1 = 500 s, τ2 = 2 s). In steady state the
/// robot loads M1 from the feeder, unloads M2 to the output in the same FOR
/// pass (e12 + U + h23 + P, M2 having finished: τ2 is short), waits for M1
/// at the output, then moves M1's part to M2 (e31 + U + h12 + P) and loads
/// M1 again (e20 + U + h01 + P):
///   C = τ1 + e31 + U + h12 + P + e20 + U + h01 + P.
#[test]
fn two_machines_bound_by_the_first_machine() {
    let r = scan_report(&[500.0, 2.0], 40);
    let want = 500.0 + e(3, 1) + U + h(1, 2) + P + e(2, 0) + U + h(0, 1) + P;
    assert_close(r.cycle_time.expect("a cycle time"), want);
}

fn example(path: &str, stop: Stop) -> RunReport {
    let r = execute(&RunArgs {
        file: path.into(),
        cell: None,
        stop,
        criterion: None,
        trace: None,
        report: None,
        window: None,
        no_parts: false,
        cache: None,
        replications: 1,
        seed: None,
        warmup_parts: None,
    });
    assert!(r.diagnostics.is_empty(), "{path}: {:?}", r.diagnostics);
    assert_eq!(r.outcome, Outcome::Ok);
    r.report.expect("a report")
}

fn identities(path: &str, r: &RunReport) {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * b.abs().max(1.0);
    for d in &r.devices {
        assert!(
            close(d.free + d.ready + d.working, 1.0),
            "{path}: {} fractions",
            d.name
        );
    }
    let robot =
        r.robot.move_empty + r.robot.move_holding + r.robot.pickup + r.robot.place + r.robot.idle;
    assert!(
        close(robot, r.sim_time),
        "{path}: robot {robot} vs sim_time {}",
        r.sim_time
    );
    let f = r.flow_time.expect("parts were delivered");
    assert!(
        close(f.processing + f.transfer + f.waiting, f.mean),
        "{path}: flow time parts"
    );
    let moved: f64 = r.moves.iter().map(|m| m.count as f64 * m.duration).sum();
    assert!(
        close(moved, r.robot.move_empty + r.robot.move_holding),
        "{path}: moves"
    );
}

#[test]
fn every_example_runs_and_its_report_adds_up() {
    for path in [
        "programs/mill-lathe/line_service.torpl",
        "programs/mill-lathe/line_service_pnp.torpl",
        "programs/mill-lathe/line_service_nearest.torpl",
        "programs/five-machine/line_service.torpl",
        "programs/five-machine/line_service_nearest.torpl",
    ] {
        let r = example(path, Stop::Parts(30));
        assert_eq!(r.end, RunEnd::Details);
        assert_eq!(r.details_completed, 30);
        identities(path, &r);
        // Cut in the middle of operations, the accounts still close.
        let r = example(path, Stop::Horizon(5000.0));
        assert_eq!(r.end, RunEnd::Horizon);
        assert_eq!(r.sim_time, 5000.0);
        identities(path, &r);
    }
}

/// The paper's loop and PICK-AND-PLACE are the same program.
#[test]
fn pick_and_place_runs_as_its_four_statements() {
    let a = example("programs/mill-lathe/line_service.torpl", Stop::Parts(20));
    let b = example(
        "programs/mill-lathe/line_service_pnp.torpl",
        Stop::Parts(20),
    );
    assert_eq!(a.sim_time, b.sim_time);
    assert_eq!(a.robot, b.robot);
}

/// The bottleneck of the scan program on a hand-made line of `tooling`.
fn bottleneck(tooling: &[f64]) -> torpl::report::bottleneck::Bottleneck {
    let r = scan_report(tooling, 40);
    let n = tooling.len() + 2;
    let mut t = vec![0.0];
    t.extend_from_slice(tooling);
    t.push(0.0);
    let names: Vec<String> = (0..n).map(|j| format!("D{j}")).collect();
    let line = torpl::report::bottleneck::Line {
        tooling: &t,
        pickup: &vec![U; n],
        place: &vec![P; n],
        names: &names,
    };
    torpl::report::bottleneck::of(&line, &r).expect("a cycle time")
}

/// τ1 = 500 s binds (the cycle of `two_machines_bound_by_the_first_machine`
/// is τ1 and the robot's reload of D1): the report names D1, with its
/// tooling, and the robot idle most of the time.
#[test]
fn a_machine_bound_line_names_the_machine() {
    use torpl::report::bottleneck::Kind;
    let b = bottleneck(&[500.0, 2.0]);
    assert_eq!((b.resource.as_str(), b.kind), ("D1", Kind::Machine));
    assert_eq!(b.tooling, Some(500.0));
    assert!(b.share > 0.98 && b.share <= 1.0 + 1e-9, "{}", b.share);
    assert!(b.robot_utilisation < 0.1, "{}", b.robot_utilisation);
}

/// τ1 = τ2 = 0: the robot never waits (`two_machines_bound_by_the_robot`),
/// and the report names it, busy all the time.
#[test]
fn a_robot_bound_line_names_the_robot() {
    use torpl::report::bottleneck::Kind;
    let b = bottleneck(&[0.0, 0.0]);
    assert_eq!((b.resource.as_str(), b.kind), ("robot", Kind::Robot));
    assert!(b.share > 0.99, "{}", b.share);
    assert_eq!(b.tooling, None);
}
