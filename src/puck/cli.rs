//! `impactcert puck`: parse and check the request (nothing is computed or written if that
//! fails), run the analysis of one task point (or the sweep of the task plane), write the
//! certificate atomically and print a table or a JSON summary.

use super::analysis::{self, Analysis, Settings};
use super::containment::Plane;
use super::poles::{format_pole, parse_pole, Pole};
use super::task::{ParamBox, Task, UStar};
use crate::cli::Format;
use crate::error::Error;
use crate::prover::Progress;
use clap::{Args, ValueEnum};
use serde_json::json;
use std::fmt::Write;
use std::path::PathBuf;

/// Which fixing input the fixed-point claim certifies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum UStarArg {
    /// u* = (−2ż*/g, −(1 − α)ż*/(1 + α)) (derived in proofs/puck.md).
    Derived,
    /// The paper's printed u* = (−2/g, −(1 − α)ż*/(1 + α)), which is not a fixed point.
    Paper,
}

/// Arguments of `puck`.
///
/// Lengths are in any unit; --gravity gives g in that unit per unit time² (default 1). g scales
/// out (proofs/puck.md §2): every claim is proved in normalized units g = 1 with the same length
/// unit, and velocities/times are shown in them (multiply velocities by √g, divide times by √g).
#[derive(Debug, Args)]
pub struct PuckArgs {
    /// Restitution coefficient α, 0 < α < 1.
    #[arg(
        long,
        value_name = "A",
        default_value_t = 0.7,
        allow_negative_numbers = true
    )]
    pub alpha: f64,

    /// Abscissa x* > 0 of the impact point (distance from the bar's pivot along the impact
    /// line z = 0).
    #[arg(
        long,
        value_name = "X",
        default_value_t = 11.0,
        allow_negative_numbers = true
    )]
    pub x: f64,

    /// Apex height h > 0 of the vertical one-juggle above the impact point (ż*² = 2gh).
    #[arg(
        long,
        value_name = "H",
        default_value_t = 31.0,
        allow_negative_numbers = true
    )]
    pub apex: f64,

    /// The four closed-loop poles of A + B K_Λ, comma separated: real (0.3, at most twice) or
    /// complex conjugate pairs (0.3+0.2i,0.3-0.2i).
    #[arg(
        long,
        value_name = "L1,L2,L3,L4",
        default_value = "0.2,0.3,0.4,0.5",
        allow_hyphen_values = true
    )]
    pub poles: String,

    /// Gravity g in the length unit of the input per time unit² (default 1). g scales out
    /// (proofs/puck.md §2): every claim is proved in normalized units g = 1 with the same
    /// length unit; velocities and times are shown in them (times √g for velocities in your
    /// units, divided by √g for times).
    #[arg(
        long,
        value_name = "G",
        default_value_t = 1.0,
        allow_negative_numbers = true
    )]
    pub gravity: f64,

    /// The juggling plane XLO,XHI,ZLO,ZHI (length units). Default: [0, 2x*] × [−h/2, 3h/2].
    #[arg(long, value_name = "XLO,XHI,ZLO,ZHI", allow_hyphen_values = true)]
    pub plane: Option<String>,

    /// Range LO,HI of α for the controllability claim over a parameter box (with --x-range and
    /// --apex-range; a missing range is the point value).
    #[arg(long, value_name = "LO,HI", allow_hyphen_values = true)]
    pub alpha_range: Option<String>,

    /// Range LO,HI of x* for the controllability claim over a parameter box.
    #[arg(long, value_name = "LO,HI", allow_hyphen_values = true)]
    pub x_range: Option<String>,

    /// Range LO,HI of the apex height h for the controllability claim over a parameter box.
    #[arg(long, value_name = "LO,HI", allow_hyphen_values = true)]
    pub apex_range: Option<String>,

    /// Contraction factor λ < 1 that S_r must be proved to contract by.
    #[arg(
        long,
        value_name = "L",
        default_value_t = 0.99,
        allow_negative_numbers = true
    )]
    pub lambda: f64,

    /// Which u* the fixed-point claim certifies (the other claims always use the derived one).
    #[arg(long, value_enum, default_value_t = UStarArg::Derived)]
    pub u_star: UStarArg,

    /// Maximum number of boxes in the cover of S_r for one radius; undecided boxes beyond it
    /// make that radius fail, never dropped.
    #[arg(long, value_name = "N", default_value_t = 1 << 16)]
    pub max_boxes: u64,

    /// Maximum number of splits from the root of a cover to a leaf (at most 64).
    #[arg(long, value_name = "D", default_value_t = 60)]
    pub max_depth: u32,

    /// Bisection steps of log r after the certified radius is bracketed.
    #[arg(long, value_name = "N", default_value_t = 8)]
    pub bisection_steps: u32,

    /// Directory the certificate (and the sweep's table and plot) go to, created if missing.
    /// The certificate is puck_<α>_<x*>_<h>.json.
    #[arg(long, value_name = "DIR", default_value = ".")]
    pub out: PathBuf,

    /// Prove without writing a certificate.
    #[arg(long)]
    pub no_certificate: bool,

    /// Worker threads (default: all cores). The output is the same for any value.
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,

    /// Summary format on stdout.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,

    /// Map the task plane instead: certified ż half-width over a grid of (x*/h, α), for the
    /// --poles spectrum and for the best of a small search of spectra; writes
    /// puck_sweep.csv and puck_sweep.svg/.png into --out.
    #[arg(long)]
    pub sweep: bool,

    /// Grid values of x*/h for --sweep.
    #[arg(long, value_name = "LIST", default_value = "0.1,0.25,0.5,1,2")]
    pub sweep_ratios: String,

    /// Grid values of α for --sweep.
    #[arg(long, value_name = "LIST", default_value = "0.3,0.5,0.7,0.9")]
    pub sweep_alphas: String,
}

