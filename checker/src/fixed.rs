//! Fixed points (`certificate-format.md`, `fixed-point`, `stable`, `controllability`), checked
//! per tile without covers: an exact fixed point x*(p) for the input u*(p) (an identity, refuted
//! by a certainly nonzero residual), a unique fixed point of f − shift (Krawczyk, also the test
//! of the periodic orbits that refute `attraction`), stability by the Stein inequality
//! λ²P − JᵀPJ ≻ 0 in the coordinates of P = LLᵀ, ‖LᵀJL⁻ᵀ‖₂ < λ (refuted by a certainly negative det(I ∓ J)), and a nonzero minor of the
//! controllability matrix (its interval value met with its mean-value form along the
//! parameters, from nested duals). f is a branch that certainly applies at the fixed point (its
//! guard holds, every other guard fails, it is valid).

use crate::claims::{ivs, seed, Loop, Pf, ANY};
use crate::eval::{compile, inputs, Place};
use crate::identity::{reset, Sym};
use crate::json::{self, Refutation, B};
use crate::linalg::{det, krawczyk, lower_factor, mat_mul, norm_below};
use crate::model::{BOp, Ex, Model};
use crate::num::{op, Dual, Iv, Num};
use crate::tree::Bx;
use serde::Deserialize;

type R<T> = Result<T, String>;
type D = Dual<Iv>;

/// The Krawczyk test of F = f_bn ∘ … ∘ f_b1 − shift − id (model branches `bs`, the state
/// space `pl`) on the bounded box x with m ∈ x and any matrix y: on x and each partial image the
/// next branch certainly applies and `ok` holds, and K = m − Y F(m) + (I − Y DF(x))(x − m) lies
/// in the interior of x; then F has exactly one zero in x for every parameter of `p`.
#[allow(clippy::too_many_arguments)]
pub fn periodic(
    pl: &mut Place,
    bs: &[usize],
    x: &Bx,
    m: &[f64],
    y: &[Vec<f64>],
    p: &Bx,
    ext: &[Iv],
    shift: &[Iv],
    ok: &mut dyn FnMut(&Place, &[Iv]) -> R<()>,
) -> R<()> {
    let n = x.len();
    let dims = m.len() == n && shift.len() == n && y.len() == n && y.iter().all(|r| r.len() == n);
    ensure!(dims && n == pl.b.m.state.len(), "schema: the Krawczyk data's dimensions");
    let mut map = |mut cur: Vec<D>, check: bool| -> R<Vec<D>> {
        for &b in bs {
            let xi: Vec<Iv> = cur.iter().map(|d| d.v.clone()).collect();
            if check {
                pl.run(&xi.iter().map(Iv::outer).collect::<Bx>(), p, ext);
                pl.only(b)?;
                ok(pl, &xi)?;
            }
            cur = pl.image(b, &inputs(cur, p, ext));
        }
        Ok(cur)
    };
    let fx = map(seed(&ivs(x), []), true)?;
    let fm = map(m.iter().map(|v| Dual::cst(Iv::point(*v))).collect(), false)?;
    let gm: Vec<Iv> = (0..n).map(|i| op(BOp::Sub, &op(BOp::Sub, &fm[i].v, &shift[i]), &Iv::point(m[i]))).collect();
    let dg: Vec<Vec<Iv>> =
        (0..n).map(|i| (0..n).map(|j| op(BOp::Sub, &fx[i].di(j), &Iv::int((i == j) as i64))).collect()).collect();
    krawczyk(x, m, y, &gm, &dg)
}

