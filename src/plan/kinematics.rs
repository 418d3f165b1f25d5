//! The discrete kinematic model of the arm, M_robot = (U, C, f) of the paper
//! (eq. 37-48), and its skeleton (eq. 35-36), on nalgebra.
//!
//! - A joint's state is its grid index j_i in J_i = {0, ..., N_i} (eq. 41): the
//!   angle is q_i = q_i^min + j_i dq_i, with N_i = floor((q_i^max - q_i^min) / dq_i).
//! - An input u in {-1, 0, +1}^n moves every joint by at most one step; the
//!   one-step transition [`Arm::transition`] is λ_i of eq. 44 joint by joint
//!   (a joint at its limit stays there).
//! - The skeleton c = (P_1, ..., P_{n+1}) (eq. 35) follows TORPL.md section 1a:
//!   joint 1 turns the arm plane about z (q1 = 0: the plane holds +x), joint 2
//!   sets link 1's elevation above the horizontal, joint i > 2 link i-1's angle
//!   against link i-2. Joints 1 and 2 both sit at the base point
//!   (0, 0, base_height), so P_1 = P_2; P_{i+1} is the far end of link i-1 and
//!   P_{n+1} the effector.

use crate::cell::{MAX_JOINTS, Robot};
use nalgebra::Vector3;

/// A configuration of the discrete model: the grid index j_i of each joint
/// (eq. 41); entries past the arm's n joints are 0.
pub type Grid = [i32; MAX_JOINTS];

/// The arm's kinematics, with the grid of every joint.
#[derive(Clone, Debug)]
pub struct Arm {
    n: usize,
    base_height: f64,
    /// l_1 .. l_{n-1}.
    lengths: Vec<f64>,
    min: Vec<f64>,
    step: Vec<f64>,
    /// N_i of eq. 41.
    count: Vec<i32>,
    /// cos and sin of q_i at every grid index, per joint.
    trig: Vec<Vec<(f64, f64)>>,
    /// [`Arm::planar`] of every planar configuration (joints 2..n) by its
    /// planar key Σ_{i>=2} j_i stride_i, for planar grids of at most
    /// [`PLANAR_TABLE_LIMIT`] configurations (empty beyond): the A* search
    /// asks for it at every successor.
    planar_table: Vec<(f64, f64)>,
    /// The strides of the planar key (joint 2's is 1; 0 for joint 1).
    planar_stride: [usize; MAX_JOINTS],
    pub link_radius: f64,
}

/// The largest planar grid tabulated (16 bytes per configuration: 16 MiB).
pub const PLANAR_TABLE_LIMIT: u64 = 1 << 20;

impl Arm {
    pub fn new(robot: &Robot) -> Arm {
        let n = robot.joints.len().min(MAX_JOINTS);
        let mut min = Vec::with_capacity(n);
        let mut step = Vec::with_capacity(n);
        let mut count = Vec::with_capacity(n);
        let mut trig = Vec::with_capacity(n);
        for j in &robot.joints[..n] {
            // The validator keeps (max - min) / step <= 100,000 and step > 0.
            let steps = ((j.max - j.min) / j.step + 1e-9).floor().max(0.0) as i32;
            min.push(j.min);
            step.push(j.step);
            count.push(steps);
            trig.push(
                (0..=steps)
                    .map(|k| {
                        let (s, c) = (j.min + f64::from(k) * j.step).sin_cos();
                        (c, s)
                    })
                    .collect(),
            );
        }
        let mut planar_stride = [0usize; MAX_JOINTS];
        let mut s = 1usize;
        for i in 1..n {
            planar_stride[i] = s;
            // planar_size bounds the product when the table is built; beyond,
            // the strides are not used.
            s = s.saturating_mul(count[i] as usize + 1);
        }
        let mut arm = Arm {
            n,
            base_height: robot.base_height,
            lengths: robot.links.iter().map(|l| l.length).collect(),
            min,
            step,
            count,
            trig,
            planar_table: Vec::new(),
            planar_stride,
            link_radius: robot.link_radius,
        };
        if arm.planar_size() <= PLANAR_TABLE_LIMIT {
            let mut table = Vec::with_capacity(arm.planar_size() as usize);
            let mut c: Grid = [0; MAX_JOINTS];
            // The odometer over joints 2..n visits keys in increasing order.
            loop {
                table.push(arm.planar_computed(&c));
                let mut i = 1;
                while i < n && c[i] == arm.count[i] {
                    c[i] = 0;
                    i += 1;
                }
                if i >= n {
                    break;
                }
                c[i] += 1;
            }
            arm.planar_table = table;
        }
        arm
    }

