//! Subset simulation for rare exceedances (issue 14 item 2): Au and Beck, Probabilistic
//! Engineering Mechanics 16 (2001) 263–277, with the adaptive conditional sampler (aCS) of
//! Papaioannou, Betz, Zwirglmaier and Straub, Probabilistic Engineering Mechanics 41 (2015)
//! 89–103.
//!
//! A pure module over a batch evaluator: latent vectors `u ∈ (0, 1)^d` in, one response each
//! out; the event is `response > threshold`. The sampler moves in standard-normal space,
//! `z = Φ⁻¹(u)`, and hands the evaluator `Φ(z)`.
//!
//! - **Levels.** Level 0 is N plain draws. At each level the intermediate threshold `b` is
//!   the response of the N·p0-th largest sample (ties by a stable sort on response, then
//!   evaluation index), and those N·p0 samples seed as many Markov chains of 1/p0 states
//!   each, which make the next level's N samples inside `{response ≥ b}`. When `b` reaches
//!   the threshold (or at `max_levels`), the last level's fraction beyond the threshold is
//!   `P_m`, and `p̂ = p0^(m−1)·P_m`.
//! - **aCS proposals.** Component k moves as `z′_k = ρ_k·z_k + σ_k·ε_k` with
//!   `σ_k = min(1, λ·σ̂_k)`, `ρ_k = √(1 − σ_k²)` and `σ̂_k` the seeds' sample standard
//!   deviation; the proposal is accepted when its response is `≥ b`. `λ` starts at 0.6 at
//!   level 1 and after every step is adapted towards the acceptance rate 0.44 as
//!   `ln λ ← ln λ + (â − 0.44)/√s` (step s of the level, â the step's acceptance rate over the
//!   chains); each level starts from the λ the level below ended with, as the reference
//!   implementation does (the ERA group's `SuS`/`aCS` code passes λ from level to level).
//!   Starting every level at 0.6 left the upper levels of the 852-dimensional seam study at an
//!   acceptance of 0.08–0.14.
//!   Papaioannou et al. adapt after each group of chains run in sequence; here the chains
//!   advance together, so that each batch the evaluator sees holds all of them, and the
//!   adaptation follows the steps instead.
//! - **Coefficient of variation** (Au and Beck, eqs. 18–29): `δ² = Σ_j δ_j²`, with
//!   `δ_j² = (1 − P_j)/(N·P_j)·(1 + γ_j)` and `γ_j` from the correlation of the exceedance
//!   indicator along the chains of level j − 1 (0 for the plain level 0).
//! - **Runs.** `runs` independent runs advance in the same batches, and their estimates are
//!   averaged: `p̂ = mean p̂_r`, with `δ` the root mean square of the runs' `δ_r` over √runs;
//!   with two runs or more, the spread of the `p̂_r` gives a second CoV that does not rest on
//!   γ ([`SubsetEstimate::runs_cov`]).
//! - **Random numbers.** Every draw is a keyed Philox uniform of the stream
//!   `subset/run<r>/level<l>` at counter `chain·(1/p0) + step` (the sample, at level 0) and
//!   draw `component`, so the result is the same bits for any batch evaluation order.
//! - **Tags and support.** [`subset_simulation_tagged`] tells the evaluator where each latent
//!   vector sits ([`Tag`]) and skips the vectors outside the model's support (an inclusion
//!   count above its cap): such a proposal is rejected without an evaluation, as if its
//!   response were −∞ (a plain draw outside the support, probability ≤ 1e-12 a draw, counts
//!   as a non-exceeding sample).

use crate::sampling::normal::{cdf, quantile};
use crate::sampling::Stream;

