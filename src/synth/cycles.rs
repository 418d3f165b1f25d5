//! The robot's 1-unit cycles (after Sethi et al. 1992 and Crama and van de
//! Klundert 1997): their enumeration, the exact steady-state cycle time of
//! each, a lower bound on every cycle's, and the heuristic for long lines.
//!
//! Activity A_i (i = 0..N) takes the part off M_i and puts it on M_{i+1}:
//! move empty to M_i, wait until M_i is READY (i ≥ 1), PICKUP, move holding
//! to M_{i+1}, PLACE (and START). A 1-unit cycle performs every activity
//! once and delivers one part; written from A_0, it is A_0 followed by a
//! permutation of A_1..A_N, so there are N! of them.
//!
//! # The exact cycle time
//!
//! Machine M_i holds a part at the cycle's start exactly when A_i comes
//! before A_{i−1} in the cycle. The times at the start of pass k + 1 (the
//! robot's free time, and the completion time of every machine holding a
//! part) follow from those at the start of pass k by a max-plus linear map
//! x(k+1) = A ⊗ x(k): every operation adds its duration, and the wait
//! before an unload takes the later of the robot's arrival and the machine's
//! completion. [`Cycle::matrix`] computes A by running one pass with
//! max-plus vectors instead of numbers. The mean time per pass tends to the
//! max-plus eigenvalue of A, its maximum cycle mean (every node has a path
//! from the robot's node, which has a self-loop: the robot's own work), which
//! Karp's algorithm gives in closed form ([`max_cycle_mean`]). This is
//! exact: no simulation, no iteration to convergence; the only rounding is
//! that of the floating-point sums.

use crate::line::bound::reload_window;
use rayon::prelude::*;

/// The line's times as the cycles need them, in seconds. Devices 0..=N+1:
/// the feeder, the machines, the output.
#[derive(Clone, Debug, PartialEq)]
pub struct CycleLine {
    /// N, the number of machines.
    pub machines: usize,
    /// τ_i per device (the feeder's and the output's are not used).
    pub tooling: Vec<f64>,
    /// Per activity A_i: τ_u(i) + τ_m(i, i+1) holding + τ_p(i+1).
    pub work: Vec<f64>,
    /// τ_m(a, b) empty between devices, row-major; 0 on the diagonal (the
    /// programs make no move to where the robot is).
    pub empty: Vec<f64>,
}

impl CycleLine {
    /// The number of devices, N + 2.
    pub fn devices(&self) -> usize {
        self.machines + 2
    }

    /// τ_m(a, b) empty, 0 when a = b.
    pub fn empty_move(&self, a: usize, b: usize) -> f64 {
        if a == b {
            0.0
        } else {
            self.empty[a * self.devices() + b]
        }
    }

    /// The robot's work in one pass of `cycle`, waits left out: its
    /// self-loop in the max-plus graph, and a lower bound on its cycle time.
    pub fn robot_work(&self, cycle: &[usize]) -> f64 {
        let mut p = cycle.last().map_or(0, |&a| a + 1);
        let mut total = 0.0;
        for &a in cycle {
            total += self.empty_move(p, a) + self.work[a];
            p = a + 1;
        }
        total
    }
}

/// A 1-unit cycle: the order of the activities in one pass, starting with A_0.
#[derive(Clone, Debug, PartialEq)]
pub struct Cycle {
    pub order: Vec<usize>,
}

impl Cycle {
    /// The machines that hold a part at the start of a pass: M_i with A_i
    /// before A_{i−1}, in increasing order.
    pub fn occupied_at_start(&self) -> Vec<usize> {
        let mut at = vec![0; self.order.len()];
        for (k, &a) in self.order.iter().enumerate() {
            at[a] = k;
        }
        (1..self.order.len())
            .filter(|&i| at[i] < at[i - 1])
            .collect()
    }

    /// The max-plus matrix A of one pass (row: the time at the end, column:
    /// the time at the start; node 0 the robot, node k the k-th machine of
    /// [`Cycle::occupied_at_start`]); `NEG_INFINITY` where no path leads.
    pub fn matrix(&self, line: &CycleLine) -> Vec<Vec<f64>> {
        let full = self.occupied_at_start();
        let d = full.len() + 1;
        let unit = |k: usize| -> Vec<f64> {
            let mut v = vec![f64::NEG_INFINITY; d];
            v[k] = 0.0;
            v
        };
        // completion[i]: machine i's completion time as a max-plus vector.
        let mut completion: Vec<Option<Vec<f64>>> = vec![None; line.devices()];
        for (k, &i) in full.iter().enumerate() {
            completion[i] = Some(unit(k + 1));
        }
        let mut robot = unit(0);
        let mut p = self.order.last().map_or(0, |&a| a + 1);
        for &a in &self.order {
            add(&mut robot, line.empty_move(p, a));
            if a >= 1
                && let Some(c) = completion[a].take()
            {
                for (r, c) in robot.iter_mut().zip(c) {
                    *r = r.max(c);
                }
            }
            add(&mut robot, line.work[a]);
            if a < line.machines {
                let mut c = robot.clone();
                add(&mut c, line.tooling[a + 1]);
                completion[a + 1] = Some(c);
            }
            p = a + 1;
        }
        let mut rows = vec![robot];
        for &i in &full {
            // Every machine full at the start is loaded again later in the pass.
            rows.push(
                completion[i]
                    .take()
                    .unwrap_or_else(|| vec![f64::NEG_INFINITY; d]),
            );
        }
        rows
    }

