//! Claim kind `contraction`: for every parameter p of a tile, the part K(p) = E(p) ∩ D of the
//! Lyapunov ellipsoid E(p) = {x : ‖Lᵀ(x − c(p))‖₂ ≤ r} (P = LLᵀ, L lower triangular) in the
//! domain D, around the fixed point c(p) ∈ D of branch b, lies in a set S and in branch b, and
//! f contracts it: ‖f(x) − f(y)‖_P ≤ λ‖x − y‖_P on K(p) with λ < 1, so f(K(p)) ⊆ K(p) and every
//! orbit in K(p) converges to c(p) (`proofs/contraction.md`).
//!
//! **Proof.** The cover lives in the ellipsoid's coordinates y = Lᵀ(x − c): its root [−r, r]ⁿ
//! holds the ball ‖y‖ ≤ r, which is E(p). A leaf Y with inf ‖Y‖² > r² is outside E; otherwise
//! its states lie in the box X = c(P) + T·Y, T ⊇ L⁻ᵀ (interval back substitution). Each leaf
//! meeting K(p) is `c`: on the points of X in D, b is the only possible branch and is valid,
//! the constraints of S and of b's guard hold, the image is in D, and ‖M‖₂ < λ for
//! M = Lᵀ·J·T ∋ LᵀJ(x)L⁻ᵀ, J ⊇ Df on X (dual numbers): ‖Df(x)‖_P < λ there. D's constraints are
//! affine in the state (a claim identity), so K(p) is convex: for x, y ∈ K(p) the segment
//! between them lies in K(p), and ‖f(x) − f(y)‖_P ≤ λ‖x − y‖_P (mean-value inequality); with
//! f(c) = c (an exact identity of the model), ‖f(x) − c‖_P ≤ λr ≤ r and f(x) ∈ D.
//!
//! **Kind `ellipsoid-invariance`** (f maps K(p) into itself, no factor λ): the `c` rule's last
//! test is replaced by a mean-value form. With ỹ the midpoint of Y and X̃ = c(P) + T·ỹ ⊆ X
//! certainly in D, for x = c + L⁻ᵀy ∈ X ∩ D and x̃ = c + L⁻ᵀỹ the segment [x̃, x] lies in X ∩ D
//! (both convex), so Lᵀ(f(x) − c) = Lᵀ(f(x̃) − c) + LᵀJ̄L⁻ᵀ(y − ỹ) with J̄ an average of Df on it:
//! it lies in Lᵀ(f(X̃) − c) + M·(Y − ỹ), and the rule proves that box's squared norm ≤ r². With
//! the image in D, f(K(p)) ⊆ K(p). Its error is second order in the box size, so it proves
//! much larger ellipsoids than the contraction rule, whose ‖M‖₂ < λ is first order.
//!
//! **Half-widths.** The segment c ± tᵉᵢ lies in E(p) for |t| ≤ hᵢ = r/‖Lᵢ‖ = r/√Pᵢᵢ (row i of
//! L: ‖Lᵀeᵢ‖ = ‖Lᵢ‖); the tile stores a lower bound of each, with the segment proved in D, so
//! K(p) holds it.
//!
//! The prover chooses P from the discrete Lyapunov equation of the Jacobian at the centre, L its
//! Cholesky factor, λ between ‖J‖_P there and 1, and r by bisection as the largest radius its
//! cover proves.

use super::orbit::FixedPointProver;
use super::place::{fails, holds, PlaceEval};
use super::{tile_mid, Center, Claim, CoverRecord, FixedPoint, Run, Spec, TileOutcome, TileProver};
use crate::cover::{build, leaf, Boxd, Budget, Decision, LeafIndex};
use crate::eval::context::{compile_function, Extras, Loop, Place};
use crate::eval::program::{Program, Slot};
use crate::eval::scalar::I;
use crate::linalg::{self, IMat};
use crate::model::Model;
use serde_json::{json, Value};
use std::collections::HashMap;
use std::sync::Mutex;

fn pt(x: f64) -> I {
    I::try_from((x, x)).unwrap_or(I::EMPTY)
}

/// The boxes of a search's first attempted cover (later ones: 2ⁿ⁺² times the last proved
/// cover's).
const FIRST_ATTEMPT: u64 = 1500;

/// Which radius a search for a contracting ellipsoid proves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Radius {
    /// The largest its covers prove, within 4.4 %: doubled from the first radius until a cover
    /// fails, then bisected geometrically (after 80 doublings that all prove, the last).
    Largest,
    /// The first radius tried only, tiny next to the centre's size (for a claim that needs
    /// only some certified ellipsoid).
    First,
}

/// The ellipsoid searches of one run: a claim that rests on another's ellipsoid (`attraction`
/// and `basin` on a `contraction` claim) takes the search that claim made on the same tile,
/// gain and budget instead of repeating it. A search is deterministic, so what is taken is what
/// a new search would find, and the certificate is the same. Each result is taken at most once
/// (then dropped), so the memo holds at most one cover per tile and claim.
#[derive(Default)]
pub struct SearchMemo(Mutex<HashMap<String, Option<(Data, CoverRecord)>>>);

impl SearchMemo {
    fn take(&self, key: &str) -> Option<Option<(Data, CoverRecord)>> {
        self.0.lock().ok()?.remove(key)
    }

    fn keep(&self, key: String, found: Option<(Data, CoverRecord)>) {
        if let Ok(mut m) = self.0.lock() {
            m.insert(key, found);
        }
    }
}

