//! Determinism (issue 17): `torpl run`, `plan`, `synth` and `check --format
//! json` print the same bytes on every run of the same input: on one thread
//! and on as many as rayon likes (`RAYON_NUM_THREADS`), and with the machine
//! loaded by other work. No verdict and no figure may depend on the wall
//! clock; each run plans afresh (`--no-cache`), so that the cache cannot hide
//! a difference.

use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

const CELL: &str = "programs/mill-lathe/mill-lathe.cell.toml";
const PROGRAM: &str = "programs/mill-lathe/line_service.torpl";

/// Standard output and standard error of `torpl ARGS`, and its exit code.
fn torpl(args: &[&str], threads: Option<&str>) -> (i32, Vec<u8>, Vec<u8>) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_torpl"));
    cmd.args(args).env("NO_COLOR", "1");
    match threads {
        Some(n) => cmd.env("RAYON_NUM_THREADS", n),
        None => cmd.env_remove("RAYON_NUM_THREADS"),
    };
    let out = cmd.output().expect("torpl runs");
    (out.status.code().unwrap_or(-1), out.stdout, out.stderr)
}

/// Busy threads, one per core, until dropped: the "loaded machine".
struct Load(Arc<AtomicBool>, Vec<std::thread::JoinHandle<()>>);

impl Load {
    fn start() -> Load {
        let stop = Arc::new(AtomicBool::new(false));
        let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
        let threads = (0..cores)
            .map(|_| {
                let stop = stop.clone();
                std::thread::spawn(move || {
                    let mut x = 1u64;
                    while !stop.load(Ordering::Relaxed) {
                        x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
                        std::hint::black_box(x);
                    }
                })
            })
            .collect();
        Load(stop, threads)
    }
}

impl Drop for Load {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
        for t in self.1.drain(..) {
            let _ = t.join();
        }
    }
}

/// Runs `args` on one thread, on the default number, and on the default
/// number with the machine loaded, and asserts the three outputs are equal
/// and that the command did its work (exit `exit`, output not empty).
fn same_bytes_every_time(args: &[&str], exit: i32) {
    let one = torpl(args, Some("1"));
    let many = torpl(args, None);
    let loaded = {
        let _load = Load::start();
        torpl(args, None)
    };
    assert_eq!(
        one.0,
        exit,
        "torpl {args:?}: {}",
        String::from_utf8_lossy(&one.2)
    );
    assert!(!one.1.is_empty(), "torpl {args:?} printed nothing");
    for (what, other) in [("many threads", &many), ("a loaded machine", &loaded)] {
        assert!(
            one == *other,
            "torpl {args:?} on one thread and on {what} differ:\n{}\n---\n{}",
            String::from_utf8_lossy(&one.1),
            String::from_utf8_lossy(&other.1)
        );
    }
}

#[test]
fn torpl_run_prints_the_same_json_and_text_on_every_run() {
    same_bytes_every_time(&["run", PROGRAM, "--no-cache", "--format", "json"], 0);
    same_bytes_every_time(&["run", PROGRAM, "--no-cache"], 0);
}

#[test]
fn torpl_plan_prints_the_same_bytes_on_every_run_without_timings() {
    same_bytes_every_time(
        &[
            "plan",
            CELL,
            "--from",
            "A",
            "--to",
            "B",
            "--holding",
            "--no-cache",
            "--format",
            "json",
        ],
        0,
    );
    same_bytes_every_time(
        &["plan", CELL, "--from", "parking", "--to", "I", "--no-cache"],
        0,
    );
}

#[test]
fn torpl_synth_prints_the_same_program_on_every_run() {
    for policy in ["scan", "optimal"] {
        same_bytes_every_time(&["synth", CELL, "--policy", policy, "--no-cache"], 0);
    }
}

#[test]
fn torpl_check_prints_the_same_json_on_every_run() {
    same_bytes_every_time(&["check", PROGRAM, "--format", "json"], 0);
    // An unsafe program: the counterexample trace must be the same one.
    same_bytes_every_time(
        &[
            "check",
            "programs/errors/E3002-unguarded-paper-loop.torpl",
            "--format",
            "json",
        ],
        1,
    );
}
