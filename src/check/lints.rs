//! Warnings that need no exploration (Wxxxx): unused macros and positions,
//! unreachable statements, a START that does not follow a PLACE on its
//! device, a device with a start signal that is never started, a LOOP that
//! never spends time.

use crate::cell::{Cell, StartMode};
use crate::diag::{Code, Diagnostic, FileId, Span};
use crate::syntax::ast::{Expr, ExprKind, Place, Program, Stmt, StmtKind, walk};
use crate::syntax::fmt::place_text;
use std::collections::{HashMap, HashSet};

/// Every warning of `program`; `cell` adds those that need the line.
pub fn lint(file: FileId, program: &Program, cell: Option<&Cell>) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    let bodies: Vec<&[Stmt]> = program.bodies().collect();
    unused_macros(file, program, &bodies, &mut out);
    let devices = Devices::new(program, cell);
    for body in &bodies {
        unreachable(file, body, &mut out);
    }
    starts(file, &program.body, &[], &devices, &mut out);
    for m in &program.macros {
        let params: Vec<&str> = m.params.iter().map(|p| p.text.as_str()).collect();
        starts(file, &m.body, &params, &devices, &mut out);
    }
    busy_loops(file, program, &mut out);
    if let Some(cell) = cell {
        unused_positions(file, program, &bodies, cell, &mut out);
        never_started(file, &bodies, cell, &mut out);
    }
    out
}

fn unused_macros(file: FileId, program: &Program, bodies: &[&[Stmt]], out: &mut Vec<Diagnostic>) {
    let mut called = HashSet::new();
    for body in bodies {
        walk(body, &mut |s| {
            if let StmtKind::Call { name, .. } = &s.kind {
                called.insert(name.text.to_string());
            }
        });
    }
    for m in &program.macros {
        if !called.contains(&*m.name.text) {
            out.push(Diagnostic::new(
                Code::W0001,
                file,
                m.name.span,
                format!("macro `{}` is never called", m.name.text),
            ));
        }
    }
}

/// W0003: what follows a HALT or a LOOP in the same block.
fn unreachable(file: FileId, body: &[Stmt], out: &mut Vec<Diagnostic>) {
    for (i, s) in body.iter().enumerate() {
        for b in s.each_block() {
            unreachable(file, b, out);
        }
        let ends = match &s.kind {
            StmtKind::Halt => Some("HALT ends the program"),
            StmtKind::Loop { .. } => Some("a LOOP runs until the experiment ends"),
            _ => None,
        };
        if let (Some(why), Some(next)) = (ends, body.get(i + 1)) {
            let last = body.last().map_or(next.span, |l| l.span);
            out.push(
                Diagnostic::new(
                    Code::W0003,
                    file,
                    next.span.cover(last),
                    "no run reaches this".to_string(),
                )
                .label(s.span, why),
            );
            return;
        }
    }
}

/// Which device a place names, as far as the lints can tell.
#[derive(Clone, Debug)]
enum Device<'a> {
    /// Its index in the line.
    At(i64),
    /// Not known without running the program (a variable's value, or no
    /// cell): the place, the same device as another whose text is the same.
    Text(&'a Place),
    /// A name that is no device of the cell (E1001 reports it).
    Unknown,
}

impl PartialEq for Device<'_> {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Device::At(a), Device::At(b)) => a == b,
            // The same tree makes the same text; the texts are written out
            // only where the trees differ (`M[(i)]` and `M[i]`, say).
            (Device::Text(a), Device::Text(b)) => {
                same_place(a, b) || place_text(a) == place_text(b)
            }
            (Device::Unknown, Device::Unknown) => true,
            _ => false,
        }
    }
}

/// Whether two places are the same tree, spans aside (so that their texts
/// are the same).
fn same_place(a: &Place, b: &Place) -> bool {
    match (a, b) {
        (Place::Named(m), Place::Named(n)) => m.text == n.text && m.quoted == n.quoted,
        (Place::Indexed { index: i, .. }, Place::Indexed { index: j, .. }) => same_expr(i, j),
        _ => false,
    }
}

/// Whether two expressions are the same tree, spans aside.
fn same_expr(a: &Expr, b: &Expr) -> bool {
    match (&a.kind, &b.kind) {
        (ExprKind::Int(x), ExprKind::Int(y)) => x == y,
        (ExprKind::Var(x), ExprKind::Var(y)) => x == y,
        (ExprKind::Neg(x), ExprKind::Neg(y)) | (ExprKind::Paren(x), ExprKind::Paren(y)) => {
            same_expr(x, y)
        }
        (ExprKind::Binary(o, xy), ExprKind::Binary(p, uv)) => {
            o == p && same_expr(&xy.0, &uv.0) && same_expr(&xy.1, &uv.1)
        }
        (ExprKind::Error, ExprKind::Error) => true,
        _ => false,
    }
}

