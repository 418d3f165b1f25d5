//! Variable times and replications (issue 15): a one-machine, machine-bound
//! line whose tooling time is normal, run as `torpl run --replications`:
//! its confidence interval covers the closed form, the bytes are the same
//! whatever the thread count, the same seed gives the same bytes and another
//! seed other figures.

use torpl::cli::Outcome;
use torpl::cli::run::{RunArgs, execute, json};
use torpl::line::Stop;

const PROGRAM: &str = "tests/variability/one_machine.torpl";

fn args(replications: u64, seed: Option<u64>, details: u64) -> RunArgs {
    RunArgs {
        stop: Stop::Parts(details),
        replications,
        seed,
        ..RunArgs::new(PROGRAM)
    }
}

/// The JSON report of the run, on a rayon pool of `threads` threads.
fn run_json(a: &RunArgs, threads: usize) -> String {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool");
    let r = pool.install(|| execute(a));
    assert_eq!(r.outcome, Outcome::Ok, "{:?}", r.diagnostics);
    json(&r)
}

/// The robot's fixed work per cycle on this line: from the output back to
/// the feeder (1 s), pickup (1 s), to the machine (1 s), place (1 s), and,
/// once the machine is done, pickup (1 s), to the output (1 s), place (1 s).
const ROBOT_WORK: f64 = 7.0;

#[test]
fn the_interval_of_50_replications_covers_mean_tooling_plus_the_robots_work() {
    let out: serde_json::Value =
        serde_json::from_str(&run_json(&args(50, None, 200), 2)).expect("JSON");
    assert_eq!(out["replications"], 50);
    assert_eq!(out["seed"], 1992);
    let ct = &out["cycle_time"];
    let (lo, hi) = (
        ct["ci95"][0].as_f64().expect("lo"),
        ct["ci95"][1].as_f64().expect("hi"),
    );
    // Normal(60, 4) truncated at 0 has mean 60 (the cut lies 15 sd away).
    let want = 60.0 + ROBOT_WORK;
    assert!(lo <= want && want <= hi, "[{lo}, {hi}] misses {want}");
    // Each replication averages 100 intervals of sd 4: the mean's interval
    // over 50 of them is about ±2.01 · 0.4 / √50 = ±0.11 s wide.
    assert!(hi - lo < 0.5 && hi - lo > 0.05, "[{lo}, {hi}]");
    let sd = ct["sd"].as_f64().expect("sd");
    assert!((0.2..0.8).contains(&sd), "sd {sd}");
}

#[test]
fn the_bytes_do_not_depend_on_the_thread_count() {
    let a = args(8, Some(5), 60);
    let one = run_json(&a, 1);
    assert_eq!(one, run_json(&a, 2));
    assert_eq!(one, run_json(&a, 3));
}

#[test]
fn the_same_seed_gives_the_same_bytes_another_seed_other_figures() {
    let a = run_json(&args(4, Some(11), 60), 2);
    assert_eq!(a, run_json(&args(4, Some(11), 60), 2));
    let b = run_json(&args(4, Some(12), 60), 2);
    assert_ne!(a, b);
    // One run of a variable cell: its seed is printed and sets the figures.
    let one = run_json(&args(1, Some(11), 60), 1);
    let again = run_json(&args(1, Some(11), 60), 1);
    let other = run_json(&args(1, Some(12), 60), 1);
    assert_eq!(one, again);
    assert_ne!(one, other);
    let v: serde_json::Value = serde_json::from_str(&one).expect("JSON");
    assert_eq!(v["seed"], 11);
    let c = v["cycle_time"].as_f64().expect("a cycle time");
    assert!((c - 67.0).abs() < 2.0, "{c}");
}

#[test]
fn a_short_run_warns_that_its_interval_means_little() {
    let r = execute(&args(3, None, 20));
    let rep = r.replicated.expect("replications");
    assert_eq!(rep.min_steady_deliveries, 10);
    assert!(rep.human().contains("fewer than 30"), "{}", rep.human());
    let long = execute(&args(2, None, 200))
        .replicated
        .expect("replications");
    assert!(!long.human().contains("warning"), "{}", long.human());
}

const VARIABLE_CELL: &str = "programs/mill-lathe/mill-lathe-variable.cell.toml";

/// Differential: every mill-lathe program that `torpl check` proves safe on
/// the variable cell runs 200 replications (200 streams of draws) without a
/// runtime error, as the proof for every timing promises.
#[test]
fn every_proved_program_runs_clean_under_200_streams_of_the_variable_cell() {
    let mut programs: Vec<_> = std::fs::read_dir("programs/mill-lathe")
        .expect("the example programs")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "torpl"))
        .collect();
    programs.sort();
    let mut proved = 0;
    for program in &programs {
        let (_, diagnostics, outcome) = torpl::driver::check::check_files(
            std::slice::from_ref(program),
            Some(std::path::Path::new(VARIABLE_CELL)),
        );
        if outcome != Outcome::Ok || !diagnostics.is_empty() {
            continue;
        }
        proved += 1;
        let r = execute(&RunArgs {
            file: program.clone(),
            cell: Some(VARIABLE_CELL.into()),
            stop: Stop::Parts(12),
            no_parts: true,
            ..args(200, None, 12)
        });
        assert_eq!(
            r.outcome,
            Outcome::Ok,
            "{}: {:?}",
            program.display(),
            r.diagnostics
        );
        let rep = r.replicated.expect("replications");
        assert_eq!(rep.replications, 200);
        assert!(rep.cycle_time.is_some(), "{}", program.display());
    }
    assert!(proved >= 3, "only {proved} programs proved safe");
}

