//! The workscene (eq. 34): every body of every device and obstacle of the cell
//! as a parry3d shape placed by its pose H_0i, built once per cell; and the
//! collision test of the robot's skeleton against it and against itself.
//!
//! The robot is its skeleton (eq. 35) with each link a capsule of the cell's
//! `link_radius`, and while HOLDING the part's box at the effector (upright,
//! its x axis along the arm plane). A configuration is feasible (eq. 50, 52)
//! when no link and no held part meets a body of the scene, no two links that
//! do not share a joint meet, and the part meets no link but the last one
//! (which holds it). While the effector is within the approach radius of the
//! move's start or target device's position, that device's bodies are left
//! out for the held part and for the end of the last link within the
//! approach radius of the effector: the part sits on the device there. The
//! rest of the arm is tested against them as everywhere.
//!
//! Kinematics is on nalgebra, parry3d is on glam: [`to_glam`] and
//! `from_glam` are the one place where vectors cross over.
//!
//! Every test is first made on axis-aligned bounding boxes (the capsule's and
//! the body's), then for a box body on the link's segment in the box's frame
//! (apart if it misses the box grown by the radius, meeting if it crosses the
//! box, else by the segment's exact distance to the box unless it is within
//! `SETTLE` (1 µm) of the radius). The held part against a link is settled the
//! same way in the part's frame, and against a box body by its centre's
//! distance to the box. parry's exact test runs only when none settles it.
//!
//! [`Workscene::free_radius`] bounds how far the arm may move from a free
//! configuration before any of these tests could meet: the smoothing's dense
//! checks skip the points within it.

use super::kinematics::{Arm, Grid};
use crate::cell::{Body, Cell, MAX_JOINTS, Shape};
use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use parry3d_f64::math::{Pose, Rotation, Vector};
use parry3d_f64::query::{distance, intersection_test};
use parry3d_f64::shape::{Capsule, ConvexPolyhedron, Cuboid, Shape as ParryShape};

/// The one conversion from the kinematics' vectors to parry's.
pub fn to_glam(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

fn from_glam(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// Who a body of the scene belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Owner {
    /// Device `i` in line order.
    Device(usize),
    /// Obstacle `i` of the cell.
    Obstacle(usize),
}

/// One body of the workscene, placed in E0.
pub struct SceneBody {
    pub owner: Owner,
    /// The device's or obstacle's name.
    pub name: String,
    /// The body's place in its owner's list (0-based).
    pub index: usize,
    pub(super) shape: Box<dyn ParryShape>,
    pub(super) pose: Pose,
    pub(super) aabb: Aabb,
    /// A box's frame and half extents, for the cheap segment test.
    frame: Option<BoxFrame>,
}

/// A box's frame: E0 to the box's frame is x -> rot^T (x - centre).
#[derive(Clone, Copy, Debug)]
struct BoxFrame {
    rot_t: nalgebra::Matrix3<f64>,
    centre: Vector3<f64>,
    half: Vector3<f64>,
}

/// What the cheap test says about a capsule and a box.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Cheap {
    Apart,
    Meet,
    Unsure,
}

impl BoxFrame {
    /// The segment [a, b] (radius r) against the box: apart when the segment
    /// misses the box grown by r along each axis (which holds the box grown
    /// by a ball of r), meeting when the segment crosses the box itself.
    fn segment(&self, a: &Vector3<f64>, b: &Vector3<f64>, r: f64) -> Cheap {
        let a = self.rot_t * (a - self.centre);
        let b = self.rot_t * (b - self.centre);
        let clip = |grow: f64| -> bool {
            let (mut t0, mut t1) = (0.0f64, 1.0f64);
            for k in 0..3 {
                let (p, d, h) = (a[k], b[k] - a[k], self.half[k] + grow);
                if d.abs() < 1e-15 {
                    if p.abs() > h {
                        return false;
                    }
                } else {
                    let (mut lo, mut hi) = ((-h - p) / d, (h - p) / d);
                    if lo > hi {
                        std::mem::swap(&mut lo, &mut hi);
                    }
                    t0 = t0.max(lo);
                    t1 = t1.min(hi);
                    if t0 > t1 {
                        return false;
                    }
                }
            }
            true
        };
        if !clip(r) {
            Cheap::Apart
        } else if clip(0.0) {
            Cheap::Meet
        } else {
            settle(segment_box_distance(&a, &b, &self.half), r)
        }
    }

    /// The distance from the segment [a, b] to the box (0 where they meet).
    fn distance(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
        let a = self.rot_t * (a - self.centre);
        let b = self.rot_t * (b - self.centre);
        segment_box_distance(&a, &b, &self.half)
    }

    /// The distance from the point `p` to the box (0 inside).
    fn point_distance(&self, p: &Vector3<f64>) -> f64 {
        let x = self.rot_t * (p - self.centre);
        (0..3)
            .map(|k| (x[k].abs() - self.half[k]).max(0.0).powi(2))
            .sum::<f64>()
            .sqrt()
    }
}

