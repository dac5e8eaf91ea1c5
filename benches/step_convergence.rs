//! How the headline numbers depend on the step (issue 11's table): `scenarios/paper-dynamic.toml`
//! integrated by the f64 CPU reference at dt = 20, 10, 5 (shipped), 2.5, 1 and 0.5 µs, only
//! `dt` changed, over the window of a plain `drumdrive run` (from the pulse at 1.0 s to the end
//! at 2.0 s). Prints the peak sun–planet and planet–ring forces and the motor speed drop at
//! each step and their deviation from the finest step, and the wall time per simulated second.
//!
//! Then the same for 32 instances of `scenarios/seam-inclusions.toml`'s study (drawn
//! tolerances, tooth errors and inclusions, whose corners fall inside steps) at 40, 20 and
//! 10 µs against 0.5 µs: the largest deviation over the instances of each statistic.
//!
//! `cargo bench --bench step_convergence` (about eight minutes on 2 cores). The smoke mode
//! `-- --test` runs 20 and 10 µs over a window shortened to 1.0–1.02 s, and two seam
//! instances over 0.1–0.15 s.

use drumdrive::backends::cpu::run::integrate_instance;
use drumdrive::backends::cpu::CpuBackend;
use drumdrive::backends::Backend;
use drumdrive::integration::{Fate, SeriesCase};
use drumdrive::model::initial::initial_state;
use drumdrive::scenario::Scenario;
use drumdrive::stats::window::StatRecord;
use drumdrive::study::plan::StudyPlan;
use rayon::prelude::*;
use std::time::Instant;

const SCENARIO: &str = include_str!("../scenarios/paper-dynamic.toml");
const SEAM: &str = include_str!("../scenarios/seam-inclusions.toml");

/// The shipped step of both scenarios, as their files write it.
const SHIPPED_DT: &str = "dt = 2.0e-5 ";

/// The window statistics of the shipped case at step `dt` (s) up to `t_end` (s), and the
/// wall time per simulated second.
fn at_step(dt: f64, t_end: f64) -> (StatRecord, f64) {
    let text = SCENARIO
        .replace(SHIPPED_DT, &format!("dt = {dt:e} "))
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

/// Peak sun–planet force, peak planet–ring force and motor speed drop of `count` seam study
/// instances at step `dt` (s), the window ending at `t_to` (s).
fn seam_at_step(dt: f64, count: u64, t_to: f64) -> Vec<[f64; 4]> {
    let text = SEAM
        .replace(SHIPPED_DT, &format!("dt = {dt:e} "))
        .replace("t_to = 1.1 ", &format!("t_to = {t_to} "));
    let scenario = Scenario::from_toml_str(&text, "seam-inclusions").unwrap_or_else(|e| panic!("{e}"));
    let plan = StudyPlan::new(&scenario).expect("the shipped study");
    let how = plan.integration();
    (0..count)
        .into_par_iter()
        .map(|i| {
            let inputs = plan.inputs(i).expect("instance inputs");
            let (r, _) = integrate_instance::<f64>(&inputs, &how, None);
            let s = r.stats.expect("integrated");
            [
                s.peak_sp.map_or(f64::NAN, |e| e.value),
                s.peak_pr.map_or(f64::NAN, |e| e.value),
                s.motor_speed_drop.unwrap_or(f64::NAN),
                s.limited_steps as f64,
            ]
        })
        .collect()
}

/// The seam table: the largest relative deviation over the instances at each step.
fn seam_table(smoke: bool) {
    let (dts, count, t_to): (&[f64], u64, f64) = if smoke {
        (&[20e-6, 10e-6], 2, 0.15)
    } else {
        (&[40e-6, 20e-6, 10e-6, 0.5e-6], 32, 1.1)
    };
    let runs: Vec<(f64, Vec<[f64; 4]>)> = dts.iter().map(|&dt| (dt, seam_at_step(dt, count, t_to))).collect();
    let reference = &runs.last().expect("a reference").1;
    println!();
    println!(
        "step_convergence: scenarios/seam-inclusions.toml, instances 0…{}, f64 CPU reference, window 0.1 s to {t_to} s",
        count - 1
    );
    println!("| dt | largest |Δ peak sun–planet| | largest |Δ peak planet–ring| | largest |Δ motor speed drop| | steps at the exit bound, all instances |");
    println!("|---|---|---|---|---|");
    for (dt, rows) in &runs[..runs.len() - 1] {
        let worst = |k: usize| {
            rows.iter()
                .zip(reference)
                .map(|(a, b)| ((a[k] - b[k]) / b[k]).abs() * 100.0)
                .fold(0.0, f64::max)
        };
        let limited: f64 = rows.iter().map(|r| r[3]).sum();
        println!(
            "| {:.2} µs | {:.4} % | {:.4} % | {:.4} % | {limited} |",
            dt * 1e6,
            worst(0),
            worst(1),
            worst(2)
        );
    }
}

fn main() {
    let smoke = std::env::args().any(|a| a == "--test");
    let (dts, t_end): (&[f64], f64) = if smoke {
        (&[20e-6, 10e-6], 1.02)
    } else {
        (&[40e-6, 20e-6, 10e-6, 5e-6, 2.5e-6, 1e-6, 0.5e-6, 0.25e-6], 2.0)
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
    println!("| dt | peak sun–planet force | vs finest | peak planet–ring force | vs finest | motor speed drop | vs finest | wall s per simulated s | steps at the exit bound |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for (dt, s, wall) in &runs {
        let v = value(s);
        let rel = |k: usize| 100.0 * (v[k] - reference[k]) / reference[k];
        println!(
            "| {:.2} µs | {:.0} N | {:+.3} % | {:.0} N | {:+.3} % | {:.6} rad/s | {:+.4} % | {:.2} | {} |",
            dt * 1e6,
            v[0],
            rel(0),
            v[1],
            rel(1),
            v[2],
            rel(2),
            wall,
            s.limited_steps
        );
    }
    seam_table(smoke);
}
