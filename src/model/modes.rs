//! Natural frequencies of the linearised mechanics and the RK4 step limits they set
//! (MODEL.md §9 "dt check" and "Modes"; the baseline numbers are in §7).
//!
//! The linearisation of MODEL.md §9: constant mesh stiffness (mean, or each mesh at its
//! stiffest instant), every contact closed, no profile error, no damping, the motor a free
//! inertia (no electrical states, no torque–speed slope) and the drum load a constant torque.
//! What is left is the undamped torsional system `M·ẍ + K·x = 0` of MODEL.md §3, §4, and its
//! modes solve the generalised symmetric problem `K·x = ω²·M·x`: with the Cholesky factor
//! `M = L·Lᵀ` the eigenvalues `ω²` are those of the symmetric `L⁻¹·K·L⁻ᵀ`.
//!
//! The system is assembled twice, in the integrator's coordinates of MODEL.md §6
//! ([`deviation_system`]) and in plain absolute angles ([`absolute_system`]); the two are
//! related by an invertible change of coordinates, so they share their eigenvalues.

use nalgebra::{Cholesky, DMatrix, DVector, SymmetricEigen};

use super::mesh::MeshLaw;
use super::params::Params;
use super::state::{QD, QM, QP, QR, QS};

/// Which constant stiffness stands in for each time-varying mesh (MODEL.md §2, §9).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshStiffness {
    /// The mean mesh stiffnesses `k̄E`, `k̄I`: the modes of MODEL.md §7.
    Mean,
    /// Each mesh at the largest stiffness it reaches over a mesh cycle (all pairs in the zone
    /// summed): the stiffest instant, which bounds the RK4 step (MODEL.md §9). A design whose
    /// meshes use the mean-stiffness variant never leaves `k̄`, so there it is `k̄`.
    Stiffest,
}

impl MeshStiffness {
    /// Sun–planet and planet–ring mesh stiffnesses `(kE, kI)` of `p`, N/m.
    pub fn of(self, p: &Params<f64>) -> (f64, f64) {
        match self {
            MeshStiffness::Mean => (p.sp.k_mean, p.pr.k_mean),
            MeshStiffness::Stiffest => {
                let stiffest = |law: &MeshLaw<f64>| {
                    if law.mean_variant {
                        law.k_mean
                    } else {
                        law.max_stiffness()
                    }
                };
                (stiffest(&p.sp), stiffest(&p.pr))
            }
        }
    }
}

/// An undamped linear system `M·ẍ + K·x = 0`: mass matrix `m` (kg·m², rows of inertia) and
/// stiffness matrix `k` (N·m/rad) in some set of angular coordinates (rad).
#[derive(Debug, Clone, PartialEq)]
pub struct Linearised {
    pub m: DMatrix<f64>,
    pub k: DMatrix<f64>,
}

impl Linearised {
    fn zeros(dim: usize) -> Self {
        Linearised {
            m: DMatrix::zeros(dim, dim),
            k: DMatrix::zeros(dim, dim),
        }
    }

    /// Adds the kinetic energy `½·J·(vᵀ·ẋ)²` of a body of inertia `j` whose absolute speed is
    /// `vᵀ·ẋ`: `M += J·v·vᵀ`, with `v` given by its non-zero entries `(index, coefficient)`.
    fn inertia(&mut self, j: f64, v: &[(usize, f64)]) {
        let v = self.vector(v);
        self.m += j * &v * v.transpose();
    }

    /// Adds the potential energy `½·k·(bᵀ·x)²` of a spring of stiffness `k` whose twist or
    /// compression is `bᵀ·x`: `K += k·b·bᵀ`, `b` given by its non-zero entries.
    fn spring(&mut self, k: f64, b: &[(usize, f64)]) {
        let b = self.vector(b);
        self.k += k * &b * b.transpose();
    }

    fn vector(&self, entries: &[(usize, f64)]) -> DVector<f64> {
        let mut v = DVector::zeros(self.m.nrows());
        for &(i, c) in entries {
            v[i] += c;
        }
        v
    }

    /// Undamped natural frequencies, Hz, ascending ([`natural_frequencies`]).
    pub fn frequencies_hz(&self) -> Vec<f64> {
        natural_frequencies(&self.m, &self.k)
    }
}

