//! `torpl synth` (issue 7): for every line of `programs/` and for random lines
//! (1-6 machines, random tooling and move times), each policy's program is in
//! the canonical layout, verifies clean and runs without a Failure; the
//! nearest program delivers every part exactly when the line model's own
//! generator (eq. 25-33) does; the cycle time `optimal` states is the one the
//! interpreter measures for its program, never longer than scan's or
//! nearest's, and on small lines the minimum over every 1-unit cycle's
//! program run by the interpreter (independent of the max-plus evaluation).

use proptest::prelude::*;
use torpl::cell::{Cell, Criterion, ring};
use torpl::check::{self, LineNames};
use torpl::diag::FileId;
use torpl::interp::line_spec;
use torpl::line::{MoveMatrix, Stop, generator_deliveries};
use torpl::plan::estimate::{CellMoveTimes, MoveTable};
use torpl::plan::{MoveQuery, MoveTimeSource};
use torpl::synth::cycles::Cycle;
use torpl::synth::{self, Policy, Synthesis, emit, measure};
use torpl::verify::{self, Budget};

const POLICIES: [Policy; 3] = [Policy::Scan, Policy::Nearest, Policy::Optimal];

fn load(path: &str) -> Cell {
    let text = std::fs::read_to_string(path).expect("the example cell is in the repository");
    torpl::cell::parse(FileId(0), &text).expect("a valid cell")
}

fn synth_with<M: MoveTimeSource>(cell: &Cell, moves: &M, policy: Policy) -> Synthesis {
    synth::synthesise(
        FileId(0),
        cell,
        "cell.toml",
        moves,
        cell.motion.criterion,
        policy,
    )
    .unwrap_or_else(|e| panic!("{policy:?}: {:?}", e.diagnostic))
}

/// Formatted, no diagnostic from the checks, the lints and the verifier (a
/// complete search), and a run without a Failure.
fn assert_clean<M: MoveTimeSource>(cell: &Cell, moves: &M, s: &Synthesis) {
    let text = &s.text;
    assert_eq!(&emit::canonical(text), text, "formatted:\n{text}");
    let parse = torpl::syntax::parse(FileId(0), text);
    assert!(parse.diagnostics.is_empty(), "{:?}", parse.diagnostics);
    let names = LineNames::from(cell);
    let mut diags = check::check(FileId(0), &parse.program, Some(&names));
    diags.extend(check::lints::lint(FileId(0), &parse.program, Some(cell)));
    assert!(diags.is_empty(), "{diags:?}\n{text}");
    let v = verify::verify(FileId(0), text, &parse.program, cell, Budget::default());
    assert!(v.diagnostics.is_empty(), "{:?}\n{text}", v.diagnostics);
    assert!(v.complete, "the verifier explored every state:\n{text}");
    measure(FileId(0), text, cell, moves, cell.motion.criterion, 100)
        .unwrap_or_else(|e| panic!("runs: {:?}\n{text}", e.diagnostic));
}

/// The nearest program's deliveries equal the generator's. The generator
/// starts at the feeder at time 0, the program at the parking position with
/// a move to the feeder, so the comparison gives that first move 0 s (the
/// line does nothing before the robot's first PICKUP either way).
fn assert_nearest_is_the_generator<M: MoveTimeSource>(cell: &Cell, moves: &M, parts: u64) {
    let positions = moves.positions();
    let parking = cell
        .position_names()
        .position(|n| n == cell.robot.parking)
        .expect("the parking position is a position");
    let tau = |i: usize, j: usize, holding: bool| {
        if i == parking {
            0.0
        } else {
            moves
                .move_time(MoveQuery {
                    from: i,
                    to: j,
                    holding,
                    criterion: cell.motion.criterion,
                })
                .expect("the move can be made")
                .duration
        }
    };
    let table = MoveTable::from_fn(positions, tau);
    let s = synth_with(cell, &table, Policy::Nearest);
    let run = measure(
        FileId(0),
        &s.text,
        cell,
        &table,
        cell.motion.criterion,
        parts,
    )
    .expect("the nearest program runs");
    let spec = line_spec(cell);
    let devices = spec.devices();
    let matrix = MoveMatrix::from_fn(devices, tau).expect("finite move times");
    let (_, generator) =
        generator_deliveries(&spec, &matrix, Stop::Parts(parts)).expect("a valid line");
    assert_eq!(generator.len() as u64, parts);
    assert_eq!(run.deliveries, generator);
}

