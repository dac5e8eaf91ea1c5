//! Issue 16 item 4: `drumdrive modes SCENARIO --campbell FILE` prints the modes report, draws
//! the Campbell diagram (1200 × 800 PNG or SVG, not blank) and lists every crossing of an
//! excitation order with a natural frequency below synchronous speed, which a closed-form
//! recomputation here reproduces to 4 significant digits.

mod common;

use common::figures::{decode_png, grey_variance};
use common::{drumdrive, drumdrive_ok};
use drumdrive::model::modes::report;
use drumdrive::scenario::Scenario;
use std::f64::consts::TAU;
use std::path::Path;

const PAPER: &str = "scenarios/paper-dynamic.toml";

/// One crossing as listed: order name, mode number, mode frequency (Hz), motor speed (rad/s)
/// and rpm, the numbers as printed.
#[derive(Debug, Clone, PartialEq)]
struct Listed {
    order: String,
    mode: usize,
    hz: f64,
    speed: f64,
    rpm: f64,
}

/// The `crossing:` lines of `stdout`, in their order.
fn listed(stdout: &str) -> Vec<Listed> {
    stdout
        .lines()
        .filter_map(|l| l.strip_prefix("crossing: "))
        .map(|l| crossing(l).unwrap_or_else(|| panic!("unreadable crossing line: {l}")))
        .collect()
}

/// `ORDER × mode N (F Hz) at motor speed W rad/s (R rpm)`.
fn crossing(line: &str) -> Option<Listed> {
    let (order, rest) = line.split_once(" × mode ")?;
    let (mode, rest) = rest.split_once(" (")?;
    let (hz, rest) = rest.split_once(" Hz) at motor speed ")?;
    let (speed, rest) = rest.split_once(" rad/s (")?;
    let rpm = rest.strip_suffix(" rpm)")?;
    Some(Listed {
        order: order.to_owned(),
        mode: mode.parse().ok()?,
        hz: hz.parse().ok()?,
        speed: speed.parse().ok()?,
        rpm: rpm.parse().ok()?,
    })
}

/// The crossings of the scenario at `path` by closed form: each mode above 1 mHz (the
/// library's mean-stiffness frequencies) against the slopes, Hz per motor rad/s, of mesh
/// orders k = 1 … 6 (`k·zr/(2π·imp·(1 + zr/zs))`), the motor (`1/2π`) and the sun
/// (`1/(2π·imp)`), at `ωm = fn/slope` where that is below `ωs = 2π·f/p`.
fn closed_form(path: &Path) -> Vec<Listed> {
    let scenario = Scenario::from_path(path).unwrap();
    let d = scenario.design();
    let (zs, zr) = (f64::from(d.planetary.zs), f64::from(d.planetary.zr));
    let i_mp = d.shafts.i_mp;
    let ws = TAU * d.motor.f / f64::from(d.motor.p);
    let mesh = zr / (TAU * i_mp * (1.0 + zr / zs));
    let mut orders: Vec<(String, f64)> = (1..=6).map(|k| (format!("mesh order {k}"), k as f64 * mesh)).collect();
    orders.push(("motor rotation order".into(), 1.0 / TAU));
    orders.push(("sun rotation order".into(), 1.0 / (TAU * i_mp)));
    let modes = report(&scenario.params()).unwrap().mean_hz;
    assert!(
        modes[0] < 1e-3 && modes[1] > 1.0,
        "one rigid-body mode expected: {modes:?}"
    );
    let mut out = Vec::new();
    for (order, slope) in &orders {
        for (i, &hz) in modes.iter().enumerate().filter(|(_, &hz)| hz > 1e-3) {
            let speed = hz / slope;
            if speed < ws {
                out.push(Listed {
                    order: order.clone(),
                    mode: i + 1,
                    hz,
                    speed,
                    rpm: speed * 60.0 / TAU,
                });
            }
        }
    }
    out
}

/// Whether `printed` is `exact` to 4 significant digits (within half a unit of the fourth).
fn four_digits(printed: f64, exact: f64) -> bool {
    let unit = 10f64.powi(exact.abs().log10().floor() as i32 - 3);
    (printed - exact).abs() <= 0.5 * unit * (1.0 + 1e-9)
}

/// Runs `modes SCENARIO --campbell FILE` on `scenario`, which must succeed; its stdout.
fn campbell(scenario: &Path, file: &Path) -> String {
    let out = drumdrive_ok(&[
        "modes",
        scenario.to_str().unwrap(),
        "--campbell",
        file.to_str().unwrap(),
    ]);
    String::from_utf8(out.stdout).unwrap()
}

