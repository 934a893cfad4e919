//! Hand-written certificates of a 1-D model x' = a·x/2, a ∈ [0, 9/10], written by following
//! `certificate-format.md`: `invariance` of S = {x² ≤ 1}, a `contraction` around 0, an
//! `attraction` of S into it, and a `decrease` of q = x² on T = {1 ≤ q ≤ 4}; each accepted, and
//! each tampered copy rejected or refused. Also: no input makes the checker panic.

use impactcheck::{check_bytes, check_inner, json, Verdict};
use proptest::prelude::*;
use serde_json::{json, Value};

fn model() -> Value {
    json!({
        "name": "half", "title": "halving map", "source": "test", "units": "none",
        "state": [{"name": "x", "doc": "position"}], "inputs": [],
        "parameters": [{"name": "a", "doc": "gain", "range": ["0", "1"], "open": [false, false]}],
        "definitions": [["q", ["^", ["var", "x"], 2]]],
        "domain": [],
        "branches": [{"name": "only", "guard": [], "steps": [[["x"], [["/", ["*", ["var", "a"], ["var", "x"]], ["num", "2"]]]]],
                      "requires": [], "let": [], "forms": []}],
        "charts": [],
        "sets": [{"name": "S", "doc": "unit", "constraints": [["<=", ["var", "q"], ["num", "1"]]]},
                 {"name": "T", "doc": "ring", "constraints": [["<=", ["num", "1"], ["var", "q"]], ["<=", ["var", "q"], ["num", "4"]]]}],
        "equilibrium": null
    })
}

fn tiles(tree: &str, records: Vec<Value>) -> Value {
    json!({"root": [[0, 0.9]], "tree": tree, "records": records})
}

fn certified() -> Value {
    json!({"certified": [[[0, 0.9]]], "refuted": [], "undecided": []})
}

fn record(status: &str, data: Value, covers: Vec<Value>) -> Value {
    json!({"status": status, "data": data, "covers": covers, "refutation": null})
}

fn cover(root: Value, tree: &str, ranks: Value) -> Value {
    json!({"place": "state", "root": root, "tree": tree, "ranks": ranks})
}

/// A contraction cover in the ellipsoid's coordinates, root [−r, r].
fn ball(r: f64, tree: &str) -> Value {
    json!({"place": "ellipsoid", "root": [[-r, r]], "tree": tree, "ranks": null})
}

fn ell(returns: Option<i64>) -> Value {
    let mut d = json!({"L": [[1]], "radius": 0.5, "lambda": 0.6, "gain": null});
    if let Some(n) = returns {
        d["returns"] = json!(n);
    }
    d
}

const CONTRACTION: &str = "for every parameter value in a certified tile: the part K in the domain of the ellipsoid {x : |Lᵀ(x - c)|_2 <= r} around the fixed point c = (0) lies in the set S and in branch only, f maps K into itself, and |f(x) - f(y)|_P <= λ |x - y|_P on K, with P = LLᵀ and λ < 1";

fn claims() -> Vec<Value> {
    let all = json!([["-inf", "inf"]]);
    vec![
        json!({"name": "invariance", "kind": "invariance", "spec": {"set": "S", "places": ["state"]},
               "statement": "for every parameter value in a certified tile: f maps the set S into itself",
               "status": "certified", "tiles": tiles("c", vec![record("certified", Value::Null, vec![cover(all.clone(), "000obb0b0bo", Value::Null)])]),
               "outcomes": certified()}),
        json!({"name": "contraction", "kind": "contraction",
               "spec": {"center": [["num", "0"]], "branch": "only", "inside": "S", "loop": "open"},
               "statement": CONTRACTION, "status": "certified",
               "tiles": tiles("c", vec![record("certified", ell(None), vec![ball(0.5, "c")])]),
               "outcomes": certified()}),
        json!({"name": "attraction", "kind": "attraction",
               "spec": {"set": "S", "into": "contraction", "places": ["state"], "refute": null},
               "statement": "for every parameter value in a certified tile: every orbit of f from the set S enters the contracting ellipsoid of claim contraction within N returns",
               "status": "certified",
               "tiles": tiles("c", vec![record("certified", ell(Some(2)), vec![ball(0.5, "c"), cover(all.clone(), "000oa0ak00ka0ao", json!("1001"))])]),
               "outcomes": certified()}),
        json!({"name": "decrease", "kind": "decrease",
               "spec": {"function": "q", "set": "T", "bound": ["num", "-1/2"], "places": ["state"], "peak": null},
               "statement": "for every parameter value in a certified tile and every state x of the set T: q(f(x)) - q(x) <= -1/2, and -1/2 < 0",
               "status": "certified", "tiles": tiles("c", vec![record("certified", Value::Null, vec![cover(all, "0000ob0bb0bo00ob00bb0bo", Value::Null)])]),
               "outcomes": certified()}),
    ]
}

fn hash(m: &Value) -> String {
    let mut s = String::new();
    json::canonical(m, &mut s);
    format!("sha256:{}", json::sha256(s.as_bytes()))
}

