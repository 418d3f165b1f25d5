//! The cost of `torpl run --report`: the wall time of `torpl run` on the
//! mill-lathe example for 100,000 parts without and with the report page
//! (issue 13's target: at most 1.5 times the run without it). The moves come
//! from a plan cache filled before the timing, so that both measure the run
//! and the report, not the planner.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use torpl::cli::run::{RunArgs, execute};
use torpl::line::Stop;

const PARTS: u64 = 100_000;

fn run(parts: u64, report: Option<PathBuf>, cache: &Path) -> u64 {
    let r = execute(&RunArgs {
        file: "programs/mill-lathe/line_service.torpl".into(),
        cell: None,
        stop: Stop::Parts(parts),
        criterion: None,
        trace: None,
        report,
        window: None,
        no_parts: false,
        cache: Some(cache.to_path_buf()),
        replications: 1,
        seed: None,
        warmup_parts: None,
    });
    r.report.map_or(0, |r| r.details_completed)
}

fn bench(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("torpl-bench-report-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a writable temporary directory");
    let cache = dir.join("cache");
    let page = dir.join("report.html");
    // Fills the plan cache with every move and trajectory the run makes.
    assert_eq!(run(2, Some(page.clone()), &cache), 2);
    let mut group = c.benchmark_group("report/mill-lathe 100k parts");
    group.sample_size(10);
    group.bench_function("torpl run", |b| {
        b.iter(|| black_box(run(PARTS, None, &cache)))
    });
    group.bench_function("torpl run --report", |b| {
        b.iter(|| black_box(run(PARTS, Some(page.clone()), &cache)))
    });
    group.finish();
    let size = std::fs::metadata(&page).map_or(0, |m| m.len());
    println!("report page of {PARTS} parts: {size} bytes");
    std::fs::remove_dir_all(&dir).ok();
}

criterion_group!(benches, bench);
criterion_main!(benches);
