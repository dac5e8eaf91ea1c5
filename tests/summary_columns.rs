//! Issue 13 item 4, the summary fixes found when tried as a new user would: every damage and
//! life column reaches the summary (the planet's bending damage and life were filtered out as
//! if they were index columns), index columns are counted per value in `categories.parquet`
//! instead of getting quantiles, a quantile the sample cannot resolve is null with a note,
//! and infinite lives are counted, not averaged.

mod common;

use common::drumdrive_ok;
use drumdrive::output::parquet::{read_table, write_table, Column, Table};
use drumdrive::stats::window::NUMERIC_STATISTICS;
use drumdrive::study::summary::{summary_table, Rows};

/// Runs the shipped fatigue scenario's study with 4 instances into a temporary directory.
fn fatigue_study() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    drumdrive_ok(&[
        "study",
        "scenarios/gpu-validate.toml",
        "--out",
        out.to_str().unwrap(),
        "--instances",
        "4",
    ]);
    dir
}

#[test]
fn issue13_every_damage_and_life_column_reaches_the_summary_and_indices_reach_categories() {
    let dir = fatigue_study();
    let part = read_table(&dir.path().join("out/instances/part-0-of-1.parquet")).unwrap();
    let summary = read_table(&dir.path().join("out/summary.parquet")).unwrap();
    let statistics = summary.utf8_column("statistic").unwrap();
    let columns: Vec<&str> = part.column_names();
    // An index column is a worst tooth (`…_tooth`) or the planet of one (`…_planet` beside a
    // `…_tooth` of the same prefix).
    let is_index = |c: &str| {
        c.ends_with("_tooth")
            || c.strip_suffix("_planet")
                .is_some_and(|p| columns.contains(&format!("{p}_tooth").as_str()))
    };
    for c in columns
        .iter()
        .filter(|c| c.starts_with("damage_") || c.starts_with("life_h_"))
    {
        let expected = !is_index(c);
        assert_eq!(statistics.iter().any(|s| s == c), expected, "{c} in the summary");
    }
    for c in [
        "damage_bending_planet",
        "life_h_bending_planet",
        "life_h_contact_planet_ringflank",
    ] {
        assert!(statistics.iter().any(|s| s == c), "{c} has a summary row");
    }
    assert!(!statistics
        .iter()
        .any(|s| s == "peak_sp_planet" || s == "peak_pr_planet"));
    // Index columns: counts per value, summing to the instances that have a value.
    let categories = read_table(&dir.path().join("out/categories.parquet")).unwrap();
    let (names, values, counts) = (
        categories.utf8_column("statistic").unwrap(),
        categories.i64_column("value").unwrap(),
        categories.i64_column("count").unwrap(),
    );
    for index in [
        "peak_sp_planet",
        "peak_pr_planet",
        "damage_bending_planet_planet",
        "damage_contact_sun_tooth",
    ] {
        let want = part.opt_i64_column(index).unwrap();
        let mut total = 0;
        for k in (0..names.len()).filter(|&k| names[k] == index) {
            let occurs = want.iter().filter(|v| **v == Some(values[k])).count() as i64;
            assert_eq!(counts[k], occurs, "{index} = {}", values[k]);
            total += counts[k];
        }
        assert_eq!(total, want.iter().flatten().count() as i64, "{index}");
        assert!(total > 0, "{index} has values");
    }
}

#[test]
fn issue13_a_quantile_the_sample_cannot_resolve_is_null_with_a_note() {
    let dir = fatigue_study();
    let summary = read_table(&dir.path().join("out/summary.parquet")).unwrap();
    let statistics = summary.utf8_column("statistic").unwrap();
    let k = statistics.iter().position(|s| s == "peak_sp_force_n").unwrap();
    assert!(
        summary.opt_f64_column("q50").unwrap()[k].is_some(),
        "4 values resolve the median"
    );
    for q in ["q90", "q99", "q999"] {
        assert_eq!(summary.opt_f64_column(q).unwrap()[k], None, "{q} of 4 values");
    }
    assert_eq!(
        summary.opt_utf8_column("quantile_note").unwrap()[k].as_deref(),
        Some("q90 needs n ≥ 10, q99 needs n ≥ 100, q999 needs n ≥ 1000; n = 4")
    );
}

