//! Issue 14 item 3: `[study] design = "subset"` runs subset simulation over the study's
//! latent inputs on a backend: its levels, evaluations (with their tags and latent uniforms)
//! and estimate reach their files consistently, the same bits for any thread count and chunk;
//! an evaluation replays exactly; an instance that does not complete is an event for either
//! op; on a backend whose response is a closed form the estimate finds the known p; and what
//! cannot work is refused with the reason.

mod common;

use common::{drumdrive, drumdrive_ok, early_pulse_paper_case, file_text, peak_stats};
use drumdrive::backends::{Backend, BackendError};
use drumdrive::integration::{
    Batch, Fate, InstanceInputs, InstanceResult, Integration, Precision, SeriesCase, SeriesOutput,
};
use drumdrive::output::parquet::read_table;
use drumdrive::sampling::normal::cdf;
use drumdrive::scenario::Scenario;
use drumdrive::study::directory::StudyDir;
use drumdrive::study::execute::{run, StudyOptions};
use drumdrive::study::shard::Shard;
use drumdrive::study::subset::lognormal_interval;
use std::path::{Path, PathBuf};

/// `[study]` of the loaded paper case with its pulse moved into the 20 ms window (2000 steps
/// an instance), M0 and U toleranced, design subset, then `subset` (the `[study.subset]`
/// body) and `tail`.
fn scenario(dir: &Path, name: &str, subset: &str, tail: &str) -> String {
    let mut text = early_pulse_paper_case();
    text.push_str(&format!(
        r#"
[study]
seed = 7
design = "subset"
t_from = 0.02
t_to = 0.04
max_compression_m = 1e-3

[study.tolerances]
"load.m0" = {{ dist = "normal", rel_sd = 0.1, min = 50000.0, max = 90000.0 }}
"motor.u" = {{ dist = "normal", rel_sd = 0.03, min = 592.0, max = 724.0 }}

[study.subset]
{subset}
{tail}"#
    ));
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

/// The event `peak_sp_force_n > 115 kN` (p about 3e-3), 100 samples a level, two runs.
const EVENT: &str = "statistic = \"peak_sp_force_n\"\nop = \">\"\nvalue = 1.15e5\nsamples_per_level = 100\nruns = 2\n";

fn study(sc: &str, out: &Path, extra: &[&str]) -> String {
    let mut args = vec!["study", sc, "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    String::from_utf8_lossy(&drumdrive_ok(&args).stdout).into_owned()
}

fn part(out: &Path) -> PathBuf {
    out.join("instances/part-0-of-1.parquet")
}

#[test]
fn a_subset_study_writes_its_levels_evaluations_and_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), "s", EVENT, "");
    let out = dir.path().join("out");
    let said = study(&sc, &out, &[]);
    assert!(
        said.starts_with("subset simulation: P(peak_sp_force_n > 115000) = "),
        "{said}"
    );
    assert!(said.contains("plain Monte Carlo needs (1 − p)/(p·CoV²) = "), "{said}");
    assert!(
        !out.join("summary.parquet").exists(),
        "conditional samples have no summary"
    );

    let levels = read_table(&out.join("subset.parquet")).unwrap();
    let (runs, level) = (levels.i64_column("run").unwrap(), levels.i64_column("level").unwrap());
    let p_level = levels.f64_column("conditional_p").unwrap();
    let threshold = levels.f64_column("threshold").unwrap();
    let acceptance = levels.opt_f64_column("acceptance_rate").unwrap();
    assert_eq!(levels.i64_column("samples").unwrap(), vec![100; runs.len()]);
    let mut estimates = Vec::new();
    let mut expected_rows = 0;
    for r in 0..2 {
        let at: Vec<usize> = (0..runs.len()).filter(|&k| runs[k] == r).collect();
        let m = at.len();
        assert!(m >= 2, "run {r} ended at level 0: {m} levels");
        assert_eq!(
            at.iter().map(|&k| level[k]).collect::<Vec<_>>(),
            (0..m as i64).collect::<Vec<_>>()
        );
        for (j, &k) in at.iter().enumerate() {
            let last = j + 1 == m;
            if last {
                assert_eq!(threshold[k], 1.15e5);
                assert!(p_level[k] > 0.0 && p_level[k] <= 1.0);
            } else {
                assert_eq!(p_level[k], 0.1);
                assert!(threshold[k] < 1.15e5, "an intermediate level beyond the event");
            }
            if j > 0 {
                assert!(threshold[k] > threshold[at[j - 1]], "levels rise");
                let a = acceptance[k].expect("chains have an acceptance rate");
                assert!(a > 0.0 && a <= 1.0, "{a}");
            } else {
                assert_eq!(acceptance[k], None);
            }
        }
        estimates.push(at.iter().map(|&k| p_level[k]).product::<f64>());
        // Level 0 is 100 draws; each level above, 10 chains of 9 new states.
        expected_rows += 100 + (m - 1) * 90;
    }
    let p = (estimates[0] + estimates[1]) / 2.0;

    let ex = read_table(&out.join("exceedance.parquet")).unwrap();
    assert_eq!(ex.num_rows(), 1);
    assert_eq!(ex.opt_f64_column("p").unwrap(), vec![Some(p)]);
    assert_eq!(ex.opt_f64_column("p_conservative").unwrap(), vec![Some(p)]);
    for null in ["cp_lo95", "cp_hi95"] {
        assert_eq!(ex.opt_f64_column(null).unwrap(), vec![None], "{null}");
    }
    assert_eq!(ex.opt_i64_column("k").unwrap(), vec![None]);
    let cov = ex.opt_f64_column("cov").unwrap()[0].unwrap();
    assert!(cov > 0.0 && cov < 1.5, "{cov}");
    let (lo, hi) = lognormal_interval(p, cov);
    assert_eq!(ex.opt_f64_column("lo95").unwrap(), vec![Some(lo)]);
    assert_eq!(ex.opt_f64_column("hi95").unwrap(), vec![Some(hi)]);
    assert!(lo < p && p < hi);
    assert_eq!(ex.i64_column("evaluations").unwrap(), vec![expected_rows as i64]);
    // The CoV from the two runs' spread: sd(p̂_r)/(p̂·√2).
    let spread = ((estimates[0] - p) * (estimates[0] - p) + (estimates[1] - p) * (estimates[1] - p)).sqrt();
    assert_eq!(
        ex.opt_f64_column("cov_runs").unwrap(),
        vec![Some(spread / (p * 2f64.sqrt()))]
    );

    let rows = read_table(&part(&out)).unwrap();
    assert_eq!(rows.num_rows(), expected_rows);
    assert_eq!(rows.metadata()["drumdrive.evaluations"], expected_rows.to_string());
    assert_eq!(rows.metadata()["drumdrive.design"], "subset");
    let ids = rows.i64_column("instance").unwrap();
    assert_eq!(
        ids,
        (0..expected_rows as i64).collect::<Vec<_>>(),
        "instance is the evaluation index"
    );
    let (lv, chain, step) = (
        rows.i64_column("level").unwrap(),
        rows.i64_column("chain").unwrap(),
        rows.i64_column("step").unwrap(),
    );
    // The first batch is both runs' level 0: samples 0…99 each, step 0.
    assert_eq!(&lv[..200], &[0; 200][..]);
    assert_eq!(&chain[..100], &(0..100).collect::<Vec<_>>()[..]);
    assert_eq!(&step[..200], &[0; 200][..]);
    // Above level 0, 10 chains and steps 1…9.
    assert!((200..expected_rows).all(|k| lv[k] >= 1 && (0..10).contains(&chain[k]) && (1..10).contains(&step[k])));
    let latent = rows.list_f64_column("latent").unwrap();
    assert!(latent
        .iter()
        .all(|u| u.len() == 2 && u.iter().all(|&x| x > 0.0 && x < 1.0)));
    // The inputs are F⁻¹ of the latent uniforms: M0 rises with its uniform.
    let m0 = rows.f64_column("in_load_m0_nm").unwrap();
    let mut by_u: Vec<(f64, f64)> = latent.iter().map(|u| u[0]).zip(m0).collect();
    by_u.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert!(by_u.windows(2).all(|w| w[0].1 <= w[1].1));
    // The last level's chains sit in the event's region more than level 0 does.
    let peak = rows.f64_column("peak_sp_force_n").unwrap();
    let share = |pred: &dyn Fn(usize) -> bool| {
        let at: Vec<usize> = (0..expected_rows).filter(|&k| pred(k)).collect();
        at.iter().filter(|&&k| peak[k] > 1.1e5).count() as f64 / at.len() as f64
    };
    let top = *lv.iter().max().unwrap();
    assert!(share(&|k| lv[k] == top) > 5.0 * share(&|k| lv[k] == 0));
}

