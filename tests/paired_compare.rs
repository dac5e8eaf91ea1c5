//! Issue 13 item 4, paired variants: `drumdrive compare DIR_A DIR_B` on two studies of the same
//! seed and instance count that differ only in the design. Here B carries a base load 8/7 of
//! A's: every instance's drawn load scales alike (the tolerance's median is the nominal), so
//! every peak force rises and every minimum speed falls, instance by instance.

mod common;

use common::{drumdrive, drumdrive_ok};
use drumdrive::output::parquet::read_table;
use drumdrive::study::paired::mcnemar_exact;
use std::path::{Path, PathBuf};

/// The seam study with 3 instances over [0.01, 0.03] s, base load `m0`, seed `seed`, into
/// `dir/name`.
fn seam_study(dir: &Path, name: &str, m0: &str, seed: &str) -> PathBuf {
    let text = include_str!("../scenarios/seam-inclusions.toml")
        .replace("instances = 10000", "instances = 3")
        .replace("t_from = 0.1 ", "t_from = 0.01 ")
        .replace("t_to = 1.1 ", "t_to = 0.03 ")
        .replace("m0 = 70000.0", &format!("m0 = {m0}"))
        .replace("seed = 20240611", &format!("seed = {seed}"));
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    let out = dir.join(name);
    drumdrive_ok(&["study", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    out
}

#[test]
fn issue13_compare_of_two_base_loads_has_the_known_sign_of_every_difference() {
    let dir = tempfile::tempdir().unwrap();
    let a = seam_study(dir.path(), "a", "70000.0", "20240611");
    let b = seam_study(dir.path(), "b", "80000.0", "20240611");
    let file = dir.path().join("compare.parquet");
    let r = drumdrive_ok(&[
        "compare",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        file.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&r.stdout);
    let t = read_table(&file).unwrap();
    let (kind, statistic) = (t.utf8_column("kind").unwrap(), t.utf8_column("statistic").unwrap());
    let (n, diff) = (t.i64_column("n").unwrap(), t.opt_f64_column("mean_diff").unwrap());
    let part = |d: &Path| read_table(&d.join("instances/part-0-of-1.parquet")).unwrap();
    let (pa, pb) = (part(&a), part(&b));
    let id = |d: &Path| part(d).metadata()["drumdrive.study_id"].clone();
    assert_eq!(t.metadata()["drumdrive.compare_a"], id(&a));
    assert_eq!(t.metadata()["drumdrive.compare_b"], id(&b));
    for (name, sign) in [
        ("peak_sp_force_n", 1.0),
        ("peak_pr_force_n", 1.0),
        ("peak_motor_torque_nm", 1.0),
        ("min_motor_speed_rad_s", -1.0),
        ("min_drum_speed_rad_s", -1.0),
    ] {
        let k = (0..kind.len())
            .find(|&k| kind[k] == "statistic" && statistic[k] == name)
            .unwrap_or_else(|| panic!("no row for {name}"));
        // The mean of the instance-by-instance differences, computed here from the parts.
        let (x, y) = (pa.opt_f64_column(name).unwrap(), pb.opt_f64_column(name).unwrap());
        let d: Vec<f64> = x.iter().zip(&y).map(|(a, b)| b.unwrap() - a.unwrap()).collect();
        assert!(
            d.iter().all(|v| v * sign > 0.0),
            "{name}: every instance moves one way: {d:?}"
        );
        let mean = (d[0] + d[1] + d[2]) / 3.0;
        assert_eq!(n[k], 3, "{name}");
        let got = diff[k].unwrap();
        assert!((got - mean).abs() <= 1e-12 * mean.abs(), "{name}: {got} against {mean}");
        assert!(stdout.contains(&format!("{name}: B − A = {got:.6e}")), "{stdout}");
    }
    // The seam threshold (200 kN) is far above these window peaks: no instance exceeds it in
    // either study, so no pair is discordant.
    let k = (0..kind.len()).find(|&k| kind[k] == "threshold").unwrap();
    assert_eq!(t.opt_i64_column("only_a").unwrap()[k], Some(0));
    assert_eq!(t.opt_i64_column("only_b").unwrap()[k], Some(0));
    assert_eq!(t.opt_f64_column("mcnemar_p").unwrap()[k], Some(1.0));
}

#[test]
fn issue13_compare_refuses_studies_that_are_not_paired() {
    let dir = tempfile::tempdir().unwrap();
    let a = seam_study(dir.path(), "a", "70000.0", "20240611");
    let b = seam_study(dir.path(), "b", "70000.0", "7");
    let file = dir.path().join("compare.parquet");
    let r = drumdrive(&[
        "compare",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        file.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("the studies differ in seed (20240611 in A, 7 in B)"),
        "{stderr}"
    );
    assert!(!file.exists());
}

#[test]
fn issue13_mcnemar_exact_is_the_two_sided_binomial_test_of_the_discordant_pairs() {
    let close = |got: f64, want: f64| assert!((got - want).abs() <= 1e-12 * want, "{got} against {want}");
    assert_eq!(mcnemar_exact(0, 0), 1.0);
    close(mcnemar_exact(0, 5), 2.0 / 32.0);
    close(mcnemar_exact(9, 1), 2.0 * 11.0 / 1024.0);
    assert_eq!(mcnemar_exact(4, 4), 1.0, "capped at 1");
    // Symmetric in its arguments.
    assert_eq!(mcnemar_exact(3, 12), mcnemar_exact(12, 3));
}
