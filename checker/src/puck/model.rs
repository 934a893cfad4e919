//! The puck juggler from first principles (`proofs/puck.md` §1, Bühler, Koditschek & Kindlmann
//! 1988, eqs. 1–4), in normalized units (g = 1), written once over a number type with √ so that
//! the same code runs on MPFR intervals, on dual numbers over them (Jacobians) and on dual
//! numbers over dual numbers (parameter derivatives of Jacobians).
//!
//! State w = (x, z, ẋ, ż) just before an impact at p = (x, z) on the bar, input u = (u₁ flight
//! time, u₂ bar velocity at p along its normal). The bar turns about the origin and passes
//! through p, so its direction is e∥ = p/|p| = (x, z)/√(x² + z²); for x > 0 these are the numbers
//! c = 1/√(1 + t²), s = t·c with t = z/x (since 1 + t² = |p|²/x²), which is how they are
//! evaluated (no dependency between numerator and denominator; the prover's shape, so that
//! enclosures nest). In the bar frame (e∥, e⊥ = (−s, c)) the impact keeps v∥ and reflects v⊥
//! about the bar velocity with restitution α; then the puck flies for u₁ under gravity −1 along
//! z (eq. 4).

use crate::interval::I;
use crate::num::{Dual, Num};

/// A number type with a square root and binary64 constants.
pub trait Real: Num {
    /// √x.
    fn sqrt(self) -> Self;
    /// The binary64 number x (exact).
    fn f(x: f64) -> Self;
}

impl Real for I {
    fn sqrt(self) -> I {
        I::sqrt(&self)
    }
    fn f(x: f64) -> I {
        I::new(x, x)
    }
}

impl<T: Real> Real for Dual<T> {
    fn f(x: f64) -> Self {
        Dual::cst(T::f(x))
    }
    /// (√u)' = u'/(√u + √u).
    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        Dual { d: self.d / (s.clone() + s.clone()), v: s }
    }
}

fn n<T: Num>(k: i64) -> T {
    T::int(k)
}

/// The bar direction (c, s) = p/|p| at p = (x, z), x > 0.
pub fn frame<T: Real>(x: T, z: T) -> (T, T) {
    let t = z / x;
    let c = n::<T>(1) / (n::<T>(1) + t.clone().sqr()).sqrt();
    (c.clone(), t * c)
}

/// The velocity just after the impact: v∥ = e∥·ṗ kept, v⊥' = −αv⊥ + (1 + α)u₂, ṗ' = v∥e∥ + v⊥'e⊥.
pub fn impact<T: Real>(w: &[T; 4], u2: T, a: T) -> [T; 2] {
    let (c, s) = frame(w[0].clone(), w[1].clone());
    let (xd, zd) = (w[2].clone(), w[3].clone());
    let v_par = c.clone() * xd.clone() + s.clone() * zd.clone();
    let v_perp = c.clone() * zd - s.clone() * xd;
    let after = -(a.clone() * v_perp) + (n::<T>(1) + a) * u2;
    [c.clone() * v_par.clone() - s.clone() * after.clone(), s * v_par + c * after]
}

/// v⊥ − u₂, the normal velocity relative to the bar (negative: the puck approaches it).
pub fn approach<T: Real>(w: &[T; 4], u2: T) -> T {
    let (c, s) = frame(w[0].clone(), w[1].clone());
    c * w[3].clone() - s * w[2].clone() - u2
}

/// The state before the next impact: impact, then flight for u₁ (eq. 4).
pub fn step<T: Real>(w: &[T; 4], u: &[T; 2], a: T) -> [T; 4] {
    let [xd, zd] = impact(w, u[1].clone(), a);
    let t = u[0].clone();
    let half = n::<T>(1) / n(2);
    [
        w[0].clone() + xd.clone() * t.clone(),
        w[1].clone() + zd.clone() * t.clone() - half * t.clone().sqr(),
        xd,
        zd - t,
    ]
}

/// ż* = −√(2h).
pub fn zdot_star<T: Real>(h: T) -> T {
    -(n::<T>(2) * h).sqrt()
}

/// u* = (−2ż*, −((1 − α)ż*)/(1 + α)), or the paper's (−2, same u₂).
pub fn u_star<T: Real>(a: T, zd: T, paper: bool) -> [T; 2] {
    let u2 = -((n::<T>(1) - a.clone()) * zd.clone()) / (n::<T>(1) + a);
    [if paper { n(-2) } else { -(n::<T>(2) * zd) }, u2]
}

