//! Why the GPU backend could not produce results. It never returns partial results as
//! complete: every failure, including a dispatch that ended early, is one of these.

/// A failure of the GPU backend.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GpuError {
    #[error(
        "no GPU adapter found ({0}): install the Vulkan driver of a GPU, or Mesa's software driver \
         lavapipe (Debian: apt-get install mesa-vulkan-drivers); `drumdrive adapters` lists what \
         there is, and --backend cpu needs none"
    )]
    NoAdapter(String),
    #[error("the GPU adapter \"{0}\" lacks SHADER_F64, which f64 shaders need")]
    NoF64(String),
    #[error("cannot open the GPU device: {0}")]
    RequestDevice(String),
    #[error("the GPU device was lost: {0}")]
    DeviceLost(String),
    #[error("the GPU ran out of memory: {0}")]
    OutOfMemory(String),
    #[error("GPU validation error: {0}")]
    Validation(String),
    #[error("reading results back from the GPU failed: {0}")]
    Readback(String),
    #[error(
        "step guard: instance {instance} completed {completed} of the {expected} steps asked of it in \
         dispatch {dispatch} (the driver's loop budget ran out; lower the steps per dispatch)"
    )]
    StepGuard {
        instance: u64,
        dispatch: u32,
        completed: u32,
        expected: u32,
    },
    #[error("the {0} motor model is not supported on the GPU backend")]
    UnsupportedMotor(&'static str),
    #[error("{0} does not fit the GPU backend's 32-bit step and cycle counters")]
    OutOfRange(String),
    #[error(
        "instance {instance}: the GPU left the rainflow residue of {signal} in a state no count can reach: {message}"
    )]
    Residue {
        instance: u64,
        signal: String,
        message: String,
    },
}
