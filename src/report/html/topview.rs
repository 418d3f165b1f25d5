//! The top view of the workcell (Fig. 8): the devices' and obstacles'
//! bodies seen from above (the convex hull of each body's corners projected
//! on the floor), the named positions, the robot's reach about its base, and
//! each planned move's effector path.

use super::svg::{document, r, text};
use crate::cell::MAX_JOINTS;
use crate::cell::{Cell, Shape};
use crate::plan::kinematics::Arm;
use crate::plan::planned::Motion;
use nalgebra::{Rotation3, Vector3};
use svg::Document;
use svg::node::element::{Circle, Group, Polygon, Polyline, Title};

/// What owns a body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Owner {
    Device,
    Obstacle,
}

/// One body's outline from above, metres.
#[derive(Clone, Debug, PartialEq)]
pub struct Outline {
    pub name: String,
    pub owner: Owner,
    pub points: Vec<[f64; 2]>,
}

/// One planned move's effector path from above, metres.
#[derive(Clone, Debug, PartialEq)]
pub struct MovePath {
    pub label: String,
    pub holding: bool,
    pub points: Vec<[f64; 2]>,
}

/// The top view's data.
#[derive(Clone, Debug, PartialEq)]
pub struct TopView {
    pub bodies: Vec<Outline>,
    pub positions: Vec<(String, [f64; 2])>,
    pub base: [f64; 2],
    pub reach: f64,
    pub paths: Vec<MovePath>,
}

