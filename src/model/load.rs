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

/// The time of an RK4 stage: step `n`, fraction `c` of the step, and the fraction `hold` at
/// which each pulse's piece is chosen (MODEL.md §10: within a sub-step every branch is held;
/// `hold` is the sub-step's midpoint, never a pulse corner). A stage at the end of a step is
/// written `(n + 1, 0)` so that it equals the next step's first stage exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageTime {
    pub n: i64,
    pub c: f64,
    pub hold: f64,
}

impl StageTime {
    /// The stage at fraction `c` of step `n` on the load pieces around `hold` (same step).
    pub fn new(n: i64, c: f64, hold: f64) -> Self {
        if c == 1.0 {
            StageTime {
                n: n + 1,
                c: 0.0,
                hold: hold - 1.0,
            }
        } else {
            StageTime { n, c, hold }
        }
    }
    /// Seconds, `(n + c)·dt` (for outputs only).
    pub fn seconds(&self, dt: f64) -> f64 {
        (self.n as f64 + self.c) * dt
    }
}

/// Which piece of a trapezoid pulse a time lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Piece {
    Off,
    Rise,
    Hold,
    Fall,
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

    /// The piece at fraction `c` of step `n`: `A·min(1, x/τ, y/τ)` inside is the rise
    /// `x/τ`, the hold 1 or the fall `y/τ`, with `x`, `y` the steps since the start and until
    /// the end.
    #[inline]
    pub fn piece(&self, n: i64, c: f64) -> Piece {
        let since = self.start.steps_until(n, c);
        let until = -self.end.steps_until(n, c);
        if since < 0.0 || until <= 0.0 {
            Piece::Off
        } else if self.tau_steps <= 0.0 {
            Piece::Hold
        } else if until <= since && until < self.tau_steps {
            Piece::Fall
        } else if since < self.tau_steps {
            Piece::Rise
        } else {
            Piece::Hold
        }
    }

    /// The pulse's value at stage time `time`, on the piece at `time.hold`.
    #[inline]
    pub fn value(&self, time: StageTime) -> f64 {
        match self.piece(time.n, time.hold) {
            Piece::Off => 0.0,
            Piece::Hold => self.amplitude,
            Piece::Rise => self.amplitude * (self.start.steps_until(time.n, time.c) / self.tau_steps),
            Piece::Fall => self.amplitude * (-self.end.steps_until(time.n, time.c) / self.tau_steps),
        }
    }

    /// The corners of the pulse as fractions of step `n` (possibly outside it): the start and
    /// the end, with a rise time the end of the rise and the start of the fall, or the apex
    /// where they meet when the pulse is shorter than two rise times.
    #[inline]
    pub fn corners(&self, n: i64) -> [Option<f64>; 4] {
        // c where the steps since the start (until the end) equal x.
        let since_at = |x: f64| x - (n - self.start.step) as f64 + self.start.frac;
        let until_at = |x: f64| self.end.frac - x - (n - self.end.step) as f64;
        let (start, end) = (since_at(0.0), until_at(0.0));
        let ramps = self.tau_steps > 0.0;
        let apex = ramps && 2.0 * self.tau_steps > end - start;
        let rise_end = (ramps && !apex).then(|| since_at(self.tau_steps));
        let fall_start = (ramps && !apex).then(|| until_at(self.tau_steps));
        [
            Some(start),
            Some(end),
            rise_end,
            fall_start.or(apex.then_some(0.5 * (start + end))),
        ]
    }

    /// The first corner of the pulse in step `n` after fraction `after` ([`Pulse::corners`]),
    /// or 1: corners within [`GRID_SNAP_STEPS`] of `after` or of the step's end are taken to
    /// be there.
    #[inline]
    pub fn next_corner(&self, n: i64, after: f64) -> f64 {
        self.corners(n)
            .into_iter()
            .flatten()
            .filter(|&c| c > after + GRID_SNAP_STEPS && c < 1.0 - GRID_SNAP_STEPS)
            .fold(1.0, f64::min)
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

    /// The first pulse corner in step `n` after fraction `after`, or 1 (MODEL.md §10: a
    /// step is split at every corner, a known time).
    #[inline]
    pub fn next_corner(&self, n: i64, after: f64) -> f64 {
        self.pulses
            .iter()
            .filter(|p| p.start.step <= n + 1 && p.end.step >= n)
            .map(|p| p.next_corner(n, after))
            .fold(1.0, f64::min)
    }

    /// Whether every pulse is on the same piece at fraction `a` of step `n` and at fraction
    /// `b` of step `n + 1`: when not, a corner lies on the grid point between them and the
    /// stage there is evaluated once for each side.
    #[inline]
    pub fn same_pieces_across(&self, n: i64, a: f64, b: f64) -> bool {
        self.pulses
            .iter()
            .filter(|p| p.start.step <= n + 1 && p.end.step >= n)
            .all(|p| p.piece(n, a) == p.piece(n + 1, b))
    }
}
