//! End-to-end tests of the `impactcert` binary: every command is run as a process on small
//! requests, its exit code, report (`--format json`) and files are checked, and every certificate
//! it writes is re-validated in-process by the independent checker (`impactcheck::run`).
//!
//! The runs are small (α ∈ [0, 0.05], single α points, tight budgets) so that the whole file
//! takes a few seconds on two cores; the one certified run that several tests share is made once.

use crate::common::impactcert;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

fn model(name: &str) -> String {
    format!("{}/models/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn s(p: &Path) -> &str {
    p.to_str().expect("UTF-8 path")
}

/// The `.json` files in `dir`, sorted.
fn files(dir: &Path) -> Vec<PathBuf> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<PathBuf> = rd
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    v.sort();
    v
}

/// The one certificate in `dir`.
fn only_certificate(dir: &Path) -> PathBuf {
    let v = files(dir);
    assert_eq!(
        v.len(),
        1,
        "expected one certificate in {}: {v:?}",
        dir.display()
    );
    v[0].clone()
}

fn read_json(p: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

/// `impactcheck ARGS` in-process: (exit code, stdout, stderr). `impactcheck::run` installs a
/// silent panic hook for the whole process; the default hook is put back after it, so that a
/// failing assertion of these tests still prints its message.
/// `impactcert verify ARGS --format json -q --out DIR`, expecting exit `code`: its report.
fn verify_json(dir: &Path, args: &[&str], code: i32) -> Value {
    let mut all = vec!["verify"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--format", "json", "-q", "--out", s(dir)]);
    impactcert(&all).expect(code).json()
}

fn impactcheck(args: &[&str]) -> (i32, String, String) {
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let code = impactcheck::run(
        args.iter().map(std::ffi::OsString::from),
        &mut out,
        &mut err,
    );
    drop(std::panic::take_hook());
    (
        code,
        String::from_utf8_lossy(&out).into_owned(),
        String::from_utf8_lossy(&err).into_owned(),
    )
}

/// The record of `p`, which `impactcheck` must find valid (exit 0).
fn valid_record(p: &Path) -> Value {
    let (code, rec) = check_record(p);
    assert_eq!((code, rec["verdict"].as_str()), (0, Some("valid")), "{rec}");
    rec
}

/// `impactcheck --format json FILE`: the exit code and the file's record.
fn check_record(p: &Path) -> (i32, Value) {
    let (code, out, err) = impactcheck(&["--format", "json", s(p)]);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 1, "one record per file: {out:?} {err:?}");
    (code, serde_json::from_str(lines[0]).unwrap())
}

/// Asserts that the checker finds `p` valid, with these claim statuses: `impactcheck
/// --require-certified --format json` exits 0 if all are certified, else 4 (one check: each
/// costs about a second, most of it proving the model's identities).
fn assert_valid(p: &Path, statuses: &[&str]) {
    let (code, out, err) = impactcheck(&["--require-certified", "--format", "json", s(p)]);
    let rec: Value =
        serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("{e}: {out:?} {err:?}"));
    assert_eq!(
        rec["verdict"],
        "valid",
        "{}: {}",
        p.display(),
        rec["message"]
    );
    assert_eq!(rec["file"], s(p));
    let got: Vec<&str> = rec["claims"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["status"].as_str().unwrap())
        .collect();
    assert_eq!(got, statuses, "{rec}");
    let want = if statuses.iter().all(|s| *s == "certified") {
        0
    } else {
        4
    };
    assert_eq!(code, want, "--require-certified on {}: {rec}", p.display());
}

fn statuses(report: &Value) -> Vec<(String, String)> {
    report["claims"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["name"].as_str().unwrap().to_string(),
                c["status"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap()
}

/// The request that several tests share: α ∈ [0, 0.05], energy-loss, invariance and contraction.
const SHARED: [&str; 9] = [
    "verify",
    "--alpha-range",
    "0,0.05",
    "--claims",
    "energy-loss,invariance,contraction",
    "--format",
    "json",
    "-q",
    "--out",
];

struct Shared {
    report: Value,
    certificate: PathBuf,
    bytes: Vec<u8>,
}

/// The shared request run once with `--jobs 1` (its directory lives in the target's tmp dir).
fn shared() -> &'static Shared {
    static SHARED_RUN: OnceLock<Shared> = OnceLock::new();
    SHARED_RUN.get_or_init(|| {
        let dir = tempdir().keep();
        let mut args = SHARED.to_vec();
        args.extend([s(&dir), "--jobs", "1"]);
        let run = impactcert(&args).expect(0);
        let certificate = only_certificate(&dir);
        Shared {
            report: run.json(),
            bytes: std::fs::read(&certificate).unwrap(),
            certificate,
        }
    })
}

#[test]
fn verify_certifies_small_alpha_and_the_checker_agrees() {
    let sh = shared();
    let r = &sh.report;
    let want: Vec<(String, String)> = ["energy-loss", "invariance", "contraction"]
        .iter()
        .map(|n| (n.to_string(), "certified".to_string()))
        .collect();
    assert_eq!(statuses(r), want);
    assert_eq!(r["exit_code"], 0);
    assert_eq!(r["model"], "oscillator");
    for c in r["claims"].as_array().unwrap() {
        // Certified on the whole request, nothing refuted or undecided.
        assert_eq!(c["certified"], serde_json::json!([[[0.0, 0.05]]]), "{c}");
        assert_eq!(c["refuted"], serde_json::json!([]));
        assert_eq!(c["undecided"], serde_json::json!([]));
        assert_eq!(c["undecided_tiles"], serde_json::json!([]));
    }
    // The figures proved: a loss of at least |ΔE_sup(0.05)| ≈ 0.4956 (ΔE_sup(0) = −1/2), and a
    // contraction factor below 1 on a ellipsoid of positive radius.
    let loss: f64 = r["claims"][0]["proved"]["loss_at_least"]
        .as_str()
        .unwrap()
        .parse()
        .unwrap();
    assert!(loss > 0.49 && loss <= 0.5, "{loss}");
    let lambda: f64 = r["claims"][2]["proved"]["lambda_at_most"]
        .as_str()
        .unwrap()
        .parse()
        .unwrap();
    let radius: f64 = r["claims"][2]["proved"]["radius_at_least"]
        .as_str()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        lambda > 0.0 && lambda < 1.0 && radius > 0.0,
        "λ {lambda}, r {radius}"
    );
    // The certificate is where the report says, named after the request.
    assert_eq!(
        r["certificate"].as_str().map(PathBuf::from),
        Some(sh.certificate.clone())
    );
    assert_eq!(
        sh.certificate.file_name().unwrap(),
        "oscillator_alpha-0-0.05_energy-loss_invariance_contraction.json"
    );
    let cert = read_json(&sh.certificate);
    assert_eq!(cert["format"], "impactcert-certificate");
    assert_eq!(
        cert["request"]["claims"],
        serde_json::json!(["energy-loss", "invariance", "contraction"])
    );
    assert_eq!(
        cert["request"]["parameters"],
        serde_json::json!([[0.0, 0.05]])
    );
    assert_valid(&sh.certificate, &["certified", "certified", "certified"]);
}

