//! `impactcert merge`: joins the partial certificates of a sharded run into the certificate of
//! the whole run.
//!
//! The parts must come from one request (the same model, hash, identities, parameters, claims
//! and budgets; shards 1/N … N/N, each once). A part's tile tree has an `s` leaf for each top
//! tile another shard proves (`tiling`); every top tile is taken from the one part that proved
//! it, and the claims' statuses and outcomes are recomputed — so the result is byte for byte the
//! certificate the unsharded run writes.

use super::common::{self, emit, Error};
use crate::cover::Boxd;
use crate::tiling::{split_dim, TOP_LEVELS};
use clap::Args;
use serde_json::{json, Value};
use std::path::PathBuf;

/// Arguments of `merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The partial certificates (`--shard I/N` runs of one request).
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// Directory the merged certificate is written to.
    #[arg(long, value_name = "DIR", default_value = ".")]
    pub out: PathBuf,
    /// Replace an existing certificate of a different request.
    #[arg(long)]
    pub force: bool,
}

fn number(v: &Value) -> Option<f64> {
    match v {
        Value::String(s) if s == "inf" => Some(f64::INFINITY),
        Value::String(s) if s == "-inf" => Some(f64::NEG_INFINITY),
        other => other.as_f64(),
    }
}

fn boxd(v: &Value) -> Option<Boxd> {
    let sides: Option<Vec<(f64, f64)>> = v
        .as_array()?
        .iter()
        .map(|s| Some((number(s.get(0)?)?, number(s.get(1)?)?)))
        .collect();
    Some(Boxd::new(&sides?))
}

/// The top tiles of a tile tree: the forced prefix (digits, in pre-order) and each top tile's
/// subtree code.
fn split_top(code: &str, root: &Boxd, min_width: f64) -> Option<(String, Vec<String>)> {
    fn subtree(bytes: &[u8], pos: &mut usize) -> Option<String> {
        let start = *pos;
        let mut need = 1;
        while need > 0 {
            let c = *bytes.get(*pos)?;
            *pos += 1;
            need += if c.is_ascii_digit() { 1 } else { -1 };
        }
        Some(String::from_utf8_lossy(&bytes[start..*pos]).into_owned())
    }
    fn walk(
        bytes: &[u8],
        pos: &mut usize,
        b: &Boxd,
        depth: u32,
        min_width: f64,
        prefix: &mut String,
        tops: &mut Vec<String>,
    ) -> Option<()> {
        if depth == TOP_LEVELS {
            tops.push(subtree(bytes, pos)?);
            return Some(());
        }
        match split_dim(b, min_width).and_then(|d| b.split(d).map(|s| (d, s))) {
            Some((d, (l, u))) => {
                let c = *bytes.get(*pos)?;
                if c != b'0' + d as u8 {
                    return None;
                }
                *pos += 1;
                prefix.push(c as char);
                walk(bytes, pos, &l, depth + 1, min_width, prefix, tops)?;
                walk(bytes, pos, &u, depth + 1, min_width, prefix, tops)
            }
            None => walk(bytes, pos, b, depth + 1, min_width, prefix, tops),
        }
    }
    let bytes = code.as_bytes();
    let (mut pos, mut prefix, mut tops) = (0, String::new(), Vec::new());
    walk(bytes, &mut pos, root, 0, min_width, &mut prefix, &mut tops)?;
    (pos == bytes.len()).then_some((prefix, tops))
}

/// Rebuilds a tree from its forced prefix and top subtrees (the inverse of `split_top`).
fn join_top(prefix: &str, tops: &[String], root: &Boxd, min_width: f64) -> String {
    fn walk(
        p: &mut std::str::Chars<'_>,
        tops: &mut std::slice::Iter<'_, String>,
        b: &Boxd,
        depth: u32,
        min_width: f64,
        out: &mut String,
    ) {
        if depth == TOP_LEVELS {
            out.push_str(tops.next().map(|s| s.as_str()).unwrap_or(""));
            return;
        }
        match split_dim(b, min_width).and_then(|d| b.split(d)) {
            Some((l, u)) => {
                out.extend(p.next());
                walk(p, tops, &l, depth + 1, min_width, out);
                walk(p, tops, &u, depth + 1, min_width, out);
            }
            None => walk(p, tops, b, depth + 1, min_width, out),
        }
    }
    let mut out = String::new();
    walk(
        &mut prefix.chars(),
        &mut tops.iter(),
        root,
        0,
        min_width,
        &mut out,
    );
    out
}

fn proved_leaves(code: &str) -> usize {
    code.bytes()
        .filter(|c| matches!(c, b'c' | b'r' | b'u'))
        .count()
}

