//! One document's analysis, in the two stages the server runs them: the
//! static check at once (syntax, names, indices, lints: the first stage of
//! [`crate::driver::check`]), and verification against the program's cell
//! after the edits pause ([`verify`]). Knows nothing of threads or of the
//! protocol's messages; the worker ([`super::worker`]) runs these.
//!
//! A program's cell is read from disk, relative to the program's file; a cell
//! file that cannot be read at all has nowhere to show its problem, so that
//! one is shown on the program's `CELL` string. A document whose name ends in
//! `.toml` is taken for a cell file and validated from the editor's text.

use super::line_index::{Encoding, LineIndex};
use super::uri;
use crate::cell::Cell;
use crate::diag::{Code, Diagnostic, FileId, Files, Loc, Span};
use crate::driver::check::{check_program_static, verify_program};
use crate::driver::input::{Cells, load_text, parse_cell, reload_text};
use crate::syntax::Parse;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// Diagnostics in the protocol's form, by the URI of the file each is in.
pub type LspDiagnostics = std::collections::BTreeMap<String, Vec<gen_lsp_types::Diagnostic>>;

/// The static check of one version of a document's text.
pub struct Analysis {
    pub version: i32,
    /// Every file read: the document's text first, then its cell.
    pub files: Files,
    /// The document's file in `files`.
    pub file: FileId,
    /// Where its lines start, in the session's encoding.
    pub index: LineIndex,
    /// What the static check found (the whole set when `verify` is false).
    pub diagnostics: Vec<Diagnostic>,
    /// Whether verification remains to be done.
    pub verify: bool,
    /// `diagnostics` in the protocol's form, by the URI of the file each is in.
    pub lsp: LspDiagnostics,
    /// `None` for a cell file.
    pub program: Option<ProgramAnalysis>,
}

/// What the requests need of a checked program.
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

impl Analysis {
    /// The document's text.
    pub fn text(&self) -> &str {
        &self.files.get(self.file).text
    }
}

/// The static check of a document's text; `doc_uri` says where it is (for
/// its `CELL` line). The parse of `previous`, an analysis of an earlier text
/// of the same document, is reused where the edit allows.
pub fn analyze(
    doc_uri: &str,
    version: i32,
    text: &str,
    encoding: Encoding,
    previous: Option<&Analysis>,
) -> Analysis {
    let mut analysis = check(doc_uri, version, text, encoding, previous);
    analysis.lsp = super::diagnostics::to_lsp(doc_uri, &analysis, &analysis.diagnostics, encoding);
    analysis
}

fn check(
    doc_uri: &str,
    version: i32,
    text: &str,
    encoding: Encoding,
    previous: Option<&Analysis>,
) -> Analysis {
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
        let diagnostics = parse_cell(file, &files.get(file).text)
            .err()
            .unwrap_or_default();
        return Analysis {
            version,
            files,
            file,
            index,
            diagnostics,
            verify: false,
            lsp: LspDiagnostics::new(),
            program: None,
        };
    }
    let old = previous.and_then(|a| Some((a.text(), &a.program.as_ref()?.parse)));
    let mut loaded = match old {
        Some((old_text, old_parse)) => reload_text(&mut files, shown, text, old_text, old_parse),
        None => load_text(&mut files, shown, text),
    };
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
    let checked = check_program_static(&mut files, &mut cells, &program_path, &loaded);
    let mut diagnostics = checked.diagnostics;
    let cell_path = crate::driver::input::cell_path(&program_path, &loaded.parse, None);
    if let Some(span) = cell_span {
        for d in &mut diagnostics {
            if d.loc.file != file && d.code == Code::E0001 {
                d.loc = Loc { file, span };
            }
        }
    }
    Analysis {
        version,
        files,
        file,
        index,
        diagnostics,
        verify: checked.verify,
        lsp: LspDiagnostics::new(),
        program: Some(ProgramAnalysis {
            parse: loaded.parse,
            cells,
            cell_path,
        }),
    }
}

/// What verification found for one version of a program.
pub struct Verified {
    pub version: i32,
    /// The program's whole set of diagnostics, as `torpl check` reports them.
    pub diagnostics: Vec<Diagnostic>,
    /// The guards proved to remove an E3001 ([`super::code_actions`]).
    pub guards: Vec<super::code_actions::Guard>,
    /// `diagnostics` in the protocol's form.
    pub lsp: LspDiagnostics,
}

/// Verifies the program of `analysis` against its cell, unless `cancel` is
/// set first; `None` if it was (the result is then stale and dropped) or if
/// there is nothing to verify.
pub fn verify(doc_uri: &str, analysis: &Analysis, cancel: &Arc<AtomicBool>) -> Option<Verified> {
    let program = analysis.program.as_ref()?;
    let (cell, ..) = program.cell()?;
    let budget = crate::verify::Budget {
        cancel: Some(cancel.clone()),
        ..crate::verify::Budget::default()
    };
    let cancelled = || cancel.load(std::sync::atomic::Ordering::Relaxed);
    let diagnostics = verify_program(
        analysis.file,
        analysis.text(),
        &program.parse,
        cell,
        budget.clone(),
    );
    if cancelled() {
        return None;
    }
    let guards = super::code_actions::prove_guards(analysis, cell, &diagnostics, &budget);
    if cancelled() {
        return None;
    }
    let encoding = analysis.index.encoding();
    let lsp = super::diagnostics::to_lsp(doc_uri, analysis, &diagnostics, encoding);
    Some(Verified {
        version: analysis.version,
        diagnostics,
        guards,
        lsp,
    })
}

/// The diagnostics of the last verification, moved to a newer text: those
/// before the edited part stay, those after it move with the text, those in
/// it are dropped (verification of the new text replaces them all soon).
/// Only the diagnostics that the static check cannot find are kept.
pub fn carry_over(
    verified: &Verified,
    old_static: &[Diagnostic],
    old_text: &str,
    new_text: &str,
    file: FileId,
) -> Vec<Diagnostic> {
    let crate::syntax::reparse::Edit {
        start: prefix,
        old_end: old_tail,
        new_end,
    } = crate::syntax::reparse::Edit::between(old_text, new_text);
    let moved = |span: Span| -> Option<Span> {
        let (s, e) = (span.start as usize, span.end as usize);
        if e <= prefix {
            Some(span)
        } else if s >= old_tail {
            let to = |x: usize| x - old_tail + new_end;
            Some(Span::new(to(s), to(e)))
        } else {
            None
        }
    };
    verified
        .diagnostics
        .iter()
        .filter(|d| {
            !old_static
                .iter()
                .any(|o| o.code == d.code && o.loc == d.loc)
        })
        .filter_map(|d| {
            let mut d = d.clone();
            if d.loc.file != file {
                return None;
            }
            d.loc.span = moved(d.loc.span)?;
            d.labels.retain_mut(|l| {
                l.loc.file != file
                    || moved(l.loc.span).is_some_and(|s| {
                        l.loc.span = s;
                        true
                    })
            });
            Some(d)
        })
        .collect()
}
