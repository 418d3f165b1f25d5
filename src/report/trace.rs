//! `torpl run --trace F.csv`: every event of the run as it happens, written
//! straight to the file (memory does not grow with the run).
//!
//! Columns: `time` (s), `model` (a device's name, or `robot`), `event`, and
//! `state` (the model's state after the event). Device events: `place`,
//! `pickup`, `start` (from the robot), `ready` (tooling ended), `failure`.
//! Robot events: each operation as it ends, `move empty A -> B`,
//! `move holding A -> B`, `pickup A`, `place B`, `start B` (a move and the
//! PICKUP or PLACE that follows it at once are one event, `; ` between them).

use crate::devs::Observer;
use crate::interp::{Interpreter, RobotState};
use crate::line::{
    DeviceEvent, DeviceOutput, DevicePhase, LineComponent, LineEvent, LineOutput, LineState,
    RobotOutput,
};
use crate::plan::MoveTimeSource;
use std::io::Write;

/// Writes the trace CSV to `out`; the first write error is kept and every
/// later write skipped.
pub struct Trace<W: Write> {
    out: W,
    positions: Vec<String>,
    parts: Vec<String>,
    devices: usize,
    pub error: Option<std::io::Error>,
}

/// `field` as a CSV field (quoted when it holds a comma, a quote or a line break).
fn csv(field: &str) -> String {
    if field.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", field.replace('"', "\"\""))
    } else {
        field.to_string()
    }
}

impl<W: Write> Trace<W> {
    /// A trace of a line whose positions (devices first) and parts have these
    /// names; writes the header row.
    pub fn new(mut out: W, positions: Vec<String>, parts: Vec<String>, devices: usize) -> Self {
        let error = writeln!(out, "time,model,event,state").err();
        Trace {
            out,
            positions,
            parts,
            devices,
            error,
        }
    }

    /// Flushes the file; the first error of the whole trace, if any.
    pub fn finish(mut self) -> Result<(), std::io::Error> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.flush()
    }

    fn name(&self, i: usize) -> &str {
        self.positions.get(i).map_or("?", String::as_str)
    }

    fn row(&mut self, t: f64, model: &str, event: &str, state: &str) {
        if self.error.is_some() {
            return;
        }
        if let Err(e) = writeln!(self.out, "{t},{},{},{}", csv(model), csv(event), csv(state)) {
            self.error = Some(e);
        }
    }

    fn robot_event(&self, out: &RobotOutput) -> String {
        let mut parts = Vec::new();
        if let Some(m) = out.moved {
            let how = if m.holding { "holding" } else { "empty" };
            parts.push(format!(
                "move {how} {} -> {}",
                self.name(m.from),
                self.name(m.to)
            ));
        }
        if let Some(op) = out.op {
            let what = match op.event {
                DeviceEvent::Pickup => "pickup",
                DeviceEvent::Place => "place",
                DeviceEvent::Start => "start",
            };
            parts.push(format!("{what} {}", self.name(op.device)));
        }
        parts.join("; ")
    }

    fn robot_state(&self, s: &RobotState) -> String {
        let hand = match s.hand {
            None => "empty".to_string(),
            Some(p) => format!(
                "holding {}",
                self.parts.get(p as usize).map_or("?", String::as_str)
            ),
        };
        format!("at {} {hand}", self.name(s.position as usize))
    }
}

fn device_state(s: &LineState<Box<RobotState>>) -> &'static str {
    match s {
        LineState::Device(d) => match d.phase {
            DevicePhase::Up(st) => st.torpl_name(),
            DevicePhase::Failing(_) | DevicePhase::Failed(_) => "FAILED",
        },
        _ => "",
    }
}

impl<W: Write, M: MoveTimeSource> Observer<LineComponent<Interpreter<M>>> for Trace<W> {
    fn internal(
        &mut self,
        t: f64,
        i: usize,
        y: Option<&LineOutput>,
        s: &LineState<Box<RobotState>>,
    ) {
        match (y, s) {
            (Some(LineOutput::Robot(out)), LineState::Robot(r)) => {
                let (event, state) = (self.robot_event(out), self.robot_state(r));
                self.row(t, "robot", &event, &state);
            }
            (Some(LineOutput::Device(o)), _) if i < self.devices => {
                let event = match o {
                    DeviceOutput::Ready => "ready",
                    DeviceOutput::Failure(_) => "failure",
                };
                let model = self.name(i).to_string();
                self.row(t, &model, event, device_state(s));
            }
            _ => {}
        }
    }

    fn external(
        &mut self,
        t: f64,
        j: usize,
        _from: usize,
        x: &LineEvent,
        s: &LineState<Box<RobotState>>,
    ) {
        if let (LineEvent::Device(e), true) = (x, j < self.devices) {
            let event = match e {
                DeviceEvent::Place => "place",
                DeviceEvent::Pickup => "pickup",
                DeviceEvent::Start => "start",
            };
            let model = self.name(j).to_string();
            self.row(t, &model, event, device_state(s));
        }
    }
}
