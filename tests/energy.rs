//! Energy balance (MODEL.md §3): with the steady-state motor, mean stiffness, zero errors and
//! a smooth load, motor work in minus drum work out equals the change of kinetic plus elastic
//! energy plus the damping losses.

mod common;

use drumdrive::backends::cpu::Integrator;
use drumdrive::model::energy::{dissipation, elastic, kinetic, net_power};
use drumdrive::model::initial::synchronous;

#[test]
fn work_in_minus_work_out_is_stored_plus_dissipated() {
    let p = common::params(&common::smooth_design(), 5e-6);
    let mut it = Integrator::new(&p, synchronous(&p));
    let steps = 40_000; // 0.2 s of the start transient, where the energies change most
    let energy0 = kinetic(&p, it.state()) + elastic(&p, it.state());
    // Simpson's rule over pairs of steps for the three power integrals.
    let sample = |it: &Integrator<f64>| {
        let (w_in, w_out) = net_power(it.eval());
        [w_in, w_out, dissipation(&p, it.state(), it.eval())]
    };
    let mut integrals = [0.0; 3];
    let mut prev = sample(&it);
    for _ in 0..steps / 2 {
        it.step(&mut |_| {}).unwrap();
        let mid = sample(&it);
        it.step(&mut |_| {}).unwrap();
        let end = sample(&it);
        for k in 0..3 {
            integrals[k] += 2.0 * p.dt / 6.0 * (prev[k] + 4.0 * mid[k] + end[k]);
        }
        prev = end;
    }
    let [work_in, work_out, losses] = integrals;
    let stored = kinetic(&p, it.state()) + elastic(&p, it.state()) - energy0;
    let residual = work_in - work_out - stored - losses;
    assert!(work_in > 4e4, "motor work {work_in} J");
    assert!(losses > 1e-3 * work_in, "the transient dissipates: {losses} J");
    assert!(
        residual.abs() < 1e-4 * work_in,
        "residual {residual} J of {work_in} J (stored {stored}, losses {losses})"
    );
}
