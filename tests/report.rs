//! Issue 16 items 1, 2, 3 (in part) and 5 (in part): `drumdrive report DIR` draws the figures
//! of a run (with `--compare`) and of a study, lists exactly those in `report.json`, writes
//! `report.html` with every figure and no outside fetch; every PNG is 1200 × 800 and not
//! blank, every SVG is XML of that size. (The pixels of a known line: the unit test of
//! `src/report/plot.rs`.)

mod common;

use common::figures::{decode_png, grey_variance, short_run, small_study, FIXED};
use common::{drumdrive, drumdrive_ok, FATIGUE};
use drumdrive::report::plot::COLOURS;
use std::collections::BTreeSet;
use std::path::Path;

/// `report.json` of `dir`: the format and every figure's (file, title, shows).
fn manifest(dir: &str) -> (String, Vec<(String, String, String)>) {
    let text = std::fs::read_to_string(Path::new(dir).join("report.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let figures = json["figures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            let field = |k: &str| f[k].as_str().unwrap().to_owned();
            (field("file"), field("title"), field("shows"))
        })
        .collect();
    (json["format"].as_str().unwrap().to_owned(), figures)
}

/// The files in `dir/figures`, as `figures/<name>`.
fn figure_files(dir: &str) -> BTreeSet<String> {
    std::fs::read_dir(Path::new(dir).join("figures"))
        .unwrap()
        .map(|e| format!("figures/{}", e.unwrap().file_name().to_string_lossy()))
        .collect()
}

/// Whether the RGB buffer has a pixel of colour `c`, or of `c` blended with at least half of
/// it into the white background (curves are 1 px and anti-aliased), within 30 of that blend.
fn has_colour(rgb: &[u8], c: plotters::style::RGBColor) -> bool {
    let ink = [255.0 - c.0 as f64, 255.0 - c.1 as f64, 255.0 - c.2 as f64];
    let norm: f64 = ink.iter().map(|i| i * i).sum();
    rgb.chunks(3).any(|p| {
        let seen: Vec<f64> = p.iter().map(|v| 255.0 - *v as f64).collect();
        let alpha = ink.iter().zip(&seen).map(|(i, s)| i * s).sum::<f64>() / norm;
        let off: f64 = ink.iter().zip(&seen).map(|(i, s)| (s - alpha * i).powi(2)).sum();
        alpha >= 0.5 && off.sqrt() <= 30.0
    })
}

/// The manifest of `dir` lists exactly the files in `dir/figures`; every PNG is 1200 × 800
/// and not blank; the page holds every figure and fetches nothing. Returns the manifest.
fn check_png_report(dir: &str) -> Vec<(String, String, String)> {
    let (format, figures) = manifest(dir);
    assert_eq!(format, "png");
    let listed: BTreeSet<String> = figures.iter().map(|f| f.0.clone()).collect();
    assert_eq!(listed.len(), figures.len(), "a figure listed twice");
    assert_eq!(listed, figure_files(dir), "report.json against figures/");
    for (file, title, shows) in &figures {
        assert!(
            !title.is_empty() && !shows.is_empty(),
            "{file}: no title or description"
        );
        let (w, h, rgb) = decode_png(&Path::new(dir).join(file));
        assert_eq!((w, h), (1200, 800), "{file}");
        let variance = grey_variance(&rgb);
        assert!(variance > 100.0, "{file}: grey variance {variance} (blank?)");
    }
    let html = std::fs::read_to_string(Path::new(dir).join("report.html")).unwrap();
    for (file, _, _) in &figures {
        assert!(
            html.contains(&format!("<img src=\"{file}\"")),
            "report.html lacks {file}"
        );
    }
    assert!(
        !html.contains("http://") && !html.contains("https://"),
        "report.html fetches from the network"
    );
    figures
}

