//! An experiment's result from its rows: the table ranked by the objective,
//! the best variant, the Pareto front of cycle time against energy per part,
//! and each factor's effect at the base point; printed for people, as JSON
//! and CSV, and as the JSON lines of a shard, which `torpl explore merge`
//! joins back into the same result.
//!
//! The result depends on the rows and [`Meta`] alone, so a merge of shards
//! gives the unsharded run's JSON byte for byte.

use super::design::{FactorMeta, Level};
use super::file::Design;
use super::variant::Row;
use crate::report::trace::csv;
use serde::{Deserialize, Serialize};
use std::fmt::Write;

/// What the rows are of: everything about the experiment the result needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Meta {
    pub experiment: String,
    pub fingerprint: String,
    pub design: Design,
    pub details: u64,
    pub variants: u64,
    pub factors: Vec<FactorMeta>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub criteria_moves: Vec<String>,
    pub cost: Cost,
}

/// The cost's weights: `cost = cycle_time × cycle time (s) + energy ×
/// energy per part (J)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cost {
    pub cycle_time: f64,
    pub energy: f64,
}

/// What the table is ranked by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Objective {
    /// The least cycle time.
    #[default]
    CycleTime,
    /// The least energy per part.
    Energy,
    /// The most parts per hour.
    Throughput,
    /// The least weighted cost ([`Cost`]).
    Cost,
}

impl Objective {
    fn words(self) -> &'static str {
        match self {
            Objective::CycleTime => "cycle time",
            Objective::Energy => "energy per part",
            Objective::Throughput => "throughput",
            Objective::Cost => "cost",
        }
    }
}

/// One factor's effect.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Effect {
    pub factor: String,
    pub unit: String,
    /// d(cycle time)/d(factor), s per unit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cycle_time_per_unit: Option<f64>,
    /// d(energy per part)/d(factor), J per unit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub energy_j_per_unit: Option<f64>,
    /// The cycle time's change over the factor's range (slope × range), to
    /// compare factors of different units.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cycle_time_over_range: Option<f64>,
    /// `central difference`, `forward difference`, `backward difference`,
    /// `least squares`, or `by level`.
    pub method: String,
    /// A program or criteria factor: each level's cycle time (at the base
    /// point of the others; in a Latin hypercube, the mean over its rows).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub levels: Vec<(Level, Option<f64>)>,
}

/// The experiment's result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    #[serde(flatten)]
    pub meta: Meta,
    pub objective: Objective,
    pub feasible: u64,
    /// The best variant's number.
    pub best: Option<u64>,
    /// The Pareto front's variants, by cycle time.
    pub pareto: Vec<u64>,
    pub effects: Vec<Effect>,
    /// Every row, ranked: feasible ones by the objective (ties by energy per
    /// part, or for the energy objective by cycle time, then by variant
    /// number), then those without a steady state, then the infeasible ones.
    pub rows: Vec<Row>,
}

fn cost_of(meta: &Meta, r: &Row) -> Option<f64> {
    let m = r.result.as_ref()?;
    Some(meta.cost.cycle_time * m.cycle_time? + meta.cost.energy * m.energy_j.unwrap_or(0.0))
}

/// The row's value under the objective, smaller is better.
fn score(meta: &Meta, objective: Objective, r: &Row) -> Option<f64> {
    let m = r.result.as_ref()?;
    match objective {
        Objective::CycleTime => m.cycle_time,
        Objective::Energy => m.energy_j,
        Objective::Throughput => m.throughput_per_hour.map(|t| -t),
        Objective::Cost => cost_of(meta, r),
    }
}

