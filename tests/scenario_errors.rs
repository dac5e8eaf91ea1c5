//! Scenario parsing and validation: the shipped scenarios are valid, and every validation
//! rule rejects a variant of `scenarios/paper-dynamic.toml` with a message that names the
//! field, its value and what is allowed.

mod common;

use drumdrive::model::initial::Start;
use drumdrive::model::modes::dt_limits;
use drumdrive::scenario::{Scenario, ScenarioError};
use std::path::{Path, PathBuf};

const BASE: &str = include_str!("../scenarios/paper-dynamic.toml");

const SHIPPED: [&str; 5] = [
    "paper-dynamic.toml",
    "paper-steady.toml",
    "paper-dynamic-mean-stiffness.toml",
    "paper-steady-mean-stiffness.toml",
    "paper-dynamic-loaded.toml",
];

fn scenario_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios").join(name)
}

/// `text` with the line `key = …` of table `[section]` (header as written, e.g.
/// `[[load.pulse]]`) set to `key = value`; panics unless exactly one line matched.
fn set(text: &str, section: &str, key: &str, value: &str) -> String {
    let mut current = "";
    let mut hits = 0;
    let lines: Vec<String> = text
        .lines()
        .map(|line| {
            let trimmed = line.trim_start();
            if trimmed.starts_with('[') {
                current = trimmed.split('#').next().unwrap_or("").trim();
            } else if current == section && trimmed.split('=').next().map(str::trim) == Some(key) {
                hits += 1;
                return format!("{key} = {value}");
            }
            line.to_string()
        })
        .collect();
    assert_eq!(hits, 1, "{section} {key}: {hits} lines matched");
    lines.join("\n")
}

/// The baseline with several `(section, key, value)` settings.
fn base_with(settings: &[(&str, &str, &str)]) -> String {
    settings.iter().fold(BASE.to_string(), |t, (s, k, v)| set(&t, s, k, v))
}

/// `text` without the line `key = …` (anywhere).
fn without(text: &str, key: &str) -> String {
    let kept: Vec<&str> = text
        .lines()
        .filter(|l| l.split('=').next().map(str::trim) != Some(key))
        .collect();
    assert!(kept.len() < text.lines().count(), "no line sets {key}");
    kept.join("\n")
}

/// The validation message of an invalid `text` (panics if it parses and validates).
fn invalid(text: &str) -> String {
    match Scenario::from_toml_str(text, "<variant>") {
        Err(e @ ScenarioError::Invalid { .. }) => e.to_string(),
        Err(e) => panic!("expected a validation error, got: {e}"),
        Ok(_) => panic!("expected a validation error, the scenario is valid"),
    }
}

/// Asserts that `text` is rejected and the message contains each of `parts`.
fn rejects(text: &str, parts: &[&str]) {
    let msg = invalid(text);
    for part in parts {
        assert!(msg.contains(part), "message lacks {part:?}:\n{msg}");
    }
}

/// Asserts that setting `key` of `[section]` to each of `values` is rejected, naming
/// `section.key`, the value and `rule`.
fn rejects_values(section: &str, key: &str, values: &[f64], rule: &str) {
    let table = section.trim_matches(['[', ']']);
    let field = if section.starts_with("[[") {
        format!("{table}[0]")
    } else {
        table.to_string()
    };
    for v in values {
        let text = base_with(&[(section, key, &toml_float(*v))]);
        rejects(&text, &[&format!("{field}.{key} = {v}:"), rule]);
    }
}

/// `v` as a TOML float literal.
fn toml_float(v: f64) -> String {
    match v {
        v if v.is_nan() => "nan".into(),
        v if v.is_infinite() => if v > 0.0 { "inf" } else { "-inf" }.into(),
        v => format!("{v:?}"),
    }
}

fn valid(text: &str) -> Scenario {
    Scenario::from_toml_str(text, "<variant>").unwrap_or_else(|e| panic!("{e}"))
}

const NON_POSITIVE: [f64; 4] = [0.0, -1.0, f64::NAN, f64::INFINITY];
const NEGATIVE: [f64; 3] = [-1.0, f64::NAN, f64::NEG_INFINITY];