/// Breakdowns on a machine-bound line: failures come while WORKING at rate
/// 1/mtbf, so a tooling of τ meets τ/mtbf of them on average, each adding
/// mttr. The cycle C0 = τ + w (w the robot's fixed work) becomes
///   C = C0 + τ · mttr / mtbf = C0 · (1 + mttr/mtbf · τ/C0),
/// the availability formula with τ/C0 the tooling's share of the cycle:
/// here 67 · (1 + 60/600 · 60/67) = 73 s. The machine is DOWN 6 s of every
/// 73 (availability 1 − 6/73 = 0.918) and fails 0.1 times per part.
#[test]
fn breakdowns_lengthen_the_cycle_by_the_availability_formula() {
    let a = RunArgs {
        cell: Some("tests/variability/one-machine-failures.cell.toml".into()),
        ..args(50, None, 600)
    };
    let out: serde_json::Value = serde_json::from_str(&run_json(&a, 2)).expect("JSON");
    let ct = &out["cycle_time"]["ci95"];
    let (lo, hi) = (ct[0].as_f64().expect("lo"), ct[1].as_f64().expect("hi"));
    let want = 67.0 * (1.0 + 60.0 / 600.0 * 60.0 / 67.0);
    assert!(lo <= want && want <= hi, "[{lo}, {hi}] misses {want}");
    assert!(hi - lo < 2.0, "[{lo}, {hi}]");
    let m = &out["devices"][0];
    assert_eq!(m["name"], "A");
    let availability = m["availability"]["mean"].as_f64().expect("availability");
    assert!(
        (availability - (1.0 - 6.0 / 73.0)).abs() < 0.01,
        "{availability}"
    );
    // Over the steady state (the run's second half): 300 parts, 0.1 each.
    let failures = m["failures"]["mean"].as_f64().expect("failures");
    assert!((failures - 30.0).abs() < 3.0, "{failures}");
    // One run's report names the failures, and WORKING holds the DOWN time.
    let one = execute(&RunArgs {
        cell: Some("tests/variability/one-machine-failures.cell.toml".into()),
        ..args(1, None, 600)
    });
    let report = one.report.expect("a report");
    let b = report.devices[1].breakdowns.expect("breakdowns");
    assert!(b.failures > 0 && b.down > 0.0);
    assert!(b.down <= report.devices[1].working * report.sim_time);
    assert!(report.human().contains("broke down"), "{}", report.human());
    // A deterministic cell has no breakdowns in its report.
    let plain = execute(&args(1, None, 10)).report.expect("a report");
    assert!(plain.devices.iter().all(|d| d.breakdowns.is_none()));
}

/// The replications' utilisations cover the steady state alone, like the
/// cycle time. On the fixed one-machine line (see tests/it/delays.rs) the
/// first delivery comes at 66 s and then one every 67 s: after delivery 2
/// the machine works 60 s and the robot 7 s of every 67. Over the whole run
/// of 4 parts (267 s) the shares would be 240/267 and 27/267 instead.
#[test]
fn the_replications_utilisations_cover_the_steady_state_only() {
    let a = RunArgs {
        cell: Some("tests/variability/one-machine-fixed.cell.toml".into()),
        warmup_parts: Some(2),
        ..args(2, None, 4)
    };
    let rep = execute(&a).replicated.expect("replications");
    let working = rep.devices[0].working.expect("a working share").mean;
    assert!((working - 60.0 / 67.0).abs() < 1e-12, "{working}");
    let busy = rep.robot_busy.expect("the robot's share").mean;
    assert!((busy - 7.0 / 67.0).abs() < 1e-12, "{busy}");
    // The single run's report keeps its shares of the whole run.
    let one = execute(&RunArgs {
        cell: Some("tests/variability/one-machine-fixed.cell.toml".into()),
        ..args(1, None, 4)
    })
    .report
    .expect("a report");
    assert_eq!(one.sim_time, 267.0);
    assert!((one.devices[1].working - 240.0 / 267.0).abs() < 1e-12);
}

