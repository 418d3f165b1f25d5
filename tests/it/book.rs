//! The book (`book/`) as test data, so that it cannot drift from the code:
//!
//! - `book/src/diagnostics.md` is generated from [`Code::ALL`]; with
//!   `TORPL_BLESS=1` the test writes it instead of comparing;
//! - every ```` ```torpl ```` block parses, checks and verifies against the
//!   mill-lathe cell with no error, unless its info string lists the codes it must fail with
//!   (```` ```torpl,fails=E1001 ````, one `fails=` per code; the block's error
//!   codes must be exactly those); a clean block is in the canonical layout of
//!   `torpl fmt` unless marked `unformatted`, and a block marked `formats=NAME`
//!   is the canonical layout of the block marked `file=NAME`;
//! - every ```` ```sh,exit=N ```` block is one `torpl` command: it runs in a
//!   scratch directory holding the mill-lathe cell and the chapter's `file=NAME`
//!   blocks, must exit with `N`, and must print (standard output, then standard
//!   error, with `NO_COLOR=1`) exactly the next block if that one is marked
//!   `output`, else nothing; with `TORPL_BLESS=1` the output blocks are rewritten;
//! - every chapter of `SUMMARY.md` exists and every page is in it, every link
//!   between pages reaches a page and a heading, and no fence opens a block
//!   without a language (mdBook would take it for Rust).
//!
//! Plan times (`"plan_ms":` and `planned in ... ms`) are shown as `N`.
//!
//! `{{#include path}}` lines inside blocks are expanded as mdBook does (whole files only).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use torpl::check::LineNames;
use torpl::diag::{Code, FileId, Files, Severity};

const SRC: &str = "book/src";
const CELL: &str = "programs/mill-lathe/mill-lathe.cell.toml";

fn bless() -> bool {
    std::env::var_os("TORPL_BLESS").is_some_and(|v| v == "1")
}

/// One fenced block of a chapter.
#[derive(Debug)]
struct Block {
    /// The info string after the opening fence, e.g. `torpl,fails=E1001`.
    info: String,
    /// Line numbers (0-based) of the opening and closing fences.
    open: usize,
    close: usize,
    /// The text between the fences, includes expanded, each line ending in `\n`.
    text: String,
}

impl Block {
    fn lang(&self) -> &str {
        self.info.split(',').next().unwrap_or("").trim()
    }

    fn attrs(&self) -> impl Iterator<Item = &str> {
        self.info.split(',').skip(1).map(str::trim)
    }

    fn has(&self, flag: &str) -> bool {
        self.attrs().any(|a| a == flag)
    }

    /// The values of `key=value` attributes.
    fn values<'a>(&'a self, key: &'a str) -> impl Iterator<Item = &'a str> + 'a {
        self.attrs()
            .filter_map(move |a| a.strip_prefix(key)?.strip_prefix('='))
    }

    fn value<'a>(&'a self, key: &'a str) -> Option<&'a str> {
        self.values(key).next()
    }
}

/// A chapter: its path under `book/src`, its lines and its fenced blocks.
struct Chapter {
    path: PathBuf,
    lines: Vec<String>,
    blocks: Vec<Block>,
}

impl Chapter {
    fn read(path: &Path) -> Chapter {
        let text = std::fs::read_to_string(path).expect("a readable chapter");
        let lines: Vec<String> = text.lines().map(str::to_string).collect();
        let blocks = fenced_blocks(path, &lines);
        Chapter {
            path: path.to_path_buf(),
            lines,
            blocks,
        }
    }

    fn name(&self) -> String {
        self.path.display().to_string()
    }

    /// The lines outside fenced blocks, with their 0-based numbers.
    fn prose(&self) -> impl Iterator<Item = (usize, &str)> {
        self.lines
            .iter()
            .enumerate()
            .filter(|(i, _)| !self.blocks.iter().any(|b| b.open <= *i && *i <= b.close))
            .map(|(i, l)| (i, l.as_str()))
    }

