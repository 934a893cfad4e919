//! Claim `energy-loss` (Proposition 1's first half; appendix A.3): for every α of the tile and
//! every state b̄ ∈ β1 ∖ R,
//!
//!   ΔE(b̄) = E(f̄1(b̄)) − E(b̄) ≤ B(α),
//!
//! where B is ΔE_sup(α) = −(1 + α)/(1 − α)·[(1 + α)²/2 − α√(2(1 + α))] (the true supremum, not
//! attained: `proofs/energy-loss.md`), the paper's printed value, or a user constant.
//!
//! The domain β1 ∖ R is unbounded; it is covered in the impact chart (τ, β̄̇) ∈ [0, 2] × [−∞, 1],
//! where β1 is the whole chart and R is cut out by E > E_c. Leaves are proved by
//! - `o`: E ≤ E_c on the whole box (the box lies in R, outside the domain);
//! - `b`: an interval upper bound of ΔE below B, using both ΔE = k(β̄̇) − (1 + α) β̄ with β̄ ≥ 0 and
//!   ΔE = H(β̄̇) − (1 + α) E with E > E_c;
//! - `m`: the monotonicity argument at the maximiser, with k(β̄̇) = ΔE(0, β̄̇) and
//!   H(β̄̇) = ΔE + (1 + α) E: below the corner velocity v1 = −√(2E_c(α)) a point is bounded by
//!   ΔE ≤ k(β̄̇) ≤ k(v1) if k' ≥ 0 between them, above it by ΔE < H(β̄̇) − (1 + α)E_c ≤ H(v1) −
//!   (1 + α)E_c if H' ≤ 0 between them, and both end values are ΔE_sup(α).

use super::{bounds, split_or_fail, Claim, ClaimName, Limits, TileConstants, TileProof};
use crate::alpha::AlphaTile;
use crate::boxes::Box2;
use crate::interval::{
    certainly_le, certainly_lt, certainly_nonneg, certainly_nonpos, iv, pt, I, ONE,
};
use crate::oscillator::charts::Chart;
use crate::oscillator::model;
use crate::subdivision::{
    BoxTest, Decision, Violation, Witness, LEAF_BOUND, LEAF_MONOTONE, LEAF_OUTSIDE,
};
use serde_json::json;

/// The bound B(α) the energy change is compared with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EnergyLossBound {
    /// The true supremum ΔE_sup(α).
    Supremum,
    /// The paper's printed ΔE_sup (appendix A.3), which is too small.
    Paper,
    /// A user-supplied constant (normalized units).
    Value(f64),
}

impl EnergyLossBound {
    /// B over the tile.
    pub fn eval(self, alpha: I) -> I {
        match self {
            EnergyLossBound::Supremum => model::energy_loss_sup(alpha),
            EnergyLossBound::Paper => model::paper_energy_loss_bound(alpha),
            EnergyLossBound::Value(x) => pt(x),
        }
    }

    /// The symbol used in inequalities.
    pub fn symbol(self) -> String {
        match self {
            EnergyLossBound::Supremum => "ΔE_sup(α)".into(),
            EnergyLossBound::Paper => "ΔE_sup,paper(α)".into(),
            EnergyLossBound::Value(x) => format!("{x}"),
        }
    }
}

/// The energy-loss claim with its bound.
pub struct EnergyLoss {
    /// The bound B(α).
    pub bound: EnergyLossBound,
}

impl Claim for EnergyLoss {
    fn name(&self) -> ClaimName {
        ClaimName::EnergyLoss
    }

    fn statement(&self) -> String {
        format!(
            "every state of beta1 outside R loses energy at its impact: for all alpha in the tile \
             and all b in beta1 \\ R, dE(b) = E(f1(b)) - E(b) <= {} (ΔE(b̄) ≤ {} on β1 ∖ R)",
            self.bound.symbol(),
            self.bound.symbol()
        )
    }

    fn settings(&self) -> serde_json::Value {
        match self.bound {
            EnergyLossBound::Supremum => json!({"bound": {"kind": "supremum"}}),
            EnergyLossBound::Paper => json!({"bound": {"kind": "paper"}}),
            EnergyLossBound::Value(x) => json!({"bound": {"kind": "value", "value": x}}),
        }
    }

    /// Besides the cover, a certified tile needs B(α) < 0 for every α of it: a bound that is
    /// not negative proves no loss of energy (the paper's bound is 0 at α = 0).
    fn prove_tile(&self, tile: AlphaTile, limits: Limits) -> TileProof {
        let bound = self.bound.eval(tile.interval());
        let mut tile_failures = Vec::new();
        if bound.is_empty() || bound.sup() >= 0.0 {
            tile_failures.push(Violation {
                inequality: format!("{} < 0", self.bound.symbol()),
                lhs: bounds(bound),
                rhs: [0.0, 0.0],
            });
        }
        TileProof {
            covers: super::prove_covers(
                &[(Chart::Impact, Chart::Impact.full_box())],
                tile,
                limits,
                |_, t| EnergyLossTest::new(t, self.bound, limits),
            ),
            parameters: None,
            tile_failures,
            refuted: false,
        }
    }
}

/// The per-box test of `energy-loss` in the impact chart.
#[derive(Clone)]
pub struct EnergyLossTest {
    tile: AlphaTile,
    k: TileConstants,
    bound: EnergyLossBound,
    bound_value: I,
    limits: Limits,
}

impl EnergyLossTest {
    /// The test for one tile.
    pub fn new(tile: AlphaTile, bound: EnergyLossBound, limits: Limits) -> Self {
        let k = TileConstants::new(tile);
        EnergyLossTest {
            tile,
            k,
            bound,
            bound_value: bound.eval(k.alpha),
            limits,
        }
    }

