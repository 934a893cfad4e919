//! The Jacobians A = D_w f and B = D_u f of the system (4) at (w*, u*) (Proposition 3.2),
//! computed by forward-mode AD over intervals from `model::step` itself, and the paper's printed
//! matrices for comparison.
//!
//! Derived (`proofs/puck.md` §4), with T = u₁* = −2ż*/g:
//!
//!   A = [1, 2Tż*/x*, T, 0; 0, 1, 0, −αT; 0, 2ż*/x*, 1, 0; 0, 0, 0, −α],
//!   B = [0, 0; ż*, (1 + α)T; 0, 0; −g, 1 + α].
//!
//! The paper prints A₁₂ = 2vż*/x* with v = −2/g (its u₁* without the factor ż*), i.e. A₁₂ is
//! off by the factor ż*; reading its "z*" as ż* everything else agrees.

use super::dual::Dual;
use super::model;
use super::task::{u_star, w_star, ParamBox, UStar};
use crate::interval::{pt, I};
use crate::real::Real;

/// A 4 × 4 interval matrix.
pub type M4 = [[I; 4]; 4];
/// A 4 × 2 interval matrix.
pub type M42 = [[I; 2]; 4];

/// Enclosures of A = D_w f(w*, u*) and B = D_u f(w*, u*) for every parameter of the box, and of
/// f(w*, u*) − w* (the fixed-point residual).
#[derive(Clone, Copy, Debug)]
pub struct Linearization {
    /// D_w f.
    pub a: M4,
    /// D_u f.
    pub b: M42,
    /// f(w*, u*) − w*.
    pub residual: [I; 4],
}

/// Evaluates f on dual numbers seeded in the six directions (w, u) at (w*(p), u*(p)).
pub fn linearize(p: &ParamBox, which: UStar) -> Linearization {
    let [alpha, x, h] = p.sides();
    linearize_at(alpha, w_star(x, h), u_star(alpha, h, which))
}

/// The Jacobians (A, B) at (w, u) over any scalar: forward-mode AD of `model::step` with the six
/// directions (w, u) seeded (g = 1).
pub fn jacobians<T: Real>(alpha: T, ws: [T; 4], us: [T; 2]) -> ([[T; 4]; 4], [[T; 2]; 4], [T; 4]) {
    let w: [Dual<T, 6>; 4] = [0, 1, 2, 3].map(|i| Dual::variable(ws[i], i));
    let u: [Dual<T, 6>; 2] = [0, 1].map(|i| Dual::variable(us[i], 4 + i));
    let f = model::step(&w, &u, Dual::constant(alpha), Dual::cst(1.0));
    let a = std::array::from_fn(|i| std::array::from_fn(|j| f[i].d[j]));
    let b = std::array::from_fn(|i| std::array::from_fn(|j| f[i].d[4 + j]));
    (a, b, [0, 1, 2, 3].map(|i| f[i].v))
}

/// The scaled linearization (Ã, B̃) of `linearize_scaled`, over any scalar (so that it can be
/// differentiated once more with respect to the parameters (α, x̃)).
pub fn scaled_jacobians<T: Real>(alpha: T, xs: T) -> ([[T; 4]; 4], [[T; 2]; 4]) {
    let one = T::cst(1.0);
    let ws = [xs, T::cst(0.0), T::cst(0.0), T::cst(-1.0)];
    let us = [T::cst(2.0), (one - alpha) / (one + alpha)];
    let (a, b, _) = jacobians(alpha, ws, us);
    (a, b)
}

/// The scaled parameter x̃ = x*/(2h) of a box, enclosed.
pub fn scaled_abscissa(p: &ParamBox) -> I {
    let [_, x, h] = p.sides();
    x / (pt(2.0) * h)
}

/// D f at (w, u) enclosures, by AD.
pub fn linearize_at(alpha: I, ws: [I; 4], us: [I; 2]) -> Linearization {
    let (a, b, f) = jacobians(alpha, ws, us);
    let residual = [0, 1, 2, 3].map(|i| f[i] - ws[i]);
    Linearization { a, b, residual }
}

/// The paper's printed A and B (§3.2), with its z* read as ż* and v = −2/g (g = 1).
pub fn paper_matrices(p: &ParamBox) -> (M4, M42) {
    let [alpha, x, h] = p.sides();
    let zd = super::task::zdot_star(h);
    let v = pt(-2.0);
    let one = pt(1.0);
    let zero = pt(0.0);
    let two = pt(2.0);
    let a = [
        [one, two * v * zd / x, v * zd, zero],
        [zero, one, zero, -(alpha * v * zd)],
        [zero, two * zd / x, one, zero],
        [zero, zero, zero, -alpha],
    ];
    let b = [
        [zero, zero],
        [zd, (one + alpha) * v * zd],
        [zero, zero],
        [-one, one + alpha],
    ];
    (a, b)
}

/// The derived closed forms of A and B (module doc), for the unit tests and the proofs page.
pub fn derived_matrices<T: Real>(alpha: T, x: T, h: T) -> ([[T; 4]; 4], [[T; 2]; 4]) {
    let zd = super::task::zdot_star(h);
    let t = -(T::cst(2.0) * zd);
    let (one, zero, two) = (T::cst(1.0), T::cst(0.0), T::cst(2.0));
    (
        [
            [one, two * t * zd / x, t, zero],
            [zero, one, zero, -(alpha * t)],
            [zero, two * zd / x, one, zero],
            [zero, zero, zero, -alpha],
        ],
        [
            [zero, zero],
            [zd, (one + alpha) * t],
            [zero, zero],
            [-one, one + alpha],
        ],
    )
}

