//! The technological devices M_0..M_F (eq. 15-21): states, events, their
//! transition functions as plain functions, and the device's DEVS model.
//!
//! The transition functions are the ones the simulator runs and the ones the
//! verifier calls: [`device_place`], [`device_pickup`], [`device_start`],
//! [`device_ext`] (eq. 18-20), [`device_int`] (eq. 17), [`device_ta`] (eq. 21).

use super::sample::{Breakdowns, Sampler, Stream};
use crate::devs::Atomic;
use std::fmt;

/// A device's state, S_i = {A, B, C} (eq. 15) and one hidden state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DeviceState {
    /// A, FREE, "not work-free": not working, empty.
    Free,
    /// B, READY, "not work-not free": not working, holds a finished part.
    Ready,
    /// C, WORKING, "work-not free": tooling a part; after τ_i it becomes B.
    Working,
    /// Holds a part that is not processed yet and waits for START (a device
    /// with [`StartMode::Signal`], TORPL.md section 2). Its sensor shows B.
    Loaded,
}

impl DeviceState {
    /// Every state, for exhaustive checks.
    pub const ALL: [DeviceState; 4] = [
        DeviceState::Free,
        DeviceState::Ready,
        DeviceState::Working,
        DeviceState::Loaded,
    ];

    /// What the device's sensor shows: [`DeviceState::Loaded`] shows READY (B).
    pub fn sensed(self) -> DeviceState {
        match self {
            DeviceState::Loaded => DeviceState::Ready,
            s => s,
        }
    }

    /// The TORPL name of the sensed state.
    pub fn torpl_name(self) -> &'static str {
        match self.sensed() {
            DeviceState::Free => "FREE",
            DeviceState::Working => "WORKING",
            _ => "READY",
        }
    }
}

/// When a machine starts tooling a part (TORPL.md section 2, START).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum StartMode {
    /// The paper's: PLACE starts the device (A → C, eq. 18).
    #[default]
    Place,
    /// PLACE leaves the part [`DeviceState::Loaded`]; START begins tooling.
    Signal,
}

/// Which of the line's devices this is: M_0, one of M_1..M_N, or M_F.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DeviceKind {
    /// M_0, the feeder conveyor: S_0 = {B} (eq. 19).
    Feeder,
    /// M_1..M_N, a workcell (eq. 17-18, 21).
    Machine(StartMode),
    /// M_F, the output conveyor: S_F = {A} (eq. 20).
    Output,
}

/// An external event for a device, X_i (eq. 16); e0 ("NOTHING DO") is the
/// absence of an event (`None` in [`device_ext`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DeviceEvent {
    /// e1_i, PLACE "part" ON "i-th position".
    Place,
    /// e2_i, PICKUP "part" AT "i-th position".
    Pickup,
    /// START, the start signal of the device.
    Start,
}

impl DeviceEvent {
    /// Every event, for exhaustive checks.
    pub const ALL: [DeviceEvent; 3] = [DeviceEvent::Place, DeviceEvent::Pickup, DeviceEvent::Start];
}

/// The paper's Failure: an event the device's state does not allow
/// (eq. 18-20).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Failure {
    pub kind: DeviceKind,
    pub event: DeviceEvent,
    pub state: DeviceState,
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = match self.event {
            DeviceEvent::Place => "PLACE on",
            DeviceEvent::Pickup => "PICKUP from",
            DeviceEvent::Start => "START of",
        };
        let device = match self.kind {
            DeviceKind::Feeder => "the feeder",
            DeviceKind::Machine(_) => "a machine",
            DeviceKind::Output => "the output",
        };
        let state = match self.state {
            DeviceState::Loaded => "READY (holding an unprocessed part)",
            s => s.torpl_name(),
        };
        write!(f, "{what} {device} in state {state}")
    }
}

/// The state a device starts in: the feeder B, every other device A.
pub fn initial_state(kind: DeviceKind) -> DeviceState {
    match kind {
        DeviceKind::Feeder => DeviceState::Ready,
        _ => DeviceState::Free,
    }
}

