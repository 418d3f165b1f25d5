//! Experiments (`torpl explore`, book chapter "Experiments"): the paper's
//! sections 1, 3 and 6 vary the work scene, the motion criteria and the
//! program, simulate every variant and pick the most effective one. This
//! layer sits above the interpreter, the synthesiser and the report: it reads
//! an experiment file ([`file`]), checks its factors against the base cell
//! ([`Experiment::load`]), deals the variants ([`design`]), runs them on all
//! cores with shared plans ([`variant`]), and ranks them ([`summary`]).
//!
//! A variant's cell is the base cell's TOML with the variant's levels
//! written in ([`keypath`]), loaded like any cell (so its scene is checked:
//! a layout that puts a machine into a pillar is a row marked infeasible
//! with E4008, never a run).

pub mod design;
pub mod file;
pub mod keypath;
pub mod summary;
pub mod variant;

use crate::cell::{Cell, Criterion};
use crate::check::{self, LineNames};
use crate::diag::{Code, Diagnostic, FileId, Files, Span};
use crate::driver::input::{load_program, parse_cell};
use crate::plan::cache::PlanCache;
use crate::plan::planned::{PlannedMoves, Plans};
use crate::syntax::Program;
use design::{Factor, FactorMeta};
use file::{ExperimentFile, LayoutShape, ProgramChoice};
use keypath::{KeyPath, Target};
use rustc_hash::FxHashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use toml::Table;

/// The most variants an experiment runs unless `--max-variants` says otherwise.
pub const DEFAULT_MAX_VARIANTS: u64 = 100_000;

/// The most points of a layout's box checked against the robot's base when
/// the experiment is loaded (beyond it, the box's corners).
const MAX_LAYOUT_CHECKS: usize = 4_096;

/// A program of the experiment, loaded.
pub enum LoadedProgram {
    File {
        label: String,
        file: FileId,
        program: Program,
        text: String,
    },
    Synth {
        policy: crate::synth::Policy,
    },
}

/// An experiment, checked against its base cell and ready to run.
pub struct Experiment {
    pub name: String,
    /// The hash of the experiment's, the cell's and the programs' texts: the
    /// shards of one experiment carry the same.
    pub fingerprint: String,
    pub spec: ExperimentFile,
    /// The base cell's table, which each variant edits.
    pub base_table: Table,
    pub base_cell: Cell,
    pub cell_path: PathBuf,
    pub programs: Vec<LoadedProgram>,
    pub factors: Vec<Factor>,
    /// The criteria factor's moves, as the table names them (`I -> A holding`).
    pub criteria_moves: Vec<String>,
    pub(crate) criteria_kinds: Vec<(usize, usize, bool)>,
    pub variants: u64,
    pub(crate) lhs: Option<design::Hypercube>,
    pub cache: Option<Arc<PlanCache>>,
    /// The plans of every workscene met so far, by [`Plans::scene_hash`].
    pub(crate) plans: Mutex<FxHashMap<String, Arc<Plans>>>,
    /// The verification of each program text met so far (`--verify`).
    pub(crate) verified: Mutex<FxHashMap<String, Option<Box<Diagnostic>>>>,
    pub verify: bool,
}

/// What `torpl explore` was asked, beyond the file.
#[derive(Clone, Debug)]
pub struct Options {
    pub max_variants: u64,
    pub verify: bool,
    pub cache: Option<PathBuf>,
}

