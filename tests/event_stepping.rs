//! Issue 11: a step split at every discontinuity keeps RK4's fourth order on cases that cross
//! each kind of discontinuity (MODEL.md §10), the dense output finds a crest between grid
//! points, the exit bound is counted, and the located exit times are tight.

mod common;

use drumdrive::backends::cpu::crest::refine_bracket;
use drumdrive::backends::cpu::step::MAX_EVENT_SPLITS;
use drumdrive::backends::cpu::Integrator;
use drumdrive::model::design::{Design, MotorModel, PulseDesign, StiffnessModel, TorqueTable};
use drumdrive::model::initial::{initial_state, Start};
use drumdrive::model::mesh::{side, MeshBranch};
use drumdrive::model::motor::Circuit;
use drumdrive::model::state::{Layout, MAX_DIM};

/// What a case crossed while it ran: pieces that began off the grid (an exit or a pulse
/// corner), states with a pair in the zone out of contact, states on the speed floor, the
/// table intervals visited, steps at the exit bound.
#[derive(Debug, Default)]
struct Crossed {
    off_grid_pieces: u64,
    separated_states: u64,
    floor_states: u64,
    first_floor_step: Option<u64>,
    table_intervals: std::collections::BTreeSet<u32>,
    back_contact_states: u64,
    limited_steps: u64,
}

/// The states of design `d` from `start` at step `dt` every millisecond up to `t_end` (the
/// components past the phase), with what the run crossed.
fn trajectory(d: &Design, start: Start, dt: f64, t_end: f64) -> (Vec<Vec<f64>>, Crossed) {
    let p = common::params(d, dt);
    let mut it = Integrator::new(&p, initial_state(&p, start).unwrap());
    let mut crossed = Crossed::default();
    let every = (1e-3 / dt).round() as u64;
    let dim = Layout { planets: p.planets }.dim();
    let mut states = Vec::new();
    for k in 1..=(t_end / dt).round() as u64 {
        it.step(&mut |piece| crossed.off_grid_pieces += (piece.c0 > 0.0) as u64)
            .unwrap();
        let e = it.eval();
        let meshes = e.sp[..p.planets].iter().chain(&e.pr[..p.planets]);
        crossed.separated_states += meshes.clone().any(|m| m.in_zone & !m.contact != 0) as u64;
        crossed.floor_states += e.branches.floor as u64;
        if e.branches.floor && crossed.first_floor_step.is_none() {
            crossed.first_floor_step = Some(k);
        }
        crossed.table_intervals.insert(e.branches.table);
        let back = |b: &MeshBranch<f64>| b.sides[..].contains(&side::BACK);
        let branches = e.branches.sp[..p.planets].iter().chain(&e.branches.pr[..p.planets]);
        crossed.back_contact_states += branches.clone().any(back) as u64;
        if k % every == 0 {
            states.push(it.state().y[1..dim].to_vec());
        }
    }
    crossed.limited_steps = it.limited_steps();
    (states, crossed)
}

/// The observed orders between dt = 5, 2.5 and 1.25 µs over `t_end`: the error of each is the
/// largest deviation over the millisecond states and components (each scaled by its largest
/// magnitude) from a reference at 0.3125 µs; the orders are log2 of the ratios of successive
/// errors. Also what the reference run crossed.
fn orders(d: &Design, start: Start, t_end: f64) -> ([f64; 2], Crossed) {
    let (reference, crossed) = trajectory(d, start, 0.3125e-6, t_end);
    let dim = reference[0].len();
    let scale: Vec<f64> = (0..dim)
        .map(|i| reference.iter().map(|y| y[i].abs()).fold(f64::MIN_POSITIVE, f64::max))
        .collect();
    let errors: Vec<f64> = [5e-6, 2.5e-6, 1.25e-6]
        .iter()
        .map(|&dt| {
            let (run, _) = trajectory(d, start, dt, t_end);
            run.iter()
                .zip(&reference)
                .flat_map(|(a, b)| (0..dim).map(|i| (a[i] - b[i]).abs() / scale[i]).collect::<Vec<_>>())
                .fold(0.0, f64::max)
        })
        .collect();
    eprintln!(
        "errors at 5, 2.5, 1.25 µs: {:.3e} {:.3e} {:.3e}",
        errors[0], errors[1], errors[2]
    );
    (
        [(errors[0] / errors[1]).log2(), (errors[1] / errors[2]).log2()],
        crossed,
    )
}

