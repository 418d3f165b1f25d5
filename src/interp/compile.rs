//! Compiles a checked program into the flat instructions the interpreter
//! runs: names resolved to device, position and part indices, variables to
//! frame slots, blocks to jumps, `PICK-AND-PLACE` expanded (its four
//! statements carry the call's span), `VIA` into one move per leg, and each
//! macro into a subroutine with a frame of its own (macros cannot recurse,
//! E1010, so frames nest at most as deep as there are macros).

use crate::cell::Criterion;
use crate::check::LineNames;
use crate::check::expand::expand_pick_and_place;
use crate::diag::{Code as DiagCode, Diagnostic, FileId, Span};
use crate::line::DeviceState;
use crate::syntax::ast::{self, BinOp, CondKind, ExprKind, Place, Program, Stmt, StmtKind};
use std::collections::HashMap;

/// An instruction's index in [`Code::instrs`].
pub type Pc = u32;
/// An index into [`Code::exprs`].
pub type ExprId = u32;
/// An index into [`Code::conds`].
pub type CondId = u32;
/// A variable's slot in the current frame.
pub type Slot = u32;

/// An integer expression.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    Const(i64),
    Slot(Slot),
    Neg(ExprId),
    Bin(BinOp, ExprId, ExprId),
    /// A variable plus a constant: `i+1`, `i-1`, `1+i`, folded from `Bin` so
    /// that `M[i+1]`, which every SELECT evaluates for each candidate, costs
    /// one step. Its overflow is the `Bin`'s (the same expression, E1012).
    SlotPlus(Slot, i64),
}

/// A position reference: a fixed position, or the device `M[e]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pos {
    Fixed(u32),
    Device { index: ExprId, span: Span },
}

/// A condition.
#[derive(Clone, Debug, PartialEq)]
pub enum Cond {
    Or(CondId, CondId),
    And(CondId, CondId),
    Not(CondId),
    /// `dev EQ state` (`equal`) or `dev NE state`, on the sensed state.
    Is {
        device: Pos,
        equal: bool,
        state: DeviceState,
    },
    /// `M[v + offset] EQ state` or `NE`: an `Is` whose device index is a
    /// variable or a variable plus a constant (`M[i]`, `M[i+1]`), folded so
    /// that a SELECT's candidates read their device in one step. `device` is
    /// the `Is`'s own, whose evaluation gives the errors (E1006, E1012).
    IsSlot {
        slot: Slot,
        offset: i64,
        device: Pos,
        equal: bool,
        state: DeviceState,
    },
    Holding,
    Empty,
}

/// Of a SELECT's condition: each device index it reads as a variable plus a
/// constant, `(slot, offset)`, once each; `None` when some index is another
/// expression. With these the interpreter can tell, before it tries any
/// candidate, that no candidate's condition can fail (E1006, E1012).
pub type Reads = Option<Box<[(Slot, i64)]>>;

/// One instruction. Statements that take time are `Move`, `Pickup`, `Place`;
/// everything else takes none.
#[derive(Clone, Debug, PartialEq)]
pub enum Instr {
    /// One leg of a MOVE; `from` only on the first leg.
    Move {
        holding: Option<u32>,
        from: Option<Pos>,
        to: Pos,
        criterion: Option<Criterion>,
        span: Span,
    },
    Pickup {
        part: u32,
        at: Pos,
        span: Span,
    },
    Place {
        part: u32,
        on: Pos,
        span: Span,
    },
    Start {
        device: Pos,
        span: Span,
    },
    Wait {
        cond: CondId,
        timeout: Option<f64>,
        span: Span,
    },
    /// Jump to `target` unless `cond` holds.
    Unless {
        cond: CondId,
        target: Pc,
    },
    Jump(Pc),
    /// `FOR var = from TO to`: evaluates both bounds once; jumps to `exit`
    /// when the range is empty.
    ForInit {
        var: Slot,
        end: Slot,
        from: ExprId,
        to: ExprId,
        exit: Pc,
    },
    /// The end of a FOR body: the next value, or fall through.
    ForNext {
        var: Slot,
        end: Slot,
        body: Pc,
    },
    /// `SELECT var IN from..to NEAREST WHERE cond`: binds the nearest
    /// candidate and falls into the body, else jumps to `otherwise`, else
    /// (no ELSE) waits for a device event and tries again.
    Select {
        var: Slot,
        from: ExprId,
        to: ExprId,
        cond: CondId,
        /// The device indices `cond` reads ([`Reads`]).
        reads: Reads,
        otherwise: Option<Pc>,
        span: Span,
    },
    /// A LOOP is entered: `mark` is the loop's progress mark.
    LoopEnter {
        mark: u32,
    },
    /// The end of a LOOP pass: back to `head`, or, if the pass spent no time
    /// and changed nothing, wait for the next device event first.
    LoopBack {
        mark: u32,
        head: Pc,
        span: Span,
    },
    /// A macro call: `target` indexes [`Code::macros`].
    Call {
        target: u32,
        args: Box<[ExprId]>,
        span: Span,
    },
    Return,
    Halt {
        span: Span,
    },
}

