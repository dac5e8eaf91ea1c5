//! The figures of a study, each where its outputs allow it:
//! - for the peak mesh forces, dynamic factors, speed drops and peak torques a histogram and
//!   the empirical exceedance curve `P(X ≥ x)` (log y), each threshold of `exceedance.parquet`
//!   on the statistic marked and, on the curve, its estimate with the Clopper–Pearson 95 %
//!   band;
//! - from `sensitivity.parquet`: the Spearman rank correlations of the inputs with
//!   `peak_sp_force_n`, the Sobol indices of a Saltelli study, and scatters of
//!   `peak_sp_force_n` against the two inputs ranking highest (module `sensitivity`);
//! - from `spectra.parquet`: the rainflow range–mean matrices and the tooth engagement
//!   spectra as heat maps (module `fatigue_maps`);
//! - for a subset study the level thresholds of every run and the conditional samples of
//!   each level; for a stopped study the interval width against instances (module
//!   `stopping`).

use super::html::sig6;
use super::plot::{Bar, Chart, Line, Mark};
use super::sensitivity::{sobol_bars, top_input_scatters, RANKED};
use super::{dir_label, fatigue_maps, scenario_of, stopping, unit, Contents, Figure, ReportError};
use crate::output::parquet::{read_table, ReadTable};
use crate::study::directory::StudyDir;
use crate::study::parts::discover;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The statistics drawn, in order: the peak mesh forces, their dynamic factors, the speed
/// drops and the peak torques.
const STATISTICS: [&str; 8] = [
    "peak_sp_force_n",
    "peak_pr_force_n",
    "dyn_factor_sp",
    "dyn_factor_pr",
    "motor_speed_drop_rad_s",
    "drum_speed_drop_rad_s",
    "peak_motor_torque_nm",
    "peak_sun_torque_nm",
];

