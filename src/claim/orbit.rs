//! Fixed points and periodic orbits.
//!
//! - Claim kind `fixed-point` at the equilibrium: f(x*(p), u*(p)) = x*(p) as an exact identity
//!   of the model (every image component, rational functions with atoms: `symbolic`).
//! - Claim kind `fixed-point` by Krawczyk: for every parameter p of a tile, F(x) = f(x) −
//!   shift(p) − x has exactly one zero in a box X. With m ∈ X and any matrix Y, if
//!   K(X) = m − Y F(m) + (I − Y DF(X))(X − m) ⊆ int X (DF(X) ⊇ every Jacobian of F on X), then F
//!   has exactly one zero in X, and it lies in K(X) (Krawczyk 1969; Moore, Kearfott & Cloud,
//!   *Introduction to Interval Analysis*, 2009, §8.2). The branch must be the only possible one on
//!   X (its guard holds there, the others' fail) and valid.
//! - Periodic orbits (refutations of `attraction`): the same test for F = f_{bₙ} ∘ … ∘ f_{b₁} − id,
//!   each bᵢ certainly the branch at the i-th point of the orbit.

use super::place::{fails, holds, PlaceEval};
use super::{tile_mid, Claim, FixedPoint, Run, Spec, Status, TileOutcome, TileProver};
use crate::cover::Boxd;
use crate::eval::context::{compile, compile_function, Extras, Loop, Mode, Place};
use crate::eval::dual::Dual;
use crate::eval::program::{Program, Slot};
use crate::eval::scalar::I;
use crate::eval::symbolic::{self, Sym};
use crate::linalg;
use crate::model::expr::Expr;
use crate::model::Model;
use serde_json::{json, Value};

/// Proves exactly that `center` (functions of the parameters) is a fixed point of `branch`
/// (with `input` as the control inputs in the open loop, or the closed loop when `None` and
/// the model has inputs).
fn fixed_point_identity(
    model: &Model,
    what: String,
    center: &[Expr],
    input: Option<&[Expr]>,
    branch: &str,
) -> Result<Vec<String>, String> {
    let control = if input.is_none() && !model.inputs.is_empty() {
        Loop::Closed
    } else {
        Loop::Open
    };
    let ctx = compile(
        model,
        Place::State,
        Mode::Identity,
        control,
        &Extras::default(),
    )
    .map_err(|e| e.0)?;
    let n = model.state.len();
    let m = model.parameters.len();
    // The centre (and input) as functions of the state-place program's own input numbering.
    let mut fn_inputs: Vec<String> = ctx.program.inputs.clone();
    for name in fn_inputs.iter_mut().take(n) {
        *name = format!("{name}#unused");
    }
    let mut exprs = center.to_vec();
    if let Some(u) = input {
        exprs.extend(u.iter().cloned());
    }
    let (fp, fs) = compile_function(model, &fn_inputs, &[], &exprs).map_err(|e| e.0)?;
    symbolic::begin(ctx.program.inputs.len());
    let vars: Vec<Sym> = (0..ctx.program.inputs.len()).map(Sym::input).collect();
    let fv = fp.eval(&vars, &[]);
    let c: Vec<Sym> = fs.iter().map(|s| fv[*s as usize].clone()).collect();
    let mut inputs = vars.clone();
    inputs[..n].clone_from_slice(&c[..n]);
    if input.is_some() {
        for (k, u) in c[n..].iter().enumerate() {
            inputs[n + m + k] = u.clone();
        }
    }
    let vals = ctx.program.eval(&inputs, &[]);
    let bi = model
        .branches
        .iter()
        .position(|b| b.name == branch)
        .ok_or("no such branch")?;
    let b = ctx
        .branches
        .iter()
        .find(|b| b.index == bi)
        .ok_or("no such branch")?;
    for (k, s) in b.image.iter().enumerate() {
        if symbolic::equal(&vals[*s as usize], &c[k]) != Some(true) {
            return Err(format!(
                "{what}: image component {} is not proved equal to it",
                model.state[k].name
            ));
        }
    }
    Ok(vec![what])
}

