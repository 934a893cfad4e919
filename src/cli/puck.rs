//! `impactcert puck`: the puck juggler, models/puck.toml at a task point (α, x*, h), with the
//! gain of the affine law (5) placed at the requested poles (Kautsky–Nichols–Van Dooren, in
//! floating point: it is data the claims are proved for, not a proof); `--sweep` hands a map of
//! task-plane cells to `task_map`.
//!
//! Informative, not checked (and labelled so): the Jacobians and where the paper's differ, the
//! placed spectrum, and a simulated outer estimate of the region of attraction along ż.

use super::common::{self, Error, RunArgs};
use super::prove::execute;
use crate::claim::place::PlaceEval;
use crate::cover::Boxd;
use crate::design::poles;
use crate::eval::context::{Extras, Loop, Place};
use crate::eval::scalar::I;
use crate::model::Model;
use clap::{Args, ValueEnum};
use nalgebra::{Matrix4, Matrix4x2};
use serde_json::{json, Value};

/// The puck's model file, as shipped.
pub const MODEL: &str = include_str!("../../models/puck.toml");

/// Which u* the fixed-point claim is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum UStar {
    /// u* = (−2ż*, −(1 − α)ż*/(1 + α)), derived in proofs/puck.md §3.
    Derived,
    /// The paper's Proposition 3.1: u₁* = −2/g (wrong; refuted).
    Paper,
}

/// Arguments of `puck`.
#[derive(Debug, Args)]
pub struct PuckArgs {
    /// Restitution coefficient α, 0 < α < 1.
    #[arg(long, value_name = "A", default_value = "0.7")]
    pub alpha: String,
    /// x* of the task point (the impact point across the plane), > 0.
    #[arg(long, value_name = "X", default_value = "11")]
    pub x: String,
    /// Apex height h of the juggle above the impact point, > 0 (ż* = −√(2h), gravity 1).
    #[arg(long, value_name = "H", default_value = "31")]
    pub apex: String,
    /// Closed-loop poles of the affine law (5), four values (a complex pair as a+bi,a-bi).
    #[arg(
        long,
        value_name = "LIST",
        default_value = "0.2,0.3,0.4,0.5",
        allow_hyphen_values = true
    )]
    pub poles: String,
    /// Comma-separated claims: fixed-point, controllability, spectrum, invariance,
    /// containment, attraction (default all, with --sweep containment; a claim stated in terms
    /// of another brings it).
    #[arg(long, value_name = "LIST")]
    pub claims: Option<String>,
    /// The u* of the fixed-point claim.
    #[arg(long, value_enum, default_value_t = UStar::Derived)]
    pub u_star: UStar,
    /// Prove controllability over α ∈ [LO, HI] too (with --x-range, --apex-range; a missing
    /// range is the task point's value); written to its own certificate.
    #[arg(long, value_name = "LO,HI")]
    pub alpha_range: Option<String>,
    /// x* range of the controllability box.
    #[arg(long, value_name = "LO,HI")]
    pub x_range: Option<String>,
    /// h range of the controllability box.
    #[arg(long, value_name = "LO,HI")]
    pub apex_range: Option<String>,
    /// A task-plane map instead of one task point: NA,NX cells over the --alpha and --x ranges
    /// (LO,HI; --apex a value or a range every cell spans), one gain per cell placed at its
    /// centre, the claims (default containment) proved for every task point of each cell, one
    /// certificate per cell (proofs/puck.md §12). With --shard I/N only the cells k ≡ I − 1
    /// (mod N) are proved (row-major, α slowest), each into its complete certificate.
    #[arg(long, value_name = "NA,NX", conflicts_with_all = ["alpha_range", "x_range", "apex_range"])]
    pub sweep: Option<String>,
    /// With --sweep: draw the map (.png or .svg), each cell coloured by its proved ż
    /// half-width, undecided and refuted cells marked (an informative picture).
    #[arg(long, value_name = "FILE", requires = "sweep")]
    pub map: Option<std::path::PathBuf>,
    #[command(flatten)]
    pub run: RunArgs,
}

/// The puck model, with the fixed-point claim at the paper's u* when asked.
pub fn model(u_star: UStar) -> Result<Model, Error> {
    let mut m = crate::model::file::read(MODEL)
        .map_err(|e| Error::input(format!("models/puck.toml: {e}")))?;
    if u_star == UStar::Paper {
        let c = m
            .claims
            .iter_mut()
            .find(|c| c.name == "fixed-point")
            .ok_or_else(|| Error::input("no fixed-point claim"))?;
        let mut at = toml::Table::new();
        at.insert(
            "input".into(),
            toml::Value::Array(vec![
                "-2".into(),
                "(1 - alpha)*sqrt(2*h)/(1 + alpha)".into(),
            ]),
        );
        c.settings.insert("at".into(), toml::Value::Table(at));
    }
    Ok(m)
}

