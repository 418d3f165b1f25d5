//! The experimental frame (Fig. 3) around the line: the coupled model of the
//! devices, a robot model (the generator or another [`RobotModel`]), the
//! transducer that collects the report's figures as the run goes, and the
//! acceptor that ends the run; and the [`Report`] (TORPL.md section 5).
//!
//! Components: device j is component j (0..=F), then the robot, the
//! transducer and the acceptor. SELECT takes the devices first, in line
//! order, then the robot (TORPL.md section 2: at equal times device
//! completions come before the robot decides). Influences: the robot reaches
//! every device (Z_Rj: its operation on j, e0 for the others, eq. 31-33), the
//! transducer and the acceptor; each device reaches the robot, the transducer
//! and the acceptor.
//!
//! The transducer's memory does not grow with the number of parts or events:
//! it keeps per-device and per-move-pair sums and one record per part still
//! on the line (at most one per device and one in the robot's hand).

use super::device::{
    DeviceEvent, DeviceKind, DeviceModel, DeviceModelState, DeviceOutput, DeviceState, Failure,
    LineView, Varies,
};
use super::generator::Generator;
use super::robot::{RobotInput, RobotModel, RobotOutput, RobotTimes};
use super::spec::{LineSpec, MoveTimes, SpecError};
use crate::devs::{Atomic, CoupledBuilder, Observer, Simulator, Translate, route_each};

/// When a run ends (besides a Failure, or a robot that never acts again).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop {
    /// After this many parts are delivered to the output (`--details N`).
    Parts(u64),
    /// At this time, seconds (`--horizon S`); events at the horizon count.
    Horizon(f64),
}

/// An input event anywhere in the line's coupled model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LineEvent {
    /// For a device: e1, e2 or START.
    Device(DeviceEvent),
    /// For the robot.
    Robot(RobotInput),
    /// For the transducer and the acceptor: what the robot did.
    RobotDid(RobotOutput),
    /// For the transducer and the acceptor: what device j emitted.
    DeviceDid(usize, DeviceOutput),
}

/// An output anywhere in the line's coupled model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LineOutput {
    Device(DeviceOutput),
    Robot(RobotOutput),
}

/// A component of the line's coupled model.
#[derive(Clone, Debug)]
pub enum LineComponent<R> {
    Device(DeviceModel),
    Robot(R),
    Transducer(Transducer),
    Acceptor(Acceptor),
}

/// A component's state.
#[derive(Clone, Debug, PartialEq)]
pub enum LineState<RS> {
    Device(DeviceModelState),
    Robot(RS),
    /// Boxed: it is large, and the other states are a few bytes.
    Transducer(Box<TransducerState>),
    Acceptor(AcceptorState),
}

impl<R: RobotModel> Atomic for LineComponent<R> {
    type X = LineEvent;
    type Y = LineOutput;
    type S = LineState<R::S>;

    fn initial_state(&self) -> Self::S {
        match self {
            LineComponent::Device(m) => LineState::Device(m.initial_state()),
            LineComponent::Robot(r) => LineState::Robot(r.initial_state()),
            LineComponent::Transducer(t) => LineState::Transducer(Box::new(t.initial_state())),
            LineComponent::Acceptor(a) => LineState::Acceptor(a.initial_state()),
        }
    }

    #[inline]
    fn delta_int(&self, s: &mut Self::S) {
        match (self, s) {
            (LineComponent::Device(m), LineState::Device(s)) => m.delta_int(s),
            (LineComponent::Robot(r), LineState::Robot(s)) => r.delta_int(s),
            // The transducer and the acceptor are passive; component and
            // state kinds always match (the states come from initial_state).
            _ => {}
        }
    }

    #[inline]
    fn delta_ext(&self, s: &mut Self::S, elapsed: f64, x: &LineEvent) {
        match (self, s, x) {
            (LineComponent::Device(m), LineState::Device(s), LineEvent::Device(x)) => {
                m.delta_ext(s, elapsed, x)
            }
            (LineComponent::Robot(r), LineState::Robot(s), LineEvent::Robot(x)) => {
                r.delta_ext(s, elapsed, x)
            }
            (LineComponent::Transducer(t), LineState::Transducer(s), x) => {
                t.delta_ext(s, elapsed, x)
            }
            (LineComponent::Acceptor(a), LineState::Acceptor(s), x) => a.delta_ext(s, elapsed, x),
            // LineCoupling sends each component only the events of its kind.
            _ => {}
        }
    }

    #[inline]
    fn lambda(&self, s: &Self::S) -> Option<LineOutput> {
        match (self, s) {
            (LineComponent::Device(m), LineState::Device(s)) => m.lambda(s).map(LineOutput::Device),
            (LineComponent::Robot(r), LineState::Robot(s)) => r.lambda(s).map(LineOutput::Robot),
            _ => None,
        }
    }

    #[inline]
    fn ta(&self, s: &Self::S) -> f64 {
        match (self, s) {
            (LineComponent::Device(m), LineState::Device(s)) => m.ta(s),
            (LineComponent::Robot(r), LineState::Robot(s)) => r.ta(s),
            _ => f64::INFINITY,
        }
    }
}

