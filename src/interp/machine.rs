//! The robot driven by a TORPL program: an atomic DEVS model that takes the
//! generator's place in the line's coupled model ([`crate::line::RobotModel`]).
//!
//! In one internal transition the interpreter finishes the operation under
//! way (its effect on the device, the robot's position and hand: a device's
//! state changes at the END of the operation, TORPL.md section 2), then runs
//! the statements that take no time (conditions, loops, SELECT, START, calls)
//! up to the next one that does: a MOVE (τ_m from the move-time source), a
//! PICKUP (τ_u) or a PLACE (τ_p). A MOVE directly followed by the PICKUP or
//! PLACE at its target is one time advance of τ_m + τ_u (or τ_p), as in the
//! generator's eq. 29-30, so the two models add the same numbers in the same
//! order and agree to the last bit.
//!
//! The robot waits, passive until a device finishes tooling, at a WAIT whose
//! condition does not hold, at a SELECT without ELSE and without candidate,
//! and at the end of a LOOP pass that spent no time and changed nothing. A
//! device event wakes it after 0 s, so that every device change of that
//! instant is seen first.
//!
//! A program error (TORPL.md section 3: a Failure, a wrong effector state, a
//! PICKUP/PLACE away from the robot, a WAIT past its TIMEOUT) stops the robot
//! with a [`RuntimeError`], and the run ends.

use super::compile::{Code, Cond, CondId, Expr, ExprId, Instr, Pc, Pos, Reads, Slot};
use crate::cell::Criterion;
use crate::devs::Atomic;
use crate::diag::{Code as DiagCode, Diagnostic, FileId, Loc, Span};
use crate::line::{
    DeviceEvent, DeviceKind, DeviceOp, DeviceState, LineView, Move, RobotInput, RobotModel,
    RobotOutput, RobotTimes, Stream, Variation, device_start,
};
use crate::plan::{MoveQuery, MoveTimeSource};

/// How many statements the program may run at one instant of simulated
/// time before it is stopped (E3006). The count goes on across operations
/// that take 0 s (a line whose move, pickup and place times are all 0), and
/// starts again when time advances.
pub const MAX_STEPS: u32 = 1_000_000;

/// What the interpreter is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// About to run statements, after 0 s.
    Run,
    /// An operation is under way (see [`RobotState::pending`]).
    Busy,
    /// Waiting for a device event (SELECT without candidate, idle loop pass).
    Blocked,
    /// At a WAIT whose condition does not hold; σ is the time left to its
    /// TIMEOUT.
    Waiting,
    /// The program ended (HALT, or the end of the program).
    Halted,
    /// Stopped at an error.
    Stopped,
}

/// The operation under way and what it does when it ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pending {
    pub out: RobotOutput,
    /// The part a PICKUP takes.
    pub part: u32,
    /// The statement of the device operation, for a Failure.
    pub span: Span,
}

/// A macro call's frame: where to return and the caller's slots.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Frame {
    ret: Pc,
    base: u32,
}

/// Where the robot and the devices were when something went wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    /// Simulated time, seconds.
    pub time: f64,
    pub devices: Vec<DeviceState>,
    pub position: u32,
    pub hand: Option<u32>,
}

/// A program error that stopped the run.
#[derive(Clone, Debug, PartialEq)]
pub struct RuntimeError {
    pub diagnostic: Box<Diagnostic>,
    pub at: Snapshot,
}

/// The interpreter's state (the robot's S_R).
#[derive(Clone, Debug, PartialEq)]
pub struct RobotState {
    pub phase: Phase,
    pub sigma: f64,
    /// The whole duration of the operation under way.
    pub total: f64,
    pub pc: Pc,
    slots: Vec<i64>,
    base: u32,
    frames: Vec<Frame>,
    /// Per LOOP: the progress count at the start of its current pass.
    marks: Vec<u64>,
    /// Counts every change: time spent, a device event, a START.
    progress: u64,
    /// The position the effector is at.
    pub position: u32,
    /// The device the robot stands at, else the last one it stood at, else 0
    /// (SELECT's "robot index").
    pub last_device: u32,
    pub hand: Option<u32>,
    /// The devices' states, kept with the functions the devices use.
    pub view: LineView,
    /// For a line of at most 64 devices, `view` by sensed state (FREE,
    /// READY, WORKING): bit j set when device j shows it, which a SELECT's
    /// conditions read for every candidate at once
    /// ([`Interpreter::select_mask`]). [`RobotState::sync`] keeps it.
    sensed: [u64; 3],
    pub pending: Option<Pending>,
    /// The WAIT being waited at and the time left to its TIMEOUT.
    wait: Option<(Pc, f64)>,
    /// The robot's clock: the sum of its elapsed times.
    pub clock: f64,
    /// When the robot last began to wait.
    pub waiting_since: f64,
    /// The instant (a value of `clock`) whose statements [`MAX_STEPS`]
    /// counts, and how many have run at it.
    instant: (f64, u32),
    pub error: Option<RuntimeError>,
    /// The robot's random stream, when its pickup, place or move times vary.
    rng: Option<Box<Stream>>,
    /// While verification watches ([`RobotState::watch_devices`]): the
    /// devices whose state the robot's transitions read, in the order they
    /// first did. `None` in a run.
    watched: Option<Vec<u32>>,
}

/// The interpreter: a compiled program and the line's times.
#[derive(Clone, Debug)]
pub struct Interpreter<M> {
    pub(crate) file: FileId,
    pub(crate) code: Code,
    pub(crate) kinds: Vec<DeviceKind>,
    pub(crate) tooling: Vec<f64>,
    pub(crate) pickup: Vec<f64>,
    pub(crate) place: Vec<f64>,
    /// What varies in the line; the robot draws its own pickup, place and
    /// overridden move times from it.
    pub(crate) variation: Option<Variation>,
    /// Per device: its tooling may take 0 s.
    pub(crate) zero_tooling: Vec<bool>,
    pub(crate) moves: M,
    /// For MOVEs without MINIMIZE.
    pub(crate) criterion: Criterion,
    /// The position the robot starts at.
    pub(crate) start: u32,
    /// Every position's name, devices first.
    pub(crate) position_names: Vec<String>,
    pub(crate) part_names: Vec<String>,
}