/// Parses `--poles`: four poles, real (`0.3`) or complex (`0.3+0.2i`, with its conjugate).
pub fn parse_poles(s: &str) -> Result<[Pole; 4], Error> {
    let v: Vec<Pole> = s
        .split(',')
        .map(|p| {
            let q = parse_pole(p).filter(|q| q[0].is_finite() && q[1].is_finite());
            q.ok_or_else(|| {
                Error::input(format!(
                    "--poles: '{}' is not a finite real or complex number (e.g. 0.3 or 0.3+0.2i)",
                    p.trim()
                ))
            })
        })
        .collect::<Result<_, _>>()?;
    let poles: [Pole; 4] = v.try_into().map_err(|v: Vec<Pole>| {
        Error::input(format!("--poles: expected 4 poles, got {}", v.len()))
    })?;
    for &p in &poles {
        if p[1] == 0.0 && poles.iter().filter(|&&q| q == p).count() > 2 {
            return Err(Error::input(format!(
                "--poles: {} is repeated more than twice (rank B = 2 allows at most two)",
                p[0]
            )));
        }
        if p[1] != 0.0
            && (poles.iter().filter(|&&q| q == p).count() != 1
                || poles.iter().filter(|&&q| q == [p[0], -p[1]]).count() != 1)
        {
            return Err(Error::input(format!(
                "--poles: {} must appear once, with its conjugate {}",
                format_pole(p),
                format_pole([p[0], -p[1]])
            )));
        }
    }
    Ok(poles)
}

/// Parses a comma-separated list of finite numbers.
pub fn parse_list(flag: &str, s: &str) -> Result<Vec<f64>, Error> {
    s.split(',')
        .map(|p| {
            let p = p.trim();
            let x: f64 = p.parse().map_err(|_| {
                Error::input(format!(
                    "{flag}: '{p}' is not a number (expected a comma-separated list)"
                ))
            })?;
            if x.is_finite() {
                Ok(x)
            } else {
                Err(Error::input(format!("{flag}: {p} is not a finite number")))
            }
        })
        .collect()
}