/// Availability over the steady state: the DOWN time before the warm-up's
/// mark does not count. The machine fails after every 30 s of WORKING and is
/// repaired in 10 s: its first tooling (from 3 s) meets one failure and ends
/// at 73 s, delivery 1 comes at 76 s; every later tooling meets two (80 s),
/// so deliveries come every 87 s. After delivery 2 (163 s) up to delivery 4
/// (337 s) the machine is DOWN 2 × 20 s of 174: availability 1 − 20/87,
/// 4 failures. Over the whole run it would be 1 − 70/337 and 7 failures.
#[test]
fn the_replications_availability_covers_the_steady_state_only() {
    let cell = "tests/variability/one-machine-fixed-failures.cell.toml";
    let a = RunArgs {
        cell: Some(cell.into()),
        warmup_parts: Some(2),
        ..args(2, None, 4)
    };
    let rep = execute(&a).replicated.expect("replications");
    let m = &rep.devices[0];
    let availability = m.availability.expect("an availability").mean;
    assert!(
        (availability - (1.0 - 20.0 / 87.0)).abs() < 1e-12,
        "{availability}"
    );
    assert_eq!(m.failures.expect("failures").mean, 4.0);
    let working = m.working.expect("a working share").mean;
    assert!((working - 80.0 / 87.0).abs() < 1e-12, "{working}");
    let one = execute(&RunArgs {
        cell: Some(cell.into()),
        ..args(1, None, 4)
    })
    .report
    .expect("a report");
    assert_eq!(one.sim_time, 337.0);
    let b = one.devices[1].breakdowns.expect("breakdowns");
    assert_eq!(b.failures, 7);
    assert!((b.availability - (1.0 - 70.0 / 337.0)).abs() < 1e-12);
}

#[test]
fn one_run_with_a_warm_up_says_which_it_used() {
    let a = RunArgs {
        cell: Some("tests/variability/one-machine-fixed.cell.toml".into()),
        warmup_parts: Some(3),
        ..args(1, None, 10)
    };
    let human = execute(&a).report.expect("a report").human();
    assert!(human.contains("mean after delivery 3 "), "{human}");
    assert!(!human.contains("second half"), "{human}");
    // Without it, the second half as before.
    let plain = execute(&RunArgs {
        cell: Some("tests/variability/one-machine-fixed.cell.toml".into()),
        ..args(1, None, 10)
    })
    .report
    .expect("a report")
    .human();
    assert!(plain.contains("mean over the second half"), "{plain}");
    // Too few deliveries after the warm-up: the sentence names it.
    let late = execute(&RunArgs {
        cell: Some("tests/variability/one-machine-fixed.cell.toml".into()),
        warmup_parts: Some(10),
        ..args(1, None, 10)
    })
    .report
    .expect("a report")
    .human();
    assert!(
        late.contains("too few deliveries in the run after delivery 10 (the warm-up)"),
        "{late}"
    );
}

/// `--replications R --report F.html`: the page holds the statistics'
/// table, one dot per replication at its own cycle time, the band of the
/// interval, and the statistics as data; the report printed is unchanged.
#[test]
fn replications_with_a_report_write_the_page_of_their_statistics() {
    let dir = std::env::temp_dir().join(format!("torpl-replications-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    let page = dir.join("replications.html");
    let a = RunArgs {
        report: Some(page.clone()),
        ..args(6, Some(3), 60)
    };
    let with = execute(&a);
    assert_eq!(with.outcome, Outcome::Ok, "{:?}", with.diagnostics);
    let html = std::fs::read_to_string(&page).expect("the page was written");
    let _ = std::fs::remove_dir_all(&dir);
    let without = execute(&args(6, Some(3), 60));
    assert_eq!(json(&with), json(&without));
    let rep = with.replicated.expect("replications");
    let ct = rep.cycle_time.expect("a cycle time");
    assert!(html.contains(&format!(
        "<td>cycle_time (s)</td><td>{:.3}</td><td>[{:.3}, {:.3}]</td>",
        ct.mean, ct.ci95[0], ct.ci95[1]
    )));
    let start = html.find("<svg").expect("a figure");
    let end = html.find("</svg>").expect("closed") + "</svg>".len();
    let doc = roxmltree::Document::parse(&html[start..end]).expect("the figure is XML");
    let dots: Vec<String> = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("replication"))
        .filter_map(|n| {
            let title = n.children().find(|c| c.has_tag_name("title"))?;
            Some(title.text()?.trim().to_string())
        })
        .collect();
    assert_eq!(dots.len(), 6);
    // Replication i's dot names its own cycle time: one run of replication
    // 0 alone draws the same.
    let first = execute(&RunArgs {
        report: None,
        ..args(1, Some(3), 60)
    })
    .report
    .expect("a report")
    .cycle_time
    .expect("a cycle time");
    assert_eq!(dots[0], format!("replication 0: {first:.3} s"));
    let data_at = html.find("id=\"report-data\">").expect("the data block") + 17;
    let data_end = data_at + html[data_at..].find("</script>").expect("closed");
    let data: serde_json::Value = serde_json::from_str(&html[data_at..data_end]).expect("JSON");
    assert_eq!(data["replicated"]["replications"], 6);
    assert_eq!(data["cycle_times"].as_array().map(Vec::len), Some(6));
}
