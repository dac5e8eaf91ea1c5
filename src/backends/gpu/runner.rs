//! Running study instances and single time series on the GPU: one invocation per instance,
//! parameters, tooth tables and pulses uploaded once per chunk, state and running statistics
//! kept in storage buffers across dispatches, statistics read back at the end of the chunk.
//!
//! Each dispatch advances every instance by at most the steps per dispatch
//! ([`super::budget`]); after the last, every instance must have completed its steps or
//! diverged at the step it reports, or the run fails with [`GpuError::StepGuard`]. On a given
//! adapter and driver the results are bitwise identical for any chunk size, steps per
//! dispatch and repeat run: no statistic reduces across instances, and every step starts from
//! the evaluation of its stored state wherever a dispatch ended. Fatigue (see
//! [`super::fatigue`]) sums cycle counts over a chunk, but as integers, whose sum does not
//! depend on the order of the atomic additions; the spectra of a study are therefore the
//! same for any chunking too, once the chunks' sums are added.

use super::budget::LoopBounds;
use super::context::{read_buffer, wait, DeviceEvents, GpuContext};
use super::error::GpuError;
use super::fatigue::ChunkFatigue;
use super::layout::*;
use super::pack::{empty_accumulator, pack, stat_record, Packed};
use super::shaders::{source, Precision, ENTRY_POINT, FATIGUE_CONSTANT};
use crate::backends::cpu::run::Fate;
use crate::fatigue::flanks::StageTeeth;
use crate::fatigue::record::{FatigueConfig, FatigueRecord, InstanceSpectra};
use crate::model::initial::{initial_state, Start};
use crate::model::observe::{Currents, Observation};
use crate::model::params::Params;
use crate::model::planetary::MAX_PLANETS;
use crate::model::state::State;
use crate::stats::window::{StatRecord, Window as CpuWindow};
use crate::study::inputs::InstanceInputs;
use crate::study::outcome::{instance_params, InstanceFate, InstanceResult, Integration};
use std::sync::Arc;
use wgpu::util::DeviceExt;

/// Instances per chunk unless tuned, at most what the device's limits allow.
pub const DEFAULT_CHUNK: usize = 32_768;

/// Invocations per workgroup (`@workgroup_size` in `shaders/step.wgsl`).
const WORKGROUP: u32 = 64;

/// Dispatches submitted together.
const DISPATCHES_PER_SUBMIT: u64 = 16;

/// Rows of a time series read back together.
const ROWS_PER_BLOCK: u64 = 4096;

/// Passes of the budget probe (`Control::probe_passes`).
const PROBE_PASSES: u32 = 2;

/// How the work is cut: instances per chunk and steps per dispatch (`None`: from the device
/// limits and the loop budget). Steps per dispatch above the budget make lavapipe end a
/// dispatch early, which the step guard reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Tuning {
    pub chunk: Option<usize>,
    pub steps_per_dispatch: Option<u32>,
}

/// A time series integrated on the GPU (`run --backend gpu`), widened to f64.
#[derive(Debug, Clone, PartialEq)]
pub struct SeriesOutput {
    /// Row 0 is the initial state, then every `record_every`-th state up to the end or the
    /// divergence.
    pub rows: Vec<Observation>,
    pub fate: Fate,
    /// The statistics over the window, accumulated up to the end or the divergence.
    pub stats: StatRecord,
    /// Fatigue over steps 1 … n_end when asked for and completed, with the instance's own
    /// spectra.
    pub fatigue: Option<FatigueRecord>,
}

/// What a chunk of study instances gave on the GPU.
#[derive(Debug, Clone, PartialEq)]
pub struct GpuChunk {
    /// One per input, in input order; fatigue records carry no spectra of their own.
    pub results: Vec<InstanceResult>,
    /// With fatigue, the spectra summed over the completed instances of each group of the
    /// chunk the device ran together.
    pub spectra: Vec<PooledSpectra>,
}

