//! The certified impact time: t* = sup{s ∈ [lo, hi] : g > 0 on (lo, s)} for every point of a
//! box, where g(t) is the gap, which must close (g(t*) = 0) within [lo, hi].
//!
//! **Claim.** If `certify` returns a non-empty interval T*, then for every point x of the box
//! (every value of the slots before the root within their enclosures) g(x, ·) has such a t* and
//! t* ∈ T*. It returns the empty interval (undefined: no proof) otherwise.
//!
//! **Proof.** With T = [a, b] and m ∈ T, the interval Newton image
//! N = m − g(X, m)/g_t(X, T) and sup g_t(X, T) < 0:
//! 1. if N ⊆ int T, each g(x, ·) has exactly one zero z(x) in T, z(x) ∈ N (a zero z ∈ T gives
//!    g(m) = g(m) − g(z) = g_t(ξ)(m − z), so z = m − g(m)/g_t(ξ) ∈ N; existence by
//!    Brouwer/Newton's theorem, Moore–Kearfott–Cloud 2009 §8.1), and g(x, ·) is decreasing on T,
//!    so g > 0 on [a, z(x));
//! 2. if a ≥ lo, g > 0 on (lo, a]: checked piecewise on [c, d] ⊆ [lo, a], each piece by
//!    inf g(X, [c, d]) > 0, or by g_t(X, [c, d]) < 0 with g > 0 at d (decreasing: g > 0 on [c, d)),
//!    or — on the first piece when g(·, lo) ≡ 0 (proved exactly: a contact) — by
//!    g_t(X, [lo, d]) > 0 (g(t) = g(lo) + g_t(ξ)(t − lo) > 0 on (lo, d]);
//! 3. if a < lo, lo must be a single value with inf g(X, lo) ≥ 0, so z(x) ≥ lo.
//!
//! Then g > 0 on (lo, z(x)) and g(z(x)) = 0: t*(x) = z(x) ∈ N ∩ [lo, b]; and sup N ≤ inf hi
//! places it in [lo, hi].

use super::program::Program;
use super::scalar::I;

fn iv(a: f64, b: f64) -> I {
    I::try_from((a, b)).unwrap_or(I::EMPTY)
}

fn positive(x: I) -> bool {
    !x.is_empty() && x.inf() > 0.0
}

fn negative(x: I) -> bool {
    !x.is_empty() && x.sup() < 0.0
}

/// Enclosure of root `k` over the box whose slot values are `vals` (module doc).
pub fn certify(program: &Program, k: usize, vals: &mut [I]) -> I {
    let spec = program.roots[k].clone();
    let (lo, hi) = (vals[spec.lo as usize], vals[spec.hi as usize]);
    if lo.is_empty() || hi.is_empty() || !lo.inf().is_finite() || !hi.sup().is_finite() {
        return I::EMPTY;
    }
    let g = |t: I, vals: &[I]| program.body_with_slope(k, t, vals);

    // A first guess: the hint's enclosure, or the root of g at the centre of the box.
    let guess = spec
        .hint
        .map(|h| vals[h as usize])
        .filter(|h| !h.is_empty() && h.inf().is_finite() && h.sup().is_finite())
        .unwrap_or_else(|| {
            let mut mids: Vec<f64> = vals
                .iter()
                .map(|v| if v.is_empty() { f64::NAN } else { v.mid() })
                .collect();
            let t0 = scan(program, k, &mut mids, GUESS_STEPS);
            if t0.is_finite() {
                iv(t0, t0)
            } else {
                I::EMPTY
            }
        });
    if guess.is_empty() {
        return I::EMPTY;
    }
    // A tight bracket first (for point boxes: fixed points, their Jacobians), then a wider one.
    for rel in [1e-14, 1e-12] {
        if let Some(t) = bracket(program, k, vals, lo, hi, guess, spec.contact, rel) {
            return t;
        }
    }

    // ε-inflation of the guess until the Newton image falls inside.
    let scale = 1e-12 * (1.0 + guess.mag());
    let mut t = iv(guess.inf() - scale, guess.sup() + scale);
    let mut found = None;
    for _ in 0..30 {
        let m = t.mid();
        let (gm, _) = g(iv(m, m), vals);
        let (_, slope) = g(t, vals);
        if !negative(slope) {
            let w = t.wid().max(scale);
            t = iv(t.inf() - w, t.sup() + w);
            continue;
        }
        let n = iv(m, m) - gm / slope;
        if n.is_empty() {
            return I::EMPTY;
        }
        if n.interior(t) {
            found = Some((t, n));
            break;
        }
        let h = t.convex_hull(n);
        let w = 0.1 * h.wid() + scale;
        t = iv(h.inf() - w, h.sup() + w);
        if !t.wid().is_finite() {
            return I::EMPTY;
        }
    }
    let Some((t, n)) = found else { return I::EMPTY };
    let a = t.inf();
    if !(n.sup() <= hi.inf()) {
        return I::EMPTY;
    }
    if a < lo.sup() {
        // The zero may lie at lo itself: lo a single value and g(·, lo) ≥ 0.
        let at_lo = g(lo, vals).0;
        if lo.inf() != lo.sup() || at_lo.is_empty() || at_lo.inf() < 0.0 {
            return I::EMPTY;
        }
        return n.intersection(iv(lo.inf(), f64::INFINITY));
    }
    if excluded(program, k, vals, lo.inf(), a, spec.contact) {
        n.intersection(iv(lo.inf(), f64::INFINITY))
    } else {
        I::EMPTY
    }
}

