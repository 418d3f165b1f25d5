//! Where the plan cache lives, and its problems as diagnostics.
//!
//! The directory: `TORPL_CACHE_DIR` if set (and not empty), else
//! `$XDG_CACHE_HOME/torpl` if `XDG_CACHE_HOME` is an absolute path (the XDG
//! base directory rule), else `~/.cache/torpl`; no cache when none of these
//! can be found. `--no-cache` on `run`, `plan` and `synth` bypasses it.

use crate::diag::{Code, Diagnostic, Files, Span};
use crate::plan::cache::{PlanCache, Problem};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The plan cache's directory by the rule of the module documentation.
pub fn cache_dir() -> Option<PathBuf> {
    let var = |name: &str| std::env::var_os(name).filter(|v| !v.is_empty());
    if let Some(dir) = var("TORPL_CACHE_DIR") {
        return Some(PathBuf::from(dir));
    }
    if let Some(xdg) = var("XDG_CACHE_HOME").filter(|x| Path::new(x).is_absolute()) {
        return Some(Path::new(&xdg).join("torpl"));
    }
    var("HOME").map(|home| Path::new(&home).join(".cache").join("torpl"))
}

/// The plan cache a command uses: in `dir`, if any.
pub fn open(dir: Option<&Path>) -> Option<Arc<PlanCache>> {
    dir.map(|d| Arc::new(PlanCache::new(d)))
}

/// The cache's problems so far as warnings (W0020, W0021), each at the file
/// or directory it concerns.
pub fn warnings(files: &mut Files, cache: Option<&PlanCache>) -> Vec<Diagnostic> {
    let Some(cache) = cache else {
        return Vec::new();
    };
    cache
        .take_problems()
        .into_iter()
        .map(|p| match p {
            Problem::Ignored { path, why } => {
                let shown = path.display().to_string();
                let file = files.add(shown.clone(), "");
                Diagnostic::new(
                    Code::W0020,
                    file,
                    Span::new(0, 0),
                    format!("the plan cache file `{shown}` is ignored: {why}"),
                )
                .note("the move was planned afresh, and the file written again")
            }
            Problem::Unwritable { path, why } => {
                let shown = path.display().to_string();
                let file = files.add(shown.clone(), "");
                Diagnostic::new(
                    Code::W0021,
                    file,
                    Span::new(0, 0),
                    format!("the plan cache directory `{shown}` cannot be written: {why}"),
                )
                .note("plans are not kept for the next run; set TORPL_CACHE_DIR to a writable directory, or pass --no-cache")
            }
        })
        .collect()
}
