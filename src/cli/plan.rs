//! `torpl plan CELL --from P --to Q [--holding] [--criterion time|energy]
//! [--format human|json] [--report F.html]`: one move's collision-free path
//! (A*, eq. 49-53) and the optimal trajectory along it (eq. 54-59), with a
//! summary (TORPL.md section 5), and the page of its figures
//! ([`crate::report::html::plan_page`]).

use super::check::print_diagnostics;
use super::{Format, Outcome};
use crate::cell::MAX_JOINTS;
use crate::cell::{Cell, Criterion, Robot};
use crate::diag::{Code, Diagnostic, Files, Span, render};
use crate::plan::kinematics::{Arm, Grid};
use crate::plan::planned::{Motion, PlannedMove, Planner, ToleranceFrom};
use crate::plan::smooth::effector_length;
use crate::plan::trajectory::{ENERGY_GRID, ENERGY_TIME_WEIGHT, Sample, Spline, TIME_GRID};
use crate::report::html::motion::MoveFigures;
use crate::report::html::topview::TopView;
use serde::Serialize;
use std::path::Path;

/// What `torpl plan` was asked.
#[derive(Clone, Debug)]
pub struct PlanArgs<'a> {
    pub cell: &'a Path,
    pub from: &'a str,
    pub to: &'a str,
    pub holding: bool,
    /// `--from-config q1,q2,...` (degrees): the move starts in this grid
    /// configuration instead of the one the parking rule gives.
    pub from_config: Option<&'a str>,
    /// `--to-config q1,q2,...` (degrees): the move ends in this grid
    /// configuration instead of the first one within the goal tolerance of
    /// the target that the search reaches.
    pub to_config: Option<&'a str>,
    /// `--criterion`, else the cell's.
    pub criterion: Option<Criterion>,
    /// The plan cache's directory; none: the move is planned afresh.
    pub cache: Option<std::path::PathBuf>,
    /// `--timings`: report the planning's wall times (`plan_ms`), which
    /// differ from run to run; without it the output depends on the input
    /// alone.
    pub timings: bool,
    /// `--report F.html`: the page of the move's figures.
    pub report: Option<&'a Path>,
}

/// The `path` object of TORPL.md section 5.
#[derive(Clone, Debug, Serialize)]
pub struct PathJson {
    /// path* (eq. 51): joint angles (rad), c_init first, c_final last.
    pub waypoints: Vec<Vec<f64>>,
    /// The effector's path length (m).
    pub effector_length: f64,
    /// The grid's shortest path is at least this long (m): the search's
    /// certificate that `effector_length` is within their ratio of it.
    pub lower_bound: f64,
    pub nodes_expanded: u64,
    /// Configurations tested for collision (nodes and points inside edges).
    pub collision_checks: u64,
    /// Wall time of the search (`--timings` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plan_ms: Option<f64>,
}

/// The `trajectory` object of TORPL.md section 5.
#[derive(Clone, Debug, Serialize)]
pub struct TrajectoryJson<'a> {
    pub criterion: Criterion,
    /// Seconds, from rest to rest.
    pub duration: f64,
    /// ∫ Σ_i (u_i / u_max,i)² dt (s), without the time weight: the effort
    /// the energy criterion minimises.
    pub energy: f64,
    /// ∫ Σ_i |u_i q̇_i| dt (J): the mechanical work the motors deliver.
    pub work_j: f64,
    /// ∫ Σ_i R_i (u_i / k_t,i)² dt (J): the copper losses of the motors
    /// whose constants the cell gives; left out if it gives none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub copper_j: Option<f64>,
    /// The largest |u_i| / u_max,i over the dense check of the executed
    /// motion (20 points per segment): at most 1 + 1e-6.
    pub max_limit_ratio: f64,
    /// The largest |q̇_i| / q̇_max,i over the same points.
    pub max_velocity_ratio: f64,
    /// The configurations the spline q(s) passes through (rad): path*
    /// shortcut and shortened.
    pub waypoints: &'a [Vec<f64>],
    /// The length of the effector's path along the spline (m), 16 points per
    /// waypoint interval.
    pub effector_length: f64,
    /// Whether the whole spline passed the planner's collision check.
    pub verified: bool,
    /// The grid: `segments` of s (and `levels` of ṡ for `energy`).
    pub segments: usize,
    pub levels: Option<usize>,
    /// The time weight w of the energy criterion.
    pub time_weight: f64,
    /// Wall time of smoothing and the trajectory (`--timings` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plan_ms: Option<f64>,
    /// The time history at every grid point: t (s), s (rad), sdot (rad/s),
    /// q (rad), qd (rad/s), qdd (rad/s²), torque (N m).
    pub samples: &'a [Sample],
}

