//! `drumdrive compare DIR_A DIR_B`: two studies of the same seed and instance count that
//! differ in the design (tip relief on and off, say) compared instance by instance (issue 13
//! item 4). Every draw is keyed by its path and the instance (`study::plan`), so instance i of
//! both studies saw the same tolerances, errors and inclusions wherever the designs share a
//! path: common random numbers, and the paired differences are far tighter than the two
//! studies' own intervals.
//!
//! Per statistic: the mean of B − A over the instances where both have a finite value, with
//! its Student-t 95 % interval. Per threshold of study A: the exceedance of each study over the
//! instances where both have a value, the discordant pairs, and McNemar's exact two-sided test
//! of equal exceedance (the binomial test of the discordant pairs at ½).

use super::directory::{DirError, StudyDir};
use super::parts::Parts;
use super::summary::{fatigue_statistics, is_index_column, Rows};
use crate::output::parquet::{column_names, Column, Table};
use crate::scenario::study::{Threshold, ThresholdOp};
use crate::stats::binomial::binomial_cdf;
use crate::stats::sample::Summary;
use crate::stats::window::NUMERIC_STATISTICS;

/// Why two studies cannot be compared.
#[derive(Debug, thiserror::Error)]
pub enum PairError {
    #[error(transparent)]
    Dir(#[from] DirError),
    #[error(transparent)]
    Output(#[from] crate::output::parquet::OutputError),
    #[error(
        "the studies differ in {what} ({a} in A, {b} in B): a paired comparison needs the same \
         seed, design and instance count, so that instance i drew the same inputs in both"
    )]
    NotPaired { what: &'static str, a: String, b: String },
}

/// One statistic's paired difference B − A.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    pub statistic: String,
    /// Instances where both studies have a finite value.
    pub n: u64,
    pub mean_a: f64,
    pub mean_b: f64,
    pub mean_diff: f64,
    pub diff_lo95: f64,
    pub diff_hi95: f64,
}

/// One threshold's exceedance in both studies.
#[derive(Debug, Clone, PartialEq)]
pub struct PairedExceedance {
    pub threshold: Threshold,
    /// Instances where both studies have a value.
    pub n: u64,
    pub k_a: u64,
    pub k_b: u64,
    /// Instances beyond the threshold in A only, and in B only.
    pub only_a: u64,
    pub only_b: u64,
    /// McNemar's exact two-sided p-value.
    pub mcnemar_p: f64,
}

/// What `compare` found.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub differences: Vec<Difference>,
    pub exceedances: Vec<PairedExceedance>,
    /// The `drumdrive.study_id` of study A and of study B.
    pub study_ids: [String; 2],
}

/// Compares study `b` with study `a` (both complete: [`Parts::check`], mixed computations
/// allowed); refuses studies whose seed, sampling design or instance count differ.
pub fn compare_studies(a: &StudyDir, b: &StudyDir) -> Result<Comparison, PairError> {
    let (pa, pb) = (
        Parts::check(&a.instances_dir(), true)?,
        Parts::check(&b.instances_dir(), true)?,
    );
    let (sa, sb) = (
        pa.scenario.study().expect("a study scenario"),
        pb.scenario.study().expect("a study scenario"),
    );
    let same = |what: &'static str, x: String, y: String| {
        if x == y {
            Ok(())
        } else {
            Err(PairError::NotPaired { what, a: x, b: y })
        }
    };
    same("seed", sa.seed.to_string(), sb.seed.to_string())?;
    same("instances", sa.instances.to_string(), sb.instances.to_string())?;
    same("design", format!("{:?}", sa.design), format!("{:?}", sb.design))?;
    let (ra, rb) = (Rows::open(&pa.paths())?, Rows::open(&pb.paths())?);
    let columns_a = column_names(&pa.paths()[0])?;
    let columns_b = column_names(&pb.paths()[0])?;
    let shared: Vec<&str> = columns_a
        .iter()
        .filter(|c| columns_b.contains(c))
        .map(String::as_str)
        .collect();
    let statistics: Vec<String> = NUMERIC_STATISTICS
        .iter()
        .filter(|s| !is_index_column(s))
        .map(|s| s.to_string())
        .chain(fatigue_statistics(&shared))
        .collect();
    let mut differences = Vec::new();
    for name in &statistics {
        let (x, y) = (ra.column(name)?, rb.column(name)?);
        differences.push(difference(name, &x, &y));
    }
    let mut exceedances = Vec::new();
    for th in &sa.threshold {
        let (x, y) = (ra.column(&th.statistic)?, rb.column(&th.statistic)?);
        exceedances.push(paired_exceedance(th, &x, &y));
    }
    Ok(Comparison {
        differences,
        exceedances,
        study_ids: [pa.study_id, pb.study_id],
    })
}