impl Summary {
    /// The result of `rows` (any order) of the experiment `meta`.
    pub fn of(meta: Meta, objective: Objective, mut rows: Vec<Row>) -> Summary {
        rows.sort_by(|a, b| {
            let (sa, sb) = (score(&meta, objective, a), score(&meta, objective, b));
            let class = |r: &Row, s: Option<f64>| match (&r.result, s) {
                (Some(_), Some(_)) => 0,
                (Some(_), None) => 1,
                _ => 2,
            };
            // Ties by the other figure (energy per part; for the energy
            // objective, cycle time), then by variant number.
            let other = |r: &Row| {
                let m = r.result.as_ref()?;
                match objective {
                    Objective::Energy => m.cycle_time,
                    _ => m.energy_j,
                }
            };
            let (oa, ob) = (
                other(a).unwrap_or(f64::INFINITY),
                other(b).unwrap_or(f64::INFINITY),
            );
            class(a, sa)
                .cmp(&class(b, sb))
                .then(sa.unwrap_or(0.0).total_cmp(&sb.unwrap_or(0.0)))
                .then(oa.total_cmp(&ob))
                .then(a.variant.cmp(&b.variant))
        });
        let feasible = rows.iter().filter(|r| r.result.is_some()).count() as u64;
        let best = rows
            .first()
            .filter(|r| score(&meta, objective, r).is_some())
            .map(|r| r.variant);
        let pareto = pareto(&rows);
        let effects = effects(&meta, &rows);
        Summary {
            meta,
            objective,
            feasible,
            best,
            pareto,
            effects,
            rows,
        }
    }

    pub fn json(&self) -> String {
        // Plain data (numbers, strings, lists) always serialises.
        serde_json::to_string(self).unwrap_or_default() + "\n"
    }

    /// Every row, ranked, one per line.
    pub fn csv(&self) -> String {
        let mut out = String::from("rank,variant");
        for f in &self.meta.factors {
            out.push(',');
            out.push_str(&csv(&f.name));
        }
        out.push_str(
            ",cycle_time_s,throughput_per_hour,energy_j,cost,bottleneck,infeasible,message\n",
        );
        let num = |x: Option<f64>| x.map(|x| x.to_string()).unwrap_or_default();
        for (rank, r) in self.rows.iter().enumerate() {
            let _ = write!(out, "{},{}", rank + 1, r.variant);
            for l in &r.levels {
                let _ = write!(out, ",{}", csv(&l.to_string()));
            }
            let m = r.result.as_ref();
            let _ = writeln!(
                out,
                ",{},{},{},{},{},{},{}",
                num(m.and_then(|m| m.cycle_time)),
                num(m.and_then(|m| m.throughput_per_hour)),
                num(m.and_then(|m| m.energy_j)),
                num(cost_of(&self.meta, r)),
                csv(m.and_then(|m| m.bottleneck.as_deref()).unwrap_or("")),
                r.infeasible.as_ref().map_or("", |i| i.code.as_str()),
                csv(r.infeasible.as_ref().map_or("", |i| i.message.as_str())),
            );
        }
        out
    }

