//! The plan cache on disk (`src/plan/cache.rs`), through the commands:
//! a second `torpl run`, `plan` or `synth` on an unchanged cell plans
//! nothing and prints the same bytes as a run without the cache; a change of
//! the cell's geometry misses it, a change of its timings does not; a
//! corrupt cache file gives W0020 and a fresh plan. Every test has a cache
//! directory of its own.

use std::path::{Path, PathBuf};
use torpl::cli::plan::{PlanArgs, execute as plan};
use torpl::cli::run::{RunArgs, RunResult, execute as run, json};
use torpl::cli::synth::{SynthArgs, execute as synth};
use torpl::diag::{Code, Files};
use torpl::line::Stop;
use torpl::synth::Policy;

const CELL: &str = "programs/mill-lathe/mill-lathe.cell.toml";
const PROGRAM: &str = "programs/mill-lathe/line_service.torpl";

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("torpl-plan-cache-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a writable temporary directory");
    dir
}

fn run_with(cell: &Path, cache: Option<&Path>) -> RunResult {
    run(&RunArgs {
        file: PROGRAM.into(),
        cell: Some(cell.to_path_buf()),
        stop: Stop::Parts(20),
        criterion: None,
        trace: None,
        report: None,
        window: None,
        no_parts: false,
        cache: cache.map(Path::to_path_buf),
        replications: 1,
        seed: None,
        warmup_parts: None,
    })
}

fn codes(r: &RunResult) -> Vec<Code> {
    r.diagnostics.iter().map(|d| d.code).collect()
}

