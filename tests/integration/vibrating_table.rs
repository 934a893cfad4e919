//! The vibrating-table model (`models/vibrating-table.toml`, `proofs/vibrating-table.md`) against
//! known results:
//!
//! (a) its impact map, evaluated by the prover library over intervals at random points near the
//!     period-1 orbit (the certified root included), encloses an independent event-driven
//!     simulation in f64 (the raw gap ball − table, scanned and refined by bisection and
//!     Newton), and its Jacobian at the orbit has the closed-form trace and determinant;
//! (b) the CLI certifies existence and stability inside (Γ₁ + δ, Γ₂ − δ), refutes stability
//!     above Γ₂ + δ and does not certify existence below Γ₁ − δ, at e = 1/2, with Γ₁ and Γ₂
//!     computed here from the closed forms; every certificate passes the independent checker.

use crate::common::{check_all, distance, impactcert, model, model_path, Rng};
use impactcert::claim::place::PlaceEval;
use impactcert::cover::Boxd;
use impactcert::eval::context::{Extras, Loop, Place};
use serde_json::Value;
use std::f64::consts::PI;
use std::path::Path;

/// Γ₁(e) = π(1 − e)/(1 + e): the period-1 orbit exists for Γ ≥ Γ₁.
fn gamma1(e: f64) -> f64 {
    PI * (1.0 - e) / (1.0 + e)
}

/// Γ₂(e) = √(Γ₁² + 4(1 + e²)²/(1 + e)⁴): the period-doubling threshold.
fn gamma2(e: f64) -> f64 {
    (gamma1(e).powi(2) + 4.0 * (1.0 + e * e).powi(2) / (1.0 + e).powi(4)).sqrt()
}

/// The stable period-1 orbit: (φ*, u*) with cos φ* = Γ₁/Γ, φ* ∈ (0, π/2), u* = π.
fn orbit(e: f64, g: f64) -> (f64, f64) {
    ((gamma1(e) / g).acos(), PI)
}

/// One impact of the simulation, written from the physics and not from the model file: the
/// ball leaves the table at phase φ with velocity u, flies at y(θ) = Γ sin φ + u(θ − φ) −
/// (θ − φ)²/2 and meets the table x(θ) = Γ sin θ at the first θ > φ where y = x; the relative
/// velocity is reversed and scaled by e.
fn simulate(e: f64, g: f64, phi: f64, u: f64) -> (f64, f64) {
    let gap = |s: f64| g * phi.sin() + u * s - s * s / 2.0 - g * (phi + s).sin();
    // The ball leaves upwards relative to the table: the gap is positive just after the impact.
    // Scan from a small flight time for the first sign change, then bisect and polish by Newton.
    let h = 1e-3;
    let mut s = h;
    assert!(gap(s) > 0.0, "no take-off");
    while gap(s + h) > 0.0 {
        s += h;
        assert!(s < 40.0, "no impact");
    }
    let (mut a, mut b) = (s, s + h);
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if gap(m) > 0.0 {
            a = m;
        } else {
            b = m;
        }
    }
    let mut t = 0.5 * (a + b);
    for _ in 0..3 {
        let d = u - t - g * (phi + t).cos();
        t -= gap(t) / d;
    }
    let table_v = g * (phi + t).cos();
    let before = u - t;
    (phi + t, table_v - e * (before - table_v))
}

#[test]
fn the_map_encloses_an_independent_simulation() {
    let m = model("vibrating-table.toml");
    let pe = PlaceEval::new(&m, Place::State, Loop::Open, &Extras::default()).expect("compiles");
    let b = &pe.ctx.branches[0];
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        let e = rng.range(0.2, 0.8);
        let g = rng.range(gamma1(e) * 1.05, gamma2(e) * 1.1);
        let (p0, u0) = orbit(e, g);
        let (phi, u) = (p0 + rng.range(-0.1, 0.1), u0 + rng.range(-0.1, 0.1));
        let vals = pe.eval_point(&[phi, u], &[e, g], None);
        let img: Vec<_> = b.image.iter().map(|s| vals[*s as usize]).collect();
        assert!(
            img.iter().all(|v| !v.is_empty() && v.wid() < 1e-9),
            "no certified image at e = {e}, Γ = {g}, ({phi}, {u}): {img:?}"
        );
        assert!(
            pe.valid(&vals, b),
            "the requires fail at e = {e}, Γ = {g}, ({phi}, {u})"
        );
        let (sp, su) = simulate(e, g, phi, u);
        for (v, s) in img.iter().zip([sp, su]) {
            let d = distance(*v, s);
            worst = worst.max(d);
            assert!(
                d < 1e-12,
                "image {v:?} vs simulation {s} at e = {e}, Γ = {g}, ({phi}, {u})"
            );
        }
    }
    eprintln!("largest distance of the simulation from the certified image: {worst:e}");
}

