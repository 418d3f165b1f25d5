//! `torpl run --report F.html`: the page of the mill-lathe run holds every
//! figure, drawn from the run's own numbers, and nothing that reaches out of
//! the file.

use torpl::cli::Outcome;
use torpl::cli::run::{RunArgs, execute};
use torpl::line::Stop;

/// Runs the mill-lathe line and returns the page and the run's report.
fn page(stop: Stop, window: Option<(f64, f64)>, name: &str) -> (String, torpl::report::RunReport) {
    let dir = std::env::temp_dir().join(format!("torpl-report-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a writable temporary directory");
    let path = dir.join("report.html");
    let r = execute(&RunArgs {
        file: "programs/mill-lathe/line_service.torpl".into(),
        cell: None,
        stop,
        criterion: None,
        trace: None,
        report: Some(path.clone()),
        window,
        no_parts: false,
        cache: None,
        replications: 1,
        seed: None,
        warmup_parts: None,
    });
    assert_eq!(r.outcome, Outcome::Ok);
    let html = std::fs::read_to_string(&path).expect("the page was written");
    std::fs::remove_dir_all(&dir).ok();
    (html, r.report.expect("a report"))
}

/// Every `<svg>...</svg>` of the page, as its text.
fn figures(html: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut rest = html;
    while let Some(i) = rest.find("<svg") {
        let j = rest[i..].find("</svg>").expect("every svg is closed") + i + "</svg>".len();
        out.push(&rest[i..j]);
        rest = &rest[j..];
    }
    out
}

fn class_of<'a>(doc: &'a roxmltree::Document, c: &str) -> Vec<roxmltree::Node<'a, 'a>> {
    doc.descendants()
        .filter(|n| n.attribute("class") == Some(c))
        .collect()
}

fn num(n: &roxmltree::Node, a: &str) -> f64 {
    n.attribute(a)
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN)
}

