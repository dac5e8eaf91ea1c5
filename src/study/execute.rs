//! A whole study (or one shard of it) into its directory: the plan, the part file written
//! row group by row group as the engine integrates, the shard's spectra and, for an
//! unsharded study, the summary set, all committed at once when complete (and with them the
//! removal of the summary set a shard makes stale). `drumdrive study` is this and its
//! printing.

use super::directory::{unmixed_summary_metadata, DirError, StudyDir, Summaries};
use super::engine::{run_study, Execution, StudyError};
use super::fates::FateCounts;
use super::plan::StudyPlan;
use super::shard::Shard;
use crate::backends::Backend;
use crate::output::files::{commit, OutputDir};
use crate::output::parquet::{refuse_any_existing, OutputError, TableWriter};
use crate::provenance::{ComputedBy, Provenance};
use crate::scenario::{Scenario, ScenarioError};
use std::path::{Path, PathBuf};

/// How to run a study.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StudyOptions {
    pub shard: Shard,
    /// Worker threads; `None`: all cores.
    pub threads: Option<usize>,
    /// Instances per chunk; `None`: the backend's default batch.
    pub chunk: Option<usize>,
    /// Replace this shard's existing part file and spectra part (without it, either one
    /// existing is an error before any work).
    pub force: bool,
}

/// How far a study has come.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StudyProgress {
    /// Instances of this shard integrated.
    pub done: u64,
    /// Instances of this shard.
    pub total: u64,
    /// Steps each instance integrates.
    pub steps_per_instance: u64,
}

/// What a study wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyReport {
    /// `DIR/instances/part-K-of-N.parquet`.
    pub part: PathBuf,
    /// Instances in the part.
    pub instances: u64,
    /// `DIR/spectra/part-K-of-N.parquet`, with fatigue.
    pub spectra: Option<PathBuf>,
    /// The summaries of an unsharded study.
    pub summaries: Option<Summaries>,
    /// How the part's instances ended.
    pub fates: FateCounts,
}

/// Most worker threads per available core (`--threads`): more threads than 8 per core only
/// add stacks and scheduling (the instances are CPU-bound), and `--threads 100000` would
/// start that many.
pub const MAX_THREADS_PER_CORE: usize = 8;

/// Most instances per chunk (`--chunk`): twice the GPU's default chunk (32 768), the largest
/// a backend takes unasked; a chunk's inputs are held in memory at once (about 6 KB each
/// with the baseline's 188 teeth, up to 0.4 MB with 1000-tooth gears).
pub const MAX_CHUNK: usize = 65_536;

/// `--threads N` (text as typed): 1 ≤ N ≤ [`MAX_THREADS_PER_CORE`] × the available cores.
pub fn parse_threads(text: &str) -> Result<usize, String> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let max = MAX_THREADS_PER_CORE * cores;
    bounded_count(
        text,
        max,
        &format!("MAX_THREADS_PER_CORE = {MAX_THREADS_PER_CORE} × {cores} available cores"),
    )
}

/// `--chunk N` (text as typed): 1 ≤ N ≤ [`MAX_CHUNK`].
pub fn parse_chunk(text: &str) -> Result<usize, String> {
    bounded_count(text, MAX_CHUNK, "MAX_CHUNK")
}

/// A whole number in `1..=max`; the message names the range and what bounds it.
fn bounded_count(text: &str, max: usize, bound: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n) if (1..=max).contains(&n) => Ok(n),
        _ => Err(format!("allowed: a whole number in 1..={max} ({bound})")),
    }
}

/// Why a study failed.
#[derive(Debug, thiserror::Error)]
pub enum RunStudyError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error("scenario {0} has no [study] section")]
    NoStudy(String),
    #[error("{0}")]
    Study(#[from] StudyError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Dir(#[from] DirError),
    #[error(
        "--shard {}: the study has {instances} instances, so {} of {} would hold none (and \
         summarize could never complete the study); split it into at most {instances} shards",
        .shard.text(),
        empty_shards(*.shard, *.instances),
        .shard.n
    )]
    EmptyShards { shard: Shard, instances: u64 },
}

