//! The raw layer of the cell file: TOML text to serde structures whose values
//! keep their spans, before any value is checked.
//!
//! Every field is optional here (except where an absent array is simply empty to
//! the validator) so that [`super::validate`] can report every missing key at
//! once. serde's `deny_unknown_fields` would stop at the first unknown key, so
//! unknown keys are found and dropped beforehand on the parsed `DeTable`
//! ([`strip_unknown_keys`]), each with the keys allowed in its table; the key
//! lists come from the raw structs themselves ([`fields_of`]), so they cannot
//! drift from what serde accepts.

use crate::diag::{Code, Diagnostic, FileId, Span, did_you_mean};
use serde::Deserialize;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// A value with its span in the cell file.
pub(super) type S<T> = Spanned<T>;

/// The span of a spanned value as a diagnostic span.
pub(super) fn sp<T>(v: &S<T>) -> Span {
    Span::from(v.span())
}

/// A key the format defines, misspelt in the table at this span: a missing-key
/// error for the suggested key in that table would say the same again.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Misspelt {
    pub table: Span,
    pub key: &'static str,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, expecting = "the cell file's top-level table")]
pub(super) struct RawCell {
    pub name: Option<S<String>>,
    #[allow(
        dead_code,
        reason = "free text: serde checks that it is a string, and nothing reads it"
    )]
    pub description: Option<S<String>>,
    pub part: Option<S<Vec<S<RawPart>>>>,
    pub device: Option<S<Vec<S<RawDevice>>>>,
    pub position: Option<S<Vec<S<RawPosition>>>>,
    pub obstacle: Option<S<Vec<S<RawObstacle>>>>,
    pub robot: Option<S<RawRobot>>,
    pub motion: Option<S<RawMotion>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a part table")]
