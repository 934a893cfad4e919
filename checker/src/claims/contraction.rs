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

use super::{need, pt, strict, Chart, ClaimKind, Consts, TileRules};
use crate::interval::I;
use crate::model::closed as cl;
use crate::num::Num;
use crate::tree::Bx;
use serde::Deserialize;
use serde_json::Value;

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

/// The claim with its settings `{"norm": NORM}`.
pub fn new(settings: &Value) -> Result<Box<dyn ClaimKind>, String> {
    let s: Settings = strict("settings", settings)?;
    if s.norm != NORM {
        return Err(format!("settings {settings}: the norm must be {NORM:?}"));
    }
    Ok(Box::new(Contraction))
}

struct Rules {
    k: Consts,
    c: I,
    rho: f64,
    /// e1(A).
    e1: (I, I),
    /// [−ρ, ρ] and [−ρ/c, ρ/c] (outward).
    ball: (I, I),
}

impl ClaimKind for Contraction {
    fn covers(&self) -> &'static [(Chart, &'static [u8])] {
        &[(Chart::Sampled, b"oc")]
    }

    fn tile(
        &self,
        alpha: &I,
        parameters: Option<&Value>,
        certified: bool,
    ) -> Result<Box<dyn TileRules>, String> {
        let p: Parameters = strict("parameters", parameters.unwrap_or(&Value::Null))?;
        let k = Consts::new(alpha);
        let (c, rho) = (pt(p.weight), p.radius);
        if certified {
            let ok = p.weight > 0.0
                && rho > 0.0
                && p.lambda < 1.0
                && [p.weight, rho, p.lambda].iter().all(|x| x.is_finite());
            need(ok, "c > 0, ρ > 0, λ < 1", &pt(p.lambda), &pt(1.0))?;
            let lambda = k.a.clone() * (I::int(1) + I::int(2) / c.clone());
            need(
                lambda.le_f(p.lambda),
                "α(1 + 2/c) ≤ λ",
                &lambda,
                &pt(p.lambda),
            )?;
        }
        let rv = (pt(rho) / c.clone())
            .sup()
            .cloned()
            .map(I::point)
            .unwrap_or(I::EMPTY);
        let ball = (I::new(-rho, rho), (-rv.clone()).hull(&rv));
        let e1 = cl::fixed_point(k.a.clone());
        Ok(Box::new(Rules {
            k,
            c,
            rho,
            e1,
            ball,
        }))
    }
}

impl TileRules for Rules {
    /// The hull of 𝒦(α) over A, [max(0, inf e1₁ − ρ), sup e1₁ + ρ] × (e1₂ + [−ρ/c, ρ/c]), lies
    /// in the root.
    fn root(&self, _: usize, root: &Bx) -> Result<(), String> {
        let h = self.e1.0.clone() + self.ball.0.clone();
        let v = self.e1.1.clone() + self.ball.1.clone();
        let hull = h.meet(&I::new(0.0, f64::INFINITY));
        let (r0, r1) = (root.side(0), root.side(1));
        let inside = |x: &I, r: &I| r.meet(x) == *x && !x.is_empty();
        need(
            inside(&hull, &r0) && inside(&v, &r1),
            "𝒦(α) ⊆ root for every α",
            &hull,
            &v,
        )
    }

    fn leaf(&self, _: usize, letter: u8, b: &Bx) -> Result<(), String> {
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
                need(
                    y1.le_f(self.rho),
                    "|z'₁| ≤ ρ (f̄(𝒦) ⊆ 𝒦)",
                    &y1,
                    &pt(self.rho),
                )?;
                need(
                    y2.le_f(self.rho),
                    "c|z'₂| ≤ ρ (f̄(𝒦) ⊆ 𝒦)",
                    &y2,
                    &pt(self.rho),
                )?;
                let height = cl::image_height_from_guard(h, v, a);
                need(
                    height.ge_f(0.0),
                    "image height −2αg(b̄) ≥ 0",
                    &height,
                    &pt(0.0),
                )
            }
            _ => Err("no such rule".into()),
        }
    }
}