/// A compiled program.
#[derive(Clone, Debug, PartialEq)]
pub struct Code {
    pub instrs: Vec<Instr>,
    /// Per instruction, the span of the statement it belongs to.
    pub spans: Vec<Span>,
    pub exprs: Vec<(Expr, Span)>,
    pub conds: Vec<Cond>,
    /// Per macro: its entry point and frame size (parameters first).
    pub macros: Vec<(Pc, u32)>,
    /// The main program's frame size.
    pub main_frame: u32,
    /// The number of LOOP statements (their progress marks).
    pub loops: u32,
}

impl Code {
    /// The span of the statement at `pc` (an empty span past the end).
    pub fn span_at(&self, pc: Pc) -> Span {
        self.spans.get(pc as usize).copied().unwrap_or_default()
    }
}

struct Compiler<'a> {
    file: FileId,
    names: &'a LineNames,
    macro_index: HashMap<&'a str, usize>,
    code: Code,
    /// Variables in scope: name and slot, innermost last.
    scope: Vec<(&'a str, Slot)>,
    next_slot: Slot,
}

/// Compiles `program` against the line `names` (N = devices − 2). The program
/// must have passed [`crate::check::check`] with these names; a name that does
/// not resolve is reported all the same.
pub fn compile(
    file: FileId,
    program: &Program,
    names: &LineNames,
) -> Result<Code, Box<Diagnostic>> {
    let mut c = Compiler {
        file,
        names,
        macro_index: program
            .macros
            .iter()
            .enumerate()
            .map(|(i, m)| (&*m.name.text, i))
            .collect(),
        code: Code {
            instrs: Vec::new(),
            spans: Vec::new(),
            exprs: Vec::new(),
            conds: Vec::new(),
            macros: Vec::new(),
            main_frame: 0,
            loops: 0,
        },
        scope: Vec::new(),
        next_slot: 0,
    };
    c.block(&program.body)?;
    let end = program.body.last().map_or(Span::default(), |s| s.span);
    c.code.instrs.push(Instr::Halt {
        span: Span::new(end.end as usize, end.end as usize),
    });
    c.code.main_frame = c.next_slot;
    for m in &program.macros {
        c.scope.clear();
        c.next_slot = 0;
        for p in &m.params {
            let slot = c.slot();
            c.scope.push((&*p.text, slot));
        }
        let entry = c.pc();
        c.block(&m.body)?;
        c.emit(Instr::Return, m.span);
        c.code.macros.push((entry, c.next_slot));
    }
    Ok(c.code)
}

impl<'a> Compiler<'a> {
    fn pc(&self) -> Pc {
        self.code.instrs.len() as Pc
    }

    /// Appends an instruction of the statement at `span`.
    fn emit(&mut self, instr: Instr, span: Span) {
        self.code.instrs.push(instr);
        self.code.spans.push(span);
    }

    fn slot(&mut self) -> Slot {
        self.next_slot += 1;
        self.next_slot - 1
    }

    fn error(&self, code: DiagCode, span: Span, message: String) -> Box<Diagnostic> {
        Box::new(Diagnostic::new(code, self.file, span, message))
    }

    fn block(&mut self, body: &'a [Stmt]) -> Result<(), Box<Diagnostic>> {
        body.iter().try_for_each(|s| self.stmt(s))
    }

