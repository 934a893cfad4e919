//! End-to-end tests of `impactcert puck`: the binary is run as a user would run it.

use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_impactcert");

/// Small budgets so that each run takes a few seconds.
const FAST: [&str; 4] = ["--max-boxes", "4096", "--bisection-steps", "2"];

fn run(args: &[&str]) -> Output {
    Command::new(BIN)
        .arg("puck")
        .args(args)
        .output()
        .expect("the binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn example(dir: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "--alpha",
        "0.7",
        "--x",
        "11",
        "--apex",
        "31",
        "--out",
        dir.to_str().unwrap(),
    ];
    if !extra.contains(&"--poles") {
        args.extend_from_slice(&["--poles", "0.2,0.3,0.4,0.5"]);
    }
    args.extend_from_slice(&FAST);
    args.extend_from_slice(extra);
    run(&args)
}

fn certificate(dir: &Path) -> serde_json::Value {
    let bytes = std::fs::read(dir.join("puck_0.7_11_31.json")).expect("certificate written");
    serde_json::from_slice(&bytes).expect("certificate is JSON")
}

#[test]
fn the_example_is_certified_and_summarized_in_json() {
    let dir = tempfile::tempdir().unwrap();
    let o = example(dir.path(), &["--format", "json"]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    let s: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(s["fixed_point"], true);
    assert_eq!(s["controllable"], true);
    let rho = s["spectrum_radius"].as_f64().unwrap();
    assert!((0.5..0.5001).contains(&rho), "{rho}");
    assert!(s["radius"].as_f64().unwrap() > 0.0);
    let certified = s["zdot_halfwidth_percent"].as_f64().unwrap();
    let outer = s["outer_estimate_percent"].as_f64().unwrap();
    assert!(
        certified > 0.0 && certified <= outer,
        "{certified} vs {outer}"
    );
    let kappa = s["condition_number"].as_array().unwrap();
    assert!(kappa[0].as_f64().unwrap() > 1000.0);
    let c = certificate(dir.path());
    assert_eq!(c["format_version"], 1);
    assert_eq!(c["model"]["name"], "puck");
    let names: Vec<&str> = c["claims"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "fixed-point",
            "jacobians",
            "controllability",
            "spectrum",
            "containment"
        ]
    );
    for claim in c["claims"].as_array().unwrap() {
        assert_eq!(claim["status"], "certified", "{}", claim["name"]);
    }
    // The paper's A₁₂ is listed as a discrepancy.
    let d = &c["claims"][1]["paper_discrepancies"];
    assert_eq!(d.as_array().unwrap().len(), 1);
    assert_eq!(
        (
            d[0]["matrix"].as_str(),
            d[0]["row"].as_u64(),
            d[0]["col"].as_u64()
        ),
        (Some("A"), Some(1), Some(2))
    );
    // The containment tree decodes and its leaves cover the root.
    let ct = &c["claims"][4];
    let r = ct["r"].as_f64().unwrap();
    let root = impactcert::puck::containment::root(r);
    let leaves = impactcert::subdivision::leaves(root, ct["tree"].as_str().unwrap()).unwrap();
    assert_eq!(leaves.len() as u64, ct["leaves"].as_u64().unwrap());
    assert!(leaves.iter().all(|(_, l)| *l == b'o' || *l == b'c'));
    recheck(&c);
}

#[test]
fn the_text_report_names_every_claim() {
    let dir = tempfile::tempdir().unwrap();
    let o = example(dir.path(), &["--no-certificate"]);
    assert_eq!(o.status.code(), Some(0));
    let out = stdout(&o);
    for name in [
        "fixed-point",
        "jacobians",
        "controllability",
        "spectrum",
        "containment",
        "outer estimate",
    ] {
        assert!(out.contains(name), "{name} missing in\n{out}");
    }
    assert!(out.contains("A12"));
    assert!(
        std::fs::read_dir(dir.path()).unwrap().next().is_none(),
        "--no-certificate wrote a file"
    );
}

#[test]
fn the_certificate_is_the_same_for_any_number_of_threads() {
    let one = tempfile::tempdir().unwrap();
    let two = tempfile::tempdir().unwrap();
    assert_eq!(example(one.path(), &["--jobs", "1"]).status.code(), Some(0));
    assert_eq!(example(two.path(), &["--jobs", "2"]).status.code(), Some(0));
    let a = std::fs::read(one.path().join("puck_0.7_11_31.json")).unwrap();
    let b = std::fs::read(two.path().join("puck_0.7_11_31.json")).unwrap();
    assert!(a == b, "certificates differ between --jobs 1 and --jobs 2");
}

