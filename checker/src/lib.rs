//! impactcheck: the small independent checker of the prover's certificates
//! (`proofs/certificate-format.md`, `proofs/checker.md`).
//!
//! It trusts MPFR (through `rug`), serde_json's number parsing and its own code; it imports
//! nothing of the prover. At start-up it establishes, exactly, that the closed forms its leaf
//! rules evaluate agree with its own first-principles model of the juggler (`identities`);
//! then it re-derives every box of every tree from the root by the split rule and re-proves
//! every leaf of every certified tile with `PREC`-bit outward-rounded interval arithmetic.
//!
//! Exit codes of the binary: 0 every certificate is valid; 1 a certificate is rejected (or the
//! checker's own identities fail, so that nothing can be validated); 2 a file is unreadable,
//! malformed, too large or of an unknown format version, or the command line is wrong.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

/// `return Err(format!(…))` unless the condition holds.
macro_rules! ensure {
    ($ok:expr, $($msg:tt)+) => {
        if !$ok {
            return Err(format!($($msg)+));
        }
    };
}

mod claims;
mod format;
mod identities;
mod interval;
mod model;
mod num;
mod puck;
mod tree;

pub use format::{FORMAT_VERSION, MAX_BYTES};
pub use interval::PREC;
use std::ffi::OsString;
use std::fmt;
use std::io::Write;
use std::path::Path;
use std::time::Instant;

/// Why a certificate was not validated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// Read and understood, but some check failed (exit code 1).
    Rejected,
    /// Malformed, too large or of an unknown version (exit code 2).
    Malformed,
    /// The file could not be opened or read (exit code 2).
    Unreadable,
}

/// A failed check, with a message that says where.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Error {
    /// Rejected or malformed.
    pub kind: ErrorKind,
    /// One line: claim, tile, cover, tree path or box, and the inequality that failed.
    pub message: String,
}

impl Error {
    /// The binary's exit code for this error.
    pub fn exit_code(&self) -> i32 {
        match self.kind {
            ErrorKind::Rejected => 1,
            ErrorKind::Malformed | ErrorKind::Unreadable => 2,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let kind = match self.kind {
            ErrorKind::Rejected => "rejected",
            ErrorKind::Malformed => "malformed",
            ErrorKind::Unreadable => "unreadable",
        };
        write!(f, "{kind}: {}", self.message)
    }
}

fn rejected(message: String) -> Error {
    Error { kind: ErrorKind::Rejected, message }
}

fn malformed(message: String) -> Error {
    Error { kind: ErrorKind::Malformed, message }
}

/// Counts of what was checked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Leaves of certified tiles re-proved.
    pub proved: u64,
    /// Leaves decoded (all tiles).
    pub decoded: u64,
    /// Leaves proved only after local subdivision.
    pub refined: u64,
    /// Witnesses of failed tiles confirmed.
    pub witnesses: u64,
    /// Periodic orbits of refuted tiles confirmed.
    pub orbits: u64,
}

/// One claim of a valid certificate.
#[derive(Clone, Debug, PartialEq)]
pub struct ClaimSummary {
    /// Its name.
    pub name: String,
    /// Whether every tile is certified.
    pub certified: bool,
    /// The certified α ranges.
    pub alpha_certified: Vec<[f64; 2]>,
    /// The α ranges of failed tiles refuted by validated periodic orbits.
    pub refuted: Vec<[f64; 2]>,
    /// The periods of those orbits.
    pub periods: Vec<u32>,
    /// What a failed claim of a puck certificate still shows ("failed (refuted: …)").
    pub note: Option<String>,
}