/// The planner's settings, derived from the cell.
#[derive(Clone, Debug, Serialize)]
pub struct PlannerJson {
    /// ε (m): the terminal set is every configuration whose effector lies this
    /// near the target.
    pub tolerance: f64,
    /// Where ε comes from: `"goal_tolerance"` (the cell's
    /// `motion.goal_tolerance`), `"one_degree_grid"` (not stated: what a
    /// grid of 1-degree steps allows) or `"grid"` (not stated, and the
    /// cell's finer grid's own ε is smaller).
    pub tolerance_from: ToleranceFrom,
    /// The cell's `robot.clearance` (m): kept from every body of the scene,
    /// on top of `edge_margin`.
    pub clearance: f64,
    /// The start and target devices' bodies are left out while the effector
    /// is this near their positions (m).
    pub approach_radius: f64,
    /// Configurations tested per edge (the last one is the edge's end).
    pub edge_checks: u32,
    /// How much every shape is grown in the tests (m).
    pub edge_margin: f64,
    /// The configurations a search may expand before E4004.
    pub node_budget: u64,
    /// The wall-clock safety net (s) before E4006.
    pub time_limit_s: f64,
    /// w of the weighted A* search: no path costs more than w times the
    /// grid's shortest.
    pub search_weight: f64,
}

/// A configuration the move starts or ends in, and how it was chosen.
#[derive(Clone, Debug, Serialize)]
pub struct ChosenJson {
    /// The joint angles (degrees).
    pub config_deg: Vec<f64>,
    /// How it was chosen.
    pub chosen_by: ChosenBy,
}

/// How a move's start or end configuration was chosen (serialised in
/// snake case: `"from_config"`, ...).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ChosenBy {
    /// The start, given by `--from-config`.
    FromConfig,
    /// The start: the move starts at the parking position, in the parking
    /// configuration c_park.
    ParkingRule,
    /// The start: where the EMPTY move from parking to `from` ends.
    EndOfMoveFromParking,
    /// The end, given by `--to-config`.
    ToConfig,
    /// The end: the first configuration within ε of `to` that the search
    /// reached.
    FirstWithinTolerance,
}

/// The JSON object of `torpl plan`.
#[derive(Clone, Debug, Serialize)]
pub struct PlanJson<'a> {
    pub from: &'a str,
    pub to: &'a str,
    pub holding: bool,
    pub criterion: Criterion,
    /// The configuration the move starts in.
    pub start: ChosenJson,
    /// The configuration the move ends in.
    pub goal: ChosenJson,
    pub path: PathJson,
    /// `null` when the arm cannot follow the path (E5001).
    pub trajectory: Option<TrajectoryJson<'a>>,
    pub robot: &'a Robot,
    pub planner: PlannerJson,
}

/// What `torpl plan` found, without printing.
pub struct PlanResult {
    pub files: Files,
    pub diagnostics: Vec<Diagnostic>,
    /// The JSON object and the human summary.
    pub output: Option<(serde_json::Value, String)>,
    pub outcome: Outcome,
}

