//! Diagnostics: what every layer reports, and how it is shown.
//!
//! A [`Diagnostic`] has a stable [`Code`], a severity, a message, a primary span
//! in one file, labelled secondary spans and notes (TORPL.md section 4). Layers
//! build them; [`render`] turns them into ariadne reports or the JSON form.

pub mod codes;
pub mod render;

pub use codes::Code;

use std::ops::Range;

/// How bad a diagnostic is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    Warning,
    Error,
}

/// A byte range in one file's text.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Span {
    pub start: u32,
    pub end: u32,
}

impl Span {
    pub fn new(start: usize, end: usize) -> Span {
        // Files are at most 16 MiB (E0201), so every offset fits in u32.
        Span {
            start: start as u32,
            end: end as u32,
        }
    }

    /// The smallest span covering both.
    pub fn cover(self, other: Span) -> Span {
        Span {
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }

    pub fn range(self) -> Range<usize> {
        self.start as usize..self.end as usize
    }

    pub fn len(self) -> usize {
        (self.end - self.start) as usize
    }

    pub fn is_empty(self) -> bool {
        self.start == self.end
    }
}

impl From<Range<usize>> for Span {
    fn from(r: Range<usize>) -> Span {
        Span::new(r.start, r.end)
    }
}

/// Which file a span is in: an index into a [`Files`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FileId(pub u32);

/// A place in a file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Loc {
    pub file: FileId,
    pub span: Span,
}

/// A secondary span with its message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Label {
    pub loc: Loc,
    pub message: String,
}

/// One problem found in a program or a cell file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    pub code: Code,
    pub severity: Severity,
    pub message: String,
    pub loc: Loc,
    /// The text under the primary span; by default the code's summary.
    pub primary_label: Option<String>,
    pub labels: Vec<Label>,
    pub notes: Vec<String>,
    pub help: Vec<String>,
}

impl Diagnostic {
    /// A diagnostic of `code` at `span` of `file`, with the code's own severity.
    pub fn new(code: Code, file: FileId, span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            code,
            severity: code.severity(),
            message: message.into(),
            loc: Loc { file, span },
            primary_label: None,
            labels: Vec::new(),
            notes: Vec::new(),
            help: Vec::new(),
        }
    }

    /// Sets the text under the primary span.
    pub fn primary(mut self, text: impl Into<String>) -> Diagnostic {
        self.primary_label = Some(text.into());
        self
    }

    /// Adds a label in the same file as the primary span.
    pub fn label(mut self, span: Span, message: impl Into<String>) -> Diagnostic {
        let file = self.loc.file;
        self.labels.push(Label {
            loc: Loc { file, span },
            message: message.into(),
        });
        self
    }

    /// Adds a label in any file.
    pub fn label_at(mut self, loc: Loc, message: impl Into<String>) -> Diagnostic {
        self.labels.push(Label {
            loc,
            message: message.into(),
        });
        self
    }

    pub fn note(mut self, note: impl Into<String>) -> Diagnostic {
        self.notes.push(note.into());
        self
    }

    pub fn help(mut self, help: impl Into<String>) -> Diagnostic {
        self.help.push(help.into());
        self
    }

    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// One source file: its path as the user named it, its text and where its lines start.
#[derive(Clone, Debug)]
pub struct SourceFile {
    pub path: String,
    pub text: String,
    line_starts: Vec<u32>,
}

impl SourceFile {
    pub fn new(path: impl Into<String>, text: impl Into<String>) -> SourceFile {
        let text = text.into();
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i as u32 + 1));
        SourceFile {
            path: path.into(),
            text,
            line_starts,
        }
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, offset: u32) -> (usize, usize) {
        let offset = offset.min(self.text.len() as u32);
        let line = self.line_starts.partition_point(|&s| s <= offset) - 1;
        let start = self.line_starts[line] as usize;
        let mut end = offset as usize;
        while !self.text.is_char_boundary(end) {
            end -= 1;
        }
        let column = self.text[start..end].chars().count() + 1;
        (line + 1, column)
    }

    /// Byte offset of a 0-based line and character column, clamped to the text.
    pub fn offset(&self, line: usize, column: usize) -> usize {
        let Some(&start) = self.line_starts.get(line) else {
            return self.text.len();
        };
        let start = start as usize;
        let line_text = self.text[start..].split('\n').next().unwrap_or("");
        start
            + line_text
                .char_indices()
                .nth(column)
                .map_or(line_text.len(), |(i, _)| i)
    }
}

