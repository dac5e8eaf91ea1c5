// CPU twin: src/backends/cpu/step.rs — one step of classical RK4 split at every discontinuity
// (MODEL.md §6, §10; issue 11 item 1): sub-steps end at pulse corners and at the exits of the
// held branches, located on the sub-step's cubic Hermite interpolant (the linear guesses of
// the exit functions pick the first, `ROOT_ITERATIONS` Illinois steps refine it); at most
// `MAX_EVENT_SPLITS` exits per step, a step needing more is counted. The first stage is passed
// in: it is the evaluation at the start of the step, which the dispatch loop (`advance`,
// shaders/backends/run.wgsl) also observes, so the end-of-step state that the statistics and
// the fatigue counts see costs no extra evaluation.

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

/// The state after a sub-step: the vector and the renormalised phase.
struct Stepped {
    y: Vector,
    phase: Phase,
}

/// A sub-step's end vector relative to the start's cycle (its phase not renormalised) and
/// its phase increment.
struct Sub {
    end: Vector,
    increment: real,
}

/// `y + h/6·(k1 + 2(k2 + k3) + k4)`: the end of an RK4 (sub-)step with its phase increment.
fn rk4_end(y: Vector, h: real, a: Vector, bb: Vector, c: Vector, d: Vector) -> Sub {
    let sixth = h / real(6);
    let increment = Vector(
        rk4_combination(sixth, a[0], bb[0], c[0], d[0]),
        rk4_combination(sixth, a[1], bb[1], c[1], d[1]),
        rk4_combination(sixth, a[2], bb[2], c[2], d[2]),
        rk4_combination(sixth, a[3], bb[3], c[3], d[3]),
        rk4_combination(sixth, a[4], bb[4], c[4], d[4]),
        rk4_combination(sixth, a[5], bb[5], c[5], d[5]),
        rk4_combination(sixth, a[6], bb[6], c[6], d[6]),
        rk4_combination(sixth, a[7], bb[7], c[7], d[7]),
    );
    return Sub(add(y, increment), increment[0].x);
}

/// The state after sub-step `s` from `phase`, the phase renormalised; `renormalised`.
fn renormalised(phase: Phase, s: Sub) -> Stepped {
    var next = Stepped(s.end, advance_phase(phase, s.increment));
    next.y[0].x = phase_fraction(next.phase);
    return next;
}

/// The earliest exit found so far: its linear guess, the exit, its function at both ends.
struct FirstExit {
    guess: real,
    exit: Exit,
    g0: real,
    g1: real,
    at_start: bool,
    found: bool,
}

/// Takes exit `ex` into `first`: `first_exit`'s loop body.
fn consider_exit(first: ptr<function, FirstExit>, p: InstanceParams, phi_int: i32, y0: Vector, y1: Vector, b: Branches, ex: Exit) {
    let g0 = exit_value(p, phi_int, y0, b, ex);
    (*first).at_start = (*first).at_start || g0.y != real(0);
    let g1 = exit_value(p, phi_int, y1, b, ex).x;
    let guess = select(real(0), g0.x / (g0.x - g1), g0.x < g1);
    if (!(*first).found || guess < (*first).guess) {
        *first = FirstExit(guess, ex, g0.x, g1, (*first).at_start, true);
    }
}

/// The earliest exit of a held sub-step of `h` seconds from `(y0, f0)` to `(y1, f1)` as the
/// fraction just past it on the interpolant, 0 when a branch was already left at the start;
/// `first_exit`.
fn first_exit(p: InstanceParams, phi_int: i32, y0: Vector, f0: Eval, y1: Vector, f1: Eval, h: real) -> real {
    let b = f0.branches;
    var masks = f1.exits.mesh;
    var first = FirstExit(real(0), Exit(0u, 0u, 0u, 0u), real(0), real(0), false, false);
    for (var ring = 0u; ring < 2u; ring++) {
        for (var k = 0u; k < p.planets; k++) {
            var m = (masks[k] >> (16u * ring)) & 0xffffu;
            loop {
                if (m == 0u) {
                    break;
                }
                let bit = m & (~m + 1u);
                m &= ~bit;
                consider_exit(&first, p, phi_int, y0, y1, b, Exit(0u, ring, k, bit));
            }
        }
    }
    if (f1.exits.floor != 0u) {
        consider_exit(&first, p, phi_int, y0, y1, b, Exit(1u, 0u, 0u, 0u));
    }
    if (first.at_start || !first.found) {
        return real(0);
    }
    var lo = real(0);
    var hi = real(1);
    var g_lo = first.g0;
    var g_hi = first.g1;
    // 0: nothing moved yet, 1: the upper end moved last, 2: the lower end.
    var moved = 0u;
    for (var it = 0u; it < ROOT_ITERATIONS; it++) {
        let guess = hi - g_hi * (hi - lo) / (g_hi - g_lo);
        var x = real(0.5) * (lo + hi);
        if (guess > lo && guess < hi) {
            x = guess;
        }
        let gx = exit_value(p, phi_int, hermite(y0, f0.deriv, y1, f1.deriv, h, x), b, first.exit);
        if (gx.y != real(0)) {
            hi = x;
            g_hi = gx.x;
            if (moved == 1u) {
                g_lo = g_lo * real(0.5);
            }
            moved = 1u;
        } else {
            lo = x;
            g_lo = gx.x;
            if (moved == 2u) {
                g_hi = g_hi * real(0.5);
            }
            moved = 2u;
        }
    }
    return hi;
}

