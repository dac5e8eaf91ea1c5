//! The gear mesh (MODEL.md §2) and the stage's phasing (§3) against hand calculations.

mod common;

use drumdrive::model::design::PlanetaryDesign;
use drumdrive::model::mesh::{evaluate, mean_shape, MeshLaw, MeshPosition, ToothError};
use drumdrive::model::planetary::{Geometry, Phasing};

fn law(eps: f64, relief: f64, backlash: Option<f64>, mean: bool) -> MeshLaw<f64> {
    MeshLaw::new(
        eps,
        2.4e9,
        0.35,
        relief,
        0.05,
        (0.06, 0.05),
        (0.1, 0.15),
        backlash,
        mean,
    )
}

fn teeth(z: usize, f_fa: f64) -> Vec<ToothError<f64>> {
    vec![ToothError::new(0.0, f_fa, 0.0); z]
}

fn at(frac: f64) -> MeshPosition<f64> {
    MeshPosition {
        phi_int: 0,
        small: frac,
        offset1: 0,
        offset2: 0,
    }
}

/// Mesh stiffness at `frac` with no error: force per unit compression.
fn stiffness(l: &MeshLaw<f64>, frac: f64) -> f64 {
    let t = teeth(16, 0.0);
    evaluate(l, &at(frac), &t, &t, 1e-6, 0.0).force / 1e-6
}

#[test]
fn mean_mesh_stiffness_is_k_bar_with_and_without_tip_relief() {
    for (eps, relief) in [(1.56, 0.0), (1.95, 0.0), (1.56, 0.2), (2.3, 0.5)] {
        let l = law(eps, relief, None, false);
        let n = 200_000;
        let mean: f64 = (0..n).map(|i| stiffness(&l, (i as f64 + 0.5) / n as f64)).sum::<f64>() / n as f64;
        assert!(
            (mean / 2.4e9 - 1.0).abs() < 1e-6,
            "ε = {eps}, ξr = {relief}: mean stiffness {mean}"
        );
    }
    assert!(
        (mean_shape(0.0, 0.5) - 0.5).abs() < 1e-15,
        "a triangle has half the mean"
    );
}

#[test]
fn a_pair_enters_and_leaves_at_065_of_the_peak_and_the_stiffness_jumps() {
    let l = law(1.56, 0.0, None, false);
    assert!((l.pair_stiffness(0.0) / l.k_hat - 0.65).abs() < 1e-12);
    assert!((l.pair_stiffness(0.5) / l.k_hat - 1.0).abs() < 1e-12);
    assert!((l.k_hat - 2.4e9 / (1.56 * (1.0 - 0.35 / 3.0))).abs() < 1e-3);
    // Pair 1 leaves the zone at frac = ε − 1 = 0.56: the stiffness drops by 0.65·k̂ there.
    let before = stiffness(&l, 0.56 - 1e-9);
    let after = stiffness(&l, 0.56 + 1e-9);
    assert!(
        ((before - after) / l.k_hat - 0.65).abs() < 1e-6,
        "jump {}",
        (before - after) / l.k_hat
    );
}

#[test]
fn baseline_pair_error_is_two_micrometre_sine_of_xi() {
    let l = law(1.56, 0.0, None, false);
    let t = teeth(16, 1e-6);
    // frac = 0.7: only pair 0 is in the zone (pair 1 would be at ξ = 1.7/1.56 > 1).
    let xi: f64 = 0.7 / 1.56;
    let e = 2e-6 * (std::f64::consts::TAU * xi).sin();
    let delta = 20e-6;
    let f = evaluate(&l, &at(0.7), &t, &t, delta, 0.0).force;
    assert!((f - l.pair_stiffness(xi) * (delta - e)).abs() < 1e-6 * f);
}

#[test]
fn contact_is_lost_when_the_error_exceeds_the_compression() {
    let l = law(1.56, 0.0, None, false);
    let t = teeth(16, 10e-6);
    let xi: f64 = 0.7 / 1.56; // sin(2πξ) = 0.32: pair error 6.5 µm
    let s = evaluate(&l, &at(0.7), &t, &t, 5e-6, 0.0);
    assert_eq!((s.force, s.contact, s.in_zone), (0.0, 0, 0b01));
    assert!(20e-6 * (std::f64::consts::TAU * xi).sin() > 5e-6);
    // Damping cannot pull: a pair separating fast gives zero, not a negative force.
    let s = evaluate(&l, &at(0.7), &t, &t, 7e-6, -10.0);
    assert_eq!(s.force, 0.0);
    assert_eq!(s.contact, 0b01);
}

