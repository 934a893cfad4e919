//! Claim kind `decrease`: for every parameter p of a tile and every state x of a set S,
//! V(f(x)) − V(x) ≤ B(p), and B(p) < 0 — each return from S loses at least |B(p)| of V
//! (`proofs/energy-loss.md` for the oscillator's energy).
//!
//! Leaves (`proofs/certificate-format.md`, "decrease"): `o` (no point of S), `b` (the interval
//! bound of V' − V over the box's points in S is ≤ inf B), `m` (the peak rule: along one
//! coordinate y, V' − V = M + R with R ≤ 0 on S and M monotone towards at(p), where it equals
//! B — sound by the lemma of `energy-loss.md`; the identities are proved exactly when the
//! model is loaded), `r` (a point of S where V' − V > B provably), `x` (undecided).

use super::place::{holds, holds_closed, PlaceEval};
use super::{tile_mid, Claim, CoverRecord, Run, Spec, Status, TileOutcome, TileProver};
use crate::cover::{build, leaf, Boxd, Budget, Decision};
use crate::eval::context::{compile, compile_function, Extras, Loop, Mode, Obligation, Place};
use crate::eval::dual::Dual;
use crate::eval::identity;
use crate::eval::program::{Program, Slot};
use crate::eval::scalar::I;
use crate::model::expr::{BinOp, Constraint, Expr};
use crate::model::Model;
use serde_json::json;

fn assumptions(model: &Model, set: &str) -> Vec<Constraint> {
    let mut a = model.domain.clone();
    if let Some(s) = model.set(set) {
        a.extend(s.constraints.iter().cloned());
    }
    a
}

fn extras(model: &Model, claim: &Claim) -> Extras {
    let Spec::Decrease {
        set, bound, peak, ..
    } = &claim.spec
    else {
        return Extras::default();
    };
    let mut point = vec![("claim.bound".to_string(), bound.clone())];
    if let Some(p) = peak {
        point.push(("claim.below.remainder".into(), p.below.remainder.clone()));
        point.push(("claim.above.remainder".into(), p.above.remainder.clone()));
        point.push((
            "claim.below".into(),
            Expr::bin(
                BinOp::Add,
                p.below.majorant.clone(),
                p.below.remainder.clone(),
            ),
        ));
        point.push((
            "claim.above".into(),
            Expr::bin(
                BinOp::Add,
                p.above.majorant.clone(),
                p.above.remainder.clone(),
            ),
        ));
    }
    Extras {
        assume: assumptions(model, set),
        point,
        ..Extras::default()
    }
}

/// The peak rule's identities: at each place, V' − V = M + R for both sides; and M(y = at) = B.
pub fn identities(model: &Model, claim: &Claim) -> Result<Vec<String>, String> {
    let Spec::Decrease {
        function: v,
        bound,
        peak: Some(p),
        ..
    } = &claim.spec
    else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    let ex = extras(model, claim);
    for &place in &p.places {
        let mut ctx = compile(model, place, Mode::Identity, Loop::Open, &ex).map_err(|e| e.0)?;
        let branch = &model.branches[ctx.branches[0].index].name;
        let change = ctx
            .program
            .slot(&format!("{branch}.{v}'-{v}"))
            .ok_or_else(|| format!("claim {}: no change of {v}", claim.name))?;
        let name = super::place::place_name(model, place);
        ctx.obligations.clear();
        for (side, ps) in [("below", &p.below), ("above", &p.above)] {
            let (m, r) = (&ps.majorant, &ps.remainder);
            let s = ctx
                .program
                .slot(&format!("claim.{side}"))
                .ok_or("internal: no peak side")?;
            ctx.obligations.push(Obligation {
                what: format!("claim {}: {v}' - {v} = ({m}) + ({r}) at {name}", claim.name),
                a: change,
                b: s,
            });
        }
        out.extend(identity::prove(&ctx)?);
    }
    for side in [&p.below, &p.above] {
        let m = &side.majorant;
        let (prog, slots) = compile_function(
            model,
            &model.parameter_names(),
            &[(p.along.clone(), p.at.clone())],
            &[m.clone(), bound.clone()],
        )
        .map_err(|e| format!("claim {}: {e}", claim.name))?;
        let what = format!(
            "claim {}: ({m}) at {} = {} is {bound}",
            claim.name, p.along, p.at
        );
        if !identity::program_equal(&prog, slots[0], slots[1]) {
            return Err(format!("{what} does not hold identically"));
        }
        out.push(what);
        if let Some(slope) = &side.slope {
            let mut inputs = vec![p.along.clone()];
            inputs.extend(model.parameter_names());
            let (prog, slots) = compile_function(model, &inputs, &[], &[m.clone(), slope.clone()])
                .map_err(|e| format!("claim {}: {e}", claim.name))?;
            let what = format!("claim {}: d/d{} ({m}) = {slope}", claim.name, p.along);
            if !identity::derivative_equal(&prog, 0, slots[0], slots[1]) {
                return Err(format!("{what} does not hold identically"));
            }
            out.push(what);
        }
    }
    Ok(out)
}

