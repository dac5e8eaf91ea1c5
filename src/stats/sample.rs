//! Summary statistics of a sample, with the Student-t interval for the mean.

use super::quantile::quantile_sorted;
use super::student_t::student_t_quantile;

/// Count, moments, extremes, type-7 quantiles and the 95 % confidence interval of the mean.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    pub count: usize,
    pub mean: f64,
    /// Sample standard deviation, with the n - 1 divisor.
    pub sd: f64,
    pub min: f64,
    pub max: f64,
    pub q50: f64,
    pub q90: f64,
    pub q99: f64,
    pub q999: f64,
    /// mean ∓ t(0.975, n - 1)·sd/√n.
    pub mean_lo95: f64,
    pub mean_hi95: f64,
}

impl Summary {
    /// Summarises `values` (finite values expected; NaNs propagate into the moments).
    ///
    /// Mean and variance by the corrected two-pass algorithm (Chan, Golub and LeVeque,
    /// "Algorithms for computing the sample variance", The American Statistician 37(3), 1983)
    /// with Neumaier-compensated sums, in the order of the slice: deterministic and accurate
    /// even when the mean is large against the spread. Quantiles are type 7 (numpy's
    /// default). An empty slice gives count 0 and NaN elsewhere; one value gives NaN for sd and
    /// the interval.
    pub fn of(values: &[f64]) -> Summary {
        let n = values.len();
        if n == 0 {
            return Summary::empty();
        }
        let (mean, variance) = mean_and_variance(values);
        let sd = variance.sqrt();
        let half_width = if n > 1 {
            student_t_quantile(0.975, (n - 1) as f64) * sd / (n as f64).sqrt()
        } else {
            f64::NAN
        };
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        Summary {
            count: n,
            mean,
            sd,
            min: sorted[0],
            max: sorted[n - 1],
            q50: quantile_sorted(&sorted, 0.5),
            q90: quantile_sorted(&sorted, 0.9),
            q99: quantile_sorted(&sorted, 0.99),
            q999: quantile_sorted(&sorted, 0.999),
            mean_lo95: mean - half_width,
            mean_hi95: mean + half_width,
        }
    }

    /// The summary of no values.
    fn empty() -> Summary {
        Summary {
            count: 0,
            mean: f64::NAN,
            sd: f64::NAN,
            min: f64::NAN,
            max: f64::NAN,
            q50: f64::NAN,
            q90: f64::NAN,
            q99: f64::NAN,
            q999: f64::NAN,
            mean_lo95: f64::NAN,
            mean_hi95: f64::NAN,
        }
    }
}

/// Neumaier's compensated sum (Neumaier, ZAMM 54, 1974), in slice order.
pub fn compensated_sum(values: impl IntoIterator<Item = f64>) -> f64 {
    let (mut sum, mut compensation) = (0.0f64, 0.0f64);
    for v in values {
        let t = sum + v;
        compensation += if sum.abs() >= v.abs() {
            (sum - t) + v
        } else {
            (v - t) + sum
        };
        sum = t;
    }
    sum + compensation
}

/// Mean and sample variance (n - 1 divisor; NaN for one value) by the corrected two-pass
/// algorithm: m₀ = Σx/n, then with d = x - m₀, mean = m₀ + Σd/n and
/// variance = (Σd² - (Σd)²/n)/(n - 1).
fn mean_and_variance(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let rough = compensated_sum(values.iter().copied()) / n;
    let sum_d = compensated_sum(values.iter().map(|&x| x - rough));
    let sum_d2 = compensated_sum(values.iter().map(|&x| (x - rough) * (x - rough)));
    let mean = rough + sum_d / n;
    let variance = if values.len() > 1 {
        ((sum_d2 - sum_d * sum_d / n) / (n - 1.0)).max(0.0)
    } else {
        f64::NAN
    };
    (mean, variance)
}
