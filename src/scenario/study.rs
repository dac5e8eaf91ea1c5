//! The `[study]` section: a Monte Carlo study over tolerances, profile errors and seam
//! hardness (issue: Monte Carlo studies on the reference backend).
//!
//! ```toml
//! [study]
//! instances = 10000          # ≥ 1 (`--instances N` overrides it)
//! seed = 20240611            # master seed of every stream
//! design = "random"          # or "lhs", "saltelli" (Sobol indices), "subset" (rare events,
//!                            # with [study.subset])
//! t_from = 0.1               # analysis window [t_from, t_to], s, both on the step grid
//! t_to = 1.1                 # integration stops here; [run] t_end is not used
//! max_compression_m = 3e-3   # divergence bound on every compression, m (default 50× the
//!                            # nominal static compression, `Params::static_compression`)
//!
//! [[study.threshold]]
//! statistic = "peak_sp_force_n"
//! op = ">"
//! value = 2.0e5
//!
//! [study.tolerances]         # quoted dotted paths of real parameters
//! "motor.u" = { dist = "normal", rel_sd = 0.03, min = 592.38, max = 724.02 }
//! "load.m0" = { dist = "lognormal", gsd = 1.105 }
//!
//! [study.errors]             # per-tooth profile errors
//! grade = 7                  # ISO 1328-1:2013 flank tolerance class
//!
//! [study.inclusions]         # seam hardness: Poisson arrivals over [t_from, t_to)
//! rate = 2.0
//! amplitude = { dist = "lognormal", median = 0.5, gsd = 1.6 }
//! width = { dist = "uniform", min = 0.02, max = 0.1 }
//! tau = { dist = "uniform", min = 0.0, max = 0.3 }
//! ```
//!
//! The window: `t_from` and `t_to` are whole numbers of steps `dt` (within
//! [`super::GRID_TOLERANCE_STEPS`] of a step), `0 ≤ t_from < t_to`. A study integrates every
//! instance from t = 0 to `t_to`, whatever `[run] t_end` says (`t_to` may lie before or after
//! it); `t_end` only serves a plain `run` of the scenario.
//!
//! How the values are drawn, and the streams that make them reproducible, are described in
//! `study::plan`.

use crate::sampling::Distribution;
use crate::stats::window::Window;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Boolean statistics a threshold may name besides [`crate::stats::window::NUMERIC_STATISTICS`].
/// A flag counts as 1 when true and 0 when false, so `op = ">"` with `value = 0.5` is "is
/// true" and `op = "<"` with `value = 0.5` "is false"; a flag's threshold value must lie
/// strictly between 0 and 1.
pub const THRESHOLD_FLAGS: [&str; 5] = ["stalled", "diverged", "no_steady_state", "invalid", "outside_table"];

/// The flags of instances without window statistics ([`crate::integration::Fate::has_statistics`]):
/// `p_conservative` counts them as exceeding every other threshold.
pub const FAILURE_FLAGS: [&str; 4] = ["diverged", "no_steady_state", "invalid", "outside_table"];

/// Lowest and highest ISO 1328-1:2013 flank tolerance classes.
pub const ISO_GRADES: std::ops::RangeInclusive<u32> = 1..=11;

/// How instances are placed in the space of toleranced parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SamplingDesign {
    /// Independent draws: instance i's inputs depend on (seed, i) alone.
    Random,
    /// Latin hypercube over the toleranced parameters: instance i lies in stratum π_p(i) of
    /// parameter p (depends on the instance count too).
    Lhs,
    /// The A, B and A_B^(f) matrices of Saltelli et al. (2010) over the k factors (each
    /// toleranced scalar, the tooth errors as one, the inclusions as one): `instances` base
    /// samples N, N·(k + 2) instances (`study::plan`, issue 13 item 2).
    Saltelli,
    /// Subset simulation of the rare event `[study.subset]` names (issue 14): the levels
    /// decide the instances (evaluations), `instances` is not read.
    Subset,
}

/// Comparison of a threshold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ThresholdOp {
    #[serde(rename = ">")]
    Greater,
    #[serde(rename = "<")]
    Less,
}

