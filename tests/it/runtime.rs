//! Runtime program errors as test data: every file of `tests/runtime/` is a
//! program that checks clean but fails when `torpl run` runs it, named after
//! the code it must report; its rendered and JSON diagnostics are insta
//! snapshots (`tests/snapshots/runtime-*.snap`). Adding a case is adding a file.

use std::path::PathBuf;
use torpl::cli::Outcome;
use torpl::cli::run::{RunArgs, execute, json};
use torpl::diag::render;
use torpl::line::Stop;
use torpl::report::RunEnd;

fn cases() -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir("tests/runtime")
        .expect("tests/runtime is part of the repository")
        .map(|e| e.expect("a readable directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "torpl"))
        .collect();
    out.sort();
    out
}

#[test]
fn every_runtime_error_program_stops_with_its_code_and_matches_its_snapshot() {
    let cases = cases();
    assert!(cases.len() >= 14, "one program per runtime code");
    for path in cases {
        let name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .expect("an ASCII file name")
            .to_string();
        let code = name
            .split('-')
            .next()
            .expect("a code before the first dash");
        let r = execute(&RunArgs {
            file: path.clone(),
            cell: None,
            stop: Stop::Parts(10),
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
        let codes: Vec<&str> = r.diagnostics.iter().map(|d| d.code.as_str()).collect();
        assert_eq!(codes, [code], "{}: the one diagnostic", path.display());
        assert_eq!(
            r.outcome,
            Outcome::ProgramErrors,
            "{}: exit code 1",
            path.display()
        );
        let report = r.report.as_ref().expect("the run's report up to the error");
        assert_eq!(report.end, RunEnd::Error);
        let human = render::human(&r.files, &r.diagnostics, false);
        let object: serde_json::Value =
            serde_json::from_str(&json(&r)).expect("run prints one JSON object");
        let diagnostics = serde_json::to_string_pretty(&object["diagnostics"]).expect("JSON");
        insta::with_settings!({ snapshot_path => "../snapshots", prepend_module_to_snapshot => false, omit_expression => true }, {
            insta::assert_snapshot!(format!("runtime-{name}"), format!("{human}\n{diagnostics}\n"));
        });
    }
}

#[test]
fn a_program_without_a_cell_is_bad_input() {
    let dir = tempfile::Builder::new()
        .prefix("torpl-nocell-")
        .tempdir()
        .expect("a writable temporary directory");
    let path = dir.path().join("no-cell.torpl");
    std::fs::write(&path, "MOVE EMPTY TO A\n").expect("writable");
    let r = execute(&RunArgs {
        file: path,
        cell: None,
        stop: Stop::Parts(1),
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
    assert_eq!(r.outcome, Outcome::BadInput);
    assert_eq!(r.diagnostics[0].code.as_str(), "E0811");
    assert!(r.report.is_none());
}

/// `torpl check` finds each runtime error before the run, as a reachable
/// state with its trace (snapshots `verify-*.snap`), a WAIT's TIMEOUT
/// included: verification covers every timing, so a WAIT whose condition
/// can be false may time out (E3007). Geometry
/// and dynamics (E4xxx, E5xxx) are the planners' to find: `torpl check`
/// does not plan moves, so those programs check clean.
#[test]
fn every_runtime_error_is_found_by_check_with_its_trace() {
    for path in cases() {
        let name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .expect("an ASCII file name")
            .to_string();
        if name.starts_with("E4") || name.starts_with("E5") {
            let (_, diags, outcome) =
                torpl::driver::check::check_files(std::slice::from_ref(&path), None);
            assert!(diags.iter().all(|d| !d.is_error()), "{name}: {diags:?}");
            assert_eq!(outcome, Outcome::Ok, "{name}");
            continue;
        }
        let code = name
            .split('-')
            .next()
            .expect("a code before the first dash");
        let (files, diags, outcome) =
            torpl::driver::check::check_files(std::slice::from_ref(&path), None);
        let codes: Vec<&str> = diags
            .iter()
            .filter(|d| d.is_error())
            .map(|d| d.code.as_str())
            .collect();
        assert_eq!(codes, [code], "{}", path.display());
        assert_eq!(outcome, Outcome::ProgramErrors);
        let human = render::human(&files, &diags, false);
        insta::with_settings!({ snapshot_path => "../snapshots", prepend_module_to_snapshot => false, omit_expression => true }, {
            insta::assert_snapshot!(format!("verify-{name}"), human);
        });
    }
}
