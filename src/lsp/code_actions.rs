//! `textDocument/codeAction`: quick fixes for the diagnostics under the
//! cursor.
//!
//! - **Did you mean.** Every E1xxx diagnostic that suggests a name ("did you
//!   mean `parking`?") can replace the unknown name with it (quoted if the
//!   name needs quotes).
//! - **Remove the unused macro** (W0001): its lines, from `MACRO` to
//!   `END MACRO`, and one blank line after them.
//! - **Add the guard** `X EQ FREE` for an E3001 (a PLACE on a device that is
//!   not FREE), derived as follows and offered only when verification proves
//!   it. The failing statement is a `PLACE part ON X` (or a
//!   `PICK-AND-PLACE ... TO X`) inside an `IF` arm whose condition does not
//!   already test `X EQ FREE`; the fix appends ` AND X EQ FREE` to the
//!   innermost such arm's condition (in parentheses first if it is an `OR`).
//!   The server then verifies the edited program against the cell: the fix
//!   is offered only if that verification is complete, finds no E3001 at that
//!   statement any more, and finds no error of a kind the program did not
//!   have. So the guard is offered exactly where it is what is missing; an
//!   E3001 outside any `IF`, inside a macro's expansion, or one that the guard
//!   alone does not cure, gets no fix.

use super::analysis::Analysis;
use super::completion::written;
use super::{Answer, Indexed, Snapshot, diagnostics};
use crate::cell::Cell;
use crate::diag::{Code, Diagnostic, FileId, Span};
use crate::syntax::ast::{Cond, CondKind, Place, Stmt, StmtKind};
use gen_lsp_types::CodeActionParams;
use serde_json::{Value, json};

/// A proved guard for one E3001: insert these texts at these offsets.
#[derive(Clone, Debug)]
pub struct Guard {
    /// The E3001's span.
    pub at: Span,
    pub insert: Vec<(usize, String)>,
    /// `M[i+1] EQ FREE`.
    pub guard: String,
}

pub(super) fn code_actions(s: &Snapshot, params: CodeActionParams) -> Answer<Value> {
    let analysis = &*s.analysis;
    let text = s.text();
    let start = analysis.index.offset(text, params.range.start);
    let end = analysis.index.offset(text, params.range.end).max(start);
    let touches = |span: Span| span.start as usize <= end && start <= span.end as usize;
    let diags: &[Diagnostic] = match &s.verified {
        Some(v) => &v.diagnostics,
        None => &analysis.diagnostics,
    };
    let mut ranges = Indexed::new(&analysis.files, s.encoding());
    let mut actions = Vec::new();
    for d in diags
        .iter()
        .filter(|d| d.loc.file == analysis.file && touches(d.loc.span))
    {
        let shown = diagnostics::lsp_diagnostic(&s.uri, analysis, &mut ranges, d);
        let mut action = |title: String, edits: Vec<(Span, String)>, preferred: bool| {
            let edits: Vec<Value> = edits
                .into_iter()
                .map(|(span, new)| {
                    json!({ "range": analysis.index.range(text, span.range()), "newText": new })
                })
                .collect();
            actions.push(json!({
                "title": title, "kind": "quickfix", "diagnostics": [shown.clone()],
                "isPreferred": preferred,
                "edit": { "changes": { s.uri.clone(): edits } },
            }));
        };
        if d.code.as_str().starts_with("E1")
            && let Some(name) = suggestion(d)
        {
            let new = written(name);
            action(
                format!("replace with `{new}`"),
                vec![(d.loc.span, new)],
                true,
            );
        }
        if d.code == Code::W0001
            && let Some(span) = macro_lines(analysis, d.loc.span)
        {
            action(
                "remove the unused macro".to_string(),
                vec![(span, String::new())],
                true,
            );
        }
        if d.code == Code::E3001
            && let Some(v) = &s.verified
        {
            for g in v.guards.iter().filter(|g| g.at == d.loc.span) {
                let edits = g
                    .insert
                    .iter()
                    .map(|(at, t)| (Span::new(*at, *at), t.clone()))
                    .collect();
                action(format!("add the guard `{}`", g.guard), edits, true);
            }
        }
    }
    Ok(Value::Array(actions))
}

/// The name of a diagnostic's "did you mean `X`?" help.
fn suggestion(d: &Diagnostic) -> Option<&str> {
    d.help.iter().find_map(|h| {
        h.strip_prefix("did you mean `")?
            .strip_suffix("`?")
            .filter(|n| !n.is_empty())
    })
}

/// The lines of the macro whose name is at `name`, with the blank line after.
fn macro_lines(analysis: &Analysis, name: Span) -> Option<Span> {
    let program = analysis.program.as_ref()?;
    let m = program
        .parse
        .program
        .macros
        .iter()
        .find(|m| m.name.span == name)?;
    let text = analysis.text();
    let start = text[..m.span.start as usize]
        .rfind('\n')
        .map_or(0, |i| i + 1);
    let mut end = line_end(text, m.span.end as usize);
    let next = line_end(text, end);
    if text[end..next].trim().is_empty() && next > end {
        end = next;
    }
    Some(Span::new(start, end))
}

/// The offset after the line end that follows `at` (the text's end if none).
fn line_end(text: &str, at: usize) -> usize {
    text[at..].find('\n').map_or(text.len(), |i| at + i + 1)
}

