//! Verification of a program against its line, for every timing (TORPL.md
//! section 4): the states that the program, the robot and the devices can
//! reach, explored breadth-first, with every WORKING device free to finish at
//! any moment, and every WAIT with a TIMEOUT free to time out at any moment
//! while its condition does not hold.
//!
//! The transitions are the interpreter's own ([`crate::interp::machine`]):
//! the robot's internal transition (an operation ends, the program runs to
//! its next operation or wait) and its external transition on a device's
//! completion, which drive the devices' transition functions (eq. 15-21)
//! through the robot's view of the line. Time is taken out of the states
//! ([`RobotState::forget_time`]): two states that differ only in when things
//! happen are one. So whatever `torpl run` can meet with some tooling and move
//! times, a Failure, a wrong effector state, a PICKUP or PLACE away from the
//! robot, a deadlock, is a reachable state here, and the first one found of
//! each kind comes with the shortest trace that reaches it.
//!
//! # The partial-order reduction
//!
//! The search that decides does not try every order of the devices'
//! completions: a device's finishing matters to the robot only when the
//! robot looks at that device. While the robot is Busy (or about to run, with
//! every LOOP pass having made progress), its next transition reads some
//! devices (a condition, a START, the device of the operation that ends; the
//! interpreter records them, [`RobotState::watch_devices`]) and nothing else
//! that a completion changes. So the search lets a working device finish
//! before that transition only if the transition reads it, and in the order
//! it reads them: it branches on the first device read (finished or not),
//! then, where that device stays WORKING, on the next one, and so on. A
//! device set aside this way (its *sleep set*) stays WORKING until the robot's
//! transition; one the transition does not read finishes later, when some
//! transition reads it, or never, if none does.
//!
//! Soundness: let a run of the full model finish a set X of devices and then
//! take the robot's transition. Follow the reads of that transition: the
//! reduced search branches exactly on the read devices of X, in the order
//! read, so it reaches the state where just those (Y) have finished, and there
//! the robot's transition reads the same values, runs the same statements and
//! ends the same way, with the same error if it errs. The devices of X \ Y,
//! unread and untouched, finish afterwards with the same result, because a
//! completion while the robot is Busy changes only that device (a Busy
//! robot's LOOP marks are dead, [`RobotState::forget_time`]): so the full
//! run's state is the reduced search's plus finishes still to come, and the
//! argument goes on from there. Where it cannot (the robot's transition ends
//! waiting, so an earlier completion would not wake it, or about to run
//! again, after a START of a machine with zero tooling time; or a LOOP pass
//! that made no progress would see any completion), the search branches on
//! every working device, as the full model does. After a HALT it lets no
//! device finish: nothing the robot does follows, so nothing is to be found. The full model's states are thus
//! reduced states with some finishes deferred; a deadlock has none deferred
//! (a deferred one would be WORKING), so every error the robot's transition
//! meets, every delivery and every deadlock of the full model is met in the
//! reduced search, with the same code at the same statement. A state is
//! explored again only if it comes back with a sleep set that is not a
//! superset of the one it was explored with, then with their intersection.
//!
//! The reduced search's runs are runs of the full model, but not always the
//! shortest: when it finds an error, the full breadth-first search runs
//! again, until it has found each of them, so that every error comes with
//! the shortest run, the one the full model finds first.
//!
//! A state budget bounds the search; past it, it reports what it found and
//! warns (W0010) that the program is not proved safe. Where it stops depends
//! on the input alone; a wall-clock limit is only a safety net, with its own
//! warning (W0011).

use crate::cell::Cell;
use crate::devs::Atomic;
use crate::diag::{Code, Diagnostic, FileId, Span};
use crate::interp::{self, Interpreter, Phase, RobotState};
use crate::line::{DeviceEvent, DeviceState, RobotInput};
use crate::plan::estimate::CellMoveTimes;
use crate::syntax::Program;
use rustc_hash::{FxHashMap, FxHashSet};
use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How far the search may go.
#[derive(Clone, Debug)]
pub struct Budget {
    /// Distinct states stored.
    pub states: usize,
    pub time: Duration,
    /// Set by another thread to stop the search (a language server's newer
    /// text): looked at with the time, every 4096 states.
    pub cancel: Option<Arc<AtomicBool>>,
}

