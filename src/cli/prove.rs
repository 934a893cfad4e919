//! `impactcert prove MODEL`: the generic command, and `bench`.

use super::common::{self, emit, Error, Progress, RunArgs};
use super::report;
use crate::model::Model;
use crate::run::{self, Request};
use clap::Args;
use std::path::{Path, PathBuf};

/// Arguments of `prove`.
#[derive(Debug, Args)]
pub struct ProveArgs {
    /// The model file (TOML, proofs/model-format.md).
    pub model: PathBuf,
    /// A parameter's range NAME=LO,HI (or NAME=X), once per parameter. Decimals are read
    /// exactly and rounded outward, so the proved box contains them.
    #[arg(long = "param", value_name = "NAME=LO,HI", allow_hyphen_values = true)]
    pub params: Vec<String>,
    /// Comma-separated claims to prove (default: all of the model's).
    #[arg(long, value_name = "LIST")]
    pub claims: Option<String>,
    #[command(flatten)]
    pub run: RunArgs,
}

/// Reads a model file.
pub fn load(path: &Path) -> Result<Model, Error> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    crate::model::file::read(&text).map_err(|e| Error::input(format!("{}: {e}", path.display())))
}

/// Parses `NAME=LO,HI`.
pub fn param_setting(s: &str) -> Result<(String, (f64, f64)), Error> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| Error::input(format!("--param '{s}': expected NAME=LO,HI")))?;
    Ok((
        name.trim().to_string(),
        common::interval(value, &format!("--param {}", name.trim()))?,
    ))
}

/// The certificate file name of a request: the model, each parameter's range, the claims.
pub fn certificate_name(model: &Model, req: &Request, all_claims: bool) -> String {
    let mut s = model.name.clone();
    for (d, p) in model.parameters.iter().enumerate() {
        let (lo, hi) = (req.params.lo[d], req.params.hi[d]);
        if lo == hi {
            s.push_str(&format!(
                "_{}-{}",
                p.var.name,
                common::name_number(lo, true)
            ));
        } else {
            let (a, b) = (
                common::name_number(lo, true),
                common::name_number(hi, false),
            );
            if a == b {
                s.push_str(&format!("_{}-{a}", p.var.name));
            } else {
                s.push_str(&format!("_{}-{a}-{b}", p.var.name));
            }
        }
    }
    if !all_claims {
        s.push('_');
        s.push_str(&req.claims.join("_"));
    }
    if let Some((i, n)) = req.shard {
        s.push_str(&format!("_shard-{i}-of-{n}"));
    }
    s.push_str(".json");
    s
}

/// A request ready to be proved: its claims expanded by those they rest on, the output
/// checked writable (and not a different request's certificate) before anything is proved.
pub struct Plan {
    /// The request, claims expanded.
    pub req: Request,
    /// Where the certificate goes (none: `--no-certificate`).
    pub path: Option<PathBuf>,
    claims: usize,
}

