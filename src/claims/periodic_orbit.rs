//! Certified subharmonic orbits e_K (section 3.5): for every α of a tile, a period-K orbit of f̄
//! with one impact and K − 1 whole-period flights, proved to exist by the interval Krawczyk test.
//!
//! Let P = (F^T)^{K−1} ∘ f̄1, an affine map with DP = −α A_{KT} (eq. 1 and 10). If X is a box
//! with X ⊆ β1, f̄1(X) and its K − 2 further flights lie in β2, and the Krawczyk image
//!
//!   𝒦r(X) = m − Y (m − P(m)) + (I − Y (I − DP)) (X − m)
//!
//! lies in the interior of X for every α of the tile, then P has exactly one fixed point x* ∈ X
//! for each α (Krawczyk 1969; Moore, Kearfott, Cloud, *Introduction to Interval Analysis*, 8.2),
//! and since x* ∈ β1 and its images are in β2, f̄^K(x*) = P(x*) = x*: x* lies on a periodic orbit
//! of f̄ that visits β2, so it is not the fixed point e1 ∈ β1 and e1 does not attract all of 𝒜.
//! When every state of the orbit also has E ≤ E_c(α), the orbit lies in R and refutes the
//! attraction claim on R. `proofs/subharmonics.md` derives e_K and K_max.

use crate::alpha::AlphaTile;
use crate::boxes::Box2;
use crate::interval::{certainly_le, certainly_lt, certainly_nonneg, pt, I, ONE, ZERO};
use crate::oscillator::model;
use serde_json::json;

/// A certified periodic orbit on one tile.
#[derive(Clone, Debug, PartialEq)]
pub struct PeriodicOrbit {
    /// The period K (one impact every K table periods).
    pub period: u32,
    /// Enclosures of the K sampled states of the orbit: the state of the impact period first,
    /// then the K − 1 flight states.
    pub states: Vec<Box2>,
    /// The Krawczyk box X: 𝒦r(X) ⊆ int X, and `states[0]` = 𝒦r(X) encloses the fixed point.
    pub krawczyk_box: Box2,
    /// The Krawczyk centre m.
    pub centre: [f64; 2],
    /// The preconditioner Y ≈ (I − DP)^{-1}.
    pub preconditioner: [[f64; 2]; 2],
}

impl PeriodicOrbit {
    /// The orbit as certificate parameters.
    pub fn to_json(&self) -> serde_json::Value {
        let boxes: Vec<_> = self
            .states
            .iter()
            .map(crate::certificate::box_record)
            .collect();
        let points: Vec<[f64; 2]> = self.states.iter().map(|b| b.centre()).collect();
        json!({
            "orbit": points,
            "periodic_orbit": {
                "period": self.period,
                "states": boxes,
                "krawczyk_box": crate::certificate::box_record(&self.krawczyk_box),
                "centre": self.centre,
                "preconditioner": self.preconditioner,
            }
        })
    }
}

/// P = (F^T)^{K−1} ∘ f̄1 over intervals.
fn composite(k: u32, h: I, v: I, alpha: I) -> (I, I) {
    let (mut h, mut v) = model::impact_map(h, v, alpha);
    for _ in 1..k {
        (h, v) = model::flight_map(h, v);
    }
    (h, v)
}

/// I − DP = [[1 + α, 2Kα], [0, 1 + α]] (DP = −α A_{2K}).
fn jacobian_of_residual(k: u32, alpha: I) -> [[I; 2]; 2] {
    let two_k = pt(2.0 * f64::from(k));
    [[ONE + alpha, two_k * alpha], [ZERO, ONE + alpha]]
}

/// The Krawczyk image of X.
fn krawczyk(k: u32, x: Box2, m: [f64; 2], y: [[f64; 2]; 2], alpha: I) -> Box2 {
    let (mh, mv) = (pt(m[0]), pt(m[1]));
    let (ph, pv) = composite(k, mh, mv, alpha);
    let r = [mh - ph, mv - pv];
    let j = jacobian_of_residual(k, alpha);
    let yi = y.map(|row| row.map(pt));
    let [xh, xv] = x.sides();
    let d = [xh - mh, xv - mv];
    let mut out = [ZERO; 2];
    for i in 0..2 {
        let yr = yi[i][0] * r[0] + yi[i][1] * r[1];
        let mut acc = pt(m[i]) - yr;
        for (col, dc) in d.iter().enumerate() {
            let yj = yi[i][0] * j[0][col] + yi[i][1] * j[1][col];
            let delta = if i == col { ONE } else { ZERO };
            acc += (delta - yj) * *dc;
        }
        out[i] = acc;
    }
    Box2::new(out[0].inf(), out[0].sup(), out[1].inf(), out[1].sup())
}

