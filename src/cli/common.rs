//! What every command shares: the error type (one line each, exit code 2), budgets, parameter
//! boxes, the output file (checked writable before proving, never silently replacing the
//! certificate of a different request), the progress bar and writing to stdout.

use crate::claim::Limits;
use crate::cover::Boxd;
use crate::model::Model;
use crate::tiling::TileBudget;
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Duration;

/// An error that stops a command: one line on stderr, exit code 2, nothing written.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input.
    #[error("{0}")]
    Input(String),
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl Error {
    /// An input error.
    pub fn input(m: impl Into<String>) -> Self {
        Error::Input(m.into())
    }

    /// An I/O error on `path`.
    pub fn io(path: &Path, e: impl std::fmt::Display) -> Self {
        Error::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    }
}

/// Writes to stdout; a closed pipe (`| head`) is not an error and never a panic.
pub fn emit(s: &str) {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(s.as_bytes()).and_then(|()| out.flush());
}

/// Output format on stdout.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// A report for people.
    Text,
    /// One JSON document for programs.
    Json,
}

/// Budgets and run options shared by the proving commands.
#[derive(Debug, Args, Clone)]
pub struct RunArgs {
    /// Directory the certificate is written to (created if missing).
    #[arg(long, value_name = "DIR", default_value = ".")]
    pub out: PathBuf,
    /// Replace an existing certificate of a different request.
    #[arg(long)]
    pub force: bool,
    /// Prove without writing a certificate.
    #[arg(long)]
    pub no_certificate: bool,
    /// Worker threads (default: all cores); the output is the same for any value.
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Summary format on stdout.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// No progress bar on stderr.
    #[arg(long, short)]
    pub quiet: bool,
    /// Deepest box of a cover (splits from its root).
    #[arg(long, value_name = "D", default_value_t = Limits::DEFAULT.max_depth)]
    pub max_depth: u32,
    /// Most boxes in one cover; boxes still undecided there are reported as undecided.
    #[arg(long, value_name = "N", default_value_t = Limits::DEFAULT.max_boxes)]
    pub max_boxes: u64,
    /// Most parameter tiles per claim.
    #[arg(long, value_name = "N", default_value_t = TileBudget::DEFAULT.max_tiles)]
    pub max_tiles: usize,
    /// Most boxes over all tiles of a claim before tiles stop being split.
    #[arg(long, value_name = "N", default_value_t = TileBudget::DEFAULT.max_total_boxes)]
    pub max_total_boxes: u64,
    /// Tiles narrower than this along every parameter are not split again.
    #[arg(long, value_name = "W", default_value_t = TileBudget::DEFAULT.min_width)]
    pub min_tile_width: f64,
    /// Prove only shard I of N of the top parameter tiles and write a partial certificate
    /// (`impactcert merge` joins the N parts into the certificate of the whole run); with
    /// `puck --sweep`, every N-th cell, each into its complete certificate.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
}

impl RunArgs {
    /// The request of these settings for `params`, `claims` (none: all the model's) and a gain.
    pub fn request(
        &self,
        params: Boxd,
        claims: Vec<String>,
        gain: Option<Vec<Vec<f64>>>,
    ) -> Result<crate::run::Request, Error> {
        Ok(crate::run::Request {
            params,
            claims,
            limits: self.limits()?,
            tiles: self.tiles()?,
            gain,
            shard: self.shard()?,
        })
    }

    /// The cover limits.
    pub fn limits(&self) -> Result<Limits, Error> {
        if self.max_depth == 0 || self.max_depth > 200 {
            return Err(Error::input("--max-depth must be between 1 and 200"));
        }
        if self.max_boxes == 0 {
            return Err(Error::input("--max-boxes must be at least 1"));
        }
        Ok(Limits {
            max_depth: self.max_depth,
            max_boxes: self.max_boxes,
        })
    }

    /// The tiling limits.
    pub fn tiles(&self) -> Result<TileBudget, Error> {
        if self.max_tiles == 0 {
            return Err(Error::input("--max-tiles must be at least 1"));
        }
        if !(self.min_tile_width >= 0.0 && self.min_tile_width.is_finite()) {
            return Err(Error::input(
                "--min-tile-width must be a non-negative number",
            ));
        }
        Ok(TileBudget {
            max_tiles: self.max_tiles,
            max_total_boxes: self.max_total_boxes,
            min_width: self.min_tile_width,
        })
    }

