//! The experiment file (`*.explore.toml`, book chapter "Experiments"): its
//! keys, read with their spans, and every check that needs no cell (the
//! shape of each key, the levels of each factor). [`super::Experiment`]
//! then checks the factors against the base cell.

use crate::diag::{Code, Diagnostic, FileId, Span};
use crate::synth::Policy;
use serde::Deserialize;
use toml::Spanned;

type S<T> = Spanned<T>;

fn sp<T>(v: &S<T>) -> Span {
    Span::from(v.span())
}

/// The most levels one factor has.
pub const MAX_LEVELS: usize = 100_000;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    name: Option<S<String>>,
    cell: Option<S<String>>,
    program: Option<S<String>>,
    programs: Option<S<Vec<S<String>>>>,
    synth: Option<S<Vec<S<String>>>>,
    details: Option<S<i64>>,
    seed: Option<S<i64>>,
    design: Option<S<String>>,
    samples: Option<S<i64>>,
    #[serde(default)]
    parameter: Vec<S<RawParameter>>,
    #[serde(default)]
    layout: Vec<S<RawLayout>>,
    criteria: Option<S<RawCriteria>>,
    cost: Option<S<RawCost>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParameter {
    key: Option<S<String>>,
    values: Option<S<Vec<S<f64>>>>,
    from: Option<S<f64>>,
    to: Option<S<f64>>,
    step: Option<S<f64>>,
    count: Option<S<i64>>,
    spacing: Option<S<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLayout {
    target: Option<S<String>>,
    #[serde(rename = "box")]
    bounds: Option<S<[[f64; 3]; 2]>>,
    line: Option<S<[[f64; 3]; 2]>>,
    steps: Option<S<RawSteps>>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum RawSteps {
    One(i64),
    Three([i64; 3]),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCriteria {
    max_combinations: Option<S<i64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCost {
    cycle_time: Option<S<f64>>,
    energy: Option<S<f64>>,
}

/// Which program each variant runs.
#[derive(Clone, Debug, PartialEq)]
pub enum ProgramChoice {
    /// A program file, relative to the experiment file.
    File { path: String, span: Span },
    /// The program `torpl synth --policy P` writes for the variant's cell.
    Synth { policy: Policy, span: Span },
}

impl ProgramChoice {
    /// As the table shows it: the file's path, or `synth:POLICY`.
    pub fn label(&self) -> String {
        match self {
            ProgramChoice::File { path, .. } => path.clone(),
            ProgramChoice::Synth { policy, .. } => format!("synth:{}", policy.as_str()),
        }
    }
}

/// How the variants are chosen from the factors' levels.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Design {
    /// Every combination of levels.
    Grid,
    /// `samples` points of a Latin hypercube over the parameters and layouts
    /// (each crossed with every program and criteria level).
    LatinHypercube { samples: u64 },
}

/// A parameter factor as written.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterSpec {
    pub key: String,
    pub key_span: Span,
    /// The grid's levels, in the order written (a range: from `from` to `to`).
    pub levels: Vec<f64>,
    /// A range's bounds (a Latin hypercube samples between them); `None`
    /// for a `values` list (it picks among the values).
    pub range: Option<(f64, f64)>,
    pub log: bool,
    pub span: Span,
}

/// A layout factor as written: the target's offsets, in a box or along a line.
#[derive(Clone, Debug, PartialEq)]
pub struct LayoutSpec {
    pub target: String,
    pub target_span: Span,
    pub shape: LayoutShape,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum LayoutShape {
    /// Offsets in the box [min, max] (m), `steps` levels per axis.
    Box {
        min: [f64; 3],
        max: [f64; 3],
        steps: [usize; 3],
    },
    /// Offsets on the segment from `from` to `to` (m), `steps` levels.
    Line {
        from: [f64; 3],
        to: [f64; 3],
        steps: usize,
    },
}

/// The experiment file, its shapes checked.
#[derive(Clone, Debug, PartialEq)]
pub struct ExperimentFile {
    pub name: Option<String>,
    pub cell: String,
    pub cell_span: Span,
    pub programs: Vec<ProgramChoice>,
    pub details: u64,
    pub seed: u64,
    pub design: Design,
    pub parameters: Vec<ParameterSpec>,
    pub layouts: Vec<LayoutSpec>,
    /// The criteria factor's bound on 2^k combinations, if there is one.
    pub criteria: Option<(u64, Span)>,
    /// The cost's weights: per second of cycle time, per joule per part.
    pub cost: (f64, f64),
}

/// The parts each variant runs for unless `details` says otherwise.
pub const DEFAULT_DETAILS: u64 = 200;
/// The bound on a criteria factor's combinations unless `max_combinations` says otherwise.
pub const DEFAULT_MAX_COMBINATIONS: u64 = 256;

/// Reads the experiment file's text (file `file`); every problem found, in
/// file order, on failure.
pub fn parse(file: FileId, text: &str) -> Result<ExperimentFile, Vec<Diagnostic>> {
    let raw: RawFile = match toml::from_str(text) {
        Ok(r) => r,
        Err(e) => {
            let span = e.span().map_or(Span::new(0, 0), Span::from);
            let message = e.message().trim().to_string();
            return Err(vec![Diagnostic::new(
                Code::E0901,
                file,
                span,
                format!("the experiment file: {message}"),
            )]);
        }
    };
    let mut out = Vec::new();
    let bad = |code, span, message: String| Diagnostic::new(code, file, span, message);
    let whole = Span::new(0, 0);
    let cell = match &raw.cell {
        Some(c) => (c.get_ref().clone(), sp(c)),
        None => {
            out.push(
                bad(Code::E0901, whole, "the experiment names no `cell`".into())
                    .help("add `cell = \"../line.cell.toml\"` (relative to the experiment file)"),
            );
            (String::new(), whole)
        }
    };
    let mut programs = Vec::new();
    let given = [
        raw.program.is_some(),
        raw.programs.is_some(),
        raw.synth.is_some(),
    ];
    if given.iter().filter(|g| **g).count() != 1 {
        out.push(
            bad(
                Code::E0901,
                whole,
                "the experiment needs exactly one of `program`, `programs` and `synth`".into(),
            )
            .help("`program = \"p.torpl\"`, `programs = [\"a.torpl\", \"b.torpl\"]`, or `synth = [\"scan\", \"nearest\", \"optimal\"]`"),
        );
    }
    if let Some(p) = &raw.program {
        programs.push(ProgramChoice::File {
            path: p.get_ref().clone(),
            span: sp(p),
        });
    }
    for list in [&raw.programs, &raw.synth].into_iter().flatten() {
        if list.get_ref().is_empty() {
            out.push(bad(
                Code::E0903,
                sp(list),
                "an empty list of programs".into(),
            ));
        }
    }
    if let Some(list) = &raw.programs {
        for p in list.get_ref() {
            programs.push(ProgramChoice::File {
                path: p.get_ref().clone(),
                span: sp(p),
            });
        }
    }
    if let Some(list) = &raw.synth {
        for p in list.get_ref() {
            let policy = match p.get_ref().as_str() {
                "scan" => Policy::Scan,
                "nearest" => Policy::Nearest,
                "optimal" => Policy::Optimal,
                other => {
                    out.push(bad(
                        Code::E0901,
                        sp(p),
                        format!("`{other}` is no synthesis policy: `scan`, `nearest` or `optimal`"),
                    ));
                    continue;
                }
            };
            programs.push(ProgramChoice::Synth {
                policy,
                span: sp(p),
            });
        }
    }
    let positive = |v: &Option<S<i64>>, what: &str, default: u64, out: &mut Vec<Diagnostic>| match v
    {
        None => default,
        Some(n) if *n.get_ref() >= 1 => *n.get_ref() as u64,
        Some(n) => {
            out.push(bad(
                Code::E0901,
                sp(n),
                format!("`{what}` must be at least 1"),
            ));
            default
        }
    };
    let details = positive(&raw.details, "details", DEFAULT_DETAILS, &mut out);
    let seed = match &raw.seed {
        None => crate::line::sample::DEFAULT_SEED,
        Some(s) if *s.get_ref() >= 0 => *s.get_ref() as u64,
        Some(s) => {
            out.push(bad(Code::E0901, sp(s), "`seed` must be 0 or more".into()));
            0
        }
    };
    let design = match raw.design.as_ref().map(|d| (d.get_ref().as_str(), sp(d))) {
        None | Some(("grid", _)) => {
            if let Some(s) = &raw.samples {
                out.push(bad(
                    Code::E0901,
                    sp(s),
                    "`samples` belongs to `design = \"latin-hypercube\"`".into(),
                ));
            }
            Design::Grid
        }
        Some(("latin-hypercube", span)) => match &raw.samples {
            None => {
                out.push(bad(
                    Code::E0901,
                    span,
                    "a Latin hypercube needs `samples`, its number of points".into(),
                ));
                Design::Grid
            }
            Some(_) => Design::LatinHypercube {
                samples: positive(&raw.samples, "samples", 1, &mut out),
            },
        },
        Some((other, span)) => {
            out.push(bad(
                Code::E0901,
                span,
                format!("`{other}` is no design: `grid` or `latin-hypercube`"),
            ));
            Design::Grid
        }
    };
    let parameters = raw
        .parameter
        .iter()
        .filter_map(|p| parameter(file, p, &mut out))
        .collect();
    let layouts = raw
        .layout
        .iter()
        .filter_map(|l| layout(file, l, &mut out))
        .collect();
    let criteria = raw.criteria.as_ref().map(|c| {
        let n = positive(
            &c.get_ref().max_combinations,
            "max_combinations",
            DEFAULT_MAX_COMBINATIONS,
            &mut out,
        );
        (n, sp(c))
    });
    let mut cost = (1.0, 0.0);
    if let Some(c) = &raw.cost {
        for (slot, v) in [
            (&mut cost.0, &c.get_ref().cycle_time),
            (&mut cost.1, &c.get_ref().energy),
        ] {
            if let Some(v) = v {
                if v.get_ref().is_finite() && *v.get_ref() >= 0.0 {
                    *slot = *v.get_ref();
                } else {
                    out.push(bad(
                        Code::E0901,
                        sp(v),
                        "a cost weight is a number, 0 or more".into(),
                    ));
                }
            }
        }
    }
    if !out.is_empty() {
        out.sort_by_key(|d| (d.loc.span.start, d.loc.span.end));
        return Err(out);
    }
    Ok(ExperimentFile {
        name: raw.name.map(|n| n.into_inner()),
        cell: cell.0,
        cell_span: cell.1,
        programs,
        details,
        seed,
        design,
        parameters,
        layouts,
        criteria,
        cost,
    })
}

fn parameter(
    file: FileId,
    p: &S<RawParameter>,
    out: &mut Vec<Diagnostic>,
) -> Option<ParameterSpec> {
    let span = sp(p);
    let r = p.get_ref();
    let bad = |span, message: String| Diagnostic::new(Code::E0903, file, span, message);
    let Some(key) = &r.key else {
        out.push(Diagnostic::new(
            Code::E0901,
            file,
            span,
            "a parameter needs a `key`, such as `device.A.tooling_time`",
        ));
        return None;
    };
    let finite = |v: &S<f64>, out: &mut Vec<Diagnostic>| {
        if v.get_ref().is_finite() {
            true
        } else {
            out.push(bad(sp(v), "a level must be a finite number".into()));
            false
        }
    };
    let (levels, range, log) = match (&r.values, &r.from, &r.to) {
        (Some(values), None, None) if r.step.is_none() && r.count.is_none() => {
            if values.get_ref().is_empty() {
                out.push(bad(sp(values), "an empty list of values".into()));
                return None;
            }
            if !values.get_ref().iter().all(|v| finite(v, out)) {
                return None;
            }
            if values.get_ref().len() > MAX_LEVELS {
                out.push(bad(sp(values), format!("more than {MAX_LEVELS} levels")));
                return None;
            }
            (
                values.get_ref().iter().map(|v| *v.get_ref()).collect(),
                None,
                false,
            )
        }
        (None, Some(from), Some(to)) => {
            if !finite(from, out) || !finite(to, out) {
                return None;
            }
            let (a, b) = (*from.get_ref(), *to.get_ref());
            let log = match r.spacing.as_ref().map(|s| (s.get_ref().as_str(), sp(s))) {
                None | Some(("linear", _)) => false,
                Some(("log", s)) => {
                    if a <= 0.0 || b <= 0.0 {
                        out.push(bad(
                            s,
                            "`log` spacing needs `from` and `to` greater than 0".into(),
                        ));
                        return None;
                    }
                    true
                }
                Some((other, s)) => {
                    out.push(Diagnostic::new(
                        Code::E0901,
                        file,
                        s,
                        format!("`{other}` is no spacing: `linear` or `log`"),
                    ));
                    return None;
                }
            };
            let levels = match (&r.step, &r.count) {
                (Some(step), None) if !log => {
                    let h = *step.get_ref();
                    if !h.is_finite() || h == 0.0 || (b - a) * h < 0.0 {
                        out.push(bad(
                            sp(step),
                            format!("a step of {h} never goes from {a} to {b}"),
                        ));
                        return None;
                    }
                    let n = ((b - a) / h + 1e-9).floor() + 1.0;
                    if n > MAX_LEVELS as f64 {
                        out.push(bad(
                            sp(step),
                            format!("{n} levels from {a} to {b}: more than {MAX_LEVELS}"),
                        ));
                        return None;
                    }
                    // n is whole and at most MAX_LEVELS.
                    (0..n as usize).map(|i| a + h * i as f64).collect()
                }
                (None, Some(count)) => {
                    let n = *count.get_ref();
                    if n < 1 || n as usize > MAX_LEVELS {
                        out.push(bad(
                            sp(count),
                            format!("`count` must be from 1 to {MAX_LEVELS}"),
                        ));
                        return None;
                    }
                    spaced(a, b, n as usize, log)
                }
                _ => {
                    out.push(Diagnostic::new(
                        Code::E0901,
                        file,
                        span,
                        if log {
                            "a `log` range gives its `count` of levels"
                        } else {
                            "a range gives exactly one of `step` and `count`"
                        },
                    ));
                    return None;
                }
            };
            (levels, Some((a, b)), log)
        }
        _ => {
            out.push(Diagnostic::new(
                Code::E0901,
                file,
                span,
                "a parameter gives either `values = [...]`, or `from` and `to` with a `step` or a `count`",
            ));
            return None;
        }
    };
    Some(ParameterSpec {
        key: key.get_ref().clone(),
        key_span: sp(key),
        levels,
        range,
        log,
        span,
    })
}

/// `n` levels from `a` to `b`, evenly spaced or (`log`) in geometric progression.
pub fn spaced(a: f64, b: f64, n: usize, log: bool) -> Vec<f64> {
    if n == 1 {
        return vec![a];
    }
    (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64;
            if i == n - 1 {
                b
            } else if log {
                a * (b / a).powf(t)
            } else {
                a + (b - a) * t
            }
        })
        .collect()
}

fn layout(file: FileId, l: &S<RawLayout>, out: &mut Vec<Diagnostic>) -> Option<LayoutSpec> {
    let span = sp(l);
    let r = l.get_ref();
    let shape_error = |out: &mut Vec<Diagnostic>, message: &str| {
        out.push(Diagnostic::new(
            Code::E0901,
            file,
            span,
            message.to_string(),
        ));
    };
    let Some(target) = &r.target else {
        shape_error(
            out,
            "a layout needs a `target`: `device.NAME`, `position.NAME`, `obstacle.NAME` or `robot.base`",
        );
        return None;
    };
    let finite3 = |p: &[[f64; 3]; 2]| p.iter().flatten().all(|x| x.is_finite());
    let steps_bad = |s: &S<RawSteps>, out: &mut Vec<Diagnostic>| {
        out.push(Diagnostic::new(
            Code::E0903,
            file,
            sp(s),
            format!("a layout's steps are whole numbers from 1 to {MAX_LEVELS}"),
        ));
    };
    let ok = |n: i64| (1..=MAX_LEVELS as i64).contains(&n);
    let shape = match (&r.bounds, &r.line, &r.steps) {
        (Some(b), None, Some(s)) => {
            let steps = match s.get_ref() {
                RawSteps::Three(n) if n.iter().all(|n| ok(*n)) => n.map(|n| n as usize),
                _ => {
                    steps_bad(s, out);
                    return None;
                }
            };
            let [min, max] = *b.get_ref();
            if !finite3(b.get_ref()) || (0..3).any(|k| min[k] > max[k]) {
                out.push(Diagnostic::new(
                    Code::E0903,
                    file,
                    sp(b),
                    "a box is `[[min x, min y, min z], [max x, max y, max z]]`, finite, min <= max",
                ));
                return None;
            }
            LayoutShape::Box { min, max, steps }
        }
        (None, Some(line), Some(s)) => {
            let steps = match s.get_ref() {
                RawSteps::One(n) if ok(*n) => *n as usize,
                _ => {
                    steps_bad(s, out);
                    return None;
                }
            };
            if !finite3(line.get_ref()) {
                out.push(Diagnostic::new(
                    Code::E0903,
                    file,
                    sp(line),
                    "a line's ends must be finite",
                ));
                return None;
            }
            let [from, to] = *line.get_ref();
            LayoutShape::Line { from, to, steps }
        }
        _ => {
            shape_error(
                out,
                "a layout gives a `box = [[..], [..]]` with `steps = [nx, ny, nz]`, or a `line = [[..], [..]]` with `steps = n`",
            );
            return None;
        }
    };
    Some(LayoutSpec {
        target: target.get_ref().clone(),
        target_span: sp(target),
        shape,
        span,
    })
}
