//! The command-line front end: argument parsing (clap) and one module per command. Each
//! command reads its inputs, calls the library, and reports; failures print one message and
//! exit non-zero without leaving files behind (2 for adapter or device errors).

mod adapters;
mod backend;
mod modes;
mod progress;
mod report;
mod run;
mod study;
mod validate;

use crate::backends::BackendError;
use crate::study::execute::{parse_chunk, parse_threads, StudyOptions};
use crate::study::shard::Shard;
use backend::{BackendOptions, PrecisionArg};
use clap::error::ErrorKind;
use clap::{CommandFactory, Parser, Subcommand};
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
    /// Integrate one scenario and write DIR/timeseries.parquet (and spectra.parquet with [fatigue]).
    Run {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output directory (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Replace existing output files.
        #[arg(long)]
        force: bool,
        /// Run instance K of the scenario's [study] exactly (same inputs, errors, inclusions)
        /// and also write run_stats.parquet, its study row.
        #[arg(long, value_name = "K")]
        study_instance: Option<u64>,
        /// With --study-instance: the study's instance count (matters for lhs).
        #[arg(long, value_name = "N", requires = "study_instance")]
        instances: Option<u64>,
        /// With --study-instance: the outside design the study was placed by.
        #[arg(long, value_name = "FILE", requires = "study_instance", conflicts_with = "instances")]
        design: Option<PathBuf>,
        /// With --study-instance of a study with design = "subset": its output directory,
        /// whose part holds evaluation K's latent uniforms.
        #[arg(long, value_name = "DIR", requires = "study_instance", conflicts_with_all = ["instances", "design"])]
        study_dir: Option<PathBuf>,
        /// No progress and no report: only warnings and errors (on stderr).
        #[arg(long)]
        quiet: bool,
        #[command(flatten)]
        backend: BackendOptions,
    },
    /// Print the natural frequencies of the linearised system, the mesh frequency and the RK4
    /// step limits; with --campbell also draw the Campbell diagram and list its crossings.
    Modes {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Draw the Campbell diagram (natural frequencies at mean mesh stiffness against motor
        /// speed from standstill to synchronous, with mesh orders 1–6 and the motor and sun
        /// rotation orders) to FILE, 1200 × 800 px, .png or .svg, and list every crossing.
        #[arg(long, value_name = "FILE")]
        campbell: Option<PathBuf>,
    },
    /// Run the scenario's [study]: one Parquet row per instance plus summaries.
    Study {
        /// Scenario file (TOML) with a [study] section.
        scenario: PathBuf,
        /// Output directory: DIR/instances/part-K-of-N.parquet, DIR/summary.parquet,
        /// DIR/exceedance.parquet (and DIR/spectra.parquet with [fatigue]).
        #[arg(long)]
        out: PathBuf,
        /// Override the study's instance count.
        #[arg(long)]
        instances: Option<u64>,
        /// Place the instances by an outside design: a Parquet or CSV table whose columns are
        /// dotted parameter paths (one instance per row; the file sets the count).
        #[arg(long, value_name = "FILE", conflicts_with = "instances")]
        design: Option<PathBuf>,
        /// Worker threads, 1 to 8 × the available cores (default: all cores).
        #[arg(long, value_parser = parse_threads)]
        threads: Option<usize>,
        /// Run only the instances i with i mod N = K, into part-K-of-N.parquet.
        /// `auto`: K from SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX, N from --shards or
        /// DRUMDRIVE_SHARDS.
        #[arg(long, value_name = "K/N", value_parser = parse_shard)]
        shard: Option<ShardArg>,
        /// With --shard auto: the number of shards N (the task index is K).
        #[arg(long, value_name = "N", requires = "shard")]
        shards: Option<u64>,
        /// Instances per chunk (one backend batch), 1 to 65536; default 256 on the CPU, the
        /// device's largest on the GPU.
        #[arg(long, value_parser = parse_chunk)]
        chunk: Option<usize>,
        /// Replace this shard's existing part file.
        #[arg(long)]
        force: bool,
        /// For a scheduler's re-run task: exit 0 without integrating when this shard's files
        /// are complete for this study; remove what dead tasks left; redo an incomplete shard.
        #[arg(long, conflicts_with = "force")]
        resume: bool,
        /// Check everything, print the instance-steps this shard would integrate and the time
        /// at a rate measured on a short probe here, and write nothing.
        #[arg(long, conflicts_with_all = ["resume", "force"])]
        dry_run: bool,
        /// No progress and no summary: only warnings and errors (on stderr).
        #[arg(long)]
        quiet: bool,
        #[command(flatten)]
        backend: BackendOptions,
    },
    /// Check that the parts of a sharded study form one complete study and write its summaries.
    Summarize {
        /// The study's output directory.
        dir: PathBuf,
        /// Accept parts computed differently (backend, precision, adapter, driver, shaders:
        /// drumdrive.compute_id); the summaries then say drumdrive.mixed = true.
        #[arg(long)]
        allow_mixed: bool,
    },
    /// Compare two studies of the same seed and instance count that differ in the design,
    /// instance by instance: paired mean differences B − A and McNemar's exact test per
    /// threshold, to stdout and FILE.
    Compare {
        /// Study A's output directory.
        a: PathBuf,
        /// Study B's output directory.
        b: PathBuf,
        /// Where to write the table.
        #[arg(long, default_value = "compare.parquet")]
        out: PathBuf,
    },
    /// Run study instances 0…N−1 on the CPU reference and on the GPU and compare them
    /// statistic by statistic. Exit 0 pass, 1 tolerance failure, 2 adapter or device error.
    Validate {
        /// Scenario file (TOML) with a [study] section.
        scenario: PathBuf,
        /// Instances to compare.
        #[arg(long, default_value_t = 256)]
        instances: u64,
        /// Shader arithmetic (default f32).
        #[arg(long, value_enum)]
        precision: Option<PrecisionArg>,
        /// GPU adapter: an index or a name fragment of `drumdrive adapters`.
        #[arg(long)]
        adapter: Option<String>,
        /// Also write the table as Parquet.
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress and no report: only the exit code, warnings and errors.
        #[arg(long)]
        quiet: bool,
    },
    /// List the GPU adapters wgpu finds.
    Adapters,
    /// Draw the figures of what `run` or `study` wrote into DIR and write DIR/figures/,
    /// DIR/report.html (figures, tables, scenario, provenance) and DIR/report.json (the figures).
    Report {
        /// The output directory of `run` (timeseries.parquet) or of `study` or `summarize`.
        dir: PathBuf,
        /// Another output directory of the same kind, overlaid: a run on the run's figures, a
        /// study's distributions on the study's histograms and exceedance curves.
        #[arg(long, value_name = "DIR2")]
        compare: Option<PathBuf>,
        /// Figure file format.
        #[arg(long, value_enum, default_value_t = FormatArg::Png)]
        format: FormatArg,
    },
}

/// `--format` of `report`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum FormatArg {
    /// PNG, 1200 × 800 px.
    Png,
    /// SVG, 1200 × 800.
    Svg,
}

