//! One parallel-axis gear mesh with time-varying stiffness, profile error, loss of contact
//! and optional backlash (MODEL.md §2).
//!
//! A mesh is evaluated at its mesh position `u` (mesh cycles, split as an integer cycle and a
//! small fraction so that nothing large meets anything small, MODEL.md §6), its rigid
//! line-of-action compression `δ` and rate `δ̇`.

use super::real::{sin_cos_turns, Real};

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
            a: f_fa * libm::cos(phi),
            b: f_fa * libm::sin(phi),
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

/// The contact side a pair (or, in the mean-stiffness variant, the mesh) is held on over a
/// sub-step (MODEL.md §10, issue 11 item 1), as the `u8` both backends store.
pub mod side {
    /// `δj + b ≥ 0` and `δj ≤ 0`: no force.
    pub const FREE: u8 = 0;
    /// `δj > 0` and `k·δj + c·δ̇ > 0`: force `k·δj + c·δ̇`.
    pub const FRONT: u8 = 1;
    /// `δj > 0` and `k·δj + c·δ̇ ≤ 0`: the clamp `max(0, ·)` holds the force at 0.
    pub const FRONT_CLAMPED: u8 = 2;
    /// Backlash `b`, `δj + b < 0` and `k·(δj + b) + c·δ̇ < 0`: force `k·(δj + b) + c·δ̇`.
    pub const BACK: u8 = 3;
    /// Backlash, `δj + b < 0` and `k·(δj + b) + c·δ̇ ≥ 0`: held at 0.
    pub const BACK_CLAMPED: u8 = 4;
}

/// The branch of one mesh's piecewise-smooth force law, held over a sub-step (MODEL.md §10):
/// the cycle whose teeth are in mesh, the segment `[lo, hi)` of the mesh position's fraction
/// between two consecutive instants where a pair enters or leaves the zone or passes a
/// tip-relief corner, and each pair's contact side. Within a segment the pairs in the zone
/// and their relief ramps are fixed, so the stiffness is one polynomial in the position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshBranch<T> {
    pub cycle: i64,
    pub lo: T,
    pub hi: T,
    /// [`side`] of pair j; in the mean-stiffness variant entry 0 is the mesh's.
    pub sides: [u8; MAX_PAIRS],
    /// Pair 0's teeth in `cycle`, `(cycle + offset) mod z` of each gear (`first_teeth`),
    /// found where the branch is born so that held evaluations, which keep the cycle, take
    /// no integer division (issue 12 item 3: 2 per mesh, 64 per step before).
    pub teeth: (u32, u32),
}

/// Bits of a mesh's exit mask: which held branch the state has left (issue 11 item 1).
pub mod exit {
    /// The position's fraction reached `hi` (a pair enters the zone or passes a corner).
    pub const UP: u16 = 1;
    /// The position's fraction fell below `lo`.
    pub const DOWN: u16 = 2;
    /// Pair j's contact test (`δj` through 0, or with backlash `δj + b`): bit `4 << 2j`.
    pub const fn side(j: usize) -> u16 {
        4 << (2 * j)
    }
    /// Pair j's clamp (or, for a free pair with backlash, `δj + b` through 0): `8 << 2j`.
    pub const fn clamp(j: usize) -> u16 {
        8 << (2 * j)
    }
}

impl<T: Real> MeshLaw<T> {
    /// Where in `[0, 1)` of the position's fraction the pieces of the force law meet: 0, 1,
    /// and for each pair j the zone exit `ε − j` and the relief corners `ξr·ε − j`,
    /// `(1 − ξr)·ε − j` that fall inside (MODEL.md §2). Passed to `f` one by one.
    #[inline]
    fn for_each_break(&self, mut f: impl FnMut(T)) {
        f(T::zero());
        f(T::one());
        for j in 0..self.pairs {
            let jj = T::of(j as f64);
            f(self.eps - jj);
            if self.relief > T::zero() {
                f(self.relief * self.eps - jj);
                f((T::one() - self.relief) * self.eps - jj);
            }
        }
    }

    /// The segment `[lo, hi)` with `lo ≤ x < hi`, for `x` in `[0, 1)`.
    #[inline]
    pub fn segment_at(&self, x: T) -> (T, T) {
        let (mut lo, mut hi) = (T::zero(), T::one());
        self.for_each_break(|b| {
            if b <= x && b > lo {
                lo = b;
            }
            if b > x && b < hi {
                hi = b;
            }
        });
        (lo, hi)
    }

