//! The CPU reference backend: classical RK4 on the state of MODEL.md §6, generic over f32
//! and f64 (the reference runs f64), the instances of a batch in parallel on the current
//! rayon pool.
//!
//! - [`step`]: one RK4 step split at every discontinuity (twin of
//!   `shaders/backends/step.wgsl`, MODEL.md §10);
//! - [`crest`]: the window extremes from dense output (twin of `shaders/backends/crest.wgsl`);
//! - [`integrator`]: an instance stepped one step at a time;
//! - [`lanes`]: W instances stepped in lockstep, their common steps in vector lanes (the
//!   same bits as alone);
//! - [`run`]: a case end to end with its statistics and fatigue (twin of
//!   `shaders/backends/run.wgsl`).

pub mod crest;
pub mod integrator;
pub mod lanes;
pub mod run;
pub mod step;

pub use integrator::{Integrator, RunError};

use super::{Backend, BackendError};
use crate::integration::{Batch, InstanceInputs, Integration, Precision, SeriesCase, SeriesOutput};
use rayon::prelude::*;

/// Instances per batch on the CPU unless the user says otherwise.
pub const DEFAULT_BATCH: usize = 256;

/// The f64 reference: the instances of a batch in groups of [`lanes::default_width`], each
/// group in vector lanes with the bits of each instance integrated alone by
/// [`run::integrate_instance`].
#[derive(Debug, Clone, Copy, Default)]
pub struct CpuBackend;

impl Backend for CpuBackend {
    fn name(&self) -> &str {
        "cpu"
    }

    fn precision(&self) -> Precision {
        Precision::F64
    }

    /// The transcendental functions the rows were computed with (`drumdrive.math`), so that
    /// the compute id tells rows of the project's own sine from the platform's (issue 12).
    fn provenance(&self) -> Vec<(String, String)> {
        vec![
            ("drumdrive.math".into(), crate::model::real::MATH.into()),
            ("drumdrive.cpu_lanes".into(), lanes::default_width().to_string()),
        ]
    }

    fn default_batch(&self) -> usize {
        DEFAULT_BATCH
    }

    fn integrate_batch(&self, inputs: &[InstanceInputs], how: &Integration) -> Result<Batch, BackendError> {
        let width = lanes::default_width();
        let groups: Vec<Vec<_>> = inputs
            .par_chunks(width)
            .map(|group| run::integrate_instances(group, how, width))
            .collect();
        let results = groups.into_iter().flatten().collect();
        Ok(Batch {
            results,
            spectra: Vec::new(),
        })
    }

    fn integrate_series(&self, case: &SeriesCase, progress: &mut dyn FnMut(u64)) -> Result<SeriesOutput, BackendError> {
        Ok(run::integrate_series::<f64>(case, progress))
    }
}
