//! Claim `attraction` (`proofs/certificate-format.md`, "attraction"): for every α of the tile,
//! 𝒦(α) lies in β1 ∩ R, is invariant and contracting (cover 0, by the rules of `contraction`),
//! and every orbit that starts in R enters 𝒦(α) within N = `returns` returns.
//!
//! Covers 1–3 are the full impact, flight and rising charts (so they cover R, and every point
//! lies in the chart of its own branch); their `a` leaves carry ranks. Leaves:
//! - `o`: inf E(box) > sup E_c(A) (flight chart: E = σ + (v − 2)²/2, identity 22);
//! - `k`: the offsets from e1(A) of the sampled enclosure lie in [−ρ, ρ] × [−ρ/c, ρ/c] rounded
//!   inward, so the box lies in 𝒦(α) for every α (and is bounded);
//! - `a` of rank n: with J the sampled image by the chart's branch (impact
//!   (α(1 − v)(2 − τ), −αv − (1 − α)), identities 4, 5; flight (σ, v − 2), identities 16, 23;
//!   rising (β̄ + 2(v − 1), v − 2), identities 17, 23): (i) inf J₁ ≥ 0; (ii) impact chart:
//!   `invariance::image_in_r` (flight and rising: E∘F^T = E, identity 15); (iii) every leaf of
//!   the three covers whose closed box meets J in its chart's coordinates is `o`, `k`, or `a`
//!   of rank < n.
//!
//! By induction on n, an orbit from a point of R in a rank-n leaf of its own chart is in 𝒦
//! within n returns: its image lies in R ∩ 𝒜, so in a leaf of its own chart that meets J and is
//! not `o`. A failed tile lists a prefix of the covers (one when 𝒦 is not proved, none when it
//! is refuted by a certified periodic orbit, `periodic_orbit`).

use super::contraction::{self, Rules as KRules};
use super::invariance::image_in_r;
use super::periodic_orbit::{self, Orbit};
use super::{need, nonneg, strict, Chart, ClaimKind, Consts, CoverSpec, TileRules};
use crate::interval::I;
use crate::model::closed as c;
use crate::num::Num;
use crate::tree::{Bx, Tree};
use serde::Deserialize;
use serde_json::value::RawValue;
use std::cell::Cell;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Parameters {
    weight: Option<f64>,
    radius: Option<f64>,
    lambda: Option<f64>,
    returns: Option<u64>,
    #[allow(dead_code)] // the orbit's centres, for display
    orbit: Option<Vec<[f64; 2]>>,
    periodic_orbit: Option<Orbit>,
}

/// The charts of covers 1–3.
const CHARTS: [Chart; 3] = [Chart::Impact, Chart::Flight, Chart::Rising];

/// Overlap-search steps allowed per kept node of a tile (plus a fixed allowance); prover
/// certificates use about 30, a search from the root costs about twice the depth.
const STEPS_PER_NODE: u64 = 1024;

struct Attraction;

/// The claim with its settings `{"norm": …}` (as `contraction`).
pub fn new(settings: &RawValue) -> Result<Box<dyn ClaimKind>, String> {
    contraction::norm(settings)?;
    Ok(Box::new(Attraction))
}

struct Rules {
    kset: KRules,
    /// The ball of 𝒦 rounded inward.
    inner: (I, I),
    /// Covers 1–3.
    trees: Vec<Tree>,
    /// Overlap-search steps left.
    budget: Cell<u64>,
}

/// A failed tile refuted by a validated orbit of this period.
struct Refuted(u32);

impl TileRules for Refuted {
    fn leaf(&self, _: usize, _: u8, _: u8, _: &Bx) -> Result<(), String> {
        Err("a refuted tile proves no leaf".into())
    }
    fn refuted(&self) -> Option<u32> {
        Some(self.0)
    }
}

impl ClaimKind for Attraction {
    fn statement(&self) -> String {
        "every orbit that starts in R enters K(alpha) within N returns, and K(alpha) is \
         invariant and contracting, for every alpha in the tile; with energy-loss and invariance \
         this makes e1 globally asymptotically stable on A (∀ b̄ ∈ R ∃ n ≤ N: f̄ⁿ(b̄) ∈ 𝒦)"
            .into()
    }

