//! The fixed point w* of the closed loop f_g(w) = f(w, u* + K(w − w*)) by an interval Krawczyk
//! test (`proofs/puck.md` §3): on a small box X around w*, with Φ(w) = w − f_g(w), a centre
//! m ∈ X and a binary64 preconditioner Y ≈ (I − D f_g(m))⁻¹,
//!
//!   𝒦(X) = m − Y Φ(m) + (I − Y (I − J(X))) (X − m),   J(X) ⊇ {D f_g(w) : w ∈ X},
//!
//! and 𝒦(X) ⊆ int X proves that f_g has exactly one fixed point in X, which lies in 𝒦(X)
//! (Krawczyk 1969; Moore, Kearfott & Cloud 2009, §8.2). The open-loop map f(·, u*) has a line of
//! fixed points (every (x, 0, 0, ż*)), so the test needs the closed loop, whose fixed point is
//! isolated when 1 is not an eigenvalue of A + BK. `proofs/puck.md` §3 then shows that this fixed
//! point is w* itself: every fixed point with x > 0 and u₁ > 0 lies in 𝒯, and the law's gain
//! K separates the points of 𝒯.

use super::dual::Dual;
use super::model;
use crate::interval::{pt, I, ONE, ZERO};

/// A 4 × 4 binary64 matrix, row major.
pub type Mat4 = [[f64; 4]; 4];

/// The Krawczyk record.
#[derive(Clone, Debug)]
pub struct Krawczyk {
    /// The centre m ∈ X (binary64).
    pub centre: [f64; 4],
    /// The box X (binary64 endpoints).
    pub x: [[f64; 2]; 4],
    /// The preconditioner Y.
    pub y: Mat4,
    /// 𝒦(X) (informative: the checker recomputes it).
    pub image: [I; 4],
}

/// The closed loop f_g and its Jacobian on w ∈ `w` (dual numbers seeded on w):
/// u_m = u*_m + Σ_j K_mj (w_j − w*_j).
pub fn closed_loop(
    alpha: I,
    w_star: &[I; 4],
    u_star: &[I; 2],
    k: &[[f64; 4]; 2],
    w: &[I; 4],
) -> [Dual<I, 4>; 4] {
    let wd: [Dual<I, 4>; 4] = std::array::from_fn(|i| Dual::variable(w[i], i));
    let u: [Dual<I, 4>; 2] = std::array::from_fn(|m| {
        (0..4).fold(Dual::constant(u_star[m]), |acc, j| {
            acc + Dual::constant(pt(k[m][j])) * (wd[j] - Dual::constant(w_star[j]))
        })
    });
    model::step(&wd, &u, Dual::constant(alpha), Dual::constant(ONE))
}

/// 𝒦(X) in the shape of the format page: Φ(m) = m − f_g(m); D = I − J(X);
/// C_ij = δ_ij − Σ_k Y_ik D_kj; 𝒦_i = (m_i − Σ_k Y_ik Φ_k(m)) + Σ_j C_ij (X_j − m_j).
pub fn image(
    alpha: I,
    w_star: &[I; 4],
    u_star: &[I; 2],
    k: &[[f64; 4]; 2],
    m: &[f64; 4],
    x: &[I; 4],
    y: &Mat4,
) -> [I; 4] {
    let fm = closed_loop(alpha, w_star, u_star, k, &m.map(pt));
    let phi: [I; 4] = std::array::from_fn(|i| pt(m[i]) - fm[i].v);
    let fx = closed_loop(alpha, w_star, u_star, k, x);
    let delta = |i: usize, j: usize| if i == j { ONE } else { ZERO };
    let d: [[I; 4]; 4] = std::array::from_fn(|i| std::array::from_fn(|j| delta(i, j) - fx[i].d[j]));
    let c: [[I; 4]; 4] = std::array::from_fn(|i| {
        std::array::from_fn(|j| (0..4).fold(delta(i, j), |acc, k| acc - pt(y[i][k]) * d[k][j]))
    });
    std::array::from_fn(|i| {
        let base = (0..4).fold(pt(m[i]), |acc, k| acc - pt(y[i][k]) * phi[k]);
        (0..4).fold(base, |acc, j| acc + c[i][j] * (x[j] - pt(m[j])))
    })
}

