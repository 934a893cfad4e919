//! The number types a model's expressions are evaluated over: outward-rounded intervals
//! (`inari`, IEEE 1788) for proofs, `f64` for simulation and estimates, and dual numbers over
//! either for derivatives (`dual`).
//!
//! For an interval argument every operation returns an enclosure of the operation's value at
//! every point of its arguments; an undefined operation (√ of a negative interval, division by
//! [0, 0], log of a non-positive one) returns the empty interval, which no test ever takes as a
//! proof (`interval`).

use crate::model::expr::{BinOp, Fun};
use inari::Interval;
use rug::float::Round;
use rug::{Float, Rational};

/// The interval type of the prover.
pub type I = Interval;

/// A rational rounded to a neighbouring binary64: the largest double ≤ r when `down`, else the
/// smallest double ≥ r.
pub fn rational_bound(r: &Rational, down: bool) -> f64 {
    let round = if down { Round::Down } else { Round::Up };
    Float::with_val_round(53, r, round).0.to_f64_round(round)
}

/// A constant as an evaluator stores it: an exact rational, its enclosure [lo, hi] and the
/// double nearest to it.
#[derive(Clone, Debug, PartialEq)]
pub struct Constant {
    /// The largest double ≤ the value.
    pub lo: f64,
    /// The smallest double ≥ the value.
    pub hi: f64,
    /// The nearest double.
    pub near: f64,
    /// The value.
    pub exact: Rational,
}

impl Constant {
    /// The constant r.
    pub fn of(r: &Rational) -> Constant {
        Constant {
            lo: rational_bound(r, true),
            hi: rational_bound(r, false),
            near: r.to_f64(),
            exact: r.clone(),
        }
    }

    /// The integer k.
    pub fn int(k: i64) -> Constant {
        Constant::of(&Rational::from(k))
    }
}

/// The operations of the expression language over one number type.
pub trait Scalar: Clone + std::fmt::Debug + Send + Sync {
    /// A constant.
    fn constant(c: &Constant) -> Self;
    /// The integer k (|k| < 2⁵³: exact in binary64).
    fn int(k: i32) -> Self {
        Self::constant(&Constant::int(k as i64))
    }
    /// π.
    fn pi() -> Self;
    /// −a.
    fn neg(&self) -> Self;
    /// a ∘ b.
    fn bin(&self, op: BinOp, b: &Self) -> Self;
    /// aⁿ.
    fn powi(&self, n: i32) -> Self;
    /// f(a).
    fn fun(&self, f: Fun) -> Self;
    /// sinc⁽ⁿ⁾(a), the n-th derivative of sinc (`sinc`; n = 0 is `fun(Fun::Sinc)`).
    fn sinc_d(&self, n: u32) -> Self;
    /// Two enclosures of one quantity (a form proved equal to it): their intersection for
    /// intervals, either for point types.
    fn meet(&self, other: &Self) -> Self;
    /// An enclosure of both (the convex hull for intervals, the first for point types).
    fn hull(&self, other: &Self) -> Self;
    /// Narrows to values ≤ sup `hi` (the point satisfies a constraint a ≤ b); intervals only.
    fn narrow_above(&mut self, _hi: &Self) {}
    /// Narrows to values ≥ inf `lo`; intervals only.
    fn narrow_below(&mut self, _lo: &Self) {}
    /// The value as an interval enclosure (for duals: the value part).
    fn value(&self) -> I;
    /// A value enclosing every point of `x` (for point types: its midpoint).
    fn from_interval(x: I) -> Self;
    /// Whether this is the interval [0, 0], whose product with any non-empty interval is
    /// [0, 0] (false for the other types, which are never treated as zero).
    fn is_zero_interval(&self) -> bool {
        false
    }
}

/// The value of a partial operation whose argument `arg` may leave its domain (`outside`): the
/// whole line, because the operation is undefined at some points of the box and its enclosure
/// of the defined part says nothing about them (a form met with it could drop the true value of
/// its quantity there); empty when the argument is empty; else `value`.
fn partial(arg: I, outside: bool, value: I) -> I {
    if arg.is_empty() || value.is_empty() {
        I::EMPTY
    } else if outside {
        I::ENTIRE
    } else {
        value
    }
}

