//! Throughput of the WGSL backend against the CPU reference in the same run: instance-steps
//! per second for 1 024, 8 192 and 65 536 instances of the baseline, 200 steps each, on the
//! GPU in f32 and f64 (f64 where the adapter has `SHADER_F64`) and on the CPU reference
//! (f64, rayon over all cores, as the study engine runs it). Each instance is
//! `scenarios/paper-dynamic.toml`'s design (MODEL.md §7) with its form-error phase and sun
//! mesh stiffness varied, from the loaded start, statistics over the second half.
//!
//! Run `cargo bench --bench gpu_step` (set `VK_ICD_FILENAMES` to pick a Vulkan driver), or
//! `cargo bench --bench gpu_step -- --test` for a quick smoke run (64 instances, 20 steps).
//! The GPU figures are end to end: packing on the host, upload, dispatches, read-back and
//! conversion; shader compilation is not timed. Figures measured on lavapipe are in
//! `benches/RESULTS-gpu.md`.
//!
//! # Flops per instance-step of the f32 twin, counted by hand from `shaders/`
//!
//! Convention: add, sub, mul = 1; fma = 2; div, sqrt, sin, cos = 1. Not counted: negation,
//! `abs`, compares, `min`/`max`, `floor`, `round`, conversions, integer and bit operations,
//! loads and stores. Every operation is counted as the source writes it. The case: d-q motor,
//! fluctuating stiffness, no backlash or tip relief, β = 0, no pick ripple, one pulse, N = 4,
//! εE = 1.56, εI = 1.95 (as `benches/cpu_step.rs`); the GPU state has 32 components (the
//! layout of 8 planets, padded), and every vector operation runs over all 32.
//!
//! One evaluation (`evaluate`, `shaders/model/rhs.wgsl`):
//!
//! | part | flops |
//! |---|---|
//! | shafts: `Ts` 7 (2 div), `Tc` 3 | 10 |
//! | motor: `ωm` 2, slip 2; `dq_derivatives` 32 (currents 6, rotor currents 6, `ωe − p·ωm` 2, the four `dψ` 13, `Mm` 5); `stator_currents` again 6 | 42 |
//! | mesh inputs, per planet: `δ`, `δ̇`, `u` of each of its two meshes, 3 each | 18 × N = 72 |
//! | `sin_cos_turns` (no builtin sine: quarter-turn reduction 5, `a²` 1, sine polynomial 15, cosine polynomial 16) | 36 |
//! | one pair in the zone and in contact: `ξ` 2, `sin_cos_turns` 36, pair error 9, `kp(ξ)` 6, `δj` 1, `cp` 1, `kp·δj + cp·δ̇` 3, `F +=` 1 | 59 |
//! | one pair past the zone: `ξ` 2 | 2 |
//! | one mesh: `frac(u)` 1 + 59 + 59(ε − 1) + 2(2 − ε) = 5 + 57ε | sun 93.92, ring 116.15 |
//! | planet sums 2 and planet torque 2, per planet | 4 × N = 16 |
//! | drum load: two `steps_until` 4, `Σ +=` 1, `1 + Σ` 1, `M0·h` 1, `base·factor + ripple` 2 | 9 |
//! | accelerations 18 and state derivative 18 (`Φ̇` 1, `q̈m` 2, `q̈s` 2, `q̈d` 1, `q̈pn` 3 × N) | 36 |
//! | `ωd` | 1 |
//! | **one evaluation** (13 div) | **1026.28** |
//!
//! One step (`rk4_step` and the loop of `advance`, `shaders/backends/step.wgsl` and `run.wgsl`): 4 evaluations
//! (stages 2–4 and the new state's, which is the next step's first stage) 4105.12; `dt/2` and
//! `dt/6` 2; three stage `axpy`s 3 × 2 × 32 = 192; the combination `dt/6·(k1 + 2(k2 + k3) + k4)`
//! 5 × 32 = 160 and `y + increment` 32; the fixed-point phase advance 4 and `frac(Φ)` 3;
//! 393 outside the evaluations. The statistics of the new state: current amplitude 4, and at
//! most 18 more (the steady sums, over the reference before the window; 6 in the window).
//!
//! **Per instance-step: 4 × 1026.28 + 393 + 22 = 4520.12 ≈ 4520 flops** (the CPU reference's
//! 2519 of `benches/cpu_step.rs` count a library `sin_cos` as 2 and do not count statistics).

