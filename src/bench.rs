//! `impactcert bench`: the reference runs, timed (best of `repeat`), with boxes per second —
//! the figures the README reports.
//!
//! - the oscillator, all four claims on α ∈ [0, 0.3333333324] (the main job of the README);
//! - the puck at the seed's experiment (α = 0.7, x* = 11, h = 31, poles 0.2–0.5).

use crate::cli::common::{emit, Error};
use crate::run::{self, Request};
use std::time::Instant;

/// One timed run.
struct Timed {
    name: &'static str,
    seconds: f64,
    boxes: u64,
    status: Vec<(String, &'static str)>,
}

fn time(
    name: &'static str,
    repeat: usize,
    f: &dyn Fn() -> Result<run::Outcome, String>,
) -> Result<Timed, Error> {
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..repeat.max(1) {
        let t = Instant::now();
        let out = f().map_err(Error::input)?;
        best = best.min(t.elapsed().as_secs_f64());
        last = Some(out);
    }
    let out = last.ok_or_else(|| Error::input("no run"))?;
    Ok(Timed {
        name,
        seconds: best,
        boxes: out.results.iter().map(|r| r.boxes()).sum(),
        status: out
            .results
            .iter()
            .map(|r| (r.claim.name.clone(), r.status()))
            .collect(),
    })
}

fn default_request(params: crate::cover::Boxd, gain: Option<Vec<Vec<f64>>>) -> Request {
    Request {
        params,
        claims: Vec::new(),
        limits: crate::claim::Limits::DEFAULT,
        tiles: crate::tiling::TileBudget::DEFAULT,
        gain,
        shard: None,
    }
}

/// Runs the benchmark.
pub fn run(jobs: Option<usize>, repeat: usize) -> Result<i32, Error> {
    if repeat == 0 {
        return Err(Error::input("--repeat must be at least 1"));
    }
    if jobs == Some(0) {
        return Err(Error::input("--jobs must be at least 1"));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()
        .map_err(|e| Error::input(e.to_string()))?;
    let osc = crate::cli::verify::model("supremum", "1")?;
    let osc_req = default_request(
        crate::cover::Boxd::new(&[(0.0, crate::cli::common::number("0.3333333324", false, "")?)]),
        None,
    );
    let puck = crate::cli::puck::model(crate::cli::puck::UStar::Derived)?;
    let pparams = crate::cover::Boxd::new(&[(0.7, 0.7), (11.0, 11.0), (31.0, 31.0)]);
    let (a, b) = crate::cli::puck::linearization(&puck, &pparams)?;
    let poles = [[0.2, 0.0], [0.3, 0.0], [0.4, 0.0], [0.5, 0.0]];
    let k = crate::design::poles::place(&a, &b, &poles)
        .map_err(|e| Error::input(e.to_string()))?
        .k;
    let gain: Vec<Vec<f64>> = (0..2)
        .map(|i| (0..4).map(|j| k[(i, j)]).collect())
        .collect();
    let puck_req = default_request(pparams, Some(gain));
    let runs = pool.install(|| -> Result<Vec<Timed>, Error> {
        Ok(vec![
            time(
                "verify (all claims, alpha in [0, 0.3333333324])",
                repeat,
                &|| run::run(&osc, &osc_req, &|_, _, _, _| {}),
            )?,
            time(
                "puck --alpha 0.7 --x 11 --apex 31 --poles 0.2,0.3,0.4,0.5",
                repeat,
                &|| run::run(&puck, &puck_req, &|_, _, _, _| {}),
            )?,
        ])
    })?;
    let mut s = format!(
        "{:<62} {:>9} {:>10} {:>12}  statuses\n",
        "run", "seconds", "boxes", "boxes/s"
    );
    for r in &runs {
        let st: Vec<String> = r.status.iter().map(|(n, s)| format!("{n} {s}")).collect();
        s.push_str(&format!(
            "{:<62} {:>9.3} {:>10} {:>12.0}  {}\n",
            r.name,
            r.seconds,
            r.boxes,
            r.boxes as f64 / r.seconds.max(1e-9),
            st.join(", ")
        ));
    }
    s.push_str(&format!(
        "(best of {repeat}; threads: {})\n",
        pool.current_num_threads()
    ));
    emit(&s);
    Ok(0)
}
