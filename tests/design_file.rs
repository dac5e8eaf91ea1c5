//! Issue 13 item 3: `drumdrive study SCENARIO --design FILE` places the instances by a table
//! written elsewhere (here by Rust code, not pyarrow), Parquet or CSV; the other inputs are
//! drawn as under `random`; the file's hash enters the study id; shards and summarize work;
//! and every bad file is refused with its row and column.

mod common;

use common::{column_text, drumdrive, drumdrive_ok, early_pulse_paper_case};
use drumdrive::output::parquet::{read_table, write_table, Column, ReadTable, Table};
use std::path::{Path, PathBuf};

/// The loaded paper case with a 20 ms window, tolerances on M0 (superseded by the designs
/// below) and on k_sp (still drawn), grade-7 tooth errors; `design` as given.
fn scenario(dir: &Path, design: &str) -> String {
    let mut text = early_pulse_paper_case();
    text.push_str(&format!(
        r#"
[study]
instances = 5
seed = 3
design = "{design}"
t_from = 0.02
t_to = 0.04
max_compression_m = 1e-3

[study.tolerances]
"load.m0" = {{ dist = "normal", rel_sd = 0.1, min = 50000.0, max = 90000.0 }}
"planetary.k_sp" = {{ dist = "normal", rel_sd = 0.05, min = 1.8e9 }}

[study.errors]
grade = 7

[[study.threshold]]
statistic = "peak_sp_force_n"
op = ">"
value = 1.0e5
"#
    ));
    let path = dir.join(format!("{design}.toml"));
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

const M0: [f64; 5] = [60000.0, 65000.0, 70000.0, 75000.0, 80000.0];
const U: [f64; 5] = [640.0, 650.0, 660.0, 670.0, 680.0];

/// The design as Parquet, written by drumdrive's own writer.
fn parquet_design(dir: &Path, m0: &[f64]) -> PathBuf {
    let mut t = Table::new();
    t.push("load.m0", Column::F64(m0.to_vec()));
    t.push("motor.u", Column::F64(U.to_vec()));
    let path = dir.join(format!("design-{}.parquet", m0[0]));
    write_table(&path, t, &[], true).unwrap();
    path
}

/// The same design as CSV, rows shuffled and numbered by an `instance` column.
fn csv_design(dir: &Path) -> PathBuf {
    let mut text = String::from("\"instance\",\"motor.u\",\"load.m0\"\n");
    for i in [3, 0, 4, 1, 2] {
        text.push_str(&format!("{i}, {}, {}\n", U[i], M0[i]));
    }
    let path = dir.join("design.csv");
    std::fs::write(&path, text).unwrap();
    path
}

fn run(sc: &str, out: &Path, extra: &[&str]) {
    let mut args = vec!["study", sc, "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    drumdrive_ok(&args);
}

fn rows(out: &Path) -> ReadTable {
    read_table(&out.join("instances/part-0-of-1.parquet")).unwrap()
}

#[test]
fn the_design_places_its_columns_and_the_rest_is_drawn_as_under_random() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), "random");
    let (by_file, random) = (dir.path().join("file"), dir.path().join("random"));
    let file = parquet_design(dir.path(), &M0);
    run(&sc, &by_file, &["--design", file.to_str().unwrap()]);
    run(&sc, &random, &[]);
    let (t, r) = (rows(&by_file), rows(&random));
    assert_eq!(t.i64_column("instance").unwrap(), vec![0, 1, 2, 3, 4]);
    assert_eq!(t.f64_column("in_load_m0_nm").unwrap(), M0.to_vec());
    assert_eq!(t.f64_column("in_motor_u_v").unwrap(), U.to_vec());
    // k_sp and the tooth errors are the random study's, instance for instance.
    for c in ["in_planetary_k_sp_n_m", "in_err_sun_f_pt"] {
        assert_eq!(column_text(&t, c), column_text(&r, c), "{c}");
    }
    // The placed values are what was integrated: the results differ from those of the
    // random study, whose M0 and U were drawn.
    assert_ne!(column_text(&t, "peak_sp_force_n"), column_text(&r, "peak_sp_force_n"));
    // The CSV of the same design, shuffled with an instance column: the same rows.
    let csv = dir.path().join("csv");
    run(&sc, &csv, &["--design", csv_design(dir.path()).to_str().unwrap()]);
    let c = rows(&csv);
    for name in t.column_names() {
        assert_eq!(column_text(&t, name), column_text(&c, name), "{name}");
    }
    // The file's hash enters the study id: another value, another study.
    let id = |out: &Path| rows(out).metadata()["drumdrive.study_id"].clone();
    let other = dir.path().join("other");
    let mut m0 = M0;
    m0[4] = 80001.0;
    run(
        &sc,
        &other,
        &["--design", parquet_design(dir.path(), &m0).to_str().unwrap()],
    );
    assert_ne!(id(&other), id(&by_file));
    assert_ne!(id(&random), id(&by_file));
    assert!(rows(&by_file).metadata()["drumdrive.scenario"].contains("fnv1a64"));
}