/// Every file a run has read, so that diagnostics can name them.
#[derive(Clone, Debug, Default)]
pub struct Files {
    files: Vec<SourceFile>,
}

impl Files {
    pub fn new() -> Files {
        Files::default()
    }

    pub fn add(&mut self, path: impl Into<String>, text: impl Into<String>) -> FileId {
        self.files.push(SourceFile::new(path, text));
        FileId(self.files.len() as u32 - 1)
    }

    pub fn get(&self, id: FileId) -> &SourceFile {
        &self.files[id.0 as usize]
    }

    pub fn iter(&self) -> impl Iterator<Item = (FileId, &SourceFile)> {
        self.files
            .iter()
            .enumerate()
            .map(|(i, f)| (FileId(i as u32), f))
    }
}

/// Names longer than this get no "did you mean": a misspelling is a slip in
/// a word, not a line of text, and the edit distance costs the product of
/// the two lengths.
pub const MAX_SUGGESTED_NAME: usize = 64;

/// The candidate closest to `name`, if it is close enough to be a likely
/// misspelling (case differences count as near): a Levenshtein distance
/// (strsim's) of at most a third of the name's length. Candidates whose
/// length differs by more than that cannot be that near and are skipped
/// without computing it, and names longer than [`MAX_SUGGESTED_NAME`] are
/// not compared at all, so that the cost is bounded whatever the input.
pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let len = name.chars().count();
    if len > MAX_SUGGESTED_NAME {
        return None;
    }
    let limit = (len / 3).max(1);
    candidates
        .into_iter()
        .filter(|c| *c != name)
        .filter(|c| c.chars().count().abs_diff(len) <= limit)
        .map(|c| {
            let d = if c.eq_ignore_ascii_case(name) {
                0
            } else {
                strsim::levenshtein(name, c)
            };
            (d, c)
        })
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, c)| (*d, *c))
        .map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_characters_from_one() {
        let f = SourceFile::new("t", "ab\nçd\n");
        assert_eq!(f.line_col(0), (1, 1));
        assert_eq!(f.line_col(3), (2, 1));
        assert_eq!(f.line_col(5), (2, 2)); // after the two-byte ç
        assert_eq!(f.offset(1, 1), 5);
    }

    #[test]
    fn suggestions_prefer_the_nearest_name() {
        assert_eq!(
            did_you_mean("lathe_b", ["lathe_B", "miller_A"]),
            Some("lathe_B")
        );
        assert_eq!(did_you_mean("mller", ["miller", "lathe"]), Some("miller"));
        assert_eq!(did_you_mean("zzz", ["miller", "lathe"]), None);
    }

    #[test]
    fn long_names_are_not_compared_and_lengths_far_apart_are_skipped() {
        let long = "x".repeat(MAX_SUGGESTED_NAME + 1);
        let near = format!("{long}y");
        assert_eq!(did_you_mean(&long, [near.as_str()]), None);
        let fits = "x".repeat(MAX_SUGGESTED_NAME);
        let typo = format!("{}y", &fits[1..]);
        assert_eq!(did_you_mean(&fits, [typo.as_str()]), Some(typo.as_str()));
        // Six letters allow two edits: "lathe" (5) is near, "lathe_ab" (8) not.
        assert_eq!(did_you_mean("lathes", ["lathe_ab"]), None);
        assert_eq!(did_you_mean("lathes", ["lathe"]), Some("lathe"));
    }

    #[test]
    fn every_code_is_unique_and_documented() {
        let mut seen = std::collections::HashSet::new();
        for code in Code::ALL {
            assert!(seen.insert(code.as_str()), "{} twice", code.as_str());
            assert!(
                !code.explanation().trim().is_empty(),
                "{} has no doc",
                code.as_str()
            );
        }
    }
}
