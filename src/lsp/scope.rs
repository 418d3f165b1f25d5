//! What each name of a program binds to: macros and their calls, macro
//! parameters, `FOR` and `SELECT` variables and their uses, and every place
//! (device or position reference) with the scope it is in. Shared by
//! references, rename, completion and semantic tokens; knows nothing of the
//! protocol.
//!
//! Scopes are those of the checker ([`crate::check`]): a macro's body sees its
//! parameters only; a `FOR`'s bounds are in the outer scope and its body in
//! the inner; a `SELECT`'s condition and body see its variable, its `ELSE`
//! does not. An inner binding of the same name hides an outer one. A bare
//! name used as a position that is a variable in scope (`MOVE EMPTY TO k`)
//! is a use of the variable.

use crate::diag::Span;
use crate::syntax::Program;
use crate::syntax::ast::*;
use smol_str::SmolStr;

/// What a binding is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Macro,
    Parameter,
    /// A `FOR` or `SELECT` variable.
    Variable,
}

/// A name and every use of it.
#[derive(Clone, Debug)]
pub struct Binding {
    pub kind: Kind,
    pub name: SmolStr,
    /// Where it is defined: the macro's or variable's name.
    pub def: Span,
    /// Where it is used.
    pub refs: Vec<Span>,
    /// Where it can be used: the macro, the loop statement.
    pub visible: Span,
}

/// A device or position reference.
#[derive(Clone, Copy, Debug)]
pub struct PlaceUse<'a> {
    pub place: &'a Place,
}

/// The bindings of a program and its places.
#[derive(Debug, Default)]
pub struct Scopes<'a> {
    pub bindings: Vec<Binding>,
    /// Every place that is not a variable, in source order.
    pub places: Vec<PlaceUse<'a>>,
    /// Every part name of a MOVE HOLDING, PICKUP, PLACE, PICK-AND-PLACE.
    pub parts: Vec<&'a Name>,
    /// Uses of `N` and `F`.
    pub constants: Vec<Span>,
}

impl Scopes<'_> {
    /// The binding whose definition or one of whose uses contains `at`.
    pub fn at(&self, at: usize) -> Option<&Binding> {
        let hit = |s: &Span| s.start as usize <= at && at <= s.end as usize;
        self.bindings
            .iter()
            .find(|b| hit(&b.def) || b.refs.iter().any(hit))
    }

    /// The parameters and variables visible at `at`, innermost first.
    pub fn visible_at(&self, at: usize) -> Vec<&Binding> {
        let mut found: Vec<&Binding> = self
            .bindings
            .iter()
            .filter(|b| b.kind != Kind::Macro)
            .filter(|b| b.visible.start as usize <= at && at <= b.visible.end as usize)
            .collect();
        found.sort_by_key(|b| std::cmp::Reverse(b.visible.start));
        found.dedup_by(|a, b| a.name == b.name);
        found
    }
}

/// Resolves every name of `program`.
pub fn resolve(program: &Program) -> Scopes<'_> {
    let mut r = Resolver {
        scopes: Scopes::default(),
        stack: Vec::new(),
        calls: Vec::new(),
    };
    for m in &program.macros {
        r.scopes.bindings.push(Binding {
            kind: Kind::Macro,
            name: m.name.text.clone(),
            def: m.name.span,
            refs: Vec::new(),
            visible: m.span,
        });
    }
    for m in &program.macros {
        let mark = r.stack.len();
        for p in &m.params {
            r.bind(Kind::Parameter, p, m.span);
        }
        r.block(&m.body);
        r.stack.truncate(mark);
    }
    r.block(&program.body);
    // Calls find their macro by name, wherever they are.
    let calls = std::mem::take(&mut r.calls);
    for (name, span) in calls {
        if let Some(b) = r
            .scopes
            .bindings
            .iter_mut()
            .find(|b| b.kind == Kind::Macro && b.name == name)
        {
            b.refs.push(span);
        }
    }
    r.scopes
}

struct Resolver<'a> {
    scopes: Scopes<'a>,
    /// The bindings in scope: (name, index into `bindings`).
    stack: Vec<(SmolStr, usize)>,
    /// Every call: the macro's name and the span of the name.
    calls: Vec<(SmolStr, Span)>,
}

