//! The claims (`certificate-format.md`, "Claims"): a claim's spec read, its statement and
//! identities derived; its tiles decoded from the request's parameter box; every tile's status
//! re-derived — a certified tile passes every leaf rule and tile condition, a refuted one
//! carries a refutation that is re-proved (witnesses, a non-negative bound, a periodic orbit),
//! an undecided one claims nothing and records nothing — and the claim's status and
//! outcomes recomputed, with the leaf rules of `decrease`, `invariance`, `contraction` and
//! `attraction` (`fixed` has the kinds without covers).

use crate::eval::{compile, derivative, inputs, prove, show_iv, Bld, Cs, Place, Prog, S};
use crate::fixed::{fixed_identity, periodic, Fixed};
use crate::json::{self, Refutation};
use crate::linalg::{lower_factor, mat_mul, norm_below};
use crate::model::{BOp, Con, Ex, Fn1, Model};
use crate::num::{bound, fun, op, Dual, Iv, Num};
use crate::tree::{decode, meets, pathname, show, split, Bx, Tree};
use serde::Deserialize;
use serde_json::value::RawValue;

type R<T> = Result<T, String>;

/// What a valid claim established: its name, kind, status, the certified, refuted and
/// undecided parameter boxes, and the key figures re-proved.
#[derive(Clone, Debug)]
pub struct Report {
    pub name: String,
    pub kind: String,
    pub status: &'static str,
    pub outcomes: [Vec<Bx>; 3],
    pub figures: Vec<String>,
}

const STATUS: [&str; 3] = ["certified", "refuted", "undecided"];
pub const ANY: &str = "for every parameter value in a certified tile";
/// How many times a leaf that fails its rule is halved to prove it (local refinement).
const REFINE: u32 = 7;

/// Expressions of the parameters (after the inputs `pre`), compiled once.
pub struct Pf(Prog, Vec<S>);

impl Pf {
    pub fn new(m: &Model, pre: &[&str], exprs: &[&Ex]) -> R<Pf> {
        let mut b = Bld::params(m, pre);
        let out = exprs.iter().map(|e| b.ex(e)).collect::<R<_>>()?;
        Ok(Pf(b.p, out))
    }
    pub fn eval<T: Num>(&self, inputs: &[T]) -> Vec<T> {
        let mut vals = Vec::new();
        self.0.eval(inputs, &mut vals);
        self.1.iter().map(|s| vals[*s].clone()).collect()
    }
}

pub fn ivs(bx: &[[f64; 2]]) -> Vec<Iv> {
    bx.iter().map(|s| Iv::new(s[0], s[1])).collect()
}

/// Duals seeded on `x` (one direction each), then constants.
pub fn seed(x: &[Iv], rest: impl IntoIterator<Item = Iv>) -> Vec<Dual<Iv>> {
    let v = x.iter().enumerate().map(|(i, v)| Dual::var(v.clone(), i, x.len()));
    v.chain(rest.into_iter().map(Dual::cst)).collect()
}

/// The model's inputs on the parameter box p: a closed loop's gain, else an open-loop model's
/// equilibrium input u*(p) (none without inputs).
fn external(m: &Model, gain: &[Iv], p: &Bx) -> R<Vec<Iv>> {
    match &m.eq {
        _ if !gain.is_empty() => Ok(gain.to_vec()),
        Some(q) if !m.inputs.is_empty() => Ok(Pf::new(m, &[], &q.input.iter().collect::<Vec<_>>())?.eval(&ivs(p))),
        _ => Ok(Vec::new()),
    }
}

/// Local refinement: a leaf that fails its rule is halved (widest side) up to `depth` times.
fn refine(bx: &Bx, depth: u32, f: &mut dyn FnMut(&Bx) -> R<()>) -> R<()> {
    let Err(e) = f(bx) else { return Ok(()) };
    let w = |d: &usize| if bx[*d][0] == bx[*d][1] { -1.0 } else { bx[*d][1] - bx[*d][0] };
    match (0..bx.len()).max_by(|a, b| w(a).total_cmp(&w(b))).and_then(|d| split(bx, d)).filter(|_| depth > 0) {
        Some((l, u)) if refine(&l, depth - 1, f).is_ok() && refine(&u, depth - 1, f).is_ok() => Ok(()),
        _ => Err(e),
    }
}

/// A place compiled for a claim: the domain and a set assumed in order (narrowing), constraints
/// at each branch's image, and the claim's extra slots per branch (V' − V, or the image located
/// at every place) and at the point.
#[derive(Clone)]
struct Site<'m> {
    pl: Place<'m>,
    img: Vec<Vec<Cs>>,
    x: Vec<Vec<S>>,
    px: Vec<S>,
    /// Buffers for the images of a box (dual numbers) and of its midpoint.
    buf: (Vec<Dual<Iv>>, Vec<Iv>),
}

fn site<'m>(m: &'m Model, chart: Option<usize>, closed: bool, set: &[Con], img: &[Con]) -> R<Site<'m>> {
    let mut pl = compile(m, chart, false, closed, &m.domain.iter().chain(set).cloned().collect::<Vec<_>>(), true)?;
    let img = (0..pl.br.len()).map(|i| img.iter().map(|c| pl.con_at_image(i, c)).collect()).collect::<R<_>>()?;
    Ok(Site { x: vec![Vec::new(); pl.br.len()], pl, img, px: Vec::new(), buf: Default::default() })
}