/// The settings of a subset simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubsetConfig {
    /// Latent dimension d.
    pub dim: usize,
    /// Samples per level N.
    pub samples_per_level: usize,
    /// Conditional probability of a level, p0 (N·p0 and 1/p0 whole numbers).
    pub p0: f64,
    /// Most levels, level 0 included.
    pub max_levels: usize,
    /// Independent runs advanced together.
    pub runs: usize,
    /// The event is `response > threshold`.
    pub threshold: f64,
    pub seed: u64,
}

/// One level of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Level {
    /// 0 for the plain draws.
    pub level: usize,
    /// The level's threshold: the intermediate `b`, or the event's threshold at the last.
    pub threshold: f64,
    /// The fraction of the level's samples at or beyond it (p0, or `P_m` at the last level).
    pub conditional_p: f64,
    /// Samples of the level (N).
    pub samples: usize,
    /// Acceptance rate of the chains that made the level's samples (null for level 0).
    pub acceptance: Option<f64>,
    /// Chain correlation factor γ of the level's estimate (0 for level 0).
    pub gamma: f64,
}

/// One run's estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct RunEstimate {
    pub p: f64,
    pub cov: f64,
    pub levels: Vec<Level>,
}

/// The combined estimate of all runs.
#[derive(Debug, Clone, PartialEq)]
pub struct SubsetEstimate {
    pub p: f64,
    /// Au and Beck's CoV, from the levels' conditional p and the chains' γ.
    pub cov: f64,
    /// The CoV of `p` from the spread of the runs' own estimates, `sd(p̂_r)/(p̂·√R)` (sample
    /// sd), for R ≥ 2 runs: a check on `cov`, which rests on γ. Where the event has several
    /// regions that chains rarely cross between, γ underestimates the chains' correlation and
    /// this is the larger.
    pub runs_cov: Option<f64>,
    /// Responses evaluated, all runs.
    pub evaluations: u64,
    pub runs: Vec<RunEstimate>,
}

/// Where an evaluated latent vector sits in the algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tag {
    pub run: usize,
    pub level: usize,
    /// Level 0: the sample's index in its run; above: the chain (the rank of its seed among
    /// the level's seeds, in evaluation order).
    pub chain: usize,
    /// Level 0: 0; above: the chain's step 1 … 1/p0 − 1 (step 0 is the seed, evaluated at
    /// the level below).
    pub step: usize,
}

/// One run's state at the current level.
struct Run {
    /// The level's samples as standard normals and their responses, in evaluation order.
    z: Vec<Vec<f64>>,
    response: Vec<f64>,
    /// Indicator sequences of the chains that made the samples (chain-major), for γ.
    chains: usize,
    levels: Vec<Level>,
    acceptance: Option<f64>,
    /// The aCS scale λ the last level's chains ended with (0.6 before level 1).
    lambda: f64,
    done: Option<RunEstimate>,
}

/// A batch evaluator that is told where each latent vector sits: latent vectors and their
/// tags in, one response each out.
pub type TaggedEvaluator<'a> = dyn FnMut(&[Vec<f64>], &[Tag]) -> Vec<f64> + 'a;

/// The batch evaluator of [`subset_simulation_tagged`] and what it may evaluate.
struct Evaluator<'a> {
    admissible: &'a dyn Fn(&[f64]) -> bool,
    evaluate: &'a mut TaggedEvaluator<'a>,
    /// Responses evaluated so far.
    count: u64,
}

impl Evaluator<'_> {
    /// The responses of `z` (handed over as uniforms `Φ(z)`, with their `tags`) in one
    /// batch; an inadmissible vector is not evaluated and has response −∞.
    fn batch(&mut self, z: &[Vec<f64>], tags: &[Tag]) -> Vec<f64> {
        let u: Vec<Vec<f64>> = z.iter().map(|v| v.iter().map(|&x| cdf(x)).collect()).collect();
        let keep: Vec<bool> = u.iter().map(|v| (self.admissible)(v)).collect();
        let (mut kept_u, mut kept_tags) = (Vec::new(), Vec::new());
        for ((v, t), k) in u.into_iter().zip(tags).zip(&keep) {
            if *k {
                kept_u.push(v);
                kept_tags.push(*t);
            }
        }
        let r = (self.evaluate)(&kept_u, &kept_tags);
        assert_eq!(
            r.len(),
            kept_u.len(),
            "the evaluator returns one response per latent vector"
        );
        self.count += kept_u.len() as u64;
        let mut r = r.into_iter();
        keep.iter()
            .map(|&k| {
                if k {
                    r.next().expect("one per kept")
                } else {
                    f64::NEG_INFINITY
                }
            })
            .collect()
    }
}

