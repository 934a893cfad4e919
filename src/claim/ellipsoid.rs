//! Claim kind `contraction`: for every parameter p of a tile, the part K(p) = E(p) ∩ D of the
//! Lyapunov ellipsoid E(p) = {x : (x − c(p))ᵀP(x − c(p)) ≤ r²} in the domain D, around the fixed
//! point c(p) ∈ D of branch b, lies in a set S and in branch b, and f contracts it:
//! ‖f(x) − f(y)‖_P ≤ λ‖x − y‖_P on K(p) with λ < 1, so f(K(p)) ⊆ K(p) and every orbit in K(p)
//! converges to c(p) (`proofs/contraction.md`).
//!
//! **Proof.** The cover's root contains E(p): it holds c(p) ± r√dᵢ along each axis i, where
//! dᵢP − eᵢeᵢᵀ ≻ 0 (the `extents`), so that zᵢ² ≤ dᵢ zᵀPz ≤ dᵢr² on E(p). Each leaf X meeting K(p) is `c`: on its points in D, b is the only
//! possible branch and is valid, the constraints of S and of b's guard hold, the image is in D,
//! and λ²P − JᵀPJ ≻ 0 for J ⊇ Df (dual numbers), i.e. ‖J‖_P < λ for every Jacobian of f there.
//! D's constraints are affine in the state (a claim identity), so K(p) is convex: for x, y ∈ K(p)
//! the segment between them lies in K(p), and ‖f(x) − f(y)‖_P ≤ λ‖x − y‖_P (mean-value
//! inequality); with f(c) = c (an exact identity of the model), ‖f(x) − c‖_P ≤ λr ≤ r and
//! f(x) ∈ D.
//!
//! The prover chooses P from the discrete Lyapunov equation of the Jacobian at the centre, λ
//! between ‖J‖_P there and 1, and r by bisection as the largest radius its cover proves.

use super::place::{fails, holds, PlaceEval};
use super::{tile_mid, Claim, CoverRecord, Run, Spec, TileOutcome, TileProver};
use crate::cover::{build, leaf, Boxd, Budget, Decision};
use crate::eval::context::{compile_function, Extras, Loop, Place};
use crate::eval::program::{Program, Slot};
use crate::eval::scalar::I;
use crate::linalg::{self, IMat};
use crate::model::Model;
use serde_json::{json, Value};

fn pt(x: f64) -> I {
    I::try_from((x, x)).unwrap_or(I::EMPTY)
}

/// Which radius a search for a contracting ellipsoid proves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Radius {
    /// The largest its covers prove, within 3 %: grown by 8 from the first radius until a cover
    /// fails, then bisected geometrically.
    Largest,
    /// The first radius tried only, tiny next to the centre's size (for a claim that needs
    /// only some certified ellipsoid).
    First,
}

/// An ellipsoid's data.
#[derive(Clone, Debug)]
pub struct Data {
    /// The shape.
    pub p: Vec<Vec<f64>>,
    /// The radius.
    pub radius: f64,
    /// The contraction factor.
    pub lambda: f64,
}

impl Data {
    /// As the certificate records it.
    pub fn to_json(&self) -> Value {
        json!({"P": self.p, "radius": self.radius, "lambda": self.lambda, "extents": Contraction::extents(&self.p)})
    }
}

/// V(x) = Σᵢ Pᵢᵢ zᵢ² + 2 Σ_{i<j} Pᵢⱼ zᵢ zⱼ with z = x − c (the certificate's form).
pub fn quadratic(p: &[Vec<f64>], z: &[I]) -> I {
    let n = z.len();
    let mut v = pt(0.0);
    for i in 0..n {
        v += pt(p[i][i]) * z[i].sqr();
        for j in i + 1..n {
            v += pt(2.0 * p[i][j]) * z[i] * z[j];
        }
    }
    v
}

/// A compiled contraction: the branch's place, the centre as a function of the parameters.
pub struct Contraction {
    /// The state-space place (with the claim's set and the domain, unnarrowed).
    pub place: PlaceEval,
    /// The branch's index among the place's branches.
    pub branch: usize,
    center: (Program, Vec<Slot>),
    /// The model's state dimension.
    pub n: usize,
    /// Closed loop.
    pub closed: bool,
}