/// A tile's ellipsoid E = {x : ‖Lᵀ(x − c)‖ ≤ r} (P = LLᵀ), with λ, T ⊇ L⁻ᵀ, the half-widths, the
/// gain and the returns of an attraction tile.
struct Ell {
    lt: Vec<Vec<Iv>>,
    t: Vec<Vec<Iv>>,
    r2: Iv,
    img_r2: Iv,
    radius: f64,
    lambda: Option<f64>,
    half: Option<Vec<f64>>,
    gain: Vec<Iv>,
    gain_rows: Vec<Vec<f64>>,
    returns: Option<i64>,
    fixed_point: Option<Box<RawValue>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EllData {
    #[serde(rename = "L")]
    l: Vec<Vec<f64>>,
    radius: f64,
    lambda: Option<f64>,
    half_widths: Option<Vec<f64>>,
    gain: Option<Vec<Vec<f64>>>,
    returns: Option<i64>,
    fixed_point: Option<Box<RawValue>>,
}

impl Ell {
    /// Reads the data and checks the tile conditions: 0 ≤ λ < 1 (λ given exactly where f must
    /// contract), r > 0, L lower triangular with a positive diagonal (so P = LLᵀ ≻ 0, with no
    /// proof needed).
    fn read(d: Option<&RawValue>, m: &Model, closed: bool, attraction: bool, contracts: bool) -> R<Ell> {
        let d: EllData = json::read(d.ok_or("tile condition: no tile data")?, "tile data")?;
        let (n, gain) = (m.state.len(), d.gain.unwrap_or_default());
        let ok = gain.len() == if closed { m.inputs.len() } else { 0 } && gain.iter().all(|r| r.len() == n);
        ensure!(ok && (attraction || d.returns.is_none()), "schema: gain, returns");
        let hw = d.half_widths.as_ref().is_none_or(|h| h.len() == n && h.iter().all(|x| x.is_finite() && *x >= 0.0));
        ensure!(d.l.len() == n && d.l.iter().all(|r| r.len() == n) && hw, "schema: L, half_widths");
        ensure!(d.lambda.is_some() == contracts, "schema: lambda is given exactly where f must contract");
        let ok = d.lambda.is_none_or(|l| (0.0..1.0).contains(&l)) && d.radius > 0.0 && d.radius.is_finite();
        ensure!(ok, "tile condition 0 <= λ < 1, r > 0 fails");
        let (lt, t) = lower_factor(&d.l).ok_or("tile condition: L is not lower triangular with a positive diagonal")?;
        let (r2, gain_rows) = (op(BOp::Mul, &Iv::point(d.radius), &Iv::point(d.radius)), gain);
        let gain = gain_rows.concat().iter().map(|x| Iv::point(*x)).collect();
        let (half, returns, fixed_point) = (d.half_widths, d.returns, d.fixed_point);
        let img_r2 = r2.clone();
        Ok(Ell { lt, t, r2, img_r2, radius: d.radius, lambda: d.lambda, half, gain, gain_rows, returns, fixed_point })
    }
    /// A basin's shell: the ellipsoid of factor L and radius r whose image must lie in the ball
    /// of radius `image`, with the gain of `of`.
    fn shell(l: &[Vec<f64>], radius: f64, image: f64, half: Option<Vec<f64>>, of: &Ell) -> R<Ell> {
        let (lt, t) = lower_factor(l).ok_or("tile condition: L is not lower triangular with a positive diagonal")?;
        let sq = |x: f64| op(BOp::Mul, &Iv::point(x), &Iv::point(x));
        let (gain, gain_rows) = (of.gain.clone(), of.gain_rows.clone());
        let (r2, img_r2, lambda, returns, fixed_point) = (sq(radius), sq(image), None, None, of.fixed_point.clone());
        Ok(Ell { lt, t, r2, img_r2, radius, lambda, half, gain, gain_rows, returns, fixed_point })
    }
    /// ‖y‖² − r² for ellipsoid coordinates y.
    fn ball(&self, y: &[Iv]) -> Iv {
        let sq = y.iter().fold(Iv::int(0), |s, v| {
            let mut q = Iv::int(0);
            q.powi(v, 2);
            op(BOp::Add, &s, &q)
        });
        op(BOp::Sub, &sq, &self.r2)
    }
    /// V(x) − r² = ‖Lᵀ(x − c)‖² − r².
    fn v(&self, x: &[Iv], c: &[Iv]) -> Iv {
        let z: Vec<Vec<Iv>> = x.iter().zip(c).map(|(a, b)| vec![op(BOp::Sub, a, b)]).collect();
        self.ball(&mat_mul(&self.lt, &z).concat())
    }
}

/// Where an ellipsoid's centre is: exact expressions of the parameters, or the box of a
/// Krawczyk fixed-point claim on the tile (re-proved there).
enum Center<'m> {
    Exact(Vec<Ex>, Pf),
    Krawczyk(String, Box<Fixed<'m>>),
}

/// A contraction spec, compiled at the state space with the domain (its `nd` constraints) and
/// then the set `inside` assumed, and the domain at the image.
struct Contr<'m> {
    name: String,
    contracts: bool,
    center: Center<'m>,
    branch: usize,
    inside: Option<usize>,
    closed: bool,
    site: Site<'m>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ContrSpec {
    center: Option<Vec<Ex>>,
    #[serde(rename = "fixed-point")]
    fixed_point: Option<String>,
    branch: String,
    inside: Option<String>,
    #[serde(rename = "loop")]
    lp: Loop,
}

#[derive(Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
pub enum Loop {
    Open,
    Closed,
}

