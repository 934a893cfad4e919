//! Certificates written by the prover (`tests/data/README.md` says which and how the smaller
//! ones were cut out of them): the sound ones are valid, the prover's unsound contraction is
//! rejected, and tampered copies of the valid ones are rejected — never accepted, never a panic.

use impactcheck::json::{canonical, sha256};
use impactcheck::{check_bytes, Verdict};
use proptest::prelude::*;
use serde_json::{json, Value};

fn load(name: &str) -> Value {
    let path = format!("{}/tests/data/{name}.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

fn check(v: &Value) -> impactcheck::Checked {
    check_bytes(v.to_string().as_bytes())
}

fn statuses(v: &Value) -> Vec<&'static str> {
    let c = check(v);
    assert_eq!(c.verdict, Verdict::Valid, "{}", c.message);
    c.claims.iter().map(|r| r.status).collect()
}

/// The model's hash after an edit of the model.
fn rehash(v: &mut Value) {
    let mut s = String::new();
    canonical(&v["model"], &mut s);
    v["model_hash"] = json!(format!("sha256:{}", sha256(s.as_bytes())));
}

#[test]
fn the_provers_certificates() {
    assert_eq!(statuses(&load("osc_two")), ["certified", "certified"]);
    assert_eq!(statuses(&load("osc_attraction")), ["undecided", "certified"]);
    assert_eq!(statuses(&load("osc_refuted")), ["certified", "refuted"]);
    assert_eq!(statuses(&load("osc_undecided")), ["undecided"]);
    assert_eq!(statuses(&load("osc_witness")), ["refuted", "refuted"]);
    let c = check(&load("osc_attraction"));
    assert!(c.claims[1].figures.iter().any(|f| f == "N = 49 returns"), "{:?}", c.claims[1].figures);
    // Every identity stated is re-proved: one of a claim not in the certificate is refused.
    let mut v = load("osc_two");
    v["identities"].as_array_mut().unwrap().push(json!("claim attraction: the puck never leaves the plane"));
    let c = check(&v);
    assert!(c.verdict == Verdict::Rejected && c.message.contains("of no claim in this certificate"), "{}", c.message);
    // A contraction ellipsoid ten times too large (L / 10): it reaches states where the branch
    // is not certain (the prover's early unsound contraction, whose ellipsoid left R, was of this
    // kind).
    let mut v = load("osc_refuted");
    let rec = &mut v["claims"][0]["tiles"]["records"][0];
    for row in rec["data"]["L"].as_array_mut().unwrap() {
        for x in row.as_array_mut().unwrap() {
            *x = json!(x.as_f64().unwrap() / 10.0);
        }
    }
    rec["data"]["half_widths"] = json!(null);
    let c = check(&v);
    assert_eq!(c.verdict, Verdict::Rejected);
    assert!(
        c.message.contains("claim contraction: tile 0") && c.message.contains("contraction cover"),
        "{}",
        c.message
    );
    // An attraction claim without the contraction claim it names cannot be checked.
    let c = check(&load("osc_refuted_alone"));
    assert!(c.verdict == Verdict::Rejected && c.message.contains("into: the contraction claim"), "{}", c.message);
}

/// Applies `f` to a copy of a valid sample and expects a rejection (or a refusal) naming `want`.
fn rejected(name: &str, want: &str, f: impl Fn(&mut Value)) {
    let mut v = load(name);
    f(&mut v);
    let c = check(&v);
    assert!(matches!(c.verdict, Verdict::Rejected | Verdict::Malformed), "{name}, {want}: accepted");
    assert!(c.message.contains(want), "{name}: expected {want:?} in {:?}", c.message);
}

fn replace_in(v: &mut Value, from: &str, to: &str) {
    let s = v.as_str().unwrap().replacen(from, to, 1);
    *v = json!(s);
}

#[test]
fn tampered_samples_are_rejected() {
    let inv = |v: &mut Value| v["claims"][1]["tiles"]["records"][0]["covers"][0]["tree"].take();
    // A leaf letter flipped: a box of the invariance cover called outside the set.
    rejected("osc_two", "leaf 'o'", |v| {
        let mut t = inv(v);
        replace_in(&mut t, "b", "o");
        v["claims"][1]["tiles"]["records"][0]["covers"][0]["tree"] = t;
    });
    rejected("osc_two", "tree code", |v| {
        let mut t = inv(v);
        replace_in(&mut t, "b", "q");
        v["claims"][1]["tiles"]["records"][0]["covers"][0]["tree"] = t;
    });
    rejected("osc_two", "records for", |v| _ = v["claims"][1]["tiles"]["records"].as_array_mut().unwrap().pop());
    rejected("osc_two", "statement", |v| replace_in(&mut v["claims"][1]["statement"], "itself", "R"));
    rejected("osc_two", "model_hash", |v| v["model_hash"] = json!("sha256:0000"));
    rejected("osc_two", "outcomes", |v| v["claims"][0]["outcomes"]["certified"] = json!([[[0.0, 0.3]]]));
    rejected("osc_two", "status", |v| v["claims"][0]["status"] = json!("undecided"));
    rejected("osc_two", "tile data must be null", |v| v["claims"][0]["tiles"]["records"][0]["data"] = json!({}));
    // A model expression changed: the hash, and with the hash redone, the identity of the form.
    let form = |v: &mut Value| v["model"]["charts"][0]["forms"][1][1][2] = json!(["+", ["num", "2"], ["var", "tau"]]);
    rejected("osc_two", "model_hash", form);
    rejected("osc_two", "chart impact: beta' = alpha * (1 - v) * (2 + tau)", |v| {
        form(v);
        rehash(v);
    });
    // The peak rule's slope form and its identity.
    rejected("osc_two", "d/dv (k) = 0\" does not hold", |v| {
        v["claims"][0]["spec"]["peak"]["below"]["slope"] = json!(["num", "0"]);
    });
    // A slope form that is right but not the one listed.
    rejected("osc_two", "is not the checker's", |v| {
        let a = json!(["+", ["num", "1"], ["var", "alpha"]]);
        let (b, c) = (json!(["-", ["num", "1"], ["var", "alpha"]]), json!(["var", "alpha"]));
        let s = json!(["-", ["*", ["neg", a], c], ["*", ["*", a, b], ["var", "v"]]]);
        v["claims"][0]["spec"]["peak"]["below"]["slope"] = s;
    });
    // A rank digit lowered: a leaf whose image meets a leaf of the same rank.
    rejected("osc_attraction", "a (rank", |v| {
        let r = &mut v["claims"][1]["tiles"]["records"][0]["covers"][1]["ranks"];
        let s: String = r.as_str().unwrap().chars().map(|c| if c > '1' { '1' } else { c }).collect();
        *r = json!(s);
    });
    rejected("osc_attraction", "returns", |v| v["claims"][1]["tiles"]["records"][0]["data"]["returns"] = json!(2));
    // The shape made larger (L scaled down): a point of the ellipsoid then fails a rule.
    rejected("osc_attraction", "contraction cover", |v| {
        let l = &mut v["claims"][1]["tiles"]["records"][0]["data"]["L"][0][0];
        *l = json!(l.as_f64().unwrap() * 0.5);
    });
    rejected("osc_attraction", "root is not", |v| {
        let r = &mut v["claims"][1]["tiles"]["records"][0]["covers"][0]["root"][1][0];
        *r = json!(r.as_f64().unwrap() + 0.01);
    });
    rejected("osc_attraction", "< λ is not certain", |v| {
        v["claims"][1]["tiles"]["records"][0]["data"]["lambda"] = json!(0.2)
    });
    // Witnesses moved out of their tile or leaf, or made to refute nothing.
    let w = |v: &mut Value| v["claims"][1]["tiles"]["records"][0]["refutation"]["witnesses"][0].take();
    rejected("osc_witness", "not in the tile", |v| {
        let mut x = w(v);
        x["parameters"] = json!([0.1]);
        v["claims"][1]["tiles"]["records"][0]["refutation"]["witnesses"][0] = x;
    });
    // A witness is re-proved where it is: moved, it refutes nothing; out of its chart's box, it
    // is refused; fewer witnesses still refute, none or too many do not.
    rejected("osc_witness", "does not certainly violate", |v| {
        let mut x = w(v);
        x["point"][0] = json!(1.5);
        v["claims"][1]["tiles"]["records"][0]["refutation"]["witnesses"][0] = x;
    });
    rejected("osc_witness", "point not in the box of impact", |v| {
        let mut x = w(v);
        x["point"][0] = json!(2.5);
        v["claims"][1]["tiles"]["records"][0]["refutation"]["witnesses"][0] = x;
    });
    rejected("osc_witness", "no place", |v| {
        let mut x = w(v);
        x["place"] = json!("flight2");
        v["claims"][1]["tiles"]["records"][0]["refutation"]["witnesses"][0] = x;
    });
    let mut fewer = load("osc_witness");
    let ws = fewer["claims"][1]["tiles"]["records"][0]["refutation"]["witnesses"].as_array_mut().unwrap();
    assert!(ws.len() > 1);
    ws.truncate(1);
    assert_eq!(statuses(&fewer), ["refuted", "refuted"]);
    rejected("osc_witness", "no witness", |v| {
        v["claims"][1]["tiles"]["records"][0]["refutation"]["witnesses"] = json!([]);
    });
    rejected("osc_witness", "at most 16", |v| {
        let ws = &mut v["claims"][1]["tiles"]["records"][0]["refutation"]["witnesses"];
        let one = ws[0].clone();
        *ws = json!(vec![one; 17]);
    });
    // Tiles that are not certified record no covers; an undecided one no data either.
    rejected("osc_witness", "covers in a tile that is not certified", |v| {
        v["claims"][1]["tiles"]["records"][0]["covers"] =
            json!([{"place": "impact", "root": [[0, 2], ["-inf", 1]], "tree": "r", "ranks": null}]);
    });
    rejected("osc_undecided", "covers in a tile that is not certified", |v| {
        v["claims"][0]["tiles"]["records"][0]["covers"] =
            json!([{"place": "impact", "root": [[0, 2], ["-inf", 1]], "tree": "x", "ranks": null}]);
    });
    rejected("osc_undecided", "data in an undecided tile", |v| {
        v["claims"][0]["tiles"]["records"][0]["data"] = json!({"L": [[1]]});
    });
    rejected("osc_witness", "does not certainly violate", |v| {
        let b = &mut v["claims"][1]["spec"]["bound"];
        *b = json!(["*", ["num", "1/2"], ["var", "dE_sup"]]);
        let s = v["claims"][1]["statement"].as_str().unwrap().replace("2 * dE_sup", "1/2 * dE_sup");
        v["claims"][1]["statement"] = json!(s);
    });
    // A periodic orbit's box moved off the orbit, or its inverse spoiled.
    let orbit = |v: &mut Value| v["claims"][1]["tiles"]["records"][0]["refutation"]["orbit"].take();
    rejected("osc_refuted", "Krawczyk", |v| {
        let mut o = orbit(v);
        o["inverse"][0][0] = json!(0.5);
        v["claims"][1]["tiles"]["records"][0]["refutation"]["orbit"] = o;
    });
    rejected("osc_refuted", "orbit", |v| {
        let mut o = orbit(v);
        o["box"][1] = json!([-1.9, -1.8]);
        o["mid"][1] = json!(-1.85);
        v["claims"][1]["tiles"]["records"][0]["refutation"]["orbit"] = o;
    });
    rejected("osc_undecided", "status", |v| v["claims"][0]["tiles"]["records"][0]["status"] = json!("certified"));
    rejected("osc_undecided", "covers, expected", |v| {
        v["claims"][0]["tiles"]["records"][0]["status"] = json!("certified");
        v["claims"][0]["tiles"]["tree"] = json!("c");
        v["claims"][0]["status"] = json!("certified");
        v["claims"][0]["outcomes"] = json!({"certified": [[[0.0, 0.3333]]], "refuted": [], "undecided": []});
    });
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn mutated_samples_never_panic(k in 0usize..3, pos in 0usize..1_000_000, len in 0usize..6, with in proptest::collection::vec(any::<u8>(), 0..6)) {
        let name = ["osc_witness", "osc_undecided", "osc_refuted"][k];
        let mut bytes = load(name).to_string().into_bytes();
        let p = pos % bytes.len();
        let end = (p + len).min(bytes.len());
        bytes.splice(p..end, with);
        let _ = impactcheck::check_inner(&bytes);
    }
}