impl Contraction {
    /// Compiles a contraction claim.
    pub fn new(model: &Model, claim: &Claim) -> Result<Self, String> {
        let Spec::Contraction {
            center,
            branch,
            inside,
            control,
        } = &claim.spec
        else {
            return Err("not a contraction claim".into());
        };
        // The domain is assumed (narrowing); the set is proved on each box, so it must not be.
        let check = inside
            .as_ref()
            .and_then(|s| model.set(s))
            .map_or(Vec::new(), |s| s.constraints.clone());
        let place = PlaceEval::new(
            model,
            Place::State,
            *control,
            &Extras {
                assume: model.domain.clone(),
                check,
                image: model.domain.clone(),
                ..Extras::default()
            },
        )?;
        let bi = model
            .branches
            .iter()
            .position(|b| &b.name == branch)
            .ok_or("no such branch")?;
        let params = model.parameter_names();
        let c = compile_function(model, &params, &[], center).map_err(|e| e.0)?;
        Ok(Contraction {
            branch: place
                .ctx
                .branches
                .iter()
                .position(|b| b.index == bi)
                .ok_or("no such branch")?,
            place,
            center: c,
            n: model.state.len(),
            closed: *control == Loop::Closed,
        })
    }

    /// c(P): the centre over the tile.
    pub fn center(&self, tile: &Boxd) -> Vec<I> {
        let v = self.center.0.eval(&tile.sides(), &[]);
        self.center.1.iter().map(|s| v[*s as usize]).collect()
    }

    /// V over a box of states, for every centre of the tile.
    pub fn v(&self, d: &Data, x: &[I], c: &[I]) -> I {
        let z: Vec<I> = x.iter().zip(c).map(|(a, b)| *a - *b).collect();
        quadratic(&d.p, &z)
    }

    /// The Jacobian of the branch over a box (its points in the domain), as an interval matrix.
    pub fn jacobian(&self, x: &[I], tile: &Boxd, gain: Option<&[Vec<f64>]>) -> IMat {
        let vals = self.place.eval_dual_narrowed(x, tile, gain);
        let b = &self.place.ctx.branches[self.branch];
        b.image
            .iter()
            .map(|s| (0..self.n).map(|j| vals[*s as usize].d[j]).collect())
            .collect()
    }

    /// The cover's root, which contains every E(p) of the tile: c(P) ± r√dᵢ along each axis,
    /// where dᵢ P − eᵢeᵢᵀ ≻ 0 (so zᵢ² ≤ dᵢ zᵀPz: the ellipsoid's extent along axis i is at most
    /// r√dᵢ). `None` if that is not proved.
    pub fn root(&self, d: &Data, tile: &Boxd) -> Option<Boxd> {
        let c = self.center(tile);
        let ext = Self::extents(&d.p)?;
        let sides: Vec<(f64, f64)> = (0..self.n)
            .map(|i| {
                let h = (pt(d.radius) * pt(ext[i]).sqrt()).sup();
                ((c[i] - pt(h)).inf(), (c[i] + pt(h)).sup())
            })
            .collect();
        sides
            .iter()
            .all(|(a, b)| a.is_finite() && b.is_finite())
            .then(|| Boxd::new(&sides))
    }

    /// Extents dᵢ ≥ (P⁻¹)ᵢᵢ with dᵢ P − eᵢeᵢᵀ proved positive definite.
    pub fn extents(p: &[Vec<f64>]) -> Option<Vec<f64>> {
        let diag = linalg::inverse_diagonal(p)?;
        diag.iter()
            .enumerate()
            .map(|(i, &x)| {
                let di = x * (1.0 + 1e-9) + 1e-300;
                Self::extent_ok(p, i, di).then_some(di)
            })
            .collect()
    }

    /// dᵢ P − eᵢeᵢᵀ ≻ 0.
    pub fn extent_ok(p: &[Vec<f64>], i: usize, di: f64) -> bool {
        let n = p.len();
        let m: IMat = (0..n)
            .map(|r| {
                (0..n)
                    .map(|c| pt(di) * pt(p[r][c]) - pt(if r == i && c == i { 1.0 } else { 0.0 }))
                    .collect()
            })
            .collect();
        linalg::positive_definite(&m)
    }