    /// Whether pair j is in the zone on a segment whose midpoint is `mid`, and its relief ramp
    /// there: `Some(true)` rising `ξ/ξr`, `Some(false)` falling `(1 − ξ)/ξr`, `None` flat.
    #[inline(always)]
    pub(crate) fn pair_shape(&self, mid: T, j: usize) -> (bool, Option<bool>) {
        let xm = (mid + T::of(j as f64)) * self.inv_eps;
        if xm >= T::one() {
            return (false, None);
        }
        if self.relief <= T::zero() {
            return (true, None);
        }
        if xm < self.relief {
            (true, Some(true))
        } else if xm > T::one() - self.relief {
            (true, Some(false))
        } else {
            (true, None)
        }
    }

    /// Single-pair stiffness on a held relief ramp (see [`MeshLaw::pair_stiffness`]).
    #[inline(always)]
    fn pair_stiffness_on(&self, xi: T, ramp: Option<bool>) -> T {
        let one = T::one();
        let x = T::of(2.0) * xi - one;
        let k = self.k_hat * (one - self.shape_a * x * x);
        match ramp {
            Some(true) => k * (xi / self.relief),
            Some(false) => k * ((one - xi) / self.relief),
            None => k,
        }
    }
}

/// How a mesh evaluation chooses its branch: all of it from the state (at a grid point or
/// after an event), or all of it held.
#[derive(Debug, Clone, Copy)]
pub enum Hold<'a, T> {
    Natural,
    Held(&'a MeshBranch<T>),
}

/// A mesh evaluated on a branch: its state, the branch, and the exit mask ([`exit`]) of the
/// held branches this state has left (always 0 for a natural evaluation).
#[derive(Debug, Clone, Copy)]
pub struct MeshEval<T> {
    pub state: MeshState<T>,
    pub branch: MeshBranch<T>,
    pub exits: u16,
}

/// The contact side the state is on (`contact_force`'s branches).
#[inline(always)]
fn natural_side<T: Real>(d: T, front: T, back: T, backlash: bool, b: T) -> u8 {
    let zero = T::zero();
    if d > zero {
        if front > zero {
            side::FRONT
        } else {
            side::FRONT_CLAMPED
        }
    } else if backlash && d + b < zero {
        if back < zero {
            side::BACK
        } else {
            side::BACK_CLAMPED
        }
    } else {
        side::FREE
    }
}

/// The two exit functions of a contact held on `held` (issue 11 item 1), each `(g, left)`:
/// `g` is continuous in the state and the branch is left when `left` holds; the tests are
/// exactly the negations of `natural_side`'s, so a state that has left no branch has its
/// natural branches. `front = k·d + c·δ̇`, `back = k·(d + b) + c·δ̇`.
#[inline(always)]
pub fn side_exits<T: Real>(held: u8, d: T, front: T, back: T, backlash: bool, b: T) -> [(T, bool); 2] {
    let zero = T::zero();
    match held {
        side::FRONT => [(-d, d <= zero), (-front, front <= zero)],
        side::FRONT_CLAMPED => [(-d, d <= zero), (front, front > zero)],
        side::BACK => [(d + b, d + b >= zero), (back, back >= zero)],
        side::BACK_CLAMPED => [(d + b, d + b >= zero), (-back, back < zero)],
        _ => [(d, d > zero), (-(d + b), backlash && d + b < zero)],
    }
}

/// Force of a contact held on side `s` (MODEL.md §2): `k·d + c·δ̇` in front contact,
/// `k·(d + b) + c·δ̇` in back contact, else zero.
#[inline(always)]
fn force_on<T: Real>(s: u8, front: T, back: T) -> T {
    match s {
        side::FRONT => front,
        side::BACK => back,
        _ => T::zero(),
    }
}

/// Evaluates one mesh (MODEL.md §2): pairs `j = 0 … ceil(ε) − 1` at `ξj = (frac(u) + j)/ε`,
/// pair `j` carrying tooth `(floor(u) − j + offset) mod z` of each gear; `teeth1`, `teeth2`
/// are the two gears' error records as they enter this mesh. The branch is the state's own.
#[inline]
pub fn evaluate<T: Real>(
    law: &MeshLaw<T>,
    pos: &MeshPosition<T>,
    teeth1: &[ToothError<T>],
    teeth2: &[ToothError<T>],
    delta: T,
    delta_rate: T,
) -> MeshState<T> {
    evaluate_on(law, pos, teeth1, teeth2, delta, delta_rate, Hold::Natural).state
}

