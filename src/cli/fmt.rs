//! `torpl fmt FILE... [--check]`: rewrite programs in the canonical layout.

use super::check::print_diagnostics;
use super::{Format, Outcome};
use crate::diag::Files;
use crate::driver::input::load_program;
use crate::syntax::fmt;
use std::path::PathBuf;

pub fn run(paths: &[PathBuf], check: bool) -> Outcome {
    let mut files = Files::new();
    let mut outcome = Outcome::Ok;
    for path in paths {
        let loaded = match load_program(&mut files, path) {
            Ok(l) => l,
            Err(d) => {
                print_diagnostics(&files, &[*d], Format::Human);
                outcome = outcome.max(Outcome::BadInput);
                continue;
            }
        };
        let text = &files.get(loaded.file).text;
        let Some(formatted) = fmt::format(&loaded.parse, text) else {
            print_diagnostics(&files, &loaded.parse.diagnostics, Format::Human);
            super::err(&format!(
                "{}: not formatted: it has syntax errors\n",
                path.display()
            ));
            outcome = outcome.max(Outcome::ProgramErrors);
            continue;
        };
        if formatted == *text {
            continue;
        }
        if check {
            super::err(&format!("{}: not formatted\n", path.display()));
            outcome = outcome.max(Outcome::ProgramErrors);
        } else if let Err(e) = std::fs::write(path, &formatted) {
            super::err(&format!("{}: cannot write: {e}\n", path.display()));
            outcome = outcome.max(Outcome::BadInput);
        }
    }
    outcome
}
