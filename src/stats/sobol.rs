//! Variance-based sensitivity (issue 13 item 2): first-order and total Sobol indices from
//! the A, B and A_B^(i) matrices of Saltelli et al. (2010), with bootstrap intervals.
//!
//! With `f(A)_j`, `f(B)_j` and `f(A_B^(i))_j` the model's value at base sample j (A_B^(i) is
//! A with factor i's column taken from B), N base samples and `V` the variance of the 2N
//! values of `f(A)` and `f(B)` together (divisor 2N):
//! - first order (Saltelli et al., Comput. Phys. Commun. 181 (2010) 259–270, table 2 (b)):
//!   `S_i = (1/N)·Σ_j (f(B)_j − f̄)·(f(A_B^(i))_j − f(A)_j) / V`, with `f̄` the mean of the 2N
//!   values. Subtracting the constant `f̄` leaves the estimator's expectation unchanged
//!   (`f(A_B^(i))` and `f(A)` have the same mean) but removes the part of its variance that
//!   grows with the mean: a peak force of 2.4e5 N that varies by 10 % gave first-order
//!   indices of ±5 from 16 base samples without it;
//! - total (Jansen, Comput. Phys. Commun. 117 (1999) 35–43; Saltelli 2010 table 2 (f)):
//!   `ST_i = (1/2N)·Σ_j (f(A)_j − f(A_B^(i))_j)² / V`.
//!
//! Bootstrap: the base indices j are resampled with replacement (`resamples` times, from a
//! keyed Philox stream, so the intervals are the same bits on every run and machine) and the
//! 95 % interval is the 2.5 % and 97.5 % type-7 quantiles of the resampled indices. Pure
//! functions over slices, summed in index order.

use super::quantile::quantile_sorted;
use crate::sampling::philox::Stream;

/// One factor's indices and their bootstrap 95 % percentile intervals; `None` where the
/// variance is zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SobolIndices {
    pub s1: f64,
    pub s1_lo95: f64,
    pub s1_hi95: f64,
    pub st: f64,
    pub st_lo95: f64,
    pub st_hi95: f64,
}

/// The model values of a Saltelli design: `a[j]`, `b[j]` and `ab[i][j]` for N base samples.
pub struct SaltelliValues<'a> {
    pub a: &'a [f64],
    pub b: &'a [f64],
    pub ab: &'a [&'a [f64]],
}

/// `(S_i, ST_i)` of factor `i` over the base samples `js` (a resample, or all).
fn indices_over(v: &SaltelliValues, i: usize, js: &[usize]) -> Option<(f64, f64)> {
    let n = js.len() as f64;
    let mean = js.iter().map(|&j| v.a[j] + v.b[j]).sum::<f64>() / (2.0 * n);
    let var = js
        .iter()
        .map(|&j| (v.a[j] - mean) * (v.a[j] - mean) + (v.b[j] - mean) * (v.b[j] - mean))
        .sum::<f64>()
        / (2.0 * n);
    if var.is_nan() || var <= 0.0 {
        return None;
    }
    let ab = v.ab[i];
    let first = js.iter().map(|&j| (v.b[j] - mean) * (ab[j] - v.a[j])).sum::<f64>() / n;
    let total = js.iter().map(|&j| (v.a[j] - ab[j]) * (v.a[j] - ab[j])).sum::<f64>() / (2.0 * n);
    Some((first / var, total / var))
}

