//! Issue 12 items 1 and 2: instances in vector lanes give the scalar reference's bits, for
//! every lane width, every grouping of the instances and every mix of fates in one vector;
//! and the first 512 rows of the shipped seam study from `drumdrive study` are the rows of
//! the scalar code.

mod common;

use drumdrive::backends::cpu::lanes::{integrate_cases, LaneSteps, WIDTHS};
use drumdrive::backends::cpu::run::{integrate_instances, integrate_series};
use drumdrive::integration::{Fate, SeriesCase, SeriesOutput};
use drumdrive::model::design::Design;
use drumdrive::model::initial::{loaded, synchronous};
use drumdrive::model::params::Params;
use drumdrive::model::rhs_lanes::LaneParams;
use drumdrive::output::parquet::read_table;
use drumdrive::scenario::Scenario;
use drumdrive::stats::window::Window;
use drumdrive::study::plan::StudyPlan;

const SEAM: &str = include_str!("../scenarios/seam-inclusions.toml");

fn plan(text: &str) -> StudyPlan {
    let s = Scenario::from_toml_str(text, "<lanes>").unwrap_or_else(|e| panic!("{e}"));
    StudyPlan::new(&s).unwrap_or_else(|e| panic!("{e}"))
}

/// The seam study at 5 µs over [0.01, 0.04] s with inclusions at 100/s, so that pulse
/// corners (rise and fall within steps) and their grid points are met often.
fn busy_seam() -> String {
    common::edited(
        SEAM.to_string(),
        &[
            ("dt = 2.0e-5 ", "dt = 5.0e-6 "),
            ("t_from = 0.1 ", "t_from = 0.01 "),
            ("t_to = 1.1 ", "t_to = 0.04 "),
            ("rate = 2.0 ", "rate = 100.0 "),
        ],
        "busy seam study",
    )
}

/// Instances `0..n` of `plan` as cases recording every state.
fn cases(plan: &StudyPlan, n: u64) -> Vec<SeriesCase> {
    let how = plan.integration();
    (0..n)
        .map(|i| how.case(how.params(&plan.inputs(i).unwrap()), Some(1)))
        .collect()
}

/// The output's every number as text: `{:?}` prints each f64 so that it reads back to the
/// same value (and −0 as `-0.0`), so equal texts are equal bits for every finite value.
fn text(out: &SeriesOutput) -> String {
    format!("{out:?}")
}

/// Asserts that `cases` integrated `width` at a time give the scalar outputs, and returns how
/// the lanes took the steps.
fn assert_scalar_bits(cases: &[SeriesCase], width: usize) -> LaneSteps {
    let (outputs, taken) = integrate_cases(cases, width);
    assert_eq!(outputs.len(), cases.len());
    for (i, (case, out)) in cases.iter().zip(&outputs).enumerate() {
        let alone = integrate_series::<f64>(case, &mut |_| {});
        assert!(
            text(out) == text(&alone),
            "case {i} at width {width}: {:?} against {:?} alone",
            out.fate,
            alone.fate
        );
    }
    taken
}

#[test]
fn every_width_gives_each_seam_instance_its_scalar_series() {
    // 11 instances: groups of every width end with a partial group.
    let cases = cases(&plan(&busy_seam()), 11);
    let pulses: usize = cases.iter().map(|c| c.params.load.pulses.len()).sum();
    assert!(
        pulses >= 20,
        "the inclusions should bring pulse corners: {pulses} pulses"
    );
    for width in WIDTHS {
        let taken = assert_scalar_bits(&cases, width);
        if width == 1 {
            assert_eq!(taken, LaneSteps::default());
        } else {
            // Most steps in lanes, and some handed to the scalar code (exits, corners).
            let all = taken.common + taken.scalar;
            assert_eq!(all, 11 * cases[0].steps, "width {width}");
            assert!(taken.common as f64 > 0.9 * all as f64, "width {width}: {taken:?}");
            assert!(taken.scalar > 0, "width {width}: {taken:?}");
        }
    }
}

/// Design `d` at 5 µs for `steps` steps from the synchronous or the loaded start, the window
/// from state `from` on, divergence bound `bound` (m), every state recorded.
fn case(d: &Design, steps: u64, from: i64, bound: f64, start_loaded: bool) -> SeriesCase {
    let p = common::params(d, 5e-6);
    SeriesCase {
        initial: if start_loaded {
            loaded(&p).unwrap()
        } else {
            synchronous(&p)
        },
        steps,
        record_every: Some(1),
        max_compression: bound,
        fatigue: None,
        window: Window::new(from, steps as i64, p.dt),
        params: p,
    }
}

