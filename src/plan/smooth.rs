//! From path* to the path the trajectory follows: path* (eq. 51) moves one
//! grid step at a time, so a spline through every configuration would turn
//! at every step. The path is shortcut first, then splined (eq. 54), and both
//! are checked collision-free with the planner's own test.
//!
//! - Shortcutting: from each kept configuration c_i, the farthest c_j of
//!   path* such that the straight joint-space segment c_i -> c_j is free; when
//!   it is not, j is halved towards i (the segment to the next configuration
//!   is an edge A* checked already, so this ends).
//! - The spline q(s) through the kept configurations, s the joint-space arc
//!   length between them ([`Spline::through`]).
//! - The spline itself is checked: where it collides, the configuration of
//!   path* halfway between the two kept ones around that point is kept too,
//!   and the spline is made again; between two configurations that are
//!   neighbours on path*, nothing is left to add, and the path stays as A*
//!   found it there (its spline through every step is within a step of the
//!   checked edges; [`Smoothed::verified`] is then `false`).
//!
//! Both checks test the arm as the edge check does ([`EdgeCheck`]): every
//! shape grown by its margin, at points so close that no joint moves more than
//! dq_i / steps between two of them, so no point of the arm moves farther than
//! twice the margin and the swept volume is covered.

use super::kinematics::{Arm, Grid};
use super::path::EdgeCheck;
use super::scene::{Probe, Workscene};
use super::trajectory::Spline;

/// The path a trajectory follows.
#[derive(Clone, Debug, PartialEq)]
pub struct Smoothed {
    /// The kept configurations (rad), c_init first, c_final last.
    pub waypoints: Vec<Vec<f64>>,
    pub spline: Spline,
    /// Collision tests made while smoothing.
    pub collision_tests: u64,
    /// Whether the whole spline passed the check (see the module documentation).
    pub verified: bool,
}

/// Shortcuts and splines `path` (consecutive configurations one step apart);
/// `None` if it has fewer than two distinct configurations.
pub fn smooth(
    arm: &Arm,
    scene: &Workscene,
    probe: &Probe,
    edge: EdgeCheck,
    path: &[Grid],
) -> Option<Smoothed> {
    let q: Vec<Vec<f64>> = path.iter().map(|c| arm.angles(c)).collect();
    if q.len() < 2 {
        return None;
    }
    let n = arm.joints();
    let allowance: Vec<f64> = (0..n)
        .map(|i| arm.step(i) / f64::from(edge.steps.max(1)))
        .collect();
    let tests = std::cell::Cell::new(0u64);
    let mut free = |a: &[f64]| {
        tests.set(tests.get() + 1);
        scene.collides(arm, probe, a).is_none()
    };

    // Shortcutting.
    let last = q.len() - 1;
    let mut kept = vec![0usize];
    let mut i = 0;
    while i < last {
        let mut j = last;
        while j > i + 1 && !segment_free(&q[i], &q[j], &allowance, &mut free) {
            j = i + (j - i) / 2;
        }
        kept.push(j);
        i = j;
    }

    // The spline, refined where it collides; once it comes down to path*
    // neighbours, every configuration is kept and the check ends.
    let mut verified = true;
    loop {
        let points: Vec<Vec<f64>> = kept.iter().map(|&k| q[k].clone()).collect();
        let spline = Spline::through(&points)?;
        let collision = if verified {
            spline_collision(&spline, &allowance, &mut free)
        } else {
            None
        };
        match collision {
            None => {
                return Some(Smoothed {
                    waypoints: points,
                    spline,
                    collision_tests: tests.get(),
                    verified,
                });
            }
            Some(knot) => {
                let (a, b) = (kept[knot], kept[knot + 1]);
                if b - a > 1 {
                    kept.insert(knot + 1, a + (b - a) / 2);
                } else {
                    verified = false;
                    kept = (0..=last).collect();
                }
            }
        }
    }
}

/// Whether the straight joint-space segment a -> b is free, b included (a is
/// a configuration of path*, checked already).
fn segment_free(
    a: &[f64],
    b: &[f64],
    allowance: &[f64],
    free: &mut impl FnMut(&[f64]) -> bool,
) -> bool {
    let parts = a
        .iter()
        .zip(b)
        .zip(allowance)
        .map(|((x, y), al)| ((y - x).abs() / al).ceil())
        .fold(1.0f64, f64::max) as usize;
    let mut p = a.to_vec();
    // From b backwards: a blocked segment is usually blocked far from a.
    (1..=parts).rev().all(|k| {
        let t = k as f64 / parts as f64;
        for ((o, x), y) in p.iter_mut().zip(a).zip(b) {
            *o = x + t * (y - x);
        }
        free(&p)
    })
}

/// The index of the knot interval where the spline first collides, if it
/// does. The spline is walked with steps of half what its slope allows, each
/// halved again while a joint would move more than its allowance.
fn spline_collision(
    spline: &Spline,
    allowance: &[f64],
    free: &mut impl FnMut(&[f64]) -> bool,
) -> Option<usize> {
    let end = spline.length();
    let (mut s, mut q) = (0.0, spline.eval(0.0).0);
    while s < end {
        let (_, qs, _) = spline.eval(s);
        let mut h = allowance
            .iter()
            .zip(&qs)
            .map(|(al, v)| 0.5 * al / v.abs().max(1e-9))
            .fold(end - s, f64::min);
        let next = loop {
            let next = spline.eval((s + h).min(end)).0;
            let within = next
                .iter()
                .zip(&q)
                .zip(allowance)
                .all(|((x, y), al)| (x - y).abs() <= *al);
            if within || h < 1e-12 {
                break next;
            }
            h *= 0.5;
        };
        s = (s + h).min(end);
        q = next;
        if !free(&q) {
            return Some(spline.interval(s));
        }
    }
    None
}