impl Experiment {
    /// Reads the experiment file at `path`, its cell and its programs, and
    /// checks every factor; on failure, every problem found (the exit code
    /// follows their codes).
    pub fn load(
        files: &mut Files,
        path: &Path,
        opts: &Options,
    ) -> Result<Experiment, Vec<Diagnostic>> {
        let shown = path.display().to_string();
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) => {
                let f = files.add(shown.clone(), "");
                return Err(vec![Diagnostic::new(
                    Code::E0001,
                    f,
                    Span::new(0, 0),
                    format!("cannot read `{shown}`: {e}"),
                )]);
            }
        };
        let file = files.add(shown, text.clone());
        let spec = file::parse(file, &text)?;
        let dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
        let cell_path = dir.join(&spec.cell);
        let cell_text = match std::fs::read_to_string(&cell_path) {
            Ok(t) => t,
            Err(e) => {
                return Err(vec![Diagnostic::new(
                    Code::E0001,
                    file,
                    spec.cell_span,
                    format!("cannot read the cell `{}`: {e}", cell_path.display()),
                )]);
            }
        };
        let cell_file = files.add(cell_path.display().to_string(), cell_text.clone());
        let base_cell = parse_cell(cell_file, &cell_text)?;
        // The cell parsed, so its text is TOML.
        let base_table: Table = cell_text.parse().map_err(|e: toml::de::Error| {
            vec![Diagnostic::new(
                Code::E0801,
                cell_file,
                Span::new(0, 0),
                e.to_string(),
            )]
        })?;
        let mut hash = Vec::new();
        for t in [&text, &cell_text] {
            hash.extend_from_slice(&(t.len() as u64).to_le_bytes());
            hash.extend_from_slice(t.as_bytes());
        }
        let names = LineNames::from(&base_cell);
        let mut programs = Vec::new();
        let mut errors = Vec::new();
        for choice in &spec.programs {
            match choice {
                ProgramChoice::File { path: rel, span } => {
                    let loaded = match load_program(files, &dir.join(rel)) {
                        Ok(l) => l,
                        Err(d) => {
                            errors.push(
                                Diagnostic::new(d.code, file, *span, d.message.clone())
                                    .note("the program this experiment names"),
                            );
                            continue;
                        }
                    };
                    let ptext = files.get(loaded.file).text.clone();
                    hash.extend_from_slice(&(ptext.len() as u64).to_le_bytes());
                    hash.extend_from_slice(ptext.as_bytes());
                    let mut found = loaded.parse.diagnostics.clone();
                    found.extend(check::check(
                        loaded.file,
                        &loaded.parse.program,
                        Some(&names),
                    ));
                    if found.iter().any(Diagnostic::is_error) {
                        errors.extend(found);
                        continue;
                    }
                    programs.push(LoadedProgram::File {
                        label: rel.clone(),
                        file: loaded.file,
                        program: loaded.parse.program,
                        text: ptext,
                    });
                }
                ProgramChoice::Synth { policy, .. } => {
                    hash.extend_from_slice(policy.as_str().as_bytes());
                    programs.push(LoadedProgram::Synth { policy: *policy })
                }
            }
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        let mut factors = Vec::new();
        for p in &spec.parameters {
            match parameter_factor(file, p, &base_table) {
                Ok(f) => factors.push(f),
                Err(d) => errors.push(*d),
            }
        }
        for l in &spec.layouts {
            match layout_factors(file, l, &base_table) {
                Ok(fs) => factors.extend(fs),
                Err(d) => errors.push(*d),
            }
        }
        if programs.len() > 1 {
            factors.push(Factor::programs(
                spec.programs.iter().map(ProgramChoice::label).collect(),
            ));
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        // Every level alone, the other factors at the base: the cell it makes
        // must load (E0904), and no layout may enter the robot's base (E0905).
        for f in &factors {
            if let Some(d) = check_levels(file, f, &base_table) {
                errors.push(*d);
            }
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        let cache = crate::driver::cache::open(opts.cache.as_deref());
        let mut exp = Experiment {
            name: spec.name.clone().unwrap_or_else(|| stem(path)),
            fingerprint: crate::plan::cache::hash_hex(&hash),
            spec,
            base_table,
            base_cell,
            cell_path,
            programs,
            factors,
            criteria_moves: Vec::new(),
            criteria_kinds: Vec::new(),
            variants: 0,
            lhs: None,
            cache,
            plans: Mutex::new(FxHashMap::default()),
            verified: Mutex::new(FxHashMap::default()),
            verify: opts.verify,
        };
        if let Some((max, span)) = exp.spec.criteria {
            if exp.programs.len() != 1 {
                return Err(vec![Diagnostic::new(
                    Code::E0907,
                    file,
                    span,
                    "a criteria factor chooses between the moves of one program; this experiment has several",
                )]);
            }
            let kinds = exp.base_moves(files).map_err(|d| vec![*d])?;
            let label = |(f, t, h): (usize, usize, bool)| {
                let name = |i: usize| {
                    exp.base_cell
                        .position_names()
                        .nth(i)
                        .unwrap_or("?")
                        .to_string()
                };
                format!(
                    "{} -> {} {}",
                    name(f),
                    name(t),
                    if h { "holding" } else { "empty" }
                )
            };
            exp.criteria_moves = kinds.iter().map(|k| label(*k)).collect();
            let base_energy = exp.base_cell.motion.criterion == Criterion::Energy;
            exp.factors
                .push(Factor::criteria(kinds.len(), max, base_energy));
            exp.criteria_kinds = kinds;
        }
        let count = design::count(&exp.factors, exp.spec.design);
        if count > u128::from(opts.max_variants) {
            return Err(vec![
                Diagnostic::new(
                    Code::E0906,
                    file,
                    Span::new(0, 0),
                    format!(
                        "the experiment has {count} variants, more than the limit of {}",
                        opts.max_variants
                    ),
                )
                .note(design::count_explained(&exp.factors, exp.spec.design))
                .help("reduce the factors' levels, or raise the limit with `--max-variants N`"),
            ]);
        }
        // At most opts.max_variants, a u64.
        exp.variants = count as u64;
        if let file::Design::LatinHypercube { samples } = exp.spec.design {
            exp.lhs = Some(design::Hypercube::new(&exp.factors, samples, exp.spec.seed));
        }
        Ok(exp)
    }

    /// What the factors are, for the output.
    pub fn meta(&self) -> summary::Meta {
        summary::Meta {
            experiment: self.name.clone(),
            fingerprint: self.fingerprint.clone(),
            design: self.spec.design,
            details: self.spec.details,
            variants: self.variants,
            factors: self
                .factors
                .iter()
                .map(Factor::meta)
                .collect::<Vec<FactorMeta>>(),
            criteria_moves: self.criteria_moves.clone(),
            cost: summary::Cost {
                cycle_time: self.spec.cost.0,
                energy: self.spec.cost.1,
            },
        }
    }

    /// The shared plans of `cell`'s workscene.
    pub(crate) fn plans_for(&self, cell: &Cell, file: FileId) -> Arc<Plans> {
        // The hash first: a planner is built only for a workscene not met yet.
        let hash = crate::plan::planned::scene_hash(cell);
        let mut all = self
            .plans
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        all.entry(hash)
            .or_insert_with(|| Arc::new(Plans::new(cell, file, self.cache.clone())))
            .clone()
    }

    /// Searches and motions planned over the experiment (not answered by the
    /// plan cache), and the workscenes met.
    pub fn plans_made(&self) -> (u64, usize) {
        let all = self
            .plans
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let made = all
            .values()
            .map(|p| p.planner.searches() + p.planner.motions())
            .sum();
        (made, all.len())
    }

    /// The distinct planned moves the (one) program makes on the base cell,
    /// by (from, to, holding): the criteria factor's moves.
    fn base_moves(&self, files: &mut Files) -> Result<Vec<(usize, usize, bool)>, Box<Diagnostic>> {
        let cell = &self.base_cell;
        let cell_file = files.add("<base cell>", "");
        let moves = PlannedMoves::sharing(self.plans_for(cell, cell_file), cell);
        variant::simulate(self, cell, &moves, 0, None, files)?;
        Ok(moves
            .made()
            .into_iter()
            .map(|(k, _)| k)
            .filter(|&(f, t, _)| f != t)
            .collect())
    }
}

fn stem(path: &Path) -> String {
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    name.strip_suffix(".explore.toml")
        .map(str::to_string)
        .unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        })
}

