//! Tests of `drumdrive::sampling`: known answers, reproducibility, and the statistics of the
//! samples (moments within 4 standard errors, Kolmogorov–Smirnov below the 1 % critical value).

mod common;

use std::collections::HashSet;

use common::assert_rel;
use drumdrive::sampling::lhs::latin_uniform;
use drumdrive::sampling::normal;
use drumdrive::sampling::permutation::permute;
use drumdrive::sampling::philox::{fnv1a64, philox4x32_10, uniform_from_bits};
use drumdrive::sampling::poisson::{cap, count};
use drumdrive::sampling::{Distribution, Stream};

/// Draws per statistical check.
const N: usize = 20_000;
const SEED: u64 = 20_240_611;

// ---------------------------------------------------------------------------------------------
// Philox and streams

#[test]
fn philox_matches_random123_known_answers() {
    // Random123 tests/kat_vectors, philox4x32 10: counter, key, expected output.
    let cases: [([u32; 4], [u32; 2], [u32; 4]); 3] = [
        ([0; 4], [0; 2], [0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8]),
        (
            [u32::MAX; 4],
            [u32::MAX; 2],
            [0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd],
        ),
        (
            [0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344],
            [0xa4093822, 0x299f31d0],
            [0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1],
        ),
    ];
    for (counter, key, expected) in cases {
        assert_eq!(philox4x32_10(counter, key), expected, "counter {counter:08x?}");
    }
}

#[test]
fn fnv1a64_matches_reference_values() {
    assert_eq!(fnv1a64(b""), 0xcbf29ce484222325);
    assert_eq!(fnv1a64(b"a"), 0xaf63dc4c8601ec8c);
    assert_eq!(fnv1a64(b"foobar"), 0x85944171f73967e8);
}

#[test]
fn uniforms_are_strictly_inside_the_unit_interval() {
    assert_eq!(uniform_from_bits(0), 2f64.powi(-54));
    assert_eq!(uniform_from_bits(1), 2f64.powi(-53));
    assert_eq!(uniform_from_bits((1 << 53) - 1), 1.0 - 2f64.powi(-53));
    let stream = Stream::new(SEED, "design.mesh.stiffness");
    for instance in 0..200_000 {
        let u = stream.uniform(instance, 3);
        assert!(u > 0.0 && u < 1.0, "uniform {u} of instance {instance}");
    }
}

#[test]
fn uniforms_are_reproducible_and_keyed() {
    let a = Stream::new(7, "load.cutting_force");
    assert_eq!(a, Stream::new(7, "load.cutting_force"));
    // Pinned bits, also given by an independent Python transcription of the documented
    // construction: a change here changes every sample of every study.
    assert_eq!(a.key(), 0x1204_ea32_090a_24ee);
    assert_eq!(a.uniform(0, 0).to_bits(), 0x3f5f_bd08_c784_9e00);
    assert_eq!(a.uniform(u64::MAX, u32::MAX).to_bits(), 0x3fe6_0741_0536_8034);
    let others = [
        Stream::new(8, "load.cutting_force"),
        Stream::new(7, "load.cutting_forcf"),
        Stream::new(7, ""),
    ];
    for other in others {
        assert_ne!(other.key(), a.key());
        assert_ne!(other.uniform(0, 0), a.uniform(0, 0));
    }
    // Instance and draw both address distinct counters, in either order of evaluation.
    let forward: Vec<f64> = (0..100).map(|i| a.uniform(i, 1)).collect();
    let backward: Vec<f64> = (0..100).rev().map(|i| a.uniform(i, 1)).collect();
    assert!(forward.iter().eq(backward.iter().rev()));
    assert_ne!(a.uniform(1, 0), a.uniform(0, 1));
    assert_ne!(a.uniform(1 << 32, 0), a.uniform(1, 0));
}

#[test]
fn uniform_stream_has_uniform_moments_and_distribution() {
    let stream = Stream::new(SEED, "uniform.check");
    let draws: Vec<f64> = (0..N as u64).map(|i| stream.uniform(i, 0)).collect();
    check_distribution(&Distribution::Uniform { min: 0.0, max: 1.0 }, &draws);
}

// ---------------------------------------------------------------------------------------------
// The normal distribution

