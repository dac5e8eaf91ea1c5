//! `drumdrive run SCENARIO --out DIR`.

use super::backend::Backend;
use super::progress::steps_bar;
use super::study;
use crate::backends::cpu::run::{default_window, run_case, Case, Fate, DEFAULT_MAX_COMPRESSION};
use crate::fatigue::record::{FatigueConfig, FatigueRecord};
use crate::model::initial::initial_state;
use crate::output::parquet::{write_table, Column, Table};
use crate::output::spectra_table::SpectraTotals;
use crate::output::timeseries::TimeSeries;
use crate::scenario::Scenario;
use crate::stats::window::{Extreme, StatRecord, Window};
use crate::study::outcome::integrate_instance;
use crate::study::plan::StudyPlan;
use crate::study::rows::{self, Row};
use anyhow::Context;
use std::path::Path;

/// What a run produced, from either backend.
struct Outcome {
    fate: Fate,
    series: TimeSeries,
    stats: StatRecord,
    fatigue: Option<FatigueRecord>,
}

pub fn run(path: &Path, out: &Path, force: bool, backend: &Backend) -> anyhow::Result<()> {
    let scenario = Scenario::from_path(path)?;
    let params = scenario.params();
    let steps = scenario.steps();
    let fatigue = scenario
        .fatigue()
        .map(|f| f.config().expect("validated with the scenario"));
    let window = default_window(&params, steps);
    let initial = initial_state(&params, scenario.run().start)?;
    let record_every = scenario.run().record_every;
    let target = out.join("timeseries.parquet");
    refuse_existing(&[&target, &out.join("spectra.parquet")], force)?;
    let bar = steps_bar(steps);
    let outcome = match backend {
        Backend::Cpu => {
            let case = Case {
                params: &params,
                initial,
                steps,
                record_every: Some(record_every),
                window,
                max_compression: DEFAULT_MAX_COMPRESSION,
                // Without a study window, fatigue covers steps 1 … n_end (rows 1… of the series).
                fatigue: fatigue.as_ref().map(|c| (c, Window::new(1, steps as i64, params.dt))),
            };
            let o = run_case::<f64>(&case, &mut |k| bar.set_position(k))?;
            Outcome {
                fate: o.fate,
                stats: o.stats.finish(),
                series: o.series,
                fatigue: o.fatigue,
            }
        }
        Backend::Gpu { runner, .. } => {
            let o = runner.run_series(
                &params,
                &initial,
                steps,
                record_every,
                window,
                DEFAULT_MAX_COMPRESSION,
                fatigue.as_ref(),
            )?;
            let mut series = TimeSeries::new(params.planets, params.motor.has_currents);
            o.rows.iter().for_each(|r| series.push(r));
            Outcome {
                fate: o.fate,
                series,
                stats: o.stats,
                fatigue: o.fatigue,
            }
        }
    };
    bar.finish_and_clear();
    if let Fate::Diverged { step } = outcome.fate {
        anyhow::bail!(
            "the integration diverged at t = {:.6} s (step {step}); nothing written",
            step as f64 * params.dt
        );
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let meta = metadata(&scenario, backend);
    write_table(&target, table(&outcome.series), &meta, force)?;
    print_summary(&outcome.stats, window, params.dt);
    println!(
        "wrote {} ({} rows, {} backend, {})",
        target.display(),
        outcome.series.len(),
        backend.name(),
        backend.precision()
    );
    if let (Some(config), Some(record)) = (fatigue, &outcome.fatigue) {
        write_spectra(out, config, record, &meta, force)?;
    }
    Ok(())
}

/// Fails when one of `paths` exists and `force` is not given.
pub(super) fn refuse_existing(paths: &[&Path], force: bool) -> anyhow::Result<()> {
    match paths.iter().find(|p| p.exists()) {
        Some(p) if !force => anyhow::bail!("{} exists; pass --force to replace it", p.display()),
        _ => Ok(()),
    }
}

/// `DIR/spectra.parquet` of one instance, with per-tooth rows; prints its damages.
fn write_spectra(
    out: &Path,
    config: FatigueConfig,
    record: &FatigueRecord,
    meta: &[(String, String)],
    force: bool,
) -> anyhow::Result<()> {
    let mut totals = SpectraTotals::new(config, record.window_s, true);
    totals.add(record);
    let mut meta = meta.to_vec();
    meta.extend(totals.metadata());
    let path = out.join("spectra.parquet");
    write_table(&path, totals.table(), &meta, force)?;
    if let Some(d) = &record.tooth_damage {
        for (name, w) in d.columns() {
            println!(
                "damage_{name:<26} {:>12.4e}  life {:>12.4e} h",
                w.damage,
                record.life_h(w.damage)
            );
        }
    }
    if let Some(d) = &record.shaft_damage {
        println!("damage_shaft_sun {:.4e}, damage_shaft_drum {:.4e}", d.sun, d.drum);
    }
    println!("wrote {}", path.display());
    Ok(())
}

/// `drumdrive run SCENARIO --study-instance K`: instance K of the study exactly, with its time
/// series and `run_stats.parquet` (its study row, bit-equal on the CPU).
pub fn run_study_instance(
    path: &Path,
    out: &Path,
    force: bool,
    k: u64,
    instances: Option<u64>,
    backend: &Backend,
) -> anyhow::Result<()> {
    if !matches!(backend, Backend::Cpu) {
        anyhow::bail!("--study-instance reproduces a row of the CPU reference: use --backend cpu");
    }
    let scenario = study::resolved_scenario(path, instances)?;
    let plan = StudyPlan::new(&scenario)?;
    if k >= plan.instances() {
        anyhow::bail!(
            "--study-instance {k}: the study has instances 0…{}",
            plan.instances() - 1
        );
    }
    let how = plan.integration();
    let inputs = plan.inputs(k)?;
    let (series_path, stats_path) = (out.join("timeseries.parquet"), out.join("run_stats.parquet"));
    refuse_existing(&[&series_path, &stats_path, &out.join("spectra.parquet")], force)?;
    let (result, output) = integrate_instance::<f64>(&inputs, &how, Some(scenario.run().record_every))?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let meta = study::provenance(&scenario, backend).metadata(&format!("instance {k}"));
    if let Some(output) = &output {
        write_table(&series_path, table(&output.series), &meta, force)?;
        print_summary(&output.stats.finish(), output.stats.window, scenario.run().dt);
    }
    if let (Some(config), Some(record)) = (how.fatigue, &result.fatigue) {
        write_spectra(out, config, record, &meta, force)?;
    }
    let row = Row { inputs, result };
    write_table(
        &stats_path,
        rows::table(std::slice::from_ref(&row), plan.scalar_columns(), how.fatigue.as_ref()),
        &meta,
        force,
    )?;
    println!("instance {k}: {:?}; wrote {}", row.result.fate, stats_path.display());
    Ok(())
}

/// Provenance written into every file's key-value metadata.
pub fn metadata(scenario: &Scenario, backend: &Backend) -> Vec<(String, String)> {
    let mut meta = vec![
        ("drumdrive.scenario".into(), scenario.text().to_string()),
        ("drumdrive.version".into(), env!("CARGO_PKG_VERSION").to_string()),
        ("drumdrive.backend".into(), backend.name().to_string()),
        ("drumdrive.precision".into(), backend.precision().to_string()),
        ("drumdrive.dt_s".into(), format!("{:e}", scenario.run().dt)),
        ("drumdrive.git_commit".into(), env!("DRUMDRIVE_GIT_COMMIT").to_string()),
    ];
    meta.extend(backend.metadata());
    meta
}

fn table(series: &TimeSeries) -> Table {
    let mut t = Table::new();
    for (name, data) in series.columns() {
        t.push(name, Column::F64(data.to_vec()));
    }
    t
}

/// The short table: steady values before the first pulse, drops and peaks with their times.
fn print_summary(s: &StatRecord, w: Window, dt: f64) {
    let time = |e: Option<Extreme>| e.map_or("-".to_string(), |e| format!("{:.6}", e.step as f64 * dt));
    let value = |e: Option<Extreme>| e.map_or("-".to_string(), |e| format!("{:.3}", e.value));
    println!(
        "window {:.6}–{:.6} s; steady reference {:.6}–{:.6} s",
        w.n_from as f64 * dt,
        w.n_to as f64 * dt,
        w.n_pre as f64 * dt,
        w.n_from as f64 * dt
    );
    if let Some(st) = s.steady {
        println!("steady before the window:");
        println!(
            "  motor speed        {:>14.4} rad/s ({:.2} rpm)",
            st.motor_speed,
            st.motor_speed * 60.0 / std::f64::consts::TAU
        );
        println!(
            "  drum speed         {:>14.5} rad/s ({:.3} rpm)",
            st.drum_speed,
            st.drum_speed * 60.0 / std::f64::consts::TAU
        );
        println!("  motor torque       {:>14.2} N·m", st.motor_torque);
        println!("  sun torque         {:>14.1} N·m", st.sun_torque);
        println!("  sun–planet force   {:>14.1} N (mean over planets)", st.sp_force);
        println!("  planet–ring force  {:>14.1} N (mean over planets)", st.pr_force);
        if s.peak_current_amp.is_some() {
            println!(
                "  stator current     {:>14.2} A amplitude, isd {:.2} A",
                st.current_amp, st.isd
            );
        }
    }
    println!("{:<22} {:>16} {:>12}", "in the window", "value", "time, s");
    let row = |name: &str, e: Option<Extreme>| println!("{:<22} {:>16} {:>12}", name, value(e), time(e));
    row("min motor speed", s.min_motor_speed);
    row("min drum speed", s.min_drum_speed);
    if let Some(d) = s.motor_speed_drop {
        println!("{:<22} {:>16.4} rad/s", "motor speed drop", d);
    }
    if let Some(d) = s.drum_speed_drop {
        println!("{:<22} {:>16.5} rad/s", "drum speed drop", d);
    }
    row("peak sun–planet force", s.peak_sp);
    row("peak planet–ring force", s.peak_pr);
    row("peak motor torque", s.peak_motor_torque);
    row("peak sun torque", s.peak_sun_torque);
    if s.peak_current_amp.is_some() {
        row("peak stator current", s.peak_current_amp);
        row("peak isd", s.peak_isd);
    }
    match s.motor_recovery_steps {
        Some(k) => println!("{:<22} {:>16.6} s", "motor recovery", k as f64 * dt),
        None => println!("{:<22} {:>16}", "motor recovery", "not within the window"),
    }
    println!(
        "separations            {} sun–planet, {} planet–ring",
        s.separations_sp, s.separations_pr
    );
    match s.stall_step {
        Some(k) => println!("STALL: slip beyond the breakdown slip at {:.6} s", k as f64 * dt),
        None => println!("no stall"),
    }
}
