//! The independent checker against puck certificates written by the prover (`impactcert puck`,
//! small budgets so that each check takes a fraction of a second): as written, and with every
//! object's keys reordered, they validate; every mutation that changes their meaning is
//! rejected with exit code 1 (or 2 for the common schema), with a one-line message.

mod common;
use common::reversed_keys;

use serde_json::Value;
use std::sync::OnceLock;

/// Runs `impactcert puck` (small budgets) into a fresh directory and returns the certificate.
fn prove(extra: &[&str]) -> Vec<u8> {
    let fixed = [
        "puck",
        "--alpha",
        "0.7",
        "--x",
        "11",
        "--apex",
        "31",
        "--max-boxes",
        "1024",
        "--bisection-steps",
        "1",
        "--format",
        "json",
    ];
    let (file, _dir) = common::prove_one(&[&fixed[..], extra].concat());
    // The one certificate written (a box run has its own name).
    let name = file.file_name().unwrap().to_str().unwrap().to_string();
    let boxed = extra.contains(&"--alpha-range");
    assert_eq!(name.contains("_box_"), boxed, "{name}");
    assert!(name.starts_with("puck_0.7_11_31"), "{name}");
    std::fs::read(&file).unwrap()
}

struct Base {
    /// Every claim certified, with a small parameter box for controllability.
    full: Vec<u8>,
    /// `--u-star paper`: the fixed-point claim refuted.
    paper: Vec<u8>,
    /// A pole outside the unit disk: spectrum refuted, containment not attempted.
    unstable: Vec<u8>,
}

fn base() -> &'static Base {
    static BASE: OnceLock<Base> = OnceLock::new();
    BASE.get_or_init(|| Base {
        full: prove(&[
            "--poles",
            "0.2,0.3,0.4,0.5",
            "--alpha-range",
            "0.6,0.8",
            "--x-range",
            "10,12",
            "--apex-range",
            "30,32",
        ]),
        paper: prove(&["--poles", "0.2,0.3,0.4,0.5", "--u-star", "paper"]),
        unstable: prove(&["--poles", "0.2,0.3,0.4,1.5"]),
    })
}

fn check(bytes: &[u8]) -> Result<impactcheck::Summary, impactcheck::Error> {
    impactcheck::check_bytes(bytes)
}

/// `bytes` must be rejected with `code`, in one line that contains `says`.
fn rejected(what: &str, code: i32, says: &str, bytes: &[u8]) {
    let e = match check(bytes) {
        Ok(s) => panic!("{what}: validated: {}", s.line("mutant")),
        Err(e) => e,
    };
    let message = e.to_string();
    assert_eq!(e.exit_code(), code, "{what}: exit code, message {message}");
    assert!(
        message.contains(says),
        "{what}: message does not say {says:?}: {message}"
    );
    assert!(!message.contains('\n'), "{what}: not one line: {message}");
}

fn mutated(base: &[u8], mutate: impl FnOnce(&mut Value)) -> Vec<u8> {
    let mut v: Value = serde_json::from_slice(base).unwrap();
    mutate(&mut v);
    serde_json::to_vec_pretty(&v).unwrap()
}

/// Claim `i` (fixed-point, jacobians, controllability, spectrum, containment).
fn claim(v: &mut Value, i: usize) -> &mut Value {
    &mut v["claims"][i]
}

fn scale(x: &mut Value, f: f64) {
    *x = Value::from(x.as_f64().unwrap() * f);
}

