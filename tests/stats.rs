//! Tests of `drumdrive::stats` against hand computations and high-precision references
//! (mpmath at 40-60 digits where stated).

mod common;

use common::assert_rel;
use drumdrive::stats::beta::{inverse_regularized_beta, ln_beta, regularized_beta};
use drumdrive::stats::binomial::{binomial_cdf, binomial_sf, clopper_pearson, quantile_interval};
use drumdrive::stats::quantile::quantile_sorted;
use drumdrive::stats::sample::compensated_sum;
use drumdrive::stats::student_t::student_t_quantile;
use drumdrive::stats::Summary;

// ---------------------------------------------------------------------------------------------
// Type-7 quantiles

#[test]
fn type7_quantiles_match_numpy_by_hand() {
    // numpy.quantile([3, 1, 4, 1, 5, 9, 2, 6], p): sorted x = [1, 1, 2, 3, 4, 5, 6, 9], n = 8,
    // h = 7p, value x[⌊h⌋] + (h - ⌊h⌋)(x[⌊h⌋+1] - x[⌊h⌋]).
    let mut x = [3.0, 1.0, 4.0, 1.0, 5.0, 9.0, 2.0, 6.0];
    x.sort_by(f64::total_cmp);
    let cases = [
        (0.0, 1.0),   // h = 0
        (0.1, 1.0),   // h = 0.7: 1 + 0.7·(1 - 1)
        (0.25, 1.75), // h = 1.75: 1 + 0.75·(2 - 1)
        (0.5, 3.5),   // h = 3.5: 3 + 0.5·(4 - 3)
        (0.9, 6.9),   // h = 6.3: 6 + 0.3·(9 - 6)
        (0.99, 8.79), // h = 6.93: 6 + 0.93·(9 - 6)
        (1.0, 9.0),   // h = 7
    ];
    for (p, want) in cases {
        let got = quantile_sorted(&x, p);
        assert!((got - want).abs() < 1e-12, "q({p}) = {got}, numpy gives {want}");
    }
    assert_eq!(quantile_sorted(&[42.0], 0.37), 42.0);
    assert_eq!(quantile_sorted(&[-1.0, 1.0], 0.5), 0.0);
}

#[test]
#[should_panic(expected = "empty")]
fn quantile_of_nothing_panics() {
    quantile_sorted(&[], 0.5);
}

// ---------------------------------------------------------------------------------------------
// Summary

#[test]
fn summary_of_a_small_sample() {
    let values = [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0];
    let s = Summary::of(&values);
    assert_eq!(s.count, 8);
    assert_eq!(s.mean, 5.0);
    // Σ(x - 5)² = 9 + 1 + 1 + 1 + 0 + 0 + 4 + 16 = 32, so sd = √(32/7).
    assert_rel(s.sd, (32.0f64 / 7.0).sqrt(), 1e-15, "sd");
    assert_eq!((s.min, s.max), (2.0, 9.0));
    // h = 7p on the sorted values [2, 4, 4, 4, 5, 5, 7, 9].
    assert_eq!(s.q50, 4.5);
    assert!((s.q90 - (7.0 + 0.3 * 2.0)).abs() < 1e-12, "q90 {}", s.q90);
    assert!((s.q99 - (7.0 + 0.93 * 2.0)).abs() < 1e-12, "q99 {}", s.q99);
    assert!((s.q999 - (7.0 + 0.993 * 2.0)).abs() < 1e-12, "q999 {}", s.q999);
    // t(0.975, 7) = 2.364624251592785 (mpmath).
    let half = 2.364624251592785 * (32.0f64 / 7.0).sqrt() / 8f64.sqrt();
    assert_rel(s.mean_lo95, 5.0 - half, 1e-14, "lower mean bound");
    assert_rel(s.mean_hi95, 5.0 + half, 1e-14, "upper mean bound");
}

#[test]
fn summary_is_exact_far_from_the_origin() {
    // A naive Σx² - (Σx)²/n loses all digits here; the two-pass algorithm keeps them.
    let values: Vec<f64> = [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]
        .iter()
        .map(|x| 1e9 + x)
        .collect();
    let s = Summary::of(&values);
    assert_eq!(s.mean, 1e9 + 5.0);
    assert_rel(s.sd, (32.0f64 / 7.0).sqrt(), 1e-15, "sd far from 0");
    assert_eq!(compensated_sum([1e16, 1.0, -1e16]), 1.0);
}

#[test]
fn summary_of_degenerate_samples() {
    let empty = Summary::of(&[]);
    assert_eq!(empty.count, 0);
    assert!(empty.mean.is_nan() && empty.q50.is_nan());
    let one = Summary::of(&[3.5]);
    assert_eq!(
        (one.count, one.mean, one.min, one.max, one.q999),
        (1, 3.5, 3.5, 3.5, 3.5)
    );
    assert!(one.sd.is_nan() && one.mean_lo95.is_nan());
    let constant = Summary::of(&[2.0; 10]);
    assert_eq!((constant.sd, constant.mean_lo95, constant.mean_hi95), (0.0, 2.0, 2.0));
}

