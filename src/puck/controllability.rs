//! Proposition 3.2: the pair (A, B) is controllable, rank [B, AB, A²B, A³B] = 4, proved by the
//! 4 × 4 minor of the columns (B, A²B) whose interval enclosure excludes 0 — at a point and for
//! every parameter of a box (α, x*, h), by subdivision of the box — and the certified
//! enclosure of the 2-norm condition number κ(C) = σ_max/σ_min of C = [B, AB, A²B, A³B].
//!
//! Derived (`proofs/puck.md` §5): det(B, A²B) = 16 ż*⁶ α (1 + α)² / (g² x*²), which is the
//! paper's closed form with its z* read as ż*, although five entries of the paper's printed
//! (B, A²B) are wrong. It vanishes only for α = 0 or ż* = 0, so "w* ∈ 𝒯 − 0" is not enough: the
//! puck at rest (ż* = 0, x* ≠ 0) is not controllable.
//!
//! κ(C): σᵢ² are the eigenvalues of M = C Cᵀ. For a unit-free test vector v, the Rayleigh
//! quotient gives λ_max(M) ≥ vᵀMv/vᵀv and λ_min(M) ≤ vᵀMv/vᵀv; an interval Cholesky
//! factorization of t I − M (of M − t I) proves λ_max ≤ t (λ_min ≥ t).

use super::dual::Dual;
use super::imatrix::{self, cholesky_pd, IMat};
use super::jacobian::{scaled_abscissa, scaled_jacobians};
use super::task::{zdot_star, ParamBox};
use crate::boxes::BoxN;
use crate::interval::{pt, I, ZERO};
use crate::real::Real;
use crate::subdivision::Violation;
use crate::subdivision::{self, BoxTest, Budget, Decision, Tree};

/// The controllability matrix C = [B, AB, A²B, A³B] (4 × 8), over any scalar.
pub fn controllability_matrix<T: Real>(a: &[[T; 4]; 4], b: &[[T; 2]; 4]) -> [[T; 8]; 4] {
    let mut c = [[T::cst(0.0); 8]; 4];
    let mut blk: [[T; 2]; 4] = *b;
    for k in 0..4 {
        for i in 0..4 {
            c[i][2 * k] = blk[i][0];
            c[i][2 * k + 1] = blk[i][1];
        }
        blk = imatrix::mul(a, &blk);
    }
    c
}

/// The columns of the minor: B (1, 2) and A²B (5, 6), counted from 0.
pub const MINOR_COLUMNS: [usize; 4] = [0, 1, 4, 5];

/// det of the columns `MINOR_COLUMNS` of C.
pub fn minor<T: Real>(c: &[[T; 8]; 4]) -> T {
    let rows: Vec<Vec<T>> = c
        .iter()
        .map(|r| MINOR_COLUMNS.iter().map(|&j| r[j]).collect())
        .collect();
    imatrix::det(&rows)
}

/// The paper's closed form 16 ż*⁶ α (1 + α)² / (g² x*²) (g = 1).
pub fn paper_determinant(alpha: I, x: I, h: I) -> I {
    let zd = zdot_star(h);
    let z6 = zd.sqr() * zd.sqr() * zd.sqr();
    pt(16.0) * z6 * alpha * (pt(1.0) + alpha).sqr() / x.sqr()
}

/// The paper's printed (B, A²B) (§3.2), its z* read as ż* (g = 1).
pub fn paper_b_a2b(alpha: I, x: I, h: I) -> IMat<4, 4> {
    let z = zdot_star(h);
    let one = pt(1.0);
    let (two, three, four, eight) = (pt(2.0), pt(3.0), pt(4.0), pt(8.0));
    let zero = ZERO;
    [
        [
            zero,
            zero,
            four * z / x * (two * alpha - three),
            eight * z / x * (one + alpha) * (three - alpha),
        ],
        [
            z,
            -(two * z * (one + alpha)),
            z * (two * alpha.sqr() - two * alpha + one),
            -(two * z * (one - alpha + alpha.sqr())),
        ],
        [
            zero,
            zero,
            four * z * (one - alpha),
            -(four * z * (one + alpha) * (two - alpha)),
        ],
        [-one, one + alpha, -alpha.sqr(), alpha.sqr() * (one + alpha)],
    ]
}

/// Leaf letter: the minor's enclosure excludes 0 on the parameter box.
pub const LEAF_NONZERO: u8 = b'n';

/// The per-box test of the controllability claim over a parameter box.
pub struct MinorTest {
    /// Splits allowed below the root.
    pub max_depth: u32,
}

