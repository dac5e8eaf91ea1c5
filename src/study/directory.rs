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
//! [`StudyDir`] names these files, discovers and checks the parts of a sharded study, and
//! writes the summaries and the merged spectra (`summarize`), bit-equal to an unsharded run.

use super::shard::Shard;
use super::summary::{exceedance_table, fatigue_statistics, summary_table, Rows};
use crate::output::parquet::{column_names, read_column, read_table, write_table, OutputError};
use crate::output::spectra_table::SpectraTotals;
use crate::provenance::{ComputedBy, Provenance};
use crate::scenario::study::{Threshold, ThresholdOp};
use crate::scenario::{Scenario, ScenarioError};
use std::path::{Path, PathBuf};

/// Why a study directory cannot be summarised.
#[derive(Debug, thiserror::Error)]
pub enum DirError {
    #[error("cannot read {}: {source}", .path.display())]
    Read { path: PathBuf, source: std::io::Error },
    #[error("no part-K-of-N.parquet files in {}", .0.display())]
    NoParts(PathBuf),
    #[error("{} belongs to a split into {found} shards, the others to {expected}", .path.display())]
    MixedSplit { path: PathBuf, found: u64, expected: u64 },
    #[error("parts {missing:?} of {n} are missing in {}", .dir.display())]
    Missing { missing: Vec<u64>, n: u64, dir: PathBuf },
    #[error("{} has study id {found} but part 0 has {expected}: the parts are not one study", .path.display())]
    OtherStudy {
        path: PathBuf,
        found: String,
        expected: String,
    },
    #[error("part 0 has no drumdrive.scenario metadata")]
    NoScenario,
    #[error("spectra part {k} of {n}: {source}")]
    SpectraPart { k: u64, n: u64, source: OutputError },
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// The summary files written, for the caller to report.
#[derive(Debug, Clone, PartialEq)]
pub struct Summaries {
    pub summary: PathBuf,
    pub exceedance: PathBuf,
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

    /// `DIR/spectra/part-K-of-N.parquet`: the spectra of `shard`.
    pub fn spectra_part(&self, shard: Shard) -> PathBuf {
        self.root.join("spectra").join(shard.file_name())
    }

    pub fn summary(&self) -> PathBuf {
        self.root.join("summary.parquet")
    }

    pub fn exceedance(&self) -> PathBuf {
        self.root.join("exceedance.parquet")
    }

    /// `DIR/spectra.parquet`, the spectra of the whole study.
    pub fn spectra(&self) -> PathBuf {
        self.root.join("spectra.parquet")
    }

    /// The parts of a sharded study, in shard order, after checking that parts 0…N−1 of one
    /// split into N are all there and carry one study id.
    pub fn complete_parts(&self) -> Result<(u64, Vec<PathBuf>), DirError> {
        let dir = self.instances_dir();
        let read = |source| DirError::Read {
            path: dir.clone(),
            source,
        };
        let mut found: Vec<(Shard, PathBuf)> = Vec::new();
        for entry in std::fs::read_dir(&dir).map_err(read)? {
            let path = entry.map_err(read)?.path();
            let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default();
            if let Some(shard) = Shard::from_file_name(name) {
                found.push((shard, path));
            }
        }
        found.sort_by_key(|(s, _)| (s.k, s.n));
        let Some(&(Shard { n, .. }, _)) = found.first() else {
            return Err(DirError::NoParts(dir));
        };
        if let Some((s, p)) = found.iter().find(|(s, _)| s.n != n) {
            return Err(DirError::MixedSplit {
                path: p.clone(),
                found: s.n,
                expected: n,
            });
        }
        let present: Vec<u64> = found.iter().map(|(s, _)| s.k).collect();
        let missing: Vec<u64> = (0..n).filter(|k| !present.contains(k)).collect();
        if !missing.is_empty() {
            return Err(DirError::Missing { missing, n, dir });
        }
        Ok((n, found.into_iter().map(|(_, p)| p).collect()))
    }

