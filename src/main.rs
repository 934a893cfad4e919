//! The `impactcert` binary: parses the command line and maps results to exit codes
//! (0 certified, 1 some claim failed, 2 bad input or I/O error).

use clap::Parser;
use impactcert::cli::{Cli, Command};

fn main() {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version: print as clap formats them, exit 0.
            let _ = e.print();
            std::process::exit(0);
        }
        Err(e) => {
            // A usage error: one line, exit 2.
            let text = e.to_string();
            let first = text.lines().next().unwrap_or("invalid command line");
            eprintln!("impactcert: {}", first.trim_start_matches("error: "));
            std::process::exit(2);
        }
    };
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