fn certificate(claims: Vec<Value>) -> Value {
    let m = model();
    let names: Vec<Value> = claims.iter().map(|c| c["name"].clone()).collect();
    let ids: Vec<Value> = if names.contains(&json!("contraction")) {
        vec![json!("claim contraction: the center is a fixed point of branch only")]
    } else {
        vec![]
    };
    json!({"format": "impactcert-certificate", "format_version": 3, "generator": "hand", "model_hash": hash(&m), "model": m,
           "request": {"parameters": [[0, 0.9]], "claims": names, "budgets": {}, "shard": null},
           "identities": ids, "claims": claims, "informative": {"note": "anything"}})
}

fn check(v: &Value) -> impactcheck::Checked {
    check_bytes(v.to_string().as_bytes())
}

#[test]
fn hand_written_certificates_are_valid() {
    let c = check(&certificate(claims()));
    assert_eq!(c.verdict, Verdict::Valid, "{}", c.message);
    assert_eq!(c.claims.len(), 4);
    assert!(c.claims.iter().all(|r| r.status == "certified"));
    let text = impactcheck::text("f.json", &c);
    assert!(
        text.contains("f.json: valid") && text.contains("q = x^2") && text.contains("radius >= 5e-1, λ <= 6e-1"),
        "{text}"
    );
    assert!(text.contains("N = 2 returns") && text.contains("bound <= -5e-1"), "{text}");
    let rec: Value = serde_json::from_str(&impactcheck::record("f.json", &c)).unwrap();
    assert_eq!(rec["claims"][0]["outcomes"]["certified"], json!([[[0.0, 0.9]]]));
}

/// Applies `f` to claim `k` of a valid certificate and returns the verdict and message.
fn tamper(k: usize, f: impl Fn(&mut Value)) -> (Verdict, String) {
    let mut cl = claims();
    f(&mut cl[k]);
    let c = check(&certificate(cl));
    (c.verdict, c.message)
}

#[test]
fn tampered_certificates_are_rejected() {
    let rej = |k: usize, f: &dyn Fn(&mut Value), want: &str| {
        let (v, m) = tamper(k, f);
        assert_eq!(v, Verdict::Rejected, "{want}: {m}");
        assert!(m.contains(want), "expected {want:?} in {m:?}");
    };
    let tree = |c: &mut Value, t: &str| c["tiles"]["records"][0]["covers"][0]["tree"] = json!(t);
    rej(0, &|c| tree(c, "000obo0b0bo"), "leaf 'o'");
    // Local refinement proves a coarse leaf whose halves pass (three levels deep).
    assert_eq!(tamper(0, |c| tree(c, "b")).0, Verdict::Valid);
    rej(0, &|c| tree(c, "0bo"), "leaf 'o'");
    rej(0, &|c| c["statement"] = json!("f maps S into itself"), "statement");
    rej(1, &|c| c["tiles"]["records"][0]["data"]["lambda"] = json!(0.4), "< λ is not certain");
    rej(1, &|c| c["tiles"]["records"][0]["data"]["radius"] = json!(1.5), "root is not");
    rej(1, &|c| c["tiles"]["records"][0]["data"]["L"] = json!([[-1]]), "lower triangular");
    rej(1, &|c| c["tiles"]["records"][0]["data"]["half_widths"] = json!([0.51]), "half-width 0");
    let negative = tamper(1, |c| c["tiles"]["records"][0]["data"]["half_widths"] = json!([-0.1]));
    assert_eq!(negative.0, Verdict::Malformed, "negative half-width: {}", negative.1);
    // Ranks that the refinement of the leaves still proves (every image is in |x| <= 0.45), and
    // a leaf of rank 0 whose image meets itself.
    let ranks = |c: &mut Value, t: &str, r: &str| {
        c["tiles"]["records"][0]["covers"][1]["tree"] = json!(t);
        c["tiles"]["records"][0]["covers"][1]["ranks"] = json!(r);
    };
    assert_eq!(tamper(2, |c| ranks(c, "000oa0ak00ka0ao", "0000")).0, Verdict::Valid);
    rej(2, &|c| ranks(c, "000oa0aa00ka0ao", "10001"), "a (rank 0): the image meets leaf a (rank 0)");
    rej(2, &|c| c["tiles"]["records"][0]["data"]["returns"] = json!(1), "returns");
    let bound = |c: &mut Value, b: &str| {
        c["spec"]["bound"] = json!(["num", b]);
        c["statement"] = json!(format!("for every parameter value in a certified tile and every state x of the set T: q(f(x)) - q(x) <= {b}, and {b} < 0"));
    };
    assert_eq!(tamper(3, |c| bound(c, "-3/4")).0, Verdict::Valid, "true: q' - q <= -0.7975");
    rej(3, &|c| bound(c, "-4/5"), "b: sup");
    rej(3, &|c| bound(c, "1"), "tile condition");
    rej(3, &|c| c["outcomes"]["certified"] = json!([[[0, 0.5]]]), "outcomes");
    rej(3, &|c| c["status"] = json!("undecided"), "status");
    // An undecided tile records no covers (it claims nothing).
    rej(
        0,
        &|c| {
            c["tiles"]["tree"] = json!("u");
            c["tiles"]["records"][0]["status"] = json!("undecided");
            c["status"] = json!("undecided");
            c["outcomes"] = json!({"certified": [], "refuted": [], "undecided": [[[0, 0.9]]]});
        },
        "covers in a tile that is not certified",
    );
    // Certified, but the cover has an undecided or a refuted leaf.
    rej(0, &|c| tree(c, "000obb0b0bx"), "is 'x', neither a split nor a leaf letter");
    rej(0, &|c| tree(c, "000obb0b0br"), "is 'r', neither a split nor a leaf letter");
    // A cover that covers only part of the state space.
    rej(0, &|c| c["tiles"]["records"][0]["covers"][0]["root"] = json!([[-2, 2]]), "root");
    // Places must cover the set.
    rej(0, &|c| c["spec"]["places"] = json!([]), "places");
    // An undecided tile beside a certified one.
    let (v, m) = tamper(0, |c| {
        c["tiles"]["tree"] = json!("0cu");
        let r = c["tiles"]["records"][0].clone();
        let u = json!({"status": "undecided", "data": null, "covers": [], "refutation": null});
        c["tiles"]["records"] = json!([r, u]);
        c["status"] = json!("undecided");
        c["outcomes"] = json!({"certified": [[[0, 0.45]]], "refuted": [], "undecided": [[[0.45, 0.9]]]});
    });
    assert_eq!(v, Verdict::Valid, "{m}");
}

