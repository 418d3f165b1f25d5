//! `torpl explore FILE.explore.toml [--objective O] [--format F] [--shard K/N]
//! [--verify] [--write-best DIR]` and `torpl explore merge SHARD.jsonl...`:
//! every variant of an experiment ([`crate::explore`]) on all cores, or one
//! shard of them for a cluster, and the result: the ranked table, the best
//! variant, the Pareto front and the factors' effects (book chapter
//! "Experiments").

use super::Outcome;
use super::check::print_diagnostics;
use crate::diag::{Code, Diagnostic, Files, Span};
use crate::explore::summary::{self, MergeError, Objective, ShardLine, Summary};
use crate::explore::{self, Experiment, Options};
use clap::{Args, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct ExploreArgs {
    #[command(subcommand)]
    merge: Option<MergeCommand>,
    /// The experiment file (`*.explore.toml`).
    #[arg(required = true)]
    file: Option<PathBuf>,
    #[command(flatten)]
    output: OutputArgs,
    /// Run only shard K of N (0 <= K < N): variants K, K + N, K + 2N, ...;
    /// with `--format jsonl`, for `torpl explore merge`.
    #[arg(long, value_name = "K/N", value_parser = parse_shard)]
    shard: Option<(u64, u64)>,
    /// Verify each program (once per program text) and mark the variants of
    /// a program that is not proved safe infeasible.
    #[arg(long)]
    verify: bool,
    /// Write the best variant's cell and program to this directory, ready
    /// for `torpl run`.
    #[arg(long, value_name = "DIR")]
    write_best: Option<PathBuf>,
    /// Refuse experiments of more variants than this.
    #[arg(long, value_name = "N", default_value_t = explore::DEFAULT_MAX_VARIANTS, value_parser = clap::value_parser!(u64).range(1..))]
    max_variants: u64,
    /// Plan every move afresh: neither read nor write the plan cache.
    #[arg(long)]
    no_cache: bool,
    /// Write a self-contained HTML page of the result (the variants against
    /// cycle time and energy with the Pareto front, the factors' effects,
    /// the ranked table) to this file.
    #[arg(long, value_name = "F.html")]
    report: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
enum MergeCommand {
    /// Join the JSON lines of `torpl explore --shard K/N --format jsonl` into
    /// the unsharded run's result.
    Merge {
        /// The shards' outputs, in any order.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        #[command(flatten)]
        output: OutputArgs,
    },
}

#[derive(Args, Debug, Clone)]
struct OutputArgs {
    #[arg(long, value_enum, default_value_t)]
    format: ExploreFormat,
    /// What the table is ranked by; `cost` weighs cycle time and energy by
    /// the experiment's `[cost]`.
    #[arg(long, value_enum, default_value_t)]
    objective: ObjectiveArg,
    /// Rows of the table shown for people.
    #[arg(long, value_name = "N", default_value_t = 20)]
    top: usize,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Default)]
pub enum ExploreFormat {
    /// The table, the best variant, the front and the effects, for people.
    #[default]
    Human,
    /// One JSON object: the result with every row.
    Json,
    /// Every row, ranked, as CSV.
    Csv,
    /// One JSON line per variant (a shard's output, for `merge`).
    Jsonl,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Default)]
pub enum ObjectiveArg {
    #[default]
    CycleTime,
    Energy,
    Throughput,
    Cost,
}

impl ObjectiveArg {
    fn objective(self) -> Objective {
        match self {
            ObjectiveArg::CycleTime => Objective::CycleTime,
            ObjectiveArg::Energy => Objective::Energy,
            ObjectiveArg::Throughput => Objective::Throughput,
            ObjectiveArg::Cost => Objective::Cost,
        }
    }
}

fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    let bad = || format!("`{s}` is not a shard `K/N` with 0 <= K < N");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    match (k.trim().parse::<u64>(), n.trim().parse::<u64>()) {
        (Ok(k), Ok(n)) if k < n => Ok((k, n)),
        _ => Err(bad()),
    }
}

