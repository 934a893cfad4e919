//! The independent checker against real certificates written by the prover: as written they
//! validate (also reformatted and with keys reordered), and every mutation that changes their
//! meaning is rejected with exit code 1 (rejected) or 2 (malformed), through one helper.

mod common;
use common::reversed_keys;

use proptest::prelude::*;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Runs `impactcert verify ARGS` into a fresh directory and returns the one certificate it wrote.
fn prove(args: &[&str]) -> (PathBuf, tempfile::TempDir) {
    common::prove_one(&[&["verify"], args].concat())
}

/// The claims of the random-tile test (attraction has its own).
const CLAIMS: &str = "energy-loss,invariance,contraction";

struct Base {
    /// α ∈ [0, 0.3333], all four claims, every tile certified.
    full: Vec<u8>,
    /// energy-loss with the paper's bound on [0.2, 0.25]: failed tiles with witnesses.
    paper: Vec<u8>,
    /// The point range [0.25, 0.25].
    point: Vec<u8>,
    /// attraction on [0.3, 0.32]: one certified tile with ranks up to 9.
    ranked: Vec<u8>,
    /// attraction on [0.4, 0.41]: two tiles refuted by certified period-2 orbits.
    refuted: Vec<u8>,
    /// attraction on [0.3, 0.34]: certified, failed and refuted tiles.
    mixed: Vec<u8>,
}

fn base() -> &'static Base {
    static BASE: OnceLock<Base> = OnceLock::new();
    BASE.get_or_init(|| {
        let read = |args: &[&str]| {
            let (p, _dir) = prove(args);
            std::fs::read(p).unwrap()
        };
        Base {
            full: read(&["--alpha-range", "0,0.3333"]),
            paper: read(&[
                "--claims",
                "energy-loss",
                "--energy-loss-bound",
                "paper",
                "--alpha-range",
                "0.2,0.25",
                "--max-boxes",
                "2000",
                "--max-tiles",
                "4",
            ]),
            point: read(&["--claims", CLAIMS, "--alpha-range", "0.25,0.25"]),
            ranked: read(&["--claims", "attraction", "--alpha-range", "0.3,0.32"]),
            refuted: read(&["--claims", "attraction", "--alpha-range", "0.4,0.41"]),
            mixed: read(&["--claims", "attraction", "--alpha-range", "0.3,0.34"]),
        }
    })
}

fn value(bytes: &[u8]) -> Value {
    serde_json::from_slice(bytes).unwrap()
}

/// The exit code the checker gives `bytes`, and its message.
fn check(bytes: &[u8]) -> (i32, String) {
    match impactcheck::check_bytes(bytes) {
        Ok(_) => (0, String::new()),
        Err(e) => (e.exit_code(), e.to_string()),
    }
}

/// The helper of every negative test: `bytes` must be rejected with `code`, in one line that
/// contains `says`.
fn rejected(what: &str, code: i32, says: &str, bytes: &[u8]) {
    let (got, message) = check(bytes);
    assert_eq!(
        got, code,
        "{what}: expected exit code {code}, got {got}: {message}"
    );
    assert!(
        message.contains(says),
        "{what}: message does not say {says:?}: {message}"
    );
    assert!(!message.contains('\n'), "{what}: not one line: {message}");
}

/// `base` with `mutate` applied, serialized.
fn mutated(base: &[u8], mutate: impl FnOnce(&mut Value)) -> Vec<u8> {
    let mut v = value(base);
    mutate(&mut v);
    serde_json::to_vec_pretty(&v).unwrap()
}

/// The claim called `name`.
fn claim<'a>(v: &'a mut Value, name: &str) -> &'a mut Value {
    let claims = v["claims"].as_array_mut().unwrap();
    claims.iter_mut().find(|c| c["name"] == name).unwrap()
}

/// Cover `k` of tile `t` of claim `name`.
fn cover<'a>(v: &'a mut Value, name: &str, t: usize, k: usize) -> &'a mut Value {
    &mut claim(v, name)["tiles"][t]["covers"][k]
}

/// The length of the subtree that starts at `i` of a pre-order tree code.
fn subtree_len(code: &[u8], i: usize) -> usize {
    let mut open = 1usize;
    let mut j = i;
    while open > 0 {
        open = if code[j] == b'0' || code[j] == b'1' {
            open + 1
        } else {
            open - 1
        };
        j += 1;
    }
    j - i
}

/// The index in a pre-order tree code of the node at `path` (`L`/`U` per level).
fn node_at(code: &[u8], path: &str) -> usize {
    path.bytes().fold(0, |i, step| match step {
        b'L' => i + 1,
        _ => i + 1 + subtree_len(code, i + 1),
    })
}

/// The code with the two children of its root swapped.
fn swap_root_children(code: &str) -> String {
    let b = code.as_bytes();
    let lower = subtree_len(b, 1);
    let (l, u) = (&code[1..1 + lower], &code[1 + lower..]);
    format!("{}{u}{l}", &code[..1])
}

#[test]
fn certificates_validate_as_written() {
    let b = base();
    for (what, bytes) in [("full", &b.full), ("paper", &b.paper), ("point", &b.point)] {
        let s = impactcheck::check_bytes(bytes).unwrap_or_else(|e| panic!("{what}: {e}"));
        assert!(s.stats.proved > 0 || what == "paper", "{what}");
    }
    let s = impactcheck::check_bytes(&b.paper).unwrap();
    assert!(
        s.stats.witnesses > 0,
        "the paper certificate lists witnesses"
    );
    assert!(!s.claims[0].certified);
}

