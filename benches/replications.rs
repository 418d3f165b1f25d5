//! Replications (issue 15): 100 replications of 10,000 parts of the variable
//! mill-lathe line (`programs/mill-lathe/mill-lathe-variable.cell.toml`:
//! distributed tooling, handling and move times, and the miller's
//! breakdowns) through `torpl run --replications`, as the command runs them
//! (rayon over the machine's cores, the plan cache warm), against the same
//! replications of the deterministic cell, whose draws are all constants.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::PathBuf;
use torpl::cli::run::{RunArgs, execute};
use torpl::line::Stop;

fn replications(cell: &str, cache: &std::path::Path, replications: u64, parts: u64) -> u64 {
    let r = execute(&RunArgs {
        file: "programs/mill-lathe/line_service.torpl".into(),
        cell: Some(PathBuf::from(cell)),
        stop: Stop::Parts(parts),
        criterion: None,
        trace: None,
        report: None,
        window: None,
        no_parts: true,
        cache: Some(cache.to_path_buf()),
        replications,
        seed: None,
        warmup_parts: None,
    });
    assert!(
        r.diagnostics.iter().all(|d| !d.is_error()),
        "{:?}",
        r.diagnostics
    );
    r.replicated.map_or(0, |rep| rep.replications as u64)
}

fn bench(c: &mut Criterion) {
    let cache =
        std::env::temp_dir().join(format!("torpl-bench-replications-{}", std::process::id()));
    let variable = "programs/mill-lathe/mill-lathe-variable.cell.toml";
    let deterministic = "programs/mill-lathe/mill-lathe.cell.toml";
    // Fill the plan cache: the replications then plan nothing.
    assert_eq!(replications(variable, &cache, 2, 10), 2);
    assert_eq!(replications(deterministic, &cache, 2, 10), 2);
    let mut group = c.benchmark_group("replications/mill-lathe");
    group.sample_size(10);
    group.bench_function("100 x 10,000 parts, variable cell", |b| {
        b.iter(|| black_box(replications(variable, &cache, 100, 10_000)))
    });
    group.bench_function("100 x 10,000 parts, deterministic cell", |b| {
        b.iter(|| black_box(replications(deterministic, &cache, 100, 10_000)))
    });
    group.finish();
    let _ = std::fs::remove_dir_all(&cache);
}

criterion_group!(benches, bench);
criterion_main!(benches);