impl<'a> Resolver<'a> {
    fn bind(&mut self, kind: Kind, name: &Name, visible: Span) {
        self.stack
            .push((name.text.clone(), self.scopes.bindings.len()));
        self.scopes.bindings.push(Binding {
            kind,
            name: name.text.clone(),
            def: name.span,
            refs: Vec::new(),
            visible,
        });
    }

    fn lookup(&self, name: &str) -> Option<usize> {
        self.stack
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .map(|(_, i)| *i)
    }

    fn block(&mut self, body: &'a [Stmt]) {
        for s in body {
            self.stmt(s);
        }
    }

    fn stmt(&mut self, s: &'a Stmt) {
        match &s.kind {
            StmtKind::Move {
                holding,
                from,
                to,
                via,
                ..
            } => {
                self.scopes.parts.extend(holding.iter());
                if let Some(p) = from {
                    self.place(p);
                }
                self.place(to);
                for p in via {
                    self.place(p);
                }
            }
            StmtKind::Pickup { part, at: p } | StmtKind::Place { part, on: p } => {
                self.scopes.parts.push(part);
                self.place(p);
            }
            StmtKind::PickAndPlace { part, from, to } => {
                self.scopes.parts.push(part);
                self.place(from);
                self.place(to);
            }
            StmtKind::Wait { cond, .. } => self.cond(cond),
            StmtKind::Start { device } => self.place(device),
            StmtKind::If { arms, otherwise } => {
                for (c, b) in arms {
                    self.cond(c);
                    self.block(b);
                }
                if let Some(b) = otherwise {
                    self.block(b);
                }
            }
            StmtKind::Loop { body } => self.block(body),
            StmtKind::For {
                var,
                from,
                to,
                body,
            } => {
                self.expr(from);
                self.expr(to);
                let mark = self.stack.len();
                self.bind(Kind::Variable, var, s.span);
                self.block(body);
                self.stack.truncate(mark);
            }
            StmtKind::Select {
                var,
                from,
                to,
                cond,
                body,
                otherwise,
            } => {
                self.expr(from);
                self.expr(to);
                let mark = self.stack.len();
                // Visible from the variable to the end of the body (not the ELSE).
                let end = body.last().map_or(cond.span.end, |b| b.span.end);
                self.bind(
                    Kind::Variable,
                    var,
                    Span::new(s.span.start as usize, end as usize),
                );
                self.cond(cond);
                self.block(body);
                self.stack.truncate(mark);
                if let Some(b) = otherwise {
                    self.block(b);
                }
            }
            StmtKind::Call { name, args } => {
                self.calls.push((name.text.clone(), name.span));
                for a in args {
                    self.expr(a);
                }
            }
            StmtKind::Halt | StmtKind::Error => {}
        }
    }

    fn place(&mut self, p: &'a Place) {
        match p {
            Place::Named(n) if !n.quoted => match self.lookup(&n.text) {
                Some(i) => self.scopes.bindings[i].refs.push(n.span),
                None => self.scopes.places.push(PlaceUse { place: p }),
            },
            Place::Named(_) => self.scopes.places.push(PlaceUse { place: p }),
            Place::Indexed { index, .. } => {
                self.expr(index);
                self.scopes.places.push(PlaceUse { place: p });
            }
        }
    }

    fn cond(&mut self, c: &'a Cond) {
        match &c.kind {
            CondKind::Or(ab) | CondKind::And(ab) => {
                self.cond(&ab.0);
                self.cond(&ab.1);
            }
            CondKind::Not(a) | CondKind::Paren(a) => self.cond(a),
            CondKind::Is { device, .. } => self.place(device),
            CondKind::Holding | CondKind::Empty | CondKind::Error => {}
        }
    }

    fn expr(&mut self, e: &'a Expr) {
        match &e.kind {
            ExprKind::Var(name) => match self.lookup(name) {
                Some(i) => self.scopes.bindings[i].refs.push(e.span),
                None if name == "N" || name == "F" => self.scopes.constants.push(e.span),
                None => {}
            },
            ExprKind::Neg(a) | ExprKind::Paren(a) => self.expr(a),
            ExprKind::Binary(_, ab) => {
                self.expr(&ab.0);
                self.expr(&ab.1);
            }
            ExprKind::Int(_) | ExprKind::Error => {}
        }
    }
}
