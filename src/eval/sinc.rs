//! sinc x = sin x / x (sinc 0 = 1) and its derivatives sinc⁽ⁿ⁾, over intervals and floats.
//!
//! **Facts used.** sinc x = ∫₀¹ cos(xt) dt, so sinc is entire and, differentiating under the
//! integral, sinc⁽ᵐ⁾(x) = ∫₀¹ tᵐ cos⁽ᵐ⁾(xt) dt; since |cos⁽ᵐ⁾| ≤ 1,
//!
//!   (B) |sinc⁽ᵐ⁾(x)| ≤ 1/(m + 1) for every real x and m ≥ 0,
//!
//! and at 0, sinc⁽ᵐ⁾(0) = (−1)^(m/2)/(m + 1) for even m and 0 for odd m.
//!
//! **Near 0 (|x| ≤ 1).** Taylor's theorem with Lagrange's remainder for sinc⁽ⁿ⁾ of order M:
//! sinc⁽ⁿ⁾(x) = Σ_{k<M} sinc⁽ⁿ⁺ᵏ⁾(0) xᵏ/k! + sinc⁽ⁿ⁺ᴹ⁾(ξ) xᴹ/M!, and by (B) the remainder has
//! modulus ≤ |x|ᴹ/(M!·(n + M + 1)). Only the k with n + k even contribute, so the sum is
//! x^(n mod 2)·P(x²) with a polynomial P, evaluated by Horner over the interval x² (every
//! coefficient ±1/((n + k + 1)·k!) enclosed by outward-rounded interval division). With M = 24
//! the remainder is below 10⁻²⁵ on |x| ≤ 1. (For n = 0 and M = 4 this is the alternating-series
//! enclosure sinc x ∈ [1 − x²/6, 1 − x²/6 + x⁴/120], which holds for |x| ≤ 6 too: the terms
//! x²ʲ/(2j + 1)! of sinc's series decrease in j once x² ≤ 20; we use the longer sum and only
//! on |x| ≤ 1.)
//!
//! **Away from 0 (|x| ≥ 1).** Leibniz's rule on sin x · x⁻¹:
//! sinc⁽ⁿ⁾(x) = Σ_{k=0}^{n} (n!/k!) (−1)^(n−k) sin⁽ᵏ⁾(x) x^(−(n−k+1)), with sin⁽ᵏ⁾ = sin, cos,
//! −sin, −cos for k ≡ 0, 1, 2, 3 (mod 4), each term an interval operation (x bounded away from 0).
//!
//! An argument interval is split at ±1 into those pieces, each enclosed as above, and the hull is
//! intersected with the bound (B) (outward rounded). So [`sinc_d`] encloses sinc⁽ⁿ⁾ at every
//! point of its argument.

use super::scalar::I;
use std::sync::OnceLock;

/// The Taylor order M near 0.
const ORDER: u32 = 24;

fn iv(a: f64, b: f64) -> I {
    I::try_from((a, b)).unwrap_or(I::EMPTY)
}

fn int(k: f64) -> I {
    iv(k, k)
}

/// The coefficients of P for sinc⁽ⁿ⁾ (module doc): P(y) = Σᵢ cᵢ yⁱ, cᵢ = a_{p+2i}, p = n mod 2,
/// a_k = (−1)^((n+k)/2)/((n + k + 1)·k!), for p + 2i < M.
fn coefficients(n: u32) -> Vec<I> {
    let p = n % 2;
    let mut out = Vec::new();
    let mut k = p;
    while k < ORDER {
        let mut fact = int(1.0);
        for j in 2..=k {
            fact *= int(j as f64);
        }
        let sign = if ((n + k) / 2).is_multiple_of(2) {
            1.0
        } else {
            -1.0
        };
        out.push(int(sign) / (int((n + k + 1) as f64) * fact));
        k += 2;
    }
    out
}

fn cached(n: u32) -> Vec<I> {
    static CACHE: OnceLock<Vec<Vec<I>>> = OnceLock::new();
    let c = CACHE.get_or_init(|| (0..6).map(coefficients).collect());
    c.get(n as usize)
        .cloned()
        .unwrap_or_else(|| coefficients(n))
}

/// sinc⁽ⁿ⁾ on an interval inside [−1, 1] (Taylor with Lagrange's remainder).
fn near_zero(x: I, n: u32) -> I {
    let c = cached(n);
    let y = x.sqr();
    let mut acc = int(0.0);
    for ci in c.iter().rev() {
        acc = acc * y + *ci;
    }
    if n % 2 == 1 {
        acc *= x;
    }
    // |x|^M/(M!(n + M + 1)) ≤ 1/(M!(n + M + 1)) on |x| ≤ 1, enclosed from above.
    let mut fact = int(1.0);
    for j in 2..=ORDER {
        fact *= int(j as f64);
    }
    let r = (x.abs().powi(ORDER as i32) / (fact * int((n + ORDER + 1) as f64))).sup();
    acc + iv(-r, r)
}

/// sinc⁽ⁿ⁾ on an interval with |x| ≥ 1 throughout (Leibniz's rule).
fn away(x: I, n: u32) -> I {
    let (s, c) = (x.sin(), x.cos());
    let mut sum = int(0.0);
    // n!/k!, from k = n down.
    let mut ratio = int(1.0);
    for k in (0..=n).rev() {
        let dk = match k % 4 {
            0 => s,
            1 => c,
            2 => -s,
            _ => -c,
        };
        let sign = if (n - k).is_multiple_of(2) { 1.0 } else { -1.0 };
        sum += int(sign) * ratio * dk * x.powi(-((n - k + 1) as i32));
        ratio *= int(k.max(1) as f64);
    }
    sum
}