#[test]
fn shipped_scenarios_parse_and_validate() {
    for name in SHIPPED {
        let path = scenario_path(name);
        let s = Scenario::from_path(&path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.steps(), 100_000, "{name}");
        assert_eq!(s.run().record_every, 1, "{name}");
        assert_eq!(s.run().dt, 2e-5, "{name}");
        assert_eq!(s.text(), std::fs::read_to_string(&path).unwrap(), "{name}");
        assert_eq!(s.origin(), path.display().to_string());
        let d = s.design();
        assert_eq!(d.planetary.eps_sp, Some(1.56));
        assert_eq!(d.planetary.eps_pr, Some(1.95));
        assert_eq!(d.load.pulse.len(), 1);
        let p = s.params();
        assert_eq!(p.dt, 2e-5);
        assert!(p.steady_motor_speed.is_some());
    }
}

#[test]
fn shipped_scenarios_are_the_four_paper_cases_and_the_loaded_start() {
    let load = |name| Scenario::from_path(&scenario_path(name)).unwrap();
    use drumdrive::model::design::{MotorModel::*, StiffnessModel::*};
    let cases = [
        ("paper-dynamic.toml", Dq, Fluctuating, Start::Synchronous),
        ("paper-steady.toml", Circuit, Fluctuating, Start::Synchronous),
        ("paper-dynamic-mean-stiffness.toml", Dq, Mean, Start::Synchronous),
        ("paper-steady-mean-stiffness.toml", Circuit, Mean, Start::Synchronous),
        ("paper-dynamic-loaded.toml", Dq, Fluctuating, Start::Loaded),
    ];
    let base = load("paper-dynamic.toml").design();
    for (name, motor, stiffness, start) in cases {
        let s = load(name);
        let mut d = s.design();
        assert_eq!(
            (d.motor.model, d.planetary.stiffness, s.run().start),
            (motor, stiffness, start)
        );
        d.motor.model = Dq;
        d.planetary.stiffness = Fluctuating;
        assert_eq!(d, base, "{name} differs from paper-dynamic beyond its case");
    }
}

#[test]
fn paper_dynamic_is_the_model_md_baseline() {
    let s = Scenario::from_path(&scenario_path("paper-dynamic.toml")).unwrap();
    assert_eq!(s.design(), common::baseline_design());
    let run = s.run();
    assert_eq!((run.t_end, run.dt, run.start), (2.0, 2e-5, Start::Synchronous));
}

#[test]
fn record_every_defaults_to_one() {
    assert_eq!(valid(&without(BASE, "record_every")).run().record_every, 1);
}

#[test]
fn computed_contact_ratios_of_the_baseline_are_valid() {
    let text = without(&without(BASE, "eps_sp"), "eps_pr");
    let p = valid(&text).params();
    assert!((p.geometry.eps_sp - 1.5598).abs() < 1e-4);
    assert!((p.geometry.eps_pr - 1.9516).abs() < 1e-4);
}

#[test]
fn unknown_field_is_rejected_naming_it() {
    let text = BASE.replace("[drum]", "[drum]\ncolour = \"red\"");
    let msg = Scenario::from_toml_str(&text, "<variant>").unwrap_err().to_string();
    assert!(msg.contains("colour") && msg.contains("line"), "{msg}");
    assert!(msg.contains("<variant>"), "{msg}");
}

#[test]
fn unknown_section_is_rejected_naming_it() {
    let text = format!("{BASE}\n[sttudy]\nn = 3\n");
    let msg = Scenario::from_toml_str(&text, "<variant>").unwrap_err().to_string();
    assert!(msg.contains("sttudy"), "{msg}");
}

#[test]
fn missing_field_is_rejected_naming_it() {
    let msg = Scenario::from_toml_str(&without(BASE, "k_pr"), "<variant>")
        .unwrap_err()
        .to_string();
    assert!(msg.contains("k_pr"), "{msg}");
}

#[test]
fn syntax_error_gives_line_and_column() {
    let text = BASE.replace("j = 1200.0", "j = = 1200.0");
    let err = Scenario::from_toml_str(&text, "<variant>").unwrap_err();
    assert!(matches!(err, ScenarioError::Parse { .. }));
    let msg = err.to_string();
    assert!(msg.contains("line") && msg.contains("column"), "{msg}");
}

#[test]
fn nonexistent_path_is_named() {
    let path = scenario_path("no-such-scenario.toml");
    let msg = Scenario::from_path(&path).unwrap_err().to_string();
    assert!(msg.contains(&path.display().to_string()), "{msg}");
}

