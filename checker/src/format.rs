//! The checker's own reader of certificate format version 1 (`proofs/certificate-format.md`):
//! strict serde records (unknown keys, duplicate keys, missing keys and wrong types are
//! errors; claim settings and tile parameters are kept as raw text and read by each claim's
//! own strict record, so duplicates inside them are errors too), extended reals as numbers or the strings "inf"/"-inf", and a size limit. Key order
//! and whitespace carry no meaning.

use serde::Deserialize;
use std::io::Read;
use std::path::Path;

/// The only format version this checker reads.
pub const FORMAT_VERSION: u64 = 1;

/// Files larger than this are refused unread.
pub const MAX_BYTES: u64 = 64 << 20;

/// An extended real: a JSON number, "inf" or "-inf"; never NaN (null is refused).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(try_from = "Raw")]
pub struct Ext(pub f64);

/// An extended real or null (undefined), in violation records only.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(from = "Option<Ext>")]
pub struct Nullable(pub Option<f64>);

/// What an extended real is written as.
#[derive(Deserialize)]
#[serde(untagged)]
enum Raw {
    Number(f64),
    Text(String),
}

impl TryFrom<Raw> for Ext {
    type Error = String;
    fn try_from(r: Raw) -> Result<Ext, String> {
        match r {
            Raw::Number(x) => Ok(Ext(x)),
            Raw::Text(s) if s == "inf" => Ok(Ext(f64::INFINITY)),
            Raw::Text(s) if s == "-inf" => Ok(Ext(f64::NEG_INFINITY)),
            Raw::Text(s) => Err(format!("{s:?} is not a number, \"inf\" or \"-inf\"")),
        }
    }
}

impl From<Option<Ext>> for Nullable {
    fn from(e: Option<Ext>) -> Nullable {
        Nullable(e.map(|e| e.0))
    }
}

/// `[[lo0, hi0], [lo1, hi1]]`.
pub type BoxRecord = [[Ext; 2]; 2];

/// The plain numbers of a box record.
pub fn box_numbers(r: &BoxRecord) -> [[f64; 2]; 2] {
    r.map(|s| s.map(|e| e.0))
}

/// `certified` or `failed`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Certified,
    Failed,
}

/// The whole document.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)] // informative fields are parsed (so typed) but not used
pub struct Certificate {
    pub format_version: u64,
    pub generator: String,
    pub model: Model,
    pub display_units: DisplayUnits,
    pub alpha_range: [f64; 2],
    pub claims: Vec<Claim>,
}

/// The model record.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    pub name: String,
    pub units: String,
    pub gravity: f64,
    pub table_speed: f64,
    pub period: f64,
}

/// Display units (informative).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisplayUnits {
    pub gravity: f64,
    pub table_speed: f64,
}

/// One claim.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)] // informative fields are parsed (so typed) but not used
pub struct Claim {
    pub name: String,
    pub statement: String,
    pub settings: Box<serde_json::value::RawValue>,
    pub status: Status,
    pub alpha_certified: Vec<[f64; 2]>,
    pub tiles: Vec<Tile>,
    pub consequences: Option<Box<serde_json::value::RawValue>>,
}

/// One α tile.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tile {
    pub alpha: [f64; 2],
    pub status: Status,
    pub parameters: Option<Box<serde_json::value::RawValue>>,
    pub covers: Vec<Cover>,
    #[serde(default)]
    pub tile_failures: Vec<Violation>,
    pub failed_leaves: u64,
    #[serde(default)]
    pub counterexamples: Vec<Counterexample>,
}

/// One subdivision tree.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cover {
    pub chart: String,
    pub root: BoxRecord,
    pub leaves: u64,
    pub max_depth: u32,
    pub tree: String,
    /// Attraction covers only (ranks of `a` leaves).
    pub ranks: Option<String>,
}

/// An inequality with interval values (no proof).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)] // informative fields are parsed (so typed) but not used
pub struct Violation {
    pub inequality: String,
    pub lhs: [Nullable; 2],
    pub rhs: [Nullable; 2],
}

/// An unproved box of a failed tile.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)] // informative fields are parsed (so typed) but not used
pub struct Counterexample {
    pub alpha: [f64; 2],
    pub chart: String,
    pub path: String,
    pub box_chart: BoxRecord,
    #[serde(rename = "box")]
    pub box_sampled: BoxRecord,
    pub violation: Violation,
    pub witness: Option<Witness>,
}

