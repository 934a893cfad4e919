//! Closed intervals of extended reals with MPFR endpoints and outward rounding: the only
//! arithmetic the checker's proofs rest on.
//!
//! An interval is either empty or a set [lo, hi] of reals with lo ≤ hi, lo ≠ +∞ and hi ≠ −∞
//! (an infinite endpoint means the side is unbounded; ±∞ itself is never a member). Every
//! operation returns a superset of the exact image {x ∘ y : x ∈ X, y ∈ Y}: lower endpoints are
//! rounded towards −∞ (`Round::Down`), upper endpoints towards +∞ (`Round::Up`), each at
//! `PREC` bits. A NaN endpoint, an empty operand or an operation outside its domain (√ of a
//! set with negative members) gives the empty interval, and no predicate below ever holds for
//! an empty interval: an undefined result is never a proof.

use crate::num::Num;
use rug::float::Round;
use rug::ops::AssignRound;
use rug::Float;
use std::cmp::Ordering;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// The MPFR precision of every endpoint, in bits (binary64 has 53).
pub const PREC: u32 = 128;

/// An interval of extended reals (module doc); `None` is the empty interval.
#[derive(Clone, Debug, PartialEq)]
pub struct I(Option<(Float, Float)>);

/// `val` rounded to `PREC` bits in direction `r`.
fn rnd<T>(val: T, r: Round) -> Float
where
    Float: AssignRound<T, Round = Round, Ordering = Ordering>,
{
    Float::with_val_round(PREC, val, r).0
}

/// The product a·b rounded in direction `r`, with 0·(±∞) = 0: a factor that is exactly 0 makes
/// every product on that edge 0, and the unbounded direction is carried by the other corner.
fn mul_r(a: &Float, b: &Float, r: Round) -> Float {
    if a.is_zero() || b.is_zero() {
        Float::new(PREC)
    } else {
        rnd(a * b, r)
    }
}

impl I {
    /// The empty interval.
    pub const EMPTY: I = I(None);

    /// [lo, hi] from MPFR endpoints; empty unless lo ≤ hi, lo ≠ +∞, hi ≠ −∞ and neither is NaN.
    fn mk(lo: Float, hi: Float) -> I {
        // lo ≤ hi is false when either is NaN.
        let ok = lo <= hi && lo != f64::INFINITY && hi != f64::NEG_INFINITY;
        I(ok.then_some((lo, hi)))
    }

    /// [lo, hi] from binary64 endpoints (exact: `PREC` ≥ 53); empty if they are not an interval.
    pub fn new(lo: f64, hi: f64) -> I {
        I::mk(Float::with_val(PREC, lo), Float::with_val(PREC, hi))
    }

    /// [lo, hi] from MPFR endpoints (empty unless they describe an interval, as `new`).
    pub fn span(lo: Float, hi: Float) -> I {
        I::mk(lo, hi)
    }

    /// The point interval [x, x] of a finite MPFR number.
    pub fn point(x: Float) -> I {
        I::mk(x.clone(), x)
    }

    /// The lower endpoint (None if empty).
    pub fn inf(&self) -> Option<&Float> {
        self.0.as_ref().map(|p| &p.0)
    }

    /// The upper endpoint (None if empty).
    pub fn sup(&self) -> Option<&Float> {
        self.0.as_ref().map(|p| &p.1)
    }

    /// Whether the interval is empty.
    pub fn is_empty(&self) -> bool {
        self.0.is_none()
    }

    /// x ≤ y for every x ∈ X, y ∈ Y: sup X ≤ inf Y, both non-empty.
    pub fn le(&self, y: &I) -> bool {
        matches!((self.sup(), y.inf()), (Some(a), Some(b)) if a <= b)
    }

    /// x < y for every x ∈ X, y ∈ Y: sup X < inf Y, both non-empty.
    pub fn lt(&self, y: &I) -> bool {
        matches!((self.sup(), y.inf()), (Some(a), Some(b)) if a < b)
    }

    /// x ≤ c for every x ∈ X (non-empty).
    pub fn le_f(&self, c: f64) -> bool {
        matches!(self.sup(), Some(a) if *a <= c)
    }

