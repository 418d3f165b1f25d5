//! Sampling variable durations (issue 15): each distribution of the cell
//! ([`crate::cell::Dist`]) as a ready sampler, the random streams a
//! replication's components draw from, and what varies in a line
//! ([`Variation`]).
//!
//! Streams: ChaCha8, whose output is fixed by its 256-bit key and 64-bit
//! stream number (the rand_chacha crate promises it stays the same across
//! versions). The key holds the run's seed and the component (a device's
//! index, or [`ROBOT_STREAM`]); the stream number is the replication. So
//! every component of every replication has its own stream, fixed by the
//! seed alone: the order in which replications or threads run changes
//! nothing.

use crate::cell::Dist;
use rand::distr::Uniform;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Exp, LogNormal, Normal, Triangular};
use rustc_hash::FxHashMap;
use std::sync::Arc;

/// The seed of the variable times when none is given (`torpl run --seed`,
/// an experiment's `seed`): fixed, so two runs agree (the year of the paper).
pub const DEFAULT_SEED: u64 = 1992;

/// One component's random stream.
pub type Stream = ChaCha8Rng;

/// The component number of the robot's stream (devices use their index).
pub const ROBOT_STREAM: u64 = u64::MAX;

/// The stream of `component` in replication `replication` of a run seeded
/// with `seed`.
pub fn stream(seed: u64, replication: u64, component: u64) -> Stream {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    key[8..16].copy_from_slice(&component.to_le_bytes());
    let mut s = ChaCha8Rng::from_seed(key);
    s.set_stream(replication);
    s
}

/// A distribution ready to sample. Built from a validated [`Dist`]; a
/// parameter that a cell file's validation lets through always builds.
#[derive(Clone, Debug, PartialEq)]
pub enum Sampler {
    /// Normal, drawn again until it falls in [min, max] (the validation keeps
    /// the mean inside and the window at least a tenth of sd wide, so a draw
    /// is kept with probability above 3 %).
    Normal {
        normal: Normal<f64>,
        min: f64,
        max: f64,
    },
    Uniform(Uniform<f64>),
    Triangular(Triangular<f64>),
    Lognormal(LogNormal<f64>),
    Exponential(Exp<f64>),
    /// Each value as likely (with replacement).
    Empirical(Arc<[f64]>),
    /// A distribution of no spread (an sd of 0, min = max).
    Constant(f64),
    /// The sum of one draw of each, drawn in order: a robot operation with
    /// its gripper delays (PICKUP: τ_u + grip_time + confirm_time).
    Sum(Arc<[Sampler]>),
}

/// A distribution whose parameters cannot be sampled.
#[derive(Clone, Debug, PartialEq)]
pub struct BadDist(pub String);

impl std::fmt::Display for BadDist {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "a distribution that cannot be sampled: {}", self.0)
    }
}

impl Sampler {
    /// The sampler of `d`.
    pub fn new(d: &Dist) -> Result<Sampler, BadDist> {
        let bad = |e: &dyn std::fmt::Display| BadDist(format!("{d:?}: {e}"));
        Ok(match d {
            Dist::Normal { mean, sd, min, max } => {
                let max = max.unwrap_or(f64::INFINITY);
                if !(min <= mean && mean <= &max) {
                    return Err(BadDist(format!("{d:?}: the mean lies outside its bounds")));
                }
                if *sd == 0.0 {
                    Sampler::Constant(*mean)
                } else {
                    Sampler::Normal {
                        normal: Normal::new(*mean, *sd).map_err(|e| bad(&e))?,
                        min: *min,
                        max,
                    }
                }
            }
            Dist::Uniform { min, max } if min == max => Sampler::Constant(*min),
            Dist::Uniform { min, max } => {
                Sampler::Uniform(Uniform::new_inclusive(*min, *max).map_err(|e| bad(&e))?)
            }
            Dist::Triangular { min, mode, max } if min == max => {
                let _ = mode;
                Sampler::Constant(*min)
            }
            Dist::Triangular { min, mode, max } => {
                Sampler::Triangular(Triangular::new(*min, *max, *mode).map_err(|e| bad(&e))?)
            }
            Dist::Lognormal { mean, sd } if *sd == 0.0 => Sampler::Constant(*mean),
            Dist::Lognormal { mean, sd } => {
                Sampler::Lognormal(LogNormal::from_mean_cv(*mean, sd / mean).map_err(|e| bad(&e))?)
            }
            Dist::Exponential { mean } => {
                Sampler::Exponential(Exp::new(1.0 / mean).map_err(|e| bad(&e))?)
            }
            Dist::Empirical { values } if values.is_empty() => {
                return Err(BadDist("an empirical distribution without values".into()));
            }
            Dist::Empirical { values } => Sampler::Empirical(values.as_slice().into()),
        })
    }

