//! One case end to end on the CPU reference: integrate from an initial state, optionally
//! record the time series every `record_every` steps, accumulate the statistics and fatigue,
//! and stop at a divergence, a stall or a table excursion. `drumdrive run`, every study
//! instance and `run --study-instance` go through [`integrate_series`], so a study row and
//! its replay agree bit for bit.
//! Twin of `shaders/backends/run.wgsl` (the dispatch loop of the GPU backend).

use super::crest::Crests;
use super::integrator::{Integrator, RunError};
use crate::fatigue::record::InstanceFatigue;
use crate::integration::{diverges, Fate, InstanceInputs, InstanceResult, Integration, SeriesCase, SeriesOutput};
use crate::model::observe::observe;
use crate::model::params::Params;
use crate::model::real::Real;
use crate::output::timeseries::TimeSeries;
use crate::stats::window::InstanceStats;

/// Integrates `case` in precision `T`; `progress` is called with the steps done so far every
/// few thousand steps. The integration ends early, with the states up to there recorded, at
/// a divergence ([`diverges`], or a non-finite state), at a stall inside the window (the
/// stall state is the last one recorded, issue 10 item 6) or when a table motor leaves its
/// table (MODEL.md §9); the caller decides what each fate means for its outputs.
pub fn integrate_series<T: Real>(case: &SeriesCase, progress: &mut dyn FnMut(u64)) -> SeriesOutput {
    let p: Params<T> = case.params.cast();
    let mut it = Integrator::new(&p, case.initial.cast());
    let mut series = TimeSeries::new(p.planets, p.motor.has_currents);
    let mut stats = InstanceStats::new(case.window, p.planets, p.motor.sk);
    let planets = p.planets;
    let backlash = case.params.design.planetary.backlash;
    let mut crests = Crests::default();
    let mut fatigue = case
        .fatigue
        .map(|(config, w)| InstanceFatigue::new(&config, &p.design.planetary, w));
    let ended = |fate, series, stats: &InstanceStats, reason| SeriesOutput {
        fate,
        series,
        stats: stats.finish(),
        fatigue: None,
        reason,
    };
    for k in 0..=case.steps {
        if k > 0 {
            match it.step(&mut |piece| crests.offer(&p, piece, &mut stats)) {
                Ok(()) => {}
                Err(RunError::NonFinite { step, .. }) => {
                    return ended(Fate::Diverged { step }, series, &stats, None);
                }
                Err(e @ RunError::OutsideTable { step, .. }) => {
                    return ended(Fate::OutsideTable { step }, series, &stats, Some(e.to_string()));
                }
            }
        }
        stats.limited_steps = it.limited_steps();
        let e = it.eval();
        let meshes = e.sp[..planets].iter().chain(&e.pr[..planets]);
        if meshes
            .map(|m| m.compression.f64())
            .any(|d| diverges(d, backlash, case.max_compression))
        {
            return ended(Fate::Diverged { step: k as i64 }, series, &stats, None);
        }
        let row = case.record_every.is_some_and(|r| k % r == 0);
        let o = observe(&p, e, it.time(), row);
        stats.record(k as i64, &o, &e.sp[..planets], &e.pr[..planets]);
        if let Some(f) = fatigue.as_mut() {
            f.record(k as i64, &o, &e.sp[..planets], &e.pr[..planets]);
        }
        if row {
            series.push(&o);
        }
        if k % 4096 == 0 {
            progress(k);
        }
        if let Some(step) = stats.stall_step {
            progress(case.steps);
            return SeriesOutput {
                fate: Fate::Stalled { step },
                series,
                stats: stats.finish(),
                fatigue: fatigue.map(|f| f.finish(p.dt)),
                reason: None,
            };
        }
    }
    progress(case.steps);
    SeriesOutput {
        fate: Fate::Completed,
        series,
        stats: stats.finish(),
        fatigue: fatigue.map(|f| f.finish(p.dt)),
        reason: None,
    }
}

/// Integrates instance `inputs` in precision `T` to its result, recording every
/// `record_every`-th state when asked (`run --study-instance`): an instance that lacks the
/// steady state it needs is not integrated.
pub fn integrate_instance<T: Real>(
    inputs: &InstanceInputs,
    how: &Integration,
    record_every: Option<u64>,
) -> (InstanceResult, Option<SeriesOutput>) {
    let params = how.params(inputs);
    if how.lacks_steady_state(&params) {
        return (InstanceResult::no_steady_state(&params, how), None);
    }
    let case = how.case(params, record_every);
    let out = integrate_series::<T>(&case, &mut |_| {});
    (InstanceResult::of_series(&case.params, how, &out), Some(out))
}
