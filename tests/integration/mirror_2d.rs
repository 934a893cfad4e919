//! The planar mirror law (`models/mirror-2d.toml`, `proofs/mirror-2d.md`) against results
//! derived independently of the model file:
//!
//! (a) its impact map, evaluated by the prover library over intervals (both certified roots
//!     included), encloses an event-driven simulation written here from the physics — the puck
//!     in free flight, the bar at the mirror reference θ_ref(w(t)) evaluated from the flying
//!     state, the impact the first downward crossing of the gap φ − θ_ref after the launch, the
//!     bar's normal velocity ρ·dθ_ref/dt by a central difference along the flow, Newton's law on
//!     the normal component — at random states on the mirror surface near the one-juggle;
//! (b) the map at the reference states of `proofs/mirror-2d.md` §8 (mpmath, 40 digits);
//! (c) its Jacobian at w* is the closed form of §5 and has the factorized characteristic
//!     polynomial λ(λ − (1 − 2k))(λ² − (2 − P − Q)λ + (1 − Q));
//! (d) the CLI certifies stability at gains inside the Jury region 0 < k < 1, P > 0,
//!     0 < Q < 2, P + 2Q < 4 (and on a small range of them), refutes it on a range of gains
//!     beyond P + 2Q = 4, and leaves the
//!     paper's law (Q = 0, eigenvalues on the unit circle) undecided; every certificate passes
//!     the independent checker.

use crate::common::{check_all, distance, impactcert, model, model_path, Rng};
use impactcert::claim::place::PlaceEval;
use impactcert::cover::Boxd;
use impactcert::eval::context::{Extras, Loop, Place};
use serde_json::Value;
use std::path::Path;

/// The seed's task (α = 0.7, x* = 11, h = 31, gravity 1) with dimensionless gains (k, P, Q).
#[derive(Clone, Copy, Debug)]
struct Law {
    alpha: f64,
    xs: f64,
    h: f64,
    k: f64,
    p: f64,
    q: f64,
}

impl Law {
    fn seed(k: f64, p: f64, q: f64) -> Law {
        Law {
            alpha: 0.7,
            xs: 11.0,
            h: 31.0,
            k,
            p,
            q,
        }
    }
    fn params(&self) -> [f64; 6] {
        [self.alpha, self.xs, self.h, self.k, self.p, self.q]
    }
    /// κ0 + κ1(η_d − η), κ2, κ3 from the dimensionless gains (proofs/mirror-2d.md §5).
    fn kappa(&self, eta: f64) -> f64 {
        let a = self.alpha;
        (1.0 - a) / (1.0 + a) + self.k / ((1.0 + a) * self.h) * (self.h - eta)
    }
    fn kappa2(&self) -> f64 {
        self.p / (4.0 * (1.0 + self.alpha) * self.h)
    }
    fn kappa3(&self) -> f64 {
        self.q / ((1.0 + self.alpha) * (2.0 * self.h).sqrt())
    }
    /// The mirror reference angle of the bar for the puck state w = (x, z, ẋ, ż).
    fn theta_ref(&self, w: [f64; 4]) -> f64 {
        let eta = w[3] * w[3] / 2.0 + w[1];
        -self.kappa(eta) * (w[1] / w[0]).atan()
            + self.kappa2() * (w[0] - self.xs)
            + self.kappa3() * w[2]
    }
}

/// The puck's free flight for a time t (gravity 1 along −z).
fn fly(w: [f64; 4], t: f64) -> [f64; 4] {
    [
        w[0] + w[2] * t,
        w[1] + w[3] * t - t * t / 2.0,
        w[2],
        w[3] - t,
    ]
}