    /// Decides one box of the contraction cover.
    pub fn decide(
        &self,
        d: &Data,
        bx: &Boxd,
        depth: u32,
        tile: &Boxd,
        gain: Option<&[Vec<f64>]>,
    ) -> Decision {
        let c = self.center(tile);
        let r2 = pt(d.radius) * pt(d.radius);
        if self.v(d, &bx.sides(), &c).inf() > r2.sup() {
            return Decision::Leaf(leaf::OUTSIDE);
        }
        let vals = self.place.eval(bx, tile, gain, true);
        let pe = &self.place;
        if pe
            .ctx
            .narrow
            .iter()
            .any(|n| vals[n.target as usize].is_empty())
            || pe.ctx.domain.iter().any(|c| fails(&vals, c))
        {
            return Decision::Leaf(leaf::OUTSIDE);
        }
        let b = &pe.ctx.branches[self.branch];
        let only = pe
            .ctx
            .branches
            .iter()
            .enumerate()
            .all(|(k, o)| k == self.branch || o.guard.iter().any(|g| fails(&vals, g)));
        let inside = pe
            .ctx
            .check
            .iter()
            .chain(&b.guard)
            .chain(&b.image_constraints)
            .all(|c| holds(&vals, c));
        if only && inside && pe.valid(&vals, b) {
            let j = self.jacobian(&bx.sides(), tile, gain);
            if linalg::positive_definite(&linalg::stein(&linalg::point(&d.p), &j, d.lambda)) {
                return Decision::Leaf(leaf::CONTRACT);
            }
        }
        if depth == u32::MAX {
            return Decision::Undecided(if only && inside {
                "‖Df‖_P ≤ λ not proved on the box".into()
            } else {
                "the box is not proved inside the set and the branch".into()
            });
        }
        Decision::Split(bx.widest())
    }

    /// The cover of the ellipsoid, if its root exists.
    pub fn cover(
        &self,
        d: &Data,
        tile: &Boxd,
        gain: Option<&[Vec<f64>]>,
        budget: Budget,
    ) -> Option<CoverRecord> {
        let root = self.root(d, tile)?;
        let tree = build(
            &|bx: &Boxd, depth: u32| self.decide(d, bx, depth, tile, gain),
            root,
            budget,
        );
        Some(CoverRecord {
            place: "state".into(),
            tree,
            ranks: None,
        })
    }

    /// Chooses P at the tile's centre (floating point: only a choice) and ‖J‖_P there.
    pub fn shape(&self, tile: &Boxd, gain: Option<&[Vec<f64>]>) -> Option<(Vec<Vec<f64>>, f64)> {
        let mid = tile_mid(tile);
        let pb = Boxd::new(&mid.iter().map(|&v| (v, v)).collect::<Vec<_>>());
        let c: Vec<I> = self.center(&pb);
        let j = linalg::mid(&self.jacobian(&c, &pb, gain));
        if j.iter().flatten().any(|x| !x.is_finite()) || linalg::spectral_radius(&j) >= 1.0 {
            return None;
        }
        linalg::contracting_shape(&j)
    }

    /// A proved ellipsoid of the radius asked for (the shape P and λ from the Jacobian at the
    /// centre, a tight λ first and a looser one when the Jacobian varies over the tile).
    pub fn search(
        &self,
        tile: &Boxd,
        gain: Option<&[Vec<f64>]>,
        budget: Budget,
        radius: Radius,
    ) -> Option<(Data, CoverRecord)> {
        let (p, lam0) = self.shape(tile, gain)?;
        [0.25, 0.75]
            .into_iter()
            .find_map(|t| self.search_with(&p, lam0 + t * (1.0 - lam0), tile, gain, budget, radius))
    }

