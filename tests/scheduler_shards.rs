//! Issue 15 item 1: `--shard auto` takes K from the scheduler's array task
//! (`SLURM_ARRAY_TASK_ID`, or Kubernetes' `JOB_COMPLETION_INDEX`) and N from `--shards` or
//! `DRUMDRIVE_SHARDS`, so that an array of tasks writes the parts `summarize` joins.

use drumdrive::output::parquet::read_table;
use std::path::Path;
use std::process::{Command, Output};

/// `drumdrive args` with exactly the scheduler variables `vars` set.
fn drumdrive(args: &[&str], vars: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_drumdrive"));
    c.args(args);
    for v in ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX", "DRUMDRIVE_SHARDS"] {
        c.env_remove(v);
    }
    for (k, v) in vars {
        c.env(k, v);
    }
    c.output().unwrap()
}

fn ok(args: &[&str], vars: &[(&str, &str)]) {
    let o = drumdrive(args, vars);
    assert!(
        o.status.success(),
        "{args:?} {vars:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn study(dir: &Path) -> String {
    let mut text = std::fs::read_to_string("scenarios/gpu-validate.toml").unwrap();
    text = text.replace("instances = 256", "instances = 9");
    let path = dir.join("study.toml");
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

fn summary(dir: &Path) -> Vec<Option<f64>> {
    read_table(&dir.join("summary.parquet"))
        .unwrap()
        .opt_f64_column("mean")
        .unwrap()
}

#[test]
fn array_tasks_write_the_parts_of_their_index() {
    let dir = tempfile::tempdir().unwrap();
    let sc = study(dir.path());
    let (whole, slurm, k8s) = (
        dir.path().join("whole"),
        dir.path().join("slurm"),
        dir.path().join("k8s"),
    );
    ok(&["study", &sc, "--out", whole.to_str().unwrap()], &[]);
    // Slurm: tasks 2, 0, 1 of --shards 3 (any order, as resubmitted tasks run).
    for k in ["2", "0", "1"] {
        let args = [
            "study",
            &sc,
            "--out",
            slurm.to_str().unwrap(),
            "--shard",
            "auto",
            "--shards",
            "3",
        ];
        ok(&args, &[("SLURM_ARRAY_TASK_ID", k)]);
        assert!(slurm.join(format!("instances/part-{k}-of-3.parquet")).is_file());
    }
    ok(&["summarize", slurm.to_str().unwrap()], &[]);
    assert_eq!(summary(&slurm), summary(&whole));
    // Kubernetes: the index with DRUMDRIVE_SHARDS.
    for k in ["0", "1"] {
        let args = ["study", &sc, "--out", k8s.to_str().unwrap(), "--shard", "auto"];
        ok(&args, &[("JOB_COMPLETION_INDEX", k), ("DRUMDRIVE_SHARDS", "2")]);
    }
    ok(&["summarize", k8s.to_str().unwrap()], &[]);
    assert_eq!(summary(&k8s), summary(&whole));
}

#[test]
fn auto_outside_an_array_or_without_n_is_an_error_naming_the_variables() {
    let dir = tempfile::tempdir().unwrap();
    let sc = study(dir.path());
    let out = dir.path().join("out");
    let fails = |extra: &[&str], vars: &[(&str, &str)], want: &str| {
        let mut args = vec!["study", sc.as_str(), "--out", out.to_str().unwrap(), "--shard", "auto"];
        args.extend_from_slice(extra);
        let o = drumdrive(&args, vars);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want), "{args:?} {vars:?}: {err}");
        assert!(!out.exists(), "nothing written");
    };
    fails(
        &["--shards", "3"],
        &[],
        "neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is set",
    );
    fails(&[], &[("SLURM_ARRAY_TASK_ID", "1")], "--shards N or DRUMDRIVE_SHARDS=N");
    fails(
        &["--shards", "3"],
        &[("SLURM_ARRAY_TASK_ID", "3")],
        "SLURM_ARRAY_TASK_ID = 3 is not below the 3 shards",
    );
    let o = drumdrive(
        &[
            "study",
            &sc,
            "--out",
            out.to_str().unwrap(),
            "--shard",
            "0/2",
            "--shards",
            "2",
        ],
        &[],
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("--shards 2 is read with --shard auto only"));
}
