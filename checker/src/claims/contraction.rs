//! Claim `contraction` (section 4.3 with the project's own 𝒦; `proofs/contraction.md`): for
//! every α of the tile, with 𝒦(α) = {b̄ : β̄ ≥ 0, |β̄ − e1(α)₁| ≤ ρ, c|v − e1(α)₂| ≤ ρ}:
//! 𝒦 ⊆ β1 ∩ R, f̄(𝒦) ⊆ 𝒦, and ‖f̄(x) − f̄(y)‖_c ≤ λ‖x − y‖_c on 𝒦, ‖(x, y)‖_c = max(|x|, c|y|).
//!
//! Tile: c > 0, ρ > 0, λ < 1 and sup α(1 + 2/c) ≤ λ. On β1, f̄1(b̄) − e1 = −αA_T(b̄ − e1)
//! (identities 18, 19), and for d = x − y: |α(d₁ + 2d₂)| ≤ α(‖d‖_c + 2‖d‖_c/c) and
//! c|αd₂| ≤ α‖d‖_c, so ‖Df̄1‖_c ≤ α(1 + 2/c) ≤ λ. One cover, chart `sampled`, whose root
//! contains 𝒦(α) for every α ∈ A. Leaves, with z = (box₁ − e1(A)₁) ∩ [−ρ, ρ] and
//! (box₂ − e1(A)₂) ∩ [−ρ/c, ρ/c], the offsets of the box's points of 𝒦:
//! - `o`: one of the two is empty, so the box meets no 𝒦(α);
//! - `c`: sup g(box) < 0 (β1, with β̄ ≥ 0 on 𝒦), sup E(box) ≤ inf E_c(A) (R), z' = −α(z₁ + 2z₂, z₂)
//!   has sup|z'₁| ≤ ρ and sup c|z'₂| ≤ ρ, and the image height −2αg(box) ≥ 0 (identity 20).

use super::{need, nonneg, pt, strict, Chart, ClaimKind, Consts, CoverSpec, TileRules};
use crate::interval::I;
use crate::model::closed as cl;
use crate::num::Num;
use crate::tree::{Bx, Tree};
use serde::Deserialize;
use serde_json::value::RawValue;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Settings {
    norm: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Parameters {
    weight: f64,
    radius: f64,
    lambda: f64,
}

struct Contraction;

/// The norm the claim is stated in.
const NORM: &str = "max(|d beta|, c |d beta_dot|)";

/// Checks the settings `{"norm": NORM}` (also those of `attraction`).
pub fn norm(settings: &RawValue) -> Result<(), String> {
    let s: Settings = strict("settings", settings)?;
    if s.norm != NORM {
        return Err(format!("settings {}: the norm must be {NORM:?}", super::shown(settings)));
    }
    Ok(())
}

/// The claim with its settings `{"norm": NORM}`.
pub fn new(settings: &RawValue) -> Result<Box<dyn ClaimKind>, String> {
    norm(settings)?;
    Ok(Box::new(Contraction))
}

/// The rules of 𝒦(α) on one tile (also the first cover of `attraction`).
pub struct Rules {
    /// The tile's constants.
    pub k: Consts,
    c: I,
    rho: f64,
    /// e1(A).
    pub e1: (I, I),
    /// [−ρ, ρ] and [−ρ/c, ρ/c] (outward).
    ball: (I, I),
}

impl Rules {
    /// The rules of 𝒦 with weight c, radius ρ and factor λ; a certified tile needs c > 0,
    /// ρ > 0, λ < 1 and sup α(1 + 2/c) ≤ λ.
    pub fn new(alpha: &I, c: f64, rho: f64, lambda: f64, certified: bool) -> Result<Rules, String> {
        let k = Consts::new(alpha);
        if certified {
            let ok = c > 0.0
                && rho > 0.0
                && lambda < 1.0
                && [c, rho, lambda].iter().all(|x| x.is_finite());
            need(ok, "c > 0, ρ > 0, λ < 1", &pt(lambda), &pt(1.0))?;
            let l = k.a.clone() * (I::int(1) + I::int(2) / pt(c));
            need(l.le_f(lambda), "α(1 + 2/c) ≤ λ", &l, &pt(lambda))?;
        }
        let rv = (pt(rho) / pt(c)).end(true);
        let ball = (I::new(-rho, rho), (-rv.clone()).hull(&rv));
        let e1 = cl::fixed_point(k.a.clone());
        Ok(Rules { k, c: pt(c), rho, e1, ball })
    }

    /// [−ρ, ρ] and [−ρ/c, ρ/c] rounded inward: a box whose offsets from e1(A) lie in them lies
    /// in 𝒦(α) for every α of the tile.
    pub fn inner_ball(&self) -> (I, I) {
        let rv = (pt(self.rho) / self.c.clone()).end(false);
        (self.ball.0.clone(), (-rv.clone()).hull(&rv))
    }
}

impl ClaimKind for Contraction {
    fn statement(&self) -> String {
        "K(alpha) = {b in A : max(|b1 - e1_1|, c |b2 - e1_2|) <= rho} lies in beta1 and R, \
         f(K) is contained in K, and f is a contraction on K with factor lambda < 1 in the norm \
         max(|x|, c|y|) (𝒦 ⊆ β1 ∩ R, f̄(𝒦) ⊆ 𝒦, ‖Df̄‖_c ≤ λ < 1)"
            .into()
    }

    fn covers(&self) -> &'static [CoverSpec] {
        &[(Chart::Sampled, b"oc", false)]
    }

    fn tile(
        &self,
        alpha: &I,
        parameters: Option<&RawValue>,
        certified: bool,
        _: Vec<Tree>,
    ) -> Result<Box<dyn TileRules>, String> {
        let p: Parameters = strict("parameters", parameters.unwrap_or(RawValue::NULL))?;
        let r = Rules::new(alpha, p.weight, p.radius, p.lambda, certified)?;
        Ok(Box::new(r))
    }
}

