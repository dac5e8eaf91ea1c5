//! Integrating one study instance on the CPU reference and reducing it to its statistics
//! (per-instance statistics on end-of-step states of the window, no time series).

use super::inputs::InstanceInputs;
use crate::backends::cpu::run::{run_case, Case, Fate, RunOutput};
use crate::backends::cpu::RunError;
use crate::fatigue::record::{FatigueConfig, FatigueRecord};
use crate::model::initial::{initial_state, Start};
use crate::model::params::Params;
use crate::model::real::Real;
use crate::stats::window::{StatRecord, Window};

/// How an instance ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InstanceFate {
    /// Integrated to the end of the window.
    Completed,
    /// The instance has no stable loaded steady state (its base load exceeds its breakdown
    /// torque) but needs one (loaded start, or β ≠ 0): statistics are null, the study goes on.
    NoSteadyState,
    /// A non-finite state or a compression beyond the bound at the end of this step:
    /// the instance stops, its statistics are null.
    Diverged { step: i64 },
}

/// An instance's fate and statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct InstanceResult {
    pub fate: InstanceFate,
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
    pub fn fate_kind(&self) -> std::mem::Discriminant<InstanceFate> {
        std::mem::discriminant(&self.fate)
    }
}

/// How every instance of a study is integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Integration {
    /// Time step, s.
    pub dt: f64,
    pub start: Start,
    /// Statistics window; integration stops at its end.
    pub window: Window,
    /// Divergence bound on every compression, m.
    pub max_compression: f64,
    /// Rainflow, tooth spectra and damage over the window, when the scenario asks.
    pub fatigue: Option<FatigueConfig>,
}

/// A study instance failed in a way that stops the study.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("instance {instance}: {source}")]
pub struct InstanceError {
    pub instance: u64,
    pub source: RunError,
}

/// The parameters of instance `inputs`.
pub fn instance_params(inputs: &InstanceInputs, how: &Integration) -> Params<f64> {
    Params::new(&inputs.design, &inputs.records, how.dt)
}

/// Integrates instance `inputs` in precision `T`, recording every `record_every`-th state
/// when asked (`run --study-instance`).
pub fn integrate_instance<T: Real>(
    inputs: &InstanceInputs,
    how: &Integration,
    record_every: Option<u64>,
) -> Result<(InstanceResult, Option<RunOutput>), InstanceError> {
    let params = instance_params(inputs, how);
    let static_force = params.static_mesh_force();
    let needs_steady = how.start == Start::Loaded || inputs.design.load.beta != 0.0;
    if needs_steady && params.steady_motor_speed.is_none() {
        let result = InstanceResult {
            fate: InstanceFate::NoSteadyState,
            stats: None,
            static_force,
            dt: how.dt,
            fatigue: None,
        };
        return Ok((result, None));
    }
    let case = Case {
        params: &params,
        initial: initial_state(&params, how.start).expect("steady state checked above"),
        steps: how.window.n_to as u64,
        record_every,
        window: how.window,
        max_compression: how.max_compression,
        fatigue: how.fatigue.as_ref().map(|c| (c, how.window)),
    };
    let mut out = run_case::<T>(&case, &mut |_| {}).map_err(|source| InstanceError {
        instance: inputs.instance,
        source,
    })?;
    let fatigue = out.fatigue.take();
    let (fate, stats) = match out.fate {
        Fate::Completed => (InstanceFate::Completed, Some(out.stats.finish())),
        Fate::Diverged { step } => (InstanceFate::Diverged { step }, None),
    };
    Ok((
        InstanceResult {
            fate,
            stats,
            static_force,
            dt: how.dt,
            fatigue,
        },
        Some(out),
    ))
}

/// Integrates instance `inputs` in precision `T` without a time series.
pub fn run_instance<T: Real>(inputs: &InstanceInputs, how: &Integration) -> Result<InstanceResult, InstanceError> {
    integrate_instance::<T>(inputs, how, None).map(|(r, _)| r)
}
