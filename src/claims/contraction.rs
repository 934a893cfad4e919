//! Claim `contraction` (section 4.3, with our own 𝒦): for every α of the tile the set
//!
//!   𝒦(α) = {b̄ ∈ 𝒜 : ‖b̄ − e1(α)‖_c ≤ ρ},  ‖(x, y)‖_c = max(|x|, c|y|),
//!
//! satisfies 𝒦 ⊆ β1 ∩ R, f̄(𝒦) ⊆ 𝒦, and ‖f̄(x) − f̄(y)‖_c ≤ λ ‖x − y‖_c on 𝒦 with λ < 1.
//!
//! On β1 the return map is affine, f̄1(b̄) = e1 + M (b̄ − e1) with M = −α A_T (eq. 10), so
//! λ = ‖M‖_c = α (1 + 2/c) (the weighted row sums of M) and the image of a point at offset z is at
//! offset M z. The weight c = 1 + 4α/(1 − α) (from the tile's upper end) makes λ < 1 for every
//! α < 1, and ρ is chosen by the prover as large as the containment in β1 ∩ R allows.
//! `proofs/contraction.md` has the derivation.
//!
//! The hull of 𝒦(α) over the tile is covered by boxes in sampled coordinates; a leaf is `o` if no
//! point of it is in any 𝒦(α), and `c` if it lies in β1 ∩ R (guard and energy tests) and the
//! offsets of its points in 𝒦 map into the ball of radius ρ with image height ≥ 0.

use super::{bounds, split_or_fail, Claim, ClaimName, Limits, TileConstants, TileProof};
use crate::alpha::AlphaTile;
use crate::boxes::Box2;
use crate::interval::{certainly_le, certainly_lt, certainly_nonneg, iv, pt, I, ONE, TWO};
use crate::oscillator::charts::Chart;
use crate::oscillator::model;
use crate::subdivision::{BoxTest, Decision, Violation, LEAF_CONTRACT, LEAF_OUTSIDE};
use serde_json::json;

/// The contraction claim.
pub struct Contraction;

/// The shape of 𝒦 on one tile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KSet {
    /// Weight c of the norm ‖(x, y)‖_c = max(|x|, c|y|).
    pub weight: f64,
    /// Radius ρ.
    pub radius: f64,
}

impl KSet {
    /// The weight used on a tile: c = 1 + 4α/(1 − α) at the tile's upper end, rounded to a
    /// short decimal (any c > 2α/(1 − α) gives λ < 1).
    pub fn weight_for(tile: AlphaTile) -> f64 {
        let a = tile.hi;
        let c = 1.0 + 4.0 * a / (1.0 - a);
        (c * 1024.0).ceil() / 1024.0
    }

    /// λ = α (1 + 2/c) over the tile.
    pub fn lambda(&self, alpha: I) -> I {
        alpha * (ONE + TWO / pt(self.weight))
    }

    /// The largest ρ (in floating point) for which 𝒦(α) ⊆ β1 ∩ R at one α.
    fn radius_limit(alpha: f64, c: f64) -> f64 {
        let (h, v) = model::fixed_point(alpha);
        let guard = (1.0 - v - 0.5 * h) / (0.5 + 1.0 / c);
        let ec = model::energy_cap(alpha);
        // h + ρ + (|v| + ρ/c)²/2 = E_c, a quadratic in ρ.
        let qa = 0.5 / (c * c);
        let qb = 1.0 + v.abs() / c;
        let qc = h + 0.5 * v * v - ec;
        let energy = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        guard.min(energy)
    }

    /// A first guess of ρ for the tile: 90 % of the limit at both ends, rounded down.
    pub fn radius_guess(tile: AlphaTile, c: f64) -> f64 {
        let r = 0.9 * Self::radius_limit(tile.lo, c).min(Self::radius_limit(tile.hi, c));
        (r * 1024.0).floor() / 1024.0
    }

    /// The hull over the tile of 𝒦(α), clipped to 𝒜.
    pub fn hull(&self, alpha: I) -> Box2 {
        let (h, v) = model::fixed_point(alpha);
        let r = pt(self.radius);
        let rv = r / pt(self.weight);
        let hb = h + iv(-1.0, 1.0) * r;
        let vb = v + iv(-1.0, 1.0) * rv;
        Box2::new(hb.inf().max(0.0), hb.sup(), vb.inf(), vb.sup())
    }
}

impl Claim for Contraction {
    fn name(&self) -> ClaimName {
        ClaimName::Contraction
    }

    fn statement(&self) -> String {
        "K(alpha) = {b in A : max(|b1 - e1_1|, c |b2 - e1_2|) <= rho} lies in beta1 and R, \
         f(K) is contained in K, and f is a contraction on K with factor lambda < 1 in the norm \
         max(|x|, c|y|) (𝒦 ⊆ β1 ∩ R, f̄(𝒦) ⊆ 𝒦, ‖Df̄‖_c ≤ λ < 1)"
            .into()
    }

    fn settings(&self) -> serde_json::Value {
        json!({"norm": "max(|d beta|, c |d beta_dot|)"})
    }

