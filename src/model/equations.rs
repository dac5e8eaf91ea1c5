//! The branch-free equations of the right-hand side (MODEL.md §3, §4, §6), written once
//! over [`Number`]: `rhs.rs` computes them in scalars (`f64`, the reference, and `f32`),
//! `rhs_lanes.rs` for W instances in [`Wide`] lanes (issue 12 item 1). Both call these
//! functions (and the d-q motor's, [`super::motor::DqLaw::derivatives`], which is generic
//! over [`Number`] too), so the operations and their order are the same by construction and
//! lane `l` has the bits of the scalar evaluation of instance `l`.
//!
//! What branches (the meshes' zones, contact sides and relief ramps, the table motor, the
//! load's speed floor) stays in each of the two files: the scalar code decides it from the
//! state, the lanes hold it as masks for a sub-step. WGSL has no generics: these equations
//! are written out in `shaders/model/rhs.wgsl`, the twin of `rhs.rs`.

use super::lanes::Wide;
use super::params::Mechanics;
use super::planetary::MAX_PLANETS;
use super::state::{Layout, MAX_DIM, OMEGA_C, PHI, QD, QM, QP, QR, QS};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A number the equations compute in: one value (`f32`, `f64`) or W of them side by side
/// ([`Wide`]). Only `+ − × ÷`, negation and constants, each the IEEE operation lane by lane.
pub trait Number:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// `x` in this type: rounded to the nearest `f32` for `f32` (as `Real::of`), in every
    /// lane for [`Wide`].
    fn constant(x: f64) -> Self;
}

impl Number for f64 {
    #[inline(always)]
    fn constant(x: f64) -> Self {
        x
    }
}

impl Number for f32 {
    #[inline(always)]
    fn constant(x: f64) -> Self {
        x as f32
    }
}

impl<const W: usize> Number for Wide<W> {
    #[inline(always)]
    fn constant(x: f64) -> Self {
        Wide::splat(x)
    }
}

/// The shafts' torques at state `y`, N·m (MODEL.md §4, §6): the motor–sun shaft's on the sun
/// (twist `qm/imp − qs`) and the carrier–drum shaft's on the carrier (twist `−qd`).
#[inline(always)]
pub fn shaft_torques<T: Number>(m: &Mechanics<T>, lay: Layout, y: &[T; MAX_DIM]) -> (T, T) {
    let q = |j: usize| y[lay.q(j)];
    let qd = |j: usize| y[lay.qdot(j)];
    let sun_torque = m.k_mpe * (q(QM) / m.i_mp - q(QS)) + m.c_mpe * (qd(QM) / m.i_mp - qd(QS));
    let carrier_torque = -(m.k_pd * q(QD) + m.c_pd * qd(QD));
    (sun_torque, carrier_torque)
}

/// Motor speed `Θ̇m = Km·ωc + q̇m`, rad/s, and slip `(ωs − ωm)/ωs` at state `y`, synchronous
/// speed `omega_s`, rad/s (MODEL.md §1, §6).
#[inline(always)]
pub fn motor_speed<T: Number>(m: &Mechanics<T>, lay: Layout, y: &[T; MAX_DIM], omega_s: T) -> (T, T) {
    let omega_m = m.km * y[OMEGA_C] + y[lay.qdot(QM)];
    (omega_m, (omega_s - omega_m) / omega_s)
}

/// The torques the accelerations are formed from, N·m.
#[derive(Debug, Clone, Copy)]
pub struct Torques<T> {
    /// Electromagnetic torque on the motor.
    pub motor: T,
    /// The motor–sun shaft's on the sun, and the carrier–drum shaft's on the carrier.
    pub sun: T,
    pub carrier: T,
    /// The drum load.
    pub drum_load: T,
    /// The sums of the sun–planet and planet–ring mesh forces, N.
    pub sum_e: T,
    pub sum_i: T,
    /// `rbp·(Fi − Fe)` on each planet (its first `lay.planets`).
    pub planet: [T; MAX_PLANETS],
}

/// Writes the derivative of every component but the fluxes: `φ̇ = zr/2π·ωc`, `ω̇c = αc`,
/// `q̇` and `q̈j = αj − Kj·αc` from the absolute accelerations (MODEL.md §3, §4, §6).
#[inline(always)]
pub fn write_accelerations<T: Number>(
    m: &Mechanics<T>,
    lay: Layout,
    y: &[T; MAX_DIM],
    t: &Torques<T>,
    deriv: &mut [T; MAX_DIM],
) {
    let q = |j: usize| y[lay.q(j)];
    let qd = |j: usize| y[lay.qdot(j)];
    let omega_c = y[OMEGA_C];
    let alpha_c = (m.rc_cos * (t.sum_e + t.sum_i) - t.carrier) / m.j_carrier;
    let alpha_m = (t.motor - t.sun / m.i_mp) / m.j_mpe;
    let alpha_s = (t.sun - m.rbs * t.sum_e) / m.j_s;
    let alpha_r = (-m.rbr * t.sum_i - m.k_ring * q(QR) - m.c_ring * qd(QR)) / m.j_r;
    let alpha_d = (t.carrier - t.drum_load) / m.j_d;

    deriv[PHI] = m.zr_2pi * omega_c;
    deriv[OMEGA_C] = alpha_c;
    for j in 0..lay.nq() {
        deriv[lay.q(j)] = qd(j);
    }
    deriv[lay.qdot(QM)] = alpha_m - m.km * alpha_c;
    deriv[lay.qdot(QS)] = alpha_s - m.ks * alpha_c;
    deriv[lay.qdot(QR)] = alpha_r;
    deriv[lay.qdot(QD)] = alpha_d - alpha_c;
    for n in 0..lay.planets {
        deriv[lay.qdot(QP + n)] = t.planet[n] / m.j_p - m.kp * alpha_c;
    }
}