/// The linearised mechanics in the integrator's coordinates of MODEL.md §6,
/// `x = [θc, qm, qs, qr, qd, qp1 … qpN]` (rad), with mesh stiffnesses `stiffness`.
///
/// Every absolute angle is `Θj = Kj·θc + qj` (`Ks = 1 + zr/zs`, `Kp = 1 − zr/zp`, `Kr = 0`,
/// `Km = imp·Ks`, `Kd = 1`), so the kinetic energy is `½·(Jc + N·mp·rc²)·θ̇c² +
/// ½·Σj Jj·(Kj·θ̇c + q̇j)²` and the potential energy, in the q alone,
/// `½·kmpe·(qm/imp − qs)² + ½·kpd·qd² + ½·kθr·qr² + Σn ½·kE·(rbs·qs + rbp·qpn)² +
/// ½·kI·(rbr·qr − rbp·qpn)²`.
pub fn deviation_system(p: &Params<f64>, stiffness: MeshStiffness) -> Linearised {
    let c = &p.mech;
    let (k_e, k_i) = stiffness.of(p);
    // θc first, then the deviations in the state's order (MODEL.md §6).
    const THETA_C: usize = 0;
    let q = |j: usize| 1 + j;
    let mut sys = Linearised::zeros(1 + 4 + p.planets);

    sys.inertia(c.j_carrier, &[(THETA_C, 1.0)]);
    sys.inertia(c.j_mpe, &[(THETA_C, c.km), (q(QM), 1.0)]);
    sys.inertia(c.j_s, &[(THETA_C, c.ks), (q(QS), 1.0)]);
    sys.inertia(c.j_r, &[(q(QR), 1.0)]);
    sys.inertia(c.j_d, &[(THETA_C, 1.0), (q(QD), 1.0)]);
    for n in 0..p.planets {
        sys.inertia(c.j_p, &[(THETA_C, c.kp), (q(QP + n), 1.0)]);
    }

    sys.spring(c.k_mpe, &[(q(QM), 1.0 / c.i_mp), (q(QS), -1.0)]);
    sys.spring(c.k_pd, &[(q(QD), 1.0)]);
    sys.spring(c.k_ring, &[(q(QR), 1.0)]);
    for n in 0..p.planets {
        sys.spring(k_e, &[(q(QS), c.rbs), (q(QP + n), c.rbp)]);
        sys.spring(k_i, &[(q(QR), c.rbr), (q(QP + n), -c.rbp)]);
    }
    sys
}

/// Indices of the bodies in [`absolute_system`]'s coordinates.
pub mod absolute {
    /// Motor (with the lumped parallel stage), sun, ring, carrier, drum, then planet 1.
    pub const MOTOR: usize = 0;
    pub const SUN: usize = 1;
    pub const RING: usize = 2;
    pub const CARRIER: usize = 3;
    pub const DRUM: usize = 4;
    pub const PLANET: usize = 5;
}

/// The same linearised mechanics in plain absolute angles
/// `x = [Θm, Θs, Θr, Θc, Θd, Θp1 … ΘpN]` (rad; indices in [`absolute`]): the mass matrix is
/// diagonal (carrier `Jc + N·mp·rc²`), and the springs are the sun-shaft twist `Θm/imp − Θs`,
/// the drum-shaft twist `Θc − Θd`, the ring support `Θr` and the mesh compressions of
/// MODEL.md §3 in angles relative to the carrier, `δEn = rbs·(Θs − Θc) + rbp·(Θpn − Θc)`,
/// `δIn = rbr·(Θr − Θc) − rbp·(Θpn − Θc)`.
pub fn absolute_system(p: &Params<f64>, stiffness: MeshStiffness) -> Linearised {
    use absolute::*;
    let c = &p.mech;
    let (k_e, k_i) = stiffness.of(p);
    let mut sys = Linearised::zeros(PLANET + p.planets);

    sys.inertia(c.j_mpe, &[(MOTOR, 1.0)]);
    sys.inertia(c.j_s, &[(SUN, 1.0)]);
    sys.inertia(c.j_r, &[(RING, 1.0)]);
    sys.inertia(c.j_carrier, &[(CARRIER, 1.0)]);
    sys.inertia(c.j_d, &[(DRUM, 1.0)]);
    for n in 0..p.planets {
        sys.inertia(c.j_p, &[(PLANET + n, 1.0)]);
    }

    sys.spring(c.k_mpe, &[(MOTOR, 1.0 / c.i_mp), (SUN, -1.0)]);
    sys.spring(c.k_pd, &[(CARRIER, 1.0), (DRUM, -1.0)]);
    sys.spring(c.k_ring, &[(RING, 1.0)]);
    for n in 0..p.planets {
        let planet = PLANET + n;
        sys.spring(k_e, &[(SUN, c.rbs), (planet, c.rbp), (CARRIER, -c.rbs - c.rbp)]);
        sys.spring(k_i, &[(RING, c.rbr), (planet, -c.rbp), (CARRIER, -c.rbr + c.rbp)]);
    }
    sys
}

