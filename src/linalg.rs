//! Small dense matrices: interval matrices for proofs (products, the Cholesky test of positive
//! definiteness, determinants) and floating-point helpers that only *choose* data for them
//! (discrete Lyapunov equations, inverses, eigenvalue moduli) — nothing computed in floating
//! point is trusted.
//!
//! **Claim (Cholesky).** If `positive_definite(M)` holds, every symmetric matrix whose lower
//! triangle lies in the interval matrix M is positive definite: the interval Cholesky recursion
//! encloses the factor of each such matrix, and every pivot it meets is certainly positive, so
//! each has a real Cholesky factor with positive diagonal.

use crate::eval::scalar::I;
use nalgebra::DMatrix;

/// An interval matrix, row-major.
pub type IMat = Vec<Vec<I>>;

fn pt(x: f64) -> I {
    I::try_from((x, x)).unwrap_or(I::EMPTY)
}

/// The point interval matrix of a float matrix.
pub fn point(m: &[Vec<f64>]) -> IMat {
    m.iter()
        .map(|r| r.iter().map(|&x| pt(x)).collect())
        .collect()
}

/// A · B. A product with a factor exactly 0 and the other non-empty is 0 and is skipped
/// (triangular factors are half zeros).
pub fn mul(a: &IMat, b: &IMat) -> IMat {
    let (n, k, m) = (a.len(), b.len(), b.first().map_or(0, |r| r.len()));
    let zero = |x: &I| x.inf() == 0.0 && x.sup() == 0.0;
    let vanishes = |x: &I, y: &I| (zero(x) && !y.is_empty()) || (zero(y) && !x.is_empty());
    (0..n)
        .map(|i| {
            (0..m)
                .map(|j| {
                    (0..k).fold(pt(0.0), |acc, l| {
                        if vanishes(&a[i][l], &b[l][j]) {
                            acc
                        } else {
                            acc + a[i][l] * b[l][j]
                        }
                    })
                })
                .collect()
        })
        .collect()
}

/// Aᵀ.
pub fn transpose(a: &IMat) -> IMat {
    let m = a.first().map_or(0, |r| r.len());
    (0..m).map(|j| a.iter().map(|r| r[j]).collect()).collect()
}

/// s·A − B.
pub fn scaled_minus(s: I, a: &IMat, b: &IMat) -> IMat {
    a.iter()
        .zip(b)
        .map(|(ra, rb)| ra.iter().zip(rb).map(|(x, y)| s * *x - *y).collect())
        .collect()
}

/// Lᵀ (points) and T ⊇ L⁻ᵀ for a lower-triangular L with a nonzero diagonal: the two factors
/// of the coordinates y = Lᵀz of the norm ‖z‖_P, P = LLᵀ.
pub fn shape_factors(l: &[Vec<f64>]) -> (IMat, IMat) {
    (transpose(&point(l)), inverse_transpose_lower(l))
}

/// ‖J‖_P < λ for every matrix in the enclosure J, P = LLᵀ, given `shape_factors(L)`: the test
/// ‖Lᵀ J T‖₂ < λ (equivalent to the Stein inequality λ²P − JᵀPJ ≻ 0, far tighter over
/// intervals when P is ill-conditioned).
pub fn contracts_in(lt: &IMat, t: &IMat, j: &IMat, lambda: f64) -> bool {
    norm_below(&mul(lt, &mul(j, t)), lambda)
}

/// ‖M‖₂ < λ for every matrix in the enclosure M: λ²I − MᵀM is proved positive definite.
pub fn norm_below(m: &IMat, lambda: f64) -> bool {
    let id: IMat = (0..m.len())
        .map(|i| {
            (0..m.len())
                .map(|j| pt(f64::from(u8::from(i == j))))
                .collect()
        })
        .collect();
    positive_definite(&scaled_minus(
        pt(lambda) * pt(lambda),
        &id,
        &mul(&transpose(m), m),
    ))
}

/// An enclosure of L⁻ᵀ for a lower-triangular L with a nonzero diagonal: back substitution in
/// Lᵀ T = I, in intervals (upper triangular). Empty entries if a pivot is zero.
pub fn inverse_transpose_lower(l: &[Vec<f64>]) -> IMat {
    let n = l.len();
    // Column j of T solves Lᵀ t = e_j, upward from row j ((Lᵀ)ᵢₖ = Lₖᵢ).
    let column = |j: usize| {
        let mut t = vec![pt(0.0); n];
        for i in (0..=j).rev() {
            let s = (i + 1..=j).fold(pt(f64::from(u8::from(i == j))), |s, k| {
                s - pt(l[k][i]) * t[k]
            });
            t[i] = if l[i][i] == 0.0 {
                I::EMPTY
            } else {
                s / pt(l[i][i])
            };
        }
        t
    };
    let cols: Vec<Vec<I>> = (0..n).map(column).collect();
    (0..n)
        .map(|i| cols.iter().map(|c| c[i]).collect())
        .collect()
}

