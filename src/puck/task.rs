//! The task point of the vertical one-juggle and its parameters (§3.1, Proposition 3.1), in
//! normalized units (g = 1; the scaling lemma of `proofs/puck.md` §2).
//!
//! Parameters: restitution α ∈ (0, 1), impact abscissa x* > 0, apex height h > 0 above the impact
//! line z = 0. Then ż* = −√(2 g h), w* = (x*, 0, 0, ż*) and the fixing input is
//!
//!   u* = (−2 ż*/g, −(1 − α) ż*/(1 + α))            (derived in `proofs/puck.md` §3)
//!
//! whereas the paper prints u₁* = −2/g (its proof has −(2/g) ż*). Every quantity here is written
//! over [`Real`], so a parameter *box* yields enclosures valid for every parameter in it.

use crate::interval::{iv, I};
use crate::real::Real;

/// A point of parameter space, normalized units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Task {
    /// Restitution coefficient α ∈ (0, 1).
    pub alpha: f64,
    /// Impact abscissa x* > 0.
    pub x: f64,
    /// Apex height h > 0 above the impact point.
    pub h: f64,
}

/// A box of parameters [α] × [x*] × [h] (each side a closed interval).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamBox {
    /// Lower corner (α, x*, h).
    pub lo: [f64; 3],
    /// Upper corner (α, x*, h).
    pub hi: [f64; 3],
}

impl ParamBox {
    /// The point box of a task.
    pub fn point(t: Task) -> Self {
        ParamBox {
            lo: [t.alpha, t.x, t.h],
            hi: [t.alpha, t.x, t.h],
        }
    }

    /// The sides as intervals (α, x*, h).
    pub fn sides(&self) -> [I; 3] {
        [0, 1, 2].map(|d| iv(self.lo[d], self.hi[d]))
    }
}

/// Which fixing input to use: the derived one, or the paper's as printed (a claim to refute).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UStar {
    /// u* = (−2ż*/g, −(1 − α)ż*/(1 + α)).
    Derived,
    /// The paper's Proposition 3.1 (ii): u* = (−2/g, −(1 − α)ż*/(1 + α)).
    Paper,
}

/// ż* = −√(2 g h) (normalized: g = 1).
pub fn zdot_star<T: Real>(h: T) -> T {
    -(T::cst(2.0) * h).sqrt()
}

/// w* = (x*, 0, 0, ż*).
pub fn w_star<T: Real>(x: T, h: T) -> [T; 4] {
    [x, T::cst(0.0), T::cst(0.0), zdot_star(h)]
}

/// The fixing input u* (g = 1).
pub fn u_star<T: Real>(alpha: T, h: T, which: UStar) -> [T; 2] {
    let zd = zdot_star(h);
    let one = T::cst(1.0);
    let u2 = -((one - alpha) * zd) / (one + alpha);
    match which {
        UStar::Derived => [-(T::cst(2.0) * zd), u2],
        UStar::Paper => [T::cst(-2.0), u2],
    }
}

/// Interval enclosures of (α, x*, h) over a parameter box.
pub fn sides(p: &ParamBox) -> (I, I, I) {
    let [a, x, h] = p.sides();
    (a, x, h)
}
