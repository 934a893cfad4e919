//! `impactcert verify`: parse and check the request, prove each claim over the α range, write one
//! certificate atomically, and report a table or a JSON summary.

use crate::alpha::{merge_tiles, parse_alpha_range, AlphaTile};
use crate::certificate::{
    box_record, Certificate, ClaimRecord, Counterexample, CoverRecord, DisplayUnits, ExtF64,
    ModelRecord, Status, TileRecord, ViolationRecord, WitnessRecord, FORMAT_VERSION,
    MAX_COUNTEREXAMPLES,
};
use crate::claims::attraction::Attraction;
use crate::claims::contraction::Contraction;
use crate::claims::energy_loss::{impacts_to_enter_r, EnergyLoss, EnergyLossBound};
use crate::claims::invariance::Invariance;
use crate::claims::{Claim, ClaimName, Limits, TileProof};
use crate::cli::{Format, VerifyArgs};
use crate::error::Error;
use crate::interval::pt;
use crate::oscillator::charts::Chart;
use crate::oscillator::model;
use crate::prover::{run_claim, ClaimRun, Options, Progress};
use crate::subdivision::{FailedLeaf, Violation};
use crate::units::Units;
use serde_json::json;
use std::path::PathBuf;

/// A checked `verify` request.
pub struct Request {
    /// The α range.
    pub range: AlphaTile,
    /// Claims to prove, in report order.
    pub claims: Vec<ClaimName>,
    /// The energy-loss bound.
    pub bound: EnergyLossBound,
    /// Display units.
    pub units: Units,
    /// Prover limits.
    pub options: Options,
    /// Where the certificate goes (`None`: not written).
    pub out: Option<PathBuf>,
}

/// Checks the command line; nothing is computed or written if this fails.
pub fn parse_request(args: &VerifyArgs) -> Result<Request, Error> {
    let range = parse_alpha_range(&args.alpha_range)?;
    let units = Units::new(args.gravity, args.table_speed)?;
    let claims = parse_claims(args.claims.as_deref())?;
    let bound = match args.energy_loss_bound.trim() {
        "supremum" => EnergyLossBound::Supremum,
        "paper" => EnergyLossBound::Paper,
        s => {
            let x: f64 = s.parse().map_err(|_| {
                Error::input(format!(
                    "--energy-loss-bound: expected supremum, paper or a number, got '{s}'"
                ))
            })?;
            if !(x.is_finite() && x < 0.0) {
                return Err(Error::input(format!(
                    "--energy-loss-bound: the bound must be a finite negative energy change (a loss), got {s}"
                )));
            }
            EnergyLossBound::Value(x / units.energy())
        }
    };
    if args.max_depth == 0 || args.max_depth > 64 {
        return Err(Error::input(format!(
            "--max-depth must be between 1 and 64, got {}",
            args.max_depth
        )));
    }
    if args.max_boxes == 0 || args.max_tiles == 0 {
        return Err(Error::input(
            "--max-boxes and --max-tiles must be at least 1",
        ));
    }
    if !(args.min_alpha_width.is_finite() && args.min_alpha_width >= 0.0) {
        return Err(Error::input(format!(
            "--min-alpha-width must be a non-negative number, got {}",
            args.min_alpha_width
        )));
    }
    crate::cli::check_out_dir(&args.out)?;
    let out = (!args.no_certificate).then(|| {
        let mut name = format!("oscillator_{}_{}", range.lo, range.hi);
        if claims.len() != ClaimName::ALL.len() {
            for c in &claims {
                name.push('_');
                name.push_str(c.as_str());
            }
        }
        args.out.join(format!("{name}.json"))
    });
    Ok(Request {
        range,
        claims,
        bound,
        units,
        options: Options {
            limits: Limits {
                max_depth: args.max_depth,
                max_leaves: args.max_boxes,
                alpha_splittable: true,
            },
            min_alpha_width: args.min_alpha_width,
            max_tiles: args.max_tiles,
            max_total_boxes: args.max_total_boxes,
        },
        out,
    })
}

