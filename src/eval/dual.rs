//! Forward-mode automatic differentiation: dual numbers v + Σ dᵢ εᵢ (εᵢ εⱼ = 0) over any
//! [`Scalar`], with up to [`MAX_DIRECTIONS`] seeded directions.
//!
//! Each operation applies the exact derivative rule (sum, product, quotient, chain rule), so
//! over intervals every component of the result encloses the partial derivative at every point
//! of the input box. Where a function is not differentiable (min, max, |·| at a tie), the
//! gradient is the hull of the one-sided gradients, which encloses Clarke's generalized
//! gradient: the mean-value inclusions the claims use stay valid. Nesting (`Dual<Dual<I>>`)
//! gives second derivatives.

use super::scalar::{Constant, Scalar, I};
use crate::model::expr::{BinOp, Fun};

/// The most directions a dual number carries.
pub const MAX_DIRECTIONS: usize = 8;

/// A dual number over `S`: value `v` and the derivatives `d[..n]` along `n` seeded directions.
#[derive(Clone, Debug)]
pub struct Dual<S> {
    /// The value.
    pub v: S,
    /// The derivatives (only the first `n` are meaningful).
    pub d: [S; MAX_DIRECTIONS],
    /// The number of directions.
    pub n: usize,
}

fn int<S: Scalar>(k: i32) -> S {
    S::int(k)
}

fn certainly_lt(a: &I, b: &I) -> bool {
    !a.is_empty() && !b.is_empty() && a.sup() < b.inf()
}

impl<S: Scalar> Dual<S> {
    /// A constant (zero derivatives) with `n` directions.
    pub fn constant(v: S, n: usize) -> Self {
        Dual {
            v,
            d: std::array::from_fn(|_| int(0)),
            n,
        }
    }

    /// The `i`-th of `n` independent variables, with value `v`.
    pub fn variable(v: S, i: usize, n: usize) -> Self {
        let mut x = Self::constant(v, n);
        x.d[i] = int(1);
        x
    }

    /// The derivatives as a vector.
    pub fn gradient(&self) -> Vec<S> {
        self.d[..self.n].to_vec()
    }

    fn with(&self, v: S, f: impl Fn(&S) -> S) -> Self {
        let mut d: [S; MAX_DIRECTIONS] = std::array::from_fn(|_| int(0));
        for (out, x) in d.iter_mut().zip(&self.d[..self.n]) {
            *out = f(x);
        }
        Dual { v, d, n: self.n }
    }

    fn zip(&self, o: &Self, v: S, f: impl Fn(&S, &S) -> S) -> Self {
        let n = self.n.max(o.n);
        let zero = int::<S>(0);
        let mut d: [S; MAX_DIRECTIONS] = std::array::from_fn(|_| int(0));
        for (i, out) in d.iter_mut().enumerate().take(n) {
            let a = if i < self.n { &self.d[i] } else { &zero };
            let b = if i < o.n { &o.d[i] } else { &zero };
            *out = f(a, b);
        }
        Dual { v, d, n }
    }

    /// Scales every derivative by the chain-rule factor `k`.
    fn chain(&self, v: S, k: &S) -> Self {
        self.with(v, |x| x.bin(BinOp::Mul, k))
    }
}