#[test]
fn certificates_validate_as_written_and_reordered() {
    let b = base();
    let s = check(&b.full).unwrap();
    let line = s.line("full");
    assert!(s.claims.iter().all(|c| c.certified), "{line}");
    assert!(line.contains("puck α = 0.7, x* = 11, h = 31"), "{line}");
    assert!(
        line.contains("; controllability over α ∈ [0.6, 0.8], x* ∈ [10, 12], h ∈ [30, 32] ("),
        "{line}"
    );
    let paper = check(&base().paper).unwrap().line("paper");
    assert!(!paper.contains("controllability over"), "{paper}");
    assert!(s.stats.proved > 100, "{line}");
    let v: Value = serde_json::from_slice(&b.full).unwrap();
    let mut text = String::new();
    reversed_keys(&v, &mut text);
    assert!(check(text.as_bytes()).is_ok(), "reversed keys");
    assert!(check(&serde_json::to_vec(&v).unwrap()).is_ok(), "compact");
    // The paper's u*: the fixed-point claim fails with a certified refutation, the rest holds.
    let line = check(&b.paper).unwrap().line("paper");
    assert!(
        line.contains("fixed-point failed (refuted: f(w*, u*) − w* ≠ 0 in z, ż for the paper u*)"),
        "{line}"
    );
    assert!(line.contains("containment certified"), "{line}");
    let line = check(&b.unstable).unwrap().line("unstable");
    assert!(
        line.contains("spectrum failed (refuted: a real eigenvalue beyond 1)"),
        "{line}"
    );
    assert!(line.contains("containment failed"), "{line}");
}

#[test]
fn containment_mutations() {
    let full = &base().full;
    let c = 4;
    rejected(
        "r changed",
        1,
        "root",
        &mutated(full, |v| scale(&mut claim(v, c)["r"], 1.01)),
    );
    let doubled = mutated(full, |v| {
        let ct = claim(v, c);
        let r = 2.0 * ct["r"].as_f64().unwrap();
        ct["r"] = r.into();
        ct["root"] = serde_json::json!([[-r, r], [-r, r], [-r, r], [-r, r]]);
    });
    rejected("r doubled with its root", 1, "leaf 'c' at path", &doubled);
    rejected(
        "an off-diagonal entry of L",
        1,
        "leaf",
        &mutated(full, |v| scale(&mut claim(v, c)["l"][1][0], 1.5)),
    );
    rejected(
        "L44 doubled",
        1,
        "zdot_halfwidth_percent",
        &mutated(full, |v| scale(&mut claim(v, c)["l"][3][3], 2.0)),
    );
    rejected(
        "L not triangular",
        1,
        "lower triangular",
        &mutated(full, |v| claim(v, c)["l"][0][1] = 1e-9.into()),
    );
    rejected(
        "λ smaller",
        1,
        "(h)",
        &mutated(full, |v| claim(v, c)["lambda"] = 0.5.into()),
    );
    rejected(
        "λ = 1",
        1,
        "0 < λ < 1",
        &mutated(full, |v| claim(v, c)["lambda"] = 1.0.into()),
    );
    rejected(
        "half-width raised",
        1,
        "zdot_halfwidth_percent",
        &mutated(full, |v| {
            scale(&mut claim(v, c)["zdot_halfwidth_percent"], 1.001)
        }),
    );
    rejected(
        "k differs",
        1,
        "spectrum claim's k",
        &mutated(full, |v| scale(&mut claim(v, c)["k"][0][1], 1.0 + 1e-12)),
    );
    rejected(
        "plane narrowed",
        1,
        "(d) x in the plane",
        &mutated(full, |v| {
            claim(v, c)["plane"]["x"] = serde_json::json!([10.999, 11.001])
        }),
    );
    // The S_r cover: a box of it (the root), a leaf letter, a split, a dropped leaf, counts.
    let tree = |v: &mut Value| claim(v, c)["tree"].as_str().unwrap().to_string();
    rejected(
        "a side of the root",
        1,
        "root",
        &mutated(full, |v| scale(&mut claim(v, c)["root"][2][1], 0.5)),
    );
    let to_o = mutated(full, |v| {
        let t = tree(v).replacen('c', "o", 1);
        claim(v, c)["tree"] = t.into();
    });
    rejected("'c' leaf as 'o'", 1, "Σ η² > r²", &to_o);
    let split = mutated(full, |v| {
        let t = tree(v);
        let i = t.find(|ch: char| ch.is_ascii_digit()).unwrap();
        let d = (t.as_bytes()[i] - b'0' + 1) % 4;
        claim(v, c)["tree"] = format!("{}{d}{}", &t[..i], &t[i + 1..]).into();
    });
    rejected("first split along another side", 1, "", &split);
    let dropped = mutated(full, |v| {
        let mut t = tree(v);
        t.pop();
        claim(v, c)["tree"] = t.into();
    });
    rejected("last leaf dropped", 1, "tree code ends", &dropped);
    rejected(
        "x leaf",
        1,
        "not allowed",
        &mutated(full, |v| {
            let t = tree(v).replacen('o', "x", 1);
            claim(v, c)["tree"] = t.into();
        }),
    );
    rejected(
        "leaves count",
        1,
        "leaves, depth",
        &mutated(full, |v| {
            let n = claim(v, c)["leaves"].as_u64().unwrap();
            claim(v, c)["leaves"] = (n - 1).into();
        }),
    );
    rejected(
        "null radius",
        1,
        "r is null",
        &mutated(full, |v| claim(v, c)["r"] = Value::Null),
    );
}

