//! How the `puck` report shows numbers: without binary noise (0.15, not 0.15000000000000002),
//! without negative zeros, and with every bound that the report states as proved rounded in the
//! safe direction (an upper bound up, a lower bound down, an enclosure outward), so that the
//! printed statement is as true as the one in the certificate. Decimal rounding is exact: it
//! works on the exact decimal expansion of the binary64 number.

/// The exact decimal digits of |x| (x finite, nonzero) and the exponent of the first one:
/// |x| = 0.d₁d₂d₃… × 10^(e + 1), i.e. d₁.d₂d₃… × 10^e.
fn exact_digits(x: f64) -> (Vec<u8>, i32) {
    // 800 significant digits exceed the longest exact expansion of a binary64 number (767), and
    // Rust's formatting with a precision is exact, so this is |x| without rounding.
    let s = format!("{:.800e}", x.abs());
    let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
    let digits = mantissa
        .bytes()
        .filter(u8::is_ascii_digit)
        .map(|b| b - b'0')
        .collect();
    (digits, exp.parse().unwrap_or(0))
}

/// The direction of a decimal rounding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dir {
    /// Towards −∞ (a lower bound).
    Down,
    /// Towards +∞ (an upper bound).
    Up,
}

/// x rounded in direction `dir` to `sig` significant decimal digits: (negative, digits,
/// exponent of the first digit); `None` for 0.
fn directed(x: f64, sig: usize, dir: Dir) -> Option<(bool, Vec<u8>, i32)> {
    if x == 0.0 {
        return None;
    }
    let neg = x < 0.0;
    let (d, mut e) = exact_digits(x);
    let sig = sig.max(1);
    let mut m: Vec<u8> = d[..sig].to_vec();
    let inexact = d[sig..].iter().any(|&v| v != 0);
    // Away from zero: up for a positive number, down for a negative one.
    if inexact && (dir == Dir::Up) != neg {
        let mut i = sig;
        loop {
            if i == 0 {
                m.insert(0, 1);
                m.pop();
                e += 1;
                break;
            }
            i -= 1;
            if m[i] == 9 {
                m[i] = 0;
            } else {
                m[i] += 1;
                break;
            }
        }
    }
    Some((neg, m, e))
}

/// Scientific notation d.ddd…e±E from rounded digits (trailing zeros kept: a fixed width).
fn sci(r: Option<(bool, Vec<u8>, i32)>) -> String {
    let Some((neg, m, e)) = r else {
        return "0".into();
    };
    let mut s = String::new();
    if neg {
        s.push('-');
    }
    s.push(char::from(b'0' + m[0]));
    if m.len() > 1 {
        s.push('.');
        s.extend(m[1..].iter().map(|&v| char::from(b'0' + v)));
    }
    s + &format!("e{e}")
}

/// Positional notation from rounded digits, trailing zeros after the point dropped.
fn positional(r: Option<(bool, Vec<u8>, i32)>) -> String {
    let Some((neg, m, e)) = r else {
        return "0".into();
    };
    let digit = |k: i32| -> u8 {
        // The digit of weight 10^k.
        let i = e - k;
        if (0..m.len() as i32).contains(&i) {
            m[i as usize]
        } else {
            0
        }
    };
    let low = (e + 1 - m.len() as i32).min(0);
    let mut int = String::new();
    for k in (0..=e.max(0)).rev() {
        int.push(char::from(b'0' + digit(k)));
    }
    let mut frac = String::new();
    for k in (low..0).rev() {
        frac.push(char::from(b'0' + digit(k)));
    }
    while frac.ends_with('0') {
        frac.pop();
    }
    let sign = if neg { "-" } else { "" };
    if frac.is_empty() {
        format!("{sign}{int}")
    } else {
        format!("{sign}{int}.{frac}")
    }
}

/// x rounded in direction `dir` to `decimals` places after the point, positional.
fn fixed(x: f64, decimals: usize, dir: Dir) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let (_, e) = exact_digits(x);
    let sig = e + 1 + decimals as i32;
    if sig >= 1 {
        return positional(directed(x, sig as usize, dir));
    }
    // |x| < 10^−decimals: the bound is 0 or ±10^−decimals.
    let away = (dir == Dir::Up) != (x < 0.0);
    if !away {
        return "0".into();
    }
    let unit = format!("0.{}1", "0".repeat(decimals.saturating_sub(1)));
    let unit = if decimals == 0 { "1".to_string() } else { unit };
    if x < 0.0 {
        format!("-{unit}")
    } else {
        unit
    }
}

/// A lower bound of x with `decimals` places after the point ("1.9678" for 1.96789).
pub fn lower_fixed(x: f64, decimals: usize) -> String {
    fixed(x, decimals, Dir::Down)
}

/// A lower bound of x with `sig` significant digits, positional ("4142.499442").
pub fn lower(x: f64, sig: usize) -> String {
    positional(directed(x, sig, Dir::Down))
}

/// An upper bound of x with `sig` significant digits, positional ("0.500000501").
pub fn upper(x: f64, sig: usize) -> String {
    positional(directed(x, sig, Dir::Up))
}

