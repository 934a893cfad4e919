//! Command-line interface (clap derive): the doc comments below are the `--help` text.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// Machine-checked stability certificates for hybrid impact maps.
///
/// Exit codes: 0 every claim certified; 1 some claim failed (its counterexample boxes are
/// reported and written into the certificate); 2 bad input or an I/O error (nothing written).
#[derive(Debug, Parser)]
#[command(name = "impactcert", version, about, long_about)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Certify the relaxation-oscillator juggler (ball on a table moving as a lossless bouncing
    /// ball) for every restitution coefficient α of a range.
    ///
    /// Claims: energy-loss (every state of β1 outside R loses at least |ΔE_sup(α)| at impact),
    /// invariance (f̄(R) ⊆ R), contraction (a neighbourhood 𝒦 of e1 in β1 ∩ R with f̄(𝒦) ⊆ 𝒦
    /// and a contraction factor λ < 1), attraction (every orbit from R enters 𝒦; for α > 1/3
    /// refuted by certified periodic orbits). Together they prove e1 globally asymptotically
    /// stable (proofs/README.md). α is an interval: each claim is proved for every α of every
    /// tile, never at samples.
    Verify(VerifyArgs),
    /// Show what a certificate claims, which claims failed and where (counterexample boxes in
    /// sampled and impact coordinates), optionally with a picture of the phase plane.
    ///
    /// Reads relaxation-oscillator certificates (written by `verify`); a puck certificate's
    /// claims are reported by `impactcert puck` itself and re-checked by `impactcheck`.
    ///
    /// Lists every claim and, for each failed tile, its counterexample boxes in sampled
    /// coordinates (β̄, β̄̇) and in impact coordinates (time to collision τc, table and ball
    /// velocity at the impact), the violated inequality with its interval values, and the
    /// certified orbit of the selected tile's first counterexample.
    ///
    /// One tile is selected for the detailed listing and the picture: by default the first
    /// failed tile of the first failed claim, else the first tile of the first claim; --claim
    /// and --alpha choose another.
    ///
    /// Exit codes: 0 every claim of the certificate is certified; 1 some claim failed; 2 the
    /// certificate is missing or not a certificate, a bad option (e.g. --plot FILE.pdf, an
    /// unknown --claim, an --alpha outside the claim's tiles), or the picture could not be
    /// written (nothing is written then).
    Inspect(InspectArgs),
    /// Measure box tests per second for each claim, the wall time of the reference runs
    /// (α ∈ [0, 0.3333] and [0, 0.333332]) and the cost of attraction as α → 1/3.
    Bench(BenchArgs),
    /// Certify the puck juggler (Bühler, Koditschek & Kindlmann 1988) at a task point: fixed
    /// point (Prop. 3.1), Jacobians by AD, controllability (Prop. 3.2, also over parameter
    /// boxes), closed-loop spectrum of the affine law (5), and the certified containment and
    /// attraction radius of a Lyapunov set, with a simulated outer estimate; or map the task
    /// plane (--sweep). See proofs/puck.md.
    ///
    /// Exit codes: 0 all five claims certified; 1 some claim failed (named in the report, with
    /// its counterexamples in the certificate); 2 bad input or an I/O error (nothing written).
    Puck(crate::puck::cli::PuckArgs),
}

/// Refuses an `--out` that exists and is not a directory (before anything is computed).
pub fn check_out_dir(dir: &std::path::Path) -> Result<(), crate::error::Error> {
    if dir.exists() && !dir.is_dir() {
        return Err(crate::error::Error::input(format!(
            "--out {}: not a directory",
            dir.display()
        )));
    }
    Ok(())
}

/// Writes a report to stdout; a closed pipe (e.g. `| head`) is not an error and never a panic.
pub fn emit(s: &str) {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(s.as_bytes()).and_then(|()| out.flush());
}

/// The thread pool of a command: `jobs` workers (default: all cores). `Some(0)` is an input
/// error, so that every command rejects it with the same one line.
pub fn thread_pool(jobs: Option<usize>) -> Result<rayon::ThreadPool, crate::error::Error> {
    if jobs == Some(0) {
        return Err(crate::error::Error::input("--jobs must be at least 1"));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()
        .map_err(|e| crate::error::Error::input(format!("--jobs: {e}")))
}

/// Output format of a command's summary on stdout.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// A table for people.
    Text,
    /// One JSON document for programs.
    Json,
}

