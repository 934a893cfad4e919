//! The evaluator: a place's expressions compiled once into one flat list of operations on
//! slots (names resolved at compile time, common subexpressions shared), evaluated over any
//! `Num` with buffers reused across boxes; narrowing by assumed constraints; and certified
//! roots (`certificate-format.md`, "Evaluation at a place"; `model-format.md`, `root`).
//!
//! **Roots.** `certify` returns T* only if for every point of the box (every slot value within
//! its enclosure) t* = sup{s ∈ [lo, hi] : g > 0 on (lo, s)} exists, g(t*) = 0 and t* ∈ T*:
//! on an interval T = [a, b] with sup g_t(T) < 0, the Newton image N = m − g(m)/g_t(T) lies in
//! the interior of T, so each g(x, ·) has exactly one zero z in T, z ∈ N, and g decreases on T
//! (g > 0 on [a, z)); g > 0 on (lo, a] is shown piecewise (inf g > 0 on a piece; or g_t < 0 on
//! it and g > 0 at its right end; or, for a gap that vanishes identically at lo, proved
//! exactly, g_t > 0 on the first piece); or, when a < sup lo, lo ⊆ T and g(lo) ≥ 0 (no contact)
//! give z ≥ lo. With sup N ≤ inf hi, t* = z. Over duals, ∇t* = −∇g/g_t at (x, T*) (implicit
//! functions), computed in one pass with t as an extra direction.

use crate::identity::{reset, Sym};
use crate::model::{quant, BOp, Chart, Con, Ex, Fn1, Model, Qk};
use crate::num::{op, Dual, Iv, Num};
use rug::Rational;
use std::collections::HashMap;

pub type S = usize;
type R<T> = Result<T, String>;
type Env = HashMap<String, S>;

/// One operation; its value goes into the slot of its index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Op {
    In(usize),
    K(usize),
    Pi,
    Bin(BOp, S, S),
    Pow(S, i32),
    F(Fn1, S),
    Meet(S, S),
    /// x ∩ (−∞, sup b] (true) or x ∩ [inf b, ∞).
    Nar(S, S, bool),
    /// Root k's variable, and its value.
    T(usize),
    Root(usize),
    Bad,
}

/// A root: its variable, gap, ends, whether the gap vanishes at lo, and a first enclosure.
#[derive(Clone, Debug)]
pub struct RootSpec {
    pub t: S,
    pub body: S,
    pub lo: S,
    pub hi: S,
    pub contact: bool,
    pub hint: Option<S>,
}

/// A compiled program.
#[derive(Clone, Debug, Default)]
pub struct Prog {
    pub ops: Vec<Op>,
    consts: Vec<Rational>,
    pub roots: Vec<RootSpec>,
    pub n_in: usize,
    cse: HashMap<Op, S>,
}

impl Prog {
    fn push(&mut self, op: Op) -> S {
        let shared = !matches!(op, Op::In(_) | Op::T(_) | Op::Root(_) | Op::Bad);
        match self.cse.get(&op).filter(|_| shared) {
            Some(s) => *s,
            None => {
                self.ops.push(op);
                *self.cse.entry(op).or_insert(self.ops.len() - 1)
            }
        }
    }
    /// Evaluates every slot (`vals` is reused: resized once).
    pub fn eval<T: Num>(&self, inputs: &[T], vals: &mut Vec<T>) {
        if vals.len() != self.ops.len() {
            // Every slot is written before it is read; the placeholder only needs PREC-bit
            // endpoints (a dual's `bad` would allocate BAD_LEN derivatives per slot).
            *vals = vec![T::lift(&Iv::bad()); self.ops.len()];
        }
        for i in 0..self.ops.len() {
            match self.ops[i] {
                Op::Root(k) => vals[i] = T::root(self, k, &mut vals[..i]),
                _ => self.step(i, vals, inputs),
            }
        }
    }
    fn step<T: Num>(&self, i: usize, vals: &mut [T], inputs: &[T]) {
        let (v, rest) = vals.split_at_mut(i);
        let Some(out) = rest.first_mut() else { return };
        match self.ops[i] {
            Op::In(k) => match inputs.get(k) {
                Some(x) => out.clone_from(x),
                None => *out = T::bad(),
            },
            Op::K(c) => out.set_q(&self.consts[c]),
            Op::Pi => *out = T::pi(),
            Op::Bin(o, a, b) => out.bin(o, &v[a], &v[b]),
            Op::Pow(a, n) => out.powi(&v[a], n),
            Op::F(f, a) => out.fun(f, &v[a]),
            Op::Meet(a, b) => out.meet(&v[a], &v[b]),
            Op::Nar(a, b, up) => out.narrow(&v[a], &v[b], up),
            Op::T(_) | Op::Root(_) | Op::Bad => *out = T::bad(),
        }
    }
    /// Root k's gap at t, the slots before its variable taken from `buf` (its body overwritten).
    pub fn body<T: Num>(&self, k: usize, t: T, buf: &mut [T]) -> T {
        let r = &self.roots[k];
        buf[r.t] = t;
        (r.t + 1..=r.body).for_each(|i| self.step(i, buf, &[]));
        buf[r.body].clone()
    }
}

