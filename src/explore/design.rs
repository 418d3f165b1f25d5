//! The factors of an experiment and how its variants are dealt from them.
//!
//! - **Grid:** every combination of levels, numbered like nested loops in
//!   the file's order (the last factor changes fastest): variant i's levels
//!   are the digits of i in the mixed radix of the factors' level counts.
//! - **Latin hypercube:** `samples` points over the parameters and layouts:
//!   each factor's range is cut into `samples` strata, each stratum is used
//!   by exactly one point (a random permutation per factor, ChaCha8 from the
//!   experiment's seed) at a uniform place inside it; a parameter given as a
//!   `values` list picks the value of its stratum. Each point is crossed
//!   with every program and every criteria level (variant = point × those).
//!
//! Criteria: one T or E per move of the program (in the order of
//! [`super::Experiment::criteria_moves`]); all 2^k combinations when they
//! are at most the bound, else the documented search "one move at a time":
//! all moves at the cell's criterion, each move alone at the other, and all
//! at the other (k + 2 levels).

use super::file::{Design, ParameterSpec, spaced};
use super::keypath::{KeyPath, Target};
use crate::diag::Span;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use toml::Table;

/// One level of one factor: a number (a parameter's value, a layout's
/// offset in m) or a name (a program, a criteria combination).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Level {
    Number(f64),
    Text(String),
}

impl Level {
    pub fn number(&self) -> Option<f64> {
        match self {
            Level::Number(x) => Some(*x),
            Level::Text(_) => None,
        }
    }
}

impl std::fmt::Display for Level {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Level::Number(x) => write!(f, "{x}"),
            Level::Text(s) => f.write_str(s),
        }
    }
}

/// What a factor changes.
#[derive(Clone, Debug)]
pub(crate) enum Apply {
    Key(KeyPath),
    /// A layout box's axis: the target's offset along x, y or z.
    Axis {
        target: Target,
        axis: usize,
    },
    /// A layout line: the target's offset at this distance (m) from `from`
    /// towards `to`.
    Line {
        target: Target,
        from: [f64; 3],
        to: [f64; 3],
    },
    Program,
    Criteria,
}

/// A factor: its name, its levels on the grid, its base level.
#[derive(Clone, Debug)]
pub struct Factor {
    pub name: String,
    pub levels: Vec<Level>,
    /// The level nearest the base cell (a layout: the offset nearest 0; a
    /// program: the first; criteria: the cell's criterion for every move).
    pub base: usize,
    /// A Latin hypercube samples numbers in this range (else it picks among
    /// the levels).
    pub range: Option<(f64, f64)>,
    pub log: bool,
    pub unit: &'static str,
    pub span: Span,
    pub(crate) apply: Apply,
}

/// A factor as the output describes it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FactorMeta {
    pub name: String,
    /// `parameter`, `layout`, `program` or `criteria`.
    pub kind: String,
    pub unit: String,
    pub levels: usize,
    pub base: Level,
}

impl Factor {
    pub(crate) fn parameter(p: &ParameterSpec, path: KeyPath, base_value: f64) -> Factor {
        let levels: Vec<Level> = p.levels.iter().map(|x| Level::Number(*x)).collect();
        Factor {
            name: p.key.clone(),
            base: nearest(&p.levels, base_value),
            levels,
            range: p.range,
            log: p.log,
            unit: unit_of(&p.key),
            span: p.span,
            apply: Apply::Key(path),
        }
    }

    pub(crate) fn axis(
        name: &str,
        target: Target,
        axis: usize,
        (min, max, steps): (f64, f64, usize),
        span: Span,
    ) -> Factor {
        let xs = spaced(min, max, steps, false);
        Factor {
            name: format!("{name}.{}", ["x", "y", "z"][axis]),
            base: nearest(&xs, 0.0),
            levels: xs.into_iter().map(Level::Number).collect(),
            range: Some((min, max)),
            log: false,
            unit: "m",
            span,
            apply: Apply::Axis { target, axis },
        }
    }

