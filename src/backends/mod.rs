//! Backends that integrate the model, behind one interface, [`Backend`]: [`cpu`] is the
//! reference (rayon across the instances of a batch), [`gpu`] (feature `gpu`) runs the WGSL
//! twins of the model (`shaders/`, beside the Rust files they mirror) through wgpu.
//!
//! Everything above the backends — studies, `run`, `validate`, outside designs — takes a
//! `&dyn Backend` and never names a backend; [`select`] turns the command line's choice
//! into one.

pub mod cpu;
#[cfg(feature = "gpu")]
pub mod gpu;

use crate::integration::{Batch, InstanceInputs, Integration, Precision, SeriesCase, SeriesOutput};

/// A backend that integrates instances of the model (MODEL.md §6).
///
/// Contract: results come in input order; an instance's result depends on its inputs and
/// the [`Integration`] alone (never on the batch it came in, its position or the thread
/// count), so that studies are deterministic (crate docs, "Determinism contract").
/// Implementations may run the instances of a batch in parallel on the current rayon pool.
pub trait Backend: Sync {
    /// `"cpu"`, `"gpu"`, …: written into every file as `drumdrive.backend`.
    fn name(&self) -> &str;

    /// The arithmetic it integrates in.
    fn precision(&self) -> Precision;

    /// Extra provenance keys that say how it computed (adapter, driver, shader hash …);
    /// empty for the CPU reference.
    fn provenance(&self) -> Vec<(String, String)>;

    /// Instances per batch unless the user says otherwise.
    fn default_batch(&self) -> usize;

    /// The most instances one batch may hold (a device's buffer limits).
    fn max_batch(&self) -> usize {
        usize::MAX
    }

    /// Whether a partial batch costs a whole one (the GPU's lockstep dispatches), so that a
    /// stopped study's rounds are rounded up to whole chunks.
    fn whole_batches(&self) -> bool {
        false
    }

    /// Integrates `inputs` (any instances, in any order) as `how` says: one result each, in
    /// the same order. Failures of single instances are fates, not errors; an error means
    /// the batch as a whole cannot be trusted.
    fn integrate_batch(&self, inputs: &[InstanceInputs], how: &Integration) -> Result<Batch, BackendError>;

    /// Integrates one case to a time series; `progress` is told the steps done so far.
    fn integrate_series(&self, case: &SeriesCase, progress: &mut dyn FnMut(u64)) -> Result<SeriesOutput, BackendError>;
}

/// Why a backend gave no results.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BackendError {
    /// The GPU backend failed (a device error: exit code 2).
    #[cfg(feature = "gpu")]
    #[error(transparent)]
    Gpu(#[from] gpu::GpuError),
    /// A device or service that an outside backend drives failed (exit code 2).
    #[error("{0}")]
    Device(String),
    /// The backend cannot be set up as asked (exit code 2).
    #[error("{0}")]
    Unavailable(String),
}

/// Which backend the user asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackendKind {
    /// The f64 CPU reference.
    Cpu,
    /// The WGSL backend (f32 by default).
    Gpu,
    /// A hardware GPU adapter if there is one, else the CPU.
    Auto,
}

/// The user's choice of backend, adapter and precision.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BackendChoice {
    pub kind: BackendKind,
    /// GPU adapter: an index or a name fragment of `drumdrive adapters`.
    pub adapter: Option<String>,
    /// `None`: f64 on the CPU, f32 on the GPU.
    pub precision: Option<Precision>,
}

/// The message of a build without the GPU backend.
pub const NO_GPU_BUILD: &str = "this build of drumdrive has no GPU backend (it was built with \
                                `--no-default-features`); rebuild with the default feature `gpu`";

/// Sets up the backend `choice` names. `auto` is the CPU when no hardware adapter answers
/// (and always in a build without the `gpu` feature).
pub fn select(choice: &BackendChoice) -> Result<Box<dyn Backend>, BackendError> {
    let cpu = || -> Result<Box<dyn Backend>, BackendError> {
        match choice.precision {
            Some(Precision::F32) => Err(BackendError::Unavailable(
                "--precision f32 is for the GPU backend; the CPU reference runs f64".into(),
            )),
            _ => {
                cpu::lanes::width_from_env().map_err(BackendError::Unavailable)?;
                Ok(Box::new(cpu::CpuBackend))
            }
        }
    };
    match choice.kind {
        BackendKind::Cpu => cpu(),
        #[cfg(feature = "gpu")]
        BackendKind::Gpu => Ok(Box::new(gpu::GpuBackend::open(
            choice.adapter.as_deref(),
            choice.precision.unwrap_or(Precision::F32),
            gpu::Tuning::default(),
        )?)),
        #[cfg(feature = "gpu")]
        BackendKind::Auto => {
            match gpu::GpuBackend::open_hardware(choice.adapter.as_deref(), choice.precision.unwrap_or(Precision::F32))?
            {
                Some(b) => Ok(Box::new(b)),
                None => cpu(),
            }
        }
        #[cfg(not(feature = "gpu"))]
        BackendKind::Gpu => Err(BackendError::Unavailable(NO_GPU_BUILD.into())),
        #[cfg(not(feature = "gpu"))]
        BackendKind::Auto if choice.adapter.is_some() => Err(BackendError::Unavailable(NO_GPU_BUILD.into())),
        #[cfg(not(feature = "gpu"))]
        BackendKind::Auto => cpu(),
    }
}
