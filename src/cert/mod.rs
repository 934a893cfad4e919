//! The certificate, format 2 (`proofs/certificate-format.md`): the model in canonical form with
//! its hash, the request, the identities proved, and per claim its tiling with every tile's
//! covers, data and refutation. Written atomically (a temporary file renamed into place).
//!
//! Listings are bounded so that every certificate stays checkable: at most
//! [`MAX_WITNESSES`] witnesses per tile (further refuted leaves are written as undecided — the
//! tile is refuted by the ones kept) and at most [`MAX_UNDECIDED`] undecided boxes per tile in
//! the informative reasons.

use crate::claim::{Claim, Status};
use crate::cover::{leaf, number, Boxd};
use crate::model::{canonical, Model};
use crate::tiling::Tiling;
use serde_json::{json, Value};

/// Witnesses kept per tile.
pub const MAX_WITNESSES: usize = 16;
/// Undecided boxes listed per tile.
pub const MAX_UNDECIDED: usize = 64;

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

fn tile_json(tile: &crate::tiling::Tile) -> (Value, Value) {
    let o = &tile.outcome;
    let mut witnesses = Vec::new();
    let mut undecided = Vec::new();
    let covers: Vec<Value> = o
        .covers
        .iter()
        .map(|c| {
            let mut code: Vec<u8> = c.tree.code.clone().into_bytes();
            // Refuted leaves beyond the kept witnesses become undecided.
            let mut refuted_seen = 0;
            let mut open = c.tree.open.iter();
            for ch in code.iter_mut() {
                if *ch == leaf::REFUTED || *ch == leaf::UNDECIDED {
                    let Some(ol) = open.next() else { continue };
                    if *ch == leaf::REFUTED {
                        if refuted_seen < MAX_WITNESSES {
                            if let Some(w) = &ol.witness {
                                let mut w = w.clone();
                                w["place"] = json!(c.place);
                                w["path"] = json!(ol.path);
                                witnesses.push(w);
                            }
                        } else {
                            *ch = leaf::UNDECIDED;
                        }
                        refuted_seen += 1;
                    }
                    if *ch == leaf::UNDECIDED && undecided.len() < MAX_UNDECIDED {
                        undecided.push(json!({"place": c.place, "path": ol.path, "box": ol.bx.to_json(), "reason": ol.reason}));
                    }
                }
            }
            json!({
                "place": c.place,
                "root": c.tree.root.as_ref().map(|r| r.to_json()),
                "tree": String::from_utf8(code).unwrap_or_default(),
                "ranks": c.ranks,
            })
        })
        .collect();
    let refutation = match (&o.refutation, witnesses.is_empty()) {
        (Some(r), _) => r.clone(),
        (None, false) => json!({"witnesses": witnesses}),
        (None, true) => Value::Null,
    };
    let reason = match &o.status {
        Status::Undecided(r) => json!(r),
        _ => Value::Null,
    };
    (
        json!({
            "status": status_word(&o.status),
            "data": o.data,
            "covers": covers,
            "refutation": refutation,
        }),
        json!({"box": tile.bx.to_json(), "reason": reason, "undecided": undecided, "notes": o.notes}),
    )
}

/// A claim's record and its informative part.
pub fn claim_json(model: &Model, claim: &Claim, t: &Tiling) -> (Value, Value) {
    let (records, notes): (Vec<Value>, Vec<Value>) = t.tiles.iter().map(tile_json).unzip();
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
        "format_version": 2,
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