    fn prove_tile(&self, tile: AlphaTile, limits: Limits) -> TileProof {
        let c = KSet::weight_for(tile);
        let mut radius = KSet::radius_guess(tile, c);
        let mut last = TileProof::default();
        for _ in 0..4 {
            let k = KSet { weight: c, radius };
            last = prove_with(tile, k, limits);
            if last.certified() {
                break;
            }
            radius = (radius * 0.5 * 1024.0).floor() / 1024.0;
        }
        last
    }
}

/// Proves the contraction claim on a tile for a given 𝒦.
pub fn prove_with(tile: AlphaTile, kset: KSet, limits: Limits) -> TileProof {
    let alpha = tile.interval();
    let lambda = kset.lambda(alpha);
    let mut tile_failures = Vec::new();
    if !(kset.radius > 0.0 && !lambda.is_empty() && lambda.sup() < 1.0) {
        tile_failures.push(Violation {
            inequality: "λ = α(1 + 2/c) < 1 and ρ > 0".into(),
            lhs: bounds(lambda),
            rhs: [1.0, 1.0],
        });
    }
    let root = kset.hull(alpha);
    TileProof {
        covers: super::prove_covers(&[(Chart::Sampled, root)], tile, limits, |_, t| {
            ContractionTest {
                k: TileConstants::new(t),
                kset,
                fixed: model::fixed_point(t.interval()),
                limits,
            }
        }),
        parameters: Some(json!({
            "weight": kset.weight,
            "radius": kset.radius,
            "lambda": lambda.sup(),
        })),
        tile_failures,
        refuted: false,
    }
}

struct ContractionTest {
    k: TileConstants,
    kset: KSet,
    fixed: (I, I),
    limits: Limits,
}

impl ContractionTest {
    /// The offsets z = b̄ − e1(α) of the box's points that lie in 𝒦(α), for some α of the tile.
    fn offsets(&self, b: &Box2) -> (I, I) {
        let [h, v] = b.sides();
        let r = pt(self.kset.radius);
        let ball_h = iv(-1.0, 1.0) * r;
        let ball_v = iv(-1.0, 1.0) * (r / pt(self.kset.weight));
        (
            (h - self.fixed.0).intersection(ball_h),
            (v - self.fixed.1).intersection(ball_v),
        )
    }
}

impl BoxTest for ContractionTest {
    fn decide(&self, b: &Box2, depth: u32) -> Decision {
        let (zh, zv) = self.offsets(b);
        if zh.is_empty() || zv.is_empty() {
            return Decision::Leaf(LEAF_OUTSIDE);
        }
        let a = self.k.alpha;
        let [h, v] = b.sides();
        let guard = model::impact_guard(h, v);
        let energy = model::energy(h, v);
        // f̄1(b̄) − e1 = M z with M = −α A_T, and β̄' = −2α g(b̄) ≥ 0 on β1.
        let zh1 = -(a * (zh + TWO * zv));
        let zv1 = -(a * zv);
        let h1 = -(TWO * a * guard);
        let r = pt(self.kset.radius);
        let c = pt(self.kset.weight);
        let in_ball = certainly_le(zh1.abs(), r) && certainly_le(c * zv1.abs(), r);
        let in_beta1 = certainly_lt(guard, crate::interval::ZERO);
        let in_r = certainly_le(energy, self.k.energy_cap);
        if in_beta1 && in_r && in_ball && certainly_nonneg(h1) {
            return Decision::Leaf(LEAF_CONTRACT);
        }
        let violation = || {
            if !in_beta1 {
                Violation {
                    inequality: "g(b̄) = β̄/2 + β̄̇ − 1 < 0 (𝒦 ⊆ β1)".into(),
                    lhs: bounds(guard),
                    rhs: [0.0, 0.0],
                }
            } else if !in_r {
                Violation {
                    inequality: "E(b̄) ≤ E_c(α) (𝒦 ⊆ R)".into(),
                    lhs: bounds(energy),
                    rhs: bounds(self.k.energy_cap),
                }
            } else {
                Violation {
                    inequality: "‖f̄(b̄) − e1‖_c ≤ ρ (f̄(𝒦) ⊆ 𝒦)".into(),
                    lhs: bounds(zh1.abs().max(c * zv1.abs())),
                    rhs: bounds(r),
                }
            }
        };
        split_or_fail(b, depth, self.limits, [1.0, 1.0], violation, || None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lambda_is_below_one_for_every_restitution() {
        for &a in &[0.0, 0.2, 0.5, 0.9, 0.99] {
            let tile = AlphaTile::new(a, a).unwrap();
            let k = KSet {
                weight: KSet::weight_for(tile),
                radius: 0.1,
            };
            assert!(k.lambda(tile.interval()).sup() < 1.0, "α = {a}");
        }
    }

    #[test]
    fn the_radius_guess_is_positive() {
        for &a in &[0.0, 0.1, 0.3333, 0.9] {
            let tile = AlphaTile::new(a, a).unwrap();
            let c = KSet::weight_for(tile);
            assert!(KSet::radius_guess(tile, c) > 0.0, "α = {a}");
        }
    }
}
