//! `sensitivity.parquet` (issue 13 item 2): which toleranced input drives which statistic.
//!
//! For every scalar input (the `in_*` scalar columns of the toleranced parameters, and
//! `in_n_pulses`) and every continuous statistic (the summary's: not index columns such as
//! `peak_sp_planet`, not booleans), over the instances where both are non-null:
//! - Spearman's ρ with ties averaged, and its 95 % Fisher-z interval;
//! - the partial rank correlation (PRCC) given the other inputs, over the instances where the
//!   statistic and every input are non-null.
//!
//! A saltelli study (`design = "saltelli"`) adds per factor (each toleranced scalar, and the
//! grouped `tooth_errors` and `inclusions`) the first-order and total Sobol indices with their
//! bootstrap 95 % intervals ([`crate::stats::sobol`]: Saltelli 2010, Jansen 1999; 1000
//! resamples of the base samples from the stream `sobol/bootstrap` of the study's seed), over
//! the base samples whose k + 2 instances all have the statistic. Its rank correlations are
//! those of the A rows, a random sample.
//!
//! Rows come in instance order ([`Rows`]), so a summarised sharded study gives the bits of an
//! unsharded one. The inputs are held in memory while the statistics are read one at a time:
//! 16 bytes per instance and input.

use super::summary::Rows;
use crate::output::parquet::{Column, OutputError, Table};
use crate::sampling::Stream;
use crate::stats::rank::{prcc, spearman, spearman_interval};
use crate::stats::sobol::{sobol_indices, SaltelliValues, SobolIndices};

/// Bootstrap resamples of the Sobol intervals.
pub const SOBOL_RESAMPLES: usize = 1000;

/// What the Sobol indices of a saltelli study are computed from: every row (B and A_B^(f)
/// too), the factors in matrix order, and the study's seed (for the bootstrap stream).
pub struct SobolDesign<'a> {
    pub rows: &'a Rows,
    pub factors: &'a [String],
    pub seed: u64,
}

impl SobolDesign<'_> {
    /// Each factor's indices for `statistic` and the base samples they used; `None` where
    /// the values vary not at all (or no base sample is complete).
    fn indices(&self, statistic: &str) -> Result<(Vec<Option<SobolIndices>>, usize), OutputError> {
        let width = self.factors.len() + 2;
        let y = self.rows.column(statistic)?;
        let complete: Vec<usize> = (0..y.len() / width)
            .filter(|&j| (0..width).all(|m| y[j * width + m].is_some()))
            .collect();
        let none = vec![None; self.factors.len()];
        if complete.is_empty() || y.len() % width != 0 {
            return Ok((none, complete.len()));
        }
        let matrix = |m: usize| -> Vec<f64> { complete.iter().map(|&j| y[j * width + m].expect("complete")).collect() };
        let (a, b) = (matrix(0), matrix(1));
        let ab: Vec<Vec<f64>> = (0..self.factors.len()).map(|f| matrix(2 + f)).collect();
        let ab: Vec<&[f64]> = ab.iter().map(|c| c.as_slice()).collect();
        let values = SaltelliValues { a: &a, b: &b, ab: &ab };
        let stream = Stream::new(self.seed, "sobol/bootstrap");
        Ok((sobol_indices(&values, &stream, SOBOL_RESAMPLES), complete.len()))
    }
}

/// The scalar input columns among a part's `columns`, in file order: `in_*` but not the
/// per-tooth (`in_err_*`) or per-inclusion (`in_pulse_*`) lists.
pub fn scalar_inputs(columns: &[&str]) -> Vec<String> {
    columns
        .iter()
        .filter(|c| c.starts_with("in_") && !c.starts_with("in_err_") && !c.starts_with("in_pulse_"))
        .map(|c| c.to_string())
        .collect()
}

