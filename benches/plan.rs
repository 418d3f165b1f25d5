//! The path planner's speed (issue 19's targets), cold: every iteration
//! builds a new planner, so nothing is reused from one iteration to the next
//! (no plan cache, no target scan, no start configuration).
//!
//! - `mill-lathe 24 device pairs`: the 12 ordered pairs of the mill-lathe
//!   cell's 4 devices, empty and holding, each from the configuration
//!   `torpl plan --from P` starts in ([`Planner::start_at`]: where the EMPTY
//!   move from parking to P ends), the search of those start configurations
//!   included, with the planner's weighted search. Target: under 0.5 s
//!   together on one thread, no move over 100 ms.
//! - `mill-lathe 24 device pairs A* baseline`: the same with A* (weight 1),
//!   whose paths are the shortest: the planner before the weight.
//! - `wall 1deg`: the wall scene of the planning tests (`tests/it/plan.rs`)
//!   at 1-degree steps, A -> E empty and holding around the wall, from
//!   A's start configuration. Target: under 0.2 s.
//! - `mill-lathe example chain`: the moves of the example's cycle, each from
//!   where the previous one ended (eq. 49), as `torpl run` makes them.
//!
//! - `run ... cold` and `run ... warm cache`: `torpl run` of the mill-lathe
//!   example's `line_service` (100 parts) without the plan cache, and with a
//!   cache that a first run filled; `synth ...` likewise for
//!   `torpl synth --policy optimal`.
//!
//! Each set's per-move figures (plan time, nodes expanded, collision checks,
//! path length) are printed once before criterion times it.

use criterion::{Criterion, criterion_group, criterion_main};
use std::time::Instant;
use torpl::cell::{self, Cell};
use torpl::diag::{FileId, Files};
use torpl::plan::kinematics::Grid;
use torpl::plan::planned::Planner;

mod common;
use common::{CELL, MOVES, plan_scenes};

fn load(name: &str, text: &str) -> (Cell, FileId) {
    let mut files = Files::new();
    let file = files.add(name, text);
    match cell::parse(file, text) {
        Ok(c) => (c, file),
        Err(d) => panic!("{name} is valid: {d:?}"),
    }
}

/// One move of a set: from, to, holding, and whether it starts where the
/// previous move of the set ended (else at [`Planner::start_at`]).
type Move = (String, String, bool, bool);

fn device_pairs(cell: &Cell) -> Vec<Move> {
    let names: Vec<String> = cell.devices.iter().map(|d| d.name.clone()).collect();
    let mut moves = Vec::new();
    for holding in [false, true] {
        for a in &names {
            for b in names.iter().filter(|b| *b != a) {
                moves.push((a.clone(), b.clone(), holding, false));
            }
        }
    }
    moves
}

/// Plans every move of `moves` with a new planner of search weight `weight`
/// (1: A*); returns the total wall time in ms, and prints each move's
/// figures if `print`.
fn plan_set(cell: &Cell, file: FileId, moves: &[Move], weight: f64, print: bool) -> f64 {
    let started = Instant::now();
    let mut planner = Planner::new(cell, file);
    planner.weight = weight;
    let idx = |n: &str| {
        cell.position_names()
            .position(|p| p == n)
            .unwrap_or_else(|| panic!("no position {n}"))
    };
    let mut here: Option<(usize, Grid)> = None;
    let mut times = Vec::new();
    let (mut lengths, mut worst) = (0.0, 1.0f64);
    for (from, to, holding, chained) in moves {
        let (f, t) = (idx(from), idx(to));
        let c_init = match here {
            Some((p, c)) if *chained && p == f => c,
            _ => match planner.start_at(f) {
                Ok(c) => c,
                Err(d) => panic!("{from}: {}", d.message),
            },
        };
        let at = Instant::now();
        let m = match planner.plan(f, t, *holding, &c_init) {
            Ok(m) => m,
            Err(d) => panic!("{from} -> {to}: {}", d.message),
        };
        let ms = at.elapsed().as_secs_f64() * 1e3;
        times.push(ms);
        lengths += m.path.effector_length;
        let certified = if m.path.lower_bound > 0.0 {
            m.path.effector_length / m.path.lower_bound
        } else {
            1.0
        };
        worst = worst.max(certified);
        if print {
            println!(
                "  {:>8} -> {:<8} {:<7}  {:8.1} ms  {:8} nodes  {:8} checks  {:.6} m  (at most {:.4} x the shortest)",
                from,
                to,
                if *holding { "holding" } else { "empty" },
                ms,
                m.path.nodes_expanded,
                m.path.collision_checks,
                m.path.effector_length,
                certified
            );
        }
        here = Some((t, m.path.c_final()));
    }
    let total = started.elapsed().as_secs_f64() * 1e3;
    if print {
        let searches: f64 = times.iter().sum();
        times.sort_by(f64::total_cmp);
        println!(
            "  {} moves: {:.1} ms in all (the planner built, the start configurations searched), {:.1} ms in the moves' searches; median {:.1} ms, max {:.1} ms; path lengths sum to {:.6} m; certified within {:.4} x the shortest",
            times.len(),
            total,
            searches,
            times[times.len() / 2],
            times[times.len() - 1],
            lengths,
            worst
        );
    }
    total
}

