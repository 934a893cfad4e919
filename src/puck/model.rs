//! The puck juggler's impact map, eqs. (1)–(4) of Bühler, Koditschek & Kindlmann (1988), from first
//! principles (`proofs/puck.md` §1), written once over [`Real`] so that the same code runs on
//! `f64`, on intervals and on dual numbers. Its domain is x > 0 (the bar's half-plane; x < 0 is the
//! mirror image).
//!
//! State w = (x, z, ẋ, ż) just before an impact (impact point p = (x, z) on the bar, velocity
//! ṗ); input u = (u₁, u₂): u₁ the flight time to the next impact, u₂ the bar's velocity at p
//! along the bar normal. The bar turns about the origin, so it passes through p: its direction
//! is e∥ = p/|p| = (c, s) = (cos θ, sin θ) with θ = atan(z/x), computed without a transcendental
//! function as t = z/x, c = 1/√(1 + t²), s = t c (the same numbers as x/|p|, z/|p| for x > 0,
//! but with no dependency between numerator and denominator, so that interval enclosures stay
//! tight: at z = 0 they are exactly c = 1, s = 0). Its normal is e⊥ = (−s, c). At the impact
//! (eqs. 1–3)
//!
//!   v∥' = v∥ = c ẋ + s ż,   v⊥' = −α v⊥ + (1 + α) u₂ with v⊥ = −s ẋ + c ż,
//!   ṗ' = v∥ e∥ + v⊥' e⊥,
//!
//! and the puck then flies for u₁ under gravity −g along z (eq. 4, a = (0, g/2)):
//!
//!   f(w, u) = (p + ṗ' u₁ − a u₁², ṗ' − 2 a u₁).

use crate::real::Real;

/// The state (x, z, ẋ, ż).
pub type State<T> = [T; 4];
/// The input (u₁, u₂).
pub type Input<T> = [T; 2];

/// The bar direction (c, s) = p/|p| through the impact point p = (x, z), x > 0:
/// t = z/x, c = 1/√(1 + t²), s = t c.
pub fn bar_direction<T: Real>(x: T, z: T) -> (T, T) {
    let t = z / x;
    let c = T::cst(1.0) / (T::cst(1.0) + t.sqr()).sqrt();
    (c, t * c)
}

/// The velocity ṗ' just after an impact at p with velocity ṗ before it (eqs. 1–3): normal
/// component reflected with restitution α about the bar velocity u₂, parallel component kept.
pub fn impact<T: Real>(w: &State<T>, u2: T, alpha: T) -> [T; 2] {
    let (c, s) = bar_direction(w[0], w[1]);
    let (xd, zd) = (w[2], w[3]);
    let v_par = c * xd + s * zd;
    let v_perp = c * zd - s * xd;
    let one = T::cst(1.0);
    let v_perp_after = -(alpha * v_perp) + (one + alpha) * u2;
    [c * v_par - s * v_perp_after, s * v_par + c * v_perp_after]
}

/// The normal velocity of the puck relative to the bar just before the impact, v⊥ − u₂; a
/// physical impact needs it negative (the puck approaches the bar).
pub fn approach_speed<T: Real>(w: &State<T>, u2: T) -> T {
    let (c, s) = bar_direction(w[0], w[1]);
    c * w[3] - s * w[2] - u2
}

/// Free flight from p with velocity v for time t under gravity g along −z.
pub fn flight<T: Real>(p: [T; 2], v: [T; 2], t: T, g: T) -> State<T> {
    let half = T::cst(0.5);
    [
        p[0] + v[0] * t,
        p[1] + v[1] * t - half * g * t.sqr(),
        v[0],
        v[1] - g * t,
    ]
}

