//! The search for the largest certified radius r of the containment claim: floating-point
//! sampling of ∂S_r rejects radii that certainly fail (cheaply, without a proof), the remaining
//! radii are proved or not by `containment::prove_radius`, and a bracket r_ok < r_fail is
//! narrowed by bisection on log r. Only r_ok carries a proof; r_fail is informative.

use super::containment::{self, RadiusProof, Setup};
use super::dual::Dual;
use super::model;
use nalgebra::{Matrix4, SymmetricEigen};

/// How a radius failed.
#[derive(Clone, Debug, PartialEq)]
pub enum RadiusFailure {
    /// A floating-point sample on ∂S_r violates a condition (no proof, only a reason to stop).
    Sampled {
        /// The offset y = w − w* of the sample.
        y: [f64; 4],
        /// The condition.
        condition: &'static str,
    },
    /// The subdivision proof failed (set-level condition or boxes left).
    Unproved {
        /// The first failed condition.
        condition: String,
        /// Number of failed leaves.
        failed_leaves: usize,
        /// The first failed boxes (η coordinates) with their violations, at most 16.
        boxes: Vec<(crate::boxes::BoxN<4>, crate::subdivision::Violation)>,
    },
}

impl RadiusFailure {
    /// A one-line description.
    pub fn describe(&self) -> String {
        match self {
            RadiusFailure::Sampled { y, condition } => {
                format!("{condition} fails at the floating-point sample w* + {y:?}")
            }
            RadiusFailure::Unproved {
                condition,
                failed_leaves,
                ..
            } => format!(
                "{condition} not proved ({})",
                crate::display::count(*failed_leaves as u64, "box", "boxes")
            ),
        }
    }

