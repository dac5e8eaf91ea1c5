//! Issue 10: nothing a scenario says can panic, abort or allocate without bound. Sizes and
//! counts have documented upper bounds checked before anything is allocated or drawn (item
//! 3), `t_end` is bounded by the step counter (item 2), array fields have their length and
//! physical fields their physical range (item 8), and a TOML error is a short excerpt (item
//! 11). Every refusal names the field, its value and what is allowed.

mod common;

use drumdrive::scenario::excerpt::{EXCERPT_CHARS, MESSAGE_CHARS};
use drumdrive::scenario::{
    Scenario, ScenarioError, MAX_INCLUSIONS, MAX_INCLUSION_MEAN, MAX_INSTANCES, MAX_RECORDED_ROWS, MAX_STEPS, MAX_TEETH,
};
use std::path::Path;

const BASE: &str = include_str!("../scenarios/paper-dynamic.toml");
const SEAM: &str = include_str!("../scenarios/seam-inclusions.toml");

/// `text` with the first line that starts with `key =` (after `[section]` … the first such
/// line after the header `section`) set to `key = value`.
fn set(text: &str, section: &str, key: &str, value: &str) -> String {
    let at = text.find(section).unwrap_or_else(|| panic!("no {section}"));
    let rest = &text[at..];
    let line_at = rest
        .find(&format!("\n{key} ="))
        .unwrap_or_else(|| panic!("no {key} in {section}"))
        + 1;
    let line_end = rest[line_at..].find('\n').map_or(rest.len(), |i| line_at + i);
    format!(
        "{}{}{key} = {value}{}",
        &text[..at],
        &rest[..line_at],
        &rest[line_end..]
    )
}

/// The validation message of `text`, which must be invalid.
fn invalid(text: &str) -> String {
    match Scenario::from_toml_str(text, "<variant>") {
        Err(e @ ScenarioError::Invalid { .. }) => e.to_string(),
        Err(e) => panic!("expected a validation error, got: {e}"),
        Ok(_) => panic!("expected a validation error, the scenario is valid"),
    }
}

/// Asserts that `text` is refused with a message that contains every part.
fn rejects(text: &str, parts: &[&str]) {
    let msg = invalid(text);
    for part in parts {
        assert!(msg.contains(part), "message lacks {part:?}:\n{msg}");
    }
}

fn valid(text: &str) -> Scenario {
    Scenario::from_toml_str(text, "<variant>").unwrap_or_else(|e| panic!("{e}"))
}

/// The step `dt` of [`BASE`] (the shipped 20 µs), s.
fn base_dt() -> f64 {
    valid(BASE).run().dt
}

/// Writes `text` to `dir/name` and returns the path as text.
fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

/// Every visible (not dot-) entry under `dir`, recursively.
fn visible_files(dir: &Path) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return vec![];
    };
    let mut found = vec![];
    for e in entries.map(Result::unwrap) {
        let name = e.file_name().to_string_lossy().to_string();
        if name.starts_with('.') {
            continue;
        }
        if e.path().is_dir() {
            found.extend(visible_files(&e.path()));
        } else {
            found.push(e.path().display().to_string());
        }
    }
    found
}

/// Runs the binary with `args`: it must exit 1 with every part in stderr, and leave no
/// visible file under `out`.
fn refused_by_binary(args: &[&str], out: &Path, parts: &[&str]) {
    let r = common::drumdrive(args);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "drumdrive {args:?}:\n{stderr}");
    for part in parts {
        assert!(stderr.contains(part), "stderr lacks {part:?}:\n{stderr}");
    }
    assert_eq!(visible_files(out), Vec::<String>::new());
}

// ---- item 2: the step counter ----