/// Why statements stopped running: the state says what comes next.
type Flow = Result<(), ()>;

impl<M: MoveTimeSource> Interpreter<M> {
    fn devices(&self) -> usize {
        self.kinds.len()
    }

    fn name(&self, position: u32) -> &str {
        super::name(&self.position_names, position as usize)
    }

    fn part_name(&self, part: u32) -> &str {
        super::name(&self.part_names, part as usize)
    }

    /// Stops the robot with `diagnostic`.
    #[cold]
    fn fail(&self, s: &mut RobotState, diagnostic: Diagnostic) -> Flow {
        s.error = Some(RuntimeError {
            diagnostic: Box::new(diagnostic),
            at: s.snapshot(s.clock),
        });
        s.phase = Phase::Stopped;
        s.sigma = f64::INFINITY;
        s.pending = None;
        Err(())
    }

    #[cold]
    fn error(&self, s: &mut RobotState, code: DiagCode, span: Span, message: String) -> Flow {
        self.fail(s, Diagnostic::new(code, self.file, span, message))
    }

    #[inline]
    fn eval(&self, s: &mut RobotState, e: ExprId) -> Result<i64, ()> {
        match self.value(s, e) {
            Ok(v) => Ok(v),
            Err(at) => self.overflow(s, at),
        }
    }

    /// E1012 at expression `at`, which overflowed.
    #[cold]
    #[inline(never)]
    fn overflow(&self, s: &mut RobotState, at: ExprId) -> Result<i64, ()> {
        let span = self.code.exprs[at as usize].1;
        self.error(
            s,
            DiagCode::E1012,
            span,
            "this expression's value does not fit in 64 bits".to_string(),
        )?;
        Err(())
    }

    /// The value of `e`, or the expression that overflowed. Constants and
    /// variables (plus a constant) in place, which is nearly every index a
    /// program evaluates; the rest in [`Interpreter::value_nested`].
    #[inline]
    fn value(&self, s: &RobotState, e: ExprId) -> Result<i64, ExprId> {
        match self.code.exprs[e as usize].0 {
            Expr::Const(v) => Ok(v),
            Expr::Slot(slot) => Ok(s.slots[(s.base + slot) as usize]),
            Expr::SlotPlus(slot, c) => s.slots[(s.base + slot) as usize].checked_add(c).ok_or(e),
            Expr::Neg(_) | Expr::Bin(..) => self.value_nested(s, e),
        }
    }

    /// [`Interpreter::value`] of a negation or a binary operation.
    #[inline(never)]
    fn value_nested(&self, s: &RobotState, e: ExprId) -> Result<i64, ExprId> {
        match self.code.exprs[e as usize].0 {
            Expr::Neg(a) => self.value(s, a)?.checked_neg().ok_or(e),
            Expr::Bin(op, a, b) => op.apply(self.value(s, a)?, self.value(s, b)?).ok_or(e),
            _ => self.value(s, e),
        }
    }

    /// A position's index; `M[e]` must lie in the line (E1006).
    #[inline]
    fn pos(&self, s: &mut RobotState, p: Pos) -> Result<u32, ()> {
        match p {
            Pos::Fixed(i) => Ok(i),
            Pos::Device { index, span } => {
                let v = self.eval(s, index)?;
                if v < 0 || v as usize >= self.devices() {
                    return self.outside(s, span, v);
                }
                Ok(v as u32)
            }
        }
    }

    /// E1006 for the device index `v` of the place at `span`.
    #[cold]
    #[inline(never)]
    fn outside(&self, s: &mut RobotState, span: Span, v: i64) -> Result<u32, ()> {
        self.error(
            s,
            DiagCode::E1006,
            span,
            format!("device index {v} is outside the line"),
        )?;
        Ok(v as u32)
    }

    /// True when no candidate `a..=b` of the SELECT over `var` can fail in
    /// its condition, whose device indices are `reads`: every index is a
    /// variable plus a constant, and at both ends of the range (an index
    /// moves with the candidate, or not at all) lies in the line without
    /// overflowing. Never while verification watches the devices read: it
    /// must see every candidate's.
    fn select_cannot_fail(&self, s: &RobotState, var: Slot, a: i64, b: i64, reads: &Reads) -> bool {
        let Some(reads) = reads else {
            return false;
        };
        if s.watched.is_some() {
            return false;
        }
        let n = self.devices() as u64;
        reads.iter().all(|&(slot, offset)| {
            let (lo, hi) = if slot == var {
                (a, b)
            } else {
                let v = s.slots[(s.base + slot) as usize];
                (v, v)
            };
            matches!(
                (lo.checked_add(offset), hi.checked_add(offset)),
                (Some(l), Some(h)) if l >= 0 && (h as u64) < n
            )
        })
    }

    /// The SELECT's candidate in `a..=b` (not empty) whose condition `cond`
    /// holds that is nearest to `k`, ties to the lower, trying the
    /// candidates nearest first and stopping at the first that holds; the
    /// variable's `slot` holds it. For a SELECT none of whose candidates
    /// can fail ([`Interpreter::select_cannot_fail`]): a condition has no
    /// other effect, so this is the candidate the full scan picks.
    fn nearest_first(
        &self,
        s: &mut RobotState,
        slot: usize,
        (a, b): (i64, i64),
        k: i64,
        cond: CondId,
    ) -> Result<Option<i64>, ()> {
        // The candidates at or below k, downwards, and above k, upwards.
        let mut below = (k >= a).then(|| k.min(b));
        let mut above = (k < b).then(|| k.saturating_add(1).max(a));
        loop {
            let j = match (below, above) {
                (Some(l), Some(r)) if k.abs_diff(l) <= k.abs_diff(r) => {
                    below = (l > a).then(|| l - 1);
                    l
                }
                (_, Some(r)) => {
                    above = (r < b).then(|| r + 1);
                    r
                }
                (Some(l), None) => {
                    below = (l > a).then(|| l - 1);
                    l
                }
                (None, None) => return Ok(None),
            };
            s.slots[slot] = j;
            if self.operand(s, cond)? {
                return Ok(Some(j));
            }
        }
    }

