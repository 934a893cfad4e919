//! The oscillator's model (models/oscillator.toml) against an independent event-driven
//! simulation of the ball and the table, written here from the physics of
//! proofs/oscillator-model.md and nothing of the model file:
//!
//! - the table is launched from height 0 at speed 1 at every τ ≡ 0 (mod 2) and flies in gravity 1:
//!   ρ(τ) = τ − τ²/2, ρ̇(τ) = 1 − τ on [0, 2), back at 0 at τ = 2, where it bounces (losslessly);
//! - the ball flies in gravity 1; an impact is an event where the gap ball − table closes with
//!   the ball approaching, found by scanning the gap and bisecting (the simulation does not use
//!   that the gap is linear), and sets β̇' = −αβ̇ + (1 + α)ρ̇;
//! - the ball is sampled at each table launch: b̄ = (β, v), height above the table and velocity.
//!
//! Compared: the closed forms (f̄1 affine, f̄2 the free flight), every `forms` entry of the model
//! file's branches and charts and the branch steps themselves as the prover's library evaluates
//! them, the fixed point e1, a period-2 orbit above α = 1/3, and energy loss and invariance of R.

use impactcert::eval::context::{compile, compile_function, Extras, Loop, Mode, Place};
use impactcert::model::expr::Expr;
use impactcert::model::{file, Model, Quantity};
use proptest::prelude::*;
use std::sync::OnceLock;

/// Table height and velocity at τ ∈ [0, 2].
fn table(t: f64) -> (f64, f64) {
    (t - t * t / 2.0, 1.0 - t)
}

/// One period of the continuous-time system from a table launch.
#[derive(Clone, Debug)]
struct Period {
    /// The state at the next launch.
    beta: f64,
    v: f64,
    /// The impacts: (time, ball velocity before, after).
    impacts: Vec<(f64, f64, f64)>,
}

/// Simulates one period from (β, v) at a table launch.
fn simulate(alpha: f64, beta: f64, v: f64) -> Period {
    // The ball's flight since the last event t0: y(t) = y0 + w (t − t0) − (t − t0)²/2.
    let (mut t0, mut y0, mut w) = (0.0f64, beta, v);
    let mut impacts = Vec::new();
    let ball = |t0: f64, y0: f64, w: f64, t: f64| {
        (y0 + w * (t - t0) - (t - t0) * (t - t0) / 2.0, w - (t - t0))
    };
    let gap = |t0: f64, y0: f64, w: f64, t: f64| ball(t0, y0, w, t).0 - table(t).0;
    let closing = |t0: f64, y0: f64, w: f64, t: f64| ball(t0, y0, w, t).1 - table(t).1 < 0.0;
    let tiny = 1e-12;
    for _ in 0..16 {
        // The first time in [t0, 2) at which the gap is closed with the ball approaching.
        // (Right after an impact the gap is exactly 0, and separating.)
        let event = if gap(t0, y0, w, t0) <= 0.0 && closing(t0, y0, w, t0) {
            Some(t0)
        } else {
            let steps = 512;
            let h = (2.0 - t0) / steps as f64;
            (1..=steps)
                .map(|k| t0 + k as f64 * h)
                .find(|t| gap(t0, y0, w, *t) < -tiny)
                .map(|hi| {
                    let (mut a, mut b) = (hi - h, hi);
                    for _ in 0..200 {
                        let m = 0.5 * (a + b);
                        if gap(t0, y0, w, m) < 0.0 {
                            b = m;
                        } else {
                            a = m;
                        }
                    }
                    0.5 * (a + b)
                })
        };
        match event {
            Some(tc) if tc < 2.0 => {
                let before = ball(t0, y0, w, tc).1;
                let after = -alpha * before + (1.0 + alpha) * table(tc).1;
                impacts.push((tc, before, after));
                (t0, y0, w) = (tc, table(tc).0, after);
            }
            _ => break,
        }
    }
    // At τ = 2 the table is back at 0: the ball's height is the new β.
    let (y, vy) = ball(t0, y0, w, 2.0);
    Period {
        beta: y - table(2.0).0,
        v: vy,
        impacts,
    }
}