/// One impact and the flight to the next, from the physics: the puck at w is on the bar, which
/// is at θ_ref(w); the bar's angular velocity is dθ_ref(w(t))/dt along the flight that ends
/// (central difference); its point under the puck moves normal to the bar at ρθ̇; the normal
/// relative velocity is reversed and scaled by α; the next impact is the first time the puck's
/// polar angle crosses the (perfectly tracked) reference downward after the launch.
fn simulate(law: &Law, w: [f64; 4]) -> [f64; 4] {
    let theta = law.theta_ref(w);
    let d = 1e-5;
    let omega = (law.theta_ref(fly(w, d)) - law.theta_ref(fly(w, -d))) / (2.0 * d);
    let rho = (w[0] * w[0] + w[1] * w[1]).sqrt();
    let (c, s) = (theta.cos(), theta.sin());
    let (vpar, vperp) = (c * w[2] + s * w[3], -s * w[2] + c * w[3]);
    let u = rho * omega;
    let vperp2 = -law.alpha * vperp + (1.0 + law.alpha) * u;
    let w2 = [w[0], w[1], c * vpar - s * vperp2, s * vpar + c * vperp2];
    let gap = |t: f64| {
        let v = fly(w2, t);
        v[1].atan2(v[0]) - law.theta_ref(v)
    };
    let h = 1e-3;
    let mut t = h;
    while !(gap(t) > 0.0 && gap(t + h) <= 0.0) {
        t += h;
        assert!(t < 100.0, "no next impact from {w:?}");
    }
    let (mut a, mut b) = (t, t + h);
    for _ in 0..100 {
        let m = 0.5 * (a + b);
        if gap(m) > 0.0 {
            a = m;
        } else {
            b = m;
        }
    }
    fly(w2, 0.5 * (a + b))
}

/// The height z that puts (x, z, ẋ, ż) on the mirror surface (the puck on the bar at the
/// reference): the zero of atan(z/x) − θ_ref near 0, by Newton with a numerical slope.
fn on_surface(law: &Law, x: f64, xd: f64, zd: f64) -> [f64; 4] {
    let g = |z: f64| (z / x).atan() - law.theta_ref([x, z, xd, zd]);
    let mut z = 0.0;
    for _ in 0..50 {
        let e = 1e-7;
        z -= g(z) * 2.0 * e / (g(z + e) - g(z - e));
    }
    assert!(g(z).abs() < 1e-13);
    [x, z, xd, zd]
}

/// The certified image of w under the model's branch, and whether its requires hold.
fn image(pe: &PlaceEval, law: &Law, w: [f64; 4]) -> (Vec<inari::Interval>, bool) {
    let b = &pe.ctx.branches[0];
    let vals = pe.eval_point(&w, &law.params(), None);
    (
        b.image.iter().map(|s| vals[*s as usize]).collect(),
        pe.valid(&vals, b),
    )
}

#[test]
fn the_map_encloses_an_independent_simulation() {
    let m = model("mirror-2d.toml");
    let pe = PlaceEval::new(&m, Place::State, Loop::Open, &Extras::default()).expect("compiles");
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let zs = -(62f64).sqrt();
    let mut worst: f64 = 0.0;
    for i in 0..120 {
        let law = [
            Law::seed(0.5, 1.0, 1.0),
            Law::seed(0.4, 0.8, 0.5),
            Law::seed(0.5, 3.5, 0.0),
        ][i % 3];
        let w = on_surface(
            &law,
            11.0 + rng.range(-1.5, 1.5),
            rng.range(-0.4, 0.4),
            zs * (1.0 + rng.range(-0.1, 0.1)),
        );
        let (img, valid) = image(&pe, &law, w);
        assert!(valid, "the requires fail at {w:?} for {law:?}");
        assert!(
            img.iter().all(|v| !v.is_empty() && v.wid() < 1e-8),
            "no certified image at {w:?} for {law:?}: {img:?}"
        );
        let sim = simulate(&law, w);
        for (v, s) in img.iter().zip(sim) {
            let d = distance(*v, s) / (1.0 + s.abs());
            worst = worst.max(d);
            // The simulation's central difference is accurate to about 1e-10.
            assert!(
                d < 1e-8,
                "image {v:?} vs simulation {s} at {w:?} for {law:?}"
            );
        }
    }
    eprintln!("largest relative distance of the simulation from the certified image: {worst:e}");
}

