//! Issue 13 item 2: every study writes `sensitivity.parquet`, the rank correlations of its
//! scalar inputs with its continuous statistics. Checked against the rows themselves, with a
//! rank correlation computed here independently (ranks by counting, not by sorting), and on
//! the physics: the base load drives the peak mesh force before any pulse.

mod common;

use common::drumdrive_ok;
use drumdrive::output::parquet::read_table;
use std::path::Path;

/// The shipped seam study over a short window before its pulse (0.1 to 0.13 s), `instances`
/// instances, written to `dir`: returns the output directory.
fn seam_study(dir: &Path, instances: u32) -> std::path::PathBuf {
    let text = std::fs::read_to_string("scenarios/seam-inclusions.toml").unwrap();
    let text = text.replace("t_to = 1.1 ", "t_to = 0.13 ");
    assert!(text.contains("t_to = 0.13 "));
    let scenario = dir.join("seam.toml");
    std::fs::write(&scenario, text).unwrap();
    let out = dir.join("out");
    drumdrive_ok(&[
        "study",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--instances",
        &instances.to_string(),
    ]);
    out
}

/// Mid-ranks by counting: `1 + #{less} + (#{equal} − 1)/2`.
fn count_ranks(v: &[f64]) -> Vec<f64> {
    v.iter()
        .map(|&x| {
            let less = v.iter().filter(|&&y| y < x).count() as f64;
            let equal = v.iter().filter(|&&y| y == x).count() as f64;
            1.0 + less + (equal - 1.0) / 2.0
        })
        .collect()
}

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

#[test]
fn sensitivity_rows_are_the_rank_correlations_of_the_instance_rows() {
    let dir = tempfile::tempdir().unwrap();
    let out = seam_study(dir.path(), 40);
    let rows = read_table(&out.join("instances/part-0-of-1.parquet")).unwrap();
    let s = read_table(&out.join("sensitivity.parquet")).unwrap();
    assert_eq!(
        s.column_names(),
        [
            "input",
            "statistic",
            "n",
            "spearman",
            "spearman_lo95",
            "spearman_hi95",
            "prcc"
        ]
    );
    let (inputs, statistics) = (s.utf8_column("input").unwrap(), s.utf8_column("statistic").unwrap());
    let n = s.i64_column("n").unwrap();
    let (rho, lo, hi, prcc) = (
        s.opt_f64_column("spearman").unwrap(),
        s.opt_f64_column("spearman_lo95").unwrap(),
        s.opt_f64_column("spearman_hi95").unwrap(),
        s.opt_f64_column("prcc").unwrap(),
    );
    // The seven toleranced scalars and the inclusion count, for every continuous statistic.
    let expected_inputs = [
        "in_planetary_k_sp_n_m",
        "in_planetary_k_pr_n_m",
        "in_shafts_j_mpe_kgm2",
        "in_drum_j_kgm2",
        "in_planetary_j_c_kgm2",
        "in_motor_u_v",
        "in_load_m0_nm",
        "in_n_pulses",
    ];
    for i in expected_inputs {
        assert!(inputs.iter().any(|x| x == i), "{i} missing from {inputs:?}");
    }
    assert!(!statistics.iter().any(|x| x == "peak_sp_planet" || x == "stalled"));
    let column = |name: &str| -> Vec<Option<f64>> {
        match rows.opt_f64_column(name) {
            Ok(v) => v,
            Err(_) => rows.i64_column(name).unwrap().iter().map(|&v| Some(v as f64)).collect(),
        }
    };
    let mut checked = 0;
    for r in 0..inputs.len() {
        let (x, y) = (column(&inputs[r]), column(&statistics[r]));
        let (a, b): (Vec<f64>, Vec<f64>) = x.iter().zip(&y).filter_map(|(a, b)| Some(((*a)?, (*b)?))).unzip();
        assert_eq!(n[r], a.len() as i64, "{} / {}", inputs[r], statistics[r]);
        let want = correlation(&count_ranks(&a), &count_ranks(&b));
        match rho[r] {
            Some(got) => {
                assert!(
                    (got - want).abs() < 1e-12,
                    "{} / {}: {got} against {want}",
                    inputs[r],
                    statistics[r]
                );
                let (l, h) = (lo[r].unwrap(), hi[r].unwrap());
                let half = 1.959963984540054 * (1.06 / (a.len() as f64 - 3.0)).sqrt();
                assert!((l - (want.atanh() - half).tanh()).abs() < 1e-12 && l < got && got < h);
                checked += 1;
            }
            None => assert!(!want.is_finite(), "{} / {}: null but {want}", inputs[r], statistics[r]),
        }
        if let Some(p) = prcc[r] {
            assert!((-1.0..=1.0).contains(&p));
        }
    }
    assert!(checked > 100, "only {checked} correlations checked");
    // Physics: before the pulse the peak sun–planet force follows the base load M0 (10 %
    // spread) first of all inputs, positively, by Spearman and by PRCC (ρ = 0.71, PRCC = 0.75
    // with these 40 instances).
    let on_peak: Vec<usize> = (0..inputs.len())
        .filter(|&r| statistics[r] == "peak_sp_force_n")
        .collect();
    let first = on_peak
        .iter()
        .max_by(|&&a, &&b| rho[a].unwrap_or(0.0).abs().total_cmp(&rho[b].unwrap_or(0.0).abs()))
        .unwrap();
    assert_eq!(inputs[*first], "in_load_m0_nm");
    assert!(
        rho[*first].unwrap() > 0.5 && prcc[*first].unwrap() > 0.5,
        "{:?} {:?}",
        rho[*first],
        prcc[*first]
    );
}

#[test]
fn prcc_is_null_with_too_few_instances_for_the_inputs() {
    // 8 instances and 7 varying inputs (the inclusion count may vary too): n ≤ k + 2.
    let dir = tempfile::tempdir().unwrap();
    let out = seam_study(dir.path(), 8);
    let s = read_table(&out.join("sensitivity.parquet")).unwrap();
    assert!(s.opt_f64_column("prcc").unwrap().iter().all(Option::is_none));
    assert!(s.opt_f64_column("spearman").unwrap().iter().any(Option::is_some));
}
