//! Cell-file diagnostics, data-driven: every `tests/cells/*.cell.toml` is loaded
//! as every command loads it (the file, then its work scene: `torpl::driver::
//! input::load_cell`) and its rendered diagnostics (human, then JSON) are compared with the snapshot
//! of the same stem in `tests/cells/snapshots/`; a clean file's snapshot is `ok`.
//! Adding a case is adding a file (then `INSTA_UPDATE=always cargo test --test
//! cell_files`, and read the new snapshot). Also: the example cells in
//! `programs/` load clean, and no cell of `programs/` or `tests/` outside the
//! `eNNNN` fixtures has a scene problem (E4008-E4010) or a device or parking
//! the arm cannot stand at (E4001-E4003).

use std::path::Path;
use torpl::cell::{self, DeviceKind};
use torpl::diag::{Code, Files, Span, render};
use torpl::driver::input::load_cell;

const FIXTURES: &str = "tests/cells";

/// The fixture files, sorted, as paths relative to the package root (so that
/// the rendered paths do not depend on where the repository is).
fn fixtures() -> Vec<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(FIXTURES);
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .filter_map(|entry| entry.ok()?.file_name().into_string().ok())
        .filter(|name| name.ends_with(".cell.toml"))
        .collect();
    names.sort();
    names
}

/// What a fixture's snapshot holds.
fn rendered(path: &str) -> String {
    let mut files = Files::new();
    match load_cell(&mut files, path) {
        Ok(_) => "ok\n".to_string(),
        Err(diagnostics) => {
            assert!(
                !diagnostics.is_empty(),
                "{path}: an error without diagnostics"
            );
            format!(
                "{}\n{}\n",
                render::human(&files, &diagnostics, false),
                render::json(&files, &diagnostics)
            )
        }
    }
}

#[test]
fn every_fixture_matches_its_snapshot() {
    let names = fixtures();
    assert!(names.len() >= 10, "fixtures missing from {FIXTURES}");
    for name in &names {
        let stem = name.trim_end_matches(".cell.toml");
        let out = rendered(&format!("{FIXTURES}/{name}"));
        // Fixture names say what they test: `ok-*` load clean, `eNNNN-*` report
        // code ENNNN (among others).
        if stem.starts_with("ok") {
            assert_eq!(out, "ok\n", "{name} should load clean");
        } else {
            let code = stem.split('-').next().unwrap_or("").to_uppercase();
            assert!(
                out.contains(&format!("\"code\": \"{code}\"")),
                "{name} does not report {code}"
            );
        }
        insta::with_settings!({
            snapshot_path => "../cells/snapshots",
            prepend_module_to_snapshot => false,
            description => format!("{FIXTURES}/{name}"),
            omit_expression => true,
        }, {
            insta::assert_snapshot!(stem, out);
        });
    }
}

#[test]
fn every_snapshot_has_a_fixture() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(FIXTURES)
        .join("snapshots");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return;
    };
    let stems: Vec<String> = fixtures()
        .iter()
        .map(|n| n.trim_end_matches(".cell.toml").to_string())
        .collect();
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if let Some(stem) = name.strip_suffix(".snap") {
            assert!(
                stems.iter().any(|s| s == stem),
                "snapshot {name} has no fixture: delete it"
            );
        }
    }
}

#[test]
fn an_unreadable_file_is_e0001_with_a_zero_span() {
    let mut files = Files::new();
    let path = "tests/cells/does-not-exist.cell.toml";
    let diagnostics = match cell::load(&mut files, path) {
        Ok(_) => panic!("a missing file loaded"),
        Err(d) => d,
    };
    assert_eq!(diagnostics.len(), 1);
    assert_eq!(diagnostics[0].code, Code::E0001);
    assert_eq!(diagnostics[0].loc.span, Span::new(0, 0));
    let file = files.get(diagnostics[0].loc.file);
    assert_eq!((file.path.as_str(), file.text.as_str()), (path, ""));
    // Rendering a diagnostic in an empty file works.
    assert!(render::human(&files, &diagnostics, false).contains("E0001"));
}

fn example(path: &str) -> cell::Cell {
    let mut files = Files::new();
    let full = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    match load_cell(&mut files, &full.to_string_lossy()) {
        Ok((cell, _)) => cell,
        Err(d) => panic!("{path}:\n{}", render::human(&files, &d, false)),
    }
}

#[test]
fn the_mill_lathe_example_loads_clean() {
    let cell = example("programs/mill-lathe/mill-lathe.cell.toml");
    let names: Vec<&str> = cell.devices.iter().map(|d| d.name.as_str()).collect();
    assert_eq!(names, ["I", "A", "B", "O"]);
    assert_eq!(cell.machines(), 2);
    assert_eq!(cell.devices[0].kind, DeviceKind::Feeder);
    assert_eq!(cell.devices[3].kind, DeviceKind::Output);
    assert_eq!(cell.robot.joints.len(), 3);
    assert_eq!(cell.robot.links.len(), 2);
    assert_eq!(cell.robot.parking, "parking");
    assert!(cell.position("parking").is_some());
    assert!(cell.part("part").is_some());
    assert_eq!(cell.obstacles.len(), 1);
    assert!(cell.devices.iter().all(|d| d.bodies.len() == 1));
}

