//! `textDocument/hover`: what a name stands for, from the program's cell.
//!
//! On a device (by name or by `M[expr]` with a constant index): its kind, its
//! index in the line, its position in the base frame, its tooling time and
//! when tooling starts, its pickup and place times. On an extra position: its
//! coordinates. On a part: its mass and size. On `M[expr]` with a variable:
//! the line's devices by index. On a macro's name: its parameters and where it
//! is defined. On the `CELL` file: the line it describes. On a keyword: what
//! the statement or word does.

use super::lookup::{self, Item, Target};
use super::{Answer, Snapshot};
use crate::cell::{Cell, DeviceKind, StartMode};
use crate::diag::Span;
use crate::syntax::Program;
use crate::syntax::lexer::Token;
use gen_lsp_types::{Contents, Hover, HoverParams, MarkupContent, MarkupKind};
use std::fmt::Write as _;

pub(super) fn hover(s: &Snapshot, params: HoverParams) -> Answer<Option<Hover>> {
    Ok(hover_at(s, params))
}

fn hover_at(s: &Snapshot, params: HoverParams) -> Option<Hover> {
    let at = params.text_document_position_params;
    let (text, analysis) = (s.text(), &*s.analysis);
    let program = analysis.program.as_ref()?;
    let offset = analysis.index.offset(text, at.position);
    let cell = program.cell();
    let found = lookup::item_at(&program.parse.program, offset).and_then(|item| {
        let (cell, path) = cell.map(|(c, p, _)| (c, p)).unzip();
        describe(item, &program.parse.program, cell, path)
    });
    let (value, span) = match found {
        Some(found) => found,
        None => {
            let (token, span) = lookup::keyword_at(text, offset)?;
            (keyword(token)?.to_string(), span)
        }
    };
    Some(Hover {
        contents: Contents::MarkupContent(MarkupContent {
            kind: MarkupKind::Markdown,
            value,
        }),
        range: Some(analysis.index.range(text, span.range())),
    })
}

/// The text of a hover on `item` and the span it covers.
fn describe(
    item: Item<'_>,
    program: &Program,
    cell: Option<&Cell>,
    cell_path: Option<&std::path::Path>,
) -> Option<(String, Span)> {
    match item {
        Item::Place(place) => {
            let cell = cell?;
            let span = place.span();
            match lookup::resolve(place, cell) {
                Some(Target::Device(i)) => Some((device(cell, i)?, span)),
                Some(Target::Position(i)) => Some((position(cell, i)?, span)),
                None => match place {
                    crate::syntax::ast::Place::Indexed { .. } => Some((line(cell), span)),
                    crate::syntax::ast::Place::Named(_) => None,
                },
            }
        }
        Item::Part(name) => {
            let part = cell?.part(&name.text)?;
            let [x, y, z] = part.size;
            let text = format!(
                "**{}**: a part of the cell\n\n- mass: {} kg, the payload while HOLDING\n- size: {x} × {y} × {z} m",
                part.name, part.mass
            );
            Some((text, name.span))
        }
        Item::Macro(name) => {
            let m = program.macros.iter().find(|m| m.name.text == name.text)?;
            let params: Vec<&str> = m.params.iter().map(|p| p.text.as_str()).collect();
            let text = format!(
                "**{}**({}): a macro of {} statement{}",
                m.name.text,
                params.join(", "),
                m.body.len(),
                if m.body.len() == 1 { "" } else { "s" }
            );
            Some((text, name.span))
        }
        Item::CellFile(span) => {
            let text = match (cell, cell_path) {
                (Some(cell), Some(path)) => {
                    format!("cell file `{}`\n\n{}", path.display(), line(cell))
                }
                _ => "the cell file does not load: see its diagnostics".to_string(),
            };
            Some((text, span))
        }
    }
}

/// A device's facts. (Writing into a `String` cannot fail: the results of
/// `write!` here and below are dropped.)
pub(super) fn device(cell: &Cell, i: usize) -> Option<String> {
    let d = cell.devices.get(i)?;
    let mut s = format!(
        "**{}**: {} `M[{i}]` of the line `{}`\n\n",
        d.name,
        d.kind.as_str(),
        cell.name
    );
    let [x, y, z] = d.position;
    let _ = writeln!(s, "- position: ({x}, {y}, {z}) m in the base frame E0");
    match d.kind {
        DeviceKind::Feeder => {
            let _ = writeln!(s, "- always holds a part: always READY");
        }
        DeviceKind::Output => {
            let _ = writeln!(s, "- always takes a part: always FREE");
        }
        DeviceKind::Machine => {
            let start = match d.start {
                StartMode::Place => "from the PLACE",
                StartMode::Signal => "from the START signal",
            };
            let _ = writeln!(s, "- tooling time: {} s, {start}", d.tooling_time);
        }
    }
    let _ = write!(s, "- pickup {} s, place {} s", d.pickup_time, d.place_time);
    Some(s)
}

