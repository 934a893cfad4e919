//! The numbers the evaluator runs on: the `Num` trait, closed intervals with MPFR endpoints and
//! outward rounding (`Iv`), and forward-mode dual numbers over any `Num` (`Dual`, nested for
//! second derivatives).
//!
//! An `Iv` is empty (lo = +∞, hi = −∞) or a set [lo, hi] of reals, an infinite end meaning an
//! unbounded side. Every operation encloses the exact image at `PREC` bits (lower ends rounded
//! down, upper ends up), writing into preallocated endpoints. A partial operation over a set
//! that meets points outside its domain (÷ by a set containing 0, a negative power of one, √ of
//! a set with negative members, log of one with non-positive members) gives the whole line, and
//! so does an end that would be NaN: emptiness comes only from empty arguments, meets and
//! narrowing, and means "no point". No comparison holds for an empty interval.

use crate::eval::Prog;
use crate::model::{BOp, Fn1};
use rug::float::{Constant, Round};
use rug::ops::{AssignRound, Pow};
use rug::{Assign, Float, Rational};
use std::cell::RefCell;

/// The MPFR precision of every endpoint, in bits.
pub const PREC: u32 = 128;

/// A number type of the evaluator; operations write into `self` (operands are other slots).
pub trait Num: Clone + std::fmt::Debug {
    fn q(r: &Rational) -> Self;
    fn pi() -> Self;
    /// Undefined or unknown: the whole line (symbolically: unprovable).
    fn bad() -> Self;
    /// An interval as a constant.
    fn lift(x: &Iv) -> Self;
    fn set_q(&mut self, r: &Rational) {
        *self = Self::q(r);
    }
    fn bin(&mut self, o: BOp, a: &Self, b: &Self);
    fn powi(&mut self, a: &Self, n: i32);
    fn fun(&mut self, f: Fn1, a: &Self);
    /// The n-th derivative of sinc at a (n = 0: `fun(Sinc)`).
    fn sinc_d(&mut self, a: &Self, n: u32);
    /// Two enclosures of one quantity.
    fn meet(&mut self, a: &Self, b: &Self);
    /// x ∩ (−∞, sup b] (`upper`) or x ∩ [inf b, ∞).
    fn narrow(&mut self, x: &Self, b: &Self, upper: bool);
    /// Whether self ≤ b certainly.
    fn le(&self, b: &Self) -> bool;
    /// The value of root `k`, every slot before it in `vals`.
    fn root(p: &Prog, k: usize, vals: &mut [Self]) -> Self;
    fn int(n: i64) -> Self {
        Self::q(&Rational::from(n))
    }
    /// Whether the value is the empty set (for a dual number: its value).
    fn void(&self) -> bool;
    /// Whether the value is exactly the point 0 (only intervals say so).
    fn exact_zero(&self) -> bool {
        false
    }
}

/// a ∘ b as a new value.
pub fn op<T: Num>(o: BOp, a: &T, b: &T) -> T {
    let mut r = a.clone();
    r.bin(o, a, b);
    r
}

/// f(a) as a new value.
pub fn fun<T: Num>(f: Fn1, a: &T) -> T {
    let mut r = a.clone();
    r.fun(f, a);
    r
}

/// A closed interval (module doc).
#[derive(Clone, Debug, PartialEq)]
pub struct Iv {
    pub lo: Float,
    pub hi: Float,
}

thread_local! {
    static TMP: RefCell<Float> = RefCell::new(Float::new(PREC));
}

/// out = f(x) rounded by r (`Abs`: cos, for the ends of sin and cos).
fn ap(f: Fn1, out: &mut Float, x: &Float, r: Round) {
    let _ = match f {
        Fn1::Sqrt => out.assign_round(x.sqrt_ref(), r),
        Fn1::Log => out.assign_round(x.ln_ref(), r),
        Fn1::Exp => out.assign_round(x.exp_ref(), r),
        Fn1::Atan => out.assign_round(x.atan_ref(), r),
        Fn1::Sin => out.assign_round(x.sin_ref(), r),
        Fn1::Cos | Fn1::Abs | Fn1::Sinc => out.assign_round(x.cos_ref(), r),
    };
}