/// The enclosure of root `k` over the box of `vals` (module doc), or the whole line.
pub fn certify(p: &Prog, k: usize, vals: &mut [Iv]) -> Iv {
    let r = &p.roots[k];
    let (lo, hi) = (vals[r.lo].clone(), vals[r.hi].clone());
    if !lo.lo.is_finite() || !hi.hi.is_finite() || vals[..r.t].iter().any(Iv::is_empty) {
        return Iv::bad();
    }
    let mut buf: Vec<Dual<Iv>> = vals[..r.t].iter().map(|v| Dual::cst(v.clone())).collect();
    buf.resize(r.body.max(r.t) + 1, Dual::cst(Iv::bad()));
    // (g_t, g) over t.
    let mut g = |t: &Iv| {
        let d = p.body(k, Dual::var(t.clone(), 0, 1), &mut buf);
        (d.di(0), d.v)
    };
    let guess = match r.hint.map(|h| vals[h].outer()) {
        Some(h) if h[0].is_finite() && h[1].is_finite() => h,
        _ => estimate(p, k, vals, r.contact).map_or([f64::NAN; 2], |t| [t, t]),
    };
    let eps = 1e-12 * (1.0 + guess[0].abs().max(guess[1].abs()));
    let (mut a, mut b, mut found) = (guess[0] - eps, guess[1] + eps, None);
    for _ in 0..40 {
        let (t, m) = (Iv::new(a, b), Iv::point(a / 2.0 + b / 2.0));
        let (slope, gm) = (g(&t).0, g(&m).1);
        let n = op(BOp::Sub, &m, &op(BOp::Div, &gm, &slope));
        if !slope.neg(true) || n.within(&t, true) {
            found = Some(n).filter(|_| slope.neg(true));
            break;
        }
        let [c, d] = t.hull(&n).outer();
        (a, b) = (c - 0.1 * (d - c) - eps, d + 0.1 * (d - c) + eps);
    }
    let Some(n) = found.filter(|n| n.hi <= hi.lo) else {
        return bracket(&mut g, &lo, &hi, r.contact);
    };
    let from_lo = op(BOp::Max, &n, &Iv { lo: lo.lo.clone(), hi: lo.lo.clone() });
    if lo.hi > a {
        // The zero may be at lo itself: lo ⊆ T and g(lo) ≥ 0 (not for a contact).
        let ok = !r.contact && lo.within(&Iv::new(a, b), false) && g(&lo).1.pos(false);
        return if ok { from_lo } else { Iv::bad() };
    }
    let c0 = lo.outer()[0];
    let (mut stack, mut budget) = (vec![(c0, a, true)], 400);
    while let Some((c, d, right)) = stack.pop() {
        let (slope, gv) = g(&Iv::new(c, d));
        let down = slope.neg(true) && (right || g(&Iv::point(d)).1.pos(true));
        let (ok, m) = (gv.pos(true) || down || (r.contact && c == c0 && slope.pos(true)), c / 2.0 + d / 2.0);
        budget -= 1;
        if !ok && (budget == 0 || !(c < m && m < d)) {
            return Iv::bad();
        } else if !ok {
            stack.extend([(c, m, false), (m, d, right)]);
        }
    }
    from_lo
}