/// What the lints know of the line's devices, and the program's macros.
struct Devices<'a> {
    cell: Option<&'a Cell>,
    macros: HashMap<&'a str, &'a crate::syntax::ast::Macro>,
}

impl<'a> Devices<'a> {
    fn new(program: &'a Program, cell: Option<&'a Cell>) -> Devices<'a> {
        Devices {
            cell,
            macros: program.macros.iter().map(|m| (&*m.name.text, m)).collect(),
        }
    }

    /// The device `p` names where the variables have the values `env`
    /// (`None`: unknown).
    fn of(&self, p: &'a Place, env: &[(&str, Option<i64>)]) -> Device<'a> {
        let var = |name: &str| -> Option<Option<i64>> {
            if let Some((_, v)) = env.iter().rev().find(|(n, _)| *n == name) {
                return Some(*v);
            }
            let n = self.cell.map(|c| c.devices.len() as i64 - 2);
            match name {
                "N" => Some(n),
                "F" => Some(n.map(|n| n + 1)),
                _ => None,
            }
        };
        let known = |v: Option<i64>| v.map_or(Device::Text(p), Device::At);
        match p {
            Place::Named(n) => match (var(&n.text), self.cell) {
                (Some(v), _) => known(v),
                (None, Some(cell)) => cell
                    .device_index(&n.text)
                    .map_or(Device::Unknown, |i| Device::At(i as i64)),
                (None, None) => Device::Text(p),
            },
            Place::Indexed { index, .. } => known(index.eval(&|name| var(name).flatten())),
        }
    }

    /// The device the last operation of `s` places a part on, if it is a
    /// PLACE (or a PICK-AND-PLACE), or a call of a macro whose body ends in
    /// one (followed through the arguments' values). `depth` bounds the calls
    /// followed, so that a recursive macro (E1010) ends the search.
    fn placed(&self, s: &'a Stmt, env: &[(&str, Option<i64>)], depth: usize) -> Option<Device<'a>> {
        match &s.kind {
            StmtKind::Place { on: p, .. } | StmtKind::PickAndPlace { to: p, .. } => {
                Some(self.of(p, env))
            }
            StmtKind::Call { name, args } if depth > 0 => {
                let m = self.macros.get(&*name.text)?;
                let inner: Vec<(&str, Option<i64>)> = m
                    .params
                    .iter()
                    .zip(args)
                    .map(|(p, a)| {
                        let value = a.eval(&|n| {
                            env.iter()
                                .rev()
                                .find(|(v, _)| *v == n)
                                .and_then(|(_, x)| *x)
                        });
                        (p.text.as_str(), value)
                    })
                    .collect();
                self.placed(m.body.last()?, &inner, depth - 1)
            }
            _ => None,
        }
    }
}

/// W0004: a START whose previous statement is not a PLACE on its device,
/// looking into the macro a call before it runs (the PLACE may end its body).
/// `params` are the variables of the body (a macro's parameters), whose
/// values are not known here.
fn starts<'a>(
    file: FileId,
    body: &'a [Stmt],
    params: &[&str],
    devices: &Devices<'a>,
    out: &mut Vec<Diagnostic>,
) {
    let env: Vec<(&str, Option<i64>)> = params.iter().map(|p| (*p, None)).collect();
    walk_blocks(body, &mut |block| {
        let mut previous: Option<&Stmt> = None;
        for s in block {
            if let StmtKind::Start { device } = &s.kind {
                let target = devices.of(device, &env);
                let placed = previous.and_then(|p| devices.placed(p, &env, devices.macros.len()));
                let fine = match (&target, &placed) {
                    // A name that did not resolve has its own error.
                    (Device::Unknown, _) | (_, Some(Device::Unknown)) => true,
                    (_, None) => false,
                    (t, Some(p)) => {
                        t == p
                            || matches!(
                                (t, p),
                                (Device::At(_), Device::Text(_)) | (Device::Text(_), Device::At(_))
                            )
                    }
                };
                if !fine {
                    let shown = place_text(device);
                    let mut d = Diagnostic::new(
                        Code::W0004,
                        file,
                        s.span,
                        format!("START {shown} does not follow a PLACE on {shown}"),
                    );
                    if let Some(p) = previous {
                        d = d.label(p.span, "the statement before it");
                    }
                    out.push(
                        d.note("the start signal accompanies the PLACE that loads the device"),
                    );
                }
            }
            previous = Some(s);
        }
    });
}

/// Calls `f` on `body` and on every block nested in it.
fn walk_blocks<'a>(body: &'a [Stmt], f: &mut impl FnMut(&'a [Stmt])) {
    f(body);
    for s in body {
        for b in s.each_block() {
            walk_blocks(b, f);
        }
    }
}

