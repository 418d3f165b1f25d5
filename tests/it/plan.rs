//! The path planner (`src/plan`): A* paths on small scenes, checked
//! independently of the planner: every configuration and every edge of a
//! returned path is tested again at a finer interpolation with the shapes not
//! grown, consecutive configurations differ by at most one step per joint,
//! the free-space path is as long as the straight line up to the grid's
//! error, A* costs what a plain Dijkstra over the same graph costs, and
//! unreachable, colliding and walled-in targets give their diagnostics
//! within the budget.

use super::plan_scenes::{WALL, cell_text};
use std::collections::{BinaryHeap, HashMap};
use std::time::{Duration, Instant};
use torpl::cell::{self, Cell, MAX_JOINTS};
use torpl::diag::{Code, Diagnostic, FileId, Files};
use torpl::plan::kinematics::Grid;
use torpl::plan::path::{Budget, PathStar, Search};
use torpl::plan::planned::{PlannedMoves, Planner};
use torpl::plan::{Criterion, MoveQuery, MoveSource, MoveTimeSource};

fn load(text: &str) -> Cell {
    let mut files = Files::new();
    let file = files.add("test.cell.toml", text);
    match cell::parse(file, text) {
        Ok(c) => c,
        Err(d) => panic!("the test cell is valid: {d:?}"),
    }
}

fn index(cell: &Cell, name: &str) -> usize {
    cell.position_names()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no position {name}"))
}

fn plan(
    cell: &Cell,
    from: &str,
    to: &str,
    holding: bool,
) -> (Planner, Result<PathStar, Box<Diagnostic>>) {
    let planner = Planner::new(cell, FileId(0));
    let (f, t) = (index(cell, from), index(cell, to));
    let r = planner
        .start_at(f)
        .and_then(|c| planner.plan(f, t, holding, &c))
        .map(|m| m.path);
    (planner, r)
}

/// The independent check: every configuration, and every edge at 32 points,
/// with the shapes at their true size, and at most one step per joint.
fn check_path(
    planner: &Planner,
    cell: &Cell,
    from: &str,
    to: &str,
    holding: bool,
    path: &PathStar,
) {
    let n = planner.arm.joints();
    let mut probe = planner.probe(index(cell, from), index(cell, to), holding);
    probe.margin = 0.0;
    let mut q = [0.0; MAX_JOINTS];
    for (k, c) in path.configs.iter().enumerate() {
        assert!(
            planner.scene.collides_at(&planner.arm, &probe, c).is_none(),
            "configuration {k} collides"
        );
        if k == 0 {
            continue;
        }
        let b = &path.configs[k - 1];
        for i in 0..n {
            assert!(
                (c[i] - b[i]).abs() <= 1,
                "edge {k} moves joint {i} by more than a step"
            );
        }
        assert_ne!(b, c, "edge {k} does not move");
        for m in 1..32 {
            planner.arm.between(b, c, f64::from(m) / 32.0, &mut q);
            assert!(
                planner
                    .scene
                    .collides(&planner.arm, &probe, &q[..n])
                    .is_none(),
                "edge {k} collides at {m}/32"
            );
        }
    }
    // The length is the effector's, summed along the path.
    let length: f64 = path
        .configs
        .windows(2)
        .map(|w| (planner.arm.effector(&w[1]) - planner.arm.effector(&w[0])).norm())
        .sum();
    assert!((length - path.effector_length).abs() < 1e-9);
    let end = planner.arm.effector(&path.c_final());
    assert!((end - planner.point(index(cell, to))).norm() <= planner.tolerance);
}

#[test]
fn free_scene_path_is_the_straight_line_up_to_the_grid() {
    let cell = load(&cell_text(2.0, "parking", ""));
    for (from, to) in [("I", "A"), ("parking", "O"), ("O", "I")] {
        let (planner, r) = plan(&cell, from, to, false);
        let path = r.unwrap_or_else(|d| panic!("{from} -> {to}: {}", d.message));
        check_path(&planner, &cell, from, to, false, &path);
        let start = planner.arm.effector(&path.configs[0]);
        let straight = (planner.point(index(&cell, to)) - start).norm();
        // The effector ends within ε of the target; a grid path zigzags
        // about the straight line by at most the chord of a step's sweep.
        let eps = planner.tolerance;
        assert!(
            path.effector_length >= straight - eps - 1e-9,
            "{from} -> {to}: {} < {straight} - {eps}",
            path.effector_length
        );
        assert!(
            path.effector_length <= 1.05 * straight + eps,
            "{from} -> {to}: {} m against {straight} m straight",
            path.effector_length
        );
    }
}

