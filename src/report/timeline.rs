//! The run's timeline for `torpl run --report`: an [`Observer`] of the line
//! that keeps what the Gantt chart (Fig. 10a) and the flow-time split
//! (Fig. 10b) draw, within a window of the run, in memory that does not grow
//! with the run.
//!
//! - Each device's states FREE / READY / WORKING (and LOADED, a READY part
//!   that waits for START; FAILED) and the robot's operations (move empty,
//!   move holding, pickup, place, idle) as bars in the window, each with the
//!   part it concerns. Parts are numbered 1, 2, ... in the order of their
//!   PICKUP at the feeder.
//! - Each part's flow time split into processing, transfer and waiting, as
//!   the transducer of the frame accounts for it ([`PartTimes`]): kept for
//!   the parts seen in the window, and summed over all parts into
//!   [`FlowStats`] (minimum, mean, maximum, and a histogram of flow times
//!   whose range doubles, to the left or the right, whenever a flow time
//!   falls outside it, so it stays [`BINS`] bins however long the run).
//!
//! The default window ([`Window::Steady`]) is two cycles of the run's second
//! half: it opens at the delivery that opens the cycle-time window (after
//! delivery ⌊N/2⌋ for `--details N`, the first delivery at or after H/2 for
//! `--horizon H`) and closes two deliveries later, or at the run's end.

use crate::devs::Observer;
use crate::line::frame::TransducerState;
use crate::line::{
    DeviceEvent, DeviceKind, DeviceOutput, DevicePhase, DeviceState, LineComponent, LineOutput,
    LineState, PartTimes, RobotModel, RobotOutput, Stop,
};
use serde::Serialize;

/// How many bins the flow-time histogram has.
pub const BINS: usize = 40;
/// At most this many bars are kept over all lanes (a long `--window`).
pub const MAX_BARS: usize = 4_000;
/// At most this many parts' flow times are kept for the window's bars.
pub const MAX_PARTS: usize = 200;
/// The deliveries the default window spans.
pub const CYCLES: u64 = 2;

/// Which part of the run the Gantt chart shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Window {
    /// Two cycles from the start of the cycle-time window (see the module).
    Steady,
    /// From T0 to T1, seconds (`--window T0..T1`).
    Times(f64, f64),
}

/// What a lane is doing in a bar.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Activity {
    Free,
    Ready,
    /// Holds a part that waits for START (shown READY by the sensor).
    Loaded,
    Working,
    Failed,
    MoveEmpty,
    MoveHolding,
    Pickup,
    Place,
    Idle,
}

impl Activity {
    /// The words the figures use.
    pub fn label(self) -> &'static str {
        match self {
            Activity::Free => "FREE",
            Activity::Ready => "READY",
            Activity::Loaded => "READY (loaded, waits for START)",
            Activity::Working => "WORKING",
            Activity::Failed => "FAILED",
            Activity::MoveEmpty => "move empty",
            Activity::MoveHolding => "move holding",
            Activity::Pickup => "pickup",
            Activity::Place => "place",
            Activity::Idle => "idle",
        }
    }

    fn of(state: DeviceState) -> Activity {
        match state {
            DeviceState::Free => Activity::Free,
            DeviceState::Ready => Activity::Ready,
            DeviceState::Loaded => Activity::Loaded,
            DeviceState::Working => Activity::Working,
        }
    }
}

/// One bar of a lane, from `start` to `end` seconds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Bar {
    pub start: f64,
    pub end: f64,
    pub activity: Activity,
    /// The part on the device or in the robot's hand (numbered from 1).
    pub part: Option<u64>,
}

/// One lane of the Gantt chart: a device or the robot.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Lane {
    pub name: String,
    pub bars: Vec<Bar>,
}

/// The Gantt chart's data (Fig. 10a): the window and one lane per device,
/// then the robot's.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Gantt {
    pub start: f64,
    pub end: f64,
    pub lanes: Vec<Lane>,
    /// True when [`MAX_BARS`] cut the window short.
    pub truncated: bool,
}

/// One part's flow time split.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PartFlow {
    pub part: u64,
    #[serde(flatten)]
    pub times: PartTimes,
}

/// Minimum, mean and maximum of one figure over all delivered parts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Spread {
    pub min: f64,
    pub mean: f64,
    pub max: f64,
}