fn parse_range(flag: &str, s: &str) -> Result<[f64; 2], Error> {
    let v = parse_list(flag, s)?;
    match v[..] {
        [lo, hi] if lo <= hi => Ok([lo, hi]),
        [lo, hi] => Err(Error::input(format!(
            "{flag}: LO = {lo} is greater than HI = {hi}"
        ))),
        _ => Err(Error::input(format!("{flag}: expected LO,HI, got '{s}'"))),
    }
}

fn check_alpha(flag: &str, a: f64) -> Result<(), Error> {
    if a > 0.0 && a < 1.0 {
        Ok(())
    } else {
        Err(Error::input(format!(
            "{flag}: α must satisfy 0 < α < 1, got {a}"
        )))
    }
}

fn check_positive(flag: &str, x: f64) -> Result<(), Error> {
    if x > 0.0 && x.is_finite() {
        Ok(())
    } else {
        Err(Error::input(format!(
            "{flag} must be a positive number, got {x}"
        )))
    }
}

/// A checked request.
#[derive(Clone, Debug)]
pub struct Request {
    /// The task (normalized units).
    pub task: Task,
    /// The settings.
    pub settings: Settings,
    /// Display gravity.
    pub gravity: f64,
    /// Certificate path.
    pub out: Option<PathBuf>,
    /// Whether the default plane was used (for the sweep, which rescales it per task).
    pub default_plane: bool,
}

/// The default plane [0, 2x*] × [−h/2, 3h/2].
pub fn default_plane(x: f64, h: f64) -> Plane {
    Plane {
        x: [0.0, 2.0 * x],
        z: [-0.5 * h, 1.5 * h],
    }
}

/// Checks the command line.
pub fn parse_request(a: &PuckArgs) -> Result<Request, Error> {
    check_alpha("--alpha", a.alpha)?;
    check_positive("--x", a.x)?;
    check_positive("--apex", a.apex)?;
    check_positive("--gravity", a.gravity)?;
    let poles = parse_poles(&a.poles)?;
    let plane = match &a.plane {
        None => default_plane(a.x, a.apex),
        Some(s) => {
            let v = parse_list("--plane", s)?;
            let [x0, x1, z0, z1] = v[..] else {
                return Err(Error::input(format!(
                    "--plane: expected XLO,XHI,ZLO,ZHI, got '{s}'"
                )));
            };
            if !(x0 < x1 && z0 < z1) {
                return Err(Error::input("--plane: need XLO < XHI and ZLO < ZHI"));
            }
            if !(x0 <= a.x && a.x <= x1 && z0 <= 0.0 && a.apex <= z1) {
                return Err(Error::input(format!(
                    "--plane: the task orbit (x* = {}, z from 0 to h = {}) is not inside the plane",
                    a.x, a.apex
                )));
            }
            Plane {
                x: [x0, x1],
                z: [z0, z1],
            }
        }
    };
    if !(a.lambda > 0.0 && a.lambda < 1.0) {
        return Err(Error::input(format!(
            "--lambda must satisfy 0 < λ < 1, got {}",
            a.lambda
        )));
    }
    if a.max_depth == 0 || a.max_depth > 64 {
        return Err(Error::input(format!(
            "--max-depth must be between 1 and 64, got {}",
            a.max_depth
        )));
    }
    if a.max_boxes == 0 {
        return Err(Error::input("--max-boxes must be at least 1"));
    }
    let param_box = if a.alpha_range.is_some() || a.x_range.is_some() || a.apex_range.is_some() {
        let ar = a
            .alpha_range
            .as_deref()
            .map(|s| parse_range("--alpha-range", s))
            .transpose()?;
        let xr = a
            .x_range
            .as_deref()
            .map(|s| parse_range("--x-range", s))
            .transpose()?;
        let hr = a
            .apex_range
            .as_deref()
            .map(|s| parse_range("--apex-range", s))
            .transpose()?;
        let ar = ar.unwrap_or([a.alpha; 2]);
        let xr = xr.unwrap_or([a.x; 2]);
        let hr = hr.unwrap_or([a.apex; 2]);
        check_alpha("--alpha-range", ar[0])?;
        check_alpha("--alpha-range", ar[1])?;
        check_positive("--x-range", xr[0])?;
        check_positive("--apex-range", hr[0])?;
        Some(ParamBox {
            lo: [ar[0], xr[0], hr[0]],
            hi: [ar[1], xr[1], hr[1]],
        })
    } else {
        None
    };
    let task = Task {
        alpha: a.alpha,
        x: a.x,
        h: a.apex,
    };
    let out = (!a.no_certificate).then(|| {
        a.out
            .join(format!("puck_{}_{}_{}.json", a.alpha, a.x, a.apex))
    });
    Ok(Request {
        task,
        settings: Settings {
            poles,
            plane,
            lambda: a.lambda,
            u_star: match a.u_star {
                UStarArg::Derived => UStar::Derived,
                UStarArg::Paper => UStar::Paper,
            },
            max_leaves: a.max_boxes,
            max_depth: a.max_depth,
            bisection_steps: a.bisection_steps,
            param_box,
            outer: true,
        },
        gravity: a.gravity,
        out,
        default_plane: a.plane.is_none(),
    })
}

