//! What the integrator carries (MODEL.md §6): deviations from the rigid-body motion.
//!
//! Every body's absolute angle is `Θj = Kj·θc + qj`. The state is the large phase
//! `Φ = zr·θc/(2π)` as an integer cycle count plus a fraction, the carrier speed `ωc`, the
//! deviations `q` and their rates `q̇`, and the four flux linkages. Nothing large ever meets
//! anything small: forces come from the `q` alone, mesh positions from `frac(Φ)` plus small
//! terms.

use super::planetary::MAX_PLANETS;
use super::real::Real;

/// Index of `frac(Φ)` in the state vector, mesh cycles.
pub const PHI: usize = 0;
/// Index of the carrier speed `ωc`, rad/s.
pub const OMEGA_C: usize = 1;
/// First deviation; deviations are ordered motor, sun, ring, drum, planets 1…N.
pub const Q0: usize = 2;
/// Offsets of the bodies within the deviations.
pub const QM: usize = 0;
pub const QS: usize = 1;
pub const QR: usize = 2;
pub const QD: usize = 3;
pub const QP: usize = 4;
/// Largest state dimension: `2 + 2·(4 + N) + 4`.
pub const MAX_DIM: usize = 2 + 2 * (4 + MAX_PLANETS) + 4;

/// Positions of the parts of the state vector for N planets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    pub planets: usize,
}

impl Layout {
    /// Number of deviations `4 + N`.
    pub const fn nq(&self) -> usize {
        4 + self.planets
    }
    /// Index of deviation `j` (`QM`, `QS`, …, `QP + n`).
    pub const fn q(&self, j: usize) -> usize {
        Q0 + j
    }
    /// Index of the rate of deviation `j`.
    pub const fn qdot(&self, j: usize) -> usize {
        Q0 + self.nq() + j
    }
    /// Index of flux `k` (`ψsd, ψsq, ψrd, ψrq`).
    pub const fn flux(&self, k: usize) -> usize {
        Q0 + 2 * self.nq() + k
    }
    /// State dimension.
    pub const fn dim(&self) -> usize {
        Q0 + 2 * self.nq() + 4
    }
}

/// `2⁶⁴`: the unit of the fixed-point phase fraction.
const TWO_64: f64 = 18_446_744_073_709_551_616.0;

/// The integrator's state.
///
/// `Φ = phi_int + phi_frac·2⁻⁶⁴` (MODEL.md §6: an integer cycle count plus a fraction in
/// [0, 1)). The fraction is kept in 64-bit fixed point and each step's increment is added
/// exactly: stored as an f32 in [0, 1) it would round to 6e-8 cycles every step, a phase
/// drift of up to 0.05 cycles over 10 s that moves the stiffness jumps against the load.
/// `y[PHI]` is the fraction rounded to `T`, the value the RK4 stages start from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State<T> {
    /// Integer part of `Φ`, mesh cycles (constant within a step).
    pub phi_int: i64,
    /// Fraction of `Φ` in units of 2⁻⁶⁴ cycles.
    pub phi_frac: u64,
    /// `[frac(Φ), ωc, q…, q̇…, ψsd, ψsq, ψrd, ψrq]`; entries past the layout's dimension are 0.
    pub y: [T; MAX_DIM],
}

impl<T: Real> State<T> {
    pub fn zero() -> Self {
        State {
            phi_int: 0,
            phi_frac: 0,
            y: [T::zero(); MAX_DIM],
        }
    }

    /// Adds `delta` mesh cycles (|delta| < ½) to `Φ` exactly, carrying whole cycles into the
    /// integer part so that the fraction stays in [0, 1) (MODEL.md §6: renormalised after
    /// every step), and refreshes `y[PHI]`.
    #[inline]
    pub fn advance_phase(&mut self, delta: T) {
        let inc = (delta.f64() * TWO_64).round() as i64;
        let total = self.phi_frac as i128 + inc as i128;
        // Wrapping: a runaway phase (a diverging instance) must not panic (issue 10 item 1).
        self.phi_int = self.phi_int.wrapping_add((total >> 64) as i64);
        self.phi_frac = total as u64;
        self.y[PHI] = T::of(self.phi_frac as f64 / TWO_64);
    }

    /// Rounds to another precision.
    pub fn cast<U: Real>(&self) -> State<U> {
        State {
            phi_int: self.phi_int,
            phi_frac: self.phi_frac,
            y: self.y.map(|v| U::of(v.f64())),
        }
    }
}
