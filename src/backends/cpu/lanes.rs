//! Instances in vector lanes (issue 12 items 1 and 2): W cases stepped in lockstep, the
//! common step of each computed for all W at once, everything else in the scalar code.
//!
//! Vector form of [`super::step`]'s common path. A step of the seam study is, 99.6–99.9 %
//! of the time, one held sub-step over the whole step that leaves no branch and meets no
//! pulse corner (benches/RESULTS-cpu.md, 2026-12-22). `common_step` computes that step for
//! every lane: the three inner RK4 stages and the end evaluation by
//! [`crate::model::rhs_lanes::evaluate_held`], the renormalised end state lane by lane. A lane
//! whose step was not the common one (a pulse corner within the step, a held branch left at
//! its end, a pulse piece that changes at the grid point, a non-finite value) discards it and
//! takes the scalar step ([`super::step::advance`]); so does every lane where the instances
//! cannot share a vector ([`LaneParams::new`]). Lanes whose case has ended stay in the vector
//! on their last state, and their results are not read.
//!
//! # Same bits for any width
//! The lane forms compute each instance's IEEE operations in the scalar order
//! ([`crate::model::lanes`]), and a lane takes a result only where the scalar step would have
//! taken the same path, so every case's output has the bits of [`super::run::integrate_series`]
//! for any width and any grouping of the cases (`tests/lanes.rs`). The instruction set is
//! picked at run time ([`Isa`]); it changes the speed, never the bits.

use super::run::{integrate_series, Run, Stop};
use super::step::renormalised;
use crate::integration::{SeriesCase, SeriesOutput};
use crate::model::branches::{Branches, Exits};
use crate::model::lanes::{Mask, Wide};
use crate::model::load::StageTime;
use crate::model::mesh::MeshState;
use crate::model::params::Params;
use crate::model::planetary::MAX_PLANETS;
use crate::model::rhs::Eval;
use crate::model::rhs_lanes::{evaluate_held, leaves_branch, HeldBranches, HeldMesh, LaneEval, LaneMesh, LaneParams};
use crate::model::state::{Layout, State, MAX_DIM, PHI};

/// Lane widths the backend computes in: 1 is the scalar code alone.
pub const WIDTHS: [usize; 4] = [1, 2, 4, 8];

/// The vector instruction set the lane code is compiled for, chosen at run time from what
/// the CPU reports: the same bits in each, only the speed differs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// x86-64 AVX-512F (8 f64 per register).
    Avx512,
    /// x86-64 AVX2 (4 f64 per register).
    Avx2,
    /// The target's baseline: SSE2 on x86-64, NEON on aarch64 (2 f64 per register).
    Baseline,
}

