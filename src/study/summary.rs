//! `summary.parquet` and `exceedance.parquet`, computed after integration by reading the
//! instance rows back column by column (so a million-row study never sits in memory whole).
//! Parts are put in instance order first, so a sharded study summarises bit-equal to an
//! unsharded one.

use super::rows::TOOTH_DAMAGE_NAMES;
use crate::integration::Fate;
use crate::output::parquet::{column_names, read_column, read_table, Column, OutputError, Table};
use crate::scenario::study::{Threshold, ThresholdOp, FAILURE_FLAGS};
use crate::stats::binomial::{clopper_pearson, quantile_interval};
use crate::stats::quantile::quantile_sorted;
use crate::stats::sample::Summary;
use crate::stats::window::NUMERIC_STATISTICS;
use std::path::{Path, PathBuf};

/// The rows of all parts, in instance order, read one column at a time: of a saltelli study
/// only its A rows ([`Rows::open`]) or all ([`Rows::open_all`]).
pub struct Rows {
    parts: Vec<PathBuf>,
    /// For each part, its row positions in the global instance order.
    order: Vec<usize>,
    len: usize,
}

impl Rows {
    /// Reads the `instance` column of every part and orders the rows by it. Of a saltelli
    /// study (a `sobol_matrix` column) only the A rows are kept: they are a random sample of
    /// the inputs, which the B and A_B^(f) rows are not (issue 13 item 2).
    pub fn open(parts: &[PathBuf]) -> Result<Rows, OutputError> {
        Rows::open_where(parts, true)
    }

    /// Every row of every part in instance order, the B and A_B^(f) rows of a saltelli study
    /// too.
    pub fn open_all(parts: &[PathBuf]) -> Result<Rows, OutputError> {
        Rows::open_where(parts, false)
    }

    fn open_where(parts: &[PathBuf], a_rows_only: bool) -> Result<Rows, OutputError> {
        let (mut ids, mut keep): (Vec<i64>, Vec<bool>) = (Vec::new(), Vec::new());
        for p in parts {
            let part_ids = read_column(p, "instance")?.i64_column("instance")?;
            if a_rows_only && column_names(p)?.iter().any(|c| c == SOBOL_MATRIX) {
                keep.extend(
                    read_column(p, SOBOL_MATRIX)?
                        .i64_column(SOBOL_MATRIX)?
                        .iter()
                        .map(|&m| m == 0),
                );
            } else {
                keep.extend(part_ids.iter().map(|_| true));
            }
            ids.extend(part_ids);
        }
        let mut order: Vec<usize> = (0..ids.len()).filter(|&i| keep[i]).collect();
        order.sort_by_key(|&i| ids[i]);
        Ok(Rows {
            parts: parts.to_vec(),
            len: order.len(),
            order,
        })
    }

