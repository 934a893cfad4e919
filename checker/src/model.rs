//! The relaxation-oscillator juggler in normalized units (γ = 1, ρ̇0 = 1, T = 2), twice:
//!
//! 1. `first`: the physics, step by step: free flight F^t (ÿ = −1), the table launched from
//!    height 0 at speed 1 at every τ ≡ 0 (mod 2), the ball flown to the collision, restitution
//!    (the table is unaffected, eq. 2–3) and flight to the end of the period. Nothing here is a
//!    closed form of the return map.
//! 2. `closed`: the closed forms the leaf rules of `proofs/certificate-format.md` evaluate.
//!
//! Both are generic over `Num`; `identities` proves, exactly, that the closed forms agree with
//! the physics, and the claims evaluate the very same functions over MPFR intervals.

use crate::num::Num;

fn n<T: Num>(k: i64) -> T {
    T::int(k)
}

/// First principles.
pub mod first {
    use super::n;
    use crate::num::Num;

    /// Free flight for time t: F^t(y, ẏ) = (y + ẏt − t²/2, ẏ − t) (eq. 1 with γ = 1).
    pub fn fly<T: Num>(y: T, yd: T, t: T) -> (T, T) {
        let y1 = y + yd.clone() * t.clone() - t.clone().sqr() / n(2);
        (y1, yd - t)
    }

    /// The table t ∈ [0, 2) after its launch from height 0 at speed 1: it flies freely.
    pub fn table<T: Num>(t: T) -> (T, T) {
        fly(n(0), n(1), t)
    }

    /// The ball's velocity just after it hits the table moving at `table_v`: the relative
    /// velocity is reversed and scaled by α (eq. 2), the much heavier table is unaffected.
    pub fn rebound<T: Num>(ball_v: T, table_v: T, alpha: T) -> T {
        table_v.clone() - alpha * (ball_v - table_v)
    }

    /// Height of the ball above the table, t after the sample (β̄, β̄̇) = (h, v).
    pub fn gap<T: Num>(h: T, v: T, t: T) -> T {
        fly(h, v, t.clone()).0 - table(t).0
    }

    /// Relative velocity ẏ − ρ̇ of ball and table, t after the sample.
    pub fn approach<T: Num>(h: T, v: T, t: T) -> T {
        fly(h, v, t.clone()).1 - table(t).1
    }

    /// The state at the end of the period of a ball sampled at (h, v) that hits the table at
    /// time `tau`: fly to τ, rebound off the table, fly the remaining 2 − τ.
    pub fn impact_return<T: Num>(h: T, v: T, tau: T, alpha: T) -> (T, T) {
        let (y, yd) = fly(h, v, tau.clone());
        let table_v = table(tau.clone()).1;
        fly(y, rebound(yd, table_v, alpha), n::<T>(2) - tau)
    }

    /// The state at the end of the period without an impact: F^T.
    pub fn flight_return<T: Num>(h: T, v: T) -> (T, T) {
        fly(h, v, n(2))
    }
}

/// The closed forms of `proofs/certificate-format.md`, written as evaluated (the expression
/// shapes follow the page, so enclosures are as tight as the prover's or tighter).
pub mod closed {
    use super::n;
    use crate::num::Num;

    /// β̄ of the impact-chart point (τ, v): τ(1 − v).
    pub fn impact_height<T: Num>(tau: T, v: T) -> T {
        tau * (n::<T>(1) - v)
    }

    /// β̄ of the flight-chart point (σ, v): σ + 2(1 − v).
    pub fn flight_height<T: Num>(sigma: T, v: T) -> T {
        sigma + n::<T>(2) * (n::<T>(1) - v)
    }

    /// Total energy E(β̄, v) = β̄ + v²/2 (eq. 14), by definition; flight conserves it.
    pub fn energy<T: Num>(h: T, v: T) -> T {
        h + v.sqr() / n(2)
    }

    /// g(β̄, v) = β̄/2 + v − 1.
    pub fn guard<T: Num>(h: T, v: T) -> T {
        h / n(2) + v - n(1)
    }

    /// E_c(α) = (1 + α)/(1 − α)².
    pub fn energy_cap<T: Num>(a: T) -> T {
        (n::<T>(1) + a.clone()) / (n::<T>(1) - a).sqr()
    }

    /// f̄1(β̄, v) = (α(2(1 − v) − β̄), −αv − (1 − α)).
    pub fn f1<T: Num>(h: T, v: T, a: T) -> (T, T) {
        let h1 = a.clone() * (n::<T>(2) * (n::<T>(1) - v.clone()) - h);
        (h1, impact_velocity(v, a))
    }

    /// The velocity after f̄1: −αv − (1 − α).
    pub fn impact_velocity<T: Num>(v: T, a: T) -> T {
        -(a.clone() * v) - (n::<T>(1) - a)
    }

    /// The velocity after F^T: v − 2.
    pub fn flight_velocity<T: Num>(v: T) -> T {
        v - n(2)
    }