/// [`evaluate`] on a branch (MODEL.md §10, issue 11 item 1). Held, the position's fraction is
/// `u − cycle` (it may leave `[0, 1)` by a little), the pairs in the zone, their relief ramps
/// and contact sides are the branch's, and the exit mask says which of them the state has
/// left. Natural, the branch is found from the state first: a state that has left no held
/// branch gives the same bits either way.
// Inlined into its callers: returned through memory, its result was read back in wider
// loads than it was stored with (`perf annotate`: 24 % of `rhs::evaluate` on two loads after
// the call); inlined, `drumdrive study` on the 5 µs seam study (64 instances, 1 thread) took
// 6.45 s instead of 7.69 s, both builds side by side (2026-12-18, AMD EPYC guest;
// benches/RESULTS-cpu.md).
#[inline(always)]
pub fn evaluate_on<T: Real>(
    law: &MeshLaw<T>,
    pos: &MeshPosition<T>,
    teeth1: &[ToothError<T>],
    teeth2: &[ToothError<T>],
    delta: T,
    delta_rate: T,
    hold: Hold<'_, T>,
) -> MeshEval<T> {
    let zero = T::zero();
    let (cycle, lo, hi, teeth) = match hold {
        Hold::Held(b) => (b.cycle, b.lo, b.hi, b.teeth),
        Hold::Natural => {
            let fl = pos.small.floor();
            let (lo, hi) = law.segment_at(pos.small - fl);
            // A non-finite or runaway state (a stage of a diverging step) has no meaningful
            // cycle: it takes 0 and wraps instead of panicking, the step's state is non-finite
            // or its compression beyond the bound, and the instance ends as diverged (issue 10
            // item 1).
            let cycle = pos.phi_int.wrapping_add(fl.to_i64().unwrap_or(0));
            (cycle, lo, hi, first_teeth(pos, cycle, teeth1.len(), teeth2.len()))
        }
    };
    let frac = pos.small - T::of(cycle.wrapping_sub(pos.phi_int) as f64);
    let mid = T::of(0.5) * (lo + hi);
    // Everything is gathered in locals and the result built once at the end.
    let mut sides = match hold {
        Hold::Held(b) => b.sides,
        Hold::Natural => [side::FREE; MAX_PAIRS],
    };
    let mut exits = 0;
    if let Hold::Held(_) = hold {
        if frac >= hi {
            exits |= exit::UP;
        }
        if frac < lo {
            exits |= exit::DOWN;
        }
    }
    let (mut in_zone, mut contact) = (0u8, 0u8);
    let mut force = zero;
    let mut pair_force = [zero; MAX_PAIRS];
    let (has_b, b) = (law.backlash.is_some(), law.backlash.unwrap_or(zero));
    // Mean-stiffness variant: stiffness-weighted error of the pairs in the zone.
    let (mut k_sum, mut ke_sum) = (zero, zero);
    for j in 0..law.pairs {
        let (zone, ramp) = law.pair_shape(mid, j);
        if !zone {
            break;
        }
        in_zone |= 1 << j;
        let (e, kp) = pair_terms(law, teeth1, teeth2, teeth, frac, j, ramp);
        let dj = delta - e;
        if dj > zero {
            contact |= 1 << j;
        }
        if law.mean_variant {
            k_sum += kp;
            ke_sum += kp * e;
            pair_force[j] = kp;
        } else {
            let cp = kp * law.c_over_k;
            let front = kp * dj + cp * delta_rate;
            let back = kp * (dj + b) + cp * delta_rate;
            exits |= contact_exits(&mut sides[j], hold, j, dj, front, back, has_b, b);
            pair_force[j] = force_on(sides[j], front, back);
            force += pair_force[j];
        }
    }
    if law.mean_variant {
        let d = delta - ke_sum / k_sum;
        let front = law.k_mean * d + law.c_mesh * delta_rate;
        let back = law.k_mean * (d + b) + law.c_mesh * delta_rate;
        exits |= contact_exits(&mut sides[0], hold, 0, d, front, back, has_b, b);
        force = force_on(sides[0], front, back);
        let share = force / k_sum;
        for f in pair_force.iter_mut() {
            *f *= share;
        }
    }
    MeshEval {
        state: MeshState {
            force,
            compression: delta,
            pair_force,
            cycle,
            in_zone,
            contact,
        },
        branch: MeshBranch {
            cycle,
            lo,
            hi,
            sides,
            teeth,
        },
        exits,
    }
}

/// The teeth of pair 0 in cycle `cycle`: `(cycle + offset) mod z` of each gear (MODEL.md §3).
/// The WGSL twin (`pair_terms` in shaders/model/mesh.wgsl) takes each pair's remainder
/// itself; the indices are the same.
#[inline(always)]
fn first_teeth<T>(pos: &MeshPosition<T>, cycle: i64, z1: usize, z2: usize) -> (u32, u32) {
    (
        cycle.wrapping_add(pos.offset1).rem_euclid(z1 as i64) as u32,
        cycle.wrapping_add(pos.offset2).rem_euclid(z2 as i64) as u32,
    )
}