impl<'m> Contr<'m> {
    fn read(m: &'m Model, name: &str, s: &RawValue, contracts: bool, all: &'m [json::Claim]) -> R<Contr<'m>> {
        let s: ContrSpec = json::read(s, "spec")?;
        let (branch, closed) = (m.branch(&s.branch).ok_or("unknown branch")?, s.lp == Loop::Closed);
        let center = match (s.center, s.fixed_point) {
            (Some(c), None) if c.len() == m.state.len() => {
                let pf = Pf::new(m, &[], &c.iter().collect::<Vec<_>>())?;
                Center::Exact(c, pf)
            }
            (None, Some(f)) => {
                let t = all.iter().find(|c| c.name == f && c.kind == "fixed-point");
                let fixed = Fixed::read(m, t.ok_or(format!("fixed-point: no fixed-point claim {f}"))?, all)?;
                ensure!(
                    fixed.centers(branch, closed),
                    "fixed-point: claim {f} is not a Krawczyk fixed point of this branch and loop without shift"
                );
                Center::Krawczyk(f, Box::new(fixed))
            }
            _ => return Err("schema: center (one expression per state variable) or fixed-point".into()),
        };
        let inside = s.inside.map(|i| m.set(&i).ok_or("unknown set")).transpose()?;
        let site = site(m, None, closed, inside.map_or(&[][..], |k| &m.sets[k].cons), &m.domain)?;
        Ok(Contr { name: name.into(), contracts, center, branch, inside, closed, site })
    }
    /// The centre over the tile: the exact one, or the Krawczyk box of the tile data, re-proved.
    fn center(&mut self, p: &Bx, e: &Ell) -> R<Vec<Iv>> {
        match &mut self.center {
            Center::Exact(_, pf) => {
                ensure!(e.fixed_point.is_none(), "schema: fixed_point data for an exact centre");
                Ok(pf.eval(&ivs(p)))
            }
            Center::Krawczyk(_, f) => {
                let d = e.fixed_point.as_deref().ok_or("schema: fixed_point: the centre's Krawczyk data")?;
                f.center_box(p, d, &e.gain_rows).map_err(|e| format!("the centre's fixed point: {e}"))
            }
        }
    }
    fn statement(&self, m: &Model) -> String {
        let set = self.inside.map_or("the domain".into(), |k| format!("the set {}", m.sets[k].name));
        let (c, b) = match &self.center {
            Center::Exact(c, _) => {
                let c: Vec<String> = c.iter().map(|e| e.to_string()).collect();
                (format!("c = ({})", c.join(", ")), &m.branches[self.branch].name)
            }
            Center::Krawczyk(f, _) => {
                let c = format!("c in the tile's Krawczyk box (the only one there, proved as for claim {f})");
                (c, &m.branches[self.branch].name)
            }
        };
        let what = if self.contracts {
            "f maps K into itself, and |f(x) - f(y)|_P <= λ |x - y|_P on K, with P = LLᵀ and λ < 1"
        } else {
            "and f maps K into itself"
        };
        format!("{ANY}: the part K in the domain of the ellipsoid {{x : |Lᵀ(x - c)|_2 <= r}} around the fixed point {c} lies in {set} and in branch {b}, {what}")
    }
    /// An exact center is a fixed point of the branch; every domain constraint is affine in the
    /// state.
    fn identities(&self, m: &Model) -> R<Vec<String>> {
        let mut out = Vec::new();
        if let Center::Exact(c, _) = &self.center {
            fixed_identity(m, self.branch, self.closed, c, m.eq.as_ref().map_or(&[][..], |e| &e.input))?;
            out.push(format!(
                "claim {}: the center is a fixed point of branch {}",
                self.name, m.branches[self.branch].name
            ));
        }
        let names: Vec<&str> = m.state.iter().map(|v| v.name.as_str()).collect();
        for c in &m.domain {
            let (what, mut b) = (
                format!("claim {}: the domain constraint {c} is affine in the state", self.name),
                Bld::params(m, &names),
            );
            let s = b.ex(&Ex::bin(BOp::Sub, &c.a, &c.b))?;
            ensure!(derivative(&b.p, s, s, names.len()), "{what}: not proved");
            out.push(what);
        }
        Ok(out)
    }
    /// The contraction cover of one tile, in the ellipsoid's coordinates y = Lᵀ(x − c): its root
    /// is [−r, r]ⁿ, which holds the ball ‖y‖ ≤ r; the center is in the domain; every leaf Y is
    /// `o` (‖Y‖ > r, or no point of c + T·Y in the domain) or `c` (on the states c + T·Y the
    /// branch certainly applies, the set and the domain at the image hold, and ‖Lᵀ J T‖₂ < λ).
    /// Each half-width hᵢ given has hᵢ‖Lᵢ‖ ≤ r (row i of L: the segment c + [−hᵢ, hᵢ]eᵢ lies in
    /// the ellipsoid) with the segment in the domain.
    fn cover(&mut self, cov: &Cover, p: &Bx, e: &Ell, ext: &[Iv]) -> R<Vec<Iv>> {
        let c = self.center(p, e)?;
        let (nd, s) = (self.site.pl.b.m.domain.len(), &mut self.site);
        ensure!(cov.root == vec![[-e.radius, e.radius]; c.len()], "the cover's root is not [-r, r]^n");
        s.pl.run(&c.iter().map(Iv::outer).collect::<Bx>(), p, ext);
        s.pl.holds(&s.pl.assumed[..nd], "the center in the domain")?;
        let states = |y: &[Iv]| -> Vec<Iv> {
            let ty = mat_mul(&e.t, &y.iter().map(|v| vec![v.clone()]).collect::<Vec<_>>()).concat();
            c.iter().zip(&ty).map(|(a, b)| op(BOp::Add, a, b)).collect()
        };
        for (i, h) in e.half.iter().flatten().enumerate() {
            // |Lᵀ t eᵢ| = |t| |row i of L| ≤ r for |t| ≤ h.
            let norm = e.lt.iter().fold(Iv::int(0), |acc, col| op(BOp::Add, &acc, &op(BOp::Mul, &col[i], &col[i])));
            let reach = op(BOp::Mul, &Iv::point(*h), &fun(Fn1::Sqrt, &norm));
            ensure!(
                reach.lt(&Iv::point(e.radius), false),
                "half-width {i}: {h:e} |L_{i}| = {} exceeds r",
                show_iv(&reach)
            );
            let mut seg: Vec<Iv> = c.clone();
            seg[i] = op(BOp::Add, &c[i], &Iv::new(-h, *h));
            s.pl.run(&seg.iter().map(Iv::outer).collect::<Bx>(), p, ext);
            s.pl.holds(&s.pl.assumed[..nd], &format!("half-width {i}: the segment in the domain"))?;
        }
        // The leaves are independent: checked in parallel, each thread with its own copy of the
        // evaluation site; the first failing leaf (in the cover's order) is reported.
        let (branch, leaves) = (self.branch, cov.tree.leaves().collect::<Vec<_>>());
        let check = |s: &mut Site, leaf: &crate::tree::Node| -> R<()> {
            let mut rule = |bx: &Bx| -> R<()> {
                let y = ivs(bx);
                if e.ball(&y).pos(true) {
                    return Ok(());
                }
                let x = states(&y);
                s.pl.run(&x.iter().map(Iv::outer).collect::<Bx>(), p, ext);
                if s.pl.outside(nd) {
                    return Ok(());
                }
                ensure!(leaf.c == b'c', "o: the box is not proved outside the ellipsoid or the domain");
                let k = s.pl.only(branch)?;
                s.pl.holds(&s.pl.assumed[nd..], "c: the set")?;
                s.pl.holds(&s.img[k], "c: the domain at the image")?;
                let xb: Vec<Iv> = x
                    .iter()
                    .map(|v| {
                        let [a, b] = v.outer();
                        Iv::new(a, b)
                    })
                    .collect();
                let j = s.pl.image_in(k, &inputs(seed(&xb, []), p, ext), &mut s.buf.0);
                let j: Vec<Vec<Iv>> = j.iter().map(|d| (0..x.len()).map(|i| d.di(i)).collect()).collect();
                let g = mat_mul(&e.lt, &mat_mul(&j, &e.t));
                if let Some(l) = e.lambda {
                    ensure!(norm_below(&g, l), "c: |Lᵀ J T|_2 < λ is not certain");
                    return Ok(());
                }
                // ellipsoid-invariance: the mean-value form around the states X̃ = c + T·ỹ of
                // the leaf's midpoint ỹ (certainly in the domain): every image of X ∩ D has
                // coordinates in Lᵀ(f(X̃) − c) + G(Y − ỹ), G = Lᵀ J T ∋ LᵀJ(ξ)L⁻ᵀ.
                let ym: Vec<Iv> = bx.iter().map(|[a, b]| Iv::point(a / 2.0 + b / 2.0)).collect();
                let xm = states(&ym);
                s.pl.run(&xm.iter().map(Iv::outer).collect::<Bx>(), p, ext);
                s.pl.holds(&s.pl.assumed[..nd], "c: the states of the midpoint in the domain")?;
                let col = |v: Vec<Iv>| v.into_iter().map(|x| vec![x]).collect::<Vec<_>>();
                let fz = s.pl.image_in(k, &inputs(xm, p, ext), &mut s.buf.1);
                let fz = fz.iter().zip(&c).map(|(a, b)| op(BOp::Sub, a, b)).collect();
                let dy = y.iter().zip(&ym).map(|(a, b)| op(BOp::Sub, a, b)).collect();
                let (lz, gy) = (mat_mul(&e.lt, &col(fz)).concat(), mat_mul(&g, &col(dy)).concat());
                let img: Vec<Iv> = lz.iter().zip(&gy).map(|(a, b)| op(BOp::Add, a, b)).collect();
                let sq = img.iter().fold(Iv::int(0), |s, v| op(BOp::Add, &s, &op(BOp::Mul, v, v)));
                let out = op(BOp::Sub, &sq, &e.img_r2);
                ensure!(out.neg(false), "c: the image is not certainly in the ellipsoid (mean-value form)");
                Ok(())
            };
            let at =
                |err| format!("contraction cover, leaf at {}, box {}: {err}", pathname(&leaf.path), show(&leaf.bx));
            refine(&leaf.bx, REFINE, &mut rule).map_err(at)
        };
        let parts = std::thread::available_parallelism().map_or(1, |n| n.get()).clamp(1, 16);
        let (size, site) = (leaves.len().div_ceil(parts).max(1), &*s);
        std::thread::scope(|sc| {
            let handles: Vec<_> = leaves
                .chunks(size)
                .map(|part| {
                    let (mut s, check) = (site.clone(), &check);
                    sc.spawn(move || part.iter().try_for_each(|leaf| check(&mut s, leaf)))
                })
                .collect();
            handles.into_iter().try_for_each(|h| h.join().unwrap_or_else(|_| Err("a leaf check panicked".into())))
        })?;
        Ok(c)
    }
}

