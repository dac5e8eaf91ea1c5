// CPU twin: src/backends/cpu/step.rs — one fixed-step classical RK4 step (MODEL.md §6); and
// the entry point, which does for a bounded number of steps what `Integrator::step` and
// `run_case` do on the CPU: step, test for divergence, record the statistics, the fatigue
// counts when the chunk asks for them (and the rows of a time series).
//
// The first stage of a step is the evaluation at its start, made at one place in the loop for
// every state, also the first of a dispatch: it is recomputed from the stored state, so the
// result does not depend on where a dispatch ends.
//
// Loop budget: lavapipe silently ends every loop of an invocation after 65 535 passes counted
// over all its loops. The host sizes `steps_per_dispatch` from the worst-case passes per step
// (src/backends/gpu/budget.rs), and `budget_probe` detects an exhausted budget afterwards.

/// What one dispatch does; written by the host before each block of dispatches.
struct Control {
    window: Window,
    // Instances in the chunk.
    count: u32,
    steps_per_dispatch: u32,
    // No instance steps past this state index in this block of dispatches.
    n_stop: u32,
    // Record a row every `record_every` states (0: no rows); row r holds state
    // (row_base + r)·record_every, for r < row_count.
    record_every: u32,
    row_base: u32,
    row_count: u32,
    // Passes of `budget_probe` (2; a uniform so that the driver cannot unroll the loop).
    probe_passes: u32,
    pad: u32,
}

/// Whether this pipeline counts fatigue (`shaders/fatigue/record.wgsl`). A pipeline constant rather than a
/// uniform: lavapipe runs a branch no lane takes with every lane masked off, each of its
/// loops for one pass, so a uniform switch would spend the fatigue code's loop passes (and
/// time) in every run without it.
override FATIGUE: bool = false;

@group(0) @binding(0) var<storage, read> instances: array<InstanceParams>;
@group(0) @binding(3) var<storage, read_write> states: array<InstanceState>;
@group(0) @binding(4) var<storage, read_write> accumulators: array<Accumulator>;
@group(0) @binding(5) var<uniform> control: Control;
@group(0) @binding(6) var<storage, read_write> rows: array<ObservationRow>;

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

/// Whether any component of the state is infinite or NaN (`Integrator::step`).
fn state_nonfinite(y: Vector) -> bool {
    return any_nonfinite(y[0]) || any_nonfinite(y[1]) || any_nonfinite(y[2]) || any_nonfinite(y[3])
        || any_nonfinite(y[4]) || any_nonfinite(y[5]) || any_nonfinite(y[6]) || any_nonfinite(y[7]);
}

/// Whether a compression is beyond the bound or not finite (`run_case`).
fn compression_exceeded(p: InstanceParams, e: Eval) -> bool {
    var sp = e.sp;
    var pr = e.pr;
    for (var k = 0u; k < p.planets; k++) {
        let a = sp[k].compression;
        let b = pr[k].compression;
        if (is_nonfinite(a) || is_nonfinite(b) || abs(a) > p.max_compression || abs(b) > p.max_compression) {
            return true;
        }
    }
    return false;
}

/// Writes the row of state `n` when it is one to record and falls in this block's rows.
fn write_row(n: u32, o: Observed, e: Eval) {
    if (control.record_every == 0u || n % control.record_every != 0u) {
        return;
    }
    let r = n / control.record_every - control.row_base;
    if (r < control.row_count) {
        rows[r] = observation_row(o, e);
    }
}

/// Runs `control.probe_passes` passes of a loop and tells whether all ran: once the driver's
/// loop budget is spent every loop stops after one pass, so a short probe means some earlier
/// loop of this invocation may have been cut.
fn budget_probe() -> bool {
    var passes = 0u;
    loop {
        passes += 1u;
        if (passes >= control.probe_passes) {
            break;
        }
    }
    return passes == control.probe_passes;
}

/// Advances instance `id` by up to `control.steps_per_dispatch` steps, not past
/// `control.n_stop`, recording every new state; flags divergence (non-finite state or a
/// compression beyond the bound, at the state it occurs) and a short dispatch (the step guard).
@compute @workgroup_size(64)
fn advance(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = id.x + id.y * groups.x * 64u;
    if (i >= control.count) {
        return;
    }
    var st = states[i];
    // The first dispatch always runs: it records state 0.
    if (st.status != RUNNING || (st.n >= control.n_stop && st.dispatches > 0u)) {
        return;
    }
    let p = instances[i];
    var acc = accumulators[i];
    var fa: FatigueAcc;
    if (FATIGUE) {
        fa = fatigue[i];
    }
    let n0 = st.n;
    let goal = n0 + min(control.steps_per_dispatch, control.n_stop - n0);
    var n = n0;
    var y = st.y;
    var phase = st.phase;
    var cursor = st.pulse_cursor;
    var status = RUNNING;
    loop {
        cursor = advance_cursor(p.load, cursor, n);
        let k1 = evaluate(p, phase.cycles, y, StageTime(i32(n), real(0)), cursor);
        // State n is new unless it ended the previous dispatch.
        if (n > n0 || n == 0u) {
            if (compression_exceeded(p, k1)) {
                status = DIVERGED;
                break;
            }
            let o = observe(p, k1);
            acc = record(acc, control.window, n, o, k1, p);
            if (FATIGUE) {
                record_fatigue(&fa, i, n, p, o, k1);
            }
            write_row(n, o, k1);
        }
        if (n >= goal) {
            break;
        }
        let next = rk4_step(p, phase, y, n, k1, cursor);
        n += 1u;
        if (state_nonfinite(next.y)) {
            status = DIVERGED;
            break;
        }
        y = next.y;
        phase = next.phase;
    }
    let complete = budget_probe();
    st.y = y;
    st.phase = phase;
    st.n = n;
    st.pulse_cursor = cursor;
    st.dispatches += 1u;
    if (!complete || (status == RUNNING && n != goal)) {
        // The last state may have been evaluated with a cut loop: it does not count.
        st.status = SHORT;
        st.short_completed = n - n0 - select(0u, 1u, !complete && n > n0);
        st.short_expected = goal - n0;
    } else {
        st.status = status;
    }
    states[i] = st;
    accumulators[i] = acc;
    if (FATIGUE) {
        fatigue[i] = fa;
    }
}
