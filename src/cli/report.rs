//! The summary of a run, for people (text) and programs (JSON): per claim its status, where
//! each outcome holds, the figures it proved (rounded the safe way: `display`), and for undecided
//! tiles the limit or rule that stopped them and the flag to raise.

use super::common::Format;
use crate::claim::Status;
use crate::cover::Boxd;
use crate::display::{self, count, range};
use crate::model::Model;
use crate::run::{ClaimResult, Outcome};
use serde_json::{json, Value};

/// A parameter box for people: "alpha ∈ [0, 0.33329999], xs = 11".
pub fn box_text(names: &[String], b: &Boxd) -> String {
    (0..b.dims())
        .map(|d| {
            let name = names.get(d).map_or("?", |s| s.as_str());
            let shown = range(b.lo[d], b.hi[d]);
            if shown.starts_with('[') {
                format!("{name} ∈ {shown}")
            } else {
                format!("{name} = {shown}")
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The flag that lifts the limit a reason names.
pub fn flag_for(reason: &str) -> Option<&'static str> {
    [
        ("max-depth", "--max-depth"),
        ("max-boxes", "--max-boxes"),
        ("max-tiles", "--max-tiles"),
        ("max-total-boxes", "--max-total-boxes"),
        ("min-tile-width", "--min-tile-width"),
    ]
    .into_iter()
    .find(|(k, _)| reason.contains(k))
    .map(|(_, f)| f)
}

/// The tiles of one status, in order, each merged into the previous one when the two touch
/// along one parameter and agree in all others.
fn merged(r: &ClaimResult, want: fn(&Status) -> bool) -> Vec<Boxd> {
    // Every tile of a run without shards: their union is the whole parameter box.
    let whole = !r.tiling.code.contains('s') && !r.tiling.tiles.is_empty();
    if whole && r.tiling.tiles.iter().all(|t| want(&t.outcome.status)) {
        return vec![r.tiling.root.clone()];
    }
    merge_touching(
        r.tiling
            .tiles
            .iter()
            .filter(|t| want(&t.outcome.status))
            .map(|t| t.bx.clone()),
    )
}

/// Boxes in order, each merged into the previous one when the two touch along one parameter
/// and agree in all others (the union is exactly the merged box).
pub fn merge_touching(boxes: impl IntoIterator<Item = Boxd>) -> Vec<Boxd> {
    let mut out: Vec<Boxd> = Vec::new();
    for b in boxes {
        if let Some(last) = out.last_mut() {
            let n = last.dims();
            let joined = (0..n).find(|&d| {
                last.hi[d] == b.lo[d]
                    && (0..n).all(|e| e == d || (last.lo[e] == b.lo[e] && last.hi[e] == b.hi[e]))
            });
            if let Some(d) = joined {
                last.hi[d] = b.hi[d];
                continue;
            }
        }
        out.push(b);
    }
    out
}

/// At most [`MAX_LISTED`] boxes for people, then how many more there are.
fn listed(model: &Model, boxes: &[Boxd]) -> String {
    let mut s = boxes
        .iter()
        .take(MAX_LISTED)
        .map(|b| box_text(&model.parameter_names(), b))
        .collect::<Vec<_>>()
        .join(" and ");
    if boxes.len() > MAX_LISTED {
        s.push_str(&format!(
            " and {} more parameter boxes (`impactcert inspect` lists them)",
            boxes.len() - MAX_LISTED
        ));
    }
    s
}

/// Boxes listed per outcome in the text report.
const MAX_LISTED: usize = 6;

/// The figures a claim proved, as (label, value) for text and a JSON object.
pub fn figures(model: &Model, r: &ClaimResult) -> (Vec<String>, Value) {
    let certified: Vec<&crate::tiling::Tile> = r
        .tiling
        .tiles
        .iter()
        .filter(|t| matches!(t.outcome.status, Status::Certified))
        .collect();
    let mut text = Vec::new();
    let mut j = serde_json::Map::new();
    if certified.is_empty() {
        return (text, Value::Object(j));
    }
    let data: Vec<&Value> = certified
        .iter()
        .filter_map(|t| t.outcome.data.as_ref())
        .collect();
    let num = |v: &Value, k: &str| v.get(k).and_then(|x| x.as_f64());
    match r.claim.spec.kind() {
        "decrease" => {
            if let Some(sup) = crate::claim::decrease::bound_sup(
                model,
                &r.claim,
                &certified.iter().map(|t| t.bx.clone()).collect::<Vec<_>>(),
            ) {
                text.push(format!(
                    "each return from the set loses at least {} of {}",
                    display::lower(-sup),
                    function_name(r)
                ));
                j.insert("loss_at_least".into(), json!(display::lower(-sup)));
            }
        }
        kind @ ("contraction" | "ellipsoid-invariance" | "attraction" | "basin") => {
            let lam = data
                .iter()
                .filter_map(|d| num(d, "lambda"))
                .fold(f64::NEG_INFINITY, f64::max);
            let rad = data
                .iter()
                .filter_map(|d| num(d, "radius"))
                .fold(f64::INFINITY, f64::min);
            if lam.is_finite() {
                text.push(format!("contraction factor λ ≤ {}", display::upper(lam)));
                j.insert("lambda_at_most".into(), json!(display::upper(lam)));
            }
            if rad.is_finite() {
                text.push(format!("ellipsoid radius r ≥ {}", display::lower(rad)));
                j.insert("radius_at_least".into(), json!(display::lower(rad)));
            }
            half_widths(model, r, &certified, &mut text, &mut j);
            let n = data
                .iter()
                .filter_map(|d| d.get("returns").and_then(|x| x.as_u64()))
                .max();
            if let (Some(n), "basin") = (n, kind) {
                text.push(format!(
                    "every orbit from it enters the contracting ellipsoid within {n} returns"
                ));
                j.insert("returns_at_most".into(), json!(n));
            } else if let Some(n) = n {
                text.push(format!("every orbit enters it within {n} returns"));
                j.insert("returns_at_most".into(), json!(n));
            }
        }
        "stable" => {
            let lam = data
                .iter()
                .filter_map(|d| num(d, "lambda"))
                .fold(f64::NEG_INFINITY, f64::max);
            if lam.is_finite() {
                text.push(format!("spectral radius < {}", display::upper(lam)));
                j.insert("spectral_radius_below".into(), json!(display::upper(lam)));
            }
        }
        _ => {}
    }
    (text, Value::Object(j))
}

/// The least proved half-width of the ellipsoids on each state axis through the centre (the tiles' lower
/// bounds, re-proved by the checker), and, where the centre is away from 0, as a percentage of
/// |cᵢ| (the quotient of the lower bound by an upper bound of |cᵢ|, rounded down).
fn half_widths(
    model: &Model,
    r: &ClaimResult,
    certified: &[&crate::tiling::Tile],
    text: &mut Vec<String>,
    j: &mut serde_json::Map<String, Value>,
) {
    // An exact centre is a function of the parameters; a fixed-point claim's is its box.
    // A basin's centre is its contraction claim's.
    let claims = crate::claim::Claim::all(model).unwrap_or_default();
    let own = match &r.claim.spec {
        crate::claim::Spec::Basin { into, .. } => crate::claim::Claim::find(&claims, into),
        _ => Some(&r.claim),
    };
    let exact = own.and_then(|c| crate::claim::ellipsoid::Contraction::new(model, c, &[]).ok());
    let n = model.state.len();
    let pt =
        |x: f64| crate::eval::scalar::I::try_from((x, x)).unwrap_or(crate::eval::scalar::I::EMPTY);
    let (mut least, mut pct) = (vec![f64::INFINITY; n], vec![f64::INFINITY; n]);
    for t in certified {
        let Some(h) = t.outcome.data.as_ref().and_then(|d| d.get("half_widths")) else {
            return;
        };
        let h: Vec<f64> = (0..n).map(|i| h[i].as_f64().unwrap_or(0.0)).collect();
        let boxed = t.outcome.data.as_ref().and_then(|d| {
            d.pointer("/fixed_point/box")
                .or_else(|| d.pointer("/into/fixed_point/box"))
        });
        let centre: Vec<crate::eval::scalar::I> = match (boxed, &exact) {
            (Some(b), _) => (0..n)
                .map(|i| {
                    let side = |k: usize| b[i][k].as_f64().unwrap_or(f64::NAN);
                    crate::eval::scalar::I::try_from((side(0), side(1)))
                        .unwrap_or(crate::eval::scalar::I::EMPTY)
                })
                .collect(),
            (None, Some(c)) => c.center(&t.bx, None),
            (None, None) => return,
        };
        for i in 0..n {
            least[i] = least[i].min(h[i]);
            let away = !centre[i].is_empty() && centre[i].abs().inf() > 0.0;
            let q = if away {
                (pt(h[i]) * pt(100.0) / centre[i].abs()).inf()
            } else {
                f64::NAN
            };
            pct[i] = pct[i].min(q);
        }
    }
    let names: Vec<&str> = model.state.iter().map(|v| v.name.as_str()).collect();
    let shown: Vec<String> = (0..n)
        .map(|i| {
            let rel = if pct[i].is_finite() {
                format!(" ({} % of |{}*|)", display::lower(pct[i]), names[i])
            } else {
                String::new()
            };
            format!("{} ≥ {}{rel}", names[i], display::lower(least[i]))
        })
        .collect();
    text.push(format!(
        "half-widths of the ellipsoid on the axes through its centre: {}",
        shown.join(", ")
    ));
    let obj = |v: &[f64]| -> Value {
        Value::Object(
            (0..n)
                .filter(|i| v[*i].is_finite())
                .map(|i| (names[i].to_string(), json!(display::lower(v[i]))))
                .collect(),
        )
    };
    j.insert("half_widths_at_least".into(), obj(&least));
    j.insert("half_widths_percent_at_least".into(), obj(&pct));
}

fn function_name(r: &ClaimResult) -> String {
    match &r.claim.spec {
        crate::claim::Spec::Decrease { function, .. } => function.clone(),
        _ => String::new(),
    }
}

/// A figure the JSON summary repeats at its top level: (key, claim, state variable) — the
/// claim's proved half-width of its ellipsoid along the variable, in % of the centre's.
pub type Headline = (&'static str, &'static str, &'static str);

/// The line "NAME: certified on …, undecided on … (reason; raise --flag), refuted on …".
pub fn outcome_line(model: &Model, r: &ClaimResult) -> String {
    let mut parts = Vec::new();
    let c = merged(r, |s| matches!(s, Status::Certified));
    if !c.is_empty() {
        parts.push(format!("certified on {}", listed(model, &c)));
    }
    let u = merged(r, |s| matches!(s, Status::Undecided(_)));
    if !u.is_empty() {
        let reason = r.first_reason().unwrap_or_default();
        let hint = flag_for(&reason)
            .map(|f| format!("; raise {f}"))
            .unwrap_or_default();
        parts.push(format!(
            "undecided on {} ({reason}{hint})",
            listed(model, &u)
        ));
    }
    let f = merged(r, |s| matches!(s, Status::Refuted));
    if !f.is_empty() {
        parts.push(format!(
            "refuted on {} (certified counterexamples)",
            listed(model, &f)
        ));
    }
    format!("{}: {}", r.claim.name, parts.join("; "))
}

/// The exit code of a run: 1 if a claim is refuted, else 3 if one is undecided, else 0.
pub fn exit_code(out: &Outcome) -> i32 {
    if out.results.iter().any(|r| r.status() == "refuted") {
        1
    } else if out.results.iter().any(|r| r.status() == "undecided") {
        3
    } else {
        0
    }
}

/// The report of a run.
pub fn render(
    model: &Model,
    params: &Boxd,
    out: &Outcome,
    certificate: Option<&std::path::Path>,
    format: Format,
    extra: Value,
    headlines: &[Headline],
) -> String {
    match format {
        Format::Json => {
            let claims: Vec<Value> = out
                .results
                .iter()
                .map(|r| {
                    let boxes = |want: fn(&Status) -> bool| Value::Array(merged(r, want).iter().map(|b| b.to_json()).collect());
                    let undecided: Vec<Value> = r
                        .tiling
                        .tiles
                        .iter()
                        .filter_map(|t| match &t.outcome.status {
                            Status::Undecided(reason) => Some(json!({"box": t.bx.to_json(), "reason": reason, "flag": flag_for(reason)})),
                            _ => None,
                        })
                        .take(64)
                        .collect();
                    json!({
                        "name": r.claim.name, "kind": r.claim.spec.kind(), "status": r.status(),
                        "statement": r.claim.statement(),
                        "certified": boxes(|s| matches!(s, Status::Certified)),
                        "refuted": boxes(|s| matches!(s, Status::Refuted)),
                        "undecided": boxes(|s| matches!(s, Status::Undecided(_))),
                        "undecided_tiles": undecided,
                        "proved": figures(model, r).1,
                        "tiles": r.tiling.tiles.len(), "boxes": r.boxes(), "max_depth": r.max_depth(),
                        "seconds": r.seconds,
                    })
                })
                .collect();
            let mut v = json!({
                "model": model.name, "parameters": params.to_json(), "claims": claims,
                "certificate": certificate.map(|p| p.display().to_string()),
                "exit_code": exit_code(out), "informative": extra,
            });
            for (key, claim, var) in headlines {
                let at = claims.iter().find(|c| c["name"] == *claim);
                let pct = at.map(|c| c["proved"]["half_widths_percent_at_least"][*var].clone());
                if let Some(p) = pct.filter(|p| !p.is_null()) {
                    v[*key] = p;
                }
            }
            format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default())
        }
        Format::Text => {
            let mut s = format!(
                "{}: {} ({})\n",
                model.name,
                model.title,
                box_text(&model.parameter_names(), params)
            );
            if !model.units.is_empty() {
                s.push_str(&format!("units: {}\n", model.units));
            }
            s.push_str(&format!(
                "{:<16} {:<16} {:<10} {:>6} {:>9} {:>6} {:>8}\n",
                "claim", "kind", "status", "tiles", "boxes", "depth", "seconds"
            ));
            for r in &out.results {
                s.push_str(&format!(
                    "{:<16} {:<16} {:<10} {:>6} {:>9} {:>6} {:>8.3}\n",
                    r.claim.name,
                    r.claim.spec.kind(),
                    r.status(),
                    r.tiling.tiles.len(),
                    r.boxes(),
                    r.max_depth(),
                    r.seconds
                ));
            }
            for r in &out.results {
                s.push_str(&format!("{}\n", outcome_line(model, r)));
                for f in figures(model, r).0 {
                    s.push_str(&format!("  proved: {f}\n"));
                }
            }
            if let Some(p) = certificate {
                s.push_str(&format!("certificate: {}\n", p.display()));
            }
            let _ = count;
            s
        }
    }
}
