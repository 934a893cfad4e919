//! Mutation tests, end to end: small certificates are written by the prover (`impactcert`) in
//! this test, then tampered with in many ways — the model's constants and hash, the request's
//! parameter box, the proved figures, cover leaves, tile statuses, removed and added fields,
//! truncation, random byte edits — and the independent checker (`impactcheck`, in-process) must
//! reject every tampered copy (exit 1 or 2) and never panic, while semantically neutral edits
//! (whitespace, the free `informative` part) stay valid.
//!
//! The checker's own tests (checker/tests) tamper with stored samples; these run on whatever
//! the prover writes now. Checks go through `check_inner`, which has no panic guard, so that a
//! panic in the checker fails the test instead of passing as a rejection.

use crate::common::impactcert;
use impactcheck::json::{canonical, sha256};
use impactcheck::{check_inner, Checked, Verdict};
use proptest::prelude::*;
use serde_json::{json, Value};
use std::path::Path;
use std::sync::OnceLock;

/// The certificates tampered with, written by the prover once.
struct Certs {
    /// α = 0.2, all four claims (energy-loss, invariance, contraction, attraction), certified.
    full: Value,
    /// α ∈ [0.1, 0.12], energy-loss and invariance, certified on 16 tiles.
    pair: Value,
    /// α = 0.2, invariance with --max-boxes 10: undecided.
    undecided: Value,
    /// α = 0.25, energy-loss with the paper's bound: refuted by witnesses.
    witness: Value,
    /// α = 0.5, contraction certified and attraction refuted by a period-2 orbit.
    orbit: Value,
}

fn prove(dir: &Path, args: &[&str], code: i32) -> Value {
    let out = dir.to_str().unwrap();
    impactcert(&[args, &["-q", "--jobs", "1", "--out", out]].concat()).expect(code);
    let files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    serde_json::from_slice(&std::fs::read(&files[0]).unwrap()).unwrap()
}

fn certs() -> &'static Certs {
    static CERTS: OnceLock<Certs> = OnceLock::new();
    CERTS.get_or_init(|| {
        let tmp = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
        let dir = |n: &str| {
            let d = tmp.path().join(n);
            std::fs::create_dir(&d).unwrap();
            d
        };
        Certs {
            full: prove(&dir("full"), &["verify", "--alpha-range", "0.2"], 0),
            pair: prove(
                &dir("pair"),
                &[
                    "verify",
                    "--alpha-range",
                    "0.1,0.12",
                    "--claims",
                    "energy-loss,invariance",
                ],
                0,
            ),
            undecided: prove(
                &dir("undecided"),
                &[
                    "verify",
                    "--alpha-range",
                    "0.2",
                    "--claims",
                    "invariance",
                    "--max-boxes",
                    "10",
                ],
                3,
            ),
            witness: prove(
                &dir("witness"),
                &[
                    "verify",
                    "--alpha-range",
                    "0.25",
                    "--claims",
                    "energy-loss",
                    "--energy-loss-bound",
                    "paper",
                    "--max-boxes",
                    "2000",
                ],
                1,
            ),
            orbit: prove(
                &dir("orbit"),
                &[
                    "verify",
                    "--alpha-range",
                    "0.5",
                    "--claims",
                    "contraction,attraction",
                ],
                1,
            ),
        }
    })
}

fn check(v: &Value) -> Checked {
    check_inner(&serde_json::to_vec(v).unwrap())
}

fn statuses(c: &Checked) -> Vec<&'static str> {
    c.claims.iter().map(|r| r.status).collect()
}

/// The claims as the checker reports them (statuses and where each outcome holds).
fn outcomes(c: &Checked) -> Value {
    let record: Value = serde_json::from_str(&impactcheck::record("x", c)).unwrap();
    record["claims"].clone()
}

/// Expects `v` rejected or refused, never a panic or an internal error; `what` names the edit.
fn rejected(what: &str, v: &Value) -> Checked {
    let c = check(v);
    assert!(
        matches!(c.verdict, Verdict::Rejected | Verdict::Malformed),
        "{what}: accepted"
    );
    assert!(
        !c.message.contains("internal error") && !c.message.is_empty(),
        "{what}: {}",
        c.message
    );
    c
}

/// The model's hash redone after an edit of the model (so that the edit itself is checked).
fn rehash(v: &mut Value) {
    let mut s = String::new();
    canonical(&v["model"], &mut s);
    v["model_hash"] = json!(format!("sha256:{}", sha256(s.as_bytes())));
}