/// The identity of a contraction claim: its centre is a fixed point of its branch.
pub fn center_identity(
    model: &Model,
    claim: &str,
    center: &[Expr],
    branch: &str,
) -> Result<Vec<String>, String> {
    let input = (!model.inputs.is_empty())
        .then(|| model.equilibrium.as_ref().map(|e| e.input.clone()))
        .flatten();
    fixed_point_identity(
        model,
        format!("claim {claim}: the center is a fixed point of branch {branch}"),
        center,
        input.as_deref(),
        branch,
    )
}

/// A contraction claim's identities that make K = E ∩ D convex: every domain constraint is
/// affine in the state.
pub fn affine_domain(model: &Model, claim: &str) -> Result<Vec<String>, String> {
    let mut inputs: Vec<String> = model.state.iter().map(|v| v.name.clone()).collect();
    inputs.extend(model.parameter_names());
    model
        .domain
        .iter()
        .map(|c| {
            let (p, s) = compile_function(model, &inputs, &[], &[c.gap()]).map_err(|e| e.0)?;
            let what = format!("claim {claim}: the domain constraint {c} is affine in the state");
            if crate::eval::identity::affine(&p, model.state.len(), s[0]) {
                Ok(what)
            } else {
                Err(format!(
                    "{what}: not proved (the contraction needs a convex domain)"
                ))
            }
        })
        .collect()
}

/// Whether `state` is a fixed point of the only branch for `input` (exact identity).
pub fn exact_fixed_point(model: &Model, state: &[Expr], input: &[Expr]) -> bool {
    let Some(branch) = model.branches.first().map(|b| b.name.clone()) else {
        return false;
    };
    model.branches.len() == 1
        && fixed_point_identity(model, String::new(), state, Some(input), &branch).is_ok()
}

/// A map built from branches of the state place: x ↦ f_{bₙ}(… f_{b₁}(x)) − shift − x.
pub struct Composite {
    /// The state place (the claim's set assumed but not narrowed).
    pub place: PlaceEval,
    /// Branch positions among the place's branches.
    pub branches: Vec<usize>,
    shift: Option<(Program, Vec<Slot>)>,
    n: usize,
}

fn pt(x: f64) -> I {
    I::try_from((x, x)).unwrap_or(I::EMPTY)
}

impl Composite {
    /// Compiles the composite of `branches` (names), with `set`'s constraints available.
    pub fn new(
        model: &Model,
        branches: &[String],
        shift: Option<&[Expr]>,
        set: Option<&str>,
        control: Loop,
    ) -> Result<Self, String> {
        let mut assume = model.domain.clone();
        if let Some(s) = set.and_then(|s| model.set(s)) {
            assume.extend(s.constraints.iter().cloned());
        }
        let place = PlaceEval::new(
            model,
            Place::State,
            control,
            &Extras {
                assume,
                ..Extras::default()
            },
        )?;
        let idx = branches
            .iter()
            .map(|b| {
                let bi = model
                    .branches
                    .iter()
                    .position(|x| &x.name == b)
                    .ok_or(format!("no branch {b}"))?;
                place
                    .ctx
                    .branches
                    .iter()
                    .position(|x| x.index == bi)
                    .ok_or(format!("no branch {b}"))
            })
            .collect::<Result<Vec<_>, String>>()?;
        let shift = match shift {
            Some(s) => {
                Some(compile_function(model, &model.parameter_names(), &[], s).map_err(|e| e.0)?)
            }
            None => None,
        };
        Ok(Composite {
            place,
            branches: idx,
            shift,
            n: model.state.len(),
        })
    }

    fn shift(&self, tile: &Boxd) -> Vec<I> {
        match &self.shift {
            Some((p, s)) => {
                let v = p.eval(&tile.sides(), &[]);
                s.iter().map(|k| v[*k as usize]).collect()
            }
            None => vec![pt(0.0); self.n],
        }
    }