fn fmt_iv(x: crate::interval::I) -> String {
    if x.is_empty() {
        "∅".into()
    } else {
        format!("[{:.6e}, {:.6e}]", x.inf(), x.sup())
    }
}

fn status(ok: bool) -> &'static str {
    if ok {
        "certified"
    } else {
        "FAILED"
    }
}

/// The human-readable report.
pub fn text(r: &Request, a: &Analysis, doc: &serde_json::Value) -> String {
    let mut s = String::new();
    let t = a.task;
    let zd = (2.0 * t.h).sqrt();
    let _ = writeln!(
        s,
        "puck juggler: α = {}, x* = {}, h = {} (ż* = −{:.6} in normalized units g = 1; display g = {}); plane x ∈ [{}, {}], z ∈ [{}, {}]",
        t.alpha, t.x, t.h, zd, r.gravity, r.settings.plane.x[0], r.settings.plane.x[1], r.settings.plane.z[0], r.settings.plane.z[1]
    );
    if r.gravity != 1.0 {
        let sg = r.gravity.sqrt();
        let _ = writeln!(
            s,
            "in your units (g = {}): ż* = −{:.6}, u₁* = {:.6} (flight time), u₂* = {:.6}; multiply normalized velocities by √g = {:.6}, divide normalized times by it",
            r.gravity,
            zd * sg,
            2.0 * zd / sg,
            (1.0 - t.alpha) / (1.0 + t.alpha) * zd * sg,
            sg
        );
    }
    let claims = doc["claims"].as_array().cloned().unwrap_or_default();
    let st = |i: usize| claims.get(i).is_some_and(|c| c["status"] == "certified");
    let fp = &a.fixed_point;
    let krawczyk = fp.krawczyk.as_ref().map_or(
        "no Krawczyk box of the closed loop".into(),
        |k| {
            format!(
                "Krawczyk box of the closed loop (half-width {:.1e}): w* is its only fixed point there",
                0.5 * (k.x[0][1] - k.x[0][0])
            )
        },
    );
    let _ = writeln!(
        s,
        "{:<16} {:<10} u* = ({}, {}); {krawczyk}{}",
        "fixed-point",
        status(st(0)),
        fmt_iv(fp.u_star[0]),
        fmt_iv(fp.u_star[1]),
        if fp.refuted.is_empty() {
            String::new()
        } else {
            format!(
                " — this u* is refuted: f(w*, u*) − w* ∈ {} excludes 0 in component(s) {:?}",
                fp.residual
                    .iter()
                    .map(|&x| fmt_iv(x))
                    .collect::<Vec<_>>()
                    .join(" × "),
                fp.refuted.iter().map(|i| i + 1).collect::<Vec<_>>()
            )
        }
    );
    let d: Vec<String> = a
        .jacobian_discrepancies
        .iter()
        .map(|d| {
            format!(
                "{}{}{}: AD {} vs paper {}",
                d.matrix,
                d.row,
                d.col,
                fmt_iv(d.ad),
                fmt_iv(d.paper)
            )
        })
        .collect();
    let _ = writeln!(
        s,
        "{:<16} {:<10} A, B by AD over intervals; paper differs in {}",
        "jacobians",
        status(st(1)),
        if d.is_empty() {
            "no entry".into()
        } else {
            d.join("; ")
        }
    );
    let c = &a.controllability;
    let _ = writeln!(
        s,
        "{:<16} {:<10} det(B, A²B) ∈ {} (paper's closed form {}: {}); paper's (B, A²B) wrong in {} entries; κ(C) ∈ {}{}",
        "controllability",
        status(st(2)),
        fmt_iv(c.minor),
        fmt_iv(c.paper_determinant),
        if super::jacobian::proved_apart(c.minor, c.paper_determinant) {
            "refuted"
        } else {
            "consistent"
        },
        c.paper_matrix_wrong.len(),
        c.conditioning.map_or("not enclosed".into(), |k| format!("[{:.6}, {:.6}]", k.kappa[0], k.kappa[1])),
        c.over_box.as_ref().map_or(String::new(), |(p, tr)| format!(
            "; parameter box α ∈ [{}, {}], x* ∈ [{}, {}], h ∈ [{}, {}]: {} ({} leaves{})",
            p.lo[0], p.hi[0], p.lo[1], p.hi[1], p.lo[2], p.hi[2],
            status(tr.certified()), tr.leaves,
            if tr.certified() { String::new() } else { format!(", {} failed", tr.failed) }
        ))
    );
    match &a.spectrum {
        Ok(sp) => {
            let _ = writeln!(
                s,
                "{:<16} {:<10} ρ(A + BK) < {}; K = {:?} (normalized units; eigenvector condition {:.3e}){}",
                "spectrum",
                status(st(3)),
                sp.bound.as_ref().map_or("— (no bound proved)".into(), |b| format!("{:.9}", b.rho)),
                sp.k.map(|r| r.map(|x| (x * 1e6).round() / 1e6)),
                sp.eigenvector_condition,
                sp.refuted.map_or(String::new(), |(t, v)| format!(
                    " — refuted: det({t}·I − A_cl) ∈ {} < 0, a real eigenvalue lies beyond {t}",
                    fmt_iv(v)
                ))
            );
        }
        Err(e) => {
            let _ = writeln!(
                s,
                "{:<16} {:<10} pole placement failed: {e}",
                "spectrum", "FAILED"
            );
        }
    }
    match &a.containment {
        Some(ct) => {
            let cert = ct.search.certified.as_ref();
            let _ = writeln!(
                s,
                "{:<16} {:<10} {}; smallest failed r: {}",
                "containment",
                status(st(4)),
                cert.map_or("no radius certified".into(), |p| format!(
                    "r = {:.6e} (λ = {}, Q weights {:?}, {} boxes): ż half-width {:.4} % of |ż*|",
                    p.r,
                    ct.lambda,
                    ct.q_weights,
                    p.tree.as_ref().map_or(0, |t| t.leaves),
                    ct.zdot_halfwidth_percent(p.r)
                )),
                ct.search
                    .failed
                    .as_ref()
                    .map_or("none".into(), |(r, f)| format!(
                        "{r:.6e} ({})",
                        f.describe()
                    ))
            );
        }
        None => {
            let _ = writeln!(
                s,
                "{:<16} {:<10} not attempted: the spectrum is not certified inside the unit disk",
                "containment", "FAILED"
            );
        }
    }
    let _ = writeln!(
        s,
        "outer estimate: {}",
        a.outer.map_or(
            "no failing ż perturbation found up to 100 %".into(),
            |(v, f)| format!(
                "the orbit from w* + {:.4} % |ż*| e_ż fails ({}) — simulated, not a proof",
                100.0 * v / zd,
                f.as_str()
            )
        )
    );
    if let Some(p) = &r.out {
        let _ = writeln!(s, "certificate: {}", p.display());
    }
    s
}

