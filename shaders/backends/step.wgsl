// CPU twin: src/backends/cpu/step.rs — one fixed-step classical RK4 step (MODEL.md §6). The
// first stage is passed in: it is the evaluation at the start of the step, which the dispatch
// loop (`advance`, shaders/backends/run.wgsl) also observes, so the end-of-step state that
// the statistics and the fatigue counts see costs no extra evaluation.

/// `y + h·k`, as eight vec4s (components past the layout are zero and stay zero).
fn axpy(y: Vector, h: real, k: Vector) -> Vector {
    return Vector(
        y[0] + h * k[0],
        y[1] + h * k[1],
        y[2] + h * k[2],
        y[3] + h * k[3],
        y[4] + h * k[4],
        y[5] + h * k[5],
        y[6] + h * k[6],
        y[7] + h * k[7],
    );
}

/// `y + d`, as eight vec4s.
fn add(y: Vector, d: Vector) -> Vector {
    return Vector(y[0] + d[0], y[1] + d[1], y[2] + d[2], y[3] + d[3], y[4] + d[4], y[5] + d[5], y[6] + d[6], y[7] + d[7]);
}

/// Four components of the RK4 increment `dt/6·(k1 + 2(k2 + k3) + k4)`.
fn rk4_combination(sixth: real, a: vec4<real>, b: vec4<real>, c: vec4<real>, d: vec4<real>) -> vec4<real> {
    return sixth * (a + real(2) * (b + c) + d);
}

/// The state after a step: the vector and the renormalised phase.
struct Stepped {
    y: Vector,
    phase: Phase,
}

/// Advances `(phase, y)` from step `n` to `n + 1`; `k1` is the evaluation at `(y, n)`, the
/// load read from pulse `cursor` on; `rk4_step`.
fn rk4_step(p: InstanceParams, phase: Phase, y: Vector, n: u32, k1: Eval, cursor: u32) -> Stepped {
    let dt = p.dt;
    let half = real(0.5) * dt;
    let mid = StageTime(i32(n), real(0.5));
    let k2 = evaluate(p, phase.cycles, axpy(y, half, k1.deriv), mid, cursor);
    let k3 = evaluate(p, phase.cycles, axpy(y, half, k2.deriv), mid, cursor);
    let k4 = evaluate(p, phase.cycles, axpy(y, dt, k3.deriv), StageTime(i32(n) + 1, real(0)), cursor);
    let sixth = dt / real(6);
    let a = k1.deriv;
    let b = k2.deriv;
    let c = k3.deriv;
    let d = k4.deriv;
    let increment = Vector(
        rk4_combination(sixth, a[0], b[0], c[0], d[0]),
        rk4_combination(sixth, a[1], b[1], c[1], d[1]),
        rk4_combination(sixth, a[2], b[2], c[2], d[2]),
        rk4_combination(sixth, a[3], b[3], c[3], d[3]),
        rk4_combination(sixth, a[4], b[4], c[4], d[4]),
        rk4_combination(sixth, a[5], b[5], c[5], d[5]),
        rk4_combination(sixth, a[6], b[6], c[6], d[6]),
        rk4_combination(sixth, a[7], b[7], c[7], d[7]),
    );
    var next = Stepped(add(y, increment), advance_phase(phase, increment[0].x));
    next.y[0].x = phase_fraction(next.phase);
    return next;
}
