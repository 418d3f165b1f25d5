//! `torpl synth CELL [--policy scan|nearest|optimal] [-o F.torpl]`: a
//! complete, commented, formatted program for the cell's line (TORPL.md
//! sections 3 and 6), on standard output or into `F.torpl`.

use super::check::print_diagnostics;
use super::{Format, Outcome, unwritable};
use crate::cell::Cell;
use crate::diag::{Diagnostic, FileId, Files};
use crate::driver::input::Cells;
use crate::plan::cache::PlanCache;
use crate::plan::planned::PlannedMoves;
use crate::synth::{self, Policy, Synthesis};
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

/// What `torpl synth` was asked.
#[derive(Clone, Debug)]
pub struct SynthArgs {
    pub cell: PathBuf,
    pub policy: Policy,
    pub output: Option<PathBuf>,
    /// The plan cache's directory; none: every move is planned afresh.
    pub cache: Option<PathBuf>,
}

pub fn run(args: &SynthArgs) -> Outcome {
    let mut files = Files::new();
    // An output that cannot be written is found before the work, not after:
    // open it for appending (which changes nothing in a file that exists),
    // and remove what this made if the synthesis fails.
    let created = match &args.output {
        Some(path) => {
            let existed = path.exists();
            if let Err(e) = std::fs::OpenOptions::new()
                .append(true)
                .create(true)
                .open(path)
            {
                let d = unwritable(&mut files, path, &e);
                print_diagnostics(&files, &[d], Format::Human);
                return Outcome::BadInput;
            }
            (!existed).then_some(path)
        }
        None => None,
    };
    let spinner = super::progress::spinner("synthesising: planning the moves, searching schedules");
    let cache = crate::driver::cache::open(args.cache.as_deref());
    let result = execute(args, &mut files, cache.clone());
    spinner.finish_and_clear();
    let mut warnings = crate::driver::cache::warnings(&mut files, cache.as_deref());
    if result.is_ok() && !warnings.is_empty() {
        print_diagnostics(&files, &warnings, Format::Human);
    }
    match result {
        Ok(s) => match &args.output {
            None => {
                super::out(&s.text);
                Outcome::Ok
            }
            Some(path) => match std::fs::write(path, &s.text) {
                Ok(()) => Outcome::Ok,
                Err(e) => {
                    let d = unwritable(&mut files, path, &e);
                    print_diagnostics(&files, &[d], Format::Human);
                    Outcome::BadInput
                }
            },
        },
        Err(diags) => {
            if let Some(path) = created {
                let _ = std::fs::remove_file(path);
            }
            warnings.splice(0..0, diags);
            print_diagnostics(&files, &warnings, Format::Human);
            Outcome::BadInput
        }
    }
}

/// Reads the cell and synthesises the program, without printing, with the
/// plan cache `cache` (none: every move is planned afresh).
pub fn execute(
    args: &SynthArgs,
    files: &mut Files,
    cache: Option<Arc<PlanCache>>,
) -> Result<Synthesis, Vec<Diagnostic>> {
    let mut diags = Vec::new();
    let mut cells = Cells::default();
    let Some(cell) = cells.get(files, &args.cell, &mut diags).cloned() else {
        return Err(diags);
    };
    let cell_text_file = cells.file(&args.cell).unwrap_or_default();
    let cell_file = cell_reference(&args.cell, args.output.as_deref());
    let moves = planned_source(&cell, cell_text_file, cache);
    // The generated programs are added as the next file, for the spans of
    // a diagnostic in one of them.
    let file = FileId(files.iter().count() as u32);
    synth::synthesise(
        file,
        &cell,
        &cell_file,
        &moves,
        cell.motion.criterion,
        args.policy,
    )
    .map_err(|e| {
        let added = files.add(format!("<{} program>", args.policy.as_str()), e.program);
        debug_assert!(added == file || e.diagnostic.loc.file != file);
        vec![*e.diagnostic]
    })
}

/// The move times `torpl synth` uses for `cell` ([`synth::prepare`]).
pub fn planned_source(
    cell: &Cell,
    cell_file: FileId,
    cache: Option<Arc<PlanCache>>,
) -> PlannedMoves {
    let moves = PlannedMoves::with_cache(cell, cell_file, cache);
    synth::prepare(&moves, cell);
    moves
}

/// The `CELL` line: the cell's path relative to the program's directory
/// (the output file's; on standard output, the current directory's).
pub fn cell_reference(cell: &Path, output: Option<&Path>) -> String {
    let dir = output
        .and_then(Path::parent)
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let relative = match (std::fs::canonicalize(cell), std::fs::canonicalize(dir)) {
        (Ok(c), Ok(d)) => relative_to(&c, &d),
        _ => cell.to_path_buf(),
    };
    relative.to_string_lossy().replace('\\', "/")
}

/// `path` relative to the directory `base` (both absolute).
fn relative_to(path: &Path, base: &Path) -> PathBuf {
    let p: Vec<Component> = path.components().collect();
    let b: Vec<Component> = base.components().collect();
    let common = p.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &p[common..] {
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_climb_to_the_common_directory() {
        assert_eq!(
            relative_to(Path::new("/a/b/c.toml"), Path::new("/a/b")),
            PathBuf::from("c.toml")
        );
        assert_eq!(
            relative_to(Path::new("/a/b/c.toml"), Path::new("/a/d/e")),
            PathBuf::from("../../b/c.toml")
        );
    }
}
