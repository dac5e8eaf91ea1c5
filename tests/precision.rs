//! Precision (MODEL.md §6, §9): the f32 and f64 forms of the paper-dynamic case agree over a
//! 10 s run, and a naive f32 integration of absolute angles does not — which is what the
//! deviation formulation is for.

mod common;

use drumdrive::backends::cpu::run::integrate_series;
use drumdrive::integration::SeriesCase;
use drumdrive::model::design::Design;
use drumdrive::model::initial::synchronous;
use drumdrive::model::load::StageTime;
use drumdrive::model::mesh::{evaluate as mesh, MeshPosition};
use drumdrive::model::motor::MotorLaw;
use drumdrive::model::params::Params;
use drumdrive::model::state::Layout;

/// The paper-dynamic case (pulse at 1.0–1.1 s) run for 10 s: the peak is sought over
/// 1.0–10 s, where the absolute angles of a naive formulation have grown tenfold.
fn ten_seconds() -> (Params<f64>, u64) {
    let d: Design = common::baseline_design();
    let p = common::params(&d, 5e-6);
    (p, 2_000_000)
}

/// Steady sun–planet force before the pulse, motor speed drop, peak sun–planet force.
#[derive(Debug, Clone, Copy)]
struct Figures {
    mean_force: f64,
    drop: f64,
    peak: f64,
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn deviation_form<T: drumdrive::model::real::Real>(p: &Params<f64>, steps: u64) -> Figures {
    let case = SeriesCase {
        params: p.clone(),
        initial: synchronous(p),
        steps,
        record_every: Some(steps),
        max_compression: 1e-3,
        fatigue: None,
        window: SeriesCase::default_window(p, steps),
    };
    let s = integrate_series::<T>(&case, &mut |_| {}).stats;
    Figures {
        mean_force: s.steady.unwrap().sp_force,
        drop: s.motor_speed_drop.unwrap(),
        peak: s.peak_sp.unwrap().value,
    }
}

/// RK4 in f32 on absolute angles Θ and speeds Θ̇ of motor, sun, ring, carrier, drum and
/// planets: the straightforward formulation whose angle differences lose the mesh force.
fn naive_absolute_f32(p64: &Params<f64>, steps: u64) -> Figures {
    let p: Params<f32> = p64.cast();
    let m = &p.mech;
    let MotorLaw::Dq(law) = &p.motor.law else {
        panic!("d-q case")
    };
    let np = p.planets;
    let nb = 5 + np; // bodies: motor, sun, ring, carrier, drum, planets
    let dim = 2 * nb + 4;
    let s0 = synchronous(p64);
    let lay = Layout { planets: np };
    let mut y = vec![0f32; dim];
    let wc = s0.y[1] as f32;
    let ks = [m.km, m.ks, 0.0, 1.0, 1.0];
    for b in 0..5 {
        y[nb + b] = ks[b] * wc;
    }
    for n in 0..np {
        y[nb + 5 + n] = m.kp * wc;
    }
    for k in 0..4 {
        y[2 * nb + k] = s0.y[lay.flux(k)] as f32;
    }
    let rhs = |y: &[f32], time: StageTime| -> (Vec<f32>, f32, f32) {
        let (th, w) = (&y[..nb], &y[nb..2 * nb]);
        let psi = [y[2 * nb], y[2 * nb + 1], y[2 * nb + 2], y[2 * nb + 3]];
        let (dpsi, mm) = law.derivatives(&psi, w[0]);
        let ts = m.k_mpe * (th[0] / m.i_mp - th[1]) + m.c_mpe * (w[0] / m.i_mp - w[1]);
        let tc = m.k_pd * (th[3] - th[4]) + m.c_pd * (w[3] - w[4]);
        let md = (p.load.m0 * p.load.hardness(time)) as f32;
        let two_pi = std::f32::consts::TAU;
        let (mut se, mut si, mut fe0) = (0f32, 0f32, 0f32);
        let mut acc = vec![0f32; dim];
        for n in 0..np {
            let (rs, rp) = (th[1] - th[3], th[5 + n] - th[3]);
            let (ws, wp) = (w[1] - w[3], w[5 + n] - w[3]);
            let pe = MeshPosition {
                phi_int: 0,
                small: 16.0 * rs / two_pi,
                offset1: 0,
                offset2: 0,
            };
            let fe = mesh(
                &p.sp,
                &pe,
                &p.teeth.sun,
                &p.teeth.planet_sun[n],
                m.rbs * rs + m.rbp * rp,
                m.rbs * ws + m.rbp * wp,
            );
            let rr = th[2] - th[3];
            let pi = MeshPosition {
                phi_int: 0,
                small: -26.0 * rp / two_pi,
                offset1: 13,
                offset2: 0,
            };
            let fi = mesh(
                &p.pr,
                &pi,
                &p.teeth.planet_ring[n],
                &p.teeth.ring,
                m.rbr * rr - m.rbp * rp,
                m.rbr * (w[2] - w[3]) - m.rbp * wp,
            );
            se += fe.force;
            si += fi.force;
            if n == 0 {
                fe0 = fe.force;
            }
            acc[nb + 5 + n] = m.rbp * (fi.force - fe.force) / m.j_p;
        }
        acc[nb] = (mm - ts / m.i_mp) / m.j_mpe;
        acc[nb + 1] = (ts - m.rbs * se) / m.j_s;
        acc[nb + 2] = (-m.rbr * si - m.k_ring * th[2] - m.c_ring * w[2]) / m.j_r;
        acc[nb + 3] = (m.rc_cos * (se + si) - tc) / m.j_carrier;
        acc[nb + 4] = (tc - md) / m.j_d;
        acc[..nb].copy_from_slice(&w[..nb]);
        acc[2 * nb..].copy_from_slice(&dpsi);
        (acc, fe0, w[0])
    };
    let dt = p.dt as f32;
    let window = SeriesCase::default_window(p64, steps);
    let (mut sum, mut count, mut min_speed, mut peak) = (0f64, 0u64, f64::INFINITY, 0f64);
    let mut sum_speed = 0f64;
    for n in 0..steps as i64 {
        let add = |k: &[f32], h: f32| y.iter().zip(k).map(|(a, b)| a + h * b).collect::<Vec<f32>>();
        let (k1, _, _) = rhs(&y, StageTime::new(n, 0.0, 0.5));
        let (k2, _, _) = rhs(&add(&k1, dt / 2.0), StageTime::new(n, 0.5, 0.5));
        let (k3, _, _) = rhs(&add(&k2, dt / 2.0), StageTime::new(n, 0.5, 0.5));
        let (k4, _, _) = rhs(&add(&k3, dt), StageTime::new(n, 1.0, 0.5));
        for i in 0..dim {
            y[i] += dt / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        let (_, force, speed) = rhs(&y, StageTime::new(n, 1.0, 0.5));
        let k = n + 1;
        if k >= window.n_pre && k < window.n_from {
            sum += force as f64;
            sum_speed += speed as f64;
            count += 1;
        } else if k >= window.n_from {
            min_speed = min_speed.min(speed as f64);
            peak = peak.max(force as f64);
        }
    }
    Figures {
        mean_force: sum / count as f64,
        drop: sum_speed / count as f64 - min_speed,
        peak,
    }
}

fn agree(a: Figures, b: Figures) -> Result<(), String> {
    let checks = [
        (
            "mean mesh force before the pulse",
            rel(a.mean_force, b.mean_force),
            1e-4,
        ),
        ("motor speed drop", rel(a.drop, b.drop), 1e-3),
        ("peak mesh force", rel(a.peak, b.peak), 1e-2),
    ];
    for (name, r, tol) in checks {
        if r.is_nan() || r > tol {
            return Err(format!("{name}: relative difference {r:e} above {tol:e}"));
        }
    }
    Ok(())
}

#[test]
fn f32_and_f64_deviation_forms_agree_and_naive_absolute_f32_does_not() {
    let (p, steps) = ten_seconds();
    let f64_form = deviation_form::<f64>(&p, steps);
    let f32_form = deviation_form::<f32>(&p, steps);
    eprintln!("f64 {f64_form:?}\nf32 {f32_form:?}");
    agree(f32_form, f64_form).unwrap();
    let naive = naive_absolute_f32(&p, steps);
    eprintln!("naive f32 {naive:?}");
    let verdict = agree(naive, f64_form).expect_err("the naive absolute-angle f32 integration passed");
    assert!(
        verdict.starts_with("mean mesh force"),
        "naive f32 should already lose the mean force: {verdict}"
    );
}
