//! Each numeric factor's effect on the cycle time over its range, as
//! horizontal bars from zero (`torpl explore --report`): the longest bar is
//! the factor to change first.

use super::svg::{document, r, text, x_axis};
use svg::Document;
use svg::node::element::{Rectangle, Title};

const LEFT: f64 = 230.0;
const PLOT: f64 = 460.0;
const BAR: f64 = 18.0;
const GAP: f64 = 8.0;
const TOP: f64 = 10.0;

/// The bars of `effects`: (factor, change of the cycle time over its range, s).
pub fn svg(effects: &[(String, f64)]) -> Document {
    let axis_y = TOP + effects.len().max(1) as f64 * (BAR + GAP);
    let mut doc = document(
        "figure-effects",
        "Each factor's change of the cycle time over its range",
        LEFT + PLOT + 40.0,
        axis_y + 40.0,
    );
    let reach = effects.iter().map(|e| e.1.abs()).fold(0.0, f64::max);
    let (lo, hi) = if reach > 0.0 {
        (-reach, reach)
    } else {
        (-1.0, 1.0)
    };
    let px = |v: f64| LEFT + (v - lo) / (hi - lo) * PLOT;
    for (k, (name, v)) in effects.iter().enumerate() {
        let y = TOP + k as f64 * (BAR + GAP);
        let (a, b) = (px(0.0_f64.min(*v)), px(0.0_f64.max(*v)));
        doc = doc
            .add(text(LEFT - 8.0, y + BAR * 0.7, "end", name.clone()))
            .add(
                Rectangle::new()
                    .set("x", r(a))
                    .set("y", r(y))
                    .set("width", r((b - a).max(0.5)))
                    .set("height", BAR)
                    .set("fill", if *v > 0.0 { "#d62728" } else { "#2ca02c" })
                    .set("class", "effect")
                    .add(Title::new(format!("{name}: {v:+.3} s over its range"))),
            );
    }
    doc.add(x_axis(
        axis_y,
        LEFT,
        LEFT + PLOT,
        lo,
        hi,
        "change of the cycle time over the factor's range (s)",
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bar_per_factor_on_its_side_of_zero() {
        let s = svg(&[("a".into(), 200.0), ("b".into(), -50.0)]).to_string();
        assert_eq!(s.matches("class=\"effect\"").count(), 2);
        // a lengthens the cycle (red), b shortens it (green).
        assert!(s.contains("#d62728") && s.contains("#2ca02c"));
        assert!(s.contains("b: -50.000 s over its range"));
    }
}
