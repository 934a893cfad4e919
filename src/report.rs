//! The `verify` summary: a table for people and a JSON document for programs. Boxes and energies
//! are shown in the display units (`--gravity`, `--table-speed`; normalized by default).

use crate::certificate::{Counterexample, ExtF64, Status, TileRecord};
use crate::claims::energy_loss::EnergyLossBound;
use crate::display::{fmt_alpha, fmt_iv, fmt_ranges};
use crate::units::Units;
use crate::verify::{ClaimOutcome, Request};
use serde_json::json;
use std::fmt::Write;

fn fmt_pair(p: &[ExtF64; 2], scale: f64) -> String {
    fmt_iv([p[0].0, p[1].0], scale)
}

/// Scales a sampled-coordinate box (β̄, β̄̇) to display units.
fn display_box(b: &[[ExtF64; 2]; 2], units: &Units) -> [[f64; 2]; 2] {
    [
        [b[0][0].0 * units.length(), b[0][1].0 * units.length()],
        [b[1][0].0 * units.velocity(), b[1][1].0 * units.velocity()],
    ]
}

/// The certified periodic orbit a refuted tile carries: its period and state enclosures.
fn orbit_of(t: &TileRecord) -> Option<(u64, Vec<[[ExtF64; 2]; 2]>)> {
    let orbit = t.parameters.as_ref()?.get("periodic_orbit")?;
    let period = orbit.get("period")?.as_u64()?;
    let states = serde_json::from_value(orbit.get("states")?.clone()).ok()?;
    Some((period, states))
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
        "relaxation-oscillator juggler, {} ({})",
        fmt_alpha(&[req.range.lo, req.range.hi]),
        if u.is_normalized() {
            "normalized units: γ = 1, ρ̇0 = 1, T = 2".to_string()
        } else {
            format!(
                "γ = {}, ρ̇0 = {}, T = {:.6}; proved in normalized units",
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
            "\n{} FAILED on α ∈ {} ({}); counterexamples (worst certified violations first, then the smallest boxes; (β̄, β̄̇){}):",
            o.name.as_str(),
            fmt_ranges(&crate::alpha::merge_tiles(
                &failed
                    .iter()
                    .map(|a| crate::alpha::AlphaTile { lo: a[0], hi: a[1] })
                    .collect::<Vec<_>>()
            )),
            if leaves == 0 && o.record.tiles.iter().filter(|t| t.status == Status::Failed).all(|t| orbit_of(t).is_some()) {
                "every failed tile refuted by a certified periodic orbit".to_string()
            } else {
                crate::display::count(leaves, "unproved box", "unproved boxes")
            },
            units_note(u, req.bound)
        );
        let refuted: Vec<&TileRecord> = o
            .record
            .tiles
            .iter()
            .filter(|t| orbit_of(t).is_some())
            .collect();
        if !refuted.is_empty() {
            let ranges = crate::alpha::merge_tiles(
                &refuted
                    .iter()
                    .map(|t| crate::alpha::AlphaTile {
                        lo: t.alpha[0],
                        hi: t.alpha[1],
                    })
                    .collect::<Vec<_>>(),
            );
            let _ = writeln!(
                s,
                "  refuted on α ∈ {} ({} tiles): each tile carries a certified periodic orbit in R \
                 other than e1 (so e1 is not globally attracting there), e.g.",
                fmt_ranges(&ranges),
                refuted.len()
            );
            for t in refuted.iter().take(3) {
                if let Some((period, states)) = orbit_of(t) {
                    let pts: Vec<String> = states
                        .iter()
                        .map(|b| {
                            let b = display_box(b, u);
                            format!(
                                "({:.6}, {:.6})",
                                0.5 * (b[0][0] + b[0][1]),
                                0.5 * (b[1][0] + b[1][1])
                            )
                        })
                        .collect();
                    let _ = writeln!(
                        s,
                        "    {}: period-{period} orbit e_{period} through (β̄, β̄̇) ≈ {}",
                        fmt_alpha(&t.alpha),
                        pts.join(" → ")
                    );
                }
            }
        }
        for t in o.record.tiles.iter().filter(|t| orbit_of(t).is_none()) {
            for f in &t.tile_failures {
                let _ = writeln!(
                    s,
                    "  {}: {}",
                    fmt_alpha(&t.alpha),
                    f.describe_with(|p| fmt_pair(p, 1.0))
                );
            }
        }
        let listed = counterexamples(o).len();
        if listed > SHOWN_COUNTEREXAMPLES {
            let _ = writeln!(
                s,
                "  (the first {SHOWN_COUNTEREXAMPLES} of {listed} listed in the certificate; `impactcert inspect` shows them all)"
            );
        }
        for c in counterexamples(o).into_iter().take(SHOWN_COUNTEREXAMPLES) {
            let b = display_box(&c.box_sampled, u);
            let _ = writeln!(
                s,
                "  {}, β̄ ∈ {}, β̄̇ ∈ {}: {}{}",
                fmt_alpha(&c.alpha),
                fmt_iv(b[0], 1.0),
                fmt_iv(b[1], 1.0),
                c.violation.describe_with(|p| fmt_pair(p, 1.0)),
                match &c.witness {
                    Some(w) => format!(
                        " — refuted at α = {}, (β̄, β̄̇) ∈ {} × {} ({} is {} vs {})",
                        w.alpha,
                        fmt_pair(&w.sampled[0], u.length()),
                        fmt_pair(&w.sampled[1], u.velocity()),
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

/// How many counterexamples the text report shows per claim.
const SHOWN_COUNTEREXAMPLES: usize = 8;

/// With display units other than the normalized ones: which numbers of a counterexample line
/// are in which units (boxes and orbits are converted, inequality values are the proof's).
fn units_note(u: &Units, bound: EnergyLossBound) -> String {
    if u.is_normalized() {
        return String::new();
    }
    let mut note = format!(
        " in display units; the inequality and its lhs, rhs in normalized units (energies in units \
         of ρ̇0² = {}, lengths of ρ̇0²/γ = {:.6})",
        u.velocity() * u.velocity(),
        u.length()
    );
    if let EnergyLossBound::Value(x) = bound {
        note += &format!(", so the bound {} is {x} there", x * u.energy());
    }
    note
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
            let orbits: Vec<serde_json::Value> = o
                .record
                .tiles
                .iter()
                .filter_map(|t| {
                    orbit_of(t).map(|(period, states)| {
                        json!({
                            "alpha": t.alpha,
                            "periodic_orbit": {
                                "period": period,
                                "states": states.iter().map(|b| display_box(b, u)).collect::<Vec<_>>(),
                            },
                        })
                    })
                })
                .collect();
            json!({
                "name": o.name.as_str(),
                "refuted_by_orbits": orbits,
                "status": o.record.status,
                "alpha_certified": o.record.alpha_certified,
                "boxes": o.run.boxes(),
                "max_depth": o.run.max_depth(),
                "seconds": o.run.seconds,
                "counterexamples": cx,
                "consequences": o.record.consequences,
                "loss_per_impact_at_least": o.record.consequences.as_ref().and_then(|c| {
                    c["loss_per_impact_at_least"].as_f64().map(|l| l * u.energy())
                }),
            })
        })
        .collect();
    let doc = json!({
        "model": "relaxation-oscillator",
        "alpha_range": [req.range.lo, req.range.hi],
        "units": {
            "gravity": u.gravity,
            "table_speed": u.table_speed,
            "display": ["box", "refuted_by_orbits", "loss_per_impact_at_least"],
            "normalized": ["box_chart", "inequality", "lhs", "rhs", "witness", "consequences"],
        },
        "certificate": req.out.as_ref().map(|p| p.display().to_string()),
        "claims": claims,
    });
    serde_json::to_string_pretty(&doc).unwrap_or_default()
}
