//! Tooth load spectra and tooth damage from engagements (issue: fatigue library, items 2, 3).
//!
//! Every engagement of a tooth is one load cycle `0 → peak → 0` on its flank. Spectra count
//! the peaks per tooth on the mesh-force levels, as the cycle between the level of zero force
//! and the level of the peak (the cell a rainflow count of the pair force would put it in).
//! Damage uses the exact peaks: one pulsating bending cycle per engagement for sun and ring
//! teeth, one contact cycle per engagement for every flank; a planet tooth, loaded on its sun
//! flank and then on its ring flank, bends both ways: each sun-flank engagement pairs with the
//! tooth's next ring-flank engagement into one cycle of range `cF·(F_sun + F_ring)`, compared
//! with the pulsating S–N curve (the alternating bending of an idler gear, for which
//! ISO 6336-3 has its mean stress factor `Y_M`). An engagement left without its partner at
//! either end of the window counts as half a cycle of its own range, the residue convention
//! of ASTM E1049-85 §5.4.4.

use super::engagement::Engagement;
use super::histogram::Cell;
use super::levels::Levels;
use super::sn::ToothSn;
use crate::model::design::PlanetaryDesign;

/// A set of flanks whose engagements are counted together.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ToothGroup {
    Sun,
    PlanetSunFlank,
    PlanetRingFlank,
    Ring,
}

impl ToothGroup {
    pub const ALL: [ToothGroup; 4] = [
        ToothGroup::Sun,
        ToothGroup::PlanetSunFlank,
        ToothGroup::PlanetRingFlank,
        ToothGroup::Ring,
    ];

    /// `"sun"`, `"planet_sunflank"`, `"planet_ringflank"`, `"ring"`.
    pub fn name(self) -> &'static str {
        match self {
            ToothGroup::Sun => "sun",
            ToothGroup::PlanetSunFlank => "planet_sunflank",
            ToothGroup::PlanetRingFlank => "planet_ringflank",
            ToothGroup::Ring => "ring",
        }
    }

    /// Spectrum signal of the group pooled over its teeth (and planets): `tooth_<name>`.
    pub fn signal(self) -> String {
        format!("tooth_{}", self.name())
    }

    /// `clamped_tooth_<name>`.
    pub fn clamped_name(self) -> String {
        format!("clamped_{}", self.signal())
    }

    /// The flank of a planet group, `"sunflank"` or `"ringflank"` (`""` for sun and ring).
    fn flank(self) -> &'static str {
        match self {
            ToothGroup::PlanetSunFlank => "sunflank",
            ToothGroup::PlanetRingFlank => "ringflank",
            ToothGroup::Sun | ToothGroup::Ring => "",
        }
    }

    fn is_planet(self) -> bool {
        matches!(self, ToothGroup::PlanetSunFlank | ToothGroup::PlanetRingFlank)
    }
}

/// One tooth flank: group, planet 1…N (planet groups only) and tooth index 0…z−1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ToothId {
    pub group: ToothGroup,
    pub planet: Option<u32>,
    pub tooth: u32,
}

impl ToothId {
    /// Spectrum signal of this flank: `tooth_sun_3`, `tooth_planet_2_sunflank_5`, …
    pub fn signal(&self) -> String {
        match self.planet {
            Some(n) => format!("tooth_planet_{n}_{}_{}", self.group.flank(), self.tooth),
            None => format!("tooth_{}_{}", self.group.name(), self.tooth),
        }
    }
}

/// Tooth counts of the stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StageTeeth {
    pub zs: u32,
    pub zp: u32,
    pub zr: u32,
    pub planets: u32,
}

impl StageTeeth {
    pub fn new(d: &PlanetaryDesign) -> StageTeeth {
        StageTeeth {
            zs: d.zs,
            zp: d.zp,
            zr: d.zr,
            planets: d.n,
        }
    }