/// A claimed counterexample point.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)] // informative fields are parsed (so typed) but not used
pub struct Witness {
    pub point: [f64; 2],
    pub sampled: BoxRecord,
    pub alpha: f64,
    pub violation: Violation,
}

/// Reads at most `MAX_BYTES` of a file (the size is checked before and while reading); an
/// error says whether the file could not be opened or read (true) or is too large (false).
pub fn read_limited(path: &Path) -> Result<Vec<u8>, (bool, String)> {
    let f = std::fs::File::open(path).map_err(|e| (true, format!("cannot open: {e}")))?;
    let too_big = || (false, format!("larger than the {} MiB limit", MAX_BYTES >> 20));
    if f.metadata().map(|m| m.len() > MAX_BYTES).unwrap_or(false) {
        return Err(too_big());
    }
    let mut bytes = Vec::new();
    let read = f.take(MAX_BYTES + 1).read_to_end(&mut bytes);
    read.map_err(|e| (true, format!("cannot read: {e}")))?;
    if bytes.len() as u64 > MAX_BYTES {
        return Err(too_big());
    }
    Ok(bytes)
}

/// Reads a document's version alone (so that a future version is reported as such, not as
/// unknown keys) and returns its model name, if it has one.
pub fn probe(bytes: &[u8]) -> Result<Option<String>, String> {
    if bytes.len() as u64 > MAX_BYTES {
        return Err(format!("larger than the {} MiB limit", MAX_BYTES >> 20));
    }
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Err("empty file".into());
    }
    #[derive(Deserialize)]
    struct Version {
        format_version: Option<serde_json::Value>,
        model: Option<serde_json::Value>,
    }
    let v: Version =
        serde_json::from_slice(bytes).map_err(|e| format!("not a JSON certificate: {e}"))?;
    match v.format_version {
        Some(serde_json::Value::Number(n)) if n.as_u64() == Some(FORMAT_VERSION) => {}
        Some(other) => {
            return Err(format!(
            "format_version {other} is not supported (this checker reads version {FORMAT_VERSION})"
        ))
        }
        None => return Err("no format_version".into()),
    }
    Ok(v.model.and_then(|m| m.get("name").and_then(|n| n.as_str().map(String::from))))
}

/// Parses a document: first its version alone (`probe`), then the whole record strictly.
pub fn parse(bytes: &[u8]) -> Result<Certificate, String> {
    probe(bytes)?;
    serde_json::from_slice(bytes).map_err(|e| format!("malformed certificate: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extended_reals() {
        let v: Vec<Ext> = serde_json::from_str("[1, -2.5, \"inf\", \"-inf\", 1e-300]").unwrap();
        assert_eq!(v, [1.0, -2.5, f64::INFINITY, f64::NEG_INFINITY, 1e-300].map(Ext));
        for bad in ["null", "\"nan\"", "\"Inf\"", "1e999", "[1]", "true"] {
            assert!(serde_json::from_str::<Ext>(bad).is_err(), "{bad}");
        }
        let n: [Nullable; 2] = serde_json::from_str("[null, \"inf\"]").unwrap();
        assert_eq!(n, [Nullable(None), Nullable(Some(f64::INFINITY))]);
        // Shortest round-trip decimals parse to the same double.
        let x = 0.31246874999999996f64;
        assert_eq!(serde_json::from_str::<Ext>(&format!("{x:?}")).unwrap().0, x);
    }

    #[test]
    fn versions_and_garbage() {
        assert!(parse(b"").unwrap_err().contains("empty"));
        assert!(parse(b"  \n").unwrap_err().contains("empty"));
        assert!(parse(b"{\"format_version\": 2, \"x\": 1}").unwrap_err().contains("not supported"));
        assert!(parse(b"{\"format_version\": \"1\"}").unwrap_err().contains("not supported"));
        assert!(parse(b"{}").unwrap_err().contains("no format_version"));
        assert!(parse(b"{\"format_version\": 1, \"claims\": [").is_err());
        assert!(parse(b"[1, 2]").is_err());
        assert!(parse(&[0xff, 0xfe]).is_err());
        let deep = "[".repeat(100_000);
        assert!(parse(deep.as_bytes()).is_err());
    }
}
