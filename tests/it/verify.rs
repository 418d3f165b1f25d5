//! Verification (`torpl check` with a cell) against the paper's program and
//! against the simulator: every Failure a timed run can meet is a reachable
//! state that verification reports.

use proptest::prelude::*;
use torpl::cell::ring::ring_cell_text;
use torpl::check::LineNames;
use torpl::diag::{Code, FileId, Span};
use torpl::interp::{self, Ending};
use torpl::line::Stop;
use torpl::plan::estimate::CellMoveTimes;
use torpl::verify::{Budget, verify, verify_every_order};

fn verify_text(text: &str, cell: &torpl::cell::Cell) -> torpl::verify::Verification {
    let parsed = torpl::syntax::parse(FileId(0), text);
    assert!(parsed.diagnostics.is_empty(), "{:?}", parsed.diagnostics);
    let names = torpl::check::check(FileId(0), &parsed.program, Some(&LineNames::from(cell)));
    assert!(names.is_empty(), "{names:?}");
    verify(FileId(0), text, &parsed.program, cell, Budget::default())
}

fn five_machine() -> torpl::cell::Cell {
    let text = std::fs::read_to_string("programs/five-machine/five-machine.cell.toml")
        .expect("the example cell");
    torpl::cell::parse(FileId(1), &text).expect("a valid cell")
}

const PAPER_LOOP: &str = "\
MOVE EMPTY FROM parking TO M[0]
LOOP
  FOR i = 0 TO N
    IF M[i] EQ READY AND M[i+1] EQ FREE THEN
      MOVE EMPTY TO M[i]
      PICKUP blank AT M[i]
      MOVE HOLDING blank TO M[i+1]
      PLACE blank ON M[i+1]
      START M[i+1]
    END IF
  END FOR
END LOOP
";

#[test]
fn the_papers_loop_is_proved_safe_on_the_five_machine_line() {
    let v = verify_text(PAPER_LOOP, &five_machine());
    assert!(v.complete);
    assert!(v.diagnostics.is_empty(), "{:?}", v.diagnostics);
    assert!(
        v.states > 100,
        "the search explored the line: {} states",
        v.states
    );
}

#[test]
fn the_papers_typo_is_rejected_at_its_place_on_the_five_machine_line() {
    let typo = PAPER_LOOP.replace("PLACE blank ON M[i+1]", "PLACE blank ON M[i]");
    let v = verify_text(&typo, &five_machine());
    let at = typo.find("PLACE blank ON M[i]").expect("the typo") as u32;
    let d = &v.diagnostics[0];
    assert_eq!(d.code, Code::E2003);
    assert_eq!(d.loc.span.start, at);
    assert!(d.message.contains("the robot is at `saw`"), "{}", d.message);
    // The trace: the move to the feeder, the pickup, the move to the saw.
    assert!(d.notes.len() >= 4, "{:?}", d.notes);
}

#[test]
fn the_unguarded_loop_fails_with_traces_on_the_five_machine_line() {
    let unguarded = "\
MOVE EMPTY FROM parking TO M[0]
LOOP
  FOR i = 0 TO N
    PICK-AND-PLACE blank FROM M[i] TO M[i+1]
  END FOR
END LOOP
";
    let v = verify_text(unguarded, &five_machine());
    assert!(!v.diagnostics.is_empty());
    assert!(
        v.diagnostics
            .iter()
            .all(|d| matches!(d.code, Code::E3001 | Code::E3002) && d.notes.len() >= 2),
        "{:?}",
        v.diagnostics
    );
}

#[test]
fn a_tiny_budget_ends_the_search_with_a_warning() {
    let v = verify(
        FileId(0),
        PAPER_LOOP,
        &torpl::syntax::parse(FileId(0), PAPER_LOOP).program,
        &five_machine(),
        Budget {
            states: 50,
            ..Budget::default()
        },
    );
    assert!(!v.complete);
    assert_eq!(v.diagnostics.last().map(|d| d.code), Some(Code::W0010));
}

