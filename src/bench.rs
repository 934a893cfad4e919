//! `impactcert bench`: the throughput of each claim (box tests per second, counting every box
//! the prover examined, also in tiles it later split) and the wall time of the reference runs
//! `verify --alpha-range 0,0.3333` and `verify --alpha-range 0,0.333332` (all claims, no
//! certificate), plus the cost of the attraction claim on tiles [1/3 − 2ε, 1/3 − ε] as ε → 0.
//! `cargo bench` runs the same measurement.

use crate::alpha::AlphaTile;
use crate::claims::energy_loss::EnergyLossBound;
use crate::claims::ClaimName;
use crate::cli::{BenchArgs, Format};
use crate::error::Error;
use crate::prover::{run_claim, Options, Progress};
use crate::verify::make_claim;
use serde::Serialize;
use serde_json::json;
use std::time::Instant;

/// One claim's measurement on one range.
#[derive(Clone, Debug, Serialize)]
pub struct ClaimBench {
    /// The claim.
    pub name: &'static str,
    /// Leaves of the final certificate.
    pub leaves: u64,
    /// Box tests run.
    #[serde(rename = "box_tests")]
    pub examined: u64,
    /// Best wall time in seconds.
    pub seconds: f64,
}

/// One reference run.
#[derive(Clone, Debug, Serialize)]
pub struct RangeBench {
    /// The α range.
    pub alpha_range: [f64; 2],
    /// Per claim.
    pub claims: Vec<ClaimBench>,
    /// Best wall time of all claims together, in seconds.
    pub wall_seconds: f64,
}

/// The reference α ranges (issues 2 and 4).
pub const REFERENCE_RANGES: [(f64, f64); 2] = [(0.0, 0.3333), (0.0, 0.333332)];

fn run_range(range: AlphaTile, claims: &[ClaimName], repeat: usize) -> RangeBench {
    let mut best: Vec<ClaimBench> = Vec::new();
    let mut best_wall = f64::INFINITY;
    for _ in 0..repeat.max(1) {
        let start = Instant::now();
        let runs: Vec<ClaimBench> = claims
            .iter()
            .map(|&name| {
                let claim = make_claim(name, EnergyLossBound::Supremum);
                let run = run_claim(
                    claim.as_ref(),
                    range,
                    Options::default(),
                    &Progress::hidden(),
                );
                ClaimBench {
                    name: name.as_str(),
                    leaves: run.boxes(),
                    examined: run.examined,
                    seconds: run.seconds,
                }
            })
            .collect();
        best_wall = best_wall.min(start.elapsed().as_secs_f64());
        if best.is_empty() {
            best = runs;
        } else {
            for (b, r) in best.iter_mut().zip(runs) {
                b.seconds = b.seconds.min(r.seconds);
            }
        }
    }
    RangeBench {
        alpha_range: [range.lo, range.hi],
        claims: best,
        wall_seconds: best_wall,
    }
}

/// Measures every claim on the reference ranges and attraction near 1/3, best of `repeat`.
pub fn measure(repeat: usize) -> (Vec<RangeBench>, Vec<RangeBench>) {
    let reference = REFERENCE_RANGES
        .iter()
        .map(|&(lo, hi)| run_range(AlphaTile { lo, hi }, &ClaimName::ALL, repeat))
        .collect();
    let near_third = (2..=6)
        .map(|k| {
            let eps = 10f64.powi(-k);
            let tile = AlphaTile {
                lo: 1.0 / 3.0 - 2.0 * eps,
                hi: 1.0 / 3.0 - eps,
            };
            run_range(tile, &[ClaimName::Attraction], repeat)
        })
        .collect();
    (reference, near_third)
}

fn per_second(examined: u64, seconds: f64) -> f64 {
    examined as f64 / seconds.max(1e-9)
}

/// The human-readable bench report.
pub fn text(reference: &[RangeBench], near_third: &[RangeBench], threads: usize) -> String {
    let mut s = String::new();
    for r in reference {
        s.push_str(&format!(
            "verify --alpha-range {},{} (all claims), {threads} threads\n",
            r.alpha_range[0], r.alpha_range[1]
        ));
        s.push_str(&format!(
            "  {:<12} {:>9} {:>11} {:>9} {:>14}\n",
            "claim", "leaves", "box tests", "seconds", "tests/second"
        ));
        for c in &r.claims {
            s.push_str(&format!(
                "  {:<12} {:>9} {:>11} {:>9.4} {:>14.0}\n",
                c.name,
                c.leaves,
                c.examined,
                c.seconds,
                per_second(c.examined, c.seconds)
            ));
        }
        s.push_str(&format!("  wall time: {:.3} s\n", r.wall_seconds));
    }
    s.push_str("attraction on [1/3 − 2ε, 1/3 − ε]\n");
    s.push_str(&format!(
        "  {:<8} {:>9} {:>11} {:>9}\n",
        "ε", "leaves", "box tests", "seconds"
    ));
    for r in near_third {
        let c = &r.claims[0];
        let eps = 1.0 / 3.0 - r.alpha_range[1];
        s.push_str(&format!(
            "  {:<8.0e} {:>9} {:>11} {:>9.4}\n",
            eps, c.leaves, c.examined, c.seconds
        ));
    }
    s
}

/// Runs `bench`.
pub fn run(args: &BenchArgs) -> Result<i32, Error> {
    if args.repeat == 0 {
        return Err(Error::input("--repeat must be at least 1"));
    }
    let pool = crate::cli::thread_pool(args.jobs)?;
    let threads = pool.current_num_threads();
    let (reference, near_third) = pool.install(|| measure(args.repeat));
    match args.format {
        Format::Text => crate::cli::emit(&text(&reference, &near_third, threads)),
        Format::Json => {
            let doc = json!({
                "threads": threads,
                "repeat": args.repeat,
                "reference": reference,
                "attraction_near_one_third": near_third,
            });
            crate::cli::emit(&(serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n"));
        }
    }
    Ok(0)
}
