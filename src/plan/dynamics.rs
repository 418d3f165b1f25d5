//! The manipulator's dynamics (eq. 55): M(q) q'' + N(q, q') q' + R q' + G(q) = U
//! for the arm of TORPL.md section 1a, with nalgebra.
//!
//! Joint 1 turns the arm plane about z; joints 2..n turn links inside it
//! (q2 is link 1's elevation, q_i for i > 2 link i−1's angle to the link
//! before). Link i has a mass at a fraction `com` of its length and an
//! inertia I_i about its centre of mass, the same about both axes across the
//! link (a slender link; none about its own axis); every joint has a rotor
//! inertia about its axis; the payload is a point mass at the effector.
//!
//! The kinetic energy is ½ q'ᵀ M(q) q', where M sums four parts: the centres
//! of mass, Σ_i m_i J_iᵀ J_i (J_i their Jacobians); the links turning in and
//! with the arm plane, Σ_i I_i (a_i a_iᵀ + cos²φ_i e_1 e_1ᵀ) (φ_i link i's
//! elevation, a_i the joints that turn it in the plane); the rotors,
//! diag(rotor inertias); and the payload, m_p J_pᵀ J_p. The Coriolis and
//! centrifugal torques are N(q, q') q' = Ṁ q' − ½ ∂(q'ᵀ M q')/∂q, from M by
//! central differences; R = diag(viscous friction); G = ∂V/∂q with V the
//! potential energy in gravity 9.81 m/s² along −z.

use crate::cell::Robot;
use nalgebra::{DMatrix, DVector};

/// Gravity (m/s²), along −z.
pub const GRAVITY: f64 = 9.81;

/// The arm's dynamic parameters, from the cell.
#[derive(Clone, Debug, PartialEq)]
pub struct Arm {
    pub base_height: f64,
    pub lengths: Vec<f64>,
    pub masses: Vec<f64>,
    /// Centre of mass as a fraction of the link's length from its joint.
    pub com: Vec<f64>,
    /// About the centre of mass, across the link (kg m²).
    pub inertia: Vec<f64>,
    /// Per joint (kg m²).
    pub rotor: Vec<f64>,
    /// Per joint (N m s/rad).
    pub friction: Vec<f64>,
    /// Per joint (N m).
    pub torque_max: Vec<f64>,
    /// Per joint, if limited (rad/s).
    pub velocity_max: Vec<Option<f64>>,
    /// The held part's mass (kg); 0 when EMPTY.
    pub payload: f64,
    /// Per joint, R / k_t² of its motor (W/(N m)²), if the cell gives the
    /// motor's constants ([`crate::cell::Motor`]).
    pub copper: Vec<Option<f64>>,
}

impl Arm {
    /// The cell's robot, holding a part of `payload` kg (0 for EMPTY).
    pub fn from_robot(robot: &Robot, payload: f64) -> Arm {
        Arm {
            base_height: robot.base_height,
            lengths: robot.links.iter().map(|l| l.length).collect(),
            masses: robot.links.iter().map(|l| l.mass).collect(),
            com: robot.links.iter().map(|l| l.com).collect(),
            inertia: robot.links.iter().map(|l| l.inertia).collect(),
            rotor: robot.joints.iter().map(|j| j.rotor_inertia).collect(),
            friction: robot.joints.iter().map(|j| j.friction).collect(),
            torque_max: robot.joints.iter().map(|j| j.torque_max).collect(),
            velocity_max: robot.joints.iter().map(|j| j.velocity_max).collect(),
            payload,
            copper: robot
                .joints
                .iter()
                .map(|j| j.motor.map(|m| m.loss_per_torque_squared()))
                .collect(),
        }
    }

    /// n, the number of joints.
    pub fn joints(&self) -> usize {
        self.lengths.len() + 1
    }

    /// Link i's elevation φ_i (i = 0 for link 1): q2 + ... + q_{i+2}.
    fn elevations(&self, q: &[f64]) -> Vec<f64> {
        let mut acc = 0.0;
        q.iter()
            .skip(1)
            .map(|v| {
                acc += v;
                acc
            })
            .collect()
    }

