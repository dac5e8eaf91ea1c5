//! One case end to end on the CPU reference: integrate a scenario, record its time series
//! every `record_every` steps, and accumulate its statistics.

use crate::backends::cpu::{Integrator, RunError};
use crate::model::initial::NoSteadyState;
use crate::model::observe::{observe, Observation};
use crate::model::params::Params;
use crate::model::real::Real;
use crate::model::state::State;
use crate::output::timeseries::TimeSeries;
use crate::stats::instance::{InstanceStats, Window};

/// Why a run failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunFailure {
    #[error(transparent)]
    NoSteadyState(#[from] NoSteadyState),
    #[error(transparent)]
    Integration(#[from] RunError),
}

/// What to integrate: parameters, initial state, number of steps, recording interval, and
/// the statistics window.
pub struct Case<'a> {
    pub params: &'a Params<f64>,
    pub initial: State<f64>,
    pub steps: u64,
    pub record_every: u64,
    pub window: Window,
}

/// A finished run.
pub struct RunOutput {
    pub series: TimeSeries,
    pub stats: InstanceStats,
}

/// The statistics window of a plain run: from the first pulse's start (its steady reference
/// is the 0.1 s before it) to the end; without pulses, the whole run.
pub fn default_window(p: &Params<f64>, steps: u64) -> Window {
    let first = p.load.pulses.iter().map(|q| q.start.step).min().unwrap_or(0);
    Window::new(first.clamp(0, steps as i64), steps as i64, p.dt)
}

/// Integrates `case` in precision `T`; `progress` is called with the steps done so far every
/// few thousand steps.
pub fn run_case<T: Real>(case: &Case, progress: &mut dyn FnMut(u64)) -> Result<RunOutput, RunFailure> {
    let p: Params<T> = case.params.cast();
    let mut it = Integrator::new(&p, case.initial.cast());
    let mut series = TimeSeries::new(p.planets, p.motor.has_currents);
    let mut stats = InstanceStats::new(case.window, p.planets, p.motor.sk);
    let mut take = |it: &Integrator<T>, series: &mut TimeSeries, record: bool| -> Observation {
        let e = it.eval();
        let o = observe(&p, e, it.time());
        stats.record(it.step_index(), &o, &e.sp[..p.planets], &e.pr[..p.planets]);
        if record {
            series.push(&o);
        }
        o
    };
    take(&it, &mut series, true);
    for k in 1..=case.steps {
        it.step()?;
        take(&it, &mut series, k % case.record_every == 0);
        if k % 4096 == 0 {
            progress(k);
        }
    }
    progress(case.steps);
    Ok(RunOutput { series, stats })
}
