//! The checker's integration tests, in one test binary (`impactcheck`):
//!
//! - `identities`: the model layer derives and proves the oscillator sample's identity list;
//! - `roots`: root certification against exact and high-precision values;
//! - `samples`: certificates the prover wrote (`tests/data/`), valid, unsound and tampered;
//! - `synthetic`: hand-written certificates of a 1-D model, accepted, and tampered copies rejected.

mod identities;
mod roots;
mod samples;
mod synthetic;
