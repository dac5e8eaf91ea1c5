//! One step of classical RK4 split at every discontinuity (MODEL.md §6, §10; issue 11 item
//! 1).
//!
//! CPU twin of `shaders/backends/step.wgsl`.
//!
//! A step runs from grid state n to n + 1 in sub-steps, each an RK4 step with its own stages
//! at c ∈ {0, ½, 1} of the sub-step, on branches held from the sub-step's start:
//! 1. it ends at the next pulse corner (a known time) or the step's end;
//! 2. the held evaluation at its end says whether the state has left a held branch; if so, the
//!    exit time is located on the sub-step's cubic Hermite interpolant (the exit functions'
//!    linear guesses pick the first, which [`ROOT_ITERATIONS`] Illinois steps refine), the
//!    sub-step is redone to it, and the next one starts on the branches the interpolant has
//!    just past the exit;
//! 3. at most [`MAX_EVENT_SPLITS`] exits are stepped to per step: a step that would need more
//!    integrates the rest on the branches it holds and is counted (`Advanced::limited`).
//!
//! The first stage is passed in: it is the evaluation at the end of the previous step, so the
//! end-of-step state that outputs and statistics observe costs no extra evaluation.

use crate::model::branches::{exit_value, Branches, Exit};
use crate::model::dense::hermite;
use crate::model::load::StageTime;
use crate::model::motor::OutsideTable;
use crate::model::params::Params;
use crate::model::real::Real;
use crate::model::rhs::{evaluate, stage_derivative, Eval};
use crate::model::state::{Layout, State, MAX_DIM, PHI};

/// Most exits stepped to within one step; a step that needs more is counted per instance. At
/// 20 µs, 6 of the 1.8 million steps of 32 seam instances reach it and none of the paper's
/// cases; with 2, 547 steps of 8 seam instances did and their peaks moved by 0.5 %
/// (`cargo bench --bench step_convergence`, 2026-12-18, AMD EPYC guest).
pub const MAX_EVENT_SPLITS: u32 = 4;

/// Illinois iterations that refine an exit time after the linear guess. The exit functions
/// are nearly linear over a step (positions are cubic in time on the interpolant, contact
/// functions smooth), so the bracket shrinks superlinearly; a time error above the step's own
/// local error would show as a lost order, and `tests/event_stepping.rs` sees order 4 on every
/// kind of exit down to 1.25 µs.
pub const ROOT_ITERATIONS: u32 = 6;

/// `y + h·k` on the first `dim` components.
#[inline(always)]
fn axpy<T: Real>(y: &[T; MAX_DIM], h: T, k: &[T; MAX_DIM], dim: usize) -> [T; MAX_DIM] {
    let mut out = *y;
    for i in 0..dim {
        out[i] = y[i] + h * k[i];
    }
    out
}

/// One accepted (sub-)step, for dense output: fraction `c0 … c1` of step `n`, from `y0` with
/// evaluation `f0` (its first stage) to `y1` with the held evaluation `f1` at its end. `y1` is
/// relative to `phi_int` (its phase not renormalised), so that the interpolant is continuous.
pub struct Piece<'a, T> {
    pub n: i64,
    pub c0: f64,
    pub c1: f64,
    pub hold: f64,
    pub phi_int: i64,
    pub y0: &'a [T; MAX_DIM],
    pub f0: &'a Eval<T>,
    pub y1: &'a [T; MAX_DIM],
    pub f1: &'a Eval<T>,
}

impl<T: Real> Piece<'_, T> {
    /// What the interpolant needs, copied (the evaluations' other fields are not).
    pub fn dense(&self) -> Dense<T> {
        Dense {
            n: self.n,
            c0: self.c0,
            c1: self.c1,
            hold: self.hold,
            phi_int: self.phi_int,
            y0: *self.y0,
            d0: self.f0.deriv,
            y1: *self.y1,
            d1: self.f1.deriv,
            branches: self.f0.branches,
        }
    }
}

/// A piece's dense output: its place, its ends' states and derivatives and the branches it
/// was held on (see [`Piece`]).
#[derive(Clone, Copy)]
pub struct Dense<T> {
    pub n: i64,
    pub c0: f64,
    pub c1: f64,
    pub hold: f64,
    pub phi_int: i64,
    pub y0: [T; MAX_DIM],
    pub d0: [T; MAX_DIM],
    pub y1: [T; MAX_DIM],
    pub d1: [T; MAX_DIM],
    pub branches: Branches<T>,
}

impl<T: Real> Dense<T> {
    /// Length of the piece, s.
    pub fn seconds(&self, dt: f64) -> f64 {
        (self.c1 - self.c0) * dt
    }

    /// The interpolated state at fraction `theta` of the piece.
    pub fn state_at(&self, p: &Params<T>, theta: T) -> [T; MAX_DIM] {
        let dim = Layout { planets: p.planets }.dim();
        let h = T::of(self.seconds(p.dt));
        hermite(&self.y0, &self.d0, &self.y1, &self.d1, h, theta, dim)
    }

