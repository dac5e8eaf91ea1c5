//! Latin hypercube sampling (McKay, Beckman and Conover, "A comparison of three methods for
//! selecting values of input variables in the analysis of output from a computer code",
//! Technometrics 21(2), 1979).
//!
//! Each parameter has its own [`Stream`]. Of n instances, instance i falls in stratum
//! s = π(i) of [0, 1) divided into n equal strata, π being the keyed permutation of
//! [`permute`] under the stream's key; within the stratum it is placed by the stream's uniform.
//! So each parameter has exactly one instance per stratum, the strata of different parameters
//! are paired at random, and every value is a pure function of (seed, path, n, i).

use super::permutation::permute;
use super::philox::Stream;

/// The draw of the stream that places an instance inside its stratum.
pub const JITTER_DRAW: u32 = 0;

/// The largest f64 below 1.
const BELOW_ONE: f64 = 1.0 - f64::EPSILON / 2.0;

/// The Latin hypercube uniform of `instance` among `n`, strictly inside (0, 1).
///
/// u = (π(i) + v)/n with v = `stream.uniform(instance, JITTER_DRAW)`. Uses that draw of the
/// stream, so a stream that feeds a Latin hypercube should serve no other purpose. The result is
/// capped at the largest f64 below 1 in case `(n - 1 + v)/n` rounds up to 1. Panics if
/// `instance ≥ n`.
pub fn latin_uniform(stream: &Stream, n: u64, instance: u64) -> f64 {
    let stratum = permute(stream.key(), n, instance);
    let v = stream.uniform(instance, JITTER_DRAW);
    ((stratum as f64 + v) / n as f64).min(BELOW_ONE)
}