/// The flow times over all delivered parts.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct FlowStats {
    pub count: u64,
    pub flow: Spread,
    pub processing: Spread,
    pub transfer: Spread,
    pub waiting: Spread,
    /// Bin i counts the flow times in [origin + i·width, origin + (i+1)·width).
    pub bin_origin: f64,
    pub bin_width: f64,
    pub bins: Vec<u64>,
}

/// The figures' data the timeline gathered.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Timeline {
    pub gantt: Gantt,
    /// The parts of the window's bars that were delivered, in order of delivery.
    pub parts: Vec<PartFlow>,
    pub flow: FlowStats,
}

/// Sums of one figure, for a [`Spread`].
#[derive(Clone, Copy, Debug)]
struct Sum {
    min: f64,
    max: f64,
    total: f64,
}

impl Default for Sum {
    fn default() -> Self {
        Sum {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            total: 0.0,
        }
    }
}

impl Sum {
    fn add(&mut self, x: f64) {
        self.min = self.min.min(x);
        self.max = self.max.max(x);
        self.total += x;
    }

    fn spread(&self, n: u64) -> Spread {
        if n == 0 {
            return Spread::default();
        }
        Spread {
            min: self.min,
            mean: self.total / n as f64,
            max: self.max,
        }
    }
}

/// When the window opens.
#[derive(Clone, Copy, Debug)]
enum Opens {
    /// At delivery h (h = 0: at time 0).
    Delivery(u64),
    /// At the first delivery at or after this time.
    FromTime(f64),
}

/// The observer that builds a [`Timeline`]; see the module.
#[derive(Clone, Debug)]
pub struct Recorder {
    kinds: Vec<DeviceKind>,
    names: Vec<String>,
    opens: Opens,
    start: Option<f64>,
    end: Option<f64>,
    /// The delivery that opened the window.
    opened_at: u64,
    deliveries: u64,
    /// Each device's current bar: activity, since, part.
    current: Vec<(Activity, f64, Option<u64>)>,
    on: Vec<Option<u64>>,
    hand: Option<u64>,
    last_part: u64,
    /// The part the robot's last PLACE at the output delivered.
    delivered: Option<u64>,
    robot_mark: f64,
    lanes: Vec<Vec<Bar>>,
    bars: usize,
    truncated: bool,
    /// Parts seen in the window, not yet delivered.
    wanted: Vec<u64>,
    parts: Vec<PartFlow>,
    seen: u64,
    sums: [Sum; 4],
    bin_origin: f64,
    bin_width: f64,
    bins: Vec<u64>,
}

impl Recorder {
    /// A recorder for a line of devices of these kinds, whose positions have
    /// these names (devices first), run until `stop`, drawing `window`.
    pub fn new(kinds: Vec<DeviceKind>, names: Vec<String>, stop: Stop, window: Window) -> Self {
        let (opens, start, end) = match window {
            Window::Times(t0, t1) => (Opens::Delivery(0), Some(t0), Some(t1.max(t0))),
            Window::Steady => match stop {
                Stop::Parts(n) if n / 2 == 0 => (Opens::Delivery(0), Some(0.0), None),
                Stop::Parts(n) => (Opens::Delivery(n / 2), None, None),
                Stop::Horizon(h) => (Opens::FromTime(h.max(0.0) / 2.0), None, None),
            },
        };
        let n = kinds.len();
        let current = kinds
            .iter()
            .map(|k| {
                let a = match k {
                    DeviceKind::Feeder => Activity::Ready,
                    _ => Activity::Free,
                };
                (a, 0.0, None)
            })
            .collect();
        Recorder {
            kinds,
            names,
            opens,
            start,
            end,
            opened_at: 0,
            deliveries: 0,
            current,
            on: vec![None; n],
            hand: None,
            last_part: 0,
            delivered: None,
            robot_mark: 0.0,
            lanes: vec![Vec::new(); n + 1],
            bars: 0,
            truncated: false,
            wanted: Vec::new(),
            parts: Vec::new(),
            seen: 0,
            sums: [Sum::default(); 4],
            bin_origin: 0.0,
            bin_width: 0.0,
            bins: vec![0; BINS],
        }
    }

