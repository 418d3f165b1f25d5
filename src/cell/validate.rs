//! Validation of the raw cell file ([`super::raw`]) into the typed [`Cell`]:
//! every missing key, value out of range, duplicate or unknown name, line-order
//! and robot-shape problem, all of them in one pass.
//!
//! [`validate`] walks the whole file even past a bad value, so that every
//! problem is reported in one pass; where a value is missing or wrong it fills
//! in 0 or an empty name to keep going. [`super::parse`] returns the cell only
//! when no diagnostic was reported, so those fillers never reach a caller. Checks that relate several values (min <= max,
//! names that refer to others) are made only when each value is valid, so
//! that one mistake gives one diagnostic.

use super::dist::Dist;
use super::raw::{self, Misspelt, Parsed, RawBody, RawDuration, S, list, sp};
use super::{
    Body, Breakdown, Cell, CellSpans, Criterion, Delay, Delays, Device, DeviceKind, Joint, Link,
    MAX_BODIES, MAX_DEVICES, MAX_DIAGNOSTICS, MAX_EMPIRICAL, MAX_JOINT_STEPS, MAX_JOINTS,
    MAX_METRES, MAX_OBSTACLES, MAX_OVERRIDES, MAX_PARTS, MAX_POSITIONS, MAX_VERTICES, Motion,
    Motor, MoveOverride, Obstacle, Part, Pose, Position, Robot, Shape, StartMode,
};
use crate::diag::{Code, Diagnostic, FileId, Span, did_you_mean};
use std::collections::HashMap;

/// A duration's nominal value and its distribution, if it varies.
type Timed = (f64, Option<Dist>);

/// The delay keys of a device or of `[robot]`, in the order of
/// [`Delays::all`]; `None` where a key is not given (or is wrong).
type GivenDelays = [Option<Delay>; 5];

/// The delay keys, in the order of [`Delays::all`].
const DELAY_KEYS: [&str; 5] = [
    "signal_latency",
    "start_latency",
    "grip_time",
    "release_time",
    "confirm_time",
];

/// The delays of a table (a device's or the robot's), each a duration of 0 s
/// or more. `kind`: the device's, when the table is a device's and its kind
/// is known; the latencies (the first two keys) belong to machines only.
fn given_delays(
    v: &mut V,
    keys: [&Option<S<RawDuration>>; 5],
    what: &str,
    kind: Option<DeviceKind>,
) -> GivenDelays {
    let mut out: GivenDelays = Default::default();
    for (i, (key, raw)) in DELAY_KEYS.iter().zip(keys).enumerate() {
        let Some(raw) = raw else { continue };
        match kind {
            Some(k @ (DeviceKind::Feeder | DeviceKind::Output)) if i < 2 => {
                let d = v
                    .diag(
                        Code::E0803,
                        sp(raw),
                        format!("{what} is the {}: it has no `{key}`", k.as_str()),
                    )
                    .help(
                        "only machines are started and signal READY; remove this line \
                         (a latency under [robot] applies to the machines alone)",
                    );
                v.push(d);
            }
            _ => {
                out[i] = v
                    .duration(raw, key, what, Range::NonNegative)
                    .map(|(seconds, dist)| Delay { seconds, dist });
            }
        }
    }
    out
}

/// A device's delays: its own, else the robot's `defaults`; the feeder and
/// the output have no latencies.
fn resolve_delays(own: GivenDelays, defaults: &Delays, kind: DeviceKind) -> Delays {
    let [signal, start, grip, release, confirm] = own;
    let machine = kind == DeviceKind::Machine;
    let latency = |own: Option<Delay>, default: &Delay| match (own, machine) {
        (Some(d), _) => d,
        (None, true) => default.clone(),
        (None, false) => Delay::default(),
    };
    Delays {
        signal_latency: latency(signal, &defaults.signal_latency),
        start_latency: latency(start, &defaults.start_latency),
        grip_time: grip.unwrap_or_else(|| defaults.grip_time.clone()),
        release_time: release.unwrap_or_else(|| defaults.release_time.clone()),
        confirm_time: confirm.unwrap_or_else(|| defaults.confirm_time.clone()),
    }
}

/// The range a number must lie in; every number must also be finite.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Range {
    Any,
    Positive,
    NonNegative,
    Fraction,
    /// A coordinate in metres: within ±[`MAX_METRES`].
    Coordinate,
    /// A length in metres: greater than 0, at most [`MAX_METRES`].
    Length,
    /// A length in metres that may be 0.
    LengthOrZero,
    /// A search weight: from 1 to [`crate::cell::MAX_SEARCH_WEIGHT`].
    Weight,
}

impl Range {
    fn holds(self, x: f64) -> bool {
        x.is_finite()
            && match self {
                Range::Any => true,
                Range::Positive => x > 0.0,
                Range::NonNegative => x >= 0.0,
                Range::Fraction => (0.0..=1.0).contains(&x),
                Range::Coordinate => x.abs() <= MAX_METRES,
                Range::Length => x > 0.0 && x <= MAX_METRES,
                Range::LengthOrZero => (0.0..=MAX_METRES).contains(&x),
                Range::Weight => (1.0..=crate::cell::MAX_SEARCH_WEIGHT).contains(&x),
            }
    }

    fn words(self) -> &'static str {
        match self {
            Range::Any => "a finite number",
            Range::Positive => "greater than 0",
            Range::NonNegative => "0 or more",
            Range::Fraction => "between 0 and 1",
            Range::Coordinate => "within ±100 m of the robot's base (a workcell is not that large)",
            Range::Length => "greater than 0 and at most 100 m",
            Range::LengthOrZero => "between 0 and 100 m",
            Range::Weight => "between 1 (the shortest path) and 10",
        }
    }
}

/// A radian value larger than this is more than a turn: likely degrees
/// given to a radian key.
const FULL_TURN: f64 = std::f64::consts::TAU + 1e-9;

/// The validator's state: where to report, and what the key check found.
struct V<'a> {
    file: FileId,
    text: &'a str,
    root: Span,
    misspelt: &'a [Misspelt],
    /// Keys missing at the top level, reported together at the end.
    top_missing: Vec<String>,
    out: &'a mut Vec<Diagnostic>,
}

/// A name of the shared namespace of devices, positions and obstacles.
struct Defined {
    span: Span,
    kind: &'static str,
}