/// Merges the parts (module doc).
pub fn merge(parts: &[Value]) -> Result<Value, String> {
    let first = parts.first().ok_or("no parts")?;
    let n = parts.len();
    let mut owner: Vec<Option<usize>> = vec![None; n];
    for (k, p) in parts.iter().enumerate() {
        for key in [
            "format",
            "format_version",
            "generator",
            "model",
            "model_hash",
            "identities",
        ] {
            if p[key] != first[key] {
                return Err(format!(
                    "part {} differs from the first in `{key}`: the parts are not of one request",
                    k + 1
                ));
            }
        }
        let mut req = p["request"].clone();
        let mut req0 = first["request"].clone();
        let shard = req["shard"].take();
        req0["shard"] = Value::Null;
        if req != req0 {
            return Err(format!(
                "part {} has a different request (parameters, claims or budgets)",
                k + 1
            ));
        }
        let (i, m) = match shard.as_array().map(|a| {
            (
                a.first().and_then(|x| x.as_u64()),
                a.get(1).and_then(|x| x.as_u64()),
            )
        }) {
            Some((Some(i), Some(m))) => (i as usize, m as usize),
            _ => {
                return Err(format!(
                    "part {} is not a partial certificate (it has no shard)",
                    k + 1
                ))
            }
        };
        if m != n {
            return Err(format!(
                "part {} is shard {i}/{m}, but {n} parts were given",
                k + 1
            ));
        }
        if i == 0 || i > n || owner[i - 1].is_some() {
            return Err(format!("shard {i}/{n} is missing or given twice"));
        }
        owner[i - 1] = Some(k);
    }
    let owner: Vec<usize> = owner
        .into_iter()
        .collect::<Option<_>>()
        .ok_or("a shard is missing")?;
    let min_width = first["request"]["budgets"]["min_tile_width"]
        .as_f64()
        .ok_or("no min_tile_width in the request")?;
    let mut out = first.clone();
    out["request"]["shard"] = Value::Null;
    let claims = first["claims"].as_array().ok_or("no claims")?;
    let mut merged_claims = Vec::new();
    let mut merged_notes = Vec::new();
    for (c, claim) in claims.iter().enumerate() {
        let root = boxd(&claim["tiles"]["root"]).ok_or("a tile root is malformed")?;
        let mut tops_of: Vec<(String, Vec<String>)> = Vec::new();
        for p in parts {
            let code = p["claims"][c]["tiles"]["tree"]
                .as_str()
                .ok_or("no tile tree")?;
            tops_of.push(
                split_top(code, &root, min_width)
                    .ok_or("a tile tree does not have the run's top tiles")?,
            );
        }
        let prefix = tops_of[0].0.clone();
        let count = tops_of[0].1.len();
        let mut tops = Vec::new();
        let mut records = Vec::new();
        let mut notes = Vec::new();
        let mut cursor = vec![0usize; n];
        for j in 0..count {
            let k = owner[j % n];
            for (kk, (_, t)) in tops_of.iter().enumerate() {
                let part_records = proved_leaves(&t[j]);
                if kk == k {
                    let recs = parts[kk]["claims"][c]["tiles"]["records"]
                        .as_array()
                        .ok_or("no records")?;
                    let ns = parts[kk]["informative"]["claims"][c]["tiles"]
                        .as_array()
                        .ok_or("no informative tiles")?;
                    records.extend(recs.iter().skip(cursor[kk]).take(part_records).cloned());
                    notes.extend(ns.iter().skip(cursor[kk]).take(part_records).cloned());
                } else if t[j] != "s" {
                    return Err(format!("top tile {} was proved by two shards", j + 1));
                }
                cursor[kk] += part_records;
            }
            tops.push(tops_of[k].1[j].clone());
        }
        let code = join_top(&prefix, &tops, &root, min_width);
        let leaves =
            crate::cover::decode(&root, &code).ok_or("the merged tile tree does not parse")?;
        let statuses: Vec<(Boxd, &'static str)> = leaves
            .into_iter()
            .map(|(b, l)| {
                (
                    b,
                    match l {
                        b'c' => "certified",
                        b'r' => "refuted",
                        _ => "undecided",
                    },
                )
            })
            .collect();
        let mut cl = claim.clone();
        cl["tiles"]["tree"] = json!(code);
        cl["tiles"]["records"] = Value::Array(records);
        cl["outcomes"] = crate::cert::outcomes_of(&statuses);
        cl["status"] = json!(crate::cert::status_of(statuses.iter().map(|(_, s)| *s)));
        merged_claims.push(cl);
        let mut note = first["informative"]["claims"][c].clone();
        note["tiles"] = Value::Array(notes);
        merged_notes.push(note);
    }
    out["claims"] = Value::Array(merged_claims);
    out["informative"]["claims"] = Value::Array(merged_notes);
    Ok(out)
}

/// Runs `merge`.
pub fn run(a: &MergeArgs) -> Result<i32, Error> {
    let parts = a
        .parts
        .iter()
        .map(|p| {
            let t = std::fs::read_to_string(p).map_err(|e| Error::io(p, e))?;
            serde_json::from_str::<Value>(&t)
                .map_err(|e| Error::input(format!("{}: not a certificate: {e}", p.display())))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let merged = merge(&parts).map_err(Error::input)?;
    let name = a.parts[0]
        .file_name()
        .and_then(|s| s.to_str())
        .and_then(|s| {
            s.split_once("_shard-")
                .map(|(base, _)| format!("{base}.json"))
        })
        .ok_or_else(|| Error::input("the parts' names do not end in _shard-I-of-N.json"))?;
    let specs: Vec<Value> = merged["claims"]
        .as_array()
        .map(|c| c.iter().map(|c| c["spec"].clone()).collect())
        .unwrap_or_default();
    let path = common::prepare_output(
        &a.out,
        &name,
        merged["model_hash"].as_str().unwrap_or(""),
        &merged["request"],
        &specs,
        None,
        a.force,
    )?;
    let text = serde_json::to_string(&merged).map_err(|e| Error::input(e.to_string()))?;
    crate::cert::write_atomic(&path, &text).map_err(|e| Error::io(&path, e))?;
    emit(&format!(
        "merged {} parts into {}\n",
        parts.len(),
        path.display()
    ));
    Ok(0)
}
