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
//! - Shortening ([`shorten`]): the verified spline's interior points descend
//!   on the effector's path length, every step checked again, within the
//!   joint limits and no slower at the velocity limits.
//! - Where the result is longer than path*'s own effector path (eq. 53's
//!   cost, which A* minimised: around an obstacle path* runs along it and
//!   the joint-space shortcuts swing the effector out), a second candidate:
//!   shortcuts no longer than path* between their ends ([`shortcut`]),
//!   refined until the spline keeps to the limits and to path*'s length
//!   ([`fit_no_longer`]), thinned ([`decimate`]) and shortened; the shorter
//!   of the two is kept.
//!
//! Every check tests the arm as the edge check does ([`EdgeCheck`]): every
//! shape grown by its margin, at points so close that no joint moves more than
//! dq_i / steps between two of them, so no point of the arm moves farther than
//! twice the margin and the swept volume is covered. A point that is free
//! proves free, without testing them, the points after it that the arm
//! reaches by moving less than its distance to everything it is tested
//! against ([`Workscene::free_radius`], [`Arm::sweep`]): the answers, and so
//! the path, are the same as when every point is tested.

use super::kinematics::{Arm, Grid};
use super::path::EdgeCheck;
use super::scene::{Probe, Workscene};
use super::trajectory::Spline;
use crate::cell::MAX_JOINTS;
use nalgebra::Vector3;

/// How many of the dense checks' points, at most, one clearance may prove
/// free ([`Workscene::free_radius`]'s cap).
const SKIPPED_POINTS: f64 = 32.0;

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
    velocity_max: &[Option<f64>],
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
    // After a free configuration, its clearance ([`Workscene::free_radius`])
    // proves free, untested, every configuration the arm reaches from it by
    // moving less than that ([`Arm::sweep`]): the answers are the test's.
    // The clearance is sought up to SKIPPED_POINTS points' worth of motion.
    let extra = probe.part_half_diagonal();
    let point = arm.sweep(&allowance, extra);
    let cap = SKIPPED_POINTS * point;
    let mut anchor = [0.0; MAX_JOINTS];
    let mut radius = 0.0;
    // Where the clearance would not cover the next point (along a body, or
    // at a device the arm reaches into), it is not sought again for the next
    // `pause` free points, a pause that doubles each time, up to
    // SKIPPED_POINTS.
    let (mut pause, mut waiting) = (0.0f64, 0.0f64);
    let mut free = |a: &[f64]| {
        tests.set(tests.get() + 1);
        if radius > 0.0 {
            let mut dq = [0.0; MAX_JOINTS];
            for ((d, x), y) in dq.iter_mut().zip(a).zip(&anchor) {
                *d = x - y;
            }
            if arm.sweep(&dq, extra) < radius {
                return true;
            }
        }
        let ok = scene.collides(arm, probe, a).is_none();
        if ok && waiting > 0.0 {
            waiting -= 1.0;
        } else if ok {
            anchor[..a.len()].copy_from_slice(a);
            radius = scene.free_radius(arm, probe, a, cap);
            if radius < point {
                pause = (2.0 * pause).clamp(1.0, SKIPPED_POINTS);
                waiting = pause;
            } else {
                pause = 0.0;
            }
        }
        ok
    };

    // The first candidate: the longest free joint-space shortcuts, fitted
    // and shortened.
    let last = q.len() - 1;
    let mut kept = shortcut(&q, None, &allowance, &mut free);
    let (points, spline) = match fit(&q, &mut kept, &allowance, &mut free)? {
        Fitted::Verified(points, spline) => (points, spline),
        Fitted::Unverified(points, spline) => {
            return Some(Smoothed {
                waypoints: points,
                spline,
                collision_tests: tests.get(),
                verified: false,
            });
        }
    };
    let (mut points, mut spline) =
        shorten(arm, velocity_max, points, spline, &allowance, &mut free);
    // A straight joint-space segment swings the effector along an arc:
    // where path* runs along an obstacle (around the wall), the first
    // candidate's effector path can come out longer than path*'s. The second
    // keeps only shortcuts that are no longer than path* between their ends,
    // and is taken when it is shorter.
    let along = path_star_lengths(arm, &q);
    let length = effector_length(arm, &spline);
    if length > along[last] {
        let kept = shortcut(&q, Some((arm, &along)), &allowance, &mut free);
        if let Some((p, s)) = fit_no_longer(arm, &q, &along, kept, &allowance, &mut free) {
            let (p, s) = shorten(arm, velocity_max, p, s, &allowance, &mut free);
            if effector_length(arm, &s) < length {
                (points, spline) = (p, s);
            }
        }
    }
    Some(Smoothed {
        waypoints: points,
        spline,
        collision_tests: tests.get(),
        verified: true,
    })
}

