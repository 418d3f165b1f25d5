//! The pipeline behind `torpl check`, for a file on disk and an editor's
//! buffer alike: read and parse each program, load its cell once, check
//! names, effector and lints, and verify the program against the cell.

use super::Outcome;
use crate::diag::{Code, Diagnostic, Files};
use crate::driver::input::{Cells, Loaded, cell_path, load_program};
use crate::verify;
use std::path::Path;

/// How `torpl check` verifies, and what it accepts.
#[derive(Clone, Debug, Default)]
pub struct CheckOptions {
    /// `--max-states`, `--max-seconds`.
    pub budget: verify::Budget,
    /// `--allow-unproved`: a verification stopped at its budget (W0010,
    /// W0011) does not make the exit code 1.
    pub allow_unproved: bool,
}

/// What `torpl check` does, without printing: every file read, every diagnostic
/// and the exit code.
pub fn check_files(
    paths: &[std::path::PathBuf],
    cell_flag: Option<&Path>,
) -> (Files, Vec<Diagnostic>, Outcome) {
    check_files_with(paths, cell_flag, &CheckOptions::default())
}

/// [`check_files`] with its options.
pub fn check_files_with(
    paths: &[std::path::PathBuf],
    cell_flag: Option<&Path>,
    options: &CheckOptions,
) -> (Files, Vec<Diagnostic>, Outcome) {
    let mut files = Files::new();
    let mut cells = Cells::default();
    let mut diags: Vec<Diagnostic> = Vec::new();
    let mut outcome = Outcome::Ok;
    for path in paths {
        let loaded = match load_program(&mut files, path) {
            Ok(l) => l,
            Err(d) => {
                diags.push(*d);
                outcome = outcome.max(Outcome::BadInput);
                continue;
            }
        };
        let (file_diags, file_outcome) =
            check_program_with(&mut files, &mut cells, path, &loaded, cell_flag, options);
        outcome = outcome.max(file_outcome);
        diags.extend(file_diags);
    }
    (files, diags, outcome)
}

/// What `torpl check` reports for one program already read and parsed
/// (`loaded`, read from `path`): the problems of its cell the first time
/// `cells` loads it, then the program's own diagnostics in file order; and the
/// exit code for this program. The language server checks its documents with it.
pub fn check_program(
    files: &mut Files,
    cells: &mut Cells,
    path: &Path,
    loaded: &Loaded,
    cell_flag: Option<&Path>,
) -> (Vec<Diagnostic>, Outcome) {
    check_program_with(
        files,
        cells,
        path,
        loaded,
        cell_flag,
        &CheckOptions::default(),
    )
}

/// [`check_program`] with its options. An unproved program (W0010, W0011)
/// exits 1 unless `options.allow_unproved`.
pub fn check_program_with(
    files: &mut Files,
    cells: &mut Cells,
    path: &Path,
    loaded: &Loaded,
    cell_flag: Option<&Path>,
    options: &CheckOptions,
) -> (Vec<Diagnostic>, Outcome) {
    let mut diags = Vec::new();
    let mut outcome = Outcome::Ok;
    let mut file_diags = loaded.parse.diagnostics.clone();
    let cell_path = cell_path(path, &loaded.parse, cell_flag);
    if let Some(cell_path) = &cell_path {
        // An invalid cell is reported once (by `cells`) and makes the run exit 2;
        // the program is still checked for what needs no cell.
        if cells.get(files, cell_path, &mut diags).is_none() {
            outcome = Outcome::BadInput;
        }
        let unreachable = named_positions(cells, cell_path, &loaded.parse);
        if !unreachable.is_empty() {
            outcome = outcome.max(Outcome::ProgramErrors);
        }
        diags.extend(unreachable);
    }
    let cell = cell_path.as_ref().and_then(|p| cells.loaded(p));
    let text = &files.get(loaded.file).text;
    file_diags.extend(verify::check_file(
        loaded.file,
        text,
        &loaded.parse,
        cell,
        options.budget.clone(),
    ));
    file_diags.sort_by_key(|d| (d.loc.span.start, d.loc.span.end));
    let unproved = |d: &Diagnostic| matches!(d.code, Code::W0010 | Code::W0011);
    if file_diags.iter().any(|d| d.code.unreadable_input()) {
        outcome = Outcome::BadInput;
    } else if file_diags.iter().any(Diagnostic::is_error)
        || (!options.allow_unproved && file_diags.iter().any(unproved))
    {
        outcome = outcome.max(Outcome::ProgramErrors);
    }
    diags.extend(file_diags);
    (diags, outcome)
}