/// Asserts that both observed orders are at least `min`.
fn assert_order(name: &str, orders: &[f64; 2], min: f64) {
    eprintln!("{name}: orders {orders:.3?}");
    assert!(
        orders[0] >= min && orders[1] >= min,
        "{name}: orders {orders:?}, below {min}"
    );
}

#[test]
fn the_synchronous_start_converges_at_fourth_order_across_zone_entries_and_exits() {
    // The paper's start: the fluctuating stiffness jumps as pairs enter and leave the zone.
    let (o, crossed) = orders(&common::baseline_design(), Start::Synchronous, 0.04);
    assert!(crossed.off_grid_pieces >= 3, "{crossed:?}");
    assert_order("synchronous start", &o, 3.8);
}

#[test]
fn the_loaded_start_converges_at_fourth_order() {
    let (o, crossed) = orders(&common::baseline_design(), Start::Loaded, 0.04);
    // The four planets are in phase (zs + zr = 84 is a multiple of 4): their meshes enter
    // and leave together, one exit time for the four.
    assert!(crossed.off_grid_pieces >= 3, "{crossed:?}");
    assert_order("loaded start", &o, 3.8);
}

#[test]
fn tip_relief_corners_keep_the_order() {
    let mut d = common::baseline_design();
    d.planetary.tip_relief = 0.15;
    let (o, crossed) = orders(&d, Start::Loaded, 0.04);
    assert!(crossed.off_grid_pieces >= 8, "{crossed:?}");
    assert_order("tip relief", &o, 3.8);
}

#[test]
fn contact_loss_and_back_contact_keep_the_order() {
    // Form errors of 40 µm against a static compression of 23 µm: the pairs lose contact in
    // every engagement, and with a 5 µm backlash their back flanks touch.
    let mut d = common::baseline_design();
    d.errors.f_fa = 40e-6;
    d.planetary.backlash = Some(5e-6);
    let (o, crossed) = orders(&d, Start::Loaded, 0.04);
    assert!(
        crossed.separated_states > 0 && crossed.back_contact_states > 0,
        "{crossed:?}"
    );
    assert_order("contact loss", &o, 3.8);
}

#[test]
fn pulse_corners_inside_steps_keep_the_order() {
    // A trapezoid whose four corners fall inside steps at every dt of the sequence.
    let mut d = common::baseline_design();
    d.load.pulse = vec![PulseDesign {
        t: 0.0103371,
        w: 0.0117013,
        a: 1.5,
        tau: 0.0021719,
    }];
    let (o, crossed) = orders(&d, Start::Loaded, 0.04);
    assert!(crossed.off_grid_pieces > 4, "{crossed:?}");
    assert_order("pulse corners", &o, 3.8);
}

/// The end of the speed-floor case: 2 ms after the floor engages, before the reversed drum
/// runs away under a load that no longer depends on its speed.
const T_FLOOR: f64 = 0.024;

#[test]
fn the_speed_floor_keeps_the_order() {
    // β = 1 and a load rising to 4× its base over 20 ms stall the drive: the drum slows, its
    // load rises with it, and the speed factor's floor 0.05·ωd0 engages at about 22 ms. The
    // circuit motor keeps the motor smooth.
    let mut d = common::baseline_design();
    d.motor.model = MotorModel::Circuit;
    d.load.beta = 1.0;
    d.load.pulse = vec![PulseDesign {
        t: 0.002,
        w: 0.4,
        a: 3.0,
        tau: 0.02,
    }];
    let (o, crossed) = orders(&d, Start::Loaded, T_FLOOR);
    assert!(crossed.floor_states > 0, "{crossed:?}");
    assert_order("speed floor", &o, 3.8);
}

#[test]
fn table_breakpoints_keep_the_order() {
    // The circuit's characteristic sampled every 0.25 rad/s near synchronous speed: the
    // synchronous start swings the motor through several breakpoints.
    let mut d = common::baseline_design();
    let circuit = Circuit::new(&d.motor);
    let speed: Vec<f64> = (0..=124).map(|i| 127.0 + 0.25 * i as f64).collect();
    let torque = speed.iter().map(|&w| circuit.torque(circuit.slip(w))).collect();
    d.motor.model = MotorModel::Table;
    d.motor.table = Some(TorqueTable { speed, torque });
    let (o, crossed) = orders(&d, Start::Synchronous, 0.04);
    assert!(crossed.table_intervals.len() > 5, "{crossed:?}");
    assert_order("table breakpoints", &o, 3.8);
}