#[test]
fn invalid_scenario_error_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, base_with(&[("[drum]", "j", "-3.0")])).unwrap();
    let msg = Scenario::from_path(&path).unwrap_err().to_string();
    assert!(
        msg.contains(&path.display().to_string()) && msg.contains("drum.j = -3"),
        "{msg}"
    );
}

#[test]
fn all_issues_of_a_stage_are_reported() {
    let text = base_with(&[("[motor]", "u", "0.0"), ("[drum]", "j", "0.0")]);
    rejects(&text, &["motor.u = 0:", "drum.j = 0:"]);
}

// ---- motor (MODEL.md §1) ----

#[test]
fn motor_values_must_be_positive() {
    for key in ["u", "f", "rs", "rr", "lls", "llr", "lm"] {
        rejects_values("[motor]", key, &NON_POSITIVE, "must be finite and > 0");
    }
}

#[test]
fn pole_pairs_at_least_one() {
    rejects(&base_with(&[("[motor]", "p", "0")]), &["motor.p = 0:", "must be ≥ 1"]);
}

#[test]
fn kloss_overrides_must_be_positive() {
    let kloss = BASE.replace("model = \"dq\"", "model = \"kloss\"\nmk = 5000.0\nsk = 0.07");
    valid(&kloss);
    for (key, v) in [("mk", "-5000.0"), ("sk", "0.0"), ("sk", "nan")] {
        let text = set(&kloss, "[motor]", key, v);
        let shown = if v == "nan" { "NaN" } else { v.trim_end_matches(".0") };
        rejects(&text, &[&format!("motor.{key} = {shown}:"), "must be finite and > 0"]);
    }
}

/// The baseline with the table motor and `[motor.table]` of `speed` and `torque` (TOML arrays).
fn table_motor(speed: &str, torque: &str) -> String {
    let text = BASE.replace("model = \"dq\"", "model = \"table\"");
    format!("{text}\n[motor.table]\nspeed = {speed}\ntorque = {torque}\n")
}

#[test]
fn table_motor_needs_a_table() {
    let text = BASE.replace("model = \"dq\"", "model = \"table\"");
    rejects(&text, &["motor.model = \"table\":", "needs a [motor.table]"]);
}

#[test]
fn valid_table_motor() {
    valid(&table_motor(
        "[0.0, 140.0, 150.0, 157.1]",
        "[3000.0, 5000.0, 3000.0, -100.0]",
    ));
}

#[test]
fn table_needs_two_points() {
    rejects(
        &table_motor("[150.0]", "[1.0]"),
        &["motor.table.speed = [150.0]:", "at least 2 points"],
    );
}

#[test]
fn table_lengths_must_match() {
    rejects(
        &table_motor("[0.0, 150.0, 157.1]", "[1.0, 2.0]"),
        &["motor.table.torque = (length 2):", "one torque per speed (3 speeds)"],
    );
}

#[test]
fn table_speeds_strictly_increasing_and_finite() {
    rejects(
        &table_motor("[0.0, 150.0, 150.0]", "[1.0, 2.0, 3.0]"),
        &[
            "motor.table.speed[2] = 150:",
            "must be above speed[1] = 150 (strictly increasing)",
        ],
    );
    rejects(
        &table_motor("[0.0, nan, 157.0]", "[1.0, 2.0, 3.0]"),
        &["motor.table.speed[1] = NaN:", "must be finite"],
    );
}

#[test]
fn table_torques_finite() {
    rejects(
        &table_motor("[0.0, 150.0, 157.0]", "[1.0, inf, 3.0]"),
        &["motor.table.torque[1] = inf:", "must be finite"],
    );
}

// ---- shafts and drum (MODEL.md §4) ----

#[test]
fn shaft_values_must_be_positive() {
    for key in ["j_mpe", "i_mp", "k_mpe", "k_pd"] {
        rejects_values("[shafts]", key, &NON_POSITIVE, "must be finite and > 0");
    }
    rejects_values("[drum]", "j", &NON_POSITIVE, "must be finite and > 0");
}

#[test]
fn shaft_dampings_non_negative() {
    for key in ["c_mpe", "c_pd"] {
        rejects_values("[shafts]", key, &NEGATIVE, "must be finite and ≥ 0");
    }
    valid(&base_with(&[("[shafts]", "c_mpe", "0.0"), ("[shafts]", "c_pd", "0.0")]));
}

