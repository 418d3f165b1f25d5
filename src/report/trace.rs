//! `torpl run --trace F.csv`: every event of the run as it happens, written
//! straight to the file (memory does not grow with the run).
//!
//! Columns: `time` (s), `model` (a device's name, or `robot`), `event`,
//! `state` (the model's state after the event) and `part` (the part the
//! event concerns, numbered 1, 2, ... in the order of their PICKUP at the
//! feeder, as in the report's `parts`; empty when none). Device events:
//! `place`, `pickup`, `start` (from the robot), `ready` (tooling ended),
//! `failure`. Robot events: each operation as it ends, `move empty A -> B`,
//! `move holding A -> B`, `pickup A`, `place B`, `start B` (a move and the
//! PICKUP or PLACE that follows it at once are one event, `; ` between
//! them); and as each move, PICKUP and PLACE begins, `begin move empty A ->
//! B`, `begin pickup A`, ... (START takes no time: its row is its end).
//! Rows are in time order, up to the run's last event.

use crate::devs::Observer;
use crate::interp::{Interpreter, Phase, RobotState};
use crate::line::{
    DeviceEvent, DeviceOp, DeviceOutput, DevicePhase, LineComponent, LineEvent, LineOutput,
    LineState, RobotOutput,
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
    /// The part on each device, and in the robot's hand.
    on: Vec<Option<u64>>,
    hand: Option<u64>,
    last_part: u64,
    /// The begin row of an operation that follows a move: (time, event, part).
    later: Option<(f64, String, Option<u64>)>,
    /// The operation whose begin rows were written last, and when.
    begun: Option<(f64, RobotOutput)>,
}

/// `field` as a CSV field (quoted when it holds a comma, a quote or a line break).
pub fn csv(field: &str) -> String {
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
        let error = writeln!(out, "time,model,event,state,part").err();
        Trace {
            out,
            positions,
            parts,
            devices,
            error,
            on: vec![None; devices],
            hand: None,
            last_part: 0,
            later: None,
            begun: None,
        }
    }

    /// Flushes the file; the first error of the whole trace, if any.
    pub fn finish(mut self) -> Result<(), std::io::Error> {
        // A begin row still deferred lies after the run's last event: the
        // run ended before that operation began.
        self.later = None;
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.flush()
    }

    fn name(&self, i: usize) -> &str {
        self.positions.get(i).map_or("?", String::as_str)
    }

    fn row(&mut self, t: f64, model: &str, event: &str, state: &str, part: Option<u64>) {
        self.flush_later(t);
        self.write(t, model, event, state, part);
    }

    fn write(&mut self, t: f64, model: &str, event: &str, state: &str, part: Option<u64>) {
        if self.error.is_some() {
            return;
        }
        let part = part.map_or(String::new(), |p| p.to_string());
        if let Err(e) = writeln!(
            self.out,
            "{t},{},{},{},{part}",
            csv(model),
            csv(event),
            csv(state)
        ) {
            self.error = Some(e);
        }
    }

    /// Writes the deferred begin row if it is due by `t`.
    fn flush_later(&mut self, t: f64) {
        if self.later.as_ref().is_some_and(|(at, _, _)| *at <= t)
            && let Some((at, event, part)) = self.later.take()
        {
            self.write(at, "robot", &event, "", part);
        }
    }

    /// The part an operation on device `j` concerns, before it happens.
    fn part_for(&self, op: &DeviceOp) -> Option<u64> {
        match op.event {
            DeviceEvent::Pickup if op.device == 0 => Some(self.last_part + 1),
            DeviceEvent::Pickup => self.on.get(op.device).copied().flatten(),
            DeviceEvent::Place => self.hand,
            DeviceEvent::Start => self.on.get(op.device).copied().flatten(),
        }
    }

    /// Moves the parts as the operation that ends does; the part it concerns.
    fn apply(&mut self, op: &DeviceOp) -> Option<u64> {
        let part = self.part_for(op);
        match op.event {
            DeviceEvent::Pickup => {
                if op.device == 0 {
                    self.last_part += 1;
                } else if let Some(p) = self.on.get_mut(op.device) {
                    *p = None;
                }
                self.hand = part;
            }
            DeviceEvent::Place => {
                if let Some(p) = self.on.get_mut(op.device) {
                    *p = part;
                }
                self.hand = None;
            }
            DeviceEvent::Start => {}
        }
        part
    }

    /// The begin rows of the operation the robot starts at `t`.
    fn begin(&mut self, t: f64, out: RobotOutput) {
        if self.begun == Some((t, out)) {
            return;
        }
        self.begun = Some((t, out));
        let mut at = t;
        if let Some(m) = out.moved {
            let how = if m.holding { "holding" } else { "empty" };
            let event = format!(
                "begin move {how} {} -> {}",
                self.name(m.from),
                self.name(m.to)
            );
            let part = if m.holding { self.hand } else { None };
            self.row(t, "robot", &event, "", part);
            at += m.duration;
        }
        if let Some(op) = out.op {
            let what = match op.event {
                DeviceEvent::Pickup => "pickup",
                DeviceEvent::Place => "place",
                DeviceEvent::Start => return,
            };
            let event = format!("begin {what} {}", self.name(op.device));
            let part = self.part_for(&op);
            if at <= t {
                self.row(t, "robot", &event, "", part);
            } else {
                self.later = Some((at, event, part));
            }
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
                let moved = out.moved.filter(|m| m.holding).and(self.hand);
                let part = out.op.map(|op| self.apply(&op)).unwrap_or(moved);
                self.row(t, "robot", &event, &state, part);
            }
            (Some(LineOutput::Device(o)), _) if i < self.devices => {
                let event = match o {
                    DeviceOutput::Ready => "ready",
                    DeviceOutput::Failure(_) => "failure",
                };
                let model = self.name(i).to_string();
                let part = self.on.get(i).copied().flatten();
                self.row(t, &model, event, device_state(s), part);
            }
            _ => {}
        }
        // The operation that begins now, after the one that ended (if any).
        if let LineState::Robot(r) = s {
            self.robot_began(t, r);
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
            let part = match e {
                DeviceEvent::Pickup => self.hand,
                _ => self.on.get(j).copied().flatten(),
            };
            self.row(t, &model, event, device_state(s), part);
        } else if let LineState::Robot(r) = s {
            self.robot_began(t, r);
        }
    }
}

impl<W: Write> Trace<W> {
    /// The begin rows of an operation the robot's state shows just begun.
    fn robot_began(&mut self, t: f64, r: &RobotState) {
        if let (Phase::Busy, Some(p)) = (r.phase, r.pending)
            && r.sigma == r.total
        {
            self.begin(t, p.out);
        }
    }
}
