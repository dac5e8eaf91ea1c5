//! The figures of a study: for the peak mesh forces and the speed drops a histogram and the
//! empirical exceedance curve `P(X ≥ x)` (log y), each threshold of `exceedance.parquet` on
//! the statistic marked and, on the curve, its estimate with the Clopper–Pearson 95 % band;
//! the Spearman rank correlations of the inputs with `peak_sp_force_n`; and for a subset
//! study the level thresholds of every run.

use super::html::sig6;
use super::plot::{Bar, Chart, Line, Mark};
use super::{unit, Contents, Figure, ReportError};
use crate::output::parquet::{read_table, ReadTable};
use std::path::{Path, PathBuf};

/// The statistics drawn, in order.
const STATISTICS: [&str; 4] = [
    "peak_sp_force_n",
    "peak_pr_force_n",
    "motor_speed_drop_rad_s",
    "drum_speed_drop_rad_s",
];

/// The statistic whose rank correlations are drawn.
const RANKED: &str = "peak_sp_force_n";

/// `dir/instances/part-*.parquet`, sorted by name; none if there is no `instances/`.
pub(super) fn parts(dir: &Path) -> Result<Vec<PathBuf>, ReportError> {
    let instances = dir.join("instances");
    if !instances.is_dir() {
        return Ok(Vec::new());
    }
    let io = |source| ReportError::Io {
        action: "list",
        path: instances.clone(),
        source,
    };
    let mut parts = Vec::new();
    for entry in std::fs::read_dir(&instances).map_err(io)? {
        let path = entry.map_err(io)?.path();
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if name.starts_with("part-") && name.ends_with(".parquet") {
            parts.push(path);
        }
    }
    parts.sort();
    Ok(parts)
}

/// One threshold of `exceedance.parquet`: `statistic op value`, the estimate `p` and its
/// Clopper–Pearson 95 % interval (null for a subset study's event).
struct Threshold {
    statistic: String,
    op: String,
    value: f64,
    p: Option<f64>,
    band: Option<(f64, f64)>,
}

/// The thresholds of the table read from `exceedance.parquet`.
fn thresholds(t: &ReadTable) -> Result<Vec<Threshold>, ReportError> {
    let statistic = t.utf8_column("statistic")?;
    let op = t.utf8_column("op")?;
    let value = t.f64_column("value")?;
    let p = t.opt_f64_column("p")?;
    let lo = t.opt_f64_column("cp_lo95")?;
    let hi = t.opt_f64_column("cp_hi95")?;
    Ok((0..t.num_rows())
        .map(|i| Threshold {
            statistic: statistic[i].clone(),
            op: op[i].clone(),
            value: value[i],
            p: p[i],
            band: lo[i].zip(hi[i]),
        })
        .collect())
}

/// The figures, metadata and tables of the study in `dir`.
pub(super) fn contents(dir: &Path) -> Result<Contents, ReportError> {
    let parts = parts(dir)?;
    let tables: Vec<ReadTable> = parts.iter().map(|p| read_table(p)).collect::<Result<_, _>>()?;
    let optional = |name: &str| -> Result<Option<ReadTable>, ReportError> {
        let path = dir.join(name);
        Ok(match path.is_file() {
            true => Some(read_table(&path)?),
            false => None,
        })
    };
    let summary = optional("summary.parquet")?;
    let exceedance = optional("exceedance.parquet")?;
    let sensitivity = optional("sensitivity.parquet")?;
    let subset = optional("subset.parquet")?;
    let stop = optional("stop.parquet")?;
    let limits = match &exceedance {
        Some(t) => thresholds(t)?,
        None => Vec::new(),
    };
    let mut figures = Vec::new();
    for statistic in STATISTICS {
        let mut values = Vec::new();
        for t in &tables {
            if t.column_names().contains(&statistic) {
                values.extend(
                    t.opt_f64_column(statistic)?
                        .into_iter()
                        .flatten()
                        .filter(|v| v.is_finite()),
                );
            }
        }
        if values.is_empty() {
            continue;
        }
        values.sort_by(f64::total_cmp);
        let marks: Vec<&Threshold> = limits.iter().filter(|l| l.statistic == statistic).collect();
        figures.push(histogram(statistic, &values, &marks));
        figures.push(exceedance_curve(statistic, &values, &marks));
    }
    if let Some(t) = &sensitivity {
        if let Some(f) = correlations(t)? {
            figures.push(f);
        }
    }
    if let Some(t) = &subset {
        figures.push(levels(t)?);
    }
    let metadata = summary.as_ref().unwrap_or(&tables[0]).metadata().clone();
    let named = [
        ("Summary (summary.parquet)", summary),
        ("Exceedance (exceedance.parquet)", exceedance),
        ("Subset levels (subset.parquet)", subset),
        ("Stopping rounds (stop.parquet)", stop),
    ];
    Ok(Contents {
        kind: "study",
        figures,
        metadata,
        tables: named
            .into_iter()
            .filter_map(|(h, t)| t.map(|t| (h.to_owned(), t)))
            .collect(),
    })
}

