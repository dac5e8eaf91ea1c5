//! The GPU backend against the CPU reference, on whatever adapter there is (lavapipe in CI).
//! Without an adapter the GPU tests print a notice and pass, unless `CI` or
//! `DRUMDRIVE_REQUIRE_GPU=1` is set: then they fail. The shader validation and layout test
//! needs no GPU.

mod common;

use drumdrive::backends::cpu::run::{integrate_instance, integrate_series};
use drumdrive::backends::cpu::Integrator;
use drumdrive::backends::gpu::budget::LoopBounds;
use drumdrive::backends::gpu::layout::SignalControl;
use drumdrive::backends::gpu::layout::{host_layouts, mismatches, GpuReal};
use drumdrive::backends::gpu::shaders::{
    assembled_prefix, signal_source, source, validate, ENTRY_POINT, FATIGUE_CONSTANT, SHADER_FILES, SIGNAL_ENTRY_POINT,
};
use drumdrive::backends::gpu::signal::count_signals;
use drumdrive::backends::gpu::{list_adapters, AdapterChoice, GpuContext, GpuError, GpuStudyRunner, Precision, Tuning};
use drumdrive::fatigue::flanks::ToothGroup;
use drumdrive::fatigue::levels::Levels;
use drumdrive::fatigue::rainflow::RainflowCounter;
use drumdrive::fatigue::record::{FatigueConfig, ShaftsSn};
use drumdrive::fatigue::sn::{MinerRule, ShaftSn, SnCurve, ToothSn, ISO6336_BENDING, ISO6336_CONTACT};
use drumdrive::integration::{Batch, Fate, InstanceInputs, InstanceResult, Integration, SeriesCase};
use drumdrive::model::design::{Design, MotorModel, PulseDesign, StiffnessModel, TorqueTable};
use drumdrive::model::initial::{initial_state, Start};
use drumdrive::model::teeth::ToothRecords;
use drumdrive::output::spectra_table::SpectraTotals;
use drumdrive::stats::window::{StatRecord, Window};
use drumdrive::study::compare::PEAK_FORCE_F32;
use std::sync::OnceLock;

const DT: f64 = 5e-6;

// ---------------------------------------------------------------------------------------
// (a) Validation and layout, no GPU needed.

fn layouts_agree<R: GpuReal>(module: &naga::Module) {
    let errors: Vec<String> = host_layouts::<R>().iter().flat_map(|h| mismatches(module, h)).collect();
    assert!(errors.is_empty(), "{} layouts differ:\n{}", R::WGSL, errors.join("\n"));
}

#[test]
fn every_shader_validates_and_every_struct_matches_its_host_twin() {
    for precision in [Precision::F32, Precision::F64] {
        // Each file with the files it builds on, then the whole module.
        for files in 1..=SHADER_FILES.len() {
            let text = assembled_prefix(precision, files);
            if let Err(e) = validate(&text, precision) {
                panic!("{} ({precision:?}) does not validate:\n{e}", SHADER_FILES[files - 1].0);
            }
        }
        let module = validate(&source(precision), precision).unwrap();
        for fatigue in [0.0, 1.0] {
            write_spirv(&module, precision, ENTRY_POINT, &[(FATIGUE_CONSTANT, fatigue)]);
        }
        match precision {
            Precision::F32 => layouts_agree::<f32>(&module),
            Precision::F64 => layouts_agree::<f64>(&module),
        }
    }
}

/// Translates `module` to SPIR-V for `entry` with the pipeline `constants`, as wgpu's Vulkan
/// backend does: naga's writer has failed on modules its validator passed (a pointer to a
/// struct member as a call argument).
fn write_spirv(module: &naga::Module, precision: Precision, entry: &str, constants: &[(&str, f64)]) {
    let caps = match precision {
        Precision::F32 => naga::valid::Capabilities::empty(),
        Precision::F64 => naga::valid::Capabilities::FLOAT64,
    };
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps)
        .validate(module)
        .unwrap();
    let constants = constants.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    let stage = naga::ShaderStage::Compute;
    let (module, info) =
        naga::back::pipeline_constants::process_overrides(module, &info, Some((stage, entry)), &constants).unwrap();
    let (module, info) = (module.as_ref(), info.as_ref());
    let pipeline = naga::back::spv::PipelineOptions {
        shader_stage: stage,
        entry_point: entry.into(),
    };
    let options = naga::back::spv::Options::default();
    if let Err(e) = naga::back::spv::write_vec(module, info, &options, Some(&pipeline)) {
        panic!("{precision:?} {entry}: SPIR-V: {e}");
    }
}

#[test]
fn the_rainflow_test_kernel_validates() {
    let module = validate(&signal_source(), Precision::F32).unwrap();
    write_spirv(&module, Precision::F32, SIGNAL_ENTRY_POINT, &[]);
    let errors = mismatches(&module, &SignalControl::layout());
    assert!(errors.is_empty(), "{errors:?}");
}

#[test]
fn the_baseline_takes_3_steps_per_dispatch() {
    let bounds = baseline_bounds();
    assert_eq!(
        (
            bounds.per_evaluation(),
            bounds.per_natural_evaluation(),
            bounds.per_record()
        ),
        (36, 60, 15)
    );
    assert_eq!((bounds.per_first_exit(), bounds.evaluations_per_step()), (332, 115));
    assert_eq!((bounds.per_step(), bounds.fixed()), (8933, 81));
    assert_eq!(bounds.steps_per_dispatch(), 3);
}

