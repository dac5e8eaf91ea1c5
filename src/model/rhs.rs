//! The right-hand side of MODEL.md §6: every body's absolute torque and acceleration from the
//! deviations, the carrier's acceleration from its equation of §3, then `q̈j = αj − Kj·αc`.
//!
//! One call evaluates the forces and the derivative together, so that the state at the end of
//! a step is observed by the same evaluation that starts the next step (no extra work for
//! outputs and statistics).
//!
//! Every piecewise part (mesh branches, the table motor's interval, the load's speed floor)
//! is either found from the state or held as given (MODEL.md §10, issue 11 item 1): the
//! [`Branches`] an evaluation used come back with it, and a held evaluation says which of them
//! the state has left ([`Exits`]).

use super::branches::{Branches, Exits};
use super::equations::{motor_speed, shaft_torques, write_accelerations, Torques};
use super::load::StageTime;
use super::mesh::{evaluate_on as mesh, Hold, MeshBranch, MeshPosition, MeshState, ToothError};
use super::motor::{stator_currents, MotorLaw, OutsideTable};
use super::params::Params;
use super::planetary::MAX_PLANETS;
use super::real::{sin_cos_turns, Real, INV_TWO_PI};
use super::state::{Layout, State, MAX_DIM, OMEGA_C, PHI, QD, QP, QR, QS};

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
    /// The branches this evaluation was made on.
    pub branches: Branches<T>,
    /// The held branches the state has left (none for a natural evaluation).
    pub exits: Exits,
}

/// Which mesh of an instance: sun–planet (`ring = false`) or planet–ring of planet `planet`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MeshId {
    pub ring: bool,
    pub planet: usize,
}

/// One mesh's inputs at a state: its law, position, the two gears' tooth records, the
/// compression `δ` and its rate (MODEL.md §3, §6).
pub struct MeshInputs<'a, T> {
    pub law: &'a super::mesh::MeshLaw<T>,
    pub pos: MeshPosition<T>,
    pub teeth1: &'a [ToothError<T>],
    pub teeth2: &'a [ToothError<T>],
    pub delta: T,
    pub rate: T,
}

/// The inputs of mesh `id` at state `(phi_int, y)`: sun–planet `δ = rbs·qs + rbp·qp` at
/// position `frac(Φ) + zs·qs/2π + γs`, planet–ring `δ = rbr·qr − rbp·qp` at
/// `frac(Φ) − zp·qp/2π + γr` (MODEL.md §3).
#[inline(always)]
pub fn mesh_inputs<'a, T: Real>(p: &'a Params<T>, phi_int: i64, y: &[T; MAX_DIM], id: MeshId) -> MeshInputs<'a, T> {
    let m = &p.mech;
    let lay = Layout { planets: p.planets };
    let n = id.planet;
    let ph = &p.phasing[n];
    let (qp, qdp) = (y[lay.q(QP + n)], y[lay.qdot(QP + n)]);
    if id.ring {
        MeshInputs {
            law: &p.pr,
            pos: MeshPosition {
                phi_int,
                small: y[PHI] - m.zp_2pi * qp + p.gamma_r[n],
                offset1: ph.planet_ring_offset,
                offset2: ph.ring_offset,
            },
            teeth1: &p.teeth.planet_ring[n],
            teeth2: &p.teeth.ring,
            delta: m.rbr * y[lay.q(QR)] - m.rbp * qp,
            rate: m.rbr * y[lay.qdot(QR)] - m.rbp * qdp,
        }
    } else {
        MeshInputs {
            law: &p.sp,
            pos: MeshPosition {
                phi_int,
                small: y[PHI] + m.zs_2pi * y[lay.q(QS)] + p.gamma_s[n],
                offset1: ph.sun_offset,
                offset2: 0,
            },
            teeth1: &p.teeth.sun,
            teeth2: &p.teeth.planet_sun[n],
            delta: m.rbs * y[lay.q(QS)] + m.rbp * qp,
            rate: m.rbs * y[lay.qdot(QS)] + m.rbp * qdp,
        }
    }
}

/// Evaluates the model at state `(phi_int, y)` and stage time `time`, on the state's own
/// branches (`held = None`) or on `held`.
#[inline]
pub fn evaluate<T: Real>(
    p: &Params<T>,
    phi_int: i64,
    y: &[T; MAX_DIM],
    time: StageTime,
    held: Option<&Branches<T>>,
) -> Eval<T> {
    evaluation(p, phi_int, y, time, held)
}

/// The derivative and the table excursion of [`evaluate`], all an inner RK4 stage reads: the
/// evaluation is inlined, so its other fields (the mesh states, the held branches copied, about
/// 1.5 kB) are never stored (issue 12 item 3). The same operations as [`evaluate`], so the
/// same bits.
#[inline(always)]
pub fn stage_derivative<T: Real>(
    p: &Params<T>,
    phi_int: i64,
    y: &[T; MAX_DIM],
    time: StageTime,
    held: Option<&Branches<T>>,
) -> ([T; MAX_DIM], Option<OutsideTable>) {
    let e = evaluation(p, phi_int, y, time, held);
    (e.deriv, e.outside_table)
}

