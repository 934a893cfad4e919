//! Restitution ranges and tiles: α is always an interval [lo, hi] ⊂ [0, 1), never a sample.
//!
//! A claim over an α range is proved tile by tile; the tiles of a range are closed intervals
//! whose union is exactly the range (consecutive tiles share an endpoint), so "certified on every
//! tile" means "certified for every α in the range".

use crate::error::Error;
use crate::interval::{iv, I};
use serde::{Deserialize, Serialize};

/// A closed tile [lo, hi] of restitution coefficients, 0 ≤ lo ≤ hi < 1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AlphaTile {
    /// Smallest α of the tile.
    pub lo: f64,
    /// Largest α of the tile.
    pub hi: f64,
}

impl AlphaTile {
    /// The tile [lo, hi]; checks 0 ≤ lo ≤ hi < 1 and finiteness.
    pub fn new(lo: f64, hi: f64) -> Result<Self, Error> {
        if lo.is_nan() || hi.is_nan() {
            return Err(Error::input(
                "α range: NaN is not a restitution coefficient",
            ));
        }
        if !(0.0..1.0).contains(&lo) || !(0.0..1.0).contains(&hi) {
            return Err(Error::input(format!(
                "α range: every α must lie in [0, 1), got [{lo}, {hi}]"
            )));
        }
        if lo > hi {
            return Err(Error::input(format!(
                "α range: lower bound {lo} is above upper bound {hi}"
            )));
        }
        Ok(AlphaTile { lo, hi })
    }

    /// The tile as an interval.
    pub fn interval(&self) -> I {
        iv(self.lo, self.hi)
    }

    /// The midpoint (a point of the tile).
    pub fn mid(&self) -> f64 {
        let m = 0.5 * (self.lo + self.hi);
        m.clamp(self.lo, self.hi)
    }

    /// The width hi − lo.
    pub fn width(&self) -> f64 {
        self.hi - self.lo
    }

    /// The two halves [lo, m] and [m, hi], or `None` if no double lies strictly inside.
    pub fn split(&self) -> Option<(AlphaTile, AlphaTile)> {
        let m = crate::boxes::split_point(self.lo, self.hi)?;
        Some((
            AlphaTile { lo: self.lo, hi: m },
            AlphaTile { lo: m, hi: self.hi },
        ))
    }
}

/// Parses "lo,hi" (or a single "a" meaning [a, a]) into a tile.
pub fn parse_alpha_range(s: &str) -> Result<AlphaTile, Error> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let num = |p: &str| -> Result<f64, Error> {
        p.parse::<f64>().map_err(|_| {
            Error::input(format!(
                "α range: '{p}' is not a number (expected LO,HI such as 0,0.3333)"
            ))
        })
    };
    match parts.as_slice() {
        [a] => {
            let a = num(a)?;
            AlphaTile::new(a, a)
        }
        [a, b] => AlphaTile::new(num(a)?, num(b)?),
        _ => Err(Error::input(format!(
            "α range: expected LO,HI such as 0,0.3333, got '{s}'"
        ))),
    }
}

/// Merges consecutive tiles into maximal ranges [[lo, hi], …] (tiles must be sorted).
pub fn merge_tiles(tiles: &[AlphaTile]) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = Vec::new();
    for t in tiles {
        match out.last_mut() {
            Some(last) if last[1] >= t.lo => last[1] = last[1].max(t.hi),
            _ => out.push([t.lo, t.hi]),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_ranges_and_points() {
        assert_eq!(
            parse_alpha_range("0,0.3333").unwrap(),
            AlphaTile {
                lo: 0.0,
                hi: 0.3333
            }
        );
        assert_eq!(
            parse_alpha_range("0.25,0.25").unwrap(),
            AlphaTile { lo: 0.25, hi: 0.25 }
        );
        assert_eq!(parse_alpha_range(" 0.5 ").unwrap().hi, 0.5);
    }

    #[test]
    fn rejects_bad_ranges() {
        for bad in [
            "",
            "a,b",
            "0.3,0.2",
            "NaN,0.2",
            "0,1",
            "-0.1,0.2",
            "0,0.1,0.2",
            "0,inf",
        ] {
            assert!(parse_alpha_range(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn merging_joins_touching_tiles() {
        let t = |a, b| AlphaTile { lo: a, hi: b };
        assert_eq!(
            merge_tiles(&[t(0.0, 0.1), t(0.1, 0.2), t(0.3, 0.4)]),
            vec![[0.0, 0.2], [0.3, 0.4]]
        );
    }
}