/// The derivative-free fallback: g > 0 on (lo, a] (pieces grown from lo; a contact's first
/// piece by g_t > 0), g < 0 at a point b ∈ [sup lo, inf hi] (the least found by bisection), and
/// g finite, so continuous, on [a, b]: the first zero t* lies in [a, b] (for lo beyond a,
/// g(lo) ≥ 0 without a contact; a contact needs a positive stretch, a > sup lo).
fn bracket(g: &mut impl FnMut(&Iv) -> (Iv, Iv), lo: &Iv, hi: &Iv, contact: bool) -> Iv {
    let ([c0, l1], top) = (lo.outer(), hi.outer()[0]);
    let (mut a, mut h, mut n) = (c0, (top - c0) / 64.0, 0);
    while h > (top - c0) * 1e-13 && a < top && n < 400 {
        let (slope, v) = g(&Iv::new(a, (a + h).min(top)));
        let ok = v.pos(true) || (contact && a == c0 && slope.pos(true));
        (a, h, n) = if ok { ((a + h).min(top), h * 2.0, n + 1) } else { (a, h / 2.0, n + 1) };
    }
    let (mut l, mut b) = (a.max(l1), top);
    for _ in 0..60 {
        let m = l / 2.0 + b / 2.0;
        *(if g(&Iv::point(m)).1.neg(true) { &mut b } else { &mut l }) = m;
    }
    let at_lo = if contact { a > l1 } else { a >= l1 || g(lo).1.pos(false) };
    let v = g(&Iv::new(a, b)).1;
    let ok = g(&Iv::point(b)).1.neg(true) && v.lo.is_finite() && v.hi.is_finite() && at_lo;
    if ok {
        Iv::new(a, b)
    } else {
        Iv::bad()
    }
}

/// A binary64 estimate of root k at the box's midpoint (a scan for the first closing of the gap
/// and bisection); a first guess only.
fn estimate(p: &Prog, k: usize, vals: &[Iv], contact: bool) -> Option<f64> {
    let r = &p.roots[k];
    let mut buf: Vec<Iv> = vals[..r.t].iter().map(|v| Iv::point(v.mid())).collect();
    buf.resize(r.body.max(r.t) + 1, Iv::bad());
    let (lo, h) = (vals[r.lo].mid(), (vals[r.hi].mid() - vals[r.lo].mid()) / 64.0);
    let mut g = |t: f64| p.body(k, Iv::point(t), &mut buf).mid();
    let first = usize::from(contact);
    if h.is_nan() || h <= 0.0 || g(lo + first as f64 * h) <= 0.0 {
        return (!contact && h.is_finite()).then_some(lo);
    }
    let i = (first + 1..=64).find(|i| g(lo + *i as f64 * h) <= 0.0)?;
    let (mut a, mut b) = (lo + (i - 1) as f64 * h, lo + i as f64 * h);
    for _ in 0..60 {
        let m = a / 2.0 + b / 2.0;
        *(if g(m) > 0.0 { &mut a } else { &mut b }) = m;
    }
    Some(a / 2.0 + b / 2.0)
}

/// A root over duals: its value over the base type, its derivatives −∇g/g_t.
pub fn root_dual<T: Num>(p: &Prog, k: usize, vals: &mut [Dual<T>]) -> Dual<T> {
    let t = T::root(p, k, &mut vals.iter().map(|v| v.v.clone()).collect::<Vec<_>>());
    let n = vals[..p.roots[k].t].iter().map(|v| v.d.len()).max().unwrap_or(0);
    let g = p.body(k, Dual::var(t.clone(), n, n + 1), vals);
    let (gt, z) = (g.di(n), T::q(&Rational::new()));
    Dual { v: t, d: (0..n).map(|i| op(BOp::Sub, &z, &op(BOp::Div, &g.di(i), &gt))).collect() }
}

/// A constraint a ≤ b (a < b if strict) on slots.
#[derive(Clone, Copy, Debug)]
pub struct Cs(pub S, pub S, pub bool);

impl Cs {
    /// Certainly holds on the box.
    pub fn holds(&self, v: &[Iv]) -> bool {
        v[self.0].lt(&v[self.1], self.2)
    }
    /// Certainly false on the box.
    pub fn fails(&self, v: &[Iv]) -> bool {
        v[self.1].lt(&v[self.0], !self.2)
    }
}

/// A compiler: the program, the names in scope, and (identity mode) the identities met.
#[derive(Clone)]
pub struct Bld<'m> {
    pub m: &'m Model,
    pub p: Prog,
    pub env: Env,
    pub obl: Vec<(String, S, S)>,
    /// Definitions with an index below this are compiled when first named.
    pub lazy: usize,
    /// Unknown names become new inputs.
    pub free: bool,
}

