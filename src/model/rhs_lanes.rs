//! The held right-hand side of [`super::rhs`] for W instances at once (issue 12 item 1): the
//! evaluation of a sub-step's stages on branches held from its start, which is 99.6–99.9 %
//! of the work of a study (benches/RESULTS-cpu.md, 2026-12-22).
//!
//! Vector twin of `rhs.rs`, read side by side. The branch-free equations (shafts, motor,
//! accelerations) are the same functions in both, generic over
//! [`super::equations::Number`]; the rest (the meshes on held branches, the drum load) is
//! the scalar expression term by term in [`Wide`] lanes. So lane `l` has the bits of the
//! scalar evaluation of instance `l` (`tests/lanes.rs`). What the scalar code decides by
//! branching on a held branch (the pairs in the zone, their relief ramps and contact sides,
//! the load's floor) is a [`Mask`] fixed for the sub-step ([`HeldBranches`]); what it looks
//! up (the teeth in mesh) is gathered once per sub-step. The scalar code stays the
//! reference: natural evaluations, exits, pulse corners and every other model form are only
//! there.
//!
//! In lanes: the d-q motor, fluctuating mesh stiffness with or without tip relief and
//! backlash, any speed exponent (the power lane by lane through `libm`) and pick ripple.
//! Instances whose structure differs (planets, pairs in the zone, which options are on) do
//! not share a vector ([`LaneParams::new`]).

use super::branches::Branches;
use super::equations::{motor_speed, shaft_torques, write_accelerations, Torques};
use super::lanes::{sin_cos_turns, Mask, Wide};
use super::mesh::{back as tooth_back, side, MeshBranch, MeshLaw, ToothError, MAX_PAIRS};
use super::motor::{stator_currents, DqLaw, MotorLaw};
use super::params::{Mechanics, Params};
use super::planetary::MAX_PLANETS;
use super::real::INV_TWO_PI;
use super::state::{Layout, MAX_DIM, OMEGA_C, PHI, QD, QP, QR, QS};

/// What [`MeshLaw`] gives a held evaluation, lane by lane.
#[derive(Debug, Clone, Copy)]
pub struct LaneMeshLaw<const W: usize> {
    pub inv_eps: Wide<W>,
    pub k_hat: Wide<W>,
    pub shape_a: Wide<W>,
    pub relief: Wide<W>,
    pub c_over_k: Wide<W>,
    /// The backlash, 0 without (as `backlash.unwrap_or(0)` in the scalar law).
    pub b: Wide<W>,
    /// Tooth pairs `ceil(ε)`, the same in every lane.
    pub pairs: usize,
    /// Tip relief is on (in every lane).
    pub has_relief: bool,
    /// Backlash is on (in every lane).
    pub has_backlash: bool,
}

/// The drum load constants of [`super::params::LoadLaw`], lane by lane.
#[derive(Debug, Clone, Copy)]
pub struct LaneLoadLaw<const W: usize> {
    pub beta: Wide<W>,
    pub omega_d0: Wide<W>,
    pub omega_floor: Wide<W>,
    pub pick: Wide<W>,
    pub n_pick: Wide<W>,
    /// `β ≠ 0` (in every lane).
    pub speed_dependent: bool,
    /// `apick ≠ 0` (in every lane).
    pub has_pick: bool,
}

/// The parameters of W instances that share a structure, lane `l` those of instance `l`.
#[derive(Debug, Clone)]
pub struct LaneParams<const W: usize> {
    pub planets: usize,
    pub mech: Mechanics<Wide<W>>,
    pub dq: DqLaw<Wide<W>>,
    pub omega_s: Wide<W>,
    pub sp: LaneMeshLaw<W>,
    pub pr: LaneMeshLaw<W>,
    pub gamma_s: [Wide<W>; MAX_PLANETS],
    pub gamma_r: [Wide<W>; MAX_PLANETS],
    pub load_law: LaneLoadLaw<W>,
}

/// Lane `l` is `f(ps[l])`.
#[inline]
fn gather<const W: usize>(ps: &[&Params<f64>; W], f: impl Fn(&Params<f64>) -> f64) -> Wide<W> {
    Wide::from_fn(|l| f(ps[l]))
}

fn dq_law(p: &Params<f64>) -> Option<&DqLaw<f64>> {
    match &p.motor.law {
        MotorLaw::Dq(law) => Some(law),
        MotorLaw::Steady(_) => None,
    }
}

