//! Trajectories along a planned path (section 4.3, eq. 54-59): the path as a
//! C2 cubic spline q(s) (eq. 54), the dynamics reduced to the phase plane
//! (eq. 56), and the time-optimal and energy-optimal motions in it under the
//! joints' torque (and velocity) limits.
//!
//! Along q(s), with μ = ṡ and x = μ², q' = q_s μ and q'' = q_s ṡ̇ + q_ss μ², so
//! each joint's torque is (eq. 56)
//!   u_i = a_i(s) s̈ + b_i(s) x + r_i(s) √x + g_i(s),
//! a = M q_s, b = M q_ss + N(q, q_s) q_s, r = R q_s, g = G(q), and
//! |u_i| ≤ u_max,i bounds s̈ at every (s, x) to an interval [α, β].
//!
//! - `time`: the phase-plane method of Bobrow (1985) and Shin and McKay
//!   (1985) on a grid of `K` segments of s, with s̈ constant on each: the
//!   maximum velocity curve x ≤ MVC(s) (where α ≤ β, and the joint velocity
//!   limits), then maximal deceleration backward from rest at the end, then
//!   maximal acceleration forward from rest at the start, each bounded by the
//!   one before. The torques are met at each segment's start.
//!
//! The motion between grid points is what is executed: x = ṡ² linear in s
//! and s̈ constant on each segment, the last sample included in the last
//! segment. Both criteria check it on [`DENSE`] points per segment (both
//! ends included) with the exact inverse dynamics (eq. 56's coefficients
//! there, [`Arm::path_coefficients_into`]); the time-optimal grid is first
//! refined where that motion is far over a limit or slow ([`SPLIT_OVER`],
//! [`EVEN_TIME_GATE`]); then, where a torque or a joint speed exceeds its
//! limit, the limits at the segment's grid points are tightened by the
//! excess and the profile made again, until every dense point keeps to
//! every limit within [`LIMIT_TOLERANCE`]. The worst ratios are the
//! trajectory's `max_limit_ratio` and `max_velocity_ratio`.
//! - `energy`: dynamic programming over (s, μ) (eq. 58-59) minimising
//!   ∫ (Σ_i (u_i/u_max,i)² + w) dt, with the time weight w =
//!   [`ENERGY_TIME_WEIGHT`] so that the optimum is finite.

use super::dynamics::Arm;
use crate::cell::Criterion;

/// Segments of s in the time-optimal grid.
pub const TIME_GRID: usize = 400;
/// The time-optimal grid has at least this many segments per knot interval
/// of the spline ([`time_segments`]).
pub const SEGMENTS_PER_INTERVAL: usize = 40;
/// Segments of s and levels of μ in the energy-optimal grid.
pub const ENERGY_GRID: (usize, usize) = (100, 60);
/// The time weight w of the energy criterion: a second of motion costs as
/// much as one joint at its full torque for that second.
pub const ENERGY_TIME_WEIGHT: f64 = 1.0;
/// Intervals per segment of the dense limit check: each segment is checked
/// at DENSE + 1 evenly spaced points, both ends included.
pub const DENSE: usize = 20;
/// The refinement stops when every torque and joint speed of the dense
/// check is within 1 + LIMIT_TOLERANCE of its limit.
pub const LIMIT_TOLERANCE: f64 = 1e-7;
/// At most this many rounds of tightening; the ratios reported say what
/// holds if they do not suffice.
const REFINEMENTS: usize = 40;
/// A segment of the time-optimal grid whose dense check is over a limit by
/// more than this is halved, at most [`SPLITS`] times, before the limits
/// are tightened: held constant on a shorter segment, s̈ follows the limits
/// closer, and tightening costs less time.
pub const SPLIT_OVER: f64 = 0.002;
pub const SPLITS: usize = 3;
/// A segment whose end's limits cut off more than this fraction of the s̈
/// its start's allow is halved too (at most [`SPLITS`] times).
pub const SPLIT_NARROWED: f64 = 0.1;
/// When meeting the limits at both ends of every segment makes the motion
/// slower than the same grid collocated by more than this fraction, the
/// grid is divided by time ([`EVEN_TIME_SHARE`]). The example cell's moves
/// lose 0.02-0.04 % that way and keep their grid; the moves around the
/// wall of the planning tests lose 0.2-0.5 % (at 1, 2 and 5 degrees).
pub const EVEN_TIME_GATE: f64 = 1e-3;
/// Divided by time, every segment becomes pieces no longer in time than
/// this fraction of the mean segment's: the loss gathers where the motion
/// is slow (around the minima of the maximum velocity curve, where a joint
/// at its torque limit leaves little for s̈), and a slow segment is long in
/// time. Around the wall this takes the duration from 0.34-0.50 % above
/// the brute force's to 0.04-0.08 %, on 5-8 times the samples.
pub const EVEN_TIME_SHARE: f64 = 0.2;

/// q(s): a natural cubic spline per joint through the path's configurations,
/// s the cumulative joint-space distance between them (eq. 54).
#[derive(Clone, Debug, PartialEq)]
pub struct Spline {
    knots: Vec<f64>,
    /// Per joint, the values and second derivatives at the knots.
    values: Vec<Vec<f64>>,
    second: Vec<Vec<f64>>,
}

impl Spline {
    /// Through `points` (each a configuration); repeated points are skipped.
    /// `None` for fewer than two distinct points.
    pub fn through(points: &[Vec<f64>]) -> Option<Spline> {
        let mut pts: Vec<&Vec<f64>> = Vec::new();
        for p in points {
            if pts.last().is_none_or(|l| dist(l, p) > 1e-12) {
                pts.push(p);
            }
        }
        if pts.len() < 2 {
            return None;
        }
        let n = pts[0].len();
        let mut knots = vec![0.0];
        for w in pts.windows(2) {
            let last = knots[knots.len() - 1];
            knots.push(last + dist(w[0], w[1]));
        }
        let values: Vec<Vec<f64>> = (0..n).map(|j| pts.iter().map(|p| p[j]).collect()).collect();
        let second = values.iter().map(|v| natural_second(&knots, v)).collect();
        Some(Spline {
            knots,
            values,
            second,
        })
    }