#[test]
fn the_page_draws_the_runs_figures_from_its_numbers() {
    let (html, report) = page(Stop::Parts(20), None, "steady");
    let svgs = figures(&html);
    let docs: Vec<roxmltree::Document> = svgs
        .iter()
        .map(|s| roxmltree::Document::parse(s).expect("each figure is XML"))
        .collect();
    let kinds: Vec<&str> = docs
        .iter()
        .filter_map(|d| d.root_element().attribute("class"))
        .collect();
    assert_eq!(
        kinds[..5],
        [
            "figure figure-gantt",
            "figure figure-flow-split",
            "figure figure-flow-histogram",
            "figure figure-utilisation",
            "figure figure-topview"
        ]
    );
    // Fig. 9: per kind of move a phase plane, a q(t) chart and one torque
    // chart per joint.
    let phase = kinds.iter().filter(|k| k.ends_with("figure-phase")).count();
    let torque = kinds
        .iter()
        .filter(|k| k.ends_with("figure-torque"))
        .count();
    assert_eq!(phase, report.moves.len());
    assert_eq!(torque, 3 * report.moves.len());
    // Each phase plane draws the profile and the maximum-velocity curve,
    // and the profile stays under the curve (equal s: both on the grid).
    for d in docs.iter().filter(|d| {
        d.root_element()
            .attribute("class")
            .is_some_and(|c| c.ends_with("figure-phase"))
    }) {
        let curves = class_of(d, "curve");
        assert_eq!(
            curves.len(),
            2,
            "the profile and the maximum-velocity curve"
        );
        let pts = |n: &roxmltree::Node| -> Vec<(f64, f64)> {
            n.attribute("points")
                .unwrap_or("")
                .split(' ')
                .filter_map(|p| p.split_once(','))
                .map(|(x, y)| (x.parse().unwrap_or(f64::NAN), y.parse().unwrap_or(f64::NAN)))
                .collect()
        };
        let (profile, mvc) = (pts(&curves[0]), pts(&curves[1]));
        for (x, y) in &profile {
            if let Some((_, top)) = mvc.iter().find(|(mx, _)| (mx - x).abs() < 0.05) {
                // SVG y grows downwards: under the curve is a larger y.
                assert!(y + 0.5 >= *top, "the profile at x = {x} is above the curve");
            }
        }
    }
    // Top view: one path per planned kind of move, one outline per body.
    assert_eq!(class_of(&docs[4], "path").len(), report.moves.len());
    assert_eq!(class_of(&docs[4], "position").len(), 5);
    // Gantt: one lane per device (I, A, B, O) and the robot.
    let gantt = &docs[0];
    let names: Vec<&str> = class_of(gantt, "lane-name")
        .iter()
        .filter_map(|n| n.text().map(str::trim))
        .collect();
    assert_eq!(names, ["I", "A", "B", "O", "robot"]);
    // A's unclipped WORKING bars last its tooling time, 620 s: the widest
    // of its bars, in px, is 620 s on the window's scale.
    let lanes = class_of(gantt, "lane");
    let a_working: Vec<_> = lanes[1]
        .children()
        .filter(|n| n.attribute("data-activity") == Some("working"))
        .collect();
    assert!(!a_working.is_empty());
    let titles: Vec<String> = a_working
        .iter()
        .filter_map(|n| n.children().find(|c| c.has_tag_name("title")))
        .filter_map(|t| t.text().map(str::to_string))
        .collect();
    assert!(
        titles.iter().any(|t| t.contains("(620.000 s)")),
        "{titles:?}"
    );
    // The page's data block is the run's report.
    let start =
        html.find("id=\"report-data\">").expect("the data block") + "id=\"report-data\">".len();
    let end = start + html[start..].find("</script>").expect("closed");
    let data: serde_json::Value = serde_json::from_str(&html[start..end]).expect("JSON");
    assert_eq!(data["report"]["details_completed"], 20);
    let t0 = data["timeline"]["gantt"]["start"].as_f64().expect("start");
    let t1 = data["timeline"]["gantt"]["end"].as_f64().expect("end");
    // Two cycles of the second half: about twice the cycle time.
    let cycle = report.cycle_time.expect("a cycle time");
    assert!(
        (t1 - t0 - 2.0 * cycle).abs() < 0.2 * cycle,
        "{t0}..{t1}, cycle {cycle}"
    );
    // Flow split: the parts' segments add up to their flow times, and
    // processing is A's and B's tooling, 620 + 450 s.
    for part in data["timeline"]["parts"].as_array().expect("parts") {
        let f = |k: &str| part[k].as_f64().expect("a number");
        let flow = f("completion") - f("feeder_pickup");
        let sum = f("processing") + f("transfer") + f("waiting");
        assert!((flow - sum).abs() < 1e-6, "{part}");
        assert!((f("processing") - 1070.0).abs() < 1e-6, "{part}");
    }
    let split = class_of(&docs[1], "part");
    assert_eq!(
        split.len(),
        data["timeline"]["parts"].as_array().map_or(0, Vec::len)
    );
    assert!(!split.is_empty());
    let counted: u64 = class_of(&docs[2], "bin")
        .iter()
        .filter_map(|b| b.attribute("data-count")?.parse::<u64>().ok())
        .sum();
    assert_eq!(counted, 20, "every delivered part is in the histogram");
    // Utilisation: A's WORKING share as the report gives it.
    let rows = class_of(&docs[3], "utilisation");
    assert_eq!(rows.len(), 5);
    let a = rows[1]
        .children()
        .find(|n| n.attribute("data-activity") == Some("working"))
        .expect("A's working share");
    let share = report.devices[1].working;
    assert!((num(&a, "width") - share * 700.0).abs() < 0.01);
    // Self-contained: no script to run, nothing loaded from elsewhere.
    for bad in [
        "<script src",
        "<link",
        "<img",
        "<iframe",
        "url(",
        "@import",
        "src=",
    ] {
        assert!(!html.contains(bad), "the page holds `{bad}`");
    }
    assert_eq!(html.matches("<script").count(), 1);
    assert!(html.contains("<script type=\"application/json\" id=\"report-data\">"));
}

