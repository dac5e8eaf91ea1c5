// CPU twin: src/stats/window.rs — per-instance statistics, accumulated step by step on
// end-of-step states (MODEL.md §9): peaks, minima, the steady reference before the window,
// recovery, separations and stall. Sums are of deviations from `StatReference` (the speeds
// and extremes of speed too), so that no f32 sum meets ~155 rad/s; the host adds the
// reference back in f64. No statistic reduces across instances.

/// The state indices statistics look at; `Window` (padded for the uniform layout).
struct Window {
    n_pre: u32,
    n_from: u32,
    n_to: u32,
    pad: u32,
}

/// A running maximum or minimum keeping the first time reaching it; `Extreme`.
struct Extreme {
    value: real,
    // NONE (a step index no run reaches): no value yet.
    step: u32,
    // Planet (0-based) for mesh forces, 0 otherwise.
    index: u32,
    // Fraction of a step past `step` (0 on the grid).
    frac: real,
}

/// Sums over the steady reference of each quantity's deviation from its reference; `Steady`.
struct SteadySums {
    motor_speed: real,
    drum_speed: real,
    motor_torque: real,
    sun_torque: real,
    // Of the mean over the planets.
    sp_force: real,
    pr_force: real,
    current_amp: real,
    isd: real,
}

/// A mesh as the separation count last saw it; `SeparationTracker`.
struct Tracker {
    cycle: i32,
    contact: u32,
}

/// The statistics of one instance being accumulated; `InstanceStats`.
struct Accumulator {
    steady: SteadySums,
    peak_sp: Extreme,
    peak_pr: Extreme,
    // Deviations of the motor and drum speeds from the reference.
    min_motor_speed: Extreme,
    min_drum_speed: Extreme,
    peak_motor_torque: Extreme,
    peak_sun_torque: Extreme,
    peak_current_amp: Extreme,
    peak_isd: Extreme,
    steady_count: u32,
    // First step after the motor-speed minimum back within 10 % of the drop.
    recovery_step: u32,
    separations_sp: u32,
    separations_pr: u32,
    // First step in the window whose slip exceeds the breakdown slip.
    stall_step: u32,
    // Whether the trackers hold a previous step.
    trackers_valid: u32,
    trackers_sp: array<Tracker, MAX_PLANETS>,
    trackers_pr: array<Tracker, MAX_PLANETS>,
}

/// `slot` with `value` at `step` if it is the first value or exceeds the kept one;
/// `Extreme::offer_max`.
fn offer_max(slot: Extreme, value: real, step: u32, index: u32) -> Extreme {
    return offer_max_at(slot, value, step, real(0), index);
}

/// `offer_max` at fraction `frac` of a step past `step`.
fn offer_max_at(slot: Extreme, value: real, step: u32, frac: real, index: u32) -> Extreme {
    if (slot.step == NONE || value > slot.value) {
        return Extreme(value, step, index, frac);
    }
    return slot;
}

/// Whether `value` would replace the kept minimum of `slot` (`Extreme::offer_min`).
fn lowers(slot: Extreme, value: real) -> bool {
    return slot.step == NONE || value < slot.value;
}

/// `slot` with `value` at `step` if it is the first value or below the kept one;
/// `Extreme::offer_min`.
fn offer_min(slot: Extreme, value: real, step: u32) -> Extreme {
    if (lowers(slot, value)) {
        return Extreme(value, step, 0u, real(0));
    }
    return slot;
}

// The window extremes the dense output refines; `Quantity` (the mesh forces with a planet).
const Q_SP_FORCE: u32 = 0u;
const Q_PR_FORCE: u32 = 1u;
const Q_MOTOR_SPEED: u32 = 2u;
const Q_DRUM_SPEED: u32 = 3u;
const Q_MOTOR_TORQUE: u32 = 4u;
const Q_SUN_TORQUE: u32 = 5u;
const Q_CURRENT_AMP: u32 = 6u;
const Q_ISD: u32 = 7u;

/// Offers `value` of quantity `q` (planet `k` for mesh forces; speeds as deviations from the
/// reference) at fraction `frac` of a step past state `n`, found on the dense output: it
/// counts when it lies in the window; `InstanceStats::offer`.
fn offer(acc: ptr<function, Accumulator>, w: Window, q: u32, k: u32, value: real, n: u32, frac: real) {
    // n + frac in [n_from, n_to], compared on the integer step first (no large float).
    let before = n + 1u < w.n_from || (n + 1u == w.n_from && frac < real(1));
    let after = n > w.n_to || (n == w.n_to && frac > real(0));
    if (before || after) {
        return;
    }
    switch q {
        case Q_SP_FORCE: {
            (*acc).peak_sp = offer_max_at((*acc).peak_sp, value, n, frac, k);
        }
        case Q_PR_FORCE: {
            (*acc).peak_pr = offer_max_at((*acc).peak_pr, value, n, frac, k);
        }
        case Q_MOTOR_SPEED: {
            if (lowers((*acc).min_motor_speed, value)) {
                (*acc).min_motor_speed = Extreme(value, n, 0u, frac);
                (*acc).recovery_step = NONE;
            }
        }
        case Q_DRUM_SPEED: {
            if (lowers((*acc).min_drum_speed, value)) {
                (*acc).min_drum_speed = Extreme(value, n, 0u, frac);
            }
        }
        case Q_MOTOR_TORQUE: {
            (*acc).peak_motor_torque = offer_max_at((*acc).peak_motor_torque, value, n, frac, 0u);
        }
        case Q_SUN_TORQUE: {
            (*acc).peak_sun_torque = offer_max_at((*acc).peak_sun_torque, value, n, frac, 0u);
        }
        case Q_CURRENT_AMP: {
            (*acc).peak_current_amp = offer_max_at((*acc).peak_current_amp, value, n, frac, 0u);
        }
        default: {
            (*acc).peak_isd = offer_max_at((*acc).peak_isd, value, n, frac, 0u);
        }
    }
}