impl Default for Budget {
    /// Two million states (a few hundred MB at most) decide; 60 s of wall
    /// time is only a safety net, which the state budget meets first on
    /// any machine: a verdict depends on the input, not on the machine's load.
    fn default() -> Self {
        Budget {
            states: 2_000_000,
            time: Duration::from_secs(60),
            cancel: None,
        }
    }
}

/// How often (in states taken from the queue) the search looks at the clock.
const CLOCK_EVERY: usize = 1024;

/// What the search found.
#[derive(Clone, Debug, Default)]
pub struct Verification {
    pub diagnostics: Vec<Diagnostic>,
    /// Distinct states reached by the reduced search.
    pub states: usize,
    /// Transitions it took.
    pub transitions: usize,
    /// True when every reachable state was explored.
    pub complete: bool,
}

/// Why the search stopped before it explored every reachable state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stopped {
    /// At the state budget: a verdict of the input alone.
    States,
    /// At the wall-clock safety net.
    Clock,
}

/// One transition: the robot's internal one, or device j finishing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Step {
    Robot,
    Finish(u32),
}

/// Where a state came from.
#[derive(Clone, Copy, Debug)]
struct Node {
    parent: u32,
    step: Step,
}

/// Which search.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    /// The partial-order reduction (module doc): decides.
    Reduced,
    /// Every order of every completion: the shortest traces.
    Every,
}

/// A state to explore, with the devices it must not let finish (sorted).
struct Entry {
    id: u32,
    state: Box<RobotState>,
    asleep: Vec<u32>,
}

/// How one search ended.
struct Explored {
    stopped: Option<Stopped>,
    delivered: bool,
    transitions: usize,
}

struct Search<'a> {
    interp: &'a Interpreter<&'a CellMoveTimes>,
    text: &'a str,
    file: FileId,
    /// The output device.
    output: usize,
    nodes: Vec<Node>,
    /// Every state stored, by its packed key ([`pack`]).
    seen: FxHashMap<Box<[u8]>, u32>,
    /// Scratch: a state's key as numbers, and packed.
    words: Vec<u32>,
    packed: Vec<u8>,
    /// The sleep set a state was last explored with, where it is not empty.
    asleep: FxHashMap<u32, Vec<u32>>,
    /// One diagnostic per (code, span), the first (shortest) found.
    found: FxHashMap<(Code, Span), Diagnostic>,
    order: Vec<(Code, Span)>,
}

/// Everything `torpl check` reports for one parsed file beyond its syntax
/// errors: names and indices, warnings (for a file that parses), the
/// effector's state over every control path, and with a cell, verification.
///
/// With a cell and a complete search, verification decides: an effector
/// diagnostic of the dataflow analysis stays only where verification found
/// the same error, to which it adds its explanation of the paths (which
/// branch brings which state); without one, the analysis's findings stand.
pub fn check_file(
    file: FileId,
    text: &str,
    parse: &crate::syntax::Parse,
    cell: Option<&Cell>,
    budget: Budget,
) -> Vec<Diagnostic> {
    use crate::check::{self, LineNames};
    let program = &parse.program;
    let names = cell.map(LineNames::from);
    let mut out = check::check(file, program, names.as_ref());
    if parse.has_errors() {
        return out;
    }
    out.extend(check::lints::lint(file, program, cell));
    let effector = check::effector::check_effector(file, program);
    let named = !out.iter().any(Diagnostic::is_error);
    match cell {
        Some(cell) if named => {
            let v = verify(file, text, program, cell, budget);
            let mut found = v.diagnostics;
            if v.complete {
                for d in &mut found {
                    let why = effector
                        .iter()
                        .find(|e| e.code == d.code && e.loc.span == d.loc.span);
                    if let Some(e) = why {
                        d.labels.extend(e.labels.iter().cloned());
                    }
                }
            } else {
                found.extend(effector);
            }
            out.extend(found);
        }
        _ => out.extend(effector),
    }
    out
}

/// Verifies `program` (which passed the name checks against `cell`) on
/// `cell`'s line; `text` is the program's source, for the traces.
pub fn verify(
    file: FileId,
    text: &str,
    program: &Program,
    cell: &Cell,
    budget: Budget,
) -> Verification {
    search(file, text, program, cell, budget, Mode::Reduced)
}

/// [`verify`] without the partial-order reduction: every order of every
/// completion, the search the reduction must agree with (for tests).
pub fn verify_every_order(
    file: FileId,
    text: &str,
    program: &Program,
    cell: &Cell,
    budget: Budget,
) -> Verification {
    search(file, text, program, cell, budget, Mode::Every)
}