impl Iv {
    pub fn new(lo: f64, hi: f64) -> Iv {
        Iv { lo: Float::with_val(PREC, lo), hi: Float::with_val(PREC, hi) }
    }
    pub fn point(x: f64) -> Iv {
        Iv::new(x, x)
    }
    pub fn is_empty(&self) -> bool {
        self.lo.partial_cmp(&self.hi).is_none_or(|o| o.is_gt())
    }
    fn set(&mut self, lo: f64, hi: f64) {
        self.lo.assign(lo);
        self.hi.assign(hi);
    }
    /// After arithmetic: a NaN or crossed end gives the whole line.
    fn fix(&mut self) {
        let bad = self.lo.is_nan() || self.hi.is_nan() || self.lo > self.hi;
        let (lo_inf, hi_inf) =
            (self.lo.is_infinite() && self.lo.is_sign_positive(), self.hi.is_infinite() && self.hi.is_sign_negative());
        if bad || lo_inf || hi_inf {
            self.set(f64::NEG_INFINITY, f64::INFINITY);
        }
    }
    /// sup self ≤ inf b (< if `strict`), both non-empty.
    pub fn lt(&self, b: &Iv, strict: bool) -> bool {
        !self.is_empty() && !b.is_empty() && if strict { self.hi < b.lo } else { self.hi <= b.lo }
    }
    /// inf > 0 (≥ 0 unless `strict`).
    pub fn pos(&self, strict: bool) -> bool {
        !self.is_empty() && if strict { self.lo > 0 } else { self.lo >= 0 }
    }
    /// sup < 0 (≤ 0 unless `strict`).
    pub fn neg(&self, strict: bool) -> bool {
        !self.is_empty() && if strict { self.hi < 0 } else { self.hi <= 0 }
    }
    /// self ⊆ b (in b's interior if `strict`), both non-empty.
    pub fn within(&self, b: &Iv, strict: bool) -> bool {
        let ends = if strict { b.lo < self.lo && self.hi < b.hi } else { b.lo <= self.lo && self.hi <= b.hi };
        !self.is_empty() && !b.is_empty() && ends
    }
    pub fn hull(&self, b: &Iv) -> Iv {
        let mut r = self.clone();
        r.lo.min_mut(&b.lo);
        r.hi.max_mut(&b.hi);
        r
    }
    /// A binary64 point of the interval (its rounded midpoint; 0 or a finite end if unbounded).
    pub fn mid(&self) -> f64 {
        let (a, b) = (self.lo.to_f64(), self.hi.to_f64());
        match (a.is_finite(), b.is_finite()) {
            (true, true) => (a / 2.0 + b / 2.0).clamp(a, b),
            (true, false) => a.max(0.0),
            (false, true) => b.min(0.0),
            _ => 0.0,
        }
    }
    /// The sides as binary64 ends rounded outward.
    pub fn outer(&self) -> [f64; 2] {
        [self.lo.to_f64_round(Round::Down), self.hi.to_f64_round(Round::Up)]
    }
    /// lo, hi = the least and greatest of f at the four corners of a × b (NaN corners skipped).
    fn corners(&mut self, a: &Iv, b: &Iv, f: fn(&mut Float, &Float, &Float, Round)) {
        let c = [(&a.lo, &b.lo), (&a.lo, &b.hi), (&a.hi, &b.lo), (&a.hi, &b.hi)];
        f(&mut self.lo, c[0].0, c[0].1, Round::Down);
        f(&mut self.hi, c[0].0, c[0].1, Round::Up);
        TMP.with_borrow_mut(|t| {
            for (x, y) in &c[1..] {
                f(t, x, y, Round::Down);
                self.lo.min_mut(t);
                f(t, x, y, Round::Up);
                self.hi.max_mut(t);
            }
        });
    }
    /// self = a·b from the two corners that the signs select, when every end is finite and
    /// nonzero and a or b has one sign (then each product is nonzero and rounding is monotone:
    /// the same ends as `corners`, bit for bit); false (nothing written) otherwise.
    fn mul_by_signs(&mut self, a: &Iv, b: &Iv) -> bool {
        let plain = |x: &Float| x.is_normal();
        if ![&a.lo, &a.hi, &b.lo, &b.hi].into_iter().all(plain) {
            return false;
        }
        let sign = |x: &Iv| {
            if x.lo.is_sign_positive() {
                1
            } else if x.hi.is_sign_negative() {
                -1
            } else {
                0
            }
        };
        let (lo, hi) = match (sign(a), sign(b)) {
            (1, 1) => ((&a.lo, &b.lo), (&a.hi, &b.hi)),
            (1, -1) => ((&a.hi, &b.lo), (&a.lo, &b.hi)),
            (-1, 1) => ((&a.lo, &b.hi), (&a.hi, &b.lo)),
            (-1, -1) => ((&a.hi, &b.hi), (&a.lo, &b.lo)),
            (1, 0) => ((&a.hi, &b.lo), (&a.hi, &b.hi)),
            (-1, 0) => ((&a.lo, &b.hi), (&a.lo, &b.lo)),
            (0, 1) => ((&a.lo, &b.hi), (&a.hi, &b.hi)),
            (0, -1) => ((&a.hi, &b.lo), (&a.lo, &b.lo)),
            _ => return false,
        };
        self.lo.assign_round(lo.0 * lo.1, Round::Down);
        self.hi.assign_round(hi.0 * hi.1, Round::Up);
        true
    }
    /// Whether a point c + 2kπ may lie in [lo, hi].
    fn has_critical(&self, c: &Iv) -> bool {
        let two_pi = op(BOp::Add, &Iv::pi(), &Iv::pi());
        let q = |x: &Float| op(BOp::Div, &op(BOp::Sub, &Iv { lo: x.clone(), hi: x.clone() }, c), &two_pi);
        Float::with_val(PREC, q(&self.lo).lo.ceil_ref()) <= Float::with_val(PREC, q(&self.hi).hi.floor_ref())
    }
}