    /// n, the number of joints.
    pub fn joints(&self) -> usize {
        self.n
    }

    /// N_i: joint i's largest grid index (0-based i).
    pub fn grid_max(&self, i: usize) -> i32 {
        self.count[i]
    }

    /// Steps `c` to the grid's next configuration, joints `from` and up
    /// counted as the digits of a mixed-radix number (joint `from` the
    /// lowest), the joints below `from` untouched; false when it wrapped
    /// past the last, every such configuration visited (`c` back at 0).
    pub fn advance(&self, c: &mut Grid, from: usize) -> bool {
        for (digit, &top) in c[..self.joints()].iter_mut().zip(&self.count).skip(from) {
            if *digit < top {
                *digit += 1;
                return true;
            }
            *digit = 0;
        }
        false
    }

    /// dq_i (rad).
    pub fn step(&self, i: usize) -> f64 {
        self.step[i]
    }

    /// Joint i's range [q_i^min, q_i^max] on the grid (rad).
    pub fn limits(&self, i: usize) -> (f64, f64) {
        (self.min[i], self.angle(i, self.count[i]))
    }

    /// q_i at grid index j (rad).
    pub fn angle(&self, i: usize, j: i32) -> f64 {
        self.min[i] + f64::from(j) * self.step[i]
    }

    /// cos and sin of q_i at grid index j, from the tables.
    pub fn cos_sin(&self, i: usize, j: i32) -> (f64, f64) {
        self.trig[i][j as usize]
    }

    /// The sum of the link lengths: the arm's reach from the base point.
    pub fn reach(&self) -> f64 {
        self.lengths.iter().sum()
    }