/// The parts in `dir/instances/` ([`discover`]: canonical names, in shard order); none if
/// there is no `instances/`. They need not form a complete study: a report may show the
/// shards done so far.
pub(super) fn parts(dir: &Path) -> Result<Vec<PathBuf>, ReportError> {
    let instances = StudyDir::new(dir).instances_dir();
    if !instances.is_dir() {
        return Ok(Vec::new());
    }
    Ok(discover(&instances)?.into_iter().map(|(_, path)| path).collect())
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

/// The finite values of `statistic` in `tables`, sorted.
fn finite_values(tables: &[ReadTable], statistic: &str) -> Result<Vec<f64>, ReportError> {
    let mut values = Vec::new();
    for t in tables {
        if t.column_names().contains(&statistic) {
            values.extend(
                t.opt_f64_column(statistic)?
                    .into_iter()
                    .flatten()
                    .filter(|v| v.is_finite()),
            );
        }
    }
    values.sort_by(f64::total_cmp);
    Ok(values)
}

/// A study's instance values of each statistic with the name its legend gives it.
struct Sample {
    label: String,
    values: Vec<f64>,
}

/// The parts of the study in `dir`, read.
fn read_parts(dir: &Path) -> Result<(Vec<PathBuf>, Vec<ReadTable>), ReportError> {
    let parts = parts(dir)?;
    let tables = parts.iter().map(|p| read_table(p)).collect::<Result<_, _>>()?;
    Ok((parts, tables))
}

/// The figures, metadata and tables of the study in `dir`, with the distributions of the
/// study in `compare` overlaid on the histograms and exceedance curves.
pub(super) fn contents(dir: &Path, compare: Option<&Path>) -> Result<Contents, ReportError> {
    let (parts, tables) = read_parts(dir)?;
    let other = match compare {
        Some(d) => Some((dir_label(d), read_parts(d)?.1)),
        None => None,
    };
    let files = StudyDir::new(dir);
    let optional = |path: PathBuf| -> Result<Option<ReadTable>, ReportError> {
        Ok(match path.is_file() {
            true => Some(read_table(&path)?),
            false => None,
        })
    };
    let summary = optional(files.summary())?;
    let exceedance = optional(files.exceedance())?;
    let sensitivity = optional(files.sensitivity())?;
    let subset = optional(files.subset())?;
    let stop = optional(files.stop())?;
    let limits = match &exceedance {
        Some(t) => thresholds(t)?,
        None => Vec::new(),
    };
    let mut figures = Vec::new();
    for statistic in STATISTICS {
        let mut samples = vec![Sample {
            label: dir_label(dir),
            values: finite_values(&tables, statistic)?,
        }];
        if let Some((label, other)) = &other {
            samples.push(Sample {
                label: label.clone(),
                values: finite_values(other, statistic)?,
            });
        }
        samples.retain(|s| !s.values.is_empty());
        if samples.is_empty() {
            continue;
        }
        let marks: Vec<&Threshold> = limits.iter().filter(|l| l.statistic == statistic).collect();
        figures.push(histogram(statistic, &samples, &marks));
        figures.push(exceedance_curve(statistic, &samples, &marks));
    }
    if let Some(t) = &sensitivity {
        figures.extend(correlations(t)?);
        figures.extend(sobol_bars(t)?);
        figures.extend(top_input_scatters(t, &tables)?);
    }
    if let Some(t) = &optional(files.spectra())? {
        figures.extend(fatigue_maps::figures(t)?);
    }
    let scenario = scenario_of(&parts[0], &tables[0])?;
    let study = scenario.study();
    if let Some(t) = &subset {
        figures.push(levels(t)?);
        if let Some(config) = study.and_then(|s| s.subset.as_ref()) {
            figures.extend(conditional_samples(&tables, t, &config.statistic)?);
        }
    }
    if let (Some(t), Some(config)) = (&stop, study.and_then(|s| s.stop.as_ref())) {
        figures.extend(stopping::interval_width(t, config)?);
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

/// The vertical marks of `marks`, in the colours after the `samples` drawn.
fn threshold_marks(marks: &[&Threshold], samples: usize) -> Vec<Mark> {
    marks
        .iter()
        .enumerate()
        .map(|(i, l)| Mark {
            x: l.value,
            label: threshold_label(l),
            colour: i + samples,
        })
        .collect()
}

/// The histogram of each sample (values sorted): ⌈√n⌉ bins of the first, 10 to 50, over the
/// range of all. One sample: instances per bin. Two (`--compare`): the fraction of each
/// sample's instances per bin, the second's bars beside the first's in each bin.
fn histogram(statistic: &str, samples: &[Sample], marks: &[&Threshold]) -> Figure {
    let n = samples[0].values.len();
    let bins = ((n as f64).sqrt().ceil() as usize).clamp(10, 50);
    let lo = samples.iter().map(|s| s.values[0]).fold(f64::INFINITY, f64::min);
    let hi = samples
        .iter()
        .map(|s| s.values[s.values.len() - 1])
        .fold(f64::NEG_INFINITY, f64::max);
    let width = if hi > lo { (hi - lo) / bins as f64 } else { 1.0 };
    let share = 1.0 / samples.len() as f64;
    let mut bars = Vec::new();
    for (k, sample) in samples.iter().enumerate() {
        let mut counts = vec![0u64; bins];
        for v in &sample.values {
            counts[(((v - lo) / width) as usize).min(bins - 1)] += 1;
        }
        let scale = match samples.len() {
            1 => 1.0,
            _ => 1.0 / sample.values.len() as f64,
        };
        bars.extend(counts.iter().enumerate().map(|(i, &c)| {
            let x0 = lo + (i as f64 + k as f64 * share) * width;
            Bar {
                x0,
                x1: x0 + share * width,
                y0: 0.0,
                y1: c as f64 * scale,
                colour: k,
            }
        }));
    }
    let (y_label, bar_legend, of) = match samples {
        [one] => (
            "instances",
            Vec::new(),
            format!("the {} instances with a value", one.values.len()),
        ),
        _ => (
            "fraction of instances",
            samples.iter().enumerate().map(|(k, s)| (s.label.clone(), k)).collect(),
            samples
                .iter()
                .map(|s| format!("{} ({} instances)", s.label, s.values.len()))
                .collect::<Vec<_>>()
                .join(" and "),
        ),
    };
    Figure {
        name: format!("histogram_{statistic}"),
        shows: format!("the histogram of {statistic} over {of}, in {bins} bins, with the thresholds of exceedance.parquet on it marked"),
        chart: Chart {
            title: format!("Histogram of {statistic}"),
            x_label: format!("{statistic}, {}", unit(statistic)),
            y_label: y_label.to_owned(),
            bars,
            bar_legend,
            marks: threshold_marks(marks, samples.len()),
            ..Chart::default()
        },
    }
}

/// The empirical exceedance curve `P(X ≥ x) = (n − i)/n` at the i-th smallest value (from
/// 0) of each sample, log y, with each threshold's estimate (of the first sample, the
/// report's study) and its Clopper–Pearson band at the threshold.
fn exceedance_curve(statistic: &str, samples: &[Sample], marks: &[&Threshold]) -> Figure {
    let lines = samples
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let n = s.values.len();
            Line {
                label: Some(match samples.len() {
                    1 => "1 − ECDF".to_owned(),
                    _ => format!("{}: 1 − ECDF", s.label),
                }),
                colour: k,
                points: s
                    .values
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| (v, (n - i) as f64 / n as f64))
                    .collect(),
            }
        })
        .collect();
    let segments = marks
        .iter()
        .filter_map(|l| l.band.map(|(lo, hi)| ((l.value, lo), (l.value, hi))))
        .collect();
    let points_p = marks.iter().filter_map(|l| l.p.map(|p| (l.value, p))).collect();
    let of = samples
        .iter()
        .map(|s| format!("{} ({} instances with a value)", s.label, s.values.len()))
        .collect::<Vec<_>>()
        .join(" and ");
    Figure {
        name: format!("exceedance_{statistic}"),
        shows: format!("the empirical exceedance curve P(X ≥ x) of {statistic} over {of} (log scale), each threshold marked with its estimate and Clopper–Pearson 95 % band"),
        chart: Chart {
            title: format!("Exceedance of {statistic}"),
            x_label: format!("{statistic}, {}", unit(statistic)),
            y_label: "P(X ≥ x)".to_owned(),
            log_y: true,
            lines,
            segments,
            points: points_p,
            marks: threshold_marks(marks, samples.len()),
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

/// Line `k` of `lines`, labelled `"{what} {k}"` in colour k, with the lines before it added
/// (empty) where they are missing.
fn numbered_line<'a>(lines: &'a mut Vec<Line>, k: usize, what: &str) -> &'a mut Line {
    while lines.len() <= k {
        let i = lines.len();
        lines.push(Line {
            label: Some(format!("{what} {i}")),
            colour: i,
            points: Vec::new(),
        });
    }
    &mut lines[k]
}

/// A subset study's level thresholds against the level, one line per run.
fn levels(t: &ReadTable) -> Result<Figure, ReportError> {
    let run = t.i64_column("run")?;
    let level = t.i64_column("level")?;
    let threshold = t.f64_column("threshold")?;
    let mut lines: Vec<Line> = Vec::new();
    for i in 0..t.num_rows() {
        numbered_line(&mut lines, run[i] as usize, "run")
            .points
            .push((level[i] as f64, threshold[i]));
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

/// A subset study's samples: the response `statistic` of every evaluation of each level,
/// coloured by level, against the level (each run in its own band of width 0.8/R around the
/// level, the samples in evaluation order), with each run's level threshold as a black bar
/// across its band. Evaluations with an infinite response (stalled, diverged, invalid) are
/// left out; `None` without a finite one.
fn conditional_samples(
    parts: &[ReadTable],
    subset: &ReadTable,
    statistic: &str,
) -> Result<Option<Figure>, ReportError> {
    let mut samples: Vec<(i64, i64, f64)> = Vec::new();
    for t in parts {
        let (run, level) = (t.i64_column("run")?, t.i64_column("level")?);
        let response = t.opt_f64_column(statistic)?;
        for i in 0..t.num_rows() {
            if let Some(r) = response[i].filter(|r| r.is_finite()) {
                samples.push((run[i], level[i], r));
            }
        }
    }
    if samples.is_empty() {
        return Ok(None);
    }
    let runs = 1 + samples.iter().map(|s| s.0).max().unwrap_or(0).max(0);
    let band = |run: i64, level: i64| {
        let width = 0.8 / runs as f64;
        let start = level as f64 - 0.4 + run as f64 * width;
        (start, start + width)
    };
    let mut by_level: Vec<Line> = Vec::new();
    let mut seen: BTreeMap<(i64, i64), usize> = BTreeMap::new();
    let mut counts: BTreeMap<(i64, i64), usize> = BTreeMap::new();
    for &(run, level, _) in &samples {
        *counts.entry((run, level)).or_default() += 1;
    }
    for &(run, level, response) in &samples {
        let k = seen.entry((run, level)).or_default();
        let (a, b) = band(run, level);
        let x = a + (b - a) * (*k as f64 + 0.5) / counts[&(run, level)] as f64;
        *k += 1;
        numbered_line(&mut by_level, level.max(0) as usize, "level")
            .points
            .push((x, response));
    }
    let (run, level) = (subset.i64_column("run")?, subset.i64_column("level")?);
    let threshold = subset.f64_column("threshold")?;
    let segments = (0..subset.num_rows())
        .map(|i| {
            let (a, b) = band(run[i], level[i]);
            ((a, threshold[i]), (b, threshold[i]))
        })
        .collect();
    Ok(Some(Figure {
        name: "subset_samples".to_owned(),
        shows: format!("the {} evaluations of the subset simulation with a finite {statistic}, by level (each run in its own band), with each run's level threshold (subset.parquet) as a black bar", samples.len()),
        chart: Chart {
            title: format!("Subset simulation: conditional samples of {statistic}"),
            x_label: "level".to_owned(),
            y_label: format!("{statistic}, {}", unit(statistic)),
            scatter: by_level,
            segments,
            ..Chart::default()
        },
    }))
}
