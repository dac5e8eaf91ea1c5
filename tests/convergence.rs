//! RK4 convergence (MODEL.md §6, §9): on a smooth case, halving `dt` shrinks the error by 16.

mod common;

use drumdrive::backends::cpu::Integrator;
use drumdrive::model::initial::loaded;
use drumdrive::model::state::{Layout, QP};

/// Planet-1 deviation rate and carrier speed after `t_end` seconds at step `dt`.
fn end_state(dt: f64, t_end: f64) -> [f64; 2] {
    let mut d = common::smooth_design();
    // A smooth excitation: pick ripple from the loaded start (no contact ever opens or closes).
    d.load.a_pick = 0.3;
    d.load.n_pick = 400;
    let p = common::params(&d, dt);
    let mut it = Integrator::new(&p, loaded(&p).unwrap());
    for _ in 0..(t_end / dt).round() as u64 {
        it.step(&mut |_| {}).unwrap();
    }
    let lay = Layout { planets: p.planets };
    let y = &it.state().y;
    [y[lay.qdot(QP)], y[1]]
}

#[test]
fn halving_dt_shrinks_the_error_sixteenfold() {
    let t_end = 0.02;
    let dts = [40e-6, 20e-6, 10e-6, 5e-6];
    let runs: Vec<[f64; 2]> = dts.iter().map(|&dt| end_state(dt, t_end)).collect();
    let components: [[f64; 4]; 2] = std::array::from_fn(|k| std::array::from_fn(|r| runs[r][k]));
    for (k, [a, b, c, d]) in components.into_iter().enumerate() {
        let (e1, e2, e3) = ((a - b).abs(), (b - c).abs(), (c - d).abs());
        let order_a = (e1 / e2).log2();
        let order_b = (e2 / e3).log2();
        eprintln!("component {k}: differences {e1:e} {e2:e} {e3:e}, orders {order_a:.3} {order_b:.3}");
        assert!((order_a - 4.0).abs() < 0.3, "component {k}: observed order {order_a}");
        assert!(
            (order_b - 4.0).abs() < 0.3,
            "component {k}: observed order {order_b} (errors {e2:e}, {e3:e})"
        );
    }
}