    /// The base point P_1 = P_2.
    pub fn base(&self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, self.base_height)
    }

    /// Conv of eq. 51: the joint angles q of a grid configuration (rad).
    pub fn angles(&self, c: &Grid) -> Vec<f64> {
        (0..self.n)
            .map(|i| self.min[i] + f64::from(c[i]) * self.step[i])
            .collect()
    }

    /// λ of eq. 44, joint by joint: the configuration after input `u`, each
    /// joint clamped to its range.
    pub fn transition(&self, c: &Grid, u: &[i8]) -> Grid {
        let mut next = *c;
        for i in 0..self.n {
            next[i] = (c[i] + i32::from(u[i])).clamp(0, self.count[i]);
        }
        next
    }

    /// The effector P_{n+1} of a grid configuration, from the tables of cos and
    /// sin (the A* search calls this for every successor).
    pub fn effector(&self, c: &Grid) -> Vector3<f64> {
        let (rho, h) = self.planar(c);
        let (c1, s1) = self.trig[0][c[0] as usize];
        Vector3::new(rho * c1, rho * s1, self.base_height + h)
    }

    /// The effector in the arm plane: (distance from the z axis along the
    /// plane's direction, height above the base point), for joints 2..n.
    pub fn planar(&self, c: &Grid) -> (f64, f64) {
        if self.planar_table.is_empty() {
            return self.planar_computed(c);
        }
        let key: usize = (1..self.n)
            .map(|i| c[i] as usize * self.planar_stride[i])
            .sum();
        self.planar_table[key]
    }

    /// The table of [`Arm::planar`] by planar key (empty for planar grids of
    /// more than [`PLANAR_TABLE_LIMIT`] configurations).
    pub fn planar_table(&self) -> &[(f64, f64)] {
        &self.planar_table
    }

    /// The stride of joint i (0-based, i >= 1) in the planar key.
    pub fn planar_stride(&self, i: usize) -> usize {
        self.planar_stride[i]
    }

    /// [`Arm::planar`] from the tables of cos and sin.
    fn planar_computed(&self, c: &Grid) -> (f64, f64) {
        let (mut cphi, mut sphi) = (1.0, 0.0);
        let (mut rho, mut h) = (0.0, 0.0);
        for ((table, &j), &l) in self.trig[1..self.n]
            .iter()
            .zip(&c[1..self.n])
            .zip(&self.lengths)
        {
            let (ck, sk) = table[j as usize];
            (cphi, sphi) = (cphi * ck - sphi * sk, sphi * ck + cphi * sk);
            rho += l * cphi;
            h += l * sphi;
        }
        (rho, h)
    }

    /// The skeleton c = (P_1, ..., P_{n+1}) (eq. 35) at joint angles `q`; only
    /// the first n + 1 points of `out` are written.
    pub fn skeleton(&self, q: &[f64], out: &mut [Vector3<f64>; MAX_JOINTS + 1]) {
        let (s1, c1) = q[0].sin_cos();
        let radial = Vector3::new(c1, s1, 0.0);
        let up = Vector3::z();
        out[0] = self.base();
        out[1] = out[0];
        let mut phi = 0.0;
        for k in 1..self.n {
            phi += q[k];
            let (s, c) = phi.sin_cos();
            out[k + 1] = out[k] + self.lengths[k - 1] * (c * radial + s * up);
        }
    }

    /// [`Arm::skeleton`] at a grid configuration, from the tables of cos and
    /// sin (no trigonometry: the collision test of every expanded node).
    pub fn skeleton_at(&self, c: &Grid, out: &mut [Vector3<f64>; MAX_JOINTS + 1]) {
        let (c1, s1) = self.trig[0][c[0] as usize];
        let radial = Vector3::new(c1, s1, 0.0);
        let up = Vector3::z();
        out[0] = self.base();
        out[1] = out[0];
        let (mut cphi, mut sphi) = (1.0, 0.0);
        for k in 1..self.n {
            let (ck, sk) = self.trig[k][c[k] as usize];
            (cphi, sphi) = (cphi * ck - sphi * sk, sphi * ck + cphi * sk);
            out[k + 1] = out[k] + self.lengths[k - 1] * (cphi * radial + sphi * up);
        }
    }

    /// The grid angles of configuration `c` moved a fraction `t` of the way to
    /// `d` (an edge of the state graph, for the interpolated edge check).
    pub fn between(&self, c: &Grid, d: &Grid, t: f64, out: &mut [f64; MAX_JOINTS]) {
        for (i, o) in out.iter_mut().enumerate().take(self.n) {
            let j = f64::from(c[i]) + t * f64::from(d[i] - c[i]);
            *o = self.min[i] + j * self.step[i];
        }
    }

    /// The largest distance any point within `extra` of the effector (a held
    /// part) or of the skeleton can travel when every joint moves by one step
    /// at once: Σ dq_i × lever_i, where joint 1's lever is the horizontal reach
    /// and joint i's (i >= 2) is the length of the links it moves, each plus
    /// `extra`.
    pub fn step_sweep(&self, extra: f64) -> f64 {
        self.sweep(&self.step, extra)
    }

    /// The largest distance any point within `extra` of the effector or of
    /// the skeleton can travel when joint i moves by at most |dq_i|, every
    /// joint at once: Σ |dq_i| × lever_i, the levers of [`Arm::step_sweep`].
    /// (A point at distance ρ from joint i's axis moves along an arc of
    /// ρ |dq_i| when joint i alone turns; the joints' moves add.)
    pub fn sweep(&self, dq: &[f64], extra: f64) -> f64 {
        (0..self.n)
            .map(|i| {
                let lever = if i == 0 {
                    self.reach()
                } else {
                    self.lengths[i - 1..].iter().sum()
                };
                dq[i].abs() * (lever + extra)
            })
            .sum()
    }

    /// The terminal tolerance a grid of 1-degree steps would have (half of
    /// [`Arm::step_sweep`] at steps of 1 degree): the default of the cell's
    /// `motion.goal_tolerance`, whatever the cell's steps.
    pub fn tolerance_at_one_degree(&self) -> f64 {
        let levers: f64 = (0..self.n)
            .map(|i| {
                if i == 0 {
                    self.reach()
                } else {
                    self.lengths[i - 1..].iter().sum()
                }
            })
            .sum();
        0.5 * 1f64.to_radians() * levers
    }

    /// The terminal tolerance ε: half of [`Arm::step_sweep`] without a part.
    /// Every point the arm reaches at joint angles within its grid's range lies
    /// within ε of the effector of the nearest grid configuration (each joint
    /// is at most half a step from a grid angle), so the terminal set C_F of a
    /// reachable position is never empty.
    pub fn tolerance(&self) -> f64 {
        0.5 * self.step_sweep(0.0)
    }

    /// The planar grid (joints 2..n) as an odometer: the number of its
    /// configurations, saturating.
    pub fn planar_size(&self) -> u64 {
        self.count[1..]
            .iter()
            .fold(1u64, |a, &k| a.saturating_mul(k as u64 + 1))
    }

    /// Every grid configuration whose effector lies within `radius` of `p`,
    /// with its distance, nearest first (at most [`NEAR_LIMIT`] of them, the
    /// nearest); and the distance of the nearest grid configuration to `p`
    /// (also when it is farther than `radius`; infinite for a point with a
    /// coordinate that is not finite). `None` when the planar grid holds more
    /// than `limit` configurations (the scan would be too slow). Joint 1 is
    /// searched around the directions towards `p` (and away from it, for an
    /// arm bent back over its base).
    pub fn near(&self, p: &Vector3<f64>, radius: f64, limit: u64) -> Option<Near> {
        if self.planar_size() > limit {
            return None;
        }
        if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
            return Some(Near {
                nearest: f64::INFINITY,
                within: Vec::new(),
            });
        }
        let theta = p.y.atan2(p.x);
        let mut c: Grid = [0; MAX_JOINTS];
        let mut nearest = f64::INFINITY;
        let mut within = Vec::new();
        // The joint-1 indices of this planar configuration already collected.
        let mut seen = vec![false; self.count[0] as usize + 1];
        let mut marked: Vec<i32> = Vec::new();
        let r_p = p.x.hypot(p.y);
        loop {
            let (rho, h) = self.planar(&c);
            // Whatever joint 1's angle, the effector lies at least the
            // distance between (|ρ|, h) and the point's (r, z) in the arm's
            // half-plane from it: a planar configuration farther than the
            // radius and the nearest so far can change neither (1 nm of
            // slack for rounding), and most of the grid is skipped so.
            // Squared, without hypot's care for overflow: the slack is far
            // above the rounding, so the same configurations are skipped
            // wherever that could matter.
            let (dr, dz) = (rho.abs() - r_p, self.base_height + h - p.z);
            let limit = radius.max(nearest) + 1e-9;
            let skip = dr * dr + dz * dz > limit * limit;
            let ideal = if rho >= 0.0 {
                theta
            } else {
                theta + std::f64::consts::PI
            };
            // Candidate joint-1 indices: the grid angles next to the ideal
            // direction, over the turns joint 1's range may cover.
            for turn in (-2..=2).filter(|_| !skip) {
                let a = ideal + f64::from(turn) * std::f64::consts::TAU;
                let x = (a - self.min[0]) / self.step[0];
                let lo = (x.floor() as i64).clamp(0, i64::from(self.count[0])) as i32;
                let hi = (x.ceil() as i64).clamp(0, i64::from(self.count[0])) as i32;
                for j in [lo, hi] {
                    let d = self.distance_at(j, rho, h, p);
                    nearest = nearest.min(d);
                    if d > radius || seen[j as usize] {
                        continue;
                    }
                    // Walk outwards while within the radius: the indices
                    // within it next to j form one run, collected once.
                    for dir in [-1, 1] {
                        let mut k = j + if dir > 0 { 1 } else { 0 };
                        while (0..=self.count[0]).contains(&k) && !seen[k as usize] {
                            let dk = self.distance_at(k, rho, h, p);
                            if dk > radius {
                                break;
                            }
                            seen[k as usize] = true;
                            marked.push(k);
                            let mut g = c;
                            g[0] = k;
                            within.push((dk, g));
                            k += dir;
                        }
                    }
                }
            }
            for k in marked.drain(..) {
                seen[k as usize] = false;
            }
            if within.len() > 2 * NEAR_LIMIT {
                within.sort_by(|a, b| a.0.total_cmp(&b.0));
                within.truncate(NEAR_LIMIT);
            }
            // Next planar configuration (odometer over joints 2..n).
            let mut i = 1;
            loop {
                if i >= self.n {
                    within.sort_by(|a, b| a.0.total_cmp(&b.0));
                    within.truncate(NEAR_LIMIT);
                    return Some(Near { nearest, within });
                }
                if c[i] < self.count[i] {
                    c[i] += 1;
                    break;
                }
                c[i] = 0;
                i += 1;
            }
        }
    }

    /// The distance from `p` to the effector with joint 1 at index `j1` and
    /// the planar joints at (ρ, h): from the coordinates' differences, so that
    /// a far point gives a far (possibly infinite) distance, never NaN.
    fn distance_at(&self, j1: i32, rho: f64, h: f64, p: &Vector3<f64>) -> f64 {
        let (c1, s1) = self.trig[0][j1 as usize];
        let d = Vector3::new(rho * c1 - p.x, rho * s1 - p.y, self.base_height + h - p.z);
        d.norm()
    }
}

