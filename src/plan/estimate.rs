//! Move times without planning: the cell's override table, and for the other
//! pairs an estimate from the effector's straight-line distance with the
//! cell's largest effector speed and acceleration (a trapezoidal profile,
//! [`trapezoid_time`]); and a plain table ([`MoveTable`]) for callers that
//! give every time themselves.

use super::{MoveQuery, MoveSource, MoveTime, MoveTimeSource};
use crate::cell::Cell;
use crate::diag::Diagnostic;
use rustc_hash::FxHashMap;
use std::collections::HashMap;

/// The shortest time to travel `distance` (m) from rest to rest with speed at
/// most `max_speed` (m/s) and acceleration at most `max_acceleration` (m/s²):
/// accelerate, cruise, decelerate. When the distance is too short to reach
/// the top speed (d < v²/a) the profile is a triangle, t = 2 √(d/a); otherwise
/// t = d/v + v/a.
pub fn trapezoid_time(distance: f64, max_speed: f64, max_acceleration: f64) -> f64 {
    if distance <= 0.0 {
        return 0.0;
    }
    let (v, a) = (max_speed, max_acceleration);
    if distance < v * v / a {
        2.0 * (distance / a).sqrt()
    } else {
        distance / v + v / a
    }
}

/// The cell's override table, else the trapezoidal estimate. The criterion
/// does not change an estimate (an energy-optimal move is slower in truth; the
/// dynamic planner will say by how much).
#[derive(Clone, Debug)]
pub struct CellMoveTimes {
    /// Every position's coordinates, devices first.
    points: Vec<[f64; 3]>,
    max_speed: f64,
    max_acceleration: f64,
    /// (from, to, holding) → seconds, hashed with Fx rather than SipHash
    /// (keys are the cell's own indices).
    overrides: FxHashMap<(usize, usize, bool), f64>,
    /// The same as a table, per (from, to, holding), row-major, holding
    /// fastest, for a cell of at most [`DENSE_POSITIONS`] positions: asked
    /// once per simulated move, a lookup in it is a load.
    dense: Vec<Option<f64>>,
}

/// The most positions whose overrides [`CellMoveTimes`] also keeps as a
/// table (64 × 64 × 2 entries, 128 KiB).
const DENSE_POSITIONS: usize = 64;

impl CellMoveTimes {
    pub fn new(cell: &Cell) -> Self {
        let points: Vec<[f64; 3]> = cell
            .devices
            .iter()
            .map(|d| d.position)
            .chain(cell.positions.iter().map(|p| p.position))
            .collect();
        let index: HashMap<&str, usize> = cell
            .position_names()
            .enumerate()
            .map(|(i, n)| (n, i))
            .collect();
        let mut overrides = FxHashMap::default();
        for o in &cell.motion.overrides {
            // The validator checked that both names exist.
            let (Some(&from), Some(&to)) = (index.get(o.from.as_str()), index.get(o.to.as_str()))
            else {
                continue;
            };
            for holding in [false, true] {
                if o.holding.is_none_or(|h| h == holding) {
                    overrides.entry((from, to, holding)).or_insert(o.time);
                }
            }
        }
        let n = points.len();
        let mut dense = Vec::new();
        if n <= DENSE_POSITIONS {
            dense = vec![None; n * n * 2];
            for (&(from, to, holding), &t) in &overrides {
                dense[(from * n + to) * 2 + usize::from(holding)] = Some(t);
            }
        }
        CellMoveTimes {
            points,
            max_speed: cell.motion.max_speed,
            max_acceleration: cell.motion.max_acceleration,
            overrides,
            dense,
        }
    }

    /// The cell's time for this move, if it overrides it.
    #[inline]
    pub fn override_time(&self, from: usize, to: usize, holding: bool) -> Option<f64> {
        let n = self.points.len();
        if n > DENSE_POSITIONS || from >= n || to >= n {
            return self.overrides.get(&(from, to, holding)).copied();
        }
        self.dense[(from * n + to) * 2 + usize::from(holding)]
    }

    /// The time of a move the cell overrides with `duration` seconds.
    #[inline]
    pub fn overridden_move(&self, q: MoveQuery, duration: f64) -> MoveTime {
        MoveTime {
            duration,
            path_length: self.distance(q.from, q.to),
            energy: None,
            work: None,
            copper: None,
            source: MoveSource::Override,
        }
    }

    /// The straight-line distance between two positions (m).
    pub fn distance(&self, from: usize, to: usize) -> f64 {
        let (a, b) = (self.points[from], self.points[to]);
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    }
}

impl MoveTimeSource for CellMoveTimes {
    fn positions(&self) -> usize {
        self.points.len()
    }

    /// An override's time: `move_time` gives it with nothing else to do.
    #[inline]
    fn known_duration(&self, q: MoveQuery) -> Option<f64> {
        self.override_time(q.from, q.to, q.holding)
    }

    fn move_time(&self, q: MoveQuery) -> Result<MoveTime, Box<Diagnostic>> {
        if let Some(duration) = self.override_time(q.from, q.to, q.holding) {
            return Ok(self.overridden_move(q, duration));
        }
        let path_length = self.distance(q.from, q.to);
        Ok(MoveTime {
            duration: trapezoid_time(path_length, self.max_speed, self.max_acceleration),
            path_length,
            energy: None,
            work: None,
            copper: None,
            source: MoveSource::Estimate,
        })
    }
}

/// Move times given as a function of (from, to, holding), tabulated; the
/// path length is reported as 0.
#[derive(Clone, Debug, PartialEq)]
pub struct MoveTable {
    positions: usize,
    /// Row-major, holding fastest.
    times: Vec<f64>,
}

impl MoveTable {
    pub fn from_fn(positions: usize, f: impl Fn(usize, usize, bool) -> f64) -> Self {
        let times = (0..positions * positions * 2)
            .map(|c| f(c / 2 / positions, c / 2 % positions, c % 2 == 1))
            .collect();
        MoveTable { positions, times }
    }
}

impl MoveTimeSource for MoveTable {
    fn positions(&self) -> usize {
        self.positions
    }

    fn move_time(&self, q: MoveQuery) -> Result<MoveTime, Box<Diagnostic>> {
        Ok(MoveTime {
            duration: self.times[(q.from * self.positions + q.to) * 2 + usize::from(q.holding)],
            path_length: 0.0,
            energy: None,
            work: None,
            copper: None,
            source: MoveSource::Table,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cell::Criterion;

    #[test]
    fn trapezoid_is_triangular_below_the_top_speed_and_linear_above() {
        // v = 1 m/s, a = 2 m/s²: the top speed is reached after 0.25 m of
        // accelerating, so 0.5 m is the border between the two shapes.
        assert_eq!(trapezoid_time(0.0, 1.0, 2.0), 0.0);
        assert!((trapezoid_time(0.125, 1.0, 2.0) - 0.5).abs() < 1e-12);
        assert!((trapezoid_time(0.5, 1.0, 2.0) - 1.0).abs() < 1e-12);
        assert!((trapezoid_time(2.5, 1.0, 2.0) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn table_answers_each_pair_and_direction() {
        let t = MoveTable::from_fn(3, |f, to, h| {
            (f * 10 + to) as f64 + if h { 0.5 } else { 0.0 }
        });
        let q = |from, to, holding| MoveQuery {
            from,
            to,
            holding,
            criterion: Criterion::Time,
        };
        assert_eq!(t.move_time(q(2, 1, true)).unwrap().duration, 21.5);
        assert_eq!(t.move_time(q(1, 2, false)).unwrap().duration, 12.0);
    }
}
