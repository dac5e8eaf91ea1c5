//! A chunk of study instances as Parquet columns: `instance`, the inputs, the statistics.

use crate::fatigue::flanks::{ToothGroup, WorstTooth};
use crate::fatigue::record::{FatigueConfig, FatigueRecord, ShaftDamage, Signal};
use crate::integration::InstanceInputs;
use crate::integration::{Fate, InstanceResult};
use crate::output::parquet::{Column, Table};
use crate::stats::window::{Extreme, StatRecord};
use crate::study::summary::SOBOL_MATRIX;

/// Reads one shaft's damage from a record.
type ShaftGetter = fn(&ShaftDamage) -> f64;

/// One finished instance.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub inputs: InstanceInputs,
    pub result: InstanceResult,
}

/// The rows of a chunk as a table, columns in the order of the study schema:
/// `instance`; `in_*` scalars (names from the plan); per-tooth error lists
/// `in_err_<gear>_<field>`; `in_n_pulses` and the inclusion lists; then the statistics, and
/// with `fatigue` the clamp counts, damages and lives.
pub fn table(rows: &[Row], scalar_columns: &[String], fatigue: Option<&FatigueConfig>) -> Table {
    let mut t = Table::new();
    t.push(
        "instance",
        Column::I64(rows.iter().map(|r| r.inputs.instance as i64).collect()),
    );
    for (k, name) in scalar_columns.iter().enumerate() {
        t.push(
            name.clone(),
            Column::F64(rows.iter().map(|r| r.inputs.scalars[k]).collect()),
        );
    }
    push_tooth_errors(&mut t, rows);
    push_inclusions(&mut t, rows);
    push_statistics(&mut t, rows);
    if let Some(config) = fatigue {
        push_fatigue(&mut t, rows, config);
    }
    t
}

/// A saltelli study's `sobol_base` (base sample j) and `sobol_matrix` (m: 0 for A, 1 for B,
/// 2 + f for A_B^(f)) of instance `i = j·width + m` (`study::plan`), after the other columns.
pub fn push_saltelli(t: &mut Table, rows: &[Row], width: u64) {
    let i = |r: &Row| r.inputs.instance;
    t.push(
        "sobol_base",
        Column::I64(rows.iter().map(|r| (i(r) / width) as i64).collect()),
    );
    t.push(
        SOBOL_MATRIX,
        Column::I64(rows.iter().map(|r| (i(r) % width) as i64).collect()),
    );
}

fn list(rows: &[Row], f: impl Fn(&InstanceInputs) -> Vec<f64>) -> Column {
    Column::ListF64(rows.iter().map(|r| f(&r.inputs)).collect())
}

/// `in_err_sun_*`, `in_err_ring_*` (`f_pt`, `f_fa`, `phi`) and, per planet n = 1…N,
/// `in_err_planet<n>_*` (`f_pt`, `f_fa_sun`, `phi_sun`, `f_fa_ring`, `phi_ring`); m and rad.
fn push_tooth_errors(t: &mut Table, rows: &[Row]) {
    type Field = fn(&crate::model::teeth::ToothRecord) -> f64;
    let fields: [(&str, Field); 3] = [("f_pt", |r| r.f_pt), ("f_fa", |r| r.f_fa), ("phi", |r| r.phi)];
    for gear in ["sun", "ring"] {
        for (field, get) in fields {
            let col = list(rows, |i| {
                let teeth = if gear == "sun" { &i.records.sun } else { &i.records.ring };
                teeth.iter().map(get).collect()
            });
            t.push(format!("in_err_{gear}_{field}"), col);
        }
    }
    type PlanetField = fn(&crate::model::teeth::PlanetToothRecord) -> f64;
    let planet_fields: [(&str, PlanetField); 5] = [
        ("f_pt", |r| r.f_pt),
        ("f_fa_sun", |r| r.f_fa_sun),
        ("phi_sun", |r| r.phi_sun),
        ("f_fa_ring", |r| r.f_fa_ring),
        ("phi_ring", |r| r.phi_ring),
    ];
    let planets = rows.first().map_or(0, |r| r.inputs.records.planets.len());
    for n in 0..planets {
        for (field, get) in planet_fields {
            let col = list(rows, |i| i.records.planets[n].iter().map(get).collect());
            t.push(format!("in_err_planet{}_{field}", n + 1), col);
        }
    }
}

/// `in_n_pulses` and the inclusions' `in_pulse_t_s`, `in_pulse_a`, `in_pulse_w_s`,
/// `in_pulse_tau_s`.
fn push_inclusions(t: &mut Table, rows: &[Row]) {
    t.push(
        "in_n_pulses",
        Column::I64(rows.iter().map(|r| r.inputs.inclusions.len() as i64).collect()),
    );
    t.push(
        "in_pulse_t_s",
        list(rows, |i| i.inclusions.iter().map(|p| p.t).collect()),
    );
    t.push("in_pulse_a", list(rows, |i| i.inclusions.iter().map(|p| p.a).collect()));
    t.push(
        "in_pulse_w_s",
        list(rows, |i| i.inclusions.iter().map(|p| p.w).collect()),
    );
    t.push(
        "in_pulse_tau_s",
        list(rows, |i| i.inclusions.iter().map(|p| p.tau).collect()),
    );
}

