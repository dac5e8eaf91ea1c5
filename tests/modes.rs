//! Natural frequencies of the linearised mechanics and the RK4 step limits
//! (`drumdrive::model::modes`, MODEL.md §7 and §9).

mod common;

use drumdrive::model::design::{Design, StiffnessModel};
use drumdrive::model::modes::{
    absolute, absolute_system, deviation_system, dt_limits, eigenvalues, mesh_frequency_hz, natural_frequencies,
    report, MeshStiffness, ModesError,
};
use drumdrive::model::params::Params;
use drumdrive::model::teeth::ToothRecords;
use nalgebra::DMatrix;
use std::f64::consts::TAU;

fn params(d: &Design) -> Params<f64> {
    Params::new(d, &ToothRecords::from_design(d), 5e-6)
}

fn baseline() -> Params<f64> {
    params(&common::baseline_design())
}

/// A three-planet variant with other mesh, ring and shaft stiffnesses and inertias.
fn three_planets() -> Params<f64> {
    let mut d = common::baseline_design();
    let g = &mut d.planetary;
    g.n = 3;
    g.k_sp = 1.7e9;
    g.k_pr = 3.3e9;
    g.k_ring = 4.0e8;
    g.j_p = 0.11;
    g.m_p = 31.0;
    g.shape_a = 0.2;
    d.shafts.k_mpe = 1.4e6;
    d.shafts.k_pd = 5.0e6;
    params(&d)
}

/// `x` rounded to `digits` decimals.
fn rounded(x: f64, digits: i32) -> f64 {
    let s = 10f64.powi(digits);
    (x * s).round() / s
}

#[test]
fn baseline_frequencies_are_those_of_model_section_7() {
    let p = baseline();
    let f = deviation_system(&p, MeshStiffness::Mean).frequencies_hz();
    assert_eq!(f.len(), 5 + 4, "{f:?}");
    assert!(f[0].abs() < 0.05, "rigid-body mode {f:?}");
    assert_eq!(rounded(f[1], 1), 11.7, "{f:?}");
    let rest: Vec<f64> = f[2..].iter().map(|&x| x.round()).collect();
    assert_eq!(rest, [312.0, 1492.0, 2840.0, 2840.0, 2840.0, 3308.0, 4846.0], "{f:?}");

    let stiffest = deviation_system(&p, MeshStiffness::Stiffest).frequencies_hz();
    assert_eq!(rounded(stiffest.last().unwrap() / 1000.0, 1), 5.4, "{stiffest:?}");
}

#[test]
fn two_inertias_match_the_closed_form() {
    let (j1, j2, k) = (3.0_f64, 0.7, 2.5e5);
    let expected = (k * (1.0 / j1 + 1.0 / j2)).sqrt() / TAU;
    // Absolute angles [θ1, θ2]: diagonal M, one spring on θ1 − θ2.
    let m = DMatrix::from_row_slice(2, 2, &[j1, 0.0, 0.0, j2]);
    let kk = DMatrix::from_row_slice(2, 2, &[k, -k, -k, k]);
    // Reference angle and twist [θ1, q = θ2 − θ1]: full M, diagonal K (the §6 pattern).
    let m_rel = DMatrix::from_row_slice(2, 2, &[j1 + j2, j2, j2, j2]);
    let k_rel = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, k]);
    for f in [natural_frequencies(&m, &kk), natural_frequencies(&m_rel, &k_rel)] {
        assert_eq!(f.len(), 2);
        assert!(f[0].abs() < 1e-6 * expected, "{f:?}");
        assert!((f[1] / expected - 1.0).abs() < 1e-12, "{f:?} vs {expected}");
    }
}

