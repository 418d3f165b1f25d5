//! Unit tests of the cell file: accessors, defaults, degree conversion, and the
//! key lists of the raw layer. Diagnostics of whole files are snapshot-tested in
//! `tests/it/cell_files.rs`.

use super::*;
use crate::diag::Code;

/// A small valid cell; tests add or change lines of it.
const MINIMAL: &str = r#"
name = "mini"

[[part]]
name = "p"
mass = 1.0
size = [0.1, 0.1, 0.1]

[[device]]
name = "I"
kind = "feeder"
position = [0.8, 0.0, 0.3]

[[device]]
name = "A"
kind = "machine"
position = [0.0, 0.8, 0.3]
tooling_time = 100
place_time = 5.0
start = "signal"

[[device.body]]
box = [0.4, 0.4, 0.2]
at = [0.0, 0.8, 0.15]
rpy_deg = [0, 0, 90]

[[device]]
name = "O"
kind = "output"
position = [-0.8, 0.0, 0.3]

[[position]]
name = "parking"
position = [0.5, 0.0, 0.8]

[robot]
base_height = 0.5
link_radius = 0.05
pickup_time = 2
place_time = 3
parking = "parking"

[[robot.joint]]
min_deg = -180
max_deg = 180
step_deg = 1
torque_max = 100

[[robot.joint]]
min = -1.5
max = 1.5
step = 0.01
torque_max = 200
friction = 0.5
velocity_max_deg = 90
rotor_inertia = 0.2

[[robot.link]]
length = 0.7
mass = 5
"#;

fn ok(text: &str) -> Cell {
    match parse(FileId(0), text) {
        Ok(cell) => cell,
        Err(d) => panic!("unexpected diagnostics: {d:#?}"),
    }
}

fn codes(text: &str) -> Vec<Code> {
    match parse(FileId(0), text) {
        Ok(_) => Vec::new(),
        Err(d) => d.iter().map(|d| d.code).collect(),
    }
}

#[test]
fn accessors_follow_line_order() {
    let cell = ok(MINIMAL);
    assert_eq!(cell.name, "mini");
    assert_eq!(cell.machines(), 1);
    assert_eq!(cell.device_index("I"), Some(0));
    assert_eq!(cell.device_index("A"), Some(1));
    assert_eq!(cell.device_index("O"), Some(2));
    assert_eq!(cell.device_index("parking"), None);
    assert_eq!(cell.position("A"), Some([0.0, 0.8, 0.3]));
    assert_eq!(cell.position("parking"), Some([0.5, 0.0, 0.8]));
    assert_eq!(cell.position("nowhere"), None);
    assert_eq!(
        cell.position_names().collect::<Vec<_>>(),
        ["I", "A", "O", "parking"]
    );
    assert_eq!(cell.part("p").map(|p| p.mass), Some(1.0));
    assert!(cell.part("q").is_none());
    assert_eq!(cell.robot.parking, "parking");
}

#[test]
fn spans_point_at_the_definitions() {
    let cell = ok(MINIMAL);
    let at = |s: Span| &MINIMAL[s.range()];
    assert_eq!(at(cell.device_span(1)), "\"A\"");
    assert_eq!(at(cell.device_position_span(2)), "[-0.8, 0.0, 0.3]");
    assert_eq!(at(cell.position_span(0)), "\"parking\"");
    assert_eq!(at(cell.position_value_span(0)), "[0.5, 0.0, 0.8]");
    assert_eq!(
        cell.position_name_span("parking"),
        Some(cell.position_span(0))
    );
    assert_eq!(cell.position_name_span("I"), Some(cell.device_span(0)));
    assert_eq!(cell.device_span(99), Span::default());
    assert_eq!(at(cell.spans.parking), "\"parking\"");
    assert_eq!(cell.spans.joints.len(), 2);
}

