//! The figures of one planned move (Fig. 9), from its trajectory's samples:
//! the phase plane s–ṡ of the chosen profile, q(t) for each joint, and each
//! joint's torque against its ±limit. A move timed by the cell's override
//! table has no trajectory, and its section says so instead.

use super::svg::{document, part_colour, r, text, x_axis, y_axis};
use crate::plan::trajectory::Trajectory;
use svg::Document;
use svg::node::element::{Group, Line, Polyline, Title};

/// One curve: its name and points (x, y).
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<[f64; 2]>,
}

/// The figures' data of one move.
#[derive(Clone, Debug, PartialEq)]
pub struct MoveFigures {
    /// `I -> A holding`.
    pub label: String,
    /// s–ṡ (m, m/s along the path's parameter).
    pub phase: Series,
    /// The maximum-velocity curve (s, ṡ_max), drawn up to [`MVC_CAP`] times
    /// the profile's top speed; `None` when the planner gave none.
    pub max_velocity: Option<Series>,
    /// q_i(t), one per joint (rad).
    pub joints: Vec<Series>,
    /// u_i(t), one per joint (N·m), with its limit ±u_max,i.
    pub torques: Vec<(Series, f64)>,
}

/// At most this many points a curve: the page stays small.
const POINTS: usize = 200;

/// The maximum-velocity curve is drawn up to this many times the profile's
/// top speed (where no limit binds it is far above), so that the profile
/// stays readable.
pub const MVC_CAP: f64 = 2.0;

impl MoveFigures {
    /// The figures of `trajectory` with the joints' torque limits `limits`
    /// and the maximum-velocity curve `mvc` (s, ṡ_max) along its path.
    pub fn of(
        label: String,
        trajectory: &Trajectory,
        limits: &[f64],
        mvc: Option<&[(f64, f64)]>,
    ) -> MoveFigures {
        let samples = &trajectory.samples;
        let every = samples.len().div_ceil(POINTS).max(1);
        let picked: Vec<_> = samples
            .iter()
            .step_by(every)
            // The last sample, unless step_by took it.
            .chain(
                samples
                    .last()
                    .filter(|_| !(samples.len() - 1).is_multiple_of(every)),
            )
            .collect();
        let joints = samples.first().map_or(0, |s| s.q.len());
        let series =
            |name: String, f: &dyn Fn(&crate::plan::trajectory::Sample) -> [f64; 2]| Series {
                name,
                points: picked.iter().map(|s| f(s)).collect(),
            };
        let top = samples.iter().map(|s| s.sdot).fold(0.0, f64::max);
        let cap = if top > 0.0 {
            MVC_CAP * top
        } else {
            f64::INFINITY
        };
        let max_velocity = mvc.filter(|c| !c.is_empty()).map(|c| {
            let every = c.len().div_ceil(POINTS).max(1);
            let mut points: Vec<[f64; 2]> = c
                .iter()
                .step_by(every)
                .map(|&(s, v)| [s, v.min(cap)])
                .collect();
            if let Some(&(s, v)) = c.last()
                && !(c.len() - 1).is_multiple_of(every)
            {
                points.push([s, v.min(cap)]);
            }
            Series {
                name: "ṡ_max(s), the maximum-velocity curve".into(),
                points,
            }
        });
        MoveFigures {
            label,
            phase: series("ṡ(s)".into(), &|s| [s.s, s.sdot]),
            max_velocity,
            joints: (0..joints)
                .map(|i| series(format!("q{}", i + 1), &|s| [s.t, s.q[i]]))
                .collect(),
            torques: (0..joints)
                .map(|i| {
                    let limit = limits.get(i).copied().unwrap_or(f64::NAN);
                    (
                        series(format!("u{}", i + 1), &|s| [s.t, s.torque[i]]),
                        limit,
                    )
                })
                .collect(),
        }
    }
}

pub const LEFT: f64 = 60.0;
pub const PLOT_W: f64 = 300.0;
pub const PLOT_H: f64 = 160.0;
pub const TOP: f64 = 20.0;