/// Tooth `(t0 − j) mod z` for `t0 < z`: pair j meets the teeth j cycles before pair 0's
/// (a subtraction and, for gears with fewer teeth than pairs, a few additions instead of a
/// second integer division).
#[inline(always)]
pub(crate) fn back(t0: usize, j: usize, z: usize) -> usize {
    let mut t = t0 as i64 - j as i64;
    while t < 0 {
        t += z as i64;
    }
    t as usize
}

/// Pair j's profile error `e1 + e2` and stiffness at the mesh's fraction `frac` with relief
/// ramp `ramp` (MODEL.md §2): `ξj = (frac + j)/ε`, teeth `(cycle − j + offset) mod z`, from
/// pair 0's teeth `teeth` ([`first_teeth`]).
#[inline(always)]
fn pair_terms<T: Real>(
    law: &MeshLaw<T>,
    teeth1: &[ToothError<T>],
    teeth2: &[ToothError<T>],
    teeth: (u32, u32),
    frac: T,
    j: usize,
    ramp: Option<bool>,
) -> (T, T) {
    let xi = (frac + T::of(j as f64)) * law.inv_eps;
    let t1 = back(teeth.0 as usize, j, teeth1.len());
    let t2 = back(teeth.1 as usize, j, teeth2.len());
    let (s, c) = sin_cos_turns(xi);
    (
        teeth1[t1].at(s, c) + teeth2[t2].at(s, c),
        law.pair_stiffness_on(xi, ramp),
    )
}

/// Sets a natural contact's side, or tests a held one: the exit bits of contact `j`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn contact_exits<T: Real>(s: &mut u8, hold: Hold<'_, T>, j: usize, d: T, front: T, back: T, has_b: bool, b: T) -> u16 {
    match hold {
        Hold::Natural => {
            *s = natural_side(d, front, back, has_b, b);
            0
        }
        Hold::Held(_) => {
            let [contact, clamp] = side_exits(*s, d, front, back, has_b, b);
            (if contact.1 { exit::side(j) } else { 0 }) | (if clamp.1 { exit::clamp(j) } else { 0 })
        }
    }
}

/// The exit function `(g, left)` of exit bit `bit` of a mesh held on `branch` at the given
/// position and compression (issue 11 item 1): the root finder locates `g = 0` on the
/// interpolated state. Position exits are `u − cycle − hi` and `lo − (u − cycle)`.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn exit_value<T: Real>(
    law: &MeshLaw<T>,
    pos: &MeshPosition<T>,
    teeth1: &[ToothError<T>],
    teeth2: &[ToothError<T>],
    delta: T,
    delta_rate: T,
    branch: &MeshBranch<T>,
    bit: u16,
) -> (T, bool) {
    let frac = pos.small - T::of(branch.cycle.wrapping_sub(pos.phi_int) as f64);
    if bit == exit::UP {
        return (frac - branch.hi, frac >= branch.hi);
    }
    if bit == exit::DOWN {
        return (branch.lo - frac, frac < branch.lo);
    }
    let j = (bit.trailing_zeros() as usize - 2) / 2;
    let which = (bit.trailing_zeros() as usize - 2) % 2;
    let zero = T::zero();
    let (has_b, b) = (law.backlash.is_some(), law.backlash.unwrap_or(zero));
    let mid = T::of(0.5) * (branch.lo + branch.hi);
    let teeth = branch.teeth;
    let pair_terms = |j: usize| {
        let (_, ramp) = law.pair_shape(mid, j);
        pair_terms(law, teeth1, teeth2, teeth, frac, j, ramp)
    };
    let (d, k, c) = if law.mean_variant {
        let (mut k_sum, mut ke_sum) = (zero, zero);
        for j in 0..law.pairs {
            if !law.pair_shape(mid, j).0 {
                break;
            }
            let (e, kp) = pair_terms(j);
            k_sum += kp;
            ke_sum += kp * e;
        }
        (delta - ke_sum / k_sum, law.k_mean, law.c_mesh)
    } else {
        let (e, kp) = pair_terms(j);
        (delta - e, kp, kp * law.c_over_k)
    };
    let front = k * d + c * delta_rate;
    let back = k * (d + b) + c * delta_rate;
    side_exits(branch.sides[j], d, front, back, has_b, b)[which]
}
