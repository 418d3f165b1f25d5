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

use super::kinematics::{Arm, Grid};
use super::scene::{Hit, Probe, Workscene};
use crate::cell::MAX_JOINTS;
use nalgebra::Vector3;
use rustc_hash::{FxHashMap, FxHashSet};
use std::cmp::Ordering;
use std::collections::BinaryHeap;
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

/// Node indices by key: a dense table for grids of at most 2^26
/// configurations (its pages are only allocated where the search goes), a
/// hash map beyond.
enum Index {
    Dense(Vec<u32>),
    Hash(FxHashMap<u128, u32>),
}

impl Index {
    fn new(size: u128) -> Index {
        if size <= 1 << 26 {
            // Zeroed memory comes from the allocator untouched; 0 is "absent".
            Index::Dense(vec![0; size as usize])
        } else {
            Index::Hash(FxHashMap::default())
        }
    }

    fn get(&self, key: u128) -> Option<u32> {
        match self {
            Index::Dense(v) => v.get(key as usize).and_then(|&i| i.checked_sub(1)),
            Index::Hash(m) => m.get(&key).copied(),
        }
    }

    fn insert(&mut self, key: u128, i: u32) {
        match self {
            // Stored as i + 1; the node count stays below u32::MAX by the budget.
            Index::Dense(v) => v[key as usize] = i + 1,
            Index::Hash(m) => {
                m.insert(key, i);
            }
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
struct Node {
    key: u128,
    effector: Vector3<f64>,
    g: f64,
    parent: u32,
    state: State,
    clear: Clear,
    closed: bool,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum State {
    Unknown,
    Free,
    Collides,
}

/// Whether a node is clear: free with every shape grown by the whole edge
/// sweep, so that every edge from it is free without interpolating.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Clear {
    Unknown,
    Yes,
    No,
}

#[derive(Clone, Copy)]
struct Entry {
    f: f64,
    g: f64,
    node: u32,
    parent: u32,
}

impl PartialEq for Entry {
    fn eq(&self, o: &Entry) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Entry) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    /// The max-heap's top is the smallest f, then the largest g (deeper
    /// nodes first among equal f, which shortens plateaus).
    fn cmp(&self, o: &Entry) -> Ordering {
        o.f.total_cmp(&self.f)
            .then(self.g.total_cmp(&o.g))
            .then(o.node.cmp(&self.node))
    }
}

const NO_PARENT: u32 = u32::MAX;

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
        let decode = |mut k: u128| -> Grid {
            let mut c: Grid = [0; MAX_JOINTS];
            for (i, ci) in c.iter_mut().enumerate().take(n) {
                let radix = self.arm.grid_max(i) as u128 + 1;
                *ci = (k % radix) as i32;
                k /= radix;
            }
            c
        };
        // Every input but 0.
        let inputs: Vec<[i8; MAX_JOINTS]> = (1..3usize.pow(n as u32))
            .map(|mut code| {
                let mut u = [0i8; MAX_JOINTS];
                for ui in u.iter_mut().take(n) {
                    *ui = (code % 3) as i8 - 1;
                    code /= 3;
                }
                u
            })
            .filter(|u| u.iter().any(|&x| x != 0))
            .collect();

        let mut checks = 0u64;
        if let Some(hit) = self.scene.collides_at(self.arm, self.probe, c_init) {
            return Err(Failure::StartCollides(hit));
        }
        checks += 1;
        let start_eff = self.arm.effector(c_init);
        let mut nodes = vec![Node {
            key: key_of(c_init),
            effector: start_eff,
            g: 0.0,
            parent: NO_PARENT,
            state: State::Free,
            clear: Clear::Unknown,
            closed: false,
        }];
        let mut index = Index::new(s);
        index.insert(nodes[0].key, 0);
        let mut failed_edges: FxHashSet<(u32, u32)> = FxHashSet::default();
        let mut heap = BinaryHeap::new();
        heap.push(Entry {
            f: self.h(&start_eff),
            g: 0.0,
            node: 0,
            parent: NO_PARENT,
        });
        let mut expanded = 0u64;
        let mut q = [0.0; MAX_JOINTS];
        while let Some(e) = heap.pop() {
            let node = nodes[e.node as usize];
            if node.closed || node.state == State::Collides || e.g > node.g {
                continue;
            }
            let c = decode(node.key);
            if e.parent != NO_PARENT {
                // The lazy check: the configuration, then the edge's inside.
                if node.state == State::Unknown {
                    checks += 1;
                    let free = self.scene.collides_at(self.arm, self.probe, &c).is_none();
                    nodes[e.node as usize].state = if free { State::Free } else { State::Collides };
                    if !free {
                        continue;
                    }
                }
                let pc = decode(nodes[e.parent as usize].key);
                let parent_clear = match nodes[e.parent as usize].clear {
                    Clear::Yes => true,
                    Clear::No => false,
                    Clear::Unknown => {
                        checks += 1;
                        let clear = self
                            .scene
                            .collides_at(self.arm, &self.clear_probe, &pc)
                            .is_none();
                        nodes[e.parent as usize].clear = if clear { Clear::Yes } else { Clear::No };
                        clear
                    }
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
                    nodes[e.node as usize].g = f64::INFINITY;
                    for u in &inputs {
                        let Some(y) = self.neighbour(&c, u) else {
                            continue;
                        };
                        let Some(yi) = index.get(key_of(&y)) else {
                            continue;
                        };
                        let yn = nodes[yi as usize];
                        if !yn.closed || failed_edges.contains(&(yi, e.node)) {
                            continue;
                        }
                        let g = yn.g + (node.effector - yn.effector).norm();
                        if g < nodes[e.node as usize].g {
                            nodes[e.node as usize].g = g;
                            heap.push(Entry {
                                f: g + self.h(&node.effector),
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
            let here = &mut nodes[e.node as usize];
            here.closed = true;
            here.parent = e.parent;
            here.g = e.g;
            expanded += 1;
            if (node.effector - self.goal).norm() <= self.tolerance {
                return Ok(self.path(&nodes, e.node, &decode, expanded, checks));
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
                let Some(y) = self.neighbour(&c, u) else {
                    continue;
                };
                let ykey = key_of(&y);
                let yi = match index.get(ykey) {
                    Some(yi) => yi,
                    None => {
                        let yi = nodes.len() as u32;
                        nodes.push(Node {
                            key: ykey,
                            effector: self.arm.effector(&y),
                            g: f64::INFINITY,
                            parent: NO_PARENT,
                            state: State::Unknown,
                            clear: Clear::Unknown,
                            closed: false,
                        });
                        index.insert(ykey, yi);
                        yi
                    }
                };
                let yn = &mut nodes[yi as usize];
                if yn.closed || yn.state == State::Collides {
                    continue;
                }
                let g = e.g + (yn.effector - node.effector).norm();
                if g < yn.g {
                    yn.g = g;
                    let f = g + self.h(&yn.effector);
                    heap.push(Entry {
                        f,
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
        nodes: &[Node],
        last: u32,
        decode: &impl Fn(u128) -> Grid,
        expanded: u64,
        checks: u64,
    ) -> PathStar {
        let mut configs = Vec::new();
        let mut at = last;
        while at != NO_PARENT {
            configs.push(decode(nodes[at as usize].key));
            at = nodes[at as usize].parent;
        }
        configs.reverse();
        PathStar {
            configs,
            effector_length: nodes[last as usize].g,
            nodes_expanded: expanded,
            collision_checks: checks,
        }
    }
}