pub fn run(args: ExploreArgs, cache: Option<PathBuf>) -> Outcome {
    if let Some(MergeCommand::Merge { files, output }) = &args.merge {
        return merge(files, output);
    }
    let Some(path) = args.file.clone() else {
        super::err("torpl explore: give an experiment file, or `merge` and shard files\n");
        return Outcome::BadInput;
    };
    if args.shard.is_some() && args.output.format != ExploreFormat::Jsonl {
        super::err("torpl explore: `--shard` writes `--format jsonl`, for `torpl explore merge`\n");
        return Outcome::BadInput;
    }
    let mut files = Files::new();
    let opts = Options {
        max_variants: args.max_variants,
        verify: args.verify,
        cache: if args.no_cache { None } else { cache },
    };
    let exp = match Experiment::load(&mut files, &path, &opts) {
        Ok(e) => e,
        Err(diags) => {
            print_diagnostics(&files, &diags, super::Format::Human);
            let bad_input = diags.iter().any(|d| {
                d.code.unreadable_input()
                    || matches!(d.code.as_str().get(..3), Some("E08" | "E09" | "E40"))
            });
            return if bad_input {
                Outcome::BadInput
            } else {
                Outcome::ProgramErrors
            };
        }
    };
    let (k, n) = args.shard.unwrap_or((0, 1));
    let rows = explore::run(&exp, k, n);
    let meta = exp.meta();
    if args.output.format == ExploreFormat::Jsonl {
        let mut out = String::new();
        for row in rows {
            let line = ShardLine {
                shard: k,
                shards: n,
                meta: meta.clone(),
                row,
            };
            // Plain data always serialises.
            out.push_str(&serde_json::to_string(&line).unwrap_or_default());
            out.push('\n');
        }
        super::out(&out);
        return Outcome::Ok;
    }
    let result = Summary::of(meta, args.output.objective.objective(), rows);
    print(&result, &args.output);
    if args.output.format == ExploreFormat::Human {
        // On standard error: how much the plan cache (whose state is not the
        // experiment's input) and the sharing spared.
        let (plans, scenes) = exp.plans_made();
        let moves: u64 = result
            .rows
            .iter()
            .filter_map(|r| r.result.as_ref())
            .map(|m| m.moves)
            .sum();
        super::err(&format!(
            "\n{plans} plans made for {moves} moves simulated, over {scenes} workscenes\n"
        ));
    }
    if let Some(page) = &args.report
        && let Err(e) = std::fs::write(page, report_page(&result, args.output.top))
    {
        let d = super::unwritable(&mut files, page, &e);
        print_diagnostics(&files, &[d], super::Format::Human);
        return Outcome::BadInput;
    }
    if let Some(dir) = &args.write_best {
        match write_best(&mut files, &exp, &result, dir) {
            Ok(written) => super::out(&written),
            Err(d) => {
                print_diagnostics(&files, &[*d], super::Format::Human);
                return Outcome::BadInput;
            }
        }
    }
    Outcome::Ok
}

fn print(result: &Summary, output: &OutputArgs) {
    match output.format {
        ExploreFormat::Human => super::out(&result.human(output.top)),
        ExploreFormat::Json => super::out(&result.json()),
        ExploreFormat::Csv => super::out(&result.csv()),
        // Only shards write lines; a merge prints the joined result as JSON.
        ExploreFormat::Jsonl => super::out(&result.json()),
    }
}

fn merge(paths: &[PathBuf], output: &OutputArgs) -> Outcome {
    let mut files = Files::new();
    let mut texts = Vec::new();
    let mut ids = Vec::new();
    for p in paths {
        let shown = p.display().to_string();
        match std::fs::read_to_string(p) {
            Ok(t) => {
                ids.push(files.add(shown, t.clone()));
                texts.push(t);
            }
            Err(e) => {
                let f = files.add(shown.clone(), "");
                let d = Diagnostic::new(
                    Code::E0001,
                    f,
                    Span::new(0, 0),
                    format!("cannot read `{shown}`: {e}"),
                );
                print_diagnostics(&files, &[d], super::Format::Human);
                return Outcome::BadInput;
            }
        }
    }
    match summary::merge(&texts) {
        Ok((meta, rows)) => {
            let result = Summary::of(meta, output.objective.objective(), rows);
            print(&result, output);
            Outcome::Ok
        }
        Err(e) => {
            let at = |file: usize, line: usize| {
                let id = ids[file.min(ids.len() - 1)];
                let text = &texts[file.min(texts.len() - 1)];
                let start: usize = text
                    .lines()
                    .take(line.saturating_sub(1))
                    .map(|l| l.len() + 1)
                    .sum();
                let len = text[start.min(text.len())..]
                    .lines()
                    .next()
                    .map_or(0, str::len);
                (id, Span::new(start, start + len))
            };
            let d = match e {
                MergeError::NotAShardLine { file, line, why } => {
                    let (id, span) = at(file, line);
                    Diagnostic::new(Code::E0909, id, span, format!("not a line of `torpl explore --format jsonl`: {why}"))
                }
                MergeError::Mismatch { file, line, why } => {
                    let (id, span) = at(file, line);
                    Diagnostic::new(Code::E0909, id, span, format!("this shard is of another experiment: {why}"))
                }
                MergeError::Missing { shard, shards, variants } => Diagnostic::new(
                    Code::E0908,
                    ids[0],
                    Span::new(0, 0),
                    format!(
                        "shard {shard} of {shards} is missing: its variants {} are in none of the files",
                        variants.iter().map(u64::to_string).collect::<Vec<_>>().join(", ")
                    ),
                )
                .help(format!("run `torpl explore FILE --shard {shard}/{shards} --format jsonl` and merge its output too")),
                MergeError::Duplicate { shard, shards, variant } => Diagnostic::new(
                    Code::E0908,
                    ids[0],
                    Span::new(0, 0),
                    format!("shard {shard} of {shards} is given twice: variant {variant} appears in two lines"),
                ),
                MergeError::Empty => Diagnostic::new(
                    Code::E0909,
                    ids[0],
                    Span::new(0, 0),
                    "the files hold no variant",
                ),
            };
            print_diagnostics(&files, &[d], super::Format::Human);
            Outcome::BadInput
        }
    }
}