#[test]
fn a_subset_study_is_the_same_bits_for_any_thread_count_and_chunk() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), "s", EVENT, "");
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    study(&sc, &a, &["--threads", "1", "--chunk", "7"]);
    study(&sc, &b, &["--threads", "2"]);
    for file in ["instances/part-0-of-1.parquet", "subset.parquet", "exceedance.parquet"] {
        assert_eq!(
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
            "{file}"
        );
    }
}

#[test]
fn an_evaluation_replays_exactly_from_its_latent_uniforms() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), "s", EVENT, "");
    let out = dir.path().join("out");
    study(&sc, &out, &[]);
    let rows = read_table(&part(&out)).unwrap();
    let level = rows.i64_column("level").unwrap();
    let top = *level.iter().max().unwrap();
    let k = level.iter().rposition(|&l| l == top).unwrap();
    let replay = dir.path().join("replay");
    let said = drumdrive_ok(&[
        "run",
        &sc,
        "--out",
        replay.to_str().unwrap(),
        "--study-instance",
        &k.to_string(),
        "--study-dir",
        out.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&said.stdout).contains(&format!("instance {k}: Completed")));
    let one = file_text(&replay.join("run_stats.parquet"), &[], |_| true);
    let study_row = file_text(&part(&out), &[], |r| r == k);
    let columns: Vec<&String> = one.iter().map(|(n, _)| n).collect();
    assert!(columns.len() > 20, "{columns:?}");
    for (name, cells) in &one {
        let (_, want) = study_row.iter().find(|(n, _)| n == name).expect("a study column");
        assert_eq!(cells, want, "column {name} of evaluation {k}");
    }
    // Without the directory the evaluation cannot be found, and a plain study has none.
    let no_dir = drumdrive(&[
        "run",
        &sc,
        "--out",
        replay.to_str().unwrap(),
        "--force",
        "--study-instance",
        "3",
    ]);
    assert_eq!(no_dir.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&no_dir.stderr).contains("give --study-dir DIR"));
    let beyond = drumdrive(&[
        "run",
        &sc,
        "--out",
        replay.to_str().unwrap(),
        "--force",
        "--study-instance",
        &rows.num_rows().to_string(),
        "--study-dir",
        out.to_str().unwrap(),
    ]);
    assert!(
        String::from_utf8_lossy(&beyond.stderr).contains(&format!("holds evaluations 0…{}", rows.num_rows() - 1)),
        "{}",
        String::from_utf8_lossy(&beyond.stderr)
    );
    let other = scenario(dir.path(), "other", &EVENT.replace("1.15e5", "1.16e5"), "");
    let refused = drumdrive(&[
        "run",
        &other,
        "--out",
        replay.to_str().unwrap(),
        "--force",
        "--study-instance",
        "0",
        "--study-dir",
        out.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&refused.stderr).contains("not to this scenario's"));
}

