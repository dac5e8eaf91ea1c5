//! Runs a study's instances in chunks, each one batch of the [`Backend`] (on the CPU its
//! instances in parallel on the engine's rayon pool, on the GPU one device call), the chunks
//! in order, gathered into tables of at least [`ROW_GROUP_ROWS`] rows (one
//! Parquet row group each).
//!
//! Determinism contract: every instance is integrated alone from inputs that depend on
//! (seed, instance) — and, with `lhs`, the instance count — so a row is bitwise identical for
//! any thread count, chunk size or shard split. Rows leave in increasing instance order
//! because a chunk is complete before it is written; memory is bounded by one row group.

use super::fates::FateCounts;
use super::plan::{PlanError, StudyPlan};
use super::rows::{push_saltelli, table, Row};
use super::shard::Shard;
use crate::backends::{Backend, BackendError};
use crate::integration::{Batch, InstanceInputs, InstanceResult, Integration};
use crate::output::parquet::Table;
use crate::output::spectra_table::SpectraTotals;
use rayon::prelude::*;

/// Why a study stopped.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error(transparent)]
    Plan(#[from] PlanError),
    #[error("{0}")]
    Backend(#[from] BackendError),
    #[error(transparent)]
    Output(#[from] crate::output::parquet::OutputError),
    #[error("cannot start {threads} worker threads: {message}")]
    Threads { threads: usize, message: String },
}

/// Smallest row group handed to the sink, rows (the last may be smaller): chunks are gathered
/// until then, because a Parquet writer keeps every row group's metadata until it closes, so
/// chunk-sized groups would make a million-instance file's writer grow by tens of megabytes.
pub const ROW_GROUP_ROWS: usize = 2048;

/// How the work is split.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Execution {
    /// Worker threads (1 = sequential): the rayon pool the backend's batches run on.
    pub threads: usize,
    /// Instances per chunk (one backend batch), at most the backend's largest.
    pub chunk: usize,
    pub shard: Shard,
    /// A stopped study's round, instances: no chunk crosses a multiple of it, and the study
    /// may stop at each (`None`: no rounds).
    pub round: Option<u64>,
}

impl Execution {
    /// The round on `backend`: `round`, or rounded up to whole chunks where a partial chunk
    /// costs a whole one.
    pub fn round_on(&self, backend: &dyn Backend) -> Option<u64> {
        let chunk = self.chunk.clamp(1, backend.max_batch()) as u64;
        self.round.map(|r| {
            if backend.whole_batches() {
                r.div_ceil(chunk) * chunk
            } else {
                r
            }
        })
    }
}

/// What a shard's integration found besides its rows.
#[derive(Debug, Clone)]
pub struct Tally {
    /// With fatigue, the spectra summed over the shard's completed and stalled instances.
    pub spectra: Option<SpectraTotals>,
    /// How the shard's instances ended.
    pub fates: FateCounts,
}

/// Integrates `inputs` on `backend` after checking each drawn design
/// ([`StudyPlan::invalid_reason`], on the current rayon pool): the valid ones in one batch,
/// the invalid ones not at all ([`InstanceResult::invalid`]). Results in input order.
pub fn integrate_checked(
    plan: &StudyPlan,
    backend: &dyn Backend,
    inputs: &[InstanceInputs],
    how: &Integration,
) -> Result<Batch, BackendError> {
    let reasons: Vec<Option<String>> = inputs.par_iter().map(|i| plan.invalid_reason(i)).collect();
    if reasons.iter().all(Option::is_none) {
        return backend.integrate_batch(inputs, how);
    }
    let valid: Vec<InstanceInputs> = inputs
        .iter()
        .zip(&reasons)
        .filter(|(_, r)| r.is_none())
        .map(|(i, _)| i.clone())
        .collect();
    let mut batch = if valid.is_empty() {
        Batch {
            results: Vec::new(),
            spectra: Vec::new(),
        }
    } else {
        backend.integrate_batch(&valid, how)?
    };
    let mut integrated = std::mem::take(&mut batch.results).into_iter();
    batch.results = reasons
        .into_iter()
        .map(|r| match r {
            Some(rule) => InstanceResult::invalid(how, rule),
            None => integrated.next().expect("one result per valid input"),
        })
        .collect();
    Ok(batch)
}

/// The rayon pool of `threads` worker threads that a study's batches run on.
pub fn worker_pool(threads: usize) -> Result<rayon::ThreadPool, StudyError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| StudyError::Threads {
            threads,
            message: e.to_string(),
        })
}

/// Integrates this shard's instances of `plan` on `backend` ([`integrate_checked`]), calling
/// `sink` with tables of whole chunks (at least [`ROW_GROUP_ROWS`] rows but the last) in
/// instance order and `progress` with the instances done. Returns the fate counts and, with
/// fatigue, the spectra summed over this shard's completed and stalled instances (each
/// chunk's records or, on the GPU, its device sums are added, then dropped). Memory stays
/// one row group of rows plus one chunk of instances.
///
/// With rounds ([`Execution::round`]), `round_end` sees every chunk's rows and the
/// instances done, and the study stops when it returns true at the end of a round.
pub fn run_study(
    plan: &StudyPlan,
    how: &Integration,
    exec: &Execution,
    backend: &dyn Backend,
    sink: &mut dyn FnMut(Table) -> Result<(), StudyError>,
    progress: &mut dyn FnMut(u64),
    round_end: &mut dyn FnMut(&Table, u64) -> bool,
) -> Result<Tally, StudyError> {
    let pool = worker_pool(exec.threads)?;
    let mut indices = exec.shard.instances(plan.instances()).peekable();
    let mut done = 0;
    let window_s = how.window.seconds(how.dt);
    let mut spectra = how.fatigue.map(|c| SpectraTotals::new(c, window_s, false));
    let mut fates = FateCounts::default();
    let chunk_size = exec.chunk.clamp(1, backend.max_batch());
    let round = exec.round_on(backend);
    let mut pending: Option<Table> = None;
    while indices.peek().is_some() {
        let to_round_end = round.map_or(usize::MAX, |r| (r - done % r) as usize);
        let chunk: Vec<u64> = indices.by_ref().take(chunk_size.min(to_round_end)).collect();
        let inputs = pool.install(|| chunk.par_iter().map(|&i| plan.inputs(i)).collect::<Result<Vec<_>, _>>())?;
        let batch = pool.install(|| integrate_checked(plan, backend, &inputs, how))?;
        if let Some(totals) = spectra.as_mut() {
            batch.add_spectra_to(totals);
        }
        batch.results.iter().for_each(|r| fates.add(r));
        let rows: Vec<Row> = inputs
            .into_iter()
            .zip(batch.results)
            .map(|(inputs, result)| Row { inputs, result })
            .collect();
        let mut t = table(&rows, plan.scalar_columns(), how.fatigue.as_ref());
        if let Some(width) = plan.saltelli_width() {
            push_saltelli(&mut t, &rows, width);
        }
        let stop = round.is_some() && round_end(&t, done + chunk.len() as u64);
        match pending.as_mut() {
            Some(p) => p.append(t).expect("chunks of one study share a schema"),
            None => pending = Some(t),
        }
        if pending.as_ref().is_some_and(|p| p.rows() >= ROW_GROUP_ROWS) {
            sink(pending.take().expect("checked above"))?;
        }
        done += chunk.len() as u64;
        progress(done);
        if stop && round.is_some_and(|r| done % r == 0) {
            break;
        }
    }
    if let Some(p) = pending {
        sink(p)?;
    }
    Ok(Tally { spectra, fates })
}