#[test]
fn with_fatigue_on_64_levels_the_baseline_takes_3_steps_per_dispatch() {
    let bounds = LoopBounds {
        fatigue_levels: 64,
        ..baseline_bounds()
    };
    assert_eq!(bounds.per_record(), 15 + 70);
    assert_eq!((bounds.per_step(), bounds.fixed()), (9003, 791));
    assert_eq!(bounds.steps_per_dispatch(), 3);
}

/// The loop bounds of the baseline: 4 planets, 2 pairs per mesh, one pulse (hardness loop 2).
fn baseline_bounds() -> LoopBounds {
    LoopBounds {
        planets: 4,
        pairs_sp: 2,
        pairs_pr: 2,
        pulses: 1,
        hardness: 2,
        corners: 0,
        fatigue_levels: 0,
    }
}

// ---------------------------------------------------------------------------------------
// The device, shared by the tests of this binary.

struct Gpu {
    ctx: GpuContext,
    f32: GpuStudyRunner,
    f64: Option<GpuStudyRunner>,
}

fn gpu_required() -> bool {
    std::env::var_os("CI").is_some() || std::env::var("DRUMDRIVE_REQUIRE_GPU").is_ok_and(|v| v == "1")
}

fn open() -> Result<Gpu, GpuError> {
    let adapters = list_adapters();
    let pick = adapters.iter().find(|a| !a.is_software).or(adapters.first());
    let index = pick.map(|a| a.index).ok_or(GpuError::NoAdapter("any".into()))?;
    let ctx = GpuContext::new(&AdapterChoice::Index(index))?;
    let f32 = GpuStudyRunner::new(&ctx, Precision::F32, Tuning::default())?;
    let f64 = match ctx.supports_f64() {
        true => Some(GpuStudyRunner::new(&ctx, Precision::F64, Tuning::default())?),
        false => None,
    };
    let info = ctx.adapter_info();
    eprintln!(
        "GPU tests on {} ({:?}, {:?}, driver {} {}), f64: {}",
        info.name,
        info.backend,
        info.device_type,
        info.driver,
        info.driver_info,
        f64.is_some()
    );
    Ok(Gpu { ctx, f32, f64 })
}

/// The shared device, or `None` (with a notice) where there is none and none is required.
fn gpu() -> Option<&'static Gpu> {
    static GPU: OnceLock<Option<Gpu>> = OnceLock::new();
    GPU.get_or_init(|| match open() {
        Ok(g) => Some(g),
        Err(e) if gpu_required() => panic!("a GPU adapter is required (CI or DRUMDRIVE_REQUIRE_GPU=1): {e}"),
        Err(e) => {
            eprintln!("skipping the GPU tests: {e}");
            None
        }
    })
    .as_ref()
}

// ---------------------------------------------------------------------------------------
// Instances built by hand from the baseline.

fn inputs(instance: u64, design: Design) -> InstanceInputs {
    InstanceInputs {
        instance,
        records: ToothRecords::from_design(&design),
        design,
        scalars: vec![],
        inclusions: vec![],
    }
}

/// A pulse of `amplitude` from step `start` for `width` steps, rise `tau` steps.
fn pulse(start: f64, width: f64, tau: f64, amplitude: f64) -> PulseDesign {
    PulseDesign {
        t: start * DT,
        w: width * DT,
        a: amplitude,
        tau: tau * DT,
    }
}

/// Nine instances over the models and options: d-q, circuit and Kloss motors, mean and
/// fluctuating stiffness, tip relief and backlash, speed exponent and pick ripple, an
/// off-grid trapezoid, per-tooth errors, three planets, zero form errors (instance 7), tooth
/// pairs separating.
fn instances() -> Vec<InstanceInputs> {
    let base = || {
        let mut d = common::baseline_design();
        d.load.pulse = vec![pulse(1000.0, 500.0, 0.0, 1.0)];
        d
    };
    let mut v = Vec::new();
    v.push(base());
    let mut d = base();
    d.motor.model = MotorModel::Circuit;
    v.push(d);
    let mut d = base();
    d.motor.model = MotorModel::Kloss;
    d.planetary.stiffness = StiffnessModel::Mean;
    v.push(d);
    let mut d = base();
    d.planetary.tip_relief = 0.1;
    d.planetary.backlash = Some(5e-5);
    d.load.pulse = vec![pulse(1000.0, 300.0, 0.0, 2.0)];
    v.push(d);
    let mut d = base();
    d.load.beta = 1.0;
    d.load.a_pick = 0.05;
    d.load.n_pick = 36;
    v.push(d);
    let mut d = base();
    d.load.pulse = vec![pulse(1000.3, 600.7, 150.25, 1.2), pulse(1400.5, 200.0, 0.0, 0.5)];
    d.errors.f_pt = 2e-6;
    d.errors.phi = 0.7;
    d.errors.tooth.push(drumdrive::model::design::ToothError {
        gear: drumdrive::model::design::Gear::Sun,
        planet: None,
        tooth: 3,
        flank: None,
        f_pt: Some(-4e-6),
        f_fa: Some(3e-6),
        phi: Some(1.1),
    });
    v.push(d);
    let mut d = base();
    d.planetary.n = 3;
    d.motor.u *= 0.9;
    v.push(d);
    let mut d = base();
    d.errors.f_fa = 0.0;
    v.push(d);
    // A light load: the 1.6 µm static compression is below the 2 µm pair error, so pairs
    // separate every mesh cycle.
    let mut d = base();
    d.load.m0 = 5000.0;
    v.push(d);
    v.into_iter().enumerate().map(|(i, d)| inputs(i as u64, d)).collect()
}

