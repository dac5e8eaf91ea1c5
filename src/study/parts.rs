//! The proof that the parts in `DIR/instances/` form one complete study, which `summarize`
//! gives before it writes anything:
//!
//! - every file named `part-….parquet` has a canonical part name ([`Shard::from_file_name`]:
//!   no alias such as `part-01-of-3`, K < N), all belong to one split into N, and none of
//!   0…N−1 is missing;
//! - part 0's `drumdrive.study_id` is that of its own `drumdrive.scenario`, and every part
//!   has part 0's;
//! - every part says it is its shard (`drumdrive.shard`) and holds exactly that shard's
//!   instances K, K + N, … below the study's count, in order: together the parts hold every
//!   instance once, and their total is the study's;
//! - every page of every column of every part decodes (not only the columns summaries read);
//! - every part was computed as part 0 was (`drumdrive.compute_id`, recomputed from the part's
//!   backend keys and equal to the one it stores), unless a mix is allowed.

use super::directory::DirError;
use super::plan::instance_count;
use super::shard::Shard;
use crate::output::parquet::{read_column_decoding_all, ReadTable};
use crate::provenance::{ComputedBy, Provenance, StudyKey};
use crate::scenario::Scenario;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Missing parts named in an error; the rest are counted.
const MISSING_NAMED: usize = 8;

/// One part, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    pub shard: Shard,
    pub path: PathBuf,
    /// How its rows were computed.
    pub computed_by: ComputedBy,
    /// [`ComputedBy::compute_id`] of `computed_by`.
    pub compute_id: String,
}

/// The parts of one complete study, in shard order.
#[derive(Debug, Clone)]
pub struct Parts {
    /// The study's resolved scenario, from part 0.
    pub scenario: Scenario,
    /// The study id every part carries.
    pub study_id: String,
    pub parts: Vec<Part>,
}

impl Parts {
    /// Checks the parts in `instances` (`DIR/instances/`) as the module doc says; with
    /// `allow_mixed`, parts may differ in how they were computed.
    pub fn check(instances: &Path, allow_mixed: bool) -> Result<Parts, DirError> {
        let found = complete_split(instances, discover(instances)?)?;
        let mut first = Some(read_column_decoding_all(&found[0].1, "instance")?);
        let (scenario, study_id) = own_study(&found[0].1, first.as_ref().expect("read").metadata())?;
        let total = instance_count(scenario.study().expect("a study scenario"));
        let mut parts: Vec<Part> = Vec::with_capacity(found.len());
        for (shard, path) in found {
            let table = match first.take() {
                Some(t) => t,
                None => read_column_decoding_all(&path, "instance")?,
            };
            let part = check_part(shard, path, &table, &study_id, total)?;
            if let Some(p0) = parts
                .first()
                .filter(|p0| !allow_mixed && p0.compute_id != part.compute_id)
            {
                return Err(DirError::MixedCompute {
                    path: part.path.clone(),
                    found: describe(&part),
                    expected: describe(p0),
                });
            }
            parts.push(part);
        }
        Ok(Parts {
            scenario,
            study_id,
            parts,
        })
    }

    /// The part files, in shard order.
    pub fn paths(&self) -> Vec<PathBuf> {
        self.parts.iter().map(|p| p.path.clone()).collect()
    }

    /// The split's N.
    pub fn n(&self) -> u64 {
        self.parts[0].shard.n
    }

    /// Whether the parts differ in how they were computed.
    pub fn mixed(&self) -> bool {
        self.parts.iter().any(|p| p.compute_id != self.parts[0].compute_id)
    }
}

/// `K/N backend precision (compute id)`, for messages and `drumdrive.mixed_parts`.
pub fn describe(part: &Part) -> String {
    format!(
        "{} {} {} ({})",
        part.shard.text(),
        part.computed_by.backend,
        part.computed_by.precision,
        part.compute_id
    )
}

/// Every `part-….parquet` in `dir` with its shard; any such name that is not canonical is an
/// error. Other files (dot-temps, notes) are not parts. Sorted by shard.
pub fn discover(dir: &Path) -> Result<Vec<(Shard, PathBuf)>, DirError> {
    let read = |source| DirError::Read {
        path: dir.to_path_buf(),
        source,
    };
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(read)? {
        let path = entry.map_err(read)?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default();
        if !(name.starts_with("part-") && name.ends_with(".parquet")) {
            continue;
        }
        let shard = Shard::from_file_name(name).map_err(|why| DirError::BadPartName {
            path: path.clone(),
            why,
        })?;
        found.push((shard, path));
    }
    found.sort_by_key(|(s, _)| (s.k, s.n));
    Ok(found)
}

