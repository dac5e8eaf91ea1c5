//! A chunk's buffers on the device: uploading the packed instances, running blocks of
//! dispatches (with the fatigue histogram drained before any u32 cell can overflow), and
//! reading results back.

use super::context::{read_buffer, wait};
use super::error::GpuError;
use super::fatigue::ChunkFatigue;
use super::layout::*;
use super::pack::{empty_accumulator, Packed};
use super::runner::{to_u32, GpuStudyRunner};
use super::shaders::BINDINGS;
use crate::stats::window::Window as CpuWindow;
use wgpu::util::DeviceExt;

/// Dispatches submitted together.
const DISPATCHES_PER_SUBMIT: u64 = 16;

/// Passes of the budget probe (`Control::probe_passes`).
const PROBE_PASSES: u32 = 2;

/// A chunk's buffers on the device.
pub(super) struct DeviceChunk {
    pub(super) states: wgpu::Buffer,
    pub(super) accumulators: wgpu::Buffer,
    pub(super) control: wgpu::Buffer,
    pub(super) rows: wgpu::Buffer,
    pub(super) fatigue: wgpu::Buffer,
    pub(super) stacks: wgpu::Buffer,
    pub(super) flank_damage: wgpu::Buffer,
    pub(super) histogram: wgpu::Buffer,
    pub(super) bind_group: wgpu::BindGroup,
    pub(super) count: u32,
    /// Whether the chunk runs the fatigue pipeline.
    pub(super) counts_fatigue: bool,
}

impl GpuStudyRunner {
    /// Uploads `members` (their tooth tables and pulses among those of `tables`, in order;
    /// with room for `row_count` rows and, when given, the fatigue buffers) and binds them.
    pub(super) fn upload<R: GpuReal>(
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
        let crests = vec![Crest::<R>::default(); members.len()];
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
        let crests = self.buffer("crests", bytemuck::cast_slice(&crests), storage);
        // In the order of `BINDINGS` (the WGSL globals of `shaders/backends/run.wgsl` and the
        // files before it), one each.
        let bound: [&wgpu::Buffer; BINDINGS.len()] = [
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
            &crests,
        ];
        let entries: Vec<wgpu::BindGroupEntry> = BINDINGS
            .iter()
            .zip(bound)
            .map(|(&(binding, _), b)| wgpu::BindGroupEntry {
                binding,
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
    pub(super) fn advance(&self, chunk: &DeviceChunk, control: &Control, dispatches: u64) -> Result<(), GpuError> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        self.queue.write_buffer(&chunk.control, 0, bytemuck::bytes_of(control));
        let groups = chunk.count.div_ceil(WORKGROUP_SIZE);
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

    /// Runs `dispatches` dispatches as [`Self::advance`] does; with fatigue, in blocks short
    /// enough that no u32 histogram cell can pass 2³² (see
    /// [`ChunkFatigue::cell_growth_per_dispatch`]), the histogram added into `totals` and
    /// cleared after each.
    pub(super) fn advance_counting(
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

    /// Waits for submission `index` (all work when `None`).
    fn wait(&self, index: Option<wgpu::SubmissionIndex>) -> Result<(), GpuError> {
        wait(&self.device, &self.events, index)
    }

    /// The contents of `buffer` as `T`s.
    pub(super) fn read<T: bytemuck::Pod>(&self, buffer: &wgpu::Buffer) -> Result<Vec<T>, GpuError> {
        read_buffer(&self.device, &self.queue, &self.events, buffer)
    }
}

/// Dispatches that take every instance from state `n` to `n_stop`, at least one (the first
/// dispatch also records state 0).
pub(super) fn dispatches(n: u32, n_stop: u32, steps_per_dispatch: u32) -> u64 {
    (n_stop - n).div_ceil(steps_per_dispatch).max(1) as u64
}

/// Bytes per instance of the four per-instance buffers.
pub(super) fn per_instance_sizes<R: GpuReal>() -> [u64; 4] {
    [
        size_of::<InstanceParams<R>>() as u64,
        size_of::<InstanceState<R>>() as u64,
        size_of::<Accumulator<R>>() as u64,
        size_of::<Crest<R>>() as u64,
    ]
}

/// The uniform of a block of dispatches.
pub(super) fn control(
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
