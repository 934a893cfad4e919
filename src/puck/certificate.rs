//! The puck certificate (format version 1, `proofs/puck-certificate-format.md`): one JSON
//! document with the parameters, the settings and the five claims `fixed-point`, `jacobians`,
//! `controllability`, `spectrum`, `containment`, each with its status and the data a checker
//! needs to re-prove it. Objects have sorted keys, numbers are binary64 in shortest round-trip
//! form, intervals are [lo, hi] pairs; nothing depends on timing or threads.

use super::analysis::Analysis;
use super::containment;
use super::controllability::MINOR_COLUMNS;
use super::radius::RadiusFailure;
use crate::boxes::BoxN;
use crate::certificate::{ExtF64, FORMAT_VERSION};
use crate::interval::I;
use crate::subdivision::Violation;
use serde_json::{json, Value};

/// An interval as [lo, hi] (an empty interval as null).
pub fn ivj(x: I) -> Value {
    if x.is_empty() {
        Value::Null
    } else {
        json!([ExtF64(x.inf()), ExtF64(x.sup())])
    }
}

fn imat<const R: usize, const C: usize>(m: &[[I; C]; R]) -> Value {
    Value::Array(
        m.iter()
            .map(|r| Value::Array(r.iter().map(|&x| ivj(x)).collect()))
            .collect(),
    )
}

fn status(ok: bool) -> &'static str {
    if ok {
        "certified"
    } else {
        "failed"
    }
}

fn violation(v: &Violation) -> Value {
    json!({"inequality": v.inequality, "lhs": v.lhs.map(ExtF64), "rhs": v.rhs.map(ExtF64)})
}

fn boxj<const N: usize>(b: &BoxN<N>) -> Value {
    Value::Array(
        (0..N)
            .map(|d| json!([ExtF64(b.lo[d]), ExtF64(b.hi[d])]))
            .collect(),
    )
}

/// The claim names, in certificate order.
pub const CLAIMS: [&str; 5] = [
    "fixed-point",
    "jacobians",
    "controllability",
    "spectrum",
    "containment",
];

