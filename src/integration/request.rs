//! How instances are integrated: the study-wide [`Integration`] of a batch, the single
//! [`SeriesCase`] of a time series, and the arithmetic [`Precision`].

use super::inputs::InstanceInputs;
use crate::fatigue::record::FatigueConfig;
use crate::model::initial::{initial_state, Start};
use crate::model::params::Params;
use crate::model::state::State;
use crate::stats::window::Window;

/// The arithmetic a backend integrates in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    F32,
    /// The CPU reference; on the GPU it needs the adapter's `SHADER_F64`.
    F64,
}

impl Precision {
    /// `"f32"` or `"f64"`, as written into the provenance.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }
}

/// The divergence bound (m) when a scenario sets none (`run.max_compression_m`,
/// `study.max_compression_m`): [`COMPRESSION_BOUND_FACTOR`] times the static compression of
/// the nominal design `nominal` ([`Params::static_compression`]; baseline 50 × 23 µm ≈ 1.15 mm).
/// Far beyond what a sound mesh sees (the dynamic factors stay under 3), it still stops an
/// integration that runs away long before its numbers overflow.
pub fn default_max_compression(nominal: &Params<f64>) -> f64 {
    COMPRESSION_BOUND_FACTOR * nominal.static_compression()
}

/// The default divergence bound in static compressions (issue 10 item 5).
pub const COMPRESSION_BOUND_FACTOR: f64 = 50.0;

/// How every instance of a batch is integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Integration {
    /// Time step, s.
    pub dt: f64,
    pub start: Start,
    /// Statistics window; integration stops at its end.
    pub window: Window,
    /// Divergence bound on every compression, m ([`super::diverges`]).
    pub max_compression: f64,
    /// Rainflow, tooth spectra and damage over the window, when the scenario asks.
    pub fatigue: Option<FatigueConfig>,
}

impl Integration {
    /// The parameters of instance `inputs` at this step.
    pub fn params(&self, inputs: &InstanceInputs) -> Params<f64> {
        Params::new(&inputs.design, &inputs.records, self.dt)
    }

    /// Whether instance `params` needs a stable loaded steady state to start from and has
    /// none (its base load exceeds its breakdown torque while the start is loaded or β ≠ 0):
    /// such an instance is not integrated ([`super::Fate::NoSteadyState`]).
    pub fn lacks_steady_state(&self, params: &Params<f64>) -> bool {
        let needs_steady = self.start == Start::Loaded || params.design.load.beta != 0.0;
        needs_steady && params.steady_motor_speed.is_none()
    }

    /// The initial state of instance `params` (which must not lack its steady state).
    pub fn initial(&self, params: &Params<f64>) -> State<f64> {
        initial_state(params, self.start).expect("the steady state was checked")
    }

    /// The single case of instance `params` (which must not lack its steady state): the
    /// window's steps, its fatigue over the window, rows every `record_every` steps.
    pub fn case(&self, params: Params<f64>, record_every: Option<u64>) -> SeriesCase {
        SeriesCase {
            initial: self.initial(&params),
            steps: self.window.n_to as u64,
            params,
            record_every,
            window: self.window,
            max_compression: self.max_compression,
            fatigue: self.fatigue.map(|c| (c, self.window)),
        }
    }
}

/// One case to integrate to a time series (`drumdrive run`, `run --study-instance`).
#[derive(Debug, Clone)]
pub struct SeriesCase {
    pub params: Params<f64>,
    pub initial: State<f64>,
    /// Steps to integrate (the last state is at `steps·dt`).
    pub steps: u64,
    /// Record every `k`-th state (row 0 is the initial state); `None`: no time series.
    pub record_every: Option<u64>,
    /// The statistics window.
    pub window: Window,
    /// Divergence bound on every compression at a step end, m ([`super::diverges`]).
    pub max_compression: f64,
    /// Rainflow, tooth spectra and damage over their own window, when asked.
    pub fatigue: Option<(FatigueConfig, Window)>,
}

impl SeriesCase {
    /// The window of a plain run: from the first pulse's start (its steady reference is the
    /// 0.1 s before it) to the end; without pulses, the whole run (MODEL.md §9).
    pub fn default_window(p: &Params<f64>, steps: u64) -> Window {
        let first = p.load.pulses.iter().map(|q| q.start.step).min().unwrap_or(0);
        Window::new(first.clamp(0, steps as i64), steps as i64, p.dt)
    }

    /// The fatigue window of a plain run, which has no study window: steps 1 … n_end (rows
    /// 1… of the series).
    pub fn whole_run_fatigue(steps: u64, dt: f64) -> Window {
        Window::new(1, steps as i64, dt)
    }
}
