//! The cost of the fatigue counts (rainflow of every mesh force and both shaft torques, tooth
//! engagement spectra, tooth and shaft damage) as a fraction of the integration time, on the
//! CPU reference and on the WGSL backend (issue 5, item 7).
//!
//! Each backend integrates the same instances twice, without fatigue (`Integration::fatigue =
//! None`) and with it (the [`fatigue_config`] below: 64 levels per signal, tooth and shaft
//! damage), and the cost is `(t_with − t_without)/t_without`. The 256 instances are
//! `scenarios/paper-dynamic.toml`'s design with its form-error phase and sun mesh stiffness
//! varied (`benches/common`, as `benches/gpu_step.rs`), from the loaded start, 20 000 steps of 5 µs (0.1 s, 3.6
//! periods of the 36.4 Hz mesh frequency). The window is states 4 000 ..= 20 000 (0.02 s to
//! 0.1 s): statistics and rainflow count its states; engagements are tracked from state 0
//! and count when they end inside it.
//!
//! - CPU: `CpuBackend::integrate_batch` over all instances (as the study engine runs it: rayon
//!   over groups of instances in vector lanes, `backends::cpu::lanes`), and
//!   `run::integrate_instances` in the same lanes on one thread over the first
//!   [`SINGLE_THREAD`] instances;
//! - GPU: `GpuStudyRunner::run_chunk` over all instances in f32, and in f64 where the
//!   adapter has `SHADER_F64`, end to end (packing, upload, dispatches, read-backs,
//!   conversion, the host's end of the window). Shader compilation and a first small
//!   dispatch are not timed. With fatigue a dispatch takes fewer steps (the loop budget of
//!   `src/backends/gpu/budget.rs`: 138 instead of 203 for this case), so the GPU cost
//!   includes the extra dispatches; a third run without fatigue at the same steps per dispatch
//!   (`Tuning::steps_per_dispatch`, not in the smoke run) measures their share, its "with"
//!   column being that run.
//!
//! Each CPU pair of runs is repeated [`CPU_REPEATS`] times, alternating without and with, and
//! the fastest of each is kept (the machines these run on are shared); each GPU pair
//! [`GPU_REPEATS`] times.
//!
//! Every run is checked: every instance completed, the statistics are the same with and
//! without fatigue (the counts only read the states), every instance has a fatigue record
//! with fatigue and none without, and the counts found rainflow cycles and engagements.
//!
//! Run `cargo bench --bench fatigue_cost` (set `VK_ICD_FILENAMES` to pick a Vulkan driver;
//! without an adapter it times the CPU only, unless `CI` is set), or `cargo bench --bench
//! fatigue_cost -- --test` for a quick smoke run (16 instances, 6 000 steps, window from
//! state 0). Figures measured on lavapipe are in `benches/RESULTS-fatigue.md`.

mod common;

use common::{open_adapter, paper_instances};
use drumdrive::backends::cpu::lanes::default_width;
use drumdrive::backends::cpu::run::integrate_instances;
use drumdrive::backends::cpu::CpuBackend;
use drumdrive::backends::gpu::budget::LoopBounds;
use drumdrive::backends::gpu::{GpuStudyRunner, Precision, Tuning};
use drumdrive::backends::Backend;
use drumdrive::fatigue::flanks::ToothGroup;
use drumdrive::fatigue::levels::Levels;
use drumdrive::fatigue::record::{FatigueConfig, InstanceSpectra, ShaftsSn};
use drumdrive::fatigue::sn::{MinerRule, ShaftSn, SnCurve, ToothSn, ISO6336_BENDING, ISO6336_CONTACT};
use drumdrive::integration::Batch;
use drumdrive::integration::InstanceInputs;
use drumdrive::integration::{Fate, InstanceResult, Integration};
use drumdrive::model::initial::Start;
use drumdrive::stats::window::Window;
use std::time::Instant;

/// RK4 step, s.
const DT: f64 = 5e-6;

/// Instances the single-threaded CPU run takes (the first of the set).
const SINGLE_THREAD: usize = 64;

/// Timed repeats of each CPU (without, with) pair in the full run; the fastest of each is
/// kept. The CPU's cost is a small difference of two cheap runs, so it is repeated.
const CPU_REPEATS: usize = 3;