impl<const W: usize> LaneParams<W> {
    /// The instances `ps` in lanes, or `None` when one of them is not of the forms the lanes
    /// compute (a steady-state motor, the mean-stiffness variant) or their structures differ.
    pub fn new(ps: &[&Params<f64>; W]) -> Option<Self> {
        let p0 = ps[0];
        let structure = |p: &Params<f64>| {
            (
                p.planets,
                dq_law(p).is_some(),
                (
                    p.sp.pairs,
                    p.sp.mean_variant,
                    p.sp.relief > 0.0,
                    p.sp.backlash.is_some(),
                ),
                (
                    p.pr.pairs,
                    p.pr.mean_variant,
                    p.pr.relief > 0.0,
                    p.pr.backlash.is_some(),
                ),
                (p.load_law.beta == 0.0, p.load_law.pick == 0.0),
            )
        };
        let shared = structure(p0);
        if !shared.1 || p0.sp.mean_variant || p0.pr.mean_variant || ps.iter().any(|p| structure(p) != shared) {
            return None;
        }
        let m = |f: fn(&Mechanics<f64>) -> f64| gather(ps, |p| f(&p.mech));
        let d = |f: fn(&DqLaw<f64>) -> f64| gather(ps, |p| dq_law(p).map_or(0.0, f));
        let law = |f: fn(&Params<f64>) -> &MeshLaw<f64>| LaneMeshLaw {
            inv_eps: gather(ps, |p| f(p).inv_eps),
            k_hat: gather(ps, |p| f(p).k_hat),
            shape_a: gather(ps, |p| f(p).shape_a),
            relief: gather(ps, |p| f(p).relief),
            c_over_k: gather(ps, |p| f(p).c_over_k),
            b: gather(ps, |p| f(p).backlash.unwrap_or(0.0)),
            pairs: f(p0).pairs,
            has_relief: f(p0).relief > 0.0,
            has_backlash: f(p0).backlash.is_some(),
        };
        Some(LaneParams {
            planets: p0.planets,
            mech: Mechanics {
                i_mp: m(|x| x.i_mp),
                km: m(|x| x.km),
                ks: m(|x| x.ks),
                kp: m(|x| x.kp),
                rbs: m(|x| x.rbs),
                rbp: m(|x| x.rbp),
                rbr: m(|x| x.rbr),
                rc_cos: m(|x| x.rc_cos),
                j_mpe: m(|x| x.j_mpe),
                j_s: m(|x| x.j_s),
                j_p: m(|x| x.j_p),
                j_r: m(|x| x.j_r),
                j_carrier: m(|x| x.j_carrier),
                j_d: m(|x| x.j_d),
                k_mpe: m(|x| x.k_mpe),
                c_mpe: m(|x| x.c_mpe),
                k_pd: m(|x| x.k_pd),
                c_pd: m(|x| x.c_pd),
                k_ring: m(|x| x.k_ring),
                c_ring: m(|x| x.c_ring),
                zs_2pi: m(|x| x.zs_2pi),
                zp_2pi: m(|x| x.zp_2pi),
                zr_2pi: m(|x| x.zr_2pi),
                two_pi_zr: m(|x| x.two_pi_zr),
            },
            dq: DqLaw {
                u_sd: d(|x| x.u_sd),
                rs: d(|x| x.rs),
                rr: d(|x| x.rr),
                omega_e: d(|x| x.omega_e),
                p: d(|x| x.p),
                lr_d: d(|x| x.lr_d),
                lm_d: d(|x| x.lm_d),
                ls_d: d(|x| x.ls_d),
            },
            omega_s: gather(ps, |p| p.motor.omega_s),
            sp: law(|p| &p.sp),
            pr: law(|p| &p.pr),
            gamma_s: std::array::from_fn(|n| gather(ps, |p| p.gamma_s[n])),
            gamma_r: std::array::from_fn(|n| gather(ps, |p| p.gamma_r[n])),
            load_law: LaneLoadLaw {
                beta: gather(ps, |p| p.load_law.beta),
                omega_d0: gather(ps, |p| p.load_law.omega_d0),
                omega_floor: gather(ps, |p| p.load_law.omega_floor),
                pick: gather(ps, |p| p.load_law.pick),
                n_pick: gather(ps, |p| p.load_law.n_pick),
                speed_dependent: p0.load_law.beta != 0.0,
                has_pick: p0.load_law.pick != 0.0,
            },
        })
    }
}

