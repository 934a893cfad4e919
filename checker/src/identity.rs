//! Exact identities: the evaluator run over rational functions with rational coefficients
//! (`Sym`), in which π, √P, sin u, cos u, exp u, log u, atan u, |u|, sinc u (and its
//! derivatives), min and max are atoms
//! (new variables, one per distinct argument). An identity a = b is proved when the numerator
//! of a − b, reduced by r² = P for r = √P (P a polynomial) and cos²u = 1 − sin²u, is the zero
//! polynomial: each reduction preserves the value wherever the atoms are defined, so a = b at
//! every point where both sides are defined. Division by a numerator that reduces to zero, and
//! any value that depends on a root with no closed form, make an identity unprovable. √ of the
//! square of a rational, and the functions at 0 (log at 1), are exact.

use crate::eval::Prog;
use crate::model::{BOp, Fn1};
use crate::num::Num;
use rug::Rational;
use std::cell::RefCell;
use std::collections::BTreeMap;

/// A monomial: (variable, exponent > 0), sorted by variable.
type Mono = Vec<(usize, u32)>;

/// A polynomial.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Poly(BTreeMap<Mono, Rational>);

/// Variables from this index on are atoms.
const ATOM0: usize = 1 << 20;

/// The atoms met so far: kind (function index, or 9 for π, 10/11 for min/max), arguments, and
/// the square relation r² = P of √P and cos.
type Atom = ((u8, Vec<Sym>), Option<Poly>);

thread_local! {
    static ATOMS: RefCell<Vec<Atom>> = const { RefCell::new(Vec::new()) };
}

fn one() -> Rational {
    Rational::from(1)
}

impl Poly {
    fn c(r: Rational) -> Poly {
        Poly(if r == 0 { BTreeMap::new() } else { BTreeMap::from([(Vec::new(), r)]) })
    }
    fn var(v: usize) -> Poly {
        Poly(BTreeMap::from([(vec![(v, 1)], one())]))
    }
    pub fn is_zero(&self) -> bool {
        self.0.is_empty()
    }
    fn constant(&self) -> Option<Rational> {
        (self.0.keys().all(Vec::is_empty)).then(|| self.0.values().next().cloned().unwrap_or_default())
    }
    /// self + k·o.
    fn add(&self, o: &Poly, k: &Rational) -> Poly {
        let mut m = self.0.clone();
        for (t, c) in &o.0 {
            *m.entry(t.clone()).or_default() += Rational::from(c * k);
        }
        m.retain(|_, c| *c != 0);
        Poly(m)
    }
    fn mul(&self, o: &Poly) -> Poly {
        let mut p = Poly::default();
        for (a, ca) in &self.0 {
            let mut t = BTreeMap::new();
            for (b, cb) in &o.0 {
                let mut m: BTreeMap<usize, u32> = a.iter().cloned().collect();
                b.iter().for_each(|(v, e)| *m.entry(*v).or_default() += e);
                t.insert(m.into_iter().collect(), Rational::from(ca * cb));
            }
            p = p.add(&Poly(t), &one());
        }
        p
    }
    fn pow(&self, n: u32) -> Poly {
        (0..n).fold(Poly::c(one()), |p, _| p.mul(self))
    }
    /// The normal form: every power v^e (e ≥ 2) of an atom with a relation v² = s becomes
    /// v^(e mod 2)·s^(e div 2), atoms from the last to the first (a relation only brings in
    /// earlier atoms, or sin atoms, which have none).
    pub fn reduce(&self) -> Poly {
        let n = ATOMS.with_borrow(Vec::len);
        let mut p = self.clone();
        for j in (0..n).rev() {
            let Some(s) = ATOMS.with_borrow(|a| a.get(j).and_then(|a| a.1.clone())) else {
                continue;
            };
            let v = ATOM0 + j;
            let mut out = Poly::default();
            for (m, c) in &p.0 {
                let e = m.iter().find(|x| x.0 == v).map_or(0, |x| x.1);
                let mut rest: Mono = m.iter().filter(|x| x.0 != v || e < 2).cloned().collect();
                if e >= 2 && e % 2 == 1 {
                    rest.push((v, 1));
                    rest.sort();
                }
                let factor = if e >= 2 { s.pow(e / 2) } else { Poly::c(one()) };
                out = out.add(&Poly(BTreeMap::from([(rest, c.clone())])).mul(&factor), &one());
            }
            p = out;
        }
        p
    }
}

/// A rational function N/D, or `None` when unprovable.
#[derive(Clone, Debug, PartialEq)]
pub struct Sym(pub Option<(Poly, Poly)>);

/// Forgets every atom (before a new evaluation).
pub fn reset() {
    ATOMS.with_borrow_mut(Vec::clear);
}