fn integration(steps: i64, n_from: i64, start: Start, max_compression: f64) -> Integration {
    Integration {
        dt: DT,
        start,
        window: Window::new(n_from, steps, DT),
        max_compression,
        fatigue: None,
    }
}

fn cpu(inputs: &[InstanceInputs], how: &Integration) -> Vec<InstanceResult> {
    inputs
        .iter()
        .map(|i| integrate_instance::<f64>(i, how, None).0)
        .collect()
}

// ---------------------------------------------------------------------------------------
// (b) GPU against the CPU reference.

/// One compared statistic: name, GPU and CPU values, relative tolerance and floor.
struct Check {
    name: &'static str,
    rel: f64,
    floor: f64,
    get: fn(&StatRecord) -> Option<f64>,
}

const F32_CHECKS: [Check; 8] = [
    Check {
        name: "peak sp force",
        rel: PEAK_FORCE_F32.0,
        floor: PEAK_FORCE_F32.1,
        get: |s| s.peak_sp.map(|e| e.value),
    },
    Check {
        name: "peak pr force",
        rel: PEAK_FORCE_F32.0,
        floor: PEAK_FORCE_F32.1,
        get: |s| s.peak_pr.map(|e| e.value),
    },
    Check {
        name: "motor speed drop",
        rel: 1e-2,
        floor: 1e-3,
        get: |s| s.motor_speed_drop,
    },
    Check {
        name: "drum speed drop",
        rel: 1e-2,
        floor: 2e-5,
        get: |s| s.drum_speed_drop,
    },
    Check {
        name: "peak motor torque",
        rel: 5e-3,
        floor: 0.0,
        get: |s| s.peak_motor_torque.map(|e| e.value),
    },
    Check {
        name: "peak current",
        rel: 5e-3,
        floor: 0.1,
        get: |s| s.peak_current_amp.map(|e| e.value),
    },
    Check {
        name: "peak isd",
        rel: 5e-3,
        floor: 0.1,
        get: |s| s.peak_isd.map(|e| e.value),
    },
    Check {
        name: "separations",
        rel: 2e-2,
        floor: 2.0,
        get: |s| Some((s.separations_sp + s.separations_pr) as f64),
    },
];

/// Compares every instance's statistics; the relative tolerance `rel` overrides the checks'
/// own (and drops their floors) when given. Returns the worst |g − c|/|c| per statistic.
fn compare(gpu: &[InstanceResult], cpu: &[InstanceResult], rel: Option<&dyn Fn(usize) -> f64>) -> Vec<(String, f64)> {
    assert_eq!(gpu.len(), cpu.len());
    let mut worst: Vec<(String, f64)> = F32_CHECKS.iter().map(|c| (c.name.to_string(), 0.0)).collect();
    for (k, (g, c)) in gpu.iter().zip(cpu).enumerate() {
        assert_eq!(g.fate, c.fate, "instance {k}: fate");
        assert_eq!(g.static_force, c.static_force);
        let (Some(gs), Some(cs)) = (g.window_stats(), c.window_stats()) else {
            assert_eq!(
                g.window_stats().is_some(),
                c.window_stats().is_some(),
                "instance {k}: statistics present"
            );
            continue;
        };
        assert_eq!(gs.stall_step.is_some(), cs.stall_step.is_some(), "instance {k}: stall");
        for (check, w) in F32_CHECKS.iter().zip(&mut worst) {
            let (gv, cv) = ((check.get)(gs), (check.get)(cs));
            assert_eq!(gv.is_some(), cv.is_some(), "instance {k}: {} present", check.name);
            let (Some(gv), Some(cv)) = (gv, cv) else { continue };
            let (tol, floor) = match rel {
                Some(f) => (f(k), 0.0),
                None => (check.rel, check.floor),
            };
            let diff = (gv - cv).abs();
            assert!(
                diff <= tol * cv.abs() + floor,
                "instance {k}: {} GPU {gv} CPU {cv} (|Δ| = {diff:e}, allowed {tol:e}·|c| + {floor})",
                check.name
            );
            w.1 = w.1.max(if cv == 0.0 { diff } else { diff / cv.abs() });
        }
    }
    worst
}

#[test]
fn baseline_run_matches_the_cpu_reference_in_f32_and_f64() {
    let Some(gpu) = gpu() else { return };
    let inputs = instances();
    let how = integration(2000, 1000, Start::Loaded, 1e-3);
    let reference = cpu(&inputs, &how);
    let f32 = gpu.f32.run_chunk(&inputs, &how).unwrap().results;
    let worst = compare(&f32, &reference, None);
    eprintln!("f32 vs CPU f64, worst relative differences: {worst:?}");
    let Some(runner) = &gpu.f64 else {
        eprintln!("skipping the f64 comparison: the adapter lacks SHADER_F64");
        return;
    };
    let f64 = runner.run_chunk(&inputs, &how).unwrap().results;
    let separations = |r: &InstanceResult| r.stats.map_or(0, |s| s.separations_sp + s.separations_pr);
    assert!(separations(&reference[8]) > 0, "instance 8 separates");
    // 1e-9 where there are no form errors and no pick ripple (the last instance), else 1e-6.
    let tol = |k: usize| if k == 7 { 1e-9 } else { 1e-6 };
    let worst = compare(&f64, &reference, Some(&tol));
    eprintln!("f64 vs CPU f64, worst relative differences: {worst:?}");
}

