//! One instance end to end on the CPU reference: integrate from an initial state, optionally
//! record the time series every `record_every` steps, accumulate the statistics, and stop at
//! divergence. `drumdrive run` and every study instance go through [`run_case`], so a study
//! row and `run --study-instance` agree bit for bit.

use crate::backends::cpu::{Integrator, RunError};
use crate::fatigue::record::{FatigueConfig, FatigueRecord, InstanceFatigue};
use crate::model::observe::observe;
use crate::model::params::Params;
use crate::model::real::Real;
use crate::model::state::State;
use crate::output::timeseries::TimeSeries;
use crate::stats::window::{InstanceStats, Window};

/// What to integrate.
pub struct Case<'a> {
    pub params: &'a Params<f64>,
    pub initial: State<f64>,
    /// Steps to integrate (the last state is at `steps·dt`).
    pub steps: u64,
    /// Record every `k`-th state (row 0 is the initial state); `None`: no time series.
    pub record_every: Option<u64>,
    pub window: Window,
    /// A compression magnitude beyond this (m) at a step end counts as divergence.
    pub max_compression: f64,
    /// Rainflow, tooth spectra and damage over their own window, when asked.
    pub fatigue: Option<(&'a FatigueConfig, Window)>,
}

/// How the integration ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fate {
    /// All steps integrated.
    Completed,
    /// A non-finite state, or a compression beyond the bound, at the end of this step.
    Diverged { step: i64 },
}

/// A finished integration.
pub struct RunOutput {
    pub fate: Fate,
    /// Recorded rows up to the end (or the divergence); empty without recording.
    pub series: TimeSeries,
    pub stats: InstanceStats,
    /// Fatigue results of a completed integration that asked for them.
    pub fatigue: Option<FatigueRecord>,
}

/// Divergence bound of a plain run, m: 1 mm of compression (the study's default).
pub const DEFAULT_MAX_COMPRESSION: f64 = 1e-3;

/// The statistics window of a plain run: from the first pulse's start (its steady reference
/// is the 0.1 s before it) to the end; without pulses, the whole run.
pub fn default_window(p: &Params<f64>, steps: u64) -> Window {
    let first = p.load.pulses.iter().map(|q| q.start.step).min().unwrap_or(0);
    Window::new(first.clamp(0, steps as i64), steps as i64, p.dt)
}

/// Integrates `case` in precision `T`; `progress` is called with the steps done so far every
/// few thousand steps. A table motor driven outside its table is an error (MODEL.md §9).
pub fn run_case<T: Real>(case: &Case, progress: &mut dyn FnMut(u64)) -> Result<RunOutput, RunError> {
    let p: Params<T> = case.params.cast();
    let mut it = Integrator::new(&p, case.initial.cast());
    let mut series = TimeSeries::new(p.planets, p.motor.has_currents);
    let mut stats = InstanceStats::new(case.window, p.planets, p.motor.sk);
    let planets = p.planets;
    let mut fatigue = case
        .fatigue
        .map(|(config, w)| InstanceFatigue::new(config, &p.design.planetary, w));
    let diverged = |step, series, stats| RunOutput {
        fate: Fate::Diverged { step },
        series,
        stats,
        fatigue: None,
    };
    for k in 0..=case.steps {
        if k > 0 {
            match it.step() {
                Ok(()) => {}
                Err(RunError::NonFinite { step, .. }) => return Ok(diverged(step, series, stats)),
                Err(e) => return Err(e),
            }
        }
        let e = it.eval();
        let meshes = e.sp[..planets].iter().chain(&e.pr[..planets]);
        if meshes
            .map(|m| m.compression.f64().abs())
            .any(|d| !(d <= case.max_compression))
        {
            return Ok(diverged(k as i64, series, stats));
        }
        let o = observe(&p, e, it.time());
        stats.record(k as i64, &o, &e.sp[..planets], &e.pr[..planets]);
        if let Some(f) = fatigue.as_mut() {
            f.record(k as i64, &o, &e.sp[..planets], &e.pr[..planets]);
        }
        if case.record_every.is_some_and(|r| k % r == 0) {
            series.push(&o);
        }
        if k % 4096 == 0 {
            progress(k);
        }
    }
    progress(case.steps);
    let fatigue = fatigue.map(|f| f.finish(p.dt));
    Ok(RunOutput {
        fate: Fate::Completed,
        series,
        stats,
        fatigue,
    })
}
