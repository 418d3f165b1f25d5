//! The collision-free path planner: A* (eq. 52-53) over the implicit
//! state-transition graph of the discrete kinematic model, from c_init to the
//! terminal set C_F, giving path* (eq. 51).
//!
//! - Successors (eq. 52): f(c, u) for every input u in {-1, 0, +1}^n but 0
//!   that keeps every joint in its range (a clamped input of eq. 44 gives a
//!   state that another input gives too).
//! - Arc cost: the Euclidean distance between the effector's positions at c
//!   and f(c, u); k(c) is their sum along the path (eq. 53).
//! - Heuristic: h(c) = max(0, max(|P_{n+1}(c) - P_final|, swing(c)) - ε).
//!   The straight-line distance alone is weak for a swing that joint 1's
//!   limits force the long way round (from yaw 130 deg to -100 deg through
//!   0, not through ±180). The swing bound measures the effector in
//!   cylindrical coordinates about the base axis with the angle unwrapped,
//!   φ = q1 (ρ >= 0) or q1 + π (ρ < 0, the arm bent back over its base),
//!   and the radius scaled by k = cos(δ_1 / 2), δ_1 joint 1's step
//!   (r' = k |ρ|), under the metric of the Euclidean cone over the line
//!   times the height: d² = r'² + r_F'² - 2 r' r_F' cos(min(|φ - φ_F|, π)) +
//!   Δz², to the nearest unwrapped target angle φ_F next to which a
//!   terminal configuration may lie (joint 1's range, the signs of ρ that
//!   reach the target). No edge is shorter than the d between its ends.
//!   Along an edge where ρ keeps its sign, φ moves with q1 by less than π
//!   and the cone distance of the unscaled radii is the edge's chord, which
//!   scaling the radii only shortens. Along an edge where ρ changes sign, φ
//!   jumps by π ± δ (δ = 0 or δ_1), d <= k (|ρ_a| + |ρ_b|) + Δz, and the
//!   chord's horizontal part is √(ρ_a² + ρ_b² + 2 |ρ_a ρ_b| cos δ) >=
//!   (|ρ_a| + |ρ_b|) cos(δ / 2) >= k (|ρ_a| + |ρ_b|). The cone metric keeps
//!   the triangle inequality, so both bounds are 1-Lipschitz along edges
//!   and at most ε on C_F: h is consistent and admissible, and the first
//!   terminal configuration taken from the queue ends a shortest path.
//!   (An earlier bound shrank the radius by the step sweep instead,
//!   r' = max(|ρ| - R0, 0): flat for every q1 within R0 of the axis, where
//!   the long swings pass, it let I -> O of the example expand 788,049
//!   configurations.)
//! - Cut bounds, for the bodies in the way: h also takes the largest of
//!   up to two cut bounds C (built per search by [`Heuristic::with_cuts`],
//!   each from one scan of the planar grid, a few ms). A cut is joint 1 at
//!   a grid index j*, the yaw of a body's centre, with c_init on one side
//!   (the far side F) and every terminal configuration on j* or the other.
//!   Its gate: the effectors of the configurations at j* whose links miss
//!   every body (bar the move's start and target devices', which the
//!   approach radius partly leaves out), at the radius the search tests
//!   them with; every feasible configuration at j* is among them. Its
//!   effector lies in the plane of the arm at j*, and the gate is covered
//!   by rectangles P of that plane, each with its least straight-line bound
//!   m_P = max(d(P, P_final) - ε, 0). Off F, C = 0; on F, C(c) = min_P
//!   (d(e(c), P) + m_P). For a 3-joint arm whose joint 3 may stretch, an
//!   elbow cut refines it: joint 3 at the index j3* nearest 0, where the
//!   effector lies at R from the base point P_1 whatever the other joints.
//!   Each rectangle holds the gate configurations of one side of j3* (those
//!   at j3* are in both), and for c strictly on the other side d(e(c), P)
//!   is replaced by max(d(e(c), P), |R - |e(c) - P_1|| + min_{x in P} |R -
//!   |x - P_1||): a path from c to such a gate configuration passes j3*, on
//!   the sphere. C is consistent along every feasible edge (c, c'), which is
//!   all A* and the certificate need (only feasible configurations are
//!   closed, and an optimal path's are feasible): if c is off F, C(c) = 0.
//!   If both are on F, each term is 1-Lipschitz in the effector (a
//!   distance, and across j3* the radial distance; where c is across and c'
//!   at j3*, c' is on the sphere, so |R - |e(c) - P_1|| <= k and min_P |R -
//!   |x - P_1|| <= d(e(c'), P)). If c is on F and c' is not, c' is at j*
//!   (an edge moves joint 1 by one step) and feasible, so e(c') lies in a
//!   rectangle P whose side holds c (c' is within one step of c in joint 3
//!   too), and C(c) <= d(e(c), e(c')) + m_P <= k + max(|e(c') - P_final| -
//!   ε, 0) <= k + h(c'). h is the max of consistent bounds, 0 on the
//!   terminal set (off F), so still consistent and admissible. Around the
//!   wall of the planning tests at 1 deg, h(c_init) of A -> E rises from
//!   1.245 m to 1.97 m (the grid's shortest path at 2 deg is 2.16 m), and the search
//!   expands 110,793 configurations instead of 720,836. A cut that raises
//!   h(c_init) by less than 2 % is dropped, so that the example cells'
//!   searches, whose obstacles are not in the way, are the same as before.
//! - Terminal set C_F (eq. 49): the configurations whose effector lies within
//!   ε of P_final, ε = [`Arm::tolerance`].
//! - Feasibility (eq. 50) of configurations AND edges, checked lazily: a
//!   configuration reached by an edge is checked, with the edge, only when it
//!   is taken from the queue ([`EdgeCheck`]). An edge whose check fails is
//!   remembered, and its end is offered again from its other closed
//!   neighbours, so that laziness loses no path.
//! - The order: g + w h, w = [`Search::weight`]. With w = 1 (A*) the path
//!   found is a shortest one; the planner's w = [`PLANNER_WEIGHT`] finds one
//!   at most w times as long, far faster, and certifies its own bound
//!   ([`PathStar::lower_bound`]).
//! - A node budget ends a hopeless search; a wall-clock limit is only a
//!   safety net, with its own failure.
//!
//! The search state (g, the collision and clear flags, the input from the
//! parent) is kept per configuration in one flat array of 8-byte entries
//! indexed by the configuration's mixed-radix key, for grids of up to 2^25
//! configurations: a node's successors are then a few cache lines apart, not
//! scattered over a hash table. Larger grids fall back to a hash map from
//! keys to ids. A successor's effector comes from the arm's table of planar
//! positions (joints 2..n) and joint 1's cos and sin, without trigonometry.

use super::kinematics::{Arm, Grid};
use super::scene::{Hit, Owner, Probe, Workscene};
use crate::cell::MAX_JOINTS;
use nalgebra::Vector3;
use rustc_hash::{FxHashMap, FxHashSet};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::f64::consts::{PI, TAU};
use std::time::{Duration, Instant};

/// The most joints the planner takes: 3^8 - 1 = 6,560 successors per node.
pub const MAX_PLAN_JOINTS: usize = 8;

/// When a search gives up. The node budget decides a search's verdict, so
/// that the verdict depends on the input alone; the time limit is only a
/// safety net against inputs whose every node is slow to expand, and a
/// search it stops says that it was the clock ([`Failure::TimeLimit`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Budget {
    /// Nodes expanded (taken from the queue, found feasible and closed).
    pub nodes: u64,
    /// The wall-clock safety net.
    pub time: Duration,
}

/// The node budget of a search.
pub const NODE_BUDGET: u64 = 3_000_000;

/// The wall-clock safety net of a search: far beyond what the node budget
/// takes on any machine (a few seconds), so that it ends only searches whose
/// nodes are pathologically slow.
pub const TIME_LIMIT: Duration = Duration::from_secs(300);

impl Default for Budget {
    /// [`NODE_BUDGET`] nodes, with the [`TIME_LIMIT`] safety net.
    fn default() -> Budget {
        Budget {
            nodes: NODE_BUDGET,
            time: TIME_LIMIT,
        }
    }
}

