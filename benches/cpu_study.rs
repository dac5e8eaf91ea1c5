//! Throughput of the CPU backend through the user's command (issue 12 item 4): `drumdrive
//! study` on the shipped seam study at dt = 5 µs, with its statistics, thresholds and Parquet
//! rows, on 1 and 2 threads. It prints instance-steps/s and the fraction of the machine's f64
//! vector peak it reaches, counting the 2519 flops per step of `benches/cpu_step.rs` (the
//! yardstick, kept fixed), with the lane width it computes in (`drumdrive.cpu_lanes`).
//!
//! The machine's peak is `cores × clock × lanes × 2`: two floating-point ports, no fused
//! multiply-add (the model has none), `lanes` f64 per vector from the widest instruction set
//! the CPU reports (`Isa::detect`: AVX-512 8, AVX2 4, else 2: SSE2 or NEON), the clock from
//! `/proc/cpuinfo`.
//!
//! Run `cargo bench --bench cpu_study` (about two minutes here). `DRUMDRIVE_BASELINE=PATH`
//! (several paths joined by `:`) also runs older `drumdrive` binaries on the same study, in
//! the same sitting, and prints the ratios. Each binary and thread count runs
//! `DRUMDRIVE_BENCH_REPEATS` times (3), the binaries alternating, and the fastest run counts.
//! `-- --test` is the CI smoke mode (8 instances, 400 steps, one run).
//!
//! The study: `scenarios/seam-inclusions.toml` (loaded start, tolerances, ISO grade 7 tooth
//! errors, Poisson inclusions) with `dt = 5e-6`, `t_from = 0.1`, `t_to = 0.2` (40 000 steps,
//! statistics over the last 20 000) and `instances` instances.

use drumdrive::backends::cpu::lanes::{default_width, Isa};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Flops per instance-step, the count of `benches/cpu_step.rs`.
const FLOPS_PER_STEP: f64 = 2519.0;

/// Step and window of the benchmarked study, s.
const DT: f64 = 5.0e-6;
const T_FROM: f64 = 0.1;

/// The shipped seam study at `DT`, integrated to `t_to` with `instances` instances.
fn scenario_text(instances: u64, t_to: f64) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/seam-inclusions.toml");
    let text = std::fs::read_to_string(&path).expect("shipped scenario");
    let mut out = String::new();
    for line in text.lines() {
        let key = line.split('=').next().unwrap_or("").trim();
        let value = match key {
            "dt" => Some(format!("{DT:e}")),
            "t_from" => Some(format!("{T_FROM}")),
            "t_to" => Some(format!("{t_to}")),
            "instances" => Some(format!("{instances}")),
            _ => None,
        };
        match value {
            Some(v) => out.push_str(&format!("{key} = {v}\n")),
            None => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    out
}

/// Runs `binary study SCENARIO --out DIR --threads N`, returns the wall time, s.
fn run(binary: &Path, scenario: &Path, threads: usize) -> f64 {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("study");
    let start = Instant::now();
    let result = Command::new(binary)
        .arg("study")
        .arg(scenario)
        .arg("--out")
        .arg(&out)
        .args(["--threads", &threads.to_string()])
        .output()
        .expect("drumdrive runs");
    let secs = start.elapsed().as_secs_f64();
    assert!(
        result.status.success(),
        "{} failed: {}",
        binary.display(),
        String::from_utf8_lossy(&result.stderr)
    );
    let rows = out.join("instances").join("part-0-of-1.parquet");
    assert!(rows.is_file(), "no rows written by {}", binary.display());
    secs
}

/// The CPU's model name and clock, GHz, from `/proc/cpuinfo` (2.0 GHz assumed where absent).
fn machine_clock() -> (String, f64) {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let field = |name: &str| {
        info.lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split(':').nth(1))
            .map(|v| v.trim().to_string())
    };
    let mhz = field("cpu MHz").and_then(|v| v.parse::<f64>().ok());
    (
        field("model name").unwrap_or_else(|| "unknown CPU".into()),
        mhz.map_or(2.0, |m| m / 1000.0),
    )
}

fn main() {
    let smoke = std::env::args().any(|a| a == "--test");
    let (instances, t_to) = if smoke { (8, T_FROM + 0.001) } else { (128, 0.2) };
    let steps = (t_to / DT).round() as u64;
    let dir = tempfile::tempdir().expect("temp dir");
    let scenario = dir.path().join("seam-5us.toml");
    std::fs::write(&scenario, scenario_text(instances, t_to)).expect("scenario written");

    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let isa = Isa::detect();
    let lanes = isa.register_lanes();
    let (cpu, ghz) = machine_clock();
    let peak = cores as f64 * ghz * 1e9 * lanes as f64 * 2.0;
    println!(
        "machine: {cpu}, {cores} cores at {ghz:.2} GHz, {} ({lanes} f64 per register)",
        isa.name()
    );
    println!(
        "this build computes {} instances per vector (drumdrive.cpu_lanes)",
        default_width()
    );
    println!("f64 vector peak without fma: {:.1} GFLOP/s", peak / 1e9);
    println!("study: seam-inclusions at dt = 5 µs, {instances} instances × {steps} steps");

    let this = PathBuf::from(env!("CARGO_BIN_EXE_drumdrive"));
    let mut binaries = vec![("this build".to_string(), this)];
    if let Some(list) = std::env::var_os("DRUMDRIVE_BASELINE") {
        for path in std::env::split_paths(&list) {
            let name = format!("baseline {}", path.display());
            binaries.push((name, path));
        }
    }
    // The guest's speed drifts by tens of per cent between runs a minute apart: every binary
    // runs `repeats` times, the binaries alternating, and its fastest run counts.
    let repeats: usize = if smoke {
        1
    } else {
        std::env::var("DRUMDRIVE_BENCH_REPEATS").map_or(3, |v| v.parse().expect("DRUMDRIVE_BENCH_REPEATS is a count"))
    };
    println!("each binary and thread count runs {repeats} times, alternating; the fastest counts");
    let mut best = vec![f64::INFINITY; binaries.len() * 2];
    for _ in 0..repeats {
        for (b, (_, binary)) in binaries.iter().enumerate() {
            for (t, threads) in [1, 2].into_iter().enumerate() {
                let secs = run(binary, &scenario, threads);
                best[2 * b + t] = best[2 * b + t].min(secs);
            }
        }
    }
    let rate = |b: usize, t: usize| (instances * steps) as f64 / best[2 * b + t];
    for (b, (name, _)) in binaries.iter().enumerate() {
        for (t, threads) in [1usize, 2].into_iter().enumerate() {
            let used = cores.min(threads) as f64 / cores as f64;
            println!(
                "{name}: {threads} thread(s): {:.4e} instance-steps/s ({:.2} s), \
                 {:.2} % of the peak ({:.2} % of the peak of the cores used)",
                rate(b, t),
                best[2 * b + t],
                100.0 * rate(b, t) * FLOPS_PER_STEP / peak,
                100.0 * rate(b, t) * FLOPS_PER_STEP / (peak * used),
            );
        }
        println!("{name}: 2 threads / 1 thread = {:.2}×", rate(b, 1) / rate(b, 0));
    }
    for (b, (name, _)) in binaries.iter().enumerate().skip(1) {
        for (t, threads) in [1, 2].into_iter().enumerate() {
            println!(
                "{threads} thread(s): this build / {name} = {:.2}×",
                rate(0, t) / rate(b, t)
            );
        }
    }
}
