//! Validation stage 1: each value on its own (finite, sign, range).

use super::issues::{physical, real, Issues, Physical};
use super::study::StudySection;
use super::{study_rules, RunSection};
use crate::model::design::{
    Design, ErrorsDesign, LoadDesign, MotorDesign, PlanetaryDesign, PulseDesign, ShaftsDesign, ToothError,
};
use crate::model::planetary::MAX_PLANETS;
use std::f64::consts::{FRAC_PI_2, PI};

/// Most pole pairs a motor may have (`motor.p`): 24 pairs turn at 125 rpm on 50 Hz, slower
/// than any cutting motor (shearer motors have 2, 1500 rpm).
pub const MAX_POLE_PAIRS: u32 = 24;

/// Most picks per drum revolution (`load.n_pick`): shearer drums carry 30 to 80 picks.
pub const MAX_PICKS: u32 = 1000;

/// Every per-value rule of every section.
pub(super) fn check(d: &Design, run: &RunSection, study: Option<&StudySection>) -> Issues {
    let mut out = Issues::default();
    motor(&mut out, &d.motor);
    shafts(&mut out, &d.shafts);
    out.positive_in("drum.j", d.drum.j, physical(1.0, 1e5, "kg·m²"));
    planetary(&mut out, &d.planetary);
    errors(&mut out, &d.errors);
    load(&mut out, &d.load);
    run_section(&mut out, run);
    if let Some(s) = study {
        study_rules::values(&mut out, s);
    }
    out
}

/// MODEL.md §1: circuit values > 0, 1 ≤ p ≤ [`MAX_POLE_PAIRS`], Kloss overrides > 0 when
/// given, each within its physical range (reasons: [`MotorDesign`]'s field docs).
fn motor(out: &mut Issues, m: &MotorDesign) {
    let ranges = [
        ("u", m.u, physical(1.0, 1e4, "V")),
        ("f", m.f, physical(1.0, 400.0, "Hz")),
        ("rs", m.rs, physical(1e-5, 100.0, "Ω")),
        ("rr", m.rr, physical(1e-5, 100.0, "Ω")),
        ("lls", m.lls, physical(1e-6, 1.0, "H")),
        ("llr", m.llr, physical(1e-6, 1.0, "H")),
        ("lm", m.lm, physical(1e-5, 10.0, "H")),
    ];
    for (name, v, range) in ranges {
        out.positive_in(format!("motor.{name}"), v, range);
    }
    out.at_least("motor.p", m.p.into(), 1);
    out.at_most("motor.p", m.p.into(), MAX_POLE_PAIRS.into(), "MAX_POLE_PAIRS");
    let kloss = [
        ("mk", m.mk, physical(1.0, 1e6, "N·m")),
        ("sk", m.sk, physical(0.0, 1.0, "")),
    ];
    for (name, v, range) in kloss {
        if let Some(v) = v {
            out.positive_in(format!("motor.{name}"), v, range);
        }
    }
}

/// MODEL.md §4: inertia, ratio and stiffnesses > 0, dampings ≥ 0, each within its physical
/// range (reasons: [`ShaftsDesign`]'s field docs).
fn shafts(out: &mut Issues, s: &ShaftsDesign) {
    let positive = [
        ("j_mpe", s.j_mpe, physical(1e-3, 1e4, "kg·m²")),
        ("i_mp", s.i_mp, physical(0.1, 100.0, "")),
        ("k_mpe", s.k_mpe, physical(1e3, 1e10, "N·m/rad")),
        ("k_pd", s.k_pd, physical(1e3, 1e11, "N·m/rad")),
    ];
    for (name, v, range) in positive {
        out.positive_in(format!("shafts.{name}"), v, range);
    }
    for (name, v) in [("c_mpe", s.c_mpe), ("c_pd", s.c_pd)] {
        out.non_negative_in(format!("shafts.{name}"), v, DAMPING);
    }
}

/// Torsional dampings (`shafts.c_mpe`, `shafts.c_pd`, `planetary.c_ring`), N·m·s/rad: the
/// baseline's are 1.9e3 to 2.8e4; 1e8 is beyond critical for any stiffness and inertia in
/// range.
const DAMPING: Physical = physical(0.0, 1e8, "N·m·s/rad");

/// Most teeth a gear may have (`zs`, `zp`, `zr`): a ring of 1000 teeth at a shearer's
/// smallest module (about 6 mm) is 6 m across, wider than the cutting drum; the tooth tables
/// and the per-tooth error streams of a study are sized by the tooth counts, so they are
/// bounded before anything is derived.
pub const MAX_TEETH: u32 = 1000;

