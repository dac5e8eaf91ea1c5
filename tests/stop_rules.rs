//! Issue 13 item 1: a study with `[study.stop]` runs in rounds and stops when every rule
//! holds; its rows and summaries are those of the fixed study of the count it reached; it
//! keeps its rounds in `stop.parquet`; and what cannot work is refused with the reason.

mod common;

use common::{drumdrive, drumdrive_ok, early_pulse_paper_case, file_text};
use drumdrive::output::parquet::read_table;
use std::path::{Path, PathBuf};

/// The loaded paper case with a 20 ms study window holding its (moved) pulse, M0 toleranced
/// by 10 %, the threshold `peak_sp_force_n > 1.05e5` (p ≈ 0.15), and `tail` appended
/// (`[study.stop]` and whatever else).
fn scenario(dir: &Path, name: &str, instances: u64, tail: &str) -> String {
    let mut text = early_pulse_paper_case();
    text.push_str(&format!(
        r#"
[study]
instances = {instances}
seed = 7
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

const STOP: &str = "
[study.stop]
rel_half_width = 0.5
max_instances = 400
round = 16
";

fn study(sc: &str, out: &Path, extra: &[&str]) -> String {
    let mut args = vec!["study", sc, "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    String::from_utf8_lossy(&drumdrive_ok(&args).stdout).into_owned()
}

fn part(out: &Path) -> PathBuf {
    out.join("instances/part-0-of-1.parquet")
}

#[test]
fn a_stopped_study_is_the_fixed_study_of_the_count_it_reached() {
    let dir = tempfile::tempdir().unwrap();
    let stopped = dir.path().join("stopped");
    let stdout = study(&scenario(dir.path(), "stop", 24, STOP), &stopped, &[]);
    let rounds = read_table(&stopped.join("stop.parquet")).unwrap();
    let n = rounds.i64_column("n").unwrap();
    let met = rounds.bool_column("met").unwrap();
    let rel = rounds.opt_f64_column("rel_half_width").unwrap();
    let reached = *n.last().unwrap();
    // Rounds of 16; it stopped at the first round at which the rule held, before the maximum.
    assert_eq!(n, (1..=n.len() as i64).map(|r| 16 * r).collect::<Vec<_>>());
    assert!(reached < 400, "it should stop early: {n:?}");
    assert_eq!(met.iter().filter(|&&m| m).count(), 1);
    assert!(*met.last().unwrap() && rel.last().unwrap().unwrap() <= 0.5);
    assert!(rel[..rel.len() - 1].iter().all(|r| r.unwrap() > 0.5), "{rel:?}");
    assert!(
        rounds.opt_f64_column("cov").unwrap().iter().all(Option::is_none),
        "a rule not given is null"
    );
    assert!(
        stdout.contains(&format!("at {reached} instances: every rule holds")),
        "{stdout}"
    );
    // The fixed study of that count: the same rows and the same summaries.
    let fixed = dir.path().join("fixed");
    study(&scenario(dir.path(), "fixed", reached as u64, ""), &fixed, &[]);
    assert_eq!(
        file_text(&part(&stopped), &[], |_| true),
        file_text(&part(&fixed), &[], |_| true)
    );
    for f in [
        "summary.parquet",
        "exceedance.parquet",
        "categories.parquet",
        "sensitivity.parquet",
    ] {
        assert_eq!(
            file_text(&stopped.join(f), &[], |_| true),
            file_text(&fixed.join(f), &[], |_| true),
            "{f}"
        );
    }
    // The files record the count reached; the ids differ (the scenario has [study.stop]).
    let meta = |p: &Path| read_table(p).unwrap().metadata().clone();
    let (m_stopped, m_fixed) = (meta(&part(&stopped)), meta(&part(&fixed)));
    assert_eq!(m_stopped["drumdrive.instances"], reached.to_string());
    assert_ne!(m_stopped["drumdrive.study_id"], m_fixed["drumdrive.study_id"]);
    // summarize accepts the stopped study as complete and writes the same summary.
    let before = file_text(&stopped.join("summary.parquet"), &[], |_| true);
    drumdrive_ok(&["summarize", stopped.to_str().unwrap()]);
    assert_eq!(file_text(&stopped.join("summary.parquet"), &[], |_| true), before);
    assert!(stopped.join("stop.parquet").is_file(), "summarize keeps the rounds");
}

#[test]
fn a_rule_that_cannot_hold_runs_to_max_instances() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let tail = "
[study.stop]
abs_half_width = 0.001
mean_rel_half_width = 0.5
statistics = [\"peak_sp_force_n\"]
max_instances = 40
round = 16
";
    let stdout = study(&scenario(dir.path(), "long", 24, tail), &out, &[]);
    let rounds = read_table(&out.join("stop.parquet")).unwrap();
    // Rounds end at 16, 32, and the maximum, 40.
    assert_eq!(rounds.i64_column("n").unwrap(), vec![16, 32, 40]);
    assert!(rounds.bool_column("met").unwrap().iter().all(|m| !m));
    let mean_rule = rounds.opt_f64_column("mean_rel_half_width").unwrap();
    assert!(
        mean_rule.iter().all(|v| v.unwrap() < 0.5),
        "the mean rule holds: {mean_rule:?}"
    );
    assert!(stdout.contains("reached max_instances = 40 after round 3"), "{stdout}");
    assert_eq!(read_table(&part(&out)).unwrap().num_rows(), 40);
}

#[test]
fn what_cannot_stop_is_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let fails = |sc: &str, extra: &[&str], want: &[&str]| {
        let mut args = vec!["study", sc, "--out", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = drumdrive(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} should fail");
        for w in want {
            assert!(err.contains(w), "{args:?}: {w:?} not in {err}");
        }
        assert!(!out.join("instances").exists(), "nothing is written");
    };
    let sc = scenario(dir.path(), "stop", 24, STOP);
    fails(
        &sc,
        &["--shard", "0/2"],
        &["--shard 0/2", "[study.stop]", "without --shard"],
    );
    fails(&sc, &["--instances", "10"], &["--instances 10", "max_instances = 400"]);
    let lhs = scenario(dir.path(), "lhs", 24, STOP);
    std::fs::write(
        &lhs,
        std::fs::read_to_string(&lhs)
            .unwrap()
            .replace("design = \"random\"", "design = \"lhs\""),
    )
    .unwrap();
    fails(&lhs, &[], &["study.design", "must be \"random\" with [study.stop]"]);
    let none = scenario(dir.path(), "none", 24, "\n[study.stop]\nmax_instances = 10\n");
    fails(&none, &[], &["study.stop", "needs at least one of rel_half_width"]);
    let lonely = scenario(
        dir.path(),
        "lonely",
        24,
        "\n[study.stop]\ncov = 0.1\nstatistics = [\"peak_sp_force_n\"]\nmax_instances = 10\n",
    );
    fails(
        &lonely,
        &[],
        &["study.stop.statistics", "only read with mean_rel_half_width"],
    );
    let unknown = scenario(
        dir.path(),
        "unknown",
        24,
        "\n[study.stop]\nmean_rel_half_width = 0.1\nstatistics = [\"peak_sp_planet\"]\nmax_instances = 10\n",
    );
    fails(
        &unknown,
        &[],
        &["study.stop.statistics[0]", "numeric statistic of the summary"],
    );
    let unbounded = scenario(dir.path(), "unbounded", 24, "\n[study.stop]\ncov = 0.1\n");
    fails(&unbounded, &[], &["max_instances"]);
}