/// The (code, span) of every diagnostic, sorted: what two searches must agree on.
fn found(v: &torpl::verify::Verification) -> Vec<(Code, Span)> {
    let mut found: Vec<(Code, Span)> = v.diagnostics.iter().map(|d| (d.code, d.loc.span)).collect();
    found.sort_by_key(|&(c, s)| (c.as_str(), s.start, s.end));
    found
}

/// The partial-order reduction lets a device finish before the robot's
/// transition only if that transition reads it. Here the error needs one
/// order of two completions: M2 finishes while the robot moves back to the
/// feeder, and M1 does not. The robot's transition at the end of the move
/// reads M1 first, then M2: a reduction that branched on the first device
/// read only, or that put off every completion while the robot is busy,
/// would prove this program safe (and report E3008 instead).
#[test]
fn an_error_that_needs_one_order_of_two_completions_is_found() {
    let cell = torpl::cell::parse(FileId(1), &ring_cell_text("two", &[30.0, 40.0], &[]))
        .expect("a valid cell");
    let text = "\
MOVE EMPTY FROM parking TO M[0]
PICK-AND-PLACE part FROM M[0] TO M[1]
PICK-AND-PLACE part FROM M[0] TO M[2]
MOVE EMPTY TO M[0]
IF M[1] EQ WORKING THEN
  IF M[2] EQ READY THEN
    PICKUP part AT M[2]
  END IF
END IF
";
    let v = verify_text(text, &cell);
    assert!(v.complete);
    let at = text.find("PICKUP part AT M[2]").expect("the PICKUP") as u32;
    let codes: Vec<(Code, u32)> = v
        .diagnostics
        .iter()
        .map(|d| (d.code, d.loc.span.start))
        .collect();
    assert_eq!(codes, [(Code::E2003, at)], "{:?}", v.diagnostics);
    // The shortest run: M2 finishes, M1 never does.
    let notes = v.diagnostics[0].notes.join("\n");
    assert!(notes.contains("`M2` finishes tooling"), "{notes}");
    assert!(!notes.contains("`M1` finishes tooling"), "{notes}");
    let parsed = torpl::syntax::parse(FileId(0), text);
    let every = verify_every_order(FileId(0), text, &parsed.program, &cell, Budget::default());
    assert_eq!(found(&v), found(&every));
    assert_eq!(v.diagnostics[0].notes, every.diagnostics[0].notes);
}

#[test]
fn the_reduction_proves_the_papers_loop_in_fewer_states() {
    let cell = five_machine();
    let v = verify_text(PAPER_LOOP, &cell);
    let parsed = torpl::syntax::parse(FileId(0), PAPER_LOOP);
    let every = verify_every_order(
        FileId(0),
        PAPER_LOOP,
        &parsed.program,
        &cell,
        Budget::default(),
    );
    assert!(v.complete && every.complete);
    assert!(v.diagnostics.is_empty() && every.diagnostics.is_empty());
    assert!(
        v.states * 4 < every.states * 3,
        "reduced {} states, every order {}",
        v.states,
        every.states
    );
}

/// A small random program: statements over device indices 0..=F and the
/// program's only part type.
fn statement(f: i64) -> impl Strategy<Value = String> {
    let dev = 0..=f;
    prop_oneof![
        dev.clone().prop_map(|k| format!("MOVE EMPTY TO M[{k}]")),
        dev.clone()
            .prop_map(|k| format!("MOVE HOLDING part TO M[{k}]")),
        dev.clone().prop_map(|k| format!("PICKUP part AT M[{k}]")),
        dev.clone().prop_map(|k| format!("PLACE part ON M[{k}]")),
        dev.clone()
            .prop_map(move |k| format!("PICK-AND-PLACE part FROM M[{k}] TO M[{}]", (k + 1).min(f))),
        (dev.clone(), 0..3usize)
            .prop_map(|(k, s)| format!("WAIT FOR M[{k}] EQ {}", ["FREE", "READY", "WORKING"][s])),
        (dev.clone(), dev.clone()).prop_map(|(k, j)| format!(
            "WAIT FOR M[{k}] EQ READY\nPICK-AND-PLACE part FROM M[{k}] TO M[{j}]"
        )),
        (dev.clone(), 0..3usize, dev).prop_map(move |(k, s, j)| format!(
            "IF M[{k}] EQ {} THEN\n  PICK-AND-PLACE part FROM M[{j}] TO M[{}]\nEND IF",
            ["FREE", "READY", "WORKING"][s],
            (j + 1).min(f)
        )),
    ]
}

