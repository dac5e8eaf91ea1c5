//! Issue 10: command-line misuse is an error, not a silent default. Usage errors (what clap
//! refuses and contradicting options) exit 2 with clap's message naming the option, its
//! value and what is allowed, and write nothing (item 9); shard, thread and chunk counts
//! have upper bounds (item 3).

mod common;

use common::drumdrive;
use std::path::Path;

const SEAM: &str = "scenarios/seam-inclusions.toml";

/// Runs `study` on the seam scenario (2 instances) into `out` with `extra` arguments: it
/// must exit `code` with every part in stderr, and leave `out` absent.
fn study_refused(out: &Path, extra: &[&str], code: i32, parts: &[&str]) {
    let mut args = vec!["study", SEAM, "--out", out.to_str().unwrap(), "--instances", "2"];
    args.extend_from_slice(extra);
    let r = drumdrive(&args);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(code), "drumdrive {args:?}:\n{stderr}");
    for part in parts {
        assert!(stderr.contains(part), "stderr lacks {part:?}:\n{stderr}");
    }
    assert!(!out.exists(), "{} was created", out.display());
}

fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

#[test]
fn threads_zero_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let max = 8 * cores();
    study_refused(
        &dir.path().join("out"),
        &["--threads", "0"],
        2,
        &["'0' for '--threads", &format!("1..={max}")],
    );
}

#[test]
fn threads_above_eight_per_core_are_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let max = 8 * cores();
    for n in [max + 1, 100_000] {
        study_refused(
            &dir.path().join("out"),
            &["--threads", &n.to_string()],
            2,
            &[&format!("'{n}' for '--threads"), "MAX_THREADS_PER_CORE = 8"],
        );
    }
}

#[test]
fn threads_at_eight_per_core_are_accepted() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let max = (8 * cores()).to_string();
    let args = [
        "study",
        SEAM,
        "--out",
        out.to_str().unwrap(),
        "--instances",
        "1",
        "--threads",
        &max,
    ];
    let scenario = std::fs::read_to_string(SEAM)
        .unwrap()
        .replace("t_to = 1.1 ", "t_to = 0.1002 ");
    let sc = dir.path().join("short.toml");
    std::fs::write(&sc, scenario).unwrap();
    let mut args = args.to_vec();
    args[1] = sc.to_str().unwrap();
    common::drumdrive_ok(&args);
}

#[test]
fn chunk_zero_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    study_refused(
        &dir.path().join("out"),
        &["--chunk", "0"],
        2,
        &["'0' for '--chunk", "1..=65536 (MAX_CHUNK)"],
    );
    study_refused(
        &dir.path().join("out"),
        &["--chunk", "18446744073709551615"],
        2,
        &["for '--chunk", "MAX_CHUNK"],
    );
}

#[test]
fn adapter_with_the_cpu_backend_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for backend in [&["--backend", "cpu"][..], &[]] {
        let mut extra = vec!["--adapter", "0"];
        extra.extend_from_slice(backend);
        study_refused(
            &out,
            &extra,
            2,
            &["--adapter 0 names a GPU adapter", "backend is cpu", "--backend gpu"],
        );
    }
    let args = [
        "run",
        "scenarios/paper-dynamic.toml",
        "--out",
        out.to_str().unwrap(),
        "--adapter",
        "x",
    ];
    let r = drumdrive(&args);
    assert_eq!(r.status.code(), Some(2), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(!out.exists());
}

#[test]
fn shard_count_above_the_bound_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    for shard in ["0/18446744073709551615", "0/10001"] {
        study_refused(
            &dir.path().join("out"),
            &["--shard", shard],
            2,
            &[&format!("--shard {shard}"), "N ≤ 10000 (MAX_SHARDS)"],
        );
    }
}

#[test]
fn summarize_does_not_take_a_name_beyond_the_shard_bound_for_a_part() {
    // A part name no drumdrive writes, with N = 2^64 − 1: summarize must not list 2^64 − 1
    // missing parts.
    let dir = tempfile::tempdir().unwrap();
    let instances = dir.path().join("instances");
    std::fs::create_dir_all(&instances).unwrap();
    std::fs::write(instances.join("part-0-of-18446744073709551615.parquet"), b"").unwrap();
    let r = drumdrive(&["summarize", dir.path().to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    // The name is refused as a part name, naming the bound (study::parts).
    assert!(stderr.contains("above MAX_SHARDS = 10000"), "{stderr}");
    assert!(!dir.path().join("summary.parquet").exists());
}
