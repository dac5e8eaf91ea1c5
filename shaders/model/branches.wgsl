// CPU twin: src/model/branches.rs — the exits from the held branches of the piecewise-smooth
// right-hand side (MODEL.md §10, issue 11 item 1). The branches themselves (`Branches`,
// `Exits`) are declared with the evaluation in shaders/model/rhs.wgsl.

/// One exit: a mesh's exit bit (`kind` 0, sun–planet or planet–ring mesh of `planet`) or the
/// floor (`kind` 1); `Exit`.
struct Exit {
    kind: u32,
    ring: u32,
    planet: u32,
    bit: u32,
}

/// The exit function `(g, left)` of `exit` at state `(phi_int, y)` on `branches`, as
/// `(g, left != 0)`; `exit_value`.
fn exit_value(p: InstanceParams, phi_int: i32, y_in: Vector, branches: Branches, exit: Exit) -> vec2<real> {
    var y = y_in;
    if (exit.kind == 1u) {
        let g = component(&y, OMEGA_C) + component(&y, qdot_index(QD)) - p.load.omega_floor;
        if (branches.floor != 0u) {
            return vec2<real>(g, select(real(0), real(1), g >= real(0)));
        }
        return vec2<real>(-g, select(real(0), real(1), g < real(0)));
    }
    let ring = exit.ring != 0u;
    let i = mesh_inputs(p, phi_int, &y, ring, exit.planet);
    var sp = branches.sp;
    var pr = branches.pr;
    if (ring) {
        return mesh_exit_value(p.pr, i.pos, i.delta, i.rate, pr[exit.planet], exit.bit);
    }
    return mesh_exit_value(p.sp, i.pos, i.delta, i.rate, sp[exit.planet], exit.bit);
}
