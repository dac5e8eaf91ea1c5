//! The short text tables the commands print: the window statistics of a run and its fatigue
//! damages (`run`), the modes and step limits (`modes`).
//! Plain strings, so that the command line only prints them.

use crate::fatigue::record::FatigueRecord;
use crate::model::modes::ModeReport;
use crate::stats::window::{Extreme, StatRecord, Window};

/// The short table of a run: steady values before the window, drops and peaks with their
/// times, recovery, separations and stall (step `dt`, s).
pub fn window_report(s: &StatRecord, w: Window, dt: f64) -> String {
    let mut out: Vec<String> = Vec::new();
    let time = |e: Option<Extreme>| e.map_or("-".to_string(), |e| format!("{:.6}", e.seconds(dt)));
    let value = |e: Option<Extreme>| e.map_or("-".to_string(), |e| format!("{:.3}", e.value));
    out.push(format!(
        "window {:.6}–{:.6} s; steady reference {:.6}–{:.6} s",
        w.n_from as f64 * dt,
        w.n_to as f64 * dt,
        w.n_pre as f64 * dt,
        w.n_from as f64 * dt
    ));
    if let Some(st) = s.steady {
        out.push("steady before the window:".to_string());
        out.push(format!(
            "  motor speed        {:>14.4} rad/s ({:.2} rpm)",
            st.motor_speed,
            st.motor_speed * 60.0 / std::f64::consts::TAU
        ));
        out.push(format!(
            "  drum speed         {:>14.5} rad/s ({:.3} rpm)",
            st.drum_speed,
            st.drum_speed * 60.0 / std::f64::consts::TAU
        ));
        out.push(format!("  motor torque       {:>14.2} N·m", st.motor_torque));
        out.push(format!("  sun torque         {:>14.1} N·m", st.sun_torque));
        out.push(format!(
            "  sun–planet force   {:>14.1} N (mean over planets)",
            st.sp_force
        ));
        out.push(format!(
            "  planet–ring force  {:>14.1} N (mean over planets)",
            st.pr_force
        ));
        if s.peak_current_amp.is_some() {
            out.push(format!(
                "  stator current     {:>14.2} A amplitude, isd {:.2} A",
                st.current_amp, st.isd
            ));
        }
    }
    out.push(format!("{:<22} {:>16} {:>12}", "in the window", "value", "time, s"));
    let row = |name: &str, e: Option<Extreme>| format!("{:<22} {:>16} {:>12}", name, value(e), time(e));
    out.push(row("min motor speed", s.min_motor_speed));
    out.push(row("min drum speed", s.min_drum_speed));
    if let Some(d) = s.motor_speed_drop {
        out.push(format!("{:<22} {:>16.4} rad/s", "motor speed drop", d));
    }
    if let Some(d) = s.drum_speed_drop {
        out.push(format!("{:<22} {:>16.5} rad/s", "drum speed drop", d));
    }
    out.push(row("peak sun–planet force", s.peak_sp));
    out.push(row("peak planet–ring force", s.peak_pr));
    out.push(row("peak motor torque", s.peak_motor_torque));
    out.push(row("peak sun torque", s.peak_sun_torque));
    if s.peak_current_amp.is_some() {
        out.push(row("peak stator current", s.peak_current_amp));
        out.push(row("peak isd", s.peak_isd));
    }
    out.push(match s.motor_recovery_steps {
        Some(k) => format!("{:<22} {:>16.6} s", "motor recovery", k as f64 * dt),
        None => format!("{:<22} {:>16}", "motor recovery", "not within the window"),
    });
    out.push(format!(
        "separations            {} sun–planet, {} planet–ring",
        s.separations_sp, s.separations_pr
    ));
    out.push(match s.stall_step {
        Some(k) => format!(
            "STALL: slip beyond the breakdown slip at {:.6} s; the integration stopped there",
            k as f64 * dt
        ),
        None => "no stall".to_string(),
    });
    out.join("\n")
}

/// The damages and lives of a fatigue record, one line per tooth column and shaft.
pub fn damage_report(record: &FatigueRecord) -> String {
    let mut out: Vec<String> = Vec::new();
    if let Some(d) = &record.tooth_damage {
        for (name, w) in d.columns() {
            out.push(format!(
                "damage_{name:<26} {:>12.4e}  life {:>12.4e} h",
                w.damage,
                record.life_h(w.damage)
            ));
        }
    }
    if let Some(d) = &record.shaft_damage {
        out.push(format!(
            "damage_shaft_sun {:.4e}, damage_shaft_drum {:.4e}",
            d.sun, d.drum
        ));
    }
    out.join("\n")
}

/// The natural frequencies, mesh frequency and step limits of `r`, and the scenario's step
/// `dt` (s).
pub fn modes_report(r: &ModeReport, dt: f64) -> String {
    let mut out = vec![
        "Natural frequencies of the linearised mechanics (MODEL.md §9), Hz".to_string(),
        format!("{:>4} {:>14} {:>18}", "mode", "mean stiffness", "stiffest instant"),
    ];
    for (i, (m, s)) in r.mean_hz.iter().zip(&r.stiffest_hz).enumerate() {
        out.push(format!("{:>4} {:>14.2} {:>18.2}", i + 1, m, s));
    }
    out.push(match r.mesh_frequency_hz {
        Some(f) => format!("mesh frequency at the loaded steady speed: {f:.3} Hz"),
        None => "mesh frequency: no loaded steady state (base load above breakdown)".to_string(),
    });
    out.push(format!(
        "largest stable RK4 step: {:.3} µs (2√2/ωmax at the stiffest instant)",
        r.dt.max_stable_s * 1e6
    ));
    out.push(format!(
        "recommended step: {:.3} µs (1/10 of the shortest period at mean stiffness: the baseline's \
         peak forces within 0.3 % and speed drop within 0.1 % of converged, MODEL.md §10)",
        r.dt.recommended_s * 1e6
    ));
    out.push(format!("scenario step: {:.3} µs", dt * 1e6));
    out.join("\n")
}