    /// Flanks of a group: `zs`, `N·zp`, `N·zp`, `zr`.
    pub fn flanks(&self, g: ToothGroup) -> usize {
        match g {
            ToothGroup::Sun => self.zs as usize,
            ToothGroup::PlanetSunFlank | ToothGroup::PlanetRingFlank => (self.planets * self.zp) as usize,
            ToothGroup::Ring => self.zr as usize,
        }
    }

    /// The flank at slot `slot` of group `g` (planet slots run `planet·zp + tooth`).
    fn id(&self, g: ToothGroup, slot: usize) -> ToothId {
        let slot = slot as u32;
        if g.is_planet() {
            ToothId {
                group: g,
                planet: Some(slot / self.zp + 1),
                tooth: slot % self.zp,
            }
        } else {
            ToothId {
                group: g,
                planet: None,
                tooth: slot,
            }
        }
    }
}

/// The cells of engagements counted per peak level (`counts[q]`), as cycles between the
/// zero-force level `zero` and `q`.
fn engagement_cells(counts: &[u64], zero: u32) -> impl Iterator<Item = Cell> + '_ {
    counts.iter().enumerate().filter(|(_, &c)| c > 0).map(move |(q, &c)| {
        let q = q as u32;
        Cell {
            range_level: q.abs_diff(zero),
            mean_level2: q + zero,
            halves: 2 * c,
        }
    })
}

/// Engagement counts per flank and peak level, for the four groups.
#[derive(Debug, Clone, PartialEq)]
pub struct ToothSpectra {
    pub levels: Levels,
    /// Level of zero force.
    zero: u32,
    teeth: StageTeeth,
    /// `counts[g][slot·L + q]`.
    counts: [Vec<u64>; 4],
    /// Peaks beyond `hi`, counted on the top level, per group.
    clamped: [u64; 4],
}

impl ToothSpectra {
    /// Empty spectra on the mesh-force `levels` (`lo ≤ 0`, so that zero force has a level).
    pub fn new(levels: Levels, teeth: StageTeeth) -> ToothSpectra {
        let l = levels.count() as usize;
        ToothSpectra {
            levels,
            zero: levels.quantise(0.0).level,
            teeth,
            counts: ToothGroup::ALL.map(|g| vec![0; teeth.flanks(g) * l]),
            clamped: [0; 4],
        }
    }

    fn add(&mut self, g: ToothGroup, slot: usize, peak: f64) {
        let q = self.levels.quantise(peak as f32);
        self.clamped[g as usize] += u64::from(q.clamped);
        self.counts[g as usize][slot * self.levels.count() as usize + q.level as usize] += 1;
    }

    /// Spectra from engagement counts per flank and level (`counts[g][slot·L + q]`) and the
    /// peaks above the range per group: what a GPU chunk counted.
    pub fn from_counts(levels: Levels, teeth: StageTeeth, counts: [Vec<u64>; 4], clamped: [u64; 4]) -> ToothSpectra {
        let l = levels.count() as usize;
        for g in ToothGroup::ALL {
            assert_eq!(counts[g as usize].len(), teeth.flanks(g) * l, "counts of {g:?}");
        }
        ToothSpectra {
            levels,
            zero: levels.quantise(0.0).level,
            teeth,
            counts,
            clamped,
        }
    }

    /// Peaks of group `g` above the range.
    pub fn clamped(&self, g: ToothGroup) -> u64 {
        self.clamped[g as usize]
    }

    /// The cells of every flank of group `g` that engaged, with its id (`run`'s per-tooth rows).
    pub fn per_tooth(&self, g: ToothGroup) -> impl Iterator<Item = (ToothId, Vec<Cell>)> + '_ {
        let l = self.levels.count() as usize;
        self.counts[g as usize]
            .chunks(l)
            .enumerate()
            .filter_map(move |(slot, counts)| {
                let cells: Vec<Cell> = engagement_cells(counts, self.zero).collect();
                (!cells.is_empty()).then(|| (self.teeth.id(g, slot), cells))
            })
    }

    /// The cells of group `g` pooled over its flanks (a study's per-gear spectra).
    pub fn pooled(&self, g: ToothGroup) -> Vec<Cell> {
        let l = self.levels.count() as usize;
        let mut sum = vec![0; l];
        for counts in self.counts[g as usize].chunks(l) {
            for (s, c) in sum.iter_mut().zip(counts) {
                *s += c;
            }
        }
        engagement_cells(&sum, self.zero).collect()
    }
}

