// CPU twin: src/fatigue/flanks.rs — tooth load spectra and tooth damage from engagements
// (issue: fatigue spectra, items 2 and 3). Every engagement counts one peak on its flank's
// row of the chunk's histogram (the host pools or lists the rows) and, with S–N data, adds
// its damage to the flank's Miner sums: pulsating bending of sun and ring teeth, contact of
// every flank, and the reversed bending of a planet tooth, whose sun-flank peak waits for the
// tooth's next ring-flank peak (negative: none waiting). The host ends the window: peaks still
// waiting count half a cycle, and the worst flank of each column is taken there.
//
// Flank slots of a group: sun teeth 0…zs−1, planet teeth `planet·zp + tooth`, ring teeth
// 0…zr−1. Groups in `ToothGroup::ALL` order: GROUP_SUN, GROUP_PLANET_SUN (planet sun
// flank), GROUP_PLANET_RING (planet ring flank), GROUP_RING.

/// What the tooth accounting of a chunk needs (part of `FatigueControl`).
struct ToothControl {
    sn: ToothSn,
    // The mesh-force levels the peaks are counted on.
    levels: Levels,
    // First histogram entry of the flank rows (row = `group_first + slot`, L entries each).
    hist_base: u32,
    // Entries of `flank_damage` per instance (0 without tooth damage).
    stride: u32,
    // 1: tooth damage is asked for.
    damage: u32,
    pad: u32,
}

/// Flank Miner sums of every instance, `ToothControl::stride` each (see `flank_sums`).
@group(0) @binding(10) var<storage, read_write> flank_damage: array<real>;

/// First flank of group `g` in a list of all four groups' flanks (zs, N·zp, N·zp, zr).
fn group_first(p: InstanceParams, g: u32) -> u32 {
    let planet_flanks = p.planets * p.zp;
    switch g {
        case GROUP_SUN: {
            return 0u;
        }
        case GROUP_PLANET_SUN: {
            return p.zs;
        }
        case GROUP_PLANET_RING: {
            return p.zs + planet_flanks;
        }
        default: {
            return p.zs + 2u * planet_flanks;
        }
    }
}

/// Where instance `i`'s Miner sums lie in `flank_damage`: bending of sun, planet and ring
/// teeth, contact of the four groups' flanks, then the waiting sun-flank peaks of the planet
/// teeth (`ToothDamage` field by field).
struct FlankSums {
    bending_sun: u32,
    bending_planet: u32,
    bending_ring: u32,
    contact: u32,
    pending_sun: u32,
}

fn flank_sums(tc: ToothControl, i: u32, p: InstanceParams) -> FlankSums {
    let base = i * tc.stride;
    let planet_flanks = p.planets * p.zp;
    let contact = base + p.zs + planet_flanks + p.zr;
    return FlankSums(
        base,
        base + p.zs,
        base + p.zs + planet_flanks,
        contact,
        contact + p.zs + 2u * planet_flanks + p.zr,
    );
}

/// Counts an engagement peak of flank `slot` of group `g`; 1 when the peak lay above the
/// range; `ToothSpectra::add`.
fn count_peak(tc: ToothControl, p: InstanceParams, g: u32, slot: u32, peak: real) -> u32 {
    let q = quantise(tc.levels, f32(peak));
    let row = group_first(p, g) + slot;
    atomicAdd(&histogram[tc.hist_base + row * tc.levels.count + q.level], 1u);
    return q.clamped;
}

/// An engagement of planet `planet`'s sun mesh of instance `i`: sun tooth `sun`, the planet's
/// tooth `tooth` on its sun flank, peak pair force `peak`, N; `ToothLoads::sun_planet`.
/// Returns the clamp counts of the sun and planet-sun-flank groups.
fn sun_planet_engagement(tc: ToothControl, i: u32, p: InstanceParams, planet: u32, sun: u32, tooth: u32, peak: real) -> vec2<u32> {
    let flank = planet * p.zp + tooth;
    let clamped = vec2<u32>(
        count_peak(tc, p, GROUP_SUN, sun, peak),
        count_peak(tc, p, GROUP_PLANET_SUN, flank, peak),
    );
    if (tc.damage == 0u) {
        return clamped;
    }
    let s = flank_sums(tc, i, p);
    let contact = contact_damage(tc.sn, peak);
    flank_damage[s.bending_sun + sun] += bending_damage(tc.sn, peak);
    flank_damage[s.contact + group_first(p, GROUP_SUN) + sun] += contact;
    flank_damage[s.contact + group_first(p, GROUP_PLANET_SUN) + flank] += contact;
    // `ToothDamage::planet_sun_flank`: an earlier peak still waiting had no partner.
    let alone = flank_damage[s.pending_sun + flank];
    if (alone >= real(0)) {
        flank_damage[s.bending_planet + flank] += real(0.5) * bending_damage(tc.sn, alone);
    }
    flank_damage[s.pending_sun + flank] = peak;
    return clamped;
}

/// An engagement of planet `planet`'s ring mesh of instance `i`: the planet's tooth `tooth` on
/// its ring flank, ring tooth `ring`, peak pair force `peak`, N; `ToothLoads::planet_ring`.
/// Returns the clamp counts of the planet-ring-flank and ring groups.
fn planet_ring_engagement(tc: ToothControl, i: u32, p: InstanceParams, planet: u32, tooth: u32, ring: u32, peak: real) -> vec2<u32> {
    let flank = planet * p.zp + tooth;
    let clamped = vec2<u32>(
        count_peak(tc, p, GROUP_PLANET_RING, flank, peak),
        count_peak(tc, p, GROUP_RING, ring, peak),
    );
    if (tc.damage == 0u) {
        return clamped;
    }
    let s = flank_sums(tc, i, p);
    let contact = contact_damage(tc.sn, peak);
    flank_damage[s.bending_ring + ring] += bending_damage(tc.sn, peak);
    flank_damage[s.contact + group_first(p, GROUP_PLANET_RING) + flank] += contact;
    flank_damage[s.contact + group_first(p, GROUP_RING) + ring] += contact;
    // `ToothDamage::planet_ring_flank`: the reversed cycle with the waiting sun-flank peak,
    // range cF·(F_sun + F_ring), or half a cycle alone.
    let f_sun = flank_damage[s.pending_sun + flank];
    if (f_sun >= real(0)) {
        flank_damage[s.bending_planet + flank] += bending_damage(tc.sn, f_sun + peak);
        flank_damage[s.pending_sun + flank] = real(-1);
    } else {
        flank_damage[s.bending_planet + flank] += real(0.5) * bending_damage(tc.sn, peak);
    }
    return clamped;
}