/// Eigenvalues `ω²` (rad²/s²), ascending, of `K·x = ω²·M·x` for a symmetric positive
/// definite `m` and symmetric positive semi-definite `k` (MODEL.md §9): the symmetric
/// eigenvalues of `L⁻¹·K·L⁻ᵀ` with `M = L·Lᵀ`. A free (rigid-body) mode has `ω² = 0` up to
/// round-off; negative round-off is clamped to 0. Where f64 cannot carry the problem (a mass
/// matrix that is not numerically positive definite, or `L⁻¹·K·L⁻ᵀ` overflowing, as for
/// inertias and stiffnesses hundreds of decades apart) every eigenvalue is NaN: callers tell
/// it by [`ModeReport`]'s checks ([`report`], [`DtLimits::checked`]).
///
/// # Panics
/// If the shapes disagree.
pub fn eigenvalues(m: &DMatrix<f64>, k: &DMatrix<f64>) -> Vec<f64> {
    assert_eq!(m.shape(), k.shape(), "mass and stiffness matrices differ in shape");
    let not_carried = vec![f64::NAN; m.nrows()];
    let Some(a) = reduced(m, k).filter(|a| a.iter().all(|v| v.is_finite())) else {
        return not_carried;
    };
    let mut w: Vec<f64> = SymmetricEigen::new(a)
        .eigenvalues
        .iter()
        .map(|&v| if v < 0.0 { 0.0 } else { v })
        .collect();
    w.sort_by(f64::total_cmp);
    w
}

/// The symmetric `L⁻¹·K·L⁻ᵀ` with `M = L·Lᵀ`, if `m` has a Cholesky factor.
fn reduced(m: &DMatrix<f64>, k: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let l = Cholesky::new(m.clone())?.l();
    let l_inv_k = l.solve_lower_triangular(k)?;
    // (L⁻¹·K)ᵀ = K·L⁻ᵀ because K is symmetric, so this is L⁻¹·K·L⁻ᵀ.
    let a = l.solve_lower_triangular(&l_inv_k.transpose())?;
    Some((&a + a.transpose()) * 0.5)
}

/// Undamped natural frequencies `ω/2π`, Hz, ascending, of `K·x = ω²·M·x` ([`eigenvalues`]).
pub fn natural_frequencies(m: &DMatrix<f64>, k: &DMatrix<f64>) -> Vec<f64> {
    eigenvalues(m, k)
        .into_iter()
        .map(|w2| w2.sqrt() / std::f64::consts::TAU)
        .collect()
}

/// Steps per shortest undamped period at the recommended step ([`DtLimits::recommended_s`]).
pub const RECOMMENDED_STEPS_PER_PERIOD: f64 = 10.0;

/// RK4 step limits of MODEL.md §9.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DtLimits {
    /// Largest stable RK4 step `2√2/ωmax`, s (baseline ≈ 84 µs).
    pub max_stable_s: f64,
    /// Recommended step: a tenth of the shortest undamped period at mean stiffness, s
    /// (baseline ≈ 20.6 µs). MODEL.md §10 (issue 11 item 3): with every discontinuity stepped
    /// to and the extremes taken from dense output, the largest step at which the baseline's
    /// peak forces stay within 0.3 % and its speed drop within 0.1 % of their dt → 0 values
    /// (`benches/step_convergence.rs`: 0.04 % at 40 µs, 0.002 % at 20 µs), halved for margin
    /// over drawn designs and the f32 shaders.
    pub recommended_s: f64,
    /// `ωmax`: largest undamped circular natural frequency at the stiffest mesh instant, rad/s.
    pub omega_max_stiffest: f64,
    /// Largest undamped natural frequency at mean stiffness, Hz.
    pub f_max_mean_hz: f64,
}

/// Why a design's modes or step limits cannot be given: f64 cannot carry its linearised
/// system (inertias or stiffnesses far outside any drive's, which the scenario's physical
/// ranges refuse).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModesError {
    /// A natural frequency is not finite.
    #[error(
        "natural frequency {mode} at {stiffness} stiffness is not finite ({value} Hz): f64 \
         cannot carry the linearised system of this design"
    )]
    NonFinite {
        /// 1-based, ascending.
        mode: usize,
        /// `"mean"` or `"stiffest-instant"`.
        stiffness: &'static str,
        value: f64,
    },
    /// A step limit is not finite and > 0 (no mode above 0 Hz, or one that is not finite).
    #[error(
        "the RK4 step limits are not finite and > 0 (largest stable step {max_stable_s} s, \
         recommended {recommended_s} s): the linearised system has no finite highest mode"
    )]
    StepLimit { max_stable_s: f64, recommended_s: f64 },
}

