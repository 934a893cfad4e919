//! Claim kind `stable`: for every parameter p of a tile, the Jacobian J of f at the fixed point
//! of a fixed-point claim has spectral radius < λ ≤ 1, so the fixed point is locally
//! asymptotically stable.
//!
//! **Proof (Stein).** With P = LLᵀ (L lower triangular, positive diagonal: P ≻ 0) and
//! ‖LᵀJL⁻ᵀ‖₂ < λ for every J in the interval enclosure (tested as λ²I − MᵀM ≻ 0 for the interval
//! matrix M = Lᵀ·J·T, T ⊇ L⁻ᵀ; equivalent to λ²P − JᵀPJ ≻ 0, but its enclosure is far tighter
//! when P is ill-conditioned), ‖Jv‖_P < λ‖v‖_P for v ≠ 0, so every eigenvalue μ of J (complex
//! eigenvector v, Hermitian form of P) has |μ| < λ. J encloses D_x f at the exact equilibrium over the tile (an exact identity
//! makes it a fixed point), or over a Krawczyk box that contains the unique fixed point
//! (re-proved in the tile).
//!
//! **Refutation.** p(μ) = det(μI − J) is monic of degree n. If det(I − J) = p(1) < 0 for every J,
//! p has a real root > 1; if det(I + J) = (−1)ⁿ p(−1) < 0, a real root < −1. Either way the fixed
//! point has an eigenvalue outside the closed unit disk and is not stable (for every p of the tile).

use super::orbit::FixedPointProver;
use super::place::PlaceEval;
use super::{Claim, FixedPoint, Run, Spec, Status, TileOutcome, TileProver};
use crate::cover::Boxd;
use crate::eval::context::{compile_function, Extras, Loop, Place};
use crate::eval::program::{Program, Slot};
use crate::eval::scalar::I;
use crate::linalg;
use crate::model::Model;
use serde_json::{json, Value};

/// Where the fixed point is.
enum At {
    /// The equilibrium: x*(p), u*(p).
    Equilibrium((Program, Vec<Slot>)),
    /// A Krawczyk box.
    Krawczyk(Box<FixedPointProver>),
}

/// A compiled `stable` claim.
pub struct Prover {
    place: PlaceEval,
    at: At,
    n: usize,
    closed: bool,
    branch: usize,
}

/// x*(p) and u*(p) as one function of the parameters.
pub fn equilibrium_function(model: &Model) -> Result<(Program, Vec<Slot>), String> {
    let eq = model
        .equilibrium
        .as_ref()
        .ok_or("the model has no equilibrium")?;
    let params = model.parameter_names();
    let mut exprs = eq.state.clone();
    exprs.extend(eq.input.iter().cloned());
    compile_function(model, &params, &[], &exprs).map_err(|e| e.0)
}

impl Prover {
    /// Compiles the claim.
    pub fn new(model: &Model, claim: &Claim, claims: &[Claim]) -> Result<Self, String> {
        let Spec::Stable {
            fixed_point,
            control,
            ..
        } = &claim.spec
        else {
            return Err("not a stable claim".into());
        };
        let fp = Claim::find(claims, fixed_point).ok_or("no such fixed-point claim")?;
        let (at, branch) = match &fp.spec {
            Spec::FixedPoint(FixedPoint::Exact { state, input }) => {
                let params = model.parameter_names();
                let mut exprs = state.clone();
                exprs.extend(input.iter().cloned());
                (
                    At::Equilibrium(
                        compile_function(model, &params, &[], &exprs).map_err(|e| e.0)?,
                    ),
                    0,
                )
            }
            Spec::FixedPoint(FixedPoint::Krawczyk { branch, .. }) => {
                let bi = model
                    .branches
                    .iter()
                    .position(|b| &b.name == branch)
                    .ok_or("no such branch")?;
                (
                    At::Krawczyk(Box::new(FixedPointProver::new(model, fp)?)),
                    bi,
                )
            }
            _ => return Err("not a fixed-point claim".into()),
        };
        Ok(Prover {
            place: PlaceEval::new(model, Place::State, *control, &Extras::default())?,
            at,
            n: model.state.len(),
            closed: *control == Loop::Closed,
            branch,
        })
    }

    /// J over the tile, and the fixed point's data (Krawczyk) if any.
    fn jacobian(&self, run: &Run<'_>, tile: &Boxd) -> Option<(linalg::IMat, Value)> {
        let gain = if self.closed {
            run.gain.as_deref()
        } else {
            None
        };
        let (x, u, fp_data) = match &self.at {
            At::Equilibrium((p, s)) => {
                let v = p.eval(&tile.sides(), &[]);
                let all: Vec<I> = s.iter().map(|k| v[*k as usize]).collect();
                (all[..self.n].to_vec(), all[self.n..].to_vec(), Value::Null)
            }
            At::Krawczyk(fp) => {
                let (data, x) = fp.krawczyk(run, tile)?;
                (x, Vec::new(), data)
            }
        };
        let u = if self.closed { Vec::new() } else { u };
        let vals = self.place.eval_dual(&x, tile, gain, &u);
        let b = self
            .place
            .ctx
            .branches
            .iter()
            .find(|b| b.index == self.branch)?;
        let j: linalg::IMat = b
            .image
            .iter()
            .map(|s| (0..self.n).map(|c| vals[*s as usize].d[c]).collect())
            .collect();
        Some((j, fp_data))
    }
}

impl TileProver for Prover {
    fn prove(&self, run: &Run<'_>, tile: &Boxd) -> TileOutcome {
        let Some((j, fp)) = self.jacobian(run, tile) else {
            return TileOutcome::undecided("the fixed point was not proved on the tile", true);
        };
        let gain = if self.closed { run.gain.clone() } else { None };
        let jm = linalg::mid(&j);
        let refute = |o: &str| {
            let mut out = TileOutcome::undecided("", false);
            out.status = Status::Refuted;
            out.refutation = Some(json!({"spectrum": o}));
            out.data = Some(json!({"fixed_point": fp, "gain": gain}));
            out
        };
        for (sign, name) in [(-1.0, "det(I - J) < 0"), (1.0, "det(I + J) < 0")] {
            let d = linalg::det(&linalg::identity_plus(&j, sign));
            if !d.is_empty() && d.sup() < 0.0 {
                return refute(name);
            }
        }
        if jm.iter().flatten().all(|x| x.is_finite()) && linalg::spectral_radius(&jm) < 1.0 {
            if let Some((p, lam0)) = linalg::contracting_shape(&jm) {
                let lambda = (lam0 + 0.5 * (1.0 - lam0)).min(1.0);
                let l = linalg::cholesky_factor(&p).unwrap_or_default();
                let (lt, t) = linalg::shape_factors(&l);
                if !l.is_empty() && linalg::contracts_in(&lt, &t, &j, lambda) {
                    let mut o = TileOutcome::from_covers(
                        Vec::new(),
                        Some(json!({"L": l, "lambda": lambda, "gain": gain, "fixed_point": fp})),
                    );
                    o.status = Status::Certified;
                    o.split_may_help = false;
                    return o;
                }
            }
        }
        TileOutcome::undecided(
            "neither ρ(J) < 1 (Stein) nor an eigenvalue outside the unit disk was proved",
            true,
        )
    }
}