#[test]
fn what_a_subset_study_cannot_do_is_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = out.to_str().unwrap();
    let err = |sc: &str, extra: &[&str]| {
        let mut args = vec!["study", sc, "--out", o];
        args.extend_from_slice(extra);
        let r = drumdrive(&args);
        assert_eq!(r.status.code(), Some(1), "{args:?}");
        String::from_utf8_lossy(&r.stderr).into_owned()
    };
    let sc = scenario(dir.path(), "s", EVENT, "");
    assert!(err(&sc, &["--shard", "0/2"]).contains("runs as one process (each level's samples"));
    assert!(err(&sc, &["--resume"]).contains("--resume: a study with design = \"subset\""));
    let flag = scenario(dir.path(), "flag", &EVENT.replace("peak_sp_force_n", "stalled"), "");
    assert!(err(&flag, &[])
        .contains("study.subset.statistic = \"stalled\": is a flag: subset simulation needs a continuous statistic"));
    let index = scenario(
        dir.path(),
        "index",
        &EVENT.replace("peak_sp_force_n", "peak_sp_planet"),
        "",
    );
    assert!(err(&index, &[]).contains("is an index column (a planet number)"));
    let p0 = scenario(dir.path(), "p0", &format!("{EVENT}p0 = 0.3\n"), "");
    assert!(err(&p0, &[])
        .contains("study.subset.p0 = 0.3: samples_per_level·p0 = 30 must be a whole number of chains that divides"));
    let thresholds = scenario(
        dir.path(),
        "th",
        EVENT,
        "\n[[study.threshold]]\nstatistic = \"peak_sp_force_n\"\nop = \">\"\nvalue = 1e5\n",
    );
    assert!(err(&thresholds, &[]).contains("study.threshold = (1 given): is not read with design = \"subset\""));
    let random_path = PathBuf::from(scenario(dir.path(), "random", EVENT, ""));
    let text = std::fs::read_to_string(&random_path)
        .unwrap()
        .replace("design = \"subset\"", "design = \"random\"\ninstances = 4");
    std::fs::write(&random_path, text).unwrap();
    assert!(err(random_path.to_str().unwrap(), &[])
        .contains("study.subset = (given): is read with design = \"subset\" only"));
    assert!(!out.exists(), "a refused study wrote {}", out.display());
}