/// The convex hull of `points` (Andrew's monotone chain), counter-clockwise.
pub fn hull(mut points: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    points.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut lower: Vec<[f64; 2]> = Vec::new();
    for &p in &points {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], p) <= 0.0 {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<[f64; 2]> = Vec::new();
    for &p in points.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], p) <= 0.0 {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

fn outline(name: &str, owner: Owner, b: &crate::cell::Body) -> Outline {
    let [roll, pitch, yaw] = b.pose.rpy;
    // The cell's convention: R = Rz(yaw) Ry(pitch) Rx(roll), then translate.
    let rot = Rotation3::from_euler_angles(roll, pitch, yaw);
    let t = Vector3::from(b.pose.translation);
    let corners: Vec<Vector3<f64>> = match &b.shape {
        Shape::Box { size } => {
            let h = Vector3::from(*size) / 2.0;
            (0..8)
                .map(|k| {
                    let s = |bit: i32, v: f64| if k & bit == 0 { -v } else { v };
                    Vector3::new(s(1, h.x), s(2, h.y), s(4, h.z))
                })
                .collect()
        }
        Shape::Convex { points } => points.iter().map(|p| Vector3::from(*p)).collect(),
    };
    let points = corners
        .into_iter()
        .map(|c| {
            let p = rot * c + t;
            [p.x, p.y]
        })
        .collect();
    Outline {
        name: name.to_string(),
        owner,
        points: hull(points),
    }
}

impl TopView {
    /// The top view of `cell` with the effector paths of `moves`: (label,
    /// holding, motion), the effector at each trajectory sample of `arm`.
    pub fn of(cell: &Cell, arm: &Arm, moves: &[(String, bool, &Motion)]) -> TopView {
        let mut bodies = Vec::new();
        for d in &cell.devices {
            bodies.extend(d.bodies.iter().map(|b| outline(&d.name, Owner::Device, b)));
        }
        for o in &cell.obstacles {
            bodies.extend(
                o.bodies
                    .iter()
                    .map(|b| outline(&o.name, Owner::Obstacle, b)),
            );
        }
        let positions = cell
            .devices
            .iter()
            .map(|d| (d.name.clone(), d.position))
            .chain(cell.positions.iter().map(|p| (p.name.clone(), p.position)))
            .map(|(n, p)| (n, [p[0], p[1]]))
            .collect();
        let mut skeleton = [Vector3::zeros(); MAX_JOINTS + 1];
        let n = arm.joints();
        let paths = moves
            .iter()
            .map(|(label, holding, m)| {
                let samples = &m.trajectory.samples;
                // At most about 200 points a path: the page stays small.
                let every = samples.len().div_ceil(200).max(1);
                let mut points: Vec<[f64; 2]> = samples
                    .iter()
                    .step_by(every)
                    .chain(samples.last())
                    .map(|s| {
                        arm.skeleton(&s.q, &mut skeleton);
                        [skeleton[n].x, skeleton[n].y]
                    })
                    .collect();
                points.dedup();
                MovePath {
                    label: label.clone(),
                    holding: *holding,
                    points,
                }
            })
            .collect();
        let base = arm.base();
        TopView {
            bodies,
            positions,
            base: [base.x, base.y],
            reach: arm.reach(),
            paths,
        }
    }
}

pub const SIZE: f64 = 600.0;
pub const MARGIN: f64 = 30.0;

/// The figure of `v`: x to the right, y up, one scale for both.
pub fn svg(v: &TopView) -> Document {
    // The view covers the reach circle and everything drawn.
    let (mut lo, mut hi) = (
        [v.base[0] - v.reach, v.base[1] - v.reach],
        [v.base[0] + v.reach, v.base[1] + v.reach],
    );
    let all = v
        .bodies
        .iter()
        .flat_map(|b| b.points.iter())
        .chain(v.positions.iter().map(|(_, p)| p))
        .chain(v.paths.iter().flat_map(|p| p.points.iter()));
    for p in all {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-9);
    let scale = SIZE / span;
    let xy = |p: [f64; 2]| {
        (
            MARGIN + (p[0] - lo[0]) * scale,
            MARGIN + (hi[1] - p[1]) * scale,
        )
    };
    let points = |ps: &[[f64; 2]]| {
        ps.iter()
            .map(|&p| {
                let (x, y) = xy(p);
                format!("{},{}", r(x), r(y))
            })
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut doc = document(
        "figure-topview",
        "Top view of the workcell with the planned paths",
        SIZE + 2.0 * MARGIN + 160.0,
        SIZE + 2.0 * MARGIN,
    );
    let (bx, by) = xy(v.base);
    doc = doc.add(
        Circle::new()
            .set("class", "reach")
            .set("cx", r(bx))
            .set("cy", r(by))
            .set("r", r(v.reach * scale))
            .set("fill", "none")
            .set("stroke", "#999")
            .set("stroke-dasharray", "6 4")
            .add(Title::new(format!("the robot's reach, {:.3} m", v.reach))),
    );
    for b in &v.bodies {
        let (class, fill) = match b.owner {
            Owner::Device => ("device", "#cfe0f3"),
            Owner::Obstacle => ("obstacle", "#f3cfcf"),
        };
        doc = doc.add(
            Polygon::new()
                .set("class", class)
                .set("points", points(&b.points))
                .set("fill", fill)
                .set("stroke", "#555")
                .add(Title::new(b.name.clone())),
        );
    }
    let mut legend_y = MARGIN;
    for (k, p) in v.paths.iter().enumerate() {
        let colour = super::svg::part_colour(k as u64 + 1);
        doc = doc.add(
            Polyline::new()
                .set("class", "path")
                .set("points", points(&p.points))
                .set("fill", "none")
                .set("stroke", colour.clone())
                .set("stroke-width", 2)
                .set("stroke-dasharray", if p.holding { "none" } else { "5 3" })
                .add(Title::new(p.label.clone())),
        );
        doc = doc
            .add(text(SIZE + 2.0 * MARGIN, legend_y, "start", p.label.clone()).set("fill", colour));
        legend_y += 14.0;
    }
    let mut g = Group::new().set("class", "positions");
    for (name, p) in &v.positions {
        let (x, y) = xy(*p);
        g = g
            .add(
                Circle::new()
                    .set("class", "position")
                    .set("cx", r(x))
                    .set("cy", r(y))
                    .set("r", 4)
                    .set("fill", "#222")
                    .add(Title::new(format!("{name} ({:.3}, {:.3}) m", p[0], p[1]))),
            )
            .add(text(x + 6.0, y - 6.0, "start", name.clone()));
    }
    doc = doc.add(g).add(
        Circle::new()
            .set("class", "base")
            .set("cx", r(bx))
            .set("cy", r(by))
            .set("r", 6)
            .set("fill", "#d62828")
            .add(Title::new("the robot's base")),
    );
    doc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hull_of_a_square_and_its_centre_is_the_square() {
        let h = hull(vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [0.5, 0.5],
            [1.0, 1.0],
            [0.0, 1.0],
        ]);
        assert_eq!(h, [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
    }

    #[test]
    fn one_outline_per_body_one_path_per_move_at_their_places() {
        let v = TopView {
            bodies: vec![Outline {
                name: "mill".into(),
                owner: Owner::Device,
                points: vec![[0.5, 0.5], [1.0, 0.5], [1.0, 1.0], [0.5, 1.0]],
            }],
            positions: vec![
                ("mill".into(), [0.75, 0.75]),
                ("feeder".into(), [-0.5, 0.0]),
            ],
            base: [0.0, 0.0],
            reach: 1.0,
            paths: vec![
                MovePath {
                    label: "feeder -> mill holding".into(),
                    holding: true,
                    points: vec![[-0.5, 0.0], [0.0, 0.5], [0.75, 0.75]],
                },
                MovePath {
                    label: "mill -> feeder empty".into(),
                    holding: false,
                    points: vec![[0.75, 0.75], [-0.5, 0.0]],
                },
            ],
        };
        let text = svg(&v).to_string();
        let doc = roxmltree::Document::parse(&text).expect("the SVG is XML");
        let count = |c: &str| {
            doc.descendants()
                .filter(|n| n.attribute("class") == Some(c))
                .count()
        };
        assert_eq!(count("path"), 2);
        assert_eq!(count("device"), 1);
        assert_eq!(count("position"), 2);
        assert_eq!(count("reach"), 1);
        // The view spans the reach circle, 2 m over 600 px: the base is at
        // its centre, and the mill's position 0.75 m right and up of it.
        let pos = doc
            .descendants()
            .find(|n| n.attribute("class") == Some("position"))
            .expect("the mill's position");
        let num = |a: &str| {
            pos.attribute(a)
                .and_then(|v| v.parse::<f64>().ok())
                .unwrap_or(f64::NAN)
        };
        assert!((num("cx") - (MARGIN + 1.75 * 300.0)).abs() < 0.01);
        assert!((num("cy") - (MARGIN + 0.25 * 300.0)).abs() < 0.01);
    }
}