#[test]
fn spectrum_and_fixed_point_mutations() {
    let full = &base().full;
    rejected(
        "spectral bound below the spectrum",
        1,
        "Cholesky",
        &mutated(full, |v| claim(v, 3)["rho_bar"] = 0.45.into()),
    );
    rejected(
        "spectral bound 1",
        1,
        "not in (0, 1)",
        &mutated(full, |v| claim(v, 3)["rho_bar"] = 1.0.into()),
    );
    rejected(
        "P not symmetric",
        1,
        "not symmetric",
        &mutated(full, |v| scale(&mut claim(v, 3)["p"][0][1], 1.0 + 1e-9)),
    );
    rejected(
        "P entry",
        1,
        "P > 0",
        &mutated(full, |v| scale(&mut claim(v, 3)["p"][3][3], -1.0)),
    );
    fn kraw(v: &mut Value) -> &mut Value {
        &mut claim(v, 0)["krawczyk"]
    }
    // A box 10⁶ times smaller still proves the fixed point (at 128 bits), a point box cannot.
    let shrunk = |f: f64| {
        mutated(full, |v| {
            let k = kraw(v);
            for i in 0..4 {
                let m = k["centre"][i].as_f64().unwrap();
                let w = k["box"][i][1].as_f64().unwrap() - m;
                k["box"][i] = serde_json::json!([m - f * w, m + f * w]);
            }
        })
    };
    assert!(check(&shrunk(1e-6)).is_ok());
    rejected("Krawczyk box shrunk to a point", 1, "𝒦(X)_0", &shrunk(0.0));
    let moved = mutated(full, |v| {
        let k = kraw(v);
        let w = k["box"][0][1].as_f64().unwrap() - k["box"][0][0].as_f64().unwrap();
        for j in 0..2 {
            k["box"][0][j] = (k["box"][0][j].as_f64().unwrap() + 0.75 * w).into();
        }
        k["centre"][0] = (k["box"][0][0].as_f64().unwrap() + 0.5 * w).into();
    });
    rejected("Krawczyk box moved off w*", 1, "𝒦(X)_0", &moved);
    rejected(
        "centre outside",
        1,
        "centre",
        &mutated(full, |v| scale(&mut kraw(v)["centre"][0], 2.0)),
    );
    rejected(
        "preconditioner",
        1,
        "𝒦(X)_",
        &mutated(full, |v| kraw(v)["preconditioner"][0][0] = 0.0.into()),
    );
    rejected(
        "no Krawczyk box",
        1,
        "without a Krawczyk box",
        &mutated(full, |v| *kraw(v) = Value::Null),
    );
    let no_box = mutated(full, |v| {
        *kraw(v) = Value::Null;
        claim(v, 0)["status"] = "failed".into();
    });
    rejected(
        "containment without the fixed point",
        1,
        "Krawczyk",
        &no_box,
    );
    rejected(
        "a false refutation",
        1,
        "component 0",
        &mutated(full, |v| {
            claim(v, 0)["refuted_components"] = serde_json::json!([0])
        }),
    );
    let paper = &base().paper;
    rejected(
        "the paper's u* certified",
        1,
        "not a fixed point",
        &mutated(paper, |v| claim(v, 0)["status"] = "certified".into()),
    );
    rejected(
        "the paper's x residual",
        1,
        "component 0",
        &mutated(paper, |v| {
            claim(v, 0)["refuted_components"] = serde_json::json!([0, 1, 3])
        }),
    );
    let unstable = &base().unstable;
    rejected(
        "a certified spectrum with a refutation",
        1,
        "lists a refutation",
        &mutated(full, |v| {
            claim(v, 3)["refutation"] = serde_json::json!({"t": 1.0, "char_poly_at_t": null})
        }),
    );
    rejected(
        "refutation inside the disk",
        1,
        "outside the open unit disk",
        &mutated(unstable, |v| claim(v, 3)["refutation"]["t"] = 0.5.into()),
    );
    rejected(
        "refutation at −1",
        1,
        "det(-1 I − A_cl) < 0",
        &mutated(unstable, |v| claim(v, 3)["refutation"]["t"] = (-1.0).into()),
    );
}

