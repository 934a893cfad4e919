//! Claim `invariance` (Proposition 1, second half; section 4.2; `proofs/invariance.md`): for
//! every α of the tile, f̄(R(α)) ⊆ R(α), R = {b̄ ∈ 𝒜 : E(b̄) ≤ E_c(α)}.
//!
//! Three covers, one per chart, each the full chart; together they cover 𝒜, and each lies in
//! one branch of f̄ (β1 ⇔ τc ∈ [0, 2): identities 0–2 and 21). Leaves:
//! - impact `o`: inf E(box) > sup E_c(A): no point of R;
//! - impact `b`: inf α(1 − v)(2 − τ) ≥ 0 (the image height, identity 5) and `image_in_r`;
//! - flight and rising `f`: E∘F^T = E (identity 15) and the image height σ (identity 16),
//!   resp. β̄ + 2(v − 1) (identity 17), is ≥ 0 on the box.

use super::{
    beta1_point, min_upper, need, nonneg, pt, strict, Chart, ClaimKind, Consts, CoverSpec,
    TileRules,
};
use crate::format::Witness;
use crate::interval::I;
use crate::model::closed as c;
use crate::tree::{Bx, Tree};
use serde_json::value::RawValue;
use std::collections::BTreeMap;

struct Invariance;

/// The claim; its settings are `{}`.
pub fn new(settings: &RawValue) -> Result<Box<dyn ClaimKind>, String> {
    let s: BTreeMap<String, serde_json::Value> = strict("settings", settings)?;
    if !s.is_empty() {
        return Err(format!("settings {}: invariance has none", super::shown(settings)));
    }
    Ok(Box::new(Invariance))
}

struct Rules(Consts);

impl ClaimKind for Invariance {
    fn statement(&self) -> String {
        "R is invariant: for all alpha in the tile, f(R) is contained in R, where \
         R = {b in A : E(b) <= E_c(alpha)}, E_c = (1+alpha)/(1-alpha)^2 (f̄(R) ⊆ R)"
            .into()
    }

    fn covers(&self) -> &'static [CoverSpec] {
        &[(Chart::Impact, b"ob", false), (Chart::Flight, b"f", false), (Chart::Rising, b"f", false)]
    }

    fn tile(
        &self,
        alpha: &I,
        parameters: Option<&RawValue>,
        _: bool,
        _: Vec<Tree>,
    ) -> Result<Box<dyn TileRules>, String> {
        if parameters.is_some() {
            return Err("invariance tiles have no parameters".into());
        }
        Ok(Box::new(Rules(Consts::new(alpha))))
    }
}

/// The points of R(α) in the β1 box with sampled enclosure (h, v) map into R(α), for every α
/// of the tile, by one of two tests:
/// (1) sup E∘f̄1 ≤ inf E_c(A), with E∘f̄1 enclosed by ½(1 + α − αv)² − αβ̄ (identity 6) and by
///     H(v) − α·max(inf E, 0) (identity 9; E ≥ 0 on 𝒜);
/// (2) sup ΔE + min(0, sup E − inf E_c(A)) ≤ 0: E∘f̄1 − E_c = ΔE + (E − E_c) (identity 7), and
///     E − E_c ≤ min(0, sup E − inf E_c) on R.
pub fn image_in_r(h: I, v: I, k: &Consts) -> Result<(), String> {
    let (a, ec) = (&k.a, &k.ec);
    let e = c::energy(h.clone(), v.clone());
    let direct = c::post_energy(h.clone(), v.clone(), a.clone());
    let via_h = c::potential(v.clone(), a.clone()) - a.clone() * e.max(&pt(0.0)).end(false);
    let u = min_upper(&[direct, via_h]);
    let slack = (e - ec.clone()).min(&pt(0.0));
    let gain = c::delta_e(h, v, a.clone()) + slack;
    if u.le(ec) || gain.le_f(0.0) {
        return Ok(());
    }
    need(false, "E(f̄(b̄)) ≤ E_c(α)", &u, ec).map_err(|e| {
        format!("{e}; ΔE + min(0, E − E_c) ≤ 0 fails: lhs ∈ {}", crate::interval::show(&gain))
    })
}

impl TileRules for Rules {
    fn leaf(&self, k: usize, letter: u8, _: u8, b: &Bx) -> Result<(), String> {
        let (x, v, a, ec) = (b.side(0), b.side(1), self.0.a.clone(), &self.0.ec);
        match (k, letter) {
            (0, b'o') => {
                let e = c::energy(c::impact_height(x, v.clone()), v);
                need(ec.lt(&e), "E(b̄) > E_c(α)", &e, ec)
            }
            (0, b'b') => {
                let height = c::impact_image_height(x.clone(), v.clone(), a);
                nonneg(&height, "β̄' = α(1 − v)(2 − τ)")?;
                image_in_r(c::impact_height(x, v.clone()), v, &self.0)
            }
            (1, b'f') => nonneg(&x, "image height σ"),
            (2, b'f') => {
                let height = c::rising_image_height(x, v);
                nonneg(&height, "image height β̄ + 2(v − 1)")
            }
            _ => Err("no such rule".into()),
        }
    }

    /// A witness: a point of β1 in R(α) whose image has E > E_c(α), for certain.
    fn witness(&self, chart: Chart, w: &Witness) -> Result<(), String> {
        let (k, h, v) = beta1_point(chart, w)?;
        let e = c::energy(h.clone(), v.clone());
        need(e.le(&k.ec), "E(b̄) ≤ E_c(α)", &e, &k.ec)?;
        let e1 = c::post_energy(h, v, k.a.clone());
        need(k.ec.lt(&e1), "E(f̄(b̄)) > E_c(α)", &k.ec, &e1)
    }
}
