//! The cell loader on any bytes: TOML with recovery, the raw layer,
//! validation, and the rendered diagnostics. Nothing may panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use torpl::diag::{FileId, Files, render};

fuzz_target!(|bytes: &[u8]| {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    let mut files = Files::new();
    files.add("fuzz.cell.toml", text);
    let diags = match torpl::cell::parse(FileId(0), text) {
        Ok(cell) => cell.warnings,
        Err(diags) => diags,
    };
    let _ = render::human(&files, &diags, false);
    let _ = render::json(&files, &diags);
});