fn claim_peak_places(claim: &Claim) -> Vec<Place> {
    match &claim.spec {
        Spec::Decrease { peak: Some(p), .. } => p.places.clone(),
        _ => Vec::new(),
    }
}

struct PeakRule {
    /// at(p) as a function of the parameters.
    at: (Program, Slot),
    /// The majorants and their slope forms as functions of (y, parameters).
    majorants: [(Program, Slot, Option<Slot>); 2],
}

/// A compiled `decrease` claim.
pub struct Prover {
    places: Vec<PlaceEval>,
    change: Vec<String>,
    bound: (Program, Slot),
    peak: Option<(PeakRule, String)>,
    peak_places: Vec<Place>,
}

impl Prover {
    /// Compiles the claim.
    pub fn new(model: &Model, claim: &Claim) -> Result<Self, String> {
        let Spec::Decrease {
            function: v,
            bound,
            places,
            peak,
            ..
        } = &claim.spec
        else {
            return Err("not a decrease claim".into());
        };
        let ex = extras(model, claim);
        let mut pes = Vec::new();
        let mut change = Vec::new();
        for &pl in places {
            let pe = PlaceEval::new(model, pl, Loop::Open, &ex)?;
            let branch = &model.branches[pe.ctx.branches[0].index].name;
            change.push(format!("{branch}.{v}'-{v}"));
            pes.push(pe);
        }
        let ps = model.parameter_names();
        let (bp, bs) =
            compile_function(model, &ps, &[], std::slice::from_ref(bound)).map_err(|e| e.0)?;
        let peak = match peak {
            None => None,
            Some(p) => {
                let (ap, a) = compile_function(model, &ps, &[], std::slice::from_ref(&p.at))
                    .map_err(|e| e.0)?;
                let mut inputs = vec![p.along.clone()];
                inputs.extend(ps.clone());
                let m = |side: &super::PeakSide| -> Result<(Program, Slot, Option<Slot>), String> {
                    let e = &side.majorant;
                    let mut list = vec![e.clone()];
                    list.extend(side.slope.iter().cloned());
                    let (prog, s) = compile_function(model, &inputs, &[], &list)
                        .map_err(|err| format!("the peak rule's majorant {e} must be a function of {} and the parameters: {err}", p.along))?;
                    Ok((prog, s[0], s.get(1).copied()))
                };
                Some((
                    PeakRule {
                        at: (ap, a[0]),
                        majorants: [m(&p.below)?, m(&p.above)?],
                    },
                    p.along.clone(),
                ))
            }
        };
        Ok(Prover {
            places: pes,
            change,
            bound: (bp, bs[0]),
            peak,
            peak_places: claim_peak_places(claim),
        })
    }

