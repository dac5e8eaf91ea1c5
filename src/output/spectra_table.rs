//! `spectra.parquet`: load spectra in long format, non-zero rows only (issue: fatigue spectra,
//! item 4). Rainflow cycles of every mesh force and shaft torque, and tooth engagement
//! spectra pooled per gear and flank (per tooth too in `run`), summed over instances.

use crate::fatigue::flanks::ToothGroup;
use crate::fatigue::histogram::Cell;
use crate::fatigue::levels::Levels;
use crate::fatigue::record::{FatigueConfig, FatigueRecord, InstanceSpectra};
use crate::fatigue::spectra::{spectrum_rows, SpectrumKind};
use crate::output::parquet::{Column, OutputError, ReadTable, Table};
use std::collections::BTreeMap;

/// One signal's spectrum: its kind, its levels and the half cycles per (range level, mean
/// level sum).
type SignalCells = (SpectrumKind, Levels, BTreeMap<(u32, u32), u64>);

/// Half-cycle counts per (signal, kind, range level, mean level sum), summed over instances.
#[derive(Debug, Clone, PartialEq)]
pub struct SpectraTotals {
    config: FatigueConfig,
    /// Window length of one instance, s.
    window_s: f64,
    instances: u64,
    per_tooth: bool,
    /// Signal → (kind, levels, cell → half cycles), in first-seen order by name.
    cells: BTreeMap<String, SignalCells>,
}

impl SpectraTotals {
    /// Empty totals; `per_tooth` adds every tooth's own spectrum (`run`).
    pub fn new(config: FatigueConfig, window_s: f64, per_tooth: bool) -> Self {
        SpectraTotals {
            config,
            window_s,
            instances: 0,
            per_tooth,
            cells: BTreeMap::new(),
        }
    }

    fn add_cells(&mut self, signal: String, kind: SpectrumKind, levels: Levels, cells: impl IntoIterator<Item = Cell>) {
        let entry = self
            .cells
            .entry(signal)
            .or_insert_with(|| (kind, levels, BTreeMap::new()));
        for c in cells {
            *entry.2.entry((c.range_level, c.mean_level2)).or_insert(0) += c.halves;
        }
    }

    /// Adds one instance's own spectra (a record without them is counted by
    /// [`SpectraTotals::add_pooled`]).
    pub fn add(&mut self, r: &FatigueRecord) {
        if let Some(s) = &r.spectra {
            self.add_pooled(1, s);
        }
    }

    /// Adds the spectra of `instances` instances summed together (one instance's own, or a
    /// GPU chunk's).
    pub fn add_pooled(&mut self, instances: u64, s: &InstanceSpectra) {
        self.instances += instances;
        for (signal, cycles) in &s.signals {
            self.add_cells(
                signal.name(),
                SpectrumKind::Rainflow,
                cycles.levels,
                cycles.hist.cells(),
            );
        }
        let mesh = self.config.mesh;
        for g in ToothGroup::ALL {
            self.add_cells(g.signal(), SpectrumKind::Engagement, mesh, s.teeth.pooled(g));
            if self.per_tooth {
                for (id, cells) in s.teeth.per_tooth(g) {
                    self.add_cells(id.signal(), SpectrumKind::Engagement, mesh, cells);
                }
            }
        }
    }

    /// Adds totals from another chunk or shard of the same study.
    pub fn merge(&mut self, other: &SpectraTotals) {
        self.instances += other.instances;
        for (signal, (kind, levels, cells)) in &other.cells {
            let entry = self
                .cells
                .entry(signal.clone())
                .or_insert_with(|| (*kind, *levels, BTreeMap::new()));
            for (k, h) in cells {
                *entry.2.entry(*k).or_insert(0) += h;
            }
        }
    }