#[test]
fn summary_is_independent_of_nothing_but_the_values_and_their_order() {
    let values: Vec<f64> = (0..10_000).map(|i| ((i * 7919) % 10_007) as f64 * 0.1).collect();
    assert_eq!(Summary::of(&values), Summary::of(&values.clone()));
}

// ---------------------------------------------------------------------------------------------
// Student's t

#[test]
fn student_t_quantiles_match_tables() {
    // Values to the digits of the brief's tables.
    assert!((student_t_quantile(0.975, 1.0) - 12.7062047).abs() < 1e-7);
    assert!((student_t_quantile(0.975, 10.0) - 2.2281389).abs() < 1e-7);
    assert!((student_t_quantile(0.975, 100.0) - 1.9839715).abs() < 1e-7);
    assert!((student_t_quantile(0.975, 1e7) - 1.959964).abs() < 1e-6);
}

#[test]
fn student_t_quantiles_to_full_precision() {
    // mpmath, 50 digits, solving 1 - I_{ν/(ν+t²)}(ν/2, ½)/2 = p at the f64 value of p.
    let cases = [
        (0.975, 1.0, 12.706204736174693),
        (0.975, 7.0, 2.364624251592785),
        (0.975, 10.0, 2.2281388519862742),
        (0.975, 100.0, 1.983971518523552),
        (0.975, 1000.0, 1.962339080826408),
        (0.975, 1e6, 1.9599663568141067),
        (0.6, 3.0, 0.27667066233268985),
    ];
    for (p, df, want) in cases {
        assert_rel(student_t_quantile(p, df), want, 5e-15, &format!("t({p}, {df})"));
    }
    // The normal limit (t - z ≈ (z³ + z)/(4ν) = 1.2e-15·z at ν = 10¹⁵).
    assert_rel(
        student_t_quantile(0.975, 1e15),
        1.959963984540054,
        2e-15,
        "t(0.975, 1e15)",
    );
}

#[test]
fn student_t_quantile_is_symmetric_and_continuous() {
    for df in [1.0, 2.5, 30.0, 5e5] {
        for q in [0.75, 0.9375, 1.0 - 1e-9] {
            assert_eq!(student_t_quantile(1.0 - q, df), -student_t_quantile(q, df));
        }
        assert_eq!(student_t_quantile(0.5, df), 0.0);
    }
    // Across the switch from the beta inversion to Fisher's expansion at ν = 10⁴ (dt/dν is
    // -2.4e-8 there, so the step of 1e-7 moves t by 2.4e-15 only).
    let below = student_t_quantile(0.975, 1e4 - 1e-7);
    let above = student_t_quantile(0.975, 1e4);
    assert!((below - above).abs() < 2e-13, "{below} vs {above}");
    assert!(student_t_quantile(0.975, 0.0).is_nan());
    assert_eq!(student_t_quantile(1.0, 5.0), f64::INFINITY);
}

// ---------------------------------------------------------------------------------------------
// Incomplete beta and binomial

#[test]
fn incomplete_beta_known_values() {
    // I_x(2, 3) = P(Bin(4, x) ≥ 2) = 1 - (1-x)⁴ - 4x(1-x)³ = 0.5248 at x = 0.4.
    assert_rel(regularized_beta(2.0, 3.0, 0.4), 0.5248, 1e-15, "I_0.4(2, 3)");
    // I_x(½, ½) = (2/π) asin √x.
    let arcsine = 2.0 / std::f64::consts::PI * 0.3f64.sqrt().asin();
    assert_rel(regularized_beta(0.5, 0.5, 0.3), arcsine, 1e-15, "I_0.3(½, ½)");
    // mpmath, 50 digits, at the f64 arguments.
    assert_rel(
        regularized_beta(100.0, 200.0, 0.3),
        0.10884306564490976,
        1e-14,
        "I(100, 200)",
    );
    assert_rel(regularized_beta(50.0, 0.5, 0.99), 0.3173043978741974, 1e-15, "I(50, ½)");
    assert_eq!(regularized_beta(2.0, 3.0, 0.0), 0.0);
    assert_eq!(regularized_beta(2.0, 3.0, 1.0), 1.0);
    assert_rel(ln_beta(0.5, 0.5), std::f64::consts::PI.ln(), 1e-15, "ln B(½, ½)");
    // mpmath, 50 digits: Stirling's series with the large terms cancelled analytically.
    assert_rel(ln_beta(1e6, 2e6), -1909548.290968533, 1e-15, "ln B(1e6, 2e6)");
    assert_rel(ln_beta(0.5, 5e8), -9.442694385018533, 1e-15, "ln B(½, 5e8)");
}