/// `[[study.threshold]]`: the probability that a statistic exceeds (or falls below) a value.
/// `statistic` is one of [`crate::stats::window::NUMERIC_STATISTICS`] or of [`THRESHOLD_FLAGS`];
/// `value` is finite, in the statistic's unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Threshold {
    /// A statistic column name, e.g. `"peak_sp_force_n"`.
    pub statistic: String,
    pub op: ThresholdOp,
    pub value: f64,
}

/// `[study.subset]` (issue 14 item 3): the event `statistic op value` estimated by subset
/// simulation ([`crate::stats::subset`]) with `samples_per_level` samples per level,
/// conditional probability `p0`, at most `max_levels` levels (level 0 included) and `runs`
/// independent runs advanced in the same batches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySubset {
    /// A continuous statistic column ([`crate::stats::window::NUMERIC_STATISTICS`], not an
    /// index column nor a flag).
    pub statistic: String,
    pub op: ThresholdOp,
    /// In the statistic's unit, finite.
    pub value: f64,
    /// N, default [`DEFAULT_SAMPLES_PER_LEVEL`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub samples_per_level: Option<u64>,
    /// Default [`DEFAULT_P0`]; N·p0 and 1/p0 whole numbers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p0: Option<f64>,
    /// Default [`DEFAULT_MAX_LEVELS`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_levels: Option<u64>,
    /// Default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub runs: Option<u64>,
}

/// Samples per level unless `samples_per_level` says otherwise: Au and Beck's N = 1000 gives a
/// CoV near 0.3 at p = 1e-4 with p0 = 0.1.
pub const DEFAULT_SAMPLES_PER_LEVEL: u64 = 1000;

/// The conditional probability of a level unless `p0` says otherwise (Au and Beck; Zuev et
/// al. 2012 find 0.1–0.3 near optimal).
pub const DEFAULT_P0: f64 = 0.1;

/// Most levels unless `max_levels` says otherwise: p0^9 = 1e-9 at the default p0, below
/// any target of a cutting unit.
pub const DEFAULT_MAX_LEVELS: u64 = 10;

impl StudySubset {
    pub fn samples_per_level(&self) -> u64 {
        self.samples_per_level.unwrap_or(DEFAULT_SAMPLES_PER_LEVEL)
    }
    pub fn p0(&self) -> f64 {
        self.p0.unwrap_or(DEFAULT_P0)
    }
    pub fn max_levels(&self) -> u64 {
        self.max_levels.unwrap_or(DEFAULT_MAX_LEVELS)
    }
    pub fn runs(&self) -> u64 {
        self.runs.unwrap_or(1)
    }
    /// The event as a threshold.
    pub fn threshold(&self) -> Threshold {
        Threshold {
            statistic: self.statistic.clone(),
            op: self.op,
            value: self.value,
        }
    }
}

/// A distribution as written in the scenario. Values are in the parameter's own unit. Where a
/// parameter has a nominal (a toleranced scenario value, the `[errors]` defaults) it is the
/// default `mean`, `median` or `mode`; where it has none (inclusions) those must be given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "dist", rename_all = "lowercase", deny_unknown_fields)]
pub enum DistSpec {
    /// Normal with `mean` (default: the nominal) and `sd` or `rel_sd` (sd = rel_sd·|mean|),
    /// truncated to `[min, max]` by inverse CDF.
    Normal {
        #[serde(default, skip_serializing_if = "Option::is_none")]
        mean: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        sd: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        rel_sd: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        min: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        max: Option<f64>,
    },
    /// Uniform on `[min, max]`.
    Uniform { min: f64, max: f64 },
    /// Lognormal: `ln X ~ N(ln median, ln gsd)`; `median` defaults to the nominal.
    Lognormal {
        #[serde(default, skip_serializing_if = "Option::is_none")]
        median: Option<f64>,
        gsd: f64,
    },
    /// Triangular on `[min, max]` with `mode` (default: the nominal).
    Triangular {
        min: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        mode: Option<f64>,
        max: f64,
    },
}