/// δ_ext(·, e1_i), PLACE (eq. 18-20): a machine goes A → C (or A → loaded
/// under [`StartMode::Signal`]); the output stays A; the feeder, and a machine
/// in any other state, fail.
pub fn device_place(kind: DeviceKind, s: DeviceState) -> Result<DeviceState, Failure> {
    match (kind, s) {
        (DeviceKind::Machine(StartMode::Place), DeviceState::Free) => Ok(DeviceState::Working),
        (DeviceKind::Machine(StartMode::Signal), DeviceState::Free) => Ok(DeviceState::Loaded),
        (DeviceKind::Output, DeviceState::Free) => Ok(DeviceState::Free),
        _ => Err(Failure {
            kind,
            event: DeviceEvent::Place,
            state: s,
        }),
    }
}

/// δ_ext(·, e2_i), PICKUP (eq. 18-20): a machine goes B → A; the feeder stays
/// B; the output, and a machine in any other state (an unprocessed part
/// included), fail.
pub fn device_pickup(kind: DeviceKind, s: DeviceState) -> Result<DeviceState, Failure> {
    match (kind, s) {
        (DeviceKind::Machine(_), DeviceState::Ready) => Ok(DeviceState::Free),
        (DeviceKind::Feeder, DeviceState::Ready) => Ok(DeviceState::Ready),
        _ => Err(Failure {
            kind,
            event: DeviceEvent::Pickup,
            state: s,
        }),
    }
}

/// START: a loaded machine begins tooling; in every other case the signal
/// changes nothing (under [`StartMode::Place`] it accompanies PLACE).
pub fn device_start(kind: DeviceKind, s: DeviceState) -> DeviceState {
    match (kind, s) {
        (DeviceKind::Machine(StartMode::Signal), DeviceState::Loaded) => DeviceState::Working,
        _ => s,
    }
}

/// δ_ext((s, e), x) (eq. 18-20); `None` is e0, which leaves s as it is.
pub fn device_ext(
    kind: DeviceKind,
    s: DeviceState,
    x: Option<DeviceEvent>,
) -> Result<DeviceState, Failure> {
    match x {
        None => Ok(s),
        Some(DeviceEvent::Place) => device_place(kind, s),
        Some(DeviceEvent::Pickup) => device_pickup(kind, s),
        Some(DeviceEvent::Start) => Ok(device_start(kind, s)),
    }
}

/// δ_int (eq. 17, 19, 20): C → B when tooling ends; every other state stays.
pub fn device_int(s: DeviceState) -> DeviceState {
    match s {
        DeviceState::Working => DeviceState::Ready,
        s => s,
    }
}

/// t_a (eq. 21): the tooling time τ_i in C, ∞ otherwise.
pub fn device_ta(s: DeviceState, tooling: f64) -> f64 {
    match s {
        DeviceState::Working => tooling,
        _ => f64::INFINITY,
    }
}

/// The DEVS model of device M_i (eq. 15).
#[derive(Clone, Debug, PartialEq)]
pub struct DeviceModel {
    pub kind: DeviceKind,
    /// τ_i, seconds (its nominal value when it varies).
    pub tooling: f64,
    /// The start latency and the signal latency (s, nominal when they
    /// vary): t_a(C) is start latency + τ_i (+ repairs) + signal latency.
    /// The machine shows WORKING from the event that starts it until the
    /// robot sees it READY.
    pub latency: [f64; 2],
    /// When τ_i varies or the machine breaks down: how, and the device's
    /// stream to start from. Boxed: the line's components share one enum.
    pub varies: Option<Box<Varies>>,
}

/// What varies in one device.
#[derive(Clone, Debug, PartialEq)]
pub struct Varies {
    /// Each tooling draws its own τ_i as the device enters C (WORKING); the
    /// state machine of eq. 15-21 is the same, only t_a(C) differs per part.
    pub tooling: Option<Sampler>,
    /// Failures while WORKING; each lengthens the tooling under way by its
    /// repair time. The device stays C (WORKING) through the repair: the
    /// program sees the states it always saw.
    pub failures: Option<Breakdowns>,
    /// The start and signal latencies, drawn per tooling after τ_i and its
    /// failures; `None`: fixed at [`DeviceModel::latency`].
    pub start_latency: Option<Sampler>,
    pub signal_latency: Option<Sampler>,
    pub stream: Stream,
}

