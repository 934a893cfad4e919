//! impactcheck (format 3): the small independent checker of impactcert certificates
//! (`proofs/certificate-format.md`, `proofs/model-format.md`). A certificate carries its model;
//! the checker reads it with its own strict reader, checks its hash, derives and proves every
//! identity exactly, re-derives every tree from its root by the split rule and every status
//! from the leaf rules with 128-bit outward-rounded MPFR interval arithmetic. It trusts MPFR,
//! serde_json's parsing and its own code, and hard-codes no system.
//!
//! Exit codes: 0 every certificate valid; 1 some certificate rejected; 2 some file unreadable
//! or malformed (not JSON, wrong format or version, schema violations) or a bad command line;
//! 4 (with `--require-certified`) all valid but some claim not certified.

#![forbid(unsafe_code)]

/// `return Err(format!(…))` unless the condition holds.
macro_rules! ensure {
    ($ok:expr, $($m:tt)+) => {
        if !$ok {
            return Err(format!($($m)+));
        }
    };
}

pub mod claims;
pub mod eval;
pub mod fixed;
pub mod identity;
pub mod json;
pub mod linalg;
pub mod model;
pub mod num;
pub mod tree;

use model::Model;
type R<T> = Result<T, String>;
use serde_json::json;
use std::io::Write;

/// How a file ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    Valid,
    Rejected,
    Malformed,
    Unreadable,
}

/// What the checker found in one file: its verdict and message, the model (printed back, when
/// it could be read) and the claims of a valid certificate.
#[derive(Clone, Debug)]
pub struct Checked {
    pub verdict: Verdict,
    pub message: String,
    pub model: Option<String>,
    pub claims: Vec<claims::Report>,
}

/// A failed check; the strict reader's errors ("schema: …") mark a malformed document.
fn fail(e: String, model: Option<String>) -> Checked {
    let verdict = if e.contains("schema: ") { Verdict::Malformed } else { Verdict::Rejected };
    Checked { verdict, message: e, model, claims: Vec::new() }
}

/// Checks a certificate document (a panic would be a checker bug: it rejects the file).
pub fn check_bytes(bytes: &[u8]) -> Checked {
    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| check_inner(bytes)));
    run.unwrap_or_else(|_| fail("internal error: this file could not be validated".into(), None))
}

/// `check_bytes` without its panic guard (for tests that must see panics).
pub fn check_inner(bytes: &[u8]) -> Checked {
    // The format and version first, so that another version is reported as such.
    #[derive(serde::Deserialize)]
    struct Version {
        format: Option<String>,
        format_version: Option<serde_json::Value>,
    }
    // A certificate is UTF-8 JSON everywhere, `informative` included (serde skips ignored
    // strings without validating them).
    let text = std::str::from_utf8(bytes).map_err(|e| format!("schema: not UTF-8: {e}"));
    let v = text.and_then(|t| serde_json::from_str::<Version>(t).map_err(|e| format!("schema: not JSON: {e}")));
    let ok = |v: &Version| v.format.as_deref() == Some("impactcert-certificate");
    let three = "schema: not an impactcert certificate of format version 3";
    let v = v.and_then(|v| if ok(&v) && v.format_version == Some(json!(3)) { Ok(()) } else { Err(three.into()) });
    let r = v.and_then(|_| serde_json::from_slice::<json::Cert>(bytes).map_err(|e| format!("schema: {e}")));
    let r = r.and_then(|c| Ok((Model::read(c.model.get())?, c)));
    match r.map(|(m, c)| (check(&m, &c), m.describe())) {
        Ok((Ok(claims), text)) => {
            Checked { verdict: Verdict::Valid, message: String::new(), model: Some(text), claims }
        }
        Ok((Err(e), text)) => fail(e, Some(text)),
        Err(e) => fail(e, None),
    }
}