/// The atom variable of `kind`, created if new.
fn atom(kind: (u8, Vec<Sym>)) -> Sym {
    let j = ATOMS.with_borrow_mut(|atoms| {
        if let Some(j) = atoms.iter().position(|a| a.0 == kind) {
            return j;
        }
        let square = match &kind {
            // √(N/d), d constant: r² = N/d.
            (0, a) => a[0].0.as_ref().and_then(|(n, d)| Some(Poly::default().add(n, &(one() / d.constant()?)))),
            // cos² u = 1 − sin² u, the sin atom created first.
            (2, a) => {
                let s = atoms.iter().position(|x| x.0 .0 == 1 && x.0 .1 == *a).unwrap_or_else(|| {
                    atoms.push(((1, a.clone()), None));
                    atoms.len() - 1
                });
                Some(Poly::c(one()).add(&Poly::var(ATOM0 + s).pow(2), &Rational::from(-1)))
            }
            _ => None,
        };
        atoms.push((kind, square));
        atoms.len() - 1
    });
    Sym::var(ATOM0 + j)
}

impl Sym {
    pub fn var(v: usize) -> Sym {
        Sym(Some((Poly::var(v), Poly::c(one()))))
    }
    /// N/D normalized: the first coefficient of D is 1.
    fn of(n: Poly, d: Poly) -> Sym {
        let Some(k) = d.0.values().next().map(|l| one() / l) else { return Sym(None) };
        // 0/d is 0: a constant, so that functions of it evaluate exactly (√(1 + (0/x)²) = 1).
        if n.0.values().all(|c| *c == 0) {
            return Sym::q(&Rational::new());
        }
        let z = Poly::default();
        Sym(Some((z.add(&n, &k), z.add(&d, &k))))
    }
    fn constant(&self) -> Option<Rational> {
        let (n, d) = self.0.as_ref()?;
        Some(n.constant()? / d.constant()?)
    }
    /// Whether a = b where both are defined: proved, disproved, or unprovable (`None`).
    pub fn equal(a: &Sym, b: &Sym) -> Option<bool> {
        Some(op2(BOp::Sub, a, b).0?.0.reduce().is_zero())
    }
}

fn op2(o: BOp, a: &Sym, b: &Sym) -> Sym {
    let (Some((na, da)), Some((nb, db))) = (&a.0, &b.0) else { return Sym(None) };
    let sign = Rational::from(if o == BOp::Sub { -1 } else { 1 });
    match o {
        BOp::Add | BOp::Sub if da == db => Sym::of(na.add(nb, &sign), da.clone()),
        BOp::Add | BOp::Sub => Sym::of(na.mul(db).add(&nb.mul(da), &sign), da.mul(db)),
        BOp::Mul => Sym::of(na.mul(nb), da.mul(db)),
        BOp::Div if nb.reduce().is_zero() => Sym(None),
        BOp::Div => Sym::of(na.mul(db), da.mul(nb)),
        _ if a == b => a.clone(),
        _ => atom((if o == BOp::Min { 10 } else { 11 }, vec![a.clone(), b.clone()])),
    }
}