#[test]
fn the_papers_u_star_is_refuted() {
    let dir = tempfile::tempdir().unwrap();
    let o = example(dir.path(), &["--u-star", "paper"]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    let out = stdout(&o);
    let line = out.lines().find(|l| l.starts_with("fixed-point")).unwrap();
    assert!(
        line.contains("FAILED") && line.contains("refuted"),
        "{line}"
    );
    // It says plainly that the paper's u* gives no fixed point, with the nonzero residual, and
    // does not call w* "its only fixed point" in the same breath; zeros carry no sign.
    assert!(
        line.contains("the paper's u* = ([-2.000000e0, -2.000000e0], ")
            && line.contains("does not give a fixed point")
            && line.contains("× [-1.774802e1, -1.774801e1] ×")
            && line.contains("certified nonzero in z and ż"),
        "{line}"
    );
    assert!(!line.contains("only fixed point"), "{line}");
    assert!(
        !out.contains("-0.000000e0") && !out.contains("-0e"),
        "{out}"
    );
    let c = certificate(dir.path());
    assert_eq!(c["claims"][0]["status"], "failed");
    assert!(!c["claims"][0]["refuted_components"]
        .as_array()
        .unwrap()
        .is_empty());
}

#[test]
fn a_spectrum_outside_the_disk_fails_and_is_refuted() {
    let dir = tempfile::tempdir().unwrap();
    let o = example(dir.path(), &["--poles", "0.2,0.3,0.4,1.5"]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    let out = stdout(&o);
    let line = out.lines().find(|l| l.starts_with("spectrum")).unwrap();
    assert!(
        line.contains("FAILED") && line.contains("refuted"),
        "{line}"
    );
    // What failed comes first, not a bound that reads like the claim.
    let what = line["spectrum".len()..]
        .trim_start()
        .trim_start_matches("FAILED")
        .trim_start();
    assert!(
        what.starts_with(
            "not inside the unit disk (refuted): A + BK has a real eigenvalue in (1, 1.50000"
        ),
        "{line}"
    );
    assert!(
        line.contains("the requested pole 1.5 is outside the disk"),
        "{line}"
    );
    assert!(out
        .lines()
        .any(|l| l.starts_with("containment") && l.contains("FAILED")));
    let c = certificate(dir.path());
    assert_eq!(c["claims"][3]["status"], "failed");
    assert!(c["claims"][3]["rho_bar"].as_f64().unwrap() > 1.0);
    assert_eq!(c["claims"][3]["refutation"]["t"], 1.0);
}

#[test]
fn complex_conjugate_poles_are_placed_and_certified() {
    let dir = tempfile::tempdir().unwrap();
    let o = example(
        dir.path(),
        &["--poles", "0.3+0.2i,0.3-0.2i,0.4,0.5", "--format", "json"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    let s: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let rho = s["spectrum_radius"].as_f64().unwrap();
    assert!((0.5..0.5001).contains(&rho), "{rho}");
    let c = certificate(dir.path());
    assert_eq!(c["claims"][3]["poles"][0], serde_json::json!([0.3, 0.2]));
}

#[test]
fn controllability_is_certified_over_a_parameter_box() {
    let dir = tempfile::tempdir().unwrap();
    // The point run first: the box run must not overwrite its certificate.
    assert_eq!(example(dir.path(), &[]).status.code(), Some(0));
    let point = std::fs::read(dir.path().join("puck_0.7_11_31.json")).unwrap();
    let boxed = [
        "--alpha-range",
        "0.05,0.95",
        "--x-range",
        "5,20",
        "--apex-range",
        "10,40",
    ];
    let mut args = boxed.to_vec();
    args.extend_from_slice(&["--format", "json"]);
    let o = example(dir.path(), &args);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    let s: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(s["controllable"], true, "{}", stdout(&o));
    let b = &s["controllability_over_box"];
    assert_eq!(
        b["parameter_box"],
        serde_json::json!({"alpha": [0.05, 0.95], "x": [5.0, 20.0], "h": [10.0, 40.0]})
    );
    assert_eq!(b["certified"], true);
    assert!(b["parameter_boxes"].as_u64().unwrap() > 1000, "{b}");
    assert_eq!(b["failed_parameter_boxes"], 0);
    let name = "puck_0.7_11_31_box_0.05-0.95_5-20_10-40.json";
    assert!(
        s["certificate"].as_str().unwrap().ends_with(name),
        "{}",
        s["certificate"]
    );
    assert!(
        std::fs::read(dir.path().join("puck_0.7_11_31.json")).unwrap() == point,
        "the box run overwrote the point run's certificate"
    );
    let c: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join(name)).unwrap()).unwrap();
    let over = &c["claims"][2]["over_box"];
    assert_eq!(over["parameter_box"], b["parameter_box"]);
    assert_eq!(over["leaves"], b["parameter_boxes"]);
    // The text report states the box and its result on a line of its own.
    let mut args = boxed.to_vec();
    args.push("--no-certificate");
    let out = stdout(&example(dir.path(), &args));
    let line = out
        .lines()
        .find(|l| l.starts_with("parameter box"))
        .unwrap_or_else(|| panic!("no parameter-box line in\n{out}"));
    assert!(
        line.contains("certified")
            && line.contains("α ∈ [0.05, 0.95], x* ∈ [5, 20], h ∈ [10, 40]")
            && line.contains(&format!("all {} parameter boxes", over["leaves"])),
        "{line}"
    );
    let control = out
        .lines()
        .find(|l| l.starts_with("controllability"))
        .unwrap();
    assert!(
        control.contains("at the point and over the whole parameter box"),
        "{control}"
    );
}

#[test]
fn bad_input_is_rejected_with_one_line_and_nothing_written() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let cases: [&[&str]; 18] = [
        &["--alpha", "1.2"],
        &["--alpha", "0"],
        &["--alpha", "NaN"],
        &["--apex", "0"],
        &["--apex", "-3"],
        &["--x", "inf"],
        &["--poles", "0.1,0.2"],
        &["--poles", "0.1,x,0.3,0.4"],
        &["--poles", "0.3,0.3,0.3,0.1"],
        &["--poles", "0.3+0.2i,0.1,0.2,0.4"],
        &["--alpha-range", "0.9,0.1"],
        &["--plane", "1,2,3"],
        &["--gravity", "-9.81"],
        // The sweep's grid without --sweep, and what the sweep would ignore.
        &["--sweep-ratios", "0.5,1"],
        &["--sweep-alphas", "0.7"],
        &["--sweep", "--alpha-range", "0.1,0.2"],
        &["--sweep", "--plane", "0,30,-20,50"],
        &["--sweep", "--sweep-alphas", "1.5"],
    ];
    for args in cases {
        let mut all = vec!["--out", d];
        all.extend_from_slice(args);
        let o = run(&all);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stdout(&o));
        let err = stderr(&o);
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("impactcert: --"), "{args:?}: {err}");
    }
    assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none());
}

