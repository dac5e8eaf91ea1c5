//! Validation stage 1: each value on its own (finite, sign, range).

use super::issues::Issues;
use super::study::StudySection;
use super::{study_rules, RunSection};
use crate::model::design::{
    Design, ErrorsDesign, LoadDesign, MotorDesign, PlanetaryDesign, PulseDesign, ShaftsDesign, ToothError,
};
use crate::model::planetary::MAX_PLANETS;
use std::f64::consts::FRAC_PI_2;

/// Every per-value rule of every section.
pub(super) fn check(d: &Design, run: &RunSection, study: Option<&StudySection>) -> Issues {
    let mut out = Issues::default();
    motor(&mut out, &d.motor);
    shafts(&mut out, &d.shafts);
    out.positive("drum.j", d.drum.j);
    planetary(&mut out, &d.planetary);
    errors(&mut out, &d.errors);
    load(&mut out, &d.load);
    run_section(&mut out, run);
    if let Some(s) = study {
        study_rules::values(&mut out, s);
    }
    out
}

/// MODEL.md §1: circuit values > 0, p ≥ 1, Kloss overrides > 0 when given.
fn motor(out: &mut Issues, m: &MotorDesign) {
    for (name, v) in [("u", m.u), ("f", m.f), ("rs", m.rs), ("rr", m.rr)] {
        out.positive(format!("motor.{name}"), v);
    }
    for (name, v) in [("lls", m.lls), ("llr", m.llr), ("lm", m.lm)] {
        out.positive(format!("motor.{name}"), v);
    }
    out.at_least("motor.p", m.p.into(), 1);
    for (name, v) in [("mk", m.mk), ("sk", m.sk)] {
        if let Some(v) = v {
            out.positive(format!("motor.{name}"), v);
        }
    }
}

/// MODEL.md §4: inertia, ratio and stiffnesses > 0, dampings ≥ 0.
fn shafts(out: &mut Issues, s: &ShaftsDesign) {
    for (name, v) in [
        ("j_mpe", s.j_mpe),
        ("i_mp", s.i_mp),
        ("k_mpe", s.k_mpe),
        ("k_pd", s.k_pd),
    ] {
        out.positive(format!("shafts.{name}"), v);
    }
    out.non_negative("shafts.c_mpe", s.c_mpe);
    out.non_negative("shafts.c_pd", s.c_pd);
}

/// Most teeth a gear may have (`zs`, `zp`, `zr`): a ring of 1000 teeth at a shearer's
/// smallest module (about 6 mm) is 6 m across, wider than the cutting drum; the tooth tables
/// and the per-tooth error streams of a study are sized by the tooth counts, so they are
/// bounded before anything is derived.
pub const MAX_TEETH: u32 = 1000;

/// MODEL.md §2, §3: 1 ≤ teeth ≤ [`MAX_TEETH`], 1 ≤ N ≤ [`MAX_PLANETS`] (sizes first), physical
/// values > 0, dampings ≥ 0, shape factor, tip relief and pressure angle in range.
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
    let positive = [
        ("module", g.module),
        ("face_width", g.face_width),
        ("k_sp", g.k_sp),
        ("k_pr", g.k_pr),
        ("j_s", g.j_s),
        ("j_p", g.j_p),
        ("j_r", g.j_r),
        ("j_c", g.j_c),
        ("m_p", g.m_p),
        ("k_ring", g.k_ring),
    ];
    for (name, v) in positive {
        out.positive(format!("planetary.{name}"), v);
    }
    out.non_negative("planetary.zeta_m", g.zeta_m);
    out.non_negative("planetary.c_ring", g.c_ring);
    out.finite("planetary.gamma_rs", g.gamma_rs);
    if let Some(b) = g.backlash {
        out.positive("planetary.backlash", b);
    }
    if !(g.alpha > 0.0 && g.alpha < FRAC_PI_2) {
        out.push(
            "planetary.alpha",
            g.alpha,
            "must be in (0, π/2) rad (20° = 0.3490658503988659)",
        );
    }
    if !(g.shape_a >= 0.0 && g.shape_a < 1.0) {
        out.push("planetary.shape_a", g.shape_a, "must be in [0, 1)");
    }
    if !(g.tip_relief >= 0.0 && g.tip_relief <= 0.5) {
        out.push(
            "planetary.tip_relief",
            g.tip_relief,
            "must be in [0, 0.5] (a fraction of the zone)",
        );
    }
}

/// MODEL.md §2: errors finite, form amplitudes ≥ 0 (the defaults and every override).
fn errors(out: &mut Issues, e: &ErrorsDesign) {
    out.non_negative("errors.f_fa", e.f_fa);
    out.finite("errors.f_pt", e.f_pt);
    out.finite("errors.phi", e.phi);
    for (i, t) in e.tooth.iter().enumerate() {
        tooth_values(out, &format!("errors.tooth[{i}]"), t);
    }
}

fn tooth_values(out: &mut Issues, at: &str, t: &ToothError) {
    if let Some(v) = t.f_fa {
        out.non_negative(format!("{at}.f_fa"), v);
    }
    if let Some(v) = t.f_pt {
        out.finite(format!("{at}.f_pt"), v);
    }
    if let Some(v) = t.phi {
        out.finite(format!("{at}.phi"), v);
    }
}

/// MODEL.md §5: base load > 0, β and the pick ripple ≥ 0, each pulse's own values.
fn load(out: &mut Issues, l: &LoadDesign) {
    out.positive("load.m0", l.m0);
    out.non_negative("load.beta", l.beta);
    out.non_negative("load.a_pick", l.a_pick);
    for (i, p) in l.pulse.iter().enumerate() {
        pulse_values(out, &format!("load.pulse[{i}]"), p);
    }
}

/// A pulse starts at t ≥ 0, lasts w > 0, rises over τ ≥ 0 (τ ≤ w/2 is a relation, stage 2)
/// and keeps the load positive: A > −1.
fn pulse_values(out: &mut Issues, at: &str, p: &PulseDesign) {
    out.non_negative(format!("{at}.t"), p.t);
    out.positive(format!("{at}.w"), p.w);
    out.non_negative(format!("{at}.tau"), p.tau);
    if !(p.a.is_finite() && p.a > -1.0) {
        out.push(
            format!("{at}.a"),
            p.a,
            "must be finite and > −1 (the load 1 + A stays positive)",
        );
    }
}

/// MODEL.md §6, §9: positive times, record every ≥ 1 steps.
fn run_section(out: &mut Issues, r: &RunSection) {
    out.positive("run.t_end", r.t_end);
    out.positive("run.dt", r.dt);
    out.at_least("run.record_every", r.record_every, 1);
}