impl TileRules for Rules {
    /// The hull of 𝒦(α) over A, [max(0, inf e1₁ − ρ), sup e1₁ + ρ] × (e1₂ + [−ρ/c, ρ/c]), lies
    /// in the root.
    fn root(&self, _: usize, root: &Bx) -> Result<(), String> {
        let h = self.e1.0.clone() + self.ball.0.clone();
        let v = self.e1.1.clone() + self.ball.1.clone();
        let hull = h.meet(&I::new(0.0, f64::INFINITY));
        let inside = hull.within(&root.side(0)) && v.within(&root.side(1));
        need(inside, "𝒦(α) ⊆ root for every α", &hull, &v)
    }

    fn leaf(&self, _: usize, letter: u8, _: u8, b: &Bx) -> Result<(), String> {
        let (h, v, a) = (b.side(0), b.side(1), self.k.a.clone());
        let z1 = (h.clone() - self.e1.0.clone()).meet(&self.ball.0);
        let z2 = (v.clone() - self.e1.1.clone()).meet(&self.ball.1);
        match letter {
            b'o' => need(z1.is_empty() || z2.is_empty(), "box ∩ 𝒦(α) = ∅", &z1, &z2),
            b'c' => {
                need(!z1.is_empty() && !z2.is_empty(), "box ∩ 𝒦(α) ≠ ∅", &z1, &z2)?;
                let g = cl::guard(h.clone(), v.clone());
                need(g.lt_f(0.0), "g(b̄) < 0 (𝒦 ⊆ β1)", &g, &pt(0.0))?;
                let e = cl::energy(h.clone(), v.clone());
                need(e.le(&self.k.ec), "E(b̄) ≤ E_c(α) (𝒦 ⊆ R)", &e, &self.k.ec)?;
                let (y1, y2) = cl::offset_image(z1, z2, a.clone());
                let (y1, y2) = (y1.abs(), self.c.clone() * y2.abs());
                let rho = pt(self.rho);
                need(y1.le_f(self.rho), "|z'₁| ≤ ρ (f̄(𝒦) ⊆ 𝒦)", &y1, &rho)?;
                need(y2.le_f(self.rho), "c|z'₂| ≤ ρ (f̄(𝒦) ⊆ 𝒦)", &y2, &rho)?;
                let height = cl::image_height_from_guard(h, v, a);
                nonneg(&height, "image height −2αg(b̄)")
            }
            _ => Err("no such rule".into()),
        }
    }
}
