//! A line in plain numbers: per-device tooling, pickup and place times and
//! start modes, and the move times τ_m(i, j) (eq. 29-30), independent of the
//! cell file, which maps onto it.

use super::device::{DeviceKind, StartMode};
use super::sample::Variation;
use std::fmt;

/// A line M_0..M_F with the times of eq. 21 and 29-30, in seconds. Device 0 is
/// the feeder, device F = len − 1 the output, the others machines.
#[derive(Clone, Debug, PartialEq)]
pub struct LineSpec {
    /// τ_i per device 0..=F; the feeder's and the output's are not used.
    pub tooling: Vec<f64>,
    /// τ_u(i), the PICKUP time at each device.
    pub pickup: Vec<f64>,
    /// τ_p(i), the PLACE time on each device.
    pub place: Vec<f64>,
    /// Each device's start mode; empty means [`StartMode::Place`] for all.
    /// The feeder's and the output's are not used.
    pub start: Vec<StartMode>,
    /// Per device: the start latency, from the event that starts a machine
    /// (PLACE, or START under [`StartMode::Signal`]) to its tooling, and the
    /// signal latency, from the end of its tooling to the robot seeing it
    /// READY (s); both lengthen t_a(C). Empty means 0 for every device. The
    /// feeder's and the output's are not used.
    pub start_latency: Vec<f64>,
    pub signal_latency: Vec<f64>,
    /// What varies, and the streams to draw from; `None`: every time is as
    /// above (the paper's deterministic line). The times above are then the
    /// nominal ones.
    pub variation: Option<Variation>,
    /// The experimental frame's warm-up: the cycle-time window starts after
    /// this many deliveries; `None`: after the run's first half (see
    /// [`super::Report::cycle_time`]).
    pub warmup_parts: Option<u64>,
}

/// Why a line description or a move-time source cannot be simulated.
#[derive(Clone, Debug, PartialEq)]
pub enum SpecError {
    /// A line needs a feeder and an output: at least 2 devices.
    TooFewDevices(usize),
    /// A per-device list has the wrong length.
    Length {
        field: &'static str,
        len: usize,
        devices: usize,
    },
    /// A time is negative, infinite or NaN.
    BadTime {
        field: &'static str,
        index: usize,
        value: f64,
    },
    /// A move time is negative, infinite or NaN.
    BadMoveTime {
        from: usize,
        to: usize,
        holding: bool,
        value: f64,
    },
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SpecError::TooFewDevices(n) => write!(
                f,
                "a line needs a feeder and an output, but has {n} devices"
            ),
            SpecError::Length {
                field,
                len,
                devices,
            } => {
                write!(f, "`{field}` has {len} entries for {devices} devices")
            }
            SpecError::BadTime {
                field,
                index,
                value,
            } => {
                write!(
                    f,
                    "`{field}` of device {index} is {value}, not a finite number of seconds >= 0"
                )
            }
            SpecError::BadMoveTime {
                from,
                to,
                holding,
                value,
            } => {
                let how = if *holding { "holding" } else { "empty" };
                write!(
                    f,
                    "the {how} move time from {from} to {to} is {value}, not a finite number of seconds >= 0"
                )
            }
        }
    }
}

impl std::error::Error for SpecError {}

fn check_time(field: &'static str, index: usize, value: f64) -> Result<(), SpecError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(SpecError::BadTime {
            field,
            index,
            value,
        })
    }
}

impl LineSpec {
    /// A line whose machines all start on PLACE.
    pub fn new(tooling: Vec<f64>, pickup: Vec<f64>, place: Vec<f64>) -> Self {
        LineSpec {
            tooling,
            pickup,
            place,
            start: Vec::new(),
            start_latency: Vec::new(),
            signal_latency: Vec::new(),
            variation: None,
            warmup_parts: None,
        }
    }

    /// The number of devices, F + 1.
    pub fn devices(&self) -> usize {
        self.tooling.len()
    }

    /// F, the output's index.
    pub fn output(&self) -> usize {
        self.devices().saturating_sub(1)
    }

    /// Device j's kind.
    pub fn kind(&self, j: usize) -> DeviceKind {
        if j == 0 {
            DeviceKind::Feeder
        } else if j == self.output() {
            DeviceKind::Output
        } else {
            DeviceKind::Machine(self.start.get(j).copied().unwrap_or_default())
        }
    }

    /// Device j's start and signal latencies (s), 0 when not given.
    pub fn latency(&self, j: usize) -> [f64; 2] {
        [
            self.start_latency.get(j).copied().unwrap_or(0.0),
            self.signal_latency.get(j).copied().unwrap_or(0.0),
        ]
    }