/// A = D_w F and B = D_u F at (w, u): six passes of dual numbers, one per seeded direction.
pub fn jacobians<T: Real>(a: &T, w: &[T; 4], u: &[T; 2]) -> ([[T; 4]; 4], [[T; 2]; 4]) {
    let mut cols: Vec<[T; 4]> = Vec::with_capacity(6);
    for dir in 0..6 {
        let seed =
            |x: &T, i: usize| if i == dir { Dual::var(x.clone()) } else { Dual::cst(x.clone()) };
        let wd: [Dual<T>; 4] = std::array::from_fn(|i| seed(&w[i], i));
        let ud: [Dual<T>; 2] = std::array::from_fn(|m| seed(&u[m], 4 + m));
        cols.push(step(&wd, &ud, Dual::cst(a.clone())).map(|f| f.d));
    }
    let a = std::array::from_fn(|i| std::array::from_fn(|j| cols[j][i].clone()));
    let b = std::array::from_fn(|i| std::array::from_fn(|m| cols[4 + m][i].clone()));
    (a, b)
}

/// `x` as the variable of differentiation (`on`) or as a constant.
pub fn seed<T: Num>(x: &T, on: bool) -> Dual<T> {
    if on {
        Dual::var(x.clone())
    } else {
        Dual::cst(x.clone())
    }
}

/// The closed loop f_g(w) = F(w, u), u_m = u*_m + Σ_j K_mj·(w_j − w*_j), with its Jacobian,
/// over the box `v` of w (`offsets` false: the Krawczyk test) or of y = w − w* (`offsets`
/// true, w = w* + y: the containment leaves), four passes of dual numbers seeded on `v`.
/// Returns w, u, f_g and D f_g over the box.
pub fn closed_loop(
    a: &I,
    ws: &[I; 4],
    us: &[I; 2],
    k: &[[f64; 4]; 2],
    v: &[I; 4],
    offsets: bool,
) -> ([I; 4], [I; 2], [I; 4], [[I; 4]; 4]) {
    type Pass = ([Dual<I>; 4], [Dual<I>; 2], [Dual<I>; 4]);
    let passes: Vec<Pass> = (0..4)
        .map(|dir| {
            let vd: [Dual<I>; 4] = std::array::from_fn(|i| seed(&v[i], i == dir));
            let (wd, yd): ([Dual<I>; 4], [Dual<I>; 4]) = if offsets {
                (std::array::from_fn(|i| seed(&ws[i], false) + vd[i].clone()), vd)
            } else {
                (vd.clone(), std::array::from_fn(|i| vd[i].clone() - seed(&ws[i], false)))
            };
            let ud: [Dual<I>; 2] = std::array::from_fn(|m| {
                (0..4).fold(seed(&us[m], false), |acc, j| acc + Dual::f(k[m][j]) * yd[j].clone())
            });
            let f = step(&wd, &ud, seed(a, false));
            (wd, ud, f)
        })
        .collect();
    let (w, u, f) = passes[0].clone();
    let jac = std::array::from_fn(|i| std::array::from_fn(|j| passes[j].2[i].d.clone()));
    (w.map(|x| x.v), u.map(|x| x.v), f.map(|x| x.v), jac)
}

/// The matrix product, each entry a sum from 0 in the order of k.
pub fn mul<T: Num, const R: usize, const K: usize, const C: usize>(
    a: &[[T; K]; R],
    b: &[[T; C]; K],
) -> [[T; C]; R] {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            (0..K).fold(n(0), |acc: T, k| acc + a[i][k].clone() * b[k][j].clone())
        })
    })
}

/// The transpose.
pub fn transpose<T: Clone, const R: usize, const C: usize>(a: &[[T; C]; R]) -> [[T; R]; C] {
    std::array::from_fn(|j| std::array::from_fn(|i| a[i][j].clone()))
}

/// C = [B, AB, A²B, A³B] (4 × 8).
pub fn controllability<T: Num>(a: &[[T; 4]; 4], b: &[[T; 2]; 4]) -> [[T; 8]; 4] {
    let mut blocks = vec![b.clone()];
    for k in 1..4 {
        blocks.push(mul(a, &blocks[k - 1]));
    }
    std::array::from_fn(|i| std::array::from_fn(|j| blocks[j / 2][i][j % 2].clone()))
}

/// The determinant by cofactor expansion along the first row.
pub fn det<T: Num>(m: &[Vec<T>]) -> T {
    if m.len() == 1 {
        return m[0][0].clone();
    }
    let mut acc = n(0);
    for j in 0..m.len() {
        let minor: Vec<Vec<T>> = m[1..]
            .iter()
            .map(|r| {
                r.iter().enumerate().filter(|&(k, _)| k != j).map(|(_, e)| e.clone()).collect()
            })
            .collect();
        let term = m[0][j].clone() * det(&minor);
        acc = if j % 2 == 0 { acc + term } else { acc - term };
    }
    acc
}

/// The minor of the columns `cols` of C.
pub fn minor<T: Num>(c: &[[T; 8]; 4], cols: &[usize; 4]) -> T {
    let rows: Vec<Vec<T>> =
        c.iter().map(|r| cols.iter().map(|&j| r[j].clone()).collect()).collect();
    det(&rows)
}