    /// The ids mdBook gives the headings: an explicit `{#id}`, else the text
    /// lower-cased, spaces to `-`, other punctuation dropped.
    fn heading_ids(&self) -> BTreeSet<String> {
        let mut ids = BTreeSet::new();
        for (_, line) in self.prose() {
            let Some(text) = line.strip_prefix('#').map(|t| t.trim_start_matches('#')) else {
                continue;
            };
            let text = text.trim();
            let id = match text.rfind("{#") {
                Some(at) if text.ends_with('}') => text[at + 2..text.len() - 1].to_string(),
                _ => text
                    .chars()
                    .filter_map(|c| match c {
                        c if c.is_alphanumeric() || c == '_' || c == '-' => {
                            Some(c.to_ascii_lowercase())
                        }
                        c if c.is_whitespace() => Some('-'),
                        _ => None,
                    })
                    .collect(),
            };
            ids.insert(id);
        }
        ids
    }

    /// `file:line` of a block, for messages.
    fn at(&self, block: &Block) -> String {
        format!("{}:{}", self.name(), block.open + 1)
    }
}

/// The fence of a line: its character and length, and the rest of the line.
fn fence(line: &str) -> Option<(char, usize, &str)> {
    let trimmed = line.trim_start();
    let c = trimmed.chars().next().filter(|c| *c == '`' || *c == '~')?;
    let n = trimmed.chars().take_while(|x| *x == c).count();
    (n >= 3).then(|| (c, n, trimmed[n..].trim()))
}

fn fenced_blocks(path: &Path, lines: &[String]) -> Vec<Block> {
    let dir = path.parent().expect("a chapter is in a directory");
    let mut blocks = Vec::new();
    let mut open: Option<(char, usize, usize, String)> = None;
    let mut text = String::new();
    for (i, line) in lines.iter().enumerate() {
        match (&open, fence(line)) {
            (None, Some((c, n, info))) => {
                open = Some((c, n, i, info.to_string()));
                text.clear();
            }
            (Some((c, n, start, info)), Some((c2, n2, rest)))
                if *c == c2 && n2 >= *n && rest.is_empty() =>
            {
                blocks.push(Block {
                    info: info.clone(),
                    open: *start,
                    close: i,
                    text: std::mem::take(&mut text),
                });
                open = None;
            }
            (Some(_), _) => {
                let trimmed = line.trim();
                match trimmed
                    .strip_prefix("{{#include ")
                    .and_then(|r| r.strip_suffix("}}"))
                {
                    Some(target) => {
                        let target = dir.join(target.trim());
                        let included = std::fs::read_to_string(&target).unwrap_or_else(|e| {
                            panic!(
                                "{}:{}: cannot include {}: {e}",
                                path.display(),
                                i + 1,
                                target.display()
                            )
                        });
                        text.push_str(&included);
                        if !included.ends_with('\n') {
                            text.push('\n');
                        }
                    }
                    None => {
                        text.push_str(line);
                        text.push('\n');
                    }
                }
            }
            (None, None) => {}
        }
    }
    assert!(
        open.is_none(),
        "{}: a fenced block is not closed",
        path.display()
    );
    blocks
}

/// Every page of the book, sorted.
fn chapters() -> Vec<Chapter> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(SRC)
        .expect("the book's sources are part of the repository")
        .map(|e| e.expect("a readable directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    paths.sort();
    paths.iter().map(|p| Chapter::read(p)).collect()
}

fn mill_lathe() -> torpl::cell::Cell {
    let mut files = Files::new();
    let (cell, _) = torpl::cell::load(&mut files, CELL).expect("the mill-lathe cell is valid");
    cell
}

// ---- the diagnostics index ---------------------------------------------------

/// The family heading of a code, by its prefix.
fn family(code: Code) -> &'static str {
    let s = code.as_str();
    const FAMILIES: &[(&str, &str)] = &[
        ("E00", "E00xx: files and lexing"),
        ("E01", "E01xx: syntax"),
        ("E02", "E02xx: limits"),
        ("E08", "E08xx: the cell file"),
        ("E1", "E1xxx: names and types"),
        ("E2", "E2xxx: effector and location"),
        ("E3", "E3xxx: device-state safety"),
        ("E4", "E4xxx: geometry"),
        ("E5", "E5xxx: dynamics"),
        ("W", "Wxxxx: warnings"),
    ];
    FAMILIES
        .iter()
        .find(|(prefix, _)| s.starts_with(prefix))
        .map_or("Other codes", |(_, title)| title)
}