#[test]
fn a_witness_refutes_a_false_bound() {
    // q' − q = (a²/4 − 1)x² = −0.7975 at x = 1, a = 0.9: above the bound −9/10.
    let mut cl = claims();
    let d = &mut cl[3];
    d["spec"]["bound"] = json!(["num", "-9/10"]);
    d["statement"] = json!("for every parameter value in a certified tile and every state x of the set T: q(f(x)) - q(x) <= -9/10, and -9/10 < 0");
    d["tiles"] = tiles(
        "r",
        vec![json!({"status": "refuted", "data": null, "covers": [],
        "refutation": {"witnesses": [{"place": "state", "point": [1], "parameters": [0.9]}]}})],
    );
    d["status"] = json!("refuted");
    d["outcomes"] = json!({"certified": [], "refuted": [[[0, 0.9]]], "undecided": []});
    let c = check(&certificate(cl.clone()));
    assert_eq!(c.verdict, Verdict::Valid, "{}", c.message);
    assert_eq!(c.claims[3].status, "refuted");
    // A witness that does not violate the claim is rejected.
    cl[3]["tiles"]["records"][0]["refutation"]["witnesses"][0]["parameters"] = json!([0.0]);
    cl[3]["tiles"]["records"][0]["refutation"]["witnesses"][0]["point"] = json!([2]);
    let c = check(&certificate(cl));
    assert_eq!(c.verdict, Verdict::Rejected);
    assert!(c.message.contains("witness"), "{}", c.message);
}

#[test]
fn malformed_documents_are_refused() {
    let good = certificate(claims()).to_string();
    for (bad, want) in [
        (good.replacen("\"generator\"", "\"extra\": 1, \"generator\"", 1), "unknown field"),
        (good.replacen("\"generator\"", "\"format\": 2, \"generator\"", 1), "duplicate"),
        (good.replacen("\"format_version\":3", "\"format_version\":2", 1), "version"),
        (good.replacen("\"refutation\":null", "\"refutation\":null,\"why\":0", 1), "unknown field"),
        ("[1, 2".into(), "JSON"),
    ] {
        let c = check_bytes(bad.as_bytes());
        assert_eq!(c.verdict, Verdict::Malformed, "{want}: {}", c.message);
        assert!(c.message.contains(want), "{want}: {}", c.message);
    }
    let mut v = certificate(claims());
    v["model_hash"] = json!("sha256:00");
    assert_eq!(check(&v).verdict, Verdict::Rejected);
    let mut v = certificate(claims());
    v["identities"] = json!([]);
    assert!(check(&v).message.contains("identity"));
    let mut v = certificate(claims());
    v["request"]["parameters"] = json!([[0, 2]]);
    assert!(check(&v).message.contains("range"));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    #[test]
    fn no_panic_on_random_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let _ = check_inner(&bytes);
    }

    #[test]
    fn no_panic_on_mutated_certificates(pos in 0usize..100_000, len in 0usize..8, with in proptest::collection::vec(any::<u8>(), 0..8)) {
        let mut bytes = certificate(claims()).to_string().into_bytes();
        let p = pos % bytes.len();
        let end = (p + len).min(bytes.len());
        bytes.splice(p..end, with);
        let _ = check_inner(&bytes);
    }
}

