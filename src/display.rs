//! How numbers are shown to people: α ranges, unions of ranges, and interval enclosures with
//! enough digits to tell their ends apart. Used by the `verify` report and by `inspect`.

/// "1 box", "2 boxes": `n` and the noun, singular or plural.
pub fn count(n: u64, singular: &str, plural: &str) -> String {
    format!("{n} {}", if n == 1 { singular } else { plural })
}

/// "α = a" or "α ∈ [lo, hi]".
pub fn fmt_alpha(a: &[f64; 2]) -> String {
    if a[0] == a[1] {
        format!("α = {}", a[0])
    } else {
        format!("α ∈ [{}, {}]", a[0], a[1])
    }
}

/// "[a, b] ∪ [c, d]", or "none".
pub fn fmt_ranges(rs: &[[f64; 2]]) -> String {
    if rs.is_empty() {
        "none".into()
    } else {
        rs.iter()
            .map(|r| format!("[{}, {}]", r[0], r[1]))
            .collect::<Vec<_>>()
            .join(" ∪ ")
    }
}

/// "[lo, hi]" of an enclosure scaled to display units, with at least 6 decimals and enough to
/// tell lo from hi and to show three digits of a small value.
pub fn fmt_iv(x: [f64; 2], scale: f64) -> String {
    let z = |v: f64| if v == 0.0 { 0.0 } else { v * scale };
    let (lo, hi) = (z(x[0]), z(x[1]));
    let digits = |t: f64| (-t.log10()).ceil() as i64;
    let mut d = 6i64;
    let width = hi - lo;
    if width > 0.0 && width.is_finite() {
        d = d.max(digits(width) + 1);
    }
    let m = lo.abs().max(hi.abs());
    if m > 0.0 && m < 1e-3 {
        d = d.max(digits(m) + 2);
    }
    let d = d.clamp(6, 17) as usize;
    format!("[{lo:.d$}, {hi:.d$}]")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_are_singular_only_for_one() {
        assert_eq!(count(1, "box", "boxes"), "1 box");
        assert_eq!(count(3, "box", "boxes"), "3 boxes");
    }
}