/// A and B at the equilibrium, at the midpoint of `params` (floating point, for the design).
pub fn linearization(m: &Model, params: &Boxd) -> Result<(Matrix4<f64>, Matrix4x2<f64>), Error> {
    let pe =
        PlaceEval::new(m, Place::State, Loop::Open, &Extras::default()).map_err(Error::input)?;
    let (ep, es) = crate::claim::stable::equilibrium_function(m).map_err(Error::input)?;
    let v = ep.eval(&params.sides(), &[]);
    let xu: Vec<I> = es.iter().map(|s| v[*s as usize]).collect();
    let vals = pe.eval_dual(&xu[..4], params, None, &xu[4..]);
    let img = &pe.ctx.branches[0].image;
    let mid = |x: I| if x.is_empty() { f64::NAN } else { x.mid() };
    let a = Matrix4::from_fn(|i, j| mid(vals[img[i] as usize].d[j]));
    let b = Matrix4x2::from_fn(|i, j| mid(vals[img[i] as usize].d[4 + j]));
    Ok((a, b))
}

fn point(s: &str, what: &str) -> Result<(f64, f64), Error> {
    common::interval(s, what)
}

/// The four poles of `--poles`, each inside the unit disk.
pub fn parse_poles(list: &str) -> Result<[poles::Pole; 4], Error> {
    let pole_list: Vec<poles::Pole> = list
        .split(',')
        .map(|p| {
            poles::parse_pole(p)
                .ok_or_else(|| Error::input(format!("--poles: '{p}' is not a pole")))
        })
        .collect::<Result<_, _>>()?;
    let pole_array: [poles::Pole; 4] = pole_list
        .try_into()
        .map_err(|_| Error::input("--poles: give exactly four poles"))?;
    if pole_array
        .iter()
        .any(|p| (p[0] * p[0] + p[1] * p[1]).sqrt() >= 1.0)
    {
        return Err(Error::input(
            "--poles: every pole must lie inside the unit disk",
        ));
    }
    Ok(pole_array)
}

/// A gain placed for a linearization (floating point: data the claims are proved for).
pub struct Placed {
    /// The gain K (inputs × state).
    pub gain: Vec<Vec<f64>>,
    /// The linearization's A.
    pub a: Matrix4<f64>,
    /// The linearization's B.
    pub b: Matrix4x2<f64>,
    /// The condition number of the placed eigenvectors.
    pub condition: f64,
}

/// The gain of the affine law (5) placing `poles` for the linearization at the centre point of
/// `params` (a box of task points gets the gain of its centre, not of the middle of interval
/// enclosures over the box, which are wider than any point's linearization).
pub fn place_gain(m: &Model, params: &Boxd, poles: &[poles::Pole; 4]) -> Result<Placed, Error> {
    let centre: Vec<(f64, f64)> = crate::claim::tile_mid(params)
        .into_iter()
        .map(|v| (v, v))
        .collect();
    let (a, b) = linearization(m, &Boxd::new(&centre))?;
    let placed = poles::place(&a, &b, poles).map_err(|e| Error::input(format!("--poles: {e}")))?;
    let gain: Vec<Vec<f64>> = (0..2)
        .map(|i| (0..4).map(|j| placed.k[(i, j)]).collect())
        .collect();
    Ok(Placed {
        gain,
        a,
        b,
        condition: placed.eigenvector_condition,
    })
}