impl DtLimits {
    /// These limits, if both are finite and > 0.
    pub fn checked(self) -> Result<DtLimits, ModesError> {
        let usable = |s: f64| s.is_finite() && s > 0.0;
        if usable(self.max_stable_s) && usable(self.recommended_s) {
            Ok(self)
        } else {
            Err(ModesError::StepLimit {
                max_stable_s: self.max_stable_s,
                recommended_s: self.recommended_s,
            })
        }
    }

    /// From the frequencies (Hz, ascending) at mean stiffness and at the stiffest instant.
    fn from_frequencies(mean_hz: &[f64], stiffest_hz: &[f64]) -> Self {
        let top = |f: &[f64]| *f.last().expect("at least one mode");
        let omega_max_stiffest = std::f64::consts::TAU * top(stiffest_hz);
        let f_max_mean_hz = top(mean_hz);
        DtLimits {
            max_stable_s: 2.0 * std::f64::consts::SQRT_2 / omega_max_stiffest,
            recommended_s: 1.0 / (RECOMMENDED_STEPS_PER_PERIOD * f_max_mean_hz),
            omega_max_stiffest,
            f_max_mean_hz,
        }
    }
}

/// The RK4 step limits of `p` (MODEL.md §9): undamped RK4 is stable while `ω·dt ≤ 2√2` for
/// every mode, the stiffest instant giving the largest `ω`.
/// NaN where f64 cannot carry the system ([`eigenvalues`]): use [`DtLimits::checked`].
pub fn dt_limits(p: &Params<f64>) -> DtLimits {
    DtLimits::from_frequencies(
        &deviation_system(p, MeshStiffness::Mean).frequencies_hz(),
        &deviation_system(p, MeshStiffness::Stiffest).frequencies_hz(),
    )
}

/// Mesh frequency at the loaded steady speed, `zr·ωc/(2π)` with `ωc = ωm/Km`, Hz (MODEL.md
/// §6: both meshes advance `Φ = zr·θc/2π`; baseline ≈ 36.4 Hz, §7). `None` when the base load
/// exceeds the breakdown torque and there is no loaded steady state.
pub fn mesh_frequency_hz(p: &Params<f64>) -> Option<f64> {
    p.steady_motor_speed.map(|omega_m| p.mech.zr_2pi * omega_m / p.mech.km)
}

/// What the `modes` command reports.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeReport {
    /// Undamped natural frequencies at mean mesh stiffness, Hz, ascending (MODEL.md §7).
    pub mean_hz: Vec<f64>,
    /// The same at the stiffest mesh instant, Hz, ascending.
    pub stiffest_hz: Vec<f64>,
    /// RK4 step limits (MODEL.md §9).
    pub dt: DtLimits,
    /// Mesh frequency at the loaded steady speed, Hz ([`mesh_frequency_hz`]).
    pub mesh_frequency_hz: Option<f64>,
}

/// Modes, step limits and mesh frequency of `p`; an error if a frequency or a step limit is
/// not finite (a step limit also if it is 0).
pub fn report(p: &Params<f64>) -> Result<ModeReport, ModesError> {
    let mean_hz = finite_frequencies(p, MeshStiffness::Mean, "mean")?;
    let stiffest_hz = finite_frequencies(p, MeshStiffness::Stiffest, "stiffest-instant")?;
    Ok(ModeReport {
        dt: DtLimits::from_frequencies(&mean_hz, &stiffest_hz).checked()?,
        mean_hz,
        stiffest_hz,
        mesh_frequency_hz: mesh_frequency_hz(p),
    })
}

/// The natural frequencies of `p` at `stiffness` (named `name`), Hz, if all are finite.
fn finite_frequencies(p: &Params<f64>, stiffness: MeshStiffness, name: &'static str) -> Result<Vec<f64>, ModesError> {
    let hz = deviation_system(p, stiffness).frequencies_hz();
    match hz.iter().position(|f| !f.is_finite()) {
        Some(i) => Err(ModesError::NonFinite {
            mode: i + 1,
            stiffness: name,
            value: hz[i],
        }),
        None => Ok(hz),
    }
}
