//! The certificate, format 3 (`proofs/certificate-format.md`): the model in canonical form with
//! its hash, the request, the identities proved, and per claim its tiling with every tile's
//! status and proof. Written atomically (a temporary file renamed into place).
//!
//! A certified tile records its covers and data; a refuted one its refutation (at most
//! [`MAX_WITNESSES`] witness points, or a tile-level proof) and its data, no covers; an
//! undecided one claims nothing and records nothing. So a certificate's size is that of its
//! certified covers and of one short record per tile, and every certificate the prover writes
//! stays checkable. The listings are bounded per tile and per top tile ([`PER_TOP_TILE`], the
//! unit of `--shard`, so that a sharded run lists exactly what the whole run does): a refuted
//! tile keeps its first witness and further ones (at most [`MAX_WITNESSES`] in all) while the
//! allowance lasts; the informative part lists at most [`MAX_UNDECIDED`] undecided boxes per
//! tile with their reasons, the reasons of undecided tiles, and the partial covers of tiles
//! that are not certified (for `inspect --plot`), each while the allowance lasts.

use crate::claim::{Claim, Status};
use crate::cover::{number, Boxd};
use crate::model::{canonical, Model};
use crate::tiling::Tiling;
use serde_json::{json, Value};

/// Witnesses kept per tile.
pub const MAX_WITNESSES: usize = 16;
/// Undecided boxes listed per tile.
pub const MAX_UNDECIDED: usize = 64;
/// The longest partial cover (tree code characters over a tile's covers) a tile that is not
/// certified keeps.
pub const MAX_PARTIAL_COVER: usize = 1 << 15;

/// What is left of a claim's listings.
#[derive(Clone, Copy, Debug)]
pub struct Allowance {
    /// Witnesses beyond each refuted tile's first.
    pub witnesses: usize,
    /// Undecided boxes listed (informative).
    pub undecided: usize,
    /// Reasons of undecided tiles (informative).
    pub reasons: usize,
    /// Bytes of partial covers (informative).
    pub partial_bytes: usize,
}

/// The listings of a top tile (a claim has at most 16): with 65,536 undecided tiles (the
/// default `--max-tiles`) a certificate stays near 10 MB.
pub const PER_TOP_TILE: Allowance = Allowance {
    witnesses: 256,
    undecided: 256,
    reasons: 256,
    partial_bytes: 1 << 16,
};

/// The status word.
pub fn status_word(s: &Status) -> &'static str {
    match s {
        Status::Certified => "certified",
        Status::Refuted => "refuted",
        Status::Undecided(_) => "undecided",
    }
}

/// A claim's overall status from its tiles': refuted if some tile is, else undecided if some
/// tile is, else certified.
pub fn status_of<'a>(tiles: impl Iterator<Item = &'a str>) -> &'static str {
    let all: Vec<&str> = tiles.collect();
    if all.contains(&"refuted") {
        "refuted"
    } else if all.contains(&"undecided") {
        "undecided"
    } else {
        "certified"
    }
}

/// A claim's overall status.
pub fn claim_status(t: &Tiling) -> &'static str {
    status_of(t.tiles.iter().map(|x| status_word(&x.outcome.status)))
}

