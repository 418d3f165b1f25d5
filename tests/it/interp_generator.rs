//! The interpreter running the nearest-policy program (`SELECT ... NEAREST`)
//! delivers every part at exactly the time the line model's own generator
//! (eq. 25-33) does: on hand-made lines of 1, 2, 3, 5 and 8 machines, bound
//! by the robot or by a machine, and on random lines.

use proptest::prelude::*;
use torpl::cell::Criterion;
use torpl::check::{self, LineNames};
use torpl::diag::FileId;
use torpl::interp::{Ending, Interpreter, run};
use torpl::line::{Deliveries, LineSpec, MoveMatrix, StartMode, Stop, generator_deliveries};
use torpl::plan::estimate::MoveTable;

/// The generator's policy in TORPL, as in `programs/*/line_service_nearest.torpl`.
const NEAREST: &str = include_str!("../programs/nearest_from_the_feeder.torpl");

/// A line: tooling per machine, pickup and place per device, start modes, and
/// a move time τ_m(i, j, holding) for every pair.
struct Line {
    spec: LineSpec,
    moves: Vec<f64>,
}

impl Line {
    fn new(
        tooling: &[f64],
        pickup: f64,
        place: f64,
        signal: &[usize],
        tau: impl Fn(usize, usize, bool) -> f64,
    ) -> Line {
        let n = tooling.len() + 2;
        let mut t = vec![0.0];
        t.extend_from_slice(tooling);
        t.push(0.0);
        let mut spec = LineSpec::new(t, vec![pickup; n], vec![place; n]);
        spec.start = (0..n)
            .map(|j| {
                if signal.contains(&j) {
                    StartMode::Signal
                } else {
                    StartMode::Place
                }
            })
            .collect();
        let moves = (0..n * n * 2)
            .map(|c| tau(c / 2 / n, c / 2 % n, c % 2 == 1))
            .collect();
        Line { spec, moves }
    }

    fn tau(&self, i: usize, j: usize, holding: bool) -> f64 {
        let n = self.spec.devices();
        self.moves[(i * n + j) * 2 + usize::from(holding)]
    }
}

/// Delivery times of the generator and of the interpreter, `parts` parts.
fn both(line: &Line, parts: u64) -> (Vec<f64>, Vec<f64>) {
    let n = line.spec.devices();
    let matrix = MoveMatrix::from_fn(n, |i, j, h| line.tau(i, j, h)).expect("finite move times");
    let (_, generator) =
        generator_deliveries(&line.spec, &matrix, Stop::Parts(parts)).expect("a valid line");
    let names = LineNames {
        devices: (0..n).map(|j| format!("D{j}")).collect(),
        positions: Vec::new(),
        parts: vec!["part".to_string()],
    };
    let parsed = torpl::syntax::parse(FileId(0), NEAREST);
    assert!(parsed.diagnostics.is_empty());
    assert!(check::check(FileId(0), &parsed.program, Some(&names)).is_empty());
    let table = MoveTable::from_fn(n, |i, j, h| line.tau(i, j, h));
    let interp = Interpreter::new(
        FileId(0),
        &parsed.program,
        &names,
        &line.spec,
        table,
        Criterion::Time,
        0,
    )
    .expect("the program compiles");
    let out = run(
        interp,
        &line.spec,
        Stop::Parts(parts),
        Deliveries::new(n - 1),
    )
    .expect("a valid line");
    assert_eq!(out.ending, Ending::Frame, "the run ends at the part count");
    (generator, out.observer.times)
}

fn assert_same(line: &Line, parts: u64) {
    let (generator, interpreter) = both(line, parts);
    assert_eq!(generator.len() as u64, parts);
    assert_eq!(interpreter, generator);
}

/// Empty moves 2|i − j| s + 1 s, holding moves 3 s.
fn distance(i: usize, j: usize, holding: bool) -> f64 {
    if holding {
        3.0
    } else {
        1.0 + 2.0 * i.abs_diff(j) as f64
    }
}

#[test]
fn one_machine_bound_by_the_robot() {
    assert_same(&Line::new(&[0.5], 1.0, 1.0, &[], distance), 100);
}

#[test]
fn one_machine_bound_by_the_machine() {
    assert_same(&Line::new(&[600.0], 1.0, 1.5, &[], distance), 100);
}

#[test]
fn two_machines_bound_by_the_robot() {
    assert_same(&Line::new(&[2.0, 3.0], 1.0, 1.0, &[], distance), 200);
}

#[test]
fn two_machines_bound_by_the_first() {
    assert_same(&Line::new(&[620.0, 450.0], 2.0, 2.5, &[], distance), 200);
}

#[test]
fn three_machines_with_a_start_signal() {
    assert_same(
        &Line::new(&[40.0, 90.0, 30.0], 1.0, 1.0, &[2], distance),
        300,
    );
}

#[test]
fn five_machines_bound_by_the_middle_one() {
    let tooling = [120.0, 150.0, 400.0, 90.0, 200.0];
    assert_same(&Line::new(&tooling, 2.0, 2.5, &[3], distance), 300);
}

#[test]
fn five_machines_bound_by_the_robot() {
    let tooling = [5.0, 7.0, 3.0, 9.0, 4.0];
    assert_same(&Line::new(&tooling, 1.0, 1.0, &[], distance), 300);
}

#[test]
fn eight_machines_with_asymmetric_moves() {
    let tooling = [30.0, 55.0, 20.0, 80.0, 65.0, 10.0, 45.0, 70.0];
    // Moves differ by direction and between empty and holding.
    let tau = |i: usize, j: usize, h: bool| {
        0.7 * i.abs_diff(j) as f64 + if j > i { 0.3 } else { 0.5 } + if h { 0.9 } else { 0.0 }
    };
    assert_same(&Line::new(&tooling, 1.2, 1.7, &[1, 5], tau), 400);
}

#[test]
fn eight_machines_bound_by_the_robot_with_zero_times() {
    // Zero tooling and zero move times: a device that finishes at the
    // instant it is loaded must be seen before the robot decides.
    let tooling = [0.0, 1.0, 0.0, 2.0, 0.0, 1.0, 0.0, 3.0];
    let tau = |i: usize, j: usize, _| if (i + j).is_multiple_of(3) { 0.0 } else { 1.0 };
    assert_same(&Line::new(&tooling, 0.0, 0.5, &[4], tau), 300);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_lines_agree(
        machines in 1usize..=6,
        tooling in prop::collection::vec(prop_oneof![Just(0.0), 0.0f64..50.0], 6),
        signal in prop::collection::vec(any::<bool>(), 8),
        pickup in 0.0f64..3.0,
        place in 0.0f64..3.0,
        moves in prop::collection::vec(prop_oneof![Just(0.0), 0.0f64..10.0], 8 * 8 * 2),
    ) {
        let signals: Vec<usize> = (1..=machines).filter(|&j| signal[j]).collect();
        let line = Line::new(&tooling[..machines], pickup, place, &signals, |i, j, h| {
            moves[(i * 8 + j) * 2 + usize::from(h)]
        });
        let (generator, interpreter) = both(&line, 60);
        prop_assert_eq!(interpreter, generator);
    }
}