mod common;

use common::{open_adapter, paper_instances};
use drumdrive::backends::cpu::run::integrate_instance;
use drumdrive::backends::gpu::{GpuStudyRunner, Precision, Tuning};
use drumdrive::integration::InstanceInputs;
use drumdrive::integration::{Fate, Integration};
use drumdrive::model::initial::Start;
use drumdrive::stats::window::Window;
use rayon::prelude::*;
use std::time::Instant;

/// Flops per instance-step of the f32 twin (the count above).
const FLOPS_PER_STEP: f64 = 4.0 * 1026.28 + 393.0 + 22.0;

/// Instance-steps per second of `run` over `inputs`, after checking that every instance
/// completed.
fn rate(inputs: &[InstanceInputs], steps: i64, run: impl FnOnce() -> Vec<Fate>) -> f64 {
    let start = Instant::now();
    let fates = run();
    let seconds = start.elapsed().as_secs_f64();
    assert!(
        fates.iter().all(|f| *f == Fate::Completed),
        "an instance did not complete"
    );
    inputs.len() as f64 * steps as f64 / seconds
}

fn main() {
    let smoke = std::env::args().any(|a| a == "--test");
    let (sizes, steps): (&[usize], i64) = if smoke {
        (&[64], 20)
    } else {
        (&[1024, 8192, 65_536], 200)
    };
    let Some(ctx) = open_adapter() else {
        println!("gpu_step: no GPU adapter; nothing to measure");
        return;
    };
    let info = ctx.adapter_info();
    println!(
        "gpu_step: {} ({:?}, {:?}, {} {}); CPU reference on {} threads; {steps} steps per instance; \
         {FLOPS_PER_STEP:.2} flops per f32 instance-step (hand count, see benches/gpu_step.rs)",
        info.name,
        info.backend,
        info.device_type,
        info.driver,
        info.driver_info,
        rayon::current_num_threads()
    );
    let mut runners = vec![(
        "f32",
        GpuStudyRunner::new(&ctx, Precision::F32, Tuning::default()).unwrap(),
    )];
    if ctx.supports_f64() {
        runners.push((
            "f64",
            GpuStudyRunner::new(&ctx, Precision::F64, Tuning::default()).unwrap(),
        ));
    } else {
        println!("gpu_step: the adapter lacks SHADER_F64; f64 skipped");
    }
    let how = Integration {
        dt: 5e-6,
        start: Start::Loaded,
        window: Window::new(steps / 2, steps, 5e-6),
        max_compression: 1e-3,
        fatigue: None,
    };
    println!("| instances | backend | instance-steps/s | GFLOP/s (f32 count) |");
    println!("|---|---|---|---|");
    for &count in sizes {
        let inputs = paper_instances(count);
        let cpu = rate(&inputs, steps, || {
            inputs
                .par_iter()
                .map(|i| integrate_instance::<f64>(i, &how, None).0.fate)
                .collect()
        });
        println!("| {count} | CPU f64 (rayon) | {cpu:.0} | — |");
        for (name, runner) in &runners {
            let gpu = rate(&inputs, steps, || {
                runner
                    .run_chunk(&inputs, &how)
                    .unwrap()
                    .results
                    .iter()
                    .map(|r| r.fate)
                    .collect()
            });
            println!(
                "| {count} | GPU {name} | {gpu:.0} | {:.3} |",
                gpu * FLOPS_PER_STEP / 1e9
            );
        }
    }
}
