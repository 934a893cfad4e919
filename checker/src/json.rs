//! The certificate's schema as strict serde records (`certificate-format.md`): unknown and
//! duplicate keys are errors everywhere outside `informative`; boxes are lists of closed sides
//! whose ends are numbers or `"inf"`/`"-inf"`. Also the canonical text of a JSON value (compact,
//! keys sorted, serde_json's escaping) and its SHA-256, which names the model a certificate is
//! about.

use serde::de::IgnoredAny;
use serde::Deserialize;
use serde_json::value::RawValue;
use serde_json::Value;

/// A box: one closed side [lo, hi] per dimension.
pub type Bx = Vec<[f64; 2]>;

/// A box as read: each side lo ≤ hi, lo ≠ +∞, hi ≠ −∞.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(try_from = "Vec<[End; 2]>")]
pub struct B(pub Bx);

/// A box end: a number, `"inf"` or `"-inf"`.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(try_from = "serde_json::Value")]
pub struct End(pub f64);

impl TryFrom<Value> for End {
    type Error = String;
    fn try_from(v: Value) -> Result<End, String> {
        match v {
            Value::String(s) if s == "inf" || s == "-inf" => {
                Ok(End(if s == "inf" { f64::INFINITY } else { f64::NEG_INFINITY }))
            }
            v => v.as_f64().map(End).ok_or(format!("{v} is not a number, \"inf\" or \"-inf\"")),
        }
    }
}

impl TryFrom<Vec<[End; 2]>> for B {
    type Error = String;
    fn try_from(v: Vec<[End; 2]>) -> Result<B, String> {
        let ok = |s: &[End; 2]| s[0].0 <= s[1].0 && s[0].0 < f64::INFINITY && s[1].0 > f64::NEG_INFINITY;
        ensure!(v.iter().all(ok), "a box side that is not an interval");
        Ok(B(v.iter().map(|s| [s[0].0, s[1].0]).collect()))
    }
}

/// The whole document.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cert {
    pub format: String,
    pub format_version: i64,
    pub generator: String,
    pub model: Box<RawValue>,
    pub model_hash: String,
    pub request: Request,
    pub identities: Vec<String>,
    pub claims: Vec<Claim>,
    pub informative: Option<IgnoredAny>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Request {
    pub parameters: B,
    pub claims: Vec<String>,
    pub budgets: serde_json::Map<String, Value>,
    pub shard: Option<(u64, u64)>,
}

