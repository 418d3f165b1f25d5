//! `torpl run --report F.html`: one self-contained HTML page of the run's
//! figures (the paper's Fig. 8-10), and `torpl plan --report F.html`, the
//! page of one move ([`plan_page`]) with inline SVG and an inline style
//! sheet, no script, font or any other file: it works offline from a
//! `file://` URL. Each figure is its own module and takes plain data, so
//! that it can be tested without a run:
//!
//! - [`gantt`]: the Gantt chart of the window (Fig. 10a);
//! - [`flow`]: each part's flow time split, and the distribution (Fig. 10b);
//! - [`utilisation`]: the devices' and the robot's shares of the run;
//! - [`topview`]: the workcell from above with the planned paths (Fig. 8);
//! - [`motion`]: each planned move's phase plane, q(t) and torques (Fig. 9);
//! - [`replications`]: each replication's cycle time against the mean and
//!   its interval (`torpl run --replications R --report F.html`,
//!   [`replications_page`]);
//! - [`pareto`] and [`effects`]: an experiment's variants against cycle time
//!   and energy, and its factors' effects (`torpl explore --report`,
//!   [`explore_page`]).
//!
//! [`svg`] holds what they share. The data the page draws is in it too, as
//! an inert JSON block (`<script type="application/json" id="report-data">`,
//! which a browser never runs).

pub mod effects;
pub mod flow;
pub mod gantt;
pub mod motion;
pub mod pareto;
pub mod replications;
pub mod svg;
pub mod topview;
pub mod utilisation;

use super::replications::{Replicated, Stat};
use super::timeline::Timeline;
use super::{RunEnd, RunReport, human_duration};
use std::fmt::Write;

/// `text` with `&`, `<`, `>` and `"` escaped, for HTML text and attributes.
pub fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

const STYLE: &str = "body{font-family:sans-serif;margin:2em auto;max-width:1100px;color:#222;padding:0 1em}\
h1{font-size:1.5em}h2{font-size:1.2em;margin-top:2em;border-bottom:1px solid #ccc}\
dl.summary{display:grid;grid-template-columns:max-content auto;gap:.3em 1.5em}\
dl.summary dt{font-weight:bold}figure{margin:1em 0}svg.figure{max-width:100%;height:auto}\
h3{font-size:1em}figcaption{color:#555;font-size:.9em;margin-top:.4em}\
table{border-collapse:collapse}td,th{padding:.2em .8em;text-align:right;border-bottom:1px solid #eee}\
th:first-child,td:first-child{text-align:left}";

/// The page's start, up to and with its heading: `torpl run: TITLE`.
fn head(command: &str, title: &str) -> String {
    let t = format!("{command}: {}", escape(title));
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta name=\"viewport\" content=\"width=device-width\">\
         <title>{t}</title><style>{STYLE}</style></head><body>\n<h1>{t}</h1>\n"
    )
}

/// The summary section of (name, value) rows.
fn summary_list(stats: &[(String, String)]) -> String {
    let mut o = String::from("<section id=\"summary\"><h2>Summary</h2><dl class=\"summary\">");
    for (k, v) in stats {
        // Writing to a String cannot fail.
        let _ = write!(o, "<dt>{}</dt><dd>{}</dd>", escape(k), escape(v));
    }
    o.push_str("</dl></section>\n");
    o
}

/// A duration in seconds, with days, hours and minutes beside it when long.
fn seconds(s: f64) -> String {
    match human_duration(s) {
        Some(h) => format!("{s:.3} s ({h})"),
        None => format!("{s:.3} s"),
    }
}

/// The page of a run: its report and the timeline the run recorded.
/// A move's section: its label, and its figures, or none for a move timed
/// by the cell's override table.
pub type MoveSection = (String, Option<motion::MoveFigures>);