    /// The shard (i, n), 1 ≤ i ≤ n.
    pub fn shard(&self) -> Result<Option<(usize, usize)>, Error> {
        let Some(s) = &self.shard else {
            return Ok(None);
        };
        let parsed = s.split_once('/').and_then(|(i, n)| {
            Some((
                i.trim().parse::<usize>().ok()?,
                n.trim().parse::<usize>().ok()?,
            ))
        });
        match parsed {
            Some((i, n)) if 1 <= i && i <= n => Ok(Some((i, n))),
            _ => Err(Error::input(format!(
                "--shard '{s}': expected I/N with 1 ≤ I ≤ N"
            ))),
        }
    }

    /// The number of worker threads (0: all cores); --jobs 0 is an input error.
    pub fn threads(&self) -> Result<usize, Error> {
        match self.jobs {
            Some(0) => Err(Error::input("--jobs must be at least 1")),
            jobs => Ok(jobs.unwrap_or(0)),
        }
    }

    /// The thread pool.
    pub fn pool(&self) -> Result<rayon::ThreadPool, Error> {
        rayon::ThreadPoolBuilder::new()
            .num_threads(self.threads()?)
            .build()
            .map_err(|e| Error::input(format!("--jobs: {e}")))
    }
}

/// A `--claims` list: comma-separated names (none given: every claim of the model).
pub fn claim_list(list: Option<&str>) -> Vec<String> {
    list.map(|c| {
        c.split(',')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect()
    })
    .unwrap_or_default()
}

/// A decimal parameter value read exactly and rounded to binary64 in direction `down`.
pub fn number(s: &str, down: bool, what: &str) -> Result<f64, Error> {
    match crate::model::file::bound(s, what) {
        Ok(b) => {
            let x = b.to_f64(down);
            if x.is_finite() {
                Ok(x)
            } else {
                Err(Error::input(format!(
                    "{what}: '{s}' is not a finite number"
                )))
            }
        }
        Err(_) => Err(Error::input(format!("{what}: '{s}' is not a number"))),
    }
}

/// "LO,HI" or "X" as an interval, rounded outward so that it contains the decimals given.
pub fn interval(s: &str, what: &str) -> Result<(f64, f64), Error> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let (lo, hi) = match parts.as_slice() {
        [x] => (number(x, true, what)?, number(x, false, what)?),
        [a, b] => (number(a, true, what)?, number(b, false, what)?),
        _ => {
            return Err(Error::input(format!(
                "{what}: expected LO,HI or a single value, got '{s}'"
            )))
        }
    };
    if lo > hi {
        return Err(Error::input(format!(
            "{what}: LO must not exceed HI in '{s}'"
        )));
    }
    Ok((lo, hi))
}