impl ClaimSummary {
    /// "name certified", or "name failed (certified on …[; refuted on … by certified period-K
    /// orbits])".
    fn text(&self) -> String {
        if let Some(note) = &self.note {
            return format!("{} {note}", self.name);
        }
        if self.certified {
            return format!("{} certified", self.name);
        }
        let on = |r: &[[f64; 2]]| {
            let r: Vec<String> = r.iter().map(|[a, b]| format!("[{a}, {b}]")).collect();
            if r.is_empty() {
                "no α".into()
            } else {
                r.join(" ∪ ")
            }
        };
        let mut s = format!("{} failed (certified on {}", self.name, on(&self.alpha_certified));
        if !self.refuted.is_empty() {
            let k: Vec<String> = self.periods.iter().map(u32::to_string).collect();
            let refuted = on(&self.refuted);
            s += &format!("; refuted on {refuted} by certified period-{} orbits", k.join(", "));
        }
        s + ")"
    }
}

/// A valid certificate.
#[derive(Clone, Debug)]
pub struct Summary {
    /// The α range.
    pub alpha_range: [f64; 2],
    /// Its claims.
    pub claims: Vec<ClaimSummary>,
    /// What was checked.
    pub stats: Stats,
    /// Wall time of the check in seconds.
    pub seconds: f64,
    /// The task (α, x*, h) of a puck certificate.
    pub task: Option<[f64; 3]>,
    /// What a puck certificate's controllability claim re-proved over its parameter box.
    pub parameter_box: Option<String>,
}

impl Summary {
    /// The one-line report of a valid certificate `name`.
    pub fn line(&self, name: &str) -> String {
        let claims: Vec<String> = self.claims.iter().map(ClaimSummary::text).collect();
        let s = &self.stats;
        let refined = if s.refined > 0 {
            format!(", {} after local subdivision", s.refined)
        } else {
            String::new()
        };
        let range = match self.task {
            Some([a, x, h]) => {
                let over = self.parameter_box.as_ref().map_or(String::new(), |b| format!("; {b}"));
                format!("puck α = {a}, x* = {x}, h = {h}{over}")
            }
            None => format!("α ∈ [{}, {}]", self.alpha_range[0], self.alpha_range[1]),
        };
        format!(
            "{name}: valid: {}; {range}; {} boxes checked{refined} ({} leaves decoded, {} witnesses and {} periodic orbits confirmed) in {:.3} s; MPFR precision {PREC} bits",
            claims.join(", "),
            s.proved,
            s.decoded,
            s.witnesses,
            s.orbits,
            self.seconds
        )
    }
}

/// Checks the document in `bytes`.
pub fn check_bytes(bytes: &[u8]) -> Result<Summary, Error> {
    let start = Instant::now();
    identities::established().map_err(|e| rejected(format!("cannot validate anything: {e}")))?;
    if format::probe(bytes).map_err(malformed)?.as_deref() == Some("puck") {
        let c = puck::check(bytes).map_err(|(m, e)| if m { malformed(e) } else { rejected(e) })?;
        let claim = |(name, note): (String, Option<String>)| ClaimSummary {
            name,
            certified: note.is_none(),
            alpha_certified: if note.is_none() { vec![[c.task[0]; 2]] } else { Vec::new() },
            refuted: Vec::new(),
            periods: Vec::new(),
            note,
        };
        return Ok(Summary {
            alpha_range: [c.task[0]; 2],
            claims: c.claims.into_iter().map(claim).collect(),
            stats: Stats { proved: c.proved, decoded: c.proved, ..Stats::default() },
            seconds: start.elapsed().as_secs_f64(),
            task: Some(c.task),
            parameter_box: c.parameter_box,
        });
    }
    let cert = format::parse(bytes).map_err(malformed)?;
    let mut stats = Stats::default();
    let claims = check_certificate(&cert, &mut stats).map_err(rejected)?;
    Ok(Summary {
        alpha_range: cert.alpha_range,
        claims,
        stats,
        seconds: start.elapsed().as_secs_f64(),
        task: None,
        parameter_box: None,
    })
}

/// Checks the certificate file at `path` (at most `MAX_BYTES`).
pub fn check_file(path: &Path) -> Result<Summary, Error> {
    let start = Instant::now();
    let bytes = format::read_limited(path).map_err(|(io, e)| match io {
        true => Error { kind: ErrorKind::Unreadable, message: e },
        false => malformed(e),
    })?;
    let mut summary = check_bytes(&bytes)?;
    summary.seconds = start.elapsed().as_secs_f64();
    Ok(summary)
}

