//! The relaxation-oscillator juggler (Swanson–Burridge–Koditschek, sections 2.2–3): closed forms
//! in normalized units γ = 1, ρ̇0 = 1, so the table period is T = 2 (scaling lemma:
//! `proofs/scaling.md`).
//!
//! The table flies as a lossless bouncing ball: ρ(τ) = τ − τ²/2, ρ̇(τ) = 1 − τ for τ ∈ [0, 2)
//! (eq. 5). The ball is sampled at table launch, b̄ = (β̄, β̄̇), written here (`h`, `v`).
//! Every formula below is derived again in `proofs/oscillator-model.md` from flight (eq. 1) and
//! restitution (eq. 2–3) and is checked against the event-driven simulation in
//! `crate::oscillator::simulate` by property tests. Where the paper's printed formula differs,
//! the difference is recorded in `proofs/paper-errata.md`.

use crate::real::Real;

/// The table period T = 2ρ̇0/γ in normalized units.
pub const PERIOD: f64 = 2.0;

/// Time to collision τc = β̄ / (1 − β̄̇) (eq. 6), for a ball with β̄̇ < 1.
pub fn time_to_collision<R: Real>(h: R, v: R) -> R {
    h / (R::cst(1.0) - v)
}

/// The sampled height of a ball that meets the table after τ with sampled velocity v:
/// β̄ = τ (1 − v), the inverse of eq. 6 (the impact chart, `proofs/charts.md`).
pub fn height_from_collision_time<R: Real>(tau: R, v: R) -> R {
    tau * (R::cst(1.0) - v)
}

/// The guard of β1 (eq. 7): g(b̄) = β̄/2 + β̄̇ − 1; b̄ ∈ β1 ⇔ b̄ ∈ 𝒜 and g(b̄) < 0.
pub fn impact_guard<R: Real>(h: R, v: R) -> R {
    h * R::cst(0.5) + v - R::cst(1.0)
}

/// Total energy E(b̄) = β̄ + β̄̇²/2 (eq. 14).
pub fn energy<R: Real>(h: R, v: R) -> R {
    h + v.sqr() * R::cst(0.5)
}

/// The impact branch f̄1 of the return map (eq. 10, with the sign the paper drops in eq. 41):
/// f̄1(b̄) = −α A_T b̄ + (α T, −(1 − α)), i.e.
/// β̄' = α (2 (1 − β̄̇) − β̄),  β̄̇' = −α β̄̇ − (1 − α).
pub fn impact_map<R: Real>(h: R, v: R, alpha: R) -> (R, R) {
    let one = R::cst(1.0);
    let h1 = alpha * (R::cst(2.0) * (one - v) - h);
    let v1 = -(alpha * v) - (one - alpha);
    (h1, v1)
}

/// f̄1 in the impact chart: β̄' = α (1 − v)(2 − τ) (the gap opened by the relative rebound
/// velocity α(1 − v) during the rest of the period), β̄̇' = −α v − (1 − α).
pub fn impact_map_from_collision_time<R: Real>(tau: R, v: R, alpha: R) -> (R, R) {
    let one = R::cst(1.0);
    let h1 = alpha * (one - v) * (R::cst(2.0) - tau);
    let v1 = -(alpha * v) - (one - alpha);
    (h1, v1)
}

/// The flight branch f̄2 = F^T (eq. 12 with eq. 1): β̄' = β̄ + 2β̄̇ − 2, β̄̇' = β̄̇ − 2.
pub fn flight_map<R: Real>(h: R, v: R) -> (R, R) {
    (h + R::cst(2.0) * v - R::cst(2.0), v - R::cst(2.0))
}

/// The post-impact energy lemma: E(f̄1(b̄)) = ½ (1 + α − α β̄̇)² − α β̄.
pub fn post_impact_energy<R: Real>(h: R, v: R, alpha: R) -> R {
    let c = R::cst(1.0) + alpha - alpha * v;
    c.sqr() * R::cst(0.5) - alpha * h
}

