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
use super::scene::{Hit, Probe, Workscene};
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
    /// Sparse only: ids by key and keys by id.
    ids: Option<(FxHashMap<u128, u32>, Vec<u128>)>,
}

impl Store {
    fn new(size: u128) -> Store {
        if size <= DENSE_LIMIT {
            // Zeroed memory comes from the allocator untouched; meta 0 is
            // "never seen".
            Store {
                nodes: vec![0; size as usize],
                ids: None,
            }
        } else {
            Store {
                nodes: Vec::new(),
                ids: Some((FxHashMap::default(), Vec::new())),
            }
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
        }
    }

    /// The effector P_{n+1}(c) and h(c).
    pub(crate) fn eval(&self, arm: &Arm, c: &Grid) -> (Vector3<f64>, f64) {
        let (rho, z) = arm.planar(c);
        let e = arm.effector(c);
        (e, self.h(arm, &e, rho, z, c[0]))
    }

    /// h of the configuration with effector `e`, at (ρ, z) in the arm plane
    /// and joint 1 at grid index `j1`.
    fn h(&self, arm: &Arm, e: &Vector3<f64>, rho: f64, z: f64, j1: i32) -> f64 {
        if !self.on {
            return 0.0;
        }
        let mut d = (e - self.goal).norm();
        if let Some(s) = &self.swing {
            let (c1, s1) = arm.cos_sin(0, j1);
            d = d.max(s.bound(rho, z, arm.angle(0, j1), c1, s1));
        }
        (d - self.tolerance).max(0.0)
    }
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
        // Which signs of ρ a terminal configuration may have: its (|ρ|, z)
        // lies within ε of (r_F, z_F).
        let (mut pos, mut neg) = (true, true);
        if arm.planar_size() <= SHEET_SCAN_LIMIT {
            (pos, neg) = (false, false);
            let mut c: Grid = [0; MAX_JOINTS];
            let eps2 = (tolerance + 1e-9).powi(2);
            'scan: loop {
                let (rho, z) = arm.planar(&c);
                if (rho.abs() - r_f).powi(2) + (z - z_f).powi(2) <= eps2 {
                    if rho < 0.0 {
                        neg = true;
                    } else {
                        pos = true;
                    }
                }
                let mut i = 1;
                loop {
                    if i >= arm.joints() {
                        break 'scan;
                    }
                    if c[i] < arm.grid_max(i) {
                        c[i] += 1;
                        break;
                    }
                    c[i] = 0;
                    i += 1;
                }
            }
        }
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
        let heuristic = Heuristic::new(self.arm, self.goal, self.tolerance, self.heuristic);
        let mut store = Store::new(s);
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
                let j1 = c[0] + u.du1;
                let (c1, s1) = self.arm.cos_sin(0, j1);
                let ye = Vector3::new(rho * c1, rho * s1, base_z + z);
                let g = e.g + (ye - effector).norm();
                if ym & CLOSED != 0 {
                    if (g as f32) < g32 {
                        reached_closed =
                            reached_closed.min(g + heuristic.h(self.arm, &ye, rho, z, j1));
                    }
                    continue;
                }
                if !seen || (g as f32) < g32 {
                    store.set_g(yi, g);
                    store.set_meta(yi, ym | SEEN);
                    heap.push(
                        g + w * heuristic.h(self.arm, &ye, rho, z, j1),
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