#[test]
fn a_run_report_has_every_figure_of_the_paper_and_overlays_a_second_run() {
    let dir = tempfile::tempdir().unwrap();
    let a = short_run(dir.path(), "a", ("", ""));
    let b = short_run(dir.path(), "b", ("stiffness = \"fluctuating\"", "stiffness = \"mean\""));
    drumdrive_ok(&["report", &a]);
    let alone = decode_png(&Path::new(&a).join("figures/motor_speed.png")).2;
    assert!(
        has_colour(&alone, COLOURS[0]) && !has_colour(&alone, COLOURS[1]),
        "one run: one colour"
    );

    drumdrive_ok(&["report", &a, "--compare", &b]);
    let figures = check_png_report(&a);
    let names: BTreeSet<&str> = figures.iter().map(|f| f.0.as_str()).collect();
    for name in [
        "motor_speed",
        "motor_speed_pulse",
        "drum_speed",
        "motor_torque",
        "mesh_force_sp",
        "mesh_force_sp_shock",
        "mesh_force_sp_steady",
        "mesh_force_pr",
        "mesh_force_pr_shock",
        "mesh_force_pr_steady",
        "stator_current_a",
        "stator_current_d",
        "stator_current_d_zoom",
        "sun_torque_spectrum",
    ] {
        assert!(
            names.contains(format!("figures/{name}.png").as_str()),
            "no figure {name}: {names:?}"
        );
    }
    let overlaid = decode_png(&Path::new(&a).join("figures/motor_speed.png")).2;
    assert!(
        has_colour(&overlaid, COLOURS[0]) && has_colour(&overlaid, COLOURS[1]),
        "--compare: two colours"
    );
    // The shock window is the scenario's pulse (t = 0.03 s, w = 0.005 s): [t − w/2, t + 2.5·w].
    let pulse = figures.iter().find(|f| f.0 == "figures/motor_speed_pulse.png").unwrap();
    assert!(pulse.2.contains("0.0275–0.0425 s"), "{}", pulse.2);
    // The isd zoom: the last 50 ms of the steady interval [t/2, t) = [0.015, 0.03) s, which
    // is shorter, so all of it.
    let zoom = figures
        .iter()
        .find(|f| f.0 == "figures/stator_current_d_zoom.png")
        .unwrap();
    assert!(zoom.2.contains("0.0150–0.0300 s"), "{}", zoom.2);
    let html = std::fs::read_to_string(Path::new(&a).join("report.html")).unwrap();
    assert!(html.contains("drumdrive.compute_id"), "no provenance in report.html");
    assert!(
        html.contains("[[load.pulse]]") && html.contains("t = 0.03"),
        "no scenario text in report.html"
    );
}

#[test]
fn svg_figures_are_xml_of_the_stated_size_and_replace_the_png_ones() {
    let dir = tempfile::tempdir().unwrap();
    let a = short_run(dir.path(), "a", ("", ""));
    drumdrive_ok(&["report", &a]);
    drumdrive_ok(&["report", &a, "--format", "svg"]);
    let (format, figures) = manifest(&a);
    assert_eq!(format, "svg");
    let listed: BTreeSet<String> = figures.iter().map(|f| f.0.clone()).collect();
    assert_eq!(
        listed,
        figure_files(&a),
        "report.json against figures/ (the PNGs must be gone)"
    );
    assert!(listed.len() >= 10, "{listed:?}");
    for file in &listed {
        assert!(file.ends_with(".svg"), "{file}");
        let text = std::fs::read_to_string(Path::new(&a).join(file)).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{file}: {e}"));
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "svg", "{file}");
        assert_eq!(root.attribute("width"), Some("1200"), "{file}");
        assert_eq!(root.attribute("height"), Some("800"), "{file}");
        assert!(
            root.descendants().filter(|n| n.has_tag_name("polyline")).count() > 0,
            "{file}: no curve"
        );
    }
    let html = std::fs::read_to_string(Path::new(&a).join("report.html")).unwrap();
    assert!(listed.iter().all(|f| html.contains(f.as_str())));
}