pub fn run(args: &PlanArgs, format: Format) -> Outcome {
    let r = execute(args);
    match format {
        Format::Json => {
            let mut all = render::json_value(&r.files, &r.diagnostics);
            let mut out = match &r.output {
                Some((v, _)) => v.clone(),
                None => serde_json::json!({}),
            };
            out["diagnostics"] = all["diagnostics"].take();
            super::out(&format!("{out}\n"));
        }
        Format::Human => {
            print_diagnostics(&r.files, &r.diagnostics, Format::Human);
            if let Some((_, human)) = &r.output {
                super::out(human);
            }
        }
    }
    r.outcome
}

/// Loads the cell and plans the move.
pub fn execute(args: &PlanArgs) -> PlanResult {
    let mut files = Files::new();
    let done = |files, diagnostics, outcome| PlanResult {
        files,
        diagnostics,
        output: None,
        outcome,
    };
    let (cell, file) =
        match crate::driver::input::load_cell(&mut files, &args.cell.display().to_string()) {
            Ok(ok) => ok,
            Err(d) => return done(files, d, Outcome::BadInput),
        };
    let names: Vec<&str> = cell.position_names().collect();
    let mut diagnostics = cell.warnings.clone();
    let mut index = |name: &str, flag: &str| match names.iter().position(|n| *n == name) {
        Some(i) => Some(i),
        None => {
            diagnostics.push(unknown_position(&cell, &mut files, name, flag));
            None
        }
    };
    let (from, to) = (index(args.from, "--from"), index(args.to, "--to"));
    let (Some(from), Some(to)) = (from, to) else {
        return done(files, diagnostics, Outcome::BadInput);
    };
    let cache = crate::driver::cache::open(args.cache.as_deref());
    let planner = Planner::new(&cell, file).with_cache(cache.clone());
    let mut given = |flag: &str, text: Option<&str>| {
        let text = text?;
        match given_config(
            &planner,
            &cell.robot,
            &mut files,
            flag,
            text,
            (from, to, args.holding),
        ) {
            Ok(c) => Some(Ok(c)),
            Err(d) => {
                diagnostics.push(*d);
                Some(Err(()))
            }
        }
    };
    let from_config = given("--from-config", args.from_config);
    let to_config = given("--to-config", args.to_config);
    if matches!(from_config, Some(Err(()))) || matches!(to_config, Some(Err(()))) {
        return done(files, diagnostics, Outcome::BadInput);
    }
    let (from_config, to_config) = (
        from_config.and_then(Result::ok),
        to_config.and_then(Result::ok),
    );
    let start = match from_config {
        Some(c) => Ok(c),
        None => planner.start_at(from),
    };
    let planned = start
        .and_then(|c_init| planner.plan_to(from, to, args.holding, &c_init, to_config.as_ref()));
    diagnostics.extend(crate::driver::cache::warnings(&mut files, cache.as_deref()));
    let planned = match planned {
        Ok(p) => p,
        Err(d) => {
            diagnostics.insert(0, *d);
            return done(files, diagnostics, Outcome::ProgramErrors);
        }
    };
    let criterion = args.criterion.unwrap_or(cell.motion.criterion);
    let motion = planner.motion_to(
        from,
        to,
        args.holding,
        &planned.path,
        criterion,
        to_config.as_ref(),
    );
    diagnostics.extend(crate::driver::cache::warnings(&mut files, cache.as_deref()));
    let (motion, outcome) = match motion {
        Ok(m) => (Some(m), Outcome::Ok),
        Err(d) => {
            diagnostics.push(*d);
            (None, Outcome::ProgramErrors)
        }
    };
    let n = planner.arm.joints();
    let chosen = |c: &Grid, chosen_by| ChosenJson {
        // To 1e-9 deg: the grid's angles as the cell writes them, not
        // their radians' rounding (-25.999999999999986).
        config_deg: (0..n)
            .map(|i| (planner.arm.angle(i, c[i]).to_degrees() * 1e9).round() / 1e9)
            .collect(),
        chosen_by,
    };
    let start = chosen(
        &planned.path.configs[0],
        if from_config.is_some() {
            ChosenBy::FromConfig
        } else if from == planner.parking() {
            ChosenBy::ParkingRule
        } else {
            ChosenBy::EndOfMoveFromParking
        },
    );
    let goal = chosen(
        &planned.path.c_final(),
        if to_config.is_some() {
            ChosenBy::ToConfig
        } else {
            ChosenBy::FirstWithinTolerance
        },
    );
    let json = PlanJson {
        from: args.from,
        to: args.to,
        holding: args.holding,
        criterion,
        start,
        goal,
        path: path_json(&planner, &planned, args.timings),
        trajectory: motion
            .as_ref()
            .map(|m| trajectory_json(&planner.arm, m, args.timings)),
        robot: &cell.robot,
        planner: planner_json(&planner, args.holding),
    };
    let human = human(&planner, &json);
    if let Some(page_path) = args.report {
        let page = page(&cell, &planner, &json, motion.as_ref());
        if let Err(e) = std::fs::write(page_path, page) {
            let shown = page_path.display().to_string();
            let file = files.add(shown.clone(), "");
            diagnostics.push(Diagnostic::new(
                Code::E0007,
                file,
                Span::new(0, 0),
                format!("cannot write `{shown}`: {e}"),
            ));
            return done(files, diagnostics, Outcome::BadInput);
        }
    }
    // Plain data (numbers, strings, lists) always serialises.
    let value = serde_json::to_value(&json).unwrap_or_default();
    PlanResult {
        files,
        diagnostics,
        output: Some((value, human)),
        outcome,
    }
}