    /// The model on the piece's branches at fraction `theta` of it.
    pub fn eval_at(&self, p: &Params<T>, theta: T) -> Eval<T> {
        let c = self.c0 + theta.f64() * (self.c1 - self.c0);
        let y = self.state_at(p, theta);
        evaluate(
            p,
            self.phi_int,
            &y,
            StageTime::new(self.n, c, self.hold),
            Some(&self.branches),
        )
    }
}

/// RK4 over fraction `c0 … c1` of step `n` from `s` (first stage `k1`) on `k1`'s branches
/// and the load pieces at `hold`: the end vector relative to `s.phi_int` and the phase
/// increment, or the first table excursion met by a stage.
#[inline]
fn rk4_sub<T: Real>(
    p: &Params<T>,
    s: &State<T>,
    k1: &Eval<T>,
    n: i64,
    (c0, c1): (f64, f64),
    hold: f64,
) -> Result<([T; MAX_DIM], T), OutsideTable> {
    let dim = Layout { planets: p.planets }.dim();
    let b = Some(&k1.branches);
    let h = T::of((c1 - c0) * p.dt);
    let half = T::of(0.5) * h;
    let mid = StageTime::new(n, 0.5 * (c0 + c1), hold);
    // k2, k3, k4 in one loop: one call site, so the inlined stage is compiled once.
    let stages = [(half, mid), (half, mid), (h, StageTime::new(n, c1, hold))];
    let mut k = [[T::zero(); MAX_DIM]; 3];
    let mut outside = k1.outside_table;
    for (i, (step, time)) in stages.into_iter().enumerate() {
        let from = if i == 0 { &k1.deriv } else { &k[i - 1] };
        let (deriv, excursion) = stage_derivative(p, s.phi_int, &axpy(&s.y, step, from, dim), time, b);
        k[i] = deriv;
        outside = outside.or(excursion);
    }
    if let Some(e) = outside {
        return Err(e);
    }
    let [k2, k3, k4] = &k;
    let sixth = h / T::of(6.0);
    let two = T::of(2.0);
    let increment = |i: usize| sixth * (k1.deriv[i] + two * (k2[i] + k3[i]) + k4[i]);
    let mut end = s.y;
    for (i, v) in end.iter_mut().enumerate().take(dim) {
        *v += increment(i);
    }
    Ok((end, increment(PHI)))
}

/// The state after a sub-step: `end` with the phase renormalised (MODEL.md §6).
#[inline]
pub(super) fn renormalised<T: Real>(s: &State<T>, end: &[T; MAX_DIM], increment: T) -> State<T> {
    let mut next = *s;
    next.y = *end;
    next.y[PHI] = s.y[PHI];
    next.advance_phase(increment);
    next
}

/// The earliest exit of a held sub-step of `h` seconds from `(y0, f0)` to `(y1, f1)`, as the
/// fraction of the sub-step just past it on the interpolant (the upper end of the final
/// bracket); 0 when the state had already left a branch at the start. The exits are ordered
/// by the linear guess `g0/(g0 − g1)` of each exit function, and the first is refined by
/// [`ROOT_ITERATIONS`] Illinois steps on the interpolated state (the others, if later, are met
/// by the next sub-step).
fn first_exit<T: Real>(
    p: &Params<T>,
    phi_int: i64,
    y0: &[T; MAX_DIM],
    f0: &Eval<T>,
    y1: &[T; MAX_DIM],
    f1: &Eval<T>,
    h: T,
) -> T {
    let dim = Layout { planets: p.planets }.dim();
    let b = &f0.branches;
    let mut first: Option<(T, Exit, T, T)> = None;
    let mut at_start = false;
    f1.exits.each(p, f1.omega_m, &f1.branches, |exit: Exit| {
        let (g0, left) = exit_value(p, phi_int, y0, b, exit);
        at_start |= left;
        let (g1, _) = exit_value(p, phi_int, y1, b, exit);
        let guess = if g0 < g1 { g0 / (g0 - g1) } else { T::zero() };
        if first.is_none_or(|(best, ..)| guess < best) {
            first = Some((guess, exit, g0, g1));
        }
    });
    let Some((_, exit, g0, g1)) = first.filter(|_| !at_start) else {
        return T::zero();
    };
    let (mut lo, mut hi, mut g_lo, mut g_hi) = (T::zero(), T::one(), g0, g1);
    let mut moved_hi: Option<bool> = None;
    let half = T::of(0.5);
    for _ in 0..ROOT_ITERATIONS {
        let guess = hi - g_hi * (hi - lo) / (g_hi - g_lo);
        let x = if guess > lo && guess < hi {
            guess
        } else {
            half * (lo + hi)
        };
        let (gx, left) = exit_value(p, phi_int, &hermite(y0, &f0.deriv, y1, &f1.deriv, h, x, dim), b, exit);
        if left {
            (hi, g_hi) = (x, gx);
            if moved_hi == Some(true) {
                g_lo *= half;
            }
            moved_hi = Some(true);
        } else {
            (lo, g_lo) = (x, gx);
            if moved_hi == Some(false) {
                g_hi *= half;
            }
            moved_hi = Some(false);
        }
    }
    hi
}

