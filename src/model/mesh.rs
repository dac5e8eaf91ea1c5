//! One parallel-axis gear mesh with time-varying stiffness, profile error, loss of contact
//! and optional backlash (MODEL.md §2).
//!
//! A mesh is evaluated at its mesh position `u` (mesh cycles, split as an integer cycle and a
//! small fraction so that nothing large meets anything small, MODEL.md §6), its rigid
//! line-of-action compression `δ` and rate `δ̇`.

use super::real::Real;

/// Most tooth pairs a contact zone can hold (`ceil(ε)`; ε < 4 is validated).
pub const MAX_PAIRS: usize = 4;

/// One tooth's profile error as a function of the pair position ξ (MODEL.md §2):
/// `e(ξ) = f_pt + f_fα·sin(2πξ + φ) = pt + a·sin(2πξ) + b·cos(2πξ)`, with `a = f_fα·cos φ`,
/// `b = f_fα·sin φ` precomputed so that a pair needs one sine and cosine for both teeth.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ToothError<T> {
    /// Pitch deviation (sign as it enters this mesh), m.
    pub pt: T,
    /// `f_fα·cos φ`, m.
    pub a: T,
    /// `f_fα·sin φ`, m.
    pub b: T,
}

impl ToothError<f64> {
    /// From the MODEL.md §2 record `(f_pt, f_fα, φ)`.
    pub fn new(f_pt: f64, f_fa: f64, phi: f64) -> Self {
        ToothError {
            pt: f_pt,
            a: f_fa * phi.cos(),
            b: f_fa * phi.sin(),
        }
    }

    pub fn cast<T: Real>(&self) -> ToothError<T> {
        ToothError {
            pt: T::of(self.pt),
            a: T::of(self.a),
            b: T::of(self.b),
        }
    }
}

impl<T: Real> ToothError<T> {
    /// `e(ξ)` from `sin(2πξ)` and `cos(2πξ)`.
    #[inline(always)]
    pub fn at(&self, sin: T, cos: T) -> T {
        self.pt + self.a * sin + self.b * cos
    }
}

/// Constant data of one mesh kind (sun–planet or planet–ring), shared by the N meshes.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshLaw<T> {
    /// Contact ratio `ε`.
    pub eps: T,
    /// `1/ε`.
    pub inv_eps: T,
    /// Tooth pairs `ceil(ε)`.
    pub pairs: usize,
    /// Peak single-pair stiffness `k̂`, N/m, scaled so the mean mesh stiffness is `k̄`.
    pub k_hat: T,
    /// Mean mesh stiffness `k̄`, N/m.
    pub k_mean: T,
    /// Shape factor `a`.
    pub shape_a: T,
    /// Tip relief length `ξr` (0: none).
    pub relief: T,
    /// Mesh damping `cm`, N·s/m; a pair's damping is `cp = cm·kp/k̄`.
    pub c_mesh: T,
    /// `cm/k̄`, s.
    pub c_over_k: T,
    /// Backlash `b`, m (back-side contact only when present).
    pub backlash: Option<T>,
    /// Mean-stiffness variant ("fluctuation ignored").
    pub mean_variant: bool,
}

/// Relative mean of the single-pair stiffness over the zone,
/// `∫₀¹ (1 − a(2ξ−1)²)·r(ξ) dξ` with the linear tip-relief ramp `r` of length `h`:
/// `(1 − a/3) − (1 − a)·h − (4/3)·a·h² + (2/3)·a·h³` (integrated by hand, MODEL.md §2).
pub fn mean_shape(a: f64, h: f64) -> f64 {
    (1.0 - a / 3.0) - (1.0 - a) * h - 4.0 / 3.0 * a * h * h + 2.0 / 3.0 * a * h * h * h
}

