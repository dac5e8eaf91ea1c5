//! Energy bookkeeping of the mechanics (MODEL.md §3: the equations are Lagrange's equations
//! of the kinetic and mesh energies, so with mean stiffness and zero profile error the power
//! into the sun equals the power out of the carrier plus what the meshes store and dissipate).
//!
//! Used to check the equations of motion: motor work in minus drum work out equals the change
//! of kinetic plus elastic energy plus the damping losses.

use super::params::Params;
use super::rhs::Eval;
use super::state::{Layout, State, OMEGA_C, QD, QM, QP, QR, QS};

/// Absolute angular speeds `Θ̇j = Kj·ωc + q̇j` of motor, sun, ring, carrier, drum (rad/s).
fn speeds(p: &Params<f64>, s: &State<f64>) -> [f64; 5] {
    let lay = Layout { planets: p.planets };
    let m = &p.mech;
    let wc = s.y[OMEGA_C];
    let qd = |j| s.y[lay.qdot(j)];
    [m.km * wc + qd(QM), m.ks * wc + qd(QS), qd(QR), wc, wc + qd(QD)]
}

/// Kinetic energy `½ Σ Jj·Θ̇j²`, J (carrier with the planets' masses).
pub fn kinetic(p: &Params<f64>, s: &State<f64>) -> f64 {
    let lay = Layout { planets: p.planets };
    let m = &p.mech;
    let [wm, ws, wr, wc, wd] = speeds(p, s);
    let planets: f64 = (0..p.planets)
        .map(|n| (m.kp * wc + s.y[lay.qdot(QP + n)]).powi(2))
        .sum();
    0.5 * (m.j_mpe * wm * wm
        + m.j_s * ws * ws
        + m.j_r * wr * wr
        + m.j_carrier * wc * wc
        + m.j_d * wd * wd
        + m.j_p * planets)
}

/// Line-of-action compressions `(δEn, δIn)` and their rates of planet `n`, m and m/s.
fn compressions(p: &Params<f64>, s: &State<f64>, n: usize) -> [f64; 4] {
    let lay = Layout { planets: p.planets };
    let m = &p.mech;
    let (q, qd) = (|j| s.y[lay.q(j)], |j| s.y[lay.qdot(j)]);
    [
        m.rbs * q(QS) + m.rbp * q(QP + n),
        m.rbr * q(QR) - m.rbp * q(QP + n),
        m.rbs * qd(QS) + m.rbp * qd(QP + n),
        m.rbr * qd(QR) - m.rbp * qd(QP + n),
    ]
}

/// Elastic energy of shafts, ring support and meshes, J, for the mean-stiffness model with
/// zero profile error and no backlash (a mesh stores `½k̄·δ²` while `δ > 0`).
pub fn elastic(p: &Params<f64>, s: &State<f64>) -> f64 {
    let lay = Layout { planets: p.planets };
    let m = &p.mech;
    let q = |j| s.y[lay.q(j)];
    let twist = q(QM) / m.i_mp - q(QS);
    let mut v = 0.5 * (m.k_mpe * twist * twist + m.k_pd * q(QD) * q(QD) + m.k_ring * q(QR) * q(QR));
    for n in 0..p.planets {
        let [de, di, _, _] = compressions(p, s, n);
        v += 0.5 * (p.sp.k_mean * de.max(0.0).powi(2) + p.pr.k_mean * di.max(0.0).powi(2));
    }
    v
}

/// Power dissipated by the dampers, W: shafts and ring support `c·rate²`, meshes
/// `(F − k̄·δ⁺)·δ̇` (the force beyond the spring's, times the rate; same scope as [`elastic`]).
pub fn dissipation(p: &Params<f64>, s: &State<f64>, e: &Eval<f64>) -> f64 {
    let lay = Layout { planets: p.planets };
    let m = &p.mech;
    let qd = |j| s.y[lay.qdot(j)];
    let twist_rate = qd(QM) / m.i_mp - qd(QS);
    let mut d = m.c_mpe * twist_rate * twist_rate + m.c_pd * qd(QD) * qd(QD) + m.c_ring * qd(QR) * qd(QR);
    for n in 0..p.planets {
        let [de, di, rde, rdi] = compressions(p, s, n);
        d += (e.sp[n].force - p.sp.k_mean * de.max(0.0)) * rde;
        d += (e.pr[n].force - p.pr.k_mean * di.max(0.0)) * rdi;
    }
    d
}

/// Power into the system: motor `Mm·ωm` minus drum load `Md·ωd`, W.
pub fn net_power(e: &Eval<f64>) -> (f64, f64) {
    (e.motor_torque * e.omega_m, e.drum_load * e.omega_d)
}