    /// The Jacobian (3 × n) of a point on link `link` (0-based) at `along`
    /// metres from its joint, and the point's height.
    fn point_jacobian(
        &self,
        q: &[f64],
        phi: &[f64],
        link: usize,
        along: f64,
    ) -> (DMatrix<f64>, f64) {
        let n = self.joints();
        // Each link's contribution to the point: full length before `link`.
        let seg = |j: usize| if j < link { self.lengths[j] } else { along };
        let rho: f64 = (0..=link).map(|j| seg(j) * phi[j].cos()).sum();
        let z: f64 = self.base_height + (0..=link).map(|j| seg(j) * phi[j].sin()).sum::<f64>();
        let (s1, c1) = q[0].sin_cos();
        let mut jac = DMatrix::zeros(3, n);
        jac[(0, 0)] = -rho * s1;
        jac[(1, 0)] = rho * c1;
        // Joint k (1-based k + 1 >= 2) turns links k - 1 .. link.
        for k in 1..n {
            let first = k - 1;
            if first > link {
                break;
            }
            let drho: f64 = (first..=link).map(|j| -seg(j) * phi[j].sin()).sum();
            let dz: f64 = (first..=link).map(|j| seg(j) * phi[j].cos()).sum();
            jac[(0, k)] = drho * c1;
            jac[(1, k)] = drho * s1;
            jac[(2, k)] = dz;
        }
        (jac, z)
    }