#[test]
fn a_wall_between_two_positions_is_gone_around() {
    let free = load(&cell_text(3.0, "parking", ""));
    let walled = load(&cell_text(3.0, "parking", WALL));
    for holding in [false, true] {
        let (_, r) = plan(&free, "A", "E", holding);
        let straight = r.unwrap_or_else(|d| panic!("{}", d.message));
        let (planner, r) = plan(&walled, "A", "E", holding);
        let around = r.unwrap_or_else(|d| panic!("{}", d.message));
        check_path(&planner, &walled, "A", "E", holding, &around);
        // The free path would run into the wall.
        let probe = planner.probe(index(&walled, "A"), index(&walled, "E"), holding);
        let hits = straight
            .configs
            .iter()
            .filter(|c| planner.scene.collides_at(&planner.arm, &probe, c).is_some())
            .count();
        assert!(hits > 0, "the free path passes where the wall stands");
        assert!(
            around.effector_length > straight.effector_length + 0.05,
            "{} against {}",
            around.effector_length,
            straight.effector_length
        );
    }
}

/// A plain Dijkstra over the same graph: a configuration is a node if it is
/// free (with the planner's margin), an edge joins configurations one input
/// apart when the points inside it are free at the planner's interpolation.
fn dijkstra(planner: &Planner, from: usize, to: usize, start: &Grid) -> Option<f64> {
    let probe = planner.probe(from, to, false);
    let edge = planner.edge(false);
    let arm = &planner.arm;
    let n = arm.joints();
    let goal = planner.point(to);
    let free = |c: &Grid| planner.scene.collides_at(arm, &probe, c).is_none();
    let mut dist: HashMap<Grid, f64> = HashMap::new();
    let mut done: HashMap<Grid, ()> = HashMap::new();
    let mut heap = BinaryHeap::new();
    // Costs as integers of nanometres keep the heap's order total.
    let key = |d: f64| std::cmp::Reverse((d * 1e9) as u64);
    dist.insert(*start, 0.0);
    heap.push((key(0.0), *start));
    let mut q = [0.0; MAX_JOINTS];
    while let Some((_, c)) = heap.pop() {
        if done.insert(c, ()).is_some() {
            continue;
        }
        let d = dist[&c];
        if (arm.effector(&c) - goal).norm() <= planner.tolerance {
            return Some(d);
        }
        for code in 0..3usize.pow(n as u32) {
            let mut y = c;
            let mut rest = code;
            let mut ok = true;
            for (i, yi) in y.iter_mut().enumerate().take(n) {
                *yi += (rest % 3) as i32 - 1;
                rest /= 3;
                ok &= *yi >= 0 && *yi <= arm.grid_max(i);
            }
            if !ok || y == c || done.contains_key(&y) || !free(&y) {
                continue;
            }
            let inside_free = (1..edge.steps).all(|m| {
                arm.between(&c, &y, f64::from(m) / f64::from(edge.steps), &mut q);
                planner.scene.collides(arm, &probe, &q[..n]).is_none()
            });
            if !inside_free {
                continue;
            }
            let dy = d + (arm.effector(&y) - arm.effector(&c)).norm();
            if dist.get(&y).is_none_or(|&old| dy < old) {
                dist.insert(y, dy);
                heap.push((key(dy), y));
            }
        }
    }
    None
}