impl<'m> Bld<'m> {
    pub fn new(m: &'m Model) -> Self {
        Bld { m, p: Prog::default(), env: HashMap::new(), obl: Vec::new(), lazy: 0, free: false }
    }
    /// A builder whose inputs are `pre` and the parameters, definitions compiled when named.
    pub fn params(m: &'m Model, pre: &[&str]) -> Self {
        let mut b = Bld::new(m);
        pre.iter().copied().chain(m.params.iter().map(|p| p.name.as_str())).for_each(|n| _ = b.input(n));
        b.lazy = m.defs.len();
        b
    }
    pub fn input(&mut self, name: &str) -> S {
        let s = self.p.push(Op::In(self.p.n_in));
        self.p.n_in += 1;
        self.env.insert(name.into(), s);
        s
    }
    pub fn konst(&mut self, r: &Rational) -> S {
        let k = self.p.consts.iter().position(|c| c == r).unwrap_or(self.p.consts.len());
        if k == self.p.consts.len() {
            self.p.consts.push(r.clone());
        }
        self.p.push(Op::K(k))
    }
    pub fn push(&mut self, op: Op) -> S {
        self.p.push(op)
    }
    pub fn ex(&mut self, e: &Ex) -> R<S> {
        let op = match e {
            Ex::Num(r) => return Ok(self.konst(r)),
            Ex::Var(n) => return self.env.get(n).copied().map_or_else(|| self.missing(n), Ok),
            Ex::Pi => Op::Pi,
            Ex::Neg(a) => Op::Bin(BOp::Sub, self.konst(&Rational::new()), self.ex(a)?),
            Ex::Bin(o, a, b) => Op::Bin(*o, self.ex(a)?, self.ex(b)?),
            Ex::Pow(a, n) => Op::Pow(self.ex(a)?, *n),
            Ex::F(f, a) => Op::F(*f, self.ex(a)?),
            Ex::Root(..) => return Err(format!("{e}: a root is allowed only as a step's value")),
        };
        Ok(self.push(op))
    }
    fn missing(&mut self, n: &str) -> R<S> {
        if let Some(i) = self.m.defs.iter().position(|d| d.0 == n).filter(|i| *i < self.lazy) {
            let limit = std::mem::replace(&mut self.lazy, i);
            let s = self.ex(&self.m.defs[i].1.clone());
            self.lazy = limit;
            return s.inspect(|s| _ = self.env.insert(n.into(), *s));
        }
        ensure!(self.free, "unknown name {n:?}");
        Ok(self.input(n))
    }
    /// `e` with `var` standing for slot `s`.
    pub fn with(&mut self, var: &str, s: S, e: &Ex) -> R<S> {
        let old = self.env.insert(var.into(), s);
        let r = self.ex(e);
        match old {
            Some(o) => self.env.insert(var.into(), o),
            None => self.env.remove(var),
        };
        r
    }
    pub fn con(&mut self, c: &Con) -> R<Cs> {
        Ok(Cs(self.ex(&c.a)?, self.ex(&c.b)?, c.strict))
    }
    /// Records that `e` is a zero of `gap` (in `t`).
    fn zero(&mut self, what: String, gap: &Ex, t: &str, e: &Ex) -> R<S> {
        let s = self.ex(e)?;
        let (g, z) = (self.with(t, s, gap)?, self.konst(&Rational::new()));
        self.obl.push((what, g, z));
        Ok(s)
    }
}

/// Whether `g` with `t` = `lo` vanishes identically (every name a free variable).
pub fn vanishes_at(m: &Model, g: &Ex, t: &str, lo: &Ex) -> bool {
    let mut b = Bld::new(m);
    b.free = true;
    let Ok(s) = b.ex(lo).and_then(|l| b.with(t, l, g)) else { return false };
    let z = b.konst(&Rational::new());
    b.obl.push((String::new(), s, z));
    prove(&b).is_ok()
}

/// A branch compiled at a place: its guard, requires, image (one slot per state variable,
/// after the forms), the names at the image (parameters, inputs, state, definitions) and at
/// the point (after narrowing and lets), and the changes X' − X enclosed by forms.
#[derive(Clone, Debug)]
pub struct Br {
    pub index: usize,
    pub guard: Vec<Cs>,
    pub requires: Vec<Cs>,
    pub image: Vec<S>,
    pub img: Env,
    pub here: Env,
    pub change: Env,
}