    /// The candidates `a..a + count` (at most 64) whose condition `c` holds,
    /// bit t for candidate `a + t`, the SELECT's variable being `var`;
    /// `None` for a condition with a leaf it does not take (an `Is` whose
    /// device index is another expression). For a SELECT none of whose
    /// candidates can fail ([`Interpreter::select_cannot_fail`]): every
    /// device read lies in the line and a condition has no other effect, so
    /// these are the candidates whose condition the scan finds true. Each
    /// leaf on `M[var + offset]` is a shift of the robot's masks of the
    /// devices by state (`RobotState::sensed`), instead of a test per
    /// candidate.
    fn select_mask(&self, s: &RobotState, var: Slot, a: i64, count: u32, c: CondId) -> Option<u64> {
        let all = u64::MAX >> (64 - count);
        let whole = |holds: bool| if holds { all } else { 0 };
        Some(match self.code.conds[c as usize] {
            Cond::And(x, y) => {
                self.select_mask(s, var, a, count, x)? & self.select_mask(s, var, a, count, y)?
            }
            Cond::Or(x, y) => {
                self.select_mask(s, var, a, count, x)? | self.select_mask(s, var, a, count, y)?
            }
            Cond::Not(x) => !self.select_mask(s, var, a, count, x)? & all,
            Cond::IsSlot {
                slot,
                offset,
                equal,
                state,
                ..
            } => {
                if slot == var {
                    // select_cannot_fail: a + offset .. b + offset lie in the line.
                    let first = (a + offset) as usize;
                    let m = s.sensed_mask(first, count, state);
                    if equal { m } else { !m & all }
                } else {
                    // select_cannot_fail: this device lies in the line.
                    let d = (s.slots[(s.base + slot) as usize] + offset) as usize;
                    whole((s.view.state(d).sensed() == state) == equal)
                }
            }
            Cond::Is {
                device: Pos::Fixed(d),
                equal,
                state,
            } => whole((s.view.state(d as usize).sensed() == state) == equal),
            Cond::Is { .. } => return None,
            Cond::Holding => whole(s.hand.is_some()),
            Cond::Empty => whole(s.hand.is_none()),
        })
    }

    /// A position's index without side effects, for looking ahead.
    fn peek_pos(&self, s: &RobotState, p: Pos) -> Option<u32> {
        match p {
            Pos::Fixed(i) => Some(i),
            Pos::Device { index, .. } => {
                let v = self.value(s, index).ok()?;
                (v >= 0 && (v as usize) < self.devices()).then_some(v as u32)
            }
        }
    }

    fn cond(&self, s: &mut RobotState, c: CondId) -> Result<bool, ()> {
        Ok(match self.code.conds[c as usize] {
            Cond::Or(a, b) => self.operand(s, a)? || self.operand(s, b)?,
            Cond::And(a, b) => self.operand(s, a)? && self.operand(s, b)?,
            Cond::Not(a) => !self.operand(s, a)?,
            Cond::IsSlot {
                device,
                equal,
                state,
                ..
            }
            | Cond::Is {
                device,
                equal,
                state,
            } => match self.leaf(s, c) {
                Some(v) => v,
                None => {
                    // A device index of another kind, or one out of the line
                    // or overflowing, which gives its error here.
                    let d = self.pos(s, device)?;
                    s.note_read(d as usize);
                    (s.view.state(d as usize).sensed() == state) == equal
                }
            },
            Cond::Holding => s.hand.is_some(),
            Cond::Empty => s.hand.is_none(),
        })
    }

    /// An operand of AND, OR or NOT: a leaf evaluated in place
    /// ([`Interpreter::leaf`]), else [`Interpreter::cond`].
    #[inline(always)]
    fn operand(&self, s: &mut RobotState, c: CondId) -> Result<bool, ()> {
        match self.leaf(s, c) {
            Some(v) => Ok(v),
            None => self.cond(s, c),
        }
    }

    /// The value of condition `c` when it is a leaf that cannot fail: an
    /// `IsSlot` whose device lies in the line, an `Is` on a fixed device
    /// (one of the line's, E1011), HOLDING, EMPTY; `None` for every other
    /// condition, which [`Interpreter::cond`] evaluates.
    #[inline(always)]
    fn leaf(&self, s: &mut RobotState, c: CondId) -> Option<bool> {
        let (d, equal, state) = match self.code.conds[c as usize] {
            Cond::IsSlot {
                slot,
                offset,
                equal,
                state,
                ..
            } => {
                let d = s.slots[(s.base + slot) as usize].checked_add(offset)?;
                // Not negative and in the line.
                if d as u64 >= self.devices() as u64 {
                    return None;
                }
                (d as usize, equal, state)
            }
            Cond::Is {
                device: Pos::Fixed(d),
                equal,
                state,
            } => (d as usize, equal, state),
            Cond::Holding => return Some(s.hand.is_some()),
            Cond::Empty => return Some(s.hand.is_none()),
            _ => return None,
        };
        s.note_read(d);
        Some((s.view.state(d).sensed() == state) == equal)
    }

    /// Waits passive for a device event.
    fn block(&self, s: &mut RobotState) -> Flow {
        s.phase = Phase::Blocked;
        s.sigma = f64::INFINITY;
        s.waiting_since = s.clock;
        Err(())
    }