/// The cycle time `optimal` states is what the interpreter measures for its
/// program: the mean interval over whole periods of the steady state in
/// 1,000 parts (the last 480 intervals), and the last intervals themselves;
/// and it is no longer than the scan and nearest programs' measured ones.
fn assert_optimal_claim<M: MoveTimeSource>(cell: &Cell, moves: &M, s: &Synthesis) {
    let run = measure(FileId(0), &s.text, cell, moves, cell.motion.criterion, 1000)
        .expect("the optimal program runs");
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0);
    assert!(
        close(run.steady_cycle_time, s.cycle_time),
        "measured {} claimed {}\n{}",
        run.steady_cycle_time,
        s.cycle_time,
        s.text
    );
    let best = s.best.as_ref().expect("optimal states its best cycle");
    let d = &run.deliveries;
    // A loop policy's program (when it beats every 1-unit cycle) may repeat
    // over several parts. A cycle's program settles into a periodic steady
    // state whose mean interval is the claim: its period is the cyclicity of
    // the max-plus pass matrix, often 1 part but not always (e.g. intervals
    // alternating about the mean), so the last p intervals average to the
    // claim for some period p of at most 6 parts.
    let periodic = (1..=6).any(|p| {
        let mean = (d[d.len() - 1] - d[d.len() - 1 - p]) / p as f64;
        (mean - s.cycle_time).abs() <= 1e-6 * s.cycle_time.max(1.0)
    });
    assert!(
        best.cycle_time != s.cycle_time || periodic,
        "last intervals {:?} claimed {}",
        d.windows(2)
            .rev()
            .take(6)
            .map(|w| w[1] - w[0])
            .collect::<Vec<_>>(),
        s.cycle_time
    );
    let slack = 1e-9 * s.scan.max(s.nearest).max(1.0);
    assert!(
        s.cycle_time <= s.scan + slack,
        "optimal {} scan {}",
        s.cycle_time,
        s.scan
    );
    assert!(
        s.cycle_time <= s.nearest + slack,
        "optimal {} nearest {}",
        s.cycle_time,
        s.nearest
    );
}

/// The minimum over every 1-unit cycle of the cycle time the interpreter
/// measures for the cycle's program.
fn brute_force_by_simulation<M: MoveTimeSource>(cell: &Cell, moves: &M) -> f64 {
    let n = cell.machines();
    let names = synth::names(cell, "cell.toml");
    let mut best = f64::INFINITY;
    let mut rest: Vec<usize> = (1..=n).collect();
    let mut orders = Vec::new();
    permutations(&mut rest, 0, &mut orders);
    for p in orders {
        let mut order = vec![0];
        order.extend(p);
        let text = emit::cycle_program("brute force", "cycle", &names, &Cycle { order });
        let run = measure(FileId(0), &text, cell, moves, cell.motion.criterion, 600)
            .expect("every cycle's program runs");
        best = best.min(run.steady_cycle_time);
    }
    best
}

fn permutations(v: &mut Vec<usize>, k: usize, out: &mut Vec<Vec<usize>>) {
    if k >= v.len() {
        out.push(v.clone());
        return;
    }
    for i in k..v.len() {
        v.swap(k, i);
        permutations(v, k + 1, out);
        v.swap(k, i);
    }
}

fn examples() -> Vec<Cell> {
    vec![
        load("programs/mill-lathe/mill-lathe.cell.toml"),
        load("programs/five-machine/five-machine.cell.toml"),
    ]
}

#[test]
fn every_policy_on_the_example_lines_is_formatted_verified_and_runs() {
    for cell in examples() {
        let moves = CellMoveTimes::new(&cell);
        for policy in POLICIES {
            assert_clean(&cell, &moves, &synth_with(&cell, &moves, policy));
        }
    }
}