    /// The description for the text report: the sample rounded for reading.
    pub fn describe_text(&self) -> String {
        match self {
            RadiusFailure::Sampled { y, condition } => format!(
                "{condition} fails at the floating-point sample w* + ({})",
                y.iter()
                    .map(|&v| if v == 0.0 {
                        "0".into()
                    } else {
                        format!("{v:.4e}")
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            RadiusFailure::Unproved {
                condition,
                failed_leaves,
                ..
            } => format!(
                "{condition} not proved on {}",
                crate::display::count(*failed_leaves as u64, "box", "boxes")
            ),
        }
    }
}

/// The outcome of the search.
#[derive(Clone, Debug)]
pub struct Search {
    /// The largest radius proved, with its proof.
    pub certified: Option<RadiusProof>,
    /// The smallest radius tried that failed, and why.
    pub failed: Option<(f64, RadiusFailure)>,
    /// Radii tried, in order, with whether they were certified.
    pub tried: Vec<(f64, bool)>,
}

/// Deterministic unit directions in R⁴: ±eᵢ, (±eᵢ ± eⱼ)/√2 and 64 quasi-random ones.
fn directions() -> Vec<[f64; 4]> {
    let mut out = Vec::new();
    for i in 0..4 {
        for s in [1.0, -1.0] {
            let mut v = [0.0; 4];
            v[i] = s;
            out.push(v);
        }
        for j in i + 1..4 {
            for (a, b) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                let mut v = [0.0; 4];
                v[i] = a * std::f64::consts::FRAC_1_SQRT_2;
                v[j] = b * std::f64::consts::FRAC_1_SQRT_2;
                out.push(v);
            }
        }
    }
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    for _ in 0..64 {
        let mut v = [0.0; 4];
        for x in v.iter_mut() {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            *x = (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
        }
        let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        out.push(v.map(|x| x / n));
    }
    out
}

/// Checks the claim's conditions at one floating-point point (no proof).
fn sample_violation(s: &Setup, y: &[f64; 4]) -> Option<&'static str> {
    let mid = |x: crate::interval::I| x.mid();
    let ws = s.w_star.map(mid);
    let us = s.u_star.map(mid);
    let alpha = mid(s.alpha);
    let yd: [Dual<f64, 4>; 4] = std::array::from_fn(|i| Dual::variable(y[i], i));
    let w: [Dual<f64, 4>; 4] = std::array::from_fn(|i| Dual::constant(ws[i]) + yd[i]);
    let u: [Dual<f64, 4>; 2] = std::array::from_fn(|m| {
        (0..4).fold(Dual::constant(us[m]), |acc, j| {
            acc + Dual::constant(s.k[m][j]) * yd[j]
        })
    });
    let next = model::step(&w, &u, Dual::constant(alpha), Dual::constant(1.0));
    let wv = w.map(|x| x.v);
    let uv = u.map(|x| x.v);
    if wv[0] <= 0.0 {
        return Some("x > 0");
    }
    if uv[0] <= 0.0 {
        return Some("u1 > 0");
    }
    if model::approach_speed(&wv, uv[1]) >= 0.0 {
        return Some("v_perp - u2 < 0");
    }
    let pl = s.plane;
    let inside = |v: f64, r: [f64; 2]| v >= r[0] && v <= r[1];
    let v = model::impact(&wv, uv[1], alpha);
    if !inside(wv[0], pl.x)
        || !inside(wv[1], pl.z)
        || !inside(next[0].v, pl.x)
        || next[1].v < pl.z[0]
        || wv[1] + 0.5 * v[1].max(0.0).powi(2) > pl.z[1]
    {
        return Some("plane");
    }
    let j = Matrix4::from_fn(|i, k| next[i].d[k]);
    let l = Matrix4::from_fn(|i, k| s.l[i][k]);
    let p = l * l.transpose();
    let m = p * (s.lambda * s.lambda) - j.transpose() * p * j;
    let e = SymmetricEigen::new((m + m.transpose()) * 0.5);
    (e.eigenvalues.min() < -1e-12 * m.norm()).then_some("lambda^2 P - J^T P J > 0")
}

/// Rejects a radius when a point of ∂S_r certainly (in floating point) violates a condition.
fn refute_by_sampling(s: &Setup) -> Option<RadiusFailure> {
    let l = Matrix4::from_fn(|i, k| s.l[i][k]);
    let lt_inv = l.transpose().try_inverse()?;
    directions().into_iter().find_map(|d| {
        let y = lt_inv * nalgebra::Vector4::from_column_slice(&d) * s.r;
        let y = [y[0], y[1], y[2], y[3]];
        sample_violation(s, &y).map(|condition| RadiusFailure::Sampled { y, condition })
    })
}

/// Tries one radius.
pub fn attempt(
    base: &Setup,
    r: f64,
    max_leaves: u64,
) -> Result<RadiusProof, Box<(RadiusProof, RadiusFailure)>> {
    let mut s = base.clone();
    s.r = r;
    if let Some(f) = refute_by_sampling(&s) {
        let proof = RadiusProof {
            r,
            tree: None,
            set_failures: vec![],
        };
        return Err(Box::new((proof, f)));
    }
    let proof = containment::prove_radius(&s, max_leaves);
    if proof.certified() {
        Ok(proof)
    } else {
        let condition = proof
            .set_failures
            .first()
            .map(|v| v.inequality.clone())
            .or_else(|| {
                proof
                    .tree
                    .as_ref()
                    .and_then(|t| t.failures.first().map(|f| f.violation.inequality.clone()))
            })
            .unwrap_or_default();
        let failed_leaves = proof.tree.as_ref().map_or(0, |t| t.failed as usize);
        let boxes = proof.tree.as_ref().map_or_else(Vec::new, |t| {
            t.failures
                .iter()
                .take(16)
                .map(|f| (f.bx, f.violation.clone()))
                .collect()
        });
        Err(Box::new((
            proof,
            RadiusFailure::Unproved {
                condition,
                failed_leaves,
                boxes,
            },
        )))
    }
}

/// Searches the largest certified r starting from `r0`: doubling or halving to a bracket, then
/// `steps` bisections of log r.
pub fn search(
    base: &Setup,
    r0: f64,
    steps: u32,
    max_leaves: u64,
    on_attempt: &(dyn Fn() + Sync),
) -> Search {
    let mut tried = Vec::new();
    let mut ok: Option<RadiusProof> = None;
    let mut bad: Option<(f64, RadiusFailure)> = None;
    let mut record = |r: f64,
                      res: Result<RadiusProof, Box<(RadiusProof, RadiusFailure)>>,
                      ok: &mut Option<RadiusProof>,
                      bad: &mut Option<(f64, RadiusFailure)>| {
        tried.push((r, res.is_ok()));
        on_attempt();
        match res {
            Ok(p) => {
                if ok.as_ref().is_none_or(|o| o.r < r) {
                    *ok = Some(p);
                }
                true
            }
            Err(e) => {
                let (_, f) = *e;
                if bad.as_ref().is_none_or(|b| r < b.0) {
                    *bad = Some((r, f));
                }
                false
            }
        }
    };
    let first = attempt(base, r0, max_leaves);
    let mut r = r0;
    if record(r0, first, &mut ok, &mut bad) {
        for _ in 0..12 {
            r *= 2.0;
            if !record(r, attempt(base, r, max_leaves), &mut ok, &mut bad) {
                break;
            }
        }
    } else {
        for _ in 0..30 {
            r /= 2.0;
            if record(r, attempt(base, r, max_leaves), &mut ok, &mut bad) {
                break;
            }
        }
    }
    if let (Some(_), Some(_)) = (&ok, &bad) {
        for _ in 0..steps {
            let (lo, hi) = (
                ok.as_ref().map_or(0.0, |o| o.r),
                bad.as_ref().map_or(0.0, |b| b.0),
            );
            let mid = (lo * hi).sqrt();
            if !(mid > lo && mid < hi) {
                break;
            }
            record(mid, attempt(base, mid, max_leaves), &mut ok, &mut bad);
        }
    }
    Search {
        certified: ok,
        failed: bad,
        tried,
    }
}