/// First-order and total indices of every factor, with bootstrap intervals from
/// `resamples` resamples drawn from `stream` (instance index `r·N + j` for draw j of
/// resample r). `None` for every factor when the variance of `f(A), f(B)` is zero.
pub fn sobol_indices(v: &SaltelliValues, stream: &Stream, resamples: usize) -> Vec<Option<SobolIndices>> {
    let n = v.a.len();
    let all: Vec<usize> = (0..n).collect();
    let draws: Vec<Vec<usize>> = (0..resamples)
        .map(|r| {
            (0..n)
                .map(|j| {
                    let u = stream.uniform((r * n + j) as u64, 0);
                    ((u * n as f64) as usize).min(n - 1)
                })
                .collect()
        })
        .collect();
    (0..v.ab.len())
        .map(|i| {
            let (s1, st) = indices_over(v, i, &all)?;
            let (mut b1, mut bt): (Vec<f64>, Vec<f64>) = draws.iter().filter_map(|js| indices_over(v, i, js)).unzip();
            if b1.is_empty() {
                return None;
            }
            b1.sort_by(f64::total_cmp);
            bt.sort_by(f64::total_cmp);
            Some(SobolIndices {
                s1,
                s1_lo95: quantile_sorted(&b1, 0.025),
                s1_hi95: quantile_sorted(&b1, 0.975),
                st,
                st_lo95: quantile_sorted(&bt, 0.025),
                st_hi95: quantile_sorted(&bt, 0.975),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// `sin x1 + a·sin² x2 + b·x3⁴·sin x1` on [−π, π]³ (Ishigami and Homma 1990).
    fn ishigami(x: [f64; 3]) -> f64 {
        let (a, b) = (7.0, 0.1);
        x[0].sin() + a * x[1].sin().powi(2) + b * x[2].powi(4) * x[0].sin()
    }

    /// The Saltelli matrices of `f` over `d` uniforms mapped by `to_x`, N base samples
    /// (A from stream "A", B from stream "B").
    fn design<const D: usize>(
        n: usize,
        f: impl Fn([f64; D]) -> f64,
        to_x: impl Fn(f64) -> f64,
    ) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
        let (sa, sb) = (Stream::new(1, "A"), Stream::new(1, "B"));
        let row = |s: &Stream, j: usize| -> [f64; D] { std::array::from_fn(|k| to_x(s.uniform(j as u64, k as u32))) };
        let a: Vec<[f64; D]> = (0..n).map(|j| row(&sa, j)).collect();
        let b: Vec<[f64; D]> = (0..n).map(|j| row(&sb, j)).collect();
        let ab = (0..D)
            .map(|i| {
                (0..n)
                    .map(|j| {
                        let mut x = a[j];
                        x[i] = b[j][i];
                        f(x)
                    })
                    .collect()
            })
            .collect();
        (a.iter().map(|&x| f(x)).collect(), b.iter().map(|&x| f(x)).collect(), ab)
    }

    fn indices_of<const D: usize>(
        n: usize,
        f: impl Fn([f64; D]) -> f64,
        to_x: impl Fn(f64) -> f64,
    ) -> Vec<SobolIndices> {
        let (a, b, ab) = design::<D>(n, f, to_x);
        let ab: Vec<&[f64]> = ab.iter().map(|c| c.as_slice()).collect();
        let v = SaltelliValues { a: &a, b: &b, ab: &ab };
        sobol_indices(&v, &Stream::new(7, "bootstrap"), 1000)
            .into_iter()
            .map(|s| s.expect("the variance is positive"))
            .collect()
    }

    #[test]
    fn ishigami_indices_are_the_analytic_ones() {
        let got = indices_of::<3>(1 << 15, ishigami, |u| PI * (2.0 * u - 1.0));
        let s1 = [0.3139, 0.4424, 0.0];
        let st = [0.5576, 0.4424, 0.2437];
        for i in 0..3 {
            let g = got[i];
            // Within 0.03 and within 3 bootstrap standard errors (the 95 % interval is about
            // 4 of them wide).
            for (est, lo, hi, want) in [(g.s1, g.s1_lo95, g.s1_hi95, s1[i]), (g.st, g.st_lo95, g.st_hi95, st[i])] {
                let se = (hi - lo) / (2.0 * 1.96);
                assert!((est - want).abs() < 0.03, "factor {i}: {est} against {want}");
                assert!(
                    (est - want).abs() < 3.0 * se,
                    "factor {i}: {est} against {want}, se {se}"
                );
                assert!(lo <= est && est <= hi, "factor {i}: {est} outside [{lo}, {hi}]");
            }
        }
    }

    #[test]
    fn a_linear_model_has_its_squared_weights() {
        // y = Σ c_i x_i with independent standard uniforms: S_i = ST_i = c_i²/Σc².
        let c = [1.0, 2.0, 3.0, 0.0];
        let got = indices_of::<4>(1 << 14, |x| (0..4).map(|i| c[i] * x[i]).sum(), |u| u);
        let total: f64 = c.iter().map(|v| v * v).sum();
        for i in 0..4 {
            let want = c[i] * c[i] / total;
            assert!((got[i].s1 - want).abs() < 0.02, "S{i} = {} against {want}", got[i].s1);
            assert!((got[i].st - want).abs() < 0.01, "ST{i} = {} against {want}", got[i].st);
        }
        assert_eq!(got[3].st, 0.0, "a factor the model ignores has no total effect");
    }

    #[test]
    fn a_constant_model_has_no_indices() {
        let v = SaltelliValues {
            a: &[1.0; 8],
            b: &[1.0; 8],
            ab: &[&[1.0; 8]],
        };
        assert_eq!(sobol_indices(&v, &Stream::new(1, "b"), 10), vec![None]);
    }
}