/// The cheap test first: with [a, b] the guess widened by `rel` (relative), g > 0 on (lo, a] and
/// g(b) < 0 for every point: then the positive stretch ends in (a, b), so t* ∈ [a, b] (no
/// uniqueness is needed for the value). `None` when the test does not pass.
#[allow(clippy::too_many_arguments)]
fn bracket(
    program: &Program,
    k: usize,
    vals: &mut [I],
    lo: I,
    hi: I,
    guess: I,
    contact: bool,
    rel: f64,
) -> Option<I> {
    let eps = rel * (1.0 + guess.mag());
    let (a, b) = (guess.inf() - eps, guess.sup() + eps);
    if !(b <= hi.inf()) || !negative(program.body_with_slope(k, iv(b, b), vals).0) {
        return None;
    }
    if a < lo.sup() {
        let at_lo = program.body_with_slope(k, lo, vals).0;
        return (lo.inf() == lo.sup() && !at_lo.is_empty() && at_lo.inf() >= 0.0)
            .then(|| iv(lo.inf(), b));
    }
    if !positive(program.body_with_slope(k, iv(a, a), vals).0) {
        return None;
    }
    excluded(program, k, vals, lo.inf(), a, contact).then(|| iv(a, b))
}

/// g > 0 on (lo, a] for every point, knowing g > 0 at a (step 2 of the module doc).
fn excluded(program: &Program, k: usize, vals: &mut [I], lo: f64, a: f64, contact: bool) -> bool {
    let mut stack = vec![(lo, a, true)];
    let mut budget = 256;
    while let Some((c, d, right_known)) = stack.pop() {
        budget -= 1;
        if budget == 0 {
            return false;
        }
        let (gv, slope) = program.body_with_slope(k, iv(c, d), vals);
        let ok = positive(gv)
            || (negative(slope)
                && (right_known || positive(program.body_with_slope(k, iv(d, d), vals).0)))
            || (contact && c == lo && positive(slope));
        if ok {
            continue;
        }
        let m = 0.5 * (c + d);
        if !(c < m && m < d) {
            return false;
        }
        stack.push((c, m, false));
        stack.push((m, d, right_known));
    }
    true
}

/// The scan steps of a simulation's root (`estimate`) and of a first guess for a certified one
/// (coarser: a guess that misses a short excursion of the gap fails its proof, it is not wrong).
const SIMULATION_STEPS: usize = 4096;
const GUESS_STEPS: usize = 256;

/// A floating-point estimate of root `k` (a scan for the first closing of the gap, then
/// bisection), or NaN. Used for simulation and first guesses only; it proves nothing.
pub fn estimate(program: &Program, k: usize, vals: &mut [f64]) -> f64 {
    scan(program, k, vals, SIMULATION_STEPS)
}

/// `estimate` with a scan of `steps` steps.
fn scan(program: &Program, k: usize, vals: &mut [f64], steps: usize) -> f64 {
    let spec = program.roots[k].clone();
    let (lo, hi) = (vals[spec.lo as usize], vals[spec.hi as usize]);
    if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
        return f64::NAN;
    }
    let g = |t: f64, vals: &mut [f64]| program.eval_body(k, t, vals);
    let h = (hi - lo) / steps as f64;
    let start = if spec.contact { 1 } else { 0 };
    let mut prev = lo + start as f64 * h;
    if g(prev, vals) <= 0.0 {
        return if spec.contact { f64::NAN } else { lo };
    }
    for i in start + 1..=steps {
        let t = lo + i as f64 * h;
        if g(t, vals) <= 0.0 {
            let (mut a, mut b) = (prev, t);
            for _ in 0..80 {
                let m = 0.5 * (a + b);
                if g(m, vals) > 0.0 {
                    a = m;
                } else {
                    b = m;
                }
            }
            return 0.5 * (a + b);
        }
        prev = t;
    }
    f64::NAN
}
