// CPU twin: src/model/motor.rs — the per-stage motor laws (MODEL.md §1): the circuit's
// stator current, the steady-state characteristics, the dynamic d-q model. Complex numbers
// are vec2<real> (re, im).

fn complex_mul(a: vec2<real>, b: vec2<real>) -> vec2<real> {
    return vec2<real>(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
}

fn complex_div(a: vec2<real>, b: vec2<real>) -> vec2<real> {
    let d = b.x * b.x + b.y * b.y;
    return vec2<real>((a.x * b.x + a.y * b.y) / d, (a.y * b.x - a.x * b.y) / d);
}

/// Rotor branch admittance `1/(Rr/s + jXlr) = s/(Rr + j·s·Xlr)`, S (finite at s = 0);
/// `Circuit::rotor_admittance`.
fn rotor_admittance(m: MotorLaw, s: real) -> vec2<real> {
    return complex_div(vec2<real>(s, real(0)), vec2<real>(m.rr, s * m.xlr));
}

/// Peak stator current space vector `isd + j·isq = √2·Is` at slip `s`, A (MODEL.md §1a, §1b),
/// from the T-equivalent circuit with the voltage phasor real; `Circuit::currents` and
/// `Circuit::stator_current_dq`.
fn stator_current_dq(m: MotorLaw, s: real) -> vec2<real> {
    let y_par = vec2<real>(real(0), real(-1) / m.xm) + rotor_admittance(m, s);
    let z = vec2<real>(m.rs, m.xls) + complex_div(vec2<real>(real(1), real(0)), y_par);
    let is = complex_div(vec2<real>(m.u, real(0)), z);
    return is * real(1.4142135623730951);
}

/// Steady-state torque at slip `s`, N·m (MODEL.md §1a): the circuit's Thévenin form or Kloss;
/// `SteadyLaw::torque`.
fn steady_torque(m: MotorLaw, s: real) -> real {
    if (m.kind == MOTOR_KLOSS) {
        return real(2) * m.mk * m.sk * s / (s * s + m.sk * m.sk);
    }
    let a = m.rth * s + m.rr;
    let b = s * m.x;
    return m.c * s / (a * a + b * b);
}

/// Stator currents `(isd, isq)` from the fluxes `(ψsd, ψsq, ψrd, ψrq)`, A:
/// `is = (Lr·ψs − Lm·ψr)/D`.
fn stator_currents(m: MotorLaw, psi: vec4<real>) -> vec2<real> {
    return vec2<real>(m.lr_d * psi.x - m.lm_d * psi.z, m.lr_d * psi.y - m.lm_d * psi.w);
}

/// Flux derivatives and electromagnetic torque of the d-q model.
struct DqRates {
    dpsi: vec4<real>,
    torque: real,
}

/// Flux derivatives and torque at motor speed `omega_m` (MODEL.md §1b); `DqLaw::derivatives`.
fn dq_derivatives(m: MotorLaw, psi: vec4<real>, omega_m: real) -> DqRates {
    let is = stator_currents(m, psi);
    let ird = m.ls_d * psi.z - m.lm_d * psi.x;
    let irq = m.ls_d * psi.w - m.lm_d * psi.y;
    let slip_w = m.omega_e - m.p * omega_m;
    let d = vec4<real>(
        m.u_sd - m.rs * is.x + m.omega_e * psi.y,
        -m.rs * is.y - m.omega_e * psi.x,
        -m.rr * ird + slip_w * psi.w,
        -m.rr * irq - slip_w * psi.z,
    );
    let torque = real(1.5) * m.p * (psi.x * is.y - psi.y * is.x);
    return DqRates(d, torque);
}