// ---- planetary stage (MODEL.md §2, §3) ----

#[test]
fn planetary_values_must_be_positive() {
    let keys = [
        "module",
        "face_width",
        "k_sp",
        "k_pr",
        "j_s",
        "j_p",
        "j_r",
        "j_c",
        "m_p",
        "k_ring",
    ];
    for key in keys {
        rejects_values("[planetary]", key, &NON_POSITIVE, "must be finite and > 0");
    }
}

#[test]
fn teeth_at_least_one() {
    for key in ["zs", "zp", "zr"] {
        let text = base_with(&[("[planetary]", key, "0")]);
        rejects(&text, &[&format!("planetary.{key} = 0:"), "must be ≥ 1"]);
    }
}

#[test]
fn mesh_and_ring_damping_non_negative() {
    for key in ["zeta_m", "c_ring"] {
        rejects_values("[planetary]", key, &NEGATIVE, "must be finite and ≥ 0");
    }
}

#[test]
fn backlash_positive_when_given() {
    let with = |b: &str| BASE.replace("[planetary]", &format!("[planetary]\nbacklash = {b}"));
    valid(&with("1.0e-4"));
    rejects(&with("0.0"), &["planetary.backlash = 0:", "must be finite and > 0"]);
    rejects(
        &with("-1.0e-4"),
        &["planetary.backlash = -0.0001:", "must be finite and > 0"],
    );
}

#[test]
fn gamma_rs_finite() {
    let text = BASE.replace("[planetary]", "[planetary]\ngamma_rs = nan");
    rejects(&text, &["planetary.gamma_rs = NaN:", "must be finite"]);
}

#[test]
fn pressure_angle_in_open_quarter_turn() {
    let values = [0.0, std::f64::consts::FRAC_PI_2, 2.0, -0.3, f64::NAN];
    rejects_values("[planetary]", "alpha", &values, "must be in (0, π/2) rad");
}

#[test]
fn shape_factor_in_unit_interval() {
    rejects_values("[planetary]", "shape_a", &[1.0, -0.1, f64::NAN], "must be in [0, 1)");
    valid(&base_with(&[("[planetary]", "shape_a", "0.0")]));
}

#[test]
fn tip_relief_at_most_half() {
    rejects_values(
        "[planetary]",
        "tip_relief",
        &[0.6, -0.1, f64::NAN],
        "must be in [0, 0.5]",
    );
    valid(&base_with(&[("[planetary]", "tip_relief", "0.5")]));
}

#[test]
fn ring_teeth_must_match() {
    let msg = invalid(&base_with(&[("[planetary]", "zr", "60")]));
    assert!(msg.contains("planetary.zr = 60: must equal zs + 2·zp = 68"), "{msg}");
}

#[test]
fn planets_must_assemble() {
    rejects(
        &base_with(&[("[planetary]", "n", "5")]),
        &["planetary.n = 5:", "(zs + zr)/n = 84/5 is not an integer"],
    );
}

#[test]
fn planet_count_in_range() {
    for n in ["0", "12"] {
        let text = base_with(&[("[planetary]", "n", n)]);
        rejects(&text, &[&format!("planetary.n = {n}:"), "must be in 1..=8"]);
    }
    valid(&base_with(&[("[planetary]", "n", "3")]));
}

#[test]
fn planets_must_fit() {
    rejects(
        &base_with(&[("[planetary]", "n", "6")]),
        &["planetary.n = 6:", "the planets do not fit", "0.1680 m", "0.2240 m"],
    );
}

#[test]
fn given_contact_ratio_in_range() {
    rejects(
        &base_with(&[("[planetary]", "eps_sp", "0.9")]),
        &["planetary.eps_sp = 0.9:", "must be in [1, 4)"],
    );
    rejects(
        &base_with(&[("[planetary]", "eps_pr", "4.0")]),
        &["planetary.eps_pr = 4:", "must be in [1, 4)", "MAX_PAIRS"],
    );
}

#[test]
fn computed_contact_ratio_in_range() {
    let geometry = [("zs", "1"), ("zp", "1"), ("zr", "3"), ("n", "1")];
    let text = geometry
        .iter()
        .fold(without(&without(BASE, "eps_sp"), "eps_pr"), |t, (k, v)| {
            set(&t, "[planetary]", k, v)
        });
    rejects(
        &text,
        &[
            "planetary.eps_sp (not given: from the geometry, MODEL.md §2) = 0.849",
            "must be in [1, 4)",
        ],
    );
}

