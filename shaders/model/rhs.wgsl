// CPU twin: src/model/rhs.rs — the right-hand side of MODEL.md §6: every body's absolute
// torque and acceleration from the deviations, the carrier's acceleration from its equation
// of §3, then q̈j = αj − Kj·αc. One call evaluates the forces and the derivative together, so
// the state at the end of a step is observed by the evaluation that starts the next step.
// Every piecewise part (mesh branches, the load's speed floor) is found from the state or held
// as given (MODEL.md §10), and a held evaluation says which parts the state has left.

/// Every branch an evaluation is made on; `Branches` in src/model/branches.rs (no table
/// motor on the GPU).
struct Branches {
    sp: array<MeshBranch, MAX_PLANETS>,
    pr: array<MeshBranch, MAX_PLANETS>,
    // The load's speed floor is engaged (β ≠ 0).
    floor: u32,
    pad: u32,
}

/// Which held branches a state has left; `Exits`. Planet k's sun–planet mesh mask is in bits
/// 0–15 of `mesh[k]`, its planet–ring mesh mask in bits 16–31.
struct Exits {
    mesh: array<u32, MAX_PLANETS>,
    floor: u32,
    any: u32,
}

/// Forces, torques and the state derivative at one instant; `Eval`.
struct Eval {
    // Motor speed Θ̇m = Km·ωc + q̇m and drum speed Θ̇d = ωc + q̇d, rad/s.
    omega_m: real,
    omega_d: real,
    slip: real,
    // Electromagnetic torque Mm, sun- and carrier-shaft torques Ts, Tc, drum load Md, N·m.
    motor_torque: real,
    sun_torque: real,
    carrier_torque: real,
    drum_load: real,
    // Stator current (isd, isq) of the d-q model, A (zero for steady-state motors).
    isd: real,
    isq: real,
    // ΣFE and ΣFI over planets 1…N in order, N.
    sum_sp: real,
    sum_pr: real,
    sp: array<MeshState, MAX_PLANETS>,
    pr: array<MeshState, MAX_PLANETS>,
    deriv: Vector,
    branches: Branches,
    exits: Exits,
}

/// Sets component `i` of `v`.
fn set_component(v: ptr<function, Vector>, i: u32, value: real) {
    (*v)[i >> 2u][i & 3u] = value;
}

/// The inputs of one mesh at a state: position, compression and its rate; `MeshInputs`.
struct MeshInputs {
    pos: MeshPosition,
    delta: real,
    rate: real,
}

/// Mesh `ring` (0: sun–planet, 1: planet–ring) of planet `n` at state `(phi_int, y)`;
/// `mesh_inputs`.
fn mesh_inputs(p: InstanceParams, phi_int: i32, y: ptr<function, Vector>, ring: bool, n: u32) -> MeshInputs {
    let m = p.mech;
    var gamma_s = p.gamma_s;
    var gamma_r = p.gamma_r;
    var sun_offset = p.sun_offset;
    var ring_offset = p.ring_offset;
    let qp = component(y, q_index(QP + n));
    let qdp = component(y, qdot_index(QP + n));
    let sun_base = p.teeth_base;
    let ring_base = sun_base + p.zs;
    let planet_sun_base = ring_base + p.zr;
    let planet_ring_base = planet_sun_base + p.planets * p.zp;
    if (ring) {
        let q_r = component(y, q_index(QR));
        let qd_r = component(y, qdot_index(QR));
        let pos = MeshPosition(
            phi_int,
            component(y, PHI) - m.zp_2pi * qp + gamma_r[n],
            planet_ring_base + n * p.zp,
            p.zp,
            p.planet_ring_offset,
            ring_base,
            p.zr,
            ring_offset[n],
        );
        return MeshInputs(pos, m.rbr * q_r - m.rbp * qp, m.rbr * qd_r - m.rbp * qdp);
    }
    let q_s = component(y, q_index(QS));
    let qd_s = component(y, qdot_index(QS));
    let pos = MeshPosition(
        phi_int,
        component(y, PHI) + m.zs_2pi * q_s + gamma_s[n],
        sun_base,
        p.zs,
        sun_offset[n],
        planet_sun_base + n * p.zp,
        p.zp,
        0,
    );
    return MeshInputs(pos, m.rbs * q_s + m.rbp * qp, m.rbs * qd_s + m.rbp * qdp);
}

