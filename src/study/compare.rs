//! `drumdrive validate`: the same instances on two backends, compared statistic by statistic
//! with an explicit tolerance (issue: the WGSL backend, item 6). The comparison and its
//! tolerance policy live here; the command only prints them.
//!
//! Per instance the check is `|g − c| ≤ tol·|c| + floor`. A statistic passes when at least
//! 99 % of the compared instances are within tolerance and none is beyond 5× it. Instances
//! where either backend stalls or diverges, or where the CPU slip comes within 2 % of the
//! breakdown slip, are compared on their flags only.
//!
//! With fatigue (issue: fatigue spectra, item 6) every damage column passes when at least
//! 99 % of the instances compared are within 25 % (damage is a high power of the load: a
//! 1 % force difference moves contact damage by 13 %), and every rainflow and engagement
//! signal's total cycles, summed over the instances, agree within 2 %.

use super::engine::integrate_checked;
use super::plan::StudyPlan;
use super::rows::TOOTH_DAMAGE_NAMES;
use crate::backends::cpu::step::MAX_EVENT_SPLITS;
use crate::backends::{Backend, BackendError};
use crate::fatigue::record::FatigueRecord;
use crate::integration::{Batch, Fate, InstanceInputs, InstanceResult, Precision};
use crate::output::parquet::{Column, Table};
use crate::output::spectra_table::SpectraTotals;
use crate::stats::window::StatRecord;
use rayon::prelude::*;

/// `|g − c| ≤ rel·|c| + floor`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    pub rel: f64,
    pub floor: f64,
}

/// A compared statistic.
pub struct Check {
    pub name: &'static str,
    pub tol: Tolerance,
    pub get: fn(&StatRecord) -> Option<f64>,
}

/// The f32 shaders' rule for the peak mesh forces, `(relative, floor in N)`: 2e-4 + 10 N
/// (issue 11 item 3). With every discontinuity stepped to and the peaks from dense output, f32
/// on lavapipe matches the f64 reference to 1.7e-5 (sun–planet) and 2.0e-5 (planet–ring) over
/// 128 instances of the seam study shortened to 0.1–0.3 s, at most 2.4 N (`drumdrive validate`
/// on `scenarios/seam-inclusions.toml` with `t_to = 0.3`, `--instances 128`, 2026-12-18, AMD
/// EPYC guest), and to 2.7e-6 on the cases of `tests/gpu.rs`: a tenth of the rule or less. Before, the rule was 1 % + 100 N
/// and 2.5 % of those instances missed it.
pub const PEAK_FORCE_F32: (f64, f64) = (2e-4, 10.0);

/// The checks with f32 shaders (the tolerances, the peak forces' tightened).
pub fn f32_checks() -> Vec<Check> {
    let t = |rel, floor| Tolerance { rel, floor };
    vec![
        Check {
            name: "peak_sp_force_n",
            tol: t(PEAK_FORCE_F32.0, PEAK_FORCE_F32.1),
            get: |s| s.peak_sp.map(|e| e.value),
        },
        Check {
            name: "peak_pr_force_n",
            tol: t(PEAK_FORCE_F32.0, PEAK_FORCE_F32.1),
            get: |s| s.peak_pr.map(|e| e.value),
        },
        Check {
            name: "motor_speed_drop_rad_s",
            tol: t(0.01, 1e-3),
            get: |s| s.motor_speed_drop,
        },
        Check {
            name: "drum_speed_drop_rad_s",
            tol: t(0.01, 2e-5),
            get: |s| s.drum_speed_drop,
        },
        Check {
            name: "peak_motor_torque_nm",
            tol: t(0.005, 0.0),
            get: |s| s.peak_motor_torque.map(|e| e.value),
        },
        Check {
            name: "peak_stator_current_amp_a",
            tol: t(0.005, 0.1),
            get: |s| s.peak_current_amp.map(|e| e.value),
        },
        Check {
            name: "peak_isd_a",
            tol: t(0.005, 0.1),
            get: |s| s.peak_isd.map(|e| e.value),
        },
        Check {
            name: "separations_sp",
            tol: t(0.02, 2.0),
            get: |s| Some(s.separations_sp as f64),
        },
        Check {
            name: "separations_pr",
            tol: t(0.02, 2.0),
            get: |s| Some(s.separations_pr as f64),
        },
    ]
}

/// The checks with f64 shaders: `rel` for every statistic, no floor (1e-9 for cases with zero
/// form errors and no pick ripple, 1e-6 otherwise).
pub fn f64_checks(rel: f64) -> Vec<Check> {
    f32_checks()
        .into_iter()
        .map(|c| Check {
            tol: Tolerance { rel, floor: 0.0 },
            ..c
        })
        .collect()
}

