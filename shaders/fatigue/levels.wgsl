// CPU twin: src/fatigue/levels.rs — the level of a sample on L equal levels over a signal's
// range (issue: fatigue spectra, item 1). `q = clamp(floor((x − lo)·inv_w), 0, L − 1)` in f32,
// with `lo` and `inv_w = L/(hi − lo)` rounded to f32 on the host: a subtraction, then a
// multiplication, never `x·inv_w − lo·inv_w`, which a driver could fuse into one rounding.

/// `Levels` as the quantiser uses it (`Levels::f32_constants` and `Levels::count`).
struct Levels {
    lo: f32,
    inv_w: f32,
    count: u32,
    pad: u32,
}

/// A sample's level, and 1 when it lay outside the range (then it sits on the end level);
/// `Quantised`.
struct Quantised {
    level: u32,
    clamped: u32,
}

/// The level of the finite sample `x`; `Levels::quantise`.
fn quantise(l: Levels, x: f32) -> Quantised {
    let t = floor((x - l.lo) * l.inv_w);
    let top = f32(l.count - 1u);
    if (t < 0.0) {
        return Quantised(0u, 1u);
    }
    if (t > top) {
        return Quantised(l.count - 1u, 1u);
    }
    return Quantised(u32(t), 0u);
}