/// How far from touching a distance computed here must put two shapes,
/// either way, for it to settle their test instead of parry's exact one: far
/// above the rounding of either computation (a few 1e-16 m of these
/// sizes), so that both give the same verdict wherever this one is used.
const SETTLE: f64 = 1e-6;

/// A shape at `distance` from another against `radius` (the other grown by
/// it): apart beyond it by [`SETTLE`], meeting within it by as much,
/// otherwise for the exact test.
fn settle(distance: f64, radius: f64) -> Cheap {
    if distance > radius + SETTLE {
        Cheap::Apart
    } else if distance < radius - SETTLE {
        Cheap::Meet
    } else {
        Cheap::Unsure
    }
}

/// The distance from the segment [a, b] to the box [-half, half] (0 if they
/// meet): the least over t in [0, 1] of |φ(a + t (b - a))|, φ_k(x) =
/// max(|x_k| - half_k, 0), whose square is convex and, between the t where
/// a coordinate crosses ±half_k, the quadratic Σ (x_k - σ_k half_k)² over
/// the coordinates outside (σ_k their side). Its least on each piece is at
/// the piece's vertex or an end; the distance is taken at those points of
/// the segment.
fn segment_box_distance(a: &Vector3<f64>, b: &Vector3<f64>, half: &Vector3<f64>) -> f64 {
    let d = b - a;
    let mut ts = [0.0f64; 8];
    ts[1] = 1.0;
    let mut n = 2;
    for k in 0..3 {
        if d[k] != 0.0 {
            for h in [-half[k], half[k]] {
                let t = (h - a[k]) / d[k];
                if t > 0.0 && t < 1.0 {
                    ts[n] = t;
                    n += 1;
                }
            }
        }
    }
    let ts = &mut ts[..n];
    ts.sort_by(f64::total_cmp);
    let dist2 = |t: f64| -> f64 {
        (0..3)
            .map(|k| ((a[k] + t * d[k]).abs() - half[k]).max(0.0).powi(2))
            .sum()
    };
    let mut best = f64::INFINITY;
    for w in ts.windows(2) {
        let (t0, t1) = (w[0], w[1]);
        let tm = 0.5 * (t0 + t1);
        let (mut num, mut den) = (0.0, 0.0);
        for k in 0..3 {
            let x = a[k] + tm * d[k];
            let edge = if x > half[k] {
                half[k]
            } else if x < -half[k] {
                -half[k]
            } else {
                continue;
            };
            num -= d[k] * (a[k] - edge);
            den += d[k] * d[k];
        }
        let t = if den > 0.0 {
            (num / den).clamp(t0, t1)
        } else {
            t0
        };
        best = best.min(dist2(t)).min(dist2(t0)).min(dist2(t1));
    }
    best.sqrt()
}

/// An axis-aligned box, for the cheap first test.
#[derive(Clone, Copy, Debug)]
pub(super) struct Aabb {
    pub(super) min: [f64; 3],
    pub(super) max: [f64; 3],
}

impl Aabb {
    pub(super) fn overlaps(&self, o: &Aabb) -> bool {
        (0..3).all(|k| self.min[k] <= o.max[k] && o.min[k] <= self.max[k])
    }

    /// The distance between the two boxes (0 where they overlap): no point
    /// of one is nearer a point of the other.
    fn gap(&self, o: &Aabb) -> f64 {
        (0..3)
            .map(|k| {
                (self.min[k] - o.max[k])
                    .max(o.min[k] - self.max[k])
                    .max(0.0)
            })
            .map(|g| g * g)
            .sum::<f64>()
            .sqrt()
    }

    fn of_segment(a: &Vector3<f64>, b: &Vector3<f64>, r: f64) -> Aabb {
        Aabb {
            min: [a.x.min(b.x) - r, a.y.min(b.y) - r, a.z.min(b.z) - r],
            max: [a.x.max(b.x) + r, a.y.max(b.y) + r, a.z.max(b.z) + r],
        }
    }
}

/// What a configuration collides with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hit {
    /// Body `i` of [`Workscene::bodies`].
    Body(usize),
    /// Two links (1-based) that do not share a joint.
    Links(usize, usize),
    /// The held part and a link (1-based).
    PartLink(usize),
}

/// The workscene W = (OBJECTS, H) of eq. 34.
pub struct Workscene {
    pub bodies: Vec<SceneBody>,
    /// Every device's position, for the approach radius.
    device_positions: Vec<Vector3<f64>>,
}