#[test]
fn the_five_machine_example_loads_clean() {
    let cell = example("programs/five-machine/five-machine.cell.toml");
    let names: Vec<&str> = cell.devices.iter().map(|d| d.name.as_str()).collect();
    assert_eq!(
        names,
        ["I", "saw", "mill", "drill", "lathe", "grinder", "O"]
    );
    assert_eq!(cell.machines(), 5);
    // The mill is the bottleneck.
    let slowest = cell
        .devices
        .iter()
        .max_by(|a, b| a.tooling_time.total_cmp(&b.tooling_time));
    assert_eq!(slowest.map(|d| d.name.as_str()), Some("mill"));
    assert_eq!(cell.parts.len(), 1);
}

/// Each device's position is above one of its bodies, 0 to 0.1 m over its top,
/// as the example files say (a part sits on the device's top face). Bodies in
/// the examples are turned about z only.
#[test]
fn example_positions_sit_on_their_devices() {
    for path in [
        "programs/mill-lathe/mill-lathe.cell.toml",
        "programs/five-machine/five-machine.cell.toml",
    ] {
        let cell = example(path);
        for d in &cell.devices {
            let gaps: Vec<f64> = d
                .bodies
                .iter()
                .filter_map(|b| gap_above(d.position, b))
                .collect();
            assert!(
                gaps.iter().any(|g| (0.0..=0.1).contains(g)),
                "{path}: {} is not just above a body (gaps {gaps:?})",
                d.name
            );
        }
    }
}

/// How far `p` is above the top of body `b`, if it is over the body's footprint.
fn gap_above(p: [f64; 3], b: &cell::Body) -> Option<f64> {
    let [x, y] = [p[0] - b.pose.translation[0], p[1] - b.pose.translation[1]];
    let (s, c) = (-b.pose.rpy[2]).sin_cos();
    let local = [c * x - s * y, s * x + c * y, p[2] - b.pose.translation[2]];
    let (lo, hi) = match &b.shape {
        cell::Shape::Box { size } => (size.map(|s| -s / 2.0), size.map(|s| s / 2.0)),
        cell::Shape::Convex { points } => {
            points
                .iter()
                .fold(([f64::MAX; 3], [f64::MIN; 3]), |(lo, hi), q| {
                    (
                        std::array::from_fn(|i| lo[i].min(q[i])),
                        std::array::from_fn(|i| hi[i].max(q[i])),
                    )
                })
        }
    };
    let over = (0..2).all(|i| lo[i] <= local[i] && local[i] <= hi[i]);
    over.then(|| local[2] - hi[2])
}

/// Every `*.cell.toml` under `dir`, recursively, relative to the package root.
fn cells_under(dir: &str, out: &mut Vec<String>) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let entries =
        std::fs::read_dir(root.join(dir)).unwrap_or_else(|e| panic!("cannot list {dir}: {e}"));
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let path = format!("{dir}/{name}");
        if entry.file_type().is_ok_and(|t| t.is_dir()) {
            cells_under(&path, out);
        } else if name.ends_with(".cell.toml") {
            out.push(path);
        }
    }
}

