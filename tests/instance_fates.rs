//! Issue 10, items 1, 4, 5 and 6: one instance's end never ends a study, and what a row
//! reports is what that instance did. A runaway state ends its instance as `diverged` (no
//! panic); a table motor that leaves its table ends its instance as `outside_table`; a drawn
//! design that breaks a scenario rule is `invalid` with the rule; separation is not
//! divergence, backlash is measured from the back flank; a stall ends the integration at the
//! stall state. The GPU's side of the same rules is in `tests/gpu.rs`.

mod common;

use common::{drumdrive, drumdrive_ok};
use drumdrive::backends::cpu::run::integrate_series;
use drumdrive::integration::{diverges, Fate, InstanceResult, SeriesCase};
use drumdrive::model::design::{Design, MotorModel, TorqueTable};
use drumdrive::model::initial::synchronous;
use drumdrive::output::parquet::read_table;
use drumdrive::stats::window::Window;
use drumdrive::study::plan::StudyPlan;
use drumdrive::study::rows::{self, Row};
use std::path::Path;

const SEAM: &str = include_str!("../scenarios/seam-inclusions.toml");

/// Design `d` at 5 µs from the synchronous start for `steps` steps, the window the whole run,
/// divergence bound `bound` (m), every 100th state recorded.
fn case(d: &Design, steps: u64, bound: f64) -> SeriesCase {
    windowed(d, steps, bound, 0)
}

/// [`case`] with the window from state `from` on.
fn windowed(d: &Design, steps: u64, bound: f64, from: i64) -> SeriesCase {
    let p = common::params(d, 5e-6);
    SeriesCase {
        initial: synchronous(&p),
        steps,
        record_every: Some(100),
        max_compression: bound,
        fatigue: None,
        window: Window::new(from, steps as i64, p.dt),
        params: p,
    }
}

#[test]
fn item1_a_runaway_state_diverges_instead_of_panicking() {
    // Drawn far beyond their physical ranges (the study refuses such designs, item 4), these
    // designs run away at 5 µs; with no compression bound only the non-finite state stops
    // them, through stages whose mesh position is NaN (it panicked in mesh.rs). The window
    // is the last step only: a runaway speed would otherwise read as a stall at once.
    let mut stiff = common::baseline_design();
    stiff.shafts.k_mpe *= 1e12;
    let mut strong = common::baseline_design();
    strong.motor.u *= 1e9;
    for (name, d) in [("k_mpe × 1e12", stiff), ("u × 1e9", strong)] {
        for f32 in [false, true] {
            let c = windowed(&d, 20_000, f64::MAX, 20_000);
            let out = if f32 {
                integrate_series::<f32>(&c, &mut |_| {})
            } else {
                integrate_series::<f64>(&c, &mut |_| {})
            };
            let Fate::Diverged { step } = out.fate else {
                panic!("{name} (f32 {f32}): {:?}", out.fate)
            };
            assert!(step > 0 && step < 20_000, "{name}: diverged at step {step}");
            assert!(out.fatigue.is_none());
        }
    }
}

/// The baseline driven by a measured table that ends at 150 rad/s: the synchronous start
/// (157.08 rad/s) is inside it; under the base load the motor slows below it.
fn table_design(lowest: f64) -> Design {
    let mut d = common::baseline_design();
    d.motor.model = MotorModel::Table;
    d.motor.table = Some(TorqueTable {
        speed: vec![lowest, 155.0, 157.2],
        torque: vec![8000.0, 3000.0, -200.0],
    });
    d
}

#[test]
fn item1_a_table_motor_leaving_its_table_ends_that_instance_with_the_reason() {
    let c = case(&table_design(156.5), 40_000, 1e-3);
    let out = integrate_series::<f64>(&c, &mut |_| {});
    let Fate::OutsideTable { step } = out.fate else {
        panic!("{:?}", out.fate)
    };
    assert!(step > 0 && step < 40_000);
    let reason = out.reason.expect("the excursion is described");
    assert!(
        reason.contains("outside the measured torque table [156.5, 157.2] rad/s"),
        "{reason}"
    );
    // The same motor with a table that reaches low enough completes.
    let out = integrate_series::<f64>(&case(&table_design(100.0), 40_000, 1e-3), &mut |_| {});
    assert_eq!(out.fate, Fate::Completed);
}

