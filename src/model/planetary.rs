//! Geometry, kinematics and mesh phasing of the spur planetary stage (MODEL.md §2, §3, §6).

use super::design::PlanetaryDesign;

/// Most planets the fixed-size state holds.
pub const MAX_PLANETS: usize = 8;

/// Base radii, distribution radius and contact ratios of the stage, m (MODEL.md §3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// Base radii `rbi = m·zi·cos α / 2`, m.
    pub rbs: f64,
    pub rbp: f64,
    pub rbr: f64,
    /// Planet distribution radius `rc = m(zs + zp)/2`, m.
    pub rc: f64,
    /// Contact ratios, given or from the geometry.
    pub eps_sp: f64,
    pub eps_pr: f64,
}

impl Geometry {
    pub fn new(d: &PlanetaryDesign) -> Self {
        let half_cos = d.module * libm::cos(d.alpha) / 2.0;
        let (zs, zp, zr) = (d.zs as f64, d.zp as f64, d.zr as f64);
        Geometry {
            rbs: half_cos * zs,
            rbp: half_cos * zp,
            rbr: half_cos * zr,
            rc: d.module * (zs + zp) / 2.0,
            eps_sp: d.eps_sp.unwrap_or_else(|| contact_ratio_external(d)),
            eps_pr: d.eps_pr.unwrap_or_else(|| contact_ratio_internal(d)),
        }
    }
}

/// Base pitch `pb = π·m·cos α`, m.
fn base_pitch(d: &PlanetaryDesign) -> f64 {
    std::f64::consts::PI * d.module * libm::cos(d.alpha)
}

/// Sun–planet contact ratio with standard addenda (MODEL.md §2):
/// `ε = [√(ra1² − rb1²) + √(ra2² − rb2²) − rc·sin α]/pb`, tip radius `m·z/2 + m`.
pub fn contact_ratio_external(d: &PlanetaryDesign) -> f64 {
    let m = d.module;
    let path = |z: u32| {
        let r = m * z as f64 / 2.0;
        let (ra, rb) = (r + m, r * libm::cos(d.alpha));
        (ra * ra - rb * rb).sqrt()
    };
    let rc = m * (d.zs + d.zp) as f64 / 2.0;
    (path(d.zs) + path(d.zp) - rc * libm::sin(d.alpha)) / base_pitch(d)
}

/// Planet–ring contact ratio with standard addenda (MODEL.md §2):
/// `ε = [√(rap² − rbp²) − √(rar² − rbr²) + rc·sin α]/pb`, ring tip radius `m·zr/2 − m`.
pub fn contact_ratio_internal(d: &PlanetaryDesign) -> f64 {
    let m = d.module;
    let (rp, rr) = (m * d.zp as f64 / 2.0, m * d.zr as f64 / 2.0);
    let (rap, rbp) = (rp + m, rp * libm::cos(d.alpha));
    let (rar, rbr) = (rr - m, rr * libm::cos(d.alpha));
    let rc = m * (d.zs + d.zp) as f64 / 2.0;
    ((rap * rap - rbp * rbp).sqrt() - (rar * rar - rbr * rbr).sqrt() + rc * libm::sin(d.alpha)) / base_pitch(d)
}

/// Exact kinematic ratios of the rigid-body motion, `Θj = Kj·θc + qj` (MODEL.md §6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ratios {
    /// `Km = imp·(1 + zr/zs)`.
    pub km: f64,
    /// `Ks = 1 + zr/zs`.
    pub ks: f64,
    /// `Kp = 1 − zr/zp`.
    pub kp: f64,
}

impl Ratios {
    pub fn new(d: &PlanetaryDesign, i_mp: f64) -> Self {
        let ks = 1.0 + d.zr as f64 / d.zs as f64;
        Ratios {
            km: i_mp * ks,
            ks,
            kp: 1.0 - d.zr as f64 / d.zp as f64,
        }
    }
}

/// Phase and tooth offsets of planet n's two meshes (MODEL.md §3), from integer arithmetic
/// on `zs·(n−1)/N` and `−zr·(n−1)/N`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phasing {
    /// Sun mesh phase `γsn = frac(zs·(n−1)/N)`, mesh cycles.
    pub gamma_s: f64,
    /// Ring mesh phase `γrn = frac(−zr·(n−1)/N) + γrs`, mesh cycles.
    pub gamma_r: f64,
    /// Sun tooth offset at the sun mesh `floor(zs·(n−1)/N)`.
    pub sun_offset: i64,
    /// Ring tooth offset at the ring mesh `floor(−zr·(n−1)/N)`.
    pub ring_offset: i64,
    /// Planet tooth offset at the ring mesh `floor(zp/2)` (0 at the sun mesh).
    pub planet_ring_offset: i64,
}

impl Phasing {
    /// Phasing of planet `n` (0-based here: MODEL.md's n − 1).
    pub fn new(d: &PlanetaryDesign, n: u32) -> Self {
        let big_n = d.n as i64;
        let s = d.zs as i64 * n as i64;
        let r = -(d.zr as i64) * n as i64;
        let frac = |num: i64| num.rem_euclid(big_n) as f64 / big_n as f64;
        Phasing {
            gamma_s: frac(s),
            gamma_r: frac(r) + d.gamma_rs,
            sun_offset: s.div_euclid(big_n),
            ring_offset: r.div_euclid(big_n),
            planet_ring_offset: d.zp as i64 / 2,
        }
    }
}