/// How an edge (c, c') is checked: the arm is tested at `steps` evenly spaced
/// points of the straight joint-space segment from c to c' (the last is c'
/// itself), with every shape grown by `margin`. Between two tested points no
/// point of the arm or of the held part moves farther than 2 × margin, so a
/// point of the swept volume lies within `margin` of the arm at one of them:
/// when all grown tests pass, the whole motion is collision-free.
///
/// A shortcut first: if c is clear, free with every shape grown by the whole
/// sweep (2 × margin × steps) plus the margin, every edge from c is free (no
/// point moves farther along it) and so is the edge's other end with its
/// margin: neither the points inside nor the end are tested. That test is
/// made once per expanded node. The end is tested anyway when c's effector is
/// within the approach radius (plus the sweep) of a start or target device,
/// whose bodies c's test left out in part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgeCheck {
    pub steps: u32,
    pub margin: f64,
}

impl EdgeCheck {
    /// As few tests per edge as keep the margin at most a quarter of the link
    /// radius: steps = ceil(sweep / (link_radius / 2)), margin =
    /// sweep / (2 steps), where sweep bounds any point's travel along one edge
    /// ([`Arm::step_sweep`] with the part's half diagonal).
    /// The whole sweep of one edge: no point moves farther along it.
    pub fn sweep(&self) -> f64 {
        2.0 * self.margin * f64::from(self.steps)
    }

    /// The margin that makes c's test cover every edge from c and its end
    /// (tested with `margin`): the sweep plus the margin.
    pub fn clear_margin(&self) -> f64 {
        self.sweep() + self.margin
    }

    pub fn new(arm: &Arm, part_half_diagonal: f64) -> EdgeCheck {
        let sweep = arm.step_sweep(part_half_diagonal);
        let steps = (sweep / (arm.link_radius / 2.0)).ceil().max(1.0) as u32;
        EdgeCheck {
            steps,
            margin: sweep / (2.0 * f64::from(steps)),
        }
    }
}

/// The result of a search: path* of eq. 51.
#[derive(Clone, Debug, PartialEq)]
pub struct PathStar {
    /// c_0 = c_init, ..., c_F: consecutive ones differ by at most one step per joint.
    pub configs: Vec<Grid>,
    /// The effector's path length k(c_F) (m).
    pub effector_length: f64,
    /// A certified lower bound of the grid's shortest path cost (m), at most
    /// `effector_length`: equal to it for A*; for weighted A*, the least
    /// g + h over the open list and the closed configurations a cheaper
    /// path reached (Likhachev, Gordon and Thrun 2003, ARA*'s ε').
    pub lower_bound: f64,
    pub nodes_expanded: u64,
    /// Configurations tested for collision (nodes and points inside edges).
    pub collision_checks: u64,
}

impl PathStar {
    /// c_final: the configuration the move ends in.
    pub fn c_final(&self) -> Grid {
        // A path holds at least c_init.
        self.configs[self.configs.len() - 1]
    }
}

/// Why a search found no path.
#[derive(Clone, Debug, PartialEq)]
pub enum Failure {
    /// c_init itself is not feasible.
    StartCollides(Hit),
    /// The arm has more than [`MAX_PLAN_JOINTS`] joints, or a grid too large to index.
    TooLarge,
    /// No terminal configuration was reached: the node budget ran out, or
    /// (`exhausted`) every configuration reachable from c_init was expanded.
    NoPath {
        nodes_expanded: u64,
        exhausted: bool,
    },
    /// The wall-clock safety net stopped the search first.
    TimeLimit {
        nodes_expanded: u64,
        elapsed: Duration,
    },
}

/// The dense store is used for grids of at most this many configurations
/// (8 bytes each, allocated zeroed: the pages the search never touches are
/// never mapped); a hash map beyond.
const DENSE_LIMIT: u128 = 1 << 25;

/// Bits of a configuration's search state ([`Store::meta`]); the low 16 bits
/// are 1 + the input code Σ (u_i + 1) 3^i of the edge from its parent, once
/// closed (0: none, c_init).
const CODE: u32 = 0xFFFF;
/// `g` holds the best known cost (unset: infinite) and `h` the heuristic.
const SEEN: u32 = 1 << 16;
const CLOSED: u32 = 1 << 17;
/// Checked for collision: free.
const FREE: u32 = 1 << 18;
/// Checked for collision: collides.
const COLLIDES: u32 = 1 << 19;
/// Clear (free with every shape grown by the whole edge sweep, so that every
/// edge from it is free without interpolating): checked, yes.
const CLEAR: u32 = 1 << 20;
/// Clear checked: no.
const NOT_CLEAR: u32 = 1 << 21;
/// Set with the clear check: within the approach radius plus one edge's
/// sweep of a start or target device, whose bodies the test partly leaves
/// out, so that being clear does not make the successors free.
const NEAR: u32 = 1 << 22;

/// The search state of every configuration by node id, 8 bytes: g as an
/// f32 (high half) and the state bits (low half), so that one cache line
/// holds eight neighbours along joint 1. The open list carries g in full
/// precision; the f32 only decides whether a new g improves on the known one
/// (a gain of less than an f32 rounding, 1.2e-7 m at 2 m, is let go).
/// Dense: the id is the configuration's key, the array covers the grid.
/// Sparse: ids are given out in order of discovery.
struct Store {
    /// An array of integers is allocated zeroed without being written.
    nodes: Vec<u64>,
    /// Dense, with h cached (else empty): each configuration's h as the bits of -h
    /// once computed (0: not yet; h >= 0, so -h has the sign bit set, -0.0
    /// included), so that h is evaluated once per configuration instead of
    /// at every push and every cheaper path to a closed one. h depends on
    /// the configuration alone; the search computes it the same way each
    /// time (from the planar table), so a cached value is the same bits.
    h: Vec<u64>,
    /// Sparse only: ids by key and keys by id.
    ids: Option<(FxHashMap<u128, u32>, Vec<u128>)>,
}

impl Store {
    /// The store of a grid of `size` configurations, with room for each
    /// one's h if `cache_h` (worth it where h is dear: with cut bounds; the
    /// straight-line and swing bounds cost less than the second array's
    /// memory traffic).
    fn new(size: u128, cache_h: bool) -> Store {
        if size <= DENSE_LIMIT {
            // Zeroed memory comes from the allocator untouched; meta 0 is
            // "never seen".
            Store {
                nodes: vec![0; size as usize],
                h: if cache_h {
                    vec![0; size as usize]
                } else {
                    Vec::new()
                },
                ids: None,
            }
        } else {
            Store {
                nodes: Vec::new(),
                h: Vec::new(),
                ids: Some((FxHashMap::default(), Vec::new())),
            }
        }
    }

    /// The h of node `id`, computed by `h` the first time it is asked
    /// (every time in a sparse store or one without h cached).
    #[inline]
    fn h(&mut self, id: u32, h: impl FnOnce() -> f64) -> f64 {
        match self.h.get_mut(id as usize) {
            Some(bits) if *bits != 0 => -f64::from_bits(*bits),
            Some(bits) => {
                let v = h();
                *bits = (-v).to_bits();
                v
            }
            None => h(),
        }
    }

    /// The id of the configuration `key`, given out if it has none yet.
    #[inline]
    fn id(&mut self, key: u128) -> u32 {
        match &mut self.ids {
            // Dense keys are below DENSE_LIMIT < u32::MAX.
            None => key as u32,
            Some((ids, keys)) => *ids.entry(key).or_insert_with(|| {
                // The node count stays below u32::MAX by the budget.
                keys.push(key);
                self.nodes.push(0);
                (keys.len() - 1) as u32
            }),
        }
    }

    /// The id of `key` if it has been seen.
    fn find(&self, key: u128) -> Option<u32> {
        match &self.ids {
            None => Some(key as u32),
            Some((ids, _)) => ids.get(&key).copied(),
        }
    }

    fn key(&self, id: u32) -> u128 {
        match &self.ids {
            None => u128::from(id),
            Some((_, keys)) => keys[id as usize],
        }
    }

    fn meta(&self, id: u32) -> u32 {
        self.nodes[id as usize] as u32
    }

    fn set_meta(&mut self, id: u32, meta: u32) {
        let w = &mut self.nodes[id as usize];
        *w = (*w & !0xFFFF_FFFF) | u64::from(meta);
    }

    /// The stored g, whether seen or not.
    fn g32(&self, id: u32) -> f32 {
        f32::from_bits((self.nodes[id as usize] >> 32) as u32)
    }

    /// g, or infinity if never reached.
    fn g(&self, id: u32) -> f64 {
        if self.meta(id) & SEEN != 0 {
            f64::from(self.g32(id))
        } else {
            f64::INFINITY
        }
    }

    fn set_g(&mut self, id: u32, g: f64) {
        let w = &mut self.nodes[id as usize];
        *w = (*w & 0xFFFF_FFFF) | (u64::from((g as f32).to_bits()) << 32);
    }
}

/// The planar grids (joints 2..n) scanned for the sheets of the swing bound;
/// larger ones take both.
const SHEET_SCAN_LIMIT: u64 = 1 << 20;

