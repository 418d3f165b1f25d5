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
    });
    assert_eq!(r.outcome, Outcome::Ok);
    let text = std::fs::read_to_string(&path).expect("the trace was written");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("time,model,event,state"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.iter().all(|r| r.len() == 4));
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
    let robot_rows = rows.iter().filter(|r| r[1] == "robot").count() as u64;
    assert!(robot_rows > 0 && robot_rows <= report.events);
    std::fs::remove_dir_all(&dir).ok();
}
