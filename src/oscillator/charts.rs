//! Charts of the sampled phase space 𝒜 = {β̄ ≥ 0} in which the guards of the return map are box
//! faces (`proofs/charts.md`).
//!
//! - `impact` (τ, β̄̇) ∈ [0, 2] × [−∞, 1], β̄ = τ (1 − β̄̇): τ is the time to collision (eq. 6),
//!   so the chart is exactly the closure of β1 = {0 ≤ τc < T} and f̄ = f̄1 on it.
//! - `flight` (σ, β̄̇) ∈ [0, +∞] × [−∞, 1], β̄ = σ + 2 (1 − β̄̇): σ = β̄ − T(1 − β̄̇) ≥ 0 is the
//!   height after a whole period, so the chart is β2 ∩ {β̄̇ ≤ 1} and f̄ = f̄2 on it.
//! - `rising` (β̄, β̄̇) ∈ [0, +∞] × [1, +∞]: a ball at least as fast as the launching table never
//!   meets it within the period, so the chart lies in β2 and f̄ = f̄2 on it.
//! - `sampled` (β̄, β̄̇): plain sampled coordinates, for sets such as 𝒦 that lie inside one branch
//!   by a certified guard test.
//!
//! Every point of 𝒜 lies in the chart of its own branch; the charts overlap only on faces, where
//! both branches are proved.

use crate::boxes::Box2;
use crate::interval::I;
use crate::oscillator::model;
use serde::{Deserialize, Serialize};

/// A chart of 𝒜 (module doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Chart {
    /// (τ, β̄̇): the closure of β1.
    Impact,
    /// (σ, β̄̇): β2 with β̄̇ ≤ 1.
    Flight,
    /// (β̄, β̄̇) with β̄̇ ≥ 1: β2.
    Rising,
    /// (β̄, β̄̇): sampled coordinates.
    Sampled,
}

impl Chart {
    /// The stable name used in certificates.
    pub fn name(self) -> &'static str {
        match self {
            Chart::Impact => "impact",
            Chart::Flight => "flight",
            Chart::Rising => "rising",
            Chart::Sampled => "sampled",
        }
    }

    /// The names of the chart's two coordinates.
    pub fn coordinates(self) -> [&'static str; 2] {
        match self {
            Chart::Impact => ["τ", "β̄̇"],
            Chart::Flight => ["σ", "β̄̇"],
            Chart::Rising | Chart::Sampled => ["β̄", "β̄̇"],
        }
    }

    /// The whole chart as a root box (for `sampled`, the caller supplies its own root).
    pub fn full_box(self) -> Box2 {
        let inf = f64::INFINITY;
        match self {
            Chart::Impact => Box2::new(0.0, model::PERIOD, -inf, 1.0),
            Chart::Flight => Box2::new(0.0, inf, -inf, 1.0),
            Chart::Rising => Box2::new(0.0, inf, 1.0, inf),
            Chart::Sampled => Box2::new(0.0, inf, -inf, inf),
        }
    }

    /// Enclosure of the sampled state (β̄, β̄̇) of the chart point(s) (a, v).
    pub fn to_sampled(self, a: I, v: I) -> (I, I) {
        let one = crate::interval::ONE;
        match self {
            Chart::Impact => (model::height_from_collision_time(a, v), v),
            Chart::Flight => (a + crate::interval::TWO * (one - v), v),
            Chart::Rising | Chart::Sampled => (a, v),
        }
    }

    /// An enclosure, in this chart's coordinates, of the points of the sampled box (h, v) that lie
    /// in the chart; `None` if certainly none does.
    pub fn from_sampled(self, h: I, v: I) -> Option<(I, I)> {
        let one = crate::interval::ONE;
        let inf = f64::INFINITY;
        let full = self.full_box();
        let v = v.intersection(full.side(1));
        let a = match self {
            Chart::Impact => {
                let h = h.intersection(crate::interval::iv(0.0, inf));
                if v.is_empty() || h.is_empty() {
                    return None;
                }
                // τ = β̄/(1 − v) with 1 − v ≥ 0; at v = 1 the only chart point is β̄ = 0.
                let gap = one - v;
                if gap.inf() > 0.0 {
                    h / gap
                } else if h.inf() > 0.0 {
                    crate::interval::iv(
                        (crate::interval::pt(h.inf()) / crate::interval::pt(gap.sup())).inf(),
                        inf,
                    )
                } else {
                    full.side(0)
                }
            }
            Chart::Flight => h - crate::interval::TWO * (one - v),
            Chart::Rising | Chart::Sampled => h,
        };
        let a = a.intersection(full.side(0));
        (!a.is_empty() && !v.is_empty()).then_some((a, v))
    }

    /// An enclosure of the sampled image f̄(b̄) of the chart points (a, v), by the chart's own
    /// branch: f̄1 in the impact chart, F^T in the flight and rising charts (in the flight chart
    /// F^T(σ + 2(1 − v), v) = (σ, v − 2) exactly). The sampled chart has no branch of its own.
    pub fn image(self, a: I, v: I, alpha: I) -> Option<(I, I)> {
        let two = crate::interval::TWO;
        match self {
            Chart::Impact => Some(model::impact_map_from_collision_time(a, v, alpha)),
            Chart::Flight => Some((a, v - two)),
            Chart::Rising => Some(model::flight_map(a, v)),
            Chart::Sampled => None,
        }
    }

    /// The sampled-coordinate enclosure of a chart box, as a box.
    pub fn box_to_sampled(self, b: &Box2) -> Box2 {
        let [a, v] = b.sides();
        let (h, v) = self.to_sampled(a, v);
        Box2::new(h.inf(), h.sup(), v.inf(), v.sup())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interval::pt;

    #[test]
    fn chart_points_land_in_their_branch() {
        let (h, v) = Chart::Impact.to_sampled(pt(1.5), pt(-0.5));
        assert!(model::impact_guard(h, v).sup() < 0.0);
        let (h, v) = Chart::Flight.to_sampled(pt(0.25), pt(-0.5));
        assert!(model::impact_guard(h, v).inf() > 0.0);
        let (h1, _) = model::flight_map(h, v);
        assert!((h1.inf() - 0.25).abs() < 1e-15);
    }
}
