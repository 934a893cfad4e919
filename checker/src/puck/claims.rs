//! The five claims of a puck certificate (`proofs/puck-certificate-format.md`), each re-proved
//! from the model of `model.rs` with the checker's own intervals. A claim module parses its
//! record strictly (an unknown key is a rejection) and returns `None` if the claim is certified
//! or a short note on what a failed claim still shows (its refutation, re-proved).

use super::check_tree;
use super::model::{self as m, Real};
use crate::claims::{need, pt};
use crate::format::Status;
use crate::interval::{show, I};
use crate::num::Num;
use crate::tree::split_point;
use serde::Deserialize;
use serde_json::value::RawValue;
use serde_json::Value;

/// An interval record (`null` only in failed claims).
type Iv = Option<[f64; 2]>;
/// A binary64 matrix.
type F4 = [[f64; 4]; 4];
/// The gain K.
pub type Gain = [[f64; 4]; 2];

fn iv(s: [f64; 2]) -> I {
    I::new(s[0], s[1])
}

fn z() -> I {
    I::int(0)
}

/// 0 ∉ x (and x is not empty).
fn nonzero(x: &I) -> bool {
    x.lt_f(0.0) || z().lt(x)
}

/// x and y are non-empty and disjoint: the enclosed values differ.
fn apart(x: &I, y: &I) -> bool {
    x.lt(y) || y.lt(x)
}

/// A claim record, strictly (unknown, duplicate or missing keys and wrong types are errors).
fn strict<T: serde::de::DeserializeOwned>(raw: &RawValue) -> Result<T, String> {
    serde_json::from_str(raw.get()).map_err(|e| format!("record: {e}"))
}

/// The statement a puck claim must carry (the prover's fixed text; `failed` is the text of a
/// failed record that has no enclosures to show), so that what a reader sees is what was checked.
fn stated(name: &str, actual: &str) -> Result<(), String> {
    let texts: &[&str] = match name {
        "fixed-point" => &["f(w*, u*) = w* (Proposition 3.1) for the u* of u_star_formula: with the derived u* and the spectrum claim's K, the Krawczyk box X of the closed loop f_g(w) = f(w, u* + K(w - w*)) proves that f_g has exactly one fixed point in X and that it is w* (proofs/puck.md section 3); the paper's u* is refuted by the components of f(w*, u*) - w* whose enclosure excludes 0"],
        "jacobians" => &["A = D_w f(w*, u*) and B = D_u f(w*, u*) lie in the listed enclosures (forward-mode AD over intervals); the paper's entries listed as discrepancies lie outside them"],
        "controllability" => &["rank [B, AB, A^2 B, A^3 B] = 4 (Proposition 3.2): det of columns (B, A^2 B) excludes 0 at the point, and on every leaf of the parameter-box cover"],
        "spectrum" => &["rho(A + B K) < rho_bar < 1: P > 0 and rho_bar^2 P - (A + BK)^T P (A + BK) > 0 by interval Cholesky", "rho(A + B K) < 1"],
        "containment" => &["every w with |L^T (w - w*)| <= r: contraction |D f_g(w)|_P <= lambda, u1 > 0, approach, x > 0, plane; |f_g(w*) - w*|_P <= (1 - lambda) r; so S_r is invariant and every orbit from it converges to w*", "S_r invariant and contracting"],
        _ => &[],
    };
    if texts.contains(&actual) {
        Ok(())
    } else {
        Err(format!(
            "statement {:?} is not the {name} claim's",
            actual.chars().take(60).collect::<String>()
        ))
    }
}

fn some<T: Copy>(x: &Option<T>, what: &str) -> Result<T, String> {
    x.ok_or_else(|| format!("{what} is null or missing in a certified claim"))
}

/// The task point and what every claim uses: W*, U*, and A = D_w F, B = D_u F at (W*, U*).
pub struct Task {
    /// α.
    pub a: I,
    /// x*.
    pub x: I,
    /// ż* = −√(2h).
    pub zd: I,
    /// W* = (x*, 0, 0, ż*).
    pub ws: [I; 4],
    /// U* (derived).
    pub us: [I; 2],
    /// A.
    pub am: [[I; 4]; 4],
    /// B.
    pub bm: [[I; 2]; 4],
    /// h (binary64).
    pub h: f64,
}

