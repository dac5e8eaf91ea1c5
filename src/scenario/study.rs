//! The `[study]` section: a Monte Carlo study over tolerances, profile errors and seam
//! hardness (issue: Monte Carlo studies on the reference backend).

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How instances are placed in the space of toleranced parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SamplingDesign {
    /// Independent draws: instance i's inputs depend on (seed, i) alone.
    Random,
    /// Latin hypercube over the toleranced parameters: instance i lies in stratum π_p(i) of
    /// parameter p (depends on the instance count too).
    Lhs,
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Threshold {
    /// A statistic column name, e.g. `"peak_sp_force_n"`.
    pub statistic: String,
    pub op: ThresholdOp,
    pub value: f64,
}

/// A distribution as written in the scenario. Values are in the parameter's own unit.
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
    /// ISO 1328-1 flank tolerance class A (e.g. 7): `f_pt ~ N(0, fpT/(3√2))`,
    /// `f_fα = |N(0, ffαT/6)|`, `φ ~ U[0, 2π)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grade: Option<f64>,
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
    /// Arrival rate `λ`, 1/s.
    pub rate: f64,
    /// Pulse amplitude `A` (relative to `M0`).
    pub amplitude: DistSpec,
    /// Pulse width `w`, s.
    pub width: DistSpec,
    /// Rise time as a fraction of the width, within [0, 0.5].
    pub tau: DistSpec,
    /// Most inclusions an instance may draw; default the smallest c with P(N > c) ≤ 1e-12.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cap: Option<u64>,
}

/// `[study]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySection {
    /// Number of instances.
    pub instances: u64,
    /// Master seed of every random stream.
    pub seed: u64,
    /// `"random"` or `"lhs"`.
    pub design: SamplingDesign,
    /// Start of the analysis window, s (on the step grid).
    pub t_from: f64,
    /// End of the analysis window, s (on the step grid); integration stops there.
    pub t_to: f64,
    /// Largest line-of-action compression magnitude before an instance counts as diverged, m.
    #[serde(default = "default_max_compression")]
    pub max_compression_m: f64,
    /// Exceedance thresholds.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub threshold: Vec<Threshold>,
    /// Toleranced parameters by quoted dotted path, e.g. `"planetary.k_sp"`.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub tolerances: BTreeMap<String, DistSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub errors: Option<StudyErrors>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inclusions: Option<StudyInclusions>,
}

fn default_max_compression() -> f64 {
    1e-3
}