/// Spectra summed over `instances` instances.
#[derive(Debug, Clone, PartialEq)]
pub struct PooledSpectra {
    pub instances: u64,
    pub spectra: InstanceSpectra,
}

/// Integrates instances on one device in one precision.
pub struct GpuStudyRunner {
    device: wgpu::Device,
    queue: wgpu::Queue,
    events: Arc<DeviceEvents>,
    precision: Precision,
    /// The `advance` pipeline without fatigue counts (`FATIGUE` false) and with them.
    pipeline: wgpu::ComputePipeline,
    fatigue_pipeline: wgpu::ComputePipeline,
    tuning: Tuning,
}

/// An instance waiting in a group: its index in the inputs, its static mesh force, its packing.
struct Member<R: GpuReal> {
    index: usize,
    static_force: f64,
    packed: Packed<R>,
}

/// The instances of one chunk being gathered, the tooth-table and pulse entries they use, and
/// their stage's teeth (one per group: the fatigue buffers are laid out by them).
struct Group<R: GpuReal> {
    members: Vec<Member<R>>,
    teeth: usize,
    pulses: usize,
    stage: Option<StageTeeth>,
}

impl<R: GpuReal> Default for Group<R> {
    fn default() -> Self {
        Group {
            members: Vec::new(),
            teeth: 0,
            pulses: 0,
            stage: None,
        }
    }
}

/// A chunk's buffers on the device.
struct DeviceChunk {
    states: wgpu::Buffer,
    accumulators: wgpu::Buffer,
    control: wgpu::Buffer,
    rows: wgpu::Buffer,
    fatigue: wgpu::Buffer,
    stacks: wgpu::Buffer,
    flank_damage: wgpu::Buffer,
    histogram: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    count: u32,
    /// Whether the chunk runs the fatigue pipeline.
    counts_fatigue: bool,
}

/// A chunk's fatigue state read back after its last dispatch.
struct FatigueReadback<R: GpuReal> {
    accs: Vec<FatigueAcc<R>>,
    stacks: Vec<u32>,
    flanks: Vec<R>,
    /// The chunk histogram, summed over every read-back.
    histogram: Vec<u64>,
}

/// What running a chunk to the end of its window left on the device.
struct Executed<R: GpuReal> {
    states: Vec<InstanceState<R>>,
    accumulators: Vec<Accumulator<R>>,
    fatigue: Option<FatigueReadback<R>>,
}