/// The peak rule on x' = a·x/2 with x ≥ 0, in a chart: q' − q = (a²/4 − 1)x² ≤ a²/4 − 1 on
/// T = {1 ≤ q ≤ 4}, the supremum approached at x = 1 (below: a constant majorant and the
/// remainder (a²/4 − 1)(q − 1) ≤ 0; above: the majorant (a²/4 − 1)x², falling).
#[test]
fn the_peak_rule_in_a_chart() {
    let mut m = model();
    m["domain"] = json!([["<=", ["num", "0"], ["var", "x"]]]);
    m["charts"] = json!([{"name": "all", "coordinates": ["x"], "box": [["-inf", "inf"]], "state": [["var", "x"]],
        "inverse": [["var", "x"]], "branch": "only", "roots": [], "let": [], "forms": []}]);
    let k = json!(["-", ["/", ["^", ["var", "a"], 2], ["num", "4"]], ["num", "1"]]);
    let side = |m: Value, s: Value, r: Value| json!({"majorant": m, "slope": s, "remainder": r});
    let two = json!(["*", ["num", "2"], k]);
    let peak = json!({"along": "x", "at": ["num", "1"], "places": ["all"],
        "below": side(k.clone(), Value::Null, json!(["*", k, ["-", ["var", "q"], ["num", "1"]]])),
        "above": side(json!(["*", k, ["^", ["var", "x"], 2]]), json!(["*", two, ["var", "x"]]), json!(["num", "0"]))});
    let spec = json!({"function": "q", "set": "T", "bound": k, "places": ["all"], "peak": peak});
    let st = "for every parameter value in a certified tile and every state x of the set T: q(f(x)) - q(x) <= a^2 / 4 - 1, and a^2 / 4 - 1 < 0";
    let claim = |tree: &str| {
        json!({"name": "peak", "kind": "decrease", "spec": spec, "statement": st, "status": "certified",
        "tiles": tiles("c", vec![record("certified", Value::Null, vec![json!({"place": "all", "root": [["-inf", "inf"]], "tree": tree, "ranks": null})])]),
        "outcomes": certified()})
    };
    let ids = [
        "chart all: inverse.x of the state map is x",
        "claim peak: q' - q = (a^2 / 4 - 1) + ((a^2 / 4 - 1) * (q - 1)) at all",
        "claim peak: q' - q = ((a^2 / 4 - 1) * x^2) + (0) at all",
        "claim peak: (a^2 / 4 - 1) at x = 1 is a^2 / 4 - 1",
        "claim peak: ((a^2 / 4 - 1) * x^2) at x = 1 is a^2 / 4 - 1",
        "claim peak: d/dx ((a^2 / 4 - 1) * x^2) = 2 * (a^2 / 4 - 1) * x",
    ];
    let cert = |tree: &str| {
        let mut c = certificate(vec![claim(tree)]);
        c["model_hash"] = json!(hash(&m));
        c["model"] = m.clone();
        c["identities"] = json!(ids);
        c
    };
    let c = check(&cert("0o0mm"));
    assert_eq!(c.verdict, Verdict::Valid, "{}", c.message);
    // A plain bound cannot reach the supremum; a wrong majorant is caught by its identity.
    assert!(check(&cert("0o0bb")).message.contains("leaf 'b'"));
    let mut bad = cert("0o0mm");
    bad["claims"][0]["spec"]["peak"]["above"]["remainder"] = json!(["num", "1"]);
    assert!(check(&bad).message.contains("identity"), "{}", check(&bad).message);
}

/// The command line: every file is reported, exit codes, JSON records, a closed pipe.
#[test]
fn the_command_line() {
    use std::process::{Command, Stdio};
    let dir = std::env::temp_dir().join(format!("impactcheck-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = |name: &str, v: &str| {
        let p = dir.join(name);
        std::fs::write(&p, v).unwrap();
        p.display().to_string()
    };
    let good = file("good.json", &certificate(claims()).to_string());
    let mut bad = claims();
    bad[0]["statement"] = json!("something else");
    let bad = file("bad.json", &certificate(bad).to_string());
    let junk = file("junk.json", "{\"format\": ");
    let mut und = claims();
    und[0]["tiles"]["records"][0]["covers"] = json!([]);
    und[0]["tiles"]["tree"] = json!("u");
    und[0]["tiles"]["records"][0]["status"] = json!("undecided");
    und[0]["status"] = json!("undecided");
    und[0]["outcomes"] = json!({"certified": [], "refuted": [], "undecided": [[[0, 0.9]]]});
    let und = file("undecided.json", &certificate(und).to_string());
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_impactcheck")).args(args).output().unwrap();
        (out.status.code(), String::from_utf8_lossy(&out.stdout).into_owned())
    };
    let (code, text) = run(&[&good]);
    assert_eq!(code, Some(0), "{text}");
    assert!(
        text.contains(": valid\n")
            && text.contains("the model this certificate is about")
            && text.contains("claim decrease (decrease): certified"),
        "{text}"
    );
    let (code, text) = run(&["--format", "json", &good, &bad]);
    assert_eq!(code, Some(1));
    let recs: Vec<Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!((recs[0]["verdict"].as_str(), recs[1]["verdict"].as_str()), (Some("valid"), Some("rejected")));
    assert!(recs[1]["message"].as_str().unwrap().contains("claim invariance: statement"));
    assert_eq!(recs[0]["claims"][1]["outcomes"]["certified"], json!([[[0.0, 0.9]]]));
    let (code, text) = run(&[&bad, &junk, "/nonexistent/file.json", &good]);
    assert_eq!(code, Some(2));
    assert!(
        text.contains("rejected: ")
            && text.contains("malformed: ")
            && text.contains("unreadable: ")
            && text.contains("good.json: valid")
    );
    assert_eq!(run(&[&und]).0, Some(0));
    assert_eq!(run(&["--require-certified", &und]).0, Some(4));
    assert_eq!(run(&["--require-certified", &good]).0, Some(0));
    assert_eq!(run(&["--help"]).0, Some(0));
    assert_eq!(run(&["--frobnicate", &good]).0, Some(2));
    assert_eq!(run(&[]).0, Some(2));
    // A closed stdout: no panic, the usual exit code.
    let mut child = Command::new(env!("CARGO_BIN_EXE_impactcheck"))
        .args([&good, &good, &good])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0));
    let _ = std::fs::remove_dir_all(&dir);
}

