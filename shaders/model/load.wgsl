// CPU twin: src/model/load.rs — the drum load's hardness h(t) (MODEL.md §5). A stage's time
// is an integer step and a fraction of a step, and each pulse corner is stored the same way
// (step, fraction rounded by the host so that its order against the stage fractions 0 and ½
// is kept), so that every load edge falls on the same RK4 stage as on the CPU.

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

/// The time of an RK4 stage: step `n` and fraction `c` in {0, ½}; `StageTime`.
struct StageTime {
    n: i32,
    c: real,
}

/// Signed steps from the grid time `(step, frac)` to the stage time `t`; `GridTime::steps_until`.
fn steps_until(step: i32, frac: real, t: StageTime) -> real {
    return real(t.n - step) + (t.c - frac);
}

/// The pulse's value at stage time `t`: `A·min(1, x/τ, y/τ)` inside, 0 outside, with `x`, `y`
/// the steps since the start and until the end; `Pulse::value`.
fn pulse_value(pulse: Pulse, t: StageTime) -> real {
    let since = steps_until(pulse.start_step, pulse.start_frac, t);
    let until = -steps_until(pulse.end_step, pulse.end_frac, t);
    if (since < real(0) || until <= real(0)) {
        return real(0);
    }
    if (pulse.tau_steps > real(0)) {
        return pulse.amplitude * min(min(since / pulse.tau_steps, until / pulse.tau_steps), real(1));
    }
    return pulse.amplitude;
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