/// inner ⊆ int(outer), for boxes with finite, ordered bounds (an empty enclosure, written with
/// lo = +∞ and hi = −∞, is never interior).
fn interior(inner: &Box2, outer: &Box2) -> bool {
    (0..2).all(|d| {
        inner.lo[d] <= inner.hi[d]
            && inner.lo[d].is_finite()
            && inner.hi[d].is_finite()
            && outer.lo[d] < inner.lo[d]
            && inner.hi[d] < outer.hi[d]
    })
}

/// The largest K with a subharmonic at every α of the tile: ⌊(1 + α_lo)/(1 − α_lo)⌋ (eq. 18),
/// rounded down soundly.
pub fn max_period(tile: AlphaTile) -> u32 {
    let a = pt(tile.lo);
    let q = (ONE + a) / (ONE - a);
    q.inf().floor().clamp(0.0, 64.0) as u32
}

/// Tries to certify e_K on the tile; `None` if some test fails.
pub fn certify(k: u32, tile: AlphaTile) -> Option<PeriodicOrbit> {
    if k < 2 {
        return None;
    }
    let alpha = tile.interval();
    let am = tile.mid();
    let (mh, mv) = model::subharmonic_impact_state(k, am);
    let m = [mh, mv];
    let (a1, kk) = (1.0 + am, 2.0 * f64::from(k));
    let y = [[1.0 / a1, -kk * am / (a1 * a1)], [0.0, 1.0 / a1]];
    // ε-inflation: start from a small box and grow it towards the Krawczyk image.
    let mut r = [1e-14, 1e-14];
    let mut found = None;
    for _ in 0..40 {
        let x = Box2::new(m[0] - r[0], m[0] + r[0], m[1] - r[1], m[1] + r[1]);
        let kx = krawczyk(k, x, m, y, alpha);
        if interior(&kx, &x) {
            // Tighten: if 𝒦r(X') ⊆ int X' for X' = 𝒦r(X), keep X' (the fixed point lies in
            // every such box). The orbit's first state is enclosed by 𝒦r of the last box.
            let mut verified = x;
            let mut image = kx;
            for _ in 0..4 {
                let next = krawczyk(k, image, m, y, alpha);
                if !interior(&next, &image) {
                    break;
                }
                verified = image;
                image = next;
            }
            found = Some((verified, image));
            break;
        }
        for (d, rd) in r.iter_mut().enumerate() {
            let need = (kx.hi[d] - m[d]).abs().max((kx.lo[d] - m[d]).abs());
            *rd = (need * 1.5).max(*rd * 2.0);
        }
    }
    let (verified, x) = found?;
    let cap = model::energy_cap(alpha);
    let [xh, xv] = x.sides();
    let in_beta1 = certainly_nonneg(xh) && certainly_lt(model::impact_guard(xh, xv), ZERO);
    if !(in_beta1 && certainly_le(model::energy(xh, xv), cap)) {
        return None;
    }
    let mut states = vec![x];
    let (mut h, mut v) = model::impact_map(xh, xv, alpha);
    for j in 1..k {
        let in_beta2 = certainly_nonneg(h) && certainly_nonneg(model::impact_guard(h, v));
        if !(in_beta2 && certainly_le(model::energy(h, v), cap)) {
            return None;
        }
        states.push(Box2::new(h.inf(), h.sup(), v.inf(), v.sup()));
        if j + 1 < k {
            (h, v) = model::flight_map(h, v);
        }
    }
    Some(PeriodicOrbit {
        period: k,
        states,
        krawczyk_box: verified,
        centre: m,
        preconditioner: y,
    })
}

/// Certifies some e_K, K = 2, …, K_max, on the tile.
pub fn certify_any(tile: AlphaTile) -> Option<PeriodicOrbit> {
    (2..=max_period(tile)).find_map(|k| certify(k, tile))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn e2_is_certified_above_one_third() {
        let tile = AlphaTile::new(0.4, 0.4 + 1e-6).unwrap();
        let orbit = certify(2, tile).expect("e_2 exists at α = 0.4");
        assert_eq!(orbit.states.len(), 2);
        let tile = AlphaTile::new(1.0 / 3.0 + 1e-6, 1.0 / 3.0 + 1.25e-6).unwrap();
        assert!(certify(2, tile).is_some());
    }

    #[test]
    fn nothing_is_certified_below_one_third() {
        let tile = AlphaTile::new(0.3, 0.3).unwrap();
        assert_eq!(max_period(tile), 1);
        assert!(certify_any(tile).is_none());
        assert!(certify(2, tile).is_none());
    }

    #[test]
    fn higher_subharmonics_exist_for_larger_restitution() {
        let tile = AlphaTile::new(0.7, 0.7).unwrap();
        assert!(max_period(tile) >= 5);
        for k in 2..=max_period(tile) {
            assert!(certify(k, tile).is_some(), "K = {k}");
        }
    }
}