/// The heuristic h of the module docs: the straight-line bound and the swing
/// bound, less ε, whichever is larger.
pub(crate) struct Heuristic {
    goal: Vector3<f64>,
    tolerance: f64,
    /// Off: h = 0 (Dijkstra's search).
    on: bool,
    swing: Option<Swing>,
    /// The cut bounds that the scene's obstacles give ([`Cut`]), each
    /// consistent on its own; h takes the largest.
    cuts: Vec<Cut>,
}

/// The swing bound: distances in the space of (r', φ, z), the effector's
/// cylindrical coordinates about the base axis with the angle unwrapped
/// (φ = q1, or q1 + π where ρ < 0) and the radius scaled by k =
/// cos(δ_1 / 2) (r' = k |ρ|), under the metric of the Euclidean cone over the line
/// times the height: d² = r'² + r_F'² - 2 r' r_F' cos(min(|φ - φ_F|, π)) + Δz².
struct Swing {
    /// k = cos(δ_1 / 2): an edge along which ρ changes sign is at least
    /// k (|ρ_a| + |ρ_b|) long across the axis.
    scale: f64,
    /// The target's r' and height above the base point.
    r_goal: f64,
    z_goal: f64,
    /// The unwrapped target angles φ_F a terminal configuration may lie
    /// next to, with their cos and sin.
    lifts: Vec<(f64, f64, f64)>,
}

impl Heuristic {
    pub(crate) fn new(arm: &Arm, goal: Vector3<f64>, tolerance: f64, on: bool) -> Heuristic {
        Heuristic {
            goal,
            tolerance,
            on,
            swing: if on {
                Swing::new(arm, &goal, tolerance)
            } else {
                None
            },
            cuts: Vec::new(),
        }
    }

    /// This heuristic with the cut bounds of the bodies between the start
    /// configuration `c_init` and the goal ([`Cut`]): joint 1 at the yaw of
    /// a body's centre, between c_init's and every terminal configuration's,
    /// where the effector's straight line to the goal passes near the body;
    /// kept when the cut raises h(c_init) by more than 2 % (so that where no
    /// obstacle is in the way, h stays as it was), two at most.
    pub(crate) fn with_cuts(
        mut self,
        arm: &Arm,
        scene: &Workscene,
        probe: &Probe,
        c_init: &Grid,
    ) -> Heuristic {
        if !self.on || arm.joints() < 2 || arm.planar_size() > SHEET_SCAN_LIMIT {
            return self;
        }
        let (start, h0) = self.eval(arm, c_init);
        let Some((t_lo, t_hi)) = terminal_indices(arm, &self.goal, self.tolerance) else {
            return self;
        };
        let reach = arm.link_radius + probe.margin + probe.clearance + arm.step_sweep(0.0);
        let (lo, top) = (arm.angle(0, 0), arm.grid_max(0));
        let mut cuts: Vec<(f64, Cut)> = Vec::new();
        for body in &scene.bodies {
            if matches!(body.owner, Owner::Device(d) if probe.near_devices.contains(&d)) {
                continue;
            }
            let (bl, bh) = (body.aabb.min, body.aabb.max);
            let centre = [(bl[0] + bh[0]) / 2.0, (bl[1] + bh[1]) / 2.0];
            if centre[0].hypot(centre[1]) < 1e-3 {
                continue;
            }
            let theta = centre[1].atan2(centre[0]);
            let j = ((theta - lo) / arm.step(0)).round();
            if !(0.0..=f64::from(top)).contains(&j) {
                continue;
            }
            let j = j as i32;
            // c_init on one side of j, every terminal configuration on j or
            // the other.
            let far = (c_init[0] - j).signum();
            if far == 0 || (far > 0 && t_hi > j) || (far < 0 && t_lo < j) {
                continue;
            }
            if cuts.iter().any(|(_, c)| c.index == j) {
                continue;
            }
            // Where the straight line from the start crosses the arm plane
            // at the cut, near the body?
            let (st, ct) = arm.angle(0, j).sin_cos();
            let n = Vector3::new(-st, ct, 0.0);
            let (ds, dg) = (n.dot(&start), n.dot(&self.goal));
            if ds * dg >= 0.0 {
                continue;
            }
            let x = start + (self.goal - start) * (ds / (ds - dg));
            let gap2: f64 = (0..3)
                .map(|k| (bl[k] - x[k]).max(x[k] - bh[k]).max(0.0).powi(2))
                .sum();
            if gap2.sqrt() > 2.0 * reach {
                continue;
            }
            if let Some(cut) = Cut::new(arm, scene, probe, &self.goal, self.tolerance, j, far) {
                let b = cut.bound(&start, c_init[0], c_init[2]);
                if b > 1.02 * h0 + 1e-3 {
                    cuts.push((b, cut));
                }
            }
        }
        // The strongest first.
        cuts.sort_by(|a, b| b.0.total_cmp(&a.0));
        self.cuts = cuts.into_iter().take(2).map(|(_, c)| c).collect();
        self
    }

    /// The effector P_{n+1}(c) and h(c).
    pub(crate) fn eval(&self, arm: &Arm, c: &Grid) -> (Vector3<f64>, f64) {
        let (rho, z) = arm.planar(c);
        let e = arm.effector(c);
        (e, self.h(arm, &e, rho, z, c[0], c[2]))
    }

    /// h of the configuration with effector `e`, at (ρ, z) in the arm plane,
    /// joint 1 at grid index `j1` and joint 3 at `j3` (0 for fewer joints).
    fn h(&self, arm: &Arm, e: &Vector3<f64>, rho: f64, z: f64, j1: i32, j3: i32) -> f64 {
        if !self.on {
            return 0.0;
        }
        let mut d = (e - self.goal).norm();
        if let Some(s) = &self.swing {
            let (c1, s1) = arm.cos_sin(0, j1);
            d = d.max(s.bound(rho, z, arm.angle(0, j1), c1, s1));
        }
        let mut h = (d - self.tolerance).max(0.0);
        for cut in &self.cuts {
            h = h.max(cut.bound(e, j1, j3));
        }
        h
    }
}

/// The lowest and highest grid index of joint 1 that a terminal
/// configuration (effector within ε of `goal`) may have, or none when the
/// target is within ε of the base axis (every q1 may reach it).
fn terminal_indices(arm: &Arm, goal: &Vector3<f64>, tolerance: f64) -> Option<(i32, i32)> {
    let r_f = goal.x.hypot(goal.y);
    if r_f <= tolerance + 1e-9 {
        return None;
    }
    let (pos, neg) = terminal_signs(arm, r_f, goal.z - arm.base().z, tolerance);
    // The effector's yaw is q1 (ρ > 0) or q1 + π (ρ < 0), within α of the
    // target's.
    let alpha = (tolerance / r_f).asin() + 1e-9;
    let theta = goal.y.atan2(goal.x);
    let (lo, hi, dq) = (arm.angle(0, 0), arm.angle(0, arm.grid_max(0)), arm.step(0));
    let (mut first, mut last) = (i32::MAX, i32::MIN);
    for (on, off) in [(pos, 0.0), (neg, PI)] {
        if !on {
            continue;
        }
        let k0 = ((lo - alpha - theta - off) / TAU).floor() as i64;
        let k1 = ((hi + alpha - theta - off) / TAU).ceil() as i64;
        for k in k0..=k1 {
            let phi = theta + off + TAU * k as f64;
            let (a, b) = ((phi - alpha).max(lo), (phi + alpha).min(hi));
            if a > b {
                continue;
            }
            // One index of slack each way against the rounding.
            first = first.min(((a - lo) / dq).floor() as i32 - 1);
            last = last.max(((b - lo) / dq).ceil() as i32 + 1);
        }
    }
    (first <= last).then_some((first, last))
}

/// A cut bound (module docs): joint 1 at grid index `index`, and the gate:
/// rectangles of the arm plane there (in its coordinates s, the signed
/// distance from the axis along the plane's yaw, and z, the height) that
/// hold the effector of every configuration at that index whose links miss
/// the scene's bodies, each with the least straight-line bound over it.
struct Cut {
    index: i32,
    /// The side of `index` (+1 above, -1 below) that holds no terminal
    /// configuration: there the bound applies.
    far: i32,
    /// n = (-sin θ, cos θ), the plane's normal, and t = (cos θ, sin θ).
    normal: (f64, f64),
    along: (f64, f64),
    /// The elbow's cut of a 3-joint arm ([`Elbow`]).
    elbow: Option<Elbow>,
    /// The base point's height.
    base: f64,
    /// By increasing `least`.
    gates: Vec<Gate>,
}