    fn covers(&self) -> &'static [CoverSpec] {
        &[
            (Chart::Sampled, b"oc", false),
            (Chart::Impact, b"oka", true),
            (Chart::Flight, b"oka", true),
            (Chart::Rising, b"oka", true),
        ]
    }

    fn partial(&self) -> bool {
        true
    }

    fn tile(
        &self,
        alpha: &I,
        parameters: Option<&RawValue>,
        certified: bool,
        trees: Vec<Tree>,
    ) -> Result<Box<dyn TileRules>, String> {
        let p: Parameters = strict("parameters", parameters.unwrap_or(RawValue::NULL))?;
        let kset = (p.weight, p.radius, p.lambda);
        if let Some(o) = &p.periodic_orbit {
            let alone = !certified && kset == (None, None, None) && p.returns.is_none();
            ensure!(alone, "a periodic_orbit is the only parameter of a failed tile");
            let period = periodic_orbit::check(o, &Consts::new(alpha))
                .map_err(|e| format!("periodic orbit: {e}"))?;
            return Ok(Box::new(Refuted(period)));
        }
        let (Some(w), Some(r), Some(l), None) = (p.weight, p.radius, p.lambda, &p.orbit) else {
            return Err("parameters need weight, radius and lambda, or a periodic_orbit".into());
        };
        let kset = KRules::new(alpha, w, r, l, certified)?;
        let nodes = trees.iter().flat_map(Tree::nodes);
        let top = nodes.map(|n| n.rank).max().unwrap_or(0);
        ensure!(
            !certified || p.returns == Some(u64::from(top)),
            "returns is {:?}, the largest rank is {top}",
            p.returns
        );
        let size: usize = trees.iter().map(Tree::len).sum();
        Ok(Box::new(Rules {
            inner: kset.inner_ball(),
            kset,
            trees,
            budget: Cell::new(STEPS_PER_NODE * (size as u64 + 256)),
        }))
    }
}

/// The sampled enclosure (β̄, v) of the chart box x × v.
fn sampled(chart: Chart, x: I, v: I) -> (I, I) {
    match chart {
        Chart::Impact => (c::impact_height(x, v.clone()), v),
        Chart::Flight => (c::flight_height(x, v.clone()), v),
        _ => (x, v),
    }
}

/// An enclosure in `chart`'s coordinates of the points of the sampled box (h, v) that lie in
/// the chart, as a binary64 box; None if there are none.
fn in_chart(chart: Chart, h: &I, v: &I) -> Option<Bx> {
    let full = chart.full_box()?;
    let (h, v) = (h.meet(&I::new(0.0, f64::INFINITY)), v.meet(&full.side(1)));
    if h.is_empty() || v.is_empty() {
        return None;
    }
    let positive = |x: &I| x.inf().is_some_and(|a| *a > 0);
    let x = match chart {
        // τ = β̄/(1 − v); at v = 1 the chart points have β̄ = 0 and any τ.
        Chart::Impact => {
            let gap = I::int(1) - v.clone();
            if positive(&gap) {
                h / gap
            } else if !positive(&h) {
                full.side(0)
            } else if gap.sup().is_some_and(|g| *g > 0) {
                I::new((h.end(false) / gap.end(true)).outer()?[0], f64::INFINITY)
            } else {
                return None;
            }
        }
        Chart::Flight => h - I::int(2) * (I::int(1) - v.clone()),
        _ => h,
    };
    Some(Bx::new(x.meet(&full.side(0)).outer()?, v.outer()?))
}

