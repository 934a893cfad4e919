//! Closed boxes in the plane, possibly unbounded, and the split rule that defines the children of
//! a box in a subdivision tree.
//!
//! The split rule is part of the certificate format (`proofs/certificate-format.md`): splitting
//! side [a, b] gives [a, s] and [s, b] with
//! - s = RN(RN(a + b)/2) when a and b are finite,
//! - s = b − max(1, |b|) when a = −∞ and b is finite,
//! - s = a + max(1, |a|) when b = +∞ and a is finite,
//! - s = 0 for (−∞, +∞),
//!
//! every operation rounded to nearest (IEEE binary64). A split is valid only if a < s < b, so the
//! two children share the face {s} and their union is exactly the parent. Unbounded sides grow
//! geometrically, so a few splits reach any finite bound.

use crate::interval::{iv, I};
use serde::{Deserialize, Serialize};

/// An axis-aligned closed box [lo0, hi0] × [lo1, hi1] in the extended plane.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Box2 {
    /// Lower corner (entries may be −∞).
    pub lo: [f64; 2],
    /// Upper corner (entries may be +∞).
    pub hi: [f64; 2],
}

impl Box2 {
    /// The box [lo0, hi0] × [lo1, hi1].
    pub fn new(lo0: f64, hi0: f64, lo1: f64, hi1: f64) -> Self {
        Box2 {
            lo: [lo0, lo1],
            hi: [hi0, hi1],
        }
    }

    /// Side `d` as an interval.
    pub fn side(&self, d: usize) -> I {
        iv(self.lo[d], self.hi[d])
    }

    /// Both sides as intervals.
    pub fn sides(&self) -> (I, I) {
        (self.side(0), self.side(1))
    }

    /// Whether side `d` is unbounded.
    pub fn unbounded(&self, d: usize) -> bool {
        self.lo[d].is_infinite() || self.hi[d].is_infinite()
    }

    /// The point at the centre of a bounded box (or a finite point inside an unbounded one).
    pub fn centre(&self) -> [f64; 2] {
        [0, 1].map(|d| split_point(self.lo[d], self.hi[d]).unwrap_or(self.lo[d]))
    }

    /// The two children of a split along dimension `d`, or `None` if the side is too small to
    /// split (no double lies strictly inside it).
    pub fn split(&self, d: usize) -> Option<(Box2, Box2)> {
        let s = split_point(self.lo[d], self.hi[d])?;
        let mut left = *self;
        let mut right = *self;
        left.hi[d] = s;
        right.lo[d] = s;
        Some((left, right))
    }
}

/// The split point of [a, b] (module doc), or `None` when no valid split point exists.
pub fn split_point(a: f64, b: f64) -> Option<f64> {
    let s = match (a.is_finite(), b.is_finite()) {
        (true, true) => (a + b) / 2.0,
        (false, true) => b - f64::max(1.0, b.abs()),
        (true, false) => a + f64::max(1.0, a.abs()),
        (false, false) => 0.0,
    };
    (a < s && s < b && s.is_finite()).then_some(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn unbounded_sides_grow_geometrically() {
        assert_eq!(split_point(f64::NEG_INFINITY, 1.0), Some(0.0));
        assert_eq!(split_point(f64::NEG_INFINITY, 0.0), Some(-1.0));
        assert_eq!(split_point(f64::NEG_INFINITY, -4.0), Some(-8.0));
        assert_eq!(split_point(3.0, f64::INFINITY), Some(6.0));
        assert_eq!(split_point(f64::NEG_INFINITY, f64::INFINITY), Some(0.0));
        assert_eq!(split_point(1.0, 1.0), None);
    }

    proptest! {
        #[test]
        fn children_exactly_cover_the_parent(a in -1e6f64..1e6, w in 1e-9f64..1e6, d in 0usize..2) {
            let b = Box2::new(a, a + w, -w, a);
            if let Some((l, r)) = b.split(d) {
                prop_assert_eq!(l.lo, b.lo);
                prop_assert_eq!(r.hi, b.hi);
                prop_assert_eq!(l.hi[d], r.lo[d]);
                prop_assert!(l.hi[d] > b.lo[d] && r.lo[d] < b.hi[d]);
                prop_assert_eq!(l.lo[1 - d], b.lo[1 - d]);
                prop_assert_eq!(r.hi[1 - d], b.hi[1 - d]);
            }
        }
    }
}