/// With the planetary stage made practically rigid (meshes and ring support 10⁴ times
/// stiffer), the two lowest elastic modes are those of the free–free chain motor — stage —
/// drum referred to the carrier: `J1 = Jmpe·Km²`, `k1 = kmpe·Ks²` (sun-side stiffness, the
/// sun turning `Ks` times the carrier), `J2 = Jc + N·mp·rc² + Js·Ks² + N·Jp·Kp²` (ring held),
/// `k2 = kpd`, `J3 = Jd`, whose `ω²` are the roots of
/// `ω⁴ − ω²·(k1/J1 + k1/J2 + k2/J2 + k2/J3) + k1·k2·(J1 + J2 + J3)/(J1·J2·J3) = 0`.
#[test]
fn rigid_stage_reduces_to_a_three_inertia_chain() {
    let mut d = common::baseline_design();
    let g = &mut d.planetary;
    g.k_sp *= 1e4;
    g.k_pr *= 1e4;
    g.k_ring *= 1e4;
    let p = params(&d);
    let c = &p.mech;
    let n = p.planets as f64;
    let j1 = c.j_mpe * c.km * c.km;
    let k1 = c.k_mpe * c.ks * c.ks;
    let j2 = c.j_carrier + c.j_s * c.ks * c.ks + n * c.j_p * c.kp * c.kp;
    let (k2, j3) = (c.k_pd, c.j_d);
    let b = k1 / j1 + k1 / j2 + k2 / j2 + k2 / j3;
    let prod = k1 * k2 * (j1 + j2 + j3) / (j1 * j2 * j3);
    let disc = (b * b - 4.0 * prod).sqrt();
    let expected = [(b - disc) / 2.0, (b + disc) / 2.0];

    let sys = deviation_system(&p, MeshStiffness::Mean);
    let w2 = eigenvalues(&sys.m, &sys.k);
    assert!(w2[0] < 1e-12 * w2.last().unwrap(), "{w2:?}");
    for (got, want) in w2[1..3].iter().zip(expected) {
        assert!((got / want - 1.0).abs() < 1e-4, "{got} vs {want}: {w2:?}");
    }
    // The stage's own modes are far above.
    assert!(w2[3] > 1e3 * expected[1], "{w2:?}");
}

/// `x_abs = T·x_dev` with `Θj = Kj·θc + qj`: the §6 matrices are `Tᵀ·M·T` and `Tᵀ·K·T` of the
/// absolute ones, and the two share their eigenvalues.
fn assert_coordinates_agree(p: &Params<f64>, stiffness: MeshStiffness) {
    let dev = deviation_system(p, stiffness);
    let abs = absolute_system(p, stiffness);
    let c = &p.mech;
    let dim = 5 + p.planets;
    // Deviation order: θc, qm, qs, qr, qd, qp1…; absolute order per `absolute`.
    let mut t = DMatrix::zeros(dim, dim);
    t[(absolute::CARRIER, 0)] = 1.0;
    for (body, q, k) in [
        (absolute::MOTOR, 1, c.km),
        (absolute::SUN, 2, c.ks),
        (absolute::RING, 3, 0.0),
        (absolute::DRUM, 4, 1.0),
    ] {
        t[(body, 0)] = k;
        t[(body, q)] = 1.0;
    }
    for n in 0..p.planets {
        t[(absolute::PLANET + n, 0)] = c.kp;
        t[(absolute::PLANET + n, 5 + n)] = 1.0;
    }
    let close = |a: &DMatrix<f64>, b: &DMatrix<f64>| (a - b).amax() <= 1e-12 * b.amax();
    assert!(close(&(t.transpose() * &abs.m * &t), &dev.m), "mass matrices");
    assert!(close(&(t.transpose() * &abs.k * &t), &dev.k), "stiffness matrices");

    let a = eigenvalues(&abs.m, &abs.k);
    let b = eigenvalues(&dev.m, &dev.k);
    let top = a.last().unwrap().abs();
    assert_eq!(a.len(), dim);
    assert_eq!(b.len(), dim);
    for (x, y) in a.iter().zip(&b) {
        let scale = x.abs().max(y.abs());
        // The rigid-body mode is zero up to round-off of the largest eigenvalue.
        let tol = if scale < 1e-9 * top { 1e-9 * top } else { 1e-9 * scale };
        assert!((x - y).abs() <= tol, "{a:?}\n{b:?}");
    }
}