/// One entry where the paper's matrix provably differs from the AD enclosure (disjoint
/// intervals), or agrees with it (overlapping intervals).
#[derive(Clone, Debug, PartialEq)]
pub struct EntryComparison {
    /// "A" or "B".
    pub matrix: &'static str,
    /// Row and column, from 1.
    pub row: usize,
    /// Column, from 1.
    pub col: usize,
    /// AD enclosure.
    pub ad: I,
    /// The paper's value, enclosed.
    pub paper: I,
}

/// Two non-empty enclosures that share no point: the enclosed values provably differ (an empty
/// enclosure proves nothing, although inari calls it disjoint from everything).
pub fn proved_apart(a: I, b: I) -> bool {
    !a.is_empty() && !b.is_empty() && a.disjoint(b)
}

/// Entry-by-entry comparison: the entries where the enclosures are disjoint (a proved
/// discrepancy at these parameters).
pub fn discrepancies(lin: &Linearization, paper: &(M4, M42)) -> Vec<EntryComparison> {
    let mut out = Vec::new();
    for i in 0..4 {
        for j in 0..4 {
            if proved_apart(lin.a[i][j], paper.0[i][j]) {
                out.push(EntryComparison {
                    matrix: "A",
                    row: i + 1,
                    col: j + 1,
                    ad: lin.a[i][j],
                    paper: paper.0[i][j],
                });
            }
        }
        for j in 0..2 {
            if proved_apart(lin.b[i][j], paper.1[i][j]) {
                out.push(EntryComparison {
                    matrix: "B",
                    row: i + 1,
                    col: j + 1,
                    ad: lin.b[i][j],
                    paper: paper.1[i][j],
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::puck::task::Task;

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn ad_matches_the_derived_closed_form() {
        let t = Task {
            alpha: 0.7,
            x: 11.0,
            h: 31.0,
        };
        let lin = linearize(&ParamBox::point(t), UStar::Derived);
        let (a, b) = derived_matrices(pt(0.7), pt(11.0), pt(31.0));
        for i in 0..4 {
            for j in 0..4 {
                assert!(!lin.a[i][j].disjoint(a[i][j]), "A{}{}", i + 1, j + 1);
                assert!(lin.a[i][j].wid() < 1e-9);
            }
            for j in 0..2 {
                assert!(!lin.b[i][j].disjoint(b[i][j]), "B{}{}", i + 1, j + 1);
            }
        }
        for r in lin.residual {
            assert!(r.contains(0.0) && r.wid() < 1e-12);
        }
    }

    #[test]
    fn an_empty_enclosure_proves_no_discrepancy() {
        assert!(!proved_apart(I::EMPTY, pt(1.0)));
        assert!(!proved_apart(pt(1.0), I::EMPTY));
        assert!(proved_apart(pt(1.0), pt(2.0)));
        assert!(!proved_apart(crate::interval::iv(0.0, 1.0), pt(1.0)));
    }

    #[test]
    fn the_paper_differs_exactly_in_a12() {
        let p = ParamBox::point(Task {
            alpha: 0.7,
            x: 11.0,
            h: 31.0,
        });
        let d = discrepancies(&linearize(&p, UStar::Derived), &paper_matrices(&p));
        assert_eq!(d.len(), 1);
        assert_eq!((d[0].matrix, d[0].row, d[0].col), ("A", 1, 2));
    }

    #[test]
    fn the_papers_u_star_is_not_a_fixed_point() {
        let p = ParamBox::point(Task {
            alpha: 0.7,
            x: 11.0,
            h: 31.0,
        });
        let lin = linearize(&p, UStar::Paper);
        assert!(lin.residual.iter().any(|r| !r.contains(0.0)));
    }

    use crate::puck::model;
    use proptest::prelude::*;

    proptest! {
        /// AD Jacobians over f64 agree with central finite differences of the model, and the
        /// interval AD encloses the f64 AD at the same point.
        #[test]
        fn ad_matches_finite_differences(
            x in 0.5f64..20.0, z in -3.0f64..3.0, xd in -3.0f64..3.0, zd in -10.0f64..-0.5,
            u1 in 0.1f64..10.0, u2 in -3.0f64..3.0, alpha in 0.01f64..0.99,
        ) {
            let v = [x, z, xd, zd, u1, u2];
            let (a, b, _) = jacobians(alpha, [x, z, xd, zd], [u1, u2]);
            let (ai, bi, _) = jacobians(pt(alpha), v[..4].iter().map(|&q| pt(q)).collect::<Vec<_>>().try_into().unwrap(), [pt(u1), pt(u2)]);
            for j in 0..6 {
                let h = 1e-6 * (1.0 + v[j].abs());
                let mut p = v;
                let mut m = v;
                p[j] += h;
                m[j] -= h;
                let fp = model::step(&[p[0], p[1], p[2], p[3]], &[p[4], p[5]], alpha, 1.0);
                let fm = model::step(&[m[0], m[1], m[2], m[3]], &[m[4], m[5]], alpha, 1.0);
                for i in 0..4 {
                    let fd = (fp[i] - fm[i]) / (2.0 * h);
                    let ad = if j < 4 { a[i][j] } else { b[i][j - 4] };
                    let adi = if j < 4 { ai[i][j] } else { bi[i][j - 4] };
                    prop_assert!((fd - ad).abs() <= 1e-5 * (1.0 + ad.abs()), "d f{i}/d v{j}: fd {fd} ad {ad}");
                    prop_assert!(adi.contains(ad));
                }
            }
        }
    }
}
