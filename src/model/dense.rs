//! The cubic Hermite interpolant of the state over a (sub-)step (MODEL.md §10, issue 11 item
//! 2): from the end states and their derivatives, which the integration has anyway (the next
//! step's first stage is this step's end evaluation). Its error is O(h⁴) in the state, the
//! order of the step's own, so extremes and event times found on it keep the step's order.

use super::real::Real;
use super::state::MAX_DIM;

/// The state at fraction `theta` (in [0, 1]) of a (sub-)step of `h` seconds from `y0` with
/// derivative `f0` to `y1` with derivative `f1`, over the first `dim` components:
/// `(2θ³ − 3θ² + 1)·y0 + (θ³ − 2θ² + θ)·h·f0 + (3θ² − 2θ³)·y1 + (θ³ − θ²)·h·f1`.
/// The phase component must be continuous over the step (`y1[PHI]` not renormalised).
#[inline]
pub fn hermite<T: Real>(
    y0: &[T; MAX_DIM],
    f0: &[T; MAX_DIM],
    y1: &[T; MAX_DIM],
    f1: &[T; MAX_DIM],
    h: T,
    theta: T,
    dim: usize,
) -> [T; MAX_DIM] {
    let one = T::one();
    let (two, three) = (T::of(2.0), T::of(3.0));
    let t2 = theta * theta;
    let t3 = t2 * theta;
    let h00 = two * t3 - three * t2 + one;
    let h10 = (t3 - two * t2 + theta) * h;
    let h01 = three * t2 - two * t3;
    let h11 = (t3 - t2) * h;
    let mut out = [T::zero(); MAX_DIM];
    for i in 0..dim {
        out[i] = h00 * y0[i] + h10 * f0[i] + h01 * y1[i] + h11 * f1[i];
    }
    out
}