/// A backend whose peak sun–planet force is the drawn base load M0 (N·m taken as N), so
/// that `P(peak > v)` is the normal tail of M0; instances whose M0 is above `stall_above`
/// stall.
struct Closed {
    stall_above: f64,
}

impl Backend for Closed {
    fn name(&self) -> &str {
        "closed-form"
    }
    fn precision(&self) -> Precision {
        Precision::F64
    }
    fn provenance(&self) -> Vec<(String, String)> {
        vec![]
    }
    fn default_batch(&self) -> usize {
        64
    }
    fn integrate_batch(&self, inputs: &[InstanceInputs], how: &Integration) -> Result<Batch, BackendError> {
        let results = inputs
            .iter()
            .map(|x| {
                let m0 = x.design.load.m0;
                let stalled = m0 > self.stall_above;
                InstanceResult {
                    fate: if stalled {
                        Fate::Stalled { step: 5 }
                    } else {
                        Fate::Completed
                    },
                    stats: Some(peak_stats(m0)),
                    static_force: 5e4,
                    dt: how.dt,
                    fatigue: None,
                    reason: None,
                }
            })
            .collect();
        Ok(Batch {
            results,
            spectra: Vec::new(),
        })
    }
    fn integrate_series(&self, _: &SeriesCase, _: &mut dyn FnMut(u64)) -> Result<SeriesOutput, BackendError> {
        Err(BackendError::Unavailable("no series".into()))
    }
}