fn program_and_line() -> impl Strategy<Value = (String, Vec<f64>)> {
    (1usize..=3)
        .prop_flat_map(|machines| {
            let f = machines as i64 + 1;
            (
                prop::collection::vec(statement(f), 1..8),
                any::<bool>(),
                prop::collection::vec(prop_oneof![Just(0.001), 0.5f64..30.0], machines),
            )
        })
        .prop_map(|(stmts, looped, tooling)| {
            let body = stmts.join("\n");
            let text = if looped {
                format!("LOOP\n{body}\nEND LOOP\n")
            } else {
                format!("{body}\n")
            };
            (text, tooling)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Verification covers every timing, so a Failure (or any program error
    /// but a timeout) that a timed run meets is one that verification reports,
    /// at the same statement with the same code.
    #[test]
    fn every_error_a_run_meets_is_reported_by_verification((text, tooling) in program_and_line()) {
        let cell = torpl::cell::parse(FileId(1), &ring_cell_text("random", &tooling, &[]))
            .expect("a valid cell");
        let parsed = torpl::syntax::parse(FileId(0), &text);
        prop_assume!(parsed.diagnostics.is_empty());
        let moves = CellMoveTimes::new(&cell);
        let interp = interp::interpreter(FileId(0), &parsed.program, &cell, &moves, cell.motion.criterion)
            .expect("the program compiles");
        let out = interp::run(interp, &interp::line_spec(&cell), Stop::Horizon(2000.0), ())
            .expect("a valid line");
        let v = verify(FileId(0), &text, &parsed.program, &cell, Budget::default());
        prop_assert!(v.complete);
        if let Ending::Error(d) = &out.ending {
            let found: Vec<(Code, Span)> = v.diagnostics.iter().map(|d| (d.code, d.loc.span)).collect();
            prop_assert!(
                found.contains(&(d.code, d.loc.span)),
                "the run met {} at {:?}: {}\nverification found {:?}\n{}",
                d.code.as_str(), d.loc.span, d.message, found, text
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// The partial-order reduction is sound: on random programs and lines it
    /// finds every error the search over every order of completions finds,
    /// with the same code at the same statement (and no other), deadlocks
    /// and a program that never delivers included; each error with the same
    /// trace.
    #[test]
    fn the_reduced_search_finds_what_every_order_finds((text, tooling) in program_and_line()) {
        let cell = torpl::cell::parse(FileId(1), &ring_cell_text("random", &tooling, &[]))
            .expect("a valid cell");
        let parsed = torpl::syntax::parse(FileId(0), &text);
        prop_assume!(parsed.diagnostics.is_empty());
        let v = verify(FileId(0), &text, &parsed.program, &cell, Budget::default());
        let every = verify_every_order(FileId(0), &text, &parsed.program, &cell, Budget::default());
        prop_assert!(v.complete && every.complete);
        prop_assert_eq!(found(&v), found(&every), "{}", text);
        prop_assert!(v.states <= every.states);
        // And each error comes with the same (shortest) run, in the same order.
        let shown = |v: &torpl::verify::Verification| {
            v.diagnostics
                .iter()
                .filter(|d| d.code != Code::E3008)
                .map(|d| (d.code, d.loc.span, d.message.clone(), d.notes.clone()))
                .collect::<Vec<_>>()
        };
        prop_assert_eq!(shown(&v), shown(&every), "{}", text);
    }
}
