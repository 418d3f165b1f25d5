//! `torpl run --trace F.csv`: one row per event, in time order, that tells
//! the same story as the report.

use torpl::cli::Outcome;
use torpl::cli::run::{RunArgs, execute};
use torpl::line::Stop;

#[test]
fn the_trace_has_every_delivery_and_device_change_in_time_order() {
    let dir = std::env::temp_dir().join(format!("torpl-trace-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a writable temporary directory");
    let path = dir.join("trace.csv");
    let r = execute(&RunArgs {
        file: "programs/mill-lathe/line_service.torpl".into(),
        cell: None,
        stop: Stop::Parts(3),
        criterion: None,
        trace: Some(path.clone()),
        report: None,
        window: None,
        no_parts: false,
        cache: None,
        replications: 1,
        seed: None,
        warmup_parts: None,
    });
    assert_eq!(r.outcome, Outcome::Ok);
    let text = std::fs::read_to_string(&path).expect("the trace was written");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("time,model,event,state,part"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.iter().all(|r| r.len() == 5));
    let times: Vec<f64> = rows.iter().map(|r| r[0].parse().expect("a time")).collect();
    assert!(times.windows(2).all(|w| w[0] <= w[1]), "rows in time order");
    let delivered = rows
        .iter()
        .filter(|r| r[1] == "O" && r[2] == "place")
        .count();
    assert_eq!(delivered, 3);
    // The last row is the third delivery, at sim_time.
    let report = r.report.expect("a report");
    assert_eq!(times.last().copied(), Some(report.sim_time));
    // Every PLACE on the miller starts it; every `ready` leaves it READY.
    for row in rows.iter().filter(|r| r[1] == "A") {
        match row[2] {
            "place" => assert_eq!(row[3], "WORKING"),
            "ready" => assert_eq!(row[3], "READY"),
            "pickup" => assert_eq!(row[3], "FREE"),
            other => panic!("unexpected event {other} on A"),
        }
    }
    // One row per operation's end (an event of the robot), one per begin.
    let robot_rows = rows
        .iter()
        .filter(|r| r[1] == "robot" && !r[2].starts_with("begin "))
        .count() as u64;
    assert!(robot_rows > 0 && robot_rows <= report.events);
    let begins = rows
        .iter()
        .filter(|r| r[1] == "robot" && r[2].starts_with("begin "))
        .count() as u64;
    assert!(
        begins >= robot_rows - 3,
        "{begins} begin rows, {robot_rows} ends"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Every key of TORPL.md section 5's JSON object, nested ones included.
#[test]
fn the_json_report_has_every_key_of_the_contract() {
    let r = execute(&RunArgs {
        file: "programs/five-machine/line_service.torpl".into(),
        cell: None,
        stop: Stop::Parts(50),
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
    let v: serde_json::Value =
        serde_json::from_str(&torpl::cli::run::json(&r)).expect("one JSON object");
    for key in [
        "program",
        "cell",
        "criterion",
        "details_completed",
        "sim_time",
        "cycle_time",
        "throughput_per_hour",
        "devices",
        "robot",
        "flow_time",
        "moves",
        "events",
    ] {
        assert!(v.get(key).is_some(), "missing `{key}`");
    }
    assert_eq!(v["details_completed"], 50);
    assert!(v["cycle_time"].as_f64().is_some_and(|c| c > 0.0));
    let devices = v["devices"].as_array().expect("a list");
    assert_eq!(devices.len(), 7, "feeder, five machines, output");
    for d in devices {
        for key in ["name", "index", "free", "ready", "working"] {
            assert!(d.get(key).is_some(), "device without `{key}`");
        }
    }
    for key in ["move_empty", "move_holding", "pickup", "place", "idle"] {
        assert!(v["robot"][key].as_f64().is_some(), "robot without `{key}`");
    }
    for key in ["mean", "processing", "transfer", "waiting"] {
        assert!(
            v["flow_time"][key].as_f64().is_some(),
            "flow_time without `{key}`"
        );
    }
    let moves = v["moves"].as_array().expect("a list");
    assert!(!moves.is_empty());
    for m in moves {
        for key in ["from", "to", "holding", "count", "duration", "path_length"] {
            assert!(m.get(key).is_some(), "move without `{key}`");
        }
    }
    assert_eq!(v["diagnostics"], serde_json::json!([]));
}
