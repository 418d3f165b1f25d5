//! The report in a real browser: headless Chromium (Debian's `chromium`)
//! opens the page of the mill-lathe run, and that of one planned move, from a
//! `file://` URL, renders every figure, logs no console error, makes no
//! network request (Chromium's own log of them, `--log-net-log`, says so),
//! and its screenshot is not blank. The pages and the screenshots stay under
//! `target/browser/` for a person to look at.
//! Without `chromium` on the PATH the test says so and passes, unless
//! `TORPL_REQUIRE_CHROMIUM=1` (as `.ci/run` sets it) makes that a failure.

use std::path::{Path, PathBuf};
use std::process::Command;
use torpl::cli::Outcome;
use torpl::cli::run::{RunArgs, execute};
use torpl::line::Stop;

fn chromium() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    let found = std::env::split_paths(&path)
        .map(|d| d.join("chromium"))
        .find(|p| p.is_file());
    if found.is_none() && std::env::var_os("TORPL_REQUIRE_CHROMIUM").is_some_and(|v| v == "1") {
        panic!("TORPL_REQUIRE_CHROMIUM=1, and there is no `chromium` on the PATH");
    }
    found
}

/// The requests that the page made, from Chromium's network log: each job
/// whose initiator is an origin (a `file://` page's is `null`). Chromium's
/// own requests (updates, the spelling dictionary) have none.
fn page_requests(netlog: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(netlog).expect("chromium wrote its network log");
    let log: serde_json::Value = serde_json::from_str(&text).expect("the network log is JSON");
    let start_job = &log["constants"]["logEventTypes"]["URL_REQUEST_START_JOB"];
    assert!(
        start_job.is_number(),
        "the network log names its event types"
    );
    log["events"]
        .as_array()
        .expect("the network log has events")
        .iter()
        // A job's end is logged under its type too, without parameters.
        .filter(|e| &e["type"] == start_job && e["params"]["initiator"] != "not an origin")
        .filter_map(|e| e["params"]["url"].as_str().map(str::to_string))
        .collect()
}

