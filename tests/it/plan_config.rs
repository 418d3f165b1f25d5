//! `torpl plan --from-config` and `--to-config`: the move starts and ends in
//! the joint configurations given (degrees), and each way of giving a wrong
//! one has its code: not one angle per joint (E4013), outside the limits
//! (E4014), off the grid (E4015, with the nearest grid configuration), in a
//! collision (E4016).

use torpl::cli::Outcome;
use torpl::cli::plan::{PlanArgs, PlanResult, execute};
use torpl::diag::Code;

const CELL: &str = "programs/mill-lathe/mill-lathe.cell.toml";

fn plan(from_config: Option<&str>, to_config: Option<&str>) -> PlanResult {
    execute(&PlanArgs {
        cell: std::path::Path::new(CELL),
        from: "A",
        to: "B",
        holding: false,
        from_config,
        to_config,
        criterion: None,
        cache: None,
        timings: false,
        report: None,
    })
}

/// A waypoint of the JSON's path (radians) in whole degrees.
fn degrees(json: &serde_json::Value, at: &str) -> Vec<i64> {
    let w = json["path"]["waypoints"].as_array().expect("waypoints");
    let q = if at == "first" {
        &w[0]
    } else {
        &w[w.len() - 1]
    };
    q.as_array()
        .expect("angles")
        .iter()
        .map(|x| {
            let d = x.as_f64().expect("a number").to_degrees();
            assert!(
                (d - d.round()).abs() < 1e-9,
                "{d} deg is on the 1-degree grid"
            );
            d.round() as i64
        })
        .collect()
}

#[test]
fn a_move_starts_and_ends_in_the_configurations_given() {
    let default = plan(None, None);
    let (json, _) = default.output.expect("the move is planned");
    // Without the flags: the parking rule's start at A, B's first reached.
    assert_eq!(degrees(&json, "first"), [-26, 61, -85]);
    assert_eq!(degrees(&json, "last"), [54, 61, -85]);
    let given = plan(Some("-20,61,-85"), Some("50,60,-80"));
    assert_eq!(given.outcome, Outcome::Ok, "{:?}", given.diagnostics);
    let (json, _) = given.output.expect("the move is planned");
    assert_eq!(degrees(&json, "first"), [-20, 61, -85]);
    assert_eq!(degrees(&json, "last"), [50, 60, -80]);
    // The trajectory runs from the one to the other.
    let t = json["trajectory"]["waypoints"]
        .as_array()
        .expect("waypoints");
    assert!(t.len() >= 2);
    assert!(json["trajectory"]["duration"].as_f64().expect("a duration") > 0.0);
}

/// The one diagnostic of a plan refused for its configuration: its code
/// and message, at the command line.
fn refused(from_config: Option<&str>, to_config: Option<&str>) -> (Code, String) {
    let r = plan(from_config, to_config);
    assert_eq!(r.outcome, Outcome::BadInput, "{:?}", r.diagnostics);
    assert!(r.output.is_none());
    let errors: Vec<_> = r.diagnostics.iter().filter(|d| d.is_error()).collect();
    assert_eq!(errors.len(), 1, "{errors:?}");
    let d = errors[0];
    assert_eq!(r.files.get(d.loc.file).path, "command line");
    (d.code, d.message.clone())
}

#[test]
fn a_configuration_that_is_not_one_angle_per_joint_is_e4013() {
    let (code, message) = refused(Some("-20,61"), None);
    assert_eq!(code, Code::E4013);
    assert!(
        message.contains("2 angles for an arm of 3 joints"),
        "{message}"
    );
    let (code, message) = refused(None, Some("50,sixty,-80"));
    assert_eq!(code, Code::E4013);
    assert!(message.contains("joint 2's angle `sixty`"), "{message}");
    let (code, _) = refused(Some("-20,61,nan"), None);
    assert_eq!(code, Code::E4013);
}

#[test]
fn an_angle_outside_its_joints_limits_is_e4014() {
    // Joint 2 turns from -30 to 110 deg.
    let (code, message) = refused(Some("-20,111,-85"), None);
    assert_eq!(code, Code::E4014);
    assert!(message.contains("-30 to 110 deg"), "{message}");
    let (code, _) = refused(None, Some("50,60,-161"));
    assert_eq!(code, Code::E4014);
}

#[test]
fn an_angle_off_the_grid_is_e4015_with_the_nearest_grid_configuration() {
    let r = plan(Some("-20.4,61,-85"), None);
    let d = &r.diagnostics[0];
    assert_eq!(d.code, Code::E4015, "{d:?}");
    assert!(
        d.help
            .iter()
            .any(|h| h.contains("--from-config -20,61,-85")),
        "{:?}",
        d.help
    );
    // Within 1e-6 of a step is on the grid.
    let r = plan(Some("-20.0000000001,61,-85"), None);
    assert_eq!(r.outcome, Outcome::Ok, "{:?}", r.diagnostics);
}

#[test]
fn a_configuration_in_collision_is_e4016_naming_the_body() {
    // Joint 1 at 15 deg and the arm stretched level: the link reaches into
    // the obstacle 1.1 m out at 15 deg.
    let (code, message) = refused(None, Some("15,0,0"));
    assert_eq!(code, Code::E4016);
    assert!(message.contains("the obstacle"), "{message}");
}