/// The output translations Z_ij of the line's coupled model (eq. 14, 31-33).
#[derive(Clone, Copy, Debug)]
pub struct LineCoupling {
    /// F + 1; the robot is component `devices`.
    devices: usize,
}

impl LineCoupling {
    fn robot(self) -> usize {
        self.devices
    }
    fn transducer(self) -> usize {
        self.devices + 1
    }
    fn acceptor(self) -> usize {
        self.devices + 2
    }
}

impl<R: RobotModel> Translate<LineComponent<R>> for LineCoupling {
    #[inline]
    fn translate(&self, from: usize, to: usize, y: &LineOutput) -> Option<LineEvent> {
        match *y {
            LineOutput::Robot(out) => {
                if to < self.devices {
                    // Z_Rj (eq. 32-33): the operation for device j, e0 for the rest.
                    out.op
                        .filter(|op| op.device == to)
                        .map(|op| LineEvent::Device(op.event))
                } else if to == self.acceptor() {
                    let delivery = out.op.is_some_and(|op| {
                        op.event == DeviceEvent::Place && op.device == self.devices - 1
                    });
                    delivery.then_some(LineEvent::RobotDid(out))
                } else {
                    Some(LineEvent::RobotDid(out))
                }
            }
            LineOutput::Device(o) => match o {
                DeviceOutput::Ready if to == self.robot() => {
                    Some(LineEvent::Robot(RobotInput::Ready(from)))
                }
                DeviceOutput::Ready if to == self.transducer() => {
                    Some(LineEvent::DeviceDid(from, o))
                }
                DeviceOutput::Failure(_) if to != self.robot() => {
                    Some(LineEvent::DeviceDid(from, o))
                }
                _ => None,
            },
        }
    }

    /// As the default, without asking every device about a robot output:
    /// [`simulate_run`] makes I_R the devices in line order, then the
    /// transducer and the acceptor, so the one device of the robot's
    /// operation comes first, then the transducer, then the acceptor on a
    /// delivery (any other set of influences takes the default's way).
    #[inline]
    fn route(
        &self,
        from: usize,
        influences: &[u32],
        y: &LineOutput,
        mut deliver: impl FnMut(usize, LineEvent),
    ) {
        let LineOutput::Robot(out) = *y else {
            return route_each::<LineComponent<R>, _>(self, from, influences, y, deliver);
        };
        if influences.len() != self.devices + 2 {
            return route_each::<LineComponent<R>, _>(self, from, influences, y, deliver);
        }
        if let Some(op) = out.op
            && op.device < self.devices
        {
            deliver(op.device, LineEvent::Device(op.event));
        }
        deliver(self.transducer(), LineEvent::RobotDid(out));
        if out
            .op
            .is_some_and(|op| op.event == DeviceEvent::Place && op.device == self.devices - 1)
        {
            deliver(self.acceptor(), LineEvent::RobotDid(out));
        }
    }
}

/// The acceptor of the frame: counts deliveries and ends the run at the
/// target or at a Failure.
#[derive(Clone, Copy, Debug)]
pub struct Acceptor {
    target: Option<u64>,
}

/// The acceptor's state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AcceptorState {
    pub delivered: u64,
    /// The device that failed, and how.
    pub failure: Option<(usize, Failure)>,
    pub done: bool,
}

impl Acceptor {
    fn initial_state(&self) -> AcceptorState {
        AcceptorState {
            done: self.target == Some(0),
            ..AcceptorState::default()
        }
    }

    fn delta_ext(&self, s: &mut AcceptorState, _elapsed: f64, x: &LineEvent) {
        match *x {
            LineEvent::RobotDid(_) => {
                s.delivered += 1;
                s.done |= self.target.is_some_and(|t| s.delivered >= t);
            }
            LineEvent::DeviceDid(j, DeviceOutput::Failure(f)) => {
                s.failure.get_or_insert((j, f));
                s.done = true;
            }
            _ => {}
        }
    }
}

/// The part records the transducer keeps: where the part's time went.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Part {
    /// The start of its PICKUP at the feeder.
    start: f64,
    /// The time up to which its time is accounted for.
    mark: f64,
    processing: f64,
    transfer: f64,
    waiting: f64,
}

impl Part {
    fn new(start: f64) -> Self {
        Part {
            start,
            mark: start,
            processing: 0.0,
            transfer: 0.0,
            waiting: 0.0,
        }
    }

    /// The part was idle from `mark` to `from`, then busy until `to`.
    #[inline]
    fn transfer(&mut self, from: f64, to: f64) {
        // `from` is an end time less a duration: with zero-time moves it can
        // fall an ulp before `mark`, and waiting is never negative.
        self.waiting += (from - self.mark).max(0.0);
        self.transfer += to - from;
        self.mark = to;
    }
}

/// Counts and seconds of one kind of move.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Tally {
    count: u64,
    seconds: f64,
}

