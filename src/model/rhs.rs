//! The right-hand side of MODEL.md §6: every body's absolute torque and acceleration from the
//! deviations, the carrier's acceleration from its equation of §3, then `q̈j = αj − Kj·αc`.
//!
//! One call evaluates the forces and the derivative together, so that the state at the end of
//! a step is observed by the same evaluation that starts the next step (no extra work for
//! outputs and statistics).

use super::load::StageTime;
use super::mesh::{evaluate as mesh, MeshPosition, MeshState};
use super::motor::{stator_currents, MotorLaw, OutsideTable};
use super::params::Params;
use super::planetary::MAX_PLANETS;
use super::real::Real;
use super::state::{Layout, State, MAX_DIM, OMEGA_C, PHI, QD, QM, QP, QR, QS};

/// Forces, torques and the state derivative at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Eval<T> {
    /// Motor speed `Θ̇m = Km·ωc + q̇m`, rad/s.
    pub omega_m: T,
    /// Drum speed `Θ̇d = ωc + q̇d`, rad/s.
    pub omega_d: T,
    /// Slip `(ωs − ωm)/ωs`.
    pub slip: T,
    /// Electromagnetic torque `Mm`, N·m.
    pub motor_torque: T,
    /// Sun-shaft torque `Ts` (damping included), N·m (MODEL.md §4).
    pub sun_torque: T,
    /// Carrier-shaft torque `Tc` (damping included), N·m.
    pub carrier_torque: T,
    /// Drum load `Md`, N·m.
    pub drum_load: T,
    /// Stator current `(isd, isq)` of the d-q model, A (zero for steady-state motors).
    pub isd: T,
    pub isq: T,
    /// Sun–planet and planet–ring meshes of planets 1…N.
    pub sp: [MeshState<T>; MAX_PLANETS],
    pub pr: [MeshState<T>; MAX_PLANETS],
    /// Set when a table motor was asked for a speed outside its table.
    pub outside_table: Option<OutsideTable>,
    /// The state derivative.
    pub deriv: [T; MAX_DIM],
}