/// The threshold's legend label, `op value` with its estimate and interval (6 significant
/// digits).
fn threshold_label(l: &Threshold) -> String {
    let threshold = format!("{} {}", l.op, sig6(l.value));
    match (l.p, l.band) {
        (Some(p), Some((lo, hi))) => format!("{threshold}: p = {} [{}, {}]", sig6(p), sig6(lo), sig6(hi)),
        (Some(p), None) => format!("{threshold}: p = {}", sig6(p)),
        _ => threshold,
    }
}

/// The vertical marks of `marks`, colours from 1 on.
fn threshold_marks(marks: &[&Threshold]) -> Vec<Mark> {
    marks
        .iter()
        .enumerate()
        .map(|(i, l)| Mark {
            x: l.value,
            label: threshold_label(l),
            colour: i + 1,
        })
        .collect()
}

/// The histogram of `values` (sorted): ⌈√n⌉ bins, 10 to 50, over their range.
fn histogram(statistic: &str, values: &[f64], marks: &[&Threshold]) -> Figure {
    let n = values.len();
    let bins = ((n as f64).sqrt().ceil() as usize).clamp(10, 50);
    let (lo, hi) = (values[0], values[n - 1]);
    let width = if hi > lo { (hi - lo) / bins as f64 } else { 1.0 };
    let mut counts = vec![0u64; bins];
    for v in values {
        counts[(((v - lo) / width) as usize).min(bins - 1)] += 1;
    }
    let bars = counts
        .iter()
        .enumerate()
        .map(|(i, &c)| Bar {
            x0: lo + i as f64 * width,
            x1: lo + (i + 1) as f64 * width,
            y0: 0.0,
            y1: c as f64,
            colour: 0,
        })
        .collect();
    Figure {
        name: format!("histogram_{statistic}"),
        shows: format!("the histogram of {statistic} over the {n} instances with a value, in {bins} bins, with the thresholds of exceedance.parquet on it marked"),
        chart: Chart {
            title: format!("Histogram of {statistic}"),
            x_label: format!("{statistic}, {}", unit(statistic)),
            y_label: "instances".to_owned(),
            bars,
            marks: threshold_marks(marks),
            ..Chart::default()
        },
    }
}

