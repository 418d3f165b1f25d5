//! What every figure of the HTML report shares: the SVG document, axes with
//! round ticks, rounding of coordinates, the colours of the lanes' activities
//! and of parts. The figures build their elements with the `svg` crate, which
//! escapes text and attributes.

use crate::report::timeline::Activity;
use svg::Document;
use svg::node::element::{Group, Line, Text};

/// A coordinate rounded to 0.01 px: the page stays small and the figure the same.
pub fn r(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

/// An empty figure `width` × `height` px, scaled to its container, named for
/// screen readers and for tests by `class` (`figure-gantt`, ...).
pub fn document(class: &str, label: &str, width: f64, height: f64) -> Document {
    Document::new()
        .set("viewBox", (0, 0, r(width), r(height)))
        .set("width", r(width))
        .set("class", format!("figure {class}"))
        .set("role", "img")
        .set("aria-label", label)
        .set("font-family", "sans-serif")
        .set("font-size", 11)
}

/// A text at (x, y).
pub fn text(x: f64, y: f64, anchor: &str, content: impl Into<String>) -> Text {
    Text::new(content)
        .set("x", r(x))
        .set("y", r(y))
        .set("text-anchor", anchor)
}

/// Round tick values covering `lo..=hi`, about `n` of them (1, 2 or 5 × 10^k apart).
pub fn ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if hi <= lo || !lo.is_finite() || !hi.is_finite() {
        return vec![lo];
    }
    let raw = (hi - lo) / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    // Of the round steps near the raw one, the one whose count is nearest n.
    let count = |step: f64| ((hi / step).floor() - (lo / step).ceil() + 1.0).max(0.0);
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .min_by(|a, b| {
            let da = (count(*a) - n as f64).abs();
            let db = (count(*b) - n as f64).abs();
            da.total_cmp(&db)
        })
        .unwrap_or(mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// A tick's label: as many decimals as the step needs.
pub fn tick_label(v: f64, ticks: &[f64]) -> String {
    let step = match ticks {
        [a, b, ..] => (b - a).abs(),
        _ => 1.0,
    };
    let decimals = if step >= 1.0 {
        0
    } else {
        (-step.log10()).ceil() as usize
    };
    format!("{v:.decimals$}")
}

/// A horizontal axis at `y` from `x0` to `x1` px for values `lo..hi`, with
/// ticks, their labels and a title.
pub fn x_axis(y: f64, x0: f64, x1: f64, lo: f64, hi: f64, title: &str) -> Group {
    let mut g = Group::new().set("class", "axis");
    g = g.add(
        Line::new()
            .set("x1", r(x0))
            .set("x2", r(x1))
            .set("y1", r(y))
            .set("y2", r(y))
            .set("stroke", "#444"),
    );
    let ts = ticks(lo, hi, 8);
    let span = hi - lo;
    for &t in &ts {
        let x = if span > 0.0 {
            x0 + (t - lo) / span * (x1 - x0)
        } else {
            x0
        };
        g = g
            .add(
                Line::new()
                    .set("x1", r(x))
                    .set("x2", r(x))
                    .set("y1", r(y))
                    .set("y2", r(y + 4.0))
                    .set("stroke", "#444"),
            )
            .add(text(x, y + 15.0, "middle", tick_label(t, &ts)));
    }
    g.add(text((x0 + x1) / 2.0, y + 30.0, "middle", title))
}

/// A vertical axis at `x` from `y0` (bottom) to `y1` (top) px for values `lo..hi`.
pub fn y_axis(x: f64, y0: f64, y1: f64, lo: f64, hi: f64, title: &str) -> Group {
    let mut g = Group::new().set("class", "axis");
    g = g.add(
        Line::new()
            .set("x1", r(x))
            .set("x2", r(x))
            .set("y1", r(y0))
            .set("y2", r(y1))
            .set("stroke", "#444"),
    );
    let ts = ticks(lo, hi, 5);
    let span = hi - lo;
    for &v in &ts {
        let y = if span > 0.0 {
            y0 - (v - lo) / span * (y0 - y1)
        } else {
            y0
        };
        g = g
            .add(
                Line::new()
                    .set("x1", r(x - 4.0))
                    .set("x2", r(x))
                    .set("y1", r(y))
                    .set("y2", r(y))
                    .set("stroke", "#444"),
            )
            .add(text(x - 6.0, y + 4.0, "end", tick_label(v, &ts)));
    }
    let mid = (y0 + y1) / 2.0;
    g.add(text(x - 42.0, mid, "middle", title).set(
        "transform",
        format!("rotate(-90 {} {})", r(x - 42.0), r(mid)),
    ))
}

/// The fill of an activity (the paper's Fig. 10a shades, in colour).
pub fn colour(a: Activity) -> &'static str {
    match a {
        Activity::Free => "#e8e8e8",
        Activity::Ready => "#f2c14e",
        Activity::Loaded => "#f7dd9c",
        Activity::Working => "#3a86c8",
        Activity::Failed => "#d62828",
        Activity::MoveEmpty => "#9bc995",
        Activity::MoveHolding => "#2e8b57",
        Activity::Pickup => "#8e5fb3",
        Activity::Place => "#c47ac0",
        Activity::Idle => "#f4f4f4",
    }
}

/// A part's own colour: hues spread by the golden angle, so neighbours differ.
pub fn part_colour(part: u64) -> String {
    let hue = (part as f64 * 137.508) % 360.0;
    format!("hsl({hue:.0},70%,40%)")
}

/// The fills of the flow-time split: processing, transfer, waiting.
pub const SPLIT: [(&str, &str); 3] = [
    ("processing", "#3a86c8"),
    ("transfer", "#2e8b57"),
    ("waiting", "#f2c14e"),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        assert_eq!(ticks(0.0, 10.0, 5), [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(ticks(3.0, 97.0, 4), [20.0, 40.0, 60.0, 80.0]);
        let t = ticks(0.0, 0.3, 3);
        assert_eq!(tick_label(t[1], &t), "0.1");
        assert_eq!(ticks(5.0, 5.0, 4), [5.0]);
    }
}
