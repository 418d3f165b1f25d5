//! `torpl check` on any bytes against the mill-lathe cell: the front end,
//! then verification within a small state budget (the search over the
//! line's model, its traces and the merge with the dataflow's findings), and
//! both renderers. Nothing may panic, whatever the input.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;
use torpl::cell::Cell;
use torpl::diag::{FileId, Files, render};

fn mill_lathe() -> &'static Cell {
    static CELL: OnceLock<Cell> = OnceLock::new();
    CELL.get_or_init(|| {
        let text = include_str!("../../programs/mill-lathe/mill-lathe.cell.toml");
        torpl::cell::parse(FileId(1), text).expect("the example cell is valid")
    })
}

fuzz_target!(|bytes: &[u8]| {
    let Ok(text) = torpl::syntax::source_text(FileId(0), bytes) else {
        return;
    };
    let parse = torpl::syntax::parse(FileId(0), text);
    let budget = torpl::verify::Budget {
        states: 2_000,
        ..torpl::verify::Budget::default()
    };
    let mut diags = parse.diagnostics.clone();
    diags.extend(torpl::verify::check_file(
        FileId(0),
        text,
        &parse,
        Some(mill_lathe()),
        budget,
    ));
    diags.retain(|d| d.loc.file == FileId(0) && d.labels.iter().all(|l| l.loc.file == FileId(0)));
    let mut files = Files::new();
    files.add("fuzz.torpl", text);
    let _ = render::human(&files, &diags, false);
    let _ = render::json(&files, &diags);
});
