//! The relaxation-oscillator juggler of Swanson, Burridge and Koditschek: a ball on a table that
//! moves as a lossless bouncing ball, sampled at each table launch.

pub mod charts;
pub mod model;
pub mod simulate;