/// Which deliveries measure the cycle time: those after a mark known from the
/// start of the run.
#[derive(Clone, Copy, Debug, PartialEq)]
enum CycleRule {
    /// After delivery number h (d_0 = 0 at time 0).
    AfterDelivery(u64),
    /// From the first delivery at or after this time.
    FromTime(f64),
}

/// The transducer of the frame: collects the report's figures.
#[derive(Clone, Debug)]
pub struct Transducer {
    kinds: Vec<DeviceKind>,
    /// The number of positions moves are tallied over (at least the devices).
    positions: usize,
    rule: CycleRule,
}

/// The transducer's state.
#[derive(Clone, Debug, PartialEq)]
pub struct TransducerState {
    /// The transducer's clock (the sum of its elapsed times).
    clock: f64,
    view: LineView,
    /// When each device's state last changed.
    since: Vec<f64>,
    /// Seconds each device spent FREE, READY (B, loaded included), WORKING.
    occupancy: Vec<[f64; 3]>,
    robot: RobotTimes,
    /// The time up to which the robot's time is accounted for.
    robot_mark: f64,
    hand: Option<Part>,
    parts: Vec<Option<Part>>,
    deliveries: u64,
    last_delivery: f64,
    /// (delivery number, time) of the cycle window's mark.
    cycle_mark: Option<(u64, f64)>,
    flow: f64,
    processing: f64,
    transfer: f64,
    waiting: f64,
    /// Per (from, to, holding), row-major, holding fastest.
    moves: Vec<Tally>,
    /// The part delivered last: what an observer reads for per-part figures.
    last_part: Option<PartTimes>,
    /// The least and the greatest flow time.
    flow_min: f64,
    flow_max: f64,
    /// Flow times of the parts delivered after the cycle window's mark.
    steady_flow: f64,
    /// The last [`MAX_PERIOD`] delivery intervals after the mark, a ring.
    intervals: [f64; MAX_PERIOD],
    /// Intervals seen after the mark.
    interval_count: u64,
    /// Bit p − 1 set: every interval so far equals the one p before it.
    periods: u64,
    /// At the cycle window's mark: each device's seconds FREE, READY and
    /// WORKING so far, and the robot's idle seconds so far (the steady
    /// state's figures are the run's less these).
    mark_occupancy: Vec<[f64; 3]>,
    mark_idle: f64,
}

/// The longest `cycle_period` looked for, in parts.
pub const MAX_PERIOD: usize = 64;

/// Two delivery intervals are the same when they differ by at most this
/// much relative to the larger (at least 1 s): the rounding of sums.
const SAME_INTERVAL: f64 = 1e-9;

/// Where one delivered part's time went (its flow time, TORPL.md section 5).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PartTimes {
    /// The start of its PICKUP at the feeder.
    pub feeder_pickup: f64,
    /// The end of its PLACE at the output.
    pub completion: f64,
    /// Seconds WORKING on machines.
    pub processing: f64,
    /// Seconds in the robot's hand or being picked up and placed.
    pub transfer: f64,
    /// Seconds on a device neither working nor being handled.
    pub waiting: f64,
}

impl PartTimes {
    /// `completion - feeder_pickup`.
    pub fn flow(&self) -> f64 {
        self.completion - self.feeder_pickup
    }
}

impl TransducerState {
    /// Parts delivered so far.
    pub fn deliveries(&self) -> u64 {
        self.deliveries
    }

    /// The part delivered last, if any.
    pub fn last_part(&self) -> Option<PartTimes> {
        self.last_part
    }
}

fn column(s: DeviceState) -> usize {
    match s {
        DeviceState::Free => 0,
        DeviceState::Ready | DeviceState::Loaded => 1,
        DeviceState::Working => 2,
    }
}

impl Transducer {
    fn initial_state(&self) -> TransducerState {
        let n = self.kinds.len();
        TransducerState {
            clock: 0.0,
            view: LineView::new(self.kinds.iter().copied()),
            since: vec![0.0; n],
            occupancy: vec![[0.0; 3]; n],
            robot: RobotTimes::default(),
            robot_mark: 0.0,
            hand: None,
            parts: vec![None; n],
            deliveries: 0,
            last_delivery: 0.0,
            cycle_mark: (self.rule == CycleRule::AfterDelivery(0)).then_some((0, 0.0)),
            flow: 0.0,
            processing: 0.0,
            transfer: 0.0,
            waiting: 0.0,
            moves: vec![Tally::default(); self.positions * self.positions * 2],
            last_part: None,
            flow_min: f64::INFINITY,
            flow_max: f64::NEG_INFINITY,
            steady_flow: 0.0,
            intervals: [0.0; MAX_PERIOD],
            interval_count: 0,
            periods: u64::MAX,
            mark_occupancy: vec![[0.0; 3]; n],
            mark_idle: 0.0,
        }
    }

    #[inline]
    fn delta_ext(&self, s: &mut TransducerState, elapsed: f64, x: &LineEvent) {
        s.clock += elapsed;
        match *x {
            LineEvent::RobotDid(out) => self.robot_did(s, &out),
            LineEvent::DeviceDid(j, DeviceOutput::Ready) => {
                let since = s.since[j];
                let now = s.clock;
                if let Some(p) = &mut s.parts[j] {
                    p.waiting += (since - p.mark).max(0.0);
                    p.processing += now - since;
                    p.mark = now;
                }
                let old = s.view.state(j);
                let new = s.view.complete(j);
                change(s, j, old, new);
            }
            _ => {}
        }
    }

