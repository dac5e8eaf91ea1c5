//! What a run reports at the end of a step (MODEL.md §9), widened to f64.

use super::motor::MotorLaw;
use super::params::Params;
use super::planetary::MAX_PLANETS;
use super::real::Real;
use super::rhs::Eval;

/// Stator currents, peak values, A (MODEL.md §1b, §9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Currents {
    /// Instantaneous phase-a current `isa = isd·cos θ − isq·sin θ`, `θ = ωe·t`; only rows
    /// need it, so it is computed only when [`observe`] is asked for it (`None` otherwise):
    /// its cosine and sine of an angle of up to hundreds of radians were a study's cost at
    /// every step (issue 12 item 3).
    pub a: Option<f64>,
    /// Active (in-phase) component `isd`.
    pub d: f64,
    /// Magnetising component `isq`.
    pub q: f64,
    /// Amplitude `sqrt(isd² + isq²)`.
    pub amp: f64,
}

/// The outputs at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Time, s.
    pub t: f64,
    /// Motor speed, rad/s.
    pub motor_speed: f64,
    /// Drum speed, rad/s.
    pub drum_speed: f64,
    /// Electromagnetic torque, N·m.
    pub motor_torque: f64,
    /// Drum load, N·m.
    pub drum_load: f64,
    /// Sun-shaft torque `Ts`, N·m.
    pub sun_torque: f64,
    /// Carrier-shaft torque `Tc`, N·m.
    pub carrier_torque: f64,
    /// Sun–planet and planet–ring mesh forces of planets 1…N, N (entries past N are 0).
    pub sp: [f64; MAX_PLANETS],
    pub pr: [f64; MAX_PLANETS],
    /// Stator currents; `None` for the Kloss and table motors.
    pub currents: Option<Currents>,
    /// Slip, 1.
    pub slip: f64,
}

/// Widens an evaluation at time `t` (s) to an observation, with the phase current `isa` when
/// `phase_current` holds (rows) and without it otherwise (statistics, fatigue, crests). The
/// circuit motor gives its currents at the instantaneous slip (MODEL.md §9), computed in f64.
pub fn observe<T: Real>(p: &Params<T>, e: &Eval<T>, t: f64, phase_current: bool) -> Observation {
    let slip = e.slip.f64();
    let dq = match &p.motor.law {
        MotorLaw::Dq(_) => Some((e.isd.f64(), e.isq.f64())),
        MotorLaw::Steady(_) if p.motor.has_currents => Some(p.motor.circuit.stator_current_dq(slip)),
        MotorLaw::Steady(_) => None,
    };
    let currents = dq.map(|(d, q)| {
        let theta = p.motor.circuit.omega_e * t;
        Currents {
            a: phase_current.then(|| d * libm::cos(theta) - q * libm::sin(theta)),
            d,
            q,
            amp: libm::hypot(d, q),
        }
    });
    Observation {
        t,
        motor_speed: e.omega_m.f64(),
        drum_speed: e.omega_d.f64(),
        motor_torque: e.motor_torque.f64(),
        drum_load: e.drum_load.f64(),
        sun_torque: e.sun_torque.f64(),
        carrier_torque: e.carrier_torque.f64(),
        sp: e.sp.map(|m| m.force.f64()),
        pr: e.pr.map(|m| m.force.f64()),
        currents,
        slip,
    }
}
