//! Claim kind `basin` (`proofs/basin.md`), end to end: the prover certifies it, the independent
//! checker re-validates it and rejects tampered shells, an under-budgeted run is undecided, and
//! the certified basins agree with what is known without our code — the one-degree-of-freedom
//! mirror law's closed-form map and physical domain (`proofs/mirror-1d.md` §5), and the puck
//! juggler simulated from the physics (free flight under gravity, Newton's restitution law on
//! the bar's normal) for orbits started on the basin's boundary.

use crate::common::{
    check_all, f, impactcert, matrix, model_path, norm_lt, puck_return, solve_lt, Rng,
};
use impactcheck::{check_inner, Verdict};
use serde_json::Value;
use std::path::Path;

fn prove(dir: &Path, args: &[&str], code: i32) -> (Value, Value) {
    let out = dir.to_str().unwrap();
    let report = impactcert(&[args, &["-q", "--format", "json", "--out", out]].concat())
        .expect(code)
        .json();
    let file = report["certificate"]
        .as_str()
        .expect("a certificate")
        .to_string();
    let cert = serde_json::from_slice(&std::fs::read(file).unwrap()).unwrap();
    (report, cert)
}

/// `prove models/mirror-1d.toml` at α = 0.5, η_d = 1 for κ1 (a value or LO,HI), claim basin.
fn mirror_1d(dir: &Path, kappa1: &str, code: i32) -> (Value, Value) {
    let m = model_path("mirror-1d.toml");
    let k = format!("kappa1={kappa1}");
    let args = [
        "prove",
        &m,
        "--param",
        "alpha=0.5",
        "--param",
        "eta_d=1",
        "--param",
        &k,
        "--claims",
        "basin",
    ];
    prove(dir, &args, code)
}

fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap()
}

fn claim<'a>(v: &'a Value, name: &str) -> &'a Value {
    v["claims"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap_or_else(|| panic!("no claim {name}"))
}

/// The mirror law with one degree of freedom at α = 0.5, η_d = 1 over κ1 ∈ [0.1, 0.5]: the basin
/// is certified and re-checked; its interval lies in the physical domain
/// D = (0, η_d + 1/((1 + α)κ1)) for every κ1 of the range (the closed form of §5: nothing outside
/// D returns), and every orbit of the closed-form map F(η) = η(1 + (1 + α)κ1(η_d − η))² from its
/// ends enters the contracting interval within the certified number of returns.
#[test]
fn the_mirror_laws_basin_is_certified_and_agrees_with_the_closed_form() {
    let dir = tempdir();
    let (report, cert) = mirror_1d(dir.path(), "0.1,0.5", 0);
    assert_eq!(claim(&report, "basin")["status"], "certified");
    check_all(dir.path());
    let pct = f(&claim(&report, "basin")["proved"]["half_widths_percent_at_least"]["eta"]);
    // Wider than the ranked box graph's set of ±20 %, and inside D (whose lower end is η = 0).
    assert!((20.0..100.0).contains(&pct), "{pct}");
    let (alpha, eta_d) = (0.5, 1.0);
    for rec in claim(&cert, "basin")["tiles"]["records"]
        .as_array()
        .unwrap()
    {
        let d = &rec["data"];
        let h = f(&d["half_widths"][0]);
        let (l, r0) = (matrix(&d["L"]), f(&d["radii"][0]));
        assert!(h * l[0][0] <= r0 * (1.0 + 1e-12));
        let (le, re) = (matrix(&d["into"]["L"]), f(&d["into"]["radius"]));
        let n = d["returns"].as_u64().unwrap() as usize;
        let bx = tile_box(&cert, rec);
        for k1 in [bx.0, 0.5 * (bx.0 + bx.1), bx.1] {
            assert!(
                eta_d + h < eta_d + 1.0 / ((1.0 + alpha) * k1),
                "κ1 = {k1}: beyond D"
            );
            for start in [eta_d - h, eta_d + h] {
                let mut eta = start;
                for _ in 0..n {
                    let m = 1.0 + (1.0 + alpha) * k1 * (eta_d - eta);
                    assert!(m > 0.0, "κ1 = {k1}: the puck does not leave upward");
                    eta *= m * m;
                }
                assert!(
                    norm_lt(&le, &[eta - eta_d]) <= re * (1.0 + 1e-9),
                    "κ1 = {k1}, η₀ = {start}: not in the contracting interval after {n} returns"
                );
            }
        }
    }
}