#[test]
fn inverse_incomplete_beta_round_trips() {
    for (a, b) in [
        (0.5, 0.5),
        (1.0, 1.0),
        (2.0, 30.0),
        (30.0, 2.0),
        (7.0, 44.0),
        (400.0, 600.0),
    ] {
        for p in [1e-12, 0.025, 0.3, 0.5, 0.9, 0.975] {
            let x = inverse_regularized_beta(a, b, p);
            assert_rel(regularized_beta(a, b, x), p, 1e-11, &format!("I(I⁻¹({p}; {a}, {b}))"));
            // I_x(a, b) = 1 - I_{1-x}(b, a), where 1 - p is accurate enough to tell.
            if p >= 0.025 {
                let mirror = 1.0 - inverse_regularized_beta(b, a, 1.0 - p);
                assert!((x - mirror).abs() <= 4e-15, "{x} vs {mirror}");
            }
        }
    }
    assert_rel(inverse_regularized_beta(1.0, 1.0, 0.25), 0.25, 1e-15, "uniform");
}

#[test]
fn binomial_tails_match_direct_sums() {
    let (n, p) = (10u64, 0.3f64);
    let pmf = |k: u64| -> f64 {
        let choose = (0..k).fold(1.0, |c, j| c * (n - j) as f64 / (j + 1) as f64);
        choose * p.powi(k as i32) * (1.0 - p).powi((n - k) as i32)
    };
    for k in 0..n {
        let cdf: f64 = (0..=k).map(pmf).sum();
        let sf: f64 = (k + 1..=n).map(pmf).sum();
        assert_rel(binomial_cdf(k, n, p), cdf, 1e-13, &format!("P(X ≤ {k})"));
        assert_rel(binomial_sf(k, n, p), sf, 1e-13, &format!("P(X > {k})"));
    }
    assert_eq!((binomial_cdf(n, n, p), binomial_sf(n, n, p)), (1.0, 0.0));
}

#[test]
fn clopper_pearson_seven_of_fifty() {
    let (lo, hi) = clopper_pearson(7, 50, 0.95);
    assert!(
        (lo - 0.05819).abs() < 1e-5 && (hi - 0.26740).abs() < 1e-5,
        "({lo}, {hi})"
    );
    // mpmath, 40 digits.
    assert_rel(lo, 0.0581917003403721, 1e-13, "lower");
    assert_rel(hi, 0.267396002497008, 1e-13, "upper");
    // The defining tails: P(X ≥ 7 | lo) = P(X ≤ 7 | hi) = 2.5 %.
    assert!((binomial_sf(6, 50, lo) - 0.025).abs() < 1e-14);
    assert!((binomial_cdf(7, 50, hi) - 0.025).abs() < 1e-14);
}

#[test]
fn clopper_pearson_edges() {
    let (lo, hi) = clopper_pearson(0, 20, 0.95);
    assert_eq!(lo, 0.0);
    // k = 0: upper = 1 - (α/2)^(1/n).
    assert_rel(hi, 1.0 - 0.025f64.powf(1.0 / 20.0), 1e-13, "upper for k = 0");
    let (lo, hi) = clopper_pearson(20, 20, 0.95);
    assert_eq!(hi, 1.0);
    assert_rel(lo, 0.025f64.powf(1.0 / 20.0), 1e-13, "lower for k = n");
    // mpmath, from the exact binomial sums: (6.186725501906401e-7, 8.767247788145222e-6).
    let (lo, hi) = clopper_pearson(3, 1_000_000, 0.95);
    assert_rel(lo, 6.186725501906401e-7, 1e-13, "lower, 3 of 10⁶");
    assert_rel(hi, 8.767247788145222e-6, 1e-11, "upper, 3 of 10⁶");
}

#[test]
fn order_statistic_interval_for_a_quantile() {
    // n = 100, p = 0.1: P(B ≤ 4) = 0.0237 ≤ 2.5 % < P(B ≤ 5) = 0.0576, so l = 5;
    // P(B ≥ 17) = 0.0206 ≤ 2.5 % < P(B ≥ 16) = 0.0399, so u = 17.
    assert_eq!(quantile_interval(100, 0.1, 0.95), (Some(5), Some(17)));
    // n = 10: P(B = 0) = 0.9¹⁰ = 0.349 > 2.5 %, no lower bound; P(B ≥ 4) = 0.0128, u = 4.
    assert_eq!(quantile_interval(10, 0.1, 0.95), (None, Some(4)));
    assert_eq!(quantile_interval(3, 0.5, 0.95), (None, None));
    for (n, p) in [(1000u64, 0.1), (59, 0.5), (5000, 0.01)] {
        let tail = 0.025;
        let (l, u) = quantile_interval(n, p, 0.95);
        let (l, u) = (l.unwrap(), u.unwrap());
        assert!(
            binomial_cdf(l - 1, n, p) <= tail && binomial_cdf(l, n, p) > tail,
            "l = {l}"
        );
        assert!(
            binomial_sf(u - 1, n, p) <= tail && binomial_sf(u - 2, n, p) > tail,
            "u = {u}"
        );
    }
}
