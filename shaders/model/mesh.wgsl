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

// Contact sides a pair (or, in the mean-stiffness variant, the mesh) is held on over a
// sub-step (MODEL.md §10); `side` in src/model/mesh.rs.
const SIDE_FREE: u32 = 0u;
const SIDE_FRONT: u32 = 1u;
const SIDE_FRONT_CLAMPED: u32 = 2u;
const SIDE_BACK: u32 = 3u;
const SIDE_BACK_CLAMPED: u32 = 4u;

// Bits of a mesh's exit mask; `exit` in src/model/mesh.rs. Pair j's contact test is bit
// 4 << 2j, its clamp bit 8 << 2j.
const EXIT_UP: u32 = 1u;
const EXIT_DOWN: u32 = 2u;

/// The branch of one mesh's force law held over a sub-step; `MeshBranch`. `sides` packs pair
/// j's side into bits 8j … 8j + 7 (in the mean-stiffness variant pair 0's is the mesh's).
struct MeshBranch {
    cycle: i32,
    sides: u32,
    lo: real,
    hi: real,
}

/// Pair j's side in a packed `sides`.
fn side_of(sides: u32, j: u32) -> u32 {
    return (sides >> (8u * j)) & 0xffu;
}

/// One break of the position's fraction in [0, 1) folded into the segment `[lo, hi)` around
/// `x`; `MeshLaw::segment_at`'s loop body.
fn fold_break(seg: vec2<real>, b: real, x: real) -> vec2<real> {
    var out = seg;
    if (b <= x && b > out.x) {
        out.x = b;
    }
    if (b > x && b < out.y) {
        out.y = b;
    }
    return out;
}

/// The segment `[lo, hi)` of the position's fraction `x` in [0, 1) between two consecutive
/// breaks: 0, 1, each pair's zone exit `ε − j` and relief corners `ξr·ε − j`, `(1 − ξr)·ε − j`;
/// `MeshLaw::segment_at`.
fn segment_at(law: MeshLaw, x: real) -> vec2<real> {
    // ε = 1/(1/ε): the shader's law has no ε of its own; a break a rounding away from the
    // CPU's moves an exit by a rounding.
    let eps = real(1) / law.inv_eps;
    var seg = vec2<real>(real(0), real(1));
    for (var j = 0u; j < law.pairs; j++) {
        let jj = real(j);
        seg = fold_break(seg, eps - jj, x);
        if (law.relief > real(0)) {
            seg = fold_break(seg, law.relief * eps - jj, x);
            seg = fold_break(seg, (real(1) - law.relief) * eps - jj, x);
        }
    }
    return seg;
}

/// Pair j's shape on a segment with midpoint `mid`: 0 outside the zone, 1 flat, 2 rising
/// relief ramp ξ/ξr, 3 falling (1 − ξ)/ξr; `MeshLaw::pair_shape`.
fn pair_shape(law: MeshLaw, mid: real, j: u32) -> u32 {
    let xm = (mid + real(j)) * law.inv_eps;
    if (xm >= real(1)) {
        return 0u;
    }
    if (law.relief <= real(0)) {
        return 1u;
    }
    if (xm < law.relief) {
        return 2u;
    }
    if (xm > real(1) - law.relief) {
        return 3u;
    }
    return 1u;
}

/// Single-pair stiffness on a held relief ramp; `MeshLaw::pair_stiffness_on`.
fn pair_stiffness_on(law: MeshLaw, xi: real, shape: u32) -> real {
    let x = real(2) * xi - real(1);
    let k = law.k_hat * (real(1) - law.shape_a * x * x);
    if (shape == 2u) {
        return k * (xi / law.relief);
    }
    if (shape == 3u) {
        return k * ((real(1) - xi) / law.relief);
    }
    return k;
}

/// The contact side the state is on; `natural_side`.
fn natural_side(d: real, front: real, back: real, law: MeshLaw) -> u32 {
    if (d > real(0)) {
        return select(SIDE_FRONT_CLAMPED, SIDE_FRONT, front > real(0));
    }
    if (law.has_backlash != 0u && d + law.backlash < real(0)) {
        return select(SIDE_BACK_CLAMPED, SIDE_BACK, back < real(0));
    }
    return SIDE_FREE;
}

