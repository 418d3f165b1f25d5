//! torpl: a toolchain for TORPL, the task-oriented robot programming language of
//! Jacak and Rozenblit, "Automatic simulation of a robot program for a sequential
//! manufacturing process" (Robotica, 1992).
//!
//! Layers depend one way (see `book/src/architecture.md`):
//! [`diag`] and [`syntax`] know nothing of cells or simulation; [`cell`] loads the
//! line description; [`check`] resolves and verifies programs against a cell;
//! [`synth`] writes programs for a cell's line; [`devs`] is a generic DEVS kernel that knows nothing of robots; [`line`] models
//! the paper's devices on it; [`explore`] runs experiments over variants of
//! a cell above them; [`cli`] is the command line on top, and [`lsp`] the
//! language server beside it (the only module that sees protocol types).

pub mod cell;
pub mod check;
pub mod cli;
pub mod devs;
pub mod diag;
pub mod driver;
pub mod explore;
pub mod interp;
pub mod line;
pub mod lsp;
pub mod plan;
pub mod report;
pub mod syntax;
pub mod synth;
pub mod verify;