    fn search_with(
        &self,
        p: &[Vec<f64>],
        lambda: f64,
        tile: &Boxd,
        gain: Option<&[Vec<f64>]>,
        budget: Budget,
        radius: Radius,
    ) -> Option<(Data, CoverRecord)> {
        let p = p.to_vec();
        let trial = Self::trial(budget);
        // An attempt may use 8 times the leaves of the last proved cover (at least 256): a
        // failing one is cut short long before the trial budget.
        let attempt = |r: f64, last: Option<&(Data, CoverRecord)>| -> Option<(Data, CoverRecord)> {
            let d = Data {
                p: p.clone(),
                radius: r,
                lambda,
            };
            let used = last.map_or(trial.max_leaves, |(_, c)| 8 * c.tree.leaves.len() as u64);
            let limit = Budget {
                max_leaves: trial.max_leaves.min(used.max(256)),
                ..trial
            };
            let c = self.cover(&d, tile, gain, limit)?;
            c.tree.proved().then_some((d, c))
        };
        // Grow by GROWTH until a cover fails, then bisect geometrically: the radius found is
        // within a factor GROWTH^(1/64) (3 %) of the largest the covers prove.
        const GROWTH: f64 = 8.0;
        let mut r = self.first_radius(&p, tile)?;
        if radius == Radius::First {
            return attempt(r, None);
        }
        let mut best = None;
        let mut fail = None;
        for _ in 0..30 {
            match attempt(r, best.as_ref()) {
                Some(ok) => {
                    best = Some(ok);
                    r *= GROWTH;
                }
                None => {
                    fail = Some(r);
                    break;
                }
            }
        }
        let (mut lo, mut hi) = (best.as_ref()?.0.radius, fail?);
        for _ in 0..6 {
            let m = (lo * hi).sqrt();
            match attempt(m, best.as_ref()) {
                Some(ok) => {
                    lo = m;
                    best = Some(ok);
                }
                None => hi = m,
            }
        }
        best
    }

    /// The budget of one attempted cover: failing attempts are cut short.
    fn trial(budget: Budget) -> Budget {
        Budget {
            max_depth: budget.max_depth.min(24),
            max_leaves: budget.max_leaves.min(1500),
        }
    }

    /// The first radius tried: an ellipsoid tiny next to the centre's size.
    fn first_radius(&self, p: &[Vec<f64>], tile: &Boxd) -> Option<f64> {
        let c = self.center(tile);
        let diag = linalg::inverse_diagonal(p)?;
        let scale = (0..self.n)
            .map(|i| (1.0 + c[i].mag()) / diag[i].max(1e-300).sqrt())
            .fold(f64::INFINITY, f64::min);
        Some(1e-6 * scale)
    }

    /// Why the search proved no ellipsoid: the smallest one tried (with the looser λ), and the
    /// first box its cover left open. For reports only.
    pub fn why_not(&self, tile: &Boxd, gain: Option<&[Vec<f64>]>, budget: Budget) -> String {
        let Some((p, lam0)) = self.shape(tile, gain) else {
            return "no shape P in which the Jacobian at the centre contracts (floating point)"
                .into();
        };
        let lambda = lam0 + 0.75 * (1.0 - lam0);
        let Some(radius) = self.first_radius(&p, tile) else {
            return "the shape P is singular".into();
        };
        let d = Data { p, radius, lambda };
        let what = format!("the smallest ellipsoid tried (radius {radius:.3e}, λ = {lambda:.4})");
        match self.cover(&d, tile, gain, Self::trial(budget)) {
            None => format!("{what} has no root box"),
            Some(c) => match c.tree.open.first() {
                // The attempt's budget is the search's own, not --max-boxes or --max-depth.
                Some(o) => {
                    let why = ["max-boxes: ", "max-depth: "]
                        .iter()
                        .fold(o.reason.as_str(), |r, p| r.strip_prefix(p).unwrap_or(r));
                    format!("{what} is not proved within an attempt's 1500 boxes: {why}")
                }
                None => format!("{what} is proved, but not the tile's conditions (λ < 1, P ≻ 0, the centre in the domain)"),
            },
        }
    }

