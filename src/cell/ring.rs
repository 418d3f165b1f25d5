//! Cell files for lines of any length, for tests and benchmarks: the feeder,
//! the machines and the output on a circle around the robot, a two-joint arm
//! that reaches them all, one part type `part`, and a `parking` position
//! above the robot, where it starts.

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
         torque_max = 80\n\n[[robot.link]]\nlength = 0.9\nmass = 4\n",
    );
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
}