/// The step from grid state n to n + 1 (its end evaluation is written to `advance`'s `out`).
pub struct Advanced<T> {
    /// The state at n + 1.
    pub state: State<T>,
    /// The step needed more than [`MAX_EVENT_SPLITS`] exits.
    pub limited: bool,
}

/// Advances `s` from step `n` to `n + 1` in sub-steps (module docs); `k1` is the evaluation at
/// `(s, n)` on its own branches. `piece` sees every accepted sub-step. Returns the step and
/// writes the evaluation at its end on the end state's own branches, the first stage of the
/// next step, to `out`; or returns the first table excursion met by a stage (`out` is then
/// scratch). The evaluations are written in place rather than returned and moved, which
/// saves copies of about 2 kB each (issue 12 item 3; the profile before and after is in
/// benches/RESULTS-cpu.md, 2026-12-22).
#[inline]
pub fn advance<T: Real>(
    p: &Params<T>,
    s: &State<T>,
    n: i64,
    k1: &Eval<T>,
    piece: &mut dyn FnMut(&Piece<T>),
    out: &mut Eval<T>,
) -> Result<Advanced<T>, OutsideTable> {
    // `f0` is the sub-step's first stage: `k1` until a sub-step ends early, then `start`.
    let mut start: Eval<T>;
    let (mut state, mut f0, mut c0) = (*s, k1, 0.0);
    let mut splits = 0;
    let mut limited = false;
    loop {
        let c1 = p.load.next_corner(n, c0);
        let hold = 0.5 * (c0 + c1);
        let (y1, increment) = rk4_sub(p, &state, f0, n, (c0, c1), hold)?;
        // The end is evaluated on the renormalised state, as a step that starts there
        // evaluates it (so the next step's first stage is the same either way).
        let end = renormalised(&state, &y1, increment);
        *out = evaluate(p, end.phi_int, &end.y, StageTime::new(n, c1, hold), Some(&f0.branches));
        let f1 = &*out;
        if f1.exits.any() && splits < MAX_EVENT_SPLITS {
            splits += 1;
            let h = T::of((c1 - c0) * p.dt);
            let theta = first_exit(p, state.phi_int, &state.y, f0, &y1, f1, h);
            let ce = c0 + theta.f64() * (c1 - c0);
            // The branches just past the exit, from the interpolant (so that the exit is
            // behind them even where the integrated state falls a rounding short of it).
            let past = hermite(
                &state.y,
                &f0.deriv,
                &y1,
                &f1.deriv,
                h,
                theta,
                Layout { planets: p.planets }.dim(),
            );
            let branches = evaluate(p, state.phi_int, &past, StageTime::new(n, ce, hold), None).branches;
            if theta > T::zero() {
                let (ye, inc_e) = rk4_sub(p, &state, f0, n, (c0, ce), hold)?;
                let at_exit = renormalised(&state, &ye, inc_e);
                let fe = evaluate(
                    p,
                    at_exit.phi_int,
                    &at_exit.y,
                    StageTime::new(n, ce, hold),
                    Some(&f0.branches),
                );
                piece(&Piece {
                    n,
                    c0,
                    c1: ce,
                    hold,
                    phi_int: state.phi_int,
                    y0: &state.y,
                    f0,
                    y1: &ye,
                    f1: &fe,
                });
                state = at_exit;
                c0 = ce;
            }
            // On the load pieces of the sub-step that starts here (an exit within a snap of a
            // pulse corner starts past it).
            let next_hold = 0.5 * (c0 + p.load.next_corner(n, c0));
            start = evaluate(
                p,
                state.phi_int,
                &state.y,
                StageTime::new(n, c0, next_hold),
                Some(&branches),
            );
            f0 = &start;
            continue;
        }
        limited |= f1.exits.any();
        piece(&Piece {
            n,
            c0,
            c1,
            hold,
            phi_int: state.phi_int,
            y0: &state.y,
            f0,
            y1: &y1,
            f1,
        });
        state = end;
        if c1 == 1.0 {
            let next_hold = 0.5 * p.load.next_corner(n + 1, 0.0);
            if f1.exits.any() || !p.load.same_pieces_across(n, hold, next_hold) {
                *out = evaluate(p, state.phi_int, &state.y, StageTime::new(n + 1, 0.0, next_hold), None);
            }
            return Ok(Advanced { state, limited });
        }
        // A pulse corner: the next sub-step holds the load's next pieces.
        let next_hold = 0.5 * (c1 + p.load.next_corner(n, c1));
        let held = (!f1.exits.any()).then_some(&f1.branches);
        start = evaluate(p, state.phi_int, &state.y, StageTime::new(n, c1, next_hold), held);
        f0 = &start;
        c0 = c1;
    }
}
