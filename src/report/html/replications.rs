//! The figure of `torpl run --replications R --report F.html`: each
//! replication's steady-state cycle time as a dot, in replication order,
//! over the band of the mean's 95 % confidence interval and the line of the
//! mean.

use super::svg::{document, r, text, x_axis, y_axis};
use crate::report::replications::Stat;
use svg::Document;
use svg::node::element::{Circle, Line, Rectangle, Title};

const LEFT: f64 = 70.0;
const TOP: f64 = 20.0;
const WIDTH: f64 = 760.0;
const HEIGHT: f64 = 260.0;

/// The dots of `cycles` (one per replication, in order; `None` where a
/// replication has no cycle time) against `stat`, their mean and interval.
pub fn svg(cycles: &[Option<f64>], stat: &Stat) -> Document {
    let values: Vec<f64> = cycles.iter().flatten().copied().collect();
    let lo = values
        .iter()
        .copied()
        .chain([stat.ci95[0]])
        .fold(f64::INFINITY, f64::min);
    let hi = values
        .iter()
        .copied()
        .chain([stat.ci95[1]])
        .fold(f64::NEG_INFINITY, f64::max);
    // A little room above and below; a spread of 0 gets ±1 % of the value.
    let pad = if hi > lo {
        (hi - lo) * 0.08
    } else {
        (hi.abs() * 0.01).max(1e-3)
    };
    let (lo, hi) = (lo - pad, hi + pad);
    let bottom = TOP + HEIGHT;
    let y_of = |v: f64| bottom - (v - lo) / (hi - lo) * HEIGHT;
    let n = cycles.len().max(1);
    let x_of = |i: usize| LEFT + (i as f64 + 0.5) / n as f64 * WIDTH;
    let mut doc = document(
        "figure-replications",
        "The cycle time of each replication, with the mean and its 95 % interval",
        LEFT + WIDTH + 20.0,
        bottom + 45.0,
    );
    let (band_top, band_bottom) = (y_of(stat.ci95[1]), y_of(stat.ci95[0]));
    doc = doc
        .add(
            Rectangle::new()
                .set("class", "ci95")
                .set("x", r(LEFT))
                .set("y", r(band_top))
                .set("width", r(WIDTH))
                .set("height", r((band_bottom - band_top).max(0.5)))
                .set("fill", "#c6dbef")
                .add(Title::new(format!(
                    "95 % interval of the mean: [{:.3}, {:.3}] s",
                    stat.ci95[0], stat.ci95[1]
                ))),
        )
        .add(
            Line::new()
                .set("class", "mean")
                .set("x1", r(LEFT))
                .set("x2", r(LEFT + WIDTH))
                .set("y1", r(y_of(stat.mean)))
                .set("y2", r(y_of(stat.mean)))
                .set("stroke", "#08519c")
                .add(Title::new(format!("mean {:.3} s", stat.mean))),
        );
    for (i, c) in cycles.iter().enumerate() {
        let Some(c) = c else { continue };
        doc = doc.add(
            Circle::new()
                .set("class", "replication")
                .set("cx", r(x_of(i)))
                .set("cy", r(y_of(*c)))
                .set("r", 3)
                .set("fill", "#e6550d")
                .add(Title::new(format!("replication {i}: {c:.3} s"))),
        );
    }
    doc.add(y_axis(LEFT, bottom, TOP, lo, hi, "cycle time (s)"))
        .add(x_axis(
            bottom,
            LEFT,
            LEFT + WIDTH,
            0.0,
            n as f64,
            "replication",
        ))
        .add(text(
            LEFT + WIDTH,
            TOP - 6.0,
            "end",
            format!(
                "mean {:.3} s, 95 % interval [{:.3}, {:.3}] s",
                stat.mean, stat.ci95[0], stat.ci95[1]
            ),
        ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_dot_per_replication_with_a_cycle_over_the_band_of_the_interval() {
        let cycles = [Some(10.0), Some(12.0), None, Some(11.0)];
        let stat = Stat::of(&[10.0, 12.0, 11.0]).expect("three values");
        let text = svg(&cycles, &stat).to_string();
        let doc = roxmltree::Document::parse(&text).expect("the SVG is XML");
        let dots: Vec<_> = doc
            .descendants()
            .filter(|n| n.attribute("class") == Some("replication"))
            .collect();
        assert_eq!(dots.len(), 3);
        let y = |n: &roxmltree::Node| n.attribute("cy").and_then(|v| v.parse::<f64>().ok());
        // Larger cycle times sit higher (smaller y).
        let (a, b, c) = (y(&dots[0]), y(&dots[1]), y(&dots[2]));
        assert!(b < c && c < a, "{a:?} {b:?} {c:?}");
        let band = doc
            .descendants()
            .find(|n| n.attribute("class") == Some("ci95"))
            .expect("the interval's band");
        let top = band.attribute("y").and_then(|v| v.parse::<f64>().ok());
        let height = band.attribute("height").and_then(|v| v.parse::<f64>().ok());
        let (Some(top), Some(height)) = (top, height) else {
            panic!("the band has no place")
        };
        // The mean's dot (11 s) lies inside the band.
        let mean_y = c.expect("a y");
        assert!(
            top <= mean_y && mean_y <= top + height,
            "{top} {height} {mean_y}"
        );
        assert!(text.contains("mean 11.000 s"), "{text}");
    }
}
