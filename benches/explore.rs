//! Experiments (issue 14): 1,000 variants of the mill-lathe line that differ
//! only in the miller's tooling time (`benches/explore/tooling-1000`), loaded
//! and run from nothing (no plan cache: every move planned once, then shared
//! by all 1,000) and with the plan cache on disk warm (as `torpl explore`
//! runs by default, a second time), and 100 layouts of the lathe
//! (`benches/explore/lathe-100`), each of which plans its own moves; the
//! bench prints the plans made.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;
use torpl::diag::Files;
use torpl::explore::{self, Experiment, Options};

fn explore_all(path: &str, cache: Option<&Path>) -> (usize, u64) {
    let mut files = Files::new();
    let opts = Options {
        max_variants: explore::DEFAULT_MAX_VARIANTS,
        verify: false,
        cache: cache.map(Path::to_path_buf),
    };
    let exp = match Experiment::load(&mut files, Path::new(path), &opts) {
        Ok(e) => e,
        Err(d) => panic!("{path}: {d:?}"),
    };
    let rows = explore::run(&exp, 0, 1);
    (rows.len(), exp.plans_made().0)
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("explore/mill-lathe");
    group.sample_size(10);
    let tooling = "benches/explore/tooling-1000.explore.toml";
    let (n, plans) = explore_all(tooling, None);
    println!("1,000 tooling times: {n} variants, {plans} plans made");
    group.bench_function("1,000 tooling times, shared plans, cold", |b| {
        b.iter(|| black_box(explore_all(tooling, None)))
    });
    let cache = std::env::temp_dir().join(format!("torpl-bench-explore-{}", std::process::id()));
    let (_, plans) = explore_all(tooling, Some(&cache));
    let (_, again) = explore_all(tooling, Some(&cache));
    println!("1,000 tooling times, plan cache warm: {again} plans made (first run {plans})");
    group.bench_function("1,000 tooling times, plan cache warm", |b| {
        b.iter(|| black_box(explore_all(tooling, Some(&cache))))
    });
    let _ = std::fs::remove_dir_all(&cache);
    let layouts = "benches/explore/lathe-100.explore.toml";
    let (n, plans) = explore_all(layouts, None);
    println!("100 lathe layouts: {n} variants, {plans} plans made");
    group.bench_function("100 lathe layouts, each planned", |b| {
        b.iter(|| black_box(explore_all(layouts, None)))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