/// The most damaged flank of a group: its Miner sum, tooth 0…z−1, planet 1…N (planet
/// groups; `None` for sun and ring teeth, which meet every planet).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorstTooth {
    pub damage: f64,
    pub tooth: u32,
    pub planet: Option<u32>,
}

/// Per-instance tooth damage: each the maximum over teeth and planets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToothDamageRecord {
    pub bending_sun: WorstTooth,
    pub bending_planet: WorstTooth,
    pub bending_ring: WorstTooth,
    pub contact_sun: WorstTooth,
    pub contact_planet_sunflank: WorstTooth,
    pub contact_planet_ringflank: WorstTooth,
    pub contact_ring: WorstTooth,
}

impl ToothDamageRecord {
    /// `(name, value)` with the column names `damage_<name>`, `damage_<name>_tooth`,
    /// `damage_<name>_planet`, `life_h_<name>`.
    pub fn columns(&self) -> [(&'static str, WorstTooth); 7] {
        [
            ("bending_sun", self.bending_sun),
            ("bending_planet", self.bending_planet),
            ("bending_ring", self.bending_ring),
            ("contact_sun", self.contact_sun),
            ("contact_planet_sunflank", self.contact_planet_sunflank),
            ("contact_planet_ringflank", self.contact_planet_ringflank),
            ("contact_ring", self.contact_ring),
        ]
    }
}

/// Miner sums per flank, by slot as in [`ToothSpectra`] (the GPU backend reads them back
/// into this form).
#[derive(Debug, Clone, PartialEq)]
pub struct ToothDamage {
    pub sn: ToothSn,
    /// Bending of sun, planet and ring teeth.
    pub bending_sun: Vec<f64>,
    pub bending_planet: Vec<f64>,
    pub bending_ring: Vec<f64>,
    /// Contact per group.
    pub contact: [Vec<f64>; 4],
    /// A planet tooth's last sun-flank peak still waiting for its ring-flank partner, N.
    pub pending_sun: Vec<Option<f64>>,
}

impl ToothDamage {
    fn new(sn: ToothSn, teeth: StageTeeth) -> ToothDamage {
        let planet = teeth.flanks(ToothGroup::PlanetSunFlank);
        ToothDamage {
            sn,
            bending_sun: vec![0.0; teeth.zs as usize],
            bending_planet: vec![0.0; planet],
            bending_ring: vec![0.0; teeth.zr as usize],
            contact: ToothGroup::ALL.map(|g| vec![0.0; teeth.flanks(g)]),
            pending_sun: vec![None; planet],
        }
    }

    fn contact(&mut self, g: ToothGroup, slot: usize, peak: f64) {
        self.contact[g as usize][slot] += self.sn.contact_damage(peak);
    }

    /// A planet tooth's sun-flank engagement: waits for its ring-flank partner (an earlier
    /// one still waiting had none: half a cycle).
    fn planet_sun_flank(&mut self, slot: usize, peak: f64) {
        if let Some(alone) = self.pending_sun[slot].replace(peak) {
            self.bending_planet[slot] += 0.5 * self.sn.bending_damage(alone);
        }
    }

    /// A planet tooth's ring-flank engagement: closes the reversed cycle with the waiting
    /// sun-flank peak, or counts half a cycle alone.
    fn planet_ring_flank(&mut self, slot: usize, peak: f64) {
        self.bending_planet[slot] += match self.pending_sun[slot].take() {
            Some(f_sun) => self.sn.reversed_bending_damage(f_sun, peak),
            None => 0.5 * self.sn.bending_damage(peak),
        };
    }

