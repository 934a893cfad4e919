//! Claim `containment` (§3.2 remarks, §4.1): for the nonlinear closed loop
//! f_g(w) = f(w, u* + K (w − w*)) of the law (5), the Lyapunov sublevel set
//!
//!   S_r = {w : (w − w*)ᵀ P (w − w*) ≤ r²},  P = L Lᵀ,
//!
//! (L lower triangular with positive diagonal, binary64, from the Cholesky factor of the Stein
//! solution; P is *defined* as the exact product L Lᵀ, so P ≻ 0 needs no proof) satisfies, for
//! every w ∈ S_r, with U = Lᵀ and η = U (w − w*) (so S_r is the ball |η| ≤ r),
//!   (contraction)  λ² I − Gᵀ G ≻ 0 for G = U J U⁻¹, J = D f_g(w), i.e. ‖D f_g(w)‖_P < λ < 1,
//!   (flight time)  u₁ = u₁* + K₁·(w − w*) > 0,
//!   (approach)     v⊥ − u₂ < 0: the puck meets the bar, it is not caught from behind,
//!   (domain)       x > 0,
//!   (plane)        p, the next impact point and the whole flight arc lie in the rectangle,
//! and ‖f_g(w*) − w*‖_P ≤ (1 − λ) r. Then (`proofs/puck.md` §8) S_r is convex, so by the mean
//! value inequality ‖f_g(w) − w*‖_P ≤ (1 − λ) r + λ r = r (invariance) and f_g is a
//! λ-contraction of S_r: every orbit from S_r stays in S_r, obeys the physical constraints at
//! every impact and converges to the unique fixed point in S_r, which is w* (Proposition 3.1).
//!
//! Proof by subdivision of the box [−r, r]⁴ ⊇ S_r in the η coordinates. For an η-box, the
//! offset box y ⊇ U⁻¹ η is enclosed by interval back substitution; leaf `o`: Σ ηᵢ² > r² on the
//! box; leaf `c`: every condition above holds on the y-box, with D f_g enclosed by dual numbers
//! over intervals (the derivative over the whole box, as the mean value inequality needs) and
//! G = U (J U⁻¹) by interval forward substitution.

use super::dual::Dual;
use super::imatrix::{self, cholesky_pd, IMat};
use super::model;
use crate::boxes::BoxN;
use crate::interval::{pt, I, ZERO};
use crate::subdivision::Violation;
use crate::subdivision::{self, BoxTest, Budget, Decision, Tree};

/// The juggling plane, a rectangle [x_lo, x_hi] × [z_lo, z_hi] (normalized units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// x_lo, x_hi.
    pub x: [f64; 2],
    /// z_lo, z_hi.
    pub z: [f64; 2],
}

/// Leaf letter: the box misses S_r.
pub const LEAF_OUTSIDE: u8 = b'o';
/// Leaf letter: every condition holds on the box.
pub const LEAF_CONTRACT: u8 = b'c';

/// Everything the claim is about, for one radius.
#[derive(Clone, Debug)]
pub struct Setup {
    /// Restitution α (enclosure).
    pub alpha: I,
    /// w* (enclosure).
    pub w_star: [I; 4],
    /// u* (enclosure).
    pub u_star: [I; 2],
    /// The gain K (binary64, exact).
    pub k: [[f64; 4]; 2],
    /// The factor L of P = L Lᵀ (binary64, lower triangular, positive diagonal).
    pub l: [[f64; 4]; 4],
    /// Contraction factor λ < 1.
    pub lambda: f64,
    /// The radius r.
    pub r: f64,
    /// The plane.
    pub plane: Plane,
    /// Splits allowed below the root.
    pub max_depth: u32,
}

/// |η|² = Σ ηᵢ².
pub fn norm2(eta: &[I; 4]) -> I {
    eta.iter().fold(ZERO, |acc, e| acc + e.sqr())
}

/// η = U y = Lᵀ y.
pub fn to_eta(l: &[[f64; 4]; 4], y: &[I; 4]) -> [I; 4] {
    std::array::from_fn(|i| (i..4).fold(ZERO, |acc, k| acc + pt(l[k][i]) * y[k]))
}

