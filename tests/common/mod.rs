//! Shared test fixtures: the MODEL.md §7 baseline design; running the `drumdrive` binary;
//! the relative-error assertion of the numerical tests.
#![allow(dead_code)]

pub mod figures;

use drumdrive::model::design::*;
use drumdrive::model::params::Params;
use drumdrive::model::teeth::ToothRecords;

/// The MODEL.md §7 baseline: d-q motor, fluctuating stiffness, 1 µm form errors, one pulse to
/// twice the load at 1.0–1.1 s.
pub fn baseline_design() -> Design {
    Design {
        motor: MotorDesign {
            model: MotorModel::Dq,
            u: 658.2,
            f: 50.0,
            p: 2,
            rs: 0.036,
            rr: 0.050,
            lls: 1.14e-3,
            llr: 1.14e-3,
            lm: 34.06e-3,
            mk: None,
            sk: None,
            table: None,
        },
        shafts: ShaftsDesign {
            j_mpe: 8.0,
            i_mp: 8.8,
            k_mpe: 1.0e6,
            c_mpe: 1.9e3,
            k_pd: 8.0e6,
            c_pd: 2.8e4,
        },
        drum: DrumDesign { j: 1200.0 },
        planetary: PlanetaryDesign {
            zs: 16,
            zp: 26,
            zr: 68,
            n: 4,
            module: 0.008,
            alpha: 20f64.to_radians(),
            face_width: 0.12,
            eps_sp: Some(1.56),
            eps_pr: Some(1.95),
            k_sp: 2.4e9,
            k_pr: 2.6e9,
            zeta_m: 0.05,
            shape_a: 0.35,
            tip_relief: 0.0,
            gamma_rs: 0.0,
            backlash: None,
            stiffness: StiffnessModel::Fluctuating,
            j_s: 0.05,
            j_p: 0.15,
            j_r: 5.0,
            j_c: 3.0,
            m_p: 28.0,
            k_ring: 1.0e9,
            c_ring: 7.07e3,
        },
        errors: ErrorsDesign {
            f_fa: 1e-6,
            f_pt: 0.0,
            phi: 0.0,
            tooth: vec![],
        },
        load: LoadDesign {
            m0: 70_000.0,
            beta: 0.0,
            a_pick: 0.0,
            n_pick: 0,
            pulse: vec![PulseDesign {
                t: 1.0,
                w: 0.1,
                a: 1.0,
                tau: 0.0,
            }],
        },
    }
}

/// Parameters of `d` with its own tooth errors at step `dt`.
pub fn params(d: &Design, dt: f64) -> Params<f64> {
    Params::new(d, &ToothRecords::from_design(d), dt)
}

/// The baseline made smooth (MODEL.md §9): mean stiffness, zero errors, the circuit motor, no
/// load pulse.
pub fn smooth_design() -> Design {
    let mut d = baseline_design();
    d.motor.model = MotorModel::Circuit;
    d.planetary.stiffness = StiffnessModel::Mean;
    d.errors.f_fa = 0.0;
    d.load.pulse.clear();
    d
}

/// Runs the `drumdrive` binary with `args`.
pub fn drumdrive(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_drumdrive"))
        .args(args)
        .output()
        .unwrap()
}

