//! Issue 13 item 2: every study writes `sensitivity.parquet`, the rank correlations of its
//! scalar inputs with its continuous statistics. Checked against the rows themselves, with a
//! rank correlation computed here independently (ranks by counting, not by sorting), and on
//! the physics: the base load drives the peak mesh force before any pulse.

mod common;

use common::{drumdrive_ok, early_pulse_paper_case, file_text};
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

/// The loaded paper case with a study over a 20 ms window holding its (moved) pulse: design
/// `design`, `instances` instances (base samples under saltelli), the tolerances `tolerances`
/// (TOML lines) and, with `teeth`, grade-7 tooth errors. Returns the scenario path.
fn paper_study(dir: &Path, design: &str, instances: u32, tolerances: &str, teeth: bool) -> String {
    let mut text = early_pulse_paper_case();
    text.push_str(&format!(
        "\n[study]\ninstances = {instances}\nseed = 11\ndesign = \"{design}\"\nt_from = 0.02\nt_to = 0.04\n\
         max_compression_m = 1e-3\n\n[[study.threshold]]\nstatistic = \"peak_sp_force_n\"\nop = \">\"\nvalue = 1.2e5\n"
    ));
    if !tolerances.is_empty() {
        text.push_str(&format!("\n[study.tolerances]\n{tolerances}\n"));
    }
    if teeth {
        text.push_str("\n[study.errors]\ngrade = 7\n");
    }
    let path = dir.join(format!("{design}.toml"));
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn saltelli_a_rows_are_the_random_study_and_carry_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    let tolerances = "\"load.m0\" = { dist = \"normal\", rel_sd = 0.1, min = 50000.0, max = 90000.0 }\n\
                      \"motor.u\" = { dist = \"uniform\", min = 620.0, max = 690.0 }";
    let (random, saltelli) = (dir.path().join("random"), dir.path().join("saltelli"));
    for (design, out) in [("random", &random), ("saltelli", &saltelli)] {
        let sc = paper_study(dir.path(), design, 6, tolerances, true);
        drumdrive_ok(&["study", &sc, "--out", out.to_str().unwrap()]);
    }
    // k = 3 factors (two tolerances, the tooth errors): 6·(3 + 2) instances, numbered
    // i = j·5 + m.
    let part = saltelli.join("instances/part-0-of-1.parquet");
    let rows = read_table(&part).unwrap();
    let (ids, base, matrix) = (
        rows.i64_column("instance").unwrap(),
        rows.i64_column("sobol_base").unwrap(),
        rows.i64_column("sobol_matrix").unwrap(),
    );
    assert_eq!(ids, (0..30).collect::<Vec<i64>>());
    assert!(ids
        .iter()
        .zip(&base)
        .zip(&matrix)
        .all(|((i, j), m)| *i == 5 * j + m && *m < 5));
    // The A rows are the random study's instances 0…5, input for input and result for result.
    let a_rows = file_text(&part, &["instance", "sobol_base", "sobol_matrix"], |r| matrix[r] == 0);
    let random_rows = file_text(&random.join("instances/part-0-of-1.parquet"), &["instance"], |_| true);
    assert_eq!(a_rows, random_rows);
    // A_B^(load.m0) rows take M0 from B and the rest from A.
    let m0 = rows.opt_f64_column("in_load_m0_nm").unwrap();
    let u = rows.opt_f64_column("in_motor_u_v").unwrap();
    for j in 0..6 {
        let at = |m: usize| 5 * j + m;
        assert_eq!((m0[at(2)], u[at(2)]), (m0[at(1)], u[at(0)]), "A_B^(m0) of base {j}");
        assert_eq!((m0[at(3)], u[at(3)]), (m0[at(0)], u[at(1)]), "A_B^(u) of base {j}");
        assert_ne!(m0[at(0)], m0[at(1)], "A and B differ");
    }
    // Summary and exceedance are those of the A rows: the random study's, bit for bit.
    for f in ["summary.parquet", "exceedance.parquet"] {
        assert_eq!(
            file_text(&saltelli.join(f), &[], |_| true),
            file_text(&random.join(f), &[], |_| true),
            "{f}"
        );
    }
    let s = read_table(&saltelli.join("sensitivity.parquet")).unwrap();
    let inputs = s.utf8_column("input").unwrap();
    assert!(inputs.iter().any(|i| i == "tooth_errors"));
    assert!(s.column_names().contains(&"st_hi95"));
    assert!(!read_table(&random.join("sensitivity.parquet"))
        .unwrap()
        .column_names()
        .contains(&"st"));
}

