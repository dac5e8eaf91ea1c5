//! Validation stage 3: rules on the derived parameters of a design that passed stages 1 and 2
//! — the loaded steady state that `start = "loaded"` and `β ≠ 0` need, and the RK4 stability
//! limit on `dt`.

use super::issues::{toml_repr, Issues};
use super::RunSection;
use crate::model::design::Design;
use crate::model::initial::{self, NoSteadyState, Start};
use crate::model::modes::dt_limits;
use crate::model::params::Params;
use crate::model::teeth::ToothRecords;

/// Every rule on the derived parameters.
pub(super) fn check(d: &Design, run: &RunSection) -> Issues {
    let mut out = Issues::default();
    let p = Params::new(d, &ToothRecords::from_design(d), run.dt);
    steady_state(&mut out, &p, run);
    stable_step(&mut out, &p);
    out
}

/// The rules on the derived parameters that a drawn instance must pass: the RK4 stability
/// limit (a missing steady state is the instance's fate `no_steady_state`, not a broken rule).
pub(super) fn check_instance(d: &Design, run: &RunSection) -> Issues {
    let mut out = Issues::default();
    stable_step(&mut out, &Params::new(d, &ToothRecords::from_design(d), run.dt));
    out
}

/// The recommended step of `d` (a tenth of the shortest undamped period, MODEL.md §10), s,
/// when `run.dt` is above it; `None` when `dt` is at or below it or the limits are not finite.
pub(super) fn step_above_recommended(d: &Design, run: &RunSection) -> Option<f64> {
    let p = Params::new(d, &ToothRecords::from_design(d), run.dt);
    let limits = dt_limits(&p).checked().ok()?;
    (run.dt > limits.recommended_s).then_some(limits.recommended_s)
}

/// MODEL.md §9: `dt` at most the largest stable RK4 step `2√2/ωmax` of the linearised
/// mechanics at the stiffest mesh instant, which must be finite and > 0.
fn stable_step(out: &mut Issues, p: &Params<f64>) {
    let limits = match dt_limits(p).checked() {
        Ok(limits) => limits,
        Err(e) => {
            out.push(
                "run.dt",
                p.dt,
                format!("cannot be checked against the RK4 stability limit: {e}"),
            );
            return;
        }
    };
    if p.dt > limits.max_stable_s {
        let rule = format!(
            "above the largest stable RK4 step {:.3e} s (2√2/ωmax at the stiffest mesh instant, \
             MODEL.md §9); the recommended step is {:.3e} s (a tenth of the shortest \
             undamped period)",
            limits.max_stable_s, limits.recommended_s
        );
        out.push("run.dt", p.dt, rule);
    }
}

/// MODEL.md §5, §6, §9: the loaded start and a speed-dependent load (`ωd0`) need a loaded
/// steady state, i.e. a base load below the breakdown torque of the characteristic in use.
fn steady_state(out: &mut Issues, p: &Params<f64>, run: &RunSection) {
    let Err(missing) = initial::loaded(p) else {
        return;
    };
    let why = no_steady_state(p, &missing);
    if run.start == Start::Loaded {
        out.push(
            "run.start",
            toml_repr(&run.start),
            format!("needs a loaded steady state, {why}"),
        );
    }
    if p.design.load.beta != 0.0 {
        let rule = format!("a speed-dependent load needs the loaded steady state's drum speed ωd0, {why}");
        out.push("load.beta", p.design.load.beta, rule);
    }
}

/// "but the base load … needs … at the motor, above the breakdown torque …".
fn no_steady_state(p: &Params<f64>, e: &NoSteadyState) -> String {
    format!(
        "but there is none: the base load load.m0 = {} N·m needs a motor torque of {:.1} N·m, \
         above the breakdown torque {:.1} N·m of the motor characteristic",
        p.design.load.m0, e.needed, e.breakdown
    )
}