fn tree(v: &mut Value, claim: usize, record: usize, cover: usize) -> &mut Value {
    &mut v["claims"][claim]["tiles"]["records"][record]["covers"][cover]["tree"]
}

#[test]
fn the_fresh_certificates_are_valid() {
    let c = certs();
    for (name, v, want) in [
        ("full", &c.full, vec!["certified"; 4]),
        ("pair", &c.pair, vec!["certified"; 2]),
        ("undecided", &c.undecided, vec!["undecided"]),
        ("witness", &c.witness, vec!["refuted"]),
        ("orbit", &c.orbit, vec!["certified", "refuted"]),
    ] {
        let r = check(v);
        assert_eq!(r.verdict, Verdict::Valid, "{name}: {}", r.message);
        assert_eq!(statuses(&r), want, "{name}");
    }
}

/// Whitespace, key order and the free `informative` part change nothing.
#[test]
fn neutral_edits_stay_valid() {
    let c = certs();
    let want = outcomes(&check(&c.pair));
    let pretty = serde_json::to_string_pretty(&c.pair).unwrap();
    let tabbed = {
        let mut out = Vec::new();
        let f = serde_json::ser::PrettyFormatter::with_indent(b"\t");
        serde::Serialize::serialize(
            &c.pair,
            &mut serde_json::Serializer::with_formatter(&mut out, f),
        )
        .unwrap();
        String::from_utf8(out).unwrap()
    };
    for (what, text) in [
        ("pretty", pretty.clone()),
        ("tabbed", tabbed),
        ("padded", format!("\n\t {pretty} \r\n")),
    ] {
        let r = check_inner(text.as_bytes());
        assert_eq!(r.verdict, Verdict::Valid, "{what}: {}", r.message);
        assert_eq!(outcomes(&r), want, "{what}");
    }
    let mut v = c.pair.clone();
    v["informative"]["claims"][0]["tiles"][0]["reason"] = json!("anything at all");
    v["informative"]["note"] = json!({"timing": 1e300, "text": "not checked"});
    assert_eq!(outcomes(&check(&v)), want, "informative edited");
    v.as_object_mut().unwrap().remove("informative");
    let r = check(&v);
    assert_eq!(
        r.verdict,
        Verdict::Valid,
        "informative removed: {}",
        r.message
    );
    assert_eq!(outcomes(&r), want);
}

#[test]
fn the_model_hash_must_match() {
    let c = certs();
    for (name, v) in [("full", &c.full), ("witness", &c.witness)] {
        let mut t = v.clone();
        let h = t["model_hash"].as_str().unwrap().to_string();
        let last = if h.ends_with('0') { '1' } else { '0' };
        t["model_hash"] = json!(format!("{}{last}", &h[..h.len() - 1]));
        let r = rejected(&format!("{name}: hash digit"), &t);
        assert!(r.message.contains("model_hash"), "{}", r.message);
        t["model_hash"] = json!(h.to_uppercase());
        rejected(&format!("{name}: hash upper case"), &t);
        t["model_hash"] = json!(h.trim_start_matches("sha256:"));
        rejected(&format!("{name}: hash without prefix"), &t);
    }
}

