//! Study engine benchmark (CPU reference):
//! - instance-steps per second on 1 and 2 threads, 256 instances × 20 000 steps of the shipped
//!   seam study (loaded start, toleranced parameters, ISO grade 7 errors; its inclusions arrive
//!   after the benchmarked 0.1 s), statistics over the second half, rows written to Parquet;
//! - peak resident memory of `drumdrive study` for 1e4 and 1e6 instances of a 20-step run with
//!   the per-tooth columns (target: the second at most 1.1× the first + 8 bytes per instance).
//!
//! Each memory figure comes from a child process (this binary re-run with `--rss-child N`),
//! which runs the study in-process and prints its `VmHWM` from `/proc/self/status`.
//! `cargo bench --bench study -- --test` is the CI smoke mode: 8 instances × 200 steps and a
//! 1e3-instance memory probe.

use drumdrive::backends::cpu::CpuBackend;
use drumdrive::integration::Integration;
use drumdrive::output::parquet::TableWriter;
use drumdrive::scenario::Scenario;
use drumdrive::stats::window::Window;
use drumdrive::study::engine::{run_study, Execution};
use drumdrive::study::plan::StudyPlan;
use drumdrive::study::shard::Shard;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

/// The shipped seam study with `instances` instances integrated for `steps` steps in all,
/// statistics over the second half.
fn study(instances: u64, steps: u64) -> (Scenario, Integration) {
    let base = Scenario::from_path(Path::new("scenarios/seam-inclusions.toml")).expect("shipped scenario");
    let scenario = base.with_instances(instances).expect("valid override");
    let dt = scenario.run().dt;
    let study = scenario.study().expect("a study");
    let how = Integration {
        dt,
        start: scenario.run().start,
        window: Window::new(steps as i64 / 2, steps as i64, dt),
        max_compression: study.max_compression_m.expect("resolved when the scenario is read"),
        fatigue: None,
    };
    (scenario, how)
}

/// Runs the study into `dir`, returns the wall time in s.
fn run(instances: u64, steps: u64, threads: usize, dir: &Path) -> f64 {
    let (scenario, how) = study(instances, steps);
    let plan = StudyPlan::new(&scenario).expect("plan");
    let exec = Execution {
        threads,
        chunk: 256,
        shard: Shard::ALL,
        round: None,
    };
    let mut writer = TableWriter::create(&dir.join("part.parquet"), &[], true).expect("writer");
    let start = Instant::now();
    run_study(
        &plan,
        &how,
        &exec,
        &CpuBackend,
        &mut |t| Ok(writer.write(t)?),
        &mut |_| {},
        &mut |_, _| false,
    )
    .expect("study");
    writer.finish().expect("finish");
    start.elapsed().as_secs_f64()
}

/// Peak resident set of this process, kB.
fn vm_hwm_kb() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("Linux /proc");
    let line = status.lines().find(|l| l.starts_with("VmHWM:")).expect("VmHWM line");
    line.split_whitespace()
        .nth(1)
        .and_then(|v| v.parse().ok())
        .expect("a number")
}

/// Peak RSS of a child running `instances` instances of a 20-step study, kB.
fn child_rss(instances: u64) -> u64 {
    let out = Command::new(std::env::current_exe().expect("this binary"))
        .args(["--rss-child", &instances.to_string()])
        .output()
        .expect("child runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout)
        .trim()
        .parse()
        .expect("child prints its VmHWM")
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--rss-child") {
        let n: u64 = args[i + 1].parse().expect("instance count");
        let dir = tempfile::tempdir().expect("temp dir");
        run(n, 20, 2, dir.path());
        println!("{}", vm_hwm_kb());
        return;
    }
    let smoke = args.iter().any(|a| a == "--test");
    let (instances, steps) = if smoke { (8, 200) } else { (256, 20_000) };
    let dir = tempfile::tempdir().expect("temp dir");
    for threads in [1, 2] {
        let secs = run(instances, steps, threads, dir.path());
        let rate = (instances * steps) as f64 / secs;
        println!("study throughput: {threads} thread(s), {instances} instances × {steps} steps: {rate:.4e} instance-steps/s ({secs:.2} s)");
    }
    let sizes: &[u64] = if smoke { &[1_000] } else { &[10_000, 1_000_000] };
    let rss: Vec<u64> = sizes.iter().map(|&n| child_rss(n)).collect();
    for (n, kb) in sizes.iter().zip(&rss) {
        println!("peak RSS, {n} instances × 20 steps: {kb} kB");
    }
    if let [small, large] = rss[..] {
        let allowed = 1.1 * small as f64 + 8.0 * (sizes[1] as f64) / 1024.0;
        println!(
            "memory target: {large} kB ≤ 1.1 × {small} kB + 8 B × {} = {allowed:.0} kB: {}",
            sizes[1],
            large as f64 <= allowed
        );
    }
}