    /// Column `name` of every row as f64 (integers widened, booleans as 0/1), nulls as `None`,
    /// in instance order.
    pub fn column(&self, name: &str) -> Result<Vec<Option<f64>>, OutputError> {
        let mut all: Vec<Option<f64>> = Vec::with_capacity(self.len);
        for p in &self.parts {
            let t = read_column(p, name)?;
            let values: Vec<Option<f64>> = match t.data_type(name)? {
                arrow::datatypes::DataType::Int64 => t
                    .opt_i64_column(name)?
                    .into_iter()
                    .map(|v| v.map(|x| x as f64))
                    .collect(),
                arrow::datatypes::DataType::Boolean => t
                    .bool_column(name)?
                    .into_iter()
                    .map(|b| Some(if b { 1.0 } else { 0.0 }))
                    .collect(),
                _ => t.opt_f64_column(name)?,
            };
            all.extend(values);
        }
        Ok(self.order.iter().map(|&i| all[i]).collect())
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// The row column of a saltelli study's matrix (`study::rows::push_saltelli`).
pub const SOBOL_MATRIX: &str = "sobol_matrix";

/// `NaN` (an empty or single-value moment) as null.
fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// The damage and life columns of a study with fatigue (`damage_*` and `life_h_*`, not the
/// worst tooth's index or planet: [`is_index_column`]), in file order. `damage_bending_planet`
/// is the planet's bending damage, not an index (issue 13 item 4: it was filtered out).
pub fn fatigue_statistics(columns: &[&str]) -> Vec<String> {
    columns
        .iter()
        .filter(|c| c.starts_with("damage_") || c.starts_with("life_h_"))
        .filter(|c| !is_index_column(c))
        .map(|c| c.to_string())
        .collect()
}

/// Whether row column `name` holds an index (a planet or tooth number), which gets counts per
/// value (`categories.parquet`) instead of moments: `peak_sp_planet`, `peak_pr_planet`, and
/// per tooth damage column `damage_<name>_tooth` and `damage_<name>_planet`.
pub fn is_index_column(name: &str) -> bool {
    INDEX_STATISTICS.contains(&name)
        || TOOTH_DAMAGE_NAMES
            .iter()
            .any(|d| name == format!("damage_{d}_tooth") || name == format!("damage_{d}_planet"))
}

/// The statistics that are summarised and ranked against the inputs: the numeric window
/// statistics that are not indices, then `extra` (the damages and lives of a study with
/// fatigue).
pub fn continuous_statistics(extra: &[String]) -> Vec<String> {
    NUMERIC_STATISTICS
        .iter()
        .filter(|s| !is_index_column(s))
        .map(|s| s.to_string())
        .chain(extra.iter().cloned())
        .collect()
}

/// The index columns among the window statistics.
pub const INDEX_STATISTICS: [&str; 2] = ["peak_sp_planet", "peak_pr_planet"];

/// The index columns of a study with columns `columns`, in file order.
pub fn index_statistics(columns: &[&str]) -> Vec<String> {
    columns
        .iter()
        .filter(|c| is_index_column(c))
        .map(|c| c.to_string())
        .collect()
}

/// `categories.parquet`: per index column `statistic, value, count` for every value that
/// occurs (ascending), nulls not counted.
pub fn categories_table(rows: &Rows, index: &[String]) -> Result<Table, OutputError> {
    let (mut names, mut values, mut counts) = (Vec::new(), Vec::new(), Vec::new());
    for name in index {
        let mut seen: std::collections::BTreeMap<i64, i64> = std::collections::BTreeMap::new();
        for v in rows.column(name)?.into_iter().flatten() {
            *seen.entry(v as i64).or_insert(0) += 1;
        }
        for (value, count) in seen {
            names.push(name.clone());
            values.push(value);
            counts.push(count);
        }
    }
    let mut t = Table::new();
    t.push("statistic", Column::Utf8(names));
    t.push("value", Column::I64(values));
    t.push("count", Column::I64(counts));
    Ok(t)
}

/// Why the quantiles of `QUANTILES` a sample of `n` values cannot resolve (`n·(1 − q) < 1`)
/// are null, or `None` when it resolves them all.
fn quantile_note(n: usize) -> Option<String> {
    let unresolved: Vec<String> = QUANTILES
        .iter()
        .filter(|(_, q)| !resolves(n, *q))
        .map(|(name, q)| format!("{name} needs n ≥ {}", (1.0 / (1.0 - q)).round()))
        .collect();
    (!unresolved.is_empty()).then(|| format!("{}; n = {n}", unresolved.join(", ")))
}

/// The quantile columns and their levels.
const QUANTILES: [(&str, f64); 4] = [("q50", 0.5), ("q90", 0.9), ("q99", 0.99), ("q999", 0.999)];

/// Whether `n` values resolve the `q` quantile: `n·(1 − q) ≥ 1`, at least one value beyond it.
fn resolves(n: usize, q: f64) -> bool {
    // Rounded: 1000·(1 − 0.999) is 0.99999… in binary.
    (n as f64 * (1.0 - q) * 1e9).round() >= 1e9
}

/// The B10 life (the 10 % quantile, type 7) and its distribution-free 95 % order-statistic
/// interval; bounds `None` where the sample is too small.
fn b10(values: &[f64]) -> [Option<f64>; 3] {
    if values.is_empty() {
        return [None; 3];
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let (lo, hi) = quantile_interval(sorted.len() as u64, 0.1, 0.95);
    let at = |rank: Option<u64>| rank.map(|r| sorted[r as usize - 1]);
    [Some(quantile_sorted(&sorted, 0.1)), at(lo), at(hi)]
}

/// `summary.parquet`: one row per numeric statistic that is not an index (then the damages and
/// lives named in `extra`): `statistic, count, n_null, n_censored, n_infinite, mean, sd
/// (n − 1), min, max, q50, q90, q99, q999 (Hyndman–Fan type 7), mean_lo95, mean_hi95`
/// (Student t), for lives `b10, b10_lo95, b10_hi95`, and `quantile_note`. Censored:
/// `motor_recovery_time_s` not recovered by `t_to`. Infinite values (a life without damage)
/// count in `n_infinite` and are left out of mean, sd and the mean's interval; min, max,
/// quantiles and B10 take every value (an infinite one is null). A quantile the sample cannot
/// resolve (`n·(1 − q) < 1`) is null and `quantile_note` says why.
pub fn summary_table(rows: &Rows, extra: &[String]) -> Result<Table, OutputError> {
    let censored = rows
        .column("motor_recovery_censored")?
        .iter()
        .filter(|v| **v == Some(1.0))
        .count() as i64;
    let mut names = Vec::new();
    let (mut count, mut n_null, mut n_censored) = (Vec::new(), Vec::new(), Vec::new());
    let (mut n_infinite, mut notes) = (Vec::new(), Vec::new());
    let mut moments: [Vec<Option<f64>>; 10] = Default::default();
    let mut b10s: [Vec<Option<f64>>; 3] = Default::default();
    for name in &continuous_statistics(extra) {
        let values: Vec<f64> = rows.column(name)?.into_iter().flatten().collect();
        let finite_values: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        let s = Summary::of(&values);
        let m = Summary::of(&finite_values);
        names.push(name.clone());
        count.push(s.count as i64);
        n_null.push((rows.len() - s.count) as i64);
        n_censored.push(if name == "motor_recovery_time_s" { censored } else { 0 });
        n_infinite.push((values.len() - finite_values.len()) as i64);
        notes.push(quantile_note(s.count));
        let quantile = |q: f64, v: f64| if resolves(s.count, q) { v } else { f64::NAN };
        let fields = [
            m.mean,
            m.sd,
            s.min,
            s.max,
            quantile(0.5, s.q50),
            quantile(0.9, s.q90),
            quantile(0.99, s.q99),
            quantile(0.999, s.q999),
            m.mean_lo95,
            m.mean_hi95,
        ];
        for (slot, v) in moments.iter_mut().zip(fields) {
            slot.push(finite(v));
        }
        let life = if name.starts_with("life_h_") {
            b10(&values)
        } else {
            [None; 3]
        };
        for (slot, v) in b10s.iter_mut().zip(life) {
            slot.push(v);
        }
    }
    let mut t = Table::new();
    t.push("statistic", Column::Utf8(names));
    t.push("count", Column::I64(count));
    t.push("n_null", Column::I64(n_null));
    t.push("n_censored", Column::I64(n_censored));
    t.push("n_infinite", Column::I64(n_infinite));
    let labels = [
        "mean",
        "sd",
        "min",
        "max",
        "q50",
        "q90",
        "q99",
        "q999",
        "mean_lo95",
        "mean_hi95",
    ];
    for (label, values) in labels.iter().zip(moments) {
        t.push(*label, Column::OptF64(values));
    }
    for (label, values) in ["b10", "b10_lo95", "b10_hi95"].iter().zip(b10s) {
        t.push(*label, Column::OptF64(values));
    }
    t.push("quantile_note", Column::OptUtf8(notes));
    Ok(t)
}

/// `drumdrive.fate.<name>` = how many instances of `parts` ended in each fate of
/// [`Fate::NAMES`] (zeros too), from their `fate` column: the summary set's metadata.
pub fn fate_metadata(parts: &[PathBuf]) -> Result<Vec<(String, String)>, OutputError> {
    let mut counts = [0u64; Fate::NAMES.len()];
    for p in parts {
        for fate in read_column(p, "fate")?.utf8_column("fate")? {
            if let Some(k) = Fate::NAMES.iter().position(|n| *n == fate) {
                counts[k] += 1;
            }
        }
    }
    Ok(Fate::NAMES
        .iter()
        .zip(counts)
        .map(|(name, c)| (format!("drumdrive.fate.{name}"), c.to_string()))
        .collect())
}

/// The statistics a study's report shows (issue 13 item 4), when the summary has them.
pub const KEY_STATISTICS: [&str; 4] = [
    "peak_sp_force_n",
    "peak_pr_force_n",
    "motor_speed_drop_rad_s",
    "drum_speed_drop_rad_s",
];

/// What a study prints at its end (issue 13 item 4): every exceedance row (`P(statistic op
/// value) = p [lo, hi] (k of n), conservative p`) and the key statistics' mean, median, q90
/// and max, read back from the files written (`summary`, `exceedance`).
pub fn summaries_report(summary: &Path, exceedance: &Path) -> Result<String, OutputError> {
    let mut out = Vec::new();
    let ex = read_table(exceedance)?;
    let (names, ops, values) = (
        ex.utf8_column("statistic")?,
        ex.utf8_column("op")?,
        ex.f64_column("value")?,
    );
    let (k, n) = (ex.i64_column("k")?, ex.i64_column("n")?);
    let (p, lo, hi, cons) = (
        ex.opt_f64_column("p")?,
        ex.opt_f64_column("cp_lo95")?,
        ex.opt_f64_column("cp_hi95")?,
        ex.opt_f64_column("p_conservative")?,
    );
    let show = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.4}"));
    for i in 0..names.len() {
        out.push(format!(
            "P({} {} {}) = {} [{}, {}] ({} of {}), conservative {}",
            names[i],
            ops[i],
            values[i],
            show(p[i]),
            show(lo[i]),
            show(hi[i]),
            k[i],
            n[i],
            show(cons[i])
        ));
    }
    let s = read_table(summary)?;
    let statistics = s.utf8_column("statistic")?;
    let column = |c: &str| s.opt_f64_column(c);
    let (mean, q50, q90, max) = (column("mean")?, column("q50")?, column("q90")?, column("max")?);
    let count = s.i64_column("count")?;
    let show = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.6e}"));
    for name in KEY_STATISTICS {
        if let Some(i) = statistics.iter().position(|x| x == name) {
            out.push(format!(
                "{name}: mean {}, median {}, q90 {}, max {} ({} values)",
                show(mean[i]),
                show(q50[i]),
                show(q90[i]),
                show(max[i]),
                count[i]
            ));
        }
    }
    Ok(out.join("\n"))
}

/// Whether `x` passes `threshold`.
fn exceeds(x: f64, threshold: &Threshold) -> bool {
    match threshold.op {
        ThresholdOp::Greater => x > threshold.value,
        ThresholdOp::Less => x < threshold.value,
    }
}

/// `(k, n)` of threshold `th` over `values` (its statistic per instance): n counts the
/// instances with a value that did not fail (`failed`: a failure flag set; a failure flag's
/// own threshold counts every instance), k those beyond the threshold.
pub fn threshold_count(values: &[Option<f64>], failed: &[bool], th: &Threshold) -> (u64, u64) {
    let flag_of_failure = FAILURE_FLAGS.contains(&th.statistic.as_str());
    let counted: Vec<f64> = values
        .iter()
        .zip(failed)
        .filter(|(_, &f)| flag_of_failure || !f)
        .filter_map(|(v, _)| *v)
        .collect();
    let k = counted.iter().filter(|&&x| exceeds(x, th)).count() as u64;
    (k, counted.len() as u64)
}

/// `exceedance.parquet`: per threshold `statistic, op, value, k, n, p, cp_lo95, cp_hi95,
/// p_conservative`. `n` counts the instances with a value (completed ones), `k` those beyond
/// the threshold, `p = k/n` with its Clopper–Pearson interval; the conservative estimate
/// counts the instances without window statistics (diverged, no steady state, invalid,
/// outside the table: [`FAILURE_FLAGS`]) as exceeding: `(k + b)/(n + b)`.
pub fn exceedance_table(rows: &Rows, thresholds: &[Threshold]) -> Result<Table, OutputError> {
    let mut failed = vec![false; rows.len()];
    for flag in FAILURE_FLAGS {
        for (f, v) in failed.iter_mut().zip(rows.column(flag)?) {
            *f |= v == Some(1.0);
        }
    }
    let bad = failed.iter().filter(|&&f| f).count() as u64;
    let mut t = ThresholdColumns::default();
    for th in thresholds {
        let (k, n) = threshold_count(&rows.column(&th.statistic)?, &failed, th);
        let flag_of_failure = FAILURE_FLAGS.contains(&th.statistic.as_str());
        let (lo, hi) = if n > 0 {
            clopper_pearson(k, n, 0.95)
        } else {
            (f64::NAN, f64::NAN)
        };
        let extra = if flag_of_failure { 0 } else { bad };
        t.push(th, k, n, lo, hi, (k + extra) as f64 / (n + extra) as f64);
    }
    Ok(t.into_table())
}

#[derive(Default)]
struct ThresholdColumns {
    statistic: Vec<String>,
    op: Vec<String>,
    value: Vec<f64>,
    k: Vec<i64>,
    n: Vec<i64>,
    p: Vec<Option<f64>>,
    lo: Vec<Option<f64>>,
    hi: Vec<Option<f64>>,
    conservative: Vec<Option<f64>>,
}

impl ThresholdColumns {
    fn push(&mut self, th: &Threshold, k: u64, n: u64, lo: f64, hi: f64, conservative: f64) {
        self.statistic.push(th.statistic.clone());
        self.op.push(match th.op {
            ThresholdOp::Greater => ">".into(),
            ThresholdOp::Less => "<".into(),
        });
        self.value.push(th.value);
        self.k.push(k as i64);
        self.n.push(n as i64);
        self.p.push(finite(k as f64 / n as f64));
        self.lo.push(finite(lo));
        self.hi.push(finite(hi));
        self.conservative.push(finite(conservative));
    }

    fn into_table(self) -> Table {
        let mut t = Table::new();
        t.push("statistic", Column::Utf8(self.statistic));
        t.push("op", Column::Utf8(self.op));
        t.push("value", Column::F64(self.value));
        t.push("k", Column::I64(self.k));
        t.push("n", Column::I64(self.n));
        t.push("p", Column::OptF64(self.p));
        t.push("cp_lo95", Column::OptF64(self.lo));
        t.push("cp_hi95", Column::OptF64(self.hi));
        t.push("p_conservative", Column::OptF64(self.conservative));
        t
    }
}