/// The tiles of each status.
pub fn outcomes(t: &Tiling) -> Value {
    let list: Vec<(Boxd, &'static str)> = t
        .tiles
        .iter()
        .map(|x| (x.bx.clone(), status_word(&x.outcome.status)))
        .collect();
    outcomes_of(&list)
}

/// The tiles of each status, in tree order, each merged into the last box of its own status
/// when the two differ only in the first parameter and touch there (the rule `impactcheck`
/// re-derives; tiles of other statuses in between do not prevent it).
pub fn outcomes_of(tiles: &[(Boxd, &'static str)]) -> Value {
    let mut out = json!({"certified": [], "refuted": [], "undecided": []});
    let mut lists: [(&str, Vec<Boxd>); 3] = [
        ("certified", Vec::new()),
        ("refuted", Vec::new()),
        ("undecided", Vec::new()),
    ];
    for (bx, s) in tiles {
        let Some((_, list)) = lists.iter_mut().find(|(name, _)| name == s) else {
            continue;
        };
        if let Some(last) = list.last_mut() {
            let same_rest =
                (1..last.dims()).all(|d| last.lo[d] == bx.lo[d] && last.hi[d] == bx.hi[d]);
            if same_rest && last.hi[0] == bx.lo[0] {
                last.hi[0] = bx.hi[0];
                continue;
            }
        }
        list.push(bx.clone());
    }
    for (s, list) in lists {
        out[s] = Value::Array(list.iter().map(Boxd::to_json).collect());
    }
    out
}

fn cover_json(c: &crate::claim::CoverRecord) -> Value {
    json!({
        "place": c.place,
        "root": c.tree.root.as_ref().map(|r| r.to_json()),
        "tree": c.tree.code,
        "ranks": c.ranks,
    })
}

/// Takes up to `n` from `left`.
fn take(left: &mut usize, n: usize) -> usize {
    let k = n.min(*left);
    *left -= k;
    k
}

/// A tile's record and its informative part, within what is `left` of the claim's allowance.
fn tile_json(tile: &crate::tiling::Tile, left: &mut Allowance) -> (Value, Value) {
    let o = &tile.outcome;
    let certified = matches!(o.status, Status::Certified);
    let open = o
        .covers
        .iter()
        .flat_map(|c| c.tree.open.iter().map(move |ol| (c, ol)));
    let mut witnesses: Vec<Value> = open
        .clone()
        .filter_map(|(c, ol)| {
            let mut w = ol.witness.clone()?;
            w["place"] = json!(c.place);
            Some(w)
        })
        .collect();
    let extra = witnesses.len().saturating_sub(1);
    witnesses.truncate(witnesses.len().min(1) + take(&mut left.witnesses, extra));
    let mut undecided: Vec<Value> = open
        .filter(|(_, ol)| ol.witness.is_none())
        .map(|(c, ol)| json!({"place": c.place, "path": ol.path, "box": ol.bx.to_json(), "reason": ol.reason}))
        .collect();
    undecided.truncate(take(&mut left.undecided, undecided.len()));
    let mut partial_covers = Value::Null;
    if !certified && o.covers.iter().any(|c| !c.tree.code.is_empty()) {
        let covers = Value::Array(o.covers.iter().map(cover_json).collect());
        let bytes = covers.to_string().len();
        if bytes <= left.partial_bytes {
            left.partial_bytes -= bytes;
            partial_covers = covers;
        }
    }
    let refutation = match (&o.refutation, witnesses.is_empty()) {
        (Some(r), _) => r.clone(),
        (None, false) => json!({"witnesses": witnesses}),
        (None, true) => Value::Null,
    };
    let reason = match &o.status {
        Status::Undecided(r) if take(&mut left.reasons, 1) == 1 => json!(r),
        _ => Value::Null,
    };
    let covers: Vec<Value> = if certified {
        o.covers.iter().map(cover_json).collect()
    } else {
        Vec::new()
    };
    // An undecided tile's data (an ellipsoid tried, say) is informative.
    let (data, tried) = match o.status {
        Status::Undecided(_) => (&None, &o.data),
        _ => (&o.data, &None),
    };
    (
        json!({
            "status": status_word(&o.status),
            "data": data,
            "covers": covers,
            "refutation": refutation,
        }),
        informative_tile(
            json!({"box": tile.bx.to_json(), "reason": reason, "undecided": undecided, "covers": partial_covers, "data": tried, "notes": o.notes}),
        ),
    )
}

/// A tile's informative entry without its empty keys (null, or no undecided box).
fn informative_tile(mut v: Value) -> Value {
    if let Value::Object(m) = &mut v {
        m.retain(|_, x| !x.is_null() && x.as_array().is_none_or(|a| !a.is_empty()));
    }
    v
}

/// A claim's record and its informative part.
pub fn claim_json(model: &Model, claim: &Claim, t: &Tiling) -> (Value, Value) {
    let mut left = (usize::MAX, PER_TOP_TILE);
    let (records, notes): (Vec<Value>, Vec<Value>) = t
        .tiles
        .iter()
        .map(|tile| {
            if tile.top != left.0 {
                left = (tile.top, PER_TOP_TILE);
            }
            tile_json(tile, &mut left.1)
        })
        .unzip();
    (
        json!({
            "name": claim.name,
            "kind": claim.spec.kind(),
            "spec": claim.spec_json(model),
            "statement": claim.statement(),
            "status": claim_status(t),
            "tiles": {"root": t.root.to_json(), "tree": t.code, "records": records},
            "outcomes": outcomes(t),
        }),
        json!({"name": claim.name, "tiles": notes}),
    )
}

/// The request part of a certificate.
pub fn request(
    params: &Boxd,
    claims: &[String],
    budgets: Value,
    shard: Option<(usize, usize)>,
) -> Value {
    json!({
        "parameters": (0..params.dims()).map(|d| json!([number(params.lo[d]), number(params.hi[d])])).collect::<Vec<_>>(),
        "claims": claims,
        "budgets": budgets,
        "shard": shard.map(|(i, n)| json!([i, n])),
    })
}

/// The whole certificate.
pub fn certificate(
    model: &Model,
    request: Value,
    identities: &[String],
    claims: Vec<Value>,
    informative: Value,
) -> Value {
    let m = canonical::model(model);
    json!({
        "format": "impactcert-certificate",
        "format_version": 3,
        "generator": concat!("impactcert ", env!("CARGO_PKG_VERSION")),
        "model_hash": canonical::hash(&m),
        "model": m,
        "request": request,
        "identities": identities,
        "claims": claims,
        "informative": informative,
    })
}

/// Writes `text` to `path` atomically.
pub fn write_atomic(path: &std::path::Path, text: &str) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    std::fs::create_dir_all(dir)?;
    let tmp = dir.join(format!(
        ".{}.tmp",
        path.file_name()
            .and_then(|s| s.to_str())
            .unwrap_or("certificate")
    ));
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)
}