/// An orbit refutation: with x' = x/2 where x² < 1/4 and x' = −x³ elsewhere, ±1 is a
/// period-2 orbit of S = {x² ≤ 4} that never enters the ellipsoid |x| ≤ 0.4 around 0.
#[test]
fn a_periodic_orbit_refutes_attraction() {
    let mut m = model();
    let q = json!(["var", "q"]);
    let quarter = json!(["num", "1/4"]);
    m["branches"] = json!([
        {"name": "in", "guard": [["<", q, quarter]], "steps": [[["x"], [["/", ["var", "x"], ["num", "2"]]]]], "requires": [], "let": [], "forms": []},
        {"name": "out", "guard": [["<=", quarter, q]], "steps": [[["x"], [["neg", ["^", ["var", "x"], 3]]]]], "requires": [], "let": [], "forms": []}]);
    m["sets"] = json!([{"name": "S", "doc": "", "constraints": [["<=", q, ["num", "4"]]]}]);
    let ell = |ret: bool| {
        let mut d = json!({"L": [[1]], "radius": 0.4, "lambda": 0.6, "gain": null});
        if ret {
            d["returns"] = json!(0);
        }
        d
    };
    let st = CONTRACTION.replace("branch only", "branch in");
    let contraction = json!({"name": "contraction", "kind": "contraction",
        "spec": {"center": [["num", "0"]], "branch": "in", "inside": "S", "loop": "open"}, "statement": st, "status": "certified",
        "tiles": tiles("c", vec![record("certified", ell(false), vec![ball(0.4, "c")])]), "outcomes": certified()});
    let orbit = |mid: f64| {
        json!({"status": "refuted", "data": ell(false), "covers": [],
        "refutation": {"orbit": {"box": [[0.99, 1.01]], "mid": [mid], "inverse": [[0.125]]}}})
    };
    let attraction = |mid: f64| {
        json!({"name": "attraction", "kind": "attraction",
        "spec": {"set": "S", "into": "contraction", "places": ["state"], "refute": {"branches": ["out", "out"], "seed": [["num", "1"]]}},
        "statement": "for every parameter value in a certified tile: every orbit of f from the set S enters the contracting ellipsoid of claim contraction within N returns",
        "status": "refuted", "tiles": tiles("r", vec![orbit(mid)]), "outcomes": {"certified": [], "refuted": [[[0, 0.9]]], "undecided": []}})
    };
    let cert = |mid: f64| {
        let mut c = certificate(vec![contraction.clone(), attraction(mid)]);
        c["model_hash"] = json!(hash(&m));
        c["model"] = m.clone();
        c["identities"] = json!(["claim contraction: the center is a fixed point of branch in"]);
        c
    };
    let c = check(&cert(1.0));
    assert_eq!(c.verdict, Verdict::Valid, "{}", c.message);
    assert_eq!((c.claims[0].status, c.claims[1].status), ("certified", "refuted"));
    let c = check(&cert(1.02));
    assert!(c.verdict == Verdict::Rejected && c.message.contains("Krawczyk"), "{}", c.message);
}

