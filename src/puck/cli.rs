//! `impactcert puck`: parse and check the request (nothing is computed or written if that
//! fails), run the analysis of one task point (or the sweep of the task plane), write the
//! certificate atomically and print a table or a JSON summary.

use super::analysis::{self, Analysis, Settings};
use super::containment::Plane;
use super::poles::{format_pole, parse_pole, Pole};
use super::show;
use super::task::{self, ParamBox, Task, UStar};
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
    /// The certificate of a task point is puck_<α>_<x*>_<h>.json; with a parameter box
    /// (--alpha-range, --x-range, --apex-range) it is
    /// puck_<α>_<x*>_<h>_box_<αlo>-<αhi>_<xlo>-<xhi>_<hlo>-<hhi>.json, so a box run never
    /// overwrites the point run's certificate. An existing file of that name is replaced.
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

    /// Map the task plane instead: certified ż half-width over a grid of (x*/h, α) with
    /// h = --apex, for the --poles spectrum and for the best of a small search of spectra;
    /// writes puck_sweep.csv and puck_sweep.svg/.png into --out (no certificate). The grid
    /// replaces --alpha and --x; a parameter box or --plane cannot be given with it.
    #[arg(long)]
    pub sweep: bool,

    /// Grid values of x*/h for --sweep (only with --sweep) [default: 0.1,0.25,0.5,1,2].
    #[arg(long, value_name = "LIST")]
    pub sweep_ratios: Option<String>,

    /// Grid values of α for --sweep (only with --sweep) [default: 0.3,0.5,0.7,0.9].
    #[arg(long, value_name = "LIST")]
    pub sweep_alphas: Option<String>,
}

/// The default grid of x*/h of `--sweep`.
pub const SWEEP_RATIOS: &str = "0.1,0.25,0.5,1,2";
/// The default grid of α of `--sweep`.
pub const SWEEP_ALPHAS: &str = "0.3,0.5,0.7,0.9";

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
    /// The grid of `--sweep`, if it was asked for.
    pub sweep: Option<SweepGrid>,
}

/// The grid of `--sweep`: the values of x*/h and the values of α.
pub type SweepGrid = (Vec<f64>, Vec<f64>);

/// The default plane [0, 2x*] × [−h/2, 3h/2].
pub fn default_plane(x: f64, h: f64) -> Plane {
    Plane {
        x: [0.0, 2.0 * x],
        z: [-0.5 * h, 1.5 * h],
    }
}

/// The certificate's file name: `puck_<α>_<x*>_<h>.json` for a task point, with
/// `_box_<αlo>-<αhi>_<xlo>-<xhi>_<hlo>-<hhi>` before `.json` when a parameter box is certified
/// too (every number in its shortest round-trip form, `show::exact`; all are positive, so `-`
/// separates them unless one needs an exponent).
pub fn certificate_name(t: &Task, param_box: Option<&ParamBox>) -> String {
    let e = show::exact;
    let point = format!("puck_{}_{}_{}", e(t.alpha), e(t.x), e(t.h));
    match param_box {
        None => format!("{point}.json"),
        Some(p) => format!(
            "{point}_box_{}-{}_{}-{}_{}-{}.json",
            e(p.lo[0]),
            e(p.hi[0]),
            e(p.lo[1]),
            e(p.hi[1]),
            e(p.lo[2]),
            e(p.hi[2])
        ),
    }
}

fn parse_sweep(a: &PuckArgs) -> Result<Option<SweepGrid>, Error> {
    if !a.sweep {
        for (flag, given) in [
            ("--sweep-ratios", a.sweep_ratios.is_some()),
            ("--sweep-alphas", a.sweep_alphas.is_some()),
        ] {
            if given {
                return Err(Error::input(format!(
                    "{flag} sets the grid of --sweep and is used only with it (add --sweep, or drop {flag})"
                )));
            }
        }
        return Ok(None);
    }
    for (flag, given) in [
        ("--alpha-range", a.alpha_range.is_some()),
        ("--x-range", a.x_range.is_some()),
        ("--apex-range", a.apex_range.is_some()),
    ] {
        if given {
            return Err(Error::input(format!(
                "{flag} cannot be used with --sweep (the sweep maps the containment claim over its grid; certify a parameter box without --sweep)"
            )));
        }
    }
    if a.plane.is_some() {
        return Err(Error::input(
            "--plane cannot be used with --sweep (the sweep uses the default plane [0, 2x*] × [−h/2, 3h/2] of each grid task)",
        ));
    }
    let ratios = parse_list(
        "--sweep-ratios",
        a.sweep_ratios.as_deref().unwrap_or(SWEEP_RATIOS),
    )?;
    let alphas = parse_list(
        "--sweep-alphas",
        a.sweep_alphas.as_deref().unwrap_or(SWEEP_ALPHAS),
    )?;
    if let Some(&q) = ratios.iter().find(|&&q| q <= 0.0) {
        return Err(Error::input(format!(
            "--sweep-ratios: x*/h must be positive, got {q}"
        )));
    }
    for &al in &alphas {
        check_alpha("--sweep-alphas", al)?;
    }
    Ok(Some((ratios, alphas)))
}

