//! Studies on the CPU reference: the determinism contract (threads, chunks, shards), the
//! `--instances` prefix property, divergence flags, the nominal identity, and
//! `run --study-instance`.

mod common;

use common::drumdrive_ok;
use drumdrive::output::parquet::{read_table, ReadTable};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A small study on the loaded paper case: 20 ms window with one scenario pulse inside.
const STUDY: &str = r#"
[study]
instances = 24
seed = 7
design = "random"
t_from = 0.02
t_to = 0.04
max_compression_m = 1e-3

[study.tolerances]
"planetary.k_sp" = { dist = "normal", rel_sd = 0.05, min = 1.8e9 }
"load.m0" = { dist = "normal", rel_sd = 0.1, min = 50000.0, max = 90000.0 }
"motor.u" = { dist = "uniform", min = 620.0, max = 690.0 }

[study.errors]
grade = 7

[study.inclusions]
rate = 40.0
amplitude = { dist = "lognormal", median = 0.5, gsd = 1.5 }
width = { dist = "uniform", min = 0.002, max = 0.008 }
tau = { dist = "uniform", min = 0.0, max = 0.3 }

[[study.threshold]]
statistic = "peak_sp_force_n"
op = ">"
value = 1.2e5

[[study.threshold]]
statistic = "motor_speed_drop_rad_s"
op = "<"
value = 0.5
"#;

/// The loaded paper scenario with `study` appended and `edits` applied, written to `dir`.
fn scenario(dir: &Path, study: &str, edits: &[(&str, &str)]) -> String {
    let text = common::edited(common::early_pulse_paper_case() + study, edits, "the scenario");
    let path = dir.join("study.toml");
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

/// Every column of `parts`, rows sorted by `instance`, as debug strings of the bits.
fn rows_by_instance(parts: &[PathBuf]) -> (Vec<String>, Vec<Vec<String>>) {
    let tables: Vec<ReadTable> = parts.iter().map(|p| read_table(p).unwrap()).collect();
    let names: Vec<String> = tables[0].column_names().iter().map(|s| s.to_string()).collect();
    let mut rows: Vec<(i64, Vec<String>)> = Vec::new();
    for t in &tables {
        assert_eq!(t.column_names(), tables[0].column_names(), "parts have one schema");
        let ids = t.i64_column("instance").unwrap();
        let cols: Vec<Vec<String>> = names.iter().map(|n| cells(t, n)).collect();
        for (r, id) in ids.iter().enumerate() {
            rows.push((*id, cols.iter().map(|c| c[r].clone()).collect()));
        }
    }
    rows.sort_by_key(|(id, _)| *id);
    (names, rows.into_iter().map(|(_, r)| r).collect())
}

/// A column's cells as exact text (f64 as bit patterns).
fn cells(t: &ReadTable, name: &str) -> Vec<String> {
    use arrow::datatypes::DataType;
    let bits = |v: f64| format!("{:016x}", v.to_bits());
    match t.data_type(name).unwrap() {
        DataType::Float64 => t
            .opt_f64_column(name)
            .unwrap()
            .iter()
            .map(|v| v.map_or("null".into(), bits))
            .collect(),
        DataType::Int64 => t
            .opt_i64_column(name)
            .unwrap()
            .iter()
            .map(|v| format!("{v:?}"))
            .collect(),
        DataType::Boolean => t.bool_column(name).unwrap().iter().map(|v| v.to_string()).collect(),
        DataType::Utf8 => t
            .opt_utf8_column(name)
            .unwrap()
            .into_iter()
            .map(|v| v.unwrap_or_else(|| "null".into()))
            .collect(),
        _ => t
            .list_f64_column(name)
            .unwrap()
            .iter()
            .map(|l| l.iter().map(|&v| bits(v)).collect::<Vec<_>>().join(","))
            .collect(),
    }
}

fn file_bits(path: &Path) -> Vec<Vec<String>> {
    let t = read_table(path).unwrap();
    t.column_names().iter().map(|n| cells(&t, n)).collect()
}

fn run_study(sc: &str, out: &Path, extra: &[&str]) {
    let mut args = vec!["study", sc, "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    drumdrive_ok(&args);
}

#[test]
fn rows_and_summaries_are_bit_identical_for_threads_chunks_and_shards() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), STUDY, &[]);
    let base = dir.path().join("one");
    run_study(&sc, &base, &["--threads", "1", "--chunk", "5"]);
    let reference = rows_by_instance(&[base.join("instances/part-0-of-1.parquet")]);
    assert_eq!(reference.1.len(), 24);
    for (name, extra) in [
        ("two-threads", vec!["--threads", "2", "--chunk", "5"]),
        ("chunk-16", vec!["--threads", "2", "--chunk", "16"]),
    ] {
        let out = dir.path().join(name);
        run_study(&sc, &out, &extra);
        assert_eq!(
            rows_by_instance(&[out.join("instances/part-0-of-1.parquet")]),
            reference,
            "{name}"
        );
        for f in ["summary.parquet", "exceedance.parquet", "sensitivity.parquet"] {
            assert_eq!(file_bits(&out.join(f)), file_bits(&base.join(f)), "{name}: {f}");
            assert_eq!(
                read_table(&out.join(f)).unwrap().metadata(),
                read_table(&base.join(f)).unwrap().metadata()
            );
        }
    }
    let sharded = dir.path().join("sharded");
    for k in 0..3 {
        run_study(&sc, &sharded, &["--shard", &format!("{k}/3"), "--threads", "2"]);
    }
    assert!(!sharded.join("summary.parquet").exists(), "a shard writes no summary");
    drumdrive_ok(&["summarize", sharded.to_str().unwrap()]);
    let parts: Vec<PathBuf> = (0..3)
        .map(|k| sharded.join(format!("instances/part-{k}-of-3.parquet")))
        .collect();
    assert_eq!(rows_by_instance(&parts), reference, "3 shards");
    for f in ["summary.parquet", "exceedance.parquet", "sensitivity.parquet"] {
        assert_eq!(file_bits(&sharded.join(f)), file_bits(&base.join(f)), "sharded {f}");
        assert_eq!(
            read_table(&sharded.join(f)).unwrap().metadata(),
            read_table(&base.join(f)).unwrap().metadata()
        );
    }
    // Provenance on every file.
    let meta = read_table(&parts[1]).unwrap().metadata().clone();
    for key in [
        "scenario",
        "version",
        "git_commit",
        "backend",
        "precision",
        "dt_s",
        "seed",
        "design",
        "instances",
        "rng",
        "shard",
        "study_id",
    ] {
        assert!(
            meta.contains_key(&format!("drumdrive.{key}")),
            "missing drumdrive.{key}"
        );
    }
    assert_eq!(meta["drumdrive.shard"], "1/3");
    assert_eq!(meta["drumdrive.seed"], "7");
    assert_eq!(meta["drumdrive.instances"], "24");
}