/// The elbow's cut of a 3-joint arm: joint 3 at grid index `index`, the one
/// nearest the stretched arm, where the effector lies at `radius` from the
/// base point whatever the other joints. A path from one side of it to a
/// gate configuration on the other passes it.
#[derive(Clone, Copy, Debug)]
struct Elbow {
    index: i32,
    radius: f64,
}

/// A rectangle [s0, s1] × [z0, z1] of a cut's plane, and the least
/// max(|x - P_final| - ε, 0) over it.
#[derive(Clone, Copy, Debug)]
struct Gate {
    s0: f64,
    s1: f64,
    z0: f64,
    z1: f64,
    least: f64,
    /// The side of the elbow's cut its configurations lie on or at (+1:
    /// joint 3's index at or above it, -1 at or below; 0 without the
    /// elbow's cut), and the least |R - |x - P_1|| over it, R the elbow
    /// cut's radius.
    side: i32,
    radial: f64,
}

/// The side of a cut's grid cells (m): the gate's rectangles are bands of
/// [`GATE_BAND`] cells in z, each a run of cells in s.
const GATE_CELL: f64 = 0.02;
const GATE_BAND: usize = 2;

impl Cut {
    /// The cut at joint 1's index `index`, the bound applying on its side
    /// `far`; none when no configuration there has its links free.
    fn new(
        arm: &Arm,
        scene: &Workscene,
        probe: &Probe,
        goal: &Vector3<f64>,
        tolerance: f64,
        index: i32,
        far: i32,
    ) -> Option<Cut> {
        let (st, ct) = arm.angle(0, index).sin_cos();
        let (normal, along) = ((-st, ct), (ct, st));
        let radius = arm.link_radius + probe.margin + probe.clearance;
        let reach = arm.reach() + GATE_CELL;
        let base = arm.base().z;
        let cells = (2.0 * reach / GATE_CELL).ceil() as usize + 1;
        let (s_min, z_min) = (-reach, base - reach);
        let n = arm.joints();
        let (q3_lo, q3_hi) = if n == 3 { arm.limits(2) } else { (1.0, 1.0) };
        let elbow = (q3_lo <= 0.0 && q3_hi >= 0.0).then(|| {
            let index = (-q3_lo / arm.step(2)).round() as i32;
            let mut c: Grid = [0; MAX_JOINTS];
            c[2] = index;
            let (rho, z) = arm.planar(&c);
            Elbow {
                index,
                radius: rho.hypot(z),
            }
        });
        // Grid 0: side +1 (or every configuration without the elbow's
        // cut), grid 1: side -1.
        let mut marked = vec![false; 2 * cells * cells];
        let at = |v: f64| ((v / GATE_CELL).floor().max(0.0) as usize).min(cells - 1);
        let mut c: Grid = [0; MAX_JOINTS];
        c[0] = index;
        let mut p = [Vector3::zeros(); MAX_JOINTS + 1];
        loop {
            arm.skeleton_at(&c, &mut p);
            let free = (0..n - 1)
                .all(|k| !scene.capsule_meets(&p[k + 1], &p[k + 2], radius, &probe.near_devices));
            if free {
                let (rho, z) = arm.planar(&c);
                let cell = at(base + z - z_min) * cells + at(rho - s_min);
                match elbow {
                    Some(el) => {
                        if c[2] >= el.index {
                            marked[cell] = true;
                        }
                        if c[2] <= el.index {
                            marked[cells * cells + cell] = true;
                        }
                    }
                    None => marked[cell] = true,
                }
            }
            if !arm.advance(&mut c, 1) {
                break;
            }
        }
        let dg = normal.0 * goal.x + normal.1 * goal.y;
        let (gs, gz) = (along.0 * goal.x + along.1 * goal.y, goal.z);
        let mut gates = Vec::new();
        let sides: &[(i32, usize)] = if elbow.is_some() {
            &[(1, 0), (-1, 1)]
        } else {
            &[(0, 0)]
        };
        for (&(side, grid), band) in sides
            .iter()
            .flat_map(|sg| (0..cells).step_by(GATE_BAND).map(move |b| (sg, b)))
        {
            let marked = &marked[grid * cells * cells..(grid + 1) * cells * cells];
            let rows = band..(band + GATE_BAND).min(cells);
            let mut run: Option<usize> = None;
            for col in 0..=cells {
                let on = col < cells && rows.clone().any(|r| marked[r * cells + col]);
                match (on, run) {
                    (true, None) => run = Some(col),
                    (false, Some(c0)) => {
                        let (s0, s1) = (
                            s_min + c0 as f64 * GATE_CELL,
                            s_min + col as f64 * GATE_CELL,
                        );
                        let (z0, z1) = (
                            z_min + rows.start as f64 * GATE_CELL,
                            z_min + rows.end as f64 * GATE_CELL,
                        );
                        let ds = (s0 - gs).max(gs - s1).max(0.0);
                        let dz = (z0 - gz).max(gz - z1).max(0.0);
                        let least = ((dg * dg + ds * ds + dz * dz).sqrt() - tolerance).max(0.0);
                        // The rectangle's least and greatest distance from
                        // the base point (s = 0, z = base) in the plane.
                        let near =
                            (s0.max(-s1).max(0.0)).hypot((z0 - base).max(base - z1).max(0.0));
                        let far = s0
                            .abs()
                            .max(s1.abs())
                            .hypot((z0 - base).abs().max((z1 - base).abs()));
                        let radial = elbow
                            .map_or(0.0, |el| (near - el.radius).max(el.radius - far).max(0.0));
                        gates.push(Gate {
                            s0,
                            s1,
                            z0,
                            z1,
                            least,
                            side,
                            radial,
                        });
                        run = None;
                    }
                    _ => {}
                }
            }
        }
        if gates.is_empty() {
            return None;
        }
        gates.sort_by(|a, b| a.least.total_cmp(&b.least));
        Some(Cut {
            index,
            far,
            normal,
            along,
            elbow,
            base,
            gates,
        })
    }

    /// The bound at effector `e` with joint 1 at index `j1` and joint 3 at
    /// `j3`: 0 unless j1 is on the far side of the cut, there the least over
    /// the gates of the distance to the gate (for a gate across the elbow's
    /// cut, at least the radial distances to the elbow cut's sphere from
    /// here and from the gate) plus its least straight-line bound.
    fn bound(&self, e: &Vector3<f64>, j1: i32, j3: i32) -> f64 {
        if (j1 - self.index) * self.far <= 0 {
            return 0.0;
        }
        let d = self.normal.0 * e.x + self.normal.1 * e.y;
        let s = self.along.0 * e.x + self.along.1 * e.y;
        let radial = self.elbow.map_or(0.0, |el| {
            (el.radius - Vector3::new(e.x, e.y, e.z - self.base).norm()).abs()
        });
        let mut best = f64::INFINITY;
        for g in &self.gates {
            // No later gate is nearer than |d| plus its least.
            if g.least + d.abs() >= best {
                break;
            }
            let ds = (g.s0 - s).max(s - g.s1).max(0.0);
            let dz = (g.z0 - e.z).max(e.z - g.z1).max(0.0);
            let mut v = (d * d + ds * ds + dz * dz).sqrt();
            if let Some(el) = &self.elbow
                && (j3 - el.index) * g.side < 0
            {
                v = v.max(radial + g.radial);
            }
            best = best.min(v + g.least);
        }
        best
    }
}

/// Which signs of ρ a terminal configuration may have (its (|ρ|, z) lies
/// within ε of the target's (r_F, z_F), z above the base point): both when
/// the planar grid is too large to scan.
fn terminal_signs(arm: &Arm, r_f: f64, z_f: f64, tolerance: f64) -> (bool, bool) {
    let (mut pos, mut neg) = (true, true);
    if arm.planar_size() <= SHEET_SCAN_LIMIT {
        (pos, neg) = (false, false);
        let mut c: Grid = [0; MAX_JOINTS];
        let eps2 = (tolerance + 1e-9).powi(2);
        loop {
            let (rho, z) = arm.planar(&c);
            if (rho.abs() - r_f).powi(2) + (z - z_f).powi(2) <= eps2 {
                if rho < 0.0 {
                    neg = true;
                } else {
                    pos = true;
                }
            }
            if !arm.advance(&mut c, 1) {
                break;
            }
        }
    }
    (pos, neg)
}