impl Num for Iv {
    fn int(n: i64) -> Iv {
        match i32::try_from(n) {
            Ok(k) => Iv::new(f64::from(k), f64::from(k)),
            Err(_) => Iv::q(&Rational::from(n)),
        }
    }
    fn void(&self) -> bool {
        self.is_empty()
    }
    fn exact_zero(&self) -> bool {
        self.lo.is_zero() && self.hi.is_zero()
    }
    fn q(r: &Rational) -> Iv {
        let mut x = Iv::point(0.0);
        x.set_q(r);
        x
    }
    fn set_q(&mut self, r: &Rational) {
        self.lo.assign_round(r, Round::Down);
        self.hi.assign_round(r, Round::Up);
    }
    fn pi() -> Iv {
        let pi = |r| Float::with_val_round(PREC, Constant::Pi, r).0;
        Iv { lo: pi(Round::Down), hi: pi(Round::Up) }
    }
    fn bad() -> Iv {
        Iv::new(f64::NEG_INFINITY, f64::INFINITY)
    }
    fn lift(x: &Iv) -> Iv {
        x.clone()
    }
    fn bin(&mut self, o: BOp, a: &Iv, b: &Iv) {
        use Round::{Down as D, Up as U};
        if a.is_empty() || b.is_empty() {
            return self.set(f64::INFINITY, f64::NEG_INFINITY);
        }
        match o {
            BOp::Add => _ = (self.lo.assign_round(&a.lo + &b.lo, D), self.hi.assign_round(&a.hi + &b.hi, U)),
            BOp::Sub => _ = (self.lo.assign_round(&a.lo - &b.hi, D), self.hi.assign_round(&a.hi - &b.lo, U)),
            // xy and x/y (0 ∉ y) are monotone in each argument: the extremes are at corners,
            // with 0·∞ = 0 (a factor 0 makes the whole edge 0).
            BOp::Mul if self.mul_by_signs(a, b) => {}
            BOp::Mul => self.corners(a, b, |o, x, y, r| {
                let _ = if x.is_zero() || y.is_zero() { o.assign_round(0, r) } else { o.assign_round(x * y, r) };
            }),
            BOp::Div if b.lo > 0 || b.hi < 0 => self.corners(a, b, |o, x, y, r| _ = o.assign_round(x / y, r)),
            BOp::Div => return self.set(f64::NEG_INFINITY, f64::INFINITY),
            BOp::Min => _ = (self.lo.assign(a.lo.min_ref(&b.lo)), self.hi.assign(a.hi.min_ref(&b.hi))),
            BOp::Max => _ = (self.lo.assign(a.lo.max_ref(&b.lo)), self.hi.assign(a.hi.max_ref(&b.hi))),
        }
        self.fix();
    }
    fn powi(&mut self, a: &Iv, n: i32) {
        if a.is_empty() {
            return self.set(f64::INFINITY, f64::NEG_INFINITY);
        }
        let k = n.unsigned_abs();
        let (lo, hi) = if k % 2 == 1 || a.lo >= 0 {
            (a.lo.clone(), a.hi.clone())
        } else if a.hi <= 0 {
            (-a.hi.clone(), -a.lo.clone())
        } else {
            (Float::new(PREC), Float::with_val(PREC, -&a.lo).max(&a.hi))
        };
        // By reference: the power is computed in the direction given (by value, `pow` would
        // round to nearest before the assignment).
        self.lo.assign_round((&lo).pow(k), Round::Down);
        self.hi.assign_round((&hi).pow(k), Round::Up);
        self.fix();
        if n < 0 {
            let p = self.clone();
            self.bin(BOp::Div, &Iv::int(1), &p);
        }
    }
    fn fun(&mut self, f: Fn1, a: &Iv) {
        let z = Iv::int(0);
        match f {
            _ if a.is_empty() => return self.set(f64::INFINITY, f64::NEG_INFINITY),
            Fn1::Sinc => return self.sinc_d(a, 0),
            Fn1::Sqrt | Fn1::Log if a.lo < 0 || (f == Fn1::Log && a.lo == 0) => {
                self.set(f64::NEG_INFINITY, f64::INFINITY)
            }
            Fn1::Abs if z.le(a) => self.clone_from(a),
            Fn1::Abs if a.le(&z) => self.bin(BOp::Sub, &z, a),
            Fn1::Abs => _ = (self.lo.assign(0), self.hi.assign(Float::with_val(PREC, -&a.lo).max(&a.hi))),
            Fn1::Sin | Fn1::Cos if Float::with_val(PREC, &a.hi - &a.lo) >= 6 => self.set(-1.0, 1.0),
            Fn1::Sin | Fn1::Cos => {
                // The extremes are at the ends or at critical points: maxima at c + 2kπ, minima
                // at c + π + 2kπ, with c = π/2 for sin and 0 for cos.
                let c = if f == Fn1::Sin { op(BOp::Div, &Iv::pi(), &Iv::int(2)) } else { z };
                let (max, min) = (a.has_critical(&c), a.has_critical(&op(BOp::Add, &c, &Iv::pi())));
                let mut t = Float::new(PREC);
                ap(f, &mut self.lo, &a.lo, Round::Down);
                ap(f, &mut t, &a.hi, Round::Down);
                self.lo.min_mut(&t);
                ap(f, &mut self.hi, &a.lo, Round::Up);
                ap(f, &mut t, &a.hi, Round::Up);
                self.hi.max_mut(&t);
                _ = (min.then(|| self.lo.assign(-1)), max.then(|| self.hi.assign(1)));
            }
            _ => _ = (ap(f, &mut self.lo, &a.lo, Round::Down), ap(f, &mut self.hi, &a.hi, Round::Up)),
        }
        self.fix();
    }
    fn sinc_d(&mut self, a: &Iv, n: u32) {
        *self = sinc_iv(a, n);
    }
    fn meet(&mut self, a: &Iv, b: &Iv) {
        self.lo.assign(a.lo.max_ref(&b.lo));
        self.hi.assign(a.hi.min_ref(&b.hi));
        if self.is_empty() {
            self.set(f64::INFINITY, f64::NEG_INFINITY);
        }
    }
    fn narrow(&mut self, x: &Iv, b: &Iv, upper: bool) {
        self.clone_from(x);
        if upper {
            self.hi.min_mut(&b.hi)
        } else {
            self.lo.max_mut(&b.lo)
        }
        if self.is_empty() || b.is_empty() {
            self.set(f64::INFINITY, f64::NEG_INFINITY);
        }
    }
    fn le(&self, b: &Iv) -> bool {
        self.lt(b, false)
    }
    fn root(p: &Prog, k: usize, vals: &mut [Iv]) -> Iv {
        crate::eval::certify(p, k, vals)
    }
}

/// A dual number v + Σ d_i ε_i; missing derivatives are 0 (constants carry none). Unknown
/// derivatives (at a kink of |·|, min or max whose side is undecided) are the whole line.
#[derive(Clone, Debug)]
pub struct Dual<T> {
    pub v: T,
    pub d: Vec<T>,
}

/// The derivative count that marks unknown derivatives (more than any program's directions).
const BAD_LEN: usize = 64;