    /// The knots s_k, the cumulative joint-space distances of the points.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The exact least and greatest q_j(s) over the whole spline.
    pub fn range(&self, j: usize) -> (f64, f64) {
        (0..self.knots.len() - 1)
            .map(|k| self.interval_range(j, k))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (a, b)| {
                (lo.min(a), hi.max(b))
            })
    }

    /// The exact least and greatest q_j(s) on knot interval k: at its ends
    /// and where q_j' = 0 (the roots of a quadratic in b = (s - s_k) / h).
    pub fn interval_range(&self, j: usize, k: usize) -> (f64, f64) {
        let (v, m) = (&self.values[j], &self.second[j]);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let h = self.knots[k + 1] - self.knots[k];
        let (m0, m1) = (m[k], m[k + 1]);
        // q_j'(b) = A b² + B b + C (eval_into's q_s with a = 1 - b).
        let qa = 0.5 * h * (m1 - m0);
        let qb = h * m0;
        let qc = (v[k + 1] - v[k]) / h - h * (2.0 * m0 + m1) / 6.0;
        let mut at = |b: f64| {
            if (0.0..=1.0).contains(&b) {
                let (a, b) = (1.0 - b, b);
                let q = a * v[k]
                    + b * v[k + 1]
                    + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
                lo = lo.min(q);
                hi = hi.max(q);
            }
        };
        at(0.0);
        at(1.0);
        if qa.abs() > 1e-300 {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc >= 0.0 {
                let r = disc.sqrt();
                at((-qb + r) / (2.0 * qa));
                at((-qb - r) / (2.0 * qa));
            }
        } else if qb.abs() > 1e-300 {
            at(-qc / qb);
        }
        (lo, hi)
    }

    /// s_max, the path's length in joint space.
    pub fn length(&self) -> f64 {
        self.knots[self.knots.len() - 1]
    }

    /// The index k of the knot interval [s_k, s_k+1] that holds s.
    pub fn interval(&self, s: f64) -> usize {
        let s = s.clamp(0.0, self.length());
        match self.knots.binary_search_by(|x| x.total_cmp(&s)) {
            Ok(i) => i.min(self.knots.len() - 2),
            Err(i) => i.saturating_sub(1).min(self.knots.len() - 2),
        }
    }

    /// q(s), q_s(s), q_ss(s).
    pub fn eval(&self, s: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let n = self.values.len();
        let (mut q, mut qs, mut qss) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        self.eval_into(s, &mut q, &mut qs, &mut qss);
        (q, qs, qss)
    }

    /// q(s), q_s(s), q_ss(s) written into the slices (one entry per joint).
    pub fn eval_into(&self, s: f64, q: &mut [f64], qs: &mut [f64], qss: &mut [f64]) {
        let s = s.clamp(0.0, self.length());
        let k = self.interval(s);
        let (x0, x1) = (self.knots[k], self.knots[k + 1]);
        let h = x1 - x0;
        let (a, b) = ((x1 - s) / h, (s - x0) / h);
        for (j, (v, m)) in self.values.iter().zip(&self.second).enumerate() {
            let (y0, y1, m0, m1) = (v[k], v[k + 1], m[k], m[k + 1]);
            q[j] = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
            qs[j] = (y1 - y0) / h - (3.0 * a * a - 1.0) / 6.0 * h * m0
                + (3.0 * b * b - 1.0) / 6.0 * h * m1;
            qss[j] = a * m0 + b * m1;
        }
    }
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The second derivatives of the natural cubic spline through (t, y): the
/// tridiagonal system, by the Thomas algorithm.
fn natural_second(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    let mut c = vec![0.0; n];
    let mut d = vec![0.0; n];
    for i in 1..n - 1 {
        let (h0, h1) = (t[i] - t[i - 1], t[i + 1] - t[i]);
        let rhs = 6.0 * ((y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0);
        let diag = 2.0 * (h0 + h1) - h0 * c[i - 1];
        c[i] = h1 / diag;
        d[i] = (rhs - h0 * d[i - 1]) / diag;
    }
    for i in (1..n - 1).rev() {
        m[i] = d[i] - c[i] * m[i + 1];
    }
    m
}

/// The phase-plane coefficients of eq. 56 at one s, per joint.
#[derive(Clone, Debug, PartialEq)]
struct Point {
    a: Vec<f64>,
    b: Vec<f64>,
    r: Vec<f64>,
    g: Vec<f64>,
    /// The largest x the joint velocity limits allow.
    x_velocity: f64,
}

/// A path the arm cannot follow within its torque limits (E5001).
#[derive(Clone, Debug, PartialEq)]
pub struct Infeasible {
    /// 0-based joint index.
    pub joint: usize,
    pub s: f64,
    pub q: Vec<f64>,
    /// The torque the joint would need at rest there (N m) and its limit.
    pub needed: f64,
    pub limit: f64,
}

/// One sample of a trajectory's time history.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sample {
    pub t: f64,
    pub s: f64,
    pub sdot: f64,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    pub torque: Vec<f64>,
}

/// A motion along a path.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Trajectory {
    pub criterion: Criterion,
    /// Seconds.
    pub duration: f64,
    /// ∫ Σ_i (u_i / u_max,i)² dt (s): the effort, without the time weight.
    pub energy: f64,
    /// ∫ Σ_i |u_i q̇_i| dt (J): the mechanical work the motors deliver,
    /// braking counted too. Unlike the effort, it does not change with the
    /// torque limits for the same motion.
    pub work: f64,
    /// ∫ Σ_i R_i (u_i / k_t,i)² dt (J): the motors' copper losses, over the
    /// joints whose motor constants the cell gives; `None` if it gives none.
    pub copper: Option<f64>,
    /// The largest |u_i| / u_max,i over the dense check of the executed
    /// motion ([`DENSE`] points per segment, exact inverse dynamics).
    pub max_limit_ratio: f64,
    /// The largest |q̇_i| / q̇_max,i over the same points (0 where no joint
    /// has a velocity limit).
    pub max_velocity_ratio: f64,
    pub samples: Vec<Sample>,
}

impl Trajectory {
    /// The trajectory through `samples`, its work and copper losses computed
    /// from them; `copper` is R / k_t² per joint ([`Arm::copper`]), `ratios`
    /// the dense check's (torque, velocity) ratios.
    pub fn new(
        criterion: Criterion,
        duration: f64,
        energy: f64,
        samples: Vec<Sample>,
        copper: &[Option<f64>],
        ratios: (f64, f64),
    ) -> Self {
        Trajectory {
            criterion,
            duration,
            energy,
            work: work(&samples),
            copper: copper_losses(&samples, copper),
            max_limit_ratio: ratios.0,
            max_velocity_ratio: ratios.1,
            samples,
        }
    }

    /// The energy the motors draw for the motion (J): the mechanical work
    /// plus the copper losses where the cell gives motor constants.
    pub fn energy_j(&self) -> f64 {
        self.work + self.copper.unwrap_or(0.0)
    }
}

/// The copper losses of a motion, ∫ Σ_i R_i (u_i / k_t,i)² dt (J), over the
/// joints with motor constants (`copper[i]` = R_i / k_t,i²): the current of
/// a joint torque u is u / k_t, and its winding dissipates R i². The
/// trapezoid rule over the samples, as for [`work`]; `None` if no joint has
/// constants.
fn copper_losses(samples: &[Sample], copper: &[Option<f64>]) -> Option<f64> {
    if copper.iter().all(Option::is_none) {
        return None;
    }
    Some(integral(samples, |s| {
        s.torque
            .iter()
            .zip(copper)
            .filter_map(|(u, c)| c.map(|c| c * u * u))
            .sum()
    }))
}

/// The mechanical work of a motion, ∫ Σ_i |u_i q̇_i| dt (J): what the joints'
/// motors deliver, braking counted as work too (none of it is recovered).
/// The trapezoid rule over the samples.
fn work(samples: &[Sample]) -> f64 {
    integral(samples, |s| {
        s.torque.iter().zip(&s.qd).map(|(u, v)| (u * v).abs()).sum()
    })
}

/// ∫ power dt over the samples (J, for a power in W), by the trapezoid rule.
fn integral(samples: &[Sample], power: impl Fn(&Sample) -> f64) -> f64 {
    samples
        .windows(2)
        .map(|w| 0.5 * (power(&w[0]) + power(&w[1])) * (w[1].t - w[0].t))
        // (A fold from +0: an empty sum of floats is -0.)
        .fold(0.0, |total, step| total + step)
}

/// The phase-plane coefficients of eq. 56 at a point of [`dense_points`]
/// (its q_s, a, b, g).
fn point(arm: &Arm, at: &[f64]) -> Point {
    let n = arm.joints();
    let (qs, rest) = at.split_at(n);
    let (a, rest) = rest.split_at(n);
    let (b, g) = rest.split_at(n);
    let r: Vec<f64> = qs.iter().zip(&arm.friction).map(|(v, f)| v * f).collect();
    let mut x_velocity = f64::INFINITY;
    for (v, limit) in qs.iter().zip(&arm.velocity_max) {
        if let Some(limit) = limit
            && v.abs() > 1e-12
        {
            x_velocity = x_velocity.min((limit / v).powi(2));
        }
    }
    Point {
        a: a.to_vec(),
        b: b.to_vec(),
        r,
        g: g.to_vec(),
        x_velocity,
    }
}

