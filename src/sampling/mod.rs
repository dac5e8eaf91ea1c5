//! Sampling: counter-based random numbers, inverse CDFs, Latin hypercubes, Poisson counts.
//!
//! Everything here is a pure function of its arguments, in plain f64 and integer arithmetic
//! with transcendental functions from the pure-Rust `libm` (never the platform's), so a sample
//! is bit-identical on every platform with IEEE-754 double arithmetic (all 64-bit targets;
//! `libm` falls back to x87 code only on 32-bit x86 without SSE2), thread count and
//! evaluation order.
//!
//! - [`philox`]: Philox4x32-10 and the keyed [`Stream`] of uniforms in (0, 1);
//! - [`normal`]: Φ, φ, Φ⁻¹ and erfc;
//! - [`distribution`]: the parameter [`Distribution`]s and their inverse CDFs;
//! - [`permutation`]: a keyed bijection of [0, n) without storage;
//! - [`lhs`]: Latin hypercube uniforms;
//! - [`poisson`]: Poisson counts by inversion, and their 1e-12 cap.

pub mod distribution;
pub mod lhs;
pub mod normal;
pub mod permutation;
pub mod philox;
pub mod poisson;

pub use distribution::Distribution;
pub use philox::Stream;
