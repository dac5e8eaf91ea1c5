//! Study inputs: the `[study]` section's validation, and the plan's draws — reproducible
//! streams (the prefix property), Latin hypercube strata, the distributions' moments and
//! KS distance, ISO 1328-1 tooth errors, and the inclusions' Poisson process and cap.

use drumdrive::integration::InstanceInputs;
use drumdrive::model::design::real_parameter_unit;
use drumdrive::sampling::Distribution;
use drumdrive::scenario::study::SamplingDesign;
use drumdrive::scenario::{Scenario, ScenarioError};
use drumdrive::study::plan::{scalar_column, PlanError, StudyPlan};
use std::f64::consts::PI;

const SEAM: &str = include_str!("../scenarios/seam-inclusions.toml");
/// The synchronous-start baseline without a study.
const BASE: &str = include_str!("../scenarios/paper-dynamic.toml");
/// The smallest valid study of [`BASE`].
const MINIMAL: &str = "[study]\ninstances = 10\nseed = 1\ndesign = \"random\"\nt_from = 0.1\nt_to = 0.2\n";

fn seam() -> Scenario {
    Scenario::from_toml_str(SEAM, "seam-inclusions.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// [`BASE`] with the `[study]` text `study` (and its sub-tables) appended.
fn with_study(study: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml_str(&format!("{BASE}\n{study}"), "<study>")
}

fn valid(study: &str) -> Scenario {
    with_study(study).unwrap_or_else(|e| panic!("{e}"))
}

fn plan(s: &Scenario) -> StudyPlan {
    StudyPlan::new(s).unwrap_or_else(|e| panic!("{e}"))
}

fn inputs(p: &StudyPlan, i: u64) -> InstanceInputs {
    p.inputs(i).unwrap_or_else(|e| panic!("{e}"))
}

/// Asserts that [`MINIMAL`] plus `extra` is rejected with a message containing every part.
fn rejects(extra: &str, parts: &[&str]) {
    rejects_study(&format!("{MINIMAL}{extra}"), parts);
}

/// Asserts that `study` is rejected with a message containing every part.
fn rejects_study(study: &str, parts: &[&str]) {
    let msg = match with_study(study) {
        Err(e @ ScenarioError::Invalid { .. }) => e.to_string(),
        Err(e) => panic!("expected a validation error, got: {e}"),
        Ok(_) => panic!("expected a validation error, the study is valid:\n{study}"),
    };
    for part in parts {
        assert!(msg.contains(part), "message lacks {part:?}:\n{msg}");
    }
}

/// [`MINIMAL`] with `key = value` replaced.
fn minimal_with(key: &str, value: &str) -> String {
    let line = MINIMAL.lines().find(|l| l.starts_with(&format!("{key} ="))).unwrap();
    MINIMAL.replace(line, &format!("{key} = {value}"))
}

/// A tolerance table with one entry.
fn tolerance(key: &str, spec: &str) -> String {
    format!("[study.tolerances]\n\"{key}\" = {spec}\n")
}

/// Valid inclusions with `field` replaced by `spec`.
fn inclusions_with(field: &str, spec: &str) -> String {
    let mut fields = [
        ("rate", "2.0"),
        ("amplitude", "{ dist = \"lognormal\", median = 0.5, gsd = 1.6 }"),
        ("width", "{ dist = \"uniform\", min = 0.02, max = 0.1 }"),
        ("tau", "{ dist = \"uniform\", min = 0.0, max = 0.3 }"),
    ];
    for f in fields.iter_mut().filter(|f| f.0 == field) {
        f.1 = spec;
    }
    let lines: Vec<String> = fields.iter().map(|(k, v)| format!("{k} = {v}")).collect();
    format!("[study.inclusions]\n{}\n", lines.join("\n"))
}

fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// Sample variance (n − 1).
fn variance(xs: &[f64]) -> f64 {
    let m = mean(xs);
    xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (xs.len() - 1) as f64
}

/// Kolmogorov–Smirnov distance of the sample from the CDF `cdf`.
fn ks_distance(xs: &[f64], cdf: impl Fn(f64) -> f64) -> f64 {
    let mut sorted = xs.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len() as f64;
    sorted
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            let f = cdf(x);
            (f - i as f64 / n).max((i + 1) as f64 / n - f)
        })
        .fold(0.0, f64::max)
}