    /// Device j's WORKING per part at its nominal times: start latency +
    /// τ_j + signal latency (exactly τ_j without latencies).
    pub fn working(&self, j: usize) -> f64 {
        match self.latency(j) {
            [start, signal] if start != 0.0 || signal != 0.0 => start + self.tooling[j] + signal,
            _ => self.tooling[j],
        }
    }

    /// Every device's kind, in line order.
    pub fn kinds(&self) -> impl Iterator<Item = DeviceKind> + '_ {
        (0..self.devices()).map(|j| self.kind(j))
    }

    /// Checks the lengths and that every time is finite and non-negative.
    pub fn validate(&self) -> Result<(), SpecError> {
        let n = self.devices();
        if n < 2 {
            return Err(SpecError::TooFewDevices(n));
        }
        for (field, len) in [("pickup", self.pickup.len()), ("place", self.place.len())] {
            if len != n {
                return Err(SpecError::Length {
                    field,
                    len,
                    devices: n,
                });
            }
        }
        if !self.start.is_empty() && self.start.len() != n {
            return Err(SpecError::Length {
                field: "start",
                len: self.start.len(),
                devices: n,
            });
        }
        for (field, latency) in [
            ("start_latency", &self.start_latency),
            ("signal_latency", &self.signal_latency),
        ] {
            if !latency.is_empty() && latency.len() != n {
                return Err(SpecError::Length {
                    field,
                    len: latency.len(),
                    devices: n,
                });
            }
        }
        for (field, times) in [
            ("tooling", &self.tooling),
            ("pickup", &self.pickup),
            ("place", &self.place),
            ("start_latency", &self.start_latency),
            ("signal_latency", &self.signal_latency),
        ] {
            for (i, &t) in times.iter().enumerate() {
                check_time(field, i, t)?;
            }
        }
        Ok(())
    }
}

/// A source of move times τ_m (eq. 29-30): the duration of the robot's move
/// from device `from`'s position to device `to`'s, empty or holding a part.
pub trait MoveTimes {
    fn move_time(&self, from: usize, to: usize, holding: bool) -> f64;
}

impl<T: MoveTimes + ?Sized> MoveTimes for &T {
    fn move_time(&self, from: usize, to: usize, holding: bool) -> f64 {
        (**self).move_time(from, to, holding)
    }
}

/// Move times in two square matrices, row `from`, column `to`.
#[derive(Clone, Debug, PartialEq)]
pub struct MoveMatrix {
    devices: usize,
    empty: Vec<f64>,
    holding: Vec<f64>,
}

impl MoveMatrix {
    /// From row-major `devices × devices` matrices of empty and holding moves.
    pub fn new(devices: usize, empty: Vec<f64>, holding: Vec<f64>) -> Result<Self, SpecError> {
        let cells = devices * devices;
        for (field, m) in [("empty", &empty), ("holding", &holding)] {
            if m.len() != cells {
                return Err(SpecError::Length {
                    field,
                    len: m.len(),
                    devices: cells,
                });
            }
        }
        let m = MoveMatrix {
            devices,
            empty,
            holding,
        };
        for from in 0..devices {
            for to in 0..devices {
                for holding in [false, true] {
                    let value = m.move_time(from, to, holding);
                    if !(value.is_finite() && value >= 0.0) {
                        return Err(SpecError::BadMoveTime {
                            from,
                            to,
                            holding,
                            value,
                        });
                    }
                }
            }
        }
        Ok(m)
    }

    /// Tabulates `f(from, to, holding)`.
    pub fn from_fn(
        devices: usize,
        f: impl Fn(usize, usize, bool) -> f64,
    ) -> Result<Self, SpecError> {
        let table = |holding| {
            (0..devices * devices)
                .map(|c| f(c / devices, c % devices, holding))
                .collect()
        };
        Self::new(devices, table(false), table(true))
    }

    /// The number of devices the matrices cover.
    pub fn devices(&self) -> usize {
        self.devices
    }
}

impl MoveTimes for MoveMatrix {
    /// τ_m(from, to); a pair outside the matrix takes ∞ (no such move).
    #[inline]
    fn move_time(&self, from: usize, to: usize, holding: bool) -> f64 {
        if from >= self.devices || to >= self.devices {
            return f64::INFINITY;
        }
        let m = if holding { &self.holding } else { &self.empty };
        m[from * self.devices + to]
    }
}
