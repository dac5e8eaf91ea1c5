//! Rank correlations for sensitivity (issue 13 item 2): Spearman's ρ with ties averaged, its
//! Fisher-z interval, and partial rank correlation coefficients (PRCC).
//!
//! Pure functions over slices, in a fixed order of operations, so a sharded study (its rows
//! put back in instance order) gives the same bits as an unsharded one. `atanh` and `tanh` are
//! `libm`'s (the same bits on every platform).

use nalgebra::DMatrix;

/// Ranks 1…n of `values`, ties given the mean of the ranks they span (`[3, 1, 2, 2]` →
/// `[4, 1, 2.5, 2.5]`). NaN is not expected (the callers pass non-null values; an infinite
/// one ranks at its end).
pub fn ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut out = vec![0.0; values.len()];
    let mut start = 0;
    while start < order.len() {
        let mut end = start + 1;
        while end < order.len() && values[order[end]] == values[order[start]] {
            end += 1;
        }
        // Ranks start + 1 … end, averaged.
        let rank = 0.5 * ((start + 1 + end) as f64);
        for &i in &order[start..end] {
            out[i] = rank;
        }
        start = end;
    }
    out
}

/// Pearson's correlation of two equally long samples (two-pass: means, then centred sums),
/// `None` when either is constant or there are fewer than 2 values.
pub fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len();
    if n < 2 || y.len() != n {
        return None;
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / n as f64;
    let (mx, my) = (mean(x), mean(y));
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        let (dx, dy) = (a - mx, b - my);
        sxy += dx * dy;
        sxx += dx * dx;
        syy += dy * dy;
    }
    if sxx == 0.0 || syy == 0.0 {
        return None;
    }
    Some((sxy / (sxx.sqrt() * syy.sqrt())).clamp(-1.0, 1.0))
}

/// Spearman's ρ: Pearson's correlation of the ranks, ties averaged.
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    pearson(&ranks(x), &ranks(y))
}

/// The 95 % interval of Spearman's ρ from `n` pairs: `tanh(atanh ρ ∓ 1.96·√(1.06/(n − 3)))`
/// (Fieller, Hartley and Pearson, Biometrika 44, 1957); `None` for n ≤ 3.
pub fn spearman_interval(rho: f64, n: usize) -> Option<(f64, f64)> {
    if n <= 3 {
        return None;
    }
    const Z_975: f64 = 1.959963984540054;
    let z = libm::atanh(rho);
    let half = Z_975 * (1.06 / (n - 3) as f64).sqrt();
    Some((libm::tanh(z - half), libm::tanh(z + half)))
}