/// Timed repeats of each GPU pair in the full run (lavapipe's runs are long, its cost large).
const GPU_REPEATS: usize = 1;

/// What is counted and damaged: the `[fatigue]` section of `tests/fatigue_cli.rs` with the
/// original Miner rule. 64 levels on every signal: mesh forces and tooth peaks −1e4 … 3e5 N,
/// sun-shaft torque −1e4 … 6e4 N·m, drum-shaft torque −1e4 … 3e5 N·m; tooth stresses
/// `σF = 2600 Pa/N · F`, `σH = 1.9e6 Pa/√N · √F` on the ISO 6336 curves; shaft shear
/// 2.0e3 Pa/(N·m) (sun) and 4.0e2 Pa/(N·m) (drum) on `k = 5`, knee 2e6 cycles, endurance
/// limit 200 MPa, ultimate strength 1 GPa.
fn fatigue_config() -> FatigueConfig {
    let levels = |lo: f64, hi: f64| Levels::new(lo, hi, 64).unwrap_or_else(|e| panic!("{e}"));
    let curve = SnCurve {
        k: 5.0,
        n_knee: 2e6,
        limit: 2e8,
        miner: MinerRule::Original,
    };
    FatigueConfig {
        mesh: levels(-1.0e4, 3.0e5),
        sun_shaft: levels(-1.0e4, 6.0e4),
        drum_shaft: levels(-1.0e4, 3.0e5),
        tooth: Some(ToothSn {
            c_f: 2600.0,
            c_h: 1.9e6,
            bending: ISO6336_BENDING,
            contact: ISO6336_CONTACT,
        }),
        shafts: Some(ShaftsSn {
            sun: ShaftSn {
                shear: 2.0e3,
                curve,
                ultimate: 1e9,
            },
            drum: ShaftSn {
                shear: 4.0e2,
                curve,
                ultimate: 1e9,
            },
        }),
    }
}

/// `steps` steps of [`DT`] from the loaded start, window states `n_from ..= steps`.
fn integration(steps: i64, n_from: i64, fatigue: Option<FatigueConfig>) -> Integration {
    Integration {
        dt: DT,
        start: Start::Loaded,
        window: Window::new(n_from, steps, DT),
        max_compression: 1e-3,
        fatigue,
    }
}

/// Counts summed over the instances of a run with fatigue.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Counts {
    /// Instances whose spectra are summed.
    instances: u64,
    /// Rainflow cycles of all 2N + 2 signals (residues as half cycles).
    cycles: f64,
    /// Tooth engagements of the four groups (sun, planet sun flank, planet ring flank, ring).
    engagements: u64,
}

impl Counts {
    fn add(&mut self, instances: u64, s: &InstanceSpectra) {
        self.instances += instances;
        let halves: u64 = s.signals.iter().map(|(_, c)| c.hist.total_halves()).sum();
        self.cycles += halves as f64 / 2.0;
        for g in ToothGroup::ALL {
            self.engagements += s.teeth.pooled(g).iter().map(|c| c.halves / 2).sum::<u64>();
        }
    }
}

/// Checks a (without, with) pair of runs: every instance completed, the same statistics, a
/// fatigue record exactly where fatigue was asked for.
fn check(backend: &str, without: &[InstanceResult], with: &[InstanceResult]) {
    assert_eq!(without.len(), with.len(), "{backend}: result counts differ");
    for (k, (a, b)) in without.iter().zip(with).enumerate() {
        assert_eq!(a.fate, Fate::Completed, "{backend}: instance {k} without fatigue");
        assert_eq!(b.fate, Fate::Completed, "{backend}: instance {k} with fatigue");
        // Debug text compares NaN statistics as equal.
        assert_eq!(
            format!("{:?}", a.stats),
            format!("{:?}", b.stats),
            "{backend}: instance {k}: fatigue changed the statistics"
        );
        assert!(
            a.fatigue.is_none(),
            "{backend}: instance {k}: a fatigue record without fatigue"
        );
        assert!(b.fatigue.is_some(), "{backend}: instance {k}: no fatigue record");
    }
}