    /// Keeps the bar on `lane` if it overlaps the window (clipped to it).
    fn keep(&mut self, lane: usize, start: f64, end: f64, activity: Activity, part: Option<u64>) {
        let Some(t0) = self.start else { return };
        let t1 = self.end.unwrap_or(f64::INFINITY);
        let (lo, hi) = (start.max(t0), end.min(t1));
        if hi <= lo {
            return;
        }
        if self.bars >= MAX_BARS {
            self.truncated = true;
            return;
        }
        self.bars += 1;
        self.lanes[lane].push(Bar {
            start: lo,
            end: hi,
            activity,
            part,
        });
        if let Some(p) = part
            && !self.wanted.contains(&p)
            && self.wanted.len() + self.parts.len() < MAX_PARTS
            && !self.parts.iter().any(|f| f.part == p)
        {
            self.wanted.push(p);
        }
    }

    fn device_now(&mut self, t: f64, j: usize, activity: Activity) {
        let (old, since, part) = self.current[j];
        let new_part = if activity == Activity::Free {
            None
        } else {
            self.on[j]
        };
        if old == activity && part == new_part {
            return;
        }
        self.keep(j, since, t, old, part);
        self.current[j] = (activity, t, new_part);
    }

    fn robot(&mut self, t: f64, out: &RobotOutput) {
        let r = self.kinds.len();
        let op_start = out.op.map_or(t, |o| t - o.duration);
        if let Some(m) = out.moved {
            let move_start = op_start - m.duration;
            self.keep(r, self.robot_mark, move_start, Activity::Idle, None);
            let (activity, part) = if m.holding {
                (Activity::MoveHolding, self.hand)
            } else {
                (Activity::MoveEmpty, None)
            };
            self.keep(r, move_start, op_start, activity, part);
            self.robot_mark = self.robot_mark.max(op_start);
        }
        let Some(op) = out.op else { return };
        self.keep(r, self.robot_mark, op_start, Activity::Idle, None);
        self.robot_mark = self.robot_mark.max(t);
        let j = op.device;
        let Some(&kind) = self.kinds.get(j) else {
            return;
        };
        match op.event {
            DeviceEvent::Pickup => {
                let part = if kind == DeviceKind::Feeder {
                    self.last_part += 1;
                    Some(self.last_part)
                } else {
                    self.on[j].take()
                };
                self.keep(r, op_start, t, Activity::Pickup, part);
                self.hand = part;
            }
            DeviceEvent::Place => {
                let part = self.hand.take();
                self.keep(r, op_start, t, Activity::Place, part);
                if kind == DeviceKind::Output {
                    self.deliver(t, part);
                } else {
                    self.on[j] = part;
                }
            }
            DeviceEvent::Start => {}
        }
    }

    fn deliver(&mut self, t: f64, part: Option<u64>) {
        self.deliveries += 1;
        self.delivered = part;
        if self.start.is_none() {
            let opens = match self.opens {
                Opens::Delivery(h) => self.deliveries == h,
                Opens::FromTime(t0) => t >= t0,
            };
            if opens {
                self.start = Some(t);
                self.opened_at = self.deliveries;
            }
        } else if self.end.is_none() && self.deliveries >= self.opened_at + CYCLES {
            self.end = Some(t);
        }
    }

    fn part_done(&mut self, times: PartTimes) {
        self.seen += 1;
        let values = [
            times.flow(),
            times.processing,
            times.transfer,
            times.waiting,
        ];
        for (sum, v) in self.sums.iter_mut().zip(values) {
            sum.add(v);
        }
        self.bin(times.flow());
        if let Some(p) = self.delivered
            && let Some(i) = self.wanted.iter().position(|&w| w == p)
        {
            self.wanted.swap_remove(i);
            self.parts.push(PartFlow { part: p, times });
        }
    }

    /// Counts a flow time in the histogram. The first one opens a narrow
    /// range at itself; a flow time outside the range doubles it, towards
    /// the flow time, merging pairs of bins, until it fits.
    fn bin(&mut self, flow: f64) {
        if !flow.is_finite() {
            return;
        }
        if self.bin_width == 0.0 {
            self.bin_origin = flow;
            self.bin_width = (flow.abs() * 1e-3).max(1e-6);
        }
        let span = |w: f64| w * BINS as f64;
        while flow < self.bin_origin || flow >= self.bin_origin + span(self.bin_width) {
            let merged: Vec<u64> = self.bins.chunks(2).map(|c| c.iter().sum()).collect();
            self.bins.fill(0);
            if flow < self.bin_origin {
                // The old range becomes the new range's right half.
                self.bins[BINS / 2..].copy_from_slice(&merged);
                self.bin_origin -= span(self.bin_width);
            } else {
                self.bins[..BINS / 2].copy_from_slice(&merged);
            }
            self.bin_width *= 2.0;
        }
        // origin <= flow < origin + width · BINS: the index is below BINS.
        let i = (((flow - self.bin_origin) / self.bin_width) as usize).min(BINS - 1);
        self.bins[i] += 1;
    }

