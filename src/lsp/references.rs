//! `textDocument/references`, `textDocument/prepareRename` and
//! `textDocument/rename`.
//!
//! References: of a macro (its definition and every call), a macro parameter
//! or a `FOR`/`SELECT` variable (its binding and every use in its scope,
//! [`super::scope`]), and of a device or position of the cell: every place in
//! the program that names it, by name or by `M[expr]` with a constant index,
//! and, as its declaration, its `name = "..."` in the cell file.
//!
//! Rename: macros, macro parameters and variables, in this document. The new
//! name must be a bare name (letters, digits, `_`, not starting with a
//! digit) that is no keyword, not `N` or `F`, and (for a macro) no other
//! macro's name; else the rename is refused with a message. Devices and
//! positions are named by the cell file, and are not renamed from a program.

use super::lookup::{self, Target};
use super::scope::{self, Binding, Kind};
use super::{Answer, Indexed, Snapshot, uri};
use crate::diag::{Loc, Span};
use gen_lsp_types::{PrepareRenameParams, ReferenceParams, RenameParams};
use serde_json::{Value, json};

pub(super) fn references(s: &Snapshot, params: ReferenceParams) -> Answer<Value> {
    let at = params.text_document_position_params;
    let with_declaration = params.context.include_declaration;
    let analysis = &*s.analysis;
    let Some(program) = analysis.program.as_ref() else {
        return Ok(Value::Null);
    };
    let offset = analysis.index.offset(s.text(), at.position);
    let scopes = scope::resolve(&program.parse.program);
    let mut ranges = Indexed::new(&analysis.files, s.encoding());
    let mut out = Vec::new();
    let here = |ranges: &mut Indexed<'_>, span: Span| {
        let range = ranges.range(Loc {
            file: analysis.file,
            span,
        });
        json!({ "uri": s.uri, "range": range })
    };
    if let Some(b) = scopes.at(offset) {
        if with_declaration {
            out.push(here(&mut ranges, b.def));
        }
        for &r in &b.refs {
            out.push(here(&mut ranges, r));
        }
        return Ok(Value::Array(out));
    }
    let Some((cell, path, cell_file)) = program.cell() else {
        return Ok(Value::Null);
    };
    let target = scopes
        .places
        .iter()
        .filter(|p| hit(p.place.span(), offset))
        .find_map(|p| lookup::resolve(p.place, cell));
    let Some(target) = target else {
        return Ok(Value::Null);
    };
    if with_declaration {
        let span = match target {
            Target::Device(i) => cell.device_span(i),
            Target::Position(i) => cell.position_span(i),
        };
        let range = ranges.range(Loc {
            file: cell_file,
            span,
        });
        out.push(json!({ "uri": uri::from_path(path), "range": range }));
    }
    for p in &scopes.places {
        if lookup::resolve(p.place, cell) == Some(target) {
            out.push(here(&mut ranges, p.place.span()));
        }
    }
    Ok(Value::Array(out))
}

fn hit(span: Span, at: usize) -> bool {
    span.start as usize <= at && at <= span.end as usize
}

/// Runs `f` on the renamable binding under `position` (with the cursor's
/// offset and the document's scopes): the lookup that `prepareRename` and
/// `rename` share. No parsed program answers `null`; no binding there, an
/// error saying what can be renamed.
fn with_renamable(
    s: &Snapshot,
    position: gen_lsp_types::Position,
    f: impl FnOnce(usize, &scope::Scopes<'_>, &Binding) -> Answer<Value>,
) -> Answer<Value> {
    let analysis = &*s.analysis;
    let Some(program) = analysis.program.as_ref() else {
        return Ok(Value::Null);
    };
    let offset = analysis.index.offset(s.text(), position);
    let scopes = scope::resolve(&program.parse.program);
    let Some(b) = scopes.at(offset) else {
        return Err(
            "only macros, macro parameters and FOR and SELECT variables can be renamed".into(),
        );
    };
    f(offset, &scopes, b)
}

pub(super) fn prepare_rename(s: &Snapshot, params: PrepareRenameParams) -> Answer<Value> {
    let at = params.text_document_position_params;
    with_renamable(s, at.position, |offset, _, b| {
        let hit_span = std::iter::once(b.def)
            .chain(b.refs.iter().copied())
            .find(|sp| hit(*sp, offset))
            .unwrap_or(b.def);
        let range = s.analysis.index.range(s.text(), hit_span.range());
        // The range and the name the editor's rename box starts from.
        let result = gen_lsp_types::PrepareRenameResult::PrepareRenamePlaceholder(
            gen_lsp_types::PrepareRenamePlaceholder::new(range, b.name.to_string()),
        );
        Ok(serde_json::to_value(result).unwrap_or(Value::Null))
    })
}

pub(super) fn rename(s: &Snapshot, params: RenameParams) -> Answer<Value> {
    let at = params.text_document_position_params;
    with_renamable(s, at.position, |_, scopes, b| {
        let new = params.new_name.trim();
        check_new_name(new, b, scopes)?;
        let text = s.text();
        let edits: Vec<Value> = std::iter::once(b.def)
        .chain(b.refs.iter().copied())
        .map(|span| json!({ "range": s.analysis.index.range(text, span.range()), "newText": new }))
        .collect();
        Ok(json!({ "changes": { s.uri.clone(): edits } }))
    })
}

/// Why `new` cannot replace `b`'s name, if it cannot.
fn check_new_name(new: &str, b: &Binding, scopes: &scope::Scopes<'_>) -> Answer<()> {
    let bare = new
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && new.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !bare {
        return Err(format!(
            "`{new}` is not a bare name (letters, digits and `_`, not starting with a digit)"
        ));
    }
    if crate::syntax::lexer::keyword(new).is_some() {
        return Err(format!("`{new}` is a keyword"));
    }
    if b.kind != Kind::Macro && (new == "N" || new == "F") {
        return Err(format!(
            "`{new}` is the line's {}",
            if new == "N" {
                "number of machines"
            } else {
                "output index"
            }
        ));
    }
    if b.kind == Kind::Macro
        && scopes
            .bindings
            .iter()
            .any(|o| o.kind == Kind::Macro && o.name == new)
    {
        return Err(format!("a macro `{new}` exists already"));
    }
    Ok(())
}