#[test]
fn a_star_costs_what_dijkstra_costs_on_small_grids() {
    // A* (weight 1) finds Dijkstra's cost; the planner's weighted search at
    // most its weight times it, with a certificate at most Dijkstra's.
    let w = torpl::plan::path::PLANNER_WEIGHT;
    for (step, extra) in [(10.0, ""), (10.0, WALL), (15.0, WALL)] {
        let cell = load(&cell_text(step, "parking", extra));
        let mut exact = Planner::new(&cell, FileId(0));
        exact.weight = 1.0;
        let weighted = Planner::new(&cell, FileId(0));
        let start = exact.c_park().unwrap_or_else(|d| panic!("{}", d.message));
        let from = index(&cell, "parking");
        for to in ["I", "A", "O"] {
            let to = index(&cell, to);
            let a_star = exact
                .plan(from, to, false, &start)
                .map(|m| m.path.effector_length);
            let plain = dijkstra(&exact, from, to, &start);
            if let (Ok(p), Some(d)) = (weighted.plan(from, to, false, &start), plain) {
                let (got, bound) = (p.path.effector_length, p.path.lower_bound);
                assert!(
                    got >= d - 1e-6 && got <= w * d + 1e-6 && bound <= d + 1e-6,
                    "step {step}: weighted {got} (bound {bound}) against Dijkstra {d}"
                );
            }
            match (a_star, plain) {
                (Ok(a), Some(d)) => assert!(
                    (a - d).abs() < 1e-6,
                    "step {step}: A* {a} against Dijkstra {d}"
                ),
                (Err(e), None) => assert_eq!(e.code, Code::E4004),
                (a, d) => panic!("step {step}: A* {a:?} against Dijkstra {d:?}"),
            }
        }
    }
}

#[test]
fn search_without_heuristic_agrees() {
    // The same search run as Dijkstra's (no heuristic) finds the same cost.
    let cell = load(&cell_text(5.0, "parking", WALL));
    let planner = Planner::new(&cell, FileId(0));
    let start = planner.c_park().unwrap_or_else(|d| panic!("{}", d.message));
    let (from, to) = (index(&cell, "parking"), index(&cell, "I"));
    let probe = planner.probe(from, to, false);
    let mut clear_probe = probe.clone();
    clear_probe.margin = planner.edge(false).clear_margin();
    let search = |heuristic| Search {
        arm: &planner.arm,
        scene: &planner.scene,
        probe: &probe,
        clear_probe: clear_probe.clone(),
        edge: planner.edge(false),
        goal: planner.point(to),
        tolerance: planner.tolerance,
        target: None,
        heuristic,
        weight: 1.0,
    };
    let a = search(true)
        .run(&start, Budget::default())
        .map(|p| p.effector_length);
    let d = search(false)
        .run(&start, Budget::default())
        .map(|p| p.effector_length);
    match (a, d) {
        (Ok(a), Ok(d)) => assert!((a - d).abs() < 1e-6, "A* {a} against Dijkstra {d}"),
        other => panic!("{other:?}"),
    }
}

fn diagnostic(text: &str, from: &str, to: &str) -> (Diagnostic, Duration) {
    let cell = load(text);
    let started = Instant::now();
    let (_, r) = plan(&cell, from, to, false);
    match r {
        Err(d) => (*d, started.elapsed()),
        Ok(p) => panic!(
            "{from} -> {to} was planned: {} configurations",
            p.configs.len()
        ),
    }
}

#[test]
fn an_unreachable_position_is_e4001_with_the_nearest_distance() {
    let text = cell_text(
        1.0,
        "parking",
        "[[position]]\nname = \"far\"\nposition = [2.5, 0.0, 0.5]\n",
    );
    let (d, _) = diagnostic(&text, "parking", "far");
    assert_eq!(d.code, Code::E4001);
    // The arm reaches 1.3 m from the shoulder; the position is 2.5 m away.
    assert!(d.message.contains("1.200 m"), "{}", d.message);
}

#[test]
fn a_start_in_collision_is_e4002_naming_the_body() {
    let block = "[[obstacle]]\nname = \"crate\"\n[[obstacle.body]]\nbox = [0.4, 0.4, 0.4]\nat = [0.3, 0.0, 1.3]\n";
    let (d, _) = diagnostic(&cell_text(1.0, "parking", block), "parking", "I");
    assert_eq!(d.code, Code::E4002);
    assert!(d.message.contains("the obstacle `crate`"), "{}", d.message);
    assert!(!d.labels.is_empty(), "the body is labelled");
}

