//! Key paths into a cell file's TOML (`device.A.tooling_time`,
//! `robot.joint[2].torque_max`, `robot.pickup_time`): how an experiment
//! names the number it varies, and how a variant's cell is written from the
//! base cell's table. Tables are entered by key; an array of tables by the
//! `name` of its element (`device.A`) or by its 1-based index
//! (`joint[2]`, as the cell file's comments number the joints).
//!
//! A layout factor moves a device, a position, an obstacle or the robot's
//! base ([`Target`]) by an offset: the `position` of the device or position
//! and the `at` of every body with it.

use toml::{Table, Value};

/// One segment of a key path: a key, with an optional 1-based index.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Segment {
    pub key: String,
    pub index: Option<usize>,
}

/// A parsed key path.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct KeyPath {
    pub segments: Vec<Segment>,
}

/// The most segments a key path has (a cell file nests four deep).
const MAX_SEGMENTS: usize = 8;

impl KeyPath {
    /// Parses `device.A.tooling_time` or `robot.joint[2].torque_max`.
    pub fn parse(text: &str) -> Result<KeyPath, String> {
        let mut segments = Vec::new();
        for part in text.split('.') {
            if segments.len() == MAX_SEGMENTS {
                return Err(format!("a key path has at most {MAX_SEGMENTS} segments"));
            }
            let (key, index) = match part.split_once('[') {
                None => (part, None),
                Some((key, rest)) => {
                    let digits = rest
                        .strip_suffix(']')
                        .ok_or_else(|| format!("`{part}`: an index is written `key[N]`"))?;
                    match digits.parse::<usize>() {
                        Ok(n) if n >= 1 => (key, Some(n)),
                        _ => {
                            return Err(format!(
                                "`{part}`: the index must be a whole number from 1 (joints and links count from 1)"
                            ));
                        }
                    }
                }
            };
            let word = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-';
            if key.is_empty() || !key.chars().all(word) {
                return Err(format!(
                    "`{text}` is not a key path such as `device.A.tooling_time`"
                ));
            }
            segments.push(Segment {
                key: key.to_string(),
                index,
            });
        }
        Ok(KeyPath { segments })
    }

    /// The number at this path in `table`, or why there is none.
    pub fn number(&self, table: &Table) -> Result<f64, String> {
        let (parent, last) = self.parent(table)?;
        let v = parent.get(&last).ok_or_else(|| missing(parent, &last))?;
        as_number(v).ok_or_else(|| match v {
            Value::Table(t) if t.contains_key("dist") => format!(
                "`{last}` is a distribution: vary one of its parameters (`{last}.mean`) or give a number in the base cell"
            ),
            _ => format!("`{last}` is not a number"),
        })
    }

    /// Sets the number at this path (which [`KeyPath::number`] found) to `x`:
    /// an integer where the base cell has one and `x` is whole.
    pub fn set(&self, table: &mut Table, x: f64) -> Result<(), String> {
        let last = self
            .segments
            .last()
            .map(|s| s.key.clone())
            .unwrap_or_default();
        let slot = self.slot(table)?;
        let value = match slot.get(&last) {
            Some(Value::Integer(_)) if x.fract() == 0.0 && x.abs() < 9.0e15 => {
                // Whole and well inside i64: the conversion is exact.
                Value::Integer(x as i64)
            }
            _ => Value::Float(x),
        };
        slot.insert(last, value);
        Ok(())
    }

    fn parent<'t>(&self, table: &'t Table) -> Result<(&'t Table, String), String> {
        let (last, walk) = self
            .segments
            .split_last()
            .ok_or_else(|| "an empty key path".to_string())?;
        if last.index.is_some() {
            return Err(format!("`{}[..]` names a table, not a number", last.key));
        }
        let mut here = table;
        let mut i = 0;
        while i < walk.len() {
            let s = &walk[i];
            let v = here.get(&s.key).ok_or_else(|| missing(here, &s.key))?;
            here = match (v, s.index) {
                (Value::Table(t), None) => t,
                (Value::Array(items), Some(n)) => element(items, n, &s.key)?,
                (Value::Array(items), None) => {
                    // An array of tables entered by the name of an element.
                    let name = walk
                        .get(i + 1)
                        .filter(|n| n.index.is_none())
                        .ok_or_else(|| {
                            format!("`{}` is a list: name an element (`{0}.NAME`) or index it (`{0}[1]`)", s.key)
                        })?;
                    i += 1;
                    named(items, &name.key, &s.key)?
                }
                _ => return Err(format!("`{}` is not a table", s.key)),
            };
            i += 1;
        }
        Ok((here, last.key.clone()))
    }

    fn slot<'t>(&self, table: &'t mut Table) -> Result<&'t mut Table, String> {
        let walk = &self.segments[..self.segments.len().saturating_sub(1)];
        let mut here = table;
        let mut i = 0;
        while i < walk.len() {
            let s = &walk[i];
            let v = here
                .get_mut(&s.key)
                .ok_or_else(|| format!("no key `{}`", s.key))?;
            here = match (v, s.index) {
                (Value::Table(t), None) => t,
                (Value::Array(items), Some(n)) => items
                    .get_mut(n - 1)
                    .and_then(Value::as_table_mut)
                    .ok_or_else(|| format!("`{}` has no table {n}", s.key))?,
                (Value::Array(items), None) => {
                    let name = &walk.get(i + 1).ok_or("a list without a name")?.key;
                    i += 1;
                    items
                        .iter_mut()
                        .filter_map(Value::as_table_mut)
                        .find(|t| t.get("name").and_then(Value::as_str) == Some(name))
                        .ok_or_else(|| format!("no `{name}`"))?
                }
                _ => return Err(format!("`{}` is not a table", s.key)),
            };
            i += 1;
        }
        Ok(here)
    }
}

