//! `textDocument/semanticTokens/full` and `.../full/delta`: every word of a
//! program by what it is, so that an editor can colour devices, positions,
//! parts, macros, parameters and variables apart.
//!
//! | token type | for |
//! |---|---|
//! | `keyword` | keywords (`MOVE`, `IF`, ...) |
//! | `enumMember` | device states, plain and by the paper's quoted names |
//! | `class` | devices of the cell, by name or `M` of `M[expr]` |
//! | `property` | the cell's extra positions |
//! | `type` | parts |
//! | `macro` | macros, where defined (modifier `declaration`) and called |
//! | `parameter` | macro parameters |
//! | `variable` | `FOR` and `SELECT` variables; `N` and `F` (`readonly`, `defaultLibrary`) |
//! | `string` | the `CELL` file name |
//! | `number`, `comment`, `operator` | numbers, comments, `+ - * = ..` |
//!
//! A delta is one edit: the tokens' numbers between the common beginning and
//! the common end of the last result and the new one.

use super::scope::{self, Kind};
use super::{Answer, Snapshot, lookup};
use crate::syntax::ast::{CondKind, Place};
use crate::syntax::lexer::{self, Token};
use gen_lsp_types::{SemanticTokensDeltaParams, SemanticTokensParams};
use serde_json::{Value, json};
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};

const TYPES: &[&str] = &[
    "keyword",
    "comment",
    "string",
    "number",
    "operator",
    "macro",
    "parameter",
    "variable",
    "class",
    "property",
    "type",
    "enumMember",
];
const MODIFIERS: &[&str] = &["declaration", "readonly", "defaultLibrary"];

fn ty(name: &str) -> u32 {
    TYPES.iter().position(|t| *t == name).unwrap_or(0) as u32
}

const DECLARATION: u32 = 1;
const READONLY: u32 = 2;
const DEFAULT_LIBRARY: u32 = 4;

pub fn legend() -> Value {
    json!({ "tokenTypes": TYPES, "tokenModifiers": MODIFIERS })
}

static RESULT_IDS: AtomicU64 = AtomicU64::new(1);

pub(super) fn full(s: &Snapshot, _params: SemanticTokensParams) -> Answer<Value> {
    let Some(data) = tokens(s) else {
        return Ok(Value::Null);
    };
    let id = RESULT_IDS.fetch_add(1, Ordering::Relaxed).to_string();
    let result = json!({ "resultId": id, "data": data });
    if let Ok(mut cache) = s.shared.tokens.lock() {
        cache.insert(s.uri.clone(), (id, data));
    }
    Ok(result)
}

pub(super) fn delta(s: &Snapshot, params: SemanticTokensDeltaParams) -> Answer<Value> {
    let Some(data) = tokens(s) else {
        return Ok(Value::Null);
    };
    let id = RESULT_IDS.fetch_add(1, Ordering::Relaxed).to_string();
    let Ok(mut cache) = s.shared.tokens.lock() else {
        return Ok(json!({ "resultId": id, "data": data }));
    };
    let previous = cache
        .get(&s.uri)
        .filter(|(old_id, _)| *old_id == params.previous_result_id)
        .map(|(_, old)| old.clone());
    let result = match previous {
        Some(old) => {
            let prefix = old.iter().zip(&data).take_while(|(a, b)| a == b).count();
            let room = old.len().min(data.len()) - prefix;
            let suffix = old
                .iter()
                .rev()
                .zip(data.iter().rev())
                .take(room)
                .take_while(|(a, b)| a == b)
                .count();
            let edits = if old == data {
                Vec::new()
            } else {
                vec![json!({
                    "start": prefix,
                    "deleteCount": old.len() - prefix - suffix,
                    "data": &data[prefix..data.len() - suffix],
                })]
            };
            json!({ "resultId": id, "edits": edits })
        }
        None => json!({ "resultId": id, "data": data }),
    };
    cache.insert(s.uri.clone(), (id, data));
    Ok(result)
}

