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
    plan_from("A", from_config, to_config)
}

fn plan_from(from: &str, from_config: Option<&str>, to_config: Option<&str>) -> PlanResult {
    execute(&PlanArgs {
        cell: std::path::Path::new(CELL),
        from,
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
    let (json, human) = given.output.expect("the move is planned");
    assert_eq!(degrees(&json, "first"), [-20, 61, -85]);
    // The text says so too.
    assert!(
        human.contains("  start          (-20, 61, -85) deg, given by --from-config\n"),
        "{human}"
    );
    assert!(
        human.contains("  goal           (50, 60, -80) deg, given by --to-config\n"),
        "{human}"
    );
    assert_eq!(degrees(&json, "last"), [50, 60, -80]);
    // The JSON says where the move starts and ends and how each was chosen.
    let chosen = |json: &serde_json::Value, which: &str| {
        let c = &json[which];
        let deg: Vec<f64> = c["config_deg"]
            .as_array()
            .expect("config_deg")
            .iter()
            .map(|x| x.as_f64().expect("a number"))
            .collect();
        (deg, c["chosen_by"].as_str().expect("chosen_by").to_string())
    };
    let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9);
    let (start, by) = chosen(&json, "start");
    assert!(close(&start, &[-20.0, 61.0, -85.0]), "{start:?}");
    assert_eq!(by, "from_config");
    let (goal, by) = chosen(&json, "goal");
    assert!(close(&goal, &[50.0, 60.0, -80.0]), "{goal:?}");
    assert_eq!(by, "to_config");
    let (json, _) = plan(None, None).output.expect("the move is planned");
    let (start, by) = chosen(&json, "start");
    assert!(close(&start, &[-26.0, 61.0, -85.0]), "{start:?}");
    assert_eq!(by, "end_of_move_from_parking");
    let (goal, by) = chosen(&json, "goal");
    assert!(close(&goal, &[54.0, 61.0, -85.0]), "{goal:?}");
    assert_eq!(by, "first_within_tolerance");
    // The cell states no clearance and no goal tolerance.
    assert_eq!(json["planner"]["clearance"].as_f64(), Some(0.0));
    assert_eq!(json["planner"]["tolerance_from"], "one_degree_grid");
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

#[test]
fn a_move_from_parking_starts_by_the_parking_rule_and_states_the_clearance() {
    let (json, _) = plan_from("parking", None, None)
        .output
        .expect("the move is planned");
    assert_eq!(json["start"]["chosen_by"], "parking_rule");
    // A cell with a clearance and a goal tolerance says so.
    let text = std::fs::read_to_string(CELL)
        .expect("the example cell")
        .replace(
            "link_radius = 0.04 ",
            "link_radius = 0.04\nclearance = 0.01 ",
        )
        .replace("[motion]\n", "[motion]\ngoal_tolerance = 0.02\n");
    let dir = std::env::temp_dir().join(format!("torpl-plan-config-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let cell = dir.join("clearance.cell.toml");
    std::fs::write(&cell, text).expect("the cell is written");
    let r = execute(&PlanArgs {
        cell: &cell,
        from: "parking",
        to: "B",
        holding: false,
        from_config: None,
        to_config: None,
        criterion: None,
        cache: None,
        timings: false,
        report: None,
    });
    let _ = std::fs::remove_dir_all(&dir);
    let (json, _) = r.output.unwrap_or_else(|| panic!("{:?}", r.diagnostics));
    assert_eq!(json["planner"]["clearance"].as_f64(), Some(0.01));
    assert_eq!(json["robot"]["clearance"].as_f64(), Some(0.01));
    assert_eq!(json["planner"]["tolerance_from"], "goal_tolerance");
    assert_eq!(json["planner"]["tolerance"].as_f64(), Some(0.02));
}