#[test]
fn mixed_fates_in_one_vector_keep_their_scalar_bits() {
    // One vector holds an instance that completes, one that runs away to a non-finite state
    // (the sun shaft 1e12 times stiffer), one that stalls (five times the base load from the
    // synchronous start), one beyond a tiny compression bound, and, from the seam study's
    // tolerances, instances that complete: the ended lanes stay in the vector, masked off.
    let d = common::baseline_design();
    let mut stiff = d.clone();
    stiff.shafts.k_mpe *= 1e12;
    let mut heavy = d.clone();
    heavy.load.m0 *= 5.0;
    let steps = 6000;
    let mut group = vec![
        case(&d, steps, 0, 1e-3, true),
        case(&stiff, steps, steps as i64, f64::MAX, false),
        case(&heavy, steps, 0, 1e-3, false),
        case(&d, steps, 0, 1e-9, true),
    ];
    let seam = cases(&plan(&busy_seam()), 4);
    group.extend(seam.into_iter().map(|c| SeriesCase { steps, ..c }));
    let fates: Vec<Fate> = group
        .iter()
        .map(|c| integrate_series::<f64>(c, &mut |_| {}).fate)
        .collect();
    assert!(matches!(fates[0], Fate::Completed), "{fates:?}");
    assert!(matches!(fates[1], Fate::Diverged { step } if step > 0), "{fates:?}");
    assert!(matches!(fates[2], Fate::Stalled { .. }), "{fates:?}");
    assert!(matches!(fates[3], Fate::Diverged { .. }), "{fates:?}");
    for width in [4, 8] {
        let taken = assert_scalar_bits(&group, width);
        assert!(taken.common > taken.scalar, "width {width}: {taken:?}");
    }
}

#[test]
fn only_instances_of_one_structure_share_a_vector() {
    let d = common::baseline_design();
    let p = common::params(&d, 5e-6);
    assert!(LaneParams::<2>::new(&[&p, &p]).is_some());
    let mut backlash = d.clone();
    backlash.planetary.backlash = Some(1e-4);
    let mut steady = d.clone();
    steady.motor.model = drumdrive::model::design::MotorModel::Circuit;
    let mut mean = d.clone();
    mean.planetary.stiffness = drumdrive::model::design::StiffnessModel::Mean;
    let others: Vec<Params<f64>> = [backlash, steady.clone(), mean]
        .iter()
        .map(|d| common::params(d, 5e-6))
        .collect();
    for (i, q) in others.iter().enumerate() {
        assert!(
            LaneParams::<2>::new(&[&p, q]).is_none(),
            "variant {i} shares a vector with the baseline"
        );
    }
    // A steady-state motor is not in lanes even alone; backlash is.
    assert!(LaneParams::<2>::new(&[&others[1], &others[1]]).is_none());
    assert!(LaneParams::<2>::new(&[&others[0], &others[0]]).is_some());
    // Such groups are integrated by the scalar code, with the same bits.
    let mixed = [case(&d, 500, 0, 1e-3, true), case(&steady, 500, 0, 1e-3, true)];
    assert_eq!(assert_scalar_bits(&mixed, 2), LaneSteps::default());
}

#[test]
fn backlash_and_tip_relief_in_lanes_keep_their_scalar_bits() {
    // Tip relief brings the relief ramps; a small backlash, the speed exponent and the pick
    // ripple their branches and terms.
    let mut d = common::baseline_design();
    d.planetary.backlash = Some(2e-6);
    d.planetary.tip_relief = 0.2;
    d.load.beta = 1.5;
    d.load.a_pick = 0.3;
    d.load.n_pick = 3;
    let group: Vec<SeriesCase> = (0..3)
        .map(|i| {
            let mut di = d.clone();
            di.planetary.k_sp *= 1.0 + 0.05 * i as f64;
            case(&di, 4000, 0, 1e-3, true)
        })
        .collect();
    let taken = assert_scalar_bits(&group, 4);
    assert!(taken.common > 0, "{taken:?}");
    // The load reversed to −0.5·M0 for 20 ms drives the teeth across a 1 mm backlash onto
    // their back flanks (as in tests/instance_fates.rs): back contact held in lanes.
    let group: Vec<SeriesCase> = [0.8e-3, 1e-3, 1.2e-3]
        .iter()
        .map(|&b| {
            let mut d = common::baseline_design();
            d.planetary.backlash = Some(b);
            d.load.pulse = vec![drumdrive::model::design::PulseDesign {
                t: 0.002,
                w: 0.02,
                a: -1.5,
                tau: 0.0,
            }];
            case(&d, 8000, 0, 3e-4, true)
        })
        .collect();
    let taken = assert_scalar_bits(&group, 4);
    assert!(taken.common > 0, "{taken:?}");
    let least = group.iter().map(|c| {
        let out = integrate_series::<f64>(c, &mut |_| {});
        (out.fate, out.stats.separations_sp)
    });
    for (fate, separations) in least {
        assert_eq!(fate, Fate::Completed);
        assert!(separations > 0);
    }
}

