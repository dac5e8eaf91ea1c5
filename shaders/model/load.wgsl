// CPU twin: src/model/load.rs — the drum load's hardness h(t) (MODEL.md §5). A stage's time
// is an integer step and a fraction of a step, and each pulse corner is stored the same way
// (step, fraction rounded by the host so that its order against the stage fractions 0 and ½
// is kept). A step is split at every corner (MODEL.md §10) and each sub-step holds the pieces
// at its midpoint, so every load edge falls between the same sub-steps as on the CPU.

// A corner within this many steps of a fraction is taken to be on it; `GRID_SNAP_STEPS`.
const GRID_SNAP_STEPS: real = real(1e-9);

/// One trapezoid pulse on the grid; `Pulse` with its two `GridTime`s.
struct Pulse {
    start_frac: real,
    end_frac: real,
    // Rise time in steps, τ/dt.
    tau_steps: real,
    // Amplitude A, relative to M0.
    amplitude: real,
    start_step: i32,
    end_step: i32,
}

/// Every instance's pulses, each instance's sorted by start (`LoadLaw::pulse_first`).
@group(0) @binding(2) var<storage, read> pulses: array<Pulse>;

/// The time of an RK4 stage: step `n`, fraction `c` of the step, and the fraction `hold` at
/// which each pulse's piece is chosen (the sub-step's midpoint, MODEL.md §10); `StageTime`.
struct StageTime {
    n: i32,
    c: real,
    hold: real,
}

/// The stage at fraction `c` of step `n` on the load pieces around `hold`, a stage at the end
/// of a step written `(n + 1, 0)`; `StageTime::new`.
fn stage_time(n: i32, c: real, hold: real) -> StageTime {
    if (c == real(1)) {
        return StageTime(n + 1, real(0), hold - real(1));
    }
    return StageTime(n, c, hold);
}

/// Signed steps from the grid time `(step, frac)` to fraction `c` of step `n`;
/// `GridTime::steps_until`.
fn steps_until(step: i32, frac: real, n: i32, c: real) -> real {
    return real(n - step) + (c - frac);
}

// Pieces of a pulse; `Piece`.
const PIECE_OFF: u32 = 0u;
const PIECE_RISE: u32 = 1u;
const PIECE_HOLD: u32 = 2u;
const PIECE_FALL: u32 = 3u;

/// The piece of the pulse at fraction `c` of step `n`; `Pulse::piece`.
fn pulse_piece(pulse: Pulse, n: i32, c: real) -> u32 {
    let since = steps_until(pulse.start_step, pulse.start_frac, n, c);
    let until = -steps_until(pulse.end_step, pulse.end_frac, n, c);
    if (since < real(0) || until <= real(0)) {
        return PIECE_OFF;
    }
    if (pulse.tau_steps <= real(0)) {
        return PIECE_HOLD;
    }
    if (until <= since && until < pulse.tau_steps) {
        return PIECE_FALL;
    }
    if (since < pulse.tau_steps) {
        return PIECE_RISE;
    }
    return PIECE_HOLD;
}

/// The pulse's value at stage time `t`, on the piece at `t.hold`; `Pulse::value`.
fn pulse_value(pulse: Pulse, t: StageTime) -> real {
    let piece = pulse_piece(pulse, t.n, t.hold);
    if (piece == PIECE_HOLD) {
        return pulse.amplitude;
    }
    if (piece == PIECE_RISE) {
        return pulse.amplitude * (steps_until(pulse.start_step, pulse.start_frac, t.n, t.c) / pulse.tau_steps);
    }
    if (piece == PIECE_FALL) {
        return pulse.amplitude * (-steps_until(pulse.end_step, pulse.end_frac, t.n, t.c) / pulse.tau_steps);
    }
    return real(0);
}

/// The smaller of `best` and corner `c` when `c` lies after `after` and before the step's end
/// (within `GRID_SNAP_STEPS` counts as there); `Pulse::next_corner`'s filter.
fn earlier_corner(best: real, c: real, after: real) -> real {
    if (c > after + GRID_SNAP_STEPS && c < real(1) - GRID_SNAP_STEPS) {
        return min(best, c);
    }
    return best;
}

/// The first corner of the pulse in step `n` after fraction `after` (start, end; with a rise
/// time the end of the rise and the start of the fall, or the apex where they meet), or 1;
/// `Pulse::corners` and `Pulse::next_corner`.
fn pulse_next_corner(pulse: Pulse, n: i32, after: real) -> real {
    let s0 = pulse.start_frac - real(n - pulse.start_step);
    let e0 = pulse.end_frac - real(n - pulse.end_step);
    var best = real(1);
    best = earlier_corner(best, s0, after);
    best = earlier_corner(best, e0, after);
    if (pulse.tau_steps > real(0)) {
        if (real(2) * pulse.tau_steps > e0 - s0) {
            best = earlier_corner(best, real(0.5) * (s0 + e0), after);
        } else {
            best = earlier_corner(best, pulse.tau_steps + s0, after);
            best = earlier_corner(best, e0 - pulse.tau_steps, after);
        }
    }
    return best;
}

/// The first pulse corner in step `n` after fraction `after`, or 1, over the pulses from
/// `cursor` that may act in the step; `Load::next_corner`.
fn next_corner(law: LoadLaw, cursor: u32, n: i32, after: real) -> real {
    var best = real(1);
    for (var k = cursor; k < law.pulse_count; k++) {
        let pulse = pulses[law.pulse_first + k];
        if (pulse.start_step > n + 1) {
            break;
        }
        if (pulse.end_step >= n) {
            best = min(best, pulse_next_corner(pulse, n, after));
        }
    }
    return best;
}

/// Whether every pulse is on the same piece at fraction `a` of step `n` and at fraction `b`
/// of step `n + 1`; `Load::same_pieces_across`.
fn same_pieces_across(law: LoadLaw, cursor: u32, n: i32, a: real, b: real) -> bool {
    var same = true;
    for (var k = cursor; k < law.pulse_count; k++) {
        let pulse = pulses[law.pulse_first + k];
        if (pulse.start_step > n + 1) {
            break;
        }
        same = same && pulse_piece(pulse, n, a) == pulse_piece(pulse, n + 1, b);
    }
    return same;
}

/// The first pulse, from `cursor` on, that may still act at step `n` or later: pulses whose
/// end step is before `n` are zero at every stage from `(n, 0)` on. The cursor only moves
/// forward and is a function of `n` alone, so it does not depend on where a dispatch ends.
fn advance_cursor(law: LoadLaw, cursor: u32, n: u32) -> u32 {
    var k = cursor;
    loop {
        if (k >= law.pulse_count || pulses[law.pulse_first + k].end_step >= i32(n)) {
            break;
        }
        k += 1u;
    }
    return k;
}

/// Hardness factor `h(t) = 1 + Σk Ak·pulse(t)` at a stage time (MODEL.md §5), over the pulses
/// from `cursor` to the first that starts after the stage's step: later ones start later
/// still, and skipped ones add exactly zero; `Load::hardness`.
fn hardness(law: LoadLaw, cursor: u32, t: StageTime) -> real {
    var sum = real(0);
    for (var k = cursor; k < law.pulse_count; k++) {
        let pulse = pulses[law.pulse_first + k];
        if (pulse.start_step > t.n) {
            break;
        }
        sum += pulse_value(pulse, t);
    }
    return real(1) + sum;
}