#[test]
fn deviation_and_absolute_coordinates_share_their_eigenvalues() {
    for p in [baseline(), three_planets()] {
        for s in [MeshStiffness::Mean, MeshStiffness::Stiffest] {
            assert_coordinates_agree(&p, s);
        }
    }
    assert_eq!(absolute_system(&three_planets(), MeshStiffness::Mean).m.nrows(), 8);
}

#[test]
fn stiffest_instant_is_stiffer_unless_the_stiffness_is_mean() {
    let p = baseline();
    let (ke, ki) = MeshStiffness::Stiffest.of(&p);
    let (ke0, ki0) = MeshStiffness::Mean.of(&p);
    assert_eq!((ke0, ki0), (2.4e9, 2.6e9));
    assert!(ke > 1.1 * ke0 && ki > ki0, "{ke} {ki}");

    let mut d = common::baseline_design();
    d.planetary.stiffness = StiffnessModel::Mean;
    let p = params(&d);
    assert_eq!(MeshStiffness::Stiffest.of(&p), MeshStiffness::Mean.of(&p));
}

#[test]
fn baseline_dt_limits_and_mesh_frequency() {
    let p = baseline();
    let l = dt_limits(&p);
    assert!((l.max_stable_s / 84e-6 - 1.0).abs() < 0.02, "{l:?}");
    assert!((l.recommended_s / 20.635e-6 - 1.0).abs() < 1e-4, "{l:?}");
    assert!((l.max_stable_s * l.omega_max_stiffest - 2.0 * 2f64.sqrt()).abs() < 1e-12);
    assert!((l.recommended_s * 10.0 * l.f_max_mean_hz - 1.0).abs() < 1e-12);
    let f = mesh_frequency_hz(&p).expect("loaded steady state");
    assert_eq!(rounded(f, 1), 36.4, "{f}");

    let r = report(&p).unwrap();
    assert_eq!(r.dt, l);
    assert_eq!(r.mesh_frequency_hz, Some(f));
    assert_eq!(r.mean_hz, deviation_system(&p, MeshStiffness::Mean).frequencies_hz());
    assert_eq!(
        r.stiffest_hz,
        deviation_system(&p, MeshStiffness::Stiffest).frequencies_hz()
    );
}

#[test]
fn no_mesh_frequency_without_a_loaded_steady_state() {
    let mut d = common::baseline_design();
    d.load.m0 = 1e6; // beyond breakdown (about 5240 N·m × 46.2)
    assert_eq!(mesh_frequency_hz(&params(&d)), None);
}

// ---- issue 10, item 1: modes that f64 cannot carry are an error, not 0 Hz ----

/// The baseline with the sun and planet inertias at f64's smallest normal: the mass matrix's
/// Cholesky factor is about 1e-154 there, and `L⁻¹·K·L⁻ᵀ` overflows.
fn tiny_inertias() -> Design {
    let mut d = common::baseline_design();
    d.planetary.j_s = f64::MIN_POSITIVE;
    d.planetary.j_p = f64::MIN_POSITIVE;
    d
}

#[test]
fn modes_of_a_design_with_non_finite_modes_is_an_error() {
    let p = params(&tiny_inertias());
    let e = report(&p).unwrap_err();
    assert!(matches!(e, ModesError::NonFinite { mode: 1, .. }), "{e}");
    assert!(e.to_string().contains("not finite"), "{e}");
    assert!(dt_limits(&p).checked().is_err(), "{:?}", dt_limits(&p));
    assert!(dt_limits(&baseline()).checked().is_ok());
}

#[test]
fn modes_command_on_non_finite_modes_exits_1_and_prints_no_frequencies() {
    let text = std::fs::read_to_string("scenarios/paper-dynamic.toml")
        .unwrap()
        .replace("j_s = 0.05 ", "j_s = 2.2250738585072014e-308 ")
        .replace("j_p = 0.15 ", "j_p = 2.2250738585072014e-308 ");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tiny.toml");
    std::fs::write(&path, text).unwrap();
    let r = common::drumdrive(&["modes", path.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    assert!(r.stdout.is_empty(), "{}", String::from_utf8_lossy(&r.stdout));
    assert!(
        stderr.contains("planetary.j_s") || stderr.contains("run.dt"),
        "{stderr}"
    );
}