/// The parameter box of a model from `NAME=LO,HI` settings (every parameter given once), each
/// checked against its admissible range.
pub fn parameter_box(model: &Model, settings: &[(String, (f64, f64))]) -> Result<Boxd, Error> {
    let mut sides = Vec::new();
    for p in &model.parameters {
        let given: Vec<&(String, (f64, f64))> =
            settings.iter().filter(|(n, _)| *n == p.var.name).collect();
        let (lo, hi) = match given.as_slice() {
            [(_, r)] => *r,
            [] => {
                return Err(Error::input(format!(
                    "give --param {}=LO,HI (the model's parameter: {})",
                    p.var.name, p.var.doc
                )))
            }
            _ => {
                return Err(Error::input(format!(
                    "--param {} is given twice",
                    p.var.name
                )))
            }
        };
        let (rlo, rhi) = (p.lo.to_f64(false), p.hi.to_f64(true));
        let below = lo < rlo || (p.lo_open && lo <= rlo);
        let above = hi > rhi || (p.hi_open && hi >= rhi);
        if below || above {
            return Err(Error::input(format!(
                "{} = [{lo}, {hi}] is outside its admissible range {}{}, {}{}",
                p.var.name,
                if p.lo_open { "(" } else { "[" },
                p.lo,
                p.hi,
                if p.hi_open { ")" } else { "]" }
            )));
        }
        sides.push((lo, hi));
    }
    for (n, _) in settings {
        if model.parameter_index(n).is_none() {
            return Err(Error::input(format!(
                "the model has no parameter '{n}' (it has: {})",
                model
                    .parameters
                    .iter()
                    .map(|p| p.var.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
    }
    Ok(Boxd::new(&sides))
}

/// Checks that `dir/name` can be written, before anything is proved: the directory is created
/// (or exists), a probe file can be written there, and an existing certificate there is of the
/// same request (model hash, request, every claim's spec — a claim's bound, say — and the
/// feedback gain its tiles carry), unless `force`.
pub fn prepare_output(
    dir: &Path,
    name: &str,
    model_hash: &str,
    request: &serde_json::Value,
    specs: &[serde_json::Value],
    gain: Option<&Vec<Vec<f64>>>,
    force: bool,
) -> Result<PathBuf, Error> {
    if dir.exists() && !dir.is_dir() {
        return Err(Error::input(format!(
            "--out {}: not a directory",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let probe = dir.join(format!(".{name}.probe"));
    std::fs::write(&probe, b"").map_err(|e| Error::io(dir, format!("cannot write here: {e}")))?;
    let _ = std::fs::remove_file(&probe);
    let path = dir.join(name);
    if path.exists() && !force {
        let same = std::fs::read_to_string(&path)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .is_some_and(|v| {
                let theirs = v["claims"].as_array().map(|c| c.iter().map(|c| &c["spec"]));
                v["model_hash"] == model_hash
                    && v["request"] == *request
                    && theirs.is_some_and(|t| t.eq(specs.iter()))
                    && gain.is_none_or(|g| {
                        let g = serde_json::json!(g);
                        gains(&v["claims"]).into_iter().all(|x| *x == g)
                    })
            });
        if !same {
            return Err(Error::input(format!(
                "{} exists and is the certificate of a different request (use --force to replace it, or another --out)",
                path.display()
            )));
        }
    }
    Ok(path)
}

/// Every `gain` a certificate's tile data carry (a closed-loop claim's, or the one of the
/// contraction claim it is about).
fn gains(v: &serde_json::Value) -> Vec<&serde_json::Value> {
    match v {
        serde_json::Value::Object(m) => m
            .iter()
            .flat_map(|(k, x)| if k == "gain" { vec![x] } else { gains(x) })
            .collect(),
        serde_json::Value::Array(a) => a.iter().flat_map(gains).collect(),
        _ => Vec::new(),
    }
}

/// A file-name-safe rendering of an end of a proved range: the shortest decimal that rounds
/// (down for a lower end, up for an upper end) to it, so that `--param a=0,0.3333` is named
/// `0.3333` and not by the double just above it.
pub fn name_number(x: f64, down: bool) -> String {
    let s = (1..=17)
        .map(|k| format!("{:.*e}", k - 1, x))
        .map(|e| {
            let v: f64 = e.parse().unwrap_or(f64::NAN);
            format!("{v}")
        })
        .find(|d| number(d, down, "").ok() == Some(x))
        .unwrap_or_else(|| format!("{x}"));
    s.replace('-', "m")
}

/// A progress bar on stderr (only when stderr is a terminal and not `quiet`): the claim, the
/// share of the parameter box settled, tiles and boxes, and an estimate of the time left,
/// redrawn several times a second.
pub struct Progress {
    bar: ProgressBar,
    state: Mutex<(String, f64)>,
}

impl Progress {
    /// A bar for `claims` claims.
    pub fn new(claims: usize, quiet: bool) -> Self {
        let target = if quiet {
            ProgressDrawTarget::hidden()
        } else {
            ProgressDrawTarget::stderr_with_hz(8)
        };
        let bar = ProgressBar::with_draw_target(Some((claims.max(1) * 1000) as u64), target);
        bar.set_style(
            ProgressStyle::with_template("{msg} [{bar:30}] {percent}% {elapsed} (eta {eta})")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.enable_steady_tick(Duration::from_millis(200));
        Progress {
            bar,
            state: Mutex::new((String::new(), 0.0)),
        }
    }

    /// Reports claim `index`'s progress: tiles settled, boxes, and the settled share.
    pub fn update(&self, index: usize, claim: &str, tiles: usize, boxes: u64, share: f64) {
        if let Ok(mut s) = self.state.lock() {
            *s = (claim.to_string(), share);
        }
        self.bar.set_message(format!(
            "{claim}: {tiles} tile{}, {boxes} box{}",
            if tiles == 1 { "" } else { "s" },
            if boxes == 1 { "" } else { "es" }
        ));
        self.bar
            .set_position((index as f64 * 1000.0 + share.clamp(0.0, 1.0) * 1000.0) as u64);
    }

    /// Clears the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
