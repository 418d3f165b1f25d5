//! What an editor (or a broken one) can send: requests about documents that
//! are not open, positions outside the text, a 5 MB document, 10,000 random
//! edits, CRLF text, a chain of 10,000 macros. The server answers or ignores,
//! and never exits.

use super::{Client, PROGRAM, read, repo, scratch_dir, uri};
use serde_json::{Value, json};
use torpl::lsp::Ended;

/// Every request that is about one document, with parameters at `position`.
fn document_requests(u: &str, line: u32, character: u32) -> Vec<(&'static str, Value)> {
    let doc = json!({ "uri": u });
    let pos = json!({ "line": line, "character": character });
    let range = json!({ "start": pos, "end": pos });
    vec![
        (
            "textDocument/hover",
            json!({ "textDocument": doc, "position": pos }),
        ),
        (
            "textDocument/definition",
            json!({ "textDocument": doc, "position": pos }),
        ),
        (
            "textDocument/completion",
            json!({ "textDocument": doc, "position": pos }),
        ),
        (
            "textDocument/signatureHelp",
            json!({ "textDocument": doc, "position": pos }),
        ),
        (
            "textDocument/prepareRename",
            json!({ "textDocument": doc, "position": pos }),
        ),
        (
            "textDocument/references",
            json!({ "textDocument": doc, "position": pos, "context": { "includeDeclaration": true } }),
        ),
        (
            "textDocument/formatting",
            json!({ "textDocument": doc, "options": { "tabSize": 2, "insertSpaces": true } }),
        ),
        (
            "textDocument/documentSymbol",
            json!({ "textDocument": doc }),
        ),
        ("textDocument/foldingRange", json!({ "textDocument": doc })),
        (
            "textDocument/semanticTokens/full",
            json!({ "textDocument": doc }),
        ),
        ("textDocument/codeLens", json!({ "textDocument": doc })),
        (
            "textDocument/inlayHint",
            json!({ "textDocument": doc, "range": range }),
        ),
        (
            "textDocument/codeAction",
            json!({ "textDocument": doc, "range": range, "context": { "diagnostics": [] } }),
        ),
    ]
}

#[test]
fn unopened_documents_and_positions_outside_the_text() {
    let mut client = Client::start();
    for (method, params) in document_requests("file:///nowhere/unopened.torpl", 0, 0) {
        let r = client.request(method, params);
        assert_eq!(r.ok(), Some(Value::Null), "{method}");
    }
    let u = uri(PROGRAM);
    client.open(&u, &read(PROGRAM));
    for (line, character) in [(4_000_000, 4_000_000), (0, 4_000_000), (u32::MAX, 0)] {
        for (method, params) in document_requests(&u, line, character) {
            let r = client.request(method, params);
            // Answered: a result, or (renaming nothing) RequestFailed.
            if let Err(e) = &r {
                assert_eq!((method, e.code), ("textDocument/prepareRename", -32803));
            }
        }
    }
    assert_eq!(client.shutdown(), Ended::Exit);
}

/// The paper's loop repeated in LOOP blocks until the text has `bytes` bytes.
fn large_program(bytes: usize) -> String {
    let block = "LOOP\n  FOR i = 0 TO N\n    IF M[i] EQ READY AND M[i+1] EQ FREE THEN  # serve i\n      MOVE EMPTY TO M[i]\n      PICKUP part AT M[i]\n      MOVE HOLDING part TO M[i+1]\n      PLACE part ON M[i+1]\n      START M[i+1]\n    END IF\n  END FOR\nEND LOOP\n";
    let mut s = String::from("PROGRAM large\nMOVE EMPTY FROM parking TO M[0]\n");
    while s.len() < bytes {
        s.push_str(block);
    }
    s
}