/// The profile error records `(pt, a, b)` of the two teeth of one pair, lane by lane.
#[derive(Debug, Clone, Copy)]
pub struct PairTeeth<const W: usize> {
    pub gear1: [Wide<W>; 3],
    pub gear2: [Wide<W>; 3],
}

/// One mesh's held branch ([`super::mesh::MeshBranch`]) in lanes, with what the scalar code
/// derives from it: the pairs in the zone (a prefix, as the scalar loop stops at the first
/// pair outside), their relief ramps, held sides and teeth.
#[derive(Debug, Clone, Copy)]
pub struct HeldMesh<const W: usize> {
    /// `cycle − phi_int` as f64 at the phase of the state evaluated ([`HeldBranches::at_phase`]).
    pub cycle_offset: Wide<W>,
    pub zone: [Mask<W>; MAX_PAIRS],
    /// Relief ramp rising `ξ/ξr` (`Some(true)` in the scalar code), falling `(1 − ξ)/ξr`.
    pub rising: [Mask<W>; MAX_PAIRS],
    pub falling: [Mask<W>; MAX_PAIRS],
    /// Held side [`side::FRONT`], [`side::BACK`] (the sides that carry a force), and
    /// [`side::FRONT_CLAMPED`], [`side::BACK_CLAMPED`]; none of the four is [`side::FREE`].
    pub front: [Mask<W>; MAX_PAIRS],
    pub back: [Mask<W>; MAX_PAIRS],
    pub front_clamped: [Mask<W>; MAX_PAIRS],
    pub back_clamped: [Mask<W>; MAX_PAIRS],
    /// The segment `[lo, hi)` of the position's fraction.
    pub lo: Wide<W>,
    pub hi: Wide<W>,
    pub teeth: [PairTeeth<W>; MAX_PAIRS],
}

/// The branches of W instances held over a sub-step, in lanes.
#[derive(Debug, Clone, Copy)]
pub struct HeldBranches<const W: usize> {
    pub sp: [HeldMesh<W>; MAX_PLANETS],
    pub pr: [HeldMesh<W>; MAX_PLANETS],
    /// The load's speed floor is engaged.
    pub floor: Mask<W>,
    /// `phi_int mod zr` as f64, the drum angle's integer cycles (MODEL.md §5).
    pub drum_cycles: Wide<W>,
}

/// The teeth of mesh `ring`/`n` of `p` as `mesh_inputs` passes them: gear 1, gear 2.
fn mesh_teeth(p: &Params<f64>, ring: bool, n: usize) -> (&[ToothError<f64>], &[ToothError<f64>]) {
    if ring {
        (&p.teeth.planet_ring[n], &p.teeth.ring)
    } else {
        (&p.teeth.sun, &p.teeth.planet_sun[n])
    }
}

/// Sets lane `l` of `m` to `on`.
#[inline(always)]
fn set<const W: usize>(m: &mut Mask<W>, l: usize, on: bool) {
    m.0[l] = if on { !0 } else { 0 };
}

impl<const W: usize> HeldMesh<W> {
    /// No pair in the zone, every value 0.
    pub fn empty() -> Self {
        let none = [Mask([0; W]); MAX_PAIRS];
        let teeth = PairTeeth {
            gear1: [Wide::zero(); 3],
            gear2: [Wide::zero(); 3],
        };
        HeldMesh {
            cycle_offset: Wide::zero(),
            zone: none,
            rising: none,
            falling: none,
            front: none,
            back: none,
            front_clamped: none,
            back_clamped: none,
            lo: Wide::zero(),
            hi: Wide::zero(),
            teeth: [teeth; MAX_PAIRS],
        }
    }