    pub(crate) fn line(
        name: &str,
        target: Target,
        (from, to, steps): ([f64; 3], [f64; 3], usize),
        span: Span,
    ) -> Factor {
        let len = (0..3)
            .map(|k| (to[k] - from[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        let ds = spaced(0.0, len, steps, false);
        // The base level: the point of the line nearest no offset at all.
        let norm = |d: f64| {
            let p = at(from, to, len, d);
            p.iter().map(|x| x * x).sum::<f64>()
        };
        let base = (0..ds.len())
            .min_by(|&a, &b| norm(ds[a]).total_cmp(&norm(ds[b])))
            .unwrap_or(0);
        Factor {
            name: format!("{name}.along"),
            base,
            levels: ds.into_iter().map(Level::Number).collect(),
            range: Some((0.0, len)),
            log: false,
            unit: "m",
            span,
            apply: Apply::Line { target, from, to },
        }
    }

    pub(crate) fn programs(labels: Vec<String>) -> Factor {
        Factor {
            name: "program".into(),
            levels: labels.into_iter().map(Level::Text).collect(),
            base: 0,
            range: None,
            log: false,
            unit: "",
            span: Span::new(0, 0),
            apply: Apply::Program,
        }
    }

    /// The criteria factor over `k` moves, at most `max` combinations;
    /// `energy`: the cell's criterion is energy.
    pub(crate) fn criteria(k: usize, max: u64, energy: bool) -> Factor {
        let (base_char, other) = if energy { ('E', 'T') } else { ('T', 'E') };
        let all = |c: char| std::iter::repeat_n(c, k).collect::<String>();
        let full = k < 63 && (1u64 << k) <= max;
        let levels: Vec<String> = if full {
            (0..1u64 << k)
                .map(|bits| {
                    (0..k)
                        .map(|j| if bits >> j & 1 == 1 { other } else { base_char })
                        .collect()
                })
                .collect()
        } else {
            let mut v = vec![all(base_char)];
            v.extend((0..k).map(|j| {
                (0..k)
                    .map(|i| if i == j { other } else { base_char })
                    .collect()
            }));
            v.push(all(other));
            v
        };
        Factor {
            name: "criteria".into(),
            levels: levels.into_iter().map(Level::Text).collect(),
            base: 0,
            range: None,
            log: false,
            unit: "",
            span: Span::new(0, 0),
            apply: Apply::Criteria,
        }
    }

    pub fn kind(&self) -> &'static str {
        match self.apply {
            Apply::Key(_) => "parameter",
            Apply::Axis { .. } | Apply::Line { .. } => "layout",
            Apply::Program => "program",
            Apply::Criteria => "criteria",
        }
    }

    pub fn is_layout(&self) -> bool {
        self.kind() == "layout"
    }

    /// Whether a Latin hypercube samples this factor (else it crosses it).
    pub fn sampled(&self) -> bool {
        matches!(
            self.apply,
            Apply::Key(_) | Apply::Axis { .. } | Apply::Line { .. }
        )
    }

    pub fn meta(&self) -> FactorMeta {
        FactorMeta {
            name: self.name.clone(),
            kind: self.kind().into(),
            unit: self.unit.into(),
            levels: self.levels.len(),
            base: self.levels[self.base].clone(),
        }
    }

    /// Writes `level` into the cell's table; false for a factor that is not
    /// the cell's (a program, criteria).
    pub(crate) fn apply(&self, t: &mut Table, level: &Level) -> bool {
        let Some(x) = level.number() else {
            return false;
        };
        match &self.apply {
            // The path was found in the base cell, whose table this is a copy of.
            Apply::Key(path) => path.set(t, x).is_ok(),
            Apply::Axis { target, axis } => {
                let mut d = [0.0; 3];
                d[*axis] = x;
                target.shift(t, d);
                true
            }
            Apply::Line { target, from, to } => {
                let len = (0..3)
                    .map(|k| (to[k] - from[k]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                target.shift(t, at(*from, *to, len, x));
                true
            }
            Apply::Program | Apply::Criteria => false,
        }
    }
}

/// The offset at distance `d` from `from` towards `to` (a line of length `len`).
fn at(from: [f64; 3], to: [f64; 3], len: f64, d: f64) -> [f64; 3] {
    let t = if len > 0.0 { d / len } else { 0.0 };
    [0, 1, 2].map(|k| from[k] + (to[k] - from[k]) * t)
}

fn nearest(xs: &[f64], x: f64) -> usize {
    (0..xs.len())
        .min_by(|&a, &b| (xs[a] - x).abs().total_cmp(&(xs[b] - x).abs()))
        .unwrap_or(0)
}

/// The unit of a cell key, for the effects' "per unit".
fn unit_of(key: &str) -> &'static str {
    let last = key.rsplit('.').next().unwrap_or(key);
    if last.ends_with("_deg") {
        "deg"
    } else if last.ends_with("_time")
        || last == "mtbf"
        || last == "mttr"
        || last == "mean"
        || last == "sd"
    {
        "s"
    } else if last.starts_with("torque") {
        "N m"
    } else if last == "mass" {
        "kg"
    } else if last == "friction" {
        "N m s/rad"
    } else if last.ends_with("_height") || last.ends_with("_radius") || last == "length" {
        "m"
    } else {
        "unit"
    }
}

/// The number of variants of `factors` under `design` (saturating).
pub fn count(factors: &[Factor], design: Design) -> u128 {
    let product = |fs: &mut dyn Iterator<Item = &Factor>| {
        fs.fold(1u128, |n, f| n.saturating_mul(f.levels.len() as u128))
    };
    match design {
        Design::Grid => product(&mut factors.iter()),
        Design::LatinHypercube { samples } => u128::from(samples)
            .saturating_mul(product(&mut factors.iter().filter(|f| !f.sampled()))),
    }
}

/// "5 levels of device.A.tooling_time × 4 of ...", for E0906.
pub fn count_explained(factors: &[Factor], design: Design) -> String {
    let mut parts: Vec<String> = Vec::new();
    if let Design::LatinHypercube { samples } = design {
        parts.push(format!("{samples} Latin-hypercube samples"));
    }
    for f in factors {
        if matches!(design, Design::LatinHypercube { .. }) && f.sampled() {
            continue;
        }
        parts.push(format!("{} levels of {}", f.levels.len(), f.name));
    }
    if parts.is_empty() {
        "one variant".into()
    } else {
        parts.join(" × ")
    }
}

/// The Latin hypercube's points: for each sample, a level of each sampled factor.
#[derive(Clone, Debug)]
pub struct Hypercube {
    points: Vec<Vec<Level>>,
}

/// The stream number of the hypercube's draws: apart from the replications'
/// streams of the variable times, which the experiment's seed also keys.
const HYPERCUBE_STREAM: u64 = u64::MAX - 1;

impl Hypercube {
    pub fn new(factors: &[Factor], samples: u64, seed: u64) -> Hypercube {
        let n = samples as usize;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(HYPERCUBE_STREAM);
        let mut points = vec![Vec::new(); n];
        for f in factors.iter().filter(|f| f.sampled()) {
            let mut perm: Vec<usize> = (0..n).collect();
            // Fisher-Yates, drawn from the stream (not a crate's shuffle, whose
            // draws could change between versions).
            for i in (1..n).rev() {
                let j = rng.random_range(0..=i);
                perm.swap(i, j);
            }
            for (s, point) in points.iter_mut().enumerate() {
                let u: f64 = rng.random();
                let q = (perm[s] as f64 + u) / n as f64;
                let level = match f.range {
                    Some((a, b)) if f.log => Level::Number(a * (b / a).powf(q)),
                    Some((a, b)) => Level::Number(a + (b - a) * q),
                    None => {
                        let i = ((q * f.levels.len() as f64) as usize).min(f.levels.len() - 1);
                        f.levels[i].clone()
                    }
                };
                point.push(level);
            }
        }
        Hypercube { points }
    }
}

/// The levels of variant `i` (in factor order), and whether it is the base
/// point (every factor at its base level; a Latin hypercube has none).
pub fn levels_of(
    factors: &[Factor],
    design: Design,
    cube: Option<&Hypercube>,
    i: u64,
) -> (Vec<Level>, bool) {
    match (design, cube) {
        (Design::LatinHypercube { .. }, Some(cube)) => {
            let crossed: Vec<&Factor> = factors.iter().filter(|f| !f.sampled()).collect();
            let c: u64 = crossed.iter().map(|f| f.levels.len() as u64).product();
            let (s, mut rest) = (i / c.max(1), i % c.max(1));
            let mut digits = vec![0usize; crossed.len()];
            for (d, f) in digits.iter_mut().zip(&crossed).rev() {
                let n = f.levels.len() as u64;
                *d = (rest % n) as usize;
                rest /= n;
            }
            let point = &cube.points[s as usize];
            let (mut sampled, mut crossed_i) = (point.iter(), digits.iter().zip(&crossed));
            let levels = factors
                .iter()
                .map(|f| {
                    if f.sampled() {
                        sampled.next().cloned().unwrap_or(Level::Number(0.0))
                    } else {
                        crossed_i
                            .next()
                            .map_or(Level::Number(0.0), |(d, f)| f.levels[*d].clone())
                    }
                })
                .collect();
            (levels, false)
        }
        _ => {
            let mut rest = i;
            let mut digits = vec![0usize; factors.len()];
            for (d, f) in digits.iter_mut().zip(factors).rev() {
                let n = f.levels.len() as u64;
                *d = (rest % n) as usize;
                rest /= n;
            }
            let base = digits.iter().zip(factors).all(|(d, f)| *d == f.base);
            let levels = digits
                .iter()
                .zip(factors)
                .map(|(d, f)| f.levels[*d].clone())
                .collect();
            (levels, base)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn numbers(name: &str, xs: &[f64]) -> Factor {
        Factor {
            name: name.into(),
            levels: xs.iter().map(|x| Level::Number(*x)).collect(),
            base: 0,
            range: Some((xs[0], xs[xs.len() - 1])),
            log: false,
            unit: "s",
            span: Span::new(0, 0),
            apply: Apply::Program,
        }
    }

    #[test]
    fn the_grid_is_nested_loops_with_the_last_factor_fastest() {
        let fs = [numbers("a", &[1.0, 2.0]), numbers("b", &[10.0, 20.0, 30.0])];
        assert_eq!(count(&fs, Design::Grid), 6);
        let at = |i| levels_of(&fs, Design::Grid, None, i).0;
        assert_eq!(at(0), [Level::Number(1.0), Level::Number(10.0)]);
        assert_eq!(at(1), [Level::Number(1.0), Level::Number(20.0)]);
        assert_eq!(at(5), [Level::Number(2.0), Level::Number(30.0)]);
    }

    #[test]
    fn a_latin_hypercube_uses_every_stratum_of_every_factor_once() {
        let mut a = numbers("a", &[0.0, 1.0]);
        a.apply = Apply::Axis {
            target: Target::RobotBase,
            axis: 0,
        };
        let mut b = a.clone();
        b.range = Some((100.0, 200.0));
        let fs = [a, b];
        let cube = Hypercube::new(&fs, 10, 7);
        for (k, (lo, hi)) in [(0.0, 1.0), (100.0, 200.0)].into_iter().enumerate() {
            let mut strata: Vec<usize> = cube
                .points
                .iter()
                .map(|p| ((p[k].number().unwrap() - lo) / (hi - lo) * 10.0) as usize)
                .collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..10).collect::<Vec<_>>());
        }
        // The same seed, the same points.
        let again = Hypercube::new(&fs, 10, 7);
        assert_eq!(cube.points, again.points);
    }

    #[test]
    fn criteria_beyond_the_bound_go_one_move_at_a_time() {
        let full = Factor::criteria(3, 256, false);
        assert_eq!(full.levels.len(), 8);
        assert_eq!(full.levels[0], Level::Text("TTT".into()));
        assert_eq!(full.levels[1], Level::Text("ETT".into()));
        let one = Factor::criteria(10, 256, false);
        assert_eq!(one.levels.len(), 12);
        assert_eq!(one.levels[3], Level::Text("TTETTTTTTT".into()));
        assert_eq!(one.levels[11], Level::Text("EEEEEEEEEE".into()));
    }
}