fn search(
    file: FileId,
    text: &str,
    program: &Program,
    cell: &Cell,
    budget: Budget,
    mode: Mode,
) -> Verification {
    let moves = CellMoveTimes::new(cell);
    let interp = match interp::interpreter(file, program, cell, &moves, cell.motion.criterion) {
        Ok(i) => i,
        Err(d) => {
            return Verification {
                diagnostics: vec![*d],
                ..Verification::default()
            };
        }
    };
    let output = cell.devices.len() - 1;
    let started = Instant::now();
    let mut search = Search::new(&interp, text, file, output);
    let explored = search.explore(mode, &budget, started, None);
    let mut diagnostics: Vec<Diagnostic> = if mode == Mode::Reduced && !search.order.is_empty() {
        // The shortest traces: the full search, until it has met every
        // error the reduced one found (it meets no other if that one was
        // complete; if it was not, what the reduced search found is what is
        // reported). Where the full search stops first, the reduced search's
        // trace, a run of the model too, stands.
        let keys: FxHashSet<(Code, Span)> = search.order.iter().copied().collect();
        let mut every = Search::new(&interp, text, file, output);
        every.explore(Mode::Every, &budget, started, Some(&keys));
        let mut out: Vec<Diagnostic> = every
            .order
            .iter()
            .filter(|k| keys.contains(k))
            .filter_map(|k| every.found.remove(k))
            .collect();
        out.extend(
            search
                .order
                .iter()
                .filter(|k| !every.order.contains(k))
                .filter_map(|k| search.found.remove(k)),
        );
        out
    } else {
        search
            .order
            .iter()
            .filter_map(|k| search.found.remove(k))
            .collect()
    };
    let complete = explored.stopped.is_none();
    if complete && !explored.delivered && diagnostics.is_empty() {
        let span = program.name.as_ref().map_or(Span::new(0, 0), |n| n.span);
        diagnostics.push(
            Diagnostic::new(
                Code::E3008,
                file,
                span,
                "no run of this program delivers a part to the output".to_string(),
            )
            .note(format!(
                "explored all {} states the program and the line can reach",
                search.nodes.len()
            )),
        );
    }
    if let Some(why) = explored.stopped {
        let span = program.name.as_ref().map_or(Span::new(0, 0), |n| n.span);
        let d = match why {
            Stopped::States => Diagnostic::new(
                Code::W0010,
                file,
                span,
                format!(
                    "verification stopped at its budget of {} states: the program is not proved safe",
                    budget.states
                ),
            )
            .help("raise the budget with `--max-states`, or accept the program unproved with `--allow-unproved`"),
            Stopped::Clock => Diagnostic::new(
                Code::W0011,
                file,
                span,
                format!(
                    "verification stopped at its time limit of {} s, after {} states: the program is not proved safe",
                    budget.time.as_secs_f64(),
                    search.nodes.len()
                ),
            )
            .help("raise the limit with `--max-seconds`, or accept the program unproved with `--allow-unproved`"),
        };
        diagnostics.push(
            d.note("what is reported above holds; states beyond the budget were not explored"),
        );
    }
    Verification {
        diagnostics,
        states: search.nodes.len(),
        transitions: explored.transitions,
        complete,
    }
}

/// A state's key ([`RobotState::key`]) packed for storing: each number plus
/// one (so that a `None`'s `u32::MAX` is 0) in LEB128, seven bits a byte.
/// Almost all of them (states, positions, statements, indices) are below
/// 128: a byte each, a quarter of the words. Equal keys pack equal, and
/// unequal ones unequal (each number's bytes end where the high bit is
/// clear).
fn pack(words: &[u32], out: &mut Vec<u8>) {
    out.clear();
    for &w in words {
        let mut v = w.wrapping_add(1);
        while v >= 0x80 {
            out.push(v as u8 | 0x80);
            v >>= 7;
        }
        out.push(v as u8);
    }
}

/// Whether sorted `a` is a subset of sorted `b`.
fn subset(a: &[u32], b: &[u32]) -> bool {
    a.iter().all(|x| b.binary_search(x).is_ok())
}

impl<'a> Search<'a> {
    fn new(
        interp: &'a Interpreter<&'a CellMoveTimes>,
        text: &'a str,
        file: FileId,
        output: usize,
    ) -> Self {
        Search {
            interp,
            text,
            file,
            output,
            nodes: Vec::new(),
            seen: FxHashMap::default(),
            words: Vec::new(),
            packed: Vec::new(),
            asleep: FxHashMap::default(),
            found: FxHashMap::default(),
            order: Vec::new(),
        }
    }