/// The standard normal behind uniform `draw` of `instance` in `stream`.
fn normal(stream: &Stream, instance: u64, draw: usize) -> f64 {
    quantile(stream.uniform(instance, draw as u32))
}

/// γ of a level whose N samples come from `chains` chains (chain-major) with exceedance
/// indicators `hit` and fraction `p` (Au and Beck, eqs. 25–29).
fn gamma(hit: &[bool], chains: usize, p: f64) -> f64 {
    let n = hit.len();
    let len = n / chains;
    let r0 = p * (1.0 - p);
    if chains == 0 || len < 2 || r0 <= 0.0 {
        return 0.0;
    }
    let mut g = 0.0;
    for k in 1..len {
        let mut sum = 0.0;
        for c in 0..chains {
            let chain = &hit[c * len..(c + 1) * len];
            sum += (0..len - k).filter(|&t| chain[t] && chain[t + k]).count() as f64;
        }
        let rk = sum / (n - k * chains) as f64 - p * p;
        g += (1.0 - (k * chains) as f64 / n as f64) * rk / r0;
    }
    2.0 * g
}

/// Runs subset simulation as the module documentation says, every latent vector admissible.
pub fn subset_simulation(cfg: &SubsetConfig, evaluate: &mut dyn FnMut(&[Vec<f64>]) -> Vec<f64>) -> SubsetEstimate {
    subset_simulation_tagged(cfg, &|_| true, &mut |u, _| evaluate(u))
}