#[test]
fn item5_the_divergence_rule_separates_backlash_from_divergence() {
    let bound = 1e-3;
    // Without backlash a mesh may open by any amount: that is separation.
    assert!(!diverges(-5e-3, None, bound));
    assert!(!diverges(-1.0, None, bound));
    // With backlash b the back flank closes at δ = −b: −(δ + b) is its compression.
    assert!(!diverges(-2.5e-3, Some(2e-3), bound), "inside the backlash");
    assert!(!diverges(-2.9e-3, Some(2e-3), bound), "0.9 mm on the back flank");
    assert!(diverges(-3.1e-3, Some(2e-3), bound), "1.1 mm on the back flank");
    // The front flank and non-finite values.
    assert!(!diverges(0.9e-3, Some(2e-3), bound));
    assert!(diverges(1.1e-3, None, bound));
    assert!(diverges(f64::NAN, None, bound));
    assert!(diverges(f64::INFINITY, Some(1e-4), bound));
    assert!(diverges(f64::NEG_INFINITY, None, bound));
}

/// The baseline from its loaded steady state with the load reversed to −0.5·M0 for 20 ms from
/// 2 ms on (amplitude −1.5: beyond a scenario's (−1, 100], which keeps a seam load positive,
/// but a plain way to drive the teeth across their backlash), backlash `b`.
fn reversal(backlash: Option<f64>) -> Design {
    let mut d = common::baseline_design();
    d.planetary.backlash = backlash;
    d.load.pulse = vec![drumdrive::model::design::PulseDesign {
        t: 0.002,
        w: 0.02,
        a: -1.5,
        tau: 0.0,
    }];
    d
}

/// The most negative mesh compression of `d` over `steps` steps from the loaded start, m.
fn least_compression(d: &Design, steps: u64) -> f64 {
    let p = common::params(d, 5e-6);
    let mut it = drumdrive::backends::cpu::Integrator::new(&p, drumdrive::model::initial::loaded(&p).unwrap());
    let mut least = f64::INFINITY;
    for _ in 0..steps {
        it.step(&mut |_| {}).unwrap();
        let e = it.eval();
        for m in e.sp[..p.planets].iter().chain(&e.pr[..p.planets]) {
            least = least.min(m.compression);
        }
    }
    least
}

#[test]
fn item5_backlash_larger_than_the_bound_is_not_divergence() {
    // Backlash 1 mm, bound 0.3 mm: the teeth cross the whole backlash and load the back
    // flanks. The old rule (|δ| beyond the bound) called that divergence.
    let (b, bound, steps) = (1e-3, 3e-4, 8000);
    let d = reversal(Some(b));
    let least = least_compression(&d, steps);
    assert!(least < -b && -(least + b) < bound, "least compression {least:e} m");
    let out = integrate_series::<f64>(&loaded_case(&d, steps, bound), &mut |_| {});
    assert_eq!(out.fate, Fate::Completed);
    assert!(out.stats.separations_sp > 0 && out.stats.separations_pr > 0);
    // Without backlash the mesh opens by millimetres: separation, not divergence.
    let d = reversal(None);
    let least = least_compression(&d, steps);
    assert!(least < -bound, "least compression {least:e} m");
    let out = integrate_series::<f64>(&loaded_case(&d, steps, bound), &mut |_| {});
    assert_eq!(out.fate, Fate::Completed);
    assert!(out.stats.peak_sp.is_some(), "the row keeps its peaks");
}

/// [`case`] from the loaded steady state.
fn loaded_case(d: &Design, steps: u64, bound: f64) -> SeriesCase {
    let c = case(d, steps, bound);
    SeriesCase {
        initial: drumdrive::model::initial::loaded(&c.params).unwrap(),
        ..c
    }
}