/// `[study.errors]`: how each tooth's profile-error record is drawn. Either an ISO 1328-1:2013
/// `grade`, or explicit distributions of the three fields (absent fields keep the scenario's
/// `[errors]` values).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyErrors {
    /// ISO 1328-1 flank tolerance class A, an integer in [`ISO_GRADES`] (e.g. 7):
    /// `f_pt ~ N(0, fpT/(3√2))`, `f_fα = |N(0, ffαT/6)|`, `φ ~ U[0, 2π)` on every tooth and
    /// flank, with (unrounded, d = m·z and m in mm) `fpT = (0.001·d + 0.4·m + 5)·√2^(A−5)` µm
    /// and `ffαT = (0.55·m + 5)·√2^(A−5)` µm, from the nominal module and tooth counts.
    /// Excludes the explicit distributions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grade: Option<u32>,
    /// Pitch deviation, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_pt: Option<DistSpec>,
    /// Form deviation amplitude, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_fa: Option<DistSpec>,
    /// Form deviation phase, rad.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phi: Option<DistSpec>,
}

/// `[study.inclusions]`: hard inclusions as a Poisson process over `[t_from, t_to)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyInclusions {
    /// Arrival rate `λ`, 1/s, ≥ 0, with a mean count `λ·(t_to − t_from)` of at most
    /// [`super::MAX_INCLUSION_MEAN`] per instance.
    pub rate: f64,
    /// Pulse amplitude `A` (relative to `M0`).
    pub amplitude: DistSpec,
    /// Pulse width `w`, s.
    pub width: DistSpec,
    /// Rise time as a fraction of the width, 1: its support within [0, 0.5] (the pulse's `τ`
    /// in seconds is this fraction times its width).
    pub tau: DistSpec,
    /// Most inclusions an instance may draw, at most [`super::MAX_INCLUSIONS`]; default the
    /// smallest c with P(N > c) ≤ 1e-12.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cap: Option<u64>,
}

/// `[study]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySection {
    /// Number of instances, 1 ≤ instances ≤ [`super::MAX_INSTANCES`] (1e8); not read (and
    /// may be left out) with `design = "subset"`, whose levels decide the evaluations.
    #[serde(default)]
    pub instances: u64,
    /// Master seed of every random stream.
    pub seed: u64,
    /// `"random"`, `"lhs"` or `"saltelli"`.
    pub design: SamplingDesign,
    /// Start of the analysis window, s (on the step grid).
    pub t_from: f64,
    /// End of the analysis window, s (on the step grid); integration stops there.
    pub t_to: f64,
    /// Divergence bound on every compression, m (the rule: [`crate::integration::diverges`]);
    /// default [`crate::integration::default_max_compression`] of the nominal design, 50× its
    /// static compression, filled in when the scenario is read. Finite, in [1e-7, 1] m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_compression_m: Option<f64>,
    /// Exceedance thresholds.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub threshold: Vec<Threshold>,
    /// Toleranced parameters by quoted dotted path, e.g. `"planetary.k_sp"`: a real parameter
    /// of the design ([`crate::model::design::real_parameter_paths`]), set in the scenario.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub tolerances: BTreeMap<String, DistSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub errors: Option<StudyErrors>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inclusions: Option<StudyInclusions>,
    /// Stop at a target confidence instead of at `instances`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop: Option<StudyStop>,
    /// The rare event of `design = "subset"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub subset: Option<StudySubset>,
    /// The outside design the instances were placed by (`--design FILE`), as every file's
    /// resolved scenario records it, so that its hash enters the study id. Set by
    /// [`crate::scenario::Scenario::with_design_table`], not written by hand.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design_file: Option<DesignFileKey>,
}

/// What identifies an outside design (issue 13 item 3).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignFileKey {
    /// The file's name as given.
    pub file: String,
    /// FNV-1a 64 of its bytes, hex.
    pub fnv1a64: String,
    /// Its parameter columns, dotted paths, in file order.
    pub columns: Vec<String>,
}