    /// x ≥ c for every x ∈ X (non-empty).
    pub fn ge_f(&self, c: f64) -> bool {
        matches!(self.inf(), Some(a) if *a >= c)
    }

    /// x < c for every x ∈ X (non-empty).
    pub fn lt_f(&self, c: f64) -> bool {
        matches!(self.sup(), Some(a) if *a < c)
    }

    /// X ∩ Y = [max(lo), min(hi)] (exact), empty if they are disjoint.
    pub fn meet(&self, y: &I) -> I {
        match (&self.0, &y.0) {
            (Some((a, b)), Some((c, d))) => I::mk(a.clone().max(c), b.clone().min(d)),
            _ => I::EMPTY,
        }
    }

    /// The convex hull of X ∪ Y = [min(lo), max(hi)] (exact); the hull with ∅ is the other set.
    pub fn hull(&self, y: &I) -> I {
        match (&self.0, &y.0) {
            (Some((a, b)), Some((c, d))) => I::mk(a.clone().min(c), b.clone().max(d)),
            (Some(_), None) => self.clone(),
            _ => y.clone(),
        }
    }

    /// {max(x, y)} = [max(lo), max(hi)] (exact: max is monotone in both arguments).
    pub fn max(&self, y: &I) -> I {
        match (&self.0, &y.0) {
            (Some((a, b)), Some((c, d))) => I::mk(a.clone().max(c), b.clone().max(d)),
            _ => I::EMPTY,
        }
    }

    /// {min(x, y)} = [min(lo), min(hi)] (exact: min is monotone in both arguments).
    pub fn min(&self, y: &I) -> I {
        -(-self.clone()).max(&-y.clone())
    }

    /// X ⊆ Y (both non-empty).
    pub fn within(&self, y: &I) -> bool {
        matches!((&self.0, &y.0), (Some((a, b)), Some((c, d))) if c <= a && b <= d)
    }

    /// The point interval of the lower (`up` false) or upper endpoint; empty if X is.
    pub fn end(&self, up: bool) -> I {
        let e = if up { self.sup() } else { self.inf() };
        e.cloned().map(I::point).unwrap_or(I::EMPTY)
    }

    /// The smallest binary64 interval [lo, hi] ⊇ X (None if X is empty).
    pub fn outer(&self) -> Option<[f64; 2]> {
        let (a, b) = self.0.as_ref()?;
        Some([a.to_f64_round(Round::Down), b.to_f64_round(Round::Up)])
    }

    /// {|x|}: X itself if lo ≥ 0, −X if hi ≤ 0, else [0, max(−lo, hi)] (exact).
    pub fn abs(&self) -> I {
        match &self.0 {
            Some((a, _)) if *a >= 0 => self.clone(),
            Some((_, b)) if *b <= 0 => -self.clone(),
            Some((a, b)) => I::mk(Float::new(PREC), (-a.clone()).max(b)),
            None => I::EMPTY,
        }
    }

    /// {√x} for X ⊆ [0, +∞]: [√lo rounded down, √hi rounded up] (√ is increasing). A set with a
    /// negative member is outside the domain and gives ∅.
    pub fn sqrt(&self) -> I {
        match &self.0 {
            Some((a, b)) if *a >= 0 => {
                I::mk(rnd(a.sqrt_ref(), Round::Down), rnd(b.sqrt_ref(), Round::Up))
            }
            _ => I::EMPTY,
        }
    }
}

impl Add for I {
    type Output = I;
    /// [a, b] + [c, d] = [a + c, b + d]: both endpoint maps are increasing, so the lower sum is
    /// rounded down and the upper one up. (No ∞ − ∞: lo ≠ +∞ and hi ≠ −∞.)
    fn add(self, y: I) -> I {
        match (self.0, y.0) {
            (Some((a, b)), Some((c, d))) => {
                I::mk(rnd(&a + &c, Round::Down), rnd(&b + &d, Round::Up))
            }
            _ => I::EMPTY,
        }
    }
}

