// CPU twin: src/fatigue/record.rs — one instance's fatigue accumulators, fed with every
// end-of-step state (issue: fatigue spectra, items 1–3 and 5). Rainflow counts take the
// states `n_from ..= n_to` of the fatigue window; engagement trackers take every state from
// the first on, and an engagement counts when it ends at a state `n_from < n ≤ n_to`.
//
// Signals, in `Signal::all` order: sun–planet mesh forces of planets 0…N−1, planet–ring
// forces, the sun-shaft torque Ts, the drum-shaft torque Tc. Per instance the device keeps
// only the residue stacks (`stacks`), the engagement tracks, clamp counts and shaft damage
// (`FatigueAcc`) and the flank Miner sums (`flank_damage`); cycle and engagement counts are
// summed over the chunk in `histogram`.

/// What fatigue counts, for the whole chunk (the uniform buffer; read by pipelines with
/// `FATIGUE` only).
struct FatigueControl {
    mesh: Levels,
    sun_shaft: Levels,
    drum_shaft: Levels,
    teeth: ToothControl,
    // 2N + 2.
    signals: u32,
    // Words of one residue stack: 2L levels, four per word.
    stack_words: u32,
    // Histogram cells of one rainflow signal, L(L − 1)/2.
    cells: u32,
    shaft_damage: u32,
    // The fatigue window, state indices.
    n_from: u32,
    n_to: u32,
    pad0: u32,
    pad1: u32,
}

/// One instance's fatigue state between dispatches; `InstanceFatigue` less what lives in the
/// other buffers.
struct FatigueAcc {
    // Miner sums of the sun and drum shafts' closed cycles (the host adds the residue's).
    shaft_damage: array<real, 2>,
    tracks_sp: array<EngagementTrack, MAX_PLANETS>,
    tracks_pr: array<EngagementTrack, MAX_PLANETS>,
    // Points in each signal's residue stack.
    residue_len: array<u32, MAX_SIGNALS>,
    // Samples outside the range, per signal; peaks above it, per tooth group.
    clamped: array<u32, MAX_SIGNALS>,
    tooth_clamped: array<u32, TOOTH_GROUPS>,
}

@group(0) @binding(7) var<uniform> fatigue_control: FatigueControl;
@group(0) @binding(9) var<storage, read_write> fatigue: array<FatigueAcc>;

/// Counts sample `x` of signal `s` of instance `i` on `levels`, returning the damage of the
/// cycles it closed (from `cell_damage[table ..]`, `NO_TABLE`: none); `RainflowCounter::record`.
fn count_sample(fa: ptr<function, FatigueAcc>, i: u32, s: u32, levels: Levels, x: real, table: u32) -> real {
    let c = fatigue_control;
    let q = quantise(levels, f32(x));
    (*fa).clamped[s] += q.clamped;
    let base = (i * c.signals + s) * c.stack_words;
    let pushed = rainflow_push(base, (*fa).residue_len[s], q.level, s * c.cells, table);
    (*fa).residue_len[s] = pushed.len;
    return pushed.damage;
}

/// Follows planet `k`'s sun mesh to state `mesh`, counting the engagements that ended when
/// `counts`.
fn track_sun_planet(fa: ptr<function, FatigueAcc>, i: u32, p: InstanceParams, k: u32, mesh: MeshState, counts: bool) {
    let track = (*fa).tracks_sp[k];
    var peak = track.peak;
    var sun_offset = p.sun_offset;
    var ended = select(0u, engagements_ended(track, mesh), counts);
    loop {
        if (ended == 0u) {
            break;
        }
        let jp = firstTrailingBit(ended);
        ended &= ended - 1u;
        let m = track.cycle - i32(jp);
        let sun = rem_euclid(m + sun_offset[k], p.zs);
        let clamped = sun_planet_engagement(fatigue_control.teeth, i, p, k, sun, rem_euclid(m, p.zp), peak[jp]);
        (*fa).tooth_clamped[GROUP_SUN] += clamped.x;
        (*fa).tooth_clamped[GROUP_PLANET_SUN] += clamped.y;
    }
    (*fa).tracks_sp[k] = engagement_carry(track, mesh);
}

/// Follows planet `k`'s ring mesh to state `mesh`, counting the engagements that ended when
/// `counts`.
fn track_planet_ring(fa: ptr<function, FatigueAcc>, i: u32, p: InstanceParams, k: u32, mesh: MeshState, counts: bool) {
    let track = (*fa).tracks_pr[k];
    var peak = track.peak;
    var ring_offset = p.ring_offset;
    var ended = select(0u, engagements_ended(track, mesh), counts);
    loop {
        if (ended == 0u) {
            break;
        }
        let jp = firstTrailingBit(ended);
        ended &= ended - 1u;
        let m = track.cycle - i32(jp);
        let tooth = rem_euclid(m + p.planet_ring_offset, p.zp);
        let ring = rem_euclid(m + ring_offset[k], p.zr);
        let clamped = planet_ring_engagement(fatigue_control.teeth, i, p, k, tooth, ring, peak[jp]);
        (*fa).tooth_clamped[GROUP_PLANET_RING] += clamped.x;
        (*fa).tooth_clamped[GROUP_RING] += clamped.y;
    }
    (*fa).tracks_pr[k] = engagement_carry(track, mesh);
}

/// Takes the state at index `n` (0 = initial; every state in order), observed as `o` with its
/// meshes in `e`; `InstanceFatigue::record`. Loop passes: the planet loops 2(N + 1), per
/// planet two loops over the ended engagements (at most 4, plus one), and one per sample plus
/// one per closed cycle.
fn record_fatigue(fa: ptr<function, FatigueAcc>, i: u32, n: u32, p: InstanceParams, o: Observed, e: Eval) {
    let c = fatigue_control;
    if (n > c.n_to) {
        return;
    }
    let counts = n > c.n_from;
    var sp = e.sp;
    var pr = e.pr;
    for (var k = 0u; k < p.planets; k++) {
        track_sun_planet(fa, i, p, k, sp[k], counts);
        track_planet_ring(fa, i, p, k, pr[k], counts);
    }
    if (n < c.n_from) {
        return;
    }
    for (var k = 0u; k < p.planets; k++) {
        count_sample(fa, i, k, c.mesh, sp[k].force, NO_TABLE);
        count_sample(fa, i, p.planets + k, c.mesh, pr[k].force, NO_TABLE);
    }
    let sun_table = select(NO_TABLE, 0u, c.shaft_damage != 0u);
    let drum_table = select(NO_TABLE, c.cells, c.shaft_damage != 0u);
    (*fa).shaft_damage[0] += count_sample(fa, i, 2u * p.planets, c.sun_shaft, o.sun_torque, sun_table);
    (*fa).shaft_damage[1] += count_sample(fa, i, 2u * p.planets + 1u, c.drum_shaft, o.carrier_torque, drum_table);
}