#[test]
fn the_jacobian_at_the_orbit_has_the_closed_form_trace_and_determinant() {
    let m = model("vibrating-table.toml");
    let pe = PlaceEval::new(&m, Place::State, Loop::Open, &Extras::default()).expect("compiles");
    let b = &pe.ctx.branches[0];
    for &(e, g) in &[
        (0.5, 1.287010625858),
        (0.3, 1.909480250352),
        (0.7, 0.9),
        (0.5, 1.6),
    ] {
        let (phi, u) = orbit(e, g);
        let pt = |x: f64| inari::Interval::try_from((x, x)).unwrap();
        let params = Boxd::new(&[(e, e), (g, g)]);
        let vals = pe.eval_dual(&[pt(phi), pt(u)], &params, None, &[]);
        let img: Vec<_> = b.image.iter().map(|s| vals[*s as usize].clone()).collect();
        // The image is the shifted point: (φ* + 2π, π).
        assert!(
            (img[0].v.mid() - phi - 2.0 * PI).abs() < 1e-12 && (img[1].v.mid() - u).abs() < 1e-12
        );
        let j = [
            [img[0].d[0].mid(), img[0].d[1].mid()],
            [img[1].d[0].mid(), img[1].d[1].mid()],
        ];
        let s = g * phi.sin();
        let (tr, det) = (j[0][0] + j[1][1], j[0][0] * j[1][1] - j[0][1] * j[1][0]);
        assert!(
            (tr - (1.0 + e * e - (1.0 + e).powi(2) * s)).abs() < 1e-9,
            "trace {tr} at e = {e}, Γ = {g}"
        );
        assert!(
            (det - e * e).abs() < 1e-9,
            "determinant {det} at e = {e}, Γ = {g}"
        );
        assert!(
            (j[0][0] - 1.0).abs() < 1e-9 && (j[0][1] - (1.0 + e)).abs() < 1e-9,
            "{j:?}"
        );
    }
}

/// Runs `impactcert prove` on Γ ∈ [lo, hi] at e = 1/2 in `dir`: the exit code and the JSON report.
fn prove(dir: &Path, lo: f64, hi: f64, extra: &[&str]) -> (i32, Value) {
    let gamma = format!("Gamma={lo:.7},{hi:.7}");
    let (m, out) = (model_path("vibrating-table.toml"), dir.to_str().unwrap());
    let args = [
        "prove",
        &m,
        "--param",
        "e=0.5,0.5",
        "--param",
        &gamma,
        "--jobs",
        "1",
        "--quiet",
        "--format",
        "json",
        "--out",
        out,
    ];
    let r = impactcert(&[&args[..], extra].concat());
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    (r.code, r.json())
}

/// The status of each claim in a report.
fn statuses(report: &Value) -> Vec<(String, String)> {
    report["claims"]
        .as_array()
        .expect("claims")
        .iter()
        .map(|c| {
            (
                c["name"].as_str().unwrap_or("").to_string(),
                c["status"].as_str().unwrap_or("").to_string(),
            )
        })
        .collect()
}

fn status(report: &Value, claim: &str) -> String {
    statuses(report)
        .into_iter()
        .find(|(n, _)| n == claim)
        .map(|(_, s)| s)
        .unwrap_or_default()
}

#[test]
fn cli_certifies_the_stable_window_and_refutes_past_period_doubling() {
    let (e, d) = (0.5, 1e-3);
    let (g1, g2) = (gamma1(e), gamma2(e));
    let dir = tempfile::tempdir().expect("tempdir");
    // Just above Γ₁, inside, and just below Γ₂: the orbit exists and is stable. (The ranges at
    // the ends are short: there the tiles are narrow, ~10⁻⁵ near Γ₂ − 10⁻³, so that the Stein
    // test's margin, ~1 − |λ| with λ → −1 at Γ₂, exceeds the width of the Jacobian's enclosure.)
    for (lo, hi) in [
        (g1 + d, g1 + d + 0.001),
        (1.25, 1.255),
        (g2 - d - 0.0001, g2 - d),
    ] {
        let (code, r) = prove(dir.path(), lo, hi, &[]);
        assert_eq!(code, 0, "Γ ∈ [{lo}, {hi}]: {r}");
        assert_eq!(status(&r, "period-1-exists"), "certified", "{r}");
        assert_eq!(status(&r, "period-1-stable"), "certified", "{r}");
    }
    // Just above Γ₂: the orbit exists and is unstable (an eigenvalue below −1, certified).
    let (code, r) = prove(dir.path(), g2 + d, g2 + d + 0.02, &[]);
    assert_eq!(code, 1, "{r}");
    assert_eq!(status(&r, "period-1-exists"), "certified", "{r}");
    assert_eq!(status(&r, "period-1-stable"), "refuted", "{r}");
    check_all(dir.path());
    // Below Γ₁ there is no period-1 orbit: nothing is certified (the Krawczyk kind cannot refute
    // existence: it would have to exclude a fixed point everywhere). A small tile budget.
    let below = tempfile::tempdir().expect("tempdir");
    let (code, r) = prove(below.path(), g1 - d - 0.02, g1 - d, &["--max-tiles", "8"]);
    assert_eq!(code, 3, "{r}");
    assert_eq!(status(&r, "period-1-exists"), "undecided", "{r}");
    assert_eq!(status(&r, "period-1-stable"), "undecided", "{r}");
    check_all(below.path());
}
