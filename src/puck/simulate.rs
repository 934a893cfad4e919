//! Floating-point simulation: closed-loop orbits of f_g, the *outer estimate* of the certified
//! radius (the smallest perturbation of ż* found whose orbit fails), and an independent model of
//! the continuous puck (atan2/cos/sin for the bar angle, Runge–Kutta flight) against which the
//! closed-form map of `model` is tested. Nothing here is a proof.

use super::containment::Plane;
use super::model;

/// The law and its setting, in floating point.
#[derive(Clone, Copy, Debug)]
pub struct Loop {
    /// α.
    pub alpha: f64,
    /// w*.
    pub w_star: [f64; 4],
    /// u*.
    pub u_star: [f64; 2],
    /// K.
    pub k: [[f64; 4]; 2],
    /// The plane.
    pub plane: Plane,
}

/// Why an orbit failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    /// u₁ ≤ 0.
    FlightTime,
    /// The puck does not approach the bar.
    Approach,
    /// x ≤ 0.
    Domain,
    /// The puck leaves the plane.
    Plane,
    /// No convergence within the step limit.
    NoConvergence,
}

impl Failure {
    /// A short description.
    pub fn as_str(self) -> &'static str {
        match self {
            Failure::FlightTime => "flight time u1 <= 0",
            Failure::Approach => "puck does not approach the bar",
            Failure::Domain => "x <= 0",
            Failure::Plane => "leaves the juggling plane",
            Failure::NoConvergence => "does not converge within 2000 impacts",
        }
    }
}

impl Loop {
    /// One closed-loop step, or why the impact or flight is not physical.
    pub fn step(&self, w: &[f64; 4]) -> Result<[f64; 4], Failure> {
        let y: [f64; 4] = std::array::from_fn(|i| w[i] - self.w_star[i]);
        let u: [f64; 2] = std::array::from_fn(|m| {
            self.u_star[m] + (0..4).map(|j| self.k[m][j] * y[j]).sum::<f64>()
        });
        let pl = self.plane;
        let inside = |v: f64, r: [f64; 2]| v >= r[0] && v <= r[1];
        if w[0] <= 0.0 {
            return Err(Failure::Domain);
        }
        if !(inside(w[0], pl.x) && inside(w[1], pl.z)) {
            return Err(Failure::Plane);
        }
        if u[0] <= 0.0 {
            return Err(Failure::FlightTime);
        }
        if model::approach_speed(w, u[1]) >= 0.0 {
            return Err(Failure::Approach);
        }
        let v = model::impact(w, u[1], self.alpha);
        if w[1] + 0.5 * v[1].max(0.0).powi(2) > pl.z[1] {
            return Err(Failure::Plane);
        }
        let next = model::step(w, &u, self.alpha, 1.0);
        if !(inside(next[0], pl.x) && next[1] >= pl.z[0]) {
            return Err(Failure::Plane);
        }
        Ok(next)
    }

    /// Runs the orbit from `w` for at most `steps` impacts; Ok if it converges to w*.
    pub fn converges(&self, w: &[f64; 4], steps: usize) -> Result<usize, Failure> {
        let scale: f64 = self.w_star.iter().map(|x| x.abs()).fold(1.0, f64::max);
        let mut w = *w;
        for n in 0..steps {
            let d = (0..4)
                .map(|i| (w[i] - self.w_star[i]).abs())
                .fold(0.0, f64::max);
            if d <= 1e-10 * scale {
                return Ok(n);
            }
            if !d.is_finite() || d > 1e6 * scale {
                return Err(Failure::NoConvergence);
            }
            w = self.step(&w)?;
        }
        Err(Failure::NoConvergence)
    }

    /// The smallest |t| found such that the orbit from w* + t e_ż fails (scan in steps of 0.5 %
    /// of the start, up to `max` × |ż*|, in both directions, then bisection), with the reason.
    pub fn outer_estimate(&self, start: f64, max: f64) -> Option<(f64, Failure)> {
        let zs = self.w_star[3].abs();
        let fails = |t: f64| {
            let mut w = self.w_star;
            w[3] += t;
            self.converges(&w, 2000).err()
        };
        let mut best: Option<(f64, Failure)> = None;
        for sign in [1.0, -1.0] {
            let mut ok = 0.0;
            let mut t = start.max(1e-9 * zs);
            while t <= max * zs {
                if let Some(f) = fails(sign * t) {
                    let (mut lo, mut hi, mut why) = (ok, t, f);
                    for _ in 0..40 {
                        let mid = 0.5 * (lo + hi);
                        match fails(sign * mid) {
                            Some(f) => {
                                hi = mid;
                                why = f;
                            }
                            None => lo = mid,
                        }
                    }
                    if best.is_none_or(|(b, _)| hi < b) {
                        best = Some((hi, why));
                    }
                    break;
                }
                ok = t;
                t *= 1.005;
            }
        }
        best
    }
}

/// An independent model of one impact and flight: the bar angle by atan2, the velocity rotated
/// into the bar frame with cos/sin, restitution on the normal component, and the flight
/// integrated by classical Runge–Kutta with `n` steps (exact for this quadratic motion up to
/// rounding).
pub fn continuous_step(w: &[f64; 4], u: &[f64; 2], alpha: f64, g: f64, n: usize) -> [f64; 4] {
    let theta = w[1].atan2(w[0]);
    let (s, c) = theta.sin_cos();
    let par = c * w[2] + s * w[3];
    let perp = -s * w[2] + c * w[3];
    let perp_after = -alpha * perp + (1.0 + alpha) * u[1];
    let mut y = [
        w[0],
        w[1],
        c * par - s * perp_after,
        s * par + c * perp_after,
    ];
    let rhs = |y: [f64; 4]| [y[2], y[3], 0.0, -g];
    let h = u[0] / n as f64;
    for _ in 0..n {
        let k1 = rhs(y);
        let k2 = rhs(std::array::from_fn(|i| y[i] + 0.5 * h * k1[i]));
        let k3 = rhs(std::array::from_fn(|i| y[i] + 0.5 * h * k2[i]));
        let k4 = rhs(std::array::from_fn(|i| y[i] + h * k3[i]));
        y = std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    y
}