#[test]
fn nearest_on_the_example_lines_is_the_generator() {
    for cell in examples() {
        assert_nearest_is_the_generator(&cell, &CellMoveTimes::new(&cell), 300);
    }
}

#[test]
fn optimal_on_the_example_lines_achieves_its_claim_and_is_strictly_best() {
    // The documented lines where optimal is strictly shorter than both loop
    // policies. On mill-lathe the loops settle into the activity order of
    // the cycle A_0 A_2 A_1, but wait at the output until the miller shows
    // READY before moving to it; the cycle's program moves to the miller at
    // once and WAITs there, so that move (about 2.3 s) overlaps the miller's
    // tooling (book/src/synthesis.md).
    for cell in examples() {
        let moves = CellMoveTimes::new(&cell);
        let s = synth_with(&cell, &moves, Policy::Optimal);
        assert_optimal_claim(&cell, &moves, &s);
        assert!(
            s.cycle_time < s.scan.min(s.nearest) - 0.1,
            "{}: optimal {} scan {} nearest {}",
            cell.name,
            s.cycle_time,
            s.scan,
            s.nearest
        );
    }
}

#[test]
fn optimal_on_the_small_example_is_the_brute_force_minimum_by_simulation() {
    let cell = load("programs/mill-lathe/mill-lathe.cell.toml");
    let moves = CellMoveTimes::new(&cell);
    let s = synth_with(&cell, &moves, Policy::Optimal);
    let brute = brute_force_by_simulation(&cell, &moves);
    assert!(
        (s.cycle_time - brute).abs() <= 1e-9 * brute,
        "{} {brute}",
        s.cycle_time
    );
}

/// The book's table of the policies' cycle times (`book/src/synthesis.md`
/// includes it); `TORPL_BLESS=1` writes it instead of comparing.
const CYCLE_TIMES_TABLE: &str = "book/src/generated/synthesis-cycle-times.md";

#[test]
fn the_programs_directory_holds_the_synthesised_optimal_programs() {
    let mut table = String::from("| line | scan | nearest | optimal |\n|---|---|---|---|\n");
    for (dir, cell_file) in [
        ("programs/mill-lathe", "mill-lathe.cell.toml"),
        ("programs/five-machine", "five-machine.cell.toml"),
    ] {
        let cell = load(&format!("{dir}/{cell_file}"));
        // The move times `torpl synth` uses: planned trajectories.
        let moves = torpl::cli::synth::planned_source(&cell, FileId(0), None);
        let s = synth::synthesise(
            FileId(0),
            &cell,
            cell_file,
            &moves,
            Criterion::Time,
            Policy::Optimal,
        )
        .expect("synthesises");
        let path = format!("{dir}/line_service_optimal.torpl");
        if std::env::var_os("TORPL_BLESS").is_some_and(|v| v == "1") {
            std::fs::write(&path, &s.text).expect("the programs are writable");
        }
        let file = std::fs::read_to_string(&path).expect("the synthesised program is committed");
        assert_eq!(
            file, s.text,
            "{path} is `torpl synth --policy optimal` output"
        );
        let line = dir.trim_start_matches("programs/");
        table.push_str(&format!(
            "| {line} | {:.3} s | {:.3} s | {:.3} s |\n",
            s.scan, s.nearest, s.cycle_time
        ));
    }
    if std::env::var_os("TORPL_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(CYCLE_TIMES_TABLE, &table).expect("the book's sources are writable");
    } else {
        let committed = std::fs::read_to_string(CYCLE_TIMES_TABLE).unwrap_or_default();
        assert_eq!(
            committed, table,
            "{CYCLE_TIMES_TABLE} is out of date: run the tests with TORPL_BLESS=1"
        );
    }
}

#[test]
fn a_line_beyond_eight_machines_gets_the_heuristic_with_its_bound() {
    let tooling = [30.0, 55.0, 20.0, 80.0, 65.0, 10.0, 45.0, 70.0, 25.0];
    let text = ring::ring_cell_text("nine", &tooling, &[3]);
    let cell = torpl::cell::parse(FileId(0), &text).expect("a valid cell");
    let moves = CellMoveTimes::new(&cell);
    let s = synth_with(&cell, &moves, Policy::Optimal);
    assert!(s.text.contains("heuristic"), "{}", s.text);
    assert!(s.text.contains("% longer than"), "{}", s.text);
    let bound = s.lower_bound.expect("optimal states its bound");
    assert!(bound <= s.cycle_time);
    assert_optimal_claim(&cell, &moves, &s);
}

