//! Single-thread throughput of the CPU reference: instance-steps per second of one
//! [`Integrator`] on `scenarios/paper-dynamic.toml` (the d-q motor with the fluctuating
//! per-pair mesh stiffness, N = 4 planets, dt = 20 µs), in f64 and in f32. Criterion's
//! elements/s is instance-steps/s; flop/s = steps/s × [`FLOPS_PER_STEP`].
//!
//! Run `cargo bench --bench cpu_step` (release, about half a minute), or
//! `cargo bench --bench cpu_step -- --test` to run each benchmark once (the CI smoke test).
//!
//! # Flops per step, counted by hand from the code
//!
//! Convention: add, sub, mul = 1; fma = 2; div, sqrt, sin, cos = 1 (`sin_cos` = 2). Not
//! counted: negation (a sign flip), compares, `max`/`min`, `floor`, conversions between
//! integers and floats, integer arithmetic (tooth indices), loads, stores and copies. Every
//! operation is counted as the source writes it, even where LLVM may merge or hoist it.
//!
//! The baseline case: d-q motor, fluctuating stiffness, no backlash, no tip relief, β = 0, no
//! pick ripple, one load pulse, N = 4, εE = 1.56, εI = 1.95, state dimension
//! `2 + 2·(4 + N) + 4 = 22` (30 is `MAX_DIM`, the N = 8 layout; the loops run over 22).
//!
//! One right-hand-side evaluation (`model::rhs::evaluate`):
//!
//! | part | flops |
//! |---|---|
//! | shafts: `Ts` 7 (2 div), `Tc` 3 | 10 |
//! | motor: `ωm` 2, slip 2 (1 div); d-q `derivatives`: `is` 6, `ir` 6, `ωe − p·ωm` 2, the four `dψ` 4 + 3 + 3 + 3, `Mm` 5 (32); `stator_currents` again for the outputs 6 | 42 |
//! | mesh inputs, per planet: `δ`, `δ̇` and the small mesh position `u` of each of its two meshes, 3 each | 18 × N = 72 |
//! | one pair in the zone and in contact: `ξ` 2, `2πξ` 1, `sin_cos` 2, pair error `e1 + e2` 4 + 4 + 1, `kp(ξ)` 6, `δj` 1, `cp = kp·cm/k̄` 1, `kp·δj + cp·δ̇` 3, `F += Fj` 1 | 26 |
//! | one pair past the zone (`ξ ≥ 1`): `ξ` 2, then the loop stops | 2 |
//! | one mesh: `frac(u)` 1, pair 0 always in the zone (26), pair 1 in it a fraction ε − 1 of the mesh cycle (26) and past it 2 − ε (2): `1 + 26 + 26(ε − 1) + 2(2 − ε) = 5 + 24ε` | sun 42.44, ring 51.80 |
//! | meshes: N × (42.44 + 51.80); on average ε pairs per mesh in the zone, 1.56 and 1.95 (range 29 … 53 per mesh) | 376.96 |
//! | planet sums: `ΣFE`, `ΣFI` 2, planet torque `rbp·(FI − FE)` 2, per planet | 4 × N = 16 |
//! | drum load: pulse value 4, `Σ` 1, `1 + Σ` 1, `M0·h` 1 (these 7 in f64), `base·factor + ripple` 2 | 9 |
//! | accelerations: `αc` 4, `αm` 3, `αs` 3, `αr` 6, `αd` 2, `Φ̇` 1, `q̈m` 2, `q̈s` 2, `q̈d` 1, `q̈pn` 3 × N | 36 |
//! | `ωd` for the outputs | 1 |
//! | **one evaluation** (13 div, on average 14.04 `sin_cos`) | **562.96** |
//!
//! One RK4 step (`Integrator::step`: `rk4_step` evaluates stages 2–4, then the end state is
//! evaluated once, which is stage 1 of the next step): 4 evaluations 2251.84; `dt/2` and `dt/6`
//! 2; three stage `axpy`s `y + h·k` 3 × 2 × 22 = 132; the final combination
//! `dt/6·(k1 + 2(k2 + k3) + k4)` 5 × 22 = 110 and `y + increment` 21 (the phase is advanced
//! in fixed point instead: 1 mul, 1 div, 2); total 267 outside the evaluations.
//!
//! **Per step: 4 × 562.96 + 267 = 2518.84 ≈ 2519 flops** (bounds 1939 … 2707, all eight meshes
//! with one or all with two pairs in the zone).

