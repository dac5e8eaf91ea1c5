//! Validation stage 2: relations between values — gear geometry and assembly, contact
//! ratios, tooth-override indices, the torque table, pulse shapes, the time grid.
//! Runs only on values that passed stage 1.

use super::issues::{physical, real, toml_repr, Issues, Physical};
use super::study::StudySection;
use super::{study_rules, RunSection};
use crate::model::design::{Design, Gear, LoadDesign, MotorDesign, MotorModel, PlanetaryDesign, ToothError};
use crate::model::mesh::MAX_PAIRS;
use crate::model::planetary::Geometry;
use std::f64::consts::PI;

/// Largest distance of `t_end` (and of a study's `t_from`, `t_to`) from the step grid, in steps.
pub const GRID_TOLERANCE_STEPS: f64 = 1e-6;

/// Most steps a run or a study window may have (`t_end/dt`, `t_to/dt`), and the latest step a
/// load pulse's corner may fall on: 2³¹ − 1, the range of the GPU's 32-bit step and pulse
/// counters (the CPU counts in i64). At the baseline's 5 µs that is 10 737 s, about 3 h of
/// cutting in one run.
pub const MAX_STEPS: u64 = i32::MAX as u64;

/// Most rows a run may record, `t_end/(dt·record_every) + 1`: the time series is held in
/// memory and copied once into the table written, up to 28 f64 columns a row (8 planets), so
/// 1e7 rows take at most 4.5 GB (the paper's 2 s at 5 µs are 400 001 rows; 1e7 rows are 50 s
/// recorded at every 5 µs step).
pub const MAX_RECORDED_ROWS: u64 = 10_000_000;

/// Every relation rule.
pub(super) fn check(d: &Design, run: &RunSection, study: Option<&StudySection>) -> Issues {
    let mut out = Issues::default();
    motor_table(&mut out, &d.motor);
    gear_teeth(&mut out, &d.planetary);
    planets(&mut out, &d.planetary);
    contact_ratios(&mut out, &d.planetary);
    for (i, t) in d.errors.tooth.iter().enumerate() {
        tooth_override(&mut out, &format!("errors.tooth[{i}]"), t, &d.planetary);
    }
    load_shape(&mut out, &d.load);
    pulse_corners(&mut out, &d.load, run.dt);
    time_grid(&mut out, run);
    if let Some(s) = study {
        study_rules::relations(&mut out, d, run, s);
    }
    out
}

/// MODEL.md §1a, §9: `model = "table"` needs a table of ≥ 2 points, one torque per speed,
/// strictly increasing finite speeds and finite torques, each within its physical range.
fn motor_table(out: &mut Issues, m: &MotorDesign) {
    if m.model != MotorModel::Table {
        return;
    }
    let Some(t) = &m.table else {
        out.push(
            "motor.model",
            toml_repr(&m.model),
            "needs a [motor.table] with speed and torque",
        );
        return;
    };
    if t.speed.len() < 2 {
        out.push("motor.table.speed", format!("{:?}", t.speed), "needs at least 2 points");
    }
    if t.torque.len() != t.speed.len() {
        let rule = format!("must have one torque per speed ({} speeds)", t.speed.len());
        out.push("motor.table.torque", format!("(length {})", t.torque.len()), rule);
    }
    for (i, &v) in t.speed.iter().enumerate() {
        let previous = i.checked_sub(1).map(|k| t.speed[k]);
        let field = format!("motor.table.speed[{i}]");
        match previous {
            Some(prev) if v.is_finite() && v <= prev => out.push(
                field,
                real(v),
                format!("must be above speed[{}] = {prev} (strictly increasing)", i - 1),
            ),
            _ => out.finite_in(field, v, TABLE_SPEED),
        }
    }
    for (i, &v) in t.torque.iter().enumerate() {
        out.finite_in(format!("motor.table.torque[{i}]"), v, TABLE_TORQUE);
    }
}

/// Speeds of a torque table, rad/s at the motor ([`crate::model::design::TorqueTable`]).
const TABLE_SPEED: Physical = physical(-1e4, 1e4, "rad/s");
/// Torques of a torque table, N·m.
const TABLE_TORQUE: Physical = physical(-1e6, 1e6, "N·m");