impl FormatArg {
    fn format(self) -> crate::report::Format {
        match self {
            FormatArg::Png => crate::report::Format::Png,
            FormatArg::Svg => crate::report::Format::Svg,
        }
    }
}

/// Sets up the signals ([`crate::output::signals`]), parses the command line and runs the
/// command. Usage errors, those clap finds and the combinations `usage_error` refuses, exit 2
/// with clap's message.
pub fn main() -> ExitCode {
    crate::output::signals::install();
    let cli = Cli::parse();
    if let Some(message) = usage_error(&cli.command) {
        Cli::command().error(ErrorKind::ArgumentConflict, message).exit();
    }
    let result = match cli.command {
        Command::Run {
            scenario,
            out,
            force,
            study_instance,
            instances,
            design,
            study_dir,
            quiet,
            backend,
        } => backend
            .backend()
            .map_err(anyhow::Error::from)
            .and_then(|b| match study_instance {
                None => run::run(&scenario, &out, force, quiet, b.as_ref()),
                Some(k) => {
                    let replay = run::Replay {
                        instance: k,
                        instances,
                        design: design.as_deref(),
                        study_dir: study_dir.as_deref(),
                    };
                    run::run_study_instance(&scenario, &out, force, quiet, &replay, b.as_ref())
                }
            }),
        Command::Modes { scenario, campbell } => modes::modes(&scenario, campbell.as_deref()),
        Command::Study {
            scenario,
            out,
            instances,
            design,
            threads,
            shard,
            shards,
            chunk,
            force,
            resume,
            dry_run,
            quiet,
            backend,
        } => backend.backend().map_err(anyhow::Error::from).and_then(|b| {
            let opts = StudyOptions {
                shard: resolve_shard(shard, shards)?,
                threads,
                chunk,
                force,
                resume,
            };
            let input = study::StudyInput {
                scenario: &scenario,
                instances,
                design: design.as_deref(),
            };
            match dry_run {
                true => study::dry_run(&input, &out, &opts, b.as_ref()),
                false => study::study(&input, &out, &opts, quiet, b.as_ref()),
            }
        }),
        Command::Summarize { dir, allow_mixed } => study::summarize(&dir, allow_mixed),
        Command::Compare { a, b, out } => study::compare(&a, &b, &out),
        Command::Validate {
            scenario,
            instances,
            precision,
            adapter,
            out,
            quiet,
        } => {
            return validate::validate(
                &scenario,
                instances,
                precision.map(PrecisionArg::precision),
                adapter.as_deref(),
                out.as_deref(),
                quiet,
            )
        }
        Command::Adapters => return adapters::adapters(),
        Command::Report { dir, compare, format } => report::report(&dir, compare.as_deref(), format.format()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", message(&e));
            exit_code(&e)
        }
    }
}