    /// The timeline of a run that ended at `sim_time`.
    pub fn finish(mut self, sim_time: f64) -> Timeline {
        let end = self.end.unwrap_or(sim_time).min(sim_time);
        if self.end.is_none() {
            self.end = Some(end);
        }
        for j in 0..self.kinds.len() {
            let (a, since, part) = self.current[j];
            self.keep(j, since, sim_time, a, part);
        }
        let r = self.kinds.len();
        self.keep(r, self.robot_mark, sim_time, Activity::Idle, None);
        let start = self.start.unwrap_or(end).min(end);
        let mut names = self.names;
        names.truncate(self.kinds.len());
        names.push("robot".to_string());
        let lanes = names
            .into_iter()
            .zip(self.lanes)
            .map(|(name, bars)| Lane { name, bars })
            .collect();
        let n = self.seen;
        Timeline {
            gantt: Gantt {
                start,
                end,
                lanes,
                truncated: self.truncated,
            },
            parts: self.parts,
            flow: FlowStats {
                count: n,
                flow: self.sums[0].spread(n),
                processing: self.sums[1].spread(n),
                transfer: self.sums[2].spread(n),
                waiting: self.sums[3].spread(n),
                bin_origin: self.bin_origin,
                bin_width: self.bin_width,
                bins: if n == 0 { Vec::new() } else { self.bins },
            },
        }
    }
}

impl<R: RobotModel> Observer<LineComponent<R>> for Recorder {
    fn internal(&mut self, t: f64, i: usize, y: Option<&LineOutput>, s: &LineState<R::S>) {
        match (y, s) {
            (Some(LineOutput::Robot(out)), LineState::Robot(_)) => self.robot(t, out),
            (Some(LineOutput::Device(o)), LineState::Device(d)) if i < self.kinds.len() => {
                let a = match (o, d.phase) {
                    (DeviceOutput::Ready, DevicePhase::Up(st)) => Activity::of(st),
                    _ => Activity::Failed,
                };
                self.device_now(t, i, a);
            }
            _ => {}
        }
    }

    fn external(
        &mut self,
        t: f64,
        j: usize,
        _from: usize,
        _x: &crate::line::LineEvent,
        s: &LineState<R::S>,
    ) {
        match s {
            LineState::Device(d) if j < self.kinds.len() => {
                let a = match d.phase {
                    DevicePhase::Up(st) => Activity::of(st),
                    DevicePhase::Failing(_) | DevicePhase::Failed(_) => Activity::Failed,
                };
                self.device_now(t, j, a);
            }
            LineState::Transducer(ts) => self.transducer(ts),
            _ => {}
        }
    }
}

