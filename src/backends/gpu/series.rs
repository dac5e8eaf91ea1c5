//! A single time series on the GPU (`run --backend gpu`): one invocation, rows recorded in
//! blocks read back between dispatches, widened to f64.

use super::buffers::{control, dispatches};
use super::error::GpuError;
use super::fatigue::ChunkFatigue;
use super::layout::*;
use super::pack::{pack, stat_record};
use super::runner::{fate, to_u32, GpuStudyRunner};
use crate::fatigue::flanks::StageTeeth;
use crate::integration::{Precision, SeriesCase, SeriesOutput};
use crate::model::observe::{Currents, Observation};
use crate::model::params::Params;
use crate::model::planetary::MAX_PLANETS;
use crate::output::timeseries::TimeSeries;

/// Rows of a time series read back together.
const ROWS_PER_BLOCK: u64 = 4096;

impl GpuStudyRunner {
    /// Integrates `case` (the GPU twin of the CPU's `run::integrate_series`): row 0 and
    /// every `record_every`-th state, the statistics over its window and, when asked, fatigue
    /// over its fatigue window; a compression beyond the bound or a non-finite state ends it
    /// as diverged.
    pub fn run_series(&self, case: &SeriesCase) -> Result<SeriesOutput, GpuError> {
        let f = case
            .fatigue
            .map(|(c, w)| ChunkFatigue::new(c, StageTeeth::new(&case.params.design.planetary), w, case.params.dt))
            .transpose()?;
        match self.precision {
            Precision::F32 => self.run_series_in::<f32>(case, f),
            Precision::F64 => self.run_series_in::<f64>(case, f),
        }
    }

    fn run_series_in<R: GpuReal>(
        &self,
        case: &SeriesCase,
        fatigue: Option<ChunkFatigue>,
    ) -> Result<SeriesOutput, GpuError> {
        let (params, steps, window) = (&case.params, case.steps, case.window);
        let record_every = case.record_every.unwrap_or(0);
        let mut packed = pack::<R>(params, &case.initial, case.max_compression, 0, 0)?;
        packed.bounds.fatigue_levels = fatigue.map_or(0, |f| f.levels() as u64);
        let last = to_u32(steps, "the step count")?;
        let every = to_u32(record_every, "the recording interval")?;
        let block_rows = if every == 0 {
            0
        } else {
            (steps / record_every + 1).min(ROWS_PER_BLOCK) as u32
        };
        let chunk = self.upload(&[&packed], &[&packed], block_rows, fatigue.as_ref())?;
        let steps_per_dispatch = self.steps_per_dispatch(&[&packed]);
        let mut histogram = fatigue.map(|f| vec![0u64; f.histogram_len()]);
        let mut series = TimeSeries::new(params.planets, params.motor.has_currents);
        let (mut n, mut row_base) = (0u32, 0u32);
        let state = loop {
            let n_stop = if every == 0 {
                last
            } else {
                last.min((row_base + block_rows - 1).saturating_mul(every))
            };
            let control = control(&chunk, &window, steps_per_dispatch, n_stop, every, row_base, block_rows)?;
            let count = dispatches(n, n_stop, steps_per_dispatch);
            self.advance_counting(&chunk, &control, count, fatigue.as_ref(), histogram.as_mut())?;
            let state: InstanceState<R> = self.read(&chunk.states)?[0];
            // The last state recorded: a divergence's own state is not.
            let recorded = if state.status == DIVERGED {
                state.n.checked_sub(1)
            } else {
                Some(state.n)
            };
            if let (Some(recorded), true) = (recorded, every > 0) {
                let count = (recorded / every + 1).saturating_sub(row_base).min(block_rows);
                let block: Vec<ObservationRow<R>> = self.read(&chunk.rows)?;
                for (r, row) in block[..count as usize].iter().enumerate() {
                    series.push(&observation(params, row, (row_base + r as u32) as u64 * record_every));
                }
            }
            n = n_stop;
            row_base += block_rows;
            if state.status != RUNNING || n == last {
                break state;
            }
        };
        let fate = fate(&state, last, 0)?;
        let accumulator: Accumulator<R> = self.read(&chunk.accumulators)?[0];
        let fatigue = match (fatigue, histogram, fate) {
            (Some(f), Some(histogram), fate) if fate.has_statistics() => {
                let acc: FatigueAcc<R> = self.read(&chunk.fatigue)?[0];
                let stacks: Vec<u32> = self.read(&chunk.stacks)?;
                let flanks: Vec<R> = if f.flank_stride() > 0 {
                    self.read(&chunk.flank_damage)?
                } else {
                    Vec::new()
                };
                let mut own = f.pooled(&histogram);
                let mut record = f.finish(0, &acc, &stacks, &flanks, &mut own)?;
                record.spectra = Some(own);
                Some(record)
            }
            _ => None,
        };
        Ok(SeriesOutput {
            series,
            fate,
            stats: stat_record(&accumulator, &packed.params.reference, state.limited_steps),
            fatigue,
            reason: None,
        })
    }
}

/// A recorded row at state index `n`, widened to f64, with the phase current at `t = n·dt`
/// (MODEL.md §9).
fn observation<R: GpuReal>(p: &Params<f64>, row: &ObservationRow<R>, n: u64) -> Observation {
    let t = n as f64 * p.dt;
    let (d, q) = (row.isd.f64(), row.isq.f64());
    let currents = p.motor.has_currents.then(|| {
        let theta = p.motor.circuit.omega_e * t;
        Currents {
            a: Some(d * libm::cos(theta) - q * libm::sin(theta)),
            d,
            q,
            amp: libm::hypot(d, q),
        }
    });
    let forces = |f: &[R; MAX_PLANETS]| f.map(|v| v.f64());
    Observation {
        t,
        motor_speed: row.motor_speed.f64(),
        drum_speed: row.drum_speed.f64(),
        motor_torque: row.motor_torque.f64(),
        drum_load: row.drum_load.f64(),
        sun_torque: row.sun_torque.f64(),
        carrier_torque: row.carrier_torque.f64(),
        sp: forces(&row.sp),
        pr: forces(&row.pr),
        currents,
        slip: row.slip.f64(),
    }
}