impl Workscene {
    pub fn new(cell: &Cell) -> Workscene {
        let mut bodies = Vec::new();
        let mut add = |owner, name: &str, list: &[Body]| {
            for (k, b) in list.iter().enumerate() {
                bodies.push(scene_body(owner, name, k, b));
            }
        };
        for (i, d) in cell.devices.iter().enumerate() {
            add(Owner::Device(i), &d.name, &d.bodies);
        }
        for (i, o) in cell.obstacles.iter().enumerate() {
            add(Owner::Obstacle(i), &o.name, &o.bodies);
        }
        Workscene {
            bodies,
            device_positions: cell
                .devices
                .iter()
                .map(|d| Vector3::from(d.position))
                .collect(),
        }
    }
}

/// The links' capsules of radius `r` around the skeleton `p` (link k the
/// segment P_{k+1} -> P_{k+2}, k = 1..n-1, P_1 = P_2), with their boxes.
fn link_capsules(
    p: &[Vector3<f64>; MAX_JOINTS + 1],
    links: usize,
    r: f64,
) -> [Option<(Capsule, Aabb)>; MAX_JOINTS] {
    let mut capsules = [None; MAX_JOINTS];
    for k in 0..links {
        let (a, b) = (&p[k + 1], &p[k + 2]);
        capsules[k] = Some((
            Capsule::new(to_glam(a), to_glam(b), r),
            Aabb::of_segment(a, b, r),
        ));
    }
    capsules
}

/// The held part's box at the effector, upright and turned by joint 1's
/// `q1`, grown by the probe's margin and clearance, with its pose and the box
/// around its ball.
fn held_part(probe: &Probe, effector: &Vector3<f64>, q1: f64) -> Option<(Cuboid, Pose, Aabb)> {
    let grown = probe.margin + probe.clearance;
    probe.part.map(|h| {
        let h = [h[0] + grown, h[1] + grown, h[2] + grown];
        (
            Cuboid::new(Vector::from_array(h)),
            Pose::from_parts(to_glam(effector), Rotation::from_rotation_z(q1)),
            Aabb::of_segment(effector, effector, probe.part_half_diagonal()),
        )
    })
}

fn scene_body(owner: Owner, name: &str, index: usize, b: &Body) -> SceneBody {
    let [roll, pitch, yaw] = b.pose.rpy;
    // Roll about x, then pitch about y, then yaw about z, about the fixed
    // axes: R = Rz(yaw) Ry(pitch) Rx(roll).
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_euler_angles(roll, pitch, yaw));
    let rotation = Rotation::from_xyzw(q.i, q.j, q.k, q.w);
    let t = Vector3::from(b.pose.translation);
    let pose = Pose::from_parts(to_glam(&t), rotation);
    let mut frame = None;
    let (shape, pose): (Box<dyn ParryShape>, Pose) = match &b.shape {
        Shape::Box { size } => {
            frame = Some(BoxFrame {
                rot_t: q.to_rotation_matrix().matrix().transpose(),
                centre: t,
                half: Vector3::from(*size) / 2.0,
            });
            (
                Box::new(Cuboid::new(Vector::new(
                    size[0] / 2.0,
                    size[1] / 2.0,
                    size[2] / 2.0,
                ))),
                pose,
            )
        }
        Shape::Convex { points } => {
            let world: Vec<Vector> = points
                .iter()
                .map(|p| pose * Vector::from_array(*p))
                .collect();
            match ConvexPolyhedron::from_convex_hull(&world) {
                Some(hull) => (Box::new(hull), Pose::IDENTITY),
                // The validator refuses flat point sets; should the hull still
                // fail numerically, the points' bounding box stands in for it
                // (it holds the hull, so no collision is missed).
                None => {
                    let (mut lo, mut hi) = (world[0], world[0]);
                    for p in &world {
                        lo = lo.min(*p);
                        hi = hi.max(*p);
                    }
                    (
                        Box::new(Cuboid::new((hi - lo) / 2.0)),
                        Pose::from_translation((hi + lo) / 2.0),
                    )
                }
            }
        }
    };
    let a = shape.compute_aabb(&pose);
    SceneBody {
        owner,
        name: name.to_string(),
        index,
        aabb: Aabb {
            min: a.mins.to_array(),
            max: a.maxs.to_array(),
        },
        shape,
        pose,
        frame,
    }
}

/// The question asked of every configuration during one move: which devices'
/// bodies are left out near their positions, the part held, and how much the
/// robot's shapes are grown (the edge check's margin, see [`super::path`],
/// and the cell's clearance).
#[derive(Clone, Debug)]
pub struct Probe {
    /// Devices whose bodies are left out while the effector is within
    /// `approach` of their position: the move's start and target devices.
    pub near_devices: Vec<usize>,
    pub approach: f64,
    /// Half extents of the held part's box, if HOLDING.
    pub part: Option<[f64; 3]>,
    /// Added to the link radius and to the part's half extents, in every
    /// test: the edge check's cover of the motion between tested points.
    pub margin: f64,
    /// The cell's `robot.clearance`: added on top of `margin` in the tests
    /// against the scene's bodies only (the links and the held part among
    /// themselves are tested with `margin` alone), so that when a tested
    /// configuration passes, the arm at any point between two of them keeps
    /// at least this far from every body.
    pub clearance: f64,
}

