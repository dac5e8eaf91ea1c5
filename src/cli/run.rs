//! `drumdrive run SCENARIO --out DIR [--study-instance K]`: the library's
//! [`crate::run`], with a progress bar and the short table of what it found.

use super::progress::steps_bar;
use crate::backends::Backend;
use crate::fatigue::record::FatigueRecord;
use crate::run::{replay_instance, run_scenario, RunReport};
use crate::scenario::Scenario;
use crate::stats::window::{Extreme, StatRecord, Window};
use crate::study::execute::study_scenario;
use std::path::Path;

/// `drumdrive run SCENARIO`.
pub fn run(path: &Path, out: &Path, force: bool, backend: &dyn Backend) -> anyhow::Result<()> {
    let scenario = Scenario::from_path(path)?;
    let bar = steps_bar(scenario.steps());
    let report = run_scenario(&scenario, out, force, backend, &mut |k| bar.set_position(k));
    bar.finish_and_clear();
    let report = report?;
    let dt = scenario.run().dt;
    let output = report.output.as_ref().expect("a run integrates");
    print_summary(&output.stats, report.window, dt);
    println!(
        "wrote {} ({} rows, {} backend, {})",
        report.timeseries.as_ref().expect("a run writes its series").display(),
        output.series.len(),
        backend.name(),
        backend.precision().name()
    );
    print_fatigue(&report);
    Ok(())
}

/// `drumdrive run SCENARIO --study-instance K`: instance K of the study exactly, with its
/// time series and `run_stats.parquet` (its study row, bit-equal on the CPU).
pub fn run_study_instance(
    path: &Path,
    out: &Path,
    force: bool,
    k: u64,
    instances: Option<u64>,
    backend: &dyn Backend,
) -> anyhow::Result<()> {
    if backend.name() != "cpu" {
        anyhow::bail!("--study-instance reproduces a row of the CPU reference: use --backend cpu");
    }
    let scenario = study_scenario(path, instances)?;
    let report = replay_instance(&scenario, k, out, force, backend)?;
    if let Some(output) = &report.output {
        print_summary(&output.stats, report.window, scenario.run().dt);
    }
    print_fatigue(&report);
    let (stats_path, row) = report.study_row.as_ref().expect("a replay writes its row");
    println!("instance {k}: {:?}; wrote {}", row.result.fate, stats_path.display());
    Ok(())
}

/// The damages and lives of a run with fatigue, and the spectra file.
fn print_fatigue(report: &RunReport) {
    let (Some(path), Some(record)) = (&report.spectra, report.output.as_ref().and_then(|o| o.fatigue.as_ref())) else {
        return;
    };
    print_damage(record);
    println!("wrote {}", path.display());
}

fn print_damage(record: &FatigueRecord) {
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