#[test]
fn the_map_matches_the_reference_values_of_the_derivation() {
    let m = model("mirror-2d.toml");
    let pe = PlaceEval::new(&m, Place::State, Loop::Open, &Extras::default()).expect("compiles");
    let deadbeat = Law::seed(0.5, 1.0, 1.0);
    let paper = Law::seed(0.5, 1.0, 0.0);
    // proofs/mirror-2d.md §8: (gains, w, F(w)), 12 significant digits.
    let rows: [(Law, [f64; 4], [f64; 4]); 5] = [
        (
            deadbeat,
            [12.0, 0.5, 0.3, -7.5],
            [
                6.68206521539,
                -0.260030119967,
                -0.33813628613,
                -7.91192258343,
            ],
        ),
        (
            deadbeat,
            [10.0, -0.2, -0.2, -8.2],
            [
                11.9029936488,
                0.134740096919,
                0.121304355677,
                -7.82254246352,
            ],
        ),
        (
            deadbeat,
            [11.0, 0.0, 0.0, -7.0],
            [11.0, 0.0, 0.0, -7.73387096774],
        ),
        (
            paper,
            [12.0, 0.5, 0.3, -7.5],
            [
                6.68821361418,
                -0.116331385298,
                -0.33813628613,
                -7.89373938618,
            ],
        ),
        (
            paper,
            [10.0, -0.2, -0.2, -8.2],
            [
                11.9044102552,
                0.0433193439726,
                0.121304355677,
                -7.83422058022,
            ],
        ),
    ];
    for (law, w, f) in rows {
        let (img, valid) = image(&pe, &law, w);
        assert!(valid, "requires at {w:?}");
        for (v, r) in img.iter().zip(f) {
            assert!(
                distance(*v, r) <= 1e-10 * (1.0 + r.abs()),
                "F({w:?}) = {img:?}, reference {f:?}"
            );
        }
    }
}

#[test]
fn the_jacobian_at_the_one_juggle_is_the_closed_form() {
    let m = model("mirror-2d.toml");
    let pe = PlaceEval::new(&m, Place::State, Loop::Open, &Extras::default()).expect("compiles");
    let b = &pe.ctx.branches[0];
    for law in [
        Law::seed(0.4, 0.8, 0.5),
        Law::seed(0.5, 1.0, 1.0),
        Law::seed(0.7, 2.5, 0.3),
    ] {
        let (h, xs, v) = (law.h, law.xs, (2.0 * law.h).sqrt());
        let (k, p, q, t) = (law.k, law.p, law.q, 2.0 * v);
        let pt = |x: f64| inari::Interval::try_from((x, x)).unwrap();
        let params = Boxd::new(&law.params().map(|x| (x, x)));
        let vals = pe.eval_dual(&[pt(xs), pt(0.0), pt(0.0), pt(-v)], &params, None, &[]);
        let j: Vec<Vec<f64>> = b
            .image
            .iter()
            .map(|s| (0..4).map(|c| vals[*s as usize].d[c].mid()).collect())
            .collect();
        // proofs/mirror-2d.md §5 (g = 1).
        let closed = [
            [1.0, -8.0 * h / xs, t, 0.0],
            [p * xs / (8.0 * h), -(p + q), xs * (p + q) / (2.0 * v), 0.0],
            [0.0, -2.0 * v / xs, 1.0, 0.0],
            [
                p * xs / (8.0 * h * v),
                (2.0 * k - 1.0 - p - q) / v,
                q * xs / (2.0 * v * v),
                1.0 - 2.0 * k,
            ],
        ];
        for r in 0..4 {
            for c in 0..4 {
                assert!(
                    (j[r][c] - closed[r][c]).abs() < 1e-8 * (1.0 + closed[r][c].abs()),
                    "J[{r}][{c}] = {} vs {} for {law:?}",
                    j[r][c],
                    closed[r][c]
                );
            }
        }
        // The characteristic polynomial at λ = ±1 and at λ = 2: det(λI − J) against the product.
        let det = |l: f64| {
            let a: Vec<Vec<f64>> = (0..4)
                .map(|r| {
                    (0..4)
                        .map(|c| if r == c { l } else { 0.0 } - j[r][c])
                        .collect()
                })
                .collect();
            let m3 = |r: [usize; 3], c: [usize; 3]| {
                a[r[0]][c[0]] * (a[r[1]][c[1]] * a[r[2]][c[2]] - a[r[1]][c[2]] * a[r[2]][c[1]])
                    - a[r[0]][c[1]]
                        * (a[r[1]][c[0]] * a[r[2]][c[2]] - a[r[1]][c[2]] * a[r[2]][c[0]])
                    + a[r[0]][c[2]]
                        * (a[r[1]][c[0]] * a[r[2]][c[1]] - a[r[1]][c[1]] * a[r[2]][c[0]])
            };
            let rest = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];
            (0..4)
                .map(|c| [1.0, -1.0, 1.0, -1.0][c] * a[0][c] * m3([1, 2, 3], rest[c]))
                .sum::<f64>()
        };
        for l in [1.0, -1.0, 2.0] {
            let product = l * (l - (1.0 - 2.0 * k)) * (l * l - (2.0 - p - q) * l + (1.0 - q));
            assert!(
                (det(l) - product).abs() < 1e-7,
                "det({l}I - J) = {} vs {product}",
                det(l)
            );
        }
    }
}

