//! Experiments (`torpl explore`, issue 14), on the one-machine line of
//! `tests/explore/one-machine.cell.toml` (a three-joint arm that plans in a
//! fraction of a second) and the experiments beside it:
//! - known answers: a tooling-time sweep follows the closed form, the best
//!   of a one-dimensional layout sweep is the one a loop over `torpl run`
//!   finds, and the Pareto front of the 3-move criteria sweep is the
//!   non-dominated set of the 8 programs written out with MINIMIZE;
//! - scene validity: a machine moved into the post, below the floor or out
//!   of reach is a row with its code, never run;
//! - bad experiment files: every `tests/explore/eNNNN-*.explore.toml` gets
//!   its code, as its snapshot shows (adding a case is adding a file);
//! - shards: for N in 1..=5 the merge equals the unsharded result byte for
//!   byte; a missing shard is named; the thread count changes nothing;
//! - `--write-best` writes a cell and program that `torpl run` runs to the
//!   best variant's cycle time.

use std::path::{Path, PathBuf};
use torpl::cli::Outcome;
use torpl::cli::run::{RunArgs, execute};
use torpl::diag::{Files, render};
use torpl::explore::summary::{self, MergeError, Objective, ShardLine, Summary};
use torpl::explore::{self, Experiment, Options};
use torpl::line::Stop;

const DIR: &str = "tests/explore";

fn options() -> Options {
    Options {
        max_variants: explore::DEFAULT_MAX_VARIANTS,
        verify: false,
        cache: None,
    }
}

fn load(name: &str) -> Experiment {
    let mut files = Files::new();
    let path = PathBuf::from(DIR).join(name);
    match Experiment::load(&mut files, &path, &options()) {
        Ok(e) => e,
        Err(d) => panic!("{name}: {}", render::human(&files, &d, false)),
    }
}

fn summary_of(exp: &Experiment) -> Summary {
    Summary::of(exp.meta(), Objective::CycleTime, explore::run(exp, 0, 1))
}

fn cycle(s: &Summary, variant: u64) -> Option<f64> {
    s.rows
        .iter()
        .find(|r| r.variant == variant)
        .and_then(|r| r.result.as_ref()?.cycle_time)
}

