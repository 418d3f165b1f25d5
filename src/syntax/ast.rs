//! The abstract syntax tree of a TORPL program. Every node carries its span;
//! parts that did not parse are `Error` nodes, so a tree always exists.

use crate::diag::Span;
use smol_str::SmolStr;

/// A whole program (TORPL.md section 2, `program`).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Program {
    pub name: Option<Name>,
    /// The `CELL "file"` line: the path without quotes, and the span of the string.
    pub cell: Option<(String, Span)>,
    pub macros: Vec<Macro>,
    pub body: Vec<Stmt>,
    /// Whether the file ends with `END PROGRAM`.
    pub end_program: bool,
}

impl Program {
    /// The statements of the main body, then of each macro, in order.
    pub fn bodies(&self) -> impl Iterator<Item = &[Stmt]> {
        std::iter::once(self.body.as_slice()).chain(self.macros.iter().map(|m| m.body.as_slice()))
    }
}

/// A name as written: bare (`lathe_B`) or quoted (`"0-position"`, without the quotes).
#[derive(Clone, Debug, PartialEq)]
pub struct Name {
    /// Inline up to 23 bytes, as nearly every name is: no allocation per name.
    pub text: SmolStr,
    pub quoted: bool,
    pub span: Span,
}

/// `MACRO name(params) body END MACRO`.
#[derive(Clone, Debug, PartialEq)]
pub struct Macro {
    pub name: Name,
    pub params: Vec<Name>,
    pub body: Vec<Stmt>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Stmt {
    pub kind: StmtKind,
    pub span: Span,
}

/// The criterion of `MINIMIZE`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Criterion {
    Time,
    Energy,
}

#[derive(Clone, Debug, PartialEq)]
pub enum StmtKind {
    /// `MOVE EMPTY|HOLDING part [FROM p] TO q [VIA ...] [MINIMIZE ...]`; `holding` is
    /// `None` for EMPTY.
    Move {
        holding: Option<Name>,
        /// Boxed, as are the bounds and condition of FOR and SELECT below: rare
        /// or few, they would otherwise make every statement of a block as
        /// large as the largest (240 bytes, against 136).
        from: Option<Box<Place>>,
        to: Place,
        via: Vec<Place>,
        minimize: Option<Criterion>,
    },
    Pickup {
        part: Name,
        at: Place,
    },
    Place {
        part: Name,
        on: Place,
    },
    /// `WAIT FOR cond [TIMEOUT seconds]`.
    Wait {
        cond: Cond,
        timeout: Option<(f64, Span)>,
    },
    Start {
        device: Place,
    },
    /// `PICK-AND-PLACE part FROM a TO b`, expanded by [`crate::check`].
    PickAndPlace {
        part: Name,
        from: Place,
        to: Place,
    },
    /// `IF c THEN ... {ELSIF c THEN ...} [ELSE ...] END IF`.
    If {
        arms: Vec<(Cond, Vec<Stmt>)>,
        otherwise: Option<Vec<Stmt>>,
    },
    Loop {
        body: Vec<Stmt>,
    },
    For {
        var: Name,
        from: Box<Expr>,
        to: Box<Expr>,
        body: Vec<Stmt>,
    },
    /// `SELECT var IN from..to NEAREST WHERE cond body [ELSE ...] END SELECT`.
    Select {
        var: Name,
        from: Box<Expr>,
        to: Box<Expr>,
        cond: Box<Cond>,
        body: Vec<Stmt>,
        otherwise: Option<Vec<Stmt>>,
    },
    Call {
        name: Name,
        args: Vec<Expr>,
    },
    Halt,
    /// A statement that did not parse; its diagnostic was reported.
    Error,
}

impl Stmt {
    /// The blocks directly inside this statement: an IF's arms and ELSE, a
    /// LOOP's, FOR's or SELECT's body and a SELECT's ELSE.
    pub fn blocks(&self) -> Vec<&[Stmt]> {
        self.each_block().collect()
    }