impl Sub for I {
    type Output = I;
    /// [a, b] − [c, d] = [a − d, b − c] (increasing in x, decreasing in y), rounded outward.
    fn sub(self, y: I) -> I {
        match (self.0, y.0) {
            (Some((a, b)), Some((c, d))) => {
                I::mk(rnd(&a - &d, Round::Down), rnd(&b - &c, Round::Up))
            }
            _ => I::EMPTY,
        }
    }
}

impl Neg for I {
    type Output = I;
    /// −[a, b] = [−b, −a] (exact).
    fn neg(self) -> I {
        match self.0 {
            Some((a, b)) => I::mk(-b, -a),
            None => I::EMPTY,
        }
    }
}

impl Mul for I {
    type Output = I;
    /// [a, b]·[c, d] = [min, max] of the four corner products: xy is bilinear, so its extremes
    /// over a box are at corners (limits, for unbounded sides; 0·∞ = 0, see `mul_r`). Each
    /// corner is rounded down for the minimum and up for the maximum.
    fn mul(self, y: I) -> I {
        match (self.0, y.0) {
            (Some((a, b)), Some((c, d))) => {
                let corners = [(&a, &c), (&a, &d), (&b, &c), (&b, &d)];
                let lo = corners.iter().map(|(p, q)| mul_r(p, q, Round::Down));
                let hi = corners.iter().map(|(p, q)| mul_r(p, q, Round::Up));
                let lo = lo.reduce(|m, x| m.min(&x));
                let hi = hi.reduce(|m, x| m.max(&x));
                match (lo, hi) {
                    (Some(lo), Some(hi)) => I::mk(lo, hi),
                    _ => I::EMPTY,
                }
            }
            _ => I::EMPTY,
        }
    }
}

impl Div for I {
    type Output = I;
    /// X / Y for 0 ∉ Y. For Y = [c, d] with c > 0, x/y is increasing in x and, for fixed x, monotone
    /// in y (decreasing if x ≥ 0, increasing if x ≤ 0), so with X = [a, b]:
    /// inf = a/d if a ≥ 0 else a/c, sup = b/c if b ≥ 0 else b/d, rounded down and up (c is finite
    /// and positive, so ∞/∞ never occurs; a/∞ = 0 is the limit). For d < 0, X/Y = (−X)/(−Y).
    /// If 0 ∈ Y the result is the whole line (a superset of every quotient, never a proof of a
    /// bound).
    fn div(self, y: I) -> I {
        let (Some((a, b)), Some((c, d))) = (&self.0, &y.0) else {
            return I::EMPTY;
        };
        if *d < 0 {
            return (-self) / (-y);
        }
        if *c <= 0 {
            return I::mk(
                Float::with_val(PREC, f64::NEG_INFINITY),
                Float::with_val(PREC, f64::INFINITY),
            );
        }
        let lo = if *a >= 0 { rnd(a / d, Round::Down) } else { rnd(a / c, Round::Down) };
        let hi = if *b >= 0 { rnd(b / c, Round::Up) } else { rnd(b / d, Round::Up) };
        I::mk(lo, hi)
    }
}

impl Num for I {
    fn int(n: i64) -> I {
        I::point(Float::with_val(PREC, n))
    }

    /// {x²}: [lo², hi²] if lo ≥ 0, [hi², lo²] if hi ≤ 0, else [0, max(lo², hi²)]; x² is monotone
    /// on each half-line, so the smaller square is rounded down and the larger up.
    fn sqr(self) -> I {
        match self.0 {
            Some((a, b)) if a >= 0 => {
                I::mk(rnd(a.square_ref(), Round::Down), rnd(b.square_ref(), Round::Up))
            }
            Some((a, b)) if b <= 0 => {
                I::mk(rnd(b.square_ref(), Round::Down), rnd(a.square_ref(), Round::Up))
            }
            Some((a, b)) => {
                let m = rnd(a.square_ref(), Round::Up).max(&rnd(b.square_ref(), Round::Up));
                I::mk(Float::new(PREC), m)
            }
            None => I::EMPTY,
        }
    }
}