#[test]
fn defaults_and_resolved_times() {
    let cell = ok(MINIMAL);
    let [i, a, o] = [&cell.devices[0], &cell.devices[1], &cell.devices[2]];
    assert_eq!(
        (i.kind, a.kind, o.kind),
        (DeviceKind::Feeder, DeviceKind::Machine, DeviceKind::Output)
    );
    assert_eq!(i.tooling_time, 0.0);
    assert_eq!(a.tooling_time, 100.0);
    // Device overrides win over the robot's defaults.
    assert_eq!((i.pickup_time, i.place_time), (2.0, 3.0));
    assert_eq!((a.pickup_time, a.place_time), (2.0, 5.0));
    assert_eq!((i.start, a.start), (StartMode::Place, StartMode::Signal));
    assert!(i.bodies.is_empty());
    let j2 = &cell.robot.joints[1];
    assert_eq!(cell.robot.joints[0].friction, 0.0);
    assert_eq!(cell.robot.joints[0].rotor_inertia, 0.0);
    assert_eq!(cell.robot.joints[0].velocity_max, None);
    assert_eq!((j2.friction, j2.rotor_inertia), (0.5, 0.2));
    let link = &cell.robot.links[0];
    assert_eq!((link.com, link.inertia), (1.0, 0.0));
    assert_eq!(cell.motion, Motion::default());
    assert_eq!(cell.motion.criterion, Criterion::Time);
    assert_eq!(
        (cell.motion.max_speed, cell.motion.max_acceleration),
        (1.0, 2.0)
    );
}