/// An enclosure of sinc⁽ⁿ⁾ at every point of `x` (module doc).
pub fn sinc_d(x: I, n: u32) -> I {
    if x.is_empty() {
        return I::EMPTY;
    }
    let (a, b) = (x.inf(), x.sup());
    let mut out = I::EMPTY;
    if a < -1.0 {
        out = out.convex_hull(away(iv(a, b.min(-1.0)), n));
    }
    if b > 1.0 {
        out = out.convex_hull(away(iv(a.max(1.0), b), n));
    }
    if a <= 1.0 && b >= -1.0 {
        out = out.convex_hull(near_zero(iv(a.max(-1.0), b.min(1.0)), n));
    }
    // (B): |sinc⁽ⁿ⁾| ≤ 1/(n + 1), with the bound rounded up.
    let bound = (int(1.0) / int((n + 1) as f64)).sup();
    out.intersection(iv(-bound, bound))
}

/// sinc⁽ⁿ⁾(x) in floating point (an estimate: the same sums, no remainder).
pub fn sinc_d_f64(x: f64, n: u32) -> f64 {
    if x.abs() < 1.0 {
        let mut acc = 0.0;
        let y = x * x;
        for ci in cached(n).iter().rev() {
            acc = acc * y + ci.mid();
        }
        if n % 2 == 1 {
            acc * x
        } else {
            acc
        }
    } else {
        let (s, c) = (x.sin(), x.cos());
        let mut sum = 0.0;
        let mut ratio = 1.0;
        for k in (0..=n).rev() {
            let dk = [s, c, -s, -c][(k % 4) as usize];
            let sign = if (n - k).is_multiple_of(2) { 1.0 } else { -1.0 };
            sum += sign * ratio * dk * x.powi(-((n - k + 1) as i32));
            ratio *= k.max(1) as f64;
        }
        sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rug::ops::Pow;
    use rug::Float;

    const P: u32 = 200;

    /// sinc⁽ⁿ⁾(x) to at least 200 bits for n ≤ 2 from the closed forms (x ≠ 0), or the series
    /// at 0. The closed forms cancel about 2·log₂(1/|x|) + 1 bits near 0, which the working
    /// precision adds (with room to spare).
    fn reference(x: f64, n: u32) -> Float {
        if x == 0.0 {
            return match n {
                0 => Float::with_val(P, 1),
                1 => Float::with_val(P, 0),
                _ => Float::with_val(P, -1) / 3u32,
            };
        }
        let p = P + 3 * (-x.abs().log2()).max(0.0) as u32 + 8;
        let xf = Float::with_val(p, x);
        let (s, c) = (
            Float::with_val(p, xf.sin_ref()),
            Float::with_val(p, xf.cos_ref()),
        );
        match n {
            0 => s / &xf,
            // (x cos x − sin x)/x²
            1 => (Float::with_val(p, &xf * &c) - &s) / Float::with_val(p, (&xf).pow(2u32)),
            // −sin x/x − 2 cos x/x² + 2 sin x/x³
            _ => {
                let x2 = Float::with_val(p, (&xf).pow(2u32));
                let x3 = Float::with_val(p, (&xf).pow(3u32));
                -Float::with_val(p, &s / &xf) - Float::with_val(p, 2 * c / x2)
                    + Float::with_val(p, 2 * s / x3)
            }
        }
    }

    fn encloses(y: I, r: &Float) -> bool {
        !y.is_empty() && Float::with_val(P, y.inf()) <= *r && *r <= Float::with_val(P, y.sup())
    }

    #[test]
    fn values_at_and_near_zero() {
        assert!(sinc_d(int(0.0), 0).contains(1.0));
        assert!(sinc_d(int(0.0), 1).contains(0.0));
        assert!(sinc_d(int(0.0), 2).contains(-1.0 / 3.0));
        let w = sinc_d(iv(-1e-3, 1e-3), 0);
        assert!(w.inf() > 1.0 - 1e-6 && w.sup() == 1.0, "{w:?}");
        assert_eq!(sinc_d(I::EMPTY, 0), I::EMPTY);
        let all = sinc_d(I::ENTIRE, 0);
        assert!(all.inf() >= -1.0 && all.sup() <= 1.0);
        let pi = sinc_d(I::PI, 0);
        assert!(pi.contains(0.0) && pi.wid() < 1e-15, "{pi:?}");
        assert!((sinc_d_f64(1e-9, 0) - 1.0).abs() < 1e-17 && sinc_d_f64(0.0, 0) == 1.0);
    }

    fn point() -> impl Strategy<Value = f64> {
        prop_oneof![
            Just(0.0),
            -1e-12f64..1e-12,
            -1e-6f64..1e-6,
            -1.5f64..1.5,
            -50.0f64..50.0,
            0.9f64..1.1,
            -1.1f64..-0.9
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]
        #[test]
        fn encloses_200_bit_values(x in point(), w in 0.0f64..1e-3, n in 0u32..3) {
            let r = reference(x, n);
            let y = sinc_d(iv(x, x), n);
            prop_assert!(encloses(y, &r), "sinc^({n})({x}) = {r} not in {y:?}");
            prop_assert!(y.wid() < 1e-12 * (1.0 + x.abs()), "{y:?}");
            // A box around x encloses the value at its ends and at x.
            let b = sinc_d(iv(x - w, x + w), n);
            prop_assert!(encloses(b, &r) && encloses(b, &reference(x - w, n)) && encloses(b, &reference(x + w, n)));
            let f = sinc_d_f64(x, n);
            prop_assert!((f - r.to_f64()).abs() <= 1e-12, "{f} vs {r}");
        }
    }
}
