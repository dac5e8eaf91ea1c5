//! Issue 15 items 2 and 3: a study task that a scheduler runs again (`--resume`) finds its
//! shard complete and leaves it untouched, refuses another study's part, removes what a
//! killed task left and redoes an incomplete shard, and stops at a temp that a live task
//! still holds; without a terminal the progress is plain lines, `--quiet` silences them,
//! and `--dry-run` estimates and writes nothing.

mod common;

use common::{drumdrive, drumdrive_ok, early_pulse_paper_case};
use std::fs::File;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

/// The loaded paper case with a 20 ms study window holding its pulse (2000 steps per
/// instance), `instances` instances, seed `seed`, M0 toleranced by 10 %, and `tail` appended.
fn scenario(dir: &Path, name: &str, instances: u64, seed: u64, tail: &str) -> String {
    let mut text = early_pulse_paper_case();
    text.push_str(&format!(
        r#"
[study]
instances = {instances}
seed = {seed}
design = "random"
t_from = 0.02
t_to = 0.04
max_compression_m = 1e-3

[study.tolerances]
"load.m0" = {{ dist = "normal", rel_sd = 0.1, min = 50000.0, max = 90000.0 }}

[[study.threshold]]
statistic = "peak_sp_force_n"
op = ">"
value = 1.05e5
{tail}"#
    ));
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A file's bytes and modification time.
fn snapshot(path: &Path) -> (Vec<u8>, SystemTime) {
    (
        std::fs::read(path).unwrap(),
        std::fs::metadata(path).unwrap().modified().unwrap(),
    )
}

/// The dot-temps in `dir`.
fn temps(dir: &Path) -> Vec<PathBuf> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().ends_with(".tmp"))
        .collect();
    found.sort();
    found
}

#[test]
fn resume_leaves_a_complete_shard_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "s", 24, 7, "");
    let out = dir.path().join("out");
    let out = out.to_str().unwrap();
    drumdrive_ok(&["study", &s, "--out", out, "--shard", "1/4", "--threads", "1"]);
    let part = Path::new(out).join("instances/part-1-of-4.parquet");
    let before = snapshot(&part);
    std::thread::sleep(Duration::from_millis(50));
    let again = drumdrive_ok(&["study", &s, "--out", out, "--shard", "1/4", "--resume"]);
    let said = text(&again.stdout);
    assert!(said.starts_with("shard 1/4 is complete in "), "{said}");
    assert!(said.contains("(6 instances, 1/4 cpu f64 ("), "{said}");
    assert!(said.trim_end().ends_with("nothing to do"), "{said}");
    assert_eq!(snapshot(&part), before, "the complete part was rewritten");
    // Not a progress line: nothing was integrated.
    assert!(
        !text(&again.stderr).contains("instance-steps/s"),
        "{}",
        text(&again.stderr)
    );
}

#[test]
fn resume_of_an_unsharded_study_writes_only_missing_summaries() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "s", 12, 7, "");
    let out = dir.path().join("out");
    let o = out.to_str().unwrap();
    drumdrive_ok(&["study", &s, "--out", o, "--threads", "1"]);
    let part = out.join("instances/part-0-of-1.parquet");
    let (part_before, summary_before) = (snapshot(&part), std::fs::read(out.join("summary.parquet")).unwrap());
    std::fs::remove_file(out.join("summary.parquet")).unwrap();
    let again = drumdrive_ok(&["study", &s, "--out", o, "--resume", "--threads", "1"]);
    assert!(
        text(&again.stdout).contains("is complete in") && text(&again.stdout).contains("wrote its missing summaries"),
        "{}",
        text(&again.stdout)
    );
    assert_eq!(snapshot(&part), part_before);
    assert_eq!(std::fs::read(out.join("summary.parquet")).unwrap(), summary_before);
}

#[test]
fn resume_refuses_the_part_of_another_study() {
    let dir = tempfile::tempdir().unwrap();
    let seven = scenario(dir.path(), "seven", 24, 7, "");
    let eight = scenario(dir.path(), "eight", 24, 8, "");
    let out = dir.path().join("out");
    let out = out.to_str().unwrap();
    drumdrive_ok(&["study", &seven, "--out", out, "--shard", "0/4", "--threads", "1"]);
    let part = Path::new(out).join("instances/part-0-of-4.parquet");
    let before = snapshot(&part);
    let other = drumdrive(&["study", &eight, "--out", out, "--shard", "0/4", "--resume"]);
    assert_eq!(other.status.code(), Some(1));
    let err = text(&other.stderr);
    assert!(err.contains("part-0-of-4.parquet belongs to study "), "{err}");
    assert!(err.contains("not to this one"), "{err}");
    assert_eq!(snapshot(&part), before);
}