/// Checks the command line.
pub fn parse_request(a: &PuckArgs) -> Result<Request, Error> {
    check_alpha("--alpha", a.alpha)?;
    check_positive("--x", a.x)?;
    check_positive("--apex", a.apex)?;
    check_positive("--gravity", a.gravity)?;
    let poles = parse_poles(&a.poles)?;
    let sweep = parse_sweep(a)?;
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
    crate::cli::check_out_dir(&a.out)?;
    let out = (!a.no_certificate && sweep.is_none())
        .then(|| a.out.join(certificate_name(&task, param_box.as_ref())));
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
        sweep,
    })
}

fn status(ok: bool) -> &'static str {
    if ok {
        "certified"
    } else {
        "FAILED"
    }
}

/// The state components, for naming them.
const COMPONENTS: [&str; 4] = ["x", "z", "ẋ", "ż"];

/// "a", "a and b", "a, b and c".
fn and_list(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
    }
}

/// "α ∈ [lo, hi], x* ∈ [lo, hi], h ∈ [lo, hi]" (a side of zero width as "α = v").
fn describe_box(p: &ParamBox) -> String {
    ["α", "x*", "h"]
        .iter()
        .enumerate()
        .map(|(d, name)| {
            if p.lo[d] == p.hi[d] {
                format!("{name} = {}", show::exact(p.lo[d]))
            } else {
                format!(
                    "{name} ∈ [{}, {}]",
                    show::exact(p.lo[d]),
                    show::exact(p.hi[d])
                )
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The fixed-point line's text after the status.
fn fixed_point_text(r: &Request, a: &Analysis) -> String {
    let fp = &a.fixed_point;
    let u = format!("({}, {})", show::iv(fp.u_star[0]), show::iv(fp.u_star[1]));
    let half_width = fp
        .krawczyk
        .as_ref()
        .map(|k| format!("{:.1e}", 0.5 * (k.x[0][1] - k.x[0][0])));
    let residual = fp
        .residual
        .iter()
        .map(|&x| show::iv(x))
        .collect::<Vec<_>>()
        .join(" × ");
    match r.settings.u_star {
        UStar::Derived => match half_width {
            Some(hw) => format!(
                "u* = {u}; Krawczyk box of the closed loop (half-width {hw}): w* is its only fixed point there"
            ),
            None => format!(
                "u* = {u}; not proved: no Krawczyk box of the closed loop passed (it needs the spectrum claim's gain K), and f(w*, u*) − w* ∈ {residual} alone proves no equality"
            ),
        },
        UStar::Paper => {
            let derived = half_width.map_or(String::new(), |hw| {
                let d = task::u_star(
                    crate::interval::pt(a.task.alpha),
                    crate::interval::pt(a.task.h),
                    UStar::Derived,
                );
                format!(
                    "; the derived u* = ({}, {}) does fix w*, proved by a Krawczyk box of the closed loop, half-width {hw}",
                    show::iv(d[0]),
                    show::iv(d[1])
                )
            });
            if fp.refuted.is_empty() {
                format!(
                    "the paper's u* = {u} is not proved to give a fixed point, nor refuted: f(w*, u*) − w* ∈ {residual} contains 0{derived}"
                )
            } else {
                let names: Vec<String> = fp
                    .refuted
                    .iter()
                    .map(|&i| COMPONENTS[i].to_string())
                    .collect();
                format!(
                    "the paper's u* = {u} does not give a fixed point: f(w*, u*) − w* ∈ {residual} is certified nonzero in {} (refuted){derived}",
                    and_list(&names)
                )
            }
        }
    }
}

/// The controllability line's text after the status, and the parameter-box line (if any).
fn controllability_text(a: &Analysis) -> (String, Option<String>) {
    let c = &a.controllability;
    let point_ok = !c.minor.is_empty() && !c.minor.contains(0.0);
    let kappa = c.conditioning.map_or("not enclosed".into(), |k| {
        format!(
            "[{}, {}]",
            show::lower(k.kappa[0], 10),
            show::upper(k.kappa[1], 10)
        )
    });
    let details = format!(
        "det(B, A²B) ∈ {} (paper's closed form {}: {}); paper's (B, A²B) wrong in {}; κ(C) ∈ {kappa}",
        show::iv(c.minor),
        show::iv(c.paper_determinant),
        if super::jacobian::proved_apart(c.minor, c.paper_determinant) {
            "refuted"
        } else {
            "consistent"
        },
        crate::display::count(c.paper_matrix_wrong.len() as u64, "entry", "entries"),
    );
    let Some((p, tr)) = &c.over_box else {
        return (details, None);
    };
    let scope = match (point_ok, tr.certified()) {
        (true, true) => "rank C = 4 at the point and over the whole parameter box (next line)",
        (true, false) => {
            "rank C = 4 at the point, not proved over the whole parameter box (next line)"
        }
        (false, _) => "rank C = 4 not proved at the point",
    };
    let what = format!("det(B, A²B) ≠ 0 for every {}", describe_box(p));
    let boxes = crate::display::count(tr.leaves, "parameter box", "parameter boxes");
    let line = if tr.certified() && tr.leaves == 1 {
        format!("{what}: proved on the box itself (1 parameter box, in (α, x*/(2h)))")
    } else if tr.certified() {
        format!("{what}: proved on all {boxes} of its cover in (α, x*/(2h))")
    } else {
        let first = tr.failures.first().map_or(String::new(), |f| {
            format!(
                "; e.g. α ∈ [{}, {}], x*/(2h) ∈ [{}, {}]: det ∈ {}",
                show::num(f.bx.lo[0]),
                show::num(f.bx.hi[0]),
                show::num(f.bx.lo[1]),
                show::num(f.bx.hi[1]),
                show::iv(crate::interval::iv(f.violation.lhs[0], f.violation.lhs[1]))
            )
        });
        format!(
            "{what}: not proved on {} of the {boxes} of its cover in (α, x*/(2h)){first}",
            tr.failed
        )
    };
    (format!("{scope}; at the point: {details}"), Some(line))
}

/// The spectrum line's text after the status.
fn spectrum_text(r: &Request, sp: &super::analysis::Spectrum) -> String {
    let k =
        sp.k.iter()
            .map(|row| {
                format!(
                    "[{}]",
                    row.iter()
                        .map(|&x| show::approx(x, 6))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
            .collect::<Vec<_>>()
            .join(", ");
    let tail = format!(
        "K = [{k}] (normalized units; eigenvector condition {:.3e})",
        sp.eigenvector_condition
    );
    if sp.certified() {
        let rho = sp.bound.as_ref().map_or(1.0, |b| b.rho);
        return format!("ρ(A + BK) < {}; {tail}", show::upper(rho, 9));
    }
    let outside: Vec<String> = r
        .settings
        .poles
        .iter()
        .filter(|p| p[0].hypot(p[1]) >= 1.0)
        .map(|&p| format_pole(p))
        .collect();
    let asked = match outside.len() {
        0 => String::new(),
        1 => format!("; the requested pole {} is outside the disk", outside[0]),
        _ => format!(
            "; the requested poles {} are outside the disk",
            and_list(&outside)
        ),
    };
    let bound = sp.bound.as_ref().map(|b| show::upper(b.rho, 7));
    let what = match (sp.refuted, &bound) {
        (Some((t, v)), b) => {
            let (det, range) = match (t > 0.0, b) {
                (true, Some(b)) => ("det(I − A_cl)", format!("in (1, {b})")),
                (true, None) => ("det(I − A_cl)", "greater than 1".into()),
                (false, Some(b)) => ("det(−I − A_cl)", format!("in (−{b}, −1)")),
                (false, None) => ("det(−I − A_cl)", "less than −1".into()),
            };
            format!(
                "not inside the unit disk (refuted): A + BK has a real eigenvalue {range} — {det} ∈ {} < 0{}{asked}",
                show::iv(v),
                b.as_ref()
                    .map_or(String::new(), |b| format!(" and ρ(A + BK) < {b}"))
            )
        }
        (None, Some(b)) => format!(
            "not certified inside the unit disk: only ρ(A + BK) < {b} is proved, and no eigenvalue is certified outside it{asked}"
        ),
        (None, None) => format!(
            "not certified inside the unit disk: no bound on ρ(A + BK) was proved{asked}"
        ),
    };
    format!("{what}; {tail}")
}

/// The human-readable report.
pub fn text(r: &Request, a: &Analysis, doc: &serde_json::Value) -> String {
    let mut s = String::new();
    let t = a.task;
    let zd = (2.0 * t.h).sqrt();
    let pl = &r.settings.plane;
    let _ = writeln!(
        s,
        "puck juggler: α = {}, x* = {}, h = {} (ż* = −{:.6} in normalized units g = 1; display g = {}); plane x ∈ [{}, {}], z ∈ [{}, {}]",
        show::exact(t.alpha),
        show::exact(t.x),
        show::exact(t.h),
        zd,
        show::exact(r.gravity),
        show::num(pl.x[0]),
        show::num(pl.x[1]),
        show::num(pl.z[0]),
        show::num(pl.z[1])
    );
    if r.gravity != 1.0 {
        let sg = r.gravity.sqrt();
        let _ = writeln!(
            s,
            "in your units (g = {}): ż* = −{:.6}, u₁* = {:.6} (flight time), u₂* = {:.6}; multiply normalized velocities by √g = {:.6}, divide normalized times by it",
            show::exact(r.gravity),
            zd * sg,
            2.0 * zd / sg,
            (1.0 - t.alpha) / (1.0 + t.alpha) * zd * sg,
            sg
        );
    }
    let claims = doc["claims"].as_array().cloned().unwrap_or_default();
    let st = |i: usize| claims.get(i).is_some_and(|c| c["status"] == "certified");
    let _ = writeln!(
        s,
        "{:<16} {:<10} {}",
        "fixed-point",
        status(st(0)),
        fixed_point_text(r, a)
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
                show::iv(d.ad),
                show::iv(d.paper)
            )
        })
        .collect();
    let _ = writeln!(
        s,
        "{:<16} {:<10} A, B by AD over intervals; {}",
        "jacobians",
        status(st(1)),
        if d.is_empty() {
            "no entry of the paper's A, B is proved different".into()
        } else {
            format!("paper differs in {}", d.join("; "))
        }
    );
    let (control, over_box) = controllability_text(a);
    let _ = writeln!(
        s,
        "{:<16} {:<10} {control}",
        "controllability",
        status(st(2))
    );
    if let (Some(line), Some((_, tr))) = (over_box, &a.controllability.over_box) {
        let _ = writeln!(
            s,
            "{:<16} {:<10} {line}",
            "parameter box",
            status(tr.certified())
        );
    }
    match &a.spectrum {
        Ok(sp) => {
            let _ = writeln!(
                s,
                "{:<16} {:<10} {}",
                "spectrum",
                status(st(3)),
                spectrum_text(r, sp)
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
                    "r = {:.6e} (λ = {}, Q weights {}, {}): ż half-width {} % of |ż*|",
                    p.r,
                    ct.lambda,
                    show::tuple(&ct.q_weights),
                    crate::display::count(p.tree.as_ref().map_or(0, |t| t.leaves), "box", "boxes"),
                    show::lower_fixed(ct.zdot_halfwidth_percent(p.r), 4)
                )),
                ct.search
                    .failed
                    .as_ref()
                    .map_or("none".into(), |(r, f)| format!(
                        "{r:.6e} ({})",
                        f.describe_text()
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
    let c = &a.controllability;
    json!({
        "model": "puck",
        "parameters": {"alpha": a.task.alpha, "x": a.task.x, "h": a.task.h, "gravity": r.gravity},
        "fixed_point": a.fixed_point.certified,
        "controllable": c.certified(),
        "controllable_at_point": !c.minor.is_empty() && !c.minor.contains(0.0),
        "controllability_over_box": c.over_box.as_ref().map(|(p, tr)| json!({
            "parameter_box": {"alpha": [p.lo[0], p.hi[0]], "x": [p.lo[1], p.hi[1]], "h": [p.lo[2], p.hi[2]]},
            "certified": tr.certified(),
            "parameter_boxes": tr.leaves,
            "failed_parameter_boxes": tr.failed,
        })),
        "condition_number": c.conditioning.map(|k| k.kappa),
        "spectrum_radius": a.spectrum.as_ref().ok().and_then(|s| s.bound.as_ref().map(|b| b.rho)),
        "spectrum_refutation": a.spectrum.as_ref().ok().and_then(|s| s.refuted.map(|(t, _)| json!({"real_eigenvalue_beyond": t}))),
        "radius": cert.map(|(_, p)| p.r),
        "zdot_halfwidth_percent": cert.map(|(c, p)| c.zdot_halfwidth_percent(p.r)),
        "outer_estimate_percent": a.outer.map(|(v, _)| 100.0 * v / zd),
        "claims": claims,
        "certificate": r.out.as_ref().map(|p| p.display().to_string()),
    })
}

/// Runs `puck`: the exit code is 0 if every claim is certified, 1 otherwise.
pub fn run(args: &PuckArgs) -> Result<i32, Error> {
    let req = parse_request(args)?;
    let pool = crate::cli::thread_pool(args.jobs)?;
    if let Some((ratios, alphas)) = &req.sweep {
        return pool.install(|| super::sweep::run(&req, ratios, alphas, &args.out, args.format));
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
        crate::certificate::write_creating_dir(p, &super::certificate::to_bytes(&doc))?;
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