fn render_diagnostics() -> String {
    let mut out = String::from(
        "# Diagnostics\n\
         \n\
         <!-- Generated from torpl::diag::Code::ALL by tests/it/book.rs: do not edit.\n\
         \x20    Regenerate with `TORPL_BLESS=1 cargo test --test it book::`. -->\n\
         \n\
         Every problem torpl reports carries a stable code: `E` for an error, `W`\n\
         for a warning. A code keeps its meaning for good; a code that is retired\n\
         is not reused. This page lists every code torpl can emit today: its\n\
         severity, its summary (the text under the primary span, unless the\n\
         diagnostic gives a more precise one) and what it means. The families\n\
         `E2xxx` to `E5xxx` and `Wxxxx` belong to checks that are not built yet.\n",
    );
    let mut current = "";
    for &code in Code::ALL {
        if family(code) != current {
            current = family(code);
            out.push_str(&format!("\n## {current}\n"));
        }
        let severity = match code.severity() {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        out.push_str(&format!("\n### {} {}\n\n", code.as_str(), code.name()));
        out.push_str(&format!("**{severity}**: {}\n\n", code.summary()));
        for line in code.explanation().lines() {
            let line = line.strip_prefix(' ').unwrap_or(line);
            out.push_str(line.trim_end());
            out.push('\n');
        }
    }
    out
}

#[test]
fn the_diagnostics_page_is_generated_from_the_codes() {
    let path = Path::new(SRC).join("diagnostics.md");
    let want = render_diagnostics();
    if bless() {
        std::fs::write(&path, &want).expect("a writable book/src");
        return;
    }
    let have = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        have == want,
        "{} is stale: run `TORPL_BLESS=1 cargo test --test it book::` and commit it",
        path.display()
    );
}

// ---- TORPL blocks ------------------------------------------------------------

/// The error codes of a program, as `torpl check` with the cell finds them
/// (verification included for whole programs), and its canonical layout if it has no syntax error.
fn check_block(text: &str, cell: &torpl::cell::Cell) -> (BTreeSet<String>, Option<String>) {
    let parse = torpl::syntax::parse(FileId(0), text);
    let mut diags = parse.diagnostics.clone();
    diags.extend(torpl::check::check(
        FileId(0),
        &parse.program,
        Some(&LineNames::from(cell)),
    ));
    // Whole programs (those with a PROGRAM line) are verified too; snippets
    // that show one statement deliver nothing, and need not.
    if parse.program.name.is_some() && !diags.iter().any(|d| d.is_error()) {
        let budget = torpl::verify::Budget::default();
        let v = torpl::verify::verify(FileId(0), text, &parse.program, cell, budget);
        diags.extend(v.diagnostics);
    }
    let errors = diags
        .iter()
        .filter(|d| d.is_error())
        .map(|d| d.code.as_str().to_string())
        .collect();
    (errors, torpl::syntax::fmt::format(&parse, text))
}

#[test]
fn every_torpl_block_checks_as_its_info_string_says() {
    let cell = mill_lathe();
    let mut count = 0;
    for chapter in chapters() {
        for block in chapter.blocks.iter().filter(|b| b.lang() == "torpl") {
            count += 1;
            let at = chapter.at(block);
            let (errors, formatted) = check_block(&block.text, &cell);
            let want: BTreeSet<String> = block.values("fails").map(str::to_string).collect();
            for code in &want {
                assert!(
                    Code::ALL.iter().any(|c| c.as_str() == code),
                    "{at}: `fails={code}` is no diagnostic code"
                );
            }
            assert_eq!(
                errors, want,
                "{at}: the block's error codes (left) are not the ones its info string lists"
            );
            if want.is_empty() && !block.has("unformatted") {
                let formatted = formatted.expect("a block without errors has no syntax error");
                assert!(
                    formatted == block.text,
                    "{at}: the block is not in the layout of `torpl fmt` (mark it `unformatted` if that is the point):\n{formatted}"
                );
            }
            if let Some(source) = block.value("formats") {
                let original = chapter
                    .blocks
                    .iter()
                    .find(|b| b.value("file") == Some(source))
                    .unwrap_or_else(|| panic!("{at}: no block of this chapter is `file={source}`"));
                let (_, formatted) = check_block(&original.text, &cell);
                assert_eq!(
                    formatted.as_deref(),
                    Some(block.text.as_str()),
                    "{at}: not the layout `torpl fmt` gives `{source}`"
                );
            }
        }
    }
    assert!(
        count >= 20,
        "the book shows TORPL: found only {count} blocks"
    );
}