#[test]
fn series_matches_the_cpu_reference() {
    let Some(gpu) = gpu() else { return };
    let input = &instances()[0];
    let how = integration(600, 300, Start::Loaded, 1e-3);
    let p = &how.params(input);
    let initial = initial_state(p, Start::Loaded).unwrap();
    let case = SeriesCase {
        params: p.clone(),
        initial,
        steps: 600,
        record_every: Some(100),
        window: how.window,
        max_compression: 1e-3,
        fatigue: None,
    };
    let cpu = integrate_series::<f64>(&case, &mut |_| {});
    let out = gpu.f32.run_series(&case).unwrap();
    assert_eq!(out.fate, Fate::Completed);
    assert_eq!(out.series.len(), cpu.series.len());
    let column = |s: &drumdrive::output::timeseries::TimeSeries, name: &str| s.column(name).unwrap().to_vec();
    let t = column(&cpu.series, "t_s");
    let speed = column(&cpu.series, "motor_speed_rad_s");
    let force = column(&cpu.series, "mesh_force_sp_1_n");
    let amp = column(&cpu.series, "stator_current_amp_a");
    let (g_t, g_speed) = (column(&out.series, "t_s"), column(&out.series, "motor_speed_rad_s"));
    let (g_force, g_amp) = (
        column(&out.series, "mesh_force_sp_1_n"),
        column(&out.series, "stator_current_amp_a"),
    );
    for k in 0..t.len() {
        assert_eq!(g_t[k], t[k]);
        assert!((g_speed[k] - speed[k]).abs() <= 1e-4 * speed[k], "row {k}: speed");
        assert!(
            (g_force[k] - force[k]).abs() <= 1e-2 * force[k] + 100.0,
            "row {k}: force"
        );
        assert!((g_amp[k] - amp[k]).abs() <= 5e-3 * amp[k] + 0.1, "row {k}: current");
    }
    let (g, c) = (out.stats, cpu.stats);
    assert!((g.peak_sp.unwrap().value - c.peak_sp.unwrap().value).abs() <= 1e-2 * c.peak_sp.unwrap().value + 100.0);
}

// ---------------------------------------------------------------------------------------
// (c) Bitwise invariance under chunking and steps per dispatch.

fn sixty_four_instances() -> Vec<InstanceInputs> {
    (0..64)
        .map(|i| {
            let mut d = common::baseline_design();
            let x = i as f64;
            d.planetary.k_sp *= 1.0 + 0.004 * x;
            d.load.m0 *= 1.0 + 0.003 * (x % 11.0);
            d.errors.phi = 0.1 * x;
            d.load.pulse = vec![pulse(150.0 + x, 100.0, 5.0 * (i % 3) as f64, 1.0)];
            if i % 5 == 0 {
                d.motor.model = MotorModel::Circuit;
            }
            inputs(100 + i, d)
        })
        .collect()
}

#[test]
fn results_are_bitwise_identical_for_any_chunk_and_steps_per_dispatch() {
    let Some(gpu) = gpu() else { return };
    let inputs = sixty_four_instances();
    let how = integration(400, 200, Start::Loaded, 1e-3);
    let a = gpu.f32.with_tuning(Tuning {
        chunk: Some(64),
        steps_per_dispatch: Some(100),
    });
    let b = gpu.f32.with_tuning(Tuning {
        chunk: Some(24),
        steps_per_dispatch: Some(37),
    });
    let first = a.run_chunk(&inputs, &how).unwrap().results;
    assert_eq!(
        first,
        b.run_chunk(&inputs, &how).unwrap().results,
        "chunk 64 × 100 vs chunk 24 × 37"
    );
    assert_eq!(first, a.run_chunk(&inputs, &how).unwrap().results, "repeat run");
    assert!(first.iter().all(|r| r.fate == Fate::Completed));
}

// ---------------------------------------------------------------------------------------
// (d) The step guard, (e) divergence, unsupported motors.

#[test]
fn a_dispatch_past_the_loop_budget_fails_the_step_guard() {
    let Some(gpu) = gpu() else { return };
    if !gpu.ctx.is_software() {
        eprintln!("skipping the step-guard test: only software drivers (lavapipe) cap loops");
        return;
    }
    let inputs: Vec<InstanceInputs> = instances()
        .into_iter()
        .take(2)
        .map(|mut i| {
            i.instance += 40;
            i
        })
        .collect();
    let runner = gpu.f32.with_tuning(Tuning {
        chunk: None,
        steps_per_dispatch: Some(1_000_000),
    });
    for fatigue in [None, Some(fatigue_config())] {
        let how = Integration {
            fatigue,
            ..integration(3000, 1000, Start::Loaded, 1e-3)
        };
        match runner.run_chunk(&inputs, &how) {
            Err(GpuError::StepGuard {
                instance,
                dispatch,
                completed,
                expected,
            }) => {
                assert_eq!((instance, dispatch, expected), (40, 0, 3000));
                // Lavapipe stops after 65 535 loop passes; the documented worst case per step
                // is an upper bound, so at least this many steps fit (one fewer if the probe
                // caught the cut in the last).
                let b = LoopBounds {
                    fatigue_levels: fatigue.map_or(0, |c| c.mesh.count() as u64),
                    ..baseline_bounds()
                };
                assert!(completed < expected && completed as u64 >= (65_535 - b.fixed()) / b.per_step() - 1);
                eprintln!(
                    "step guard (fatigue {}): {completed} of {expected} steps",
                    fatigue.is_some()
                );
            }
            other => panic!("expected the step guard to fail, got {other:?}"),
        }
    }
}

