//! `--backend cpu|gpu|auto`, `--adapter NAME|INDEX`, `--precision f32|f64`: which backend
//! integrates, and the provenance it adds to every file.

use crate::backends::gpu::{AdapterChoice, GpuContext, GpuError, GpuStudyRunner, Precision, Tuning};
use clap::ValueEnum;

/// The `--backend` argument.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BackendArg {
    /// The f64 CPU reference.
    Cpu,
    /// The WGSL backend (f32 by default).
    Gpu,
    /// A hardware GPU adapter if there is one, else the CPU.
    Auto,
}

/// The `--precision` argument.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PrecisionArg {
    F32,
    F64,
}

/// The chosen backend.
pub enum Backend {
    Cpu,
    Gpu {
        runner: GpuStudyRunner,
        context: GpuContext,
    },
}

/// A backend could not be set up (exit code 2 for device errors).
#[derive(Debug, thiserror::Error)]
pub enum BackendError {
    #[error("--precision f32 is for the GPU backend; the CPU reference runs f64")]
    CpuF32,
    #[error(transparent)]
    Gpu(#[from] GpuError),
}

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

/// The adapter `--backend gpu` and `validate` use: the one `--adapter` names, else a hardware
/// adapter, else the first adapter there is (a software one such as lavapipe).
pub fn gpu_context(adapter: Option<&str>) -> Result<GpuContext, GpuError> {
    match adapter {
        Some(_) => GpuContext::new(&adapter_choice(adapter)),
        None => GpuContext::new(&AdapterChoice::Auto).or_else(|_| GpuContext::new(&AdapterChoice::Index(0))),
    }
}

impl Backend {
    /// Sets up `backend` with `precision` (default f64 on the CPU, f32 on the GPU).
    pub fn new(
        backend: BackendArg,
        adapter: Option<&str>,
        precision: Option<PrecisionArg>,
        tuning: Tuning,
    ) -> Result<Backend, BackendError> {
        let gpu = |precision: Option<PrecisionArg>| -> Result<Backend, BackendError> {
            let context = gpu_context(adapter)?;
            let p = match precision {
                Some(PrecisionArg::F64) => Precision::F64,
                _ => Precision::F32,
            };
            let runner = GpuStudyRunner::new(&context, p, tuning)?;
            Ok(Backend::Gpu { runner, context })
        };
        match backend {
            BackendArg::Cpu if precision == Some(PrecisionArg::F32) => Err(BackendError::CpuF32),
            BackendArg::Cpu => Ok(Backend::Cpu),
            BackendArg::Gpu => gpu(precision),
            BackendArg::Auto => match GpuContext::new(&adapter_choice(adapter)) {
                Ok(c) if !c.is_software() => gpu(precision),
                _ if precision == Some(PrecisionArg::F32) => Err(BackendError::CpuF32),
                _ => Ok(Backend::Cpu),
            },
        }
    }

    /// `"cpu"` or `"gpu"`.
    pub fn name(&self) -> &'static str {
        match self {
            Backend::Cpu => "cpu",
            Backend::Gpu { .. } => "gpu",
        }
    }

    /// `"f64"` or `"f32"`.
    pub fn precision(&self) -> &'static str {
        match self {
            Backend::Cpu => "f64",
            Backend::Gpu { runner, .. } => match runner.precision() {
                Precision::F32 => "f32",
                Precision::F64 => "f64",
            },
        }
    }

    /// The adapter's name and driver, the wgpu version and the shaders' hash (GPU only).
    pub fn metadata(&self) -> Vec<(String, String)> {
        match self {
            Backend::Cpu => Vec::new(),
            Backend::Gpu { context, .. } => {
                let info = context.adapter_info();
                vec![
                    ("drumdrive.adapter".into(), info.name.clone()),
                    (
                        "drumdrive.driver".into(),
                        format!("{} {}", info.driver, info.driver_info),
                    ),
                    ("drumdrive.wgpu_version".into(), "30.0.2".into()),
                    ("drumdrive.shader_hash".into(), crate::backends::gpu::shader_hash()),
                ]
            }
        }
    }
}