impl Scalar for I {
    fn is_zero_interval(&self) -> bool {
        self.inf() == 0.0 && self.sup() == 0.0
    }
    fn constant(c: &Constant) -> Self {
        I::try_from((c.lo, c.hi)).unwrap_or(I::EMPTY)
    }
    fn int(k: i32) -> Self {
        let x = k as f64;
        I::try_from((x, x)).unwrap_or(I::EMPTY)
    }
    fn pi() -> Self {
        I::PI
    }
    fn neg(&self) -> Self {
        -*self
    }
    fn bin(&self, op: BinOp, b: &Self) -> Self {
        let (a, b) = (*self, *b);
        match op {
            BinOp::Add => a + b,
            BinOp::Sub => a - b,
            BinOp::Mul => a * b,
            BinOp::Div => partial(b, b.contains(0.0), a / b),
            BinOp::Min => a.min(b),
            BinOp::Max => a.max(b),
        }
    }
    fn powi(&self, n: i32) -> Self {
        match n {
            1 => *self,
            2 => self.sqr(),
            _ if n < 0 => partial(*self, self.contains(0.0), Interval::powi(*self, n)),
            _ => Interval::powi(*self, n),
        }
    }
    fn fun(&self, f: Fun) -> Self {
        let a = *self;
        match f {
            Fun::Sqrt => partial(a, !a.is_empty() && a.inf() < 0.0, a.sqrt()),
            Fun::Sin => a.sin(),
            Fun::Cos => a.cos(),
            Fun::Exp => a.exp(),
            Fun::Log => partial(a, !a.is_empty() && a.inf() <= 0.0, a.ln()),
            Fun::Atan => a.atan(),
            Fun::Abs => a.abs(),
            Fun::Sinc => super::sinc::sinc_d(a, 0),
        }
    }
    fn sinc_d(&self, n: u32) -> Self {
        super::sinc::sinc_d(*self, n)
    }
    fn meet(&self, other: &Self) -> Self {
        self.intersection(*other)
    }
    fn hull(&self, other: &Self) -> Self {
        self.convex_hull(*other)
    }
    fn narrow_above(&mut self, hi: &Self) {
        if hi.is_empty() {
            *self = I::EMPTY;
        } else if hi.sup() < f64::INFINITY {
            *self =
                self.intersection(I::try_from((f64::NEG_INFINITY, hi.sup())).unwrap_or(I::ENTIRE));
        }
    }
    fn narrow_below(&mut self, lo: &Self) {
        if lo.is_empty() {
            *self = I::EMPTY;
        } else if lo.inf() > f64::NEG_INFINITY {
            *self = self.intersection(I::try_from((lo.inf(), f64::INFINITY)).unwrap_or(I::ENTIRE));
        }
    }
    fn value(&self) -> I {
        *self
    }
    fn from_interval(x: I) -> Self {
        x
    }
}

impl Scalar for f64 {
    fn constant(c: &Constant) -> Self {
        c.near
    }
    fn int(k: i32) -> Self {
        k as f64
    }
    fn pi() -> Self {
        std::f64::consts::PI
    }
    fn neg(&self) -> Self {
        -self
    }
    fn bin(&self, op: BinOp, b: &Self) -> Self {
        match op {
            BinOp::Add => self + b,
            BinOp::Sub => self - b,
            BinOp::Mul => self * b,
            BinOp::Div => self / b,
            BinOp::Min => self.min(*b),
            BinOp::Max => self.max(*b),
        }
    }
    fn powi(&self, n: i32) -> Self {
        f64::powi(*self, n)
    }
    fn fun(&self, f: Fun) -> Self {
        match f {
            Fun::Sqrt => self.sqrt(),
            Fun::Sin => self.sin(),
            Fun::Cos => self.cos(),
            Fun::Exp => self.exp(),
            Fun::Log => self.ln(),
            Fun::Atan => self.atan(),
            Fun::Abs => self.abs(),
            Fun::Sinc => super::sinc::sinc_d_f64(*self, 0),
        }
    }
    fn sinc_d(&self, n: u32) -> Self {
        super::sinc::sinc_d_f64(*self, n)
    }
    fn meet(&self, _other: &Self) -> Self {
        *self
    }
    fn hull(&self, _other: &Self) -> Self {
        *self
    }
    fn value(&self) -> I {
        I::try_from((*self, *self)).unwrap_or(I::EMPTY)
    }
    fn from_interval(x: I) -> Self {
        if x.is_empty() {
            f64::NAN
        } else {
            x.mid()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rationals_are_enclosed() {
        let c = Constant::of(&Rational::from((1, 10)));
        assert!(c.lo < c.hi);
        assert!(c.lo <= 0.1 && 0.1 <= c.hi);
        let half = Constant::of(&Rational::from((1, 2)));
        assert_eq!((half.lo, half.hi), (0.5, 0.5));
    }

    #[test]
    fn narrowing_keeps_the_constraint_side() {
        let mut x = I::try_from((-1.0, 5.0)).unwrap();
        x.narrow_above(&I::try_from((0.0, 2.0)).unwrap());
        assert_eq!((x.inf(), x.sup()), (-1.0, 2.0));
        x.narrow_below(&I::try_from((3.0, 4.0)).unwrap());
        assert!(x.is_empty());
    }
}
