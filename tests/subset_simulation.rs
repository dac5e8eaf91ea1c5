//! Issue 14 item 2: subset simulation on closed-form limit states with known probabilities.
//! Over 50 seeds with N = 2000 samples per level, the mean estimate lies within 3 standard
//! errors of p and the spread of the estimates agrees with the reported coefficient of
//! variation within a factor of 1.5.

use drumdrive::sampling::normal::{cdf, quantile};
use drumdrive::sampling::Stream;
use drumdrive::stats::subset::{subset_simulation, SubsetConfig, SubsetEstimate};
use rayon::prelude::*;

const SEEDS: u64 = 50;

fn config(dim: usize, threshold: f64, seed: u64) -> SubsetConfig {
    SubsetConfig {
        dim,
        samples_per_level: 2000,
        p0: 0.1,
        max_levels: 12,
        runs: 1,
        threshold,
        seed,
    }
}

/// `Σ z_i/√d`, a standard normal: `P(> β) = Φ(−β)`.
fn linear(u: &[Vec<f64>]) -> Vec<f64> {
    u.iter()
        .map(|v| v.iter().map(|&x| quantile(x)).sum::<f64>() / (v.len() as f64).sqrt())
        .collect()
}

/// Minus the four-branch series system (Au and Beck 2001 example; Schueremans and Van Gemert
/// 2005) with k = 7: failure when the minimum of the four branches is below 0.
fn four_branch(z: [f64; 2]) -> f64 {
    let [x1, x2] = z;
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let k = 7.0;
    let g = (3.0 + 0.1 * (x1 - x2).powi(2) - (x1 + x2) * s)
        .min(3.0 + 0.1 * (x1 - x2).powi(2) + (x1 + x2) * s)
        .min((x1 - x2) + k * s)
        .min((x2 - x1) + k * s);
    -g
}

/// The estimates of 50 seeds.
fn estimates(dim: usize, threshold: f64, response: fn(&[Vec<f64>]) -> Vec<f64>) -> Vec<SubsetEstimate> {
    (0..SEEDS)
        .into_par_iter()
        .map(|seed| subset_simulation(&config(dim, threshold, seed), &mut |u| response(u)))
        .collect()
}

/// Checks the 50 estimates against `p`.
fn check(name: &str, runs: &[SubsetEstimate], p: f64) {
    let n = runs.len() as f64;
    let mean = runs.iter().map(|e| e.p).sum::<f64>() / n;
    let sd = (runs.iter().map(|e| (e.p - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let reported = (runs.iter().map(|e| e.cov * e.cov).sum::<f64>() / n).sqrt();
    let spread = sd / mean;
    eprintln!(
        "{name}: p = {p:.4e}, mean p̂ = {mean:.4e}, spread {spread:.3}, reported CoV {reported:.3}, \
         {} evaluations per run",
        runs[0].evaluations
    );
    assert!(
        (mean - p).abs() < 3.0 * sd / n.sqrt(),
        "{name}: mean {mean:e} against {p:e}, se {:e}",
        sd / n.sqrt()
    );
    assert!(
        spread / reported < 1.5 && reported / spread < 1.5,
        "{name}: spread {spread} against the reported CoV {reported}"
    );
}

#[test]
fn linear_limit_state_in_100_dimensions() {
    let p = cdf(-4.0);
    assert!((p - 3.167e-5).abs() < 1e-8);
    check("linear d = 100", &estimates(100, 4.0, linear), p);
}

#[test]
fn linear_limit_state_in_800_dimensions() {
    check("linear d = 800", &estimates(800, 4.0, linear), cdf(-4.0));
}

#[test]
fn four_branch_series_system() {
    // The reference by plain Monte Carlo of the closed form, 1e7 samples (CoV 0.7 %).
    let stream = Stream::new(99, "four-branch/reference");
    let samples = 10_000_000u64;
    let hits = (0..samples)
        .into_par_iter()
        .filter(|&i| four_branch([quantile(stream.uniform(i, 0)), quantile(stream.uniform(i, 1))]) > 0.0)
        .count();
    let p = hits as f64 / samples as f64;
    assert!(
        (p - 2.2e-3).abs() < 0.1e-3,
        "the reference {p:e} is the literature's 2.2e-3"
    );
    let response: fn(&[Vec<f64>]) -> Vec<f64> = |u| {
        u.iter()
            .map(|v| four_branch([quantile(v[0]), quantile(v[1])]))
            .collect()
    };
    check("four-branch", &estimates(2, 0.0, response), p);
}

#[test]
fn the_estimate_is_the_same_bits_for_any_batch_size_seen_and_runs_combine() {
    // Two runs advance in one batch; each run alone gives the same estimate.
    let two = subset_simulation(
        &SubsetConfig {
            runs: 2,
            ..config(10, 3.0, 5)
        },
        &mut |u| linear(u),
    );
    assert_eq!(two.runs.len(), 2);
    let mean = (two.runs[0].p + two.runs[1].p) / 2.0;
    assert_eq!(two.p, mean);
    assert!(two.cov < two.runs[0].cov, "two runs are more precise than one");
    // The levels: thresholds rise, conditional p is p0 until the last, acceptance near 0.44.
    let levels = &two.runs[0].levels;
    assert!(levels.windows(2).all(|w| w[1].threshold > w[0].threshold));
    assert!(levels[..levels.len() - 1].iter().all(|l| l.conditional_p == 0.1));
    assert_eq!(levels.last().unwrap().threshold, 3.0);
    for l in &levels[1..] {
        let a = l.acceptance.unwrap();
        assert!((0.2..0.7).contains(&a), "acceptance {a} at level {}", l.level);
    }
    // Evaluated with a batch evaluator that sees the latent vectors one at a time: the same.
    let again = subset_simulation(
        &SubsetConfig {
            runs: 2,
            ..config(10, 3.0, 5)
        },
        &mut |u| u.iter().flat_map(|v| linear(std::slice::from_ref(v))).collect(),
    );
    assert_eq!(again, two);
}
