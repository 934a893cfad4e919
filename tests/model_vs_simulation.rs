//! Property tests: every closed form of `impactcert::oscillator::model` against the event-driven
//! simulation of the continuous-time system (ball and table flown in gravity, collision found as
//! a root, restitution applied), and interval enclosures against high-precision point values.

use impactcert::interval::{iv, pt, I};
use impactcert::oscillator::model;
use impactcert::oscillator::simulate::{simulate_orbit, simulate_period};
use proptest::prelude::*;
use rug::Float;

/// Closed forms and simulation must agree to this absolute tolerance (the simulation bisects
/// the collision time to full precision, so the error is a few ulps times the state size).
const TOL: f64 = 1e-9;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= TOL * (1.0 + a.abs().max(b.abs()))
}

/// A state of 𝒜 together with its branch: β1 states are drawn through the impact chart so that
/// both branches are sampled evenly.
fn state_in_beta1() -> impl Strategy<Value = (f64, f64)> {
    (0.0f64..1.999, -6.0f64..0.999).prop_map(|(tau, v)| (tau * (1.0 - v), v))
}

fn state_in_beta2() -> impl Strategy<Value = (f64, f64)> {
    prop_oneof![
        (0.001f64..20.0, -6.0f64..0.999).prop_map(|(s, v)| (s + 2.0 * (1.0 - v), v)),
        (0.0f64..20.0, 1.0f64..6.0),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn impact_branch_matches_simulation((h, v) in state_in_beta1(), alpha in 0.0f64..0.99) {
        let out = simulate_period(h, v, alpha);
        let tc = out.impact_time.expect("a β1 state is hit within the period");
        prop_assert!(model::impact_guard(h, v) < 0.0);
        prop_assert!(close(tc, model::time_to_collision(h, v)), "τc {tc} vs {}", model::time_to_collision(h, v));
        let (h1, v1) = model::impact_map(h, v, alpha);
        prop_assert!(close(out.next.0, h1) && close(out.next.1, v1), "sim {:?} vs f1 ({h1}, {v1})", out.next);
        let e_sim = model::energy(out.next.0, out.next.1);
        prop_assert!(close(e_sim - model::energy(h, v), model::energy_loss(h, v, alpha)));
        prop_assert!(close(e_sim, model::post_impact_energy(h, v, alpha)));
        let potential = model::impact_velocity_potential(v, alpha) - (1.0 + alpha) * model::energy(h, v);
        prop_assert!(close(e_sim - model::energy(h, v), potential));
        prop_assert!(out.next.0 >= -TOL, "the ball ends above the table");
    }

    #[test]
    fn flight_branch_matches_simulation((h, v) in state_in_beta2(), alpha in 0.0f64..0.99) {
        let out = simulate_period(h, v, alpha);
        prop_assert_eq!(out.impact_time, None);
        let (h1, v1) = model::flight_map(h, v);
        prop_assert!(close(out.next.0, h1) && close(out.next.1, v1));
        prop_assert!(close(model::energy(h1, v1), model::energy(h, v)), "flight conserves energy");
    }

    #[test]
    fn no_state_gains_more_than_the_maximum((h, v) in state_in_beta1(), alpha in 0.0f64..0.99) {
        let out = simulate_period(h, v, alpha);
        let gain = model::energy(out.next.0, out.next.1) - model::energy(h, v);
        prop_assert!(gain <= model::max_energy_gain(alpha) + TOL);
        if gain >= 0.0 {
            prop_assert!(model::energy(h, v) <= model::max_sustainable_energy(alpha) + TOL);
        }
    }

    #[test]
    fn states_outside_r_lose_at_least_the_supremum((h, v) in state_in_beta1(), alpha in 0.0f64..0.99) {
        prop_assume!(model::energy(h, v) > model::energy_cap(alpha));
        let out = simulate_period(h, v, alpha);
        let de = model::energy(out.next.0, out.next.1) - model::energy(h, v);
        prop_assert!(de <= model::energy_loss_sup(alpha) + TOL, "ΔE {de} > ΔE_sup {}", model::energy_loss_sup(alpha));
    }

    #[test]
    fn r_is_invariant_under_simulation((h, v) in prop_oneof![state_in_beta1(), state_in_beta2()], alpha in 0.0f64..0.99) {
        prop_assume!(model::energy(h, v) <= model::energy_cap(alpha));
        let out = simulate_period(h, v, alpha);
        prop_assert!(model::energy(out.next.0, out.next.1) <= model::energy_cap(alpha) + TOL);
    }

    #[test]
    fn subharmonics_are_periodic_in_simulation(alpha in 0.34f64..0.95) {
        let kmax = ((1.0 + alpha) / (1.0 - alpha)).floor() as u32;
        for k in 2..=kmax.min(8) {
            let (h, v) = model::subharmonic_impact_state(k, alpha);
            let (states, impacts) = simulate_orbit(h, v, alpha, k as usize);
            let last = states[k as usize];
            prop_assert_eq!(impacts, 1, "one impact per {} periods", k);
            prop_assert!(close(last.0, h) && close(last.1, v), "K = {k}: {last:?} vs ({h}, {v})");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn the_time_to_enter_r_obeys_eq_26(e0_factor in 1.5f64..10.0, share in 0.0f64..1.0, alpha in 0.0f64..0.5) {
        let cap = model::energy_cap(alpha);
        let e0 = cap * e0_factor;
        // A state of energy E0 on the table's launch line or above it, falling.
        let h = share * e0;
        let v = -(2.0 * (e0 - h)).sqrt();
        let bound = model::energy_loss_sup(alpha);
        let n = ((e0 - cap) / -bound).ceil() as usize;
        let t_r = 2.0 * (2.0 * e0).sqrt() * n as f64;
        let periods = (t_r / model::PERIOD).ceil() as usize + 1;
        let (states, _) = simulate_orbit(h, v, alpha, periods);
        let entered = states.iter().position(|&(a, b)| model::energy(a, b) <= cap + TOL);
        prop_assert!(entered.is_some(), "not in R after t_R = {t_r}");
        prop_assert!(entered.unwrap() as f64 * model::PERIOD <= t_r + model::PERIOD);
    }

}

#[test]
fn e1_is_a_fixed_point_of_the_simulation() {
    for &alpha in &[0.0, 0.05, 0.2, 1.0 / 3.0, 0.6, 0.95] {
        let (h, v) = model::fixed_point(alpha);
        let out = simulate_period(h, v, alpha);
        assert!(close(out.next.0, h) && close(out.next.1, v), "α = {alpha}");
    }
}

#[test]
fn the_supremum_is_approached_near_the_corner() {
    for &alpha in &[0.0, 0.1, 0.25, 1.0 / 3.0, 0.7] {
        let v1 = model::corner_velocity(alpha);
        let sup = model::energy_loss_sup(alpha);
        let out = simulate_period(0.0, v1 - 1e-9, alpha);
        let de = model::energy(out.next.0, out.next.1) - model::energy(0.0, v1 - 1e-9);
        assert!((de - sup).abs() < 1e-6, "α = {alpha}: {de} vs {sup}");
    }
}

#[test]
fn the_papers_supremum_is_violated_by_the_simulation() {
    let alpha = 0.25;
    let paper = model::paper_energy_loss_bound(alpha);
    let v = model::corner_velocity(alpha) - 1e-6;
    assert!(model::energy(0.0, v) > model::energy_cap(alpha));
    let out = simulate_period(0.0, v, alpha);
    let de = model::energy(out.next.0, out.next.1) - model::energy(0.0, v);
    assert!(
        de > paper + 0.5,
        "ΔE {de} exceeds the paper's ΔE_sup {paper}"
    );
}

/// High-precision evaluation of ΔE at a point (200-bit MPFR, far below the enclosure widths).
fn energy_loss_mpfr(h: f64, v: f64, a: f64) -> Float {
    let f = |x: f64| Float::with_val(200, x);
    let (h, v, a) = (f(h), f(v), f(a));
    let one = Float::with_val(200, 1);
    let half = Float::with_val(200, 0.5);
    let inner =
        (one.clone() + &a) * &half - &h - v.clone() * (a.clone() + (one.clone() - &a) * &v * &half);
    (one + a) * inner
}

fn contains(x: I, y: &Float) -> bool {
    Float::with_val(200, x.inf()) <= *y && *y <= Float::with_val(200, x.sup())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn enclosures_contain_point_values(
        h0 in 0.0f64..5.0, hw in 0.0f64..1.0, v0 in -5.0f64..1.0, vw in 0.0f64..1.0,
        a0 in 0.0f64..0.9, aw in 0.0f64..0.09, s in 0.0f64..1.0, t in 0.0f64..1.0, u in 0.0f64..1.0,
    ) {
        let (hb, vb, ab) = (iv(h0, h0 + hw), iv(v0, v0 + vw), iv(a0, a0 + aw));
        let (h, v, a) = (h0 + s * hw, v0 + t * vw, a0 + u * aw);
        prop_assert!(contains(model::energy_loss(hb, vb, ab), &energy_loss_mpfr(h, v, a)));
        let (h1, v1) = model::impact_map(hb, vb, ab);
        let (ph1, pv1) = model::impact_map(h, v, a);
        prop_assert!(h1.inf() <= ph1 + 1e-12 && ph1 - 1e-12 <= h1.sup());
        prop_assert!(v1.inf() <= pv1 + 1e-12 && pv1 - 1e-12 <= v1.sup());
        let e = model::energy_loss_sup(ab);
        prop_assert!(e.inf() <= model::energy_loss_sup(a) + 1e-12 && model::energy_loss_sup(a) - 1e-12 <= e.sup());
        prop_assert!(model::energy_cap(pt(a)).subset(model::energy_cap(ab)));
    }
}
