//! Runs a study's instances in chunks: the instances of a chunk in parallel (rayon) or in one
//! GPU call, the chunks in order, gathered into tables of at least [`ROW_GROUP_ROWS`] rows (one
//! Parquet row group each).
//!
//! Determinism contract: every instance is integrated alone from inputs that depend on
//! (seed, instance) — and, with `lhs`, the instance count — so a row is bitwise identical for
//! any thread count, chunk size or shard split. Rows leave in increasing instance order
//! because a chunk is complete before it is written; memory is bounded by one row group.

use super::outcome::{run_instance, InstanceError, Integration};
use super::plan::{PlanError, StudyPlan};
use super::rows::{table, Row};
use crate::backends::gpu::GpuStudyRunner;
use crate::output::parquet::Table;
use crate::output::spectra_table::SpectraTotals;
use rayon::prelude::*;

/// The instances `i` with `i mod n = k` (0 ≤ k < n).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub k: u64,
    pub n: u64,
}

impl Shard {
    /// The whole study.
    pub const ALL: Shard = Shard { k: 0, n: 1 };

    /// Parses `"K/N"`.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let bad = || format!("--shard {text}: expected K/N with integers 0 ≤ K < N");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n): (u64, u64) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if n == 0 || k >= n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    /// This shard's instances of a study of `total`.
    pub fn instances(&self, total: u64) -> impl Iterator<Item = u64> {
        (self.k..total).step_by(self.n as usize)
    }

    /// `part-K-of-N.parquet`.
    pub fn file_name(&self) -> String {
        format!("part-{}-of-{}.parquet", self.k, self.n)
    }
}

/// Why a study stopped.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error(transparent)]
    Plan(#[from] PlanError),
    #[error(transparent)]
    Instance(#[from] InstanceError),
    #[error(transparent)]
    Output(#[from] crate::output::parquet::OutputError),
    #[error("cannot start {threads} worker threads: {message}")]
    Threads { threads: usize, message: String },
    #[error(transparent)]
    Gpu(#[from] crate::backends::gpu::GpuError),
}

/// Smallest row group handed to the sink, rows (the last may be smaller): chunks are gathered
/// until then, because a Parquet writer keeps every row group's metadata until it closes, so
/// chunk-sized groups would make a million-instance file's writer grow by tens of megabytes.
pub const ROW_GROUP_ROWS: usize = 2048;

/// Which backend integrates the instances.
pub enum StudyBackend<'a> {
    /// The f64 CPU reference, instances of a chunk in parallel.
    Cpu,
    /// The WGSL backend, a chunk per call.
    Gpu(&'a GpuStudyRunner),
}

/// How the work is split.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Execution {
    /// Worker threads (1 = sequential).
    pub threads: usize,
    /// Instances per chunk (per row group).
    pub chunk: usize,
    pub shard: Shard,
}

/// Integrates this shard's instances of `plan` on `backend`, calling `sink` with tables of
/// whole chunks (at least [`ROW_GROUP_ROWS`] rows but the last) in instance order and
/// `progress` with the instances done. With fatigue, returns the spectra summed over this
/// shard's completed instances (each chunk's records or, on the GPU, its device sums are
/// added, then dropped). Memory stays
/// one row group of rows plus one chunk of instances.
pub fn run_study(
    plan: &StudyPlan,
    how: &Integration,
    exec: &Execution,
    backend: &StudyBackend,
    sink: &mut dyn FnMut(Table) -> Result<(), StudyError>,
    progress: &mut dyn FnMut(u64),
) -> Result<Option<SpectraTotals>, StudyError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(exec.threads)
        .build()
        .map_err(|e| StudyError::Threads {
            threads: exec.threads,
            message: e.to_string(),
        })?;
    let mut indices = exec.shard.instances(plan.instances()).peekable();
    let mut done = 0;
    let window_s = (how.window.n_to - how.window.n_from) as f64 * how.dt;
    let mut spectra = how.fatigue.map(|c| SpectraTotals::new(c, window_s, false));
    let chunk_size = match backend {
        StudyBackend::Cpu => exec.chunk.max(1),
        StudyBackend::Gpu(r) => exec.chunk.clamp(1, r.max_chunk()),
    };
    let mut pending: Option<Table> = None;
    while indices.peek().is_some() {
        let chunk: Vec<u64> = indices.by_ref().take(chunk_size).collect();
        let inputs = pool.install(|| chunk.par_iter().map(|&i| plan.inputs(i)).collect::<Result<Vec<_>, _>>())?;
        let (results, pooled) = match backend {
            StudyBackend::Cpu => {
                let results = pool.install(|| {
                    inputs
                        .par_iter()
                        .map(|x| run_instance::<f64>(x, how))
                        .collect::<Result<Vec<_>, _>>()
                })?;
                (results, Vec::new())
            }
            StudyBackend::Gpu(runner) => {
                let chunk = runner.run_chunk(&inputs, how)?;
                (chunk.results, chunk.spectra)
            }
        };
        let rows: Vec<Row> = inputs
            .into_iter()
            .zip(results)
            .map(|(inputs, result)| Row { inputs, result })
            .collect();
        let t = table(&rows, plan.scalar_columns(), how.fatigue.as_ref());
        match pending.as_mut() {
            Some(p) => p.append(t).expect("chunks of one study share a schema"),
            None => pending = Some(t),
        }
        if pending.as_ref().is_some_and(|p| p.rows() >= ROW_GROUP_ROWS) {
            sink(pending.take().expect("checked above"))?;
        }
        if let Some(totals) = spectra.as_mut() {
            // The CPU's records carry their own spectra, the GPU's chunk sums them.
            rows.iter()
                .filter_map(|r| r.result.fatigue.as_ref())
                .for_each(|f| totals.add(f));
            pooled.iter().for_each(|p| totals.add_pooled(p.instances, &p.spectra));
        }
        done += chunk.len() as u64;
        progress(done);
    }
    if let Some(p) = pending {
        sink(p)?;
    }
    Ok(spectra)
}