/// The guards proved to remove an E3001 of `diagnostics` (see the module's
/// documentation); stops early if `budget`'s flag is set.
pub fn prove_guards(
    analysis: &Analysis,
    cell: &Cell,
    diagnostics: &[Diagnostic],
    budget: &crate::verify::Budget,
) -> Vec<Guard> {
    let Some(program) = analysis.program.as_ref() else {
        return Vec::new();
    };
    let text = analysis.text();
    let mut out = Vec::new();
    for d in diagnostics
        .iter()
        .filter(|d| d.code == Code::E3001 && d.loc.file == analysis.file)
    {
        let cancelled = budget
            .cancel
            .as_ref()
            .is_some_and(|c| c.load(std::sync::atomic::Ordering::Relaxed));
        if cancelled {
            break;
        }
        let Some(guard) = candidate(&program.parse.program, text, d.loc.span) else {
            continue;
        };
        if proves(analysis.file, text, &guard, cell, diagnostics, budget) {
            out.push(guard);
        }
    }
    out
}

/// The guard that an E3001 at `at` calls for, if it is inside an IF arm.
fn candidate(program: &crate::syntax::Program, text: &str, at: Span) -> Option<Guard> {
    let mut path: Vec<&Cond> = Vec::new();
    let mut found = None;
    let bodies = program.macros.iter().map(|m| m.body.as_slice());
    for body in std::iter::once(program.body.as_slice()).chain(bodies) {
        if found.is_none() {
            found = find(body, at, &mut path);
        }
    }
    let (stmt, arm) = found?;
    let target: &Place = match &stmt.kind {
        StmtKind::Place { on, .. } => on,
        StmtKind::PickAndPlace { to, .. } => to,
        _ => return None,
    };
    let arm = arm?;
    let place_text = text.get(target.span().range())?.to_string();
    let guard = format!("{place_text} EQ FREE");
    if tests_free(arm, text, &place_text) {
        return None;
    }
    let mut insert = Vec::new();
    let (start, end) = (arm.span.start as usize, arm.span.end as usize);
    if matches!(arm.kind, CondKind::Or(..)) {
        insert.push((start, "(".to_string()));
        insert.push((end, format!(") AND {guard}")));
    } else {
        insert.push((end, format!(" AND {guard}")));
    }
    Some(Guard { at, insert, guard })
}

/// Whether `c` tests `place EQ FREE` (as written) in an AND chain.
fn tests_free(c: &Cond, text: &str, place: &str) -> bool {
    match &c.kind {
        CondKind::And(ab) => tests_free(&ab.0, text, place) || tests_free(&ab.1, text, place),
        CondKind::Paren(a) => tests_free(a, text, place),
        CondKind::Is {
            device,
            equal: true,
            state: crate::syntax::ast::DeviceState::Free,
            ..
        } => text.get(device.span().range()) == Some(place),
        _ => false,
    }
}

/// The statement at `at` (exactly), with the condition of the innermost IF
/// arm around it.
fn find<'a>(
    body: &'a [Stmt],
    at: Span,
    arms: &mut Vec<&'a Cond>,
) -> Option<(&'a Stmt, Option<&'a Cond>)> {
    for s in body {
        if s.span == at && s.blocks().is_empty() {
            return Some((s, arms.last().copied()));
        }
        if !(s.span.start <= at.start && at.end <= s.span.end) {
            continue;
        }
        match &s.kind {
            StmtKind::If {
                arms: list,
                otherwise,
            } => {
                for (c, b) in list {
                    arms.push(c);
                    let r = find(b, at, arms);
                    arms.pop();
                    if r.is_some() {
                        return r;
                    }
                }
                if let Some(b) = otherwise
                    && let Some(r) = find(b, at, arms)
                {
                    return Some(r);
                }
            }
            _ => {
                for b in s.blocks() {
                    if let Some(r) = find(b, at, arms) {
                        return Some(r);
                    }
                }
            }
        }
    }
    None
}

/// Whether the program with `guard` applied verifies without the E3001 and
/// without errors of a new kind.
fn proves(
    file: FileId,
    text: &str,
    guard: &Guard,
    cell: &Cell,
    before: &[Diagnostic],
    budget: &crate::verify::Budget,
) -> bool {
    let mut edited = text.to_string();
    let mut shift = 0usize;
    let mut inserts = guard.insert.clone();
    inserts.sort_by_key(|(at, _)| *at);
    for (at, t) in &inserts {
        edited.insert_str(at + shift, t);
        shift += t.len();
    }
    // The failing statement comes after every insertion (they are in its IF's
    // condition), so it moves by all of them.
    let moved = Span::new(
        guard.at.start as usize + shift,
        guard.at.end as usize + shift,
    );
    let parse = crate::syntax::parse(file, &edited);
    if parse.has_errors() {
        return false;
    }
    let after = crate::driver::check::verify_program(file, &edited, &parse, cell, budget.clone());
    let incomplete = after.iter().any(|d| d.code == Code::W0010);
    let still = after
        .iter()
        .any(|d| d.code == Code::E3001 && d.loc.span == moved);
    let new_kind = after
        .iter()
        .filter(|d| d.is_error())
        .any(|d| !before.iter().any(|b| b.is_error() && b.code == d.code));
    !incomplete && !still && !new_kind
}