/// The tokens of the document in the protocol's relative encoding.
fn tokens(s: &Snapshot) -> Option<Vec<u32>> {
    let analysis = &*s.analysis;
    let program = analysis.program.as_ref()?;
    let p = &program.parse.program;
    let text = s.text();
    let cell = program.cell().map(|(c, ..)| c);
    // What each name-like token at a byte offset is, from the tree.
    let mut names: HashMap<u32, (u32, u32)> = HashMap::new();
    let scopes = scope::resolve(p);
    for b in &scopes.bindings {
        let t = match b.kind {
            Kind::Macro => ty("macro"),
            Kind::Parameter => ty("parameter"),
            Kind::Variable => ty("variable"),
        };
        names.insert(b.def.start, (t, DECLARATION));
        for r in &b.refs {
            names.insert(r.start, (t, 0));
        }
    }
    for &c in &scopes.constants {
        names.insert(c.start, (ty("variable"), READONLY | DEFAULT_LIBRARY));
    }
    for part in &scopes.parts {
        names.insert(part.span.start, (ty("type"), 0));
    }
    for u in &scopes.places {
        let at = u.place.span().start;
        match u.place {
            Place::Indexed { .. } => {
                names.insert(at, (ty("class"), DEFAULT_LIBRARY));
            }
            Place::Named(_) => {
                let t = match cell.and_then(|c| lookup::resolve(u.place, c)) {
                    Some(lookup::Target::Position(_)) => ty("property"),
                    _ => ty("class"),
                };
                names.insert(at, (t, 0));
            }
        }
    }
    // The paper's quoted state names.
    let mut states = std::collections::HashSet::new();
    let mut quoted_states = |c: &crate::syntax::ast::Cond| {
        if let CondKind::Is { quoted: true, .. } = c.kind {
            states.insert(c.span.end);
        }
    };
    conditions(p, &mut quoted_states);
    if let Some((_, span)) = &p.cell {
        names.insert(span.start, (ty("string"), 0));
    }
    let mut ignored = Vec::new();
    let mut data = Vec::new();
    let (mut last_line, mut last_col) = (0u32, 0u32);
    for (token, span) in lexer::lex(analysis.file, text, &mut ignored) {
        let kind = match token {
            Token::Comment(_) => Some((ty("comment"), 0)),
            Token::Free | Token::Ready | Token::Working => Some((ty("enumMember"), 0)),
            Token::Int(_) | Token::Decimal(_) => Some((ty("number"), 0)),
            Token::Plus | Token::Minus | Token::Star | Token::Assign | Token::DotDot => {
                Some((ty("operator"), 0))
            }
            Token::Str(_) if states.contains(&span.end) => Some((ty("enumMember"), 0)),
            Token::Ident(_) | Token::Str(_) => names.get(&span.start).copied(),
            t if t.is_keyword() => Some((ty("keyword"), 0)),
            _ => None,
        };
        let Some((t, mods)) = kind else { continue };
        let start = analysis.index.position(text, span.start as usize);
        let end = analysis.index.position(text, span.end as usize);
        if end.line != start.line || end.character <= start.character {
            continue;
        }
        let delta_line = start.line - last_line;
        let delta_col = if delta_line == 0 {
            start.character - last_col
        } else {
            start.character
        };
        data.extend([
            delta_line,
            delta_col,
            end.character - start.character,
            t,
            mods,
        ]);
        (last_line, last_col) = (start.line, start.character);
    }
    Some(data)
}

/// Calls `f` on every condition of the program, nested ones included.
fn conditions(p: &crate::syntax::Program, f: &mut impl FnMut(&crate::syntax::ast::Cond)) {
    use crate::syntax::ast::{Cond, StmtKind, walk};
    fn visit(c: &Cond, f: &mut impl FnMut(&Cond)) {
        f(c);
        match &c.kind {
            CondKind::Or(ab) | CondKind::And(ab) => {
                visit(&ab.0, f);
                visit(&ab.1, f);
            }
            CondKind::Not(a) | CondKind::Paren(a) => visit(a, f),
            _ => {}
        }
    }
    let mut each = |s: &crate::syntax::ast::Stmt| match &s.kind {
        StmtKind::Wait { cond, .. } => visit(cond, f),
        StmtKind::Select { cond, .. } => visit(cond, f),
        StmtKind::If { arms, .. } => arms.iter().for_each(|(c, _)| visit(c, f)),
        _ => {}
    };
    for m in &p.macros {
        walk(&m.body, &mut each);
    }
    walk(&p.body, &mut each);
}