impl Task {
    /// The task of the parameters.
    pub fn new(alpha: f64, x: f64, h: f64) -> Task {
        let (a, xi) = (pt(alpha), pt(x));
        let zd = m::zdot_star(pt(h));
        let ws = [xi.clone(), z(), z(), zd.clone()];
        let us = m::u_star(a.clone(), zd.clone(), false);
        let (am, bm) = m::jacobians(&a, &ws, &us);
        Task { a, x: xi, zd, ws, us, am, bm, h }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct FixedPoint {
    name: String,
    statement: String,
    status: Status,
    u_star_formula: String,
    u_star: Value,
    residual: Value,
    refuted_components: Vec<usize>,
    krawczyk: Option<Krawczyk>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Krawczyk {
    centre: [f64; 4],
    #[serde(rename = "box")]
    bx: [[f64; 2]; 4],
    preconditioner: F4,
    image: Value,
}

/// `fixed-point`; also returns whether a Krawczyk box was validated (containment needs one).
pub fn fixed_point(
    t: &Task,
    v: &RawValue,
    k: Option<&Gain>,
) -> Result<(Option<String>, bool), String> {
    let c: FixedPoint = strict(v)?;
    stated("fixed-point", &c.statement)?;
    let paper = match c.u_star_formula.as_str() {
        "derived" => false,
        "paper" => true,
        f => return Err(format!("u_star_formula {f:?} is neither \"derived\" nor \"paper\"")),
    };
    let box_ok = match (&c.krawczyk, k) {
        (Some(r), Some(k)) => krawczyk(t, r, k).map_err(|e| format!("krawczyk: {e}"))?,
        (Some(_), None) => return Err("a Krawczyk box needs the spectrum claim's k".into()),
        (None, _) => false,
    };
    let f = m::step(&t.ws, &m::u_star(t.a.clone(), t.zd.clone(), paper), t.a.clone());
    for &i in &c.refuted_components {
        ensure!(i < 4, "refuted component {i} does not exist");
        let r = f[i].clone() - t.ws[i].clone();
        need(nonzero(&r), &format!("component {i} of f(w*, u*) − w* ≠ 0"), &r, &z())?;
    }
    match c.status {
        Status::Certified => {
            ensure!(
                !paper,
                "the paper's u* is certified, but it is not a fixed point (proofs/puck.md §3)"
            );
            ensure!(box_ok && c.refuted_components.is_empty(), "certified without a Krawczyk box");
            Ok((None, true))
        }
        Status::Failed if c.refuted_components.is_empty() => Ok((Some("failed".into()), box_ok)),
        Status::Failed => {
            let names: Vec<&str> =
                c.refuted_components.iter().map(|&i| ["x", "z", "ẋ", "ż"][i]).collect();
            let note = format!(
                "failed (refuted: f(w*, u*) − w* ≠ 0 in {} for the {} u*)",
                names.join(", "),
                c.u_star_formula
            );
            Ok((Some(note), box_ok))
        }
    }
}

/// The Krawczyk test of the closed loop (format page): 𝒦(X) ⊆ int X, and the conditions that
/// make its unique fixed point w* (`proofs/puck.md` §3).
fn krawczyk(t: &Task, r: &Krawczyk, k: &Gain) -> Result<bool, String> {
    let (cm, x) = (r.centre, r.bx.map(iv));
    ensure!(
        (0..4).all(|i| r.bx[i][0] <= cm[i] && cm[i] <= r.bx[i][1]),
        "the centre is not in the box"
    );
    let fm = m::closed_loop(&t.a, &t.ws, &t.us, k, &cm.map(pt), false).2;
    let phi: [I; 4] = std::array::from_fn(|i| pt(cm[i]) - fm[i].clone());
    let jac = m::closed_loop(&t.a, &t.ws, &t.us, k, &x, false).3;
    let delta = |i: usize, j: usize| I::int(i64::from(i == j));
    let y = |i: usize, j: usize| pt(r.preconditioner[i][j]);
    let d: [[I; 4]; 4] =
        std::array::from_fn(|i| std::array::from_fn(|j| delta(i, j) - jac[i][j].clone()));
    for i in 0..4 {
        let base = (0..4).fold(pt(cm[i]), |acc, k| acc - y(i, k) * phi[k].clone());
        let ki = (0..4).fold(base, |acc, j| {
            let cij = (0..4).fold(delta(i, j), |acc, k| acc - y(i, k) * d[k][j].clone());
            acc + cij * (x[j].clone() - pt(cm[j]))
        });
        let inside = pt(r.bx[i][0]).lt(&ki) && ki.lt(&pt(r.bx[i][1]));
        need(inside, &format!("𝒦(X)_{i} ⊆ int X_{i}"), &ki, &x[i])?;
        need(t.ws[i].within(&x[i]), &format!("w*_{i} ∈ X_{i}"), &t.ws[i], &x[i])?;
    }
    let u1 =
        (0..4).fold(t.us[0].clone(), |acc, j| acc + pt(k[0][j]) * (x[j].clone() - t.ws[j].clone()));
    need(z().lt(&x[0]) && z().lt(&u1), "x > 0 and u1 > 0 on X", &x[0], &u1)?;
    let q = (I::int(1) - t.a.clone()) / (I::int(1) + t.a.clone());
    let det = pt(k[0][0]) * (pt(k[1][3]) + q) - pt(k[1][0]) * (pt(k[0][3]) + I::int(2));
    need(nonzero(&det), "K11 (K24 + q) − K21 (K14 + 2) ≠ 0", &det, &z())?;
    Ok(true)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Jacobians {
    name: String,
    statement: String,
    status: Status,
    a: [[Iv; 4]; 4],
    b: [[Iv; 2]; 4],
    paper_discrepancies: Vec<Discrepancy>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Discrepancy {
    matrix: String,
    row: usize,
    col: usize,
    ad: Value,
    paper: Value,
}

/// The paper's A and B (§3.2, its z* read as ż*, v = −2).
fn paper_ab(t: &Task) -> ([[I; 4]; 4], [[I; 2]; 4]) {
    let (a, x, zd) = (t.a.clone(), t.x.clone(), t.zd.clone());
    let (one, v) = (I::int(1), I::int(-2));
    let vz = v.clone() * zd.clone();
    let a_p = [
        [one.clone(), I::int(2) * v * zd.clone() / x.clone(), vz.clone(), z()],
        [z(), one.clone(), z(), -(a.clone() * vz.clone())],
        [z(), I::int(2) * zd.clone() / x, one.clone(), z()],
        [z(), z(), z(), -a.clone()],
    ];
    let b_p =
        [[z(), z()], [zd, (one.clone() + a.clone()) * vz], [z(), z()], [-one.clone(), one + a]];
    (a_p, b_p)
}

/// `jacobians`.
pub fn jacobians(t: &Task, v: &RawValue) -> Result<Option<String>, String> {
    let c: Jacobians = strict(v)?;
    stated("jacobians", &c.statement)?;
    let (ap, bp) = paper_ab(t);
    for d in &c.paper_discrepancies {
        let (i, j) = (d.row.wrapping_sub(1), d.col.wrapping_sub(1));
        let pair = match d.matrix.as_str() {
            "A" if i < 4 && j < 4 => (&t.am[i][j], &ap[i][j]),
            "B" if i < 4 && j < 2 => (&t.bm[i][j], &bp[i][j]),
            _ => return Err(format!("discrepancy {}{}{} is not an entry", d.matrix, d.row, d.col)),
        };
        let what =
            format!("the paper's {}{}{} differs from the true entry", d.matrix, d.row, d.col);
        need(apart(pair.0, pair.1), &what, pair.0, pair.1)?;
    }
    if c.status == Status::Failed {
        return Ok(Some("failed".into()));
    }
    let recorded = c.a.iter().flatten().chain(c.b.iter().flatten());
    let own = t.am.iter().flatten().chain(t.bm.iter().flatten());
    for (e, (r, mine)) in recorded.zip(own).enumerate() {
        let r = iv(some(r, "an entry of a or b")?);
        let at = if e < 16 {
            format!("A{}{}", e / 4 + 1, e % 4 + 1)
        } else {
            format!("B{}{}", (e - 16) / 2 + 1, e % 2 + 1)
        };
        need(mine.within(&r), &format!("{at}: D F(w*, u*) ∈ the recorded interval"), mine, &r)?;
    }
    Ok(None)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Controllability {
    name: String,
    statement: String,
    status: Status,
    minor_columns: Vec<usize>,
    minor: Value,
    paper_determinant: Value,
    paper_determinant_consistent: bool,
    paper_b_a2b_wrong: Vec<Entry>,
    condition_number: Option<Conditioning>,
    over_box: Option<OverBox>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Entry {
    row: usize,
    col: usize,
    ad: Value,
    paper: Value,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Conditioning {
    kappa: [f64; 2],
    sigma_max: [f64; 2],
    sigma_min: [f64; 2],
    t_max: f64,
    t_min: f64,
    v_max: [f64; 4],
    v_min: [f64; 4],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct OverBox {
    parameter_box: ParameterBox,
    status: Status,
    root: [[f64; 2]; 2],
    leaves: u64,
    max_depth: u32,
    tree: String,
    failed_leaves: u64,
    counterexamples: Vec<Value>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ParameterBox {
    alpha: [f64; 2],
    x: [f64; 2],
    h: [f64; 2],
}

const MINOR_COLUMNS: [usize; 4] = [0, 1, 4, 5];

/// `controllability`; `proved` counts the parameter-box leaves re-proved. Returns the claim's
/// note and, for a certified claim with a parameter box, what was re-proved over the box
/// ("controllability over α ∈ [a₀, a₁], x* ∈ [x₀, x₁], h ∈ [h₀, h₁] (N parameter boxes
/// re-proved)").
pub fn controllability(
    t: &Task,
    v: &RawValue,
    proved: &mut u64,
) -> Result<(Option<String>, Option<String>), String> {
    let c: Controllability = strict(v)?;
    stated("controllability", &c.statement)?;
    ensure!(
        c.minor_columns == MINOR_COLUMNS,
        "minor_columns {:?} is not [0, 1, 4, 5]",
        c.minor_columns
    );
    let cm = m::controllability(&t.am, &t.bm);
    let minor = m::minor(&cm, &MINOR_COLUMNS);
    let (a, x, zd) = (t.a.clone(), t.x.clone(), t.zd.clone());
    let (one, n) = (I::int(1), |k: i64| I::int(k));
    if !c.paper_determinant_consistent {
        let z6 = zd.clone().sqr() * zd.clone().sqr() * zd.clone().sqr();
        let paper = n(16) * z6 * a.clone() * (one.clone() + a.clone()).sqr() / x.clone().sqr();
        need(apart(&minor, &paper), "the paper's determinant differs", &minor, &paper)?;
    }
    let zx = zd.clone() / x;
    let paper = [
        [
            z(),
            z(),
            n(4) * zx.clone() * (n(2) * a.clone() - n(3)),
            n(8) * zx * (one.clone() + a.clone()) * (n(3) - a.clone()),
        ],
        [
            zd.clone(),
            -(n(2) * zd.clone() * (one.clone() + a.clone())),
            zd.clone() * (n(2) * a.clone().sqr() - n(2) * a.clone() + one.clone()),
            -(n(2) * zd.clone() * (one.clone() - a.clone() + a.clone().sqr())),
        ],
        [
            z(),
            z(),
            n(4) * zd.clone() * (one.clone() - a.clone()),
            -(n(4) * zd * (one.clone() + a.clone()) * (n(2) - a.clone())),
        ],
        [-one.clone(), one.clone() + a.clone(), -a.clone().sqr(), a.clone().sqr() * (one + a)],
    ];
    for e in &c.paper_b_a2b_wrong {
        let (i, j) = (e.row.wrapping_sub(1), e.col.wrapping_sub(1));
        ensure!(i < 4 && j < 4, "paper_b_a2b_wrong entry ({}, {}) is not an entry", e.row, e.col);
        let what = format!("the paper's (B, A²B) entry ({}, {}) differs", e.row, e.col);
        need(
            apart(&cm[i][MINOR_COLUMNS[j]], &paper[i][j]),
            &what,
            &cm[i][MINOR_COLUMNS[j]],
            &paper[i][j],
        )?;
    }
    if c.status == Status::Failed {
        return Ok((Some("failed".into()), None));
    }
    need(nonzero(&minor), "det(B, A²B) ≠ 0", &minor, &z())?;
    if let Some(k) = &c.condition_number {
        conditioning(&cm, k).map_err(|e| format!("condition_number: {e}"))?;
    }
    let Some(b) = &c.over_box else {
        return Ok((None, None));
    };
    let leaves = over_box(b, proved).map_err(|e| format!("over_box: {e}"))?;
    let p = &b.parameter_box;
    // Shortest round-trip form, with an exponent only for extreme magnitudes.
    let num = |v: f64| {
        if (1e-5..1e16).contains(&v.abs()) {
            format!("{v}")
        } else {
            format!("{v:e}")
        }
    };
    let side = |name: &str, s: [f64; 2]| {
        if s[0] == s[1] {
            format!("{name} = {}", num(s[0]))
        } else {
            format!("{name} ∈ [{}, {}]", num(s[0]), num(s[1]))
        }
    };
    let boxes =
        if leaves == 1 { "1 parameter box".into() } else { format!("{leaves} parameter boxes") };
    Ok((
        None,
        Some(format!(
            "controllability over {}, {}, {} ({boxes} re-proved)",
            side("α", p.alpha),
            side("x*", p.x),
            side("h", p.h)
        )),
    ))
}

/// κ(C) by Rayleigh quotients and two Cholesky tests of N = C Cᵀ.
fn conditioning(cm: &[[I; 8]; 4], k: &Conditioning) -> Result<(), String> {
    let nm = m::mul(cm, &m::transpose(cm));
    let shifted = |t: f64, up: bool| -> [[I; 4]; 4] {
        std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let s = if i == j { pt(t) } else { z() };
                if up {
                    s - nm[i][j].clone()
                } else {
                    nm[i][j].clone() - s
                }
            })
        })
    };
    let pivot = |r: Result<(), (usize, I)>, what: &str| {
        r.map_err(|(j, d)| format!("{what}: Cholesky pivot {j} ∈ {} is not > 0", show(&d)))
    };
    pivot(m::cholesky(&shifted(k.t_max, true)), "t_max I − C Cᵀ")?;
    ensure!(k.t_min > 0.0 && k.t_max > 0.0, "t_min = {} is not > 0", k.t_min);
    pivot(m::cholesky(&shifted(k.t_min, false)), "C Cᵀ − t_min I")?;
    let rayleigh = |v: &[f64; 4]| {
        let num = (0..4).fold(z(), |acc, i| {
            (0..4).fold(acc, |acc, j| acc + pt(v[i]) * nm[i][j].clone() * pt(v[j]))
        });
        num / v.iter().fold(z(), |acc, &x| acc + pt(x).sqr())
    };
    let (rp, rm) = (rayleigh(&k.v_max), rayleigh(&k.v_min));
    let (lo, hi) = (|x: &I| x.end(false), |x: &I| x.end(true));
    let kappa =
        [(lo(&rp) / hi(&rm)).sqrt().end(false), (pt(k.t_max) / pt(k.t_min)).sqrt().end(true)];
    let smax = [lo(&rp).sqrt().end(false), pt(k.t_max).sqrt().end(true)];
    let smin = [pt(k.t_min).sqrt().end(false), hi(&rm).sqrt().end(true)];
    for (name, rec, proved) in [
        ("kappa", k.kappa, kappa),
        ("sigma_max", k.sigma_max, smax),
        ("sigma_min", k.sigma_min, smin),
    ] {
        let ok = pt(rec[0]).le(&proved[0]) && proved[1].le(&pt(rec[1]));
        let hull = proved[0].hull(&proved[1]);
        need(
            ok,
            &format!("{name} [{:?}, {:?}] ⊇ the proved enclosure", rec[0], rec[1]),
            &iv(rec),
            &hull,
        )?;
    }
    Ok(())
}

/// det(B̃, Ã²B̃) at the scaled point w̃ = (x̃, 0, 0, −1), ũ = (2, (1 − α)/(1 + α)).
fn scaled_minor<T: Real>(a: T, xs: T) -> T {
    let ws = [xs, T::int(0), T::int(0), T::int(-1)];
    let us = [T::int(2), (T::int(1) - a.clone()) / (T::int(1) + a.clone())];
    let (am, bm) = m::jacobians(&a, &ws, &us);
    m::minor(&m::controllability(&am, &bm), &MINOR_COLUMNS)
}

/// The controllability claim over a parameter box: root, tree and every leaf `n`; returns the
/// number of leaves re-proved.
fn over_box(b: &OverBox, proved: &mut u64) -> Result<u64, String> {
    let p = &b.parameter_box;
    let side_ok = |s: [f64; 2]| 0.0 < s[0] && s[0] <= s[1];
    ensure!(
        side_ok(p.alpha) && p.alpha[1] < 1.0 && side_ok(p.x) && side_ok(p.h),
        "parameter_box is not in (0, 1) × (0, ∞)²"
    );
    ensure!(b.root[0] == p.alpha, "root's α side {:?} is not {:?}", b.root[0], p.alpha);
    let xs = iv(p.x) / (I::int(2) * iv(p.h));
    need(
        xs.within(&iv(b.root[1])) && b.root[1][0] > 0.0,
        "root's x̃ side ⊇ x*/(2h), in x̃ > 0",
        &xs,
        &iv(b.root[1]),
    )?;
    ensure!(
        b.status == Status::Certified && b.failed_leaves == 0,
        "over_box is failed, so the claim cannot be certified"
    );
    let shape = check_tree(
        b.root,
        &b.tree,
        |c| c == b'n',
        |bx, _| {
            let c = bx.map(|s| split_point(s[0], s[1]).unwrap_or(s[0]));
            let (a, x) = (iv(bx[0]), iv(bx[1]));
            let mc = scaled_minor(pt(c[0]), pt(c[1]));
            let d = |p: usize| scaled_minor(m::seed(&a, p == 0), m::seed(&x, p == 1));
            let (da, dx) = (d(0), d(1));
            let mv = mc + da.d * (a - pt(c[0])) + dx.d * (x - pt(c[1]));
            let r = mv.meet(&da.v);
            need(nonzero(&r), "det(B̃, Ã²B̃) ≠ 0 (mean-value form ∩ plain)", &r, &z())
        },
    )?;
    ensure!(
        shape == (b.leaves, b.max_depth),
        "the tree has (leaves, depth) {shape:?}, the record says ({}, {})",
        b.leaves,
        b.max_depth
    );
    *proved += shape.0;
    Ok(shape.0)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Spectrum {
    name: String,
    statement: String,
    status: Status,
    poles: Value,
    method: Option<Value>,
    k: Option<Gain>,
    eigenvector_condition: Option<Value>,
    computed_spectrum: Option<Value>,
    rho_bar: Option<f64>,
    p: Option<F4>,
    refutation: Option<Refutation>,
    error: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Refutation {
    t: f64,
    char_poly_at_t: Value,
}

/// The closed loop's A + BK at (W*, U*).
fn a_cl(t: &Task, k: &Gain) -> [[I; 4]; 4] {
    let bk = m::mul(&t.bm, &k.map(|r| r.map(pt)));
    std::array::from_fn(|i| std::array::from_fn(|j| t.am[i][j].clone() + bk[i][j].clone()))
}

/// `spectrum`; returns the note and the gain K.
pub fn spectrum(t: &Task, v: &RawValue) -> Result<(Option<String>, Option<Gain>), String> {
    let c: Spectrum = strict(v)?;
    stated("spectrum", &c.statement)?;
    if c.status == Status::Failed {
        let Some(r) = &c.refutation else { return Ok((Some("failed".into()), c.k)) };
        let k = some(&c.k, "k (of a refutation)")?;
        ensure!(
            r.t.abs() >= 1.0 && r.t.is_finite(),
            "refutation at t = {} is not outside the open unit disk",
            r.t
        );
        let acl = a_cl(t, &k);
        // Faddeev–LeVerrier: M₁ = I, c_k = −tr(A M_k)/k, M_{k+1} = A M_k + c_k I.
        let mut mk: [[I; 4]; 4] =
            std::array::from_fn(|i| std::array::from_fn(|j| I::int(i64::from(i == j))));
        let mut p = I::int(1);
        for k in 1..=4 {
            let am = m::mul(&acl, &mk);
            let ck = -(0..4).fold(z(), |acc, i| acc + am[i][i].clone()) / I::int(k);
            p = p * pt(r.t) + ck.clone();
            mk = std::array::from_fn(|i| {
                std::array::from_fn(|j| {
                    if i == j {
                        am[i][j].clone() + ck.clone()
                    } else {
                        am[i][j].clone()
                    }
                })
            });
        }
        need(p.lt_f(0.0), &format!("det({} I − A_cl) < 0", r.t), &p, &z())?;
        return Ok((Some(format!("failed (refuted: a real eigenvalue beyond {})", r.t)), Some(k)));
    }
    let k = some(&c.k, "k")?;
    ensure!(c.refutation.is_none(), "a certified claim lists a refutation");
    let (rho, p) = (some(&c.rho_bar, "rho_bar")?, some(&c.p, "p")?);
    ensure!(0.0 < rho && rho < 1.0, "rho_bar {rho:?} is not in (0, 1)");
    ensure!(
        (0..4).all(|i| (0..4).all(|j| p[i][j].to_bits() == p[j][i].to_bits())),
        "p is not symmetric"
    );
    let pi = p.map(|r| r.map(pt));
    m::cholesky(&pi)
        .map_err(|(j, d)| format!("P > 0 fails at Cholesky pivot {j} ∈ {}", show(&d)))?;
    let acl = a_cl(t, &k);
    let apa = m::mul(&m::mul(&m::transpose(&acl), &pi), &acl);
    let r2 = pt(rho).sqr();
    let s = std::array::from_fn(|i| {
        std::array::from_fn(|j| r2.clone() * pi[i][j].clone() - apa[i][j].clone())
    });
    m::cholesky(&s).map_err(|(j, d)| {
        format!("ρ̄²P − A_clᵀ P A_cl > 0 fails at Cholesky pivot {j} ∈ {}", show(&d))
    })?;
    Ok((None, Some(k)))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Containment {
    name: String,
    statement: String,
    status: Status,
    l: Option<F4>,
    p_float: Option<Value>,
    rho_p: Option<Value>,
    q_weights: Option<Value>,
    q_search: Option<Value>,
    lambda: Option<f64>,
    plane: Option<Plane>,
    k: Option<Gain>,
    r: Option<f64>,
    zdot_halfwidth_percent: Option<f64>,
    root: Option<[[f64; 2]; 4]>,
    leaves: Option<u64>,
    max_depth: Option<u32>,
    tree: Option<String>,
    smallest_failed_radius: Option<Value>,
    radii_tried: Option<Value>,
    error: Option<String>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct Plane {
    x: [f64; 2],
    z: [f64; 2],
}

/// What the leaves of the containment cover are proved against.
struct Set {
    l: F4,
    k: Gain,
    lambda: f64,
    plane: Plane,
}

/// η = Lᵀ e: η_i = Σ_{k≥i} L_ki e_k.
fn to_eta(l: &F4, e: &[I; 4]) -> [I; 4] {
    std::array::from_fn(|i| (i..4).fold(z(), |acc, k| acc + pt(l[k][i]) * e[k].clone()))
}

fn norm2(e: &[I; 4]) -> I {
    e.iter().fold(z(), |acc, x| acc + x.clone().sqr())
}

/// Leaf `c` (format page, conditions (a)–(h)) on the η-box `h`.
fn contraction_leaf(t: &Task, s: &Set, h: &[[f64; 2]; 4]) -> Result<(), String> {
    let (l, lam) = (&s.l, s.lambda);
    let mut y: [I; 4] = std::array::from_fn(|_| z());
    for k in (0..4).rev() {
        let r = (k + 1..4).fold(iv(h[k]), |acc, i| acc - pt(l[i][k]) * y[i].clone());
        y[k] = r / pt(l[k][k]);
    }
    let (w, u, next, jac) = m::closed_loop(&t.a, &t.ws, &t.us, &s.k, &y, true);
    need(z().lt(&w[0]), "(a) x > 0", &w[0], &z())?;
    need(z().lt(&u[0]), "(b) u1 > 0", &u[0], &z())?;
    let app = m::approach(&w, u[1].clone());
    need(app.lt_f(0.0), "(c) v_perp − u2 < 0", &app, &z())?;
    let (px, pz) = (iv(s.plane.x), iv(s.plane.z));
    need(w[0].within(&px), "(d) x in the plane", &w[0], &px)?;
    need(w[1].within(&pz), "(d) z in the plane", &w[1], &pz)?;
    need(next[0].within(&px), "(e) next x in the plane", &next[0], &px)?;
    need(next[1].ge_f(s.plane.z[0]), "(f) next z ≥ z_lo", &next[1], &pz)?;
    let zd_after = m::impact(&w, u[1].clone(), t.a.clone())[1].clone();
    let apex = w[1].clone() + zd_after.max(&z()).sqr() * (I::int(1) / I::int(2));
    need(apex.le_f(s.plane.z[1]), "(g) arc height ≤ z_hi", &apex, &pz)?;
    // X U = J by forward substitution, G = U X, then λ²I − GᵀG.
    let mut xm: [[I; 4]; 4] = std::array::from_fn(|_| std::array::from_fn(|_| z()));
    for r in 0..4 {
        for k in 0..4 {
            let acc = (0..k).fold(jac[r][k].clone(), |acc, i| acc - xm[r][i].clone() * pt(l[k][i]));
            xm[r][k] = acc / pt(l[k][k]);
        }
    }
    let g: [[I; 4]; 4] = std::array::from_fn(|i| {
        std::array::from_fn(|c| (i..4).fold(z(), |acc, k| acc + pt(l[k][i]) * xm[k][c].clone()))
    });
    let gtg = m::mul(&m::transpose(&g), &g);
    let l2 = pt(lam).sqr();
    let mm = std::array::from_fn(|i| {
        std::array::from_fn(|k| {
            if i == k {
                l2.clone() - gtg[i][k].clone()
            } else {
                -gtg[i][k].clone()
            }
        })
    });
    m::cholesky(&mm)
        .map_err(|(j, d)| format!("(h) λ²I − GᵀG > 0 fails: Cholesky pivot {j} ∈ {}", show(&d)))
}

/// `containment`; `proved` counts the leaves re-proved. `k` is the spectrum claim's gain and
/// `fixed` whether the fixed-point claim validated a Krawczyk box.
pub fn containment(
    t: &Task,
    v: &RawValue,
    k: Option<&Gain>,
    fixed: bool,
    proved: &mut u64,
) -> Result<Option<String>, String> {
    let c: Containment = strict(v)?;
    stated("containment", &c.statement)?;
    if c.status == Status::Failed {
        return Ok(Some("failed".into()));
    }
    let (l, lambda, plane) =
        (some(&c.l, "l")?, some(&c.lambda, "lambda")?, some(&c.plane, "plane")?);
    let (kc, r, pct) = (
        some(&c.k, "k")?,
        some(&c.r, "r")?,
        some(&c.zdot_halfwidth_percent, "zdot_halfwidth_percent")?,
    );
    let (root, tree) = (
        some(&c.root, "root")?,
        c.tree.as_ref().ok_or("tree is null or missing in a certified claim")?,
    );
    ensure!(Some(&kc) == k, "k is not the spectrum claim's k");
    ensure!(fixed, "needs the fixed-point claim's Krawczyk box (w* the fixed point of f_g)");
    let lower = (0..4).all(|i| (i + 1..4).all(|j| l[i][j] == 0.0) && l[i][i] > 0.0);
    ensure!(lower, "l is not lower triangular with a positive diagonal");
    ensure!(
        0.0 < lambda && lambda < 1.0 && 0.0 < r,
        "need 0 < λ < 1 and r > 0 (λ = {lambda:?}, r = {r:?})"
    );
    let f = m::step(&t.ws, &t.us, t.a.clone());
    let e: [I; 4] = std::array::from_fn(|i| f[i].clone() - t.ws[i].clone());
    let (res, bound) = (norm2(&to_eta(&l, &e)), ((I::int(1) - pt(lambda)) * pt(r)).sqr());
    need(res.le(&bound), "|f_g(w*) − w*|_P² ≤ ((1 − λ) r)²", &res, &bound)?;
    let half = pt(r) / pt(l[3][3]) / m::zdot_star(pt(t.h)).abs() * I::int(100);
    need(
        pt(pct).le(&half.end(false)),
        "zdot_halfwidth_percent ≤ 100 r/(L44 √(2h))",
        &pt(pct),
        &half,
    )?;
    ensure!(root == [[-r, r]; 4], "root {root:?} is not [−r, r]⁴");
    let set = Set { l, k: kc, lambda, plane };
    let r2 = pt(r).sqr();
    let shape = check_tree(
        root,
        tree,
        |c| c == b'o' || c == b'c',
        |bx, ch| {
            if ch == b'o' {
                let q = norm2(&bx.map(iv));
                need(r2.lt(&q), "Σ η² > r²", &q, &r2)
            } else {
                contraction_leaf(t, &set, bx)
            }
        },
    )?;
    let want = (some(&c.leaves, "leaves")?, some(&c.max_depth, "max_depth")?);
    ensure!(shape == want, "the tree has (leaves, depth) {shape:?}, the record says {want:?}");
    *proved += shape.0;
    Ok(None)
}