    /// Counts the sun-flank peaks still waiting as half cycles; the worst flank per column.
    pub fn finish(mut self, teeth: StageTeeth) -> ToothDamageRecord {
        for slot in 0..self.pending_sun.len() {
            if let Some(alone) = self.pending_sun[slot].take() {
                self.bending_planet[slot] += 0.5 * self.sn.bending_damage(alone);
            }
        }
        let worst = |g: ToothGroup, d: &[f64]| {
            let (slot, damage) = d
                .iter()
                .copied()
                .enumerate()
                .fold((0, 0.0), |best, (i, v)| if v > best.1 { (i, v) } else { best });
            let id = teeth.id(g, slot);
            WorstTooth {
                damage,
                tooth: id.tooth,
                planet: id.planet,
            }
        };
        let contact = |g: ToothGroup| worst(g, &self.contact[g as usize]);
        ToothDamageRecord {
            bending_sun: worst(ToothGroup::Sun, &self.bending_sun),
            bending_planet: worst(ToothGroup::PlanetSunFlank, &self.bending_planet),
            bending_ring: worst(ToothGroup::Ring, &self.bending_ring),
            contact_sun: contact(ToothGroup::Sun),
            contact_planet_sunflank: contact(ToothGroup::PlanetSunFlank),
            contact_planet_ringflank: contact(ToothGroup::PlanetRingFlank),
            contact_ring: contact(ToothGroup::Ring),
        }
    }
}

/// The engagements of one instance's window: spectra, and damage when tooth S–N data is given.
#[derive(Debug, Clone, PartialEq)]
pub struct ToothLoads {
    teeth: StageTeeth,
    spectra: ToothSpectra,
    damage: Option<ToothDamage>,
}

impl ToothLoads {
    pub fn new(levels: Levels, teeth: StageTeeth, sn: Option<ToothSn>) -> ToothLoads {
        ToothLoads {
            teeth,
            spectra: ToothSpectra::new(levels, teeth),
            damage: sn.map(|sn| ToothDamage::new(sn, teeth)),
        }
    }

    /// An engagement of planet `planet`'s (0-based) sun mesh: sun tooth `tooth1`, the planet's
    /// tooth `tooth2` on its sun flank.
    pub fn sun_planet(&mut self, planet: usize, e: &Engagement) {
        let (sun, flank) = (e.tooth1 as usize, planet * self.teeth.zp as usize + e.tooth2 as usize);
        self.spectra.add(ToothGroup::Sun, sun, e.peak);
        self.spectra.add(ToothGroup::PlanetSunFlank, flank, e.peak);
        if let Some(d) = &mut self.damage {
            d.bending_sun[sun] += d.sn.bending_damage(e.peak);
            d.contact(ToothGroup::Sun, sun, e.peak);
            d.contact(ToothGroup::PlanetSunFlank, flank, e.peak);
            d.planet_sun_flank(flank, e.peak);
        }
    }

    /// An engagement of planet `planet`'s (0-based) ring mesh: the planet's tooth `tooth1` on
    /// its ring flank, ring tooth `tooth2`.
    pub fn planet_ring(&mut self, planet: usize, e: &Engagement) {
        let (flank, ring) = (planet * self.teeth.zp as usize + e.tooth1 as usize, e.tooth2 as usize);
        self.spectra.add(ToothGroup::PlanetRingFlank, flank, e.peak);
        self.spectra.add(ToothGroup::Ring, ring, e.peak);
        if let Some(d) = &mut self.damage {
            d.bending_ring[ring] += d.sn.bending_damage(e.peak);
            d.contact(ToothGroup::PlanetRingFlank, flank, e.peak);
            d.contact(ToothGroup::Ring, ring, e.peak);
            d.planet_ring_flank(flank, e.peak);
        }
    }

    /// The spectra, and the damage record when S–N data was given.
    pub fn finish(self) -> (ToothSpectra, Option<ToothDamageRecord>) {
        let teeth = self.teeth;
        (self.spectra, self.damage.map(|d| d.finish(teeth)))
    }
}