/// Runs headless Chromium on `url` with `args`; its standard output and error.
fn headless(bin: &Path, profile: &Path, url: &str, args: &[&str]) -> (String, String) {
    let out = Command::new("timeout")
        .arg("120")
        .arg(bin)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .arg(url)
        .output()
        .expect("chromium starts");
    assert!(out.status.success(), "chromium failed: {:?}", out.status);
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Each `(figure, mark)`: the rendered DOM holds the figure, and the figure
/// at least one element of the mark's class.
fn assert_figures(dom: &str, figures: &[(&str, &str)]) {
    for (figure, mark) in figures {
        let at = dom
            .find(&format!("figure {figure}"))
            .unwrap_or_else(|| panic!("{figure} is not in the page"));
        let end = at + dom[at..].find("</svg>").expect("the figure is closed");
        assert!(dom[at..end].contains(mark), "{figure} has no {mark}");
    }
}

/// A screenshot of `url` at `size` (`W,H`) into `shot`: a PNG of more than
/// `min_bytes` (a blank page compresses to a few kB; the figures do not).
fn assert_screenshot(
    bin: &Path,
    profile: &Path,
    url: &str,
    shot: &Path,
    size: &str,
    min_bytes: usize,
) {
    std::fs::remove_file(shot).ok();
    let arg = format!("--screenshot={}", shot.display());
    let window = format!("--window-size={size}");
    headless(bin, profile, url, &[&arg, &window]);
    let png = std::fs::read(shot).expect("a screenshot");
    assert!(png.starts_with(b"\x89PNG"), "not a PNG");
    assert!(
        png.len() > min_bytes,
        "the screenshot is blank ({} bytes)",
        png.len()
    );
}

#[test]
fn chromium_renders_every_figure_of_the_run_report() {
    let Some(bin) = chromium() else {
        eprintln!("SKIPPED: no `chromium` on the PATH (apt-get install -y chromium)");
        return;
    };
    let dir = std::env::current_dir()
        .expect("a working directory")
        .join("target/browser");
    std::fs::create_dir_all(&dir).expect("a writable target/");
    let page = dir.join("mill-lathe.html");
    let r = execute(&RunArgs {
        file: "programs/mill-lathe/line_service.torpl".into(),
        cell: None,
        stop: Stop::Parts(20),
        criterion: None,
        trace: None,
        report: Some(page.clone()),
        window: None,
        no_parts: false,
        cache: None,
        replications: 1,
        seed: None,
        warmup_parts: None,
    });
    assert_eq!(r.outcome, Outcome::Ok);
    let url = format!("file://{}", page.display());
    let profile = dir.join(format!("profile-{}", std::process::id()));
    let netlog = profile.with_extension("netlog.json");
    let netlog_arg = format!("--log-net-log={}", netlog.display());
    let (dom, log) = headless(&bin, &profile, &url, &["--dump-dom", &netlog_arg]);
    let requests = page_requests(&netlog);
    assert!(
        requests.is_empty(),
        "the page asked the network for {requests:?}"
    );
    // Chromium logs each console message as `INFO:CONSOLE:<line>] "..."`.
    assert!(!log.contains(":CONSOLE"), "console messages:\n{log}");
    // The rendered DOM holds every figure, each with its marks.
    assert_figures(
        &dom,
        &[
            ("figure-gantt", "class=\"bar\""),
            ("figure-flow-split", "class=\"segment\""),
            ("figure-flow-histogram", "class=\"bin\""),
            ("figure-utilisation", "class=\"utilisation\""),
            ("figure-topview", "class=\"path\""),
        ],
    );
    assert_screenshot(
        &bin,
        &profile,
        &url,
        &dir.join("mill-lathe.png"),
        "1200,2200",
        30_000,
    );
    std::fs::remove_dir_all(&profile).ok();
}

#[test]
fn chromium_renders_every_figure_of_the_plan_report() {
    let Some(bin) = chromium() else {
        eprintln!("SKIPPED: no `chromium` on the PATH (apt-get install -y chromium)");
        return;
    };
    let dir = std::env::current_dir()
        .expect("a working directory")
        .join("target/browser");
    std::fs::create_dir_all(&dir).expect("a writable target/");
    let page = dir.join("plan-I-A.html");
    let r = torpl::cli::plan::execute(&torpl::cli::plan::PlanArgs {
        cell: Path::new("programs/mill-lathe/mill-lathe.cell.toml"),
        from: "I",
        to: "A",
        holding: true,
        from_config: None,
        to_config: None,
        criterion: None,
        cache: None,
        timings: false,
        report: Some(&page),
    });
    assert_eq!(r.outcome, Outcome::Ok);
    let url = format!("file://{}", page.display());
    let profile = dir.join(format!("profile-plan-{}", std::process::id()));
    let netlog = profile.with_extension("netlog.json");
    let netlog_arg = format!("--log-net-log={}", netlog.display());
    let (dom, log) = headless(&bin, &profile, &url, &["--dump-dom", &netlog_arg]);
    let requests = page_requests(&netlog);
    assert!(
        requests.is_empty(),
        "the page asked the network for {requests:?}"
    );
    assert!(!log.contains(":CONSOLE"), "console messages:\n{log}");
    assert_figures(
        &dom,
        &[
            ("figure-topview", "class=\"path\""),
            ("figure-phase", "class=\"curve\""),
            ("figure-joints", "class=\"curve\""),
            ("figure-torque", "class=\"limit\""),
        ],
    );
    assert_screenshot(
        &bin,
        &profile,
        &url,
        &dir.join("plan-I-A.png"),
        "1200,1600",
        20_000,
    );
    std::fs::remove_dir_all(&profile).ok();
}

/// The network check itself: a page that links an image elsewhere is caught.
#[test]
fn chromium_logs_the_request_of_a_page_that_links_elsewhere() {
    let Some(bin) = chromium() else {
        eprintln!("SKIPPED: no `chromium` on the PATH (apt-get install -y chromium)");
        return;
    };
    let dir = std::env::current_dir()
        .expect("a working directory")
        .join("target/browser");
    std::fs::create_dir_all(&dir).expect("a writable target/");
    let page = dir.join("links-elsewhere.html");
    let html =
        "<!DOCTYPE html><html><body><img src=\"https://example.invalid/x.png\"></body></html>";
    std::fs::write(&page, html).expect("a writable target/");
    let profile = dir.join(format!("profile-elsewhere-{}", std::process::id()));
    let netlog = profile.with_extension("netlog.json");
    let netlog_arg = format!("--log-net-log={}", netlog.display());
    let url = format!("file://{}", page.display());
    headless(&bin, &profile, &url, &["--dump-dom", &netlog_arg]);
    assert_eq!(page_requests(&netlog), ["https://example.invalid/x.png"]);
    std::fs::remove_dir_all(&profile).ok();
}
