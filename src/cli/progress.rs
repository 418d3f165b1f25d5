//! Progress on standard error for long commands, when it is a terminal
//! (indicatif): a bar of the details delivered (or of the simulated time
//! against the horizon) for `torpl run`, a spinner with the elapsed time
//! for `torpl synth`. Piped or redirected, nothing is drawn.

use crate::devs::Observer;
use crate::line::{DeviceEvent, LineComponent, LineOutput, RobotModel, Stop};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

fn target() -> ProgressDrawTarget {
    if std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    }
}

/// A spinner with `message` and the elapsed time, ticking on its own.
pub fn spinner(message: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(None, target());
    if let Ok(style) = ProgressStyle::with_template("{spinner} {msg} ({elapsed})") {
        bar.set_style(style);
    }
    bar.set_message(message.to_string());
    if !bar.is_hidden() {
        bar.enable_steady_tick(std::time::Duration::from_millis(120));
    }
    bar
}

/// The progress of a run: an observer of the line that counts deliveries
/// (a PLACE on the output, device `output`) or follows the clock.
pub struct RunProgress {
    bar: ProgressBar,
    output: usize,
    stop: Stop,
    delivered: u64,
    /// The bar is redrawn at most every this many events.
    events: u32,
}

impl RunProgress {
    /// A bar for a run of a line of `devices` devices until `stop`; `None`
    /// when standard error is no terminal (nothing would be drawn).
    pub fn new(devices: usize, stop: Stop) -> Option<RunProgress> {
        if !std::io::stderr().is_terminal() {
            return None;
        }
        let (len, template) = match stop {
            Stop::Parts(n) => (n, "{bar:40} {pos}/{len} details ({elapsed}, {eta} left)"),
            Stop::Horizon(h) => (h as u64, "{bar:40} {pos}/{len} s simulated ({elapsed})"),
        };
        let bar = ProgressBar::with_draw_target(Some(len), target());
        if let Ok(style) = ProgressStyle::with_template(template) {
            bar.set_style(style);
        }
        Some(RunProgress {
            bar,
            output: devices.saturating_sub(1),
            stop,
            delivered: 0,
            events: 0,
        })
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl<R: RobotModel> Observer<LineComponent<R>> for RunProgress {
    fn internal(
        &mut self,
        t: f64,
        _i: usize,
        y: Option<&LineOutput>,
        _s: &crate::line::LineState<R::S>,
    ) {
        if let Some(LineOutput::Robot(out)) = y
            && out
                .op
                .is_some_and(|op| op.event == DeviceEvent::Place && op.device == self.output)
        {
            self.delivered += 1;
        }
        self.events = self.events.wrapping_add(1);
        if self.events.is_multiple_of(4096) {
            match self.stop {
                Stop::Parts(_) => self.bar.set_position(self.delivered),
                Stop::Horizon(_) => self.bar.set_position(t as u64),
            }
        }
    }
}