/// The paths of every exact constant `["num", "p/q"]` in a model.
fn constants(v: &Value, path: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match v {
        Value::Array(a) => {
            if a.len() == 2 && a[0] == "num" {
                out.push(path.clone());
            }
            for (i, x) in a.iter().enumerate() {
                path.push(i.to_string());
                constants(x, path, out);
                path.pop();
            }
        }
        Value::Object(o) => {
            for (k, x) in o {
                path.push(k.clone());
                constants(x, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

fn at<'a>(v: &'a mut Value, path: &[String]) -> &'a mut Value {
    path.iter().fold(v, |v, k| match v {
        Value::Array(a) => &mut a[k.parse::<usize>().unwrap()],
        Value::Object(o) => o.get_mut(k).unwrap(),
        _ => unreachable!(),
    })
}

/// Every constant of the model changed: rejected by the hash; with the hash redone, rejected by
/// the identities or the claims — except the few edits that leave every claim of the certificate
/// true or that the model format leaves to the model's author (listed).
#[test]
fn every_constant_of_the_model_matters() {
    let c = certs();
    let mut paths = Vec::new();
    constants(&c.full["model"], &mut vec![], &mut paths);
    assert!(paths.len() > 40, "{} constants", paths.len());
    let name = |v: &Value, p: &[String]| -> String {
        let head = at(&mut v.clone(), &p[..2])
            .get("name")
            .and_then(|n| n.as_str())
            .map(str::to_string)
            .unwrap_or_default();
        format!("{}[{head}]/{}", p[0], p[2..].join("/"))
    };
    let mut accepted = Vec::new();
    for p in &paths {
        let mut v = c.full.clone();
        let slot = at(&mut v["model"], p);
        let old = slot[1].as_str().unwrap().to_string();
        slot[1] = json!(if old == "1" { "2" } else { "1" });
        let r = rejected(
            &format!("{} = {old} changed, hash kept", name(&c.full["model"], p)),
            &v,
        );
        assert!(r.message.contains("model_hash"), "{}", r.message);
        rehash(&mut v);
        let r = check(&v);
        assert!(!r.message.contains("internal error"), "{}", r.message);
        if r.verdict == Verdict::Valid {
            accepted.push(name(&c.full["model"], p));
        }
    }
    // Accepted, and why that is right:
    // - the impact guard `g < 0` made `g < 1`: the branches then overlap, and that every state
    //   lies in the chart of its own branch is the model's assertion (model-format.md, Charts);
    // - `dR >= 0` made `dR >= 1` in β1 ∖ R: a smaller set, on which the proved loss still holds.
    // The root bounds of `root(g, t, 0, 2)` are accepted too (a bug: see
    // `the_root_interval_of_a_chart_root_matters`), so they are allowed here as well.
    let allowed = [
        "branches[impact]/guard/0/2",
        "sets[beta1-outside-R]/constraints/1/1",
        "branches[impact]/steps/0/1/0/3",
        "branches[impact]/steps/0/1/0/4",
    ];
    let unexpected: Vec<&String> = accepted
        .iter()
        .filter(|a| !allowed.contains(&a.as_str()))
        .collect();
    assert!(
        unexpected.is_empty(),
        "model edits accepted with the hash redone: {unexpected:?}"
    );
}

/// `root(g, t, lo, hi)` is the first zero of the gap in [lo, hi]; the impact chart gives it as
/// τ ∈ [0, 2]. With the interval [0, 1] (or [1, 2]) the model's impact time is undefined for
/// half of the chart, yet the certificate (whose identities only say that τ is *a* zero of the
/// gap) is accepted.
#[test]
fn the_root_interval_of_a_chart_root_matters() {
    let c = certs();
    for (k, value) in [(3, "1"), (4, "1")] {
        let mut v = c.full.clone();
        let step = &mut v["model"]["branches"][0]["steps"][0][1][0];
        assert_eq!(step[0], "root", "{step}");
        step[k] = json!(["num", value]);
        rehash(&mut v);
        rejected(&format!("root interval bound {k} made {value}"), &v);
    }
}

/// The request's parameter box widened: alone, at either end; or with every tile root and
/// outcome widened with it (a consistent forgery claiming more parameters, whose covers the
/// checker then re-proves on tiles far wider than they were made for — and refutes).
/// (A consistent widening by a little can be valid: the checker re-proves every leaf on the
/// wider tiles, and for energy-loss and invariance on [0.05, 0.12] they still hold.)
#[test]
fn a_widened_parameter_box_is_rejected() {
    let c = certs();
    let widen = |base: &Value, lo: f64, hi: f64| {
        let mut v = base.clone();
        v["request"]["parameters"][0] = json!([lo, hi]);
        for claim in v["claims"].as_array_mut().unwrap() {
            claim["tiles"]["root"] = json!([[lo, hi]]);
            claim["outcomes"]["certified"] = json!([[[lo, hi]]]);
        }
        v
    };
    for (name, base, lo, hi) in [("pair", &c.pair, 0.1, 0.9), ("full", &c.full, 0.05, 0.2)] {
        let [a, b] = [0, 1].map(|k| base["request"]["parameters"][0][k].as_f64().unwrap());
        let mut v = base.clone();
        v["request"]["parameters"][0][0] = json!(a - 0.01);
        rejected(&format!("{name}: request's lower end lowered"), &v);
        let mut v = base.clone();
        v["request"]["parameters"][0][1] = json!(b + 0.01);
        rejected(&format!("{name}: request's upper end raised"), &v);
        rejected(
            &format!("{name}: request, roots and outcomes widened to [{lo}, {hi}]"),
            &widen(base, lo, hi),
        );
        // Outside the admissible range α ∈ [0, 1).
        let mut v = base.clone();
        v["request"]["parameters"][0] = json!([-0.1, b]);
        rejected(&format!("{name}: α < 0"), &v);
        rejected(&format!("{name}: widened to α = 1"), &widen(base, a, 1.0));
    }
}

/// Better figures than were proved: a larger radius or half-width, a smaller λ, a larger shape,
/// fewer returns.
#[test]
fn better_figures_are_rejected() {
    let c = certs();
    let data = |v: &mut Value, k: usize| v["claims"][k]["tiles"]["records"][0]["data"].take();
    for k in [2, 3] {
        let mut v = c.full.clone();
        let mut d = data(&mut v, k);
        d["radius"] = json!(d["radius"].as_f64().unwrap() * 1.5);
        v["claims"][k]["tiles"]["records"][0]["data"] = d;
        rejected(&format!("claim {k}: radius × 1.5"), &v);
        let mut v = c.full.clone();
        let mut d = data(&mut v, k);
        // Below ‖Df‖_P on the first tile (α up to 0.02): the prover's λ has a wide margin there.
        d["lambda"] = json!(1e-3);
        v["claims"][k]["tiles"]["records"][0]["data"] = d;
        rejected(&format!("claim {k}: λ = 0.001"), &v);
        let mut v = c.full.clone();
        let mut d = data(&mut v, k);
        d["L"][0][0] = json!(-d["L"][0][0].as_f64().unwrap());
        v["claims"][k]["tiles"]["records"][0]["data"] = d;
        rejected(&format!("claim {k}: L with a negative diagonal"), &v);
        let mut v = c.full.clone();
        let mut d = data(&mut v, k);
        d["L"][0][1] = json!(1e-3);
        v["claims"][k]["tiles"]["records"][0]["data"] = d;
        rejected(&format!("claim {k}: L not lower triangular"), &v);
        // L scaled down: the same shape, ten times larger (P / 100).
        let mut v = c.full.clone();
        let mut d = data(&mut v, k);
        for row in d["L"].as_array_mut().unwrap() {
            for x in row.as_array_mut().unwrap() {
                *x = json!(x.as_f64().unwrap() / 10.0);
            }
        }
        v["claims"][k]["tiles"]["records"][0]["data"] = d;
        rejected(&format!("claim {k}: L / 10"), &v);
        if k == 2 {
            // A half-width larger than proved.
            let mut v = c.full.clone();
            let mut d = data(&mut v, k);
            d["half_widths"][1] = json!(d["half_widths"][1].as_f64().unwrap() * 1.01);
            v["claims"][k]["tiles"]["records"][0]["data"] = d;
            rejected("contraction: half-width × 1.01", &v);
        }
    }
    let mut v = c.full.clone();
    let n = v["claims"][3]["tiles"]["records"][0]["data"]["returns"]
        .as_u64()
        .unwrap();
    assert!(n >= 1);
    v["claims"][3]["tiles"]["records"][0]["data"]["returns"] = json!(n - 1);
    rejected("attraction: one return fewer", &v);
    // The energy-loss bound made stronger than ΔE_sup.
    let mut v = c.full.clone();
    v["claims"][0]["spec"]["bound"] = json!(["*", ["num", "2"], ["var", "dE_sup"]]);
    rejected("energy-loss: bound 2ΔE_sup", &v);
}

/// What a leaf is flipped to: undecided, refuted, outside the set, a letter of another kind.
const TARGETS: &str = "xrok";

/// Leaves flipped in the energy-loss and invariance covers: to the undecided or refuted letter,
/// to a letter of another claim kind, or a rule leaf (`b`, `m`) to "outside the set" (`o`) — all
/// rejected. (`o` → a rule letter is not tried: a box outside the set may satisfy the rule too.)
#[test]
fn flipped_cover_leaves_are_rejected() {
    let c = certs();
    let mut tried = 0;
    for (k, base) in [(0usize, &c.full), (1, &c.full), (0, &c.pair)] {
        let records = base["claims"][k]["tiles"]["records"]
            .as_array()
            .unwrap()
            .len();
        for r in (0..records).step_by(7) {
            let covers = base["claims"][k]["tiles"]["records"][r]["covers"]
                .as_array()
                .unwrap()
                .len();
            for cv in 0..covers {
                let code = base["claims"][k]["tiles"]["records"][r]["covers"][cv]["tree"]
                    .as_str()
                    .unwrap()
                    .to_string();
                for (pos, ch) in code
                    .char_indices()
                    .filter(|(_, ch)| ch.is_ascii_lowercase())
                {
                    for to in TARGETS.chars().filter(|t| *t != ch) {
                        let mut flipped = code.clone();
                        flipped.replace_range(pos..pos + 1, &to.to_string());
                        let mut v = base.clone();
                        *tree(&mut v, k, r, cv) = json!(flipped);
                        rejected(
                            &format!("claim {k} tile {r} cover {cv}: leaf {pos} {ch} → {to}"),
                            &v,
                        );
                        tried += 1;
                    }
                }
                // A split digit made a leaf, a leaf made a split: the code no longer parses.
                if let Some(p) = code.find(|ch: char| ch.is_ascii_digit()) {
                    let mut v = base.clone();
                    let mut t = code.clone();
                    t.replace_range(p..p + 1, "b");
                    *tree(&mut v, k, r, cv) = json!(t);
                    rejected(&format!("claim {k}: split {p} made a leaf"), &v);
                }
                let mut v = base.clone();
                *tree(&mut v, k, r, cv) = json!(format!("0{code}"));
                rejected(&format!("claim {k}: a split added"), &v);
            }
        }
    }
    assert!(tried > 50, "{tried} flips");
}

/// Contraction and attraction covers: an `o`/`c`/`k`/`a` leaf made undecided in a certified tile,
/// or given a letter of another kind.
#[test]
fn flipped_ellipsoid_cover_leaves_are_rejected() {
    let c = certs();
    for (k, cv, to) in [
        (2, 0, 'x'),
        (2, 0, 'b'),
        (3, 1, 'x'),
        (3, 1, 'c'),
        (3, 0, 'k'),
        (3, 2, 'u'),
    ] {
        let code = c.full["claims"][k]["tiles"]["records"][0]["covers"][cv]["tree"]
            .as_str()
            .unwrap()
            .to_string();
        for pos in [
            code.find(|ch: char| ch.is_ascii_lowercase()).unwrap(),
            code.len() - 1,
        ] {
            let mut t = code.clone();
            if t[pos..pos + 1] == to.to_string() {
                continue;
            }
            t.replace_range(pos..pos + 1, &to.to_string());
            let mut v = c.full.clone();
            *tree(&mut v, k, 0, cv) = json!(t);
            rejected(&format!("claim {k} cover {cv}: leaf {pos} → {to}"), &v);
        }
    }
    // A rank digit of the attraction cover lowered to 0.
    let mut v = c.full.clone();
    let ranks = v["claims"][3]["tiles"]["records"][0]["covers"][1]["ranks"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(ranks.chars().any(|r| r != '0'), "{ranks}");
    v["claims"][3]["tiles"]["records"][0]["covers"][1]["ranks"] = json!("0".repeat(ranks.len()));
    rejected("attraction: ranks all 0", &v);
}

/// An undecided or refuted tile passed off as certified — the record (with the informative
/// partial covers and data moved into it), the tile tree, the claim's status and outcomes all
/// changed consistently.
#[test]
fn undecided_or_refuted_tiles_cannot_be_made_certified() {
    let c = certs();
    let forge = |base: &Value, k: usize, leaves: &[(char, char)]| {
        let mut v = base.clone();
        let notes = v["informative"]["claims"][k]["tiles"].clone();
        let claim = &mut v["claims"][k];
        let root = claim["tiles"]["root"].clone();
        for (i, rec) in claim["tiles"]["records"]
            .as_array_mut()
            .unwrap()
            .iter_mut()
            .enumerate()
        {
            rec["status"] = json!("certified");
            rec["refutation"] = Value::Null;
            if notes[i]["covers"].is_array() {
                rec["covers"] = notes[i]["covers"].clone();
            }
            if !notes[i]["data"].is_null() {
                rec["data"] = notes[i]["data"].clone();
            }
            for cover in rec["covers"].as_array_mut().unwrap() {
                let mut t = cover["tree"].as_str().unwrap().to_string();
                for (a, b) in leaves {
                    t = t.replace(*a, &b.to_string());
                }
                cover["tree"] = json!(t);
            }
        }
        let t = claim["tiles"]["tree"]
            .as_str()
            .unwrap()
            .replace(['u', 'r'], "c");
        claim["tiles"]["tree"] = json!(t);
        claim["status"] = json!("certified");
        claim["outcomes"] = json!({"certified": [root], "refuted": [], "undecided": []});
        v
    };
    for (name, base) in [("undecided", &c.undecided), ("witness", &c.witness)] {
        let note = &base["informative"]["claims"][0]["tiles"][0];
        assert!(
            note["covers"].is_array(),
            "{name}: no partial cover kept: {note}"
        );
        assert!(
            base["claims"][0]["tiles"]["records"][0]["covers"] == json!([]),
            "{name}"
        );
    }
    // Only the statuses: the undecided leaves stay.
    rejected("undecided → certified", &forge(&c.undecided, 0, &[]));
    // The undecided leaves called outside the set. (Calling them proved by bounds, `b`, can be
    // right: the checker refines a leaf that fails its rule, and invariance holds there.)
    rejected(
        "undecided → certified, x → o",
        &forge(&c.undecided, 0, &[('x', 'o')]),
    );
    // The witnesses' leaves called proved: the paper's bound is false there.
    rejected("refuted → certified", &forge(&c.witness, 0, &[]));
    rejected(
        "refuted → certified, r → b",
        &forge(&c.witness, 0, &[('r', 'b'), ('x', 'b')]),
    );
    rejected(
        "refuted → certified, r → m",
        &forge(&c.witness, 0, &[('r', 'm'), ('x', 'b')]),
    );
    // The period-2 orbit dropped and attraction called certified.
    let mut v = forge(&c.orbit, 1, &[]);
    v["claims"][1]["tiles"]["records"][0]["data"]["returns"] = json!(3);
    rejected("orbit refutation → certified", &v);
    // Only the claim's status, or only its outcomes.
    for base in [&c.undecided, &c.witness] {
        let mut v = base.clone();
        v["claims"][0]["status"] = json!("certified");
        rejected("status alone", &v);
        let mut v = base.clone();
        let root = v["claims"][0]["tiles"]["root"].clone();
        v["claims"][0]["outcomes"] = json!({"certified": [root], "refuted": [], "undecided": []});
        rejected("outcomes alone", &v);
    }
    // A witness moved to a state where the paper's bound holds (deep inside R).
    let mut v = c.witness.clone();
    v["claims"][0]["tiles"]["records"][0]["refutation"]["witnesses"][0]["point"] =
        json!([1.0, 0.0]);
    rejected("witness moved", &v);
}

/// Each required field removed, at the top level, in a claim, a tile record and a cover; and an
/// unknown field added outside `informative`.
#[test]
fn removed_or_added_fields_are_refused() {
    let c = certs();
    let v0 = &c.full;
    let keys = |v: &Value| -> Vec<String> { v.as_object().unwrap().keys().cloned().collect() };
    let mut places: Vec<(String, Vec<&str>)> = vec![("top".into(), vec![])];
    for k in 0..4 {
        places.push((
            format!("claim {k}"),
            vec!["claims", ["0", "1", "2", "3"][k]],
        ));
    }
    places.push(("request".into(), vec!["request"]));
    places.push(("tiles".into(), vec!["claims", "2", "tiles"]));
    places.push((
        "record".into(),
        vec!["claims", "3", "tiles", "records", "0"],
    ));
    places.push((
        "data".into(),
        vec!["claims", "3", "tiles", "records", "0", "data"],
    ));
    places.push((
        "cover".into(),
        vec!["claims", "1", "tiles", "records", "0", "covers", "0"],
    ));
    places.push(("model".into(), vec!["model"]));
    places.push(("branch".into(), vec!["model", "branches", "0"]));
    let mut n = 0;
    for (what, path) in &places {
        let path: Vec<String> = path.iter().map(|s| s.to_string()).collect();
        let obj = at(&mut v0.clone(), &path).clone();
        for key in keys(&obj) {
            // `informative` is free; a key whose value is null may be absent (serde's reading
            // of an optional field), which says the same.
            if (what == "top" && key == "informative") || obj[&key].is_null() {
                continue;
            }
            let mut v = v0.clone();
            at(&mut v, &path).as_object_mut().unwrap().remove(&key);
            if path.first().map(String::as_str) == Some("model") {
                rejected(&format!("{what}: {key} removed (hash kept)"), &v);
                rehash(&mut v);
            }
            rejected(&format!("{what}: {key} removed"), &v);
            n += 1;
        }
        let mut v = v0.clone();
        at(&mut v, &path)
            .as_object_mut()
            .unwrap()
            .insert("surplus".into(), json!(1));
        if path.first().map(String::as_str) == Some("model") {
            rehash(&mut v);
        }
        rejected(&format!("{what}: unknown key added"), &v);
    }
    assert!(n > 40, "{n} fields removed");
    // A claim removed, or two claims swapped: not the request's.
    let mut v = v0.clone();
    v["claims"].as_array_mut().unwrap().remove(1);
    rejected("a claim removed", &v);
    let mut v = v0.clone();
    v["claims"].as_array_mut().unwrap().swap(0, 1);
    rejected("two claims swapped", &v);
    let mut v = v0.clone();
    v["identities"].as_array_mut().unwrap().pop();
    rejected("an identity removed", &v);
    let mut v = v0.clone();
    v["format_version"] = json!(2);
    assert_eq!(check(&v).verdict, Verdict::Malformed);
}

/// The file cut short anywhere: malformed, exit 2 from the command line.
#[test]
fn truncated_files_are_malformed() {
    let c = certs();
    let bytes = serde_json::to_vec(&c.full).unwrap();
    let n = bytes.len();
    let mut cuts: Vec<usize> = (0..40).map(|k| k * n / 40).collect();
    cuts.extend([1, n - 2, n - 1]);
    for cut in cuts {
        let r = check_inner(&bytes[..cut]);
        assert_eq!(
            r.verdict,
            Verdict::Malformed,
            "cut at {cut} of {n}: {}",
            r.message
        );
    }
    // Through the command line: 2 for a truncated file, 1 for a tampered one, 0 for the
    // original; the worst code wins for several files.
    let dir = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let write = |name: &str, b: &[u8]| {
        let p = dir.path().join(name);
        std::fs::write(&p, b).unwrap();
        p.to_str().unwrap().to_string()
    };
    let good = write("good.json", &serde_json::to_vec(&c.pair).unwrap());
    let cut = write("cut.json", &bytes[..n / 2]);
    let mut t = c.pair.clone();
    t["claims"][0]["status"] = json!("refuted");
    let bad = write("bad.json", &serde_json::to_vec(&t).unwrap());
    let run = |files: &[&str]| {
        let (mut out, mut err) = (Vec::new(), Vec::new());
        let code = impactcheck::run(
            files.iter().map(std::ffi::OsString::from),
            &mut out,
            &mut err,
        );
        drop(std::panic::take_hook());
        code
    };
    assert_eq!(run(&[&good]), 0);
    assert_eq!(run(&[&cut]), 2);
    assert_eq!(run(&[&bad]), 1);
    assert_eq!(run(&[&good, &bad]), 1);
    assert_eq!(run(&[&bad, &cut, &good]), 2);
}

/// A certificate is UTF-8 JSON (certificate-format.md): a byte that is not UTF-8 makes the file
/// malformed wherever it is. It is found in a statement, but not in `informative`.
#[test]
fn invalid_utf8_is_malformed_everywhere() {
    let c = certs();
    let text = serde_json::to_string(&c.pair).unwrap();
    for anchor in ["\"statement\":\"for every", "\"informative\":{"] {
        let at = text
            .find(anchor)
            .unwrap_or_else(|| panic!("{anchor} not in the certificate"))
            + anchor.len();
        let mut bytes = text.as_bytes().to_vec();
        bytes.insert(at - if anchor.ends_with('{') { 0 } else { 3 }, 0x80);
        assert!(std::str::from_utf8(&bytes).is_err());
        let r = check_inner(&bytes);
        assert_eq!(
            r.verdict,
            Verdict::Malformed,
            "0x80 after {anchor}: {}",
            r.message
        );
    }
    // Inside a string of `informative`.
    let at = text
        .find("\"informative\":{\"claims\":[{\"name\":\"")
        .unwrap()
        + 30;
    let mut bytes = text.as_bytes().to_vec();
    bytes.insert(at, 0x80);
    assert!(serde_json::from_slice::<Value>(&bytes).is_err());
    let r = check_inner(&bytes);
    assert_eq!(
        r.verdict,
        Verdict::Malformed,
        "0x80 in informative: {}",
        r.message
    );
}

fn splice(base: &Value, pos: usize, len: usize, with: &[u8]) -> Vec<u8> {
    let mut bytes = serde_json::to_vec(base).unwrap();
    let p = pos % bytes.len();
    let end = (p + len).min(bytes.len());
    bytes.splice(p..end, with.iter().copied());
    bytes
}

/// A random edit: never a panic; not JSON → malformed; the same document outside
/// `informative` → valid with the same report; and a valid edited certificate never reports
/// other statuses or outcome boxes than the original (an edit cannot make it claim more).
fn random_edit(base: &Value, bytes: &[u8]) -> Result<(), TestCaseError> {
    // Without the panic guard of `check_bytes`: a panic fails the test case.
    let r = check_inner(bytes);
    match serde_json::from_slice::<Value>(bytes) {
        // (Invalid UTF-8 inside `informative` passes: `invalid_utf8_is_malformed_everywhere`.)
        Err(_) if std::str::from_utf8(bytes).is_err() => {}
        // (A number out of binary64's range inside `informative` is skipped unread by the
        // checker, as every informative value is.)
        Err(e) if e.to_string().contains("out of range") => {}
        Err(_) => prop_assert_eq!(r.verdict, Verdict::Malformed, "{}", r.message),
        Ok(mut v) => {
            let mut b = base.clone();
            if let (Some(x), Some(y)) = (v.as_object_mut(), b.as_object_mut()) {
                x.remove("informative");
                y.remove("informative");
            }
            if v == b {
                prop_assert_eq!(r.verdict, Verdict::Valid, "{}", r.message);
                prop_assert_eq!(outcomes(&r), outcomes(&check(base)));
            }
            // An edited figure (a larger λ below 1, a smaller half-width) is re-proved and
            // reported as edited: only the statuses and the outcome boxes must stay.
            let without_figures = |mut o: Value| {
                o.as_array_mut().into_iter().flatten().for_each(|c| {
                    c.as_object_mut().map(|c| c.remove("figures"));
                });
                o
            };
            if r.verdict == Verdict::Valid {
                prop_assert_eq!(
                    without_figures(outcomes(&r)),
                    without_figures(outcomes(&check(base)))
                );
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn random_byte_edits_never_pass_as_something_else(
        k in 0usize..3,
        pos in 0usize..1_000_000,
        len in 0usize..4,
        with in proptest::collection::vec(any::<u8>(), 0..4),
    ) {
        let c = certs();
        let base = [&c.pair, &c.undecided, &c.witness][k];
        random_edit(base, &splice(base, pos, len, &with))?;
    }

    #[test]
    fn random_digit_edits_never_pass_as_something_else(k in 0usize..3, pos in 0usize..1_000_000, digit in 0u8..10) {
        // A digit replaced by another: still JSON almost always, so the checks run deep.
        let c = certs();
        let base = [&c.pair, &c.undecided, &c.witness][k];
        let bytes = serde_json::to_vec(base).unwrap();
        let digits: Vec<usize> = (0..bytes.len()).filter(|i| bytes[*i].is_ascii_digit()).collect();
        let p = digits[pos % digits.len()];
        random_edit(base, &splice(base, p, 1, &[b'0' + digit]))?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn random_edits_of_the_ellipsoid_claims(pos in 0usize..1_000_000, len in 0usize..3, with in proptest::collection::vec(any::<u8>(), 0..3)) {
        let c = certs();
        random_edit(&c.orbit, &splice(&c.orbit, pos, len, &with))?;
    }
}

/// Issue 9, finding 1, on the committed puck certificate: the ż half-width of S_r is
/// r/‖L₄‖ (row 4 of L), not r/L₄₄. The two differ here by 1.5·10⁻¹² (L₄'s off-diagonal entries
/// are ~10⁻⁷), and the checker refuses the r/L₄₄ value (before any cover is re-checked).
#[test]
fn the_puck_half_width_is_checked_against_the_whole_row() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("certificates/puck_alpha-0.7_xs-11_h-31.json");
    let v0: Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let claim = &v0["claims"][3];
    assert_eq!(claim["kind"], "ellipsoid-invariance");
    let d = &claim["tiles"]["records"][0]["data"];
    let row: Vec<f64> = (0..4).map(|j| d["L"][3][j].as_f64().unwrap()).collect();
    let (r, stored) = (
        d["radius"].as_f64().unwrap(),
        d["half_widths"][3].as_f64().unwrap(),
    );
    let by_row = r / row.iter().map(|x| x * x).sum::<f64>().sqrt();
    let by_diagonal = r / row[3];
    assert!(
        stored <= by_row * (1.0 + 1e-15) && by_diagonal > by_row + 1e-12,
        "{stored} {by_row} {by_diagonal}"
    );
    let mut v = v0.clone();
    v["claims"][3]["tiles"]["records"][0]["data"]["half_widths"][3] = json!(by_diagonal);
    let c = rejected("r/L44", &v);
    assert!(
        c.message.contains("claim invariance") && c.message.contains("half-width"),
        "{}",
        c.message
    );
}
