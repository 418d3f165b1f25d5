//! Signal and gripper delays (issue 15) on the one-machine, machine-bound
//! line of `tests/variability/`: the cycle grows by exactly the delays on its
//! critical path, a delay drawn from a distribution by its mean, delays of 0 s
//! change no byte, and `torpl check` proves the same with them as without.
//!
//! The closed form. The robot waits at the machine A while it works. Once it
//! sees A READY it picks the part up (τ_u + grip_A + confirm), moves to the
//! output (1 s) and places it (τ_p + release), moves to the feeder (1 s),
//! picks a part up (τ_u + grip_I + confirm), moves to A (1 s) and places it
//! (τ_p + release). A then works start_latency + τ + signal_latency before
//! the robot sees it READY again. Every step waits for the one before, so
//! the cycle is
//!   C = 67 + start_latency + signal_latency + grip_A + grip_I
//!       + 2 confirm + 2 release,
//! 67 = τ (60) + the robot's fixed work (7 s) being the line without delays.

use torpl::cli::Outcome;
use torpl::cli::run::{RunArgs, execute, json};
use torpl::line::Stop;

const PROGRAM: &str = "tests/variability/one_machine.torpl";
const FIXED: &str = "tests/variability/one-machine-fixed.cell.toml";
const DELAYS: &str = "tests/variability/one-machine-delays.cell.toml";

fn args(cell: &str, replications: u64, details: u64) -> RunArgs {
    RunArgs {
        cell: Some(cell.into()),
        stop: Stop::Parts(details),
        replications,
        ..RunArgs::new(PROGRAM)
    }
}

/// One run's cycle time.
fn cycle(cell: &str) -> f64 {
    let r = execute(&args(cell, 1, 40));
    assert_eq!(r.outcome, Outcome::Ok, "{:?}", r.diagnostics);
    r.report
        .expect("a report")
        .cycle_time
        .expect("a cycle time")
}

#[test]
fn the_cycle_grows_by_the_delays_on_its_critical_path() {
    assert_eq!(cycle(FIXED), 67.0);
    // start 2 + signal 1.5 + grip at A 1 (its own) + grip at I 0.5 (the
    // robot's default) + 2 × confirm 0.25 + 2 × release 0.75: binary
    // fractions, so the sums are exact.
    let delays = 2.0 + 1.5 + 1.0 + 0.5 + 2.0 * 0.25 + 2.0 * 0.75;
    assert_eq!(delays, 7.0);
    assert_eq!(cycle(DELAYS), 67.0 + delays);
    // The machine binds the cycle: its WORKING (2 + 60 + 1.5 s) and the
    // robot's least unload/reload window (10.5 s with the gripper's delays)
    // fill all of it.
    let r = execute(&args(DELAYS, 1, 40)).report.expect("a report");
    let b = r.bottleneck.expect("a bottleneck");
    assert_eq!(b.resource, "A", "{b:?}");
    assert_eq!(b.tooling, Some(63.5));
    assert!((b.share - 1.0).abs() < 1e-9, "{b:?}");
}

#[test]
fn the_start_latency_runs_from_start_under_start_signal() {
    // The program STARTs A right after each PLACE: the cycle is the same,
    // the start latency now counted from START.
    let text = std::fs::read_to_string(DELAYS).expect("the cell");
    let signal = text.replace(
        "tooling_time = 60\nstart_latency",
        "tooling_time = 60\nstart = \"signal\"\nstart_latency",
    );
    assert_ne!(text, signal, "the cell's text changed");
    let path = std::env::temp_dir().join(format!(
        "torpl-delays-signal-{}.cell.toml",
        std::process::id()
    ));
    std::fs::write(&path, signal).expect("a temporary cell");
    let c = cycle(path.to_str().expect("a UTF-8 path"));
    let _ = std::fs::remove_file(&path);
    assert_eq!(c, 74.0);
}