#[test]
fn divergence_is_reported_at_the_cpu_step() {
    let Some(gpu) = gpu() else { return };
    let runners = [Some(&gpu.f32), gpu.f64.as_ref()];
    // An absurd bound: the loaded start's compression (23 µm) diverges at state 0.
    let loaded = &instances()[..2];
    let how = integration(500, 100, Start::Loaded, 1e-9);
    for runner in runners.iter().flatten() {
        let got = runner.run_chunk(loaded, &how).unwrap().results;
        assert!(got
            .iter()
            .all(|r| r.fate == Fate::Diverged { step: 0 } && r.window_stats().is_none()));
    }
    // From the synchronous start the compressions grow from zero: a bound between the CPU's
    // largest compressions at two consecutive states is crossed at the later one (the
    // divergence rule looks at δ itself: an opening mesh, δ < 0, is not divergence).
    let input = &instances()[0];
    let sync = integration(20_000, 100, Start::Synchronous, 1e-3);
    let p = &sync.params(input);
    let mut it = Integrator::new(p, initial_state(p, Start::Synchronous).unwrap());
    let largest = |it: &Integrator<f64>| {
        let e = it.eval();
        e.sp[..p.planets]
            .iter()
            .chain(&e.pr[..p.planets])
            .map(|m| m.compression)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let mut history = vec![largest(&it)];
    while *history.last().unwrap() <= 2e-6 {
        it.step(&mut |_| {}).unwrap();
        history.push(largest(&it));
    }
    let k = history.len() - 1;
    let bound = (history[k - 1] * history[k]).sqrt();
    assert!(
        history.iter().all(|m| ((m - bound) / bound).abs() > 1e-4),
        "the bound is not clear of every state"
    );
    let how = Integration {
        max_compression: bound,
        ..sync
    };
    let expected = integrate_instance::<f64>(input, &how, None).0.fate;
    assert_eq!(expected, Fate::Diverged { step: k as i64 }, "bound {bound:e}");
    for runner in runners.iter().flatten() {
        let got = runner.run_chunk(std::slice::from_ref(input), &how).unwrap().results;
        assert_eq!(got[0].fate, expected, "{:?}", runner.precision());
    }
    eprintln!("divergence from the synchronous start at {expected:?} (bound {bound:e} m)");
}

/// Issue 10 item 1: a runaway state (a shaft far stiffer than its RK4 limit at 5 µs) ends
/// its instance as diverged on the GPU as on the CPU, with no compression bound at all.
#[test]
fn item1_a_runaway_state_diverges_on_the_gpu_as_on_the_cpu() {
    let Some(gpu) = gpu() else { return };
    let mut d = common::baseline_design();
    d.shafts.k_mpe *= 1e12;
    let input = [inputs(0, d), instances().remove(0)];
    let how = integration(2000, 100, Start::Loaded, f64::MAX);
    let cpu = cpu(&input, &how);
    assert!(matches!(cpu[0].fate, Fate::Diverged { .. }), "{:?}", cpu[0].fate);
    assert_eq!(cpu[1].fate, Fate::Completed);
    for runner in [Some(&gpu.f32), gpu.f64.as_ref()].iter().flatten() {
        let got = runner.run_chunk(&input, &how).unwrap().results;
        assert!(
            matches!(got[0].fate, Fate::Diverged { .. }),
            "{:?}: {:?}",
            runner.precision(),
            got[0].fate
        );
        assert_eq!(
            got[1].fate,
            Fate::Completed,
            "the other instance of the chunk is unharmed"
        );
    }
}

/// Issue 10 item 6: a stall ends the integration at the stall state on the GPU as on the
/// CPU; the statistics up to it are kept.
#[test]
fn item6_a_stall_stops_the_gpu_integration_at_the_cpu_step() {
    let Some(gpu) = gpu() else { return };
    let mut d = common::baseline_design();
    d.motor.model = MotorModel::Circuit;
    d.load.pulse.clear();
    d.load.m0 = 1.2 * 5239.0 * 46.2;
    let input = [inputs(0, d)];
    let how = integration(40_000, 1, Start::Synchronous, 1e-3);
    let cpu = cpu(&input, &how);
    let Fate::Stalled { step } = cpu[0].fate else {
        panic!("{:?}", cpu[0].fate)
    };
    assert_eq!(cpu[0].stall_step(), Some(step));
    for runner in [Some(&gpu.f32), gpu.f64.as_ref()].iter().flatten() {
        let got = runner.run_chunk(&input, &how).unwrap().results;
        let Fate::Stalled { step: g } = got[0].fate else {
            panic!("{:?}: {:?}", runner.precision(), got[0].fate)
        };
        assert!(
            (g - step).abs() <= 20,
            "{:?}: GPU stall at {g}, CPU at {step}",
            runner.precision()
        );
        let (gs, cs) = (got[0].window_stats().unwrap(), cpu[0].window_stats().unwrap());
        let (gm, cm) = (gs.min_motor_speed.unwrap().value, cs.min_motor_speed.unwrap().value);
        assert!((gm - cm).abs() < 1e-2 * cm, "min motor speed GPU {gm} CPU {cm}");
    }
}

#[test]
fn table_motors_are_refused() {
    let Some(gpu) = gpu() else { return };
    let mut d = common::baseline_design();
    d.motor.model = MotorModel::Table;
    d.motor.table = Some(TorqueTable {
        speed: vec![150.0, 157.0],
        torque: vec![5000.0, 0.0],
    });
    let how = integration(100, 50, Start::Synchronous, 1e-3);
    let got = gpu.f32.run_chunk(&[inputs(0, d)], &how).map(|c| c.results);
    assert_eq!(got, Err(GpuError::UnsupportedMotor("table")));
}

// ---------------------------------------------------------------------------------------
// (f) Fatigue counts on the GPU.

/// The fatigue counts of the CPU tests of `tests/fatigue_cli.rs`: 64 levels, tooth damage on
/// the elementary Miner rule (every engagement damages), shaft damage.
fn fatigue_config() -> FatigueConfig {
    let shaft = |shear| ShaftSn {
        shear,
        curve: SnCurve {
            k: 5.0,
            n_knee: 2e6,
            limit: 2e7,
            miner: MinerRule::Elementary,
        },
        ultimate: 1e9,
    };
    FatigueConfig {
        mesh: Levels::new(-1.0e4, 3.0e5, 64).unwrap(),
        sun_shaft: Levels::new(-1.0e4, 6.0e4, 64).unwrap(),
        drum_shaft: Levels::new(-1.0e4, 3.0e5, 64).unwrap(),
        tooth: Some(ToothSn {
            c_f: 2600.0,
            c_h: 1.9e6,
            bending: SnCurve {
                miner: MinerRule::Elementary,
                ..ISO6336_BENDING
            },
            contact: SnCurve {
                miner: MinerRule::Elementary,
                ..ISO6336_CONTACT
            },
        }),
        shafts: Some(ShaftsSn {
            sun: shaft(2.0e3),
            drum: shaft(4.0e2),
        }),
    }
}

/// A random walk of `n` f32 samples about 0 with steps up to `step`, and a sample far outside
/// `[-1, 1]` every 997th (xorshift, seeded).
fn walk(seed: u64, n: usize, step: f32) -> Vec<f32> {
    let mut x = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    let mut v = 0.0f32;
    (0..n)
        .map(|k| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let u = (x >> 40) as f32 / (1u64 << 24) as f32;
            v = (v + step * (2.0 * u - 1.0)).clamp(-1.0, 1.0);
            if k % 997 == 0 {
                5.0 * (2.0 * u - 1.0)
            } else {
                v
            }
        })
        .collect()
}