    /// `drumdrive summarize DIR`: checks that the parts form one study and writes its
    /// summaries and merged spectra, with the provenance of part 0.
    pub fn summarize(&self) -> Result<Summaries, DirError> {
        let (n, parts) = self.complete_parts()?;
        let metas: Vec<_> = parts
            .iter()
            .map(|p| read_column(p, "instance").map(|t| t.metadata().clone()))
            .collect::<Result<_, _>>()?;
        let id =
            |m: &std::collections::BTreeMap<String, String>| m.get("drumdrive.study_id").cloned().unwrap_or_default();
        if let Some((p, m)) = parts.iter().zip(&metas).find(|(_, m)| id(m) != id(&metas[0])) {
            return Err(DirError::OtherStudy {
                path: p.clone(),
                found: id(m),
                expected: id(&metas[0]),
            });
        }
        let text = metas[0].get("drumdrive.scenario").ok_or(DirError::NoScenario)?;
        let scenario = Scenario::from_toml_str(text, "drumdrive.scenario of part 0")?;
        let prov = Provenance::of_study(&scenario, ComputedBy::from_metadata(&metas[0]));
        let mut written = self.write_summaries(&parts, &scenario, &prov)?;
        written.spectra = self.merge_spectra(n, &scenario, &prov)?;
        Ok(written)
    }

    /// Writes `DIR/summary.parquet` and `DIR/exceedance.parquet` from `parts`. With fatigue,
    /// the damages and lives join the summary, and `target_life_h` adds `life < target`
    /// thresholds ([`thresholds`]).
    pub fn write_summaries(
        &self,
        parts: &[PathBuf],
        scenario: &Scenario,
        prov: &Provenance,
    ) -> Result<Summaries, DirError> {
        let rows = Rows::open(parts)?;
        let meta = prov.metadata("all");
        let columns = column_names(&parts[0])?;
        let extra = fatigue_statistics(&columns.iter().map(|s| s.as_str()).collect::<Vec<_>>());
        let summaries = Summaries {
            summary: self.summary(),
            exceedance: self.exceedance(),
            spectra: None,
        };
        write_table(&summaries.summary, summary_table(&rows, &extra)?, &meta, true)?;
        write_table(
            &summaries.exceedance,
            exceedance_table(&rows, &thresholds(scenario, &extra))?,
            &meta,
            true,
        )?;
        Ok(summaries)
    }

    /// Writes `totals` as shard `shard`'s spectra part (and, for the whole study, as
    /// `DIR/spectra.parquet` too).
    pub fn write_spectra(&self, shard: Shard, totals: &SpectraTotals, prov: &Provenance) -> Result<(), DirError> {
        let path = self.spectra_part(shard);
        let parent = path.parent().expect("spectra/ has a parent");
        std::fs::create_dir_all(parent).map_err(|source| DirError::Read {
            path: parent.to_path_buf(),
            source,
        })?;
        write_table(
            &path,
            totals.table(),
            &spectra_metadata(prov, &shard.text(), totals),
            true,
        )?;
        if shard == Shard::ALL {
            write_table(
                &self.spectra(),
                totals.table(),
                &spectra_metadata(prov, "all", totals),
                true,
            )?;
        }
        Ok(())
    }

    /// Sums the `n` shards' spectra parts into `DIR/spectra.parquet` (when the study has
    /// fatigue).
    fn merge_spectra(&self, n: u64, scenario: &Scenario, prov: &Provenance) -> Result<Option<PathBuf>, DirError> {
        let Some(config) = scenario.fatigue().map(|f| f.config().expect("validated")) else {
            return Ok(None);
        };
        let dt = scenario.run().dt;
        let window_s = scenario.study().expect("study scenario").window(dt).seconds(dt);
        let mut totals = SpectraTotals::new(config, window_s, false);
        for k in 0..n {
            let t = read_table(&self.spectra_part(Shard { k, n })).map_err(|source| DirError::SpectraPart {
                k,
                n,
                source,
            })?;
            let count = t
                .metadata()
                .get("drumdrive.fatigue.instances")
                .and_then(|v| v.parse().ok())
                .unwrap_or(0);
            totals.add_table(&t, count)?;
        }
        write_table(
            &self.spectra(),
            totals.table(),
            &spectra_metadata(prov, "all", &totals),
            true,
        )?;
        Ok(Some(self.spectra()))
    }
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

/// Provenance plus the spectra's own keys.
fn spectra_metadata(prov: &Provenance, shard: &str, totals: &SpectraTotals) -> Vec<(String, String)> {
    let mut meta = prov.metadata(shard);
    meta.extend(totals.metadata());
    meta
}