/// Arguments of `verify`.
#[derive(Debug, Args)]
pub struct VerifyArgs {
    /// Range of restitution coefficients LO,HI with 0 ≤ LO ≤ HI < 1 (a single point is LO,LO).
    #[arg(
        long,
        value_name = "LO,HI",
        default_value = "0,0.3333",
        allow_hyphen_values = true
    )]
    pub alpha_range: String,

    /// Comma-separated claims to prove: energy-loss, invariance, contraction, attraction
    /// (default: all).
    #[arg(long, value_name = "LIST")]
    pub claims: Option<String>,

    /// Directory the certificate is written to (created if missing). The file is named
    /// oscillator_<LO>_<HI>.json, with the claim names appended when not all are proved.
    #[arg(long, value_name = "DIR", default_value = ".")]
    pub out: PathBuf,

    /// Prove the bound without writing a certificate.
    #[arg(long)]
    pub no_certificate: bool,

    /// Worker threads (default: all cores). The output is the same for any value.
    #[arg(long, allow_negative_numbers = true, value_name = "N")]
    pub jobs: Option<usize>,

    /// Summary format on stdout.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,

    /// Bound B(α) for energy-loss: `supremum` (the true ΔE_sup(α), default), `paper` (the
    /// value printed in the paper's appendix A.3, which is wrong), or a number in the display
    /// units (energy per unit mass, negative: a loss), checked as ΔE ≤ VALUE. A tile is
    /// certified only if B(α) < 0 on all of it (the paper's bound is 0 at α = 0).
    #[arg(
        long,
        value_name = "VALUE",
        default_value = "supremum",
        allow_hyphen_values = true
    )]
    pub energy_loss_bound: String,

    /// Gravity γ of the display units (the proof is in normalized units γ = ρ̇0 = 1).
    #[arg(
        long,
        allow_negative_numbers = true,
        value_name = "G",
        default_value_t = 1.0
    )]
    pub gravity: f64,

    /// Table launch speed ρ̇0 of the display units.
    #[arg(
        long,
        allow_negative_numbers = true,
        value_name = "V",
        default_value_t = 1.0
    )]
    pub table_speed: f64,

    /// Maximum number of box splits from a root to a leaf (at most 64).
    #[arg(long, allow_negative_numbers = true, value_name = "D", default_value_t = crate::prover::DEFAULT_MAX_DEPTH)]
    pub max_depth: u32,

    /// Maximum number of leaves in one box tree; undecided boxes beyond it are reported as
    /// failed (inconclusive), never dropped.
    #[arg(long, allow_negative_numbers = true, value_name = "N", default_value_t = crate::prover::DEFAULT_MAX_BOXES)]
    pub max_boxes: u64,

    /// Maximum number of α tiles proved per claim.
    #[arg(long, allow_negative_numbers = true, value_name = "N", default_value_t = crate::prover::DEFAULT_MAX_TILES)]
    pub max_tiles: usize,

    /// No more α splits for a claim once its proofs so far hold this many boxes in all; the
    /// remaining failed tiles are reported as failed (inconclusive).
    #[arg(long, allow_negative_numbers = true, value_name = "N", default_value_t = crate::prover::DEFAULT_MAX_TOTAL_BOXES)]
    pub max_total_boxes: u64,

    /// α tiles narrower than this are not split again when a claim fails on them.
    #[arg(long, allow_negative_numbers = true, value_name = "W", default_value_t = crate::prover::DEFAULT_MIN_ALPHA_WIDTH)]
    pub min_alpha_width: f64,
}

/// Arguments of `inspect` (its help text is on `Command::Inspect`).
#[derive(Debug, Args)]
pub struct InspectArgs {
    /// The certificate to inspect.
    pub certificate: PathBuf,

    /// Draw the selected tile's phase plane (β̄ horizontal, β̄̇ vertical: 𝒜, β1, β2, ∂β2, R,
    /// 𝒦, e1, e_K, the box cover coloured by how each box was proved, failing boxes and the
    /// counterexample orbit) to FILE.svg or FILE.png. PNG text uses DejaVu Sans
    /// (/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf); without it the PNG has no text.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,

    /// Select this claim (energy-loss, invariance, contraction, …) for the detailed listing and
    /// the picture.
    #[arg(long, value_name = "NAME")]
    pub claim: Option<String>,

    /// Select the tile (of the selected claim) whose α range contains A.
    #[arg(long, allow_negative_numbers = true, value_name = "A")]
    pub alpha: Option<f64>,

    /// Summary format on stdout.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// Arguments of `bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Worker threads (default: all cores).
    #[arg(long, allow_negative_numbers = true, value_name = "N")]
    pub jobs: Option<usize>,

    /// Repetitions of the reference run; the best wall time is reported.
    #[arg(
        long,
        allow_negative_numbers = true,
        value_name = "N",
        default_value_t = 3
    )]
    pub repeat: usize,

    /// Summary format on stdout.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}
