//! End-to-end tests of `impactcert inspect`: exit codes, the report of a failing certificate,
//! the JSON report, and the pictures (`--plot` to SVG and PNG), run on certificates that the
//! binary itself writes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

fn impactcert(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_impactcert"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// A fresh directory for one test's output files.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("inspect-tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Certificates written once per test run.
struct Fixtures {
    /// Every claim certified on α ∈ [0.2, 0.25].
    certified: PathBuf,
    /// energy-loss with the paper's bound at α = 0.25: fails, with witnesses.
    paper: PathBuf,
    /// Certified, written with display units γ = 9.81, ρ̇0 = 0.5.
    physical: PathBuf,
}

fn verify(dir: &Path, extra: &[&str]) -> PathBuf {
    let out = dir.to_str().unwrap();
    let mut args = vec!["verify", "--out", out];
    args.extend_from_slice(extra);
    let o = impactcert(&args);
    assert!(o.status.code().is_some_and(|c| c <= 1), "{o:?}");
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    files.pop().unwrap()
}

fn fixtures() -> &'static Fixtures {
    static F: OnceLock<Fixtures> = OnceLock::new();
    F.get_or_init(|| Fixtures {
        certified: verify(&scratch("certified"), &["--alpha-range", "0.2,0.25"]),
        paper: verify(
            &scratch("paper"),
            &[
                "--alpha-range",
                "0.25,0.25",
                "--claims",
                "energy-loss",
                "--energy-loss-bound",
                "paper",
            ],
        ),
        physical: verify(
            &scratch("physical"),
            &[
                "--alpha-range",
                "0.2,0.25",
                "--claims",
                "invariance",
                "--gravity",
                "9.81",
                "--table-speed",
                "0.5",
            ],
        ),
    })
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Whether `xml` is well formed as far as a picture needs: one root element, every start tag
/// closed in order, nothing but white space after the root.
fn well_formed(xml: &str) -> Result<(), String> {
    let mut stack: Vec<String> = Vec::new();
    let mut rest = xml.trim_start();
    if let Some(i) = rest.strip_prefix("<?xml").and_then(|r| r.find("?>")) {
        rest = &rest[5 + i + 2..];
    }
    let mut seen_root = false;
    while let Some(open) = rest.find('<') {
        if stack.is_empty() && seen_root && !rest[..open].trim().is_empty() {
            return Err("text after the root element".into());
        }
        let close = rest[open..].find('>').ok_or("unclosed tag")? + open;
        let tag = &rest[open + 1..close];
        if let Some(name) = tag.strip_prefix('/') {
            let top = stack
                .pop()
                .ok_or(format!("</{name}> without a start tag"))?;
            if top != name.trim() {
                return Err(format!("</{name}> closes <{top}>"));
            }
        } else if !tag.starts_with('!') && !tag.starts_with('?') {
            let name: String = tag
                .chars()
                .take_while(|c| !c.is_whitespace() && *c != '/')
                .collect();
            if stack.is_empty() && seen_root {
                return Err(format!("second root element <{name}>"));
            }
            seen_root = true;
            if !tag.ends_with('/') {
                stack.push(name);
            }
        }
        rest = &rest[close + 1..];
    }
    if !stack.is_empty() {
        return Err(format!("unclosed elements {stack:?}"));
    }
    if !rest.trim().is_empty() || !seen_root {
        return Err("no root element, or text after it".into());
    }
    Ok(())
}

// Exit codes and the text report.

#[test]
fn a_certified_certificate_exits_0() {
    let o = impactcert(&["inspect", path(&fixtures().certified)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    for claim in ["energy-loss", "invariance", "contraction"] {
        assert!(out.contains(claim), "{out}");
    }
    assert!(!out.contains("FAILED"), "{out}");
}

#[test]
fn a_failing_certificate_exits_1_with_claim_inequality_boxes_and_orbit() {
    let o = impactcert(&["inspect", path(&fixtures().paper)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = stdout(&o);
    for want in [
        "energy-loss  FAILED",
        "failed claim energy-loss",
        "ΔE(b̄) ≤ ΔE_sup,paper(α)",
        "lhs ∈ [",
        "rhs ∈ [",
        "sampled: β̄ ∈ [",
        "impact:  τc ∈ [",
        "table velocity ∈ [",
        "ball velocity ∈ [",
        "witness at α = 0.25",
        "certified orbit of counterexample #1",
        "in R",
    ] {
        assert!(out.contains(want), "missing {want:?} in\n{out}");
    }
}

#[test]
fn json_report_has_impact_coordinates_and_the_orbit() {
    let o = impactcert(&["inspect", path(&fixtures().paper), "--format", "json"]);
    assert_eq!(o.status.code(), Some(1));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).expect("stdout is JSON");
    let claim = &doc["claims"][0];
    assert_eq!(claim["status"], "failed");
    let cx = &claim["counterexamples"][0];
    let tau = cx["impact"]["time_to_collision"].as_array().unwrap();
    let (lo, hi) = (tau[0].as_f64().unwrap(), tau[1].as_f64().unwrap());
    assert!(0.0 <= lo && lo <= hi && hi < 2.0, "{cx}");
    assert!(cx["witness"]["impact"]["ball_velocity"].is_array(), "{cx}");
    assert_eq!(doc["selected"]["claim"], "energy-loss");
    let steps = doc["orbit"]["steps"].as_array().unwrap();
    assert!(steps.len() >= 2);
    assert_eq!(steps[0]["next"], "impact");
    assert!(doc["plot"].is_null());
}

// Pictures.

#[test]
fn svg_plot_is_well_formed_and_has_the_legend() {
    let dir = scratch("svg");
    let svg = dir.join("paper.svg");
    let o = impactcert(&["inspect", path(&fixtures().paper), "--plot", path(&svg)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let text = std::fs::read_to_string(&svg).unwrap();
    well_formed(&text).unwrap();
    for entry in [
        "Boxes, by how each was proved",
        "b: proved by one interval bound",
        "r: REFUTED",
        "∂β2: β̄/2 + β̄̇ = 1",
        "∂R: E = β̄ + β̄̇²/2 = E_c(α)",
        "e1(α)",
        "listed counterexample box",
        "witness: the inequality provably fails here",
        "certified orbit",
        "energy-loss FAILED on α = 0.25",
    ] {
        assert!(text.contains(entry), "missing {entry:?}");
    }
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "no temporary left"
    );
}

#[test]
fn png_plot_is_a_png_of_the_canvas_size() {
    let dir = scratch("png");
    let png = dir.join("paper.png");
    let o = impactcert(&["inspect", path(&fixtures().paper), "--plot", path(&png)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(&bytes[12..16], b"IHDR");
    let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let height = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!((width, height), (1500, 950));
    assert!(bytes.len() > 20_000, "{} bytes", bytes.len());
}

#[test]
fn claim_and_alpha_select_the_tile_drawn() {
    let dir = scratch("select");
    let svg = dir.join("k.svg");
    let cert = path(&fixtures().certified);
    let o = impactcert(&[
        "inspect",
        cert,
        "--claim",
        "contraction",
        "--alpha",
        "0.25",
        "--plot",
        path(&svg),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("selected: contraction"));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("contraction certified"));
    assert!(text.contains("𝒦(α)"));
    assert!(text.contains("c: in β1 ∩ R and maps into 𝒦"));
}

#[test]
fn an_orbit_in_the_tile_parameters_is_drawn() {
    let dir = scratch("orbit");
    let mut doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&fixtures().certified).unwrap()).unwrap();
    let claims = doc["claims"].as_array_mut().unwrap();
    let k = claims
        .iter_mut()
        .find(|c| c["name"] == "contraction")
        .unwrap();
    k["tiles"][0]["parameters"]["orbit"] = serde_json::json!([[0.5, -0.5], [1.0, 0.2]]);
    let cert = dir.join("with-orbit.json");
    std::fs::write(&cert, serde_json::to_vec(&doc).unwrap()).unwrap();
    let svg = dir.join("orbit.svg");
    let o = impactcert(&[
        "inspect",
        path(&cert),
        "--claim",
        "contraction",
        "--plot",
        path(&svg),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("certified periodic orbit (2 states)"));
}

#[test]
fn physical_display_units_label_the_axes() {
    let dir = scratch("units");
    let svg = dir.join("units.svg");
    let o = impactcert(&["inspect", path(&fixtures().physical), "--plot", path(&svg)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("units: γ = 9.81, ρ̇0 = 0.5"));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("γ = 9.81, ρ̇0 = 0.5"));
}

// Bad input: exit 2, one line on stderr, nothing written.

fn assert_rejected(o: &Output, picture: &Path) {
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    let err = stderr(o);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(stdout(o).is_empty());
    assert!(!picture.exists());
}

#[test]
fn a_bad_picture_extension_is_rejected() {
    let dir = scratch("bad-extension");
    for name in ["x.pdf", "x", "x.svg.txt"] {
        let pic = dir.join(name);
        let o = impactcert(&["inspect", path(&fixtures().paper), "--plot", path(&pic)]);
        assert_rejected(&o, &pic);
        assert!(stderr(&o).contains(".svg or .png"));
    }
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}

#[test]
fn a_missing_or_garbage_certificate_is_rejected() {
    let dir = scratch("bad-input");
    let pic = dir.join("x.svg");
    let o = impactcert(&[
        "inspect",
        path(&dir.join("none.json")),
        "--plot",
        path(&pic),
    ]);
    assert_rejected(&o, &pic);
    for (name, bytes) in [
        ("garbage.json", &b"\x00\x01 not json"[..]),
        ("empty.json", b""),
        ("other.json", br#"{"format_version": 1}"#),
        ("v9.json", br#"{"format_version": 9}"#),
        (
            "puck.json",
            br#"{"format_version": 1, "model": {"name": "puck"}}"#,
        ),
    ] {
        let cert = dir.join(name);
        std::fs::write(&cert, bytes).unwrap();
        let o = impactcert(&["inspect", path(&cert), "--plot", path(&pic)]);
        assert_rejected(&o, &pic);
    }
}

#[test]
fn a_certificate_of_another_model_is_named() {
    let dir = scratch("other-model");
    let cert = dir.join("puck.json");
    std::fs::write(
        &cert,
        br#"{"format_version": 1, "model": {"name": "puck"}}"#,
    )
    .unwrap();
    let o = impactcert(&["inspect", path(&cert)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("a puck certificate"), "{}", stderr(&o));
}

#[test]
fn an_unknown_claim_or_alpha_is_rejected() {
    let dir = scratch("bad-selection");
    let pic = dir.join("x.png");
    let cert = path(&fixtures().paper);
    let o = impactcert(&["inspect", cert, "--claim", "nope", "--plot", path(&pic)]);
    assert_rejected(&o, &pic);
    assert!(
        stderr(&o).contains("energy-loss"),
        "names the claims it has"
    );
    let o = impactcert(&["inspect", cert, "--alpha", "0.5", "--plot", path(&pic)]);
    assert_rejected(&o, &pic);
}

#[test]
fn a_malformed_tree_is_rejected_when_drawing() {
    let dir = scratch("bad-tree");
    let mut doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&fixtures().paper).unwrap()).unwrap();
    doc["claims"][0]["tiles"][0]["covers"][0]["tree"] = "0b".into();
    let cert = dir.join("bad-tree.json");
    std::fs::write(&cert, serde_json::to_vec(&doc).unwrap()).unwrap();
    let pic = dir.join("x.svg");
    let o = impactcert(&["inspect", path(&cert), "--plot", path(&pic)]);
    assert_rejected(&o, &pic);
    assert!(stderr(&o).contains("malformed tree"));
}

#[test]
fn help_documents_the_exit_codes_and_the_selection() {
    let o = impactcert(&["inspect", "--help"]);
    assert_eq!(o.status.code(), Some(0));
    let help = stdout(&o);
    for want in [
        "Exit codes",
        "--plot",
        "--claim",
        "--alpha",
        "first failed tile",
    ] {
        assert!(help.contains(want), "missing {want:?} in\n{help}");
    }
}

#[test]
fn the_xml_check_catches_broken_documents() {
    assert!(well_formed("<svg><g></g><rect/></svg>").is_ok());
    assert!(well_formed("<svg><g></svg>").is_err());
    assert!(well_formed("<svg></svg><svg></svg>").is_err());
    assert!(well_formed("<svg>").is_err());
}