/// Runs the `drumdrive` binary with `args`, which must succeed (its output in the message if
/// not).
pub fn drumdrive_ok(args: &[&str]) -> std::process::Output {
    let out = drumdrive(args);
    assert!(
        out.status.success(),
        "drumdrive {args:?}:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Asserts `|got − want| ≤ tol·|want|`, naming `what` and both values.
pub fn assert_rel(got: f64, want: f64, tol: f64, what: &str) {
    let err = ((got - want) / want).abs();
    assert!(
        err <= tol,
        "{what}: got {got:e}, want {want:e}, rel. error {err:e} > {tol:e}"
    );
}

/// `text` with each `(from, to)` of `edits` replaced, each `from` asserted present in it
/// (`what` names the text in the message).
pub fn edited(mut text: String, edits: &[(&str, &str)], what: &str) -> String {
    for (from, to) in edits {
        assert!(text.contains(from), "{what} lacks {from:?}");
        text = text.replace(from, to);
    }
    text
}

/// `scenarios/paper-dynamic-loaded.toml` with its pulse moved to 30–35 ms, so that a study
/// window of 20–40 ms holds it: the short drivetrain case of the study tests (append a
/// `[study]`).
pub fn early_pulse_paper_case() -> String {
    std::fs::read_to_string("scenarios/paper-dynamic-loaded.toml")
        .unwrap()
        .replace("t = 1.0 ", "t = 0.03 ")
        .replace("w = 0.1 ", "w = 0.005 ")
}

/// Column `name` of `t` cell by cell as exact text: floats as their bits, nulls as `null`.
pub fn column_text(t: &drumdrive::output::parquet::ReadTable, name: &str) -> Vec<String> {
    let bits = |v: &Option<f64>| v.map_or("null".into(), |x| format!("{:016x}", x.to_bits()));
    if let Ok(v) = t.opt_f64_column(name) {
        return v.iter().map(bits).collect();
    }
    if let Ok(v) = t.opt_i64_column(name) {
        return v.iter().map(|x| format!("{x:?}")).collect();
    }
    if let Ok(v) = t.opt_utf8_column(name) {
        return v.into_iter().map(|x| format!("{x:?}")).collect();
    }
    if let Ok(v) = t.bool_column(name) {
        return v.iter().map(|x| x.to_string()).collect();
    }
    let lists = t.list_f64_column(name).unwrap();
    lists
        .iter()
        .map(|l| {
            l.iter()
                .map(|x| format!("{:016x}", x.to_bits()))
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

/// Every column of the Parquet file at `path` but `skip`, by name, as [`column_text`], with
/// only the rows `keep_row` takes.
pub fn file_text(
    path: &std::path::Path,
    skip: &[&str],
    keep_row: impl Fn(usize) -> bool,
) -> Vec<(String, Vec<String>)> {
    let t = drumdrive::output::parquet::read_table(path).unwrap();
    t.column_names()
        .iter()
        .filter(|n| !skip.contains(n))
        .map(|n| {
            let cells = column_text(&t, n).into_iter().enumerate().filter(|(r, _)| keep_row(*r));
            (n.to_string(), cells.map(|(_, c)| c).collect())
        })
        .collect()
}

/// Window statistics with peak sun–planet force `peak` (N) at step 10 and fixed other peaks,
/// for test backends whose results are made up.
pub fn peak_stats(peak: f64) -> drumdrive::stats::window::StatRecord {
    let extreme = |value: f64| {
        Some(drumdrive::stats::window::Extreme {
            value,
            step: 10,
            frac: 0.0,
            index: 0,
        })
    };
    drumdrive::stats::window::StatRecord {
        steady: None,
        peak_sp: extreme(peak),
        peak_pr: extreme(9e4),
        min_motor_speed: extreme(150.0),
        min_drum_speed: extreme(3.0),
        peak_motor_torque: extreme(5000.0),
        peak_sun_torque: extreme(2e4),
        peak_current_amp: None,
        peak_isd: None,
        motor_speed_drop: None,
        drum_speed_drop: None,
        motor_recovery_steps: None,
        recovery_censored: false,
        separations_sp: 0,
        separations_pr: 0,
        stall_step: None,
        limited_steps: 0,
    }
}

/// A `[fatigue]` section: 64 levels, ranges that hold the paper case's loads, ISO 6336
/// tooth and Goodman shaft S–N curves, Miner elementary.
pub const FATIGUE: &str = r#"
[fatigue]
levels = 64
target_life_h = 1.0e4
[fatigue.range]
mesh_n = [-1.0e4, 3.0e5]
sun_shaft_nm = [-1.0e4, 6.0e4]
drum_shaft_nm = [-1.0e4, 3.0e5]
[fatigue.tooth]
c_f = 2600.0
c_h = 1.9e6
miner = "elementary"
[fatigue.shaft]
sun_shear_per_nm = 2.0e3
drum_shear_per_nm = 4.0e2
k = 5.0
n_knee = 2.0e6
endurance_limit = 2.0e8
ultimate_strength = 1.0e9
"#;