/// A short human-readable form of an interval ("[lo, hi]" to 10 significant digits, rounded
/// outward, or "∅").
pub fn show(x: &I) -> String {
    match &x.0 {
        Some((a, b)) => {
            format!("[{:.10e}, {:.10e}]", a.to_f64_round(Round::Down), b.to_f64_round(Round::Up))
        }
        None => "∅".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rug::Rational;

    fn contains(x: &I, q: &Rational) -> bool {
        matches!(&x.0, Some((a, b)) if *a <= *q && *q <= *b)
    }

    fn q(x: f64) -> Rational {
        Rational::from_f64(x).unwrap()
    }

    proptest! {
        #[test]
        fn operations_enclose_exact_rational_results(
            a in -1e6f64..1e6, w in 0f64..1e3, c in -1e6f64..1e6, u in 0f64..1e3,
            s in 0f64..1.0, t in 0f64..1.0,
        ) {
            let (b, d) = (a + w, c + u);
            let (x, y) = (I::new(a, b), I::new(c, d));
            // A point of each interval, exactly.
            let p = q(a) + (q(b) - q(a)) * q(s);
            let r = q(c) + (q(d) - q(c)) * q(t);
            prop_assert!(contains(&(x.clone() + y.clone()), &(p.clone() + &r)));
            prop_assert!(contains(&(x.clone() - y.clone()), &(p.clone() - &r)));
            prop_assert!(contains(&(x.clone() * y.clone()), &(p.clone() * &r)));
            prop_assert!(contains(&x.clone().sqr(), &(p.clone() * &p)));
            prop_assert!(contains(&x.abs(), &p.clone().abs()));
            if r != 0 {
                prop_assert!(contains(&(x.clone() / y.clone()), &(p.clone() / &r)));
            }
            if a >= 0.0 {
                // √p ∈ X.sqrt() ⟺ lo² ≤ p ≤ hi² for the (non-negative) endpoints.
                let sq = x.sqrt();
                let (lo, hi) = sq.0.clone().unwrap();
                prop_assert!(lo.to_rational().unwrap().square() <= p);
                prop_assert!(hi.to_rational().unwrap().square() >= p);
            }
        }
    }

    #[test]
    fn unbounded_sides_and_zero_times_infinity() {
        let inf = f64::INFINITY;
        let x = I::new(0.0, 1.0) * I::new(-inf, -1.0);
        assert_eq!(x, I::new(-inf, 0.0));
        assert_eq!(I::new(0.0, 0.0) * I::new(1.0, inf), I::new(0.0, 0.0));
        assert_eq!(I::new(1.0, inf) / I::new(2.0, inf), I::new(0.0, inf));
        assert_eq!(I::new(-inf, -1.0).sqr(), I::new(1.0, inf));
        assert_eq!(I::new(-inf, 1.0) + I::new(-inf, inf), I::new(-inf, inf));
        assert!((I::new(1.0, 2.0) / I::new(-1.0, 1.0)).inf().unwrap().is_infinite());
    }

    #[test]
    fn empty_and_undefined_never_prove() {
        assert!(I::new(1.0, 0.0).is_empty());
        assert!(I::new(f64::NAN, 1.0).is_empty());
        assert!(I::new(f64::INFINITY, f64::INFINITY).is_empty());
        assert!(I::new(-1.0, 4.0).sqrt().is_empty());
        let e = I::EMPTY;
        assert!(!e.le(&I::int(1)) && !I::int(1).le(&e) && !e.lt_f(1.0) && !e.ge_f(0.0));
        assert!((e.clone() + I::int(1)).is_empty() && (I::int(1) * e.clone()).is_empty());
        assert!(I::new(0.0, 1.0).meet(&I::new(2.0, 3.0)).is_empty());
        assert_eq!(e.hull(&I::int(2)), I::int(2));
    }

    #[test]
    fn rounding_is_outward() {
        let third = I::int(1) / I::int(3);
        let back = third.clone() * I::int(3);
        assert!(back.inf().unwrap() < &1 && back.sup().unwrap() > &1);
        assert!(contains(&third, &Rational::from((1, 3))));
        assert!(contains(&I::int(2).sqrt().sqr(), &Rational::from(2)));
    }
}