#[test]
fn key_order_and_whitespace_carry_no_meaning() {
    for bytes in [&base().full, &base().paper] {
        let v = value(bytes);
        let mut text = String::new();
        reversed_keys(&v, &mut text);
        assert_ne!(text.as_bytes(), bytes.as_slice());
        assert_eq!(check(text.as_bytes()).0, 0, "{}", check(text.as_bytes()).1);
        assert_eq!(check(&serde_json::to_vec(&v).unwrap()).0, 0, "compact");
    }
}

#[test]
fn root_endpoints_are_fixed() {
    let full = &base().full;
    let m = mutated(full, |v| {
        cover(v, "energy-loss", 0, 0)["root"][0][1] = json!(1.5)
    });
    rejected("impact root", 1, "not the full chart", &m);
    let m = mutated(full, |v| {
        cover(v, "invariance", 1, 1)["root"][1][0] = json!(-1e300)
    });
    rejected("flight root", 1, "not the full chart", &m);
    let m = mutated(full, |v| {
        let root = &mut cover(v, "contraction", 0, 0)["root"];
        root[0][1] = json!(root[0][1].as_f64().unwrap() - 0.01);
    });
    rejected("contraction root", 1, "𝒦(α) ⊆ root", &m);
}

#[test]
fn alpha_tiles_must_chain() {
    let full = &base().full;
    let m = mutated(full, |v| {
        claim(v, "invariance")["tiles"][0]["alpha"][1] = json!(0.08)
    });
    rejected(
        "tile end",
        1,
        "does not start where the previous tile ends",
        &m,
    );
    let m = mutated(full, |v| {
        claim(v, "invariance")["tiles"][0]["alpha"][0] = json!(0.01)
    });
    rejected("first tile start", 1, "not alpha_range", &m);
    let m = mutated(full, |v| {
        let tiles = claim(v, "invariance")["tiles"].as_array_mut().unwrap();
        tiles.remove(1);
    });
    rejected("tile dropped", 1, "does not start", &m);
    let m = mutated(full, |v| {
        claim(v, "invariance")["tiles"]
            .as_array_mut()
            .unwrap()
            .swap(0, 1)
    });
    rejected("tiles reordered", 1, "not alpha_range", &m);
}

#[test]
fn alpha_range_widened_or_narrowed() {
    let full = &base().full;
    rejected(
        "widened",
        1,
        "not alpha_range",
        &mutated(full, |v| v["alpha_range"][1] = json!(0.4)),
    );
    rejected(
        "narrowed",
        1,
        "not alpha_range",
        &mutated(full, |v| v["alpha_range"][0] = json!(0.1)),
    );
    rejected(
        "beyond 1",
        1,
        "alpha_range",
        &mutated(full, |v| v["alpha_range"] = json!([0.0, 1.0])),
    );
}

#[test]
fn dropped_and_duplicated_leaves() {
    let full = &base().full;
    let m = mutated(full, |v| {
        let t = &mut cover(v, "energy-loss", 0, 0)["tree"];
        let mut s = t.as_str().unwrap().to_string();
        s.pop();
        *t = json!(s);
    });
    rejected("leaf dropped", 1, "tree code ends", &m);
    let m = mutated(full, |v| {
        let t = &mut cover(v, "invariance", 0, 0)["tree"];
        let code = t.as_str().unwrap();
        let i = code.find(|c: char| c.is_ascii_lowercase()).unwrap();
        *t = json!(format!("{}{}", &code[..=i], &code[i..]));
    });
    rejected("leaf duplicated", 1, "cover 0 (impact)", &m);
    let m = mutated(full, |v| {
        cover(v, "energy-loss", 0, 0)["leaves"] = json!(16)
    });
    rejected("leaf count", 1, "leaves and depth", &m);
    let m = mutated(full, |v| {
        cover(v, "energy-loss", 0, 0)["max_depth"] = json!(7)
    });
    rejected("depth", 1, "leaves and depth", &m);
}

#[test]
fn swapped_subtrees() {
    let full = &base().full;
    for (name, t) in [("invariance", 0), ("energy-loss", 0)] {
        let m = mutated(full, |v| {
            let tree = &mut cover(v, name, t, 0)["tree"];
            let swapped = swap_root_children(tree.as_str().unwrap());
            assert_ne!(tree.as_str().unwrap(), swapped);
            *tree = json!(swapped);
        });
        rejected(&format!("{name} subtrees swapped"), 1, "fails", &m);
    }
}

#[test]
fn leaves_with_false_letters() {
    let full = &base().full;
    let relabel = |name: &'static str, t: usize, k: usize, from: char, to: char| {
        mutated(full, move |v| {
            let tree = &mut cover(v, name, t, k)["tree"];
            let s = tree.as_str().unwrap();
            assert!(s.contains(from), "{s}");
            *tree = json!(s.replacen(from, &to.to_string(), 1));
        })
    };
    rejected(
        "b as o",
        1,
        "E(b̄) ≤ E_c(α) fails",
        &relabel("energy-loss", 0, 0, 'b', 'o'),
    );
    rejected(
        "m as b",
        1,
        "ΔE(b̄) ≤ B(α) fails",
        &relabel("energy-loss", 0, 0, 'm', 'b'),
    );
    rejected(
        "b as o",
        1,
        "E(b̄) > E_c(α) fails",
        &relabel("invariance", 0, 0, 'b', 'o'),
    );
    rejected(
        "letter of another claim",
        1,
        "letter not valid",
        &relabel("invariance", 0, 1, 'f', 'c'),
    );
    rejected(
        "unproved leaf",
        1,
        "unproved leaf in a certified tile",
        &relabel("contraction", 0, 0, 'c', 'x'),
    );
    rejected(
        "bad character",
        1,
        "neither a split",
        &relabel("contraction", 0, 0, 'c', 'C'),
    );
}