/// Parses a comma-separated claim list (`None`: all claims).
pub fn parse_claims(list: Option<&str>) -> Result<Vec<ClaimName>, Error> {
    let Some(list) = list else {
        return Ok(ClaimName::ALL.to_vec());
    };
    let mut out = Vec::new();
    for part in list.split(',').map(str::trim) {
        let name = ClaimName::parse(part).ok_or_else(|| {
            let known: Vec<&str> = ClaimName::ALL.iter().map(|c| c.as_str()).collect();
            Error::input(format!(
                "--claims: unknown claim '{part}' (known: {})",
                known.join(", ")
            ))
        })?;
        if !out.contains(&name) {
            out.push(name);
        }
    }
    out.sort();
    Ok(out)
}

/// The claim object for a name.
pub fn make_claim(name: ClaimName, bound: EnergyLossBound) -> Box<dyn Claim> {
    match name {
        ClaimName::EnergyLoss => Box::new(EnergyLoss { bound }),
        ClaimName::Invariance => Box::new(Invariance),
        ClaimName::Contraction => Box::new(Contraction),
        ClaimName::Attraction => Box::new(Attraction),
    }
}

/// One claim's result: its record for the certificate and its run statistics.
pub struct ClaimOutcome {
    /// The claim.
    pub name: ClaimName,
    /// The proof.
    pub run: ClaimRun,
    /// The certificate record.
    pub record: ClaimRecord,
}

/// Proves every requested claim.
pub fn prove(req: &Request, progress: &Progress) -> Vec<ClaimOutcome> {
    req.claims
        .iter()
        .map(|&name| {
            let claim = make_claim(name, req.bound);
            let run = run_claim(claim.as_ref(), req.range, req.options, progress);
            let record = claim_record(claim.as_ref(), &run, req);
            ClaimOutcome { name, run, record }
        })
        .collect()
}

/// Builds the certificate of a set of outcomes.
pub fn certificate(req: &Request, outcomes: &[ClaimOutcome]) -> Certificate {
    Certificate {
        format_version: FORMAT_VERSION,
        generator: format!("impactcert {}", env!("CARGO_PKG_VERSION")),
        model: ModelRecord {
            name: "relaxation-oscillator".into(),
            units: "normalized".into(),
            gravity: 1.0,
            table_speed: 1.0,
            period: model::PERIOD,
        },
        display_units: DisplayUnits {
            gravity: req.units.gravity,
            table_speed: req.units.table_speed,
        },
        alpha_range: [req.range.lo, req.range.hi],
        claims: outcomes.iter().map(|o| o.record.clone()).collect(),
    }
}

fn violation_record(v: &Violation) -> ViolationRecord {
    ViolationRecord {
        inequality: v.inequality.clone(),
        lhs: v.lhs.map(ExtF64),
        rhs: v.rhs.map(ExtF64),
    }
}

fn counterexample(tile: AlphaTile, chart: Chart, f: &FailedLeaf) -> Counterexample {
    Counterexample {
        alpha: [tile.lo, tile.hi],
        chart: chart.name().into(),
        path: f.path.clone(),
        box_chart: box_record(&f.bx),
        box_sampled: box_record(&chart.box_to_sampled(&f.bx)),
        violation: violation_record(&f.violation),
        witness: f.witness.as_ref().map(|w| {
            let (h, v) = chart.to_sampled(pt(w.point[0]), pt(w.point[1]));
            WitnessRecord {
                point: w.point,
                sampled: [
                    [ExtF64(h.inf()), ExtF64(h.sup())],
                    [ExtF64(v.inf()), ExtF64(v.sup())],
                ],
                alpha: w.alpha,
                violation: violation_record(&w.violation),
            }
        }),
    }
}