    #[inline]
    fn robot_did(&self, s: &mut TransducerState, out: &RobotOutput) {
        let now = s.clock;
        let op_start = out.op.map_or(now, |o| now - o.duration);
        if let Some(m) = out.moved {
            let move_start = op_start - m.duration;
            s.robot.idle += move_start - s.robot_mark;
            s.robot.add_move(m.holding, m.duration);
            s.robot_mark = op_start;
            let n = self.positions;
            if m.from < n && m.to < n {
                let t = &mut s.moves[(m.from * n + m.to) * 2 + usize::from(m.holding)];
                t.count += 1;
                t.seconds += m.duration;
            }
            if m.holding
                && let Some(p) = &mut s.hand
            {
                p.transfer(move_start, op_start);
            }
        }
        let Some(op) = out.op else { return };
        s.robot.idle += op_start - s.robot_mark;
        s.robot.add_op(op.event, op.duration);
        s.robot_mark = now;
        let j = op.device;
        if j >= self.kinds.len() {
            return;
        }
        let old = s.view.state(j);
        let Ok(new) = s.view.apply(j, op.event) else {
            // The device fails too, and the acceptor ends the run.
            return;
        };
        match op.event {
            DeviceEvent::Pickup => {
                let mut part = if self.kinds[j] == DeviceKind::Feeder {
                    Some(Part::new(op_start))
                } else {
                    s.parts[j].take()
                };
                if let Some(p) = &mut part {
                    p.transfer(op_start, now);
                }
                s.hand = part;
            }
            DeviceEvent::Place => {
                if let Some(mut p) = s.hand.take() {
                    p.transfer(op_start, now);
                    if self.kinds[j] == DeviceKind::Output {
                        self.deliver(s, &p, now);
                    } else {
                        s.parts[j] = Some(p);
                    }
                }
            }
            DeviceEvent::Start => {
                if new == DeviceState::Working
                    && old != DeviceState::Working
                    && let Some(p) = &mut s.parts[j]
                {
                    p.waiting += (now - p.mark).max(0.0);
                    p.mark = now;
                }
            }
        }
        change(s, j, old, new);
    }

    #[inline]
    fn deliver(&self, s: &mut TransducerState, p: &Part, now: f64) {
        s.deliveries += 1;
        let interval = now - s.last_delivery;
        s.last_delivery = now;
        let flow = now - p.start;
        s.flow += flow;
        s.flow_min = s.flow_min.min(flow);
        s.flow_max = s.flow_max.max(flow);
        if s.cycle_mark.is_some() {
            s.steady_flow += flow;
            period(s, interval);
        }
        s.processing += p.processing;
        s.transfer += p.transfer;
        s.waiting += p.waiting;
        s.last_part = Some(PartTimes {
            feeder_pickup: p.start,
            completion: now,
            processing: p.processing,
            transfer: p.transfer,
            waiting: p.waiting,
        });
        let marked = match self.rule {
            CycleRule::AfterDelivery(h) => s.deliveries == h,
            CycleRule::FromTime(t) => s.cycle_mark.is_none() && now >= t,
        };
        if marked {
            s.cycle_mark = Some((s.deliveries, now));
            // The robot's account is closed at `now` (this PLACE ends now);
            // each device's is closed at its last change.
            s.mark_idle = s.robot.idle;
            s.mark_occupancy = (0..s.view.len())
                .map(|j| {
                    let mut occ = s.occupancy[j];
                    occ[column(s.view.state(j))] += now - s.since[j];
                    occ
                })
                .collect();
        }
    }
}

/// Counts a delivery interval of the cycle window: a period p stays a
/// candidate while every interval equals the one p deliveries before it.
#[inline]
fn period(s: &mut TransducerState, interval: f64) {
    let k = s.interval_count;
    for p in 1..=MAX_PERIOD.min(k as usize) {
        let bit = 1u64 << (p - 1);
        if s.periods & bit != 0 {
            let before = s.intervals[(k as usize - p) % MAX_PERIOD];
            if (interval - before).abs() > SAME_INTERVAL * interval.abs().max(before.abs()).max(1.0)
            {
                s.periods &= !bit;
            }
        }
    }
    s.intervals[k as usize % MAX_PERIOD] = interval;
    s.interval_count += 1;
}

/// Device j changed from `old` to `new` at the transducer's clock.
#[inline]
fn change(s: &mut TransducerState, j: usize, old: DeviceState, new: DeviceState) {
    if old != new {
        s.occupancy[j][column(old)] += s.clock - s.since[j];
        s.since[j] = s.clock;
    }
}