impl BoxTest<2> for MinorTest {
    fn decide(&self, b: &BoxN<2>, depth: u32) -> Decision {
        let m = scaled_minor_enclosure(b);
        if !m.is_empty() && !m.contains(0.0) {
            return Decision::Leaf(LEAF_NONZERO);
        }
        if depth >= self.max_depth {
            return Decision::Fail {
                violation: Violation {
                    inequality: "det(B, A²B) ≠ 0".into(),
                    lhs: [m.inf(), m.sup()],
                    rhs: [0.0, 0.0],
                },
                witness: None,
            };
        }
        // Split the side that is widest relative to its own magnitude (α and x̃ are positive
        // in a valid box), so the split is scale-free.
        let rel = |d: usize| (b.hi[d] - b.lo[d]) / b.hi[d].abs().max(f64::MIN_POSITIVE);
        let d = usize::from(rel(1) > rel(0));
        if b.hi[d] > b.lo[d] {
            Decision::Split(d)
        } else {
            Decision::Fail {
                violation: Violation {
                    inequality: "det(B, A²B) ≠ 0".into(),
                    lhs: [m.inf(), m.sup()],
                    rhs: [0.0, 0.0],
                },
                witness: None,
            }
        }
    }
}

/// The mean-value enclosure of the scaled minor det(B̃, Ã²B̃) over a box [α] × [x̃]:
/// M(c) + ∂_α M(Q)(α − c_α) + ∂_x̃ M(Q)(x̃ − c_x̃), intersected with the plain enclosure M(Q);
/// the derivatives come from a second level of dual numbers over the parameters.
pub fn scaled_minor_enclosure(q: &BoxN<2>) -> I {
    let c = q.centre();
    let (ac, bc) = scaled_jacobians(pt(c[0]), pt(c[1]));
    let at_centre = minor(&controllability_matrix(&ac, &bc));
    let [alpha, xs] = q.sides();
    let (ad, bd) = scaled_jacobians::<Dual<I, 2>>(Dual::variable(alpha, 0), Dual::variable(xs, 1));
    let m = minor(&controllability_matrix(&ad, &bd));
    let mv = at_centre + m.d[0] * (alpha - pt(c[0])) + m.d[1] * (xs - pt(c[1]));
    mv.intersection(m.v)
}

/// The root box [α] × [x̃] of the controllability cover of a parameter box, x̃ = x*/(2h)
/// enclosed outward.
pub fn scaled_root(p: &ParamBox) -> BoxN<2> {
    let xs = scaled_abscissa(p);
    BoxN {
        lo: [p.lo[0], xs.inf()],
        hi: [p.hi[0], xs.sup()],
    }
}

/// Proves det(B, A²B) ≠ 0 for every parameter of `p`, on the scaled box (α, x̃).
pub fn prove_over_box(p: &ParamBox, max_depth: u32, max_leaves: u64) -> Tree<2> {
    let budget = Budget {
        max_depth,
        max_leaves,
        stop_at_first_failure: false,
    };
    subdivision::build(&MinorTest { max_depth }, scaled_root(p), budget)
}

/// A certified enclosure of κ(C) and of σ_max, σ_min.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conditioning {
    /// σ_max(C) ∈ [lo, hi].
    pub sigma_max: [f64; 2],
    /// σ_min(C) ∈ [lo, hi].
    pub sigma_min: [f64; 2],
    /// κ(C) = σ_max/σ_min ∈ [lo, hi].
    pub kappa: [f64; 2],
    /// The upper bound t_max of λ_max(CCᵀ) proved by Cholesky of t_max I − CCᵀ.
    pub t_max: f64,
    /// The lower bound t_min of λ_min(CCᵀ) proved by Cholesky of CCᵀ − t_min I.
    pub t_min: f64,
    /// The Rayleigh test vectors (binary64) for λ_max and λ_min.
    pub v_max: [f64; 4],
    /// See `v_max`.
    pub v_min: [f64; 4],
}

fn rayleigh(m: &IMat<4, 4>, v: &[f64; 4]) -> I {
    let vi = v.map(pt);
    let mut num = ZERO;
    for i in 0..4 {
        for j in 0..4 {
            num += vi[i] * m[i][j] * vi[j];
        }
    }
    let den = vi.iter().fold(ZERO, |acc, &x| acc + x.sqr());
    num / den
}

fn shifted(m: &IMat<4, 4>, t: f64, sign: f64) -> IMat<4, 4> {
    let mut out = *m;
    for (i, row) in out.iter_mut().enumerate() {
        for (j, e) in row.iter_mut().enumerate() {
            let s = if i == j { pt(t) } else { ZERO };
            *e = if sign > 0.0 { *e - s } else { s - *e };
        }
    }
    out
}

