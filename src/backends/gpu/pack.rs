//! Packing an instance for the GPU: its `Params<f64>` rounded to the shader precision, its
//! tooth tables and pulses, its initial state in the GPU layout, and reading its statistics
//! back into a [`StatRecord`].

use super::budget::{corners_per_step, hardness_passes, LoopBounds};
use super::error::GpuError;
use super::layout::*;
use crate::model::load::GridTime;
use crate::model::mesh::MeshLaw as CpuMeshLaw;
use crate::model::motor::{Motor, MotorLaw as CpuMotorLaw, SteadyLaw};
use crate::model::params::Params;
use crate::model::planetary::MAX_PLANETS;
use crate::model::state::{Layout, State, OMEGA_C, PHI};
use crate::stats::window::{Derived, Extreme as CpuExtreme, StatRecord, Steady};

/// One instance packed for the GPU, with what its loops are bounded by.
pub struct Packed<R: GpuReal> {
    pub params: InstanceParams<R>,
    pub teeth: Vec<ToothError<R>>,
    pub pulses: Vec<Pulse<R>>,
    pub state: InstanceState<R>,
    pub bounds: LoopBounds,
}

/// Packs instance `p` starting from `initial`, its tooth tables placed at `teeth_base` and
/// its pulses at `pulse_first` of the chunk's buffers.
pub fn pack<R: GpuReal>(
    p: &Params<f64>,
    initial: &State<f64>,
    max_compression: f64,
    teeth_base: usize,
    pulse_first: usize,
) -> Result<Packed<R>, GpuError> {
    let teeth = tooth_tables(p);
    let (pulses, corners) = pulse_list(p)?;
    let c = R::of;
    let ph = &p.phasing;
    let mut sun_offset = [0; MAX_PLANETS];
    let mut ring_offset = [0; MAX_PLANETS];
    for (n, phasing) in ph.iter().enumerate() {
        sun_offset[n] = to_i32(phasing.sun_offset, "a sun tooth offset")?;
        ring_offset[n] = to_i32(phasing.ring_offset, "a ring tooth offset")?;
    }
    let g = &p.design.planetary;
    let params = InstanceParams {
        mech: mechanics(p),
        motor: motor_law(&p.motor)?,
        sp: mesh_law(&p.sp),
        pr: mesh_law(&p.pr),
        load: LoadLaw {
            m0: c(p.load_law.m0),
            beta: c(p.load_law.beta),
            omega_d0: c(p.load_law.omega_d0),
            omega_floor: c(p.load_law.omega_floor),
            pick: c(p.load_law.pick),
            n_pick: c(p.load_law.n_pick),
            zr: to_i32(p.load_law.zr, "zr")?,
            pulse_first: to_u32(pulse_first, "the pulse buffer")?,
            pulse_count: to_u32(pulses.len(), "the pulse count")?,
            pad: 0,
        },
        reference: reference(p),
        gamma_s: p.gamma_s.map(c),
        gamma_r: p.gamma_r.map(c),
        max_compression: c(max_compression),
        dt: c(p.dt),
        sun_offset,
        ring_offset,
        planet_ring_offset: to_i32(
            ph.first().map_or(0, |x| x.planet_ring_offset),
            "the planet tooth offset",
        )?,
        planets: p.planets as u32,
        zs: g.zs,
        zp: g.zp,
        zr: g.zr,
        teeth_base: to_u32(teeth_base, "the tooth buffer")?,
    };
    let bounds = LoopBounds {
        planets: p.planets as u64,
        pairs_sp: p.sp.pairs as u64,
        pairs_pr: p.pr.pairs as u64,
        pulses: pulses.len() as u64,
        hardness: hardness_passes(&corners),
        corners: corners_per_step(&p.load.pulses),
        fatigue_levels: 0,
    };
    Ok(Packed {
        params,
        teeth,
        pulses,
        state: initial_state(initial, p.planets)?,
        bounds,
    })
}

