//! A study's output directory and what lives in it:
//!
//! ```text
//! DIR/instances/part-K-of-N.parquet   one row per instance of shard K of N
//! DIR/spectra/part-K-of-N.parquet     that shard's spectra (with [fatigue])
//! DIR/summary.parquet                 per statistic: count, moments, quantiles, B10 …
//! DIR/exceedance.parquet              per threshold: k, n, p, Clopper–Pearson interval
//! DIR/spectra.parquet                 the spectra summed over every shard (with [fatigue])
//! ```
//!
//! [`StudyDir`] names these files, stages the summaries and spectra for a commit
//! ([`crate::output::files::commit`]: a set of files appears whole or not at all), and
//! `summarize`s a sharded study after [`Parts::check`] has proved that its parts form one
//! complete study; the summaries are bit-equal to an unsharded run's. The last three files
//! are the summary set: written together, and removed together when a shard is written
//! (they no longer describe the parts).

use super::parts::{describe, Part, Parts};
use super::plan::sobol_factors;
use super::sensitivity::{scalar_inputs, sensitivity_table, SobolDesign};
use super::shard::Shard;
use super::summary::{
    categories_table, continuous_statistics, exceedance_table, fate_metadata, fatigue_statistics, index_statistics,
    summary_table, Rows,
};
use crate::output::files::{commit, unstaged, OutputDir, Staged};
use crate::output::parquet::{column_names, read_table, stage_table, OutputError};
use crate::output::spectra_table::SpectraTotals;
use crate::provenance::{ComputedBy, Provenance};
use crate::scenario::study::{SamplingDesign, Threshold, ThresholdOp};
use crate::scenario::{Scenario, ScenarioError};
use std::path::{Path, PathBuf};

/// Why a study directory cannot be summarised.
#[derive(Debug, thiserror::Error)]
pub enum DirError {
    #[error("cannot read {}: {source}", .path.display())]
    Read { path: PathBuf, source: std::io::Error },
    #[error("no part-K-of-N.parquet files in {}", .0.display())]
    NoParts(PathBuf),
    #[error("{}: {why}", .path.display())]
    BadPartName { path: PathBuf, why: String },
    #[error("{} belongs to a split into {found} shards, the others to {expected}", .path.display())]
    MixedSplit { path: PathBuf, found: u64, expected: u64 },
    #[error(
        "{count} of the {n} parts are missing in {}: part {}{}",
        .dir.display(),
        list(.first),
        if *.count > .first.len() as u64 { ", …" } else { "" }
    )]
    Missing {
        /// The first missing K (at most a few).
        first: Vec<u64>,
        count: u64,
        n: u64,
        dir: PathBuf,
    },
    #[error("{} has study id {found} but part 0 has {expected}: the parts are not one study", .path.display())]
    OtherStudy {
        path: PathBuf,
        found: String,
        expected: String,
    },
    #[error("{} has no drumdrive.study_id: it is not a part of a study", .path.display())]
    NoStudyId { path: PathBuf },
    #[error("{} has no drumdrive.scenario with a [study] section", .path.display())]
    NoScenario { path: PathBuf },
    #[error("{}: {key} is {stored}, but its own metadata gives {computed}; the file was altered", .path.display())]
    IdMismatch {
        path: PathBuf,
        key: &'static str,
        stored: String,
        computed: String,
    },
    #[error("{} says it holds shard {found} (drumdrive.shard) but is named for shard {expected}", .path.display())]
    WrongShard {
        path: PathBuf,
        found: String,
        expected: String,
    },
    #[error("{} does not hold the instances of its shard: {detail}", .path.display())]
    WrongInstances { path: PathBuf, detail: String },
    #[error(
        "{} was computed by {found}, part 0 by {expected}: summarize refuses parts that differ in \
         backend, precision or device (drumdrive.compute_id) unless --allow-mixed",
        .path.display()
    )]
    MixedCompute {
        path: PathBuf,
        found: String,
        expected: String,
    },
    #[error("{}: {key} is {found}, but its instances part has {expected}", .path.display())]
    SpectraMismatch {
        path: PathBuf,
        key: &'static str,
        found: String,
        expected: String,
    },
    #[error("spectra part {k} of {n}: {source}")]
    SpectraPart { k: u64, n: u64, source: OutputError },
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// `0, 1, 5`.
fn list(ks: &[u64]) -> String {
    ks.iter().map(u64::to_string).collect::<Vec<_>>().join(", ")
}