/// Exit function `which` (0: contact, 1: clamp) of a contact held on `held`: `(g, left)` as
/// `(x, y != 0)`; `side_exits`.
fn side_exit(held: u32, which: u32, d: real, front: real, back: real, law: MeshLaw) -> vec2<real> {
    let b = law.backlash;
    var g: real;
    var left: bool;
    if (held == SIDE_FRONT) {
        g = select(-d, -front, which == 1u);
        left = select(d <= real(0), front <= real(0), which == 1u);
    } else if (held == SIDE_FRONT_CLAMPED) {
        g = select(-d, front, which == 1u);
        left = select(d <= real(0), front > real(0), which == 1u);
    } else if (held == SIDE_BACK) {
        g = select(d + b, back, which == 1u);
        left = select(d + b >= real(0), back >= real(0), which == 1u);
    } else if (held == SIDE_BACK_CLAMPED) {
        g = select(d + b, -back, which == 1u);
        left = select(d + b >= real(0), back < real(0), which == 1u);
    } else {
        g = select(d, -(d + b), which == 1u);
        left = select(d > real(0), law.has_backlash != 0u && d + b < real(0), which == 1u);
    }
    return vec2<real>(g, select(real(0), real(1), left));
}

/// Force of a contact held on `side`: `k·d + c·δ̇` in front contact, `k·(d + b) + c·δ̇` in
/// back contact, else zero; `force_on`.
fn force_on(side: u32, front: real, back: real) -> real {
    if (side == SIDE_FRONT) {
        return front;
    }
    if (side == SIDE_BACK) {
        return back;
    }
    return real(0);
}

/// A mesh evaluated on a branch; `MeshEval`.
struct MeshEval {
    state: MeshState,
    branch: MeshBranch,
    exits: u32,
}

/// A natural contact's side, or a held one's with its exit bits (contact j), as `(sides, exits)`
/// with the side written into `sides`; `contact_exits`.
fn contact_exits(sides: u32, natural: bool, j: u32, d: real, front: real, back: real, law: MeshLaw) -> vec2<u32> {
    if (natural) {
        let side = natural_side(d, front, back, law);
        return vec2<u32>((sides & ~(0xffu << (8u * j))) | (side << (8u * j)), 0u);
    }
    let held = side_of(sides, j);
    let contact = side_exit(held, 0u, d, front, back, law).y != real(0);
    let clamp = side_exit(held, 1u, d, front, back, law).y != real(0);
    return vec2<u32>(sides, select(0u, 4u << (2u * j), contact) | select(0u, 8u << (2u * j), clamp));
}

/// Evaluates one mesh (MODEL.md §2) on a branch: pairs `j = 0 … ceil(ε) − 1` at
/// `ξj = (u − cycle + j)/ε`, pair j carrying tooth `(cycle − j + offset) mod z` of each gear.
/// Natural, the branch is found from the state (`held` is ignored); held, the exit mask says
/// which parts of it the state has left; `evaluate_on`.
fn evaluate_mesh(law: MeshLaw, pos: MeshPosition, delta: real, delta_rate: real, held: MeshBranch, natural: bool) -> MeshEval {
    var branch = held;
    if (natural) {
        let fl = floor(pos.small);
        let seg = segment_at(law, pos.small - fl);
        branch = MeshBranch(pos.phi_int + i32(fl), 0u, seg.x, seg.y);
    }
    let cycle = branch.cycle;
    let frac = pos.small - real(cycle - pos.phi_int);
    let mid = real(0.5) * (branch.lo + branch.hi);
    var out = MeshEval(MeshState(real(0), delta, cycle, 0u, 0u, vec4<real>(real(0))), branch, 0u);
    if (!natural) {
        out.exits = select(0u, EXIT_UP, frac >= branch.hi) | select(0u, EXIT_DOWN, frac < branch.lo);
    }
    let b = law.backlash;
    // Mean-stiffness variant: stiffness-weighted error of the pairs in the zone.
    var k_sum = real(0);
    var ke_sum = real(0);
    for (var j = 0u; j < law.pairs; j++) {
        let shape = pair_shape(law, mid, j);
        if (shape == 0u) {
            break;
        }
        out.state.in_zone |= 1u << j;
        let e = pair_error(law, pos, cycle, frac, j);
        let kp = pair_stiffness_on(law, (frac + real(j)) * law.inv_eps, shape);
        let dj = delta - e;
        if (dj > real(0)) {
            out.state.contact |= 1u << j;
        }
        if (law.mean_variant != 0u) {
            k_sum += kp;
            ke_sum += kp * e;
            out.state.pair_force = with_pair(out.state.pair_force, j, kp);
        } else {
            let cp = kp * law.c_over_k;
            let front = kp * dj + cp * delta_rate;
            let back = kp * (dj + b) + cp * delta_rate;
            let ce = contact_exits(out.branch.sides, natural, j, dj, front, back, law);
            out.branch.sides = ce.x;
            out.exits |= ce.y;
            let f = force_on(side_of(out.branch.sides, j), front, back);
            out.state.pair_force = with_pair(out.state.pair_force, j, f);
            out.state.force += f;
        }
    }
    if (law.mean_variant != 0u) {
        let d = delta - ke_sum / k_sum;
        let front = law.k_mean * d + law.c_mesh * delta_rate;
        let back = law.k_mean * (d + b) + law.c_mesh * delta_rate;
        let ce = contact_exits(out.branch.sides, natural, 0u, d, front, back, law);
        out.branch.sides = ce.x;
        out.exits |= ce.y;
        out.state.force = force_on(side_of(out.branch.sides, 0u), front, back);
        out.state.pair_force *= out.state.force / k_sum;
    }
    return out;
}