fn to_i32<T: TryInto<i32> + Copy + std::fmt::Display>(v: T, what: &str) -> Result<i32, GpuError> {
    v.try_into().map_err(|_| GpuError::OutOfRange(format!("{what} ({v})")))
}

fn to_u32<T: TryInto<u32> + Copy + std::fmt::Display>(v: T, what: &str) -> Result<u32, GpuError> {
    v.try_into().map_err(|_| GpuError::OutOfRange(format!("{what} ({v})")))
}

fn mechanics<R: GpuReal>(p: &Params<f64>) -> Mechanics<R> {
    let m = &p.mech;
    let c = R::of;
    Mechanics {
        i_mp: c(m.i_mp),
        km: c(m.km),
        ks: c(m.ks),
        kp: c(m.kp),
        rbs: c(m.rbs),
        rbp: c(m.rbp),
        rbr: c(m.rbr),
        rc_cos: c(m.rc_cos),
        j_mpe: c(m.j_mpe),
        j_s: c(m.j_s),
        j_p: c(m.j_p),
        j_r: c(m.j_r),
        j_carrier: c(m.j_carrier),
        j_d: c(m.j_d),
        k_mpe: c(m.k_mpe),
        c_mpe: c(m.c_mpe),
        k_pd: c(m.k_pd),
        c_pd: c(m.c_pd),
        k_ring: c(m.k_ring),
        c_ring: c(m.c_ring),
        zs_2pi: c(m.zs_2pi),
        zp_2pi: c(m.zp_2pi),
        zr_2pi: c(m.zr_2pi),
        two_pi_zr: c(m.two_pi_zr),
    }
}

/// The motor law with the circuit's constants; table motors are not supported.
fn motor_law<R: GpuReal>(motor: &Motor<f64>) -> Result<MotorLaw<R>, GpuError> {
    let c = R::of;
    let ct = &motor.circuit;
    let mut law = MotorLaw {
        omega_s: c(motor.omega_s),
        sk_stall: c(motor.sk),
        rr: c(ct.rr),
        rs: c(ct.rs),
        u: c(ct.u),
        xls: c(ct.xls),
        xlr: c(ct.xlr),
        xm: c(ct.xm),
        has_currents: motor.has_currents as u32,
        ..MotorLaw::default()
    };
    match &motor.law {
        CpuMotorLaw::Steady(SteadyLaw::Circuit { c: k, rth, rr, x }) => {
            law.kind = MOTOR_CIRCUIT;
            (law.c, law.rth, law.rr, law.x) = (c(*k), c(*rth), c(*rr), c(*x));
        }
        CpuMotorLaw::Steady(SteadyLaw::Kloss { mk, sk }) => {
            law.kind = MOTOR_KLOSS;
            (law.mk, law.sk) = (c(*mk), c(*sk));
        }
        CpuMotorLaw::Steady(SteadyLaw::Table { .. }) => return Err(GpuError::UnsupportedMotor("table")),
        CpuMotorLaw::Dq(d) => {
            law.kind = MOTOR_DQ;
            (law.u_sd, law.rs, law.rr, law.omega_e, law.p) = (c(d.u_sd), c(d.rs), c(d.rr), c(d.omega_e), c(d.p));
            (law.lr_d, law.lm_d, law.ls_d) = (c(d.lr_d), c(d.lm_d), c(d.ls_d));
        }
    }
    Ok(law)
}

fn mesh_law<R: GpuReal>(m: &CpuMeshLaw<f64>) -> MeshLaw<R> {
    let c = R::of;
    MeshLaw {
        inv_eps: c(m.inv_eps),
        k_hat: c(m.k_hat),
        k_mean: c(m.k_mean),
        shape_a: c(m.shape_a),
        relief: c(m.relief),
        c_mesh: c(m.c_mesh),
        c_over_k: c(m.c_over_k),
        backlash: c(m.backlash.unwrap_or(0.0)),
        pairs: m.pairs as u32,
        has_backlash: m.backlash.is_some() as u32,
        mean_variant: m.mean_variant as u32,
        pad: 0,
    }
}