#[test]
fn t_end_beyond_the_step_counter_is_refused() {
    let dt = base_dt();
    // The first whole second beyond MAX_STEPS·dt (42 950 s at 20 µs).
    let just_beyond = (MAX_STEPS as f64 * dt).ceil();
    for (t_end, shown) in [
        ("1e300".to_string(), "1e300".to_string()),
        ("1.0e14".to_string(), "100000000000000".to_string()),
        (format!("{just_beyond:?}"), format!("{just_beyond}")),
    ] {
        rejects(
            &set(BASE, "[run]", "t_end", &t_end),
            &[
                &format!("run.t_end = {shown}:"),
                &format!("at most MAX_STEPS = {MAX_STEPS} steps dt = {dt} s"),
                "step counter's range",
            ],
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let sc = write(dir.path(), "long.toml", &set(BASE, "[run]", "t_end", "1.0e14"));
    let out = dir.path().join("out");
    refused_by_binary(
        &["run", &sc, "--out", out.to_str().unwrap()],
        &out,
        &["run.t_end = 100000000000000:"],
    );
}

#[test]
fn t_end_at_the_step_counter_limit_is_accepted() {
    let t_end = format!("{:?}", MAX_STEPS as f64 * base_dt());
    let text = set(&set(BASE, "[run]", "t_end", &t_end), "[run]", "record_every", "1000");
    assert_eq!(valid(&text).steps(), MAX_STEPS);
}

#[test]
fn study_window_beyond_the_step_counter_is_refused() {
    let study = format!("{BASE}\n[study]\ninstances = 2\nseed = 1\ndesign = \"random\"\nt_from = 0.1\nt_to = 1e30\n");
    rejects(&study, &["study.t_to = 1e30:", "MAX_STEPS"]);
}

#[test]
fn pulse_beyond_the_step_counter_is_refused() {
    rejects(
        &set(BASE, "[[load.pulse]]", "t", "1e300"),
        &["load.pulse[0].t = 1e300:", "MAX_STEPS·dt"],
    );
    rejects(
        &set(BASE, "[[load.pulse]]", "w", "1.0e9"),
        &["load.pulse[0].t = 1:", "t + w = 1.000000001e9 s", "MAX_STEPS·dt"],
    );
}

// ---- item 11: the grid message for large t_end ----

#[test]
fn whole_number_of_steps_message_does_not_contradict_itself() {
    // 1e10 s is a whole number of 20 µs steps, but too many: the message says so, not that
    // it is off the grid.
    assert_eq!(base_dt(), 2e-5, "the times below are chosen for 20 µs steps");
    let msg = invalid(&set(BASE, "[run]", "t_end", "1e10"));
    assert!(msg.contains("MAX_STEPS") && !msg.contains("whole number"), "{msg}");
    // Near the bound (2e9 steps of 20 µs), the rounding of t_end/dt is not taken for an
    // off-grid time …
    let near = "40000.0";
    let text = set(&set(BASE, "[run]", "t_end", near), "[run]", "record_every", "1000");
    assert_eq!(valid(&text).steps(), 2_000_000_000);
    // … and a time off the grid (by half a step, 10 µs) says by how much.
    let off = set(&text, "[run]", "t_end", "40000.00001");
    rejects(
        &off,
        &[
            "run.t_end = 40000.00001:",
            "whole number of steps",
            "5.0e-1 of a step off the grid",
        ],
    );
}

// ---- item 3: sizes and counts ----

#[test]
fn rows_a_run_records_are_bounded() {
    // 400 s: 2e7 steps of 20 µs.
    let long = set(BASE, "[run]", "t_end", "400.0");
    rejects(
        &long,
        &[
            "run.record_every = 1:",
            "20000001 rows",
            &format!("MAX_RECORDED_ROWS = {MAX_RECORDED_ROWS}"),
            "allowed: record_every ≥ 3",
        ],
    );
    assert_eq!(valid(&set(&long, "[run]", "record_every", "3")).steps(), 20_000_000);
}

#[test]
fn rows_a_study_instance_replay_records_are_bounded() {
    let dir = tempfile::tempdir().unwrap();
    // A window to 400 s: 2e7 steps of 20 µs.
    assert_eq!(valid(SEAM).run().dt, 2e-5);
    let sc = write(dir.path(), "seam.toml", &set(SEAM, "[study]", "t_to", "400.0"));
    let out = dir.path().join("out");
    refused_by_binary(
        &["run", &sc, "--out", out.to_str().unwrap(), "--study-instance", "0"],
        &out,
        &[
            "20000001 rows",
            "MAX_RECORDED_ROWS",
            "run.record_every = 1 raised to at least 3",
        ],
    );
}

#[test]
fn tooth_counts_are_bounded() {
    let huge = [("zs", "4000000000"), ("zp", "4000000000"), ("zr", "4000000000")];
    let text = huge
        .iter()
        .fold(BASE.to_string(), |t, (k, v)| set(&t, "[planetary]", k, v));
    for key in ["zs", "zp", "zr"] {
        rejects(
            &text,
            &[&format!(
                "planetary.{key} = 4000000000: must be at most MAX_TEETH = {MAX_TEETH}"
            )],
        );
    }
}

#[test]
fn planet_counts_are_bounded_before_the_geometry() {
    // A planet count beyond MAX_PLANETS is a value rule: refused with the tooth counts, before
    // any relation between them is computed.
    let text = set(
        &set(BASE, "[planetary]", "n", "4000000000"),
        "[planetary]",
        "zs",
        "4000",
    );
    rejects(
        &text,
        &[
            "planetary.n = 4000000000: must be in 1..=8",
            "planetary.zs = 4000: must be at most MAX_TEETH",
        ],
    );
}

#[test]
fn instances_are_bounded() {
    let huge = set(SEAM, "[study]", "instances", "1000000000000");
    rejects(
        &huge,
        &[&format!(
            "study.instances = 1000000000000: must be in 1..={MAX_INSTANCES} (MAX_INSTANCES)"
        )],
    );
    let s = valid(SEAM);
    let e = s.with_instances(MAX_INSTANCES + 1).unwrap_err().to_string();
    assert!(e.contains("MAX_INSTANCES"), "{e}");
}

#[test]
fn inclusions_per_instance_are_bounded_before_the_pre_pass() {
    // λ = 1e9/s over the 1 s window: a mean count of 1e9 per instance. Refused at once,
    // before the plan's pre-pass would draw 1e4 such counts.
    let started = std::time::Instant::now();
    rejects(
        &set(SEAM, "[study.inclusions]", "rate", "1e9"),
        &[
            "study.inclusions.rate = 1000000000:",
            "rate·(t_to − t_from) = 1e9",
            &format!("MAX_INCLUSION_MEAN = {MAX_INCLUSION_MEAN}"),
            "rate ≤ 1e3 1/s",
        ],
    );
    assert!(started.elapsed().as_secs() < 5, "{:?}", started.elapsed());
    let capped = SEAM.replace("rate = 2.0 ", "rate = 2.0\ncap = 9223372036854775807 ");
    rejects(
        &capped,
        &[&format!(
            "study.inclusions.cap = 9223372036854775807: must be at most MAX_INCLUSIONS = {MAX_INCLUSIONS}"
        )],
    );
}

#[test]
fn the_default_inclusion_cap_at_the_largest_mean_is_within_the_bound() {
    let cap = drumdrive::sampling::poisson::cap(MAX_INCLUSION_MEAN);
    assert!(cap > MAX_INCLUSION_MEAN as u64 && cap <= MAX_INCLUSIONS, "{cap}");
}

// ---- item 11: TOML errors are short ----

#[test]
fn deeply_nested_toml_error_is_a_short_excerpt() {
    let depth = 100_000;
    let nested = format!("j = {}{}", "[".repeat(depth), "]".repeat(depth));
    let text = BASE.replace("j = 1200.0", &nested);
    let err = Scenario::from_toml_str(&text, "<deep>").unwrap_err();
    assert!(matches!(err, ScenarioError::Parse { .. }));
    let msg = err.to_string();
    assert!(
        msg.len() < 4 * (EXCERPT_CHARS + MESSAGE_CHARS),
        "{} bytes:\n{msg}",
        msg.len()
    );
    assert!(msg.contains("<deep>") && msg.contains("line 27, column"), "{msg}");
    assert!(msg.contains("recursion"), "{msg}");
}

#[test]
fn long_toml_line_error_keeps_the_caret_under_the_column() {
    let text = BASE.replace("j = 1200.0", &format!("j = 1200.0 {}", "x".repeat(5000)));
    let msg = Scenario::from_toml_str(&text, "<long>").unwrap_err().to_string();
    assert!(msg.len() < 2 * (EXCERPT_CHARS + MESSAGE_CHARS), "{msg}");
    let lines: Vec<&str> = msg.lines().collect();
    let shown = lines.iter().find(|l| l.starts_with("27 | ")).expect("the line");
    let caret = lines.iter().find(|l| l.trim_end().ends_with('^')).expect("a caret");
    let column = caret.chars().count() - 1;
    assert_eq!(shown.chars().nth(column), Some('1'), "{msg}");
    assert!(msg.contains("line 27, column 5"), "{msg}");
    // Far along a long line the excerpt is centred on the column.
    let text = BASE.replace("j = 1200.0", &format!("j = \"{}\" x", "y".repeat(5000)));
    let msg = Scenario::from_toml_str(&text, "<long>").unwrap_err().to_string();
    assert!(msg.len() < 2 * (EXCERPT_CHARS + MESSAGE_CHARS), "{msg}");
    let lines: Vec<&str> = msg.lines().collect();
    let shown = lines.iter().find(|l| l.starts_with("27 | ")).expect("the line");
    let caret = lines.iter().find(|l| l.trim_end().ends_with('^')).expect("a caret");
    assert_eq!(shown.chars().nth(caret.chars().count() - 1), Some('x'), "{msg}");
}

// ---- item 8: array lengths and physical ranges ----

/// A `[fatigue]` section with shaft and tooth damage (the README's).
const FATIGUE: &str = "\n[fatigue]\nlevels = 64\n[fatigue.range]\nmesh_n = [-1.0e4, 3.0e5]\n\
    sun_shaft_nm = [-1.0e4, 6.0e4]\ndrum_shaft_nm = [-1.0e4, 3.0e5]\n[fatigue.tooth]\nc_f = 2600.0\n\
    c_h = 1.9e6\n[fatigue.shaft]\nsun_shear_per_nm = 2.0e3\ndrum_shear_per_nm = 4.0e2\nk = 5.0\n\
    n_knee = 2.0e6\nendurance_limit = 2.0e8\nultimate_strength = 1.0e9\n";

/// The loaded baseline (fatigue damage needs a window outside the start transient) with
/// [`FATIGUE`].
fn with_fatigue() -> String {
    format!(
        "{}{FATIGUE}",
        BASE.replace("start = \"synchronous\"", "start = \"loaded\"")
    )
}

#[test]
fn array_fields_with_extra_elements_are_errors() {
    valid(&with_fatigue());
    for (key, array, length) in [
        ("mesh_n", "[-1.0e4, 3.0e5, 7.0]", "invalid length 3"),
        ("sun_shaft_nm", "[1.0]", "invalid length 1"),
        ("drum_shaft_nm", "[]", "invalid length 0"),
    ] {
        let text = set(&with_fatigue(), "[fatigue.range]", key, array);
        let err = Scenario::from_toml_str(&text, "<variant>").unwrap_err();
        assert!(matches!(err, ScenarioError::Parse { .. }), "{err}");
        let msg = err.to_string();
        for part in [length, "[lo, hi] of 2 numbers", key] {
            assert!(msg.contains(part), "message lacks {part:?}:\n{msg}");
        }
    }
}

/// `(section, key, a value beyond the range, the range as the message gives it)` for every
/// real field of the physical sections with a range (both ends where the sign rule leaves one).
const BEYOND: [(&str, &str, &str, &str); 44] = [
    ("[motor]", "u", "1e300", "[1, 1e4] V"),
    ("[motor]", "u", "0.5", "[1, 1e4] V"),
    ("[motor]", "f", "1.0e6", "[1, 400] Hz"),
    ("[motor]", "f", "0.01", "[1, 400] Hz"),
    ("[motor]", "rs", "1e-300", "[1e-5, 100] Ω"),
    ("[motor]", "rr", "1000.0", "[1e-5, 100] Ω"),
    ("[motor]", "lls", "2.0", "[1e-6, 1] H"),
    ("[motor]", "llr", "1e-9", "[1e-6, 1] H"),
    ("[motor]", "lm", "1.0e3", "[1e-5, 10] H"),
    ("[shafts]", "j_mpe", "1e-300", "[0.001, 1e4] kg·m²"),
    ("[shafts]", "i_mp", "1000.0", "[0.1, 100]"),
    ("[shafts]", "i_mp", "0.01", "[0.1, 100]"),
    ("[shafts]", "k_mpe", "1e300", "[1000, 1e10] N·m/rad"),
    ("[shafts]", "k_mpe", "1.0", "[1000, 1e10] N·m/rad"),
    ("[shafts]", "c_mpe", "1e300", "[0, 1e8] N·m·s/rad"),
    ("[shafts]", "k_pd", "1e12", "[1000, 1e11] N·m/rad"),
    ("[shafts]", "c_pd", "1e9", "[0, 1e8] N·m·s/rad"),
    ("[drum]", "j", "1e6", "[1, 1e5] kg·m²"),
    ("[drum]", "j", "0.5", "[1, 1e5] kg·m²"),
    ("[planetary]", "module", "1.0", "[1e-4, 0.1] m"),
    ("[planetary]", "module", "1e-5", "[1e-4, 0.1] m"),
    ("[planetary]", "face_width", "3.0", "[0.001, 2] m"),
    ("[planetary]", "k_sp", "1e13", "[1e6, 1e12] N/m"),
    ("[planetary]", "k_pr", "1e5", "[1e6, 1e12] N/m"),
    ("[planetary]", "zeta_m", "2.0", "[0, 1]"),
    ("[planetary]", "j_s", "1e-300", "[1e-5, 1e4] kg·m²"),
    ("[planetary]", "j_p", "1e5", "[1e-5, 1e4] kg·m²"),
    ("[planetary]", "j_r", "1e9", "[1e-5, 1e4] kg·m²"),
    ("[planetary]", "j_c", "1e-6", "[1e-5, 1e4] kg·m²"),
    ("[planetary]", "m_p", "1e9", "[0.01, 1e4] kg"),
    ("[planetary]", "m_p", "0.001", "[0.01, 1e4] kg"),
    ("[planetary]", "k_ring", "1e13", "[1000, 1e12] N·m/rad"),
    ("[planetary]", "c_ring", "1e9", "[0, 1e8] N·m·s/rad"),
    ("[errors]", "f_fa", "0.01", "[0, 0.001] m"),
    ("[errors]", "f_pt", "-0.01", "[-0.001, 0.001] m"),
    (
        "[errors]",
        "phi",
        "100.0",
        "[-6.283185307179586, 6.283185307179586] rad",
    ),
    ("[load]", "m0", "1e8", "[1, 1e7] N·m"),
    ("[load]", "m0", "0.5", "[1, 1e7] N·m"),
    ("[load]", "beta", "6.0", "[0, 5]"),
    ("[[load.pulse]]", "a", "1e300", "[-1, 100]"),
    ("[[load.pulse]]", "a", "101.0", "[-1, 100]"),
    ("[planetary]", "alpha", "1e300", "(0, π/2)"),
    ("[planetary]", "shape_a", "1e300", "[0, 1)"),
    ("[planetary]", "tip_relief", "1e300", "[0, 0.5]"),
];

#[test]
fn finite_but_absurd_values_are_refused_with_their_physical_range() {
    for (section, key, value, range) in BEYOND {
        let text = set(BASE, section, key, value);
        let table = section.trim_matches(['[', ']']);
        let field = if section.starts_with("[[") {
            format!("{table}[0].{key}")
        } else {
            format!("{table}.{key}")
        };
        let msg = match Scenario::from_toml_str(&text, "<variant>") {
            Err(e) => e.to_string(),
            Ok(_) => panic!("{field} = {value} was accepted"),
        };
        assert!(msg.contains(&format!("{field} =")), "{section} {key} = {value}:\n{msg}");
        assert!(
            msg.contains(range),
            "{section} {key} = {value}: message lacks {range:?}:\n{msg}"
        );
        if !matches!(key, "alpha" | "shape_a" | "tip_relief") {
            assert!(msg.contains("physical range"), "{msg}");
        }
    }
}

#[test]
fn kloss_backlash_gamma_and_tooth_overrides_have_physical_ranges() {
    let kloss = BASE.replace("model = \"dq\"", "model = \"kloss\"\nmk = 5000.0\nsk = 0.07");
    valid(&kloss);
    rejects(
        &set(&kloss, "[motor]", "mk", "1e7"),
        &["motor.mk = 10000000:", "[1, 1e6] N·m"],
    );
    rejects(&set(&kloss, "[motor]", "sk", "1.5"), &["motor.sk = 1.5:", "[0, 1]"]);
    let planetary = |line: &str| BASE.replace("[planetary]", &format!("[planetary]\n{line}"));
    valid(&planetary("backlash = 1.0e-4\ngamma_rs = 0.25"));
    rejects(
        &planetary("backlash = 0.5"),
        &["planetary.backlash = 0.5:", "[0, 0.01] m"],
    );
    rejects(
        &planetary("gamma_rs = 1e300"),
        &["planetary.gamma_rs = 1e300:", "[-1, 1] mesh cycles"],
    );
    let tooth = |line: &str| format!("{BASE}\n[[errors.tooth]]\ngear = \"sun\"\ntooth = 3\n{line}\n");
    rejects(&tooth("f_fa = 1.0"), &["errors.tooth[0].f_fa = 1:", "[0, 0.001] m"]);
    rejects(
        &tooth("f_pt = -1e300"),
        &["errors.tooth[0].f_pt = -1e300:", "[-0.001, 0.001] m"],
    );
    rejects(&tooth("phi = 7.0"), &["errors.tooth[0].phi = 7:", "rad"]);
}

#[test]
fn pole_pairs_and_picks_are_bounded() {
    use drumdrive::scenario::{MAX_PICKS, MAX_POLE_PAIRS};
    rejects(
        &set(BASE, "[motor]", "p", "4000000000"),
        &[&format!(
            "motor.p = 4000000000: must be at most MAX_POLE_PAIRS = {MAX_POLE_PAIRS}"
        )],
    );
    let ripple = BASE.replace("beta = 0.0", "beta = 0.0\na_pick = 0.05\nn_pick = 4000000000");
    rejects(
        &ripple,
        &[&format!(
            "load.n_pick = 4000000000: must be at most MAX_PICKS = {MAX_PICKS}"
        )],
    );
    let ripple = BASE.replace("beta = 0.0", "beta = 0.0\na_pick = 2.0\nn_pick = 36");
    rejects(&ripple, &["load.a_pick = 2:", "[0, 1]"]);
}

#[test]
fn table_motor_values_have_physical_ranges() {
    let table = |speed: &str, torque: &str| {
        let text = BASE.replace("model = \"dq\"", "model = \"table\"");
        format!("{text}\n[motor.table]\nspeed = {speed}\ntorque = {torque}\n")
    };
    valid(&table("[0.0, 140.0, 150.0, 157.1]", "[3000.0, 5000.0, 3000.0, -100.0]"));
    rejects(
        &table("[0.0, 140.0, 1e300]", "[1.0, 2.0, 3.0]"),
        &["motor.table.speed[2] = 1e300:", "[-1e4, 1e4] rad/s"],
    );
    rejects(
        &table("[0.0, 140.0, 157.0]", "[1.0, -1e300, 3.0]"),
        &["motor.table.torque[1] = -1e300:", "[-1e6, 1e6] N·m"],
    );
}

#[test]
fn fatigue_values_have_physical_ranges() {
    let cases = [
        (
            "[fatigue.tooth]",
            "c_f",
            "1e300",
            "fatigue.tooth.c_f = 1e300:",
            "[1, 1e7] Pa/N",
        ),
        (
            "[fatigue.tooth]",
            "c_h",
            "1.0",
            "fatigue.tooth.c_h = 1:",
            "[1000, 1e9] Pa/√N",
        ),
        ("[fatigue.shaft]", "k", "1e300", "fatigue.shaft.k = 1e300:", "[1, 50]"),
        (
            "[fatigue.shaft]",
            "n_knee",
            "1e300",
            "fatigue.shaft.n_knee = 1e300:",
            "[1000, 1e11] cycles",
        ),
        (
            "[fatigue.shaft]",
            "sun_shear_per_nm",
            "1e300",
            "sun_shear_per_nm = 1e300:",
            "[0.01, 1e8] Pa/(N·m)",
        ),
        (
            "[fatigue.shaft]",
            "endurance_limit",
            "1.0",
            "endurance_limit = 1:",
            "[1e6, 1e10] Pa",
        ),
        (
            "[fatigue.shaft]",
            "ultimate_strength",
            "1e300",
            "ultimate_strength = 1e300:",
            "[1e6, 1e10] Pa",
        ),
    ];
    for (section, key, value, field, range) in cases {
        rejects(&set(&with_fatigue(), section, key, value), &[field, range]);
    }
    let tooth_k = with_fatigue().replace("c_h = 1.9e6", "c_h = 1.9e6\nbending_k = 1e300");
    rejects(&tooth_k, &["fatigue.tooth.bending_k = 1e300:", "[1, 50]"]);
    let life = with_fatigue().replace("levels = 64", "levels = 64\ntarget_life_h = 1e300");
    rejects(&life, &["fatigue.target_life_h = 1e300:", "[0, 1e7] h"]);
    for (array, shown) in [
        ("[-1e300, 3.0e5]", "[-1e300, 300000]"),
        ("[0.0, 1.0e-9]", "[0, 0.000000001]"),
    ] {
        let text = set(&with_fatigue(), "[fatigue.range]", "mesh_n", array);
        rejects(
            &text,
            &[
                &format!("fatigue.range.mesh_n = {shown}:"),
                "MAX_RANGE_END",
                "MIN_RANGE_WIDTH",
            ],
        );
    }
}

#[test]
fn shaft_ultimate_strength_below_the_endurance_limit_is_refused() {
    let text = set(&with_fatigue(), "[fatigue.shaft]", "ultimate_strength", "1.0e8");
    rejects(
        &text,
        &[
            "fatigue.shaft.ultimate_strength = 100000000:",
            "must be above shaft.endurance_limit = 200000000 Pa",
        ],
    );
    let equal = set(&with_fatigue(), "[fatigue.shaft]", "ultimate_strength", "2.0e8");
    rejects(&equal, &["fatigue.shaft.ultimate_strength = 200000000:"]);
}
