//! Cell files for lines of any length, for tests and benchmarks: the feeder,
//! the machines and the output on a circle around the robot, a two-joint arm
//! that reaches them all, one part type `part`, and a `parking` position
//! above the robot, where it starts. [`ring_cell_text_with_moves`] adds a
//! `[[motion.override]]` for every move, for lines with arbitrary move times.

use std::fmt::Write;

/// The text of a cell file named `name` whose machines `M1..MN` have the
/// tooling times `tooling` (s) and start on `signal` (by machine index 1..N)
/// rather than on PLACE.
pub fn ring_cell_text(name: &str, tooling: &[f64], signal: &[usize]) -> String {
    let mut s = format!(
        "name = \"{name}\"\n\n[[part]]\nname = \"part\"\nmass = 1\nsize = [0.1, 0.1, 0.1]\n"
    );
    let count = tooling.len() + 2;
    for j in 0..count {
        // Devices spread over 300 degrees, 0.8 m from the robot's axis.
        let angle = (j as f64 / (count - 1) as f64 * 300.0 - 150.0).to_radians();
        let (x, y) = (0.8 * angle.cos(), 0.8 * angle.sin());
        let (kind, device) = match j {
            0 => ("feeder", "I".to_string()),
            j if j == count - 1 => ("output", "O".to_string()),
            j => ("machine", format!("M{j}")),
        };
        // Writing to a String cannot fail.
        let _ = write!(
            s,
            "\n[[device]]\nname = \"{device}\"\nkind = \"{kind}\"\nposition = [{x:.4}, {y:.4}, 0.3]\n"
        );
        if kind == "machine" {
            let _ = writeln!(s, "tooling_time = {}", tooling[j - 1]);
            if signal.contains(&j) {
                let _ = writeln!(s, "start = \"signal\"");
            }
        }
    }
    s.push_str(
        "\n[[position]]\nname = \"parking\"\nposition = [0.0, 0.0, 1.1]\n\
         \n[robot]\nbase_height = 0.3\nlink_radius = 0.05\npickup_time = 1\nplace_time = 1\n\
         parking = \"parking\"\n\n[[robot.joint]]\nmin_deg = -180\nmax_deg = 180\nstep_deg = 1\n\
         torque_max = 50\n\n[[robot.joint]]\nmin_deg = -90\nmax_deg = 90\nstep_deg = 1\n\
         torque_max = 80\n\n[[robot.link]]\nlength = 0.8\nmass = 4\n",
    );
    s
}

/// The names of a ring cell's positions in the cell's order: `I`, `M1`..`MN`,
/// `O`, `parking`.
pub fn ring_position_names(machines: usize) -> Vec<String> {
    let mut names = vec!["I".to_string()];
    names.extend((1..=machines).map(|j| format!("M{j}")));
    names.push("O".to_string());
    names.push("parking".to_string());
    names
}

/// [`ring_cell_text`] with every move's time given: `moves(from, to,
/// holding)` over the position indices of [`ring_position_names`] (devices
/// first, then `parking`), as one override per move between distinct
/// positions (seconds, finite and >= 0).
pub fn ring_cell_text_with_moves(
    name: &str,
    tooling: &[f64],
    signal: &[usize],
    moves: impl Fn(usize, usize, bool) -> f64,
) -> String {
    let mut s = ring_cell_text(name, tooling, signal);
    let names = ring_position_names(tooling.len());
    s.push_str("\n[motion]\ncriterion = \"time\"\n");
    for (i, from) in names.iter().enumerate() {
        for (j, to) in names.iter().enumerate() {
            if i == j {
                continue;
            }
            for holding in [false, true] {
                let _ = write!(
                    s,
                    "\n[[motion.override]]\nfrom = \"{from}\"\nto = \"{to}\"\nholding = {holding}\ntime = {:?}\n",
                    moves(i, j, holding)
                );
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diag::FileId;

    #[test]
    fn ring_cells_are_valid_lines_of_the_asked_length() {
        for n in [1, 2, 5, 10] {
            let tooling: Vec<f64> = (0..n).map(|i| 10.0 * (i + 1) as f64).collect();
            let text = ring_cell_text("ring", &tooling, &[1]);
            let cell = crate::cell::parse(FileId(0), &text).expect("a valid cell");
            assert_eq!(cell.machines(), n);
            assert_eq!(cell.devices[n].tooling_time, 10.0 * n as f64);
            assert_eq!(cell.devices[1].start, crate::cell::StartMode::Signal);
        }
    }

    #[test]
    fn ring_cells_with_moves_override_every_move() {
        let text = ring_cell_text_with_moves("ring", &[5.0, 6.0], &[], |i, j, h| {
            (i * 10 + j) as f64 + if h { 0.5 } else { 0.0 }
        });
        let cell = crate::cell::parse(FileId(0), &text).expect("a valid cell");
        assert_eq!(cell.motion.overrides.len(), 5 * 4 * 2);
        assert_eq!(cell.move_override("M1", "parking", true), Some(14.5));
        assert_eq!(cell.move_override("parking", "I", false), Some(40.0));
    }
}
