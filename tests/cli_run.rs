//! `drumdrive run` and `drumdrive modes` end to end through the binary.

mod common;

use common::drumdrive;
use drumdrive::output::parquet::read_table;
use drumdrive::scenario::Scenario;
use std::path::Path;

/// The paper-dynamic scenario with `edits` applied to its text, written to `dir/name`.
fn scenario(dir: &Path, name: &str, edits: &[(&str, &str)]) -> String {
    let path_in = "scenarios/paper-dynamic.toml";
    let text = common::edited(std::fs::read_to_string(path_in).unwrap(), edits, path_in);
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn run_writes_the_time_series_with_its_columns_rows_and_provenance() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(
        dir.path(),
        "short.toml",
        &[
            ("t_end = 2.0", "t_end = 0.01"),
            ("record_every = 1 ", "record_every = 10 "),
        ],
    );
    let out = dir.path().join("out");
    let r = drumdrive(&["run", &sc, "--out", out.to_str().unwrap()]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let t = read_table(&out.join("timeseries.parquet")).unwrap();
    let mut expected: Vec<String> = [
        "t_s",
        "motor_speed_rad_s",
        "drum_speed_rad_s",
        "motor_torque_nm",
        "drum_load_nm",
        "sun_torque_nm",
        "carrier_torque_nm",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    expected.extend((1..=4).map(|n| format!("mesh_force_sp_{n}_n")));
    expected.extend((1..=4).map(|n| format!("mesh_force_pr_{n}_n")));
    for c in [
        "stator_current_a_a",
        "stator_current_d_a",
        "stator_current_q_a",
        "stator_current_amp_a",
        "slip",
    ] {
        expected.push(c.to_string());
    }
    assert_eq!(t.column_names(), expected);
    // 0.01 s of steps dt (500 at the shipped 20 µs) recorded every 10th, plus row 0 at t = 0.
    let dt = Scenario::from_path(Path::new(&sc)).unwrap().run().dt;
    let steps = (0.01 / dt).round() as usize;
    assert_eq!(
        steps % 10,
        0,
        "0.01 s is a whole number of 10-step records at dt = {dt}"
    );
    let ts = t.f64_column("t_s").unwrap();
    assert_eq!(ts.len(), steps / 10 + 1);
    assert_eq!(ts[0], 0.0);
    assert!((ts[steps / 10] - 0.01).abs() < 1e-12 && (ts[1] - 10.0 * dt).abs() < 1e-15);
    // Synchronous start: row 0 runs at synchronous speed with untwisted shafts, so a mesh
    // force comes from the profile error alone: at Φ = 0 pair 1 sits at ξ = 1/ε with error
    // 2 µm·sin(2πξ) < 0, pressed by −e against stiffness kp(ξ).
    assert!((t.f64_column("motor_speed_rad_s").unwrap()[0] - std::f64::consts::PI * 50.0).abs() < 1e-9);
    let xi: f64 = 1.0 / 1.56;
    let k_hat = 2.4e9 / (1.56 * (1.0 - 0.35 / 3.0));
    let kp = k_hat * (1.0 - 0.35 * (2.0 * xi - 1.0).powi(2));
    let expected = kp * -(2e-6 * (std::f64::consts::TAU * xi).sin());
    let f0 = t.f64_column("mesh_force_sp_1_n").unwrap()[0];
    assert!(
        (f0 - expected).abs() < 1e-9 * expected,
        "row-0 mesh force {f0} vs {expected}"
    );
    assert_eq!(t.f64_column("sun_torque_nm").unwrap()[0], 0.0);
    assert_eq!(t.f64_column("drum_load_nm").unwrap()[0], 70_000.0);
    let meta = t.metadata();
    assert_eq!(meta["drumdrive.scenario"], std::fs::read_to_string(&sc).unwrap());
    assert_eq!(meta["drumdrive.version"], env!("CARGO_PKG_VERSION"));
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(stdout.contains("peak sun–planet force"), "{stdout}");
    // An existing output needs --force.
    let again = drumdrive(&["run", &sc, "--out", out.to_str().unwrap()]);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    assert!(drumdrive(&["run", &sc, "--out", out.to_str().unwrap(), "--force"])
        .status
        .success());
}

#[test]
fn kloss_and_table_motors_write_no_current_columns_and_the_circuit_does() {
    let dir = tempfile::tempdir().unwrap();
    for (model, currents) in [("kloss", false), ("circuit", true)] {
        let sc = scenario(
            dir.path(),
            &format!("{model}.toml"),
            &[
                ("t_end = 2.0", "t_end = 0.002"),
                ("model = \"dq\"", &format!("model = \"{model}\"")),
            ],
        );
        let out = dir.path().join(model);
        let r = drumdrive(&["run", &sc, "--out", out.to_str().unwrap()]);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        let t = read_table(&out.join("timeseries.parquet")).unwrap();
        assert_eq!(
            t.column_names().iter().any(|c| c.starts_with("stator_current")),
            currents,
            "{model}"
        );
        assert_eq!(t.column_names().last(), Some(&"slip"));
    }
}

#[test]
fn an_invalid_or_missing_scenario_fails_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let bad = scenario(dir.path(), "bad.toml", &[("zr = 68", "zr = 60")]);
    let out = dir.path().join("out");
    let r = drumdrive(&["run", &bad, "--out", out.to_str().unwrap()]);
    assert!(!r.status.success());
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("planetary.zr") && err.contains("60"), "{err}");
    assert!(!out.exists(), "nothing may be written for an invalid scenario");
    let r = drumdrive(&["run", "no/such/scenario.toml", "--out", out.to_str().unwrap()]);
    assert!(!r.status.success());
    assert!(String::from_utf8_lossy(&r.stderr).contains("no/such/scenario.toml"));
    assert!(!out.exists());
}

#[test]
fn modes_prints_the_frequencies_and_step_limits() {
    let r = drumdrive(&["modes", "scenarios/paper-dynamic.toml"]);
    assert!(r.status.success());
    let s = String::from_utf8_lossy(&r.stdout);
    for needle in ["4846.23", "5376.39", "36.424 Hz", "83.729 µs", "20.635 µs"] {
        assert!(s.contains(needle), "modes output lacks {needle}:\n{s}");
    }
}