    /// Lane `l` holds `branch` of a mesh of law `law` between gears with teeth `teeth`:
    /// `mesh::evaluate_on`'s pair shapes at the segment's midpoint (the pairs up to the first
    /// outside the zone), held sides and `pair_terms`' teeth.
    fn set_lane(
        &mut self,
        l: usize,
        law: &MeshLaw<f64>,
        branch: &MeshBranch<f64>,
        teeth: (&[ToothError<f64>], &[ToothError<f64>]),
    ) {
        self.lo.0[l] = branch.lo;
        self.hi.0[l] = branch.hi;
        let mid = 0.5 * (branch.lo + branch.hi);
        let mut inside = true;
        for j in 0..law.pairs {
            let (zone, ramp) = law.pair_shape(mid, j);
            inside &= zone;
            set(&mut self.zone[j], l, inside);
            set(&mut self.rising[j], l, inside && ramp == Some(true));
            set(&mut self.falling[j], l, inside && ramp == Some(false));
            set(&mut self.front[j], l, branch.sides[j] == side::FRONT);
            set(&mut self.back[j], l, branch.sides[j] == side::BACK);
            set(&mut self.front_clamped[j], l, branch.sides[j] == side::FRONT_CLAMPED);
            set(&mut self.back_clamped[j], l, branch.sides[j] == side::BACK_CLAMPED);
            let t1 = teeth.0[tooth_back(branch.teeth.0 as usize, j, teeth.0.len())];
            let t2 = teeth.1[tooth_back(branch.teeth.1 as usize, j, teeth.1.len())];
            let pair = &mut self.teeth[j];
            for (k, v) in [t1.pt, t1.a, t1.b].into_iter().enumerate() {
                pair.gear1[k].0[l] = v;
            }
            for (k, v) in [t2.pt, t2.a, t2.b].into_iter().enumerate() {
                pair.gear2[k].0[l] = v;
            }
        }
    }
}

impl<const W: usize> HeldBranches<W> {
    /// No branch held yet: every mesh [`HeldMesh::empty`].
    pub fn empty() -> Self {
        HeldBranches {
            sp: [HeldMesh::empty(); MAX_PLANETS],
            pr: [HeldMesh::empty(); MAX_PLANETS],
            floor: Mask([0; W]),
            drum_cycles: Wide::zero(),
        }
    }

    /// Lane `l` holds the branches `b` of instance `p` (then [`HeldBranches::at_phase`]).
    pub fn hold_lane(&mut self, l: usize, p: &Params<f64>, b: &Branches<f64>) {
        for n in 0..p.planets {
            self.sp[n].set_lane(l, &p.sp, &b.sp[n], mesh_teeth(p, false, n));
            self.pr[n].set_lane(l, &p.pr, &b.pr[n], mesh_teeth(p, true, n));
        }
        set(&mut self.floor, l, b.floor);
    }

    /// Sets what depends on the integer phase of the state to be evaluated (the scalar code
    /// forms `cycle − phi_int` and `phi_int mod zr` at each evaluation).
    pub fn at_phase(&mut self, ps: &[&Params<f64>; W], bs: &[&Branches<f64>; W], phi_int: &[i64; W]) {
        for n in 0..ps[0].planets {
            self.sp[n].cycle_offset = Wide::from_fn(|l| bs[l].sp[n].cycle.wrapping_sub(phi_int[l]) as f64);
            self.pr[n].cycle_offset = Wide::from_fn(|l| bs[l].pr[n].cycle.wrapping_sub(phi_int[l]) as f64);
        }
        self.drum_cycles = Wide::from_fn(|l| phi_int[l].rem_euclid(ps[l].load_law.zr) as f64);
    }
}

/// One pair of a mesh evaluated in lanes: its force (0 outside the zone), compression
/// `δj = δ − e` and the two contact forces `k·δj + c·δ̇`, `k·(δj + b) + c·δ̇` before the
/// held side picks one.
#[derive(Debug, Clone, Copy)]
pub struct LanePair<const W: usize> {
    pub force: Wide<W>,
    pub d: Wide<W>,
    pub front: Wide<W>,
    pub back: Wide<W>,
}

/// One mesh evaluated in lanes: its force, compression `δ`, the position's fraction `u −
/// cycle` (for the exit tests) and its pairs.
#[derive(Debug, Clone, Copy)]
pub struct LaneMesh<const W: usize> {
    pub force: Wide<W>,
    pub compression: Wide<W>,
    pub frac: Wide<W>,
    pub pairs: [LanePair<W>; MAX_PAIRS],
}

/// [`super::rhs::Eval`]'s numbers in lanes (the branches are the held ones; exits are found
/// lane by lane from the meshes by the scalar tests).
#[derive(Debug, Clone, Copy)]
pub struct LaneEval<const W: usize> {
    pub omega_m: Wide<W>,
    pub omega_d: Wide<W>,
    pub slip: Wide<W>,
    pub motor_torque: Wide<W>,
    pub sun_torque: Wide<W>,
    pub carrier_torque: Wide<W>,
    pub drum_load: Wide<W>,
    pub isd: Wide<W>,
    pub isq: Wide<W>,
    pub sp: [LaneMesh<W>; MAX_PLANETS],
    pub pr: [LaneMesh<W>; MAX_PLANETS],
    pub deriv: [Wide<W>; MAX_DIM],
}