/// A place compiled: a chart (`Some(k)`) or the state space, and its evaluation buffer.
#[derive(Clone)]
pub struct Place<'m> {
    pub b: Bld<'m>,
    pub chart: Option<usize>,
    pub state: Vec<S>,
    /// The assumed constraints in order, each with its sides before its own narrowing.
    pub assumed: Vec<Cs>,
    /// The narrowed slots, with the index of the constraint that narrows them.
    pub nar: Vec<(usize, S)>,
    pub br: Vec<Br>,
    pub point: Env,
    pub vals: Vec<Iv>,
}

/// Compiles the model at a place: `ident` records forms as identities instead of meeting them;
/// `closed` applies u = u* + K(x − x*); `assume` are constraints compiled at the point in order
/// (unless `ident`), each narrowing the later values if `narrow`.
pub fn compile<'m>(
    m: &'m Model,
    chart: Option<usize>,
    ident: bool,
    closed: bool,
    assume: &[Con],
    narrow: bool,
) -> R<Place<'m>> {
    let (mut b, ch) = (Bld::new(m), chart.and_then(|c| m.charts.get(c)));
    let names: Vec<&String> =
        ch.map_or_else(|| m.state.iter().map(|v| &v.name).collect(), |c| c.coords.iter().collect());
    let coords: Vec<S> = names.iter().map(|n| b.input(n)).collect();
    m.params.iter().for_each(|p| _ = b.input(&p.name));
    let state = ch.map_or(Ok(coords.clone()), |c| c.state.iter().map(|e| b.ex(e)).collect::<R<Vec<_>>>())?;
    m.state.iter().zip(&state).for_each(|(v, s)| _ = b.env.insert(v.name.clone(), *s));
    match (&m.eq, closed) {
        (Some(e), true) => {
            let n = m.state.len();
            let ks: Vec<S> = (0..m.inputs.len() * n).map(|i| b.input(&format!("K{i}"))).collect();
            b.lazy = m.defs.len();
            let xs = e.state.iter().map(|e| b.ex(e)).collect::<R<Vec<_>>>()?;
            for (i, u) in m.inputs.iter().enumerate() {
                let mut s = b.ex(&e.input[i])?;
                for (j, x) in xs.iter().enumerate() {
                    let d = b.push(Op::Bin(BOp::Sub, state[j], *x));
                    let t = b.push(Op::Bin(BOp::Mul, ks[i * n + j], d));
                    s = b.push(Op::Bin(BOp::Add, s, t));
                }
                b.env.insert(u.name.clone(), s);
            }
            b.lazy = 0;
        }
        (None, true) => return Err("a closed loop needs the model's equilibrium".into()),
        _ => m.inputs.iter().for_each(|u| _ = b.input(&u.name)),
    }
    for (n, e) in m.defs.iter().chain(ch.map_or(&[][..], |c| &c.lets)) {
        let s = b.ex(e).map_err(|err| format!("{n}: {err}"))?;
        b.env.insert(n.clone(), s);
    }
    for f in ch.iter().flat_map(|c| &c.forms).filter(|f| f.q == Qk::Here) {
        let c = ch.map_or("", |c| &c.name);
        let cur = b.env.get(&f.name).filter(|_| m.def(&f.name).is_some());
        let (cur, s) = (*cur.ok_or(format!("chart {c}: a form of {}", f.name))?, b.ex(&f.e)?);
        match ident {
            true => b.obl.push((format!("chart {c}: {} = {}", f.name, f.e), cur, s)),
            false => _ = b.env.insert(f.name.clone(), b.p.push(Op::Meet(cur, s))),
        }
    }
    let (mut assumed, mut nar) = (Vec::new(), Vec::new());
    for (i, c) in assume.iter().enumerate().filter(|_| !ident) {
        let k = b.con(c)?;
        assumed.push(k);
        for (side, x, bound, up) in [(&c.a, k.0, k.1, true), (&c.b, k.1, k.0, false)] {
            if let (Ex::Var(n), true) = (side, narrow) {
                nar.push((i, b.push(Op::Nar(x, bound, up))));
                b.env.insert(n.clone(), nar[nar.len() - 1].1);
            }
        }
    }
    let point = b.env.clone();
    let list = ch.map_or_else(|| (0..m.branches.len()).collect(), |c| vec![c.branch]);
    let br = list.into_iter().map(|bi| branch(&mut b, &point, ch, bi, ident)).collect::<R<_>>()?;
    for (i, e) in ch.iter().flat_map(|c| c.inverse.iter().enumerate()).filter(|_| ident) {
        b.env = point.clone();
        let (s, c) = (b.ex(e)?, ch.map_or("", |c| &c.name));
        let y = ch.map_or("", |c| &c.coords[i]);
        b.obl.push((format!("chart {c}: inverse.{y} of the state map is {y}"), s, coords[i]));
    }
    Ok(Place { b, chart, state, assumed, nar, br, point, vals: Vec::new() })
}