/// The page of a run: its report, the timeline the run recorded, the top
/// view and the moves' sections.
pub fn run_page(
    report: &RunReport,
    timeline: &Timeline,
    top: Option<&topview::TopView>,
    moves: &[MoveSection],
) -> String {
    let mut o = String::new();
    let title = format!("{} on {}", report.program, report.cell);
    // Writing to a String cannot fail.
    o.push_str(&head("torpl run", &title));
    o.push_str(&summary(report));
    let g = &timeline.gantt;
    let _ = writeln!(
        o,
        "<section id=\"gantt\"><h2>Who waits for whom (Gantt chart, Fig. 10a)</h2>\n<figure>{}\
         <figcaption>From {:.3} s to {:.3} s. One lane per device and one for the robot; \
         the stripe under a bar and the number in it name the part (numbered in the order \
         of their pickup at the feeder); hover over a bar for its times.{}</figcaption></figure></section>",
        gantt::svg(g),
        g.start,
        g.end,
        if g.truncated {
            " The window holds more bars than the page keeps: it is cut short."
        } else {
            ""
        }
    );
    let f = &timeline.flow;
    let _ = writeln!(
        o,
        "<section id=\"flow\"><h2>Where a part's time goes (flow time, Fig. 10b)</h2>\n\
         <figure>{}<figcaption>The parts of the Gantt chart's window that were delivered: \
         processing (WORKING on a machine), transfer (picked, carried, placed) and waiting \
         (on a device, neither worked on nor handled).</figcaption></figure>\n{}\n<figure>{}\
         <figcaption>The flow time of all {} delivered parts.</figcaption></figure></section>",
        flow::split_svg(&timeline.parts),
        spread_table(timeline),
        flow::histogram_svg(f),
        f.count
    );
    let _ = writeln!(
        o,
        "<section id=\"utilisation\"><h2>Utilisation</h2>\n<figure>{}<figcaption>Each \
         device's share of the run FREE, READY and WORKING (the feeder is READY all the \
         run: it always holds a part to pick up); the robot's time moving, picking, \
         placing and idle.</figcaption></figure></section>",
        utilisation::svg(&report.devices, &report.robot, report.sim_time)
    );
    if let Some(v) = top {
        let _ = writeln!(
            o,
            "<section id=\"topview\"><h2>The workcell from above (Fig. 8)</h2>\n<figure>{}\
             <figcaption>The devices' bodies (blue) and the obstacles (red) seen from above, \
             the positions, the robot's reach about its base (dashed circle), and the \
             effector's path of each planned move, one colour each (solid: holding a part, \
             dashed: empty). Moves timed by the cell's override table have no planned path.\
             </figcaption></figure></section>",
            topview::svg(v)
        );
    }
    if !moves.is_empty() {
        o.push_str(
            "<section id=\"moves\"><h2>The moves (Fig. 9)</h2>\n<p>For each kind of move the \
             run made: the chosen profile in the phase plane s–ṡ (s the parameter along the \
             path's spline) under the maximum-velocity curve ṡ_max(s), above which some \
             joint's torque or velocity limit cannot be kept (drawn up to twice the \
             profile's top speed), the joint angles q(t), and each joint's torque against its \
             ±limit (dashed).</p>\n",
        );
        for (label, figures) in moves {
            let _ = writeln!(o, "<section class=\"move\"><h3>{}</h3>", escape(label));
            match figures {
                Some(m) => {
                    o.push_str("<figure>");
                    for svg in motion::svgs(m) {
                        o.push_str(&svg.to_string());
                    }
                    o.push_str("</figure>");
                }
                None => o.push_str(
                    "<p class=\"override\">Its time comes from the cell's override table: \
                     no path or trajectory was planned.</p>",
                ),
            }
            o.push_str("</section>\n");
        }
        o.push_str("</section>\n");
    }
    // Without the per-part list: the page stays small however long the run.
    let brief = RunReport {
        parts: None,
        ..report.clone()
    };
    let data = serde_json::json!({ "report": brief, "timeline": timeline });
    // Plain data always serialises; "</" is escaped so that no text ends the block.
    let data = serde_json::to_string(&data)
        .unwrap_or_default()
        .replace("</", "<\\/");
    let _ = writeln!(
        o,
        "<script type=\"application/json\" id=\"report-data\">{data}</script>\n</body></html>"
    );
    o
}

