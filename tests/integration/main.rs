//! The root crate's integration tests, in one test binary (one link, and one pool of test
//! threads for every file, so a slow test in one file runs beside the tests of the others):
//!
//! - `cli`: every `impactcert` command run as a process, its reports and files re-checked;
//! - `certificate_tampering`: prover-written certificates tampered with, the checker rejects them;
//! - `model_vs_simulation`: the oscillator model against an event-driven simulation;
//! - `vibrating_table`, `mirror_2d`: those models against simulations and closed forms;
//! - `basin`, `task_map`: the puck's and the mirror law's certified sets against simulation;
//! - `common`: helpers those files share.

mod basin;
mod certificate_tampering;
mod cli;
mod common;
mod mirror_2d;
mod model_vs_simulation;
mod task_map;
mod vibrating_table;