impl Rules {
    /// Rule `a` of rank n on the chart box x × v.
    fn attracted(&self, chart: Chart, n: u8, x: I, v: I) -> Result<(), String> {
        let k = &self.kset.k;
        let (h1, v1) = match chart {
            Chart::Impact => {
                let h = c::impact_height(x.clone(), v.clone());
                image_in_r(h, v.clone(), k).map_err(|e| format!("(ii) {e}"))?;
                let h1 = c::impact_image_height(x, v.clone(), k.a.clone());
                (h1, c::impact_velocity(v, k.a.clone()))
            }
            Chart::Flight => (x, c::flight_velocity(v)),
            _ => (c::rising_image_height(x, v.clone()), c::flight_velocity(v)),
        };
        nonneg(&h1, "(i) image height")?;
        for (tree, chart) in self.trees.iter().zip(CHARTS) {
            let Some(q) = in_chart(chart, &h1, &v1) else {
                continue;
            };
            tree.meeting(&q, &self.budget, |m| {
                let ok = m.c == b'o' || m.c == b'k' || (m.c == b'a' && m.rank < n);
                ensure!(
                    ok,
                    "(iii) the image meets the {} leaf '{}' of rank {} with box {}: not o, k or a of rank < {n}",
                    chart.name(),
                    char::from(m.c),
                    m.rank,
                    m.bx.show()
                );
                Ok(())
            })?;
        }
        Ok(())
    }
}

impl TileRules for Rules {
    fn root(&self, k: usize, root: &Bx) -> Result<(), String> {
        match k {
            0 => self.kset.root(k, root),
            _ => Ok(()),
        }
    }

    fn leaf(&self, k: usize, letter: u8, rank: u8, b: &Bx) -> Result<(), String> {
        let Some(&chart) = k.checked_sub(1).and_then(|i| CHARTS.get(i)) else {
            return self.kset.leaf(k, letter, rank, b);
        };
        let (x, v, ec) = (b.side(0), b.side(1), &self.kset.k.ec);
        match letter {
            b'o' => {
                let e = match chart {
                    Chart::Flight => c::flight_energy(x, v),
                    _ => {
                        let (h, v) = sampled(chart, x, v);
                        c::energy(h, v)
                    }
                };
                need(ec.lt(&e), "E(b̄) > E_c(α)", &e, ec)
            }
            b'k' => {
                let (h, v) = sampled(chart, x, v);
                let (e1, ball) = (&self.kset.e1, &self.inner);
                let (z1, z2) = (h - e1.0.clone(), v - e1.1.clone());
                let inside = z1.within(&ball.0) && z2.within(&ball.1);
                need(inside, "b̄ − e1(α) ∈ [−ρ, ρ] × [−ρ/c, ρ/c] (b̄ ∈ 𝒦(α))", &z1, &z2)
            }
            b'a' => self.attracted(chart, rank, x, v),
            _ => Err("no such rule".into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const INF: f64 = f64::INFINITY;

    fn bx(b: Option<Bx>) -> Option<[f64; 4]> {
        b.map(|b| [b.lo[0], b.hi[0], b.lo[1], b.hi[1]])
    }

    #[test]
    fn sampled_boxes_in_chart_coordinates() {
        let (h, v) = (I::new(1.0, 2.0), I::new(-1.0, 0.0));
        assert_eq!(bx(in_chart(Chart::Impact, &h, &v)), Some([0.5, 2.0, -1.0, 0.0]));
        assert_eq!(bx(in_chart(Chart::Flight, &h, &v)), Some([0.0, 0.0, -1.0, 0.0]));
        assert_eq!(bx(in_chart(Chart::Rising, &h, &v)), None);
        // v reaches 1: τ ≥ inf β̄/sup(1 − v), unless β̄ may be 0 (then any τ).
        let v = I::new(0.5, 3.0);
        assert_eq!(bx(in_chart(Chart::Impact, &h, &v)), Some([2.0, 2.0, 0.5, 1.0]));
        let h0 = I::new(0.0, 2.0);
        assert_eq!(bx(in_chart(Chart::Impact, &h0, &v)), Some([0.0, 2.0, 0.5, 1.0]));
        assert_eq!(bx(in_chart(Chart::Impact, &h, &I::new(1.0, 3.0))), None);
        assert_eq!(bx(in_chart(Chart::Rising, &h, &v)), Some([1.0, 2.0, 1.0, 3.0]));
        assert_eq!(
            bx(in_chart(Chart::Flight, &I::new(5.0, INF), &I::new(-INF, 1.0))),
            Some([0.0, INF, -INF, 1.0])
        );
        assert_eq!(bx(in_chart(Chart::Impact, &I::new(-2.0, -1.0), &v)), None);
    }
}