    /// A statement of a PICK-AND-PLACE expansion: owned, so nothing of it is
    /// kept past the call (simple statements keep no names).
    fn simple(&mut self, s: &Stmt) -> Result<(), Box<Diagnostic>> {
        let span = s.span;
        match &s.kind {
            StmtKind::Move {
                holding, from, to, ..
            } => {
                let holding = holding.as_ref().map(|p| self.part(p)).transpose()?;
                let from = from.as_ref().map(|p| self.pos(p)).transpose()?;
                let to = self.pos(to)?;
                self.emit(
                    Instr::Move {
                        holding,
                        from,
                        to,
                        criterion: None,
                        span,
                    },
                    span,
                );
            }
            StmtKind::Pickup { part, at } => {
                let (part, at) = (self.part(part)?, self.pos(at)?);
                self.emit(Instr::Pickup { part, at, span }, span);
            }
            StmtKind::Place { part, on } => {
                let (part, on) = (self.part(part)?, self.pos(on)?);
                self.emit(Instr::Place { part, on, span }, span);
            }
            _ => {}
        }
        Ok(())
    }

    fn stmt(&mut self, s: &'a Stmt) -> Result<(), Box<Diagnostic>> {
        let span = s.span;
        match &s.kind {
            StmtKind::Move {
                holding,
                from,
                to,
                via,
                minimize,
            } => {
                let holding = holding.as_ref().map(|p| self.part(p)).transpose()?;
                let mut from = from.as_ref().map(|p| self.pos(p)).transpose()?;
                let criterion = minimize.map(|c| match c {
                    ast::Criterion::Time => Criterion::Time,
                    ast::Criterion::Energy => Criterion::Energy,
                });
                for leg in via.iter().chain(std::iter::once(to)) {
                    let to = self.pos(leg)?;
                    self.emit(
                        Instr::Move {
                            holding,
                            from: from.take(),
                            to,
                            criterion,
                            span,
                        },
                        span,
                    );
                }
            }
            StmtKind::Pickup { .. } | StmtKind::Place { .. } => self.simple(s)?,
            StmtKind::PickAndPlace { .. } => {
                for e in expand_pick_and_place(s) {
                    self.simple(&e)?;
                }
            }
            StmtKind::Wait { cond, timeout } => {
                let cond = self.cond(cond)?;
                self.emit(
                    Instr::Wait {
                        cond,
                        timeout: timeout.map(|(t, _)| t),
                        span,
                    },
                    span,
                );
            }
            StmtKind::Start { device } => {
                let device = self.device(device)?;
                self.emit(Instr::Start { device, span }, span);
            }
            StmtKind::If { arms, otherwise } => {
                let mut to_end = Vec::new();
                for (cond, body) in arms {
                    let cond = self.cond(cond)?;
                    let test = self.pc() as usize;
                    self.emit(Instr::Unless { cond, target: 0 }, span);
                    self.block(body)?;
                    to_end.push(self.pc() as usize);
                    self.emit(Instr::Jump(0), span);
                    let next = self.pc();
                    self.code.instrs[test] = Instr::Unless { cond, target: next };
                }
                if let Some(body) = otherwise {
                    self.block(body)?;
                }
                let end = self.pc();
                for at in to_end {
                    self.code.instrs[at] = Instr::Jump(end);
                }
            }
            StmtKind::Loop { body } => {
                let mark = self.code.loops;
                self.code.loops += 1;
                self.emit(Instr::LoopEnter { mark }, span);
                let head = self.pc();
                self.block(body)?;
                self.emit(Instr::LoopBack { mark, head, span }, span);
            }
            StmtKind::For {
                var,
                from,
                to,
                body,
            } => {
                let (from, to) = (self.expr(from)?, self.expr(to)?);
                let (v, end) = (self.slot(), self.slot());
                let init = self.pc() as usize;
                self.emit(Instr::Jump(0), span);
                self.scope.push((&*var.text, v));
                let head = self.pc();
                self.block(body)?;
                self.scope.pop();
                self.emit(
                    Instr::ForNext {
                        var: v,
                        end,
                        body: head,
                    },
                    span,
                );
                let exit = self.pc();
                self.code.instrs[init] = Instr::ForInit {
                    var: v,
                    end,
                    from,
                    to,
                    exit,
                };
            }
            StmtKind::Select {
                var,
                from,
                to,
                cond,
                body,
                otherwise,
            } => {
                let (from, to) = (self.expr(from)?, self.expr(to)?);
                let v = self.slot();
                self.scope.push((&*var.text, v));
                let cond = self.cond(cond)?;
                let select = self.pc() as usize;
                self.emit(Instr::Jump(0), span);
                self.block(body)?;
                self.scope.pop();
                let mut target = None;
                if let Some(other) = otherwise {
                    let skip = self.pc() as usize;
                    self.emit(Instr::Jump(0), span);
                    target = Some(self.pc());
                    self.block(other)?;
                    let end = self.pc();
                    self.code.instrs[skip] = Instr::Jump(end);
                }
                let reads = self.reads(cond);
                self.code.instrs[select] = Instr::Select {
                    var: v,
                    from,
                    to,
                    cond,
                    reads,
                    otherwise: target,
                    span,
                };
            }
            StmtKind::Call { name, args } => {
                let Some(&m) = self.macro_index.get(&*name.text) else {
                    return Err(self.error(
                        DiagCode::E1004,
                        name.span,
                        format!("unknown macro `{}`", name.text),
                    ));
                };
                let args = args
                    .iter()
                    .map(|a| self.expr(a))
                    .collect::<Result<Box<[_]>, _>>()?;
                self.emit(
                    Instr::Call {
                        target: m as u32,
                        args,
                        span,
                    },
                    span,
                );
            }
            StmtKind::Halt => self.emit(Instr::Halt { span }, span),
            StmtKind::Error => {
                return Err(self.error(
                    DiagCode::E0101,
                    span,
                    "this statement did not parse".to_string(),
                ));
            }
        }
        Ok(())
    }

