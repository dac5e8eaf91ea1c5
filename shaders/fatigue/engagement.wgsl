// CPU twin: src/fatigue/engagement.rs — tooth engagements of one mesh (issue: fatigue spectra,
// item 2; MODEL.md §2, §3). Pair j of a mesh at cycle c entered the zone at cycle m = c − j;
// pairs are followed across step ends by m. An engagement runs while its pair is in the
// zone, whatever its contact does, and ends at the first step end with the pair out of the
// zone; its load is the largest end-of-step pair force meanwhile (back-side forces do not
// count). Mesh cycles are i32 here, as in `MeshState`.

/// The pairs of one mesh in the zone at the last step end, with their peaks so far;
/// `EngagementTracker`.
struct EngagementTrack {
    cycle: i32,
    // Bit j: pair j (entered at `cycle − j`) was in the zone.
    in_zone: u32,
    // Peak end-of-step force of pair j so far, N (≥ 0).
    peak: array<real, MAX_PAIRS>,
}

/// `bits` of pairs moved by `shift` places: bit j of the result is bit j − shift of `bits`,
/// nothing beyond pairs 0…3 (pair j at one step end was pair j − shift at the one before,
/// when the mesh advanced `shift` cycles in between).
fn shift_pairs(bits: u32, shift: i32) -> u32 {
    if (shift >= 4 || shift <= -4) {
        return 0u;
    }
    if (shift >= 0) {
        return (bits << u32(shift)) & 0xfu;
    }
    return bits >> u32(-shift);
}

/// The pairs of `track` (bit jp: entered at `track.cycle − jp`) that were in the zone and are
/// not at `mesh`: their engagements ended.
fn engagements_ended(track: EngagementTrack, mesh: MeshState) -> u32 {
    return track.in_zone & ~shift_pairs(mesh.in_zone, track.cycle - mesh.cycle);
}

/// The four values of `v` moved by `shift` places like `shift_pairs`, zeros shifted in.
fn shift_peaks(v: vec4<real>, shift: i32) -> vec4<real> {
    let z = real(0);
    switch shift {
        case 0: {
            return v;
        }
        case 1: {
            return vec4<real>(z, v.x, v.y, v.z);
        }
        case 2: {
            return vec4<real>(z, z, v.x, v.y);
        }
        case 3: {
            return vec4<real>(z, z, z, v.x);
        }
        case -1: {
            return vec4<real>(v.y, v.z, v.w, z);
        }
        case -2: {
            return vec4<real>(v.z, v.w, z, z);
        }
        case -3: {
            return vec4<real>(v.w, z, z, z);
        }
        default: {
            return vec4<real>(z);
        }
    }
}

/// Lane j true where bit j of `bits` is set.
fn pair_lanes(bits: u32) -> vec4<bool> {
    return (vec4<u32>(bits) & vec4<u32>(1u, 2u, 4u, 8u)) != vec4<u32>(0u);
}

/// The track after `mesh`: its pairs in the zone, each with its peak carried over from the
/// pair it was at the last step end (if in the zone then) and its force now;
/// `EngagementTracker::update` after the ended engagements. Vector operations, no loop.
fn engagement_carry(track: EngagementTrack, mesh: MeshState) -> EngagementTrack {
    let shift = mesh.cycle - track.cycle;
    let before = vec4<real>(track.peak[0], track.peak[1], track.peak[2], track.peak[3]);
    let zero = vec4<real>(real(0));
    let carried = select(zero, shift_peaks(before, shift), pair_lanes(shift_pairs(track.in_zone, shift)));
    let peak = select(zero, max(carried, mesh.pair_force), pair_lanes(mesh.in_zone));
    return EngagementTrack(mesh.cycle, mesh.in_zone, array<real, 4>(peak.x, peak.y, peak.z, peak.w));
}
