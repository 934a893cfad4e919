//! `impactcert verify`: the relaxation-oscillator juggler, models/oscillator.toml over a range of
//! α. The energy-loss bound may be replaced by the paper's (wrong) value or a constant; the
//! model then proved is that variant, carried in the certificate as always.

use super::common::{self, Error, RunArgs};
use super::prove::execute;
use crate::model::file::expression;
use crate::model::Model;
use clap::Args;
use rug::Rational;

/// The oscillator's model file, as shipped.
pub const MODEL: &str = include_str!("../../models/oscillator.toml");

/// The paper's appendix A.3 value of ΔE_sup (wrong: `proofs/paper-errata.md`).
pub const PAPER_BOUND: &str =
    "(-(1 + alpha)/(1 - alpha) + 1 + alpha - sqrt(2*(1 + alpha))*alpha/(1 - alpha))*(1 + alpha)";

/// Arguments of `verify`.
#[derive(Debug, Args)]
pub struct VerifyArgs {
    /// Range LO,HI of the restitution α, 0 ≤ LO ≤ HI < 1 (a point: LO,LO or a single value); the
    /// default contains [0, 1/3 − 10⁻⁹], the range of the theorem (proofs/README.md).
    #[arg(
        long,
        value_name = "LO,HI",
        default_value = "0,0.3333333324",
        allow_hyphen_values = true
    )]
    pub alpha_range: String,
    /// Comma-separated claims: energy-loss, invariance, contraction, attraction (default all).
    #[arg(long, value_name = "LIST")]
    pub claims: Option<String>,
    /// The energy-loss bound B(α): `supremum` (ΔE_sup, the exact supremum, default), `paper`
    /// (the paper's appendix A.3 value, which is wrong), or a negative number in display units
    /// (energy per unit mass), proved as ΔE ≤ VALUE. A tile is certified only where B(α) < 0.
    #[arg(
        long,
        value_name = "VALUE",
        default_value = "supremum",
        allow_hyphen_values = true
    )]
    pub energy_loss_bound: String,
    /// Table launch speed ρ̇0 in display units (energies scale as ρ̇0²; the proof is in normalized
    /// units, proofs/scaling.md).
    #[arg(long, value_name = "V", default_value = "1")]
    pub table_speed: String,
    #[command(flatten)]
    pub run: RunArgs,
}

/// The oscillator model with the energy-loss bound chosen by `bound` and `speed` (display).
pub fn model(bound: &str, speed: &str) -> Result<Model, Error> {
    let mut m = crate::model::file::read(MODEL)
        .map_err(|e| Error::input(format!("models/oscillator.toml: {e}")))?;
    let expr = match bound {
        "supremum" => return Ok(m),
        "paper" => PAPER_BOUND.to_string(),
        value => {
            let v = crate::model::parse::decimal(value.trim_start_matches('-'))
                .map(|r| if value.starts_with('-') { -r } else { r })
                .ok_or_else(|| {
                    Error::input(format!(
                        "--energy-loss-bound: '{value}' is neither supremum, paper nor a number"
                    ))
                })?;
            if v >= 0 {
                return Err(Error::input(
                    "--energy-loss-bound: a bound ≥ 0 states no loss; give a negative number",
                ));
            }
            let s = crate::model::parse::decimal(speed)
                .filter(|s| *s > 0)
                .ok_or_else(|| Error::input("--table-speed must be a positive number"))?;
            // Energies per unit mass scale as ρ̇0²: the normalized bound is VALUE/ρ̇0², exactly.
            let b = &v / Rational::from(&s * &s);
            format!("{}/{}", b.numer(), b.denom())
        }
    };
    let claim = m
        .claims
        .iter_mut()
        .find(|c| c.name == "energy-loss")
        .ok_or_else(|| Error::input("the oscillator model has no energy-loss claim"))?;
    claim.settings.remove("peak");
    claim
        .settings
        .insert("bound".into(), toml::Value::String(expr.clone()));
    expression(&expr, "--energy-loss-bound").map_err(|e| Error::input(e.to_string()))?;
    Ok(m)
}

/// Runs `verify`.
pub fn run(a: &VerifyArgs) -> Result<i32, Error> {
    let m = model(&a.energy_loss_bound, &a.table_speed)?;
    let (lo, hi) = common::interval(&a.alpha_range, "--alpha-range")?;
    let params = common::parameter_box(&m, &[("alpha".into(), (lo, hi))])?;
    let req = a
        .run
        .request(params, common::claim_list(a.claims.as_deref()), None)?;
    execute(&m, &req, &a.run, serde_json::Value::Null, &[])
}