/// Where a fixed-point claim's fixed point is: x*(p) for u*(p) (exact), or the unique zero of
/// f_b − shift − x in a tile's box (Krawczyk, with its loop).
#[derive(Clone)]
enum Fp {
    Exact(Vec<Ex>, Vec<Ex>),
    Krawczyk(usize, Vec<Ex>, bool),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct At {
    state: Vec<Ex>,
    input: Vec<Ex>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Spec {
    at: Option<At>,
    branch: Option<String>,
    shift: Option<Vec<Ex>>,
    #[allow(dead_code)]
    seed: Option<Vec<Ex>>,
    #[serde(rename = "loop")]
    lp: Option<Loop>,
    #[serde(rename = "fixed-point")]
    fp: Option<String>,
    columns: Option<Vec<usize>>,
}

/// Tile data: the Stein certificate L (P = LLᵀ) and λ (stable), a Krawczyk box (fixed-point, or the fixed
/// point of a stable claim), the gain of a closed loop.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct Data {
    #[serde(rename = "box")]
    bx: Option<B>,
    mid: Option<Vec<f64>>,
    inverse: Option<Vec<Vec<f64>>>,
    #[serde(rename = "L")]
    l: Option<Vec<Vec<f64>>>,
    lambda: Option<f64>,
    gain: Option<Vec<Vec<f64>>>,
    fixed_point: Option<Box<Data>>,
}

pub struct Fixed<'m> {
    m: &'m Model,
    kind: String,
    fp: Fp,
    target: String,
    closed: bool,
    columns: Vec<usize>,
    pl: Place<'m>,
    /// x*, u* as functions of the parameters: the exact fixed point's, or the model's equilibrium.
    xu: Pf,
    /// Whether an exact fixed point's identity holds.
    exact: bool,
}

fn fp_spec(m: &Model, s: &Spec) -> R<Fp> {
    let n = m.state.len();
    match (&s.at, &s.branch, &s.shift, &s.fp, &s.columns) {
        (Some(a), None, None, None, None) if a.state.len() == n && a.input.len() == m.inputs.len() => {
            Ok(Fp::Exact(a.state.clone(), a.input.clone()))
        }
        (None, Some(b), Some(sh), None, None) if sh.len() == n => {
            Ok(Fp::Krawczyk(m.branch(b).ok_or("unknown branch")?, sh.clone(), s.lp == Some(Loop::Closed)))
        }
        _ => Err("schema: a fixed point is at = {state, input} or a branch and its shift".into()),
    }
}