/// The JSON summary.
pub fn summary(r: &Request, a: &Analysis, doc: &serde_json::Value) -> serde_json::Value {
    let zd = (2.0 * a.task.h).sqrt();
    let claims: Vec<serde_json::Value> = doc["claims"]
        .as_array()
        .map(|cs| {
            cs.iter()
                .map(|c| json!({"name": c["name"], "status": c["status"]}))
                .collect()
        })
        .unwrap_or_default();
    let cert = a
        .containment
        .as_ref()
        .and_then(|c| c.search.certified.as_ref().map(|p| (c, p)));
    json!({
        "model": "puck",
        "parameters": {"alpha": a.task.alpha, "x": a.task.x, "h": a.task.h, "gravity": r.gravity},
        "fixed_point": a.fixed_point.certified,
        "controllable": a.controllability.certified(),
        "condition_number": a.controllability.conditioning.map(|k| k.kappa),
        "spectrum_radius": a.spectrum.as_ref().ok().and_then(|s| s.bound.as_ref().map(|b| b.rho)),
        "radius": cert.map(|(_, p)| p.r),
        "zdot_halfwidth_percent": cert.map(|(c, p)| c.zdot_halfwidth_percent(p.r)),
        "outer_estimate_percent": a.outer.map(|(v, _)| 100.0 * v / zd),
        "claims": claims,
        "certificate": r.out.as_ref().map(|p| p.display().to_string()),
    })
}