    /// One draw, seconds: finite and 0 or more.
    #[inline]
    pub fn sample(&self, rng: &mut Stream) -> f64 {
        let x = match self {
            Sampler::Normal { normal, min, max } => loop {
                let x = normal.sample(rng);
                if *min <= x && x <= *max {
                    break x;
                }
            },
            Sampler::Uniform(u) => u.sample(rng),
            Sampler::Triangular(t) => t.sample(rng),
            Sampler::Lognormal(l) => l.sample(rng),
            Sampler::Exponential(e) => e.sample(rng),
            Sampler::Empirical(values) => values[rng.random_range(0..values.len())],
            Sampler::Constant(c) => *c,
            Sampler::Sum(parts) => {
                let mut parts = parts.iter();
                let first = parts.next().map_or(0.0, |p| p.sample(rng));
                parts.fold(first, |sum, p| sum + p.sample(rng))
            }
        };
        // Rounding in a sampler's formula must not make a time negative.
        x.max(0.0)
    }

    /// True when a draw may be 0 s (the robot must then see the device's
    /// completion at the same instant).
    pub fn may_be_zero(&self) -> bool {
        match self {
            Sampler::Normal { min, .. } => *min == 0.0,
            Sampler::Uniform(_) | Sampler::Triangular(_) => true,
            Sampler::Lognormal(_) => false,
            Sampler::Exponential(_) => true,
            Sampler::Empirical(values) => values.contains(&0.0),
            Sampler::Constant(c) => *c == 0.0,
            Sampler::Sum(parts) => parts.iter().all(Sampler::may_be_zero),
        }
    }

    /// The sampler of a sum of durations, each a fixed number of seconds or
    /// a distribution, in order; `None` when none varies (the sum is then
    /// fixed). Fixed terms of 0 s are left out, so that one varying term
    /// alone draws exactly as it would on its own.
    pub fn sum(terms: &[(f64, Option<&Dist>)]) -> Result<Option<Sampler>, BadDist> {
        if terms.iter().all(|(_, d)| d.is_none()) {
            return Ok(None);
        }
        let mut parts = Vec::new();
        for (seconds, dist) in terms {
            match dist {
                Some(d) => parts.push(Sampler::new(d)?),
                None if *seconds != 0.0 => parts.push(Sampler::Constant(*seconds)),
                None => {}
            }
        }
        Ok(Some(if parts.len() == 1 {
            parts.remove(0)
        } else {
            Sampler::Sum(parts.into())
        }))
    }
}

/// A machine's breakdowns: its WORKING time to failure, and its repair time.
#[derive(Clone, Debug, PartialEq)]
pub struct Breakdowns {
    pub to_failure: Sampler,
    pub repair: Sampler,
}

/// What varies in a line, and the seed and replication its streams come
/// from. Per device 0..=F: `None` where the time is fixed.
#[derive(Clone, Debug, PartialEq)]
pub struct Variation {
    pub seed: u64,
    pub replication: u64,
    pub tooling: Vec<Option<Sampler>>,
    pub pickup: Vec<Option<Sampler>>,
    pub place: Vec<Option<Sampler>>,
    /// Per device: its start latency and its signal latency, when they vary.
    pub start_latency: Vec<Option<Sampler>>,
    pub signal_latency: Vec<Option<Sampler>>,
    /// Per device: its breakdowns, if it has any.
    pub failures: Vec<Option<Breakdowns>>,
    /// Move times by (from, to, holding) over the robot's positions.
    pub moves: FxHashMap<(usize, usize, bool), Sampler>,
}

impl Variation {
    /// The same variation with the streams of `replication` under `seed`.
    pub fn streams(&self, seed: u64, replication: u64) -> Variation {
        Variation {
            seed,
            replication,
            ..self.clone()
        }
    }

    /// Component `component`'s stream.
    pub fn stream(&self, component: u64) -> Stream {
        stream(self.seed, self.replication, component)
    }