    /// The tile conditions: 0 ≤ λ < 1, r > 0, P ≻ 0, and the centre in the domain.
    pub fn tile_ok(&self, d: &Data, tile: &Boxd, gain: Option<&[Vec<f64>]>) -> bool {
        let c = self.center(tile);
        let cb = Boxd::new(&c.iter().map(|x| (x.inf(), x.sup())).collect::<Vec<_>>());
        let vals = self.place.eval(&cb, tile, gain, false);
        (0.0..1.0).contains(&d.lambda)
            && d.radius > 0.0
            && linalg::positive_definite(&linalg::point(&d.p))
            && self
                .place
                .ctx
                .domain
                .iter()
                .all(|k| super::place::holds_closed(&vals, k))
    }
}

/// A compiled `contraction` claim.
pub struct Prover {
    c: Contraction,
}

impl Prover {
    /// Compiles the claim.
    pub fn new(model: &Model, claim: &Claim) -> Result<Self, String> {
        Ok(Prover {
            c: Contraction::new(model, claim)?,
        })
    }
}

impl TileProver for Prover {
    fn prove(&self, run: &Run<'_>, tile: &Boxd) -> TileOutcome {
        let gain = if self.c.closed {
            run.gain.as_deref()
        } else {
            None
        };
        let budget = Budget {
            max_depth: run.limits.max_depth,
            max_leaves: run.limits.max_boxes,
        };
        match self.c.search(tile, gain, budget, Radius::Largest) {
            Some((d, cover)) if self.c.tile_ok(&d, tile, gain) => {
                let mut data = d.to_json();
                data["gain"] = json!(gain);
                TileOutcome::from_covers(vec![cover], Some(data))
            }
            _ if !self.c.contracting_somewhere(tile, gain) => TileOutcome::undecided(
                "no proof rule applies: the Jacobian at the centre has spectral radius ≥ 1 at the tile's middle and corners (floating point), so no contracting ellipsoid is sought",
                false,
            ),
            _ => TileOutcome::undecided(
                format!(
                    "no contracting ellipsoid found: {}",
                    self.c.why_not(tile, gain, budget)
                ),
                true,
            ),
        }
    }
}

impl Contraction {
    /// Whether the Jacobian at the centre has spectral radius < 1 (floating point) at the
    /// tile's middle or one of its corners: where it has not, narrower tiles are not tried (a
    /// choice of effort, not a proof).
    pub fn contracting_somewhere(&self, tile: &Boxd, gain: Option<&[Vec<f64>]>) -> bool {
        let dims = tile.dims().min(6);
        let mid = tile_mid(tile);
        let corners = (0..1usize << dims).map(|k| {
            (0..tile.dims())
                .map(|d| {
                    if d >= dims {
                        mid[d]
                    } else if k >> d & 1 == 1 {
                        tile.hi[d]
                    } else {
                        tile.lo[d]
                    }
                })
                .collect::<Vec<f64>>()
        });
        std::iter::once(mid.clone()).chain(corners).any(|p| {
            let pb = Boxd::new(&p.iter().map(|&v| (v, v)).collect::<Vec<_>>());
            let j = linalg::mid(&self.jacobian(&self.center(&pb), &pb, gain));
            j.iter().flatten().all(|x| x.is_finite()) && linalg::spectral_radius(&j) < 1.0
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A box of the ellipsoid's cover where the set R = {dR ≤ 0} does not certainly hold is
    /// never a contraction leaf: the set is proved on the box, not assumed (narrowing dR to
    /// ≤ 0 first would make the test vacuous).
    #[test]
    fn the_set_is_proved_not_assumed() {
        let text = include_str!("../../models/oscillator.toml");
        let m = crate::model::file::read(text).unwrap();
        let claims = Claim::all(&m).unwrap();
        let c = Contraction::new(&m, Claim::find(&claims, "contraction").unwrap()).unwrap();
        let tile = Boxd::new(&[(0.0, 0.0208)]);
        let d = Data {
            p: vec![vec![1.0, 0.0], vec![0.0, 1.0]],
            radius: 100.0,
            lambda: 0.99999,
        };
        // β ∈ [0, 0.04], v ∈ [−2.7, 0.74]: E reaches 3.7 > E_c ≈ 1.04.
        let bx = Boxd::new(&[(-1.7, 0.04), (-2.7, 0.74)]);
        assert!(
            !matches!(c.decide(&d, &bx, u32::MAX, &tile, None), Decision::Leaf(l) if l == leaf::CONTRACT)
        );
    }
}