#[test]
fn inverse_normal_cdf_known_values() {
    assert_rel(normal::quantile(0.975), 1.959963984540054, 4e-16, "Φ⁻¹(0.975)");
    assert_rel(normal::quantile(1e-10), -6.361340902404056, 4e-16, "Φ⁻¹(1e-10)");
    // References from 400-digit arithmetic (mpmath), at the f64 arguments.
    assert_rel(normal::quantile(1e-300), -37.0470962993612, 1e-15, "Φ⁻¹(1e-300)");
    assert_rel(normal::quantile(0.3), -0.5244005127080408, 1e-15, "Φ⁻¹(0.3)");
    assert_eq!(normal::quantile(0.5), 0.0);
    assert_eq!(normal::quantile(0.0), f64::NEG_INFINITY);
    assert_eq!(normal::quantile(1.0), f64::INFINITY);
    assert!(normal::quantile(1.5).is_nan());
    for p in [1e-200, 1e-7, 0.01, 0.2, 0.4, 0.45] {
        let q = 1.0 - p;
        assert_eq!(normal::quantile(q), -normal::quantile(1.0 - q), "symmetry at {p}");
    }
}

#[test]
fn normal_cdf_known_values() {
    assert_rel(normal::cdf(-1.0), 0.15865525393145705, 1e-15, "Φ(-1)");
    assert_rel(normal::cdf(-10.0), 7.619853024160526e-24, 1e-14, "Φ(-10)");
    assert_rel(normal::cdf(-30.0), 4.906713927148187e-198, 1e-13, "Φ(-30)");
    assert_rel(normal::erfc(1.0), 0.15729920705028513, 1e-15, "erfc(1)");
    assert_eq!(normal::cdf(0.0), 0.5);
    assert_eq!(normal::cdf(f64::NEG_INFINITY), 0.0);
    assert_eq!(normal::cdf(f64::INFINITY), 1.0);
}

#[test]
fn normal_cdf_inverts_the_quantile() {
    let mut p = 1e-300;
    while p < 0.5 {
        let x = normal::quantile(p);
        // Φ near x carries a relative error of order x²·ε from the rounding of x/√2, and the
        // relative error of x is amplified by x² too.
        let tol = 1e-15 * (1.0 + x * x);
        assert_rel(normal::cdf(x), p, tol, &format!("Φ(Φ⁻¹({p:e}))"));
        assert_rel(normal::cdf(-x), 1.0 - p, 4e-16, &format!("1 - Φ(Φ⁻¹({p:e}))"));
        p *= 1.7;
    }
}

// ---------------------------------------------------------------------------------------------
// Distributions: moments and Kolmogorov–Smirnov on 20 000 draws

/// Checks the sample mean and variance against the closed forms (within 4 standard errors,
/// the variance's from the sample fourth moment) and the Kolmogorov–Smirnov statistic against
/// the 1 % critical value 1.63/√n.
fn check_distribution(dist: &Distribution, draws: &[f64]) {
    let n = draws.len() as f64;
    let mean = draws.iter().sum::<f64>() / n;
    let m2 = draws.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    let m4 = draws.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n;
    let variance = m2 * n / (n - 1.0);
    let se_mean = (dist.variance() / n).sqrt();
    let se_variance = ((m4 - m2 * m2) / n).sqrt();
    assert!(
        (mean - dist.mean()).abs() < 4.0 * se_mean,
        "{dist}: sample mean {mean} vs {} (se {se_mean})",
        dist.mean()
    );
    assert!(
        (variance - dist.variance()).abs() < 4.0 * se_variance,
        "{dist}: sample variance {variance} vs {} (se {se_variance})",
        dist.variance()
    );
    let ks = kolmogorov_smirnov(dist, draws);
    assert!(ks < 1.63 / n.sqrt(), "{dist}: KS statistic {ks}");
}

/// sup |F_n - F| of the sample against the distribution's CDF.
fn kolmogorov_smirnov(dist: &Distribution, draws: &[f64]) -> f64 {
    let mut sorted = draws.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len() as f64;
    sorted
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            let f = dist.cdf(x);
            (f - i as f64 / n).max((i + 1) as f64 / n - f)
        })
        .fold(0.0, f64::max)
}

fn sample(dist: &Distribution, path: &str) -> Vec<f64> {
    let stream = Stream::new(SEED, path);
    (0..N as u64).map(|i| dist.quantile(stream.uniform(i, 0))).collect()
}

fn test_distributions() -> Vec<Distribution> {
    vec![
        Distribution::Normal {
            mean: 10.0,
            sd: 2.0,
            min: None,
            max: None,
        },
        Distribution::Normal {
            mean: 10.0,
            sd: 2.0,
            min: Some(7.0),
            max: Some(16.0),
        },
        Distribution::Normal {
            mean: 5.0,
            sd: 1.0,
            min: Some(5.0),
            max: None,
        },
        Distribution::Normal {
            mean: 0.3,
            sd: 0.1,
            min: None,
            max: Some(0.35),
        },
        Distribution::Uniform { min: -1.0, max: 3.0 },
        Distribution::LogNormal { median: 2.0, gsd: 1.5 },
        Distribution::Triangular {
            min: 1.0,
            mode: 2.0,
            max: 5.0,
        },
        Distribution::Triangular {
            min: 0.0,
            mode: 0.0,
            max: 1.0,
        },
    ]
}