/// The configurations of path* (indices into `q`) that shortcutting keeps:
/// from each kept c_i, the farthest c_j such that the straight joint-space
/// segment c_i -> c_j is free and, given `along` (the arm and
/// [`path_star_lengths`]), swings the effector no farther than path* does
/// between them; when it is not, j is halved towards i (the segment to the
/// next configuration is an edge A* checked already, so this ends).
fn shortcut(
    q: &[Vec<f64>],
    along: Option<(&Arm, &[f64])>,
    allowance: &[f64],
    free: &mut impl FnMut(&[f64]) -> bool,
) -> Vec<usize> {
    let last = q.len() - 1;
    let longer = |i: usize, j: usize| {
        along.is_some_and(|(arm, l)| segment_effector_length(arm, &q[i], &q[j]) > l[j] - l[i])
    };
    let mut kept = vec![0usize];
    let mut i = 0;
    while i < last {
        let mut j = last;
        while j > i + 1 && (longer(i, j) || !segment_free(&q[i], &q[j], allowance, free)) {
            j = i + (j - i) / 2;
        }
        kept.push(j);
        i = j;
    }
    kept
}

/// A spline through configurations of path*, and whether it passed the
/// collision check.
enum Fitted {
    Verified(Vec<Vec<f64>>, Spline),
    /// Through every configuration of path*: refined down to neighbours on
    /// it, the spline still collided.
    Unverified(Vec<Vec<f64>>, Spline),
}

/// The spline through the configurations `kept` of path* (indices into
/// `q`, which it refines), refined where it collides: the configuration of
/// path* halfway between the two kept ones around the collision is kept
/// too. Once that comes down to path* neighbours, every configuration is
/// kept and the spline is not verified.
fn fit(
    q: &[Vec<f64>],
    kept: &mut Vec<usize>,
    allowance: &[f64],
    free: &mut impl FnMut(&[f64]) -> bool,
) -> Option<Fitted> {
    loop {
        let points: Vec<Vec<f64>> = kept.iter().map(|&k| q[k].clone()).collect();
        let spline = Spline::through(&points)?;
        let Some(knot) = spline_collision(&spline, allowance, free) else {
            return Some(Fitted::Verified(points, spline));
        };
        let (a, b) = (kept[knot], kept[knot + 1]);
        if b - a > 1 {
            kept.insert(knot + 1, a + (b - a) / 2);
        } else {
            *kept = (0..q.len()).collect();
            let points = q.to_vec();
            let spline = Spline::through(&points)?;
            return Some(Fitted::Unverified(points, spline));
        }
    }
}