/// Mean and variance within 4 standard errors of `dist`'s, KS distance below 1.63/√n (1 %).
fn assert_sample_of(xs: &[f64], dist: &Distribution, what: &str) {
    let n = xs.len() as f64;
    let (m, v) = (mean(xs), variance(xs));
    let se_mean = (dist.variance() / n).sqrt();
    assert!(
        (m - dist.mean()).abs() < 4.0 * se_mean,
        "{what}: mean {m} vs {} (se {se_mean})",
        dist.mean()
    );
    let fourth = xs.iter().map(|x| (x - m).powi(4)).sum::<f64>() / n;
    let se_var = ((fourth - v * v) / n).sqrt();
    assert!(
        (v - dist.variance()).abs() < 4.0 * se_var,
        "{what}: variance {v} vs {} (se {se_var})",
        dist.variance()
    );
    let d = ks_distance(xs, |x| dist.cdf(x));
    assert!(d < 1.63 / n.sqrt(), "{what}: KS distance {d}");
}

/// Four tolerances, one per distribution kind (a normal truncated on both sides).
const FOUR_KINDS: &str = "[study.tolerances]
\"planetary.k_sp\" = { dist = \"normal\", rel_sd = 0.1, min = 2.2e9, max = 2.9e9 }
\"load.m0\" = { dist = \"lognormal\", gsd = 1.2 }
\"drum.j\" = { dist = \"uniform\", min = 1000.0, max = 1400.0 }
\"shafts.j_mpe\" = { dist = \"triangular\", min = 7.0, mode = 7.5, max = 9.5 }
";

fn four_kinds(design: &str, n: u64) -> StudyPlan {
    let study = minimal_with("design", design).replace("instances = 10", &format!("instances = {n}"));
    plan(&valid(&format!("{study}{FOUR_KINDS}")))
}

/// Column k of the scalars of every instance.
fn scalar_samples(p: &StudyPlan) -> Vec<Vec<f64>> {
    let rows: Vec<Vec<f64>> = (0..p.instances()).map(|i| inputs(p, i).scalars).collect();
    (0..p.scalar_columns().len())
        .map(|k| rows.iter().map(|r| r[k]).collect())
        .collect()
}

#[test]
fn the_seam_scenario_parses_with_its_study() {
    let s = seam();
    let study = s.study().expect("a [study] section");
    assert_eq!(study.instances, 10_000);
    assert_eq!(study.design, SamplingDesign::Random);
    assert_eq!((study.t_from, study.t_to), (0.1, 1.1));
    assert_eq!(study.errors.as_ref().and_then(|e| e.grade), Some(7));
    assert_eq!(study.inclusions.as_ref().map(|i| i.rate), Some(2.0));
    let p = plan(&s);
    assert_eq!(
        p.scalar_columns(),
        [
            "in_drum_j_kgm2",
            "in_load_m0_nm",
            "in_motor_u_v",
            "in_planetary_j_c_kgm2",
            "in_planetary_k_pr_n_m",
            "in_planetary_k_sp_n_m",
            "in_shafts_j_mpe_kgm2",
        ]
    );
    let how = p.integration();
    // 0.1 s and 1.1 s on the 20 µs grid.
    assert_eq!((how.window.n_from, how.window.n_to, how.dt), (5_000, 55_000, 2e-5));
    assert_eq!(how.max_compression, 1e-3);
}

#[test]
fn resolved_text_reads_back_to_the_same_scenario() {
    let s = seam().with_instances(100).unwrap();
    let text = s.resolved_text();
    let back = Scenario::from_toml_str(&text, "<resolved>").unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(back.design(), s.design());
    assert_eq!(back.run(), s.run());
    assert_eq!(back.study(), s.study());
    assert_eq!(back.study().unwrap().instances, 100);
    assert_eq!(back.resolved_text(), text);
    assert_eq!(s.text(), SEAM, "the text read stays unchanged");
}

