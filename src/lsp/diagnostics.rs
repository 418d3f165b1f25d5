//! `textDocument/publishDiagnostics`: a document checked as `torpl check`
//! checks a file, and its diagnostics in the protocol's form.
//!
//! A program is checked by [`check_program`], the function behind `torpl
//! check`: syntax, names, effector, and, when its `CELL` line names a cell
//! file that loads, verification against the cell's line. The cell is read
//! from disk, relative to the program's file; its problems are published for
//! the cell file's URI, except a cell file that cannot be read at all, which
//! has nowhere to show a problem: that one is shown on the program's `CELL`
//! string. A document whose name ends in `.toml` is taken for a cell file and
//! validated from the editor's text.
//!
//! Each diagnostic keeps its code (`E0101`), severity and message; its notes
//! and help follow the message, one a line; its secondary labels become
//! `relatedInformation`; its source is `torpl`.

use super::line_index::{Encoding, LineIndex};
use super::{Indexed, send, uri};
use crate::cell::{self, Cell};
use crate::diag::{Code, Diagnostic, FileId, Files, Loc, Severity};
use crate::driver::check::check_program;
use crate::driver::input::{Cells, load_text};
use crate::syntax::Parse;
use gen_lsp_types as lsp;
use gen_lsp_types::Notification as _;
use lsp_server::{Connection, Notification};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One check of a document's text.
pub struct Analysis {
    /// Every file read: the document's text first, then its cell.
    pub files: Files,
    /// The document's file in `files`.
    pub file: FileId,
    /// Where its lines start, in the session's encoding.
    pub index: LineIndex,
    pub diagnostics: Vec<Diagnostic>,
    /// `None` for a cell file.
    pub program: Option<ProgramAnalysis>,
}

/// What hover and definition need of a checked program.
pub struct ProgramAnalysis {
    pub parse: Parse,
    cells: Cells,
    cell_path: Option<PathBuf>,
}

impl ProgramAnalysis {
    /// The program's cell, if its `CELL` line names a file that loaded without
    /// errors, with the path it was read from and its file in the analysis.
    pub fn cell(&self) -> Option<(&Cell, &Path, FileId)> {
        let path = self.cell_path.as_deref()?;
        Some((self.cells.loaded(path)?, path, self.cells.file(path)?))
    }
}

/// Checks a document's text; `uri` says where it is (for its `CELL` line).
pub fn analyze(doc_uri: &str, text: &str, encoding: Encoding) -> Analysis {
    let path = uri::to_path(doc_uri);
    let shown = path
        .as_ref()
        .map_or_else(|| doc_uri.to_string(), |p| p.display().to_string());
    let mut files = Files::new();
    let index = LineIndex::new(text, encoding);
    let is_cell = path
        .as_deref()
        .and_then(Path::extension)
        .is_some_and(|e| e == "toml");
    if is_cell {
        let file = files.add(shown, text);
        let diagnostics = cell::parse(file, &files.get(file).text)
            .err()
            .unwrap_or_default();
        return Analysis {
            files,
            file,
            index,
            diagnostics,
            program: None,
        };
    }
    let mut loaded = load_text(&mut files, shown, text);
    let file = loaded.file;
    let cell_span = loaded.parse.program.cell.as_ref().map(|(_, span)| *span);
    // An unsaved buffer has no directory for its `CELL` line to be relative
    // to: it is checked as a program without a cell.
    let program_path = match path {
        Some(p) => p,
        None => {
            loaded.parse.program.cell = None;
            PathBuf::new()
        }
    };
    let mut cells = Cells::default();
    let (mut diagnostics, _) = check_program(&mut files, &mut cells, &program_path, &loaded, None);
    let cell_path = crate::driver::input::cell_path(&program_path, &loaded.parse, None);
    if let Some(span) = cell_span {
        for d in &mut diagnostics {
            if d.loc.file != file && d.code == Code::E0001 {
                d.loc = Loc { file, span };
            }
        }
    }
    Analysis {
        files,
        file,
        index,
        diagnostics,
        program: Some(ProgramAnalysis {
            parse: loaded.parse,
            cells,
            cell_path,
        }),
    }
}

/// An analysis's diagnostics in the protocol's form, by the URI of the file
/// each is in (the document's own URI for the document).
pub fn to_lsp(
    doc_uri: &str,
    analysis: &Analysis,
    encoding: Encoding,
) -> BTreeMap<String, Vec<lsp::Diagnostic>> {
    let mut ranges = Indexed::new(&analysis.files, encoding);
    let uri_of = |file: FileId| -> String {
        if file == analysis.file {
            doc_uri.to_string()
        } else {
            uri::from_path(Path::new(&analysis.files.get(file).path))
        }
    };
    let mut out: BTreeMap<String, Vec<lsp::Diagnostic>> = BTreeMap::new();
    out.entry(doc_uri.to_string()).or_default();
    for d in &analysis.diagnostics {
        let related: Vec<lsp::DiagnosticRelatedInformation> = d
            .labels
            .iter()
            .map(|l| lsp::DiagnosticRelatedInformation {
                location: lsp::Location {
                    uri: lsp::Uri(uri_of(l.loc.file)),
                    range: ranges.range(l.loc),
                },
                message: l.message.clone(),
            })
            .collect();
        let mut message = d.message.clone();
        for note in &d.notes {
            message.push('\n');
            message.push_str(note);
        }
        for help in &d.help {
            message.push_str("\nhelp: ");
            message.push_str(help);
        }
        let diagnostic = lsp::Diagnostic {
            range: ranges.range(d.loc),
            severity: Some(match d.severity {
                Severity::Error => lsp::DiagnosticSeverity::Error,
                Severity::Warning => lsp::DiagnosticSeverity::Warning,
            }),
            code: Some(lsp::Code::String(d.code.as_str().to_string())),
            code_description: None,
            source: Some("torpl".to_string()),
            message: lsp::Message::String(message),
            tags: None,
            related_information: (!related.is_empty()).then_some(related),
            data: None,
        };
        out.entry(uri_of(d.loc.file)).or_default().push(diagnostic);
    }
    out
}

/// Sends `textDocument/publishDiagnostics` (an empty list clears a file's).
pub fn publish(
    connection: &Connection,
    uri: String,
    version: Option<i32>,
    diagnostics: Vec<lsp::Diagnostic>,
) {
    let params = lsp::PublishDiagnosticsParams {
        uri: lsp::Uri(uri),
        version,
        diagnostics,
    };
    let method = lsp::PublishDiagnosticsNotification::METHOD.as_str();
    send(connection, Notification::new(method.to_string(), params));
}
