//! A generic classic-DEVS kernel (eq. 6-14): atomic and coupled models and an
//! abstract simulator. It knows nothing of robots; [`crate::line`] builds the
//! paper's line model on it.
//!
//! - [`Atomic`] is an atomic model M = (X, S, Y, δ_int, δ_ext, λ, t_a) (eq. 6-11).
//!   Its transition functions are plain functions of (state, elapsed, input),
//!   so a model checker can call the very functions the simulator calls.
//! - [`Coupled`] is a coupled model DN = (D, {M_i}, {I_i}, {Z_ij}, SELECT)
//!   (eq. 12-14) over components of one type (an enum when they differ), so the
//!   simulator dispatches statically.
//! - [`Simulator`] is the abstract simulator (coordinator) of a coupled model:
//!   an event queue of next-event times (a scan of the keys for a model of a
//!   few components, an indexed binary heap beyond), ties broken by SELECT, no
//!   allocation per event, and an optional [`Observer`] that costs nothing when
//!   it is `()`.
//! - [`devstone`] holds the DEVStone benchmark models (LI, HI, HO).
//!
//! This is classic DEVS: of the components imminent at one time, SELECT picks
//! one; it emits its output and makes its internal transition, and its
//! influencees make their external transitions; then the next imminent one is
//! picked. There is no confluent transition.

mod atomic;
mod coupled;
pub mod devstone;
mod queue;
mod simulator;

pub use atomic::Atomic;
pub use coupled::{Coupled, CoupledBuilder, CouplingError, Translate, route_each};
pub use simulator::{Observer, Simulator};
