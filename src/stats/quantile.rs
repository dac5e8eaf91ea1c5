//! Sample quantiles: Hyndman and Fan's type 7 (Hyndman and Fan, "Sample quantiles in
//! statistical packages", The American Statistician 50(4), 1996), the default of R and of
//! numpy (`method = "linear"`).

/// The type-7 `p`-quantile of `sorted` (ascending): with h = (n - 1)·p and j = ⌊h⌋,
/// x_j + (h - j)(x_{j+1} - x_j).
///
/// Bit-compatible with numpy's `quantile(..., method="linear")`: same virtual index (n - 1)·p
/// and the same interpolation, which for a weight t ≥ ½ computes from the upper point,
/// x_{j+1} - (x_{j+1} - x_j)(1 - t). Panics if `sorted` is empty or p is outside [0, 1].
pub fn quantile_sorted(sorted: &[f64], p: f64) -> f64 {
    assert!(!sorted.is_empty(), "quantile of an empty sample");
    assert!((0.0..=1.0).contains(&p), "quantile p = {p}; allowed: 0 ≤ p ≤ 1");
    let h = (sorted.len() - 1) as f64 * p;
    let j = h.floor();
    let below = j as usize;
    match sorted.get(below + 1) {
        Some(&next) => lerp(sorted[below], next, h - j),
        None => sorted[below],
    }
}

/// numpy's `_lerp`: a + (b - a)t, or b - (b - a)(1 - t) for t ≥ ½.
fn lerp(a: f64, b: f64, t: f64) -> f64 {
    let diff = b - a;
    if t >= 0.5 {
        b - diff * (1.0 - t)
    } else {
        a + diff * t
    }
}