fn model() -> &'static Model {
    static MODEL: OnceLock<Model> = OnceLock::new();
    MODEL.get_or_init(|| {
        file::read(include_str!("../../models/oscillator.toml"))
            .expect("models/oscillator.toml reads")
    })
}

fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// Expressions of the model compiled as f64 functions of `inputs` (with `bindings`).
struct Function {
    program: impactcert::eval::program::Program,
    slots: Vec<impactcert::eval::program::Slot>,
}

impl Function {
    fn new(inputs: &[&str], bindings: &[(String, Expr)], exprs: &[Expr]) -> Function {
        let (program, slots) = compile_function(model(), &names(inputs), bindings, exprs)
            .unwrap_or_else(|e| panic!("{}", e.0));
        Function { program, slots }
    }

    fn eval(&self, x: &[f64]) -> Vec<f64> {
        let vals: Vec<f64> = self.program.eval(x, &[]);
        self.slots.iter().map(|s| vals[*s as usize]).collect()
    }
}

fn def(name: &str) -> Expr {
    model()
        .definition(name)
        .unwrap_or_else(|| panic!("no definition {name}"))
        .clone()
}

/// A definition of the model as a function of (beta, v, alpha).
fn definition(name: &str) -> impl Fn(f64, f64, f64) -> f64 {
    let f = Function::new(&["beta", "v", "alpha"], &[], &[def(name)]);
    move |b, v, a| f.eval(&[b, v, a])[0]
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}

fn guard(beta: f64, v: f64) -> f64 {
    beta / 2.0 + v - 1.0
}

fn state() -> impl Strategy<Value = (f64, f64, f64)> {
    (0.0f64..0.99, 0.0f64..8.0, -6.0f64..4.0)
        .prop_filter("not on the guard's boundary", |(_, b, v)| {
            guard(*b, *v).abs() > 1e-6
        })
}

