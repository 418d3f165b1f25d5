//! Where each part's time goes (Fig. 10b): for the parts of the Gantt
//! chart's window, a stacked bar of processing, transfer and waiting that
//! adds up to the part's flow time; and over all delivered parts, the
//! histogram of flow times with its minimum, mean and maximum.

use super::svg::{SPLIT, document, part_colour, r, text, x_axis, y_axis};
use crate::report::timeline::{FlowStats, PartFlow};
use svg::Document;
use svg::node::element::{Group, Line, Rectangle, Title};

pub const LEFT: f64 = 120.0;
pub const PLOT: f64 = 560.0;
pub const BAR: f64 = 16.0;
pub const GAP: f64 = 6.0;
pub const TOP: f64 = 10.0;

/// The stacked bars of `parts`, on one time scale from 0 to the longest flow.
pub fn split_svg(parts: &[PartFlow]) -> Document {
    let longest = parts.iter().map(|p| p.times.flow()).fold(0.0_f64, f64::max);
    let scale = if longest > 0.0 { PLOT / longest } else { 0.0 };
    let axis_y = TOP + parts.len() as f64 * (BAR + GAP);
    let legend_y = axis_y + 48.0;
    let mut doc = document(
        "figure-flow-split",
        "Flow time of each part in the window: processing, transfer, waiting",
        LEFT + PLOT + 300.0,
        legend_y + 20.0,
    );
    for (k, p) in parts.iter().enumerate() {
        let y = TOP + k as f64 * (BAR + GAP);
        let t = p.times;
        let mut g = Group::new()
            .set("class", "part")
            .set("data-part", p.part)
            .add(
                text(
                    LEFT - 8.0,
                    y + BAR / 2.0 + 4.0,
                    "end",
                    format!("part {}", p.part),
                )
                .set("fill", part_colour(p.part)),
            );
        let mut x = LEFT;
        for ((name, fill), secs) in SPLIT.iter().zip([t.processing, t.transfer, t.waiting]) {
            let w = secs.max(0.0) * scale;
            g = g.add(
                Rectangle::new()
                    .set("class", "segment")
                    .set("data-kind", *name)
                    .set("x", r(x))
                    .set("y", r(y))
                    .set("width", r(w))
                    .set("height", r(BAR))
                    .set("fill", *fill)
                    .add(Title::new(format!("part {}: {name} {secs:.3} s", p.part))),
            );
            x += w;
        }
        g = g.add(text(
            x + 6.0,
            y + BAR / 2.0 + 4.0,
            "start",
            format!(
                "{:.3} s (picked {:.3} s, delivered {:.3} s)",
                t.flow(),
                t.feeder_pickup,
                t.completion
            ),
        ));
        doc = doc.add(g);
    }
    doc = doc.add(x_axis(axis_y, LEFT, LEFT + PLOT, 0.0, longest, "seconds"));
    doc.add(legend(LEFT, legend_y))
}

fn legend(x0: f64, y: f64) -> Group {
    let mut g = Group::new().set("class", "legend");
    let mut x = x0;
    for (name, fill) in SPLIT {
        g = g
            .add(
                Rectangle::new()
                    .set("x", r(x))
                    .set("y", r(y - 10.0))
                    .set("width", 12)
                    .set("height", 12)
                    .set("fill", fill),
            )
            .add(text(x + 16.0, y, "start", name));
        x += 110.0;
    }
    g
}

pub const HIST_H: f64 = 160.0;