/// The listed crossings of `scenario` equal the closed form: same count, each order and mode
/// with its frequency, speed and rpm to 4 significant digits; listed by speed.
fn check_crossings(scenario: &Path, dir: &Path) -> usize {
    let stdout = campbell(scenario, &dir.join("c.png"));
    let got = listed(&stdout);
    assert!(
        got.windows(2).all(|w| w[0].speed <= w[1].speed),
        "not sorted by speed:\n{stdout}"
    );
    let key = |l: &Listed| (l.order.clone(), l.mode);
    let mut got_sorted = got.clone();
    got_sorted.sort_by_key(key);
    let mut want = closed_form(scenario);
    want.sort_by_key(key);
    assert_eq!(
        got_sorted.iter().map(key).collect::<Vec<_>>(),
        want.iter().map(key).collect::<Vec<_>>(),
        "crossings listed against the closed form:\n{stdout}"
    );
    for (g, w) in got_sorted.iter().zip(&want) {
        for (what, printed, exact) in [("Hz", g.hz, w.hz), ("rad/s", g.speed, w.speed), ("rpm", g.rpm, w.rpm)] {
            assert!(
                four_digits(printed, exact),
                "{} × mode {}: {printed} {what} printed, {exact} by closed form",
                w.order,
                w.mode
            );
        }
    }
    if want.is_empty() {
        assert!(stdout.lines().any(|l| l == "no crossings"), "{stdout}");
    }
    want.len()
}

/// The paper scenario with `from` replaced by `to` in its text, written into `dir`.
fn variant(dir: &Path, name: &str, replacements: &[(&str, &str)]) -> std::path::PathBuf {
    let text = common::edited(std::fs::read_to_string(PAPER).unwrap(), replacements, PAPER);
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn the_png_is_1200_by_800_not_blank_and_follows_the_modes_report() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("campbell.png");
    let stdout = campbell(Path::new(PAPER), &file);
    let modes = drumdrive_ok(&["modes", PAPER]);
    let report = String::from_utf8(modes.stdout).unwrap();
    assert!(
        stdout.starts_with(&report),
        "the modes report is not printed first:\n{stdout}"
    );
    assert!(
        stdout.contains("campbell diagram: ") && stdout.contains("rigid-body mode 1 left out"),
        "{stdout}"
    );
    let (width, height, rgb) = decode_png(&file);
    assert_eq!((width, height), (1200, 800));
    let variance = grey_variance(&rgb);
    assert!(variance > 100.0, "grey variance {variance} (blank?)");
    let left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, ["campbell.png"], "a temporary file is left");
}

#[test]
fn the_svg_is_xml_of_1200_by_800_with_the_order_lines() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("campbell.svg");
    campbell(Path::new(PAPER), &file);
    let text = std::fs::read_to_string(&file).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(root.attribute("width"), Some("1200"));
    assert_eq!(root.attribute("height"), Some("800"));
    let polylines = root.descendants().filter(|n| n.has_tag_name("polyline")).count();
    assert!(
        polylines >= 8,
        "{polylines} polylines: the eight order lines are missing"
    );
}

/// The shipped paper case: the 11.7 Hz mode is crossed by all six mesh orders and the motor
/// order below ωs ≈ 157 rad/s.
#[test]
fn the_paper_cases_crossings_are_the_closed_forms() {
    let dir = tempfile::tempdir().unwrap();
    assert_eq!(check_crossings(Path::new(PAPER), dir.path()), 7);
}

/// A 300 Hz supply (ωs ≈ 942 rad/s, the voltage scaled with it): mesh orders 2–6 cross the
/// 312 Hz mode too, and the sun order the 11.7 Hz one.
#[test]
fn a_faster_motors_crossings_are_the_closed_forms() {
    let dir = tempfile::tempdir().unwrap();
    let path = variant(
        dir.path(),
        "fast",
        &[("f = 50.0 ", "f = 300.0 "), ("u = 658.2 ", "u = 3949.2 ")],
    );
    let n = check_crossings(&path, dir.path());
    assert_eq!(
        n,
        6 + 1 + 1 + 5,
        "every order across 11.7 Hz, mesh orders 2–6 across 312 Hz"
    );
}

/// A 2 Hz supply (ωs = π rad/s): every order stays below the lowest mode.
#[test]
fn a_slow_motor_has_no_crossings() {
    let dir = tempfile::tempdir().unwrap();
    let path = variant(
        dir.path(),
        "slow",
        &[("f = 50.0 ", "f = 2.0 "), ("u = 658.2 ", "u = 26.3 ")],
    );
    assert_eq!(check_crossings(&path, dir.path()), 0);
}

#[test]
fn a_bad_extension_is_refused_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("campbell.jpg");
    let out = drumdrive(&["modes", PAPER, "--campbell", file.to_str().unwrap()]);
    assert!(!out.status.success(), "a .jpg was accepted");
    let stderr = String::from_utf8_lossy(&out.stderr);
    for needle in ["campbell.jpg", ".jpg", ".png", ".svg"] {
        assert!(stderr.contains(needle), "the message lacks {needle}: {stderr}");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "a file was written");
}