/// The page of the move: the search's and the trajectory's figures, the top
/// view with the move's path and the move's figures.
fn page(cell: &Cell, planner: &Planner, j: &PlanJson, motion: Option<&Motion>) -> String {
    let how = if j.holding { "holding" } else { "empty" };
    let label = format!("{} -> {} {how}", j.from, j.to);
    let criterion = match j.criterion {
        Criterion::Time => "time",
        Criterion::Energy => "energy",
    };
    let mut stats = vec![
        ("move".to_string(), label.clone()),
        ("criterion".to_string(), criterion.to_string()),
        (
            "search".to_string(),
            format!(
                "{} nodes expanded, {} collision checks, path* of {} configurations",
                j.path.nodes_expanded,
                j.path.collision_checks,
                j.path.waypoints.len()
            ),
        ),
        (
            "effector".to_string(),
            format!("{:.3} m along the path", j.path.effector_length),
        ),
    ];
    if let Some(t) = &j.trajectory {
        stats.push((
            "trajectory".to_string(),
            format!(
                "{:.3} s, effort {:.3} s, work {:.1} J{}, through {} waypoints{}",
                t.duration,
                t.energy,
                t.work_j,
                copper_text(t.copper_j),
                t.waypoints.len(),
                if t.verified {
                    ""
                } else {
                    ", spline not verified"
                }
            ),
        ));
        if let Some(peak) = peak_torques(t.samples) {
            stats.push(("peak torque".to_string(), format!("{peak} N m")));
        }
    }
    let limits: Vec<f64> = cell.robot.joints.iter().map(|jt| jt.torque_max).collect();
    let figures = motion.map(|m| {
        let mvc = planner.max_velocity_curve(m, j.holding);
        MoveFigures::of(label.clone(), &m.trajectory, &limits, mvc.as_deref())
    });
    let paths: Vec<(String, bool, &Motion)> = motion
        .map(|m| (label.clone(), j.holding, m))
        .into_iter()
        .collect();
    let top = TopView::of(cell, &planner.arm, &paths);
    crate::report::html::plan_page(
        &format!("{label} on {}", cell.name),
        &stats,
        Some(&top),
        &(label, figures),
    )
}

/// ", copper losses C J" where the cell gives motor constants, else nothing.
fn copper_text(copper_j: Option<f64>) -> String {
    copper_j.map_or(String::new(), |c| format!(", copper losses {c:.1} J"))
}