/// Why a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum End {
    /// The target number of parts was delivered.
    Parts,
    /// The horizon was reached.
    Horizon,
    /// A device failed.
    Failure,
    /// Nothing was scheduled any more (a robot that waits for ever) before
    /// the target number of parts; a run with a horizon still ends there.
    Stalled,
    /// The robot model stopped ([`RobotModel::stopped`]): its program ended
    /// or stopped at an error.
    Stopped,
    /// No part was delivered for longer than the [`NoDelivery`] bound: a
    /// robot that goes on acting but never delivers would otherwise run for
    /// ever.
    NoDelivery,
}

/// When a run that goes on but delivers nothing is ended (the acceptor's
/// rule, beside its target): once, since the last delivery (or the start),
/// more than `time` of simulated time has passed **and** more than `events`
/// internal events have happened. Both must hold: a robot that polls a
/// slow machine makes many quick events between deliveries, and a line of
/// long tooling times many slow ones, but neither makes both.
///
/// `time` is 100 times the line's own work on one part (every tooling,
/// pickup and place time and latency, at least 1 s); `events` is 1000
/// events per device.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoDelivery {
    pub time: f64,
    pub events: u64,
}

impl NoDelivery {
    /// The bound for the line `spec`.
    pub fn of(spec: &LineSpec) -> NoDelivery {
        let work: f64 = spec
            .tooling
            .iter()
            .chain(&spec.pickup)
            .chain(&spec.place)
            .chain(&spec.start_latency)
            .chain(&spec.signal_latency)
            .sum();
        NoDelivery {
            time: 100.0 * work.max(1.0),
            events: 1000 * spec.tooling.len() as u64,
        }
    }
}

/// One device's share of sim_time in each state (TORPL.md section 5).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct DeviceReport {
    pub index: usize,
    pub free: f64,
    pub ready: f64,
    pub working: f64,
    /// A machine that breaks down: its failures in the toolings completed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub breakdowns: Option<Breakdowns>,
}

/// A machine's failures over a run (issue 15).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Breakdowns {
    pub failures: u64,
    /// Seconds under repair (DOWN), inside its WORKING time.
    pub down: f64,
    /// 1 − down / sim_time: the share of the run the machine was not DOWN.
    pub availability: f64,
}

/// A part's mean flow time and its parts (TORPL.md section 5).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct FlowTime {
    pub mean: f64,
    pub processing: f64,
    pub transfer: f64,
    pub waiting: f64,
    /// The mean over the parts delivered in the cycle-time window (the
    /// run's second half, like `cycle_time`); `None` when it has none.
    pub steady_mean: Option<f64>,
    pub min: f64,
    pub max: f64,
}

/// One kind of move: how often, and its mean duration in seconds.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct MoveReport {
    pub from: usize,
    pub to: usize,
    pub holding: bool,
    pub count: u64,
    pub duration: f64,
}

/// The Failure that ended a run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FailureReport {
    pub time: f64,
    pub device: usize,
    pub event: DeviceEvent,
    /// The device's state, as its sensor shows it.
    pub state: DeviceState,
    /// True when the device held an unprocessed part (START not yet given).
    pub unprocessed: bool,
    pub message: String,
}

/// The timing report of one run (TORPL.md section 5, the figures the line
/// knows; names, the program and the cell are added by the caller).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Report {
    pub details_completed: u64,
    /// The last delivery's time (or the horizon, or the Failure's time).
    pub sim_time: f64,
    /// Mean interval between deliveries over the second half of the run:
    /// after delivery max(1, ⌊N/2⌋) for `Stop::Parts(N)`, from the first
    /// delivery at or after H/2 for `Stop::Horizon(H)`. `None` when that half
    /// has no interval between two deliveries (one delivered part has none).
    pub cycle_time: Option<f64>,
    pub throughput_per_hour: Option<f64>,
    pub devices: Vec<DeviceReport>,
    pub robot: RobotTimes,
    /// `None` before the first delivery.
    pub flow_time: Option<FlowTime>,
    /// Every (from, to, holding) the robot moved along, in that order.
    pub moves: Vec<MoveReport>,
    /// Events processed (internal transitions).
    pub events: u64,
    /// Transitions made, internal and external.
    pub transitions: u64,
    pub end: End,
    pub failure: Option<FailureReport>,
    /// Deliveries in the cycle-time window (after the warm-up's mark); not
    /// in the JSON report, whose fields TORPL.md section 5 fixes.
    #[serde(skip)]
    pub steady_deliveries: u64,
    /// The delivery intervals of the cycle-time window repeat with this
    /// period; `None` when none of at most [`MAX_PERIOD`] parts was seen
    /// twice over.
    pub cycle_period: Option<CyclePeriod>,
    /// The devices' and the robot's figures over the cycle-time window alone
    /// (after the warm-up), which the replications' statistics use; `None`
    /// when the window is empty. Not in the JSON report.
    #[serde(skip)]
    pub steady: Option<Steady>,
}

