//! The GPU backend: the model of MODEL.md §6 in WGSL (`shaders/`, each file the twin of a
//! Rust file of the CPU reference), run through wgpu with one invocation per instance, in f32
//! or, where the adapter has `SHADER_F64`, in f64.
//!
//! - [`context`]: adapters ([`list_adapters`], [`AdapterChoice`]) and the device
//!   ([`GpuContext`]), set up once per run;
//! - [`runner`]: [`GpuStudyRunner`], chunks of study instances and single time series;
//! - [`fatigue`]: the fatigue counts of a chunk, host side (control, buffers, end of window);
//! - [`budget`]: the loop budget of a dispatch and the steps per dispatch it allows;
//! - [`pack`]: instances packed into the buffer structs, statistics read back;
//! - [`layout`]: the host twins of the WGSL buffer structs and their layout check;
//! - [`shaders`]: the assembled WGSL source, its hash, naga validation;
//! - [`signal`]: the rainflow test kernel, counting stored f32 signals.

pub mod budget;
pub mod context;
pub mod error;
pub mod fatigue;
pub mod layout;
pub mod pack;
pub mod runner;
pub mod shaders;
pub mod signal;

pub use context::{list_adapters, AdapterChoice, AdapterDescription, GpuContext};
pub use error::GpuError;
pub use runner::{GpuChunk, GpuStudyRunner, PooledSpectra, SeriesOutput, Tuning};
pub use shaders::{shader_hash, Precision};
