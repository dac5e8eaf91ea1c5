//! Tooth engagements of one mesh: which teeth a pair carries, and the peak pair force while
//! the pair is in the contact zone (issue: fatigue library, item 2; MODEL.md §2, §3).
//!
//! Pair `j` of a mesh at cycle `c` entered the zone at cycle `m = c − j` and carries tooth
//! `(m + offset) mod z` of each gear. Pairs are followed across step ends by `m`: an
//! engagement runs while its pair is in the zone, whatever its contact does (a separation
//! followed by re-contact stays one engagement), and ends at the first step end at which the
//! pair is out of the zone. Its load is the largest end-of-step pair force meanwhile
//! (back-side forces, negative, load the other flank and are not counted). A mesh turning
//! back far enough to push a pair out at the zone's entry ends that engagement too; should
//! the pair come back, it engages anew.

use crate::model::design::PlanetaryDesign;
use crate::model::mesh::{MeshState, MAX_PAIRS};
use crate::model::planetary::Phasing;
use crate::model::real::Real;

/// Tooth counts and tooth offsets of a mesh's two gears (gear 1 drives).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MeshTeeth {
    pub z1: u32,
    pub offset1: i64,
    pub z2: u32,
    pub offset2: i64,
}

impl MeshTeeth {
    /// Sun (gear 1) and planet (gear 2) at a planet's sun mesh (MODEL.md §3).
    pub fn sun_planet(d: &PlanetaryDesign, ph: &Phasing) -> MeshTeeth {
        MeshTeeth {
            z1: d.zs,
            offset1: ph.sun_offset,
            z2: d.zp,
            offset2: 0,
        }
    }

    /// Planet (gear 1) and ring (gear 2) at a planet's ring mesh (MODEL.md §3).
    pub fn planet_ring(d: &PlanetaryDesign, ph: &Phasing) -> MeshTeeth {
        MeshTeeth {
            z1: d.zp,
            offset1: ph.planet_ring_offset,
            z2: d.zr,
            offset2: ph.ring_offset,
        }
    }

    /// The teeth `((m + offset1) mod z1, (m + offset2) mod z2)` of the pair that entered the
    /// zone at cycle `m`.
    pub fn teeth(&self, m: i64) -> (u32, u32) {
        let tooth = |offset: i64, z: u32| (m + offset).rem_euclid(i64::from(z)) as u32;
        (tooth(self.offset1, self.z1), tooth(self.offset2, self.z2))
    }
}

/// One finished engagement: the two teeth and the peak pair force, N.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Engagement {
    pub tooth1: u32,
    pub tooth2: u32,
    pub peak: f64,
}

/// The pairs of one mesh in the zone at the last step end, with their peaks so far.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngagementTracker {
    teeth: MeshTeeth,
    /// Mesh cycle at the last step end.
    cycle: i64,
    /// Bit j: pair j (entered at `cycle − j`) was in the zone.
    in_zone: u8,
    /// Peak end-of-step force of pair j so far, N (≥ 0).
    peak: [f64; MAX_PAIRS],
}

impl EngagementTracker {
    /// Nothing in the zone yet.
    pub fn new(teeth: MeshTeeth) -> EngagementTracker {
        EngagementTracker {
            teeth,
            cycle: 0,
            in_zone: 0,
            peak: [0.0; MAX_PAIRS],
        }
    }

    /// Takes a mesh's state at a step end (its `cycle` and `in_zone`) and its pair forces
    /// (`pair_force[j]` of pair j, 0 outside the zone or contact), calling `ended` for each
    /// pair that was in the zone at the previous step end and is not now.
    #[inline]
    pub fn update<T: Real>(
        &mut self,
        mesh: &MeshState<T>,
        pair_force: &[T; MAX_PAIRS],
        mut ended: impl FnMut(Engagement),
    ) {
        let shift = mesh.cycle.wrapping_sub(self.cycle);
        let now = |j: i64| (0..MAX_PAIRS as i64).contains(&j) && mesh.in_zone >> j & 1 == 1;
        for jp in (0..MAX_PAIRS).filter(|&jp| self.in_zone >> jp & 1 == 1) {
            if !now(jp as i64 + shift) {
                let (tooth1, tooth2) = self.teeth.teeth(self.cycle - jp as i64);
                ended(Engagement {
                    tooth1,
                    tooth2,
                    peak: self.peak[jp],
                });
            }
        }
        let mut peak = [0.0; MAX_PAIRS];
        for (j, p) in peak.iter_mut().enumerate().filter(|&(j, _)| mesh.in_zone >> j & 1 == 1) {
            let jp = j as i64 - shift;
            let before = (0..MAX_PAIRS as i64).contains(&jp) && self.in_zone >> jp & 1 == 1;
            let carried = if before { self.peak[jp as usize] } else { 0.0 };
            *p = carried.max(pair_force[j].f64());
        }
        self.cycle = mesh.cycle;
        self.in_zone = mesh.in_zone;
        self.peak = peak;
    }
}
