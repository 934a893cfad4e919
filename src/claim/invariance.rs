//! Claim kind `invariance`: for every parameter p of a tile, f maps the set S into itself
//! (`proofs/invariance.md` for the oscillator's R).
//!
//! Leaves: `o` (no point of S), `b` (every possible branch is valid and, at its image of the
//! box's points in S, every constraint of the domain and of S certainly holds), `r` (a point
//! certainly in S whose image certainly violates one), `x` (undecided).

use super::place::{fails, holds, PlaceEval};
use super::{tile_mid, Claim, CoverRecord, Run, Spec, TileOutcome, TileProver};
use crate::cover::{build, leaf, Boxd, Budget, Decision};
use crate::eval::context::{Extras, Loop};
use crate::eval::scalar::I;
use crate::model::expr::Constraint;
use crate::model::Model;
use serde_json::json;

/// The domain's and the set's constraints.
pub fn set_constraints(model: &Model, set: &str) -> Vec<Constraint> {
    let mut a = model.domain.clone();
    if let Some(s) = model.set(set) {
        a.extend(s.constraints.iter().cloned());
    }
    a
}

/// Compiles a place for the invariance conditions of set `set` (also used by `attraction`).
pub fn place_for(
    model: &Model,
    place: crate::eval::context::Place,
    set: &str,
    locate: bool,
) -> Result<PlaceEval, String> {
    let c = set_constraints(model, set);
    PlaceEval::new(
        model,
        place,
        Loop::Open,
        &Extras {
            assume: c.clone(),
            image: c,
            locate,
            ..Extras::default()
        },
    )
}

/// Whether every possible branch of the box is valid and maps its points of the set into the
/// set; `None` if no branch is possible.
pub fn maps_into(pe: &PlaceEval, vals: &[I]) -> bool {
    match pe.possible(vals) {
        None => false,
        Some(bs) => bs
            .iter()
            .all(|b| pe.valid(vals, b) && b.image_constraints.iter().all(|c| holds(vals, c))),
    }
}

/// The first image constraint that is not proved, for reports.
fn failing(pe: &PlaceEval, vals: &[I]) -> String {
    for b in pe.possible(vals).unwrap_or_default() {
        for (i, c) in b.image_constraints.iter().enumerate() {
            if !holds(vals, c) {
                let (l, r) = (vals[c.lhs as usize], vals[c.rhs as usize]);
                return format!("image constraint {} of branch {} not proved: [{:.6e}, {:.6e}] vs [{:.6e}, {:.6e}]", i + 1, b.index, l.inf(), l.sup(), r.inf(), r.sup());
            }
        }
        if !pe.valid(vals, b) {
            return "a requires condition is not proved".into();
        }
    }
    "no branch applies".into()
}

/// A compiled `invariance` claim.
pub struct Prover {
    places: Vec<PlaceEval>,
}

impl Prover {
    /// Compiles the claim.
    pub fn new(model: &Model, claim: &Claim) -> Result<Self, String> {
        let Spec::Invariance { set, places } = &claim.spec else {
            return Err("not an invariance claim".into());
        };
        Ok(Prover {
            places: places
                .iter()
                .map(|&p| place_for(model, p, set, false))
                .collect::<Result<_, _>>()?,
        })
    }

    fn decide(&self, k: usize, bx: &Boxd, depth: u32, tile: &Boxd) -> Decision {
        let pe = &self.places[k];
        let vals = pe.eval(bx, tile, None, true);
        if pe.outside(&vals) {
            return Decision::Leaf(leaf::OUTSIDE);
        }
        if maps_into(pe, &vals) {
            return Decision::Leaf(leaf::BOUND);
        }
        if depth == u32::MAX {
            return match witness(pe, bx, tile) {
                Some(w) => Decision::Refuted(w),
                None => Decision::Undecided(failing(pe, &vals)),
            };
        }
        Decision::Split(bx.widest())
    }
}

/// A point certainly in the set (no narrowing) with an image certainly outside it.
pub fn witness(pe: &PlaceEval, bx: &Boxd, tile: &Boxd) -> Option<serde_json::Value> {
    let x = bx.centre();
    let p = tile_mid(tile);
    let vals = pe.eval_point(&x, &p, None);
    let inside = pe.in_set(&vals);
    let bs = pe.possible(&vals)?;
    let branch_certain = bs.len() == 1 && bs[0].guard.iter().all(|g| holds(&vals, g));
    let escapes = bs
        .iter()
        .all(|b| pe.valid(&vals, b) && b.image_constraints.iter().any(|c| fails(&vals, c)));
    (inside && branch_certain && escapes).then(|| json!({"point": x, "parameters": p}))
}

impl TileProver for Prover {
    fn prove(&self, run: &Run<'_>, tile: &Boxd) -> TileOutcome {
        let budget = Budget {
            max_depth: run.limits.max_depth,
            max_leaves: run.limits.max_boxes,
        };
        let covers = (0..self.places.len())
            .map(|k| {
                let pe = &self.places[k];
                let root = super::place_root(run.model, pe.ctx.place);
                CoverRecord {
                    place: pe.name.clone(),
                    tree: build(
                        &|bx: &Boxd, depth: u32| self.decide(k, bx, depth, tile),
                        root,
                        budget,
                        None,
                    ),
                    ranks: None,
                }
            })
            .collect();
        TileOutcome::from_covers(covers, None)
    }
}
