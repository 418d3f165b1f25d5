//! `torpl synth --policy optimal` wall time on lines of 4, 6 and 8 machines
//! (4! = 24, 6! = 720 and 8! = 40,320 cycles, each evaluated exactly; the scan
//! and nearest programs run for the header's comparison). Target: 8 machines
//! under 2 s.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use torpl::cell::ring::ring_cell_text;
use torpl::diag::FileId;
use torpl::plan::estimate::CellMoveTimes;
use torpl::synth::{Policy, synthesise};

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("synth/optimal");
    group.sample_size(10);
    for n in [4usize, 6, 8] {
        // Tooling times that make no machine dominant, so that many cycles
        // are close.
        let tooling: Vec<f64> = (0..n).map(|i| 20.0 + ((i * 37) % 11) as f64).collect();
        let cell = torpl::cell::parse(FileId(0), &ring_cell_text("ring", &tooling, &[2]))
            .expect("a valid cell");
        let moves = CellMoveTimes::new(&cell);
        group.bench_function(format!("{n} machines"), |b| {
            b.iter(|| {
                let s = synthesise(
                    FileId(1),
                    &cell,
                    "ring.cell.toml",
                    &moves,
                    cell.motion.criterion,
                    Policy::Optimal,
                )
                .expect("a ring line synthesises");
                black_box(s.cycle_time)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