/// Sets the energy-loss bound to `settings`, with the statement that goes with it (`symbol`
/// in place of ΔE_sup(α)), so that only the bound itself is under test.
fn set_bound(v: &mut Value, settings: Value, symbol: &str) {
    let c = claim(v, "energy-loss");
    c["settings"] = settings;
    let statement = c["statement"]
        .as_str()
        .unwrap()
        .replace("ΔE_sup(α)", symbol);
    c["statement"] = json!(statement);
}

#[test]
fn statements_must_be_the_claims() {
    let full = &base().full;
    let m = mutated(full, |v| {
        claim(v, "invariance")["statement"] = json!("anything")
    });
    rejected("another statement", 1, "statement differs", &m);
    let m = mutated(full, |v| {
        claim(v, "energy-loss")["settings"] = json!({"bound": {"kind": "value", "value": -0.1}})
    });
    rejected(
        "a bound the statement does not name",
        1,
        "statement differs",
        &m,
    );
}

#[test]
fn stronger_bounds() {
    let full = &base().full;
    let m = mutated(full, |v| {
        set_bound(
            v,
            json!({"bound": {"kind": "value", "value": -0.6}}),
            "-0.6",
        )
    });
    rejected("value below the supremum", 1, "B(α) fails", &m);
    let m = mutated(full, |v| {
        set_bound(v, json!({"bound": {"kind": "paper"}}), "ΔE_sup,paper(α)")
    });
    rejected("paper bound", 1, "fails", &m);
    for not_a_loss in [0.0, 1e300] {
        let m = mutated(full, |v| {
            let symbol = format!("{not_a_loss}");
            set_bound(
                v,
                json!({"bound": {"kind": "value", "value": not_a_loss}}),
                &symbol,
            )
        });
        rejected("a bound that is no loss", 1, "B(α) < 0", &m);
    }
    let m = mutated(full, |v| {
        claim(v, "energy-loss")["consequences"]["loss_per_impact_at_least"] = json!(0.51)
    });
    rejected(
        "a larger loss per impact",
        1,
        "−loss_per_impact_at_least",
        &m,
    );
    let m = mutated(full, |v| {
        claim(v, "invariance")["consequences"] = json!({"loss_per_impact_at_least": 0.1})
    });
    rejected(
        "consequences of a claim without any",
        1,
        "no consequences",
        &m,
    );
    let weaker = mutated(full, |v| {
        set_bound(
            v,
            json!({"bound": {"kind": "value", "value": -0.1}}),
            "-0.1",
        );
        claim(v, "energy-loss")["consequences"]["loss_per_impact_at_least"] = json!(0.1);
    });
    let s = impactcheck::check_bytes(&weaker).expect("a weaker negative bound is still true");
    assert_eq!(s.claims[0].name, "energy-loss (ΔE ≤ -0.1)");
    let m = mutated(full, |v| {
        claim(v, "contraction")["tiles"][0]["parameters"]["lambda"] = json!(0.2)
    });
    rejected("smaller λ", 1, "α(1 + 2/c) ≤ λ", &m);
    let m = mutated(full, |v| {
        claim(v, "contraction")["tiles"][2]["parameters"]["radius"] = json!(0.5)
    });
    rejected("larger ρ", 1, "fails", &m);
}

#[test]
fn renamed_claims() {
    let full = &base().full;
    for (from, to) in [
        ("energy-loss", "invariance"),
        ("energy-loss", "contraction"),
        ("invariance", "energy-loss"),
    ] {
        let m = mutated(full, |v| claim(v, from)["name"] = json!(to));
        rejected(&format!("{from} as {to}"), 1, "settings", &m);
    }
    let m = mutated(full, |v| {
        claim(v, "invariance")["name"] = json!("energy-gain")
    });
    rejected("unknown claim", 1, "unknown claim", &m);
    let m = mutated(full, |v| {
        claim(v, "contraction")["settings"] = json!({"norm": "max(|d beta|, |d beta_dot|)"})
    });
    rejected("other norm", 1, "norm", &m);
}

#[test]
fn statuses_must_agree_with_tiles() {
    let b = base();
    let m = mutated(&b.full, |v| {
        claim(v, "invariance")["tiles"][1]["status"] = json!("failed")
    });
    rejected("certified tile marked failed", 1, "status", &m);
    let m = mutated(&b.full, |v| {
        claim(v, "invariance")["alpha_certified"] = json!([[0.0, 0.3]])
    });
    rejected("alpha_certified", 1, "alpha_certified", &m);
    let m = mutated(&b.paper, |v| {
        let c = claim(v, "energy-loss");
        let tiles = c["tiles"].as_array_mut().unwrap();
        let t = tiles.iter_mut().find(|t| t["status"] == "failed").unwrap();
        t["status"] = json!("certified");
    });
    rejected("failed tile marked certified", 1, "certified tile", &m);
    let m = mutated(&b.paper, |v| {
        claim(v, "energy-loss")["tiles"][0]["failed_leaves"] = json!(0)
    });
    rejected("failed_leaves", 1, "failed_leaves", &m);
}

