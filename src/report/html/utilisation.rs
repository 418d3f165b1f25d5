//! Device utilisation at a glance: per device a stacked bar of the run's
//! time FREE, READY and WORKING, and the robot's time split into move empty,
//! move holding, pickup, place and idle (the shares of the report's tables).

use super::svg::{colour, document, r, text, x_axis};
use crate::line::RobotTimes;
use crate::report::DeviceRow;
use crate::report::timeline::Activity;
use svg::Document;
use svg::node::element::{Group, Rectangle, Title};

pub const LEFT: f64 = 120.0;
pub const PLOT: f64 = 700.0;
pub const BAR: f64 = 18.0;
pub const GAP: f64 = 8.0;
pub const TOP: f64 = 10.0;

/// One row: its name and (activity, share of the run) segments.
fn row(name: &str, y: f64, segments: &[(Activity, f64)]) -> Group {
    let mut g = Group::new().set("class", "utilisation").add(text(
        LEFT - 8.0,
        y + BAR / 2.0 + 4.0,
        "end",
        name,
    ));
    let mut x = LEFT;
    for &(a, share) in segments {
        let w = share.max(0.0) * PLOT;
        g = g.add(
            Rectangle::new()
                .set("class", "segment")
                .set("data-activity", super::gantt::activity_key(a))
                .set("x", r(x))
                .set("y", r(y))
                .set("width", r(w))
                .set("height", r(BAR))
                .set("fill", colour(a))
                .set("stroke", "#fff")
                .set("stroke-width", 0.5)
                .add(Title::new(format!(
                    "{name}: {} {:.1} %",
                    a.label(),
                    100.0 * share
                ))),
        );
        x += w;
    }
    let busy: f64 = segments
        .iter()
        .filter(|(a, _)| !matches!(a, Activity::Free | Activity::Idle))
        .map(|(_, s)| s)
        .sum();
    g.add(text(
        LEFT + PLOT + 8.0,
        y + BAR / 2.0 + 4.0,
        "start",
        format!("{:.1} % busy", 100.0 * busy),
    ))
}

/// The bars of `devices` and of the robot's `robot` seconds of `sim_time`.
pub fn svg(devices: &[DeviceRow], robot: &RobotTimes, sim_time: f64) -> Document {
    let rows = devices.len() + 1;
    let axis_y = TOP + rows as f64 * (BAR + GAP);
    let mut doc = document(
        "figure-utilisation",
        "Utilisation of the devices and the robot",
        LEFT + PLOT + 110.0,
        axis_y + 40.0,
    );
    for (k, d) in devices.iter().enumerate() {
        let y = TOP + k as f64 * (BAR + GAP);
        doc = doc.add(row(
            &d.name,
            y,
            &[
                (Activity::Working, d.working),
                (Activity::Ready, d.ready),
                (Activity::Free, d.free),
            ],
        ));
    }
    let share = |s: f64| if sim_time > 0.0 { s / sim_time } else { 0.0 };
    let y = TOP + devices.len() as f64 * (BAR + GAP);
    doc = doc.add(row(
        "robot",
        y,
        &[
            (Activity::MoveEmpty, share(robot.move_empty)),
            (Activity::MoveHolding, share(robot.move_holding)),
            (Activity::Pickup, share(robot.pickup)),
            (Activity::Place, share(robot.place)),
            (Activity::Idle, share(robot.idle)),
        ],
    ));
    doc.add(x_axis(
        axis_y,
        LEFT,
        LEFT + PLOT,
        0.0,
        100.0,
        "share of the run (%)",
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_bar_per_device_and_the_robot_with_its_shares() {
        let dev = |name: &str, free, ready, working| DeviceRow {
            name: name.into(),
            index: 0,
            free,
            ready,
            working,
            breakdowns: None,
        };
        let devices = [dev("feeder", 0.0, 1.0, 0.0), dev("mill", 0.25, 0.25, 0.5)];
        let robot = RobotTimes {
            move_empty: 10.0,
            move_holding: 20.0,
            pickup: 5.0,
            place: 5.0,
            idle: 60.0,
        };
        let text = svg(&devices, &robot, 100.0).to_string();
        let doc = roxmltree::Document::parse(&text).expect("the SVG is XML");
        let rows: Vec<_> = doc
            .descendants()
            .filter(|n| n.attribute("class") == Some("utilisation"))
            .collect();
        assert_eq!(rows.len(), 3);
        let width = |row: &roxmltree::Node, a: &str| -> f64 {
            row.children()
                .find(|n| n.attribute("data-activity") == Some(a))
                .and_then(|n| n.attribute("width"))
                .and_then(|w| w.parse().ok())
                .unwrap_or(f64::NAN)
        };
        assert!((width(&rows[1], "working") - PLOT / 2.0).abs() < 0.01);
        assert!((width(&rows[2], "idle") - 0.6 * PLOT).abs() < 0.01);
        assert!((width(&rows[2], "move-holding") - 0.2 * PLOT).abs() < 0.01);
        assert!(text.contains("40.0 % busy"), "the robot is busy 40 %");
    }
}
