//! How the headline numbers depend on the step (issue 11's table): `scenarios/paper-dynamic.toml`
//! integrated by the f64 CPU reference at dt = 20, 10, 5 (shipped), 2.5, 1 and 0.5 µs, only
//! `dt` changed, over the window of a plain `drumdrive run` (from the pulse at 1.0 s to the end
//! at 2.0 s). Prints the peak sun–planet and planet–ring forces and the motor speed drop at
//! each step and their deviation from the finest step, and the wall time per simulated second.
//!
//! `cargo bench --bench step_convergence` (about a minute on 2 cores). The smoke mode
//! `-- --test` runs 20 and 10 µs over a window shortened to 1.0–1.02 s.

use drumdrive::backends::cpu::CpuBackend;
use drumdrive::backends::Backend;
use drumdrive::integration::{Fate, SeriesCase};
use drumdrive::model::initial::initial_state;
use drumdrive::scenario::Scenario;
use drumdrive::stats::window::StatRecord;
use std::time::Instant;

const SCENARIO: &str = include_str!("../scenarios/paper-dynamic.toml");

/// The window statistics of the shipped case at step `dt` (s) up to `t_end` (s), and the
/// wall time per simulated second.
fn at_step(dt: f64, t_end: f64) -> (StatRecord, f64) {
    let text = SCENARIO
        .replace("dt = 5.0e-6 ", &format!("dt = {dt:e} "))
        .replace("t_end = 2.0 ", &format!("t_end = {t_end} "));
    let scenario = Scenario::from_toml_str(&text, "paper-dynamic").unwrap_or_else(|e| panic!("{e}"));
    let params = scenario.params();
    let steps = scenario.steps();
    let case = SeriesCase {
        initial: initial_state(&params, scenario.run().start).expect("the paper's start"),
        window: SeriesCase::default_window(&params, steps),
        steps,
        record_every: None,
        max_compression: scenario.run().max_compression_m.expect("resolved"),
        fatigue: None,
        params,
    };
    let start = Instant::now();
    let out = CpuBackend
        .integrate_series(&case, &mut |_| {})
        .expect("the CPU reference");
    assert_eq!(out.fate, Fate::Completed, "dt = {dt:e}");
    (out.stats, start.elapsed().as_secs_f64() / t_end)
}

fn main() {
    let smoke = std::env::args().any(|a| a == "--test");
    let (dts, t_end): (&[f64], f64) = if smoke {
        (&[20e-6, 10e-6], 1.02)
    } else {
        (&[20e-6, 10e-6, 5e-6, 2.5e-6, 1e-6, 0.5e-6], 2.0)
    };
    let runs: Vec<(f64, StatRecord, f64)> = dts
        .iter()
        .map(|&dt| {
            let (s, wall) = at_step(dt, t_end);
            (dt, s, wall)
        })
        .collect();
    let finest = runs.last().expect("at least one step").1;
    let value = |s: &StatRecord| {
        [
            s.peak_sp.map_or(f64::NAN, |e| e.value),
            s.peak_pr.map_or(f64::NAN, |e| e.value),
            s.motor_speed_drop.unwrap_or(f64::NAN),
        ]
    };
    let reference = value(&finest);
    println!("step_convergence: scenarios/paper-dynamic.toml, f64 CPU reference, window 1.0 s to {t_end} s");
    println!("| dt | peak sun–planet force | vs finest | peak planet–ring force | vs finest | motor speed drop | vs finest | wall s per simulated s |");
    println!("|---|---|---|---|---|---|---|---|");
    for (dt, s, wall) in &runs {
        let v = value(s);
        let rel = |k: usize| 100.0 * (v[k] - reference[k]) / reference[k];
        println!(
            "| {:.1} µs | {:.0} N | {:+.2} % | {:.0} N | {:+.2} % | {:.6} rad/s | {:+.4} % | {:.2} |",
            dt * 1e6,
            v[0],
            rel(0),
            v[1],
            rel(1),
            v[2],
            rel(2),
            wall
        );
    }
}