// ---- commands and their output -------------------------------------------------

fn run_torpl(dir: &Path, command: &str) -> (i32, String) {
    let args: Vec<&str> = command.split_whitespace().collect();
    assert_eq!(
        args.first(),
        Some(&"torpl"),
        "a command block runs torpl: {command}"
    );
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_torpl"))
        .args(&args[1..])
        .current_dir(dir)
        .env("NO_COLOR", "1")
        // A plan cache of the chapter's own, never the user's.
        .env("TORPL_CACHE_DIR", dir.join(".torpl-cache"))
        .output()
        .expect("the torpl binary runs");
    let mut text = String::from_utf8_lossy(&output.stdout).into_owned();
    text.push_str(&String::from_utf8_lossy(&output.stderr));
    (output.status.code().unwrap_or(-1), mask_timings(&text))
}

/// Wall times differ from run to run: the number after `"plan_ms":` and
/// before ` ms` in `planned in ... ms` is shown as `N`.
fn mask_timings(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    loop {
        let next = ["\"plan_ms\":", "planned in "]
            .iter()
            .filter_map(|m| rest.find(m).map(|i| (i, m.len())))
            .min();
        let Some((i, len)) = next else {
            out.push_str(rest);
            return out;
        };
        out.push_str(&rest[..i + len]);
        rest = &rest[i + len..];
        let digits = rest
            .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
            .unwrap_or(rest.len());
        if digits > 0 {
            out.push('N');
        }
        rest = &rest[digits..];
    }
}

