//! One proving run: a model, a parameter box and the claims to prove, into a certificate.
//!
//! The model's identities (every form, chart map and root, and each claim's own) are proved
//! exactly first; a model with an identity that does not hold is refused before anything is
//! proved. Then each claim is tiled over the parameter box (`tiling`).

use crate::cert;
use crate::claim::{Claim, Limits, Run, Spec, Status};
use crate::cover::Boxd;
use crate::eval::identity;
use crate::model::Model;
use crate::tiling::{self, TileBudget, Tiling};
use serde_json::{json, Value};
use std::time::Instant;

/// The claims named with those they are stated in terms of (an attraction or basin claim's
/// contraction, a stable claim's or a Krawczyk-centred ellipsoid's fixed point), in the model's
/// order: a certificate carries them
/// so that its claims can be checked.
pub fn with_dependencies(all: &[Claim], names: &[String]) -> Vec<String> {
    let mut want: Vec<&str> = names.iter().map(String::as_str).collect();
    loop {
        let before = want.len();
        for c in all {
            if !want.contains(&c.name.as_str()) {
                continue;
            }
            let dep = match &c.spec {
                Spec::Attraction { into, .. } | Spec::Basin { into, .. } => Some(into.as_str()),
                Spec::Stable { fixed_point, .. } => Some(fixed_point.as_str()),
                Spec::Contraction {
                    center: crate::claim::Center::FixedPoint(f),
                    ..
                } => Some(f.as_str()),
                _ => None,
            };
            if let Some(d) = dep.filter(|d| !want.contains(d)) {
                want.push(d);
            }
        }
        if want.len() == before {
            break;
        }
    }
    all.iter()
        .filter(|c| want.contains(&c.name.as_str()))
        .map(|c| c.name.clone())
        .collect()
}

/// What to prove.
#[derive(Clone, Debug)]
pub struct Request {
    /// The parameter box, one interval per model parameter.
    pub params: Boxd,
    /// The claims, by name (all the model's when empty).
    pub claims: Vec<String>,
    /// Cover budgets.
    pub limits: Limits,
    /// Tiling budgets.
    pub tiles: TileBudget,
    /// A gain for closed-loop claims.
    pub gain: Option<Vec<Vec<f64>>>,
    /// Prove only shard (i, n) of the top tiles.
    pub shard: Option<(usize, usize)>,
}

/// A claim's result.
#[derive(Clone, Debug)]
pub struct ClaimResult {
    /// The claim.
    pub claim: Claim,
    /// Its tiling.
    pub tiling: Tiling,
    /// Wall time.
    pub seconds: f64,
}

impl ClaimResult {
    /// "certified", "refuted" or "undecided".
    pub fn status(&self) -> &'static str {
        cert::claim_status(&self.tiling)
    }

    /// Cover leaves over all tiles.
    pub fn boxes(&self) -> u64 {
        self.tiling
            .tiles
            .iter()
            .flat_map(|t| &t.outcome.covers)
            .map(|c| c.tree.leaves)
            .sum()
    }

    /// Greatest cover depth.
    pub fn max_depth(&self) -> u32 {
        self.tiling
            .tiles
            .iter()
            .flat_map(|t| &t.outcome.covers)
            .map(|c| c.tree.max_depth)
            .max()
            .unwrap_or(0)
    }

    /// The first undecided tile's reason, if any.
    pub fn first_reason(&self) -> Option<String> {
        self.tiling
            .tiles
            .iter()
            .find_map(|t| match &t.outcome.status {
                Status::Undecided(r) => Some(r.clone()),
                _ => None,
            })
    }
}

/// A run's results and certificate.
pub struct Outcome {
    /// Per claim.
    pub results: Vec<ClaimResult>,
    /// The certificate.
    pub certificate: Value,
    /// The identities proved.
    pub identities: Vec<String>,
}

