//! One variant of an experiment: its cell written from the base cell's
//! table, loaded and checked like any cell, its program (given, or
//! synthesised for this cell), verified once per program text when asked,
//! and run on the shared plans of its workscene. A variant that cannot be
//! built or run is a row with the diagnostic's code, never left out.

use super::design::{Level, levels_of};
use super::{Experiment, LoadedProgram};
use crate::cell::{Cell, Criterion};
use crate::check::{self, LineNames};
use crate::diag::{Diagnostic, FileId, Files};
use crate::driver::input::parse_cell;
use crate::interp::{self, Ending};
use crate::line::Stop;
use crate::plan::planned::PlannedMoves;
use crate::plan::{MoveQuery, MoveTime, MoveTimeSource};
use crate::report::{RunEnd, RunReport};
use crate::syntax::Program;
use rustc_hash::FxHashSet;
use serde::{Deserialize, Serialize};

/// One row of the experiment's table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub variant: u64,
    pub levels: Vec<Level>,
    /// Every factor at its base level (the point the effects are taken at).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub base: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub result: Option<Measured>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub infeasible: Option<Infeasible>,
}

/// What a variant's run measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Measured {
    /// Mean seconds per part over the run's second half.
    pub cycle_time: Option<f64>,
    pub throughput_per_hour: Option<f64>,
    /// The robot's energy per part (J): its mechanical work, plus the copper
    /// losses where the cell gives motor constants.
    pub energy_j: Option<f64>,
    pub details_completed: u64,
    /// Moves the robot made in the run.
    pub moves: u64,
    pub bottleneck: Option<String>,
    /// Each machine's WORKING share of the run.
    pub utilisation: Vec<(String, f64)>,
}

/// Why a variant did not run: the code and message of its first error.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Infeasible {
    pub code: String,
    pub message: String,
}

impl Infeasible {
    fn of(d: &Diagnostic) -> Infeasible {
        Infeasible {
            code: d.code.as_str().to_string(),
            message: d.message.clone(),
        }
    }
}

/// The moves' criteria of a criteria level: the moves in `energy` minimise
/// energy, every other planned move time; the rest as `inner` answers.
pub(crate) struct PerMoveCriteria<'a, M> {
    pub inner: &'a M,
    pub energy: FxHashSet<(usize, usize, bool)>,
    pub all: FxHashSet<(usize, usize, bool)>,
}

impl<M: MoveTimeSource> PerMoveCriteria<'_, M> {
    fn query(&self, q: MoveQuery) -> MoveQuery {
        let kind = (q.from, q.to, q.holding);
        if !self.all.contains(&kind) {
            return q;
        }
        let criterion = if self.energy.contains(&kind) {
            Criterion::Energy
        } else {
            Criterion::Time
        };
        MoveQuery { criterion, ..q }
    }
}

impl<M: MoveTimeSource> MoveTimeSource for PerMoveCriteria<'_, M> {
    fn positions(&self) -> usize {
        self.inner.positions()
    }

    fn move_time(&self, q: MoveQuery) -> Result<MoveTime, Box<Diagnostic>> {
        self.inner.move_time(self.query(q))
    }

    fn known_duration(&self, q: MoveQuery) -> Option<f64> {
        self.inner.known_duration(self.query(q))
    }

    fn summary(&self, q: MoveQuery) -> Option<MoveTime> {
        self.inner.summary(self.query(q))
    }

    fn restart(&self) {
        self.inner.restart()
    }
}