#[test]
fn issue13_infinite_lives_are_counted_not_averaged() {
    // A part with the numeric statistics all null and one life column: two finite lives and
    // two infinite ones (no damage at all).
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("part-0-of-1.parquet");
    let mut t = Table::new();
    t.push("instance", Column::I64(vec![0, 1, 2, 3]));
    t.push("motor_recovery_censored", Column::Bool(vec![false; 4]));
    for name in NUMERIC_STATISTICS {
        t.push(name, Column::OptF64(vec![None; 4]));
    }
    t.push(
        "life_h_bending_sun",
        Column::OptF64(vec![Some(100.0), Some(300.0), Some(f64::INFINITY), Some(f64::INFINITY)]),
    );
    write_table(&path, t, &[], false).unwrap();
    let rows = Rows::open(std::slice::from_ref(&path)).unwrap();
    let table = summary_table(&rows, &["life_h_bending_sun".to_string()]).unwrap();
    let out = dir.path().join("summary.parquet");
    write_table(&out, table, &[], false).unwrap();
    let s = read_table(&out).unwrap();
    let k = s
        .utf8_column("statistic")
        .unwrap()
        .iter()
        .position(|x| x == "life_h_bending_sun")
        .unwrap();
    assert_eq!(s.i64_column("count").unwrap()[k], 4);
    assert_eq!(s.i64_column("n_infinite").unwrap()[k], 2);
    assert_eq!(
        s.opt_f64_column("mean").unwrap()[k],
        Some(200.0),
        "over the finite lives"
    );
    assert_eq!(s.opt_f64_column("sd").unwrap()[k], Some(20000f64.sqrt()));
    assert_eq!(s.opt_f64_column("min").unwrap()[k], Some(100.0));
    assert_eq!(s.opt_f64_column("max").unwrap()[k], None, "infinite: null");
    // B10 as before: the 10 % quantile of all four lives (type 7: 100 + 0.3·200).
    assert_eq!(s.opt_f64_column("b10").unwrap()[k], Some(160.0));
    // The other statistics have no values: count 0, everything null.
    let j = 0;
    assert_eq!(s.i64_column("count").unwrap()[j], 0);
    assert_eq!(s.i64_column("n_null").unwrap()[j], 4);
}

#[test]
fn issue13_a_study_prints_its_exceedance_rows_and_key_statistics() {
    let dir = tempfile::tempdir().unwrap();
    let text = include_str!("../scenarios/seam-inclusions.toml")
        .replace("instances = 10000", "instances = 3")
        .replace("t_from = 0.1 ", "t_from = 0.01 ")
        .replace("t_to = 1.1 ", "t_to = 0.03 ");
    let path = dir.path().join("seam.toml");
    std::fs::write(&path, text).unwrap();
    let out = dir.path().join("out");
    let r = drumdrive_ok(&["study", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&r.stdout);
    let ex = read_table(&out.join("exceedance.parquet")).unwrap();
    let (names, k, n) = (
        ex.utf8_column("statistic").unwrap(),
        ex.i64_column("k").unwrap(),
        ex.i64_column("n").unwrap(),
    );
    assert!(!names.is_empty(), "the seam study has thresholds");
    for i in 0..names.len() {
        let line = stdout
            .lines()
            .find(|l| l.starts_with(&format!("P({} ", names[i])))
            .unwrap_or_else(|| panic!("no line for {}:\n{stdout}", names[i]));
        assert!(line.contains(&format!("({} of {})", k[i], n[i])), "{line}");
    }
    let summary = read_table(&out.join("summary.parquet")).unwrap();
    let at = summary
        .utf8_column("statistic")
        .unwrap()
        .iter()
        .position(|s| s == "peak_sp_force_n")
        .unwrap();
    let max = summary.opt_f64_column("max").unwrap()[at].unwrap();
    assert!(
        stdout.contains(&format!("max {max:.6e} (3 values)")),
        "the key statistics:\n{stdout}"
    );
}