/// The running extreme quantity `q` feeds: `(value, 1)`, or `(0, 0)` before any;
/// `InstanceStats::current`.
fn current(acc: Accumulator, q: u32) -> vec2<real> {
    var e: Extreme;
    switch q {
        case Q_SP_FORCE: {
            e = acc.peak_sp;
        }
        case Q_PR_FORCE: {
            e = acc.peak_pr;
        }
        case Q_MOTOR_SPEED: {
            e = acc.min_motor_speed;
        }
        case Q_DRUM_SPEED: {
            e = acc.min_drum_speed;
        }
        case Q_MOTOR_TORQUE: {
            e = acc.peak_motor_torque;
        }
        case Q_SUN_TORQUE: {
            e = acc.peak_sun_torque;
        }
        case Q_CURRENT_AMP: {
            e = acc.peak_current_amp;
        }
        default: {
            e = acc.peak_isd;
        }
    }
    return select(vec2<real>(e.value, real(1)), vec2<real>(real(0), real(0)), e.step == NONE);
}

/// Adds one state's deviations to the steady sums; `Steady::add`.
fn add_steady(sums: SteadySums, o: Observed, e: Eval, p: InstanceParams) -> SteadySums {
    let r = p.reference;
    let planets = real(p.planets);
    var s = sums;
    s.motor_speed += o.motor_speed - r.motor_speed;
    s.drum_speed += o.drum_speed - r.drum_speed;
    s.motor_torque += o.motor_torque - r.motor_torque;
    s.sun_torque += o.sun_torque - r.sun_torque;
    s.sp_force += e.sum_sp / planets - r.force;
    s.pr_force += e.sum_pr / planets - r.force;
    if (p.motor.has_currents != 0u) {
        s.current_amp += o.amp - r.current_amp;
        s.isd += o.isd - r.isd;
    }
    return s;
}

/// Number of pairs of `now` that were in contact at the previous step end and are not now,
/// though still in the zone; pairs are followed across steps by the cycle in which they
/// entered: pair j now was pair j − shift before. `SeparationTracker::update` and its
/// `separation_events`.
fn separation_events(last: Tracker, now: MeshState) -> u32 {
    let shift = now.cycle - last.cycle;
    var before = 0u;
    if (shift >= 0 && shift < 8) {
        before = (last.contact << u32(shift)) & 0xffu;
    } else if (shift < 0 && shift > -8) {
        before = last.contact >> u32(-shift);
    }
    return countOneBits(now.in_zone & ~now.contact & before);
}

/// Takes the state at index `n` (0 = initial), observed as `o`, with its mesh states in `e`;
/// `InstanceStats::record`.
fn record(acc: Accumulator, w: Window, n: u32, o: Observed, e: Eval, p: InstanceParams) -> Accumulator {
    var a = acc;
    // Meshes indexed by planet are read through variables (see `component`).
    var sp = e.sp;
    var pr = e.pr;
    var sep_sp = 0u;
    var sep_pr = 0u;
    for (var k = 0u; k < p.planets; k++) {
        if (a.trackers_valid != 0u) {
            sep_sp += separation_events(a.trackers_sp[k], sp[k]);
            sep_pr += separation_events(a.trackers_pr[k], pr[k]);
        }
        a.trackers_sp[k] = Tracker(sp[k].cycle, sp[k].contact);
        a.trackers_pr[k] = Tracker(pr[k].cycle, pr[k].contact);
    }
    a.trackers_valid = 1u;
    if (n >= w.n_pre && n < w.n_from) {
        a.steady = add_steady(a.steady, o, e, p);
        a.steady_count += 1u;
    }
    if (n < w.n_from || n > w.n_to) {
        return a;
    }
    if (n > 0u) {
        a.separations_sp += sep_sp;
        a.separations_pr += sep_pr;
    }
    for (var k = 0u; k < p.planets; k++) {
        a.peak_sp = offer_max(a.peak_sp, sp[k].force, n, k);
        a.peak_pr = offer_max(a.peak_pr, pr[k].force, n, k);
    }
    let speed = o.motor_speed - p.reference.motor_speed;
    if (lowers(a.min_motor_speed, speed)) {
        a.min_motor_speed = Extreme(speed, n, 0u, real(0));
        a.recovery_step = NONE;
    } else if (a.recovery_step == NONE && a.steady_count > 0u) {
        let reference = a.steady.motor_speed / real(a.steady_count);
        if (speed >= reference - real(0.1) * (reference - a.min_motor_speed.value)) {
            a.recovery_step = n;
        }
    }
    a.min_drum_speed = offer_min(a.min_drum_speed, o.drum_speed - p.reference.drum_speed, n);
    a.peak_motor_torque = offer_max(a.peak_motor_torque, o.motor_torque, n, 0u);
    a.peak_sun_torque = offer_max(a.peak_sun_torque, o.sun_torque, n, 0u);
    if (p.motor.has_currents != 0u) {
        a.peak_current_amp = offer_max(a.peak_current_amp, o.amp, n, 0u);
        a.peak_isd = offer_max(a.peak_isd, o.isd, n, 0u);
    }
    if (a.stall_step == NONE && n > 0u && o.slip > p.motor.sk_stall) {
        a.stall_step = n;
    }
    return a;
}