/// The most configurations [`Arm::near`] returns (the nearest ones): it
/// bounds the scan's memory for arms with many joints, whose configurations
/// within the tolerance of one point can be countless.
pub const NEAR_LIMIT: usize = 1 << 20;

/// The answer of [`Arm::near`].
#[derive(Clone, Debug)]
pub struct Near {
    /// The distance from the point to the nearest grid configuration's effector.
    pub nearest: f64,
    /// The configurations within the radius, nearest first.
    pub within: Vec<(f64, Grid)>,
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::cell::{Joint, Link};

    pub(crate) fn robot(steps_deg: f64) -> Robot {
        let joint = |min: f64, max: f64| Joint {
            min: min.to_radians(),
            max: max.to_radians(),
            step: steps_deg.to_radians(),
            torque_max: 100.0,
            friction: 0.0,
            velocity_max: None,
            rotor_inertia: 0.0,
            motor: None,
        };
        let link = |length| Link {
            length,
            mass: 1.0,
            com: 0.5,
            inertia: 0.0,
        };
        Robot {
            base_height: 0.5,
            link_radius: 0.04,
            clearance: 0.0,
            pickup_time: 1.0,
            place_time: 1.0,
            pickup_dist: None,
            place_dist: None,
            delays: Default::default(),
            parking: "parking".into(),
            joints: vec![
                joint(-180.0, 180.0),
                joint(-30.0, 110.0),
                joint(-160.0, 160.0),
            ],
            links: vec![link(0.7), link(0.6)],
        }
    }