impl<S: Scalar> Scalar for Dual<S> {
    fn constant(c: &Constant) -> Self {
        Dual::constant(S::constant(c), 0)
    }
    fn int(k: i32) -> Self {
        Dual::constant(S::int(k), 0)
    }
    fn pi() -> Self {
        Dual::constant(S::pi(), 0)
    }
    fn neg(&self) -> Self {
        self.with(self.v.neg(), |x| x.neg())
    }
    fn bin(&self, op: BinOp, b: &Self) -> Self {
        // With one side constant (no directions) and neither value empty, the rules lose their
        // zero terms: 0 + y = y, 0·v = 0 (no product, no sum). Both sides with directions (the
        // common case) skip this test without looking at the values.
        let zero_terms = matches!(op, BinOp::Add | BinOp::Sub | BinOp::Mul);
        let constant_a = self.n == 0 && b.n > 0 && zero_terms;
        let constant_b = b.n == 0 && self.n > 0 && (zero_terms || op == BinOp::Div);
        if (constant_a || constant_b) && !self.v.value().is_empty() && !b.v.value().is_empty() {
            let v = self.v.bin(op, &b.v);
            return match (constant_a, op) {
                (true, BinOp::Add) => b.with(v, |y| y.clone()),
                (true, BinOp::Sub) => b.with(v, |y| y.neg()),
                (true, _) => b.with(v, |y| self.v.bin(BinOp::Mul, y)),
                (false, BinOp::Add | BinOp::Sub) => self.with(v, |x| x.clone()),
                (false, BinOp::Mul) => self.with(v, |x| x.bin(BinOp::Mul, &b.v)),
                (false, _) => self.with(v, |x| x.bin(BinOp::Div, &b.v)),
            };
        }
        match op {
            BinOp::Add => self.zip(b, self.v.bin(op, &b.v), |x, y| x.bin(BinOp::Add, y)),
            BinOp::Sub => self.zip(b, self.v.bin(op, &b.v), |x, y| x.bin(BinOp::Sub, y)),
            // A derivative that is exactly 0 (an input's unit seed in another direction) drops
            // its term: 0·v = 0 and 0 + w = w for non-empty intervals.
            BinOp::Mul => {
                let (a_ok, b_ok) = (!self.v.value().is_empty(), !b.v.value().is_empty());
                self.zip(b, self.v.bin(op, &b.v), |x, y| {
                    if b_ok && x.is_zero_interval() {
                        self.v.bin(BinOp::Mul, y)
                    } else if a_ok && y.is_zero_interval() {
                        x.bin(BinOp::Mul, &b.v)
                    } else {
                        x.bin(BinOp::Mul, &b.v)
                            .bin(BinOp::Add, &self.v.bin(BinOp::Mul, y))
                    }
                })
            }
            BinOp::Div => {
                let q = self.v.bin(BinOp::Div, &b.v);
                self.zip(b, q.clone(), |x, y| {
                    x.bin(BinOp::Sub, &q.bin(BinOp::Mul, y))
                        .bin(BinOp::Div, &b.v)
                })
            }
            BinOp::Min | BinOp::Max => {
                let (va, vb) = (self.v.value(), b.v.value());
                let a_smaller = certainly_lt(&va, &vb);
                let b_smaller = certainly_lt(&vb, &va);
                let pick_a = if op == BinOp::Min {
                    a_smaller
                } else {
                    b_smaller
                };
                let pick_b = if op == BinOp::Min {
                    b_smaller
                } else {
                    a_smaller
                };
                let v = self.v.bin(op, &b.v);
                if pick_a {
                    Dual { v, ..self.clone() }
                } else if pick_b {
                    Dual { v, ..b.clone() }
                } else {
                    self.zip(b, v, |x, y| x.hull(y))
                }
            }
        }
    }
    fn powi(&self, n: i32) -> Self {
        match n {
            0 => Dual::constant(int(1), self.n),
            1 => self.clone(),
            _ => {
                let k = int::<S>(n).bin(BinOp::Mul, &self.v.powi(n - 1));
                self.chain(self.v.powi(n), &k)
            }
        }
    }
    fn fun(&self, f: Fun) -> Self {
        let v = self.v.fun(f);
        let k = match f {
            Fun::Sqrt => int::<S>(1).bin(BinOp::Div, &int::<S>(2).bin(BinOp::Mul, &v)),
            Fun::Sin => self.v.fun(Fun::Cos),
            Fun::Cos => self.v.fun(Fun::Sin).neg(),
            Fun::Exp => v.clone(),
            Fun::Log => int::<S>(1).bin(BinOp::Div, &self.v),
            Fun::Atan => int::<S>(1).bin(BinOp::Div, &int::<S>(1).bin(BinOp::Add, &self.v.powi(2))),
            // sinc' encloses by its own rule near 0 (`sinc`): no division by x.
            Fun::Sinc => self.v.sinc_d(1),
            Fun::Abs => {
                let x = self.v.value();
                if !x.is_empty() && x.inf() > 0.0 {
                    int(1)
                } else if !x.is_empty() && x.sup() < 0.0 {
                    int(-1)
                } else {
                    return self.with(v, |d| d.hull(&d.neg()));
                }
            }
        };
        self.chain(v, &k)
    }
    fn sinc_d(&self, n: u32) -> Self {
        self.chain(self.v.sinc_d(n), &self.v.sinc_d(n + 1))
    }
    fn meet(&self, other: &Self) -> Self {
        self.zip(other, self.v.meet(&other.v), |a, b| a.meet(b))
    }
    fn hull(&self, other: &Self) -> Self {
        self.zip(other, self.v.hull(&other.v), |a, b| a.hull(b))
    }
    fn narrow_above(&mut self, hi: &Self) {
        self.v.narrow_above(&hi.v)
    }
    fn narrow_below(&mut self, lo: &Self) {
        self.v.narrow_below(&lo.v)
    }
    fn value(&self) -> I {
        self.v.value()
    }
    fn from_interval(x: I) -> Self {
        Dual::constant(S::from_interval(x), 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn iv(a: f64, b: f64) -> I {
        I::try_from((a, b)).unwrap()
    }

    #[test]
    fn product_and_quotient_rules() {
        let x = Dual::variable(iv(2.0, 2.0), 0, 2);
        let y = Dual::variable(iv(3.0, 3.0), 1, 2);
        let p = x
            .bin(BinOp::Mul, &y)
            .bin(BinOp::Div, &x.bin(BinOp::Add, &y));
        // p = xy/(x + y): ∂p/∂x = y²/(x + y)² = 9/25, ∂p/∂y = 4/25.
        assert!(p.d[0].contains(9.0 / 25.0) && p.d[1].contains(4.0 / 25.0));
    }

    #[test]
    fn second_derivatives_by_nesting() {
        let x: Dual<Dual<I>> = Dual::variable(Dual::variable(iv(1.5, 1.5), 0, 1), 0, 1);
        let f = x.fun(Fun::Sin);
        assert!(f.d[0].d[0].contains(-(1.5f64).sin()));
    }

    #[test]
    fn sinc_derivatives_enclose_the_exact_formulas() {
        // sinc'(x) = (x cos x − sin x)/x², sinc''(x) = −sinc x − 2 sinc'(x)/x; at 0: 0 and −1/3.
        for &x in &[0.0, 1e-7, 0.3, 1.0, 2.5, -7.0, 40.0] {
            let d: Dual<Dual<I>> = Dual::variable(Dual::variable(iv(x, x), 0, 1), 0, 1);
            let f = d.fun(Fun::Sinc);
            let (d1, d2) = if x.abs() < 1e-3 {
                // The series −x/3 + x³/30 and −1/3 + x²/10 (the closed forms cancel in f64).
                (-x / 3.0 + x.powi(3) / 30.0, -1.0 / 3.0 + x * x / 10.0)
            } else {
                let d1 = (x * x.cos() - x.sin()) / (x * x);
                (d1, -x.sin() / x - 2.0 * d1 / x)
            };
            let near =
                |a: I, b: f64| a.inf() - 1e-12 <= b && b <= a.sup() + 1e-12 && a.wid() < 1e-9;
            assert!(
                near(f.d[0].v, d1) && near(f.v.d[0], d1) && near(f.d[0].d[0], d2),
                "{x}: {f:?}"
            );
        }
        // Over a box containing 0 the derivative is an enclosure, not undefined.
        let g = Dual::variable(iv(-0.1, 0.2), 0, 1).fun(Fun::Sinc);
        assert!(
            g.d[0].contains(0.0) && g.d[0].inf() >= -0.07 && g.d[0].sup() <= 0.04,
            "{g:?}"
        );
    }

    fn end() -> impl proptest::strategy::Strategy<Value = f64> {
        use proptest::prelude::*;
        prop_oneof![
            Just(0.0),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            -1e3..1e3f64,
            -1e-300..1e-300f64
        ]
    }

    fn interval() -> impl proptest::strategy::Strategy<Value = I> {
        use proptest::prelude::*;
        (end(), end()).prop_filter_map("a side", |(a, b)| I::try_from((a.min(b), a.max(b))).ok())
    }

    /// The sum, difference, product, quotient, min and max rules written out in full (in the
    /// interval operations of `Scalar`), with no term skipped: what every shortcut of `bin`
    /// must reproduce.
    fn full_rule(op: BinOp, a: &Dual<I>, b: &Dual<I>) -> Dual<I> {
        let n = a.n.max(b.n);
        let zero = iv(0.0, 0.0);
        let da = |i: usize| if i < a.n { a.d[i] } else { zero };
        let db = |i: usize| if i < b.n { b.d[i] } else { zero };
        let (add, sub, mul, div) = (BinOp::Add, BinOp::Sub, BinOp::Mul, BinOp::Div);
        let q = a.v.bin(div, &b.v);
        let below = |x: &I, y: &I| !x.is_empty() && !y.is_empty() && x.sup() < y.inf();
        let (a_below, b_below) = (below(&a.v, &b.v), below(&b.v, &a.v));
        let (pick_a, pick_b) = if op == BinOp::Min {
            (a_below, b_below)
        } else {
            (b_below, a_below)
        };
        let d = std::array::from_fn(|i| match op {
            _ if i >= n => zero,
            BinOp::Min | BinOp::Max if pick_a => da(i),
            BinOp::Min | BinOp::Max if pick_b => db(i),
            BinOp::Min | BinOp::Max => da(i).hull(&db(i)),
            BinOp::Add => da(i).bin(add, &db(i)),
            BinOp::Sub => da(i).bin(sub, &db(i)),
            BinOp::Mul => da(i).bin(mul, &b.v).bin(add, &a.v.bin(mul, &db(i))),
            _ => da(i).bin(sub, &q.bin(mul, &db(i))).bin(div, &b.v),
        });
        Dual {
            v: a.v.bin(op, &b.v),
            d,
            n,
        }
    }

    fn dual(n: usize) -> impl proptest::strategy::Strategy<Value = Dual<I>> {
        use proptest::prelude::*;
        let derivative = prop_oneof![Just(iv(0.0, 0.0)), interval()];
        let value = prop_oneof![9 => interval(), 1 => Just(I::EMPTY)];
        (value, proptest::collection::vec(derivative, n)).prop_map(move |(v, d)| Dual {
            v,
            d: std::array::from_fn(|i| d.get(i).copied().unwrap_or(iv(0.0, 0.0))),
            n,
        })
    }

    proptest::proptest! {
        /// A constant (no directions) combined with a variable, and derivatives that are
        /// exactly 0, skip the rules' zero terms; the result is the full rule's, bit for bit
        /// (min and max: the side certainly smaller or larger, else the hull).
        #[test]
        fn the_shortcuts_give_the_full_rules_result(
            x in dual(3),
            y in dual(3),
            c in interval(),
        ) {
            let constant = Dual::constant(c, 0);
            // Beyond its directions a dual's derivatives are zero.
            let same = |a: &Dual<I>, b: &Dual<I>| a.v == b.v && a.d[..3] == b.d[..3];
            for op in [BinOp::Add, BinOp::Sub, BinOp::Mul, BinOp::Div, BinOp::Min, BinOp::Max] {
                for (a, b) in [(&x, &y), (&constant, &x), (&x, &constant)] {
                    proptest::prop_assert!(same(&a.bin(op, b), &full_rule(op, a, b)), "{op:?} {a:?} {b:?}");
                }
            }
        }
    }

    #[test]
    fn ties_take_the_hull_of_the_gradients() {
        let x = Dual::variable(iv(-1.0, 1.0), 0, 1);
        let a = x.fun(Fun::Abs);
        assert!(a.d[0].contains(1.0) && a.d[0].contains(-1.0));
        let pos = Dual::variable(iv(2.0, 3.0), 0, 1).fun(Fun::Abs);
        assert_eq!((pos.d[0].inf(), pos.d[0].sup()), (1.0, 1.0));
    }
}