/// `super::mesh::evaluate_on` held, in lanes (MODEL.md §2): pair j at `ξj = (frac + j)/ε`,
/// error `e1 + e2`, stiffness `k̂·(1 − a(2ξ − 1)²)` on its relief ramp, force on its held
/// side, summed over the pairs in the zone.
#[inline(always)]
fn mesh_held<const W: usize>(
    law: &LaneMeshLaw<W>,
    h: &HeldMesh<W>,
    small: Wide<W>,
    delta: Wide<W>,
    rate: Wide<W>,
    out: &mut LaneMesh<W>,
) {
    let zero = Wide::zero();
    let one = Wide::splat(1.0);
    let frac = small - h.cycle_offset;
    let mut force = zero;
    for j in 0..law.pairs {
        let xi = (frac + Wide::splat(j as f64)) * law.inv_eps;
        let (s, c) = sin_cos_turns(xi);
        let at = |t: &[Wide<W>; 3]| t[0] + t[1] * s + t[2] * c;
        let e = at(&h.teeth[j].gear1) + at(&h.teeth[j].gear2);
        let x = Wide::splat(2.0) * xi - one;
        let k = law.k_hat * (one - law.shape_a * x * x);
        let kp = if law.has_relief {
            let ramp = h.rising[j].select(xi / law.relief, (one - xi) / law.relief);
            h.rising[j].select(k * ramp, h.falling[j].select(k * ramp, k))
        } else {
            k
        };
        let dj = delta - e;
        let cp = kp * law.c_over_k;
        let front = kp * dj + cp * rate;
        let back = kp * (dj + law.b) + cp * rate;
        let pf = h.front[j].select(front, h.back[j].select(back, zero));
        out.pairs[j] = LanePair {
            force: h.zone[j].select(pf, zero),
            d: dj,
            front,
            back,
        };
        force = h.zone[j].select(force + pf, force);
    }
    out.force = force;
    out.compression = delta;
    out.frac = frac;
}