/// The paired difference `y − x` of statistic `name` over the instances where both are finite.
pub fn difference(name: &str, x: &[Option<f64>], y: &[Option<f64>]) -> Difference {
    let pairs: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter_map(|(a, b)| Some(((*a)?, (*b)?)))
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .collect();
    let diffs: Vec<f64> = pairs.iter().map(|(a, b)| b - a).collect();
    let mean = |v: Vec<f64>| Summary::of(&v).mean;
    let d = Summary::of(&diffs);
    Difference {
        statistic: name.to_string(),
        n: pairs.len() as u64,
        mean_a: mean(pairs.iter().map(|p| p.0).collect()),
        mean_b: mean(pairs.iter().map(|p| p.1).collect()),
        mean_diff: d.mean,
        diff_lo95: d.mean_lo95,
        diff_hi95: d.mean_hi95,
    }
}

/// Exceedance of `th` in `x` (A) and `y` (B) over the instances where both have a value.
pub fn paired_exceedance(th: &Threshold, x: &[Option<f64>], y: &[Option<f64>]) -> PairedExceedance {
    let beyond = |v: f64| match th.op {
        ThresholdOp::Greater => v > th.value,
        ThresholdOp::Less => v < th.value,
    };
    let (mut n, mut k_a, mut k_b, mut only_a, mut only_b) = (0, 0, 0, 0, 0);
    for (a, b) in x.iter().zip(y) {
        let (Some(a), Some(b)) = (a, b) else { continue };
        let (ea, eb) = (beyond(*a), beyond(*b));
        n += 1;
        k_a += ea as u64;
        k_b += eb as u64;
        only_a += (ea && !eb) as u64;
        only_b += (eb && !ea) as u64;
    }
    PairedExceedance {
        threshold: th.clone(),
        n,
        k_a,
        k_b,
        only_a,
        only_b,
        mcnemar_p: mcnemar_exact(only_a, only_b),
    }
}

/// McNemar's exact two-sided test of `b` against `c` discordant pairs: twice the binomial
/// probability of at most `min(b, c)` of `b + c` at ½, at most 1 (1 without discordant pairs).
pub fn mcnemar_exact(b: u64, c: u64) -> f64 {
    let n = b + c;
    if n == 0 {
        return 1.0;
    }
    (2.0 * binomial_cdf(b.min(c), n, 0.5)).min(1.0)
}