/// The page of `torpl run --replications R --report F.html`: the
/// statistics over the replications (each as mean, 95 % interval and sd,
/// over the steady state) and the figure of each replication's cycle time
/// (`cycles`, in replication order).
pub fn replications_page(rep: &Replicated, cycles: &[Option<f64>]) -> String {
    let mut o = String::new();
    let title = format!("{} on {}", rep.program, rep.cell);
    // Writing to a String cannot fail.
    o.push_str(&head("torpl run", &title));
    let window = match rep.warmup_parts {
        Some(w) => format!("after delivery {w} of each replication"),
        None => "over the second half of each replication".to_string(),
    };
    let _ = writeln!(
        o,
        "<section id=\"summary\"><h2>Summary</h2><p>{} replications, seed {}; every \
         statistic over the steady state, {}: its mean over the replications, the 95 % \
         confidence interval of the mean (Student's t) and the replications' standard \
         deviation.</p>",
        rep.replications,
        rep.seed,
        escape(&window)
    );
    if rep.too_short() {
        let _ = writeln!(
            o,
            "<p class=\"warning\">A replication delivered only {} parts after the warm-up \
             (fewer than {}): the intervals mean little.</p>",
            rep.min_steady_deliveries,
            super::replications::MIN_STEADY_DELIVERIES
        );
    }
    o.push_str(
        "<table class=\"statistics\"><tr><th>statistic</th><th>mean</th>\
         <th>95% confidence interval</th><th>sd</th></tr>\n",
    );
    let mut row = |name: &str, st: &Option<Stat>| {
        let _ = match st {
            Some(st) => writeln!(
                o,
                "<tr><td>{}</td><td>{:.3}</td><td>[{:.3}, {:.3}]</td><td>{:.3}</td></tr>",
                escape(name),
                st.mean,
                st.ci95[0],
                st.ci95[1],
                st.sd
            ),
            None => writeln!(
                o,
                "<tr><td>{}</td><td>-</td><td></td><td></td></tr>",
                escape(name)
            ),
        };
    };
    row("cycle_time (s)", &rep.cycle_time);
    row("throughput (/h)", &rep.throughput_per_hour);
    row("flow_time (s)", &rep.flow_time);
    row("robot busy (share)", &rep.robot_busy);
    for d in &rep.devices {
        row(&format!("{} working (share)", d.name), &d.working);
        if d.availability.is_some() {
            row(&format!("{} availability", d.name), &d.availability);
            row(&format!("{} failures", d.name), &d.failures);
        }
    }
    o.push_str("</table></section>\n");
    if let Some(stat) = &rep.cycle_time {
        let _ = writeln!(
            o,
            "<section id=\"cycles\"><h2>The cycle time of each replication</h2>\n\
             <figure>{}<figcaption>Each dot is one replication's mean delivery interval over \
             its steady state, in replication order; the line is their mean, the band the \
             mean's 95 % confidence interval. Hover over a dot for its value.</figcaption>\
             </figure></section>",
            replications::svg(cycles, stat)
        );
    }
    let data = serde_json::json!({ "replicated": rep, "cycle_times": cycles });
    // Plain data always serialises; "</" is escaped so that no text ends the block.
    let data = serde_json::to_string(&data)
        .unwrap_or_default()
        .replace("</", "<\\/");
    let _ = writeln!(
        o,
        "<script type=\"application/json\" id=\"report-data\">{data}</script>\n</body></html>"
    );
    o
}

/// The page of one planned move (`torpl plan --report`): the search's and
/// the trajectory's figures as (name, value) rows, the workcell from above
/// with the move's path, and the move's figures (Fig. 8 and 9).
pub fn plan_page(
    title: &str,
    stats: &[(String, String)],
    top: Option<&topview::TopView>,
    section: &MoveSection,
) -> String {
    let mut o = String::new();
    // Writing to a String cannot fail.
    o.push_str(&head("torpl plan", title));
    o.push_str(&summary_list(stats));
    if let Some(v) = top {
        let _ = writeln!(
            o,
            "<section id=\"topview\"><h2>The workcell from above (Fig. 8)</h2>\n<figure>{}\
             <figcaption>The devices' bodies (blue) and the obstacles (red) seen from above, \
             the positions, the robot's reach about its base (dashed circle), and the \
             effector's path of the move (solid: holding a part, dashed: empty).\
             </figcaption></figure></section>",
            topview::svg(v)
        );
    }
    let (label, figures) = section;
    let _ = write!(
        o,
        "<section id=\"moves\"><h2>The move (Fig. 9)</h2>\n<p>The chosen profile in the \
         phase plane s–ṡ (s the parameter along the path's spline) under the maximum-velocity \
         curve ṡ_max(s), above which some joint's torque or velocity limit cannot be kept \
         (drawn up to twice the profile's top speed), the joint angles q(t), and each \
         joint's torque against its ±limit (dashed).</p>\n<section class=\"move\"><h3>{}</h3>",
        escape(label)
    );
    match figures {
        Some(m) => {
            o.push_str("<figure>");
            for svg in motion::svgs(m) {
                o.push_str(&svg.to_string());
            }
            o.push_str("</figure>");
        }
        None => o.push_str(
            "<p class=\"override\">The arm cannot follow the path within its limits: \
             no trajectory (see the diagnostics).</p>",
        ),
    }
    o.push_str("</section></section>\n</body></html>\n");
    o
}

