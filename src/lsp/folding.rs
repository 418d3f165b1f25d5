//! `textDocument/foldingRange`: each block that spans lines (a macro, `IF`,
//! `LOOP`, `FOR`, `SELECT`) folds from its first line to the line before its
//! `END`, which stays in view; each run of two or more lines of comments folds
//! as a comment.

use super::{Answer, Snapshot};
use crate::syntax::ast::{Stmt, walk};
use gen_lsp_types::FoldingRangeParams;
use serde_json::{Value, json};

pub(super) fn folding_ranges(s: &Snapshot, _params: FoldingRangeParams) -> Answer<Value> {
    let analysis = &*s.analysis;
    let Some(program) = analysis.program.as_ref() else {
        return Ok(Value::Null);
    };
    let text = s.text();
    let line = |offset: u32| analysis.index.position(text, offset as usize).line;
    let mut out = Vec::new();
    let mut block = |start: u32, end: u32| {
        let (first, last) = (line(start), line(end));
        if last > first + 1 {
            out.push(json!({ "startLine": first, "endLine": last - 1 }));
        }
    };
    let p = &program.parse.program;
    for m in &p.macros {
        block(m.span.start, m.span.end);
    }
    let mut each = |st: &Stmt| {
        if !st.blocks().is_empty() {
            block(st.span.start, st.span.end);
        }
    };
    for m in &p.macros {
        walk(&m.body, &mut each);
    }
    walk(&p.body, &mut each);
    // Runs of comment lines: comments on consecutive lines, alone on them.
    let mut run: Option<(u32, u32)> = None;
    let mut runs = Vec::new();
    for c in &program.parse.comments {
        let start = c.span.start as usize;
        let alone = text[..start]
            .rsplit(['\n', '\r'])
            .next()
            .is_some_and(|before| before.trim().is_empty());
        if !alone {
            continue;
        }
        let l = line(c.span.start);
        run = match run {
            Some((first, last)) if l == last + 1 => Some((first, l)),
            Some(done) => {
                runs.push(done);
                Some((l, l))
            }
            None => Some((l, l)),
        };
    }
    runs.extend(run);
    for (first, last) in runs {
        if last > first {
            out.push(json!({ "startLine": first, "endLine": last, "kind": "comment" }));
        }
    }
    Ok(Value::Array(out))
}
