//! `drumdrive run SCENARIO --out DIR [--study-instance K]`: the library's
//! [`crate::run`], with a progress bar and the short table of what it found.

use super::progress::{Progress, Work};
use super::warn;
use crate::backends::Backend;
use crate::output::text::{damage_report, window_report};
use crate::run::{replay_evaluation, replay_instance, run_scenario, RunReport};
use crate::scenario::design_file::DesignTable;
use crate::scenario::Scenario;
use crate::study::execute::study_scenario;
use std::path::Path;

/// `drumdrive run SCENARIO`.
pub fn run(path: &Path, out: &Path, force: bool, quiet: bool, backend: &dyn Backend) -> anyhow::Result<()> {
    let scenario = Scenario::from_path(path)?;
    warn(&scenario);
    let work = Work {
        label: "run",
        unit: "steps",
        total: scenario.steps(),
        steps_per_unit: 1,
    };
    let progress = Progress::new(work, None, quiet, std::time::Instant::now());
    let report = run_scenario(&scenario, out, force, backend, &mut |k| progress.set(k));
    progress.finish();
    let report = report?;
    if quiet {
        return Ok(());
    }
    let dt = scenario.run().dt;
    let output = report.output.as_ref().expect("a run integrates");
    println!("{}", window_report(&output.stats, report.window, dt));
    println!(
        "wrote {} ({} rows, {} backend, {})",
        report.timeseries.as_ref().expect("a run writes its series").display(),
        output.series.len(),
        backend.name(),
        backend.precision().name()
    );
    print_fatigue(&report);
    Ok(())
}

/// Which study instance `run --study-instance K` replays.
pub struct Replay<'a> {
    /// K.
    pub instance: u64,
    /// `--instances`: the study's count (matters for lhs).
    pub instances: Option<u64>,
    /// `--design`: the outside design the study was placed by.
    pub design: Option<&'a Path>,
    /// `--study-dir`: a subset study's output directory, whose part holds the evaluation.
    pub study_dir: Option<&'a Path>,
}

/// `drumdrive run SCENARIO --study-instance K`: instance K of the study exactly, with its
/// time series and `run_stats.parquet` (its study row, bit-equal on the CPU).
pub fn run_study_instance(
    path: &Path,
    out: &Path,
    force: bool,
    quiet: bool,
    replay: &Replay,
    backend: &dyn Backend,
) -> anyhow::Result<()> {
    if backend.name() != "cpu" {
        anyhow::bail!("--study-instance reproduces a row of the CPU reference: use --backend cpu");
    }
    let k = replay.instance;
    let mut scenario = study_scenario(path, replay.instances)?;
    if let Some(file) = replay.design {
        scenario = scenario.with_design_table(DesignTable::read(file, &scenario)?)?;
    }
    warn(&scenario);
    let report = match replay.study_dir {
        Some(dir) => replay_evaluation(&scenario, k, dir, out, force, backend)?,
        None => replay_instance(&scenario, k, out, force, backend)?,
    };
    if quiet {
        return Ok(());
    }
    if let Some(output) = &report.output {
        println!("{}", window_report(&output.stats, report.window, scenario.run().dt));
    }
    print_fatigue(&report);
    let (stats_path, row) = report.study_row.as_ref().expect("a replay writes its row");
    let why = row.result.reason.as_ref().map_or(String::new(), |r| format!(" ({r})"));
    println!(
        "instance {k}: {:?}{why}; wrote {}",
        row.result.fate,
        stats_path.display()
    );
    Ok(())
}

/// The damages and lives of a run with fatigue, and the spectra file.
fn print_fatigue(report: &RunReport) {
    let (Some(path), Some(record)) = (&report.spectra, report.output.as_ref().and_then(|o| o.fatigue.as_ref())) else {
        return;
    };
    println!("{}", damage_report(record));
    println!("wrote {}", path.display());
}
