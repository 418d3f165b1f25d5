//! `torpl check FILE... [--cell C] [--format human|json]`.

use super::Format;
use crate::diag::{Diagnostic, Files, Severity, render};
use crate::driver::Outcome;
use crate::driver::check::{CheckOptions, check_files_with};
use std::io::IsTerminal;
use std::path::Path;

pub fn run(
    paths: &[std::path::PathBuf],
    cell_flag: Option<&Path>,
    format: Format,
    options: &CheckOptions,
) -> Outcome {
    let (files, diags, outcome) = check_files_with(paths, cell_flag, options);
    print_diagnostics(&files, &diags, format);
    outcome
}

/// Prints diagnostics: human reports and a summary on standard error, or the JSON object on standard output.
pub fn print_diagnostics(files: &Files, diags: &[Diagnostic], format: Format) {
    match format {
        Format::Json => super::out(&format!("{}\n", render::json(files, diags))),
        Format::Human => {
            let color = std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none();
            super::err(&render::human(files, diags, color));
            let errors = diags
                .iter()
                .filter(|d| d.severity == Severity::Error)
                .count();
            let warnings = diags.len() - errors;
            if errors + warnings > 0 {
                super::err(&format!(
                    "{errors} error{}, {warnings} warning{}\n",
                    plural(errors),
                    plural(warnings)
                ));
            }
        }
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}