/// Writes the best variant's cell and program into `dir`; what it wrote.
/// Its diagnostics' files are added to `files`, which the caller prints with.
fn write_best(
    files: &mut Files,
    exp: &Experiment,
    result: &Summary,
    dir: &std::path::Path,
) -> Result<String, Box<Diagnostic>> {
    let unwritable = |files: &mut Files, path: &std::path::Path, e: std::io::Error| {
        Box::new(super::unwritable(files, path, &e))
    };
    let Some(best) = result
        .best
        .and_then(|b| result.rows.iter().find(|r| r.variant == b))
    else {
        return Ok("no best variant to write\n".into());
    };
    let cell_name = format!("{}-best.cell.toml", exp.name);
    let (cell_text, program_text, program_name) =
        explore::variant::best_files(exp, &best.levels, &cell_name).map_err(|i| {
            let f = files.add("<best variant>", "");
            Box::new(Diagnostic::new(
                Code::E0803,
                f,
                Span::new(0, 0),
                format!("{} {}", i.code, i.message),
            ))
        })?;
    std::fs::create_dir_all(dir).map_err(|e| unwritable(files, dir, e))?;
    let cell_path = dir.join(&cell_name);
    let program_path = dir.join(format!("{program_name}.torpl"));
    std::fs::write(&cell_path, cell_text).map_err(|e| unwritable(files, &cell_path, e))?;
    std::fs::write(&program_path, program_text).map_err(|e| unwritable(files, &program_path, e))?;
    Ok(format!(
        "\nwrote the best variant ({}) to {} and {}: `torpl run {}`\n",
        best.variant,
        cell_path.display(),
        program_path.display(),
        program_path.display()
    ))
}

/// The HTML page of `result`, its table cut at `top` rows (at least 50).
fn report_page(result: &Summary, top: usize) -> String {
    use crate::report::html::{explore_page, pareto::Point};
    let meta = &result.meta;
    let best = result.best;
    let points: Vec<Point> = result
        .rows
        .iter()
        .filter_map(|r| {
            let m = r.result.as_ref()?;
            Some(Point {
                variant: r.variant,
                cycle_time: m.cycle_time?,
                energy_j: m.energy_j?,
                on_front: result.pareto.contains(&r.variant),
                best: Some(r.variant) == best,
            })
        })
        .collect();
    // The front in its own order (by cycle time), the others after it.
    let mut ordered: Vec<Point> = result
        .pareto
        .iter()
        .filter_map(|v| points.iter().find(|p| p.variant == *v).copied())
        .collect();
    ordered.extend(points.iter().filter(|p| !p.on_front).copied());
    let effects: Vec<(String, f64)> = result
        .effects
        .iter()
        .filter_map(|e| Some((e.factor.clone(), e.cycle_time_over_range?)))
        .collect();
    let mut stats = vec![
        (
            "variants".to_string(),
            format!("{} ({} feasible)", meta.variants, result.feasible),
        ),
        ("parts per variant".to_string(), meta.details.to_string()),
        (
            "ranked by".to_string(),
            format!("{:?}", result.objective).to_lowercase(),
        ),
    ];
    if let Some(r) = best.and_then(|b| result.rows.iter().find(|r| r.variant == b)) {
        let levels: Vec<String> = meta
            .factors
            .iter()
            .zip(&r.levels)
            .map(|(f, l)| format!("{} = {l}", f.name))
            .collect();
        stats.push((
            "best".to_string(),
            format!("variant {}: {}", r.variant, levels.join(", ")),
        ));
        if let Some(m) = &r.result {
            stats.push((
                "its figures".to_string(),
                format!(
                    "cycle time {}, energy {} per part",
                    m.cycle_time.map_or("-".into(), |t| format!("{t:.3} s")),
                    m.energy_j.map_or("-".into(), |e| format!("{e:.3} J"))
                ),
            ));
        }
    }
    let mut table = vec![{
        let mut h = vec!["rank".to_string(), "variant".to_string()];
        h.extend(meta.factors.iter().map(|f| f.name.clone()));
        h.extend(["cycle time (s)", "energy (J)", "bottleneck or code"].map(String::from));
        h
    }];
    for (rank, r) in result.rows.iter().take(top.max(50)).enumerate() {
        let mut line = vec![(rank + 1).to_string(), r.variant.to_string()];
        line.extend(r.levels.iter().map(ToString::to_string));
        let m = r.result.as_ref();
        line.push(
            m.and_then(|m| m.cycle_time)
                .map_or("-".into(), |t| format!("{t:.3}")),
        );
        line.push(
            m.and_then(|m| m.energy_j)
                .map_or("-".into(), |e| format!("{e:.3}")),
        );
        line.push(match (&r.result, &r.infeasible) {
            (Some(m), _) => m.bottleneck.clone().unwrap_or_default(),
            (None, Some(i)) => format!("{} {}", i.code, i.message),
            _ => String::new(),
        });
        table.push(line);
    }
    explore_page(&meta.experiment, &stats, &table, &ordered, &effects)
}