/// An ellipsoid's data: E = {x : ‖Lᵀ(x − c)‖ ≤ r}.
#[derive(Clone, Debug)]
pub struct Data {
    /// The shape's lower-triangular factor L (P = LLᵀ).
    pub l: Vec<Vec<f64>>,
    /// The radius.
    pub radius: f64,
    /// The radius of the ball the image must lie in (`ellipsoid-invariance`: the radius; a
    /// basin's shell: the next shell's).
    pub image_radius: f64,
    /// The contraction factor.
    pub lambda: f64,
    lt: IMat,
    t: IMat,
}

impl Data {
    /// The ellipsoid of factor L, radius r and factor λ.
    pub fn new(l: Vec<Vec<f64>>, radius: f64, lambda: f64) -> Data {
        Data::shell(l, radius, radius, lambda)
    }

    /// The ellipsoid of factor L and radius r whose image must lie in radius `image_radius`.
    pub fn shell(l: Vec<Vec<f64>>, radius: f64, image_radius: f64, lambda: f64) -> Data {
        let (lt, t) = linalg::shape_factors(&l);
        Data {
            l,
            radius,
            image_radius,
            lambda,
            lt,
            t,
        }
    }

    /// As the certificate records it (the half-widths are added for a certified tile; λ only
    /// where f must contract).
    pub fn to_json(&self, contracts: bool) -> Value {
        if contracts {
            json!({"L": self.l, "radius": self.radius, "lambda": self.lambda})
        } else {
            json!({"L": self.l, "radius": self.radius})
        }
    }

    /// y = Lᵀz.
    pub fn coordinates(&self, z: &[I]) -> Vec<I> {
        self.lt
            .iter()
            .map(|row| row.iter().zip(z).fold(pt(0.0), |s, (a, b)| s + *a * *b))
            .collect()
    }

    /// The states c + T·y of ellipsoid coordinates y (T ⊇ L⁻ᵀ).
    pub fn states(&self, c: &[I], y: &[I]) -> Vec<I> {
        self.t
            .iter()
            .zip(c)
            .map(|(row, ci)| row.iter().zip(y).fold(*ci, |s, (a, b)| s + *a * *b))
            .collect()
    }

    /// hᵢ = r/‖Lᵢ‖ (row i of L, i.e. r/√Pᵢᵢ), enclosed: the segment c + [−hᵢ, hᵢ]eᵢ lies in E.
    pub fn half_widths(&self) -> Vec<I> {
        self.l
            .iter()
            .map(|row| pt(self.radius) / row.iter().fold(pt(0.0), |s, x| s + pt(*x).sqr()).sqrt())
            .collect()
    }

    /// The extent of E along each axis, r‖(L⁻ᵀ)ᵢ‖ (row i of T; floating point, for choices).
    pub fn extents(&self) -> Vec<f64> {
        self.t
            .iter()
            .map(|row| self.radius * row.iter().map(|x| x.mid().powi(2)).sum::<f64>().sqrt())
            .collect()
    }

    /// Lᵀ (points) and T ⊇ L⁻ᵀ.
    pub fn factors(&self) -> (&IMat, &IMat) {
        (&self.lt, &self.t)
    }

    /// ‖Lᵀ J L⁻ᵀ‖₂ < λ for every J in the enclosure.
    pub fn contracts(&self, j: &IMat) -> bool {
        linalg::contracts_in(&self.lt, &self.t, j, self.lambda)
    }
}

/// ‖y‖₂², enclosed.
fn norm2(y: &[I]) -> I {
    y.iter().fold(pt(0.0), |s, v| s + v.sqr())
}

/// V = ‖Lᵀz‖² for z = x − c: E = {V ≤ r²}.
pub fn quadratic(d: &Data, z: &[I]) -> I {
    norm2(&d.coordinates(z))
}

/// Where the centre comes from.
enum CenterEval {
    /// c(p) as a function of the parameters (an exact fixed point).
    Exact((Program, Vec<Slot>)),
    /// The Krawczyk box of a fixed-point claim on the tile.
    Krawczyk(Box<FixedPointProver>),
}

/// A compiled contraction: the branch's place, the centre as a function of the parameters.
pub struct Contraction {
    /// The claim's name (with the settings below, what names its searches in a [`SearchMemo`]).
    pub name: String,
    /// The state-space place (with the claim's set and the domain, unnarrowed).
    pub place: PlaceEval,
    /// The branch's index among the place's branches.
    pub branch: usize,
    center: CenterEval,
    /// The model's state dimension.
    pub n: usize,
    /// Closed loop.
    pub closed: bool,
    /// The state variable along which the shape is made widest.
    pub widest: Option<usize>,
    /// Whether f must contract the ellipsoid (kind `contraction`) or only map it into itself
    /// (kind `ellipsoid-invariance`).
    pub contracts: bool,
}