/// [`fit`], then refined as it refines collisions where the spline leaves
/// the joint limits (the interval furthest outside first: a natural spline
/// overshoots points on a limit), and then, while the whole effector path
/// is longer than path*'s, where it is longest against path* (it overshoots
/// the corners of the kept configurations' polyline). Then [`decimate`]d.
/// A refinement that comes down to an unverified spline gives the last
/// verified one; `None` if there was none.
fn fit_no_longer(
    arm: &Arm,
    q: &[Vec<f64>],
    along: &[f64],
    mut kept: Vec<usize>,
    allowance: &[f64],
    free: &mut impl FnMut(&[f64]) -> bool,
) -> Option<(Vec<Vec<f64>>, Spline)> {
    let mut best = None;
    loop {
        let (points, spline) = match fit(q, &mut kept, allowance, free)? {
            Fitted::Verified(points, spline) => (points, spline),
            Fitted::Unverified(..) => return best,
        };
        best = Some((points.clone(), spline.clone()));
        let refinable = |k: usize| kept[k + 1] - kept[k] > 1;
        let outside: Vec<f64> = (0..kept.len() - 1)
            .map(|k| outside_limits(arm, |i| spline.interval_range(i, k)))
            .collect();
        let furthest = (0..outside.len())
            .filter(|&k| outside[k] > 0.0 && refinable(k))
            .max_by(|&a, &b| outside[a].total_cmp(&outside[b]));
        let at = if let Some(k) = furthest {
            k
        } else {
            let excess: Vec<f64> = kept
                .windows(2)
                .zip(interval_effector_lengths(arm, &spline))
                .map(|(w, l)| l - (along[w[1]] - along[w[0]]))
                .collect();
            let longest = (0..excess.len())
                .filter(|&k| refinable(k))
                .max_by(|&a, &b| excess[a].total_cmp(&excess[b]));
            match longest {
                Some(k) if excess.iter().sum::<f64>() > 0.0 => k,
                _ => {
                    let bound = along[along.len() - 1];
                    return Some(decimate(arm, points, spline, bound, allowance, free));
                }
            }
        };
        kept.insert(at + 1, kept[at] + (kept[at + 1] - kept[at]) / 2);
    }
}

/// How far (rad, 0 within) the ranges `range(i)` of the joints leave their
/// limits: the most any joint is outside.
fn outside_limits(arm: &Arm, range: impl Fn(usize) -> (f64, f64)) -> f64 {
    (0..arm.joints()).fold(0.0f64, |e, i| {
        let (lo, hi) = arm.limits(i);
        let (a, b) = range(i);
        e.max(lo - a).max(b - hi)
    })
}

/// Drops, first to last, each interior point without which the spline is
/// still free, no further outside the joint limits than before, and no
/// longer than `bound` (the refinements leave more points than the path
/// needs, and every point is a turn the trajectory slows down for).
fn decimate(
    arm: &Arm,
    mut points: Vec<Vec<f64>>,
    mut spline: Spline,
    bound: f64,
    allowance: &[f64],
    free: &mut impl FnMut(&[f64]) -> bool,
) -> (Vec<Vec<f64>>, Spline) {
    let outside = |s: &Spline| outside_limits(arm, |i| s.range(i));
    let room = outside(&spline);
    let mut k = 1;
    while k + 1 < points.len() {
        let mut y = points.clone();
        y.remove(k);
        if let Some(s) = Spline::through(&y)
            && outside(&s) <= room
            && effector_length(arm, &s) <= bound
            && spline_collision(&s, allowance, free).is_none()
        {
            (points, spline) = (y, s);
        } else {
            k += 1;
        }
    }
    (points, spline)
}

/// The effector's path length over each knot interval of `spline`, as
/// [`effector_length`] measures it (their sum).
fn interval_effector_lengths(arm: &Arm, spline: &Spline) -> Vec<f64> {
    let n = arm.joints();
    let mut out = [Vector3::zeros(); MAX_JOINTS + 1];
    let mut last: Option<Vector3<f64>> = None;
    let mut lengths = Vec::with_capacity(spline.knots().len());
    let mut k = 0usize;
    walk(spline, n, |q| {
        arm.skeleton(q, &mut out);
        if let Some(l) = last {
            if k.is_multiple_of(EFFECTOR_SAMPLES) {
                lengths.push(0.0);
            }
            *lengths.last_mut().expect("pushed above") += (out[n] - l).norm();
            k += 1;
        }
        last = Some(out[n]);
    });
    lengths
}

/// The effector's path length along path* from its start to each of its
/// configurations: the sums of the chords between consecutive effector
/// positions (eq. 53's k, what A* minimises).
fn path_star_lengths(arm: &Arm, q: &[Vec<f64>]) -> Vec<f64> {
    let n = arm.joints();
    let mut out = [Vector3::zeros(); MAX_JOINTS + 1];
    let mut last: Option<Vector3<f64>> = None;
    let mut total = 0.0;
    q.iter()
        .map(|c| {
            arm.skeleton(c, &mut out);
            if let Some(l) = last {
                total += (out[n] - l).norm();
            }
            last = Some(out[n]);
            total
        })
        .collect()
}