/// A line chart of `series` with horizontal lines `levels` (value, label).
pub fn chart(
    class: &str,
    label: &str,
    series: &[&Series],
    levels: &[(f64, String)],
    x_title: &str,
    y_title: &str,
) -> Document {
    let pts = series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, 0.0_f64, 0.0_f64);
    for p in pts {
        x0 = x0.min(p[0]);
        x1 = x1.max(p[0]);
        y0 = y0.min(p[1]);
        y1 = y1.max(p[1]);
    }
    for (v, _) in levels.iter().filter(|(v, _)| v.is_finite()) {
        y0 = y0.min(*v);
        y1 = y1.max(*v);
    }
    if x1 <= x0 {
        (x0, x1) = (0.0, 1.0);
    }
    if y1 <= y0 {
        y1 = y0 + 1.0;
    }
    let bottom = TOP + PLOT_H;
    let xs = |x: f64| LEFT + (x - x0) / (x1 - x0) * PLOT_W;
    let ys = |y: f64| bottom - (y - y0) / (y1 - y0) * PLOT_H;
    let mut doc = document(class, label, LEFT + PLOT_W + 70.0, bottom + 45.0);
    for (v, name) in levels.iter().filter(|(v, _)| v.is_finite()) {
        doc = doc.add(
            Line::new()
                .set("class", "limit")
                .set("x1", r(LEFT))
                .set("x2", r(LEFT + PLOT_W))
                .set("y1", r(ys(*v)))
                .set("y2", r(ys(*v)))
                .set("stroke", "#d62828")
                .set("stroke-dasharray", "4 3")
                .add(Title::new(name.clone())),
        );
    }
    let mut legend = Group::new().set("class", "legend");
    for (k, s) in series.iter().enumerate() {
        let colour = part_colour(k as u64 + 1);
        let points = s
            .points
            .iter()
            .map(|p| format!("{},{}", r(xs(p[0])), r(ys(p[1]))))
            .collect::<Vec<_>>()
            .join(" ");
        doc = doc.add(
            Polyline::new()
                .set("class", "curve")
                .set("points", points)
                .set("fill", "none")
                .set("stroke", colour.clone())
                .set("stroke-width", 1.5)
                .add(Title::new(s.name.clone())),
        );
        legend = legend.add(
            text(
                LEFT + PLOT_W + 8.0,
                TOP + 12.0 * (k + 1) as f64,
                "start",
                s.name.clone(),
            )
            .set("fill", colour),
        );
    }
    doc.add(legend)
        .add(y_axis(LEFT, bottom, TOP, y0, y1, y_title))
        .add(x_axis(bottom, LEFT, LEFT + PLOT_W, x0, x1, x_title))
}

/// The three figures of `m`: phase plane, q(t), torques.
pub fn svgs(m: &MoveFigures) -> Vec<Document> {
    let mut out = vec![
        chart(
            "figure-phase",
            &format!("{}: phase plane", m.label),
            &[Some(&m.phase), m.max_velocity.as_ref()]
                .into_iter()
                .flatten()
                .collect::<Vec<_>>(),
            &[],
            "s (path parameter)",
            "ṡ",
        ),
        chart(
            "figure-joints",
            &format!("{}: joint angles", m.label),
            &m.joints.iter().collect::<Vec<_>>(),
            &[],
            "t (s)",
            "q (rad)",
        ),
    ];
    for (s, limit) in &m.torques {
        out.push(chart(
            "figure-torque",
            &format!("{}: torque of joint {}", m.label, s.name),
            &[s],
            &[
                (*limit, format!("+u_max {limit:.1} N·m")),
                (-*limit, format!("-u_max {limit:.1} N·m")),
            ],
            "t (s)",
            &format!("{} (N·m)", s.name),
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chart_draws_one_curve_per_series_and_its_limits_at_their_values() {
        let u = Series {
            name: "u1".into(),
            points: vec![[0.0, 0.0], [1.0, 50.0], [2.0, -50.0]],
        };
        let doc = chart(
            "figure-torque",
            "test",
            &[&u],
            &[(100.0, "+".into()), (-100.0, "-".into())],
            "t",
            "u",
        );
        let text = doc.to_string();
        let xml = roxmltree::Document::parse(&text).expect("the SVG is XML");
        let of = |c: &str| -> Vec<roxmltree::Node> {
            xml.descendants()
                .filter(|n| n.attribute("class") == Some(c))
                .collect()
        };
        assert_eq!(of("curve").len(), 1);
        let limits = of("limit");
        assert_eq!(limits.len(), 2);
        // The range is -100..100: +100 at the top, -100 at the bottom.
        let y = |n: &roxmltree::Node| n.attribute("y1").and_then(|v| v.parse::<f64>().ok());
        assert_eq!(y(&limits[0]), Some(TOP));
        assert_eq!(y(&limits[1]), Some(TOP + PLOT_H));
        // The curve's point (1 s, 50 N·m): half way along, a quarter down.
        let pts = of("curve")[0]
            .attribute("points")
            .unwrap_or_default()
            .to_string();
        let second = pts.split(' ').nth(1).unwrap_or_default();
        assert_eq!(
            second,
            format!("{},{}", LEFT + PLOT_W / 2.0, TOP + PLOT_H / 4.0)
        );
    }
}
