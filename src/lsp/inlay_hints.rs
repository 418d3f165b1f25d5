//! `textDocument/inlayHint`: after each MOVE, the time its moves took in the
//! last run of the program (the Run lens, [`super::code_lens`]): `⟨t s⟩`,
//! or the range `⟨t1–t2 s⟩` when it made moves of several durations. Without a run in this session there are no hints: move times
//! are planned by a run, and the server plans nothing on its own.
//!
//! The run reports move times by kind (from, to, EMPTY or HOLDING), not by
//! statement, so a MOVE's hint covers the kinds of move it can make: the same
//! EMPTY or HOLDING, to its target (any device for `M[expr]` with a variable),
//! and from its `FROM` position if it has one.

use super::code_lens::MoveTime;
use super::lookup::{self, Target};
use super::{Answer, Snapshot};
use crate::syntax::ast::{Place, StmtKind, walk};
use gen_lsp_types::InlayHintParams;
use serde_json::{Value, json};

pub(super) fn inlay_hints(s: &Snapshot, params: InlayHintParams) -> Answer<Value> {
    let analysis = &*s.analysis;
    let Some(program) = analysis.program.as_ref() else {
        return Ok(Value::Null);
    };
    let Some(run) = s
        .shared
        .runs
        .lock()
        .ok()
        .and_then(|r| r.get(&s.uri).cloned())
    else {
        return Ok(json!([]));
    };
    let Some((cell, ..)) = program.cell() else {
        return Ok(json!([]));
    };
    let text = s.text();
    let start = analysis.index.offset(text, params.range.start);
    let end = analysis.index.offset(text, params.range.end);
    let name = |p: &Place| -> Option<Vec<String>> {
        match lookup::resolve(p, cell) {
            Some(Target::Device(i)) => Some(vec![cell.devices[i].name.clone()]),
            Some(Target::Position(i)) => Some(vec![cell.positions[i].name.clone()]),
            // A variable: any device.
            None => Some(cell.devices.iter().map(|d| d.name.clone()).collect()),
        }
    };
    let mut hints = Vec::new();
    let mut each = |st: &crate::syntax::ast::Stmt| {
        let StmtKind::Move {
            holding, from, to, ..
        } = &st.kind
        else {
            return;
        };
        if (st.span.end as usize) < start || (st.span.start as usize) > end {
            return;
        }
        let Some(targets) = name(to) else { return };
        let from = from
            .as_deref()
            .and_then(|f| match lookup::resolve(f, cell) {
                Some(Target::Device(i)) => Some(cell.devices[i].name.clone()),
                Some(Target::Position(i)) => Some(cell.positions[i].name.clone()),
                None => None,
            });
        let kinds: Vec<&MoveTime> = run
            .moves
            .iter()
            .filter(|m| m.holding == holding.is_some() && targets.contains(&m.to))
            .filter(|m| from.as_ref().is_none_or(|f| *f == m.from))
            .collect();
        let Some(label) = label(&kinds) else { return };
        let tooltip: Vec<String> = kinds
            .iter()
            .map(|m| {
                format!(
                    "{} → {} ({}): {:.3} s × {} ({})",
                    m.from,
                    m.to,
                    if m.holding { "holding" } else { "empty" },
                    m.duration,
                    m.count,
                    m.source
                )
            })
            .collect();
        let at = analysis.index.position(text, st.span.end as usize);
        hints.push(json!({
            "position": at, "label": label, "paddingLeft": true,
            "tooltip": tooltip.join("\n"),
        }));
    };
    walk(&program.parse.program.body, &mut each);
    for m in &program.parse.program.macros {
        walk(&m.body, &mut each);
    }
    Ok(Value::Array(hints))
}

/// `⟨0.93 s⟩`, or `⟨min–max s⟩` over moves of several durations.
fn label(kinds: &[&MoveTime]) -> Option<String> {
    let lo = kinds
        .iter()
        .map(|m| m.duration)
        .fold(f64::INFINITY, f64::min);
    let hi = kinds
        .iter()
        .map(|m| m.duration)
        .fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() {
        return None;
    }
    let (a, b) = (format!("{lo:.2}"), format!("{hi:.2}"));
    Some(if a == b {
        format!("⟨{a} s⟩")
    } else {
        format!("⟨{a}–{b} s⟩")
    })
}