/// One instance as both backends saw it, with what the flag rule needs.
pub struct Pair<'a> {
    pub instance: u64,
    pub cpu: &'a InstanceResult,
    pub gpu: &'a InstanceResult,
    /// The CPU's largest slip in the window and the breakdown slip of the instance.
    pub cpu_max_slip: Option<f64>,
    pub breakdown_slip: f64,
}

impl Pair<'_> {
    /// Compared on flags only: a stall or divergence on either side, or the CPU within 2 % of
    /// breakdown.
    fn flags_only(&self) -> bool {
        let irregular = |r: &InstanceResult| r.fate != Fate::Completed || r.stall_step().is_some();
        irregular(self.cpu) || irregular(self.gpu) || self.cpu_max_slip.is_some_and(|s| s >= 0.98 * self.breakdown_slip)
    }

    /// Fate and stall flag agree.
    fn flags_agree(&self) -> bool {
        let stalled = |r: &InstanceResult| r.stall_step().is_some();
        self.cpu.fate_kind() == self.gpu.fate_kind() && stalled(self.cpu) == stalled(self.gpu)
    }
}

/// The outcome for one statistic.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    pub statistic: String,
    pub tol: Tolerance,
    /// Instances compared on values.
    pub compared: u64,
    pub worst_abs: f64,
    pub worst_rel: f64,
    /// Instance of the worst excess over tolerance (or of the worst absolute difference).
    pub worst_instance: Option<u64>,
    pub beyond: u64,
    pub beyond_5x: u64,
    pub passed: bool,
}

/// Compares every check over `pairs`, plus a `flags` line counting instances whose fate or
/// stall flag differ (it passes only when there are none).
pub fn compare(pairs: &[Pair], checks: &[Check]) -> Vec<Line> {
    let mut lines: Vec<Line> = checks.iter().map(|c| line(pairs, c)).collect();
    let flagged: Vec<&Pair> = pairs.iter().filter(|p| p.flags_only()).collect();
    let mismatched = flagged.iter().filter(|p| !p.flags_agree()).count() as u64;
    lines.push(Line {
        statistic: "flags (fate, stall)".into(),
        tol: Tolerance { rel: 0.0, floor: 0.0 },
        compared: flagged.len() as u64,
        worst_abs: mismatched as f64,
        worst_rel: 0.0,
        worst_instance: flagged.iter().find(|p| !p.flags_agree()).map(|p| p.instance),
        beyond: mismatched,
        beyond_5x: mismatched,
        passed: mismatched == 0,
    });
    lines
}

fn line(pairs: &[Pair], check: &Check) -> Line {
    let get = |r: &InstanceResult| r.window_stats().and_then(|s| (check.get)(s));
    let mut l = value_line(pairs, check.name, check.tol, &get);
    l.passed = l.beyond_5x == 0 && l.passed;
    l
}

/// Relative tolerance of a per-instance damage.
pub const DAMAGE_TOLERANCE: f64 = 0.25;

/// Relative tolerance of a signal's total cycles.
pub const CYCLES_TOLERANCE: f64 = 0.02;

/// A damage column of a fatigue record.
type DamageOf = Box<dyn Fn(&FatigueRecord) -> Option<f64>>;

/// The fatigue lines: one per damage column the records have (`damage_<name>`,
/// `damage_shaft_{sun,drum}`), then one per signal of either spectra total
/// (`cycles_<signal>`).
pub fn fatigue_lines(pairs: &[Pair], cpu: &SpectraTotals, gpu: &SpectraTotals) -> Vec<Line> {
    let tol = Tolerance {
        rel: DAMAGE_TOLERANCE,
        floor: 0.0,
    };
    let mut getters: Vec<(String, DamageOf)> = Vec::new();
    for (k, name) in TOOTH_DAMAGE_NAMES.iter().enumerate() {
        getters.push((
            format!("damage_{name}"),
            Box::new(move |f| f.tooth_damage.map(|d| d.columns()[k].1.damage)),
        ));
    }
    getters.push(("damage_shaft_sun".into(), Box::new(|f| f.shaft_damage.map(|d| d.sun))));
    getters.push(("damage_shaft_drum".into(), Box::new(|f| f.shaft_damage.map(|d| d.drum))));
    let mut lines: Vec<Line> = getters
        .iter()
        .map(|(name, get)| value_line(pairs, name, tol, &|r| r.fatigue.as_ref().and_then(get)))
        .filter(|l| l.compared > 0)
        .collect();
    let (c, g) = (cpu.total_cycles(), gpu.total_cycles());
    let signals: std::collections::BTreeSet<&String> = c.keys().chain(g.keys()).collect();
    for signal in signals {
        let (cv, gv) = (
            c.get(signal).copied().unwrap_or(0.0),
            g.get(signal).copied().unwrap_or(0.0),
        );
        let diff = (gv - cv).abs();
        let within = diff <= CYCLES_TOLERANCE * cv.abs();
        lines.push(Line {
            statistic: format!("cycles_{signal}"),
            tol: Tolerance {
                rel: CYCLES_TOLERANCE,
                floor: 0.0,
            },
            compared: 1,
            worst_abs: diff,
            worst_rel: if cv != 0.0 { diff / cv.abs() } else { 0.0 },
            worst_instance: None,
            beyond: u64::from(!within),
            beyond_5x: u64::from(diff > 5.0 * CYCLES_TOLERANCE * cv.abs()),
            passed: within,
        });
    }
    lines
}