#[test]
fn a_second_run_plans_nothing_and_prints_the_same_bytes() {
    let dir = scratch("second-run");
    let cache = dir.join("cache");
    let fresh = run_with(Path::new(CELL), None);
    assert!(fresh.plans_made > 0);
    let first = run_with(Path::new(CELL), Some(&cache));
    assert_eq!(
        first.plans_made, fresh.plans_made,
        "an empty cache answers nothing"
    );
    let second = run_with(Path::new(CELL), Some(&cache));
    assert_eq!(second.plans_made, 0, "the second run planned");
    assert!(codes(&second).is_empty(), "{:?}", codes(&second));
    let bytes = json(&fresh);
    assert_eq!(json(&first), bytes);
    assert_eq!(json(&second), bytes);
    // The human report too.
    let human = |r: &RunResult| r.report.as_ref().map(|x| x.human());
    assert_eq!(human(&second), human(&fresh));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `torpl plan`'s JSON with the wall times taken out.
fn plan_json(from: &str, to: &str, holding: bool, cache: Option<&Path>) -> serde_json::Value {
    let r = plan(&PlanArgs {
        cell: Path::new(CELL),
        from,
        to,
        holding,
        from_config: None,
        to_config: None,
        criterion: None,
        cache: cache.map(Path::to_path_buf),
        timings: false,
        report: None,
    });
    assert!(r.diagnostics.is_empty(), "{:?}", r.diagnostics);
    let (mut v, _) = r.output.expect("a plan");
    v["path"]["plan_ms"] = serde_json::Value::Null;
    v["trajectory"]["plan_ms"] = serde_json::Value::Null;
    v
}

#[test]
fn torpl_plan_and_synth_answer_from_the_cache_what_they_plan() {
    let dir = scratch("plan-synth");
    let cache = dir.join("cache");
    for (from, to, holding) in [("A", "B", true), ("O", "A", false)] {
        let fresh = plan_json(from, to, holding, None);
        let stored = plan_json(from, to, holding, Some(&cache));
        let cached = plan_json(from, to, holding, Some(&cache));
        // serde_json prints every float so that it reads back bit for bit.
        assert_eq!(fresh.to_string(), stored.to_string());
        assert_eq!(fresh.to_string(), cached.to_string());
    }
    let args = |cache: Option<&Path>| SynthArgs {
        cell: CELL.into(),
        policy: Policy::Optimal,
        output: None,
        cache: cache.map(Path::to_path_buf),
    };
    let text = |cache: Option<&Path>| {
        let args = args(cache);
        let handle = torpl::driver::cache::open(args.cache.as_deref());
        let s = synth(&args, &mut Files::new(), handle.clone()).expect("a program");
        (s.text, handle.map(|h| h.hits()))
    };
    let (fresh, _) = text(None);
    let (first, _) = text(Some(&cache));
    let (second, hits) = text(Some(&cache));
    assert_eq!(first, fresh);
    assert_eq!(second, fresh);
    assert!(hits.is_some_and(|h| h > 0));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_changed_geometry_misses_the_cache_and_changed_timings_do_not() {
    let dir = scratch("changed");
    let cache = dir.join("cache");
    let text = std::fs::read_to_string(CELL).expect("the example cell");
    let cell = dir.join("mill-lathe.cell.toml");
    std::fs::write(&cell, &text).expect("a writable directory");
    assert!(run_with(&cell, Some(&cache)).plans_made > 0);
    assert_eq!(run_with(&cell, Some(&cache)).plans_made, 0);
    // The miller's tooling time: no plan depends on it.
    let slower = text.replace("tooling_time = 620.0", "tooling_time = 640.0");
    assert_ne!(slower, text);
    std::fs::write(&cell, &slower).expect("a writable directory");
    assert_eq!(run_with(&cell, Some(&cache)).plans_made, 0);
    // The pillar 1 cm farther out: every plan depends on the scene.
    let moved = slower.replace("at = [1.063, 0.285, 1.0]", "at = [1.073, 0.285, 1.0]");
    assert_ne!(moved, slower);
    std::fs::write(&cell, &moved).expect("a writable directory");
    let r = run_with(&cell, Some(&cache));
    assert!(r.plans_made > 0, "a moved pillar hit the cache");
    assert_eq!(json(&r), json(&run_with(&cell, None)));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_corrupt_cache_file_is_w0020_and_a_fresh_plan() {
    let dir = scratch("corrupt");
    let cache = dir.join("cache");
    let fresh = run_with(Path::new(CELL), Some(&cache));
    let files: Vec<PathBuf> = std::fs::read_dir(cache.join("plans"))
        .expect("the cache's entries")
        .map(|e| e.expect("an entry").path())
        .collect();
    assert!(files.len() > 3);
    // One truncated, one holding another entry, one not JSON at all.
    let whole = std::fs::read(&files[1]).expect("a cache file");
    std::fs::write(&files[0], &whole[..whole.len() / 2]).expect("writable");
    std::fs::write(&files[2], &whole).expect("writable");
    std::fs::write(&files[3], "not a plan").expect("writable");
    let r = run_with(Path::new(CELL), Some(&cache));
    let warned = codes(&r).iter().filter(|c| **c == Code::W0020).count();
    assert_eq!(warned, 3, "{:?}", r.diagnostics);
    assert!(r.plans_made >= 3);
    // The report is the fresh one; the warnings are its only difference.
    let mut clean = r;
    clean.diagnostics.clear();
    assert_eq!(json(&clean), json(&fresh));
    // The files were written again.
    let again = run_with(Path::new(CELL), Some(&cache));
    assert!(codes(&again).is_empty(), "{:?}", codes(&again));
    assert_eq!(again.plans_made, 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_whose_every_move_is_overridden_searches_nothing() {
    let dir = scratch("overridden");
    let mut text = std::fs::read_to_string(CELL).expect("the example cell");
    let names = ["I", "A", "B", "O", "parking"];
    for from in names {
        for to in names.iter().filter(|t| **t != from) {
            for holding in [false, true] {
                text.push_str(&format!(
                    "\n[[motion.override]]\nfrom = \"{from}\"\nto = \"{to}\"\nholding = {holding}\ntime = 1.5\n"
                ));
            }
        }
    }
    let cell = dir.join("overridden.cell.toml");
    std::fs::write(&cell, &text).expect("a writable directory");
    let r = run_with(&cell, None);
    assert!(r.diagnostics.is_empty(), "{:?}", r.diagnostics);
    assert!(r.report.is_some_and(|x| x.details_completed == 20));
    assert_eq!(r.plans_made, 0, "a search for an overridden run");
    let _ = std::fs::remove_dir_all(&dir);
}