impl GpuStudyRunner {
    /// Compiles the shaders in `precision` for the context's device: the `advance` pipeline
    /// without and with the fatigue counts.
    pub fn new(ctx: &GpuContext, precision: Precision, tuning: Tuning) -> Result<GpuStudyRunner, GpuError> {
        if precision == Precision::F64 && !ctx.supports_f64() {
            return Err(GpuError::NoF64(ctx.info.name.clone()));
        }
        let device = ctx.device.clone();
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("drumdrive"),
            source: wgpu::ShaderSource::Wgsl(source(precision).into()),
        });
        let pipeline = |fatigue: bool| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(if fatigue {
                    "drumdrive advance (fatigue)"
                } else {
                    "drumdrive advance"
                }),
                layout: None,
                module: &module,
                entry_point: Some(ENTRY_POINT),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &[(FATIGUE_CONSTANT, if fatigue { 1.0 } else { 0.0 })],
                    ..Default::default()
                },
                cache: None,
            })
        };
        let (fatigue_pipeline, pipeline) = (pipeline(true), pipeline(false));
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Validation(e.to_string()));
        }
        ctx.events.check()?;
        Ok(GpuStudyRunner {
            device,
            queue: ctx.queue.clone(),
            events: Arc::clone(&ctx.events),
            precision,
            pipeline,
            fatigue_pipeline,
            tuning,
        })
    }

    /// The same compiled shaders with another tuning.
    pub fn with_tuning(&self, tuning: Tuning) -> GpuStudyRunner {
        GpuStudyRunner {
            device: self.device.clone(),
            queue: self.queue.clone(),
            events: Arc::clone(&self.events),
            precision: self.precision,
            pipeline: self.pipeline.clone(),
            fatigue_pipeline: self.fatigue_pipeline.clone(),
            tuning,
        }
    }

    /// The pipeline that counts fatigue or the one that does not.
    fn pipeline(&self, fatigue: bool) -> &wgpu::ComputePipeline {
        if fatigue {
            &self.fatigue_pipeline
        } else {
            &self.pipeline
        }
    }

    pub fn precision(&self) -> Precision {
        self.precision
    }

    /// Bytes per instance in the largest of the per-instance buffers (parameters, states,
    /// accumulators) in this runner's precision.
    fn instance_bytes(&self) -> u64 {
        let sizes = match self.precision {
            Precision::F32 => per_instance_sizes::<f32>(),
            Precision::F64 => per_instance_sizes::<f64>(),
        };
        sizes.into_iter().max().expect("three buffers")
    }

    /// The most instances one chunk holds: the tuned or default chunk, cut to what one
    /// binding, one buffer and one dispatch can hold. Tooth tables and pulses may split a
    /// chunk further.
    pub fn max_chunk(&self) -> usize {
        let limits = self.device.limits();
        let per_binding = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size) / self.instance_bytes();
        let dim = limits.max_compute_workgroups_per_dimension as u64;
        let per_dispatch = dim * dim * WORKGROUP as u64;
        let cap = self.tuning.chunk.unwrap_or(DEFAULT_CHUNK) as u64;
        cap.min(per_binding).min(per_dispatch).max(1) as usize
    }

    /// Integrates `inputs` (any instances of a study, in order) as `how` says; results in the
    /// same order. An instance without the loaded steady state it needs gets
    /// [`InstanceFate::NoSteadyState`] without running.
    pub fn run_chunk(&self, inputs: &[InstanceInputs], how: &Integration) -> Result<GpuChunk, GpuError> {
        match self.precision {
            Precision::F32 => self.run_chunk_in::<f32>(inputs, how),
            Precision::F64 => self.run_chunk_in::<f64>(inputs, how),
        }
    }

    fn run_chunk_in<R: GpuReal>(&self, inputs: &[InstanceInputs], how: &Integration) -> Result<GpuChunk, GpuError> {
        let limits = self.device.limits();
        let max_binding = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
        let fits = |entries: usize, item: usize| (entries * item) as u64 <= max_binding;
        let chunk = self.max_chunk();
        let mut out = GpuChunk {
            results: Vec::new(),
            spectra: Vec::new(),
        };
        let mut results: Vec<Option<InstanceResult>> = vec![None; inputs.len()];
        let mut group = Group::default();
        for (k, input) in inputs.iter().enumerate() {
            let params = instance_params(input, how);
            let static_force = params.static_mesh_force();
            let needs_steady = how.start == Start::Loaded || input.design.load.beta != 0.0;
            if needs_steady && params.steady_motor_speed.is_none() {
                results[k] = Some(InstanceResult {
                    fate: InstanceFate::NoSteadyState,
                    stats: None,
                    static_force,
                    dt: how.dt,
                    fatigue: None,
                });
                continue;
            }
            let teeth = tooth_count(&params);
            let pulses = params.load.pulses.len();
            let stage = StageTeeth::new(&params.design.planetary);
            let fatigue_fits = |members: usize| {
                how.fatigue.is_none_or(|c| {
                    ChunkFatigue::instance_bytes::<R>(c, stage)
                        .iter()
                        .all(|&bytes| fits(members, bytes))
                })
            };
            if !group.members.is_empty()
                && (group.members.len() == chunk
                    || (how.fatigue.is_some() && group.stage != Some(stage))
                    || !fits(group.teeth + teeth, size_of::<ToothError<R>>())
                    || !fits(group.pulses + pulses, size_of::<Pulse<R>>())
                    || !fatigue_fits(group.members.len() + 1))
            {
                self.finish_group(inputs, how, &mut group, &mut results, &mut out.spectra)?;
            }
            let initial = initial_state(&params, how.start).expect("steady state checked above");
            let mut packed = pack::<R>(&params, &initial, how.max_compression, group.teeth, group.pulses)?;
            packed.bounds.fatigue_levels = how.fatigue.map_or(0, |c| c.mesh.count() as u64);
            group.teeth += teeth;
            group.pulses += pulses;
            group.stage = Some(stage);
            group.members.push(Member {
                index: k,
                static_force,
                packed,
            });
        }
        if !group.members.is_empty() {
            self.finish_group(inputs, how, &mut group, &mut results, &mut out.spectra)?;
        }
        out.results = results
            .into_iter()
            .map(|r| r.expect("every instance has a result"))
            .collect();
        Ok(out)
    }

    /// Runs the instances of `group` to the end of the window, stores their results (and,
    /// with fatigue, the group's spectra) and empties the group. The device sums the spectra
    /// over the whole group; as on the CPU, only completed instances may count, so a group
    /// in which some instance diverged is run once more without them (their results are
    /// bitwise the same alone, see the module documentation).
    fn finish_group<R: GpuReal>(
        &self,
        inputs: &[InstanceInputs],
        how: &Integration,
        group: &mut Group<R>,
        results: &mut [Option<InstanceResult>],
        spectra: &mut Vec<PooledSpectra>,
    ) -> Result<(), GpuError> {
        let packed: Vec<&Packed<R>> = group.members.iter().map(|m| &m.packed).collect();
        let n_to = to_u32(how.window.n_to, "the window's end")?;
        let stage = group.stage.expect("a group has members");
        let fatigue = how
            .fatigue
            .map(|c| ChunkFatigue::new(c, stage, how.window.n_from, how.window.n_to, how.dt))
            .transpose()?;
        let mut run = self.execute(&packed, &packed, &how.window, fatigue.as_ref())?;
        let mut completed = Vec::new();
        for (k, (m, st)) in group.members.iter().zip(&run.states).enumerate() {
            let fate = fate(st, n_to, inputs[m.index].instance)?;
            if fate == Fate::Completed {
                completed.push(k);
            }
            results[m.index] = Some(InstanceResult {
                fate: match fate {
                    Fate::Completed => InstanceFate::Completed,
                    Fate::Diverged { step } => InstanceFate::Diverged { step },
                },
                stats: (fate == Fate::Completed).then(|| stat_record(&run.accumulators[k], &m.packed.params.reference)),
                static_force: m.static_force,
                dt: how.dt,
                fatigue: None,
            });
        }
        if let (Some(f), false) = (&fatigue, completed.is_empty()) {
            let readback = if completed.len() < packed.len() {
                let survivors: Vec<&Packed<R>> = completed.iter().map(|&k| packed[k]).collect();
                let rerun = self.execute(&packed, &survivors, &how.window, Some(f))?;
                for (&k, st) in completed.iter().zip(&rerun.states) {
                    let instance = inputs[group.members[k].index].instance;
                    if fate(st, n_to, instance)? != Fate::Completed {
                        return Err(GpuError::Validation(format!(
                            "instance {instance} completed in its chunk but not on the rerun without the diverged"
                        )));
                    }
                }
                rerun.fatigue
            } else {
                run.fatigue.take()
            };
            let readback = readback.expect("fatigue was asked for");
            let mut pooled = f.pooled(&readback.histogram);
            let (words, stride) = (f.stack_words_per_instance(), f.flank_stride());
            for (pos, &k) in completed.iter().enumerate() {
                let m = &group.members[k];
                let record = f.finish(
                    inputs[m.index].instance,
                    &readback.accs[pos],
                    &readback.stacks[pos * words..(pos + 1) * words],
                    &readback.flanks[pos * stride..(pos + 1) * stride],
                    &mut pooled,
                )?;
                results[m.index].as_mut().expect("stored above").fatigue = Some(record);
            }
            spectra.push(PooledSpectra {
                instances: completed.len() as u64,
                spectra: pooled,
            });
        }
        *group = Group::default();
        Ok(())
    }

    /// Runs `members` (whose tooth tables and pulses are in those of `tables`) from state 0 to
    /// the end of `window`, with fatigue counts when given, and reads back what they left.
    fn execute<R: GpuReal>(
        &self,
        tables: &[&Packed<R>],
        members: &[&Packed<R>],
        window: &CpuWindow,
        fatigue: Option<&ChunkFatigue>,
    ) -> Result<Executed<R>, GpuError> {
        let n_to = to_u32(window.n_to, "the window's end")?;
        let chunk = self.upload(tables, members, 0, fatigue)?;
        let steps = self.steps_per_dispatch(members);
        let control = control(&chunk, window, steps, n_to, 0, 0, 0)?;
        let mut histogram = fatigue.map(|f| vec![0u64; f.histogram_len()]);
        self.advance_counting(
            &chunk,
            &control,
            dispatches(0, n_to, steps),
            fatigue,
            histogram.as_mut(),
        )?;
        let fatigue = match (fatigue, histogram) {
            (Some(f), Some(histogram)) => Some(FatigueReadback {
                accs: self.read(&chunk.fatigue)?,
                stacks: self.read(&chunk.stacks)?,
                flanks: if f.flank_stride() > 0 {
                    self.read(&chunk.flank_damage)?
                } else {
                    Vec::new()
                },
                histogram,
            }),
            _ => None,
        };
        Ok(Executed {
            states: self.read(&chunk.states)?,
            accumulators: self.read(&chunk.accumulators)?,
            fatigue,
        })
    }

    /// Runs `dispatches` dispatches as [`Self::advance`] does; with fatigue, in blocks short
    /// enough that no u32 histogram cell can pass 2³² (see
    /// [`ChunkFatigue::cell_growth_per_dispatch`]), the histogram added into `totals` and
    /// cleared after each.
    fn advance_counting(
        &self,
        chunk: &DeviceChunk,
        control: &Control,
        dispatches: u64,
        fatigue: Option<&ChunkFatigue>,
        totals: Option<&mut Vec<u64>>,
    ) -> Result<(), GpuError> {
        let (Some(f), Some(totals)) = (fatigue, totals) else {
            return self.advance(chunk, control, dispatches);
        };
        let growth = f.cell_growth_per_dispatch(control.steps_per_dispatch) * u64::from(chunk.count);
        let per_block = u64::from(u32::MAX) / growth;
        if per_block == 0 {
            return Err(GpuError::OutOfRange(format!(
                "a chunk of {} instances at {} steps per dispatch (its u32 histogram cells could overflow in one \
                 dispatch; use smaller chunks)",
                chunk.count, control.steps_per_dispatch
            )));
        }
        let mut left = dispatches;
        while left > 0 {
            let block = left.min(per_block);
            self.advance(chunk, control, block)?;
            let counts: Vec<u32> = self.read(&chunk.histogram)?;
            for (t, c) in totals.iter_mut().zip(counts) {
                *t += u64::from(c);
            }
            let mut encoder = self.device.create_command_encoder(&Default::default());
            encoder.clear_buffer(&chunk.histogram, 0, None);
            let index = self.queue.submit([encoder.finish()]);
            self.wait(Some(index))?;
            left -= block;
        }
        Ok(())
    }

    /// The tuned steps per dispatch, or the most the loop budget allows for `packed`.
    fn steps_per_dispatch<R: GpuReal>(&self, packed: &[&Packed<R>]) -> u32 {
        let bounds = packed.iter().fold(LoopBounds::default(), |b, p| b.max(p.bounds));
        self.tuning
            .steps_per_dispatch
            .unwrap_or_else(|| bounds.steps_per_dispatch())
    }

    /// Integrates one instance for `steps` steps from `initial`, recording row 0 and every
    /// `record_every`-th state (0: none), with the statistics over `window` and, when
    /// `fatigue` is given, fatigue over steps 1 … `steps` (`run`); a compression beyond
    /// `max_compression` (m) or a non-finite state ends it as diverged (`run_case`).
    #[allow(clippy::too_many_arguments)]
    pub fn run_series(
        &self,
        params: &Params<f64>,
        initial: &State<f64>,
        steps: u64,
        record_every: u64,
        window: CpuWindow,
        max_compression: f64,
        fatigue: Option<&FatigueConfig>,
    ) -> Result<SeriesOutput, GpuError> {
        let f = fatigue
            .map(|c| {
                ChunkFatigue::new(
                    *c,
                    StageTeeth::new(&params.design.planetary),
                    1,
                    steps as i64,
                    params.dt,
                )
            })
            .transpose()?;
        match self.precision {
            Precision::F32 => {
                self.run_series_in::<f32>(params, initial, steps, record_every, window, max_compression, f)
            }
            Precision::F64 => {
                self.run_series_in::<f64>(params, initial, steps, record_every, window, max_compression, f)
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn run_series_in<R: GpuReal>(
        &self,
        params: &Params<f64>,
        initial: &State<f64>,
        steps: u64,
        record_every: u64,
        window: CpuWindow,
        max_compression: f64,
        fatigue: Option<ChunkFatigue>,
    ) -> Result<SeriesOutput, GpuError> {
        let mut packed = pack::<R>(params, initial, max_compression, 0, 0)?;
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
        let mut rows = Vec::new();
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
                    rows.push(observation(params, row, (row_base + r as u32) as u64 * record_every));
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
            (Some(f), Some(histogram), Fate::Completed) => {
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
            rows,
            fate,
            stats: stat_record(&accumulator, &packed.params.reference),
            fatigue,
        })
    }

    /// Uploads `members` (their tooth tables and pulses among those of `tables`, in order;
    /// with room for `row_count` rows and, when given, the fatigue buffers) and binds them.
    fn upload<R: GpuReal>(
        &self,
        tables: &[&Packed<R>],
        members: &[&Packed<R>],
        row_count: u32,
        fatigue: Option<&ChunkFatigue>,
    ) -> Result<DeviceChunk, GpuError> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let params: Vec<InstanceParams<R>> = members.iter().map(|p| p.params).collect();
        let mut teeth: Vec<ToothError<R>> = tables.iter().flat_map(|p| p.teeth.iter().copied()).collect();
        let mut pulses: Vec<Pulse<R>> = tables.iter().flat_map(|p| p.pulses.iter().copied()).collect();
        // A binding may not be empty.
        if teeth.is_empty() {
            teeth.push(ToothError::default());
        }
        if pulses.is_empty() {
            pulses.push(Pulse::default());
        }
        let states: Vec<InstanceState<R>> = members.iter().map(|p| p.state).collect();
        let accumulators = vec![empty_accumulator::<R>(); members.len()];
        let rows = vec![ObservationRow::<R>::default(); row_count.max(1) as usize];
        let n = members.len();
        // A chunk without fatigue runs the pipeline that does not read the control.
        let fatigue_control = fatigue.map_or_else(FatigueControl::default, ChunkFatigue::control);
        let accs = vec![FatigueAcc::<R>::default(); if fatigue.is_some() { n } else { 1 }];
        let non_empty = |len: usize| len.max(1);
        let stacks = vec![0u32; non_empty(fatigue.map_or(0, |f| n * f.stack_words_per_instance()))];
        let mut flanks = fatigue.map_or_else(Vec::new, |f| f.initial_flanks::<R>(n));
        let mut cell_damage = fatigue.map_or_else(Vec::new, ChunkFatigue::cell_damage::<R>);
        flanks.resize(non_empty(flanks.len()), R::zero());
        cell_damage.resize(non_empty(cell_damage.len()), R::zero());
        let histogram = vec![0u32; non_empty(fatigue.map_or(0, ChunkFatigue::histogram_len))];
        let storage = wgpu::BufferUsages::STORAGE;
        let read_back = storage | wgpu::BufferUsages::COPY_SRC;
        let uniform = wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST;
        let params = self.buffer("params", bytemuck::cast_slice(&params), storage);
        let teeth = self.buffer("teeth", bytemuck::cast_slice(&teeth), storage);
        let pulses = self.buffer("pulses", bytemuck::cast_slice(&pulses), storage);
        let states = self.buffer("states", bytemuck::cast_slice(&states), read_back);
        let accumulators = self.buffer("accumulators", bytemuck::cast_slice(&accumulators), read_back);
        let control = self.buffer("control", bytemuck::bytes_of(&Control::default()), uniform);
        let rows = self.buffer("rows", bytemuck::cast_slice(&rows), read_back);
        let fatigue_control = self.buffer("fatigue control", bytemuck::bytes_of(&fatigue_control), uniform);
        let stacks = self.buffer("stacks", bytemuck::cast_slice(&stacks), read_back);
        let accs = self.buffer("fatigue", bytemuck::cast_slice(&accs), read_back);
        let flanks = self.buffer("flank damage", bytemuck::cast_slice(&flanks), read_back);
        let histogram = self.buffer(
            "histogram",
            bytemuck::cast_slice(&histogram),
            read_back | wgpu::BufferUsages::COPY_DST,
        );
        let cell_damage = self.buffer("cell damage", bytemuck::cast_slice(&cell_damage), storage);
        // In binding order (`shaders/*.wgsl`).
        let buffers = [
            &params,
            &teeth,
            &pulses,
            &states,
            &accumulators,
            &control,
            &rows,
            &fatigue_control,
            &stacks,
            &accs,
            &flanks,
            &histogram,
            &cell_damage,
        ];
        let entries: Vec<wgpu::BindGroupEntry> = buffers
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: b.as_entire_binding(),
            })
            .collect();
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("drumdrive chunk"),
            layout: &self.pipeline(fatigue.is_some()).get_bind_group_layout(0),
            entries: &entries,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::OutOfMemory(e.to_string()));
        }
        self.events.check()?;
        Ok(DeviceChunk {
            states,
            accumulators,
            control,
            rows,
            fatigue: accs,
            stacks,
            flank_damage: flanks,
            histogram,
            bind_group,
            count: to_u32(members.len(), "the chunk size")?,
            counts_fatigue: fatigue.is_some(),
        })
    }

    fn buffer(&self, label: &str, contents: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents,
            usage,
        })
    }

    /// Writes `control` and runs `dispatches` dispatches of every instance of `chunk`, each
    /// in its own compute pass, a few per submission, waiting for all.
    fn advance(&self, chunk: &DeviceChunk, control: &Control, dispatches: u64) -> Result<(), GpuError> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        self.queue.write_buffer(&chunk.control, 0, bytemuck::bytes_of(control));
        let groups = chunk.count.div_ceil(WORKGROUP);
        let x = groups.min(self.device.limits().max_compute_workgroups_per_dimension);
        let y = groups.div_ceil(x);
        let mut left = dispatches;
        let mut in_flight = None;
        while left > 0 {
            let batch = left.min(DISPATCHES_PER_SUBMIT);
            let mut encoder = self.device.create_command_encoder(&Default::default());
            for _ in 0..batch {
                let mut pass = encoder.begin_compute_pass(&Default::default());
                pass.set_pipeline(self.pipeline(chunk.counts_fatigue));
                pass.set_bind_group(0, &chunk.bind_group, &[]);
                pass.dispatch_workgroups(x, y, 1);
            }
            let index = self.queue.submit([encoder.finish()]);
            // Keep at most two submissions queued.
            if let Some(previous) = in_flight.replace(index) {
                self.wait(Some(previous))?;
            }
            left -= batch;
        }
        self.wait(in_flight)?;
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Validation(e.to_string()));
        }
        self.events.check()
    }

    /// Waits for submission `index` (all work when `None`).
    fn wait(&self, index: Option<wgpu::SubmissionIndex>) -> Result<(), GpuError> {
        wait(&self.device, &self.events, index)
    }

    /// The contents of `buffer` as `T`s.
    fn read<T: bytemuck::Pod>(&self, buffer: &wgpu::Buffer) -> Result<Vec<T>, GpuError> {
        read_buffer(&self.device, &self.queue, &self.events, buffer)
    }
}