/// `[study.stop]` (issue 13 item 1): the study runs in rounds of `round` instances and stops
/// after the first round at which every given rule holds, or at `max_instances`. With it,
/// `instances` is not read: the files record the count the study reached.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyStop {
    /// Every threshold's Clopper–Pearson 95 % half-width `(hi − lo)/2 ≤ r·p̂`, once k ≥ 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rel_half_width: Option<f64>,
    /// Every threshold's half-width `≤ a`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub abs_half_width: Option<f64>,
    /// Every threshold's coefficient of variation `√((1 − p̂)/(n·p̂)) ≤ c`, once k ≥ 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cov: Option<f64>,
    /// The Student-t 95 % half-width of the mean of every statistic in `statistics`
    /// `≤ m·|mean|`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_rel_half_width: Option<f64>,
    /// The statistics of `mean_rel_half_width`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub statistics: Vec<String>,
    /// The most instances the study integrates, 1 ≤ max ≤ [`super::MAX_INSTANCES`].
    pub max_instances: u64,
    /// Instances per round (default [`DEFAULT_ROUND`]); on the GPU a round is rounded up to
    /// whole chunks.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub round: Option<u64>,
}

/// Instances per round of a stopped study unless `round` says otherwise.
pub const DEFAULT_ROUND: u64 = 1024;

impl StudyStop {
    /// Instances per round.
    pub fn round(&self) -> u64 {
        self.round.unwrap_or(DEFAULT_ROUND)
    }

    /// Whether a rule needs thresholds (all but `mean_rel_half_width`).
    pub fn has_threshold_rule(&self) -> bool {
        self.rel_half_width.is_some() || self.abs_half_width.is_some() || self.cov.is_some()
    }
}

impl StudySection {
    /// The analysis window `[t_from, t_to]` on the grid of step `dt` (s), with its steady
    /// reference before it.
    pub fn window(&self, dt: f64) -> Window {
        let step = |t: f64| (t / dt).round() as i64;
        Window::new(step(self.t_from), step(self.t_to), dt)
    }
}

impl DistSpec {
    /// The distribution this spec describes, with `nominal` (the parameter's scenario value,
    /// `None` where there is none) as the default `mean`, `median` or `mode`; `rel_sd` gives
    /// `sd = rel_sd·|mean|`. Errors say what is missing or contradictory; the distribution's own
    /// parameters are checked by [`Distribution::validate`].
    pub fn distribution(&self, nominal: Option<f64>) -> Result<Distribution, String> {
        let given = |value: Option<f64>, name: &str| {
            value
                .or(nominal)
                .ok_or_else(|| format!("needs a {name}: there is no nominal value to default to"))
        };
        match *self {
            DistSpec::Normal {
                mean,
                sd,
                rel_sd,
                min,
                max,
            } => {
                let mean = given(mean, "mean")?;
                let sd = normal_sd(mean, sd, rel_sd)?;
                Ok(Distribution::Normal { mean, sd, min, max })
            }
            DistSpec::Uniform { min, max } => Ok(Distribution::Uniform { min, max }),
            DistSpec::Lognormal { median, gsd } => Ok(Distribution::LogNormal {
                median: given(median, "median")?,
                gsd,
            }),
            DistSpec::Triangular { min, mode, max } => Ok(Distribution::Triangular {
                min,
                mode: given(mode, "mode")?,
                max,
            }),
        }
    }
}

/// A normal's sd from exactly one of `sd` and `rel_sd ≥ 0` (`sd = rel_sd·|mean|`; 0 is no
/// spread).
fn normal_sd(mean: f64, sd: Option<f64>, rel_sd: Option<f64>) -> Result<f64, String> {
    match (sd, rel_sd) {
        (Some(sd), None) => Ok(sd),
        (None, Some(rel)) if rel >= 0.0 && rel.is_finite() => Ok(rel * mean.abs()),
        (None, Some(rel)) => Err(format!("normal rel_sd = {rel}; allowed: a finite rel_sd ≥ 0")),
        (Some(sd), Some(rel)) => Err(format!(
            "normal with both sd = {sd} and rel_sd = {rel}; allowed: exactly one of them"
        )),
        (None, None) => Err("normal needs sd or rel_sd (exactly one of them)".to_string()),
    }
}