#[test]
fn distributions_match_their_moments_and_cdf() {
    for (k, dist) in test_distributions().iter().enumerate() {
        check_distribution(dist, &sample(dist, &format!("dist.{k}")));
    }
}

#[test]
fn distribution_closed_forms() {
    let ln = Distribution::LogNormal { median: 2.0, gsd: 1.5 };
    let s = 1.5f64.ln();
    assert_rel(ln.mean(), 2.0 * (0.5 * s * s).exp(), 1e-15, "lognormal mean");
    assert_rel(ln.variance(), 4.0 * (s * s).exp() * ((s * s).exp() - 1.0), 1e-14, "var");
    assert_rel(ln.quantile(0.5), 2.0, 1e-15, "lognormal median");
    let tri = Distribution::Triangular {
        min: 1.0,
        mode: 2.0,
        max: 5.0,
    };
    assert_rel(tri.mean(), 8.0 / 3.0, 1e-15, "triangular mean");
    assert_rel(
        tri.variance(),
        (1.0 + 4.0 + 25.0 - 2.0 - 5.0 - 10.0) / 18.0,
        1e-15,
        "var",
    );
    assert_rel(tri.quantile(0.25), 2.0, 1e-15, "triangular F(mode) = 1/4");
    // Half-normal: mean sd·√(2/π), variance sd²(1 - 2/π).
    let half = Distribution::Normal {
        mean: 5.0,
        sd: 1.0,
        min: Some(5.0),
        max: None,
    };
    let two_over_pi = 2.0 / std::f64::consts::PI;
    assert_rel(half.mean(), 5.0 + two_over_pi.sqrt(), 1e-15, "half-normal mean");
    assert_rel(half.variance(), 1.0 - two_over_pi, 1e-14, "half-normal variance");
    let plain = Distribution::Normal {
        mean: 10.0,
        sd: 2.0,
        min: None,
        max: None,
    };
    assert_eq!((plain.mean(), plain.variance()), (10.0, 4.0));
}

#[test]
fn cdf_inverts_quantile() {
    for dist in test_distributions() {
        for k in 1..100 {
            let u = k as f64 / 100.0;
            let x = dist.quantile(u);
            assert!((dist.cdf(x) - u).abs() < 1e-12, "{dist}: F(F⁻¹({u})) = {}", dist.cdf(x));
        }
    }
}

#[test]
fn truncated_normal_stays_within_bounds() {
    let extremes = [
        uniform_from_bits(0),
        uniform_from_bits(1),
        1e-300,
        0.5,
        1.0 - 2f64.powi(-53),
    ];
    let cases = [
        (0.0, 1.0, Some(-1e-9), Some(1e-9)),
        (0.0, 1.0, Some(0.0), None),
        (0.0, 1.0, None, Some(0.0)),
        (100.0, 1e-3, Some(99.9999), Some(100.5)),
        (0.0, 1.0, Some(-0.5), Some(12.0)),
        (0.0, 1.0, Some(-12.0), Some(0.5)),
    ];
    for (k, (mean, sd, min, max)) in cases.into_iter().enumerate() {
        let dist = Distribution::Normal { mean, sd, min, max };
        let (lo, hi) = dist.support();
        let stream = Stream::new(SEED, &format!("trunc.{k}"));
        let uniforms = (0..N as u64).map(|i| stream.uniform(i, 0));
        for u in uniforms.chain(extremes) {
            let x = dist.quantile(u);
            assert!(lo <= x && x <= hi, "{dist}: F⁻¹({u:e}) = {x} outside [{lo}, {hi}]");
        }
    }
}

#[test]
fn truncated_normal_is_accurate_in_the_far_tails() {
    // References: 60-digit arithmetic (mpmath) of the truncated-normal inverse CDF.
    let above = Distribution::Normal {
        mean: 0.0,
        sd: 1.0,
        min: Some(-1.0),
        max: None,
    };
    let x = above.quantile(1.0 - 2f64.powi(-53));
    assert_rel(x, 8.230254527416001, 1e-14, "N(0,1) on [-1, ∞) at 1 - 2^-53");
    let below = Distribution::Normal {
        mean: 0.0,
        sd: 1.0,
        min: None,
        max: Some(1.0),
    };
    let x = below.quantile(2f64.powi(-54));
    assert_rel(x, -8.312878641935354, 1e-14, "N(0,1) on (-∞, 1] at 2^-54");
}

