//! Hostile inputs (issue "Nothing hangs, nothing lies"): every file of
//! `tests/hostile/` carries its own cases, one a line, in comments:
//!
//! ```text
//! # hostile: ARGS => exit N [codes C...] [cpu S] [contains "TEXT"]
//! ```
//!
//! Each case runs the `torpl` binary with ARGS (`{file}` is the file itself,
//! `{dir}` its directory; paths are relative to the repository) under a limit
//! of CPU time (`cpu`, 2 s by default), of address space (4 GiB) and of the
//! main thread's stack (1 MiB), and
//! must exit with N; with `codes`, the JSON output's diagnostics have exactly
//! those codes (in file order, repeats included); with `contains`, the output
//! (standard output, then standard error) holds TEXT. A case killed at its
//! limit fails. Inputs too large for a file in the repository (deep macro
//! nesting, long names, long chains, large files) are generated here at test
//! time into the build's temporary directory, and run the same way.

use std::path::{Path, PathBuf};
use std::process::Command;

const DIR: &str = "tests/hostile";
/// Address space for one case: the parser's own stack (256 MiB, reserved,
/// not touched) and the planner's tables fit well below it.
const ADDRESS_SPACE: u64 = 4 << 30;
const DEFAULT_CPU_SECONDS: u64 = 2;
/// The main thread's stack (`ulimit -s`; 8 MiB by default): torpl must not
/// depend on it, as its work runs on a thread with a stack of its own.
const MAIN_STACK: u64 = 1 << 20;

/// One `# hostile:` line.
#[derive(Debug)]
struct Case {
    args: Vec<String>,
    exit: i32,
    codes: Option<Vec<String>>,
    cpu: u64,
    contains: Option<String>,
}

/// Splits a line into words; `"..."` is one word.
fn words(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text.trim();
    while !rest.is_empty() {
        if let Some(quoted) = rest.strip_prefix('"') {
            let end = quoted.find('"').expect("a closing quote");
            out.push(quoted[..end].to_string());
            rest = quoted[end + 1..].trim_start();
        } else {
            let end = rest.find(char::is_whitespace).unwrap_or(rest.len());
            out.push(rest[..end].to_string());
            rest = rest[end..].trim_start();
        }
    }
    out
}

fn cases(path: &Path, text: &str) -> Vec<Case> {
    let dir = path.parent().expect("a file in a directory");
    text.lines()
        .filter_map(|l| l.strip_prefix("# hostile:"))
        .map(|line| {
            let (args, expect) = line
                .split_once("=>")
                .unwrap_or_else(|| panic!("{}: `=>` missing in `{line}`", path.display()));
            let args = words(args)
                .into_iter()
                .map(|a| {
                    a.replace("{file}", &path.display().to_string())
                        .replace("{dir}", &dir.display().to_string())
                })
                .collect();
            let mut case = Case {
                args,
                exit: -1,
                codes: None,
                cpu: DEFAULT_CPU_SECONDS,
                contains: None,
            };
            let expect = words(expect);
            let mut i = 0;
            while i < expect.len() {
                let value = |k: usize| expect.get(k).cloned().unwrap_or_default();
                match expect[i].as_str() {
                    "exit" => {
                        case.exit = value(i + 1).parse().expect("exit N");
                        i += 2;
                    }
                    "cpu" => {
                        case.cpu = value(i + 1).parse().expect("cpu S");
                        i += 2;
                    }
                    "contains" => {
                        case.contains = Some(value(i + 1));
                        i += 2;
                    }
                    "codes" => {
                        let codes: Vec<String> = expect[i + 1..]
                            .iter()
                            .take_while(|w| w.starts_with('E') || w.starts_with('W'))
                            .cloned()
                            .collect();
                        i += 1 + codes.len();
                        case.codes = Some(codes);
                    }
                    other => panic!("{}: unknown expectation `{other}`", path.display()),
                }
            }
            assert!(case.exit >= 0, "{}: `exit N` missing", path.display());
            case
        })
        .collect()
}

/// Runs `args` under the CPU and memory limits; (exit code, output).
fn run_limited(args: &[String], cpu: u64) -> (i32, String) {
    let output = Command::new("prlimit")
        .arg(format!("--cpu={cpu}"))
        .arg(format!("--as={ADDRESS_SPACE}"))
        .arg(format!("--stack={MAIN_STACK}"))
        .arg("--")
        .arg(env!("CARGO_BIN_EXE_torpl"))
        .args(args)
        .env("NO_COLOR", "1")
        .output()
        .expect("prlimit (util-linux) runs torpl");
    let mut text = String::from_utf8_lossy(&output.stdout).into_owned();
    let stdout_len = text.len();
    text.push_str(&String::from_utf8_lossy(&output.stderr));
    let code = match output.status.code() {
        Some(c) => c,
        None => panic!(
            "`torpl {}` was killed ({}), past {cpu} s of CPU time or {ADDRESS_SPACE} bytes:\n{}",
            args.join(" "),
            output.status,
            &text[stdout_len..]
        ),
    };
    (code, text)
}