#[test]
fn witnesses_must_violate() {
    let paper = &base().paper;
    let edit = |f: fn(&mut Value)| {
        mutated(paper, move |v| {
            let tiles = claim(v, "energy-loss")["tiles"].as_array_mut().unwrap();
            let ce = tiles
                .iter_mut()
                .flat_map(|t| t["counterexamples"].as_array_mut().unwrap().iter_mut());
            let w = ce
                .map(|c| &mut c["witness"])
                .find(|w| !w.is_null())
                .unwrap();
            f(w);
        })
    };
    rejected(
        "witness outside its box",
        1,
        "not in the box",
        &edit(|w| w["point"][1] = json!(0.99)),
    );
    rejected(
        "witness α outside the tile",
        1,
        "not in the box and tile",
        &edit(|w| w["alpha"] = json!(0.9)),
    );
}

#[test]
fn counterexamples_must_be_unproved_leaves_of_their_tile() {
    let paper = &base().paper;
    let edit = |f: fn(&mut Value)| {
        mutated(paper, move |v| {
            let tiles = claim(v, "energy-loss")["tiles"].as_array_mut().unwrap();
            let t = tiles.iter_mut().find(|t| t["status"] == "failed").unwrap();
            f(&mut t["counterexamples"][0]);
        })
    };
    rejected(
        "another path",
        1,
        "is not a",
        &edit(|c| c["path"] = json!("L")),
    );
    rejected(
        "a shifted box",
        1,
        "is not a",
        &edit(|c| c["box_chart"][0][1] = json!(c["box_chart"][0][1].as_f64().unwrap() + 0.5)),
    );
    rejected(
        "a refuted leaf listed without its witness",
        1,
        "is not a",
        &edit(|c| c["witness"] = Value::Null),
    );
}

#[test]
fn witnesses_only_where_the_claim_has_a_witness_rule() {
    let b = base();
    let paper = value(&b.paper);
    let tiles = paper["claims"][0]["tiles"].as_array().unwrap();
    let ce = tiles
        .iter()
        .flat_map(|t| t["counterexamples"].as_array().unwrap());
    let template = ce
        .map(|c| c["witness"].clone())
        .find(|w| !w.is_null())
        .unwrap();
    let m = mutated(&b.mixed, |v| {
        let tiles = claim(v, "attraction")["tiles"].as_array_mut().unwrap();
        let t = tiles
            .iter_mut()
            .find(|t| {
                t["counterexamples"]
                    .as_array()
                    .is_some_and(|c| !c.is_empty())
            })
            .expect("a failed attraction tile with counterexample boxes");
        let alpha = t["alpha"][0].clone();
        // Make the listed leaf a refuted one, so that only the claim's witness rule can object.
        let (chart, path) = {
            let c = &t["counterexamples"][0];
            (c["chart"].clone(), c["path"].as_str().unwrap().to_string())
        };
        let covers = t["covers"].as_array_mut().unwrap();
        let cover = covers.iter_mut().find(|c| c["chart"] == chart).unwrap();
        let mut code = cover["tree"].as_str().unwrap().as_bytes().to_vec();
        let i = node_at(&code, &path);
        assert_eq!(code[i], b'x', "the listed box is an unproved leaf");
        code[i] = b'r';
        cover["tree"] = json!(String::from_utf8(code).unwrap());
        let c = &mut t["counterexamples"][0];
        let inside = |side: &Value| {
            let (lo, hi) = (side[0].as_f64(), side[1].as_f64());
            match (lo, hi) {
                (Some(lo), Some(hi)) => 0.5 * (lo + hi),
                (Some(x), None) | (None, Some(x)) => x,
                (None, None) => 0.0,
            }
        };
        let point = json!([inside(&c["box_chart"][0]), inside(&c["box_chart"][1])]);
        let mut w = template.clone();
        w["point"] = point;
        w["alpha"] = alpha;
        c["witness"] = w;
    });
    rejected("a witness in an attraction tile", 1, "no witnesses", &m);
}

#[test]
fn duplicate_keys_inside_settings_and_parameters() {
    let b = base();
    let compact = serde_json::to_string(&value(&b.point)).unwrap();
    let cases = [
        ("\"lambda\":", "\"lambda\":0.1,"),
        (
            "\"bound\":{\"kind\":\"supremum\"}",
            "\"bound\":{\"kind\":\"value\",\"value\":-100.0},",
        ),
    ];
    for (key, earlier) in cases {
        let at = compact.find(key).expect("the key is in the certificate");
        let mut text = compact.clone();
        text.insert_str(at, earlier);
        rejected(
            &format!("duplicate {key}"),
            1,
            "duplicate field",
            text.as_bytes(),
        );
    }
}