/// An enclosure of y = U⁻¹ η for every η of the box (back substitution, U = Lᵀ upper
/// triangular): y₃ = η₃/U₃₃, y_k = (η_k − Σ_{i>k} U_ki yᵢ)/U_kk.
pub fn from_eta(l: &[[f64; 4]; 4], eta: &[I; 4]) -> [I; 4] {
    let mut y = [ZERO; 4];
    for k in (0..4).rev() {
        let s = (k + 1..4).fold(eta[k], |acc, i| acc - pt(l[i][k]) * y[i]);
        y[k] = s / pt(l[k][k]);
    }
    y
}

/// G = U J U⁻¹ for every J of the interval matrix: X = J U⁻¹ row by row by forward
/// substitution (X U = J), then G = U X.
pub fn transformed_jacobian(l: &[[f64; 4]; 4], j: &IMat<4, 4>) -> IMat<4, 4> {
    let mut x = [[ZERO; 4]; 4];
    for r in 0..4 {
        for k in 0..4 {
            let s = (0..k).fold(j[r][k], |acc, i| acc - x[r][i] * pt(l[k][i]));
            x[r][k] = s / pt(l[k][k]);
        }
    }
    std::array::from_fn(|i| {
        std::array::from_fn(|c| (i..4).fold(ZERO, |acc, k| acc + pt(l[k][i]) * x[k][c]))
    })
}

/// The closed-loop quantities over an offset box Y (or a point): the next state with its
/// Jacobian, the input, the approach speed and the post-impact velocity.
pub struct Evaluation {
    /// f_g(w* + y) and D f_g.
    pub next: [Dual<I, 4>; 4],
    /// The input u = u* + K y.
    pub u: [I; 2],
    /// The state w = w* + y.
    pub w: [I; 4],
    /// v⊥ − u₂.
    pub approach: I,
    /// ṗ' (post-impact velocity).
    pub v_after: [I; 2],
}

/// Evaluates the closed loop on an offset box.
pub fn evaluate(s: &Setup, y: &[I; 4]) -> Evaluation {
    let yd: [Dual<I, 4>; 4] = std::array::from_fn(|i| Dual::variable(y[i], i));
    let w: [Dual<I, 4>; 4] = std::array::from_fn(|i| Dual::constant(s.w_star[i]) + yd[i]);
    let u: [Dual<I, 4>; 2] = std::array::from_fn(|m| {
        (0..4).fold(Dual::constant(s.u_star[m]), |acc, j| {
            acc + Dual::constant(pt(s.k[m][j])) * yd[j]
        })
    });
    let next = model::step(&w, &u, Dual::constant(s.alpha), Dual::constant(pt(1.0)));
    let wv = w.map(|x| x.v);
    let uv = u.map(|x| x.v);
    Evaluation {
        next,
        u: uv,
        w: wv,
        approach: model::approach_speed(&wv, uv[1]),
        v_after: model::impact(&wv, uv[1], s.alpha),
    }
}

fn violation(inequality: &str, lhs: I, rhs: I) -> Violation {
    let b = |x: I| {
        if x.is_empty() {
            [f64::NAN, f64::NAN]
        } else {
            [x.inf(), x.sup()]
        }
    };
    Violation {
        inequality: inequality.into(),
        lhs: b(lhs),
        rhs: b(rhs),
    }
}

/// The first condition of the claim that fails on the box, or `None` if all hold.
pub fn check_box(s: &Setup, y: &[I; 4]) -> Option<Violation> {
    let e = evaluate(s, y);
    let ok = |x: I| !x.is_empty();
    if !(ok(e.w[0]) && e.w[0].inf() > 0.0) {
        return Some(violation("x > 0", e.w[0], ZERO));
    }
    if !(ok(e.u[0]) && e.u[0].inf() > 0.0) {
        return Some(violation("u1 > 0", e.u[0], ZERO));
    }
    if !(ok(e.approach) && e.approach.sup() < 0.0) {
        return Some(violation("v_perp - u2 < 0", e.approach, ZERO));
    }
    let pl = s.plane;
    let inside = |v: I, r: [f64; 2]| ok(v) && v.inf() >= r[0] && v.sup() <= r[1];
    if !inside(e.w[0], pl.x) {
        return Some(violation(
            "x in plane",
            e.w[0],
            crate::interval::iv(pl.x[0], pl.x[1]),
        ));
    }
    if !inside(e.w[1], pl.z) {
        return Some(violation(
            "z in plane",
            e.w[1],
            crate::interval::iv(pl.z[0], pl.z[1]),
        ));
    }
    let xn = e.next[0].v;
    if !inside(xn, pl.x) {
        return Some(violation(
            "next x in plane",
            xn,
            crate::interval::iv(pl.x[0], pl.x[1]),
        ));
    }
    let zn = e.next[1].v;
    if !(ok(zn) && zn.inf() >= pl.z[0]) {
        return Some(violation("next z >= z_lo", zn, pt(pl.z[0])));
    }
    let apex = e.w[1] + e.v_after[1].max(ZERO).sqr() * pt(0.5);
    if !(ok(apex) && apex.sup() <= pl.z[1]) {
        return Some(violation("arc height <= z_hi", apex, pt(pl.z[1])));
    }
    let j: IMat<4, 4> = std::array::from_fn(|i| std::array::from_fn(|k| e.next[i].d[k]));
    let m = contraction_matrix(&transformed_jacobian(&s.l, &j), s.lambda);
    if let Err((_, d)) = cholesky_pd(&m) {
        return Some(violation(
            "lambda^2 I - G^T G > 0 (Cholesky pivot)",
            d,
            ZERO,
        ));
    }
    None
}