#[test]
fn a_window_over_a_long_run_keeps_the_page_small() {
    let (html, _) = page(Stop::Parts(1000), Some((0.0, 1e9)), "long");
    assert!(html.len() < 2_000_000, "{} bytes", html.len());
    assert!(html.contains("cut short"));
}

/// The book's "Running a program" shows the figures of the mill-lathe run
/// of 20 details as this test writes them (`TORPL_BLESS=1` rewrites them).
#[test]
fn the_books_figures_are_the_runs() {
    let (html, _) = page(Stop::Parts(20), None, "book");
    let svgs = figures(&html);
    // The page's figures, then the first move's phase plane, joints and
    // first torque.
    let names = [
        "gantt",
        "flow-split",
        "flow-histogram",
        "utilisation",
        "topview",
        "move-phase",
        "move-joints",
        "move-torque",
    ];
    assert!(svgs.len() > names.len(), "{} figures", svgs.len());
    let dir = std::path::Path::new("book/src/figures");
    let bless = std::env::var_os("TORPL_BLESS").is_some_and(|v| v == "1");
    for (name, svg) in names.iter().zip(svgs) {
        let path = dir.join(format!("run-{name}.svg"));
        // An SVG file of its own needs the namespace the svg crate writes.
        let text = format!("{svg}\n");
        if bless {
            std::fs::create_dir_all(dir).expect("a writable book/src");
            std::fs::write(&path, &text).expect("a writable book/src/figures");
        } else {
            let have = std::fs::read_to_string(&path).unwrap_or_default();
            assert!(
                have == text,
                "{} differs from the run's figure (bless with TORPL_BLESS=1)",
                path.display()
            );
        }
    }
}

/// `torpl plan --report`: the page of one move holds the search's figures,
/// the top view with the move's one path, and the move's phase plane (with
/// the maximum-velocity curve), q(t) and one torque chart per joint.
#[test]
fn the_plan_page_holds_the_moves_figures_and_the_search() {
    let dir = std::env::temp_dir().join(format!("torpl-plan-page-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a writable temporary directory");
    let path = dir.join("plan.html");
    let r = torpl::cli::plan::execute(&torpl::cli::plan::PlanArgs {
        cell: std::path::Path::new("programs/mill-lathe/mill-lathe.cell.toml"),
        from: "I",
        to: "A",
        holding: true,
        from_config: None,
        to_config: None,
        criterion: None,
        cache: None,
        timings: false,
        report: Some(&path),
    });
    assert_eq!(r.outcome, Outcome::Ok);
    let html = std::fs::read_to_string(&path).expect("the page was written");
    std::fs::remove_dir_all(&dir).ok();
    let (json, _) = r.output.expect("a planned move");
    let nodes = json["path"]["nodes_expanded"].as_u64().expect("a count");
    assert!(
        html.contains(&format!("{nodes} nodes expanded")),
        "the search's statistics"
    );
    let svgs = figures(&html);
    let docs: Vec<roxmltree::Document> = svgs
        .iter()
        .map(|s| roxmltree::Document::parse(s).expect("each figure is XML"))
        .collect();
    let kinds: Vec<&str> = docs
        .iter()
        .filter_map(|d| d.root_element().attribute("class"))
        .collect();
    assert_eq!(
        kinds,
        [
            "figure figure-topview",
            "figure figure-phase",
            "figure figure-joints",
            "figure figure-torque",
            "figure figure-torque",
            "figure figure-torque"
        ]
    );
    assert_eq!(class_of(&docs[0], "path").len(), 1);
    assert_eq!(class_of(&docs[1], "curve").len(), 2);
    for bad in ["<script src", "<link", "<img", "@import", "url("] {
        assert!(!html.contains(bad), "the page reaches out: {bad}");
    }
}
