//! `impactcert puck --sweep NA,NX`: a map of the puck's task plane made of certified cells.
//!
//! The --alpha and --x ranges are cut into NA × NX cells (shared edges, so the cells cover the
//! ranges exactly); --apex is a value or a range every cell spans. Each cell gets one gain,
//! placed at its centre (floating point: data, not a proof), and its claims (default
//! `containment`) are proved for every task point of the cell by the generic engine — the
//! cell is a parameter box, tiled adaptively — into a certificate of its own that `impactcheck`
//! re-validates. A cell's figure is the least proved ż half-width of its ellipsoids over its
//! tiles, in % of |ż*| (the report's rounded-down quotient), shown only where the whole cell
//! is certified. Every cell's output is checked writable before the first is proved.

use super::common::{self, emit, Error, Format};
use super::prove::{self, Plan};
use super::puck::{place_gain, PuckArgs};
use super::report;
use crate::cover::Boxd;
use crate::design::poles::Pole;
use crate::model::Model;
use serde_json::{json, Value};

/// The most cells along one axis.
const MAX_CELLS: usize = 64;

/// A cell of the map and what was proved on it.
pub struct Cell {
    /// Its (α, x*, h) box.
    pub params: Boxd,
    /// certified, refuted or undecided.
    pub status: &'static str,
    /// The proved ż half-width in % of |ż*| (a whole certified cell only).
    pub zd_percent: Option<f64>,
    /// Why it is not certified.
    pub reason: Option<String>,
    /// Its certificate.
    pub certificate: Option<std::path::PathBuf>,
}

/// `NA,NX`.
fn counts(s: &str) -> Result<(usize, usize), Error> {
    let bad = || {
        Error::input(format!(
            "--sweep '{s}': expected NA,NX, two cell counts from 1 to {MAX_CELLS}"
        ))
    };
    let (a, x) = s.split_once(',').ok_or_else(bad)?;
    let n = |t: &str| {
        t.trim()
            .parse::<usize>()
            .ok()
            .filter(|k| (1..=MAX_CELLS).contains(k))
            .ok_or_else(bad)
    };
    Ok((n(a)?, n(x)?))
}

/// The n + 1 edges of n equal cells of [lo, hi]: the ends exact, the inner edges the doubles
/// of 10-digit decimals (readable names); neighbours share an edge, so the cells cover
/// [lo, hi] exactly.
fn edges(lo: f64, hi: f64, n: usize, flag: &str) -> Result<Vec<f64>, Error> {
    let e: Vec<f64> = (0..=n)
        .map(|k| match k {
            0 => lo,
            k if k == n => hi,
            k => {
                let x = lo + (hi - lo) * k as f64 / n as f64;
                format!("{x:.9e}").parse().unwrap_or(x)
            }
        })
        .collect();
    if n > 1 && e.windows(2).any(|w| !(w[0] < w[1])) {
        return Err(Error::input(format!(
            "--sweep: {n} cells along {flag} need a range {flag} LO,HI wide enough for them"
        )));
    }
    Ok(e)
}

/// The headline claim of the map: the first requested one with an ellipsoid.
fn headline(claims: &[String]) -> Option<&str> {
    claims
        .iter()
        .map(String::as_str)
        .find(|c| matches!(*c, "containment" | "invariance" | "attraction"))
}