    /// Breadth-first from the initial state, in `mode`, until every state
    /// is explored, the budget ends, or every error of `until` is found.
    fn explore(
        &mut self,
        mode: Mode,
        budget: &Budget,
        started: Instant,
        until: Option<&FxHashSet<(Code, Span)>>,
    ) -> Explored {
        let mut start = self.interp.initial_state();
        start.forget_time();
        self.add(&start, u32::MAX, Step::Robot, Vec::new());
        let mut queue = VecDeque::from([Entry {
            id: 0,
            state: start,
            asleep: Vec::new(),
        }]);
        let mut delivered = false;
        let mut transitions = 0usize;
        let mut stopped = None;
        let mut popped = 0usize;
        let mut reads = Vec::new();
        let mut candidates: Vec<u32> = Vec::new();
        while let Some(Entry {
            id,
            state: s,
            asleep,
        }) = queue.pop_front()
        {
            popped += 1;
            if until.is_some_and(|keys| keys.iter().all(|k| self.found.contains_key(k))) {
                break;
            }
            if self.nodes.len() >= budget.states {
                stopped = Some(Stopped::States);
                break;
            }
            // A cancelled search (the editor's text changed) is stopped like one
            // out of time; its caller drops the result.
            if popped.is_multiple_of(CLOCK_EVERY)
                && (started.elapsed() > budget.time
                    || budget
                        .cancel
                        .as_ref()
                        .is_some_and(|c| c.load(Ordering::Relaxed)))
            {
                stopped = Some(Stopped::Clock);
                break;
            }
            let working = |j: &u32| s.view.state(*j as usize) == DeviceState::Working;
            let devices = s.view.len() as u32;
            // A WAIT with a TIMEOUT may time out at any moment while its
            // condition does not hold: for some timing, every device it waits
            // for takes longer than that. Its internal transition is the timeout.
            let times_out = s.phase == Phase::Waiting && self.interp.wait_timeout(s.pc).is_some();
            let robot = matches!(s.phase, Phase::Busy | Phase::Run) || times_out;
            // The robot's transition first: which devices it reads says which
            // completions the reduced search lets happen before it.
            candidates.clear();
            let after = robot.then(|| {
                let op = s.pending_op();
                let mut t = s.clone();
                if mode == Mode::Reduced {
                    t.watch_devices(std::mem::take(&mut reads));
                }
                self.interp.delta_int(&mut t);
                reads = t.watched_devices();
                (op, t)
            });
            match (&after, mode) {
                (Some((_, t)), Mode::Reduced) => {
                    // The transition depends on the devices it read, and on
                    // nothing else a completion changes, unless a LOOP pass
                    // without progress would see one.
                    let exact = s.phase == Phase::Busy
                        || (s.phase == Phase::Run && s.every_pass_progressed());
                    // A completion it does not read can come after it,
                    // unless it ends waiting (a completion would wake it).
                    let defers =
                        t.error.is_some() || matches!(t.phase, Phase::Busy | Phase::Halted);
                    if exact {
                        candidates.extend(reads.iter().copied().filter(working));
                    }
                    if !exact || !defers {
                        for j in (0..devices).filter(working) {
                            if !candidates.contains(&j) {
                                candidates.push(j);
                            }
                        }
                    }
                }
                // After a HALT nothing the robot does follows: nothing to
                // find in the completions.
                (None, Mode::Reduced) if s.phase == Phase::Halted => {}
                _ => candidates.extend((0..devices).filter(working)),
            }
            for (i, &j) in candidates.iter().enumerate() {
                if asleep.binary_search(&j).is_ok() {
                    continue;
                }
                let mut t = s.clone();
                self.interp
                    .delta_ext(&mut t, 0.0, &RobotInput::Ready(j as usize));
                t.forget_time();
                transitions += 1;
                let sleep = if mode == Mode::Reduced && i > 0 {
                    let mut z = asleep.clone();
                    z.extend_from_slice(&candidates[..i]);
                    z.sort_unstable();
                    z.dedup();
                    z
                } else {
                    asleep.clone()
                };
                if let Some((next, asleep)) = self.add(&t, id, Step::Finish(j), sleep) {
                    queue.push_back(Entry {
                        id: next,
                        state: t,
                        asleep,
                    });
                }
            }
            if let Some((op, mut t)) = after {
                transitions += 1;
                if let Some(e) = &t.error {
                    let d = (*e.diagnostic).clone();
                    self.report(d, id, Step::Robot);
                    continue;
                }
                if op.is_some_and(|o| o.event == DeviceEvent::Place && o.device == self.output) {
                    delivered = true;
                }
                t.forget_time();
                if let Some((next, asleep)) = self.add(&t, id, Step::Robot, Vec::new()) {
                    queue.push_back(Entry {
                        id: next,
                        state: t,
                        asleep,
                    });
                }
            } else if candidates.is_empty() && matches!(s.phase, Phase::Blocked | Phase::Waiting) {
                let span = self.interp.statement_span(s.pc);
                let d = Diagnostic::new(
                    Code::E3005,
                    self.file,
                    span,
                    "deadlock: the robot can wait here for ever".to_string(),
                )
                .primary("no device is working, so nothing can change");
                self.report_at(d, id);
            }
        }
        Explored {
            stopped,
            delivered,
            transitions,
        }
    }