fn bench(c: &mut Criterion) {
    let text = std::fs::read_to_string(CELL).unwrap_or_default();
    let (mill, mf) = load(CELL, &text);
    let pairs = device_pairs(&mill);
    let wall_text = plan_scenes::cell_text(1.0, "parking", plan_scenes::WALL);
    let (wall, wf) = load("wall", &wall_text);
    let around: Vec<Move> = [false, true]
        .into_iter()
        .map(|h| ("A".to_string(), "E".to_string(), h, false))
        .collect();
    let chain: Vec<Move> = MOVES
        .iter()
        .map(|&(f, t, h)| (f.to_string(), t.to_string(), h, true))
        .collect();
    let w = torpl::plan::path::PLANNER_WEIGHT;
    println!("mill-lathe, 24 device pairs:");
    plan_set(&mill, mf, &pairs, w, true);
    println!("the same with A* (weight 1), the baseline:");
    plan_set(&mill, mf, &pairs, 1.0, true);
    println!("wall scene at 1 deg, A -> E around the wall:");
    plan_set(&wall, wf, &around, w, true);
    println!("mill-lathe, the example's chain of moves:");
    plan_set(&mill, mf, &chain, w, true);
    let mut g = c.benchmark_group("plan");
    // Each iteration takes seconds: ten of them, not ten growing batches.
    g.sample_size(10)
        .sampling_mode(criterion::SamplingMode::Flat);
    g.bench_function("mill-lathe 24 device pairs", |b| {
        b.iter(|| plan_set(&mill, mf, &pairs, w, false))
    });
    g.bench_function("mill-lathe 24 device pairs A* baseline", |b| {
        b.iter(|| plan_set(&mill, mf, &pairs, 1.0, false))
    });
    g.bench_function("wall 1deg", |b| {
        b.iter(|| plan_set(&wall, wf, &around, w, false))
    });
    g.bench_function("mill-lathe example chain", |b| {
        b.iter(|| plan_set(&mill, mf, &chain, w, false))
    });
    g.finish();

    let cache = std::env::temp_dir().join(format!("torpl-bench-cache-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&cache);
    let run = |cache: Option<&std::path::Path>| {
        let r = torpl::cli::run::execute(&torpl::cli::run::RunArgs {
            file: "programs/mill-lathe/line_service.torpl".into(),
            cell: None,
            stop: torpl::line::Stop::Parts(100),
            criterion: None,
            trace: None,
            report: None,
            window: None,
            no_parts: false,
            cache: cache.map(std::path::Path::to_path_buf),
            replications: 1,
            seed: None,
            warmup_parts: None,
        });
        assert!(r.diagnostics.is_empty(), "the example runs");
        r.plans_made
    };
    let synth = |cache: Option<&std::path::Path>| {
        let args = torpl::cli::synth::SynthArgs {
            cell: CELL.into(),
            policy: torpl::synth::Policy::Optimal,
            output: None,
            cache: cache.map(std::path::Path::to_path_buf),
        };
        let handle = torpl::driver::cache::open(args.cache.as_deref());
        torpl::cli::synth::execute(&args, &mut Files::new(), handle)
            .expect("the example synthesises")
            .cycle_time
    };
    run(Some(&cache));
    assert_eq!(run(Some(&cache)), 0, "a warm cache plans nothing");
    synth(Some(&cache));
    let mut g = c.benchmark_group("cache");
    g.sample_size(10)
        .sampling_mode(criterion::SamplingMode::Flat);
    g.bench_function("run line_service cold", |b| b.iter(|| run(None)));
    g.bench_function("run line_service warm cache", |b| {
        b.iter(|| run(Some(&cache)))
    });
    g.bench_function("synth optimal cold", |b| b.iter(|| synth(None)));
    g.bench_function("synth optimal warm cache", |b| {
        b.iter(|| synth(Some(&cache)))
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&cache);
}

criterion_group!(benches, bench);
criterion_main!(benches);