    /// [`Stmt::blocks`] without the vector: the tree walks ask every
    /// statement for its blocks, and most have none.
    pub fn each_block(&self) -> impl Iterator<Item = &[Stmt]> {
        let no_arms: &[(Cond, Vec<Stmt>)] = &[];
        let (first, arms, otherwise) = match &self.kind {
            StmtKind::If { arms, otherwise } => (None, arms.as_slice(), otherwise.as_deref()),
            StmtKind::Loop { body } | StmtKind::For { body, .. } => {
                (Some(body.as_slice()), no_arms, None)
            }
            StmtKind::Select {
                body, otherwise, ..
            } => (Some(body.as_slice()), no_arms, otherwise.as_deref()),
            _ => (None, no_arms, None),
        };
        first
            .into_iter()
            .chain(arms.iter().map(|(_, b)| b.as_slice()))
            .chain(otherwise)
    }
}

/// Calls `f` on every statement of `body`, nested ones included, in order.
pub fn walk<'a>(body: &'a [Stmt], f: &mut impl FnMut(&'a Stmt)) {
    for s in body {
        f(s);
        for b in s.each_block() {
            walk(b, f);
        }
    }
}

/// A position or device reference: a name, or `M[expr]`.
#[derive(Clone, Debug, PartialEq)]
pub enum Place {
    Named(Name),
    Indexed { index: Expr, span: Span },
}

impl Place {
    pub fn span(&self) -> Span {
        match self {
            Place::Named(n) => n.span,
            Place::Indexed { span, .. } => *span,
        }
    }
}

/// A device state in a condition (eq. 15-21).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DeviceState {
    /// A, "not work-free".
    Free,
    /// B, "not work-not free".
    Ready,
    /// C, "work-not free".
    Working,
}