    /// True when the robot's own times vary (pickup, place or moves).
    pub fn robot_varies(&self) -> bool {
        self.pickup.iter().chain(&self.place).any(Option::is_some) || !self.moves.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DRAWS: usize = 1_000_000;

    /// Mean and variance of 10^6 draws of `d`, and the least and greatest.
    fn moments(d: &Dist) -> (f64, f64, f64, f64) {
        let s = Sampler::new(d).expect("a valid distribution");
        let mut rng = stream(7, 0, 0);
        let (mut sum, mut sq, mut lo, mut hi) = (0.0, 0.0, f64::INFINITY, f64::NEG_INFINITY);
        for _ in 0..DRAWS {
            let x = s.sample(&mut rng);
            sum += x;
            sq += x * x;
            lo = lo.min(x);
            hi = hi.max(x);
        }
        let n = DRAWS as f64;
        let mean = sum / n;
        (mean, sq / n - mean * mean, lo, hi)
    }

    /// Within `tol` relative.
    fn near(x: f64, want: f64, tol: f64) -> bool {
        (x - want).abs() <= tol * want.abs().max(1e-9)
    }

    #[test]
    fn normal_has_its_mean_and_variance() {
        let (m, v, lo, _) = moments(&Dist::Normal {
            mean: 620.0,
            sd: 12.0,
            min: 0.0,
            max: None,
        });
        assert!(near(m, 620.0, 1e-3), "mean {m}");
        assert!(near(v, 144.0, 1e-2), "variance {v}");
        assert!(lo >= 0.0);
    }

    #[test]
    fn normal_truncation_holds() {
        // Cut at mean ± sd: the truncated mean stays (symmetric), the variance
        // shrinks to sd² (1 - 2 φ(1) / (2 Φ(1) - 1)) = 0.2911 sd².
        let (m, v, lo, hi) = moments(&Dist::Normal {
            mean: 10.0,
            sd: 2.0,
            min: 8.0,
            max: Some(12.0),
        });
        assert!(lo >= 8.0 && hi <= 12.0, "[{lo}, {hi}]");
        assert!(near(m, 10.0, 1e-3), "mean {m}");
        assert!(near(v, 0.2911 * 4.0, 1e-2), "variance {v}");
        // Truncated at 0 only: mean 1, sd 1 keeps x >= 0, and the mean rises
        // to 1 + φ(1)/Φ(1) = 1.2876.
        let (m, _, lo, _) = moments(&Dist::Normal {
            mean: 1.0,
            sd: 1.0,
            min: 0.0,
            max: None,
        });
        assert!(lo >= 0.0);
        assert!(near(m, 1.2876, 2e-3), "mean {m}");
    }

    #[test]
    fn uniform_triangular_lognormal_exponential_have_their_moments() {
        let (m, v, lo, hi) = moments(&Dist::Uniform { min: 2.0, max: 5.0 });
        assert!(near(m, 3.5, 1e-3) && near(v, 9.0 / 12.0, 1e-2), "{m} {v}");
        assert!(lo >= 2.0 && hi <= 5.0);
        let (m, v, lo, hi) = moments(&Dist::Triangular {
            min: 1.0,
            mode: 2.0,
            max: 6.0,
        });
        // (a² + b² + c² − ab − ac − bc) / 18
        let var = (1.0 + 4.0 + 36.0 - 2.0 - 6.0 - 12.0) / 18.0;
        assert!(near(m, 3.0, 1e-3) && near(v, var, 1e-2), "{m} {v}");
        assert!(lo >= 1.0 && hi <= 6.0);
        let (m, v, lo, _) = moments(&Dist::Lognormal {
            mean: 30.0,
            sd: 6.0,
        });
        assert!(near(m, 30.0, 1e-3) && near(v, 36.0, 2e-2), "{m} {v}");
        assert!(lo > 0.0);
        let (m, v, lo, _) = moments(&Dist::Exponential { mean: 300.0 });
        assert!(near(m, 300.0, 5e-3) && near(v, 90_000.0, 2e-2), "{m} {v}");
        assert!(lo >= 0.0);
    }

    #[test]
    fn empirical_returns_only_listed_values_each_as_often() {
        let values = [598.0, 604.0, 611.0, 604.0];
        let s = Sampler::new(&Dist::Empirical {
            values: values.to_vec(),
        })
        .expect("a valid distribution");
        let mut rng = stream(7, 0, 0);
        let mut counts = [0usize; 3];
        for _ in 0..DRAWS {
            let x = s.sample(&mut rng);
            let i = [598.0, 604.0, 611.0]
                .iter()
                .position(|v| *v == x)
                .unwrap_or_else(|| panic!("{x} is not a listed value"));
            counts[i] += 1;
        }
        // 604 is listed twice: drawn half the time.
        let share = |c: usize| c as f64 / DRAWS as f64;
        assert!(near(share(counts[0]), 0.25, 1e-2), "{counts:?}");
        assert!(near(share(counts[1]), 0.5, 1e-2), "{counts:?}");
        assert!(near(share(counts[2]), 0.25, 1e-2), "{counts:?}");
    }

    #[test]
    fn streams_are_fixed_by_seed_replication_and_component() {
        let draw = |seed, rep, comp| {
            let mut r = stream(seed, rep, comp);
            (0..4).map(|_| r.random::<u64>()).collect::<Vec<_>>()
        };
        assert_eq!(draw(1, 2, 3), draw(1, 2, 3));
        assert_ne!(draw(1, 2, 3), draw(2, 2, 3));
        assert_ne!(draw(1, 2, 3), draw(1, 3, 3));
        assert_ne!(draw(1, 2, 3), draw(1, 2, 4));
    }

    #[test]
    fn no_spread_is_a_constant() {
        let s = Sampler::new(&Dist::Normal {
            mean: 5.0,
            sd: 0.0,
            min: 0.0,
            max: None,
        });
        assert_eq!(s, Ok(Sampler::Constant(5.0)));
        assert_eq!(
            Sampler::new(&Dist::Empirical { values: vec![] }).map(|_| ()),
            Err(BadDist("an empirical distribution without values".into()))
        );
    }
}
