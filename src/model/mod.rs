//! The physics of `../shared/MODEL.md`: pure functions and plain data, no I/O, no GPU.
//!
//! - [`design`]: the parameters as the scenario gives them (§7);
//! - [`motor`], [`mesh`], [`planetary`], [`load`], [`teeth`]: the parts (§1, §2, §3, §5);
//! - [`params`]: everything derived once per instance, in the integration precision;
//! - [`state`], [`rhs`], [`initial`]: what the integrator carries and its right-hand side (§6);
//! - [`equations`]: the right-hand side's branch-free equations, written once for scalars and
//!   lanes;
//! - [`branches`], [`dense`]: the held branches of the piecewise right-hand side, and the
//!   cubic Hermite interpolant of the state over a (sub-)step (§10, issue 11);
//! - [`lanes`], [`rhs_lanes`]: W instances side by side in vector lanes, and the held
//!   right-hand side over them, with the scalar code's bits (issue 12);
//! - [`modes`]: natural frequencies of the linearised mechanics and the RK4 step limits (§9).

pub mod branches;
pub mod dense;
pub mod design;
pub mod energy;
pub mod equations;
pub mod initial;
pub mod lanes;
pub mod load;
pub mod mesh;
pub mod modes;
pub mod motor;
pub mod observe;
pub mod params;
pub mod planetary;
pub mod real;
pub mod rhs;
pub mod rhs_lanes;
pub mod state;
pub mod teeth;