impl<T: Num> Dual<T> {
    pub fn cst(v: T) -> Self {
        Dual { v, d: Vec::new() }
    }
    /// The variable number i of n, at v.
    pub fn var(v: T, i: usize, n: usize) -> Self {
        Dual { v, d: (0..n).map(|j| T::int(i64::from(i == j))).collect() }
    }
    /// Derivative i.
    pub fn di(&self, i: usize) -> T {
        self.d.get(i).cloned().unwrap_or_else(|| T::int(0))
    }
    /// Sets derivative i to f(a'ᵢ, b'ᵢ, out) for every i, in place (missing ones are 0).
    fn zip_into(&mut self, a: &Self, b: &Self, mut f: impl FnMut(&T, &T, &mut T)) {
        let n = a.d.len().max(b.d.len());
        let zero = (a.d.len() != b.d.len()).then(|| T::int(0));
        self.d.truncate(n);
        let longer = if a.d.len() == n { &a.d } else { &b.d };
        self.d.extend(longer[self.d.len()..].iter().cloned());
        for (i, out) in self.d.iter_mut().enumerate() {
            if let (Some(x), Some(y)) = (a.d.get(i).or(zero.as_ref()), b.d.get(i).or(zero.as_ref())) {
                f(x, y, out);
            }
        }
    }
    /// The derivatives of a ∘ b when an operand is a constant (no derivatives) and both values
    /// are non-empty, without the constant's terms: each is an exact zero (0·w = [0, 0] for a
    /// non-empty w, and s + [0, 0] = s − [0, 0] = s), so for intervals the result is the full
    /// rule's (up to the sign of a zero endpoint); for nested dual numbers, whose inner
    /// derivatives may be empty under a non-empty value, it may be a wider valid enclosure.
    /// False (nothing written) where no such shortcut applies.
    fn constant_operand(&mut self, o: BOp, a: &Self, b: &Self) -> bool {
        match (o, a.d.is_empty(), b.d.is_empty()) {
            (BOp::Add | BOp::Sub, _, true) => self.d.clone_from(&a.d),
            (BOp::Add, true, false) => self.d.clone_from(&b.d),
            (BOp::Mul, true, _) => map_into(&mut self.d, &b.d, |r, x| r.bin(BOp::Mul, x, &a.v)),
            (BOp::Mul, false, true) => map_into(&mut self.d, &a.d, |r, x| r.bin(BOp::Mul, x, &b.v)),
            (BOp::Div, _, true) => map_into(&mut self.d, &a.d, |r, x| r.bin(BOp::Div, x, &b.v)),
            _ => return false,
        }
        true
    }
    /// Sets the value and the derivatives k·a' (or unknown ones).
    fn chain(&mut self, v: T, a: &Self, k: Option<T>) {
        match k {
            None => self.d = vec![T::bad(); BAD_LEN],
            Some(k) => map_into(&mut self.d, &a.d, |out, x| out.bin(BOp::Mul, &k, x)),
        }
        self.v = v;
    }
}

/// Sets out to one entry per entry x of d, each written by f(out, x) in place.
fn map_into<T: Num>(out: &mut Vec<T>, d: &[T], f: impl Fn(&mut T, &T)) {
    out.truncate(d.len());
    out.extend(d[out.len()..].iter().cloned());
    out.iter_mut().zip(d).for_each(|(r, x)| f(r, x));
}

impl<T: Num> Num for Dual<T> {
    fn void(&self) -> bool {
        self.v.void()
    }
    fn q(r: &Rational) -> Self {
        Dual::cst(T::q(r))
    }
    fn pi() -> Self {
        Dual::cst(T::pi())
    }
    fn bad() -> Self {
        Dual { v: T::bad(), d: vec![T::bad(); BAD_LEN] }
    }
    fn lift(x: &Iv) -> Self {
        Dual::cst(T::lift(x))
    }
    fn bin(&mut self, o: BOp, a: &Self, b: &Self) {
        // In place (self is another slot than a and b); a product or quotient uses two scratch
        // values.
        self.v.bin(o, &a.v, &b.v);
        if !a.v.void() && !b.v.void() && self.constant_operand(o, a, b) {
            return;
        }
        match o {
            BOp::Add | BOp::Sub => self.zip_into(a, b, |x, y, out| out.bin(o, x, y)),
            BOp::Mul => {
                let (av, bv, mut t, mut u) = (&a.v, &b.v, a.v.clone(), a.v.clone());
                self.zip_into(a, b, |x, y, out| {
                    t.bin(BOp::Mul, x, bv);
                    u.bin(BOp::Mul, av, y);
                    out.bin(BOp::Add, &t, &u);
                })
            }
            // (u/w)' = (u' − (u/w)w')/w.
            BOp::Div => {
                let (v, bv, mut t, mut u) = (self.v.clone(), &b.v, a.v.clone(), a.v.clone());
                self.zip_into(a, b, |x, y, out| {
                    t.bin(BOp::Mul, &v, y);
                    u.bin(BOp::Sub, x, &t);
                    out.bin(BOp::Div, &u, bv);
                })
            }
            _ => match (o == BOp::Min, a.v.le(&b.v), b.v.le(&a.v)) {
                (true, true, _) | (false, _, true) => self.d.clone_from(&a.d),
                (true, _, true) | (false, true, _) => self.d.clone_from(&b.d),
                _ => self.d = vec![T::bad(); BAD_LEN],
            },
        }
    }
    fn powi(&mut self, a: &Self, n: i32) {
        let (mut p, mut v) = (a.v.clone(), a.v.clone());
        p.powi(&a.v, n - 1);
        v.powi(&a.v, n);
        self.chain(v, a, Some(op(BOp::Mul, &T::int(n.into()), &p)));
    }
    fn fun(&mut self, f: Fn1, a: &Self) {
        let (one, z, v) = (T::int(1), T::int(0), fun(f, &a.v));
        let k = match f {
            Fn1::Sqrt => Some(op(BOp::Div, &one, &op(BOp::Add, &v, &v))),
            Fn1::Sin => Some(fun(Fn1::Cos, &a.v)),
            Fn1::Cos => Some(op(BOp::Sub, &z, &fun(Fn1::Sin, &a.v))),
            Fn1::Exp => Some(v.clone()),
            Fn1::Log => Some(op(BOp::Div, &one, &a.v)),
            Fn1::Atan => Some(op(BOp::Div, &one, &op(BOp::Add, &one, &op(BOp::Mul, &a.v, &a.v)))),
            Fn1::Abs if z.le(&a.v) => Some(one),
            Fn1::Abs if a.v.le(&z) => Some(op(BOp::Sub, &z, &one)),
            Fn1::Abs => None,
            Fn1::Sinc => Some(sinc_of(&a.v, 1)),
        };
        self.chain(v, a, k);
    }
    fn sinc_d(&mut self, a: &Self, n: u32) {
        self.chain(sinc_of(&a.v, n), a, Some(sinc_of(&a.v, n + 1)));
    }
    fn meet(&mut self, a: &Self, b: &Self) {
        self.v.meet(&a.v, &b.v);
        self.zip_into(a, b, |x, y, out| out.meet(x, y));
    }
    fn narrow(&mut self, x: &Self, b: &Self, upper: bool) {
        self.d.clone_from(&x.d);
        self.v.narrow(&x.v, &b.v, upper);
    }
    fn le(&self, b: &Self) -> bool {
        self.v.le(&b.v)
    }
    fn root(p: &Prog, k: usize, vals: &mut [Self]) -> Self {
        crate::eval::root_dual(p, k, vals)
    }
}

