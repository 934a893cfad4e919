//! Interval helpers over `inari` (IEEE 1788 set-based intervals, outward rounding).
//!
//! Every inequality the prover decides is decided here, by an interval comparison that holds for
//! *every* point of its operands: `certainly_le(x, y)` means sup x ≤ inf y, so x ≤ y for all
//! x ∈ X, y ∈ Y. An empty interval (an undefined operation such as √ of a negative number) is
//! never taken as a proof: every predicate below returns `false` on an empty operand.

use inari::{const_interval, Interval};

/// The interval type used throughout the prover.
pub type I = Interval;

/// The point interval [x, x]. `x` must be finite.
pub fn pt(x: f64) -> I {
    I::try_from((x, x)).unwrap_or(I::EMPTY)
}

/// The interval [lo, hi]; lo may be −∞ and hi may be +∞ (an unbounded box side).
/// Returns the empty interval when the bounds do not describe a non-empty interval.
pub fn iv(lo: f64, hi: f64) -> I {
    I::try_from((lo, hi)).unwrap_or(I::EMPTY)
}

/// 1/2 (exact).
pub const HALF: I = const_interval!(0.5, 0.5);
/// 1 (exact).
pub const ONE: I = const_interval!(1.0, 1.0);
/// 2 (exact).
pub const TWO: I = const_interval!(2.0, 2.0);
/// 0 (exact).
pub const ZERO: I = const_interval!(0.0, 0.0);

/// x ≤ y for every x ∈ X, y ∈ Y.
pub fn certainly_le(x: I, y: I) -> bool {
    !x.is_empty() && !y.is_empty() && x.sup() <= y.inf()
}

/// x < y for every x ∈ X, y ∈ Y.
pub fn certainly_lt(x: I, y: I) -> bool {
    !x.is_empty() && !y.is_empty() && x.sup() < y.inf()
}

/// x ≥ 0 for every x ∈ X.
pub fn certainly_nonneg(x: I) -> bool {
    !x.is_empty() && x.inf() >= 0.0
}

/// x ≤ 0 for every x ∈ X.
pub fn certainly_nonpos(x: I) -> bool {
    !x.is_empty() && x.sup() <= 0.0
}

/// X ⊆ Y (and X is not empty).
pub fn certainly_subset(x: I, y: I) -> bool {
    !x.is_empty() && x.subset(y)
}

/// The width of X in the extended reals (+∞ for an unbounded side).
pub fn width(x: I) -> f64 {
    if x.is_empty() {
        0.0
    } else {
        x.sup() - x.inf()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_never_proves() {
        assert!(!certainly_le(I::EMPTY, ONE));
        assert!(!certainly_nonneg(I::EMPTY));
        assert!(!certainly_subset(I::EMPTY, ONE));
        assert!(!certainly_lt(ZERO, I::EMPTY));
    }

    #[test]
    fn unbounded_bounds_are_allowed() {
        let x = iv(f64::NEG_INFINITY, 1.0);
        assert_eq!(x.inf(), f64::NEG_INFINITY);
        assert!(certainly_le(x, pt(1.0)));
        assert!(!certainly_lt(x, pt(1.0)));
        assert!(iv(2.0, 1.0).is_empty());
    }
}