/// `text` (the text of `program`) with each MOVE's `MINIMIZE` set to what
/// `letters` (T or E per move kind of `kinds`, over the positions `names`)
/// choose for the moves it makes: those of its HOLDING or EMPTY, to its
/// target, from its FROM, where the place is a name or `M[k]` of a constant
/// k (otherwise any). A MOVE whose moves all have one criterion gets it
/// (replacing its clause, or adding one); one whose moves have both keeps
/// its own, and its line is in the second list. MOVEs none of whose moves
/// are in `kinds` are left as they are.
fn with_criteria(
    program: &Program,
    text: &str,
    names: &[&str],
    kinds: &[(usize, usize, bool)],
    letters: &[char],
) -> (String, Vec<usize>) {
    use crate::syntax::ast::{ExprKind, Place, StmtKind, walk};
    let index = |p: &Place| match p {
        Place::Named(n) => names.iter().position(|m| *m == n.text.as_str()),
        Place::Indexed { index, .. } => match index.kind {
            ExprKind::Int(k) => usize::try_from(k).ok(),
            _ => None,
        },
    };
    let mut edits: Vec<(usize, usize, &'static str)> = Vec::new();
    let mut mixed = Vec::new();
    for body in program.bodies() {
        walk(body, &mut |s| {
            let StmtKind::Move {
                holding,
                from,
                to,
                minimize,
                ..
            } = &s.kind
            else {
                return;
            };
            let (to, from) = (index(to), from.as_deref().and_then(index));
            let chosen: FxHashSet<char> = kinds
                .iter()
                .zip(letters)
                .filter(|((f, t, h), _)| {
                    *h == holding.is_some()
                        && to.is_none_or(|to| to == *t)
                        && from.is_none_or(|from| from == *f)
                })
                .map(|(_, c)| *c)
                .collect();
            let (start, end) = (s.span.start as usize, s.span.end as usize);
            let Some(stmt) = text.get(start..end) else {
                return;
            };
            match chosen.len() {
                0 => {}
                1 => {
                    let word = if chosen.contains(&'E') {
                        "ENERGY"
                    } else {
                        "TIME"
                    };
                    // A clause is the statement's last: its keyword (in any
                    // case) is the last occurrence, and its word all that
                    // follows it.
                    let at = minimize.and_then(|_| stmt.to_ascii_uppercase().rfind("MINIMIZE"));
                    match at {
                        Some(at) => edits.push((start + at, end, word)),
                        None => edits.push((end, end, word)),
                    }
                }
                _ => mixed.push(text[..start].matches('\n').count() + 1),
            }
        });
    }
    edits.sort_by_key(|e| std::cmp::Reverse(e.0));
    let mut out = text.to_string();
    for (from, to, word) in edits {
        let clause = if from == to {
            format!(" MINIMIZE {word}")
        } else {
            format!("MINIMIZE {word}")
        };
        out.replace_range(from..to, &clause);
    }
    mixed.sort_unstable();
    (out, mixed)
}

/// Runs variant `i` of `exp`.
pub fn run(exp: &Experiment, i: u64) -> Row {
    let (levels, base) = levels_of(&exp.factors, exp.spec.design, exp.lhs.as_ref(), i);
    let outcome = measure(exp, &levels);
    let (result, infeasible) = match outcome {
        Ok(m) => (Some(m), None),
        Err(d) => (None, Some(d)),
    };
    Row {
        variant: i,
        levels,
        base,
        result,
        infeasible,
    }
}

/// The variant's cell text: the base cell's table with the levels written in.
pub fn cell_text(exp: &Experiment, levels: &[Level]) -> String {
    let mut table = exp.base_table.clone();
    for (f, level) in exp.factors.iter().zip(levels) {
        f.apply(&mut table, level);
    }
    // A table of TOML values always serialises.
    toml::to_string(&table).unwrap_or_default()
}

/// The program choice of the levels (an index into `exp.programs`).
pub fn program_of(exp: &Experiment, levels: &[Level]) -> usize {
    exp.factors
        .iter()
        .zip(levels)
        .find(|(f, _)| f.kind() == "program")
        .and_then(|(f, l)| f.levels.iter().position(|x| x == l))
        .unwrap_or(0)
}

fn measure(exp: &Experiment, levels: &[Level]) -> Result<Measured, Infeasible> {
    let mut files = Files::new();
    let text = cell_text(exp, levels);
    let cell_file = files.add("<variant cell>", text.clone());
    let cell = parse_cell(cell_file, &text).map_err(|diags| {
        let first = diags.iter().find(|d| d.is_error()).or(diags.first());
        first.map_or(
            Infeasible {
                code: "E0803".into(),
                message: "the variant's cell is invalid".into(),
            },
            Infeasible::of,
        )
    })?;
    let energy: Option<FxHashSet<(usize, usize, bool)>> = exp
        .factors
        .iter()
        .zip(levels)
        .find(|(f, _)| f.kind() == "criteria")
        .map(|(_, l)| {
            let s = l.to_string();
            exp.criteria_kinds
                .iter()
                .zip(s.chars())
                .filter(|(_, c)| *c == 'E')
                .map(|(k, _)| *k)
                .collect()
        });
    let plans = exp.plans_for(&cell, cell_file);
    let moves = PlannedMoves::sharing(plans, &cell);
    let report = simulate(
        exp,
        &cell,
        &moves,
        program_of(exp, levels),
        energy,
        &mut files,
    )
    .map_err(|d| Infeasible::of(&d))?;
    let machines = 1..cell.devices.len().saturating_sub(1);
    Ok(Measured {
        cycle_time: report.cycle_time,
        throughput_per_hour: report.throughput_per_hour,
        energy_j: report.energy_per_part_j,
        details_completed: report.details_completed,
        moves: report.moves.iter().map(|m| m.count).sum(),
        bottleneck: report.bottleneck.as_ref().map(|b| b.resource.clone()),
        utilisation: report
            .devices
            .iter()
            .filter(|d| machines.contains(&d.index))
            .map(|d| (d.name.clone(), d.working))
            .collect(),
    })
}

/// Runs program `program` of `exp` on `cell` with `moves` (and, for a
/// criteria level, the moves minimising energy), for the experiment's
/// details; its report, or the first error.
pub(crate) fn simulate(
    exp: &Experiment,
    cell: &Cell,
    moves: &PlannedMoves,
    program: usize,
    energy: Option<FxHashSet<(usize, usize, bool)>>,
    files: &mut Files,
) -> Result<RunReport, Box<Diagnostic>> {
    let criterion = cell.motion.criterion;
    let all: FxHashSet<_> = exp.criteria_kinds.iter().copied().collect();
    let source = PerMoveCriteria {
        inner: moves,
        energy: energy.unwrap_or_default(),
        all: if exp.criteria_kinds.is_empty() {
            FxHashSet::default()
        } else {
            all
        },
    };
    let synthesised;
    let (file, program, text): (FileId, &Program, &str) = match &exp.programs[program] {
        LoadedProgram::File {
            file,
            program,
            text,
            ..
        } => (*file, program, text),
        LoadedProgram::Synth { policy } => {
            crate::synth::prepare(moves, cell);
            let file = FileId(files.iter().count() as u32);
            let s = crate::synth::synthesise(
                file,
                cell,
                "variant.cell.toml",
                moves,
                criterion,
                *policy,
            )
            .map_err(|e| e.diagnostic)?;
            let added = files.add(format!("<{} program>", policy.as_str()), s.text.clone());
            let parse = crate::syntax::parse(added, &files.get(added).text);
            let names = LineNames::from(cell);
            if let Some(d) = check::check(added, &parse.program, Some(&names))
                .into_iter()
                .chain(parse.diagnostics.iter().cloned())
                .find(Diagnostic::is_error)
            {
                return Err(Box::new(d));
            }
            synthesised = (parse.program, s.text);
            (added, &synthesised.0, synthesised.1.as_str())
        }
    };
    if exp.verify
        && let Some(why) = verified(exp, file, text, program, cell)
    {
        return Err(why);
    }
    // A validated cell always gives a simulable line: say so if it ever does not.
    let unsimulable = |e: &dyn std::fmt::Display| {
        Box::new(Diagnostic::new(
            crate::diag::Code::E0803,
            file,
            crate::diag::Span::new(0, 0),
            format!("the cell's line cannot be simulated: {e}"),
        ))
    };
    let spec = interp::variable_line_spec(cell, exp.spec.seed, 0).map_err(|e| unsimulable(&e))?;
    let interp = interp::interpreter_on(file, program, cell, &spec, &source, criterion)?;
    let o = interp::run(interp, &spec, Stop::Parts(exp.spec.details), ())
        .map_err(|e| unsimulable(&e))?;
    let end = match o.ending {
        Ending::Error(d) => return Err(d),
        Ending::Frame => RunReport::frame_end(&o.report),
        Ending::Halted(_) => RunEnd::Halted,
    };
    let positions: Vec<String> = cell.position_names().map(str::to_string).collect();
    Ok(RunReport::new(
        String::new(),
        cell.name.clone(),
        criterion,
        &positions,
        &spec,
        &o.report,
        &source,
        end,
    ))
}

/// The verification of `program` (text `text`), once per text: `None` if
/// it is proved safe, else why not. Verification holds for every timing,
/// so one proof covers every variant that runs the same text.
fn verified(
    exp: &Experiment,
    file: FileId,
    text: &str,
    program: &Program,
    cell: &Cell,
) -> Option<Box<Diagnostic>> {
    let key = crate::plan::cache::hash_hex(text.as_bytes());
    let lock = || {
        exp.verified
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    };
    if let Some(v) = lock().get(&key) {
        return v.clone();
    }
    let v = crate::verify::verify(file, text, program, cell, crate::verify::Budget::default());
    let why = if let Some(d) = v.diagnostics.into_iter().find(Diagnostic::is_error) {
        Some(Box::new(d))
    } else if !v.complete {
        Some(Box::new(Diagnostic::new(
            crate::diag::Code::W0010,
            file,
            crate::diag::Span::new(0, 0),
            "verification stopped at its budget: the program is not proved safe",
        )))
    } else {
        None
    };
    lock().insert(key, why.clone());
    why
}

/// The files `--write-best` writes for the variant of `levels`: its cell
/// (headed by a comment saying where it came from), its program with its
/// `CELL` line naming `cell_name`, and the program's name.
pub fn best_files(
    exp: &Experiment,
    levels: &[Level],
    cell_name: &str,
) -> Result<(String, String, String), Infeasible> {
    let mut head = format!(
        "# Written by `torpl explore` from the experiment `{}`: the base cell `{}`\n# with these levels:\n",
        exp.name,
        exp.cell_path.display()
    );
    for (f, l) in exp.factors.iter().zip(levels) {
        head.push_str(&format!("#   {} = {l}\n", f.name));
    }
    let letters: Option<Vec<char>> = exp
        .factors
        .iter()
        .zip(levels)
        .find(|(f, _)| f.kind() == "criteria")
        .map(|(_, l)| l.to_string().chars().collect());
    if let Some(letters) = &letters {
        head.push_str("# The criteria level's moves (the program's MINIMIZE clauses say them):\n");
        for (m, c) in exp.criteria_moves.iter().zip(letters) {
            head.push_str(&format!(
                "#   {m}: {}\n",
                if *c == 'E' { "energy" } else { "time" }
            ));
        }
    }
    head.push('\n');
    let cell_text = cell_text(exp, levels);
    let (program, name) = match &exp.programs[program_of(exp, levels)] {
        LoadedProgram::File {
            program,
            text,
            label,
            ..
        } => {
            let name = program
                .name
                .as_ref()
                .map(|n| n.text.to_string())
                .unwrap_or_else(|| label.trim_end_matches(".torpl").replace('/', "_"));
            let text = match &letters {
                Some(letters) => {
                    let names: Vec<&str> = exp.base_cell.position_names().collect();
                    let (text, mixed) =
                        with_criteria(program, text, &names, &exp.criteria_kinds, letters);
                    for line in mixed {
                        head.insert_str(
                            head.len() - 1,
                            &format!(
                                "# The MOVE on line {line} makes moves of both criteria: a program cannot say so, and it keeps its own MINIMIZE.\n"
                            ),
                        );
                    }
                    text
                }
                None => text.clone(),
            };
            let text = match &program.cell {
                Some((_, span)) => {
                    let mut t = text;
                    t.replace_range(
                        span.start as usize..span.end as usize,
                        &format!("\"{cell_name}\""),
                    );
                    t
                }
                None => format!("CELL \"{cell_name}\"\n{text}"),
            };
            (text, name)
        }
        LoadedProgram::Synth { policy } => {
            let mut files = Files::new();
            let cell_file = files.add("<best cell>", cell_text.clone());
            let cell = parse_cell(cell_file, &cell_text).map_err(|d| {
                d.first().map_or(
                    Infeasible {
                        code: "E0803".into(),
                        message: "the best variant's cell is invalid".into(),
                    },
                    Infeasible::of,
                )
            })?;
            let moves = PlannedMoves::sharing(exp.plans_for(&cell, cell_file), &cell);
            crate::synth::prepare(&moves, &cell);
            let s = crate::synth::synthesise(
                FileId(1),
                &cell,
                cell_name,
                &moves,
                cell.motion.criterion,
                *policy,
            )
            .map_err(|e| Infeasible::of(&e.diagnostic))?;
            (s.text, policy.program_name().to_string())
        }
    };
    Ok((head + &cell_text, program, name))
}
