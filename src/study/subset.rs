//! A study with `design = "subset"` (issue 14 item 3): subset simulation
//! ([`crate::stats::subset`]) of the event `[study.subset]` names, over the study's latent
//! inputs ([`StudyPlan::latent`]), each batch of the algorithm one chunked call of the
//! backend.
//!
//! - **Response.** The named statistic of the instance, negated for `op = "<"` so that the
//!   event is always `response > threshold`. An instance that does not complete (stalled,
//!   diverged, invalid, without a steady state, outside the motor table) has response +∞: it
//!   counts as an event (the conservative reading of `p_conservative` in plain studies), and
//!   the count is reported.
//! - **Support.** A latent vector whose inclusion count passes the cap is rejected unevaluated
//!   ([`StudyPlan::latent_admissible`]).
//! - **Files**, committed together at the end:
//!   - `DIR/instances/part-0-of-1.parquet`: every evaluation in evaluation order, with the
//!     columns of a plain study (`instance` is the evaluation index) and `run`, `level`,
//!     `chain`, `step` ([`Tag`]) and `latent`, its uniforms, so that `drumdrive run
//!     --study-instance K --study-dir DIR` replays evaluation K exactly;
//!   - `DIR/subset.parquet`: one row per run and level: threshold (in the statistic's unit),
//!     conditional p, samples, acceptance rate, γ;
//!   - `DIR/exceedance.parquet`: the event with `p`, `cov` and the 95 % interval of the
//!     lognormal approximation (σ² = ln(1 + δ²), bounds exp(ln p̂ − σ²/2 ± 1.96σ)), and with
//!     two runs or more `cov_runs`, the CoV from the runs' spread; the
//!     Clopper–Pearson columns of plain studies (and `k`, `n`) are null, `p_conservative` is
//!     `p` (failures already count as events).
//!
//!   There is no `summary.parquet`: the evaluations are conditional samples, not draws of the
//!   study's distribution, so their moments describe nothing. A study with `[fatigue]` keeps
//!   the damage columns of each evaluation but writes no spectra, for the same reason.
//! - The levels depend on each other, so the study runs as one process: `--shard` and
//!   `--resume` are refused.

use super::directory::{unmixed_summary_metadata, StudyDir};
use super::engine::{integrate_checked, worker_pool, StudyError, ROW_GROUP_ROWS};
use super::execute::{RunStudyError, StudyOptions, StudyProgress, StudyReport};
use super::fates::FateCounts;
use super::plan::StudyPlan;
use super::rows::{table, Row};
use super::shard::Shard;
use crate::backends::Backend;
use crate::integration::Fate;
use crate::output::files::{commit, OutputDir};
use crate::output::parquet::{refuse_any_existing, stage_table, Column, Table, TableWriter};
use crate::provenance::{ComputedBy, Provenance};
use crate::scenario::study::{StudySubset, Threshold, ThresholdOp};
use crate::scenario::Scenario;
use crate::stats::subset::{subset_simulation_tagged, Level, SubsetConfig, SubsetEstimate, Tag};
use rayon::prelude::*;
use std::path::PathBuf;

/// The latent uniforms' column of a subset study's part.
pub const LATENT_COLUMN: &str = "latent";

/// What a subset study found.
#[derive(Debug, Clone, PartialEq)]
pub struct SubsetReport {
    /// `DIR/subset.parquet`.
    pub path: PathBuf,
    /// `DIR/exceedance.parquet`.
    pub exceedance: PathBuf,
    pub event: Threshold,
    pub estimate: SubsetEstimate,
    /// The lognormal 95 % interval of `p`.
    pub interval: (f64, f64),
    /// Evaluations that did not complete (response +∞).
    pub failed: u64,
    /// Steps each evaluation integrates.
    pub steps_per_instance: u64,
}

impl SubsetReport {
    /// Instance-steps integrated.
    pub fn instance_steps(&self) -> f64 {
        self.estimate.evaluations as f64 * self.steps_per_instance as f64
    }

    /// Instances plain Monte Carlo needs for the same CoV δ at this p: (1 − p)/(p·δ²).
    pub fn plain_instances(&self) -> f64 {
        let (p, cov) = (self.estimate.p, self.estimate.cov);
        (1.0 - p) / (p * cov * cov)
    }
}

