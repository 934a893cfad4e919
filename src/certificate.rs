//! The certificate format (version 1, specified in `proofs/certificate-format.md`) and its
//! atomic writer.
//!
//! A certificate is one JSON document. Numbers are IEEE binary64 values written in their shortest
//! round-trip decimal form; ±∞ (unbounded box sides) are the strings "inf" and "-inf". Nothing in
//! it depends on timing or thread count, so the same run always produces the same bytes.

use crate::boxes::Box2;
use crate::error::Error;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The format version this prover writes.
pub const FORMAT_VERSION: u32 = 1;

/// An extended real: finite numbers as JSON numbers, ±∞ as "inf"/"-inf", NaN as null.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExtF64(pub f64);

impl Serialize for ExtF64 {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let x = self.0;
        if x.is_finite() {
            s.serialize_f64(x)
        } else if x.is_nan() {
            s.serialize_none()
        } else if x > 0.0 {
            s.serialize_str("inf")
        } else {
            s.serialize_str("-inf")
        }
    }
}

impl<'de> Deserialize<'de> for ExtF64 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Num(f64),
            Str(String),
            Null(()),
        }
        match Raw::deserialize(d)? {
            Raw::Num(x) => Ok(ExtF64(x)),
            Raw::Str(s) if s == "inf" => Ok(ExtF64(f64::INFINITY)),
            Raw::Str(s) if s == "-inf" => Ok(ExtF64(f64::NEG_INFINITY)),
            Raw::Str(s) => Err(serde::de::Error::custom(format!(
                "expected a number, \"inf\" or \"-inf\", got \"{s}\""
            ))),
            Raw::Null(()) => Ok(ExtF64(f64::NAN)),
        }
    }
}

/// A box as [[lo0, hi0], [lo1, hi1]].
pub type BoxRecord = [[ExtF64; 2]; 2];

/// Converts a box to its record.
pub fn box_record(b: &Box2) -> BoxRecord {
    [
        [ExtF64(b.lo[0]), ExtF64(b.hi[0])],
        [ExtF64(b.lo[1]), ExtF64(b.hi[1])],
    ]
}

/// Converts a record back to a box.
pub fn record_box(r: &BoxRecord) -> Box2 {
    Box2::new(r[0][0].0, r[0][1].0, r[1][0].0, r[1][1].0)
}

/// Whether a tile or claim was proved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Every inequality holds.
    Certified,
    /// Some inequality could not be proved (counterexamples are listed).
    Failed,
}

/// The model the certificate is about.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelRecord {
    /// "relaxation-oscillator" or "puck".
    pub name: String,
    /// Always "normalized" in version 1.
    pub units: String,
    /// Gravity of the normalized units (1).
    pub gravity: f64,
    /// Table launch speed of the normalized units (1).
    pub table_speed: f64,
    /// Table period of the normalized units (2).
    pub period: f64,
}

/// The physical units the user asked to see (display only).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DisplayUnits {
    /// Gravity.
    pub gravity: f64,
    /// Table launch speed.
    pub table_speed: f64,
}

/// An inequality that failed, with its interval values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ViolationRecord {
    /// The inequality lhs ≤ rhs in the claim's notation.
    pub inequality: String,
    /// Enclosure of the left-hand side.
    pub lhs: [ExtF64; 2],
    /// Enclosure of the right-hand side.
    pub rhs: [ExtF64; 2],
}

/// How a box that was never tested is described to the user.
const NOT_EXAMINED_TEXT: &str =
    "not examined further (the run stopped at the tile's first failure)";

impl ViolationRecord {
    /// Whether the statement has no numeric sides (all four values undefined).
    pub fn no_sides(&self) -> bool {
        self.lhs.iter().chain(&self.rhs).all(|x| x.0.is_nan())
    }

    /// Whether this records a box that was never tested (`subdivision::NOT_EXAMINED`).
    pub fn not_examined(&self) -> bool {
        self.inequality == crate::subdivision::NOT_EXAMINED
    }

    /// "INEQUALITY fails: lhs ∈ […], rhs ∈ […]" with `digits` decimals; "not proved:
    /// STATEMENT" for a statement without numeric sides (both undefined, e.g. a box on a cycle
    /// of the attraction graph); "not examined further (…)" for a box that was never tested
    /// (`subdivision::NOT_EXAMINED`).
    pub fn describe(&self, digits: usize) -> String {
        self.describe_with(|[lo, hi]| format!("[{:.digits$}, {:.digits$}]", lo.0, hi.0))
    }

    /// As `describe`, with each side's enclosure written by `side`.
    pub fn describe_with(&self, side: impl Fn(&[ExtF64; 2]) -> String) -> String {
        if self.not_examined() {
            return NOT_EXAMINED_TEXT.into();
        }
        if self.no_sides() {
            return format!("not proved: {}", self.inequality);
        }
        format!(
            "{} fails: lhs ∈ {}, rhs ∈ {}",
            self.inequality,
            side(&self.lhs),
            side(&self.rhs)
        )
    }
}

/// A certified counterexample point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WitnessRecord {
    /// The point in chart coordinates.
    pub point: [f64; 2],
    /// The point in sampled coordinates (β̄, β̄̇), enclosed.
    pub sampled: BoxRecord,
    /// The restitution coefficient.
    pub alpha: f64,
    /// The violated inequality at the point.
    pub violation: ViolationRecord,
}

