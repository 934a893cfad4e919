//! Interval linear algebra: matrix products, triangular inverses, spectral-norm bounds, positive definiteness by
//! interval Cholesky (success proves every symmetric matrix with entries in the intervals
//! positive definite), determinants by cofactor expansion, and the Krawczyk test.

use crate::model::BOp;
use crate::num::{op, Iv, Num};
use rug::Rational;

fn zero<T: Num>() -> T {
    T::q(&Rational::new())
}

/// a·b: each entry the sum Σₖ aᵢₖbₖⱼ accumulated from 0 in k's order (in place, in two
/// alternating accumulators). A term with an exact-zero factor and a non-empty other factor is
/// [0, 0] and adds nothing, so it is left out (the shape factors are triangular).
pub fn mat_mul<T: Num>(a: &[Vec<T>], b: &[Vec<T>]) -> Vec<Vec<T>> {
    let m = b.first().map_or(0, Vec::len);
    let (mut t, mut acc) = (zero::<T>(), [zero::<T>(), zero::<T>()]);
    let mut entry = |row: &[T], j: usize| {
        acc[0].set_q(&Rational::new());
        let mut terms = 0;
        for (x, r) in row.iter().zip(b) {
            let y = &r[j];
            if (x.exact_zero() && !y.void()) || (y.exact_zero() && !x.void()) {
                continue;
            }
            t.bin(BOp::Mul, x, y);
            let [s0, s1] = &mut acc;
            let (from, to) = if terms % 2 == 0 { (&*s0, s1) } else { (&*s1, s0) };
            to.bin(BOp::Add, from, &t);
            terms += 1;
        }
        acc[terms % 2].clone()
    };
    a.iter().map(|row| (0..m).map(|j| entry(row, j)).collect()).collect()
}

/// An enclosure of L⁻ᵀ for a lower-triangular L with a positive diagonal: back substitution in
/// Lᵀ T = I (T upper triangular).
pub fn inverse_transpose_lower(l: &[Vec<Iv>]) -> Vec<Vec<Iv>> {
    let n = l.len();
    // Column j of T solves Lᵀ t = e_j, upward from row j.
    let column = |j: usize| {
        let mut t = vec![Iv::int(0); n];
        for i in (0..=j).rev() {
            let s =
                (i + 1..=j).fold(Iv::int(i64::from(i == j)), |s, k| op(BOp::Sub, &s, &op(BOp::Mul, &l[k][i], &t[k])));
            t[i] = op(BOp::Div, &s, &l[i][i]);
        }
        t
    };
    let cols: Vec<Vec<Iv>> = (0..n).map(column).collect();
    (0..n).map(|i| cols.iter().map(|c| c[i].clone()).collect()).collect()
}

/// For a square binary64 L, lower triangular with a positive finite diagonal and finite entries
/// (so P = LLᵀ ≻ 0 needs no proof): Lᵀ as points and T ⊇ L⁻ᵀ; `None` otherwise.
#[allow(clippy::type_complexity)]
pub fn lower_factor(l: &[Vec<f64>]) -> Option<(Vec<Vec<Iv>>, Vec<Vec<Iv>>)> {
    let n = l.len();
    let tri = (0..n).all(|i| {
        l[i].len() == n
            && l[i][i] > 0.0
            && l[i].iter().all(|x| x.is_finite())
            && l[i][i + 1..].iter().all(|x| *x == 0.0)
    });
    let li: Vec<Vec<Iv>> = l.iter().map(|r| r.iter().map(|x| Iv::point(*x)).collect()).collect();
    let lt = (0..n).map(|a| li.iter().map(|r| r[a].clone()).collect()).collect();
    tri.then(|| (lt, inverse_transpose_lower(&li)))
}

