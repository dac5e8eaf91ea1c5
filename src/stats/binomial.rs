//! Binomial probabilities and the intervals built on them.
//!
//! - P(X ≤ k) = I_{1-p}(n - k, k + 1) and P(X > k) = I_p(k + 1, n - k) for X ~ Bin(n, p), via
//!   the regularised incomplete beta function of [`super::beta`].
//! - The Clopper–Pearson interval (Clopper and Pearson, Biometrika 26, 1934) inverts the two
//!   binomial tails: lower = I⁻¹(α/2; k, n - k + 1), upper = I⁻¹(1 - α/2; k + 1, n - k).
//! - The distribution-free interval for a quantile from order statistics (e.g. David and
//!   Nagaraja, "Order Statistics", 3rd ed., 2003): P(X_(l) ≤ ξ_p ≤ X_(u)) = P(l ≤ B < u) for
//!   continuous X and B ~ Bin(n, p), the number of samples below ξ_p.

use super::beta::{inverse_regularized_beta_xy, regularized_beta_xy};

/// P(X ≤ k) for X ~ Binomial(n, p).
pub fn binomial_cdf(k: u64, n: u64, p: f64) -> f64 {
    if k >= n {
        1.0
    } else {
        regularized_beta_xy((n - k) as f64, (k + 1) as f64, 1.0 - p, p)
    }
}

/// P(X > k) for X ~ Binomial(n, p), computed directly (accurate when small).
pub fn binomial_sf(k: u64, n: u64, p: f64) -> f64 {
    if k >= n {
        0.0
    } else {
        regularized_beta_xy((k + 1) as f64, (n - k) as f64, p, 1.0 - p)
    }
}

/// Checks 0 < `confidence` < 1 and returns α/2 = (1 - confidence)/2.
fn half_alpha(confidence: f64) -> f64 {
    assert!(
        confidence > 0.0 && confidence < 1.0,
        "confidence = {confidence}; allowed: 0 < confidence < 1"
    );
    0.5 * (1.0 - confidence)
}

/// The Clopper–Pearson exact two-sided interval for a proportion, `k` successes of `n`.
///
/// Each tail has probability at most (1 - confidence)/2. k = 0 gives lower = 0, k = n gives
/// upper = 1. The upper bound is computed as 1 - I⁻¹(α/2; n - k, k + 1), i.e. from the small
/// tail. Panics unless 0 ≤ k ≤ n, n ≥ 1 and 0 < confidence < 1.
pub fn clopper_pearson(k: u64, n: u64, confidence: f64) -> (f64, f64) {
    assert!(
        n >= 1 && k <= n,
        "clopper_pearson: k = {k}, n = {n}; allowed: 0 ≤ k ≤ n, n ≥ 1"
    );
    let tail = half_alpha(confidence);
    let lower = if k == 0 {
        0.0
    } else {
        inverse_regularized_beta_xy(k as f64, (n - k + 1) as f64, tail).0
    };
    let upper = if k == n {
        1.0
    } else {
        inverse_regularized_beta_xy((n - k) as f64, (k + 1) as f64, tail).1
    };
    (lower, upper)
}

/// The first j in [0, n) with `holds(j)`, for `holds` monotone (false, then true).
fn first_true(n: u64, holds: impl Fn(u64) -> bool) -> Option<u64> {
    let (mut lo, mut hi) = (0, n);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if holds(mid) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    (lo < n).then_some(lo)
}

/// Distribution-free confidence interval for the `p`-quantile of a continuous distribution
/// from the order statistics of `n` samples: 1-based ranks (l, u) of the sorted sample with
/// P(X_(l) ≤ ξ_p ≤ X_(u)) ≥ `confidence`, each side missing with probability ≤ α/2.
///
/// l is the largest rank with P(B ≤ l - 1) ≤ α/2, u the smallest with P(B ≥ u) ≤ α/2, for
/// B ~ Bin(n, p). `None` where no rank qualifies: n is too small for a bound on that side at
/// this confidence (the bound is -∞ or +∞). For the B10 life, p = 0.1. Panics unless n ≥ 1,
/// 0 < p < 1 and 0 < confidence < 1.
pub fn quantile_interval(n: u64, p: f64, confidence: f64) -> (Option<u64>, Option<u64>) {
    assert!(n >= 1, "quantile_interval: n = 0; allowed: n ≥ 1");
    assert!(p > 0.0 && p < 1.0, "quantile_interval: p = {p}; allowed: 0 < p < 1");
    let tail = half_alpha(confidence);
    // l - 1 is the last j with P(B ≤ j) ≤ α/2, so l is the first j with P(B ≤ j) > α/2.
    let lower = first_true(n, |j| binomial_cdf(j, n, p) > tail).unwrap_or(n);
    // u - 1 is the first j with P(B > j) ≤ α/2.
    let upper = first_true(n, |j| binomial_sf(j, n, p) <= tail).map(|j| j + 1);
    ((lower > 0).then_some(lower), upper)
}
