//! A test-only backend with canned results, plugged in through the [`Backend`] interface
//! alone: `study` (whole and sharded), `summarize` and `validate` run on it with no change
//! outside this file. Its statistics are a function of the instance index, so every number
//! that reaches a file is known here.

mod common;

use common::peak_stats;
use drumdrive::backends::cpu::CpuBackend;
use drumdrive::backends::{Backend, BackendError};
use drumdrive::integration::{
    Batch, Fate, InstanceInputs, InstanceResult, Integration, Precision, SeriesCase, SeriesOutput,
};
use drumdrive::output::parquet::read_table;
use drumdrive::scenario::Scenario;
use drumdrive::stats::window::StatRecord;
use drumdrive::study::compare::compare_backends;
use drumdrive::study::directory::StudyDir;
use drumdrive::study::execute::{run, StudyOptions};
use drumdrive::study::plan::StudyPlan;
use drumdrive::study::shard::Shard;
use std::path::Path;

/// Instance i: peak sun–planet force `1e5 + 1000·i` N at step 10; every fifth diverges.
struct Canned;

fn canned_stats(i: u64) -> StatRecord {
    peak_stats(1e5 + 1000.0 * i as f64)
}

impl Backend for Canned {
    fn name(&self) -> &str {
        "canned"
    }

    fn precision(&self) -> Precision {
        Precision::F64
    }

    fn provenance(&self) -> Vec<(String, String)> {
        vec![("drumdrive.canned".into(), "yes".into())]
    }

    fn default_batch(&self) -> usize {
        7
    }

    fn integrate_batch(&self, inputs: &[InstanceInputs], how: &Integration) -> Result<Batch, BackendError> {
        let results = inputs
            .iter()
            .map(|x| {
                let diverged = x.instance % 5 == 4;
                InstanceResult {
                    fate: if diverged {
                        Fate::Diverged { step: 3 }
                    } else {
                        Fate::Completed
                    },
                    stats: (!diverged).then(|| canned_stats(x.instance)),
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
        Err(BackendError::Unavailable(
            "the canned backend has no time series".into(),
        ))
    }
}

fn scenario(instances: u64) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/seam-inclusions.toml");
    Scenario::from_path(&path).unwrap().with_instances(instances).unwrap()
}

fn options(shard: Shard) -> StudyOptions {
    StudyOptions {
        shard,
        threads: Some(1),
        chunk: None,
        force: false,
        resume: false,
    }
}

#[test]
fn a_study_runs_on_a_canned_backend() {
    let dir = tempfile::tempdir().unwrap();
    let study = StudyDir::new(dir.path());
    let report = run(&scenario(20), &study, &options(Shard::ALL), &Canned, &mut |_| {}).unwrap();
    assert_eq!(report.instances, 20);
    let rows = read_table(&report.part).unwrap();
    assert_eq!(rows.metadata()["drumdrive.backend"], "canned");
    assert_eq!(rows.metadata()["drumdrive.canned"], "yes");
    let peaks = rows.opt_f64_column("peak_sp_force_n").unwrap();
    for (i, p) in peaks.iter().enumerate() {
        let expected = (i % 5 != 4).then_some(1e5 + 1000.0 * i as f64);
        assert_eq!(*p, expected, "instance {i}");
    }
    assert_eq!(
        rows.bool_column("diverged").unwrap(),
        (0..20).map(|i| i % 5 == 4).collect::<Vec<_>>()
    );
    let summary = read_table(&study.summary()).unwrap();
    let names = summary.utf8_column("statistic").unwrap();
    let row = names.iter().position(|n| n == "peak_sp_force_n").unwrap();
    assert_eq!(summary.i64_column("count").unwrap()[row], 16);
    let completed: Vec<f64> = (0..20)
        .filter(|i| i % 5 != 4)
        .map(|i| 1e5 + 1000.0 * i as f64)
        .collect();
    let mean = completed.iter().sum::<f64>() / 16.0;
    let got = summary.opt_f64_column("mean").unwrap()[row].unwrap();
    assert!((got - mean).abs() < 1e-6, "mean {got}, want {mean}");
}

#[test]
fn a_sharded_canned_study_summarizes_like_the_whole() {
    let (whole, sharded) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let s = scenario(20);
    run(
        &s,
        &StudyDir::new(whole.path()),
        &options(Shard::ALL),
        &Canned,
        &mut |_| {},
    )
    .unwrap();
    let dir = StudyDir::new(sharded.path());
    for k in 0..3 {
        run(&s, &dir, &options(Shard { k, n: 3 }), &Canned, &mut |_| {}).unwrap();
    }
    dir.summarize().unwrap();
    for name in ["summary.parquet", "exceedance.parquet"] {
        let bytes = |dir: &Path| std::fs::read(dir.join(name)).unwrap();
        assert_eq!(bytes(whole.path()), bytes(sharded.path()), "{name}");
        let meta = read_table(&sharded.path().join(name)).unwrap().metadata().clone();
        assert_eq!(
            (meta["drumdrive.backend"].as_str(), meta["drumdrive.canned"].as_str()),
            ("canned", "yes")
        );
    }
}

#[test]
fn validate_compares_any_two_backends() {
    let plan = StudyPlan::new(&scenario(6)).unwrap();
    let same = compare_backends(&plan, 6, &Canned, &Canned, &mut |_| {}).unwrap();
    assert!(same.passed(), "a backend agrees with itself");
    assert!(same
        .lines
        .iter()
        .any(|l| l.statistic == "peak_sp_force_n" && l.compared == 5));
    // The canned numbers are not the drivetrain's: the CPU reference disagrees with them.
    let other = compare_backends(&plan, 6, &CpuBackend, &Canned, &mut |_| {}).unwrap();
    assert!(!other.passed());
}
