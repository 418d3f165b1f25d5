//! The line model's speed: events per second of the paper's line (devices,
//! generator robot, transducer and acceptor) on five machines with fixed move
//! times, and the time of a 1,000,000-part run.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Instant;
use torpl::line::{LineSpec, MoveMatrix, Stop, simulate_generator};

/// Five machines; tooling 30-60 s, pickups 2 s, places 3 s; moves 1.5 s per
/// device of distance empty, 2 s per device holding.
fn line() -> (LineSpec, MoveMatrix) {
    let tooling = vec![0.0, 40.0, 55.0, 30.0, 60.0, 45.0, 0.0];
    let n = tooling.len();
    let spec = LineSpec::new(tooling, vec![2.0; n], vec![3.0; n]);
    let moves = MoveMatrix::from_fn(n, |i, j, holding| {
        i.abs_diff(j) as f64 * if holding { 2.0 } else { 1.5 }
    })
    .expect("finite move times");
    (spec, moves)
}

fn bench(c: &mut Criterion) {
    let (spec, moves) = line();
    let parts = 100_000;
    let report = simulate_generator(&spec, &moves, Stop::Parts(parts)).expect("valid line");
    let mut group = c.benchmark_group("line/five-machines");
    group.sample_size(10);
    group.throughput(Throughput::Elements(report.events));
    group.bench_function("events, 100k parts", |b| {
        b.iter(|| {
            black_box(simulate_generator(&spec, &moves, Stop::Parts(parts)).map(|r| r.events))
        })
    });
    group.throughput(Throughput::Elements(report.transitions));
    group.bench_function("transitions, 100k parts", |b| {
        b.iter(|| {
            black_box(simulate_generator(&spec, &moves, Stop::Parts(parts)).map(|r| r.transitions))
        })
    });
    group.finish();

    let mut group = c.benchmark_group("line/five-machines-1M");
    group.sample_size(10);
    group.throughput(Throughput::Elements(1_000_000));
    group.bench_function("1,000,000 parts", |b| {
        b.iter(|| {
            black_box(simulate_generator(&spec, &moves, Stop::Parts(1_000_000)).map(|r| r.sim_time))
        })
    });
    group.finish();

    // One timed run with its figures, for the record.
    let start = Instant::now();
    let r = simulate_generator(&spec, &moves, Stop::Parts(1_000_000)).expect("valid line");
    let secs = start.elapsed().as_secs_f64();
    println!(
        "1,000,000 parts: {secs:.3} s wall, {} events ({:.2} M events/s), {} transitions, cycle {:.3} s",
        r.events,
        r.events as f64 / secs / 1e6,
        r.transitions,
        r.cycle_time.unwrap_or(f64::NAN)
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
