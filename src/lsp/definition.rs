//! `textDocument/definition`: from a name in a program to where it is defined.
//!
//! A device (by name or by `M[expr]` with a constant index), an extra
//! position or a part goes to the value of its `name = "..."` in the cell
//! file; a macro call to the macro's name in its definition; the `CELL` file
//! name to the start of the cell file.

use super::lookup::{self, Item, Target};
use super::uri;
use super::{Answer, Snapshot};
use crate::diag::{FileId, Loc, Span};
use gen_lsp_types::{Definition, DefinitionParams, DefinitionResponse, Location, Uri};

pub(super) fn definition(
    s: &Snapshot,
    params: DefinitionParams,
) -> Answer<Option<DefinitionResponse>> {
    Ok(definition_at(s, params))
}

fn definition_at(s: &Snapshot, params: DefinitionParams) -> Option<DefinitionResponse> {
    let encoding = s.encoding();
    let at = params.text_document_position_params;
    let doc_uri = at.text_document.uri.0;
    let (text, analysis) = (s.text(), &*s.analysis);
    let program = analysis.program.as_ref()?;
    let offset = analysis.index.offset(text, at.position);
    let item = lookup::item_at(&program.parse.program, offset)?;
    let in_cell = |span: Span| -> Option<(String, FileId, Span)> {
        let (_, path, file) = program.cell()?;
        Some((uri::from_path(path), file, span))
    };
    let (target_uri, file, span) = match item {
        Item::Place(place) => {
            let (cell, ..) = program.cell()?;
            match lookup::resolve(place, cell)? {
                Target::Device(i) => in_cell(cell.device_span(i))?,
                Target::Position(i) => in_cell(cell.position_span(i))?,
            }
        }
        Item::Part(name) => {
            let (cell, ..) = program.cell()?;
            let i = cell.parts.iter().position(|p| p.name == name.text)?;
            in_cell(cell.spans.parts.get(i).copied()?)?
        }
        Item::CellFile(_) => in_cell(Span::default())?,
        Item::Macro(name) => {
            let m = program
                .parse
                .program
                .macros
                .iter()
                .find(|m| m.name.text == name.text)?;
            (doc_uri.clone(), analysis.file, m.name.span)
        }
    };
    let mut ranges = super::Indexed::new(&analysis.files, encoding);
    let range = ranges.range(Loc { file, span });
    Some(DefinitionResponse::Definition(Definition::Location(
        Location {
            uri: Uri(target_uri),
            range,
        },
    )))
}