/// The claims about a fixed point on x' = a·x + u (u* = 0, x* = 0): an exact fixed point, a
/// Krawczyk fixed point of f − 0 − x, stability (open and closed loop, of both), a spectrum
/// refutation, a residual refutation and controllability.
#[test]
fn fixed_point_claims() {
    let mut m = model();
    m["inputs"] = json!([{"name": "u", "doc": "input"}]);
    m["equilibrium"] = json!({"state": [["num", "0"]], "input": [["num", "0"]]});
    m["branches"][0]["steps"] = json!([[["x"], [["+", ["*", ["var", "a"], ["var", "x"]], ["var", "u"]]]]]);
    m["parameters"][0]["range"] = json!(["0", "4"]);
    let any = "for every parameter value in a certified tile";
    let claim = |name: &str, kind: &str, spec: Value, st: String, data: Value| {
        json!({"name": name, "kind": kind, "spec": spec, "statement": st, "status": "certified",
               "tiles": tiles("c", vec![record("certified", data, vec![])]), "outcomes": certified()})
    };
    let k = json!({"box": [[-1, 1]], "mid": [0], "inverse": [[-1.5384615384615385]], "gain": null});
    let st = |c: &str| {
        format!("{any}: the Jacobian of f at the fixed point of claim {c} has spectral radius < λ <= 1, so the fixed point is locally asymptotically stable")
    };
    let exact = |x: &str| {
        format!("x* = ({x}) is a fixed point for the input u* = (0): f(x*, u*) = x* for every parameter value where both sides are defined (exact identity)")
    };
    let at = json!({"at": {"state": [["num", "0"]], "input": [["num", "0"]]}});
    let claims = vec![
        claim("fp", "fixed-point", at, exact("0"), Value::Null),
        claim(
            "fpk",
            "fixed-point",
            json!({"branch": "only", "shift": [["num", "0"]], "loop": "open", "seed": [["num", "0"]]}),
            format!("{any}: f(x) - (0) - x has exactly one zero in the tile's box"),
            k.clone(),
        ),
        claim(
            "st",
            "stable",
            json!({"fixed-point": "fp", "loop": "open"}),
            st("fp"),
            json!({"L": [[1]], "lambda": 0.6, "gain": null, "fixed_point": null}),
        ),
        claim(
            "stk",
            "stable",
            json!({"fixed-point": "fpk", "loop": "open"}),
            format!("{any}: the Jacobian of f at the fixed point in the tile's Krawczyk box (the only zero there of f(x) - shift - x, proved as for claim fpk) has spectral radius < λ <= 1, so the fixed point is locally asymptotically stable"),
            json!({"L": [[1]], "lambda": 0.6, "gain": null, "fixed_point": k}),
        ),
        claim(
            "stc",
            "stable",
            json!({"fixed-point": "fp", "loop": "closed"}),
            st("fp"),
            json!({"L": [[1]], "lambda": 0.3, "gain": [[-0.3]], "fixed_point": null}),
        ),
        claim(
            "ctrl",
            "controllability",
            json!({"columns": [1]}),
            format!("{any}: the minor of columns (1) of [B, AB, ..., A^(n-1)B] at the equilibrium is nonzero"),
            Value::Null,
        ),
    ];
    let cert = |claims: Vec<Value>, a: [f64; 2]| {
        let mut c = certificate(claims);
        for cl in c["claims"].as_array_mut().unwrap() {
            cl["tiles"]["root"] = json!([a]);
            let s = cl["status"].as_str().unwrap().to_string();
            cl["outcomes"][s] = json!([[a]]);
        }
        c["request"]["parameters"] = json!([a]);
        c["model_hash"] = json!(hash(&m));
        c["model"] = m.clone();
        c["identities"] = json!([]);
        c
    };
    let c = check(&cert(claims.clone(), [0.2, 0.5]));
    assert_eq!(c.verdict, Verdict::Valid, "{}", c.message);
    assert!(c.claims.iter().all(|r| r.status == "certified"));
    // λ too small for a = 1/2; the closed loop with another gain; a Krawczyk box off the zero.
    let mut bad = claims.clone();
    bad[2]["tiles"]["records"][0]["data"]["lambda"] = json!(0.45);
    assert!(check(&cert(bad, [0.2, 0.5])).message.contains("Stein"));
    let mut bad = claims.clone();
    bad[4]["tiles"]["records"][0]["data"]["gain"] = json!([[0.5]]);
    assert!(check(&cert(bad, [0.2, 0.5])).message.contains("Stein"));
    let mut bad = claims.clone();
    bad[1]["tiles"]["records"][0]["data"]["box"] = json!([[0.5, 1]]);
    bad[1]["tiles"]["records"][0]["data"]["mid"] = json!([0.75]);
    assert!(check(&cert(bad, [0.2, 0.5])).message.contains("Krawczyk"));
    // A fixed point that is not one: certified is rejected, a residual refutes it.
    let mut bad = claims[..1].to_vec();
    bad[0]["spec"]["at"]["state"] = json!([["num", "1"]]);
    bad[0]["statement"] = json!(exact("1"));
    assert!(check(&cert(bad.clone(), [0.2, 0.5])).message.contains("identity is not proved"));
    bad[0]["status"] = json!("refuted");
    bad[0]["tiles"]["tree"] = json!("r");
    bad[0]["tiles"]["records"][0]["status"] = json!("refuted");
    bad[0]["tiles"]["records"][0]["refutation"] = json!({"residual": [0]});
    bad[0]["outcomes"] = json!({"certified": [], "refuted": [], "undecided": []});
    let c = check(&cert(bad.clone(), [0.2, 0.5]));
    assert_eq!(c.verdict, Verdict::Valid, "{}", c.message);
    assert!(check(&cert(bad, [1.0, 1.0])).message.contains("residual 0: not certainly nonzero"));
    // For a ∈ [2, 3] the fixed point is unstable: det(I − J) = 1 − a < 0.
    let mut refuted = claims[..3].to_vec();
    refuted[1]["tiles"]["records"][0]["data"]["inverse"] = json!([[0.6666666666666666]]);
    refuted[2]["status"] = json!("refuted");
    refuted[2]["tiles"]["tree"] = json!("r");
    refuted[2]["tiles"]["records"][0]["status"] = json!("refuted");
    refuted[2]["tiles"]["records"][0]["refutation"] = json!({"spectrum": "det(I - J) < 0"});
    refuted[2]["tiles"]["records"][0]["data"] = json!({"gain": null, "fixed_point": null});
    refuted[2]["outcomes"] = json!({"certified": [], "refuted": [], "undecided": []});
    let c = check(&cert(refuted.clone(), [2.0, 3.0]));
    assert_eq!(c.verdict, Verdict::Valid, "{}", c.message);
    assert_eq!(c.claims[2].status, "refuted");
    refuted[2]["tiles"]["records"][0]["refutation"] = json!({"spectrum": "det(I + J) < 0"});
    assert!(check(&cert(refuted, [2.0, 3.0])).message.contains("not certainly"));
}

