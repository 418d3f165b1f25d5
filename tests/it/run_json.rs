//! The run report's per-part data, flow-time spread, delivery period and
//! bottleneck, on the one-machine line of `tests/report/` whose every move
//! is in the override table, so that each figure has a closed form; and the
//! bottleneck on hand-made lines bound by a machine and by the robot.
//!
//! One machine A (τ = 60 s), pickup U = place P = 1 s, moves I → A holding
//! 2.5 s, A → O holding 3.25 s, O → I empty 4.125 s (the robot starts at I).
//! The paper's loop carries each part I → A, waits while A works (the robot
//! stands at A, so its MOVE EMPTY TO A takes 0 s), then A → O, and returns:
//!   flow F = U + 2.5 + P + τ + U + 3.25 + P = 69.75 s,
//!   cycle C = F + 4.125 = 73.875 s.

use torpl::cli::Outcome;
use torpl::cli::run::{RunArgs, execute, json};
use torpl::line::Stop;

const PROGRAM: &str = "tests/report/one_machine.torpl";
const FLOW: f64 = 1.0 + 2.5 + 1.0 + 60.0 + 1.0 + 3.25 + 1.0;
const CYCLE: f64 = FLOW + 4.125;

fn args(parts: u64) -> RunArgs {
    RunArgs {
        file: PROGRAM.into(),
        cell: None,
        stop: Stop::Parts(parts),
        criterion: None,
        trace: None,
        report: None,
        window: None,
        no_parts: false,
        cache: None,
        replications: 1,
        seed: None,
        warmup_parts: None,
    }
}

fn run_json(a: &RunArgs) -> serde_json::Value {
    let r = execute(a);
    assert_eq!(r.outcome, Outcome::Ok, "{:?}", r.diagnostics);
    serde_json::from_str(&json(&r)).expect("one JSON object")
}

fn close(got: &serde_json::Value, want: f64) {
    let g = got.as_f64().unwrap_or(f64::NAN);
    assert!(
        (g - want).abs() <= 1e-9 * want.abs().max(1.0),
        "got {g}, want {want}"
    );
}

#[test]
fn each_part_is_listed_and_its_split_adds_up_to_its_flow_time() {
    let v = run_json(&args(12));
    let parts = v["parts"].as_array().expect("a list of parts");
    assert_eq!(parts.len(), 12);
    for (k, p) in parts.iter().enumerate() {
        let f = |key: &str| p[key].as_f64().expect("a number");
        let flow = f("completion") - f("feeder_pickup");
        let sum = f("processing") + f("transfer") + f("waiting");
        assert!((sum - flow).abs() < 1e-9, "part {}: {sum} vs {flow}", k + 1);
        close(&p["feeder_pickup"], k as f64 * CYCLE);
        close(&p["processing"], 60.0);
        close(&p["waiting"], 0.0);
        assert!(f("waiting") >= 0.0);
    }
    let ft = &v["flow_time"];
    close(&ft["steady_mean"], FLOW);
    close(&ft["min"], FLOW);
    close(&ft["max"], FLOW);
    close(&v["cycle_time"], CYCLE);
    assert_eq!(v["cycle_period"], 1);
    close(&v["cycle_pattern"][0], CYCLE);
    // A binds: its tooling and the robot's least window, U + 3.25 + P, the
    // move back 4.125, U + 2.5 + P, are the whole cycle.
    let b = &v["bottleneck"];
    assert_eq!(
        (b["resource"].as_str(), b["kind"].as_str()),
        (Some("A"), Some("machine"))
    );
    close(&b["share"], 1.0);
    close(&b["reload_window"], CYCLE - 60.0);
    // Busy C − τ per part, less the last return move.
    close(
        &b["robot_utilisation"],
        (12.0 * (CYCLE - 60.0) - 4.125) / (11.0 * CYCLE + FLOW),
    );
}

#[test]
fn no_parts_leaves_the_list_out_and_one_part_has_no_cycle_time() {
    let mut a = args(3);
    a.no_parts = true;
    let v = run_json(&a);
    assert!(v.get("parts").is_none());
    assert_eq!(v["details_completed"], 3);
    let one = run_json(&args(1));
    assert!(one["cycle_time"].is_null(), "{}", one["cycle_time"]);
    assert!(one["cycle_period"].is_null());
    assert!(one["bottleneck"].is_null());
    close(&one["flow_time"]["mean"], FLOW);
}

