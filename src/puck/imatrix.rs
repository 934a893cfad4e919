//! Small dense matrices of intervals: products, the determinant by cofactor expansion, the
//! characteristic polynomial (Faddeev–LeVerrier) and a positive-definiteness test by interval
//! Cholesky factorization. Only + − × ÷ and √ are used, so a checker can redo every step.
//!
//! Positive definiteness: if the Cholesky recurrence
//!   l_jj = √(m_jj − Σ_{k<j} l_jk²),  l_ij = (m_ij − Σ_{k<j} l_ik l_jk) / l_jj  (i > j)
//! run in interval arithmetic on the lower triangle of an interval matrix M finds every radicand
//! with a positive lower bound, then every symmetric matrix whose entries lie in M is positive
//! definite (each such matrix's own recurrence stays inside the intervals and has positive
//! pivots).

use crate::interval::{pt, I, ZERO};
use crate::real::Real;

/// An R × C interval matrix, row major.
pub type IMat<const R: usize, const C: usize> = [[I; C]; R];

/// The point-interval matrix of a binary64 matrix.
pub fn from_f64<const R: usize, const C: usize>(m: &[[f64; C]; R]) -> IMat<R, C> {
    m.map(|row| row.map(pt))
}

/// The matrix product (over any [`Real`] scalar).
pub fn mul<T: Real, const R: usize, const K: usize, const C: usize>(
    a: &[[T; K]; R],
    b: &[[T; C]; K],
) -> [[T; C]; R] {
    let mut out = [[T::cst(0.0); C]; R];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, e) in row.iter_mut().enumerate() {
            *e = (0..K).fold(T::cst(0.0), |acc, k| acc + a[i][k] * b[k][j]);
        }
    }
    out
}

/// The transpose.
pub fn transpose<const R: usize, const C: usize>(a: &IMat<R, C>) -> IMat<C, R> {
    let mut out = [[ZERO; R]; C];
    for (i, row) in a.iter().enumerate() {
        for (j, &e) in row.iter().enumerate() {
            out[j][i] = e;
        }
    }
    out
}

/// a + s·b.
pub fn add_scaled<const R: usize, const C: usize>(
    a: &IMat<R, C>,
    s: I,
    b: &IMat<R, C>,
) -> IMat<R, C> {
    let mut out = *a;
    for (row, brow) in out.iter_mut().zip(b) {
        for (e, &be) in row.iter_mut().zip(brow) {
            *e += s * be;
        }
    }
    out
}

/// The determinant of an n × n matrix (given as rows) by cofactor expansion along the first row.
pub fn det<T: Real>(m: &[Vec<T>]) -> T {
    let n = m.len();
    if n == 1 {
        return m[0][0];
    }
    let mut acc = T::cst(0.0);
    for j in 0..n {
        let minor: Vec<Vec<T>> = m[1..]
            .iter()
            .map(|row| {
                row.iter()
                    .enumerate()
                    .filter(|(k, _)| *k != j)
                    .map(|(_, &e)| e)
                    .collect()
            })
            .collect();
        let term = m[0][j] * det(&minor);
        acc = if j % 2 == 0 { acc + term } else { acc - term };
    }
    acc
}

/// The coefficients (c₀ = 1, c₁, …, c_N) of det(λI − A) = Σ c_k λ^{N−k}, by Faddeev–LeVerrier:
/// M₁ = I, c_k = −tr(A M_k)/k, M_{k+1} = A M_k + c_k I.
pub fn char_poly<const N: usize>(a: &IMat<N, N>) -> Vec<I> {
    let mut c = vec![pt(1.0)];
    let mut m = [[ZERO; N]; N];
    for (i, row) in m.iter_mut().enumerate() {
        row[i] = pt(1.0);
    }
    for k in 1..=N {
        let am = mul(a, &m);
        let tr = (0..N).fold(ZERO, |acc, i| acc + am[i][i]);
        let ck = -tr / pt(k as f64);
        c.push(ck);
        m = am;
        for (i, row) in m.iter_mut().enumerate() {
            row[i] += ck;
        }
    }
    c
}

/// Evaluates a polynomial Σ c_k t^{n−k} (Horner).
pub fn poly_eval(c: &[I], t: I) -> I {
    c.iter().fold(ZERO, |acc, &ck| acc * t + ck)
}

/// Whether every symmetric matrix with entries in the lower triangle of `m` is positive
/// definite (module doc). `Err((j, d))` names the first pivot j that could not be proved
/// positive and its radicand enclosure d.
pub fn cholesky_pd<const N: usize>(m: &IMat<N, N>) -> Result<IMat<N, N>, (usize, I)> {
    let mut l = [[ZERO; N]; N];
    for j in 0..N {
        let d = l[j][..j].iter().fold(m[j][j], |acc, x| acc - x.sqr());
        if d.is_empty() || d.inf() <= 0.0 {
            return Err((j, d));
        }
        let ljj = d.sqrt();
        l[j][j] = ljj;
        for i in j + 1..N {
            let s = (0..j).fold(m[i][j], |acc, k| acc - l[i][k] * l[j][k]);
            l[i][j] = s / ljj;
        }
    }
    Ok(l)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn determinant_and_characteristic_polynomial() {
        let a = from_f64(&[[2.0, 1.0, 0.0], [0.0, 3.0, 1.0], [1.0, 0.0, 1.0]]);
        let rows: Vec<Vec<I>> = a.iter().map(|r| r.to_vec()).collect();
        assert!(det(&rows).contains(7.0));
        let c = char_poly(&a);
        // det(λI − A) = λ³ − 6λ² + 11λ − 7
        for (ck, want) in c.iter().zip([1.0, -6.0, 11.0, -7.0]) {
            assert!(ck.contains(want));
        }
        assert!(poly_eval(&c, pt(1.0)).contains(-1.0));
    }

    #[test]
    fn cholesky_proves_and_refuses() {
        let pd = from_f64(&[[4.0, 1.0], [1.0, 3.0]]);
        assert!(cholesky_pd(&pd).is_ok());
        let indefinite = from_f64(&[[1.0, 2.0], [2.0, 1.0]]);
        assert_eq!(cholesky_pd(&indefinite).unwrap_err().0, 1);
        let semidefinite = from_f64(&[[1.0, 1.0], [1.0, 1.0]]);
        assert!(cholesky_pd(&semidefinite).is_err());
    }
}