    /// Records state `s`, reached from `parent` by `step`, to be explored
    /// with sleep set `asleep`: its id and the sleep set to explore it with,
    /// if it is new or comes back with a sleep set that is not a superset of
    /// the one it was explored with.
    fn add(
        &mut self,
        s: &RobotState,
        parent: u32,
        step: Step,
        asleep: Vec<u32>,
    ) -> Option<(u32, Vec<u32>)> {
        self.words.clear();
        s.key(&mut self.words);
        pack(&self.words, &mut self.packed);
        if let Some(&id) = self.seen.get(self.packed.as_slice()) {
            let before = self.asleep.get(&id)?;
            if subset(before, &asleep) {
                return None;
            }
            let both: Vec<u32> = before
                .iter()
                .copied()
                .filter(|j| asleep.binary_search(j).is_ok())
                .collect();
            if both.is_empty() {
                self.asleep.remove(&id);
            } else {
                self.asleep.insert(id, both.clone());
            }
            return Some((id, both));
        }
        let id = self.nodes.len() as u32;
        self.seen.insert(self.packed.clone().into_boxed_slice(), id);
        self.nodes.push(Node { parent, step });
        if !asleep.is_empty() {
            self.asleep.insert(id, asleep.clone());
        }
        Some((id, asleep))
    }

    /// The steps from the start to state `id`.
    fn path(&self, mut id: u32) -> Vec<Step> {
        let mut steps = Vec::new();
        while id != 0 {
            let n = self.nodes[id as usize];
            steps.push(n.step);
            id = n.parent;
        }
        steps.reverse();
        steps
    }

    /// A problem met by taking `last` from state `id`.
    fn report(&mut self, d: Diagnostic, id: u32, last: Step) {
        let key = (d.code, d.loc.span);
        if self.found.contains_key(&key) {
            return;
        }
        let mut steps = self.path(id);
        steps.push(last);
        let d = self.with_trace(d, &steps);
        self.order.push(key);
        self.found.insert(key, d);
    }

    /// A problem in state `id` itself.
    fn report_at(&mut self, d: Diagnostic, id: u32) {
        let key = (d.code, d.loc.span);
        if self.found.contains_key(&key) {
            return;
        }
        let steps = self.path(id);
        let d = self.with_trace(d, &steps);
        self.order.push(key);
        self.found.insert(key, d);
    }