#[test]
fn resolved_text_keeps_optional_fields() {
    let tooth = "[[errors.tooth]]\ngear = \"planet\"\nplanet = 2\ntooth = 3\nflank = \"ring\"\nf_fa = 2e-6\n\n[load]";
    let base = BASE
        .replace("lm = 34.06e-3", "lm = 34.06e-3\nmk = 5000.0")
        .replace("[load]", tooth);
    let mk = tolerance("motor.mk", "{ dist = \"triangular\", min = 4000.0, max = 6000.0 }");
    let s = Scenario::from_toml_str(&format!("{base}\n{MINIMAL}{mk}"), "<optional>").unwrap_or_else(|e| panic!("{e}"));
    let back = Scenario::from_toml_str(&s.resolved_text(), "<resolved>").unwrap();
    assert_eq!(back.design(), s.design());
    assert_eq!(back.study(), s.study());
    assert_eq!(back.design().motor.mk, Some(5000.0));
    assert_eq!(back.design().errors.tooth.len(), 1);
}

#[test]
fn with_instances_is_validated_and_needs_a_study() {
    let e = seam().with_instances(0).unwrap_err().to_string();
    assert!(e.contains("study.instances = 0: must be in 1..="), "{e}");
    let base = Scenario::from_toml_str(BASE, "<base>").unwrap();
    let e = base.with_instances(5).unwrap_err().to_string();
    assert!(
        e.contains("study.instances = 5 (--instances): needs a [study] section"),
        "{e}"
    );
    let e = StudyPlan::new(&base).unwrap_err().to_string();
    assert!(e.contains("has no [study] section"), "{e}");
}

#[test]
fn random_design_gives_the_first_instances_of_any_study_size() {
    let full = plan(&seam());
    let first = plan(&seam().with_instances(100).unwrap());
    assert_eq!(first.instances(), 100);
    for i in 0..100 {
        let (a, b) = (inputs(&first, i), inputs(&full, i));
        // Debug prints every f64 in its shortest round-trip form: equal text is equal bits.
        assert_eq!(format!("{a:?}"), format!("{b:?}"), "instance {i}");
        assert_eq!(a, b);
    }
    assert!(first.inputs(100).is_err(), "instance 100 is beyond a study of 100");
}

#[test]
fn inputs_differ_between_instances_and_seeds() {
    let p = plan(&seam());
    assert_ne!(inputs(&p, 0).scalars, inputs(&p, 1).scalars);
    let reseeded = plan(&Scenario::from_toml_str(&SEAM.replace("seed = 20240611", "seed = 7"), "<seed>").unwrap());
    assert_ne!(inputs(&p, 0).scalars, inputs(&reseeded, 0).scalars);
    assert_ne!(inputs(&p, 0).records, inputs(&reseeded, 0).records);
}

#[test]
fn drawn_values_are_set_in_the_instance_design() {
    let p = plan(&seam());
    let x = inputs(&p, 3);
    let mut d = x.design.clone();
    for (k, (path, _)) in p.tolerances().enumerate() {
        assert_eq!(*d.real_parameter_mut(path).unwrap(), x.scalars[k], "{path}");
        assert_eq!(scalar_column(path).as_deref(), Some(p.scalar_columns()[k].as_str()));
    }
}

#[test]
fn lhs_puts_one_instance_in_each_stratum_of_each_parameter() {
    let n = 500;
    let p = four_kinds("\"lhs\"", n);
    assert_eq!(p.design_kind(), SamplingDesign::Lhs);
    let dists: Vec<Distribution> = p.tolerances().map(|(_, d)| d).collect();
    for (k, xs) in scalar_samples(&p).iter().enumerate() {
        let mut hits = vec![0u32; n as usize];
        for &x in xs {
            hits[(dists[k].cdf(x) * n as f64).floor() as usize] += 1;
        }
        assert!(
            hits.iter().all(|&h| h == 1),
            "{}: strata hit {hits:?}",
            p.scalar_columns()[k]
        );
    }
}

#[test]
fn drawn_tolerances_follow_their_distributions() {
    let p = four_kinds("\"random\"", 4000);
    let dists: Vec<(String, Distribution)> = p.tolerances().map(|(s, d)| (s.to_string(), d)).collect();
    let kinds: Vec<&str> = dists
        .iter()
        .map(|(_, d)| match d {
            Distribution::Normal { .. } => "normal",
            Distribution::Uniform { .. } => "uniform",
            Distribution::LogNormal { .. } => "lognormal",
            Distribution::Triangular { .. } => "triangular",
        })
        .collect();
    assert_eq!(
        kinds,
        ["uniform", "lognormal", "normal", "triangular"],
        "key order: drum, load, planetary, shafts"
    );
    for ((path, dist), xs) in dists.iter().zip(scalar_samples(&p)) {
        assert_sample_of(&xs, dist, path);
    }
}