/// Evaluates the model at state `(phi_int, y)` and stage time `time`.
#[inline]
pub fn evaluate<T: Real>(p: &Params<T>, phi_int: i64, y: &[T; MAX_DIM], time: StageTime) -> Eval<T> {
    let m = &p.mech;
    let lay = Layout { planets: p.planets };
    let q = |j: usize| y[lay.q(j)];
    let qd = |j: usize| y[lay.qdot(j)];
    let omega_c = y[OMEGA_C];

    // Shafts (MODEL.md §4, §6): sun twist qm/imp − qs, drum twist −qd.
    let sun_torque = m.k_mpe * (q(QM) / m.i_mp - q(QS)) + m.c_mpe * (qd(QM) / m.i_mp - qd(QS));
    let carrier_torque = -(m.k_pd * q(QD) + m.c_pd * qd(QD));

    // Motor (MODEL.md §1).
    let omega_m = m.km * omega_c + qd(QM);
    let slip = (p.motor.omega_s - omega_m) / p.motor.omega_s;
    let mut deriv = [T::zero(); MAX_DIM];
    let (motor_torque, isd, isq, outside_table) = match &p.motor.law {
        MotorLaw::Steady(law) => {
            let (torque, outside) = law.torque(slip, omega_m);
            (torque, T::zero(), T::zero(), outside)
        }
        MotorLaw::Dq(law) => {
            let psi = [y[lay.flux(0)], y[lay.flux(1)], y[lay.flux(2)], y[lay.flux(3)]];
            let (dpsi, torque) = law.derivatives(&psi, omega_m);
            for (k, v) in dpsi.iter().enumerate() {
                deriv[lay.flux(k)] = *v;
            }
            let (isd, isq) = stator_currents(law, &psi);
            (torque, isd, isq, None)
        }
    };

    // Meshes (MODEL.md §2, §3, §6).
    let mut sp = [MeshState::default(); MAX_PLANETS];
    let mut pr = [MeshState::default(); MAX_PLANETS];
    let (mut sum_e, mut sum_i) = (T::zero(), T::zero());
    let mut planet_torque = [T::zero(); MAX_PLANETS];
    for n in 0..p.planets {
        let ph = &p.phasing[n];
        let qp = q(QP + n);
        let delta_e = m.rbs * q(QS) + m.rbp * qp;
        let rate_e = m.rbs * qd(QS) + m.rbp * qd(QP + n);
        let pos_e = MeshPosition {
            phi_int,
            small: y[PHI] + m.zs_2pi * q(QS) + p.gamma_s[n],
            offset1: ph.sun_offset,
            offset2: 0,
        };
        sp[n] = mesh(&p.sp, &pos_e, &p.teeth.sun, &p.teeth.planet_sun[n], delta_e, rate_e);
        let delta_i = m.rbr * q(QR) - m.rbp * qp;
        let rate_i = m.rbr * qd(QR) - m.rbp * qd(QP + n);
        let pos_i = MeshPosition {
            phi_int,
            small: y[PHI] - m.zp_2pi * qp + p.gamma_r[n],
            offset1: ph.planet_ring_offset,
            offset2: ph.ring_offset,
        };
        pr[n] = mesh(&p.pr, &pos_i, &p.teeth.planet_ring[n], &p.teeth.ring, delta_i, rate_i);
        sum_e += sp[n].force;
        sum_i += pr[n].force;
        planet_torque[n] = m.rbp * (pr[n].force - sp[n].force);
    }

    // Drum load (MODEL.md §5): h(t) in f64 on the stage time, the rest in T.
    let drum_load = drum_load(p, phi_int, y, time);

    // Absolute torques and accelerations (MODEL.md §3, §4), then q̈ = α − K·αc (§6).
    let alpha_c = (m.rc_cos * (sum_e + sum_i) - carrier_torque) / m.j_carrier;
    let alpha_m = (motor_torque - sun_torque / m.i_mp) / m.j_mpe;
    let alpha_s = (sun_torque - m.rbs * sum_e) / m.j_s;
    let alpha_r = (-m.rbr * sum_i - m.k_ring * q(QR) - m.c_ring * qd(QR)) / m.j_r;
    let alpha_d = (carrier_torque - drum_load) / m.j_d;

    deriv[PHI] = m.zr_2pi * omega_c;
    deriv[OMEGA_C] = alpha_c;
    for j in 0..lay.nq() {
        deriv[lay.q(j)] = qd(j);
    }
    deriv[lay.qdot(QM)] = alpha_m - m.km * alpha_c;
    deriv[lay.qdot(QS)] = alpha_s - m.ks * alpha_c;
    deriv[lay.qdot(QR)] = alpha_r;
    deriv[lay.qdot(QD)] = alpha_d - alpha_c;
    for n in 0..p.planets {
        deriv[lay.qdot(QP + n)] = planet_torque[n] / m.j_p - m.kp * alpha_c;
    }

    Eval {
        omega_m,
        omega_d: omega_c + qd(QD),
        slip,
        motor_torque,
        sun_torque,
        carrier_torque,
        drum_load,
        isd,
        isq,
        sp,
        pr,
        outside_table,
        deriv,
    }
}

/// `Md = M0·h(t)·(ωd0/max(ωd, 0.05·ωd0))^β + M0·apick·sin(npick·θd)` (MODEL.md §5), with the
/// drum angle `θd = 2π·Φ/zr + qd` formed from Φ's integer part reduced modulo `zr` first.
#[inline]
fn drum_load<T: Real>(p: &Params<T>, phi_int: i64, y: &[T; MAX_DIM], time: StageTime) -> T {
    let l = &p.load_law;
    let lay = Layout { planets: p.planets };
    let base = T::of(p.load.m0 * p.load.hardness(time));
    let speed_factor = if l.beta == T::zero() {
        T::one()
    } else {
        let omega_d = y[OMEGA_C] + y[lay.qdot(QD)];
        (l.omega_d0 / omega_d.max(l.omega_floor)).powf(l.beta)
    };
    let ripple = if l.pick == T::zero() {
        T::zero()
    } else {
        let cycles = T::of(phi_int.rem_euclid(l.zr) as f64) + y[PHI];
        let theta_d = p.mech.two_pi_zr * cycles + y[lay.q(QD)];
        l.pick * (l.n_pick * theta_d).sin()
    };
    base * speed_factor + ripple
}

/// Evaluates the model at a state (convenience over [`evaluate`]).
#[inline]
pub fn evaluate_state<T: Real>(p: &Params<T>, s: &State<T>, time: StageTime) -> Eval<T> {
    evaluate(p, s.phi_int, &s.y, time)
}