/// The loaded steady state of the characteristic in use (the synchronous speed without one):
/// speeds, base torques at motor and sun, the static mesh force, and the circuit's current
/// for motors with currents (MODEL.md §1a, §6, §7).
fn reference<R: GpuReal>(p: &Params<f64>) -> StatReference<R> {
    let c = R::of;
    let omega_m = p.steady_motor_speed.unwrap_or(p.motor.omega_s);
    let (isd, isq) = if p.motor.has_currents {
        p.motor.circuit.stator_current_dq(p.motor.circuit.slip(omega_m))
    } else {
        (0.0, 0.0)
    };
    StatReference {
        motor_speed: c(omega_m),
        drum_speed: c(omega_m / p.ratios.km),
        motor_torque: c(p.load.m0 / p.ratios.km),
        sun_torque: c(p.load.m0 / p.ratios.ks),
        force: c(p.static_mesh_force()),
        current_amp: c(libm::hypot(isd, isq)),
        isd: c(isd),
        pad: R::zero(),
    }
}

/// The tooth tables in the order `InstanceParams::teeth_base` documents.
fn tooth_tables<R: GpuReal>(p: &Params<f64>) -> Vec<ToothError<R>> {
    let t = &p.teeth;
    let tables = [&t.sun, &t.ring].into_iter().chain(&t.planet_sun).chain(&t.planet_ring);
    tables
        .flatten()
        .map(|e| ToothError {
            pt: R::of(e.pt),
            a: R::of(e.a),
            b: R::of(e.b),
        })
        .collect()
}

/// A corner's fraction of a step rounded to `R`, kept strictly above ½ and below 1 when it is,
/// so that it orders against the stage fractions 0 and ½ as in f64.
fn grid_fraction<R: GpuReal>(frac: f64) -> R {
    let r = R::of(frac);
    let ulp = R::epsilon() / R::of(2.0);
    if frac > 0.5 && r.f64() <= 0.5 {
        R::of(0.5) + ulp
    } else if frac < 1.0 && r.f64() >= 1.0 {
        R::one() - ulp
    } else {
        r
    }
}

/// The packed pulses and their corners' steps (start, end).
type PulseList<R> = (Vec<Pulse<R>>, Vec<(i64, i64)>);

/// The pulses sorted by start, and their (start, end) steps.
fn pulse_list<R: GpuReal>(p: &Params<f64>) -> Result<PulseList<R>, GpuError> {
    let mut sorted = p.load.pulses.clone();
    sorted.sort_by(|a, b| {
        (a.start.step, a.start.frac)
            .partial_cmp(&(b.start.step, b.start.frac))
            .expect("finite")
    });
    let step = |g: GridTime| to_i32(g.step, "a pulse corner step");
    let pulses = sorted
        .iter()
        .map(|q| {
            Ok(Pulse {
                start_frac: grid_fraction(q.start.frac),
                end_frac: grid_fraction(q.end.frac),
                tau_steps: R::of(q.tau_steps),
                amplitude: R::of(q.amplitude),
                start_step: step(q.start)?,
                end_step: step(q.end)?,
            })
        })
        .collect::<Result<Vec<_>, GpuError>>()?;
    let corners = sorted.iter().map(|q| (q.start.step, q.end.step)).collect();
    Ok((pulses, corners))
}

/// The CPU state (layout of N planets) in the GPU layout of `MAX_PLANETS` planets, rounded.
fn initial_state<R: GpuReal>(s: &State<f64>, planets: usize) -> Result<InstanceState<R>, GpuError> {
    let cpu = Layout { planets };
    let gpu = Layout { planets: MAX_PLANETS };
    let mut flat = [R::zero(); 32];
    flat[PHI] = R::of(s.y[PHI]);
    flat[OMEGA_C] = R::of(s.y[OMEGA_C]);
    for j in 0..cpu.nq() {
        flat[gpu.q(j)] = R::of(s.y[cpu.q(j)]);
        flat[gpu.qdot(j)] = R::of(s.y[cpu.qdot(j)]);
    }
    for k in 0..4 {
        flat[gpu.flux(k)] = R::of(s.y[cpu.flux(k)]);
    }
    let mut y = [[R::zero(); 4]; 8];
    for (i, v) in flat.iter().enumerate() {
        y[i / 4][i % 4] = *v;
    }
    Ok(InstanceState {
        y,
        phase: Phase {
            cycles: to_i32(s.phi_int, "the phase's cycle count")?,
            hi: (s.phi_frac >> 32) as u32,
            lo: s.phi_frac as u32,
        },
        ..InstanceState::default()
    })
}

