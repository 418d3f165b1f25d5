//! Showing diagnostics: ariadne reports for a terminal, and the JSON form of
//! TORPL.md section 4.

use super::{Diagnostic, Files, Severity};
use ariadne::{Config, IndexType, Label, Report, ReportKind};
use serde::Serialize;

/// A source line longer than this many bytes is shown cut to a window
/// around what the report points at, so that a report stays readable.
pub const MAX_SHOWN_LINE: usize = 200;
/// How much of a long line is kept before and after the spans on it.
const SHOWN_CONTEXT: usize = 60;

/// A file's text with its long lines cut, and where the cuts are.
struct Elided {
    text: String,
    /// (start, end, bytes of the replacement) of each cut, in order.
    cuts: Vec<(usize, usize, usize)>,
}

impl Elided {
    /// The offset in the cut text of `offset` in the original; an offset
    /// inside a cut lands on its `…`.
    fn map(&self, offset: usize) -> usize {
        let mut shift = 0isize;
        for &(start, end, with) in &self.cuts {
            if offset < start {
                break;
            }
            if offset < end {
                return (start as isize + shift) as usize;
            }
            shift += with as isize - (end - start) as isize;
        }
        (offset as isize + shift) as usize
    }
}

/// `text` with every line longer than [`MAX_SHOWN_LINE`] that holds one of
/// `spans` cut to a window around them; `None` if no such line.
fn elide(text: &str, spans: &[std::ops::Range<usize>]) -> Option<Elided> {
    const MARK: &str = "…";
    let floor = |mut i: usize| {
        while !text.is_char_boundary(i) {
            i -= 1;
        }
        i
    };
    let mut windows: Vec<(usize, usize, usize, usize)> = Vec::new();
    for span in spans {
        let at = span.start.min(text.len());
        let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
        let line_end = text[at..].find('\n').map_or(text.len(), |i| at + i);
        if line_end - line_start <= MAX_SHOWN_LINE {
            continue;
        }
        let end = span.end.clamp(at, line_end);
        let a = floor(at.saturating_sub(SHOWN_CONTEXT).max(line_start));
        let b = floor((end + SHOWN_CONTEXT).min(line_end).min(a + MAX_SHOWN_LINE));
        match windows.iter_mut().find(|w| w.0 == line_start) {
            Some(w) => {
                w.2 = w.2.min(a);
                w.3 = w.3.max(b).min(w.2 + MAX_SHOWN_LINE).max(w.2);
                w.3 = floor(w.3);
            }
            None => windows.push((line_start, line_end, a, b)),
        }
    }
    if windows.is_empty() {
        return None;
    }
    windows.sort();
    let mut cuts = Vec::new();
    for (line_start, line_end, a, b) in windows {
        if a > line_start {
            cuts.push((line_start, a, MARK.len()));
        }
        if b < line_end {
            cuts.push((b, line_end, MARK.len()));
        }
    }
    let mut out = String::with_capacity(text.len());
    let mut at = 0;
    for &(start, end, _) in &cuts {
        out.push_str(&text[at..start]);
        out.push_str(MARK);
        at = end;
    }
    out.push_str(&text[at..]);
    Some(Elided { text: out, cuts })
}

/// Renders diagnostics as ariadne reports, one after another.
pub fn human(files: &Files, diagnostics: &[Diagnostic], color: bool) -> String {
    let mut out = Vec::new();
    let cache = ariadne::sources(files.iter().map(|(_, f)| (f.path.clone(), f.text.clone())));
    let mut cache = cache;
    for d in diagnostics {
        // A report that points into a very long line gets its own sources,
        // with that line cut around the spans, and the spans moved to match.
        let mut elided: Vec<(super::FileId, Elided)> = Vec::new();
        let mut locs = vec![d.loc];
        locs.extend(d.labels.iter().map(|l| l.loc));
        for loc in &locs {
            if elided.iter().any(|(f, _)| *f == loc.file) {
                continue;
            }
            let spans: Vec<_> = locs
                .iter()
                .filter(|l| l.file == loc.file)
                .map(|l| l.span.range())
                .collect();
            if let Some(e) = elide(&files.get(loc.file).text, &spans) {
                elided.push((loc.file, e));
            }
        }
        let range = |loc: &super::Loc| match elided.iter().find(|(f, _)| *f == loc.file) {
            Some((_, e)) => {
                let r = loc.span.range();
                e.map(r.start)..e.map(r.end).max(e.map(r.start))
            }
            None => loc.span.range(),
        };
        let file = files.get(d.loc.file);
        let kind = match d.severity {
            Severity::Error => ReportKind::Error,
            Severity::Warning => ReportKind::Warning,
        };
        let config = Config::default()
            .with_index_type(IndexType::Byte)
            .with_color(color);
        let primary = (file.path.clone(), range(&d.loc));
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
                Label::new((path, range(&label.loc)))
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
        let report = report.finish();
        let written = if elided.is_empty() {
            report.write(&mut cache, &mut out)
        } else {
            let own = ariadne::sources(files.iter().map(|(id, f)| {
                let text = match elided.iter().find(|(e, _)| *e == id) {
                    Some((_, e)) => e.text.clone(),
                    None => f.text.clone(),
                };
                (f.path.clone(), text)
            }));
            report.write(own, &mut out)
        };
        written.expect("rendering into memory with every source present");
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diag::{Code, Span};

    #[test]
    fn a_long_line_is_cut_around_the_span_and_the_span_still_points_at_its_text() {
        let line = format!(
            "{}MOVE EMPTY TO nowhere{}",
            "a ".repeat(2000),
            " b".repeat(2000)
        );
        let text = format!("PROGRAM p\n{line}\nHALT\n");
        let mut files = Files::new();
        let file = files.add("long.torpl", text.as_str());
        let at = text.find("nowhere").expect("in the text");
        let d = Diagnostic::new(Code::E1002, file, Span::new(at, at + 7), "unknown position");
        let out = human(&files, &[d], false);
        let widest = out.lines().map(|l| l.chars().count()).max().unwrap_or(0);
        assert!(
            widest < MAX_SHOWN_LINE + 40,
            "a line of {widest} columns:\n{out}"
        );
        // The underline sits under `nowhere` in the cut line.
        let shown = out
            .lines()
            .find(|l| l.contains("nowhere"))
            .expect("the line");
        let marks = out
            .lines()
            .find(|l| l.contains("───"))
            .expect("the underline");
        let col = |l: &str, pat: &str| l.find(pat).map(|b| l[..b].chars().count());
        assert_eq!(col(shown, "nowhere"), col(marks, "─"), "\n{out}");
        assert!(shown.contains('…'));
    }

    #[test]
    fn offsets_inside_and_after_a_cut_map_onto_the_cut_text() {
        let text = format!("{}X{}\nnext", "a".repeat(500), "b".repeat(500));
        let spans = vec![std::ops::Range {
            start: 500,
            end: 501,
        }];
        let e = elide(&text, &spans).expect("a long line");
        let x = e.map(500);
        assert_eq!(&e.text[x..x + 1], "X");
        assert_eq!(e.map(0), 0, "the cut's start lands on its mark");
        let next = text.find("next").expect("in the text");
        assert_eq!(&e.text[e.map(next)..], "next");
    }
}