    /// M(q), the inertia matrix.
    pub fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        let n = self.joints();
        let phi = self.elevations(q);
        let mut m = DMatrix::from_diagonal(&DVector::from_column_slice(&self.rotor));
        for i in 0..self.lengths.len() {
            let (j, _) = self.point_jacobian(q, &phi, i, self.com[i] * self.lengths[i]);
            m += self.masses[i] * j.transpose() * &j;
            let inertia = self.inertia[i];
            if inertia > 0.0 {
                for a in 1..=i + 1 {
                    for b in 1..=i + 1 {
                        m[(a, b)] += inertia;
                    }
                }
                m[(0, 0)] += inertia * phi[i].cos().powi(2);
            }
        }
        if self.payload > 0.0 {
            let last = self.lengths.len() - 1;
            let (j, _) = self.point_jacobian(q, &phi, last, self.lengths[last]);
            m += self.payload * j.transpose() * &j;
        }
        debug_assert_eq!(m.nrows(), n);
        m
    }

    /// G(q), the torques that hold the arm still against gravity.
    pub fn gravity(&self, q: &[f64]) -> DVector<f64> {
        let n = self.joints();
        let phi = self.elevations(q);
        let mut g = DVector::zeros(n);
        let mut add = |mass: f64, link: usize, along: f64| {
            let (j, _) = self.point_jacobian(q, &phi, link, along);
            for k in 0..n {
                g[k] += mass * GRAVITY * j[(2, k)];
            }
        };
        for i in 0..self.lengths.len() {
            add(self.masses[i], i, self.com[i] * self.lengths[i]);
        }
        if self.payload > 0.0 {
            let last = self.lengths.len() - 1;
            add(self.payload, last, self.lengths[last]);
        }
        g
    }

    /// N(q, q') q', the Coriolis and centrifugal torques:
    /// Ṁ q' − ½ ∂(q'ᵀ M q')/∂q, by central differences of M.
    pub fn coriolis(&self, q: &[f64], qd: &[f64]) -> DVector<f64> {
        let n = self.joints();
        let h = 1e-6;
        let v = DVector::from_column_slice(qd);
        let shifted = |dir: &[f64], t: f64| -> Vec<f64> {
            q.iter().zip(dir).map(|(a, d)| a + t * d).collect()
        };
        let mdot =
            (self.mass_matrix(&shifted(qd, h)) - self.mass_matrix(&shifted(qd, -h))) / (2.0 * h);
        let mut out = &mdot * &v;
        for k in 0..n {
            let mut e = vec![0.0; n];
            e[k] = 1.0;
            let plus = v.dot(&(self.mass_matrix(&shifted(&e, h)) * &v));
            let minus = v.dot(&(self.mass_matrix(&shifted(&e, -h)) * &v));
            out[k] -= 0.5 * (plus - minus) / (2.0 * h);
        }
        out
    }

    /// Inverse dynamics: the torques U for (q, q', q'') (eq. 55).
    pub fn inverse(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> DVector<f64> {
        let m = self.mass_matrix(q);
        let friction =
            DVector::from_iterator(qd.len(), qd.iter().zip(&self.friction).map(|(v, r)| r * v));
        m * DVector::from_column_slice(qdd) + self.coriolis(q, qd) + friction + self.gravity(q)
    }

    /// Inverse dynamics in closed form, without allocating: the torques U
    /// for (q, q', q'') written into `out`, the same eq. 55 as [`Arm::inverse`]
    /// but with the Coriolis and centrifugal torques exact (no differences).
    /// Each point mass m at p(q) adds m Jᵀ (p̈ + g e_z), with p̈ from the arm
    /// plane's cylindrical coordinates (ρ, q1, z): radial ρ̈ − ρ q̇1², tangential
    /// 2 ρ̇ q̇1 + ρ q̈1; each link inertia ½ I (φ̇² + cos²φ q̇1²) adds its
    /// Lagrange terms; the rotors I_r q̈, friction R q̇.
    pub fn inverse_into(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) {
        self.torques_into(&self.pose(q), [qd], [qdd], [true], [out]);
    }

    /// The coefficients of eq. 56 along a path q(s) at q, with q_s = dq/ds
    /// and q_ss = d²q/ds²: U = a s̈ + b ṡ² + R q_s ṡ + g, where a = M q_s,
    /// b = M q_ss + C(q, q_s) q_s and g = G(q). Each is the closed-form
    /// inverse dynamics ([`Arm::inverse_into`]) with some terms left out, at
    /// one pose: q' = 0 and q'' = q_s for a, q' = q_s and q'' = q_ss for b
    /// (the Coriolis torques are quadratic in q'), both without gravity and
    /// friction; gravity alone (at rest) for g.
    pub fn path_coefficients_into(
        &self,
        q: &[f64],
        qs: &[f64],
        qss: &[f64],
        [a, b, g]: [&mut [f64]; 3],
    ) {
        let n = self.joints();
        let zero = [0.0; crate::cell::MAX_JOINTS];
        let zero = &zero[..n];
        self.torques_into(
            &self.pose(q),
            [zero, qs, zero],
            [qs, qss, zero],
            [false, false, true],
            [a, b, g],
        );
    }

    /// Per link: cos φ and sin φ of its elevation φ.
    fn pose(&self, q: &[f64]) -> [(f64, f64); crate::cell::MAX_JOINTS] {
        debug_assert!(self.joints() <= crate::cell::MAX_JOINTS);
        let mut cs = [(0.0, 0.0); crate::cell::MAX_JOINTS];
        let mut phi = 0.0;
        for (j, c) in cs.iter_mut().enumerate().take(self.lengths.len()) {
            phi += q[j + 1];
            let (s, co) = phi.sin_cos();
            *c = (co, s);
        }
        cs
    }

    /// The closed-form inverse dynamics at `pose` ([`Arm::pose`]) for K
    /// pairs (q', q'') at once, each into its `out`: with `external`, gravity
    /// and friction included; without, M q'' + C(q, q') q' alone. The pairs
    /// share the pose's geometry (each point's ρ and lever arms); each
    /// pair's torques are what it alone would give, to the bit.
    fn torques_into<const K: usize>(
        &self,
        cs: &[(f64, f64); crate::cell::MAX_JOINTS],
        qd: [&[f64]; K],
        qdd: [&[f64]; K],
        external: [bool; K],
        mut out: [&mut [f64]; K],
    ) {
        let n = self.joints();
        let links = self.lengths.len();
        // Per pair and link: φ̇, φ̈.
        let mut rates = [[(0.0, 0.0); crate::cell::MAX_JOINTS]; K];
        for (l, r) in rates.iter_mut().enumerate() {
            let (mut dphi, mut ddphi) = (0.0, 0.0);
            for (j, r) in r.iter_mut().enumerate().take(links) {
                dphi += qd[l][j + 1];
                ddphi += qdd[l][j + 1];
                *r = (dphi, ddphi);
            }
        }
        let gravity = external.map(|e| if e { GRAVITY } else { 0.0 });
        for l in 0..K {
            for i in 0..n {
                let friction = if external[l] { self.friction[i] } else { 0.0 };
                out[l][i] = self.rotor[i] * qdd[l][i] + friction * qd[l][i];
            }
        }
        let point = |mass: f64, link: usize, along: f64, out: &mut [&mut [f64]; K]| {
            let seg = |j: usize| if j < link { self.lengths[j] } else { along };
            let mut rho = 0.0;
            let (mut drho, mut ddrho, mut ddz) = ([0.0; K], [0.0; K], [0.0; K]);
            for j in 0..=link {
                let (c, s) = cs[j];
                let len = seg(j);
                rho += len * c;
                for l in 0..K {
                    let (v, a) = rates[l][j];
                    drho[l] -= len * s * v;
                    ddrho[l] += len * (-s * a - c * v * v);
                    ddz[l] += len * (c * a - s * v * v);
                }
            }
            // Per pair: the radial and vertical forces.
            let mut forces = [(0.0, 0.0); K];
            for l in 0..K {
                let (w, dw) = (qd[l][0], qdd[l][0]);
                let f_r = mass * (ddrho[l] - rho * w * w);
                let f_t = mass * (2.0 * drho[l] * w + rho * dw);
                let f_z = mass * (ddz[l] + gravity[l]);
                out[l][0] += rho * f_t;
                forces[l] = (f_r, f_z);
            }
            // Joint k (k ≥ 1) turns links k − 1 ..= link in the arm plane.
            let (mut dr, mut dz) = (0.0, 0.0);
            for k in (1..=link + 1).rev() {
                let (c, s) = cs[k - 1];
                let len = seg(k - 1);
                dr -= len * s;
                dz += len * c;
                for l in 0..K {
                    out[l][k] += dr * forces[l].0 + dz * forces[l].1;
                }
            }
        };
        for i in 0..links {
            point(self.masses[i], i, self.com[i] * self.lengths[i], &mut out);
            let inertia = self.inertia[i];
            if inertia > 0.0 {
                let (c, s) = cs[i];
                for l in 0..K {
                    let (v, a) = rates[l][i];
                    let (w, dw) = (qd[l][0], qdd[l][0]);
                    out[l][0] += inertia * (c * c * dw - 2.0 * c * s * v * w);
                    for o in out[l].iter_mut().take(i + 2).skip(1) {
                        *o += inertia * (a + s * c * w * w);
                    }
                }
            }
        }
        if self.payload > 0.0 {
            let last = links - 1;
            point(self.payload, last, self.lengths[last], &mut out);
        }
    }

    /// Forward dynamics: q'' for torques `u` at (q, q'), or `None` if M(q)
    /// is singular (an arm without mass).
    pub fn forward(&self, q: &[f64], qd: &[f64], u: &[f64]) -> Option<DVector<f64>> {
        let m = self.mass_matrix(q);
        let friction =
            DVector::from_iterator(qd.len(), qd.iter().zip(&self.friction).map(|(v, r)| r * v));
        let rhs = DVector::from_column_slice(u) - self.coriolis(q, qd) - friction - self.gravity(q);
        m.cholesky().map(|c| c.solve(&rhs))
    }

    /// The total energy: ½ q'ᵀ M q' + V(q).
    pub fn energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        let v = DVector::from_column_slice(qd);
        let kinetic = 0.5 * v.dot(&(self.mass_matrix(q) * &v));
        let phi = self.elevations(q);
        let mut potential = 0.0;
        for i in 0..self.lengths.len() {
            let (_, z) = self.point_jacobian(q, &phi, i, self.com[i] * self.lengths[i]);
            potential += self.masses[i] * GRAVITY * z;
        }
        if self.payload > 0.0 {
            let last = self.lengths.len() - 1;
            let (_, z) = self.point_jacobian(q, &phi, last, self.lengths[last]);
            potential += self.payload * GRAVITY * z;
        }
        kinetic + potential
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3-joint arm whose joints 2 and 3 form the textbook two-link planar
    /// arm in the vertical plane.
    /// Draws uniform in [-half, half) from a 64-bit LCG seeded with `seed`:
    /// the same states on every run.
    fn uniform(seed: u64, half: f64) -> impl FnMut() -> f64 {
        let mut x = seed;
        move || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 * half - half
        }
    }

    fn two_link(payload: f64) -> Arm {
        Arm {
            base_height: 0.5,
            lengths: vec![0.7, 0.6],
            masses: vec![8.0, 5.0],
            com: vec![0.5, 0.4],
            inertia: vec![0.33, 0.15],
            rotor: vec![0.0; 3],
            friction: vec![0.0; 3],
            torque_max: vec![100.0; 3],
            velocity_max: vec![None; 3],
            copper: vec![None; 3],
            payload,
        }
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + b.abs())
    }

    /// Spong, Hutchinson and Vidyasagar, "Robot Modeling and Control",
    /// section 7.4: the planar elbow arm's M, Coriolis terms and gravity.
    #[test]
    fn joints_two_and_three_are_the_textbook_planar_elbow_arm() {
        let arm = two_link(0.0);
        let (m1, m2, l1) = (8.0, 5.0, 0.7);
        let (lc1, lc2) = (0.35, 0.24);
        let (i1, i2) = (0.33, 0.15);
        for &(q2, q3, d2, d3) in &[
            (0.3, -0.7, 0.5, 1.2),
            (1.1, 0.4, -0.8, 0.3),
            (-0.2, 1.9, 1.5, -2.0),
        ] {
            let q = [0.4, q2, q3];
            let m = arm.mass_matrix(&q);
            let c3 = f64::cos(q3);
            let m11 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c3) + i1 + i2;
            let m12 = m2 * (lc2 * lc2 + l1 * lc2 * c3) + i2;
            let m22 = m2 * lc2 * lc2 + i2;
            assert!(close(m[(1, 1)], m11, 1e-12), "{} vs {m11}", m[(1, 1)]);
            assert!(close(m[(1, 2)], m12, 1e-12));
            assert!(close(m[(2, 1)], m12, 1e-12));
            assert!(close(m[(2, 2)], m22, 1e-12));
            // Coriolis with joint 1 still: h = −m2 l1 lc2 sin q3.
            let h = -m2 * l1 * lc2 * q3.sin();
            let c = arm.coriolis(&q, &[0.0, d2, d3]);
            assert!(
                close(c[1], h * d3 * d3 + 2.0 * h * d2 * d3, 1e-6),
                "{} ",
                c[1]
            );
            assert!(close(c[2], -h * d2 * d2, 1e-6));
            let g = arm.gravity(&q);
            let g2 = GRAVITY * ((m1 * lc1 + m2 * l1) * q2.cos() + m2 * lc2 * (q2 + q3).cos());
            let g3 = GRAVITY * m2 * lc2 * (q2 + q3).cos();
            assert!(close(g[1], g2, 1e-12) && close(g[2], g3, 1e-12));
            assert!(close(g[0], 0.0, 1e-12), "gravity does not turn the base");
        }
    }

    #[test]
    fn the_mass_matrix_is_symmetric_positive_definite() {
        let mut arm = two_link(1.5);
        arm.rotor = vec![0.5, 0.0, 0.0];
        let mut next = uniform(12345, 3.0);
        for _ in 0..200 {
            let q = [next(), next(), next()];
            let m = arm.mass_matrix(&q);
            assert!((&m - m.transpose()).amax() < 1e-12);
            assert!(
                m.clone().cholesky().is_some(),
                "M({q:?}) is positive definite"
            );
        }
    }

    /// Without friction or torques the arm's energy stays what it was; a
    /// classic fourth-order Runge-Kutta step of 0.5 ms over 1 s.
    #[test]
    fn a_free_motion_conserves_energy() {
        let mut arm = two_link(1.5);
        arm.rotor = vec![0.5, 0.0, 0.0];
        let n = 3;
        let mut q = vec![0.2, 0.6, -0.4];
        let mut qd = vec![1.0, -0.5, 0.8];
        let e0 = arm.energy(&q, &qd);
        let dt = 5e-4;
        let zero = vec![0.0; n];
        let f = |q: &[f64], qd: &[f64]| arm.forward(q, qd, &zero).expect("M is invertible");
        for _ in 0..2_000 {
            let add = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> {
                a.iter().zip(b).map(|(x, y)| x + t * y).collect()
            };
            let k1q = qd.clone();
            let k1v: Vec<f64> = f(&q, &qd).iter().copied().collect();
            let q2 = add(&q, &k1q, dt / 2.0);
            let v2 = add(&qd, &k1v, dt / 2.0);
            let k2v: Vec<f64> = f(&q2, &v2).iter().copied().collect();
            let q3 = add(&q, &v2, dt / 2.0);
            let v3 = add(&qd, &k2v, dt / 2.0);
            let k3v: Vec<f64> = f(&q3, &v3).iter().copied().collect();
            let q4 = add(&q, &v3, dt);
            let v4 = add(&qd, &k3v, dt);
            let k4v: Vec<f64> = f(&q4, &v4).iter().copied().collect();
            for i in 0..n {
                q[i] += dt / 6.0 * (k1q[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
                qd[i] += dt / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
            }
        }
        let e1 = arm.energy(&q, &qd);
        // Central differences in N limit the accuracy to about 1e-6 relative.
        assert!((e1 - e0).abs() < 1e-4 * e0.abs().max(1.0), "{e0} -> {e1}");
    }

    /// The closed-form inverse dynamics agree with M, the differenced
    /// Coriolis terms and G at random states, with friction, rotors and a
    /// payload, for the 3-joint arm and a 4-joint one.
    #[test]
    fn the_closed_form_inverse_dynamics_agree_with_the_matrices() {
        let mut next = uniform(99, 2.0);
        let mut three = two_link(1.5);
        three.rotor = vec![0.5, 0.1, 0.05];
        three.friction = vec![2.0, 3.0, 1.5];
        let mut four = three.clone();
        four.lengths.push(0.3);
        four.masses.push(2.0);
        four.com.push(0.3);
        four.inertia.push(0.02);
        four.rotor.push(0.01);
        four.friction.push(0.5);
        four.torque_max.push(50.0);
        four.velocity_max.push(None);
        four.copper.push(None);
        for arm in [&three, &four] {
            let n = arm.joints();
            for _ in 0..50 {
                let q: Vec<f64> = (0..n).map(|_| next()).collect();
                let qd: Vec<f64> = (0..n).map(|_| next()).collect();
                let qdd: Vec<f64> = (0..n).map(|_| next()).collect();
                let want = arm.inverse(&q, &qd, &qdd);
                let mut got = vec![0.0; n];
                arm.inverse_into(&q, &qd, &qdd, &mut got);
                for i in 0..n {
                    assert!(close(got[i], want[i], 1e-7), "{q:?}: {got:?} vs {want}");
                }
            }
        }
    }

    #[test]
    fn the_path_coefficients_give_the_inverse_dynamics_along_the_path() {
        // U(q, q_s ṡ, q_s s̈ + q_ss ṡ²) = a s̈ + b ṡ² + R q_s ṡ + g (eq. 56),
        // with a = M q_s and g = G(q) by the matrices.
        let mut next = uniform(7, 2.0);
        let mut arm = two_link(1.5);
        arm.rotor = vec![0.5, 0.1, 0.05];
        arm.friction = vec![2.0, 3.0, 1.5];
        let n = arm.joints();
        for _ in 0..50 {
            let q: Vec<f64> = (0..n).map(|_| next()).collect();
            let qs: Vec<f64> = (0..n).map(|_| next()).collect();
            let qss: Vec<f64> = (0..n).map(|_| next()).collect();
            let (sdot, sdd) = (next().abs(), next());
            let (mut a, mut b, mut g) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            arm.path_coefficients_into(&q, &qs, &qss, [&mut a, &mut b, &mut g]);
            let qd: Vec<f64> = qs.iter().map(|v| v * sdot).collect();
            let qdd: Vec<f64> = (0..n).map(|i| qs[i] * sdd + qss[i] * sdot * sdot).collect();
            let mut want = vec![0.0; n];
            arm.inverse_into(&q, &qd, &qdd, &mut want);
            let ma = arm.mass_matrix(&q) * DVector::from_column_slice(&qs);
            let gravity = arm.gravity(&q);
            for i in 0..n {
                let got = a[i] * sdd + b[i] * sdot * sdot + arm.friction[i] * qd[i] + g[i];
                assert!(close(got, want[i], 1e-9), "{q:?}: {got} vs {}", want[i]);
                assert!(close(a[i], ma[i], 1e-9), "{q:?}: a {a:?} vs {ma}");
                assert!(close(g[i], gravity[i], 1e-9), "{q:?}: g {g:?} vs {gravity}");
            }
        }
    }

    #[test]
    fn inverse_and_forward_dynamics_agree() {
        let mut arm = two_link(1.0);
        arm.friction = vec![2.0, 3.0, 1.5];
        let (q, qd, qdd) = ([0.3, 0.5, -0.2], [0.4, -1.0, 0.7], [1.0, 2.0, -3.0]);
        let u = arm.inverse(&q, &qd, &qdd);
        let back = arm.forward(&q, &qd, u.as_slice()).expect("M is invertible");
        for i in 0..3 {
            assert!(close(back[i], qdd[i], 1e-9));
        }
    }
}