/// The codes of the diagnostics in the JSON object on the first line of
/// standard output that holds one.
fn codes(output: &str) -> Vec<String> {
    let start = output.find('{').expect("a JSON object in the output");
    let mut stream = serde_json::Deserializer::from_str(&output[start..]).into_iter();
    let value: serde_json::Value = stream.next().expect("one JSON value").expect("valid JSON");
    value["diagnostics"]
        .as_array()
        .expect("a diagnostics list")
        .iter()
        .map(|d| d["code"].as_str().unwrap_or_default().to_string())
        .collect()
}

fn check(path: &Path, case: &Case) {
    let shown = format!("{}: torpl {}", path.display(), case.args.join(" "));
    let (exit, output) = run_limited(&case.args, case.cpu);
    let clipped: String = output.chars().take(3000).collect();
    assert_eq!(exit, case.exit, "{shown} exits with {exit}:\n{clipped}");
    if let Some(want) = &case.codes {
        assert_eq!(&codes(&output), want, "{shown}:\n{clipped}");
    }
    if let Some(text) = &case.contains {
        assert!(
            output.contains(text.as_str()),
            "{shown} does not say `{text}`:\n{clipped}"
        );
    }
}

#[test]
fn every_hostile_file_answers_as_its_cases_say() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(DIR)
        .expect("tests/hostile is part of the repository")
        .map(|e| e.expect("a directory entry").path())
        .collect();
    files.sort();
    let mut count = 0;
    for path in files {
        let bytes = std::fs::read(&path).expect("a readable fixture");
        let text = String::from_utf8_lossy(&bytes);
        let found = cases(&path, &text);
        // Cell files used by a program's case may have none of their own.
        if found.is_empty()
            && path
                .extension()
                .is_some_and(|e| e == "torpl" || e == "args")
        {
            panic!("{} has no `# hostile:` case", path.display());
        }
        for case in &found {
            check(&path, case);
            count += 1;
        }
    }
    assert!(count >= 20, "only {count} hostile cases");
}

// ---- inputs generated at test time -------------------------------------------

/// Writes a generated input and runs its cases (given as `# hostile:` lines
/// in `header`, with `{file}` for it).
fn generated(name: &str, header: &str, body: &str) {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("hostile");
    std::fs::create_dir_all(&dir).expect("a writable build directory");
    let path = dir.join(name);
    std::fs::write(&path, format!("{header}{body}")).expect("a writable build directory");
    let found = cases(&path, header);
    assert!(!found.is_empty());
    for case in &found {
        check(&path, case);
    }
}

/// The mill-lathe cell, from the generated files' directory.
fn mill_lathe() -> String {
    std::fs::canonicalize("programs/mill-lathe/mill-lathe.cell.toml")
        .expect("the example cell")
        .display()
        .to_string()
}

/// m_k calls m_{k-1} twice, `levels` deep: inlined, 2^levels walks of m_0.
fn doubling_macros(levels: usize, cell: Option<&str>) -> String {
    let mut text = String::from("PROGRAM deep\n");
    if let Some(c) = cell {
        text.push_str(&format!("CELL \"{c}\"\n"));
    }
    text.push_str("MACRO m0()\n  MOVE EMPTY TO I\nEND MACRO\n");
    for k in 1..=levels {
        text.push_str(&format!(
            "MACRO m{k}()\n  m{0}()\n  m{0}()\nEND MACRO\n",
            k - 1
        ));
    }
    text.push_str(&format!("m{levels}()\n"));
    text
}

#[test]
fn macros_that_double_forty_levels_deep_are_checked_at_once() {
    generated(
        "doubling-macros.torpl",
        "# hostile: check {file} --format json => exit 0 codes cpu 1\n",
        &doubling_macros(40, None),
    );
    // With the cell, the run's 2^40 statements take no time (every MOVE is to
    // where the robot already is): E3006, for verification and run alike.
    let cell = mill_lathe();
    generated(
        "doubling-macros-with-cell.torpl",
        "# hostile: check {file} --format json => exit 1 codes E3006\n\
         # hostile: run {file} --format json => exit 1 codes E3006\n",
        &doubling_macros(40, Some(&cell)),
    );
}

#[test]
fn a_chain_of_ten_thousand_macros_is_checked_in_linear_time() {
    let n = 10_000;
    let mut body = String::from("PROGRAM chain\n");
    for k in 0..n {
        if k + 1 < n {
            body.push_str(&format!("MACRO m{k}()\n  m{}()\nEND MACRO\n", k + 1));
        } else {
            body.push_str(&format!("MACRO m{k}()\n  HALT\nEND MACRO\n"));
        }
    }
    body.push_str("m0()\n");
    generated(
        "macro-chain.torpl",
        "# hostile: check {file} --format json => exit 0 codes cpu 1\n",
        &body,
    );
    // With a cell, verification expands the chain too, 10,000 calls deep
    // (under the 1 MiB main-thread stack of every case: the CLI's own
    // thread has the stack it needs), and finds that the program ends
    // before it delivers (E3008).
    let with_cell = body.replacen(
        "PROGRAM chain\n",
        &format!("PROGRAM chain\nCELL \"{}\"\n", mill_lathe()),
        1,
    );
    generated(
        "macro-chain-with-cell.torpl",
        "# hostile: check {file} --format json => exit 1 codes E3008 cpu 4\n",
        &with_cell,
    );
    // Closed into a ring, every macro is recursive: one E1010 each.
    let ring = body.replace("  HALT\n", "  m0()\n");
    let codes = vec!["E1010"; n].join(" ");
    generated(
        "macro-ring.torpl",
        &format!("# hostile: check {{file}} --format json => exit 1 codes {codes} cpu 1\n"),
        &ring,
    );
}