/// Prints `scenario`'s warnings (allowed but unwise settings) on stderr.
fn warn(scenario: &crate::scenario::Scenario) {
    scenario.warnings().iter().for_each(|w| eprintln!("warning: {w}"));
}

/// 2 for backend errors (adapter, device, setup), 1 otherwise.
fn exit_code(e: &anyhow::Error) -> ExitCode {
    let device = e.chain().any(|c| c.downcast_ref::<BackendError>().is_some());
    if device {
        ExitCode::from(2)
    } else {
        ExitCode::FAILURE
    }
}

/// A combination of arguments that clap's attributes cannot refuse, as a message.
fn usage_error(command: &Command) -> Option<String> {
    match command {
        Command::Run { backend, .. } | Command::Study { backend, .. } => backend.usage_error(),
        _ => None,
    }
}

/// `--shard K/N`, or `--shard auto` (the scheduler's array task).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ShardArg {
    Fixed(Shard),
    Auto,
}

fn parse_shard(text: &str) -> Result<ShardArg, String> {
    match text {
        "auto" => Ok(ShardArg::Auto),
        _ => Shard::parse(text).map(ShardArg::Fixed),
    }
}

/// The shard `--shard` and `--shards` name (`--shards` only with `--shard auto`).
fn resolve_shard(shard: Option<ShardArg>, shards: Option<u64>) -> anyhow::Result<Shard> {
    match (shard, shards) {
        (None, _) => Ok(Shard::ALL),
        (Some(ShardArg::Fixed(s)), None) => Ok(s),
        (Some(ShardArg::Fixed(s)), Some(n)) => {
            anyhow::bail!(
                "--shards {n} is read with --shard auto only; --shard {} names its N",
                s.text()
            )
        }
        (Some(ShardArg::Auto), n) => Shard::from_scheduler(n, &|v| std::env::var(v).ok()).map_err(anyhow::Error::msg),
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