impl MeshLaw<f64> {
    /// Builds the law of MODEL.md §2 from the contact ratio, mean stiffness, shape factor, tip
    /// relief, damping ratio, the two gears' base radii and bare inertias, and the backlash.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        eps: f64,
        k_mean: f64,
        shape_a: f64,
        relief: f64,
        zeta: f64,
        (rb1, j1): (f64, f64),
        (rb2, j2): (f64, f64),
        backlash: Option<f64>,
        mean_variant: bool,
    ) -> Self {
        let me = 1.0 / (rb1 * rb1 / j1 + rb2 * rb2 / j2);
        let c_mesh = 2.0 * zeta * (k_mean * me).sqrt();
        MeshLaw {
            eps,
            inv_eps: 1.0 / eps,
            pairs: eps.ceil() as usize,
            k_hat: k_mean / (eps * mean_shape(shape_a, relief)),
            k_mean,
            shape_a,
            relief,
            c_mesh,
            c_over_k: c_mesh / k_mean,
            backlash,
            mean_variant,
        }
    }

    pub fn cast<T: Real>(&self) -> MeshLaw<T> {
        MeshLaw {
            eps: T::of(self.eps),
            inv_eps: T::of(self.inv_eps),
            pairs: self.pairs,
            k_hat: T::of(self.k_hat),
            k_mean: T::of(self.k_mean),
            shape_a: T::of(self.shape_a),
            relief: T::of(self.relief),
            c_mesh: T::of(self.c_mesh),
            c_over_k: T::of(self.c_over_k),
            backlash: self.backlash.map(T::of),
            mean_variant: self.mean_variant,
        }
    }

    /// Largest mesh stiffness over a mesh cycle (sum over the pairs in the zone), N/m,
    /// sampled on a fine grid plus the instants just before and after each pair change.
    pub fn max_stiffness(&self) -> f64 {
        let mut best = 0.0_f64;
        let mut probe = |f: f64| {
            let k: f64 = (0..self.pairs)
                .map(|j| (f + j as f64) * self.inv_eps)
                .filter(|&xi| xi < 1.0)
                .map(|xi| self.pair_stiffness(xi))
                .sum();
            best = best.max(k);
        };
        const SAMPLES: usize = 4096;
        for i in 0..SAMPLES {
            probe(i as f64 / SAMPLES as f64);
        }
        for j in 0..self.pairs {
            let f = (self.eps - j as f64).rem_euclid(1.0);
            probe((f - 1e-12).rem_euclid(1.0));
            probe(f);
        }
        best
    }
}

impl<T: Real> MeshLaw<T> {
    /// Single-pair stiffness `kp(ξ) = k̂·(1 − a(2ξ − 1)²)·r(ξ)`, N/m, for ξ in [0, 1).
    #[inline(always)]
    pub fn pair_stiffness(&self, xi: T) -> T {
        let one = T::one();
        let two = T::of(2.0);
        let x = two * xi - one;
        let k = self.k_hat * (one - self.shape_a * x * x);
        if self.relief > T::zero() {
            let ramp = (xi / self.relief).min((one - xi) / self.relief).min(one);
            k * ramp
        } else {
            k
        }
    }
}

/// A mesh's result at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MeshState<T> {
    /// Mesh force `F = Σ Fj` along the line of action, N.
    pub force: T,
    /// Rigid line-of-action compression `δ`, m (the divergence check bounds it).
    pub compression: T,
    /// Force of pair j, N (zero outside the zone; the mean-stiffness variant shares `F` in
    /// proportion to the pairs' stiffnesses): the tooth load spectra read it.
    pub pair_force: [T; MAX_PAIRS],
    /// Integer mesh cycle `floor(u)`: the cycle in which pair 0 entered the zone.
    pub cycle: i64,
    /// Bit j set: pair j is inside the zone (`ξj < 1`).
    pub in_zone: u8,
    /// Bit j set: pair j is in contact (`δj > 0`), MODEL.md §9.
    pub contact: u8,
}

