//! `sensitivity.parquet` (issue 13 item 2): which toleranced input drives which statistic.
//!
//! For every scalar input (the `in_*` scalar columns of the toleranced parameters, and
//! `in_n_pulses`) and every continuous statistic (the summary's: not index columns such as
//! `peak_sp_planet`, not booleans), over the instances where both are non-null:
//! - Spearman's ρ with ties averaged, and its 95 % Fisher-z interval;
//! - the partial rank correlation (PRCC) given the other inputs, over the instances where the
//!   statistic and every input are non-null.
//!
//! Rows come in instance order ([`Rows`]), so a summarised sharded study gives the bits of an
//! unsharded one. The inputs are held in memory while the statistics are read one at a time:
//! 16 bytes per instance and input.

use super::summary::Rows;
use crate::output::parquet::{Column, OutputError, Table};
use crate::stats::rank::{prcc, spearman, spearman_interval};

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
/// its interval when n ≤ 3, and PRCC as [`prcc`] says.
pub fn sensitivity_table(rows: &Rows, inputs: &[String], statistics: &[String]) -> Result<Table, OutputError> {
    let columns: Vec<Vec<Option<f64>>> = inputs.iter().map(|i| rows.column(i)).collect::<Result<_, _>>()?;
    let mut t = SensitivityColumns::default();
    for statistic in statistics {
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
        }
    }
    Ok(t.table())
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
}

impl SensitivityColumns {
    fn table(self) -> Table {
        let mut t = Table::new();
        t.push("input", Column::Utf8(self.input));
        t.push("statistic", Column::Utf8(self.statistic));
        t.push("n", Column::I64(self.n));
        t.push("spearman", Column::OptF64(self.rho));
        t.push("spearman_lo95", Column::OptF64(self.lo));
        t.push("spearman_hi95", Column::OptF64(self.hi));
        t.push("prcc", Column::OptF64(self.prcc));
        t
    }
}
