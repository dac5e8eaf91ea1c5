//! Steps one instance and exposes the end-of-step state and its evaluation.

use super::step::{advance, Piece};
use crate::model::load::StageTime;
use crate::model::params::Params;
use crate::model::real::Real;
use crate::model::rhs::{evaluate_state, Eval};
use crate::model::state::{Layout, State, MAX_DIM};

/// Why an integration stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    #[error(
        "motor speed {speed:.4} rad/s at t = {t:.6} s (step {step}) is outside the measured \
         torque table [{lo}, {hi}] rad/s"
    )]
    OutsideTable {
        t: f64,
        step: i64,
        speed: f64,
        lo: f64,
        hi: f64,
    },
    #[error("the state is not finite at t = {t:.6} s (step {step}): the integration diverged")]
    NonFinite { t: f64, step: i64 },
}

/// An instance being integrated: the state at the end of step `n` (state 0 is the initial
/// state) and the model evaluated there, which is also the first RK4 stage of step `n + 1`.
pub struct Integrator<'a, T: Real> {
    params: &'a Params<T>,
    state: State<T>,
    /// The evaluation at the current state is `evals[current]`; a step writes the next one
    /// into the other entry, which then becomes current (no copy of the ≈ 2 kB evaluation).
    evals: [Eval<T>; 2],
    current: usize,
    n: i64,
    /// Steps that needed more exits than `step::MAX_EVENT_SPLITS` (issue 11 item 1).
    limited_steps: u64,
}

impl<'a, T: Real> Integrator<'a, T> {
    /// Starts at state `initial` at step 0 (t = 0).
    pub fn new(params: &'a Params<T>, initial: State<T>) -> Self {
        let hold = 0.5 * params.load.next_corner(0, 0.0);
        let eval = evaluate_state(params, &initial, StageTime::new(0, 0.0, hold));
        Integrator {
            params,
            state: initial,
            evals: [eval, eval],
            current: 0,
            n: 0,
            limited_steps: 0,
        }
    }

    /// Advances one step; `piece` sees each accepted sub-step (dense output).
    pub fn step(&mut self, piece: &mut dyn FnMut(&Piece<T>)) -> Result<(), RunError> {
        let [first, second] = &mut self.evals;
        let (k1, out) = if self.current == 0 {
            (&*first, second)
        } else {
            (&*second, first)
        };
        let next = advance(self.params, &self.state, self.n, k1, piece, out).map_err(|e| {
            let (lo, hi) = self.table_range();
            RunError::OutsideTable {
                t: self.time(),
                step: self.n,
                speed: e.speed,
                lo,
                hi,
            }
        })?;
        self.limited_steps += next.limited as u64;
        self.stepped(next.state)
    }

    /// The evaluation at the current state and the entry the next step's end evaluation is
    /// written to (see [`Integrator::accept`]).
    pub(super) fn current_and_next(&mut self) -> (&Eval<T>, &mut Eval<T>) {
        let [first, second] = &mut self.evals;
        if self.current == 0 {
            (first, second)
        } else {
            (second, first)
        }
    }

    /// Advances one step that was computed elsewhere, the lane driver's common step
    /// (`super::lanes`): one held sub-step over the whole step with no exit and no pulse
    /// corner, ending at `y1` (relative to the current phase) and renormalised to `end`, its
    /// end evaluation already written to [`Integrator::current_and_next`]. `piece` sees the
    /// sub-step as [`Integrator::step`] would show it.
    pub(super) fn accept(
        &mut self,
        y1: &[T; MAX_DIM],
        end: State<T>,
        piece: &mut dyn FnMut(&Piece<T>),
    ) -> Result<(), RunError> {
        let (f0, f1) = (&self.evals[self.current], &self.evals[1 - self.current]);
        piece(&Piece {
            n: self.n,
            c0: 0.0,
            c1: 1.0,
            hold: 0.5,
            phi_int: self.state.phi_int,
            y0: &self.state.y,
            f0,
            y1,
            f1,
        });
        self.stepped(end)
    }

    /// Moves to the state at the end of a step (its evaluation is the other entry) and checks
    /// it.
    fn stepped(&mut self, state: State<T>) -> Result<(), RunError> {
        self.n += 1;
        self.state = state;
        self.current = 1 - self.current;
        let dim = Layout {
            planets: self.params.planets,
        }
        .dim();
        if !self.state.y[..dim].iter().all(|v| v.is_finite()) {
            return Err(RunError::NonFinite {
                t: self.time(),
                step: self.n,
            });
        }
        if let Some(e) = self.eval().outside_table {
            let (lo, hi) = self.table_range();
            return Err(RunError::OutsideTable {
                t: self.time(),
                step: self.n,
                speed: e.speed,
                lo,
                hi,
            });
        }
        Ok(())
    }

    /// Steps so far that needed more exits than `step::MAX_EVENT_SPLITS`.
    pub fn limited_steps(&self) -> u64 {
        self.limited_steps
    }

    /// Index of the current state (0 = initial).
    pub fn step_index(&self) -> i64 {
        self.n
    }

    /// Time of the current state, s.
    pub fn time(&self) -> f64 {
        self.n as f64 * self.params.dt
    }

    pub fn state(&self) -> &State<T> {
        &self.state
    }

    /// The model evaluated at the current state.
    pub fn eval(&self) -> &Eval<T> {
        &self.evals[self.current]
    }

    pub fn params(&self) -> &'a Params<T> {
        self.params
    }

    fn table_range(&self) -> (f64, f64) {
        match &self.params.design.motor.table {
            Some(t) => (t.speed[0], *t.speed.last().unwrap_or(&f64::NAN)),
            None => (f64::NAN, f64::NAN),
        }
    }
}