/// Per dense point of segment [a, b] ([`DENSE`] + 1 evenly spaced, both
/// ends included): q_s and the coefficients a, b, g of eq. 56, `n` values
/// each, so that the dense check's torques are U = a s̈ + b x + R q_s √x + g.
/// `first`, if given, is the point at a already (the previous segment's
/// last: the same evaluation at the same s).
fn dense_points(arm: &Arm, spline: &Spline, a: f64, b: f64, first: Option<&[f64]>) -> Vec<f64> {
    let n = arm.joints();
    let mut out = vec![0.0; (DENSE + 1) * DENSE_VALUES * n];
    let (mut q, mut qss) = (vec![0.0; n], vec![0.0; n]);
    for (j, chunk) in out.chunks_exact_mut(DENSE_VALUES * n).enumerate() {
        if let Some(first) = first.filter(|_| j == 0) {
            chunk.copy_from_slice(first);
            continue;
        }
        let (qs, rest) = chunk.split_at_mut(n);
        let (ca, rest) = rest.split_at_mut(n);
        let (cb, cg) = rest.split_at_mut(n);
        let at = if j == DENSE {
            b
        } else {
            a + (b - a) * j as f64 / DENSE as f64
        };
        spline.eval_into(at, &mut q, qs, &mut qss);
        arm.path_coefficients_into(&q, qs, &qss, [ca, cb, cg]);
    }
    out
}

/// The first and the last point of a segment's [`dense_points`].
fn ends<'d>(arm: &Arm, dense: &'d [f64]) -> (&'d [f64], &'d [f64]) {
    let size = DENSE_VALUES * arm.joints();
    (&dense[..size], &dense[DENSE * size..])
}

/// The values [`dense_points`] keeps per point and joint.
const DENSE_VALUES: usize = 4;

struct Plane<'a> {
    arm: &'a Arm,
    spline: &'a Spline,
    /// The grid's s values: evenly spaced, then halved where the dense
    /// check asks for it ([`SPLIT_OVER`]) and divided by time where the
    /// motion is slow ([`EVEN_TIME_GATE`]).
    s: Vec<f64>,
    /// The length of the even grid's segments.
    ds: f64,
    points: Vec<Point>,
    /// Per grid point, the fraction of the torque limits its bounds use
    /// (1 until the dense check tightens it).
    scale: Vec<f64>,
    /// Per grid point, the fraction of the velocity limit's x it allows.
    x_scale: Vec<f64>,
    /// Per segment, q_s and the coefficients a, b, g at its DENSE + 1
    /// points ([`dense_points`]).
    dense: Vec<Vec<f64>>,
}

/// The state of a time-optimal pass, kept so that the next one, after a
/// few points were tightened, recomputes only what they change.
struct TimePass {
    mvc: Vec<f64>,
    back: Vec<f64>,
    x: Vec<f64>,
    /// Per segment, the fraction of the s̈ its start's limits allow that
    /// its end's cut off at the profile's x: where it is large, s̈ held
    /// constant is far from what the limits allow along the segment.
    narrowed: Vec<f64>,
}

/// The dense check of one segment: the worst torque and velocity ratios,
/// and whether the worst torque lies in the segment's second half.
#[derive(Clone, Copy, Debug)]
struct SegmentCheck {
    torque: f64,
    velocity: f64,
    late: bool,
}