#[test]
fn a_stored_f32_signal_counts_identically_on_the_gpu_and_its_cpu_twin() {
    let Some(gpu) = gpu() else { return };
    let levels = Levels::new(-1.0, 1.0, 32).unwrap();
    let signals: Vec<Vec<f32>> = (0..40).map(|s| walk(s, 6000, 0.02 + 0.01 * s as f32)).collect();
    // Dispatch boundaries anywhere: 777 samples each.
    let counted = count_signals(&gpu.ctx, &levels, &signals, 777).unwrap();
    for (s, (signal, got)) in signals.iter().zip(&counted).enumerate() {
        let mut cpu = RainflowCounter::new(levels);
        let mut cpu_levels = Vec::new();
        for &x in signal {
            cpu_levels.push(levels.quantise(x).level);
            cpu.record(f64::from(x));
        }
        assert_eq!(got.sample_levels, cpu_levels, "signal {s}: levels");
        let cpu = cpu.finish();
        assert_eq!(got.cycles, cpu, "signal {s}: histogram and clamp count");
        assert!(
            cpu.clamped >= 6 && cpu.hist.total_halves() > 100,
            "signal {s} exercises the counter"
        );
    }
}

/// Spectra summed over a chunk's groups.
fn totals(config: FatigueConfig, window_s: f64, chunk: &Batch) -> SpectraTotals {
    let mut t = SpectraTotals::new(config, window_s, false);
    chunk.spectra.iter().for_each(|p| t.add_pooled(p.instances, &p.spectra));
    t
}