impl Probe {
    /// The half diagonal of the held part's box as the scene's tests grow it
    /// (by the margin and the clearance); 0 when EMPTY: how far beyond the
    /// effector the tested shapes reach.
    pub fn part_half_diagonal(&self) -> f64 {
        let grown = self.margin + self.clearance;
        self.part.map_or(0.0, |h| {
            let h = [h[0] + grown, h[1] + grown, h[2] + grown];
            (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt()
        })
    }
}

impl Workscene {
    /// The first thing the arm at joint angles `q` collides with, if any.
    pub fn collides(&self, arm: &Arm, probe: &Probe, q: &[f64]) -> Option<Hit> {
        let mut p = [Vector3::zeros(); MAX_JOINTS + 1];
        arm.skeleton(q, &mut p);
        self.skeleton_collides(arm, probe, &p, q[0])
    }

    /// [`Workscene::collides`] of the skeleton `p`, with joint 1 at `q1`.
    fn skeleton_collides(
        &self,
        arm: &Arm,
        probe: &Probe,
        p: &[Vector3<f64>; MAX_JOINTS + 1],
        q1: f64,
    ) -> Option<Hit> {
        let n = arm.joints();
        let effector = p[n];
        // The links' radius against the scene's bodies (r) and against each
        // other (r_self): the clearance is kept from obstacles only.
        let r = arm.link_radius + probe.margin + probe.clearance;
        let r_self = arm.link_radius + probe.margin;
        // Near its position, a start or target device's bodies are left out
        // for the held part and for the last link's end within the approach
        // radius of the effector; the rest of the arm is still tested.
        let near = |owner: Owner| match owner {
            Owner::Device(d) => {
                probe.near_devices.contains(&d) && self.within_approach(probe, d, &effector, 0.0)
            }
            Owner::Obstacle(_) => false,
        };
        let links = n - 1;
        let capsules = link_capsules(p, links, r);
        // The last link without its end within the approach radius.
        let (la, lb) = (p[n - 1], p[n]);
        let keep = 1.0 - probe.approach / (lb - la).norm().max(1e-12);
        let short = (keep > 0.0).then(|| {
            let b = la + keep * (lb - la);
            (
                Capsule::new(to_glam(&la), to_glam(&b), r),
                Aabb::of_segment(&la, &b, r),
            )
        });
        let part = held_part(probe, &effector, q1);
        for (i, body) in self.bodies.iter().enumerate() {
            let near = near(body.owner);
            let last = if near {
                short.as_ref()
            } else {
                capsules[links - 1].as_ref()
            };
            for (cap, aabb) in capsules[..links - 1].iter().flatten().chain(last) {
                if !aabb.overlaps(&body.aabb) {
                    continue;
                }
                let cheap = match &body.frame {
                    Some(f) => f.segment(&from_glam(cap.segment.a), &from_glam(cap.segment.b), r),
                    None => Cheap::Unsure,
                };
                if cheap == Cheap::Meet
                    || (cheap == Cheap::Unsure && self.exact(&Pose::IDENTITY, cap, body))
                {
                    return Some(Hit::Body(i));
                }
            }
            if near {
                continue;
            }
            if let Some((cuboid, pose, aabb)) = &part
                && aabb.overlaps(&body.aabb)
                && match &body.frame {
                    // The part lies within its half diagonal of the
                    // effector and holds the ball of its least half extent.
                    Some(f) => {
                        let h = cuboid.half_extents;
                        let d = f.point_distance(&effector);
                        if d > h.length() + SETTLE {
                            false
                        } else if d < h.min_element() - SETTLE {
                            true
                        } else {
                            self.exact(pose, cuboid, body)
                        }
                    }
                    None => self.exact(pose, cuboid, body),
                }
            {
                return Some(Hit::Body(i));
            }
        }
        // Links that share no joint.
        for i in 0..links {
            for j in i + 2..links {
                if let (Some((a, ba)), Some((b, bb))) = (&capsules[i], &capsules[j])
                    && ba.overlaps(bb)
                    && segment_distance(&a.segment.a, &a.segment.b, &b.segment.a, &b.segment.b)
                        < 2.0 * r_self
                {
                    return Some(Hit::Links(i + 1, j + 1));
                }
            }
        }
        // The part against every link but the one that holds it.
        if let Some((cuboid, pose, aabb)) = &part {
            // Without a clearance the shapes of the scene's tests serve; with
            // one, the part and the links grown by the margin alone.
            let own = (probe.clearance > 0.0).then(|| {
                let h = cuboid.half_extents - Vector::splat(probe.clearance);
                Cuboid::new(h)
            });
            let cuboid = own.as_ref().unwrap_or(cuboid);
            // The part's frame: the effector, turned by q1 about z.
            let (s1, c1) = q1.sin_cos();
            let local = |v: Vector| {
                let x = from_glam(v) - effector;
                Vector3::new(c1 * x.x + s1 * x.y, c1 * x.y - s1 * x.x, x.z)
            };
            let half = from_glam(cuboid.half_extents);
            for (k, (cap, caabb)) in capsules[..links.saturating_sub(1)]
                .iter()
                .flatten()
                .enumerate()
            {
                if !caabb.overlaps(aabb) {
                    continue;
                }
                let (a, b) = (local(cap.segment.a), local(cap.segment.b));
                let meets = match settle(segment_box_distance(&a, &b, &half), r_self) {
                    Cheap::Apart => false,
                    Cheap::Meet => true,
                    Cheap::Unsure => self.exact_pair(
                        pose,
                        cuboid,
                        &Capsule::new(cap.segment.a, cap.segment.b, r_self),
                    ),
                };
                if meets {
                    return Some(Hit::PartLink(k + 1));
                }
            }
        }
        None
    }

