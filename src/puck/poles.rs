//! Pole placement for the affine law (5), g(w) = u* + K_Λ (w − w*): a gain K with
//! spectrum(A + B K) = Λ, computed in floating point (nalgebra). The spectrum of the resulting
//! closed loop is then *certified* separately (`lyapunov`), so this module carries no proof.
//!
//! Multi-input placement is not unique. The method is Kautsky, Nichols & Van Dooren (1985),
//! "method 0": with B = U₀ Z (U₀ᵀU₀ = I, Z upper triangular) and U₁ an orthonormal basis of the
//! complement of range B, the admissible closed-loop eigenvectors for λⱼ form
//! Sⱼ = null(U₁ᵀ(A − λⱼ I)); choose xⱼ ∈ Sⱼ, one at a time, as the projection onto Sⱼ of a unit
//! vector orthogonal to the other eigenvectors, sweeping until X = [x₁ … x₄] is well conditioned;
//! then A + B K = X Λ X⁻¹ gives K = Z⁻¹ U₀ᵀ (X Λ X⁻¹ − A). A well-conditioned X makes the
//! spectrum insensitive to perturbations of K and keeps K small (Kautsky et al., Thm. 3). Poles
//! must be real, each of multiplicity at most rank B = 2.

use nalgebra::{Matrix2x4, Matrix4, Matrix4x2, SymmetricEigen, Vector4};

/// Why a spectrum could not be placed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlaceError {
    /// B does not have rank 2.
    #[error("B is rank deficient")]
    RankDeficientB,
    /// A pole is repeated more than twice.
    #[error("pole {0} is repeated more than rank B = 2 times")]
    Multiplicity(f64),
    /// The eigenvector matrix is singular (the pair is not controllable enough).
    #[error("the closed-loop eigenvector matrix is singular")]
    Singular,
}

/// A placed gain and its diagnostics.
#[derive(Clone, Debug)]
pub struct Placement {
    /// K (2 × 4).
    pub k: Matrix2x4<f64>,
    /// The 2-norm condition number of the eigenvector matrix X.
    pub eigenvector_condition: f64,
}

/// The eigenvectors of a symmetric matrix for its `n` smallest eigenvalues, as columns.
fn smallest_eigenvectors(m: Matrix4<f64>, n: usize) -> Vec<Vector4<f64>> {
    let e = SymmetricEigen::new(m);
    let mut idx: Vec<usize> = (0..4).collect();
    idx.sort_by(|&i, &j| e.eigenvalues[i].total_cmp(&e.eigenvalues[j]));
    idx.iter()
        .take(n)
        .map(|&i| e.eigenvectors.column(i).into_owned())
        .collect()
}

/// Places the real poles `poles` for the pair (A, B) (module doc).
pub fn place(
    a: &Matrix4<f64>,
    b: &Matrix4x2<f64>,
    poles: &[f64; 4],
) -> Result<Placement, PlaceError> {
    for &p in poles {
        if poles.iter().filter(|&&q| q == p).count() > 2 {
            return Err(PlaceError::Multiplicity(p));
        }
    }
    let qr = b.qr();
    let u0 = qr.q();
    let z = qr.r();
    if z[(0, 0)].abs() < 1e-14 * b.norm() || z[(1, 1)].abs() < 1e-14 * b.norm() {
        return Err(PlaceError::RankDeficientB);
    }
    // U₁: the eigenvectors of U₀U₀ᵀ for eigenvalue 0.
    let u1 = smallest_eigenvectors(u0 * u0.transpose(), 2);
    let u1 = nalgebra::Matrix4x2::from_columns(&u1);
    let bases: Vec<[Vector4<f64>; 2]> = poles
        .iter()
        .map(|&l| {
            let m = u1.transpose() * (a - Matrix4::identity() * l);
            let v = smallest_eigenvectors(m.transpose() * m, 2);
            [v[0], v[1]]
        })
        .collect();
    let mut x = Matrix4::zeros();
    for (j, basis) in bases.iter().enumerate() {
        let earlier = (0..j).filter(|&k| poles[k] == poles[j]).count();
        x.set_column(j, &basis[earlier.min(1)]);
    }
    for _sweep in 0..60 {
        for (j, &[s0, s1]) in bases.iter().enumerate() {
            let mut others = x;
            others.set_column(j, &Vector4::zeros());
            let y = smallest_eigenvectors(others * others.transpose(), 1)[0];
            let proj = s0 * s0.dot(&y) + s1 * s1.dot(&y);
            let n = proj.norm();
            if n > 1e-12 {
                x.set_column(j, &(proj / n));
            }
        }
    }
    let xinv = x.try_inverse().ok_or(PlaceError::Singular)?;
    let lambda = Matrix4::from_diagonal(&Vector4::from_column_slice(poles));
    let target = x * lambda * xinv;
    let zinv = z.try_inverse().ok_or(PlaceError::RankDeficientB)?;
    let k = zinv * u0.transpose() * (target - a);
    let sv = x.singular_values();
    Ok(Placement {
        k,
        eigenvector_condition: sv.max() / sv.min(),
    })
}

/// The floating-point spectrum of a real 4 × 4 matrix, as (re, im) pairs sorted by modulus.
pub fn spectrum(m: &Matrix4<f64>) -> Vec<(f64, f64)> {
    let mut ev: Vec<(f64, f64)> = m
        .complex_eigenvalues()
        .iter()
        .map(|c| (c.re, c.im))
        .collect();
    ev.sort_by(|a, b| {
        a.0.hypot(a.1)
            .total_cmp(&b.0.hypot(b.1))
            .then(a.0.total_cmp(&b.0))
    });
    ev
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::puck::jacobian::derived_matrices;

    fn pair() -> (Matrix4<f64>, Matrix4x2<f64>) {
        let (a, b) = derived_matrices(0.7, 11.0, 31.0);
        (
            Matrix4::from_fn(|i, j| a[i][j]),
            Matrix4x2::from_fn(|i, j| b[i][j]),
        )
    }

    #[test]
    fn places_distinct_and_double_real_poles() {
        let (a, b) = pair();
        for poles in [[0.2, 0.3, 0.4, 0.5], [0.3, 0.3, -0.2, 0.6]] {
            let p = place(&a, &b, &poles).unwrap();
            let ev = spectrum(&(a + b * p.k));
            let mut want = poles.to_vec();
            want.sort_by(|x, y| x.abs().total_cmp(&y.abs()).then(x.total_cmp(y)));
            for ((re, im), w) in ev.iter().zip(&want) {
                assert!(
                    (re - w).abs() < 1e-6 && im.abs() < 1e-6,
                    "{ev:?} vs {want:?}"
                );
            }
        }
    }

    #[test]
    fn triple_poles_are_refused() {
        let (a, b) = pair();
        assert_eq!(
            place(&a, &b, &[0.3, 0.3, 0.3, 0.1]).unwrap_err(),
            PlaceError::Multiplicity(0.3)
        );
    }
}