/// Runs `puck`.
pub fn run(a: &PuckArgs) -> Result<i32, Error> {
    let m = model(a.u_star)?;
    let settings = vec![
        ("alpha".to_string(), point(&a.alpha, "--alpha")?),
        ("xs".to_string(), point(&a.x, "--x")?),
        ("h".to_string(), point(&a.apex, "--apex")?),
    ];
    let params = common::parameter_box(&m, &settings)?;
    let pole_array = parse_poles(&a.poles)?;
    if let Some(cells) = &a.sweep {
        return super::task_map::run(&m, &params, &pole_array, cells, a);
    }
    let Placed {
        gain,
        a: am,
        b: bm,
        condition,
    } = place_gain(&m, &params, &pole_array)?;
    let zs = -(2.0 * params.lo[2]).sqrt();
    let outer = outer_estimate(&m, &params, &gain, zs);
    let informative = json!({
        "note": "informative, not checked",
        "A": (0..4).map(|i| (0..4).map(|j| am[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "B": (0..4).map(|i| (0..2).map(|j| bm[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "poles": pole_array, "eigenvector_condition": condition,
        "outer_estimate_zd_percent": outer.0, "outer_estimate_limited_by": outer.1,
    });
    let req = a.run.request(
        params.clone(),
        common::claim_list(a.claims.as_deref()),
        Some(gain),
    )?;
    // The figures issue 13 names: the invariant ellipsoid's and the basin's ż half-widths.
    let headlines = [
        ("zdot_halfwidth_percent", "invariance", "zd"),
        ("attraction_halfwidth_percent", "attraction", "zd"),
    ];
    let code = execute(&m, &req, &a.run, informative, &headlines)?;
    if a.alpha_range.is_some() || a.x_range.is_some() || a.apex_range.is_some() {
        let range = |r: &Option<String>, d: usize, what: &str| -> Result<(f64, f64), Error> {
            match r {
                Some(s) => common::interval(s, what),
                None => Ok((params.lo[d], params.hi[d])),
            }
        };
        let settings = vec![
            (
                "alpha".to_string(),
                range(&a.alpha_range, 0, "--alpha-range")?,
            ),
            ("xs".to_string(), range(&a.x_range, 1, "--x-range")?),
            ("h".to_string(), range(&a.apex_range, 2, "--apex-range")?),
        ];
        let bx = common::parameter_box(&m, &settings)?;
        let req = a.run.request(bx, vec!["controllability".into()], None)?;
        let c2 = execute(&m, &req, &a.run, Value::Null, &[])?;
        return Ok(code.max(c2));
    }
    Ok(code)
}

/// Simulated (floating point, not a proof): the largest s (in % of |ż*|) for which the closed
/// loop from w* + s e_ż (s of either sign) stays valid and converges, and what stops it beyond.
pub fn outer_estimate(m: &Model, params: &Boxd, gain: &[Vec<f64>], zs: f64) -> (f64, String) {
    let Ok(pe) = PlaceEval::new(
        m,
        Place::State,
        Loop::Closed,
        &Extras {
            image: m.domain.clone(),
            ..Extras::default()
        },
    ) else {
        return (0.0, "the model could not be compiled".into());
    };
    let ws = [params.lo[1], 0.0, 0.0, zs];
    let converges = |s: f64| -> Result<(), String> {
        let mut w = ws;
        w[3] += s * zs.abs();
        for _ in 0..400 {
            let mut inputs: Vec<f64> = w.to_vec();
            inputs.extend(params.lo.iter().copied());
            inputs.extend(gain.iter().flatten().copied());
            let vals = pe.ctx.program.eval(&inputs, &[]);
            let b = &pe.ctx.branches[0];
            for (k, c) in b.requires.iter().chain(&b.image_constraints).enumerate() {
                let (l, r) = (vals[c.lhs as usize], vals[c.rhs as usize]);
                if !(l < r || (!c.strict && l <= r)) {
                    let text = m.branches[0]
                        .requires
                        .get(k)
                        .map(|c| c.to_string())
                        .unwrap_or_else(|| "the domain".into());
                    return Err(format!("the orbit violates {text}"));
                }
            }
            let next: Vec<f64> = b.image.iter().map(|s| vals[*s as usize]).collect();
            if next.iter().any(|x| !x.is_finite()) {
                return Err("the map is undefined on the orbit".into());
            }
            w = [next[0], next[1], next[2], next[3]];
            if (0..4).all(|i| (w[i] - ws[i]).abs() < 1e-9 * (1.0 + ws[i].abs())) {
                return Ok(());
            }
        }
        Err("the orbit does not converge within 400 impacts".into())
    };
    let mut best = (f64::INFINITY, String::new());
    for sign in [1.0, -1.0] {
        let (mut lo, mut hi) = (0.0, 1.0);
        let mut reason = String::from("not limited below 100 %");
        if converges(sign * hi).is_err() {
            for _ in 0..30 {
                let mid = 0.5 * (lo + hi);
                match converges(sign * mid) {
                    Ok(()) => lo = mid,
                    Err(r) => {
                        hi = mid;
                        reason = r;
                    }
                }
            }
        } else {
            lo = hi;
        }
        if lo < best.0 {
            best = (
                lo,
                format!("{} side: {reason}", if sign > 0.0 { "+ż" } else { "-ż" }),
            );
        }
    }
    (100.0 * best.0, best.1)
}