impl Contraction {
    /// Compiles a contraction claim.
    pub fn new(model: &Model, claim: &Claim, claims: &[Claim]) -> Result<Self, String> {
        let Spec::Contraction {
            center,
            branch,
            inside,
            control,
            widest,
            contracts,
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
        let c = match center {
            Center::Exact(c) => CenterEval::Exact(
                compile_function(model, &model.parameter_names(), &[], c).map_err(|e| e.0)?,
            ),
            Center::FixedPoint(f) => {
                let fp = Claim::find(claims, f).ok_or("no such fixed-point claim")?;
                match &fp.spec {
                    Spec::FixedPoint(FixedPoint::Krawczyk {
                        branch: b,
                        control: l,
                        ..
                    }) if b == branch && l == control => {}
                    _ => {
                        return Err(format!(
                            "the fixed-point claim {f} is not of branch {branch} in the same loop"
                        ))
                    }
                }
                CenterEval::Krawczyk(Box::new(FixedPointProver::new(model, fp)?))
            }
        };
        Ok(Contraction {
            name: claim.name.clone(),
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
            widest: *widest,
            contracts: *contracts,
        })
    }

    /// c(P): the centre over the tile (empty intervals where a fixed-point claim's box is not
    /// found).
    pub fn center(&self, tile: &Boxd, gain: Option<&[Vec<f64>]>) -> Vec<I> {
        match &self.center {
            CenterEval::Exact((p, s)) => {
                let v = p.eval(&tile.sides(), &[]);
                s.iter().map(|s| v[*s as usize]).collect()
            }
            CenterEval::Krawczyk(fp) => fp
                .krawczyk_with(gain, tile)
                .map_or(vec![I::EMPTY; self.n], |(_, x)| x),
        }
    }

    /// The Krawczyk data of the centre on the tile (a fixed-point claim's box), or `None` for
    /// an exact centre; `Some(None)` when the box is not found.
    fn center_data(&self, tile: &Boxd, gain: Option<&[Vec<f64>]>) -> Option<Option<Value>> {
        match &self.center {
            CenterEval::Exact(_) => None,
            CenterEval::Krawczyk(fp) => Some(fp.krawczyk_with(gain, tile).map(|(d, _)| d)),
        }
    }

    /// V over a box of states, for every centre of the tile.
    pub fn v(&self, d: &Data, x: &[I], c: &[I]) -> I {
        let z: Vec<I> = x.iter().zip(c).map(|(a, b)| *a - *b).collect();
        quadratic(d, &z)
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

    /// The cover's root in the ellipsoid's coordinates: [−r, r]ⁿ, which holds the ball ‖y‖ ≤ r.
    pub fn root(&self, d: &Data) -> Boxd {
        Boxd::new(&vec![(-d.radius, d.radius); self.n])
    }

    /// Lower bounds of the half-widths hᵢ of E on each axis through the centre over the tile,
    /// each with the segment c + [−hᵢ, hᵢ]eᵢ proved in the domain (0 where it is not).
    pub fn half_widths(&self, d: &Data, tile: &Boxd, gain: Option<&[Vec<f64>]>) -> Vec<f64> {
        let c = self.center(tile, gain);
        d.half_widths()
            .iter()
            .enumerate()
            .map(|(i, h)| {
                let h = h.inf().max(0.0);
                let mut seg = c.clone();
                seg[i] = c[i] + I::try_from((-h, h)).unwrap_or(I::EMPTY);
                let sb = Boxd::of_sides(&seg);
                let vals = self.place.eval(&sb, tile, gain, false);
                let inside = self
                    .place
                    .ctx
                    .domain
                    .iter()
                    .all(|k| super::place::holds_closed(&vals, k));
                if inside && h.is_finite() {
                    h
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Decides one box of the contraction cover; `c` is the centre over the tile.
    pub fn decide(
        &self,
        d: &Data,
        c: &[I],
        bx: &Boxd,
        depth: u32,
        tile: &Boxd,
        gain: Option<&[Vec<f64>]>,
    ) -> Decision {
        let r2 = pt(d.radius) * pt(d.radius);
        let y = bx.sides();
        if norm2(&y).inf() > r2.sup() {
            return Decision::Leaf(leaf::OUTSIDE);
        }
        let x = d.states(c, &y);
        if x.iter()
            .any(|v| v.is_empty() || !v.inf().is_finite() || !v.sup().is_finite())
        {
            return Decision::Split(bx.widest());
        }
        let xb = Boxd::of_sides(&x);
        let Some((_, inside, valid)) = self.set_and_branch(&xb, tile, gain) else {
            return Decision::Leaf(leaf::OUTSIDE);
        };
        if inside && valid {
            let j = self.jacobian(&x, tile, gain);
            let ok = if self.contracts {
                d.contracts(&j)
            } else {
                self.image_in_ellipsoid(d, c, &y, tile, gain, &j)
            };
            if ok {
                return Decision::Leaf(leaf::CONTRACT);
            }
        }
        if let Some(why) = self.hopeless(d, c, &y, tile, gain) {
            return Decision::Hopeless(why);
        }
        if depth == u32::MAX {
            return Decision::Undecided(if inside && self.contracts {
                "‖Df‖_P < λ not proved on the box".into()
            } else if inside {
                "the image is not proved inside the ellipsoid on the box (mean-value form)".into()
            } else {
                "the box is not proved inside the set and the branch".into()
            });
        }
        Decision::Split(bx.widest())
    }

    /// The slot values of the `c` rule on the states X (narrowed by the claim's assumptions),
    /// unless X is certainly outside the domain or a narrowed value is empty (an `o` box); with
    /// whether b is certainly the only branch and X certainly in the set and b's guard (image
    /// constraints included), and whether b's conditions certainly hold.
    fn set_and_branch(
        &self,
        x: &Boxd,
        tile: &Boxd,
        gain: Option<&[Vec<f64>]>,
    ) -> Option<(Vec<I>, bool, bool)> {
        let vals = self.place.eval(x, tile, gain, true);
        let pe = &self.place;
        if pe
            .ctx
            .narrow
            .iter()
            .any(|n| vals[n.target as usize].is_empty())
            || pe.ctx.domain.iter().any(|c| fails(&vals, c))
        {
            return None;
        }
        let b = &pe.ctx.branches[self.branch];
        let only = (pe.ctx.branches.iter().enumerate())
            .all(|(k, o)| k == self.branch || o.guard.iter().any(|g| fails(&vals, g)));
        let mut cons = (pe.ctx.check.iter())
            .chain(&b.guard)
            .chain(&b.image_constraints);
        let inside = only && cons.all(|c| holds(&vals, c));
        let valid = pe.valid(&vals, b);
        Some((vals, inside, valid))
    }

    /// Why no box of the cover that holds the midpoint ỹ of Y can ever be proved, if that can
    /// be seen at ỹ: ỹ is certainly in the open ball ‖y‖ < r (so no such box is outside it),
    /// X̃ = c(P) + T·ỹ is possibly in the domain (so no such box is outside it: a box's
    /// enclosures hold the point's), and at X̃ the `c` rule's tests of the set and the branch,
    /// or its test ‖LᵀJT‖₂ < λ, do not hold, with no empty value among those they read. Each
    /// of these tests is then inclusion-monotone (an empty value is not: a larger box may have
    /// a non-empty one), so it fails on every box containing ỹ, and the cover cannot be proved
    /// however far it is split (mostly because c(P) over the tile is that wide). An impact time
    /// certified on a box but not at the point would break the monotonicity: the search would
    /// then give up a radius it could prove, a smaller result, never a wrong one. The
    /// mean-value form of `ellipsoid-invariance` is not monotone: there only an image certainly
    /// outside the image ellipsoid counts, with X̃ certainly in the domain (f(x̃) ∉ E at every
    /// parameter, for a state x̃ of K). A search's speed depends on this, never a proof: a cover
    /// with a hopeless box is not proved, and is never stored.
    fn hopeless(
        &self,
        d: &Data,
        c: &[I],
        y: &[I],
        tile: &Boxd,
        gain: Option<&[Vec<f64>]>,
    ) -> Option<String> {
        let ym: Vec<I> = y.iter().map(|v| pt(v.mid())).collect();
        let r2 = pt(d.radius) * pt(d.radius);
        let xm = d.states(c, &ym);
        if norm2(&ym).sup() >= r2.inf() || xm.iter().any(|v| !v.is_common_interval()) {
            return None;
        }
        let xb = Boxd::of_sides(&xm);
        let (vals, inside, valid) = self.set_and_branch(&xb, tile, gain)?;
        let (pe, b) = (&self.place, &self.place.ctx.branches[self.branch]);
        // An empty side at the point is no evidence: a box around it may be non-empty there
        // (1/[0, 0] is empty, 1/[−ε, ε] the whole line), so the tests would not be monotone.
        let read = (pe.ctx.branches.iter().flat_map(|o| &o.guard))
            .chain(&pe.ctx.check)
            .chain(&b.image_constraints)
            .chain(&b.requires);
        if read
            .flat_map(|k| [k.lhs, k.rhs])
            .chain(b.image.iter().copied())
            .any(|s| vals[s as usize].is_empty())
        {
            return None;
        }
        if !inside || !valid {
            return Some("its midpoint is not proved inside the set and the branch".into());
        }
        if self.contracts {
            let j = self.jacobian(&xm, tile, gain);
            let void = j.iter().flatten().any(|v| v.is_empty());
            return (!void && !d.contracts(&j))
                .then(|| "‖Df‖_P < λ is not proved at its midpoint".into());
        }
        // The image's test is semantic: X̃ must be certainly in the domain, so that some state
        // of it is in K for every parameter.
        if !pe.ctx.domain.iter().all(|k| holds(&vals, k)) {
            return None;
        }
        let ri2 = pt(d.image_radius) * pt(d.image_radius);
        (norm2(&self.image_coordinates(d, c, &vals)).inf() > ri2.sup())
            .then(|| "the image of its midpoint is outside the ellipsoid".into())
    }

    /// Lᵀ(f(X) − c): the image's ellipsoid coordinates, from the slot values at X.
    fn image_coordinates(&self, d: &Data, c: &[I], vals: &[I]) -> Vec<I> {
        let b = &self.place.ctx.branches[self.branch];
        let fz: Vec<I> = (b.image.iter().zip(c))
            .map(|(s, ci)| vals[*s as usize] - *ci)
            .collect();
        d.coordinates(&fz)
    }

    /// The mean-value rule of `ellipsoid-invariance` on a leaf Y (states X = c + T·Y, J ⊇ Df(X)):
    /// with ỹ the midpoint of Y and X̃ = c + T·ỹ certainly in the domain, every image of X ∩ D
    /// has coordinates in Lᵀ(f(X̃) − c) + (Lᵀ J T)(Y − ỹ), whose squared norm is ≤ r².
    fn image_in_ellipsoid(
        &self,
        d: &Data,
        c: &[I],
        y: &[I],
        tile: &Boxd,
        gain: Option<&[Vec<f64>]>,
        j: &IMat,
    ) -> bool {
        let ym: Vec<I> = y.iter().map(|v| pt(v.mid())).collect();
        let xm = d.states(c, &ym);
        let xb = Boxd::of_sides(&xm);
        let vals = self.place.eval(&xb, tile, gain, false);
        if !self.place.ctx.domain.iter().all(|k| holds(&vals, k)) {
            return false;
        }
        let m = linalg::mul(&d.lt, &linalg::mul(j, &d.t));
        let dy: Vec<I> = y.iter().zip(&ym).map(|(a, b)| *a - *b).collect();
        let image: Vec<I> = self
            .image_coordinates(d, c, &vals)
            .iter()
            .zip(&m)
            .map(|(a, row)| row.iter().zip(&dy).fold(*a, |s, (mk, dk)| s + *mk * *dk))
            .collect();
        let r2 = pt(d.image_radius) * pt(d.image_radius);
        norm2(&image).sup() <= r2.inf()
    }

    /// The cover of the ellipsoid, in its coordinates; with `earlier`, the cover of a smaller
    /// ellipsoid of the same shape, whose splits it repeats (`cover::build`; the root [−r, r]ⁿ
    /// scales with the radius, so the boxes that had to be split there are, roughly scaled,
    /// the ones most likely to need a split here: f is not linear).
    pub fn cover(
        &self,
        d: &Data,
        tile: &Boxd,
        gain: Option<&[Vec<f64>]>,
        budget: Budget,
        earlier: Option<&CoverRecord>,
    ) -> CoverRecord {
        let c = self.center(tile, gain);
        let splits = earlier.and_then(|e| LeafIndex::new(e.tree.root.as_ref()?, &e.tree.code));
        let tree = build(
            &|bx: &Boxd, depth: u32| self.decide(d, &c, bx, depth, tile, gain),
            self.root(d),
            budget,
            splits.as_ref(),
        );
        CoverRecord {
            place: "ellipsoid".into(),
            tree,
            ranks: None,
        }
    }

    /// Chooses the shape at the tile's centre (floating point: only a choice): P, its factor
    /// L, and λ₀ = ‖J‖_P there. Without `widest`, P from `linalg::contracting_shape`; with it,
    /// P solves (J/μ)ᵀP(J/μ) − P = −diag(q), μ = (ρ(J) + 1)/2, with the weights q found by a
    /// coordinate search (a factor 4 on each weight in turn, while the gain is > 5 %, from
    /// qᵢ = 1/(1 + |cᵢ|)²) that maximizes the half-width along that variable: for `contraction`
    /// the one a quick search proves (covers of at most 512 boxes), for `ellipsoid-invariance`
    /// the sampled one (`sampled_radius`; its proof reaches close to it).
    pub fn shape(&self, tile: &Boxd, gain: Option<&[Vec<f64>]>) -> Option<(Vec<Vec<f64>>, f64)> {
        let mid = tile_mid(tile);
        let pb = Boxd::new(&mid.iter().map(|&v| (v, v)).collect::<Vec<_>>());
        let c: Vec<I> = self.center(&pb, gain);
        let j = linalg::mid(&self.jacobian(&c, &pb, gain));
        let rho = linalg::spectral_radius(&j);
        if j.iter().flatten().any(|x| !x.is_finite()) || !(rho < 1.0) {
            return None;
        }
        let Some(w) = self.widest else {
            let (p, lam0) = linalg::contracting_shape(&j)?;
            return Some((linalg::cholesky_factor(&p)?, lam0));
        };
        let mu = (rho + 1.0) / 2.0;
        let scaled: Vec<Vec<f64>> = j
            .iter()
            .map(|r| r.iter().map(|x| x / mu).collect())
            .collect();
        let quick = Budget {
            max_depth: 24,
            max_leaves: 512,
        };
        let candidate = |q: &[f64]| -> Option<(Vec<Vec<f64>>, f64, f64)> {
            let p = linalg::lyapunov(&scaled, q)?;
            let lam0 = linalg::p_norm(&p, &j);
            let l = linalg::cholesky_factor(&p)?;
            if !(lam0 < 1.0) {
                return None;
            }
            let lambda = Self::lambda(lam0, 0);
            let r = if self.contracts {
                self.search_with(&l, lambda, tile, gain, quick, Radius::Largest)
                    .map_or(0.0, |(d, _)| d.radius)
            } else {
                self.sampled_radius(&l, lambda, tile, gain).unwrap_or(0.0)
            };
            let h = Data::new(l.clone(), r, lambda).half_widths()[w].inf();
            Some((l, lam0, h))
        };
        let mut q: Vec<f64> = c.iter().map(|x| 1.0 / (1.0 + x.mag()).powi(2)).collect();
        let mut best = candidate(&q)?;
        let mut improved = true;
        while improved {
            improved = false;
            for i in 0..self.n {
                for f in [4.0, 0.25] {
                    let mut t = q.clone();
                    t[i] *= f;
                    if let Some(c) = candidate(&t).filter(|c| c.2 > best.2 * 1.05) {
                        (q, best, improved) = (t, c, true);
                    }
                }
            }
        }
        Some((best.0, best.1))
    }

    /// The largest radius (within 5 %) at which every sample point r·u of the ellipsoid's
    /// boundary — ±r along the axes of its coordinates and 64 fixed quasi-random directions — is
    /// a leaf of the cover's rule on its own (floating-point quality of a choice; nothing is
    /// proved).
    fn sampled_radius(
        &self,
        l: &[Vec<f64>],
        lambda: f64,
        tile: &Boxd,
        gain: Option<&[Vec<f64>]>,
    ) -> Option<f64> {
        let n = self.n;
        let mut dirs: Vec<Vec<f64>> = (0..2 * n)
            .map(|i| {
                let sign = if i < n { 1.0 } else { -1.0 };
                (0..n)
                    .map(|k| if i % n == k { sign } else { 0.0 })
                    .collect()
            })
            .collect();
        // The additive recurrence of the golden ratio (deterministic directions).
        let mut seed = 0.5f64;
        for _ in 0..64 {
            let u: Vec<f64> = (0..n)
                .map(|_| {
                    seed = (seed + 0.618_033_988_749_894_8).fract();
                    2.0 * seed - 1.0
                })
                .collect();
            let norm = u.iter().map(|x| x * x).sum::<f64>().sqrt();
            dirs.push(u.iter().map(|x| x / norm).collect());
        }
        let c = self.center(tile, gain);
        let ok = |r: f64| {
            let d = Data::new(l.to_vec(), r, lambda);
            dirs.iter().all(|u| {
                let y: Vec<(f64, f64)> = u.iter().map(|x| (r * x, r * x)).collect();
                matches!(
                    self.decide(&d, &c, &Boxd::new(&y), u32::MAX - 1, tile, gain),
                    Decision::Leaf(_)
                )
            })
        };
        let mut lo = self.first_radius(l, tile, gain)?;
        if !ok(lo) {
            return None;
        }
        let mut hi = 2.0 * lo;
        while ok(hi) {
            lo = hi;
            hi *= 2.0;
            if hi > 1e300 {
                return None;
            }
        }
        while hi > 1.05 * lo {
            let m = (lo * hi).sqrt();
            if ok(m) {
                lo = m;
            } else {
                hi = m;
            }
        }
        Some(lo)
    }

    /// The contraction factor tried first (k = 0) and second: 90 % and 97 % of the way from λ₀
    /// to 1.
    fn lambda(lam0: f64, k: usize) -> f64 {
        lam0 + [0.9, 0.97][k] * (1.0 - lam0)
    }

    /// A proved ellipsoid of the radius asked for (the shape P and λ from the Jacobian at the
    /// centre, a tight λ first and a looser one when the Jacobian varies over the tile), or the
    /// run's earlier result of the same search from `memo`.
    pub fn search(
        &self,
        memo: &SearchMemo,
        tile: &Boxd,
        gain: Option<&[Vec<f64>]>,
        budget: Budget,
        radius: Radius,
    ) -> Option<(Data, CoverRecord)> {
        let key = format!(
            "{} {} {:?} {:?} {:?} {:?} {:?} {:?}",
            self.name,
            self.contracts,
            self.widest,
            self.closed,
            tile.sides()
                .iter()
                .map(|s| (s.inf().to_bits(), s.sup().to_bits()))
                .collect::<Vec<_>>(),
            gain.map(|k| k.iter().flatten().map(|g| g.to_bits()).collect::<Vec<_>>()),
            (budget.max_depth, budget.max_leaves),
            radius
        );
        if let Some(earlier) = memo.take(&key) {
            return earlier;
        }
        let found = self.shape(tile, gain).and_then(|(p, lam0)| {
            let tries = if self.contracts { 2 } else { 1 };
            (0..tries).find_map(|k| {
                self.search_with(&p, Self::lambda(lam0, k), tile, gain, budget, radius)
            })
        });
        memo.keep(key, found.clone());
        found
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
        let trial = Self::trial(budget);
        // An attempt may use 2ⁿ⁺² times the leaves of the last proved cover (at least 256; a
        // radius twice as large needs up to 2ⁿ times the boxes of the same size): a failing one
        // is cut short long before the trial budget.
        let grown = 4u64 << self.n.min(16);
        let attempt = |r: f64, last: Option<&(Data, CoverRecord)>| -> Option<(Data, CoverRecord)> {
            let d = Data::new(p.to_vec(), r, lambda);
            let used = last.map_or(FIRST_ATTEMPT, |(_, c)| grown * c.tree.leaves);
            let limit = Budget {
                max_leaves: trial.max_leaves.min(used.max(256)),
                ..trial
            };
            let c = self.cover(&d, tile, gain, limit, last.map(|(_, c)| c));
            c.tree.proved().then_some((d, c))
        };
        // Double until a cover fails, then bisect geometrically four times: the radius found is
        // within a factor 2^(1/16) (4.4 %) of the largest the covers prove.
        const GROWTH: f64 = 2.0;
        let mut r = self.first_radius(p, tile, gain)?;
        if radius == Radius::First {
            return attempt(r, None);
        }
        let mut best = None;
        let mut fail = None;
        for _ in 0..80 {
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
        // Every radius tried proved (a map contracting everywhere): the largest of them.
        let Some(mut hi) = fail else { return best };
        let mut lo = best.as_ref()?.0.radius;
        for _ in 0..4 {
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

    /// The budget of one attempted cover: a quarter of `--max-boxes` (at least the first
    /// attempt's), depth at most 40.
    pub fn trial(budget: Budget) -> Budget {
        Budget {
            max_depth: budget.max_depth.min(40),
            max_leaves: (budget.max_leaves / 4).max(FIRST_ATTEMPT.min(budget.max_leaves)),
        }
    }

    /// The first radius tried: an ellipsoid tiny next to the centre's size.
    fn first_radius(&self, l: &[Vec<f64>], tile: &Boxd, gain: Option<&[Vec<f64>]>) -> Option<f64> {
        let c = self.center(tile, gain);
        let h = Data::new(l.to_vec(), 1.0, 0.0).extents();
        let scale = (0..self.n)
            .map(|i| (1.0 + c[i].mag()) / h[i].max(1e-300))
            .fold(f64::INFINITY, f64::min);
        scale.is_finite().then_some(1e-6 * scale)
    }

    /// Why the search proved no ellipsoid: the smallest one tried (with the looser λ), and the
    /// first box its cover left open. For reports only.
    pub fn why_not(&self, tile: &Boxd, gain: Option<&[Vec<f64>]>, budget: Budget) -> String {
        let Some((p, lam0)) = self.shape(tile, gain) else {
            return "no shape P in which the Jacobian at the centre contracts (floating point)"
                .into();
        };
        let lambda = Self::lambda(lam0, 1);
        let Some(radius) = self.first_radius(&p, tile, gain) else {
            return "the shape P is singular".into();
        };
        let d = Data::new(p, radius, lambda);
        let what = format!("the smallest ellipsoid tried (radius {radius:.3e}, λ = {lambda:.4})");
        // The search's first attempt had this budget (`search_with`).
        let trial = Self::trial(budget);
        let first = Budget {
            max_leaves: trial.max_leaves.min(FIRST_ATTEMPT),
            ..trial
        };
        match self.cover(&d, tile, gain, first, None).tree.why_open() {
            // The attempt's budget is the search's own, not --max-boxes or --max-depth.
            Some((Some(_), why)) => {
                let n = first.max_leaves;
                format!("{what} is not proved within the search's first attempt of {n} boxes (its own budget: no flag raises it; a smaller parameter tile, or another shape or gain, may help): {why}")
            }
            Some((None, why)) => format!("{what} is not proved: a box of its cover cannot be proved however far it is split (a smaller parameter tile, or another shape or gain, may help): {why}"),
            None => format!("{what} is proved, but not the tile's conditions (λ < 1, L triangular with a positive diagonal, the centre in the domain)"),
        }
    }

    /// The tile conditions: 0 ≤ λ < 1, r > 0, L lower triangular with a positive diagonal, and
    /// the centre in the domain.
    pub fn tile_ok(&self, d: &Data, tile: &Boxd, gain: Option<&[Vec<f64>]>) -> bool {
        let c = self.center(tile, gain);
        let cb = Boxd::of_sides(&c);
        let vals = self.place.eval(&cb, tile, gain, false);
        (0.0..1.0).contains(&d.lambda)
            && d.radius > 0.0
            && (0..self.n).all(|i| d.l[i][i] > 0.0 && d.l[i][i + 1..].iter().all(|x| *x == 0.0))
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
    pub fn new(model: &Model, claim: &Claim, claims: &[Claim]) -> Result<Self, String> {
        Ok(Prover {
            c: Contraction::new(model, claim, claims)?,
        })
    }
}

/// What every ellipsoid claim's tile starts from.
pub struct TileSetup<'r> {
    /// The gain (closed loop).
    pub gain: Option<&'r [Vec<f64>]>,
    /// The run's budget.
    pub budget: Budget,
    /// The Krawczyk data of the centre (none for an exact centre).
    pub fixed_point: Option<Value>,
}

impl Contraction {
    /// A tile's setup; an undecided outcome where the centre's fixed point is not proved on it.
    pub fn tile_setup<'r>(
        &self,
        run: &'r Run<'_>,
        tile: &Boxd,
    ) -> Result<TileSetup<'r>, Box<TileOutcome>> {
        let gain = if self.closed {
            run.gain.as_deref()
        } else {
            None
        };
        let budget = Budget {
            max_depth: run.limits.max_depth,
            max_leaves: run.limits.max_boxes,
        };
        match self.center_data(tile, gain) {
            Some(None) => Err(Box::new(TileOutcome::undecided(
                "the fixed point of the centre's claim was not proved on the tile",
                true,
            ))),
            data => Ok(TileSetup {
                gain,
                budget,
                fixed_point: data.flatten(),
            }),
        }
    }
}

impl TileProver for Prover {
    fn prove(&self, run: &Run<'_>, tile: &Boxd) -> TileOutcome {
        let TileSetup {
            gain,
            budget,
            fixed_point,
        } = match self.c.tile_setup(run, tile) {
            Ok(s) => s,
            Err(undecided) => return *undecided,
        };
        match self.c.search(run.searches, tile, gain, budget, Radius::Largest) {
            Some((d, cover)) if self.c.tile_ok(&d, tile, gain) => {
                let mut data = d.to_json(self.c.contracts);
                data["half_widths"] = json!(self.c.half_widths(&d, tile, gain));
                data["gain"] = json!(gain);
                if let Some(f) = fixed_point {
                    data["fixed_point"] = f;
                }
                TileOutcome::from_covers(vec![cover], Some(data))
            }
            _ if !self.c.contracting_somewhere(tile, gain) => TileOutcome::undecided(
                "no proof rule applies: the Jacobian at the centre has spectral radius ≥ 1 at the tile's middle and corners (floating point), so no contracting ellipsoid is sought",
                false,
            ),
            _ => TileOutcome::undecided(
                format!(
                    "no {} ellipsoid found: {}",
                    if self.c.contracts { "contracting" } else { "invariant" },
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
            let j = linalg::mid(&self.jacobian(&self.center(&pb, gain), &pb, gain));
            j.iter().flatten().all(|x| x.is_finite()) && linalg::spectral_radius(&j) < 1.0
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The oscillator's `contraction` claim, compiled.
    fn oscillator_contraction() -> Contraction {
        let text = include_str!("../../models/oscillator.toml");
        let m = crate::model::file::read(text).unwrap();
        let claims = Claim::all(&m).unwrap();
        Contraction::new(&m, Claim::find(&claims, "contraction").unwrap(), &claims).unwrap()
    }

    /// A box of the ellipsoid's cover where the set R = {dR ≤ 0} does not certainly hold is
    /// never a contraction leaf: the set is proved on the box, not assumed (narrowing dR to
    /// ≤ 0 first would make the test vacuous).
    #[test]
    fn the_set_is_proved_not_assumed() {
        let c = oscillator_contraction();
        let tile = Boxd::new(&[(0.0, 0.0208)]);
        let d = Data::new(vec![vec![1.0, 0.0], vec![0.0, 1.0]], 100.0, 0.99999);
        // β ∈ [0, 0.04], v ∈ [−2.7, 0.74]: E reaches 3.7 > E_c ≈ 1.04.
        let bx = Boxd::new(&[(-1.7, 0.04), (-2.7, 0.74)]);
        assert!(
            !matches!(c.decide(&d, &c.center(&tile, None), &bx, u32::MAX, &tile, None), Decision::Leaf(l) if l == leaf::CONTRACT)
        );
    }

    /// A cover too large to be proved stops at a hopeless box long before its budget, and no
    /// box around that box's midpoint is ever decided, however small: each is split (or, at
    /// the last level, undecided), so no subdivision could have proved the cover. The
    /// ellipsoid twice the one the search proves on this tile reaches the guard's edge.
    #[test]
    fn no_box_around_a_hopeless_midpoint_is_proved() {
        let c = oscillator_contraction();
        let tile = Boxd::new(&[(0.0, 0.0208)]);
        let (l, lam0) = c.shape(&tile, None).unwrap();
        let d = Data::new(l, 0.55, Contraction::lambda(lam0, 1));
        let budget = Budget {
            max_depth: 40,
            max_leaves: 1 << 16,
        };
        let cover = c.cover(&d, &tile, None, budget, None);
        assert!(
            !cover.tree.proved() && cover.tree.leaves < 2000,
            "{}",
            cover.tree.leaves
        );
        let (limit, why) = cover.tree.why_open().unwrap();
        assert!(limit.is_none() && why.contains("midpoint"), "{why}");
        let center = c.center(&tile, None);
        let hopeless: Vec<&Boxd> = (cover.tree.open.iter())
            .filter(|o| !o.reason.starts_with("not examined"))
            .map(|o| &o.bx)
            .collect();
        assert!(!hopeless.is_empty());
        for bx in hopeless {
            let m: Vec<f64> = bx.sides().iter().map(|v| v.mid()).collect();
            for k in 1..=30 {
                let w = 0.5f64.powi(k);
                // Boxes around the midpoint, centred and off-centre.
                for shift in [0.0, 0.4, -0.4] {
                    let sides: Vec<(f64, f64)> = (0..m.len())
                        .map(|i| {
                            let h = w * (bx.hi[i] - bx.lo[i]) / 2.0;
                            (m[i] - h * (1.0 + shift), m[i] + h * (1.0 - shift))
                        })
                        .collect();
                    let small = Boxd::new(&sides);
                    let last = c.decide(&d, &center, &small, u32::MAX, &tile, None);
                    assert!(
                        matches!(last, Decision::Hopeless(_) | Decision::Undecided(_)),
                        "{sides:?}: {last:?}"
                    );
                }
            }
        }
    }

    /// An empty value at a midpoint is no evidence. The branch `never`'s guard atan(1/x) > 2
    /// certainly fails on every box (atan stays below π/2) but is empty at x = 0, so a box
    /// whose midpoint has x = 0 is not hopeless, while one whose midpoint has
    /// a + 2x > λ (the map's Jacobian is diag(a + 2x, a)) is. A search with a map contracting
    /// everywhere proves the largest radius it tries.
    #[test]
    fn an_empty_value_at_the_midpoint_is_not_hopeless() {
        let text = r#"
name = "squares"
title = "a contraction with a branch that never applies"
source = "a test of the ellipsoid rules"
units = "none"
[state]
x = "first coordinate"
v = "second coordinate"
[parameters.a]
range = "(0, 1)"
description = "the rate"
[branches.step]
steps = ["x, v = a*x + b*x^2, a*v"]
[branches.never]
guard = ["atan(1/x) > 2"]
steps = ["x, v = x, v"]
[claims.contraction]
description = "the origin attracts"
kind = "contraction"
center = ["0", "0"]
branch = "step"
"#;
        let compiled = |b: &str| {
            let m = crate::model::file::read(&text.replace(
                "\nsteps = [\"x, v = a*x + b",
                &format!("\nsteps = [\"x, v = a*x + {b}"),
            ))
            .unwrap();
            let claims = Claim::all(&m).unwrap();
            Contraction::new(&m, Claim::find(&claims, "contraction").unwrap(), &claims).unwrap()
        };
        let (c, tile) = (compiled("1"), Boxd::new(&[(0.5, 0.5)]));
        let (l, lam0) = c.shape(&tile, None).unwrap();
        let d = Data::new(l.clone(), 1.0, Contraction::lambda(lam0, 0));
        let center = c.center(&tile, None);
        let side = |lo: f64, hi: f64| I::try_from((lo, hi)).unwrap();
        let at_zero = [side(-0.5, 0.5), side(-0.5, 0.5)];
        assert_eq!(c.hopeless(&d, &center, &at_zero, &tile, None), None);
        let x = 0.45 * l[0][0];
        let past = [side(x - 0.01, x + 0.01), side(-0.01, 0.01)];
        assert!(c
            .hopeless(&d, &center, &past, &tile, None)
            .is_some_and(|w| w.contains("λ")));
        let linear = compiled("0");
        let budget = Budget {
            max_depth: 20,
            max_leaves: 4096,
        };
        let found = linear.search(&SearchMemo::default(), &tile, None, budget, Radius::Largest);
        assert!(found.is_some_and(|(d, _)| d.radius > 1e6));
    }

    /// A search taken from the memo is the search made anew (same shape, radius and cover),
    /// each is taken once, and another tile, budget or claim setting is not confused with it.
    #[test]
    fn a_remembered_search_is_the_search_made_anew() {
        let c = oscillator_contraction();
        let mut shells = oscillator_contraction();
        shells.contracts = false;
        let tile = Boxd::new(&[(0.0, 0.0208)]);
        let budget = Budget {
            max_depth: 20,
            max_leaves: 4096,
        };
        let summary = |r: Option<(Data, CoverRecord)>| {
            r.map(|(d, cover)| (d.l, d.radius.to_bits(), d.lambda.to_bits(), cover.tree.code))
        };
        let memo = SearchMemo::default();
        let first = summary(c.search(&memo, &tile, None, budget, Radius::Largest));
        assert!(first.is_some());
        let fresh = summary(c.search(&SearchMemo::default(), &tile, None, budget, Radius::Largest));
        // Other keys are not the remembered search.
        let other_tile = Boxd::new(&[(0.0, 0.0104)]);
        let small = Budget {
            max_leaves: 1500,
            ..budget
        };
        for (who, t, b) in [
            (&shells, &tile, budget),
            (&c, &other_tile, budget),
            (&c, &tile, small),
        ] {
            who.search(&memo, t, None, b, Radius::Largest);
        }
        assert_eq!(memo.0.lock().unwrap().len(), 4);
        let taken = summary(c.search(&memo, &tile, None, budget, Radius::Largest));
        assert_eq!(memo.0.lock().unwrap().len(), 3, "taken once, then dropped");
        assert_eq!(first, fresh);
        assert_eq!(first, taken);
    }
}
