//! The `verify` summary: a table for people and a JSON document for programs. Boxes and energies
//! are shown in the display units (`--gravity`, `--table-speed`; normalized by default).

use crate::certificate::{Counterexample, ExtF64, Status};
use crate::units::Units;
use crate::verify::{ClaimOutcome, Request};
use serde_json::json;
use std::fmt::Write;

fn fmt_range(r: &[f64; 2]) -> String {
    if r[0] == r[1] {
        format!("{{{}}}", r[0])
    } else {
        format!("[{}, {}]", r[0], r[1])
    }
}

fn fmt_ranges(rs: &[[f64; 2]]) -> String {
    if rs.is_empty() {
        "none".into()
    } else {
        rs.iter().map(fmt_range).collect::<Vec<_>>().join(" ∪ ")
    }
}

fn fmt_pair(p: &[ExtF64; 2], scale: f64) -> String {
    format!("[{:.6e}, {:.6e}]", p[0].0 * scale, p[1].0 * scale)
}

/// Scales a sampled-coordinate box (β̄, β̄̇) to display units.
fn display_box(b: &[[ExtF64; 2]; 2], units: &Units) -> [[f64; 2]; 2] {
    [
        [b[0][0].0 * units.length(), b[0][1].0 * units.length()],
        [b[1][0].0 * units.velocity(), b[1][1].0 * units.velocity()],
    ]
}

fn counterexamples(o: &ClaimOutcome) -> Vec<&Counterexample> {
    o.record
        .tiles
        .iter()
        .flat_map(|t| t.counterexamples.iter())
        .collect()
}

/// The human-readable report.
pub fn text(req: &Request, outcomes: &[ClaimOutcome]) -> String {
    let mut s = String::new();
    let u = &req.units;
    let _ = writeln!(
        s,
        "relaxation-oscillator juggler, α ∈ {} ({})",
        fmt_range(&[req.range.lo, req.range.hi]),
        if u.is_normalized() {
            "normalized units: γ = 1, ρ̇0 = 1, T = 2".to_string()
        } else {
            format!(
                "γ = {}, ρ̇0 = {}, T = {}; proved in normalized units",
                u.gravity,
                u.table_speed,
                2.0 * u.time()
            )
        }
    );
    let _ = writeln!(
        s,
        "{:<12} {:<10} {:<32} {:>10} {:>9} {:>9}",
        "claim", "status", "certified α", "boxes", "max depth", "seconds"
    );
    for o in outcomes {
        let status = match o.record.status {
            Status::Certified => "certified",
            Status::Failed => "FAILED",
        };
        let _ = writeln!(
            s,
            "{:<12} {:<10} {:<32} {:>10} {:>9} {:>9.3}",
            o.name.as_str(),
            status,
            fmt_ranges(&o.record.alpha_certified),
            o.run.boxes(),
            o.run.max_depth(),
            o.run.seconds
        );
    }
    for o in outcomes {
        if let Some(c) = &o.record.consequences {
            let loss = c["loss_per_impact_at_least"].as_f64().unwrap_or(f64::NAN) * u.energy();
            let _ = writeln!(
                s,
                "energy-loss: every impact outside R loses at least {loss:.6} (energy per unit mass); \
                 an orbit of energy E0 enters R within ⌈(E0 − E_c)/{loss:.6}⌉ impacts and \
                 t_R = (2/γ)√(2E0)·that many (eq. 26)."
            );
        }
    }
    for o in outcomes
        .iter()
        .filter(|o| o.record.status == Status::Failed)
    {
        let failed: Vec<[f64; 2]> = o
            .record
            .tiles
            .iter()
            .filter(|t| t.status == Status::Failed)
            .map(|t| t.alpha)
            .collect();
        let leaves: u64 = o.record.tiles.iter().map(|t| t.failed_leaves).sum();
        let _ = writeln!(
            s,
            "\n{} FAILED on α ∈ {} ({} unproved boxes); smallest counterexample boxes (β̄, β̄̇):",
            o.name.as_str(),
            fmt_ranges(&crate::alpha::merge_tiles(
                &failed
                    .iter()
                    .map(|a| crate::alpha::AlphaTile { lo: a[0], hi: a[1] })
                    .collect::<Vec<_>>()
            )),
            leaves
        );
        for t in o.record.tiles.iter() {
            for f in &t.tile_failures {
                let _ = writeln!(
                    s,
                    "  α ∈ {}: {} fails: lhs ∈ {}, rhs ∈ {}",
                    fmt_range(&t.alpha),
                    f.inequality,
                    fmt_pair(&f.lhs, 1.0),
                    fmt_pair(&f.rhs, 1.0)
                );
            }
        }
        for c in counterexamples(o).into_iter().take(8) {
            let b = display_box(&c.box_sampled, u);
            let _ = writeln!(
                s,
                "  α ∈ {}, β̄ ∈ [{:.6}, {:.6}], β̄̇ ∈ [{:.6}, {:.6}]: {} fails: lhs ∈ {}, rhs ∈ {}{}",
                fmt_range(&c.alpha),
                b[0][0],
                b[0][1],
                b[1][0],
                b[1][1],
                c.violation.inequality,
                fmt_pair(&c.violation.lhs, 1.0),
                fmt_pair(&c.violation.rhs, 1.0),
                match &c.witness {
                    Some(w) => format!(
                        " — refuted at α = {}, point {:?} ({} ∈ {} vs {})",
                        w.alpha,
                        w.point,
                        w.violation.inequality,
                        fmt_pair(&w.violation.lhs, 1.0),
                        fmt_pair(&w.violation.rhs, 1.0)
                    ),
                    None => String::new(),
                }
            );
        }
    }
    if let Some(p) = &req.out {
        let _ = writeln!(s, "certificate: {}", p.display());
    }
    s
}

/// The machine-readable summary.
pub fn json(req: &Request, outcomes: &[ClaimOutcome]) -> String {
    let u = &req.units;
    let claims: Vec<serde_json::Value> = outcomes
        .iter()
        .map(|o| {
            let cx: Vec<serde_json::Value> = counterexamples(o)
                .into_iter()
                .map(|c| {
                    json!({
                        "alpha": c.alpha,
                        "box": display_box(&c.box_sampled, u),
                        "chart": c.chart,
                        "box_chart": c.box_chart,
                        "inequality": c.violation.inequality,
                        "lhs": c.violation.lhs,
                        "rhs": c.violation.rhs,
                        "witness": c.witness,
                    })
                })
                .collect();
            json!({
                "name": o.name.as_str(),
                "status": o.record.status,
                "alpha_certified": o.record.alpha_certified,
                "boxes": o.run.boxes(),
                "max_depth": o.run.max_depth(),
                "seconds": o.run.seconds,
                "counterexamples": cx,
                "consequences": o.record.consequences,
            })
        })
        .collect();
    let doc = json!({
        "model": "relaxation-oscillator",
        "alpha_range": [req.range.lo, req.range.hi],
        "units": {"gravity": u.gravity, "table_speed": u.table_speed},
        "certificate": req.out.as_ref().map(|p| p.display().to_string()),
        "claims": claims,
    });
    serde_json::to_string_pretty(&doc).unwrap_or_default()
}