/// Encloses κ(C) for an interval controllability matrix; `None` if no bound could be proved
/// (e.g. C not of full rank).
pub fn conditioning(c: &IMat<4, 8>) -> Option<Conditioning> {
    let m = imatrix::mul(c, &imatrix::transpose(c));
    let mid = nalgebra::Matrix4::from_fn(|i, j| 0.5 * (m[i][j].mid() + m[j][i].mid()));
    let eig = nalgebra::SymmetricEigen::new(mid);
    let (imax, imin) = {
        let v = eig.eigenvalues;
        let mut imax = 0;
        let mut imin = 0;
        for i in 1..4 {
            if v[i] > v[imax] {
                imax = i;
            }
            if v[i] < v[imin] {
                imin = i;
            }
        }
        (imax, imin)
    };
    let col = |k: usize| -> [f64; 4] { std::array::from_fn(|i| eig.eigenvectors[(i, k)]) };
    let (v_max, v_min) = (col(imax), col(imin));
    let (rmax, rmin) = (rayleigh(&m, &v_max), rayleigh(&m, &v_min));
    // An empty enclosure has inf = +∞ and sup = −∞ in inari: it proves nothing.
    if rmax.is_empty() || rmin.is_empty() {
        return None;
    }
    let lmax_lo = rmax.inf();
    let lmin_hi = rmin.sup();
    let (emax, emin) = (eig.eigenvalues[imax], eig.eigenvalues[imin]);
    if !(emin > 0.0 && lmax_lo > 0.0) {
        return None;
    }
    // Try bounds ever farther from the floating-point eigenvalues until Cholesky proves them.
    let mut t_max = None;
    let mut t_min = None;
    for k in 0..40 {
        let eps = 1e-14 * 4f64.powi(k);
        if t_max.is_none() {
            let t = emax * (1.0 + eps) + eps * emax;
            if cholesky_pd(&shifted(&m, t, -1.0)).is_ok() {
                t_max = Some(t);
            }
        }
        if t_min.is_none() {
            let t = emin * (1.0 - eps).max(0.0) - eps * emax;
            if t > 0.0 && cholesky_pd(&shifted(&m, t, 1.0)).is_ok() {
                t_min = Some(t);
            }
        }
        if t_max.is_some() && t_min.is_some() {
            break;
        }
    }
    let (t_max, t_min) = (t_max?, t_min?);
    let smax = [pt(lmax_lo).sqrt().inf(), pt(t_max).sqrt().sup()];
    let smin = [pt(t_min).sqrt().inf(), pt(lmin_hi).sqrt().sup()];
    let kappa = [
        (pt(lmax_lo) / pt(lmin_hi)).sqrt().inf(),
        (pt(t_max) / pt(t_min)).sqrt().sup(),
    ];
    Some(Conditioning {
        sigma_max: smax,
        sigma_min: smin,
        kappa,
        t_max,
        t_min,
        v_max,
        v_min,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::puck::jacobian::linearize;
    use crate::puck::task::{Task, UStar};

    fn point() -> ParamBox {
        ParamBox::point(Task {
            alpha: 0.7,
            x: 11.0,
            h: 31.0,
        })
    }

    #[test]
    fn the_minor_matches_the_closed_form_at_a_point() {
        let p = point();
        let lin = linearize(&p, UStar::Derived);
        let m = minor(&controllability_matrix(&lin.a, &lin.b));
        let [a, x, h] = p.sides();
        let closed = paper_determinant(a, x, h);
        assert!(!m.disjoint(closed));
        assert!(m.inf() > 0.0);
        assert!(m.wid() < 1e-6 * m.mag());
    }

    #[test]
    fn the_papers_printed_matrix_has_wrong_entries() {
        let p = point();
        let lin = linearize(&p, UStar::Derived);
        let c = controllability_matrix(&lin.a, &lin.b);
        let [a, x, h] = p.sides();
        let paper = paper_b_a2b(a, x, h);
        let wrong: Vec<(usize, usize)> = (0..4)
            .flat_map(|i| (0..4).map(move |j| (i, j)))
            .filter(|&(i, j)| {
                crate::puck::jacobian::proved_apart(c[i][MINOR_COLUMNS[j]], paper[i][j])
            })
            .collect();
        assert_eq!(wrong, vec![(0, 2), (0, 3), (1, 3), (2, 2), (2, 3)]);
    }

    #[test]
    fn a_parameter_box_is_certified_and_alpha_zero_is_not() {
        let good = ParamBox {
            lo: [0.05, 5.0, 10.0],
            hi: [0.95, 20.0, 40.0],
        };
        assert!(prove_over_box(&good, 30, 1 << 14).certified());
        let bad = ParamBox {
            lo: [0.0, 5.0, 10.0],
            hi: [0.5, 20.0, 40.0],
        };
        assert!(!prove_over_box(&bad, 12, 1 << 12).certified());
    }

    #[test]
    fn condition_number_is_enclosed() {
        let lin = linearize(&point(), UStar::Derived);
        let c = controllability_matrix(&lin.a, &lin.b);
        let k = conditioning(&c).unwrap();
        assert!(k.kappa[0] <= k.kappa[1] && k.kappa[0] > 1.0);
        let mm = nalgebra::SMatrix::<f64, 4, 8>::from_fn(|i, j| c[i][j].mid());
        let sv = mm.singular_values();
        let kf = sv.max() / sv.min();
        assert!(k.kappa[0] <= kf * (1.0 + 1e-9) && kf <= k.kappa[1] * (1.0 + 1e-9));
    }
}