#[test]
fn the_text_report_lists_every_claim() {
    let dir = tempdir();
    let r = impactcert(&[
        "verify",
        "--alpha-range",
        "0,0.05",
        "--claims",
        "energy-loss,invariance",
        "-q",
        "--out",
        s(dir.path()),
    ])
    .expect(0);
    for line in [
        "energy-loss: certified on alpha ∈ [0, 0.05]",
        "invariance: certified on alpha ∈ [0, 0.05]",
        "certificate: ",
    ] {
        assert!(r.stdout.contains(line), "{line:?} not in\n{}", r.stdout);
    }
    assert!(
        r.stdout
            .contains("proved: each return from the set loses at least 0.4955"),
        "{}",
        r.stdout
    );
}

/// Above α = 1/3 attraction is refuted by a certified period-2 orbit. The certificate has the
/// contraction claim whose ellipsoid the attraction claim names, so the checker can check it.
#[test]
fn attraction_is_refuted_at_one_half() {
    let dir = tempdir();
    let r = impactcert(&[
        "verify",
        "--alpha-range",
        "0.5,0.5",
        "--claims",
        "contraction,attraction",
        "--format",
        "json",
        "-q",
        "--out",
        s(dir.path()),
    ])
    .expect(1);
    let j = r.json();
    assert_eq!(j["exit_code"], 1);
    assert_eq!(
        statuses(&j),
        [
            ("contraction".into(), "certified".into()),
            ("attraction".into(), "refuted".into())
        ]
    );
    assert_eq!(j["claims"][1]["refuted"], serde_json::json!([[[0.5, 0.5]]]));
    assert_eq!(j["claims"][1]["certified"], serde_json::json!([]));
    let p = only_certificate(dir.path());
    let cert = read_json(&p);
    // The refutation is a periodic orbit: a Krawczyk box around the period-2 point of
    // proofs/attraction.md at α = 1/2, (β, v) = (8/9, −5/3).
    let orbit = &cert["claims"][1]["tiles"]["records"][0]["refutation"]["orbit"];
    let mid: Vec<f64> = orbit["mid"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(
        (mid[0] - 8.0 / 9.0).abs() < 1e-9 && (mid[1] + 5.0 / 3.0).abs() < 1e-9,
        "{orbit}"
    );
    assert_valid(&p, &["certified", "refuted"]);
}

/// `verify --claims attraction` alone: refuted, exit 1, and the report says where.
#[test]
fn attraction_alone_is_refuted() {
    let dir = tempdir();
    let r = impactcert(&[
        "verify",
        "--alpha-range",
        "0.5,0.5",
        "--claims",
        "attraction",
        "--format",
        "json",
        "-q",
        "--out",
        s(dir.path()),
    ])
    .expect(1);
    let j = r.json();
    // The contraction claim that attraction is stated in terms of is proved and carried too.
    assert_eq!(
        statuses(&j),
        [
            ("contraction".to_string(), "certified".to_string()),
            ("attraction".to_string(), "refuted".to_string())
        ]
    );
    assert_eq!(j["claims"][1]["refuted"], serde_json::json!([[[0.5, 0.5]]]));
    assert_eq!(
        only_certificate(dir.path()).file_name().unwrap(),
        "oscillator_alpha-0.5_attraction.json"
    );
}

/// The hard end of the theorem: attraction is certified up to 0.3333333324 > 1/3 − 10⁻⁹, and
/// refuted from 0.333333334 < 1/3 + 10⁻⁹ on, every tile by a certified period-2 orbit; both
/// certificates are valid.
#[test]
fn attraction_is_decided_within_a_billionth_of_a_third() {
    for (range, code, status) in [
        ("0.3333333,0.3333333324", 0, "certified"),
        ("0.333333334,0.3333334", 1, "refuted"),
    ] {
        let dir = tempdir();
        let j = verify_json(
            dir.path(),
            &["--alpha-range", range, "--claims", "attraction"],
            code,
        );
        let (lo, hi) = range.split_once(',').unwrap();
        let whole = serde_json::json!([[[lo.parse::<f64>().unwrap(), hi.parse::<f64>().unwrap()]]]);
        let attraction = &j["claims"][1];
        assert_eq!(attraction["status"], status, "{j}");
        assert_eq!(attraction[status], whole, "{j}");
        assert_eq!(attraction["undecided"], serde_json::json!([]), "{j}");
        assert_valid(&only_certificate(dir.path()), &["certified", status]);
    }
}

/// Near α = 0 the paper's bound is ≥ 0 (no loss claimed): the tiles there are refuted by the
/// bound itself, and the checker accepts that refutation (it used to demand sup B < 0 on every
/// tile, refuted ones included, and rejected the file).
#[test]
fn a_bound_refutation_is_accepted_by_the_checker() {
    let dir = tempdir();
    let j = verify_json(
        dir.path(),
        &[
            "--alpha-range",
            "0,0.01",
            "--claims",
            "energy-loss",
            "--energy-loss-bound",
            "paper",
        ],
        1,
    );
    assert_eq!(j["claims"][0]["status"], "refuted", "{j}");
    let cert = read_json(&only_certificate(dir.path()));
    let tiles = cert["claims"][0]["tiles"]["records"].as_array().unwrap();
    assert!(
        tiles.iter().any(|t| t["refutation"]["bound"].is_object()),
        "no bound refutation: {cert}"
    );
    assert_valid(&only_certificate(dir.path()), &["refuted"]);
}

/// A bound false on a whole range (the loss is at most 0.56 there, not 0.8) is refuted tile by
/// tile with witnesses, and refuted tiles refuted at both ends are not split to the minimum
/// width (issue 9, finding 7: such runs did not finish).
#[test]
fn a_bound_false_on_a_wide_range_is_refuted_without_endless_splitting() {
    let dir = tempdir();
    let j = verify_json(
        dir.path(),
        &[
            "--alpha-range",
            "0.3,0.4",
            "--claims",
            "energy-loss",
            "--energy-loss-bound=-0.8",
        ],
        1,
    );
    assert_eq!(j["claims"][0]["status"], "refuted", "{j}");
    let tiles = j["claims"][0]["tiles"].as_u64().unwrap();
    assert!(tiles < 200, "{tiles} tiles");
    assert_valid(&only_certificate(dir.path()), &["refuted"]);
}

#[test]
fn attraction_alone_certificate_is_valid() {
    let dir = tempdir();
    impactcert(&[
        "verify",
        "--alpha-range",
        "0.5,0.5",
        "--claims",
        "attraction",
        "-q",
        "--out",
        s(dir.path()),
    ])
    .expect(1);
    let p = only_certificate(dir.path());
    let rec = valid_record(&p);
    assert!(
        rec["claims"]
            .as_array()
            .unwrap()
            .iter()
            .any(|c| c["name"] == "attraction" && c["status"] == "refuted"),
        "{rec}"
    );
    let (code, _, _) = impactcheck(&["--require-certified", s(&p)]);
    assert_eq!(code, 4);
}

/// A tight budget leaves invariance undecided at α = 0.1 (it needs 36 boxes there): exit 3,
/// every undecided tile carries its reason and the flag to change, and the certificate of the
/// undecided claim is valid (but not certified).
#[test]
fn a_tight_budget_leaves_a_claim_undecided() {
    let dir = tempdir();
    let r = impactcert(&[
        "verify",
        "--alpha-range",
        "0.1",
        "--claims",
        "invariance",
        "--max-boxes",
        "10",
        "--format",
        "json",
        "-q",
        "--out",
        s(dir.path()),
    ])
    .expect(3);
    let j = r.json();
    assert_eq!(j["exit_code"], 3);
    assert_eq!(
        statuses(&j),
        [("invariance".to_string(), "undecided".to_string())]
    );
    let c = &j["claims"][0];
    assert_eq!(c["certified"], serde_json::json!([]));
    assert_eq!(c["refuted"], serde_json::json!([]));
    assert!(c["boxes"].as_u64().unwrap() <= 10, "{c}");
    let tiles = c["undecided_tiles"].as_array().unwrap();
    assert!(!tiles.is_empty(), "{c}");
    for t in tiles {
        let (reason, flag) = (
            t["reason"].as_str().unwrap(),
            t["flag"].as_str().expect("a flag to change"),
        );
        assert!(
            flag.starts_with("--") && reason.contains(&flag[2..]),
            "the reason names its flag: {t}"
        );
    }
    // The same run with enough boxes certifies it.
    impactcert(&[
        "verify",
        "--alpha-range",
        "0.1",
        "--claims",
        "invariance",
        "--no-certificate",
        "-q",
    ])
    .expect(0);
    let p = only_certificate(dir.path());
    assert_valid(&p, &["undecided"]);
    let cert = read_json(&p);
    assert_eq!(cert["request"]["budgets"]["max_boxes"], 10);
    assert!(cert["claims"][0]["tiles"]["tree"]
        .as_str()
        .unwrap()
        .contains('u'));
    // An undecided tile records nothing; its partial cover is informative.
    for (k, rec) in cert["claims"][0]["tiles"]["records"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
    {
        assert_eq!(rec["covers"], serde_json::json!([]), "{rec}");
        assert!(
            rec["data"].is_null() && rec["refutation"].is_null(),
            "{rec}"
        );
        let note = &cert["informative"]["claims"][0]["tiles"][k];
        assert!(
            note["covers"][0]["tree"].as_str().unwrap().contains('x'),
            "{note}"
        );
    }
    // `inspect` shows the undecided boxes and exits 3 like the run, and draws the partial cover.
    let svg = dir.path().join("undecided.svg");
    let i = impactcert(&["inspect", s(&p), "--plot", s(&svg)]).expect(3);
    assert!(
        i.stdout
            .contains("claim invariance (invariance): undecided")
            && i.stdout.contains("undecided at")
            && i.stdout.contains("(informative)\n")
            && i.stdout.contains("picture: "),
        "{}",
        i.stdout
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("x: undecided"),
        "the picture has no undecided box"
    );
}

#[test]
fn the_undecided_reason_names_the_limit_that_stopped_it() {
    for (flag, value) in [("--max-boxes", "10"), ("--max-depth", "3")] {
        let r = impactcert(&[
            "verify",
            "--alpha-range",
            "0.1",
            "--claims",
            "invariance",
            flag,
            value,
            "--format",
            "json",
            "--no-certificate",
            "-q",
        ])
        .expect(3);
        let j = r.json();
        for t in j["claims"][0]["undecided_tiles"].as_array().unwrap() {
            assert_eq!(t["flag"], flag, "{t}");
            assert!(t["reason"].as_str().unwrap().contains(&flag[2..]), "{t}");
        }
        let text = impactcert(&[
            "verify",
            "--alpha-range",
            "0.1",
            "--claims",
            "invariance",
            flag,
            value,
            "--no-certificate",
            "-q",
        ])
        .expect(3);
        assert!(
            text.stdout.contains(&format!("raise {flag}")),
            "{}",
            text.stdout
        );
    }
}

/// The paper's ΔE_sup (appendix A.3) claims more loss than happens: refuted by certified
/// witnesses, which this test re-checks with its own arithmetic; the true supremum is certified.
#[test]
fn the_papers_energy_loss_bound_is_refuted() {
    let dir = tempdir();
    let args = [
        "verify",
        "--alpha-range",
        "0.25,0.25",
        "--claims",
        "energy-loss",
        "--energy-loss-bound",
        "paper",
        "--max-boxes",
        "2000",
    ];
    let r = impactcert(
        &[
            &args[..],
            &["--format", "json", "-q", "--out", s(dir.path())],
        ]
        .concat(),
    )
    .expect(1);
    let j = r.json();
    assert_eq!(
        statuses(&j),
        [("energy-loss".to_string(), "refuted".to_string())]
    );
    assert_eq!(
        j["claims"][0]["refuted"],
        serde_json::json!([[[0.25, 0.25]]])
    );
    assert!(
        j["claims"][0]["statement"]
            .as_str()
            .unwrap()
            .contains("sqrt(2 * (1 + alpha)) * alpha / (1 - alpha)"),
        "{}",
        j["claims"][0]["statement"]
    );
    let p = only_certificate(dir.path());
    assert_valid(&p, &["refuted"]);
    let cert = read_json(&p);
    let witnesses = cert["claims"][0]["tiles"]["records"][0]["refutation"]["witnesses"]
        .as_array()
        .unwrap()
        .clone();
    assert!(!witnesses.is_empty());
    let a: f64 = 0.25;
    let paper =
        (-(1.0 + a) / (1.0 - a) + 1.0 + a - (2.0 * (1.0 + a)).sqrt() * a / (1.0 - a)) * (1.0 + a);
    for w in &witnesses {
        assert_eq!(w["place"], "impact", "{w}");
        assert_eq!(w["parameters"], serde_json::json!([0.25]));
        // A point of the impact chart (τ, v): the state (τ(1 − v), v), hit at τ.
        let (tau, v) = (
            w["point"][0].as_f64().unwrap(),
            w["point"][1].as_f64().unwrap(),
        );
        let beta = tau * (1.0 - v);
        let (e, ec) = (beta + v * v / 2.0, (1.0 + a) / (1.0 - a).powi(2));
        assert!(
            e >= ec && beta / 2.0 + v - 1.0 < 0.0 && beta >= 0.0,
            "witness outside β1 ∖ R: {w}"
        );
        // The energy change of the impact: ball at v − τ, table at 1 − τ.
        let after = -a * (v - tau) + (1.0 + a) * (1.0 - tau);
        let de = (after * after - (v - tau) * (v - tau)) / 2.0;
        assert!(
            de > paper + 1e-9,
            "witness {w}: ΔE = {de} does not exceed the paper's bound {paper}"
        );
    }
    // The corrected supremum is certified at the same α.
    impactcert(&[
        "verify",
        "--alpha-range",
        "0.25,0.25",
        "--claims",
        "energy-loss",
        "--no-certificate",
        "-q",
    ])
    .expect(0);
}

/// Bad command lines and inputs: exit 2, a message on stderr, no panic, nothing written.
#[test]
fn bad_input_is_refused_and_nothing_is_written() {
    let osc = model("oscillator.toml");
    let missing = model("no-such-model.toml");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["verify", "--alpha-range", "2,3"],
            "outside its admissible range",
        ),
        (
            vec!["verify", "--alpha-range", "0.3,0.1"],
            "LO must not exceed HI",
        ),
        (
            vec!["verify", "--alpha-range", "abc"],
            "'abc' is not a number",
        ),
        (
            vec!["verify", "--alpha-range", "0,1"],
            "outside its admissible range",
        ),
        (
            vec!["verify", "--alpha-range", "-0.1,0"],
            "outside its admissible range",
        ),
        (
            vec!["verify", "--alpha-range", "inf"],
            "not a finite number",
        ),
        (
            vec![
                "verify",
                "--alpha-range",
                "0,0.1",
                "--claims",
                "energy-loss,nope",
            ],
            "no claim 'nope'",
        ),
        (
            vec![
                "verify",
                "--alpha-range",
                "0,0.1",
                "--energy-loss-bound",
                "0.5",
            ],
            "negative",
        ),
        (
            vec!["verify", "--alpha-range", "0,0.1", "--jobs", "0"],
            "--jobs",
        ),
        (
            vec!["verify", "--alpha-range", "0,0.1", "--shard", "3/2"],
            "--shard",
        ),
        (
            vec!["verify", "--alpha-range", "0,0.1", "--max-depth", "0"],
            "--max-depth",
        ),
        (
            vec!["prove", &missing, "--param", "alpha=0,0.1"],
            "no-such-model.toml",
        ),
        (vec!["prove", &osc], "give --param alpha="),
        (vec!["prove", &osc, "--param", "zeta=0,1"], "--param alpha"),
        (
            vec![
                "prove",
                &osc,
                "--param",
                "alpha=0,0.1",
                "--param",
                "zeta=0,1",
            ],
            "no parameter 'zeta'",
        ),
        (
            vec![
                "prove",
                &osc,
                "--param",
                "alpha=0,0.1",
                "--param",
                "alpha=0,0.2",
            ],
            "twice",
        ),
        (vec!["prove", &osc, "--param", "alpha"], "NAME=LO,HI"),
    ];
    for (args, message) in cases {
        let dir = tempdir();
        let out = dir.path().join("out");
        let r = impactcert(&[&args[..], &["--out", s(&out)]].concat());
        assert!(!r.stderr.contains("panicked"), "{args:?}: {}", r.stderr);
        assert_eq!(r.code, 2, "{args:?}: {r:?}");
        assert!(r.stdout.is_empty(), "{args:?}: stdout {:?}", r.stdout);
        // One line: "impactcert: MESSAGE".
        let lines: Vec<&str> = r.stderr.lines().collect();
        assert_eq!(lines.len(), 1, "{args:?}: {:?}", r.stderr);
        assert!(
            lines[0].starts_with("impactcert: ") && lines[0].contains(message),
            "{args:?}: {:?} lacks {message:?}",
            r.stderr
        );
        assert!(!out.exists(), "{args:?}: {} was created", out.display());
    }
    // A misspelt flag: clap's message with the similar argument.
    let dir = tempdir();
    let out = dir.path().join("out");
    let r = impactcert(&["verify", "--alpah-range", "0,0.1", "--out", s(&out)]).expect(2);
    assert!(
        r.stderr.contains("unexpected argument '--alpah-range'")
            && r.stderr
                .contains("a similar argument exists: '--alpha-range'"),
        "{}",
        r.stderr
    );
    assert!(!out.exists());
    // No command, and an unknown one.
    let r = impactcert(&[]).expect(2);
    assert!(r.stderr.contains("Usage: impactcert"), "{}", r.stderr);
    let r = impactcert(&["frobnicate"]).expect(2);
    assert!(r.stderr.contains("frobnicate"), "{}", r.stderr);
}