/// The counts of a CPU run with fatigue (each record carries its instance's spectra).
fn cpu_counts(with: &[InstanceResult]) -> Counts {
    let mut counts = Counts::default();
    for r in with {
        let spectra = r.fatigue.as_ref().and_then(|f| f.spectra.as_ref());
        counts.add(1, spectra.expect("a CPU fatigue record has its spectra"));
    }
    counts
}

/// The counts of a GPU chunk with fatigue (spectra summed per group on the device).
fn gpu_counts(chunk: &Batch) -> Counts {
    let mut counts = Counts::default();
    for p in &chunk.spectra {
        counts.add(p.instances, &p.spectra);
    }
    counts
}

/// Seconds `run` takes, and what it gave.
fn timed<T>(run: impl FnOnce() -> T) -> (f64, T) {
    let start = Instant::now();
    let out = run();
    (start.elapsed().as_secs_f64(), out)
}

/// Times `run(false)` (without fatigue) and `run(true)` (with), `repeats` times alternating;
/// the fastest of each, s, and the last results of each.
fn pair<T>(repeats: usize, mut run: impl FnMut(bool) -> T) -> (f64, f64, T, T) {
    let (mut best_without, mut best_with) = (f64::INFINITY, f64::INFINITY);
    let mut last = None;
    for _ in 0..repeats {
        let (t_without, without) = timed(|| run(false));
        let (t_with, with) = timed(|| run(true));
        best_without = best_without.min(t_without);
        best_with = best_with.min(t_with);
        last = Some((without, with));
    }
    let (without, with) = last.expect("at least one repeat");
    (best_without, best_with, without, with)
}

/// One table row: times (s), cost, instance-steps/s without and with, counts per instance
/// (`None`: a second run without fatigue, no counts).
fn row(backend: &str, instances: usize, steps: i64, t_without: f64, t_with: f64, counts: Option<Counts>) {
    let work = instances as f64 * steps as f64;
    let per_instance = match counts {
        Some(c) => format!(
            "{:.1} | {:.1}",
            c.cycles / c.instances as f64,
            c.engagements as f64 / c.instances as f64
        ),
        None => "— | —".to_string(),
    };
    println!(
        "| {backend} | {instances} | {t_without:.3} | {t_with:.3} | {:+.3} | {:.0} | {:.0} | {per_instance} |",
        (t_with - t_without) / t_without,
        work / t_without,
        work / t_with,
    );
}

/// Checks that the counts cover `instances` instances and found cycles and engagements.
fn check_counts(backend: &str, instances: usize, counts: Counts) {
    assert_eq!(
        counts.instances, instances as u64,
        "{backend}: spectra of every instance"
    );
    assert!(counts.cycles > 0.0, "{backend}: no rainflow cycles");
    assert!(counts.engagements > 0, "{backend}: no tooth engagements");
}