#[test]
fn a_mean_stiffness_mesh_is_stepped_the_same_way() {
    let mut d = common::baseline_design();
    d.planetary.stiffness = StiffnessModel::Mean;
    let (o, _) = orders(&d, Start::Synchronous, 0.04);
    assert_order("mean stiffness", &o, 3.8);
}

#[test]
fn a_step_with_more_exits_than_the_bound_is_counted() {
    // A torque table with breakpoints 0.1 mrad/s apart: in the synchronous start the motor
    // slows by about 2 mrad/s per 50 µs step, some twenty breakpoints in a step.
    let mut d = common::baseline_design();
    let circuit = Circuit::new(&d.motor);
    let speed: Vec<f64> = (0..=22_000).map(|i| 155.0 + 1e-4 * i as f64).collect();
    let torque = speed.iter().map(|&w| circuit.torque(circuit.slip(w))).collect();
    d.motor.model = MotorModel::Table;
    d.motor.table = Some(TorqueTable { speed, torque });
    let (dt, t_end) = (50e-6, 0.02);
    let (_, crossed) = trajectory(&d, Start::Synchronous, dt, t_end);
    assert!(crossed.limited_steps > 0, "{crossed:?}");
    // No step takes more than MAX_EVENT_SPLITS exits.
    let steps = (t_end / dt).round() as u64;
    assert!(
        crossed.off_grid_pieces <= MAX_EVENT_SPLITS as u64 * steps,
        "{crossed:?}"
    );
}

#[test]
fn the_dense_output_finds_a_linear_oscillators_crest_between_grid_points() {
    // x(t) = A·cos(ωt + φ) at 4.8 kHz (the baseline's top mode) sampled every 20 µs, its crest
    // between two grid points: the grid misses it by 1 − cos(ω·Δt) with Δt the distance to the
    // nearest grid point, the dense output (cubic Hermite pieces from the exact states and
    // derivatives, refined at the parabola's vertex) finds it within the interpolant's error.
    let (a, omega, dt) = (2.0, std::f64::consts::TAU * 4800.0, 20e-6);
    let phase = -omega * 7.37 * dt; // crest at t = 7.37 steps
    let x = |t: f64| a * (omega * t + phase).cos();
    let v = |t: f64| -a * omega * (omega * t + phase).sin();
    let grid: Vec<f64> = (0..16).map(|n| x(n as f64 * dt)).collect();
    let k = (1..15)
        .find(|&n| grid[n] >= grid[n - 1] && grid[n] >= grid[n + 1])
        .unwrap();
    assert_eq!(k, 7);
    let grid_miss = (a - grid[k]) / a;
    assert!(grid_miss > 0.02, "grid misses the crest by {grid_miss}");
    let state = |t: f64| {
        let mut s = [0.0; MAX_DIM];
        s[0] = x(t);
        s
    };
    let deriv = |t: f64| {
        let mut s = [0.0; MAX_DIM];
        s[0] = v(t);
        s
    };
    let at = |t_steps: f64| {
        let n = t_steps.floor();
        let (t0, t1) = (n * dt, (n + 1.0) * dt);
        let y = drumdrive::model::dense::hermite(&state(t0), &deriv(t0), &state(t1), &deriv(t1), dt, t_steps - n, 1);
        Some(y[0])
    };
    let found = refine_bracket(
        [
            ((k - 1) as f64, grid[k - 1]),
            (k as f64, grid[k]),
            ((k + 1) as f64, grid[k + 1]),
        ],
        1.0,
        &mut |t| at(t),
    );
    let miss = (a - found) / a;
    eprintln!("grid misses the crest by {grid_miss:.3e}, the dense output by {miss:.3e}");
    // The interpolant's own error, about (ω·dt)⁴/384 = 3.4e-4 here.
    assert!(
        miss.abs() < 4e-4 && miss.abs() < grid_miss / 50.0,
        "dense output misses the crest by {miss}"
    );
    // A minimum the same way.
    let found_min = refine_bracket(
        [
            ((k - 1) as f64, -grid[k - 1]),
            (k as f64, -grid[k]),
            ((k + 1) as f64, -grid[k + 1]),
        ],
        -1.0,
        &mut |t| at(t).map(|v| -v),
    );
    assert_eq!(found_min, -found);
}
