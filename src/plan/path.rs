//! The collision-free path planner: A* (eq. 52-53) over the implicit
//! state-transition graph of the discrete kinematic model, from c_init to the
//! terminal set C_F, giving path* (eq. 51).
//!
//! - Successors (eq. 52): f(c, u) for every input u in {-1, 0, +1}^n but 0
//!   that keeps every joint in its range (a clamped input of eq. 44 gives a
//!   state that another input gives too).
//! - Arc cost: the Euclidean distance between the effector's positions at c
//!   and f(c, u); k(c) is their sum along the path (eq. 53).
//! - Heuristic: h(c) = max(0, |P_{n+1}(c) - P_final| - ε), the straight-line
//!   distance less the terminal tolerance ε: it never overestimates and is
//!   consistent (1-Lipschitz in the effector's position), so the first
//!   terminal configuration taken from the queue ends a shortest path.
//! - Terminal set C_F (eq. 49): the configurations whose effector lies within
//!   ε of P_final, ε = [`Arm::tolerance`].
//! - Feasibility (eq. 50) of configurations AND edges, checked lazily: a
//!   configuration reached by an edge is checked, with the edge, only when it
//!   is taken from the queue ([`EdgeCheck`]). An edge whose check fails is
//!   remembered, and its end is offered again from its other closed
//!   neighbours, so that laziness loses no path.
//! - A node budget and a time budget end a hopeless search.
//!
//! The search state (g, the collision and clear flags, the input from the
//! parent) is kept per configuration in flat arrays indexed by the
//! configuration's mixed-radix key, for grids of up to 2^25 configurations:
//! a node's successors are then a few cache lines apart, not scattered over
//! a hash table. Larger grids fall back to a hash map from keys to ids.

use super::kinematics::{Arm, Grid};
use super::scene::{Hit, Probe, Workscene};
use crate::cell::MAX_JOINTS;
use nalgebra::Vector3;
use rustc_hash::{FxHashMap, FxHashSet};
use std::time::{Duration, Instant};

/// The most joints the planner takes: 3^8 - 1 = 6,560 successors per node.
pub const MAX_PLAN_JOINTS: usize = 8;

/// When a search gives up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Budget {
    /// Nodes expanded (taken from the queue, found feasible and closed).
    pub nodes: u64,
    pub time: Duration,
}