fn parameter_factor(
    file: FileId,
    p: &file::ParameterSpec,
    table: &Table,
) -> Result<Factor, Box<Diagnostic>> {
    let unknown =
        |message: String| Box::new(Diagnostic::new(Code::E0902, file, p.key_span, message));
    let path = KeyPath::parse(&p.key).map_err(unknown)?;
    let base = path
        .number(table)
        .map_err(|m| unknown(format!("`{}`: {m}", p.key)))?;
    Ok(Factor::parameter(p, path, base))
}

fn layout_factors(
    file: FileId,
    l: &file::LayoutSpec,
    table: &Table,
) -> Result<Vec<Factor>, Box<Diagnostic>> {
    let unknown =
        |message: String| Box::new(Diagnostic::new(Code::E0907, file, l.target_span, message));
    let target = Target::parse(&l.target).map_err(unknown)?;
    target.check(table).map_err(unknown)?;
    Ok(match &l.shape {
        LayoutShape::Box { min, max, steps } => (0..3)
            .map(|axis| {
                let levels = (min[axis], max[axis], steps[axis]);
                Factor::axis(&l.target, target.clone(), axis, levels, l.span)
            })
            .collect(),
        LayoutShape::Line { from, to, steps } => {
            vec![Factor::line(
                &l.target,
                target,
                (*from, *to, *steps),
                l.span,
            )]
        }
    })
}

