//! The line model of the paper (eq. 15-33) on the [`crate::devs`] kernel: the
//! devices M_0..M_F, the robot generator with its acceptor, and the
//! experimental frame (Fig. 3) that ends a run and collects the timing report
//! (TORPL.md section 5).
//!
//! - [`bound`]: the robot's least unload/reload window of a machine.
//! - [`device`]: the device states A/B/C (FREE/READY/WORKING), the events
//!   e1 (PLACE), e2 (PICKUP), e0, and their transition functions (eq. 15-21)
//!   as plain functions, plus the device's DEVS model.
//! - [`spec`]: a line in plain numbers: tooling, pickup and place times, and a
//!   source of move times τ_m.
//! - [`robot`]: the interface any robot model implements to serve the line
//!   (the generator here; later a robot driven by a TORPL program).
//! - [`sample`]: variable durations: samplers of the cell's distributions,
//!   and the random streams of a replication.
//! - [`generator`]: the paper's robot model (eq. 25-33) with the acceptor's
//!   set (eq. 22-24).
//! - [`frame`]: the coupled model of devices, robot, transducer and acceptor,
//!   and the [`Report`].
//!
//! Timing (TORPL.md section 2): a robot operation's effect on a device happens
//! at the END of the operation; at equal times device completions are handled
//! before the robot decides (SELECT puts the devices first).

pub mod bound;
pub mod device;
pub mod frame;
pub mod generator;
pub mod robot;
pub mod sample;
pub mod spec;

pub use device::{
    DeviceEvent, DeviceKind, DeviceModel, DeviceOutput, DevicePhase, DeviceState, Failure,
    LineView, StartMode, device_ext, device_int, device_pickup, device_place, device_start,
    device_ta,
};
pub use frame::{
    Breakdowns as DeviceBreakdowns, CyclePeriod, Deliveries, DeviceReport, End, FailureReport,
    FlowTime, LineComponent, LineEvent, LineOutput, LineState, MoveReport, NoDelivery, PartTimes,
    Report, Run, Steady, Stop, generator_deliveries, simulate, simulate_generator, simulate_run,
};
pub use generator::{Generator, GeneratorPhase, GeneratorState, acceptor_set, nearest};
pub use robot::{DeviceOp, Move, RobotInput, RobotModel, RobotOutput, RobotTimes};
pub use sample::{Sampler, Stream, Variation};
pub use spec::{LineSpec, MoveMatrix, MoveTimes, SpecError};