/// Evaluates the model at state `(phi_int, y)` and stage time `time`, the load from pulse
/// `cursor` on (MODEL.md §2–§6), on the state's own branches (`natural`) or on `held`;
/// `evaluate`.
fn evaluate(p: InstanceParams, phi_int: i32, y_in: Vector, time: StageTime, cursor: u32, held: Branches, natural: bool) -> Eval {
    let m = p.mech;
    // Arrays indexed by planet are read through variables (see `component`).
    var y = y_in;
    var branches = held;
    var exits: Exits;
    let omega_c = component(&y, OMEGA_C);
    let q_m = component(&y, q_index(QM));
    let q_s = component(&y, q_index(QS));
    let q_r = component(&y, q_index(QR));
    let q_d = component(&y, q_index(QD));
    let qd_m = component(&y, qdot_index(QM));
    let qd_s = component(&y, qdot_index(QS));
    let qd_r = component(&y, qdot_index(QR));
    let qd_d = component(&y, qdot_index(QD));

    // Shafts (MODEL.md §4, §6): sun twist qm/imp − qs, drum twist −qd.
    let sun_torque = m.k_mpe * (q_m / m.i_mp - q_s) + m.c_mpe * (qd_m / m.i_mp - qd_s);
    let carrier_torque = -(m.k_pd * q_d + m.c_pd * qd_d);

    // Motor (MODEL.md §1).
    let omega_m = m.km * omega_c + qd_m;
    let slip = (p.motor.omega_s - omega_m) / p.motor.omega_s;
    var deriv: Vector;
    var motor_torque: real;
    var is = vec2<real>(real(0), real(0));
    if (p.motor.kind == MOTOR_DQ) {
        let psi = vec4<real>(
            component(&y, flux_index(0u)),
            component(&y, flux_index(1u)),
            component(&y, flux_index(2u)),
            component(&y, flux_index(3u)),
        );
        let rates = dq_derivatives(p.motor, psi, omega_m);
        set_component(&deriv, flux_index(0u), rates.dpsi.x);
        set_component(&deriv, flux_index(1u), rates.dpsi.y);
        set_component(&deriv, flux_index(2u), rates.dpsi.z);
        set_component(&deriv, flux_index(3u), rates.dpsi.w);
        motor_torque = rates.torque;
        is = stator_currents(p.motor, psi);
    } else {
        motor_torque = steady_torque(p.motor, slip);
    }

    // Meshes (MODEL.md §2, §3, §6).
    var sp: array<MeshState, MAX_PLANETS>;
    var pr: array<MeshState, MAX_PLANETS>;
    var sum_e = real(0);
    var sum_i = real(0);
    var planet_torque: array<real, MAX_PLANETS>;
    var any_exit = 0u;
    for (var n = 0u; n < p.planets; n++) {
        let ie = mesh_inputs(p, phi_int, &y, false, n);
        let e = evaluate_mesh(p.sp, ie.pos, ie.delta, ie.rate, branches.sp[n], natural);
        let ii = mesh_inputs(p, phi_int, &y, true, n);
        let i = evaluate_mesh(p.pr, ii.pos, ii.delta, ii.rate, branches.pr[n], natural);
        sp[n] = e.state;
        pr[n] = i.state;
        branches.sp[n] = e.branch;
        branches.pr[n] = i.branch;
        exits.mesh[n] = e.exits | (i.exits << 16u);
        any_exit |= exits.mesh[n];
        sum_e += sp[n].force;
        sum_i += pr[n].force;
        planet_torque[n] = m.rbp * (pr[n].force - sp[n].force);
    }

    // Drum load (MODEL.md §5).
    let load = drum_load(p, phi_int, &y, time, cursor, branches.floor, natural);
    branches.floor = load.floor;
    exits.floor = load.left;
    exits.any = select(0u, 1u, any_exit != 0u || load.left != 0u);

    // Absolute torques and accelerations (MODEL.md §3, §4), then q̈ = α − K·αc (§6).
    let alpha_c = (m.rc_cos * (sum_e + sum_i) - carrier_torque) / m.j_carrier;
    let alpha_m = (motor_torque - sun_torque / m.i_mp) / m.j_mpe;
    let alpha_s = (sun_torque - m.rbs * sum_e) / m.j_s;
    let alpha_r = (-m.rbr * sum_i - m.k_ring * q_r - m.c_ring * qd_r) / m.j_r;
    let alpha_d = (carrier_torque - load.value) / m.j_d;

    set_component(&deriv, PHI, m.zr_2pi * omega_c);
    set_component(&deriv, OMEGA_C, alpha_c);
    // q̇ → the derivatives of q: components Q0 + j ← Q0 + NQ + j, j = 0 … NQ − 1, as whole
    // vec4s (NQ = 12 is three of them); planets past N have q̇ = 0 and stay at rest.
    deriv[0] = vec4<real>(deriv[0].x, deriv[0].y, y[3].z, y[3].w);
    deriv[1] = y[4];
    deriv[2] = y[5];
    deriv[3] = vec4<real>(y[6].x, y[6].y, deriv[3].z, deriv[3].w);
    set_component(&deriv, qdot_index(QM), alpha_m - m.km * alpha_c);
    set_component(&deriv, qdot_index(QS), alpha_s - m.ks * alpha_c);
    set_component(&deriv, qdot_index(QR), alpha_r);
    set_component(&deriv, qdot_index(QD), alpha_d - alpha_c);
    for (var n = 0u; n < p.planets; n++) {
        set_component(&deriv, qdot_index(QP + n), planet_torque[n] / m.j_p - m.kp * alpha_c);
    }

    return Eval(
        omega_m,
        omega_c + qd_d,
        slip,
        motor_torque,
        sun_torque,
        carrier_torque,
        load.value,
        is.x,
        is.y,
        sum_e,
        sum_i,
        sp,
        pr,
        deriv,
        branches,
        exits,
    );
}