/// An extra position's facts.
pub(super) fn position(cell: &Cell, i: usize) -> Option<String> {
    let p = cell.positions.get(i)?;
    let [x, y, z] = p.position;
    let mut s = format!(
        "**{}**: a position of the line `{}`\n\n- position: ({x}, {y}, {z}) m in the base frame E0",
        p.name, cell.name
    );
    if cell.robot.parking == p.name {
        s.push_str("\n- the robot starts here (`robot.parking`)");
    }
    Some(s)
}

/// The line's devices by index.
fn line(cell: &Cell) -> String {
    let mut s = format!(
        "the line `{}`: N = {} machine{}, F = {}\n",
        cell.name,
        cell.machines(),
        if cell.machines() == 1 { "" } else { "s" },
        cell.machines() + 1
    );
    for (i, d) in cell.devices.iter().enumerate() {
        let _ = write!(s, "\n- `M[{i}]` **{}**: {}", d.name, d.kind.as_str());
        if d.kind == DeviceKind::Machine {
            let _ = write!(s, ", tooling time {} s", d.tooling_time);
        }
    }
    s
}

/// What a keyword does, in one line.
pub(super) fn keyword(token: Token<'_>) -> Option<&'static str> {
    Some(match token {
        Token::Program => "`PROGRAM name`: names the program",
        Token::Cell => "`CELL \"file\"`: the cell file, relative to this program's file",
        Token::Macro => "`MACRO name(params) ... END MACRO`: a macro; a call expands its body",
        Token::Move => {
            "`MOVE EMPTY|HOLDING part [FROM p] TO q [VIA ...] [MINIMIZE TIME|ENERGY]`: moves the effector; takes tau_m"
        }
        Token::Pickup => {
            "`PICKUP part AT p`: takes the part from a READY device (B -> A); takes tau_u"
        }
        Token::Place => {
            "`PLACE part ON p`: puts the part on a FREE device, which starts it (A -> C); takes tau_p"
        }
        Token::PickAndPlace => {
            "`PICK-AND-PLACE part FROM a TO b`: MOVE EMPTY TO a; PICKUP; MOVE HOLDING TO b; PLACE"
        }
        Token::Wait => "`WAIT FOR cond [TIMEOUT s]`: blocks until the condition holds",
        Token::Start => "`START dev`: the start signal of a device",
        Token::If | Token::Then | Token::Elsif | Token::Else => {
            "`IF cond THEN ... ELSIF cond THEN ... ELSE ... END IF`"
        }
        Token::Loop => "`LOOP ... END LOOP`: repeats until the experiment ends",
        Token::For => "`FOR i = a TO b ... END FOR`, or `WAIT FOR cond`",
        Token::Select | Token::Nearest | Token::Where | Token::In => {
            "`SELECT i IN a..b NEAREST WHERE cond ... [ELSE ...] END SELECT`: the eligible device nearest to the robot (ties: the lowest i)"
        }
        Token::Halt => "`HALT`: ends the program",
        Token::Empty => "`EMPTY`: the robot holds nothing",
        Token::Holding => "`HOLDING`: the robot holds a part",
        Token::Eq | Token::Ne => "`dev EQ state`, `dev NE state`: a device's state",
        Token::Free => "`FREE` (the paper's A, \"not work-free\"): not working, empty",
        Token::Ready => {
            "`READY` (the paper's B, \"not work-not free\"): not working, holds a finished part"
        }
        Token::Working => {
            "`WORKING` (the paper's C, \"work-not free\"): tooling a part; READY after its tooling time"
        }
        Token::Minimize | Token::Time | Token::Energy => {
            "`MINIMIZE TIME|ENERGY`: what the planned move optimises"
        }
        Token::Timeout => "`TIMEOUT s`: the WAIT fails after s seconds",
        Token::Via => "`VIA p, ...`: positions the move passes through",
        _ => return None,
    })
}