/// A window statistic of completed and stalled instances, null otherwise.
fn stat(rows: &[Row], f: impl Fn(&StatRecord, &InstanceResult) -> Option<f64>) -> Column {
    Column::OptF64(
        rows.iter()
            .map(|r| r.result.window_stats().and_then(|s| f(s, &r.result)))
            .collect(),
    )
}

fn stat_i64(rows: &[Row], f: impl Fn(&StatRecord) -> Option<i64>) -> Column {
    Column::OptI64(rows.iter().map(|r| r.result.window_stats().and_then(&f)).collect())
}

/// A count every integrated instance keeps up to where it ended (a diverged one too, issue
/// 10 item 5); null for instances not integrated.
fn flag_count(rows: &[Row], f: impl Fn(&StatRecord) -> u64) -> Column {
    Column::OptI64(
        rows.iter()
            .map(|r| r.result.stats.as_ref().map(|s| f(s) as i64))
            .collect(),
    )
}

/// The statistics of the issue (item 6) plus flags. Times are absolute, s; a peak's time is
/// the first step reaching it; planets are numbered 1…N. Peaks, minima, drops and recovery
/// are those of completed and stalled instances (a stalled one's up to its stall); the
/// separations and the stall are kept by every integrated instance.
fn push_statistics(t: &mut Table, rows: &[Row]) {
    let dt = |r: &InstanceResult| r.dt;
    let time = |e: Option<Extreme>, r: &InstanceResult| e.map(|e| e.seconds(dt(r)));
    let value = |e: Option<Extreme>| e.map(|e| e.value);
    t.push("peak_sp_force_n", stat(rows, |s, _| value(s.peak_sp)));
    t.push(
        "peak_sp_planet",
        stat_i64(rows, |s| s.peak_sp.map(|e| e.index as i64 + 1)),
    );
    t.push("peak_sp_time_s", stat(rows, |s, r| time(s.peak_sp, r)));
    t.push("peak_pr_force_n", stat(rows, |s, _| value(s.peak_pr)));
    t.push(
        "peak_pr_planet",
        stat_i64(rows, |s| s.peak_pr.map(|e| e.index as i64 + 1)),
    );
    t.push("peak_pr_time_s", stat(rows, |s, r| time(s.peak_pr, r)));
    t.push(
        "dyn_factor_sp",
        stat(rows, |s, r| value(s.peak_sp).map(|v| v / r.static_force)),
    );
    t.push(
        "dyn_factor_pr",
        stat(rows, |s, r| value(s.peak_pr).map(|v| v / r.static_force)),
    );
    t.push("min_motor_speed_rad_s", stat(rows, |s, _| value(s.min_motor_speed)));
    t.push("min_drum_speed_rad_s", stat(rows, |s, _| value(s.min_drum_speed)));
    t.push("motor_speed_drop_rad_s", stat(rows, |s, _| s.motor_speed_drop));
    t.push("drum_speed_drop_rad_s", stat(rows, |s, _| s.drum_speed_drop));
    t.push(
        "motor_recovery_time_s",
        stat(rows, |s, r| s.motor_recovery_steps.map(|k| k as f64 * dt(r))),
    );
    t.push(
        "motor_recovery_censored",
        Column::Bool(
            rows.iter()
                .map(|r| r.result.window_stats().is_some_and(|s| s.recovery_censored))
                .collect(),
        ),
    );
    t.push("peak_motor_torque_nm", stat(rows, |s, _| value(s.peak_motor_torque)));
    t.push("peak_sun_torque_nm", stat(rows, |s, _| value(s.peak_sun_torque)));
    t.push(
        "peak_stator_current_amp_a",
        stat(rows, |s, _| value(s.peak_current_amp)),
    );
    t.push("peak_isd_a", stat(rows, |s, _| value(s.peak_isd)));
    t.push("separations_sp", flag_count(rows, |s| s.separations_sp));
    t.push("separations_pr", flag_count(rows, |s| s.separations_pr));
    t.push("limited_steps", flag_count(rows, |s| s.limited_steps));
    t.push(
        "stalled",
        Column::Bool(rows.iter().map(|r| r.result.stall_step().is_some()).collect()),
    );
    t.push(
        "stall_time_s",
        Column::OptF64(
            rows.iter()
                .map(|r| r.result.stall_step().map(|k| k as f64 * r.result.dt))
                .collect(),
        ),
    );
    let diverged: Vec<Option<i64>> = rows
        .iter()
        .map(|r| match r.result.fate {
            Fate::Diverged { step } => Some(step),
            _ => None,
        })
        .collect();
    t.push("diverged", Column::Bool(diverged.iter().map(|d| d.is_some()).collect()));
    t.push(
        "diverged_time_s",
        Column::OptF64(
            diverged
                .iter()
                .zip(rows)
                .map(|(d, r)| d.map(|k| k as f64 * r.result.dt))
                .collect(),
        ),
    );
    t.push(
        "no_steady_state",
        Column::Bool(rows.iter().map(|r| r.result.fate == Fate::NoSteadyState).collect()),
    );
    push_fates(t, rows);
}

