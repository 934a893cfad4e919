//! The scalar arithmetic the model formulas are written over: `f64` for point evaluation and
//! simulation, and the interval type `I` for certified enclosures.
//!
//! Formulas are written once, generically, and use only dyadic constants (1/2, 2, …), which are
//! exact in both types, so `Real::cst` never rounds. For an interval argument every operation
//! is outward rounded, so the result encloses the value of the formula at every point.

use crate::interval::I;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A field-like scalar: the operations the closed forms need.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// A constant that must be exactly representable (callers pass dyadic rationals).
    fn cst(x: f64) -> Self;
    /// The square root (for an interval: of its non-negative part).
    fn sqrt(self) -> Self;
    /// x².
    fn sqr(self) -> Self;
}

impl Real for f64 {
    fn cst(x: f64) -> Self {
        x
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    fn sqr(self) -> Self {
        self * self
    }
}

impl Real for I {
    fn cst(x: f64) -> Self {
        crate::interval::pt(x)
    }
    fn sqrt(self) -> Self {
        I::sqrt(self)
    }
    fn sqr(self) -> Self {
        I::sqr(self)
    }
}