/// Checks every level of `f` with the other factors at the base cell's
/// values: the cell it makes must load; a layout must not enter the robot's base.
fn check_levels(file: FileId, f: &Factor, table: &Table) -> Option<Box<Diagnostic>> {
    let levels = f.levels.len();
    let picks: Vec<usize> = if levels <= MAX_LAYOUT_CHECKS {
        (0..levels).collect()
    } else {
        vec![0, levels - 1]
    };
    for i in picks {
        let mut t = table.clone();
        if !f.apply(&mut t, &f.levels[i]) {
            continue;
        }
        let text = toml::to_string(&t).unwrap_or_default();
        let Err(diags) = parse_cell(FileId(u32::MAX), &text) else {
            continue;
        };
        let Some(first) = diags.iter().find(|d| d.is_error()) else {
            continue;
        };
        let level = f.levels[i].to_string();
        if first.code == Code::E4009 && f.is_layout() {
            return Some(Box::new(
                Diagnostic::new(
                    Code::E0905,
                    file,
                    f.span,
                    format!("at {} = {level} m, {}", f.name, first.message),
                )
                .note("the robot's base column is where the robot stands: no variant can put a body there")
                .help("shrink the layout's box or line so that it leaves the base column out"),
            ));
        }
        if !f.is_layout() {
            return Some(Box::new(
                Diagnostic::new(
                    Code::E0904,
                    file,
                    f.span,
                    format!("{} = {level} makes the cell invalid", f.name),
                )
                .note(format!("{} {}", first.code.as_str(), first.message)),
            ));
        }
    }
    None
}

/// Runs the variants of shard `k` of `n` (all of them: shard 0 of 1) in
/// parallel, and returns their rows in variant order. Each variant's run
/// depends on its levels alone (plans are pure functions of their keys),
/// so the rows do not depend on the thread count.
pub fn run(exp: &Experiment, k: u64, n: u64) -> Vec<variant::Row> {
    use rayon::prelude::*;
    let ids: Vec<u64> = summary::shard_variants(exp.variants, k, n).collect();
    ids.into_par_iter().map(|i| variant::run(exp, i)).collect()
}
