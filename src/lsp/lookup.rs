//! What is at a byte offset of a program: a device or position reference, a
//! part, a macro's name, the `CELL` string, or a keyword. Shared by hover and
//! definition; knows nothing of the protocol.

use crate::cell::Cell;
use crate::diag::Span;
use crate::syntax::Program;
use crate::syntax::ast::*;
use crate::syntax::lexer::{self, Token};

/// The thing under the cursor, with the span it covers.
#[derive(Clone, Copy, Debug)]
pub enum Item<'a> {
    /// A device or position: a name, or `M[expr]`.
    Place(&'a Place),
    /// The part of a MOVE HOLDING, PICKUP, PLACE or PICK-AND-PLACE.
    Part(&'a Name),
    /// A macro's name, in a call or in its definition.
    Macro(&'a Name),
    /// The file name of the `CELL` line.
    CellFile(Span),
}

/// Whether the cursor at `at` is on `span` (its end included).
fn hit(span: Span, at: u32) -> bool {
    span.start <= at && at <= span.end
}

/// The item of `program` whose span contains `offset` (an offset at a name's
/// end counts, so that a cursor just after a word finds it).
pub fn item_at<'p>(program: &'p Program, offset: usize) -> Option<Item<'p>> {
    let at = offset as u32;
    if let Some((_, span)) = &program.cell
        && hit(*span, at)
    {
        return Some(Item::CellFile(*span));
    }
    let mut found = None;
    let mut look = |s: &'p Stmt| {
        if found.is_none() && hit(s.span, at) {
            found = own_item(s, at);
        }
    };
    for m in &program.macros {
        if hit(m.name.span, at) {
            return Some(Item::Macro(&m.name));
        }
    }
    for m in &program.macros {
        walk(&m.body, &mut look);
    }
    walk(&program.body, &mut look);
    found
}

/// The item at `at` among the statement's own names and conditions (not in
/// the blocks it holds, which [`walk`] visits).
fn own_item<'a>(s: &'a Stmt, at: u32) -> Option<Item<'a>> {
    let place = |p: &'a Place| hit(p.span(), at).then_some(Item::Place(p));
    let part = |n: &'a Name| hit(n.span, at).then_some(Item::Part(n));
    match &s.kind {
        StmtKind::Move {
            holding,
            from,
            to,
            via,
            ..
        } => holding
            .iter()
            .find_map(part)
            .or_else(|| from.as_deref().and_then(place))
            .or_else(|| place(to))
            .or_else(|| via.iter().find_map(place)),
        StmtKind::Pickup { part: p, at: q } | StmtKind::Place { part: p, on: q } => {
            part(p).or_else(|| place(q))
        }
        StmtKind::PickAndPlace { part: p, from, to } => {
            part(p).or_else(|| place(from)).or_else(|| place(to))
        }
        StmtKind::Start { device } => place(device),
        StmtKind::Wait { cond: c, .. } => cond(c, at),
        StmtKind::Select { cond: c, .. } => cond(c, at),
        StmtKind::If { arms, .. } => arms.iter().find_map(|(c, _)| cond(c, at)),
        StmtKind::Call { name, .. } => hit(name.span, at).then_some(Item::Macro(name)),
        StmtKind::Loop { .. } | StmtKind::For { .. } | StmtKind::Halt | StmtKind::Error => None,
    }
}

fn cond(c: &Cond, at: u32) -> Option<Item<'_>> {
    if !hit(c.span, at) {
        return None;
    }
    match &c.kind {
        CondKind::Or(ab) | CondKind::And(ab) => cond(&ab.0, at).or_else(|| cond(&ab.1, at)),
        CondKind::Not(a) | CondKind::Paren(a) => cond(a, at),
        CondKind::Is { device, .. } => hit(device.span(), at).then_some(Item::Place(device)),
        CondKind::Holding | CondKind::Empty | CondKind::Error => None,
    }
}

/// The value of a device index that needs no loop or macro variable: integers
/// and `N`, `F` of the cell's line.
pub fn constant_index(e: &Expr, cell: &Cell) -> Option<i64> {
    let n = cell.machines() as i64;
    e.eval(&|v| match v {
        "N" => Some(n),
        "F" => Some(n + 1),
        _ => None,
    })
}

/// What a device or position reference stands for in a cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// Device `i` in line order.
    Device(usize),
    /// Extra position `i`.
    Position(usize),
}

/// The device or position a reference names, if the cell has it and (for
/// `M[expr]`) the index needs no variable.
pub fn resolve(place: &Place, cell: &Cell) -> Option<Target> {
    match place {
        Place::Named(name) => cell
            .device_index(&name.text)
            .map(Target::Device)
            .or_else(|| {
                cell.positions
                    .iter()
                    .position(|p| p.name == name.text)
                    .map(Target::Position)
            }),
        Place::Indexed { index, .. } => {
            let i = usize::try_from(constant_index(index, cell)?).ok()?;
            (i < cell.devices.len()).then_some(Target::Device(i))
        }
    }
}

/// The keyword token at `offset` of `text`, with its span.
pub fn keyword_at(text: &str, offset: usize) -> Option<(Token<'_>, Span)> {
    let mut ignored = Vec::new();
    let at = offset as u32;
    lexer::lex(crate::diag::FileId(0), text, &mut ignored)
        .into_iter()
        .find(|(_, s)| s.start <= at && at < s.end)
        .filter(|(t, _)| t.is_keyword())
}