    /// A distance that every point of the arm's tested shapes may travel
    /// from joint angles `q` without any test of [`Workscene::collides`]
    /// meeting, at most `cap`; 0 where none is known. With [`Arm::sweep`],
    /// it proves free the configurations near a free one without testing
    /// them (the smoothing's dense checks, [`super::smooth`]).
    ///
    /// - Against the scene: the least distance from a link's capsule or the
    ///   held part's box, grown as the tests grow them, to a body. A shape
    ///   whose every point moves less than that cannot reach the body (a
    ///   capsule is its segment grown by a ball, and no point of the segment
    ///   moves farther than its ends). The last link is taken whole: the
    ///   shortened last link the approach rule tests near a start or target
    ///   device lies inside it, so the bound holds whichever devices the
    ///   rule leaves out.
    /// - Among the arm's own shapes (links that share no joint, the part and
    ///   the links but the last): half the least gap, since both move.
    ///
    /// Each distance is taken a micrometre and a millionth short, more than
    /// GJK's tolerance (parry's, for a body that is not a box) and the
    /// rounding of the closed forms; a pair parry cannot measure gives 0.
    pub fn free_radius(&self, arm: &Arm, probe: &Probe, q: &[f64], cap: f64) -> f64 {
        let short = |d: f64| d - 1e-6 - 1e-6 * d;
        let mut p = [Vector3::zeros(); MAX_JOINTS + 1];
        arm.skeleton(q, &mut p);
        let n = arm.joints();
        let effector = p[n];
        let r = arm.link_radius + probe.margin + probe.clearance;
        let r_self = arm.link_radius + probe.margin;
        let links = n - 1;
        let capsules = link_capsules(&p, links, r);
        let part = held_part(probe, &effector, q[0]);
        let mut d = cap;
        // A box body's distance in closed form: to a capsule, its segment's
        // less the radius; to the part, its centre's less its half diagonal.
        let shapes = capsules[..links]
            .iter()
            .flatten()
            .map(|(c, a)| {
                (
                    Pose::IDENTITY,
                    c as &dyn ParryShape,
                    a,
                    c.segment.a,
                    c.segment.b,
                    r,
                )
            })
            .chain(part.iter().map(|(c, pose, a)| {
                let e = to_glam(&effector);
                (
                    *pose,
                    c as &dyn ParryShape,
                    a,
                    e,
                    e,
                    c.half_extents.length(),
                )
            }));
        for (at, shape, aabb, sa, sb, grow) in shapes {
            for body in &self.bodies {
                if aabb.gap(&body.aabb) >= d {
                    continue;
                }
                let x = match &body.frame {
                    Some(f) => f.distance(&from_glam(sa), &from_glam(sb)) - grow,
                    None => match distance(&at, shape, &body.pose, body.shape.as_ref()) {
                        Ok(x) => x.distance,
                        Err(_) => return 0.0,
                    },
                };
                d = d.min(short(x));
            }
        }
        for i in 0..links {
            for j in i + 2..links {
                if let (Some((a, _)), Some((b, _))) = (&capsules[i], &capsules[j]) {
                    let gap =
                        segment_distance(&a.segment.a, &a.segment.b, &b.segment.a, &b.segment.b)
                            - 2.0 * r_self;
                    d = d.min(0.5 * short(gap));
                }
            }
        }
        // The part's box (grown by the margin) against a link, by the ball
        // around it.
        if let Some(h) = probe.part {
            let m = probe.margin;
            let half_diagonal =
                ((h[0] + m).powi(2) + (h[1] + m).powi(2) + (h[2] + m).powi(2)).sqrt();
            let e = to_glam(&effector);
            for (cap, _) in capsules[..links.saturating_sub(1)].iter().flatten() {
                let gap = segment_distance(&e, &e, &cap.segment.a, &cap.segment.b)
                    - half_diagonal
                    - r_self;
                d = d.min(0.5 * short(gap));
            }
        }
        d.max(0.0)
    }

