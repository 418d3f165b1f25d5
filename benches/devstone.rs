//! The DEVStone benchmark (LI, HI, HO by width and depth, no busy work) on
//! torpl's DEVS kernel and, in the same run, on the `xdevs` crate (a Parallel
//! DEVS simulator), reporting transitions per second. Model construction is
//! left out of the timing for both.
//!
//! Transitions counted: the atomic models' internal and external transitions
//! (equal in number, `devstone::expected_internals` each) plus the seeder's
//! one; the same count for both kernels, as xdevs's own tests check the same
//! formulas.

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use torpl::devs::Simulator;
use torpl::devs::devstone::{self, Kind};

const SIZES: [(Kind, usize, usize); 3] = [
    (Kind::LI, 200, 200),
    (Kind::HI, 100, 100),
    (Kind::HO, 100, 100),
];

fn xdevs_model(kind: Kind, width: usize, depth: usize) -> xdevs::modeling::Coupled {
    match kind {
        Kind::LI => xdevs::devstone::LI::create(width, depth, 0, 0),
        Kind::HI => xdevs::devstone::HI::create(width, depth, 0, 0),
        Kind::HO => xdevs::devstone::HO::create(width, depth, 0, 0),
    }
}

fn bench(c: &mut Criterion) {
    for (kind, width, depth) in SIZES {
        let transitions = 2 * devstone::expected_internals(kind, width, depth) + 1;
        // Check the count on our kernel once before timing it.
        let mut sim = Simulator::new(devstone::build(kind, width, depth, 0));
        sim.run_until(f64::INFINITY, |_| false);
        assert_eq!(
            sim.internal_transitions() + sim.external_transitions(),
            transitions
        );

        let mut group = c.benchmark_group(format!("devstone/{kind:?}/{width}x{depth}"));
        group.throughput(Throughput::Elements(transitions));
        group.sample_size(10);
        group.bench_function("torpl", |b| {
            b.iter_batched(
                || Simulator::new(devstone::build(kind, width, depth, 0)),
                |mut sim| {
                    sim.run_until(f64::INFINITY, |_| false);
                    black_box(sim.internal_transitions())
                },
                BatchSize::LargeInput,
            )
        });
        group.bench_function("xdevs", |b| {
            b.iter_batched(
                || xdevs::simulation::RootCoordinator::new(xdevs_model(kind, width, depth)),
                |mut sim| {
                    sim.simulate(f64::INFINITY);
                    black_box(&sim);
                },
                BatchSize::LargeInput,
            )
        });
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
