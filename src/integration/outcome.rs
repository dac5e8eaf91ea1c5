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
///
/// Only [`Fate::Completed`] and [`Fate::Stalled`] instances have window statistics and
/// fatigue; a diverged or out-of-table instance keeps the flags it had raised before
/// (stall, separations: [`InstanceResult::stats`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fate {
    /// All steps integrated.
    Completed,
    /// The slip exceeded the breakdown slip at this state, inside the window (MODEL.md §10,
    /// issue 10 item 6): the integration stops there; the statistics and fatigue cover the states up
    /// to and including it (past a stall the speed-independent load drives the train
    /// backwards, which is no machine's duty).
    Stalled { step: i64 },
    /// The instance has no stable loaded steady state (its base load exceeds its breakdown
    /// torque) but needs one (loaded start, or β ≠ 0): not integrated, statistics null.
    NoSteadyState,
    /// The instance's drawn design breaks a scenario rule (RK4 step limit, contact ratios,
    /// physical ranges…; MODEL.md §10, issue 10 item 4): not integrated, statistics null, the rule in
    /// [`InstanceResult::reason`].
    Invalid,
    /// The state at the end of this step is non-finite, or a compression is beyond the bound
    /// (the divergence rule, [`diverges`]): the integration stops there, the window
    /// statistics are null.
    Diverged { step: i64 },
    /// A table motor's speed left its measured table during this step (MODEL.md §9): the
    /// integration stops there, the window statistics are null, the speed in
    /// [`InstanceResult::reason`].
    OutsideTable { step: i64 },
}

impl Fate {
    /// Whether the instance has window statistics and fatigue: completed or stalled.
    pub fn has_statistics(self) -> bool {
        matches!(self, Fate::Completed | Fate::Stalled { .. })
    }

    /// The fate's name in the `fate` column: `completed`, `stalled`, `no_steady_state`,
    /// `invalid`, `diverged`, `outside_table`.
    pub fn name(self) -> &'static str {
        Fate::NAMES[self.index()]
    }

    /// The fate's position in [`Fate::NAMES`] (declaration order).
    pub fn index(self) -> usize {
        match self {
            Fate::Completed => 0,
            Fate::Stalled { .. } => 1,
            Fate::NoSteadyState => 2,
            Fate::Invalid => 3,
            Fate::Diverged { .. } => 4,
            Fate::OutsideTable { .. } => 5,
        }
    }

    /// Every fate's name ([`Fate::name`]), in declaration order.
    pub const NAMES: [&'static str; 6] = [
        "completed",
        "stalled",
        "no_steady_state",
        "invalid",
        "diverged",
        "outside_table",
    ];
}

/// The divergence rule (MODEL.md §10, issue 10 item 5): a mesh diverges when its compression
/// `δ` (m) is not finite, exceeds the bound `max` (m), or, with backlash `b` (m), its
/// back-side compression `−(δ + b)` exceeds it. Separation by any amount without backlash is
/// not divergence: a mesh that unloads is a result. §10 states the rule on each pair's
/// `δj = δ − ej`; the mesh's δ differs from those by the profile errors (micrometres against
/// a bound of a millimetre or more), and is what both backends already carry.
pub fn diverges(delta: f64, backlash: Option<f64>, max: f64) -> bool {
    if !delta.is_finite() || delta > max {
        return true;
    }
    backlash.is_some_and(|b| -(delta + b) > max)
}

/// An instance's fate and statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct InstanceResult {
    pub fate: Fate,
    /// The statistics accumulated up to where the integration ended: present for every
    /// integrated instance; only their flags (stall, separations) count unless the fate
    /// [`Fate::has_statistics`] ([`InstanceResult::window_stats`]).
    pub stats: Option<StatRecord>,
    /// The instance's own static mesh force `M0/((1 + zr/zs)·N·rbs)`, N (dynamic factors).
    pub static_force: f64,
    /// Time step, s (event steps → seconds).
    pub dt: f64,
    /// Fatigue results of a completed or stalled instance when the study asks for them.
    pub fatigue: Option<FatigueRecord>,
    /// Why an invalid instance was not integrated (the broken rule, `field = value: rule`),
    /// or where a table motor left its table; `None` otherwise.
    pub reason: Option<String>,
}

impl InstanceResult {
    /// The window statistics of a completed or stalled instance; `None` otherwise.
    pub fn window_stats(&self) -> Option<&StatRecord> {
        self.stats.as_ref().filter(|_| self.fate.has_statistics())
    }

    /// The stall step, also of an instance that diverged or left its table after stalling.
    pub fn stall_step(&self) -> Option<i64> {
        self.stats.as_ref().and_then(|s| s.stall_step)
    }

    /// The result of an instance whose drawn design breaks `rule` (issue 10 item 4): not
    /// integrated; its static force is NaN (not computed from a design that may not have one).
    pub fn invalid(how: &Integration, rule: String) -> InstanceResult {
        InstanceResult {
            fate: Fate::Invalid,
            stats: None,
            static_force: f64::NAN,
            dt: how.dt,
            fatigue: None,
            reason: Some(rule),
        }
    }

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
            reason: None,
        }
    }

    /// The result of instance `params` integrated to `out` (fatigue only when completed or
    /// stalled).
    pub fn of_series(params: &Params<f64>, how: &Integration, out: &SeriesOutput) -> InstanceResult {
        InstanceResult {
            fate: out.fate,
            stats: Some(out.stats),
            static_force: params.static_mesh_force(),
            dt: how.dt,
            fatigue: if out.fate.has_statistics() {
                out.fatigue.clone()
            } else {
                None
            },
            reason: out.reason.clone(),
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

/// A single case integrated to the end, its stall, its divergence or its table excursion.
#[derive(Debug, Clone, PartialEq)]
pub struct SeriesOutput {
    pub fate: Fate,
    /// Row 0 is the initial state, then every `record_every`-th state up to where the
    /// integration ended; empty without recording.
    pub series: TimeSeries,
    /// The statistics over the window, accumulated up to where the integration ended.
    pub stats: StatRecord,
    /// Fatigue results when asked for and completed or stalled, with the case's own spectra.
    pub fatigue: Option<FatigueRecord>,
    /// Where a table motor left its table ([`Fate::OutsideTable`]); `None` otherwise.
    pub reason: Option<String>,
}