    fn exact(&self, pose: &Pose, shape: &dyn ParryShape, body: &SceneBody) -> bool {
        // Every pair of the shapes used here (capsule, cuboid, convex
        // polyhedron) is supported; should one not be, count it as a
        // collision, which is the safe side.
        intersection_test(pose, shape, &body.pose, body.shape.as_ref())
            .map_or(true, |x| x.intersecting)
    }

    fn exact_pair(&self, pose: &Pose, cuboid: &Cuboid, cap: &Capsule) -> bool {
        intersection_test(pose, cuboid, &Pose::IDENTITY, cap).map_or(true, |x| x.intersecting)
    }

    /// Whether the capsule of radius `r` around the segment [a, b] meets a
    /// body of the scene that is not one of device `skip`'s, by the same
    /// tests as [`Workscene::collides`] (the bounding boxes, then a box
    /// body's clipping, then parry's exact test): when it does, every
    /// configuration with that link, tested at that radius, collides. The
    /// path heuristic's cut bound ([`super::path`]) asks it.
    pub(super) fn capsule_meets(
        &self,
        a: &Vector3<f64>,
        b: &Vector3<f64>,
        r: f64,
        skip: &[usize],
    ) -> bool {
        let aabb = Aabb::of_segment(a, b, r);
        self.bodies.iter().any(|body| {
            if matches!(body.owner, Owner::Device(d) if skip.contains(&d))
                || !aabb.overlaps(&body.aabb)
            {
                return false;
            }
            let cheap = match &body.frame {
                Some(f) => f.segment(a, b, r),
                None => Cheap::Unsure,
            };
            cheap == Cheap::Meet
                || (cheap == Cheap::Unsure
                    && self.exact(
                        &Pose::IDENTITY,
                        &Capsule::new(to_glam(a), to_glam(b), r),
                        body,
                    ))
        })
    }

    /// Whether an effector within `slack` of `effector` may be within the
    /// approach radius of one of the probe's devices, where
    /// [`Workscene::collides`] leaves some of their bodies out.
    pub fn near_a_device(&self, probe: &Probe, effector: &Vector3<f64>, slack: f64) -> bool {
        probe
            .near_devices
            .iter()
            .any(|&d| self.within_approach(probe, d, effector, slack))
    }

    /// Whether `effector` lies within the approach radius plus `slack` of
    /// device `d`'s position.
    fn within_approach(
        &self,
        probe: &Probe,
        d: usize,
        effector: &Vector3<f64>,
        slack: f64,
    ) -> bool {
        (effector - self.device_positions[d]).norm() <= probe.approach + slack
    }

    /// [`Workscene::collides`] at a grid configuration.
    pub fn collides_at(&self, arm: &Arm, probe: &Probe, c: &Grid) -> Option<Hit> {
        let mut p = [Vector3::zeros(); MAX_JOINTS + 1];
        arm.skeleton_at(c, &mut p);
        self.skeleton_collides(arm, probe, &p, arm.angle(0, c[0]))
    }

    /// A human name for a hit.
    pub fn describe(&self, hit: Hit) -> String {
        match hit {
            Hit::Body(i) => {
                let b = &self.bodies[i];
                match b.owner {
                    Owner::Device(_) => format!("the device `{}`", b.name),
                    Owner::Obstacle(_) => format!("the obstacle `{}`", b.name),
                }
            }
            Hit::Links(a, b) => format!("the robot itself (links {a} and {b})"),
            Hit::PartLink(k) => format!("the robot itself (the held part and link {k})"),
        }
    }
}

/// The distance between segments [p1, q1] and [p2, q2] (Ericson, Real-Time
/// Collision Detection, 5.1.9).
fn segment_distance(p1: &Vector, q1: &Vector, p2: &Vector, q2: &Vector) -> f64 {
    let (d1, d2, r) = (*q1 - *p1, *q2 - *p2, *p1 - *p2);
    let (a, e, f) = (d1.dot(d1), d2.dot(d2), d2.dot(r));
    let eps = 1e-12;
    let (s, t);
    if a <= eps && e <= eps {
        return r.length();
    }
    if a <= eps {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(r);
        if e <= eps {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            let s0 = if denom > eps {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            } else {
                t = t0;
                s = s0;
            }
        }
    }
    ((*p1 + d1 * s) - (*p2 + d2 * t)).length()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn segment_box_distance_is_parrys() {
        use parry3d_f64::shape::Segment;
        // A fixed pseudo-random sequence in [-1, 1).
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        };
        let half = Vector3::new(0.05, 0.4, 1.0);
        let cuboid = Cuboid::new(to_glam(&half));
        for i in 0..2000 {
            let a = Vector3::new(next(), next(), 1.5 * next());
            // Some segments along an axis, some degenerate.
            let b = match i % 4 {
                0 => Vector3::new(a.x, a.y, -a.z),
                1 => a,
                _ => Vector3::new(next(), next(), 1.5 * next()),
            };
            let ours = segment_box_distance(&a, &b, &half);
            let seg = Segment::new(to_glam(&a), to_glam(&b));
            let theirs =
                parry3d_f64::query::distance(&Pose::IDENTITY, &seg, &Pose::IDENTITY, &cuboid)
                    .expect("segments and cuboids are supported")
                    .distance;
            assert!(
                (ours - theirs).abs() < 1e-9,
                "{a:?} {b:?}: {ours} against parry's {theirs}"
            );
        }
    }

