//! Fixtures of the figure and report tests (tests/report.rs, tests/browser.rs,
//! tests/campbell.rs): a short run and a small study of the paper case with an early pulse,
//! and the PNG checks.

use super::{drumdrive_ok, early_pulse_paper_case};
use std::path::Path;

/// The loaded paper case with its pulse at 30–35 ms, run for 60 ms (3000 steps), with
/// `replace` applied to the text; the output directory.
pub fn short_run(dir: &Path, name: &str, replace: (&str, &str)) -> String {
    let text = early_pulse_paper_case()
        .replace("t_end = 2.0 ", "t_end = 0.06 ")
        .replace(replace.0, replace.1);
    assert!(text.contains("t_end = 0.06 "), "the paper case's t_end moved");
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    let out = dir.join(name);
    drumdrive_ok(&["run", path.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"]);
    out.to_str().unwrap().to_owned()
}

/// A 20 ms study window around the moved pulse, M0 and U toleranced, `study` in the `[study]`
/// section (e.g. [`FIXED`]); the output directory.
pub fn small_study(dir: &Path, name: &str, study: &str) -> String {
    let mut text = early_pulse_paper_case();
    text.push_str(&format!(
        r#"
[study]
seed = 7
t_from = 0.02
t_to = 0.04
max_compression_m = 1e-3
{study}

[study.tolerances]
"load.m0" = {{ dist = "normal", rel_sd = 0.1, min = 50000.0, max = 90000.0 }}
"motor.u" = {{ dist = "normal", rel_sd = 0.03, min = 592.0, max = 724.0 }}
"#
    ));
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    let out = dir.join(name);
    drumdrive_ok(&[
        "study",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    out.to_str().unwrap().to_owned()
}

/// 40 random instances and one threshold on the peak sun–planet force.
pub const FIXED: &str = r#"instances = 40
design = "random"

[[study.threshold]]
statistic = "peak_sp_force_n"
op = ">"
value = 1.05e5"#;

/// The 8-bit RGB PNG at `path` decoded: width, height and its RGB bytes.
pub fn decode_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buffer = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buffer).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    buffer.truncate(info.buffer_size());
    (info.width, info.height, buffer)
}

/// The variance of `grey` levels.
pub fn variance(grey: &[f64]) -> f64 {
    let mean = grey.iter().sum::<f64>() / grey.len() as f64;
    grey.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / grey.len() as f64
}

/// The variance of the grey levels (0–255) of an RGB buffer.
pub fn grey_variance(rgb: &[u8]) -> f64 {
    let grey: Vec<f64> = rgb
        .chunks(3)
        .map(|p| (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0)
        .collect();
    variance(&grey)
}
