//! The integration tests, linked as one binary (as rust-analyzer and others do):
//! one module per area, each named after what it tests. One binary links the
//! library once, instead of once per test file. Tests run with the package
//! root as their working directory, so paths like `programs/...` are relative
//! to it.

mod book;
mod browser;
mod cell_files;
mod clearance;
mod delays;
mod determinism;
mod devs_kernel;
mod explore;
mod hostile;
mod interp_closed_forms;
mod interp_generator;
mod line_devices;
mod line_generator;
mod lsp;
mod plan;
mod plan_cache;
mod plan_config;
mod plan_scenes;
mod programs;
mod reparse;
mod run_json;
mod run_report;
mod run_trace;
mod runtime;
mod smooth;
mod syntax_props;
mod synth;
mod tidy;
mod trajectory;
mod variability;
mod verify;