/// `super::rhs::evaluate` on the held branches `held` in lanes, at state `y` (whose integer
/// phase `held` was set to) with base load `base` = `M0·h(t)` of each lane's stage time,
/// written to `out` (its meshes past the planets are not touched). Written in place: the
/// evaluation of 8 lanes is about 12 kB, which a return by value would copy.
#[inline(always)]
pub fn evaluate_held<const W: usize>(
    p: &LaneParams<W>,
    y: &[Wide<W>; MAX_DIM],
    base: Wide<W>,
    held: &HeldBranches<W>,
    out: &mut LaneEval<W>,
) {
    let m = &p.mech;
    let lay = Layout { planets: p.planets };
    let q = |j: usize| y[lay.q(j)];
    let qd = |j: usize| y[lay.qdot(j)];
    let omega_c = y[OMEGA_C];
    let zero = Wide::zero();

    // Shafts (MODEL.md §4, §6).
    let (sun_torque, carrier_torque) = shaft_torques(m, lay, y);

    // Motor (MODEL.md §1b).
    let (omega_m, slip) = motor_speed(m, lay, y, p.omega_s);
    let deriv = &mut out.deriv;
    *deriv = [zero; MAX_DIM];
    let psi = [y[lay.flux(0)], y[lay.flux(1)], y[lay.flux(2)], y[lay.flux(3)]];
    let (dpsi, motor_torque) = p.dq.derivatives(&psi, omega_m);
    for (k, v) in dpsi.iter().enumerate() {
        deriv[lay.flux(k)] = *v;
    }
    let (isd, isq) = stator_currents(&p.dq, &psi);

    // Meshes (MODEL.md §2, §3, §6), as `mesh_inputs` forms them.
    let (mut sum_e, mut sum_i) = (zero, zero);
    let mut planet_torque = [zero; MAX_PLANETS];
    for n in 0..p.planets {
        let (qp, qdp) = (y[lay.q(QP + n)], y[lay.qdot(QP + n)]);
        let (e, i) = (&mut out.sp[n], &mut out.pr[n]);
        mesh_held(
            &p.sp,
            &held.sp[n],
            y[PHI] + m.zs_2pi * q(QS) + p.gamma_s[n],
            m.rbs * q(QS) + m.rbp * qp,
            m.rbs * qd(QS) + m.rbp * qdp,
            e,
        );
        mesh_held(
            &p.pr,
            &held.pr[n],
            y[PHI] - m.zp_2pi * qp + p.gamma_r[n],
            m.rbr * q(QR) - m.rbp * qp,
            m.rbr * qd(QR) - m.rbp * qdp,
            i,
        );
        sum_e = sum_e + e.force;
        sum_i = sum_i + i.force;
        planet_torque[n] = m.rbp * (i.force - e.force);
    }

    // Drum load (MODEL.md §5), `rhs::drum_load` on a held floor.
    let l = &p.load_law;
    let speed_factor = if l.speed_dependent {
        let speed = held.floor.select(l.omega_floor, omega_c + qd(QD));
        let ratio = l.omega_d0 / speed;
        Wide::from_fn(|k| libm::pow(ratio.0[k], l.beta.0[k]))
    } else {
        Wide::splat(1.0)
    };
    let ripple = if l.has_pick {
        let theta_d = m.two_pi_zr * (held.drum_cycles + y[PHI]) + q(QD);
        l.pick * sin_cos_turns(l.n_pick * theta_d * Wide::splat(INV_TWO_PI)).0
    } else {
        zero
    };
    let drum_load = base * speed_factor + ripple;

    // Absolute torques and accelerations (MODEL.md §3, §4), then q̈ = α − K·αc (§6).
    let torques = Torques {
        motor: motor_torque,
        sun: sun_torque,
        carrier: carrier_torque,
        drum_load,
        sum_e,
        sum_i,
        planet: planet_torque,
    };
    write_accelerations(m, lay, y, &torques, deriv);

    out.omega_m = omega_m;
    out.omega_d = omega_c + qd(QD);
    out.slip = slip;
    out.motor_torque = motor_torque;
    out.sun_torque = sun_torque;
    out.carrier_torque = carrier_torque;
    out.drum_load = drum_load;
    out.isd = isd;
    out.isq = isq;
}

impl<const W: usize> LaneEval<W> {
    /// Zeros in every lane.
    pub fn zero() -> Self {
        let zero = Wide::zero();
        let pair = LanePair {
            force: zero,
            d: zero,
            front: zero,
            back: zero,
        };
        let mesh = LaneMesh {
            force: zero,
            compression: zero,
            frac: zero,
            pairs: [pair; MAX_PAIRS],
        };
        LaneEval {
            omega_m: zero,
            omega_d: zero,
            slip: zero,
            motor_torque: zero,
            sun_torque: zero,
            carrier_torque: zero,
            drum_load: zero,
            isd: zero,
            isq: zero,
            sp: [mesh; MAX_PLANETS],
            pr: [mesh; MAX_PLANETS],
            deriv: [zero; MAX_DIM],
        }
    }
}

/// `mesh::evaluate_on`'s exit tests of a held branch, in lanes: set where mesh `m` has left
/// `h`, its position's fraction past `[lo, hi)` or a pair in the zone through the contact or
/// clamp test of its held side (`mesh::side_exits`, whose tests these are, side by side).
#[inline(always)]
pub fn leaves_branch<const W: usize>(law: &LaneMeshLaw<W>, h: &HeldMesh<W>, m: &LaneMesh<W>) -> Mask<W> {
    let zero = Wide::zero();
    let backlash = Mask::from_fn(|_| law.has_backlash);
    let mut left = m.frac.ge(h.hi) | m.frac.lt(h.lo);
    for j in 0..law.pairs {
        let q = &m.pairs[j];
        let db = q.d + law.b;
        let (front_contact, back_contact) = (q.d.le(zero), db.ge(zero));
        let free = !(h.front[j] | h.front_clamped[j] | h.back[j] | h.back_clamped[j]);
        let pair = (h.front[j] & (front_contact | q.front.le(zero)))
            | (h.front_clamped[j] & (front_contact | q.front.gt(zero)))
            | (h.back[j] & (back_contact | q.back.ge(zero)))
            | (h.back_clamped[j] & (back_contact | q.back.lt(zero)))
            | (free & (q.d.gt(zero) | (backlash & db.lt(zero))));
        left = left | (h.zone[j] & pair);
    }
    left
}
