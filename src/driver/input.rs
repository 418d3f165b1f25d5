//! Reading the files a command names: programs and their cells, with the
//! diagnostics for files that cannot be read. A cell is loaded only if its
//! file is valid and its work scene can be built ([`load_cell`]).

use crate::cell::{self, Cell};
use crate::diag::{Code, Diagnostic, FileId, Files, Span};
use crate::syntax::{self, Parse};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A program file, read and parsed.
pub struct Loaded {
    pub file: FileId,
    pub parse: Parse,
}

/// Reads and parses a program. `Err` carries the diagnostic of a file that could
/// not be read at all (E0001, E0002, E0201): exit code 2.
pub fn load_program(files: &mut Files, path: &Path) -> Result<Loaded, Box<Diagnostic>> {
    let shown = path.display().to_string();
    let bytes = match read_limited(path) {
        Ok(b) => b,
        Err(e) => {
            let file = files.add(shown.clone(), "");
            return Err(Box::new(Diagnostic::new(
                Code::E0001,
                file,
                Span::default(),
                format!("cannot read `{shown}`: {e}"),
            )));
        }
    };
    let file_for_errors = FileId(files.iter().count() as u32);
    if bytes.len() > syntax::MAX_FILE_BYTES {
        // The reader stopped past the limit: the file's own size is the one to tell.
        let size = std::fs::metadata(path).map_or(bytes.len() as u64, |m| m.len());
        let file = files.add(shown, "");
        debug_assert_eq!(file, file_for_errors);
        return Err(Box::new(syntax::too_large(file, size)));
    }
    match syntax::source_text(file_for_errors, &bytes) {
        Ok(text) => {
            let file = files.add(shown, text);
            let parse = syntax::parse(file, &files.get(file).text);
            Ok(Loaded { file, parse })
        }
        Err(d) => {
            // Show the readable prefix, so that the offset can be pointed at.
            let valid = bytes.len().min(syntax::MAX_FILE_BYTES);
            let prefix = match std::str::from_utf8(&bytes[..valid]) {
                Ok(s) => s.to_string(),
                Err(e) => String::from_utf8_lossy(&bytes[..e.valid_up_to()]).into_owned(),
            };
            let file = files.add(shown, prefix);
            debug_assert_eq!(file, file_for_errors);
            Err(d)
        }
    }
}

/// Parses a program whose text is already in memory (an editor's buffer), as
/// if read from a file shown as `shown`. A text over the size limit is E0201.
pub fn load_text(files: &mut Files, shown: String, text: &str) -> Loaded {
    let file = files.add(shown, text);
    let parse = syntax::parse(file, &files.get(file).text);
    Loaded { file, parse }
}

/// [`load_text`] for a new text of a file whose old text parsed as
/// `old_parse`: only the lines the edit touched are parsed again
/// ([`syntax::reparse`]), for the language server's keystrokes.
pub fn reload_text(
    files: &mut Files,
    shown: String,
    text: &str,
    old_text: &str,
    old_parse: &Parse,
) -> Loaded {
    let file = files.add(shown, text);
    let parse = syntax::reparse::reparse(file, old_text, old_parse, &files.get(file).text);
    Loaded { file, parse }
}

/// Reads at most one byte more than the size limit, so that a huge file costs no
/// more memory than that.
fn read_limited(path: &Path) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    file.take(syntax::MAX_FILE_BYTES as u64 + 1)
        .read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// Where a program's cell is: `--cell`, else its `CELL` line relative to the program.
pub fn cell_path(program_path: &Path, parse: &Parse, cell_flag: Option<&Path>) -> Option<PathBuf> {
    if let Some(c) = cell_flag {
        return Some(c.to_path_buf());
    }
    let (rel, _) = parse.program.cell.as_ref()?;
    let dir = program_path.parent().unwrap_or(Path::new(""));
    Some(dir.join(rel))
}

/// Reads and validates the cell file at `path` ([`cell::load`]), then checks
/// that its work scene can be built ([`crate::plan::scene_check`]: no bodies
/// overlapping, none in the robot's base column or below the floor) and that
/// the arm can stand at every device and at parking. Every
/// command loads its cell through here. On failure, every problem found, in
/// file order, with the cell's warnings among them.
pub fn load_cell(files: &mut Files, path: &str) -> Result<(Cell, FileId), Vec<Diagnostic>> {
    let (cell, file) = cell::load(files, path)?;
    buildable(cell, file).map(|cell| (cell, file))
}

/// [`load_cell`] of a text already in memory (an editor's buffer of a cell
/// file), whose text is file `file`: [`cell::parse`], then the scene check.
pub fn parse_cell(file: FileId, text: &str) -> Result<Cell, Vec<Diagnostic>> {
    buildable(cell::parse(file, text)?, file)
}

/// The cell if its scene can be built, else its warnings and the scene's
/// problems, in file order.
fn buildable(cell: Cell, file: FileId) -> Result<Cell, Vec<Diagnostic>> {
    use crate::plan::scene_check;
    let mut scene = scene_check::check(&cell, file);
    if scene.is_empty() {
        scene = scene_check::reachable(&cell, file);
    }
    if scene.is_empty() {
        return Ok(cell);
    }
    let mut all = cell.warnings;
    all.extend(scene);
    all.sort_by_key(|d| (d.loc.span.start, d.loc.span.end));
    Err(all)
}

/// Loads each cell once.
#[derive(Default)]
pub struct Cells {
    loaded: HashMap<PathBuf, Result<(Cell, FileId), ()>>,
}

impl Cells {
    /// The cell at `path`; its diagnostics (on failure, or its warnings) are
    /// pushed the first time it is loaded; `None` if it did not load.
    pub fn get(
        &mut self,
        files: &mut Files,
        path: &Path,
        diags: &mut Vec<Diagnostic>,
    ) -> Option<&Cell> {
        let entry = self.loaded.entry(path.to_path_buf()).or_insert_with(|| {
            match load_cell(files, &path.display().to_string()) {
                Ok(ok) => {
                    // Warnings are shown once, with the first program that loads the cell.
                    diags.extend(ok.0.warnings.iter().cloned());
                    Ok(ok)
                }
                Err(errors) => {
                    diags.extend(errors);
                    Err(())
                }
            }
        });
        entry.as_ref().ok().map(|(c, _)| c)
    }

    /// The cell at `path`, if [`Cells::get`] loaded it without errors.
    pub fn loaded(&self, path: &Path) -> Option<&Cell> {
        self.loaded.get(path)?.as_ref().ok().map(|(c, _)| c)
    }

    /// The file of the cell at `path`, once [`Cells::get`] loaded it.
    pub fn file(&self, path: &Path) -> Option<FileId> {
        self.loaded.get(path)?.as_ref().ok().map(|(_, f)| *f)
    }
}
