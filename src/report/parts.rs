//! The report's `parts`: every delivered part's flow time split
//! ([`PartTimes`]), in order of delivery, as the frame's transducer accounts
//! for it. One entry per part: `--no-parts` leaves the list out of long runs.

use crate::devs::Observer;
use crate::line::{LineComponent, LineEvent, LineState, PartTimes, RobotModel};

/// The observer that keeps every delivered part's times.
#[derive(Clone, Debug, Default)]
pub struct PartLog {
    pub parts: Vec<PartTimes>,
}

impl<R: RobotModel> Observer<LineComponent<R>> for PartLog {
    #[inline]
    fn external(&mut self, _t: f64, _j: usize, _from: usize, _x: &LineEvent, s: &LineState<R::S>) {
        if let LineState::Transducer(ts) = s
            && ts.deliveries() > self.parts.len() as u64
            && let Some(p) = ts.last_part()
        {
            self.parts.push(p);
        }
    }
}
