//! Root certification against exact and high-precision values: a linear gap (the oscillator's
//! b + (v − 1)t) and a transcendental gap that starts from a contact,
//! g(t) = u t − t²/2 − G(sin(p + t) − sin p), over boxes of u, G, p.

use impactcheck::eval::compile;
use impactcheck::model::Model;
use impactcheck::num::{Iv, Num};
use rug::{Float, Rational};

fn model(state: &[&str], params: &[&str], gap: &str) -> Model {
    let st: Vec<String> = state.iter().map(|n| format!(r#"{{"name": "{n}", "doc": ""}}"#)).collect();
    let ps: Vec<String> = params
        .iter()
        .map(|n| format!(r#"{{"name": "{n}", "doc": "", "range": ["-inf", "inf"], "open": [false, false]}}"#))
        .collect();
    let text = format!(
        r#"{{"name": "r", "title": "", "source": "", "units": "", "state": [{}], "inputs": [], "parameters": [{}],
        "definitions": [], "domain": [], "charts": [], "sets": [], "equilibrium": null,
        "branches": [{{"name": "b", "guard": [], "requires": [], "let": [], "forms": [],
                      "steps": [[["{}"], [["root", {gap}, "t", ["num", "0"], ["num", "4"]]]]]}}]}}"#,
        st.join(","),
        ps.join(","),
        state[0]
    );
    Model::read(&text).unwrap()
}

fn root_over(m: &Model, bx: &[[f64; 2]]) -> (Iv, bool) {
    let pl = compile(m, None, false, false, &[], false).unwrap();
    let inputs: Vec<Iv> = bx.iter().map(|s| Iv::new(s[0], s[1])).collect();
    let mut vals = Vec::new();
    pl.b.p.eval(&inputs, &mut vals);
    (vals[pl.br[0].image[0]].clone(), pl.b.p.roots[0].contact)
}

fn contains(x: &Iv, q: &Rational) -> bool {
    x.lo <= *q && *q <= x.hi
}

#[test]
fn a_linear_gap() {
    let m = model(&["b", "v"], &[], r#"["+", ["var", "b"], ["*", ["-", ["var", "v"], ["num", "1"]], ["var", "t"]]]"#);
    let (t, contact) = root_over(&m, &[[0.5, 0.6], [-0.5, -0.4]]);
    assert!(!contact);
    for (b, v) in [(0.5, -0.5), (0.6, -0.4), (0.55, -0.45), (0.5, -0.4), (0.6, -0.5)] {
        let exact = Rational::from_f64(b).unwrap() / (1 - Rational::from_f64(v).unwrap());
        assert!(contains(&t, &exact), "{t:?} ∌ {exact}");
    }
    assert!(t.hi.to_f64() - t.lo.to_f64() < 0.1, "{t:?}");
    let (t, _) = root_over(&m, &[[0.5, 0.5], [-0.5, -0.5]]);
    assert!(contains(&t, &Rational::from((1, 3))) && t.hi.to_f64() - t.lo.to_f64() < 1e-15, "{t:?}");
    // No closing within [0, 4] (b/(1 − v) = 5): no enclosure.
    assert_eq!(root_over(&m, &[[5.0, 5.0], [0.0, 0.0]]).0, Iv::bad());
    // The gap is closed at t = 0: t* = 0.
    assert!(contains(&root_over(&m, &[[0.0, 0.0], [0.0, 0.0]]).0, &Rational::new()));
}

/// g(t) at one point, at 256 bits.
fn g(t: &Float, u: f64, big_g: f64, p: f64) -> Float {
    let prec = 256;
    let (u, gg, p) = (Float::with_val(prec, u), Float::with_val(prec, big_g), Float::with_val(prec, p));
    let s = Float::with_val(prec, &p + t).sin() - p.clone().sin();
    Float::with_val(prec, &u * t) - Float::with_val(prec, t * t) / 2 - gg * s
}

/// The first zero after 0 of g, by a scan and bisection at 256 bits.
fn first_zero(u: f64, gg: f64, p: f64) -> Float {
    let mut a = Float::with_val(256, 1e-3);
    assert!(g(&a, u, gg, p) > 0);
    let mut b = a.clone();
    while g(&b, u, gg, p) > 0 {
        a = b.clone();
        b += 1e-3;
    }
    for _ in 0..200 {
        let mid = Float::with_val(256, &a + &b) / 2;
        if g(&mid, u, gg, p) > 0 {
            a = mid;
        } else {
            b = mid;
        }
    }
    a
}

#[test]
fn a_transcendental_gap_from_a_contact() {
    // u t − t²/2 − G (sin(p + t) − sin p)
    let gap = r#"["-", ["-", ["*", ["var", "u"], ["var", "t"]], ["/", ["^", ["var", "t"], 2], ["num", "2"]]],
                  ["*", ["var", "G"], ["-", ["sin", ["+", ["var", "p"], ["var", "t"]]], ["sin", ["var", "p"]]]]]"#;
    let m = model(&["y"], &["u", "G", "p"], gap);
    let bx = [[0.0, 0.0], [1.0, 1.001], [0.5, 0.5005], [0.3, 0.3003]];
    let (t, contact) = root_over(&m, &bx);
    assert!(contact, "the gap vanishes identically at t = 0");
    assert!(t.hi.to_f64() - t.lo.to_f64() < 0.05, "{t:?}");
    for (u, gg, p) in
        [(1.0, 0.5, 0.3), (1.001, 0.5005, 0.3003), (1.0, 0.5005, 0.3), (1.001, 0.5, 0.3003), (1.0005, 0.50025, 0.30015)]
    {
        let z = first_zero(u, gg, p);
        assert!(t.lo <= z && z <= t.hi, "{t:?} ∌ {z}");
        // The point box's enclosure is tight and contains it too.
        let (tp, _) = root_over(&m, &[[0.0, 0.0], [u, u], [gg, gg], [p, p]]);
        assert!(tp.lo <= z && z <= tp.hi && tp.hi.to_f64() - tp.lo.to_f64() < 1e-12, "{tp:?} ∌ {z}");
    }
    // A gap that starts decreasing from its contact (u < G cos p) has no positive stretch.
    assert_eq!(root_over(&m, &[[0.0, 0.0], [0.1, 0.1], [0.5, 0.5], [0.3, 0.3]]).0, Iv::bad());
}

/// The oscillator's gap b + vt − t²/2 − (t − t²/2) over a box: interval Newton diverges (the
/// t² terms do not cancel in interval arithmetic), the derivative-free bracket still encloses
/// b/(1 − v) for every point.
#[test]
fn a_gap_where_newton_diverges() {
    let gap = r#"["-", ["-", ["+", ["var", "b"], ["*", ["var", "v"], ["var", "t"]]], ["/", ["^", ["var", "t"], 2], ["num", "2"]]],
                  ["-", ["var", "t"], ["/", ["^", ["var", "t"], 2], ["num", "2"]]]]"#;
    let m = model(&["b", "v"], &[], gap);
    let (t, _) = root_over(&m, &[[0.0, 0.05], [0.5, 0.6]]);
    assert!(t.lo.is_finite() && t.hi.is_finite() && t.hi.to_f64() < 0.2, "{t:?}");
    for (b, v) in [(0.0, 0.5), (0.05, 0.6), (0.05, 0.5), (0.0, 0.6), (0.025, 0.55)] {
        let exact = Rational::from_f64(b).unwrap() / (1 - Rational::from_f64(v).unwrap());
        assert!(contains(&t, &exact), "{t:?} ∌ {exact}");
    }
}