fn energy(beta: f64, v: f64) -> f64 {
    beta + v * v / 2.0
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, failure_persistence: None, ..ProptestConfig::default() })]

    /// The closed forms of proofs/oscillator-model.md: on β1 (g < 0) one impact at
    /// τc = β/(1 − v) and β' = α(2(1 − v) − β), v' = −αv − (1 − α); on β2 (g ≥ 0) no impact,
    /// β' = β + 2v − 2, v' = v − 2.
    #[test]
    fn the_closed_forms_are_the_simulated_map((alpha, beta, v) in state()) {
        let p = simulate(alpha, beta, v);
        if guard(beta, v) < 0.0 {
            prop_assert_eq!(p.impacts.len(), 1, "{:?}", p);
            prop_assert!(close(p.impacts[0].0, beta / (1.0 - v)), "τc {:?}", p);
            prop_assert!(close(p.beta, alpha * (2.0 * (1.0 - v) - beta)), "β' {:?}", p);
            prop_assert!(close(p.v, -alpha * v - (1.0 - alpha)), "v' {:?}", p);
        } else {
            prop_assert!(p.impacts.is_empty(), "{:?}", p);
            prop_assert!(close(p.beta, beta + 2.0 * v - 2.0) && close(p.v, v - 2.0), "{:?}", p);
        }
        // The image is in the domain, and flight keeps the energy.
        prop_assert!(p.beta >= -1e-12, "{:?}", p);
        if p.impacts.is_empty() {
            prop_assert!(close(energy(p.beta, p.v), energy(beta, v)));
        }
    }

    /// The model file's steps as the prover's library evaluates them (forms removed, so the
    /// impact time comes from the gap): exactly one branch's guard holds, and its image is the
    /// simulated one.
    #[test]
    fn the_model_files_steps_are_the_simulated_map((alpha, beta, v) in state()) {
        let (ctx, branches) = steps();
        let vals: Vec<f64> = ctx.program.eval(&[beta, v, alpha], &[]);
        let holds = |c: &impactcert::eval::context::SlotConstraint| {
            let (l, r) = (vals[c.lhs as usize], vals[c.rhs as usize]);
            if c.strict { l < r } else { l <= r }
        };
        let on: Vec<usize> = (0..ctx.branches.len()).filter(|&i| ctx.branches[i].guard.iter().all(holds)).collect();
        prop_assert_eq!(on.len(), 1, "branches whose guard holds: {:?}", on);
        let b = &ctx.branches[on[0]];
        let name = &branches[b.index];
        prop_assert_eq!(name.as_str(), if guard(beta, v) < 0.0 { "impact" } else { "flight" });
        let image: Vec<f64> = b.image.iter().map(|s| vals[*s as usize]).collect();
        let p = simulate(alpha, beta, v);
        prop_assert!(close(image[0], p.beta) && close(image[1], p.v), "{name}: model {image:?}, simulated {p:?}");
    }

    /// Every form of the model file's branches (in state coordinates) against the simulation.
    #[test]
    fn the_model_files_branch_forms_are_the_simulated_map((alpha, beta, v) in state()) {
        let p = simulate(alpha, beta, v);
        let branch = if guard(beta, v) < 0.0 { "impact" } else { "flight" };
        let m = model();
        let b = m.branches.iter().find(|b| b.name == branch).unwrap();
        for form in &b.forms {
            let f = Function::new(&["beta", "v", "alpha"], &b.lets, std::slice::from_ref(&form.expr));
            let got = f.eval(&[beta, v, alpha])[0];
            let want = simulated(&form.quantity, (beta, v), &p, alpha);
            prop_assert!(close(got, want), "branch {branch}: {} = {} is {got}, simulated {want} ({p:?})", form.quantity, form.expr);
        }
    }

    /// Every form of every chart (in chart coordinates, with the chart's state map, roots and
    /// local definitions) against the simulation at the chart point's state; the chart's
    /// `inverse` gives the point back, and its branch is the one the simulation takes.
    #[test]
    fn the_model_files_chart_forms_are_the_simulated_map(alpha in 0.0f64..0.99, k in 0usize..3, x in 0.0f64..1.0, y in 0.0f64..1.0) {
        let m = model();
        let chart = &m.charts[k % m.charts.len()];
        // A point of the chart's box (unbounded sides sampled over a bounded part).
        let pick = |(lo, hi): &(impactcert::model::Bound, impactcert::model::Bound), s: f64| {
            let (a, b) = (lo.to_f64(false).max(-6.0), hi.to_f64(true).min(6.0));
            a + s * (b - a)
        };
        let coords = [pick(&chart.bounds[0], x), pick(&chart.bounds[1], y)];
        let mut inputs: Vec<&str> = chart.coordinates.iter().map(String::as_str).collect();
        inputs.push("alpha");
        let mut point = coords.to_vec();
        point.push(alpha);
        let state = Function::new(&inputs, &[], &chart.state).eval(&point);
        let (beta, v) = (state[0], state[1]);
        prop_assume!(guard(beta, v).abs() > 1e-6 && (1.0 - v).abs() > 1e-6);
        let inverse = Function::new(&["beta", "v", "alpha"], &[], &chart.inverse).eval(&[beta, v, alpha]);
        prop_assert!(close(inverse[0], coords[0]) && close(inverse[1], coords[1]), "{}: inverse {inverse:?} of {coords:?}", chart.name);
        let p = simulate(alpha, beta, v);
        prop_assert_eq!(&chart.branch, if guard(beta, v) < 0.0 { "impact" } else { "flight" }, "chart {} at {:?}", chart.name, coords);
        // The state variables as the chart's state map, then the chart's roots and lets.
        let mut bindings: Vec<(String, Expr)> = m.state.iter().zip(&chart.state)
            .filter(|(s, e)| **e != Expr::var(&s.name))
            .map(|(s, e)| (s.name.clone(), e.clone()))
            .collect();
        bindings.extend(chart.roots.iter().cloned());
        bindings.extend(chart.lets.iter().cloned());
        for (name, e) in &chart.roots {
            let got = Function::new(&inputs, &bindings, std::slice::from_ref(e)).eval(&point)[0];
            prop_assert!(close(got, p.impacts[0].0), "{}: root {name} = {got}, simulated {p:?}", chart.name);
        }
        for form in &chart.forms {
            let got = Function::new(&inputs, &bindings, std::slice::from_ref(&form.expr)).eval(&point)[0];
            let want = simulated(&form.quantity, (beta, v), &p, alpha);
            prop_assert!(close(got, want), "chart {}: {} = {} is {got}, simulated {want} ({p:?})", chart.name, form.quantity, form.expr);
        }
    }

    /// e1 = (4α/(1 + α)², −(1 − α)/(1 + α)) is fixed by the simulated map, and is the model's
    /// e1_beta, e1_v.
    #[test]
    fn e1_is_a_fixed_point_of_the_simulated_map(alpha in 0.0f64..0.99) {
        let e1 = (4.0 * alpha / ((1.0 + alpha) * (1.0 + alpha)), -(1.0 - alpha) / (1.0 + alpha));
        let p = simulate(alpha, e1.0, e1.1);
        prop_assert_eq!(p.impacts.len(), 1);
        prop_assert!(close(p.beta, e1.0) && close(p.v, e1.1), "{:?} vs {:?}", p, e1);
        let (mb, mv) = (definition("e1_beta")(0.0, 0.0, alpha), definition("e1_v")(0.0, 0.0, alpha));
        prop_assert!(close(mb, e1.0) && close(mv, e1.1), "model e1 = ({mb}, {mv})");
    }

    /// Above α = 1/3 the refutation seed of the attraction claim is a period-2 orbit of the
    /// simulated map (an impact, then a flight) in R: orbits from R need not approach e1.
    #[test]
    fn a_period_two_orbit_above_one_third(alpha in 0.34f64..0.99) {
        let s = 1.0 - 2.0 * (1.0 - alpha) / (1.0 + alpha);
        let (beta, v) = (s * (3.0 - s), s - 2.0);
        let p1 = simulate(alpha, beta, v);
        let p2 = simulate(alpha, p1.beta, p1.v);
        prop_assert_eq!((p1.impacts.len(), p2.impacts.len()), (1, 0));
        prop_assert!(close(p2.beta, beta) && close(p2.v, v), "{:?} {:?}", p1, p2);
        prop_assert!(!close(p1.beta, beta), "not a fixed point");
        let ec = definition("Ec")(0.0, 0.0, alpha);
        prop_assert!(beta >= 0.0 && energy(beta, v) <= ec && energy(p1.beta, p1.v) <= ec);
    }

    /// R = {E ≤ Ec} is invariant under the simulated map (Proposition 1), and every impact from
    /// β1 ∖ R loses at least |ΔE_sup| (appendix A.3, corrected): the claims the prover certifies,
    /// sampled.
    #[test]
    fn the_simulated_map_keeps_r_and_loses_energy_outside((alpha, beta, v) in state()) {
        let ec = definition("Ec")(beta, v, alpha);
        let p = simulate(alpha, beta, v);
        let (e, e2) = (energy(beta, v), energy(p.beta, p.v));
        if e <= ec {
            prop_assert!(e2 <= ec * (1.0 + 1e-12), "E {e} → {e2} > Ec {ec}");
        }
        if e >= ec && guard(beta, v) < 0.0 {
            let sup = definition("dE_sup")(beta, v, alpha);
            prop_assert!(sup < 0.0);
            prop_assert!(e2 - e <= sup + 1e-9, "ΔE {} > ΔE_sup {sup}", e2 - e);
        }
    }
}