/// The empirical exceedance curve `P(X ≥ x) = (n − i)/n` at the i-th smallest value (from
/// 0), log y, with each threshold's estimate and its Clopper–Pearson band at the threshold.
fn exceedance_curve(statistic: &str, values: &[f64], marks: &[&Threshold]) -> Figure {
    let n = values.len();
    let points = values
        .iter()
        .enumerate()
        .map(|(i, &v)| (v, (n - i) as f64 / n as f64))
        .collect();
    let segments = marks
        .iter()
        .filter_map(|l| l.band.map(|(lo, hi)| ((l.value, lo), (l.value, hi))))
        .collect();
    let points_p = marks.iter().filter_map(|l| l.p.map(|p| (l.value, p))).collect();
    Figure {
        name: format!("exceedance_{statistic}"),
        shows: format!("the empirical exceedance curve P(X ≥ x) of {statistic} over the {n} instances with a value (log scale), each threshold marked with its estimate and Clopper–Pearson 95 % band"),
        chart: Chart {
            title: format!("Exceedance of {statistic}"),
            x_label: format!("{statistic}, {}", unit(statistic)),
            y_label: "P(X ≥ x)".to_owned(),
            log_y: true,
            lines: vec![Line { label: Some("1 − ECDF".to_owned()), colour: 0, points }],
            segments,
            points: points_p,
            marks: threshold_marks(marks),
            ..Chart::default()
        },
    }
}

/// An input, its Spearman ρ with [`RANKED`] and the ρ's 95 % interval.
type Correlation = (String, f64, Option<(f64, f64)>);

/// Horizontal bars of the Spearman ρ of every input with [`RANKED`], largest |ρ| on top,
/// with their 95 % intervals; `None` if no ρ is defined.
fn correlations(t: &ReadTable) -> Result<Option<Figure>, ReportError> {
    let input = t.utf8_column("input")?;
    let statistic = t.utf8_column("statistic")?;
    let rho = t.opt_f64_column("spearman")?;
    let lo = t.opt_f64_column("spearman_lo95")?;
    let hi = t.opt_f64_column("spearman_hi95")?;
    let mut rows: Vec<Correlation> = (0..t.num_rows())
        .filter(|&i| statistic[i] == RANKED)
        .filter_map(|i| rho[i].map(|r| (input[i].clone(), r, lo[i].zip(hi[i]))))
        .collect();
    if rows.is_empty() {
        return Ok(None);
    }
    rows.sort_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
    let bars = rows
        .iter()
        .enumerate()
        .map(|(i, r)| Bar {
            x0: 0.0,
            x1: r.1,
            y0: i as f64 - 0.35,
            y1: i as f64 + 0.35,
            colour: 0,
        })
        .collect();
    let segments = rows
        .iter()
        .enumerate()
        .filter_map(|(i, r)| r.2.map(|(a, b)| ((a, i as f64), (b, i as f64))))
        .collect();
    Ok(Some(Figure {
        name: format!("spearman_{RANKED}"),
        shows: format!("the Spearman rank correlation of each input with {RANKED} (sensitivity.parquet) with its 95 % interval, the largest |ρ| on top"),
        chart: Chart {
            title: format!("Rank correlations with {RANKED}"),
            x_label: "Spearman ρ".to_owned(),
            y_label: String::new(),
            x_range: Some((-1.05, 1.05)),
            bars,
            segments,
            y_names: rows.into_iter().map(|r| r.0).collect(),
            ..Chart::default()
        },
    }))
}

/// A subset study's level thresholds against the level, one line per run.
fn levels(t: &ReadTable) -> Result<Figure, ReportError> {
    let run = t.i64_column("run")?;
    let level = t.i64_column("level")?;
    let threshold = t.f64_column("threshold")?;
    let mut lines: Vec<Line> = Vec::new();
    for i in 0..t.num_rows() {
        let r = run[i] as usize;
        while lines.len() <= r {
            let k = lines.len();
            lines.push(Line {
                label: Some(format!("run {k}")),
                colour: k,
                points: Vec::new(),
            });
        }
        lines[r].points.push((level[i] as f64, threshold[i]));
    }
    Ok(Figure {
        name: "subset_levels".to_owned(),
        shows:
            "the intermediate thresholds of the subset simulation (subset.parquet) against the level, one line per run"
                .to_owned(),
        chart: Chart {
            title: "Subset simulation: level thresholds".to_owned(),
            x_label: "level".to_owned(),
            y_label: "threshold".to_owned(),
            lines,
            ..Chart::default()
        },
    })
}
