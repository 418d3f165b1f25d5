//! The DEVStone benchmark models LI, HI and HO (Glinsky and Wainer 2005;
//! Wainer et al. 2011), built as flattened coupled models for this kernel.
//!
//! A DEVStone model of width w and depth d is a chain of d coupled models:
//! each of the outer d − 1 levels holds w − 1 atomic models and the next
//! level; the innermost level holds one atomic model. A seeder sends one event
//! into the outermost input at time 0; every coupled input goes to all of its
//! level's atomics and to the nested level, so every atomic receives it once.
//! - LI: the atomics of a level are not connected to each other.
//! - HI: atomic i of a level also sends its output to atomic i + 1.
//! - HO: as HI, and every atomic's output also goes to its coupled model's
//!   second output port, which the enclosing level leaves unconnected.
//!
//! An atomic model is passive; an external transition counts the event, does
//! `work` units of busy work and schedules an internal transition after 0 s,
//! whose output is the number of events it has received. Everything happens at
//! time 0, so the benchmark measures the kernel's cost per transition.
//!
//! Flattening: the couplings through coupled ports are resolved to atomic-to-
//! atomic influences, so in a flat classic-DEVS kernel HO has the same
//! influence graph as HI (its extra output ports lead nowhere). SELECT orders
//! the atomics of a level from the last to the first, so that an atomic makes
//! its internal transition before its predecessor's output reaches it again;
//! the transition counts then equal the formulas the Parallel-DEVS
//! literature gives, e.g. (w − 1)·w/2·(d − 1) + 1 internal transitions for HI.

use super::{Atomic, Coupled, CoupledBuilder, Translate};
use std::hint::black_box;

/// The DEVStone variants.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    LI,
    HI,
    HO,
}

/// A DEVStone component: the seeder or a benchmark atomic model.
#[derive(Clone, Copy, Debug)]
pub enum DevStone {
    /// Emits one event at time 0, then is passive.
    Seeder,
    /// The benchmark atomic model with `work` units of busy work per external
    /// transition.
    Atomic { work: u32 },
}

/// The state of a DEVStone component: σ (time to the next internal
/// transition) and counters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DevStoneState {
    pub sigma: f64,
    pub internals: u64,
    pub externals: u64,
    pub events: u64,
}

/// Dhrystone-like integer busy work: `units` rounds of arithmetic and a
/// branch that the optimiser cannot remove.
#[inline]
fn busy(units: u32) {
    let mut a: u32 = black_box(7);
    for i in 0..units {
        a = a.wrapping_mul(31).wrapping_add(i);
        if a & 1 == 0 {
            a ^= 0x5bd1_e995;
        }
    }
    black_box(a);
}

impl Atomic for DevStone {
    type X = u64;
    type Y = u64;
    type S = DevStoneState;

    fn initial_state(&self) -> DevStoneState {
        let sigma = match self {
            DevStone::Seeder => 0.0,
            DevStone::Atomic { .. } => f64::INFINITY,
        };
        DevStoneState {
            sigma,
            internals: 0,
            externals: 0,
            events: 0,
        }
    }

    #[inline]
    fn delta_int(&self, s: &mut DevStoneState) {
        s.internals += 1;
        s.sigma = f64::INFINITY;
    }

    #[inline]
    fn delta_ext(&self, s: &mut DevStoneState, _elapsed: f64, _x: &u64) {
        if let DevStone::Atomic { work } = *self {
            s.externals += 1;
            s.events += 1;
            s.sigma = 0.0;
            busy(work);
        }
    }

    #[inline]
    fn lambda(&self, s: &DevStoneState) -> Option<u64> {
        Some(s.events)
    }

    #[inline]
    fn ta(&self, s: &DevStoneState) -> f64 {
        s.sigma
    }
}

/// The DEVStone couplings pass the value on unchanged.
#[derive(Clone, Copy, Debug)]
pub struct Identity;

impl Translate<DevStone> for Identity {
    #[inline]
    fn translate(&self, _from: usize, _to: usize, y: &u64) -> Option<u64> {
        Some(*y)
    }
}

/// Builds the flattened DEVStone model `kind` of the given width and depth
/// (both at least 1; 0 is taken as 1). Component 0 is the seeder.
pub fn build(kind: Kind, width: usize, depth: usize, work: u32) -> Coupled<DevStone, Identity> {
    let (width, depth) = (width.max(1), depth.max(1));
    let mut b = CoupledBuilder::new();
    let seeder = b.add("seeder", DevStone::Seeder);
    let mut order = vec![seeder];
    for level in (2..=depth).rev() {
        let first = b.add(
            format!("coupled_{level}/atomic_1"),
            DevStone::Atomic { work },
        );
        for i in 2..width {
            b.add(
                format!("coupled_{level}/atomic_{i}"),
                DevStone::Atomic { work },
            );
        }
        let atomics: Vec<usize> = (first..first + width - 1).collect();
        for &a in &atomics {
            b.influence(seeder, a);
        }
        if kind != Kind::LI {
            for pair in atomics.windows(2) {
                b.influence(pair[0], pair[1]);
            }
        }
        order.extend(atomics.iter().rev());
    }
    let inner = b.add("coupled_1/inner_atomic", DevStone::Atomic { work });
    b.influence(seeder, inner);
    order.push(inner);
    b.select_order(order);
    match b.build(Identity) {
        Ok(model) => model,
        // The indices above are all in range, none influences itself and
        // `order` lists every component once.
        Err(e) => unreachable!("DEVStone structure is valid by construction: {e}"),
    }
}

/// The number of atomic models (the seeder not counted): (w − 1)(d − 1) + 1.
pub fn atomics(width: usize, depth: usize) -> u64 {
    let (w, d) = (width.max(1) as u64, depth.max(1) as u64);
    (w - 1) * (d - 1) + 1
}

/// The number of internal transitions of the atomic models (the seeder's one
/// not counted); it equals the number of external transitions and of events
/// received. LI: (w − 1)(d − 1) + 1; HI and HO: (w − 1)·w/2·(d − 1) + 1.
pub fn expected_internals(kind: Kind, width: usize, depth: usize) -> u64 {
    let (w, d) = (width.max(1) as u64, depth.max(1) as u64);
    match kind {
        Kind::LI => (w - 1) * (d - 1) + 1,
        Kind::HI | Kind::HO => (w - 1) * w / 2 * (d - 1) + 1,
    }
}
