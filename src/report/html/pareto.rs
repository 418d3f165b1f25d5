//! An experiment's variants in the plane of cycle time against energy per
//! part (`torpl explore --report`): every feasible variant a dot, the
//! Pareto front's drawn over them and joined by a line, the best one ringed.

use super::svg::{document, r, text, x_axis, y_axis};
use svg::Document;
use svg::node::element::{Circle, Polyline, Title};

/// One variant: its number, cycle time (s) and energy per part (J).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    pub variant: u64,
    pub cycle_time: f64,
    pub energy_j: f64,
    pub on_front: bool,
    pub best: bool,
}

const LEFT: f64 = 70.0;
const TOP: f64 = 20.0;
const WIDTH: f64 = 640.0;
const HEIGHT: f64 = 360.0;

/// The scatter of `points` (the front's in order of cycle time).
pub fn svg(points: &[Point]) -> Document {
    let mut doc = document(
        "figure-pareto",
        "Cycle time against energy per part, the Pareto front drawn",
        LEFT + WIDTH + 20.0,
        TOP + HEIGHT + 50.0,
    );
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for p in points {
        x0 = x0.min(p.cycle_time);
        x1 = x1.max(p.cycle_time);
        y0 = y0.min(p.energy_j);
        y1 = y1.max(p.energy_j);
    }
    if points.is_empty() {
        return doc.add(text(
            LEFT + WIDTH / 2.0,
            TOP + HEIGHT / 2.0,
            "middle",
            "no feasible variant",
        ));
    }
    // A margin of 5 % (or 1 unit for a single value) about the data.
    let pad = |lo: f64, hi: f64| {
        let m = if hi > lo { (hi - lo) * 0.05 } else { 1.0 };
        (lo - m, hi + m)
    };
    let ((x0, x1), (y0, y1)) = (pad(x0, x1), pad(y0, y1));
    let px = |x: f64| LEFT + (x - x0) / (x1 - x0) * WIDTH;
    let py = |y: f64| TOP + HEIGHT - (y - y0) / (y1 - y0) * HEIGHT;
    doc = doc
        .add(x_axis(
            TOP + HEIGHT,
            LEFT,
            LEFT + WIDTH,
            x0,
            x1,
            "cycle time (s)",
        ))
        .add(y_axis(
            LEFT,
            TOP + HEIGHT,
            TOP,
            y0,
            y1,
            "energy per part (J)",
        ));
    let front: Vec<String> = points
        .iter()
        .filter(|p| p.on_front)
        .map(|p| format!("{},{}", r(px(p.cycle_time)), r(py(p.energy_j))))
        .collect();
    if front.len() > 1 {
        doc = doc.add(
            Polyline::new()
                .set("points", front.join(" "))
                .set("fill", "none")
                .set("stroke", "#d62728")
                .set("stroke-width", 1.5)
                .set("class", "front"),
        );
    }
    for p in points
        .iter()
        .filter(|p| !p.on_front)
        .chain(points.iter().filter(|p| p.on_front))
    {
        let tip = format!(
            "variant {}: {:.3} s, {:.3} J{}",
            p.variant,
            p.cycle_time,
            p.energy_j,
            if p.on_front { " (on the front)" } else { "" }
        );
        let mut dot = Circle::new()
            .set("cx", r(px(p.cycle_time)))
            .set("cy", r(py(p.energy_j)))
            .set("r", if p.on_front { 4 } else { 3 })
            .set("fill", if p.on_front { "#d62728" } else { "#1f77b4" })
            .set(
                "class",
                if p.on_front {
                    "variant front"
                } else {
                    "variant"
                },
            );
        dot = dot.add(Title::new(tip));
        doc = doc.add(dot);
        if p.best {
            doc = doc.add(
                Circle::new()
                    .set("cx", r(px(p.cycle_time)))
                    .set("cy", r(py(p.energy_j)))
                    .set("r", 8)
                    .set("fill", "none")
                    .set("stroke", "#222")
                    .set("class", "best"),
            );
        }
    }
    doc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_variant_is_a_dot_and_the_front_a_line_through_its_own() {
        let p = |variant, cycle_time, energy_j, on_front| Point {
            variant,
            cycle_time,
            energy_j,
            on_front,
            best: variant == 0,
        };
        let s = svg(&[
            p(0, 10.0, 5.0, true),
            p(1, 11.0, 3.0, true),
            p(2, 12.0, 6.0, false),
        ])
        .to_string();
        assert_eq!(
            s.matches("<circle").count(),
            4,
            "3 dots and the ring of the best"
        );
        assert_eq!(s.matches("class=\"variant front\"").count(), 2);
        assert_eq!(s.matches("<polyline").count(), 1);
        assert!(s.contains("variant 2: 12.000 s, 6.000 J"));
    }
}
