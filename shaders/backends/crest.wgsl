// CPU twin: src/backends/cpu/crest.rs — window extremes from dense output (MODEL.md §10,
// issue 11 item 2). Each accepted (sub-)step is a piece with a cubic Hermite interpolant of
// the state; where three consecutive piece ends bracket an extreme of a quantity, it is
// evaluated on the interpolated state at the vertex of the parabola through the three, and
// `CREST_ITERATIONS` times more through the best three, each value offered to the statistics.
// A bracket whose middle value plus its rise over the lower neighbour cannot reach the running
// extreme is skipped. The previous piece is kept per instance in `crests`, so that the result
// does not depend on where a dispatch ends. The probes' evaluations are made by the step's own
// loop (`advance_step`, shaders/backends/step.wgsl), which has one evaluation site: the driver
// inlines every call, and one site keeps the pipeline small enough to compile.

/// The refined quantities at one instant, speeds as deviations from the reference, in the
/// order of `Quantity::all`.
struct Quantities {
    sp: array<real, MAX_PLANETS>,
    pr: array<real, MAX_PLANETS>,
    motor_speed: real,
    drum_speed: real,
    motor_torque: real,
    sun_torque: real,
    amp: real,
    isd: real,
}

/// A piece's interpolant: its place in step `n` and the data of `hermite`, with the branches
/// it was integrated on.
struct Hermite {
    y0: Vector,
    d0: Vector,
    y1: Vector,
    d1: Vector,
    branches: Branches,
    c0: real,
    c1: real,
    hold: real,
    n: u32,
    phi_int: i32,
}

/// What an instance keeps between pieces (and dispatches): the previous piece and its end
/// quantities; `Crests` with its `Kept` piece.
struct Crest {
    y0: Vector,
    d0: Vector,
    y1: Vector,
    d1: Vector,
    branches: Branches,
    qa: Quantities,
    qb: Quantities,
    c0: real,
    c1: real,
    hold: real,
    pad_real: real,
    valid: u32,
    n: u32,
    phi_int: i32,
    pad: array<u32, 3>,
}

@group(0) @binding(13) var<storage, read_write> crests: array<Crest>;

/// The quantities of an evaluation (`Quantity::of` on its observation).
fn quantities(p: InstanceParams, e: Eval) -> Quantities {
    let o = observe(p, e);
    var q: Quantities;
    var sp = e.sp;
    var pr = e.pr;
    for (var k = 0u; k < p.planets; k++) {
        q.sp[k] = sp[k].force;
        q.pr[k] = pr[k].force;
    }
    q.motor_speed = o.motor_speed - p.reference.motor_speed;
    q.drum_speed = o.drum_speed - p.reference.drum_speed;
    q.motor_torque = o.motor_torque;
    q.sun_torque = o.sun_torque;
    q.amp = o.amp;
    q.isd = o.isd;
    return q;
}

/// Quantity number `i` of `Quantity::all` (the 2N mesh forces, then the six scalars) as
/// (kind, planet).
fn quantity_id(i: u32, planets: u32) -> vec2<u32> {
    if (i < planets) {
        return vec2<u32>(Q_SP_FORCE, i);
    }
    if (i < 2u * planets) {
        return vec2<u32>(Q_PR_FORCE, i - planets);
    }
    return vec2<u32>(Q_MOTOR_SPEED + i - 2u * planets, 0u);
}

/// The value of quantity `(kind, k)` in `q`.
fn quantity_of(q: Quantities, id: vec2<u32>) -> real {
    var sp = q.sp;
    var pr = q.pr;
    switch id.x {
        case Q_SP_FORCE: {
            return sp[id.y];
        }
        case Q_PR_FORCE: {
            return pr[id.y];
        }
        case Q_MOTOR_SPEED: {
            return q.motor_speed;
        }
        case Q_DRUM_SPEED: {
            return q.drum_speed;
        }
        case Q_MOTOR_TORQUE: {
            return q.motor_torque;
        }
        case Q_SUN_TORQUE: {
            return q.sun_torque;
        }
        case Q_CURRENT_AMP: {
            return q.amp;
        }
        default: {
            return q.isd;
        }
    }
}

/// The vertex of the parabola through three points with increasing abscissae, as
/// `(x, found)`; `vertex`.
fn vertex(a: vec2<real>, b: vec2<real>, c: vec2<real>) -> vec2<real> {
    let u = (b.x - a.x) * (b.y - c.y);
    let v = (b.x - c.x) * (b.y - a.y);
    let den = u - v;
    if (den == real(0)) {
        return vec2<real>(real(0), real(0));
    }
    return vec2<real>(b.x - real(0.5) * ((b.x - a.x) * u - (b.x - c.x) * v) / den, real(1));
}

/// Whether a quantity exists for this motor (currents only with `has_currents`).
fn has_quantity(p: InstanceParams, id: vec2<u32>) -> bool {
    return id.x < Q_CURRENT_AMP || p.motor.has_currents != 0u;
}