/// Checks a request against its model, its run options and its output directory ([`Plan`]).
pub fn plan(model: &Model, req: &Request, args: &RunArgs) -> Result<Plan, Error> {
    let all = crate::claim::Claim::all(model).map_err(|e| Error::input(e.to_string()))?;
    for n in &req.claims {
        if crate::claim::Claim::find(&all, n).is_none() {
            return Err(Error::input(format!(
                "the model has no claim '{n}' (it has: {})",
                all.iter()
                    .map(|c| c.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
    }
    let all_claims = req.claims.is_empty() || req.claims.len() == all.len();
    let name = certificate_name(model, req, all_claims);
    // The claims the chosen ones are stated in terms of are proved and carried too.
    let mut expanded = req.clone();
    if !req.claims.is_empty() {
        expanded.claims = run::with_dependencies(&all, &req.claims);
    }
    let req = expanded;
    if req.gain.is_none() {
        let chosen: Vec<&crate::claim::Claim> = if req.claims.is_empty() {
            all.iter().collect()
        } else {
            all.iter()
                .filter(|c| req.claims.contains(&c.name))
                .collect()
        };
        if let Some(c) = chosen.iter().find(|c| c.closed_loop()) {
            return Err(Error::input(format!(
                "claim {} is about the closed loop (loop = \"closed\") and needs a feedback gain, which `prove` cannot take yet (`impactcert puck` places one); choose other claims with --claims",
                c.name
            )));
        }
    }
    // A bad --jobs is an input error before anything is written.
    args.threads()?;
    let hash = crate::model::canonical::hash(&crate::model::canonical::model(model));
    let names: Vec<String> = if req.claims.is_empty() {
        all.iter().map(|c| c.name.clone()).collect()
    } else {
        req.claims.clone()
    };
    // What the certificate's `request` will be, for the overwrite check.
    let path = if args.no_certificate {
        None
    } else {
        let request = crate::cert::request(&req.params, &names, run::budgets(&req), None);
        let specs: Vec<serde_json::Value> = names
            .iter()
            .filter_map(|n| crate::claim::Claim::find(&all, n))
            .map(|c| c.spec_json(model))
            .collect();
        Some(common::prepare_output(
            &args.out,
            &name,
            &hash,
            &request,
            &specs,
            req.gain.as_ref(),
            args.force,
        )?)
    };
    Ok(Plan {
        req,
        path,
        claims: names.len(),
    })
}

/// Proves a planned request (progress on stderr, each claim's name after `label`) and writes
/// its certificate.
pub fn prove(
    model: &Model,
    plan: &Plan,
    args: &RunArgs,
    label: &str,
) -> Result<run::Outcome, Error> {
    let pool = args.pool()?;
    let progress = Progress::new(
        plan.claims,
        args.quiet || args.format == common::Format::Json,
    );
    let claim_index = std::sync::Mutex::new(Vec::<String>::new());
    let outcome = pool
        .install(|| {
            run::run(model, &plan.req, &|claim, tiles, boxes, share| {
                let index = {
                    let mut seen = claim_index.lock().unwrap_or_else(|e| e.into_inner());
                    match seen.iter().position(|c| c == claim) {
                        Some(i) => i,
                        None => {
                            seen.push(claim.to_string());
                            seen.len() - 1
                        }
                    }
                };
                progress.update(index, &format!("{label}{claim}"), tiles, boxes, share);
            })
        })
        .map_err(Error::input)?;
    progress.finish();
    if let Some(p) = &plan.path {
        let text =
            serde_json::to_string(&outcome.certificate).map_err(|e| Error::input(e.to_string()))?;
        crate::cert::write_atomic(p, &text).map_err(|e| Error::io(p, e))?;
    }
    Ok(outcome)
}

/// Runs a request on a model and writes its certificate and report; returns the exit code.
pub fn execute(
    model: &Model,
    req: &Request,
    args: &RunArgs,
    extra: serde_json::Value,
    headlines: &[report::Headline],
) -> Result<i32, Error> {
    let plan = plan(model, req, args)?;
    let outcome = prove(model, &plan, args, "")?;
    emit(&report::render(
        model,
        &plan.req.params,
        &outcome,
        plan.path.as_deref(),
        args.format,
        extra,
        headlines,
    ));
    Ok(report::exit_code(&outcome))
}

/// Runs `prove`.
pub fn run(a: &ProveArgs) -> Result<i32, Error> {
    let model = load(&a.model)?;
    let settings = a
        .params
        .iter()
        .map(|s| param_setting(s))
        .collect::<Result<Vec<_>, _>>()?;
    let params = common::parameter_box(&model, &settings)?;
    let req = a
        .run
        .request(params, common::claim_list(a.claims.as_deref()), None)?;
    execute(&model, &req, &a.run, serde_json::Value::Null, &[])
}

/// Arguments of `bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Repetitions of each reference run; the best wall time is reported.
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub repeat: usize,
}

/// Runs `bench`.
pub fn bench(a: &BenchArgs) -> Result<i32, Error> {
    crate::bench::run(a.jobs, a.repeat)
}