#[test]
fn a_study_report_draws_the_distributions_thresholds_and_rank_correlations() {
    let dir = tempfile::tempdir().unwrap();
    let s = small_study(dir.path(), "s", FIXED);
    drumdrive_ok(&["report", &s]);
    let figures = check_png_report(&s);
    let names: BTreeSet<&str> = figures.iter().map(|f| f.0.as_str()).collect();
    for stat in [
        "peak_sp_force_n",
        "peak_pr_force_n",
        "dyn_factor_sp",
        "dyn_factor_pr",
        "motor_speed_drop_rad_s",
        "drum_speed_drop_rad_s",
        "peak_motor_torque_nm",
        "peak_sun_torque_nm",
    ] {
        for kind in ["histogram", "exceedance"] {
            let file = format!("figures/{kind}_{stat}.png");
            assert!(names.contains(file.as_str()), "no {file}: {names:?}");
        }
    }
    assert!(names.contains("figures/spearman_peak_sp_force_n.png"), "{names:?}");
    // The two toleranced inputs are the two that rank highest (the tooth errors are fixed).
    for input in ["in_load_m0_nm", "in_motor_u_v"] {
        let file = format!("figures/scatter_peak_sp_force_n_{input}.png");
        assert!(names.contains(file.as_str()), "no {file}: {names:?}");
    }
    assert!(
        !names
            .iter()
            .any(|n| n.starts_with("figures/sobol_") || n.starts_with("figures/rainflow_")),
        "Sobol or rainflow figures without their outputs: {names:?}"
    );
    // The threshold is marked in the colour of the first mark, on the histogram and the curve.
    for kind in ["histogram", "exceedance"] {
        let rgb = decode_png(&Path::new(&s).join(format!("figures/{kind}_peak_sp_force_n.png"))).2;
        assert!(has_colour(&rgb, COLOURS[1]), "{kind}: no threshold mark");
    }
    let html = std::fs::read_to_string(Path::new(&s).join("report.html")).unwrap();
    for needle in [
        "summary.parquet",
        "exceedance.parquet",
        "mean_lo95",
        "cp_hi95",
        "drumdrive.study_id",
    ] {
        assert!(html.contains(needle), "report.html lacks {needle}");
    }
}

#[test]
fn a_subset_study_report_draws_the_level_thresholds() {
    let dir = tempfile::tempdir().unwrap();
    let subset = "design = \"subset\"\n\n[study.subset]\nstatistic = \"peak_sp_force_n\"\nop = \">\"\nvalue = 1.15e5\nsamples_per_level = 100\n";
    let s = small_study(dir.path(), "sub", subset);
    drumdrive_ok(&["report", &s]);
    let figures = check_png_report(&s);
    for file in ["figures/subset_levels.png", "figures/subset_samples.png"] {
        assert!(figures.iter().any(|f| f.0 == file), "no {file}: {figures:?}");
    }
    // Level 0 in the first colour, level 1 (if the event is rare enough to need it) in the
    // second; the thresholds as black bars.
    let rgb = decode_png(&Path::new(&s).join("figures/subset_samples.png")).2;
    assert!(has_colour(&rgb, COLOURS[0]), "no level-0 samples");
}

#[test]
fn a_fatigue_study_report_draws_the_rainflow_matrices_and_engagement_spectra_as_heat_maps() {
    let dir = tempfile::tempdir().unwrap();
    let s = small_study(
        dir.path(),
        "fat",
        &format!(
            "{FIXED}
{FATIGUE}"
        ),
    );
    drumdrive_ok(&["report", &s]);
    let figures = check_png_report(&s);
    for name in [
        "rainflow_sp_force",
        "rainflow_pr_force",
        "rainflow_sun_shaft_torque",
        "rainflow_drum_shaft_torque",
        "tooth_engagement",
    ] {
        let file = format!("figures/{name}.png");
        assert!(figures.iter().any(|f| f.0 == file), "no {file}: {figures:?}");
        // The fullest and the emptiest cell take the two ends of the colour scale.
        let rgb = decode_png(&Path::new(&s).join(&file)).2;
        for t in [0.0, 1.0] {
            let c = drumdrive::report::plot::heat(t);
            assert!(has_colour(&rgb, c), "{file}: no cell of colour {c:?} (t = {t})");
        }
    }
}