    #[test]
    fn skeleton_follows_the_conventions_of_section_1a() {
        let arm = Arm::new(&robot(1.0));
        let mut p = [Vector3::zeros(); MAX_JOINTS + 1];
        // q1 = 90 deg: the arm plane holds +y; link 1 horizontal, link 2 up.
        let q = [90f64.to_radians(), 0.0, 90f64.to_radians()];
        arm.skeleton(&q, &mut p);
        assert!((p[0] - Vector3::new(0.0, 0.0, 0.5)).norm() < 1e-12);
        assert_eq!(p[0], p[1]);
        assert!((p[2] - Vector3::new(0.0, 0.7, 0.5)).norm() < 1e-12);
        assert!((p[3] - Vector3::new(0.0, 0.7, 1.1)).norm() < 1e-12);
    }

    #[test]
    fn table_effector_equals_the_skeleton() {
        let arm = Arm::new(&robot(1.0));
        let mut p = [Vector3::zeros(); MAX_JOINTS + 1];
        for c in [[10, 20, 30], [359, 0, 320], [180, 140, 1]] {
            let mut g: Grid = [0; MAX_JOINTS];
            g[..3].copy_from_slice(&c);
            arm.skeleton(&arm.angles(&g), &mut p);
            assert!((arm.effector(&g) - p[3]).norm() < 1e-9);
            let mut t = [Vector3::zeros(); MAX_JOINTS + 1];
            arm.skeleton_at(&g, &mut t);
            for k in 0..4 {
                assert!((t[k] - p[k]).norm() < 1e-9, "{c:?}: P_{}", k + 1);
            }
        }
        // The planar table is indexed as its odometer filled it.
        assert!(!arm.planar_table.is_empty());
        let mut g: Grid = [0; MAX_JOINTS];
        for b in 0..=arm.grid_max(1) {
            for k in 0..=arm.grid_max(2) {
                (g[1], g[2]) = (b, k);
                assert_eq!(arm.planar(&g), arm.planar_computed(&g));
            }
        }
    }