/// `SEAM` with `instances` instances over a short window [0.01, `t_to`] s, its own tolerances
/// replaced by `tolerances` (TOML lines) and `extra` lines appended to `[study]`.
fn seam_study(instances: u64, tolerances: &str, extra: &str, t_to: f64) -> String {
    let (bound, extra) = match extra.strip_prefix("max_compression_m = ") {
        Some(b) => (b, ""),
        None => ("1.0e-3", extra),
    };
    let start = SEAM.find("[study.tolerances]").unwrap();
    let end = SEAM[start..].find("\n[study.errors]").unwrap() + start;
    let text = format!("{}[study.tolerances]\n{tolerances}\n{}", &SEAM[..start], &SEAM[end..]);
    text.replace("instances = 10000", &format!("instances = {instances}"))
        .replace("t_from = 0.1 ", "t_from = 0.01 ")
        .replace("t_to = 1.1 ", &format!("t_to = {t_to} "))
        .replace("seed = 20240611", &format!("seed = 20240611\n{extra}"))
        .replace("max_compression_m = 1.0e-3", &format!("max_compression_m = {bound}"))
}

/// Runs `drumdrive study` on `text` into `dir/out`; returns (stdout, stderr).
fn study(dir: &Path, text: &str) -> (String, String) {
    let path = dir.join("s.toml");
    std::fs::write(&path, text).unwrap();
    let out = dir.join("out");
    let r = drumdrive_ok(&["study", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    (
        String::from_utf8_lossy(&r.stdout).into_owned(),
        String::from_utf8_lossy(&r.stderr).into_owned(),
    )
}

#[test]
fn item4_an_instance_beyond_its_own_rk4_limit_is_invalid_with_the_rule() {
    let dir = tempfile::tempdir().unwrap();
    let n = 40;
    let text = seam_study(
        n,
        "\"planetary.k_sp\" = { dist = \"uniform\", min = 1e9, max = 1e11 }",
        "",
        0.03,
    );
    let (stdout, stderr) = study(dir.path(), &text);
    let rows = read_table(&dir.path().join("out/instances/part-0-of-1.parquet")).unwrap();
    let k_sp = rows.f64_column("in_planetary_k_sp_n_m").unwrap();
    let fate = rows.utf8_column("fate").unwrap();
    let reason = rows.opt_utf8_column("invalid_reason").unwrap();
    let peak = rows.opt_f64_column("peak_sp_force_n").unwrap();
    let invalid = rows.bool_column("invalid").unwrap();
    let mut n_invalid = 0;
    for i in 0..n as usize {
        // The RK4 limit is 1.88 µs at k_sp = 4.9e12 N/m (the issue) and scales about as
        // 1/√k_sp: the seam's 20 µs is exceeded above about 4.4e10 N/m (20.9 µs at 4e10,
        // 19.7 µs at 4.5e10). Well clear of the edge both ways:
        if k_sp[i] > 6e10 {
            assert_eq!(fate[i], "invalid", "instance {i}, k_sp {:e}", k_sp[i]);
            let why = reason[i].as_deref().unwrap();
            assert!(
                why.starts_with("run.dt = 0.00002: above the largest stable RK4 step"),
                "{why}"
            );
            assert!(invalid[i] && peak[i].is_none());
            n_invalid += 1;
        }
        if k_sp[i] < 3e10 {
            assert_eq!(fate[i], "completed", "instance {i}, k_sp {:e}", k_sp[i]);
            assert!(reason[i].is_none() && peak[i].is_some());
        }
    }
    let counted = fate.iter().filter(|f| *f == "invalid").count();
    assert!(n_invalid >= 1 && counted >= n_invalid, "{counted} invalid of {n}");
    assert!(
        k_sp.iter().any(|&k| k < 3e10),
        "some instance is clear below the limit: {k_sp:?}"
    );
    assert!(stdout.contains(&format!("{counted} invalid")), "{stdout}");
    assert!(
        stderr.contains(&format!("warning: {counted} of {n} instances")) && stderr.contains("the commonest: run.dt"),
        "{stderr}"
    );
    let summary = read_table(&dir.path().join("out/summary.parquet")).unwrap();
    assert_eq!(summary.metadata()["drumdrive.fate.invalid"], counted.to_string());
    assert_eq!(
        summary.metadata()["drumdrive.fate.completed"],
        (n as usize - counted).to_string()
    );
    // p_conservative counts them as exceeding every threshold.
    let ex = read_table(&dir.path().join("out/exceedance.parquet")).unwrap();
    let (k, n) = (ex.i64_column("k").unwrap(), ex.i64_column("n").unwrap());
    let p_cons = ex.opt_f64_column("p_conservative").unwrap();
    let want = (k[0] + counted as i64) as f64 / (n[0] + counted as i64) as f64;
    assert_eq!(n[0], rows.num_rows() as i64 - counted as i64);
    assert_eq!(p_cons[0], Some(want));
}

#[test]
fn item4_a_few_invalid_instances_do_not_warn() {
    // One instance in 200 would be 0.5 %: below the 1 % that warns. Here none is invalid,
    // and the fates are still counted on stdout.
    let dir = tempfile::tempdir().unwrap();
    let (stdout, stderr) = study(dir.path(), &seam_study(3, "", "", 0.03));
    assert!(stdout.contains("(3 instances: 3 completed)"), "{stdout}");
    assert!(!stderr.contains("warning"), "{stderr}");
}

#[test]
fn item6_a_stalled_instance_stops_at_its_stall_and_keeps_what_came_before() {
    // Base loads from 40 to 400 kN·m from the synchronous start (which needs no steady
    // state): the heavier ones stall in the start's speed dip.
    let dir = tempfile::tempdir().unwrap();
    let n = 16;
    let text = seam_study(n, "\"load.m0\" = { dist = \"uniform\", min = 4e4, max = 4e5 }", "", 0.2)
        .replace("start = \"loaded\"", "start = \"synchronous\"");
    study(dir.path(), &text);
    let rows = read_table(&dir.path().join("out/instances/part-0-of-1.parquet")).unwrap();
    let fate = rows.utf8_column("fate").unwrap();
    let stalled = rows.bool_column("stalled").unwrap();
    let stall_t = rows.opt_f64_column("stall_time_s").unwrap();
    let min_speed = rows.opt_f64_column("min_motor_speed_rad_s").unwrap();
    let drop = rows.opt_f64_column("motor_speed_drop_rad_s").unwrap();
    let m0 = rows.f64_column("in_load_m0_nm").unwrap();
    let n_stalled = fate.iter().filter(|f| *f == "stalled").count();
    assert!(n_stalled >= 1 && n_stalled < n as usize, "{fate:?}");
    let heaviest_running = (0..n as usize).filter(|&i| fate[i] == "completed").map(|i| m0[i]);
    let lightest_stalled = (0..n as usize).filter(|&i| fate[i] == "stalled").map(|i| m0[i]);
    assert!(
        heaviest_running.fold(0.0, f64::max) < lightest_stalled.fold(f64::INFINITY, f64::min),
        "a heavier load stalls first: {m0:?} {fate:?}"
    );
    for i in 0..n as usize {
        assert_eq!(stalled[i], fate[i] == "stalled", "instance {i}");
        if fate[i] == "stalled" {
            let t = stall_t[i].unwrap();
            assert!((0.01..=0.2).contains(&t), "stall at {t} s");
            // Nothing after the stall: no backwards running, the drop is the drop up to it.
            assert!(min_speed[i].unwrap() > 0.0, "instance {i}: {:?}", min_speed[i]);
            assert!(drop[i].is_some());
        }
    }
}

#[test]
fn item5_a_diverged_instance_keeps_its_separations_and_run_sets_the_bound() {
    // `[run] max_compression_m` is the bound of a plain run: 10 nm diverges at once.
    let dir = tempfile::tempdir().unwrap();
    let text = include_str!("../scenarios/paper-dynamic.toml").replace(
        "start = \"synchronous\"",
        "start = \"synchronous\"\nmax_compression_m = 1e-7",
    );
    let path = dir.path().join("tight.toml");
    std::fs::write(&path, text).unwrap();
    let out = dir.path().join("run");
    let r = drumdrive(&["run", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("the integration diverged at t = "), "{stderr}");
    assert!(!out.join("timeseries.parquet").exists());
    // A study with the same bound: every instance diverges (at the loaded start's static
    // compression), the study completes.
    let study_dir = tempfile::tempdir().unwrap();
    let (stdout, _) = study(study_dir.path(), &seam_study(2, "", "max_compression_m = 1e-7", 0.03));
    assert!(stdout.contains("(2 instances: 2 diverged)"), "{stdout}");
    let rows = read_table(&study_dir.path().join("out/instances/part-0-of-1.parquet")).unwrap();
    assert_eq!(rows.opt_f64_column("peak_sp_force_n").unwrap(), [None, None]);
    assert_eq!(rows.utf8_column("fate").unwrap(), ["diverged", "diverged"]);
    assert_eq!(rows.opt_f64_column("diverged_time_s").unwrap(), [Some(0.0), Some(0.0)]);
}

#[test]
fn item5_a_diverged_instance_keeps_its_stall_and_separations_in_its_row() {
    let scenario = drumdrive::scenario::Scenario::from_toml_str(SEAM, "seam").unwrap();
    let plan = StudyPlan::new(&scenario.with_instances(1).unwrap()).unwrap();
    let inputs = plan.inputs(0).unwrap();
    let how = plan.integration();
    let params = how.params(&inputs);
    let case = how.case(params.clone(), None);
    let mut out = integrate_series::<f64>(&case, &mut |_| {});
    // As if it had separated and stalled before diverging at step 9000.
    out.stats.separations_sp = 3;
    out.stats.stall_step = Some(8000);
    out.fate = Fate::Diverged { step: 9000 };
    let result = InstanceResult::of_series(&params, &how, &out);
    let t = rows::table(&[Row { inputs, result }], plan.scalar_columns(), None);
    let path = tempfile::tempdir().unwrap();
    let file = path.path().join("row.parquet");
    drumdrive::output::parquet::write_table(&file, t, &[], false).unwrap();
    let row = read_table(&file).unwrap();
    assert_eq!(row.opt_i64_column("separations_sp").unwrap(), [Some(3)]);
    assert_eq!(row.bool_column("stalled").unwrap(), [true]);
    assert_eq!(row.opt_f64_column("stall_time_s").unwrap(), [Some(8000.0 * params.dt)]);
    assert_eq!(
        row.opt_f64_column("diverged_time_s").unwrap(),
        [Some(9000.0 * params.dt)]
    );
    assert_eq!(
        row.opt_f64_column("peak_sp_force_n").unwrap(),
        [None],
        "no window statistics"
    );
    assert_eq!(row.utf8_column("fate").unwrap(), ["diverged"]);
}

#[test]
fn item6_a_step_above_the_recommended_step_warns() {
    let dir = tempfile::tempdir().unwrap();
    // 40 µs: under the 84 µs limit, above the recommended 20.6 µs.
    let text = include_str!("../scenarios/paper-dynamic.toml")
        .replace("dt = 2.0e-5 ", "dt = 4.0e-5 ")
        .replace("t_end = 2.0 ", "t_end = 0.02 ");
    let path = dir.path().join("coarse.toml");
    std::fs::write(&path, text).unwrap();
    let out = dir.path().join("run");
    let r = drumdrive_ok(&["run", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(
        stderr.contains("warning: ") && stderr.contains("run.dt = 0.00004 s is above the recommended step 2.063e-5 s"),
        "{stderr}"
    );
    // The shipped 20 µs does not warn.
    let text = include_str!("../scenarios/paper-dynamic.toml").replace("t_end = 2.0 ", "t_end = 0.02 ");
    std::fs::write(&path, text).unwrap();
    let r = drumdrive_ok(&["run", path.to_str().unwrap(), "--out", out.to_str().unwrap(), "--force"]);
    assert!(!String::from_utf8_lossy(&r.stderr).contains("warning"));
}