/// Whether 𝒦 lies in the interior of X (strictly inside each side).
pub fn inside(image: &[I; 4], x: &[[f64; 2]; 4]) -> bool {
    (0..4).all(|i| !image[i].is_empty() && x[i][0] < image[i].inf() && image[i].sup() < x[i][1])
}

/// Tries boxes m ± ρ·scale with ρ = 10⁻¹⁰·8ᵏ (k = 0..8), m = the midpoint of w*'s enclosure,
/// Y = (I − D f_g(m))⁻¹ in floating point; the first box that passes, or `None`.
pub fn prove(
    alpha: I,
    w_star: &[I; 4],
    u_star: &[I; 2],
    k: &[[f64; 4]; 2],
    scale: f64,
) -> Option<Krawczyk> {
    let m = w_star.map(|w| w.mid());
    let jm = closed_loop(alpha, w_star, u_star, k, &m.map(pt));
    let d = nalgebra::Matrix4::from_fn(|i, j| f64::from(u8::from(i == j)) - jm[i].d[j].mid());
    let yi = d.try_inverse()?;
    let y: Mat4 = std::array::from_fn(|i| std::array::from_fn(|j| yi[(i, j)]));
    (0..9).find_map(|e| {
        let rho = pt(1e-10 * 8f64.powi(e) * scale);
        let x: [[f64; 2]; 4] =
            std::array::from_fn(|i| [(pt(m[i]) - rho).inf(), (pt(m[i]) + rho).sup()]);
        let xi = x.map(|s| crate::interval::iv(s[0], s[1]));
        let image = image(alpha, w_star, u_star, k, &m, &xi, &y);
        inside(&image, &x).then_some(Krawczyk {
            centre: m,
            x,
            y,
            image,
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::puck::task::{u_star, w_star, UStar};

    fn example() -> (I, [I; 4], [I; 2], [[f64; 4]; 2]) {
        let (a, x, h) = (pt(0.7), pt(11.0), pt(31.0));
        let k = [
            [
                0.0015646642892479658,
                -0.2533220218782435,
                0.09094495262833932,
                -0.800000000190427,
            ],
            [
                0.0009240952738145093,
                -0.14921243408097135,
                0.05362232952007605,
                0.17647058812141436,
            ],
        ];
        (a, w_star(x, h), u_star(a, h, UStar::Derived), k)
    }

    #[test]
    fn the_closed_loop_fixed_point_is_isolated_and_the_open_loop_one_is_not() {
        let (a, ws, us, k) = example();
        let kr = prove(a, &ws, &us, &k, 11.0).expect("Krawczyk box");
        for (x, w) in kr.x.iter().zip(ws) {
            assert!(x[0] <= w.inf() && w.sup() <= x[1]);
        }
        // Without feedback the Jacobian I − A is singular (a line of fixed points).
        assert!(prove(a, &ws, &us, &[[0.0; 4]; 2], 11.0).is_none());
    }

    #[test]
    fn a_box_that_misses_the_fixed_point_fails() {
        let (a, ws, us, k) = example();
        let kr = prove(a, &ws, &us, &k, 11.0).unwrap();
        let w = kr.x[0][1] - kr.x[0][0];
        let mut x = kr.x;
        x[0] = [x[0][0] + 0.75 * w, x[0][1] + 0.75 * w];
        let xi = x.map(|s| crate::interval::iv(s[0], s[1]));
        let m = std::array::from_fn(|i| 0.5 * (x[i][0] + x[i][1]));
        assert!(!inside(&image(a, &ws, &us, &k, &m, &xi, &kr.y), &x));
    }
}