/// `shard 3` or `shards 3–4`: the shards of `shard`'s split beyond `instances`.
fn empty_shards(shard: Shard, instances: u64) -> String {
    match shard.n - instances {
        1 => format!("shard {instances}"),
        _ => format!("shards {instances}–{}", shard.n - 1),
    }
}

/// The study scenario at `path`, with `--instances` applied.
pub fn study_scenario(path: &Path, instances: Option<u64>) -> Result<Scenario, RunStudyError> {
    let scenario = Scenario::from_path(path)?;
    if scenario.study().is_none() {
        return Err(RunStudyError::NoStudy(path.display().to_string()));
    }
    Ok(match instances {
        Some(n) => scenario.with_instances(n)?,
        None => scenario,
    })
}

/// Runs shard `opts.shard` of the study of `scenario` on `backend` into `dir`; `progress` is
/// told how far it has come after every chunk. A split into more shards than instances is
/// refused before anything is done. The part, the shard's spectra part and, unsharded, the
/// summary set are committed together; the commit removes the summary set (and a spectra
/// part) that the new files leave stale.
pub fn run(
    scenario: &Scenario,
    dir: &StudyDir,
    opts: &StudyOptions,
    backend: &dyn Backend,
    progress: &mut dyn FnMut(StudyProgress),
) -> Result<StudyReport, RunStudyError> {
    let plan = StudyPlan::new(scenario).map_err(StudyError::from)?;
    if opts.shard.n > plan.instances() {
        return Err(RunStudyError::EmptyShards {
            shard: opts.shard,
            instances: plan.instances(),
        });
    }
    let how = plan.integration();
    let prov = Provenance::of_study(scenario, ComputedBy::of(backend));
    let part = dir.part(opts.shard);
    refuse_any_existing(&[&part, &dir.spectra_part(opts.shard)], opts.force)?;
    let instances_dir = OutputDir::create(&dir.instances_dir())?;
    let exec = Execution {
        threads: opts
            .threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        chunk: opts.chunk.unwrap_or_else(|| backend.default_batch()),
        shard: opts.shard,
    };
    let mut writer = TableWriter::create(&part, &prov.metadata(&opts.shard.text()), opts.force)?;
    let total = opts.shard.instances(plan.instances()).count() as u64;
    let steps_per_instance = how.window.n_to as u64;
    let tally = run_study(
        &plan,
        &how,
        &exec,
        backend,
        &mut |t| Ok(writer.write(t)?),
        &mut |done| {
            progress(StudyProgress {
                done,
                total,
                steps_per_instance,
            })
        },
    )?;
    let spectra = tally.spectra;
    let mut staged = vec![writer.close()?];
    let mut spectra_dir = None;
    if let Some(totals) = &spectra {
        let (created, part_spectra) = dir.stage_spectra(opts.shard, totals, &prov, opts.force)?;
        staged.push(part_spectra);
        spectra_dir = Some(created);
    }
    let summaries = if opts.shard == Shard::ALL {
        let meta = unmixed_summary_metadata(&prov);
        let rows = staged[0].temp_path().to_path_buf();
        staged.extend(dir.stage_summaries(&[rows], scenario, &meta)?);
        if let Some(totals) = &spectra {
            staged.push(dir.stage_study_spectra(totals, &meta)?);
        }
        Some(Summaries {
            summary: dir.summary(),
            exceedance: dir.exceedance(),
            categories: dir.categories(),
            sensitivity: dir.sensitivity(),
            spectra: spectra.as_ref().map(|_| dir.spectra()),
        })
    } else {
        None
    };
    let stale = dir.stale(&[dir.spectra_part(opts.shard)], &staged);
    commit(staged, &stale)?;
    instances_dir.keep();
    if let Some(created) = spectra_dir {
        created.keep();
    }
    Ok(StudyReport {
        part,
        instances: total,
        spectra: spectra.map(|_| dir.spectra_part(opts.shard)),
        summaries,
        fates: tally.fates,
    })
}