    fn peak_holds(&self, pe: &PlaceEval, vals: &[I], bx: &Boxd, tile: &Boxd) -> bool {
        let Some((rule, along)) = &self.peak else {
            return false;
        };
        let Some(d) = pe.coordinate(along) else {
            return false;
        };
        let a = rule.at.0.eval(&tile.sides(), &[])[rule.at.1 as usize];
        if a.is_empty() {
            return false;
        }
        let (l, h) = (bx.lo[d], bx.hi[d]);
        let slope = |k: usize, y: I| -> I {
            let (prog, s, form) = &rule.majorants[k];
            let mut inputs = vec![Dual::variable(y, 0, 1)];
            inputs.extend(tile.sides().into_iter().map(|x| Dual::constant(x, 1)));
            let v = prog.eval(&inputs, &[]);
            let ad = v[*s as usize].d[0];
            match form {
                Some(f) => ad.intersection(v[*f as usize].v),
                None => ad,
            }
        };
        let iv = |a: f64, b: f64| I::try_from((a, b)).unwrap_or(I::EMPTY);
        if l <= a.sup() {
            let s = slope(0, iv(l, a.sup()));
            let r = pe.get(vals, "claim.below.remainder");
            if s.is_empty() || s.inf() < 0.0 || r.is_empty() || r.sup() > 0.0 {
                return false;
            }
        }
        if h >= a.inf() {
            let s = slope(1, iv(a.inf(), h));
            let r = pe.get(vals, "claim.above.remainder");
            if s.is_empty() || s.sup() > 0.0 || r.is_empty() || r.sup() > 0.0 {
                return false;
            }
        }
        true
    }

    fn decide(&self, k: usize, bx: &Boxd, depth: u32, tile: &Boxd, b: I) -> Decision {
        let pe = &self.places[k];
        let vals = pe.eval(bx, tile, None, true);
        if pe.outside(&vals) {
            return Decision::Leaf(leaf::OUTSIDE);
        }
        let change = pe.get(&vals, &self.change[k]);
        let branches = pe.possible(&vals);
        let valid = branches
            .as_ref()
            .is_some_and(|bs| bs.iter().all(|br| pe.valid(&vals, br)));
        if valid && !change.is_empty() && change.sup() <= b.inf() {
            return Decision::Leaf(leaf::BOUND);
        }
        if valid && self.peak_places.contains(&pe.ctx.place) && self.peak_holds(pe, &vals, bx, tile)
        {
            return Decision::Leaf(leaf::PEAK);
        }
        // Where V' − V > B on the whole box, its centre is tried as a witness at once (a
        // witness is proved at its point either way).
        let violated = valid && !change.is_empty() && change.inf() > b.sup();
        if depth == u32::MAX || violated {
            if let Some(w) = self.witness(k, bx, tile) {
                return Decision::Refuted(w);
            }
        }
        if depth == u32::MAX {
            return Decision::Undecided(format!(
                "V' - V <= bound not proved: V' - V in [{:.6e}, {:.6e}], bound in [{:.6e}, {:.6e}]",
                change.inf(),
                change.sup(),
                b.inf(),
                b.sup()
            ));
        }
        Decision::Split(bx.widest())
    }

    /// A point of the box in S at which V' − V > B provably (no narrowing).
    fn witness(&self, k: usize, bx: &Boxd, tile: &Boxd) -> Option<serde_json::Value> {
        let (x, p) = (bx.centre(), tile_mid(tile));
        self.refutes(k, &x, &p)
            .then(|| json!({"point": x, "parameters": p}))
    }