#[test]
fn a_goal_in_collision_is_e4003_naming_the_body() {
    let block = "[[obstacle]]\nname = \"crate\"\n[[obstacle.body]]\nbox = [0.4, 0.4, 0.4]\nat = [-0.9, 0.0, 0.8]\n";
    let (d, _) = diagnostic(&cell_text(1.0, "parking", block), "parking", "O");
    assert_eq!(d.code, Code::E4003);
    assert!(d.message.contains("the obstacle `crate`"), "{}", d.message);
}

#[test]
fn a_walled_in_goal_is_e4004_within_the_budget() {
    // A tall wall on the +x half of the plane y = 0, from 0.15 m out: with
    // link 1 never leaning back (q2 <= 80 deg) every configuration with the
    // arm plane near +x collides, and joint 1 cannot turn through 180 deg,
    // so the y < 0 half (I) and the y > 0 half (A) are not connected.
    let block = "[[obstacle]]\nname = \"divider\"\n[[obstacle.body]]\nbox = [1.9, 0.1, 3.0]\nat = [1.1, 0.0, 1.5]\n";
    let text = cell_text(5.0, "I", block);
    let (d, took) = diagnostic(&text, "I", "A");
    assert_eq!(d.code, Code::E4004, "{}", d.message);
    assert!(
        d.notes.iter().any(|n| n.contains("walled in")),
        "{:?}",
        d.notes
    );
    assert!(took < Budget::default().time);
}

#[test]
fn run_uses_planned_moves_and_caches_them() {
    let cell = load(&cell_text(2.0, "parking", WALL));
    let moves = PlannedMoves::new(&cell, FileId(0));
    let q = |from, to, holding| MoveQuery {
        from: index(&cell, from),
        to: index(&cell, to),
        holding,
        criterion: Criterion::Time,
    };
    let kinds = [
        (index(&cell, "parking"), index(&cell, "I"), false),
        (index(&cell, "I"), index(&cell, "A"), true),
        (index(&cell, "A"), index(&cell, "I"), false),
    ];
    let first = moves.move_time(q("parking", "I", false)).unwrap();
    assert_eq!(first.source, MoveSource::Planned);
    let there = moves.move_time(q("I", "A", true)).unwrap();
    let back = moves.move_time(q("A", "I", false)).unwrap();
    // The move time is the duration of the time-optimal trajectory along the
    // planned path, from the configuration the previous move ended in.
    let c_park = moves.planner().c_park().unwrap();
    let mut c = c_park;
    for (t, (from, to, holding)) in [first, there, back].into_iter().zip(kinds) {
        let path = moves.planner().plan(from, to, holding, &c).unwrap().path;
        let motion = moves
            .planner()
            .motion(from, to, holding, &path, Criterion::Time)
            .unwrap();
        assert!(t.duration > 0.0);
        assert_eq!(t.duration, motion.trajectory.duration);
        assert_eq!(t.energy, Some(motion.trajectory.energy));
        assert!((t.path_length - path.effector_length).abs() < 1e-12);
        c = path.c_final();
    }
    // Asked again from the same start configurations, the moves come from
    // the planner's memory: no search.
    let searches = moves.planner().searches();
    moves.restart();
    for (from, to, holding) in [("parking", "I", false), ("I", "A", true)] {
        moves.move_time(q(from, to, holding)).unwrap();
    }
    assert_eq!(moves.planner().searches(), searches);
    let summary = moves.summary(q("I", "A", true)).unwrap();
    assert!((summary.path_length - there.path_length).abs() < 1e-12);
    // Planned moves are longer than the straight line (the wall is in the way
    // of I -> A through +x, or the arm swings round).
    let straight = (moves.planner().point(index(&cell, "A"))
        - moves.planner().point(index(&cell, "I")))
    .norm();
    assert!(there.path_length >= straight - moves.planner().tolerance);
}

/// The cells of `tests/plan/optimal-costs.txt` by the name its lines use.
fn recorded_cell(name: &str) -> Option<Cell> {
    let text = match name {
        "mill-lathe" => std::fs::read_to_string("programs/mill-lathe/mill-lathe.cell.toml").ok()?,
        "five-machine" => {
            std::fs::read_to_string("programs/five-machine/five-machine.cell.toml").ok()?
        }
        "wall2" => cell_text(2.0, "parking", WALL),
        "wall3" => cell_text(3.0, "parking", WALL),
        _ => return None,
    };
    Some(load(&text))
}

