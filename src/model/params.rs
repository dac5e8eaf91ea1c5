//! Everything the right-hand side needs, derived once from a [`Design`] (MODEL.md §1–§6) and
//! rounded to the integration precision.

use super::design::{Design, StiffnessModel};
use super::load::Load;
use super::mesh::MeshLaw;
use super::motor::Motor;
use super::planetary::{Geometry, Phasing, Ratios, MAX_PLANETS};
use super::real::Real;
use super::teeth::{Teeth, ToothRecords};

/// Constants of the mechanics in the integration precision (MODEL.md §3, §4, §6).
#[derive(Debug, Clone, PartialEq)]
pub struct Mechanics<T> {
    pub i_mp: T,
    /// Kinematic ratios `Km`, `Ks`, `Kp` (MODEL.md §6).
    pub km: T,
    pub ks: T,
    pub kp: T,
    pub rbs: T,
    pub rbp: T,
    pub rbr: T,
    /// `rc·cos α`, taken as `rbs + rbp` (exact by MODEL.md §3).
    pub rc_cos: T,
    pub j_mpe: T,
    pub j_s: T,
    pub j_p: T,
    pub j_r: T,
    /// Carrier with the planets' masses, `Jc + N·mp·rc²`.
    pub j_carrier: T,
    pub j_d: T,
    pub k_mpe: T,
    pub c_mpe: T,
    pub k_pd: T,
    pub c_pd: T,
    pub k_ring: T,
    pub c_ring: T,
    /// `zs/2π`, `zp/2π`, `zr/2π`: rad → mesh cycles.
    pub zs_2pi: T,
    pub zp_2pi: T,
    pub zr_2pi: T,
    /// `2π/zr`: mesh cycles → carrier rad.
    pub two_pi_zr: T,
}

/// The drum load constants in the integration precision (MODEL.md §5); the hardness `h(t)`
/// itself is evaluated in f64 from [`Load`].
#[derive(Debug, Clone, PartialEq)]
pub struct LoadLaw<T> {
    pub m0: T,
    pub beta: T,
    pub omega_d0: T,
    /// `0.05·ωd0`, the floor of the speed factor.
    pub omega_floor: T,
    /// `M0·apick`.
    pub pick: T,
    pub n_pick: T,
    /// `zr` for reducing Φ's integer part before forming the drum angle.
    pub zr: i64,
}

/// Resolved parameters of one drive instance.
#[derive(Debug, Clone, PartialEq)]
pub struct Params<T> {
    /// The design these were derived from.
    pub design: Design,
    /// Time step, s.
    pub dt: f64,
    pub geometry: Geometry,
    pub ratios: Ratios,
    pub motor: Motor<T>,
    pub sp: MeshLaw<T>,
    pub pr: MeshLaw<T>,
    pub planets: usize,
    pub phasing: Vec<Phasing>,
    /// Mesh phases in the integration precision, mesh cycles.
    pub gamma_s: [T; MAX_PLANETS],
    pub gamma_r: [T; MAX_PLANETS],
    pub teeth: Teeth<T>,
    pub mech: Mechanics<T>,
    /// Load with pulses on the grid (f64).
    pub load: Load,
    pub load_law: LoadLaw<T>,
    /// Motor speed of the loaded steady state, rad/s; `None` when the base load exceeds the
    /// breakdown torque.
    pub steady_motor_speed: Option<f64>,
}

