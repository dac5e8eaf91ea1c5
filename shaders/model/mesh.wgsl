// CPU twin: src/model/mesh.rs — one parallel-axis gear mesh with time-varying stiffness,
// profile error, loss of contact and optional backlash (MODEL.md §2). A mesh is evaluated at
// its mesh position (an integer cycle and a small fraction, MODEL.md §6), its rigid
// line-of-action compression δ and rate δ̇. The per-pair forces feed the tooth spectra.

/// One tooth's profile error `e(ξ) = pt + a·sin(2πξ) + b·cos(2πξ)` (MODEL.md §2), m.
struct ToothError {
    pt: real,
    a: real,
    b: real,
}

/// Every instance's tooth tables, one after the other (`InstanceParams::teeth_base`).
@group(0) @binding(1) var<storage, read> teeth: array<ToothError>;

/// `e(ξ)` from `sin(2πξ)` and `cos(2πξ)`; `ToothError::at`.
fn tooth_error_at(t: ToothError, s: real, c: real) -> real {
    return t.pt + t.a * s + t.b * c;
}

/// Single-pair stiffness `kp(ξ) = k̂·(1 − a(2ξ − 1)²)·r(ξ)`, N/m, for ξ in [0, 1);
/// `MeshLaw::pair_stiffness`.
fn pair_stiffness(law: MeshLaw, xi: real) -> real {
    let x = real(2) * xi - real(1);
    let k = law.k_hat * (real(1) - law.shape_a * x * x);
    if (law.relief > real(0)) {
        let ramp = min(min(xi / law.relief, (real(1) - xi) / law.relief), real(1));
        return k * ramp;
    }
    return k;
}

/// A mesh's result at one instant; `MeshState`.
struct MeshState {
    // Mesh force F = Σ Fj, N.
    force: real,
    // Rigid compression δ, m.
    compression: real,
    // floor(u): the cycle in which pair 0 entered the zone.
    cycle: i32,
    // Bit j: pair j in the zone (ξj < 1); bit j: pair j in contact (δj > 0).
    in_zone: u32,
    contact: u32,
    // Force of pair j, N (zero outside the zone; the mean-stiffness variant shares F in
    // proportion to the pairs' stiffnesses). A vector written by `with_pair`, never indexed
    // here: an indexed array would make the driver keep every evaluation's meshes in memory.
    pair_force: vec4<real>,
}

/// Where a mesh is: Φ's integer part, the small part `frac(Φ) + local + γ`, and the first
/// entries of the two gears' tooth tables with their tooth offsets at this mesh;
/// `MeshPosition` plus the tables `evaluate` takes as slices.
struct MeshPosition {
    phi_int: i32,
    small: real,
    base1: u32,
    count1: u32,
    offset1: i32,
    base2: u32,
    count2: u32,
    offset2: i32,
}

/// Non-negative remainder of `a` modulo `b > 0`.
fn rem_euclid(a: i32, b: u32) -> u32 {
    let r = a % i32(b);
    return u32(select(r, r + i32(b), r < 0));
}

/// Evaluates one mesh (MODEL.md §2): pairs `j = 0 … ceil(ε) − 1` at `ξj = (frac(u) + j)/ε`,
/// pair j carrying tooth `(floor(u) − j + offset) mod z` of each gear; `evaluate`.
fn evaluate_mesh(law: MeshLaw, pos: MeshPosition, delta: real, delta_rate: real) -> MeshState {
    let fl = floor(pos.small);
    let frac = pos.small - fl;
    let cycle = pos.phi_int + i32(fl);
    var out = MeshState(real(0), delta, cycle, 0u, 0u, vec4<real>(real(0)));
    // Mean-stiffness variant: stiffness-weighted error of the pairs in the zone.
    var k_sum = real(0);
    var ke_sum = real(0);
    for (var j = 0u; j < law.pairs; j++) {
        let xi = (frac + real(j)) * law.inv_eps;
        if (xi >= real(1)) {
            break;
        }
        out.in_zone |= 1u << j;
        let m = cycle - i32(j);
        let t1 = teeth[pos.base1 + rem_euclid(m + pos.offset1, pos.count1)];
        let t2 = teeth[pos.base2 + rem_euclid(m + pos.offset2, pos.count2)];
        let sc = sin_cos_turns(xi);
        let e = tooth_error_at(t1, sc.x, sc.y) + tooth_error_at(t2, sc.x, sc.y);
        let kp = pair_stiffness(law, xi);
        let dj = delta - e;
        if (dj > real(0)) {
            out.contact |= 1u << j;
        }
        if (law.mean_variant != 0u) {
            k_sum += kp;
            ke_sum += kp * e;
            out.pair_force = with_pair(out.pair_force, j, kp);
        } else {
            let f = contact_force(kp, kp * law.c_over_k, dj, delta_rate, law);
            out.pair_force = with_pair(out.pair_force, j, f);
            out.force += f;
        }
    }
    if (law.mean_variant != 0u) {
        let e_bar = ke_sum / k_sum;
        out.force = contact_force(law.k_mean, law.c_mesh, delta - e_bar, delta_rate, law);
        out.pair_force *= out.force / k_sum;
    }
    return out;
}

/// `v` with component `j` (0…3) set to `value`, by selection rather than indexing.
fn with_pair(v: vec4<real>, j: u32, value: real) -> vec4<real> {
    return select(v, vec4<real>(value), vec4<u32>(0u, 1u, 2u, 3u) == vec4<u32>(j));
}

/// Force of one contact of stiffness `k` and damping `c` at deformation `d` (MODEL.md §2):
/// `max(0, k·d + c·δ̇)` when `d > 0`; with the law's backlash `b`, `min(0, k·(d + b) + c·δ̇)`
/// when `d + b < 0`; else zero; `contact_force`.
fn contact_force(k: real, c: real, d: real, rate: real, law: MeshLaw) -> real {
    if (d > real(0)) {
        return max(k * d + c * rate, real(0));
    }
    if (law.has_backlash != 0u && d + law.backlash < real(0)) {
        return min(k * (d + law.backlash) + c * rate, real(0));
    }
    return real(0);
}