/// Partial rank correlation of each input with `y` given the other inputs: the inputs and `y`
/// are ranked, `C` is the correlation matrix of the ranks (inputs first, `y` last) and
/// `PRCC_i = −P_iy/√(P_ii·P_yy)` with `P = C⁻¹` (the correlation of the two residuals of a
/// linear regression on the other ranks). A constant input has none (`None`) and is left out
/// of the others' conditioning; all are `None` when `n ≤ k + 2` for the k inputs that vary,
/// or when `C` is singular.
pub fn prcc(inputs: &[&[f64]], y: &[f64]) -> Vec<Option<f64>> {
    let n = y.len();
    let ry = ranks(y);
    let ranked: Vec<Option<Vec<f64>>> = inputs
        .iter()
        .map(|x| {
            let r = ranks(x);
            (r.first().is_some_and(|&r0| r.iter().any(|&v| v != r0))).then_some(r)
        })
        .collect();
    let varying: Vec<usize> = (0..inputs.len()).filter(|&i| ranked[i].is_some()).collect();
    let k = varying.len();
    let mut out = vec![None; inputs.len()];
    if k == 0 || n <= k + 2 {
        return out;
    }
    let columns: Vec<&[f64]> = varying
        .iter()
        .map(|&i| ranked[i].as_deref().expect("varying"))
        .chain(std::iter::once(ry.as_slice()))
        .collect();
    let mut c = DMatrix::<f64>::identity(k + 1, k + 1);
    for a in 0..=k {
        for b in 0..a {
            let Some(r) = pearson(columns[a], columns[b]) else {
                return out;
            };
            c[(a, b)] = r;
            c[(b, a)] = r;
        }
    }
    let Some(p) = c.try_inverse() else {
        return out;
    };
    for (slot, &i) in varying.iter().enumerate() {
        let den = (p[(slot, slot)] * p[(k, k)]).sqrt();
        out[i] = (den.is_finite() && den > 0.0).then(|| (-p[(slot, k)] / den).clamp(-1.0, 1.0));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ties_get_their_mean_rank() {
        assert_eq!(ranks(&[3.0, 1.0, 2.0, 2.0]), vec![4.0, 1.0, 2.5, 2.5]);
        assert_eq!(ranks(&[5.0, 5.0, 5.0]), vec![2.0, 2.0, 2.0]);
        assert_eq!(ranks(&[f64::INFINITY, 0.0]), vec![2.0, 1.0]);
    }

    #[test]
    fn spearman_with_ties_matches_the_hand_computation() {
        // Ranks (1, 2.5, 2.5, 4) and (1, 3, 2, 4): Σdxdy = 4.5, Σdx² = 4.5, Σdy² = 5.
        let rho = spearman(&[1.0, 2.0, 2.0, 3.0], &[1.0, 3.0, 2.0, 4.0]).unwrap();
        assert!((rho - 0.9_f64.sqrt()).abs() < 1e-15, "{rho}");
        // Without ties, 1 − 6Σd²/(n(n² − 1)): d = (0, 1, −1, 0, 0) gives 1 − 12/120.
        let rho = spearman(&[1.0, 2.0, 3.0, 4.0, 5.0], &[10.0, 30.0, 20.0, 40.0, 50.0]).unwrap();
        assert!((rho - 0.9).abs() < 1e-15, "{rho}");
        assert_eq!(spearman(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]), None);
    }

    #[test]
    fn the_interval_is_fishers() {
        // z = atanh 0.5 = 0.549306, half-width 1.96·√(1.06/25) = 0.403582: tanh(0.145724),
        // tanh(0.952889).
        let (lo, hi) = spearman_interval(0.5, 28).unwrap();
        assert!(
            (lo - 0.144702).abs() < 1e-6 && (hi - 0.741087).abs() < 1e-6,
            "{lo} {hi}"
        );
        assert_eq!(spearman_interval(0.5, 3), None);
    }

    /// Residuals of `y` after least squares on `x` (with intercept).
    fn residuals(x: &[&[f64]], y: &[f64]) -> Vec<f64> {
        let n = y.len();
        let a = DMatrix::from_fn(n, x.len() + 1, |r, c| if c == 0 { 1.0 } else { x[c - 1][r] });
        let b = nalgebra::DVector::from_column_slice(y);
        let beta = a.clone().svd(true, true).solve(&b, 1e-12).unwrap();
        (b - a * beta).iter().copied().collect()
    }

    #[test]
    fn prcc_is_the_correlation_of_rank_regression_residuals() {
        // Three inputs on a scrambled grid, y monotone in x0 and x1, x2 irrelevant.
        let n = 60;
        let x0: Vec<f64> = (0..n).map(|i| ((i * 37) % n) as f64).collect();
        let x1: Vec<f64> = (0..n).map(|i| ((i * 11 + 5) % n) as f64).collect();
        let x2: Vec<f64> = (0..n)
            .map(|i| ((i * 23 + 7) % n) as f64 + 0.5 * (i % 3) as f64)
            .collect();
        let y: Vec<f64> = (0..n).map(|i| (3.0 * x0[i] + x1[i]).powi(3) + 0.01 * x2[i]).collect();
        let got = prcc(&[&x0, &x1, &x2, &[1.0; 60]], &y);
        let (r0, r1, r2, ry) = (ranks(&x0), ranks(&x1), ranks(&x2), ranks(&y));
        let want = [
            pearson(&residuals(&[&r1, &r2], &r0), &residuals(&[&r1, &r2], &ry)).unwrap(),
            pearson(&residuals(&[&r0, &r2], &r1), &residuals(&[&r0, &r2], &ry)).unwrap(),
            pearson(&residuals(&[&r0, &r1], &r2), &residuals(&[&r0, &r1], &ry)).unwrap(),
        ];
        for (g, w) in got.iter().zip(want) {
            assert!((g.unwrap() - w).abs() < 1e-10, "{got:?} against {want:?}");
        }
        assert!(got[0].unwrap() > 0.9 && got[1].unwrap() > 0.5, "{got:?}");
        assert_eq!(got[3], None, "a constant input has no PRCC");
        // Too few rows for the three varying inputs: n ≤ k + 2.
        assert_eq!(prcc(&[&x0[..5], &x1[..5], &x2[..5]], &y[..5]), vec![None; 3]);
    }
}