/// `--out` must be a writable directory, and that is checked before anything is proved: the
/// paper's bound at α = 1/4 with default budgets takes tens of seconds to refute.
#[test]
fn a_bad_out_is_refused_before_proving() {
    let dir = tempdir();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    let under_file = file.join("sub");
    let mut outs = vec![(file.clone(), "not a directory"), (under_file, "")];
    // An existing directory no one may write to (root may write anywhere but /proc).
    if Path::new("/proc/self").is_dir() {
        outs.push((PathBuf::from("/proc/self"), "cannot write here"));
    }
    let ro = dir.path().join("read-only");
    std::fs::create_dir(&ro).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    if std::fs::write(ro.join("probe"), b"").is_err() {
        outs.push((ro.clone(), "cannot write here"));
    }
    for (out, message) in outs {
        let start = Instant::now();
        let r = impactcert(&[
            "verify",
            "--alpha-range",
            "0.25",
            "--claims",
            "energy-loss",
            "--energy-loss-bound",
            "paper",
            "-q",
            "--out",
            s(&out),
        ])
        .expect(2);
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "{}: took {:?}, proved first?",
            out.display(),
            start.elapsed()
        );
        assert!(
            r.stderr.starts_with("impactcert: ") && r.stderr.contains(message),
            "{}: {}",
            out.display(),
            r.stderr
        );
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a directory");
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
}