/// The energy change at impact ΔE = E∘f̄1 − E on β1 (eq. 16), in the form
/// (1 + α) [ (1 + α)/2 − β̄ − β̄̇ (α + (1 − α) β̄̇ / 2) ],
/// which stays bounded above on unbounded boxes with β̄̇ → −∞.
pub fn energy_loss<R: Real>(h: R, v: R, alpha: R) -> R {
    let one = R::cst(1.0);
    let half = R::cst(0.5);
    let inner = (one + alpha) * half - h - v * (alpha + (one - alpha) * v * half);
    (one + alpha) * inner
}

/// H(β̄̇) = E∘f̄1 + α E = ½ [(1 + α − α β̄̇)² + α β̄̇²]: ΔE + (1 + α) E depends on the velocity only.
pub fn impact_velocity_potential<R: Real>(v: R, alpha: R) -> R {
    let c = R::cst(1.0) + alpha - alpha * v;
    (c.sqr() + alpha * v.sqr()) * R::cst(0.5)
}

/// dH/dβ̄̇ = α (1 + α)(β̄̇ − 1) ≤ 0 for β̄̇ ≤ 1.
pub fn impact_velocity_potential_slope<R: Real>(v: R, alpha: R) -> R {
    alpha * (R::cst(1.0) + alpha) * (v - R::cst(1.0))
}

/// d/dβ̄̇ ΔE(0, β̄̇) = −(1 + α)(α + (1 − α) β̄̇): the slope of the energy change along 𝒜's edge.
pub fn edge_energy_loss_slope<R: Real>(v: R, alpha: R) -> R {
    let one = R::cst(1.0);
    -((one + alpha) * (alpha + (one - alpha) * v))
}

/// E_c = E_max + ΔE_max = (1 + α)/(1 − α)² (section 4.1): R = {b̄ ∈ 𝒜 : E(b̄) ≤ E_c}.
pub fn energy_cap<R: Real>(alpha: R) -> R {
    let one = R::cst(1.0);
    (one + alpha) / (one - alpha).sqr()
}

/// E_max = ½ ((1 + α)/(1 − α))² (eq. 34): the largest energy of a state that gains energy.
pub fn max_sustainable_energy<R: Real>(alpha: R) -> R {
    let one = R::cst(1.0);
    ((one + alpha) / (one - alpha)).sqr() * R::cst(0.5)
}

/// ΔE_max = ½ (1 + α)/(1 − α) (eq. 37), attained at b̄ = (0, −α/(1 − α)).
pub fn max_energy_gain<R: Real>(alpha: R) -> R {
    let one = R::cst(1.0);
    (one + alpha) / (one - alpha) * R::cst(0.5)
}

/// The velocity of the corner ∂R ∩ {β̄ = 0} of β1 ∖ R: β̄̇ = −√(2 E_c) (eq. 39).
pub fn corner_velocity<R: Real>(alpha: R) -> R {
    -(R::cst(2.0) * energy_cap(alpha)).sqrt()
}

/// ΔE_sup = sup of ΔE on β1 ∖ R, approached at the corner (0, −√(2E_c)):
/// ΔE_sup = −(1 + α)/(1 − α) · [ (1 + α)²/2 − α √(2(1 + α)) ] < 0.
/// (The paper's appendix A.3 prints a different value: `paper_energy_loss_bound`.)
pub fn energy_loss_sup<R: Real>(alpha: R) -> R {
    let one = R::cst(1.0);
    let s = (R::cst(2.0) * (one + alpha)).sqrt();
    -((one + alpha) / (one - alpha) * ((one + alpha).sqr() * R::cst(0.5) - alpha * s))
}

/// The paper's ΔE_sup as printed in appendix A.3 (normalized):
/// [ −(1 + α)/(1 − α) + 1 + α − √(2(1 + α)) α/(1 − α) ] (1 + α). It is below the true supremum.
pub fn paper_energy_loss_bound<R: Real>(alpha: R) -> R {
    let one = R::cst(1.0);
    let s = (R::cst(2.0) * (one + alpha)).sqrt();
    (-((one + alpha) / (one - alpha)) + one + alpha - s * alpha / (one - alpha)) * (one + alpha)
}

