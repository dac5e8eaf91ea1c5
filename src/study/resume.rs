//! `drumdrive study --resume`: a scheduler may run a shard's task again (node failure,
//! preemption, `--requeue`), so a task first asks whether its shard is already done.
//!
//! A shard is complete when every file it owns is there for this study: its instances part
//! passes the checks `summarize` makes of a part (`check_part`: every page decodes, the
//! study id is this study's, it names its shard and holds exactly the shard's instances), and
//! with `[fatigue]` its spectra part is of the same study, shard and computation; an
//! unsharded study also owns its summary set. A part of another study is an error: the
//! directory holds someone else's work. Anything else short of complete is redone.
//!
//! Before integrating, the task removes the temporary files its shard's files left behind
//! when an earlier task died ([`remove_dead_temps`]); a temp still locked by a live task
//! stops it.

use super::directory::{check_spectra_part, DirError, StudyDir};
use super::parts::check_part;
use super::plan::instance_count;
use super::shard::Shard;
use crate::output::files::remove_dead_temps;
use crate::output::parquet::{read_column_decoding_all, read_table, OutputError};
use crate::scenario::Scenario;
use std::path::PathBuf;

/// What a shard's task finds in the study directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ShardState {
    /// Every file the shard owns is complete for this study.
    Complete {
        /// How the part was computed (`K/N backend precision (compute id)`).
        computed_by: String,
    },
    /// An unsharded study's part is complete but its summary set is not: summarise only.
    SummariesMissing,
    /// Nothing of the shard is there.
    Absent,
    /// Something of the shard is there but not all of it, or not whole: integrate again.
    Incomplete {
        /// What is wrong, for the log.
        why: String,
    },
}

/// Why a shard cannot be resumed.
#[derive(Debug, thiserror::Error)]
pub enum ResumeError {
    #[error(
        "--resume: {} belongs to study {found}, not to this one ({expected}): the directory holds \
         another study's work; give another --out, or remove the part",
        .path.display()
    )]
    OtherStudy {
        path: PathBuf,
        found: String,
        expected: String,
    },
    #[error("--resume: {0}")]
    Output(#[from] OutputError),
}

/// The state of `shard` of the study of `scenario` (id `study_id`) in `dir`.
pub fn shard_state(
    dir: &StudyDir,
    shard: Shard,
    scenario: &Scenario,
    study_id: &str,
) -> Result<ShardState, ResumeError> {
    let path = dir.part(shard);
    if !path.exists() {
        return Ok(ShardState::Absent);
    }
    let table = match read_column_decoding_all(&path, "instance") {
        Ok(t) => t,
        Err(e) => return Ok(incomplete(e)),
    };
    if let Some(found) = table.metadata().get("drumdrive.study_id").filter(|id| *id != study_id) {
        return Err(ResumeError::OtherStudy {
            path,
            found: found.clone(),
            expected: study_id.to_string(),
        });
    }
    let total = instance_count(scenario.study().expect("a study scenario"));
    let part = match check_part(shard, path, &table, study_id, total) {
        Ok(p) => p,
        Err(e) => return Ok(incomplete(e)),
    };
    if scenario.fatigue().is_some() {
        let spectra = dir.spectra_part(shard);
        if !spectra.exists() {
            return Ok(incomplete(format!("{} is missing", spectra.display())));
        }
        let checked = read_table(&spectra)
            .map_err(DirError::from)
            .and_then(|t| check_spectra_part(&spectra, t.metadata(), &part, study_id));
        if let Err(e) = checked {
            return Ok(incomplete(e));
        }
    }
    let summaries = [dir.summary(), dir.exceedance(), dir.categories(), dir.sensitivity()];
    let spectra = scenario.fatigue().map(|_| dir.spectra());
    let summarised = summaries.iter().chain(&spectra).all(|p| p.exists());
    if shard == Shard::ALL && !summarised {
        return Ok(ShardState::SummariesMissing);
    }
    Ok(ShardState::Complete {
        computed_by: super::parts::describe(&part),
    })
}

/// Removes what dead tasks left of `shard`'s files in `dir`: temporaries of its instances
/// and spectra parts and, unsharded, of the summary set and `stop.parquet`. Returns them.
pub fn remove_dead_shard_temps(dir: &StudyDir, shard: Shard) -> Result<Vec<PathBuf>, ResumeError> {
    let mut owned = vec![dir.part(shard), dir.spectra_part(shard)];
    if shard == Shard::ALL {
        owned.extend(dir.summary_set());
        owned.push(dir.stop());
    }
    let mut removed = Vec::new();
    for path in owned {
        removed.extend(remove_dead_temps(&path)?);
    }
    Ok(removed)
}

fn incomplete(why: impl std::fmt::Display) -> ShardState {
    ShardState::Incomplete { why: why.to_string() }
}