/// The summary files written, for the caller to report.
#[derive(Debug, Clone, PartialEq)]
pub struct Summaries {
    pub summary: PathBuf,
    pub exceedance: PathBuf,
    /// `DIR/categories.parquet`: counts per value of the index columns.
    pub categories: PathBuf,
    /// `DIR/sensitivity.parquet`: rank correlations of the inputs with the statistics.
    pub sensitivity: PathBuf,
    /// `DIR/spectra.parquet`, with fatigue.
    pub spectra: Option<PathBuf>,
}

/// A study's output directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StudyDir {
    root: PathBuf,
}

impl StudyDir {
    pub fn new(root: &Path) -> StudyDir {
        StudyDir {
            root: root.to_path_buf(),
        }
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    /// `DIR/instances/`.
    pub fn instances_dir(&self) -> PathBuf {
        self.root.join("instances")
    }

    /// `DIR/instances/part-K-of-N.parquet`: the rows of `shard`.
    pub fn part(&self, shard: Shard) -> PathBuf {
        self.instances_dir().join(shard.file_name())
    }

    /// `DIR/spectra/`.
    pub fn spectra_dir(&self) -> PathBuf {
        self.root.join("spectra")
    }

    /// `DIR/spectra/part-K-of-N.parquet`: the spectra of `shard`.
    pub fn spectra_part(&self, shard: Shard) -> PathBuf {
        self.spectra_dir().join(shard.file_name())
    }

    pub fn summary(&self) -> PathBuf {
        self.root.join("summary.parquet")
    }

    pub fn exceedance(&self) -> PathBuf {
        self.root.join("exceedance.parquet")
    }

    /// `DIR/categories.parquet`: counts per value of the index columns (planet and tooth
    /// numbers of the peaks and worst teeth).
    pub fn categories(&self) -> PathBuf {
        self.root.join("categories.parquet")
    }

    /// `DIR/sensitivity.parquet`: rank correlations of the scalar inputs with the
    /// statistics ([`sensitivity_table`]).
    pub fn sensitivity(&self) -> PathBuf {
        self.root.join("sensitivity.parquet")
    }

    /// `DIR/subset.parquet`: a subset study's levels.
    pub fn subset(&self) -> PathBuf {
        self.root.join("subset.parquet")
    }

    /// `DIR/stop.parquet`: a stopped study's rounds and rule values.
    pub fn stop(&self) -> PathBuf {
        self.root.join("stop.parquet")
    }

    /// `DIR/spectra.parquet`, the spectra of the whole study.
    pub fn spectra(&self) -> PathBuf {
        self.root.join("spectra.parquet")
    }

    /// The summary set: `summary`, `exceedance`, `categories`, `sensitivity` and the whole
    /// study's `spectra`.
    pub fn summary_set(&self) -> [PathBuf; 5] {
        [
            self.summary(),
            self.exceedance(),
            self.categories(),
            self.sensitivity(),
            self.spectra(),
        ]
    }

    /// `drumdrive summarize DIR`: [`StudyDir::summarize_with`] refusing a mix of computations.
    pub fn summarize(&self) -> Result<Summaries, DirError> {
        self.summarize_with(false)
    }

    /// `drumdrive summarize DIR [--allow-mixed]`: proves that the parts form one complete
    /// study ([`Parts::check`]; with `allow_mixed` they may differ in `compute_id`), then
    /// writes its summary set at once, with the provenance of part 0 (or, for a mix, of every
    /// part: `drumdrive.mixed = true`, see [`summary_metadata`]). A summary-set file the
    /// study does not have (spectra without fatigue) is removed.
    pub fn summarize_with(&self, allow_mixed: bool) -> Result<Summaries, DirError> {
        let parts = Parts::check(&self.instances_dir(), allow_mixed)?;
        let scenario = &parts.scenario;
        let prov = Provenance::of_study(scenario, summary_computed_by(&parts));
        let meta = summary_metadata(&prov, &parts);
        let mut staged = self.stage_summaries(&parts.paths(), scenario, &meta)?;
        let spectra = self.merge_spectra(&parts, &meta)?;
        let summaries = Summaries {
            summary: self.summary(),
            exceedance: self.exceedance(),
            categories: self.categories(),
            sensitivity: self.sensitivity(),
            spectra: spectra.as_ref().map(|_| self.spectra()),
        };
        staged.extend(spectra);
        let stale = self.stale(&[], &staged);
        commit(staged, &stale)?;
        Ok(summaries)
    }

    /// The summary set and `also`, less the files of `staged`: what committing `staged`
    /// makes stale.
    pub fn stale(&self, also: &[PathBuf], staged: &[Staged]) -> Vec<PathBuf> {
        unstaged(self.summary_set().into_iter().chain(also.iter().cloned()), staged)
    }

    /// `DIR/summary.parquet`, `DIR/exceedance.parquet`, `DIR/categories.parquet` and
    /// `DIR/sensitivity.parquet` from `parts` (read wherever they are, under their temporary names too), staged with the
    /// metadata `meta` and the fate counts ([`fate_metadata`]). With fatigue, the damages and
    /// lives join the summary, and `target_life_h` adds `life < target` thresholds
    /// ([`thresholds`]).
    pub fn stage_summaries(
        &self,
        parts: &[PathBuf],
        scenario: &Scenario,
        meta: &[(String, String)],
    ) -> Result<Vec<Staged>, DirError> {
        let rows = Rows::open(parts)?;
        let columns = column_names(&parts[0])?;
        let extra = fatigue_statistics(&columns.iter().map(|s| s.as_str()).collect::<Vec<_>>());
        let mut meta = meta.to_vec();
        meta.extend(fate_metadata(parts)?);
        let summary = stage_table(&self.summary(), summary_table(&rows, &extra)?, &meta, true)?;
        let exceedance = stage_table(
            &self.exceedance(),
            exceedance_table(&rows, &thresholds(scenario, &extra))?,
            &meta,
            true,
        )?;
        let index = index_statistics(&columns.iter().map(|s| s.as_str()).collect::<Vec<_>>());
        let categories = stage_table(&self.categories(), categories_table(&rows, &index)?, &meta, true)?;
        let names: Vec<&str> = columns.iter().map(|s| s.as_str()).collect();
        let study = scenario.study().expect("a study's parts carry a [study] scenario");
        let (all, factors) = match study.design {
            SamplingDesign::Saltelli => (Some(Rows::open_all(parts)?), sobol_factors(study)),
            _ => (None, vec![]),
        };
        let sobol = all.as_ref().map(|rows| SobolDesign {
            rows,
            factors: &factors,
            seed: study.seed,
        });
        let sensitivity = stage_table(
            &self.sensitivity(),
            sensitivity_table(
                &rows,
                &scalar_inputs(&names),
                &continuous_statistics(&extra),
                sobol.as_ref(),
            )?,
            &meta,
            true,
        )?;
        Ok(vec![summary, exceedance, categories, sensitivity])
    }

    /// Creates `DIR/spectra/` and stages `totals` as shard `shard`'s spectra part.
    pub fn stage_spectra(
        &self,
        shard: Shard,
        totals: &SpectraTotals,
        prov: &Provenance,
        force: bool,
    ) -> Result<(OutputDir, Staged), DirError> {
        let dir = OutputDir::create(&self.spectra_dir())?;
        let staged = stage_table(
            &self.spectra_part(shard),
            totals.table(),
            &spectra_metadata(&prov.metadata(&shard.text()), totals),
            force,
        )?;
        Ok((dir, staged))
    }

    /// Stages `totals` as the whole study's `DIR/spectra.parquet`, with the summaries'
    /// metadata `meta`.
    pub fn stage_study_spectra(&self, totals: &SpectraTotals, meta: &[(String, String)]) -> Result<Staged, DirError> {
        Ok(stage_table(
            &self.spectra(),
            totals.table(),
            &spectra_metadata(meta, totals),
            true,
        )?)
    }

    /// Sums the spectra parts of `parts` (when the study has fatigue), each checked to be of
    /// its instances part's study, shard and computation, into a staged `DIR/spectra.parquet`.
    fn merge_spectra(&self, parts: &Parts, meta: &[(String, String)]) -> Result<Option<Staged>, DirError> {
        let scenario = &parts.scenario;
        let Some(config) = scenario.fatigue().map(|f| f.config().expect("validated")) else {
            return Ok(None);
        };
        let dt = scenario.run().dt;
        let window_s = scenario.study().expect("study scenario").window(dt).seconds(dt);
        let mut totals = SpectraTotals::new(config, window_s, false);
        for part in &parts.parts {
            let Shard { k, n } = part.shard;
            let path = self.spectra_part(part.shard);
            let t = read_table(&path).map_err(|source| DirError::SpectraPart { k, n, source })?;
            check_spectra_part(&path, t.metadata(), part, &parts.study_id)?;
            let count = t
                .metadata()
                .get("drumdrive.fatigue.instances")
                .and_then(|v| v.parse().ok())
                .unwrap_or(0);
            totals.add_table(&t, count)?;
        }
        Ok(Some(self.stage_study_spectra(&totals, meta)?))
    }
}

/// Fails unless the spectra part at `path` (metadata `meta`) says it is of study `study_id`,
/// of `part`'s shard and computed as `part` was (its compute id recomputed from its keys, as
/// for the parts).
pub(super) fn check_spectra_part(
    path: &Path,
    meta: &std::collections::BTreeMap<String, String>,
    part: &Part,
    study_id: &str,
) -> Result<(), DirError> {
    let key = |k: &str| meta.get(k).cloned().unwrap_or_default();
    let checks = [
        ("drumdrive.study_id", key("drumdrive.study_id"), study_id.to_string()),
        ("drumdrive.shard", key("drumdrive.shard"), part.shard.text()),
        (
            "drumdrive.compute_id",
            ComputedBy::from_metadata(meta).compute_id(),
            part.compute_id.clone(),
        ),
    ];
    for (key, found, expected) in checks {
        if found != expected {
            return Err(DirError::SpectraMismatch {
                path: path.to_path_buf(),
                key,
                found,
                expected,
            });
        }
    }
    Ok(())
}

/// How the summaries of `parts` were computed: part 0's computation, or for a mix the
/// backends and precisions there are, joined by `+`, without device keys.
fn summary_computed_by(parts: &Parts) -> ComputedBy {
    if !parts.mixed() {
        return parts.parts[0].computed_by.clone();
    }
    let joined = |field: fn(&ComputedBy) -> &String| {
        let mut seen: Vec<&str> = Vec::new();
        for p in &parts.parts {
            let v = field(&p.computed_by).as_str();
            if !seen.contains(&v) {
                seen.push(v);
            }
        }
        seen.join("+")
    };
    ComputedBy {
        backend: joined(|c| &c.backend),
        precision: joined(|c| &c.precision),
        device: Vec::new(),
    }
}

/// The metadata of a study's summary set: `prov`'s for the whole study (`drumdrive.shard =
/// all`) and `drumdrive.mixed = false`; for `parts` that differ in their computation,
/// `drumdrive.mixed = true`, `drumdrive.compute_id = mixed` and `drumdrive.mixed_parts`, one
/// `K/N backend precision (compute id)` per part, separated by `; `.
pub fn summary_metadata(prov: &Provenance, parts: &Parts) -> Vec<(String, String)> {
    if !parts.mixed() {
        return unmixed_summary_metadata(prov);
    }
    let mut meta = prov.metadata("all");
    for (key, value) in &mut meta {
        if key == "drumdrive.compute_id" {
            *value = "mixed".into();
        }
    }
    let described: Vec<String> = parts.parts.iter().map(describe).collect();
    meta.push(("drumdrive.mixed".into(), "true".into()));
    meta.push(("drumdrive.mixed_parts".into(), described.join("; ")));
    meta
}

/// The metadata of an unsharded study's summary set, computed by one backend: as
/// [`summary_metadata`] gives it for parts that do not mix.
pub fn unmixed_summary_metadata(prov: &Provenance) -> Vec<(String, String)> {
    let mut meta = prov.metadata("all");
    meta.push(("drumdrive.mixed".into(), "false".into()));
    meta
}

/// The study's thresholds: those of `[[study.threshold]]`, then with `target_life_h` one
/// `life < target` threshold for every life column among the fatigue statistics `extra`.
pub fn thresholds(scenario: &Scenario, extra: &[String]) -> Vec<Threshold> {
    let mut thresholds = scenario.study().expect("study scenario").threshold.clone();
    if let Some(target) = scenario.fatigue().and_then(|f| f.target_life_h) {
        let lives = extra.iter().filter(|c| c.starts_with("life_h_"));
        thresholds.extend(lives.map(|c| Threshold {
            statistic: c.clone(),
            op: ThresholdOp::Less,
            value: target,
        }));
    }
    thresholds
}

/// `meta` plus the spectra's own keys.
fn spectra_metadata(meta: &[(String, String)], totals: &SpectraTotals) -> Vec<(String, String)> {
    let mut meta = meta.to_vec();
    meta.extend(totals.metadata());
    meta
}