/// The model with its branch forms removed, compiled in the state space (f64 evaluation).
fn steps() -> &'static (impactcert::eval::context::Context, Vec<String>) {
    static STEPS: OnceLock<(impactcert::eval::context::Context, Vec<String>)> = OnceLock::new();
    STEPS.get_or_init(|| {
        let mut m = model().clone();
        for b in &mut m.branches {
            b.forms.clear();
        }
        let ctx = compile(
            &m,
            Place::State,
            Mode::Proof,
            Loop::Open,
            &Extras::default(),
        )
        .unwrap_or_else(|e| panic!("{}", e.0));
        (ctx, m.branches.iter().map(|b| b.name.clone()).collect())
    })
}

/// A form's quantity from the simulation: a definition or the impact time at the point, a state
/// variable or definition at the image, or a definition's change.
fn simulated(q: &Quantity, (beta, v): (f64, f64), p: &Period, alpha: f64) -> f64 {
    let at = |name: &str, b: f64, w: f64| match name {
        "beta" => b,
        "v" => w,
        _ => definition(name)(b, w, alpha),
    };
    match q {
        Quantity::Here(n) if n == "tc" => p.impacts[0].0,
        Quantity::Here(n) => at(n, beta, v),
        Quantity::Image(n) => at(n, p.beta, p.v),
        Quantity::Change(n) => at(n, p.beta, p.v) - at(n, beta, v),
    }
}

