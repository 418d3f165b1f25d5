//! Programs as test data: every file of `programs/errors/` with its expected
//! diagnostics (errors and warnings, verification traces included) (insta snapshots in `tests/snapshots/`), and every other program
//! of `programs/` clean and already formatted. Adding a case is adding a file.

use std::path::{Path, PathBuf};
use torpl::cli::Outcome;
use torpl::diag::render;
use torpl::driver::check::check_files;

fn torpl_files(dir: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![PathBuf::from(dir)];
    while let Some(d) = stack.pop() {
        for entry in
            std::fs::read_dir(&d).expect("the programs directory is part of the repository")
        {
            let path = entry.expect("a readable directory entry").path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "torpl") {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

/// The code a file of `programs/errors/` is named after (`E1001-unknown-device.torpl`).
fn expected_code(path: &Path) -> String {
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .expect("an ASCII file name");
    stem.split('-')
        .next()
        .expect("a code before the first dash")
        .to_string()
}

#[test]
fn every_error_program_reports_its_code_and_matches_its_snapshot() {
    let files = torpl_files("programs/errors");
    assert!(files.len() >= 20, "programs/errors/ holds the error cases");
    for path in files {
        let (sources, diags, outcome) = check_files(std::slice::from_ref(&path), None);
        let code = expected_code(&path);
        assert!(
            diags.iter().any(|d| d.code.as_str() == code),
            "{}: expected a {code} diagnostic, got {:?}",
            path.display(),
            diags.iter().map(|d| d.code.as_str()).collect::<Vec<_>>()
        );
        // A file that cannot be read as TORPL text exits 2, as bad input.
        let file_level = ["E0001", "E0002", "E0003", "E0201"].contains(&code.as_str());
        let want = if file_level {
            Outcome::BadInput
        } else {
            Outcome::ProgramErrors
        };
        // A warning's program may have errors besides (W0005's line cannot
        // deliver without the START it lacks); an error's exits as stated.
        if !code.starts_with('W') {
            assert_eq!(outcome, want, "{}: exit code", path.display());
        }
        let human = render::human(&sources, &diags, false);
        let json = render::json(&sources, &diags);
        let name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .expect("an ASCII file name")
            .to_string();
        insta::with_settings!({ snapshot_path => "../snapshots", prepend_module_to_snapshot => false, omit_expression => true }, {
            insta::assert_snapshot!(name, format!("{human}\n{json}\n"));
        });
    }
}

#[test]
fn a_file_over_the_size_limit_is_refused_with_its_code() {
    let dir = std::env::temp_dir().join(format!("torpl-size-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a writable temporary directory");
    let path = dir.join("huge.torpl");
    let line = "MOVE EMPTY TO A\n";
    let text = line.repeat(torpl::syntax::MAX_FILE_BYTES / line.len() + 2);
    std::fs::write(&path, text).expect("a writable temporary directory");
    let (_, diags, outcome) = check_files(std::slice::from_ref(&path), None);
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(outcome, Outcome::BadInput);
    assert_eq!(diags.len(), 1);
    assert_eq!(diags[0].code.as_str(), "E0201");
}

#[test]
fn every_example_program_checks_clean_and_is_formatted() {
    let files: Vec<PathBuf> = torpl_files("programs")
        .into_iter()
        .filter(|p| !p.starts_with("programs/errors"))
        .collect();
    assert!(files.len() >= 4, "the example programs are present");
    for path in files {
        let (sources, diags, outcome) = check_files(std::slice::from_ref(&path), None);
        assert!(
            diags.is_empty(),
            "{}:\n{}",
            path.display(),
            render::human(&sources, &diags, false)
        );
        assert_eq!(outcome, Outcome::Ok);
        let text = std::fs::read_to_string(&path).expect("a readable example");
        let parse = torpl::syntax::parse(torpl::diag::FileId(0), &text);
        let formatted = torpl::syntax::fmt::format(&parse, &text).expect("no syntax errors");
        assert_eq!(formatted, text, "{} is not formatted", path.display());
    }
}

#[test]
fn the_binary_exits_with_the_documented_codes() {
    let bin = env!("CARGO_BIN_EXE_torpl");
    let status = |args: &[&str]| {
        std::process::Command::new(bin)
            .env(
                "TORPL_CACHE_DIR",
                std::env::temp_dir().join(format!("torpl-programs-cache-{}", std::process::id())),
            )
            .args(args)
            .output()
            .expect("the binary runs")
            .status
            .code()
    };
    assert_eq!(
        status(&["check", "programs/mill-lathe/line_service.torpl"]),
        Some(0)
    );
    assert_eq!(
        status(&["check", "programs/errors/E1001-unknown-device.torpl"]),
        Some(1)
    );
    assert_eq!(
        status(&["check", "programs/errors/no-such-file.torpl"]),
        Some(2)
    );
    assert_eq!(status(&["check"]), Some(2), "clap's usage error");
    assert_eq!(
        status(&["fmt", "--check", "programs/mill-lathe/line_service.torpl"]),
        Some(0)
    );
}

#[test]
fn ten_thousand_nested_ifs_are_one_depth_diagnostic_not_a_crash() {
    let depth = 10_000;
    let text = "IF M[0] EQ READY THEN\n".repeat(depth) + &"END IF\n".repeat(depth);
    let parsed = torpl::syntax::parse(torpl::diag::FileId(0), &text);
    let codes: Vec<&str> = parsed.diagnostics.iter().map(|d| d.code.as_str()).collect();
    assert_eq!(codes, ["E0202"]);
    let diags = torpl::check::check(torpl::diag::FileId(0), &parsed.program, None);
    assert!(diags.is_empty());
}

#[test]
fn an_empty_file_is_an_empty_program() {
    let parsed = torpl::syntax::parse(torpl::diag::FileId(0), "");
    assert!(parsed.diagnostics.is_empty());
    assert!(parsed.program.body.is_empty() && parsed.program.name.is_none());
}