fn main() {
    let smoke = std::env::args().any(|a| a == "--test");
    // Smoke: 6 000 steps (0.03 s, 1.1 mesh periods, so that a pair leaves every mesh) with
    // the window from state 0; 16 instances, one repeat of each pair.
    let (count, steps, n_from, cpu_repeats, gpu_repeats): (usize, i64, i64, usize, usize) = if smoke {
        (16, 6000, 0, 1, 1)
    } else {
        (256, 20_000, 4000, CPU_REPEATS, GPU_REPEATS)
    };
    let config = fatigue_config();
    let how = |fatigue: bool| integration(steps, n_from, fatigue.then_some(config));
    let inputs = paper_instances(count);

    // Steps per GPU dispatch of this case (N = 4, P_E = P_I = 2, one pulse on the grid, H = 2).
    let bounds = |fatigue_levels: u64| LoopBounds {
        planets: 4,
        pairs_sp: 2,
        pairs_pr: 2,
        pulses: 1,
        hardness: 2,
        corners: 0,
        fatigue_levels,
    };
    let ctx = match open_adapter() {
        Some(ctx) => Some(ctx),
        None if std::env::var_os("CI").is_some() => panic!("fatigue_cost: no GPU adapter (CI is set)"),
        None => {
            println!("fatigue_cost: no GPU adapter; timing the CPU only");
            None
        }
    };
    if let Some(ctx) = &ctx {
        let info = ctx.adapter_info();
        println!(
            "fatigue_cost: GPU {} ({:?}, {:?}, {} {}); steps per dispatch {} without fatigue, {} with",
            info.name,
            info.backend,
            info.device_type,
            info.driver,
            info.driver_info,
            bounds(0).steps_per_dispatch(),
            bounds(config.mesh.count() as u64).steps_per_dispatch(),
        );
    }
    println!(
        "fatigue_cost: CPU reference on {} threads; {count} instances × {steps} steps of {DT} s, \
         window states {n_from} ..= {steps}, {} levels per signal; fastest of {cpu_repeats} (CPU), {gpu_repeats} (GPU)",
        rayon::current_num_threads(),
        config.mesh.count(),
    );
    println!(
        "| backend | instances | without fatigue, s | with fatigue, s | cost | instance-steps/s \
         without | with | rainflow cycles per instance | engagements per instance |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");

    // CPU, the backend's batch (rayon over groups in lanes) over all instances.
    let cpu_run = |inputs: &[InstanceInputs], fatigue: bool| -> Vec<InstanceResult> {
        CpuBackend.integrate_batch(inputs, &how(fatigue)).unwrap().results
    };
    let (t0, t1, without, with) = pair(cpu_repeats, |f| cpu_run(&inputs, f));
    check("CPU", &without, &with);
    let cpu = cpu_counts(&with);
    check_counts("CPU", count, cpu);
    row("CPU f64 (rayon, lanes)", count, steps, t0, t1, Some(cpu));

    // CPU, one thread over the first instances, in the backend's lanes.
    let few = &inputs[..SINGLE_THREAD.min(count)];
    let (t0, t1, without, with) = pair(cpu_repeats, |fatigue| {
        integrate_instances(few, &how(fatigue), default_width())
    });
    check("CPU 1 thread", &without, &with);
    row(
        "CPU f64 (1 thread, lanes)",
        few.len(),
        steps,
        t0,
        t1,
        Some(cpu_counts(&with)),
    );

    let Some(ctx) = &ctx else { return };
    let mut runners = vec![(
        "GPU f32",
        GpuStudyRunner::new(ctx, Precision::F32, Tuning::default()).unwrap(),
    )];
    if ctx.supports_f64() {
        runners.push((
            "GPU f64",
            GpuStudyRunner::new(ctx, Precision::F64, Tuning::default()).unwrap(),
        ));
    } else {
        println!("fatigue_cost: the adapter lacks SHADER_F64; f64 skipped");
    }
    for (name, runner) in &runners {
        // Untimed warm-up: one instance, a few dispatches, with fatigue.
        let warm = integration(400, 0, Some(config));
        runner.run_chunk(&inputs[..1], &warm).unwrap_or_else(|e| panic!("{e}"));
        let (t0, t1, without, with) = pair(gpu_repeats, |fatigue| {
            runner
                .run_chunk(&inputs, &how(fatigue))
                .unwrap_or_else(|e| panic!("{e}"))
        });
        check(name, &without.results, &with.results);
        assert!(without.spectra.is_empty(), "{name}: spectra without fatigue");
        let gpu = gpu_counts(&with);
        check_counts(name, count, gpu);
        row(name, count, steps, t0, t1, Some(gpu));
        // The share of the dispatches: without fatigue at the steps per dispatch fatigue
        // allows (the results are bitwise those of the default dispatches). Not in the smoke
        // run: it would add about a second there and say little.
        if smoke {
            continue;
        }
        let short = bounds(config.mesh.count() as u64).steps_per_dispatch();
        let tuned = runner.with_tuning(Tuning {
            chunk: None,
            steps_per_dispatch: Some(short),
        });
        let (t_short, shorter) = timed(|| tuned.run_chunk(&inputs, &how(false)).unwrap_or_else(|e| panic!("{e}")));
        assert_eq!(
            format!("{:?}", shorter.results),
            format!("{:?}", without.results),
            "{name}: results depend on the steps per dispatch"
        );
        row(
            &format!("{name}, no fatigue, {short} steps/dispatch"),
            count,
            steps,
            t0,
            t_short,
            None,
        );
    }
}
