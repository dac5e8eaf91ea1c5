//! The GPU backend: the model of MODEL.md §6 in WGSL (`shaders/`, each file the twin of a
//! Rust file of the CPU reference), run through wgpu with one invocation per instance, in f32
//! or, where the adapter has `SHADER_F64`, in f64.
//!
//! - [`context`]: adapters ([`list_adapters`], [`AdapterChoice`]) and the device
//!   ([`GpuContext`]), set up once per run;
//! - [`runner`]: [`GpuStudyRunner`], the compiled pipelines and the step guard;
//! - [`chunk`]: study batches, gathered into chunks that fit the device;
//! - [`series`]: single time series;
//! - [`buffers`]: a chunk's device buffers, dispatches and read-back;
//! - [`fatigue`]: the fatigue counts of a chunk, host side (control, buffers, end of window);
//! - [`budget`]: the loop budget of a dispatch and the steps per dispatch it allows;
//! - [`pack`]: instances packed into the buffer structs, statistics read back;
//! - [`layout`]: the host twins of the WGSL buffer structs and their layout check;
//! - [`shaders`]: the assembled WGSL source, its hash, naga validation;
//! - [`signal`]: the rainflow test kernel, counting stored f32 signals.

pub mod budget;
pub mod buffers;
pub mod chunk;
pub mod context;
pub mod error;
pub mod fatigue;
pub mod layout;
pub mod pack;
pub mod runner;
pub mod series;
pub mod shaders;
pub mod signal;

pub use crate::integration::Precision;
pub use context::{list_adapters, AdapterChoice, AdapterDescription, GpuContext};
pub use error::GpuError;
pub use runner::{GpuStudyRunner, Tuning};
pub use shaders::shader_hash;

use super::{Backend, BackendError};
use crate::integration::{Batch, InstanceInputs, Integration, SeriesCase, SeriesOutput};

/// The wgpu version the backend is built against (provenance).
pub const WGPU_VERSION: &str = "30.0.2";

/// Parses `--adapter`: an index of `drumdrive adapters`, else a name fragment.
pub fn adapter_choice(text: Option<&str>) -> AdapterChoice {
    match text {
        None => AdapterChoice::Auto,
        Some(t) => t
            .parse()
            .map(AdapterChoice::Index)
            .unwrap_or_else(|_| AdapterChoice::Name(t.to_string())),
    }
}

/// The adapter `--backend gpu` and `validate` use: the one `adapter` names, else a hardware
/// adapter, else the first adapter there is (a software one such as lavapipe).
pub fn gpu_context(adapter: Option<&str>) -> Result<GpuContext, GpuError> {
    match adapter {
        Some(_) => GpuContext::new(&adapter_choice(adapter)),
        None => GpuContext::new(&AdapterChoice::Auto).or_else(|_| GpuContext::new(&AdapterChoice::Index(0))),
    }
}

/// The WGSL backend on one device: its runner and the context it came from (provenance).
pub struct GpuBackend {
    pub runner: GpuStudyRunner,
    pub context: GpuContext,
}

impl GpuBackend {
    /// The backend on the adapter `adapter` names (see [`gpu_context`]) in `precision`.
    pub fn open(adapter: Option<&str>, precision: Precision, tuning: Tuning) -> Result<GpuBackend, GpuError> {
        let context = gpu_context(adapter)?;
        let runner = GpuStudyRunner::new(&context, precision, tuning)?;
        Ok(GpuBackend { runner, context })
    }

    /// The backend on a hardware adapter (`--backend auto`), `None` when the adapter asked
    /// for (or the best there is) is missing or a software one.
    pub fn open_hardware(adapter: Option<&str>, precision: Precision) -> Result<Option<GpuBackend>, GpuError> {
        match GpuContext::new(&adapter_choice(adapter)) {
            Ok(c) if !c.is_software() => Self::open(adapter, precision, Tuning::default()).map(Some),
            _ => Ok(None),
        }
    }
}

impl Backend for GpuBackend {
    fn name(&self) -> &str {
        "gpu"
    }

    fn precision(&self) -> Precision {
        self.runner.precision()
    }

    /// The adapter's name and driver, the wgpu version and the shaders' hash.
    fn whole_batches(&self) -> bool {
        true
    }

    fn provenance(&self) -> Vec<(String, String)> {
        let info = self.context.adapter_info();
        vec![
            ("drumdrive.adapter".into(), info.name.clone()),
            (
                "drumdrive.driver".into(),
                format!("{} {}", info.driver, info.driver_info),
            ),
            ("drumdrive.wgpu_version".into(), WGPU_VERSION.into()),
            ("drumdrive.shader_hash".into(), shader_hash()),
        ]
    }

    fn default_batch(&self) -> usize {
        self.runner.max_chunk()
    }

    fn max_batch(&self) -> usize {
        self.runner.max_chunk()
    }

    fn integrate_batch(&self, inputs: &[InstanceInputs], how: &Integration) -> Result<Batch, BackendError> {
        Ok(self.runner.run_chunk(inputs, how)?)
    }

    fn integrate_series(&self, case: &SeriesCase, progress: &mut dyn FnMut(u64)) -> Result<SeriesOutput, BackendError> {
        let out = self.runner.run_series(case)?;
        progress(case.steps);
        Ok(out)
    }
}
