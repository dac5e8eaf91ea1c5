// CPU twin: src/model/params.rs — everything the right-hand side needs, derived once per
// instance on the host from `Params<f64>` and rounded to `real` (MODEL.md §1–§6). The host
// twins of these structs are the `#[repr(C)]` structs of src/backends/gpu/layout.rs; a test
// checks their sizes and offsets by reflection.

/// Constants of the mechanics (MODEL.md §3, §4, §6); `Mechanics` in params.rs.
struct Mechanics {
    i_mp: real,
    // Kinematic ratios Km, Ks, Kp (MODEL.md §6).
    km: real,
    ks: real,
    kp: real,
    rbs: real,
    rbp: real,
    rbr: real,
    // rc·cos α, taken as rbs + rbp.
    rc_cos: real,
    j_mpe: real,
    j_s: real,
    j_p: real,
    j_r: real,
    // Jc + N·mp·rc².
    j_carrier: real,
    j_d: real,
    k_mpe: real,
    c_mpe: real,
    k_pd: real,
    c_pd: real,
    k_ring: real,
    c_ring: real,
    // zs/2π, zp/2π, zr/2π: rad → mesh cycles.
    zs_2pi: real,
    zp_2pi: real,
    zr_2pi: real,
    // 2π/zr: mesh cycles → carrier rad.
    two_pi_zr: real,
}

/// `MotorLaw` of the circuit, Kloss or d-q motor (`kind` MOTOR_CIRCUIT, MOTOR_KLOSS or
/// MOTOR_DQ; MODEL.md §1), with the circuit constants the circuit motor's currents need;
/// `Motor` in motor.rs.
struct MotorLaw {
    // Synchronous speed ωs, rad/s.
    omega_s: real,
    // Breakdown slip of the characteristic in use (stall, MODEL.md §9).
    sk_stall: real,
    // SteadyLaw::Circuit: Mm = c·s / ((Rth·s + Rr)² + s²·x²).
    c: real,
    rth: real,
    rr: real,
    x: real,
    // SteadyLaw::Kloss: Mm = 2·Mk·sk·s / (s² + sk²).
    mk: real,
    sk: real,
    // DqLaw: u_sd = √2·U, Rs, ωe, p, Lr/D, Lm/D, Ls/D (Rr is `rr`).
    u_sd: real,
    rs: real,
    omega_e: real,
    p: real,
    lr_d: real,
    lm_d: real,
    ls_d: real,
    // Circuit: U (rms), Xls, Xlr, Xm for the circuit motor's stator current (§1a).
    u: real,
    xls: real,
    xlr: real,
    xm: real,
    kind: u32,
    has_currents: u32,
}

/// One mesh kind, shared by its N meshes (MODEL.md §2); `MeshLaw` in mesh.rs.
struct MeshLaw {
    inv_eps: real,
    // Peak single-pair stiffness k̂ and mean mesh stiffness k̄, N/m.
    k_hat: real,
    k_mean: real,
    shape_a: real,
    // Tip relief length ξr (0: none).
    relief: real,
    // Mesh damping cm, N·s/m, and cm/k̄, s.
    c_mesh: real,
    c_over_k: real,
    // Backlash b, m, used when has_backlash ≠ 0.
    backlash: real,
    // Tooth pairs ceil(ε).
    pairs: u32,
    has_backlash: u32,
    mean_variant: u32,
    pad: u32,
}

/// Drum load constants (MODEL.md §5); `LoadLaw` in params.rs, with this instance's slice of
/// the pulse buffer (sorted by start).
struct LoadLaw {
    m0: real,
    beta: real,
    omega_d0: real,
    omega_floor: real,
    // M0·apick.
    pick: real,
    n_pick: real,
    zr: i32,
    pulse_first: u32,
    pulse_count: u32,
    pad: u32,
}

/// The values the statistics accumulate deviations from (the loaded steady state of the
/// circuit, MODEL.md §1a, §6), so that no f32 sum meets ~155 rad/s.
struct StatReference {
    motor_speed: real,
    drum_speed: real,
    motor_torque: real,
    sun_torque: real,
    // Static mesh force per mesh, N.
    force: real,
    current_amp: real,
    isd: real,
    pad: real,
}

/// One instance's parameters; `Params` in params.rs.
struct InstanceParams {
    mech: Mechanics,
    motor: MotorLaw,
    sp: MeshLaw,
    pr: MeshLaw,
    load: LoadLaw,
    reference: StatReference,
    // Mesh phases γsn, γrn, mesh cycles (MODEL.md §3).
    gamma_s: array<real, MAX_PLANETS>,
    gamma_r: array<real, MAX_PLANETS>,
    // Divergence bound on every compression, m.
    max_compression: real,
    // Time step, s.
    dt: real,
    // Tooth offsets (Phasing): sun at the sun mesh, ring at the ring mesh, planet at the ring mesh.
    sun_offset: array<i32, MAX_PLANETS>,
    ring_offset: array<i32, MAX_PLANETS>,
    planet_ring_offset: i32,
    planets: u32,
    zs: u32,
    zp: u32,
    zr: u32,
    // First entry of this instance's tooth tables: sun, ring, planet n at its sun mesh, planet
    // n at its ring mesh (n = 0 … N−1), in that order.
    teeth_base: u32,
}
