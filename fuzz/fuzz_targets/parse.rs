//! The front end on any bytes: decoding, lexing, parsing, names (without a
//! cell and against the mill-lathe cell), lints, the effector dataflow,
//! verification within a small budget, and both renderers. Nothing may
//! panic, whatever the input.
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
    let mut files = Files::new();
    files.add("fuzz.torpl", text);
    for cell in [None, Some(mill_lathe())] {
        let mut diags = parse.diagnostics.clone();
        diags.extend(torpl::verify::check_file(
            FileId(0),
            text,
            &parse,
            cell,
            budget.clone(),
        ));
        // Diagnostics in the cell (none for the example) would need its file.
        diags.retain(|d| {
            d.loc.file == FileId(0) && d.labels.iter().all(|l| l.loc.file == FileId(0))
        });
        let _ = render::human(&files, &diags, false);
        let _ = render::json(&files, &diags);
    }
});