/// The discrete control system (4): the state just before the next impact.
pub fn step<T: Real>(w: &State<T>, u: &Input<T>, alpha: T, g: T) -> State<T> {
    let v = impact(w, u[1], alpha);
    flight([w[0], w[1]], v, u[0], g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_horizontal_bar_reflects_the_vertical_velocity() {
        let w = [2.0, 0.0, 0.3, -1.0];
        let v = impact(&w, 0.25, 0.5);
        assert_eq!(v[0], 0.3);
        assert!((v[1] - (0.5 + 1.5 * 0.25)).abs() < 1e-15);
    }

    #[test]
    fn the_parallel_component_is_kept_on_a_tilted_bar() {
        let w = [3.0, 4.0, 0.7, -0.2];
        let (c, s) = bar_direction(w[0], w[1]);
        let v = impact(&w, -0.4, 0.8);
        let before = c * w[2] + s * w[3];
        let after = c * v[0] + s * v[1];
        assert!((before - after).abs() < 1e-14);
        let n_before = c * w[3] - s * w[2];
        let n_after = c * v[1] - s * v[0];
        assert!((n_after - (-0.8 * n_before + 1.8 * -0.4)).abs() < 1e-14);
    }

    use crate::interval::{iv, pt, I};
    use crate::puck::simulate::continuous_step;
    use proptest::prelude::*;

    proptest! {
        /// The closed-form map agrees with the independent atan2/cos/sin + Runge–Kutta model.
        #[test]
        fn map_matches_the_continuous_simulation(
            x in 0.5f64..20.0, z in -5.0f64..5.0, xd in -3.0f64..3.0, zd in -10.0f64..-0.5,
            u1 in 0.1f64..10.0, u2 in -3.0f64..3.0, alpha in 0.01f64..0.99, g in 0.5f64..400.0,
        ) {
            let w = [x, z, xd, zd];
            let a = step(&w, &[u1, u2], alpha, g);
            let b = continuous_step(&w, &[u1, u2], alpha, g, 8);
            for i in 0..4 {
                let scale = 1.0 + a[i].abs();
                prop_assert!((a[i] - b[i]).abs() <= 1e-9 * scale, "{i}: {} vs {}", a[i], b[i]);
            }
        }

        /// A point of a random box maps inside the interval enclosure over the box.
        #[test]
        fn interval_enclosure_contains_point_values(
            x in 0.5f64..20.0, z in -5.0f64..5.0, xd in -3.0f64..3.0, zd in -10.0f64..-0.5,
            u1 in 0.1f64..10.0, u2 in -3.0f64..3.0, alpha in 0.01f64..0.99,
            wid in 1e-6f64..0.5, t in prop::array::uniform6(0.0f64..1.0),
        ) {
            let lo = [x, z, xd, zd, u1, u2];
            let boxi: [I; 6] = std::array::from_fn(|i| iv(lo[i], lo[i] + wid));
            let p: [f64; 6] = std::array::from_fn(|i| (lo[i] + t[i] * wid).min(lo[i] + wid));
            let fi = step(&[boxi[0], boxi[1], boxi[2], boxi[3]], &[boxi[4], boxi[5]], pt(alpha), pt(1.0));
            let fp = step(&[p[0], p[1], p[2], p[3]], &[p[4], p[5]], alpha, 1.0);
            for i in 0..4 {
                prop_assert!(fi[i].contains(fp[i]), "{i}: {} not in {:?}", fp[i], fi[i]);
            }
        }

        /// The scaling lemma: f(D w, E u) = D f(w, u) for D = diag(μ, μ, √μ, √μ), E = √μ I (g = 1),
        /// and with gravity g, f_g(w, u) = S f_1(S⁻¹ w, T⁻¹ u), S = diag(1, 1, √g, √g),
        /// T = diag(1/√g, √g).
        #[test]
        fn scaling_lemma(
            x in 0.5f64..20.0, z in -5.0f64..5.0, xd in -3.0f64..3.0, zd in -10.0f64..-0.5,
            u1 in 0.1f64..10.0, u2 in -3.0f64..3.0, alpha in 0.01f64..0.99, mu in 0.01f64..100.0,
            g in 0.1f64..500.0,
        ) {
            let w = [x, z, xd, zd];
            let r = mu.sqrt();
            let lhs = step(&[mu * x, mu * z, r * xd, r * zd], &[r * u1, r * u2], alpha, 1.0);
            let f = step(&w, &[u1, u2], alpha, 1.0);
            let rhs = [mu * f[0], mu * f[1], r * f[2], r * f[3]];
            for i in 0..4 {
                prop_assert!((lhs[i] - rhs[i]).abs() <= 1e-9 * (1.0 + rhs[i].abs()));
            }
            let sg = g.sqrt();
            let fg = step(&w, &[u1, u2], alpha, g);
            let f1 = step(&[x, z, xd / sg, zd / sg], &[u1 * sg, u2 / sg], alpha, 1.0);
            let back = [f1[0], f1[1], sg * f1[2], sg * f1[3]];
            for i in 0..4 {
                prop_assert!((fg[i] - back[i]).abs() <= 1e-9 * (1.0 + fg[i].abs()));
            }
        }
    }
}