// ---- tooth errors (MODEL.md §2, §3) ----

/// The baseline with one `[[errors.tooth]]` override of the given lines.
fn tooth_override(lines: &str) -> String {
    format!("{BASE}\n[[errors.tooth]]\n{lines}\n")
}

#[test]
fn error_values_finite() {
    rejects_values("[errors]", "f_fa", &NEGATIVE, "must be finite and ≥ 0");
    rejects_values("[errors]", "f_pt", &[f64::NAN, f64::INFINITY], "must be finite");
    rejects_values("[errors]", "phi", &[f64::NAN, f64::NEG_INFINITY], "must be finite");
}

#[test]
fn override_values_finite() {
    let cases = [
        ("f_fa = -1.0e-6", "f_fa = -0.000001:"),
        ("f_pt = nan", "f_pt = NaN:"),
        ("phi = inf", "phi = inf:"),
    ];
    for (line, shown) in cases {
        let text = tooth_override(&format!("gear = \"sun\"\ntooth = 3\n{line}"));
        rejects(&text, &[&format!("errors.tooth[0].{shown}")]);
    }
}

#[test]
fn valid_tooth_overrides() {
    valid(&tooth_override(
        "gear = \"planet\"\nplanet = 4\ntooth = 25\nflank = \"ring\"\nf_fa = 2.0e-6",
    ));
    valid(&tooth_override("gear = \"ring\"\ntooth = 67\nf_pt = 5.0e-6"));
}

#[test]
fn tooth_index_below_tooth_count() {
    let cases = [
        ("gear = \"sun\"\ntooth = 16", "16", "zs = 16"),
        ("gear = \"ring\"\ntooth = 68", "68", "zr = 68"),
        ("gear = \"planet\"\nplanet = 1\ntooth = 26", "26", "zp = 26"),
    ];
    for (lines, tooth, count) in cases {
        rejects(
            &tooth_override(lines),
            &[&format!("errors.tooth[0].tooth = {tooth}:"), count],
        );
    }
}

#[test]
fn planet_override_needs_its_planet() {
    rejects(
        &tooth_override("gear = \"planet\"\ntooth = 0"),
        &["errors.tooth[0].gear = \"planet\":", "needs planet = 1..=4"],
    );
    for n in ["0", "5"] {
        let text = tooth_override(&format!("gear = \"planet\"\nplanet = {n}\ntooth = 0"));
        rejects(&text, &[&format!("errors.tooth[0].planet = {n}:"), "must be in 1..=4"]);
    }
}

#[test]
fn only_planet_overrides_name_a_planet() {
    rejects(
        &tooth_override("gear = \"sun\"\nplanet = 1\ntooth = 0"),
        &["errors.tooth[0].planet = 1:", "only planet teeth name a planet"],
    );
}

#[test]
fn only_planet_teeth_have_flanks() {
    rejects(
        &tooth_override("gear = \"ring\"\ntooth = 0\nflank = \"sun\""),
        &["errors.tooth[0].flank = \"sun\":", "only planet teeth have flanks"],
    );
}

// ---- load (MODEL.md §5) ----

#[test]
fn base_load_positive() {
    rejects_values("[load]", "m0", &NON_POSITIVE, "must be finite and > 0");
}

#[test]
fn beta_non_negative() {
    rejects_values("[load]", "beta", &NEGATIVE, "must be finite and ≥ 0");
    valid(&base_with(&[("[load]", "beta", "1.0")]));
}

#[test]
fn pick_ripple_non_negative_with_picks() {
    let ripple = |a: &str, n: &str| BASE.replace("beta = 0.0", &format!("beta = 0.0\na_pick = {a}\nn_pick = {n}"));
    valid(&ripple("0.05", "3"));
    valid(&ripple("0.0", "0"));
    rejects(
        &ripple("-0.05", "3"),
        &["load.a_pick = -0.05:", "must be finite and ≥ 0"],
    );
    rejects(
        &ripple("0.05", "0"),
        &["load.n_pick = 0:", "must be ≥ 1 when load.a_pick = 0.05 > 0"],
    );
}

#[test]
fn pulse_start_non_negative() {
    rejects_values("[[load.pulse]]", "t", &NEGATIVE, "must be finite and ≥ 0");
}