#[test]
fn degrees_become_radians() {
    let cell = ok(MINIMAL);
    let j1 = &cell.robot.joints[0];
    assert!((j1.min + std::f64::consts::PI).abs() < 1e-12);
    assert!((j1.max - std::f64::consts::PI).abs() < 1e-12);
    assert!((j1.step - 1f64.to_radians()).abs() < 1e-15);
    let v = cell.robot.joints[1].velocity_max.unwrap_or(0.0);
    assert!((v - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    // Radians stay as given.
    assert_eq!(cell.robot.joints[1].min, -1.5);
    let body = &cell.devices[1].bodies[0];
    assert_eq!(
        body.shape,
        Shape::Box {
            size: [0.4, 0.4, 0.2]
        }
    );
    assert_eq!(body.pose.translation, [0.0, 0.8, 0.15]);
    assert!((body.pose.rpy[2] - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    assert_eq!(body.pose.rpy[0], 0.0);
}

#[test]
fn move_overrides_match_direction_and_effector_state() {
    let text = format!(
        "{MINIMAL}\n[motion]\ncriterion = \"energy\"\n\
         [[motion.override]]\nfrom = \"I\"\nto = \"A\"\ntime = 3.5\n\
         [[motion.override]]\nfrom = \"A\"\nto = \"O\"\nholding = true\ntime = 0\n\
         [[motion.override]]\nfrom = \"A\"\nto = \"O\"\nholding = false\ntime = 1\n"
    );
    let cell = ok(&text);
    assert_eq!(cell.motion.criterion, Criterion::Energy);
    assert_eq!(cell.move_override("I", "A", true), Some(3.5));
    assert_eq!(cell.move_override("I", "A", false), Some(3.5));
    assert_eq!(cell.move_override("A", "I", false), None);
    assert_eq!(cell.move_override("A", "O", true), Some(0.0));
    assert_eq!(cell.move_override("A", "O", false), Some(1.0));
    assert_eq!(cell.spans.overrides.len(), 3);
}

#[test]
fn overlapping_overrides_conflict() {
    let text = format!(
        "{MINIMAL}\n[motion]\n\
         [[motion.override]]\nfrom = \"I\"\nto = \"A\"\ntime = 3.5\n\
         [[motion.override]]\nfrom = \"I\"\nto = \"A\"\nholding = true\ntime = 1\n"
    );
    assert_eq!(codes(&text), [Code::E0810]);
}

#[test]
fn a_convex_body_needs_volume() {
    assert_eq!(
        validate_flat(&[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0]
        ]),
        None
    );
    assert_eq!(validate_flat(&[[1.0, 1.0, 1.0]; 5]), Some("all coincide"));
    assert_eq!(
        validate_flat(&[
            [0.0, 0.0, 0.0],
            [1.0, 1.0, 1.0],
            [2.0, 2.0, 2.0],
            [3.0, 3.0, 3.0]
        ]),
        Some("all lie on one line")
    );
    assert_eq!(
        validate_flat(&[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0]
        ]),
        Some("all lie in one plane")
    );
}

fn validate_flat(points: &[[f64; 3]]) -> Option<&'static str> {
    // Through the public path: a device body of these points.
    let pts: Vec<String> = points
        .iter()
        .map(|p| format!("[{:?}, {:?}, {:?}]", p[0], p[1], p[2]))
        .collect();
    let text = MINIMAL.replace(
        "box = [0.4, 0.4, 0.2]",
        &format!("points = [{}]", pts.join(", ")),
    );
    match parse(FileId(0), &text) {
        Ok(_) => None,
        Err(d) => [
            "all coincide",
            "all lie on one line",
            "all lie in one plane",
        ]
        .into_iter()
        .find(|w| d.iter().any(|d| d.message.ends_with(w))),
    }
}

#[test]
fn every_key_list_is_known_and_nonempty() {
    for path in raw::TABLE_PATHS {
        let (what, keys) = raw::table_schema(path).unwrap_or(("?", &[]));
        assert!(!keys.is_empty(), "no keys for {what} at {path:?}");
    }
    assert_eq!(
        raw::fields_of::<raw::RawBody>(),
        ["box", "points", "at", "rpy", "rpy_deg"]
    );
}

#[test]
fn a_misspelt_key_is_reported_once() {
    let text = MINIMAL.replace("tooling_time = 100", "tooling_tme = 100");
    assert_eq!(codes(&text), [Code::E0802]);
    let d = parse(FileId(0), &text).err().unwrap_or_default();
    assert_eq!(d[0].help, ["did you mean `tooling_time`?"]);
}

#[test]
fn all_value_errors_are_collected() {
    let text = MINIMAL
        .replace("mass = 1.0", "mass = -1.0")
        .replace("tooling_time = 100", "tooling_time = nan")
        .replace("link_radius = 0.05", "link_radius = 0")
        .replace("parking = \"parking\"", "parking = \"prking\"");
    assert_eq!(
        codes(&text),
        [Code::E0803, Code::E0803, Code::E0803, Code::E0807]
    );
}

#[test]
fn nothing_panics_on_odd_input() {
    for text in [
        "",
        "\0",
        "[[[",
        "device = 3",
        "name = 1",
        "[robot]\njoint = [1, 2]",
        "[[device]]\nbody = { box = 1 }",
        "name = \"x\"\n[[device]]\n[[device]]",
        "a.b.c.d.e.f = 1",
        "points = [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[]]]",
    ] {
        assert!(parse(FileId(0), text).is_err(), "{text:?}");
    }
}

#[test]
fn too_large_a_file_is_refused() {
    let text = format!("name = \"x\"\n{}", "#".repeat(MAX_FILE_BYTES));
    assert_eq!(codes(&text), [Code::E0809]);
}

#[test]
fn cells_serialise_to_json() {
    let cell = ok(MINIMAL);
    let json = serde_json::to_value(&cell.robot).unwrap_or_default();
    assert_eq!(json["joints"][1]["torque_max"], 200.0);
    assert_eq!(json["parking"], "parking");
    let json = serde_json::to_value(&cell).unwrap_or_default();
    assert_eq!(json["devices"][1]["kind"], "machine");
    assert_eq!(
        json["devices"][1]["bodies"][0]["shape"]["box"]["size"][0],
        0.4
    );
    assert!(json.get("spans").is_none());
}

#[test]
fn long_lists_are_capped() {
    let mut text = String::from("name = \"x\"\n");
    for i in 0..=MAX_DEVICES {
        text += &format!("[[device]]\nname = \"d{i}\"\n");
    }
    assert_eq!(
        codes(&text).iter().filter(|c| **c == Code::E0809).count(),
        1
    );

    let points = vec!["[0, 0, 0]"; MAX_VERTICES + 1].join(", ");
    let text = MINIMAL.replace("box = [0.4, 0.4, 0.2]", &format!("points = [{points}]"));
    assert_eq!(codes(&text), [Code::E0809]);
}

#[test]
fn diagnostics_are_capped() {
    let mut text = format!("{MINIMAL}\n[motion]\n");
    for i in 0..5000 {
        text += &format!("[[motion.override]]\nfrom = \"nowhere{i}\"\nto = \"A\"\ntime = 1\n");
    }
    let d = parse(FileId(0), &text).err().unwrap_or_default();
    assert_eq!(d.len(), MAX_DIAGNOSTICS);
    assert!(d.iter().all(|d| d.code == Code::E0807));
    let last = &d[MAX_DIAGNOSTICS - 1];
    assert_eq!(
        last.notes.last().map(String::as_str),
        Some("4900 more problems in this file are not shown")
    );
    // In file order.
    assert!(
        d.windows(2)
            .all(|w| w[0].loc.span.start < w[1].loc.span.start)
    );
}

#[test]
fn a_duration_may_be_a_distribution_with_its_nominal_value() {
    let text = MINIMAL
        .replace(
            "tooling_time = 100",
            r#"tooling_time = { dist = "normal", mean = 100, sd = 5 }"#,
        )
        .replace(
            "pickup_time = 2",
            r#"pickup_time = { dist = "uniform", min = 1, max = 3 }"#,
        );
    let cell = ok(&text);
    let a = &cell.devices[1];
    assert_eq!(a.tooling_time, 100.0);
    assert_eq!(
        a.tooling_dist,
        Some(Dist::Normal {
            mean: 100.0,
            sd: 5.0,
            min: 0.0,
            max: None
        })
    );
    // The device without its own pickup time takes the robot's, distribution and all.
    assert_eq!(a.pickup_time, 2.0);
    assert_eq!(a.pickup_dist, Some(Dist::Uniform { min: 1.0, max: 3.0 }));
    assert_eq!(a.place_dist, None);
    assert!(cell.varies());
    assert!(!ok(MINIMAL).varies());
}

#[test]
fn each_wrong_distribution_parameter_has_its_code() {
    let with =
        |t: &str| codes(&MINIMAL.replace("tooling_time = 100", &format!("tooling_time = {t}")));
    assert_eq!(with(r#"{ dist = "gamma", mean = 1 }"#), [Code::E0812]);
    assert_eq!(
        with(r#"{ dist = "normal", mean = 100, sd = -1 }"#),
        [Code::E0813]
    );
    assert_eq!(
        with(r#"{ dist = "normal", mean = nan, sd = 1 }"#),
        [Code::E0813]
    );
    assert_eq!(
        with(r#"{ dist = "uniform", min = 5, max = 4 }"#),
        [Code::E0814]
    );
    assert_eq!(
        with(r#"{ dist = "empirical", values = [] }"#),
        [Code::E0815]
    );
    assert_eq!(with(r#"{ dist = "normal", mean = 100 }"#), [Code::E0804]);
    assert_eq!(
        with(r#"{ dist = "exponential", mean = 1, sd = 1 }"#),
        [Code::E0813]
    );
    assert_eq!(
        with(r#"{ dist = "normal", mean = 100, sdd = 1 }"#),
        [Code::E0802]
    );
    // A machine's tooling must be greater than 0, its distribution's mean too.
    assert_eq!(
        with(r#"{ dist = "uniform", min = 0, max = 0 }"#),
        [Code::E0813]
    );
}

#[test]
fn a_machine_may_break_down_and_only_a_machine() {
    let text = MINIMAL.replace(
        "tooling_time = 100",
        "tooling_time = 100\nfailure = { mtbf = 7200, mttr = { dist = \"exponential\", mean = 300 } }",
    );
    let cell = ok(&text);
    let f = cell.devices[1].failure.clone().expect("a failure model");
    assert_eq!(f.mtbf, 7200.0);
    assert_eq!(f.time_to_failure, Dist::Exponential { mean: 7200.0 });
    assert_eq!(f.mttr, 300.0);
    assert_eq!(f.repair, Some(Dist::Exponential { mean: 300.0 }));
    assert!(cell.varies());
    let on_feeder = MINIMAL.replace(
        "kind = \"feeder\"",
        "kind = \"feeder\"\nfailure = { mtbf = 10, mttr = 1 }",
    );
    assert_eq!(codes(&on_feeder), [Code::E0803]);
    let bad = |f: &str| {
        codes(&MINIMAL.replace(
            "tooling_time = 100",
            &format!("tooling_time = 100\nfailure = {f}"),
        ))
    };
    assert_eq!(bad("{ mtbf = 0, mttr = 1 }"), [Code::E0803]);
    assert_eq!(bad("{ mtbf = 10 }"), [Code::E0804]);
    assert_eq!(
        bad("{ mtbf = 10, mttr = { dist = \"normal\", mean = 1, sd = -1 } }"),
        [Code::E0813]
    );
    assert_eq!(bad("{ mtbf = 10, mttr = 1, mtbr = 2 }"), [Code::E0802]);
}