#[test]
fn every_command_in_the_book_prints_what_the_book_shows() {
    let cell_text =
        std::fs::read_to_string(CELL).expect("the mill-lathe cell is part of the repository");
    let mut count = 0;
    for chapter in chapters() {
        let runs: Vec<usize> = (0..chapter.blocks.len())
            .filter(|&i| chapter.blocks[i].value("exit").is_some())
            .collect();
        if runs.is_empty() {
            continue;
        }
        let stem = chapter
            .path
            .file_stem()
            .and_then(|s| s.to_str())
            .expect("an ASCII file name");
        let dir = std::env::temp_dir().join(format!("torpl-book-{}-{stem}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("a writable temporary directory");
        std::fs::write(dir.join("mill-lathe.cell.toml"), &cell_text)
            .expect("a writable temporary directory");
        for block in &chapter.blocks {
            if let Some(name) = block.value("file") {
                // A name may hold a directory (`experiments/x.explore.toml`).
                if let Some(parent) = dir.join(name).parent() {
                    std::fs::create_dir_all(parent).expect("a writable temporary directory");
                }
                std::fs::write(dir.join(name), &block.text)
                    .expect("a writable temporary directory");
            }
        }
        // Output blocks to rewrite when blessing: (opening line, closing line, new text).
        let mut rewrites: Vec<(usize, usize, String)> = Vec::new();
        for i in runs {
            count += 1;
            let block = &chapter.blocks[i];
            let at = chapter.at(block);
            assert_eq!(block.lang(), "sh", "{at}: `exit=` marks an `sh` block");
            let command = block.text.trim();
            assert!(
                !command.contains('\n'),
                "{at}: a command block holds one command"
            );
            let want_exit: i32 = block
                .value("exit")
                .and_then(|v| v.parse().ok())
                .expect("`exit=` takes a number");
            let (exit, text) = run_torpl(&dir, command);
            assert_eq!(
                exit, want_exit,
                "{at}: `{command}` exits with {exit}; it printed:\n{text}"
            );
            match chapter.blocks.get(i + 1).filter(|b| b.has("output")) {
                Some(out) if bless() => rewrites.push((out.open, out.close, text)),
                Some(out) => assert!(
                    out.text == text,
                    "{at}: `{command}` prints (bless with TORPL_BLESS=1):\n{text}\nbut the book shows:\n{}",
                    out.text
                ),
                None => assert!(
                    text.is_empty(),
                    "{at}: `{command}` prints output the book does not show:\n{text}"
                ),
            }
        }
        std::fs::remove_dir_all(&dir).ok();
        if !rewrites.is_empty() {
            let mut lines = chapter.lines.clone();
            for (open, close, text) in rewrites.into_iter().rev() {
                lines.splice(open + 1..close, text.lines().map(str::to_string));
            }
            std::fs::write(&chapter.path, lines.join("\n") + "\n").expect("a writable book/src");
        }
    }
    assert!(count >= 5, "the book shows commands: found only {count}");
}

// ---- the book's structure -------------------------------------------------------

/// The targets of the Markdown links `[text](target)` in a line.
fn links_in(line: &str) -> Vec<&str> {
    let mut links = Vec::new();
    let mut rest = line;
    while let Some(start) = rest.find("](") {
        let after = &rest[start + 2..];
        let Some(end) = after.find(')') else { break };
        links.push(&after[..end]);
        rest = &after[end..];
    }
    links
}

/// The chapter files `SUMMARY.md` links to.
fn summary_links() -> Vec<String> {
    let summary =
        std::fs::read_to_string(Path::new(SRC).join("SUMMARY.md")).expect("book/src/SUMMARY.md");
    summary
        .lines()
        .flat_map(links_in)
        .map(str::to_string)
        .collect()
}

#[test]
fn every_chapter_of_the_summary_exists_and_every_page_is_listed() {
    let links = summary_links();
    assert!(links.len() >= 7, "SUMMARY.md lists the chapters");
    for link in &links {
        assert!(
            Path::new(SRC).join(link).is_file(),
            "SUMMARY.md links to {link}, which does not exist"
        );
    }
    for chapter in chapters() {
        let name = chapter
            .path
            .file_name()
            .and_then(|s| s.to_str())
            .expect("an ASCII file name")
            .to_string();
        assert!(
            name == "SUMMARY.md" || links.contains(&name),
            "{name} is not listed in SUMMARY.md"
        );
    }
}

#[test]
fn every_link_between_pages_reaches_a_page_and_a_heading() {
    let chapters = chapters();
    let page = |name: &str| {
        chapters
            .iter()
            .find(|c| c.path.file_name().and_then(|n| n.to_str()) == Some(name))
    };
    for chapter in &chapters {
        for (i, line) in chapter.prose() {
            for link in links_in(line) {
                if link.contains("://") || link.starts_with("mailto:") {
                    continue;
                }
                let at = format!("{}:{}", chapter.name(), i + 1);
                let (file, anchor) = link.split_once('#').unwrap_or((link, ""));
                let target = if file.is_empty() {
                    chapter
                } else {
                    page(file).unwrap_or_else(|| {
                        panic!("{at}: the link `{link}` names no page of the book")
                    })
                };
                assert!(
                    anchor.is_empty() || target.heading_ids().contains(anchor),
                    "{at}: the link `{link}` names no heading of {}",
                    target.name()
                );
            }
        }
    }
}

#[test]
fn no_fence_opens_a_block_without_a_language() {
    // `js` and `lua` are editor configurations (the chapter on editors), not checked.
    let known = ["torpl", "text", "toml", "json", "sh", "js", "lua"];
    for chapter in chapters() {
        for block in &chapter.blocks {
            let at = chapter.at(block);
            assert!(
                !block.lang().is_empty(),
                "{at}: a fence without a language (mdBook would take it for Rust)"
            );
            assert!(
                known.contains(&block.lang()),
                "{at}: language `{}` is none of {known:?}",
                block.lang()
            );
        }
    }
}

/// The decimal numbers of a text, as written (`633.297`, `0.0279`), with
/// their byte offsets. Digits inside a longer word (`E3005`, `v0.5`) are no
/// number.
fn decimals(text: &str) -> Vec<(usize, &str)> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let starts = bytes[i].is_ascii_digit()
            && (i == 0
                || !(bytes[i - 1].is_ascii_alphanumeric() || b"._-".contains(&bytes[i - 1])));
        if !starts {
            i += 1;
            continue;
        }
        let mut j = i;
        while j < bytes.len() && (bytes[j].is_ascii_digit() || bytes[j] == b'.') {
            j += 1;
        }
        let word = text[i..j].trim_end_matches('.');
        let followed = bytes
            .get(i + word.len())
            .is_some_and(|b| b.is_ascii_alphanumeric());
        if word.matches('.').count() == 1 && !followed {
            out.push((i, word));
        }
        i = j.max(i + 1);
    }
    out
}