#[test]
fn jacobian_and_controllability_mutations() {
    let full = &base().full;
    rejected(
        "A12 narrowed",
        1,
        "A12",
        &mutated(full, |v| {
            let hi = claim(v, 1)["a"][0][1][1].as_f64().unwrap();
            claim(v, 1)["a"][0][1] = serde_json::json!([hi, hi]);
        }),
    );
    let false_discrepancy = mutated(full, |v| {
        let d = serde_json::json!({"matrix": "A", "row": 1, "col": 1, "ad": [1.0, 1.0], "paper": [1.0, 1.0]});
        claim(v, 1)["paper_discrepancies"]
            .as_array_mut()
            .unwrap()
            .push(d);
    });
    rejected("a false discrepancy", 1, "A11 differs", &false_discrepancy);
    rejected(
        "paper determinant",
        1,
        "determinant differs",
        &mutated(full, |v| {
            claim(v, 2)["paper_determinant_consistent"] = false.into()
        }),
    );
    rejected(
        "minor columns",
        1,
        "minor_columns",
        &mutated(full, |v| {
            claim(v, 2)["minor_columns"] = serde_json::json!([0, 1, 2, 3])
        }),
    );
    rejected(
        "a right entry called wrong",
        1,
        "(4, 1) differs",
        &mutated(full, |v| {
            let e =
                serde_json::json!({"row": 4, "col": 1, "ad": [-1.0, -1.0], "paper": [-1.0, -1.0]});
            claim(v, 2)["paper_b_a2b_wrong"]
                .as_array_mut()
                .unwrap()
                .push(e);
        }),
    );
    let failed_claim = mutated(full, |v| {
        claim(v, 2)["status"] = "failed".into();
        let e = serde_json::json!({"row": 4, "col": 1, "ad": [-1.0, -1.0], "paper": [-1.0, -1.0]});
        claim(v, 2)["paper_b_a2b_wrong"]
            .as_array_mut()
            .unwrap()
            .push(e);
    });
    rejected(
        "a wrong entry in a failed claim",
        1,
        "(4, 1) differs",
        &failed_claim,
    );
    rejected(
        "κ narrowed",
        1,
        "kappa",
        &mutated(full, |v| {
            scale(&mut claim(v, 2)["condition_number"]["kappa"][1], 0.999)
        }),
    );
    rejected(
        "t_max too small",
        1,
        "t_max I",
        &mutated(full, |v| {
            scale(&mut claim(v, 2)["condition_number"]["t_max"], 0.9)
        }),
    );
    fn ob(v: &mut Value) -> &mut Value {
        &mut claim(v, 2)["over_box"]
    }
    rejected(
        "root α side",
        1,
        "root's α side",
        &mutated(full, |v| ob(v)["root"][0][0] = 0.61.into()),
    );
    rejected(
        "root x̃ side",
        1,
        "root's x̃ side",
        &mutated(full, |v| scale(&mut ob(v)["root"][1][0], 1.01)),
    );
    rejected(
        "α box reaching 0",
        1,
        "parameter_box",
        &mutated(full, |v| ob(v)["parameter_box"]["alpha"][0] = 0.0.into()),
    );
    rejected(
        "box failed",
        1,
        "over_box is failed",
        &mutated(full, |v| ob(v)["status"] = "failed".into()),
    );
    rejected(
        "leaf letter",
        1,
        "not allowed",
        &mutated(full, |v| {
            let t = ob(v)["tree"].as_str().unwrap().replacen('n', "o", 1);
            ob(v)["tree"] = t.into();
        }),
    );
}