fn tile_record(tile: AlphaTile, proof: &TileProof) -> TileRecord {
    let mut failed: Vec<(Chart, &FailedLeaf)> = proof
        .covers
        .iter()
        .flat_map(|c| c.tree.failures.iter().map(move |f| (c.chart, f)))
        .collect();
    let failed_leaves = proof.covers.iter().map(|c| c.tree.failed).sum();
    // Merge the trees' samples in report order (stable, so ties keep the cover order).
    failed.sort_by(|(_, a), (_, b)| crate::subdivision::report_order(a, b));
    TileRecord {
        alpha: [tile.lo, tile.hi],
        status: if proof.certified() {
            Status::Certified
        } else {
            Status::Failed
        },
        parameters: proof.parameters.clone(),
        covers: proof
            .covers
            .iter()
            .map(|c| CoverRecord {
                chart: c.chart.name().into(),
                root: box_record(&c.root),
                leaves: c.tree.leaves,
                max_depth: c.tree.max_depth,
                tree: c.tree.code.clone(),
                ranks: c.ranks.clone(),
            })
            .collect(),
        tile_failures: proof.tile_failures.iter().map(violation_record).collect(),
        failed_leaves,
        counterexamples: failed
            .iter()
            .take(MAX_COUNTEREXAMPLES)
            .map(|(chart, f)| counterexample(tile, *chart, f))
            .collect(),
    }
}

fn claim_record(claim: &dyn Claim, run: &ClaimRun, req: &Request) -> ClaimRecord {
    let certified = run.certified_tiles();
    ClaimRecord {
        name: claim.name().as_str().into(),
        statement: claim.statement(),
        settings: claim.settings(),
        status: if run.certified() {
            Status::Certified
        } else {
            Status::Failed
        },
        alpha_certified: merge_tiles(&certified),
        tiles: run.tiles.iter().map(|(t, p)| tile_record(*t, p)).collect(),
        consequences: (claim.name() == ClaimName::EnergyLoss && run.certified())
            .then(|| energy_loss_consequences(req)),
    }
}

/// The bound on impacts and time to enter R that the energy-loss claim implies (eq. 26).
fn energy_loss_consequences(req: &Request) -> serde_json::Value {
    let alpha = req.range.interval();
    let cap = model::energy_cap(alpha);
    // The weakest bound over the range, enclosed on 1024 sub-intervals (tighter than one
    // evaluation over the whole range).
    let bound = (0..1024)
        .map(|i| {
            let w = req.range.width() / 1024.0;
            let lo = req.range.lo + w * f64::from(i);
            let hi = if i == 1023 { req.range.hi } else { lo + w };
            req.bound.eval(crate::interval::iv(lo.min(hi), hi))
        })
        .fold(crate::interval::I::EMPTY, |acc, b| acc.convex_hull(b));
    let example_e0 = 10.0 * cap.sup();
    let example = impacts_to_enter_r(example_e0, cap, bound)
        .map(|(n, t)| json!({"initial_energy": example_e0, "impacts": n, "time": t}));
    json!({
        "energy_cap": [cap.inf(), cap.sup()],
        "loss_per_impact_at_least": -bound.sup(),
        "impacts_to_enter_R": "n(E0) = ceil((E0 - E_c) / loss_per_impact_at_least)",
        "time_to_enter_R": "t_R(E0) = 2 sqrt(2 E0) n(E0)  (eq. 26, normalized units)",
        "example": example,
    })
}

/// Runs `verify`: returns the exit code (0 certified, 1 some claim failed).
pub fn run(args: &VerifyArgs) -> Result<i32, Error> {
    let req = parse_request(args)?;
    let pool = crate::cli::thread_pool(args.jobs)?;
    let progress = Progress::new(req.range.width(), req.claims.len(), "impactcert verify");
    let outcomes = pool.install(|| prove(&req, &progress));
    progress.finish();
    let cert = certificate(&req, &outcomes);
    if let Some(path) = &req.out {
        crate::certificate::write_creating_dir(path, &cert.to_bytes())?;
    }
    let all = outcomes.iter().all(|o| o.run.certified());
    match args.format {
        Format::Text => crate::cli::emit(&crate::report::text(&req, &outcomes)),
        Format::Json => crate::cli::emit(&(crate::report::json(&req, &outcomes) + "\n")),
    }
    Ok(if all { 0 } else { 1 })
}