/// A certificate of a different request (here: other budgets, same file name) is not replaced
/// without `--force`; the same request may be run again.
#[test]
fn a_certificate_of_another_request_is_kept_without_force() {
    let dir = tempdir();
    let base = [
        "verify",
        "--alpha-range",
        "0,0.05",
        "--claims",
        "energy-loss",
        "-q",
        "--out",
        s(dir.path()),
    ];
    impactcert(&base).expect(0);
    let p = only_certificate(dir.path());
    let first = std::fs::read(&p).unwrap();
    let other = [&base[..], &["--max-depth", "30"]].concat();
    let r = impactcert(&other).expect(2);
    assert!(
        r.stderr.contains("different request") && r.stderr.contains("--force"),
        "{}",
        r.stderr
    );
    assert_eq!(
        std::fs::read(&p).unwrap(),
        first,
        "replaced without --force"
    );
    assert_eq!(
        files(dir.path()),
        vec![p.clone()],
        "no other file left behind"
    );
    impactcert(&[&other[..], &["--force"]].concat()).expect(0);
    let cert = read_json(&p);
    assert_eq!(cert["request"]["budgets"]["max_depth"], 30);
    assert_ne!(std::fs::read(&p).unwrap(), first);
    // The same request again: no --force needed.
    impactcert(&other).expect(0);
    assert_valid(&p, &["certified"]);
    // Another bound (a claim's spec, same file name), or another gain (the puck's poles).
    let looser = [&other[..], &["--energy-loss-bound=-0.1"]].concat();
    assert!(impactcert(&looser)
        .expect(2)
        .stderr
        .contains("different request"));
    let puck = |poles: &str| {
        let args = [
            "puck", "--alpha", "0.7", "--x", "11", "--apex", "31", "--claims", "spectrum",
        ];
        impactcert(&[&args[..], &["--poles", poles, "-q", "--out", s(dir.path())]].concat())
    };
    puck("0.2,0.3,0.4,0.5").expect(0);
    puck("0.2,0.3,0.4,0.5").expect(0);
    assert!(puck("0.1,0.2,0.3,0.4")
        .expect(2)
        .stderr
        .contains("different request"));
    // --no-certificate writes nothing and never refuses.
    let empty = dir.path().join("empty");
    impactcert(&[
        "verify",
        "--alpha-range",
        "0,0.05",
        "--claims",
        "energy-loss",
        "-q",
        "--no-certificate",
        "--out",
        s(&empty),
    ])
    .expect(0);
    assert!(files(&empty).is_empty());
}