fn write_file(path: &std::path::Path, bytes: &[u8]) -> Result<(), Error> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| Error::Io {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    crate::certificate::write_atomically(path, bytes)
}

/// Runs `puck`: the exit code is 0 if every claim is certified, 1 otherwise.
pub fn run(args: &PuckArgs) -> Result<i32, Error> {
    let req = parse_request(args)?;
    let sweep = if args.sweep {
        Some((
            parse_list("--sweep-ratios", &args.sweep_ratios)?,
            parse_list("--sweep-alphas", &args.sweep_alphas)?,
        ))
    } else {
        None
    };
    if let Some((ratios, alphas)) = &sweep {
        if let Some(&q) = ratios.iter().find(|&&q| q <= 0.0) {
            return Err(Error::input(format!(
                "--sweep-ratios: x*/h must be positive, got {q}"
            )));
        }
        for &a in alphas {
            check_alpha("--sweep-alphas", a)?;
        }
    }
    let pool = crate::cli::thread_pool(args.jobs)?;
    if let Some((ratios, alphas)) = sweep {
        return pool.install(|| super::sweep::run(&req, &ratios, &alphas, &args.out, args.format));
    }
    // The Q search, about 5 attempts to bracket the radius, the bisections, the outer estimate.
    let progress = Progress::new(
        0.0,
        6 + super::analysis::Q_WEIGHTS.len() + req.settings.bisection_steps as usize,
        "impactcert puck",
    );
    let a = pool.install(|| analysis::analyse(req.task, &req.settings, &progress));
    progress.finish();
    let doc = super::certificate::document(&a, req.gravity);
    if let Some(p) = &req.out {
        write_file(p, &super::certificate::to_bytes(&doc))?;
    }
    match args.format {
        Format::Text => crate::cli::emit(&text(&req, &a, &doc)),
        Format::Json => crate::cli::emit(
            &(serde_json::to_string_pretty(&summary(&req, &a, &doc)).unwrap_or_default() + "\n"),
        ),
    }
    Ok(if super::certificate::all_certified(&doc) {
        0
    } else {
        1
    })
}