fn check_certificate(
    c: &format::Certificate,
    stats: &mut Stats,
) -> Result<Vec<ClaimSummary>, String> {
    let m = &c.model;
    let known = (m.name.as_str(), m.units.as_str(), m.gravity, m.table_speed, m.period);
    let model = ("relaxation-oscillator", "normalized", 1.0, 1.0, 2.0);
    ensure!(
        known == model,
        "model (name {:?}, units {:?}, gravity {}, table_speed {}, period {}): this checker knows \
         the relaxation-oscillator in normalized units (gravity 1, table_speed 1, period 2)",
        m.name,
        m.units,
        m.gravity,
        m.table_speed,
        m.period
    );
    let d = &c.display_units;
    let positive = |x: f64| x.is_finite() && x > 0.0;
    ensure!(
        positive(d.gravity) && positive(d.table_speed),
        "display_units gravity {} and table_speed {} must be positive",
        d.gravity,
        d.table_speed
    );
    let [lo, hi] = c.alpha_range;
    ensure!(
        0.0 <= lo && lo <= hi && hi < 1.0,
        "alpha_range [{lo:?}, {hi:?}] is not within 0 ≤ lo ≤ hi < 1"
    );
    ensure!(!c.claims.is_empty(), "no claims");
    let check = |claim: &format::Claim| {
        claims::check_claim(claim, c.alpha_range, stats)
            .map_err(|e| format!("claim {:?}: {e}", claim.name))
    };
    c.claims.iter().map(check).collect()
}

const USAGE: &str = "usage: impactcheck CERTIFICATE.json...

Re-validates certificates (format version 1: the relaxation oscillator and the puck juggler)
without trusting the prover: every tree is re-derived from its root, every leaf of every
certified tile is re-proved with MPFR interval arithmetic (128 bits, outward rounding), and
every listed counterexample and periodic orbit is re-checked. Prints one line per valid
certificate; stops at the first problem.

Exit codes: 0 all valid; 1 a certificate is rejected (the message names the claim, tile,
cover, tree path and inequality); 2 unreadable, malformed, too large (64 MiB), unknown format
version, or bad command line.";

/// The command line: checks each file in turn, writes one line per valid certificate to `out`
/// and the first problem to `err`, and returns the exit code.
pub fn run(
    args: impl IntoIterator<Item = OsString>,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> i32 {
    let args: Vec<OsString> = args.into_iter().collect();
    let mut files = Vec::new();
    let mut options_done = false;
    for a in &args {
        match a.to_str() {
            Some("-h" | "--help") if !options_done => {
                let _ = writeln!(out, "{USAGE}");
                return 0;
            }
            Some("--version") if !options_done => {
                let _ = writeln!(
                    out,
                    "impactcheck {} (format version {FORMAT_VERSION})",
                    env!("CARGO_PKG_VERSION")
                );
                return 0;
            }
            Some("--") if !options_done => options_done = true,
            Some(s) if s.starts_with('-') && !options_done => {
                let _ = writeln!(err, "impactcheck: unknown option {s}\n{USAGE}");
                return 2;
            }
            _ => files.push(a),
        }
    }
    if files.is_empty() {
        let _ = writeln!(err, "impactcheck: no certificate given\n{USAGE}");
        return 2;
    }
    if let Err(e) = identities::established() {
        let _ = writeln!(err, "impactcheck: cannot validate anything: {e}");
        return 1;
    }
    for f in files {
        let name = Path::new(f).display().to_string();
        match check_file(Path::new(f)) {
            Ok(s) => {
                let _ = writeln!(out, "{}", s.line(&name));
            }
            Err(e) => {
                let _ = writeln!(err, "{name}: {e}");
                return e.exit_code();
            }
        }
    }
    0
}