/// The budgets of a request, as its certificate records them.
pub fn budgets(req: &Request) -> Value {
    json!({
        "max_depth": req.limits.max_depth, "max_boxes": req.limits.max_boxes,
        "max_tiles": req.tiles.max_tiles, "max_total_boxes": req.tiles.max_total_boxes,
        "min_tile_width": req.tiles.min_width,
    })
}

/// Proves every identity of a model and of its claims.
pub fn identities(model: &Model, claims: &[Claim]) -> Result<Vec<String>, String> {
    let mut out = identity::prove_model(model)?;
    for c in claims {
        out.extend(c.identities(model)?);
    }
    Ok(out)
}

/// Runs `req` on `model`.
pub fn run(
    model: &Model,
    req: &Request,
    progress: &(dyn Fn(&str, usize, u64, f64) + Sync),
) -> Result<Outcome, String> {
    let all = Claim::all(model).map_err(|e| e.to_string())?;
    let chosen: Vec<&Claim> = if req.claims.is_empty() {
        all.iter().collect()
    } else {
        req.claims
            .iter()
            .map(|n| {
                Claim::find(&all, n).ok_or_else(|| {
                    format!(
                        "the model has no claim '{n}' (it has: {})",
                        all.iter()
                            .map(|c| c.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                })
            })
            .collect::<Result<_, _>>()?
    };
    // Every identity of the model and its claims is proved (a false one refuses the model);
    // the certificate states those of the model and of the claims it carries, which the checker
    // re-proves, and no others.
    let absent: Vec<String> = all
        .iter()
        .filter(|c| chosen.iter().all(|k| k.name != c.name))
        .map(|c| format!("claim {}: ", c.name))
        .collect();
    let mut ids = identities(model, &all)?;
    ids.retain(|s| absent.iter().all(|p| !s.starts_with(p)));
    let searches = crate::claim::ellipsoid::SearchMemo::default();
    let run = Run {
        model,
        claims: &all,
        limits: req.limits,
        gain: req.gain.clone(),
        splittable: false,
        searches: &searches,
    };
    let mut results = Vec::new();
    for claim in chosen {
        let start = Instant::now();
        let prover = claim.prover(model, &all)?;
        let name = claim.name.clone();
        // The claim is named on the progress bar from its start, not only once a level is done.
        progress(&name, 0, 0, 0.0);
        let t = tiling::tile(
            prover.as_ref(),
            &run,
            req.params.clone(),
            req.tiles,
            req.shard,
            &|tiles, boxes, frac| progress(&name, tiles, boxes, frac),
        );
        results.push(ClaimResult {
            claim: claim.clone(),
            tiling: t,
            seconds: start.elapsed().as_secs_f64(),
        });
    }
    let (claims_json, notes): (Vec<Value>, Vec<Value>) = results
        .iter()
        .map(|r| cert::claim_json(model, &r.claim, &r.tiling))
        .unzip();
    let names: Vec<String> = results.iter().map(|r| r.claim.name.clone()).collect();
    let budgets = budgets(req);

    let informative = json!({"note": "nothing in this section is checked", "claims": notes});
    let certificate = cert::certificate(
        model,
        cert::request(&req.params, &names, budgets, req.shard),
        &ids,
        claims_json,
        informative,
    );
    Ok(Outcome {
        results,
        certificate,
        identities: ids,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A claim's certificate carries every claim it rests on, transitively: the planar mirror
    /// law's basin needs its contracting ellipsoid, and that ellipsoid's Krawczyk centre needs
    /// the fixed-point claim (without it the checker rejected the certificate).
    #[test]
    fn dependencies_are_transitive() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/models/mirror-2d.toml"
        ))
        .unwrap();
        let m = crate::model::file::read(&text).unwrap();
        let all = Claim::all(&m).unwrap();
        assert_eq!(
            with_dependencies(&all, &["attraction".to_string()]),
            ["fixed-point", "containment", "attraction"]
        );
        assert_eq!(
            with_dependencies(&all, &["invariance".to_string()]),
            ["fixed-point", "invariance"]
        );
    }
}
