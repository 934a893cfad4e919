//! The number trait the model and its closed forms are written over, and the three number
//! types besides intervals that instantiate it for identity checking:
//!
//! - `Q`: exact rationals (`rug::Rational`); division by zero gives "undefined", never a panic;
//! - `Deg`: a degree tracker. Each expression is treated as the formal fraction N/D that the
//!   rules below build (never reduced), and `Deg` bounds deg N and deg D in each variable;
//! - `Dual<T>`: forward-mode derivatives (value, d/dx) over any `Num`, so `Dual<Q>` evaluates a
//!   derivative exactly and `Dual<Deg>` bounds its degrees.

use rug::Rational;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A number type closed under + − × ÷ with integer constants.
pub trait Num:
    Clone
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The integer n.
    fn int(n: i64) -> Self;
    /// x² (intervals override this with the tight square).
    fn sqr(self) -> Self {
        self.clone() * self
    }
}

/// An exact rational, or `None` once an expression is undefined (a division by zero).
#[derive(Clone, Debug, PartialEq)]
pub struct Q(pub Option<Rational>);

macro_rules! q_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for Q {
            type Output = Q;
            fn $f(self, y: Q) -> Q {
                match (self.0, y.0) {
                    (Some(a), Some(b)) => Q(Some(a $op b)),
                    _ => Q(None),
                }
            }
        }
    };
}
q_op!(Add, add, +);
q_op!(Sub, sub, -);
q_op!(Mul, mul, *);

impl Div for Q {
    type Output = Q;
    fn div(self, y: Q) -> Q {
        match (self.0, y.0) {
            (Some(a), Some(b)) if b != 0 => Q(Some(a / b)),
            _ => Q(None),
        }
    }
}

impl Neg for Q {
    type Output = Q;
    fn neg(self) -> Q {
        Q(self.0.map(|a| -a))
    }
}

impl Num for Q {
    fn int(n: i64) -> Q {
        Q(Some(Rational::from(n)))
    }
}

/// Number of variables an identity may have.
pub const VARS: usize = 3;

/// Degree bounds of the formal fraction N/D of an expression, per variable. The rules, with
/// a = Na/Da and b = Nb/Db:
/// a ± b = (Na·Db ± Nb·Da)/(Da·Db), a·b = (Na·Nb)/(Da·Db), a/b = (Na·Db)/(Da·Nb), −a = (−Na)/Da.
/// At any point where every division met while evaluating is by a non-zero number, every formal
/// denominator is non-zero and the value is N/D (induction over the expression).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Deg {
    /// Bound on deg N in each variable.
    pub num: [u32; VARS],
    /// Bound on deg D in each variable.
    pub den: [u32; VARS],
}

impl Deg {
    /// The variable x_i (N = x_i, D = 1).
    pub fn var(i: usize) -> Deg {
        let mut num = [0; VARS];
        num[i % VARS] = 1;
        Deg { num, den: [0; VARS] }
    }

    fn map(f: impl Fn(usize) -> (u32, u32)) -> Deg {
        let mut d = Deg { num: [0; VARS], den: [0; VARS] };
        for i in 0..VARS {
            (d.num[i], d.den[i]) = f(i);
        }
        d
    }
}

impl Add for Deg {
    type Output = Deg;
    fn add(self, b: Deg) -> Deg {
        Deg::map(|i| {
            let n =
                (self.num[i].saturating_add(b.den[i])).max(b.num[i].saturating_add(self.den[i]));
            (n, self.den[i].saturating_add(b.den[i]))
        })
    }
}

impl Sub for Deg {
    type Output = Deg;
    /// Same formal rule as +.
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn sub(self, b: Deg) -> Deg {
        self + b
    }
}

impl Mul for Deg {
    type Output = Deg;
    fn mul(self, b: Deg) -> Deg {
        Deg::map(|i| (self.num[i].saturating_add(b.num[i]), self.den[i].saturating_add(b.den[i])))
    }
}

impl Div for Deg {
    type Output = Deg;
    fn div(self, b: Deg) -> Deg {
        Deg::map(|i| (self.num[i].saturating_add(b.den[i]), self.den[i].saturating_add(b.num[i])))
    }
}

impl Neg for Deg {
    type Output = Deg;
    fn neg(self) -> Deg {
        self
    }
}

impl Num for Deg {
    fn int(_: i64) -> Deg {
        Deg { num: [0; VARS], den: [0; VARS] }
    }
}

/// A dual number v + d·ε (ε² = 0): `d` carries the derivative along one chosen variable.
#[derive(Clone, Debug)]
pub struct Dual<T> {
    /// The value.
    pub v: T,
    /// The derivative.
    pub d: T,
}

impl<T: Num> Dual<T> {
    /// The variable of differentiation at x (derivative 1).
    pub fn var(x: T) -> Self {
        Dual { v: x, d: T::int(1) }
    }

    /// A quantity that does not depend on the variable (derivative 0).
    pub fn cst(x: T) -> Self {
        Dual { v: x, d: T::int(0) }
    }
}

impl<T: Num> Add for Dual<T> {
    type Output = Self;
    fn add(self, y: Self) -> Self {
        Dual { v: self.v + y.v, d: self.d + y.d }
    }
}

impl<T: Num> Sub for Dual<T> {
    type Output = Self;
    fn sub(self, y: Self) -> Self {
        Dual { v: self.v - y.v, d: self.d - y.d }
    }
}

impl<T: Num> Mul for Dual<T> {
    type Output = Self;
    /// (uv)' = u'v + uv'.
    fn mul(self, y: Self) -> Self {
        Dual { d: self.d * y.v.clone() + self.v.clone() * y.d, v: self.v * y.v }
    }
}

impl<T: Num> Div for Dual<T> {
    type Output = Self;
    /// (u/v)' = (u' − (u/v)v')/v (the prover's shape, so that interval enclosures nest).
    fn div(self, y: Self) -> Self {
        let q = self.v / y.v.clone();
        Dual { d: (self.d - q.clone() * y.d) / y.v, v: q }
    }
}

impl<T: Num> Neg for Dual<T> {
    type Output = Self;
    fn neg(self) -> Self {
        Dual { v: -self.v, d: -self.d }
    }
}

impl<T: Num> Num for Dual<T> {
    fn int(n: i64) -> Self {
        Dual::cst(T::int(n))
    }
    /// (u²)' = (u + u)u', with the tight square of the value.
    fn sqr(self) -> Self {
        Dual { d: (self.v.clone() + self.v.clone()) * self.d, v: self.v.sqr() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(n: i64) -> Q {
        Q::int(n)
    }

    #[test]
    fn rationals_are_exact_and_division_by_zero_is_undefined() {
        assert_eq!(q(1) / q(3) * q(3), q(1));
        assert_eq!(q(1) / q(0), Q(None));
        assert_eq!((q(1) / q(0)) + q(1), Q(None));
    }

    #[test]
    fn degrees_of_fractions() {
        let (x, y) = (Deg::var(0), Deg::var(1));
        let e = x * x * y + Deg::int(1) / (Deg::int(1) - y);
        assert_eq!(e.num, [2, 2, 0]);
        assert_eq!(e.den, [0, 1, 0]);
    }

    #[test]
    fn duals_differentiate() {
        // d/dx x³/(1 + x) at x = 2: (3x²(1 + x) − x³)/(1 + x)² = (36 − 8)/9.
        let x = Dual::var(q(2));
        let f = x.clone() * x.clone() * x.clone() / (Dual::int(1) + x);
        assert_eq!(f.d, q(28) / q(9));
    }
}