    /// An upper bound of ΔE over the part of the box in β1 ∖ R.
    fn energy_loss_upper(&self, tau: I, v: I) -> (f64, I) {
        let a = self.k.alpha;
        let h = model::height_from_collision_time(tau, v);
        let e = model::energy(h, v);
        let direct = model::energy_loss(h, v, a);
        // On the domain E > E_c, so (1 + α) E ≥ (1 + α) max(E, E_c).
        let e_floor = pt(e.inf().max(self.k.energy_cap.inf()));
        let via_potential = model::impact_velocity_potential(v, a) - (ONE + a) * e_floor;
        // An empty enclosure (an undefined operation) proves nothing: its bound is +∞.
        let sup = |x: I| if x.is_empty() { f64::INFINITY } else { x.sup() };
        let upper = sup(direct).min(sup(via_potential));
        (upper, direct)
    }

    /// The monotonicity argument at the maximiser (module doc). With C = the enclosure of the
    /// corner velocity v1(α) over the tile and [v_lo, v_hi] the box's β̄̇ side: a point with
    /// β̄̇ ≤ v1(α) is bounded along the edge β̄ = 0, which needs k' ≥ 0 on [v_lo, sup C]; a point
    /// with β̄̇ ≥ v1(α) is bounded along ∂R, which needs H' ≤ 0 on [inf C, v_hi]. Both bounds end
    /// at the corner value ΔE_sup(α).
    fn monotone_at_maximiser(&self, v: I) -> bool {
        let a = self.k.alpha;
        let corner = self.k.corner_velocity;
        if corner.is_empty() || v.is_empty() {
            return false;
        }
        let sup_below_bound = match self.bound {
            EnergyLossBound::Supremum => true,
            _ => certainly_le(self.k.energy_loss_sup, self.bound_value),
        };
        let edge_route = v.inf() > corner.sup()
            || certainly_nonneg(model::edge_energy_loss_slope(iv(v.inf(), corner.sup()), a));
        let boundary_route = v.sup() < corner.inf()
            || certainly_nonpos(model::impact_velocity_potential_slope(
                iv(corner.inf(), v.sup()),
                a,
            ));
        sup_below_bound && edge_route && boundary_route
    }

    /// A certified counterexample at the centre of the box and the tile's midpoint.
    fn witness(&self, b: &Box2) -> Option<Witness> {
        let [tc, vc] = b.centre();
        let alpha = self.tile.mid();
        let a = pt(alpha);
        let (tau, v) = (pt(tc), pt(vc));
        if !(tc < model::PERIOD && vc < 1.0) {
            return None;
        }
        let h = model::height_from_collision_time(tau, v);
        let outside_r = certainly_lt(model::energy_cap(a), model::energy(h, v));
        let de = model::energy_loss(h, v, a);
        let bound = self.bound.eval(a);
        (outside_r && certainly_lt(bound, de)).then(|| Witness {
            point: [tc, vc],
            alpha,
            violation: self.violation(de, bound),
        })
    }

    fn violation(&self, lhs: I, rhs: I) -> Violation {
        Violation {
            inequality: format!("ΔE(b̄) ≤ {}", self.bound.symbol()),
            lhs: bounds(lhs),
            rhs: bounds(rhs),
        }
    }
}

impl BoxTest for EnergyLossTest {
    fn decide(&self, b: &Box2, depth: u32) -> Decision {
        let [tau, v] = b.sides();
        let h = model::height_from_collision_time(tau, v);
        let e = model::energy(h, v);
        if certainly_le(e, self.k.energy_cap) {
            return Decision::Leaf(LEAF_OUTSIDE);
        }
        let (upper, direct) = self.energy_loss_upper(tau, v);
        if !self.bound_value.is_empty() && upper <= self.bound_value.inf() {
            return Decision::Leaf(LEAF_BOUND);
        }
        // The argument is valid on any box; the prover keeps it to small boxes (τ side ≤ 1/2,
        // β̄̇ side ≤ max(1/2, |β̄̇|/8)), so that the cover shows where plain bounds suffice and
        // where the supremum is approached.
        let small = crate::interval::width(tau) <= 0.5
            && crate::interval::width(v) <= f64::max(0.5, v.mig() / 8.0);
        if small && self.monotone_at_maximiser(v) {
            return Decision::Leaf(LEAF_MONOTONE);
        }
        split_or_fail(
            b,
            depth,
            self.limits,
            [2.0, 1.0],
            || Violation {
                lhs: [direct.inf(), upper],
                ..self.violation(direct, self.bound_value)
            },
            || self.witness(b),
        )
    }
}

/// Consequences of the claim for the time to enter R (eq. 26), in normalized units: an orbit
/// starting at energy E0 > E_c enters R after at most n = ⌈(E0 − E_c)/|B|⌉ impacts and within
/// t_R = 2√(2 E0) · n.
pub fn impacts_to_enter_r(e0: f64, energy_cap: I, bound: I) -> Option<(u64, f64)> {
    if bound.is_empty() || energy_cap.is_empty() || bound.sup() >= 0.0 {
        return None;
    }
    let excess = pt(e0) - energy_cap;
    if excess.sup() <= 0.0 {
        return Some((0, 0.0));
    }
    let n = (excess / (-bound)).sup().ceil();
    let t = (crate::interval::TWO * (crate::interval::TWO * pt(e0)).sqrt() * pt(n)).sup();
    Some((n as u64, t))
}
