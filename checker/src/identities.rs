//! The identities between the first-principles model (`model::first`) and the closed forms
//! (`model::closed`) that the leaf rules rely on, established exactly at start-up.
//!
//! Each identity is L(x) = R(x) between two rational expressions in at most three variables.
//! `Deg` bounds, per variable, the degree n_i of the formal numerator N of L − R; then L − R is
//! evaluated exactly (`Q`) on the grid S_0 × S_1 × S_2 with |S_i| = n_i + 1. If every
//! evaluation is defined and zero, N vanishes on the grid, so N ≡ 0 (a polynomial of degree
//! ≤ n_i in x_i that vanishes on such a grid is zero: induction on the variables, a non-zero
//! univariate polynomial of degree ≤ n has at most n roots), and L = R wherever both are
//! defined. Derivatives are dual numbers; square roots are removed by parametrizing
//! α = s²/2 − 1, so that s = √(2(1 + α)) for s > 0.
//!
//! The checker refuses to validate anything unless every identity holds.

use crate::model::{closed as c, first as f};
use crate::num::{Deg, Dual, Num, Q, VARS};
use rug::Rational;
use std::collections::BTreeMap;
use std::sync::{Mutex, OnceLock};

/// An identity L(x) = R(x) (module doc) evaluable over any number type.
pub trait Identity {
    /// Its name and both sides at x.
    fn eval<T: Num>(&self, x: [T; VARS]) -> (&'static str, T, T);
}

/// The model identities, numbered 0..`COUNT`.
pub struct ModelIdentity(pub usize);

/// How many model identities there are.
pub const COUNT: usize = 24;

fn n<T: Num>(k: i64) -> T {
    T::int(k)
}

impl Identity for ModelIdentity {
    fn eval<T: Num>(&self, x: [T; VARS]) -> (&'static str, T, T) {
        let [x0, x1, x2] = x;
        // Impact chart: x = (τ, v, α) and β̄ = τ(1 − v).
        let (t, v, a) = (|| x0.clone(), || x1.clone(), || x2.clone());
        let h = || c::impact_height(t(), v());
        let f1 = || f::impact_return(h(), v(), t(), a());
        let de_model = |h: T, v: T, t: T| {
            let (h1, v1) = f::impact_return(h.clone(), v.clone(), t, a());
            c::energy(h1, v1) - c::energy(h, v)
        };
        // Square-root parametrization: x0 = s, α = s²/2 − 1.
        let sa = || t().sqr() / n(2) - n(1);
        match self.0 {
            0 => ("gap(t) = β̄ + (v − 1)t", f::gap(t(), v(), a()), t() + (v() - n(1)) * a()),
            1 => ("ẏ − ρ̇ = v − 1", f::approach(t(), v(), a()), v() - n(1)),
            2 => (
                "g(τ(1 − v), v) = (τ − 2)(1 − v)/2",
                c::guard(h(), v()),
                (t() - n(2)) * (n::<T>(1) - v()) / n(2),
            ),
            3 => ("f̄1 height = α(2(1 − v) − β̄)", f1().0, c::f1(h(), v(), a()).0),
            4 => ("f̄1 velocity = −αv − (1 − α)", f1().1, c::f1(h(), v(), a()).1),
            5 => {
                ("impact chart β̄' = α(1 − v)(2 − τ)", f1().0, c::impact_image_height(t(), v(), a()))
            }
            6 => (
                "E∘f̄1 = ½(1 + α − αv)² − αβ̄",
                c::energy(f1().0, f1().1),
                c::post_energy(h(), v(), a()),
            ),
            7 => ("E∘f̄1 − E = ΔE", de_model(h(), v(), t()), c::delta_e(h(), v(), a())),
            8 => (
                "ΔE + (1 + α)E = H(v)",
                de_model(h(), v(), t()) + (n::<T>(1) + a()) * c::energy(h(), v()),
                c::potential(v(), a()),
            ),
            9 => (
                "E∘f̄1 = H(v) − αE",
                c::energy(f1().0, f1().1),
                c::potential(v(), a()) - a() * c::energy(h(), v()),
            ),
            10 => (
                "ΔE(β̄, v) = ΔE(0, v) − (1 + α)β̄",
                de_model(h(), v(), t()),
                de_model(n(0), v(), n(0)) - (n::<T>(1) + a()) * h(),
            ),
            11 => {
                // k(v) = ΔE(0, v): at β̄ = 0 the collision is at τ = 0.
                let (dv, da) = (Dual::var(v()), Dual::cst(a()));
                let (h1, v1) = f::impact_return(Dual::int(0), dv.clone(), Dual::int(0), da);
                let k = c::energy(h1, v1) - c::energy(Dual::int(0), dv);
                ("k'(v) = d/dv ΔE(0, v)", k.d, c::edge_slope(v(), a()))
            }
            12 => {
                let hd = c::potential(Dual::var(v()), Dual::cst(a()));
                ("H'(v) = d/dv H(v)", hd.d, c::potential_slope(v(), a()))
            }
            13 => (
                "E(0, v1) = v1²/2 = E_c(α) with v1 = −s/(1 − α)",
                c::energy(n(0), c::corner_velocity(sa(), t())),
                c::energy_cap(sa()),
            ),
            14 => {
                let v1 = c::corner_velocity(sa(), t());
                let (h1, w1) = f::impact_return(n(0), v1.clone(), n(0), sa());
                let de = c::energy(h1, w1) - c::energy(n(0), v1);
                ("ΔE_sup(α) = ΔE(0, v1(α))", de, c::delta_e_sup(sa(), t()))
            }
            15 => {
                let (h1, v1) = f::flight_return(t(), v());
                ("E∘F^T = E", c::energy(h1, v1), c::energy(t(), v()))
            }
            16 => (
                "flight chart: F^T height = σ",
                f::flight_return(c::flight_height(t(), v()), v()).0,
                t(),
            ),
            17 => (
                "rising chart: F^T height = β̄ + 2(v − 1)",
                f::flight_return(t(), v()).0,
                c::rising_image_height(t(), v()),
            ),
            18 | 19 => {
                let (e1, e2) = c::fixed_point(a());
                let (z1, z2) = c::offset_image(h() - e1.clone(), v() - e2.clone(), a());
                if self.0 == 18 {
                    ("f̄1(b̄) − e1 = −αA_T(b̄ − e1), height", f1().0 - e1, z1)
                } else {
                    ("f̄1(b̄) − e1 = −αA_T(b̄ − e1), velocity", f1().1 - e2, z2)
                }
            }
            20 => ("f̄1 height = −2α g(b̄)", f1().0, c::image_height_from_guard(h(), v(), a())),
            21 => {
                ("g(σ + 2(1 − v), v) = σ/2", c::guard(c::flight_height(t(), v()), v()), t() / n(2))
            }
            22 => (
                "flight chart: E = σ + (v − 2)²/2",
                c::energy(c::flight_height(t(), v()), v()),
                c::flight_energy(t(), v()),
            ),
            _ => ("F^T velocity = v − 2", f::flight_return(t(), v()).1, c::flight_velocity(v())),
        }
    }
}

/// Entry `entry` (row-major) of DP = −αA_{2K} for P = `closed::return_map` with period K, as a
/// derivative (dual numbers) in x = (β̄, v, α).
pub struct ReturnJacobian {
    /// K.
    pub period: u32,
    /// 0..4: ∂P₁/∂β̄, ∂P₁/∂v, ∂P₂/∂β̄, ∂P₂/∂v.
    pub entry: usize,
}

impl Identity for ReturnJacobian {
    fn eval<T: Num>(&self, x: [T; VARS]) -> (&'static str, T, T) {
        let [h, v, a] = x;
        let (row, col) = (self.entry / 2 % 2, self.entry % 2);
        let d = |x: T, i| if i == col { Dual::var(x) } else { Dual::cst(x) };
        let p = c::return_map(self.period, d(h, 0), d(v, 1), Dual::cst(a.clone()));
        let p = if row == 0 { p.0 } else { p.1 };
        let j = c::return_jacobian(self.period, a)[row][col].clone();
        ("DP = −αA_2K", p.d, j)
    }
}

/// Establishes DP = −αA_{2K} for the period K (every entry), once per process and K.
pub fn return_jacobian(period: u32) -> Result<(), String> {
    static DONE: Mutex<BTreeMap<u32, Result<(), String>>> = Mutex::new(BTreeMap::new());
    let mut done = DONE.lock().unwrap_or_else(|e| e.into_inner());
    let proof = || {
        (0..4)
            .try_for_each(|entry| establish(&ReturnJacobian { period, entry }).map(drop))
            .map_err(|e| format!("K = {period}: {e}"))
    };
    done.entry(period).or_insert_with(proof).clone()
}

/// Refuse grids larger than this (a sign that a degree bound blew up).
const MAX_POINTS: usize = 1 << 16;

/// Establishes one identity (module doc); returns the number of grid points evaluated.
pub fn establish<Id: Identity>(id: &Id) -> Result<usize, String> {
    let (name, l, r) = id.eval([Deg::var(0), Deg::var(1), Deg::var(2)]);
    let deg = (l - r).num;
    let sizes = deg.map(|d| d as usize + 1);
    let points =
        sizes.iter().try_fold(1usize, |p, &s| p.checked_mul(s)).filter(|&p| p <= MAX_POINTS);
    let points =
        points.ok_or_else(|| format!("identity {name}: degree bounds {deg:?} too large"))?;
    // S_i = {(j + 1)/(3(n_i + 2)) : j < n_i + 1} ⊂ (0, 1/3): away from the poles α = ±1 (and,
    // for s, from α(s) = ±1).
    let node =
        |i: usize, j: usize| Q(Some(Rational::from((j as i64 + 1, 3 * (deg[i] as i64 + 2)))));
    for p in 0..points {
        let j = [p % sizes[0], p / sizes[0] % sizes[1], p / (sizes[0] * sizes[1])];
        let x = [node(0, j[0]), node(1, j[1]), node(2, j[2])];
        let (_, l, r) = id.eval(x.clone());
        let show = || format!("{:?}", x.map(|q| q.0.map(|r| r.to_string()).unwrap_or_default()));
        match (l.0, r.0) {
            (Some(l), Some(r)) if l == r => {}
            (Some(l), Some(r)) => {
                return Err(format!("identity {name} fails at {}: {l} ≠ {r}", show()))
            }
            _ => return Err(format!("identity {name} is undefined at grid point {}", show())),
        }
    }
    Ok(points)
}

/// Establishes every model identity once per process; the result is cached.
pub fn established() -> Result<usize, String> {
    static DONE: OnceLock<Result<usize, String>> = OnceLock::new();
    DONE.get_or_init(|| (0..COUNT).map(|k| establish(&ModelIdentity(k))).sum()).clone()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_model_identity_holds() {
        for k in 0..COUNT {
            establish(&ModelIdentity(k)).unwrap();
        }
        assert!(established().unwrap() > COUNT);
    }

    /// The paper's printed ΔE_sup in place of the corrected one (appendix A.3).
    struct PaperSupremum;
    impl Identity for PaperSupremum {
        fn eval<T: Num>(&self, x: [T; VARS]) -> (&'static str, T, T) {
            let [s, _, _] = x;
            let a = s.clone().sqr() / n(2) - n(1);
            let v1 = c::corner_velocity(a.clone(), s.clone());
            let (h1, w1) = f::impact_return(n(0), v1.clone(), n(0), a.clone());
            let de = c::energy(h1, w1) - c::energy(n(0), v1);
            ("ΔE_sup,paper(α) = ΔE(0, v1(α))", de, c::paper_bound(a, s))
        }
    }

    /// ΔE with one sign flipped: differs from the physics only in the v² term.
    struct WrongDeltaE;
    impl Identity for WrongDeltaE {
        fn eval<T: Num>(&self, x: [T; VARS]) -> (&'static str, T, T) {
            let [t, v, a] = x;
            let h = c::impact_height(t.clone(), v.clone());
            let (h1, v1) = f::impact_return(h.clone(), v.clone(), t, a.clone());
            let de = c::energy(h1, v1) - c::energy(h.clone(), v.clone());
            let one_a = n::<T>(1) + a.clone();
            let wrong = one_a.clone()
                * (one_a / n(2) - h - v.clone() * (a.clone() - (n::<T>(1) - a) * v / n(2)));
            ("wrong ΔE", de, wrong)
        }
    }

    /// A false identity that holds on the nodes a degree-1 grid would use (1/9 and 2/9) must be
    /// caught by the degree bound: x(x − 1/9)(x − 2/9) = 0 has degree 3.
    struct Cubic;
    impl Identity for Cubic {
        fn eval<T: Num>(&self, x: [T; VARS]) -> (&'static str, T, T) {
            let [x, _, _] = x;
            let p = x.clone() * (x.clone() - n::<T>(1) / n(9)) * (x - n::<T>(2) / n(9));
            ("cubic", p, n(0))
        }
    }

    /// The Jacobian of one flight too few: −αA_{2K−2} in place of −αA_{2K}.
    struct ShortJacobian;
    impl Identity for ShortJacobian {
        fn eval<T: Num>(&self, x: [T; VARS]) -> (&'static str, T, T) {
            let [h, v, a] = x;
            let p = c::return_map(3, Dual::cst(h), Dual::var(v), Dual::cst(a.clone()));
            let j = c::return_jacobian(2, a)[0][1].clone();
            ("∂P₁/∂v = −2(K − 1)α", p.0.d, j)
        }
    }

    #[test]
    fn return_jacobians_hold_and_a_wrong_one_is_rejected() {
        for k in [2, 3, 17, crate::claims::periodic_orbit::MAX_PERIOD] {
            return_jacobian(k).unwrap();
        }
        assert!(establish(&ShortJacobian).unwrap_err().contains("fails"));
    }

    #[test]
    fn wrong_identities_are_rejected() {
        assert!(establish(&PaperSupremum).unwrap_err().contains("fails"));
        assert!(establish(&WrongDeltaE).unwrap_err().contains("fails"));
        assert!(establish(&Cubic).is_err());
    }
}