/// The lower Cholesky factor L of a symmetric positive definite float matrix (P = LLᵀ), its
/// entries above the diagonal exactly 0 (a choice: what it factors is not trusted).
pub fn cholesky_factor(p: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let c = to_na(p).cholesky()?;
    let l = from_na(&c.l());
    l.iter().flatten().all(|x| x.is_finite()).then_some(l)
}

/// The Cholesky test (module doc).
pub fn positive_definite(m: &IMat) -> bool {
    let n = m.len();
    let mut l = vec![vec![pt(0.0); n]; n];
    for i in 0..n {
        for j in 0..=i {
            let mut s = m[i][j];
            for (a, b) in l[i][..j].iter().zip(&l[j][..j]) {
                s -= *a * *b;
            }
            if i == j {
                if s.is_empty() || s.inf() <= 0.0 {
                    return false;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
            if l[i][j].is_empty() || !l[i][j].inf().is_finite() || !l[i][j].sup().is_finite() {
                return false;
            }
        }
    }
    true
}

/// An enclosure of det A by Laplace expansion along the first row (n ≤ 8).
pub fn det(a: &IMat) -> I {
    let n = a.len();
    match n {
        0 => pt(1.0),
        1 => a[0][0],
        2 => a[0][0] * a[1][1] - a[0][1] * a[1][0],
        _ => {
            let mut total = pt(0.0);
            for c in 0..n {
                let minor: IMat = a[1..]
                    .iter()
                    .map(|r| {
                        r.iter()
                            .enumerate()
                            .filter(|(k, _)| *k != c)
                            .map(|(_, x)| *x)
                            .collect()
                    })
                    .collect();
                let term = a[0][c] * det(&minor);
                total = if c % 2 == 0 {
                    total + term
                } else {
                    total - term
                };
            }
            total
        }
    }
}

/// The identity plus or minus A: I + sign·A.
pub fn identity_plus(a: &IMat, sign: f64) -> IMat {
    (0..a.len())
        .map(|i| {
            (0..a.len())
                .map(|j| pt(if i == j { 1.0 } else { 0.0 }) + pt(sign) * a[i][j])
                .collect()
        })
        .collect()
}

/// The midpoints of an interval matrix.
pub fn mid(a: &IMat) -> Vec<Vec<f64>> {
    a.iter()
        .map(|r| {
            r.iter()
                .map(|x| if x.is_empty() { f64::NAN } else { x.mid() })
                .collect()
        })
        .collect()
}

fn to_na(a: &[Vec<f64>]) -> DMatrix<f64> {
    let n = a.len();
    let m = a.first().map_or(0, |r| r.len());
    DMatrix::from_fn(n, m, |i, j| a[i][j])
}

fn from_na(a: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..a.nrows())
        .map(|i| (0..a.ncols()).map(|j| a[(i, j)]).collect())
        .collect()
}

/// The inverse of a float matrix, if it is invertible.
pub fn inverse(a: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    to_na(a).try_inverse().map(|m| from_na(&m))
}

/// A shape P ≻ 0 in which J contracts, and λ₀ = ‖J‖_P < 1 (floating point; a proof checks
/// it): P from the Stein equation (J/μ)ᵀP(J/μ) − P = −I for μ between ρ(J) and 1, which gives
/// ‖J‖_P < μ even for a far-from-normal J (with μ = 1 alone, the plain Lyapunov equation,
/// ‖J‖_P may be close to 1). The μ with the smallest λ₀ is kept.
pub fn contracting_shape(j: &[Vec<f64>]) -> Option<(Vec<Vec<f64>>, f64)> {
    let rho = spectral_radius(j);
    if !(rho < 1.0) {
        return None;
    }
    [1.0, rho + 0.5 * (1.0 - rho), rho + 0.1 * (1.0 - rho)]
        .into_iter()
        .filter_map(|mu| {
            let scaled: Vec<Vec<f64>> = j
                .iter()
                .map(|r| r.iter().map(|x| x / mu).collect())
                .collect();
            let p = lyapunov(&scaled, &vec![1.0; j.len()])?;
            let lam0 = p_norm(&p, j);
            (lam0 < 1.0).then_some((p, lam0))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

/// The solution P of the discrete Lyapunov equation JᵀPJ − P = −diag(q) (J with spectral radius
/// < 1), symmetrized, or `None`.
pub fn lyapunov(j: &[Vec<f64>], q: &[f64]) -> Option<Vec<Vec<f64>>> {
    let n = j.len();
    let jm = to_na(j);
    let jt = jm.transpose();
    // vec(JᵀPJ) = (Jᵀ ⊗ Jᵀ) vec(P).
    let k = jt.kronecker(&jt);
    let a = DMatrix::<f64>::identity(n * n, n * n) - k;
    let b = DMatrix::<f64>::from_diagonal(&nalgebra::DVector::from_column_slice(q));
    let b = nalgebra::DVector::from_iterator(n * n, b.iter().copied());
    let x = a.lu().solve(&b)?;
    let p = DMatrix::from_iterator(n, n, x.iter().copied());
    let p = (&p + p.transpose()) * 0.5;
    Some(from_na(&p))
}

/// The spectral radius of a float matrix.
pub fn spectral_radius(a: &[Vec<f64>]) -> f64 {
    to_na(a)
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// The largest singular value ‖A‖₂ of a float matrix (an estimate).
pub fn norm2_estimate(a: &[Vec<f64>]) -> f64 {
    to_na(a)
        .singular_values()
        .iter()
        .copied()
        .fold(0.0, f64::max)
}

/// sqrt(max eig(P⁻¹ JᵀPJ)) = ‖J‖_P for a float matrix (an estimate).
pub fn p_norm(p: &[Vec<f64>], j: &[Vec<f64>]) -> f64 {
    let (pm, jm) = (to_na(p), to_na(j));
    let Some(pinv) = pm.clone().try_inverse() else {
        return f64::INFINITY;
    };
    let m = pinv * jm.transpose() * pm * jm;
    m.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_and_determinant() {
        let m = point(&[vec![4.0, 2.0], vec![2.0, 3.0]]);
        assert!(positive_definite(&m));
        assert!(!positive_definite(&point(&[
            vec![1.0, 2.0],
            vec![2.0, 1.0]
        ])));
        let d = det(&point(&[
            vec![1.0, 2.0, 3.0],
            vec![0.0, 1.0, 4.0],
            vec![5.0, 6.0, 0.0],
        ]));
        assert!(d.contains(1.0), "{d:?}");
    }

    /// T ⊇ L⁻ᵀ: LᵀT contains the identity, and the P-norm bound agrees with the spectral norm.
    #[test]
    fn triangular_inverse_and_norm() {
        let l = cholesky_factor(&[vec![4.0, 2.0], vec![2.0, 3.0]]).unwrap();
        assert_eq!(l[0][1], 0.0);
        let t = inverse_transpose_lower(&l);
        let lt = transpose(&point(&l));
        let id = mul(&lt, &t);
        for (i, row) in id.iter().enumerate() {
            for (j, x) in row.iter().enumerate() {
                assert!(x.contains(f64::from(u8::from(i == j))), "{x:?}");
            }
        }
        // diag(0.5, 0.3) has spectral norm 0.5.
        let m = point(&[vec![0.5, 0.0], vec![0.0, 0.3]]);
        assert!(norm_below(&m, 0.5000001) && !norm_below(&m, 0.4999999));
    }

    #[test]
    fn lyapunov_of_a_jordan_block() {
        let a = 0.3;
        let j = vec![vec![-a, -2.0 * a], vec![0.0, -a]];
        let p = lyapunov(&j, &[1.0, 1.0]).unwrap();
        // JᵀPJ − P = −I.
        let (pi, ji) = (point(&p), point(&j));
        let r = mul(&transpose(&ji), &mul(&pi, &ji));
        for i in 0..2 {
            for k in 0..2 {
                let want = if i == k { -1.0 } else { 0.0 };
                assert!(((r[i][k] - pi[i][k]).mid() - want).abs() < 1e-9);
            }
        }
        let lam = p_norm(&p, &j);
        assert!(lam < 1.0);
        // ‖LᵀJL⁻ᵀ‖₂ = ‖J‖_P (P = LLᵀ) is proved just above λ, not below it.
        let (lt, t) = shape_factors(&cholesky_factor(&p).unwrap());
        assert!(contracts_in(&lt, &t, &ji, lam + 1e-6) && !contracts_in(&lt, &t, &ji, lam - 1e-6));
    }
}
