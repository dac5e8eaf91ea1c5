//! The figures of `sensitivity.parquet` beyond the rank correlations: the peak sun–planet
//! force against the two inputs that rank highest (by |Spearman ρ|), and for a Saltelli
//! study the first-order and total Sobol indices with their 95 % intervals.

use super::plot::{Bar, Chart, Line};
use super::{unit, Figure, ReportError};
use crate::output::parquet::ReadTable;

/// The statistic the figures are about (the one the rank-correlation bars show).
pub(super) const RANKED: &str = "peak_sp_force_n";

/// The inputs of `sensitivity` with a defined Spearman ρ with [`RANKED`], largest |ρ| first
/// (ties by name).
fn ranked_inputs(sensitivity: &ReadTable) -> Result<Vec<(String, f64)>, ReportError> {
    let input = sensitivity.utf8_column("input")?;
    let statistic = sensitivity.utf8_column("statistic")?;
    let rho = sensitivity.opt_f64_column("spearman")?;
    let mut rows: Vec<(String, f64)> = (0..sensitivity.num_rows())
        .filter(|&i| statistic[i] == RANKED)
        .filter_map(|i| rho[i].filter(|r| r.is_finite()).map(|r| (input[i].clone(), r)))
        .collect();
    rows.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()).then_with(|| a.0.cmp(&b.0)));
    Ok(rows)
}

/// `(input, RANKED)` of every instance of `parts` where both are finite.
fn pairs(parts: &[ReadTable], input: &str) -> Result<Vec<(f64, f64)>, ReportError> {
    let mut out = Vec::new();
    for t in parts {
        let names = t.column_names();
        if !names.contains(&input) || !names.contains(&RANKED) {
            continue;
        }
        let x = t.opt_f64_column(input)?;
        let y = t.opt_f64_column(RANKED)?;
        out.extend(
            x.into_iter()
                .zip(y)
                .filter_map(|(x, y)| x.zip(y))
                .filter(|(x, y)| x.is_finite() && y.is_finite()),
        );
    }
    Ok(out)
}

/// Scatter plots of [`RANKED`] against each of the two inputs with the largest |ρ|.
pub(super) fn top_input_scatters(sensitivity: &ReadTable, parts: &[ReadTable]) -> Result<Vec<Figure>, ReportError> {
    let mut figures = Vec::new();
    for (rank, (input, rho)) in ranked_inputs(sensitivity)?.into_iter().take(2).enumerate() {
        let points = pairs(parts, &input)?;
        if points.is_empty() {
            continue;
        }
        let n = points.len();
        figures.push(Figure {
            name: format!("scatter_{RANKED}_{input}"),
            shows: format!(
                "{RANKED} of each of the {n} instances against {input}, the input with the {} |Spearman ρ| (ρ = {rho:.3})",
                ["largest", "second largest"][rank]
            ),
            chart: Chart {
                title: format!("{RANKED} against {input}"),
                x_label: input.clone(),
                y_label: format!("{RANKED}, {}", unit(RANKED)),
                scatter: vec![Line {
                    label: None,
                    colour: 0,
                    points,
                }],
                ..Chart::default()
            },
        });
    }
    Ok(figures)
}

/// A Sobol index of one input: the estimate and its 95 % interval.
type Index = (f64, Option<(f64, f64)>);

/// Horizontal bars of the first-order (S1) and total (ST) Sobol indices of every input for
/// [`RANKED`], largest ST on top, with their 95 % intervals; `None` without Sobol columns
/// or a defined index.
pub(super) fn sobol_bars(sensitivity: &ReadTable) -> Result<Option<Figure>, ReportError> {
    if !sensitivity.column_names().contains(&"s1") {
        return Ok(None);
    }
    let input = sensitivity.utf8_column("input")?;
    let statistic = sensitivity.utf8_column("statistic")?;
    let column = |name: &str| sensitivity.opt_f64_column(name);
    let (s1, s1_lo, s1_hi) = (column("s1")?, column("s1_lo95")?, column("s1_hi95")?);
    let (st, st_lo, st_hi) = (column("st")?, column("st_lo95")?, column("st_hi95")?);
    let finite = |v: Option<f64>| v.filter(|v| v.is_finite());
    let mut rows: Vec<(String, Index, Index)> = (0..sensitivity.num_rows())
        .filter(|&i| statistic[i] == RANKED)
        .filter_map(|i| {
            let first = (finite(s1[i])?, finite(s1_lo[i]).zip(finite(s1_hi[i])));
            let total = (finite(st[i])?, finite(st_lo[i]).zip(finite(st_hi[i])));
            Some((input[i].clone(), first, total))
        })
        .collect();
    if rows.is_empty() {
        return Ok(None);
    }
    rows.sort_by(|a, b| a.2 .0.total_cmp(&b.2 .0).then_with(|| b.0.cmp(&a.0)));
    let mut bars = Vec::new();
    let mut segments = Vec::new();
    for (i, (_, first, total)) in rows.iter().enumerate() {
        for (index, offset, colour) in [(first, 0.18, 0), (total, -0.18, 1)] {
            let y = i as f64 + offset;
            bars.push(Bar {
                x0: 0.0,
                x1: index.0,
                y0: y - 0.16,
                y1: y + 0.16,
                colour,
            });
            if let Some((lo, hi)) = index.1 {
                segments.push(((lo, y), (hi, y)));
            }
        }
    }
    Ok(Some(Figure {
        name: format!("sobol_{RANKED}"),
        shows: format!("the first-order (S1) and total (ST) Sobol indices of each input for {RANKED} (sensitivity.parquet, Saltelli design) with their 95 % bootstrap intervals, the largest ST on top"),
        chart: Chart {
            title: format!("Sobol indices for {RANKED}"),
            x_label: "Sobol index".to_owned(),
            bars,
            segments,
            bar_legend: vec![("S1 (first order)".to_owned(), 0), ("ST (total)".to_owned(), 1)],
            y_names: rows.into_iter().map(|r| r.0).collect(),
            ..Chart::default()
        },
    }))
}
