//! Incremental reparsing, for the language server's keystrokes: after an
//! edit, only the top-level statements on the lines it touches are lexed and
//! parsed again, and the statements after them move with the text. The
//! result is the [`Parse`] that [`super::parse`] makes of the new text, or
//! [`reparse`] falls back to that parse.
//!
//! Why a run of lines can be parsed on its own: no token spans a line break
//! (names, strings and comments end at the line's end, the break is a token
//! of its own), so a line lexes the same wherever lexing starts; and a
//! top-level statement ends with its line break, so the statements before the
//! run and after it are what they were. The run is taken only where that
//! holds for certain:
//! - the old text parsed without a diagnostic, and the run parses without one
//!   into statements alone (and a closing `END PROGRAM` if the run ends the
//!   file), nested no deeper than the parser's inline depth;
//! - the run starts and ends at the start of a line outside the edit, and no
//!   statement, macro or header line crosses either end;
//! - the edit lies after the first statement's line (an edit in the header or
//!   the macros reparses the file).
//!
//! `tests/it/reparse.rs` holds the equality on random edits of every program
//! the repository ships.

use super::ast::{Program, Stmt, stmt_spans_mut};
use super::lexer::{Lexer, Token};
use super::{Comment, INLINE_DEPTH, MAX_FILE_BYTES, Parse, balance, parse, parser};
use crate::diag::{FileId, Span};

/// What changed from one text to the next: `old[start..old_end]` became
/// `new[start..new_end]`, the longest common prefix and suffix around it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Edit {
    pub start: usize,
    pub old_end: usize,
    pub new_end: usize,
}

impl Edit {
    pub fn between(old: &str, new: &str) -> Edit {
        let (old, new) = (old.as_bytes(), new.as_bytes());
        let start = old.iter().zip(new).take_while(|(a, b)| a == b).count();
        let room = old.len().min(new.len()) - start;
        let suffix = old
            .iter()
            .rev()
            .zip(new.iter().rev())
            .take(room)
            .take_while(|(a, b)| a == b)
            .count();
        Edit {
            start,
            old_end: old.len() - suffix,
            new_end: new.len() - suffix,
        }
    }
}

/// The parse of `new_text`, reusing `old`, the parse of `old_text`, where
/// the edit allows it.
pub fn reparse(file: FileId, old_text: &str, old: &Parse, new_text: &str) -> Parse {
    incremental(file, old_text, old, new_text).unwrap_or_else(|| parse(file, new_text))
}

/// Whether [`reparse`] would reuse `old` for `new_text` (for tests and benches).
pub fn is_incremental(file: FileId, old_text: &str, old: &Parse, new_text: &str) -> bool {
    incremental(file, old_text, old, new_text).is_some()
}

fn incremental(file: FileId, old_text: &str, old: &Parse, new_text: &str) -> Option<Parse> {
    let body = &old.program.body;
    if !old.diagnostics.is_empty() || body.is_empty() || new_text.len() > MAX_FILE_BYTES {
        return None;
    }
    let (old_bytes, new_bytes) = (old_text.as_bytes(), new_text.as_bytes());
    let Edit {
        start: prefix,
        old_end,
        ..
    } = Edit::between(old_text, new_text);
    let line_start = |at: u32| {
        old_bytes[..at as usize]
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |i| i + 1)
    };
    // The run starts at the line of the last statement whose line starts at
    // or before the edit, with the first statement on that line.
    let before = body.partition_point(|s| line_start(s.span.start) <= prefix);
    if before == 0 {
        return None;
    }
    let start = line_start(body[before - 1].span.start);
    let first = body.partition_point(|s| (s.span.start as usize) < start);
    let crosses_start = |end: u32| end as usize > start;
    if (first > 0 && crosses_start(body[first - 1].span.end))
        || old.program.macros.iter().any(|m| crosses_start(m.span.end))
        || old
            .program
            .name
            .as_ref()
            .is_some_and(|n| crosses_start(n.span.end))
        || old
            .program
            .cell
            .as_ref()
            .is_some_and(|(_, s)| crosses_start(s.end))
    {
        return None;
    }
    // It ends at the line of the first statement whose line starts after the
    // edit (a line starting right at its end may have lost its line break),
    // or at the end of the file.
    let after = body.partition_point(|s| line_start(s.span.start) <= old_end);
    let end = match body.get(after) {
        Some(s) => line_start(s.span.start),
        None => old_bytes.len(),
    };
    if body[after - 1].span.end as usize > end {
        return None;
    }
    let delta = new_bytes.len() as i64 - old_bytes.len() as i64;
    let new_end = (end as i64 + delta) as usize;
    let run = &new_text[start..new_end];
    // The lexer skips a byte-order mark at the start of what it is given,
    // which only the file's start may have.
    if start > 0 && run.starts_with('\u{feff}') {
        return None;
    }

    let mut diagnostics = Vec::new();
    let mut comments = Vec::new();
    let code_tokens = Lexer::new(file, run, &mut diagnostics).filter_map(|(token, span)| {
        let span = Span::new(span.start as usize + start, span.end as usize + start);
        match token {
            Token::Comment(text) => {
                comments.push(Comment {
                    span,
                    text: text.to_string(),
                });
                None
            }
            _ => Some((token, span)),
        }
    });
    let mut tokens = Vec::with_capacity(super::lexer::token_capacity(run.len()));
    let mut balance_diags = Vec::new();
    let depth = balance::balance_into(file, code_tokens, &mut tokens, &mut balance_diags);
    if !diagnostics.is_empty() || !balance_diags.is_empty() || depth > INLINE_DEPTH {
        return None;
    }
    let (stmts, end_program) = parser::parse_statements(&tokens, new_end)?;
    if end_program && body.get(after).is_some() {
        return None;
    }

    let shift = |sp: &mut Span| {
        sp.start = (i64::from(sp.start) + delta) as u32;
        sp.end = (i64::from(sp.end) + delta) as u32;
    };
    let mut new_body: Vec<Stmt> = Vec::with_capacity(body.len() + stmts.len());
    new_body.extend_from_slice(&body[..first]);
    new_body.extend(stmts);
    for s in &body[after..] {
        let mut s = s.clone();
        stmt_spans_mut(&mut s, &mut |sp| shift(sp));
        new_body.push(s);
    }
    let mut new_comments: Vec<Comment> = old
        .comments
        .iter()
        .take_while(|c| (c.span.start as usize) < start)
        .cloned()
        .collect();
    new_comments.append(&mut comments);
    for c in old.comments.iter().filter(|c| c.span.start as usize >= end) {
        let mut c = c.clone();
        shift(&mut c.span);
        new_comments.push(c);
    }
    let program = Program {
        name: old.program.name.clone(),
        cell: old.program.cell.clone(),
        macros: old.program.macros.clone(),
        body: new_body,
        end_program: if body.get(after).is_some() {
            old.program.end_program
        } else {
            end_program
        },
    };
    Some(Parse {
        program,
        comments: new_comments,
        diagnostics: Vec::new(),
    })
}
