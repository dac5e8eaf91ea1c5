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
    peak: array<real, 4>,
}

/// Whether pair `j` (entered at `cycle − j`) of `mesh` is in the zone; false outside 0…3.
fn in_zone_now(mesh: MeshState, j: i32) -> bool {
    return j >= 0 && j < 4 && ((mesh.in_zone >> u32(j)) & 1u) == 1u;
}

/// Whether pair `jp` of `track` was in the zone and is not at `mesh`: its engagement ended.
fn engagement_ended(track: EngagementTrack, mesh: MeshState, jp: u32) -> bool {
    let was = ((track.in_zone >> jp) & 1u) == 1u;
    return was && !in_zone_now(mesh, i32(jp) + (mesh.cycle - track.cycle));
}

/// The track after `mesh`: its pairs in the zone, each with its peak carried over from the
/// pair it was at the last step end (if in the zone then) and its force now;
/// `EngagementTracker::update` after the ended engagements.
fn engagement_carry(track: EngagementTrack, mesh: MeshState) -> EngagementTrack {
    var before = track.peak;
    let force = mesh.pair_force;
    var out = EngagementTrack(mesh.cycle, mesh.in_zone, array<real, 4>(real(0), real(0), real(0), real(0)));
    let shift = mesh.cycle - track.cycle;
    for (var j = 0u; j < 4u; j++) {
        if (((mesh.in_zone >> j) & 1u) == 0u) {
            continue;
        }
        let jp = i32(j) - shift;
        var carried = real(0);
        if (jp >= 0 && jp < 4 && ((track.in_zone >> u32(jp)) & 1u) == 1u) {
            carried = before[jp];
        }
        out.peak[j] = max(carried, force[j]);
    }
    return out;
}
