//! `impactcert bench`: the throughput of each claim's box test (boxes per second) and the wall
//! time of the reference run `verify --alpha-range 0,0.3333` (all claims, no certificate).
//! `cargo bench` runs the same measurement.

use crate::alpha::AlphaTile;
use crate::claims::energy_loss::EnergyLossBound;
use crate::claims::{ClaimName, Limits};
use crate::cli::{BenchArgs, Format};
use crate::error::Error;
use crate::prover::{run_claim, Options, Progress};
use crate::verify::make_claim;
use serde_json::json;
use std::time::Instant;

/// One claim's measurement.
#[derive(Clone, Debug)]
pub struct ClaimBench {
    /// The claim.
    pub name: ClaimName,
    /// Leaves proved.
    pub boxes: u64,
    /// Best wall time in seconds.
    pub seconds: f64,
}

/// The reference α range.
pub const REFERENCE_RANGE: (f64, f64) = (0.0, 0.3333);

/// Measures every claim on the reference range, best of `repeat` runs.
pub fn measure(repeat: usize) -> (Vec<ClaimBench>, f64) {
    let range = AlphaTile {
        lo: REFERENCE_RANGE.0,
        hi: REFERENCE_RANGE.1,
    };
    let opts = Options {
        limits: Limits {
            max_depth: 56,
            max_leaves: 1 << 20,
            alpha_splittable: true,
        },
        min_alpha_width: 1.0 / 16777216.0,
        max_tiles: 65536,
        max_total_boxes: 1 << 24,
    };
    let mut best: Vec<ClaimBench> = Vec::new();
    let mut best_total = f64::INFINITY;
    for _ in 0..repeat.max(1) {
        let start = Instant::now();
        let runs: Vec<ClaimBench> = ClaimName::ALL
            .iter()
            .map(|&name| {
                let claim = make_claim(name, EnergyLossBound::Supremum);
                let run = run_claim(claim.as_ref(), range, opts, &Progress::hidden());
                ClaimBench {
                    name,
                    boxes: run.boxes(),
                    seconds: run.seconds,
                }
            })
            .collect();
        let total = start.elapsed().as_secs_f64();
        if best.is_empty() {
            best = runs;
        } else {
            for (b, r) in best.iter_mut().zip(runs) {
                b.seconds = b.seconds.min(r.seconds);
            }
        }
        best_total = best_total.min(total);
    }
    (best, best_total)
}

/// Runs `bench`.
pub fn run(args: &BenchArgs) -> Result<i32, Error> {
    if args.jobs == Some(0) {
        return Err(Error::input("--jobs must be at least 1"));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
        .build()
        .map_err(|e| Error::input(format!("--jobs: {e}")))?;
    let threads = pool.current_num_threads();
    let (claims, total) = pool.install(|| measure(args.repeat));
    match args.format {
        Format::Text => {
            println!(
                "verify --alpha-range {},{} (all claims), {threads} threads, best of {}",
                REFERENCE_RANGE.0,
                REFERENCE_RANGE.1,
                args.repeat.max(1)
            );
            println!(
                "{:<12} {:>10} {:>10} {:>14}",
                "claim", "boxes", "seconds", "boxes/second"
            );
            for c in &claims {
                println!(
                    "{:<12} {:>10} {:>10.4} {:>14.0}",
                    c.name.as_str(),
                    c.boxes,
                    c.seconds,
                    c.boxes as f64 / c.seconds.max(1e-9)
                );
            }
            println!("wall time of the reference run: {total:.3} s");
        }
        Format::Json => {
            let doc = json!({
                "threads": threads,
                "wall_seconds": total,
                "claims": claims.iter().map(|c| json!({
                    "name": c.name.as_str(),
                    "boxes": c.boxes,
                    "seconds": c.seconds,
                    "boxes_per_second": c.boxes as f64 / c.seconds.max(1e-9),
                })).collect::<Vec<_>>(),
            });
            println!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
        }
    }
    Ok(0)
}
