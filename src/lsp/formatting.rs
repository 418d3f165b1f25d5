//! `textDocument/formatting`: the layout of `torpl fmt`, as one edit that
//! replaces the whole document (none when it is already formatted).
//!
//! Like `torpl fmt`, the formatter refuses a program with syntax errors: the
//! answer is then no edit, and a message tells the user why. The editor's
//! tab size and other options are ignored: the layout is canonical. The
//! document's line ends are kept: a document whose first line ends in `\r\n`
//! gets `\r\n` after every line.

use super::{Answer, Snapshot};
use gen_lsp_types::{DocumentFormattingParams, MessageType, Position, Range, TextEdit};

pub(super) fn formatting(
    s: &Snapshot,
    _params: DocumentFormattingParams,
) -> Answer<Option<Vec<TextEdit>>> {
    let (text, analysis) = (s.text(), &*s.analysis);
    let Some(program) = analysis.program.as_ref() else {
        return Ok(None);
    };
    match crate::syntax::fmt::format(&program.parse, text) {
        Some(formatted) => {
            let formatted = with_line_ends_of(text, formatted);
            if formatted == text {
                return Ok(Some(Vec::new()));
            }
            Ok(Some(vec![TextEdit {
                range: Range {
                    start: Position {
                        line: 0,
                        character: 0,
                    },
                    end: analysis.index.position(text, text.len()),
                },
                new_text: formatted,
            }]))
        }
        None => {
            s.show_message(
                MessageType::Warning,
                "torpl: not formatted: the program has syntax errors".to_string(),
            );
            Ok(None)
        }
    }
}

/// `formatted` (with `\n` line ends) with the line ends of `original`:
/// `\r\n` if its first line ends so.
fn with_line_ends_of(original: &str, formatted: String) -> String {
    let crlf = original
        .find('\n')
        .is_some_and(|i| original[..i].ends_with('\r'));
    if crlf {
        // A comment's text may end in the `\r` of its line end already.
        formatted.replace("\r\n", "\n").replace('\n', "\r\n")
    } else {
        formatted
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn crlf_documents_keep_crlf() {
        assert_eq!(
            super::with_line_ends_of("A\r\nB", "A\nB\n".into()),
            "A\r\nB\r\n"
        );
        assert_eq!(
            super::with_line_ends_of("A\nB\r\n", "A\nB\n".into()),
            "A\nB\n"
        );
        assert_eq!(super::with_line_ends_of("A", "A\n".into()), "A\n");
    }
}