/// The lognormal approximation's 95 % interval of an estimate `p` with CoV `cov`:
/// σ² = ln(1 + δ²), bounds exp(ln p − σ²/2 ± 1.96σ) (NaN where p is 0 or δ infinite).
pub fn lognormal_interval(p: f64, cov: f64) -> (f64, f64) {
    let var = (1.0 + cov * cov).ln();
    let (mid, half) = (p.ln() - var / 2.0, 1.96 * var.sqrt());
    let ok = p > 0.0 && cov.is_finite();
    if ok {
        ((mid - half).exp(), (mid + half).exp())
    } else {
        (f64::NAN, f64::NAN)
    }
}

/// The algorithm's settings for `sub` over `plan`'s latent space.
pub fn config(plan: &StudyPlan, sub: &StudySubset, seed: u64) -> SubsetConfig {
    SubsetConfig {
        dim: plan.latent_dim(),
        samples_per_level: sub.samples_per_level() as usize,
        p0: sub.p0(),
        max_levels: sub.max_levels() as usize,
        runs: sub.runs() as usize,
        threshold: sign(sub.op) * sub.value,
        seed,
    }
}

/// +1 for `>`, −1 for `<`: the response is `sign · statistic`.
fn sign(op: ThresholdOp) -> f64 {
    match op {
        ThresholdOp::Greater => 1.0,
        ThresholdOp::Less => -1.0,
    }
}

/// Runs the subset study of `scenario` into `dir` (see the module documentation).
pub fn run(
    scenario: &Scenario,
    dir: &StudyDir,
    opts: &StudyOptions,
    backend: &dyn Backend,
    progress: &mut dyn FnMut(StudyProgress),
) -> Result<StudyReport, RunStudyError> {
    let study = scenario.study().expect("a study scenario");
    let sub = study
        .subset
        .as_ref()
        .expect("validated: design = \"subset\" has [study.subset]");
    if opts.shard != Shard::ALL {
        return Err(RunStudyError::SubsetSharded(opts.shard));
    }
    if opts.resume {
        return Err(RunStudyError::SubsetResume);
    }
    let plan = StudyPlan::new(scenario).map_err(StudyError::from)?;
    let how = plan.integration();
    let prov = Provenance::of_study(scenario, ComputedBy::of(backend));
    let part = dir.part(Shard::ALL);
    let (levels_path, exceedance_path) = (dir.subset(), dir.exceedance());
    refuse_any_existing(&[&part, &levels_path, &exceedance_path], opts.force)?;
    let instances_dir = OutputDir::create(&dir.instances_dir())?;
    let mut writer = TableWriter::create(&part, &prov.metadata(&Shard::ALL.text()), opts.force)?;
    let threads = opts.threads_or_all();
    let pool = worker_pool(threads)?;
    let chunk = opts
        .chunk
        .unwrap_or_else(|| backend.default_batch())
        .clamp(1, backend.max_batch());
    let cfg = config(&plan, sub, study.seed);
    let steps_per_instance = how.window.n_to as u64;
    let bound = (cfg.runs * cfg.samples_per_level * cfg.max_levels) as u64;
    let mut state = Evaluations {
        next: 0,
        pending: None,
        fates: FateCounts::default(),
        error: None,
    };
    let mut told = |done: u64| {
        progress(StudyProgress {
            done,
            total: bound.max(done),
            steps_per_instance,
        })
    };
    told(0);
    let estimate = subset_simulation_tagged(&cfg, &|u| plan.latent_admissible(u), &mut |latent, tags| {
        let how = Batching {
            plan: &plan,
            backend,
            pool: &pool,
            chunk,
            sub,
        };
        let responses = state.evaluate(latent, tags, &how, &mut told);
        if let Some(t) = state.pending.take_if(|p| p.rows() >= ROW_GROUP_ROWS) {
            state.write(&mut writer, t);
        }
        responses
    });
    if let Some(t) = state.pending.take() {
        state.write(&mut writer, t);
    }
    if let Some(e) = state.error {
        return Err(e);
    }
    writer.append_metadata(&[("drumdrive.evaluations".to_string(), state.next.to_string())])?;
    let failed = state.fates.total() - state.fates.count("completed");
    let interval = lognormal_interval(estimate.p, estimate.cov);
    let mut meta = unmixed_summary_metadata(&prov);
    meta.extend(subset_metadata(&estimate, failed));
    let staged = vec![
        writer.close()?,
        stage_table(&levels_path, levels_table(&estimate, sub.op), &meta, true)?,
        stage_table(
            &exceedance_path,
            exceedance_table(sub, &estimate, interval),
            &meta,
            true,
        )?,
    ];
    let stale = dir.stale(&[dir.spectra_part(Shard::ALL), dir.stop()], &staged);
    commit(staged, &stale)?;
    instances_dir.keep();
    Ok(StudyReport {
        part,
        instances: state.next,
        spectra: None,
        summaries: None,
        fates: state.fates,
        stop: None,
        resume: None,
        subset: Some(SubsetReport {
            path: levels_path,
            exceedance: exceedance_path,
            event: sub.threshold(),
            estimate,
            interval,
            failed,
            steps_per_instance,
        }),
    })
}

