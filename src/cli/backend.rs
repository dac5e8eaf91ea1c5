//! `--backend cpu|gpu|auto`, `--adapter NAME|INDEX`, `--precision f32|f64`: the command
//! line's words for [`crate::backends::BackendChoice`].

use crate::backends::{select, Backend, BackendChoice, BackendError, BackendKind};
use crate::integration::Precision;
use clap::{Args, ValueEnum};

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

impl PrecisionArg {
    pub fn precision(self) -> Precision {
        match self {
            PrecisionArg::F32 => Precision::F32,
            PrecisionArg::F64 => Precision::F64,
        }
    }
}

/// Which backend integrates.
#[derive(Args, Clone)]
pub struct BackendOptions {
    /// `cpu` (the f64 reference), `gpu` (WGSL through wgpu) or `auto` (a hardware GPU if there
    /// is one, else the CPU).
    #[arg(long, value_enum, default_value = "cpu")]
    backend: BackendArg,
    /// GPU adapter: an index or a name fragment of `drumdrive adapters`.
    #[arg(long)]
    adapter: Option<String>,
    /// Arithmetic: default f64 on the CPU, f32 on the GPU (f64 needs SHADER_F64).
    #[arg(long, value_enum)]
    precision: Option<PrecisionArg>,
}

impl BackendOptions {
    /// Why these options contradict each other (`--adapter` with `--backend cpu`, also the
    /// default), if they do.
    pub fn usage_error(&self) -> Option<String> {
        let adapter = self.adapter.as_ref()?;
        (self.backend == BackendArg::Cpu).then(|| {
            format!(
                "--adapter {adapter} names a GPU adapter, but the backend is cpu (the default); \
                 allowed: --adapter with --backend gpu or --backend auto"
            )
        })
    }

    /// Sets up the backend these options name.
    pub fn backend(&self) -> Result<Box<dyn Backend>, BackendError> {
        select(&BackendChoice {
            kind: match self.backend {
                BackendArg::Cpu => BackendKind::Cpu,
                BackendArg::Gpu => BackendKind::Gpu,
                BackendArg::Auto => BackendKind::Auto,
            },
            adapter: self.adapter.clone(),
            precision: self.precision.map(PrecisionArg::precision),
        })
    }
}
