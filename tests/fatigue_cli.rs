//! Fatigue spectra end to end: `run` and `study` write `spectra.parquet`, damage and life
//! columns, B10 lives and target-life exceedance; shards sum to the unsharded spectra.

mod common;

use common::{drumdrive_ok, FATIGUE};
use drumdrive::output::parquet::{read_table, ReadTable};
use std::path::Path;
use std::process::Command;

const STUDY: &str = r#"
[study]
instances = 6
seed = 3
design = "random"
t_from = 0.02
t_to = 0.05
[study.tolerances]
"load.m0" = { dist = "normal", rel_sd = 0.1, min = 50000.0, max = 90000.0 }
[study.errors]
grade = 7
"#;

fn scenario(dir: &Path, extra: &str) -> String {
    let mut text = std::fs::read_to_string("scenarios/paper-dynamic-loaded.toml").unwrap();
    text = text
        .replace("t = 1.0 ", "t = 0.03 ")
        .replace("w = 0.1 ", "w = 0.01 ")
        .replace("t_end = 2.0", "t_end = 0.05");
    text.push_str(extra);
    let path = dir.join("fatigue.toml");
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

fn spectra_cycles(t: &ReadTable, signal: &str) -> f64 {
    let s = t.utf8_column("signal").unwrap();
    let c = t.f64_column("cycles").unwrap();
    s.iter().zip(c).filter(|(n, _)| *n == signal).map(|(_, c)| c).sum()
}

#[test]
fn run_writes_spectra_with_per_tooth_rows_and_metadata() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), FATIGUE);
    let out = dir.path().join("run");
    let r = drumdrive_ok(&["run", &sc, "--out", out.to_str().unwrap()]);
    let t = read_table(&out.join("spectra.parquet")).unwrap();
    let names = [
        "signal",
        "kind",
        "range_level",
        "range_lo",
        "range_hi",
        "mean_level2",
        "mean_lo",
        "mean_hi",
        "cycles",
        "cycles_per_hour",
    ];
    assert_eq!(t.column_names(), names);
    assert!(
        t.f64_column("cycles").unwrap().iter().all(|&c| c > 0.0),
        "non-zero rows only"
    );
    let signals = t.utf8_column("signal").unwrap();
    for s in [
        "sp_force_1",
        "pr_force_4",
        "sun_shaft_torque",
        "drum_shaft_torque",
        "tooth_sun",
        "tooth_planet_ringflank",
        "tooth_ring",
    ] {
        assert!(signals.iter().any(|x| x == s), "no rows for {s}");
    }
    assert!(
        signals.iter().any(|x| x.starts_with("tooth_sun_")),
        "per-tooth rows in run"
    );
    // 0.05 s at the 36.4 Hz mesh frequency: about 1.8 engagements end per sun–planet mesh, so
    // about 7 over the four planets.
    let sun = spectra_cycles(&t, "tooth_sun");
    assert!((4.0..12.0).contains(&sun), "sun engagements {sun}");
    let meta = t.metadata();
    assert_eq!(meta["drumdrive.fatigue.L"], "64");
    let dt = drumdrive::scenario::Scenario::from_path(Path::new(&sc))
        .unwrap()
        .run()
        .dt;
    assert!((meta["drumdrive.fatigue.window_s"].parse::<f64>().unwrap() - (0.05 - dt)).abs() < 1e-12);
    assert!(meta.contains_key("drumdrive.fatigue.range.mesh_n"));
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(stdout.contains("damage_bending_sun"), "{stdout}");
}

#[test]
fn study_adds_damage_lives_b10_and_target_life_and_shards_sum_to_the_whole() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), &format!("{FATIGUE}{STUDY}"));
    let whole = dir.path().join("whole");
    drumdrive_ok(&["study", &sc, "--out", whole.to_str().unwrap()]);
    let rows = read_table(&whole.join("instances/part-0-of-1.parquet")).unwrap();
    for c in [
        "damage_bending_sun",
        "damage_bending_sun_tooth",
        "damage_contact_planet_ringflank_planet",
        "life_h_contact_ring",
        "damage_shaft_sun",
        "life_h_shaft_drum",
        "clamped_sp_force_1",
        "clamped_tooth_sun",
    ] {
        assert!(rows.column_names().contains(&c), "no column {c}");
    }
    let damage = rows.opt_f64_column("damage_contact_sun").unwrap();
    let life = rows.opt_f64_column("life_h_contact_sun").unwrap();
    for (d, l) in damage.iter().zip(&life) {
        let (d, l) = (d.unwrap(), l.unwrap());
        assert!(d > 0.0, "elementary Miner gives damage below the knee too");
        assert!((l - 0.03 / (3600.0 * d)).abs() < 1e-9 * l, "life = window / (3600·D)");
    }
    let summary = read_table(&whole.join("summary.parquet")).unwrap();
    let stats = summary.utf8_column("statistic").unwrap();
    let k = stats
        .iter()
        .position(|s| s == "life_h_contact_sun")
        .expect("lives join the summary");
    let b10 = summary.opt_f64_column("b10").unwrap()[k].unwrap();
    let mut sorted: Vec<f64> = life.iter().flatten().cloned().collect();
    sorted.sort_by(f64::total_cmp);
    assert_eq!(
        b10,
        sorted[0] + 0.5 * (sorted[1] - sorted[0]),
        "type-7 10 % quantile of 6 lives"
    );
    let exceed = read_table(&whole.join("exceedance.parquet")).unwrap();
    let names = exceed.utf8_column("statistic").unwrap();
    let k = names
        .iter()
        .position(|s| s == "life_h_contact_sun")
        .expect("target life adds a threshold");
    let below = life.iter().flatten().filter(|&&l| l < 1.0e4).count() as i64;
    assert_eq!(exceed.i64_column("k").unwrap()[k], below);
    assert_eq!(exceed.utf8_column("op").unwrap()[k], "<");
    // Two shards and summarize give the same spectra.
    let split = dir.path().join("split");
    for k in 0..2 {
        drumdrive_ok(&[
            "study",
            &sc,
            "--out",
            split.to_str().unwrap(),
            "--shard",
            &format!("{k}/2"),
        ]);
    }
    drumdrive_ok(&["summarize", split.to_str().unwrap()]);
    let a = read_table(&whole.join("spectra.parquet")).unwrap();
    let b = read_table(&split.join("spectra.parquet")).unwrap();
    for c in ["signal", "kind"] {
        assert_eq!(a.utf8_column(c).unwrap(), b.utf8_column(c).unwrap());
    }
    for c in ["range_level", "mean_level2"] {
        assert_eq!(a.i64_column(c).unwrap(), b.i64_column(c).unwrap());
    }
    for c in ["cycles", "cycles_per_hour", "range_lo", "mean_hi"] {
        assert_eq!(a.f64_column(c).unwrap(), b.f64_column(c).unwrap(), "{c}");
    }
    assert_eq!(a.metadata()["drumdrive.fatigue.instances"], "6");
}

#[test]
fn damage_from_a_window_inside_the_start_transient_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), FATIGUE);
    let text = std::fs::read_to_string(&sc)
        .unwrap()
        .replace("start = \"loaded\"", "start = \"synchronous\"");
    std::fs::write(&sc, text).unwrap();
    let r = Command::new(env!("CARGO_BIN_EXE_drumdrive"))
        .args(["run", &sc, "--out", dir.path().join("o").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!r.status.success());
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("transient"), "{err}");
}
