//! Drum load (MODEL.md §5): base torque, trapezoid hardness pulses on the step grid, speed
//! exponent and pick-passing ripple.
//!
//! Time is never a large float here: a stage's time is the integer step `n` plus a fraction
//! `c` of a step, and each pulse corner is stored the same way, so that a load edge falls on
//! the same RK4 stage in every precision (the GPU will use the same representation).

use super::design::LoadDesign;

/// A corner time within this many steps of a grid point is taken to be on it.
pub const GRID_SNAP_STEPS: f64 = 1e-9;

/// A time on the step grid: `t = (step + frac)·dt` with `frac` in [0, 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridTime {
    pub step: i64,
    pub frac: f64,
}

impl GridTime {
    /// Places `t` (s) on the grid of step `dt` (s), snapping to a grid point within
    /// [`GRID_SNAP_STEPS`].
    pub fn new(t: f64, dt: f64) -> Self {
        let x = t / dt;
        let nearest = x.round();
        if (x - nearest).abs() <= GRID_SNAP_STEPS * nearest.abs().max(1.0) {
            return GridTime {
                step: nearest as i64,
                frac: 0.0,
            };
        }
        let step = x.floor();
        GridTime {
            step: step as i64,
            frac: x - step,
        }
    }

    /// Signed steps from `self` to the stage time `(n, c)`: `(n − step) + (c − frac)`.
    #[inline]
    pub fn steps_until(&self, n: i64, c: f64) -> f64 {
        (n - self.step) as f64 + (c - self.frac)
    }
}

/// The time of an RK4 stage: step `n` and fraction `c` in {0, ½}; the stage at `c = 1` is
/// written `(n + 1, 0)` so that it equals the next step's first stage exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageTime {
    pub n: i64,
    pub c: f64,
}

impl StageTime {
    pub fn at_step(n: i64) -> Self {
        StageTime { n, c: 0.0 }
    }
    pub fn mid_step(n: i64) -> Self {
        StageTime { n, c: 0.5 }
    }
    /// Seconds, `(n + c)·dt` (for outputs only).
    pub fn seconds(&self, dt: f64) -> f64 {
        (self.n as f64 + self.c) * dt
    }
}

/// One trapezoid pulse on the grid (MODEL.md §5): rises over `τ` from `t`, holds, falls over
/// `τ` ending at `t + w`; `τ = 0` is the rectangle `t ≤ time < t + w`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pulse {
    pub start: GridTime,
    pub end: GridTime,
    /// Rise time in steps, `τ/dt`.
    pub tau_steps: f64,
    /// Amplitude `A`, relative to `M0`.
    pub amplitude: f64,
}

impl Pulse {
    pub fn new(t: f64, w: f64, tau: f64, amplitude: f64, dt: f64) -> Self {
        Pulse {
            start: GridTime::new(t, dt),
            end: GridTime::new(t + w, dt),
            tau_steps: tau / dt,
            amplitude,
        }
    }

    /// The pulse's value at stage time `(n, c)`: `A·min(1, x/τ, y/τ)` inside, 0 outside, with
    /// `x`, `y` the steps since the start and until the end.
    #[inline]
    pub fn value(&self, time: StageTime) -> f64 {
        let since = self.start.steps_until(time.n, time.c);
        let until = -self.end.steps_until(time.n, time.c);
        if since < 0.0 || until <= 0.0 {
            return 0.0;
        }
        if self.tau_steps > 0.0 {
            self.amplitude * (since / self.tau_steps).min(until / self.tau_steps).min(1.0)
        } else {
            self.amplitude
        }
    }
}

/// The drum load law.
#[derive(Debug, Clone, PartialEq)]
pub struct Load {
    /// Base load `M0`, N·m.
    pub m0: f64,
    /// Speed exponent `β`.
    pub beta: f64,
    /// Drum speed of the loaded steady state `ωd0`, rad/s.
    pub omega_d0: f64,
    /// Pick ripple amplitude relative to `M0`, and picks per revolution.
    pub a_pick: f64,
    pub n_pick: u32,
    pub pulses: Vec<Pulse>,
}

impl Load {
    pub fn new(d: &LoadDesign, omega_d0: f64, dt: f64) -> Self {
        Load {
            m0: d.m0,
            beta: d.beta,
            omega_d0,
            a_pick: d.a_pick,
            n_pick: d.n_pick,
            pulses: d.pulse.iter().map(|p| Pulse::new(p.t, p.w, p.tau, p.a, dt)).collect(),
        }
    }

    /// Hardness factor `h(t) = 1 + Σk Ak·pulse(t)` at a stage time, in f64 (MODEL.md §5).
    #[inline]
    pub fn hardness(&self, time: StageTime) -> f64 {
        1.0 + self.pulses.iter().map(|p| p.value(time)).sum::<f64>()
    }
}
