//! The CPU reference backend: classical RK4 on the state of MODEL.md §6, generic over f32
//! and f64 (the reference runs f64).

pub mod integrator;
pub mod run;
pub mod step;

pub use integrator::{Integrator, RunError};