/// The model's hash, the request, the identities and every claim.
fn check(m: &Model, c: &json::Cert) -> R<Vec<claims::Report>> {
    let v: serde_json::Value = serde_json::from_str(c.model.get()).map_err(|e| e.to_string())?;
    let mut canon = String::new();
    json::canonical(&v, &mut canon);
    let mine = format!("sha256:{}", json::sha256(canon.as_bytes()));
    ensure!(c.model_hash == mine, "model_hash {} is not the model's {mine}", c.model_hash);
    let params = &c.request.parameters.0;
    ensure!(params.len() == m.params.len(), "schema: request.parameters: one side per parameter");
    for (s, p) in params.iter().zip(&m.params) {
        let ok = p.range[0].admits(s[0], p.open[0], true) && p.range[1].admits(s[1], p.open[1], false);
        ensure!(ok, "request: parameter {} on {:?} is not within its range", p.name, s);
    }
    ensure!(c.request.shard.is_none_or(|(i, n)| 1 <= i && i <= n), "schema: request.shard: not 1 <= I <= N");
    let names: Vec<&String> = c.claims.iter().map(|c| &c.name).collect();
    ensure!(names.iter().copied().eq(&c.request.claims), "the claims are not the request's");
    ensure!(model::unique(names.iter().copied()), "claims share a name");
    ensure!(names.iter().all(|n| !n.contains(':')), "schema: a claim name contains ':'");
    // The model's identities, then each claim's in a block of its own, and no others: every
    // identity a certificate states is re-proved here.
    let list = eval::model_identities(m).map_err(|e| format!("the model is refused: {e}"))?;
    let (ids, k) = (&c.identities, list.len().min(c.identities.len()));
    let i = ids.iter().zip(&list).position(|(a, b)| a != b).unwrap_or(k);
    ensure!(i == list.len(), "identity {i} is {:?}, not the checker's {:?}", ids.get(i), list.get(i));
    let mut claims = Vec::new();
    let mut rest: Vec<&String> = ids[k..].iter().collect();
    for j in &c.claims {
        let c = claims::read(m, j, &c.claims).map_err(|e| format!("claim {}: {e}", j.name))?;
        let mine = c.identities().map_err(|e| format!("claim {}: {e}", c.name))?;
        let pre = format!("claim {}: ", c.name);
        let theirs: Vec<&String> = rest.iter().copied().filter(|s| s.starts_with(&pre)).collect();
        ensure!(
            theirs.iter().copied().eq(&mine),
            "claim {}: the identity list {theirs:?} is not the checker's {mine:?}",
            c.name
        );
        rest.retain(|s| !s.starts_with(&pre));
        claims.push(c);
    }
    ensure!(rest.is_empty(), "identity {:?} is of no claim in this certificate", rest.first());
    let partial = c.request.shard.is_some();
    let check = |c: &mut claims::Claim| c.check(params, partial).map_err(|e| format!("claim {}: {e}", c.name));
    claims.iter_mut().map(check).collect()
}

/// Checks the certificate file at `path` (at most 256 MiB).
pub fn check_file(path: &std::path::Path) -> Checked {
    use std::io::Read;
    let (mut bytes, limit) = (Vec::new(), 256 << 20);
    match std::fs::File::open(path).and_then(|f| f.take(limit + 1).read_to_end(&mut bytes)) {
        Err(e) => Checked { verdict: Verdict::Unreadable, message: e.to_string(), model: None, claims: vec![] },
        Ok(n) if n as u64 > limit => fail("schema: larger than 256 MiB".into(), None),
        Ok(_) => check_bytes(&bytes),
    }
}

const VERDICTS: [&str; 4] = ["valid", "rejected", "malformed", "unreadable"];

/// The union of boxes with every two that share a face along one side (equal elsewhere) joined.
fn joined(v: &[tree::Bx]) -> Vec<tree::Bx> {
    let mut v = v.to_vec();
    let meet = |a: &tree::Bx, b: &tree::Bx| {
        let differ: Vec<usize> = (0..a.len()).filter(|&d| a[d] != b[d]).collect();
        matches!(differ[..], [d] if a[d][1] == b[d][0] || b[d][1] == a[d][0]).then(|| differ[0])
    };
    while let Some((i, j, d)) =
        (0..v.len()).find_map(|i| (i + 1..v.len()).find_map(|j| meet(&v[i], &v[j]).map(|d| (i, j, d))))
    {
        let b = v.remove(j);
        v[i][d] = [v[i][d][0].min(b[d][0]), v[i][d][1].max(b[d][1])];
    }
    v
}