/// sinc⁽ⁿ⁾(a) as a new value.
pub fn sinc_of<T: Num>(a: &T, n: u32) -> T {
    let mut r = a.clone();
    r.sinc_d(a, n);
    r
}

/// The terms kept near 0 by `sinc_iv`.
const SINC_TERMS: u32 = 40;

/// sinc⁽ⁿ⁾ over an interval, sinc x = sin x / x (sinc 0 = 1).
///
/// From sinc x = ∫₀¹ cos(tx) dt: sinc⁽ⁿ⁾(x) = ∫₀¹ tⁿ cos(tx + nπ/2) dt. Hence (i) |sinc⁽ⁿ⁾| ≤
/// ∫₀¹ tⁿ dt = 1/(n + 1) everywhere. (ii) For |x| ≤ 1: Taylor's theorem for cos about nπ/2 with
/// N terms, cos(y + nπ/2) = Σ_{k<N} cos((n + k)π/2) yᵏ/k! + ρ, |ρ| ≤ |y|ᴺ/N!; with y = tx and
/// ∫₀¹ tⁿ⁺ᵏ dt = 1/(n + k + 1): sinc⁽ⁿ⁾(x) = Σ_{k<N} cos((n + k)π/2) xᵏ/(k!(n + k + 1)) + ρ',
/// |ρ'| ≤ |x|ᴺ/(N!(n + N + 1)); the coefficients are exact rationals rounded outward, the powers
/// interval powers, N = 40 (|ρ'| < 2⁻¹⁵⁰). (iii) For |x| ≥ 1: differentiating x·sinc x = sin x
/// n times, x sinc⁽ⁿ⁾ + n sinc⁽ⁿ⁻¹⁾ = sin⁽ⁿ⁾ x, so sinc⁽ⁿ⁾ = (sin(x + nπ/2) − n sinc⁽ⁿ⁻¹⁾)/x,
/// evaluated upwards from sin x / x. The argument is cut at ±1, each piece enclosed, the hull
/// met with (i).
pub fn sinc_iv(a: &Iv, n: u32) -> Iv {
    if a.is_empty() {
        return Iv::new(f64::INFINITY, f64::NEG_INFINITY);
    }
    let (one, m1) = (Float::with_val(PREC, 1), Float::with_val(PREC, -1));
    let piece = |lo: &Float, hi: &Float| Iv { lo: lo.clone(), hi: hi.clone() };
    let (lo_in, hi_in) = (Float::with_val(PREC, a.lo.max_ref(&m1)), Float::with_val(PREC, a.hi.min_ref(&one)));
    let mut parts: Vec<Iv> = Vec::new();
    if a.lo < -1 {
        parts.push(sinc_far(&piece(&a.lo, &Float::with_val(PREC, a.hi.min_ref(&m1))), n));
    }
    if a.hi > 1 {
        parts.push(sinc_far(&piece(&Float::with_val(PREC, a.lo.max_ref(&one)), &a.hi), n));
    }
    if a.lo <= 1 && a.hi >= -1 {
        parts.push(sinc_near(&piece(&lo_in, &hi_in), n));
    }
    let mut out = parts[0].clone();
    for p in &parts[1..] {
        out = out.hull(p);
    }
    let b = Iv::q(&Rational::from((1, n + 1)));
    let bound = Iv { lo: -b.hi.clone(), hi: b.hi };
    let mut r = out.clone();
    r.meet(&out, &bound);
    r
}

thread_local! {
    /// Per n: the coefficients of (ii) by powers of x² (the k ≡ n mod 2) and N!(n + N + 1).
    static SINC_COEF: RefCell<Vec<(Vec<Iv>, Iv)>> = const { RefCell::new(Vec::new()) };
}

/// (ii) of `sinc_iv`, on a piece inside [−1, 1].
fn sinc_near(x: &Iv, n: u32) -> Iv {
    let (c, den) = SINC_COEF.with_borrow_mut(|cache| {
        while cache.len() <= n as usize {
            let m = cache.len() as u32;
            let (mut c, mut fact) = (Vec::new(), rug::Integer::from(1));
            for k in 0..SINC_TERMS {
                if k > 0 {
                    fact *= k;
                }
                if (m + k).is_multiple_of(2) {
                    let sign = if ((m + k) / 2).is_multiple_of(2) { 1 } else { -1 };
                    c.push(Iv::q(&Rational::from((rug::Integer::from(sign), fact.clone() * (m + k + 1)))));
                }
            }
            fact *= SINC_TERMS;
            cache.push((c, Iv::q(&Rational::from(fact * (m + SINC_TERMS + 1)))));
        }
        cache[n as usize].clone()
    });
    // Σ_k c_k x^k over k ≡ n (mod 2): x^(n mod 2) · Σ_i c_i (x²)^i, by Horner in x².
    let mut y = x.clone();
    y.powi(x, 2);
    let mut sum = Iv::int(0);
    for ci in c.iter().rev() {
        sum = op(BOp::Add, &op(BOp::Mul, &sum, &y), ci);
    }
    if n % 2 == 1 {
        sum = op(BOp::Mul, &sum, x);
    }
    let mut ax = x.clone();
    ax.fun(Fn1::Abs, x);
    let mut pw = ax.clone();
    pw.powi(&ax, SINC_TERMS as i32);
    let r = op(BOp::Div, &pw, &den).hi;
    op(BOp::Add, &sum, &Iv { lo: -r.clone(), hi: r })
}