#[test]
fn long_unknown_names_get_their_error_without_a_quadratic_suggestion() {
    let cell = mill_lathe();
    let long = "x".repeat(1 << 20);
    generated(
        "megabyte-position.torpl",
        "# hostile: check {file} --format json => exit 1 codes E1002 cpu 1\n",
        &format!("PROGRAM p\nCELL \"{cell}\"\nMOVE EMPTY TO {long}\n"),
    );
    let name = "y".repeat(40_000);
    let typo = format!("{}z", &name[1..]);
    generated(
        "forty-kilobyte-macro.torpl",
        "# hostile: check {file} --format json => exit 1 codes W0001 E1004 cpu 1\n",
        &format!("PROGRAM p\nMACRO {name}()\n  HALT\nEND MACRO\n{typo}()\n"),
    );
}

#[test]
fn deep_nesting_long_expressions_and_huge_numbers_have_their_codes() {
    let depth = 100_000;
    generated(
        "deep-nesting.torpl",
        "# hostile: check {file} => exit 1 cpu 1 contains \"E0202\"\n",
        &format!(
            "PROGRAM p\n{}HALT\n{}",
            "LOOP\n".repeat(depth),
            "END LOOP\n".repeat(depth)
        ),
    );
    let sum = vec!["1"; 5000].join(" + ");
    generated(
        "long-expression.torpl",
        "# hostile: check {file} --format json => exit 1 codes E0203 cpu 1\n",
        &format!("PROGRAM p\nMOVE EMPTY TO M[{sum}]\n"),
    );
    generated(
        "huge-number.torpl",
        "# hostile: check {file} --format json => exit 1 codes E0006 cpu 1\n",
        "PROGRAM p\nMOVE EMPTY TO M[99999999999999999999999]\n",
    );
    // A long program is checked and verified in linear time: 50,000
    // statements, 10,000 parts carried through the line one by one.
    let cell = mill_lathe();
    let one_part = "PICK-AND-PLACE part FROM I TO A\nWAIT FOR A EQ READY\n\
                    PICK-AND-PLACE part FROM A TO B\nWAIT FOR B EQ READY\n\
                    PICK-AND-PLACE part FROM B TO O\n";
    generated(
        "long-program.torpl",
        "# hostile: check {file} --format json => exit 0 codes cpu 2\n",
        &format!("PROGRAM p\nCELL \"{cell}\"\n{}", one_part.repeat(10_000)),
    );
}

#[test]
fn a_file_over_the_limit_is_reported_with_its_real_size() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("hostile");
    std::fs::create_dir_all(&dir).expect("a writable build directory");
    let path = dir.join("fifty-megabytes.torpl");
    let size = 50 * 1024 * 1024 + 7;
    std::fs::write(&path, "#".repeat(size)).expect("a writable build directory");
    let args = vec!["check".into(), path.display().to_string()];
    let (exit, output) = run_limited(&args, DEFAULT_CPU_SECONDS);
    std::fs::remove_file(&path).ok();
    assert_eq!(exit, 2, "{output}");
    assert!(
        output.contains(&format!("the file has {size} bytes")),
        "{output}"
    );
}

#[test]
fn a_closed_standard_output_ends_the_output_without_a_panic() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_torpl"))
        .args([
            "run",
            "programs/mill-lathe/line_service.torpl",
            "--format",
            "json",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("torpl runs");
    // The reader goes away before the report is written.
    drop(child.stdout.take());
    let output = child.wait_with_output().expect("torpl ends");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn a_report_into_a_very_long_line_shows_a_window_of_it() {
    let cell = mill_lathe();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("hostile");
    std::fs::create_dir_all(&dir).expect("a writable build directory");
    let path = dir.join("long-line.torpl");
    let before = "MOVE EMPTY TO I; ".repeat(250);
    let after = "x".repeat(2000);
    std::fs::write(
        &path,
        format!("PROGRAM p\nCELL \"{cell}\"\n{before}MOVE EMPTY TO nowhere # {after}\n"),
    )
    .expect("a writable build directory");
    let (exit, output) = run_limited(&["check".into(), path.display().to_string()], 2);
    assert_eq!(exit, 1);
    let widest = output.lines().map(|l| l.chars().count()).max().unwrap_or(0);
    assert!(widest <= 300, "a line of {widest} columns");
    assert!(output.contains("nowhere"), "{output}");
}