#[test]
fn summarize_refuses_missing_or_foreign_parts() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), STUDY, &[("instances = 24", "instances = 6")]);
    let out = dir.path().join("s");
    run_study(&sc, &out, &["--shard", "0/2"]);
    let r = Command::new(env!("CARGO_BIN_EXE_drumdrive"))
        .args(["summarize", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!r.status.success());
    assert!(
        String::from_utf8_lossy(&r.stderr).contains("missing"),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    let other = scenario(
        dir.path(),
        STUDY,
        &[("instances = 24", "instances = 6"), ("seed = 7", "seed = 8")],
    );
    run_study(&other, &out, &["--shard", "1/2"]);
    let r = Command::new(env!("CARGO_BIN_EXE_drumdrive"))
        .args(["summarize", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!r.status.success());
    assert!(
        String::from_utf8_lossy(&r.stderr).contains("study id"),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    // An existing part needs --force.
    let r = Command::new(env!("CARGO_BIN_EXE_drumdrive"))
        .args(["study", &other, "--out", out.to_str().unwrap(), "--shard", "1/2"])
        .output()
        .unwrap();
    assert!(!r.status.success() && String::from_utf8_lossy(&r.stderr).contains("--force"));
}

#[test]
fn instances_prefix_gives_the_first_rows_of_the_full_study() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), STUDY, &[]);
    let (full, part) = (dir.path().join("full"), dir.path().join("part"));
    run_study(&sc, &full, &[]);
    run_study(&sc, &part, &["--instances", "10"]);
    let (names, all) = rows_by_instance(&[full.join("instances/part-0-of-1.parquet")]);
    let (names10, first) = rows_by_instance(&[part.join("instances/part-0-of-1.parquet")]);
    assert_eq!(names, names10);
    assert_eq!(first, all[..10].to_vec());
}

#[test]
fn study_instance_reproduces_its_row() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), STUDY, &[]);
    let out = dir.path().join("study");
    run_study(&sc, &out, &[]);
    let one = dir.path().join("one");
    drumdrive_ok(&["run", &sc, "--out", one.to_str().unwrap(), "--study-instance", "13"]);
    let (names, rows) = rows_by_instance(&[out.join("instances/part-0-of-1.parquet")]);
    let (names1, row) = rows_by_instance(&[one.join("run_stats.parquet")]);
    assert_eq!(names, names1);
    assert_eq!(row[0], rows[13]);
    let series = read_table(&one.join("timeseries.parquet")).unwrap();
    let t = series.f64_column("t_s").unwrap();
    assert!((t.last().unwrap() - 0.04).abs() < 1e-12, "the time series runs to t_to");
}