/// Runs `impactcert prove` on the seed's task with the given gains (each a value or a range),
/// claims and further options: the exit code and the JSON report.
fn prove_with(
    dir: &Path,
    (k, p, q): (&str, &str, &str),
    claims: &str,
    extra: &[&str],
) -> (i32, Value) {
    let (m, out) = (model_path("mirror-2d.toml"), dir.to_str().unwrap());
    let (k, p, q) = (format!("k={k}"), format!("P={p}"), format!("Q={q}"));
    let args = [
        "prove",
        &m,
        "--param",
        "alpha=0.7",
        "--param",
        "xs=11",
        "--param",
        "h=31",
        "--param",
        &k,
        "--param",
        &p,
        "--param",
        &q,
        "--claims",
        claims,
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

/// The claims fixed-point and stable at the given gains (at most 64 tiles).
fn prove(dir: &Path, k: &str, p: &str, q: &str) -> (i32, Value) {
    prove_with(dir, (k, p, q), "fixed-point,stable", &["--max-tiles", "64"])
}

fn status<'a>(report: &'a Value, claim: &str) -> &'a str {
    report["claims"]
        .as_array()
        .and_then(|c| c.iter().find(|c| c["name"] == claim))
        .and_then(|c| c["status"].as_str())
        .unwrap_or("missing")
}

#[test]
fn stability_is_certified_inside_the_jury_region_and_refuted_beyond_it() {
    let dir = tempfile::tempdir().unwrap();
    for (k, p, q) in [
        ("0.4", "0.8", "0.5"),
        ("0.5", "0.5", "0.5"),
        ("0.9", "3", "0.4"),
    ] {
        let (code, r) = prove(dir.path(), k, p, q);
        assert_eq!((code, status(&r, "stable")), (0, "certified"), "{r}");
    }
    // A range of gains (tens of tiles: the Jacobian moves with k and Q).
    let (code, r) = prove(dir.path(), "0.39,0.41", "0.8", "0.49,0.51");
    assert_eq!((code, status(&r, "stable")), (0, "certified"), "{r}");
    let (code, r) = prove(dir.path(), "0.45,0.55", "2.5", "1,1.2");
    assert_eq!((code, status(&r, "stable")), (1, "refuted"), "{r}");
    // The paper's law: the horizontal eigenvalues are on the unit circle, neither rule applies.
    let (code, r) = prove(dir.path(), "0.5", "1", "0");
    assert_eq!((code, status(&r, "stable")), (3, "undecided"), "{r}");
    assert_eq!(status(&r, "fixed-point"), "certified");
    check_all(dir.path());
}

/// An invariant ellipsoid around the Krawczyk fixed point, on a small budget: certified and
/// valid, and `inspect --plot` draws its cover in the state plane around the fixed point; a claim
/// without covers is refused with one line (exit 2), not a panic.
#[test]
fn an_ellipsoid_around_the_krawczyk_fixed_point_is_certified_and_drawn() {
    let dir = tempfile::tempdir().unwrap();
    let (_, report) = prove_with(
        dir.path(),
        ("0.4", "0.8", "0.5"),
        "fixed-point,invariance",
        &["--max-boxes", "2048"],
    );
    assert_eq!(status(&report, "invariance"), "certified", "{report}");
    let zd = report["claims"][1]["proved"]["half_widths_percent_at_least"]["zd"]
        .as_str()
        .and_then(|s| s.parse::<f64>().ok())
        .unwrap_or(0.0);
    assert!(zd > 0.05, "zd half-width {zd} % of |zd*|");
    check_all(dir.path());
    let cert = report["certificate"].as_str().unwrap().to_string();
    let png = dir.path().join("invariance.png");
    let png_path = png.to_str().unwrap();
    let draw = |claim: &str| {
        impactcert(&[
            "inspect", &cert, "--claim", claim, "--axes", "x,zd", "--plot", png_path,
        ])
    };
    draw("invariance").expect(0);
    assert!(std::fs::metadata(&png)
        .map(|m| m.len() > 10_000)
        .unwrap_or(false));
    let err = draw("fixed-point").expect(2).stderr;
    assert!(err.contains("no cover to draw"), "{err}");
}