#[test]
fn saltelli_ranks_the_dominant_tolerance_first() {
    // M0 spreads by 10 %, the supply voltage by 0.05 %: the peak mesh force's variance is
    // M0's (first order and total). 128 base samples: the estimators scatter by about 0.1.
    let dir = tempfile::tempdir().unwrap();
    let tolerances = "\"load.m0\" = { dist = \"normal\", rel_sd = 0.1, min = 50000.0, max = 90000.0 }\n\
                      \"motor.u\" = { dist = \"normal\", rel_sd = 0.0005, min = 600.0 }";
    let sc = paper_study(dir.path(), "saltelli", 128, tolerances, false);
    let out = dir.path().join("out");
    drumdrive_ok(&["study", &sc, "--out", out.to_str().unwrap()]);
    let s = read_table(&out.join("sensitivity.parquet")).unwrap();
    let (inputs, statistics) = (s.utf8_column("input").unwrap(), s.utf8_column("statistic").unwrap());
    let (s1, st, st_lo) = (
        s.opt_f64_column("s1").unwrap(),
        s.opt_f64_column("st").unwrap(),
        s.opt_f64_column("st_lo95").unwrap(),
    );
    let row = |input: &str| {
        (0..inputs.len())
            .find(|&r| inputs[r] == input && statistics[r] == "peak_sp_force_n")
            .unwrap()
    };
    let (m0, u) = (row("in_load_m0_nm"), row("in_motor_u_v"));
    assert!(
        st[m0].unwrap() > 0.75 && s1[m0].unwrap() > 0.75,
        "M0: S1 {:?}, ST {:?}",
        s1[m0],
        st[m0]
    );
    assert!(st[u].unwrap() < 0.05, "U: ST {:?}", st[u]);
    assert!(
        st_lo[m0].unwrap() > st[u].unwrap(),
        "M0 ranked first beyond its interval"
    );
    assert_eq!(s.opt_i64_column("sobol_n").unwrap()[m0], Some(128));
}

#[test]
fn saltelli_without_a_factor_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let sc = paper_study(dir.path(), "saltelli", 4, "", false);
    let out = common::drumdrive(&["study", &sc, "--out", dir.path().join("out").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("study.design") && err.contains("needs at least one factor"),
        "{err}"
    );
}

#[test]
fn a_sharded_saltelli_study_summarizes_to_the_unsharded_bits() {
    let dir = tempfile::tempdir().unwrap();
    let tolerances = "\"load.m0\" = { dist = \"normal\", rel_sd = 0.1, min = 50000.0, max = 90000.0 }";
    let sc = paper_study(dir.path(), "saltelli", 5, tolerances, true);
    let (whole, sharded) = (dir.path().join("whole"), dir.path().join("sharded"));
    drumdrive_ok(&["study", &sc, "--out", whole.to_str().unwrap()]);
    for k in 0..3 {
        drumdrive_ok(&[
            "study",
            &sc,
            "--out",
            sharded.to_str().unwrap(),
            "--shard",
            &format!("{k}/3"),
        ]);
    }
    drumdrive_ok(&["summarize", sharded.to_str().unwrap()]);
    for f in ["summary.parquet", "exceedance.parquet", "sensitivity.parquet"] {
        assert_eq!(
            file_text(&sharded.join(f), &[], |_| true),
            file_text(&whole.join(f), &[], |_| true),
            "{f}"
        );
    }
}
