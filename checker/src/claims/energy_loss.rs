//! Claim `energy-loss` (Proposition 1, first half; appendix A.3; `proofs/energy-loss.md`): for
//! every α of the tile and every b̄ ∈ β1 ∖ R(α), ΔE(b̄) = E(f̄1(b̄)) − E(b̄) ≤ B(α), with B the
//! corrected supremum ΔE_sup, the paper's printed bound, or a constant.
//!
//! One cover, the impact chart [0, 2] × [−∞, 1] ∋ (τ, v), β̄ = τ(1 − v). Leaves:
//! - `o`: sup E(box) ≤ inf E_c(A): the box lies in R, outside the domain;
//! - `b`: min(sup ΔE(box), sup[H(V) − (1 + α)·max(inf E(box), inf E_c(A))]) ≤ inf B(A). Both are
//!   upper bounds of ΔE at the box's points in β1 ∖ R: identity 7 (ΔE closed form) and
//!   identity 8 (ΔE = H(v) − (1 + α)E with E > E_c there);
//! - `m`: with C ⊇ v1(A): (i) inf V ≤ sup C ⇒ inf k'([inf V, sup C]) ≥ 0, (ii) sup V ≥ inf C ⇒
//!   sup H'([inf C, sup V]) ≤ 0, (iii) unless B = ΔE_sup, sup ΔE_sup(A) ≤ inf B(A). A point
//!   with v ≤ v1(α) has ΔE = k(v) − (1 + α)β̄ ≤ k(v) ≤ k(v1) (identities 10, 11); a point with
//!   v ≥ v1(α) has ΔE = H(v) − (1 + α)E < H(v) − (1 + α)E_c ≤ H(v1) − (1 + α)E_c (identity 12);
//!   both ends are ΔE(0, v1) = ΔE_sup(α) since E(0, v1) = E_c (identities 13, 14).
//!
//! A certified tile also needs sup B(A) < 0: a bound that is not negative proves no loss.