    /// Replays `steps` from the start and adds one note per step that
    /// changes something (a robot operation ending, a device finishing).
    fn with_trace(&self, d: Diagnostic, steps: &[Step]) -> Diagnostic {
        let mut d =
            d.note("a run reaches this with some tooling and move times; the shortest such run:");
        let mut s = self.interp.initial_state();
        let mut k = 0;
        let mut last_op = None;
        for &step in steps {
            let what = match step {
                Step::Finish(j) => {
                    self.interp
                        .delta_ext(&mut s, 0.0, &RobotInput::Ready(j as usize));
                    Some(format!("`{}` finishes tooling", self.position(j)))
                }
                Step::Robot => {
                    last_op = s.pending_span();
                    let what = match (s.phase, s.pending_span(), s.pending_output()) {
                        (Phase::Busy, Some(span), Some(out)) => Some(format!(
                            "{}: {}",
                            self.statement(span),
                            self.operation(&out)
                        )),
                        _ => None,
                    };
                    self.interp.delta_int(&mut s);
                    what
                }
            };
            if let Some(e) = &s.error {
                // The step ended in the error: the operation itself failed,
                // or it ended and the next statement could not go on.
                let at = e.diagnostic.loc.span;
                match what {
                    Some(what) if s.pending_span().is_none() && Some(at) == last_op => {
                        d = d.note(format!("{}. {what}: the error above", k + 1));
                    }
                    Some(what) => {
                        let now = self.describe_parts(&e.at.devices, e.at.position, e.at.hand);
                        d = d.note(format!("{}. {what}; now {now}", k + 1));
                        d = d.note(format!(
                            "{}. {}: the error above",
                            k + 2,
                            self.statement(at)
                        ));
                    }
                    None => {
                        d = d.note(format!(
                            "{}. {}: the error above",
                            k + 1,
                            self.statement(at)
                        ));
                    }
                }
                break;
            }
            let Some(what) = what else { continue };
            k += 1;
            d = d.note(format!("{k}. {what}; now {}", self.describe(&s)));
        }
        d
    }

    /// What a robot operation does, in words.
    fn operation(&self, out: &crate::line::RobotOutput) -> String {
        let mut parts = Vec::new();
        if let Some(m) = out.moved {
            let how = if m.holding { "holding" } else { "empty" };
            parts.push(format!(
                "moves {how} from {} to {}",
                self.position(m.from as u32),
                self.position(m.to as u32)
            ));
        }
        if let Some(op) = out.op {
            let device = self.position(op.device as u32);
            parts.push(match op.event {
                DeviceEvent::Pickup => format!("picks up at {device}"),
                DeviceEvent::Place => format!("places on {device}"),
                DeviceEvent::Start => format!("starts {device}"),
            });
        }
        format!("the robot {}", parts.join(" and "))
    }

    fn position(&self, j: u32) -> &str {
        interp::name(self.interp.names().0, j as usize)
    }

    /// `line L `text``, the statement at `span`.
    fn statement(&self, span: Span) -> String {
        let start = (span.start as usize).min(self.text.len());
        let end = (span.end as usize).clamp(start, self.text.len());
        let line = self.text[..start].matches('\n').count() + 1;
        let first = self.text[start..end].lines().next().unwrap_or("").trim();
        let shown: String = first.chars().take(60).collect();
        format!("line {line} `{shown}`")
    }

    /// The devices' and the robot's states.
    fn describe(&self, s: &RobotState) -> String {
        let at = s.snapshot(0.0);
        self.describe_parts(&at.devices, at.position, at.hand)
    }

    fn describe_parts(&self, states: &[DeviceState], position: u32, held: Option<u32>) -> String {
        let (positions, parts) = self.interp.names();
        let hand = match held {
            None => "empty".to_string(),
            Some(p) => format!("holding {}", interp::name(parts, p as usize)),
        };
        format!(
            "{}; robot at {}, {hand}",
            interp::device_states(states, positions),
            interp::name(positions, position as usize)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::pack;

    /// Reads packed numbers back.
    fn unpack(bytes: &[u8]) -> Vec<u32> {
        let mut out = Vec::new();
        let (mut v, mut shift) = (0u32, 0);
        for &b in bytes {
            v |= u32::from(b & 0x7f) << shift;
            shift += 7;
            if b & 0x80 == 0 {
                out.push(v.wrapping_sub(1));
                (v, shift) = (0, 0);
            }
        }
        out
    }

    #[test]
    fn packed_keys_read_back_and_small_numbers_take_a_byte() {
        let words = [0, 1, 126, 127, 128, 300, 1 << 20, u32::MAX - 1, u32::MAX];
        let mut packed = Vec::new();
        pack(&words, &mut packed);
        assert_eq!(unpack(&packed), words);
        pack(&[0, 5, 126, u32::MAX], &mut packed);
        assert_eq!(packed, [1, 6, 127, 0]);
        // Unequal keys pack unequal: no number's bytes read as another's.
        let values = [0, 1, 126, 127, 128, 16383, 16384, u32::MAX];
        let mut sequences = std::collections::HashSet::new();
        let mut keys = std::collections::HashSet::new();
        for &a in &values {
            for &b in &values {
                for words in [vec![a], vec![a, b]] {
                    pack(&words, &mut packed);
                    keys.insert(packed.clone());
                    sequences.insert(words);
                }
            }
        }
        assert_eq!(keys.len(), sequences.len());
    }
}
