//! The Gantt chart of the run's window (Fig. 10a): one lane per device and
//! one for the robot, each bar coloured by what the lane does (FREE / READY /
//! WORKING; move empty, move holding, pickup, place, idle), a stripe under it
//! in the colour of the part it concerns, its number written in when the bar
//! is wide enough, and an SVG `<title>` that a browser shows on hover.

use super::svg::{colour, document, part_colour, r, text, x_axis};
use crate::report::timeline::{Activity, Gantt};
use svg::Document;
use svg::node::element::{Group, Rectangle, Title};

/// The left margin, where the lanes' names go, px.
pub const LEFT: f64 = 120.0;
/// The width of the time axis, px.
pub const PLOT: f64 = 840.0;
/// A lane's height and the gap under it, px.
pub const LANE: f64 = 24.0;
pub const GAP: f64 = 8.0;
/// The top margin, px.
pub const TOP: f64 = 10.0;

/// The x coordinate of time `t` in the chart of `g`.
pub fn x_of(g: &Gantt, t: f64) -> f64 {
    let span = g.end - g.start;
    if span > 0.0 {
        LEFT + (t - g.start) / span * PLOT
    } else {
        LEFT
    }
}

/// The activities of the legend, in its order.
const LEGEND: [Activity; 10] = [
    Activity::Free,
    Activity::Ready,
    Activity::Loaded,
    Activity::Working,
    Activity::Failed,
    Activity::MoveEmpty,
    Activity::MoveHolding,
    Activity::Pickup,
    Activity::Place,
    Activity::Idle,
];

/// The chart of `g`.
pub fn svg(g: &Gantt) -> Document {
    let lanes_h = g.lanes.len() as f64 * (LANE + GAP);
    let axis_y = TOP + lanes_h;
    let legend_y = axis_y + 48.0;
    let height = legend_y + 40.0;
    let mut doc = document(
        "figure-gantt",
        "Gantt chart of the devices and the robot",
        LEFT + PLOT + 20.0,
        height,
    );
    for (k, lane) in g.lanes.iter().enumerate() {
        let y = TOP + k as f64 * (LANE + GAP);
        let mut lg = Group::new().set("class", "lane").add(
            text(LEFT - 8.0, y + LANE / 2.0 + 4.0, "end", lane.name.clone())
                .set("class", "lane-name"),
        );
        lg = lg.add(
            Rectangle::new()
                .set("x", r(LEFT))
                .set("y", r(y))
                .set("width", r(PLOT))
                .set("height", r(LANE))
                .set("fill", "none")
                .set("stroke", "#ccc"),
        );
        for b in &lane.bars {
            let (x0, x1) = (x_of(g, b.start), x_of(g, b.end));
            let w = (x1 - x0).max(0.0);
            let part = b.part.map_or(String::new(), |p| format!(" · part {p}"));
            let tip = format!(
                "{} {}{part} · {:.3}–{:.3} s ({:.3} s)",
                lane.name,
                b.activity.label(),
                b.start,
                b.end,
                b.end - b.start
            );
            let mut bar = Rectangle::new()
                .set("class", "bar")
                .set("data-activity", activity_key(b.activity))
                .set("x", r(x0))
                .set("y", r(y))
                .set("width", r(w))
                .set("height", r(LANE))
                .set("fill", colour(b.activity))
                .add(Title::new(tip.clone()));
            if let Some(p) = b.part {
                bar = bar.set("data-part", p);
            }
            lg = lg.add(bar);
            if let Some(p) = b.part {
                lg = lg.add(
                    Rectangle::new()
                        .set("class", "part-stripe")
                        .set("x", r(x0))
                        .set("y", r(y + LANE - 4.0))
                        .set("width", r(w))
                        .set("height", 4)
                        .set("fill", part_colour(p))
                        .add(Title::new(tip)),
                );
                let label = p.to_string();
                if w > 7.0 * label.len() as f64 + 4.0 {
                    lg = lg.add(
                        text(x0 + w / 2.0, y + LANE / 2.0 + 2.0, "middle", label)
                            .set("class", "part-label")
                            .set("font-size", 10)
                            .set("pointer-events", "none"),
                    );
                }
            }
        }
        doc = doc.add(lg);
    }
    doc = doc.add(x_axis(
        axis_y,
        LEFT,
        LEFT + PLOT,
        g.start,
        g.end,
        "time (s)",
    ));
    let mut legend = Group::new().set("class", "legend");
    let (mut x, mut legend_y) = (LEFT, legend_y);
    for a in LEGEND {
        let label = a.label();
        if x + 16.0 + 6.5 * label.chars().count() as f64 > LEFT + PLOT {
            x = LEFT;
            legend_y += 18.0;
        }
        legend = legend
            .add(
                Rectangle::new()
                    .set("x", r(x))
                    .set("y", r(legend_y - 10.0))
                    .set("width", 12)
                    .set("height", 12)
                    .set("fill", colour(a))
                    .set("stroke", "#999"),
            )
            .add(text(x + 16.0, legend_y, "start", label));
        x += 16.0 + 6.5 * label.chars().count() as f64 + 14.0;
    }
    doc.add(legend)
}