/// MODEL.md §2, §3: 1 ≤ teeth ≤ [`MAX_TEETH`], 1 ≤ N ≤ [`MAX_PLANETS`] (sizes first), physical
/// values > 0, dampings ≥ 0, each within its physical range (reasons: [`PlanetaryDesign`]'s
/// field docs); shape factor, tip relief and pressure angle in range.
fn planetary(out: &mut Issues, g: &PlanetaryDesign) {
    for (name, z) in [("zs", g.zs), ("zp", g.zp), ("zr", g.zr)] {
        out.at_least(format!("planetary.{name}"), z.into(), 1);
        out.at_most(format!("planetary.{name}"), z.into(), MAX_TEETH.into(), "MAX_TEETH");
    }
    if g.n == 0 || g.n as usize > MAX_PLANETS {
        out.push(
            "planetary.n",
            g.n,
            format!("must be in 1..={MAX_PLANETS} (MAX_PLANETS)"),
        );
    }
    let inertia = physical(1e-5, 1e4, "kg·m²");
    let positive = [
        ("module", g.module, physical(1e-4, 0.1, "m")),
        ("face_width", g.face_width, physical(1e-3, 2.0, "m")),
        ("k_sp", g.k_sp, physical(1e6, 1e12, "N/m")),
        ("k_pr", g.k_pr, physical(1e6, 1e12, "N/m")),
        ("j_s", g.j_s, inertia),
        ("j_p", g.j_p, inertia),
        ("j_r", g.j_r, inertia),
        ("j_c", g.j_c, inertia),
        ("m_p", g.m_p, physical(0.01, 1e4, "kg")),
        ("k_ring", g.k_ring, physical(1e3, 1e12, "N·m/rad")),
    ];
    for (name, v, range) in positive {
        out.positive_in(format!("planetary.{name}"), v, range);
    }
    out.non_negative_in("planetary.zeta_m", g.zeta_m, physical(0.0, 1.0, ""));
    out.non_negative_in("planetary.c_ring", g.c_ring, DAMPING);
    out.finite_in("planetary.gamma_rs", g.gamma_rs, physical(-1.0, 1.0, "mesh cycles"));
    if let Some(b) = g.backlash {
        out.positive_in("planetary.backlash", b, physical(0.0, 0.01, "m"));
    }
    if !(g.alpha > 0.0 && g.alpha < FRAC_PI_2) {
        out.push(
            "planetary.alpha",
            real(g.alpha),
            "must be in (0, π/2) rad (20° = 0.3490658503988659)",
        );
    }
    if !(g.shape_a >= 0.0 && g.shape_a < 1.0) {
        out.push("planetary.shape_a", real(g.shape_a), "must be in [0, 1)");
    }
    if !(g.tip_relief >= 0.0 && g.tip_relief <= 0.5) {
        out.push(
            "planetary.tip_relief",
            real(g.tip_relief),
            "must be in [0, 0.5] (a fraction of the zone)",
        );
    }
}

/// Form deviation amplitudes `f_fα`, m, ≥ 0 (reasons: [`ErrorsDesign`]'s field docs).
const FORM_DEVIATION: Physical = physical(0.0, 1e-3, "m");
/// Pitch deviations `f_pt`, m.
const PITCH_DEVIATION: Physical = physical(-1e-3, 1e-3, "m");
/// Form deviation phases `φ`, rad.
const PHASE: Physical = physical(-2.0 * PI, 2.0 * PI, "rad");

/// MODEL.md §2: errors finite, form amplitudes ≥ 0 (the defaults and every override), each
/// within its physical range.
fn errors(out: &mut Issues, e: &ErrorsDesign) {
    out.non_negative_in("errors.f_fa", e.f_fa, FORM_DEVIATION);
    out.finite_in("errors.f_pt", e.f_pt, PITCH_DEVIATION);
    out.finite_in("errors.phi", e.phi, PHASE);
    for (i, t) in e.tooth.iter().enumerate() {
        tooth_values(out, &format!("errors.tooth[{i}]"), t);
    }
}

fn tooth_values(out: &mut Issues, at: &str, t: &ToothError) {
    if let Some(v) = t.f_fa {
        out.non_negative_in(format!("{at}.f_fa"), v, FORM_DEVIATION);
    }
    if let Some(v) = t.f_pt {
        out.finite_in(format!("{at}.f_pt"), v, PITCH_DEVIATION);
    }
    if let Some(v) = t.phi {
        out.finite_in(format!("{at}.phi"), v, PHASE);
    }
}

/// MODEL.md §5: base load > 0, β and the pick ripple ≥ 0, picks ≤ [`MAX_PICKS`], each pulse's
/// own values, each within its physical range (reasons: [`LoadDesign`]'s field docs).
fn load(out: &mut Issues, l: &LoadDesign) {
    out.positive_in("load.m0", l.m0, physical(1.0, 1e7, "N·m"));
    out.non_negative_in("load.beta", l.beta, physical(0.0, 5.0, ""));
    out.non_negative_in("load.a_pick", l.a_pick, physical(0.0, 1.0, ""));
    out.at_most("load.n_pick", l.n_pick.into(), MAX_PICKS.into(), "MAX_PICKS");
    for (i, p) in l.pulse.iter().enumerate() {
        pulse_values(out, &format!("load.pulse[{i}]"), p);
    }
}

/// A pulse starts at t ≥ 0, lasts w > 0, rises over τ ≥ 0 (τ ≤ w/2 and the end on the step
/// counter are relations, stage 2) and keeps the load positive: −1 < A ≤ 100 ([`PulseDesign`]).
fn pulse_values(out: &mut Issues, at: &str, p: &PulseDesign) {
    out.non_negative(format!("{at}.t"), p.t);
    out.positive(format!("{at}.w"), p.w);
    out.non_negative(format!("{at}.tau"), p.tau);
    if !(p.a.is_finite() && p.a > -1.0) {
        out.push(
            format!("{at}.a"),
            real(p.a),
            "must be finite and > −1 (the load 1 + A stays positive)",
        );
    } else {
        out.within(format!("{at}.a"), p.a, physical(-1.0, 100.0, ""));
    }
}

/// MODEL.md §6, §9: positive times, record every ≥ 1 steps.
fn run_section(out: &mut Issues, r: &RunSection) {
    out.positive("run.t_end", r.t_end);
    out.positive("run.dt", r.dt);
    out.at_least("run.record_every", r.record_every, 1);
    if let Some(m) = r.max_compression_m {
        out.positive_in("run.max_compression_m", m, physical(1e-7, 1.0, "m"));
    }
}