/// The histogram of flow times over all parts, with the minimum, mean and
/// maximum marked.
pub fn histogram_svg(s: &FlowStats) -> Document {
    let left = 70.0;
    let top = 44.0;
    let bottom = top + HIST_H;
    let mut doc = document(
        "figure-flow-histogram",
        "Distribution of the flow time over all delivered parts",
        left + PLOT + 40.0,
        bottom + 50.0,
    );
    // Only the bins from the shortest flow time to the longest are drawn.
    let first = s.bins.iter().position(|&c| c > 0).unwrap_or(0);
    let used = s
        .bins
        .iter()
        .rposition(|&c| c > 0)
        .map_or(0, |i| i + 1)
        .max(first);
    let bin = |i: usize| s.bin_origin + i as f64 * s.bin_width;
    let (lo, hi) = (bin(first), bin(used));
    let most = s.bins.iter().copied().max().unwrap_or(0) as f64;
    let xs = |v: f64| {
        if hi > lo {
            left + (v - lo) / (hi - lo) * PLOT
        } else {
            left
        }
    };
    for (i, &c) in s.bins.iter().enumerate().take(used).skip(first) {
        let (a, b) = (bin(i), bin(i + 1));
        let h = if most > 0.0 {
            c as f64 / most * HIST_H
        } else {
            0.0
        };
        doc = doc.add(
            Rectangle::new()
                .set("class", "bin")
                .set("data-count", c)
                .set("x", r(xs(a)))
                .set("y", r(bottom - h))
                .set("width", r((xs(b) - xs(a) - 1.0).max(0.5)))
                .set("height", r(h))
                .set("fill", "#3a86c8")
                .add(Title::new(format!("{a:.3}–{b:.3} s: {c} parts"))),
        );
    }
    for (row, (what, v, dash)) in [
        ("min", s.flow.min, "4 3"),
        ("mean", s.flow.mean, ""),
        ("max", s.flow.max, "4 3"),
    ]
    .into_iter()
    .enumerate()
    {
        let x = xs(v);
        let mut l = Line::new()
            .set("class", "marker")
            .set("data-what", what)
            .set("x1", r(x))
            .set("x2", r(x))
            .set("y1", r(top))
            .set("y2", r(bottom))
            .set("stroke", "#d62828");
        if !dash.is_empty() {
            l = l.set("stroke-dasharray", dash);
        }
        doc = doc.add(l.add(Title::new(format!("{what} {v:.3} s")))).add(
            text(
                x,
                12.0 * (row + 1) as f64,
                "middle",
                format!("{what} {v:.3}"),
            )
            .set("fill", "#d62828"),
        );
    }
    doc = doc.add(y_axis(left, bottom, top, 0.0, most, "parts"));
    doc.add(x_axis(bottom, left, left + PLOT, lo, hi, "flow time (s)"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::line::PartTimes;
    use crate::report::timeline::Spread;

    fn part(part: u64, pickup: f64, processing: f64, transfer: f64, waiting: f64) -> PartFlow {
        PartFlow {
            part,
            times: PartTimes {
                feeder_pickup: pickup,
                completion: pickup + processing + transfer + waiting,
                processing,
                transfer,
                waiting,
            },
        }
    }

    fn num(n: &roxmltree::Node, a: &str) -> f64 {
        n.attribute(a)
            .and_then(|v| v.parse().ok())
            .unwrap_or(f64::NAN)
    }

    #[test]
    fn one_stacked_bar_per_part_whose_segments_add_up_to_its_flow_time() {
        let parts = [part(3, 0.0, 10.0, 6.0, 4.0), part(4, 5.0, 10.0, 6.0, 24.0)];
        let text = split_svg(&parts).to_string();
        let doc = roxmltree::Document::parse(&text).expect("the SVG is XML");
        let groups: Vec<_> = doc
            .descendants()
            .filter(|n| n.attribute("class") == Some("part"))
            .collect();
        assert_eq!(groups.len(), 2);
        // Part 4's flow of 40 s is the longest: its bar spans the whole plot;
        // part 3's 20 s half of it, processing (10 s) a quarter.
        for (g, flow) in groups.iter().zip([20.0, 40.0]) {
            let segs: Vec<_> = g
                .children()
                .filter(|n| n.attribute("class") == Some("segment"))
                .collect();
            assert_eq!(segs.len(), 3);
            let width: f64 = segs.iter().map(|s| num(s, "width")).sum();
            assert!((width - flow / 40.0 * PLOT).abs() < 0.05, "{width}");
            assert_eq!(segs[0].attribute("data-kind"), Some("processing"));
            assert!((num(&segs[0], "width") - PLOT / 4.0).abs() < 0.01);
            assert!((num(&segs[1], "x") - (LEFT + PLOT / 4.0)).abs() < 0.01);
        }
    }

    #[test]
    fn the_histogram_draws_the_used_bins_and_marks_min_mean_max() {
        let s = FlowStats {
            count: 6,
            flow: Spread {
                min: 10.0,
                mean: 15.0,
                max: 29.0,
            },
            bin_origin: 0.0,
            bin_width: 5.0,
            bins: vec![0, 0, 3, 2, 0, 1, 0, 0],
            ..FlowStats::default()
        };
        let text = histogram_svg(&s).to_string();
        let doc = roxmltree::Document::parse(&text).expect("the SVG is XML");
        let bins: Vec<_> = doc
            .descendants()
            .filter(|n| n.attribute("class") == Some("bin"))
            .collect();
        assert_eq!(bins.len(), 4);
        let tallest = bins
            .iter()
            .max_by(|a, b| num(a, "height").total_cmp(&num(b, "height")))
            .expect("bins");
        assert_eq!(tallest.attribute("data-count"), Some("3"));
        assert!((num(tallest, "height") - HIST_H).abs() < 0.01);
        let mean = doc
            .descendants()
            .find(|n| n.attribute("data-what") == Some("mean"))
            .expect("the mean's marker");
        // Bins 2..6 of 5 s: 10 to 30 s over the plot; the mean 15 s is a
        // quarter of the way.
        assert!((num(&mean, "x1") - (70.0 + PLOT / 4.0)).abs() < 0.01);
    }
}