/// The body of [`evaluate`] and [`stage_derivative`].
#[inline(always)]
fn evaluation<T: Real>(
    p: &Params<T>,
    phi_int: i64,
    y: &[T; MAX_DIM],
    time: StageTime,
    held: Option<&Branches<T>>,
) -> Eval<T> {
    let m = &p.mech;
    let lay = Layout { planets: p.planets };
    let qd = |j: usize| y[lay.qdot(j)];
    let omega_c = y[OMEGA_C];

    // Shafts (MODEL.md §4, §6).
    let (sun_torque, carrier_torque) = shaft_torques(m, lay, y);

    // Motor (MODEL.md §1).
    let (omega_m, slip) = motor_speed(m, lay, y, p.motor.omega_s);
    let mut deriv = [T::zero(); MAX_DIM];
    let mut branches = held.copied().unwrap_or_else(Branches::new);
    let mut exits = Exits::default();
    let (motor_torque, isd, isq, outside_table) = match &p.motor.law {
        MotorLaw::Steady(law) => {
            let (torque, outside, segment, left) = law.torque(slip, omega_m, held.map(|b| b.table));
            branches.table = segment;
            exits.table = left;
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
        let e = eval_mesh(p, phi_int, y, MeshId { ring: false, planet: n }, held.map(|b| &b.sp[n]));
        (sp[n], branches.sp[n], exits.sp[n]) = (e.state, e.branch, e.exits);
        let i = eval_mesh(p, phi_int, y, MeshId { ring: true, planet: n }, held.map(|b| &b.pr[n]));
        (pr[n], branches.pr[n], exits.pr[n]) = (i.state, i.branch, i.exits);
        sum_e += sp[n].force;
        sum_i += pr[n].force;
        planet_torque[n] = m.rbp * (pr[n].force - sp[n].force);
    }

    // Drum load (MODEL.md §5): h(t) in f64 on the stage time, the rest in T.
    let (drum_load, floor, floor_left) = drum_load(p, phi_int, y, time, held.map(|b| b.floor));
    branches.floor = floor;
    exits.floor = floor_left;

    // Absolute torques and accelerations (MODEL.md §3, §4), then q̈ = α − K·αc (§6).
    let torques = Torques {
        motor: motor_torque,
        sun: sun_torque,
        carrier: carrier_torque,
        drum_load,
        sum_e,
        sum_i,
        planet: planet_torque,
    };
    write_accelerations(m, lay, y, &torques, &mut deriv);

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
        branches,
        exits,
    }
}

/// Mesh `id` at state `(phi_int, y)`, on its own branch or on `held`.
#[inline(always)]
fn eval_mesh<T: Real>(
    p: &Params<T>,
    phi_int: i64,
    y: &[T; MAX_DIM],
    id: MeshId,
    held: Option<&MeshBranch<T>>,
) -> super::mesh::MeshEval<T> {
    let i = mesh_inputs(p, phi_int, y, id);
    let hold = held.map_or(Hold::Natural, Hold::Held);
    mesh(i.law, &i.pos, i.teeth1, i.teeth2, i.delta, i.rate, hold)
}

/// `Md = M0·h(t)·(ωd0/max(ωd, 0.05·ωd0))^β + M0·apick·sin(npick·θd)` (MODEL.md §5), with the
/// drum angle `θd = 2π·Φ/zr + qd` formed from Φ's integer part reduced modulo `zr` first.
/// The floor is a branch (MODEL.md §10): engaged when `ωd < 0.05·ωd0`, or held as given.
/// The power is `libm`'s and the sine [`sin_cos_turns`] (the same bits on every platform).
/// Returns the load, whether the floor is engaged, and whether a held floor has been left.
#[inline]
fn drum_load<T: Real>(
    p: &Params<T>,
    phi_int: i64,
    y: &[T; MAX_DIM],
    time: StageTime,
    held_floor: Option<bool>,
) -> (T, bool, bool) {
    let l = &p.load_law;
    let lay = Layout { planets: p.planets };
    let base = T::of(p.load.m0 * p.load.hardness(time));
    let (speed_factor, floor, left) = if l.beta == T::zero() {
        (T::one(), false, false)
    } else {
        let omega_d = y[OMEGA_C] + y[lay.qdot(QD)];
        let below = omega_d < l.omega_floor;
        let floor = held_floor.unwrap_or(below);
        let speed = if floor { l.omega_floor } else { omega_d };
        (
            (l.omega_d0 / speed).pow(l.beta),
            floor,
            held_floor.is_some() && floor != below,
        )
    };
    let ripple = if l.pick == T::zero() {
        T::zero()
    } else {
        let cycles = T::of(phi_int.rem_euclid(l.zr) as f64) + y[PHI];
        let theta_d = p.mech.two_pi_zr * cycles + y[lay.q(QD)];
        l.pick * sin_cos_turns(l.n_pick * theta_d * T::of(INV_TWO_PI)).0
    };
    (base * speed_factor + ripple, floor, left)
}

/// Evaluates the model at a state on its own branches (convenience over [`evaluate`]).
#[inline]
pub fn evaluate_state<T: Real>(p: &Params<T>, s: &State<T>, time: StageTime) -> Eval<T> {
    evaluate(p, s.phi_int, &s.y, time, None)
}