/// The interval Cholesky test of the lower triangle of `m` (format page): Ok if every radicand
/// has a positive lower bound (then every symmetric matrix with entries in `m` is positive
/// definite), else the index of the first pivot that is not and its radicand.
pub fn cholesky(m: &[[I; 4]; 4]) -> Result<(), (usize, I)> {
    let mut l: [[I; 4]; 4] = std::array::from_fn(|_| std::array::from_fn(|_| I::int(0)));
    for j in 0..4 {
        let d = (0..j).fold(m[j][j].clone(), |acc, k| acc - l[j][k].clone().sqr());
        if !I::int(0).lt(&d) {
            return Err((j, d));
        }
        l[j][j] = d.sqrt();
        for i in j + 1..4 {
            let s = (0..j).fold(m[i][j].clone(), |acc, k| acc - l[i][k].clone() * l[j][k].clone());
            l[i][j] = s / l[j][j].clone();
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64) -> I {
        I::f(x)
    }

    /// x ∋ v (exactly representable v), or within 10⁻¹⁴ of it.
    fn contains(x: &I, v: f64) -> bool {
        (x.clone() - p(v)).abs().le_f(1e-14)
    }

    #[test]
    fn the_bar_frame_is_p_over_its_length() {
        let (c, s) = frame(p(3.0), p(4.0));
        assert!(contains(&c, 0.6) && contains(&s, 0.8));
        let (c, s) = frame(p(11.0), p(0.0));
        assert_eq!((c, s), (p(1.0), p(0.0)), "exact on the impact line");
    }

    #[test]
    fn restitution_acts_on_the_normal_component_only() {
        // Bar along (0.6, 0.8): normal (−0.8, 0.6). ṗ = (1, 0): v∥ = 0.6, v⊥ = −0.8.
        let w = [p(3.0), p(4.0), p(1.0), p(0.0)];
        let v = impact(&w, p(0.0), p(0.5));
        // v⊥' = 0.4: ṗ' = 0.6 (0.6, 0.8) + 0.4 (−0.8, 0.6) = (0.04, 0.72).
        assert!(contains(&v[0], 0.04) && contains(&v[1], 0.72));
        assert!(contains(&approach(&w, p(0.25)), -1.05));
    }

    #[test]
    fn jacobians_at_the_task_point_are_the_closed_forms() {
        // proofs/puck.md §4 with α = 1/2, x* = 2, ż* = −2 (h = 2), T = 4.
        let (a, zd) = (p(0.5), zdot_star(p(2.0)));
        let ws = [p(2.0), p(0.0), p(0.0), zd.clone()];
        let us = u_star(a.clone(), zd, false);
        let f = step(&ws, &us, a.clone());
        for (fi, wi) in f.iter().zip(&ws) {
            assert!((fi.clone() - wi.clone()).abs().le_f(1e-30), "w* is fixed");
        }
        let (am, bm) = jacobians(&a, &ws, &us);
        let want_a = [
            [1.0, -8.0, 4.0, 0.0],
            [0.0, 1.0, 0.0, -2.0],
            [0.0, -2.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, -0.5],
        ];
        let want_b = [[0.0, 0.0], [-2.0, 6.0], [0.0, 0.0], [-1.0, 1.5]];
        for i in 0..4 {
            for j in 0..4 {
                assert!(
                    contains(&am[i][j], want_a[i][j]),
                    "A{i}{j}: {}",
                    crate::interval::show(&am[i][j])
                );
            }
            for j in 0..2 {
                assert!(contains(&bm[i][j], want_b[i][j]), "B{i}{j}");
            }
        }
        // det(B, A²B) = 16 ż*⁶ α (1 + α)²/x*² = 16·64·0.5·2.25/4 = 288.
        let m = minor(&controllability(&am, &bm), &[0, 1, 4, 5]);
        assert!(contains(&m, 288.0), "{}", crate::interval::show(&m));
    }

    #[test]
    fn cholesky_proves_and_refuses() {
        let m = |d: f64, o: f64| -> [[I; 4]; 4] {
            std::array::from_fn(|i| std::array::from_fn(|j| p(if i == j { d } else { o })))
        };
        assert!(cholesky(&m(1.0, 0.3)).is_ok());
        assert_eq!(cholesky(&m(1.0, 0.5 + 1e-9)).map_err(|e| e.0), Ok(()));
        assert_eq!(
            cholesky(&m(1.0, -0.34)).map_err(|e| e.0),
            Err(3),
            "indefinite (eigenvalue 1 − 3·0.34)"
        );
        assert!(cholesky(&m(0.0, 0.0)).is_err(), "semidefinite is not definite");
    }
}