/// A box on which a claim was not proved.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Counterexample {
    /// The α tile.
    pub alpha: [f64; 2],
    /// The chart of the box.
    pub chart: String,
    /// Path from the cover's root (`L`/`U` per split).
    pub path: String,
    /// The box in chart coordinates.
    pub box_chart: BoxRecord,
    /// An enclosure of the box in sampled coordinates (β̄, β̄̇).
    #[serde(rename = "box")]
    pub box_sampled: BoxRecord,
    /// The inequality that failed on the box.
    pub violation: ViolationRecord,
    /// A certified violating point inside the box, if one was found.
    pub witness: Option<WitnessRecord>,
}

/// One subdivision tree.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CoverRecord {
    /// Chart name (`impact`, `flight`, `rising`, `sampled`).
    pub chart: String,
    /// Root box in chart coordinates.
    pub root: BoxRecord,
    /// Number of leaves.
    pub leaves: u64,
    /// Greatest leaf depth.
    pub max_depth: u32,
    /// Pre-order tree code.
    pub tree: String,
    /// Attraction covers: the rank of each `a` leaf, in pre-order, one base-62 digit each.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ranks: Option<String>,
}

/// One α tile of a claim.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TileRecord {
    /// The tile [lo, hi].
    pub alpha: [f64; 2],
    /// Whether the claim was proved on the whole tile.
    pub status: Status,
    /// Claim-specific parameters (e.g. 𝒦's weight and radius).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parameters: Option<serde_json::Value>,
    /// The box covers.
    pub covers: Vec<CoverRecord>,
    /// Tile-level inequalities that failed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tile_failures: Vec<ViolationRecord>,
    /// Number of unproved leaves (all of them, even if fewer are listed).
    #[serde(default)]
    pub failed_leaves: u64,
    /// The smallest unproved boxes (at most `MAX_COUNTEREXAMPLES` per tile).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub counterexamples: Vec<Counterexample>,
}

/// One claim over the certificate's α range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClaimRecord {
    /// Stable claim name.
    pub name: String,
    /// The statement in words and symbols.
    pub statement: String,
    /// Claim-wide settings (e.g. the energy-loss bound).
    pub settings: serde_json::Value,
    /// Certified iff every tile is.
    pub status: Status,
    /// The certified sub-ranges of α, merged.
    pub alpha_certified: Vec<[f64; 2]>,
    /// The tiles, sorted, exactly covering the α range.
    pub tiles: Vec<TileRecord>,
    /// Derived consequences (e.g. the bound on impacts to enter R), informative only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub consequences: Option<serde_json::Value>,
}

/// A whole certificate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Certificate {
    /// Format version (`FORMAT_VERSION`).
    pub format_version: u32,
    /// Program and version that wrote it.
    pub generator: String,
    /// The model.
    pub model: ModelRecord,
    /// Units for display.
    pub display_units: DisplayUnits,
    /// The α range every claim covers.
    pub alpha_range: [f64; 2],
    /// The claims.
    pub claims: Vec<ClaimRecord>,
}

/// At most this many counterexample boxes are listed per tile.
pub const MAX_COUNTEREXAMPLES: usize = 16;

impl Certificate {
    /// Serializes to the canonical bytes (pretty JSON with a trailing newline).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut v = serde_json::to_vec_pretty(self).expect("certificates always serialize");
        v.push(b'\n');
        v
    }

    /// Reads a certificate written by this prover.
    pub fn read(path: &Path) -> Result<Certificate, Error> {
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let cert: Certificate = serde_json::from_slice(&bytes).map_err(|e| Error::Certificate {
            path: path.to_path_buf(),
            message: format!("not a certificate: {e}"),
        })?;
        if cert.format_version != FORMAT_VERSION {
            return Err(Error::Certificate {
                path: path.to_path_buf(),
                message: format!(
                    "format version {} is not supported (this program reads version {FORMAT_VERSION})",
                    cert.format_version
                ),
            });
        }
        Ok(cert)
    }
}

/// Creates `path`'s directory if it is missing, then writes `bytes` there atomically.
pub fn write_creating_dir(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| Error::Io {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    write_atomically(path, bytes)
}

/// Writes `bytes` to `path` atomically: a temporary file in the same directory, flushed, then
/// renamed over `path`. An interrupted run leaves either the old file or the new one.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
    let dir: PathBuf = dir.map(Path::to_path_buf).unwrap_or_else(|| ".".into());
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "certificate".into());
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extended_reals_round_trip() {
        let xs = [
            ExtF64(0.1),
            ExtF64(-3.0),
            ExtF64(f64::INFINITY),
            ExtF64(f64::NEG_INFINITY),
            ExtF64(1e-300),
        ];
        let s = serde_json::to_string(&xs).unwrap();
        assert_eq!(s, "[0.1,-3.0,\"inf\",\"-inf\",1e-300]");
        let back: Vec<ExtF64> = serde_json::from_str(&s).unwrap();
        assert_eq!(back, xs);
        assert!(serde_json::from_str::<ExtF64>("\"nan\"").is_err());
    }

    #[test]
    fn atomic_write_replaces_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.json");
        write_atomically(&p, b"one").unwrap();
        write_atomically(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
