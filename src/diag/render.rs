//! Showing diagnostics: ariadne reports for a terminal, and the JSON form of
//! TORPL.md section 4.

use super::{Diagnostic, Files, Severity};
use ariadne::{Config, IndexType, Label, Report, ReportKind};
use serde::Serialize;

/// Renders diagnostics as ariadne reports, one after another.
pub fn human(files: &Files, diagnostics: &[Diagnostic], color: bool) -> String {
    let mut out = Vec::new();
    let cache = ariadne::sources(files.iter().map(|(_, f)| (f.path.clone(), f.text.clone())));
    let mut cache = cache;
    for d in diagnostics {
        let file = files.get(d.loc.file);
        let kind = match d.severity {
            Severity::Error => ReportKind::Error,
            Severity::Warning => ReportKind::Warning,
        };
        let config = Config::default()
            .with_index_type(IndexType::Byte)
            .with_color(color);
        let primary = (file.path.clone(), d.loc.span.range());
        let mut report = Report::build(kind, primary.clone())
            .with_config(config)
            .with_code(d.code.as_str())
            .with_message(&d.message)
            .with_label(
                Label::new(primary)
                    .with_message(primary_message(d))
                    .with_order(-1),
            );
        for (i, label) in d.labels.iter().enumerate() {
            let path = files.get(label.loc.file).path.clone();
            report = report.with_label(
                Label::new((path, label.loc.span.range()))
                    .with_message(&label.message)
                    .with_order(i as i32),
            );
        }
        for note in &d.notes {
            report.add_note(note);
        }
        for help in &d.help {
            report.add_help(help);
        }
        // Writing into a Vec cannot fail, and every file id comes from `files`.
        report
            .finish()
            .write(&mut cache, &mut out)
            .expect("rendering into memory with every source present");
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn primary_message(d: &Diagnostic) -> &str {
    d.primary_label.as_deref().unwrap_or(d.code.summary())
}

#[derive(Serialize)]
struct JsonLabel<'a> {
    message: &'a str,
    file: &'a str,
    line: usize,
    column: usize,
}

#[derive(Serialize)]
struct JsonDiagnostic<'a> {
    code: &'static str,
    severity: Severity,
    message: &'a str,
    file: &'a str,
    line: usize,
    column: usize,
    end_line: usize,
    end_column: usize,
    labels: Vec<JsonLabel<'a>>,
    notes: Vec<String>,
}

#[derive(Serialize)]
struct JsonDiagnostics<'a> {
    diagnostics: Vec<JsonDiagnostic<'a>>,
}

/// The JSON object `{"diagnostics": [...]}` (lines and columns 1-based).
pub fn json_value(files: &Files, diagnostics: &[Diagnostic]) -> serde_json::Value {
    let diagnostics = diagnostics
        .iter()
        .map(|d| {
            let file = files.get(d.loc.file);
            let (line, column) = file.line_col(d.loc.span.start);
            let (end_line, end_column) = file.line_col(d.loc.span.end);
            JsonDiagnostic {
                code: d.code.as_str(),
                severity: d.severity,
                message: &d.message,
                file: &file.path,
                line,
                column,
                end_line,
                end_column,
                labels: d
                    .labels
                    .iter()
                    .map(|l| {
                        let f = files.get(l.loc.file);
                        let (line, column) = f.line_col(l.loc.span.start);
                        JsonLabel {
                            message: &l.message,
                            file: &f.path,
                            line,
                            column,
                        }
                    })
                    .collect(),
                notes: d
                    .notes
                    .iter()
                    .cloned()
                    .chain(d.help.iter().map(|h| format!("help: {h}")))
                    .collect(),
            }
        })
        .collect();
    // Serialising plain structs of strings and numbers cannot fail.
    serde_json::to_value(JsonDiagnostics { diagnostics }).expect("plain data serialises")
}

/// The JSON form, pretty-printed.
pub fn json(files: &Files, diagnostics: &[Diagnostic]) -> String {
    // A `Value` always serialises.
    serde_json::to_string_pretty(&json_value(files, diagnostics)).expect("a JSON value serialises")
}