    /// E at the flight-chart point (σ, v): σ + (v − 2)²/2.
    pub fn flight_energy<T: Num>(sigma: T, v: T) -> T {
        sigma + (v - n(2)).sqr() / n(2)
    }

    /// P = (F^T)^{K−1} ∘ f̄1 (f̄1 closed, identities 3 and 4; F^T from first principles).
    pub fn return_map<T: Num>(k: u32, h: T, v: T, a: T) -> (T, T) {
        let (mut h, mut v) = f1(h, v, a);
        for _ in 1..k {
            (h, v) = super::first::flight_return(h, v);
        }
        (h, v)
    }

    /// DP = −αA_{2K} = [[−α, −2Kα], [0, −α]], the Jacobian of `return_map`.
    pub fn return_jacobian<T: Num>(k: u32, a: T) -> [[T; 2]; 2] {
        let two_k = n::<T>(2 * i64::from(k));
        [[-a.clone(), -(two_k * a.clone())], [n(0), -a]]
    }

    /// β̄' in the impact chart: α(1 − v)(2 − τ).
    pub fn impact_image_height<T: Num>(tau: T, v: T, a: T) -> T {
        a * (n::<T>(1) - v) * (n::<T>(2) - tau)
    }

    /// E∘f̄1 = ½(1 + α − αv)² − αβ̄.
    pub fn post_energy<T: Num>(h: T, v: T, a: T) -> T {
        let c = n::<T>(1) + a.clone() - a.clone() * v;
        c.sqr() / n(2) - a * h
    }

    /// ΔE = (1 + α)[(1 + α)/2 − β̄ − v(α + (1 − α)v/2)].
    pub fn delta_e<T: Num>(h: T, v: T, a: T) -> T {
        let one_a = n::<T>(1) + a.clone();
        let inner = one_a.clone() / n(2) - h - v.clone() * (a.clone() + (n::<T>(1) - a) * v / n(2));
        one_a * inner
    }

    /// H(v) = ½[(1 + α − αv)² + αv²].
    pub fn potential<T: Num>(v: T, a: T) -> T {
        let c = n::<T>(1) + a.clone() - a.clone() * v.clone();
        (c.sqr() + a * v.sqr()) / n(2)
    }

    /// H'(v) = α(1 + α)(v − 1).
    pub fn potential_slope<T: Num>(v: T, a: T) -> T {
        a.clone() * (n::<T>(1) + a) * (v - n(1))
    }

    /// k'(v) = −(1 + α)(α + (1 − α)v), k(v) = ΔE(0, v).
    pub fn edge_slope<T: Num>(v: T, a: T) -> T {
        -((n::<T>(1) + a.clone()) * (a.clone() + (n::<T>(1) - a) * v))
    }

    /// The corner velocity v1 = −√(2E_c(α)) written as −s/(1 − α), s = √(2(1 + α)).
    pub fn corner_velocity<T: Num>(a: T, s: T) -> T {
        -(s / (n::<T>(1) - a))
    }

    /// ΔE_sup(α) = −(1 + α)/(1 − α)·[(1 + α)²/2 − αs], s = √(2(1 + α)).
    pub fn delta_e_sup<T: Num>(a: T, s: T) -> T {
        let one_a = n::<T>(1) + a.clone();
        -(one_a.clone() / (n::<T>(1) - a.clone()) * (one_a.sqr() / n(2) - a * s))
    }

    /// The paper's bound [−(1 + α)/(1 − α) + 1 + α − sα/(1 − α)](1 + α), s = √(2(1 + α)) (a
    /// bound a claim may name, not a property of the model).
    pub fn paper_bound<T: Num>(a: T, s: T) -> T {
        let one_a = n::<T>(1) + a.clone();
        let one_m = n::<T>(1) - a.clone();
        (-(one_a.clone() / one_m.clone()) + n(1) + a.clone() - s * a / one_m) * one_a
    }

    /// e1(α) = (4α/(1 + α)², −(1 − α)/(1 + α)).
    pub fn fixed_point<T: Num>(a: T) -> (T, T) {
        let one_a = n::<T>(1) + a.clone();
        (n::<T>(4) * a.clone() / one_a.clone().sqr(), -((n::<T>(1) - a) / one_a))
    }

    /// z' = −α A_T z = −α(z₁ + 2z₂, z₂): the image offset from e1 of a point at offset z.
    pub fn offset_image<T: Num>(z1: T, z2: T, a: T) -> (T, T) {
        (-(a.clone() * (z1 + n::<T>(2) * z2.clone())), -(a * z2))
    }

    /// The image height on β1 in sampled coordinates: −2α·g(β̄, v).
    pub fn image_height_from_guard<T: Num>(h: T, v: T, a: T) -> T {
        -(n::<T>(2) * a * guard(h, v))
    }

    /// The image height of the rising chart point (β̄, v) under F^T: β̄ + 2(v − 1).
    pub fn rising_image_height<T: Num>(h: T, v: T) -> T {
        h + n::<T>(2) * (v - n(1))
    }
}
