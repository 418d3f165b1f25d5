//! The interpreter's speed: events per second of the five-machine line of
//! `benches/line.rs` (fixed move times) served by the nearest-policy TORPL
//! program instead of the generator, and the wall time of `torpl run` on the
//! mill-lathe example for 1,000,000 parts (reading, checking, running and
//! reporting, as the command does).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Instant;
use torpl::cell::Criterion as MoveCriterion;
use torpl::check::LineNames;
use torpl::cli::run::{RunArgs, execute};
use torpl::diag::FileId;
use torpl::interp::{Interpreter, run};
use torpl::line::{LineSpec, Report, Stop};
use torpl::plan::estimate::MoveTable;

/// The generator's policy in TORPL, shared with `tests/it/interp_generator.rs`.
const NEAREST: &str = include_str!("../tests/programs/nearest_from_the_feeder.torpl");

/// The line of `benches/line.rs`.
fn line() -> (LineSpec, MoveTable, LineNames) {
    let tooling = vec![0.0, 40.0, 55.0, 30.0, 60.0, 45.0, 0.0];
    let n = tooling.len();
    let spec = LineSpec::new(tooling, vec![2.0; n], vec![3.0; n]);
    let moves = MoveTable::from_fn(n, |i, j, holding| {
        i.abs_diff(j) as f64 * if holding { 2.0 } else { 1.5 }
    });
    let names = LineNames {
        devices: (0..n).map(|j| format!("M{j}")).collect(),
        positions: Vec::new(),
        parts: vec!["part".to_string()],
    };
    (spec, moves, names)
}

fn interpret(parts: u64) -> Report {
    let (spec, moves, names) = line();
    let parsed = torpl::syntax::parse(FileId(0), NEAREST);
    let interp = Interpreter::new(
        FileId(0),
        &parsed.program,
        &names,
        &spec,
        moves,
        MoveCriterion::Time,
        0,
    )
    .expect("the program compiles");
    run(interp, &spec, Stop::Parts(parts), ())
        .expect("a valid line")
        .report
}

fn torpl_run(parts: u64) -> u64 {
    let r = execute(&RunArgs {
        file: "programs/mill-lathe/line_service.torpl".into(),
        cell: None,
        stop: Stop::Parts(parts),
        criterion: None,
        trace: None,
        report: None,
        window: None,
        no_parts: false,
        cache: None,
        replications: 1,
        seed: None,
        warmup_parts: None,
    });
    r.report.map_or(0, |r| r.details_completed)
}

fn bench(c: &mut Criterion) {
    let parts = 100_000;
    let report = interpret(parts);
    let mut group = c.benchmark_group("interp/five-machines");
    group.sample_size(10);
    group.throughput(Throughput::Elements(report.events));
    group.bench_function("events, 100k parts", |b| {
        b.iter(|| black_box(interpret(parts).events))
    });
    group.finish();

    let mut group = c.benchmark_group("interp/mill-lathe-1M");
    group.sample_size(10);
    group.bench_function("torpl run, 1,000,000 parts", |b| {
        b.iter(|| black_box(torpl_run(1_000_000)))
    });
    group.finish();

    let start = Instant::now();
    let r = interpret(1_000_000);
    let secs = start.elapsed().as_secs_f64();
    println!(
        "interpreter, five machines, 1,000,000 parts: {secs:.3} s, {} events ({:.2} M events/s)",
        r.events,
        r.events as f64 / secs / 1e6
    );
    let start = Instant::now();
    let done = torpl_run(1_000_000);
    println!(
        "torpl run mill-lathe, {done} parts: {:.3} s",
        start.elapsed().as_secs_f64()
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
