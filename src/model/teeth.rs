//! Per-tooth profile-error records (MODEL.md §2, §3) and the tables each mesh reads.
//!
//! A planet tooth meets the sun on one flank and the ring on the other: it has two form
//! records (sun flank, ring flank) and one pitch deviation, which enters the ring mesh with
//! the opposite sign.

use super::design::{Design, Flank, Gear};
use super::mesh::ToothError;
use super::real::Real;

/// One tooth's error record `(f_pt, f_fα, φ)`: m, m, rad.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ToothRecord {
    pub f_pt: f64,
    pub f_fa: f64,
    pub phi: f64,
}

/// One planet tooth: shared pitch deviation, a form record per flank.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlanetToothRecord {
    pub f_pt: f64,
    pub f_fa_sun: f64,
    pub phi_sun: f64,
    pub f_fa_ring: f64,
    pub phi_ring: f64,
}

/// Error records of every tooth of the stage, teeth numbered in the order they come into mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct ToothRecords {
    pub sun: Vec<ToothRecord>,
    pub ring: Vec<ToothRecord>,
    /// `planets[n][t]`, n = 0 … N−1.
    pub planets: Vec<Vec<PlanetToothRecord>>,
}

impl ToothRecords {
    /// The scenario's records: its defaults on every tooth and flank, then its overrides
    /// (indices validated by the scenario module).
    pub fn from_design(d: &Design) -> Self {
        let e = &d.errors;
        let g = &d.planetary;
        let base = ToothRecord {
            f_pt: e.f_pt,
            f_fa: e.f_fa,
            phi: e.phi,
        };
        let planet = PlanetToothRecord {
            f_pt: e.f_pt,
            f_fa_sun: e.f_fa,
            phi_sun: e.phi,
            f_fa_ring: e.f_fa,
            phi_ring: e.phi,
        };
        let mut r = ToothRecords {
            sun: vec![base; g.zs as usize],
            ring: vec![base; g.zr as usize],
            planets: vec![vec![planet; g.zp as usize]; g.n as usize],
        };
        for o in &e.tooth {
            let t = o.tooth as usize;
            match o.gear {
                Gear::Sun | Gear::Ring => {
                    let rec = if o.gear == Gear::Sun {
                        &mut r.sun[t]
                    } else {
                        &mut r.ring[t]
                    };
                    rec.f_pt = o.f_pt.unwrap_or(rec.f_pt);
                    rec.f_fa = o.f_fa.unwrap_or(rec.f_fa);
                    rec.phi = o.phi.unwrap_or(rec.phi);
                }
                Gear::Planet => {
                    let n = o.planet.expect("validated: planet overrides name the planet") as usize - 1;
                    let rec = &mut r.planets[n][t];
                    rec.f_pt = o.f_pt.unwrap_or(rec.f_pt);
                    let (fa, phi) = match o.flank {
                        Some(Flank::Ring) => (&mut rec.f_fa_ring, &mut rec.phi_ring),
                        _ => (&mut rec.f_fa_sun, &mut rec.phi_sun),
                    };
                    *fa = o.f_fa.unwrap_or(*fa);
                    *phi = o.phi.unwrap_or(*phi);
                    if o.flank.is_none() {
                        rec.f_fa_ring = o.f_fa.unwrap_or(rec.f_fa_ring);
                        rec.phi_ring = o.phi.unwrap_or(rec.phi_ring);
                    }
                }
            }
        }
        r
    }

    /// Whether every record is zero (no profile error at all).
    pub fn all_zero(&self) -> bool {
        let z = |r: &ToothRecord| r.f_pt == 0.0 && r.f_fa == 0.0;
        self.sun.iter().all(z)
            && self.ring.iter().all(z)
            && self
                .planets
                .iter()
                .flatten()
                .all(|p| p.f_pt == 0.0 && p.f_fa_sun == 0.0 && p.f_fa_ring == 0.0)
    }
}

/// Error tables as the meshes read them.
#[derive(Debug, Clone, PartialEq)]
pub struct Teeth<T> {
    pub sun: Vec<ToothError<T>>,
    pub ring: Vec<ToothError<T>>,
    /// Planet n's teeth as they enter its sun mesh.
    pub planet_sun: Vec<Vec<ToothError<T>>>,
    /// Planet n's teeth as they enter its ring mesh (pitch deviation negated).
    pub planet_ring: Vec<Vec<ToothError<T>>>,
}

impl Teeth<f64> {
    pub fn new(r: &ToothRecords) -> Self {
        let plain = |v: &[ToothRecord]| v.iter().map(|t| ToothError::new(t.f_pt, t.f_fa, t.phi)).collect();
        Teeth {
            sun: plain(&r.sun),
            ring: plain(&r.ring),
            planet_sun: r
                .planets
                .iter()
                .map(|p| {
                    p.iter()
                        .map(|t| ToothError::new(t.f_pt, t.f_fa_sun, t.phi_sun))
                        .collect()
                })
                .collect(),
            planet_ring: r
                .planets
                .iter()
                .map(|p| {
                    p.iter()
                        .map(|t| ToothError::new(-t.f_pt, t.f_fa_ring, t.phi_ring))
                        .collect()
                })
                .collect(),
        }
    }

    pub fn cast<T: Real>(&self) -> Teeth<T> {
        let c = |v: &[ToothError<f64>]| v.iter().map(|t| t.cast()).collect();
        Teeth {
            sun: c(&self.sun),
            ring: c(&self.ring),
            planet_sun: self.planet_sun.iter().map(|p| c(p)).collect(),
            planet_ring: self.planet_ring.iter().map(|p| c(p)).collect(),
        }
    }
}