#[test]
fn a_normal_tolerance_defaults_to_the_nominal_mean_and_rel_sd() {
    let p = plan(&seam());
    let (_, u) = p.tolerances().find(|(path, _)| *path == "motor.u").unwrap();
    assert_eq!(
        u,
        Distribution::Normal {
            mean: 658.2,
            sd: 0.03 * 658.2,
            min: Some(592.38),
            max: Some(724.02)
        }
    );
    assert!(real_parameter_unit("planetary.zs").is_none());
}

/// ISO 1328-1:2013 unrounded, grade 7, m = 8 mm: (fpT, ffαT) in µm for z teeth.
fn iso_grade_7(z: f64) -> (f64, f64) {
    let m = 8.0;
    let factor = 2f64.sqrt().powi(7 - 5);
    ((0.001 * m * z + 0.4 * m + 5.0) * factor, (0.55 * m + 5.0) * factor)
}

#[test]
fn iso_grade_7_tooth_errors_have_the_iso_spreads() {
    let p = plan(&seam().with_instances(1000).unwrap());
    let all: Vec<InstanceInputs> = (0..p.instances()).map(|i| inputs(&p, i)).collect();
    let (fpt, ffa) = iso_grade_7(16.0);
    assert!((fpt - 16.656).abs() < 1e-12 && (ffa - 18.8).abs() < 1e-12);
    type Fields = fn(&InstanceInputs) -> (Vec<f64>, Vec<f64>);
    let gears: [(&str, f64, Fields); 3] = [
        ("sun", 16.0, |x| {
            (
                x.records.sun.iter().map(|r| r.f_pt).collect(),
                x.records.sun.iter().map(|r| r.f_fa).collect(),
            )
        }),
        ("ring", 68.0, |x| {
            (
                x.records.ring.iter().map(|r| r.f_pt).collect(),
                x.records.ring.iter().map(|r| r.f_fa).collect(),
            )
        }),
        ("planets", 26.0, |x| {
            let teeth = x.records.planets.iter().flatten();
            (
                teeth.clone().map(|r| r.f_pt).collect(),
                teeth.flat_map(|r| [r.f_fa_sun, r.f_fa_ring]).collect(),
            )
        }),
    ];
    for (gear, z, fields) in gears {
        let (fpt, ffa) = iso_grade_7(z);
        let (pitch, form): (Vec<f64>, Vec<f64>) =
            all.iter().map(fields).fold((vec![], vec![]), |(mut p, mut f), (a, b)| {
                p.extend(a);
                f.extend(b);
                (p, f)
            });
        let sd_expected = fpt * 1e-6 / (3.0 * 2f64.sqrt());
        let sd = variance(&pitch).sqrt();
        assert!(
            (sd / sd_expected - 1.0).abs() < 0.05,
            "{gear}: f_pt sd {sd} vs {sd_expected}"
        );
        let abs_expected = ffa * 1e-6 / 6.0 * (2.0 / PI).sqrt();
        assert!(form.iter().all(|&f| f >= 0.0), "{gear}: f_fa ≥ 0");
        assert!(
            (mean(&form) / abs_expected - 1.0).abs() < 0.05,
            "{gear}: mean f_fa {} vs {abs_expected}",
            mean(&form)
        );
    }
    let phases: Vec<f64> = all
        .iter()
        .flat_map(|x| {
            let r = &x.records;
            let plain = r.sun.iter().chain(&r.ring).map(|t| t.phi);
            plain
                .chain(r.planets.iter().flatten().flat_map(|t| [t.phi_sun, t.phi_ring]))
                .collect::<Vec<_>>()
        })
        .collect();
    assert!(phases.iter().all(|&f| (0.0..2.0 * PI).contains(&f)), "φ in [0, 2π)");
    let d = ks_distance(&phases, |x| x / (2.0 * PI));
    assert!(d < 1.63 / (phases.len() as f64).sqrt(), "φ KS distance {d}");
}

#[test]
fn without_study_errors_the_teeth_are_the_scenarios() {
    let p = plan(&valid(MINIMAL));
    let x = inputs(&p, 0);
    assert_eq!(x.records, drumdrive::model::teeth::ToothRecords::from_design(&x.design));
    assert!(x.inclusions.is_empty() && x.scalars.is_empty());
}

