//! Stopping a study at a target confidence (`[study.stop]`, issue 13 item 1).
//!
//! The study runs in rounds. After each round (and at `max_instances`) the rules are
//! evaluated on every instance so far:
//! - `rel_half_width`, `abs_half_width`, `cov`: every threshold's Clopper–Pearson 95 %
//!   interval, from the counts `exceedance.parquet` gives ([`threshold_count`]);
//! - `mean_rel_half_width`: the Student-t 95 % interval of the mean of each listed statistic
//!   (its finite values, as the summary).
//!
//! The study stops after the first round at which all given rules hold. Under `random` the
//! instances are the first n of the study whatever n is, so the rows and summaries are those
//! of a fixed study of the count reached. The intervals stay nominal: a count chosen by
//! looking at the data covers slightly less than 95 % (README "Studies").

use super::summary::threshold_count;
use crate::output::parquet::{Column, Table};
use crate::scenario::study::{StudyStop, Threshold, FAILURE_FLAGS};
use crate::stats::binomial::clopper_pearson;
use crate::stats::sample::Summary;

/// The value of each rule after one round: the worst over its thresholds or statistics
/// (`+inf` while a relative rule's threshold has no exceedance yet, or a mean is 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoundValues {
    pub round: u64,
    pub n: u64,
    pub rel_half_width: Option<f64>,
    pub abs_half_width: Option<f64>,
    pub cov: Option<f64>,
    pub mean_rel_half_width: Option<f64>,
    /// Every given rule holds.
    pub met: bool,
}

/// The columns a stopped study's rules read, gathered round by round.
pub struct StopTracker {
    rules: StudyStop,
    thresholds: Vec<Threshold>,
    /// Per threshold its statistic's values; per failure flag its values; per mean
    /// statistic its values.
    threshold_values: Vec<Vec<Option<f64>>>,
    failed: Vec<bool>,
    means: Vec<Vec<Option<f64>>>,
    history: Vec<RoundValues>,
}

/// Column `name` of `t` as f64 (integers widened, booleans 0/1); `None` where absent.
fn column_values(t: &Table, name: &str) -> Option<Vec<Option<f64>>> {
    let (_, c) = t.columns.iter().find(|(n, _)| n == name)?;
    Some(match c {
        Column::F64(v) => v.iter().map(|&x| Some(x)).collect(),
        Column::OptF64(v) => v.clone(),
        Column::I64(v) => v.iter().map(|&x| Some(x as f64)).collect(),
        Column::OptI64(v) => v.iter().map(|x| x.map(|x| x as f64)).collect(),
        Column::Bool(v) => v.iter().map(|&b| Some(if b { 1.0 } else { 0.0 })).collect(),
        _ => return None,
    })
}

impl StopTracker {
    pub fn new(rules: &StudyStop, thresholds: &[Threshold]) -> StopTracker {
        StopTracker {
            rules: rules.clone(),
            thresholds: thresholds.to_vec(),
            threshold_values: vec![Vec::new(); thresholds.len()],
            failed: Vec::new(),
            means: vec![Vec::new(); rules.statistics.len()],
            history: Vec::new(),
        }
    }

    /// Takes a chunk's rows.
    pub fn add(&mut self, t: &Table) {
        let rows = t.rows();
        let mut failed = vec![false; rows];
        for flag in FAILURE_FLAGS {
            if let Some(v) = column_values(t, flag) {
                for (f, x) in failed.iter_mut().zip(v) {
                    *f |= x == Some(1.0);
                }
            }
        }
        self.failed.extend(failed);
        for (values, th) in self.threshold_values.iter_mut().zip(&self.thresholds) {
            values.extend(column_values(t, &th.statistic).unwrap_or_else(|| vec![None; rows]));
        }
        for (values, name) in self.means.iter_mut().zip(&self.rules.statistics) {
            values.extend(column_values(t, name).unwrap_or_else(|| vec![None; rows]));
        }
    }

    /// Evaluates the rules on every instance so far, as round `history.len() + 1`, records
    /// the values and returns them.
    pub fn evaluate(&mut self) -> RoundValues {
        let r = &self.rules;
        let (mut rel, mut abs, mut cov) = (0.0_f64, 0.0_f64, 0.0_f64);
        for (values, th) in self.threshold_values.iter().zip(&self.thresholds) {
            let (k, n) = threshold_count(values, &self.failed, th);
            let (lo, hi) = if n > 0 { clopper_pearson(k, n, 0.95) } else { (0.0, 1.0) };
            let half = 0.5 * (hi - lo);
            let p = if n > 0 { k as f64 / n as f64 } else { 0.0 };
            abs = abs.max(half);
            rel = rel.max(if k > 0 { half / p } else { f64::INFINITY });
            cov = cov.max(if k > 0 {
                ((1.0 - p) / (n as f64 * p)).sqrt()
            } else {
                f64::INFINITY
            });
        }
        let mut mean_rel = 0.0_f64;
        for values in &self.means {
            let finite: Vec<f64> = values.iter().flatten().copied().filter(|v| v.is_finite()).collect();
            let s = Summary::of(&finite);
            let half = 0.5 * (s.mean_hi95 - s.mean_lo95);
            let value = half / s.mean.abs();
            mean_rel = mean_rel.max(if value.is_nan() { f64::INFINITY } else { value });
        }
        let holds = |value: f64, bound: Option<f64>| bound.is_none_or(|b| value <= b);
        let round = RoundValues {
            round: self.history.len() as u64 + 1,
            n: self.failed.len() as u64,
            rel_half_width: r.rel_half_width.map(|_| rel),
            abs_half_width: r.abs_half_width.map(|_| abs),
            cov: r.cov.map(|_| cov),
            mean_rel_half_width: r.mean_rel_half_width.map(|_| mean_rel),
            met: holds(rel, r.rel_half_width)
                && holds(abs, r.abs_half_width)
                && holds(cov, r.cov)
                && holds(mean_rel, r.mean_rel_half_width),
        };
        self.history.push(round);
        round
    }

    /// The rounds so far.
    pub fn history(&self) -> &[RoundValues] {
        &self.history
    }

    /// `stop.parquet`: one row per round, `round, n, rel_half_width, abs_half_width, cov,
    /// mean_rel_half_width, met` (a rule not given is null).
    pub fn table(&self) -> Table {
        let h = &self.history;
        let col = |f: fn(&RoundValues) -> Option<f64>| Column::OptF64(h.iter().map(f).collect());
        let mut t = Table::new();
        t.push("round", Column::I64(h.iter().map(|r| r.round as i64).collect()));
        t.push("n", Column::I64(h.iter().map(|r| r.n as i64).collect()));
        t.push("rel_half_width", col(|r| r.rel_half_width));
        t.push("abs_half_width", col(|r| r.abs_half_width));
        t.push("cov", col(|r| r.cov));
        t.push("mean_rel_half_width", col(|r| r.mean_rel_half_width));
        t.push("met", Column::Bool(h.iter().map(|r| r.met).collect()));
        t
    }
}