    /// Starts an operation that ends after `duration`.
    fn begin(&self, s: &mut RobotState, pending: Pending) -> Flow {
        s.phase = Phase::Busy;
        s.total = pending.out.duration();
        s.sigma = s.total;
        s.pending = Some(pending);
        Err(())
    }

    /// The robot must hold `want` (nothing for `None`) for `what`.
    #[inline(always)]
    fn check_hand(&self, s: &mut RobotState, want: Option<u32>, what: &str, span: Span) -> Flow {
        if s.hand == want {
            return Ok(());
        }
        self.wrong_hand(s, want, what, span)
    }

    /// E2001 or E2002: the robot holds something else than `want`.
    #[cold]
    #[inline(never)]
    fn wrong_hand(&self, s: &mut RobotState, want: Option<u32>, what: &str, span: Span) -> Flow {
        match (want, s.hand) {
            (None, Some(held)) => {
                let held = self.part_name(held).to_string();
                self.error(
                    s,
                    DiagCode::E2001,
                    span,
                    format!("{what} while the robot holds `{held}`"),
                )
            }
            (Some(want), held) => {
                let want = self.part_name(want).to_string();
                let holds = match held {
                    None => "is empty".to_string(),
                    Some(h) => format!("holds `{}`", self.part_name(h)),
                };
                self.error(
                    s,
                    DiagCode::E2002,
                    span,
                    format!("{what} `{want}`, but the robot {holds}"),
                )
            }
            (None, None) => Ok(()),
        }
    }

    /// The robot must stand at device `at` for a PICKUP or PLACE.
    fn check_at(&self, s: &mut RobotState, at: u32, what: &str, span: Span) -> Flow {
        if at as usize >= self.devices() {
            let name = self.name(at).to_string();
            return self.error(
                s,
                DiagCode::E2005,
                span,
                format!("{what} at `{name}`, which is not a device"),
            );
        }
        if at != s.position {
            let (want, here) = (self.name(at).to_string(), self.name(s.position).to_string());
            return self.error(
                s,
                DiagCode::E2003,
                span,
                format!("{what} at `{want}`, but the robot is at `{here}`"),
            );
        }
        Ok(())
    }

    /// Runs statements until one takes time or the robot must wait.
    fn run(&self, s: &mut RobotState) {
        let mut budget = if s.instant.0 == s.clock {
            MAX_STEPS - s.instant.1
        } else {
            MAX_STEPS
        };
        let _ = self.steps(s, &mut budget);
        s.instant = (s.clock, MAX_STEPS - budget);
    }