/// Kind `ellipsoid-invariance`: the contraction's ellipsoid without a factor λ, proved by the
/// mean-value form (f(x) = x/2 maps |x| <= 1/2 into |x| <= 1/4); λ given, or missing from a
/// `contraction` tile, is refused.
#[test]
fn an_invariant_ellipsoid_without_a_factor() {
    let mut inv = claims()[1].clone();
    inv["name"] = json!("ellipse");
    inv["kind"] = json!("ellipsoid-invariance");
    inv["statement"] = json!(CONTRACTION.replace(
        "f maps K into itself, and |f(x) - f(y)|_P <= λ |x - y|_P on K, with P = LLᵀ and λ < 1",
        "and f maps K into itself"
    ));
    inv["tiles"]["records"][0]["data"] = json!({"L": [[1]], "radius": 0.5, "gain": null});
    let cert = |c: Value| {
        let mut v = certificate(vec![c]);
        v["identities"] = json!(["claim ellipse: the center is a fixed point of branch only"]);
        check(&v)
    };
    let c = cert(inv.clone());
    assert_eq!(c.verdict, Verdict::Valid, "{}", c.message);
    assert!(impactcheck::text("f.json", &c).contains("radius >= 5e-1"));
    let mut with_lambda = inv.clone();
    with_lambda["tiles"]["records"][0]["data"]["lambda"] = json!(0.6);
    assert_ne!(cert(with_lambda).verdict, Verdict::Valid);
    let mut too_large = inv.clone();
    too_large["tiles"]["records"][0]["data"]["half_widths"] = json!([0.6]);
    assert_ne!(cert(too_large).verdict, Verdict::Valid);
    let mut contraction = inv;
    contraction["kind"] = json!("contraction");
    assert_ne!(cert(contraction).verdict, Verdict::Valid);
}

/// An ellipsoid centred on a Krawczyk fixed point (a claim `fpk` without shift): its tile data
/// carries the Krawczyk box, re-proved per tile; without it, with a box off the fixed point, or
/// centred on a claim with a shift, the certificate is not valid.
#[test]
fn an_ellipsoid_around_a_krawczyk_fixed_point() {
    let any = "for every parameter value in a certified tile";
    let k = json!({"box": [[-0.001, 0.001]], "mid": [0], "inverse": [[-1.2903225806451613]], "gain": null});
    let fpk = json!({"name": "fpk", "kind": "fixed-point",
        "spec": {"branch": "only", "shift": [["num", "0"]], "loop": "open", "seed": [["num", "0"]]},
        "statement": format!("{any}: f(x) - (0) - x has exactly one zero in the tile's box"),
        "status": "certified", "tiles": tiles("c", vec![record("certified", k.clone(), vec![])]),
        "outcomes": certified()});
    let mut ell_claim = claims()[1].clone();
    ell_claim["spec"] = json!({"fixed-point": "fpk", "branch": "only", "inside": "S", "loop": "open"});
    ell_claim["statement"] =
        json!(CONTRACTION
            .replace("c = (0)", "c in the tile's Krawczyk box (the only one there, proved as for claim fpk)"));
    let mut data = ell(None);
    data["fixed_point"] = k;
    ell_claim["tiles"]["records"][0]["data"] = data;
    let cert = |f: &Value, e: &Value| {
        let mut v = certificate(vec![f.clone(), e.clone()]);
        v["identities"] = json!([]);
        check(&v)
    };
    let c = cert(&fpk, &ell_claim);
    assert_eq!(c.verdict, Verdict::Valid, "{}", c.message);
    assert_eq!(c.claims[1].status, "certified");
    let mut no_box = ell_claim.clone();
    no_box["tiles"]["records"][0]["data"]["fixed_point"] = Value::Null;
    let c = cert(&fpk, &no_box);
    assert!(c.verdict != Verdict::Valid && c.message.contains("fixed_point"), "{}", c.message);
    let mut off = ell_claim.clone();
    off["tiles"]["records"][0]["data"]["fixed_point"]["box"] = json!([[0.5, 1]]);
    off["tiles"]["records"][0]["data"]["fixed_point"]["mid"] = json!([0.75]);
    let c = cert(&fpk, &off);
    assert!(c.verdict != Verdict::Valid && c.message.contains("Krawczyk"), "{}", c.message);
    let mut shifted = fpk.clone();
    shifted["spec"]["shift"] = json!([["num", "1/10"]]);
    shifted["statement"] = json!(format!("{any}: f(x) - (1/10) - x has exactly one zero in the tile's box"));
    let c = cert(&shifted, &ell_claim);
    assert!(c.verdict != Verdict::Valid && c.message.contains("without shift"), "{}", c.message);
    let mut exact_statement = ell_claim;
    exact_statement["statement"] = json!(CONTRACTION);
    assert_ne!(cert(&fpk, &exact_statement).verdict, Verdict::Valid);
}