/// `v` with component `j` (0…3) set to `value`, by selection rather than indexing.
fn with_pair(v: vec4<real>, j: u32, value: real) -> vec4<real> {
    return select(v, vec4<real>(value), vec4<u32>(0u, 1u, 2u, 3u) == vec4<u32>(j));
}

/// The exit function `(g, left)` of exit bit `bit` of a mesh held on `branch`, as
/// `(g, left != 0)`; `exit_value` in src/model/mesh.rs.
fn mesh_exit_value(law: MeshLaw, pos: MeshPosition, delta: real, delta_rate: real, branch: MeshBranch, bit: u32) -> vec2<real> {
    let frac = pos.small - real(branch.cycle - pos.phi_int);
    if (bit == EXIT_UP) {
        return vec2<real>(frac - branch.hi, select(real(0), real(1), frac >= branch.hi));
    }
    if (bit == EXIT_DOWN) {
        return vec2<real>(branch.lo - frac, select(real(0), real(1), frac < branch.lo));
    }
    let j = (countTrailingZeros(bit) - 2u) / 2u;
    let which = (countTrailingZeros(bit) - 2u) % 2u;
    let mid = real(0.5) * (branch.lo + branch.hi);
    var d: real;
    var k: real;
    var c: real;
    if (law.mean_variant != 0u) {
        var k_sum = real(0);
        var ke_sum = real(0);
        for (var i = 0u; i < law.pairs; i++) {
            let shape = pair_shape(law, mid, i);
            if (shape == 0u) {
                break;
            }
            let pe = pair_error(law, pos, branch.cycle, frac, i);
            let kp = pair_stiffness_on(law, (frac + real(i)) * law.inv_eps, shape);
            k_sum += kp;
            ke_sum += kp * pe;
        }
        d = delta - ke_sum / k_sum;
        k = law.k_mean;
        c = law.c_mesh;
    } else {
        let shape = pair_shape(law, mid, j);
        d = delta - pair_error(law, pos, branch.cycle, frac, j);
        k = pair_stiffness_on(law, (frac + real(j)) * law.inv_eps, shape);
        c = k * law.c_over_k;
    }
    let front = k * d + c * delta_rate;
    let back = k * (d + law.backlash) + c * delta_rate;
    return side_exit(side_of(branch.sides, j), which, d, front, back, law);
}

/// Pair i's profile error `e1 + e2` at the mesh's cycle and fraction (`pair_terms`).
fn pair_error(law: MeshLaw, pos: MeshPosition, cycle: i32, frac: real, i: u32) -> real {
    let xi = (frac + real(i)) * law.inv_eps;
    let m = cycle - i32(i);
    let t1 = teeth[pos.base1 + rem_euclid(m + pos.offset1, pos.count1)];
    let t2 = teeth[pos.base2 + rem_euclid(m + pos.offset2, pos.count2)];
    let sc = sin_cos_turns(xi);
    return tooth_error_at(t1, sc.x, sc.y) + tooth_error_at(t2, sc.x, sc.y);
}