#[test]
fn explicit_error_distributions_draw_their_fields_only() {
    let p = plan(&valid(&format!(
        "{MINIMAL}[study.errors]\nf_pt = {{ dist = \"uniform\", min = -2e-6, max = 2e-6 }}\n"
    )));
    let x = inputs(&p, 0);
    let all_pitch: Vec<f64> = x.records.sun.iter().map(|r| r.f_pt).collect();
    assert!(all_pitch.iter().all(|f| f.abs() < 2e-6) && all_pitch[0] != all_pitch[1]);
    assert!(
        x.records.sun.iter().all(|r| r.f_fa == 1e-6 && r.phi == 0.0),
        "f_fa and phi stay the scenario's"
    );
}

#[test]
fn inclusions_are_a_poisson_process_over_the_window() {
    let s = seam().with_instances(4000).unwrap();
    let p = plan(&s);
    let own = s.design().load.pulse;
    let mut counts = Vec::new();
    for i in 0..p.instances() {
        let x = inputs(&p, i);
        counts.push(x.inclusions.len() as f64);
        assert_eq!(
            x.design.load.pulse[..own.len()],
            own[..],
            "the scenario's pulses come first"
        );
        assert_eq!(
            x.design.load.pulse[own.len()..],
            x.inclusions[..],
            "then the inclusions"
        );
        assert!(
            x.inclusions.windows(2).all(|w| w[0].t <= w[1].t),
            "sorted by start time"
        );
        for inc in &x.inclusions {
            assert!((0.1..1.1).contains(&inc.t), "start {} in [t_from, t_to)", inc.t);
            assert!(inc.tau >= 0.0 && inc.tau <= 0.3 * inc.w && inc.tau <= 0.5 * inc.w);
            assert!((0.02..=0.1).contains(&inc.w) && inc.a > 0.0);
        }
    }
    let expected = 2.0 * (1.1 - 0.1);
    let se = (expected / counts.len() as f64).sqrt();
    assert!(
        (mean(&counts) - expected).abs() < 4.0 * se,
        "mean count {} vs λ·T = {expected}",
        mean(&counts)
    );
}

#[test]
fn an_inclusion_count_above_the_cap_names_the_instance() {
    let study = |cap: u64| valid(&format!("{MINIMAL}{}cap = {cap}\n", inclusions_with("rate", "20.0")));
    let uncapped = plan(&study(100));
    let first = (0..100)
        .find(|&i| inputs(&uncapped, i).inclusions.len() > 2)
        .expect("λ·T = 2: more than 2 soon");
    let count = inputs(&uncapped, first).inclusions.len() as u64;
    let mean = 20.0 * (0.2 - 0.1);
    let e = StudyPlan::new(&study(2)).unwrap_err();
    assert_eq!(
        e,
        PlanError::InclusionCap {
            instance: first,
            count,
            cap: 2,
            mean
        }
    );
    let msg = e.to_string();
    let expected = format!("instance {first}: {count} inclusions drawn, above the cap 2 (λ·T = {mean:?})");
    assert!(msg.starts_with(&expected), "{msg}");
}

// One test per validation rule of the [study] section.

#[test]
fn instances_must_be_at_least_one() {
    rejects_study(
        &minimal_with("instances", "0"),
        &["study.instances = 0", "must be in 1..="],
    );
}

#[test]
fn t_from_must_be_non_negative() {
    rejects_study(&minimal_with("t_from", "-0.1"), &["study.t_from = -0.1", "≥ 0"]);
}

#[test]
fn t_to_must_be_above_t_from() {
    rejects_study(
        &minimal_with("t_to", "0.1"),
        &["study.t_to = 0.1", "must be above study.t_from = 0.1 s"],
    );
}

#[test]
fn t_from_must_be_on_the_step_grid() {
    rejects_study(
        &minimal_with("t_from", "0.1000001"),
        &["study.t_from = 0.1000001", "whole number of steps dt = 0.00002 s"],
    );
}

#[test]
fn t_to_must_be_on_the_step_grid() {
    rejects_study(
        &minimal_with("t_to", "0.2000012"),
        &["study.t_to = 0.2000012", "whole number of steps"],
    );
}

#[test]
fn a_window_on_the_grid_within_tolerance_is_accepted() {
    let s = valid(&minimal_with("t_to", "0.20000000000001"));
    assert_eq!(plan(&s).integration().window.n_to, 10_000);
}

