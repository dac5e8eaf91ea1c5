// CPU twin: src/backends/cpu/run.rs — the entry point, which does for a bounded number of
// steps what `Integrator::step` and `integrate_series` do on the CPU: step (in sub-steps,
// with the dense-output extremes), test for divergence, record the statistics and, when the
// chunk asks for them, the fatigue counts (and the rows of a time series), stop at a stall.
//
// The first stage of a step is the evaluation at its start on the state's own branches: the
// step before returns it, and the first of a dispatch is recomputed from the stored state,
// which gives the same bits (a state that has left no held branch has its natural branches),
// so the result does not depend on where a dispatch ends. The refinement's previous piece is
// kept in `crests` between dispatches for the same reason.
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

/// Whether this pipeline counts fatigue (shaders/fatigue/record.wgsl). A pipeline constant
/// rather than a uniform: lavapipe runs a branch no lane takes with every lane masked off,
/// each of its loops for one pass, so a uniform switch would spend the fatigue code's loop
/// passes (and time) in every run without it.
override FATIGUE: bool = false;

@group(0) @binding(0) var<storage, read> instances: array<InstanceParams>;
@group(0) @binding(3) var<storage, read_write> states: array<InstanceState>;
@group(0) @binding(4) var<storage, read_write> accumulators: array<Accumulator>;
@group(0) @binding(5) var<uniform> control: Control;
@group(0) @binding(6) var<storage, read_write> rows: array<ObservationRow>;

/// Whether any component of the state is infinite or NaN (`Integrator::step`).
fn state_nonfinite(y: Vector) -> bool {
    return any_nonfinite(y[0]) || any_nonfinite(y[1]) || any_nonfinite(y[2]) || any_nonfinite(y[3])
        || any_nonfinite(y[4]) || any_nonfinite(y[5]) || any_nonfinite(y[6]) || any_nonfinite(y[7]);
}

/// The divergence rule (`diverges` in src/integration/outcome.rs): compression `delta` not
/// finite or beyond the bound, or with backlash, the back-side compression −(δ + b) beyond it.
fn diverges(law: MeshLaw, delta: real, bound: real) -> bool {
    if (is_nonfinite(delta) || delta > bound) {
        return true;
    }
    return law.has_backlash != 0u && -(delta + law.backlash) > bound;
}

/// Whether any mesh diverges (`integrate_series`).
fn compression_exceeded(p: InstanceParams, e: Eval) -> bool {
    var sp = e.sp;
    var pr = e.pr;
    for (var k = 0u; k < p.planets; k++) {
        if (diverges(p.sp, sp[k].compression, p.max_compression) || diverges(p.pr, pr[k].compression, p.max_compression)) {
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
/// compression beyond the bound, at the state it occurs), a stall (at the stall state, which
/// is recorded) and a short dispatch (the step guard).
@compute @workgroup_size(WORKGROUP_SIZE)
fn advance(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = id.x + id.y * groups.x * WORKGROUP_SIZE;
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
    var crest = crests[i];
    var fa: FatigueAcc;
    if (FATIGUE) {
        fa = fatigue[i];
    }
    let n0 = st.n;
    let goal = n0 + min(control.steps_per_dispatch, control.n_stop - n0);
    var n = n0;
    var y = st.y;
    var phase = st.phase;
    var cursor = advance_cursor(p.load, st.pulse_cursor, n);
    var status = RUNNING;
    var none: Branches;
    let hold = real(0.5) * next_corner(p.load, cursor, i32(n), real(0));
    var k1 = evaluate(p, phase.cycles, y, stage_time(i32(n), real(0), hold), cursor, none, true);
    loop {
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
            // A stall inside the window ends the integration at the stall state (issue 10
            // item 6): it is recorded, nothing after it.
            if (acc.stall_step != NONE) {
                status = STALLED;
                break;
            }
        }
        if (n >= goal) {
            break;
        }
        let next = advance_step(p, phase, y, n, k1, cursor, &crest, &acc, control.window);
        n += 1u;
        if (state_nonfinite(next.y)) {
            status = DIVERGED;
            break;
        }
        y = next.y;
        phase = next.phase;
        st.limited_steps += next.limited;
        cursor = advance_cursor(p.load, cursor, n);
        k1 = next.eval;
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
    crests[i] = crest;
    if (FATIGUE) {
        fatigue[i] = fa;
    }
}