#[test]
fn validation_rejects_bad_parameters_naming_field_and_value() {
    let bad = [
        (
            Distribution::Normal {
                mean: 1.0,
                sd: -0.5,
                min: None,
                max: None,
            },
            "-0.5",
        ),
        (
            Distribution::Normal {
                mean: 1.0,
                sd: 0.1,
                min: Some(2.0),
                max: Some(3.0),
            },
            "min = 2",
        ),
        (
            Distribution::Normal {
                mean: 5.0,
                sd: 0.1,
                min: Some(1.0),
                max: Some(4.0),
            },
            "max = 4",
        ),
        (
            Distribution::Normal {
                mean: 1.0,
                sd: 0.1,
                min: Some(1.0),
                max: Some(1.0),
            },
            "max = 1",
        ),
        (
            Distribution::Normal {
                mean: 1.0,
                sd: 0.1,
                min: None,
                max: Some(f64::NAN),
            },
            "NaN",
        ),
        (Distribution::Uniform { min: 2.0, max: 2.0 }, "min = 2"),
        (Distribution::LogNormal { median: 1.0, gsd: 1.0 }, "gsd = 1"),
        (Distribution::LogNormal { median: 1.0, gsd: 0.5 }, "gsd = 0.5"),
        (Distribution::LogNormal { median: -1.0, gsd: 2.0 }, "median = -1"),
        (
            Distribution::Triangular {
                min: 0.0,
                mode: 3.0,
                max: 2.0,
            },
            "mode = 3",
        ),
        (
            Distribution::Triangular {
                min: 2.0,
                mode: 2.0,
                max: 1.0,
            },
            "min = 2",
        ),
    ];
    for (dist, value) in bad {
        let err = dist.validate("gear.backlash", f64::NEG_INFINITY).unwrap_err();
        assert!(err.contains("gear.backlash"), "{err}");
        assert!(err.contains(value), "{err} should name {value}");
        assert!(err.contains("allowed"), "{err} should say what is allowed");
    }
}

#[test]
fn validation_enforces_the_physical_minimum() {
    let positive = [
        Distribution::Normal {
            mean: 5.0,
            sd: 1.0,
            min: None,
            max: None,
        },
        Distribution::Normal {
            mean: 5.0,
            sd: 1.0,
            min: Some(-1.0),
            max: None,
        },
        Distribution::Uniform { min: -0.1, max: 1.0 },
        Distribution::Triangular {
            min: -1.0,
            mode: 0.0,
            max: 1.0,
        },
    ];
    for dist in positive {
        let err = dist.validate("motor.inertia", 0.0).unwrap_err();
        assert!(
            err.contains("motor.inertia") && err.contains("physical minimum 0"),
            "{err}"
        );
    }
    let lognormal = Distribution::LogNormal { median: 1.0, gsd: 2.0 };
    assert!(lognormal.validate("x", 0.0).is_ok());
    assert!(lognormal.validate("x", 0.5).is_err());
    let ok = [
        Distribution::Normal {
            mean: 5.0,
            sd: 1.0,
            min: Some(0.0),
            max: None,
        },
        Distribution::Normal {
            mean: 5.0,
            sd: 1.0,
            min: Some(5.0),
            max: Some(5.5),
        },
        Distribution::Uniform { min: 0.0, max: 1.0 },
        Distribution::Triangular {
            min: 0.0,
            mode: 0.0,
            max: 1.0,
        },
    ];
    for dist in ok {
        assert_eq!(dist.validate("motor.inertia", 0.0), Ok(()), "{dist}");
    }
    let unbounded = Distribution::Normal {
        mean: 0.0,
        sd: 1.0,
        min: None,
        max: None,
    };
    assert_eq!(unbounded.validate("offset", f64::NEG_INFINITY), Ok(()));
}

// ---------------------------------------------------------------------------------------------
// Permutations and Latin hypercubes

#[test]
fn feistel_permutation_is_a_bijection() {
    for n in [1u64, 2, 3, 4, 5, 7, 16, 17, 1000, 4097] {
        for key in [0u64, 1, 0xdead_beef_cafe_f00d] {
            let image: HashSet<u64> = (0..n).map(|i| permute(key, n, i)).collect();
            assert_eq!(image.len() as u64, n, "n = {n}, key = {key}: not injective");
            assert!(image.iter().all(|&s| s < n), "n = {n}, key = {key}: out of range");
        }
    }
}

