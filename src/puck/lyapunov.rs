//! The discrete Lyapunov (Stein) equation and the certified spectral radius of the closed loop
//! A + B K_Λ (§3.2: spectrum in the open unit disk 𝒟¹).
//!
//! Claim `spectrum`: ρ(A_cl) ≤ ρ̄ < 1 for every A_cl in the interval enclosure of A + B K over the
//! parameters. Proof: a binary64 symmetric P with P ≻ 0 and ρ̄² P − A_clᵀ P A_cl ≻ 0, both shown
//! by interval Cholesky (`imatrix::cholesky_pd`). Then for an eigenpair A_cl v = λ v,
//! |λ|² v*Pv = v* A_clᵀ P A_cl v < ρ̄² v*Pv, so |λ| < ρ̄. P is found in floating point from
//! the Stein equation (A/ρ̄)ᵀ P (A/ρ̄) − P = −Q, solved through its Kronecker form.
//!
//! Refutation: when det(1·I − A_cl) < 0 (or det(−1·I − A_cl) < 0) is certain, the monic quartic
//! characteristic polynomial has a real root > 1 (< −1): an eigenvalue outside the disk.

use super::imatrix::{self, char_poly, cholesky_pd, poly_eval, IMat};
use crate::interval::{pt, I};
use nalgebra::{Matrix4, SMatrix};

/// Solves Aᵀ P A − P = −Q for P (floating point, symmetrized), or `None` if singular.
pub fn solve_stein(a: &Matrix4<f64>, q: &Matrix4<f64>) -> Option<Matrix4<f64>> {
    let at = a.transpose();
    let kron: SMatrix<f64, 16, 16> = at.kronecker(&at);
    let lhs = kron - SMatrix::<f64, 16, 16>::identity();
    // vec(Aᵀ P A) = (Aᵀ ⊗ Aᵀ) vec(P) for column-major vec.
    let rhs = SMatrix::<f64, 16, 1>::from_column_slice(q.as_slice()) * -1.0;
    let sol = lhs.lu().solve(&rhs)?;
    let p = Matrix4::from_column_slice(sol.as_slice());
    Some((p + p.transpose()) * 0.5)
}

/// ρ̄² P − Aᵀ P A over an interval matrix A.
pub fn stein_residual(a: &IMat<4, 4>, p: &[[f64; 4]; 4], rho: f64) -> IMat<4, 4> {
    let pi = imatrix::from_f64(p);
    let apa = imatrix::mul(&imatrix::mul(&imatrix::transpose(a), &pi), a);
    let r2 = pt(rho).sqr();
    let mut out = apa;
    for i in 0..4 {
        for j in 0..4 {
            out[i][j] = r2 * pi[i][j] - apa[i][j];
        }
    }
    out
}

/// A certified bound of the spectral radius.
#[derive(Clone, Debug, PartialEq)]
pub struct SpectralBound {
    /// ρ̄ with ρ(A_cl) < ρ̄.
    pub rho: f64,
    /// The P of the proof.
    pub p: [[f64; 4]; 4],
}

fn to_array(m: &Matrix4<f64>) -> [[f64; 4]; 4] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

/// Whether (P, ρ̄) proves ρ(A) < ρ̄ for every A of the interval matrix.
pub fn check_bound(a: &IMat<4, 4>, p: &[[f64; 4]; 4], rho: f64) -> bool {
    cholesky_pd(&imatrix::from_f64(p)).is_ok() && cholesky_pd(&stein_residual(a, p, rho)).is_ok()
}

/// The smallest ρ̄ of a geometric ladder above the floating-point spectral radius that can be
/// certified, with its P.
pub fn certify_radius(a: &IMat<4, 4>) -> Option<SpectralBound> {
    let mid = Matrix4::from_fn(|i, j| a[i][j].mid());
    let est = super::poles::spectrum(&mid)
        .last()
        .map(|&(re, im)| re.hypot(im))
        .unwrap_or(0.0);
    for k in 0..24 {
        let rho = (est * (1.0 + 1e-6 * 2f64.powi(k))).max(1e-3);
        let Some(p) = solve_stein(&(mid / rho), &Matrix4::identity()) else {
            continue;
        };
        let p = to_array(&p);
        if check_bound(a, &p, rho) {
            return Some(SpectralBound { rho, p });
        }
    }
    None
}

/// A certified eigenvalue outside the closed unit disk, if the characteristic polynomial shows
/// one: `Some((t, p(t)))` with p(t) < 0 for t = 1 or t = −1.
pub fn refute(a: &IMat<4, 4>) -> Option<(f64, I)> {
    let c = char_poly(a);
    [1.0, -1.0].into_iter().find_map(|t| {
        let v = poly_eval(&c, pt(t));
        (!v.is_empty() && v.sup() < 0.0).then_some((t, v))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stein_solution_and_bound() {
        let a = Matrix4::new(
            0.5, 1.0, 0.0, 0.0, 0.0, 0.4, 2.0, 0.0, 0.0, 0.0, -0.3, 5.0, 0.0, 0.0, 0.0, 0.1,
        );
        let p = solve_stein(&a, &Matrix4::identity()).unwrap();
        let r = a.transpose() * p * a - p + Matrix4::identity();
        assert!(r.norm() < 1e-9);
        let ai = imatrix::from_f64(&to_array(&a));
        let b = certify_radius(&ai).unwrap();
        assert!(b.rho >= 0.5 && b.rho < 0.5001);
        assert!(refute(&ai).is_none());
    }

    #[test]
    fn an_eigenvalue_outside_is_refuted_and_not_certified_inside() {
        let a = Matrix4::from_diagonal(&nalgebra::Vector4::new(0.2, 0.3, 0.4, 1.2));
        let ai = imatrix::from_f64(&to_array(&a));
        let b = certify_radius(&ai).unwrap();
        assert!(b.rho > 1.2);
        assert_eq!(refute(&ai).map(|r| r.0), Some(1.0));
    }
}
