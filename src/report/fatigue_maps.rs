//! Heat maps of a study's fatigue spectra (`spectra.parquet`, `src/output/spectra_table.rs`,
//! summed over the instances): the rainflow range–mean matrix of each load signal, the
//! planets' mesh forces summed over the planets, and the tooth engagement spectra (cycles per
//! hour at each peak-force level, one row per tooth set). Colour: cycles per hour, log₁₀.

use super::plot::{Cell, Chart};
use super::{Figure, ReportError};
use crate::output::parquet::ReadTable;
use std::collections::BTreeMap;

/// The rainflow signals drawn: (figure name, what the signal is, signal-name prefix, unit).
/// The mesh-force prefixes take every planet's signal (`sp_force_1`, `sp_force_2`, …).
const RAINFLOW: [(&str, &str, &str, &str); 4] = [
    (
        "rainflow_sp_force",
        "the sun–planet mesh forces, all planets",
        "sp_force_",
        "N",
    ),
    (
        "rainflow_pr_force",
        "the planet–ring mesh forces, all planets",
        "pr_force_",
        "N",
    ),
    (
        "rainflow_sun_shaft_torque",
        "the sun-shaft torque Ts",
        "sun_shaft_torque",
        "N·m",
    ),
    (
        "rainflow_drum_shaft_torque",
        "the drum-shaft torque Tc",
        "drum_shaft_torque",
        "N·m",
    ),
];

/// The tooth sets of the engagement spectra, bottom row first.
const TEETH: [&str; 4] = [
    "tooth_sun",
    "tooth_planet_sunflank",
    "tooth_planet_ringflank",
    "tooth_ring",
];

/// One row of `spectra.parquet`.
struct Row {
    signal: String,
    kind: String,
    range: (f64, f64),
    mean: (f64, f64),
    per_hour: f64,
}

fn rows(t: &ReadTable) -> Result<Vec<Row>, ReportError> {
    let signal = t.utf8_column("signal")?;
    let kind = t.utf8_column("kind")?;
    let f = |name: &str| t.f64_column(name);
    let (range_lo, range_hi) = (f("range_lo")?, f("range_hi")?);
    let (mean_lo, mean_hi) = (f("mean_lo")?, f("mean_hi")?);
    let per_hour = f("cycles_per_hour")?;
    Ok((0..t.num_rows())
        .map(|i| Row {
            signal: signal[i].clone(),
            kind: kind[i].clone(),
            range: (range_lo[i], range_hi[i]),
            mean: (mean_lo[i], mean_hi[i]),
            per_hour: per_hour[i],
        })
        .collect())
}

/// Whether `signal` is the one `prefix` names: itself, or a planet's signal `prefix` + digits.
fn is_signal(signal: &str, prefix: &str) -> bool {
    match prefix.strip_suffix('_') {
        Some(_) => signal
            .strip_prefix(prefix)
            .is_some_and(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit())),
        None => signal == prefix,
    }
}

/// Sums `per_hour` of cells with the same bounds, keyed by their bits (one grid per signal).
fn add(cells: &mut BTreeMap<[u64; 4], f64>, (x0, x1): (f64, f64), (y0, y1): (f64, f64), v: f64) {
    *cells
        .entry([x0.to_bits(), x1.to_bits(), y0.to_bits(), y1.to_bits()])
        .or_insert(0.0) += v;
}

/// The cells of a sum of bounds-keyed values.
fn cells_of(cells: BTreeMap<[u64; 4], f64>) -> Vec<Cell> {
    cells
        .into_iter()
        .map(|(k, value)| Cell {
            x0: f64::from_bits(k[0]),
            x1: f64::from_bits(k[1]),
            y0: f64::from_bits(k[2]),
            y1: f64::from_bits(k[3]),
            value,
        })
        .collect()
}

/// The heat maps of the spectra table `t`: a rainflow range–mean matrix for each signal of
/// [`RAINFLOW`] that has cycles, and the engagement spectra if any tooth set has them.
pub(super) fn figures(t: &ReadTable) -> Result<Vec<Figure>, ReportError> {
    let rows = rows(t)?;
    let mut figures = Vec::new();
    for (name, what, prefix, unit) in RAINFLOW {
        let mut cells = BTreeMap::new();
        for r in rows
            .iter()
            .filter(|r| r.kind == "rainflow" && is_signal(&r.signal, prefix))
        {
            add(&mut cells, r.range, r.mean, r.per_hour);
        }
        if cells.is_empty() {
            continue;
        }
        figures.push(Figure {
            name: name.to_owned(),
            shows: format!("the rainflow range–mean matrix of {what} over the study's instances (spectra.parquet): cycles per hour in each range and mean bin, log colour scale"),
            chart: Chart {
                title: format!("Rainflow matrix: {what}"),
                x_label: format!("cycle range, {unit}"),
                y_label: format!("cycle mean, {unit}"),
                cells: cells_of(cells),
                cell_label: "cycles / h".to_owned(),
                ..Chart::default()
            },
        });
    }
    let mut cells = BTreeMap::new();
    for (row, tooth) in TEETH.iter().enumerate() {
        for r in rows.iter().filter(|r| r.kind == "engagement" && r.signal == *tooth) {
            let y = (row as f64 - 0.45, row as f64 + 0.45);
            add(&mut cells, r.range, y, r.per_hour);
        }
    }
    if !cells.is_empty() {
        figures.push(Figure {
            name: "tooth_engagement".to_owned(),
            shows: "the tooth engagement spectra (spectra.parquet): engagements per hour at each peak pair-force level, one row per tooth set (sun, planet sun flank, planet ring flank, ring), log colour scale".to_owned(),
            chart: Chart {
                title: "Tooth engagement spectra".to_owned(),
                x_label: "peak pair force per engagement, N".to_owned(),
                cells: cells_of(cells),
                cell_label: "engagements / h".to_owned(),
                y_names: TEETH.iter().map(|t| t.to_string()).collect(),
                ..Chart::default()
            },
        });
    }
    Ok(figures)
}

#[cfg(test)]
mod tests {
    use super::is_signal;

    #[test]
    fn a_prefix_takes_every_planet_and_nothing_else() {
        assert!(is_signal("sp_force_1", "sp_force_"));
        assert!(is_signal("sp_force_12", "sp_force_"));
        assert!(!is_signal("sp_force_", "sp_force_"));
        assert!(!is_signal("sp_force_x", "sp_force_"));
        assert!(!is_signal("pr_force_1", "sp_force_"));
        assert!(is_signal("sun_shaft_torque", "sun_shaft_torque"));
        assert!(!is_signal("sun_shaft_torque_2", "sun_shaft_torque"));
    }
}