impl Isa {
    /// The widest the CPU has.
    pub fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Isa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
        Isa::Baseline
    }

    pub fn name(self) -> &'static str {
        match self {
            Isa::Avx512 => "avx512f",
            Isa::Avx2 => "avx2",
            Isa::Baseline => "baseline",
        }
    }

    /// f64 values per vector register.
    pub fn register_lanes(self) -> usize {
        match self {
            Isa::Avx512 => 8,
            Isa::Avx2 => 4,
            Isa::Baseline => 2,
        }
    }

    /// [`common_step`] compiled for this instruction set.
    fn common_step<const W: usize>(self, s: &Slots<'_, W>, n: i64, out: &mut CommonStep<W>) {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: `Isa::detect` returned these only where the CPU reports the feature.
            match self {
                Isa::Avx512 => return unsafe { common_step_avx512(s, n, out) },
                Isa::Avx2 => return unsafe { common_step_avx2(s, n, out) },
                Isa::Baseline => {}
            }
        }
        common_step(s, n, out)
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn common_step_avx512<const W: usize>(s: &Slots<'_, W>, n: i64, out: &mut CommonStep<W>) {
    common_step(s, n, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn common_step_avx2<const W: usize>(s: &Slots<'_, W>, n: i64, out: &mut CommonStep<W>) {
    common_step(s, n, out)
}

/// The lane width `DRUMDRIVE_CPU_LANES` asks for: `None` where it is unset, an error naming
/// the value and the allowed ones where it is not one of [`WIDTHS`]. The backend refuses to
/// start on the error (`backends::select`), so a mistyped width is never silently replaced.
pub fn width_from_env() -> Result<Option<usize>, String> {
    let Ok(value) = std::env::var("DRUMDRIVE_CPU_LANES") else {
        return Ok(None);
    };
    match value.trim().parse::<usize>() {
        Ok(w) if WIDTHS.contains(&w) => Ok(Some(w)),
        _ => {
            let isa = Isa::detect();
            Err(format!(
                "DRUMDRIVE_CPU_LANES = {value:?} is not a lane width; allowed: 1, 2, 4 or 8 \
                 (1 is the scalar code alone), or unset for this CPU's {} ({})",
                isa.register_lanes(),
                isa.name()
            ))
        }
    }
}

/// The lane width `drumdrive` uses: [`width_from_env`] where it names one, else
/// [`Isa::register_lanes`] of the CPU.
pub fn default_width() -> usize {
    width_from_env()
        .ok()
        .flatten()
        .unwrap_or_else(|| Isa::detect().register_lanes())
}

/// How the steps of groups in lanes were taken: by the lanes' common step, or by the scalar
/// code (a lane that left the common path). Cases integrated by the scalar code alone (width
/// 1, or a group whose instances cannot share a vector) count in neither.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LaneSteps {
    pub common: u64,
    pub scalar: u64,
}

/// Integrates `cases` (no progress reports) `width` at a time in lanes; each output has the
/// bits of [`integrate_series`] of its case. `width` is one of [`WIDTHS`].
pub fn integrate_cases(cases: &[SeriesCase], width: usize) -> (Vec<SeriesOutput>, LaneSteps) {
    let isa = Isa::detect();
    let mut steps = LaneSteps::default();
    let mut outputs = Vec::with_capacity(cases.len());
    for chunk in cases.chunks(width.max(1)) {
        let group = match width {
            2 => integrate_group::<2>(chunk, isa, &mut steps),
            4 => integrate_group::<4>(chunk, isa, &mut steps),
            8 => integrate_group::<8>(chunk, isa, &mut steps),
            _ => scalar_group(chunk),
        };
        outputs.extend(group);
    }
    (outputs, steps)
}

/// Each of `cases` by [`integrate_series`].
fn scalar_group(cases: &[SeriesCase]) -> Vec<SeriesOutput> {
    cases.iter().map(|c| integrate_series::<f64>(c, &mut |_| {})).collect()
}

/// What stays fixed over a group: the instances of the W slots (a group of fewer cases
/// repeats its last one) and their parameters in lanes.
struct Slots<'a, const W: usize> {
    params: [&'a Params<f64>; W],
    lanes: &'a LaneParams<W>,
    /// The current state and evaluation (the step's first stage) of each slot's case.
    states: [&'a State<f64>; W],
    k1: [&'a Eval<f64>; W],
    /// The slots whose first stage is on other branches than the last step held (a step
    /// that took the common path ends on the branches it held, so only a scalar step
    /// changes them).
    rehold: [bool; W],
}

/// One common step of every slot: the end vectors relative to the start phase, the end
/// states and the end evaluation in lanes, with the branches it was held on.
struct CommonStep<const W: usize> {
    y1: [[f64; MAX_DIM]; W],
    ends: [State<f64>; W],
    eval: LaneEval<W>,
    held: HeldBranches<W>,
    /// Scratch: the evaluation of an inner stage.
    stage: LaneEval<W>,
    /// The slots whose end has left a held mesh branch.
    left: Mask<W>,
    /// The slots whose end vector and derivative are finite.
    finite: Mask<W>,
}

/// `y + h·k` on the first `dim` components (`step::axpy` in lanes).
#[inline(always)]
fn axpy<const W: usize>(y: &[Wide<W>; MAX_DIM], h: Wide<W>, k: &[Wide<W>; MAX_DIM], dim: usize) -> [Wide<W>; MAX_DIM] {
    let mut out = *y;
    for i in 0..dim {
        out[i] = y[i] + h * k[i];
    }
    out
}

/// `step::rk4_sub` over the whole step `n` (c = 0 … 1, load pieces held at ½) followed by the
/// end evaluation `step::advance` makes on the renormalised state, for every slot, on the
/// branches of each slot's first stage.
#[inline(always)]
fn common_step<const W: usize>(s: &Slots<'_, W>, n: i64, out: &mut CommonStep<W>) {
    let ps = &s.params;
    let dim = Layout {
        planets: s.lanes.planets,
    }
    .dim();
    let branches: [&Branches<f64>; W] = std::array::from_fn(|l| &s.k1[l].branches);
    for l in (0..W).filter(|&l| s.rehold[l]) {
        out.held.hold_lane(l, ps[l], branches[l]);
    }
    out.held.at_phase(ps, &branches, &s.states.map(|x| x.phi_int));
    let y: [Wide<W>; MAX_DIM] = std::array::from_fn(|i| Wide::from_fn(|l| s.states[l].y[i]));
    let k1: [Wide<W>; MAX_DIM] = std::array::from_fn(|i| Wide::from_fn(|l| s.k1[l].deriv[i]));
    // `step::rk4_sub`'s `(c1 − c0)·dt` with c0 = 0, c1 = 1: `dt` exactly.
    let h = Wide::from_fn(|l| ps[l].dt);
    let half = Wide::splat(0.5) * h;
    let base = |t: StageTime| Wide::from_fn(|l| ps[l].load.m0 * ps[l].load.hardness(t));
    let (mid, end) = (StageTime::new(n, 0.5, 0.5), StageTime::new(n, 1.0, 0.5));
    let (base_mid, base_end) = (base(mid), base(end));
    let stages = [(half, base_mid), (half, base_mid), (h, base_end)];
    let mut k = [[Wide::zero(); MAX_DIM]; 3];
    for (i, (step, base)) in stages.into_iter().enumerate() {
        let from = if i == 0 { &k1 } else { &k[i - 1] };
        evaluate_held(s.lanes, &axpy(&y, step, from, dim), base, &out.held, &mut out.stage);
        k[i] = out.stage.deriv;
    }
    let [k2, k3, k4] = &k;
    let sixth = h / Wide::splat(6.0);
    let two = Wide::splat(2.0);
    let increment = |i: usize| sixth * (k1[i] + two * (k2[i] + k3[i]) + k4[i]);
    let mut y_end = y;
    for (i, v) in y_end.iter_mut().enumerate().take(dim) {
        *v = *v + increment(i);
    }
    let phase = increment(PHI);
    let finite = |v: &[Wide<W>; MAX_DIM]| v[..dim].iter().fold(Mask([!0; W]), |m, x| m & x.finite());
    out.finite = finite(&y_end);
    for l in 0..W {
        out.y1[l] = std::array::from_fn(|i| y_end[i].0[l]);
        out.ends[l] = renormalised(s.states[l], &out.y1[l], phase.0[l]);
    }
    out.held.at_phase(ps, &branches, &out.ends.map(|x| x.phi_int));
    let y_end: [Wide<W>; MAX_DIM] = std::array::from_fn(|i| Wide::from_fn(|l| out.ends[l].y[i]));
    evaluate_held(s.lanes, &y_end, base_end, &out.held, &mut out.eval);
    out.finite = out.finite & finite(&out.eval.deriv);
    let (e, h) = (&out.eval, &out.held);
    out.left = Mask([0; W]);
    for n in 0..s.lanes.planets {
        out.left =
            out.left | leaves_branch(&s.lanes.sp, &h.sp[n], &e.sp[n]) | leaves_branch(&s.lanes.pr, &h.pr[n], &e.pr[n]);
    }
}

/// Whether lane `l` of `step` is the step the scalar code takes from the same state: the
/// whole step is one sub-step (no pulse corner in it), its first stage met no table, its end
/// leaves no held branch and is finite, and no pulse changes its piece at the grid point
/// (where `step::advance` evaluates the next first stage anew).
fn is_common<const W: usize>(p: &Params<f64>, k1: &Eval<f64>, n: i64, step: &CommonStep<W>, l: usize) -> bool {
    p.load.next_corner(n, 0.0) == 1.0
        && k1.outside_table.is_none()
        && p.load.same_pieces_across(n, 0.5, 0.5 * p.load.next_corner(n + 1, 0.0))
        && step.finite.lane(l)
        && !leaves_a_branch(p, &k1.branches, step, l)
}

/// Whether lane `l`'s end evaluation has left a held branch: a mesh's ([`leaves_branch`],
/// found in lanes by [`common_step`]) or `rhs::drum_load`'s floor.
fn leaves_a_branch<const W: usize>(p: &Params<f64>, b: &Branches<f64>, step: &CommonStep<W>, l: usize) -> bool {
    let floor_left = p.load_law.beta != 0.0 && b.floor != (step.eval.omega_d.0[l] < p.load_law.omega_floor);
    floor_left || step.left.lane(l)
}

/// Lane `l` of a mesh evaluated in lanes, as `mesh::evaluate_on` returns it held.
fn mesh_state<const W: usize>(m: &LaneMesh<W>, h: &HeldMesh<W>, cycle: i64, pairs: usize, l: usize) -> MeshState<f64> {
    let bits = |f: &dyn Fn(usize) -> bool| (0..pairs).filter(|&j| f(j)).fold(0u8, |a, j| a | 1 << j);
    MeshState {
        force: m.force.0[l],
        compression: m.compression.0[l],
        pair_force: std::array::from_fn(|j| m.pairs[j].force.0[l]),
        cycle,
        in_zone: bits(&|j| h.zone[j].lane(l)),
        contact: bits(&|j| h.zone[j].lane(l) && m.pairs[j].d.0[l] > 0.0),
    }
}

/// Writes lane `l` of the end evaluation as `rhs::evaluate` returns it on the held branches
/// `k1.branches` (no exits, no table excursion).
fn write_eval<const W: usize>(out: &mut Eval<f64>, p: &Params<f64>, k1: &Eval<f64>, step: &CommonStep<W>, l: usize) {
    let (e, held) = (&step.eval, &step.held);
    let b = &k1.branches;
    out.omega_m = e.omega_m.0[l];
    out.omega_d = e.omega_d.0[l];
    out.slip = e.slip.0[l];
    out.motor_torque = e.motor_torque.0[l];
    out.sun_torque = e.sun_torque.0[l];
    out.carrier_torque = e.carrier_torque.0[l];
    out.drum_load = e.drum_load.0[l];
    out.isd = e.isd.0[l];
    out.isq = e.isq.0[l];
    for n in 0..MAX_PLANETS {
        (out.sp[n], out.pr[n]) = if n < p.planets {
            (
                mesh_state(&e.sp[n], &held.sp[n], b.sp[n].cycle, p.sp.pairs, l),
                mesh_state(&e.pr[n], &held.pr[n], b.pr[n].cycle, p.pr.pairs, l),
            )
        } else {
            (MeshState::default(), MeshState::default())
        };
    }
    out.outside_table = None;
    out.deriv = std::array::from_fn(|i| e.deriv[i].0[l]);
    out.branches = *b;
    out.exits = Exits::default();
}

/// Integrates up to W cases in lockstep (see the module docs); the scalar code alone where
/// they cannot share a vector or differ in length.
fn integrate_group<const W: usize>(cases: &[SeriesCase], isa: Isa, taken: &mut LaneSteps) -> Vec<SeriesOutput> {
    let len = cases.len();
    let slot = |l: usize| l.min(len - 1);
    let params: [&Params<f64>; W] = std::array::from_fn(|l| &cases[slot(l)].params);
    let steps = cases[0].steps;
    let lanes = LaneParams::new(&params).filter(|_| cases.iter().all(|c| c.steps == steps));
    let Some(lanes) = lanes else {
        return scalar_group(cases);
    };
    let mut runs: Vec<Run<f64>> = cases.iter().map(|c| Run::new(c, &c.params)).collect();
    let mut outputs: Vec<Option<SeriesOutput>> = (0..len).map(|_| None).collect();
    let mut rehold = [true; W];
    let mut step = CommonStep {
        y1: [[0.0; MAX_DIM]; W],
        ends: [State::zero(); W],
        eval: LaneEval::zero(),
        stage: LaneEval::zero(),
        held: HeldBranches::empty(),
        left: Mask([0; W]),
        finite: Mask([0; W]),
    };
    for k in 0..=steps {
        if k > 0 {
            let n = k as i64 - 1;
            let slots = Slots {
                params,
                lanes: &lanes,
                states: std::array::from_fn(|l| runs[slot(l)].it.state()),
                k1: std::array::from_fn(|l| runs[slot(l)].it.eval()),
                rehold: std::array::from_fn(|l| rehold[slot(l)]),
            };
            isa.common_step(&slots, n, &mut step);
        }
        for (l, run) in runs.iter_mut().enumerate() {
            if outputs[l].is_some() {
                continue;
            }
            let stepped = if k == 0 {
                Ok(())
            } else if is_common(&cases[l].params, run.it.eval(), k as i64 - 1, &step, l) {
                rehold[l] = false;
                taken.common += 1;
                let (k1, next) = run.it.current_and_next();
                write_eval(next, &cases[l].params, k1, &step, l);
                run.accept(&step.y1[l], step.ends[l])
            } else {
                rehold[l] = true;
                taken.scalar += 1;
                run.step()
            };
            if let Err(stop) = stepped.and_then(|()| run.record(k)) {
                outputs[l] = Some(run.end(stop));
            }
        }
        if outputs.iter().all(Option::is_some) {
            break;
        }
    }
    runs.iter_mut()
        .zip(outputs)
        .map(|(run, out)| out.unwrap_or_else(|| run.end(Stop::COMPLETED)))
        .collect()
}