/// `torpl run` of `program` on `cell` for `details` parts.
fn run(program: &Path, cell: &Path, details: u64) -> torpl::cli::run::RunResult {
    execute(&RunArgs {
        cell: Some(cell.to_path_buf()),
        stop: Stop::Parts(details),
        ..run_args(program)
    })
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("torpl-explore-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    dir
}

#[test]
fn a_tooling_time_sweep_follows_the_closed_form() {
    let exp = load("tooling-sweep.explore.toml");
    let s = summary_of(&exp);
    assert_eq!(s.meta.variants, 6);
    // The program is sequential: the cycle is the tooling time plus the
    // robot's 4 handlings of 1 s and its 3 moves, each made once a cycle.
    let base = run(
        Path::new("tests/explore/three_moves.torpl"),
        Path::new("tests/explore/one-machine.cell.toml"),
        40,
    );
    let report = base.report.expect("the base run's report");
    let moves: f64 = report.moves.iter().map(|m| m.duration).sum();
    assert_eq!(report.moves.len(), 3);
    let constant = cycle(&s, 0).expect("every variant runs") - 40.0;
    for (i, tau) in [40.0, 50.0, 60.0, 70.0, 80.0, 90.0].into_iter().enumerate() {
        let t = cycle(&s, i as u64).expect("every variant runs");
        assert!(
            (t - tau - constant).abs() < 1e-9,
            "tau = {tau}: cycle {t}, not tau + {constant}"
        );
    }
    // The report's move durations are means over the run, whose first move
    // starts from the parking configuration rather than the cycle's: within
    // a millisecond of the steady state's.
    assert!(
        (constant - (4.0 + moves)).abs() < 1e-3,
        "the robot's work per cycle {constant}, its handlings and moves {}",
        4.0 + moves
    );
    assert_eq!(s.best, Some(0));
    // The slope at the base point (60 s) is exactly 1 s per s of tooling.
    let e = &s.effects[0];
    assert_eq!(e.method, "central difference");
    assert!((e.cycle_time_per_unit.unwrap() - 1.0).abs() < 1e-9);
    // The six variants differ in a tooling time only: one workscene, whose
    // moves were planned once.
    let (made, scenes) = exp.plans_made();
    assert_eq!(scenes, 1);
    let one = run(
        Path::new("tests/explore/three_moves.torpl"),
        Path::new("tests/explore/one-machine.cell.toml"),
        40,
    );
    assert_eq!(
        made, one.plans_made,
        "6 variants planned more than one run does"
    );
}

/// The criteria sweep's program with each MOVE's MINIMIZE set as `letters` says.
fn with_criteria(text: &str, letters: &[char]) -> String {
    let mut k = 0;
    text.lines()
        .map(|l| {
            if l.trim_start().starts_with("MOVE") {
                let c = if letters[k] == 'E' { "ENERGY" } else { "TIME" };
                k += 1;
                l.replace("MINIMIZE TIME", &format!("MINIMIZE {c}"))
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

#[test]
fn the_pareto_front_of_a_three_move_criteria_sweep_is_the_non_dominated_set_of_all_eight_runs() {
    let exp = load("criteria-three-moves.explore.toml");
    assert_eq!(
        exp.criteria_moves,
        ["I -> A holding", "A -> O holding", "O -> I empty"],
        "the moves in the program's order"
    );
    let s = summary_of(&exp);
    assert_eq!(s.meta.variants, 8);
    let dir = temp_dir("criteria");
    let text = std::fs::read_to_string("tests/explore/three_moves.torpl").unwrap();
    let cell = std::fs::canonicalize("tests/explore/one-machine.cell.toml").unwrap();
    // Each of the 8 programs written out and run: (letters, cycle, energy).
    let mut runs = Vec::new();
    for row in &s.rows {
        let letters: Vec<char> = row.levels[0].to_string().chars().collect();
        let path = dir.join(format!("{}.torpl", row.levels[0]));
        std::fs::write(&path, with_criteria(&text, &letters)).unwrap();
        let r = run(&path, &cell, 20);
        assert_eq!(r.outcome, Outcome::Ok, "{:?}", r.diagnostics);
        let report = r.report.unwrap();
        let (t, e) = (
            report.cycle_time.unwrap(),
            report.energy_per_part_j.unwrap(),
        );
        let m = row.result.as_ref().unwrap();
        assert_eq!(
            (m.cycle_time, m.energy_j),
            (Some(t), Some(e)),
            "{}",
            row.levels[0]
        );
        runs.push((row.variant, t, e));
    }
    let dominated = |&(_, t, e): &(u64, f64, f64)| {
        runs.iter()
            .any(|&(_, t2, e2)| t2 <= t && e2 <= e && (t2 < t || e2 < e))
    };
    let mut brute: Vec<u64> = runs.iter().filter(|r| !dominated(r)).map(|r| r.0).collect();
    let mut front = s.pareto.clone();
    brute.sort_unstable();
    front.sort_unstable();
    assert_eq!(front, brute);
    assert!(front.len() >= 2, "time and energy trade off: {front:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_best_of_a_layout_sweep_is_the_one_a_loop_over_torpl_run_finds() {
    let exp = load("layout-line.explore.toml");
    let s = summary_of(&exp);
    let dir = temp_dir("layout");
    let cell = std::fs::read_to_string("tests/explore/one-machine.cell.toml").unwrap();
    let program = std::fs::canonicalize("tests/explore/three_moves.torpl").unwrap();
    let mut best: Option<(f64, u64)> = None;
    for (i, dx) in [-0.25, -0.125, 0.0, 0.125, 0.25].into_iter().enumerate() {
        // The machine and its table moved by dx along x, written by hand.
        let moved = cell
            .replace(
                "position = [0, 0.7, 0.36]",
                &format!("position = [{}, 0.7, 0.36]", 0.0 + dx),
            )
            .replace(
                "at = [0, 0.7, 0.15]",
                &format!("at = [{}, 0.7, 0.15]", 0.0 + dx),
            );
        let path = dir.join(format!("{i}.cell.toml"));
        std::fs::write(&path, moved).unwrap();
        let r = run(&program, &path, 20);
        let explored = s.rows.iter().find(|r| r.variant == i as u64).unwrap();
        match r.report.and_then(|rep| rep.cycle_time) {
            Some(t) => {
                assert_eq!(cycle(&s, i as u64), Some(t), "offset {dx}");
                if best.is_none_or(|(b, _)| t < b) {
                    best = Some((t, i as u64));
                }
            }
            None => {
                // The table in the post: E4008 for torpl run and for explore.
                assert!(r.diagnostics.iter().any(|d| d.code.as_str() == "E4008"));
                assert_eq!(explored.infeasible.as_ref().unwrap().code, "E4008");
            }
        }
    }
    assert_eq!(s.best, best.map(|b| b.1));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_scene_that_cannot_be_built_or_reached_is_a_row_with_its_code() {
    let s = summary_of(&load("scene-validity.explore.toml"));
    let code = |v: u64| {
        let r = s.rows.iter().find(|r| r.variant == v).unwrap();
        r.infeasible.as_ref().map(|i| i.code.clone())
    };
    // Levels: x in {0, 0.25}, y in {0, 1}, z in {-0.4, 0}; z changes fastest.
    assert_eq!(code(1), None, "the machine where the cell puts it runs");
    assert_eq!(code(5).as_deref(), Some("E4008"), "the table in the post");
    assert_eq!(
        code(0).as_deref(),
        Some("E4010"),
        "the table below the floor"
    );
    assert_eq!(
        code(3).as_deref(),
        Some("E4001"),
        "the machine out of reach"
    );
    assert_eq!(s.feasible, 1);
    assert_eq!(s.best, Some(1));
}

#[test]
fn every_bad_experiment_file_gets_its_code() {
    let mut names: Vec<String> = std::fs::read_dir(DIR)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with('e') && n.ends_with(".explore.toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 6);
    for name in names {
        let mut files = Files::new();
        let path = format!("{DIR}/{name}");
        let diags = match Experiment::load(&mut files, Path::new(&path), &options()) {
            Ok(_) => panic!("{name} loaded"),
            Err(d) => d,
        };
        let code = name[..5].to_uppercase();
        assert!(
            diags.iter().any(|d| d.code.as_str() == code),
            "{name}: {:?}",
            diags.iter().map(|d| d.code).collect::<Vec<_>>()
        );
        let stem = name.trim_end_matches(".explore.toml").to_string();
        insta::with_settings!({
            snapshot_path => "../explore/snapshots",
            prepend_module_to_snapshot => false,
            description => path.clone(),
            omit_expression => true,
        }, {
            insta::assert_snapshot!(stem, render::human(&files, &diags, false));
        });
    }
}

#[test]
fn over_the_variant_limit_the_run_is_refused() {
    let mut files = Files::new();
    let opts = Options {
        max_variants: 17,
        ..options()
    };
    let Err(d) = Experiment::load(
        &mut files,
        Path::new("tests/explore/sharded-grid.explore.toml"),
        &opts,
    ) else {
        panic!("18 variants ran under a limit of 17");
    };
    assert_eq!(d[0].code.as_str(), "E0906");
    assert!(d[0].message.contains("18 variants"), "{}", d[0].message);
}

fn shard_text(exp: &Experiment, k: u64, n: u64) -> String {
    explore::run(exp, k, n)
        .into_iter()
        .map(|row| {
            let line = ShardLine {
                shard: k,
                shards: n,
                meta: exp.meta(),
                row,
            };
            serde_json::to_string(&line).unwrap() + "\n"
        })
        .collect()
}

#[test]
fn merged_shards_equal_the_unsharded_run_byte_for_byte() {
    let exp = load("sharded-grid.explore.toml");
    let whole = summary_of(&exp).json();
    for n in 1..=5 {
        let texts: Vec<String> = (0..n).rev().map(|k| shard_text(&exp, k, n)).collect();
        let (meta, rows) = summary::merge(&texts).unwrap();
        assert_eq!(
            Summary::of(meta, Objective::CycleTime, rows).json(),
            whole,
            "{n} shards"
        );
        if n > 1 {
            let missing: Vec<String> = (0..n)
                .filter(|&k| k != 1)
                .map(|k| shard_text(&exp, k, n))
                .collect();
            match summary::merge(&missing) {
                Err(MergeError::Missing { shard, shards, .. }) => {
                    assert_eq!((shard, shards), (1, n))
                }
                other => panic!("{n} shards without shard 1: {other:?}"),
            }
            let twice = vec![shard_text(&exp, 0, n), shard_text(&exp, 0, n)];
            assert!(matches!(
                summary::merge(&twice),
                Err(MergeError::Duplicate { shard: 0, .. })
            ));
        }
    }
}

#[test]
fn the_result_does_not_depend_on_the_thread_count() {
    let exp = load("sharded-grid.explore.toml");
    let on = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| summary_of(&exp).json())
    };
    let one = on(1);
    assert_eq!(one, on(2));
    assert_eq!(one, on(4));
    assert!(one.contains("\"variants\":18"));
}

#[test]
fn the_best_variant_written_out_runs_to_its_cycle_time() {
    let exp = load("tooling-sweep.explore.toml");
    let s = summary_of(&exp);
    let best = s.rows.iter().find(|r| Some(r.variant) == s.best).unwrap();
    let (cell, program, name) =
        explore::variant::best_files(&exp, &best.levels, "best.cell.toml").unwrap();
    assert_eq!(name, "three_moves");
    assert!(cell.contains("#   device.A.tooling_time = 40"));
    let dir = temp_dir("best");
    std::fs::write(dir.join("best.cell.toml"), cell).unwrap();
    std::fs::write(dir.join("three_moves.torpl"), program).unwrap();
    // The program's CELL line names the written cell.
    let r = execute(&run_args(&dir.join("three_moves.torpl")));
    assert_eq!(r.outcome, Outcome::Ok, "{:?}", r.diagnostics);
    assert_eq!(r.report.unwrap().cycle_time, cycle(&s, best.variant));
    let _ = std::fs::remove_dir_all(&dir);
}

fn run_args(program: &Path) -> RunArgs {
    RunArgs {
        stop: Stop::Parts(40),
        ..RunArgs::new(program)
    }
}

#[test]
fn the_report_page_draws_every_feasible_variant_and_the_front() {
    let dir = temp_dir("report");
    let page = dir.join("criteria.html");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_torpl"))
        .args([
            "explore",
            "tests/explore/criteria-three-moves.explore.toml",
            "--no-cache",
            "--report",
        ])
        .arg(&page)
        .output()
        .expect("the torpl binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let html = std::fs::read_to_string(&page).unwrap();
    let s = summary_of(&load("criteria-three-moves.explore.toml"));
    assert_eq!(
        html.matches("class=\"variant").count(),
        8,
        "a dot per variant"
    );
    assert_eq!(
        html.matches("class=\"variant front\"").count(),
        s.pareto.len()
    );
    assert_eq!(html.matches("class=\"best\"").count(), 1);
    let best = s.best.unwrap();
    assert!(
        html.contains(&format!("variant {best}:")),
        "the best variant is named"
    );
    // A row per variant in the table, under its header.
    assert_eq!(html.matches("<tr>").count(), 9);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn with_verify_a_program_not_proved_safe_makes_its_variants_infeasible() {
    let s = summary_of(&load("unguarded-verified.explore.toml"));
    assert_eq!(
        s.feasible, 2,
        "without --verify, both short tooling times run"
    );
    let mut files = Files::new();
    let opts = Options {
        verify: true,
        ..options()
    };
    let exp = Experiment::load(
        &mut files,
        Path::new("tests/explore/unguarded-verified.explore.toml"),
        &opts,
    )
    .unwrap_or_else(|d| panic!("{}", render::human(&files, &d, false)));
    let verified = summary_of(&exp);
    assert_eq!(verified.feasible, 0);
    for r in &verified.rows {
        assert_eq!(
            r.infeasible.as_ref().map(|i| i.code.as_str()),
            Some("E3002")
        );
    }
}

/// The copper losses are in `energy_j`: the shoulder's motor constant k_t
/// swept over 1 and 2 N m/A (R = 0.5 Ω) leaves every plan and its mechanical
/// work as they are (the run without motor constants), and divides the losses
/// R (u / k_t)² by exactly 4. Variants that shared the first one's plans, or
/// an energy that left the losses out, would fail it.
#[test]
fn energy_counts_the_copper_losses_of_the_motor_constants_swept() {
    let dir = temp_dir("copper");
    let cell = std::fs::read_to_string("tests/explore/one-machine.cell.toml").unwrap();
    let shoulder = "max_deg = 110\nstep_deg = 2\ntorque_max = 80\n";
    assert!(cell.contains(shoulder));
    let motors = cell.replace(
        shoulder,
        &format!("{shoulder}k_t = 1.0\nwinding_resistance = 0.5\n"),
    );
    std::fs::write(dir.join("motors.cell.toml"), motors).unwrap();
    let program = std::fs::canonicalize("tests/explore/three_moves.torpl").unwrap();
    let experiment = dir.join("copper.explore.toml");
    std::fs::write(
        &experiment,
        format!(
            "cell = \"motors.cell.toml\"\nprogram = {:?}\ndetails = 10\n\n[[parameter]]\nkey = \"robot.joint[2].k_t\"\nvalues = [1.0, 2.0]\n",
            program.display().to_string()
        ),
    )
    .unwrap();
    let mut files = Files::new();
    let exp = match Experiment::load(&mut files, &experiment, &options()) {
        Ok(e) => e,
        Err(d) => panic!("{}", render::human(&files, &d, false)),
    };
    let s = summary_of(&exp);
    let energy = |v: u64| {
        let r = s.rows.iter().find(|r| r.variant == v).unwrap();
        r.result.as_ref().unwrap().energy_j.unwrap()
    };
    let plain = run(
        &program,
        &std::fs::canonicalize("tests/explore/one-machine.cell.toml").unwrap(),
        10,
    );
    let plain = plain.report.unwrap();
    assert_eq!(
        plain.copper_per_part_j, None,
        "no motor constants, no losses"
    );
    let work = plain.energy_per_part_j.unwrap();
    let (weak, strong) = (energy(0) - work, energy(1) - work);
    assert!(weak > 1.0, "the shoulder's losses: {weak} J per part");
    assert!(
        (weak - 4.0 * strong).abs() < 1e-9 * weak,
        "{weak} J against 4 x {strong} J"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--write-best` of a criteria sweep writes the best level's criteria into
/// the program's MINIMIZE clauses: the written files run to the best
/// variant's cycle time and energy, which differ from the base program's.
#[test]
fn the_best_criteria_written_out_run_to_the_best_variants_energy() {
    let exp = load("criteria-three-moves.explore.toml");
    let s = Summary::of(exp.meta(), Objective::Energy, explore::run(&exp, 0, 1));
    let best = s.rows.iter().find(|r| Some(r.variant) == s.best).unwrap();
    let want = best.result.as_ref().unwrap();
    assert_ne!(
        best.levels[0].to_string(),
        "TTT",
        "energy is saved somewhere"
    );
    let (cell, program, _) =
        explore::variant::best_files(&exp, &best.levels, "best.cell.toml").unwrap();
    let letters: Vec<char> = best.levels[0].to_string().chars().collect();
    let base = std::fs::read_to_string("tests/explore/three_moves.torpl").unwrap();
    let written = with_criteria(&base, &letters)
        .replace("CELL \"one-machine.cell.toml\"", "CELL \"best.cell.toml\"");
    assert_eq!(program.trim_end(), written.trim_end(), "{program}");
    let dir = temp_dir("best-criteria");
    std::fs::write(dir.join("best.cell.toml"), cell).unwrap();
    std::fs::write(dir.join("three_moves.torpl"), program).unwrap();
    let r = execute(&RunArgs {
        stop: Stop::Parts(20),
        ..RunArgs::new(dir.join("three_moves.torpl"))
    });
    assert_eq!(r.outcome, Outcome::Ok, "{:?}", r.diagnostics);
    let report = r.report.unwrap();
    assert_eq!(
        (report.cycle_time, report.energy_per_part_j),
        (want.cycle_time, want.energy_j)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