/// (iii) of `sinc_iv`, on a piece with |x| ≥ 1.
fn sinc_far(x: &Iv, n: u32) -> Iv {
    let z = Iv::int(0);
    let trig = |m: u32| match m % 4 {
        0 => fun(Fn1::Sin, x),
        1 => fun(Fn1::Cos, x),
        2 => op(BOp::Sub, &z, &fun(Fn1::Sin, x)),
        _ => op(BOp::Sub, &z, &fun(Fn1::Cos, x)),
    };
    let mut f = op(BOp::Div, &trig(0), x);
    for m in 1..=n {
        f = op(BOp::Div, &op(BOp::Sub, &trig(m), &op(BOp::Mul, &Iv::int(m.into()), &f)), x);
    }
    f
}

/// A binary64 upper (or lower) bound of an endpoint, in round-trip form: the shortest decimal
/// of the next binary64 value beyond it, which lies strictly beyond the endpoint.
pub fn bound(x: &Float, up: bool) -> String {
    decimal(x, up, 10)
}

/// A binary64 `x` as a decimal of `digits` significant digits rounded up or down.
pub fn decimal64(x: f64, up: bool, digits: usize) -> String {
    decimal(&Float::with_val(53, x), up, digits)
}

/// `x` as a decimal of `digits` significant digits rounded up or down (MPFR's exact output).
pub fn decimal(x: &Float, up: bool, digits: usize) -> String {
    if !x.is_normal() {
        return if x.is_infinite() {
            format!("{}inf", if x.is_sign_negative() { "-" } else { "" })
        } else {
            "0".into()
        };
    }
    let s = x.to_string_radix_round(10, Some(digits), if up { Round::Up } else { Round::Down });
    let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
    let m = if m.contains('.') { m.trim_end_matches('0').trim_end_matches('.') } else { m };
    if e == "0" {
        m.into()
    } else {
        format!("{m}e{e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn iv(a: f64, b: f64) -> Iv {
        Iv::new(a, b)
    }
    /// x contains q up to binary64 rounding of q.
    fn has(x: &Iv, q: f64) -> bool {
        x.lo <= q + 1e-15 * (1.0 + q.abs()) && q - 1e-15 * (1.0 + q.abs()) <= x.hi
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(4000))]
        /// The sign-selected product is the four corners' product, bit for bit (zeros, infinities
        /// and 128-bit ends included: those take the corners' path).
        #[test]
        fn the_product_by_signs_is_the_corners_product(
            ends in proptest::collection::vec(proptest::prop_oneof![
                proptest::strategy::Just(0.0), proptest::strategy::Just(-0.0),
                proptest::strategy::Just(f64::INFINITY), proptest::strategy::Just(f64::NEG_INFINITY),
                -1e6f64..1e6, -1e-300f64..1e-300,
            ], 4),
            third in proptest::bool::ANY,
        ) {
            let sorted = |x: f64, y: f64| if x <= y { iv(x, y) } else { iv(y, x) };
            let (mut a, b) = (sorted(ends[0], ends[1]), sorted(ends[2], ends[3]));
            if third {
                // An end that binary64 cannot hold.
                a.lo = Float::with_val(PREC, &a.lo - Float::with_val(PREC, 1) / 3u32);
            }
            let mut fast = iv(0.0, 0.0);
            fast.bin(BOp::Mul, &a, &b);
            let mut slow = iv(0.0, 0.0);
            slow.corners(&a, &b, |o, x, y, r| {
                let _ = if x.is_zero() || y.is_zero() { o.assign_round(0, r) } else { o.assign_round(x * y, r) };
            });
            slow.fix();
            let same = |x: &Float, y: &Float| (x.is_nan() && y.is_nan()) || (x == y && x.is_sign_negative() == y.is_sign_negative());
            proptest::prop_assert!(same(&fast.lo, &slow.lo) && same(&fast.hi, &slow.hi), "{a:?} × {b:?}: {fast:?} vs {slow:?}");
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(3000))]
        /// A constant operand written with no derivatives gives the derivatives of the same
        /// operand written with explicit zero ones (the full rule), for every operation, empty
        /// and unbounded values included, and two constants give a constant; a matrix product
        /// that leaves out exact-zero terms is the product summing every term.
        #[test]
        fn a_constant_operand_gives_the_full_rules_derivatives(
            ends in proptest::collection::vec(proptest::prop_oneof![
                proptest::strategy::Just(0.0), proptest::strategy::Just(f64::INFINITY),
                proptest::strategy::Just(f64::NEG_INFINITY), proptest::strategy::Just(f64::NAN),
                -1e3f64..1e3,
            ], 16),
            which in 0usize..3,
            o in proptest::sample::select(vec![BOp::Add, BOp::Sub, BOp::Mul, BOp::Div, BOp::Min, BOp::Max]),
        ) {
            // Values as the arithmetic leaves them (`fix`: [∞, ∞] is the whole line), or empty.
            let sorted = |x: f64, y: f64| {
                let mut r = if x <= y { iv(x, y) } else { iv(y, x) };
                r.fix();
                if x.is_nan() || y.is_nan() { iv(1.0, 0.0) } else { r }
            };
            let ivs: Vec<Iv> = ends.chunks(2).map(|c| sorted(c[0], c[1])).collect();
            let var = |k: usize| Dual { v: ivs[k].clone(), d: vec![ivs[k + 1].clone(), ivs[k + 2].clone()] };
            let (short, full) = (Dual::cst(ivs[5].clone()), Dual { v: ivs[5].clone(), d: vec![iv(0.0, 0.0); 2] });
            let (a_short, b_short, a_full, b_full) = match which {
                0 => (short.clone(), var(0), full.clone(), var(0)),
                1 => (var(0), short.clone(), var(0), full.clone()),
                _ => (short.clone(), short.clone(), full.clone(), full.clone()),
            };
            let (mut fast, mut slow) = (var(1), var(1));
            fast.bin(o, &a_short, &b_short);
            slow.bin(o, &a_full, &b_full);
            // Two constants have a constant result under + − × ÷ (the full rule's zeros are
            // for the derivatives one operand has); min and max keep their rule.
            if which == 2 && ![BOp::Min, BOp::Max].contains(&o) {
                proptest::prop_assert!(fast.d.is_empty());
                slow.d.clear();
            }
            let same = |x: &Iv, y: &Iv| (x.is_empty() && y.is_empty()) || (x.lo == y.lo && x.hi == y.hi);
            let zero = iv(0.0, 0.0);
            let n = fast.d.len().max(slow.d.len());
            let (fd, sd) = (|i: usize| fast.d.get(i).unwrap_or(&zero).clone(), |i: usize| slow.d.get(i).unwrap_or(&zero).clone());
            proptest::prop_assert!(same(&fast.v, &slow.v) && (0..n).all(|i| same(&fd(i), &sd(i))), "{o:?} {which}: {fast:?} vs {slow:?}");
            let m = |k: usize| vec![vec![ivs[k].clone(), zero.clone()], vec![ivs[k + 1].clone(), ivs[k + 2].clone()]];
            let (x, y) = (m(0), m(3));
            let p = crate::linalg::mat_mul(&x, &y);
            for (i, row) in p.iter().enumerate() {
                for (j, e) in row.iter().enumerate() {
                    let t0 = op(BOp::Mul, &x[i][0], &y[0][j]);
                    let sum = op(BOp::Add, &op(BOp::Add, &zero, &t0), &op(BOp::Mul, &x[i][1], &y[1][j]));
                    proptest::prop_assert!(same(e, &sum), "({i}, {j}): {e:?} vs {sum:?}");
                }
            }
        }
    }

    /// xⁿ is rounded outward: the exact power of a 128-bit x lies in the enclosure, strictly
    /// inside where it is not representable (a power rounded to nearest passed a false claim).
    #[test]
    fn integer_powers_round_outward() {
        let x: Float = Float::with_val(PREC, 1) / 3u32;
        let a = Iv { lo: x.clone(), hi: x.clone() };
        for k in [2, 3, 5, 7] {
            let mut r = a.clone();
            r.powi(&a, k);
            let exact = x.to_rational().unwrap().pow(k as u32);
            let (lo, hi) = (r.lo.to_rational().unwrap(), r.hi.to_rational().unwrap());
            assert!(lo < exact && exact < hi, "x^{k}: [{}, {}]", r.lo, r.hi);
        }
    }

    #[test]
    fn arithmetic_encloses() {
        let inf = f64::INFINITY;
        assert_eq!(op(BOp::Mul, &iv(0.0, 1.0), &iv(-inf, -1.0)), iv(-inf, 0.0));
        assert_eq!(op(BOp::Mul, &iv(0.0, 0.0), &iv(-inf, inf)), iv(0.0, 0.0));
        assert_eq!(op(BOp::Mul, &iv(-2.0, 3.0), &iv(-5.0, 7.0)), iv(-15.0, 21.0));
        assert_eq!(op(BOp::Div, &iv(1.0, inf), &iv(2.0, inf)), iv(0.0, inf));
        assert_eq!(op(BOp::Div, &iv(1.0, 2.0), &iv(0.0, 1.0)), Iv::bad());
        assert_eq!(op(BOp::Div, &iv(-4.0, 2.0), &iv(-2.0, -1.0)), iv(-2.0, 4.0));
        let mut s = Iv::bad();
        s.powi(&iv(-3.0, 2.0), 2);
        assert_eq!(s, iv(0.0, 9.0));
        s.powi(&iv(-3.0, 2.0), 3);
        assert_eq!(s, iv(-27.0, 8.0));
        s.powi(&iv(-3.0, 2.0), -1);
        assert_eq!(s, Iv::bad());
        s.powi(&iv(2.0, 4.0), -2);
        assert!(has(&s, 1.0 / 16.0) && has(&s, 0.25));
        s.powi(&iv(-3.0, 2.0), 0);
        assert_eq!(s, iv(1.0, 1.0));
        assert_eq!(fun(Fn1::Sqrt, &iv(-1.0, 4.0)), Iv::bad());
        assert_eq!(fun(Fn1::Sqrt, &iv(0.0, 4.0)), iv(0.0, 2.0));
        assert_eq!(fun(Fn1::Abs, &iv(-3.0, 2.0)), iv(0.0, 3.0));
        let third = op(BOp::Div, &Iv::int(1), &Iv::int(3));
        let back = op(BOp::Mul, &third, &Iv::int(3));
        assert!(back.lo < 1 && back.hi > 1);
        let mut e = iv(1.0, 1.0);
        e.set(f64::INFINITY, f64::NEG_INFINITY);
        assert!(op(BOp::Add, &e, &Iv::int(1)).is_empty() && !e.le(&Iv::int(1)) && !Iv::int(1).le(&e));
        assert!(fun(Fn1::Sqrt, &e).is_empty() && fun(Fn1::Log, &e).is_empty());
        assert_eq!(bound(&Float::with_val(PREC, 0.5), true), "5e-1");
        let third = Float::with_val(PREC, 1) / 3;
        assert_eq!((bound(&third, true), bound(&third, false)), ("3.333333334e-1".into(), "3.333333333e-1".into()));
        assert_eq!(bound(&(-third), true), "-3.333333333e-1");
    }

    #[test]
    fn trigonometry_and_transcendentals() {
        let s = fun(Fn1::Sin, &iv(1.0, 2.0));
        assert!(s.hi == 1 && has(&s, 1f64.sin()), "{s:?}");
        let c = fun(Fn1::Cos, &iv(3.0, 3.5));
        assert!(c.lo == -1 && has(&c, 3f64.cos()));
        let c = fun(Fn1::Cos, &iv(0.5, 1.0));
        assert!(has(&c, 1f64.cos()) && has(&c, 0.5f64.cos()) && c.hi < 0.88 && c.lo > 0.54, "{c:?}");
        assert_eq!(fun(Fn1::Sin, &iv(0.0, 7.0)), iv(-1.0, 1.0));
        let t = fun(Fn1::Atan, &iv(f64::NEG_INFINITY, 0.0));
        assert!(t.lo < -1.57 && t.lo > -1.58 && t.hi == 0);
        assert_eq!(fun(Fn1::Log, &iv(0.0, 1.0)), Iv::bad());
        assert!(has(&fun(Fn1::Exp, &iv(1.0, 1.0)), std::f64::consts::E));
    }

    #[test]
    fn duals_differentiate() {
        // d/dx x³/(1 + x) at 2 = (3x²(1 + x) − x³)/(1 + x)² = 28/9; d²/dx² by nesting.
        let x: Dual<Dual<Iv>> = Dual::var(Dual::var(Iv::int(2), 0, 1), 0, 1);
        let mut c = x.clone();
        c.powi(&x, 3);
        let f = op(BOp::Div, &c, &op(BOp::Add, &Dual::q(&Rational::from(1)), &x));
        assert!(has(&f.d[0].v, 28.0 / 9.0) && has(&f.v.d[0], 28.0 / 9.0));
        // f'' = 2x(x² + 3x + 3)/(1 + x)³ = 52/27.
        assert!(has(&f.d[0].d[0], 52.0 / 27.0));
        let s: Dual<Iv> = Dual::var(iv(-1.0, 1.0), 0, 1);
        assert!(fun(Fn1::Abs, &s).d.iter().all(|d| *d == Iv::bad()));
    }

    /// sinc, sinc' and sinc'' at x to at least 200 bits, from sin and cos (x ≠ 0; the limits at
    /// 0): the closed forms cancel about 2·log₂(1/|x|) bits near 0, which the working precision
    /// adds.
    fn sinc_ref(x: f64, n: u32) -> Float {
        let lost = if x == 0.0 { 0 } else { 2 * (-x.abs().log2()).max(0.0) as u32 };
        let p = 200 + lost;
        if x == 0.0 {
            // sinc(0) = 1, sinc'(0) = 0, sinc''(0) = −1/3 (exactly, not the double nearest it).
            return [Float::with_val(p, 1), Float::new(p), Float::with_val(p, -1) / 3u32][n as usize].clone();
        }
        let x = Float::with_val(p, x);
        let (s, c) = (Float::with_val(p, x.sin_ref()), Float::with_val(p, x.cos_ref()));
        let f0 = Float::with_val(p, &s / &x);
        let f1 = Float::with_val(p, &c - &f0) / &x;
        let f2 = (Float::with_val(p, -&s) - Float::with_val(p, 2 * &f1)) / &x;
        [f0, f1, f2][n as usize].clone()
    }

    fn holds(y: &Iv, r: &Float) -> bool {
        !y.is_empty() && y.lo <= *r && *r <= y.hi
    }

    #[test]
    fn sinc_at_zero_and_exactly() {
        let one = sinc_iv(&iv(0.0, 0.0), 0);
        assert!(holds(&one, &Float::with_val(PREC, 1)) && one.hi == 1, "{one:?}");
        assert!(has(&sinc_iv(&iv(0.0, 0.0), 2), -1.0 / 3.0));
        let wide = sinc_iv(&iv(-1e3, 1e3), 0);
        assert!(wide.lo >= -1 && wide.hi <= 1);
        let d = Dual::var(iv(0.0, 0.0), 0, 1);
        assert!(has(&fun(Fn1::Sinc, &d).di(0), 0.0));
        let dd = Dual::var(Dual::var(iv(2.0, 2.0), 0, 1), 0, 1);
        let f = fun(Fn1::Sinc, &dd);
        assert!(holds(&f.di(0).di(0), &sinc_ref(2.0, 2)) && holds(&f.v.di(0), &sinc_ref(2.0, 1)));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(2000))]
        #[test]
        fn sinc_encloses_200_bits(
            x in proptest::prop_oneof![proptest::strategy::Just(0.0), -1e-12f64..1e-12, -1e-6f64..1e-6, -1.5f64..1.5, -50.0f64..50.0],
            w in 0.0f64..1e-3,
            n in 0u32..3,
        ) {
            let y = sinc_iv(&iv(x, x), n);
            let r = sinc_ref(x, n);
            proptest::prop_assert!(holds(&y, &r), "sinc^({}) {} = {} not in {:?}", n, x, r, y);
            let wid = Float::with_val(PREC, &y.hi - &y.lo);
            proptest::prop_assert!(wid < 1e-25 * (1.0 + x.abs()), "{:?}", y);
            let b = sinc_iv(&iv(x - w, x + w), n);
            proptest::prop_assert!(holds(&b, &r) && holds(&b, &sinc_ref(x - w, n)) && holds(&b, &sinc_ref(x + w, n)));
            // The dual's derivative is sinc^(n+1).
            let d = Dual::var(iv(x, x), 0, 1);
            let mut e = d.clone();
            e.sinc_d(&d, n);
            if n < 2 {
                proptest::prop_assert!(holds(&e.di(0), &sinc_ref(x, n + 1)), "{:?}", e);
            }
        }
    }
}