/// How a batch of latent vectors is integrated.
struct Batching<'a> {
    plan: &'a StudyPlan,
    backend: &'a dyn Backend,
    pool: &'a rayon::ThreadPool,
    /// Instances per backend call.
    chunk: usize,
    sub: &'a StudySubset,
}

/// The evaluations so far: their count, the rows not yet written, their fates, and the first
/// error (after which nothing more is integrated).
struct Evaluations {
    next: u64,
    pending: Option<Table>,
    fates: FateCounts,
    error: Option<RunStudyError>,
}

impl Evaluations {
    /// Integrates `latent` (tagged `tags`), numbered from `next` on, keeps their rows and
    /// returns their responses; after an error, −∞ for each without integrating (the
    /// algorithm then ends at once, and the error is returned).
    /// `progress` is told the evaluations done after every backend call.
    fn evaluate(
        &mut self,
        latent: &[Vec<f64>],
        tags: &[Tag],
        how: &Batching,
        progress: &mut dyn FnMut(u64),
    ) -> Vec<f64> {
        if self.error.is_some() {
            return vec![f64::NEG_INFINITY; latent.len()];
        }
        match self.integrate(latent, tags, how, progress) {
            Ok(r) => r,
            Err(e) => {
                self.error = Some(e);
                vec![f64::NEG_INFINITY; latent.len()]
            }
        }
    }

    fn integrate(
        &mut self,
        latent: &[Vec<f64>],
        tags: &[Tag],
        how: &Batching,
        progress: &mut dyn FnMut(u64),
    ) -> Result<Vec<f64>, RunStudyError> {
        let plan = how.plan;
        let first = self.next;
        let inputs = how.pool.install(|| {
            latent
                .par_iter()
                .enumerate()
                .map(|(j, u)| {
                    let mut i = plan.inputs_from_latent(u)?;
                    i.instance = first + j as u64;
                    Ok(i)
                })
                .collect::<Result<Vec<_>, super::plan::PlanError>>()
        });
        let inputs = inputs.map_err(StudyError::from)?;
        let integration = plan.integration();
        let mut rows = Vec::with_capacity(inputs.len());
        for part in inputs.chunks(how.chunk) {
            let batch = how
                .pool
                .install(|| integrate_checked(plan, how.backend, part, &integration))
                .map_err(StudyError::from)?;
            rows.extend(
                part.iter()
                    .cloned()
                    .zip(batch.results)
                    .map(|(inputs, result)| Row { inputs, result }),
            );
            progress(first + rows.len() as u64);
        }
        rows.iter().for_each(|r| self.fates.add(&r.result));
        let mut t = table(&rows, plan.scalar_columns(), integration.fatigue.as_ref());
        let responses = responses(&t, &rows, how.sub);
        push_tags(&mut t, tags, latent);
        match self.pending.as_mut() {
            Some(p) => p.append(t).expect("evaluations share a schema"),
            None => self.pending = Some(t),
        }
        self.next += latent.len() as u64;
        Ok(responses)
    }

    /// Writes `t`, keeping the first error.
    fn write(&mut self, writer: &mut TableWriter, t: Table) {
        if self.error.is_none() {
            if let Err(e) = writer.write(t) {
                self.error = Some(e.into());
            }
        }
    }
}