fn trajectory_json<'a>(arm: &Arm, m: &'a Motion, timings: bool) -> TrajectoryJson<'a> {
    let t = &m.trajectory;
    TrajectoryJson {
        effector_length: Spline::through(&m.waypoints).map_or(0.0, |s| effector_length(arm, &s)),
        criterion: t.criterion,
        duration: t.duration,
        energy: t.energy,
        work_j: t.work,
        copper_j: t.copper,
        max_limit_ratio: t.max_limit_ratio,
        max_velocity_ratio: t.max_velocity_ratio,
        waypoints: &m.waypoints,
        verified: m.verified,
        segments: match t.criterion {
            Criterion::Time => TIME_GRID,
            Criterion::Energy => ENERGY_GRID.0,
        },
        levels: (t.criterion == Criterion::Energy).then_some(ENERGY_GRID.1),
        time_weight: ENERGY_TIME_WEIGHT,
        plan_ms: timings.then_some(m.plan_time.as_secs_f64() * 1000.0),
        samples: &t.samples,
    }
}

fn path_json(planner: &Planner, m: &PlannedMove, timings: bool) -> PathJson {
    PathJson {
        waypoints: m
            .path
            .configs
            .iter()
            .map(|c| planner.arm.angles(c))
            .collect(),
        effector_length: m.path.effector_length,
        lower_bound: m.path.lower_bound,
        nodes_expanded: m.path.nodes_expanded,
        collision_checks: m.path.collision_checks,
        plan_ms: timings.then_some(m.plan_time.as_secs_f64() * 1000.0),
    }
}

fn planner_json(planner: &Planner, holding: bool) -> PlannerJson {
    let edge = planner.edge(holding);
    PlannerJson {
        tolerance: planner.tolerance,
        tolerance_from: planner.tolerance_from,
        clearance: planner.clearance,
        approach_radius: planner.approach,
        edge_checks: edge.steps,
        edge_margin: edge.margin,
        node_budget: planner.budget.nodes,
        time_limit_s: planner.budget.time.as_secs_f64(),
        search_weight: planner.weight,
    }
}

/// `, planned in N ms` with `--timings`, else nothing.
fn planned_in(ms: Option<f64>) -> String {
    ms.map(|ms| format!(", planned in {ms:.1} ms"))
        .unwrap_or_default()
}