/// A decoded cover.
struct Cover {
    place: Option<usize>,
    root: Bx,
    tree: Tree,
}

/// The peak rule: the coordinate `along` (its index per place), its places, at(p), the
/// majorants and their slopes over (along, parameters), and the sides' parts.
struct Peak {
    along: String,
    at_ex: Ex,
    places: Vec<Option<usize>>,
    ys: Vec<Option<usize>>,
    at: Pf,
    mpf: Pf,
    slope: [Option<usize>; 2],
    parts: [Side; 2],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Side {
    majorant: Ex,
    slope: Option<Ex>,
    remainder: Ex,
}

enum Kind<'m> {
    Decrease { v: String, bound: Ex, bpf: Pf, peak: Option<Box<Peak>> },
    Invariance,
    Contraction(Box<Contr<'m>>),
    Attraction { into: Box<Contr<'m>>, refute: Option<Vec<usize>> },
    Basin { into: Box<Contr<'m>>, shells: Box<Contr<'m>> },
    Fixed(Box<Fixed<'m>>),
}

/// A claim ready to check: its set and places (every chart, or the state space), a site per
/// place and one at the state space (witnesses, orbits), its kind, and the figures re-proved
/// (sup bound, min radius, max λ, max returns, notes).
pub struct Claim<'m> {
    m: &'m Model,
    pub name: String,
    j: &'m json::Claim,
    set: usize,
    places: Vec<Option<usize>>,
    sites: Vec<Site<'m>>,
    kind: Kind<'m>,
    fig: Figures,
}

/// The figures re-proved for a claim: sup bound, min radius, max λ, max returns, notes, and the
/// least half-widths of the ellipsoids along each state axis.
type Figures = (Option<rug::Float>, Option<f64>, Option<f64>, Option<u32>, Vec<String>, Option<Vec<f64>>);

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BoxSpec {
    set: String,
    places: Vec<String>,
    function: Option<String>,
    bound: Option<Ex>,
    peak: Option<PeakSpec>,
    into: Option<String>,
    refute: Option<RefuteSpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BasinSpec {
    into: String,
}

/// A basin tile's data: the shells' shape L, their radii R₀, …, R_N (the prover's decrease;
/// nothing needs it), N, the half-widths of the outermost, and the contracting ellipsoid's data.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BasinData {
    #[serde(rename = "L")]
    l: Vec<Vec<f64>>,
    radii: Vec<f64>,
    returns: usize,
    half_widths: Vec<f64>,
    into: Box<RawValue>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PeakSpec {
    along: String,
    at: Ex,
    below: Side,
    above: Side,
    places: Vec<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RefuteSpec {
    branches: Vec<String>,
    #[allow(dead_code)]
    seed: Vec<Ex>,
}

/// Reads a claim (spec, places) and compiles what it evaluates; `all` are the certificate's
/// claims (for `into` and `fixed-point` references).
pub fn read<'m>(m: &'m Model, j: &'m json::Claim, all: &'m [json::Claim]) -> R<Claim<'m>> {
    let (kind, fig) = (j.kind.as_str(), Default::default());
    let mut c = Claim {
        m,
        name: j.name.clone(),
        j,
        set: 0,
        places: Vec::new(),
        sites: Vec::new(),
        kind: Kind::Invariance,
        fig,
    };
    if kind == "basin" {
        let s: BasinSpec = json::read(&j.spec, "spec")?;
        let t = all.iter().find(|x| x.name == s.into && x.kind == "contraction");
        let t = t.ok_or(format!("into: the contraction claim {} is not in this certificate", s.into))?;
        let into = Contr::read(m, &s.into, &t.spec, true, all)?;
        let shells = Box::new(Contr::read(m, &s.into, &t.spec, false, all)?);
        c.kind = Kind::Basin { into: Box::new(into), shells };
        return Ok(c);
    }
    if kind == "contraction" || kind == "ellipsoid-invariance" {
        c.kind = Kind::Contraction(Box::new(Contr::read(m, &c.name, &j.spec, kind == "contraction", all)?));
        return Ok(c);
    } else if ["fixed-point", "stable", "controllability"].contains(&kind) {
        c.kind = Kind::Fixed(Box::new(Fixed::read(m, j, all)?));
        return Ok(c);
    }
    let s: BoxSpec = json::read(&j.spec, "spec")?;
    let has = [s.function.is_some() && s.bound.is_some(), s.peak.is_some(), s.into.is_some(), s.refute.is_some()];
    let ok = match kind {
        "decrease" => has[0] && !has[2] && !has[3],
        "attraction" => has[2] && !has[0] && !has[1] && s.function.is_none() && s.bound.is_none(),
        "invariance" => !has.contains(&true) && s.function.is_none() && s.bound.is_none(),
        _ => return Err(format!("unknown claim kind {kind:?}")),
    };
    ensure!(ok, "schema: the spec of a {kind} claim");
    c.set = m.set(&s.set).ok_or("unknown set")?;
    c.places = m.places();
    ensure!(s.places.iter().map(|p| m.place(p)).collect::<R<Vec<_>>>()? == c.places, "places are not every chart");
    let into = match &s.into {
        Some(i) => {
            let t = all.iter().find(|x| x.name == *i && x.kind == "contraction");
            Some(Box::new(Contr::read(
                m,
                i,
                &t.ok_or(format!("into: the contraction claim {i} is not in this certificate"))?.spec,
                true,
                all,
            )?))
            .filter(|c| matches!(c.center, Center::Exact(..)))
            .map(Some)
            .ok_or("into: an attraction's ellipsoid has an exact centre")?
        }
        None => None,
    };
    let (closed, cons) = (into.as_ref().is_some_and(|i| i.closed), &m.sets[c.set].cons);
    let img: Vec<Con> = m.domain.iter().chain(cons).cloned().collect();
    // One site per place, then the state space's (for witnesses and orbits).
    c.sites = c.places.iter().chain([&None]).map(|p| site(m, *p, closed, cons, &img)).collect::<R<_>>()?;
    if let (Some(v), Some(bound)) = (s.function, s.bound) {
        for site in &mut c.sites {
            site.x = (0..site.pl.br.len()).map(|i| site.pl.change(i, &v).map(|d| vec![d])).collect::<R<_>>()?;
            site.px = vec![site.pl.at_point(&bound)?];
            for side in s.peak.iter().flat_map(|p| [&p.below, &p.above]) {
                site.px.push(site.pl.at_point(&side.remainder)?);
            }
        }
        let peak = s.peak.map(|pk| peak(&c, pk).map(Box::new)).transpose()?;
        c.kind = Kind::Decrease { bpf: Pf::new(m, &[], &[&bound])?, v, bound, peak };
    } else if let Some(into) = into {
        // At each image, the coordinates of every place (to locate it).
        for site in &mut c.sites {
            for (i, t) in (0..site.pl.br.len()).flat_map(|i| c.places.iter().map(move |t| (i, t))) {
                let coords: Vec<Ex> = t.map_or_else(
                    || m.state.iter().map(|v| Ex::Var(v.name.clone())).collect(),
                    |k| m.charts[k].inverse.clone(),
                );
                site.x[i].extend(coords.iter().map(|e| site.pl.at_image(i, e)).collect::<R<Vec<_>>>()?);
            }
        }
        let bs = s.refute.map(|r| {
            r.branches.iter().map(|b| m.branch(b).ok_or(format!("unknown branch {b}"))).collect::<R<Vec<_>>>()
        });
        let refute = bs.transpose()?.filter(|b| !b.is_empty());
        c.kind = Kind::Attraction { into, refute };
    }
    Ok(c)
}

fn peak(c: &Claim, pk: PeakSpec) -> R<Peak> {
    let (m, along) = (c.m, pk.along);
    let places = pk.places.iter().map(|p| m.place(p)).collect::<R<Vec<_>>>()?;
    ensure!(crate::model::unique(&pk.places) && places.iter().all(|p| c.places.contains(p)), "peak: places");
    let ys = c.places.iter().map(|p| m.coords(*p).iter().position(|n| **n == along)).collect();
    let parts = [pk.below, pk.above];
    let mut list: Vec<&Ex> = parts.iter().map(|s| &s.majorant).collect();
    let slope = [0, 1].map(|k| parts[k].slope.as_ref().map(|e| list.push(e)).map(|_| list.len() - 1));
    let (at, mpf) = (Pf::new(m, &[], &[&pk.at])?, Pf::new(m, &[&along], &list)?);
    Ok(Peak { along, at_ex: pk.at, places, ys, at, mpf, slope, parts })
}

impl<'m> Claim<'m> {
    /// The claim's text (the certificate's `statement` must equal it).
    pub fn statement(&self) -> String {
        let set = self.m.sets.get(self.set).map_or("", |s| &s.name);
        match &self.kind {
            Kind::Decrease { v, bound: b, .. } => {
                format!("{ANY} and every state x of the set {set}: {v}(f(x)) - {v}(x) <= {b}, and {b} < 0")
            }
            Kind::Invariance => format!("{ANY}: f maps the set {set} into itself"),
            Kind::Contraction(c) => c.statement(self.m),
            Kind::Fixed(f) => f.statement(),
            Kind::Attraction { into, .. } => {
                format!("{ANY}: every orbit of f from the set {set} enters the contracting ellipsoid of claim {} within N returns", into.name)
            }
            Kind::Basin { into, .. } => {
                let i = &into.name;
                format!("{ANY}: every orbit of f from the part K in the domain of the ellipsoid {{x : |Lᵀ(x - c)|_2 <= R}}, c the centre of claim {i}, enters the contracting ellipsoid of claim {i} within N returns, each in its branch with the branch's conditions met, and so converges to c")
            }
        }
    }

    /// The claim's identities, proved: the peak rule's decompositions at its places, its
    /// majorants at the peak and their slopes; the contraction's fixed center and affine domain.
    pub fn identities(&self) -> R<Vec<String>> {
        let (m, name, mut out) = (self.m, &self.name, Vec::new());
        // A basin rests on the identities of its contraction claim, proved in that claim's block.
        if let Kind::Contraction(c) = &self.kind {
            return c.identities(m);
        }
        let Kind::Decrease { v, bound, peak: Some(pk), .. } = &self.kind else { return Ok(out) };
        for p in &pk.places {
            let mut pl = compile(m, *p, true, false, &[], false)?;
            pl.b.obl.clear();
            for s in &pk.parts {
                let (mm, r) = (&s.majorant, &s.remainder);
                let (d, sum) = (pl.change(0, v)?, pl.at_point(&Ex::bin(BOp::Add, mm, r))?);
                pl.b.obl.push((format!("claim {name}: {v}' - {v} = ({mm}) + ({r}) at {}", m.place_name(*p)), d, sum));
            }
            out.extend(prove(&pl.b)?);
        }
        for s in &pk.parts {
            let (mm, mut b) = (&s.majorant, Bld::params(m, &[]));
            let a = b.ex(&pk.at_ex)?;
            let (l, r) = (b.with(&pk.along, a, mm)?, b.ex(bound)?);
            b.obl.push((format!("claim {name}: ({mm}) at {} = {} is {bound}", pk.along, pk.at_ex), l, r));
            out.extend(prove(&b)?);
            if let Some(e) = &s.slope {
                let (mut b, what) =
                    (Bld::params(m, &[&pk.along]), format!("claim {name}: d/d{} ({mm}) = {e}", pk.along));
                let (ms, es) = (b.ex(mm)?, b.ex(e)?);
                ensure!(derivative(&b.p, ms, es, 0), "identity {what:?} does not hold");
                out.push(what);
            }
        }
        Ok(out)
    }

    /// Checks the claim's record (`params`: the request's box; `partial`: a shard's certificate,
    /// whose `s` tiles are another shard's and claim nothing).
    pub fn check(&mut self, params: &Bx, partial: bool) -> R<Report> {
        let (j, mine) = (self.j, self.statement());
        ensure!(j.statement == mine, "statement {:?} is not the checker's {mine:?}", j.statement);
        ensure!(j.tiles.root.0 == *params, "the tiles' root is not the request's parameter box");
        let tree = decode(params, &j.tiles.tree, "crus")?;
        ensure!(
            partial || tree.leaves().all(|l| l.c != b's'),
            "an s tile (another shard's) in a certificate of a whole run"
        );
        let (records, leaves) = (&j.tiles.records, tree.leaves().filter(|l| l.c != b's').collect::<Vec<_>>());
        ensure!(leaves.len() == records.len(), "{} tile records for {} tiles", records.len(), leaves.len());
        let mut out: [Vec<Bx>; 3] = Default::default();
        for (i, (leaf, rec)) in leaves.iter().zip(records).enumerate() {
            let s = b"cru".iter().position(|c| *c == leaf.c).unwrap_or(2);
            ensure!(
                rec.status == STATUS[s],
                "tile {i}: status {:?} but tree letter {}",
                rec.status,
                char::from(leaf.c)
            );
            ensure!(s == 1 || rec.refutation.is_none(), "tile {i}: a refutation in a tile that is not refuted");
            ensure!(s == 0 || rec.covers.is_empty(), "tile {i}: covers in a tile that is not certified");
            // An undecided tile claims nothing, so it records nothing to check.
            ensure!(s != 2 || rec.data.is_none(), "tile {i}: data in an undecided tile");
            let r = match &mut self.kind {
                _ if s == 2 => Ok(()),
                Kind::Fixed(f) => {
                    let mut fig = (self.fig.2, std::mem::take(&mut self.fig.4));
                    let r = f.tile(&leaf.bx, rec, s, &mut fig);
                    (self.fig.2, self.fig.4) = fig;
                    r
                }
                _ => self.tile(&leaf.bx, rec, s),
            };
            r.map_err(|e| format!("tile {i} (parameters {}): {e}", show(&leaf.bx)))?;
            match out[s].last_mut() {
                Some(l) if l[0][1] == leaf.bx[0][0] && l[1..] == leaf.bx[1..] => l[0][1] = leaf.bx[0][1],
                _ => out[s].push(leaf.bx.clone()),
            }
        }
        let st = if !out[1].is_empty() { 1 } else { 2 * usize::from(!out[2].is_empty()) };
        ensure!(j.status == STATUS[st], "status {:?}, but the tiles make it {}", j.status, STATUS[st]);
        for (k, o) in [&j.outcomes.certified, &j.outcomes.refuted, &j.outcomes.undecided].iter().enumerate() {
            let boxes = out[k].iter().map(|b| show(b)).collect::<Vec<_>>().join(", ");
            ensure!(o.iter().map(|b| &b.0).eq(out[k].iter()), "outcomes.{} are not the tiles' ({boxes})", STATUS[k]);
        }
        let (sup, radius, lambda, returns, mut figures, half) = std::mem::take(&mut self.fig);
        figures.extend(sup.iter().map(|s| format!("bound <= {} on every certified tile", bound(s, true))));
        let dec = |x: f64, up: bool| crate::num::decimal64(x, up, 10);
        figures.extend(match (radius, lambda) {
            (Some(r), Some(l)) => Some(format!("radius >= {}, λ <= {}", dec(r, false), dec(l, true))),
            (None, Some(l)) => Some(format!("spectral radius < {} on every certified tile", dec(l, true))),
            (Some(r), None) => Some(format!("radius >= {}", dec(r, false))),
            _ => None,
        });
        figures.extend(returns.map(|n| format!("N = {n} returns")));
        let names = self.m.state.iter().map(|v| v.name.as_str());
        let hw: Vec<String> =
            half.iter().flatten().zip(names).map(|(h, v)| format!("{v} {}", dec(*h, false))).collect();
        figures.extend((!hw.is_empty()).then(|| format!("half-widths >= ({})", hw.join(", "))));
        Ok(Report { name: self.name.clone(), kind: j.kind.clone(), status: STATUS[st], outcomes: out, figures })
    }

    /// Checks one tile for its status s (0 certified, 1 refuted, 2 undecided).
    fn tile(&mut self, p: &Bx, rec: &json::Tile, s: usize) -> R<()> {
        let m = self.m;
        if let Kind::Basin { into, shells } = &mut self.kind {
            return basin_tile(m, into, shells, p, rec, s, &mut self.fig);
        }
        // The leaf letters of a certified tile's covers: only proved ones.
        let (first, letters, n) = match &self.kind {
            Kind::Decrease { peak, .. } => (0, if peak.is_some() { "obm" } else { "ob" }, self.places.len()),
            Kind::Invariance => (0, "ob", self.places.len()),
            Kind::Contraction(_) => (1, "", 1),
            _ => (1, "oka", 1 + self.places.len()),
        };
        ensure!(s == 1 || rec.covers.len() == n, "{} covers, expected {n}", rec.covers.len());
        let mut cv = Vec::new();
        for (k, j) in rec.covers.iter().enumerate() {
            let (place, ranked) = (if k < first { None } else { self.places[k - first] }, k >= first && first == 1);
            let mut tree = decode(&j.root.0, &j.tree, if k < first { "oc" } else { letters })?;
            match (&j.ranks, ranked) {
                (None, false) => {}
                (Some(r), true) => tree.rank(r)?,
                _ => return Err("schema: ranks are given exactly for the place covers of attraction".into()),
            }
            let root = m.place_root(place);
            let name = if k < first { "ellipsoid" } else { m.place_name(place) };
            let ok = j.place == name && (k < first || Some(&j.root.0) == root.as_ref());
            ensure!(ok, "cover {k}: place {} and root {} are not {name} and its box", j.place, show(&j.root.0),);
            cv.push(Cover { place, root: j.root.0.clone(), tree });
        }
        let data = rec.data.as_deref();
        let cond: R<Option<Ell>> = match &self.kind {
            Kind::Decrease { bpf, .. } => {
                let b = bpf.eval(&ivs(p)).remove(0);
                if s == 0 && b.neg(true) && self.fig.0.as_ref().is_none_or(|x| b.hi > *x) {
                    self.fig.0 = Some(b.hi.clone());
                }
                // A certified tile needs the bound negative; a refuted one carries its own proof
                // (a witness, or a parameter where the bound is ≥ 0).
                (s != 0 || b.neg(true))
                    .then_some(None)
                    .ok_or(format!("tile condition sup bound < 0 fails: bound {}", show_iv(&b)))
            }
            Kind::Contraction(c) | Kind::Attraction { into: c, .. } => {
                Ell::read(data, m, c.closed, n > 1, c.contracts).map(Some)
            }
            _ => Ok(None),
        };
        ensure!(first == 1 || data.is_none(), "schema: tile data must be null");
        // The inputs after the parameters: the gain (closed loop) or u*(p) (open loop).
        let ext = external(m, cond.as_ref().ok().and_then(|c| c.as_ref()).map_or(&[], |e| &e.gain), p)?;
        if s == 1 {
            return self.refuted(p, rec.refutation.as_ref(), cond?, &ext);
        }
        let ell = cond?;
        if let Some(e) = &ell {
            self.fig.1 = Some(self.fig.1.unwrap_or(e.radius).min(e.radius));
            if let Some(l) = e.lambda {
                self.fig.2 = Some(self.fig.2.unwrap_or(l).max(l));
            }
            if matches!(self.kind, Kind::Contraction(_)) {
                // A tile without half-widths has 0 (its centre, proved in the domain).
                let h = e.half.clone().unwrap_or_else(|| vec![0.0; m.state.len()]);
                let least = self.fig.5.take().unwrap_or_else(|| h.clone());
                self.fig.5 = Some(least.iter().zip(&h).map(|(a, b)| a.min(*b)).collect());
            }
        }
        let center = match (&mut self.kind, &ell) {
            (Kind::Contraction(c), Some(e)) => return c.cover(&cv[0], p, e, &ext).map(|_| ()),
            (Kind::Attraction { into, .. }, Some(e)) => into.cover(&cv[0], p, e, &ext)?,
            _ => Vec::new(),
        };
        let trees: Vec<(Option<usize>, &Bx, &Tree)> = cv[first..].iter().map(|c| (c.place, &c.root, &c.tree)).collect();
        let e = ell.as_ref().map(|e| (e, &center[..]));
        for (k, c) in cv[first..].iter().enumerate() {
            for leaf in c.tree.leaves() {
                let mut rule = |bx: &Bx| self.leaf(k, leaf.c, leaf.rank, bx, p, &ext, e, &trees);
                let (pn, path, lb) = (m.place_name(c.place), pathname(&leaf.path), show(&leaf.bx));
                let at =
                    |e| format!("cover {} ({pn}), leaf {:?} at {path}, box {lb}: {e}", k + first, char::from(leaf.c));
                refine(&leaf.bx, REFINE, &mut rule).map_err(at)?;
            }
        }
        if let Some(e) = &ell {
            // A leaf of rank n enters the ellipsoid within n returns (n + 1 if some rank is 0).
            let ranks: Vec<u32> =
                trees.iter().flat_map(|t| t.2.leaves().filter(|l| l.c == b'a').map(|l| l.rank)).collect();
            let n = ranks.iter().max().map_or(0, |r| r + u32::from(ranks.contains(&0)));
            let returns = e.returns.ok_or("schema: a certified attraction tile gives its returns")?;
            ensure!(returns >= i64::from(n), "returns {returns} is below the ranks' bound {n}");
            self.fig.3 = Some(self.fig.3.unwrap_or(0).max(n));
        }
        Ok(())
    }

    /// One leaf rule of place cover k of a box claim.
    #[allow(clippy::too_many_arguments)]
    fn leaf(
        &mut self,
        k: usize,
        c: u8,
        rank: u32,
        bx: &Bx,
        p: &Bx,
        ext: &[Iv],
        ell: Option<(&Ell, &[Iv])>,
        trees: &[(Option<usize>, &Bx, &Tree)],
    ) -> R<()> {
        let m = self.m;
        self.sites[k].pl.run(bx, p, ext);
        let (site, v) = (&self.sites[k], |s: S| self.sites[k].pl.v(s));
        let pl = &site.pl;
        if pl.outside(pl.assumed.len()) {
            return Ok(());
        }
        match (c, &self.kind) {
            (b'k', _) => {
                let (e, center) = ell.ok_or("no ellipsoid")?;
                let d = e.v(&pl.state.iter().map(|s| v(*s).clone()).collect::<Vec<_>>(), center);
                ensure!(d.neg(false), "k: sup V - r^2 = {} > 0", show_iv(&d));
                Ok(())
            }
            (b'b', Kind::Decrease { .. }) => pl.branches()?.into_iter().try_for_each(|i| {
                let (d, b) = (v(site.x[i][0]), v(site.px[0]));
                ensure!(
                    pl.valid(i).is_ok() && d.lt(b, false),
                    "b: sup (V' - V) = {} > inf bound = {}, or a requires fails",
                    show_iv(d),
                    show_iv(b)
                );
                Ok(())
            }),
            (b'b' | b'a', Kind::Invariance | Kind::Attraction { .. }) => pl.branches()?.into_iter().try_for_each(|i| {
                pl.valid(i)?;
                pl.holds(&site.img[i], &format!("branch {}, at the image", pl.name(i)))?;
                let mut at = 0;
                for (place, root, tree) in trees.iter().filter(|_| c == b'a') {
                    // The image located at the place, cut to its root; every leaf it meets.
                    let n = m.coords(*place).len();
                    let cut = |(s, r): (&S, &[f64; 2])| {
                        let [lo, hi] = v(*s).outer();
                        (!v(*s).is_empty() && lo.max(r[0]) <= hi.min(r[1])).then(|| [lo.max(r[0]), hi.min(r[1])])
                    };
                    let q: Option<Bx> = site.x[i][at..at + n].iter().zip(root.iter()).map(cut).collect();
                    at += n;
                    tree.meeting(&q.unwrap_or_default(), &mut |l| {
                        let (lc, pn, ok) = (
                            char::from(l.c),
                            m.place_name(*place),
                            l.c == b'o' || l.c == b'k' || (l.c == b'a' && l.rank < rank),
                        );
                        ensure!(
                            ok,
                            "a (rank {rank}): the image meets leaf {lc} (rank {}) at {} of {pn}",
                            l.rank,
                            pathname(&l.path)
                        );
                        Ok(())
                    })?;
                }
                Ok(())
            }),
            (b'm', Kind::Decrease { peak: Some(pk), .. }) => {
                let y = pk.ys[k]
                    .filter(|_| pk.places.contains(&self.places[k]))
                    .ok_or("m: not a place of the peak rule")?;
                ensure!(pl.branches()? == [0], "m: another branch than {} is possible", pl.name(0));
                pl.valid(0)?;
                let [alo, ahi] = pk.at.eval(&ivs(p)).remove(0).outer();
                // Below the peak (l ≤ sup A) the majorant rises on [l, sup A]; above (h ≥ inf A)
                // it falls on [inf A, h]; each remainder is ≤ 0 on the box.
                for (side, on, from, to) in [(0, bx[y][0] <= ahi, bx[y][0], ahi), (1, bx[y][1] >= alo, alo, bx[y][1])] {
                    let (r, part) = (v(site.px[1 + side]), &pk.parts[side]);
                    ensure!(!on || r.neg(false), "m: sup {} = {} > 0", part.remainder, show_iv(r));
                    let d = pk.mpf.eval(&seed(&[Iv::new(from, to)], ivs(p)));
                    let mut dm = d[side].di(0);
                    if let Some(s) = pk.slope[side] {
                        dm.meet(&d[side].di(0), &d[s].v);
                    }
                    let (mm, ok) = (&part.majorant, if side == 0 { dm.pos(false) } else { dm.neg(false) });
                    ensure!(!on || ok, "m: d({mm})/d{} = {} has the wrong sign", pk.along, show_iv(&dm));
                }
                Ok(())
            }
            _ => Err(format!("{}: the box is not proved outside the set", char::from(c))),
        }
    }

    /// Re-proves the refutation of a refuted tile: witnesses, a bound or a periodic orbit.
    fn refuted(&mut self, p: &Bx, r: Option<&Refutation>, ell: Option<Ell>, ext: &[Iv]) -> R<()> {
        let r = r.ok_or("a refuted tile has no refutation")?;
        let point = |x: &[f64]| x.iter().map(|x| [*x, *x]).collect::<Bx>();
        let in_tile = |x: &[f64]| meets(&point(x), p);
        let ws = if let Refutation::Witnesses(ws) = r { &ws[..] } else { &[] };
        ensure!(ws.len() <= 16, "{} witnesses, at most 16", ws.len());
        let (m, n, state) = (self.m, self.m.state.len(), self.places.len());
        match (r, &self.kind) {
            (Refutation::Bound(at), Kind::Decrease { bpf, .. }) => {
                let b = bpf.eval(&at.parameters.iter().map(|x| Iv::point(*x)).collect::<Vec<_>>()).remove(0);
                ensure!(
                    in_tile(&at.parameters) && b.pos(false),
                    "bound: B = {} is not certainly >= 0 in the tile",
                    show_iv(&b)
                );
            }
            (Refutation::Orbit { bx, mid, inverse }, Kind::Attraction { into, refute: Some(bs) }) => {
                // A periodic orbit of the branches bs in the set and outside the ellipsoid.
                let e = ell.ok_or("an orbit refutation needs the tile data")?;
                let Center::Exact(_, cpf) = &into.center else { return Err("into: the centre is not exact".into()) };
                let c = cpf.eval(&ivs(p));
                let mut ok = |pl: &Place, x: &[Iv]| {
                    pl.holds(&pl.assumed, "orbit: the domain and set")?;
                    ensure!(e.v(x, &c).pos(true), "orbit: a box is not certainly outside the ellipsoid");
                    Ok(())
                };
                let z = vec![Iv::int(0); n];
                periodic(&mut self.sites[state].pl, bs, &bx.0, mid, inverse, p, ext, &z, &mut ok)
                    .map_err(|e| format!("orbit: {e}"))?;
            }
            (Refutation::Witnesses(_), Kind::Decrease { .. } | Kind::Invariance) => {
                for w in ws {
                    let (xb, pb) = (point(&w.point), point(&w.parameters));
                    let k = self.places.iter().position(|pl| m.place_name(*pl) == w.place);
                    let k = k.ok_or(format!("witness: no place {:?}", w.place))?;
                    // A chart's point lies in the chart's box (where its map is proved).
                    ensure!(
                        in_tile(&w.parameters) && m.place_root(self.places[k]).is_some_and(|b| meets(&xb, &b)),
                        "witness: its parameters are not in the tile or its point not in the box of {}",
                        w.place
                    );
                    // The point in the state space: a point of the domain and the set whose every
                    // possible branch (one certainly applies) violates the claim.
                    let pl = &mut self.sites[k].pl;
                    pl.run(&xb, &pb, ext);
                    let xs: Bx = pl.state.iter().map(|s| pl.v(*s).outer()).collect();
                    let site = &mut self.sites[state];
                    site.pl.run(&xs, &pb, ext);
                    let (pl, vals) = (&site.pl, &site.pl.vals);
                    pl.holds(&pl.assumed, "witness: the domain and set")?;
                    let possible = pl.branches()?;
                    ensure!(
                        possible.iter().any(|i| pl.br[*i].guard.iter().all(|c| c.holds(vals))),
                        "witness: no guard certainly holds"
                    );
                    for i in possible {
                        let ok = match &self.kind {
                            Kind::Decrease { bpf, .. } => bpf.eval(&ivs(&pb))[0].lt(pl.v(site.x[i][0]), true),
                            _ => site.img[i].iter().any(|c| c.fails(vals)),
                        };
                        ensure!(
                            pl.valid(i).is_ok() && ok,
                            "witness: branch {} does not certainly violate the claim",
                            pl.name(i)
                        );
                    }
                }
                ensure!(!ws.is_empty(), "no witness");
            }
            _ => return Err("this claim kind is not refuted so".into()),
        }
        Ok(())
    }
}

/// A basin tile: the contracting ellipsoid E re-proved (cover 0); shell k (cover k) proved
/// mapped into the ball of the next radius by the `ellipsoid-invariance` rule; the innermost
/// ball inside E: ‖L_Eᵀ T‖₂ < r_E/R_N, T ⊇ L⁻ᵀ. An undecided tile claims nothing.
fn basin_tile(
    m: &Model,
    into: &mut Contr,
    shells: &mut Contr,
    p: &Bx,
    rec: &json::Tile,
    s: usize,
    fig: &mut Figures,
) -> R<()> {
    ensure!(s == 0, "a basin is never refuted");
    let d: BasinData = json::read(rec.data.as_deref().ok_or("tile condition: no tile data")?, "tile data")?;
    let e = Ell::read(Some(&d.into), m, into.closed, false, true)?;
    let n = d.radii.len();
    let ok =
        (2..=65).contains(&n) && d.returns == n - 1 && rec.covers.len() == n && d.half_widths.len() == m.state.len();
    ensure!(ok, "schema: radii, returns, covers, half_widths");
    ensure!(d.radii.iter().all(|r| r.is_finite() && *r > 0.0), "tile condition: the radii are not positive");
    let dims = m.state.len();
    ensure!(d.l.len() == dims && d.l.iter().all(|r| r.len() == dims), "schema: L is not n × n");
    ensure!(d.half_widths.iter().all(|h| h.is_finite() && *h >= 0.0), "schema: half_widths");
    let mut cv = Vec::new();
    for (k, j) in rec.covers.iter().enumerate() {
        let name = if k == 0 { "ellipsoid" } else { "shell" };
        ensure!(j.place == name && j.ranks.is_none(), "cover {k}: place {} is not {name}", j.place);
        let tree = decode(&j.root.0, &j.tree, "oc")?;
        cv.push(Cover { place: None, root: j.root.0.clone(), tree });
    }
    let ext = external(m, &e.gain, p)?;
    into.cover(&cv[0], p, &e, &ext)?;
    for (k, (cover, r)) in cv[1..].iter().zip(d.radii.windows(2)).enumerate() {
        let half = (k == 0).then(|| d.half_widths.clone());
        let shell = Ell::shell(&d.l, r[0], r[1], half, &e)?;
        shells.cover(cover, p, &shell, &ext).map_err(|err| format!("shell {}: {err}", k + 1))?;
    }
    let (_, t) = lower_factor(&d.l).ok_or("tile condition: L is not lower triangular with a positive diagonal")?;
    let ratio = op(BOp::Div, &Iv::point(e.radius), &Iv::point(d.radii[n - 1])).outer()[0];
    ensure!(
        norm_below(&mat_mul(&e.lt, &t), ratio),
        "tile condition: the innermost shell is not proved inside the contracting ellipsoid"
    );
    fig.3 = Some(fig.3.unwrap_or(0).max(d.returns as u32));
    let least = fig.5.take().unwrap_or_else(|| d.half_widths.clone());
    fig.5 = Some(least.iter().zip(&d.half_widths).map(|(a, b)| a.min(*b)).collect());
    Ok(())
}