#[test]
fn max_compression_must_be_positive() {
    rejects("max_compression_m = 0.0\n", &["study.max_compression_m = 0", "> 0"]);
}

#[test]
fn a_threshold_must_name_a_statistic() {
    let t = "[[study.threshold]]\nstatistic = \"peak_force\"\nop = \">\"\nvalue = 1.0\n";
    rejects(
        t,
        &[
            "study.threshold[0].statistic = \"peak_force\"",
            "is not a statistic",
            "peak_sp_force_n",
            "stalled",
        ],
    );
}

#[test]
fn a_threshold_value_must_be_finite() {
    let t = "[[study.threshold]]\nstatistic = \"peak_sp_force_n\"\nop = \"<\"\nvalue = nan\n";
    rejects(t, &["study.threshold[0].value = NaN", "must be finite"]);
}

#[test]
fn a_flag_threshold_lies_between_false_and_true() {
    let t = "[[study.threshold]]\nstatistic = \"diverged\"\nop = \">\"\nvalue = 1.5\n";
    rejects(
        t,
        &[
            "study.threshold[0].value = 1.5",
            "strictly between 0 and 1 for the flag diverged",
        ],
    );
    valid(&format!("{MINIMAL}{}", t.replace("1.5", "0.5")));
}

#[test]
fn a_tolerance_key_must_be_a_parameter() {
    rejects(
        &tolerance("motor.x", "{ dist = \"uniform\", min = 1.0, max = 2.0 }"),
        &[
            "study.tolerances.\"motor.x\"",
            "motor.x is not a real parameter of the design; allowed: one of motor.u, motor.f",
        ],
    );
}

#[test]
fn a_tolerance_key_must_not_be_an_integer() {
    rejects(
        &tolerance("planetary.zs", "{ dist = \"uniform\", min = 15.0, max = 17.0 }"),
        &[
            "study.tolerances.\"planetary.zs\"",
            "planetary.zs is an integer parameter",
        ],
    );
}

#[test]
fn a_tolerance_key_must_be_set_when_optional() {
    for key in ["planetary.backlash", "motor.mk"] {
        rejects(
            &tolerance(key, "{ dist = \"uniform\", min = 1.0, max = 2.0 }"),
            &[
                &format!("study.tolerances.\"{key}\""),
                "is optional and not set in this scenario",
            ],
        );
    }
}

#[test]
fn a_normal_sd_must_be_positive() {
    rejects(
        &tolerance("motor.u", "{ dist = \"normal\", sd = -1.0, min = 500.0 }"),
        &[
            "study.tolerances.\"motor.u\" = ",
            "sd = -1",
            "normal sd = -1; allowed: sd ≥ 0",
        ],
    );
}

#[test]
fn a_normal_rel_sd_must_be_positive() {
    rejects(
        &tolerance("motor.u", "{ dist = \"normal\", rel_sd = -0.1, min = 500.0 }"),
        &[
            "study.tolerances.\"motor.u\"",
            "normal rel_sd = -0.1; allowed: a finite rel_sd ≥ 0",
        ],
    );
}

#[test]
fn normal_bounds_must_contain_the_mean() {
    rejects(
        &tolerance(
            "motor.u",
            "{ dist = \"normal\", rel_sd = 0.03, min = 700.0, max = 800.0 }",
        ),
        &[
            "study.tolerances.\"motor.u\"",
            "normal min = 700 is above the mean 658.2",
        ],
    );
}

#[test]
fn a_positive_parameter_needs_a_truncated_normal() {
    rejects(
        &tolerance("motor.u", "{ dist = \"normal\", rel_sd = 0.03 }"),
        &[
            "study.tolerances.\"motor.u\"",
            "can take values down to -inf, below the physical minimum 0",
        ],
    );
}

#[test]
fn a_positive_parameter_must_not_reach_zero() {
    rejects(
        &tolerance("drum.j", "{ dist = \"uniform\", min = 0.0, max = 2000.0 }"),
        &["study.tolerances.\"drum.j\"", "outside the physical range (0, inf)"],
    );
}

#[test]
fn a_bounded_parameter_must_stay_below_its_maximum() {
    rejects(
        &tolerance("planetary.shape_a", "{ dist = \"uniform\", min = 0.3, max = 1.2 }"),
        &[
            "study.tolerances.\"planetary.shape_a\"",
            "outside the physical range [0, 1)",
        ],
    );
    rejects(
        &tolerance("planetary.alpha", "{ dist = \"lognormal\", gsd = 1.1 }"),
        &[
            "study.tolerances.\"planetary.alpha\"",
            "outside the physical range (0, 1.5707963267948966)",
        ],
    );
}