/// The figures of the cycle-time window: from the warm-up's mark to the
/// run's end.
#[derive(Clone, Debug, PartialEq)]
pub struct Steady {
    /// The window's length (s), greater than 0.
    pub duration: f64,
    /// Per device: its share of the window WORKING.
    pub working: Vec<f64>,
    /// Per device that breaks down: 1 − its DOWN seconds in the window over
    /// the window, and its failures in the window (each counted with the
    /// tooling it lengthens, when that completes, as over the whole run).
    pub availability: Vec<Option<f64>>,
    pub failures: Vec<Option<u64>>,
    /// The robot's share of the window not idle.
    pub robot_busy: f64,
}

/// After how many parts the delivery intervals repeat, and the intervals of
/// one period (s), the last ones of the run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CyclePeriod {
    pub parts: usize,
    pub intervals: Vec<f64>,
}

/// Records the time of every delivery to the output.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Deliveries {
    output: usize,
    pub times: Vec<f64>,
}

impl Deliveries {
    /// Records the deliveries to device `output` (F).
    pub fn new(output: usize) -> Self {
        Deliveries {
            output,
            times: Vec::new(),
        }
    }
}

impl<R: RobotModel> Observer<LineComponent<R>> for Deliveries {
    #[inline]
    fn external(&mut self, t: f64, j: usize, _from: usize, x: &LineEvent, _s: &LineState<R::S>) {
        if j == self.output && *x == LineEvent::Device(DeviceEvent::Place) {
            self.times.push(t);
        }
    }
}

/// Runs the line `spec` served by `robot` until `stop`, reporting every
/// transition to `observer`, and returns the report and the observer.
pub fn simulate<R: RobotModel, O: Observer<LineComponent<R>>>(
    spec: &LineSpec,
    robot: R,
    stop: Stop,
    observer: O,
) -> Result<(Report, O), SpecError> {
    simulate_run(spec, robot, stop, observer).map(|run| (run.report, run.observer))
}

/// A finished run: the report, the observer, and the robot's last state.
#[derive(Clone, Debug)]
pub struct Run<S, O> {
    pub report: Report,
    pub observer: O,
    /// The robot's state when the run ended.
    pub robot: S,
    /// True when nothing was scheduled any more: no device was working and
    /// the robot waited for an event that could not come.
    pub quiescent: bool,
}