#[test]
fn the_sweep_writes_a_table_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(&[
        "--sweep",
        "--sweep-ratios",
        "0.5,1",
        "--sweep-alphas",
        "0.7",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let table = std::fs::read_to_string(dir.path().join("puck_sweep.csv")).unwrap();
    assert_eq!(table.lines().count(), 3);
    let png = std::fs::read(dir.path().join("puck_sweep.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let svg = std::fs::read_to_string(dir.path().join("puck_sweep.svg")).unwrap();
    assert!(svg.starts_with("<svg"));
    for line in table.lines().skip(1) {
        let cols: Vec<&str> = line.split(',').collect();
        let (default, best): (f64, f64) = (cols[2].parse().unwrap(), cols[3].parse().unwrap());
        assert!(default > 0.0 && best >= default, "{line}");
    }
}

#[test]
fn help_explains_units_and_defaults() {
    let o = run(&["--help"]);
    let h = stdout(&o);
    assert!(h.contains("normalized units g = 1"));
    assert!(h.contains("[0, 2x*] × [−h/2, 3h/2]"));
    assert!(h.contains("--sweep"));
    assert!(h.contains("puck_<α>_<x*>_<h>_box_<αlo>-<αhi>_<xlo>-<xhi>_<hlo>-<hhi>.json"));
    assert!(h.contains("only with --sweep"));
}

/// Re-checks a certificate from its JSON alone, following `proofs/puck-certificate-format.md`
/// (with the prover's own interval routines: this tests that the certificate carries everything
/// the format page says a checker needs, not the routines themselves).
fn recheck(c: &serde_json::Value) {
    use impactcert::interval::{pt, I};
    use impactcert::puck::containment::{self, Plane, Setup};
    use impactcert::puck::{controllability, imatrix, jacobian, lyapunov, task};
    use impactcert::subdivision as tree;
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    let m4 = |v: &serde_json::Value| -> [[f64; 4]; 4] {
        std::array::from_fn(|i| std::array::from_fn(|j| f(&v[i][j])))
    };
    let p = &c["parameters"];
    let (alpha, x, h) = (f(&p["alpha"]), f(&p["x"]), f(&p["h"]));
    let pbox = task::ParamBox::point(task::Task { alpha, x, h });
    let lin = jacobian::linearize(&pbox, task::UStar::Derived);
    // spectrum
    let sp = &c["claims"][3];
    let k: [[f64; 4]; 2] = std::array::from_fn(|i| std::array::from_fn(|j| f(&sp["k"][i][j])));
    let bk = imatrix::mul(&lin.b, &imatrix::from_f64(&k));
    let a_cl: [[I; 4]; 4] =
        std::array::from_fn(|i| std::array::from_fn(|j| lin.a[i][j] + bk[i][j]));
    let rho = f(&sp["rho_bar"]);
    assert!(rho < 1.0 && lyapunov::check_bound(&a_cl, &m4(&sp["p"]), rho));
    // controllability at the point
    let cm = controllability::controllability_matrix(&lin.a, &lin.b);
    let minor = controllability::minor(&cm);
    assert!(!minor.is_empty() && !minor.contains(0.0));
    // containment
    let ct = &c["claims"][4];
    let r = f(&ct["r"]);
    let [al, xi, hi] = pbox.sides();
    let setup = Setup {
        alpha: al,
        w_star: task::w_star(xi, hi),
        u_star: task::u_star(al, hi, task::UStar::Derived),
        k,
        l: m4(&ct["l"]),
        lambda: f(&ct["lambda"]),
        r,
        plane: Plane {
            x: [f(&ct["plane"]["x"][0]), f(&ct["plane"]["x"][1])],
            z: [f(&ct["plane"]["z"][0]), f(&ct["plane"]["z"][1])],
        },
        max_depth: 64,
    };
    assert!(containment::check_set(&setup).is_empty());
    let leaves = tree::leaves(containment::root(r), ct["tree"].as_str().unwrap()).unwrap();
    assert_eq!(leaves.len() as u64, ct["leaves"].as_u64().unwrap());
    // Floating-point sanity check of the theorem: orbits from sample points of S_r stay in S_r
    // and converge (this is not the proof, the leaves below are).
    let lmat = setup.l;
    let eta_of = |w: &[f64; 4], ws: &[f64; 4]| -> f64 {
        (0..4)
            .map(|i| {
                (i..4)
                    .map(|k| lmat[k][i] * (w[k] - ws[k]))
                    .sum::<f64>()
                    .powi(2)
            })
            .sum::<f64>()
            .sqrt()
    };
    let ws = setup.w_star.map(|v| v.mid());
    let sim = impactcert::puck::simulate::Loop {
        alpha,
        w_star: ws,
        u_star: setup.u_star.map(|v| v.mid()),
        k,
        plane: setup.plane,
    };
    let lt_inv = nalgebra::Matrix4::from_fn(|i, j| lmat[j][i])
        .try_inverse()
        .unwrap();
    let mut seed: u64 = 12345;
    for _ in 0..200 {
        let mut e = [0.0; 4];
        for v in e.iter_mut() {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            *v = (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
        }
        let n = e.iter().map(|v| v * v).sum::<f64>().sqrt();
        let eta = nalgebra::Vector4::from_column_slice(&e) * (0.999 * r / n);
        let y = lt_inv * eta;
        let mut w: [f64; 4] = std::array::from_fn(|i| ws[i] + y[i]);
        let mut d = eta_of(&w, &ws);
        for _ in 0..60 {
            w = sim.step(&w).expect("a physical impact inside the plane");
            let d2 = eta_of(&w, &ws);
            // Rounding of the state (|w*| ≈ 10) puts a floor of ~1e-14 under d.
            assert!(d2 <= setup.lambda * d + 1e-12, "{d2} > λ {d}");
            d = d2;
        }
    }
    for (b, letter) in leaves {
        let eta = b.sides();
        match letter {
            b'o' => {
                let q = containment::norm2(&eta);
                assert!(!q.is_empty() && q.inf() > pt(r).sqr().sup());
            }
            b'c' => {
                let y = containment::from_eta(&setup.l, &eta);
                assert!(containment::check_box(&setup, &y).is_none(), "{b:?}");
            }
            other => panic!("leaf letter {}", other as char),
        }
    }
}

#[test]
fn the_committed_certificate_rechecks_from_its_json() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("certificates/puck_0.7_11_31.json");
    let c: serde_json::Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    recheck(&c);
}

#[test]
fn the_committed_certificate_regenerates_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(&[
        "--alpha",
        "0.7",
        "--x",
        "11",
        "--apex",
        "31",
        "--poles",
        "0.2,0.3,0.4,0.5",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0));
    let fresh = std::fs::read(dir.path().join("puck_0.7_11_31.json")).unwrap();
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("certificates/puck_0.7_11_31.json");
    assert!(
        fresh == std::fs::read(committed).unwrap(),
        "certificates/puck_0.7_11_31.json is stale: regenerate it with \
         impactcert puck --alpha 0.7 --x 11 --apex 31 --poles 0.2,0.3,0.4,0.5 --out certificates"
    );
}