/// The period-one fixed point e1 = (4α/(1 + α)², −(1 − α)/(1 + α)) of f̄1 (section 3.3).
pub fn fixed_point<R: Real>(alpha: R) -> (R, R) {
    let one = R::cst(1.0);
    let h = R::cst(4.0) * alpha / (one + alpha).sqr();
    let v = -((one - alpha) / (one + alpha));
    (h, v)
}

/// The subharmonic orbit e_K (section 3.5, eq. 17), as the sampled state of the period in which
/// its one impact happens: the table meets the ball at τc = 1 − K(1 − α)/(1 + α) moving up at
/// ρ̇ = K(1 − α)/(1 + α); the ball arrives at −K and leaves at +K, so it is back after K periods.
/// Returns (β̄, β̄̇) = (τc (1 + K − τc), τc − K). It exists when 0 ≤ τc < 2, i.e. K ≤ (1+α)/(1−α).
pub fn subharmonic_impact_state<R: Real>(k: u32, alpha: R) -> (R, R) {
    let one = R::cst(1.0);
    let kk = R::cst(f64::from(k));
    let tau = one - kk * (one - alpha) / (one + alpha);
    (tau * (one + kk - tau), tau - kk)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_point_is_fixed() {
        for &a in &[0.0, 0.1, 0.25, 0.33, 0.6, 0.9] {
            let (h, v) = fixed_point(a);
            let (h1, v1) = impact_map(h, v, a);
            assert!((h1 - h).abs() < 1e-12 && (v1 - v).abs() < 1e-12, "α = {a}");
            assert!(impact_guard(h, v) < 0.0);
        }
    }

    #[test]
    fn energy_loss_is_energy_difference() {
        for &(h, v, a) in &[(0.3, -1.2, 0.2), (1.0, 0.4, 0.7), (0.0, -3.0, 0.0)] {
            let (h1, v1) = impact_map(h, v, a);
            let direct = energy(h1, v1) - energy(h, v);
            assert!((energy_loss(h, v, a) - direct).abs() < 1e-12);
            assert!((post_impact_energy(h, v, a) - energy(h1, v1)).abs() < 1e-12);
            let pot = impact_velocity_potential(v, a) - (1.0 + a) * energy(h, v);
            assert!((pot - direct).abs() < 1e-12);
        }
    }

    #[test]
    fn supremum_is_the_corner_value() {
        for &a in &[0.0, 0.2, 1.0 / 3.0, 0.8] {
            let v1 = corner_velocity(a);
            assert!((energy(0.0, v1) - energy_cap(a)).abs() < 1e-12);
            assert!((energy_loss(0.0, v1, a) - energy_loss_sup(a)).abs() < 1e-12);
            assert!(energy_loss_sup(a) < 0.0);
        }
        assert!((energy_loss_sup(0.0) + 0.5).abs() < 1e-15);
        assert!(paper_energy_loss_bound(0.25) < energy_loss_sup(0.25));
    }

    #[test]
    fn energy_cap_is_max_energy_plus_max_gain() {
        for &a in &[0.0, 0.3, 0.7] {
            let s = max_sustainable_energy(a) + max_energy_gain(a);
            assert!((s - energy_cap(a)).abs() < 1e-12);
            let vmax = -a / (1.0 - a);
            assert!((energy_loss(0.0, vmax, a) - max_energy_gain(a)).abs() < 1e-12);
        }
    }

    #[test]
    fn subharmonic_closes_after_k_periods() {
        let a = 0.4;
        let (h, v) = subharmonic_impact_state(2, a);
        let (h1, v1) = impact_map(h, v, a);
        assert!(impact_guard(h1, v1) > 0.0, "the flight state is in β2");
        let (h2, v2) = flight_map(h1, v1);
        assert!((h2 - h).abs() < 1e-12 && (v2 - v).abs() < 1e-12);
    }
}