#[test]
fn resume_redoes_a_part_that_is_not_its_shards() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "s", 24, 7, "");
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for d in [&a, &b] {
        drumdrive_ok(&[
            "study",
            &s,
            "--out",
            d.to_str().unwrap(),
            "--shard",
            "2/4",
            "--threads",
            "1",
        ]);
    }
    drumdrive_ok(&[
        "study",
        &s,
        "--out",
        a.to_str().unwrap(),
        "--shard",
        "3/4",
        "--threads",
        "1",
    ]);
    // Shard 3's rows under shard 2's name: the same study, but not shard 2's instances.
    std::fs::copy(
        a.join("instances/part-3-of-4.parquet"),
        a.join("instances/part-2-of-4.parquet"),
    )
    .unwrap();
    let redo = drumdrive_ok(&["study", &s, "--out", a.to_str().unwrap(), "--shard", "2/4", "--resume"]);
    let err = text(&redo.stderr);
    assert!(err.contains("resume: shard 2/4 was incomplete ("), "{err}");
    assert!(err.contains("integrated it again"), "{err}");
    assert_eq!(
        std::fs::read(a.join("instances/part-2-of-4.parquet")).unwrap(),
        std::fs::read(b.join("instances/part-2-of-4.parquet")).unwrap()
    );
}

#[test]
fn resume_after_a_killed_task_removes_its_temp_and_integrates_the_shard() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "s", 4000, 7, "");
    let out = dir.path().join("out");
    let o = out.to_str().unwrap();
    let mut task = std::process::Command::new(env!("CARGO_BIN_EXE_drumdrive"))
        .args([
            "study",
            &s,
            "--out",
            o,
            "--shard",
            "0/2",
            "--threads",
            "1",
            "--chunk",
            "64",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let instances = out.join("instances");
    let start = Instant::now();
    while !instances.exists() || temps(&instances).is_empty() {
        assert!(start.elapsed() < Duration::from_secs(60), "the task wrote no temp");
        assert!(
            task.try_wait().unwrap().is_none(),
            "the task ended before it was killed"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    task.kill().unwrap(); // SIGKILL: no clean-up
    task.wait().unwrap();
    let left = temps(&instances);
    assert_eq!(left.len(), 1, "{left:?}");
    let resumed = drumdrive_ok(&["study", &s, "--out", o, "--shard", "0/2", "--resume", "--threads", "2"]);
    let err = text(&resumed.stderr);
    assert!(err.contains(&format!("resume: removed {}", left[0].display())), "{err}");
    assert!(temps(&instances).is_empty());
    let fresh = dir.path().join("fresh");
    drumdrive_ok(&[
        "study",
        &s,
        "--out",
        fresh.to_str().unwrap(),
        "--shard",
        "0/2",
        "--threads",
        "2",
    ]);
    assert_eq!(
        std::fs::read(instances.join("part-0-of-2.parquet")).unwrap(),
        std::fs::read(fresh.join("instances/part-0-of-2.parquet")).unwrap()
    );
}

#[test]
fn resume_stops_at_a_temp_that_a_live_task_holds() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "s", 24, 7, "");
    let out = dir.path().join("out");
    std::fs::create_dir_all(out.join("instances")).unwrap();
    let temp = out.join("instances/.part-1-of-4.parquet.node7.4242.0.tmp");
    let held = File::create(&temp).unwrap();
    held.try_lock().unwrap();
    let refused = drumdrive(&[
        "study",
        &s,
        "--out",
        out.to_str().unwrap(),
        "--shard",
        "1/4",
        "--resume",
    ]);
    assert_eq!(refused.status.code(), Some(1));
    let err = text(&refused.stderr);
    assert!(err.contains("is locked by a task still writing it"), "{err}");
    assert!(err.contains("node7.4242.0"), "{err}");
    assert!(temp.exists(), "a live task's temp was removed");
    assert!(!out.join("instances/part-1-of-4.parquet").exists());
    drop(held);
    drumdrive_ok(&[
        "study",
        &s,
        "--out",
        out.to_str().unwrap(),
        "--shard",
        "1/4",
        "--resume",
    ]);
    assert!(!temp.exists());
    assert!(out.join("instances/part-1-of-4.parquet").exists());
}

#[test]
fn resume_is_refused_for_a_stopped_study_and_with_force() {
    let dir = tempfile::tempdir().unwrap();
    let stop = "\n[study.stop]\nround = 8\nmax_instances = 32\nrel_half_width = 0.5\n";
    let s = scenario(dir.path(), "s", 24, 7, stop);
    let out = dir.path().join("out");
    let refused = drumdrive(&["study", &s, "--out", out.to_str().unwrap(), "--resume"]);
    assert_eq!(refused.status.code(), Some(1), "{}", text(&refused.stderr));
    assert!(
        text(&refused.stderr).contains("--resume: a study with [study.stop]"),
        "{}",
        text(&refused.stderr)
    );
    let plain = scenario(dir.path(), "plain", 24, 7, "");
    let both = drumdrive(&["study", &plain, "--out", out.to_str().unwrap(), "--resume", "--force"]);
    assert_eq!(both.status.code(), Some(2));
    assert!(!out.exists());
}

#[test]
fn without_a_terminal_progress_is_a_plain_line_and_quiet_silences_it() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "s", 24, 7, "");
    let out = dir.path().join("out");
    let piped = drumdrive_ok(&[
        "study",
        &s,
        "--out",
        out.to_str().unwrap(),
        "--shard",
        "1/4",
        "--threads",
        "1",
    ]);
    let err = text(&piped.stderr);
    let last = err.lines().last().unwrap_or_default();
    assert!(
        last.starts_with("study shard 1/4: 6 of 6 instances (100.0 %), "),
        "{err}"
    );
    assert!(last.contains(" instance-steps/s, elapsed 0:00:"), "{err}");
    assert!(last.ends_with("eta 0:00:00"), "{err}");
    // No bar escapes on a pipe.
    assert!(!err.contains('\u{1b}'), "{err:?}");

    let quiet_dir = dir.path().join("quiet");
    let quiet = drumdrive_ok(&[
        "study",
        &s,
        "--out",
        quiet_dir.to_str().unwrap(),
        "--quiet",
        "--threads",
        "1",
    ]);
    assert_eq!(text(&quiet.stderr), "");
    assert_eq!(text(&quiet.stdout), "");
    assert!(quiet_dir.join("summary.parquet").exists());

    let unsharded = drumdrive_ok(&[
        "study",
        &s,
        "--out",
        dir.path().join("all").to_str().unwrap(),
        "--threads",
        "1",
    ]);
    let said = text(&unsharded.stdout);
    assert!(said.contains("P(peak_sp_force_n > 105000) = "), "{said}");

    let run_out = dir.path().join("run");
    let run = drumdrive_ok(&["run", &s, "--out", run_out.to_str().unwrap()]);
    let err = text(&run.stderr);
    assert!(
        err.lines()
            .last()
            .unwrap_or_default()
            .starts_with("run: 100000 of 100000 steps (100.0 %), "),
        "{err}"
    );
    let quiet_run = drumdrive_ok(&["run", &s, "--out", run_out.to_str().unwrap(), "--force", "--quiet"]);
    assert_eq!(text(&quiet_run.stderr) + &text(&quiet_run.stdout), "");
}