/// The responses of `rows` (as table `t`): `sign · statistic`, +∞ for an instance that did
/// not complete.
fn responses(t: &Table, rows: &[Row], sub: &StudySubset) -> Vec<f64> {
    let column = t
        .columns
        .iter()
        .find(|(name, _)| *name == sub.statistic)
        .map(|(_, c)| c)
        .expect("validated: the statistic is a column");
    let value = |k: usize| match column {
        Column::F64(v) => Some(v[k]),
        Column::OptF64(v) => v[k],
        _ => None,
    };
    rows.iter()
        .enumerate()
        .map(|(k, r)| match (r.result.fate, value(k)) {
            (Fate::Completed, Some(v)) if !v.is_nan() => sign(sub.op) * v,
            _ => f64::INFINITY,
        })
        .collect()
}

/// `run`, `level`, `chain`, `step` and the latent uniforms, after the other columns.
fn push_tags(t: &mut Table, tags: &[Tag], latent: &[Vec<f64>]) {
    let column = |f: fn(&Tag) -> usize| Column::I64(tags.iter().map(|t| f(t) as i64).collect());
    t.push("run", column(|t| t.run));
    t.push("level", column(|t| t.level));
    t.push("chain", column(|t| t.chain));
    t.push("step", column(|t| t.step));
    t.push(LATENT_COLUMN, Column::ListF64(latent.to_vec()));
}

/// `drumdrive.subset.p`, `.cov`, `.evaluations` and `.failed`.
fn subset_metadata(e: &SubsetEstimate, failed: u64) -> Vec<(String, String)> {
    [
        ("p", format!("{:e}", e.p)),
        ("cov", format!("{:e}", e.cov)),
        ("cov_runs", e.runs_cov.map_or("null".to_string(), |c| format!("{c:e}"))),
        ("evaluations", e.evaluations.to_string()),
        ("failed", failed.to_string()),
    ]
    .into_iter()
    .map(|(k, v)| (format!("drumdrive.subset.{k}"), v))
    .collect()
}

/// `subset.parquet`: one row per run and level; the threshold in the statistic's unit.
pub fn levels_table(e: &SubsetEstimate, op: ThresholdOp) -> Table {
    let levels: Vec<(usize, &Level)> = e
        .runs
        .iter()
        .enumerate()
        .flat_map(|(r, run)| run.levels.iter().map(move |l| (r, l)))
        .collect();
    let mut t = Table::new();
    t.push("run", Column::I64(levels.iter().map(|(r, _)| *r as i64).collect()));
    t.push(
        "level",
        Column::I64(levels.iter().map(|(_, l)| l.level as i64).collect()),
    );
    t.push(
        "threshold",
        Column::F64(levels.iter().map(|(_, l)| sign(op) * l.threshold).collect()),
    );
    t.push(
        "conditional_p",
        Column::F64(levels.iter().map(|(_, l)| l.conditional_p).collect()),
    );
    t.push(
        "samples",
        Column::I64(levels.iter().map(|(_, l)| l.samples as i64).collect()),
    );
    t.push(
        "acceptance_rate",
        Column::OptF64(levels.iter().map(|(_, l)| l.acceptance).collect()),
    );
    t.push("gamma", Column::F64(levels.iter().map(|(_, l)| l.gamma).collect()));
    t
}

/// `exceedance.parquet` of a subset study: the event's row (see the module documentation).
pub fn exceedance_table(sub: &StudySubset, e: &SubsetEstimate, (lo, hi): (f64, f64)) -> Table {
    let finite = |x: f64| x.is_finite().then_some(x);
    let mut t = Table::new();
    t.push("statistic", Column::Utf8(vec![sub.statistic.clone()]));
    t.push(
        "op",
        Column::Utf8(vec![match sub.op {
            ThresholdOp::Greater => ">".into(),
            ThresholdOp::Less => "<".into(),
        }]),
    );
    t.push("value", Column::F64(vec![sub.value]));
    t.push("k", Column::OptI64(vec![None]));
    t.push("n", Column::OptI64(vec![None]));
    t.push("p", Column::OptF64(vec![finite(e.p)]));
    t.push("cp_lo95", Column::OptF64(vec![None]));
    t.push("cp_hi95", Column::OptF64(vec![None]));
    t.push("p_conservative", Column::OptF64(vec![finite(e.p)]));
    t.push("cov", Column::OptF64(vec![finite(e.cov)]));
    t.push("cov_runs", Column::OptF64(vec![e.runs_cov.and_then(finite)]));
    t.push("lo95", Column::OptF64(vec![finite(lo)]));
    t.push("hi95", Column::OptF64(vec![finite(hi)]));
    t.push("evaluations", Column::I64(vec![e.evaluations as i64]));
    t
}