    fn part(&self, p: &ast::Name) -> Result<u32, Box<Diagnostic>> {
        match self.names.parts.iter().position(|n| *n == *p.text) {
            Some(i) => Ok(i as u32),
            None => Err(self.error(
                DiagCode::E1003,
                p.span,
                format!("unknown part `{}`", p.text),
            )),
        }
    }

    fn var(&self, name: &str) -> Option<Slot> {
        self.scope
            .iter()
            .rev()
            .find(|(n, _)| *n == name)
            .map(|&(_, s)| s)
    }

    fn push_expr(&mut self, e: Expr, span: Span) -> ExprId {
        self.code.exprs.push((e, span));
        self.code.exprs.len() as ExprId - 1
    }

    /// A position: a variable in scope names `M[var]`; else a device, else an
    /// extra position.
    fn pos(&mut self, p: &Place) -> Result<Pos, Box<Diagnostic>> {
        match p {
            Place::Indexed { index, span } => Ok(Pos::Device {
                index: self.expr(index)?,
                span: *span,
            }),
            Place::Named(n) => {
                if !n.quoted
                    && let Some(slot) = self.var(&n.text)
                {
                    let index = self.push_expr(Expr::Slot(slot), n.span);
                    return Ok(Pos::Device {
                        index,
                        span: n.span,
                    });
                }
                let devices = &self.names.devices;
                let found = devices.iter().position(|d| *d == *n.text).or_else(|| {
                    self.names
                        .positions
                        .iter()
                        .position(|d| *d == *n.text)
                        .map(|i| i + devices.len())
                });
                match found {
                    Some(i) => Ok(Pos::Fixed(i as u32)),
                    None => Err(self.error(
                        DiagCode::E1002,
                        n.span,
                        format!("unknown position `{}`", n.text),
                    )),
                }
            }
        }
    }

    /// A device: a position that is one of the line's devices.
    fn device(&mut self, p: &Place) -> Result<Pos, Box<Diagnostic>> {
        let pos = self.pos(p)?;
        match pos {
            Pos::Fixed(i) if i as usize >= self.names.devices.len() => Err(self.error(
                DiagCode::E1011,
                p.span(),
                "this position is not a device".to_string(),
            )),
            _ => Ok(pos),
        }
    }