    fn steps(&self, s: &mut RobotState, budget: &mut u32) -> Flow {
        loop {
            if *budget == 0 {
                let span = self.code.span_at(s.pc);
                return self.error(
                    s,
                    DiagCode::E3006,
                    span,
                    "the program ran a million statements without spending time".to_string(),
                );
            }
            *budget -= 1;
            let pc = s.pc;
            match &self.code.instrs[pc as usize] {
                &Instr::Move {
                    holding,
                    from,
                    to,
                    criterion,
                    span,
                } => {
                    let to = self.pos(s, to)?;
                    let what = if holding.is_some() {
                        "MOVE HOLDING"
                    } else {
                        "MOVE EMPTY"
                    };
                    self.check_hand(s, holding, what, span)?;
                    if let Some(from) = from {
                        let from = self.pos(s, from)?;
                        if from != s.position {
                            let (f, here) = (
                                self.name(from).to_string(),
                                self.name(s.position).to_string(),
                            );
                            return self.error(
                                s,
                                DiagCode::E2004,
                                span,
                                format!("MOVE FROM `{f}`, but the robot is at `{here}`"),
                            );
                        }
                    }
                    let query = MoveQuery {
                        from: s.position as usize,
                        to: to as usize,
                        holding: holding.is_some(),
                        criterion: criterion.unwrap_or(self.criterion),
                    };
                    // An override's time at hand, else the source's answer.
                    let time = match self.moves.known_duration(query) {
                        Some(t) => Ok(t),
                        None => self.moves.move_time(query).map(|t| t.duration),
                    };
                    let duration = match time {
                        Ok(t) => self.vary_move(s, &query).unwrap_or(t),
                        Err(d) => {
                            // The planner points into the cell; show the MOVE too.
                            let at = Loc {
                                file: self.file,
                                span,
                            };
                            let d = if d.loc == at {
                                *d
                            } else {
                                d.label_at(at, "this MOVE cannot be made")
                            };
                            return self.fail(s, d);
                        }
                    };
                    s.pc += 1;
                    if to == s.position && duration == 0.0 {
                        continue;
                    }
                    let moved = Move {
                        from: s.position as usize,
                        to: to as usize,
                        holding: holding.is_some(),
                        duration,
                    };
                    let (op, part, op_span) = self.merged_op(s, to, holding);
                    if op.is_some() {
                        s.pc += 1;
                    }
                    return self.begin(
                        s,
                        Pending {
                            out: RobotOutput {
                                moved: Some(moved),
                                op,
                            },
                            part,
                            span: op_span.unwrap_or(span),
                        },
                    );
                }
                &Instr::Pickup { part, at, span } => {
                    return self.device_statement(s, DeviceEvent::Pickup, part, at, span);
                }
                &Instr::Place { part, on, span } => {
                    return self.device_statement(s, DeviceEvent::Place, part, on, span);
                }
                &Instr::Start { device, span } => {
                    let d = self.pos(s, device)? as usize;
                    s.pc += 1;
                    s.note_read(d);
                    // A START that changes nothing (it accompanies a PLACE
                    // that started the device already) is no event.
                    if device_start(s.view.kind(d), s.view.state(d)) != s.view.state(d) {
                        let op = self.op(s, DeviceEvent::Start, d as u32);
                        return self.begin(
                            s,
                            Pending {
                                out: RobotOutput {
                                    moved: None,
                                    op: Some(op),
                                },
                                part: 0,
                                span,
                            },
                        );
                    }
                }
                &Instr::Wait { cond, timeout, .. } => {
                    if self.cond(s, cond)? {
                        s.wait = None;
                        s.pc += 1;
                        continue;
                    }
                    let left = match s.wait {
                        Some((at, left)) if at == pc => left,
                        _ => {
                            s.waiting_since = s.clock;
                            timeout.unwrap_or(f64::INFINITY)
                        }
                    };
                    s.wait = Some((pc, left));
                    s.phase = Phase::Waiting;
                    s.sigma = left;
                    return Err(());
                }
                &Instr::Unless { cond, target } => {
                    s.pc = if self.cond(s, cond)? { pc + 1 } else { target };
                }
                &Instr::Jump(target) => s.pc = target,
                &Instr::ForInit {
                    var,
                    end,
                    from,
                    to,
                    exit,
                } => {
                    let (a, b) = (self.eval(s, from)?, self.eval(s, to)?);
                    s.slots[(s.base + var) as usize] = a;
                    s.slots[(s.base + end) as usize] = b;
                    s.pc = if a > b { exit } else { pc + 1 };
                }
                &Instr::ForNext { var, end, body } => {
                    let (v, e) = ((s.base + var) as usize, (s.base + end) as usize);
                    if s.slots[v] < s.slots[e] {
                        s.slots[v] += 1;
                        s.pc = body;
                    } else {
                        s.pc = pc + 1;
                    }
                }
                Instr::Select {
                    var,
                    from,
                    to,
                    cond,
                    reads,
                    otherwise,
                    span,
                } => {
                    let (var, from, to, cond, otherwise, span) =
                        (*var, *from, *to, *cond, *otherwise, *span);
                    let (a, b) = (self.eval(s, from)?, self.eval(s, to)?);
                    let count = if b >= a {
                        b.abs_diff(a).saturating_add(1)
                    } else {
                        0
                    };
                    if count > u64::from(*budget) {
                        return self.error(
                            s,
                            DiagCode::E3006,
                            span,
                            format!(
                                "SELECT over {count} values: more than the million statements a program may run without spending time"
                            ),
                        );
                    }
                    *budget -= count as u32;
                    let slot = (s.base + var) as usize;
                    let k = i64::from(s.last_device);
                    let best = if count > 0 && self.select_cannot_fail(s, var, a, b, reads) {
                        let masked = (count <= 64)
                            .then(|| self.select_mask(s, var, a, count as u32, cond))
                            .flatten();
                        let found = match masked {
                            Some(mask) => nearest_in_mask(mask, a, k),
                            None => self.nearest_first(s, slot, (a, b), k, cond)?,
                        };
                        if found.is_none() {
                            // As the full scan leaves it.
                            s.slots[slot] = b;
                        }
                        found
                    } else {
                        let mut best: Option<(u64, i64)> = None;
                        for j in (count > 0).then_some(a..=b).into_iter().flatten() {
                            s.slots[slot] = j;
                            if self.cond(s, cond)? {
                                let d = k.abs_diff(j);
                                if best.is_none_or(|(bd, _)| d < bd) {
                                    best = Some((d, j));
                                }
                            }
                        }
                        best.map(|(_, j)| j)
                    };
                    match (best, otherwise) {
                        (Some(j), _) => {
                            s.slots[slot] = j;
                            s.pc = pc + 1;
                        }
                        (None, Some(target)) => s.pc = target,
                        (None, None) => return self.block(s),
                    }
                }
                &Instr::LoopEnter { mark } => {
                    s.marks[mark as usize] = s.progress;
                    s.pc = pc + 1;
                }
                &Instr::LoopBack { mark, head, .. } => {
                    if s.marks[mark as usize] == s.progress {
                        return self.block(s);
                    }
                    s.marks[mark as usize] = s.progress;
                    s.pc = head;
                }
                Instr::Call { target, args, .. } => {
                    let (entry, size) = self.code.macros[*target as usize];
                    // The callee's frame starts at `base`, above the caller's,
                    // so the arguments are evaluated in the caller's frame and
                    // stored in the callee's.
                    let base = s.slots.len() as u32;
                    s.slots.resize((base + size) as usize, 0);
                    for (i, &a) in args.iter().enumerate() {
                        s.slots[base as usize + i] = self.eval(s, a)?;
                    }
                    s.frames.push(Frame {
                        ret: pc + 1,
                        base: s.base,
                    });
                    s.base = base;
                    s.pc = entry;
                }
                Instr::Return => {
                    let Some(frame) = s.frames.pop() else {
                        // A macro body is entered only by a call.
                        s.phase = Phase::Halted;
                        s.sigma = f64::INFINITY;
                        return Err(());
                    };
                    s.slots.truncate(s.base as usize);
                    s.base = frame.base;
                    s.pc = frame.ret;
                }
                Instr::Halt { .. } => {
                    s.phase = Phase::Halted;
                    s.sigma = f64::INFINITY;
                    return Err(());
                }
            }
        }
    }

    /// PICKUP (`event`) or PLACE of `part` at `at`: the robot must stand at
    /// that device, EMPTY for a PICKUP, HOLDING `part` for a PLACE.
    fn device_statement(
        &self,
        s: &mut RobotState,
        event: DeviceEvent,
        part: u32,
        at: Pos,
        span: Span,
    ) -> Flow {
        let at = self.pos(s, at)?;
        let (what, hand) = match event {
            DeviceEvent::Pickup => ("PICKUP", None),
            _ => ("PLACE", Some(part)),
        };
        self.check_at(s, at, what, span)?;
        self.check_hand(s, hand, what, span)?;
        s.pc += 1;
        let op = self.op(s, event, at);
        self.begin(
            s,
            Pending {
                out: RobotOutput {
                    moved: None,
                    op: Some(op),
                },
                part,
                span,
            },
        )
    }