/// As [`simulate`], and the robot's last state.
pub fn simulate_run<R: RobotModel, O: Observer<LineComponent<R>>>(
    spec: &LineSpec,
    robot: R,
    stop: Stop,
    observer: O,
) -> Result<Run<R::S, O>, SpecError> {
    spec.validate()?;
    let n = spec.devices();
    let kinds: Vec<DeviceKind> = spec.kinds().collect();
    let (target, horizon, rule) = match stop {
        // An interval lies between two deliveries: with one part there is none.
        Stop::Parts(p) => (
            Some(p),
            f64::INFINITY,
            CycleRule::AfterDelivery(spec.warmup_parts.unwrap_or((p / 2).max(1))),
        ),
        Stop::Horizon(h) => (
            None,
            h.max(0.0),
            match spec.warmup_parts {
                Some(w) => CycleRule::AfterDelivery(w),
                None => CycleRule::FromTime(h.max(0.0) / 2.0),
            },
        ),
    };
    let mut b = CoupledBuilder::new();
    for (j, &kind) in kinds.iter().enumerate() {
        b.add(
            format!("M{j}"),
            LineComponent::Device(DeviceModel {
                kind,
                tooling: spec.tooling[j],
                latency: spec.latency(j),
                varies: spec.variation.as_ref().and_then(|v| {
                    let tooling = v.tooling.get(j).cloned().flatten();
                    let failures = v.failures.get(j).cloned().flatten();
                    let start_latency = v.start_latency.get(j).cloned().flatten();
                    let signal_latency = v.signal_latency.get(j).cloned().flatten();
                    (tooling.is_some()
                        || failures.is_some()
                        || start_latency.is_some()
                        || signal_latency.is_some())
                    .then(|| {
                        Box::new(Varies {
                            tooling,
                            failures,
                            start_latency,
                            signal_latency,
                            stream: v.stream(j as u64),
                        })
                    })
                }),
            }),
        );
    }
    let coupling = LineCoupling { devices: n };
    let positions = robot.positions().unwrap_or(n).max(n);
    let r = b.add("robot", LineComponent::Robot(robot));
    let t = b.add(
        "transducer",
        LineComponent::Transducer(Transducer {
            kinds: kinds.clone(),
            positions,
            rule,
        }),
    );
    let a = b.add("acceptor", LineComponent::Acceptor(Acceptor { target }));
    for j in 0..n {
        b.influence(r, j)
            .influence(j, r)
            .influence(j, t)
            .influence(j, a);
    }
    b.influence(r, t).influence(r, a);
    let model = match b.build(coupling) {
        Ok(m) => m,
        // Every index above is in range and none influences itself; the
        // SELECT order is the order of addition: devices, robot, frame.
        Err(e) => unreachable!("the line's coupled model is valid by construction: {e}"),
    };
    let states = (0..model.len())
        .map(|i| model.component(i).initial_state())
        .collect();
    let mut sim = Simulator::with_states(model, states, observer);
    let bound = NoDelivery::of(spec);
    // The last delivery seen, and the internal events up to it.
    let mut last = (0u64, 0u64);
    let mut starved = false;
    // Each device's failures and DOWN seconds at the cycle window's mark.
    let mut mark_down: Option<Vec<(u64, f64)>> = None;
    let mut done = |s: &Simulator<LineComponent<R>, LineCoupling, O>| {
        let accepted = match s.state(a) {
            LineState::Acceptor(st) => st.done,
            _ => true,
        };
        if let LineState::Transducer(ts) = s.state(t) {
            if mark_down.is_none() && ts.cycle_mark.is_some() {
                mark_down = Some(downs(s, n));
            }
            if ts.deliveries != last.0 {
                last = (ts.deliveries, s.internal_transitions());
            } else if s.internal_transitions() - last.1 > bound.events
                && s.time() - ts.last_delivery > bound.time
            {
                starved = true;
            }
        }
        accepted || starved || robot_stopped(s, r)
    };
    if !done(&sim) {
        sim.run_until(horizon, &mut done);
    }
    let acceptor = match sim.state(a) {
        LineState::Acceptor(st) => *st,
        _ => AcceptorState::default(),
    };
    let end = if acceptor.failure.is_some() {
        End::Failure
    } else if robot_stopped(&sim, r) {
        End::Stopped
    } else if starved {
        End::NoDelivery
    } else if acceptor.done {
        End::Parts
    } else if horizon.is_finite() {
        End::Horizon
    } else {
        End::Stalled
    };
    let sim_time = match end {
        End::Horizon => horizon,
        End::Parts => match sim.state(t) {
            LineState::Transducer(ts) if ts.deliveries > 0 => sim.time(),
            _ => 0.0,
        },
        End::Failure | End::Stalled | End::Stopped | End::NoDelivery => sim.time(),
    };
    let robot_unreported = match (sim.model().component(r), sim.state(r)) {
        (LineComponent::Robot(m), LineState::Robot(s)) => {
            m.unreported(s, sim_time - sim.last_time(r))
        }
        _ => RobotTimes::default(),
    };
    let failure = acceptor.failure.map(|(device, f)| FailureReport {
        time: sim.time(),
        device,
        event: f.event,
        state: f.state.sensed(),
        unprocessed: f.state == DeviceState::Loaded,
        message: f.to_string(),
    });
    let mark_down = mark_down.unwrap_or_else(|| vec![(0, 0.0); n]);
    let breakdowns: Vec<Option<(u64, f64)>> = (0..n)
        .map(|j| match (sim.model().component(j), sim.state(j)) {
            (LineComponent::Device(m), LineState::Device(s))
                if m.varies.as_ref().is_some_and(|v| v.failures.is_some()) =>
            {
                s.rng.as_ref().map(|r| (r.failures, r.down))
            }
            _ => None,
        })
        .collect();
    let events = sim.internal_transitions();
    let transitions = events + sim.external_transitions();
    let quiescent = sim.next_time() == f64::INFINITY;
    let (_, states, observer) = sim.into_parts();
    let mut states = states.into_iter();
    // Components r and t = r + 1 are the robot and the transducer (see above).
    let (Some(LineState::Robot(robot)), Some(LineState::Transducer(ts))) =
        (states.nth(r), states.next())
    else {
        unreachable!("components {r} and {t} are the robot and the transducer");
    };
    let mut report = report(
        &ts,
        sim_time,
        robot_unreported,
        events,
        transitions,
        end,
        failure,
    );
    if let Some(steady) = &mut report.steady {
        for (j, b) in breakdowns.iter().enumerate() {
            let (failures, down) = mark_down[j];
            steady.availability[j] = b.map(|(_, d)| 1.0 - (d - down).max(0.0) / steady.duration);
            steady.failures[j] = b.map(|(f, _)| f.saturating_sub(failures));
        }
    }
    for (d, b) in report.devices.iter_mut().zip(breakdowns) {
        d.breakdowns = b.map(|(failures, down)| Breakdowns {
            failures,
            down,
            availability: if sim_time > 0.0 {
                1.0 - down / sim_time
            } else {
                1.0
            },
        });
    }
    Ok(Run {
        report,
        observer,
        robot,
        quiescent,
    })
}

/// Each of the `n` devices' failures and DOWN seconds so far (none for a
/// device that does not break down).
fn downs<R: RobotModel, O: Observer<LineComponent<R>>>(
    s: &Simulator<LineComponent<R>, LineCoupling, O>,
    n: usize,
) -> Vec<(u64, f64)> {
    (0..n)
        .map(|j| match s.state(j) {
            LineState::Device(d) => d.rng.as_ref().map_or((0, 0.0), |r| (r.failures, r.down)),
            _ => (0, 0.0),
        })
        .collect()
}

fn robot_stopped<R: RobotModel, O: Observer<LineComponent<R>>>(
    s: &Simulator<LineComponent<R>, LineCoupling, O>,
    r: usize,
) -> bool {
    match (s.model().component(r), s.state(r)) {
        (LineComponent::Robot(m), LineState::Robot(st)) => m.stopped(st),
        _ => false,
    }
}