#[test]
fn the_certificate_does_not_depend_on_the_number_of_threads() {
    let sh = shared();
    let dir = tempdir();
    let mut args = SHARED.to_vec();
    args.extend([s(dir.path()), "--jobs", "2"]);
    let r = impactcert(&args).expect(0);
    let p = only_certificate(dir.path());
    assert_eq!(p.file_name(), sh.certificate.file_name());
    assert!(
        std::fs::read(&p).unwrap() == sh.bytes,
        "--jobs 1 and --jobs 2 wrote different certificates"
    );
    assert_eq!(statuses(&r.json()), statuses(&sh.report));
}

/// `prove` on the shipped model file and `verify` (the same model, built in) agree byte for byte.
#[test]
fn prove_on_the_model_file_equals_verify() {
    let (a, b) = (tempdir(), tempdir());
    let osc = model("oscillator.toml");
    let r = impactcert(&[
        "prove",
        &osc,
        "--param",
        "alpha=0,0.05",
        "--claims",
        "invariance",
        "--format",
        "json",
        "-q",
        "--out",
        s(a.path()),
    ])
    .expect(0);
    assert_eq!(
        statuses(&r.json()),
        [("invariance".to_string(), "certified".to_string())]
    );
    impactcert(&[
        "verify",
        "--alpha-range",
        "0,0.05",
        "--claims",
        "invariance",
        "-q",
        "--out",
        s(b.path()),
    ])
    .expect(0);
    let (pa, pb) = (only_certificate(a.path()), only_certificate(b.path()));
    assert_eq!(
        pa.file_name().unwrap(),
        "oscillator_alpha-0-0.05_invariance.json"
    );
    assert_eq!(pa.file_name(), pb.file_name());
    assert!(
        std::fs::read(&pa).unwrap() == std::fs::read(&pb).unwrap(),
        "prove and verify wrote different certificates"
    );
    // The checker's text report: the file, its verdict, the model it read, the claim.
    let (code, text, err) = impactcheck(&[s(&pa)]);
    assert_eq!(code, 0, "{text} {err}");
    assert!(
        text.starts_with(&format!("{}: valid", pa.display())),
        "{text}"
    );
    assert!(
        text.contains("model oscillator")
            && text.contains("claim invariance (invariance): certified"),
        "{text}"
    );
}

