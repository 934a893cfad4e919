//! The `impactcert` binary: parses the command line and maps results to exit codes
//! (0 certified, 1 some claim failed, 2 bad input or I/O error).

use clap::Parser;
use impactcert::cli::{Cli, Command};

fn main() {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Verify(args) => impactcert::verify::run(args),
        Command::Inspect(args) => impactcert::inspect::run(args),
        Command::Bench(args) => impactcert::bench::run(args),
        Command::Puck(args) => impactcert::puck::cli::run(args),
    };
    match result {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("impactcert: {e}");
            std::process::exit(e.exit_code());
        }
    }
}