/// A statistic `get` of every pair not compared on flags only, within `tol` for at least
/// 99 % of them (`passed`; callers may add rules).
fn value_line(pairs: &[Pair], name: &str, tol: Tolerance, get: &dyn Fn(&InstanceResult) -> Option<f64>) -> Line {
    let mut l = Line {
        statistic: name.into(),
        tol,
        compared: 0,
        worst_abs: 0.0,
        worst_rel: 0.0,
        worst_instance: None,
        beyond: 0,
        beyond_5x: 0,
        passed: true,
    };
    let mut worst_excess = f64::NEG_INFINITY;
    for p in pairs.iter().filter(|p| !p.flags_only()) {
        let (Some(c), Some(g)) = (get(p.cpu), get(p.gpu)) else {
            continue;
        };
        l.compared += 1;
        let diff = (g - c).abs();
        let allowed = tol.rel * c.abs() + tol.floor;
        l.worst_abs = l.worst_abs.max(diff);
        if c != 0.0 {
            l.worst_rel = l.worst_rel.max(diff / c.abs());
        }
        let excess = if allowed > 0.0 {
            diff / allowed
        } else if diff > 0.0 {
            f64::INFINITY
        } else {
            0.0
        };
        if excess > worst_excess {
            worst_excess = excess;
            l.worst_instance = Some(p.instance);
        }
        if diff > allowed {
            l.beyond += 1;
        }
        if diff > 5.0 * allowed {
            l.beyond_5x += 1;
        }
    }
    l.passed = (l.beyond as f64) <= 0.01 * l.compared as f64;
    l
}

/// The lines as a table (`validate --out`).
pub fn table(lines: &[Line]) -> Table {
    let mut t = Table::new();
    t.push(
        "statistic",
        Column::Utf8(lines.iter().map(|l| l.statistic.clone()).collect()),
    );
    t.push("tol_rel", Column::F64(lines.iter().map(|l| l.tol.rel).collect()));
    t.push("tol_floor", Column::F64(lines.iter().map(|l| l.tol.floor).collect()));
    t.push(
        "compared",
        Column::I64(lines.iter().map(|l| l.compared as i64).collect()),
    );
    t.push("worst_abs", Column::F64(lines.iter().map(|l| l.worst_abs).collect()));
    t.push("worst_rel", Column::F64(lines.iter().map(|l| l.worst_rel).collect()));
    t.push(
        "worst_instance",
        Column::OptI64(lines.iter().map(|l| l.worst_instance.map(|i| i as i64)).collect()),
    );
    t.push("beyond", Column::I64(lines.iter().map(|l| l.beyond as i64).collect()));
    t.push(
        "beyond_5x",
        Column::I64(lines.iter().map(|l| l.beyond_5x as i64).collect()),
    );
    t.push("passed", Column::Bool(lines.iter().map(|l| l.passed).collect()));
    t
}

/// Why a comparison could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ValidateError {
    #[error(transparent)]
    Plan(#[from] super::plan::PlanError),
    /// The reference backend failed (an instance error: exit code 1).
    #[error("reference backend: {0}")]
    Reference(BackendError),
    /// The backend under test failed (exit code 2 for device errors).
    #[error(transparent)]
    Candidate(BackendError),
}

/// The outcome of `validate`: one line per compared statistic.
#[derive(Debug, Clone)]
pub struct Validation {
    pub instances: u64,
    pub lines: Vec<Line>,
    /// Steps that took the bound on exits per step (issue 11 item 1), summed over the
    /// instances, and the instances with any: the reference's, then the candidate's.
    pub limited: [(u64, u64); 2],
}

impl Validation {
    /// Whether every line passed.
    pub fn passed(&self) -> bool {
        self.lines.iter().all(|l| l.passed)
    }
}

/// The tolerance policy: the checks `candidate` must pass against the f64 CPU reference.
/// f32 has the tolerances ([`f32_checks`]); f64 agrees to 1e-9 on smooth inputs
/// (no tooth errors, no pick load), to 1e-6 otherwise.
pub fn checks_for(candidate: Precision, inputs: &[InstanceInputs]) -> Vec<Check> {
    let smooth = inputs
        .iter()
        .all(|i| i.records.all_zero() && i.design.load.a_pick == 0.0);
    match candidate {
        Precision::F32 => f32_checks(),
        Precision::F64 => f64_checks(if smooth { 1e-9 } else { 1e-6 }),
    }
}

