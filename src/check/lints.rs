//! Warnings that need no exploration (Wxxxx): unused macros and positions,
//! unreachable statements, a START that does not follow a PLACE on its
//! device, a device with a start signal that is never started, a LOOP that
//! never spends time.

use crate::cell::{Cell, StartMode};
use crate::diag::{Code, Diagnostic, FileId, Span};
use crate::syntax::ast::{ExprKind, Place, Program, Stmt, StmtKind, walk};
use crate::syntax::fmt::place_text;
use std::collections::{HashMap, HashSet};

/// Every warning of `program`; `cell` adds those that need the line.
pub fn lint(file: FileId, program: &Program, cell: Option<&Cell>) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    let bodies: Vec<&[Stmt]> = std::iter::once(program.body.as_slice())
        .chain(program.macros.iter().map(|m| m.body.as_slice()))
        .collect();
    unused_macros(file, program, &bodies, &mut out);
    for body in &bodies {
        unreachable(file, body, &mut out);
        starts(file, body, &mut out);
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
        for b in s.blocks() {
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

/// W0004: a START whose previous statement is not a PLACE on its device.
fn starts(file: FileId, body: &[Stmt], out: &mut Vec<Diagnostic>) {
    let mut previous: Option<&Stmt> = None;
    for s in body {
        for b in s.blocks() {
            starts(file, b, out);
        }
        if let StmtKind::Start { device } = &s.kind {
            let placed = previous.and_then(|p| match &p.kind {
                StmtKind::Place { on, .. } => Some(on),
                StmtKind::PickAndPlace { to, .. } => Some(to),
                _ => None,
            });
            let target = place_text(device);
            if placed.is_none_or(|p| place_text(p) != target) {
                let mut d = Diagnostic::new(
                    Code::W0004,
                    file,
                    s.span,
                    format!("START {target} does not follow a PLACE on {target}"),
                );
                if let Some(p) = previous {
                    d = d.label(p.span, "the statement before it");
                }
                out.push(d.note("the start signal accompanies the PLACE that loads the device"));
            }
        }
        previous = Some(s);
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
        _ => s.blocks().into_iter().any(|b| spends_time(b, macros, seen)),
    })
}

/// W0006: a LOOP whose body can never take time.
fn busy_loops(file: FileId, program: &Program, out: &mut Vec<Diagnostic>) {
    let macros: HashMap<&str, &[Stmt]> = program
        .macros
        .iter()
        .map(|m| (&*m.name.text, m.body.as_slice()))
        .collect();
    let bodies = std::iter::once(program.body.as_slice())
        .chain(program.macros.iter().map(|m| m.body.as_slice()));
    for body in bodies {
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

/// W0002: an extra position that the program never names (the robot's
/// parking position is where it starts, so it counts as used).
fn unused_positions(
    file: FileId,
    program: &Program,
    bodies: &[&[Stmt]],
    cell: &Cell,
    out: &mut Vec<Diagnostic>,
) {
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