/// λ² I − Gᵀ G.
pub fn contraction_matrix(g: &IMat<4, 4>, lambda: f64) -> IMat<4, 4> {
    let gtg = imatrix::mul(&imatrix::transpose(g), g);
    let l2 = pt(lambda).sqr();
    std::array::from_fn(|i| {
        std::array::from_fn(|k| if i == k { l2 - gtg[i][k] } else { -gtg[i][k] })
    })
}

impl BoxTest<4> for Setup {
    fn decide(&self, b: &BoxN<4>, depth: u32) -> Decision {
        let eta = b.sides();
        let q = norm2(&eta);
        if !q.is_empty() && q.inf() > pt(self.r).sqr().sup() {
            return Decision::Leaf(LEAF_OUTSIDE);
        }
        match check_box(self, &from_eta(&self.l, &eta)) {
            None => Decision::Leaf(LEAF_CONTRACT),
            Some(v) if depth >= self.max_depth => Decision::Fail {
                violation: v,
                witness: None,
            },
            Some(_) => {
                let rel = |d: usize| b.hi[d] - b.lo[d];
                let d = (0..4)
                    .max_by(|&i, &k| rel(i).total_cmp(&rel(k)).then(k.cmp(&i)))
                    .unwrap_or(0);
                Decision::Split(d)
            }
        }
    }
}

/// The set-level conditions: L lower triangular with a positive diagonal (so P = LLᵀ ≻ 0),
/// 0 < λ < 1, r > 0, and the fixed-point residual is small: ‖f_g(w*) − w*‖²_P ≤ ((1 − λ) r)².
pub fn check_set(s: &Setup) -> Vec<Violation> {
    let mut out = Vec::new();
    let lower = (0..4).all(|i| (i + 1..4).all(|k| s.l[i][k] == 0.0));
    let diag = (0..4).all(|i| s.l[i][i] > 0.0 && s.l[i][i].is_finite());
    if !(lower && diag) {
        out.push(violation(
            "L lower triangular with positive diagonal",
            ZERO,
            ZERO,
        ));
    }
    if !(s.lambda > 0.0 && s.lambda < 1.0) {
        out.push(violation("0 < lambda < 1", pt(s.lambda), pt(1.0)));
    }
    if !(s.r > 0.0 && s.r.is_finite()) {
        out.push(violation("r > 0", pt(s.r), ZERO));
    }
    let e = evaluate(s, &[ZERO; 4]);
    let res: [I; 4] = std::array::from_fn(|i| e.next[i].v - s.w_star[i]);
    let q = norm2(&to_eta(&s.l, &res));
    let bound = ((pt(1.0) - pt(s.lambda)) * pt(s.r)).sqr();
    if q.is_empty() || bound.is_empty() || q.sup() > bound.inf() {
        out.push(violation(
            "|f_g(w*) - w*|_P^2 <= ((1 - lambda) r)^2",
            q,
            bound,
        ));
    }
    out
}

/// The result of proving the claim for one radius.
#[derive(Clone, Debug)]
pub struct RadiusProof {
    /// The radius.
    pub r: f64,
    /// The cover (None if a set-level condition failed first).
    pub tree: Option<Tree<4>>,
    /// Set-level failures.
    pub set_failures: Vec<Violation>,
}