impl<'m> Fixed<'m> {
    pub fn read(m: &'m Model, j: &json::Claim, all: &[json::Claim]) -> R<Fixed<'m>> {
        let s: Spec = json::read(&j.spec, "spec")?;
        let (kind, closed, n, eq) = (j.kind.clone(), s.lp == Some(Loop::Closed), m.state.len(), m.eq.as_ref());
        let (fp, target, columns) = match kind.as_str() {
            "fixed-point" => (fp_spec(m, &s)?, String::new(), Vec::new()),
            "stable" => {
                let ok = s.at.is_none() && s.branch.is_none() && s.columns.is_none() && s.lp.is_some();
                let t = s.fp.as_ref().and_then(|f| all.iter().find(|c| c.name == *f && c.kind == "fixed-point"));
                let t = t.filter(|_| ok).ok_or("schema: fixed-point: no such fixed-point claim in this certificate")?;
                (fp_spec(m, &json::read(&t.spec, "spec")?)?, t.name.clone(), Vec::new())
            }
            _ => {
                let c = s.columns.clone().unwrap_or_default();
                let ok = c.len() == n && c.iter().all(|k| (1..=n * m.inputs.len()).contains(k));
                let only = s.at.is_none() && s.branch.is_none() && s.fp.is_none() && s.lp.is_none();
                let e = eq.filter(|_| ok && only).ok_or("schema: columns out of range, or no equilibrium")?;
                (Fp::Exact(e.state.clone(), e.input.clone()), String::new(), c)
            }
        };
        let (x, u) = match (&fp, eq) {
            (Fp::Exact(x, u), _) => (x.clone(), u.clone()),
            (_, Some(e)) => (e.state.clone(), e.input.clone()),
            _ => (Vec::new(), Vec::new()),
        };
        let exact = matches!(fp, Fp::Exact(..)) && m.branches.len() == 1 && fixed_identity(m, 0, false, &x, &u).is_ok();
        let (xu, pl) =
            (Pf::new(m, &[], &x.iter().chain(&u).collect::<Vec<_>>())?, compile(m, None, false, closed, &[], false)?);
        Ok(Fixed { m, kind, fp, target, closed, columns, pl, xu, exact })
    }

    pub fn statement(&self) -> String {
        let list = |v: &[Ex]| v.iter().map(|e| e.to_string()).collect::<Vec<_>>().join(", ");
        match (self.kind.as_str(), &self.fp) {
            ("fixed-point", Fp::Exact(x, u)) => format!("x* = ({}) is a fixed point for the input u* = ({}): f(x*, u*) = x* for every parameter value where both sides are defined (exact identity)", list(x), list(u)),
            ("fixed-point", Fp::Krawczyk(_, sh, _)) => format!("{ANY}: f(x) - ({}) - x has exactly one zero in the tile's box", list(sh)),
            ("stable", Fp::Exact(..)) => format!("{ANY}: the Jacobian of f at the fixed point of claim {} has spectral radius < λ <= 1, so the fixed point is locally asymptotically stable", self.target),
            ("stable", _) => format!("{ANY}: the Jacobian of f at the fixed point in the tile's Krawczyk box (the only zero there of f(x) - shift - x, proved as for claim {}) has spectral radius < λ <= 1, so the fixed point is locally asymptotically stable", self.target),
            _ => {
                let c = self.columns.iter().map(|c| c.to_string()).collect::<Vec<_>>().join(", ");
                format!("{ANY}: the minor of columns ({c}) of [B, AB, ..., A^(n-1)B] at the equilibrium is nonzero")
            }
        }
    }

    /// x*(p) and the inputs after the parameters: u*(p) (open loop) or the gain (closed).
    fn rest(&self, p: &Bx, gain: &Option<Vec<Vec<f64>>>, closed: bool) -> R<(Vec<Iv>, Vec<Iv>)> {
        let (n, nu, mut x) = (self.m.state.len(), self.m.inputs.len(), self.xu.eval(&ivs(p)));
        let u = if x.len() > n { x.split_off(n) } else { Vec::new() };
        match (gain, closed) {
            (Some(g), true) if g.len() == nu && g.iter().all(|r| r.len() == n) => {
                Ok((x, g.concat().iter().map(|v| Iv::point(*v)).collect()))
            }
            (None, false) if u.len() == nu => Ok((x, u)),
            _ => Err("schema: gain: a matrix in the closed loop, else null".into()),
        }
    }

    /// Whether the claim is a Krawczyk fixed point of branch b in the loop, without shift (so
    /// its box holds a fixed point of f itself: an ellipsoid may be centred on it).
    pub fn centers(&self, b: usize, closed: bool) -> bool {
        let zero = |e: &Ex| matches!(e, Ex::Num(q) if *q == 0);
        self.kind == "fixed-point"
            && matches!(&self.fp, Fp::Krawczyk(k, sh, c) if *k == b && *c == closed && sh.iter().all(zero))
    }

    /// Re-proves the Krawczyk data `d` on the tile (`centers` holds) for the ellipsoid's gain
    /// (rows; none in the open loop); returns its box.
    pub fn center_box(&mut self, p: &Bx, d: &serde_json::value::RawValue, gain: &[Vec<f64>]) -> R<Vec<Iv>> {
        let (d, Fp::Krawczyk(b, sh, closed)): (Data, _) = (json::read(d, "fixed_point")?, self.fp.clone()) else {
            return Err("not a Krawczyk fixed point".into());
        };
        ensure!(d.gain.as_deref().unwrap_or_default() == gain, "the Krawczyk box is for another gain");
        self.krawczyk(p, &d, b, &sh, closed)
    }

    /// Checks one tile (s: 0 certified, 1 refuted).
    pub fn tile(&mut self, p: &Bx, rec: &json::Tile, s: usize, fig: &mut (Option<f64>, Vec<String>)) -> R<()> {
        ensure!(rec.covers.is_empty(), "this claim kind has no covers");
        let d: Data = rec.data.as_deref().map_or(Ok(Data::default()), |d| json::read(d, "tile data"))?;
        self.prove(p, &d, rec.refutation.as_ref(), s, fig)
    }

    fn prove(
        &mut self,
        p: &Bx,
        d: &Data,
        r: Option<&Refutation>,
        s: usize,
        fig: &mut (Option<f64>, Vec<String>),
    ) -> R<()> {
        let n = self.m.state.len();
        match (self.kind.as_str(), self.fp.clone(), r) {
            ("fixed-point", Fp::Exact(..), Some(Refutation::Residual(k))) => {
                // Components of f(x*, u*) − x* that are certainly nonzero on the tile.
                let (x, u) = self.rest(p, &d.gain, false)?;
                self.pl.run(&x.iter().map(Iv::outer).collect::<Bx>(), p, &u);
                let img = self.pl.image(self.pl.only(0)?, &inputs(x.clone(), p, &u));
                ensure!(!k.is_empty() && d.l.is_none() && k.iter().all(|i| *i < n), "schema: residual");
                for i in k {
                    let r = op(BOp::Sub, &img[*i], &x[*i]);
                    ensure!(r.pos(true) || r.neg(true), "residual {i}: not certainly nonzero");
                }
                Ok(())
            }
            ("fixed-point", Fp::Exact(..), None) if s == 0 => {
                ensure!(self.exact, "the fixed point's identity is not proved");
                Ok(())
            }
            ("fixed-point", Fp::Krawczyk(b, sh, closed), None) => self.krawczyk(p, d, b, &sh, closed).map(|_| ()),
            ("stable", fp, _) => {
                // J ⊇ D_x f at the fixed point: the exact one, or the Krawczyk box re-proved here.
                let (x, b) = match (fp, d.fixed_point.as_deref()) {
                    (Fp::Krawczyk(b, sh, c), Some(k)) if c == self.closed => {
                        ensure!(k.gain == d.gain, "the Krawczyk box is for another gain");
                        (self.krawczyk(p, k, b, &sh, c)?, b)
                    }
                    (Fp::Exact(..), None) if self.exact => (self.rest(p, &None, false)?.0, 0),
                    _ => return Err("the fixed point is not proved (or in another loop)".into()),
                };
                let rest = self.rest(p, &d.gain, self.closed)?.1;
                self.pl.run(&x.iter().map(Iv::outer).collect::<Bx>(), p, &rest);
                let img = self.pl.image(self.pl.only(b)?, &inputs(seed(&x, []), p, &rest));
                let j: Vec<Vec<Iv>> = img.iter().map(|d| (0..n).map(|k| d.di(k)).collect()).collect();
                if let Some(Refutation::Spectrum(sp)) = r {
                    // det(I ∓ J) < 0: a real eigenvalue beyond ±1.
                    let sign =
                        [("det(I - J) < 0", BOp::Sub), ("det(I + J) < 0", BOp::Add)].into_iter().find(|k| k.0 == sp);
                    let sign = sign.ok_or(format!("schema: unknown spectrum {sp:?}"))?.1;
                    let det = det(&(0..n)
                        .map(|a| (0..n).map(|b| op(sign, &Iv::int((a == b) as i64), &j[a][b])).collect())
                        .collect::<Vec<_>>());
                    ensure!(det.neg(true) && d.l.is_none(), "{sp}: not certainly");
                    return Ok(());
                }
                // Stein in the coordinates of P = LLᵀ: ‖Lᵀ J L⁻ᵀ‖₂ < λ iff λ²P − JᵀPJ ≻ 0.
                let (lm, lambda) = (d.l.clone().unwrap_or_default(), d.lambda.unwrap_or(f64::NAN));
                ensure!(r.is_none() && lm.len() == n && lm.iter().all(|r| r.len() == n), "schema: L, or a refutation");
                let ok = (0.0..=1.0).contains(&lambda)
                    && lower_factor(&lm).is_some_and(|(lt, t)| norm_below(&mat_mul(&lt, &mat_mul(&j, &t)), lambda));
                ensure!(
                    ok,
                    "Stein: λ <= 1, L lower triangular with a positive diagonal and |Lᵀ J L⁻ᵀ|_2 < λ not all proved"
                );
                fig.0 = Some(fig.0.unwrap_or(lambda).max(lambda));
                Ok(())
            }
            ("controllability", _, None) => {
                // M(P) and ∇_p M(P) (outer duals: parameters), met with M(c) + ∇_p M(P)·(P − c).
                let (mp, c) =
                    (self.minor(&seed(&ivs(p), []))?, p.iter().map(|s| [s[0] / 2.0 + s[1] / 2.0; 2]).collect::<Bx>());
                let mut mv = self.minor(&ivs(&c).into_iter().map(Dual::cst).collect::<Vec<_>>())?.v;
                for (k, s) in p.iter().enumerate() {
                    let dp = op(BOp::Sub, &Iv::new(s[0], s[1]), &Iv::point(c[k][0]));
                    mv = op(BOp::Add, &mv, &op(BOp::Mul, &mp.di(k), &dp));
                }
                let mut both = mv.clone();
                both.meet(&mp.v, &mv);
                let [a, b] = both.outer();
                ensure!(
                    d.gain.is_none() && (both.pos(true) || both.neg(true)),
                    "the minor [{a:e}, {b:e}] is not certainly nonzero"
                );
                let dec = |x: f64, up: bool| crate::num::decimal64(x, up, 10);
                fig.1.push(format!("minor in [{}, {}]", dec(a, false), dec(b, true)));
                Ok(())
            }
            _ => Err("this tile's refutation or status does not fit the claim".into()),
        }
    }

    /// The Krawczyk test of f_b − shift − x on the data's box; returns the box.
    fn krawczyk(&mut self, p: &Bx, d: &Data, b: usize, sh: &[Ex], closed: bool) -> R<Vec<Iv>> {
        let (x, m, y) =
            (d.bx.as_ref().ok_or("schema: box")?, d.mid.as_deref().unwrap_or(&[]), d.inverse.as_deref().unwrap_or(&[]));
        let (sh, rest) =
            (Pf::new(self.m, &[], &sh.iter().collect::<Vec<_>>())?.eval(&ivs(p)), self.rest(p, &d.gain, closed)?.1);
        ensure!(d.l.is_none() && d.fixed_point.is_none() && x.0.len() == sh.len(), "schema: Krawczyk data");
        periodic(&mut self.pl, &[b], &x.0, m, y, p, &rest, &sh, &mut |_, _| Ok(()))?;
        Ok(ivs(&x.0))
    }

    /// The chosen minor of [B, AB, …] at (x*(p), u*(p)) as a dual along the parameters: A and B
    /// over nested duals (inner: x and u), the equilibrium's parameter derivatives carried in.
    fn minor(&mut self, pv: &[D]) -> R<D> {
        let (n, nu, e) = (self.m.state.len(), self.m.inputs.len(), self.xu.eval(pv));
        let lift = |d: &D, i: Option<usize>| {
            let v = i.map_or_else(|| Dual::cst(d.v.clone()), |i| Dual::var(d.v.clone(), i, n + nu));
            Dual { v, d: d.d.iter().map(|x| Dual::cst(x.clone())).collect() }
        };
        let mut x: Vec<Dual<D>> =
            (0..n).map(|i| lift(&e[i], Some(i))).chain(pv.iter().map(|d| lift(d, None))).collect();
        x.extend((n..n + nu).map(|i| lift(&e[i], Some(i))));
        let xi: Vec<Iv> = e.iter().map(|d| d.v.clone()).collect();
        self.pl.run(
            &xi[..n].iter().map(Iv::outer).collect::<Bx>(),
            &pv.iter().map(|d| d.v.outer()).collect::<Bx>(),
            &xi[n..],
        );
        let img = self.pl.image(self.pl.only(0)?, &x);
        let entry = |i: usize, j: usize| Dual { v: img[i].v.di(j), d: img[i].d.iter().map(|x| x.di(j)).collect() };
        let a: Vec<Vec<D>> = (0..n).map(|i| (0..n).map(|j| entry(i, j)).collect()).collect();
        let mut blk: Vec<Vec<D>> = (0..n).map(|i| (0..nu).map(|j| entry(i, n + j)).collect()).collect();
        let mut cols: Vec<Vec<D>> = vec![Vec::new(); n];
        for _ in 0..n {
            cols.iter_mut().zip(&blk).for_each(|(c, r)| c.extend(r.iter().cloned()));
            blk = mat_mul(&a, &blk);
        }
        Ok(det(&cols.iter().map(|r| self.columns.iter().map(|c| r[c - 1].clone()).collect()).collect::<Vec<_>>()))
    }
}

/// Proves exactly that branch `bi` maps the state x (expressions of the parameters) to itself,
/// for the inputs u (open loop) or u* + K(x − x*) with free gains K (closed), in the state space
/// with roots replaced by their forms.
pub fn fixed_identity(m: &Model, bi: usize, closed: bool, x: &[Ex], u: &[Ex]) -> R<()> {
    let pl = compile(m, None, true, closed, &[], false)?;
    let (n, u) = (m.state.len(), if closed { &[][..] } else { u });
    reset();
    let pv: Vec<Sym> = (0..m.params.len()).map(|i| Sym::var(n + i)).collect();
    let c = Pf::new(m, &[], &x.iter().chain(u).collect::<Vec<_>>())?.eval(&pv);
    let mut inputs: Vec<Sym> = c[..n].iter().chain(&pv).chain(&c[n..]).cloned().collect();
    inputs.extend((inputs.len()..pl.b.p.n_in).map(Sym::var));
    let w = pl.image(bi, &inputs);
    ensure!(
        (0..n).all(|i| Sym::equal(&w[i], &c[i]) == Some(true)),
        "the point is not proved a fixed point of branch {}",
        m.branches[bi].name
    );
    Ok(())
}