/// The parameter box of a tile record (in tree order, from the certificate's tiles).
fn tile_box(cert: &Value, rec: &Value) -> (f64, f64) {
    let c = claim(cert, "basin");
    let recs = c["tiles"]["records"].as_array().unwrap();
    let k = recs.iter().position(|r| r == rec).unwrap();
    let boxes: Vec<&Value> = c["outcomes"]["certified"]
        .as_array()
        .unwrap()
        .iter()
        .collect();
    // The certified outcome is merged along the first parameter; κ1 is the second, so the tiles
    // are listed one by one (α and η_d are points).
    assert_eq!(boxes.len(), recs.len());
    (f(&boxes[k][1][0]), f(&boxes[k][1][1]))
}

/// Tampered shells are rejected, and never panic the checker: the innermost radius pushed out
/// of the contracting interval, the number of returns, a radius without its cover's root, a
/// missing shell, and nonsense radii.
#[test]
fn tampered_basins_are_rejected() {
    let dir = tempdir();
    let (_, cert) = mirror_1d(dir.path(), "0.3", 0);
    let k = cert["claims"]
        .as_array()
        .unwrap()
        .iter()
        .position(|c| c["name"] == "basin")
        .unwrap();
    let check = |v: &Value| check_inner(&serde_json::to_vec(v).unwrap());
    assert!(
        matches!(check(&cert).verdict, Verdict::Valid),
        "{}",
        check(&cert).message
    );
    let rec = format!("/claims/{k}/tiles/records/0");
    type Edit<'a> = Box<dyn Fn(&mut Value) + 'a>;
    let edits: Vec<(&str, Edit)> = vec![
        (
            "innermost radius doubled",
            Box::new(|v: &mut Value| {
                let r = v
                    .pointer_mut(&format!("{rec}/data/radii"))
                    .unwrap()
                    .as_array_mut()
                    .unwrap();
                let last = r.len() - 1;
                r[last] = Value::from(2.0 * r[last].as_f64().unwrap());
            }),
        ),
        (
            "returns + 1",
            Box::new(|v: &mut Value| {
                let n = v.pointer_mut(&format!("{rec}/data/returns")).unwrap();
                *n = Value::from(n.as_u64().unwrap() + 1);
            }),
        ),
        (
            "outer radius grown",
            Box::new(|v: &mut Value| {
                let r = v.pointer_mut(&format!("{rec}/data/radii/0")).unwrap();
                *r = Value::from(1.5 * r.as_f64().unwrap());
            }),
        ),
        (
            "a shell removed",
            Box::new(|v: &mut Value| {
                v.pointer_mut(&format!("{rec}/covers"))
                    .unwrap()
                    .as_array_mut()
                    .unwrap()
                    .pop();
            }),
        ),
        (
            "no radii",
            Box::new(|v: &mut Value| {
                *v.pointer_mut(&format!("{rec}/data/radii")).unwrap() = Value::Array(vec![]);
            }),
        ),
        (
            "the shells' L emptied",
            Box::new(|v: &mut Value| {
                *v.pointer_mut(&format!("{rec}/data/L")).unwrap() = Value::Array(vec![]);
            }),
        ),
        (
            "a negative half-width",
            Box::new(|v: &mut Value| {
                *v.pointer_mut(&format!("{rec}/data/half_widths/0")).unwrap() = Value::from(-1.0);
            }),
        ),
        (
            "a negative radius",
            Box::new(|v: &mut Value| {
                *v.pointer_mut(&format!("{rec}/data/radii/1")).unwrap() = Value::from(-1.0);
            }),
        ),
        (
            "the shell's image bound widened",
            Box::new(|v: &mut Value| {
                // Radii scaled together with their roots: the covers' leaves no longer prove.
                let r = v
                    .pointer_mut(&format!("{rec}/data/radii"))
                    .unwrap()
                    .as_array_mut()
                    .unwrap();
                for x in r.iter_mut() {
                    *x = Value::from(8.0 * x.as_f64().unwrap());
                }
            }),
        ),
    ];
    for (what, edit) in edits {
        let mut t = cert.clone();
        edit(&mut t);
        let c = check(&t);
        assert!(
            matches!(c.verdict, Verdict::Rejected | Verdict::Malformed),
            "{what}: accepted"
        );
        assert!(
            !c.message.contains("panicked") && !c.message.contains("internal error"),
            "{what}: {}",
            c.message
        );
    }
}

