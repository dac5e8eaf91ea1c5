//! A whole study (or one shard of it) into its directory: the plan, the part file written
//! row group by row group as the engine integrates, the shard's spectra and, for an
//! unsharded study, the summary set, all committed at once when complete (and with them the
//! removal of the summary set a shard makes stale). `drumdrive study` is this and its
//! printing.

use super::directory::{unmixed_summary_metadata, DirError, StudyDir, Summaries};
use super::engine::{integrate_checked, run_study, worker_pool, Execution, StudyError};
use super::fates::FateCounts;
use super::plan::StudyPlan;
use super::resume::{remove_dead_shard_temps, shard_state, ResumeError, ShardState};
use super::shard::Shard;
use super::stop::{RoundValues, StopTracker};
use super::subset::SubsetReport;
use crate::backends::Backend;
use crate::output::files::{commit, OutputDir};
use crate::output::parquet::{refuse_any_existing, stage_table, OutputError, TableWriter};
use crate::provenance::{ComputedBy, Provenance};
use crate::scenario::study::SamplingDesign;
use crate::scenario::{Scenario, ScenarioError};
use crate::stats::window::Window;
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
    /// Skip a shard whose files are already complete for this study, after removing what
    /// dead tasks left ([`super::resume`]); redo one that is not complete.
    pub resume: bool,
}

impl StudyOptions {
    /// `threads`, or one per available core.
    pub fn threads_or_all(&self) -> usize {
        self.threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
    }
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
    /// A stopped study's rounds (`DIR/stop.parquet`).
    pub stop: Option<StopReport>,
    /// With `--resume`: what the task found and removed.
    pub resume: Option<ResumeReport>,
    /// A subset study's estimate and files.
    pub subset: Option<SubsetReport>,
}

/// What `--resume` found before deciding.
#[derive(Debug, Clone, PartialEq)]
pub struct ResumeReport {
    /// The shard's files as found; when [`ShardState::Complete`], nothing was integrated
    /// (and `fates` of the report is empty).
    pub state: ShardState,
    /// Temporary files of dead tasks that were removed.
    pub removed: Vec<PathBuf>,
}

/// How a stopped study ended.
#[derive(Debug, Clone, PartialEq)]
pub struct StopReport {
    /// `DIR/stop.parquet`.
    pub path: PathBuf,
    /// The last round's rule values (its `n` is the count reached).
    pub last: RoundValues,
    /// `[study.stop].max_instances`.
    pub max_instances: u64,
}

/// The metadata keys that depend on a study's instance count, which a stopped study writes
/// when it knows its count.
const COUNT_KEYS: [&str; 3] = ["drumdrive.scenario", "drumdrive.instances", "drumdrive.study_id"];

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
    #[error(
        "--shard {}: a study with [study.stop] runs as one process, which decides after each \
         round whether to go on; run it without --shard",
        .0.text()
    )]
    StopSharded(Shard),
    #[error(
        "--instances {0}: a study with [study.stop] sets its own count (up to \
         study.stop.max_instances = {1}); change max_instances instead"
    )]
    StopInstances(u64, u64),
    #[error(
        "--resume: a study with [study.stop] decides its count as it runs, so a part cannot be \
         checked for completeness against it; run it again with --force"
    )]
    StopResume,
    #[error(
        "--shard {}: a study with design = \"subset\" runs as one process (each level's samples \
         start from the level below); run it without --shard and raise study.subset.runs to fill \
         a GPU",
        .0.text()
    )]
    SubsetSharded(Shard),
    #[error(
        "--resume: a study with design = \"subset\" runs as one process and cannot pick up a \
         level; run it again with --force"
    )]
    SubsetResume,
    #[error(transparent)]
    Resume(#[from] ResumeError),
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
    let Some(study) = scenario.study() else {
        return Err(RunStudyError::NoStudy(path.display().to_string()));
    };
    if let (Some(n), Some(stop)) = (instances, &study.stop) {
        return Err(RunStudyError::StopInstances(n, stop.max_instances));
    }
    Ok(match instances {
        Some(n) => scenario.with_instances(n)?,
        None => scenario,
    })
}

/// Steps of the probe `study --dry-run` integrates per instance, at most: long enough that
/// the per-step cost dominates the setup's, short enough to take a second on a CPU.
pub const PROBE_STEPS: i64 = 20_000;

/// What `study --dry-run` found: the work of the shard and a rate measured on a probe.
#[derive(Debug, Clone, PartialEq)]
pub struct DryRun {
    /// `drumdrive.study_id` of the study.
    pub study_id: String,
    /// Instances of the shard (for a stopped study, the most it may run; for a subset study,
    /// the most its levels may evaluate, runs·N·max_levels).
    pub instances: u64,
    /// Steps each instance integrates.
    pub steps_per_instance: u64,
    /// Instances the probe integrated.
    pub probe_instances: u64,
    /// Steps each probe instance integrated.
    pub probe_steps: u64,
    /// The probe's rate, instance-steps per second of wall time.
    pub rate: f64,
}