/// Compiles branch `bi`: guard, lets, steps (a chart's roots, or certified roots with their
/// branch forms as first enclosures), image, definitions and forms at the image, requires.
fn branch(b: &mut Bld, point: &Env, ch: Option<&Chart>, bi: usize, ident: bool) -> R<Br> {
    let (m, br) = (b.m, &b.m.branches[bi]);
    let wh = ch.map_or_else(|| format!("branch {}", br.name), |c| format!("chart {}", c.name));
    b.env = point.clone();
    let guard = br.guard.iter().map(|c| b.con(c)).collect::<R<Vec<_>>>()?;
    for (n, e) in br.lets.iter().filter(|_| ch.is_none()) {
        let s = b.ex(e)?;
        b.env.insert(n.clone(), s);
    }
    let (here, forms, mut stepvars) = (b.env.clone(), ch.map_or(&br.forms, |c| &c.forms), Vec::new());
    // lo <= a chart's root <= hi on every box: part of the branch's requires.
    let mut ranges = Vec::new();
    for (targets, values) in &br.steps {
        let mut slots = Vec::new();
        for (t, v) in targets.iter().zip(values) {
            let croot = ch.and_then(|c| c.roots.iter().find(|r| r.0 == *t)).map(|r| &r.1);
            let form = forms.iter().find(|f| f.q == Qk::Here && f.name == *t && ch.is_none());
            slots.push(match (v, croot, form) {
                (Ex::Root(g, tv, ..), Some(e), _) if ident => {
                    b.zero(format!("{wh}: {t} = {e} is a zero of its gap"), g, tv, e)?
                }
                (Ex::Root(_, _, lo, hi), Some(e), _) => {
                    let (s, lo_s, hi_s) = (b.ex(e)?, b.ex(lo)?, b.ex(hi)?);
                    ranges.extend([Cs(lo_s, s, false), Cs(s, hi_s, false)]);
                    s
                }
                (Ex::Root(g, tv, ..), _, Some(f)) if ident => {
                    b.zero(format!("{wh}: form {t} = {} is a zero of its gap", f.e), g, tv, &f.e)?
                }
                (Ex::Root(..), ..) if ident => b.push(Op::Bad),
                (Ex::Root(g, tv, lo, hi), _, f) => {
                    let hint = f.map(|f| b.ex(&f.e)).transpose()?;
                    let (lo_s, hi_s, k) = (b.ex(lo)?, b.ex(hi)?, b.p.roots.len());
                    let t = b.push(Op::T(k));
                    let (body, contact) = (b.with(tv, t, g)?, vanishes_at(m, g, tv, lo));
                    b.p.roots.push(RootSpec { t, body, lo: lo_s, hi: hi_s, contact, hint });
                    b.push(Op::Root(k))
                }
                _ => b.ex(v)?,
            });
        }
        for (t, s) in targets.iter().zip(slots) {
            b.env.insert(t.clone(), s);
            if !m.state.iter().any(|v| v.name == *t) {
                stepvars.push((t.clone(), s));
            }
        }
    }
    let mut image: Vec<S> = m.state.iter().map(|v| b.env.get(&v.name).copied().unwrap_or(0)).collect();
    let mut requires = br.requires.iter().map(|c| b.con(c)).collect::<R<Vec<_>>>()?;
    requires.extend(ranges);
    let outer = m.params.iter().map(|p| &p.name).chain(m.inputs.iter().map(|u| &u.name));
    b.env = outer.filter_map(|n| point.get(n).map(|s| (n.clone(), *s))).collect();
    b.env.extend(m.state.iter().zip(&image).map(|(v, s)| (v.name.clone(), *s)));
    for (n, e) in &m.defs {
        let s = b.ex(e)?;
        b.env.insert(n.clone(), s);
    }
    let (mut img, mut change) = (std::mem::replace(&mut b.env, here.clone()), Env::new());
    b.env.extend(stepvars);
    for f in forms {
        let q = quant(f.q, &f.name);
        let root = br.steps.iter().any(|s| s.0.contains(&f.name) && matches!(s.1.first(), Some(Ex::Root(..))));
        let h = here.get(&f.name).filter(|_| m.def(&f.name).is_some());
        let cur = match (f.q, change.get(&f.name), img.get(&f.name), h) {
            (Qk::Here, ..) if ch.is_some() || root => continue,
            (Qk::Image, _, Some(i), _) | (Qk::Change, Some(i), ..) => *i,
            (Qk::Change, None, Some(i), Some(h)) => b.push(Op::Bin(BOp::Sub, *i, *h)),
            _ => return Err(format!("{wh}: no quantity {q} for a form")),
        };
        let s = b.ex(&f.e)?;
        if ident {
            b.obl.push((format!("{wh}: {q} = {}", f.e), cur, s));
            continue;
        }
        let s = b.push(Op::Meet(cur, s));
        let _ = if f.q == Qk::Change { change.insert(f.name.clone(), s) } else { img.insert(f.name.clone(), s) };
        if let Some(k) = m.state.iter().position(|v| v.name == f.name && f.q == Qk::Image) {
            image[k] = s;
        }
    }
    Ok(Br { index: bi, guard, requires, image, img, here, change })
}