/// Runs subset simulation as the module documentation says, handing `evaluate` each batch's
/// tags and skipping the latent vectors that `admissible` refuses.
pub fn subset_simulation_tagged(
    cfg: &SubsetConfig,
    admissible: &dyn Fn(&[f64]) -> bool,
    evaluate: &mut TaggedEvaluator,
) -> SubsetEstimate {
    let n = cfg.samples_per_level;
    let seeds = (n as f64 * cfg.p0).round() as usize;
    let steps = n / seeds;
    assert!(seeds >= 1 && seeds * steps == n, "N·p0 and 1/p0 must be whole numbers");
    let mut evaluator = Evaluator {
        admissible,
        evaluate,
        count: 0,
    };
    // Level 0: plain draws of every run, one batch.
    let mut z0: Vec<Vec<f64>> = Vec::with_capacity(cfg.runs * n);
    let mut tags = Vec::with_capacity(cfg.runs * n);
    for r in 0..cfg.runs {
        let stream = Stream::new(cfg.seed, &format!("subset/run{r}/level0"));
        z0.extend((0..n).map(|i| (0..cfg.dim).map(|k| normal(&stream, i as u64, k)).collect::<Vec<f64>>()));
        tags.extend((0..n).map(|i| Tag {
            run: r,
            level: 0,
            chain: i,
            step: 0,
        }));
    }
    let r0 = evaluator.batch(&z0, &tags);
    let mut runs: Vec<Run> = (0..cfg.runs)
        .map(|r| Run {
            z: z0[r * n..(r + 1) * n].to_vec(),
            response: r0[r * n..(r + 1) * n].to_vec(),
            chains: 0,
            levels: Vec::new(),
            acceptance: None,
            lambda: 0.6,
            done: None,
        })
        .collect();
    for level in 0..cfg.max_levels {
        // Each run's threshold for the next level, its seeds, or its end.
        let mut next: Vec<(usize, f64, Vec<usize>)> = Vec::with_capacity(runs.len());
        for (index, run) in runs.iter_mut().enumerate().filter(|(_, r)| r.done.is_none()) {
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|&a, &b| run.response[a].total_cmp(&run.response[b]).then(a.cmp(&b)));
            let b = run.response[order[n - seeds]];
            let last = b >= cfg.threshold || level + 1 == cfg.max_levels;
            let (at, hit): (f64, Vec<bool>) = if last {
                (cfg.threshold, run.response.iter().map(|&x| x > cfg.threshold).collect())
            } else {
                (b, run.response.iter().map(|&x| x >= b).collect())
            };
            let p = if last {
                hit.iter().filter(|&&h| h).count() as f64 / n as f64
            } else {
                cfg.p0
            };
            run.levels.push(Level {
                level,
                threshold: at,
                conditional_p: p,
                samples: n,
                acceptance: run.acceptance,
                gamma: if level == 0 { 0.0 } else { gamma(&hit, run.chains, p) },
            });
            if last {
                run.done = Some(finish(&run.levels, n));
            } else {
                next.push((index, b, order[n - seeds..].to_vec()));
            }
        }
        if runs.iter().all(|r| r.done.is_some()) {
            break;
        }
        advance_chains(cfg, level + 1, &mut runs, &next, steps, &mut evaluator);
    }
    let estimates: Vec<RunEstimate> = runs.into_iter().map(|r| r.done.expect("every run ends")).collect();
    let count = estimates.len() as f64;
    let p = estimates.iter().map(|e| e.p).sum::<f64>() / count;
    let finite: Vec<f64> = estimates.iter().map(|e| e.cov).filter(|c| c.is_finite()).collect();
    let rms = (finite.iter().map(|c| c * c).sum::<f64>() / finite.len().max(1) as f64).sqrt();
    SubsetEstimate {
        p,
        cov: if finite.is_empty() {
            f64::INFINITY
        } else {
            rms / count.sqrt()
        },
        runs_cov: runs_cov(&estimates, p),
        evaluations: evaluator.count,
        runs: estimates,
    }
}

/// `sd(p̂_r)/(p̂·√R)` of the runs' estimates around their mean `p`, for R ≥ 2.
fn runs_cov(estimates: &[RunEstimate], p: f64) -> Option<f64> {
    let r = estimates.len();
    if r < 2 {
        return None;
    }
    let var = estimates.iter().map(|e| (e.p - p) * (e.p - p)).sum::<f64>() / (r - 1) as f64;
    Some(var.sqrt() / (p * (r as f64).sqrt()))
}

/// A run's estimate from its levels: `p̂ = Π P_j` and `δ² = Σ (1 − P_j)/(N·P_j)·(1 + γ_j)`.
fn finish(levels: &[Level], n: usize) -> RunEstimate {
    let p = levels.iter().map(|l| l.conditional_p).product::<f64>();
    let var: f64 = levels
        .iter()
        .map(|l| (1.0 - l.conditional_p) / (n as f64 * l.conditional_p) * (1.0 + l.gamma))
        .sum();
    RunEstimate {
        p,
        cov: var.sqrt(),
        levels: levels.to_vec(),
    }
}