/// The `data-activity` of a bar.
pub fn activity_key(a: Activity) -> &'static str {
    match a {
        Activity::Free => "free",
        Activity::Ready => "ready",
        Activity::Loaded => "loaded",
        Activity::Working => "working",
        Activity::Failed => "failed",
        Activity::MoveEmpty => "move-empty",
        Activity::MoveHolding => "move-holding",
        Activity::Pickup => "pickup",
        Activity::Place => "place",
        Activity::Idle => "idle",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::timeline::{Bar, Lane};

    fn gantt() -> Gantt {
        let bar = |start, end, activity, part| Bar {
            start,
            end,
            activity,
            part,
        };
        Gantt {
            start: 100.0,
            end: 200.0,
            lanes: vec![
                Lane {
                    name: "feeder".into(),
                    bars: vec![bar(100.0, 200.0, Activity::Ready, None)],
                },
                Lane {
                    name: "mill".into(),
                    bars: vec![
                        bar(100.0, 125.0, Activity::Free, None),
                        bar(125.0, 175.0, Activity::Working, Some(7)),
                        bar(175.0, 200.0, Activity::Ready, Some(7)),
                    ],
                },
                Lane {
                    name: "robot".into(),
                    bars: vec![
                        bar(100.0, 120.0, Activity::Idle, None),
                        bar(120.0, 125.0, Activity::Place, Some(7)),
                    ],
                },
            ],
            truncated: false,
        }
    }

    #[test]
    fn one_lane_per_lane_and_one_bar_per_interval_at_its_time() {
        let g = gantt();
        let text = svg(&g).to_string();
        let doc = roxmltree::Document::parse(&text).expect("the SVG is XML");
        let class = |n: &roxmltree::Node, c: &str| n.attribute("class") == Some(c);
        let lanes: Vec<_> = doc.descendants().filter(|n| class(n, "lane")).collect();
        assert_eq!(lanes.len(), 3);
        let bars: Vec<_> = doc.descendants().filter(|n| class(n, "bar")).collect();
        assert_eq!(bars.len(), 6);
        let working = bars
            .iter()
            .find(|n| n.attribute("data-activity") == Some("working"))
            .expect("the WORKING bar");
        let x: f64 = working
            .attribute("x")
            .and_then(|v| v.parse().ok())
            .unwrap_or(-1.0);
        let w: f64 = working
            .attribute("width")
            .and_then(|v| v.parse().ok())
            .unwrap_or(-1.0);
        // 125 s is a quarter into the window 100..200 s; 50 s is half of it.
        assert!((x - (LEFT + PLOT / 4.0)).abs() < 0.01, "x = {x}");
        assert!((w - PLOT / 2.0).abs() < 0.01, "width = {w}");
        assert_eq!(working.attribute("data-part"), Some("7"));
        let title = working
            .children()
            .find(|c| c.has_tag_name("title"))
            .and_then(|t| t.text())
            .unwrap_or_default();
        assert!(
            title.contains("mill WORKING · part 7 · 125.000–175.000 s"),
            "{title}"
        );
        // The part's stripes: under its three bars.
        let stripes = doc
            .descendants()
            .filter(|n| class(n, "part-stripe"))
            .count();
        assert_eq!(stripes, 3);
        let names: Vec<_> = doc
            .descendants()
            .filter(|n| class(n, "lane-name"))
            .filter_map(|n| n.text().map(str::trim))
            .collect();
        assert_eq!(names, ["feeder", "mill", "robot"]);
    }
}