/// Whether running `body` can take time or wait (`seen`: macros already
/// looked into).
fn spends_time<'a>(
    body: &'a [Stmt],
    macros: &HashMap<&'a str, &'a [Stmt]>,
    seen: &mut HashSet<&'a str>,
) -> bool {
    body.iter().any(|s| match &s.kind {
        StmtKind::Move { .. }
        | StmtKind::Pickup { .. }
        | StmtKind::Place { .. }
        | StmtKind::PickAndPlace { .. }
        | StmtKind::Wait { .. }
        | StmtKind::Halt
        | StmtKind::Error => true,
        StmtKind::Select {
            otherwise: None, ..
        } => true,
        StmtKind::Call { name, .. } => match macros.get(&*name.text) {
            Some(b) if seen.insert(&*name.text) => spends_time(b, macros, seen),
            _ => false,
        },
        _ => s.each_block().any(|b| spends_time(b, macros, seen)),
    })
}

/// W0006: a LOOP whose body can never take time.
fn busy_loops(file: FileId, program: &Program, out: &mut Vec<Diagnostic>) {
    let macros: HashMap<&str, &[Stmt]> = program
        .macros
        .iter()
        .map(|m| (&*m.name.text, m.body.as_slice()))
        .collect();
    for body in program.bodies() {
        walk(body, &mut |s| {
            if let StmtKind::Loop { body } = &s.kind
                && !spends_time(body, &macros, &mut HashSet::new())
            {
                out.push(
                    Diagnostic::new(
                        Code::W0006,
                        file,
                        s.span,
                        "this loop never spends time".to_string(),
                    )
                    .note("each pass waits for a device to change state before the next"),
                );
            }
        });
    }
}

/// Every place the statements of `bodies` name (a MOVE's FROM, TO and VIA,
/// a PICKUP's or PLACE's place), by its name; `M[expr]` places are not
/// names and are left out.
pub fn named_places(bodies: &[&[Stmt]]) -> HashSet<String> {
    let mut named = HashSet::new();
    let mut add = |p: &Place| {
        if let Place::Named(n) = p {
            named.insert(n.text.to_string());
        }
    };
    for body in bodies {
        walk(body, &mut |s| match &s.kind {
            StmtKind::Move { from, to, via, .. } => {
                from.as_deref()
                    .into_iter()
                    .chain(std::iter::once(to))
                    .chain(via)
                    .for_each(&mut add);
            }
            StmtKind::Pickup { at: p, .. } | StmtKind::Place { on: p, .. } => add(p),
            StmtKind::PickAndPlace { from, to, .. } => {
                add(from);
                add(to);
            }
            _ => {}
        });
    }
    named
}

/// W0002: an extra position that the program never names (the robot's
/// parking position is where it starts, so it counts as used).
fn unused_positions(
    file: FileId,
    program: &Program,
    bodies: &[&[Stmt]],
    cell: &Cell,
    out: &mut Vec<Diagnostic>,
) {
    let named = named_places(bodies);
    let span = program.name.as_ref().map_or(Span::new(0, 0), |n| n.span);
    for (i, p) in cell.positions.iter().enumerate() {
        if p.name != cell.robot.parking && !named.contains(&p.name) {
            out.push(
                Diagnostic::new(
                    Code::W0002,
                    file,
                    span,
                    format!("the program never uses position `{}`", p.name),
                )
                .note(format!(
                    "the cell defines it (position {} of its [[position]] tables)",
                    i + 1
                )),
            );
        }
    }
}

/// W0005: a PLACE on a named device with `start = "signal"` that no START
/// names. A START of `M[expr]` over variables might start any device, so
/// then nothing is reported.
fn never_started(file: FileId, bodies: &[&[Stmt]], cell: &Cell, out: &mut Vec<Diagnostic>) {
    let mut started = HashSet::new();
    let mut any_device = false;
    let mut placed: Vec<(usize, Span)> = Vec::new();
    let device_of = |p: &Place| -> Option<usize> {
        match p {
            Place::Named(n) => cell.device_index(&n.text),
            Place::Indexed { index, .. } => match index.kind {
                ExprKind::Int(v) => usize::try_from(v).ok(),
                _ => None,
            },
        }
    };
    for body in bodies {
        walk(body, &mut |s| match &s.kind {
            StmtKind::Start { device } => match device_of(device) {
                Some(j) => {
                    started.insert(j);
                }
                None => any_device = true,
            },
            StmtKind::Place { on: p, .. } | StmtKind::PickAndPlace { to: p, .. } => {
                if let Some(j) = device_of(p) {
                    placed.push((j, s.span));
                }
            }
            _ => {}
        });
    }
    if any_device {
        return;
    }
    let mut warned = HashSet::new();
    for (j, span) in placed {
        let Some(d) = cell.devices.get(j) else {
            continue;
        };
        if d.start == StartMode::Signal && !started.contains(&j) && warned.insert(j) {
            out.push(
                Diagnostic::new(
                    Code::W0005,
                    file,
                    span,
                    format!(
                        "`{}` waits for a START that the program never gives",
                        d.name
                    ),
                )
                .note(format!(
                    "the cell says `start = \"signal\"` for `{}`: tooling begins at START",
                    d.name
                )),
            );
        }
    }
}