fn as_number(v: &Value) -> Option<f64> {
    match v {
        Value::Integer(i) => Some(*i as f64),
        Value::Float(f) => Some(*f),
        _ => None,
    }
}

fn missing(table: &Table, key: &str) -> String {
    let keys: Vec<&str> = table.keys().map(String::as_str).collect();
    match crate::diag::did_you_mean(key, keys.iter().copied()) {
        Some(k) => format!("there is no key `{key}` here; did you mean `{k}`?"),
        None => format!(
            "there is no key `{key}` here (the keys are {})",
            keys.iter()
                .map(|k| format!("`{k}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

fn element<'t>(items: &'t [Value], n: usize, key: &str) -> Result<&'t Table, String> {
    items.get(n - 1).and_then(Value::as_table).ok_or_else(|| {
        format!(
            "`{key}` has {} entries; `{key}[{n}]` is none of them",
            items.len()
        )
    })
}

fn named<'t>(items: &'t [Value], name: &str, key: &str) -> Result<&'t Table, String> {
    let names: Vec<&str> = items
        .iter()
        .filter_map(|v| v.as_table()?.get("name")?.as_str())
        .collect();
    items
        .iter()
        .filter_map(Value::as_table)
        .find(|t| t.get("name").and_then(Value::as_str) == Some(name))
        .ok_or_else(
            || match crate::diag::did_you_mean(name, names.iter().copied()) {
                Some(n) => format!("no {key} is named `{name}`; did you mean `{n}`?"),
                None => format!(
                    "no {key} is named `{name}` (they are {})",
                    names
                        .iter()
                        .map(|n| format!("`{n}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            },
        )
}

/// What a layout factor moves.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub enum Target {
    /// A device, its `position` and its bodies.
    Device(String),
    /// An extra position.
    Position(String),
    /// An obstacle's bodies.
    Obstacle(String),
    /// The robot's base: the base frame E0 is fixed at the robot, so moving
    /// the base by d moves everything else by -d.
    RobotBase,
}

impl Target {
    /// `device.A`, `position.parking`, `obstacle.pillar` or `robot.base`.
    pub fn parse(text: &str) -> Result<Target, String> {
        if text == "robot.base" {
            return Ok(Target::RobotBase);
        }
        match text.split_once('.') {
            Some(("device", n)) if !n.is_empty() => Ok(Target::Device(n.to_string())),
            Some(("position", n)) if !n.is_empty() => Ok(Target::Position(n.to_string())),
            Some(("obstacle", n)) if !n.is_empty() => Ok(Target::Obstacle(n.to_string())),
            _ => Err(format!(
                "`{text}` is not something a layout moves: `device.NAME`, `position.NAME`, `obstacle.NAME` or `robot.base`"
            )),
        }
    }

    /// Whether the target exists in `table`.
    pub fn check(&self, table: &Table) -> Result<(), String> {
        let (key, name) = match self {
            Target::RobotBase => return Ok(()),
            Target::Device(n) => ("device", n),
            Target::Position(n) => ("position", n),
            Target::Obstacle(n) => ("obstacle", n),
        };
        match table.get(key) {
            Some(Value::Array(items)) => named(items, name, key).map(|_| ()),
            _ => Err(format!("the cell has no `{key}`")),
        }
    }

    /// Moves the target in `table` by `d` (m).
    pub fn shift(&self, table: &mut Table, d: [f64; 3]) {
        match self {
            Target::Device(n) => shift_named(table, "device", n, d),
            Target::Position(n) => shift_named(table, "position", n, d),
            Target::Obstacle(n) => shift_named(table, "obstacle", n, d),
            Target::RobotBase => {
                let minus = d.map(|x| -x);
                for key in ["device", "position", "obstacle"] {
                    if let Some(Value::Array(items)) = table.get_mut(key) {
                        for t in items.iter_mut().filter_map(Value::as_table_mut) {
                            shift_table(t, minus);
                        }
                    }
                }
            }
        }
    }
}

fn shift_named(table: &mut Table, key: &str, name: &str, d: [f64; 3]) {
    if let Some(Value::Array(items)) = table.get_mut(key)
        && let Some(t) = items
            .iter_mut()
            .filter_map(Value::as_table_mut)
            .find(|t| t.get("name").and_then(Value::as_str) == Some(name))
    {
        shift_table(t, d);
    }
}

/// Moves one device, position or obstacle table: its `position` and the `at`
/// of each of its bodies.
fn shift_table(t: &mut Table, d: [f64; 3]) {
    shift_point(t, "position", d);
    if let Some(Value::Array(bodies)) = t.get_mut("body") {
        for b in bodies.iter_mut().filter_map(Value::as_table_mut) {
            shift_point(b, "at", d);
        }
    }
}

fn shift_point(t: &mut Table, key: &str, d: [f64; 3]) {
    if let Some(Value::Array(xyz)) = t.get_mut(key)
        && xyz.len() == 3
    {
        for (v, dx) in xyz.iter_mut().zip(d) {
            if let Some(x) = as_number(v) {
                *v = Value::Float(x + dx);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell() -> Table {
        r#"
            [[device]]
            name = "A"
            position = [1, 0, 0.5]
            tooling_time = 620
            [[device.body]]
            box = [0.5, 0.5, 0.5]
            at = [1, 0, 0.25]
            [[device]]
            name = "B"
            tooling_time = { dist = "normal", mean = 450, sd = 10 }
            [robot]
            pickup_time = 2.5
            [[robot.joint]]
            torque_max = 100.0
            [[robot.joint]]
            torque_max = 80.0
        "#
        .parse()
        .unwrap()
    }

    #[test]
    fn paths_enter_named_and_indexed_elements() {
        let mut t = cell();
        let p = KeyPath::parse("device.A.tooling_time").unwrap();
        assert_eq!(p.number(&t), Ok(620.0));
        p.set(&mut t, 550.0).unwrap();
        assert_eq!(p.number(&t), Ok(550.0));
        // The base cell's integer stays an integer when the level is whole.
        assert!(matches!(
            t["device"][0]["tooling_time"],
            Value::Integer(550)
        ));
        let j = KeyPath::parse("robot.joint[2].torque_max").unwrap();
        assert_eq!(j.number(&t), Ok(80.0));
        j.set(&mut t, 60.5).unwrap();
        assert_eq!(t["robot"]["joint"][1]["torque_max"].as_float(), Some(60.5));
        assert_eq!(t["robot"]["joint"][0]["torque_max"].as_float(), Some(100.0));
        assert_eq!(
            KeyPath::parse("device.B.tooling_time.mean")
                .unwrap()
                .number(&t),
            Ok(450.0)
        );
    }

    #[test]
    fn wrong_paths_say_what_is_there() {
        let t = cell();
        let e = KeyPath::parse("device.A.tooling_tme").unwrap().number(&t);
        assert!(e.unwrap_err().contains("did you mean `tooling_time`"));
        let e = KeyPath::parse("device.C.tooling_time").unwrap().number(&t);
        assert!(e.unwrap_err().contains("no device is named `C`"));
        let e = KeyPath::parse("robot.joint[3].torque_max")
            .unwrap()
            .number(&t);
        assert!(e.unwrap_err().contains("has 2 entries"));
        let e = KeyPath::parse("device.B.tooling_time").unwrap().number(&t);
        assert!(e.unwrap_err().contains("is a distribution"));
        assert!(KeyPath::parse("robot.joint[0].torque_max").is_err());
        assert!(KeyPath::parse("robot..x").is_err());
    }

    #[test]
    fn a_device_moves_with_its_bodies_and_the_base_moves_everything_else() {
        let mut t = cell();
        Target::Device("A".into()).shift(&mut t, [0.1, -0.2, 0.0]);
        assert_eq!(t["device"][0]["position"][0].as_float(), Some(1.1));
        assert_eq!(t["device"][0]["body"][0]["at"][1].as_float(), Some(-0.2));
        Target::RobotBase.shift(&mut t, [0.1, 0.0, 0.0]);
        assert_eq!(
            t["device"][0]["position"][0].as_float(),
            Some(1.0 + 0.1 - 0.1)
        );
        assert!(Target::parse("device.").is_err());
        assert!(Target::Device("Z".into()).check(&t).is_err());
    }
}