impl<'a> Plane<'a> {
    fn new(arm: &'a Arm, spline: &'a Spline, segments: usize) -> Plane<'a> {
        let ds = spline.length() / segments as f64;
        let s: Vec<f64> = (0..=segments).map(|k| k as f64 * ds).collect();
        // Each segment starts where the one before ends; the grid points'
        // coefficients are the segments' ends.
        let mut dense: Vec<Vec<f64>> = Vec::with_capacity(segments);
        for w in s.windows(2) {
            let first = dense.last().map(|d| ends(arm, d).1);
            let next = dense_points(arm, spline, w[0], w[1], first);
            dense.push(next);
        }
        let points = dense
            .iter()
            .map(|d| point(arm, ends(arm, d).0))
            .chain(dense.last().map(|d| point(arm, ends(arm, d).1)))
            .collect();
        Plane {
            arm,
            spline,
            s,
            ds,
            points,
            scale: vec![1.0; segments + 1],
            x_scale: vec![1.0; segments + 1],
            dense,
        }
    }

    /// Divides segment k into `pieces[k]` equal segments (1: kept), every
    /// new grid point's limits the cell's.
    fn subdivide(&mut self, pieces: &[usize]) {
        let (arm, spline) = (self.arm, self.spline);
        let total: usize = pieces.iter().sum();
        let mut s = Vec::with_capacity(total + 1);
        let mut points = Vec::with_capacity(total + 1);
        let mut scale = Vec::with_capacity(total + 1);
        let mut x_scale = Vec::with_capacity(total + 1);
        let mut dense = Vec::with_capacity(total);
        let old_dense = std::mem::take(&mut self.dense);
        let mut old_points = std::mem::take(&mut self.points).into_iter();
        for (k, d) in old_dense.into_iter().enumerate() {
            // The segment's start keeps its point and limits.
            s.push(self.s[k]);
            points.push(old_points.next().expect("a point per segment start"));
            scale.push(self.scale[k]);
            x_scale.push(self.x_scale[k]);
            let m = pieces[k].max(1);
            if m == 1 {
                dense.push(d);
                continue;
            }
            let (a, b) = (self.s[k], self.s[k + 1]);
            let mut first = ends(arm, &d).0.to_vec();
            // The i-th division point (a halved segment's middle as
            // (a + b) / 2).
            let at = |i: usize| match i {
                0 => a,
                i if i == m => b,
                i if 2 * i == m => 0.5 * (a + b),
                i => a + (b - a) * i as f64 / m as f64,
            };
            for i in 0..m {
                let (lo, hi) = (at(i), at(i + 1));
                let next = if i + 1 == m {
                    let mut last = dense_points(arm, spline, lo, hi, Some(&first));
                    // The end is the old segment's, evaluated at the same s.
                    let size = DENSE_VALUES * arm.joints();
                    last[DENSE * size..].copy_from_slice(ends(arm, &d).1);
                    last
                } else {
                    dense_points(arm, spline, lo, hi, Some(&first))
                };
                if i > 0 {
                    s.push(lo);
                    points.push(point(arm, ends(arm, &next).0));
                    scale.push(1.0);
                    x_scale.push(1.0);
                }
                first = ends(arm, &next).1.to_vec();
                dense.push(next);
            }
        }
        s.push(self.s[self.s.len() - 1]);
        points.push(old_points.next().expect("the last grid point"));
        scale.push(self.scale[self.scale.len() - 1]);
        x_scale.push(self.x_scale[self.x_scale.len() - 1]);
        self.s = s;
        self.points = points;
        self.scale = scale;
        self.x_scale = x_scale;
        self.dense = dense;
    }

    /// Each segment's time on the profile x: x = ṡ² linear in s, so
    /// Δt = 2 Δs / (√x_k + √x_{k+1}).
    fn segment_times(&self, x: &[f64]) -> Vec<f64> {
        x.windows(2)
            .zip(self.s.windows(2))
            .map(|(x, s)| {
                let speeds = x[0].max(0.0).sqrt() + x[1].max(0.0).sqrt();
                if speeds > 0.0 {
                    2.0 * (s[1] - s[0]) / speeds
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// The dense check of segment k with x = x0 at its start and x1 at its
    /// end: the torques by the exact inverse dynamics (eq. 56's coefficients
    /// at each point) and the joint speeds at its DENSE + 1 points, against
    /// the limits (unscaled).
    fn check_segment(&self, k: usize, x0: f64, x1: f64) -> SegmentCheck {
        let n = self.arm.joints();
        let sdd = (x1 - x0) / (2.0 * (self.s[k + 1] - self.s[k]));
        let mut worst = SegmentCheck {
            torque: 0.0,
            velocity: 0.0,
            late: false,
        };
        for (j, at) in self.dense[k].chunks_exact(DENSE_VALUES * n).enumerate() {
            let (qs, rest) = at.split_at(n);
            let (ca, rest) = rest.split_at(n);
            let (cb, cg) = rest.split_at(n);
            let x = (x0 + (x1 - x0) * j as f64 / DENSE as f64).max(0.0);
            let mu = x.sqrt();
            for i in 0..n {
                let qd = qs[i] * mu;
                let u = ca[i] * sdd + cb[i] * x + self.arm.friction[i] * qd + cg[i];
                let r = u.abs() / self.arm.torque_max[i];
                if r > worst.torque {
                    worst.torque = r;
                    worst.late = 2 * j > DENSE;
                }
                if let Some(v) = self.arm.velocity_max[i] {
                    worst.velocity = worst.velocity.max(qd.abs() / v);
                }
            }
        }
        worst
    }

    /// The dense check of every segment of the profile x; segments whose
    /// ends are as in `prev` keep its result.
    fn check(&self, x: &[f64], prev: Option<(&[f64], &[SegmentCheck])>) -> Vec<SegmentCheck> {
        (0..x.len() - 1)
            .map(|k| match prev {
                Some((px, pc)) if px[k] == x[k] && px[k + 1] == x[k + 1] => pc[k],
                _ => self.check_segment(k, x[k], x[k + 1]),
            })
            .collect()
    }

    /// Tightens the limits at the grid points of the segments `checks`
    /// finds over a limit by the excess (a torque over at the segment's end
    /// tightens its end too; a speed, both ends), marking them in `changed`.
    /// Whether any was tightened and every tightened limit stays above a
    /// quarter of the cell's (below, refining cannot help: the grid is too
    /// coarse for the path).
    fn tighten(&mut self, checks: &[SegmentCheck], changed: &mut [bool]) -> bool {
        changed.fill(false);
        let over = 1.0 + LIMIT_TOLERANCE;
        let mut any = false;
        for (k, c) in checks.iter().enumerate() {
            if c.torque > over {
                let f = 1.0 / (c.torque * over);
                self.scale[k] *= f;
                changed[k] = true;
                if c.late {
                    self.scale[k + 1] *= f;
                    changed[k + 1] = true;
                }
                any = true;
            }
            if c.velocity > over {
                let f = 1.0 / (c.velocity * over).powi(2);
                self.x_scale[k] *= f;
                self.x_scale[k + 1] *= f;
                changed[k] = true;
                changed[k + 1] = true;
                any = true;
            }
        }
        any && self.scale.iter().chain(&self.x_scale).all(|&f| f > 0.25)
    }

    /// The admissible s̈ at grid point k and x, or `None` if there is none;
    /// the joint that cannot be satisfied, if one alone cannot.
    fn bounds(&self, k: usize, x: f64) -> Result<(f64, f64), Option<usize>> {
        let p = &self.points[k];
        if x > p.x_velocity * self.x_scale[k] * (1.0 + 1e-9) {
            return Err(None);
        }
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for i in 0..p.a.len() {
            let u = self.arm.torque_max[i] * self.scale[k];
            let rest = p.b[i] * x + p.r[i] * x.max(0.0).sqrt() + p.g[i];
            let a = p.a[i];
            if a.abs() < 1e-9 {
                if rest.abs() > u {
                    return Err(Some(i));
                }
                continue;
            }
            let (l, h) = ((-u - rest) / a, (u - rest) / a);
            let (l, h) = if a > 0.0 { (l, h) } else { (h, l) };
            lo = lo.max(l);
            hi = hi.min(h);
        }
        if lo <= hi { Ok((lo, hi)) } else { Err(None) }
    }

    /// The largest x ≤ `cap` at point k for which `ok` holds, assuming it
    /// holds below and not above some x (bisection); `None` if not even at 0.
    fn largest(&self, cap: f64, ok: impl Fn(f64) -> bool) -> Option<f64> {
        if !ok(0.0) {
            return None;
        }
        if ok(cap) {
            return Some(cap);
        }
        let (mut lo, mut hi) = (0.0, cap);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if ok(mid) { lo = mid } else { hi = mid }
        }
        Some(lo)
    }

    fn infeasible(&self, k: usize, joint: Option<usize>) -> Infeasible {
        let p = &self.points[k];
        // The joint whose gravity torque is nearest its limit, if none alone failed.
        let joint = joint.unwrap_or_else(|| {
            (0..p.g.len())
                .max_by(|&i, &j| {
                    (p.g[i].abs() / self.arm.torque_max[i])
                        .total_cmp(&(p.g[j].abs() / self.arm.torque_max[j]))
                })
                .unwrap_or(0)
        });
        let s = self.s[k];
        Infeasible {
            joint,
            s,
            q: self.spline.eval(s).0,
            needed: p.g[joint].abs(),
            limit: self.arm.torque_max[joint],
        }
    }

    /// The maximum velocity curve's x at point k.
    fn mvc_at(&self, k: usize) -> Result<f64, Infeasible> {
        // Above any speed the arm can reach in reality: 100 rad/s along s.
        let cap: f64 = 1e4;
        if let Err(joint) = self.bounds(k, 0.0) {
            return Err(self.infeasible(k, joint));
        }
        let cap = cap.min(self.points[k].x_velocity * self.x_scale[k]);
        self.largest(cap, |x| self.bounds(k, x).is_ok())
            .ok_or_else(|| self.infeasible(k, None))
    }

    /// The maximum velocity curve: the largest x at each point.
    fn mvc(&self) -> Result<Vec<f64>, Infeasible> {
        (0..self.points.len()).map(|k| self.mvc_at(k)).collect()
    }

    /// Time-optimal x at every grid point, collocated: the limits (as
    /// scaled) met at the grid points. With `prev`, the pass before the
    /// points `changed` were tightened: what they cannot change is kept.
    ///
    /// With `ends`, each segment's s̈ also meets the limits at the
    /// segment's end, where x has changed by 2 Δs s̈ ([`Plane::end_bounds`]):
    /// what is left between the ends is of second order in Δs.
    fn time_pass(
        &self,
        prev: Option<&TimePass>,
        changed: &[bool],
        ends: bool,
    ) -> Result<TimePass, Infeasible> {
        let last = self.points.len() - 1;
        let kept = |k: usize| prev.filter(|_| !changed[k]);
        // Segment k's bounds also depend on point k + 1 with `ends`.
        let kept_segment = |k: usize| prev.filter(|_| !(changed[k] || ends && changed[k + 1]));
        // The bounds of segment k at x, its end's limits included with `ends`
        // (x' the end's x the s̈ chosen gives, for its friction).
        let segment = |k: usize, x: f64, lo: f64, hi: f64, toward_lo: bool| -> Option<(f64, f64)> {
            if !ends {
                return Some((lo, hi));
            }
            let two_ds = 2.0 * (self.s[k + 1] - self.s[k]);
            let (mut l, mut h) = (lo, hi);
            for _ in 0..3 {
                let x_end = (x + two_ds * if toward_lo { l } else { h }).max(0.0);
                let (el, eh) = self.end_bounds(k, x, x_end)?;
                l = lo.max(el);
                h = hi.min(eh);
            }
            Some((l, h))
        };
        let mvc = (0..=last)
            .map(|k| match kept(k) {
                Some(p) => Ok(p.mvc[k]),
                None => self.mvc_at(k),
            })
            .collect::<Result<Vec<f64>, Infeasible>>()?;
        // Backward: the fastest x from which the rest of the path can stop.
        let mut back = vec![0.0; last + 1];
        for k in (0..last).rev() {
            let two_ds = 2.0 * (self.s[k + 1] - self.s[k]);
            let next = back[k + 1];
            if let Some(p) = kept_segment(k).filter(|p| p.back[k + 1] == next) {
                back[k] = p.back[k];
                continue;
            }
            let fits = |x: f64| match self.bounds(k, x) {
                Ok((lo, hi)) => match segment(k, x, lo, hi, true) {
                    Some((lo, hi)) => {
                        lo <= hi
                            && x + two_ds * lo <= next * (1.0 + 1e-12) + 1e-15
                            && x + two_ds * hi >= 0.0
                    }
                    None => false,
                },
                Err(_) => false,
            };
            back[k] = self
                .largest(mvc[k], fits)
                .ok_or_else(|| self.infeasible(k, None))?;
        }
        // Forward: accelerate as hard as allowed, below the backward curve.
        let mut x = vec![0.0; last + 1];
        let mut narrowed = vec![0.0; last];
        for k in 0..last {
            if let Some(p) =
                kept_segment(k).filter(|p| p.x[k] == x[k] && p.back[k + 1] == back[k + 1])
            {
                x[k + 1] = p.x[k + 1];
                narrowed[k] = p.narrowed[k];
                continue;
            }
            let two_ds = 2.0 * (self.s[k + 1] - self.s[k]);
            let (lo, hi) = self.bounds(k, x[k]).map_err(|j| self.infeasible(k, j))?;
            // Where the end's limits leave no s̈ (rounding, or the grid),
            // the start's: the dense check finds what that costs.
            let (l, h) = segment(k, x[k], lo, hi, false)
                .filter(|(l, h)| l <= h)
                .unwrap_or((lo, hi));
            narrowed[k] = ((hi - h) + (l - lo)) / (hi - lo).max(1e-12);
            let (lo, hi) = (l, h);
            let next = (x[k] + two_ds * hi).min(back[k + 1]);
            // Held on the backward curve where rounding (or the grid) puts
            // even the hardest deceleration a hair above it: above it lies
            // the maximum velocity curve, where no torque is admissible.
            x[k + 1] = next.max((x[k] + two_ds * lo).max(0.0)).min(back[k + 1]);
        }
        x[last] = 0.0;
        Ok(TimePass {
            mvc,
            back,
            x,
            narrowed,
        })
    }

    /// The s̈ that keep segment k within the (scaled) limits at its end,
    /// from x at its start: there x' = x + 2 Δs s̈, so each torque is
    /// (a + 2 Δs b) s̈ + b x + r √x' + g with the end's coefficients, the
    /// friction's √x' taken at `x_end`. `None` if a joint whose torque does
    /// not depend on s̈ is over its limit.
    fn end_bounds(&self, k: usize, x: f64, x_end: f64) -> Option<(f64, f64)> {
        let p = &self.points[k + 1];
        let two_ds = 2.0 * (self.s[k + 1] - self.s[k]);
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for i in 0..p.a.len() {
            let u = self.arm.torque_max[i] * self.scale[k + 1];
            let rest = p.b[i] * x + p.r[i] * x_end.sqrt() + p.g[i];
            let a = p.a[i] + two_ds * p.b[i];
            if a.abs() < 1e-9 {
                if rest.abs() > u {
                    return None;
                }
                continue;
            }
            let (l, h) = ((-u - rest) / a, (u - rest) / a);
            let (l, h) = if a > 0.0 { (l, h) } else { (h, l) };
            lo = lo.max(l);
            hi = hi.min(h);
        }
        Some((lo, hi))
    }

    /// Time-optimal x at every grid point, refined until the dense check
    /// holds; with the check's worst (torque, velocity) ratios.
    fn time_optimal(&mut self) -> Result<(Vec<f64>, (f64, f64)), Infeasible> {
        let mut pass = self.time_pass(None, &vec![false; self.points.len()], true)?;
        let mut checks = self.check(&pass.x, None);
        // First halve the segments far over a limit, so that the motion
        // follows the limits closely there, then tighten.
        for _ in 0..SPLITS {
            let over: Vec<usize> = (0..checks.len())
                .filter(|&k| {
                    (checks[k].torque.max(checks[k].velocity) > 1.0 + SPLIT_OVER
                        || pass.narrowed[k] > SPLIT_NARROWED)
                        && self.s[k + 1] - self.s[k] > self.ds / 2f64.powi(SPLITS as i32) * 1.5
                })
                .collect();
            if over.is_empty() {
                break;
            }
            let mut pieces = vec![1; checks.len()];
            for &k in &over {
                pieces[k] = 2;
            }
            self.subdivide(&pieces);
            pass = self.time_pass(None, &vec![false; self.points.len()], true)?;
            checks = self.check(&pass.x, None);
        }
        // Where the end constraint costs more than EVEN_TIME_GATE against the
        // same grid collocated, divide the grid by time.
        let collocated = self.time_pass(None, &vec![false; self.points.len()], false)?;
        let (with_ends, without) = (
            self.segment_times(&pass.x),
            self.segment_times(&collocated.x),
        );
        let total: f64 = with_ends.iter().sum();
        let cost: f64 = with_ends
            .iter()
            .zip(&without)
            .map(|(a, b)| (a - b).max(0.0))
            .sum();
        if cost > EVEN_TIME_GATE * total {
            let piece = EVEN_TIME_SHARE * total / with_ends.len() as f64;
            let pieces: Vec<usize> = with_ends
                .iter()
                .map(|t| (t / piece).ceil().max(1.0) as usize)
                .collect();
            self.subdivide(&pieces);
            pass = self.time_pass(None, &vec![false; self.points.len()], true)?;
            checks = self.check(&pass.x, None);
        }
        let mut changed = vec![false; self.points.len()];
        for _ in 0..REFINEMENTS {
            if !self.tighten(&checks, &mut changed) {
                break;
            }
            let next = self.time_pass(Some(&pass), &changed, true)?;
            checks = self.check(&next.x, Some((&pass.x, &checks)));
            pass = next;
        }
        Ok((pass.x, worst(&checks)))
    }

    /// The effort rate Σ (u_i / u_max,i)² and feasibility at point k with
    /// x and s̈.
    fn effort(&self, k: usize, x: f64, sdd: f64) -> Option<f64> {
        let p = &self.points[k];
        if x > p.x_velocity * self.x_scale[k] * (1.0 + 1e-9) {
            return None;
        }
        let mut e = 0.0;
        for i in 0..p.a.len() {
            let u = p.a[i] * sdd + p.b[i] * x + p.r[i] * x.max(0.0).sqrt() + p.g[i];
            let limit = self.arm.torque_max[i];
            if u.abs() > limit * self.scale[k] * (1.0 + 1e-9) {
                return None;
            }
            e += (u / limit).powi(2);
        }
        Some(e)
    }

    /// Energy-optimal x at every grid point, refined until the dense check
    /// holds (the dynamic programme made again after each tightening); with
    /// the check's worst ratios. Where the grid is too coarse for the
    /// energy optimum, the time-optimal motion is the one that exists.
    fn energy_optimal(&mut self, levels: usize) -> Result<(Vec<f64>, (f64, f64)), Infeasible> {
        let Some(mut x) = self.energy_pass(levels)? else {
            return self.time_optimal();
        };
        let mut checks = self.check(&x, None);
        let mut changed = vec![false; self.points.len()];
        for _ in 0..REFINEMENTS {
            if !self.tighten(&checks, &mut changed) {
                break;
            }
            match self.energy_pass(levels)? {
                Some(next) => {
                    checks = self.check(&next, Some((&x, &checks)));
                    x = next;
                }
                // Tightened until the grid cannot follow the path: the
                // time optimum under the limits as tightened.
                None => return self.time_optimal(),
            }
        }
        let ratios = worst(&checks);
        if ratios.0.max(ratios.1) > 1.0 + LIMIT_TOLERANCE {
            // The refinement gave up (a limit tightened below a quarter)
            // and the energy optimum still breaks a limit: the time
            // optimum, whose segments are split too, is the motion that
            // keeps to them (the wall scene's energy move at 1 degree),
            // refined from the cell's own limits.
            self.scale.fill(1.0);
            self.x_scale.fill(1.0);
            return self.time_optimal();
        }
        Ok((x, ratios))
    }

    /// Energy-optimal x at every grid point: dynamic programming over μ;
    /// `None` if no motion on the grid keeps to the limits.
    fn energy_pass(&self, levels: usize) -> Result<Option<Vec<f64>>, Infeasible> {
        let mvc = self.mvc()?;
        let last = self.points.len() - 1;
        let top = mvc.iter().fold(0.0f64, |m, &x| m.max(x)).sqrt();
        let mu: Vec<f64> = (0..=levels)
            .map(|l| top * l as f64 / levels as f64)
            .collect();
        let inf = f64::INFINITY;
        // cost[k][l]: the least cost from (s_k, μ_l) to rest at the end.
        let mut cost = vec![vec![inf; levels + 1]; last + 1];
        let mut choice = vec![vec![0usize; levels + 1]; last + 1];
        cost[last][0] = 0.0;
        for k in (0..last).rev() {
            for (la, &ma) in mu.iter().enumerate() {
                if ma * ma > mvc[k] * (1.0 + 1e-9) || (k == 0 && la != 0) {
                    continue;
                }
                for (lb, &mb) in mu.iter().enumerate() {
                    let rest = cost[k + 1][lb];
                    if !rest.is_finite() || ma + mb <= 0.0 {
                        continue;
                    }
                    let ds = self.s[k + 1] - self.s[k];
                    let dt = 2.0 * ds / (ma + mb);
                    let sdd = (mb * mb - ma * ma) / (2.0 * ds);
                    let Some(e) = self.effort(k, ma * ma, sdd) else {
                        continue;
                    };
                    let c = rest + (e + ENERGY_TIME_WEIGHT) * dt;
                    if c < cost[k][la] {
                        cost[k][la] = c;
                        choice[k][la] = lb;
                    }
                }
            }
        }
        if !cost[0][0].is_finite() {
            // The grid is too coarse to follow the path: the time-optimal
            // motion is the one that exists.
            return Ok(None);
        }
        let mut x = vec![0.0; last + 1];
        let mut l = 0;
        for k in 0..last {
            l = choice[k][l];
            x[k + 1] = mu[l] * mu[l];
        }
        Ok(Some(x))
    }

    /// The trajectory through the grid's x values, whose dense check found
    /// `ratios`.
    fn trajectory(&self, x: &[f64], criterion: Criterion, ratios: (f64, f64)) -> Trajectory {
        let mut t = 0.0;
        let mut energy = 0.0;
        let mut samples = Vec::with_capacity(x.len());
        for k in 0..x.len() {
            // The last sample ends the last segment, with its s̈.
            let seg = k.min(x.len() - 2);
            let sdd = (x[seg + 1] - x[seg]) / (2.0 * (self.s[seg + 1] - self.s[seg]));
            let s = self.s[k];
            let (q, qs, qss) = self.spline.eval(s);
            let mu = x[k].max(0.0).sqrt();
            let qd: Vec<f64> = qs.iter().map(|v| v * mu).collect();
            let qdd: Vec<f64> = qs
                .iter()
                .zip(&qss)
                .map(|(a, b)| a * sdd + b * mu * mu)
                .collect();
            // The inverse dynamics along the path (eq. 56): the coefficients
            // at this point give M q'' + N q' + R q' + G without evaluating
            // M and N again.
            let p = &self.points[k];
            let torque: Vec<f64> = (0..p.a.len())
                .map(|i| p.a[i] * sdd + p.b[i] * mu * mu + p.r[i] * mu + p.g[i])
                .collect();
            // The effort of the segment that starts here, if one does.
            let step = x.get(k + 1).map(|next| {
                let dt = 2.0 * (self.s[k + 1] - s) / (mu + next.max(0.0).sqrt());
                let e: f64 = torque
                    .iter()
                    .zip(&self.arm.torque_max)
                    .map(|(u, m)| (u / m).powi(2))
                    .sum();
                (e, dt)
            });
            samples.push(Sample {
                t,
                s,
                sdot: mu,
                q,
                qd,
                qdd,
                torque,
            });
            if let Some((e, dt)) = step {
                energy += e * dt;
                t += dt;
            }
        }
        Trajectory::new(criterion, t, energy, samples, &self.arm.copper, ratios)
    }
}

/// The worst (torque, velocity) ratios of a dense check.
fn worst(checks: &[SegmentCheck]) -> (f64, f64) {
    checks.iter().fold((0.0f64, 0.0f64), |(t, v), c| {
        (t.max(c.torque), v.max(c.velocity))
    })
}

/// The maximum-velocity curve of `arm` along `spline` on a grid of
/// `segments` segments: (s, ṡ_max(s)) at each grid point, the largest speed
/// along the path at which some s̈ keeps every joint within its torque and
/// velocity limits (the curve the phase-plane profile stays under). Capped
/// at 100 (ṡ² ≤ 10⁴) where no limit binds.
pub fn max_velocity_curve(
    arm: &Arm,
    spline: &Spline,
    segments: usize,
) -> Result<Vec<(f64, f64)>, Infeasible> {
    let plane = Plane::new(arm, spline, segments.max(2));
    let x = plane.mvc()?;
    Ok(x.iter()
        .enumerate()
        .map(|(k, x)| (plane.s[k], x.max(0.0).sqrt()))
        .collect())
}

/// The optimal motion of `arm` along `spline` under `criterion`, from rest
/// to rest, on the default grids.
pub fn optimal(arm: &Arm, spline: &Spline, criterion: Criterion) -> Result<Trajectory, Infeasible> {
    match criterion {
        Criterion::Time => time_optimal(arm, spline, time_segments(spline)),
        Criterion::Energy => energy_optimal(arm, spline, ENERGY_GRID.0, ENERGY_GRID.1),
    }
}

/// The segments of the time-optimal grid along `spline`: [`TIME_GRID`], or
/// [`SEGMENTS_PER_INTERVAL`] per knot interval where that is more. A path
/// that bends through many waypoints (around the wall, 20 to 35) has
/// coefficients a, b, r, g that vary within an interval, and a constant s̈
/// per segment follows the limits less closely there: 400 segments over 34
/// intervals left the duration 1.4 % above the brute force's, 40 per
/// interval 0.5 %.
pub fn time_segments(spline: &Spline) -> usize {
    TIME_GRID.max(SEGMENTS_PER_INTERVAL * (spline.knots().len() - 1))
}

/// The time-optimal motion on a grid of `segments` segments of s, refined
/// until the executed motion keeps to the limits at every dense point.
pub fn time_optimal(arm: &Arm, spline: &Spline, segments: usize) -> Result<Trajectory, Infeasible> {
    let mut plane = Plane::new(arm, spline, segments.max(2));
    let (x, ratios) = plane.time_optimal()?;
    Ok(plane.trajectory(&x, Criterion::Time, ratios))
}

/// The time-optimal motion collocated on a grid of `segments` segments,
/// unrefined: the limits met at the grid points only, as TOPP-RA and the
/// phase-plane method do. On a fine grid (40,000 segments) it is the
/// brute-force reference the refined motion's duration is measured
/// against; its ratios are its own dense check's.
pub fn time_collocated(
    arm: &Arm,
    spline: &Spline,
    segments: usize,
) -> Result<Trajectory, Infeasible> {
    let plane = Plane::new(arm, spline, segments.max(2));
    let pass = plane.time_pass(None, &vec![false; segments.max(2) + 1], false)?;
    let ratios = worst(&plane.check(&pass.x, None));
    Ok(plane.trajectory(&pass.x, Criterion::Time, ratios))
}

/// The energy-optimal motion on a grid of `segments` × `levels`.
pub fn energy_optimal(
    arm: &Arm,
    spline: &Spline,
    segments: usize,
    levels: usize,
) -> Result<Trajectory, Infeasible> {
    let mut plane = Plane::new(arm, spline, segments.max(2));
    let (x, ratios) = plane.energy_optimal(levels.max(2))?;
    Ok(plane.trajectory(&x, Criterion::Energy, ratios))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Through points on a limit and off it, a natural spline bulges past
    /// the largest value: `range` finds the bulge that 100,000 samples find,
    /// to their resolution, and never less.
    #[test]
    fn the_splines_range_is_its_cubics_extremes() {
        let points: Vec<Vec<f64>> = [0.0, 1.0, 1.0, 1.0, 0.2, -0.5]
            .iter()
            .enumerate()
            .map(|(k, &v)| vec![k as f64 * 0.3, v])
            .collect();
        let s = Spline::through(&points).expect("distinct points");
        let (lo, hi) = s.range(1);
        let (mut slo, mut shi) = (f64::INFINITY, f64::NEG_INFINITY);
        for k in 0..=100_000 {
            let q = s.eval(s.length() * f64::from(k) / 100_000.0).0[1];
            slo = slo.min(q);
            shi = shi.max(q);
        }
        assert!(hi > 1.0 + 1e-3, "the bulge: {hi}");
        assert!(hi >= shi && hi - shi < 1e-9, "{hi} {shi}");
        assert!(lo <= slo && slo - lo < 1e-9, "{lo} {slo}");
    }

    fn arm() -> Arm {
        Arm {
            base_height: 0.5,
            lengths: vec![0.7, 0.6],
            masses: vec![8.0, 5.0],
            com: vec![0.5, 0.5],
            inertia: vec![0.327, 0.15],
            rotor: vec![0.5, 0.0, 0.0],
            friction: vec![2.0, 3.0, 1.5],
            torque_max: vec![100.0, 250.0, 120.0],
            velocity_max: vec![Some(1.57), Some(1.57), Some(2.09)],
            copper: vec![None; 3],
            payload: 1.5,
        }
    }

    /// The test arm without joint velocity limits: only the torques bound
    /// its motion.
    fn torque_limited() -> Arm {
        Arm {
            velocity_max: vec![None; 3],
            ..arm()
        }
    }

    #[test]
    fn the_spline_passes_through_its_points_with_continuous_slopes() {
        let pts = vec![
            vec![0.0, 0.0],
            vec![1.0, 0.5],
            vec![1.5, 1.5],
            vec![3.0, 1.0],
        ];
        let sp = Spline::through(&pts).expect("distinct points");
        for (k, p) in pts.iter().enumerate() {
            let (q, _, _) = sp.eval(sp.knots[k]);
            assert!(dist(&q, p) < 1e-12);
        }
        let s = sp.knots[1];
        let (_, left, _) = sp.eval(s - 1e-9);
        let (_, right, _) = sp.eval(s + 1e-9);
        assert!(dist(&left, &right) < 1e-6);
    }

    /// One joint, constant inertia I and torque limit u, over θ: accelerate
    /// at u/I for half the way and brake for the other: t = 2 √(θ I / u).
    #[test]
    fn a_single_joint_meets_the_bang_bang_time() {
        let mut a = torque_limited();
        a.friction = vec![0.0; 3];
        // The base turns alone: M_00 is constant and nothing else moves.
        let (q2, q3) = (0.3, -0.6);
        let theta = 1.5;
        let sp = Spline::through(&[vec![0.0, q2, q3], vec![theta, q2, q3]]).expect("a path");
        let inertia = a.mass_matrix(&[0.0, q2, q3])[(0, 0)];
        let want = 2.0 * (theta * inertia / a.torque_max[0]).sqrt();
        let t = time_optimal(&a, &sp, TIME_GRID).expect("feasible");
        assert!(
            (t.duration - want).abs() / want < 0.005,
            "{} vs {want}",
            t.duration
        );
        // M is constant and nothing else moves: s̈ constant on a segment is
        // exact, no refining is needed, and the torque sits at its limit.
        assert!(
            (t.max_limit_ratio - 1.0).abs() < 1e-6,
            "{}",
            t.max_limit_ratio
        );
        let brute = time_collocated(&a, &sp, 40_000).expect("feasible").duration;
        assert!((brute - want).abs() / want < 1e-4, "{brute} vs {want}");
        assert!(
            (t.duration - brute).abs() / brute < 1e-3,
            "{} vs {brute}",
            t.duration
        );
    }

    /// The same swing's work: the base's torque is ±u_max over the whole
    /// angle (accelerating, then braking), and the shoulder and elbow hold
    /// still, so the motors deliver u_max θ. A motor twice as strong makes
    /// the swing faster and costs twice the joules, while the effort (here
    /// the duration, since |u| = u_max throughout) goes down.
    #[test]
    fn a_single_joint_swing_does_the_work_of_its_torque_over_the_angle() {
        let mut a = torque_limited();
        a.friction = vec![0.0; 3];
        let (q2, q3, theta) = (0.3, -0.6, 1.5);
        let sp = Spline::through(&[vec![0.0, q2, q3], vec![theta, q2, q3]]).expect("a path");
        let work = |a: &Arm| time_optimal(a, &sp, TIME_GRID).expect("feasible").work;
        let want = a.torque_max[0] * theta;
        let got = work(&a);
        assert!((got - want).abs() / want < 0.01, "{got} J vs {want} J");
        let effort = time_optimal(&a, &sp, TIME_GRID).expect("feasible").energy;
        a.torque_max[0] *= 2.0;
        let stronger = work(&a);
        let less = time_optimal(&a, &sp, TIME_GRID).expect("feasible").energy;
        assert!(less < effort, "effort {less} against {effort}");
        assert!(
            (stronger - 2.0 * want).abs() / want < 0.02,
            "{stronger} J vs {} J",
            2.0 * want
        );
    }

    /// The same swing's copper losses: the base's torque is ±u_max for the
    /// whole duration T, so its motor (k_t = 2 N m/A, R = 0.5 Ω) dissipates
    /// R (u_max / k_t)² T. The shoulder holds the arm against gravity, still:
    /// it does no work, but with a motor it heats it by about R (g_2 / k_t)² T:
    /// the base's swing adds a centrifugal torque, which makes it 12 % more
    /// here; a loss that left out still joints, or took |u| or k_t for u² and
    /// k_t², would be far outside the bounds.
    /// A joint without constants adds nothing, and none at all is `None`.
    #[test]
    fn a_single_joint_swing_loses_r_i_squared_in_its_copper() {
        let mut a = torque_limited();
        a.friction = vec![0.0; 3];
        let (q2, q3, theta) = (0.3, -0.6, 1.5);
        let sp = Spline::through(&[vec![0.0, q2, q3], vec![theta, q2, q3]]).expect("a path");
        let none = time_optimal(&a, &sp, TIME_GRID).expect("feasible");
        assert_eq!(none.copper, None);
        assert_eq!(none.energy_j(), none.work);
        let motor = crate::cell::Motor {
            k_t: 2.0,
            winding_resistance: 0.5,
        };
        let c = motor.loss_per_torque_squared();
        assert_eq!(c, 0.125);
        a.copper = vec![Some(c), None, None];
        let t = time_optimal(&a, &sp, TIME_GRID).expect("feasible");
        let base = c * a.torque_max[0].powi(2) * t.duration;
        let got = t.copper.expect("the base has a motor");
        assert!((got - base).abs() / base < 0.01, "{got} J vs {base} J");
        assert!((t.energy_j() - (t.work + got)).abs() < 1e-12);
        a.copper = vec![Some(c), Some(c), None];
        let g2 = a.gravity(&[0.0, q2, q3])[1];
        assert!(g2.abs() > 1.0, "the shoulder carries the arm: {g2} N m");
        let both = time_optimal(&a, &sp, TIME_GRID).expect("feasible");
        let holding = c * g2 * g2 * both.duration;
        let got = both.copper.expect("motors") - got;
        let ratio = got / holding;
        assert!((1.0..1.3).contains(&ratio), "{got} J vs {holding} J");
    }

    fn example_path() -> Spline {
        // A swing of the base with the shoulder and elbow moving: from A's
        // to B's configuration of the mill-lathe arm, roughly.
        let pts: Vec<Vec<f64>> = (0..=40)
            .map(|k| {
                let f = k as f64 / 40.0;
                vec![
                    -0.44 + 1.4 * f,
                    0.75 - 0.2 * (3.0 * f).sin(),
                    -1.2 + 0.3 * f,
                ]
            })
            .collect();
        Spline::through(&pts).expect("a path")
    }

    #[test]
    fn refining_the_grid_changes_the_time_by_under_half_a_percent() {
        let sp = example_path();
        let coarse = time_optimal(&arm(), &sp, TIME_GRID)
            .expect("feasible")
            .duration;
        let fine = time_optimal(&arm(), &sp, 4 * TIME_GRID)
            .expect("feasible")
            .duration;
        assert!((coarse - fine).abs() / fine < 0.005, "{coarse} vs {fine}");
    }

    /// The motion the samples define, resampled at `per` points a segment:
    /// x = ṡ² linear in s and s̈ constant between two samples, the last
    /// sample the end of the last segment; its worst torque and speed
    /// ratios by the differenced inverse dynamics ([`Arm::inverse`]), not
    /// the closed form the planner checks with.
    fn resampled_ratios(a: &Arm, sp: &Spline, t: &Trajectory, per: usize) -> (f64, f64) {
        let (mut torque, mut speed) = (0.0f64, 0.0f64);
        for w in t.samples.windows(2) {
            let (x0, x1) = (w[0].sdot.powi(2), w[1].sdot.powi(2));
            let ds = w[1].s - w[0].s;
            let sdd = (x1 - x0) / (2.0 * ds);
            for j in 0..=per {
                let f = j as f64 / per as f64;
                let x = x0 + (x1 - x0) * f;
                let (q, qs, qss) = sp.eval(w[0].s + ds * f);
                let qd: Vec<f64> = qs.iter().map(|v| v * x.sqrt()).collect();
                let qdd: Vec<f64> = qs.iter().zip(&qss).map(|(v, c)| v * sdd + c * x).collect();
                let u = a.inverse(&q, &qd, &qdd);
                for i in 0..a.joints() {
                    torque = torque.max(u[i].abs() / a.torque_max[i]);
                    if let Some(v) = a.velocity_max[i] {
                        speed = speed.max(qd[i].abs() / v);
                    }
                }
            }
        }
        (torque, speed)
    }

    #[test]
    fn the_trajectory_keeps_to_the_limits_between_the_grid_points() {
        let (a, sp) = (arm(), example_path());
        let t = time_optimal(&a, &sp, TIME_GRID).expect("feasible");
        let (torque, speed) = resampled_ratios(&a, &sp, &t, 25);
        assert!(
            torque <= 1.0 + 1e-6 && speed <= 1.0 + 1e-6,
            "{torque} {speed}"
        );
        // The reported ratios are the dense check's, and a limit binds.
        assert!(
            (t.max_limit_ratio - torque).abs() < 1e-6,
            "{}",
            t.max_limit_ratio
        );
        assert!(t.max_limit_ratio > 0.999, "{}", t.max_limit_ratio);
        assert!(t.samples.first().is_some_and(|s| s.sdot == 0.0));
        assert!(t.samples.last().is_some_and(|s| s.sdot == 0.0));
    }

    /// A sharp corner of the path at full torque: the base swings, then the
    /// elbow, the spline turning within a few segments. Collocated at the
    /// grid points, the executed motion exceeds a limit between them; the
    /// refined one keeps to every limit within 1e-6, and costs little time.
    #[test]
    fn a_sharp_corner_near_the_torque_limit_keeps_to_it_between_the_grid_points() {
        let a = torque_limited();
        let sp = Spline::through(&[
            vec![0.0, 0.3, -0.6],
            vec![1.2, 0.3, -0.6],
            vec![1.25, 0.3, 0.6],
        ])
        .expect("a path");
        let old = time_collocated(&a, &sp, TIME_GRID).expect("feasible");
        let (over, _) = resampled_ratios(&a, &sp, &old, 20);
        assert!(over > 1.01, "the collocated motion keeps to it: {over}");
        let t = time_optimal(&a, &sp, TIME_GRID).expect("feasible");
        let (torque, _) = resampled_ratios(&a, &sp, &t, 40);
        assert!(torque <= 1.0 + 1e-6, "{torque}");
        assert!(t.max_limit_ratio <= 1.0 + 1e-6, "{}", t.max_limit_ratio);
        assert!(
            t.duration >= old.duration,
            "{} vs {}",
            t.duration,
            old.duration
        );
        assert!(
            t.duration < 1.01 * old.duration,
            "{} vs {}",
            t.duration,
            old.duration
        );
    }

    /// Against the brute force, the limits met at 40,001 grid points (where
    /// what s̈ held constant between them adds is 100 times smaller): the
    /// refined duration on 400 segments is within 0.1 %, on the example
    /// path and on the sharp corner.
    #[test]
    fn the_refined_duration_is_the_brute_force_one_within_a_thousandth() {
        let a = torque_limited();
        let corner = Spline::through(&[
            vec![0.0, 0.3, -0.6],
            vec![1.2, 0.3, -0.6],
            vec![1.25, 0.3, 0.6],
        ])
        .expect("a path");
        for (arm, sp) in [(arm(), example_path()), (a, corner)] {
            let got = time_optimal(&arm, &sp, TIME_GRID)
                .expect("feasible")
                .duration;
            let brute = time_collocated(&arm, &sp, 40_000)
                .expect("feasible")
                .duration;
            assert!((got - brute).abs() / brute < 1e-3, "{got} vs {brute}");
        }
    }

    /// The two-link planar arm in the vertical plane (joints 2 and 3, the
    /// base still: the textbook elbow arm of the dynamics' tests, gravity
    /// and the coupling terms acting), shoulder and elbow swinging together
    /// through a bend, against the brute force. Holding s̈ constant on a
    /// segment while meeting the limits at both its ends loses time of first
    /// order in the segment's length: 400 even segments were 0.133 % slower,
    /// 800 0.067 %, 1,600 0.034 %. On 400 that loss is over
    /// [`EVEN_TIME_GATE`] against the same grid collocated, and the grid is
    /// divided by time: 0.013 %. On 800 it is under the gate, and the grid
    /// stays even: 0.067 %. The test holds both to 0.1 %, never faster.
    #[test]
    fn the_two_link_arm_is_within_a_thousandth_of_the_brute_force() {
        let a = torque_limited();
        let sp = Spline::through(&[
            vec![0.4, 0.1, -1.2],
            vec![0.4, 0.8, -0.4],
            vec![0.4, 1.2, 0.6],
        ])
        .expect("a path");
        let brute = time_collocated(&a, &sp, 40_000).expect("feasible").duration;
        let excess = |segments| {
            let t = time_optimal(&a, &sp, segments).expect("feasible");
            assert!(t.max_limit_ratio <= 1.0 + 1e-6, "{}", t.max_limit_ratio);
            t.duration / brute - 1.0
        };
        let (divided, even) = (excess(TIME_GRID), excess(2 * TIME_GRID));
        assert!((0.0..2e-4).contains(&divided), "{divided}");
        assert!((5e-4..1e-3).contains(&even), "{even}");
    }

    /// The time-optimal profile stays under the maximum-velocity curve at
    /// every grid point, and touches it somewhere (else it could go faster).
    #[test]
    fn the_time_optimal_profile_stays_under_the_maximum_velocity_curve_and_touches_it() {
        let (a, sp) = (arm(), example_path());
        let t = time_optimal(&a, &sp, TIME_GRID).expect("feasible");
        let mvc = max_velocity_curve(&a, &sp, TIME_GRID).expect("feasible");
        // The even grid's points are among the samples (segments the dense
        // check asked for are halved between them).
        assert!(mvc.len() <= t.samples.len());
        let on_grid: Vec<&Sample> = t
            .samples
            .iter()
            .filter(|x| mvc.iter().any(|(s, _)| (x.s - s).abs() < 1e-9))
            .collect();
        assert_eq!(on_grid.len(), mvc.len());
        // The smallest relative gap between the profile and the curve.
        let mut closest = f64::INFINITY;
        for (sample, (s, top)) in on_grid.into_iter().zip(&mvc) {
            assert!((sample.s - s).abs() < 1e-9);
            assert!(
                sample.sdot <= top * (1.0 + 1e-6),
                "{} over {top} at s = {s}",
                sample.sdot
            );
            if sample.sdot > 0.0 {
                closest = closest.min((top - sample.sdot) / top);
            }
        }
        assert!(closest < 0.02, "{closest}");
    }

    #[test]
    fn the_energy_optimum_is_slower_and_cheaper_than_the_time_optimum() {
        let a = arm();
        let sp = example_path();
        let fast = optimal(&a, &sp, Criterion::Time).expect("feasible");
        let frugal = optimal(&a, &sp, Criterion::Energy).expect("feasible");
        assert!(
            frugal.duration > fast.duration,
            "{} vs {}",
            frugal.duration,
            fast.duration
        );
        assert!(
            frugal.energy < fast.energy,
            "{} vs {}",
            frugal.energy,
            fast.energy
        );
    }

    #[test]
    fn a_path_that_gravity_alone_overloads_is_infeasible() {
        let mut a = arm();
        a.torque_max = vec![100.0, 20.0, 120.0];
        let err =
            time_optimal(&a, &example_path(), TIME_GRID).expect_err("the shoulder is too weak");
        assert_eq!(err.joint, 1);
        assert!(err.needed > err.limit);
    }
}
