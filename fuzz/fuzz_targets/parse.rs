//! The front end on any bytes: decoding, lexing, parsing, names (without a
//! cell and against the mill-lathe cell), lints, the effector dataflow, and
//! both renderers (the first diagnostic of each code). Nothing may panic,
//! whatever the input. Verification, some hundred times slower per input,
//! has its own target (`verify`), so that this one reaches its millions of
//! inputs.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;
use torpl::cell::Cell;
use torpl::check::{self, LineNames};
use torpl::diag::{FileId, Files, render};

fn mill_lathe() -> &'static (Cell, LineNames) {
    static CELL: OnceLock<(Cell, LineNames)> = OnceLock::new();
    CELL.get_or_init(|| {
        let text = include_str!("../../programs/mill-lathe/mill-lathe.cell.toml");
        let cell = torpl::cell::parse(FileId(1), text).expect("the example cell is valid");
        let names = LineNames::from(&cell);
        (cell, names)
    })
}

fuzz_target!(|bytes: &[u8]| {
    let Ok(text) = torpl::syntax::source_text(FileId(0), bytes) else {
        return;
    };
    let parse = torpl::syntax::parse(FileId(0), text);
    let program = &parse.program;
    let mut files = Files::new();
    files.add("fuzz.torpl", text);
    let (cell, names) = mill_lathe();
    // Both checks' findings, rendered once: the renderers cost more than the
    // whole front end (two thirds of the time), and drawing the shared syntax
    // errors twice would halve the inputs tried for no new path.
    let mut diags = parse.diagnostics.clone();
    for (cell, names) in [(None, None), (Some(cell), Some(names))] {
        diags.extend(check::check(FileId(0), program, names));
        if !parse.has_errors() {
            diags.extend(check::lints::lint(FileId(0), program, cell));
        }
    }
    if !parse.has_errors() {
        diags.extend(check::effector::check_effector(FileId(0), program));
    }
    // Diagnostics in the cell (none for the example) would need its file.
    diags.retain(|d| d.loc.file == FileId(0) && d.labels.iter().all(|l| l.loc.file == FileId(0)));
    // The first of each code: each report is drawn on its own, so the
    // fortieth "expected a statement" adds no path the first did not take,
    // while it costs as much to draw.
    let mut codes = std::collections::HashSet::new();
    diags.retain(|d| codes.insert(d.code));
    let _ = render::human(&files, &diags, false);
    let _ = render::json(&files, &diags);
});