/// The sign that makes quantity `id` a maximum: 1, or −1 for the speeds' minima.
fn crest_sign(id: vec2<u32>) -> real {
    return select(real(1), real(-1), id.x == Q_MOTOR_SPEED || id.x == Q_DRUM_SPEED);
}

/// Offers the quantities `q0`, `q1` at the ends of piece `h` that lie off the grid (the grid
/// states are recorded by the dispatch loop); the first loop of `Crests::offer`.
fn offer_off_grid(p: InstanceParams, h: Hermite, q0: Quantities, q1: Quantities, acc: ptr<function, Accumulator>, w: Window) {
    let count = 2u * p.planets + 6u;
    for (var i = 0u; i < count; i++) {
        let id = quantity_id(i, p.planets);
        if (!has_quantity(p, id)) {
            continue;
        }
        if (h.c0 > real(0)) {
            offer(acc, w, id.x, id.y, quantity_of(q0, id), h.n, h.c0);
        }
        if (h.c1 < real(1)) {
            offer(acc, w, id.x, id.y, quantity_of(q1, id), h.n, h.c1);
        }
    }
}

/// Where a bracketed extreme is probed: the interpolated state at the parabola's vertex on the
/// piece that holds it, with that piece's branches, its stage time and place.
struct Probe {
    index: u32,
    y: Vector,
    time: StageTime,
    branches: Branches,
    n: u32,
    c: real,
    // The cycle the piece's interpolant is relative to.
    phi_int: i32,
}

/// The first quantity from `first` on whose extreme the previous piece's end brackets
/// (middle sample at least as extreme as both neighbours, its reach not below the running
/// extreme, a vertex strictly inside), and where to probe it; `index` is the quantity count
/// when there is none. The second loop of `Crests::offer` with `refine`'s first vertex
/// (`CREST_ITERATIONS` = 0: one probe per bracket).
fn next_bracket(p: InstanceParams, crest: Crest, cur: Hermite, q1: Quantities, acc: Accumulator, first: u32) -> Probe {
    let count = 2u * p.planets + 6u;
    var probe: Probe;
    probe.index = count;
    if (crest.valid == 0u) {
        return probe;
    }
    let prev = kept(crest);
    for (var i = first; i < count; i++) {
        let id = quantity_id(i, p.planets);
        if (!has_quantity(p, id)) {
            continue;
        }
        let s = crest_sign(id);
        let va = s * quantity_of(crest.qa, id);
        let vb = s * quantity_of(crest.qb, id);
        let vc = s * quantity_of(q1, id);
        if (vb < va || vb < vc) {
            continue;
        }
        let now = current(acc, id.x);
        if (now.y != real(0) && vb + (vb - min(va, vc)) < s * now.x) {
            continue;
        }
        let ta = prev.c0;
        let tb = prev.c1;
        let tc = real(cur.n - prev.n) + cur.c1;
        let vx = vertex(vec2<real>(ta, va), vec2<real>(tb, vb), vec2<real>(tc, vc));
        let v = vx.x;
        if (vx.y == real(0) || !(v > ta && v < tc) || v == tb) {
            continue;
        }
        var h = cur;
        var t0 = tb;
        var t1 = tc;
        if (v <= tb) {
            h = prev;
            t0 = ta;
            t1 = tb;
        }
        let theta = (v - t0) / (t1 - t0);
        let c = h.c0 + theta * (h.c1 - h.c0);
        probe.index = i;
        probe.y = hermite(h.y0, h.d0, h.y1, h.d1, (h.c1 - h.c0) * p.dt, theta);
        probe.time = stage_time(i32(h.n), c, h.hold);
        probe.branches = h.branches;
        probe.n = h.n;
        probe.c = c;
        probe.phi_int = h.phi_int;
        return probe;
    }
    return probe;
}

/// Keeps piece `h` with its end quantities as the previous piece.
fn keep_piece(crest: ptr<function, Crest>, h: Hermite, q0: Quantities, q1: Quantities) {
    (*crest).y0 = h.y0;
    (*crest).d0 = h.d0;
    (*crest).y1 = h.y1;
    (*crest).d1 = h.d1;
    (*crest).branches = h.branches;
    (*crest).qa = q0;
    (*crest).qb = q1;
    (*crest).c0 = h.c0;
    (*crest).c1 = h.c1;
    (*crest).hold = h.hold;
    (*crest).n = h.n;
    (*crest).phi_int = h.phi_int;
    (*crest).valid = 1u;
}

/// The kept piece of `crest` as an interpolant.
fn kept(crest: Crest) -> Hermite {
    return Hermite(crest.y0, crest.d0, crest.y1, crest.d1, crest.branches, crest.c0, crest.c1, crest.hold, crest.n, crest.phi_int);
}