    /// Whether, starting from the box `x`, each branch is certainly the one that applies and is
    /// valid, and `ok` holds at every point of the orbit (the starting box and each image):
    /// the orbit boxes, or `None`.
    pub fn boxes(
        &self,
        x: &[I],
        tile: &Boxd,
        gain: Option<&[Vec<f64>]>,
        ok: &dyn Fn(&PlaceEval, &[I]) -> bool,
    ) -> Option<Vec<Vec<I>>> {
        let pe = &self.place;
        let mut cur = x.to_vec();
        let mut out = Vec::new();
        for &b in &self.branches {
            let bx = Boxd::of_sides(&cur);
            let vals = pe.eval(&bx, tile, gain, false);
            let br = &pe.ctx.branches[b];
            let only = pe
                .ctx
                .branches
                .iter()
                .enumerate()
                .all(|(k, o)| k == b || o.guard.iter().any(|g| fails(&vals, g)));
            if !(only
                && br.guard.iter().all(|g| holds(&vals, g))
                && pe.valid(&vals, br)
                && ok(pe, &vals))
            {
                return None;
            }
            out.push(cur.clone());
            cur = br.image.iter().map(|s| vals[*s as usize]).collect();
        }
        Some(out)
    }

    /// F(x) = f_{bₙ}∘…∘f_{b₁}(x) − shift − x and its Jacobian, over a box of states.
    pub fn value_and_jacobian(
        &self,
        x: &[I],
        tile: &Boxd,
        gain: Option<&[Vec<f64>]>,
    ) -> (Vec<I>, Vec<Vec<I>>) {
        let n = self.n;
        let mut cur: Vec<Dual<I>> = x
            .iter()
            .enumerate()
            .map(|(i, v)| Dual::variable(*v, i, n))
            .collect();
        for &b in &self.branches {
            let mut inputs = cur.clone();
            inputs.extend(tile.sides().into_iter().map(|v| Dual::constant(v, n)));
            if let Some(k) = gain {
                for row in k {
                    for &g in row {
                        inputs.push(Dual::constant(pt(g), n));
                    }
                }
            }
            let vals = self.place.ctx.program.eval(&inputs, &[]);
            cur = self.place.ctx.branches[b]
                .image
                .iter()
                .map(|s| vals[*s as usize].clone())
                .collect();
        }
        let shift = self.shift(tile);
        let f: Vec<I> = (0..n).map(|i| cur[i].v - shift[i] - x[i]).collect();
        let j: Vec<Vec<I>> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|k| cur[i].d[k] - pt(if i == k { 1.0 } else { 0.0 }))
                    .collect()
            })
            .collect();
        (f, j)
    }

    /// The Krawczyk test on X = box around `m` with `y` (module doc).
    pub fn krawczyk(
        &self,
        m: &[f64],
        y: &[Vec<f64>],
        x: &[I],
        tile: &Boxd,
        gain: Option<&[Vec<f64>]>,
    ) -> bool {
        let n = self.n;
        let mi: Vec<I> = m.iter().map(|&v| pt(v)).collect();
        let (fm, _) = self.value_and_jacobian(&mi, tile, gain);
        let (_, jx) = self.value_and_jacobian(x, tile, gain);
        let yi = linalg::point(y);
        (0..n).all(|i| {
            let mut k = mi[i];
            for l in 0..n {
                k -= yi[i][l] * fm[l];
            }
            for c in 0..n {
                let mut a = pt(if i == c { 1.0 } else { 0.0 });
                for l in 0..n {
                    a -= yi[i][l] * jx[l][c];
                }
                k += a * (x[c] - mi[c]);
            }
            !k.is_empty() && k.interior(x[i])
        })
    }

    /// Newton's method in floating point from `m0`, then Krawczyk boxes of growing radius: the
    /// first that passes, with `ok` along the orbit.
    pub fn find(
        &self,
        m0: Vec<f64>,
        tile: &Boxd,
        gain: Option<&[Vec<f64>]>,
        ok: &dyn Fn(&PlaceEval, &[I]) -> bool,
    ) -> Option<(Value, Vec<Vec<I>>)> {
        let n = self.n;
        let mid = tile_mid(tile);
        let pb = Boxd::new(&mid.iter().map(|&v| (v, v)).collect::<Vec<_>>());
        let mut m = m0;
        for _ in 0..30 {
            let mi: Vec<I> = m.iter().map(|&v| pt(v)).collect();
            let (f, j) = self.value_and_jacobian(&mi, &pb, gain);
            let (fm, jm) = (
                f.iter()
                    .map(|v| if v.is_empty() { f64::NAN } else { v.mid() })
                    .collect::<Vec<_>>(),
                linalg::mid(&j),
            );
            let y = linalg::inverse(&jm)?;
            let step: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|k| y[i][k] * fm[k]).sum())
                .collect();
            if step.iter().any(|s| !s.is_finite()) {
                return None;
            }
            m = m.iter().zip(&step).map(|(a, s)| a - s).collect();
            if step
                .iter()
                .zip(&m)
                .all(|(s, a)| s.abs() <= 1e-15 * (1.0 + a.abs()))
            {
                break;
            }
        }
        let mi: Vec<I> = m.iter().map(|&v| pt(v)).collect();
        let (_, j) = self.value_and_jacobian(&mi, &pb, gain);
        let y = linalg::inverse(&linalg::mid(&j))?;
        let scale = m.iter().fold(1.0f64, |a, v| a.max(v.abs()));
        let tw = (0..tile.dims())
            .map(|d| tile.width(d))
            .fold(0.0f64, f64::max);
        let mut r = (1e-12 * scale).max(tw * 1e-3);
        for _ in 0..24 {
            let x: Vec<I> = m
                .iter()
                .map(|&v| I::try_from((v - r, v + r)).unwrap_or(I::EMPTY))
                .collect();
            if self.krawczyk(&m, &y, &x, tile, gain) {
                if let Some(orbit) = self.boxes(&x, tile, gain, ok) {
                    let data = json!({
                        "box": x.iter().map(|v| [v.inf(), v.sup()]).collect::<Vec<_>>(),
                        "mid": m, "inverse": y,
                    });
                    return Some((data, orbit));
                }
            }
            r *= 4.0;
        }
        None
    }
}