/// Compares the damages of every instance (relative `rel`) and every signal's total cycles
/// (relative `cycles_rel`) of a GPU chunk with the CPU reference.
fn compare_fatigue(gpu: &Batch, cpu: &[InstanceResult], how: &Integration, rel: f64, cycles_rel: f64) {
    let config = how.fatigue.unwrap();
    let window_s = (how.window.n_to - how.window.n_from) as f64 * how.dt;
    for (k, (g, c)) in gpu.results.iter().zip(cpu).enumerate() {
        let (Some(g), Some(c)) = (&g.fatigue, &c.fatigue) else {
            assert_eq!(
                g.fatigue.is_some(),
                c.fatigue.is_some(),
                "instance {k}: fatigue present"
            );
            continue;
        };
        assert_eq!(g.window_s, c.window_s);
        assert!(g.spectra.is_none(), "the chunk sums the spectra");
        let names: Vec<&String> = g.clamped.iter().map(|(n, _)| n).collect();
        assert_eq!(names, c.clamped.iter().map(|(n, _)| n).collect::<Vec<_>>());
        let (gd, cd) = (g.tooth_damage.unwrap(), c.tooth_damage.unwrap());
        for ((name, gw), (_, cw)) in gd.columns().iter().zip(cd.columns()) {
            assert!(cw.damage > 0.0, "instance {k}: {name} damages");
            let d = (gw.damage - cw.damage).abs() / cw.damage;
            assert!(
                d <= rel,
                "instance {k}: damage_{name} GPU {} CPU {} ({d:e})",
                gw.damage,
                cw.damage
            );
        }
        let (gs, cs) = (g.shaft_damage.unwrap(), c.shaft_damage.unwrap());
        for (gv, cv, name) in [(gs.sun, cs.sun, "sun"), (gs.drum, cs.drum, "drum")] {
            assert!(
                cv > 0.0 && (gv - cv).abs() <= rel * cv,
                "instance {k}: shaft {name} GPU {gv} CPU {cv}"
            );
        }
    }
    let mut cpu_totals = SpectraTotals::new(config, window_s, false);
    cpu.iter()
        .filter_map(|r| r.fatigue.as_ref())
        .for_each(|f| cpu_totals.add(f));
    let (g, c) = (totals(config, window_s, gpu).total_cycles(), cpu_totals.total_cycles());
    assert_eq!(g.keys().collect::<Vec<_>>(), c.keys().collect::<Vec<_>>());
    for (signal, cv) in &c {
        let gv = g[signal];
        assert!(
            *cv > 0.0 && (gv - cv).abs() <= cycles_rel * cv,
            "{signal}: GPU {gv} CPU {cv} cycles"
        );
    }
}

#[test]
fn fatigue_on_the_gpu_matches_the_cpu_reference_in_f32_and_f64() {
    let Some(gpu) = gpu() else { return };
    let inputs = instances();
    // Two mesh cycles (27 ms each) in the window: every gear's teeth engage.
    let mut how = integration(12000, 1000, Start::Loaded, 1e-3);
    how.fatigue = Some(fatigue_config());
    let reference = cpu(&inputs, &how);
    let f32 = gpu.f32.run_chunk(&inputs, &how).unwrap();
    // Nine instances, the seventh with three planets: three groups.
    assert_eq!(f32.spectra.iter().map(|p| p.instances).collect::<Vec<_>>(), [6, 1, 2]);
    compare_fatigue(&f32, &reference, &how, 0.25, 0.02);
    let Some(runner) = &gpu.f64 else { return };
    let f64 = runner.run_chunk(&inputs, &how).unwrap();
    compare_fatigue(&f64, &reference, &how, 1e-4, 1e-3);
}

#[test]
fn fatigue_counts_are_bitwise_identical_for_any_chunk_and_steps_per_dispatch() {
    let Some(gpu) = gpu() else { return };
    let inputs = sixty_four_instances();
    let mut how = integration(400, 200, Start::Loaded, 1e-3);
    how.fatigue = Some(fatigue_config());
    let window_s = 200.0 * DT;
    let runs: Vec<Batch> = [(64, 100), (24, 37), (64, 1)]
        .into_iter()
        .map(|(chunk, steps)| {
            let tuned = gpu.f32.with_tuning(Tuning {
                chunk: Some(chunk),
                steps_per_dispatch: Some(steps),
            });
            tuned.run_chunk(&inputs, &how).unwrap()
        })
        .collect();
    for (k, run) in runs.iter().enumerate().skip(1) {
        assert_eq!(run.results, runs[0].results, "run {k}: instances");
        assert_eq!(
            totals(fatigue_config(), window_s, run),
            totals(fatigue_config(), window_s, &runs[0]),
            "run {k}: spectra"
        );
    }
    assert!(runs[0].results.iter().all(|r| r.fatigue.is_some()));
}

#[test]
fn a_series_with_fatigue_on_the_gpu_matches_run_case() {
    let Some(gpu) = gpu() else { return };
    let mut d = common::baseline_design();
    d.load.pulse = vec![pulse(1000.0, 500.0, 0.0, 1.0)];
    let p = integration(3000, 1000, Start::Loaded, 1e-3).params(&inputs(0, d));
    let initial = initial_state(&p, Start::Loaded).unwrap();
    let config = fatigue_config();
    let window = Window::new(1000, 3000, DT);
    let case = SeriesCase {
        params: p.clone(),
        initial,
        steps: 3000,
        record_every: None,
        window,
        max_compression: 1e-3,
        fatigue: Some((config, Window::new(1, 3000, DT))),
    };
    let cpu = integrate_series::<f64>(&case, &mut |_| {}).fatigue.unwrap();
    let got = gpu.f32.run_series(&case).unwrap();
    let gpu = got.fatigue.unwrap();
    let (gs, cs) = (gpu.spectra.as_ref().unwrap(), cpu.spectra.as_ref().unwrap());
    // The same engagements of the same teeth; peaks differ by f32 rounding only.
    for g in ToothGroup::ALL {
        let count = |s: &drumdrive::fatigue::flanks::ToothSpectra| -> Vec<(String, u64)> {
            s.per_tooth(g)
                .map(|(id, cells)| (id.signal(), cells.iter().map(|c| c.halves).sum()))
                .collect()
        };
        assert_eq!(count(&gs.teeth), count(&cs.teeth), "{g:?}: engagements per tooth");
    }
    for ((s, g), (_, c)) in gs.signals.iter().zip(&cs.signals) {
        let (gh, ch) = (g.hist.total_halves() as f64, c.hist.total_halves() as f64);
        assert!((gh - ch).abs() <= 0.02 * ch, "{}: {gh} vs {ch} half cycles", s.name());
    }
    let (gd, cd) = (gpu.tooth_damage.unwrap(), cpu.tooth_damage.unwrap());
    for ((name, g), (_, c)) in gd.columns().iter().zip(cd.columns()) {
        assert!(
            (g.damage - c.damage).abs() <= 0.25 * c.damage,
            "damage_{name}: {} vs {}",
            g.damage,
            c.damage
        );
    }
}