/// Runs the sweep over `params` (the --alpha, --x and --apex ranges).
pub fn run(
    m: &Model,
    params: &Boxd,
    poles: &[Pole; 4],
    sweep: &str,
    a: &PuckArgs,
) -> Result<i32, Error> {
    let (na, nx) = counts(sweep)?;
    let ea = edges(params.lo[0], params.hi[0], na, "--alpha")?;
    let ex = edges(params.lo[1], params.hi[1], nx, "--x")?;
    let claims = match a.claims.as_deref() {
        Some(list) => common::claim_list(Some(list)),
        None => vec!["containment".to_string()],
    };
    if let Some(path) = &a.map {
        crate::plot::map::check_path(path).map_err(Error::input)?;
    }
    let shard = a.run.shard()?;
    let mut args = a.run.clone();
    args.shard = None;
    // Cells in row-major order (α slowest); a shard I/N takes the cells k ≡ I − 1 (mod N).
    let mut planned: Vec<(Boxd, Result<Plan, String>)> = Vec::new();
    for i in 0..na {
        for j in 0..nx {
            let k = i * nx + j;
            if shard.is_some_and(|(s, n)| k % n != s - 1) {
                continue;
            }
            let cell = Boxd::new(&[
                (ea[i], ea[i + 1]),
                (ex[j], ex[j + 1]),
                (params.lo[2], params.hi[2]),
            ]);
            let plan = match place_gain(m, &cell, poles) {
                Ok(placed) => {
                    let req = args.request(cell.clone(), claims.clone(), Some(placed.gain))?;
                    Ok(prove::plan(m, &req, &args)?)
                }
                Err(e) => Err(format!("no gain placed at the cell's centre: {e}")),
            };
            planned.push((cell, plan));
        }
    }
    if planned.is_empty() {
        return Err(Error::input(format!(
            "--shard: no cell of the {na} × {nx} map falls in this shard"
        )));
    }
    let total = planned.len();
    let main = headline(&claims);
    let mut cells = Vec::new();
    for (k, (cell, plan)) in planned.into_iter().enumerate() {
        let plan = match plan {
            Ok(p) => p,
            Err(reason) => {
                cells.push(Cell {
                    params: cell,
                    status: "undecided",
                    zd_percent: None,
                    reason: Some(reason),
                    certificate: None,
                });
                continue;
            }
        };
        let outcome = prove::prove(m, &plan, &args, &format!("cell {}/{total}: ", k + 1))?;
        let code = report::exit_code(&outcome);
        let status = match code {
            0 => "certified",
            1 => "refuted",
            _ => "undecided",
        };
        let main_result = main.and_then(|c| outcome.results.iter().find(|r| r.claim.name == c));
        let zd_percent = main_result.filter(|_| code == 0).and_then(|r| {
            report::figures(m, r).1["half_widths_percent_at_least"]["zd"]
                .as_str()
                .and_then(|s| s.parse::<f64>().ok())
        });
        // The first claim not certified: refuted, or undecided with its first reason and the
        // flag to raise.
        let reason = outcome
            .results
            .iter()
            .find(|r| r.status() != "certified")
            .map(|r| match r.status() {
                "refuted" => format!(
                    "{}: refuted in part of the cell (certified counterexamples)",
                    r.claim.name
                ),
                _ => {
                    let why = r.first_reason().unwrap_or_default();
                    let hint = report::flag_for(&why)
                        .map(|f| format!("; raise {f}"))
                        .unwrap_or_default();
                    format!(
                        "{}: undecided in part of the cell ({why}{hint})",
                        r.claim.name
                    )
                }
            });
        cells.push(Cell {
            params: cell,
            status,
            zd_percent,
            reason,
            certificate: plan.path.clone(),
        });
    }
    let figure = main.map(|c| format!("{c}: ż half-width"));
    if let Some(path) = &a.map {
        crate::plot::map::draw(&cells, (&ea, &ex), figure.as_deref(), path)
            .map_err(Error::input)?;
    }
    emit(&render(m, params, (na, nx), &claims, &cells, a, shard));
    let code = if cells.iter().any(|c| c.status == "refuted") {
        1
    } else if cells.iter().any(|c| c.status == "undecided") {
        3
    } else {
        0
    };
    Ok(code)
}

/// The sweep's report: one line (text) or record (JSON) per cell.
fn render(
    m: &Model,
    params: &Boxd,
    (na, nx): (usize, usize),
    claims: &[String],
    cells: &[Cell],
    a: &PuckArgs,
    shard: Option<(usize, usize)>,
) -> String {
    let names = m.parameter_names();
    let percent = |c: &Cell| c.zd_percent.map(|p| json!(crate::display::lower(p)));
    if a.run.format == Format::Json {
        let records: Vec<Value> = cells
            .iter()
            .map(|c| {
                json!({
                    "parameters": c.params.to_json(), "status": c.status,
                    "zdot_halfwidth_percent": percent(c), "reason": c.reason,
                    "certificate": c.certificate.as_ref().map(|p| p.display().to_string()),
                })
            })
            .collect();
        let v = json!({
            "model": m.name, "parameters": params.to_json(), "cells_alpha": na, "cells_xs": nx,
            "shard": shard, "claims": claims, "poles": a.poles, "map": a.map,
            "figure_claim": headline(claims),
            "cells": records,
            "note": "each cell's zdot_halfwidth_percent is the proved lower bound, over the whole cell, of the zd half-width in % of |zd*| of the figure_claim's ellipsoids; its certificate holds the proof",
        });
        return format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default());
    }
    let mut s = format!(
        "puck task-plane map: {na} × {nx} cells over {}; claims {}; one gain per cell, placing the poles {} at its centre\n",
        report::box_text(&names, params),
        claims.join(", "),
        a.poles
    );
    if let Some((i, n)) = shard {
        s.push_str(&format!("shard {i}/{n}: {} of the cells\n", cells.len()));
    }
    for c in cells {
        let fig = match c.zd_percent {
            Some(p) => format!(", zd half-width ≥ {} % of |zd*|", crate::display::lower(p)),
            None => String::new(),
        };
        s.push_str(&format!(
            "{}: {}{fig}\n",
            report::box_text(&names, &c.params),
            c.status
        ));
        if let Some(r) = &c.reason {
            s.push_str(&format!("  {r}\n"));
        }
        if let Some(p) = &c.certificate {
            s.push_str(&format!("  certificate: {}\n", p.display()));
        }
    }
    if let Some(p) = &a.map {
        s.push_str(&format!("map: {} (informative picture)\n", p.display()));
    }
    s
}