/// A compiled `fixed-point` claim.
pub struct FixedPointProver {
    kind: Option<(Composite, (Program, Vec<Slot>))>,
    closed: bool,
    /// Exact: whether the identity holds, and f(x*, u*) − x* as a function of the parameters.
    exact: Option<(bool, PlaceEval, (Program, Vec<Slot>))>,
}

impl FixedPointProver {
    /// Compiles the claim.
    pub fn new(model: &Model, claim: &Claim) -> Result<Self, String> {
        match &claim.spec {
            Spec::FixedPoint(FixedPoint::Exact { state, input }) => {
                let mut exprs = state.clone();
                exprs.extend(input.iter().cloned());
                Ok(FixedPointProver {
                    kind: None,
                    closed: false,
                    exact: Some((
                        exact_fixed_point(model, state, input),
                        PlaceEval::new(model, Place::State, Loop::Open, &Extras::default())?,
                        compile_function(model, &model.parameter_names(), &[], &exprs)
                            .map_err(|e| e.0)?,
                    )),
                })
            }
            Spec::FixedPoint(FixedPoint::Krawczyk {
                branch,
                shift,
                seed,
                control,
            }) => {
                let c = Composite::new(
                    model,
                    std::slice::from_ref(branch),
                    Some(shift),
                    None,
                    *control,
                )?;
                let s = compile_function(model, &model.parameter_names(), &[], seed)
                    .map_err(|e| e.0)?;
                Ok(FixedPointProver {
                    kind: Some((c, s)),
                    closed: *control == Loop::Closed,
                    exact: None,
                })
            }
            _ => Err("not a fixed-point claim".into()),
        }
    }

