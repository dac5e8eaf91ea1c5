//! Initial states (MODEL.md §6, §9).

use super::design::MotorModel;
use super::motor::Motor;
use super::params::Params;
use super::state::{Layout, State, OMEGA_C, QD, QM, QP, QR, QS};
use serde::{Deserialize, Serialize};

/// How a run starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Start {
    /// The paper's start: rigid motion at synchronous motor speed, shafts untwisted, meshes
    /// unloaded, no-load flux, the base load acting from t = 0.
    Synchronous,
    /// Static equilibrium under the base load at the steady slip, with the mean stiffness and
    /// no profile error, fluxes at that slip.
    Loaded,
}

/// The base load has no stable steady state: it exceeds the characteristic's breakdown torque.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error(
    "no loaded steady state: the base load needs {needed:.1} N·m at the motor, above the \
     breakdown torque {breakdown:.1} N·m of the motor characteristic"
)]
pub struct NoSteadyState {
    pub needed: f64,
    pub breakdown: f64,
}

/// Synchronous start (MODEL.md §6): `ωc = ωs/Km`, all `q = q̇ = 0`, no-load flux, Φ = 0.
pub fn synchronous(p: &Params<f64>) -> State<f64> {
    let lay = Layout { planets: p.planets };
    let mut s = State::zero();
    s.y[OMEGA_C] = p.motor.circuit.omega_s / p.ratios.km;
    if p.design.motor.model == MotorModel::Dq {
        let psi = Motor::no_load_flux(&p.design.motor);
        for (k, v) in psi.iter().enumerate() {
            s.y[lay.flux(k)] = *v;
        }
    }
    s
}

/// Loaded start (MODEL.md §6, §9): the speeds of the steady slip, `q̇ = 0`, and the static
/// twists and compressions under the base load with the mean stiffness and no profile error:
/// `Ts = M0/Ks`, mesh force `F = Ts/(N·rbs)` on every mesh, `qr = −rbr·N·F/kθr`,
/// `qp = (rbr·qr − F/k̄I)/rbp`, `qs = (F/k̄E − rbp·qp)/rbs`, `qm = imp·(qs + Ts/kmpe)`,
/// `qd = −M0/kpd`. Φ = 0.
pub fn loaded(p: &Params<f64>) -> Result<State<f64>, NoSteadyState> {
    let omega_m = p.steady_motor_speed.ok_or_else(|| NoSteadyState {
        needed: p.load.m0 / p.ratios.km,
        breakdown: p.motor.steady_torque(p.motor.sk).unwrap_or(f64::NAN),
    })?;
    let lay = Layout { planets: p.planets };
    let m = &p.mech;
    let g = &p.design.planetary;
    let tc = p.load.m0;
    let ts = tc / m.ks;
    let f = ts / (p.planets as f64 * m.rbs);
    let qr = -m.rbr * p.planets as f64 * f / m.k_ring;
    let qp = (m.rbr * qr - f / g.k_pr) / m.rbp;
    let qs = (f / g.k_sp - m.rbp * qp) / m.rbs;
    let mut s = State::zero();
    s.y[OMEGA_C] = omega_m / m.km;
    s.y[lay.q(QM)] = m.i_mp * (qs + ts / m.k_mpe);
    s.y[lay.q(QS)] = qs;
    s.y[lay.q(QR)] = qr;
    s.y[lay.q(QD)] = -tc / m.k_pd;
    for n in 0..p.planets {
        s.y[lay.q(QP + n)] = qp;
    }
    if p.design.motor.model == MotorModel::Dq {
        let slip = p.motor.circuit.slip(omega_m);
        let psi = Motor::loaded_flux(&p.design.motor, slip);
        for (k, v) in psi.iter().enumerate() {
            s.y[lay.flux(k)] = *v;
        }
    }
    Ok(s)
}

/// The initial state of `start`.
pub fn initial_state(p: &Params<f64>, start: Start) -> Result<State<f64>, NoSteadyState> {
    match start {
        Start::Synchronous => Ok(synchronous(p)),
        Start::Loaded => loaded(p),
    }
}
