//! Forward-mode automatic differentiation: dual numbers v + Σ dᵢ εᵢ (εᵢ εⱼ = 0) over any scalar
//! of [`Real`], so the one generic model of `model.rs` yields, on `Dual<I, N>`, an interval
//! enclosure of its value *and* of its Jacobian over a box (the Jacobians A = D_w f and
//! B = D_u f of Proposition 3.2 and D f_g of the containment claim).
//!
//! Each operation applies the exact derivative rule (sum, product, quotient, chain rule for √ and
//! x²); over intervals every operation is outward rounded, so every component of the result
//! encloses the true partial derivative at every point of the input box.

use crate::real::Real;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A dual number: value `v` and gradient `d` with respect to `N` seeded directions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<T, const N: usize> {
    /// The value.
    pub v: T,
    /// The partial derivatives.
    pub d: [T; N],
}

impl<T: Real, const N: usize> Dual<T, N> {
    /// A constant (zero gradient).
    pub fn constant(v: T) -> Self {
        Dual {
            v,
            d: [T::cst(0.0); N],
        }
    }

    /// The `i`-th independent variable with value `v` (gradient eᵢ).
    pub fn variable(v: T, i: usize) -> Self {
        let mut d = [T::cst(0.0); N];
        d[i] = T::cst(1.0);
        Dual { v, d }
    }

    fn map_d(self, f: impl Fn(T) -> T) -> [T; N] {
        self.d.map(f)
    }
}

impl<T: Real, const N: usize> Add for Dual<T, N> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        let mut d = self.d;
        for (a, b) in d.iter_mut().zip(o.d) {
            *a = *a + b;
        }
        Dual { v: self.v + o.v, d }
    }
}

impl<T: Real, const N: usize> Sub for Dual<T, N> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        let mut d = self.d;
        for (a, b) in d.iter_mut().zip(o.d) {
            *a = *a - b;
        }
        Dual { v: self.v - o.v, d }
    }
}

impl<T: Real, const N: usize> Mul for Dual<T, N> {
    type Output = Self;
    /// (u v)' = u' v + u v'.
    fn mul(self, o: Self) -> Self {
        let mut d = self.d;
        for (a, b) in d.iter_mut().zip(o.d) {
            *a = *a * o.v + self.v * b;
        }
        Dual { v: self.v * o.v, d }
    }
}

impl<T: Real, const N: usize> Div for Dual<T, N> {
    type Output = Self;
    /// (u / v)' = (u' − (u/v) v') / v.
    fn div(self, o: Self) -> Self {
        let q = self.v / o.v;
        let mut d = self.d;
        for (a, b) in d.iter_mut().zip(o.d) {
            *a = (*a - q * b) / o.v;
        }
        Dual { v: q, d }
    }
}

impl<T: Real, const N: usize> Neg for Dual<T, N> {
    type Output = Self;
    fn neg(self) -> Self {
        Dual {
            v: -self.v,
            d: self.map_d(|x| -x),
        }
    }
}

impl<T: Real, const N: usize> Real for Dual<T, N> {
    fn cst(x: f64) -> Self {
        Dual::constant(T::cst(x))
    }
    /// (√u)' = u' / (2√u).
    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        let two_s = s + s;
        Dual {
            v: s,
            d: self.map_d(|x| x / two_s),
        }
    }
    /// (u²)' = 2 u u'.
    fn sqr(self) -> Self {
        let two_v = self.v + self.v;
        Dual {
            v: self.v.sqr(),
            d: self.map_d(|x| two_v * x),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interval::{iv, I};

    #[test]
    fn derivative_rules_on_f64() {
        let x = Dual::<f64, 2>::variable(3.0, 0);
        let y = Dual::<f64, 2>::variable(2.0, 1);
        let f = x * y / (x + y).sqrt() - x.sqr();
        let s = 5f64.sqrt();
        let fx = 2.0 / s - 6.0 / (2.0 * 5f64.powf(1.5)) - 6.0;
        let fy = 3.0 / s - 6.0 / (2.0 * 5f64.powf(1.5));
        assert!((f.v - (6.0 / s - 9.0)).abs() < 1e-12);
        assert!((f.d[0] - fx).abs() < 1e-12 && (f.d[1] - fy).abs() < 1e-12);
    }

    #[test]
    fn interval_duals_enclose_the_derivative() {
        let x = Dual::<I, 1>::variable(iv(1.0, 2.0), 0);
        let f = x.sqr() * x;
        // d/dx x³ = 3x² ∈ [3, 12]
        assert!(iv(3.0, 12.0).subset(f.d[0]));
        assert!(f.d[0].subset(iv(2.0, 16.0)));
    }
}
