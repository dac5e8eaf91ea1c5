//! What a backend answers: how each instance ended ([`Fate`]), its statistics and fatigue
//! ([`InstanceResult`]), a batch of them ([`Batch`]), and a single case's time series
//! ([`SeriesOutput`]).

use super::request::Integration;
use crate::fatigue::record::{FatigueRecord, InstanceSpectra};
use crate::model::params::Params;
use crate::output::spectra_table::SpectraTotals;
use crate::output::timeseries::TimeSeries;
use crate::stats::window::StatRecord;

/// How an integration ended: the one fate enum of both backends, of runs and of studies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fate {
    /// All steps integrated.
    Completed,
    /// The instance has no stable loaded steady state (its base load exceeds its breakdown
    /// torque) but needs one (loaded start, or β ≠ 0): not integrated, statistics null.
    NoSteadyState,
    /// A non-finite state, or a compression beyond the bound, at the end of this step: the
    /// integration stops there, the statistics are null.
    Diverged { step: i64 },
}

/// An instance's fate and statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct InstanceResult {
    pub fate: Fate,
    /// Present when completed.
    pub stats: Option<StatRecord>,
    /// The instance's own static mesh force `M0/((1 + zr/zs)·N·rbs)`, N (dynamic factors).
    pub static_force: f64,
    /// Time step, s (event steps → seconds).
    pub dt: f64,
    /// Fatigue results of a completed instance when the study asks for them.
    pub fatigue: Option<FatigueRecord>,
}

impl InstanceResult {
    /// The kind of fate, without the divergence step (backends may diverge a step apart).
    pub fn fate_kind(&self) -> std::mem::Discriminant<Fate> {
        std::mem::discriminant(&self.fate)
    }

    /// The result of an instance that lacks the steady state it needs
    /// ([`Integration::lacks_steady_state`]): not integrated.
    pub fn no_steady_state(params: &Params<f64>, how: &Integration) -> InstanceResult {
        InstanceResult {
            fate: Fate::NoSteadyState,
            stats: None,
            static_force: params.static_mesh_force(),
            dt: how.dt,
            fatigue: None,
        }
    }

    /// The result of instance `params` integrated to `out` (its statistics and fatigue
    /// only when completed).
    pub fn of_series(params: &Params<f64>, how: &Integration, out: &SeriesOutput) -> InstanceResult {
        let completed = out.fate == Fate::Completed;
        InstanceResult {
            fate: out.fate,
            stats: completed.then_some(out.stats),
            static_force: params.static_mesh_force(),
            dt: how.dt,
            fatigue: if completed { out.fatigue.clone() } else { None },
        }
    }
}

/// Spectra summed over `instances` instances.
#[derive(Debug, Clone, PartialEq)]
pub struct PooledSpectra {
    pub instances: u64,
    pub spectra: InstanceSpectra,
}

/// What a backend gave for a batch of instances.
#[derive(Debug, Clone, PartialEq)]
pub struct Batch {
    /// One per input, in input order.
    pub results: Vec<InstanceResult>,
    /// With fatigue, the spectra of completed instances that a backend summed itself (the
    /// GPU sums a chunk's on the device); the others carry their own in
    /// [`FatigueRecord::spectra`]. No instance is counted in both.
    pub spectra: Vec<PooledSpectra>,
}

impl Batch {
    /// Adds every completed instance's spectra to `totals`, wherever the backend left them.
    /// The counts are integers, so the order of the additions does not matter.
    pub fn add_spectra_to(&self, totals: &mut SpectraTotals) {
        self.results
            .iter()
            .filter_map(|r| r.fatigue.as_ref())
            .for_each(|f| totals.add(f));
        self.spectra
            .iter()
            .for_each(|p| totals.add_pooled(p.instances, &p.spectra));
    }
}

/// A single case integrated to the end or to its divergence.
#[derive(Debug, Clone, PartialEq)]
pub struct SeriesOutput {
    pub fate: Fate,
    /// Row 0 is the initial state, then every `record_every`-th state up to the end or the
    /// divergence; empty without recording.
    pub series: TimeSeries,
    /// The statistics over the window, accumulated up to the end or the divergence.
    pub stats: StatRecord,
    /// Fatigue results when asked for and completed, with the case's own spectra.
    pub fatigue: Option<FatigueRecord>,
}