fn summary(r: &RunReport) -> String {
    let mut o = String::from("<section id=\"summary\"><h2>Summary</h2><dl class=\"summary\">");
    let mut item = |k: &str, v: String| {
        let _ = write!(o, "<dt>{}</dt><dd>{}</dd>", escape(k), escape(&v));
    };
    item(
        "cycle time",
        r.cycle_time
            .map_or(format!("too few deliveries in {}", r.window_words()), |c| {
                let over = match r.warmup_parts {
                    Some(_) => r.window_words(),
                    None => "the run's second half".to_string(),
                };
                format!("{c:.3} s per detail (the mean interval between deliveries over {over})")
            }),
    );
    if let Some(t) = r.throughput_per_hour {
        item("throughput", format!("{t:.3} details per hour"));
    }
    if let Some(f) = r.flow_time {
        item(
            "flow time",
            format!(
                "{:.3} s per detail = processing {:.3} + transfer {:.3} + waiting {:.3}",
                f.mean, f.processing, f.transfer, f.waiting
            ),
        );
    }
    let ended = match r.end {
        RunEnd::Details => "the details asked for were delivered",
        RunEnd::Horizon => "the horizon was reached",
        RunEnd::Halted => "the program ended",
        RunEnd::Error => "an error stopped it (see the diagnostics)",
    };
    item(
        "run",
        format!(
            "{} details in {}: {ended}; {} events",
            r.details_completed,
            seconds(r.sim_time),
            r.events
        ),
    );
    if let Some(b) = &r.bottleneck {
        item("bottleneck", b.sentence());
    }
    let busy = r.robot.total() - r.robot.idle;
    if r.sim_time > 0.0 {
        item(
            "robot",
            format!("busy {:.1} % of the run", 100.0 * busy / r.sim_time),
        );
    }
    o.push_str("</dl></section>\n");
    o
}

fn spread_table(t: &Timeline) -> String {
    let f = &t.flow;
    let mut o = String::from(
        "<table class=\"flow-spread\"><tr><th>over all parts</th><th>min s</th><th>mean s</th><th>max s</th></tr>",
    );
    for (name, s) in [
        ("flow time", f.flow),
        ("processing", f.processing),
        ("transfer", f.transfer),
        ("waiting", f.waiting),
    ] {
        let _ = write!(
            o,
            "<tr><td>{name}</td><td>{:.3}</td><td>{:.3}</td><td>{:.3}</td></tr>",
            s.min, s.mean, s.max
        );
    }
    o.push_str("</table>");
    o
}

/// The page of an experiment (`torpl explore --report`): its summary as
/// (name, value) rows, the table's first rows (a header row, then one per
/// variant), the variants in the plane of cycle time and energy, and the
/// factors' effects over their ranges.
pub fn explore_page(
    title: &str,
    stats: &[(String, String)],
    table: &[Vec<String>],
    points: &[pareto::Point],
    effects: &[(String, f64)],
) -> String {
    let mut o = String::new();
    // Writing to a String cannot fail.
    o.push_str(&head("torpl explore", title));
    o.push_str(&summary_list(stats));
    let _ = writeln!(
        o,
        "<section id=\"pareto\"><h2>Cycle time against energy per part</h2>\n<figure>{}\
         <figcaption>Every feasible variant (hover for its number and figures); the Pareto \
         front in red, joined in order of cycle time: no variant is at most as long and as \
         costly as one of them and better in one. The best variant by the objective is \
         ringed.</figcaption></figure></section>",
        pareto::svg(points)
    );
    if !effects.is_empty() {
        let _ = writeln!(
            o,
            "<section id=\"effects\"><h2>The factors' effects</h2>\n<figure>{}\
             <figcaption>Each numeric factor's change of the cycle time at the base point, \
             times its range: red lengthens the cycle as the factor grows, green shortens \
             it.</figcaption></figure></section>",
            effects::svg(effects)
        );
    }
    o.push_str("<section id=\"table\"><h2>The variants, ranked</h2><table>");
    for (i, row) in table.iter().enumerate() {
        let cell = if i == 0 { "th" } else { "td" };
        o.push_str("<tr>");
        for c in row {
            let _ = write!(o, "<{cell}>{}</{cell}>", escape(c));
        }
        o.push_str("</tr>");
    }
    o.push_str("</table></section>\n</body></html>\n");
    o
}