/// A contraction that is not proved leaves the basin undecided, and says why (κ1 beyond the
/// stable range, 2/3 here: `proofs/mirror-1d.md` §4).
#[test]
fn a_basin_without_a_contracting_ellipsoid_is_undecided() {
    let dir = tempdir();
    let (report, _) = mirror_1d(dir.path(), "1.3", 3);
    let b = claim(&report, "basin");
    assert_eq!(b["status"], "undecided");
    let reason = b["undecided_tiles"][0]["reason"].as_str().unwrap();
    assert!(reason.contains("contracting"), "{reason}");
    check_all(dir.path());
}

/// The puck's linear controller at the seed's experiment: a certified basin (a small budget, so
/// that the test is quick; the committed certificate `certificates/basin/…` reaches 10.5 %), its
/// figure in the JSON summary as `attraction_halfwidth_percent`, and 400 orbits simulated from
/// the physics, started on the basin's boundary: every return is physical and in the plane, the
/// orbit is inside the contracting ellipsoid after the certified number of returns, and it
/// converges to w*.
#[test]
fn the_pucks_basin_holds_in_simulation() {
    let dir = tempdir();
    let args = [
        "puck",
        "--alpha",
        "0.7",
        "--x",
        "11",
        "--apex",
        "31",
        "--poles",
        "0.2,0.3,0.4,0.5",
        "--claims",
        "attraction",
        "--max-boxes",
        "160000",
    ];
    let (report, cert) = prove(dir.path(), &args, 0);
    let a = claim(&report, "attraction");
    assert_eq!(a["status"], "certified");
    let pct = f(&a["proved"]["half_widths_percent_at_least"]["zd"]);
    assert_eq!(f(&report["attraction_halfwidth_percent"]), pct);
    let contracting =
        f(&claim(&report, "containment")["proved"]["half_widths_percent_at_least"]["zd"]);
    assert!(pct > contracting, "{pct} ≤ {contracting}");
    let d = &claim(&cert, "attraction")["tiles"]["records"][0]["data"];
    let (l, r0, n) = (
        matrix(&d["L"]),
        f(&d["radii"][0]),
        d["returns"].as_u64().unwrap(),
    );
    let (le, re, k) = (
        matrix(&d["into"]["L"]),
        f(&d["into"]["radius"]),
        matrix(&d["into"]["gain"]),
    );
    let (alpha, xs, h): (f64, f64, f64) = (0.7, 11.0, 31.0);
    let zs = -(2.0 * h).sqrt();
    let (ws, us) = (
        [xs, 0.0, 0.0, zs],
        [-2.0 * zs, -(1.0 - alpha) * zs / (1.0 + alpha)],
    );
    let mut rng = Rng(0x5eed_ba51);
    for _ in 0..400 {
        let g: Vec<f64> = (0..4).map(|_| rng.range(-1.0, 1.0)).collect();
        let norm = g.iter().map(|x| x * x).sum::<f64>().sqrt();
        let y: Vec<f64> = g.iter().map(|x| r0 * (1.0 - 1e-9) * x / norm).collect();
        let z = solve_lt(&l, &y);
        let mut w = [ws[0] + z[0], ws[1] + z[1], ws[2] + z[2], ws[3] + z[3]];
        for step in 0..300 {
            if step as u64 == n {
                let dz: Vec<f64> = (0..4).map(|i| w[i] - ws[i]).collect();
                assert!(
                    norm_lt(&le, &dz) <= re * (1.0 + 1e-9),
                    "not in E after {n} returns"
                );
            }
            let u: Vec<f64> = (0..2)
                .map(|i| us[i] + (0..4).map(|j| k[i][j] * (w[j] - ws[j])).sum::<f64>())
                .collect();
            w = puck_return(w, [u[0], u[1]], alpha, xs, h)
                .unwrap_or_else(|e| panic!("return {step}: {e}"));
        }
        assert!(
            (0..4).all(|i| (w[i] - ws[i]).abs() < 1e-9 * (1.0 + ws[i].abs())),
            "{w:?}"
        );
    }
}