/// MODEL.md §3: `zr = zs + 2·zp` (coaxial sun, planets and ring).
fn gear_teeth(out: &mut Issues, g: &PlanetaryDesign) {
    let needed = u64::from(g.zs) + 2 * u64::from(g.zp);
    if u64::from(g.zr) != needed {
        out.push("planetary.zr", g.zr, format!("must equal zs + 2·zp = {needed}"));
    }
}

/// MODEL.md §3 (N in 1 ..= MAX_PLANETS, checked in stage 1): equal spacing can be assembled
/// (`(zs + zr)/N` an integer), and adjacent planets' tip circles do not overlap:
/// `2·rc·sin(π/N) > 2·(m·zp/2 + m)` for N ≥ 2.
fn planets(out: &mut Issues, g: &PlanetaryDesign) {
    let sum = g.zs + g.zr;
    if !sum.is_multiple_of(g.n) {
        let rule = format!(
            "(zs + zr)/n = {sum}/{} is not an integer: equally spaced planets cannot be assembled",
            g.n
        );
        out.push("planetary.n", g.n, rule);
    }
    if g.n >= 2 {
        let rc = g.module * f64::from(g.zs + g.zp) / 2.0;
        let spacing = 2.0 * rc * libm::sin(PI / f64::from(g.n));
        let tip_diameter = 2.0 * (g.module * f64::from(g.zp) / 2.0 + g.module);
        if spacing <= tip_diameter {
            let rule = format!(
                "the planets do not fit: adjacent centres are 2·rc·sin(π/n) = {spacing:.4} m \
 \
             apart, not more than the planet tip diameter m·(zp + 2) = {tip_diameter:.4} m"
            );
            out.push("planetary.n", g.n, rule);
        }
    }
}

/// MODEL.md §2: each contact ratio, given or from the geometry, in [1, MAX_PAIRS): at least
/// one pair always in contact, at most [`MAX_PAIRS`] pairs in the zone.
fn contact_ratios(out: &mut Issues, g: &PlanetaryDesign) {
    let geometry = Geometry::new(g);
    let ratios = [
        ("eps_sp", g.eps_sp, geometry.eps_sp),
        ("eps_pr", g.eps_pr, geometry.eps_pr),
    ];
    for (name, given, eps) in ratios {
        if eps >= 1.0 && eps < MAX_PAIRS as f64 {
            continue;
        }
        let field = match given {
            Some(_) => format!("planetary.{name}"),
            None => format!("planetary.{name} (not given: from the geometry, MODEL.md §2)"),
        };
        let rule = format!(
            "must be in [1, {MAX_PAIRS}): at least one tooth pair in contact, at most \
 \
             {MAX_PAIRS} pairs (mesh::MAX_PAIRS) in the zone"
        );
        out.push(field, eps, rule);
    }
}

/// MODEL.md §2, §3: the tooth index is below that gear's tooth count; planet overrides name
/// their planet (1..=N); only planet teeth have a planet number and a flank.
fn tooth_override(out: &mut Issues, at: &str, t: &ToothError, g: &PlanetaryDesign) {
    let (teeth, name) = match t.gear {
        Gear::Sun => (g.zs, "zs"),
        Gear::Planet => (g.zp, "zp"),
        Gear::Ring => (g.zr, "zr"),
    };
    let gear = toml_repr(&t.gear);
    if t.tooth >= teeth {
        let rule = format!("must be below the gear's tooth count {name} = {teeth}");
        out.push(format!("{at}.tooth"), t.tooth, rule);
    }
    match (t.gear, t.planet) {
        (Gear::Planet, None) => {
            let rule = format!("a planet tooth needs planet = 1..={} (the planet number)", g.n);
            out.push(format!("{at}.gear"), &gear, rule);
        }
        (Gear::Planet, Some(n)) if n == 0 || n > g.n => {
            out.push(
                format!("{at}.planet"),
                n,
                format!("must be in 1..={} (planetary.n)", g.n),
            );
        }
        (Gear::Sun | Gear::Ring, Some(n)) => {
            let rule = format!("only planet teeth name a planet (this is gear = {gear})");
            out.push(format!("{at}.planet"), n, rule);
        }
        _ => {}
    }
    if let (Gear::Sun | Gear::Ring, Some(flank)) = (t.gear, t.flank) {
        let rule = format!("only planet teeth have flanks (this is gear = {gear})");
        out.push(format!("{at}.flank"), toml_repr(&flank), rule);
    }
}