/// Plans every move of `tests/plan/optimal-costs.txt` whose cell `keep`
/// accepts, from where `torpl plan --from` starts, and compares its cost
/// with the shortest one recorded there: equal with A* (`weight` 1); with a
/// weighted search, at most `weight` times it, and its certified lower bound
/// at most it.
fn costs_equal_the_recorded_ones(keep: impl Fn(&str) -> bool, weight: f64) {
    let data = std::fs::read_to_string("tests/plan/optimal-costs.txt")
        .expect("the recorded costs are part of the repository");
    // The start configurations are A*'s (those the costs were recorded
    // from), the plans the given weight's.
    let mut planners: HashMap<String, (Cell, Planner, Planner)> = HashMap::new();
    let mut compared = 0;
    for line in data
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
    {
        let w: Vec<&str> = line.split_whitespace().collect();
        let [name, from, to, how, cost] = w[..] else {
            panic!("a line of five words: {line}");
        };
        if !keep(name) {
            continue;
        }
        let (cell, starts, planner) = planners.entry(name.to_string()).or_insert_with(|| {
            let cell = recorded_cell(name).unwrap_or_else(|| panic!("no cell {name}"));
            let mut starts = Planner::new(&cell, FileId(0));
            starts.weight = 1.0;
            let mut planner = Planner::new(&cell, FileId(0));
            planner.weight = weight;
            (cell, starts, planner)
        });
        let (f, t) = (index(cell, from), index(cell, to));
        let want: f64 = cost.parse().expect("a cost");
        let path = starts
            .start_at(f)
            .and_then(|c| planner.plan(f, t, how == "holding", &c))
            .unwrap_or_else(|d| panic!("{line}: {}", d.message))
            .path;
        let got = path.effector_length;
        if weight == 1.0 {
            assert!(
                (got - want).abs() <= 1e-9,
                "{name} {from} -> {to} {how}: {got} m, recorded {want} m"
            );
            assert_eq!(path.lower_bound, got, "A*'s path is its own bound");
        } else {
            assert!(
                got >= want - 1e-9 && got <= weight * want + 1e-9,
                "{name} {from} -> {to} {how}: {got} m, the shortest {want} m, w = {weight}"
            );
            assert!(
                path.lower_bound <= want + 1e-9 && path.lower_bound <= got,
                "{name} {from} -> {to} {how}: the bound {} m, the shortest {want} m",
                path.lower_bound
            );
        }
        compared += 1;
    }
    assert!(compared >= 10, "only {compared} moves compared");
}

#[test]
fn mill_lathe_paths_cost_what_the_previous_planner_found() {
    costs_equal_the_recorded_ones(|name| name == "mill-lathe", 1.0);
}

#[test]
fn five_machine_paths_cost_what_the_previous_planner_found() {
    costs_equal_the_recorded_ones(|name| name == "five-machine", 1.0);
}

#[test]
fn wall_scene_paths_cost_what_the_previous_planner_found() {
    costs_equal_the_recorded_ones(|name| name.starts_with("wall"), 1.0);
}

#[test]
fn the_cells_search_weight_of_1_plans_the_shortest_path() {
    // motion.search_weight = 1 is A*: I -> A costs the recorded shortest;
    // the default weight's path is longer, within its bound.
    let text = std::fs::read_to_string("programs/mill-lathe/mill-lathe.cell.toml")
        .expect("the example cell is part of the repository");
    let shortest = 1.1200932612791696;
    for (weight, exact) in [("1.0", true), ("1.5", false)] {
        let cell = load(&text.replace(
            "[motion]\n",
            &format!("[motion]\nsearch_weight = {weight}\n"),
        ));
        let planner = Planner::new(&cell, FileId(0));
        let mut starts = Planner::new(&cell, FileId(0));
        starts.weight = 1.0;
        let (f, t) = (index(&cell, "I"), index(&cell, "A"));
        let path = starts
            .start_at(f)
            .and_then(|c| planner.plan(f, t, false, &c))
            .unwrap_or_else(|d| panic!("{}", d.message))
            .path;
        let got = path.effector_length;
        if exact {
            assert!((got - shortest).abs() <= 1e-9, "weight 1: {got} m");
        } else {
            assert!(
                got > shortest + 1e-6 && got <= 1.5 * shortest,
                "weight 1.5: {got} m"
            );
        }
    }
}