pub(super) struct RawPart {
    pub name: Option<S<String>>,
    pub mass: Option<S<f64>>,
    pub size: Option<S<[f64; 3]>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a device table")]
pub(super) struct RawDevice {
    pub name: Option<S<String>>,
    pub kind: Option<S<String>>,
    pub position: Option<S<[f64; 3]>>,
    pub tooling_time: Option<S<RawDuration>>,
    pub pickup_time: Option<S<RawDuration>>,
    pub place_time: Option<S<RawDuration>>,
    pub start: Option<S<String>>,
    pub failure: Option<S<RawFailure>>,
    // The signal and gripper delays (the `[robot]` table's are defaults).
    pub signal_latency: Option<S<RawDuration>>,
    pub start_latency: Option<S<RawDuration>>,
    pub grip_time: Option<S<RawDuration>>,
    pub release_time: Option<S<RawDuration>>,
    pub confirm_time: Option<S<RawDuration>>,
    pub body: Option<S<Vec<S<RawBody>>>>,
}

/// A machine's breakdowns: its mean working time between failures and its
/// repair time, each a number or a distribution.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a failure table")]
pub(super) struct RawFailure {
    pub mtbf: Option<S<RawDuration>>,
    pub mttr: Option<S<RawDuration>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a body table")]
pub(super) struct RawBody {
    #[serde(rename = "box")]
    pub size: Option<S<[f64; 3]>>,
    pub points: Option<S<Vec<S<[f64; 3]>>>>,
    pub at: Option<S<[f64; 3]>>,
    pub rpy: Option<S<[f64; 3]>>,
    pub rpy_deg: Option<S<[f64; 3]>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a position table")]
pub(super) struct RawPosition {
    pub name: Option<S<String>>,
    pub position: Option<S<[f64; 3]>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, expecting = "an obstacle table")]
pub(super) struct RawObstacle {
    pub name: Option<S<String>>,
    pub body: Option<S<Vec<S<RawBody>>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, expecting = "the robot table")]
pub(super) struct RawRobot {
    pub base_height: Option<S<f64>>,
    pub link_radius: Option<S<f64>>,
    pub clearance: Option<S<f64>>,
    pub pickup_time: Option<S<RawDuration>>,
    pub place_time: Option<S<RawDuration>>,
    pub parking: Option<S<String>>,
    // The defaults of every device's signal and gripper delays.
    pub signal_latency: Option<S<RawDuration>>,
    pub start_latency: Option<S<RawDuration>>,
    pub grip_time: Option<S<RawDuration>>,
    pub release_time: Option<S<RawDuration>>,
    pub confirm_time: Option<S<RawDuration>>,
    pub joint: Option<S<Vec<S<RawJoint>>>>,
    pub link: Option<S<Vec<S<RawLink>>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a joint table")]
pub(super) struct RawJoint {
    pub min: Option<S<f64>>,
    pub min_deg: Option<S<f64>>,
    pub max: Option<S<f64>>,
    pub max_deg: Option<S<f64>>,
    pub step: Option<S<f64>>,
    pub step_deg: Option<S<f64>>,
    pub torque_max: Option<S<f64>>,
    pub friction: Option<S<f64>>,
    pub velocity_max: Option<S<f64>>,
    pub velocity_max_deg: Option<S<f64>>,
    pub rotor_inertia: Option<S<f64>>,
    pub k_t: Option<S<f64>>,
    pub winding_resistance: Option<S<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a link table")]
pub(super) struct RawLink {
    pub length: Option<S<f64>>,
    pub mass: Option<S<f64>>,
    pub com: Option<S<f64>>,
    pub inertia: Option<S<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, expecting = "the motion table")]
pub(super) struct RawMotion {
    pub criterion: Option<S<String>>,
    pub goal_tolerance: Option<S<f64>>,
    pub max_speed: Option<S<f64>>,
    pub max_acceleration: Option<S<f64>>,
    pub search_weight: Option<S<f64>>,
    #[serde(rename = "override")]
    pub overrides: Option<S<Vec<S<RawOverride>>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, expecting = "an override table")]
pub(super) struct RawOverride {
    pub from: Option<S<String>>,
    pub to: Option<S<String>>,
    pub holding: Option<S<bool>>,
    pub time: Option<S<RawDuration>>,
}

/// A duration as written: a number of seconds, or a distribution table
/// (`{ dist = "normal", mean = 620, sd = 12 }`).
#[derive(Debug)]
pub(super) enum RawDuration {
    Seconds(f64),
    /// Boxed: a table is far larger than a number.
    Dist(Box<RawDist>),
}

/// A distribution table, before its parameters are checked
/// ([`super::dist::Dist`]).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a distribution table")]
pub(super) struct RawDist {
    pub dist: Option<S<String>>,
    pub mean: Option<S<f64>>,
    pub sd: Option<S<f64>>,
    pub min: Option<S<f64>>,
    pub mode: Option<S<f64>>,
    pub max: Option<S<f64>>,
    pub values: Option<S<Vec<S<f64>>>>,
}

impl<'de> Deserialize<'de> for RawDuration {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<RawDuration, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = RawDuration;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number of seconds or a distribution table")
            }
            fn visit_f64<E: serde::de::Error>(self, x: f64) -> Result<RawDuration, E> {
                Ok(RawDuration::Seconds(x))
            }
            fn visit_i64<E: serde::de::Error>(self, x: i64) -> Result<RawDuration, E> {
                Ok(RawDuration::Seconds(x as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, x: u64) -> Result<RawDuration, E> {
                Ok(RawDuration::Seconds(x as f64))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<RawDuration, A::Error> {
                RawDist::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(|d| RawDuration::Dist(Box::new(d)))
            }
        }
        d.deserialize_any(Visit)
    }
}

/// The raw cell, the span of the whole document, and the misspelt keys found.
pub(super) struct Parsed {
    pub cell: RawCell,
    pub root: Span,
    pub misspelt: Vec<Misspelt>,
}

/// At most this many TOML syntax errors are reported; a binary file has one on
/// almost every line.
const MAX_SYNTAX_ERRORS: usize = 20;

/// Parses the text as TOML and deserialises it into the raw layer. Returns
/// `None` if the text is not TOML or a value has the wrong type; unknown keys
/// are reported and dropped, and deserialising goes on without them.
pub(super) fn parse(file: FileId, text: &str, diagnostics: &mut Vec<Diagnostic>) -> Option<Parsed> {
    let (root, errors) = DeTable::parse_recoverable(text);
    if !errors.is_empty() {
        let total = errors.len();
        for e in errors.into_iter().take(MAX_SYNTAX_ERRORS) {
            let span = e.span().map_or(Span::new(0, 0), Span::from);
            diagnostics.push(Diagnostic::new(
                Code::E0801,
                file,
                span,
                e.message().to_string(),
            ));
        }
        if total > MAX_SYNTAX_ERRORS
            && let Some(last) = diagnostics.last_mut()
        {
            let more = total - MAX_SYNTAX_ERRORS;
            last.notes
                .push(format!("{more} more TOML syntax errors are not shown"));
        }
        return None;
    }
    let root_span = Span::from(root.span());
    let mut root = root;
    let mut misspelt = Vec::new();
    let mut path = Vec::new();
    strip_unknown_keys(
        file,
        root.get_mut(),
        root_span,
        &mut path,
        diagnostics,
        &mut misspelt,
    );
    match RawCell::deserialize(toml::de::Deserializer::from(root)) {
        Ok(cell) => Some(Parsed {
            cell,
            root: root_span,
            misspelt,
        }),
        Err(e) => {
            diagnostics.push(shape_error(file, &e, text));
            None
        }
    }
}

/// Where a table sits in the format, for messages and for its allowed keys.
pub(super) fn table_schema(path: &[&str]) -> Option<(&'static str, &'static [&'static str])> {
    Some(match path {
        [] => ("the top-level table", fields_of::<RawCell>()),
        ["part"] => ("a [[part]] table", fields_of::<RawPart>()),
        ["device"] => ("a [[device]] table", fields_of::<RawDevice>()),
        ["device", "body"] => ("a [[device.body]] table", fields_of::<RawBody>()),
        ["position"] => ("a [[position]] table", fields_of::<RawPosition>()),
        ["obstacle"] => ("an [[obstacle]] table", fields_of::<RawObstacle>()),
        ["obstacle", "body"] => ("an [[obstacle.body]] table", fields_of::<RawBody>()),
        ["robot"] => ("the [robot] table", fields_of::<RawRobot>()),
        ["robot", "joint"] => ("a [[robot.joint]] table", fields_of::<RawJoint>()),
        ["robot", "link"] => ("a [[robot.link]] table", fields_of::<RawLink>()),
        ["motion"] => ("the [motion] table", fields_of::<RawMotion>()),
        ["motion", "override"] => ("a [[motion.override]] table", fields_of::<RawOverride>()),
        [
            "device" | "robot",
            "tooling_time" | "pickup_time" | "place_time" | "signal_latency" | "start_latency"
            | "grip_time" | "release_time" | "confirm_time",
        ]
        | ["motion", "override", "time"]
        | ["device", "failure", "mtbf" | "mttr"] => {
            ("a distribution table", fields_of::<RawDist>())
        }
        ["device", "failure"] => ("a device's failure table", fields_of::<RawFailure>()),
        _ => return None,
    })
}

/// Every table path [`table_schema`] knows.
pub(super) const TABLE_PATHS: &[&[&str]] = &[
    &[],
    &["part"],
    &["device"],
    &["device", "body"],
    &["position"],
    &["obstacle"],
    &["obstacle", "body"],
    &["robot"],
    &["robot", "joint"],
    &["robot", "link"],
    &["motion"],
    &["motion", "override"],
    &["device", "tooling_time"],
    &["device", "failure"],
    &["device", "failure", "mtbf"],
    &["motion", "override", "time"],
];

/// Reports and removes the keys of `table` (at `path` in the format) that the
/// format does not define, then does the same in its sub-tables. Only paths of
/// the format are followed, so the recursion is at most five deep.
fn strip_unknown_keys<'i>(
    file: FileId,
    table: &mut DeTable<'i>,
    table_span: Span,
    path: &mut Vec<&'static str>,
    diagnostics: &mut Vec<Diagnostic>,
    misspelt: &mut Vec<Misspelt>,
) {
    let Some((what, allowed)) = table_schema(path) else {
        return;
    };
    for key in table.keys() {
        let name: &str = key.get_ref();
        if allowed.contains(&name) {
            continue;
        }
        let mut d = Diagnostic::new(
            Code::E0802,
            file,
            sp(key),
            format!("unknown key `{name}` in {what}"),
        )
        .note(format!("the keys of {what} are {}", list(allowed)));
        if let Some(s) = did_you_mean(name, allowed.iter().copied()) {
            d = d.help(format!("did you mean `{s}`?"));
            if !table.keys().any(|k| k.get_ref() == s) {
                misspelt.push(Misspelt {
                    table: table_span,
                    key: s,
                });
            }
        }
        diagnostics.push(d);
    }
    // `Map::retain` needs `AsRef<str>` keys, which spanned keys are not.
    let all = std::mem::replace(table, DeTable::new());
    for (key, value) in all {
        if allowed.contains(&key.get_ref().as_ref()) {
            table.insert(key, value);
        }
    }
    for (key, value) in table.iter_mut() {
        // `allowed` holds only 'static keys and `key` is one of them now.
        let Some(&key) = allowed.iter().find(|a| **a == key.get_ref().as_ref()) else {
            continue;
        };
        path.push(key);
        let span = sp(value);
        match value.get_mut() {
            DeValue::Table(t) => strip_unknown_keys(file, t, span, path, diagnostics, misspelt),
            DeValue::Array(items) => {
                for item in items.iter_mut() {
                    let span = sp(item);
                    if let DeValue::Table(t) = item.get_mut() {
                        strip_unknown_keys(file, t, span, path, diagnostics, misspelt);
                    }
                }
            }
            _ => {}
        }
        path.pop();
    }
}

/// `a`, `b` and `c`
pub(super) fn list(items: &[&str]) -> String {
    let quoted: Vec<String> = items.iter().map(|i| format!("`{i}`")).collect();
    match quoted.as_slice() {
        [] => "none".to_string(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
    }
}

/// The keys that hold lists of tables, with the header of one entry.
const TABLE_LISTS: &[(&str, &str)] = &[
    ("part", "[[part]]"),
    ("device", "[[device]]"),
    ("position", "[[position]]"),
    ("obstacle", "[[obstacle]]"),
    ("body", "[[device.body]]"),
    ("joint", "[[robot.joint]]"),
    ("link", "[[robot.link]]"),
    ("override", "[[motion.override]]"),
];

/// A serde error (a value of the wrong type, or an unknown key that the
/// key check missed) as a diagnostic.
fn shape_error(file: FileId, e: &toml::de::Error, text: &str) -> Diagnostic {
    let span = e.span().map_or(Span::new(0, 0), Span::from);
    let message = e.message();
    if message.starts_with("unknown field") {
        return Diagnostic::new(Code::E0802, file, span, message.replacen("field", "key", 1));
    }
    if message.starts_with("missing field") {
        return Diagnostic::new(Code::E0804, file, span, message.replacen("field", "key", 1));
    }
    let message = humanise(message);
    let site = site_of(text, span);
    // toml hands a date-time to serde as a table.
    let found_text = text.get(span.range()).unwrap_or("");
    let message = if found_text.starts_with(|c: char| c.is_ascii_digit()) {
        message.replace("invalid type: table", "invalid type: date-time")
    } else {
        message
    };
    let mut d = match (&site, reword(&message)) {
        (Some(site), Some((expected, found))) => {
            let subject = if site.element {
                format!("each element of `{}`", site.key)
            } else {
                format!("`{}`", site.key)
            };
            Diagnostic::new(
                Code::E0803,
                file,
                span,
                format!("{subject} must be {expected}, not {found}"),
            )
        }
        _ => Diagnostic::new(Code::E0803, file, span, message.clone()),
    };
    if let Some(site) = site.filter(|s| !s.element && message.ends_with("expected an array"))
        && let Some((key, header)) = TABLE_LISTS.iter().find(|(k, _)| *k == site.key)
    {
        let header = site
            .header
            .map_or(header.to_string(), |h| format!("[[{h}]]"));
        d = d.help(format!(
                "`{key}` is a list of tables: write a `{header}` table, with double brackets, for each entry"
            ));
    }
    d
}

/// Where a value sits: the key it belongs to, whether it is an element of that
/// key's array, and the header path if it is a table header.
struct Site<'t> {
    key: &'t str,
    element: bool,
    header: Option<&'t str>,
}

/// The key of the value at `span`, read off the text: `kind` for `kind = 3`,
/// `device` for `[device]`, `points` (an element) for `points = [[0, 0]]`.
/// `None` if the line does not show it, or it is not a key of the format.
fn site_of(text: &str, span: Span) -> Option<Site<'_>> {
    let start = span.start as usize;
    let line_start = text.get(..start)?.rfind('\n').map_or(0, |i| i + 1);
    let prefix = text.get(line_start..start)?;
    let found = text.get(span.range())?;
    let site = if prefix.trim().is_empty() && found.starts_with('[') {
        let path = found.trim_start_matches('[').trim_end_matches(']').trim();
        let key = path.rsplit('.').next()?.trim();
        Site {
            key,
            element: false,
            header: Some(path),
        }
    } else {
        let eq = prefix.rfind('=')?;
        let element = !prefix[eq + 1..].trim().is_empty();
        let before = prefix[..eq].trim_end();
        let key = before
            .rsplit(|c: char| c.is_whitespace() || matches!(c, '{' | ',' | '[' | '.'))
            .next()?
            .trim_matches('"');
        Site {
            key,
            element,
            header: None,
        }
    };
    let known = TABLE_PATHS
        .iter()
        .filter_map(|p| table_schema(p))
        .any(|(_, keys)| keys.contains(&site.key));
    known.then_some(site)
}