    /// Adds a spectra table written by [`SpectraTotals::table`] for `instances` instances (a
    /// shard's part), the levels of each signal taken from this study's configuration.
    pub fn add_table(&mut self, t: &ReadTable, instances: u64) -> Result<(), OutputError> {
        self.instances += instances;
        let (signal, kind) = (t.utf8_column("signal")?, t.utf8_column("kind")?);
        let (range, mean) = (t.i64_column("range_level")?, t.i64_column("mean_level2")?);
        let cycles = t.f64_column("cycles")?;
        for i in 0..signal.len() {
            let levels = match signal[i].as_str() {
                "sun_shaft_torque" => self.config.sun_shaft,
                "drum_shaft_torque" => self.config.drum_shaft,
                _ => self.config.mesh,
            };
            let kind = if kind[i] == "rainflow" {
                SpectrumKind::Rainflow
            } else {
                SpectrumKind::Engagement
            };
            let cell = Cell {
                range_level: range[i] as u32,
                mean_level2: mean[i] as u32,
                halves: (2.0 * cycles[i]).round() as u64,
            };
            self.add_cells(signal[i].clone(), kind, levels, [cell]);
        }
        Ok(())
    }

    /// The table: `signal, kind, range_level, range_lo, range_hi, mean_level2, mean_lo,
    /// mean_hi, cycles, cycles_per_hour`, non-zero rows only. `cycles_per_hour` is per
    /// machine-hour: the cycles over `instances × window`.
    pub fn table(&self) -> Table {
        let exposure_s = self.window_s * self.instances.max(1) as f64;
        let mut rows = Vec::new();
        for (signal, (kind, levels, cells)) in &self.cells {
            let cells = cells
                .iter()
                .filter(|(_, &h)| h > 0)
                .map(|(&(range_level, mean_level2), &halves)| Cell {
                    range_level,
                    mean_level2,
                    halves,
                });
            rows.extend(spectrum_rows(signal, *kind, levels, cells, exposure_s));
        }
        let mut t = Table::new();
        t.push("signal", Column::Utf8(rows.iter().map(|r| r.signal.clone()).collect()));
        t.push(
            "kind",
            Column::Utf8(rows.iter().map(|r| r.kind.name().to_string()).collect()),
        );
        t.push(
            "range_level",
            Column::I64(rows.iter().map(|r| r.range_level as i64).collect()),
        );
        t.push("range_lo", Column::F64(rows.iter().map(|r| r.range_lo).collect()));
        t.push("range_hi", Column::F64(rows.iter().map(|r| r.range_hi).collect()));
        t.push(
            "mean_level2",
            Column::I64(rows.iter().map(|r| r.mean_level2 as i64).collect()),
        );
        t.push("mean_lo", Column::F64(rows.iter().map(|r| r.mean_lo).collect()));
        t.push("mean_hi", Column::F64(rows.iter().map(|r| r.mean_hi).collect()));
        t.push("cycles", Column::F64(rows.iter().map(|r| r.cycles).collect()));
        t.push(
            "cycles_per_hour",
            Column::F64(rows.iter().map(|r| r.cycles_per_hour).collect()),
        );
        t
    }

    /// Total cycles per signal (half cycles as ½).
    pub fn total_cycles(&self) -> BTreeMap<String, f64> {
        self.cells
            .iter()
            .map(|(signal, (_, _, cells))| (signal.clone(), cells.values().sum::<u64>() as f64 / 2.0))
            .collect()
    }

    /// `drumdrive.fatigue.L`, `.range.<signal>`, `.window_s`, `.instances`.
    pub fn metadata(&self) -> Vec<(String, String)> {
        let range = |l: &Levels| format!("[{:e}, {:e}]", l.lo(), l.hi());
        let c = &self.config;
        vec![
            ("drumdrive.fatigue.L".into(), c.mesh.count().to_string()),
            ("drumdrive.fatigue.range.mesh_n".into(), range(&c.mesh)),
            ("drumdrive.fatigue.range.sun_shaft_nm".into(), range(&c.sun_shaft)),
            ("drumdrive.fatigue.range.drum_shaft_nm".into(), range(&c.drum_shaft)),
            ("drumdrive.fatigue.window_s".into(), format!("{:e}", self.window_s)),
            ("drumdrive.fatigue.instances".into(), self.instances.to_string()),
        ]
    }
}