/// The effector's path length along the straight joint-space segment a -> b,
/// as [`effector_length`] measures one knot interval: the polyline through
/// [`EFFECTOR_SAMPLES`] points.
fn segment_effector_length(arm: &Arm, a: &[f64], b: &[f64]) -> f64 {
    let n = arm.joints();
    let mut out = [Vector3::zeros(); MAX_JOINTS + 1];
    let mut p = a.to_vec();
    arm.skeleton(&p, &mut out);
    let mut last = out[n];
    let mut length = 0.0;
    for k in 1..=EFFECTOR_SAMPLES {
        let t = k as f64 / EFFECTOR_SAMPLES as f64;
        for ((o, x), y) in p.iter_mut().zip(a).zip(b) {
            *o = x + t * (y - x);
        }
        arm.skeleton(&p, &mut out);
        length += (out[n] - last).norm();
        last = out[n];
    }
    length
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
    let n = allowance.len();
    // q at the last tested point, q_s there, and the candidate next point
    // (q_s and q_ss of the candidate are not needed).
    let mut q = [0.0; MAX_JOINTS];
    let mut qs = [0.0; MAX_JOINTS];
    let (mut next, mut ns, mut nss) = ([0.0; MAX_JOINTS], [0.0; MAX_JOINTS], [0.0; MAX_JOINTS]);
    spline.eval_into(0.0, &mut q[..n], &mut qs[..n], &mut nss[..n]);
    let mut s = 0.0;
    while s < end {
        let mut h = allowance
            .iter()
            .zip(&qs[..n])
            .map(|(al, v)| 0.5 * al / v.abs().max(1e-9))
            .fold(end - s, f64::min);
        loop {
            spline.eval_into(
                (s + h).min(end),
                &mut next[..n],
                &mut ns[..n],
                &mut nss[..n],
            );
            let within = next[..n]
                .iter()
                .zip(&q[..n])
                .zip(allowance)
                .all(|((x, y), al)| (x - y).abs() <= *al);
            if within || h < 1e-12 {
                break;
            }
            h *= 0.5;
        }
        s = (s + h).min(end);
        q = next;
        // q_s at the new point: the same s as the accepted candidate's.
        qs = ns;
        if !free(&q[..n]) {
            return Some(spline.interval(s));
        }
    }
    None
}

/// Effector points sampled per knot interval of a spline for
/// [`effector_length`].
pub const EFFECTOR_SAMPLES: usize = 16;

/// Calls `visit` with q(s) at [`EFFECTOR_SAMPLES`] points of every knot
/// interval of `spline`, s = 0 first (the walk [`effector_length`] and
/// [`pace`] sum over).
fn walk(spline: &Spline, joints: usize, mut visit: impl FnMut(&[f64])) {
    let (mut q, mut qs, mut qss) = (vec![0.0; joints], vec![0.0; joints], vec![0.0; joints]);
    spline.eval_into(0.0, &mut q, &mut qs, &mut qss);
    visit(&q);
    for w in spline.knots().windows(2) {
        for k in 1..=EFFECTOR_SAMPLES {
            let s = w[0] + (w[1] - w[0]) * k as f64 / EFFECTOR_SAMPLES as f64;
            spline.eval_into(s, &mut q, &mut qs, &mut qss);
            visit(&q);
        }
    }
}

/// The length of the effector's path along `spline`: the polyline through
/// the effector at [`EFFECTOR_SAMPLES`] points of every knot interval (a
/// lower bound on the arc that tightens as the square of the spacing).
pub fn effector_length(arm: &Arm, spline: &Spline) -> f64 {
    let n = arm.joints();
    let mut out = [Vector3::zeros(); MAX_JOINTS + 1];
    let mut last: Option<Vector3<f64>> = None;
    let mut length = 0.0;
    walk(spline, n, |q| {
        arm.skeleton(q, &mut out);
        if let Some(l) = last {
            length += (out[n] - l).norm();
        }
        last = Some(out[n]);
    });
    length
}