    #[test]
    fn transition_clamps_at_the_joint_limits() {
        let arm = Arm::new(&robot(1.0));
        let mut c: Grid = [0; MAX_JOINTS];
        c[1] = arm.grid_max(1);
        let next = arm.transition(&c, &[-1, 1, 1]);
        assert_eq!(&next[..3], &[0, arm.grid_max(1), 1]);
    }

    #[test]
    fn every_reachable_point_has_a_grid_configuration_within_the_tolerance() {
        let arm = Arm::new(&robot(1.0));
        let eps = arm.tolerance();
        let mut p = [Vector3::zeros(); MAX_JOINTS + 1];
        for q in [[0.3, 0.2, -0.7], [-2.0, 1.1, 0.4], [3.0, -0.3, 2.5]] {
            arm.skeleton(&q, &mut p);
            let near = arm.near(&p[3], eps, u64::MAX).unwrap();
            assert!(near.nearest <= eps, "{} > {eps}", near.nearest);
            assert!(!near.within.is_empty());
        }
        let far = arm
            .near(&Vector3::new(3.0, 0.0, 0.5), eps, u64::MAX)
            .unwrap();
        assert!((far.nearest - 1.7).abs() < 1e-3 && far.within.is_empty());
    }

    #[test]
    fn near_finds_what_a_scan_of_the_whole_grid_finds() {
        // The scan skips planar configurations by a bound; a scan of every
        // configuration must find the same set and the same nearest one.
        let arm = Arm::new(&robot(4.0));
        let eps = arm.tolerance();
        let mut p = [Vector3::zeros(); MAX_JOINTS + 1];
        arm.skeleton(&[1.0, 0.4, -1.2], &mut p);
        for (point, radius) in [
            (p[3], eps),
            (p[3], 0.2),
            (Vector3::new(0.0, 0.0, 1.8), 0.1),
            (Vector3::new(2.5, -1.0, 0.2), 0.05),
        ] {
            let near = arm.near(&point, radius, u64::MAX).unwrap();
            let (mut nearest, mut within) = (f64::INFINITY, Vec::new());
            let mut c: Grid = [0; MAX_JOINTS];
            loop {
                let d = (arm.effector(&c) - point).norm();
                nearest = nearest.min(d);
                if d <= radius {
                    within.push(c);
                }
                if !arm.advance(&mut c, 0) {
                    break;
                }
            }
            assert!((near.nearest - nearest).abs() < 1e-12, "{point:?}");
            let mut found: Vec<Grid> = near.within.iter().map(|w| w.1).collect();
            found.sort_unstable();
            within.sort_unstable();
            assert_eq!(found, within, "{point:?} within {radius}");
        }
    }

    #[test]
    fn near_is_bounded_for_far_points_and_lists_each_configuration_once() {
        let arm = Arm::new(&robot(1.0));
        let eps = arm.tolerance();
        // 1e308 once made every distance NaN, taken for 0: the scan listed
        // the whole grid many times over (a 2.4 GB allocation).
        for p in [
            Vector3::new(1e308, 0.0, 0.5),
            Vector3::new(-1e308, 1e308, 1e308),
            Vector3::new(f64::NAN, 0.0, 0.0),
            Vector3::new(f64::INFINITY, 0.0, 0.0),
        ] {
            let near = arm.near(&p, eps, u64::MAX).unwrap();
            assert!(near.within.is_empty(), "{p:?}");
            assert!(near.nearest > 1e300, "{p:?}: {}", near.nearest);
        }
        // A point on the base axis: every joint-1 angle of a planar
        // configuration that reaches it is within, each once.
        let on_axis = Vector3::new(0.0, 0.0, 0.5 + 1.3);
        let near = arm.near(&on_axis, eps, u64::MAX).unwrap();
        let mut grids: Vec<Grid> = near.within.iter().map(|w| w.1).collect();
        let n = grids.len();
        assert!(n > usize::try_from(arm.grid_max(0)).unwrap(), "{n}");
        grids.sort_unstable();
        grids.dedup();
        assert_eq!(grids.len(), n, "a configuration listed twice");
        assert!(near.within.windows(2).all(|w| w[0].0 <= w[1].0));
    }
}