/// Builds the certificate document.
pub fn document(a: &Analysis, display_gravity: f64) -> Value {
    let t = a.task;
    let s = &a.settings;
    let fp = &a.fixed_point;
    let fixed_point = json!({
        "name": "fixed-point",
        "statement": "f(w*, u*) = w* (Proposition 3.1) for the u* of u_star_formula: with the derived u* and the spectrum claim's K, the Krawczyk box X of the closed loop f_g(w) = f(w, u* + K(w - w*)) proves that f_g has exactly one fixed point in X and that it is w* (proofs/puck.md section 3); the paper's u* is refuted by the components of f(w*, u*) - w* whose enclosure excludes 0",
        "status": status(fp.certified),
        "u_star_formula": match s.u_star { super::task::UStar::Derived => "derived", super::task::UStar::Paper => "paper" },
        "u_star": fp.u_star.iter().map(|&x| ivj(x)).collect::<Vec<_>>(),
        "residual": fp.residual.iter().map(|&x| ivj(x)).collect::<Vec<_>>(),
        "refuted_components": fp.refuted,
        "krawczyk": fp.krawczyk.as_ref().map(|k| json!({
            "centre": k.centre,
            "box": k.x,
            "preconditioner": k.y,
            "image": k.image.iter().map(|&x| ivj(x)).collect::<Vec<_>>(),
        })),
    });
    let lin = &a.linearization;
    let jacobians = json!({
        "name": "jacobians",
        "statement": "A = D_w f(w*, u*) and B = D_u f(w*, u*) lie in the listed enclosures (forward-mode AD over intervals); the paper's entries listed as discrepancies lie outside them",
        "status": status(lin.a.iter().flatten().chain(lin.b.iter().flatten()).all(|x| !x.is_empty())),
        "a": imat(&lin.a),
        "b": imat(&lin.b),
        "paper_discrepancies": a.jacobian_discrepancies.iter().map(|d| json!({
            "matrix": d.matrix, "row": d.row, "col": d.col, "ad": ivj(d.ad), "paper": ivj(d.paper)
        })).collect::<Vec<_>>(),
    });
    let c = &a.controllability;
    let over_box = c.over_box.as_ref().map(|(p, tr)| {
        json!({
            "parameter_box": {"alpha": [p.lo[0], p.hi[0]], "x": [p.lo[1], p.hi[1]], "h": [p.lo[2], p.hi[2]]},
            "status": status(tr.certified()),
            "root": boxj(&super::controllability::scaled_root(p)),
            "leaves": tr.leaves,
            "max_depth": tr.max_depth,
            "tree": tr.code,
            "failed_leaves": tr.failed,
            "counterexamples": tr.failures.iter().take(16).map(|f| json!({
                "path": f.path, "box": boxj(&f.bx), "violation": violation(&f.violation)
            })).collect::<Vec<_>>(),
        })
    });
    let controllability = json!({
        "name": "controllability",
        "statement": "rank [B, AB, A^2 B, A^3 B] = 4 (Proposition 3.2): det of columns (B, A^2 B) excludes 0 at the point, and on every leaf of the parameter-box cover",
        "status": status(c.certified()),
        "minor_columns": MINOR_COLUMNS,
        "minor": ivj(c.minor),
        "paper_determinant": ivj(c.paper_determinant),
        "paper_determinant_consistent": !super::jacobian::proved_apart(c.minor, c.paper_determinant),
        "paper_b_a2b_wrong": c.paper_matrix_wrong.iter().map(|(i, j, ad, paper)| json!({
            "row": i, "col": j, "ad": ivj(*ad), "paper": ivj(*paper)
        })).collect::<Vec<_>>(),
        "condition_number": c.conditioning.map(|k| json!({
            "kappa": k.kappa, "sigma_max": k.sigma_max, "sigma_min": k.sigma_min,
            "t_max": k.t_max, "t_min": k.t_min, "v_max": k.v_max, "v_min": k.v_min,
        })),
        "over_box": over_box,
    });
    let spectrum = match &a.spectrum {
        Ok(sp) => json!({
            "name": "spectrum",
            "statement": "rho(A + B K) < rho_bar < 1: P > 0 and rho_bar^2 P - (A + BK)^T P (A + BK) > 0 by interval Cholesky",
            "status": status(sp.certified()),
            "poles": s.poles,
            "method": "Kautsky-Nichols-Van Dooren method 0 (complex pairs as real 2 x 2 blocks)",
            "k": sp.k,
            "eigenvector_condition": sp.eigenvector_condition,
            "computed_spectrum": sp.computed.iter().map(|&(re, im)| [re, im]).collect::<Vec<_>>(),
            "rho_bar": sp.bound.as_ref().map(|b| b.rho),
            "p": sp.bound.as_ref().map(|b| b.p),
            "refutation": sp.refuted.map(|(t, v)| json!({"t": t, "char_poly_at_t": ivj(v)})),
        }),
        Err(e) => json!({
            "name": "spectrum", "status": "failed", "poles": s.poles,
            "statement": "rho(A + B K) < 1", "error": e.to_string(),
        }),
    };
    let zd = (2.0 * t.h).sqrt();
    let containment = match &a.containment {
        Some(ct) => {
            let cert = ct.search.certified.as_ref();
            let failed = ct.search.failed.as_ref().map(|(r, f)| {
                let mut v = json!({"r": r, "reason": f.describe()});
                if let RadiusFailure::Unproved { boxes, .. } = f {
                    v["counterexamples"] = Value::Array(
                        boxes
                            .iter()
                            .map(|(b, viol)| json!({"box_eta": boxj(b), "violation": violation(viol)}))
                            .collect(),
                    );
                }
                v
            });
            json!({
                "name": "containment",
                "statement": "every w with |L^T (w - w*)| <= r: contraction |D f_g(w)|_P <= lambda, u1 > 0, approach, x > 0, plane; |f_g(w*) - w*|_P <= (1 - lambda) r; so S_r is invariant and every orbit from it converges to w*",
                "status": status(cert.is_some()),
                "l": ct.l,
                "p_float": ct.p,
                "rho_p": ct.rho_p,
                "q_weights": ct.q_weights,
                "q_search": ct.q_search.iter().map(|(w, v)| json!({"weights": w, "zdot_halfwidth_percent": v})).collect::<Vec<_>>(),
                "lambda": ct.lambda,
                "plane": {"x": s.plane.x, "z": s.plane.z},
                "k": ct.setup.k,
                "r": cert.map(|p| p.r),
                "zdot_halfwidth_percent": cert.map(|p| ct.zdot_halfwidth_percent(p.r)),
                "root": cert.map(|p| boxj(&containment::root(p.r))),
                "leaves": cert.and_then(|p| p.tree.as_ref().map(|t| t.leaves)),
                "max_depth": cert.and_then(|p| p.tree.as_ref().map(|t| t.max_depth)),
                "tree": cert.and_then(|p| p.tree.as_ref().map(|t| t.code.clone())),
                "smallest_failed_radius": failed,
                "radii_tried": ct.search.tried.iter().map(|&(r, ok)| json!([r, ok])).collect::<Vec<_>>(),
            })
        }
        None => json!({
            "name": "containment", "status": "failed",
            "statement": "S_r invariant and contracting",
            "error": "no certified closed-loop spectrum inside the unit disk, so no Lyapunov set",
        }),
    };
    json!({
        "format_version": FORMAT_VERSION,
        "generator": format!("impactcert {}", env!("CARGO_PKG_VERSION")),
        "model": {"name": "puck", "units": "normalized", "gravity": 1.0},
        "display_units": {"gravity": display_gravity},
        "parameters": {"alpha": t.alpha, "x": t.x, "h": t.h},
        "outer_estimate": a.outer.map(|(v, f)| json!({
            "zdot_perturbation": v, "percent": 100.0 * v / zd, "reason": f.as_str(),
            "informative": "floating-point simulation, not a proof",
        })),
        "claims": [fixed_point, jacobians, controllability, spectrum, containment],
    })
}

/// Whether every claim in the document is certified.
pub fn all_certified(doc: &Value) -> bool {
    doc["claims"]
        .as_array()
        .is_some_and(|cs| cs.iter().all(|c| c["status"] == "certified"))
}

/// Canonical bytes: pretty JSON and a trailing newline.
pub fn to_bytes(doc: &Value) -> Vec<u8> {
    let mut v = serde_json::to_vec_pretty(doc).unwrap_or_default();
    v.push(b'\n');
    v
}