fn report(
    ts: &TransducerState,
    sim_time: f64,
    unreported: RobotTimes,
    events: u64,
    transitions: u64,
    end: End,
    failure: Option<FailureReport>,
) -> Report {
    // The transducer's clock stands at its last event; close every account at sim_time.
    let devices = (0..ts.view.len())
        .map(|j| {
            let mut occ = ts.occupancy[j];
            occ[column(ts.view.state(j))] += sim_time - ts.since[j];
            let (free, ready, working) = if sim_time > 0.0 {
                (occ[0] / sim_time, occ[1] / sim_time, occ[2] / sim_time)
            } else {
                // A run of length 0: the device spent it all in its state.
                let mut f = [0.0; 3];
                f[column(ts.view.state(j))] = 1.0;
                (f[0], f[1], f[2])
            };
            DeviceReport {
                index: j,
                free,
                ready,
                working,
                breakdowns: None,
            }
        })
        .collect();
    let mut robot = ts.robot;
    robot.move_empty += unreported.move_empty;
    robot.move_holding += unreported.move_holding;
    robot.pickup += unreported.pickup;
    robot.place += unreported.place;
    let busy =
        unreported.move_empty + unreported.move_holding + unreported.pickup + unreported.place;
    robot.idle += sim_time - ts.robot_mark - busy;
    // Rounding can leave a robot that was never idle at -1e-16 s.
    robot.idle = robot.idle.max(0.0);
    let d = ts.deliveries;
    let flow_time = (d > 0).then(|| {
        let n = d as f64;
        FlowTime {
            mean: ts.flow / n,
            processing: ts.processing / n,
            transfer: ts.transfer / n,
            waiting: ts.waiting / n,
            steady_mean: ts
                .cycle_mark
                .filter(|&(m, _)| d > m)
                .map(|(m, _)| ts.steady_flow / (d - m) as f64),
            min: ts.flow_min,
            max: ts.flow_max,
        }
    });
    let cycle_period = ts.cycle_mark.and_then(|_| {
        let k = ts.interval_count;
        // The least period whose pattern was seen at least twice.
        (1..=MAX_PERIOD)
            .find(|&p| ts.periods & (1u64 << (p - 1)) != 0 && k >= 2 * p as u64)
            .map(|p| {
                let pattern = (0..p)
                    .map(|i| ts.intervals[(k as usize - p + i) % MAX_PERIOD])
                    .collect();
                CyclePeriod {
                    parts: p,
                    intervals: pattern,
                }
            })
    });
    let cycle_time = ts
        .cycle_mark
        .and_then(|(m, tm)| (d > m).then(|| (ts.last_delivery - tm) / (d - m) as f64));
    let steady = ts.cycle_mark.and_then(|(_, tm)| {
        let duration = sim_time - tm;
        (duration > 0.0).then(|| Steady {
            duration,
            working: (0..ts.view.len())
                .map(|j| {
                    let mut occ = ts.occupancy[j];
                    occ[column(ts.view.state(j))] += sim_time - ts.since[j];
                    (occ[2] - ts.mark_occupancy[j][2]) / duration
                })
                .collect(),
            availability: vec![None; ts.view.len()],
            failures: vec![None; ts.view.len()],
            robot_busy: 1.0 - (robot.idle - ts.mark_idle).max(0.0) / duration,
        })
    });
    // The tallies cover positions × positions × {empty, holding}.
    let n = (ts.moves.len() / 2).isqrt();
    let moves = ts
        .moves
        .iter()
        .enumerate()
        .filter(|(_, t)| t.count > 0)
        .map(|(c, t)| MoveReport {
            from: c / 2 / n,
            to: c / 2 % n,
            holding: c % 2 == 1,
            count: t.count,
            duration: t.seconds / t.count as f64,
        })
        .collect();
    Report {
        details_completed: d,
        sim_time,
        cycle_time,
        throughput_per_hour: cycle_time.filter(|&c| c > 0.0).map(|c| 3600.0 / c),
        devices,
        robot,
        flow_time,
        moves,
        events,
        transitions,
        end,
        failure,
        cycle_period,
        steady_deliveries: ts.cycle_mark.map_or(0, |(m, _)| d.saturating_sub(m)),
        steady,
    }
}

/// Runs the line `spec` served by the paper's generator (eq. 25-33) with the
/// move times `moves`, until `stop`.
pub fn simulate_generator(
    spec: &LineSpec,
    moves: &impl MoveTimes,
    stop: Stop,
) -> Result<Report, SpecError> {
    let robot = Generator::new(spec, moves)?;
    Ok(simulate(spec, robot, stop, ())?.0)
}

/// As [`simulate_generator`], and the time of every delivery, in order.
pub fn generator_deliveries(
    spec: &LineSpec,
    moves: &impl MoveTimes,
    stop: Stop,
) -> Result<(Report, Vec<f64>), SpecError> {
    let robot = Generator::new(spec, moves)?;
    let log = Deliveries {
        output: spec.output(),
        times: Vec::new(),
    };
    let (report, log) = simulate(spec, robot, stop, log)?;
    Ok((report, log.times))
}
