//! Motor models (MODEL.md §1): the d-q model held at constant speed settles to the circuit's
//! torque and stator current; circuit, Kloss and table characteristics.

mod common;

use drumdrive::model::design::{MotorModel, TorqueTable};
use drumdrive::model::motor::{Circuit, DqLaw, Fluxes, Motor, MotorLaw, SteadyLaw};

fn dq_law() -> (Motor<f64>, DqLaw<f64>) {
    let d = common::baseline_design();
    let motor = Motor::new(&d.motor);
    let MotorLaw::Dq(law) = motor.law.clone() else {
        panic!("baseline is d-q")
    };
    (motor, law)
}

/// RK4 on the four fluxes at a fixed motor speed.
fn settle(law: &DqLaw<f64>, mut psi: Fluxes<f64>, omega_m: f64, dt: f64, steps: usize) -> Fluxes<f64> {
    let add =
        |a: &Fluxes<f64>, h: f64, k: &Fluxes<f64>| [a[0] + h * k[0], a[1] + h * k[1], a[2] + h * k[2], a[3] + h * k[3]];
    for _ in 0..steps {
        let k1 = law.derivatives(&psi, omega_m).0;
        let k2 = law.derivatives(&add(&psi, dt / 2.0, &k1), omega_m).0;
        let k3 = law.derivatives(&add(&psi, dt / 2.0, &k2), omega_m).0;
        let k4 = law.derivatives(&add(&psi, dt, &k3), omega_m).0;
        for i in 0..4 {
            psi[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    psi
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn dq_at_constant_speed_settles_to_the_circuit_torque_and_current() {
    let (motor, law) = dq_law();
    let d = common::baseline_design();
    let c = &motor.circuit;
    // Motoring near rating, motoring near breakdown, and generating.
    for s in [0.0101, 0.05, -0.02] {
        let omega_m = c.omega_s * (1.0 - s);
        let psi = settle(&law, Motor::no_load_flux(&d.motor), omega_m, 20e-6, 1_500_000);
        let (_, torque) = law.derivatives(&psi, omega_m);
        let (isd, isq) = drumdrive::model::motor::stator_currents(&law, &psi);
        let amp = isd.hypot(isq);
        let (cd, cq) = c.stator_current_dq(s);
        assert!(
            rel(torque, c.torque(s)) < 1e-6,
            "s = {s}: d-q torque {torque} vs circuit {}",
            c.torque(s)
        );
        assert!(
            rel(amp, cd.hypot(cq)) < 1e-6,
            "s = {s}: current amplitude {amp} vs {}",
            cd.hypot(cq)
        );
        assert!(
            rel(isd, cd) < 1e-6 && rel(isq, cq) < 1e-6,
            "s = {s}: ({isd}, {isq}) vs ({cd}, {cq})"
        );
        if s < 0.0 {
            assert!(torque < 0.0, "generating slip gives a braking torque");
        }
    }
}

#[test]
fn loaded_flux_is_a_stationary_point_of_the_dq_model() {
    let (motor, law) = dq_law();
    let d = common::baseline_design();
    for s in [0.0101, -0.02] {
        let omega_m = motor.circuit.omega_s * (1.0 - s);
        let psi = Motor::loaded_flux(&d.motor, s);
        let (dpsi, torque) = law.derivatives(&psi, omega_m);
        for v in dpsi {
            assert!(
                v.abs() < 1e-9 * law.u_sd,
                "flux derivative {v} V at the loaded flux, s = {s}"
            );
        }
        assert!(rel(torque, motor.circuit.torque(s)) < 1e-9);
    }
}

#[test]
fn circuit_breakdown_point_is_the_torque_maximum_and_matches_model_section_7() {
    let d = common::baseline_design();
    let c = Circuit::new(&d.motor);
    let (sk, mk) = (c.breakdown_slip(), c.breakdown_torque());
    assert!((sk - 0.0709).abs() < 5e-5, "sk = {sk}");
    assert!((mk - 5239.0).abs() < 1.0, "Mk = {mk}");
    assert!(rel(c.torque(sk), mk) < 1e-12);
    assert!(c.torque(sk * 0.99) < mk && c.torque(sk * 1.01) < mk);
    assert_eq!(c.torque(0.0), 0.0);
    // The loaded steady state of MODEL.md §7: slip 0.01011 under 70 kN·m.
    let motor = Motor::new(&d.motor);
    let s = motor.steady_slip(70_000.0 / (8.8 * (1.0 + 68.0 / 16.0))).unwrap();
    assert!((s - 0.01011).abs() < 5e-6, "loaded slip {s}");
}

#[test]
fn kloss_defaults_to_the_circuit_breakdown_point() {
    let mut d = common::baseline_design();
    d.motor.model = MotorModel::Kloss;
    let motor = Motor::new(&d.motor);
    let c = Circuit::new(&d.motor);
    let MotorLaw::Steady(SteadyLaw::Kloss { mk, sk }) = motor.law else {
        panic!("kloss law")
    };
    assert_eq!((mk, sk), (c.breakdown_torque(), c.breakdown_slip()));
    let law = SteadyLaw::Kloss { mk, sk };
    assert!(rel(law.torque(sk, 0.0, None).0, mk) < 1e-12);
    assert!(rel(law.torque(-sk, 0.0, None).0, -mk) < 1e-12, "odd in s");
    assert_eq!(law.torque(0.0, 0.0, None).0, 0.0);
    assert!(!motor.has_currents);
}

#[test]
fn table_interpolates_linearly_and_reports_speeds_outside_it() {
    let mut d = common::baseline_design();
    d.motor.model = MotorModel::Table;
    d.motor.table = Some(TorqueTable {
        speed: vec![140.0, 150.0, 157.0],
        torque: vec![4000.0, 3000.0, 0.0],
    });
    let motor = Motor::new(&d.motor);
    let MotorLaw::Steady(law) = &motor.law else {
        panic!("steady law")
    };
    assert_eq!(law.torque(0.0, 145.0, None), (3500.0, None, 1, false));
    // Held on the interval below 150 rad/s, the line extends past its breakpoint and says so.
    assert_eq!(law.torque(0.0, 151.0, Some(1)), (2900.0, None, 1, true));
    assert_eq!(law.torque(0.0, 151.0, None).2, 2);
    assert_eq!(law.torque(0.0, 150.0, None).0, 3000.0);
    assert!((law.torque(0.0, 153.5, None).0 - 1500.0).abs() < 1e-9);
    let (_, outside, ..) = law.torque(0.0, 157.5, None);
    assert_eq!(outside.map(|o| o.speed), Some(157.5));
    let (_, outside, ..) = law.torque(0.0, 139.0, None);
    assert_eq!(outside.map(|o| o.speed), Some(139.0));
    // Its breakdown slip is at its largest torque (140 rad/s).
    assert!(rel(motor.sk, (motor.circuit.omega_s - 140.0) / motor.circuit.omega_s) < 1e-12);
}
