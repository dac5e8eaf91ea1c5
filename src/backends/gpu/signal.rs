//! Rainflow counting of stored f32 signals on the GPU with the test kernel
//! `shaders/tests/rainflow_signal.wgsl`: the same quantiser and counter as the fatigue counts
//! of a study, fed with given samples instead of integrated ones, so that a test can hold the
//! WGSL twin to the CPU one sample for sample (issue: fatigue spectra, item 6).

use super::context::{read_buffer, GpuContext};
use super::error::GpuError;
use super::fatigue::{cells, gpu_levels, residue_points, stack_words};
use super::layout::{SignalControl, WORKGROUP_SIZE};
use super::shaders::{signal_source, SIGNAL_BINDINGS, SIGNAL_ENTRY_POINT};
use crate::fatigue::histogram::CycleHistogram;
use crate::fatigue::levels::Levels as CpuLevels;
use crate::fatigue::rainflow::{Rainflow, SignalCycles};
use wgpu::util::DeviceExt;

/// One signal counted on the GPU: the level of every sample, and its cycles with the residue
/// counted as half cycles.
#[derive(Debug, Clone, PartialEq)]
pub struct CountedSignal {
    pub sample_levels: Vec<u32>,
    pub cycles: SignalCycles,
}

/// Counts each of `signals` (all of one length) on `levels`, `per_dispatch` samples per
/// dispatch, the residue carried from one dispatch to the next.
pub fn count_signals(
    ctx: &GpuContext,
    levels: &CpuLevels,
    signals: &[Vec<f32>],
    per_dispatch: u32,
) -> Result<Vec<CountedSignal>, GpuError> {
    let (device, queue) = (&ctx.device, &ctx.queue);
    let length = signals.first().map_or(0, Vec::len);
    assert!(signals.iter().all(|s| s.len() == length), "signals of one length");
    let (stack_words, cells) = (stack_words(levels.count()), cells(levels.count()));
    let n = signals.len();
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("drumdrive rainflow_signal"),
        source: wgpu::ShaderSource::Wgsl(signal_source().into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("drumdrive count_signal"),
        layout: None,
        module: &module,
        entry_point: Some(SIGNAL_ENTRY_POINT),
        compilation_options: Default::default(),
        cache: None,
    });
    let storage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC;
    let buffer = |label: &str, contents: &[u8], usage| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents,
            usage,
        })
    };
    let flat: Vec<f32> = signals.concat();
    let samples = buffer("samples", bytemuck::cast_slice(&flat), storage);
    let sample_levels = buffer(
        "sample levels",
        bytemuck::cast_slice(&vec![0u32; flat.len().max(1)]),
        storage,
    );
    let state = buffer(
        "signal state",
        bytemuck::cast_slice(&vec![[0u32; 2]; n.max(1)]),
        storage,
    );
    let uniform = wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST;
    let control = buffer("signal control", bytemuck::bytes_of(&SignalControl::default()), uniform);
    let stacks = buffer("stacks", bytemuck::cast_slice(&vec![0u32; n * stack_words]), storage);
    let histogram = buffer("histogram", bytemuck::cast_slice(&vec![0u32; n * cells]), storage);
    let cell_damage = buffer(
        "cell damage",
        bytemuck::cast_slice(&[0f32]),
        wgpu::BufferUsages::STORAGE,
    );
    // In the order of `SIGNAL_BINDINGS`, one each.
    let bound: [&wgpu::Buffer; SIGNAL_BINDINGS.len()] = [
        &samples,
        &sample_levels,
        &state,
        &control,
        &stacks,
        &histogram,
        &cell_damage,
    ];
    let entries: Vec<wgpu::BindGroupEntry> = SIGNAL_BINDINGS
        .iter()
        .zip(bound)
        .map(|(&(binding, _), b)| wgpu::BindGroupEntry {
            binding,
            resource: b.as_entire_binding(),
        })
        .collect();
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("drumdrive signals"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries,
    });
    let mut first = 0;
    while first < length {
        let c = SignalControl {
            levels: gpu_levels(levels),
            signals: n as u32,
            length: length as u32,
            first: first as u32,
            count: per_dispatch,
            stack_words: stack_words as u32,
            cells: cells as u32,
            pad0: 0,
            pad1: 0,
        };
        queue.write_buffer(&control, 0, bytemuck::bytes_of(&c));
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.dispatch_workgroups((n as u32).div_ceil(WORKGROUP_SIZE), 1, 1);
        }
        queue.submit([encoder.finish()]);
        first += per_dispatch as usize;
    }
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(GpuError::Validation(e.to_string()));
    }
    let read = |b| read_buffer::<u32>(device, queue, &ctx.events, b);
    let (levels_back, state, stacks, histogram) =
        (read(&sample_levels)?, read(&state)?, read(&stacks)?, read(&histogram)?);
    (0..n)
        .map(|s| {
            let points = residue_points(&stacks[s * stack_words..(s + 1) * stack_words], state[2 * s]);
            let residue = Rainflow::from_residue(&points).map_err(|e| GpuError::Residue {
                instance: 0,
                signal: format!("test signal {s}"),
                message: e.to_string(),
            })?;
            let halves = histogram[s * cells..(s + 1) * cells]
                .iter()
                .map(|&h| u64::from(h))
                .collect();
            let mut hist = CycleHistogram::from_halves(levels.count(), halves);
            residue.finish(&mut hist);
            Ok(CountedSignal {
                sample_levels: levels_back[s * length..(s + 1) * length].to_vec(),
                cycles: SignalCycles {
                    levels: *levels,
                    hist,
                    clamped: u64::from(state[2 * s + 1]),
                },
            })
        })
        .collect()
}
