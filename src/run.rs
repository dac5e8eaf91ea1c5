//! A single run into a directory: `drumdrive run SCENARIO` (the scenario's own case) and
//! `drumdrive run SCENARIO --study-instance K` (instance K of its study, exactly as the study
//! integrates it), on any [`Backend`]. Writes `DIR/timeseries.parquet`, with `[fatigue]`
//! `DIR/spectra.parquet` (per-tooth rows), and for a study instance `DIR/run_stats.parquet`
//! (its study row). Before integrating, it creates the directory and a temporary file there,
//! so an output that cannot be written fails at once; the files are committed together, and
//! nothing is written when the integration diverges or fails.

use crate::backends::{Backend, BackendError};
use crate::fatigue::record::{FatigueConfig, FatigueRecord};
use crate::integration::{Fate, InstanceInputs, InstanceResult, SeriesCase, SeriesOutput};
use crate::model::initial::{initial_state, NoSteadyState};
use crate::output::files::{commit, unstaged, OutputDir, Staged};
use crate::output::parquet::{read_column, refuse_any_existing, stage_table, Column, OutputError, Table, TableWriter};
use crate::output::spectra_table::SpectraTotals;
use crate::output::timeseries::TimeSeries;
use crate::provenance::{ComputedBy, Provenance};
use crate::scenario::study::SamplingDesign;
use crate::scenario::{recorded_rows, Scenario, MAX_RECORDED_ROWS};
use crate::stats::window::Window;
use crate::study::directory::StudyDir;
use crate::study::plan::{PlanError, StudyPlan};
use crate::study::rows::{self, Row};
use crate::study::shard::Shard;
use crate::study::subset::LATENT_COLUMN;
use std::path::{Path, PathBuf};

/// Why a run wrote nothing.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Initial(#[from] NoSteadyState),
    #[error("{0}")]
    Backend(#[from] BackendError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Plan(#[from] PlanError),
    #[error("the integration diverged at t = {t:.6} s (step {step}); nothing written")]
    Diverged { t: f64, step: i64 },
    #[error("{reason}; nothing written")]
    OutsideTable { reason: String },
    #[error("--study-instance {k}: the study has instances 0…{last}")]
    NoSuchInstance { k: u64, last: u64 },
    #[error(
        "--study-instance {0}: a study with design = \"subset\" draws its evaluations as it runs; \
         give --study-dir DIR, the study's output directory, to replay evaluation {0} from its part"
    )]
    SubsetNeedsDir(u64),
    #[error("--study-dir is read for a study with design = \"subset\" only; this study's design is {0}")]
    NotSubset(String),
    #[error(
        "--study-dir: {} belongs to study {found}, not to this scenario's ({expected})",
        .path.display()
    )]
    OtherStudy {
        path: PathBuf,
        found: String,
        expected: String,
    },
    #[error("--study-instance {k}: {} holds evaluations 0…{last}", .path.display())]
    NoSuchEvaluation { k: u64, last: i64, path: PathBuf },
    #[error(
        "--study-instance records study.t_to/(dt·run.record_every) + 1 = {rows} rows, above \
         MAX_RECORDED_ROWS = {MAX_RECORDED_ROWS}; allowed: run.record_every = {record_every} \
         raised to at least {least}"
    )]
    TooManyRows { rows: u64, record_every: u64, least: u64 },
}

/// What a run wrote and found.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// `DIR/timeseries.parquet`; `None` for a study instance that was not integrated.
    pub timeseries: Option<PathBuf>,
    /// The integration, when there was one.
    pub output: Option<SeriesOutput>,
    /// The statistics window.
    pub window: Window,
    /// `DIR/spectra.parquet`, with fatigue.
    pub spectra: Option<PathBuf>,
    /// `DIR/run_stats.parquet` and the instance's row, for a study instance.
    pub study_row: Option<(PathBuf, Row)>,
}

