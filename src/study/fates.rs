//! How a study's instances ended: counts per fate for stdout and the summary's metadata, and
//! the warning when many instances were invalid (issue 10 item 4).

use crate::integration::{Fate, InstanceResult};
use std::collections::BTreeMap;

/// Above this share of invalid instances a study warns on stderr (its exit code stays 0).
pub const INVALID_WARNING_SHARE: f64 = 0.01;

/// Instances per fate, and the invalid ones per broken field.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FateCounts {
    /// Indexed like [`Fate::NAMES`].
    counts: [u64; Fate::NAMES.len()],
    /// Per field of the first broken rule (`planetary.k_sp`, `run.dt`, …): how many invalid
    /// instances broke it and the first such rule in full.
    invalid_fields: BTreeMap<String, (u64, String)>,
}

impl FateCounts {
    /// Counts `r`.
    pub fn add(&mut self, r: &InstanceResult) {
        self.counts[r.fate.index()] += 1;
        if let (Fate::Invalid, Some(reason)) = (r.fate, &r.reason) {
            let field = reason.split(" = ").next().unwrap_or(reason).to_string();
            let slot = self.invalid_fields.entry(field).or_insert((0, reason.clone()));
            slot.0 += 1;
        }
    }

    /// Instances whose fate is named `name` (one of [`Fate::NAMES`]).
    pub fn count(&self, name: &str) -> u64 {
        Fate::NAMES
            .iter()
            .position(|n| *n == name)
            .map_or(0, |k| self.counts[k])
    }

    /// Instances counted.
    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// `"30 completed, 1 stalled, 1 invalid"`: the fates that occurred, in [`Fate::NAMES`] order.
    pub fn text(&self) -> String {
        let parts: Vec<String> = Fate::NAMES
            .iter()
            .zip(self.counts)
            .filter(|(_, c)| *c > 0)
            .map(|(name, c)| format!("{c} {}", name.replace('_', " ")))
            .collect();
        parts.join(", ")
    }

    /// The warning for stderr when more than [`INVALID_WARNING_SHARE`] of the instances are
    /// invalid: how many, and the commonest broken field with an example rule.
    pub fn invalid_warning(&self) -> Option<String> {
        let invalid = self.count("invalid");
        let total = self.total();
        if total == 0 || invalid as f64 <= INVALID_WARNING_SHARE * total as f64 {
            return None;
        }
        let (field, (n, example)) = self
            .invalid_fields
            .iter()
            .max_by_key(|(_, (n, _))| *n)
            .expect("invalid instances have reasons");
        Some(format!(
            "{invalid} of {total} instances ({:.1} %) drew a design that breaks a scenario rule and \
             were not integrated (fate invalid, counted in p_conservative); the commonest: {field} \
             ({n} instances), e.g. {example}",
            100.0 * invalid as f64 / total as f64
        ))
    }
}
