//! Program text: the scan and nearest loops, and a cycle's straight-line
//! program with its prologue, each with its header comment, in the canonical
//! layout of `torpl fmt` ([`canonical`]).

use super::cycles::Cycle;
use crate::diag::FileId;
use crate::syntax::{self, fmt};

/// The names a program needs: the part, the parking position, the cell file
/// (as the `CELL` line gives it), and each device's name for the comments.
#[derive(Clone, Debug, PartialEq)]
pub struct Names {
    pub part: String,
    pub parking: String,
    pub cell_file: String,
    pub devices: Vec<String>,
}

/// `text` as a TORPL name: bare when it can be, else quoted.
pub fn name(text: &str) -> String {
    if fmt::is_bare_name(text) {
        text.to_string()
    } else {
        format!("\"{text}\"")
    }
}

/// `text` as `#` comment lines of at most 78 columns; an empty string is an
/// empty comment line.
pub fn comment(text: &str) -> String {
    let mut out = String::new();
    for para in text.split('\n') {
        let mut line = String::from("#");
        for word in para.split_whitespace() {
            if line.len() + 1 + word.len() > 78 && line.len() > 1 {
                out.push_str(&line);
                out.push('\n');
                line = String::from("#");
            }
            line.push(' ');
            line.push_str(word);
        }
        out.push_str(&line);
        out.push('\n');
    }
    out
}

/// The program's first lines: the header, `PROGRAM` and `CELL`.
fn head(header: &str, program: &str, names: &Names) -> String {
    format!(
        "{}PROGRAM {program}\nCELL \"{}\"\n",
        comment(header),
        names.cell_file
    )
}

/// The paper's loop (section 3, its typo corrected): scan the line in index
/// order, and move a finished part on when the next device is free.
pub fn scan(header: &str, program: &str, names: &Names) -> String {
    let (part, parking) = (name(&names.part), name(&names.parking));
    format!(
        "{}MOVE EMPTY FROM {parking} TO M[0]\nLOOP\nFOR i = 0 TO N\n\
         IF M[i] EQ READY AND M[i+1] EQ FREE THEN\nMOVE EMPTY TO M[i]\n\
         PICKUP {part} AT M[i]\nMOVE HOLDING {part} TO M[i+1]\nPLACE {part} ON M[i+1]\n\
         START M[i+1]\nEND IF\nEND FOR\nEND LOOP\n",
        head(header, program, names)
    )
}

/// The generator's policy (eq. 28-33): the eligible device nearest to the
/// robot first.
pub fn nearest(header: &str, program: &str, names: &Names) -> String {
    let (part, parking) = (name(&names.part), name(&names.parking));
    format!(
        "{}MOVE EMPTY FROM {parking} TO M[0]\nLOOP\n\
         SELECT i IN 0..N NEAREST WHERE M[i] EQ READY AND M[i+1] EQ FREE\n\
         MOVE EMPTY TO M[i]\nPICKUP {part} AT M[i]\nMOVE HOLDING {part} TO M[i+1]\n\
         PLACE {part} ON M[i+1]\nSTART M[i+1]\nEND SELECT\nEND LOOP\n",
        head(header, program, names)
    )
}

/// The statements of activity A_i with the robot at device `at` (`None`:
/// at the parking position, the program's first move): the empty move
/// (none when the robot is at M_i already), a WAIT before unloading a
/// machine, PICKUP, the holding move, PLACE and, on a machine, START.
fn activity(out: &mut String, i: usize, at: Option<usize>, names: &Names) {
    let part = name(&names.part);
    let last = names.devices.len() - 1;
    let device = |j: usize| names.devices.get(j).map_or("?", String::as_str);
    out.push_str(&comment(&format!(
        "A_{i}: from {} (M[{i}]) to {} (M[{}])",
        device(i),
        device(i + 1),
        i + 1
    )));
    match at {
        None => out.push_str(&format!(
            "MOVE EMPTY FROM {} TO M[{i}]\n",
            name(&names.parking)
        )),
        Some(k) if k == i => {}
        Some(_) => out.push_str(&format!("MOVE EMPTY TO M[{i}]\n")),
    }
    if i >= 1 {
        out.push_str(&format!("WAIT FOR M[{i}] EQ READY\n"));
    }
    out.push_str(&format!(
        "PICKUP {part} AT M[{i}]\nMOVE HOLDING {part} TO M[{j}]\nPLACE {part} ON M[{j}]\n",
        j = i + 1
    ));
    if i + 1 < last {
        out.push_str(&format!("START M[{}]\n", i + 1));
    }
}

/// The prologue's activities: from the empty line to the state in which
/// `cycle` starts, with a part on each machine of
/// [`Cycle::occupied_at_start`]. The machines are filled from the last one
/// down, each by carrying a part from the feeder through the empty machines
/// before it (A_0, A_1, .., A_{j−1}), so that every PLACE finds its machine
/// free.
pub fn prologue(cycle: &Cycle) -> Vec<usize> {
    let mut acts = Vec::new();
    for &j in cycle.occupied_at_start().iter().rev() {
        acts.extend(0..j);
    }
    acts
}

/// The straight-line program of `cycle`: the prologue, then the cycle's
/// activities inside LOOP.
pub fn cycle_program(header: &str, program: &str, names: &Names, cycle: &Cycle) -> String {
    let mut out = head(header, program, names);
    let pro = prologue(cycle);
    let full = cycle.occupied_at_start();
    if !pro.is_empty() {
        let mut at = None;
        let list: Vec<String> = full.iter().map(|j| format!("M[{j}]")).collect();
        out.push_str(&comment(&format!(
            "Prologue: from the empty line to the state the cycle starts in, a part on {}.",
            list.join(", ")
        )));
        for &a in &pro {
            activity(&mut out, a, at, names);
            at = Some(a + 1);
        }
    } else {
        out.push_str(&format!(
            "MOVE EMPTY FROM {} TO M[0]\n",
            name(&names.parking)
        ));
    }
    out.push_str("LOOP\n");
    // In the LOOP the robot comes from the previous activity's device (on
    // the first pass, A_0's from where the prologue left it; A_0 always
    // moves, since no activity ends at the feeder).
    let mut prev = cycle.order.last().map(|&a| a + 1);
    for &a in &cycle.order {
        activity(&mut out, a, prev, names);
        prev = Some(a + 1);
    }
    out.push_str("END LOOP\n");
    out
}

/// `text` in the canonical layout of `torpl fmt`. The texts of this module
/// always parse; were one not to, it is returned as it is (and the tests,
/// which require formatted programs, fail).
pub fn canonical(text: &str) -> String {
    let parse = syntax::parse(FileId(0), text);
    fmt::format(&parse, text).unwrap_or_else(|| text.to_string())
}