/// `drumdrive validate`: instances `0…instances−1` of `plan` on `reference` (the CPU) and
/// on `candidate`, compared statistic by statistic ([`checks_for`]; with fatigue, also the
/// damages and total cycles, [`fatigue_lines`]). Batches run on the current rayon pool;
/// `progress` is told the integrations done after each (`2 × instances` in all: the
/// reference's, then the candidate's).
pub fn compare_backends(
    plan: &StudyPlan,
    instances: u64,
    reference: &dyn Backend,
    candidate: &dyn Backend,
    progress: &mut dyn FnMut(u64),
) -> Result<Validation, ValidateError> {
    let how = plan.integration();
    let inputs = (0..instances)
        .into_par_iter()
        .map(|i| plan.inputs(i))
        .collect::<Result<Vec<_>, _>>()?;
    let mut done = 0;
    let mut run = |backend: &dyn Backend| -> Result<Batch, BackendError> {
        let mut all = Batch {
            results: Vec::with_capacity(inputs.len()),
            spectra: Vec::new(),
        };
        for chunk in inputs.chunks(backend.max_batch().clamp(1, inputs.len().max(1))) {
            let b = integrate_checked(plan, backend, chunk, &how)?;
            all.results.extend(b.results);
            all.spectra.extend(b.spectra);
            done += chunk.len() as u64;
            progress(done);
        }
        Ok(all)
    };
    let cpu = run(reference).map_err(ValidateError::Reference)?;
    let gpu = run(candidate).map_err(ValidateError::Candidate)?;
    let checks = checks_for(candidate.precision(), &inputs);
    let pairs: Vec<Pair> = inputs
        .iter()
        .zip(cpu.results.iter().zip(&gpu.results))
        .map(|(input, (c, g))| {
            // An invalid design (not integrated by either) may have no parameters.
            let (omega_s, sk) = if c.fate == Fate::Invalid {
                (f64::NAN, f64::NAN)
            } else {
                let p = how.params(input);
                (p.motor.circuit.omega_s, p.motor.sk)
            };
            Pair {
                instance: input.instance,
                cpu: c,
                gpu: g,
                cpu_max_slip: c
                    .stats
                    .and_then(|s| s.min_motor_speed)
                    .map(|m| (omega_s - m.value) / omega_s),
                breakdown_slip: sk,
            }
        })
        .collect();
    let limited = [&cpu, &gpu].map(|b| {
        let counts = b.results.iter().filter_map(|r| r.stats.map(|s| s.limited_steps));
        counts.fold((0, 0), |(steps, instances), k| (steps + k, instances + (k > 0) as u64))
    });
    let mut lines = compare(&pairs, &checks);
    if let Some(config) = how.fatigue {
        let window_s = how.window.seconds(how.dt);
        let mut cpu_totals = SpectraTotals::new(config, window_s, false);
        cpu.add_spectra_to(&mut cpu_totals);
        let mut gpu_totals = SpectraTotals::new(config, window_s, false);
        gpu.add_spectra_to(&mut gpu_totals);
        lines.extend(fatigue_lines(&pairs, &cpu_totals, &gpu_totals));
    }
    Ok(Validation {
        instances,
        lines,
        limited,
    })
}

/// The line of `validate` on the steps that took the bound on exits (issue 11 item 1).
pub fn limited_report(v: &Validation) -> String {
    let [(cs, ci), (gs, gi)] = v.limited;
    format!(
        "steps at the bound of {MAX_EVENT_SPLITS} exits per step: reference {cs} in {ci} of {} instances, \
         candidate {gs} in {gi}",
        v.instances
    )
}

/// The comparison table of `validate`: one line per statistic with its tolerance, the
/// instances compared, the worst difference and the verdict.
pub fn report(lines: &[Line]) -> String {
    let mut out = vec![format!(
        "{:<32} {:>9} {:>9} {:>8} {:>12} {:>11} {:>9} {:>7} {:>6} result",
        "statistic", "tol_rel", "floor", "compared", "worst_abs", "worst_rel", "instance", "beyond", ">5x"
    )];
    for l in lines {
        out.push(format!(
            "{:<32} {:>9.1e} {:>9.1e} {:>8} {:>12.4e} {:>11.3e} {:>9} {:>7} {:>6} {}",
            l.statistic,
            l.tol.rel,
            l.tol.floor,
            l.compared,
            l.worst_abs,
            l.worst_rel,
            l.worst_instance.map_or("-".to_string(), |i| i.to_string()),
            l.beyond,
            l.beyond_5x,
            if l.passed { "pass" } else { "FAIL" }
        ));
    }
    out.join("\n")
}