#[test]
fn nan_and_infinity_where_not_allowed() {
    let full = &base().full;
    // The common schema makes these malformed (2); claim parameters are read by the claim's
    // module, which rejects (1).
    type Case = (&'static str, i32, &'static str, fn(&mut Value));
    let cases: [Case; 7] = [
        ("null tile α", 2, "malformed", |v| {
            claim(v, "energy-loss")["tiles"][0]["alpha"][1] = Value::Null
        }),
        ("null root side", 2, "malformed", |v| {
            cover(v, "energy-loss", 0, 0)["root"][1][0] = Value::Null
        }),
        ("null radius", 1, "expected f64", |v| {
            claim(v, "contraction")["tiles"][0]["parameters"]["radius"] = Value::Null
        }),
        ("inf tile α", 2, "malformed", |v| {
            claim(v, "invariance")["tiles"][0]["alpha"][0] = json!("-inf")
        }),
        ("inf alpha_range", 2, "malformed", |v| {
            v["alpha_range"][1] = json!("inf")
        }),
        ("inf weight", 1, "expected f64", |v| {
            claim(v, "contraction")["tiles"][0]["parameters"]["weight"] = json!("inf")
        }),
        ("nan string", 2, "malformed", |v| {
            cover(v, "energy-loss", 0, 0)["root"][0][0] = json!("nan")
        }),
    ];
    for (what, code, says, f) in cases {
        rejected(what, code, says, &mutated(full, f));
    }
    let m = mutated(full, |v| {
        cover(v, "energy-loss", 0, 0)["root"][0][1] = json!("inf")
    });
    rejected(
        "inf where the chart is bounded",
        1,
        "not the full chart",
        &m,
    );
}

#[test]
fn unknown_keys_and_versions() {
    let full = &base().full;
    rejected(
        "top-level key",
        2,
        "unknown field",
        &mutated(full, |v| v["proof"] = json!("trust me")),
    );
    rejected(
        "tile key",
        2,
        "unknown field",
        &mutated(full, |v| {
            claim(v, "invariance")["tiles"][0]["extra"] = json!(1)
        }),
    );
    rejected(
        "cover key",
        2,
        "unknown field",
        &mutated(full, |v| cover(v, "contraction", 0, 0)["rank"] = json!("")),
    );
    rejected(
        "ranks outside attraction",
        1,
        "ranks belong to attraction covers",
        &mutated(full, |v| cover(v, "contraction", 0, 0)["ranks"] = json!("")),
    );
    rejected(
        "version 2",
        2,
        "format_version",
        &mutated(full, |v| v["format_version"] = json!(2)),
    );
    rejected(
        "no claims",
        1,
        "no claims",
        &mutated(full, |v| v["claims"] = json!([])),
    );
    rejected(
        "other model",
        1,
        "model",
        &mutated(full, |v| v["model"]["period"] = json!(1.0)),
    );
}

#[test]
fn truncated_empty_and_huge_files() {
    let full = &base().full;
    rejected("half", 2, "malformed", &full[..full.len() / 2]);
    rejected(
        "all but the last brace",
        2,
        "malformed",
        &full[..full.len() - 2],
    );
    rejected("empty", 2, "empty", b"");
    rejected("whitespace", 2, "empty", b" \n\t ");
    rejected("not json", 2, "malformed", b"\x00\xff certificate");
    let dir = tempfile::tempdir().unwrap();
    let huge = dir.path().join("huge.json");
    let f = std::fs::File::create(&huge).unwrap();
    f.set_len(100 << 20).unwrap();
    let e = impactcheck::check_file(&huge).unwrap_err();
    assert_eq!(
        (e.exit_code(), e.message.contains("MiB limit")),
        (2, true),
        "{e}"
    );
    let mut padded = full.clone();
    padded.resize(100 << 20, b' ');
    rejected("100 MB in memory", 2, "limit", &padded);
}

#[test]
fn the_command_line_reports_one_line_and_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.json");
    let bad = dir.path().join("bad.json");
    std::fs::write(&good, &base().full).unwrap();
    std::fs::write(
        &bad,
        mutated(&base().full, |v| {
            let c = cover(v, "invariance", 0, 0);
            (c["tree"], c["leaves"], c["max_depth"]) = (json!("111xbbb"), json!(4), json!(3));
        }),
    )
    .unwrap();
    let run = |files: &[&Path]| {
        let (mut out, mut err) = (Vec::new(), Vec::new());
        let code = impactcheck::run(
            files.iter().map(|p| p.as_os_str().to_owned()),
            &mut out,
            &mut err,
        );
        (
            code,
            String::from_utf8(out).unwrap(),
            String::from_utf8(err).unwrap(),
        )
    };
    let (code, out, _) = run(&[&good, &good]);
    assert_eq!(code, 0);
    assert_eq!(out.lines().count(), 2);
    assert!(
        out.contains("valid")
            && out.contains("MPFR precision 128 bits")
            && out.contains("boxes checked"),
        "{out}"
    );
    let (code, out, err) = run(&[&good, &bad, &good]);
    assert_eq!(
        (code, out.lines().count(), err.lines().count()),
        (1, 1, 1),
        "{err}"
    );
    let tile = value(&base().full)["claims"][1]["tiles"][0]["alpha"].clone();
    let tile = format!(
        "tile α ∈ [{:?}, {:?}]",
        tile[0].as_f64().unwrap(),
        tile[1].as_f64().unwrap()
    );
    assert!(
        err.contains("claim \"invariance\"")
            && err.contains(&tile)
            && err.contains("path LLL")
            && err.contains("unproved leaf in a certified tile"),
        "{err}"
    );
    let (code, _, err) = run(&[&dir.path().join("missing.json")]);
    assert_eq!(code, 2);
    assert!(err.contains("unreadable: cannot open"), "{err}");
}

/// Leaves and depth of a tree code (the checker's own decoder is what is under test).
fn shape(code: &str) -> (u64, u64) {
    let (mut stack, mut leaves, mut depth) = (vec![0u64], 0, 0);
    for c in code.bytes() {
        let d = stack.pop().unwrap();
        if c == b'0' || c == b'1' {
            stack.extend([d + 1, d + 1]);
        } else {
            leaves += 1;
            depth = depth.max(d);
        }
    }
    (leaves, depth)
}