#[test]
fn a_diverged_instance_adds_nothing_to_the_gpu_spectra() {
    let Some(gpu) = gpu() else { return };
    // Without a pulse the loaded compressions stay within 45 µm (23 µm static, more where
    // one pair carries); a pulse to three times the load from step 300 crosses that bound
    // within the window, after cycles were counted.
    let design = |pulse_amplitude: Option<f64>| {
        let mut d = common::baseline_design();
        d.load.pulse = pulse_amplitude
            .map(|a| pulse(300.0, 5000.0, 0.0, a))
            .into_iter()
            .collect();
        d
    };
    let all: Vec<InstanceInputs> = [None, Some(2.0), None, None]
        .into_iter()
        .enumerate()
        .map(|(i, a)| inputs(i as u64, design(a)))
        .collect();
    let mut how = integration(6000, 200, Start::Loaded, 45e-6);
    how.fatigue = Some(fatigue_config());
    let got = gpu.f32.run_chunk(&all, &how).unwrap();
    assert!(matches!(got.results[1].fate, Fate::Diverged { step } if step > 300));
    let fates: Vec<bool> = got.results.iter().map(|r| r.fate == Fate::Completed).collect();
    assert_eq!(fates, [true, false, true, true]);
    assert!(got.results[1].fatigue.is_none());
    let survivors: Vec<InstanceInputs> = [0, 2, 3].map(|k| all[k].clone()).to_vec();
    let alone = gpu.f32.run_chunk(&survivors, &how).unwrap();
    assert_eq!(
        got.spectra, alone.spectra,
        "the spectra of the completed instances only"
    );
    assert_eq!(got.spectra[0].instances, 3);
    for (k, r) in [0, 2, 3].into_iter().zip(&alone.results) {
        assert_eq!(&got.results[k], r, "instance {k}");
    }
}

#[test]
fn spectra_without_damage_count_the_same_cycles() {
    let Some(gpu) = gpu() else { return };
    let inputs = &sixty_four_instances()[..8];
    let mut how = integration(400, 200, Start::Loaded, 1e-3);
    let counts = FatigueConfig {
        tooth: None,
        shafts: None,
        ..fatigue_config()
    };
    how.fatigue = Some(counts);
    let counts_only = gpu.f32.run_chunk(inputs, &how).unwrap();
    how.fatigue = Some(fatigue_config());
    let damage = gpu.f32.run_chunk(inputs, &how).unwrap();
    assert_eq!(counts_only.spectra, damage.spectra);
    for (a, b) in counts_only.results.iter().zip(&damage.results) {
        let (a, b) = (a.fatigue.as_ref().unwrap(), b.fatigue.as_ref().unwrap());
        assert_eq!(a.clamped, b.clamped);
        assert!(a.tooth_damage.is_none() && a.shaft_damage.is_none());
        assert!(b.tooth_damage.is_some() && b.shaft_damage.is_some());
    }
}

/// Issue 11 item 4: seam instances whose drawn inclusions start and end inside steps, on the
/// shipped 20 µs step: the GPU splits its steps at the same corners and exits as the CPU
/// reference and takes the extremes from the same dense output, within the f32 checks.
#[test]
fn seam_instances_with_inclusions_inside_steps_match_the_cpu_reference() {
    use drumdrive::scenario::Scenario;
    use drumdrive::study::plan::StudyPlan;
    let Some(gpu) = gpu() else { return };
    // A rate of 40 inclusions per second over the 60 ms window: about 2.4 per instance.
    let text = include_str!("../scenarios/seam-inclusions.toml")
        .replace("t_to = 1.1 ", "t_to = 0.16 ")
        .replace("rate = 2.0 ", "rate = 40.0 ");
    let scenario = Scenario::from_toml_str(&text, "seam-inclusions").unwrap();
    let plan = StudyPlan::new(&scenario).unwrap();
    let how = plan.integration();
    let inputs: Vec<InstanceInputs> = (0..6).map(|i| plan.inputs(i).unwrap()).collect();
    let inside = |t: f64| ((t / how.dt) - (t / how.dt).round()).abs() > 1e-6;
    let starts_inside = inputs
        .iter()
        .flat_map(|i| &i.inclusions)
        .filter(|q| inside(q.t))
        .count();
    assert!(starts_inside >= 6, "{starts_inside} inclusions start inside steps");
    let reference = cpu(&inputs, &how);
    let f32 = gpu.f32.run_chunk(&inputs, &how).unwrap().results;
    let worst = compare(&f32, &reference, None);
    eprintln!("seam, f32 vs CPU f64, worst relative differences: {worst:?}");
    let limited = |r: &[InstanceResult]| r.iter().map(|r| r.stats.map_or(0, |s| s.limited_steps)).sum::<u64>();
    assert_eq!((limited(&reference), limited(&f32)), (0, 0));
}