fn boxes(v: &[tree::Bx]) -> String {
    let s: Vec<String> = joined(v).iter().map(|b| tree::show(b)).collect();
    if s.is_empty() {
        "none".into()
    } else {
        s.join(" ∪ ")
    }
}

/// The text report of one file.
pub fn text(file: &str, c: &Checked) -> String {
    let mut s = format!("{file}: {}", VERDICTS[c.verdict as usize]);
    if c.verdict != Verdict::Valid {
        return format!("{s}: {}\n", c.message);
    }
    s += "\n  the model this certificate is about (as the checker read it):\n";
    c.model.iter().flat_map(|m| m.lines()).for_each(|l| s += &format!("    {l}\n"));
    for r in &c.claims {
        let [a, b, u] = &r.outcomes;
        s += &format!("  claim {} ({}): {}; certified on {}", r.name, r.kind, r.status, boxes(a));
        s += &format!("; refuted on {}; undecided on {}", boxes(b), boxes(u));
        s += &if r.figures.is_empty() { "\n".into() } else { format!("; {}\n", r.figures.join(", ")) };
    }
    s
}

/// The JSON record of one file (one line).
pub fn record(file: &str, c: &Checked) -> String {
    let end = |x: f64| if x.is_finite() { json!(x) } else { json!(if x > 0.0 { "inf" } else { "-inf" }) };
    let bx = |v: &[tree::Bx]| joined(v).iter().map(|b| b.iter().map(|s| [end(s[0]), end(s[1])]).collect()).collect();
    let claim = |r: &claims::Report| {
        let o: Vec<Vec<Vec<[serde_json::Value; 2]>>> = r.outcomes.iter().map(|v| bx(v)).collect();
        let o = json!({"certified": o[0], "refuted": o[1], "undecided": o[2]});
        json!({"name": r.name, "kind": r.kind, "status": r.status, "outcomes": o, "figures": r.figures})
    };
    let claims: Vec<_> = c.claims.iter().map(claim).collect();
    let v = VERDICTS[c.verdict as usize];
    format!("{}\n", json!({"file": file, "verdict": v, "message": c.message, "claims": claims}))
}

/// The command line; returns the exit code. Write errors (a closed pipe) are ignored.
pub fn run(args: impl IntoIterator<Item = std::ffi::OsString>, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let (mut json, mut require, mut files, mut done) = (false, false, Vec::new(), false);
    let help = include_str!("../help.txt");
    let mut usage = |m: &str| writeln!(err, "impactcheck: {m}\n\n{help}").map_or(2, |_| 2);
    let mut args = args.into_iter();
    while let Some(a) = args.next() {
        match a.to_str().filter(|_| !done) {
            Some("-h" | "--help") => return writeln!(out, "{help}").map_or(0, |_| 0),
            Some("--require-certified") => require = true,
            Some("--format") => match args.next().as_ref().and_then(|f| f.to_str()) {
                Some(f @ ("text" | "json")) => json = f == "json",
                _ => return usage("--format takes text or json"),
            },
            Some("--") => done = true,
            Some(s) if s.starts_with('-') => return usage(&format!("unknown option {s}")),
            _ => files.push(a),
        }
    }
    if files.is_empty() {
        return usage("no certificate given");
    }
    std::panic::set_hook(Box::new(|_| {}));
    let (mut worst, mut uncertified) = (0, false);
    for f in files {
        let (name, c) = (std::path::Path::new(&f).display().to_string(), check_file(f.as_ref()));
        let report = if json { record(&name, &c) } else { text(&name, &c) };
        let _ = out.write_all(report.as_bytes()).and_then(|_| out.flush());
        uncertified |= c.claims.iter().any(|r| r.status != "certified");
        worst = worst.max([0, 1, 2, 2][c.verdict as usize]);
    }
    if worst == 0 && require && uncertified {
        4
    } else {
        worst
    }
}