/// An enclosure [lo, hi] rounded outward to 7 significant digits, scientific
/// ("[6.375371e4, 6.375373e4]"); "∅" if empty. Zero (of either sign) is "0".
pub fn iv(x: crate::interval::I) -> String {
    if x.is_empty() {
        return "∅".into();
    }
    format!(
        "[{}, {}]",
        sci(directed(x.inf(), 7, Dir::Down)),
        sci(directed(x.sup(), 7, Dir::Up))
    )
}

/// A binary64 number exactly, in its shortest round-trip form: positional ("0.05", "40") for
/// 10⁻⁵ ≤ |x| < 10¹⁶, else scientific ("1e-320"), so that no number needs hundreds of digits.
pub fn exact(x: f64) -> String {
    let m = x.abs();
    if x == 0.0 {
        "0".into()
    } else if (1e-5..1e16).contains(&m) || !m.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// A number for reading, not a bound: rounded to 12 significant digits and written in the
/// shortest form that reads back as that (so 0.15000000000000002 is "0.15", with an exponent
/// as in [`exact`]); −0 is "0".
pub fn num(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    let r: f64 = format!("{x:.11e}").parse().unwrap_or(x);
    exact(r)
}

/// A number rounded to `decimals` places after the point, trailing zeros dropped, −0 as "0"
/// (for floating-point data such as the gain K, which the report shows approximately).
pub fn approx(x: f64, decimals: usize) -> String {
    let s = format!("{x:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// A list of numbers for reading, "(a, b, c)".
pub fn tuple(xs: &[f64]) -> String {
    format!(
        "({})",
        xs.iter().map(|&x| num(x)).collect::<Vec<_>>().join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interval::iv as interval;

    #[test]
    fn bounds_are_rounded_the_safe_way() {
        assert_eq!(upper(0.5000005000020931, 9), "0.500000501");
        assert_eq!(lower(0.5000005000020931, 9), "0.5000005");
        assert_eq!(lower(4142.499442502954, 10), "4142.499442");
        assert_eq!(upper(4142.499797937341, 10), "4142.499798");
        assert_eq!(lower(0.9999999999999997, 5), "0.99999");
        assert_eq!(upper(0.9999999999999997, 5), "1");
        assert_eq!(upper(99.95, 3), "100");
        assert_eq!(lower(-1.25, 2), "-1.3");
        assert_eq!(upper(-1.25, 2), "-1.2");
        assert_eq!(upper(2.0, 3), "2");
        assert_eq!(lower(1234567.0, 3), "1230000");
        assert_eq!(lower(0.00012345, 3), "0.000123");
        assert_eq!(upper(0.1, 3), "0.101"); // 0.1 is slightly above 1/10 in binary
        assert_eq!(lower(0.1, 3), "0.1");
        assert_eq!(lower_fixed(1.967891, 4), "1.9678");
        assert_eq!(lower_fixed(0.9999999999999997, 4), "0.9999");
        assert_eq!(lower_fixed(56.18621782070401, 4), "56.1862");
        assert_eq!(lower_fixed(0.00001, 4), "0");
        assert_eq!(lower_fixed(-0.00001, 4), "-0.0001");
        assert_eq!(lower_fixed(-0.00001, 0), "-1");
    }

    #[test]
    fn enclosures_are_rounded_outward_and_zero_has_no_sign() {
        assert_eq!(iv(interval(-0.0, 0.0)), "[0, 0]");
        assert_eq!(
            iv(interval(63753.72011, 63753.72012)),
            "[6.375372e4, 6.375373e4]"
        );
        assert_eq!(iv(interval(-2.0, -2.0)), "[-2.000000e0, -2.000000e0]");
        assert_eq!(
            iv(interval(-17.748015748023622, -17.74801574802362)),
            "[-1.774802e1, -1.774801e1]"
        );
        assert_eq!(iv(interval(9.9999999e-3, 1.0)), "[9.999999e-3, 1.000000e0]");
        assert_eq!(
            iv(interval(0.99999999, 0.99999999)),
            "[9.999999e-1, 1.000000e0]"
        );
    }

    #[test]
    fn numbers_for_reading_have_no_noise() {
        assert_eq!(num(0.15000000000000002), "0.15");
        assert_eq!(num(0.6837500000000001), "0.68375");
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(46.5), "46.5");
        assert_eq!(num(4.336808689942018e-19), "4.33680868994e-19");
        assert_eq!(approx(-0.8000000000000002, 6), "-0.8");
        assert_eq!(approx(-0.0000001, 6), "0");
        assert_eq!(approx(0.0015650000000000001, 6), "0.001565");
        assert_eq!(tuple(&[0.25, 1.0, 32.0]), "(0.25, 1, 32)");
        assert_eq!(exact(0.05), "0.05");
        assert_eq!(exact(40.0), "40");
        assert_eq!(exact(0.6837500000000001), "0.6837500000000001");
        assert_eq!(exact(1e-320), "1e-320");
        assert_eq!(exact(2.5e20), "2.5e20");
    }
}
