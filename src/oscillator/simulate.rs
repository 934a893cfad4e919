//! Event-driven simulation of the continuous-time relaxation-oscillator juggler, independent of
//! the closed forms in `model`: ball and table are flown in gravity, the collision is found as the
//! first root of the gap ball − table (bracketed on a grid, then bisected), and restitution
//! (eq. 2: the relative velocity is reversed and scaled by α) is applied at that instant.
//!
//! The table is the lossless bouncing ball of eq. 5: launched from height 0 at speed 1 at every
//! τ = 0 (mod 2). Units are normalized (γ = 1, ρ̇0 = 1); this module exists to test the closed
//! forms, never to prove anything.

/// Gravity in normalized units.
const GRAVITY: f64 = 1.0;
/// Table launch speed in normalized units.
const TABLE_SPEED: f64 = 1.0;
/// The table period 2ρ̇0/γ.
pub const PERIOD: f64 = 2.0 * TABLE_SPEED / GRAVITY;

/// Grid used to bracket the first root of the gap in one period.
const BRACKET_STEPS: usize = 2048;

/// Table height ρ(τ) for τ in [0, T).
fn table_height(tau: f64) -> f64 {
    TABLE_SPEED * tau - 0.5 * GRAVITY * tau * tau
}

/// Table velocity ρ̇(τ) for τ in [0, T).
fn table_velocity(tau: f64) -> f64 {
    TABLE_SPEED - GRAVITY * tau
}

/// A free-flying point mass: height and velocity at a reference time.
#[derive(Clone, Copy, Debug)]
struct Flight {
    t0: f64,
    y0: f64,
    v0: f64,
}

impl Flight {
    fn height(&self, t: f64) -> f64 {
        let s = t - self.t0;
        self.y0 + self.v0 * s - 0.5 * GRAVITY * s * s
    }
    fn velocity(&self, t: f64) -> f64 {
        self.v0 - GRAVITY * (t - self.t0)
    }
}

/// What happened to the ball during one table period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodOutcome {
    /// Sampled state at the start of the next period (the table's next launch).
    pub next: (f64, f64),
    /// Time of the impact after the period start, if the ball was hit.
    pub impact_time: Option<f64>,
    /// Ball velocity just before and just after the impact (absolute), if hit.
    pub impact_velocities: Option<(f64, f64)>,
}

/// Flies the ball from the sampled state (β̄, β̄̇) through one table period.
///
/// A collision is an instant where the gap ball − table reaches 0 while the ball approaches the
/// table. A ball that starts on the launching table with β̄̇ < ρ̇0 is hit at τ = 0.
pub fn simulate_period(h: f64, v: f64, alpha: f64) -> PeriodOutcome {
    let ball = Flight {
        t0: 0.0,
        y0: h,
        v0: v,
    };
    let gap = |t: f64| ball.height(t) - table_height(t);
    let approaching = |t: f64| ball.velocity(t) < table_velocity(t);
    let hit = if gap(0.0) <= 0.0 && approaching(0.0) {
        Some(0.0)
    } else {
        first_root(&gap, PERIOD)
    };
    match hit {
        None => PeriodOutcome {
            next: (ball.height(PERIOD), ball.velocity(PERIOD)),
            impact_time: None,
            impact_velocities: None,
        },
        Some(tc) => {
            let before = ball.velocity(tc);
            let table_v = table_velocity(tc);
            let after = table_v - alpha * (before - table_v);
            let rebound = Flight {
                t0: tc,
                y0: table_height(tc),
                v0: after,
            };
            PeriodOutcome {
                next: (rebound.height(PERIOD), rebound.velocity(PERIOD)),
                impact_time: Some(tc),
                impact_velocities: Some((before, after)),
            }
        }
    }
}

/// The first root of `gap` in (0, t_end), bracketed on a uniform grid and bisected to full
/// precision; `None` if the gap stays positive.
fn first_root(gap: &impl Fn(f64) -> f64, t_end: f64) -> Option<f64> {
    let step = t_end / BRACKET_STEPS as f64;
    let mut lo = 0.0;
    for i in 1..=BRACKET_STEPS {
        let t = if i == BRACKET_STEPS {
            t_end
        } else {
            step * i as f64
        };
        if gap(t) <= 0.0 {
            if t == t_end && gap(t) == 0.0 {
                // Meeting exactly at the table's bounce belongs to the next period (∂β2 ⊂ β2).
                return None;
            }
            let mut hi = t;
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if gap(mid) <= 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return Some(hi);
        }
        lo = t;
    }
    None
}

/// Iterates the sampled return map by simulation for `periods` periods and returns the
/// sampled states b̄_0, …, b̄_n together with the number of impacts.
pub fn simulate_orbit(h: f64, v: f64, alpha: f64, periods: usize) -> (Vec<(f64, f64)>, usize) {
    let mut states = vec![(h, v)];
    let mut impacts = 0;
    let mut cur = (h, v);
    for _ in 0..periods {
        let out = simulate_period(cur.0, cur.1, alpha);
        if out.impact_time.is_some() {
            impacts += 1;
        }
        cur = out.next;
        states.push(cur);
    }
    (states, impacts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ball_on_the_launching_table_is_hit_at_once() {
        let out = simulate_period(0.0, -1.0, 0.5);
        assert_eq!(out.impact_time, Some(0.0));
        let (before, after) = out.impact_velocities.unwrap();
        assert_eq!(before, -1.0);
        assert_eq!(after, 1.0 + 0.5 * 2.0);
    }

    #[test]
    fn a_high_ball_flies_a_whole_period() {
        let out = simulate_period(10.0, 0.0, 0.5);
        assert_eq!(out.impact_time, None);
        assert!((out.next.0 - 8.0).abs() < 1e-12 && (out.next.1 + 2.0).abs() < 1e-12);
    }

    #[test]
    fn the_ball_is_never_below_the_table_after_a_period() {
        for &(h, v) in &[(0.5, -1.0), (0.1, 0.9), (2.0, -0.5), (0.0, -3.0)] {
            let out = simulate_period(h, v, 0.3);
            assert!(out.next.0 >= -1e-12);
        }
    }
}