impl Recorder {
    fn transducer(&mut self, ts: &TransducerState) {
        if ts.deliveries() > self.seen
            && let Some(p) = ts.last_part()
        {
            self.part_done(p);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::line::{Generator, LineSpec, MoveMatrix, simulate};

    /// Feeder, one machine of tooling 10 s, output; pickup and place 1 s,
    /// every move 2 s.
    fn one_machine() -> (LineSpec, MoveMatrix) {
        let spec = LineSpec::new(vec![0.0, 10.0, 0.0], vec![1.0; 3], vec![1.0; 3]);
        // The diagonal is never moved along.
        let m = vec![2.0; 9];
        let moves = MoveMatrix::new(3, m.clone(), m).expect("square matrices");
        (spec, moves)
    }

    fn record(stop: Stop, window: Window) -> Timeline {
        let (spec, moves) = one_machine();
        let robot = Generator::new(&spec, &moves).expect("a valid line");
        let rec = Recorder::new(
            spec.kinds().collect(),
            vec!["feeder".into(), "mill".into(), "out".into()],
            stop,
            window,
        );
        let (report, rec) = simulate(&spec, robot, stop, rec).expect("a valid line");
        rec.finish(report.sim_time)
    }

    #[test]
    fn lanes_cover_the_window_without_gaps_or_overlaps() {
        let tl = record(Stop::Parts(10), Window::Steady);
        let g = &tl.gantt;
        assert_eq!(g.lanes.len(), 4);
        assert_eq!(g.lanes[3].name, "robot");
        assert!(g.end > g.start);
        for lane in &g.lanes {
            let mut t = g.start;
            for b in &lane.bars {
                assert!((b.start - t).abs() < 1e-9, "{}: gap at {t}", lane.name);
                t = b.end;
            }
            assert!((t - g.end).abs() < 1e-9, "{} ends at {t}", lane.name);
        }
    }

    #[test]
    fn the_machine_works_for_its_tooling_time() {
        let tl = record(Stop::Parts(10), Window::Times(0.0, 1000.0));
        let mill = &tl.gantt.lanes[1];
        let working: Vec<&Bar> = mill
            .bars
            .iter()
            .filter(|b| b.activity == Activity::Working)
            .collect();
        assert_eq!(working.len(), 10);
        for b in &working {
            assert!((b.end - b.start - 10.0).abs() < 1e-9);
        }
        // The generator starts at the output: part 1 is reached at 2 s,
        // picked (1 s), moved holding to the mill (2 s) and placed (1 s):
        // the mill works on it from 6 s to 16 s.
        assert_eq!(working[0].part, Some(1));
        assert!((working[0].start - 6.0).abs() < 1e-9);
        let robot = &tl.gantt.lanes[3];
        let first: Vec<(Activity, f64, Option<u64>)> = robot.bars[..4]
            .iter()
            .map(|b| (b.activity, b.start, b.part))
            .collect();
        assert_eq!(
            first,
            [
                (Activity::MoveEmpty, 0.0, None),
                (Activity::Pickup, 2.0, Some(1)),
                (Activity::MoveHolding, 3.0, Some(1)),
                (Activity::Place, 5.0, Some(1)),
            ]
        );
    }

    #[test]
    fn part_splits_add_up_to_their_flow_times() {
        let tl = record(Stop::Parts(10), Window::Steady);
        assert!(!tl.parts.is_empty());
        for p in &tl.parts {
            let t = p.times;
            let sum = t.processing + t.transfer + t.waiting;
            assert!(
                (sum - t.flow()).abs() < 1e-9,
                "part {}: {sum} vs {}",
                p.part,
                t.flow()
            );
            assert!((t.processing - 10.0).abs() < 1e-9);
        }
        assert_eq!(tl.flow.count, 10);
        assert_eq!(tl.flow.bins.iter().sum::<u64>(), 10);
        assert!(tl.flow.flow.min <= tl.flow.flow.mean && tl.flow.flow.mean <= tl.flow.flow.max);
    }

    #[test]
    fn the_steady_window_spans_two_deliveries_of_the_second_half() {
        let tl = record(Stop::Parts(10), Window::Steady);
        let robot = &tl.gantt.lanes[3];
        let out_places = robot
            .bars
            .iter()
            .filter(|b| b.activity == Activity::Place)
            .count();
        // Two cycles: places at the mill and at the output, one of each per
        // cycle.
        assert_eq!(out_places, 4);
        // Part 5 is delivered at the window's start, so none before 6 is
        // picked in it; parts 6 and 7 are delivered in it.
        let delivered: Vec<u64> = tl.parts.iter().map(|p| p.part).collect();
        assert!(
            delivered.contains(&6) && delivered.contains(&7),
            "{delivered:?}"
        );
    }

    #[test]
    fn the_histogram_widens_and_keeps_every_count() {
        let mut rec = Recorder::new(vec![], vec![], Stop::Parts(1), Window::Steady);
        let flows = [500.0, 501.0, 499.5, 1000.0, 0.0, 730.0];
        for f in flows {
            rec.bin(f);
        }
        assert_eq!(rec.bins.len(), BINS);
        assert_eq!(rec.bins.iter().sum::<u64>(), 6);
        let (o, w) = (rec.bin_origin, rec.bin_width);
        assert!(
            o <= 0.0 && o + w * BINS as f64 > 1000.0,
            "{o} + {BINS} × {w}"
        );
        // Every flow time is counted in the bin that covers it.
        for f in flows {
            let i = ((f - o) / w) as usize;
            assert!(rec.bins[i] > 0, "{f} is not in bin {i}");
        }
        // Narrow flows keep narrow bins: 3 flow times within 2 s of 500.
        let mut narrow = Recorder::new(vec![], vec![], Stop::Parts(1), Window::Steady);
        for f in [500.0, 501.0, 499.5] {
            narrow.bin(f);
        }
        assert!(narrow.bin_width <= 1.0, "{}", narrow.bin_width);
    }
}
