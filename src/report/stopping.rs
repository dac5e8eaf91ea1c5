//! The figure of a stopped study (`[study.stop]`, `stop.parquet`): after each round, the
//! interval measure of every criterion the study has against the instances integrated so
//! far, with the criterion's target as a horizontal line (`src/study/stop.rs`).

use super::plot::{Chart, Line};
use super::{Figure, ReportError};
use crate::output::parquet::ReadTable;
use crate::scenario::study::StudyStop;

/// The criteria: (column of `stop.parquet`, what it measures, the target of `[study.stop]`).
fn criteria(stop: &StudyStop) -> [(&'static str, &'static str, Option<f64>); 4] {
    [
        (
            "rel_half_width",
            "largest relative half-width of a threshold's interval",
            stop.rel_half_width,
        ),
        (
            "abs_half_width",
            "largest absolute half-width of a threshold's interval",
            stop.abs_half_width,
        ),
        (
            "cov",
            "largest coefficient of variation of a threshold's estimate",
            stop.cov,
        ),
        (
            "mean_rel_half_width",
            "largest relative half-width of a mean's interval",
            stop.mean_rel_half_width,
        ),
    ]
}

/// The interval measures of `t` (`stop.parquet`) against the instances `n` after each round,
/// log y, one colour per criterion with its target as a flat line in the same colour; `None` if no
/// round has a measure.
pub(super) fn interval_width(t: &ReadTable, stop: &StudyStop) -> Result<Option<Figure>, ReportError> {
    let n = t.i64_column("n")?;
    let mut lines = Vec::new();
    let mut named = Vec::new();
    for (colour, (column, what, target)) in criteria(stop).into_iter().enumerate() {
        let values = t.opt_f64_column(column)?;
        let points: Vec<(f64, f64)> = n
            .iter()
            .zip(values)
            .filter_map(|(&n, v)| v.filter(|v| v.is_finite() && *v > 0.0).map(|v| (n as f64, v)))
            .collect();
        if points.is_empty() {
            continue;
        }
        named.push(column);
        if let Some(target) = target {
            let (first, last) = (points[0].0, points[points.len() - 1].0);
            lines.push(Line {
                label: Some(format!("{column} target {target}")),
                colour,
                points: vec![(first, target), (last, target)],
            });
        }
        lines.push(Line {
            label: Some(format!("{column}: {what}")),
            colour,
            points,
        });
    }
    if lines.is_empty() {
        return Ok(None);
    }
    Ok(Some(Figure {
        name: "stop_interval_width".to_owned(),
        shows: format!(
            "the stopping rule's interval measures ({}) after each round against the instances integrated (stop.parquet), log scale, each with its target",
            named.join(", ")
        ),
        chart: Chart {
            title: "Stopping rule: interval width against instances".to_owned(),
            x_label: "instances".to_owned(),
            y_label: "interval measure".to_owned(),
            log_y: true,
            lines,
            ..Chart::default()
        },
    }))
}