    fn expr(&mut self, e: &ast::Expr) -> Result<ExprId, Box<Diagnostic>> {
        let compiled = match &e.kind {
            ExprKind::Int(v) => Expr::Const(*v),
            ExprKind::Var(name) => match self.var(name) {
                Some(slot) => Expr::Slot(slot),
                None => {
                    let n = self.names.devices.len() as i64 - 2;
                    match &**name {
                        "N" => Expr::Const(n),
                        "F" => Expr::Const(n + 1),
                        _ => {
                            return Err(self.error(
                                DiagCode::E1007,
                                e.span,
                                format!("unknown variable `{name}`"),
                            ));
                        }
                    }
                }
            },
            ExprKind::Neg(a) => Expr::Neg(self.expr(a)?),
            ExprKind::Paren(a) => return self.expr(a),
            ExprKind::Binary(op, ab) => {
                let (a, b) = (self.expr(&ab.0)?, self.expr(&ab.1)?);
                let exprs = &self.code.exprs;
                match (op, &exprs[a as usize].0, &exprs[b as usize].0) {
                    (BinOp::Add, &Expr::Slot(v), &Expr::Const(c))
                    | (BinOp::Add, &Expr::Const(c), &Expr::Slot(v)) => Expr::SlotPlus(v, c),
                    // x - c = x + (-c), except for the one c whose negation
                    // overflows.
                    (BinOp::Sub, &Expr::Slot(v), &Expr::Const(c)) if c != i64::MIN => {
                        Expr::SlotPlus(v, -c)
                    }
                    _ => Expr::Bin(*op, a, b),
                }
            }
            ExprKind::Error => {
                return Err(self.error(
                    DiagCode::E0101,
                    e.span,
                    "this expression did not parse".to_string(),
                ));
            }
        };
        Ok(self.push_expr(compiled, e.span))
    }

    fn cond(&mut self, c: &ast::Cond) -> Result<CondId, Box<Diagnostic>> {
        let compiled = match &c.kind {
            CondKind::Or(ab) => {
                let (a, b) = (self.cond(&ab.0)?, self.cond(&ab.1)?);
                Cond::Or(a, b)
            }
            CondKind::And(ab) => {
                let (a, b) = (self.cond(&ab.0)?, self.cond(&ab.1)?);
                Cond::And(a, b)
            }
            CondKind::Not(a) => Cond::Not(self.cond(a)?),
            CondKind::Paren(a) => return self.cond(a),
            CondKind::Is {
                device,
                equal,
                state,
                ..
            } => {
                let device = self.device(device)?;
                let state = match state {
                    ast::DeviceState::Free => DeviceState::Free,
                    ast::DeviceState::Ready => DeviceState::Ready,
                    ast::DeviceState::Working => DeviceState::Working,
                };
                let equal = *equal;
                let folded = match device {
                    Pos::Device { index, .. } => match self.code.exprs[index as usize].0 {
                        Expr::Slot(slot) => Some((slot, 0)),
                        Expr::SlotPlus(slot, offset) => Some((slot, offset)),
                        _ => None,
                    },
                    Pos::Fixed(_) => None,
                };
                match folded {
                    Some((slot, offset)) => Cond::IsSlot {
                        slot,
                        offset,
                        device,
                        equal,
                        state,
                    },
                    None => Cond::Is {
                        device,
                        equal,
                        state,
                    },
                }
            }
            CondKind::Holding => Cond::Holding,
            CondKind::Empty => Cond::Empty,
            CondKind::Error => {
                return Err(self.error(
                    DiagCode::E0101,
                    c.span,
                    "this condition did not parse".to_string(),
                ));
            }
        };
        self.code.conds.push(compiled);
        Ok(self.code.conds.len() as CondId - 1)
    }

    /// The device indices condition `c` reads ([`Reads`]).
    fn reads(&self, c: CondId) -> Reads {
        let mut reads = Vec::new();
        let mut todo = vec![c];
        while let Some(c) = todo.pop() {
            match self.code.conds[c as usize] {
                Cond::Or(a, b) | Cond::And(a, b) => todo.extend([a, b]),
                Cond::Not(a) => todo.push(a),
                Cond::IsSlot { slot, offset, .. } => {
                    if !reads.contains(&(slot, offset)) {
                        reads.push((slot, offset));
                    }
                }
                Cond::Is {
                    device: Pos::Device { .. },
                    ..
                } => return None,
                // A fixed device is one of the line's (E1011).
                Cond::Is { .. } | Cond::Holding | Cond::Empty => {}
            }
        }
        Some(reads.into_boxed_slice())
    }
}
