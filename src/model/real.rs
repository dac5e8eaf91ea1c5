//! The floating-point type the model is generic over: `f64` for the CPU reference, `f32` for
//! the form the GPU runs (MODEL.md §6: the same equations, differing by precision alone).

use num_traits::{Float, FloatConst};
use std::fmt::Debug;
use std::ops::{AddAssign, MulAssign, SubAssign};

/// `f32` or `f64`.
pub trait Real:
    Float + FloatConst + AddAssign + SubAssign + MulAssign + Debug + Default + Send + Sync + 'static
{
    /// Rounds an `f64` to this type.
    fn of(x: f64) -> Self;
    /// Widens to `f64` (exact).
    fn f64(self) -> f64;
}

impl Real for f64 {
    #[inline(always)]
    fn of(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn f64(self) -> f64 {
        self
    }
}

impl Real for f32 {
    #[inline(always)]
    fn of(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn f64(self) -> f64 {
        self as f64
    }
}
