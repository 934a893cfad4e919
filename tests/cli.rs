//! End-to-end tests of `impactcert verify`: exit codes, certificates, the JSON summary, bad input,
//! determinism across thread counts, and claims that must fail with the right counterexamples.

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

fn impactcert(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_impactcert"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn json_summary(out: &Output) -> Value {
    serde_json::from_slice(&out.stdout).expect("--format json prints one JSON document")
}

/// Runs `verify ARGS --out DIR --format json`; returns the exit code and the summary.
fn verify_json(dir: &Path, args: &[&str]) -> (Option<i32>, Value) {
    let mut all = vec!["verify"];
    all.extend_from_slice(args);
    all.extend(["--out", dir.to_str().unwrap(), "--format", "json"]);
    let out = impactcert(&all);
    (out.status.code(), json_summary(&out))
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

#[test]
fn all_claims_are_certified_below_one_third() {
    let dir = tempfile::tempdir().unwrap();
    let out = impactcert(&[
        "verify",
        "--alpha-range",
        "0,0.3333",
        "--out",
        dir.path().to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = json_summary(&out);
    let claims = summary["claims"].as_array().unwrap();
    let names: Vec<&str> = claims.iter().map(|c| c["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        ["energy-loss", "invariance", "contraction", "attraction"]
    );
    for c in claims {
        assert_eq!(c["status"], "certified");
        assert_eq!(c["alpha_certified"], serde_json::json!([[0.0, 0.3333]]));
        assert!(c["counterexamples"].as_array().unwrap().is_empty());
    }
    assert_eq!(files_in(dir.path()), ["oscillator_0_0.3333.json"]);
    let cert: Value = serde_json::from_slice(
        &std::fs::read(dir.path().join("oscillator_0_0.3333.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(cert["format_version"], 1);
    assert_eq!(cert["claims"].as_array().unwrap().len(), 4);
}

#[test]
fn a_single_alpha_is_a_valid_range_and_the_table_is_readable() {
    let dir = tempfile::tempdir().unwrap();
    let out = impactcert(&[
        "verify",
        "--alpha-range",
        "0.25,0.25",
        "--claims",
        "energy-loss,invariance",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("claim") && text.contains("certified α") && text.contains("seconds"));
    assert!(text.contains("energy-loss  certified"));
    assert!(
        text.contains("loses at least 0.643"),
        "ΔE_sup(1/4) ≈ −0.6433:\n{text}"
    );
    assert_eq!(
        files_in(dir.path()),
        ["oscillator_0.25_0.25_energy-loss_invariance.json"]
    );
}

#[test]
fn bad_input_is_one_line_exit_two_and_writes_nothing() {
    let cases: &[&[&str]] = &[
        &["--alpha-range", "0,1"],
        &["--alpha-range", "-0.1,0.2"],
        &["--alpha-range", "0.3,0.2"],
        &["--alpha-range", "NaN,0.2"],
        &["--alpha-range", "0,0.1,0.2"],
        &["--alpha-range", "zero,one"],
        &["--claims", "energy-loss,stability"],
        &["--energy-loss-bound", "tight"],
        &["--energy-loss-bound", "inf"],
        &["--energy-loss-bound", "5"],
        &["--energy-loss-bound", "0"],
        &["--jobs", "0"],
        &["--gravity", "-9.81"],
        &["--max-depth", "65"],
    ];
    for args in cases {
        let dir = tempfile::tempdir().unwrap();
        let mut all = vec!["verify", "--out", dir.path().to_str().unwrap()];
        all.extend_from_slice(args);
        let out = impactcert(&all);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
        assert!(files_in(dir.path()).is_empty(), "{args:?} wrote something");
    }
}

#[test]
fn the_papers_energy_loss_bound_fails_with_boxes_at_the_corner() {
    let dir = tempfile::tempdir().unwrap();
    let (code, summary) = verify_json(
        dir.path(),
        &[
            "--alpha-range",
            "0.25,0.25",
            "--claims",
            "energy-loss",
            "--energy-loss-bound",
            "paper",
        ],
    );
    assert_eq!(code, Some(1));
    let claim = &summary["claims"][0];
    assert_eq!(claim["status"], "failed");
    assert_eq!(claim["alpha_certified"], serde_json::json!([]));
    let cx = claim["counterexamples"].as_array().unwrap();
    assert!(!cx.is_empty());
    // ΔE exceeds the paper's value (≈ −1.1796) in a band of β1 ∖ R along ∂R, from the corner
    // (0, −√(2E_c)) up the boundary: every witness lies just outside R, and every box meets it.
    let cap = 1.25 / (0.75f64 * 0.75);
    for c in cx {
        let b = &c["box"];
        let (hlo, vlo, vhi) = (
            b[0][0].as_f64().unwrap(),
            b[1][0].as_f64().unwrap(),
            b[1][1].as_f64().unwrap(),
        );
        let vmin = if vlo <= 0.0 && vhi >= 0.0 {
            0.0
        } else {
            vlo.abs().min(vhi.abs())
        };
        assert!(hlo + vmin * vmin / 2.0 < cap + 0.8, "box far from ∂R: {c}");
        assert!(c["inequality"].as_str().unwrap().contains("ΔE"));
        if !c["witness"].is_null() {
            let w = &c["witness"]["sampled"];
            let (h, v) = (w[0][0].as_f64().unwrap(), w[1][0].as_f64().unwrap());
            let e = h + v * v / 2.0;
            assert!(e > cap && e < cap + 0.8, "witness outside R near ∂R: {c}");
        }
    }
    let witness = cx[0]["witness"].clone();
    assert_eq!(witness["alpha"], 0.25);
    let lhs = witness["violation"]["lhs"][0].as_f64().unwrap();
    let rhs = witness["violation"]["rhs"][1].as_f64().unwrap();
    assert!(lhs > rhs, "the witness violates the bound for certain");
}

#[test]
fn a_user_bound_above_the_supremum_is_certified_and_below_it_fails() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let base = [
        "verify",
        "--alpha-range",
        "0.2,0.3",
        "--claims",
        "energy-loss",
        "--out",
        d,
    ];
    let mut weak = base.to_vec();
    weak.extend(["--energy-loss-bound", "-0.55"]);
    assert_eq!(
        impactcert(&weak).status.code(),
        Some(0),
        "ΔE_sup ≤ −0.57 on [0.2, 0.3]"
    );
    let mut strong = base.to_vec();
    strong.extend(["--energy-loss-bound", "-0.7"]);
    assert_eq!(impactcert(&strong).status.code(), Some(1));
}

#[test]
fn output_is_the_same_for_any_number_of_threads() {
    let one = tempfile::tempdir().unwrap();
    let two = tempfile::tempdir().unwrap();
    for (dir, jobs) in [(&one, "1"), (&two, "2")] {
        let out = impactcert(&[
            "verify",
            "--alpha-range",
            "0.2,0.3334",
            "--out",
            dir.path().to_str().unwrap(),
            "--jobs",
            jobs,
        ]);
        assert_eq!(out.status.code(), Some(1), "attraction fails at 1/3");
    }
    let name = "oscillator_0.2_0.3334.json";
    let a = std::fs::read(one.path().join(name)).unwrap();
    let b = std::fs::read(two.path().join(name)).unwrap();
    assert!(a == b, "certificates differ between --jobs 1 and --jobs 2");
}

#[test]
fn attraction_above_one_third_is_refuted_by_certified_orbits() {
    let dir = tempfile::tempdir().unwrap();
    let (code, summary) = verify_json(
        dir.path(),
        &["--alpha-range", "0.333334,0.9", "--claims", "attraction"],
    );
    assert_eq!(code, Some(1));
    let claim = &summary["claims"][0];
    assert_eq!(claim["alpha_certified"], serde_json::json!([]));
    let orbits = claim["refuted_by_orbits"].as_array().unwrap();
    let cert: Value = serde_json::from_slice(
        &std::fs::read(dir.path().join("oscillator_0.333334_0.9_attraction.json")).unwrap(),
    )
    .unwrap();
    let tiles = cert["claims"][0]["tiles"].as_array().unwrap();
    assert_eq!(
        orbits.len(),
        tiles.len(),
        "every tile is refuted by an orbit"
    );
    let first = &orbits[0]["periodic_orbit"];
    assert_eq!(first["period"], 2);
    // Near α = 1/3 the e_2 orbit passes through (0, −2) and (2, 0).
    assert!((first["states"][0][1][0].as_f64().unwrap() + 2.0).abs() < 1e-3);
    assert!((first["states"][1][0][0].as_f64().unwrap() - 2.0).abs() < 1e-3);
}

#[test]
fn help_explains_the_exit_codes() {
    let out = impactcert(&["--help"]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("Exit codes") && text.contains("verify") && text.contains("inspect"));
    let out = impactcert(&["verify", "--help"]);
    let text = String::from_utf8(out.stdout).unwrap();
    for flag in [
        "--alpha-range",
        "--claims",
        "--out",
        "--jobs",
        "--format",
        "--energy-loss-bound",
    ] {
        assert!(text.contains(flag), "{flag}");
    }
}

#[test]
fn a_closed_stdout_pipe_is_not_a_panic() {
    use std::process::Stdio;
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_impactcert"))
        .args(["verify", "--alpha-range", "0.25,0.25", "--format", "json"])
        .arg("--out")
        .arg(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn negative_numbers_and_bad_paths_get_messages_about_the_option() {
    let file = tempfile::NamedTempFile::new().unwrap();
    let path = file.path().to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &["verify", "--alpha-range", "0,0.1", "--gravity", "-1"],
            "--gravity must be a positive number",
        ),
        (
            &[
                "verify",
                "--alpha-range",
                "0,0.1",
                "--min-alpha-width",
                "-1",
            ],
            "--min-alpha-width",
        ),
        (
            &["verify", "--alpha-range", "0,0.1", "--max-depth", "-3"],
            "--max-depth",
        ),
        (
            &["verify", "--alpha-range", "0.25,0.25", "--out", path],
            "not a directory",
        ),
        (&["bench", "--repeat", "0"], "--repeat must be at least 1"),
    ];
    for (args, says) in cases {
        let out = impactcert(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    }
}

#[test]
fn display_units_are_named_where_a_failure_mixes_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = impactcert(&[
        "verify",
        "--alpha-range",
        "0.2,0.2",
        "--gravity",
        "9.81",
        "--table-speed",
        "2",
        "--claims",
        "energy-loss",
        "--energy-loss-bound=-2.5",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("in display units; the inequality"), "{text}");
    assert!(text.contains("so the bound -2.5 is -0.625 there"), "{text}");
}