/// Two shards merged give the unsharded certificate byte for byte; one part alone, or a part
/// given twice, is refused.
#[test]
fn shards_merge_into_the_unsharded_certificate() {
    let sh = shared();
    let parts = tempdir();
    for i in ["1/2", "2/2"] {
        let mut args = SHARED.to_vec();
        args.extend([s(parts.path()), "--jobs", "1", "--shard", i]);
        impactcert(&args).expect(0);
    }
    let names: Vec<PathBuf> = files(parts.path());
    let stem = "oscillator_alpha-0-0.05_energy-loss_invariance_contraction";
    let want: Vec<PathBuf> = ["1", "2"]
        .iter()
        .map(|i| parts.path().join(format!("{stem}_shard-{i}-of-2.json")))
        .collect();
    assert_eq!(names, want);
    for (k, p) in want.iter().enumerate() {
        let c = read_json(p);
        assert!(
            c["request"]["shard"].is_array(),
            "part {k}: {}",
            c["request"]
        );
    }
    for order in [[0, 1], [1, 0]] {
        let merged = tempdir();
        let r = impactcert(&[
            "merge",
            s(&want[order[0]]),
            s(&want[order[1]]),
            "--out",
            s(merged.path()),
        ])
        .expect(0);
        assert!(r.stdout.contains("merged 2 parts"), "{}", r.stdout);
        let p = only_certificate(merged.path());
        assert_eq!(p.file_name(), sh.certificate.file_name());
        assert!(
            std::fs::read(&p).unwrap() == sh.bytes,
            "the merged certificate differs from the unsharded one"
        );
    }
    for bad in [
        vec![s(&want[0])],
        vec![s(&want[1])],
        vec![s(&want[0]), s(&want[0])],
        vec![s(&sh.certificate), s(&sh.certificate)],
    ] {
        let merged = tempdir();
        let out = merged.path().join("m");
        let r = impactcert(&[&["merge"][..], &bad, &["--out", s(&out)]].concat()).expect(2);
        assert!(
            r.stderr.starts_with("impactcert: "),
            "{bad:?}: {}",
            r.stderr
        );
        assert!(files(&out).is_empty(), "{bad:?}: something was written");
    }
}

#[test]
fn partial_certificates_pass_the_checker() {
    let parts = tempdir();
    for i in ["1/2", "2/2"] {
        impactcert(&[
            "verify",
            "--alpha-range",
            "0,0.05",
            "--claims",
            "invariance",
            "-q",
            "--shard",
            i,
            "--out",
            s(parts.path()),
        ])
        .expect(0);
    }
    for p in files(parts.path()) {
        let (code, rec) = check_record(&p);
        assert_eq!(
            (code, rec["verdict"].as_str()),
            (0, Some("valid")),
            "{}: {rec}",
            p.display()
        );
    }
}

#[test]
fn inspect_shows_the_claims() {
    let sh = shared();
    let r = impactcert(&["inspect", s(&sh.certificate)]).expect(0);
    for line in [
        "request: alpha ∈ [0, 0.05]",
        "claim energy-loss (decrease): certified",
        "claim invariance (invariance): certified",
        "claim contraction (contraction): certified",
        "certified on alpha ∈ [0, 0.05]",
    ] {
        assert!(r.stdout.contains(line), "{line:?} not in\n{}", r.stdout);
    }
    let j = impactcert(&["inspect", s(&sh.certificate), "--format", "json"])
        .expect(0)
        .json();
    assert_eq!(statuses(&j), statuses(&sh.report));
    let one = impactcert(&[
        "inspect",
        s(&sh.certificate),
        "--claim",
        "invariance",
        "--format",
        "json",
    ])
    .expect(0)
    .json();
    assert_eq!(
        statuses(&one),
        [("invariance".to_string(), "certified".to_string())]
    );
    let r = impactcert(&["inspect", s(&sh.certificate), "--claim", "nope"]).expect(2);
    assert!(r.stderr.contains("no claim 'nope'"), "{}", r.stderr);
    // Not a certificate.
    let dir = tempdir();
    let junk = dir.path().join("junk.json");
    std::fs::write(&junk, "{\"format\": \"something else\"}").unwrap();
    impactcert(&["inspect", s(&junk)]).expect(2);
    impactcert(&["inspect", s(&dir.path().join("missing.json"))]).expect(2);
}

const FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

#[test]
fn inspect_plots_a_png() {
    if !Path::new(FONT).exists() {
        eprintln!("skipped: PNG pictures need {FONT}");
        return;
    }
    let sh = shared();
    let dir = tempdir();
    let png = dir.path().join("cover.png");
    let r = impactcert(&[
        "inspect",
        s(&sh.certificate),
        "--claim",
        "invariance",
        "--plot",
        s(&png),
    ])
    .expect(0);
    assert!(r.stdout.contains("picture: "), "{}", r.stdout);
    let bytes = std::fs::read(&png).unwrap();
    assert!(
        bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() > 1000,
        "not a PNG"
    );
    let r = impactcert(&[
        "inspect",
        s(&sh.certificate),
        "--plot",
        s(&dir.path().join("cover.gif")),
    ])
    .expect(2);
    assert!(r.stderr.contains(".svg or .png"), "{}", r.stderr);
}

#[test]
fn inspect_plots_an_svg() {
    let sh = shared();
    let dir = tempdir();
    let svg = dir.path().join("cover.svg");
    let r = impactcert(&["inspect", s(&sh.certificate), "--plot", s(&svg)]).expect(0);
    assert!(r.stdout.contains("picture: "), "{}", r.stdout);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("<svg") && text.contains("</svg>"),
        "not an SVG"
    );
}

#[test]
fn completions_and_man_pages() {
    let r = impactcert(&["completions", "bash"]).expect(0);
    assert!(
        r.stdout.contains("impactcert")
            && r.stdout.contains("--alpha-range")
            && r.stdout.contains("complete"),
        "{}",
        &r.stdout[..r.stdout.len().min(500)]
    );
    for shell in ["zsh", "fish"] {
        let r = impactcert(&["completions", shell]).expect(0);
        assert!(
            r.stdout.contains("impactcert") && r.stdout.len() > 500,
            "{shell}"
        );
    }
    let r = impactcert(&["completions", "nosuch"]).expect(2);
    assert!(r.stderr.contains("possible values"), "{}", r.stderr);
    let dir = tempdir();
    let man = dir.path().join("man");
    let r = impactcert(&["man", s(&man)]).expect(0);
    assert!(r.stdout.contains("man pages written"), "{}", r.stdout);
    for page in [
        "impactcert.1",
        "impactcert-verify.1",
        "impactcert-prove.1",
        "impactcert-merge.1",
    ] {
        let text =
            std::fs::read_to_string(man.join(page)).unwrap_or_else(|e| panic!("{page}: {e}"));
        assert!(text.contains(".TH"), "{page}");
    }
    let verify = std::fs::read_to_string(man.join("impactcert-verify.1")).unwrap();
    assert!(
        verify.contains("alpha"),
        "the verify page documents its options"
    );
    // --help and --version: stdout, exit 0.
    let r = impactcert(&["--version"]).expect(0);
    assert!(r.stdout.starts_with("impactcert "), "{}", r.stdout);
    let r = impactcert(&["puck", "--help"]).expect(0);
    for flag in ["--alpha", "--x", "--apex", "--poles", "--u-star"] {
        assert!(r.stdout.contains(flag), "{flag} not in puck --help");
    }
}