impl Place<'_> {
    /// Compiles `e` at the point (after narrowing).
    pub fn at_point(&mut self, e: &Ex) -> R<S> {
        self.b.env = self.point.clone();
        self.b.ex(e)
    }
    /// Compiles `e` at branch i's image.
    pub fn at_image(&mut self, i: usize, e: &Ex) -> R<S> {
        self.b.env = self.br[i].img.clone();
        self.b.ex(e)
    }
    /// Compiles a constraint at branch i's image.
    pub fn con_at_image(&mut self, i: usize, c: &Con) -> R<Cs> {
        self.b.env = self.br[i].img.clone();
        self.b.con(c)
    }
    /// V' − V for branch i (met with its forms).
    pub fn change(&mut self, i: usize, v: &str) -> R<S> {
        let br = &self.br[i];
        let (Some(im), Some(h)) = (br.img.get(v), br.here.get(v)) else { return Err(format!("no definition {v}")) };
        let (c, d) = (br.change.get(v).copied(), self.b.push(Op::Bin(BOp::Sub, *im, *h)));
        Ok(c.map_or(d, |c| self.b.push(Op::Meet(c, d))))
    }
    /// Evaluates at the box `x` (coordinates), parameters `p` and further inputs.
    pub fn run(&mut self, x: &[[f64; 2]], p: &[[f64; 2]], ext: &[Iv]) {
        let mut inputs: Vec<Iv> = x.iter().chain(p).map(|s| Iv::new(s[0], s[1])).collect();
        inputs.extend_from_slice(ext);
        self.b.p.eval(&inputs, &mut self.vals);
    }
    /// Branch i's image over any number type, from all the program's inputs.
    pub fn image<T: Num>(&self, i: usize, inputs: &[T]) -> Vec<T> {
        self.image_in(i, inputs, &mut Vec::new())
    }
    /// `image`, evaluated in a buffer kept between calls (every slot is written before it is
    /// read, so what it held does not matter).
    pub fn image_in<T: Num>(&self, i: usize, inputs: &[T], vals: &mut Vec<T>) -> Vec<T> {
        self.b.p.eval(inputs, vals);
        self.br[i].image.iter().map(|s| vals[*s].clone()).collect()
    }
    pub fn v(&self, s: S) -> &Iv {
        &self.vals[s]
    }
    /// Whether the box holds no point satisfying the first `k` assumed constraints: an empty
    /// state, narrowed value or constraint side, or one of them certainly false.
    pub fn outside(&self, k: usize) -> bool {
        let (v, nar) = (&self.vals, self.nar.iter().filter(|n| n.0 < k).map(|n| &n.1));
        self.state.iter().chain(nar).any(|s| v[*s].is_empty())
            || self.assumed[..k].iter().any(|c| v[c.0].is_empty() || v[c.1].is_empty() || c.fails(v))
    }
    /// The first of `cs` that does not certainly hold, shown.
    pub fn holds(&self, cs: &[Cs], what: &str) -> R<()> {
        let Some(c) = cs.iter().find(|c| !c.holds(&self.vals)) else { return Ok(()) };
        let (a, b) = (show_iv(self.v(c.0)), show_iv(self.v(c.1)));
        Err(format!("{what}: {a} {} {b} not certainly true", if c.2 { "<" } else { "<=" }))
    }
    /// The branches to prove on the box: a chart's own (its guard, closed, must hold), or every
    /// branch whose guard is not certainly false (at least one).
    pub fn branches(&self) -> R<Vec<usize>> {
        let v = &self.vals;
        if self.chart.is_some() {
            let closed = self.br.iter().all(|b| b.guard.iter().all(|c| v[c.0].lt(&v[c.1], false)));
            ensure!(closed, "the chart's branch guard (closed) does not certainly hold");
            return Ok(vec![0]);
        }
        let list: Vec<usize> = (0..self.br.len()).filter(|i| !self.br[*i].guard.iter().any(|c| c.fails(v))).collect();
        ensure!(!list.is_empty(), "no branch is possible");
        Ok(list)
    }
    pub fn name(&self, i: usize) -> &str {
        &self.b.m.branches[self.br[i].index].name
    }
    /// Every `requires` of branch i certainly holds.
    pub fn valid(&self, i: usize) -> R<()> {
        self.holds(&self.br[i].requires, &format!("branch {}: requires", self.name(i)))
    }
    /// Model branch `bi` certainly applies (its guard holds, every other's fails) and is valid;
    /// returns its index among the place's branches.
    pub fn only(&self, bi: usize) -> R<usize> {
        let v = &self.vals;
        let k = self.br.iter().position(|b| b.index == bi).ok_or("no such branch")?;
        let others = self.br.iter().filter(|b| b.index != bi).all(|b| b.guard.iter().any(|c| c.fails(v)));
        self.holds(&self.br[k].guard, &format!("the guard of branch {}", self.name(k)))?;
        ensure!(others, "a branch other than {} is possible", self.name(k));
        self.valid(k).map(|_| k)
    }
}

