//! Closed boxes, possibly unbounded, and the split rule that defines the children of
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

/// An axis-aligned closed box [lo₀, hi₀] × … × [lo_{N−1}, hi_{N−1}] in extended N-space
/// (N = 2 for the juggler's phase plane, 3 and 4 for the puck's parameter and state boxes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxN<const N: usize> {
    /// Lower corner (entries may be −∞).
    pub lo: [f64; N],
    /// Upper corner (entries may be +∞).
    pub hi: [f64; N],
}

/// A box in the plane.
pub type Box2 = BoxN<2>;

impl Box2 {
    /// The box [lo0, hi0] × [lo1, hi1].
    pub fn new(lo0: f64, hi0: f64, lo1: f64, hi1: f64) -> Self {
        Box2 {
            lo: [lo0, lo1],
            hi: [hi0, hi1],
        }
    }
}

impl<const N: usize> BoxN<N> {
    /// Side `d` as an interval.
    pub fn side(&self, d: usize) -> I {
        iv(self.lo[d], self.hi[d])
    }

    /// Every side as an interval.
    pub fn sides(&self) -> [I; N] {
        std::array::from_fn(|d| self.side(d))
    }

    /// Whether side `d` is unbounded.
    pub fn unbounded(&self, d: usize) -> bool {
        self.lo[d].is_infinite() || self.hi[d].is_infinite()
    }

    /// The point at the centre of a bounded box (or a finite point inside an unbounded one).
    pub fn centre(&self) -> [f64; N] {
        std::array::from_fn(|d| split_point(self.lo[d], self.hi[d]).unwrap_or(self.lo[d]))
    }

    /// The two children of a split along dimension `d`, or `None` if the side is too small to
    /// split (no double lies strictly inside it).
    pub fn split(&self, d: usize) -> Option<(Self, Self)> {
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