/// The time the path takes at its joints' velocity limits alone (s): the
/// sum over [`EFFECTOR_SAMPLES`] points of every knot interval of the
/// largest |Δq_i| / q̇_max,i. A bound the trajectory's duration cannot beat
/// (its accelerations only add to it), cheap enough to hold every step of
/// [`shorten`] to: a shorter effector path that bends the joints more can
/// take longer, and the time criterion would lose by it.
pub fn pace(arm: &Arm, velocity_max: &[Option<f64>], spline: &Spline) -> f64 {
    let mut last: Option<Vec<f64>> = None;
    let mut total = 0.0;
    walk(spline, arm.joints(), |q| {
        if let Some(l) = &last {
            total += q
                .iter()
                .zip(l)
                .zip(velocity_max)
                .filter_map(|((a, b), v)| v.map(|v| (a - b).abs() / v))
                .fold(0.0, f64::max);
        }
        last = Some(q.to_vec());
    });
    total
}

/// The fewest knot intervals the shortening works with: the spline's
/// intervals are halved (at their mid-s, on the spline) until there are
/// this many, so that even a straight joint-space segment has interior
/// points to bend towards a shorter effector path.
pub const SHORTEN_INTERVALS: usize = 4;
/// Rounds of the descent; a constant, not a clock, keeps the planner
/// deterministic.
pub const SHORTEN_ROUNDS: usize = 30;
/// Rounds of the one-waypoint-at-a-time descent that follows.
pub const LOCAL_ROUNDS: usize = 6;
/// The elastic band's stiffness (m per rad²): f = effector length + BAND ×
/// Σ |w_k+1 - w_k|², so that the interior points keep their spacing along
/// the path (the length alone does not change when a point slides along it).
pub const BAND: f64 = 1e-3;