/// Whether `written` (a prose figure) is `value` rounded to its decimals.
fn rounds_to(value: f64, written: &str) -> bool {
    let places = written.len() - written.find('.').map_or(written.len(), |d| d + 1);
    format!("{value:.places$}") == written
}

/// Words after which a decimal number is a label, not a figure.
const LABELS: [&str; 7] = [
    "section", "sections", "Section", "eq.", "mdBook", "Neovim", "version",
];

/// The prose's figures against the chapter's blocks (issue 17: "every
/// figure the book states about torpl's output must come from output that a
/// test produces"). A decimal number in a paragraph must be, to its written
/// decimals, a number of one of the chapter's blocks (whose outputs the
/// tests above produce) or of a file it includes from `generated/` (which a
/// test writes), unless the paragraph names where it comes from in a
/// `<!-- source: ... -->` comment: a benchmark (with the machine and its
/// load), a cell file's input, the paper, another tool. Section and version
/// numbers, inline code and headings are not figures.
#[test]
fn every_figure_in_the_prose_comes_from_a_block_or_names_its_source() {
    let mut stale = Vec::new();
    for chapter in chapters() {
        if chapter.path.ends_with("diagnostics.md") {
            continue; // generated from the codes, checked above
        }
        let mut known: Vec<f64> = Vec::new();
        let mut add = |text: &str| {
            known.extend(
                decimals(text)
                    .iter()
                    .filter_map(|(_, n)| n.parse::<f64>().ok()),
            );
            // Integers too, as a prose figure may round to `N.0`.
            known.extend(
                text.split(|c: char| !c.is_ascii_digit())
                    .filter_map(|n| n.parse::<f64>().ok()),
            );
        };
        for block in &chapter.blocks {
            add(&block.text);
        }
        let dir = chapter.path.parent().expect("a chapter is in a directory");
        for (_, line) in chapter.prose() {
            if let Some(target) = line
                .trim()
                .strip_prefix("{{#include ")
                .and_then(|r| r.strip_suffix("}}"))
            {
                let target = target.trim();
                assert!(
                    target.starts_with("generated/"),
                    "{}: prose includes only generated files, not {target}",
                    chapter.name()
                );
                add(&std::fs::read_to_string(dir.join(target)).expect("an included file"));
            }
        }
        // Paragraphs: runs of prose lines between blank lines and blocks.
        let mut paragraph: Vec<(usize, &str)> = Vec::new();
        let mut flush = |paragraph: &mut Vec<(usize, &str)>| {
            let sourced = paragraph.iter().any(|(_, l)| l.contains("<!-- source:"));
            for (i, line) in paragraph.drain(..) {
                if sourced || line.starts_with('#') {
                    continue;
                }
                // Inline code is not prose.
                let prose: String = line
                    .split('`')
                    .enumerate()
                    .map(|(k, part)| if k % 2 == 0 { part } else { "" })
                    .collect::<Vec<_>>()
                    .join(" ");
                // A label's number (section 4.2, Neovim 0.7), and the end
                // of a range after one (Neovim 0.7 to 0.10).
                let mut after_label = false;
                for (at, n) in decimals(&prose) {
                    let before = prose[..at].trim_end();
                    let label = LABELS.iter().any(|w| before.ends_with(w))
                        || (after_label && ["to", "and", "-"].iter().any(|w| before.ends_with(w)));
                    after_label = label;
                    if label {
                        continue;
                    }
                    let value: f64 = n.parse().expect("a decimal");
                    if !known.iter().any(|k| rounds_to(*k, n) || *k == value) {
                        stale.push(format!(
                            "{}:{}: {n} in \"{}\"",
                            chapter.name(),
                            i + 1,
                            line.trim()
                        ));
                    }
                }
            }
        };
        let mut last = usize::MAX;
        for (i, line) in chapter.prose() {
            if line.trim().is_empty() || last != i.wrapping_sub(1) {
                flush(&mut paragraph);
            }
            if !line.trim().is_empty() {
                paragraph.push((i, line));
            }
            last = i;
        }
        flush(&mut paragraph);
    }
    assert!(
        stale.is_empty(),
        "figures in the prose that no block of their chapter shows and no `<!-- source: -->` explains:\n{}",
        stale.join("\n")
    );
}
