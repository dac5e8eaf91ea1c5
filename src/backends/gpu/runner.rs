//! The GPU runner: the `advance` pipelines compiled for one device in one precision, and
//! what every run on it shares (the chunk size the device's limits allow, the steps per
//! dispatch, the step guard). [`super::chunk`] runs study batches on it,
//! [`super::series`] single time series, [`super::buffers`] holds a chunk's device buffers.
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
use super::buffers::per_instance_sizes;
use super::context::{DeviceEvents, GpuContext};
use super::error::GpuError;
use super::layout::*;
use super::pack::Packed;
use super::shaders::{source, ENTRY_POINT, FATIGUE_CONSTANT};
use crate::integration::{Fate, Precision};
use std::sync::Arc;

/// Instances per chunk unless tuned, at most what the device's limits allow.
pub const DEFAULT_CHUNK: usize = 32_768;

/// How the work is cut: instances per chunk and steps per dispatch (`None`: from the device
/// limits and the loop budget). Steps per dispatch above the budget make lavapipe end a
/// dispatch early, which the step guard reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Tuning {
    pub chunk: Option<usize>,
    pub steps_per_dispatch: Option<u32>,
}

/// Integrates instances on one device in one precision.
pub struct GpuStudyRunner {
    pub(super) device: wgpu::Device,
    pub(super) queue: wgpu::Queue,
    pub(super) events: Arc<DeviceEvents>,
    pub(super) precision: Precision,
    /// The `advance` pipeline without fatigue counts (`FATIGUE` false) and with them.
    pub(super) pipeline: wgpu::ComputePipeline,
    pub(super) fatigue_pipeline: wgpu::ComputePipeline,
    pub(super) tuning: Tuning,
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
    pub(super) fn pipeline(&self, fatigue: bool) -> &wgpu::ComputePipeline {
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
    /// accumulators, crests) in this runner's precision.
    fn instance_bytes(&self) -> u64 {
        let sizes = match self.precision {
            Precision::F32 => per_instance_sizes::<f32>(),
            Precision::F64 => per_instance_sizes::<f64>(),
        };
        sizes.into_iter().max().expect("four buffers")
    }

    /// The most instances one chunk holds: the tuned or default chunk, cut to what one
    /// binding, one buffer and one dispatch can hold. Tooth tables and pulses may split a
    /// chunk further.
    pub fn max_chunk(&self) -> usize {
        let limits = self.device.limits();
        let per_binding = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size) / self.instance_bytes();
        let dim = limits.max_compute_workgroups_per_dimension as u64;
        let per_dispatch = dim * dim * WORKGROUP_SIZE as u64;
        let cap = self.tuning.chunk.unwrap_or(DEFAULT_CHUNK) as u64;
        cap.min(per_binding).min(per_dispatch).max(1) as usize
    }

    /// The tuned steps per dispatch, or the most the loop budget allows for `packed`.
    pub(super) fn steps_per_dispatch<R: GpuReal>(&self, packed: &[&Packed<R>]) -> u32 {
        let bounds = packed.iter().fold(LoopBounds::default(), |b, p| b.max(p.bounds));
        self.tuning
            .steps_per_dispatch
            .unwrap_or_else(|| bounds.steps_per_dispatch())
    }
}

pub(super) fn to_u32<T: TryInto<u32> + Copy + std::fmt::Display>(v: T, what: &str) -> Result<u32, GpuError> {
    v.try_into().map_err(|_| GpuError::OutOfRange(format!("{what} ({v})")))
}

/// How instance `instance` (study index, for the error) ended, from its state after the last
/// dispatch; the step guard: it completed all `n_to` steps or diverged at the step it reports.
pub(super) fn fate<R: GpuReal>(st: &InstanceState<R>, n_to: u32, instance: u64) -> Result<Fate, GpuError> {
    match st.status {
        DIVERGED if st.n <= n_to => Ok(Fate::Diverged { step: st.n as i64 }),
        STALLED if st.n <= n_to => Ok(Fate::Stalled { step: st.n as i64 }),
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