#[test]
fn backlash_closes_the_back_side_only_beyond_the_gap() {
    let l = law(1.56, 0.0, Some(5e-6), false);
    let t = teeth(16, 0.0);
    let xi: f64 = 0.7 / 1.56;
    let kp = l.pair_stiffness(xi);
    assert_eq!(evaluate(&l, &at(0.7), &t, &t, -4e-6, 0.0).force, 0.0, "inside the gap");
    let f = evaluate(&l, &at(0.7), &t, &t, -8e-6, 0.0).force;
    assert!((f - kp * (-3e-6)).abs() < 1e-9 * f.abs(), "back-side force {f}");
    let no_gap = law(1.56, 0.0, None, false);
    assert_eq!(evaluate(&no_gap, &at(0.7), &t, &t, -8e-6, 0.0).force, 0.0);
}

#[test]
fn mean_stiffness_variant_uses_the_stiffness_weighted_error() {
    let l = law(1.56, 0.0, None, true);
    let t = teeth(16, 1e-6);
    let frac = 0.3; // two pairs in the zone
    let (x0, x1) = (frac / 1.56, (frac + 1.0) / 1.56);
    let e = |x: f64| 2e-6 * (std::f64::consts::TAU * x).sin();
    let (k0, k1) = (l.pair_stiffness(x0), l.pair_stiffness(x1));
    let e_bar = (k0 * e(x0) + k1 * e(x1)) / (k0 + k1);
    let f = evaluate(&l, &at(frac), &t, &t, 20e-6, 0.001).force;
    let expected = 2.4e9 * (20e-6 - e_bar) + l.c_mesh * 0.001;
    assert!((f - expected).abs() < 1e-9 * expected, "{f} vs {expected}");
}

#[test]
fn teeth_in_mesh_follow_the_cycle_and_offsets() {
    // Tooth 3 of gear 1 carries a pitch error: it is pair 0 in cycle 3 and pair 1 in cycle 4.
    let l = law(1.56, 0.0, None, false);
    let mut t1 = teeth(16, 0.0);
    t1[3] = ToothError::new(100e-6, 0.0, 0.0);
    let t2 = teeth(26, 0.0);
    let pos = |phi_int: i64, offset1: i64| MeshPosition {
        phi_int,
        small: 0.2,
        offset1,
        offset2: 0,
    };
    let contact = |phi_int, offset1| evaluate(&l, &pos(phi_int, offset1), &t1, &t2, 20e-6, 0.0).contact;
    assert_eq!(contact(3, 0), 0b10, "tooth 3 is pair 0 at cycle 3: out of contact");
    assert_eq!(contact(4, 0), 0b01, "tooth 3 is pair 1 at cycle 4");
    assert_eq!(contact(3 + 16, 0), 0b10, "teeth repeat every z1 cycles");
    assert_eq!(contact(1, 2), 0b10, "an offset of 2 puts tooth 3 in pair 0 at cycle 1");
    assert_eq!(contact(-13, 0), 0b10, "negative cycles use the non-negative remainder");
}

#[test]
fn contact_ratios_and_phasing_from_the_geometry() {
    let mut d: PlanetaryDesign = common::baseline_design().planetary;
    d.eps_sp = None;
    d.eps_pr = None;
    let g = Geometry::new(&d);
    assert!(
        (g.eps_sp - 1.5598).abs() < 5e-5 && (g.eps_pr - 1.9516).abs() < 5e-5,
        "{} {}",
        g.eps_sp,
        g.eps_pr
    );
    // Baseline: zs/N = 4 and zr/N = 17 are integers, so every planet is in phase.
    for n in 0..4 {
        let ph = Phasing::new(&d, n);
        assert_eq!((ph.gamma_s, ph.gamma_r), (0.0, 0.0));
        assert_eq!(
            (ph.sun_offset, ph.ring_offset, ph.planet_ring_offset),
            (4 * n as i64, -17 * n as i64, 13)
        );
    }
    // Three planets on zs = 20, zp = 31, zr = 82: zs/3 = 6 + 2/3, −zr/3 = −28 + 2/3.
    d.zs = 20;
    d.zp = 31;
    d.zr = 82;
    d.n = 3;
    d.gamma_rs = 0.25;
    let ph = Phasing::new(&d, 1);
    assert!((ph.gamma_s - 2.0 / 3.0).abs() < 1e-15 && (ph.gamma_r - (2.0 / 3.0 + 0.25)).abs() < 1e-15);
    assert_eq!((ph.sun_offset, ph.ring_offset, ph.planet_ring_offset), (6, -28, 15));
    let ph = Phasing::new(&d, 2);
    assert!((ph.gamma_s - 1.0 / 3.0).abs() < 1e-15);
    assert_eq!((ph.sun_offset, ph.ring_offset), (13, -55));
}
