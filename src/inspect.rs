//! `impactcert inspect CERTIFICATE`: what a certificate claims, which claims failed, and where:
//! each counterexample box in sampled coordinates (β̄, β̄̇) and in impact coordinates (time to
//! collision τc, table and ball velocity at the impact), with the violated inequality.

use crate::certificate::{Certificate, Counterexample, Status};
use crate::cli::{Format, InspectArgs};
use crate::error::Error;
use crate::interval::{iv, ONE};
use serde_json::json;
use std::fmt::Write;

/// Impact coordinates of a sampled box: (τc, table velocity 1 − τc, ball velocity β̄̇ − τc),
/// enclosed; `None` when the box reaches β̄̇ ≥ 1 (no impact).
pub fn impact_coordinates(b: &[[f64; 2]; 2]) -> Option<[[f64; 2]; 3]> {
    let h = iv(b[0][0], b[0][1]);
    let v = iv(b[1][0], b[1][1]);
    if !(v.sup() < 1.0) {
        return None;
    }
    let tau = h / (ONE - v);
    let table = ONE - tau;
    let ball = v - tau;
    Some([tau, table, ball].map(|x| [x.inf(), x.sup()]))
}

fn plain(b: &[[crate::certificate::ExtF64; 2]; 2]) -> [[f64; 2]; 2] {
    [[b[0][0].0, b[0][1].0], [b[1][0].0, b[1][1].0]]
}

fn describe(c: &Counterexample) -> String {
    let b = plain(&c.box_sampled);
    let mut s = format!(
        "    α ∈ [{}, {}], {} chart path {}\n      sampled: β̄ ∈ [{:.6}, {:.6}], β̄̇ ∈ [{:.6}, {:.6}]\n",
        c.alpha[0], c.alpha[1], c.chart, c.path, b[0][0], b[0][1], b[1][0], b[1][1]
    );
    if let Some([tau, table, ball]) = impact_coordinates(&b) {
        let _ = writeln!(
            s,
            "      impact:  τc ∈ [{:.6}, {:.6}], table velocity ∈ [{:.6}, {:.6}], ball velocity ∈ [{:.6}, {:.6}]",
            tau[0], tau[1], table[0], table[1], ball[0], ball[1]
        );
    }
    let _ = writeln!(
        s,
        "      {} fails: lhs ∈ [{:.6e}, {:.6e}], rhs ∈ [{:.6e}, {:.6e}]",
        c.violation.inequality,
        c.violation.lhs[0].0,
        c.violation.lhs[1].0,
        c.violation.rhs[0].0,
        c.violation.rhs[1].0
    );
    if let Some(w) = &c.witness {
        let _ = writeln!(
            s,
            "      certified counterexample at α = {}, point {:?}: {} is [{:.6e}, {:.6e}] vs [{:.6e}, {:.6e}]",
            w.alpha,
            w.point,
            w.violation.inequality,
            w.violation.lhs[0].0,
            w.violation.lhs[1].0,
            w.violation.rhs[0].0,
            w.violation.rhs[1].0
        );
    }
    s
}

/// The text report of a certificate.
pub fn text(cert: &Certificate) -> String {
    let mut s = format!(
        "{} certificate (format {}), α ∈ [{}, {}], written by {}\n",
        cert.model.name,
        cert.format_version,
        cert.alpha_range[0],
        cert.alpha_range[1],
        cert.generator
    );
    for c in &cert.claims {
        let boxes: u64 = c
            .tiles
            .iter()
            .flat_map(|t| &t.covers)
            .map(|cv| cv.leaves)
            .sum();
        let _ = writeln!(
            s,
            "  {} {}: {} tiles, {} boxes, certified α: {:?}",
            c.name,
            match c.status {
                Status::Certified => "certified",
                Status::Failed => "FAILED",
            },
            c.tiles.len(),
            boxes,
            c.alpha_certified
        );
        for t in c.tiles.iter().filter(|t| t.status == Status::Failed) {
            let _ = writeln!(
                s,
                "   failed tile α ∈ [{}, {}]: {} unproved boxes",
                t.alpha[0], t.alpha[1], t.failed_leaves
            );
            for f in &t.tile_failures {
                let _ = writeln!(s, "    tile inequality {} fails", f.inequality);
            }
            for cx in &t.counterexamples {
                s.push_str(&describe(cx));
            }
        }
    }
    s
}

/// Runs `inspect`: exit 0 if every claim is certified, 1 otherwise.
pub fn run(args: &InspectArgs) -> Result<i32, Error> {
    let cert = Certificate::read(&args.certificate)?;
    if let Some(plot) = &args.plot {
        return Err(Error::input(format!(
            "--plot {}: plotting is not available in this build",
            plot.display()
        )));
    }
    match args.format {
        Format::Text => print!("{}", text(&cert)),
        Format::Json => {
            let doc = json!({
                "model": cert.model.name,
                "alpha_range": cert.alpha_range,
                "claims": cert.claims.iter().map(|c| json!({
                    "name": c.name,
                    "status": c.status,
                    "alpha_certified": c.alpha_certified,
                    "counterexamples": c.tiles.iter().flat_map(|t| &t.counterexamples).collect::<Vec<_>>(),
                })).collect::<Vec<_>>(),
            });
            println!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
        }
    }
    let ok = cert.claims.iter().all(|c| c.status == Status::Certified);
    Ok(if ok { 0 } else { 1 })
}