#[test]
fn a_five_megabyte_document() {
    let mut client = Client::start();
    let u = "untitled:large.torpl";
    let text = large_program(5 * 1024 * 1024);
    let diags = client.open(u, &text);
    // Every LOOP after the first is unreachable (W0003); nothing else.
    assert!(
        diags.iter().all(|d| d["code"] == "W0003"),
        "{:?}",
        diags.first()
    );
    // `      MOVE HOLDING part TO M[i+1]` of the last block.
    let last = text.lines().count() as u32 - 6;
    let hover = client.at("textDocument/hover", u, last, 7);
    assert!(
        hover["contents"]["value"]
            .as_str()
            .is_some_and(|v| v.starts_with("`MOVE"))
    );
    let tokens = client
        .request(
            "textDocument/semanticTokens/full",
            json!({ "textDocument": { "uri": u } }),
        )
        .expect("tokens");
    assert!(
        tokens["data"]
            .as_array()
            .is_some_and(|d| d.len() > 1_000_000)
    );
    let folds = client
        .request(
            "textDocument/foldingRange",
            json!({ "textDocument": { "uri": u } }),
        )
        .expect("folds");
    assert!(folds.as_array().is_some_and(|f| f.len() > 10_000));
    // A keystroke at its end.
    let diags = client.change(u, 2, &format!("{text}MOVE EMPTY TO parkng\n"));
    assert!(diags.iter().any(|d| d["code"] == "W0003"));
    assert_eq!(client.shutdown(), Ended::Exit);
}

/// A small deterministic generator (xorshift64*), so that the edits are the
/// same on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// The byte offset of an LSP position (UTF-16 columns; lines end at `\n`,
/// `\r\n` or `\r`) in `text`, clamped as the protocol asks: written here
/// independently of the server's line index.
fn offset_of(text: &str, line: usize, character: usize) -> usize {
    let mut starts = vec![0];
    let b = text.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'\r' && b.get(i + 1) == Some(&b'\n') {
            i += 1;
            starts.push(i + 1);
        } else if b[i] == b'\n' || b[i] == b'\r' {
            starts.push(i + 1);
        }
        i += 1;
    }
    let Some(&start) = starts.get(line) else {
        return text.len();
    };
    let mut units = 0;
    for (j, c) in text[start..].char_indices() {
        if c == '\n' || c == '\r' || units >= character {
            return start + j;
        }
        units += c.len_utf16();
    }
    text.len()
}

/// The LSP position of a byte offset (a char boundary) of `text`.
fn position_of(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset];
    let mut line = 0;
    let mut start = 0;
    let b = before.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'\r' && b.get(i + 1) == Some(&b'\n') {
            i += 1;
            line += 1;
            start = i + 1;
        } else if b[i] == b'\n' || b[i] == b'\r' {
            line += 1;
            start = i + 1;
        }
        i += 1;
    }
    (line, before[start..].encode_utf16().count())
}