#[test]
fn diverging_instances_are_flagged_and_excluded() {
    let dir = tempfile::tempdir().unwrap();
    // A bound at the median peak compression (peak force over the mean stiffness) makes
    // about half the instances diverge.
    let sc = scenario(dir.path(), STUDY, &[]);
    let free = dir.path().join("free");
    run_study(&sc, &free, &[]);
    let mut peaks: Vec<f64> = read_table(&free.join("instances/part-0-of-1.parquet"))
        .unwrap()
        .opt_f64_column("peak_sp_force_n")
        .unwrap()
        .into_iter()
        .flatten()
        .collect();
    peaks.sort_by(f64::total_cmp);
    let bound = peaks[peaks.len() / 2] / 2.4e9;
    let sc = scenario(
        dir.path(),
        STUDY,
        &[("max_compression_m = 1e-3", &format!("max_compression_m = {bound:e}"))],
    );
    let out = dir.path().join("s");
    run_study(&sc, &out, &[]);
    let t = read_table(&out.join("instances/part-0-of-1.parquet")).unwrap();
    let diverged = t.bool_column("diverged").unwrap();
    let time = t.opt_f64_column("diverged_time_s").unwrap();
    let peak = t.opt_f64_column("peak_sp_force_n").unwrap();
    let n_div = diverged.iter().filter(|&&d| d).count();
    assert!(
        n_div > 0 && n_div < diverged.len(),
        "{n_div} of {} diverged",
        diverged.len()
    );
    for i in 0..diverged.len() {
        assert_eq!(diverged[i], time[i].is_some(), "instance {i}");
        assert_eq!(
            diverged[i],
            peak[i].is_none(),
            "instance {i}: diverged rows have null statistics"
        );
    }
    let s = read_table(&out.join("summary.parquet")).unwrap();
    let names = s.utf8_column("statistic").unwrap();
    let k = names.iter().position(|n| n == "peak_sp_force_n").unwrap();
    assert_eq!(s.i64_column("n_null").unwrap()[k] as usize, n_div);
    assert_eq!(s.i64_column("count").unwrap()[k] as usize, diverged.len() - n_div);
    let e = read_table(&out.join("exceedance.parquet")).unwrap();
    let (kk, n) = (e.i64_column("k").unwrap()[0], e.i64_column("n").unwrap()[0]);
    assert_eq!(n as usize, diverged.len() - n_div);
    let conservative = e.opt_f64_column("p_conservative").unwrap()[0].unwrap();
    assert_eq!(conservative, (kk + n_div as i64) as f64 / diverged.len() as f64);
}

#[test]
fn without_spread_every_row_equals_the_nominal_run() {
    let dir = tempfile::tempdir().unwrap();
    let flat = r#"
[study]
instances = 4
seed = 1
design = "random"
t_from = 0.02
t_to = 0.04

[study.tolerances]
"planetary.k_sp" = { dist = "normal", sd = 0.0 }
"#;
    let sc = scenario(dir.path(), flat, &[("f_fa = 1.0e-6", "f_fa = 0.0")]);
    let out = dir.path().join("s");
    run_study(&sc, &out, &[]);
    let (names, rows) = rows_by_instance(&[out.join("instances/part-0-of-1.parquet")]);
    let stats_from = names.iter().position(|n| n == "peak_sp_force_n").unwrap();
    let nominal = dir.path().join("nominal");
    drumdrive_ok(&["run", &sc, "--out", nominal.to_str().unwrap(), "--study-instance", "0"]);
    let (_, reference) = rows_by_instance(&[nominal.join("run_stats.parquet")]);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(
            r[stats_from..],
            reference[0][stats_from..],
            "instance {i} differs from the nominal run"
        );
    }
    // And the nominal run's statistics equal an integration of the scenario's own design.
    use drumdrive::backends::cpu::run::integrate_series;
    use drumdrive::integration::SeriesCase;
    use drumdrive::model::initial::initial_state;
    use drumdrive::scenario::Scenario;
    use drumdrive::stats::window::Window;
    let s = Scenario::from_path(Path::new(&sc)).unwrap();
    let p = s.params();
    // The study's window 0.02–0.04 s on the scenario's grid (1000–2000 steps at 20 µs).
    let (from, to) = ((0.02 / p.dt).round() as i64, (0.04 / p.dt).round() as i64);
    let w = Window::new(from, to, p.dt);
    let case = SeriesCase {
        params: p.clone(),
        initial: initial_state(&p, s.run().start).unwrap(),
        steps: to as u64,
        record_every: None,
        window: w,
        max_compression: 1e-3,
        fatigue: None,
    };
    let stats = integrate_series::<f64>(&case, &mut |_| {}).stats;
    let peak = read_table(&out.join("instances/part-0-of-1.parquet"))
        .unwrap()
        .opt_f64_column("peak_sp_force_n")
        .unwrap();
    assert_eq!(peak[0], stats.peak_sp.map(|e| e.value));
}