#[test]
fn the_planners_weighted_paths_keep_their_bounds() {
    // The planner's own weight, on every recorded move: within w of the
    // shortest, and the certificate it states never above the shortest.
    costs_equal_the_recorded_ones(|_| true, torpl::plan::path::PLANNER_WEIGHT);
}

#[test]
fn the_node_budget_decides_the_verdict_and_the_clock_has_its_own_code() {
    let cell = load(&cell_text(2.0, "parking", WALL));
    let (a, e) = (index(&cell, "A"), index(&cell, "E"));
    let mut planner = Planner::new(&cell, FileId(0));
    let start = planner
        .start_at(a)
        .unwrap_or_else(|d| panic!("{}", d.message));
    // A budget of 500 nodes ends the search around the wall with E4004,
    // however much time is left.
    planner.budget = Budget {
        nodes: 500,
        time: Duration::from_secs(3600),
    };
    let d = planner.plan(a, e, false, &start).map(|_| ()).unwrap_err();
    assert_eq!(d.code, Code::E4004, "{}", d.message);
    assert!(
        d.notes.iter().any(|n| n.contains("node budget")),
        "{:?}",
        d.notes
    );
    // A clock that has already run out is E4006, and says it was the clock.
    planner.budget = Budget {
        nodes: 3_000_000,
        time: Duration::ZERO,
    };
    let d = planner.plan(a, e, false, &start).map(|_| ()).unwrap_err();
    assert_eq!(d.code, Code::E4006, "{}", d.message);
    assert!(
        d.notes.iter().any(|n| n.contains("the clock")),
        "{:?}",
        d.notes
    );
}

#[test]
fn a_move_between_distinct_positions_in_one_configuration_is_e4007() {
    // At 90-degree steps the terminal tolerance is 2.5 m: the parking
    // configuration already reaches every position.
    let cell = load(&cell_text(90.0, "parking", ""));
    let (_, r) = plan(&cell, "parking", "A", false);
    let d = r.map(|p| p.configs.len()).unwrap_err();
    assert_eq!(d.code, Code::E4007, "{}", d.message);
    assert!(
        d.message.contains("cannot tell `parking` from `A`"),
        "{}",
        d.message
    );
    // A move to where the robot stands is still one configuration long.
    let (_, r) = plan(&cell, "parking", "parking", false);
    assert_eq!(r.map(|p| p.configs.len()).ok(), Some(1));
}

/// `motion.goal_tolerance` holds whatever the step: on a 5-degree grid (its
/// own terminal tolerance 0.140 m) a move to E stated at 0.03 m ends within
/// 0.03 m of it, and a tolerance finer than any grid configuration comes is
/// E4011 with the nearest distance, not a wider ball.
#[test]
fn the_goal_tolerance_holds_at_a_coarse_step_or_is_e4011() {
    let coarse = cell_text(5.0, "parking", "");
    let stated = |t: f64| {
        let line = coarse
            .lines()
            .find(|l| l.starts_with("goal_tolerance"))
            .expect("cell_text states a tolerance");
        coarse.replace(line, &format!("goal_tolerance = {t}"))
    };
    let cell = load(&stated(0.03));
    let (planner, r) = plan(&cell, "parking", "E", false);
    assert_eq!(planner.tolerance, 0.03);
    let path = r.unwrap_or_else(|d| panic!("{}", d.message));
    let end = planner.arm.effector(&path.c_final());
    let miss = (end - planner.point(index(&cell, "E"))).norm();
    assert!(miss <= 0.03, "{miss} m from E");
    // Finer than any grid configuration comes to the positions (0.1 mm):
    // E4011 with the nearest distance, where the 5-degree grid's own
    // tolerance would have taken the move anywhere within 0.140 m.
    let (d, _) = diagnostic(&stated(1e-4), "parking", "E");
    assert_eq!(d.code, Code::E4011, "{}", d.message);
    assert!(
        d.message.contains("the tolerance 0.0001 m"),
        "{}",
        d.message
    );
    assert!(
        d.help.iter().any(|h| h.contains("goal_tolerance")),
        "{:?}",
        d.help
    );
}
