//! The command-line front end: argument parsing (clap) and one module per command. Each
//! command reads its inputs, calls the library, and reports; failures print one message and
//! exit non-zero without leaving files behind.

mod modes;
mod progress;
mod run;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Reliability studies of the drum drive of a long-wall coal shearer.
#[derive(Parser)]
#[command(name = "drumdrive", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Integrate one scenario and write DIR/timeseries.parquet.
    Run {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output directory (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Replace an existing timeseries.parquet.
        #[arg(long)]
        force: bool,
    },
    /// Print the natural frequencies of the linearised system, the mesh frequency and the RK4
    /// step limits.
    Modes {
        /// Scenario file (TOML).
        scenario: PathBuf,
    },
}

/// Parses the command line and runs the command.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run { scenario, out, force } => run::run(&scenario, &out, force),
        Command::Modes { scenario } => modes::modes(&scenario),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", message(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes, each cause once (some messages already quote their cause).
fn message(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let part = cause.to_string();
        if !text.contains(&part) {
            if !text.is_empty() {
                text.push_str(": ");
            }
            text.push_str(&part);
        }
    }
    text
}
