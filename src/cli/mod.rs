//! The command-line front end: argument parsing (clap) and one module per command. Each
//! command reads its inputs, calls the library, and reports; failures print one message and
//! exit non-zero without leaving files behind.

mod modes;
mod progress;
mod run;
mod study;

use crate::study::engine::Shard;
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
        /// Run instance K of the scenario's [study] exactly (same inputs, errors, inclusions)
        /// and also write run_stats.parquet, its study row.
        #[arg(long, value_name = "K")]
        study_instance: Option<u64>,
        /// With --study-instance: the study's instance count (matters for lhs).
        #[arg(long, value_name = "N", requires = "study_instance")]
        instances: Option<u64>,
    },
    /// Run the scenario's [study]: one Parquet row per instance plus summaries.
    Study {
        /// Scenario file (TOML) with a [study] section.
        scenario: PathBuf,
        /// Output directory: DIR/instances/part-K-of-N.parquet, DIR/summary.parquet,
        /// DIR/exceedance.parquet.
        #[arg(long)]
        out: PathBuf,
        /// Override the study's instance count.
        #[arg(long)]
        instances: Option<u64>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Run only the instances i with i mod N = K, into part-K-of-N.parquet.
        #[arg(long, value_name = "K/N", value_parser = parse_shard)]
        shard: Option<Shard>,
        /// Instances per chunk (one Parquet row group each).
        #[arg(long, default_value_t = 256)]
        chunk: usize,
        /// Replace this shard's existing part file.
        #[arg(long)]
        force: bool,
    },
    /// Check that all parts of a sharded study are present and write its summaries.
    Summarize {
        /// The study's output directory.
        dir: PathBuf,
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
        Command::Run {
            scenario,
            out,
            force,
            study_instance: None,
            ..
        } => run::run(&scenario, &out, force),
        Command::Run {
            scenario,
            out,
            force,
            study_instance: Some(k),
            instances,
        } => run::run_study_instance(&scenario, &out, force, k, instances),
        Command::Modes { scenario } => modes::modes(&scenario),
        Command::Study {
            scenario,
            out,
            instances,
            threads,
            shard,
            chunk,
            force,
        } => study::study(&study::StudyArgs {
            scenario: &scenario,
            out: &out,
            instances,
            threads,
            shard: shard.unwrap_or(Shard::ALL),
            chunk,
            force,
        }),
        Command::Summarize { dir } => study::summarize(&dir),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", message(&e));
            ExitCode::FAILURE
        }
    }
}

fn parse_shard(text: &str) -> Result<Shard, String> {
    Shard::parse(text)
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