/// `drumdrive run`: the case of `scenario` on `backend` into `out`. Without a study window
/// the statistics window starts at the first pulse ([`SeriesCase::default_window`]) and
/// fatigue covers the whole run ([`SeriesCase::whole_run_fatigue`]).
pub fn run_scenario(
    scenario: &Scenario,
    out: &Path,
    force: bool,
    backend: &dyn Backend,
    progress: &mut dyn FnMut(u64),
) -> Result<RunReport, RunError> {
    let params = scenario.params();
    let steps = scenario.steps();
    let fatigue = scenario
        .fatigue()
        .map(|f| f.config().expect("validated with the scenario"));
    let target = out.join("timeseries.parquet");
    refuse_any_existing(&[&target, &out.join("spectra.parquet")], force)?;
    let meta = Provenance::of_run(scenario, ComputedBy::of(backend)).metadata("");
    let created = OutputDir::create(out)?;
    let series = TableWriter::create(&target, &meta, force)?;
    let case = SeriesCase {
        initial: initial_state(&params, scenario.run().start)?,
        window: SeriesCase::default_window(&params, steps),
        steps,
        record_every: Some(scenario.run().record_every),
        max_compression: scenario
            .run()
            .max_compression_m
            .expect("the bound is resolved when the scenario is read"),
        fatigue: fatigue.map(|c| (c, SeriesCase::whole_run_fatigue(steps, params.dt))),
        params,
    };
    let output = backend.integrate_series(&case, progress)?;
    match output.fate {
        Fate::Diverged { step } => {
            return Err(RunError::Diverged {
                t: step as f64 * case.params.dt,
                step,
            })
        }
        Fate::OutsideTable { .. } => {
            return Err(RunError::OutsideTable {
                reason: output.reason.unwrap_or_default(),
            })
        }
        _ => {}
    }
    let (report, staged) = stage_series(out, &case, output, series, &meta, force)?;
    commit_run(out, &["timeseries.parquet", "spectra.parquet"], staged)?;
    created.keep();
    Ok(report)
}

/// `drumdrive run SCENARIO --study-instance K`: instance `k` of the study of `scenario`
/// exactly (same inputs, errors, inclusions): its time series (up to a divergence, stall or
/// table excursion too) and its study row. An instance whose drawn design is invalid or that
/// lacks the steady state it needs is not integrated: only its row is written.
pub fn replay_instance(
    scenario: &Scenario,
    k: u64,
    out: &Path,
    force: bool,
    backend: &dyn Backend,
) -> Result<RunReport, RunError> {
    refuse_too_many_rows(scenario)?;
    let plan = StudyPlan::new(scenario)?;
    if scenario.study().is_some_and(|s| s.design == SamplingDesign::Subset) {
        return Err(RunError::SubsetNeedsDir(k));
    }
    if k >= plan.instances() {
        return Err(RunError::NoSuchInstance {
            k,
            last: plan.instances() - 1,
        });
    }
    let inputs = plan.inputs(k)?;
    replay_inputs(scenario, &plan, inputs, out, force, backend)
}

/// `drumdrive run SCENARIO --study-instance K --study-dir DIR`: evaluation `k` of the subset
/// study of `scenario` in `study_dir` exactly, from the latent uniforms its part holds
/// (`crate::study::subset`), as [`replay_instance`] replays a plain study's instance.
pub fn replay_evaluation(
    scenario: &Scenario,
    k: u64,
    study_dir: &Path,
    out: &Path,
    force: bool,
    backend: &dyn Backend,
) -> Result<RunReport, RunError> {
    let study = scenario.study().expect("a study scenario");
    if study.design != SamplingDesign::Subset {
        return Err(RunError::NotSubset(format!("{:?}", study.design).to_lowercase()));
    }
    refuse_too_many_rows(scenario)?;
    let plan = StudyPlan::new(scenario)?;
    let part = StudyDir::new(study_dir).part(Shard::ALL);
    let latent = read_column(&part, LATENT_COLUMN)?;
    let expected = Provenance::of_study(scenario, ComputedBy::of(backend))
        .study_id()
        .expect("a study");
    let found = latent.metadata().get("drumdrive.study_id").cloned().unwrap_or_default();
    if found != expected {
        return Err(RunError::OtherStudy {
            path: part,
            found,
            expected,
        });
    }
    let ids = read_column(&part, "instance")?.i64_column("instance")?;
    let Some(row) = ids.iter().position(|&i| i == k as i64) else {
        return Err(RunError::NoSuchEvaluation {
            k,
            last: ids.len() as i64 - 1,
            path: part,
        });
    };
    let u = latent.list_f64_column(LATENT_COLUMN)?.swap_remove(row);
    let mut inputs = plan.inputs_from_latent(&u)?;
    inputs.instance = k;
    replay_inputs(scenario, &plan, inputs, out, force, backend)
}