/// `fate` (one of [`Fate::NAMES`]), `invalid` and `invalid_reason` (the broken rule, issue 10
/// item 4), `outside_table` and `outside_table_time_s` (a table motor that left its table).
fn push_fates(t: &mut Table, rows: &[Row]) {
    t.push(
        "fate",
        Column::Utf8(rows.iter().map(|r| r.result.fate.name().to_string()).collect()),
    );
    t.push(
        "invalid",
        Column::Bool(rows.iter().map(|r| r.result.fate == Fate::Invalid).collect()),
    );
    t.push(
        "invalid_reason",
        Column::OptUtf8(
            rows.iter()
                .map(|r| r.result.reason.clone().filter(|_| r.result.fate == Fate::Invalid))
                .collect(),
        ),
    );
    let outside: Vec<Option<f64>> = rows
        .iter()
        .map(|r| match r.result.fate {
            Fate::OutsideTable { step } => Some(step as f64 * r.result.dt),
            _ => None,
        })
        .collect();
    t.push(
        "outside_table",
        Column::Bool(outside.iter().map(Option::is_some).collect()),
    );
    t.push("outside_table_time_s", Column::OptF64(outside));
}

/// `clamped_<signal>` per rainflow signal and tooth group; with tooth damage
/// `damage_<name>`, `damage_<name>_tooth`, `damage_<name>_planet`, `life_h_<name>` for the
/// seven tooth columns; with shaft damage `damage_shaft_{sun,drum}` and their lives. Null for
/// instances without fatigue results (diverged, no steady state).
fn push_fatigue(t: &mut Table, rows: &[Row], config: &FatigueConfig) {
    let records: Vec<Option<&FatigueRecord>> = rows.iter().map(|r| r.result.fatigue.as_ref()).collect();
    let planets = rows.first().map_or(0, |r| r.inputs.records.planets.len());
    for (k, name) in clamped_names(planets).into_iter().enumerate() {
        let col = records.iter().map(|r| r.map(|r| r.clamped[k].1 as i64)).collect();
        t.push(name, Column::OptI64(col));
    }
    if config.tooth.is_some() {
        for (k, name) in TOOTH_DAMAGE_NAMES.iter().enumerate() {
            let worst: Vec<Option<WorstTooth>> = records
                .iter()
                .map(|r| r.and_then(|r| r.tooth_damage).map(|d| d.columns()[k].1))
                .collect();
            let life: Vec<Option<f64>> = records
                .iter()
                .zip(&worst)
                .map(|(r, w)| Some(r.as_ref()?.life_h(w.as_ref()?.damage)))
                .collect();
            t.push(
                format!("damage_{name}"),
                Column::OptF64(worst.iter().map(|w| w.map(|w| w.damage)).collect()),
            );
            t.push(
                format!("damage_{name}_tooth"),
                Column::OptI64(worst.iter().map(|w| w.map(|w| w.tooth as i64)).collect()),
            );
            let planet = worst
                .iter()
                .map(|w| w.and_then(|w| w.planet).map(|p| p as i64 + 1))
                .collect();
            t.push(format!("damage_{name}_planet"), Column::OptI64(planet));
            t.push(format!("life_h_{name}"), Column::OptF64(life));
        }
    }
    if config.shafts.is_some() {
        let shafts: [(&str, ShaftGetter); 2] = [("sun", |d| d.sun), ("drum", |d| d.drum)];
        for (name, get) in shafts {
            let damage: Vec<Option<f64>> = records
                .iter()
                .map(|r| r.and_then(|r| r.shaft_damage.as_ref().map(get)))
                .collect();
            let life = records
                .iter()
                .zip(&damage)
                .map(|(r, d)| Some(r.as_ref()?.life_h((*d)?)))
                .collect();
            t.push(format!("damage_shaft_{name}"), Column::OptF64(damage));
            t.push(format!("life_h_shaft_{name}"), Column::OptF64(life));
        }
    }
}

/// `clamped_<signal>` names in the order of `FatigueRecord::clamped`: meshes, shafts, tooth groups.
fn clamped_names(planets: usize) -> Vec<String> {
    let mut names: Vec<String> = Signal::all(planets as u32)
        .into_iter()
        .map(Signal::clamped_name)
        .collect();
    names.extend(ToothGroup::ALL.map(ToothGroup::clamped_name));
    names
}

/// The seven tooth damage columns' names (`damage_<name>`), in the order of
/// `ToothDamageRecord::columns`.
pub const TOOTH_DAMAGE_NAMES: [&str; 7] = [
    "bending_sun",
    "bending_planet",
    "bending_ring",
    "contact_sun",
    "contact_planet_sunflank",
    "contact_planet_ringflank",
    "contact_ring",
];