#[test]
fn feistel_permutation_depends_on_the_key() {
    let n = 1000;
    let a: Vec<u64> = (0..n).map(|i| permute(1, n, i)).collect();
    let b: Vec<u64> = (0..n).map(|i| permute(2, n, i)).collect();
    let same = a.iter().zip(&b).filter(|(x, y)| x == y).count();
    assert!(same < 20, "{same} of {n} images agree between keys");
    let fixed = a.iter().enumerate().filter(|&(i, &s)| i as u64 == s).count();
    assert!(fixed < 20, "{fixed} fixed points");
    assert_eq!(permute(1, n, 123), a[123], "reproducible");
}

#[test]
#[should_panic(expected = "outside")]
fn permutation_rejects_an_index_outside_the_domain() {
    permute(0, 10, 10);
}

#[test]
fn latin_hypercube_has_one_sample_per_stratum() {
    for n in [1u64, 7, 1000, 4097] {
        let mut columns = Vec::new();
        for parameter in ["design.a", "design.b", "load.c"] {
            let stream = Stream::new(SEED, parameter);
            let column: Vec<f64> = (0..n).map(|i| latin_uniform(&stream, n, i)).collect();
            assert!(column.iter().all(|&u| u > 0.0 && u < 1.0), "{parameter}: u ∉ (0, 1)");
            let mut strata: Vec<u64> = column.iter().map(|&u| (u * n as f64) as u64).collect();
            strata.sort_unstable();
            assert!(
                strata.iter().copied().eq(0..n),
                "{parameter}, n = {n}: strata {strata:?}"
            );
            columns.push(column);
        }
        if n > 7 {
            assert_ne!(columns[0], columns[1], "parameters must be paired at random");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Poisson counts

#[test]
fn poisson_counts_have_poisson_moments() {
    for (k, mean) in [0.12, 3.7, 1000.0].into_iter().enumerate() {
        let stream = Stream::new(SEED, &format!("poisson.{k}"));
        let counts: Vec<f64> = (0..N as u64)
            .map(|i| count(mean, stream.uniform(i, 0)) as f64)
            .collect();
        let n = N as f64;
        let m = counts.iter().sum::<f64>() / n;
        let v = counts.iter().map(|c| (c - m).powi(2)).sum::<f64>() / (n - 1.0);
        // Var of the sample variance: (μ4 - σ⁴)/n with μ4 = λ + 3λ² for the Poisson law.
        let se_mean = (mean / n).sqrt();
        let se_var = ((mean + 2.0 * mean * mean) / n).sqrt();
        assert!((m - mean).abs() < 4.0 * se_mean, "λ = {mean}: mean {m}");
        assert!((v - mean).abs() < 4.0 * se_var, "λ = {mean}: variance {v}");
    }
}

#[test]
fn poisson_count_is_the_inverse_cdf() {
    // λ = 0.12: F(0) = e^-0.12 = 0.88692..., F(1) = 1.12·e^-0.12 = 0.99335...
    assert_eq!(count(0.12, 0.5), 0);
    assert_eq!(count(0.12, 0.886), 0);
    assert_eq!(count(0.12, 0.887), 1);
    assert_eq!(count(0.12, 0.993), 1);
    assert_eq!(count(0.12, 0.994), 2);
    assert_eq!(count(0.0, 0.999), 0);
    assert!(count(0.12, 1.0 - 2f64.powi(-53)) <= 10);
    // Monotone in u.
    let counts: Vec<u64> = (1..1000).map(|k| count(37.0, k as f64 / 1000.0)).collect();
    assert!(counts.windows(2).all(|w| w[0] <= w[1]));
}

#[test]
fn poisson_cap_bounds_the_tail() {
    // By hand, λ = 2·0.06 = 0.12, p_k = e^-λ λ^k/k!:
    // P(N > 6) = p_7 + p_8 + ... = 6.30e-11 + 9.46e-13 + 1.26e-14 + ... = 6.40e-11 > 1e-12,
    // P(N > 7) = p_8 + p_9 + ...  = 9.46e-13 + 1.26e-14 + 1.5e-16 + ... = 9.59e-13 ≤ 1e-12.
    assert_eq!(cap(2.0 * 0.06), 7);
    // 60-digit references: P(N > 23) = 2.02e-12, P(N > 24) = 2.98e-13 for λ = 3.7;
    // P(N > 1229) = 1.20e-12, P(N > 1230) = 9.75e-13 for λ = 1000.
    assert_eq!(cap(3.7), 24);
    assert_eq!(cap(1000.0), 1230);
    assert_eq!(cap(0.0), 0);
}