/// `sensitivity.parquet`: rows `input, statistic, n, spearman, spearman_lo95, spearman_hi95,
/// prcc`, statistic by statistic (in the order given: the summary's,
/// [`super::summary::continuous_statistics`]), inputs in file order.
/// `n` counts the instances where both are non-null; ρ is null when either is constant there,
/// its interval when n ≤ 3, and PRCC as [`prcc`] says. With `sobol`, the columns
/// `sobol_n, s1, s1_lo95, s1_hi95, st, st_lo95, st_hi95` follow, on the rows of the factors
/// (null on `in_n_pulses`), and each statistic's rows end with one row per grouped factor
/// (`tooth_errors`, `inclusions`), whose rank columns are null and `n` is 0.
pub fn sensitivity_table(
    rows: &Rows,
    inputs: &[String],
    statistics: &[String],
    sobol: Option<&SobolDesign>,
) -> Result<Table, OutputError> {
    let columns: Vec<Vec<Option<f64>>> = inputs.iter().map(|i| rows.column(i)).collect::<Result<_, _>>()?;
    let mut t = SensitivityColumns::default();
    for statistic in statistics {
        let indices = sobol.map(|s| s.indices(statistic)).transpose()?;
        let sobol_of = |name: &str| {
            let (found, n) = indices.as_ref()?;
            let f = sobol?.factors.iter().position(|x| x == name)?;
            Some((found[f], *n))
        };
        let y = rows.column(statistic)?;
        // PRCC: the instances where y and every input are known.
        let complete: Vec<usize> = (0..y.len())
            .filter(|&r| y[r].is_some() && columns.iter().all(|c| c[r].is_some()))
            .collect();
        let pick = |c: &[Option<f64>]| complete.iter().map(|&r| c[r].expect("complete")).collect::<Vec<f64>>();
        let xs: Vec<Vec<f64>> = columns.iter().map(|c| pick(c)).collect();
        let partial = prcc(&xs.iter().map(|x| x.as_slice()).collect::<Vec<_>>(), &pick(&y));
        for (k, x) in columns.iter().enumerate() {
            let (a, b): (Vec<f64>, Vec<f64>) = x.iter().zip(&y).filter_map(|(a, b)| Some(((*a)?, (*b)?))).unzip();
            let rho = spearman(&a, &b);
            let interval = rho.and_then(|r| spearman_interval(r, a.len()));
            t.input.push(inputs[k].clone());
            t.statistic.push(statistic.clone());
            t.n.push(a.len() as i64);
            t.rho.push(rho);
            t.lo.push(interval.map(|i| i.0));
            t.hi.push(interval.map(|i| i.1));
            t.prcc.push(partial[k]);
            t.sobol.push(sobol_of(&inputs[k]));
        }
        for factor in sobol
            .map_or(&[][..], |s| s.factors)
            .iter()
            .filter(|f| !inputs.contains(f))
        {
            t.input.push(factor.clone());
            t.statistic.push(statistic.clone());
            t.n.push(0);
            t.rho.push(None);
            t.lo.push(None);
            t.hi.push(None);
            t.prcc.push(None);
            t.sobol.push(sobol_of(factor));
        }
    }
    Ok(t.table(sobol.is_some()))
}

/// The columns of `sensitivity.parquet` as they are gathered.
#[derive(Default)]
struct SensitivityColumns {
    input: Vec<String>,
    statistic: Vec<String>,
    n: Vec<i64>,
    rho: Vec<Option<f64>>,
    lo: Vec<Option<f64>>,
    hi: Vec<Option<f64>>,
    prcc: Vec<Option<f64>>,
    /// A factor's indices and base samples used (`None` for a row that is no factor).
    sobol: Vec<Option<(Option<SobolIndices>, usize)>>,
}

impl SensitivityColumns {
    fn table(self, with_sobol: bool) -> Table {
        let mut t = Table::new();
        t.push("input", Column::Utf8(self.input));
        t.push("statistic", Column::Utf8(self.statistic));
        t.push("n", Column::I64(self.n));
        t.push("spearman", Column::OptF64(self.rho));
        t.push("spearman_lo95", Column::OptF64(self.lo));
        t.push("spearman_hi95", Column::OptF64(self.hi));
        t.push("prcc", Column::OptF64(self.prcc));
        if with_sobol {
            let index = |f: fn(&SobolIndices) -> f64| {
                Column::OptF64(
                    self.sobol
                        .iter()
                        .map(|s| s.and_then(|(i, _)| i).map(|i| f(&i)))
                        .collect(),
                )
            };
            t.push(
                "sobol_n",
                Column::OptI64(self.sobol.iter().map(|s| s.map(|(_, n)| n as i64)).collect()),
            );
            t.push("s1", index(|i| i.s1));
            t.push("s1_lo95", index(|i| i.s1_lo95));
            t.push("s1_hi95", index(|i| i.s1_hi95));
            t.push("st", index(|i| i.st));
            t.push("st_lo95", index(|i| i.st_lo95));
            t.push("st_hi95", index(|i| i.st_hi95));
        }
        t
    }
}