impl Swing {
    fn new(arm: &Arm, goal: &Vector3<f64>, tolerance: f64) -> Option<Swing> {
        // An edge must turn the arm plane by less than π for φ to follow q1.
        if arm.joints() < 2 || arm.step(0) >= std::f64::consts::FRAC_PI_2 {
            return None;
        }
        let scale = (arm.step(0) / 2.0).cos();
        let r_f = goal.x.hypot(goal.y);
        let theta = goal.y.atan2(goal.x);
        let z_f = goal.z - arm.base().z;
        // A terminal effector (within ε of the target) is seen from the axis
        // within α of the target's direction.
        let alpha = if r_f > tolerance {
            (tolerance / r_f).asin()
        } else {
            PI
        } + 1e-9;
        let (pos, neg) = terminal_signs(arm, r_f, z_f, tolerance);
        let (lo, hi) = (arm.angle(0, 0), arm.angle(0, arm.grid_max(0)));
        let mut lifts: Vec<(f64, f64, f64)> = Vec::new();
        for (on, off) in [(pos, 0.0), (neg, PI)] {
            if !on {
                continue;
            }
            // φ of this sign's configurations lies in [lo, hi] + off.
            let (a, b) = (lo + off, hi + off);
            let k0 = ((a - alpha - theta) / TAU).floor() as i64;
            let k1 = ((b + alpha - theta) / TAU).ceil() as i64;
            for k in k0..=k1 {
                let phi = theta + TAU * k as f64;
                if phi + alpha >= a && phi - alpha <= b && !lifts.iter().any(|l| l.0 == phi) {
                    lifts.push((phi, phi.cos(), phi.sin()));
                }
            }
        }
        (!lifts.is_empty()).then_some(Swing {
            scale,
            r_goal: scale * r_f,
            z_goal: z_f,
            lifts,
        })
    }

    /// The cone distance from (ρ, z, q1) (cos and sin of q1 given) to the
    /// nearest lifted target.
    fn bound(&self, rho: f64, z: f64, q1: f64, c1: f64, s1: f64) -> f64 {
        let r = self.scale * rho.abs();
        let (phi, c, s) = if rho < 0.0 {
            (q1 + PI, -c1, -s1)
        } else {
            (q1, c1, s1)
        };
        let dz = z - self.z_goal;
        let mut best = f64::INFINITY;
        for &(pk, ck, sk) in &self.lifts {
            // cos(φ - φ_F), or -1 beyond π (the way through the axis).
            let cos = if (phi - pk).abs() >= PI {
                -1.0
            } else {
                c * ck + s * sk
            };
            best = best.min(r * r + self.r_goal * self.r_goal - 2.0 * r * self.r_goal * cos);
        }
        (best.max(0.0) + dz * dz).sqrt()
    }
}

/// One move's search problem.
pub struct Search<'a> {
    pub arm: &'a Arm,
    pub scene: &'a Workscene,
    pub probe: &'a Probe,
    /// `probe` with the margin grown to [`EdgeCheck::clear_margin`].
    pub clear_probe: Probe,
    pub edge: EdgeCheck,
    pub goal: Vector3<f64>,
    /// ε: the terminal tolerance.
    pub tolerance: f64,
    /// A terminal configuration given (`torpl plan --to-config`): the
    /// terminal set is this one configuration instead of the ball of ε
    /// about `goal`, which should then be its effector (the heuristic
    /// measures to `goal`, less ε).
    pub target: Option<Grid>,
    /// Use the heuristic (A*); without it the search is Dijkstra's.
    pub heuristic: bool,
    /// w >= 1: nodes are expanded in order of g + w h. 1 is A*, whose path is
    /// a shortest one; above 1 (weighted A*, Pohl 1970) the path is at most
    /// w times a shortest one's cost, and far fewer nodes are expanded where
    /// h underestimates much (see [`PLANNER_WEIGHT`]).
    pub weight: f64,
}

/// The weight of the planner's searches: every path* costs at most 1.5 times
/// the grid's shortest path, and each plan states a certified bound of its
/// own ([`PathStar::lower_bound`]). A* itself (weight 1) expanded 644,322
/// configurations for the example's I -> O swing, whose heuristic says 1.80 m
/// against the 2.14 m a grid path needs (the staircase of joint steps around
/// the base axis): every configuration within that 19 % had to be closed.
/// With 1.5 it expands 59,899 and the path is 3.1 % longer.
/// The cell's `motion.search_weight` chooses another.
pub const PLANNER_WEIGHT: f64 = crate::cell::DEFAULT_SEARCH_WEIGHT;

#[derive(Clone, Copy)]
struct Entry {
    g: f64,
    node: u32,
    parent: u32,
}

/// The open list: a radix heap (Ahuja, Mehlhorn, Orlin and Tarjan 1990) on
/// the bits of f, which order as integers for f >= 0. It needs the keys taken
/// out to never decrease, which a consistent heuristic gives: every f pushed
/// is at least the f last taken (a push below it by rounding is taken as
/// equal). A push appends to a bucket; a node is moved between buckets at
/// most 64 times, in practice a few; that is cheaper than a binary heap's
/// sifting through millions of entries scattered in memory. Among equal f
/// the last pushed comes out first.
struct RadixHeap {
    last: u64,
    /// Bucket b holds the keys whose highest bit differing from `last` is
    /// bit b - 1 (bucket 0: equal to `last`).
    buckets: Vec<Vec<(u64, Entry)>>,
    /// Bit b: bucket b is not empty.
    filled: u128,
}

impl RadixHeap {
    fn new() -> RadixHeap {
        RadixHeap {
            last: 0,
            buckets: (0..=64).map(|_| Vec::new()).collect(),
            filled: 0,
        }
    }

    fn bucket(&self, k: u64) -> usize {
        (64 - (k ^ self.last).leading_zeros()) as usize
    }

    /// Adds `e` with key f (>= 0).
    fn push(&mut self, f: f64, e: Entry) {
        let k = f.to_bits().max(self.last);
        let b = self.bucket(k);
        self.buckets[b].push((k, e));
        self.filled |= 1 << b;
    }

    fn pop(&mut self) -> Option<Entry> {
        if self.filled & 1 == 0 {
            if self.filled == 0 {
                return None;
            }
            let i = self.filled.trailing_zeros() as usize;
            let mut moved = std::mem::take(&mut self.buckets[i]);
            self.filled &= !(1 << i);
            self.last = moved.iter().map(|x| x.0).min()?;
            // Every key of bucket i now differs from `last` below bit i - 1.
            for x in moved.drain(..) {
                let b = self.bucket(x.0);
                self.buckets[b].push(x);
                self.filled |= 1 << b;
            }
            self.buckets[i] = moved;
        }
        let x = self.buckets[0].pop();
        if self.buckets[0].is_empty() {
            self.filled &= !1;
        }
        x.map(|x| x.1)
    }
}

/// An entry of [`BucketHeap`] as a binary heap orders it (the greatest
/// first): the least f, then the greatest g, then the greatest node and
/// parent, a total order, so that the search takes the same entries in the
/// same order whatever the heap's layout.
type Keyed = (Reverse<u64>, u64, u32, u32);

/// The open list of weighted A*, whose keys g + w h may fall below the last
/// one taken (w h is not consistent), so that a radix heap does not apply.
/// The keys are split by f into buckets of [`BUCKET_WIDTH`], each a binary
/// heap; the first non-empty bucket holds the least f, and its heap the
/// greatest entry of the order above among them: the entries come out in
/// exactly the order of one binary heap over all. What it gains is memory
/// traffic: a search pushes millions of entries, whose one heap sifts through
/// levels scattered in memory (45 % of the wall scene's search at 1°); a
/// bucket's heap is a few thousand entries, in cache.
struct BucketHeap {
    /// Bucket b holds the f in [b, b + 1) times the width; the last one every
    /// f above.
    buckets: Vec<BinaryHeap<Keyed>>,
    /// No bucket below this one holds an entry.
    lowest: usize,
}

/// The width of [`BucketHeap`]'s buckets, in metres of effector path (the
/// cost of eq. 53): about a tenth of an edge at a 1 deg step, so that a
/// bucket holds the entries of a thin band of f.
const BUCKET_WIDTH: f64 = 1e-3;

/// The most buckets: f up to 65 m apart; the last holds every f above.
const MAX_BUCKETS: usize = 1 << 16;

impl BucketHeap {
    fn new() -> BucketHeap {
        BucketHeap {
            buckets: Vec::new(),
            lowest: 0,
        }
    }

    fn push(&mut self, f: f64, e: Entry) {
        // f >= 0; a NaN (none arises) would go to bucket 0.
        let b = ((f / BUCKET_WIDTH) as usize).min(MAX_BUCKETS - 1);
        if b >= self.buckets.len() {
            self.buckets.resize_with(b + 1, BinaryHeap::new);
        }
        self.buckets[b].push((Reverse(f.to_bits()), e.g.to_bits(), e.node, e.parent));
        self.lowest = self.lowest.min(b);
    }