    /// A draw of the overridden move time of `q` when it varies.
    fn vary_move(&self, s: &mut RobotState, q: &MoveQuery) -> Option<f64> {
        let v = self.variation.as_ref()?;
        let sampler = v.moves.get(&(q.from, q.to, q.holding))?;
        Some(sampler.sample(s.rng.as_mut()?))
    }

    fn op(&self, s: &mut RobotState, event: DeviceEvent, device: u32) -> DeviceOp {
        let j = device as usize;
        let (fixed, varies) = match (event, &self.variation) {
            (DeviceEvent::Pickup, v) => (
                self.pickup[j],
                v.as_ref().and_then(|v| v.pickup[j].as_ref()),
            ),
            (DeviceEvent::Place, v) => {
                (self.place[j], v.as_ref().and_then(|v| v.place[j].as_ref()))
            }
            (DeviceEvent::Start, _) => (0.0, None),
        };
        let duration = match (varies, s.rng.as_mut()) {
            (Some(sampler), Some(rng)) => sampler.sample(rng),
            _ => fixed,
        };
        DeviceOp {
            event,
            device: j,
            duration,
        }
    }

    /// The PICKUP or PLACE that directly follows a move to `to`, if it will
    /// pass its checks there; it then joins the move's time advance.
    fn merged_op(
        &self,
        s: &mut RobotState,
        to: u32,
        holding: Option<u32>,
    ) -> (Option<DeviceOp>, u32, Option<Span>) {
        let none = (None, 0, None);
        if to as usize >= self.devices() {
            return none;
        }
        match self.code.instrs.get(s.pc as usize) {
            Some(&Instr::Pickup { part, at, span })
                if holding.is_none() && self.peek_pos(s, at) == Some(to) =>
            {
                (Some(self.op(s, DeviceEvent::Pickup, to)), part, Some(span))
            }
            Some(&Instr::Place { part, on, span })
                if holding == Some(part) && self.peek_pos(s, on) == Some(to) =>
            {
                (Some(self.op(s, DeviceEvent::Place, to)), part, Some(span))
            }
            _ => none,
        }
    }

    /// The operation under way ends: its effects, then the next statements.
    fn finish(&self, s: &mut RobotState) {
        let Some(p) = s.pending.take() else {
            self.run(s);
            return;
        };
        s.progress += 1;
        if let Some(m) = p.out.moved {
            s.position = m.to as u32;
            if m.to < self.devices() {
                s.last_device = m.to as u32;
            }
        }
        let Some(op) = p.out.op else {
            self.run(s);
            return;
        };
        let j = op.device;
        s.note_read(j);
        match s.view.apply(j, op.event) {
            Ok(_) => s.sync(j),
            Err(f) => {
                let (code, what) = match (f.event, f.kind) {
                    (DeviceEvent::Place, DeviceKind::Feeder) => {
                        (DiagCode::E3003, "PLACE on the feeder".to_string())
                    }
                    (DeviceEvent::Pickup, DeviceKind::Output) => {
                        (DiagCode::E3004, "PICKUP from the output".to_string())
                    }
                    (DeviceEvent::Place, _) => (
                        DiagCode::E3001,
                        format!("PLACE on `{}`, which is not FREE", self.name(j as u32)),
                    ),
                    _ => (
                        DiagCode::E3002,
                        format!("PICKUP from `{}`, which is not READY", self.name(j as u32)),
                    ),
                };
                let state = match f.state {
                    DeviceState::Loaded => {
                        "READY, but its part was never STARTed (it is unprocessed)".to_string()
                    }
                    st => st.torpl_name().to_string(),
                };
                let d = Diagnostic::new(code, self.file, p.span, format!("Failure: {what}"))
                    .primary(format!("`{}` is {state} here", self.name(j as u32)));
                let _ = self.fail(s, d);
                return;
            }
        }
        match op.event {
            DeviceEvent::Pickup => s.hand = Some(p.part),
            DeviceEvent::Place => s.hand = None,
            DeviceEvent::Start => {}
        }
        // A device that finishes at this very instant (zero tooling time) must
        // be seen finished before the program decides.
        if s.view.state(j) == DeviceState::Working
            && (self.tooling[j] == 0.0 || self.zero_tooling.get(j).copied().unwrap_or(false))
        {
            s.phase = Phase::Run;
            s.sigma = 0.0;
        } else {
            self.run(s);
        }
    }

    /// The robot's state at time 0, for a line `view`.
    pub(crate) fn initial(&self) -> RobotState {
        let start = self.start;
        let mut s = RobotState {
            phase: Phase::Run,
            sigma: 0.0,
            total: 0.0,
            pc: 0,
            slots: vec![0; self.code.main_frame as usize],
            base: 0,
            frames: Vec::new(),
            marks: vec![0; self.code.loops as usize],
            progress: 0,
            position: start,
            last_device: if (start as usize) < self.devices() {
                start
            } else {
                0
            },
            hand: None,
            view: LineView::new(self.kinds.iter().copied()),
            sensed: [0; 3],
            pending: None,
            wait: None,
            clock: 0.0,
            waiting_since: 0.0,
            instant: (0.0, 0),
            error: None,
            rng: self
                .variation
                .as_ref()
                .filter(|v| v.robot_varies())
                .map(|v| Box::new(v.stream(crate::line::sample::ROBOT_STREAM))),
            watched: None,
        };
        for j in 0..s.view.len() {
            s.sync(j);
        }
        s
    }
}

/// The row of [`RobotState`]'s masks by sensed state that holds `state`;
/// `None` for LOADED, which no sensor shows.
#[inline]
fn sensed_column(state: DeviceState) -> Option<usize> {
    match state {
        DeviceState::Free => Some(0),
        DeviceState::Ready => Some(1),
        DeviceState::Working => Some(2),
        DeviceState::Loaded => None,
    }
}