#[test]
fn names_parameters_and_schema() {
    let full = &base().full;
    rejected(
        "claim renamed",
        1,
        "claims [",
        &mutated(full, |v| claim(v, 4)["name"] = "contraction".into()),
    );
    let swapped = mutated(full, |v| v["claims"].as_array_mut().unwrap().swap(0, 1));
    rejected("claims out of order", 1, "in this order", &swapped);
    rejected(
        "a claim dropped",
        1,
        "claims [",
        &mutated(full, |v| {
            v["claims"].as_array_mut().unwrap().pop();
        }),
    );
    rejected(
        "α changed",
        1,
        "ρ̄²P",
        &mutated(full, |v| v["parameters"]["alpha"] = 0.71.into()),
    );
    for (key, x, says) in [
        ("x", 11.5, "krawczyk: 𝒦(X)_0"),
        ("h", 31.5, "krawczyk: 𝒦(X)_"),
    ] {
        rejected(
            key,
            1,
            "ρ̄²P",
            &mutated(full, |v| v["parameters"][key] = x.into()),
        );
        // Without the spectrum claim (failed, so not checked), the Krawczyk box catches it.
        let unchecked = mutated(full, |v| {
            v["parameters"][key] = x.into();
            claim(v, 3)["status"] = "failed".into();
        });
        rejected(key, 1, says, &unchecked);
    }
    rejected(
        "α outside (0, 1)",
        1,
        "need 0 < α < 1",
        &mutated(full, |v| v["parameters"]["alpha"] = 1.2.into()),
    );
    rejected(
        "another model",
        1,
        "model",
        &mutated(full, |v| v["model"]["gravity"] = 9.81.into()),
    );
    rejected(
        "unknown top-level key",
        2,
        "unknown field",
        &mutated(full, |v| v["extra"] = 1.into()),
    );
    rejected(
        "unknown claim key",
        1,
        "unknown field",
        &mutated(full, |v| claim(v, 4)["extra"] = 1.into()),
    );
    rejected(
        "\"inf\" radius",
        1,
        "record",
        &mutated(full, |v| claim(v, 4)["r"] = "inf".into()),
    );
    let text = String::from_utf8(full.clone()).unwrap();
    let dup = text.replacen("\"lambda\":", "\"lambda\": 0.5, \"lambda\":", 1);
    rejected("duplicate key", 1, "duplicate field", dup.as_bytes());
    rejected("truncated", 2, "", &full[..full.len() / 2]);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
    /// No single-byte change of a puck certificate panics the checker (it validates, is
    /// rejected or is malformed).
    #[test]
    fn no_byte_mutation_panics(i in 0usize..1 << 20, byte in proptest::prelude::any::<u8>()) {
        let mut b = base().full.clone();
        let i = i % b.len();
        b[i] = byte;
        let _ = check(&b);
    }
}

#[test]
fn statements_must_be_the_claims() {
    let b = base();
    for (i, name) in [
        "fixed-point",
        "jacobians",
        "controllability",
        "spectrum",
        "containment",
    ]
    .iter()
    .enumerate()
    {
        let m = mutated(&b.full, |v| claim(v, i)["statement"] = "anything".into());
        rejected(&format!("{name} restated"), 1, "is not the", &m);
    }
    let m = mutated(&b.unstable, |v| {
        claim(v, 3)["statement"] = "rho(A + B K) < rho_bar < 1".into()
    });
    rejected("a failed spectrum restated", 1, "is not the", &m);
}