/// Two sibling leaves with one letter merged into their parent: the rule may fail on the
/// parent's enclosure (dependency) but hold on its halves, which the checker then tries.
#[test]
fn merged_leaves_are_proved_by_local_subdivision() {
    let full = &base().full;
    let v = value(full);
    let mut refined = 0;
    for (c, claim) in v["claims"].as_array().unwrap().iter().enumerate() {
        for (t, tile) in claim["tiles"].as_array().unwrap().iter().enumerate() {
            let code = tile["covers"][0]["tree"].as_str().unwrap().to_string();
            for i in 0..code.len().saturating_sub(2) {
                let w = &code.as_bytes()[i..i + 3];
                if !(w[0] == b'0' || w[0] == b'1') || w[1] != w[2] || !w[1].is_ascii_lowercase() {
                    continue;
                }
                let merged = format!("{}{}{}", &code[..i], w[1] as char, &code[i + 3..]);
                let m = mutated(full, |v| {
                    let cover = &mut v["claims"][c]["tiles"][t]["covers"][0];
                    let (leaves, depth) = shape(&merged);
                    cover["tree"] = json!(merged);
                    cover["leaves"] = json!(leaves);
                    cover["max_depth"] = json!(depth);
                });
                if let Ok(s) = impactcheck::check_bytes(&m) {
                    refined += s.stats.refined;
                    if s.stats.refined > 0 {
                        assert!(s.line("m").contains("after local subdivision"));
                    }
                }
            }
        }
    }
    assert!(refined > 0, "no merged leaf needed local subdivision");
}

/// Tile `t` of the attraction claim.
fn attraction_tile(v: &mut Value, t: usize) -> &mut Value {
    &mut claim(v, "attraction")["tiles"][t]
}

/// The ranked certificate with the ranks string of cover `k` replaced by `f(ranks)`.
fn with_ranks(k: usize, f: impl FnOnce(&str) -> String) -> Vec<u8> {
    mutated(&base().ranked, |v| {
        let r = &mut attraction_tile(v, 0)["covers"][k]["ranks"];
        *r = json!(f(r.as_str().unwrap()));
    })
}

/// The refuted certificate with the orbit of its first tile edited by `f`.
fn with_orbit(f: impl FnOnce(&mut Value)) -> Vec<u8> {
    mutated(&base().refuted, |v| {
        f(&mut attraction_tile(v, 0)["parameters"]["periodic_orbit"])
    })
}

#[test]
fn attraction_certificates_validate_and_report_refutations() {
    let b = base();
    let s = impactcheck::check_bytes(&b.ranked).unwrap();
    assert!(
        s.claims[0].certified && s.stats.proved > 200,
        "{}",
        s.line("r")
    );
    let s = impactcheck::check_bytes(&b.refuted).unwrap();
    assert_eq!(
        (s.stats.orbits, s.claims[0].refuted.clone()),
        (2, vec![[0.4, 0.41]])
    );
    assert!(
        s.line("r")
            .contains("refuted on [0.4, 0.41] by certified period-2 orbits"),
        "{}",
        s.line("r")
    );
    let s = impactcheck::check_bytes(&b.mixed).unwrap();
    let line = s.line("m");
    assert!(
        line.contains("attraction failed (certified on [0.3, ") && line.contains("; refuted on ["),
        "{line}"
    );
    // A failed tile without an orbit claims nothing: the prover's form (a leaves as x, no
    // ranks) and a prefix of the covers both validate.
    let failed = |covers: usize| {
        mutated(&b.ranked, |v| {
            let c = claim(v, "attraction");
            (c["status"], c["alpha_certified"]) = (json!("failed"), json!([]));
            let t = &mut c["tiles"][0];
            t["status"] = json!("failed");
            let mut x = 0;
            for k in 1..4 {
                let c = t["covers"][k].as_object_mut().unwrap();
                c.remove("ranks");
                let tree = c["tree"].as_str().unwrap().replace('a', "x");
                x += tree.matches('x').count();
                c["tree"] = json!(tree);
            }
            t["failed_leaves"] = json!(if covers == 4 { x } else { 0 });
            t["covers"].as_array_mut().unwrap().truncate(covers);
        })
    };
    for covers in [4, 1, 0] {
        let s = impactcheck::check_bytes(&failed(covers)).unwrap();
        let line = s.line("f");
        assert!(
            line.contains("attraction failed (certified on no α)"),
            "{line}"
        );
    }
}