    /// For people: the table's first `top` rows, the best, the front, the effects.
    pub fn human(&self, top: usize) -> String {
        let mut out = String::new();
        let meta = &self.meta;
        let _ = writeln!(
            out,
            "experiment {}: {} variants ({} feasible), {} parts each, ranked by {}",
            meta.experiment,
            meta.variants,
            self.feasible,
            meta.details,
            self.objective.words()
        );
        // Factors with one level are the same in every row: left out of the table.
        let shown: Vec<usize> = (0..meta.factors.len())
            .filter(|&j| meta.factors[j].levels > 1 || meta.design != Design::Grid)
            .collect();
        let mut head = vec!["rank".to_string(), "variant".to_string()];
        head.extend(shown.iter().map(|&j| meta.factors[j].name.clone()));
        head.extend(["cycle s", "parts/h", "energy J", "bottleneck"].map(String::from));
        let mut table = vec![head];
        for (rank, r) in self.rows.iter().take(top).enumerate() {
            let mut line = vec![(rank + 1).to_string(), r.variant.to_string()];
            line.extend(shown.iter().map(|&j| level(&r.levels[j])));
            match (&r.result, &r.infeasible) {
                (Some(m), _) => {
                    line.push(m.cycle_time.map_or("-".into(), |t| format!("{t:.1}")));
                    line.push(
                        m.throughput_per_hour
                            .map_or("-".into(), |t| format!("{t:.2}")),
                    );
                    line.push(m.energy_j.map_or("-".into(), |e| format!("{e:.1}")));
                    line.push(m.bottleneck.clone().unwrap_or_default());
                }
                (None, Some(i)) => {
                    line.extend(["-", "-", "-"].map(String::from));
                    line.push(format!("infeasible: {} {}", i.code, i.message));
                }
                (None, None) => line.push("-".into()),
            }
            table.push(line);
        }
        if !meta.criteria_moves.is_empty() {
            let _ = writeln!(
                out,
                "criteria: one letter per move, T time or E energy: {}",
                meta.criteria_moves
                    .iter()
                    .enumerate()
                    .map(|(i, m)| format!("{} {m}", i + 1))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        out.push('\n');
        out.push_str(&columns(&table));
        if self.rows.len() > top {
            let _ = writeln!(
                out,
                "({} more rows: `--top N` shows more, `--format csv` every one)",
                self.rows.len() - top
            );
        }
        out.push('\n');
        let describe = |r: &Row| {
            meta.factors
                .iter()
                .zip(&r.levels)
                .filter(|(f, _)| f.levels > 1 || meta.design != Design::Grid)
                .map(|(f, l)| format!("{} = {}", f.name, level(l)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        match self
            .best
            .and_then(|b| self.rows.iter().find(|r| r.variant == b))
        {
            Some(r) => {
                let m = r.result.as_ref();
                let _ = writeln!(out, "best: variant {}: {}", r.variant, describe(r));
                let _ = writeln!(
                    out,
                    "  cycle time {}, {} parts/h, {} per part; bottleneck {}",
                    m.and_then(|m| m.cycle_time)
                        .map_or("-".into(), |t| format!("{t:.1} s")),
                    m.and_then(|m| m.throughput_per_hour)
                        .map_or("-".into(), |t| format!("{t:.2}")),
                    m.and_then(|m| m.energy_j)
                        .map_or("-".into(), |e| format!("{e:.1} J")),
                    m.and_then(|m| m.bottleneck.clone())
                        .unwrap_or_else(|| "-".into())
                );
            }
            None => {
                let _ = writeln!(out, "best: none (no variant ran to a steady state)");
            }
        }
        if !self.pareto.is_empty() {
            let _ = writeln!(
                out,
                "\nPareto front, cycle time against energy per part ({} of {} feasible):",
                self.pareto.len(),
                self.feasible
            );
            let mut t = vec![vec![
                "variant".to_string(),
                "cycle s".into(),
                "energy J".into(),
            ]];
            for v in &self.pareto {
                if let Some(m) = self
                    .rows
                    .iter()
                    .find(|r| r.variant == *v)
                    .and_then(|r| r.result.as_ref())
                {
                    t.push(vec![
                        v.to_string(),
                        m.cycle_time.map_or("-".into(), |x| format!("{x:.1}")),
                        m.energy_j.map_or("-".into(), |x| format!("{x:.1}")),
                    ]);
                }
            }
            out.push_str(&columns(&t));
        }
        if !self.effects.is_empty() {
            let base = self.rows.iter().find(|r| r.base);
            let _ = match base {
                Some(b) => writeln!(
                    out,
                    "\neffects on the cycle time at the base point (variant {}):",
                    b.variant
                ),
                None => writeln!(
                    out,
                    "\neffects on the cycle time over the rows (least squares):"
                ),
            };
            let mut t = Vec::new();
            for e in &self.effects {
                if let Some(s) = e.cycle_time_per_unit {
                    t.push(vec![
                        e.factor.clone(),
                        format!("{} s per {}", signed(s), e.unit),
                        e.cycle_time_over_range
                            .map_or(String::new(), |r| format!("{} s over its range", signed(r))),
                        format!("({})", e.method),
                    ]);
                } else if !e.levels.is_empty() {
                    let mut by: Vec<&(Level, Option<f64>)> = e.levels.iter().collect();
                    by.sort_by(|a, b| {
                        a.1.unwrap_or(f64::INFINITY)
                            .total_cmp(&b.1.unwrap_or(f64::INFINITY))
                    });
                    let one = |(l, t): &(Level, Option<f64>)| {
                        format!(
                            "{} {}",
                            level(l),
                            t.map_or("-".into(), |t| format!("{t:.1} s"))
                        )
                    };
                    let text = if by.len() <= 4 {
                        by.iter().map(|x| one(x)).collect::<Vec<_>>().join(", ")
                    } else {
                        format!(
                            "best {}, worst {} ({} levels)",
                            one(by[0]),
                            one(by[by.len() - 1]),
                            by.len()
                        )
                    };
                    t.push(vec![
                        e.factor.clone(),
                        text,
                        String::new(),
                        format!("({})", e.method),
                    ]);
                } else {
                    t.push(vec![
                        e.factor.clone(),
                        "-".into(),
                        String::new(),
                        format!("({})", e.method),
                    ]);
                }
            }
            out.push_str(&columns(&t));
        }
        out
    }
}

/// `x` with its sign and 3 significant digits (at most 4 decimals).
fn signed(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let digits = (2 - x.abs().log10().floor() as i32).clamp(0, 4) as usize;
    format!("{x:+.digits$}")
}

fn level(l: &Level) -> String {
    match l {
        Level::Number(x) => {
            let s = format!("{x:.4}");
            let s = s.trim_end_matches('0').trim_end_matches('.');
            if s == "-0" { "0".into() } else { s.to_string() }
        }
        Level::Text(s) => s.clone(),
    }
}

/// Left-aligned text columns, right-aligned numbers, two spaces apart.
fn columns(rows: &[Vec<String>]) -> String {
    let n = rows.iter().map(Vec::len).max().unwrap_or(0);
    let width: Vec<usize> = (0..n)
        .map(|j| {
            rows.iter()
                .filter_map(|r| r.get(j))
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let numeric = |s: &str| s.parse::<f64>().is_ok() || s == "-";
    let mut out = String::new();
    for r in rows {
        let mut line = String::new();
        for (j, cell) in r.iter().enumerate() {
            if j > 0 {
                line.push_str("  ");
            }
            let pad = width[j] - cell.chars().count();
            let last = j + 1 == r.len();
            if numeric(cell) {
                line.push_str(&" ".repeat(pad));
                line.push_str(cell);
            } else {
                line.push_str(cell);
                if !last {
                    line.push_str(&" ".repeat(pad));
                }
            }
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// The non-dominated feasible rows over (cycle time, energy per part), both
/// minimised, by cycle time then energy then variant: a row is on the front
/// when no other row is at most as long and as costly and better in one.
pub fn pareto(rows: &[Row]) -> Vec<u64> {
    let mut points: Vec<(f64, f64, u64)> = rows
        .iter()
        .filter_map(|r| {
            let m = r.result.as_ref()?;
            Some((m.cycle_time?, m.energy_j?, r.variant))
        })
        .collect();
    points.sort_by(|a, b| {
        a.0.total_cmp(&b.0)
            .then(a.1.total_cmp(&b.1))
            .then(a.2.cmp(&b.2))
    });
    let mut front: Vec<(f64, f64, u64)> = Vec::new();
    for p in points {
        match front.last() {
            // The same point twice: neither dominates the other.
            Some(last) if p.0 == last.0 && p.1 == last.1 => front.push(p),
            Some(last) if p.1 >= last.1 => {}
            _ => front.push(p),
        }
    }
    front.into_iter().map(|p| p.2).collect()
}

fn effects(meta: &Meta, rows: &[Row]) -> Vec<Effect> {
    let base = rows.iter().find(|r| r.base);
    let grid = meta.design == Design::Grid;
    let mut out = Vec::new();
    for (j, f) in meta.factors.iter().enumerate() {
        if f.levels < 2 && grid {
            continue;
        }
        let numeric = matches!(f.kind.as_str(), "parameter" | "layout");
        // The rows that differ from the base point in factor j alone (grid), or all.
        let along: Vec<&Row> = rows
            .iter()
            .filter(|r| r.result.is_some())
            .filter(|r| match (grid, base) {
                (true, Some(b)) => r
                    .levels
                    .iter()
                    .zip(&b.levels)
                    .enumerate()
                    .all(|(k, (x, y))| k == j || x == y),
                (true, None) => false,
                (false, _) => true,
            })
            .collect();
        let value = |r: &Row, energy: bool| {
            let m = r.result.as_ref()?;
            if energy { m.energy_j } else { m.cycle_time }
        };
        if numeric {
            let slope = |energy: bool| -> (Option<f64>, &'static str) {
                let mut pts: Vec<(f64, f64)> = along
                    .iter()
                    .filter_map(|r| Some((r.levels[j].number()?, value(r, energy)?)))
                    .collect();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                if grid {
                    let Some(b) = base.and_then(|b| b.levels[j].number()) else {
                        return (None, "central difference");
                    };
                    let i = pts.iter().position(|p| p.0 == b);
                    let Some(i) = i else {
                        return (None, "central difference");
                    };
                    let (lo, hi) = (i.checked_sub(1).map(|k| pts[k]), pts.get(i + 1).copied());
                    match (lo, hi) {
                        (Some(l), Some(h)) => {
                            (Some((h.1 - l.1) / (h.0 - l.0)), "central difference")
                        }
                        (None, Some(h)) => (
                            Some((h.1 - pts[i].1) / (h.0 - pts[i].0)),
                            "forward difference",
                        ),
                        (Some(l), None) => (
                            Some((pts[i].1 - l.1) / (pts[i].0 - l.0)),
                            "backward difference",
                        ),
                        (None, None) => (None, "central difference"),
                    }
                } else {
                    (least_squares(&pts), "least squares")
                }
            };
            let (ct, method) = slope(false);
            let (e, _) = slope(true);
            let xs: Vec<f64> = rows.iter().filter_map(|r| r.levels[j].number()).collect();
            let range = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - xs.iter().copied().fold(f64::INFINITY, f64::min);
            out.push(Effect {
                factor: f.name.clone(),
                unit: f.unit.clone(),
                cycle_time_per_unit: ct,
                energy_j_per_unit: e,
                cycle_time_over_range: ct.filter(|_| range.is_finite()).map(|s| s * range),
                method: method.into(),
                levels: Vec::new(),
            });
        } else {
            let mut levels: Vec<(Level, Option<f64>)> = Vec::new();
            let mut sums: Vec<(f64, u64)> = Vec::new();
            for r in &along {
                let l = &r.levels[j];
                let k = match levels.iter().position(|(x, _)| x == l) {
                    Some(k) => k,
                    None => {
                        levels.push((l.clone(), None));
                        sums.push((0.0, 0));
                        levels.len() - 1
                    }
                };
                if let Some(t) = value(r, false) {
                    sums[k].0 += t;
                    sums[k].1 += 1;
                }
            }
            for ((_, t), (s, n)) in levels.iter_mut().zip(&sums) {
                *t = (*n > 0).then(|| s / *n as f64);
            }
            out.push(Effect {
                factor: f.name.clone(),
                unit: f.unit.clone(),
                cycle_time_per_unit: None,
                energy_j_per_unit: None,
                cycle_time_over_range: None,
                method: "by level".into(),
                levels,
            });
        }
    }
    out
}

/// The least-squares slope of y on x; `None` without two distinct x.
fn least_squares(pts: &[(f64, f64)]) -> Option<f64> {
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return None;
    }
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// One line of a shard's output: one variant, with everything needed to
/// merge it ([`merge`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShardLine {
    pub shard: u64,
    pub shards: u64,
    pub meta: Meta,
    pub row: Row,
}

/// Why shards do not merge.
#[derive(Clone, Debug, PartialEq)]
pub enum MergeError {
    /// Line `line` of file `file` is not a shard line (E0909).
    NotAShardLine {
        file: usize,
        line: usize,
        why: String,
    },
    /// Two files are of different experiments or shard counts (E0909).
    Mismatch {
        file: usize,
        line: usize,
        why: String,
    },
    /// Shard `shard` of `shards` is missing: these variants (E0908).
    Missing {
        shard: u64,
        shards: u64,
        variants: Vec<u64>,
    },
    /// Variant `variant` (of shard `shard`) appears twice (E0908).
    Duplicate {
        shard: u64,
        shards: u64,
        variant: u64,
    },
    /// No lines at all.
    Empty,
}

/// Joins the shard files' texts into one experiment's rows.
pub fn merge(texts: &[String]) -> Result<(Meta, Vec<Row>), MergeError> {
    let mut first: Option<(Meta, u64)> = None;
    let mut rows: Vec<Option<Row>> = Vec::new();
    for (file, text) in texts.iter().enumerate() {
        for (n, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let l: ShardLine =
                serde_json::from_str(line).map_err(|e| MergeError::NotAShardLine {
                    file,
                    line: n + 1,
                    why: e.to_string(),
                })?;
            match &first {
                None => {
                    if l.shards == 0 || l.shard >= l.shards {
                        return Err(MergeError::NotAShardLine {
                            file,
                            line: n + 1,
                            why: format!("shard {} of {}", l.shard, l.shards),
                        });
                    }
                    rows = vec![None; usize::try_from(l.meta.variants).unwrap_or(0)];
                    first = Some((l.meta.clone(), l.shards));
                }
                Some((meta, shards)) => {
                    if l.meta != *meta {
                        return Err(MergeError::Mismatch {
                            file,
                            line: n + 1,
                            why: if l.meta.fingerprint != meta.fingerprint {
                                format!(
                                    "its experiment's fingerprint is {}, the first file's {}",
                                    short(&l.meta.fingerprint),
                                    short(&meta.fingerprint)
                                )
                            } else {
                                "its experiment's factors differ from the first file's".into()
                            },
                        });
                    }
                    if l.shards != *shards {
                        return Err(MergeError::Mismatch {
                            file,
                            line: n + 1,
                            why: format!(
                                "it is of {} shards, the first file of {shards}",
                                l.shards
                            ),
                        });
                    }
                }
            }
            let shards = first.as_ref().map_or(1, |f| f.1);
            let v = l.row.variant;
            let slot = usize::try_from(v).ok().and_then(|v| rows.get_mut(v));
            match slot {
                None => {
                    return Err(MergeError::NotAShardLine {
                        file,
                        line: n + 1,
                        why: format!("variant {v} is past the experiment's variants"),
                    });
                }
                Some(Some(_)) => {
                    return Err(MergeError::Duplicate {
                        shard: v % shards,
                        shards,
                        variant: v,
                    });
                }
                Some(s) => *s = Some(l.row),
            }
        }
    }
    let Some((meta, shards)) = first else {
        return Err(MergeError::Empty);
    };
    let missing: Vec<u64> = rows
        .iter()
        .enumerate()
        .filter(|(_, r)| r.is_none())
        .map(|(i, _)| i as u64)
        .collect();
    if let Some(&v) = missing.first() {
        let shard = v % shards;
        return Err(MergeError::Missing {
            shard,
            shards,
            variants: missing
                .iter()
                .copied()
                .filter(|m| m % shards == shard)
                .take(5)
                .collect(),
        });
    }
    Ok((meta, rows.into_iter().flatten().collect()))
}

fn short(h: &str) -> &str {
    &h[..h.len().min(12)]
}

/// The variants of shard `k` of `n`: dealt round-robin (variant i to shard
/// i mod n), so that every shard gets slow and fast variants alike.
pub fn shard_variants(variants: u64, k: u64, n: u64) -> impl Iterator<Item = u64> {
    (k..variants).step_by(n.max(1) as usize)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::explore::variant::Measured;

    fn row(v: u64, ct: f64, e: f64) -> Row {
        Row {
            variant: v,
            levels: vec![Level::Number(v as f64)],
            base: v == 0,
            result: Some(Measured {
                cycle_time: Some(ct),
                throughput_per_hour: Some(3600.0 / ct),
                energy_j: Some(e),
                details_completed: 10,
                moves: 40,
                bottleneck: None,
                utilisation: Vec::new(),
            }),
            infeasible: None,
        }
    }

    #[test]
    fn the_front_is_the_non_dominated_set() {
        let rows = [
            row(0, 10.0, 5.0),
            row(1, 11.0, 4.0),
            row(2, 11.0, 6.0), // dominated by 1
            row(3, 12.0, 4.0), // dominated by 1
            row(4, 9.0, 9.0),
            row(5, 10.0, 5.0), // equal to 0: both stay
        ];
        assert_eq!(pareto(&rows), [4, 0, 5, 1]);
        // Brute force over every pair.
        let dominated = |a: &Row| {
            let m = a.result.as_ref().unwrap();
            rows.iter().any(|b| {
                let n = b.result.as_ref().unwrap();
                n.cycle_time <= m.cycle_time
                    && n.energy_j <= m.energy_j
                    && (n.cycle_time < m.cycle_time || n.energy_j < m.energy_j)
            })
        };
        let mut brute: Vec<u64> = rows
            .iter()
            .filter(|r| !dominated(r))
            .map(|r| r.variant)
            .collect();
        let mut front = pareto(&rows);
        brute.sort_unstable();
        front.sort_unstable();
        assert_eq!(front, brute);
    }

    #[test]
    fn shards_deal_every_variant_once() {
        for n in 1..6 {
            let mut all: Vec<u64> = (0..n).flat_map(|k| shard_variants(17, k, n)).collect();
            all.sort_unstable();
            assert_eq!(all, (0..17).collect::<Vec<_>>());
        }
    }
}