/// The step from grid state n to n + 1: the state, its evaluation on its own branches (the
/// next step's first stage), and whether it needed more than `MAX_EVENT_SPLITS` exits;
/// `Advanced`.
struct Advanced {
    y: Vector,
    phase: Phase,
    eval: Eval,
    limited: u32,
}

// What a pass of `advance_step` evaluates (one evaluation per pass).
// An RK4 stage of the sub-step (k2, k3, k4: `stage` 0, 1, 2).
const PASS_STAGE: u32 = 0u;
// The held evaluation at the sub-step's end.
const PASS_END: u32 = 1u;
// The natural evaluation just past an exit, for its branches.
const PASS_PAST: u32 = 2u;
// The first stage of the next sub-step.
const PASS_START: u32 = 3u;
// A bracketed extreme at its probe (dense output).
const PASS_PROBE: u32 = 4u;
// The next step's first stage on the state's own branches.
const PASS_NEXT: u32 = 5u;

// What follows the dense output of an accepted piece.
// The piece ended at an exit: start the next sub-step on the branches past it.
const AFTER_EXIT: u32 = 0u;
// The piece ended at a pulse corner or the step's end.
const AFTER_ACCEPT: u32 = 1u;

/// Advances `(phase, y)` from step `n` to `n + 1` in sub-steps; `k1` is the evaluation at
/// `(y, n)` on its own branches, the load read from pulse `cursor` on; `advance` in
/// src/backends/cpu/step.rs, with the dense output of `Crests::offer`. The same sequence of
/// evaluations as the CPU's, written as one loop with one evaluation per pass (`PASS_*`):
/// the driver inlines every call, and a single evaluation site keeps the pipeline small.
fn advance_step(
    p: InstanceParams,
    phase_in: Phase,
    y_in: Vector,
    n: u32,
    k1: Eval,
    cursor: u32,
    crest: ptr<function, Crest>,
    acc: ptr<function, Accumulator>,
    w: Window,
) -> Advanced {
    let step = i32(n);
    var phase = phase_in;
    var y = y_in;
    var f0 = k1;
    var f1: Eval;
    var c0 = real(0);
    var c1 = next_corner(p.load, cursor, step, c0);
    var hold = real(0.5) * (c0 + c1);
    // The sub-step being integrated ends at `ce`: `c1`, or an exit when `redo`.
    var ce = c1;
    var redo = false;
    var splits = 0u;
    var limited = 0u;
    var k2: Vector;
    var k3: Vector;
    var sub: Sub;
    var past_branches: Branches;
    var theta = real(0);
    // The accepted piece and its dense output.
    var piece: Hermite;
    var q0: Quantities;
    var q1: Quantities;
    var probe: Probe;
    var after = AFTER_ACCEPT;
    var out: Advanced;
    // The next evaluation.
    var job = PASS_STAGE;
    var stage = 0u;
    var e_y = axpy(y, real(0.5) * (ce - c0) * p.dt, f0.deriv);
    var e_time = stage_time(step, real(0.5) * (c0 + ce), hold);
    var e_branches = f0.branches;
    var e_natural = false;
    var e_cursor = cursor;
    // The end's evaluation is made on the renormalised state's cycle, a probe's on its piece's,
    // every other on the sub-step's start cycle.
    var end_cycles = phase.cycles;
    loop {
        var cycles = select(phase.cycles, end_cycles, job == PASS_END);
        if (job == PASS_PROBE) {
            cycles = probe.phi_int;
        }
        let e = evaluate(p, cycles, e_y, e_time, e_cursor, e_branches, e_natural);
        let h = (ce - c0) * p.dt;
        // Set by the passes below: the accepted piece goes to the dense output.
        var accepted = false;
        // Set: the next sub-step starts from `(y, f0)` after this pass.
        var begin_sub = false;
        switch job {
            case PASS_STAGE: {
                if (stage == 0u) {
                    k2 = e.deriv;
                    e_y = axpy(y, real(0.5) * h, k2);
                    stage = 1u;
                } else if (stage == 1u) {
                    k3 = e.deriv;
                    e_y = axpy(y, h, k3);
                    e_time = stage_time(step, ce, hold);
                    stage = 2u;
                } else {
                    // The end is evaluated on the renormalised state, as a step that starts
                    // there evaluates it.
                    sub = rk4_end(y, h, f0.deriv, k2, k3, e.deriv);
                    let end = renormalised(phase, sub);
                    job = PASS_END;
                    e_y = end.y;
                    end_cycles = end.phase.cycles;
                    e_time = stage_time(step, ce, hold);
                }
            }
            case PASS_END: {
                f1 = e;
                if (redo) {
                    after = AFTER_EXIT;
                    accepted = true;
                } else if (f1.exits.any != 0u && splits < MAX_EVENT_SPLITS) {
                    splits += 1u;
                    theta = first_exit(p, phase.cycles, y, f0, sub.end, f1, h);
                    job = PASS_PAST;
                    e_y = hermite(y, f0.deriv, sub.end, f1.deriv, h, theta);
                    e_time = stage_time(step, c0 + theta * (ce - c0), hold);
                    e_natural = true;
                } else {
                    limited |= select(0u, 1u, f1.exits.any != 0u);
                    after = AFTER_ACCEPT;
                    accepted = true;
                }
            }
            case PASS_PAST: {
                past_branches = e.branches;
                if (theta > real(0)) {
                    // Redo the sub-step up to the exit.
                    redo = true;
                    ce = c0 + theta * (ce - c0);
                    job = PASS_STAGE;
                    stage = 0u;
                    e_y = axpy(y, real(0.5) * (ce - c0) * p.dt, f0.deriv);
                    e_time = stage_time(step, real(0.5) * (c0 + ce), hold);
                    e_branches = f0.branches;
                    e_natural = false;
                } else {
                    job = PASS_START;
                    e_y = y;
                    e_time = stage_time(step, c0, real(0.5) * (c0 + next_corner(p.load, cursor, step, c0)));
                    e_branches = past_branches;
                    e_natural = false;
                }
            }
            case PASS_START: {
                f0 = e;
                begin_sub = true;
            }
            case PASS_PROBE: {
                let id = quantity_id(probe.index, p.planets);
                offer(acc, w, id.x, id.y, quantity_of(quantities(p, e), id), probe.n, probe.c);
                probe = next_bracket(p, *crest, piece, q1, *acc, probe.index + 1u);
            }
            default: {
                out = Advanced(y, phase, e, limited);
            }
        }
        if (job == PASS_NEXT) {
            break;
        }
        if (accepted) {
            piece = Hermite(y, f0.deriv, sub.end, f1.deriv, f0.branches, c0, ce, hold, n, phase.cycles);
            q0 = quantities(p, f0);
            q1 = quantities(p, f1);
            offer_off_grid(p, piece, q0, q1, acc, w);
            probe = next_bracket(p, *crest, piece, q1, *acc, 0u);
        }
        if (accepted || job == PASS_PROBE) {
            if (probe.index < 2u * p.planets + 6u) {
                job = PASS_PROBE;
                e_y = probe.y;
                e_time = probe.time;
                e_branches = probe.branches;
                e_natural = false;
                continue;
            }
            // The piece's dense output is done: keep it, and go on.
            keep_piece(crest, piece, q0, q1);
            let next = renormalised(phase, sub);
            y = next.y;
            phase = next.phase;
            if (after == AFTER_EXIT) {
                c0 = ce;
                job = PASS_START;
                e_y = y;
                e_time = stage_time(step, c0, real(0.5) * (c0 + next_corner(p.load, cursor, step, c0)));
                e_branches = past_branches;
                e_natural = false;
                continue;
            }
            if (ce == real(1)) {
                let next_cursor = advance_cursor(p.load, cursor, n + 1u);
                let next_hold = real(0.5) * next_corner(p.load, next_cursor, step + 1, real(0));
                if (f1.exits.any == 0u && same_pieces_across(p.load, cursor, step, hold, next_hold)) {
                    out = Advanced(y, phase, f1, limited);
                    break;
                }
                job = PASS_NEXT;
                e_y = y;
                e_time = stage_time(step + 1, real(0), next_hold);
                e_branches = f1.branches;
                e_natural = true;
                e_cursor = next_cursor;
                continue;
            }
            // A pulse corner: the next sub-step holds the load's next pieces.
            c0 = ce;
            job = PASS_START;
            e_y = y;
            e_time = stage_time(step, c0, real(0.5) * (c0 + next_corner(p.load, cursor, step, c0)));
            e_branches = f1.branches;
            e_natural = f1.exits.any != 0u;
            continue;
        }
        if (begin_sub) {
            redo = false;
            c1 = next_corner(p.load, cursor, step, c0);
            hold = real(0.5) * (c0 + c1);
            ce = c1;
            job = PASS_STAGE;
            stage = 0u;
            e_y = axpy(y, real(0.5) * (ce - c0) * p.dt, f0.deriv);
            e_time = stage_time(step, real(0.5) * (c0 + ce), hold);
            e_branches = f0.branches;
            e_natural = false;
        }
    }
    return out;
}