#[test]
fn dry_run_estimates_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "s", 24, 7, "");
    let out = dir.path().join("out");
    let dry = drumdrive_ok(&[
        "study",
        &s,
        "--out",
        out.to_str().unwrap(),
        "--shard",
        "1/3",
        "--dry-run",
        "--threads",
        "1",
    ]);
    let said = text(&dry.stdout);
    let lines: Vec<&str> = said.lines().collect();
    assert_eq!(lines.len(), 3, "{said}");
    assert!(lines[0].starts_with("dry run of study "), "{said}");
    assert!(
        lines[0].ends_with(", shard 1/3: 8 instances × 2000 steps = 1.6000e4 instance-steps"),
        "{said}"
    );
    assert!(
        lines[1].starts_with("probe: 4 instances × 2000 steps on cpu f64: "),
        "{said}"
    );
    assert!(
        lines[2].starts_with("estimated time: ") && lines[2].ends_with("nothing written"),
        "{said}"
    );
    assert!(!out.exists(), "a dry run wrote {}", out.display());
    // It checks what the study would check: an existing part without --force.
    drumdrive_ok(&[
        "study",
        &s,
        "--out",
        out.to_str().unwrap(),
        "--shard",
        "1/3",
        "--threads",
        "1",
    ]);
    let refused = drumdrive(&[
        "study",
        &s,
        "--out",
        out.to_str().unwrap(),
        "--shard",
        "1/3",
        "--dry-run",
    ]);
    assert_eq!(refused.status.code(), Some(1));
    assert!(
        text(&refused.stderr).contains("already exists"),
        "{}",
        text(&refused.stderr)
    );
}