fn human(planner: &Planner, j: &PlanJson) -> String {
    use std::fmt::Write;
    let deg = |q: &[f64]| {
        q.iter()
            .map(|a| format!("{:.0}", a.to_degrees()))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let first = &j.path.waypoints[0];
    let last = &j.path.waypoints[j.path.waypoints.len() - 1];
    let (a, b) = (
        planner.point(planner_index(planner, j.from)),
        planner.point(planner_index(planner, j.to)),
    );
    let mut s = String::new();
    let _ = writeln!(
        s,
        "move {} -> {} {}",
        j.from,
        j.to,
        if j.holding { "holding" } else { "empty" }
    );
    let how = |by: ChosenBy| match by {
        ChosenBy::FromConfig => "given by --from-config".to_string(),
        ChosenBy::ParkingRule => "the parking configuration (the parking rule)".to_string(),
        ChosenBy::EndOfMoveFromParking => {
            format!("where the EMPTY move from parking to {} ends", j.from)
        }
        ChosenBy::ToConfig => "given by --to-config".to_string(),
        ChosenBy::FirstWithinTolerance => format!(
            "the first the search reached within {:.3} m of {} (the tolerance: {})",
            j.planner.tolerance,
            j.to,
            match j.planner.tolerance_from {
                ToleranceFrom::GoalTolerance => "motion.goal_tolerance",
                ToleranceFrom::OneDegreeGrid => "a 1° grid's, the default",
                ToleranceFrom::Grid => "the grid's own, finer than a 1° grid's",
            }
        ),
    };
    let _ = writeln!(
        s,
        "  start          ({}) deg, {}",
        deg(first),
        how(j.start.chosen_by)
    );
    let _ = writeln!(
        s,
        "  goal           ({}) deg, {}",
        deg(last),
        how(j.goal.chosen_by)
    );
    let _ = writeln!(
        s,
        "  path*          {} configurations, clearance {:.3} m (robot.clearance), search weight {}",
        j.path.waypoints.len(),
        j.planner.clearance,
        j.planner.search_weight
    );
    let _ = writeln!(
        s,
        "  effector       {:.3} m along the path, {:.3} m straight; the grid's shortest is at least {:.3} m",
        j.path.effector_length,
        (b - a).norm(),
        j.path.lower_bound
    );
    let _ = writeln!(
        s,
        "  search         {} nodes expanded, {} collision checks{}",
        j.path.nodes_expanded,
        j.path.collision_checks,
        planned_in(j.path.plan_ms)
    );
    if let Some(t) = &j.trajectory {
        let _ = writeln!(
            s,
            "  trajectory     {:.3} s, effort {:.3}, work {:.1} J{} ({} optimal, through {} waypoints{}, {:.3} m along the path){}",
            t.duration,
            t.energy,
            t.work_j,
            copper_text(t.copper_j),
            match t.criterion {
                Criterion::Time => "time",
                Criterion::Energy => "energy",
            },
            t.waypoints.len(),
            if t.verified {
                ""
            } else {
                ", spline not verified"
            },
            t.effector_length,
            planned_in(t.plan_ms)
        );
        if let Some(peak) = peak_torques(t.samples) {
            let _ = writeln!(s, "  peak torque    {peak} N m");
        }
        let _ = writeln!(
            s,
            "  limits         torque {:.6}, velocity {:.6} of the limits at most (dense check)",
            t.max_limit_ratio, t.max_velocity_ratio
        );
    }
    s
}

/// The largest |torque| of each joint along the trajectory.
fn peak_torques(samples: &[Sample]) -> Option<String> {
    let n = samples.first()?.torque.len();
    let peaks: Vec<String> = (0..n)
        .map(|i| {
            let p = samples
                .iter()
                .map(|x| x.torque[i].abs())
                .fold(0.0, f64::max);
            format!("{p:.1}")
        })
        .collect();
    Some(peaks.join(", "))
}

fn planner_index(planner: &Planner, name: &str) -> usize {
    (0..planner.positions())
        .find(|&i| planner.name(i) == name)
        .unwrap_or(0)
}

/// E1002 for a `--from` or `--to` that names no position: it points at the
/// argument itself, shown as a one-line "file" of the command line, since
/// nothing in the cell file is wrong.
fn unknown_position(cell: &Cell, files: &mut Files, name: &str, flag: &str) -> Diagnostic {
    let names: Vec<&str> = cell.position_names().collect();
    let file = files.add("command line", format!("{flag} {name}"));
    let at = flag.len() + 1;
    let mut d = Diagnostic::new(
        Code::E1002,
        file,
        Span::new(at, at + name.len()),
        format!("`{flag} {name}`: the cell has no position `{name}`"),
    )
    .primary("unknown position");
    if let Some(s) = crate::diag::did_you_mean(name, names.iter().copied()) {
        d = d.help(format!("did you mean `{s}`?"));
    }
    d.note(format!("the cell's positions: {}", names.join(", ")))
}

/// The grid configuration of `--from-config` or `--to-config` (`flag`):
/// `text` is one angle in degrees per joint, comma-separated, each within
/// its joint's limits (E4013, E4014) and on its grid (E4015, with the
/// nearest grid configuration in the help), the whole free of collisions
/// as the move `(from, to, holding)` tests it (E4016). The diagnostics
/// point at the argument, shown as a one-line "file" of the command line.
fn given_config(
    planner: &Planner,
    robot: &Robot,
    files: &mut Files,
    flag: &str,
    text: &str,
    (from, to, holding): (usize, usize, bool),
) -> Result<Grid, Box<Diagnostic>> {
    let file = files.add("command line", format!("{flag} {text}"));
    let at = flag.len() + 1;
    let whole = Span::new(at, at + text.len());
    let arm = &planner.arm;
    let n = arm.joints();
    // The items and their spans on the command line.
    let mut items = Vec::new();
    let mut start = 0;
    for item in text.split(',') {
        let lead = item.len() - item.trim_start().len();
        let span = Span::new(
            at + start + lead,
            at + start + lead + item.trim().len().max(1),
        );
        items.push((item.trim(), span));
        start += item.len() + 1;
    }
    if items.len() != n {
        return Err(Box::new(
            Diagnostic::new(
                Code::E4013,
                file,
                whole,
                format!(
                    "`{flag}` gives {} angle{} for an arm of {n} joints",
                    items.len(),
                    if items.len() == 1 { "" } else { "s" }
                ),
            )
            .primary(format!("{n} angles expected"))
            .help(format!(
                "give one angle in degrees per joint, separated by commas: `{flag} {}`",
                vec!["0"; n].join(",")
            )),
        ));
    }
    let mut c: Grid = [0; MAX_JOINTS];
    let mut off = Vec::new();
    for (i, (item, span)) in items.iter().enumerate() {
        let q = match item.parse::<f64>() {
            Ok(q) if q.is_finite() => q,
            _ => {
                return Err(Box::new(
                    Diagnostic::new(
                        Code::E4013,
                        file,
                        *span,
                        format!("`{flag}`: joint {}'s angle `{item}` is not a number", i + 1),
                    )
                    .primary("an angle in degrees expected"),
                ));
            }
        };
        let (lo, hi) = (robot.joints[i].min, robot.joints[i].max);
        let rad = q.to_radians();
        if rad < lo - 1e-9 || rad > hi + 1e-9 {
            return Err(Box::new(
                Diagnostic::new(
                    Code::E4014,
                    file,
                    *span,
                    format!(
                        "`{flag}`: joint {}'s angle {q} deg is outside its limits, {} to {} deg",
                        i + 1,
                        fmt_deg(lo),
                        fmt_deg(hi)
                    ),
                )
                .primary("outside the joint's limits"),
            ));
        }
        // The grid index, and whether the angle is on the grid.
        let x = (rad - lo) / arm.step(i);
        let j = (x.round() as i32).clamp(0, arm.grid_max(i));
        if (x - f64::from(j)).abs() > 1e-6 {
            off.push((i, *span));
        }
        c[i] = j;
    }
    if let Some(&(i, span)) = off.first() {
        let nearest: Vec<String> = (0..n).map(|k| fmt_deg(arm.angle(k, c[k]))).collect();
        return Err(Box::new(
            Diagnostic::new(
                Code::E4015,
                file,
                span,
                format!(
                    "`{flag}`: joint {}'s angle is not on its grid of {} deg steps from {} deg",
                    i + 1,
                    fmt_deg(arm.step(i)),
                    fmt_deg(arm.angle(i, 0))
                ),
            )
            .primary("between two grid angles")
            .help(format!(
                "the nearest grid configuration is `{flag} {}`",
                nearest.join(",")
            ))
            .note("the planner moves between grid configurations only; a plan starts and ends exactly where it is asked to"),
        ));
    }
    let probe = planner.probe(from, to, holding);
    if let Some(hit) = planner.scene.collides_at(arm, &probe, &c) {
        return Err(Box::new(
            Diagnostic::new(
                Code::E4016,
                file,
                whole,
                format!(
                    "`{flag}`: the arm in this configuration collides with {}",
                    planner.scene.describe(hit)
                ),
            )
            .primary("collides")
            .note(format!(
                "tested as the move tests every configuration: the links (radius {} m) and the held part grown by the edge margin ({} m) and the clearance ({} m)",
                fmt_m(arm.link_radius),
                fmt_m(probe.margin),
                fmt_m(probe.clearance)
            )),
        ));
    }
    Ok(c)
}

/// Radians in degrees, without trailing zeros (`-90`, `1.5`).
fn fmt_deg(rad: f64) -> String {
    let d = (rad.to_degrees() * 1e6).round() / 1e6;
    format!("{d}")
}

/// Metres to the millimetre.
fn fmt_m(x: f64) -> String {
    format!("{x:.3}")
}