#[test]
fn attraction_rank_mutations() {
    let v = value(&base().ranked);
    let tile = &v["claims"][0]["tiles"][0];
    let returns = tile["parameters"]["returns"].as_u64().unwrap();
    assert!(returns >= 3, "{returns}");
    let digit = |n: u64| char::from(b"0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ"[n as usize]);
    rejected(
        "a rank above returns",
        1,
        "the largest rank is 61",
        &with_ranks(1, |r| format!("z{}", &r[1..])),
    );
    // A prover rank n ≥ 2 is 1 + the largest rank the image meets, so 1 breaks the order.
    let r1 = tile["covers"][1]["ranks"].as_str().unwrap();
    let i = r1
        .chars()
        .position(|c| c >= '2' && c < digit(returns))
        .unwrap();
    let lower = |r: &str| format!("{}1{}", &r[..i], &r[i + 1..]);
    rejected(
        "a rank lowered to 1",
        1,
        "of rank < 1",
        &with_ranks(1, lower),
    );
    let m = mutated(&base().ranked, |v| {
        for k in 1..4 {
            let r = &mut attraction_tile(v, 0)["covers"][k]["ranks"];
            *r = json!(digit(returns).to_string().repeat(r.as_str().unwrap().len()));
        }
    });
    rejected(
        "every rank raised to returns",
        1,
        "(iii) the image meets",
        &m,
    );
    let dropped = |r: &str| r[..r.len() - 1].to_string();
    rejected(
        "a rank dropped",
        1,
        "its rank is missing",
        &with_ranks(2, dropped),
    );
    rejected(
        "a rank added",
        1,
        "more digits",
        &with_ranks(3, |r| format!("{r}1")),
    );
    rejected(
        "rank 0",
        1,
        "not a base-62 digit ≥ 1",
        &with_ranks(1, |r| format!("0{}", &r[1..])),
    );
    rejected(
        "not a digit",
        1,
        "not a base-62 digit",
        &with_ranks(1, |r| format!("-{}", &r[1..])),
    );
    let m = mutated(&base().ranked, |v| {
        let c = attraction_tile(v, 0)["covers"][1].as_object_mut().unwrap();
        c.remove("ranks");
    });
    rejected("ranks missing", 1, "needs ranks", &m);
    let m = mutated(&base().ranked, |v| {
        attraction_tile(v, 0)["covers"][0]["ranks"] = json!("")
    });
    rejected(
        "ranks on the 𝒦 cover",
        1,
        "ranks belong to attraction covers",
        &m,
    );
    for delta in [1, -1] {
        let m = mutated(&base().ranked, |v| {
            attraction_tile(v, 0)["parameters"]["returns"] = json!(returns as i64 + delta)
        });
        rejected("returns changed", 1, "returns is", &m);
    }
}

#[test]
fn attraction_letter_and_root_mutations() {
    let ranked = &base().ranked;
    let relabel = |k: usize, f: fn(&str) -> String| {
        mutated(ranked, move |v| {
            let t = &mut attraction_tile(v, 0)["covers"][k]["tree"];
            *t = json!(f(t.as_str().unwrap()));
        })
    };
    // The first `from` leaf of cover k as `to`, with a rank digit removed or '1' inserted.
    let relettered = |k: usize, from: char, to: char| {
        mutated(ranked, move |v| {
            let c = &mut attraction_tile(v, 0)["covers"][k];
            let (tree, ranks) = (c["tree"].as_str().unwrap(), c["ranks"].as_str().unwrap());
            let i = tree.find(from).unwrap();
            let j = tree[..i].matches('a').count();
            let mut ranks = ranks.to_string();
            if from == 'a' {
                ranks.remove(j);
            }
            if to == 'a' {
                ranks.insert(j, '1');
            }
            let tree = format!("{}{to}{}", &tree[..i], &tree[i + 1..]);
            (c["ranks"], c["tree"]) = (json!(ranks), json!(tree));
        })
    };
    let swap = |t: &str| {
        let (i, j) = (t.find('k').unwrap(), t.find('a').unwrap());
        let mut b = t.as_bytes().to_vec();
        b.swap(i, j);
        String::from_utf8(b).unwrap()
    };
    rejected("k and a swapped", 1, "fails", &relabel(1, swap));
    rejected("a as o", 1, "E(b̄) > E_c(α) fails", &relettered(2, 'a', 'o'));
    rejected("a as k", 1, "b̄ ∈ 𝒦(α)", &relettered(2, 'a', 'k'));
    rejected("o as k", 1, "b̄ ∈ 𝒦(α)", &relettered(1, 'o', 'k'));
    rejected(
        "o as a of rank 1",
        1,
        "not o, k or a of rank < 1",
        &relettered(1, 'o', 'a'),
    );
    rejected(
        "c as k",
        1,
        "letter not valid",
        &relabel(0, |t| t.replacen('c', "k", 1)),
    );
    let m = mutated(ranked, |v| {
        attraction_tile(v, 0)["covers"][2]["root"][0][0] = json!(0.5)
    });
    rejected("flight root moved", 1, "not the full chart", &m);
    let m = mutated(ranked, |v| {
        let root = &mut attraction_tile(v, 0)["covers"][0]["root"];
        root[1][1] = json!(root[1][1].as_f64().unwrap() - 0.01);
    });
    rejected("𝒦 root shrunk", 1, "𝒦(α) ⊆ root", &m);
    let m = mutated(ranked, |v| {
        attraction_tile(v, 0)["parameters"]["radius"] = json!(1.5)
    });
    rejected("larger ρ", 1, "fails", &m);
    let m = mutated(ranked, |v| {
        attraction_tile(v, 0)["covers"]
            .as_array_mut()
            .unwrap()
            .pop();
    });
    rejected(
        "a certified tile without its rising cover",
        1,
        "3 covers",
        &m,
    );
}

