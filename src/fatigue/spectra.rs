//! Spectrum rows: histogram cells in SI units, what the spectra table holds (issue: fatigue
//! library, item 4). Writing them is the output layer's business.
//!
//! A cell between levels `a` and `b` stands for the cycle between their midpoints: range
//! `r·w` with `r = |a − b|`, mean `lo + (m2 + 1)·w/2` with `m2 = a + b`. Its SI bounds are
//! that value ± half a step of the cell grid (`w/2` in range, `w/4` in mean; ranges from 0),
//! so that the cells tile both axes.

use super::histogram::Cell;
use super::levels::Levels;

/// Where a spectrum's cycles come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpectrumKind {
    /// Rainflow cycles of a signal.
    Rainflow,
    /// Tooth engagements, each the cycle from zero to its peak pair force.
    Engagement,
}

impl SpectrumKind {
    /// `"rainflow"` or `"engagement"`.
    pub fn name(self) -> &'static str {
        match self {
            SpectrumKind::Rainflow => "rainflow",
            SpectrumKind::Engagement => "engagement",
        }
    }
}

/// One row of a spectra table.
#[derive(Debug, Clone, PartialEq)]
pub struct SpectrumRow {
    pub signal: String,
    pub kind: SpectrumKind,
    pub range_level: u32,
    /// Range bounds, SI.
    pub range_lo: f64,
    pub range_hi: f64,
    pub mean_level2: u32,
    /// Mean bounds, SI.
    pub mean_lo: f64,
    pub mean_hi: f64,
    /// Cycles (half cycles count 0.5).
    pub cycles: f64,
    /// Cycles per hour of the window.
    pub cycles_per_hour: f64,
}

/// The rows of `cells` of `signal` counted on `levels` over a window of `window_s` seconds.
pub fn spectrum_rows(
    signal: &str,
    kind: SpectrumKind,
    levels: &Levels,
    cells: impl IntoIterator<Item = Cell>,
    window_s: f64,
) -> Vec<SpectrumRow> {
    let w = levels.width();
    let hours = window_s / 3600.0;
    cells
        .into_iter()
        .map(|c| {
            let (range, mean) = (levels.range_of(c.range_level), levels.mean_of(c.mean_level2));
            let cycles = c.halves as f64 / 2.0;
            SpectrumRow {
                signal: signal.to_string(),
                kind,
                range_level: c.range_level,
                range_lo: (range - w / 2.0).max(0.0),
                range_hi: range + w / 2.0,
                mean_level2: c.mean_level2,
                mean_lo: mean - w / 4.0,
                mean_hi: mean + w / 4.0,
                cycles,
                cycles_per_hour: cycles / hours,
            }
        })
        .collect()
}