/// ‖M‖₂ < λ for every matrix in the enclosure M: λ²I − MᵀM certainly positive definite.
pub fn norm_below(m: &[Vec<Iv>], lambda: f64) -> bool {
    let l2 = op(BOp::Mul, &Iv::point(lambda), &Iv::point(lambda));
    let mt: Vec<Vec<Iv>> = (0..m.len()).map(|a| m.iter().map(|r| r[a].clone()).collect()).collect();
    let g = mat_mul(&mt, m);
    let at = |i: usize, j: usize| op(BOp::Sub, &if i == j { l2.clone() } else { Iv::int(0) }, &g[i][j]);
    cholesky(&(0..m.len()).map(|i| (0..m.len()).map(|j| at(i, j)).collect()).collect::<Vec<_>>())
}

/// Whether the (square) interval matrix is certainly positive definite: Cholesky on its lower
/// triangle with every pivot certainly positive.
pub fn cholesky(m: &[Vec<Iv>]) -> bool {
    let n = m.len();
    let mut l: Vec<Vec<Iv>> = Vec::new();
    for (j, row) in m.iter().enumerate() {
        if row.len() != n {
            return false;
        }
        // l_jk for k < j, then l_jj = √(m_jj − Σ l_jk²) with a certainly positive radicand.
        let mut lj: Vec<Iv> = Vec::new();
        for (k, lk) in l.iter().enumerate() {
            let dot = (0..k).fold(Iv::int(0), |s, i| op(BOp::Add, &s, &op(BOp::Mul, &lj[i], &lk[i])));
            lj.push(op(BOp::Div, &op(BOp::Sub, &row[k], &dot), &lk[k]));
        }
        let sq = lj.iter().fold(Iv::int(0), |s, x| op(BOp::Add, &s, &op(BOp::Mul, x, x)));
        let d = op(BOp::Sub, &row[j], &sq);
        if !d.pos(true) {
            return false;
        }
        lj.push(crate::num::fun(crate::model::Fn1::Sqrt, &d));
        l.push(lj);
    }
    true
}

/// The determinant by cofactor expansion (the whole line beyond 8 × 8).
pub fn det<T: Num>(m: &[Vec<T>]) -> T {
    let n = m.len();
    if n > 8 || m.iter().any(|r| r.len() != n) {
        return T::bad();
    }
    let minor = |c: usize| m[1..].iter().map(|r| [&r[..c], &r[c + 1..]].concat()).collect::<Vec<_>>();
    let terms = (0..n).map(|c| (c, op(BOp::Mul, &m[0][c], &det(&minor(c)))));
    terms.fold(T::q(&Rational::from(u8::from(n == 0))), |s, (c, t)| op([BOp::Add, BOp::Sub][c % 2], &s, &t))
}

