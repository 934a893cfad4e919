//! The scaling lemma (`proofs/scaling.md`): with gravity γ and table launch speed ρ̇0, the
//! substitution β̄ = (ρ̇0²/γ) x, β̄̇ = ρ̇0 y, t = (ρ̇0/γ) s conjugates the return map f̄ to the
//! normalized map with γ = ρ̇0 = 1 (T = 2), and E = ρ̇0² E_n. Every certificate is therefore
//! proved in normalized units; these helpers only convert for display.

use crate::error::Error;

/// Physical units chosen by the user for display.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Units {
    /// Gravity γ > 0.
    pub gravity: f64,
    /// Table launch speed ρ̇0 > 0.
    pub table_speed: f64,
}

impl Default for Units {
    fn default() -> Self {
        Units {
            gravity: 1.0,
            table_speed: 1.0,
        }
    }
}

impl Units {
    /// Checks that both are finite and positive.
    pub fn new(gravity: f64, table_speed: f64) -> Result<Self, Error> {
        for (name, x) in [("--gravity", gravity), ("--table-speed", table_speed)] {
            if !(x.is_finite() && x > 0.0) {
                return Err(Error::input(format!(
                    "{name} must be a positive number, got {x}"
                )));
            }
        }
        Ok(Units {
            gravity,
            table_speed,
        })
    }

    /// Whether these are the normalized units.
    pub fn is_normalized(&self) -> bool {
        self.gravity == 1.0 && self.table_speed == 1.0
    }

    /// Length scale ρ̇0²/γ.
    pub fn length(&self) -> f64 {
        self.table_speed * self.table_speed / self.gravity
    }

    /// Velocity scale ρ̇0.
    pub fn velocity(&self) -> f64 {
        self.table_speed
    }

    /// Time scale ρ̇0/γ.
    pub fn time(&self) -> f64 {
        self.table_speed / self.gravity
    }

    /// Energy (per unit mass) scale ρ̇0².
    pub fn energy(&self) -> f64 {
        self.table_speed * self.table_speed
    }
}