use criterion::measurement::WallTime;
use criterion::{criterion_group, criterion_main, BenchmarkGroup, Criterion, Throughput};
use drumdrive::backends::cpu::Integrator;
use drumdrive::model::initial::initial_state;
use drumdrive::model::motor::MotorLaw;
use drumdrive::model::params::Params;
use drumdrive::model::real::Real;
use drumdrive::model::state::{Layout, State};
use drumdrive::scenario::Scenario;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

/// Steps integrated per benchmark iteration, from the scenario's start (t = 0 … 0.4 s at the
/// shipped 20 µs, about 15 mesh cycles).
const STEPS: u64 = 20_000;

/// Planets of the counted case.
const PLANETS: usize = 4;
/// Contact ratios of the counted case.
const EPS_SP: f64 = 1.56;
const EPS_PR: f64 = 1.95;
/// State dimension `2 + 2·(4 + N) + 4`.
const DIM: f64 = (2 + 2 * (4 + PLANETS) + 4) as f64;

/// Flops of one mesh with contact ratio `eps` (1 < ε ≤ 2), on average over the mesh cycle.
const fn mesh_flops(eps: f64) -> f64 {
    5.0 + 24.0 * eps
}

/// Flops of one right-hand-side evaluation (table in the file's documentation).
const FLOPS_PER_EVAL: f64 =
    10.0 + 42.0 + PLANETS as f64 * (18.0 + mesh_flops(EPS_SP) + mesh_flops(EPS_PR) + 4.0) + 9.0 + 36.0 + 1.0;

/// Flops of one RK4 step: four evaluations, the two step fractions, three stage axpys, the
/// final combination, and the fixed-point phase advance.
const FLOPS_PER_STEP: f64 = 4.0 * FLOPS_PER_EVAL + 2.0 + 3.0 * 2.0 * DIM + 5.0 * DIM + (DIM - 1.0) + 2.0;

/// Benchmarks `STEPS` steps of one instance in precision `T`, from `initial`; every iteration
/// starts afresh from the same state, so all iterations do the same work (the one extra
/// evaluation of `Integrator::new` per 20 000 steps is negligible).
fn bench_precision<T: Real>(
    group: &mut BenchmarkGroup<'_, WallTime>,
    name: &str,
    params: &Params<f64>,
    initial: &State<f64>,
) {
    let p: Params<T> = params.cast();
    let s0: State<T> = initial.cast();
    group.bench_function(name, |b| {
        b.iter(|| {
            let mut it = Integrator::new(&p, black_box(s0));
            for _ in 0..STEPS {
                it.step(&mut |_| {}).expect("the baseline integrates");
            }
            *it.state()
        })
    });
}

/// Instance-steps per second of the CPU reference on the paper's dynamic case, f64 and f32.
fn cpu_step(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper-dynamic.toml");
    let scenario = Scenario::from_path(&path).unwrap_or_else(|e| panic!("{e}"));
    let params = scenario.params();
    let initial = initial_state(&params, scenario.run().start).expect("the baseline has a start");
    // The hand count assumes exactly this case.
    assert_eq!(params.planets, PLANETS);
    assert_eq!((params.sp.eps, params.pr.eps), (EPS_SP, EPS_PR));
    let layout = Layout { planets: PLANETS };
    assert_eq!(layout.dim() as f64, DIM);
    assert!(matches!(params.motor.law, MotorLaw::Dq(_)));
    for law in [&params.sp, &params.pr] {
        assert!(!law.mean_variant && law.backlash.is_none() && law.relief == 0.0);
    }
    assert!(params.load_law.beta == 0.0 && params.load_law.pick == 0.0);
    assert_eq!(params.load.pulses.len(), 1);
    println!(
        "cpu_step: {FLOPS_PER_EVAL:.2} flops per RHS evaluation, {FLOPS_PER_STEP:.2} flops per \
         RK4 step (hand count, see benches/cpu_step.rs); flop/s = elements/s × {FLOPS_PER_STEP:.2}"
    );

    let mut group = c.benchmark_group("cpu_step/paper-dynamic");
    group.throughput(Throughput::Elements(STEPS));
    bench_precision::<f64>(&mut group, "f64", &params, &initial);
    bench_precision::<f32>(&mut group, "f32", &params, &initial);
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .without_plots()
        .sample_size(20)
        .warm_up_time(Duration::from_secs(2))
        .measurement_time(Duration::from_secs(8));
    targets = cpu_step
}
criterion_main!(benches);