/// The extra `[[position]]`s of the loaded cell at `cell_path` that the
/// program names and the arm cannot stand at (E4001, E4003 at the position
/// in the cell file): the devices and parking were checked when the cell
/// was loaded ([`crate::plan::scene_check`]).
fn named_positions(
    cells: &Cells,
    cell_path: &Path,
    parse: &crate::syntax::Parse,
) -> Vec<Diagnostic> {
    let (Some(cell), Some(file)) = (cells.loaded(cell_path), cells.file(cell_path)) else {
        return Vec::new();
    };
    let bodies: Vec<_> = parse.program.bodies().collect();
    let named = crate::check::lints::named_places(&bodies);
    crate::plan::scene_check::named_positions_reachable(cell, file, &named)
}

/// The first stage of [`check_program`], for an editor that shows it at once
/// and the verification later: syntax, names, indices and lints, with the
/// program's cell loaded. When the program is to be verified (it has a cell,
/// parses, and names nothing unknown), `verify` is true and the
/// diagnostics are those that need no exploration; [`verify_program`] then
/// gives the whole set. Otherwise they are already the whole set, the same
/// as [`check_program`]'s.
pub struct StaticCheck {
    pub diagnostics: Vec<Diagnostic>,
    pub verify: bool,
}

/// See [`StaticCheck`].
pub fn check_program_static(
    files: &mut Files,
    cells: &mut Cells,
    path: &Path,
    loaded: &Loaded,
) -> StaticCheck {
    let mut diags = Vec::new();
    let cell_path = cell_path(path, &loaded.parse, None);
    if let Some(cell_path) = &cell_path {
        cells.get(files, cell_path, &mut diags);
        diags.extend(named_positions(cells, cell_path, &loaded.parse));
    }
    let cell = cell_path.as_ref().and_then(|p| cells.loaded(p));
    let parse = &loaded.parse;
    let mut file_diags = parse.diagnostics.clone();
    let names = cell.map(crate::check::LineNames::from);
    let named = crate::check::check(loaded.file, &parse.program, names.as_ref());
    let verify = cell.is_some() && !parse.has_errors() && !named.iter().any(Diagnostic::is_error);
    if verify {
        file_diags.extend(named);
        file_diags.extend(crate::check::lints::lint(loaded.file, &parse.program, cell));
    } else {
        // Nothing to explore: this is the whole check (no verification runs).
        let text = &files.get(loaded.file).text;
        file_diags.extend(verify::check_file(
            loaded.file,
            text,
            parse,
            cell,
            verify::Budget::default(),
        ));
    }
    file_diags.sort_by_key(|d| (d.loc.span.start, d.loc.span.end));
    diags.extend(file_diags);
    StaticCheck {
        diagnostics: diags,
        verify,
    }
}

/// The program's own diagnostics as [`check_program`] reports them, with
/// verification against `cell` within `budget` (whose cancellation flag,
/// when set, ends the search early: the result is then incomplete).
pub fn verify_program(
    file: crate::diag::FileId,
    text: &str,
    parse: &crate::syntax::Parse,
    cell: &crate::cell::Cell,
    budget: verify::Budget,
) -> Vec<Diagnostic> {
    let mut diags = parse.diagnostics.clone();
    diags.extend(verify::check_file(file, text, parse, Some(cell), budget));
    diags.sort_by_key(|d| (d.loc.span.start, d.loc.span.end));
    diags
}
