//! Claim `invariance` (Proposition 1's second half, section 4.2): f̄(R) ⊆ R for every α of the
//! tile, where R = {b̄ ∈ 𝒜 : E(b̄) ≤ E_c(α)}.
//!
//! The map is discontinuous on ∂β2, so the proof runs in charts whose faces are the guards
//! (`crate::oscillator::charts`): no box ever meets both branches.
//! - impact chart (β1, f̄ = f̄1): a box is `o` if E > E_c on all of it, and `b` if both
//!   β̄' = α (1 − β̄̇)(2 − τ) ≥ 0 (the image is in 𝒜) and E(f̄1(b̄)) ≤ E_c(α), bounding the image
//!   energy by ½(1 + α − αβ̄̇)² − αβ̄ and by H(β̄̇) − αE with E ≥ inf E on the box;
//! - flight and rising charts (β2, f̄ = f̄2 = F^T): one leaf `f` each: flight conserves energy
//!   (E∘F^T = E, eq. 15) and the image height is σ ≥ 0 (flight chart) or β̄ + 2(β̄̇ − 1) ≥ 0
//!   (rising chart, β̄̇ ≥ 1), so f̄2 maps R ∩ β2 into R.

use super::{bounds, split_or_fail, Claim, ClaimName, Limits, TileConstants, TileProof};
use crate::alpha::AlphaTile;
use crate::boxes::Box2;
use crate::interval::{certainly_le, certainly_lt, certainly_nonneg, certainly_nonpos, pt, I};
use crate::oscillator::charts::Chart;
use crate::oscillator::model;
use crate::subdivision::{
    BoxTest, Decision, Violation, Witness, LEAF_BOUND, LEAF_FLIGHT, LEAF_OUTSIDE,
};
use serde_json::json;

/// The invariance claim.
pub struct Invariance;

impl Claim for Invariance {
    fn name(&self) -> ClaimName {
        ClaimName::Invariance
    }

    fn statement(&self) -> String {
        "R is invariant: for all alpha in the tile, f(R) is contained in R, where \
         R = {b in A : E(b) <= E_c(alpha)}, E_c = (1+alpha)/(1-alpha)^2 (f̄(R) ⊆ R)"
            .into()
    }

    fn settings(&self) -> serde_json::Value {
        json!({})
    }

    fn prove_tile(&self, tile: AlphaTile, limits: Limits) -> TileProof {
        let roots = [Chart::Impact, Chart::Flight, Chart::Rising].map(|c| (c, c.full_box()));
        TileProof {
            covers: super::prove_covers(&roots, tile, limits, |chart, t| ChartTest {
                chart,
                test: InvarianceTest {
                    tile: t,
                    k: TileConstants::new(t),
                    limits,
                },
            }),
            parameters: None,
            tile_failures: Vec::new(),
            refuted: false,
        }
    }
}

/// An enclosure of E(f̄1(b̄)) over an impact-chart box: the intersection of ½(1 + α − αv)² − αβ̄
/// and H(v) − α·max(inf E, 0), both valid at every point of the box.
pub fn image_energy(tau: I, v: I, alpha: I) -> I {
    let h = model::height_from_collision_time(tau, v);
    let direct = model::post_impact_energy(h, v, alpha);
    let e = model::energy(h, v);
    let via_potential = model::impact_velocity_potential(v, alpha) - alpha * pt(e.inf().max(0.0));
    direct.intersection(via_potential)
}

/// Whether E(f̄1(b̄)) ≤ E_c(α) for every α of the tile and every point b̄ of the impact-chart box
/// that lies in R(α). Two sufficient tests: sup E∘f̄1 ≤ inf E_c; or, writing
/// E∘f̄1 − E_c = ΔE + (E − E_c) with E − E_c ≤ min(0, sup E − inf E_c) on R,
/// sup ΔE + min(0, sup E − inf E_c) ≤ 0 (this keeps the α-dependence of E_c out of the
/// comparison near ∂R, where ΔE ≤ ΔE_sup < 0 gives the slack).
pub fn image_stays_in_r(tau: I, v: I, k: &TileConstants) -> bool {
    if certainly_le(image_energy(tau, v, k.alpha), k.energy_cap) {
        return true;
    }
    let h = model::height_from_collision_time(tau, v);
    let e = model::energy(h, v) - k.energy_cap;
    if e.is_empty() {
        return false;
    }
    let excess = pt(e.sup().min(0.0));
    certainly_nonpos(model::energy_loss(h, v, k.alpha) + excess)
}

struct InvarianceTest {
    tile: AlphaTile,
    k: TileConstants,
    limits: Limits,
}

struct ChartTest {
    chart: Chart,
    test: InvarianceTest,
}

impl InvarianceTest {
    /// An enclosure of E(f̄1(b̄)) on the part of an impact-chart box that lies in R.
    fn image_energy(&self, tau: I, v: I) -> I {
        image_energy(tau, v, self.k.alpha)
    }

    fn violation(&self, lhs: I, rhs: I) -> Violation {
        Violation {
            inequality: "E(f̄(b̄)) ≤ E_c(α)".into(),
            lhs: bounds(lhs),
            rhs: bounds(rhs),
        }
    }

    fn witness(&self, b: &Box2) -> Option<Witness> {
        let [tc, vc] = b.centre();
        if !(tc < model::PERIOD && vc < 1.0) {
            return None;
        }
        let alpha = self.tile.mid();
        let a = pt(alpha);
        let (tau, v) = (pt(tc), pt(vc));
        let h = model::height_from_collision_time(tau, v);
        let cap = model::energy_cap(a);
        let in_r = certainly_le(model::energy(h, v), cap);
        let e1 = model::post_impact_energy(h, v, a);
        (in_r && certainly_lt(cap, e1)).then(|| Witness {
            point: [tc, vc],
            alpha,
            violation: self.violation(e1, cap),
        })
    }

    fn decide_impact(&self, b: &Box2, depth: u32) -> Decision {
        let [tau, v] = b.sides();
        let a = self.k.alpha;
        let h = model::height_from_collision_time(tau, v);
        if certainly_lt(self.k.energy_cap, model::energy(h, v)) {
            return Decision::Leaf(LEAF_OUTSIDE);
        }
        let (h1, _) = model::impact_map_from_collision_time(tau, v, a);
        let e1 = self.image_energy(tau, v);
        if certainly_nonneg(h1) && image_stays_in_r(tau, v, &self.k) {
            return Decision::Leaf(LEAF_BOUND);
        }
        split_or_fail(
            b,
            depth,
            self.limits,
            [2.0, 1.0],
            || self.violation(e1, self.k.energy_cap),
            || self.witness(b),
        )
    }
}

impl BoxTest for ChartTest {
    fn decide(&self, b: &Box2, depth: u32) -> Decision {
        match self.chart {
            Chart::Impact => self.test.decide_impact(b, depth),
            Chart::Flight | Chart::Rising => Decision::Leaf(LEAF_FLIGHT),
            Chart::Sampled => Decision::Fail {
                violation: Violation {
                    inequality: "invariance is proved in the impact, flight and rising charts"
                        .into(),
                    lhs: [b.lo[0], b.hi[0]],
                    rhs: [b.lo[1], b.hi[1]],
                },
                witness: None,
            },
        }
    }
}