/// An empty accumulator: no value yet anywhere.
pub fn empty_accumulator<R: GpuReal>() -> Accumulator<R> {
    let none = Extreme {
        value: R::zero(),
        step: NONE,
        index: 0,
        frac: R::zero(),
    };
    Accumulator {
        peak_sp: none,
        peak_pr: none,
        min_motor_speed: none,
        min_drum_speed: none,
        peak_motor_torque: none,
        peak_sun_torque: none,
        peak_current_amp: none,
        peak_isd: none,
        recovery_step: NONE,
        stall_step: NONE,
        ..Accumulator::default()
    }
}

/// The statistics of an accumulator, the references (as rounded for the shader) added back
/// in f64, with the instance's count of steps that took the bound on exits
/// (`InstanceState::limited_steps`); `InstanceStats::finish`.
pub fn stat_record<R: GpuReal>(a: &Accumulator<R>, r: &StatReference<R>, limited_steps: u32) -> StatRecord {
    let extreme = |e: &Extreme<R>, offset: R| {
        (e.step != NONE).then(|| CpuExtreme {
            value: offset.f64() + e.value.f64(),
            step: e.step as i64,
            frac: e.frac.f64(),
            index: e.index as usize,
        })
    };
    let zero = R::zero();
    let n = a.steady_count as f64;
    let s = &a.steady;
    let mean = |sum: R, offset: R| offset.f64() + sum.f64() / n;
    let steady = (a.steady_count > 0).then(|| Steady {
        count: a.steady_count as u64,
        motor_speed: mean(s.motor_speed, r.motor_speed),
        drum_speed: mean(s.drum_speed, r.drum_speed),
        motor_torque: mean(s.motor_torque, r.motor_torque),
        sun_torque: mean(s.sun_torque, r.sun_torque),
        sp_force: mean(s.sp_force, r.force),
        pr_force: mean(s.pr_force, r.force),
        current_amp: mean(s.current_amp, r.current_amp),
        isd: mean(s.isd, r.isd),
    });
    // Drops from the deviations themselves: the reference cancels.
    let deviation = |sum: R| (a.steady_count > 0).then(|| sum.f64() / n);
    let min = |e: &Extreme<R>| (e.step != NONE).then(|| e.value.f64());
    let step = |k: u32| (k != NONE).then_some(k as i64);
    let d = Derived::new(
        (deviation(s.motor_speed), min(&a.min_motor_speed)),
        (deviation(s.drum_speed), min(&a.min_drum_speed)),
        step(a.min_motor_speed.step),
        step(a.recovery_step),
    );
    StatRecord {
        steady,
        peak_sp: extreme(&a.peak_sp, zero),
        peak_pr: extreme(&a.peak_pr, zero),
        min_motor_speed: extreme(&a.min_motor_speed, r.motor_speed),
        min_drum_speed: extreme(&a.min_drum_speed, r.drum_speed),
        peak_motor_torque: extreme(&a.peak_motor_torque, zero),
        peak_sun_torque: extreme(&a.peak_sun_torque, zero),
        peak_current_amp: extreme(&a.peak_current_amp, zero),
        peak_isd: extreme(&a.peak_isd, zero),
        motor_speed_drop: d.motor_speed_drop,
        drum_speed_drop: d.drum_speed_drop,
        motor_recovery_steps: d.motor_recovery_steps,
        recovery_censored: d.recovery_censored,
        separations_sp: a.separations_sp as u64,
        separations_pr: a.separations_pr as u64,
        stall_step: step(a.stall_step),
        limited_steps: limited_steps as u64,
    }
}