impl Default for Budget {
    /// 3,000,000 nodes or 60 s, whichever comes first.
    fn default() -> Budget {
        Budget {
            nodes: 3_000_000,
            time: Duration::from_secs(60),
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
/// A shortcut first: if c is free with every shape grown by the whole sweep
/// (2 × margin × steps), every edge from c is free (no point moves farther
/// along it), and the points inside are not tested. That test is made once
/// per expanded node.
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
    /// The whole sweep of one edge: the margin that makes c's test cover
    /// every edge from c.
    pub fn sweep(&self) -> f64 {
        2.0 * self.margin * f64::from(self.steps)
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
    /// No terminal configuration was reached: the budget ran out, or
    /// (`exhausted`) every configuration reachable from c_init was expanded.
    NoPath {
        nodes_expanded: u64,
        exhausted: bool,
        elapsed: Duration,
    },
}

/// The dense store is used for grids of at most this many configurations
/// (12 bytes each, allocated zeroed: the pages the search never touches are
/// never mapped); a hash map beyond.
const DENSE_LIMIT: u128 = 1 << 25;

/// Bits of a configuration's search state ([`Store::meta`]); the low 16 bits
/// are 1 + the input code Σ (u_i + 1) 3^i of the edge from its parent, once
/// closed (0: none, c_init).
const CODE: u32 = 0xFFFF;
/// `g` holds the best known cost (unset: infinite).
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

/// The search state of every configuration: g and the state bits by node id.
/// Dense: the id is the configuration's key, the arrays cover the grid.
/// Sparse: ids are given out in order of discovery.
struct Store {
    g: Vec<f64>,
    meta: Vec<u32>,
    /// Sparse only: ids by key and keys by id.
    ids: Option<(FxHashMap<u128, u32>, Vec<u128>)>,
}

impl Store {
    fn new(size: u128) -> Store {
        if size <= DENSE_LIMIT {
            // Zeroed memory comes from the allocator untouched; meta 0 is
            // "never seen".
            Store {
                g: vec![0.0; size as usize],
                meta: vec![0; size as usize],
                ids: None,
            }
        } else {
            Store {
                g: Vec::new(),
                meta: Vec::new(),
                ids: Some((FxHashMap::default(), Vec::new())),
            }
        }
    }

    /// The id of the configuration `key`, given out if it has none yet.
    fn id(&mut self, key: u128) -> u32 {
        match &mut self.ids {
            // Dense keys are below DENSE_LIMIT < u32::MAX.
            None => key as u32,
            Some((ids, keys)) => *ids.entry(key).or_insert_with(|| {
                // The node count stays below u32::MAX by the budget.
                keys.push(key);
                self.g.push(0.0);
                self.meta.push(0);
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

    /// g, or infinity if never reached.
    fn g(&self, id: u32) -> f64 {
        if self.meta[id as usize] & SEEN != 0 {
            self.g[id as usize]
        } else {
            f64::INFINITY
        }
    }
}

/// One move's search problem.
pub struct Search<'a> {
    pub arm: &'a Arm,
    pub scene: &'a Workscene,
    pub probe: &'a Probe,
    /// `probe` with the margin grown to the whole edge sweep.
    pub clear_probe: Probe,
    pub edge: EdgeCheck,
    pub goal: Vector3<f64>,
    /// ε: the terminal tolerance.
    pub tolerance: f64,
    /// Use the heuristic (A*); without it the search is Dijkstra's.
    pub heuristic: bool,
}

#[derive(Clone, Copy)]
struct Entry {
    f: f64,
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
}

impl RadixHeap {
    fn new() -> RadixHeap {
        RadixHeap {
            last: 0,
            buckets: (0..=64).map(|_| Vec::new()).collect(),
        }
    }

    fn bucket(&self, k: u64) -> usize {
        (64 - (k ^ self.last).leading_zeros()) as usize
    }

    fn push(&mut self, e: Entry) {
        let k = e.f.to_bits().max(self.last);
        let b = self.bucket(k);
        self.buckets[b].push((k, e));
    }

    fn pop(&mut self) -> Option<Entry> {
        if self.buckets[0].is_empty() {
            let i = (1..self.buckets.len()).find(|&i| !self.buckets[i].is_empty())?;
            let mut moved = std::mem::take(&mut self.buckets[i]);
            self.last = moved.iter().map(|x| x.0).min()?;
            // Every key of bucket i now differs from `last` below bit i - 1.
            for x in moved.drain(..) {
                let b = self.bucket(x.0);
                self.buckets[b].push(x);
            }
            self.buckets[i] = moved;
        }
        self.buckets[0].pop().map(|x| x.1)
    }
}

const NO_PARENT: u32 = u32::MAX;

/// One input u of eq. 52: its joint steps, 1 + its code Σ (u_i + 1) 3^i, and
/// the change of the key it makes (two's complement).
struct Input {
    u: [i8; MAX_JOINTS],
    code: u32,
    delta: u128,
}

impl Search<'_> {
    fn h(&self, e: &Vector3<f64>) -> f64 {
        if self.heuristic {
            ((e - self.goal).norm() - self.tolerance).max(0.0)
        } else {
            0.0
        }
    }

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
                let mut rest = code;
                for (i, ui) in u.iter_mut().enumerate().take(n) {
                    *ui = (rest % 3) as i8 - 1;
                    rest /= 3;
                    delta = match *ui {
                        1 => delta.wrapping_add(strides[i]),
                        -1 => delta.wrapping_sub(strides[i]),
                        _ => delta,
                    };
                }
                // 0 is "no parent".
                Input {
                    u,
                    code: code + 1,
                    delta,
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
        let mut store = Store::new(s);
        let start = store.id(key_of(c_init));
        store.g[start as usize] = 0.0;
        store.meta[start as usize] = SEEN | FREE;
        let start_eff = self.arm.effector(c_init);
        let mut failed_edges: FxHashSet<(u32, u32)> = FxHashSet::default();
        let mut heap = RadixHeap::new();
        heap.push(Entry {
            f: self.h(&start_eff),
            g: 0.0,
            node: start,
            parent: NO_PARENT,
        });
        let mut expanded = 0u64;
        let mut q = [0.0; MAX_JOINTS];
        while let Some(e) = heap.pop() {
            let at = e.node as usize;
            let meta = store.meta[at];
            if meta & (CLOSED | COLLIDES) != 0 || e.g > store.g[at] {
                continue;
            }
            let key = store.key(e.node);
            let c = decode(key);
            let effector = self.arm.effector(&c);
            let mut code = 0;
            if e.parent != NO_PARENT {
                // The lazy check: the configuration, then the edge's inside.
                if meta & FREE == 0 {
                    checks += 1;
                    if self.scene.collides_at(self.arm, self.probe, &c).is_some() {
                        store.meta[at] |= COLLIDES;
                        continue;
                    }
                    store.meta[at] |= FREE;
                }
                let pi = e.parent as usize;
                let pc = decode(store.key(e.parent));
                code = code_of(&pc, &c);
                let parent_clear = if store.meta[pi] & CLEAR != 0 {
                    true
                } else if store.meta[pi] & NOT_CLEAR != 0 {
                    false
                } else {
                    checks += 1;
                    let clear = self
                        .scene
                        .collides_at(self.arm, &self.clear_probe, &pc)
                        .is_none();
                    store.meta[pi] |= if clear { CLEAR } else { NOT_CLEAR };
                    clear
                };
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
                    store.g[at] = f64::INFINITY;
                    let h = self.h(&effector);
                    for u in &inputs {
                        let Some(y) = self.neighbour(&c, &u.u) else {
                            continue;
                        };
                        let Some(yi) = store.find(key_of(&y)) else {
                            continue;
                        };
                        if store.meta[yi as usize] & CLOSED == 0
                            || failed_edges.contains(&(yi, e.node))
                        {
                            continue;
                        }
                        let g = store.g[yi as usize] + (effector - self.arm.effector(&y)).norm();
                        if g < store.g(e.node) {
                            store.g[at] = g;
                            heap.push(Entry {
                                f: g + h,
                                g,
                                node: e.node,
                                parent: yi,
                            });
                        }
                    }
                    continue;
                }
            }
            // Close and expand.
            store.meta[at] = (store.meta[at] & !CODE) | CLOSED | code;
            store.g[at] = e.g;
            expanded += 1;
            if (effector - self.goal).norm() <= self.tolerance {
                return Ok(self.path(&store, e.node, &decode, &inputs, expanded, checks));
            }
            if expanded > budget.nodes
                || (expanded.is_multiple_of(256) && started.elapsed() > budget.time)
            {
                return Err(Failure::NoPath {
                    nodes_expanded: expanded,
                    exhausted: false,
                    elapsed: started.elapsed(),
                });
            }
            for u in &inputs {
                let Some(y) = self.neighbour(&c, &u.u) else {
                    continue;
                };
                let yi = store.id(key.wrapping_add(u.delta));
                let ym = store.meta[yi as usize];
                if ym & (CLOSED | COLLIDES) != 0 {
                    continue;
                }
                let ye = self.arm.effector(&y);
                let g = e.g + (ye - effector).norm();
                if ym & SEEN == 0 || g < store.g[yi as usize] {
                    store.g[yi as usize] = g;
                    store.meta[yi as usize] = ym | SEEN;
                    heap.push(Entry {
                        f: g + self.h(&ye),
                        g,
                        node: yi,
                        parent: e.node,
                    });
                }
            }
        }
        Err(Failure::NoPath {
            nodes_expanded: expanded,
            exhausted: true,
            elapsed: started.elapsed(),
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
        last: u32,
        decode: &impl Fn(u128) -> Grid,
        inputs: &[Input],
        expanded: u64,
        checks: u64,
    ) -> PathStar {
        // Back from c_F by each closed node's input code; c_init has none.
        let mut key = store.key(last);
        let mut configs = vec![decode(key)];
        while let Some(u) = store.find(key).and_then(|id| {
            inputs
                .iter()
                .find(|u| u.code == store.meta[id as usize] & CODE)
        }) {
            key = key.wrapping_sub(u.delta);
            configs.push(decode(key));
        }
        configs.reverse();
        PathStar {
            configs,
            effector_length: store.g[last as usize],
            nodes_expanded: expanded,
            collision_checks: checks,
        }
    }
}