/// The member of `mask` (bit t for candidate `a + t`) nearest to `k`,
/// ties to the lower: the candidate the scan picks.
fn nearest_in_mask(mask: u64, a: i64, k: i64) -> Option<i64> {
    // k's place among the candidates; saturated, it is still above or
    // below them all.
    let rel = k.saturating_sub(a);
    let below = match rel {
        r if r < 0 => 0,
        r if r >= 63 => mask,
        r => mask & ((1u64 << (r + 1)) - 1),
    };
    let above = match rel {
        r if r < 0 => mask,
        r if r >= 63 => 0,
        r => mask & !((1u64 << (r + 1)) - 1),
    };
    let low = (below != 0).then(|| a + i64::from(63 - below.leading_zeros()));
    let high = (above != 0).then(|| a + i64::from(above.trailing_zeros()));
    match (low, high) {
        (Some(l), Some(h)) => Some(if k.abs_diff(l) <= k.abs_diff(h) { l } else { h }),
        (l, h) => l.or(h),
    }
}

/// The robot's state with time taken out, for a model checker that treats
/// every timing at once ([`crate::verify`]).
impl RobotState {
    /// Where the robot and the devices are, at simulated time `time`.
    pub fn snapshot(&self, time: f64) -> Snapshot {
        Snapshot {
            time,
            devices: (0..self.view.len()).map(|j| self.view.state(j)).collect(),
            position: self.position,
            hand: self.hand,
        }
    }

    /// Forgets the clock, the time left and the history that only time
    /// tells apart: afterwards two states that differ only in when things
    /// happen are equal. A LOOP's progress mark keeps only whether the loop's
    /// pass has made progress, the one thing the interpreter asks of it.
    pub fn forget_time(&mut self) {
        self.clock = 0.0;
        self.instant = (0.0, 0);
        self.waiting_since = 0.0;
        self.total = 0.0;
        if let Some((_, left)) = &mut self.wait {
            *left = f64::INFINITY;
        }
        let now = self.progress;
        let busy = self.phase == Phase::Busy;
        if busy {
            self.sigma = 0.0;
        }
        for m in &mut self.marks {
            // Busy, the robot's next transition ends the operation, which
            // counts as progress before any LOOP looks at its mark: every
            // mark reads "made progress" then, whatever it holds now, so
            // Busy states that differ only in their marks are one.
            *m = u64::from(*m == now && !busy);
        }
        self.progress = 1;
    }

    /// True when every LOOP's pass has made progress (after
    /// [`RobotState::forget_time`]): then the robot's next transition does
    /// not depend on whether a device finished before it, except through
    /// the devices it reads.
    pub fn every_pass_progressed(&self) -> bool {
        self.marks.iter().all(|&m| m != self.progress)
    }

    /// Records, until [`RobotState::watched_devices`], every device whose
    /// state the robot's transitions read (a condition, a START, the device
    /// of an operation that ends): what verification's partial-order
    /// reduction needs to know. `buffer` is reused, cleared.
    pub fn watch_devices(&mut self, mut buffer: Vec<u32>) {
        buffer.clear();
        self.watched = Some(buffer);
    }

    /// The devices read since [`RobotState::watch_devices`], each once, in
    /// the order they were first read; recording stops.
    pub fn watched_devices(&mut self) -> Vec<u32> {
        self.watched.take().unwrap_or_default()
    }

    /// Device j's state in `view` changed: `sensed` follows it (a line of
    /// at most 64 devices).
    #[inline]
    fn sync(&mut self, j: usize) {
        if self.view.len() > 64 {
            return;
        }
        let bit = 1u64 << j;
        self.sensed = self.sensed.map(|m| m & !bit);
        if let Some(column) = sensed_column(self.view.state(j).sensed()) {
            self.sensed[column] |= bit;
        }
    }

    /// Bit t set for each device `first + t` of `first..first + count`
    /// (at most 64, all in the line) whose sensed state is `state`.
    #[inline]
    fn sensed_mask(&self, first: usize, count: u32, state: DeviceState) -> u64 {
        if self.view.len() > 64 {
            return self.view.sensed_mask(first, count as usize, state);
        }
        let Some(column) = sensed_column(state) else {
            return 0;
        };
        // first + count <= the devices <= 64, and count >= 1.
        (self.sensed[column] >> first) & (u64::MAX >> (64 - count))
    }

    #[inline]
    fn note_read(&mut self, j: usize) {
        if let Some(w) = &mut self.watched
            && !w.contains(&(j as u32))
        {
            w.push(j as u32);
        }
    }

    /// Appends the state (after [`RobotState::forget_time`]) as numbers: equal
    /// keys for equal states.
    pub fn key(&self, out: &mut Vec<u32>) {
        out.push(self.phase as u32);
        out.push(self.pc);
        out.push(self.position);
        out.push(self.last_device);
        out.push(self.hand.map_or(u32::MAX, |p| p));
        for j in 0..self.view.len() {
            out.push(self.view.state(j) as u32);
        }
        match self.pending {
            None => out.push(u32::MAX),
            Some(p) => {
                out.push(p.span.start);
                out.push(p.part);
                match p.out.moved {
                    None => out.push(u32::MAX),
                    Some(m) => {
                        out.push(m.to as u32);
                        out.push(u32::from(m.holding));
                    }
                }
                match p.out.op {
                    None => out.push(u32::MAX),
                    Some(op) => {
                        out.push(op.event as u32);
                        out.push(op.device as u32);
                    }
                }
            }
        }
        out.push(self.wait.map_or(u32::MAX, |(pc, _)| pc));
        for m in &self.marks {
            out.push(*m as u32);
        }
        out.push(self.frames.len() as u32);
        for f in &self.frames {
            out.push(f.ret);
            out.push(f.base);
        }
        for &v in &self.slots {
            out.push(v as u32);
            out.push((v >> 32) as u32);
        }
    }