/// A variable device's random state.
#[derive(Clone, Debug, PartialEq)]
pub struct DeviceRandom {
    pub rng: Stream,
    /// WORKING time left to the next failure (s).
    pub to_failure: f64,
    /// Failures and repair seconds of the toolings completed.
    pub failures: u64,
    pub down: f64,
    /// Those of the tooling under way, counted when it completes.
    pub pending: (u64, f64),
}

impl DeviceModel {
    /// t_a of state `next`, entered now. For C: τ_i (a fresh draw when it
    /// varies), plus the repair time of every failure that falls within
    /// this tooling's τ_i of WORKING time, plus the start and signal
    /// latencies (failures do not count during those).
    #[inline]
    fn ta_entering(&self, next: DeviceState, random: &mut Option<Box<DeviceRandom>>) -> f64 {
        let (DeviceState::Working, Some(v), Some(r)) = (next, &self.varies, random) else {
            return match (next, self.latency) {
                (DeviceState::Working, [start, signal]) if start != 0.0 || signal != 0.0 => {
                    start + self.tooling + signal
                }
                _ => device_ta(next, self.tooling),
            };
        };
        let work = self.work(v, r);
        let [fixed_start, fixed_signal] = self.latency;
        if v.start_latency.is_none()
            && v.signal_latency.is_none()
            && fixed_start == 0.0
            && fixed_signal == 0.0
        {
            return work;
        }
        let start = v
            .start_latency
            .as_ref()
            .map_or(fixed_start, |s| s.sample(&mut r.rng));
        let signal = v
            .signal_latency
            .as_ref()
            .map_or(fixed_signal, |s| s.sample(&mut r.rng));
        start + work + signal
    }

    /// One tooling's τ_i and the repairs of the failures within it.
    #[inline]
    fn work(&self, v: &Varies, r: &mut DeviceRandom) -> f64 {
        let tau = match &v.tooling {
            Some(s) => s.sample(&mut r.rng),
            None => self.tooling,
        };
        let Some(b) = &v.failures else {
            return tau;
        };
        let (mut work, mut repairs, mut n) = (tau, 0.0, 0u64);
        while r.to_failure < work {
            work -= r.to_failure;
            repairs += b.repair.sample(&mut r.rng);
            n += 1;
            r.to_failure = b.to_failure.sample(&mut r.rng);
        }
        r.to_failure -= work;
        r.pending = (n, repairs);
        tau + repairs
    }

    /// The random state a variable device starts with: the stream, and the
    /// WORKING time to its first failure.
    fn initial_random(&self) -> Option<Box<DeviceRandom>> {
        let v = self.varies.as_ref()?;
        let mut rng = v.stream.clone();
        let to_failure = match &v.failures {
            Some(b) => b.to_failure.sample(&mut rng),
            None => f64::INFINITY,
        };
        Some(Box::new(DeviceRandom {
            rng,
            to_failure,
            failures: 0,
            down: 0.0,
            pending: (0, 0.0),
        }))
    }
}

/// Where a device's model is: up in a device state, or failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DevicePhase {
    Up(DeviceState),
    /// Just failed: reports the Failure after 0 s.
    Failing(Failure),
    /// Failed and reported; passive.
    Failed(Failure),
}

/// The device model's state: its phase and σ, the time left to its next
/// internal transition. σ is kept so that an event that changes nothing (a
/// START on a working machine) leaves the tooling's end where it was.
#[derive(Clone, Debug, PartialEq)]
pub struct DeviceModelState {
    pub phase: DevicePhase,
    pub sigma: f64,
    /// The device's random state, when its tooling time varies or it breaks
    /// down (boxed: the line's component states share one enum).
    pub rng: Option<Box<DeviceRandom>>,
}

/// What a device emits: it finished tooling (C → B), or it failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DeviceOutput {
    Ready,
    Failure(Failure),
}

impl Atomic for DeviceModel {
    type X = DeviceEvent;
    type Y = DeviceOutput;
    type S = DeviceModelState;

