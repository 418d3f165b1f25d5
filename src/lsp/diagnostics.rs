//! `textDocument/publishDiagnostics`: a document's diagnostics in the
//! protocol's form.
//!
//! Each diagnostic keeps its code (`E0101`), severity and message; its notes
//! and help follow the message, one a line; its secondary labels become
//! `relatedInformation`; its source is `torpl`.

use super::analysis::Analysis;
use super::line_index::Encoding;
use super::{Indexed, uri};
use crate::diag::{Diagnostic, FileId, Severity};
use gen_lsp_types as lsp;
use std::collections::BTreeMap;
use std::path::Path;

/// Diagnostics of an analysis's files in the protocol's form, by the URI of
/// the file each is in (the document's own URI for the document).
pub fn to_lsp(
    doc_uri: &str,
    analysis: &Analysis,
    diagnostics: &[Diagnostic],
    encoding: Encoding,
) -> BTreeMap<String, Vec<lsp::Diagnostic>> {
    let mut ranges = Indexed::new(&analysis.files, encoding);
    let mut out: BTreeMap<String, Vec<lsp::Diagnostic>> = BTreeMap::new();
    out.entry(doc_uri.to_string()).or_default();
    for d in diagnostics {
        let file_uri = uri_of(doc_uri, analysis, d.loc.file);
        out.entry(file_uri)
            .or_default()
            .push(lsp_diagnostic(doc_uri, analysis, &mut ranges, d));
    }
    out
}

/// The URI of a file of an analysis.
fn uri_of(doc_uri: &str, analysis: &Analysis, file: FileId) -> String {
    if file == analysis.file {
        doc_uri.to_string()
    } else {
        uri::from_path(Path::new(&analysis.files.get(file).path))
    }
}

/// One diagnostic in the protocol's form.
pub fn lsp_diagnostic(
    doc_uri: &str,
    analysis: &Analysis,
    ranges: &mut Indexed<'_>,
    d: &Diagnostic,
) -> lsp::Diagnostic {
    let related: Vec<lsp::DiagnosticRelatedInformation> = d
        .labels
        .iter()
        .map(|l| lsp::DiagnosticRelatedInformation {
            location: lsp::Location {
                uri: lsp::Uri(uri_of(doc_uri, analysis, l.loc.file)),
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
    lsp::Diagnostic {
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
    }
}
