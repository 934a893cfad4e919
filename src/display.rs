//! How proved numbers are shown to people: every decimal rounds the safe way.
//!
//! A lower bound is printed rounded down and an upper bound rounded up, so a printed bound is
//! implied by the proved one; the ends of a proved range are printed rounded *inward* (its lower
//! end up, its upper end down), so the printed range lies inside what was proved. The decimal is
//! compared with the binary64 value exactly (rational arithmetic), never through a float.

use rug::Rational;

/// The direction of rounding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dir {
    /// Towards −∞.
    Down,
    /// Towards +∞.
    Up,
}

/// `x` with `sig` significant digits, rounded in direction `dir` (exactly: the printed decimal is
/// ≤ x for `Down`, ≥ x for `Up`), in plain notation for moderate magnitudes and scientific
/// notation otherwise; `inf`/`-inf` as such.
pub fn directed(x: f64, sig: usize, dir: Dir) -> String {
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if x.is_nan() {
        return "NaN".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    format_rational(&rounded(x, sig, dir), sig.max(1))
}

/// The decimal of `sig` significant digits next to the finite, nonzero `x` in direction `dir`.
fn rounded(x: f64, sig: usize, dir: Dir) -> Rational {
    let exact = Rational::from_f64(x).unwrap_or_default();
    let mut exp = x.abs().log10().floor() as i32;
    // log10 may be off by one near powers of ten: make 10^exp ≤ |x| < 10^(exp + 1) exactly.
    let p = |e: i32| {
        if e >= 0 {
            pow10(e as u32)
        } else {
            Rational::from(1) / pow10((-e) as u32)
        }
    };
    let ax = Rational::from(exact.abs_ref());
    if p(exp) > ax {
        exp -= 1;
    } else if p(exp + 1) <= ax {
        exp += 1;
    }
    let sig = sig.max(1) as i32;
    // Scale so that the kept digits are the integer part: q = x·10^(sig − 1 − exp).
    let shift = sig - 1 - exp;
    let scale = if shift >= 0 {
        pow10(shift as u32)
    } else {
        Rational::from(1) / pow10((-shift) as u32)
    };
    let q = Rational::from(&exact * &scale);
    let (_, fl) = q.clone().fract_floor(rug::Integer::new());
    let int = match dir {
        Dir::Down => fl,
        Dir::Up => {
            if fl.clone() == q {
                fl
            } else {
                fl + 1
            }
        }
    };
    Rational::from(int) / scale
}

fn pow10(e: u32) -> Rational {
    Rational::from(rug::Integer::from(rug::Integer::u_pow_u(10, e)))
}

/// A rational that is a decimal with at most `sig` significant digits, printed.
fn format_rational(v: &Rational, sig: usize) -> String {
    let f = v.to_f64();
    if f == 0.0 {
        return "0".into();
    }
    let exp = f.abs().log10().floor() as i32;
    if (-5..=9).contains(&exp) {
        let decimals = (sig as i32 - 1 - exp).max(0) as usize;
        let s = decimal_string(v, decimals);
        trim(&s)
    } else {
        // Scientific: mantissa·10^exp.
        let m = if exp >= 0 {
            v / pow10(exp as u32)
        } else {
            v * pow10((-exp) as u32)
        };
        format!("{}e{exp}", trim(&decimal_string(&m, sig.saturating_sub(1))))
    }
}

/// The exact decimal expansion of `v` (which has at most `decimals` decimals).
fn decimal_string(v: &Rational, decimals: usize) -> String {
    let scale = rug::Integer::from(rug::Integer::u_pow_u(10, decimals as u32));
    let n = Rational::from(v * &scale);
    let int = n.numer().clone() / n.denom().clone();
    let neg = int < 0;
    let digits = int.abs().to_string();
    let digits = if digits.len() <= decimals {
        format!("{}{}", "0".repeat(decimals + 1 - digits.len()), digits)
    } else {
        digits
    };
    let (a, b) = digits.split_at(digits.len() - decimals);
    let sign = if neg { "-" } else { "" };
    if decimals == 0 {
        format!("{sign}{a}")
    } else {
        format!("{sign}{a}.{b}")
    }
}

fn trim(s: &str) -> String {
    if s.contains('.') {
        let t = s.trim_end_matches('0').trim_end_matches('.');
        t.to_string()
    } else {
        s.to_string()
    }
}

/// A lower bound (rounded down).
pub fn lower(x: f64) -> String {
    directed(x, 8, Dir::Down)
}

/// An upper bound (rounded up).
pub fn upper(x: f64) -> String {
    directed(x, 8, Dir::Up)
}

/// The fewest significant digits (8 unless a shorter decimal is within one unit in the last
/// place of `x`, as the decimals a user types are: then at most 12) with which `x` rounded in
/// direction `dir` is shown.
fn digits_for(x: f64, dir: Dir) -> usize {
    if !x.is_finite() || x == 0.0 {
        return 8;
    }
    let exact = Rational::from_f64(x).unwrap_or_default();
    let ulp = Rational::from_f64((x.abs().next_up() - x.abs()).abs()).unwrap_or_default();
    (1..=12)
        .find(|&sig| Rational::from(&rounded(x, sig, dir) - &exact).abs() <= ulp)
        .unwrap_or(8)
}

/// A proved range, its ends rounded inward (its lower end up, its upper end down): "[lo, hi]",
/// or one decimal when the inward decimals meet (a point, or the one-ulp enclosure of a decimal
/// the user gave). An end that is a short decimal within one ulp (what the user typed) shows as
/// that decimal; others have 8 digits, more where the two ends would cross.
pub fn range(lo: f64, hi: f64) -> String {
    let exact = |x: f64| Rational::from_f64(x).unwrap_or_default();
    if lo == hi {
        // The exact value: a binary64 has a finite decimal expansion.
        if !lo.is_finite() || lo == 0.0 {
            return directed(lo, 8, Dir::Down);
        }
        let sig = (1..=800)
            .find(|&sig| rounded(lo, sig, Dir::Down) == exact(lo))
            .unwrap_or(800);
        return directed(lo, sig, Dir::Down);
    }
    let value = |x: f64, sig: usize, dir: Dir| {
        if x.is_finite() && x != 0.0 {
            rounded(x, sig, dir)
        } else {
            exact(if x.is_finite() { x } else { 0.0 })
        }
    };
    let (mut a, mut b) = (digits_for(lo, Dir::Up), digits_for(hi, Dir::Down));
    while lo.is_finite() && hi.is_finite() && value(lo, a, Dir::Up) > value(hi, b, Dir::Down) {
        a = a.max(b) + 1;
        b = a;
    }
    let (l, h) = (directed(lo, a, Dir::Up), directed(hi, b, Dir::Down));
    if l == h {
        l
    } else {
        format!("[{l}, {h}]")
    }
}

/// "1 box", "2 boxes".
pub fn count(n: u64, singular: &str, plural: &str) -> String {
    format!("{n} {}", if n == 1 { singular } else { plural })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_round_the_safe_way() {
        // The supremum −0.5581595925… is a loss of at least 0.55815959 (not 0.558160).
        assert_eq!(lower(0.5581595925), "0.55815959");
        assert_eq!(upper(0.5581595925), "0.5581596");
        assert_eq!(lower(-0.5581595925), "-0.5581596");
        assert_eq!(upper(1.0), "1");
        assert_eq!(lower(1e-12), "9.9999999e-13");
        assert_eq!(upper(1e-12), "1e-12");
    }

    #[test]
    fn ranges_round_inward() {
        // The double nearest 0.3333 is below 0.3333: its inward decimal is 0.33329999.
        assert_eq!(range(0.0, 0.3333), "[0, 0.33329999]");
        let third = 1.0 / 3.0 - 1e-9;
        let s = range(0.0, third);
        let shown: f64 = s
            .trim_matches(|c| c == '[' || c == ']')
            .split(", ")
            .nth(1)
            .unwrap()
            .parse()
            .unwrap();
        assert!(shown <= third);
        assert_eq!(range(0.25, 0.25), "0.25");
        // The exact decimal of a binary64 point.
        assert_eq!(
            range(0.1, 0.1),
            "0.1000000000000000055511151231257827021181583404541015625"
        );
        // What the user typed, enclosed outward by one ulp, shows as typed.
        let typed = crate::model::file::bound("0.3333333324", "test").unwrap();
        let (l, h) = (typed.to_f64(true), typed.to_f64(false));
        assert_eq!(range(l, h), "0.3333333324");
        assert_eq!(range(0.0, h), "[0, 0.3333333324]");
        // Tile ends that are not short decimals keep 8 digits, more where they would cross.
        let x = 0.333_170_572_916_666_6_f64;
        assert_eq!(range(x, 0.34), "[0.33317058, 0.34]");
        let y = x.next_up().next_up();
        let s = range(x, y);
        let t = s.trim_matches(|c| c == '[' || c == ']');
        let (a, b) = t.split_once(", ").unwrap_or((t, t));
        let (a, b) = (a.parse::<f64>().unwrap(), b.parse::<f64>().unwrap());
        assert!(x <= a && a <= b && b <= y, "{s}");
    }

    #[test]
    fn printed_decimals_bound_the_value() {
        for x in [0.1, 2.0 / 3.0, -7.77e-7, 123456.789, 1e15 / 7.0] {
            let d: f64 = directed(x, 6, Dir::Down).parse().unwrap();
            let u: f64 = directed(x, 6, Dir::Up).parse().unwrap();
            assert!(Rational::from_f64(d).unwrap() <= Rational::from_f64(x).unwrap() || d <= x);
            assert!(d <= x && x <= u, "{x}: {d} {u}");
        }
    }
}