    fn initial_state(&self) -> DeviceModelState {
        DeviceModelState {
            phase: DevicePhase::Up(initial_state(self.kind)),
            sigma: f64::INFINITY,
            rng: self.initial_random(),
        }
    }

    #[inline]
    fn delta_int(&self, s: &mut DeviceModelState) {
        match s.phase {
            DevicePhase::Up(d) => {
                let next = device_int(d);
                if let Some(r) = &mut s.rng {
                    r.failures += r.pending.0;
                    r.down += r.pending.1;
                    r.pending = (0, 0.0);
                }
                s.phase = DevicePhase::Up(next);
                s.sigma = self.ta_entering(next, &mut s.rng);
            }
            DevicePhase::Failing(f) | DevicePhase::Failed(f) => {
                s.phase = DevicePhase::Failed(f);
                s.sigma = f64::INFINITY;
            }
        }
    }

    #[inline]
    fn delta_ext(&self, s: &mut DeviceModelState, elapsed: f64, x: &DeviceEvent) {
        if let DevicePhase::Up(d) = s.phase {
            match device_ext(self.kind, d, Some(*x)) {
                Ok(next) if next == d => s.sigma -= elapsed,
                Ok(next) => {
                    s.phase = DevicePhase::Up(next);
                    s.sigma = self.ta_entering(next, &mut s.rng);
                }
                Err(f) => {
                    s.phase = DevicePhase::Failing(f);
                    s.sigma = 0.0;
                }
            }
        } else {
            s.sigma -= elapsed;
        }
    }

    #[inline]
    fn lambda(&self, s: &DeviceModelState) -> Option<DeviceOutput> {
        match s.phase {
            DevicePhase::Up(DeviceState::Working) => Some(DeviceOutput::Ready),
            DevicePhase::Failing(f) => Some(DeviceOutput::Failure(f)),
            _ => None,
        }
    }

    #[inline]
    fn ta(&self, s: &DeviceModelState) -> f64 {
        s.sigma
    }
}

/// The states of all devices of a line as a robot model or the transducer
/// keeps them, changed by the same functions the devices use.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LineView {
    devices: Vec<(DeviceKind, DeviceState)>,
}

impl LineView {
    /// Every device in its initial state.
    pub fn new(kinds: impl IntoIterator<Item = DeviceKind>) -> Self {
        LineView {
            devices: kinds.into_iter().map(|k| (k, initial_state(k))).collect(),
        }
    }

    /// The number of devices, F + 1.
    pub fn len(&self) -> usize {
        self.devices.len()
    }

    /// True for a line without devices.
    pub fn is_empty(&self) -> bool {
        self.devices.is_empty()
    }

    /// Device j's true state (`Loaded` included).
    #[inline]
    pub fn state(&self, j: usize) -> DeviceState {
        self.devices[j].1
    }

    /// Device j's kind.
    #[inline]
    pub fn kind(&self, j: usize) -> DeviceKind {
        self.devices[j].0
    }

    /// Applies the effect of event `x` on device j (eq. 18-20) and returns
    /// the new state; on Failure the view is left as it was.
    #[inline]
    pub fn apply(&mut self, j: usize, x: DeviceEvent) -> Result<DeviceState, Failure> {
        let (kind, s) = self.devices[j];
        let next = device_ext(kind, s, Some(x))?;
        self.devices[j].1 = next;
        Ok(next)
    }

    /// Bit t set for each device `first + t` of `first..first + count`
    /// (at most 64 of them) whose sensed state ([`DeviceState::sensed`]) is
    /// `state`.
    ///
    /// # Panics
    /// If the devices are not all in the line, or `count > 64`.
    pub fn sensed_mask(&self, first: usize, count: usize, state: DeviceState) -> u64 {
        assert!(count <= 64, "a mask holds 64 devices");
        let mut mask = 0;
        for (t, &(_, s)) in self.devices[first..first + count].iter().enumerate() {
            mask |= u64::from(s.sensed() == state) << t;
        }
        mask
    }

    /// Device j finished tooling (eq. 17).
    #[inline]
    pub fn complete(&mut self, j: usize) -> DeviceState {
        let next = device_int(self.devices[j].1);
        self.devices[j].1 = next;
        next
    }
}
