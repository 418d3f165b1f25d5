//! The incremental reparse (`torpl::syntax::reparse`) against parsing the
//! whole text: on chains of random edits of every program the repository
//! ships, each step's result equals the whole parse of its text, tree,
//! spans, comments and diagnostics; and the edits a user types inside a
//! valid program are really taken incrementally.

use proptest::prelude::*;
use std::path::{Path, PathBuf};
use torpl::diag::FileId;
use torpl::syntax::reparse::{is_incremental, reparse};
use torpl::syntax::{Parse, parse};

/// Every `.torpl` file under `programs/` and `tests/`.
fn programs() -> Vec<(PathBuf, String)> {
    fn walk(dir: &Path, out: &mut Vec<(PathBuf, String)>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        let mut entries: Vec<_> = entries.flatten().map(|e| e.path()).collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|e| e == "torpl")
                && let Ok(text) = std::fs::read_to_string(&p)
            {
                out.push((p, text));
            }
        }
    }
    let mut out = Vec::new();
    walk(Path::new("programs"), &mut out);
    walk(Path::new("tests"), &mut out);
    out
}

fn assert_same(got: &Parse, want: &Parse, text: &str) {
    assert_eq!(got.program, want.program, "tree of:\n{text}");
    assert_eq!(got.comments, want.comments, "comments of:\n{text}");
    let codes = |p: &Parse| {
        p.diagnostics
            .iter()
            .map(|d| (d.code, d.loc.span, d.message.clone()))
            .collect::<Vec<_>>()
    };
    assert_eq!(codes(got), codes(want), "diagnostics of:\n{text}");
}

/// What an edit inserts: what typing, pasting and deleting make, and the
/// characters that could fool a reparse of a few lines (a line break, a
/// quote, a block's opening or END, END PROGRAM, a byte-order mark).
const INSERTS: &[&str] = &[
    "",
    "#",
    "x",
    "1",
    " ",
    "\n",
    "\r\n",
    ";",
    "\"",
    "[",
    "M[",
    "END",
    "END LOOP\n",
    "LOOP\n",
    "IF M[0] EQ FREE THEN\n",
    "  MOVE EMPTY TO M[1]\n",
    "HALT\n",
    "; HALT",
    "END PROGRAM\n",
    "MACRO m()\nHALT\nEND MACRO\n",
    "\u{feff}",
    "é",
];

/// A byte offset of `text` moved back to a character boundary.
fn boundary(text: &str, mut at: usize) -> usize {
    at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    at
}

/// `(where, how much to delete, what to insert)`, as fractions of the text.
fn edit() -> impl Strategy<Value = (f64, usize, usize)> {
    (
        0.0..=1.0f64,
        prop_oneof![Just(0usize), 0..4usize, 0..80usize],
        0..INSERTS.len(),
    )
}

fn apply(text: &str, (at, delete, insert): (f64, usize, usize)) -> String {
    let start = boundary(text, (at * text.len() as f64) as usize);
    let end = boundary(text, start + delete).max(start);
    format!("{}{}{}", &text[..start], INSERTS[insert], &text[end..])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn a_chain_of_edits_reparses_as_the_whole_text_parses(
        which in any::<prop::sample::Index>(),
        edits in prop::collection::vec(edit(), 1..8),
    ) {
        let files = programs();
        let (_, text) = which.get(&files);
        let file = FileId(0);
        let mut text = text.clone();
        let mut parsed = parse(file, &text);
        for e in edits {
            let next = apply(&text, e);
            let got = reparse(file, &text, &parsed, &next);
            assert_same(&got, &parse(file, &next), &next);
            text = next;
            parsed = got;
        }
    }
}

/// The paper's loop repeated at the top level, as the language server's
/// benchmark has it.
fn long_program() -> String {
    let mut s = String::from("PROGRAM long\nCELL \"mill-lathe.cell.toml\"\n");
    for _ in 0..50 {
        s.push_str("LOOP\n  FOR i = 0 TO N\n    IF M[i] EQ READY AND M[i+1] EQ FREE THEN  # serve i\n      MOVE EMPTY TO M[i]\n      PICKUP part AT M[i]\n    END IF\n  END FOR\nEND LOOP\n");
    }
    s
}

#[test]
fn typing_inside_a_valid_program_reparses_only_its_lines() {
    let file = FileId(0);
    let old = long_program();
    let parsed = parse(file, &old);
    assert!(parsed.diagnostics.is_empty());
    let middle = old.len() / 2;
    let line = old[middle..]
        .find("MOVE EMPTY TO M[i]")
        .map(|i| middle + i + 14);
    let line = line.expect("the program has moves");
    let break_at = middle + old[middle..].find('\n').expect("lines") + 1;
    let cases = [
        format!("{old}#"),
        format!("{old}HALT\n"),
        // `M[i]` to `M[i+1]`, a blank line, one space less of indentation.
        format!("{}+1{}", &old[..line + 3], &old[line + 3..]),
        format!("{}\n{}", &old[..break_at], &old[break_at..]),
        format!("{}{}", &old[..line - 15], &old[line - 14..]),
    ];
    for (i, new) in cases.iter().enumerate() {
        assert!(
            is_incremental(file, &old, &parsed, new),
            "case {i} not incremental:\n{new}"
        );
        assert_same(&reparse(file, &old, &parsed, new), &parse(file, new), new);
    }
    // The header, and an edit that leaves an error, take the whole parse.
    let renamed = old.replacen("PROGRAM long", "PROGRAM longer", 1);
    assert!(!is_incremental(file, &old, &parsed, &renamed));
    let broken = format!("{old}MOVE TO\n");
    assert!(!is_incremental(file, &old, &parsed, &broken));
    assert_same(
        &reparse(file, &old, &parsed, &broken),
        &parse(file, &broken),
        &broken,
    );
}

/// Every line start of every program that parses cleanly, with each of a few
/// insertions: all agree with the whole parse, and most are incremental (so
/// the random chains above exercise the incremental path, not only the
/// fallback).
#[test]
fn an_insertion_at_every_line_of_every_clean_program_reparses_as_it_parses() {
    let file = FileId(0);
    let (mut edits, mut incremental) = (0, 0);
    for (path, text) in programs() {
        let parsed = parse(file, &text);
        if !parsed.diagnostics.is_empty() {
            continue;
        }
        let starts = std::iter::once(0).chain(text.match_indices('\n').map(|(i, _)| i + 1));
        for at in starts {
            for insert in ["#", "\n", " ", "x", "HALT\n", "END LOOP\n", "\"", ";"] {
                let new = format!("{}{insert}{}", &text[..at], &text[at..]);
                let got = reparse(file, &text, &parsed, &new);
                assert_same(
                    &got,
                    &parse(file, &new),
                    &format!("{}: {new}", path.display()),
                );
                edits += 1;
                incremental += usize::from(is_incremental(file, &text, &parsed, &new));
            }
        }
    }
    assert!(edits > 1000, "{edits} edits");
    assert!(
        incremental * 3 > edits,
        "{incremental} of {edits} edits incremental"
    );
}