use super::{
    beta1_point, min_upper, need, pt, strict, Chart, ClaimKind, Consts, CoverSpec, TileRules,
};
use crate::format::Witness;
use crate::interval::I;
use crate::model::closed as c;
use crate::num::Num;
use crate::tree::{Bx, Tree};
use serde::Deserialize;
use serde_json::value::RawValue;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Bound {
    Supremum,
    Paper,
    Value(f64),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Settings {
    bound: BoundRecord,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BoundRecord {
    kind: String,
    value: Option<f64>,
}

struct EnergyLoss(Bound);

/// The claim with its settings `{"bound": {"kind": …}}`.
pub fn new(settings: &RawValue) -> Result<Box<dyn ClaimKind>, String> {
    let s: Settings = strict("settings", settings)?;
    let bound = match (s.bound.kind.as_str(), s.bound.value) {
        ("supremum", None) => Bound::Supremum,
        ("paper", None) => Bound::Paper,
        ("value", Some(x)) if x.is_finite() => Bound::Value(x),
        _ => return Err(format!("settings {}: unknown bound", super::shown(settings))),
    };
    Ok(Box::new(EnergyLoss(bound)))
}

struct Rules {
    k: Consts,
    bound: Bound,
    /// B(A).
    b: I,
    /// ΔE_sup(A).
    sup: I,
    /// C ⊇ v1(A): −√(2E_c) ∩ −s/(1 − α), both equal to v1 (identity 13 and s/(1 − α) > 0).
    corner: I,
}

fn bound_over(bound: Bound, k: &Consts) -> I {
    match bound {
        Bound::Supremum => c::delta_e_sup(k.a.clone(), k.s.clone()),
        Bound::Paper => c::paper_bound(k.a.clone(), k.s.clone()),
        Bound::Value(x) => pt(x),
    }
}

/// Proves B(α) < c (`strict`) or B(α) ≤ c for every α ∈ A, halving A (up to 2¹⁶ pieces)
/// where one enclosure over A is too wide; any split point of A gives two pieces that cover it.
fn at_most(bound: Bound, alpha: &I, c: &I, strict: bool, depth: u32) -> Result<(), String> {
    let b = bound_over(bound, &Consts::new(alpha));
    if (strict && b.lt(c)) || (!strict && b.le(c)) {
        return Ok(());
    }
    if let (Some(lo), Some(hi), true) = (alpha.inf(), alpha.sup(), depth < 16) {
        let mid = (lo.clone() + hi) / 2u32;
        if lo < &mid && &mid < hi {
            at_most(bound, &I::span(lo.clone(), mid.clone()), c, strict, depth + 1)?;
            return at_most(bound, &I::span(mid, hi.clone()), c, strict, depth + 1);
        }
    }
    let what = if strict {
        "B(α) < 0 (a loss of energy)"
    } else {
        "B(α) ≤ −loss_per_impact_at_least"
    };
    need(false, what, &b, c)
}

/// The part of `consequences` a user relies on (eq. 26): every impact outside R loses at least
/// this much energy. The other entries are derived from it and E_c, for display.
#[derive(Deserialize)]
struct Consequences {
    loss_per_impact_at_least: f64,
}

impl ClaimKind for EnergyLoss {
    fn statement(&self) -> String {
        let b = match self.0 {
            Bound::Supremum => "ΔE_sup(α)".to_string(),
            Bound::Paper => "ΔE_sup,paper(α)".to_string(),
            Bound::Value(x) => format!("{x}"),
        };
        format!(
            "every state of beta1 outside R loses energy at its impact: for all alpha in the tile \
             and all b in beta1 \\ R, dE(b) = E(f1(b)) - E(b) <= {b} (ΔE(b̄) ≤ {b} on β1 ∖ R)"
        )
    }

    fn covers(&self) -> &'static [CoverSpec] {
        &[(Chart::Impact, b"obm", false)]
    }

    /// `loss_per_impact_at_least` = L needs B(α) ≤ −L for every α of the range, so that every
    /// impact outside R loses at least L.
    fn consequences(&self, range: &I, c: &RawValue) -> Result<(), String> {
        let Consequences { loss_per_impact_at_least: loss } =
            serde_json::from_str(c.get()).map_err(|e| format!("{}: {e}", super::shown(c)))?;
        if !loss.is_finite() {
            return Err(format!("loss_per_impact_at_least {loss} is not finite"));
        }
        at_most(self.0, range, &pt(-loss), false, 0)
    }

    fn qualifier(&self) -> Option<String> {
        match self.0 {
            Bound::Supremum => None,
            Bound::Paper => Some("ΔE ≤ the paper's bound".into()),
            Bound::Value(x) => Some(format!("ΔE ≤ {x:?}")),
        }
    }

    fn tile(
        &self,
        alpha: &I,
        parameters: Option<&RawValue>,
        certified: bool,
        _: Vec<Tree>,
    ) -> Result<Box<dyn TileRules>, String> {
        if parameters.is_some() {
            return Err("energy-loss tiles have no parameters".into());
        }
        let k = Consts::new(alpha);
        let corner = -(I::int(2) * k.ec.clone()).sqrt();
        let corner = corner.meet(&c::corner_velocity(k.a.clone(), k.s.clone()));
        let (b, sup) = (bound_over(self.0, &k), c::delta_e_sup(k.a.clone(), k.s.clone()));
        if certified {
            at_most(self.0, alpha, &pt(0.0), true, 0)?;
        }
        Ok(Box::new(Rules { k, bound: self.0, b, sup, corner }))
    }
}

impl Rules {
    fn monotone(&self, v: &I) -> Result<(), String> {
        let a = &self.k.a;
        let (Some(vlo), Some(vhi), Some(clo), Some(chi)) =
            (v.inf(), v.sup(), self.corner.inf(), self.corner.sup())
        else {
            return Err("the corner velocity v1(A) has no enclosure".into());
        };
        if vlo <= chi {
            let slope = c::edge_slope(I::span(vlo.clone(), chi.clone()), a.clone());
            need(slope.ge_f(0.0), "(i) k'(v) ≥ 0 on [inf V, sup v1(A)]", &slope, &pt(0.0))?;
        }
        if vhi >= clo {
            let slope = c::potential_slope(I::span(clo.clone(), vhi.clone()), a.clone());
            need(slope.le_f(0.0), "(ii) H'(v) ≤ 0 on [inf v1(A), sup V]", &slope, &pt(0.0))?;
        }
        if self.bound != Bound::Supremum {
            need(self.sup.le(&self.b), "(iii) ΔE_sup(α) ≤ B(α)", &self.sup, &self.b)?;
        }
        Ok(())
    }
}

impl TileRules for Rules {
    fn leaf(&self, _: usize, letter: u8, _: u8, b: &Bx) -> Result<(), String> {
        let (t, v, a) = (b.side(0), b.side(1), self.k.a.clone());
        let h = c::impact_height(t, v.clone());
        let e = c::energy(h.clone(), v.clone());
        match letter {
            b'o' => need(e.le(&self.k.ec), "E(b̄) ≤ E_c(α)", &e, &self.k.ec),
            b'b' => {
                let direct = c::delta_e(h, v.clone(), a.clone());
                let floor = e.max(&self.k.ec).end(false);
                let via_h = c::potential(v, a.clone()) - (I::int(1) + a) * floor;
                let u = min_upper(&[direct, via_h]);
                need(u.le(&self.b), "ΔE(b̄) ≤ B(α)", &u, &self.b)
            }
            b'm' => self.monotone(&v),
            _ => Err("no such rule".into()),
        }
    }

    /// A witness: a point of the chart's β1 part with E > E_c(α) and ΔE > B(α) for certain.
    fn witness(&self, chart: Chart, w: &Witness) -> Result<(), String> {
        let (k, h, v) = beta1_point(chart, w)?;
        let e = c::energy(h.clone(), v.clone());
        need(k.ec.lt(&e), "E(b̄) > E_c(α)", &k.ec, &e)?;
        let (de, b) = (c::delta_e(h, v, k.a.clone()), bound_over(self.bound, &k));
        need(b.lt(&de), "ΔE(b̄) > B(α)", &b, &de)
    }
}