#[test]
fn ten_thousand_random_edits_keep_the_text_the_editor_has() {
    let mut client = Client::start();
    let u = "untitled:edited.torpl";
    let mut text = read(PROGRAM);
    client.open(u, &text);
    let pieces = [
        "MOVE EMPTY TO A\n",
        "ä",
        "🤖",
        "\r\n",
        "\r",
        "# ",
        "x",
        "IF ",
        "END IF\n",
        "\"",
        "  ",
        "M[i+1]",
        "",
    ];
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    for version in 2..=10_001 {
        let bounds: Vec<usize> = text
            .char_indices()
            .map(|(i, _)| i)
            .chain([text.len()])
            .collect();
        let mut a = bounds[rng.below(bounds.len())];
        let mut b = bounds[rng.below(bounds.len())];
        if a > b {
            std::mem::swap(&mut a, &mut b);
        }
        // Mostly small edits, as typing is.
        if b - a > 40 {
            b = a;
        }
        let new = pieces[rng.below(pieces.len())];
        let (sl, sc) = position_of(&text, a);
        let (el, ec) = position_of(&text, b);
        // Where the server will take the range to be (a range inside a
        // `\r\n` is the line's end).
        let (a2, b2) = (offset_of(&text, sl, sc), offset_of(&text, el, ec));
        text.replace_range(a2..b2.max(a2), new);
        client.notify(
            "textDocument/didChange",
            json!({ "textDocument": { "uri": u, "version": version },
                    "contentChanges": [ { "range": { "start": { "line": sl, "character": sc }, "end": { "line": el, "character": ec } }, "text": new } ] }),
        );
    }
    let edited = client.diagnostics(u);
    // The server's text is the test's: a fresh document of the same text has
    // the same diagnostics and tokens.
    let fresh = "untitled:fresh.torpl";
    let expected = client.open(fresh, &text);
    let named = |d: Vec<Value>, u: &str| Value::Array(d).to_string().replace(u, "<doc>");
    assert_eq!(named(edited, u), named(expected, fresh));
    let tokens = |client: &mut Client, u: &str| {
        client
            .request(
                "textDocument/semanticTokens/full",
                json!({ "textDocument": { "uri": u } }),
            )
            .expect("tokens")["data"]
            .clone()
    };
    assert_eq!(tokens(&mut client, u), tokens(&mut client, fresh));
    let stats = client.request("torpl/stats", Value::Null).expect("stats");
    let checks = stats["documents"][u]["checks"].as_u64().expect("checks");
    assert!(checks < 10_001, "bursts are checked once: {checks} checks");
    assert_eq!(client.shutdown(), Ended::Exit);
}

#[test]
fn formatting_keeps_crlf_line_ends() {
    let mut client = Client::start();
    let u = uri("programs/mill-lathe/crlf.torpl");
    let formatted = read(PROGRAM);
    let messy = formatted.replace("  FOR i", "FOR i").replace('\n', "\r\n");
    client.open(&u, &messy);
    let edits = client
        .request(
            "textDocument/formatting",
            json!({ "textDocument": { "uri": u }, "options": { "tabSize": 2, "insertSpaces": true } }),
        )
        .expect("formatting");
    let new = edits[0]["newText"].as_str().expect("a text");
    assert_eq!(new, formatted.replace('\n', "\r\n"));
    // Formatted CRLF text needs no edit.
    let done = uri("programs/mill-lathe/crlf_done.torpl");
    client.open(&done, new);
    let edits = client
        .request(
            "textDocument/formatting",
            json!({ "textDocument": { "uri": done }, "options": { "tabSize": 2, "insertSpaces": true } }),
        )
        .expect("formatting");
    assert_eq!(edits, json!([]));
    assert_eq!(client.shutdown(), Ended::Exit);
}

/// A valid chain of 10,000 macros, each calling the next: checks and
/// verification expand it 10,000 calls deep, which overflowed the checker
/// thread's default 2 MiB stack and ended the server.
#[test]
fn a_chain_of_ten_thousand_macros_with_its_cell() {
    let cell = repo().join("programs/mill-lathe/mill-lathe.cell.toml");
    let mut text = format!("PROGRAM chain\nCELL \"{}\"\n", cell.display());
    for k in 0..10_000 {
        text.push_str(&format!("MACRO m{k}()\n  m{}()\nEND MACRO\n", k + 1));
    }
    text.push_str("MACRO m10000()\n  HALT\nEND MACRO\nm0()\n");
    let dir = scratch_dir("macro-chain");
    let u = format!("file://{}", dir.path().join("chain.torpl").display());
    let mut client = Client::start();
    let diags = client.open(&u, &text);
    // Verified: the program ends before it delivers.
    let codes: Vec<&str> = diags.iter().filter_map(|d| d["code"].as_str()).collect();
    assert_eq!(codes, ["E3008"], "{diags:?}");
    let hover = client.at("textDocument/hover", &u, 3, 3);
    assert!(hover["contents"]["value"].is_string(), "{hover}");
    assert_eq!(client.shutdown(), Ended::Exit);
}
