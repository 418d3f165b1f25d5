//! Verification speed: the paper's loop program (TORPL.md section 2) proved
//! safe on lines of 2, 5, 8, 10 and 12 machines, with states explored per second.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Instant;
use torpl::cell::ring::ring_cell_text;
use torpl::diag::FileId;
use torpl::verify::{Budget, verify};

/// The paper's loop program (its `CELL` line is not read: the bench gives the cell).
const PAPER: &str = include_str!("../tests/programs/paper_loop_on_a_ring.torpl");

fn bench(c: &mut Criterion) {
    let parsed = torpl::syntax::parse(FileId(0), PAPER);
    let mut group = c.benchmark_group("verify/paper-loop");
    group.sample_size(10);
    for n in [2usize, 5, 8, 10, 12] {
        let tooling: Vec<f64> = (0..n).map(|i| 30.0 + 7.0 * i as f64).collect();
        let cell = torpl::cell::parse(FileId(1), &ring_cell_text("ring", &tooling, &[]))
            .expect("a valid cell");
        let start = Instant::now();
        let v = verify(FileId(0), PAPER, &parsed.program, &cell, Budget::default());
        let secs = start.elapsed().as_secs_f64();
        assert!(
            v.complete && v.diagnostics.is_empty(),
            "{:?}",
            v.diagnostics
        );
        println!(
            "{n} machines: {} states, {} transitions in {secs:.3} s ({:.2} M states/s)",
            v.states,
            v.transitions,
            v.states as f64 / secs / 1e6
        );
        group.throughput(Throughput::Elements(v.states as u64));
        group.bench_function(format!("{n} machines"), |b| {
            b.iter(|| {
                black_box(
                    verify(FileId(0), PAPER, &parsed.program, &cell, Budget::default()).states,
                )
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