/// A program's inputs: the coordinates `x`, then the parameters and further inputs as constants.
pub fn inputs<T: Num>(mut x: Vec<T>, p: &[[f64; 2]], ext: &[Iv]) -> Vec<T> {
    x.extend(p.iter().map(|s| T::lift(&Iv::new(s[0], s[1]))).chain(ext.iter().map(T::lift)));
    x
}

/// An interval as text.
pub fn show_iv(x: &Iv) -> String {
    let [a, b] = x.outer();
    if x.is_empty() {
        "∅".into()
    } else {
        format!("[{a:e}, {b:e}]")
    }
}

/// Proves every identity obligation of a compiled program (in order); returns their texts.
pub fn prove(b: &Bld) -> R<Vec<String>> {
    reset();
    let (inputs, mut vals): (Vec<Sym>, _) = ((0..b.p.n_in).map(Sym::var).collect(), Vec::new());
    b.p.eval(&inputs, &mut vals);
    let check = |(what, x, y): &(String, S, S)| match Sym::equal(&vals[*x], &vals[*y]) {
        Some(true) => Ok(what.clone()),
        Some(false) => Err(format!("identity {what:?} does not hold")),
        None => Err(format!("identity {what:?} cannot be proved exactly (a root without a form, or ÷ 0)")),
    };
    b.obl.iter().map(check).collect()
}

/// Exactly, with every input a variable: ∂a/∂(input 0) = b (`n` = 0), or every second
/// derivative of a in the first `n` inputs vanishes (a is affine in them).
pub fn derivative(p: &Prog, a: S, b: S, n: usize) -> bool {
    reset();
    let x =
        |i: usize, k: usize| if i < k.max(1) { Dual::var(Sym::var(i), i, k.max(1)) } else { Dual::cst(Sym::var(i)) };
    let (mut v1, mut v2) = (Vec::new(), Vec::new());
    if n == 0 {
        p.eval(&(0..p.n_in).map(|i| x(i, 0)).collect::<Vec<_>>(), &mut v1);
        return Sym::equal(&v1[a].di(0), &v1[b].v) == Some(true);
    }
    let xx = |i: usize| if i < n { Dual::var(x(i, n), i, n) } else { Dual::cst(x(i, n)) };
    p.eval(&(0..p.n_in).map(xx).collect::<Vec<_>>(), &mut v2);
    let zero = Sym::q(&Rational::new());
    (0..n).all(|i| (0..n).all(|j| Sym::equal(&v2[a].di(i).di(j), &zero) == Some(true)))
}

/// Every identity of the model (charts in order, then the state space), open loop.
pub fn model_identities(m: &Model) -> R<Vec<String>> {
    let places = (0..m.charts.len()).map(Some).chain([None]);
    Ok(places.map(|c| prove(&compile(m, c, true, false, &[], false)?.b)).collect::<R<Vec<_>>>()?.concat())
}