    /// A 3-joint arm holding a part, beside a tilted box.
    const BESIDE_A_BOX: &str = r#"
name = "beside-a-box"
[[part]]
name = "p"
mass = 1
size = [0.08, 0.08, 0.12]
[[device]]
name = "I"
kind = "feeder"
position = [0.0, -0.9, 0.8]
[[device]]
name = "O"
kind = "output"
position = [-0.9, 0.0, 0.8]
[[obstacle]]
name = "box"
[[obstacle.body]]
box = [0.3, 0.25, 0.6]
at = [0.55, 0.35, 0.75]
rpy_deg = [10, 20, 30]
[robot]
base_height = 0.5
link_radius = 0.04
clearance = 0.02
pickup_time = 1
place_time = 1
parking = "I"
[[robot.joint]]
min_deg = -180
max_deg = 180
step_deg = 2
torque_max = 100
[[robot.joint]]
min_deg = -30
max_deg = 80
step_deg = 2
torque_max = 200
[[robot.joint]]
min_deg = -160
max_deg = 160
step_deg = 2
torque_max = 100
[[robot.link]]
length = 0.7
mass = 8
[[robot.link]]
length = 0.6
mass = 5
"#;

    /// [`BESIDE_A_BOX`]'s arm and scene, and a probe holding a part of half
    /// extents `half` with a margin of 1 cm and a clearance of 2 cm.
    fn beside_a_box(half: [f64; 3]) -> (Arm, Workscene, Probe) {
        let cell = crate::cell::parse(crate::diag::FileId(0), BESIDE_A_BOX).expect("a valid cell");
        let probe = Probe {
            near_devices: vec![],
            approach: 0.0,
            part: Some(half),
            margin: 0.01,
            clearance: 0.02,
        };
        (Arm::new(&cell.robot), Workscene::new(&cell), probe)
    }

    #[test]
    fn a_free_configurations_radius_is_below_its_distances_and_keeps_its_neighbours_free() {
        let half = [0.04, 0.04, 0.06];
        let (arm, scene, probe) = beside_a_box(half);
        let grown = probe.margin + probe.clearance;
        let extra = probe.part_half_diagonal();
        let obstacle = scene.bodies.last().expect("the box");
        let mut rng = ChaCha8Rng::seed_from_u64(78);
        let (mut free, mut positive) = (0, 0);
        for _ in 0..3000 {
            let q = [
                rng.random_range(-0.2..1.8),
                rng.random_range(-0.5..1.4),
                rng.random_range(-2.8..2.8),
            ];
            if scene.collides(&arm, &probe, &q).is_some() {
                continue;
            }
            free += 1;
            let radius = scene.free_radius(&arm, &probe, &q, 1.0);
            positive += usize::from(radius > 0.0);
            // Below parry's distance from every tested shape to the box.
            let mut p = [Vector3::zeros(); MAX_JOINTS + 1];
            arm.skeleton(&q, &mut p);
            let r = arm.link_radius + grown;
            for k in 1..3 {
                let link = Capsule::new(to_glam(&p[k]), to_glam(&p[k + 1]), r);
                let d = distance(
                    &Pose::IDENTITY,
                    &link,
                    &obstacle.pose,
                    obstacle.shape.as_ref(),
                )
                .expect("a capsule and a cuboid")
                .distance;
                assert!(radius <= d, "{radius} over link {k}'s {d} at {q:?}");
            }
            let part = Cuboid::new(Vector::new(
                half[0] + grown,
                half[1] + grown,
                half[2] + grown,
            ));
            let pose = Pose::from_parts(to_glam(&p[3]), Rotation::from_rotation_z(q[0]));
            let d = distance(&pose, &part, &obstacle.pose, obstacle.shape.as_ref())
                .expect("two cuboids")
                .distance;
            assert!(radius <= d, "{radius} over the part's {d} at {q:?}");
            // Every configuration the arm reaches by moving less than it is free.
            for _ in 0..16 {
                let mut dq = [0.0; MAX_JOINTS];
                for x in dq.iter_mut().take(3) {
                    *x = rng.random_range(-1.0..1.0);
                }
                let scale = 0.999 * radius / arm.sweep(&dq, extra).max(1e-300);
                let near: Vec<f64> = (0..3).map(|i| q[i] + scale * dq[i]).collect();
                assert!(
                    scene.collides(&arm, &probe, &near).is_none(),
                    "{near:?} collides within {radius} of {q:?}"
                );
            }
        }
        // Enough of both, and the radius says something where it can.
        assert!(free > 1000 && free < 2900, "{free} of 3000 free");
        assert!(
            positive * 10 > free * 9,
            "{positive} of {free} with a radius"
        );
    }