#[test]
fn pulse_width_positive() {
    rejects_values("[[load.pulse]]", "w", &NON_POSITIVE, "must be finite and > 0");
}

#[test]
fn pulse_rise_within_half_width() {
    rejects(
        &base_with(&[("[[load.pulse]]", "tau", "0.06")]),
        &["load.pulse[0].tau = 0.06:", "must be in [0, w/2] = [0, 0.05] s"],
    );
    rejects_values("[[load.pulse]]", "tau", &NEGATIVE, "must be finite and ≥ 0");
    valid(&base_with(&[("[[load.pulse]]", "tau", "0.05")]));
}

#[test]
fn pulse_amplitude_above_minus_one() {
    rejects_values(
        "[[load.pulse]]",
        "a",
        &[-1.0, -2.0, f64::NAN],
        "must be finite and > −1",
    );
    valid(&base_with(&[("[[load.pulse]]", "a", "-0.5")]));
}

/// The baseline with a base load far above the breakdown torque (300 kN·m needs 6493.5 N·m at
/// the motor; the breakdown torque is 5239 N·m, MODEL.md §7).
fn overload(extra: &[(&str, &str, &str)]) -> String {
    let mut settings = vec![("[load]", "m0", "300000.0")];
    settings.extend_from_slice(extra);
    base_with(&settings)
}

#[test]
fn speed_dependent_load_needs_steady_state() {
    valid(&overload(&[]));
    rejects(
        &overload(&[("[load]", "beta", "1.0")]),
        &[
            "load.beta = 1:",
            "load.m0 = 300000",
            "6493.5 N·m",
            "breakdown torque 5239",
        ],
    );
}

#[test]
fn loaded_start_needs_steady_state() {
    rejects(
        &overload(&[("[run]", "start", "\"loaded\"")]),
        &[
            "run.start = \"loaded\":",
            "load.m0 = 300000",
            "6493.5 N·m",
            "breakdown torque 5239",
        ],
    );
}

// ---- run (MODEL.md §6, §9) ----

#[test]
fn run_times_positive() {
    rejects_values("[run]", "t_end", &NON_POSITIVE, "must be finite and > 0");
    rejects_values("[run]", "dt", &NON_POSITIVE, "must be finite and > 0");
}

#[test]
fn record_every_at_least_one() {
    rejects(
        &base_with(&[("[run]", "record_every", "0")]),
        &["run.record_every = 0:", "must be ≥ 1"],
    );
}

#[test]
fn t_end_on_the_step_grid() {
    rejects(
        &base_with(&[("[run]", "t_end", "2.00001")]),
        &[
            "run.t_end = 2.00001:",
            "whole number of steps dt = 0.00002 s",
            "100000.5",
        ],
    );
    assert_eq!(
        valid(&base_with(&[("[run]", "t_end", "2.000000000001")])).steps(),
        100_000
    );
    assert_eq!(
        valid(&base_with(&[("[run]", "t_end", "0.1"), ("[run]", "dt", "1.0e-5")])).steps(),
        10_000
    );
}

#[test]
fn t_end_at_least_one_step() {
    rejects(
        &base_with(&[("[run]", "t_end", "1.0e-12")]),
        &["run.t_end = 0.000000000001:", "at least one step"],
    );
}

#[test]
fn dt_within_the_rk4_stability_limit() {
    let limits = dt_limits(&valid(BASE).params());
    assert!(limits.max_stable_s > 80e-6 && limits.max_stable_s < 90e-6, "{limits:?}");
    let stable = format!("{:.3e} s", limits.max_stable_s);
    let recommended = format!("{:.3e} s", limits.recommended_s);
    rejects(
        &base_with(&[("[run]", "dt", "2.0e-4")]),
        &[
            "run.dt = 0.0002:",
            "largest stable RK4 step",
            &stable,
            "recommended",
            &recommended,
        ],
    );
    valid(&base_with(&[("[run]", "dt", "8.0e-5")]));
    let just_above = limits.max_stable_s * 1.01;
    let text = base_with(&[
        ("[run]", "dt", &format!("{just_above:?}")),
        ("[run]", "t_end", &format!("{:?}", 1000.0 * just_above)),
    ]);
    rejects(&text, &[&format!("run.dt = {just_above}:"), &stable]);
}