impl DeviceState {
    /// The paper's quoted name of the state.
    pub fn paper_name(self) -> &'static str {
        match self {
            DeviceState::Free => "not work-free",
            DeviceState::Ready => "not work-not free",
            DeviceState::Working => "work-not free",
        }
    }

    pub fn keyword(self) -> &'static str {
        match self {
            DeviceState::Free => "FREE",
            DeviceState::Ready => "READY",
            DeviceState::Working => "WORKING",
        }
    }

    pub fn from_paper_name(s: &str) -> Option<DeviceState> {
        [DeviceState::Free, DeviceState::Ready, DeviceState::Working]
            .into_iter()
            .find(|d| d.paper_name() == s)
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Cond {
    pub kind: CondKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum CondKind {
    /// Both operands in one box: one allocation, not two.
    Or(Box<(Cond, Cond)>),
    And(Box<(Cond, Cond)>),
    Not(Box<Cond>),
    Paren(Box<Cond>),
    /// `dev EQ state` (`equal`) or `dev NE state`; `quoted` keeps the paper's spelling.
    Is {
        device: Place,
        equal: bool,
        state: DeviceState,
        quoted: bool,
    },
    Holding,
    Empty,
    Error,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
}

impl BinOp {
    /// `a op b`, or `None` where it overflows 64 bits: the one definition of
    /// TORPL's arithmetic, for the checks, the tree and the interpreter.
    #[inline]
    pub fn apply(self, a: i64, b: i64) -> Option<i64> {
        match self {
            BinOp::Add => a.checked_add(b),
            BinOp::Sub => a.checked_sub(b),
            BinOp::Mul => a.checked_mul(b),
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    Int(i64),
    /// A loop, SELECT or macro variable, or `N` / `F`.
    Var(SmolStr),
    Neg(Box<Expr>),
    /// Both operands in one box: one allocation, not two (`M[i+1]` is one
    /// on nearly every line of a program).
    Binary(BinOp, Box<(Expr, Expr)>),
    Paren(Box<Expr>),
    Error,
}

impl Expr {
    /// The expression's value in checked arithmetic, with `var` giving each
    /// variable's; `None` for a variable `var` does not know, an error node
    /// or an overflow.
    pub fn eval(&self, var: &impl Fn(&str) -> Option<i64>) -> Option<i64> {
        match &self.kind {
            ExprKind::Int(v) => Some(*v),
            ExprKind::Var(name) => var(name),
            ExprKind::Neg(a) => a.eval(var)?.checked_neg(),
            ExprKind::Paren(a) => a.eval(var),
            ExprKind::Binary(op, ab) => op.apply(ab.0.eval(var)?, ab.1.eval(var)?),
            ExprKind::Error => None,
        }
    }
}

/// Sets every span in the tree to the empty span at 0: for comparing trees by
/// structure alone (the formatter's round-trip tests).
pub fn erase_spans(program: &mut Program) {
    program_spans_mut(program, &mut |sp| *sp = Span::default());
}

/// Calls `f` on every span of the program's tree.
pub fn program_spans_mut(program: &mut Program, f: &mut impl FnMut(&mut Span)) {
    if let Some(n) = &mut program.name {
        f(&mut n.span);
    }
    if let Some((_, sp)) = &mut program.cell {
        f(sp);
    }
    for m in &mut program.macros {
        f(&mut m.span);
        f(&mut m.name.span);
        m.params.iter_mut().for_each(|n| f(&mut n.span));
        m.body.iter_mut().for_each(|s| stmt_spans_mut(s, f));
    }
    program.body.iter_mut().for_each(|s| stmt_spans_mut(s, f));
}

/// Calls `f` on every span of a statement's tree, nested statements included
/// (the incremental reparse moves the statements after an edit with it).
pub fn stmt_spans_mut(s: &mut Stmt, f: &mut impl FnMut(&mut Span)) {
    fn place(p: &mut Place, f: &mut impl FnMut(&mut Span)) {
        match p {
            Place::Named(n) => f(&mut n.span),
            Place::Indexed { index, span } => {
                f(span);
                expr(index, f);
            }
        }
    }
    fn expr(e: &mut Expr, f: &mut impl FnMut(&mut Span)) {
        f(&mut e.span);
        match &mut e.kind {
            ExprKind::Neg(a) | ExprKind::Paren(a) => expr(a, f),
            ExprKind::Binary(_, ab) => {
                let (a, b) = &mut **ab;
                expr(a, f);
                expr(b, f);
            }
            ExprKind::Int(_) | ExprKind::Var(_) | ExprKind::Error => {}
        }
    }
    fn cond(c: &mut Cond, f: &mut impl FnMut(&mut Span)) {
        f(&mut c.span);
        match &mut c.kind {
            CondKind::Or(ab) | CondKind::And(ab) => {
                let (a, b) = &mut **ab;
                cond(a, f);
                cond(b, f);
            }
            CondKind::Not(a) | CondKind::Paren(a) => cond(a, f),
            CondKind::Is { device, .. } => place(device, f),
            CondKind::Holding | CondKind::Empty | CondKind::Error => {}
        }
    }
    fn stmts(body: &mut [Stmt], f: &mut impl FnMut(&mut Span)) {
        body.iter_mut().for_each(|s| stmt_spans_mut(s, f));
    }
    f(&mut s.span);
    match &mut s.kind {
        StmtKind::Move {
            holding,
            from,
            to,
            via,
            ..
        } => {
            if let Some(n) = holding {
                f(&mut n.span);
            }
            if let Some(p) = from {
                place(p, f);
            }
            place(to, f);
            via.iter_mut().for_each(|p| place(p, f));
        }
        StmtKind::Pickup { part, at: p } | StmtKind::Place { part, on: p } => {
            f(&mut part.span);
            place(p, f);
        }
        StmtKind::Wait { cond: c, timeout } => {
            cond(c, f);
            if let Some((_, sp)) = timeout {
                f(sp);
            }
        }
        StmtKind::Start { device } => place(device, f),
        StmtKind::PickAndPlace { part, from, to } => {
            f(&mut part.span);
            place(from, f);
            place(to, f);
        }
        StmtKind::If { arms, otherwise } => {
            for (c, b) in arms {
                cond(c, f);
                stmts(b, f);
            }
            if let Some(b) = otherwise {
                stmts(b, f);
            }
        }
        StmtKind::Loop { body } => stmts(body, f),
        StmtKind::For {
            var,
            from,
            to,
            body,
        } => {
            f(&mut var.span);
            expr(from, f);
            expr(to, f);
            stmts(body, f);
        }
        StmtKind::Select {
            var,
            from,
            to,
            cond: c,
            body,
            otherwise,
        } => {
            f(&mut var.span);
            expr(from, f);
            expr(to, f);
            cond(c, f);
            stmts(body, f);
            if let Some(b) = otherwise {
                stmts(b, f);
            }
        }
        StmtKind::Call { name, args } => {
            f(&mut name.span);
            args.iter_mut().for_each(|e| expr(e, f));
        }
        StmtKind::Halt | StmtKind::Error => {}
    }
}