impl DryRun {
    /// Instance-steps the shard integrates.
    pub fn instance_steps(&self) -> u64 {
        self.instances * self.steps_per_instance
    }

    /// The estimated wall time of the shard at the probe's rate, s.
    pub fn estimate_s(&self) -> f64 {
        self.instance_steps() as f64 / self.rate
    }
}

/// `study --dry-run`: checks what [`run`] checks before it works (the plan, the shard, the
/// files it would replace), then integrates a probe of the shard's first instances over at
/// most [`PROBE_STEPS`] steps (the window scaled into them, so the share of steps inside the
/// window is the study's) on `backend` with the study's threads, and writes nothing. The
/// probe is a few instances per thread on the CPU and one batch of at most 1024 on a backend
/// that runs whole batches (a GPU's rate grows with the batch, so this is a lower bound there).
pub fn dry_run(
    scenario: &Scenario,
    dir: &StudyDir,
    opts: &StudyOptions,
    backend: &dyn Backend,
) -> Result<DryRun, RunStudyError> {
    let plan = StudyPlan::new(scenario).map_err(StudyError::from)?;
    let study = scenario.study().expect("a study scenario");
    let subset = study.subset.as_ref().filter(|_| study.design == SamplingDesign::Subset);
    if subset.is_some() && opts.shard != Shard::ALL {
        return Err(RunStudyError::SubsetSharded(opts.shard));
    }
    if subset.is_none() && opts.shard.n > plan.instances() {
        return Err(RunStudyError::EmptyShards {
            shard: opts.shard,
            instances: plan.instances(),
        });
    }
    if study.stop.is_some() && opts.shard != Shard::ALL {
        return Err(RunStudyError::StopSharded(opts.shard));
    }
    if !opts.resume {
        refuse_any_existing(&[&dir.part(opts.shard), &dir.spectra_part(opts.shard)], opts.force)?;
    }
    let how = plan.integration();
    let threads = opts.threads_or_all();
    // A subset study's evaluations: at most runs·N·max_levels, its levels decide.
    let instances = match subset {
        Some(sub) => sub.runs() * sub.samples_per_level() * sub.max_levels(),
        None => opts.shard.instances(plan.instances()).count() as u64,
    };
    let probe_n = if backend.whole_batches() {
        opts.chunk.unwrap_or(backend.default_batch()).min(1024)
    } else {
        4 * threads
    };
    let probe: Vec<u64> = match subset {
        Some(_) => (0..probe_n.min(instances as usize) as u64).collect(),
        None => opts.shard.instances(plan.instances()).take(probe_n).collect(),
    };
    let mut probe_how = how;
    let n_to = how.window.n_to.min(PROBE_STEPS);
    let n_from = how.window.n_from * n_to / how.window.n_to.max(1);
    probe_how.window = Window::new(n_from, n_to, how.dt);
    let pool = worker_pool(threads)?;
    // A subset study's level 0 is plain draws of the latent inputs: instance i's stand in.
    let draw = |i: u64| match subset {
        Some(_) => plan.inputs_from_latent(&plan.latent(i)).map(|mut inputs| {
            inputs.instance = i;
            inputs
        }),
        None => plan.inputs(i),
    };
    let inputs = pool
        .install(|| probe.iter().map(|&i| draw(i)).collect::<Result<Vec<_>, _>>())
        .map_err(StudyError::from)?;
    let start = std::time::Instant::now();
    pool.install(|| integrate_checked(&plan, backend, &inputs, &probe_how))
        .map_err(StudyError::from)?;
    let seconds = start.elapsed().as_secs_f64().max(1e-9);
    Ok(DryRun {
        study_id: Provenance::of_study(scenario, ComputedBy::of(backend))
            .study_id()
            .expect("a study"),
        instances,
        steps_per_instance: how.window.n_to as u64,
        probe_instances: probe.len() as u64,
        probe_steps: n_to as u64,
        rate: (probe.len() as u64 * n_to as u64) as f64 / seconds,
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
    if scenario.study().is_some_and(|s| s.design == SamplingDesign::Subset) {
        return super::subset::run(scenario, dir, opts, backend, progress);
    }
    let plan = StudyPlan::new(scenario).map_err(StudyError::from)?;
    if opts.shard.n > plan.instances() {
        return Err(RunStudyError::EmptyShards {
            shard: opts.shard,
            instances: plan.instances(),
        });
    }
    let stop_rules = scenario.study().and_then(|s| s.stop.clone());
    if stop_rules.is_some() && opts.shard != Shard::ALL {
        return Err(RunStudyError::StopSharded(opts.shard));
    }
    let how = plan.integration();
    let prov = Provenance::of_study(scenario, ComputedBy::of(backend));
    let part = dir.part(opts.shard);
    let mut force = opts.force;
    let mut resume = None;
    if opts.resume {
        if stop_rules.is_some() {
            return Err(RunStudyError::StopResume);
        }
        let removed = remove_dead_shard_temps(dir, opts.shard)?;
        let state = shard_state(dir, opts.shard, scenario, &prov.study_id().expect("a study"))?;
        let found = ResumeReport { state, removed };
        if let Some(report) = resumed(dir, opts.shard, &plan, scenario, &found)? {
            return Ok(report);
        }
        // The shard's files are this task's to replace.
        force = true;
        resume = Some(found);
    }
    let opts = &StudyOptions { force, ..*opts };
    refuse_any_existing(&[&part, &dir.spectra_part(opts.shard)], opts.force)?;
    let instances_dir = OutputDir::create(&dir.instances_dir())?;
    let exec = Execution {
        threads: opts.threads_or_all(),
        chunk: opts.chunk.unwrap_or_else(|| backend.default_batch()),
        shard: opts.shard,
        round: stop_rules.as_ref().map(|s| s.round()),
    };
    // A stopped study knows its count, and with it its scenario text and id, at the end.
    let part_meta: Vec<(String, String)> = prov
        .metadata(&opts.shard.text())
        .into_iter()
        .filter(|(k, _)| stop_rules.is_none() || !COUNT_KEYS.contains(&k.as_str()))
        .collect();
    let mut writer = TableWriter::create(&part, &part_meta, opts.force)?;
    let total = opts.shard.instances(plan.instances()).count() as u64;
    let round = exec.round_on(backend);
    let mut tracker = stop_rules
        .as_ref()
        .map(|s| StopTracker::new(s, &scenario.study().expect("a study").threshold));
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
        &mut |t, done| {
            let Some(tracker) = tracker.as_mut() else {
                return false;
            };
            tracker.add(t);
            let at_round_end = round.is_some_and(|r| done % r == 0) || done == total;
            at_round_end && tracker.evaluate().met
        },
    )?;
    // The count reached, and the scenario and provenance of that count.
    let reached = tracker.as_ref().and_then(|t| t.history().last()).map(|r| r.n);
    let scenario = &match reached {
        Some(n) => scenario.with_instances(n)?,
        None => scenario.clone(),
    };
    let prov = Provenance::of_study(scenario, ComputedBy::of(backend));
    if reached.is_some() {
        let count_meta: Vec<(String, String)> = prov
            .metadata(&opts.shard.text())
            .into_iter()
            .filter(|(k, _)| COUNT_KEYS.contains(&k.as_str()))
            .collect();
        writer.append_metadata(&count_meta)?;
    }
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
        if let Some(t) = &tracker {
            staged.push(stage_table(&dir.stop(), t.table(), &meta, true)?);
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
    // A subset study's levels no longer describe the directory either.
    let stale = dir.stale(&[dir.spectra_part(opts.shard), dir.stop(), dir.subset()], &staged);
    commit(staged, &stale)?;
    instances_dir.keep();
    if let Some(created) = spectra_dir {
        created.keep();
    }
    let stop = tracker.as_ref().zip(stop_rules.as_ref()).map(|(t, s)| StopReport {
        path: dir.stop(),
        last: *t
            .history()
            .last()
            .expect("a stopped study evaluates at least one round"),
        max_instances: s.max_instances,
    });
    Ok(StudyReport {
        part,
        instances: reached.unwrap_or(total),
        spectra: spectra.map(|_| dir.spectra_part(opts.shard)),
        summaries,
        fates: tally.fates,
        stop,
        resume,
        subset: None,
    })
}

/// The report of a shard that `--resume` finds complete (or, unsharded, complete but for its
/// summary set, which is written then), or `None` when it must be integrated.
fn resumed(
    dir: &StudyDir,
    shard: Shard,
    plan: &StudyPlan,
    scenario: &Scenario,
    found: &ResumeReport,
) -> Result<Option<StudyReport>, RunStudyError> {
    let summaries = match found.state {
        ShardState::Complete { .. } if shard == Shard::ALL => Some(Summaries {
            summary: dir.summary(),
            exceedance: dir.exceedance(),
            categories: dir.categories(),
            sensitivity: dir.sensitivity(),
            spectra: scenario.fatigue().map(|_| dir.spectra()),
        }),
        ShardState::Complete { .. } => None,
        ShardState::SummariesMissing => Some(dir.summarize()?),
        ShardState::Absent | ShardState::Incomplete { .. } => return Ok(None),
    };
    Ok(Some(StudyReport {
        part: dir.part(shard),
        instances: shard.instances(plan.instances()).count() as u64,
        spectra: scenario.fatigue().map(|_| dir.spectra_part(shard)),
        summaries,
        fates: FateCounts::default(),
        stop: None,
        resume: Some(found.clone()),
        subset: None,
    }))
}
