//! The cell loader on any bytes: TOML with recovery, the raw layer,
//! validation, the scene check (every body's shape built and tested against
//! the others, the base column and the floor), and the rendered diagnostics
//! (the first of each code). Nothing may panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use torpl::diag::{FileId, Files, render};

fuzz_target!(|bytes: &[u8]| {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    let mut files = Files::new();
    files.add("fuzz.cell.toml", text);
    let diags = match torpl::driver::input::parse_cell(FileId(0), text) {
        Ok(cell) => cell.warnings,
        Err(diags) => diags,
    };
    // The first of each code, as in the `parse` target: drawing the rest
    // took two thirds of the time and takes no new path.
    let mut diags = diags;
    let mut codes = std::collections::HashSet::new();
    diags.retain(|d| codes.insert(d.code));
    let _ = render::human(&files, &diags, false);
    let _ = render::json(&files, &diags);
});