#[test]
fn a_normal_needs_exactly_one_of_sd_and_rel_sd() {
    rejects(
        &tolerance(
            "motor.u",
            "{ dist = \"normal\", sd = 10.0, rel_sd = 0.03, min = 500.0 }",
        ),
        &[
            "study.tolerances.\"motor.u\"",
            "both sd = 10 and rel_sd = 0.03; allowed: exactly one of them",
        ],
    );
    rejects(
        &tolerance("motor.u", "{ dist = \"normal\", min = 500.0 }"),
        &["study.tolerances.\"motor.u\"", "normal needs sd or rel_sd"],
    );
}

#[test]
fn a_lognormal_gsd_must_exceed_one() {
    rejects(
        &tolerance("load.m0", "{ dist = \"lognormal\", gsd = 0.9 }"),
        &["study.tolerances.\"load.m0\"", "lognormal gsd = 0.9; allowed: gsd > 1"],
    );
}

#[test]
fn a_triangular_mode_must_lie_within_its_bounds() {
    rejects(
        &tolerance("drum.j", "{ dist = \"triangular\", min = 1300.0, max = 1400.0 }"),
        &[
            "study.tolerances.\"drum.j\"",
            "triangular mode = 1200; allowed: min (1300) ≤ mode ≤ max (1400)",
        ],
    );
}

#[test]
fn the_error_grade_must_be_an_iso_class() {
    rejects(
        "[study.errors]\ngrade = 12\n",
        &["study.errors.grade = 12", "flank tolerance class in 1..=11"],
    );
}

#[test]
fn the_error_grade_excludes_explicit_distributions() {
    rejects(
        "[study.errors]\ngrade = 7\nphi = { dist = \"uniform\", min = 0.0, max = 6.0 }\n",
        &["study.errors.grade = 7", "excludes explicit"],
    );
}

#[test]
fn study_errors_need_a_grade_or_a_distribution() {
    rejects(
        "[study.errors]\n",
        &["study.errors = {}", "needs a grade or at least one of"],
    );
}

#[test]
fn an_explicit_form_deviation_must_stay_non_negative() {
    rejects(
        "[study.errors]\nf_fa = { dist = \"normal\", sd = 1e-6 }\n",
        &["study.errors.f_fa", "below the physical minimum 0"],
    );
}

#[test]
fn a_tolerance_on_an_error_drawn_per_tooth_is_rejected() {
    let t = format!(
        "{}[study.errors]\ngrade = 7\n",
        tolerance("errors.f_fa", "{ dist = \"uniform\", min = 0.0, max = 2e-6 }")
    );
    rejects(
        &t,
        &[
            "study.tolerances.\"errors.f_fa\"",
            "[study.errors] draws f_fa per tooth",
        ],
    );
}

#[test]
fn the_inclusion_rate_must_be_non_negative() {
    rejects(&inclusions_with("rate", "-1.0"), &["study.inclusions.rate = -1", "≥ 0"]);
}

#[test]
fn inclusion_amplitudes_keep_the_load_positive() {
    rejects(
        &inclusions_with("amplitude", "{ dist = \"uniform\", min = -1.0, max = 1.0 }"),
        &["study.inclusions.amplitude = ", "outside the physical range (-1, inf)"],
    );
}

#[test]
fn inclusion_widths_are_positive() {
    rejects(
        &inclusions_with("width", "{ dist = \"uniform\", min = 0.0, max = 0.1 }"),
        &["study.inclusions.width", "outside the physical range (0, inf)"],
    );
}

#[test]
fn inclusion_rise_fractions_lie_within_half_the_width() {
    rejects(
        &inclusions_with("tau", "{ dist = \"uniform\", min = 0.0, max = 0.6 }"),
        &["study.inclusions.tau", "outside the physical range [0, 0.5]"],
    );
}

#[test]
fn inclusion_distributions_have_no_nominal_to_default_to() {
    rejects(
        &inclusions_with("amplitude", "{ dist = \"lognormal\", gsd = 1.6 }"),
        &[
            "study.inclusions.amplitude",
            "needs a median: there is no nominal value to default to",
        ],
    );
}