/// Shortens the effector's path: gradient descent on the interior points of
/// the spline (the end points stay) against [`effector_length`] plus the
/// band, a step accepted only when it shortens f and the whole new spline
/// passes the collision check and keeps within the joint limits. The first
/// step moves a joint by at most 2 grid steps; an accepted step grows it by
/// half, a rejected one halves it, until it falls below 1/16 of a step.
/// Returns the points and spline it starts with when nothing shortens.
fn shorten(
    arm: &Arm,
    velocity_max: &[Option<f64>],
    points: Vec<Vec<f64>>,
    spline: Spline,
    allowance: &[f64],
    free: &mut impl FnMut(&[f64]) -> bool,
) -> (Vec<Vec<f64>>, Spline) {
    let n = arm.joints();
    let step = (0..n).map(|i| arm.step(i)).fold(f64::INFINITY, f64::min);
    // How far the spline leaves the joint limits (rad, 0 within), exactly.
    let excess = |s: &Spline| outside_limits(arm, |i| s.range(i));
    // A natural spline through points on a joint's limit bulges past it
    // between them (by 2.6 degrees where the path around the wall at a
    // 2-degree step keeps joint 3 at 160 degrees, by 1e-4 rad along the
    // mill-lathe's long swings). The interior points within δ of a limit are
    // pulled inside by δ, δ from twice the bulge, doubled until the spline
    // keeps to the limits and passes the collision check; failing that, the
    // shortened path lies no further outside them than the spline it starts
    // from.
    let started = excess(&spline);
    let mut bound = started.max(0.0) + 1e-12;
    let pace_bound = pace(arm, velocity_max, &spline) * (1.0 + 1e-9);
    let mut check = |s: &Spline, bound: f64| {
        excess(s) <= bound && spline_collision(s, allowance, &mut *free).is_none()
    };
    let objective = |pts: &[Vec<f64>]| -> Option<(f64, Spline)> {
        let s = Spline::through(pts)?;
        let band: f64 = pts
            .windows(2)
            .map(|w| {
                w[0].iter()
                    .zip(&w[1])
                    .map(|(a, b)| (b - a) * (b - a))
                    .sum::<f64>()
            })
            .sum();
        Some((effector_length(arm, &s) + BAND * band, s))
    };
    // Densify on the verified spline.
    let mut x = points.clone();
    while x.len() - 1 < SHORTEN_INTERVALS {
        let s = Spline::through(&x).expect("x holds the distinct points of a spline");
        let knots = s.knots().to_vec();
        let mut dense = Vec::with_capacity(2 * x.len());
        for (k, w) in knots.windows(2).enumerate() {
            dense.push(x[k].clone());
            dense.push(s.eval(0.5 * (w[0] + w[1])).0);
        }
        dense.push(x[x.len() - 1].clone());
        x = dense;
    }
    let mut pulled = false;
    if started > 0.0 {
        let room = (0..n)
            .map(|i| 0.5 * (arm.limits(i).1 - arm.limits(i).0))
            .fold(f64::INFINITY, f64::min);
        let mut delta = 2.0 * started;
        while delta < room {
            let mut y = x.clone();
            let last = y.len() - 1;
            for w in &mut y[1..last] {
                for (i, v) in w.iter_mut().enumerate() {
                    let (lo, hi) = arm.limits(i);
                    *v = v.clamp(lo + delta, hi - delta);
                }
            }
            if let Some(s) = Spline::through(&y)
                && excess(&s) <= 0.0
            {
                if check(&s, 1e-12) {
                    (x, bound, pulled) = (y, 1e-12, true);
                }
                break;
            }
            delta *= 2.0;
        }
    }
    let Some((mut f, mut best)) = objective(&x) else {
        return (points, spline);
    };
    if !pulled && x.len() != points.len() && !check(&best, bound) {
        return (points, spline);
    }
    let interior = x.len() - 2;
    let mut delta = 2.0 * step;
    // ∂f/∂ (interior point k), by forward differences of f at x (f = f(x)).
    let gradient = |x: &[Vec<f64>], f: f64, k: usize| -> Vec<f64> {
        let h = 1e-6;
        (0..n)
            .map(|j| {
                let mut y = x.to_vec();
                y[k + 1][j] += h;
                objective(&y).map_or(0.0, |(fy, _)| (fy - f) / h)
            })
            .collect()
    };
    // A step to y is taken when it shortens f and its spline is no slower
    // at the velocity limits and passes the check.
    let mut accepts = |y: &[Vec<f64>], f: f64| -> Option<(f64, Spline)> {
        objective(y).filter(|(fy, s)| {
            *fy < f && pace(arm, velocity_max, s) <= pace_bound && check(s, bound)
        })
    };
    for _ in 0..SHORTEN_ROUNDS {
        if delta < step / 16.0 {
            break;
        }
        let grad: Vec<Vec<f64>> = (0..interior).map(|k| gradient(&x, f, k)).collect();
        let largest = grad.iter().flatten().fold(0.0f64, |m, g| m.max(g.abs()));
        if largest == 0.0 {
            break;
        }
        loop {
            let mut y = x.clone();
            for (k, g) in grad.iter().enumerate() {
                for (j, gj) in g.iter().enumerate() {
                    y[k + 1][j] -= delta * gj / largest;
                }
            }
            if let Some((fy, s)) = accepts(&y, f) {
                (x, f, best) = (y, fy, s);
                delta *= 1.5;
                break;
            }
            delta *= 0.5;
            if delta < step / 16.0 {
                break;
            }
        }
    }
    // Then one waypoint at a time: where the path passes an obstacle, a step
    // of every point at once is rejected for the one that would touch it,
    // while the others could still shorten the path.
    let mut deltas = vec![delta.max(step / 2.0); interior];
    for _ in 0..LOCAL_ROUNDS {
        let mut moved = false;
        for k in 0..interior {
            if deltas[k] < step / 16.0 {
                continue;
            }
            let g = gradient(&x, f, k);
            let largest = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if largest == 0.0 {
                continue;
            }
            let mut y = x.clone();
            for (v, gj) in y[k + 1].iter_mut().zip(&g) {
                *v -= deltas[k] * gj / largest;
            }
            if let Some((fy, s)) = accepts(&y, f) {
                (x, f, best) = (y, fy, s);
                deltas[k] *= 1.5;
                moved = true;
            } else {
                deltas[k] *= 0.5;
            }
        }
        if !moved && deltas.iter().all(|d| *d < step / 16.0) {
            break;
        }
    }
    // The densified spline is verified but not always shorter than the one
    // it came from: keep the shorter effector path.
    if pulled || effector_length(arm, &best) < effector_length(arm, &spline) {
        (x, best)
    } else {
        (points, spline)
    }
}