    /// The verdicts of [`Workscene::collides`], whose closed-form distances
    /// settle most tests before parry's, equal parry's alone, test for test:
    /// every link and the held part against the box, the links against each
    /// other, and the part against the links but the one that holds it. The
    /// part's decisions against a box body (its centre's distance against
    /// its half diagonal and its least half extent) and against a link (the
    /// segment-box distance in the part's frame) are each met many times
    /// both ways.
    #[test]
    fn collision_verdicts_are_parrys_for_the_links_and_the_held_part() {
        // A part larger than the cell's, so that it often meets the box alone.
        let half = [0.12, 0.1, 0.15];
        let (arm, scene, probe) = beside_a_box(half);
        let grown = probe.margin + probe.clearance;
        let r = arm.link_radius + grown;
        let r_self = arm.link_radius + probe.margin;
        let meets = |pa: &Pose, a: &dyn ParryShape, pb: &Pose, b: &dyn ParryShape| {
            intersection_test(pa, a, pb, b)
                .expect("capsules and cuboids are supported")
                .intersecting
        };
        let mut rng = ChaCha8Rng::seed_from_u64(1992);
        let (mut part_body, mut part_link, mut free) = (0, 0, 0);
        for _ in 0..20_000 {
            let q = [
                rng.random_range(-0.2..1.8),
                rng.random_range(-0.5..1.4),
                rng.random_range(-3.0..3.0),
            ];
            let mut p = [Vector3::zeros(); MAX_JOINTS + 1];
            arm.skeleton(&q, &mut p);
            let link = |k: usize, r: f64| Capsule::new(to_glam(&p[k]), to_glam(&p[k + 1]), r);
            let at = Pose::from_parts(to_glam(&p[3]), Rotation::from_rotation_z(q[0]));
            let part = |g: f64| Cuboid::new(Vector::new(half[0] + g, half[1] + g, half[2] + g));
            // The first hit, and for a body whether the part alone met it.
            let mut theirs = None;
            let mut by_part_alone = false;
            for (i, body) in scene.bodies.iter().enumerate() {
                let by_link = (1..3).any(|k| {
                    meets(
                        &Pose::IDENTITY,
                        &link(k, r),
                        &body.pose,
                        body.shape.as_ref(),
                    )
                });
                if theirs.is_none()
                    && (by_link || meets(&at, &part(grown), &body.pose, body.shape.as_ref()))
                {
                    theirs = Some(Hit::Body(i));
                    by_part_alone = !by_link;
                }
            }
            // Two links only, so no pair that shares no joint; the part
            // against the first link, with the margin alone.
            if theirs.is_none()
                && meets(&at, &part(probe.margin), &Pose::IDENTITY, &link(1, r_self))
            {
                theirs = Some(Hit::PartLink(1));
            }
            let ours = scene.collides(&arm, &probe, &q);
            assert_eq!(
                ours.is_some(),
                theirs.is_some(),
                "{q:?}: {ours:?} against parry's {theirs:?}"
            );
            // Which test met: the part's when no link meets the box.
            match theirs {
                None => free += 1,
                Some(Hit::PartLink(_)) => part_link += 1,
                Some(Hit::Body(_)) => part_body += usize::from(by_part_alone),
                Some(Hit::Links(..)) => unreachable!("two links share their joint"),
            }
        }
        assert!(free > 2_000, "{free} free");
        assert!(part_body > 200, "{part_body} met by the part alone");
        assert!(part_link > 200, "{part_link} of the part against a link");
    }

    #[test]
    fn segment_distance_of_crossing_parallel_and_apart_segments() {
        let v = |x, y, z| Vector::new(x, y, z);
        let d = segment_distance(
            &v(0., 0., 0.),
            &v(1., 0., 0.),
            &v(0.5, -1., 1.),
            &v(0.5, 1., 1.),
        );
        assert!((d - 1.0).abs() < 1e-12);
        let d = segment_distance(
            &v(0., 0., 0.),
            &v(1., 0., 0.),
            &v(2., 0., 0.),
            &v(3., 0., 0.),
        );
        assert!((d - 1.0).abs() < 1e-12);
        let d = segment_distance(
            &v(0., 0., 0.),
            &v(1., 0., 0.),
            &v(0., 0.5, 0.),
            &v(1., 0.5, 0.),
        );
        assert!((d - 0.5).abs() < 1e-12);
    }
}
