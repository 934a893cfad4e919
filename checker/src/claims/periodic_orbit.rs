//! Refuted `attraction` tiles (`proofs/certificate-format.md`, "Refuted attraction tiles"): for
//! every α of the tile, a period-K orbit of f̄ inside R other than e1, by the Krawczyk test.
//!
//! P = (F^T)^{K−1} ∘ f̄1 (`closed::return_map`) is affine with DP = −αA_{2K}, which the checker
//! establishes for each K it meets (`identities::return_jacobian`). If m ∈ X and
//! 𝒦r(X) = m − Y(m − P(m)) + (I − Y(I − DP))(X − m) ⊆ int X for every α ∈ A (evaluated over A),
//! then for each α, P has exactly one fixed point x* in X, and x* ∈ 𝒦r(X) (Krawczyk 1969; Moore,
//! Kearfott and Cloud, *Introduction to Interval Analysis*, SIAM 2009, §8.2). With
//! X₀ ⊇ 𝒦r(X) inside β1 (inf β̄ ≥ 0, sup g < 0), f̄(x*) = f̄1(x*) (identities 0–4); with each
//! X_j ⊇ its predecessor's image (f̄1 for j = 1, F^T after) inside β2 (inf β̄ ≥ 0, inf g ≥ 0),
//! f̄ = F^T there, so f̄^K(x*) = P(x*) = x*. Every X_j with sup E ≤ inf E_c(A) puts the orbit in
//! R, and x* ≠ e1 since f̄(x*) ∈ β2 while f̄(e1) = e1 ∈ β1. A periodic orbit other than e1 never
//! enters a set on which f̄ contracts to e1, so the tile's claim is false for every α of it.

use super::{need, nonneg, pt, Consts};
use crate::identities;
use crate::interval::I;
use crate::model::{closed as c, first as f};
use crate::num::Num;
use crate::tree::Bx;
use serde::Deserialize;

/// The `periodic_orbit` record.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Orbit {
    period: u32,
    krawczyk_box: [[f64; 2]; 2],
    centre: [f64; 2],
    preconditioner: [[f64; 2]; 2],
    states: Vec<[[f64; 2]; 2]>,
}

/// The longest period this checker accepts (each period costs its own identities).
pub const MAX_PERIOD: u32 = 256;

/// 𝒦r(X) over the tile α ∈ `a`, in the expression shape of the spec.
fn krawczyk(k: u32, x: &Bx, m: [f64; 2], y: [[f64; 2]; 2], a: &I) -> [I; 2] {
    let (ph, pv) = c::return_map(k, pt(m[0]), pt(m[1]), a.clone());
    let r = [pt(m[0]) - ph, pt(m[1]) - pv];
    let dp = c::return_jacobian(k, a.clone());
    let id = |i: usize, j: usize| I::int(i64::from(i == j));
    let j = |i: usize, col: usize| id(i, col) - dp[i][col].clone();
    [0, 1].map(|i| {
        let y = |col: usize| pt(y[i][col]);
        let mut acc = pt(m[i]) - (y(0) * r[0].clone() + y(1) * r[1].clone());
        for (col, mc) in m.iter().enumerate() {
            let yj = y(0) * j(0, col) + y(1) * j(1, col);
            acc = acc + (id(i, col) - yj) * (x.side(col) - pt(*mc));
        }
        acc
    })
}

/// Checks the orbit on the tile with constants `k`; returns its period.
pub fn check(o: &Orbit, k: &Consts) -> Result<u32, String> {
    let p = o.period;
    let n = o.states.len();
    ensure!(
        (2..=MAX_PERIOD).contains(&p) && n == p as usize,
        "period {p} with {n} states (needs 2 ≤ K ≤ {MAX_PERIOD} and K states)"
    );
    identities::return_jacobian(p)?;
    let (x, m) = (Bx::from_record(o.krawczyk_box), o.centre);
    let mut numbers = m.iter().chain(o.preconditioner.iter().flatten());
    let ok = numbers.all(|x| x.is_finite())
        && x.is_valid()
        && (0..2).all(|d| x.lo[d] <= m[d] && m[d] <= x.hi[d] && x.hi[d] < f64::INFINITY);
    ensure!(ok, "the Krawczyk box {} is not finite around the centre {m:?}", x.show());
    let kr = krawczyk(p, &x, m, o.preconditioner, &k.a);
    for (d, kd) in kr.iter().enumerate() {
        let inside =
            kd.inf().is_some_and(|lo| *lo > x.lo[d]) && kd.sup().is_some_and(|hi| *hi < x.hi[d]);
        need(inside, "Krawczyk test 𝒦r(X) ⊆ int X", kd, &x.side(d))?;
    }
    let zero = pt(0.0);
    let mut image = kr;
    for (j, s) in o.states.iter().enumerate() {
        let b = Bx::from_record(*s);
        let at = |e: String| format!("state {j}: {e}");
        ensure!(b.is_valid(), "state {j} {} is not a box", b.show());
        let (h, v) = (b.side(0), b.side(1));
        for (d, side) in [&h, &v].into_iter().enumerate() {
            let what = if j == 0 { "X₀ ⊇ 𝒦r(X)" } else { "X_j ⊇ image of X_{j−1}" };
            need(image[d].within(side), what, &image[d], side).map_err(at)?;
        }
        nonneg(&h, "β̄").map_err(at)?;
        let g = c::guard(h.clone(), v.clone());
        if j == 0 {
            need(g.lt_f(0.0), "g < 0 (β1)", &g, &zero).map_err(at)?;
        } else {
            need(g.ge_f(0.0), "g ≥ 0 (β2)", &g, &zero).map_err(at)?;
        }
        let e = c::energy(h.clone(), v.clone());
        need(e.le(&k.ec), "E ≤ E_c(α)", &e, &k.ec).map_err(at)?;
        let next = if j == 0 { c::f1(h, v, k.a.clone()) } else { f::flight_return(h, v) };
        image = [next.0, next.1];
    }
    Ok(p)
}