/// `found` after checking that it is parts 0…N−1 of one split into N (canonical names make
/// each K appear once).
fn complete_split(dir: &Path, found: Vec<(Shard, PathBuf)>) -> Result<Vec<(Shard, PathBuf)>, DirError> {
    let Some(&(Shard { n, .. }, _)) = found.first() else {
        return Err(DirError::NoParts(dir.to_path_buf()));
    };
    if let Some((s, p)) = found.iter().find(|(s, _)| s.n != n) {
        return Err(DirError::MixedSplit {
            path: p.clone(),
            found: s.n,
            expected: n,
        });
    }
    let count = n - found.len() as u64;
    if count > 0 {
        let mut present = found.iter().map(|(s, _)| s.k).peekable();
        let mut first = Vec::new();
        for k in 0..n {
            if present.next_if_eq(&k).is_none() {
                first.push(k);
                if first.len() == MISSING_NAMED {
                    break;
                }
            }
        }
        return Err(DirError::Missing {
            first,
            count,
            n,
            dir: dir.to_path_buf(),
        });
    }
    Ok(found)
}

/// Part 0's scenario and study id, after checking that the id is its scenario's.
fn own_study(path: &Path, meta: &BTreeMap<String, String>) -> Result<(Scenario, String), DirError> {
    let text = meta.get("drumdrive.scenario").ok_or_else(|| DirError::NoScenario {
        path: path.to_path_buf(),
    })?;
    let scenario = Scenario::from_toml_str(text, &format!("drumdrive.scenario of {}", path.display()))?;
    let Some(study) = scenario.study() else {
        return Err(DirError::NoScenario {
            path: path.to_path_buf(),
        });
    };
    let stored = study_id(path, meta)?;
    let computed = Provenance {
        scenario: text.clone(),
        dt: scenario.run().dt,
        computed_by: ComputedBy::from_metadata(meta),
        study: Some(StudyKey {
            seed: study.seed,
            design: study.design,
            instances: study.instances,
        }),
    }
    .study_id()
    .expect("a study has an id");
    if stored != computed {
        return Err(DirError::IdMismatch {
            path: path.to_path_buf(),
            key: "drumdrive.study_id",
            stored,
            computed,
        });
    }
    Ok((scenario, stored))
}

/// A part's `drumdrive.study_id`.
fn study_id(path: &Path, meta: &BTreeMap<String, String>) -> Result<String, DirError> {
    meta.get("drumdrive.study_id")
        .cloned()
        .ok_or_else(|| DirError::NoStudyId {
            path: path.to_path_buf(),
        })
}

/// Checks the part of `shard` at `path`, read whole into `table` (its instance column and
/// metadata), against the study `study` of `total` instances.
pub(super) fn check_part(
    shard: Shard,
    path: PathBuf,
    table: &ReadTable,
    study: &str,
    total: u64,
) -> Result<Part, DirError> {
    let meta = table.metadata();
    let id = study_id(&path, meta)?;
    if id != study {
        return Err(DirError::OtherStudy {
            path,
            found: id,
            expected: study.to_string(),
        });
    }
    let said = meta.get("drumdrive.shard").cloned().unwrap_or_default();
    if said != shard.text() {
        return Err(DirError::WrongShard {
            path,
            found: said,
            expected: shard.text(),
        });
    }
    if let Some(detail) = instances_differ(shard, &table.i64_column("instance")?, total) {
        return Err(DirError::WrongInstances { path, detail });
    }
    let computed_by = ComputedBy::from_metadata(meta);
    let compute_id = computed_by.compute_id();
    if let Some(stored) = meta.get("drumdrive.compute_id").filter(|s| **s != compute_id) {
        return Err(DirError::IdMismatch {
            path,
            key: "drumdrive.compute_id",
            stored: stored.clone(),
            computed: compute_id,
        });
    }
    Ok(Part {
        shard,
        path,
        computed_by,
        compute_id,
    })
}

/// How the instance column `ids` differs from the instances of `shard` of a study of
/// `total`; `None` when it holds exactly those, in order.
fn instances_differ(shard: Shard, ids: &[i64], total: u64) -> Option<String> {
    let expected = shard.instances(total).count();
    if let Some((row, (&found, want))) = ids
        .iter()
        .zip(shard.instances(total))
        .enumerate()
        .find(|(_, (&found, want))| u64::try_from(found) != Ok(*want))
    {
        return Some(format!(
            "row {row} holds instance {found}, where shard {} of a study of {total} instances has {want}",
            shard.text()
        ));
    }
    (ids.len() != expected).then(|| {
        format!(
            "it holds {} rows, shard {} of a study of {total} instances has {expected}",
            ids.len(),
            shard.text()
        )
    })
}