/// Two varying parameters and all three outcomes interleaved in tree order (the mirror law's
/// stability boundary is a curve in (α, κ1)): the outcome lists the prover writes are the ones
/// the checker re-derives (the prover merged only consecutive tiles, the checker a tile into
/// the last box of its status, and a genuine certificate was rejected).
#[test]
fn interleaved_outcomes_over_two_parameters_are_valid() {
    let dir = tempdir();
    impactcert(&[
        "prove",
        &model("mirror-1d.toml"),
        "--param",
        "alpha=0.3,0.7",
        "--param",
        "eta_d=1",
        "--param",
        "kappa1=0.5,2",
        "--claims",
        "stable",
        "--max-tiles",
        "512",
        "-q",
        "--out",
        s(dir.path()),
    ])
    .expect(1);
    valid_record(&only_certificate(dir.path()));
}

/// Slow poles: the fixed point does not depend on the gain and stays certified; the
/// containment is undecided, and its reason says what failed (the smallest ellipsoid tried, and
/// the rule its cover could not prove), not that nothing was attempted.
#[test]
fn puck_with_slow_poles_says_why_containment_is_undecided() {
    let r = impactcert(&[
        "puck",
        "--poles",
        "0.99,0.98,0.97,0.96",
        "--no-certificate",
        "--format",
        "json",
        "-q",
    ])
    .expect(3);
    let j = r.json();
    let got: Vec<(String, String)> = statuses(&j);
    assert_eq!(got[0], ("fixed-point".into(), "certified".into()));
    assert_eq!(got[4], ("containment".into(), "undecided".into()));
    let reason = j["claims"][4]["undecided_tiles"][0]["reason"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(
        reason.contains("the smallest ellipsoid tried") && reason.contains("‖Df‖_P < λ"),
        "{reason}"
    );
}

/// The puck juggler at the seed's experiment (α = 0.7, x* = 11, h = 31, poles 0.2 … 0.5).
#[test]
fn puck_at_the_seed_experiment() {
    let dir = tempdir();
    let r = impactcert(&[
        "puck",
        "--alpha",
        "0.7",
        "--x",
        "11",
        "--apex",
        "31",
        "--poles",
        "0.2,0.3,0.4,0.5",
        // The basin (claim attraction) has its own test, tests/integration/basin.rs.
        "--claims",
        "fixed-point,controllability,spectrum,invariance,containment",
        "--format",
        "json",
        "-q",
        "--out",
        s(dir.path()),
    ]);
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    assert_eq!(r.code, 0, "{r:?}");
    let j = r.json();
    let names: Vec<String> = statuses(&j).into_iter().map(|(n, _)| n).collect();
    assert_eq!(
        names,
        [
            "fixed-point",
            "controllability",
            "spectrum",
            "invariance",
            "containment"
        ]
    );
    assert!(statuses(&j).iter().all(|(_, st)| st == "certified"), "{j}");
    let p = only_certificate(dir.path());
    let rec = valid_record(&p);
    let checked: Vec<(String, String)> = statuses(&rec);
    assert_eq!(checked, statuses(&j));
    let cert: serde_json::Value = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
    // The invariant ellipsoid reaches ≥ 4 % of |ż*| along ż (issue 13's target), the
    // contracting one ≥ 2 % (the seed reports containment within 2 %).
    for (k, least) in [(3, 4.0), (4, 2.0)] {
        let pct: f64 = j["claims"][k]["proved"]["half_widths_percent_at_least"]["zd"]
            .as_str()
            .unwrap()
            .parse()
            .unwrap();
        assert!(pct >= least, "claim {k}: {pct}");
        // The stored ż half-width h lies in the ellipsoid, independently of T: w* + h e_ż has
        // ‖Lᵀ h e₄‖ = h ‖row 4 of L‖ ≤ r. And the report's percentage is h / |ż*| = h / √62.
        let d = &cert["claims"][k]["tiles"]["records"][0]["data"];
        let h = d["half_widths"][3].as_f64().unwrap();
        let row: f64 = (0..4)
            .map(|i| d["L"][3][i].as_f64().unwrap().powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(h * row <= d["radius"].as_f64().unwrap() * (1.0 + 1e-12));
        assert!(
            (100.0 * h / 62f64.sqrt() - pct).abs() < 1e-6 * pct,
            "{h} {pct}"
        );
    }
}

/// The puck's controllability (Proposition 3.2) over a box of task points, via `prove`.
#[test]
fn puck_controllability_over_a_box() {
    let dir = tempdir();
    let puck = model("puck.toml");
    let args = [
        "prove",
        &puck,
        "--param",
        "alpha=0.69,0.71",
        "--param",
        "xs=10.9,11.1",
        "--param",
        "h=30.5,31.5",
        "--claims",
        "controllability",
    ];
    let r = impactcert(
        &[
            &args[..],
            &["--format", "json", "-q", "--out", s(dir.path())],
        ]
        .concat(),
    )
    .expect(0);
    let j = r.json();
    assert_eq!(j["model"], "puck");
    assert_eq!(
        statuses(&j),
        [("controllability".to_string(), "certified".to_string())]
    );
    let p = only_certificate(dir.path());
    assert_eq!(
        p.file_name().unwrap(),
        "puck_alpha-0.69-0.71_xs-10.9-11.1_h-30.5-31.5_controllability.json"
    );
    assert_valid(&p, &["certified"]);
    // The puck's parameters are open at 0: α = 0 is refused.
    let r = impactcert(&[
        "prove",
        &puck,
        "--param",
        "alpha=0,0.5",
        "--param",
        "xs=11",
        "--param",
        "h=31",
        "--claims",
        "controllability",
        "--no-certificate",
    ])
    .expect(2);
    assert!(r.stderr.contains("admissible range"), "{}", r.stderr);
}

#[test]
fn puck_fixed_point_certificate_is_valid() {
    let dir = tempdir();
    let puck = model("puck.toml");
    impactcert(&[
        "prove",
        &puck,
        "--param",
        "alpha=0.7",
        "--param",
        "xs=11",
        "--param",
        "h=31",
        "--claims",
        "fixed-point",
        "-q",
        "--out",
        s(dir.path()),
    ])
    .expect(0);
    assert_valid(&only_certificate(dir.path()), &["certified"]);
}

/// A model with a control input and a closed-loop claim; its equilibrium names the definition
/// `xs` (written out in `GAIN_INLINED`).
const GAIN: &str = r#"
name = "gain"
title = "a one-dimensional controlled map"
source = "test"
units = "none"
[state]
x = "position"
[inputs]
u = "push"
[parameters.a]
range = "[0, 1)"
description = "offset"
[definitions]
xs = "a/2"
[branches.only]
steps = ["x = x/2 + u"]
[equilibrium]
state = { x = "xs" }
input = { u = "xs/2" }
[claims.fixed-point]
kind = "fixed-point"
at = "equilibrium"
[claims.spectrum]
kind = "stable"
fixed-point = "fixed-point"
loop = "closed"
"#;

fn gain_inlined() -> String {
    GAIN.replace("state = { x = \"xs\" }", "state = { x = \"a/2\" }")
        .replace("input = { u = \"xs/2\" }", "input = { u = \"a/4\" }")
}

/// Runs the gain model through the library with the gain u = u* + K(x − x*), K = 1/4.
fn run_gain(text: &str) -> Result<Vec<String>, String> {
    use impactcert::{claim, cover::Boxd, model, run, tiling};
    let m = model::file::read(text).map_err(|e| e.to_string())?;
    let req = run::Request {
        params: Boxd::new(&[(0.25, 0.5)]),
        claims: vec![],
        limits: claim::Limits {
            max_depth: 20,
            max_boxes: 1000,
        },
        tiles: tiling::TileBudget {
            max_tiles: 16,
            max_total_boxes: 10_000,
            min_width: 1e-9,
        },
        gain: Some(vec![vec![0.25]]),
        shard: None,
    };
    let out = run::run(&m, &req, &|_, _, _, _| {})?;
    Ok(out.results.iter().map(|r| r.status().to_string()).collect())
}

#[test]
fn a_closed_loop_claim_is_certified_through_the_library() {
    // x' = x/2 + u*  + K(x − x*): spectral radius 1/2 + 1/4 < 1.
    assert_eq!(
        run_gain(&gain_inlined()),
        Ok(vec!["certified".to_string(), "certified".to_string()])
    );
}

#[test]
fn a_closed_loop_equilibrium_may_name_a_definition() {
    assert_eq!(run_gain(GAIN), run_gain(&gain_inlined()));
}

#[test]
fn prove_refuses_a_closed_loop_claim_it_has_no_gain_for() {
    let dir = tempdir();
    let model = dir.path().join("gain.toml");
    std::fs::write(&model, gain_inlined()).unwrap();
    let out = dir.path().join("out");
    let r = impactcert(&[
        "prove",
        s(&model),
        "--param",
        "a=0.5",
        "-q",
        "--out",
        s(&out),
    ]);
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    assert_eq!(r.code, 2, "{r:?}");
    assert!(
        r.stderr.starts_with("impactcert: ") && r.stderr.lines().count() == 1,
        "{}",
        r.stderr
    );
    assert!(files(&out).is_empty());
    // Its open-loop claim alone is fine.
    impactcert(&[
        "prove",
        s(&model),
        "--param",
        "a=0.5",
        "--claims",
        "fixed-point",
        "-q",
        "--out",
        s(&out),
    ])
    .expect(0);
}

/// Listings are bounded per top tile, so a run with thousands of undecided tiles writes a small
/// certificate that the checker accepts: undecided tiles record nothing, and the informative
/// undecided boxes and reasons stop at 256 per top tile (4,096 per claim). Two shards, merged,
/// list exactly what the whole run lists.
#[test]
fn many_undecided_tiles_make_a_small_certificate() {
    let dir = tempdir();
    let run = [
        "verify",
        "--alpha-range",
        "0,0.99",
        "--claims",
        "invariance",
        "--max-boxes",
        "10",
        "--max-tiles",
        "8192",
        "-q",
    ];
    impactcert(&[&run[..], &["--out", s(dir.path())]].concat()).expect(3);
    let p = only_certificate(dir.path());
    let parts = tempdir();
    let mut files = Vec::new();
    for k in ["1/2", "2/2"] {
        impactcert(&[&run[..], &["--shard", k, "--out", s(parts.path())]].concat()).expect(3);
    }
    for f in std::fs::read_dir(parts.path()).unwrap() {
        files.push(f.unwrap().path());
    }
    files.sort();
    let merged = tempdir();
    let mut args = vec!["merge"];
    args.extend(files.iter().map(|f| s(f)));
    args.extend(["--out", s(merged.path())]);
    impactcert(&args).expect(0);
    let m = only_certificate(merged.path());
    assert!(
        std::fs::read(&m).unwrap() == std::fs::read(&p).unwrap(),
        "the merge differs"
    );
    assert_valid(&p, &["undecided"]);
    let cert = read_json(&p);
    let records = cert["claims"][0]["tiles"]["records"].as_array().unwrap();
    assert_eq!(records.len(), 8192);
    assert!(records
        .iter()
        .all(|r| r["covers"] == serde_json::json!([]) && r["data"].is_null()));
    let notes = cert["informative"]["claims"][0]["tiles"]
        .as_array()
        .unwrap();
    let boxes: usize = notes
        .iter()
        .map(|n| n["undecided"].as_array().map_or(0, |a| a.len()))
        .sum();
    let reasons = notes.iter().filter(|n| n["reason"].is_string()).count();
    assert_eq!((boxes, reasons), (4096, 4096));
    let bytes = std::fs::metadata(&p).unwrap().len();
    assert!(bytes < 4_000_000, "{bytes} bytes");
}

/// A tile the tiling may not split further says which tiling limit stopped it, beside the box
/// limit that left it undecided.
#[test]
fn the_tiling_limits_are_named_too() {
    for (flag, value, says) in [
        ("--max-total-boxes", "200", "max-total-boxes: no more boxes"),
        (
            "--min-tile-width",
            "0.1",
            "min-tile-width: the tile is not split further",
        ),
        ("--max-tiles", "16", "max-tiles: no more tiles"),
    ] {
        let r = impactcert(&[
            "verify",
            "--alpha-range",
            "0,0.99",
            "--claims",
            "invariance",
            "--max-boxes",
            "10",
            flag,
            value,
            "--format",
            "json",
            "--no-certificate",
            "-q",
        ])
        .expect(3);
        let j = r.json();
        let tiles = j["claims"][0]["undecided_tiles"].as_array().unwrap();
        assert!(!tiles.is_empty());
        for t in tiles {
            let reason = t["reason"].as_str().unwrap();
            assert!(
                reason.contains(says) && reason.contains("max-boxes"),
                "{flag}: {reason}"
            );
        }
    }
}