impl RadiusProof {
    /// Whether the claim holds for this radius.
    pub fn certified(&self) -> bool {
        self.set_failures.is_empty() && self.tree.as_ref().is_some_and(|t| t.certified())
    }
}

/// The root box [−r, r]⁴ of the η cover.
pub fn root(r: f64) -> BoxN<4> {
    BoxN {
        lo: [-r; 4],
        hi: [r; 4],
    }
}

/// Proves the claim for radius `s.r`, under a leaf budget.
pub fn prove_radius(s: &Setup, max_leaves: u64) -> RadiusProof {
    let set_failures = check_set(s);
    let tree = set_failures.is_empty().then(|| {
        let budget = Budget {
            max_depth: s.max_depth,
            max_leaves,
            stop_at_first_failure: false,
        };
        subdivision::build(s, root(s.r), budget)
    });
    RadiusProof {
        r: s.r,
        tree,
        set_failures,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interval::iv;
    use crate::puck::task::{u_star, w_star, UStar};
    use proptest::prelude::*;

    /// A diagonal setup around the example task with the gain K = 0 replaced by a small law.
    fn setup(r: f64) -> Setup {
        let (alpha, x, h) = (pt(0.7), pt(11.0), pt(31.0));
        Setup {
            alpha,
            w_star: w_star(x, h),
            u_star: u_star(alpha, h, UStar::Derived),
            k: [[0.0, -0.25, 0.09, -0.8], [0.0, -0.15, 0.05, 0.18]],
            l: [
                [1.0, 0.0, 0.0, 0.0],
                [0.5, 2.0, 0.0, 0.0],
                [0.1, -0.3, 1.5, 0.0],
                [0.0, 0.2, 0.1, 1.2],
            ],
            lambda: 0.99,
            r,
            plane: Plane {
                x: [0.0, 22.0],
                z: [-15.5, 46.5],
            },
            max_depth: 40,
        }
    }

    #[test]
    fn eta_coordinates_round_trip() {
        let s = setup(1.0);
        let y = [pt(0.3), pt(-0.2), pt(0.7), pt(1.1)];
        let back = from_eta(&s.l, &to_eta(&s.l, &y));
        for i in 0..4 {
            assert!(back[i].contains(y[i].inf()) && back[i].wid() < 1e-12);
        }
    }

    #[test]
    fn the_transformed_jacobian_is_u_j_u_inverse() {
        let s = setup(1.0);
        let j: IMat<4, 4> =
            std::array::from_fn(|i| std::array::from_fn(|k| pt((i * 4 + k) as f64 * 0.1 - 0.5)));
        let g = transformed_jacobian(&s.l, &j);
        let u = nalgebra::Matrix4::from_fn(|i, k| s.l[k][i]);
        let jm = nalgebra::Matrix4::from_fn(|i, k| j[i][k].mid());
        let want = u * jm * u.try_inverse().unwrap();
        for i in 0..4 {
            for k in 0..4 {
                assert!((g[i][k].mid() - want[(i, k)]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn a_box_far_outside_the_plane_fails_with_a_named_condition() {
        let s = setup(1.0);
        let y = [iv(20.0, 21.0), ZERO, ZERO, ZERO];
        let v = check_box(&s, &y).unwrap();
        assert_eq!(v.inequality, "x in plane");
    }

    proptest! {
        /// The interval evaluation over a box contains the f64 evaluation (value and Jacobian)
        /// at a point of the box.
        #[test]
        fn box_evaluation_encloses_points(
            c in prop::array::uniform4(-0.05f64..0.05), w in 1e-6f64..0.02,
            t in prop::array::uniform4(0.0f64..1.0),
        ) {
            let s = setup(1.0);
            let y: [I; 4] = std::array::from_fn(|i| iv(c[i], c[i] + w));
            let e = evaluate(&s, &y);
            let p: [f64; 4] = std::array::from_fn(|i| (c[i] + t[i] * w).min(c[i] + w));
            let ep = evaluate(&s, &p.map(pt));
            for i in 0..4 {
                prop_assert!(ep.next[i].v.subset(e.next[i].v));
                for k in 0..4 {
                    prop_assert!(ep.next[i].d[k].subset(e.next[i].d[k]));
                }
            }
        }
    }
}