/// Integrates the study instance `inputs` of `plan` into `out`: its time series, its row.
fn replay_inputs(
    scenario: &Scenario,
    plan: &StudyPlan,
    inputs: InstanceInputs,
    out: &Path,
    force: bool,
    backend: &dyn Backend,
) -> Result<RunReport, RunError> {
    let k = inputs.instance;
    let how = plan.integration();
    let stats_path = out.join("run_stats.parquet");
    refuse_any_existing(
        &[
            &out.join("timeseries.parquet"),
            &stats_path,
            &out.join("spectra.parquet"),
        ],
        force,
    )?;
    let meta = Provenance::of_study(scenario, ComputedBy::of(backend)).metadata(&format!("instance {k}"));
    let created = OutputDir::create(out)?;
    let mut stats = TableWriter::create(&stats_path, &meta, force)?;
    // An invalid design is not made into parameters (it may have none).
    let params = plan
        .invalid_reason(&inputs)
        .map_or_else(|| Ok(how.params(&inputs)), Err);
    let (result, case, output) = match params {
        Err(rule) => (InstanceResult::invalid(&how, rule), None, None),
        Ok(params) if how.lacks_steady_state(&params) => (InstanceResult::no_steady_state(&params, &how), None, None),
        Ok(params) => {
            let case = how.case(params, Some(scenario.run().record_every));
            let output = backend.integrate_series(&case, &mut |_| {})?;
            (
                InstanceResult::of_series(&case.params, &how, &output),
                Some(case),
                Some(output),
            )
        }
    };
    let (mut report, mut staged) = match (case, output) {
        (Some(case), Some(output)) => {
            let series = TableWriter::create(&out.join("timeseries.parquet"), &meta, force)?;
            stage_series(out, &case, output, series, &meta, force)?
        }
        _ => (
            RunReport {
                timeseries: None,
                window: how.window,
                spectra: None,
                study_row: None,
                output: None,
            },
            Vec::new(),
        ),
    };
    let row = Row { inputs, result };
    stats.write(rows::table(
        std::slice::from_ref(&row),
        plan.scalar_columns(),
        how.fatigue.as_ref(),
    ))?;
    staged.push(stats.close()?);
    commit_run(
        out,
        &["timeseries.parquet", "spectra.parquet", "run_stats.parquet"],
        staged,
    )?;
    created.keep();
    report.study_row = Some((stats_path, row));
    Ok(report)
}

/// A replay records the study window `[0, t_to]` every `run.record_every` steps: at most
/// [`MAX_RECORDED_ROWS`] rows, checked before anything is drawn (a plain run's rows are a
/// scenario rule).
fn refuse_too_many_rows(scenario: &Scenario) -> Result<(), RunError> {
    let Some(study) = scenario.study() else {
        return Ok(());
    };
    let steps = study.window(scenario.run().dt).n_to as u64;
    let record_every = scenario.run().record_every;
    let rows = recorded_rows(steps, record_every);
    if rows <= MAX_RECORDED_ROWS {
        return Ok(());
    }
    Err(RunError::TooManyRows {
        rows,
        record_every,
        least: steps / MAX_RECORDED_ROWS + 1,
    })
}

/// Commits `staged` into `out`, removing the files of `names` it does not write (with
/// `--force`, the spectra of a replaced run that had fatigue, say).
fn commit_run(out: &Path, names: &[&str], staged: Vec<Staged>) -> Result<(), OutputError> {
    let stale = unstaged(names.iter().map(|f| out.join(f)), &staged);
    commit(staged, &stale).map(|_| ())
}

/// Stages the time series of `case` through `series` and, when it has fatigue results, its
/// spectra.
fn stage_series(
    out: &Path,
    case: &SeriesCase,
    output: SeriesOutput,
    mut series: TableWriter,
    meta: &[(String, String)],
    force: bool,
) -> Result<(RunReport, Vec<Staged>), RunError> {
    series.write(series_table(&output.series))?;
    let mut staged = vec![series.close()?];
    let spectra = match (case.fatigue, &output.fatigue) {
        (Some((config, _)), Some(record)) => {
            staged.push(stage_spectra(out, config, record, meta, force)?);
            Some(out.join("spectra.parquet"))
        }
        _ => None,
    };
    let report = RunReport {
        timeseries: Some(out.join("timeseries.parquet")),
        window: case.window,
        output: Some(output),
        spectra,
        study_row: None,
    };
    Ok((report, staged))
}

/// `DIR/spectra.parquet` of one instance, with per-tooth rows, staged.
fn stage_spectra(
    out: &Path,
    config: FatigueConfig,
    record: &FatigueRecord,
    meta: &[(String, String)],
    force: bool,
) -> Result<Staged, RunError> {
    let mut totals = SpectraTotals::new(config, record.window_s, true);
    totals.add(record);
    let mut meta = meta.to_vec();
    meta.extend(totals.metadata());
    Ok(stage_table(&out.join("spectra.parquet"), totals.table(), &meta, force)?)
}

/// The columns of `timeseries.parquet`.
fn series_table(series: &TimeSeries) -> Table {
    let mut t = Table::new();
    for (name, data) in series.columns() {
        t.push(name, Column::F64(data.to_vec()));
    }
    t
}