    fn pop(&mut self) -> Option<Entry> {
        // Past the last bucket when empty; a push brings it back.
        while self.buckets.get(self.lowest)?.is_empty() {
            self.lowest += 1;
        }
        let (_, g, node, parent) = self.buckets[self.lowest].pop()?;
        Some(Entry {
            g: f64::from_bits(g),
            node,
            parent,
        })
    }

    fn iter(&self) -> impl Iterator<Item = &Keyed> {
        self.buckets.iter().flatten()
    }
}

/// The open list of a search: the radix heap for A* (keys never decrease),
/// the bucket heap for weighted A*, whose keys g + w h may.
enum Open {
    Radix(RadixHeap),
    Buckets(BucketHeap),
}

impl Open {
    fn push(&mut self, f: f64, e: Entry) {
        match self {
            Open::Radix(r) => r.push(f, e),
            // Among equal f the larger g first.
            Open::Buckets(b) => b.push(f, e),
        }
    }

    /// The least g + h over the entries, their key being g + w h (stale
    /// entries too: that only lowers it). Infinite when empty.
    fn least_unweighted(&self, w: f64) -> f64 {
        match self {
            Open::Radix(r) => r
                .buckets
                .iter()
                .flatten()
                .map(|(k, _)| f64::from_bits(*k))
                .fold(f64::INFINITY, f64::min),
            Open::Buckets(b) => b
                .iter()
                .map(|(Reverse(k), g, _, _)| {
                    let (f, g) = (f64::from_bits(*k), f64::from_bits(*g));
                    g + (f - g).max(0.0) / w
                })
                .fold(f64::INFINITY, f64::min),
        }
    }

    fn pop(&mut self) -> Option<Entry> {
        match self {
            Open::Radix(r) => r.pop(),
            Open::Buckets(b) => b.pop(),
        }
    }
}

const NO_PARENT: u32 = u32::MAX;

/// One input u of eq. 52: its joint steps, 1 + its code Σ (u_i + 1) 3^i, and
/// the change of the key it makes (two's complement).
struct Input {
    u: [i8; MAX_JOINTS],
    code: u32,
    delta: u128,
    /// Joint 1's step, and the change of the planar key (joints 2..n).
    du1: i32,
    dplanar: isize,
    /// The joints (bit i: joint i + 1) the input turns down, and up: it
    /// leaves the grid from a configuration at the bottom of one it turns
    /// down or the top of one it turns up.
    down: u32,
    up: u32,
}