/// The drum load with its floor branch: engaged, and whether a held floor was left.
struct LoadEval {
    value: real,
    floor: u32,
    left: u32,
}

/// `Md = M0·h(t)·(ωd0/max(ωd, 0.05·ωd0))^β + M0·apick·sin(npick·θd)` (MODEL.md §5), with the
/// drum angle `θd = 2π·Φ/zr + qd` formed from Φ's integer part reduced modulo zr first. The
/// floor is a branch (MODEL.md §10): engaged when `ωd < 0.05·ωd0`, or held. The power is
/// taken in f32 (there is none in f64); the sine is `sin_cos_turns`. `drum_load`.
fn drum_load(p: InstanceParams, phi_int: i32, y: ptr<function, Vector>, time: StageTime, cursor: u32, held_floor: u32, natural: bool) -> LoadEval {
    let l = p.load;
    let base = l.m0 * hardness(l, cursor, time);
    var speed_factor = real(1);
    var floor = 0u;
    var left = 0u;
    if (l.beta != real(0)) {
        let omega_d = component(y, OMEGA_C) + component(y, qdot_index(QD));
        let below = select(0u, 1u, omega_d < l.omega_floor);
        floor = select(held_floor, below, natural);
        left = select(0u, select(0u, 1u, floor != below), !natural);
        let speed = select(omega_d, l.omega_floor, floor != 0u);
        speed_factor = real(pow(f32(l.omega_d0 / speed), f32(l.beta)));
    }
    var ripple = real(0);
    if (l.pick != real(0)) {
        let cycles = real(rem_euclid(phi_int, u32(l.zr))) + component(y, PHI);
        let theta_d = p.mech.two_pi_zr * cycles + component(y, q_index(QD));
        ripple = l.pick * sin_cos_turns(l.n_pick * theta_d * INV_TWO_PI).x;
    }
    return LoadEval(base * speed_factor + ripple, floor, left);
}