/// A random line: a ring cell with every move's time overridden (a cell's
/// tooling times are > 0).
fn random_cell(tooling: &[f64], signal: &[bool], moves: &[f64]) -> Cell {
    let n = tooling.len();
    let signals: Vec<usize> = (1..=n).filter(|&j| signal[j]).collect();
    let text = ring::ring_cell_text_with_moves("random", tooling, &signals, |i, j, h| {
        moves[(i * 9 + j) * 2 + usize::from(h)]
    });
    torpl::cell::parse(FileId(0), &text).expect("a valid cell")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn random_lines_every_policy_and_the_claims(
        machines in 1usize..=6,
        tooling in prop::collection::vec(prop_oneof![Just(0.01), 0.01f64..50.0], 6),
        signal in prop::collection::vec(any::<bool>(), 8),
        moves in prop::collection::vec(prop_oneof![Just(0.0), 0.0f64..10.0], 9 * 9 * 2),
    ) {
        let cell = random_cell(&tooling[..machines], &signal, &moves);
        let source = CellMoveTimes::new(&cell);
        for policy in POLICIES {
            assert_clean(&cell, &source, &synth_with(&cell, &source, policy));
        }
        assert_nearest_is_the_generator(&cell, &source, 60);
        let s = synth_with(&cell, &source, Policy::Optimal);
        assert_optimal_claim(&cell, &source, &s);
        if machines <= 3 {
            let brute = brute_force_by_simulation(&cell, &source);
            let best = s.best.as_ref().expect("optimal states its best cycle").cycle_time;
            prop_assert!(
                (best - brute).abs() <= 1e-9 * brute.max(1.0),
                "best cycle {} brute force {}", best, brute
            );
        }
    }
}

#[test]
fn the_command_writes_a_program_that_checks_and_runs_and_reports_an_unwritable_file() {
    let dir = std::env::temp_dir().join(format!("torpl-synth-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("out")).expect("a scratch directory");
    let out = dir.join("out/optimal.torpl");
    let torpl = env!("CARGO_BIN_EXE_torpl");
    let status = std::process::Command::new(torpl)
        .env("TORPL_CACHE_DIR", dir.join("cache"))
        .args([
            "synth",
            "programs/mill-lathe/mill-lathe.cell.toml",
            "--policy",
        ])
        .args(["optimal", "-o"])
        .arg(&out)
        .status()
        .expect("torpl runs");
    assert!(status.success());
    let text = std::fs::read_to_string(&out).expect("the program was written");
    // The CELL line is relative to the program's directory.
    let cwd = std::env::current_dir().expect("a working directory");
    let cell = std::fs::canonicalize(cwd.join("programs/mill-lathe/mill-lathe.cell.toml"))
        .expect("the cell exists");
    let named = text
        .lines()
        .find_map(|l| l.strip_prefix("CELL \""))
        .and_then(|l| l.strip_suffix('"'))
        .expect("a CELL line");
    assert_eq!(
        std::fs::canonicalize(dir.join("out").join(named)).expect("the CELL line resolves"),
        cell
    );
    for args in [vec!["check"], vec!["run", "--details", "50"]] {
        let status = std::process::Command::new(torpl)
            .args(&args)
            .arg(&out)
            .stdout(std::process::Stdio::null())
            .status()
            .expect("torpl runs");
        assert!(status.success(), "torpl {args:?}");
    }
    let bad = std::process::Command::new(torpl)
        .args(["synth", "programs/mill-lathe/mill-lathe.cell.toml", "-o"])
        .arg(dir.join("missing/dir/x.torpl"))
        .env("NO_COLOR", "1")
        .output()
        .expect("torpl runs");
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("E0007"));
    let invalid = std::process::Command::new(torpl)
        .args(["synth", "no-such.cell.toml"])
        .output()
        .expect("torpl runs");
    assert_eq!(invalid.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}