#[test]
fn orbit_refutation_mutations() {
    let shrink = |o: &mut Value| {
        let (c, x) = (o["centre"].clone(), &mut o["krawczyk_box"]);
        for d in 0..2 {
            let (m, lo, hi) = (
                c[d].as_f64().unwrap(),
                x[d][0].as_f64().unwrap(),
                x[d][1].as_f64().unwrap(),
            );
            x[d] = json!([m - 0.3 * (m - lo), m + 0.3 * (hi - m)]);
        }
    };
    rejected(
        "Krawczyk box shrunk",
        1,
        "Krawczyk test 𝒦r(X) ⊆ int X fails",
        &with_orbit(shrink),
    );
    rejected(
        "period 3",
        1,
        "K states",
        &with_orbit(|o| o["period"] = json!(3)),
    );
    let period3 = |o: &mut Value| {
        o["period"] = json!(3);
        let s = o["states"][1].clone();
        let f = |i: usize, j: usize| s[i][j].as_f64().unwrap();
        let next = json!([
            [f(0, 0) + 2.0 * f(1, 0) - 2.0, f(0, 1) + 2.0 * f(1, 1) - 2.0],
            [f(1, 0) - 2.0, f(1, 1) - 2.0]
        ]);
        o["states"].as_array_mut().unwrap().push(next);
    };
    rejected(
        "period 3 with a third state",
        1,
        "Krawczyk test",
        &with_orbit(period3),
    );
    let moved =
        |o: &mut Value| o["states"][1][0][0] = json!(o["states"][1][0][0].as_f64().unwrap() + 0.01);
    rejected(
        "state 1 moved",
        1,
        "state 1: X_j ⊇ image",
        &with_orbit(moved),
    );
    // Widened state boxes still enclose the orbit, but no longer lie in their branch.
    rejected(
        "state 0 widened out of β1",
        1,
        "state 0: g < 0 (β1) fails",
        &with_orbit(|o| o["states"][0][1][1] = json!(1.0)),
    );
    rejected(
        "state 1 widened out of β2",
        1,
        "state 1: g ≥ 0 (β2) fails",
        &with_orbit(|o| o["states"][1][0][0] = json!(0.0)),
    );
    rejected(
        "state 1 widened out of R",
        1,
        "state 1: E ≤ E_c(α) fails",
        &with_orbit(|o| o["states"][1][0][1] = json!(10.0)),
    );
    rejected(
        "centre outside",
        1,
        "around the centre",
        &with_orbit(|o| o["centre"][0] = json!(5.0)),
    );
    rejected(
        "period null",
        1,
        "parameters",
        &with_orbit(|o| o["period"] = Value::Null),
    );
    let m = mutated(&base().refuted, |v| {
        v["alpha_range"][0] = json!(0.3);
        attraction_tile(v, 0)["alpha"][0] = json!(0.3);
    });
    rejected("tile widened below 1/3", 1, "Krawczyk test", &m);
    let m = mutated(&base().refuted, |v| {
        let tiles = claim(v, "attraction")["tiles"].as_array_mut().unwrap();
        tiles.remove(1);
        tiles[0]["alpha"][1] = json!(0.41);
    });
    rejected("two tiles merged", 1, "fails", &m);
    let m = mutated(&base().refuted, |v| {
        attraction_tile(v, 0)["parameters"]["weight"] = json!(2.0)
    });
    rejected("𝒦 parameters beside an orbit", 1, "only parameter", &m);
    let m = mutated(&base().refuted, |v| {
        attraction_tile(v, 0)["status"] = json!("certified")
    });
    rejected("a refuted tile marked certified", 1, "0 covers", &m);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, .. ProptestConfig::default() })]

    /// The prover's attraction certificates of random α tiles validate: certified below 1/3,
    /// refuted by certified orbits above it.
    #[test]
    fn attraction_certificates_of_random_tiles_validate(x in 0.0f64..1.0, above in any::<bool>(), width in 0.0f64..0.004) {
        let lo = if above { 0.34 + 0.6 * x } else { 0.32 * x };
        let range = format!("{},{}", lo, lo + width);
        let (path, _dir) = prove(&["--claims", "attraction", "--alpha-range", &range]);
        let s = impactcheck::check_bytes(&std::fs::read(path).unwrap());
        let s = s.map_err(|e| TestCaseError::fail(format!("{range}: {e}")))?;
        let c = &s.claims[0];
        prop_assert!(if above { c.refuted == vec![[lo, lo + width]] } else { c.certified }, "{}: {}", range, s.line("r"));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4, .. ProptestConfig::default() })]

    /// The prover's certificates of random α tiles (small budgets, so some tiles may fail and
    /// the certificate then claims less) always validate.
    #[test]
    fn prover_certificates_of_random_tiles_validate(lo in 0.0f64..0.89, width in 0.0f64..0.01) {
        let range = format!("{},{}", lo, (lo + width).min(0.9));
        let budget = ["--max-boxes", "20000", "--max-tiles", "16", "--max-depth", "40", "--min-alpha-width", "0.0001"];
        let (path, _dir) = prove(&[&["--claims", CLAIMS, "--alpha-range", &range], &budget[..]].concat());
        let bytes = std::fs::read(path).unwrap();
        let (code, message) = check(&bytes);
        prop_assert_eq!(code, 0, "{}: {}", range, message);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, .. ProptestConfig::default() })]

    /// No byte of a real certificate, changed to anything, makes the checker panic.
    #[test]
    fn no_byte_mutation_panics(i in 0usize..1 << 20, byte in any::<u8>(), which in 0usize..3) {
        let b = base();
        let mut bytes = [&b.full, &b.ranked, &b.refuted][which].clone();
        let n = bytes.len();
        bytes[i % n] = byte;
        let (code, _) = check(&bytes);
        prop_assert!(code <= 2);
    }
}