    /// The steady-state cycle time of the cycle on `line` (see the module
    /// documentation).
    pub fn cycle_time(&self, line: &CycleLine) -> f64 {
        max_cycle_mean(&self.matrix(line))
    }
}

fn add(v: &mut [f64], t: f64) {
    for x in v {
        *x += t;
    }
}

/// The maximum cycle mean of the max-plus matrix `a` (square, every node
/// reachable by a walk of each length ≥ 1 from node 0, which has a finite
/// self-loop), by Karp's theorem: with D_k(v) the heaviest walk of k edges
/// ending at v (starting anywhere), λ = max_v min_{k<n} (D_n(v) − D_k(v)) / (n − k).
pub fn max_cycle_mean(a: &[Vec<f64>]) -> f64 {
    let n = a.len();
    let mut d = vec![vec![0.0; n]];
    for k in 1..=n {
        let prev = &d[k - 1];
        let next: Vec<f64> = (0..n)
            .map(|v| {
                (0..n)
                    .map(|u| prev[u] + a[v][u])
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect();
        d.push(next);
    }
    let mut best = f64::NEG_INFINITY;
    for (v, &last) in d[n].iter().enumerate() {
        if last == f64::NEG_INFINITY {
            continue;
        }
        let worst = (0..n)
            .filter(|&k| d[k][v] > f64::NEG_INFINITY)
            .map(|k| (last - d[k][v]) / (n - k) as f64)
            .fold(f64::INFINITY, f64::min);
        best = best.max(worst);
    }
    best
}

/// The largest line searched exhaustively (8! = 40,320 cycles).
pub const EXHAUSTIVE_MACHINES: usize = 8;

/// How the schedule was found.
#[derive(Clone, Debug, PartialEq)]
pub enum Search {
    /// Every one of the N! cycles was evaluated.
    Exhaustive { cycles: u64 },
    /// The heuristic of [`heuristic`]: this many cycles evaluated.
    Heuristic { evaluated: u64 },
}

/// The best cycle found, its cycle time and how it was found.
#[derive(Clone, Debug, PartialEq)]
pub struct Best {
    pub cycle: Cycle,
    pub cycle_time: f64,
    pub search: Search,
}

/// The best 1-unit cycle: every cycle for N ≤ [`EXHAUSTIVE_MACHINES`], in
/// parallel; else [`heuristic`]. Ties go to the lexicographically first order.
pub fn best_cycle(line: &CycleLine) -> Best {
    if line.machines > EXHAUSTIVE_MACHINES {
        return heuristic(line);
    }
    let n = line.machines;
    // One task per choice of the first two activities after A_0.
    let prefixes: Vec<Vec<usize>> = if n < 2 {
        vec![(1..=n).collect()]
    } else {
        (1..=n)
            .flat_map(|a| (1..=n).filter(move |&b| b != a).map(move |b| vec![a, b]))
            .collect()
    };
    let found = prefixes
        .par_iter()
        .map(|prefix| {
            let mut rest: Vec<usize> = (1..=n).filter(|a| !prefix.contains(a)).collect();
            let mut order = vec![0];
            order.extend(prefix);
            let fixed = order.len();
            order.extend(&rest);
            let mut best: Option<(f64, Vec<usize>)> = None;
            let mut count = 0u64;
            permute(&mut rest, 0, &mut |perm| {
                order[fixed..].copy_from_slice(perm);
                count += 1;
                let t = Cycle {
                    order: order.clone(),
                }
                .cycle_time(line);
                if better(t, &order, &best) {
                    best = Some((t, order.clone()));
                }
            });
            (best, count)
        })
        .reduce(
            || (None, 0),
            |(a, ca), (b, cb)| {
                let best = match (a, b) {
                    (Some(a), Some(b)) => Some(if better(b.0, &b.1, &Some(a.clone())) {
                        b
                    } else {
                        a
                    }),
                    (a, b) => a.or(b),
                };
                (best, ca + cb)
            },
        );
    // At least one order exists (A_0 alone for N = 0).
    let (t, order) = found.0.unwrap_or_else(|| {
        let order: Vec<usize> = (0..=n).collect();
        let t = Cycle {
            order: order.clone(),
        }
        .cycle_time(line);
        (t, order)
    });
    Best {
        cycle: Cycle { order },
        cycle_time: t,
        search: Search::Exhaustive { cycles: found.1 },
    }
}

/// Whether the cycle `order` of time `t` is better than `best`: a shorter
/// cycle time to the nanosecond, else the lexicographically first order.
/// Cycles whose critical circuits are the same sum taken in another order
/// differ in the last bits only, and the move times' last bits change with
/// any change to the planner's arithmetic: compared exactly, such a tie
/// would pick its cycle by rounding.
fn better(t: f64, order: &[usize], best: &Option<(f64, Vec<usize>)>) -> bool {
    let ns = |t: f64| (t * 1e9).round() as i64;
    match best {
        None => true,
        Some((bt, bo)) => ns(t) < ns(*bt) || (ns(t) == ns(*bt) && order < bo.as_slice()),
    }
}

/// Calls `f` with every permutation of `v[k..]` (v[..k] fixed), in
/// lexicographic order when `v` is sorted.
fn permute(v: &mut Vec<usize>, k: usize, f: &mut impl FnMut(&[usize])) {
    if k + 1 >= v.len() {
        f(v);
        return;
    }
    for i in k..v.len() {
        // Rotate v[i] to position k, keeping the rest in order.
        v[k..=i].rotate_right(1);
        permute(v, k + 1, f);
        v[k..=i].rotate_left(1);
    }
}

/// For lines longer than [`EXHAUSTIVE_MACHINES`]: steepest-descent local
/// search from the best of three classic cycles (A_0 A_1 .. A_N, the line in
/// order; A_0 A_N .. A_1, the "downhill" cycle that keeps every machine full;
/// and the greedy cycle that appends the activity with the smallest partial
/// cycle time). A step moves one activity to another place in the order
/// (A_0 stays first); the search stops when no such move shortens the cycle.
/// Its result carries no optimality guarantee: the program's header states
/// how far it is at most from the optimum, by [`lower_bound`].
pub fn heuristic(line: &CycleLine) -> Best {
    let n = line.machines;
    let mut evaluated = 0u64;
    let mut eval = |order: &[usize]| {
        evaluated += 1;
        Cycle {
            order: order.to_vec(),
        }
        .cycle_time(line)
    };
    let forward: Vec<usize> = (0..=n).collect();
    let mut downhill = vec![0];
    downhill.extend((1..=n).rev());
    let mut greedy = vec![0];
    let mut left: Vec<usize> = (1..=n).collect();
    while !left.is_empty() {
        let (k, _) = left
            .iter()
            .enumerate()
            .map(|(k, &a)| {
                let mut o = greedy.clone();
                o.push(a);
                (k, line.robot_work(&o))
            })
            .fold((0, f64::INFINITY), |b, c| if c.1 < b.1 { c } else { b });
        greedy.push(left.remove(k));
    }
    let mut best = (f64::INFINITY, forward.clone());
    for o in [forward, downhill, greedy] {
        let t = eval(&o);
        if t < best.0 {
            best = (t, o);
        }
    }
    loop {
        let mut step = None;
        for from in 1..=n {
            for to in 1..=n {
                if from == to {
                    continue;
                }
                let mut o = best.1.clone();
                let a = o.remove(from);
                o.insert(to, a);
                let t = eval(&o);
                if t < step.as_ref().map_or(best.0, |(s, _)| *s) {
                    step = Some((t, o));
                }
            }
        }
        match step {
            Some(s) => best = s,
            None => break,
        }
    }
    Best {
        cycle: Cycle { order: best.1 },
        cycle_time: best.0,
        search: Search::Heuristic { evaluated },
    }
}

/// A lower bound on the cycle time of every 1-unit cycle, and so of the
/// optimum: the larger of
/// - the robot's work: every activity's pickup, holding move and place, and
///   the cheapest empty move back to the feeder;
/// - for each machine M_i: between two loads of M_i pass its tooling τ_i,
///   A_i's work, at least either the empty move from M_{i+1} to M_{i−1} or
///   another activity's work, and A_{i−1}'s work
///   ([`reload_window`]).
pub fn lower_bound(line: &CycleLine) -> f64 {
    let n = line.machines;
    let back = (1..=n + 1)
        .map(|q| line.empty_move(q, 0))
        .fold(f64::INFINITY, f64::min);
    let robot: f64 = line.work.iter().sum::<f64>() + back;
    let machine = (1..=n)
        .map(|i| line.tooling[i] + reload_window(&line.work, |a, b| line.empty_move(a, b), i))
        .fold(0.0, f64::max);
    robot.max(machine)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cycle_times_equal_but_for_rounding_are_a_tie_the_order_breaks() {
        let t = 412.098_123_456;
        let best = Some((t, vec![0, 4, 3, 2, 1, 5]));
        // The same circuit summed in another order: the last bits differ.
        assert!(better(t + 1e-12, &[0, 2, 1, 4, 3, 5], &best));
        assert!(!better(t - 1e-12, &[0, 5, 1, 2, 3, 4], &best));
        // A real difference still wins against the order.
        assert!(better(t - 2e-9, &[0, 5, 1, 2, 3, 4], &best));
        assert!(!better(t + 2e-9, &[0, 1, 2, 3, 4, 5], &best));
    }

    /// A line of `tooling.len()` machines, work 1 s per activity, empty moves
    /// |a − b| s.
    fn line(tooling: &[f64]) -> CycleLine {
        let n = tooling.len();
        let mut t = vec![0.0];
        t.extend_from_slice(tooling);
        t.push(0.0);
        let k = n + 2;
        CycleLine {
            machines: n,
            tooling: t,
            work: vec![1.0; n + 1],
            empty: (0..k * k).map(|c| (c / k).abs_diff(c % k) as f64).collect(),
        }
    }

    #[test]
    fn one_machine_cycle_is_the_robot_work_plus_the_tooling() {
        // A_0: back from the output (2 s), work 1 s; A_1: wait 10 s, work 1 s.
        let l = line(&[10.0]);
        let c = Cycle { order: vec![0, 1] };
        assert!(c.occupied_at_start().is_empty());
        assert_eq!(c.cycle_time(&l), 14.0);
        assert_eq!(l.robot_work(&c.order), 4.0);
    }

    #[test]
    fn downhill_cycle_keeps_the_machines_full_and_overlaps_their_tooling() {
        // Two machines of 10 s. A_0 A_2 A_1: M_2 is full at the start.
        let l = line(&[10.0, 10.0]);
        let c = Cycle {
            order: vec![0, 2, 1],
        };
        assert_eq!(c.occupied_at_start(), vec![2]);
        // A pass from 0 s, M_2 finishing at 10 s: from M_2 to M_0 (2 s), A_0
        // ends at 3 s (M_1 finishes at 13 s); to M_2 at 4 s, wait until 10 s,
        // A_2 ends at 11 s; from M_3 to M_1 at 13 s, no wait, A_1 ends at
        // 14 s, and M_2 finishes at 24 s: 10 s into the next pass, as at the
        // start. 8 s of robot work and 6 s of waiting.
        assert_eq!(c.cycle_time(&l), 14.0);
        // The forward cycle A_0 A_1 A_2 waits for both machines in turn: the
        // move back from the output (3 s), three activities' work and two
        // full toolings.
        let f = Cycle {
            order: vec![0, 1, 2],
        };
        assert_eq!(f.cycle_time(&l), 3.0 + 3.0 * 1.0 + 10.0 + 10.0);
    }

    #[test]
    fn karp_finds_the_heaviest_mean_circuit() {
        let ni = f64::NEG_INFINITY;
        // 0 -> 0 mean 3; 1 -> 2 -> 1 mean 5.
        let a = vec![vec![3.0, ni, ni], vec![0.0, ni, 4.0], vec![0.0, 6.0, ni]];
        assert_eq!(max_cycle_mean(&a), 5.0);
    }

    #[test]
    fn exhaustive_search_counts_every_cycle_and_beats_or_ties_each() {
        let l = line(&[7.0, 3.0, 12.0, 5.0]);
        let best = best_cycle(&l);
        assert_eq!(best.search, Search::Exhaustive { cycles: 24 });
        let mut rest = vec![1, 2, 3, 4];
        permute(&mut rest, 0, &mut |p| {
            let mut order = vec![0];
            order.extend(p);
            assert!(best.cycle_time <= Cycle { order }.cycle_time(&l));
        });
        assert!(best.cycle_time >= lower_bound(&l));
    }

    #[test]
    fn permute_visits_each_permutation_once() {
        let mut v = vec![1, 2, 3, 4];
        let mut seen = Vec::new();
        permute(&mut v, 0, &mut |p| seen.push(p.to_vec()));
        assert_eq!(seen.len(), 24);
        let mut sorted = seen.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted, seen, "lexicographic and distinct");
    }

    #[test]
    fn heuristic_is_above_the_bound_and_no_worse_than_its_start() {
        let tooling: Vec<f64> = (0..10).map(|i| ((i * 37) % 23) as f64 + 2.0).collect();
        let l = line(&tooling);
        let h = heuristic(&l);
        let forward = Cycle {
            order: (0..=10).collect(),
        };
        assert!(h.cycle_time <= forward.cycle_time(&l));
        assert!(h.cycle_time >= lower_bound(&l));
        assert_eq!(h.cycle.cycle_time(&l), h.cycle_time);
    }
}