/// serde's "invalid type: X, expected Y" and "invalid length N, expected Y" as
/// (what was expected, what was found).
fn reword(message: &str) -> Option<(String, String)> {
    if let Some(rest) = message.strip_prefix("invalid type: ") {
        let (found, expected) = rest.split_once(", expected ")?;
        let article = if found.starts_with(['a', 'e', 'i', 'o', 'u']) {
            "an"
        } else {
            "a"
        };
        return Some((expected.to_string(), format!("{article} {found}")));
    }
    let rest = message.strip_prefix("invalid length ")?;
    let (n, expected) = rest.split_once(", expected ")?;
    Some((expected.to_string(), format!("one of length {n}")))
}

/// serde's words for TOML's.
fn humanise(message: &str) -> String {
    message
        .replace("expected f64", "expected a number")
        .replace("expected a sequence", "expected an array")
        .replace("invalid type: sequence", "invalid type: array")
        .replace("invalid type: map", "invalid type: table")
        .replace("floating point", "float")
}

/// The field names of a raw struct, as serde's derive declares them.
pub(super) fn fields_of<'de, T: Deserialize<'de>>() -> &'static [&'static str] {
    match T::deserialize(FieldGrabber) {
        Err(Grabbed::Fields(fields)) => fields,
        _ => &[],
    }
}

/// A deserializer that only answers `deserialize_struct`, with the field names.
struct FieldGrabber;

#[derive(Debug)]
enum Grabbed {
    Fields(&'static [&'static str]),
    Other,
}

impl std::fmt::Display for Grabbed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("field names grabbed")
    }
}

impl std::error::Error for Grabbed {}

impl serde::de::Error for Grabbed {
    fn custom<T: std::fmt::Display>(_: T) -> Grabbed {
        Grabbed::Other
    }
}

impl<'de> serde::Deserializer<'de> for FieldGrabber {
    type Error = Grabbed;

    fn deserialize_any<V: serde::de::Visitor<'de>>(self, _: V) -> Result<V::Value, Grabbed> {
        Err(Grabbed::Other)
    }

    fn deserialize_struct<V: serde::de::Visitor<'de>>(
        self,
        _name: &'static str,
        fields: &'static [&'static str],
        _visitor: V,
    ) -> Result<V::Value, Grabbed> {
        Err(Grabbed::Fields(fields))
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
        byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map
        enum identifier ignored_any
    }
}