/// The forms the tests above compare are the ones of the shipped file, and there are many.
#[test]
fn the_model_has_the_forms_compared() {
    let m = model();
    let branch_forms: usize = m.branches.iter().map(|b| b.forms.len()).sum();
    let chart_forms: usize = m.charts.iter().map(|c| c.forms.len()).sum();
    assert!(
        branch_forms >= 3 && chart_forms >= 10,
        "{branch_forms} branch forms, {chart_forms} chart forms"
    );
    let shown: Vec<String> = m.branches[0]
        .forms
        .iter()
        .map(|f| f.quantity.to_string())
        .collect();
    assert_eq!(shown, ["tc", "beta'", "v'"]);
    assert_eq!(
        m.charts.iter().map(|c| c.name.as_str()).collect::<Vec<_>>(),
        ["impact", "flight", "rising"]
    );
}

/// The simulation itself: a ball dropped on the rising table from rest is hit while the table
/// rises, and with α = 1 the relative speed is reversed exactly; a ball high above is never
/// reached; a ball resting on the table at launch (α = 0) rides along with it.
#[test]
fn the_simulation_is_physical() {
    let p = simulate(1.0, 0.5, 0.0);
    let (tc, before, after) = p.impacts[0];
    assert!((tc - 0.5).abs() < 1e-12, "{p:?}");
    assert!(
        ((after - table(tc).1) + (before - table(tc).1)).abs() < 1e-12,
        "{p:?}"
    );
    let p = simulate(0.5, 100.0, 0.0);
    assert!(
        p.impacts.is_empty() && (p.beta - 98.0).abs() < 1e-12 && (p.v + 2.0).abs() < 1e-12,
        "{p:?}"
    );
    let p = simulate(0.0, 0.0, 0.0);
    assert_eq!(p.impacts.len(), 1);
    assert!(
        p.impacts[0].0 == 0.0 && p.beta.abs() < 1e-12 && (p.v + 1.0).abs() < 1e-12,
        "{p:?}"
    );
}

/// The paper's ΔE_sup (appendix A.3) claims more loss than happens for α above ≈ 0.16: near the
/// corner (0, v1) of β1 ∖ R the simulated loss is smaller than it says (the prover refutes it at
/// α = 1/4), while the corrected ΔE_sup is respected and approached. Below ≈ 0.16 the paper's
/// value is the weaker one (at α = 0.1 the prover certifies it).
#[test]
fn the_papers_bound_is_violated_by_a_simulated_impact() {
    let paper = |a: f64| {
        (-(1.0 + a) / (1.0 - a) + 1.0 + a - (2.0 * (1.0 + a)).sqrt() * a / (1.0 - a)) * (1.0 + a)
    };
    for alpha in [0.1f64, 0.2, 0.25, 1.0 / 3.0, 0.6, 0.9] {
        let (ec, v1, sup) = (
            definition("Ec")(0.0, 0.0, alpha),
            definition("v1")(0.0, 0.0, alpha),
            definition("dE_sup")(0.0, 0.0, alpha),
        );
        let (beta, v) = (1e-6, v1 - 1e-6);
        assert!(energy(beta, v) >= ec && guard(beta, v) < 0.0, "in β1 ∖ R");
        let p = simulate(alpha, beta, v);
        let de = energy(p.beta, p.v) - energy(beta, v);
        assert!(
            de <= sup && de > sup - 1e-4,
            "α = {alpha}: ΔE {de} vs ΔE_sup {sup}"
        );
        if alpha >= 0.2 {
            assert!(
                de > paper(alpha),
                "α = {alpha}: ΔE {de} ≤ the paper's {}",
                paper(alpha)
            );
        } else {
            assert!(
                sup < paper(alpha),
                "α = {alpha}: the paper's {} is below ΔE_sup {sup}",
                paper(alpha)
            );
        }
    }
}