    /// Whether the point x of place k refutes the claim at the parameters p.
    fn refutes(&self, k: usize, x: &[f64], p: &[f64]) -> bool {
        let pe = &self.places[k];
        let vals = pe.eval_point(x, p, None);
        let inside = pe.in_set(&vals);
        let branch = &pe.ctx.branches[0];
        let guard = match pe.ctx.place {
            Place::Chart(_) => branch.guard.iter().all(|g| holds_closed(&vals, g)),
            Place::State => branch.guard.iter().all(|g| holds(&vals, g)),
        };
        let change = pe.get(&vals, &self.change[k]);
        let b = self.bound.0.eval(
            &Boxd::new(&p.iter().map(|&v| (v, v)).collect::<Vec<_>>()).sides(),
            &[],
        )[self.bound.1 as usize];
        inside
            && guard
            && pe.valid(&vals, branch)
            && !change.is_empty()
            && !b.is_empty()
            && change.inf() > b.sup()
    }
}

impl TileProver for Prover {
    fn prove(&self, run: &Run<'_>, tile: &Boxd) -> TileOutcome {
        let b = self.bound.0.eval(&tile.sides(), &[])[self.bound.1 as usize];
        if b.is_empty() {
            return TileOutcome::undecided("the bound is undefined on the tile", true);
        }
        if b.sup() >= 0.0 {
            // B < 0 is part of the claim: refuted where B(p) ≥ 0 provably.
            for p in [tile.lo.clone(), tile.hi.clone(), tile_mid(tile)] {
                let pb = Boxd::new(&p.iter().map(|&v| (v, v)).collect::<Vec<_>>());
                let bp = self.bound.0.eval(&pb.sides(), &[])[self.bound.1 as usize];
                if !bp.is_empty() && bp.inf() >= 0.0 {
                    let mut o = TileOutcome::undecided("", false);
                    o.status = Status::Refuted;
                    o.refutation = Some(json!({"bound": {"parameters": p}}));
                    return o;
                }
            }
            return TileOutcome::undecided("the bound is not certainly negative on the tile", true);
        }
        let budget = Budget {
            max_depth: run.limits.max_depth,
            max_leaves: run.limits.max_boxes,
        };
        let covers = (0..self.places.len())
            .map(|k| {
                let pe = &self.places[k];
                let root = super::place_root(run.model, pe.ctx.place);
                let tree = build(
                    &|bx: &Boxd, depth: u32| self.decide(k, bx, depth, tile, b),
                    root,
                    budget,
                    None,
                );
                CoverRecord {
                    place: pe.name.clone(),
                    tree,
                    ranks: None,
                }
            })
            .collect::<Vec<CoverRecord>>();
        // A choice of effort, not a proof: a refuted tile is split (to find where the claim
        // holds) unless one of its witness points also refutes it at both ends of the tile,
        // where the tile is taken to be false throughout (a claim false on a wide range would
        // otherwise be split to the minimum tile width everywhere).
        let both_ends = covers.iter().enumerate().any(|(k, c)| {
            c.tree
                .open
                .iter()
                .filter_map(|o| o.witness.as_ref())
                .any(|w| {
                    let x: Vec<f64> = w["point"].as_array().map_or(Vec::new(), |a| {
                        a.iter().filter_map(|v| v.as_f64()).collect()
                    });
                    self.refutes(k, &x, &tile.lo) && self.refutes(k, &x, &tile.hi)
                })
        });
        let mut o = TileOutcome::from_covers(covers, None);
        if both_ends {
            o.split_may_help = false;
        }
        o
    }
}

/// sup B(p) over the union of `tiles` (an upper bound of the bound, for reports), or `None`.
pub fn bound_sup(model: &Model, claim: &Claim, tiles: &[Boxd]) -> Option<f64> {
    let Spec::Decrease { bound, .. } = &claim.spec else {
        return None;
    };
    let (p, s) = compile_function(
        model,
        &model.parameter_names(),
        &[],
        std::slice::from_ref(bound),
    )
    .ok()?;
    tiles
        .iter()
        .map(|t| p.eval(&t.sides(), &[])[s[0] as usize])
        .try_fold(f64::NEG_INFINITY, |acc, v| {
            (!v.is_empty()).then(|| acc.max(v.sup()))
        })
}
