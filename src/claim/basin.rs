//! Claim kind `basin`: for every parameter p of a tile, every orbit of f from the part
//! K₀(p) = S_{R₀}(p) ∩ D of the ellipsoid S_R(p) = {x : ‖Lᵀ(x − c(p))‖₂ ≤ R} enters the
//! contracting ellipsoid E(p) of a contraction claim (its centre c(p), its branch b) within N
//! returns, each of them in b with b's conditions met (for the puck: every flight in the plane),
//! and then converges to c(p) (`proofs/basin.md`).
//!
//! **Proof.** The tile re-proves E(p) (the contraction cover) and then N shells: for radii
//! R₀, R₁, …, R_N, the cover of shell k proves f(Kₖ) ⊆ Kₖ₊₁ (Kₖ = S_{Rₖ} ∩ D) by the mean-value
//! rule of `ellipsoid-invariance` with the image bound Rₖ₊₁ in place of Rₖ: every leaf is `o` or
//! `c` with b the only branch, b valid, the domain at the image, and the mean-value enclosure of
//! the image's coordinates in the ball of radius Rₖ₊₁. Last, ‖L_Eᵀ T‖₂ · R_N ≤ r_E (T ⊇ L⁻ᵀ) gives
//! S_{R_N} ⊆ E: for x ∈ K₀, f^N(x) ∈ K_N ⊆ E ∩ D, where f contracts to c.
//!
//! The prover takes E from the contraction claim's search, the shape L as `ellipsoid-invariance`
//! chooses it (the `widest` of the contraction claim), R_N the largest radius of the inclusion,
//! and grows shells outward, Rₖ = Rₖ₊₁/0.9, until one is not proved (within an attempt's budget, or
//! with a box of its cover that no subdivision proves).

use super::ellipsoid::{Contraction, Data, Radius, TileSetup};
use super::{Claim, Run, TileOutcome, TileProver};
use crate::cover::Boxd;
use crate::eval::scalar::I;
use crate::linalg;
use crate::model::Model;
use serde_json::json;

/// The ratio Rₖ₊₁/Rₖ of consecutive shells.
const SHRINK: f64 = 0.9;

/// The most shells a basin may have.
const MAX_SHELLS: usize = 64;

fn pt(x: f64) -> I {
    I::try_from((x, x)).unwrap_or(I::EMPTY)
}

/// A compiled `basin` claim: the contraction claim's ellipsoid, and its centre and branch
/// under the `ellipsoid-invariance` rule for the shells.
pub struct Prover {
    e: Contraction,
    shells: Contraction,
}

impl Prover {
    /// Compiles the claim; `into` is the contraction claim it enters.
    pub fn new(model: &Model, into: &Claim, claims: &[Claim]) -> Result<Self, String> {
        let mut shells = Contraction::new(model, into, claims)?;
        shells.contracts = false;
        Ok(Prover {
            e: Contraction::new(model, into, claims)?,
            shells,
        })
    }

    /// The largest radius ρ (rounded down) with S_ρ ⊆ E for the shape `ls`: ρ = r_E/m with
    /// ‖L_Eᵀ T‖₂ < m proved.
    fn inclusion(&self, e: &Data, ls: &[Vec<f64>]) -> Option<f64> {
        let s = Data::new(ls.to_vec(), 1.0, 0.0);
        let m = linalg::mul(e.factors().0, s.factors().1);
        let bound = linalg::norm2_estimate(&linalg::mid(&m)) * (1.0 + 1e-6);
        (bound > 0.0 && linalg::norm_below(&m, bound)).then(|| (pt(e.radius) / pt(bound)).inf())
    }
}

impl TileProver for Prover {
    fn prove(&self, run: &Run<'_>, tile: &Boxd) -> TileOutcome {
        let TileSetup {
            gain,
            budget,
            fixed_point,
        } = match self.e.tile_setup(run, tile) {
            Ok(s) => s,
            Err(undecided) => return *undecided,
        };
        let Some((e, ecover)) = self
            .e
            .search(run.searches, tile, gain, budget, Radius::Largest)
        else {
            return TileOutcome::undecided(
                "no contracting ellipsoid was proved on the tile",
                self.e.contracting_somewhere(tile, gain),
            );
        };
        let Some((ls, _)) = self.shells.shape(tile, gain) else {
            return TileOutcome::undecided(
                "no shape P in which the Jacobian at the centre contracts (floating point)",
                false,
            );
        };
        let Some(rho) = self.inclusion(&e, &ls) else {
            return TileOutcome::undecided(
                "the inclusion of the innermost shell in the contracting ellipsoid is not proved",
                false,
            );
        };
        // Shells grow outward from ρ, each mapped into the one inside it, until one is not
        // proved within an attempt's budget (or has a box no subdivision proves).
        let trial = Contraction::trial(budget);
        let (mut radii, mut covers) = (vec![rho], Vec::new());
        let mut stopped = format!("{MAX_SHELLS} shells, the most a basin has");
        while covers.len() < MAX_SHELLS {
            let inner = radii[radii.len() - 1];
            let r = inner / SHRINK;
            // Each shell is the one inside it scaled by 1/SHRINK, its target too: its cover
            // repeats that one's splits.
            let shell = Data::shell(ls.clone(), r, inner, 0.0);
            let mut c = self.shells.cover(&shell, tile, gain, trial, covers.last());
            if !c.tree.proved() {
                let (limit, why) = c.tree.why_open().unwrap_or((None, "no reason"));
                let n = trial.max_leaves;
                stopped = match limit {
                    Some(_) => format!("the shell of radius {r:.3e} is not proved mapped into radius {inner:.3e} within an attempt's {n} boxes (a quarter of max-boxes): {why}"),
                    None => format!("the shell of radius {r:.3e} is not proved mapped into radius {inner:.3e}: a box of its cover cannot be proved however far it is split ({why})"),
                };
                break;
            }
            c.place = "shell".into();
            radii.push(r);
            covers.push(c);
        }
        if covers.is_empty() {
            return TileOutcome::undecided(stopped, true);
        }
        radii.reverse();
        covers.reverse();
        covers.insert(0, ecover);
        let basin = Data::new(ls.clone(), radii[0], 0.0);
        let mut into = e.to_json(true);
        into["gain"] = json!(gain);
        if let Some(f) = fixed_point {
            into["fixed_point"] = f;
        }
        let data = json!({
            "L": ls,
            "radii": radii,
            "returns": radii.len() - 1,
            "half_widths": self.shells.half_widths(&basin, tile, gain),
            "into": into,
        });
        let mut outcome = TileOutcome::from_covers(covers, Some(data));
        outcome.notes = json!({"basin_stopped_by": stopped});
        outcome
    }
}