#[test]
fn delays_of_zero_change_no_byte() {
    let zero = "tests/variability/one-machine-zero-delays.cell.toml";
    let (a, b) = (execute(&args(FIXED, 1, 30)), execute(&args(zero, 1, 30)));
    assert_eq!(json(&a), json(&b));
    let (ra, rb) = (a.report.expect("a report"), b.report.expect("a report"));
    assert_eq!(ra.human(), rb.human());
    // Nothing varies, so no seed is printed.
    assert_eq!(b.seed, None);
}

#[test]
fn a_variable_delay_adds_its_mean() {
    // signal_latency exponential of mean 3 s, grip uniform on [0.5, 1.5] at
    // both pickups: the mean cycle is 67 + 3 + 2 × 1 = 72 s.
    let a = args(
        "tests/variability/one-machine-variable-delays.cell.toml",
        50,
        200,
    );
    let r = execute(&a);
    assert_eq!(r.outcome, Outcome::Ok, "{:?}", r.diagnostics);
    let ct = r
        .replicated
        .expect("replications")
        .cycle_time
        .expect("a cycle time");
    let [lo, hi] = ct.ci95;
    assert!(lo <= 72.0 && 72.0 <= hi, "[{lo}, {hi}] misses 72");
    // Each replication averages 100 cycles of sd about √(9 + 2/12) = 3.03 s:
    // the interval over 50 is about ±2.01 · 0.303 / √50 = ±0.09 s.
    assert!(hi - lo < 0.5, "[{lo}, {hi}]");
}

#[test]
fn the_checker_proves_the_same_with_delays_as_without() {
    for cell in [FIXED, DELAYS] {
        let (_, diagnostics, outcome) =
            torpl::driver::check::check_files(&[PROGRAM.into()], Some(std::path::Path::new(cell)));
        assert_eq!(outcome, Outcome::Ok, "{cell}: {diagnostics:?}");
        assert!(diagnostics.is_empty(), "{cell}: {diagnostics:?}");
    }
}

/// TORPL.md section 2 under delays: the devices go through the same states
/// in the same order, and the robot makes the same operations, as without
/// them; only the times differ. The traces of the two lines, their time
/// column left out, are the same lines.
#[test]
fn the_delays_move_only_the_times_of_the_events() {
    let dir = std::env::temp_dir().join(format!("torpl-delays-trace-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    let trace = |cell: &str, name: &str| {
        let path = dir.join(name);
        let r = execute(&RunArgs {
            trace: Some(path.clone()),
            ..args(cell, 1, 12)
        });
        assert_eq!(r.outcome, Outcome::Ok, "{:?}", r.diagnostics);
        let text = std::fs::read_to_string(&path).expect("the trace");
        let rows: Vec<(f64, String)> = text
            .lines()
            .skip(1)
            .map(|l| {
                let (t, rest) = l.split_once(',').expect("a time column");
                (t.parse().expect("a time"), rest.to_string())
            })
            .collect();
        rows
    };
    let (plain, delayed) = (trace(FIXED, "fixed.csv"), trace(DELAYS, "delays.csv"));
    let _ = std::fs::remove_dir_all(&dir);
    assert!(plain.len() > 50, "{} events", plain.len());
    let events = |rows: &[(f64, String)]| rows.iter().map(|r| r.1.clone()).collect::<Vec<_>>();
    assert_eq!(events(&plain), events(&delayed));
    // The first READY of A: 3 s (pickup, move, place) then 60 s of tooling
    // without delays; 4.5 s (grip 0.5, confirm 0.25, release 0.75 more),
    // then 2 + 60 + 1.5 s with them.
    let ready = |rows: &[(f64, String)]| {
        rows.iter()
            .find(|r| r.1.starts_with("A,ready"))
            .map(|r| r.0)
            .expect("A gets READY")
    };
    assert_eq!(ready(&plain), 63.0);
    assert_eq!(ready(&delayed), 68.0);
}
