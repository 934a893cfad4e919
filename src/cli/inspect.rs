//! `impactcert inspect CERTIFICATE`: what a certificate claims, where each outcome holds, the
//! data of its tiles, the refutations, and (informative) the undecided boxes with their reasons;
//! `--plot` draws one tile's covers in the plane of two state variables.
//!
//! `inspect` reads a certificate; it does not check it (`impactcheck` does).

use super::common::{emit, Error, Format};
use super::report::{box_text, merge_touching};
use crate::cover::Boxd;
use clap::Args;
use serde_json::{json, Value};
use std::path::PathBuf;

/// Arguments of `inspect`.
#[derive(Debug, Args)]
pub struct InspectArgs {
    /// The certificate.
    pub certificate: PathBuf,
    /// Only this claim.
    #[arg(long, value_name = "NAME")]
    pub claim: Option<String>,
    /// Draw a tile's covers to FILE.png or FILE.svg: the tile of `--claim` (default: the first
    /// claim) containing `--at` (default: the first undecided or refuted tile, else the first).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// The parameter point whose tile is drawn, one value per parameter (comma-separated).
    #[arg(long, value_name = "P1,P2,…", allow_hyphen_values = true)]
    pub at: Option<String>,
    /// The two state variables of the picture's axes (default: the first two).
    #[arg(long, value_name = "X,Y")]
    pub axes: Option<String>,
    /// The picture's window X0,X1,Y0,Y1 in the axes' variables (default: around the undecided
    /// and refuted boxes if any, else around the boxes that are not outside the claim's set).
    #[arg(long, value_name = "X0,X1,Y0,Y1", allow_hyphen_values = true)]
    pub window: Option<String>,
    /// How many undecided boxes to list per tile.
    #[arg(long, value_name = "N", default_value_t = 8)]
    pub boxes: usize,
    /// How many tiles to list per claim (the outcomes above them cover every tile).
    #[arg(long, value_name = "N", default_value_t = 32)]
    pub tiles: usize,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

fn num(v: &Value) -> f64 {
    match v {
        Value::String(s) if s == "inf" => f64::INFINITY,
        Value::String(s) if s == "-inf" => f64::NEG_INFINITY,
        other => other.as_f64().unwrap_or(f64::NAN),
    }
}

/// A box of the certificate.
pub fn boxd(v: &Value) -> Boxd {
    let sides: Vec<(f64, f64)> = v
        .as_array()
        .map(|a| a.iter().map(|s| (num(&s[0]), num(&s[1]))).collect())
        .unwrap_or_default();
    Boxd::new(&sides)
}

fn letters(code: &str) -> String {
    let mut counts: std::collections::BTreeMap<char, usize> = Default::default();
    for c in code.chars().filter(|c| c.is_ascii_lowercase()) {
        *counts.entry(c).or_default() += 1;
    }
    counts
        .iter()
        .map(|(c, n)| format!("{n} {c}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Runs `inspect`.
pub fn run(a: &InspectArgs) -> Result<i32, Error> {
    let text = std::fs::read_to_string(&a.certificate).map_err(|e| Error::io(&a.certificate, e))?;
    let cert: Value = serde_json::from_str(&text)
        .map_err(|e| Error::input(format!("{}: not JSON: {e}", a.certificate.display())))?;
    if cert["format"] != "impactcert-certificate" || cert["format_version"] != 3 {
        return Err(Error::input(format!(
            "{}: not an impactcert certificate of format 3",
            a.certificate.display()
        )));
    }
    let model = crate::model::canonical::read(&cert["model"])
        .map_err(|e| Error::input(format!("{}: {e}", a.certificate.display())))?;
    let pnames = model.parameter_names();
    let claims: Vec<&Value> = cert["claims"]
        .as_array()
        .map(|c| {
            c.iter()
                .filter(|c| a.claim.as_deref().is_none_or(|n| c["name"] == n))
                .collect()
        })
        .unwrap_or_default();
    if claims.is_empty() {
        return Err(Error::input(match &a.claim {
            Some(n) => format!("the certificate has no claim '{n}'"),
            None => "the certificate has no claims".into(),
        }));
    }
    let notes = |name: &Value| {
        cert["informative"]["claims"]
            .as_array()
            .and_then(|c| c.iter().find(|n| n["name"] == *name).cloned())
            .unwrap_or(Value::Null)
    };
    let mut out = String::new();
    let mut json_claims = Vec::new();
    out.push_str(&format!(
        "{}: {} ({})\n",
        model.name,
        model.title,
        cert["model_hash"].as_str().unwrap_or("")
    ));
    out.push_str(&format!(
        "request: {}\n",
        box_text(&pnames, &boxd(&cert["request"]["parameters"]))
    ));
    if let Some(s) = cert["request"]["shard"].as_array() {
        out.push_str(&format!("partial certificate: shard {}/{}\n", s[0], s[1]));
    }
    out.push_str(&format!(
        "identities: {} stated (impactcheck proves them)\n",
        cert["identities"].as_array().map_or(0, |v| v.len())
    ));
    for c in &claims {
        let n = notes(&c["name"]);
        out.push_str(&format!(
            "\nclaim {} ({}): {}\n  {}\n",
            c["name"].as_str().unwrap_or(""),
            c["kind"].as_str().unwrap_or(""),
            c["status"].as_str().unwrap_or(""),
            c["statement"].as_str().unwrap_or("")
        ));
        for s in ["certified", "refuted", "undecided"] {
            // The certificate's outcomes merge only along the first parameter; for people,
            // boxes touching along any one parameter are shown as their union.
            let listed = c["outcomes"][s].as_array().map(|v| v.iter().map(boxd));
            let boxes: Vec<String> = merge_touching(listed.into_iter().flatten())
                .iter()
                .map(|b| box_text(&pnames, b))
                .collect();
            if !boxes.is_empty() {
                out.push_str(&format!("  {s} on {}\n", boxes.join(" and ")));
            }
        }
        let records = c["tiles"]["records"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        let tile_notes = n["tiles"].as_array().cloned().unwrap_or_default();
        let mut listed = 0;
        for (k, t) in records.iter().enumerate() {
            let note = tile_notes.get(k).cloned().unwrap_or(Value::Null);
            let status = t["status"].as_str().unwrap_or("");
            if status == "certified" && records.len() > 4 {
                continue;
            }
            if listed == a.tiles {
                out.push_str(&format!(
                    "  … tiles after tile {k} not listed (--tiles raises {})\n",
                    a.tiles
                ));
                break;
            }
            listed += 1;
            out.push_str(&format!(
                "  tile {} ({}): {status}",
                k + 1,
                box_text(&pnames, &boxd(&note["box"]))
            ));
            if let Some(r) = note["reason"].as_str() {
                out.push_str(&format!(" — {r} (informative)"));
            }
            out.push('\n');
            // A tile that is not certified records no covers; its partial ones are informative.
            let (covers, tag) = match t["covers"].as_array() {
                Some(c) if !c.is_empty() => (c.clone(), ""),
                _ => (
                    note["covers"].as_array().cloned().unwrap_or_default(),
                    " (informative)",
                ),
            };
            for cv in covers {
                out.push_str(&format!(
                    "    cover {}: {}{tag}\n",
                    cv["place"].as_str().unwrap_or(""),
                    letters(cv["tree"].as_str().unwrap_or(""))
                ));
            }
            if !t["refutation"].is_null() {
                out.push_str(&format!("    refutation: {}\n", t["refutation"]));
            }
            let und = note["undecided"].as_array().cloned().unwrap_or_default();
            for u in und.iter().take(a.boxes) {
                out.push_str(&format!(
                    "    undecided at {} {}: {} (informative)\n",
                    u["place"].as_str().unwrap_or(""),
                    u["box"],
                    u["reason"].as_str().unwrap_or("")
                ));
            }
            if und.len() > a.boxes {
                out.push_str(&format!(
                    "    … {} more undecided boxes listed in the certificate\n",
                    und.len() - a.boxes
                ));
            }
        }
        json_claims.push(json!({"name": c["name"], "kind": c["kind"], "status": c["status"], "statement": c["statement"], "outcomes": c["outcomes"], "tiles": records.len()}));
    }
    if let Some(path) = &a.plot {
        let claim = claims[0];
        let at: Option<Vec<f64>> = match &a.at {
            Some(s) => Some(
                s.split(',')
                    .map(|x| {
                        x.trim()
                            .parse::<f64>()
                            .map_err(|_| Error::input(format!("--at: '{x}' is not a number")))
                    })
                    .collect::<Result<_, _>>()?,
            ),
            None => None,
        };
        let axes = match &a.axes {
            Some(s) => {
                let names: Vec<&str> = s.split(',').map(str::trim).collect();
                let idx: Option<Vec<usize>> = names.iter().map(|n| model.state_index(n)).collect();
                match idx.as_deref() {
                    Some([x, y]) => (*x, *y),
                    _ => {
                        return Err(Error::input(format!(
                            "--axes '{s}': give two state variables of the model"
                        )))
                    }
                }
            }
            None => (0, 1.min(model.state.len().saturating_sub(1))),
        };
        let window = match &a.window {
            None => None,
            Some(s) => {
                let v: Vec<f64> = s
                    .split(',')
                    .map(|x| x.trim().parse::<f64>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| {
                        Error::input(format!("--window '{s}': expected four numbers X0,X1,Y0,Y1"))
                    })?;
                match v.as_slice() {
                    [x0, x1, y0, y1] if x0 < x1 && y0 < y1 && v.iter().all(|x| x.is_finite()) => {
                        Some([*x0, *x1, *y0, *y1])
                    }
                    _ => {
                        return Err(Error::input(format!(
                            "--window '{s}': expected X0 < X1 and Y0 < Y1, four finite numbers"
                        )))
                    }
                }
            }
        };
        let shown = crate::plot::draw(
            &model,
            claim,
            &notes(&claim["name"]),
            at.as_deref(),
            axes,
            window,
            path,
        )
        .map_err(Error::input)?;
        out.push_str(&format!("\npicture: {} ({shown})\n", path.display()));
    }
    match a.format {
        Format::Text => emit(&out),
        Format::Json => emit(&format!(
            "{}\n",
            serde_json::to_string_pretty(&json!({"model": model.name, "claims": json_claims}))
                .unwrap_or_default()
        )),
    }
    let worst = claims.iter().map(|c| match c["status"].as_str() {
        Some("refuted") => 1,
        Some("undecided") => 3,
        _ => 0,
    });
    Ok(worst.fold(0, |acc, x| if acc == 1 || x == 1 { 1 } else { acc.max(x) }))
}