/// In the closed loop x' = a·x + u, u = K·x (K = −0.3), an ellipsoid around the Krawczyk fixed
/// point of the same closed loop is valid; a Krawczyk box proved for another gain is not.
#[test]
fn a_krawczyk_centre_in_the_closed_loop_has_the_ellipsoids_gain() {
    let mut m = model();
    m["inputs"] = json!([{"name": "u", "doc": "input"}]);
    m["equilibrium"] = json!({"state": [["num", "0"]], "input": [["num", "0"]]});
    m["branches"][0]["steps"] = json!([[["x"], [["+", ["*", ["var", "a"], ["var", "x"]], ["var", "u"]]]]]);
    let any = "for every parameter value in a certified tile";
    let k = json!({"box": [[-0.001, 0.001]], "mid": [0], "inverse": [[-1.0526315789473684]], "gain": [[-0.3]]});
    let fpk = json!({"name": "fpk", "kind": "fixed-point",
        "spec": {"branch": "only", "shift": [["num", "0"]], "loop": "closed", "seed": [["num", "0"]]},
        "statement": format!("{any}: f(x) - (0) - x has exactly one zero in the tile's box"),
        "status": "certified", "tiles": tiles("c", vec![record("certified", k.clone(), vec![])]),
        "outcomes": certified()});
    let mut e = claims()[1].clone();
    e["spec"] = json!({"fixed-point": "fpk", "branch": "only", "inside": "S", "loop": "closed"});
    e["statement"] =
        json!(CONTRACTION
            .replace("c = (0)", "c in the tile's Krawczyk box (the only one there, proved as for claim fpk)"));
    e["tiles"]["records"][0]["data"] =
        json!({"L": [[1]], "radius": 0.5, "lambda": 0.6, "gain": [[-0.3]], "fixed_point": k});
    let stk = json!({"name": "stk", "kind": "stable", "spec": {"fixed-point": "fpk", "loop": "closed"},
        "statement": format!("{any}: the Jacobian of f at the fixed point in the tile's Krawczyk box (the only zero there of f(x) - shift - x, proved as for claim fpk) has spectral radius < λ <= 1, so the fixed point is locally asymptotically stable"),
        "status": "certified",
        "tiles": tiles("c", vec![record("certified", json!({"L": [[1]], "lambda": 0.6, "gain": [[-0.3]], "fixed_point": k}), vec![])]),
        "outcomes": certified()});
    let cert = |e: &Value, a: [f64; 2]| {
        let mut c = certificate(vec![fpk.clone(), e.clone(), stk.clone()]);
        for cl in c["claims"].as_array_mut().unwrap() {
            cl["tiles"]["root"] = json!([a]);
            cl["outcomes"]["certified"] = json!([[a]]);
        }
        c["request"]["parameters"] = json!([a]);
        c["model_hash"] = json!(hash(&m));
        c["model"] = m.clone();
        c["identities"] = json!([]);
        check(&c)
    };
    let c = cert(&e, [0.2, 0.5]);
    assert_eq!(c.verdict, Verdict::Valid, "{}", c.message);
    let mut other = e.clone();
    other["tiles"]["records"][0]["data"]["fixed_point"]["gain"] = json!([[-0.2]]);
    let c = cert(&other, [0.2, 0.5]);
    assert!(c.verdict != Verdict::Valid && c.message.contains("another gain"), "{}", c.message);
    // A Krawczyk box without its midpoint is malformed, not an internal error.
    let mut no_mid = e.clone();
    no_mid["tiles"]["records"][0]["data"]["fixed_point"]["mid"] = json!([]);
    let c = cert(&no_mid, [0.2, 0.5]);
    assert!(c.verdict != Verdict::Valid && c.message.contains("dimensions"), "{}", c.message);
    // The stable claim's Jacobian is taken with its own gain: a box proved for another is refused.
    let mut c = certificate(vec![fpk.clone(), e.clone(), stk.clone()]);
    c["claims"][2]["tiles"]["records"][0]["data"]["gain"] = json!([[-0.2]]);
    for cl in c["claims"].as_array_mut().unwrap() {
        cl["tiles"]["root"] = json!([[0.2, 0.5]]);
        cl["outcomes"]["certified"] = json!([[[0.2, 0.5]]]);
    }
    c["request"]["parameters"] = json!([[0.2, 0.5]]);
    c["model_hash"] = json!(hash(&m));
    c["model"] = m.clone();
    c["identities"] = json!([]);
    let c = check(&c);
    assert!(c.verdict != Verdict::Valid && c.message.contains("another gain"), "{}", c.message);
}
