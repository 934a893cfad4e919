//! The command line (clap derive): the doc comments below are the `--help` text, the man page
//! and the shell completions (`completions`, `man`), all from these definitions.
//!
//! Exit codes (`main`): 0 every claim certified; 1 some claim refuted (a certified
//! counterexample); 2 a usage or input error, nothing written; 3 some claim undecided (a
//! limit or a missing rule stopped it) and none refuted.

pub mod common;
pub mod inspect;
pub mod merge;
pub mod prove;
pub mod puck;
pub mod report;
pub mod task_map;
pub mod verify;

use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// Machine-checked stability proofs for hybrid impact maps.
///
/// A model file describes an impact map as data (models/*.toml, proofs/model-format.md);
/// `prove` proves its claims for every parameter of a box (interval arithmetic, adaptive box
/// covers, never samples) and writes a certificate that `impactcheck` re-validates
/// independently. `verify` and `puck` are the two seed systems with their own options.
///
/// Exit codes: 0 every claim certified; 1 some claim refuted (a certified counterexample);
/// 2 a usage or input error (nothing written); 3 some claim undecided (a limit or a missing
/// rule stopped it, named in the report) and none refuted.
#[derive(Debug, Parser)]
#[command(
    name = "impactcert",
    version,
    about,
    long_about,
    arg_required_else_help = true
)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Prove the claims of a model file over a box of parameters.
    ///
    /// Every parameter is an interval (`--param NAME=LO,HI`, or NAME=X for a point): each claim
    /// is proved for every parameter value of every certified tile. The report lists, per claim,
    /// where it is certified, refuted (with a certified counterexample) and undecided (with the
    /// limit or rule that stopped it).
    Prove(prove::ProveArgs),
    /// The relaxation-oscillator juggler (models/oscillator.toml) over a range of the
    /// restitution α: energy-loss, invariance, contraction and attraction prove e1 globally
    /// asymptotically stable on [0, 0.3333333324] (proofs/README.md); on [0.333333334, 0.99]
    /// attraction is refuted by certified period-2 orbits.
    Verify(verify::VerifyArgs),
    /// The puck juggler (models/puck.toml) at a task point: the fixed point (Proposition 3.1),
    /// controllability (Proposition 3.2, also over parameter boxes), the spectrum of the closed
    /// loop with a placed gain, the certified invariant and contracting Lyapunov ellipsoids and
    /// a certified basin; or, with --sweep, a map of task-plane cells, each certified for every
    /// task point in it.
    Puck(puck::PuckArgs),
    /// Show what a certificate claims and where each outcome holds, with the undecided and
    /// refuted boxes, optionally with a picture of a cover (--plot FILE.png or .svg).
    Inspect(inspect::InspectArgs),
    /// Merge the partial certificates of a sharded run (`--shard I/N`) into the certificate the
    /// unsharded run writes, byte for byte.
    Merge(merge::MergeArgs),
    /// Measure the reference runs (wall time, boxes per second).
    Bench(prove::BenchArgs),
    /// Print shell completions for bash, zsh or fish.
    Completions {
        /// The shell.
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
    /// Write the man pages (impactcert.1 and one per command) into a directory.
    Man {
        /// The directory.
        #[arg(default_value = ".")]
        dir: PathBuf,
    },
}

/// Runs a command; `Ok` holds the exit code.
pub fn run(cli: Cli) -> Result<i32, common::Error> {
    match cli.command {
        Command::Prove(a) => prove::run(&a),
        Command::Verify(a) => verify::run(&a),
        Command::Puck(a) => puck::run(&a),
        Command::Inspect(a) => inspect::run(&a),
        Command::Merge(a) => merge::run(&a),
        Command::Bench(a) => prove::bench(&a),
        Command::Completions { shell } => {
            let mut cmd = <Cli as clap::CommandFactory>::command();
            let mut out = Vec::new();
            clap_complete::generate(shell, &mut cmd, "impactcert", &mut out);
            common::emit(&String::from_utf8_lossy(&out));
            Ok(0)
        }
        Command::Man { dir } => {
            let cmd = <Cli as clap::CommandFactory>::command();
            std::fs::create_dir_all(&dir).map_err(|e| common::Error::io(&dir, e))?;
            clap_mangen::generate_to(cmd, &dir).map_err(|e| common::Error::io(&dir, e))?;
            common::emit(&format!("man pages written to {}\n", dir.display()));
            Ok(0)
        }
    }
}
