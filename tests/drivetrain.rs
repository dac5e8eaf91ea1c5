//! The drive train at its loaded steady state, contact loss and stall (MODEL.md §2–§4, §9).

mod common;

use drumdrive::backends::cpu::run::integrate_series;
use drumdrive::backends::cpu::Integrator;
use drumdrive::integration::{Fate, SeriesCase};
use drumdrive::model::design::{MotorModel, StiffnessModel};
use drumdrive::model::initial::{loaded, synchronous};
use drumdrive::model::params::Params;
use drumdrive::model::state::{Layout, QD, QM, QP, QR, QS};
use drumdrive::stats::window::Window;

/// Mean stiffness, zero errors, no pulse.
fn mean_no_error(model: MotorModel) -> Params<f64> {
    let mut d = common::baseline_design();
    d.motor.model = model;
    d.planetary.stiffness = StiffnessModel::Mean;
    d.errors.f_fa = 0.0;
    d.load.pulse.clear();
    common::params(&d, 5e-6)
}

#[test]
fn loaded_steady_state_shares_the_load_equally_and_keeps_rigid_ratios() {
    for model in [MotorModel::Circuit, MotorModel::Dq] {
        let p = mean_no_error(model);
        let mut it = Integrator::new(&p, loaded(&p).unwrap());
        let lay = Layout { planets: p.planets };
        for _ in 0..40_000 {
            it.step(&mut |_| {}).unwrap();
        }
        let e = it.eval();
        let ts = e.sun_torque;
        let expected = ts / (p.planets as f64 * p.geometry.rbs);
        for n in 0..p.planets {
            for (name, f) in [("sun–planet", e.sp[n].force), ("planet–ring", e.pr[n].force)] {
                assert!(
                    (f - expected).abs() < 1e-3 * expected,
                    "{model:?}: {name} force {f} vs Ts/(N·rbs) = {expected}"
                );
            }
        }
        let tc = ts * (1.0 + 68.0 / 16.0);
        assert!(
            (e.carrier_torque - tc).abs() < 1e-6 * tc,
            "carrier torque {} vs {tc}",
            e.carrier_torque
        );
        assert!((e.carrier_torque - 70_000.0).abs() < 1e-6 * 70_000.0);
        // Speeds obey the rigid-body ratios: every deviation rate is at rest.
        let y = &it.state().y;
        let wc = y[1];
        for j in [QM, QS, QR, QD, QP, QP + 3] {
            let rate = y[lay.qdot(j)];
            assert!(
                rate.abs() < 1e-9 * wc * p.ratios.km,
                "{model:?}: deviation rate {j} = {rate}"
            );
        }
        let motor_rpm = e.omega_m * 60.0 / std::f64::consts::TAU;
        assert!((motor_rpm - 1484.8).abs() < 0.05, "motor {motor_rpm} rpm");
        let drum_rpm = e.omega_d * 60.0 / std::f64::consts::TAU;
        assert!((drum_rpm - 32.14).abs() < 0.005, "drum {drum_rpm} rpm");
        assert!((e.omega_m / e.omega_d - 46.2).abs() < 1e-9);
    }
}

#[test]
fn static_compression_matches_model_section_7() {
    let p = mean_no_error(MotorModel::Circuit);
    let e = Integrator::new(&p, loaded(&p).unwrap()).eval().sp[0];
    assert!((e.force - 55_400.0).abs() < 100.0, "static mesh force {}", e.force);
    let s = loaded(&p).unwrap();
    let lay = Layout { planets: 4 };
    let delta = p.geometry.rbs * s.y[lay.q(QS)] + p.geometry.rbp * s.y[lay.q(QP)];
    assert!((delta - 23e-6).abs() < 0.5e-6, "compression {delta}");
}

#[test]
fn contact_loss_with_an_error_larger_than_the_static_compression() {
    let mut d = common::baseline_design();
    d.errors.f_fa = 30e-6; // pair error amplitude 60 µm against a 23 µm static compression
    d.load.pulse.clear();
    let p = common::params(&d, 5e-6);
    let steps = 20_000;
    let mut it = Integrator::new(&p, loaded(&p).unwrap());
    let mut zero_force = 0;
    for _ in 0..steps {
        it.step(&mut |_| {}).unwrap();
        for m in it.eval().sp.iter().chain(it.eval().pr.iter()).take(8) {
            assert!(m.force >= 0.0, "negative mesh force {} without backlash", m.force);
            if m.force == 0.0 {
                zero_force += 1;
            }
        }
    }
    let out = integrate_series::<f64>(
        &SeriesCase {
            params: p.clone(),
            initial: loaded(&p).unwrap(),
            steps,
            record_every: Some(100),
            max_compression: 1e-3,
            fatigue: None,
            window: Window::new(0, steps as i64, p.dt),
        },
        &mut |_| {},
    );
    assert!(zero_force > 0, "meshes never lost contact");
    assert!(out.stats.separations_sp > 0, "no sun–planet separations counted");
    assert!(out.stats.separations_pr > 0, "no planet–ring separations counted");
}

#[test]
fn no_separations_under_load_with_small_errors() {
    let mut d = common::baseline_design();
    d.load.pulse.clear();
    let p = common::params(&d, 5e-6);
    let out = integrate_series::<f64>(
        &SeriesCase {
            params: p.clone(),
            initial: loaded(&p).unwrap(),
            steps: 20_000,
            record_every: Some(1000),
            max_compression: 1e-3,
            fatigue: None,
            window: Window::new(0, 20_000, p.dt),
        },
        &mut |_| {},
    );
    assert_eq!((out.stats.separations_sp, out.stats.separations_pr), (0, 0));
}

#[test]
fn a_base_load_above_breakdown_stalls_the_motor() {
    let mut d = common::baseline_design();
    d.motor.model = MotorModel::Circuit;
    d.load.pulse.clear();
    d.load.m0 = 1.2 * 5239.0 * 46.2; // 20 % above the breakdown torque at the motor
    let p = common::params(&d, 5e-6);
    assert!(p.steady_motor_speed.is_none(), "no steady state above breakdown");
    let steps = 100_000;
    let out = integrate_series::<f64>(
        &SeriesCase {
            params: p.clone(),
            initial: synchronous(&p),
            steps,
            record_every: Some(1000),
            max_compression: 1e-3,
            fatigue: None,
            window: Window::new(0, steps as i64, p.dt),
        },
        &mut |_| {},
    );
    let stall = out.stats.stall_step.expect("stall reported");
    // Issue 10 item 6: the integration ends at the stall state, the last row is within a
    // recording interval before it.
    assert_eq!(out.fate, Fate::Stalled { step: stall });
    let t = out.series.column("t_s").unwrap();
    let stall_t = stall as f64 * p.dt;
    let last = *t.last().unwrap();
    assert!(
        last <= stall_t && stall_t - last < 1000.0 * p.dt,
        "stall at {stall_t} s, last recorded row at {last} s"
    );
    assert!(
        stall < steps as i64 / 2,
        "the motor stalls early under 120 % of breakdown"
    );
    // At the base load of the paper the motor does not stall.
    let p = common::params(&common::baseline_design(), 5e-6);
    let out = integrate_series::<f64>(
        &SeriesCase {
            params: p.clone(),
            initial: synchronous(&p),
            steps: 40_000,
            record_every: Some(1000),
            max_compression: 1e-3,
            fatigue: None,
            window: Window::new(0, 40_000, p.dt),
        },
        &mut |_| {},
    );
    assert_eq!(out.stats.stall_step, None);
}
