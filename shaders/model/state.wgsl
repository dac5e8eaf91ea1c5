// CPU twin: src/model/state.rs — what the integrator carries (MODEL.md §6): deviations from
// the rigid-body motion. The GPU keeps every instance in the layout of `MAX_PLANETS` planets
// (`Layout { planets: 8 }` on the host), padded to 32 components, so that every index is a
// constant and the whole vector moves as eight vec4s without a loop.

// The indices PHI (frac(Φ)), OMEGA_C (ωc) and Q0 (the first deviation), the offsets QM, QS,
// QR, QD, QP of the motor, sun, ring, drum and first planet among the deviations, and NQ, the
// number of deviations 4 + MAX_PLANETS, are generated from src/model/state.rs.

/// The state vector `[frac(Φ), ωc, q…, q̇…, ψsd, ψsq, ψrd, ψrq, 0, 0]` as eight vec4s.
alias Vector = array<vec4<real>, 8>;

/// Index of deviation `j` (`QM`, `QS`, …, `QP + n`).
fn q_index(j: u32) -> u32 {
    return Q0 + j;
}

/// Index of the rate of deviation `j`.
fn qdot_index(j: u32) -> u32 {
    return Q0 + NQ + j;
}

/// Index of flux `k` (ψsd, ψsq, ψrd, ψrq).
fn flux_index(k: u32) -> u32 {
    return Q0 + 2u * NQ + k;
}

/// Component `i` of `*y` (through a pointer: an array value indexed at run time would be
/// copied to a temporary at every access).
fn component(y: ptr<function, Vector>, i: u32) -> real {
    return (*y)[i >> 2u][i & 3u];
}

/// The large phase Φ = cycles + (hi·2³² + lo)·2⁻⁶⁴ mesh cycles: an integer cycle count and a
/// 64-bit fixed-point fraction, as `phi_int` and `phi_frac` of `State`.
struct Phase {
    cycles: i32,
    hi: u32,
    lo: u32,
}

const TWO_32: real = real(4294967296.0);

/// frac(Φ) rounded to `real`, the value the RK4 stages start from (`y[PHI]`).
fn phase_fraction(ph: Phase) -> real {
    return real(ph.hi) / TWO_32 + real(ph.lo) / (TWO_32 * TWO_32);
}

/// Adds `delta` mesh cycles (|delta| < ½) to Φ exactly: `delta·2⁶⁴` rounded half away from
/// zero (as the CPU's `round`) to a signed 64-bit increment `inc_hi·2³² + inc_lo`, added with
/// carries, whole cycles carried into the integer part (MODEL.md §6: renormalised after every
/// step). Every float operation here is exact except the final rounding decision.
fn advance_phase(ph: Phase, delta: real) -> Phase {
    let a = delta * TWO_32;
    var hi_f = floor(a);
    let lo_exact = (a - hi_f) * TWO_32;
    var lo_f = floor(lo_exact);
    let rest = lo_exact - lo_f;
    if (rest > real(0.5) || (rest == real(0.5) && delta >= real(0))) {
        lo_f += real(1);
    }
    if (lo_f >= TWO_32) {
        lo_f -= TWO_32;
        hi_f += real(1);
    }
    let inc_hi = i32(hi_f);
    let inc_lo = u32(lo_f);
    let lo = ph.lo + inc_lo;
    let carry_lo = select(0u, 1u, lo < inc_lo);
    let hi_partial = ph.hi + bitcast<u32>(inc_hi);
    let hi = hi_partial + carry_lo;
    let carry_hi = select(0u, 1u, hi_partial < ph.hi) + select(0u, 1u, hi < hi_partial);
    let borrow = select(0, 1, inc_hi < 0);
    return Phase(ph.cycles + i32(carry_hi) - borrow, hi, lo);
}

/// One instance's integration state between dispatches.
struct InstanceState {
    y: Vector,
    phase: Phase,
    // Index of the current state (0 = initial); the divergence step when DIVERGED.
    n: u32,
    // First pulse that may still act (`advance_cursor`).
    pulse_cursor: u32,
    // RUNNING, DIVERGED, or SHORT: a dispatch ended before the steps it was asked for (the
    // step guard fails the run).
    status: u32,
    // Dispatches this instance has run.
    dispatches: u32,
    // When SHORT: steps completed and asked in dispatch `dispatches − 1`.
    short_completed: u32,
    short_expected: u32,
    // Steps that needed more than MAX_EVENT_SPLITS exits (issue 11 item 1).
    limited_steps: u32,
    // Fills the struct to a multiple of the vec4 alignment in both precisions.
    pad: array<u32, 6>,
}