/// MODEL.md §5: a pick ripple needs picks (`n_pick ≥ 1` when `a_pick > 0`); a pulse rises
/// and falls within its width (`τ ≤ w/2`).
fn load_shape(out: &mut Issues, l: &LoadDesign) {
    if l.a_pick > 0.0 && l.n_pick == 0 {
        let rule = format!("must be ≥ 1 when load.a_pick = {} > 0", l.a_pick);
        out.push("load.n_pick", l.n_pick, rule);
    }
    for (i, p) in l.pulse.iter().enumerate() {
        if p.tau > p.w / 2.0 {
            let rule = format!("must be in [0, w/2] = [0, {}] s (MODEL.md §5)", p.w / 2.0);
            out.push(format!("load.pulse[{i}].tau"), p.tau, rule);
        }
    }
}

/// Every pulse ends (`t + w`) within [`MAX_STEPS`] steps `dt`, where the step counters reach.
fn pulse_corners(out: &mut Issues, l: &LoadDesign, dt: f64) {
    let latest = MAX_STEPS as f64 * dt;
    for (i, p) in l.pulse.iter().enumerate() {
        let end = p.t + p.w;
        if end > latest {
            let rule = format!(
                "the pulse ends at t + w = {end:e} s, after the last step the step counter \
                 reaches, MAX_STEPS·dt = {MAX_STEPS}·{dt} s = {latest:e} s"
            );
            out.push(format!("load.pulse[{i}].t"), real(p.t), rule);
        }
    }
}

/// `t_end` is a whole number `n` of steps, `1 ≤ n ≤ MAX_STEPS`, and a plain run records at
/// most [`MAX_RECORDED_ROWS`] rows.
fn time_grid(out: &mut Issues, r: &RunSection) {
    let Some(steps) = grid_steps(out, "run.t_end", r.t_end, r.dt) else {
        return;
    };
    if steps < 1 {
        out.push(
            "run.t_end",
            r.t_end,
            format!("must be at least one step dt = {} s", r.dt),
        );
        return;
    }
    let rows = recorded_rows(steps, r.record_every);
    if rows > MAX_RECORDED_ROWS {
        let rule = format!(
            "a run records t_end/(dt·record_every) + 1 = {rows} rows, above MAX_RECORDED_ROWS = \
             {MAX_RECORDED_ROWS}; allowed: record_every ≥ {} for t_end = {} s and dt = {} s",
            steps / MAX_RECORDED_ROWS + 1,
            r.t_end,
            r.dt
        );
        out.push("run.record_every", r.record_every, rule);
    }
}

/// Rows a run of `steps` steps records every `record_every` steps: row 0 (the initial state)
/// and the end of every `record_every`-th step.
pub fn recorded_rows(steps: u64, record_every: u64) -> u64 {
    steps / record_every + 1
}

/// `round(t/dt)` if it is at most [`MAX_STEPS`] and `t` is within the grid tolerance of the
/// grid (`t ≥ 0` and `dt > 0` finite, checked in stage 1); an issue on `field` otherwise. The
/// tolerance is [`GRID_TOLERANCE_STEPS`], or the rounding error of `t/dt` itself where that
/// is larger (4 ulp of the quotient: at most 1.9e-6 of a step below `MAX_STEPS`).
pub(super) fn grid_steps(out: &mut Issues, field: &str, t: f64, dt: f64) -> Option<u64> {
    let steps = t / dt;
    if steps > MAX_STEPS as f64 {
        let rule = format!(
            "must be at most MAX_STEPS = {MAX_STEPS} steps dt = {dt} s, i.e. ≤ {:e} s (the \
             step counter's range): it is {steps:e} steps",
            MAX_STEPS as f64 * dt
        );
        out.push(field, real(t), rule);
        return None;
    }
    let off = (steps - steps.round()).abs();
    let tolerance = GRID_TOLERANCE_STEPS.max(4.0 * f64::EPSILON * steps);
    if off > tolerance {
        let rule = format!(
            "must be a whole number of steps dt = {dt} s: it is {steps:.3} steps, {off:.1e} of a \
             step off the grid (tolerance {tolerance:.1e} of a step)"
        );
        out.push(field, real(t), rule);
        return None;
    }
    Some(steps.round() as u64)
}