impl V<'_> {
    fn diag(&self, code: Code, span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic::new(code, self.file, span, message)
    }

    fn push(&mut self, d: Diagnostic) {
        self.out.push(d);
    }

    /// The source text of a span, to quote a value as the user wrote it.
    fn src(&self, span: Span) -> &str {
        let s = self.text.get(span.range()).unwrap_or("");
        if s.len() > 60 { "this value" } else { s }
    }

    /// The span to report a missing key of a table at: the table's header, or
    /// the file's start for the top level.
    fn table_at(&self, table: Span) -> Span {
        if table == self.root {
            Span::new(0, 0)
        } else {
            table
        }
    }

    /// Reports that `key` is missing from the table at `table`, unless a
    /// misspelling of it was reported there already.
    fn missing(&mut self, table: Span, keys: &[&str], what: &str) {
        if self
            .misspelt
            .iter()
            .any(|m| m.table == table && keys.contains(&m.key))
        {
            return;
        }
        if table == self.root {
            self.top_missing.extend(keys.iter().map(|k| k.to_string()));
            return;
        }
        let key = or_list(keys);
        let d = self.diag(
            Code::E0804,
            self.table_at(table),
            format!("{what} has no {key}"),
        );
        self.push(d);
    }

    fn required<'r, T>(
        &mut self,
        v: &'r Option<S<T>>,
        table: Span,
        key: &str,
        what: &str,
    ) -> Option<&'r S<T>> {
        if v.is_none() {
            self.missing(table, &[key], what);
        }
        v.as_ref()
    }

    fn number(&mut self, v: &S<f64>, key: &str, what: &str, range: Range) -> Option<f64> {
        self.number_at(*v.get_ref(), sp(v), key, what, range)
    }

    /// The number `x` written at `span`.
    fn number_at(
        &mut self,
        x: f64,
        span: Span,
        key: &str,
        what: &str,
        range: Range,
    ) -> Option<f64> {
        if range.holds(x) {
            return Some(x);
        }
        let must = if x.is_finite() {
            range.words()
        } else {
            "a finite number"
        };
        let d = self.diag(
            Code::E0803,
            span,
            format!("`{key}` of {what} must be {must}, not {}", self.src(span)),
        );
        self.push(d);
        None
    }

    /// A duration: a number of seconds in `range`, or a distribution (its
    /// parameters checked, its nominal value in `range`). The nominal value,
    /// and the distribution if one is given; `None` if a problem was reported.
    fn duration(
        &mut self,
        v: &S<RawDuration>,
        key: &str,
        what: &str,
        range: Range,
    ) -> Option<(f64, Option<Dist>)> {
        match v.get_ref() {
            RawDuration::Seconds(x) => self
                .number_at(*x, sp(v), key, what, range)
                .map(|x| (x, None)),
            RawDuration::Dist(d) => {
                let dist = self.dist(d, sp(v), key, what)?;
                let nominal = dist.nominal();
                if range.holds(nominal) {
                    return Some((nominal, Some(dist)));
                }
                let d = self.diag(
                    Code::E0813,
                    sp(v),
                    format!(
                        "`{key}` of {what} must be {}, but its distribution's mean is {nominal}",
                        range.words()
                    ),
                );
                self.push(d);
                None
            }
        }
    }

    /// A required duration.
    fn req_duration(
        &mut self,
        v: &Option<S<RawDuration>>,
        table: Span,
        key: &str,
        what: &str,
        range: Range,
    ) -> Option<(f64, Option<Dist>)> {
        let v = self.required(v, table, key, what)?;
        self.duration(v, key, what, range)
    }

    /// The distribution of `key` of `what`, from its table at `table`.
    fn dist(&mut self, d: &raw::RawDist, table: Span, key: &str, what: &str) -> Option<Dist> {
        let of = format!("the distribution of `{key}` of {what}");
        let Some(name) = &d.dist else {
            // A misspelt `dist` was reported as such already.
            if self
                .misspelt
                .iter()
                .any(|m| m.table == table && m.key == "dist")
            {
                return None;
            }
            let diag = self
                .diag(Code::E0804, table, format!("{of} has no `dist`"))
                .note(format!("`dist` is one of {}", alternatives(&Dist::NAMES)));
            self.push(diag);
            return None;
        };
        let given = name.get_ref().as_str();
        let Some(&kind) = Dist::NAMES.iter().find(|n| **n == given) else {
            let mut diag = self
                .diag(
                    Code::E0812,
                    sp(name),
                    format!("{of} is \"{given}\", which is no distribution torpl knows"),
                )
                .note(format!("`dist` is one of {}", alternatives(&Dist::NAMES)));
            if let Some(s) = did_you_mean(given, Dist::NAMES.iter().copied()) {
                diag = diag.help(format!("did you mean \"{s}\"?"));
            }
            self.push(diag);
            return None;
        };
        let (required, optional): (&[&str], &[&str]) = match kind {
            "normal" => (&["mean", "sd"], &["min", "max"]),
            "uniform" => (&["min", "max"], &[]),
            "triangular" => (&["min", "mode", "max"], &[]),
            "lognormal" => (&["mean", "sd"], &[]),
            "exponential" => (&["mean"], &[]),
            _ => (&["values"], &[]),
        };
        let params: [(&str, Option<Span>); 6] = [
            ("mean", d.mean.as_ref().map(sp)),
            ("sd", d.sd.as_ref().map(sp)),
            ("min", d.min.as_ref().map(sp)),
            ("mode", d.mode.as_ref().map(sp)),
            ("max", d.max.as_ref().map(sp)),
            ("values", d.values.as_ref().map(sp)),
        ];
        let mut ok = true;
        for (param, span) in params {
            let wanted = required.contains(&param) || optional.contains(&param);
            match span {
                Some(span) if !wanted => {
                    let mut all: Vec<&str> = required.to_vec();
                    all.extend_from_slice(optional);
                    let diag = self
                        .diag(
                            Code::E0813,
                            span,
                            format!("a {kind} distribution has no `{param}`"),
                        )
                        .note(format!("a {kind} distribution takes {}", list(&all)));
                    self.push(diag);
                    ok = false;
                }
                None if required.contains(&param) => {
                    self.missing(table, &[param], &of);
                    ok = false;
                }
                _ => {}
            }
        }
        // Each number finite and in its range.
        let mut num = |v: &Option<S<f64>>, param: &str, positive: bool| -> Option<f64> {
            let v = v.as_ref()?;
            let x = *v.get_ref();
            let fine = x.is_finite() && if positive { x > 0.0 } else { x >= 0.0 };
            if !fine {
                let must = if !x.is_finite() {
                    "a finite number"
                } else if positive {
                    "greater than 0"
                } else {
                    "0 or more"
                };
                let diag = self.diag(
                    Code::E0813,
                    sp(v),
                    format!("`{param}` of {of} must be {must}, not {}", self.src(sp(v))),
                );
                self.push(diag);
                ok = false;
                return None;
            }
            Some(x)
        };
        let positive_mean = matches!(kind, "lognormal" | "exponential");
        let mean = num(&d.mean, "mean", positive_mean);
        let sd = num(&d.sd, "sd", false);
        let min = num(&d.min, "min", false);
        let mode = num(&d.mode, "mode", false);
        let max = num(&d.max, "max", false);
        let values = match &d.values {
            None => None,
            Some(list) if list.get_ref().is_empty() => {
                let diag = self
                    .diag(Code::E0815, sp(list), format!("{of} lists no durations"))
                    .help("list the observed durations, e.g. `values = [598, 604, 611]`");
                self.push(diag);
                ok = false;
                None
            }
            Some(list) if !self.within(list, MAX_EMPIRICAL, "observed durations") => {
                ok = false;
                None
            }
            Some(list) => {
                let mut values = Vec::with_capacity(list.get_ref().len());
                for x in list.get_ref() {
                    let y = *x.get_ref();
                    if y.is_finite() && y >= 0.0 {
                        values.push(y);
                    } else {
                        let must = if y.is_finite() {
                            "0 or more"
                        } else {
                            "a finite number"
                        };
                        let diag = self.diag(
                            Code::E0813,
                            sp(x),
                            format!(
                                "each duration of {of} must be {must}, not {}",
                                self.src(sp(x))
                            ),
                        );
                        self.push(diag);
                        ok = false;
                    }
                }
                Some(values)
            }
        };
        if !ok {
            return None;
        }
        // Order: only among values that are each valid (one mistake, one diagnostic).
        let span_of = |v: &Option<S<f64>>| v.as_ref().map_or(table, sp);
        let order = |v: &mut Self, lo: (&str, f64, Span), hi: (&str, f64, Span)| -> bool {
            if lo.1 <= hi.1 {
                return true;
            }
            let diag = v
                .diag(
                    Code::E0814,
                    hi.2,
                    format!(
                        "`{}` of {of} is {}, below its `{}` of {}",
                        hi.0, hi.1, lo.0, lo.1
                    ),
                )
                .label(lo.2, format!("`{}` is {}", lo.0, lo.1));
            v.push(diag);
            false
        };
        // `required` holds each of these for its kind, and `ok` says each was given and valid.
        match (kind, mean, sd, min, mode, max, values) {
            ("normal", Some(mean), Some(sd), min, _, max, _) => {
                let lo = min.unwrap_or(0.0);
                let lo_span = span_of(&d.min);
                let mut fine = order(self, ("min", lo, lo_span), ("mean", mean, span_of(&d.mean)));
                if let Some(hi) = max {
                    fine &= order(
                        self,
                        ("mean", mean, span_of(&d.mean)),
                        ("max", hi, span_of(&d.max)),
                    );
                    if fine && hi > lo && hi - lo < sd / 10.0 {
                        let diag = self
                            .diag(
                                Code::E0814,
                                span_of(&d.max),
                                format!(
                                    "{of} keeps only [{lo}, {hi}], less than a tenth of its sd of {sd}"
                                ),
                            )
                            .help("so narrow a window is nearly uniform: write `dist = \"uniform\"`");
                        self.push(diag);
                        fine = false;
                    }
                }
                fine.then_some(Dist::Normal {
                    mean,
                    sd,
                    min: lo,
                    max,
                })
            }
            ("uniform", _, _, Some(min), _, Some(max), _) => order(
                self,
                ("min", min, span_of(&d.min)),
                ("max", max, span_of(&d.max)),
            )
            .then_some(Dist::Uniform { min, max }),
            ("triangular", _, _, Some(min), Some(mode), Some(max), _) => {
                let fine = order(
                    self,
                    ("min", min, span_of(&d.min)),
                    ("mode", mode, span_of(&d.mode)),
                ) && order(
                    self,
                    ("mode", mode, span_of(&d.mode)),
                    ("max", max, span_of(&d.max)),
                );
                fine.then_some(Dist::Triangular { min, mode, max })
            }
            ("lognormal", Some(mean), Some(sd), ..) => Some(Dist::Lognormal { mean, sd }),
            ("exponential", Some(mean), ..) => Some(Dist::Exponential { mean }),
            ("empirical", .., Some(values)) => Some(Dist::Empirical { values }),
            _ => None,
        }
    }

    /// A required number.
    fn req_number(
        &mut self,
        v: &Option<S<f64>>,
        table: Span,
        key: &str,
        what: &str,
        range: Range,
    ) -> Option<f64> {
        let v = self.required(v, table, key, what)?;
        self.number(v, key, what, range)
    }

    /// An optional number with its default.
    fn opt_number(
        &mut self,
        v: &Option<S<f64>>,
        default: f64,
        key: &str,
        what: &str,
        range: Range,
    ) -> Option<f64> {
        match v {
            Some(v) => self.number(v, key, what, range),
            None => Some(default),
        }
    }

    fn vec3(&mut self, v: &S<[f64; 3]>, key: &str, what: &str, range: Range) -> Option<[f64; 3]> {
        let x = *v.get_ref();
        if x.iter().all(|c| range.holds(*c)) {
            return Some(x);
        }
        let must = if x.iter().all(|c| c.is_finite()) {
            range.words()
        } else {
            "a finite number"
        };
        let d = self.diag(
            Code::E0803,
            sp(v),
            format!(
                "every component of `{key}` of {what} must be {must}, not {}",
                self.src(sp(v))
            ),
        );
        self.push(d);
        None
    }

    fn opt_vec3(&mut self, v: &Option<S<[f64; 3]>>, key: &str, what: &str) -> Option<[f64; 3]> {
        match v {
            Some(v) => self.vec3(v, key, what, Range::Coordinate),
            None => Some([0.0; 3]),
        }
    }

    /// A name: not empty, no control characters (TORPL names are on one line).
    fn name(&mut self, v: &Option<S<String>>, table: Span, what: &str) -> Option<(String, Span)> {
        let v = self.required(v, table, "name", what)?;
        let name = v.get_ref();
        let problem = if name.is_empty() {
            Some("a name cannot be empty")
        } else if name.chars().any(char::is_control) {
            Some("a name cannot hold control characters such as line breaks or tabs")
        } else {
            None
        };
        match problem {
            None => Some((name.clone(), sp(v))),
            Some(p) => {
                let d = self.diag(Code::E0803, sp(v), format!("invalid name for {what}: {p}"));
                self.push(d);
                None
            }
        }
    }

    /// A word out of a fixed set.
    fn word<T: Copy>(
        &mut self,
        v: &S<String>,
        key: &str,
        what: &str,
        words: &[(&'static str, T)],
    ) -> Option<T> {
        let given = v.get_ref().as_str();
        if let Some((_, t)) = words.iter().find(|(w, _)| *w == given) {
            return Some(*t);
        }
        let names: Vec<&str> = words.iter().map(|(w, _)| *w).collect();
        let mut d = self
            .diag(
                Code::E0803,
                sp(v),
                format!("`{key}` of {what} cannot be \"{given}\""),
            )
            .note(format!("`{key}` is one of {}", alternatives(&names)));
        if let Some(s) = did_you_mean(given, names.iter().copied()) {
            d = d.help(format!("did you mean \"{s}\"?"));
        }
        self.push(d);
        None
    }

    /// A value given in radians (`key`) or in degrees (`key_deg`), at most one of
    /// them. `None`: an error was reported; `Some(None)`: neither was given.
    fn angle(
        &mut self,
        rad: &Option<S<f64>>,
        deg: &Option<S<f64>>,
        key: &str,
        what: &str,
        range: Range,
    ) -> Option<Option<(f64, Span)>> {
        let deg_key = format!("{key}_deg");
        match (rad, deg) {
            (None, None) => Some(None),
            (Some(r), None) => {
                let x = self.number(r, key, what, range)?;
                // A rate (rad/s) may well exceed a turn; an angle hardly.
                if !key.ends_with("velocity_max") {
                    self.more_than_a_turn(&[x], sp(r), key, what);
                }
                Some(Some((x, sp(r))))
            }
            (None, Some(d)) => Some(Some((
                self.number(d, &deg_key, what, range)?.to_radians(),
                sp(d),
            ))),
            (Some(r), Some(d)) => {
                let (second, (first, first_key)) = if sp(r).start > sp(d).start {
                    (sp(r), (sp(d), deg_key.as_str()))
                } else {
                    (sp(d), (sp(r), key))
                };
                let diag = self
                    .diag(
                        Code::E0803,
                        second,
                        format!("{what} gives both `{key}` and `{key}_deg`"),
                    )
                    .label(first, format!("`{first_key}` is given here"))
                    .help(format!(
                        "keep one of them: `{key}` is in radians, `{key}_deg` in degrees"
                    ));
                self.push(diag);
                None
            }
        }
    }

    /// W0012 when a radian key holds a value of more than a turn: degrees,
    /// most likely, given to the key in radians.
    fn more_than_a_turn(&mut self, values: &[f64], span: Span, key: &str, what: &str) {
        if let Some(x) = values.iter().copied().find(|x| x.abs() > FULL_TURN) {
            let d = self
                .diag(
                    Code::W0012,
                    span,
                    format!(
                        "`{key}` of {what} is in radians: {x} rad is {:.1} turns",
                        x.abs() / std::f64::consts::TAU
                    ),
                )
                .help(format!(
                    "if this is in degrees, write `{key}_deg = {}`",
                    self.src(span)
                ));
            self.push(d);
        }
    }

    /// Checks a list's length against its limit; `false` if it is too long (and
    /// its items are then not checked, to bound the work).
    fn within<T>(&mut self, list: &S<Vec<T>>, limit: usize, what: &str) -> bool {
        let n = list.get_ref().len();
        if n <= limit {
            return true;
        }
        let d = self.diag(
            Code::E0809,
            sp(list),
            format!("{n} {what}; a cell file holds at most {limit}"),
        );
        self.push(d);
        false
    }
}

/// `a`, `b` or `c`
fn or_list(items: &[&str]) -> String {
    let quoted: Vec<String> = items.iter().map(|i| format!("`{i}`")).collect();
    match quoted.as_slice() {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

/// "a", "b" or "c"
fn alternatives(items: &[&str]) -> String {
    let quoted: Vec<String> = items.iter().map(|i| format!("\"{i}\"")).collect();
    match quoted.as_slice() {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

fn ordinal_what(kind: &str, i: usize, name: Option<&(String, Span)>) -> String {
    match name {
        Some((n, _)) => format!("{kind} `{n}`"),
        None => format!("{kind} {}", i + 1),
    }
}

/// Validates the raw cell. See the module documentation: the result is only
/// meaningful if no diagnostic was reported.
pub(super) fn validate(
    file: FileId,
    text: &str,
    parsed: Parsed,
    out: &mut Vec<Diagnostic>,
) -> Cell {
    let Parsed {
        cell: raw,
        root,
        misspelt,
    } = parsed;
    let mut v = V {
        file,
        text,
        root,
        misspelt: &misspelt,
        top_missing: Vec::new(),
        out,
    };
    let mut spans = CellSpans::default();
    let mut names: HashMap<String, Defined> = HashMap::new();

    // `description` is free text: serde has checked that it is a string.
    let name = v
        .name(&raw.name, root, "the cell")
        .map(|(n, _)| n)
        .unwrap_or_default();

    let parts = parts(&mut v, &raw, root, &mut spans);
    let devices = devices(&mut v, &raw, root, &mut spans, &mut names);
    let positions = positions(&mut v, &raw, &mut spans, &mut names);
    let obstacles = obstacles(&mut v, &raw, &mut spans, &mut names);

    let position_names: Vec<&str> = devices
        .iter()
        .map(|d| d.0.name.as_str())
        .chain(positions.iter().map(|p| p.name.as_str()))
        .filter(|n| !n.is_empty())
        .collect();
    // A name is known if it is a device or a position, or if its definition was
    // itself wrong (then it has been reported already).
    let all_known = position_names.len() == devices.len() + positions.len();

    let robot = robot(&mut v, &raw, root, &mut spans, &position_names, all_known);
    let motion = motion(&mut v, &raw, &mut spans, &position_names, all_known);

    if !v.top_missing.is_empty() {
        let keys: Vec<&str> = v.top_missing.iter().map(String::as_str).collect();
        let d = v
            .diag(
                Code::E0804,
                Span::new(0, 0),
                format!("the cell file has no {}", or_list(&keys)),
            )
            .note(
                "a cell file needs a `name`, at least one [[part]], its [[device]]s in line \
                 order and a [robot] table",
            );
        v.push(d);
    }

    // Resolve the per-device pickup and place times and delays against the
    // robot's.
    let devices = devices
        .into_iter()
        .map(|(mut d, pickup, place, delays)| {
            (d.pickup_time, d.pickup_dist) =
                pickup.unwrap_or((robot.pickup_time, robot.pickup_dist.clone()));
            (d.place_time, d.place_dist) =
                place.unwrap_or((robot.place_time, robot.place_dist.clone()));
            d.delays = resolve_delays(delays, &robot.delays, d.kind);
            d
        })
        .collect();

    Cell {
        name,
        devices,
        positions,
        obstacles,
        parts,
        robot,
        motion,
        spans,
        warnings: Vec::new(),
    }
}

fn parts(v: &mut V, raw: &raw::RawCell, root: Span, spans: &mut CellSpans) -> Vec<Part> {
    let Some(list) = &raw.part else {
        v.missing(root, &["part"], "the cell");
        return Vec::new();
    };
    if list.get_ref().is_empty() {
        let d = v.diag(
            Code::E0803,
            sp(list),
            "the cell needs at least one part type ([[part]])",
        );
        v.push(d);
    }
    if !v.within(list, MAX_PARTS, "part types") {
        return Vec::new();
    }
    let mut seen: HashMap<String, Span> = HashMap::new();
    let mut parts = Vec::new();
    for (i, p) in list.get_ref().iter().enumerate() {
        let table = sp(p);
        let p = p.get_ref();
        let name = v.name(&p.name, table, &format!("part {}", i + 1));
        let what = ordinal_what("part", i, name.as_ref());
        let mass = v.req_number(&p.mass, table, "mass", &what, Range::NonNegative);
        let size = v
            .required(&p.size, table, "size", &what)
            .and_then(|s| v.vec3(s, "size", &what, Range::Length));
        if let Some((n, span)) = &name {
            if let Some(first) = seen.get(n) {
                let d = v
                    .diag(
                        Code::E0805,
                        *span,
                        format!("a part type named `{n}` is already defined"),
                    )
                    .label(*first, "first defined here");
                v.push(d);
            } else {
                seen.insert(n.clone(), *span);
            }
        }
        spans.parts.push(name.as_ref().map_or(table, |(_, s)| *s));
        parts.push(Part {
            name: name.map(|(n, _)| n).unwrap_or_default(),
            mass: mass.unwrap_or(0.0),
            size: size.unwrap_or([0.0; 3]),
        });
    }
    parts
}

/// Records a name of the namespace shared by devices, positions and obstacles.
fn define(
    v: &mut V,
    names: &mut HashMap<String, Defined>,
    name: &str,
    span: Span,
    kind: &'static str,
) {
    if let Some(first) = names.get(name) {
        let d = v
            .diag(
                Code::E0805,
                span,
                format!(
                    "the name `{name}` is already taken by {} {}",
                    article(first.kind),
                    first.kind
                ),
            )
            .label(
                first.span,
                format!("{} `{name}` is defined here", first.kind),
            )
            .note("devices, positions and obstacles share one set of names");
        v.push(d);
    } else {
        names.insert(name.to_string(), Defined { span, kind });
    }
}

fn article(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    }
}

/// The devices, each with its own pickup and place times if it overrides the
/// robot's.
fn devices(
    v: &mut V,
    raw: &raw::RawCell,
    root: Span,
    spans: &mut CellSpans,
    names: &mut HashMap<String, Defined>,
) -> Vec<(Device, Option<Timed>, Option<Timed>, GivenDelays)> {
    let Some(list) = &raw.device else {
        v.missing(root, &["device"], "the cell");
        return Vec::new();
    };
    if !v.within(list, MAX_DEVICES, "devices") {
        return Vec::new();
    }
    let kinds = [
        ("feeder", DeviceKind::Feeder),
        ("machine", DeviceKind::Machine),
        ("output", DeviceKind::Output),
    ];
    let starts = [("place", StartMode::Place), ("signal", StartMode::Signal)];
    let mut devices = Vec::new();
    // Each device's kind and name span, for the line-order check; `None` if a
    // kind is wrong, and then the order is not checked.
    let mut order: Option<Vec<(DeviceKind, Span)>> = Some(Vec::new());
    for (i, d) in list.get_ref().iter().enumerate() {
        let table = sp(d);
        let d = d.get_ref();
        let name = v.name(&d.name, table, &format!("device {}", i + 1));
        let what = ordinal_what("device", i, name.as_ref());
        let kind = v
            .required(&d.kind, table, "kind", &what)
            .and_then(|k| v.word(k, "kind", &what, &kinds));
        let position = v
            .required(&d.position, table, "position", &what)
            .and_then(|p| v.vec3(p, "position", &what, Range::Coordinate));
        let tooling_time = match (kind, &d.tooling_time) {
            (Some(DeviceKind::Machine), t) => {
                v.req_duration(t, table, "tooling_time", &what, Range::Positive)
            }
            (Some(k), Some(t)) => {
                let diag = v
                    .diag(
                        Code::E0803,
                        sp(t),
                        format!("{what} is the {}: it has no `tooling_time`", k.as_str()),
                    )
                    .help("only machines have a tooling time; remove this line");
                v.push(diag);
                None
            }
            (_, _) => Some((0.0, None)),
        };
        let start = match (kind, &d.start) {
            (_, None) => Some(StartMode::Place),
            (Some(DeviceKind::Machine) | None, Some(s)) => v.word(s, "start", &what, &starts),
            (Some(k), Some(s)) => {
                let diag = v
                    .diag(
                        Code::E0803,
                        sp(s),
                        format!("{what} is the {}: it has no `start`", k.as_str()),
                    )
                    .help("only machines are started; remove this line");
                v.push(diag);
                None
            }
        };
        let failure = match (kind, &d.failure) {
            (_, None) | (None, Some(_)) => None,
            (Some(DeviceKind::Machine), Some(f)) => breakdown(v, f, &what),
            (Some(k), Some(f)) => {
                let diag = v
                    .diag(
                        Code::E0803,
                        sp(f),
                        format!("{what} is the {}: it has no `failure`", k.as_str()),
                    )
                    .help("only machines break down; remove this line");
                v.push(diag);
                None
            }
        };
        let pickup = d
            .pickup_time
            .as_ref()
            .map(|t| v.duration(t, "pickup_time", &what, Range::NonNegative));
        let place = d
            .place_time
            .as_ref()
            .map(|t| v.duration(t, "place_time", &what, Range::NonNegative));
        let delays = given_delays(
            v,
            [
                &d.signal_latency,
                &d.start_latency,
                &d.grip_time,
                &d.release_time,
                &d.confirm_time,
            ],
            &what,
            kind,
        );
        let (bodies, body_spans) = bodies(v, &d.body, &what, false, table);

        let name_span = name.as_ref().map_or(table, |(_, s)| *s);
        if let Some((n, span)) = &name {
            define(v, names, n, *span, "device");
        }
        match (&mut order, kind) {
            (Some(o), Some(k)) => o.push((k, name_span)),
            _ => order = None,
        }
        spans.devices.push(name_span);
        spans.device_bodies.push(body_spans);
        spans
            .device_positions
            .push(d.position.as_ref().map_or(table, sp));
        devices.push((
            Device {
                name: name.map(|(n, _)| n).unwrap_or_default(),
                kind: kind.unwrap_or(DeviceKind::Machine),
                position: position.unwrap_or([0.0; 3]),
                tooling_time: tooling_time.as_ref().map_or(0.0, |t| t.0),
                pickup_time: 0.0,
                place_time: 0.0,
                tooling_dist: tooling_time.and_then(|t| t.1),
                pickup_dist: None,
                place_dist: None,
                failure,
                start: start.unwrap_or_default(),
                delays: Delays::default(),
                bodies,
            },
            pickup.flatten(),
            place.flatten(),
            delays,
        ));
    }
    if let Some(order) = order {
        line_order(v, &order, sp(list), &devices);
    }
    devices
}

/// A machine's `failure` table.
fn breakdown(v: &mut V, f: &S<raw::RawFailure>, what: &str) -> Option<Breakdown> {
    let table = sp(f);
    let f = f.get_ref();
    let of = format!("the failure of {what}");
    let mtbf = v.req_duration(&f.mtbf, table, "mtbf", &of, Range::Positive);
    let mttr = v.req_duration(&f.mttr, table, "mttr", &of, Range::NonNegative);
    let ((mtbf, ttf), (mttr, repair)) = (mtbf?, mttr?);
    Some(Breakdown {
        mtbf,
        // A mean time between failures alone: exponential, the memoryless law.
        time_to_failure: ttf.unwrap_or(Dist::Exponential { mean: mtbf }),
        mttr,
        repair,
    })
}

/// One feeder first, one output last, machines between.
fn line_order(
    v: &mut V,
    order: &[(DeviceKind, Span)],
    list: Span,
    devices: &[(Device, Option<Timed>, Option<Timed>, GivenDelays)],
) {
    let name = |i: usize| devices[i].0.name.as_str();
    for (kind, end) in [
        (DeviceKind::Feeder, 0usize),
        (DeviceKind::Output, order.len().saturating_sub(1)),
    ] {
        let word = kind.as_str();
        let at: Vec<usize> = order
            .iter()
            .enumerate()
            .filter(|(_, (k, _))| *k == kind)
            .map(|(i, _)| i)
            .collect();
        if at.is_empty() {
            let place = if kind == DeviceKind::Feeder {
                "first"
            } else {
                "last"
            };
            let d = v
                .diag(Code::E0806, list, format!("the line has no {word}"))
                .note(format!(
                    "a line is one feeder, then its machines, then one output; the {place} \
                     device must have `kind = \"{word}\"`"
                ));
            v.push(d);
            continue;
        }
        // The device taken for the line's feeder (output): the one at the
        // line's start (end) if there is one, else the first in the file.
        let primary = if order[end].0 == kind { end } else { at[0] };
        for &other in at.iter().filter(|&&i| i != primary) {
            let d = v
                .diag(
                    Code::E0806,
                    order[other].1,
                    format!("`{}` is another {word}; a line has one", name(other)),
                )
                .label(
                    order[primary].1,
                    format!("the {word} is `{}`", name(primary)),
                );
            v.push(d);
        }
        if primary != end {
            let (place, whose) = if kind == DeviceKind::Feeder {
                ("first", "starts")
            } else {
                ("last", "ends")
            };
            let d = v
                .diag(
                    Code::E0806,
                    order[primary].1,
                    format!(
                        "the {word} `{}` must be the {place} device of the line",
                        name(primary)
                    ),
                )
                .label(
                    order[end].1,
                    format!("the line {whose} with `{}`", name(end)),
                )
                .note("devices are listed in line order: the feeder, the machines, the output");
            v.push(d);
        }
    }
}

/// The bodies of a device (any number) or an obstacle (at least one), and
/// where each is placed in the file: its `at` value, else its table.
fn bodies(
    v: &mut V,
    list: &Option<S<Vec<S<RawBody>>>>,
    owner: &str,
    needs_one: bool,
    table: Span,
) -> (Vec<Body>, Vec<Span>) {
    let Some(list) = list else {
        if needs_one {
            v.missing(table, &["body"], owner);
        }
        return (Vec::new(), Vec::new());
    };
    if needs_one && list.get_ref().is_empty() {
        let d = v.diag(
            Code::E0803,
            sp(list),
            format!("{owner} needs at least one body"),
        );
        v.push(d);
    }
    if !v.within(list, MAX_BODIES, &format!("bodies in {owner}")) {
        return (Vec::new(), Vec::new());
    }
    let mut bodies = Vec::new();
    let mut spans = Vec::new();
    for (i, b) in list.get_ref().iter().enumerate() {
        let table = sp(b);
        let b = b.get_ref();
        spans.push(b.at.as_ref().map_or(table, sp));
        let what = format!("body {} of {owner}", i + 1);
        let shape = match (&b.size, &b.points) {
            (None, None) => {
                v.missing(table, &["box", "points"], &what);
                None
            }
            (Some(s), Some(p)) => {
                let (second, first) = if sp(s).start > sp(p).start {
                    (sp(s), sp(p))
                } else {
                    (sp(p), sp(s))
                };
                let d = v
                    .diag(
                        Code::E0803,
                        second,
                        format!("{what} gives both `box` and `points`"),
                    )
                    .label(first, "the other shape is given here")
                    .help("a body is one box or one convex polyhedron; make two bodies for both");
                v.push(d);
                None
            }
            (Some(s), None) => v
                .vec3(s, "box", &what, Range::Length)
                .map(|size| Shape::Box { size }),
            (None, Some(p)) => convex(v, p, &what).map(|points| Shape::Convex { points }),
        };
        let at = v.opt_vec3(&b.at, "at", &what);
        let rpy = match (&b.rpy, &b.rpy_deg) {
            (None, None) => Some([0.0; 3]),
            (Some(r), None) => {
                let rpy = v.vec3(r, "rpy", &what, Range::Any);
                if let Some(a) = rpy {
                    v.more_than_a_turn(&a, sp(r), "rpy", &what);
                }
                rpy
            }
            (None, Some(d)) => v
                .vec3(d, "rpy_deg", &what, Range::Any)
                .map(|a| a.map(f64::to_radians)),
            (Some(r), Some(d)) => {
                let (second, first) = if sp(r).start > sp(d).start {
                    (sp(r), sp(d))
                } else {
                    (sp(d), sp(r))
                };
                let diag = v
                    .diag(
                        Code::E0803,
                        second,
                        format!("{what} gives both `rpy` and `rpy_deg`"),
                    )
                    .label(first, "the orientation is given here")
                    .help("keep one of them: `rpy` is in radians, `rpy_deg` in degrees");
                v.push(diag);
                None
            }
        };
        bodies.push(Body {
            shape: shape.unwrap_or(Shape::Box { size: [0.0; 3] }),
            pose: Pose {
                translation: at.unwrap_or([0.0; 3]),
                rpy: rpy.unwrap_or([0.0; 3]),
            },
        });
    }
    (bodies, spans)
}

/// The vertices of a convex body: 4 to [`MAX_VERTICES`] finite points, not all
/// in one plane.
fn convex(v: &mut V, list: &S<Vec<S<[f64; 3]>>>, what: &str) -> Option<Vec<[f64; 3]>> {
    if !v.within(list, MAX_VERTICES, &format!("points in {what}")) {
        return None;
    }
    let mut points = Vec::with_capacity(list.get_ref().len());
    let mut ok = true;
    for p in list.get_ref() {
        match v.vec3(p, "points", what, Range::Coordinate) {
            Some(p) => points.push(p),
            None => ok = false,
        }
    }
    if !ok {
        return None;
    }
    if points.len() < 4 {
        let d = v
            .diag(Code::E0803, sp(list), format!("{what} has {} points; a convex body needs at least 4", points.len()))
            .note("the body is the convex hull of its points, and a solid needs 4 that are not in one plane");
        v.push(d);
        return None;
    }
    if let Some(flat) = flat(&points) {
        let d = v
            .diag(Code::E0803, sp(list), format!("the points of {what} {flat}"))
            .note("the body is the convex hull of its points, and a solid needs 4 that are not in one plane");
        v.push(d);
        return None;
    }
    Some(points)
}

/// Whether the points span no volume, and how: `None` for a solid.
/// Distances below a billionth of the points' extent count as zero.
fn flat(points: &[[f64; 3]]) -> Option<&'static str> {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let norm = |a: [f64; 3]| dot(a, a).sqrt();
    let farthest = |f: &dyn Fn([f64; 3]) -> f64| {
        points
            .iter()
            .copied()
            .map(|p| (f(p), p))
            .fold(
                (0.0, points[0]),
                |best, c| if c.0 > best.0 { c } else { best },
            )
    };
    let p0 = points[0];
    let (extent, p1) = farthest(&|p| norm(sub(p, p0)));
    let eps = 1e-9 * extent;
    if extent == 0.0 {
        return Some("all coincide");
    }
    let d1 = sub(p1, p0);
    let (area, p2) = farthest(&|p| norm(cross(d1, sub(p, p0))));
    if area / extent <= eps {
        return Some("all lie on one line");
    }
    let n = cross(d1, sub(p2, p0)).map(|c| c / area);
    let (height, _) = farthest(&|p| dot(n, sub(p, p0)).abs());
    if height <= eps {
        Some("all lie in one plane")
    } else {
        None
    }
}

fn positions(
    v: &mut V,
    raw: &raw::RawCell,
    spans: &mut CellSpans,
    names: &mut HashMap<String, Defined>,
) -> Vec<Position> {
    let Some(list) = &raw.position else {
        return Vec::new();
    };
    if !v.within(list, MAX_POSITIONS, "positions") {
        return Vec::new();
    }
    let mut positions = Vec::new();
    for (i, p) in list.get_ref().iter().enumerate() {
        let table = sp(p);
        let p = p.get_ref();
        let name = v.name(&p.name, table, &format!("position {}", i + 1));
        let what = ordinal_what("position", i, name.as_ref());
        let position = v
            .required(&p.position, table, "position", &what)
            .and_then(|x| v.vec3(x, "position", &what, Range::Coordinate));
        let name_span = name.as_ref().map_or(table, |(_, s)| *s);
        if let Some((n, span)) = &name {
            define(v, names, n, *span, "position");
        }
        spans.positions.push(name_span);
        spans
            .position_values
            .push(p.position.as_ref().map_or(table, sp));
        positions.push(Position {
            name: name.map(|(n, _)| n).unwrap_or_default(),
            position: position.unwrap_or([0.0; 3]),
        });
    }
    positions
}

fn obstacles(
    v: &mut V,
    raw: &raw::RawCell,
    spans: &mut CellSpans,
    names: &mut HashMap<String, Defined>,
) -> Vec<Obstacle> {
    let Some(list) = &raw.obstacle else {
        return Vec::new();
    };
    if !v.within(list, MAX_OBSTACLES, "obstacles") {
        return Vec::new();
    }
    let mut obstacles = Vec::new();
    for (i, o) in list.get_ref().iter().enumerate() {
        let table = sp(o);
        let o = o.get_ref();
        let name = v.name(&o.name, table, &format!("obstacle {}", i + 1));
        let what = ordinal_what("obstacle", i, name.as_ref());
        let (bodies, body_spans) = bodies(v, &o.body, &what, true, table);
        let name_span = name.as_ref().map_or(table, |(_, s)| *s);
        if let Some((n, span)) = &name {
            define(v, names, n, *span, "obstacle");
        }
        spans.obstacles.push(name_span);
        spans.obstacle_bodies.push(body_spans);
        obstacles.push(Obstacle {
            name: name.map(|(n, _)| n).unwrap_or_default(),
            bodies,
        });
    }
    obstacles
}

/// Checks that `name` is a device or a position (E0807).
fn known_position(
    v: &mut V,
    name: &S<String>,
    role: &str,
    known: &[&str],
    all_known: bool,
) -> Option<String> {
    let n = name.get_ref();
    if known.contains(&n.as_str()) {
        return Some(n.clone());
    }
    if !all_known {
        // Some definition was wrong; the name may be that one's.
        return None;
    }
    let mut d = v.diag(
        Code::E0807,
        sp(name),
        format!("{role} `{n}`, which is no device or position of the cell"),
    );
    // Past the diagnostics shown, spare the suggestions (a file of thousands
    // of bad names would spend seconds on them).
    let shown = v.out.len() < MAX_DIAGNOSTICS;
    if let Some(s) = did_you_mean(n, known.iter().copied()).filter(|_| shown) {
        d = d.help(format!("did you mean `{s}`?"));
    } else if known.len() <= 20 {
        d = d.note(format!("the devices and positions are {}", list(known)));
    }
    v.push(d);
    None
}

fn robot(
    v: &mut V,
    raw: &raw::RawCell,
    root: Span,
    spans: &mut CellSpans,
    known: &[&str],
    all_known: bool,
) -> Robot {
    let mut robot = Robot {
        base_height: 0.0,
        link_radius: 0.0,
        clearance: 0.0,
        pickup_time: 0.0,
        place_time: 0.0,
        pickup_dist: None,
        place_dist: None,
        delays: Delays::default(),
        parking: String::new(),
        joints: Vec::new(),
        links: Vec::new(),
    };
    let Some(r) = v.required(&raw.robot, root, "robot", "the cell") else {
        return robot;
    };
    let table = sp(r);
    spans.robot = table;
    let r = r.get_ref();
    let what = "the robot";
    spans.base_height = r.base_height.as_ref().map_or(table, sp);
    robot.base_height = v
        .req_number(
            &r.base_height,
            table,
            "base_height",
            what,
            Range::LengthOrZero,
        )
        .unwrap_or(0.0);
    robot.link_radius = v
        .req_number(&r.link_radius, table, "link_radius", what, Range::Length)
        .unwrap_or(0.0);
    robot.clearance = v
        .opt_number(&r.clearance, 0.0, "clearance", what, Range::LengthOrZero)
        .unwrap_or(0.0);
    (robot.pickup_time, robot.pickup_dist) = v
        .req_duration(
            &r.pickup_time,
            table,
            "pickup_time",
            what,
            Range::NonNegative,
        )
        .unwrap_or((0.0, None));
    (robot.place_time, robot.place_dist) = v
        .req_duration(&r.place_time, table, "place_time", what, Range::NonNegative)
        .unwrap_or((0.0, None));
    let [signal, start, grip, release, confirm] = given_delays(
        v,
        [
            &r.signal_latency,
            &r.start_latency,
            &r.grip_time,
            &r.release_time,
            &r.confirm_time,
        ],
        what,
        None,
    );
    robot.delays = Delays {
        signal_latency: signal.unwrap_or_default(),
        start_latency: start.unwrap_or_default(),
        grip_time: grip.unwrap_or_default(),
        release_time: release.unwrap_or_default(),
        confirm_time: confirm.unwrap_or_default(),
    };
    if let Some(p) = v.required(&r.parking, table, "parking", what) {
        spans.parking = sp(p);
        robot.parking =
            known_position(v, p, "the robot parks at", known, all_known).unwrap_or_default();
    }

    let joints = v.required(&r.joint, table, "joint", what);
    let links = v.required(&r.link, table, "link", what);
    let (Some(joints), Some(links)) = (joints, links) else {
        return robot;
    };
    if !v.within(joints, MAX_JOINTS, "joints") || !v.within(links, MAX_JOINTS - 1, "links") {
        return robot;
    }
    let n = joints.get_ref().len();
    if n < 2 {
        let d = v
            .diag(
                Code::E0808,
                sp(joints),
                format!(
                    "the robot has {n} joint{}; an arm needs at least 2",
                    plural(n)
                ),
            )
            .note(
                "joint 1 turns the arm plane about z; joints 2..n turn the links inside that plane",
            );
        v.push(d);
    } else if links.get_ref().len() != n - 1 {
        let m = links.get_ref().len();
        let d = v
            .diag(
                Code::E0808,
                sp(links),
                format!(
                    "the robot has {n} joints and {m} link{}; it needs {}",
                    plural(m),
                    n - 1
                ),
            )
            .label(sp(joints), format!("{n} joints"))
            .note("an arm of n joints has n - 1 links: link i is moved by joint i + 1");
        v.push(d);
    }
    for (i, j) in joints.get_ref().iter().enumerate() {
        spans.joints.push(sp(j));
        robot.joints.push(joint(v, j, i));
    }
    for (i, l) in links.get_ref().iter().enumerate() {
        let table = sp(l);
        spans.links.push(table);
        let l = l.get_ref();
        let what = format!("link {}", i + 1);
        robot.links.push(Link {
            length: v
                .req_number(&l.length, table, "length", &what, Range::Length)
                .unwrap_or(0.0),
            mass: v
                .req_number(&l.mass, table, "mass", &what, Range::NonNegative)
                .unwrap_or(0.0),
            com: v
                .opt_number(&l.com, 1.0, "com", &what, Range::Fraction)
                .unwrap_or(0.0),
            inertia: v
                .opt_number(&l.inertia, 0.0, "inertia", &what, Range::NonNegative)
                .unwrap_or(0.0),
        });
    }
    robot
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

fn joint(v: &mut V, j: &S<raw::RawJoint>, i: usize) -> Joint {
    let table = sp(j);
    let j = j.get_ref();
    let what = format!("joint {}", i + 1);
    let req_angle =
        |v: &mut V, rad: &Option<S<f64>>, deg: &Option<S<f64>>, key: &str, range: Range| {
            let got = v.angle(rad, deg, key, &what, range)?;
            if got.is_none() {
                v.missing(table, &[key, &format!("{key}_deg")], &what);
            }
            got
        };
    let min = req_angle(v, &j.min, &j.min_deg, "min", Range::Any);
    let max = req_angle(v, &j.max, &j.max_deg, "max", Range::Any);
    let step = req_angle(v, &j.step, &j.step_deg, "step", Range::Positive);
    if let (Some((lo, lo_span)), Some((hi, hi_span))) = (min, max) {
        if lo > hi {
            let d = v
                .diag(
                    Code::E0803,
                    hi_span,
                    format!("the upper limit of {what} is below its lower limit"),
                )
                .label(lo_span, "the lower limit");
            v.push(d);
        } else if let Some((dq, dq_span)) = step {
            let steps = (hi - lo) / dq;
            if dq > hi - lo && hi > lo {
                let d = v
                    .diag(
                        Code::E0803,
                        dq_span,
                        format!(
                            "the step of {what} ({:.4}°) is larger than its range ({:.4}°): the joint could not move",
                            dq.to_degrees(),
                            (hi - lo).to_degrees()
                        ),
                    )
                    .label(lo_span.cover(hi_span), "the range")
                    .help("the step is the joint's grid spacing for the path planner: make it a fraction of the range, such as 1°");
                v.push(d);
            } else if steps > MAX_JOINT_STEPS {
                let d = v
                    .diag(
                        Code::E0803,
                        dq_span,
                        format!("the step of {what} cuts its range into {steps:.0} steps; at most {MAX_JOINT_STEPS:.0} are allowed"),
                    )
                    .label(lo_span.cover(hi_span), "the range")
                    .help("make the step larger");
                v.push(d);
            }
        }
    }
    let velocity_max = v.angle(
        &j.velocity_max,
        &j.velocity_max_deg,
        "velocity_max",
        &what,
        Range::Positive,
    );
    // The motor's constants come together or not at all.
    let motor = if j.k_t.is_some() || j.winding_resistance.is_some() {
        let k_t = v.req_number(&j.k_t, table, "k_t", &what, Range::Positive);
        let r = v.req_number(
            &j.winding_resistance,
            table,
            "winding_resistance",
            &what,
            Range::NonNegative,
        );
        k_t.zip(r).map(|(k_t, winding_resistance)| Motor {
            k_t,
            winding_resistance,
        })
    } else {
        None
    };
    Joint {
        motor,
        min: min.map_or(0.0, |m| m.0),
        max: max.map_or(0.0, |m| m.0),
        step: step.map_or(0.0, |m| m.0),
        torque_max: v
            .req_number(&j.torque_max, table, "torque_max", &what, Range::Positive)
            .unwrap_or(0.0),
        friction: v
            .opt_number(&j.friction, 0.0, "friction", &what, Range::NonNegative)
            .unwrap_or(0.0),
        velocity_max: velocity_max.flatten().map(|(x, _)| x),
        rotor_inertia: v
            .opt_number(
                &j.rotor_inertia,
                0.0,
                "rotor_inertia",
                &what,
                Range::NonNegative,
            )
            .unwrap_or(0.0),
    }
}

/// An override seen before: its index, its `holding` and its table's span.
type Earlier = (usize, Option<bool>, Span);

fn motion(
    v: &mut V,
    raw: &raw::RawCell,
    spans: &mut CellSpans,
    known: &[&str],
    all_known: bool,
) -> Motion {
    let mut motion = Motion::default();
    let Some(m) = &raw.motion else {
        return motion;
    };
    let m = m.get_ref();
    let what = "[motion]";
    if let Some(c) = &m.criterion {
        let criteria = [("time", Criterion::Time), ("energy", Criterion::Energy)];
        motion.criterion = v.word(c, "criterion", what, &criteria).unwrap_or_default();
    }
    motion.goal_tolerance = m
        .goal_tolerance
        .as_ref()
        .and_then(|t| v.number(t, "goal_tolerance", what, Range::Length));
    motion.max_speed = v
        .opt_number(&m.max_speed, 1.0, "max_speed", what, Range::Positive)
        .unwrap_or(0.0);
    motion.max_acceleration = v
        .opt_number(
            &m.max_acceleration,
            2.0,
            "max_acceleration",
            what,
            Range::Positive,
        )
        .unwrap_or(0.0);
    motion.search_weight = v
        .opt_number(
            &m.search_weight,
            crate::cell::DEFAULT_SEARCH_WEIGHT,
            "search_weight",
            what,
            Range::Weight,
        )
        .unwrap_or(1.0);
    let Some(list) = &m.overrides else {
        return motion;
    };
    if !v.within(list, MAX_OVERRIDES, "move-time overrides") {
        return motion;
    }
    // (from, to) -> every override of that move so far, for conflicts.
    let mut seen: HashMap<(String, String), Vec<Earlier>> = HashMap::new();
    for (i, o) in list.get_ref().iter().enumerate() {
        let table = sp(o);
        spans.overrides.push(table);
        let o = o.get_ref();
        let what = format!("override {}", i + 1);
        let from = v
            .required(&o.from, table, "from", &what)
            .map(|n| known_position(v, n, &format!("{what} moves from"), known, all_known));
        let to = v
            .required(&o.to, table, "to", &what)
            .map(|n| known_position(v, n, &format!("{what} moves to"), known, all_known));
        let time = v.req_duration(&o.time, table, "time", &what, Range::NonNegative);
        let holding = o.holding.as_ref().map(|h| *h.get_ref());
        if let (Some(Some(from)), Some(Some(to))) = (&from, &to) {
            let earlier = seen.entry((from.clone(), to.clone())).or_default();
            let overlaps = |h: &Option<bool>| h.is_none() || holding.is_none() || *h == holding;
            if let Some((j, h, first)) = earlier.iter().find(|(_, h, _)| overlaps(h)) {
                let moves = match holding.or(*h) {
                    None => "the moves",
                    Some(true) => "the HOLDING move",
                    Some(false) => "the EMPTY move",
                };
                let mut d = v
                    .diag(
                        Code::E0810,
                        table,
                        format!("{what} gives {moves} from `{from}` to `{to}` a second time"),
                    )
                    .label(*first, format!("override {} gives its time", j + 1))
                    .help(
                        "keep one override per move, or split them with `holding = true` and \
                         `holding = false`",
                    );
                if h.is_none() || holding.is_none() {
                    d = d.note("an override without `holding` covers both EMPTY and HOLDING moves");
                }
                v.push(d);
            }
            earlier.push((i, holding, table));
        }
        motion.overrides.push(MoveOverride {
            from: from.flatten().unwrap_or_default(),
            to: to.flatten().unwrap_or_default(),
            holding,
            time: time.as_ref().map_or(0.0, |t| t.0),
            time_dist: time.and_then(|t| t.1),
        });
    }
    motion
}