/// Where a mesh is and which teeth are in it.
#[derive(Debug, Clone, Copy)]
pub struct MeshPosition<T> {
    /// Integer part of the large phase `Φ`, mesh cycles.
    pub phi_int: i64,
    /// Small part of the mesh position: `frac(Φ) + local + γ`, mesh cycles (|·| of order 1).
    pub small: T,
    /// Tooth offset of gear 1 at this mesh (MODEL.md §3).
    pub offset1: i64,
    /// Tooth offset of gear 2 at this mesh.
    pub offset2: i64,
}

/// Evaluates one mesh (MODEL.md §2): pairs `j = 0 … ceil(ε) − 1` at `ξj = (frac(u) + j)/ε`,
/// pair `j` carrying tooth `(floor(u) − j + offset) mod z` of each gear; `teeth1`, `teeth2`
/// are the two gears' error records as they enter this mesh.
#[inline]
pub fn evaluate<T: Real>(
    law: &MeshLaw<T>,
    pos: &MeshPosition<T>,
    teeth1: &[ToothError<T>],
    teeth2: &[ToothError<T>],
    delta: T,
    delta_rate: T,
) -> MeshState<T> {
    let fl = pos.small.floor();
    let frac = pos.small - fl;
    // A non-finite or runaway state (a stage of a diverging step) has no meaningful cycle:
    // it takes 0 and wraps instead of panicking, the step's state is non-finite or its
    // compression beyond the bound, and the instance ends as diverged (issue 10 item 1).
    let cycle = pos.phi_int.wrapping_add(fl.to_i64().unwrap_or(0));
    let two_pi = T::TAU();
    let zero = T::zero();
    let mut out = MeshState {
        force: zero,
        compression: delta,
        pair_force: [zero; MAX_PAIRS],
        cycle,
        in_zone: 0,
        contact: 0,
    };
    // Mean-stiffness variant: stiffness-weighted error of the pairs in the zone.
    let (mut k_sum, mut ke_sum) = (zero, zero);
    for j in 0..law.pairs {
        let xi = (frac + T::of(j as f64)) * law.inv_eps;
        if xi >= T::one() {
            break;
        }
        out.in_zone |= 1 << j;
        let m = cycle.wrapping_sub(j as i64);
        let t1 = m.wrapping_add(pos.offset1).rem_euclid(teeth1.len() as i64) as usize;
        let t2 = m.wrapping_add(pos.offset2).rem_euclid(teeth2.len() as i64) as usize;
        let (s, c) = (two_pi * xi).sin_cos();
        let e = teeth1[t1].at(s, c) + teeth2[t2].at(s, c);
        let kp = law.pair_stiffness(xi);
        let dj = delta - e;
        if dj > zero {
            out.contact |= 1 << j;
        }
        if law.mean_variant {
            k_sum += kp;
            ke_sum += kp * e;
            out.pair_force[j] = kp;
        } else {
            out.pair_force[j] = contact_force(kp, kp * law.c_over_k, dj, delta_rate, law.backlash);
            out.force += out.pair_force[j];
        }
    }
    if law.mean_variant {
        let e_bar = ke_sum / k_sum;
        out.force = contact_force(law.k_mean, law.c_mesh, delta - e_bar, delta_rate, law.backlash);
        let share = out.force / k_sum;
        for f in out.pair_force.iter_mut() {
            *f *= share;
        }
    }
    out
}

/// Force of one contact of stiffness `k` and damping `c` at deformation `d` (MODEL.md §2):
/// `max(0, k·d + c·δ̇)` when `d > 0`; with backlash `b`, `min(0, k·(d + b) + c·δ̇)` when
/// `d + b < 0`; else zero.
#[inline(always)]
pub fn contact_force<T: Real>(k: T, c: T, d: T, rate: T, backlash: Option<T>) -> T {
    let zero = T::zero();
    if d > zero {
        (k * d + c * rate).max(zero)
    } else if let Some(b) = backlash {
        if d + b < zero {
            (k * (d + b) + c * rate).min(zero)
        } else {
            zero
        }
    } else {
        zero
    }
}