#[test]
fn the_json_report_of_a_small_line_is_its_snapshot() {
    let v = run_json(&args(4));
    insta::with_settings!({ snapshot_path => "../snapshots", prepend_module_to_snapshot => false, omit_expression => true }, {
        insta::assert_json_snapshot!("run-json-one-machine", v);
    });
}

#[test]
fn the_trace_names_each_rows_part_and_the_start_of_every_operation() {
    let dir = std::env::temp_dir().join(format!("torpl-trace-part-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a writable temporary directory");
    let path = dir.join("trace.csv");
    let mut a = args(3);
    a.trace = Some(path.clone());
    let r = execute(&a);
    assert_eq!(r.outcome, Outcome::Ok);
    let text = std::fs::read_to_string(&path).expect("the trace was written");
    std::fs::remove_dir_all(&dir).ok();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("time,model,event,state,part"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.iter().all(|r| r.len() == 5), "{rows:?}");
    let times: Vec<f64> = rows.iter().map(|r| r[0].parse().expect("a time")).collect();
    assert!(times.windows(2).all(|w| w[0] <= w[1]), "rows in time order");
    let at = |event: &str| -> Vec<(f64, &str)> {
        rows.iter()
            .filter(|r| r[1] == "robot" && r[2] == event)
            .map(|r| (r[0].parse().expect("a time"), r[4]))
            .collect()
    };
    // Part k's pickup at the feeder begins at (k − 1) C; at A after it was
    // carried there and worked on.
    let feeder: Vec<(f64, &str)> = at("begin pickup I");
    assert_eq!(feeder.len(), 3);
    for (k, (t, part)) in feeder.iter().enumerate() {
        assert!((t - k as f64 * CYCLE).abs() < 1e-9, "{t}");
        assert_eq!(*part, (k + 1).to_string());
    }
    let at_a = at("begin pickup A");
    assert!(
        (at_a[0].0 - (1.0 + 2.5 + 1.0 + 60.0)).abs() < 1e-9,
        "{at_a:?}"
    );
    assert_eq!(at_a[0].1, "1");
    // The holding move to O begins as the pickup at A ends, with part 1.
    let carry = at("begin move holding A -> O");
    assert!((carry[0].0 - (at_a[0].0 + 1.0)).abs() < 1e-9);
    assert_eq!(carry[0].1, "1");
    // Every device row says which part: the PLACE on O delivers 1, 2, 3.
    let delivered: Vec<&str> = rows
        .iter()
        .filter(|r| r[1] == "O" && r[2] == "place")
        .map(|r| r[4])
        .collect();
    assert_eq!(delivered, ["1", "2", "3"]);
}

/// The page of a long run with a window over all of it stays under 2 MB:
/// the Gantt chart keeps at most its bar budget, the distribution is binned,
/// and the page's data block leaves the per-part list out.
#[test]
fn the_page_of_a_long_run_stays_under_2_mb() {
    let dir = std::env::temp_dir().join(format!("torpl-long-page-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a writable temporary directory");
    let path = dir.join("report.html");
    let mut a = args(20_000);
    a.report = Some(path.clone());
    a.window = Some((0.0, 1e9));
    let r = execute(&a);
    assert_eq!(r.outcome, Outcome::Ok);
    assert_eq!(
        r.report
            .as_ref()
            .and_then(|r| r.parts.as_ref())
            .map(Vec::len),
        Some(20_000)
    );
    let html = std::fs::read_to_string(&path).expect("the page was written");
    std::fs::remove_dir_all(&dir).ok();
    assert!(html.len() < 2_000_000, "{} bytes", html.len());
    assert!(
        html.contains("cut short"),
        "a window over 20,000 parts is cut to the bar budget"
    );
    // Only the window's parts (at most 200), not every part's.
    let listed = html.matches("\"feeder_pickup\":").count();
    assert!(
        listed <= torpl::report::timeline::MAX_PARTS,
        "{listed} parts in the page"
    );
}