impl Search<'_> {
    /// path* from `c_init`, or why there is none.
    pub fn run(&self, c_init: &Grid, budget: Budget) -> Result<PathStar, Failure> {
        let started = Instant::now();
        let n = self.arm.joints();
        if n > MAX_PLAN_JOINTS {
            return Err(Failure::TooLarge);
        }
        // Mixed-radix keys: key = Σ j_i stride_i.
        let mut strides = [0u128; MAX_JOINTS];
        let mut s = 1u128;
        for (i, stride) in strides.iter_mut().enumerate().take(n) {
            *stride = s;
            match s.checked_mul(self.arm.grid_max(i) as u128 + 1) {
                Some(next) => s = next,
                None => return Err(Failure::TooLarge),
            }
        }
        let key_of = |c: &Grid| -> u128 { (0..n).map(|i| c[i] as u128 * strides[i]).sum() };
        let decode = |k: u128| -> Grid {
            let mut c: Grid = [0; MAX_JOINTS];
            // Most grids' keys fit 64 bits, whose division is much cheaper.
            if let Ok(mut k) = u64::try_from(k) {
                for (i, ci) in c.iter_mut().enumerate().take(n) {
                    let radix = self.arm.grid_max(i) as u64 + 1;
                    *ci = (k % radix) as i32;
                    k /= radix;
                }
            } else {
                let mut k = k;
                for (i, ci) in c.iter_mut().enumerate().take(n) {
                    let radix = self.arm.grid_max(i) as u128 + 1;
                    *ci = (k % radix) as i32;
                    k /= radix;
                }
            }
            c
        };
        // Every input but 0.
        let inputs: Vec<Input> = (0..3u32.pow(n as u32))
            .map(|code| {
                let mut u = [0i8; MAX_JOINTS];
                let mut delta = 0u128;
                let (mut dplanar, mut down, mut up) = (0isize, 0u32, 0u32);
                let mut rest = code;
                for (i, ui) in u.iter_mut().enumerate().take(n) {
                    *ui = (rest % 3) as i8 - 1;
                    rest /= 3;
                    let stride = if i == 0 {
                        0
                    } else {
                        self.arm.planar_stride(i) as isize
                    };
                    match *ui {
                        1 => {
                            delta = delta.wrapping_add(strides[i]);
                            dplanar += stride;
                            up |= 1 << i;
                        }
                        -1 => {
                            delta = delta.wrapping_sub(strides[i]);
                            dplanar -= stride;
                            down |= 1 << i;
                        }
                        _ => {}
                    }
                }
                // 0 is "no parent".
                Input {
                    u,
                    code: code + 1,
                    delta,
                    du1: i32::from(u[0]),
                    dplanar,
                    down,
                    up,
                }
            })
            .filter(|x| x.u.iter().any(|&v| v != 0))
            .collect();
        // The code of the edge from p to c (one step apart).
        let code_of = |p: &Grid, c: &Grid| -> u32 {
            (0..n)
                .rev()
                .fold(0, |a, i| 3 * a + (c[i] - p[i] + 1) as u32)
                + 1
        };

        let mut checks = 0u64;
        if let Some(hit) = self.scene.collides_at(self.arm, self.probe, c_init) {
            return Err(Failure::StartCollides(hit));
        }
        checks += 1;
        let heuristic = Heuristic::new(self.arm, self.goal, self.tolerance, self.heuristic)
            .with_cuts(self.arm, self.scene, self.probe, c_init);
        let mut store = Store::new(s, !heuristic.cuts.is_empty());
        let start = store.id(key_of(c_init));
        store.set_g(start, 0.0);
        store.set_meta(start, SEEN | FREE);
        let (_, start_h) = heuristic.eval(self.arm, c_init);
        let mut failed_edges: FxHashSet<(u32, u32)> = FxHashSet::default();
        let w = self.weight.max(1.0);
        let mut heap = if w > 1.0 {
            Open::Buckets(BucketHeap::new())
        } else {
            Open::Radix(RadixHeap::new())
        };
        heap.push(
            start_h,
            Entry {
                g: 0.0,
                node: start,
                parent: NO_PARENT,
            },
        );
        let mut expanded = 0u64;
        // The least g + h of a closed configuration a cheaper path reached.
        let mut reached_closed = f64::INFINITY;
        let mut q = [0.0; MAX_JOINTS];
        let table = self.arm.planar_table();
        let base_z = self.arm.base().z;
        while let Some(e) = heap.pop() {
            let at = e.node;
            let meta = store.meta(at);
            if meta & (CLOSED | COLLIDES) != 0 || e.g as f32 > store.g32(at) {
                continue;
            }
            let key = store.key(e.node);
            let c = decode(key);
            let effector = self.arm.effector(&c);
            let mut code = 0;
            if e.parent != NO_PARENT {
                // The lazy check: the parent's clearance, then the
                // configuration unless the parent's covers it, then the
                // edge's inside unless the parent's covers it.
                let pi = e.parent;
                let pc = decode(store.key(e.parent));
                code = code_of(&pc, &c);
                let mut pmeta = store.meta(pi);
                if pmeta & (CLEAR | NOT_CLEAR) == 0 {
                    checks += 1;
                    let clear = self
                        .scene
                        .collides_at(self.arm, &self.clear_probe, &pc)
                        .is_none();
                    let near = self.scene.near_a_device(
                        self.probe,
                        &self.arm.effector(&pc),
                        self.edge.sweep(),
                    );
                    pmeta |= if clear { CLEAR } else { NOT_CLEAR } | if near { NEAR } else { 0 };
                    store.set_meta(pi, pmeta);
                }
                let parent_clear = pmeta & CLEAR != 0;
                if meta & FREE == 0 {
                    if !parent_clear || pmeta & NEAR != 0 {
                        checks += 1;
                        if self.scene.collides_at(self.arm, self.probe, &c).is_some() {
                            store.set_meta(at, meta | COLLIDES);
                            continue;
                        }
                    }
                    store.set_meta(at, meta | FREE);
                }
                let mut edge_free = true;
                for m in (1..self.edge.steps).filter(|_| !parent_clear) {
                    checks += 1;
                    let t = f64::from(m) / f64::from(self.edge.steps);
                    self.arm.between(&pc, &c, t, &mut q);
                    if self.scene.collides(self.arm, self.probe, &q[..n]).is_some() {
                        edge_free = false;
                        break;
                    }
                }
                if !edge_free {
                    failed_edges.insert((e.parent, e.node));
                    // Offer the node again from its other closed neighbours.
                    store.set_g(at, f64::INFINITY);
                    let (_, h) = heuristic.eval(self.arm, &c);
                    for u in &inputs {
                        let Some(y) = self.neighbour(&c, &u.u) else {
                            continue;
                        };
                        let Some(yi) = store.find(key_of(&y)) else {
                            continue;
                        };
                        if store.meta(yi) & CLOSED == 0 || failed_edges.contains(&(yi, e.node)) {
                            continue;
                        }
                        let g = store.g(yi) + (effector - self.arm.effector(&y)).norm();
                        if g < store.g(e.node) {
                            store.set_g(at, g);
                            heap.push(
                                g + w * h,
                                Entry {
                                    g,
                                    node: e.node,
                                    parent: yi,
                                },
                            );
                        }
                    }
                    continue;
                }
            }
            // Close and expand.
            store.set_meta(at, (store.meta(at) & !CODE) | CLOSED | code);
            store.set_g(at, e.g);
            expanded += 1;
            let terminal = match &self.target {
                Some(t) => c[..n] == t[..n],
                None => (effector - self.goal).norm() <= self.tolerance,
            };
            if terminal {
                let lower_bound = if w > 1.0 {
                    // Less a rounding of g + w h's recovery of h.
                    let least = heap.least_unweighted(w).min(reached_closed);
                    (least * (1.0 - 1e-12)).clamp(0.0, e.g)
                } else {
                    e.g
                };
                let mut path = self.path(&store, e, &decode, &inputs, expanded, checks);
                path.lower_bound = lower_bound;
                return Ok(path);
            }
            if expanded > budget.nodes {
                return Err(Failure::NoPath {
                    nodes_expanded: expanded,
                    exhausted: false,
                });
            }
            if expanded.is_multiple_of(256) && started.elapsed() > budget.time {
                return Err(Failure::TimeLimit {
                    nodes_expanded: expanded,
                    elapsed: started.elapsed(),
                });
            }
            // Which joints are at the bottom and at the top of their range,
            // and where the planar joints are in the table.
            let (mut bottom, mut top) = (0u32, 0u32);
            for (i, &ci) in c.iter().enumerate().take(n) {
                bottom |= u32::from(ci == 0) << i;
                top |= u32::from(ci == self.arm.grid_max(i)) << i;
            }
            let planar_key = (1..n)
                .map(|i| c[i] as usize * self.arm.planar_stride(i))
                .sum::<usize>() as isize;
            for u in &inputs {
                if (u.down & bottom) | (u.up & top) != 0 {
                    continue;
                }
                let yi = store.id(key.wrapping_add(u.delta));
                let word = store.nodes[yi as usize];
                let (ym, g32) = (word as u32, f32::from_bits((word >> 32) as u32));
                // A weighted search does not reopen a closed configuration a
                // cheaper path reaches, but remembers it for the bound.
                if ym & COLLIDES != 0 || (ym & CLOSED != 0 && w == 1.0) {
                    continue;
                }
                let seen = ym & SEEN != 0;
                if seen && e.g as f32 >= g32 {
                    // No edge costs less than nothing.
                    continue;
                }
                let (rho, z) = if table.is_empty() {
                    let mut y = c;
                    for (yk, &uk) in y.iter_mut().zip(&u.u).take(n) {
                        *yk += i32::from(uk);
                    }
                    self.arm.planar(&y)
                } else {
                    // In the grid, so in the table.
                    table[(planar_key + u.dplanar) as usize]
                };
                let (j1, j3) = (c[0] + u.du1, c[2] + i32::from(u.u[2]));
                let (c1, s1) = self.arm.cos_sin(0, j1);
                let ye = Vector3::new(rho * c1, rho * s1, base_z + z);
                let g = e.g + (ye - effector).norm();
                if ym & CLOSED != 0 {
                    if (g as f32) < g32 {
                        let h = store.h(yi, || heuristic.h(self.arm, &ye, rho, z, j1, j3));
                        reached_closed = reached_closed.min(g + h);
                    }
                    continue;
                }
                if !seen || (g as f32) < g32 {
                    store.set_g(yi, g);
                    store.set_meta(yi, ym | SEEN);
                    let h = store.h(yi, || heuristic.h(self.arm, &ye, rho, z, j1, j3));
                    heap.push(
                        g + w * h,
                        Entry {
                            g,
                            node: yi,
                            parent: e.node,
                        },
                    );
                }
            }
        }
        Err(Failure::NoPath {
            nodes_expanded: expanded,
            exhausted: true,
        })
    }

    /// f(c, u) if every joint stays in its range.
    fn neighbour(&self, c: &Grid, u: &[i8; MAX_JOINTS]) -> Option<Grid> {
        let mut y = *c;
        for (i, &ui) in u.iter().enumerate().take(self.arm.joints()) {
            let j = c[i] + i32::from(ui);
            if j < 0 || j > self.arm.grid_max(i) {
                return None;
            }
            y[i] = j;
        }
        Some(y)
    }

    fn path(
        &self,
        store: &Store,
        last: Entry,
        decode: &impl Fn(u128) -> Grid,
        inputs: &[Input],
        expanded: u64,
        checks: u64,
    ) -> PathStar {
        // Back from c_F by each closed node's input code; c_init has none.
        let mut key = store.key(last.node);
        let mut configs = vec![decode(key)];
        while let Some(u) = store
            .find(key)
            .and_then(|id| inputs.iter().find(|u| u.code == store.meta(id) & CODE))
        {
            key = key.wrapping_sub(u.delta);
            configs.push(decode(key));
        }
        configs.reverse();
        PathStar {
            configs,
            effector_length: last.g,
            lower_bound: last.g,
            nodes_expanded: expanded,
            collision_checks: checks,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mill-lathe arm's shape (its joint ranges, links and base) at
    /// coarse steps.
    fn arm(step_deg: f64) -> Arm {
        Arm::new(&crate::plan::kinematics::tests::robot(step_deg))
    }

    /// Every configuration of a 3-joint grid.
    fn grid(arm: &Arm) -> Vec<Grid> {
        let mut all = Vec::new();
        for a in 0..=arm.grid_max(0) {
            for b in 0..=arm.grid_max(1) {
                for c in 0..=arm.grid_max(2) {
                    let mut g: Grid = [0; MAX_JOINTS];
                    g[..3].copy_from_slice(&[a, b, c]);
                    all.push(g);
                }
            }
        }
        all
    }

    fn neighbours(arm: &Arm, c: &Grid) -> Vec<Grid> {
        let mut out = Vec::new();
        for code in 0..27 {
            let mut y = *c;
            let mut rest = code;
            let mut ok = true;
            for (i, yi) in y.iter_mut().enumerate().take(3) {
                *yi += rest % 3 - 1;
                rest /= 3;
                ok &= *yi >= 0 && *yi <= arm.grid_max(i);
            }
            if ok && y != *c {
                out.push(y);
            }
        }
        out
    }

    #[test]
    fn the_heuristic_is_consistent_zero_on_the_terminal_set_and_admissible() {
        // Targets like the mill-lathe devices' (0.9 m out, 0.3 m above the
        // shoulder, at yaws all round, -100 deg as I's), one behind the
        // base, one near the axis and one above the shoulder.
        let targets = [
            (-100.0, 0.9, 0.8),
            (130.0, 0.9, 0.8),
            (-25.0, 0.9, 0.85),
            (179.0, 0.9, 0.8),
            (-179.0, 0.5, 1.4),
            (40.0, 0.03, 1.2),
        ];
        for step in [10.0, 15.0] {
            let arm = arm(step);
            let eps = arm.tolerance();
            let all = grid(&arm);
            for &(yaw, out, z) in &targets {
                let yaw = f64::to_radians(yaw);
                let goal = Vector3::new(out * yaw.cos(), out * yaw.sin(), z);
                let h = Heuristic::new(&arm, goal, eps, true);
                let mut dist: FxHashMap<Grid, f64> = FxHashMap::default();
                for c in &all {
                    let (e, hc) = h.eval(&arm, c);
                    assert!((e - arm.effector(c)).norm() < 1e-12);
                    let straight = ((e - goal).norm() - eps).max(0.0);
                    assert!(hc >= straight);
                    if (e - goal).norm() <= eps {
                        assert_eq!(hc, 0.0, "h > 0 on the terminal set");
                        dist.insert(*c, 0.0);
                    }
                    for y in neighbours(&arm, c) {
                        let (ey, hy) = h.eval(&arm, &y);
                        let k = (e - ey).norm();
                        assert!(
                            hc <= k + hy + 1e-12,
                            "step {step}: h({c:?}) = {hc} > {k} + h({y:?}) = {hy}"
                        );
                    }
                }
                // Admissible: h <= the exact cost-to-go of the free grid
                // (Dijkstra from the terminal set; the graph is symmetric).
                let mut heap: Vec<(f64, Grid)> = dist.iter().map(|(c, d)| (*d, *c)).collect();
                while let Some(i) = (0..heap.len()).min_by(|&a, &b| heap[a].0.total_cmp(&heap[b].0))
                {
                    let (d, c) = heap.swap_remove(i);
                    if d > dist[&c] {
                        continue;
                    }
                    for y in neighbours(&arm, &c) {
                        let dy = d + (arm.effector(&c) - arm.effector(&y)).norm();
                        if dist.get(&y).is_none_or(|&old| dy < old) {
                            dist.insert(y, dy);
                            heap.push((dy, y));
                        }
                    }
                    if heap.len() > 4096 {
                        heap.retain(|(d, c)| *d <= dist[c]);
                    }
                }
                for (c, d) in &dist {
                    let (_, hc) = h.eval(&arm, c);
                    assert!(hc <= d + 1e-9, "h({c:?}) = {hc} > cost-to-go {d}");
                }
            }
        }
        // At the mill-lathe's 1-degree steps the swing bound is stronger
        // than the straight line for the swing from O (yaw 130 deg) to I
        // (yaw -100 deg), which must go the long way round.
        let arm = arm(1.0);
        let yaw = f64::to_radians(-100.0);
        let goal = Vector3::new(0.9 * yaw.cos(), 0.9 * yaw.sin(), 0.8);
        let h = Heuristic::new(&arm, goal, arm.tolerance(), true);
        let mut c: Grid = [0; MAX_JOINTS];
        c[0] = 310;
        let mut stronger = false;
        for b in 0..=arm.grid_max(1) {
            for k in 0..=arm.grid_max(2) {
                (c[1], c[2]) = (b, k);
                let (e, hc) = h.eval(&arm, &c);
                if ((e.x.hypot(e.y)) - 0.9).abs() < 0.02 {
                    stronger |= hc > (e - goal).norm() - arm.tolerance() + 0.05;
                }
            }
        }
        assert!(stronger, "the swing bound adds nothing from O to I");
    }

    /// The wall scene of the planning tests (`tests/it/plan_scenes.rs`) at
    /// `step` degrees: a wall across the straight line from A to E.
    fn wall_cell(step: f64) -> crate::cell::Cell {
        let tolerance = 0.5 * step.to_radians() * 3.2;
        let text = format!(
            r#"
name = "wall"
[[part]]
name = "p"
mass = 1
size = [0.08, 0.08, 0.12]
[[device]]
name = "I"
kind = "feeder"
position = [0.0, -0.9, 0.8]
[[device]]
name = "A"
kind = "machine"
position = [0.0, 0.9, 0.8]
tooling_time = 60
[[device]]
name = "O"
kind = "output"
position = [-0.9, 0.0, 0.8]
[[position]]
name = "parking"
position = [0.3, 0.0, 1.3]
[[position]]
name = "E"
position = [0.9, 0.0, 0.8]
[motion]
goal_tolerance = {tolerance}
[[obstacle]]
name = "wall"
[[obstacle.body]]
box = [0.1, 0.8, 2.0]
at = [0.53, 0.53, 1.0]
rpy_deg = [0, 0, -45]
[robot]
base_height = 0.5
link_radius = 0.04
pickup_time = 1
place_time = 1
parking = "parking"
[[robot.joint]]
min_deg = -180
max_deg = 180
step_deg = {step}
torque_max = 100
[[robot.joint]]
min_deg = -30
max_deg = 80
step_deg = {step}
torque_max = 200
[[robot.joint]]
min_deg = -160
max_deg = 160
step_deg = {step}
torque_max = 100
[[robot.link]]
length = 0.7
mass = 8
[[robot.link]]
length = 0.6
mass = 5
"#
        );
        match crate::cell::parse(crate::diag::FileId(0), &text) {
            Ok(c) => c,
            Err(d) => panic!("the wall cell is valid: {d:?}"),
        }
    }

    #[test]
    fn the_cut_bound_is_consistent_on_feasible_edges_and_zero_on_the_terminal_set() {
        // Around the wall, A -> E (empty and holding) and E -> A: every
        // configuration of the 5-degree grid and every edge between two
        // feasible ones.
        let cell = wall_cell(5.0);
        let planner = crate::plan::planned::Planner::new(&cell, crate::diag::FileId(0));
        let idx = |n: &str| {
            cell.position_names()
                .position(|p| p == n)
                .unwrap_or_else(|| panic!("no position {n}"))
        };
        let arm = &planner.arm;
        let all = grid(arm);
        for (from, to, holding) in [("A", "E", false), ("A", "E", true), ("E", "A", false)] {
            let (f, t) = (idx(from), idx(to));
            let probe = planner.probe(f, t, holding);
            let c_init = planner
                .start_at(f)
                .unwrap_or_else(|d| panic!("{from}: {}", d.message));
            let goal = planner.point(t);
            let eps = planner.tolerance;
            let plain = Heuristic::new(arm, goal, eps, true);
            let h = Heuristic::new(arm, goal, eps, true).with_cuts(
                arm,
                &planner.scene,
                &probe,
                &c_init,
            );
            assert!(!h.cuts.is_empty(), "{from} -> {to}: no cut");
            let (_, h0) = h.eval(arm, &c_init);
            let (_, p0) = plain.eval(arm, &c_init);
            assert!(h0 > p0 + 0.2, "{from} -> {to}: h(c_init) {h0} against {p0}");
            let feasible: FxHashSet<Grid> = all
                .iter()
                .filter(|c| planner.scene.collides_at(arm, &probe, c).is_none())
                .copied()
                .collect();
            let mut edges = 0;
            for c in &feasible {
                let (e, hc) = h.eval(arm, c);
                let (_, pc) = plain.eval(arm, c);
                assert!(hc >= pc);
                if (e - goal).norm() <= eps {
                    assert_eq!(hc, 0.0, "h > 0 on the terminal set");
                }
                for y in neighbours(arm, c).iter().filter(|y| feasible.contains(*y)) {
                    let (ey, hy) = h.eval(arm, y);
                    let k = (e - ey).norm();
                    assert!(
                        hc <= k + hy + 1e-9,
                        "{from} -> {to}: h({c:?}) = {hc} > {k} + h({y:?}) = {hy}"
                    );
                    edges += 1;
                }
            }
            assert!(edges > 100_000, "{edges} edges");
        }
    }

    proptest::proptest! {
        /// The bucket heap takes its entries in exactly the order of one
        /// binary heap over all, with keys falling below the last taken, ties
        /// in f (broken by g, node, parent), keys in the same bucket and past
        /// the last bucket.
        #[test]
        fn the_bucket_heap_takes_entries_in_a_binary_heaps_order(
            ops in proptest::collection::vec((0u32..4, 0u32..200_000, 0u32..4, 0u32..8), 1..400)
        ) {
            let mut buckets = BucketHeap::new();
            let mut one: BinaryHeap<Keyed> = BinaryHeap::new();
            for (op, f, g, node) in ops {
                if op == 0 {
                    let taken = buckets.pop().map(|e| (e.g.to_bits(), e.node, e.parent));
                    let want = one.pop().map(|(_, g, node, parent)| (g, node, parent));
                    proptest::prop_assert_eq!(taken, want);
                } else {
                    // f from 0 to 100 m in 0.5 mm: some share a bucket, some
                    // pass the last one.
                    let f = f64::from(f) * 5e-4;
                    let e = Entry { g: f64::from(g) * 0.25, node, parent: op };
                    buckets.push(f, e);
                    one.push((Reverse(f.to_bits()), e.g.to_bits(), e.node, e.parent));
                }
            }
            while let Some(want) = one.pop() {
                let e = buckets.pop().map(|e| (e.g.to_bits(), e.node, e.parent));
                proptest::prop_assert_eq!(e, Some((want.1, want.2, want.3)));
            }
            proptest::prop_assert!(buckets.pop().is_none());
        }
    }
}