#[test]
fn a_saltelli_study_report_draws_the_sobol_indices() {
    let dir = tempfile::tempdir().unwrap();
    let s = small_study(dir.path(), "sal", "instances = 16\ndesign = \"saltelli\"");
    drumdrive_ok(&["report", &s]);
    let figures = check_png_report(&s);
    let sobol = figures.iter().find(|f| f.0 == "figures/sobol_peak_sp_force_n.png");
    let sobol = sobol.unwrap_or_else(|| panic!("no Sobol figure: {figures:?}"));
    assert!(sobol.2.contains("S1") && sobol.2.contains("ST"), "{}", sobol.2);
    let rgb = decode_png(&Path::new(&s).join(&sobol.0)).2;
    assert!(
        has_colour(&rgb, COLOURS[0]) && has_colour(&rgb, COLOURS[1]),
        "S1 and ST bars in two colours"
    );
}

#[test]
fn a_stopped_study_report_draws_the_interval_width_against_instances() {
    let dir = tempfile::tempdir().unwrap();
    let stop = FIXED.replace("instances = 40", "instances = 10")
        + "\n\n[study.stop]\nround = 10\nmax_instances = 30\nrel_half_width = 1e-3\n";
    let s = small_study(dir.path(), "stop", &stop);
    drumdrive_ok(&["report", &s]);
    let figures = check_png_report(&s);
    let width = figures.iter().find(|f| f.0 == "figures/stop_interval_width.png");
    let width = width.unwrap_or_else(|| panic!("no interval-width figure: {figures:?}"));
    assert!(width.2.contains("rel_half_width"), "{}", width.2);
}

#[test]
fn a_directory_without_outputs_is_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().to_str().unwrap();
    let out = drumdrive(&["report", empty]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("holds neither timeseries.parquet nor instances/part-*.parquet"),
        "{stderr}"
    );
    assert!(!dir.path().join("report.html").exists() && !dir.path().join("figures").exists());

    let a = short_run(dir.path(), "a", ("", ""));
    let out = drumdrive(&["report", &a, "--compare", empty]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("holds no timeseries.parquet"), "{stderr}");
}

#[test]
fn a_study_report_overlays_a_second_study_and_refuses_a_run_to_compare() {
    let dir = tempfile::tempdir().unwrap();
    let a = small_study(dir.path(), "a", FIXED);
    let b = small_study(dir.path(), "b", &FIXED.replace("instances = 40", "instances = 30"));
    drumdrive_ok(&["report", &a, "--compare", &b]);
    let figures = check_png_report(&a);
    let curve = figures
        .iter()
        .find(|f| f.0 == "figures/exceedance_peak_sp_force_n.png")
        .unwrap();
    assert!(
        curve
            .2
            .contains("a (40 instances with a value) and b (30 instances with a value)"),
        "{}",
        curve.2
    );
    for kind in ["histogram", "exceedance"] {
        let rgb = decode_png(&Path::new(&a).join(format!("figures/{kind}_peak_sp_force_n.png"))).2;
        assert!(
            has_colour(&rgb, COLOURS[0]) && has_colour(&rgb, COLOURS[1]),
            "{kind}: the two studies in two colours"
        );
        // The threshold's mark takes the colour after the two studies'.
        assert!(has_colour(&rgb, COLOURS[2]), "{kind}: no threshold mark");
    }
    let run = short_run(dir.path(), "r", ("", ""));
    let out = drumdrive(&["report", &a, "--compare", &run]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("holds no instances/part-*.parquet"), "{stderr}");
}