/// The scene check finds nothing in the cells that are meant to be valid:
/// every cell of `programs/` and `tests/` but the `eNNNN` fixtures (the
/// hostile ones included, which may have other problems, but not these). A
/// file that `cell::load` accepts is accepted by `load_cell` too.
#[test]
fn no_cell_meant_to_be_valid_has_a_scene_problem() {
    let mut paths = Vec::new();
    cells_under("programs", &mut paths);
    cells_under("tests", &mut paths);
    paths.retain(|p| {
        let name = p.rsplit('/').next().unwrap_or("");
        !(p.starts_with(FIXTURES) && name.starts_with('e'))
    });
    paths.sort();
    assert!(
        paths.iter().any(|p| p.ends_with("mill-lathe.cell.toml"))
            && paths.iter().any(|p| p.starts_with("tests/hostile/"))
            && paths.iter().any(|p| p.ends_with("ok-minimal.cell.toml")),
        "cells missing: {paths:?}"
    );
    let scene = [
        Code::E4001,
        Code::E4002,
        Code::E4003,
        Code::E4008,
        Code::E4009,
        Code::E4010,
    ];
    // Every cell with a problem, each with its diagnostics, in one failure.
    let mut wrong = Vec::new();
    for path in &paths {
        let full = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
        let full = full.to_string_lossy();
        let mut files = Files::new();
        let file_ok = cell::load(&mut files, &full).is_ok();
        let mut files = Files::new();
        if let Err(d) = load_cell(&mut files, &full) {
            if d.iter().any(|d| scene.contains(&d.code)) {
                wrong.push(format!("{path}:\n{}", render::human(&files, &d, false)));
            } else if file_ok {
                wrong.push(format!("{path} loads as a file but not as a scene"));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// The cell-file chapter's example of the scene check is what loading the
/// lathe-in-the-pillar fixture prints.
#[test]
fn the_book_shows_the_scene_check_of_a_fixture() {
    let path = format!("{FIXTURES}/e4008-lathe-in-the-pillar.cell.toml");
    let mut files = Files::new();
    let Err(diagnostics) = load_cell(&mut files, &path) else {
        panic!("{path} loads");
    };
    let human = render::human(&files, &diagnostics, false);
    let book = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("book/src/cell-file.md"),
    )
    .expect("the cell-file chapter");
    assert!(
        book.contains(&format!("```text\n{}", human.trim_end())),
        "book/src/cell-file.md should show, in a text block:\n{human}"
    );
}

/// A scene problem stops every command that loads the cell, before anything
/// is planned or run: `torpl check`, `run`, `plan` and `synth` each report
/// the fixture's code and exit with 2 (a lathe in the pillar used to run to
/// a normal cycle time with exit 0).
#[test]
fn every_command_refuses_a_cell_whose_scene_cannot_be_built() {
    let program = "programs/mill-lathe/line_service.torpl";
    let scene: Vec<String> = fixtures()
        .into_iter()
        .filter(|n| {
            ["e4001", "e4002", "e4003", "e4008", "e4009", "e4010"]
                .iter()
                .any(|c| n.starts_with(c))
        })
        .collect();
    assert_eq!(scene.len(), 7, "{scene:?}");
    for name in &scene {
        let cell = format!("{FIXTURES}/{name}");
        let code = name[..5].to_uppercase();
        let commands: [&[&str]; 4] = [
            &["check", "--cell", &cell, program],
            &["run", "--cell", &cell, program],
            &["plan", &cell, "--from", "I", "--to", "A"],
            &["synth", &cell],
        ];
        for args in commands {
            let out = std::process::Command::new(env!("CARGO_BIN_EXE_torpl"))
                .args(args)
                .current_dir(env!("CARGO_MANIFEST_DIR"))
                .env("NO_COLOR", "1")
                .env(
                    "TORPL_CACHE_DIR",
                    std::env::temp_dir().join("torpl-scene-cache"),
                )
                .output()
                .expect("the torpl binary runs");
            let text = String::from_utf8_lossy(&out.stdout).into_owned()
                + &String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "torpl {args:?}:\n{text}");
            assert!(
                text.contains(&format!("[{code}]")),
                "torpl {args:?} does not report {code}:\n{text}"
            );
        }
    }
}

/// An extra `[[position]]` out of reach is `torpl check`'s E4001 when the
/// program names it (exit 1, at the position in the cell file), and nothing
/// when it does not: the line never sends the robot there.
#[test]
fn check_finds_an_unreachable_position_the_program_names() {
    let dir = std::env::temp_dir().join(format!("torpl-far-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let cell = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("programs/mill-lathe/mill-lathe.cell.toml"),
    )
    .unwrap();
    let far = "[[position]]\nname = \"far\"\nposition = [2.5, 0.0, 0.5]\n\n[[obstacle]]";
    std::fs::write(
        dir.join("far.cell.toml"),
        cell.replacen("[[obstacle]]", far, 1),
    )
    .unwrap();
    let check = |program: &str| {
        std::fs::write(dir.join("p.torpl"), program).unwrap();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_torpl"))
            .args(["check", "p.torpl"])
            .current_dir(&dir)
            .env("NO_COLOR", "1")
            .output()
            .expect("the torpl binary runs");
        let text = String::from_utf8_lossy(&out.stdout).into_owned()
            + &String::from_utf8_lossy(&out.stderr);
        (out.status.code(), text)
    };
    let (code, text) =
        check("PROGRAM far_away\nCELL \"far.cell.toml\"\nMOVE EMPTY TO far\nEND PROGRAM\n");
    assert_eq!(code, Some(1), "{text}");
    assert!(
        text.contains("[E4001]") && text.contains("`far` is out of the arm's reach"),
        "{text}"
    );
    assert!(
        text.contains("far.cell.toml"),
        "at the cell's position: {text}"
    );
    let (code, text) =
        check("PROGRAM near\nCELL \"far.cell.toml\"\nMOVE EMPTY TO A\nEND PROGRAM\n");
    assert!(!text.contains("E4001"), "{text}");
    assert_ne!(code, Some(2), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// An editor's buffer of a cell file is checked as the file would be:
/// `parse_cell` finds the same scene problem as `load_cell`.
#[test]
fn a_cell_text_in_memory_gets_the_scene_check_too() {
    let path = format!("{FIXTURES}/e4010-body-below-the-floor.cell.toml");
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(&path))
        .expect("the fixture");
    let mut files = Files::new();
    let file = files.add(path.as_str(), text.as_str());
    let Err(d) = torpl::driver::input::parse_cell(file, &text) else {
        panic!("{path} parses");
    };
    assert_eq!(d.iter().map(|d| d.code).collect::<Vec<_>>(), [Code::E4010]);
}