/// Makes level `level`'s samples of every run still going: its seeds' chains advanced
/// `steps − 1` times together, one batch per step.
fn advance_chains(
    cfg: &SubsetConfig,
    level: usize,
    runs: &mut [Run],
    next: &[(usize, f64, Vec<usize>)],
    steps: usize,
    evaluator: &mut Evaluator,
) {
    // The runs still going, with their threshold, seeds, σ̂ and stream.
    struct Going {
        run: usize,
        b: f64,
        state: Vec<Vec<f64>>,
        response: Vec<f64>,
        sigma_hat: Vec<f64>,
        lambda: f64,
        stream: Stream,
        samples: Vec<Vec<Vec<f64>>>,
        responses: Vec<Vec<f64>>,
        accepted: usize,
    }
    let mut going: Vec<Going> = next
        .iter()
        .map(|(r, b, seed_idx)| {
            let r = *r;
            let run = &runs[r];
            let state: Vec<Vec<f64>> = seed_idx.iter().map(|&i| run.z[i].clone()).collect();
            let response: Vec<f64> = seed_idx.iter().map(|&i| run.response[i]).collect();
            let sigma_hat = (0..cfg.dim)
                .map(|k| {
                    let m = state.iter().map(|z| z[k]).sum::<f64>() / state.len() as f64;
                    let v = state.iter().map(|z| (z[k] - m) * (z[k] - m)).sum::<f64>();
                    (v / (state.len().max(2) - 1) as f64).sqrt()
                })
                .collect();
            Going {
                run: r,
                b: *b,
                samples: state.iter().map(|z| vec![z.clone()]).collect(),
                responses: response.iter().map(|&x| vec![x]).collect(),
                state,
                response,
                sigma_hat,
                lambda: run.lambda,
                stream: Stream::new(cfg.seed, &format!("subset/run{r}/level{level}")),
                accepted: 0,
            }
        })
        .collect();
    for step in 1..steps {
        let mut proposals: Vec<Vec<f64>> = Vec::new();
        let mut tags = Vec::new();
        for g in &going {
            let sigma: Vec<f64> = g.sigma_hat.iter().map(|s| (g.lambda * s).min(1.0)).collect();
            for (c, z) in g.state.iter().enumerate() {
                let counter = (c * steps + step) as u64;
                proposals.push(
                    (0..cfg.dim)
                        .map(|k| {
                            let rho = (1.0 - sigma[k] * sigma[k]).sqrt();
                            rho * z[k] + sigma[k] * normal(&g.stream, counter, k)
                        })
                        .collect(),
                );
                tags.push(Tag {
                    run: g.run,
                    level,
                    chain: c,
                    step,
                });
            }
        }
        let responses = evaluator.batch(&proposals, &tags);
        let mut at = 0;
        for g in going.iter_mut() {
            let mut accepted = 0;
            for c in 0..g.state.len() {
                if responses[at] >= g.b {
                    g.state[c] = proposals[at].clone();
                    g.response[c] = responses[at];
                    accepted += 1;
                }
                g.samples[c].push(g.state[c].clone());
                g.responses[c].push(g.response[c]);
                at += 1;
            }
            let rate = accepted as f64 / g.state.len() as f64;
            g.lambda = (g.lambda.ln() + (rate - 0.44) / (step as f64).sqrt()).exp();
            g.accepted += accepted;
        }
    }
    for g in going {
        let run = &mut runs[g.run];
        let chains = g.samples.len();
        run.z = g.samples.into_iter().flatten().collect();
        run.response = g.responses.into_iter().flatten().collect();
        run.chains = chains;
        run.acceptance = Some(g.accepted as f64 / (chains * (steps - 1)).max(1) as f64);
        run.lambda = g.lambda;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_of_independent_chains_is_zero_and_of_stuck_chains_positive() {
        // Alternating indicators within each chain: negatively correlated at lag 1.
        let alternating: Vec<bool> = (0..40).map(|i| i % 2 == 0).collect();
        assert!(gamma(&alternating, 4, 0.5) < 0.0);
        // Chains that never move: each chain all in or all out.
        let stuck: Vec<bool> = (0..40).map(|i| i < 20).collect();
        let g = gamma(&stuck, 4, 0.5);
        assert!(
            (g - 2.0 * (1..10).map(|k| 1.0 - k as f64 * 4.0 / 40.0).sum::<f64>()).abs() < 1e-12,
            "{g}"
        );
    }
}