#[test]
fn the_first_512_rows_of_the_seam_study_are_the_scalar_rows() {
    // `drumdrive study` on the shipped scenario (20 µs, 1.1 s, statistics on), its first 512
    // instances, in lanes of 8 and by the scalar code alone (`DRUMDRIVE_CPU_LANES=1`).
    let dir = tempfile::tempdir().unwrap();
    let run = |lanes: &str| {
        let out = dir.path().join(format!("lanes-{lanes}"));
        let status = std::process::Command::new(env!("CARGO_BIN_EXE_drumdrive"))
            .args([
                "study",
                "scenarios/seam-inclusions.toml",
                "--instances",
                "512",
                "--quiet",
                "--out",
            ])
            .arg(&out)
            .env("DRUMDRIVE_CPU_LANES", lanes)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .status()
            .unwrap();
        assert!(status.success());
        read_table(&out.join("instances/part-0-of-1.parquet")).unwrap()
    };
    let (scalar, lanes) = (run("1"), run("8"));
    assert_eq!(scalar.num_rows(), 512);
    assert_eq!(scalar.column_names(), lanes.column_names());
    for name in scalar.column_names() {
        assert_eq!(
            common::column_text(&scalar, name),
            common::column_text(&lanes, name),
            "column {name}"
        );
    }
    let meta = |t: &drumdrive::output::parquet::ReadTable| t.metadata().get("drumdrive.cpu_lanes").cloned();
    assert_eq!((meta(&scalar), meta(&lanes)), (Some("1".into()), Some("8".into())));
}

#[test]
fn study_instances_in_lanes_are_the_instances_alone() {
    // Base loads beyond the breakdown torque leave some instances without a steady state:
    // they are not integrated, and the rest keep their places and their bits.
    let text = common::edited(
        busy_seam(),
        &[(
            "\"load.m0\" = { dist = \"lognormal\", gsd = 1.105 }",
            "\"load.m0\" = { dist = \"uniform\", min = 5e4, max = 4e5 }",
        )],
        "loads beyond breakdown",
    );
    let plan = plan(&text);
    let how = plan.integration();
    let inputs: Vec<_> = (0..10).map(|i| plan.inputs(i).unwrap()).collect();
    let alone: Vec<String> = inputs
        .iter()
        .map(|x| {
            format!(
                "{:?}",
                drumdrive::backends::cpu::run::integrate_instance::<f64>(x, &how, None).0
            )
        })
        .collect();
    let lacking = alone.iter().filter(|r| r.contains("NoSteadyState")).count();
    assert!(lacking > 0 && lacking < 10, "{lacking} of 10 lack a steady state");
    let in_lanes: Vec<String> = integrate_instances(&inputs, &how, 4)
        .iter()
        .map(|r| format!("{r:?}"))
        .collect();
    assert_eq!(in_lanes, alone);
}

#[test]
fn a_lane_width_that_is_not_one_refuses_to_start() {
    // A mistyped `DRUMDRIVE_CPU_LANES` must not fall back to the CPU's width unnoticed: the
    // study stops before it writes anything, naming the value and the allowed widths.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_drumdrive"))
        .args([
            "study",
            "scenarios/seam-inclusions.toml",
            "--instances",
            "2",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .env("DRUMDRIVE_CPU_LANES", "3")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("DRUMDRIVE_CPU_LANES = \"3\" is not a lane width; allowed: 1, 2, 4 or 8"),
        "{stderr}"
    );
    assert!(!out.join("instances").exists());
}