impl Params<f64> {
    /// Derives the parameters of `design` with tooth errors `records` and step `dt` (s).
    /// The design must have passed the scenario validation.
    pub fn new(design: &Design, records: &ToothRecords, dt: f64) -> Self {
        let g = &design.planetary;
        let sh = &design.shafts;
        let geometry = Geometry::new(g);
        let ratios = Ratios::new(g, sh.i_mp);
        let motor = Motor::new(&design.motor);
        let mean = g.stiffness == StiffnessModel::Mean;
        let sp = MeshLaw::new(
            geometry.eps_sp,
            g.k_sp,
            g.shape_a,
            g.tip_relief,
            g.zeta_m,
            (geometry.rbs, g.j_s),
            (geometry.rbp, g.j_p),
            g.backlash,
            mean,
        );
        let pr = MeshLaw::new(
            geometry.eps_pr,
            g.k_pr,
            g.shape_a,
            g.tip_relief,
            g.zeta_m,
            (geometry.rbp, g.j_p),
            (geometry.rbr, g.j_r),
            g.backlash,
            mean,
        );
        let planets = g.n as usize;
        let phasing: Vec<Phasing> = (0..g.n).map(|n| Phasing::new(g, n)).collect();
        let mut gamma_s = [0.0; MAX_PLANETS];
        let mut gamma_r = [0.0; MAX_PLANETS];
        for (n, ph) in phasing.iter().enumerate() {
            gamma_s[n] = ph.gamma_s;
            gamma_r[n] = ph.gamma_r;
        }
        let two_pi = std::f64::consts::TAU;
        let mech = Mechanics {
            i_mp: sh.i_mp,
            km: ratios.km,
            ks: ratios.ks,
            kp: ratios.kp,
            rbs: geometry.rbs,
            rbp: geometry.rbp,
            rbr: geometry.rbr,
            rc_cos: geometry.rbs + geometry.rbp,
            j_mpe: sh.j_mpe,
            j_s: g.j_s,
            j_p: g.j_p,
            j_r: g.j_r,
            j_carrier: g.j_c + planets as f64 * g.m_p * geometry.rc * geometry.rc,
            j_d: design.drum.j,
            k_mpe: sh.k_mpe,
            c_mpe: sh.c_mpe,
            k_pd: sh.k_pd,
            c_pd: sh.c_pd,
            k_ring: g.k_ring,
            c_ring: g.c_ring,
            zs_2pi: g.zs as f64 / two_pi,
            zp_2pi: g.zp as f64 / two_pi,
            zr_2pi: g.zr as f64 / two_pi,
            two_pi_zr: two_pi / g.zr as f64,
        };
        let steady_motor_speed = motor
            .steady_slip(design.load.m0 / ratios.km)
            .map(|s| motor.circuit.omega_s * (1.0 - s));
        // ωd0 only matters for β ≠ 0, where validation demands a steady state; without one the
        // synchronous drum speed stands in.
        let omega_d0 = steady_motor_speed.unwrap_or(motor.circuit.omega_s) / ratios.km;
        let load = Load::new(&design.load, omega_d0, dt);
        let load_law = LoadLaw {
            m0: design.load.m0,
            beta: design.load.beta,
            omega_d0,
            omega_floor: 0.05 * omega_d0,
            pick: design.load.m0 * design.load.a_pick,
            n_pick: design.load.n_pick as f64,
            zr: g.zr as i64,
        };
        Params {
            design: design.clone(),
            dt,
            geometry,
            ratios,
            motor,
            sp,
            pr,
            planets,
            phasing,
            gamma_s,
            gamma_r,
            teeth: Teeth::new(records),
            mech,
            load,
            load_law,
            steady_motor_speed,
        }
    }

    /// Rounds every per-stage constant to precision `T` (f64 → f64 is the identity).
    pub fn cast<T: Real>(&self) -> Params<T> {
        let m = &self.mech;
        let c = T::of;
        let l = &self.load_law;
        Params {
            design: self.design.clone(),
            dt: self.dt,
            geometry: self.geometry,
            ratios: self.ratios,
            motor: self.motor.cast(),
            sp: self.sp.cast(),
            pr: self.pr.cast(),
            planets: self.planets,
            phasing: self.phasing.clone(),
            gamma_s: self.gamma_s.map(c),
            gamma_r: self.gamma_r.map(c),
            teeth: self.teeth.cast(),
            mech: Mechanics {
                i_mp: c(m.i_mp),
                km: c(m.km),
                ks: c(m.ks),
                kp: c(m.kp),
                rbs: c(m.rbs),
                rbp: c(m.rbp),
                rbr: c(m.rbr),
                rc_cos: c(m.rc_cos),
                j_mpe: c(m.j_mpe),
                j_s: c(m.j_s),
                j_p: c(m.j_p),
                j_r: c(m.j_r),
                j_carrier: c(m.j_carrier),
                j_d: c(m.j_d),
                k_mpe: c(m.k_mpe),
                c_mpe: c(m.c_mpe),
                k_pd: c(m.k_pd),
                c_pd: c(m.c_pd),
                k_ring: c(m.k_ring),
                c_ring: c(m.c_ring),
                zs_2pi: c(m.zs_2pi),
                zp_2pi: c(m.zp_2pi),
                zr_2pi: c(m.zr_2pi),
                two_pi_zr: c(m.two_pi_zr),
            },
            load: self.load.clone(),
            load_law: LoadLaw {
                m0: c(l.m0),
                beta: c(l.beta),
                omega_d0: c(l.omega_d0),
                omega_floor: c(l.omega_floor),
                pick: c(l.pick),
                n_pick: c(l.n_pick),
                zr: l.zr,
            },
            steady_motor_speed: self.steady_motor_speed,
        }
    }

    /// Nominal static mesh force `M0/((1 + zr/zs)·N·rbs)`, N (MODEL.md §7; the dynamic
    /// factor's denominator).
    pub fn static_mesh_force(&self) -> f64 {
        self.load_law.m0 / (self.ratios.ks * self.planets as f64 * self.geometry.rbs)
    }

    /// Static compression `F0/k̄` of the softer mesh, m: the static mesh force over the
    /// smaller mean mesh stiffness (baseline 23 µm: 55.4 kN over 2.4e9 N/m). The default divergence bound is
    /// a multiple of it ([`crate::integration::default_max_compression`]).
    pub fn static_compression(&self) -> f64 {
        self.static_mesh_force() / self.sp.k_mean.f64().min(self.pr.k_mean.f64())
    }
}