/// The Krawczyk test for G on the bounded box X with mid m ∈ X and the approximate inverse Y:
/// K = m − Y·G(m) + (I − Y·DG(X))(X − m) must lie in the interior of X; then G has exactly one
/// zero in X (for every parameter value its enclosures cover).
pub fn krawczyk(x: &[[f64; 2]], m: &[f64], y: &[Vec<f64>], gm: &[Iv], dg: &[Vec<Iv>]) -> Result<(), String> {
    let n = x.len();
    if m.len() != n
        || gm.len() != n
        || dg.len() != n
        || y.len() != n
        || y.iter().any(|r| r.len() != n)
        || dg.iter().any(|r| r.len() != n)
    {
        return Err("Krawczyk: dimensions differ".into());
    }
    if !x.iter().zip(m).all(|(s, c)| s[0].is_finite() && s[1].is_finite() && s[0] <= *c && *c <= s[1]) {
        return Err("Krawczyk: the box is unbounded or does not contain its mid".into());
    }
    let yi: Vec<Vec<Iv>> = y.iter().map(|r| r.iter().map(|v| Iv::point(*v)).collect()).collect();
    for i in 0..n {
        let mut k = Iv::point(m[i]);
        for j in 0..n {
            k = op(BOp::Sub, &k, &op(BOp::Mul, &yi[i][j], &gm[j]));
            let mut c = Iv::int(i64::from(i == j));
            for (l, row) in dg.iter().enumerate() {
                c = op(BOp::Sub, &c, &op(BOp::Mul, &yi[i][l], &row[j]));
            }
            k = op(BOp::Add, &k, &op(BOp::Mul, &c, &op(BOp::Sub, &Iv::new(x[j][0], x[j][1]), &Iv::point(m[j]))));
        }
        if !k.within(&Iv::new(x[i][0], x[i][1]), true) {
            let [a, b] = k.outer();
            return Err(format!("Krawczyk: K_{i} = [{a:e}, {b:e}] is not in the interior of the box"));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(v: &[&[f64]]) -> Vec<Vec<Iv>> {
        v.iter().map(|r| r.iter().map(|x| Iv::point(*x)).collect()).collect()
    }

    #[test]
    fn cholesky_inverses_and_norms() {
        assert!(cholesky(&m(&[&[4.0, 2.0], &[2.0, 3.0]])));
        assert!(!cholesky(&m(&[&[1.0, 2.0], &[2.0, 1.0]])));
        assert!(!cholesky(&m(&[&[1.0, 1.0], &[1.0, 1.0]])), "semidefinite");
        assert!(!cholesky(&m(&[&[1.0, 0.0]])));
        let l = m(&[&[2.0, 0.0], &[1.0, 4.0]]);
        let t = inverse_transpose_lower(&l);
        let lt: Vec<Vec<Iv>> = (0..2).map(|a| l.iter().map(|r| r[a].clone()).collect()).collect();
        let id = mat_mul(&lt, &t);
        assert!((0..2).all(|i| (0..2).all(|j| Iv::int(i64::from(i == j)).within(&id[i][j], false))));
        assert!(norm_below(&m(&[&[0.5, 0.0], &[0.0, 0.3]]), 0.5000001));
        assert!(!norm_below(&m(&[&[0.5, 0.0], &[0.0, 0.3]]), 0.4999999));
        let d = det(&m(&[&[2.0, 1.0, 0.0], &[1.0, 3.0, 1.0], &[0.0, 1.0, 4.0]]));
        assert_eq!(d, Iv::int(18));
        assert_eq!(det(&m(&[&[0.0, 1.0], &[1.0, 0.0]])), Iv::int(-1));
        assert_eq!(det(&m(&[&[5.0]])), Iv::int(5));
    }

    #[test]
    fn krawczyk_proves_a_unique_zero() {
        // G(x, y) = (x² + y² − 4, x − y) has one zero (√2, √2) near (1.4, 1.4).
        let x = [[1.3, 1.5], [1.3, 1.5]];
        let mid = [1.4, 1.4];
        let g = |a: &Iv, b: &Iv| {
            let (mut a2, mut b2) = (Iv::int(0), Iv::int(0));
            a2.powi(a, 2);
            b2.powi(b, 2);
            vec![op(BOp::Sub, &op(BOp::Add, &a2, &b2), &Iv::int(4)), op(BOp::Sub, a, b)]
        };
        let gm = g(&Iv::point(1.4), &Iv::point(1.4));
        let (xa, xb) = (Iv::new(1.3, 1.5), Iv::new(1.3, 1.5));
        let two = Iv::int(2);
        let dg = vec![vec![op(BOp::Mul, &two, &xa), op(BOp::Mul, &two, &xb)], vec![Iv::int(1), Iv::int(-1)]];
        // Y ≈ DG(m)⁻¹ = [[2.8, 2.8], [1, −1]]⁻¹.
        let y = vec![vec![1.0 / 5.6, 0.5], vec![1.0 / 5.6, -0.5]];
        assert!(krawczyk(&x, &mid, &y, &gm, &dg).is_ok());
        assert!(
            krawczyk(&[[1.45, 1.5], [1.3, 1.5]], &[1.47, 1.4], &y, &g(&Iv::point(1.47), &Iv::point(1.4)), &dg).is_err()
        );
        assert!(krawczyk(&[[1.3, f64::INFINITY], [1.3, 1.5]], &mid, &y, &gm, &dg).is_err());
    }
}