impl Comparison {
    /// `compare.parquet`: one row per statistic (`kind = "statistic"`: `n, mean_a, mean_b,
    /// mean_diff, diff_lo95, diff_hi95`) and per threshold (`kind = "threshold"`: `op, value,
    /// n, p_a, p_b, only_a, only_b, mcnemar_p`); columns that do not apply are null.
    pub fn table(&self) -> Table {
        let (d, e) = (&self.differences, &self.exceedances);
        let finite = |v: f64| v.is_finite().then_some(v);
        let ratio = |k: u64, n: u64| (n > 0).then(|| k as f64 / n as f64);
        let stat = |f: fn(&Difference) -> f64| {
            Column::OptF64(d.iter().map(|x| finite(f(x))).chain(e.iter().map(|_| None)).collect())
        };
        let mut t = Table::new();
        let kinds = d.iter().map(|_| "statistic").chain(e.iter().map(|_| "threshold"));
        t.push("kind", Column::Utf8(kinds.map(String::from).collect()));
        let names = d
            .iter()
            .map(|x| x.statistic.clone())
            .chain(e.iter().map(|x| x.threshold.statistic.clone()));
        t.push("statistic", Column::Utf8(names.collect()));
        t.push(
            "op",
            Column::OptUtf8(threshold_rows(d.len(), e, |x| Some(op(&x.threshold).to_string()))),
        );
        t.push(
            "value",
            Column::OptF64(threshold_rows(d.len(), e, |x| Some(x.threshold.value))),
        );
        let n = d.iter().map(|x| x.n as i64).chain(e.iter().map(|x| x.n as i64));
        t.push("n", Column::I64(n.collect()));
        t.push("mean_a", stat(|x| x.mean_a));
        t.push("mean_b", stat(|x| x.mean_b));
        t.push("mean_diff", stat(|x| x.mean_diff));
        t.push("diff_lo95", stat(|x| x.diff_lo95));
        t.push("diff_hi95", stat(|x| x.diff_hi95));
        t.push("p_a", Column::OptF64(threshold_rows(d.len(), e, |x| ratio(x.k_a, x.n))));
        t.push("p_b", Column::OptF64(threshold_rows(d.len(), e, |x| ratio(x.k_b, x.n))));
        t.push(
            "only_a",
            Column::OptI64(threshold_rows(d.len(), e, |x| Some(x.only_a as i64))),
        );
        t.push(
            "only_b",
            Column::OptI64(threshold_rows(d.len(), e, |x| Some(x.only_b as i64))),
        );
        t.push(
            "mcnemar_p",
            Column::OptF64(threshold_rows(d.len(), e, |x| Some(x.mcnemar_p))),
        );
        t
    }

    /// The keys of `compare.parquet`: `drumdrive.compare_a` and `drumdrive.compare_b`, the two
    /// studies' ids, which say what was compared.
    pub fn metadata(&self) -> Vec<(String, String)> {
        vec![
            ("drumdrive.compare_a".into(), self.study_ids[0].clone()),
            ("drumdrive.compare_b".into(), self.study_ids[1].clone()),
        ]
    }

    /// The comparison as text for stdout, one line per statistic and threshold.
    pub fn report(&self) -> String {
        let mut out: Vec<String> = self
            .differences
            .iter()
            .map(|d| {
                format!(
                    "{}: B − A = {:.6e} [{:.6e}, {:.6e}] over {} pairs (A {:.6e}, B {:.6e})",
                    d.statistic, d.mean_diff, d.diff_lo95, d.diff_hi95, d.n, d.mean_a, d.mean_b
                )
            })
            .collect();
        for e in &self.exceedances {
            out.push(format!(
                "P({} {} {}): A {} of {}, B {} of {}; A only {}, B only {}; McNemar exact p = {:.4}",
                e.threshold.statistic,
                op(&e.threshold),
                e.threshold.value,
                e.k_a,
                e.n,
                e.k_b,
                e.n,
                e.only_a,
                e.only_b,
                e.mcnemar_p
            ));
        }
        out.join("\n")
    }
}

/// A column that is null on the `statistics` statistic rows and `f` of each threshold row.
fn threshold_rows<T>(
    statistics: usize,
    e: &[PairedExceedance],
    f: impl Fn(&PairedExceedance) -> Option<T>,
) -> Vec<Option<T>> {
    std::iter::repeat_with(|| None)
        .take(statistics)
        .chain(e.iter().map(f))
        .collect()
}

/// `>` or `<`.
fn op(th: &Threshold) -> &'static str {
    match th.op {
        ThresholdOp::Greater => ">",
        ThresholdOp::Less => "<",
    }
}
