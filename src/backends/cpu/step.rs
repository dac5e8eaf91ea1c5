//! One fixed-step classical RK4 step (MODEL.md §6).
//!
//! CPU twin of `shaders/backends/step.wgsl`.
//!
//! The first stage is passed in: it is the evaluation at the end of the previous step, so the
//! end-of-step state that outputs and statistics observe costs no extra evaluation.

use crate::model::load::StageTime;
use crate::model::motor::OutsideTable;
use crate::model::params::Params;
use crate::model::real::Real;
use crate::model::rhs::{evaluate, Eval};
use crate::model::state::{Layout, State, MAX_DIM, PHI};

/// `y + h·k` on the first `dim` components.
#[inline(always)]
fn axpy<T: Real>(y: &[T; MAX_DIM], h: T, k: &[T; MAX_DIM], dim: usize) -> [T; MAX_DIM] {
    let mut out = *y;
    for i in 0..dim {
        out[i] = y[i] + h * k[i];
    }
    out
}

/// Advances `s` from step `n` to `n + 1`; `k1` is the evaluation at `(s, n)`. Returns the
/// renormalised end state, or the first table excursion met by a stage.
#[inline]
pub fn rk4_step<T: Real>(p: &Params<T>, s: &State<T>, n: i64, k1: &Eval<T>) -> Result<State<T>, OutsideTable> {
    let dim = Layout { planets: p.planets }.dim();
    let dt = T::of(p.dt);
    let half = T::of(0.5) * dt;
    let k2 = evaluate(p, s.phi_int, &axpy(&s.y, half, &k1.deriv, dim), StageTime::mid_step(n));
    let k3 = evaluate(p, s.phi_int, &axpy(&s.y, half, &k2.deriv, dim), StageTime::mid_step(n));
    let k4 = evaluate(p, s.phi_int, &axpy(&s.y, dt, &k3.deriv, dim), StageTime::at_step(n + 1));
    if let Some(e) = k1
        .outside_table
        .or(k2.outside_table)
        .or(k3.outside_table)
        .or(k4.outside_table)
    {
        return Err(e);
    }
    let sixth = dt / T::of(6.0);
    let two = T::of(2.0);
    let increment = |i: usize| sixth * (k1.deriv[i] + two * (k2.deriv[i] + k3.deriv[i]) + k4.deriv[i]);
    let mut next = *s;
    for i in (PHI + 1)..dim {
        next.y[i] = s.y[i] + increment(i);
    }
    next.advance_phase(increment(PHI));
    Ok(next)
}