/// Dispatches that take every instance from state `n` to `n_stop`, at least one (the first
/// dispatch also records state 0).
fn dispatches(n: u32, n_stop: u32, steps_per_dispatch: u32) -> u64 {
    (n_stop - n).div_ceil(steps_per_dispatch).max(1) as u64
}

/// Entries of an instance's tooth tables (`InstanceParams::teeth_base`).
fn tooth_count(p: &Params<f64>) -> usize {
    let t = &p.teeth;
    t.sun.len() + t.ring.len() + t.planet_sun.iter().chain(&t.planet_ring).map(Vec::len).sum::<usize>()
}

/// Bytes per instance of the three per-instance buffers.
fn per_instance_sizes<R: GpuReal>() -> [u64; 3] {
    [
        size_of::<InstanceParams<R>>() as u64,
        size_of::<InstanceState<R>>() as u64,
        size_of::<Accumulator<R>>() as u64,
    ]
}

fn to_u32<T: TryInto<u32> + Copy + std::fmt::Display>(v: T, what: &str) -> Result<u32, GpuError> {
    v.try_into().map_err(|_| GpuError::OutOfRange(format!("{what} ({v})")))
}

/// The uniform of a block of dispatches.
fn control(
    chunk: &DeviceChunk,
    w: &CpuWindow,
    steps_per_dispatch: u32,
    n_stop: u32,
    record_every: u32,
    row_base: u32,
    row_count: u32,
) -> Result<Control, GpuError> {
    Ok(Control {
        window: Window {
            n_pre: to_u32(w.n_pre, "the window")?,
            n_from: to_u32(w.n_from, "the window")?,
            n_to: to_u32(w.n_to, "the window")?,
            pad: 0,
        },
        count: chunk.count,
        steps_per_dispatch,
        n_stop,
        record_every,
        row_base,
        row_count,
        probe_passes: PROBE_PASSES,
        pad: 0,
    })
}

/// How instance `instance` (study index, for the error) ended, from its state after the last
/// dispatch; the step guard: it completed all `n_to` steps or diverged at the step it reports.
fn fate<R: GpuReal>(st: &InstanceState<R>, n_to: u32, instance: u64) -> Result<Fate, GpuError> {
    match st.status {
        DIVERGED if st.n <= n_to => Ok(Fate::Diverged { step: st.n as i64 }),
        RUNNING if st.n == n_to => Ok(Fate::Completed),
        SHORT => Err(GpuError::StepGuard {
            instance,
            dispatch: st.dispatches - 1,
            completed: st.short_completed,
            expected: st.short_expected,
        }),
        _ => Err(GpuError::StepGuard {
            instance,
            dispatch: st.dispatches,
            completed: st.n,
            expected: n_to,
        }),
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
            a: d * theta.cos() - q * theta.sin(),
            d,
            q,
            amp: d.hypot(q),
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
