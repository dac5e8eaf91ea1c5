// CPU twin: src/model/dense.rs — the cubic Hermite interpolant of the state over a (sub-)step
// (MODEL.md §10, issue 11 item 2), from the end states and their derivatives.

/// The state at fraction `theta` of a (sub-)step of `h` seconds from `y0` (derivative `f0`)
/// to `y1` (derivative `f1`), the phase component continuous over the step; `hermite`.
fn hermite(y0: Vector, f0: Vector, y1: Vector, f1: Vector, h: real, theta: real) -> Vector {
    let t2 = theta * theta;
    let t3 = t2 * theta;
    let h00 = real(2) * t3 - real(3) * t2 + real(1);
    let h10 = (t3 - real(2) * t2 + theta) * h;
    let h01 = real(3) * t2 - real(2) * t3;
    let h11 = (t3 - t2) * h;
    // Written out: a loop would spend the driver's loop budget (src/backends/gpu/budget.rs).
    return Vector(
        h00 * y0[0] + h10 * f0[0] + h01 * y1[0] + h11 * f1[0],
        h00 * y0[1] + h10 * f0[1] + h01 * y1[1] + h11 * f1[1],
        h00 * y0[2] + h10 * f0[2] + h01 * y1[2] + h11 * f1[2],
        h00 * y0[3] + h10 * f0[3] + h01 * y1[3] + h11 * f1[3],
        h00 * y0[4] + h10 * f0[4] + h01 * y1[4] + h11 * f1[4],
        h00 * y0[5] + h10 * f0[5] + h01 * y1[5] + h11 * f1[5],
        h00 * y0[6] + h10 * f0[6] + h01 * y1[6] + h11 * f1[6],
        h00 * y0[7] + h10 * f0[7] + h01 * y1[7] + h11 * f1[7],
    );
}