impl Num for Sym {
    fn q(r: &Rational) -> Sym {
        Sym(Some((Poly::c(r.clone()), Poly::c(one()))))
    }
    fn pi() -> Sym {
        atom((9, Vec::new()))
    }
    fn bad() -> Sym {
        Sym(None)
    }
    fn lift(_: &crate::num::Iv) -> Sym {
        Sym(None)
    }
    fn void(&self) -> bool {
        self.0.is_none()
    }
    fn bin(&mut self, o: BOp, a: &Sym, b: &Sym) {
        *self = op2(o, a, b);
    }
    fn powi(&mut self, a: &Sym, n: i32) {
        let Some((p, q)) = &a.0 else { return *self = Sym(None) };
        let (p, q) =
            (Sym::of(p.pow(n.unsigned_abs()), Poly::c(one())), Sym::of(q.pow(n.unsigned_abs()), Poly::c(one())));
        *self = if n < 0 { op2(BOp::Div, &q, &p) } else { op2(BOp::Div, &p, &q) };
    }
    fn fun(&mut self, f: Fn1, a: &Sym) {
        if f == Fn1::Sinc {
            return self.sinc_d(a, 0);
        }
        let exact = a.constant().and_then(|c| match f {
            Fn1::Sqrt if c >= 0 && c.numer().is_perfect_square() && c.denom().is_perfect_square() => {
                Some(Rational::from((c.numer().clone().sqrt(), c.denom().clone().sqrt())))
            }
            Fn1::Abs => Some(c.abs()),
            Fn1::Sin | Fn1::Atan if c == 0 => Some(c),
            Fn1::Cos | Fn1::Exp if c == 0 => Some(one()),
            Fn1::Log if c == 1 => Some(Rational::new()),
            _ => None,
        });
        let k = [Fn1::Sqrt, Fn1::Sin, Fn1::Cos, Fn1::Exp, Fn1::Log, Fn1::Atan, Fn1::Abs].iter().position(|g| *g == f);
        *self = match (a.0.is_some(), exact) {
            (false, _) => Sym(None),
            (_, Some(c)) => Sym::q(&c),
            _ => atom((k.unwrap_or(8) as u8, vec![a.clone()])),
        };
    }
    /// sinc⁽ⁿ⁾ u: an atom per n and argument without relations (kind 7 for sinc, 12 + n for
    /// its derivatives); exact at u = 0: (−1)^(n/2)/(n + 1) for even n, 0 for odd n.
    fn sinc_d(&mut self, a: &Sym, n: u32) {
        let exact = a.constant().filter(|c| *c == 0).map(|_| match n % 2 {
            1 => Rational::new(),
            _ => Rational::from((1 - 2 * ((n / 2) % 2) as i32, n + 1)),
        });
        *self = match (a.0.is_some(), exact, u8::try_from(n)) {
            (false, ..) | (_, None, Err(_)) => Sym(None),
            (_, Some(c), _) => Sym::q(&c),
            (_, None, Ok(m)) => atom((if m == 0 { 7 } else { m.saturating_add(12) }, vec![a.clone()])),
        };
    }
    fn meet(&mut self, a: &Sym, _: &Sym) {
        self.clone_from(a);
    }
    fn narrow(&mut self, x: &Sym, _: &Sym, _: bool) {
        self.clone_from(x);
    }
    fn le(&self, _: &Sym) -> bool {
        false
    }
    fn root(_: &Prog, _: usize, _: &mut [Sym]) -> Sym {
        Sym(None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::num::{fun, op};

    #[test]
    fn zero_over_a_polynomial_is_exactly_zero() {
        reset();
        let (x, zero, one) = (Sym::var(0), Sym::q(&Rational::new()), Sym::q(&Rational::from(1)));
        let t = op(BOp::Div, &zero, &x);
        let n = fun(Fn1::Sqrt, &op(BOp::Add, &one, &op(BOp::Mul, &t, &t)));
        assert_eq!(Sym::equal(&n, &one), Some(true));
    }

    #[test]
    fn atoms_and_relations() {
        reset();
        let (x, y) = (Sym::var(0), Sym::var(1));
        let one = Sym::q(&Rational::from(1));
        // √(x + 1)² = x + 1; cos² y + sin² y = 1; (x² − 1)/(x − 1) = x + 1.
        let r = fun(Fn1::Sqrt, &op(BOp::Add, &x, &one));
        assert_eq!(Sym::equal(&op(BOp::Mul, &r, &r), &op(BOp::Add, &x, &one)), Some(true));
        let (s, c) = (fun(Fn1::Sin, &y), fun(Fn1::Cos, &y));
        let sum = op(BOp::Add, &op(BOp::Mul, &s, &s), &op(BOp::Mul, &c, &c));
        assert_eq!(Sym::equal(&sum, &one), Some(true));
        let q = op(BOp::Div, &op(BOp::Sub, &op(BOp::Mul, &x, &x), &one), &op(BOp::Sub, &x, &one));
        assert_eq!(Sym::equal(&q, &op(BOp::Add, &x, &one)), Some(true));
        assert_eq!(Sym::equal(&q, &x), Some(false));
        assert_eq!(Sym::equal(&op(BOp::Div, &x, &op(BOp::Sub, &r, &r)), &x), None);
        let nine4 = fun(Fn1::Sqrt, &Sym::q(&Rational::from((9, 4))));
        assert_eq!(Sym::equal(&nine4, &Sym::q(&Rational::from((3, 2)))), Some(true));
        let zero = Sym::q(&Rational::new());
        assert_eq!(Sym::equal(&fun(Fn1::Sin, &op(BOp::Add, &x, &zero)), &fun(Fn1::Sin, &x)), Some(true));
        assert_eq!(Sym::equal(&Sym::bad(), &x), None);
        // x^(-2)·x² = 1; min(x, x) = x; cos³ y = cos y (1 − sin² y).
        let mut p = x.clone();
        p.powi(&x, -2);
        assert_eq!(Sym::equal(&op(BOp::Mul, &p, &op(BOp::Mul, &x, &x)), &one), Some(true));
        assert_eq!(Sym::equal(&op(BOp::Min, &x, &x), &x), Some(true));
        let mut c3 = c.clone();
        c3.powi(&c, 3);
        assert_eq!(Sym::equal(&c3, &op(BOp::Mul, &c, &op(BOp::Sub, &one, &op(BOp::Mul, &s, &s)))), Some(true));
    }
}