    /// The Krawczyk proof on a tile: its data and the fixed point's box.
    pub fn krawczyk(&self, run: &Run<'_>, tile: &Boxd) -> Option<(Value, Vec<I>)> {
        self.krawczyk_with(run.gain.as_deref(), tile)
    }

    /// The Krawczyk proof on a tile for the gain of a run (used in the closed loop only).
    pub fn krawczyk_with(&self, gain: Option<&[Vec<f64>]>, tile: &Boxd) -> Option<(Value, Vec<I>)> {
        let (c, (sp, ss)) = self.kind.as_ref()?;
        let gain = if self.closed { gain } else { None };
        let mid = tile_mid(tile);
        let sv = sp.eval(&mid.iter().map(|&v| pt(v)).collect::<Vec<_>>(), &[]);
        let m0: Vec<f64> = ss.iter().map(|s| sv[*s as usize].mid()).collect();
        let (mut data, orbit) = c.find(m0, tile, gain, &|_, _| true)?;
        data["gain"] = json!(gain);
        Some((data, orbit.into_iter().next()?))
    }
}

impl TileProver for FixedPointProver {
    fn prove(&self, run: &Run<'_>, tile: &Boxd) -> TileOutcome {
        if let Some((holds, pe, (fp, fs))) = &self.exact {
            let mut o = TileOutcome::from_covers(Vec::new(), None);
            if *holds {
                o.status = Status::Certified;
                o.split_may_help = false;
                return o;
            }
            // Refuted where a component of f(x*, u*) − x* is certainly nonzero on the tile.
            let v = fp.eval(&tile.sides(), &[]);
            let xu: Vec<I> = fs.iter().map(|s| v[*s as usize]).collect();
            let n = pe.ctx.state.len();
            let vals = pe.ctx.program.eval(
                &pe.inputs(xu[..n].to_vec(), tile, None)
                    .into_iter()
                    .chain(xu[n..].iter().copied())
                    .collect::<Vec<_>>(),
                &[],
            );
            let nonzero: Vec<usize> = pe.ctx.branches[0]
                .image
                .iter()
                .enumerate()
                .filter(|(k, s)| {
                    let r = vals[**s as usize] - xu[*k];
                    !r.is_empty() && !r.contains(0.0)
                })
                .map(|(k, _)| k)
                .collect();
            if nonzero.is_empty() {
                return TileOutcome::undecided(
                    "the fixed-point identity does not hold and no residual is certainly nonzero",
                    true,
                );
            }
            o.status = Status::Refuted;
            o.split_may_help = false;
            o.refutation = Some(json!({"residual": nonzero}));
            return o;
        }
        match self.krawczyk(run, tile) {
            Some((data, _)) => {
                let mut o = TileOutcome::from_covers(Vec::new(), Some(data));
                o.status = Status::Certified;
                o.split_may_help = false;
                o
            }
            None => TileOutcome::undecided("no Krawczyk box proved a unique fixed point", true),
        }
    }
}

/// The seed of a periodic orbit at a tile's centre.
pub fn seed_at(model: &Model, seed: &[Expr], tile: &Boxd) -> Option<Vec<f64>> {
    let (p, s) = compile_function(model, &model.parameter_names(), &[], seed).ok()?;
    let v = p.eval(
        &tile_mid(tile).iter().map(|&x| pt(x)).collect::<Vec<_>>(),
        &[],
    );
    Some(s.iter().map(|k| v[*k as usize].mid()).collect())
}

/// Whether an interval vector's every entry is finite.
pub fn finite(v: &[I]) -> bool {
    v.iter()
        .all(|x| !x.is_empty() && x.inf().is_finite() && x.sup().is_finite())
}