/// M0 normal with mean 7e4 and sd 7e3 (untruncated in effect), the event `peak > value` or
/// `peak < value`, 500 samples a level and 4 runs.
fn closed_form_study(dir: &Path, op: &str, value: f64, backend: &Closed) -> drumdrive::study::subset::SubsetReport {
    let mut text = early_pulse_paper_case();
    text.push_str(&format!(
        r#"
[study]
seed = 11
design = "subset"
t_from = 0.02
t_to = 0.04

[study.tolerances]
"load.m0" = {{ dist = "normal", rel_sd = 0.1, min = 1.0 }}

[study.subset]
statistic = "peak_sp_force_n"
op = "{op}"
value = {value}
samples_per_level = 500
runs = 4
"#
    ));
    let scenario = Scenario::from_toml_str(&text, "closed form").unwrap();
    let opts = StudyOptions {
        shard: Shard::ALL,
        threads: Some(2),
        chunk: None,
        force: false,
        resume: false,
    };
    let out = dir.join(format!("{op}{value}"));
    let report = run(&scenario, &StudyDir::new(&out), &opts, backend, &mut |_| {}).unwrap();
    report.subset.expect("a subset study reports its estimate")
}

#[test]
fn on_a_closed_form_response_the_estimate_finds_the_normal_tail() {
    let dir = tempfile::tempdir().unwrap();
    let never = Closed {
        stall_above: f64::INFINITY,
    };
    // P(M0 > 7e4·(1 + 0.1·3.5)) = Φ(−3.5) = 2.326e-4, and the same below the mean.
    let want = cdf(-3.5);
    for (op, value) in [(">", 7e4 * 1.35), ("<", 7e4 * 0.65)] {
        let r = closed_form_study(dir.path(), op, value, &never);
        let (p, cov) = (r.estimate.p, r.estimate.cov);
        assert!(cov > 0.05 && cov < 0.3, "{op}: CoV {cov}");
        assert!(
            (p - want).abs() < 3.0 * cov * want,
            "{op}: p̂ = {p:e}, CoV {cov}, want {want:e}"
        );
        assert_eq!(r.interval, lognormal_interval(p, cov));
        assert_eq!(r.failed, 0);
    }
}

#[test]
fn an_instance_that_does_not_complete_is_an_event_for_either_op() {
    let dir = tempfile::tempdir().unwrap();
    // Every instance stalls: every response is +∞ in the event's direction, p = 1.
    let always = Closed { stall_above: 0.0 };
    for (op, value) in [(">", 1e9), ("<", -1e9)] {
        let r = closed_form_study(dir.path(), op, value, &always);
        assert_eq!(r.estimate.p, 1.0, "{op}");
        assert_eq!(r.failed, 2000, "{op}: level 0 of 4 runs of 500");
        assert_eq!(r.estimate.evaluations, 2000);
    }
    // Stalls above M0 = 7e4·1.35 make the event `peak > 2e5` (never reached by a value)
    // exactly the stalls: Φ(−3.5) again.
    let some = Closed {
        stall_above: 7e4 * 1.35,
    };
    let r = closed_form_study(dir.path(), ">", 2e5, &some);
    let want = cdf(-3.5);
    assert!(
        (r.estimate.p - want).abs() < 3.0 * r.estimate.cov * want,
        "p̂ = {:e}",
        r.estimate.p
    );
    assert!(r.failed > 0);
}

#[test]
fn the_lognormal_interval_is_the_closed_form() {
    let (lo, hi) = lognormal_interval(1e-4, 0.3);
    let s2 = (1.0f64 + 0.09).ln();
    assert_eq!(lo, (1e-4f64.ln() - s2 / 2.0 - 1.96 * s2.sqrt()).exp());
    assert_eq!(hi, (1e-4f64.ln() - s2 / 2.0 + 1.96 * s2.sqrt()).exp());
    assert!(
        (lo - 5.388e-5).abs() < 1e-8 && (hi - 1.703e-4).abs() < 1e-7,
        "{lo:e} {hi:e}"
    );
    assert!(lognormal_interval(0.0, f64::INFINITY).0.is_nan());
}
