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
use crate::model::state::{State, MAX_DIM};
use crate::output::timeseries::TimeSeries;
use crate::stats::window::InstanceStats;

/// Integrates `case` in precision `T`; `progress` is called with the steps done so far every
/// few thousand steps. The integration ends early, with the states up to there recorded, at
/// a divergence ([`diverges`], or a non-finite state), at a stall inside the window (the
/// stall state is the last one recorded, issue 10 item 6) or when a table motor leaves its
/// table (MODEL.md §9); the caller decides what each fate means for its outputs.
pub fn integrate_series<T: Real>(case: &SeriesCase, progress: &mut dyn FnMut(u64)) -> SeriesOutput {
    let p: Params<T> = case.params.cast();
    let mut run = Run::new(case, &p);
    for k in 0..=case.steps {
        let stepped = if k > 0 { run.step() } else { Ok(()) };
        match stepped.and_then(|()| run.record(k)) {
            Ok(()) if k % 4096 == 0 => progress(k),
            Ok(()) => {}
            Err(stop) => {
                // A stall is recorded before it ends the run, so its progress is reported.
                if matches!(stop.fate, Fate::Stalled { .. }) {
                    if k % 4096 == 0 {
                        progress(k);
                    }
                    progress(case.steps);
                }
                return run.end(stop);
            }
        }
    }
    progress(case.steps);
    run.end(Stop::COMPLETED)
}

/// Why an instance's integration ends: its fate, the table excursion's message, and whether
/// its fatigue results count (completed and stalled instances).
pub(super) struct Stop {
    fate: Fate,
    reason: Option<String>,
    fatigue: bool,
}

impl Stop {
    pub(super) const COMPLETED: Stop = Stop {
        fate: Fate::Completed,
        reason: None,
        fatigue: true,
    };
}

/// What a step's result means for the run: where the integrator stopped, how it ends.
fn stop_of(result: Result<(), RunError>) -> Result<(), Stop> {
    match result {
        Ok(()) => Ok(()),
        Err(RunError::NonFinite { step, .. }) => Err(Stop {
            fate: Fate::Diverged { step },
            reason: None,
            fatigue: false,
        }),
        Err(e @ RunError::OutsideTable { step, .. }) => Err(Stop {
            fate: Fate::OutsideTable { step },
            reason: Some(e.to_string()),
            fatigue: false,
        }),
    }
}

/// One case being integrated: its integrator and what observes each step (statistics, crest
/// search, fatigue, the time series). The scalar loop of [`integrate_series`] and the lane
/// driver (`super::lanes`) step it the same way: a step, then [`Run::record`].
pub(super) struct Run<'a, T: Real> {
    case: &'a SeriesCase,
    pub(super) it: Integrator<'a, T>,
    series: TimeSeries,
    stats: InstanceStats,
    crests: Crests<T>,
    fatigue: Option<InstanceFatigue>,
}

impl<'a, T: Real> Run<'a, T> {
    /// `case` at its initial state, integrated with parameters `p` (the case's, in `T`).
    pub(super) fn new(case: &'a SeriesCase, p: &'a Params<T>) -> Self {
        Run {
            case,
            it: Integrator::new(p, case.initial.cast()),
            series: TimeSeries::new(p.planets, p.motor.has_currents),
            stats: InstanceStats::new(case.window, p.planets, p.motor.sk),
            crests: Crests::default(),
            fatigue: case
                .fatigue
                .map(|(config, w)| InstanceFatigue::new(&config, &p.design.planetary, w)),
        }
    }

    /// Advances one step in the scalar code.
    pub(super) fn step(&mut self) -> Result<(), Stop> {
        let (crests, stats) = (&mut self.crests, &mut self.stats);
        let p = self.it.params();
        let result = self.it.step(&mut |piece| crests.offer(p, piece, stats));
        stop_of(result)
    }

    /// Advances one step by the common step the lane driver computed and wrote to the
    /// integrator's next evaluation (`Integrator::accept`).
    pub(super) fn accept(&mut self, y1: &[T; MAX_DIM], end: State<T>) -> Result<(), Stop> {
        let (crests, stats) = (&mut self.crests, &mut self.stats);
        let p = self.it.params();
        let result = self.it.accept(y1, end, &mut |piece| crests.offer(p, piece, stats));
        stop_of(result)
    }

    /// Observes state `k` (the current one): the divergence bound, the statistics, fatigue and
    /// the row; a stall inside the window ends the integration.
    pub(super) fn record(&mut self, k: u64) -> Result<(), Stop> {
        let p = self.it.params();
        let planets = p.planets;
        let backlash = self.case.params.design.planetary.backlash;
        self.stats.limited_steps = self.it.limited_steps();
        let e = self.it.eval();
        let meshes = e.sp[..planets].iter().chain(&e.pr[..planets]);
        if meshes
            .map(|m| m.compression.f64())
            .any(|d| diverges(d, backlash, self.case.max_compression))
        {
            return Err(Stop {
                fate: Fate::Diverged { step: k as i64 },
                reason: None,
                fatigue: false,
            });
        }
        let row = self.case.record_every.is_some_and(|r| k.is_multiple_of(r));
        let o = observe(p, e, self.it.time(), row);
        self.stats.record(k as i64, &o, &e.sp[..planets], &e.pr[..planets]);
        if let Some(f) = self.fatigue.as_mut() {
            f.record(k as i64, &o, &e.sp[..planets], &e.pr[..planets]);
        }
        if row {
            self.series.push(&o);
        }
        match self.stats.stall_step {
            Some(step) => Err(Stop {
                fate: Fate::Stalled { step },
                reason: None,
                fatigue: true,
            }),
            None => Ok(()),
        }
    }

    /// The case's output at `stop`; the run is left empty.
    pub(super) fn end(&mut self, stop: Stop) -> SeriesOutput {
        let p = self.it.params();
        let fatigue = self.fatigue.take().filter(|_| stop.fatigue);
        SeriesOutput {
            fate: stop.fate,
            series: std::mem::replace(&mut self.series, TimeSeries::new(p.planets, p.motor.has_currents)),
            stats: self.stats.finish(),
            fatigue: fatigue.map(|f| f.finish(p.dt)),
            reason: stop.reason,
        }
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

/// Integrates the instances `inputs` to their results, `width` cases at a time in lanes
/// ([`super::lanes::integrate_cases`]): the same results as [`integrate_instance`] of each.
pub fn integrate_instances(inputs: &[InstanceInputs], how: &Integration, width: usize) -> Vec<InstanceResult> {
    let params: Vec<Params<f64>> = inputs.iter().map(|x| how.params(x)).collect();
    let lacking: Vec<bool> = params.iter().map(|p| how.lacks_steady_state(p)).collect();
    let mut results: Vec<Option<InstanceResult>> = params
        .iter()
        .zip(&lacking)
        .map(|(p, &lacks)| lacks.then(|| InstanceResult::no_steady_state(p, how)))
        .collect();
    let cases: Vec<SeriesCase> = params
        .into_iter()
        .zip(&lacking)
        .filter(|(_, &lacks)| !lacks)
        .map(|(p, _)| how.case(p, None))
        .collect();
    let (outputs, _) = super::lanes::integrate_cases(&cases, width);
    let mut done = cases.iter().zip(&outputs);
    for r in results.iter_mut().filter(|r| r.is_none()) {
        let (case, out) = done.next().expect("one output per case");
        *r = Some(InstanceResult::of_series(&case.params, how, out));
    }
    results.into_iter().flatten().collect()
}