    /// The operation under way: its device operation (event, device), if any.
    pub fn pending_op(&self) -> Option<DeviceOp> {
        self.pending.and_then(|p| p.out.op)
    }

    /// The operation under way, as the robot will report it.
    pub fn pending_output(&self) -> Option<RobotOutput> {
        self.pending.map(|p| p.out)
    }

    /// The span of the statement whose operation is under way.
    pub fn pending_span(&self) -> Option<Span> {
        self.pending.map(|p| p.span)
    }
}

impl<M: MoveTimeSource> Interpreter<M> {
    /// The span of the statement at `pc`.
    pub fn statement_span(&self, pc: Pc) -> Span {
        self.code.span_at(pc)
    }

    /// The TIMEOUT of the WAIT at `pc`, if it is a WAIT with one.
    pub fn wait_timeout(&self, pc: Pc) -> Option<f64> {
        match self.code.instrs.get(pc as usize)? {
            Instr::Wait { timeout, .. } => *timeout,
            _ => None,
        }
    }

    /// The names of the positions (devices first) and of the parts.
    pub fn names(&self) -> (&[String], &[String]) {
        (&self.position_names, &self.part_names)
    }
}

impl<M: MoveTimeSource> Atomic for Interpreter<M> {
    type X = RobotInput;
    type Y = RobotOutput;
    /// Boxed: the line's component states share one enum, and the others are
    /// a few bytes.
    type S = Box<RobotState>;

    fn initial_state(&self) -> Box<RobotState> {
        Box::new(self.initial())
    }

    #[inline]
    fn delta_int(&self, s: &mut Box<RobotState>) {
        let s = &mut **s;
        s.clock += s.sigma;
        match s.phase {
            Phase::Busy => self.finish(s),
            Phase::Run => self.run(s),
            Phase::Waiting => {
                let span = self.code.span_at(s.pc);
                let timeout = self.wait_timeout(s.pc).unwrap_or(f64::INFINITY);
                let _ = self.error(
                    s,
                    DiagCode::E3007,
                    span,
                    format!("WAIT timed out: its condition did not hold within {timeout} s"),
                );
            }
            Phase::Blocked | Phase::Halted | Phase::Stopped => s.sigma = f64::INFINITY,
        }
    }

    #[inline]
    fn delta_ext(&self, s: &mut Box<RobotState>, elapsed: f64, x: &RobotInput) {
        let s = &mut **s;
        let RobotInput::Ready(j) = *x;
        if j < s.view.len() {
            s.view.complete(j);
            s.sync(j);
        }
        s.progress += 1;
        s.clock += elapsed;
        match s.phase {
            Phase::Blocked => {
                s.phase = Phase::Run;
                s.sigma = 0.0;
            }
            Phase::Waiting => {
                if let Some((_, left)) = &mut s.wait {
                    *left -= elapsed;
                }
                s.phase = Phase::Run;
                s.sigma = 0.0;
            }
            Phase::Busy | Phase::Run => s.sigma -= elapsed,
            Phase::Halted | Phase::Stopped => {}
        }
    }

    #[inline]
    fn lambda(&self, s: &Box<RobotState>) -> Option<RobotOutput> {
        match s.phase {
            Phase::Busy => s.pending.map(|p| p.out),
            _ => None,
        }
    }

    #[inline]
    fn ta(&self, s: &Box<RobotState>) -> f64 {
        s.sigma
    }
}

impl<M: MoveTimeSource> RobotModel for Interpreter<M> {
    fn unreported(&self, s: &Box<RobotState>, elapsed: f64) -> RobotTimes {
        let mut t = RobotTimes::default();
        let (Phase::Busy, Some(p)) = (s.phase, s.pending) else {
            return t;
        };
        let done = (s.total - s.sigma + elapsed).clamp(0.0, s.total);
        let moved = p.out.moved.map_or(0.0, |m| m.duration);
        let in_move = done.min(moved);
        if let Some(m) = p.out.moved {
            t.add_move(m.holding, in_move);
        }
        if let Some(op) = p.out.op {
            t.add_op(op.event, done - in_move);
        }
        t
    }

    fn positions(&self) -> Option<usize> {
        Some(self.position_names.len())
    }

    fn stopped(&self, s: &Box<RobotState>) -> bool {
        matches!(s.phase, Phase::Halted | Phase::Stopped)
    }
}

#[cfg(test)]
mod tests {
    use super::nearest_in_mask;

    /// The scan's choice: the least distance to k, ties to the lower.
    fn scanned(mask: u64, a: i64, k: i64) -> Option<i64> {
        let mut best: Option<(u64, i64)> = None;
        for t in 0..64 {
            if mask >> t & 1 == 1 {
                let j = a + t;
                if best.is_none_or(|(bd, _)| k.abs_diff(j) < bd) {
                    best = Some((k.abs_diff(j), j));
                }
            }
        }
        best.map(|(_, j)| j)
    }

    #[test]
    fn nearest_in_mask_is_the_scans_choice() {
        let masks = [0, 1, 0b1010_0101, 1 << 63, u64::MAX, 0x8000_0000_0000_0001];
        for mask in masks
            .into_iter()
            .chain((0..1024).map(|m| m * 0x9e37_79b9 % 4093))
        {
            for a in [-70, -3, 0, 2, 5] {
                for k in [0, 1, 2, 3, 4, 7, 10, 40, 70, 200] {
                    assert_eq!(
                        nearest_in_mask(mask, a, k),
                        scanned(mask, a, k),
                        "{mask:#x} {a} {k}"
                    );
                }
            }
        }
        assert_eq!(nearest_in_mask(1, i64::MIN + 1, 5), Some(i64::MIN + 1));
    }
}