/// A claim: its kind's `spec` is read by the kind's own record.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Claim {
    pub name: String,
    pub kind: String,
    pub spec: Box<RawValue>,
    pub statement: String,
    pub status: String,
    pub tiles: Tiles,
    pub outcomes: Outcomes,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tiles {
    pub root: B,
    pub tree: String,
    pub records: Vec<Tile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Outcomes {
    pub certified: Vec<B>,
    pub refuted: Vec<B>,
    pub undecided: Vec<B>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tile {
    pub status: String,
    pub data: Option<Box<RawValue>>,
    pub covers: Vec<Cover>,
    pub refutation: Option<Refutation>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cover {
    pub place: String,
    pub root: B,
    pub tree: String,
    pub ranks: Option<String>,
}

/// A witness: a point of the set (in the coordinates of the place it names) and a parameter
/// value at which the claim fails.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Witness {
    pub place: String,
    pub point: Vec<f64>,
    pub parameters: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct At {
    pub parameters: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename_all = "lowercase")]
pub enum Refutation {
    /// One witness per `r` leaf of the tile's covers, in order.
    Witnesses(Vec<Witness>),
    /// A parameter value at which the bound B(p) of a decrease claim is not negative.
    Bound(At),
    /// A periodic orbit: a box holding a fixed point of the period's composite map.
    Orbit {
        #[serde(rename = "box")]
        bx: B,
        mid: Vec<f64>,
        inverse: Vec<Vec<f64>>,
    },
    /// `det(I - J) < 0` or `det(I + J) < 0`: an eigenvalue is real and beyond ±1.
    Spectrum(String),
    /// The components of f(x*, u*) − x* that are certainly nonzero on the tile.
    Residual(Vec<usize>),
}

/// Reads a raw sub-document (a spec, tile data) into its kind's record.
pub fn read<'a, T: Deserialize<'a>>(raw: &'a RawValue, what: &str) -> Result<T, String> {
    serde_json::from_str(raw.get()).map_err(|e| format!("schema: {what}: {e}"))
}

/// The canonical text: compact, object keys sorted, strings escaped as serde_json does.
pub fn canonical(v: &Value, out: &mut String) {
    let text = |s: &str| serde_json::to_string(s).unwrap_or_default();
    match v {
        Value::Array(a) => {
            out.push('[');
            a.iter().enumerate().for_each(|(i, x)| {
                out.push_str(if i > 0 { "," } else { "" });
                canonical(x, out)
            });
            out.push(']');
        }
        Value::Object(m) => {
            let mut keys: Vec<&String> = m.keys().collect();
            keys.sort();
            out.push('{');
            for (i, k) in keys.into_iter().enumerate() {
                out.push_str(&format!("{}{}:", if i > 0 { "," } else { "" }, text(k)));
                canonical(&m[k], out);
            }
            out.push('}');
        }
        v => out.push_str(&v.to_string()),
    }
}

/// The SHA-256 digest of `data` (FIPS 180-4), as lowercase hex.
pub fn sha256(data: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(data).iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
pub mod tests {
    use super::*;

    /// A box as JSON (infinite ends as strings).
    pub fn ends(b: &Bx) -> Value {
        let e = |x: f64| {
            if x.is_finite() {
                serde_json::json!(x)
            } else {
                serde_json::json!(if x > 0.0 { "inf" } else { "-inf" })
            }
        };
        Value::Array(b.iter().map(|s| serde_json::json!([e(s[0]), e(s[1])])).collect())
    }

    #[test]
    fn sha256_of_known_texts() {
        assert_eq!(sha256(b""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
        assert_eq!(sha256(b"abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
        let long = sha256(&[b'a'; 1000]);
        assert_eq!(long, "41edece42d63e8d9bf515a9ba6932e1c20cbc9f5a5d134645adb5db1b9737ea3");
        assert_eq!(sha256(&[0u8; 55]), "02779466cdec163811d078815c633f21901413081449002f24aa3e80f0b88ef7");
        assert_eq!(sha256(&[0u8; 56]), "d4817aa5497628e7c77e6b606107042bbba3130888c5f47a375e6179be789fbb");
    }

    #[test]
    fn strict_reading() {
        let b: B = serde_json::from_str(r#"[[0, 1], ["-inf", "inf"]]"#).unwrap();
        assert_eq!(b.0, vec![[0.0, 1.0], [f64::NEG_INFINITY, f64::INFINITY]]);
        for bad in ["[[1, 0]]", r#"[["inf", "inf"]]"#, r#"[[0, "Inf"]]"#, "[[0]]", "[[null, 1]]", "1e999"] {
            assert!(serde_json::from_str::<B>(bad).is_err(), "{bad}");
        }
        let u = r#"{"place": "state", "point": [0], "parameters": [], "extra": 1}"#;
        assert!(serde_json::from_str::<Witness>(u).err().unwrap().to_string().contains("unknown field"));
        let u = r#"{"place": "state", "point": [0], "parameters": [], "place": "U"}"#;
        assert!(serde_json::from_str::<Witness>(u).err().unwrap().to_string().contains("duplicate field"));
        for r in [r#"{"witnesses": []}"#, r#"{"bound": {"parameters": [1]}}"#, r#"{"spectrum": "det(I - J) < 0"}"#] {
            assert!(serde_json::from_str::<Refutation>(r).is_ok(), "{r}");
        }
        assert!(serde_json::from_str::<Refutation>(r#"{"witness": {"point": [], "parameters": []}}"#).is_err());
        let mut s = String::new();
        canonical(&serde_json::from_str(r#"{"b": [1, "\u00e9\n", 0.5], "a": null}"#).unwrap(), &mut s);
        assert_eq!(s, "{\"a\":null,\"b\":[1,\"\u{e9}\\n\",0.5]}");
    }
}