#[test]
fn a_sharded_design_study_summarizes_to_the_unsharded_one() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), "random");
    let file = parquet_design(dir.path(), &M0);
    let (whole, split) = (dir.path().join("whole"), dir.path().join("split"));
    run(&sc, &whole, &["--design", file.to_str().unwrap()]);
    for k in 0..2 {
        run(
            &sc,
            &split,
            &["--design", file.to_str().unwrap(), "--shard", &format!("{k}/2")],
        );
    }
    drumdrive_ok(&["summarize", split.to_str().unwrap()]);
    let t = |p: PathBuf| column_text(&read_table(&p).unwrap(), "mean");
    assert_eq!(t(split.join("summary.parquet")), t(whole.join("summary.parquet")));
}

#[test]
fn bad_designs_are_refused_naming_row_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), "random");
    let out = dir.path().join("out");
    let fails = |sc: &str, file: &Path, extra: &[&str], want: &[&str]| {
        let mut args = vec![
            "study",
            sc,
            "--out",
            out.to_str().unwrap(),
            "--design",
            file.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = drumdrive(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} should fail");
        for w in want {
            assert!(err.contains(w), "{w:?} not in {err}");
        }
        assert!(!out.exists(), "nothing is written");
    };
    let csv = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let good = parquet_design(dir.path(), &M0);
    fails(&sc, &good, &["--instances", "3"], &["--instances", "--design"]);
    fails(
        &sc,
        &csv("unknown.csv", "load.m0,planetary.nonsense\n60000,1\n"),
        &[],
        &["unknown.csv", "column \"planetary.nonsense\"", "not a real parameter"],
    );
    fails(
        &sc,
        &csv("nan.csv", "load.m0\n60000\n61000\nNaN\n"),
        &[],
        &["row 2, column \"load.m0\"", "must be finite"],
    );
    fails(
        &sc,
        &csv("negative.csv", "load.m0\n-1\n"),
        &[],
        &["row 0, column \"load.m0\"", "outside the physical range"],
    );
    fails(
        &sc,
        &csv("short.csv", "load.m0,motor.u\n60000,640\n61000\n"),
        &[],
        &["row 1: 1 values, the header names 2 columns"],
    );
    fails(
        &sc,
        &csv("twice.csv", "instance,load.m0\n0,60000\n0,61000\n"),
        &[],
        &["row 1, column \"instance\"", "each of 0 … 1 once"],
    );
    fails(
        &sc,
        &csv("word.csv", "load.m0\nsixty\n"),
        &[],
        &["row 0, column \"load.m0\": \"sixty\" is not a number"],
    );
    fails(
        &scenario(dir.path(), "lhs"),
        &good,
        &[],
        &["study.design", "must be \"random\" with a design file"],
    );
}

#[test]
fn a_design_instance_replays_with_its_file() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), "random");
    let file = parquet_design(dir.path(), &M0);
    let out = dir.path().join("study");
    run(&sc, &out, &["--design", file.to_str().unwrap()]);
    let one = dir.path().join("one");
    let args = [
        "run",
        &sc,
        "--out",
        one.to_str().unwrap(),
        "--study-instance",
        "3",
        "--design",
    ];
    drumdrive_ok(&[&args[..], &[file.to_str().unwrap()]].concat());
    let (study, replay) = (rows(&out), read_table(&one.join("run_stats.parquet")).unwrap());
    assert_eq!(replay.column_names(), study.column_names());
    for name in study.column_names() {
        assert_eq!(
            column_text(&replay, name),
            [column_text(&study, name)[3].clone()],
            "{name}"
        );
    }
    assert_eq!(replay.f64_column("in_load_m0_nm").unwrap(), vec![M0[3]]);
}
