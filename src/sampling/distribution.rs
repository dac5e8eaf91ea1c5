//! Parameter distributions, sampled by inverse CDF from one uniform.
//!
//! Sampling by inverse CDF (`x = F⁻¹(u)`) keeps one uniform per parameter and instance, so
//! Latin hypercube strata map to quantile strata and a parameter's draw does not depend on the
//! other parameters. Closed forms for the moments: Johnson, Kotz and Balakrishnan, "Continuous
//! Univariate Distributions", vol. 1, 2nd ed. (1994), ch. 13 (truncated normal) and ch. 14
//! (lognormal); the uniform and triangular ones are elementary integrals.

use std::fmt;

use libm::{exp, expm1, log};

use super::normal;

/// A distribution of one scalar parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Distribution {
    /// Normal N(mean, sd²), truncated to [min, max] where a bound is given.
    Normal {
        mean: f64,
        sd: f64,
        min: Option<f64>,
        max: Option<f64>,
    },
    /// Uniform on [min, max].
    Uniform { min: f64, max: f64 },
    /// Lognormal: ln X ~ N(ln median, (ln gsd)²); gsd is the geometric standard deviation.
    LogNormal { median: f64, gsd: f64 },
    /// Triangular on [min, max] with its peak at mode.
    Triangular { min: f64, mode: f64, max: f64 },
}

impl Distribution {
    /// The quantile F⁻¹(u) for u in (0, 1).
    ///
    /// The truncated normal is u ↦ Φ⁻¹(Φ(a) + u(Φ(b) - Φ(a))) in standard units, evaluated on
    /// whichever side of the median the result lies so that tail probabilities never suffer
    /// cancellation; results always lie in [min, max].
    pub fn quantile(&self, u: f64) -> f64 {
        match *self {
            Distribution::Normal { mean, sd: 0.0, .. } => mean,
            Distribution::Normal { mean, sd, min, max } => {
                let (a, b) = standard_bounds(mean, sd, min, max);
                mean + sd * truncated_standard_quantile(a, b, u)
            }
            Distribution::Uniform { min, max } => min + u * (max - min),
            Distribution::LogNormal { median, gsd } => median * exp(log(gsd) * normal::quantile(u)),
            Distribution::Triangular { min, mode, max } => triangular_quantile(min, mode, max, u),
        }
    }

    /// The CDF F(x) = P(X ≤ x).
    pub fn cdf(&self, x: f64) -> f64 {
        match *self {
            Distribution::Normal { mean, sd: 0.0, .. } => {
                if x < mean {
                    0.0
                } else {
                    1.0
                }
            }
            Distribution::Normal { mean, sd, min, max } => {
                let (a, b) = standard_bounds(mean, sd, min, max);
                truncated_standard_cdf(a, b, (x - mean) / sd)
            }
            Distribution::Uniform { min, max } => ((x - min) / (max - min)).clamp(0.0, 1.0),
            Distribution::LogNormal { median, gsd } => {
                if x <= 0.0 {
                    0.0
                } else {
                    normal::cdf(log(x / median) / log(gsd))
                }
            }
            Distribution::Triangular { min, mode, max } => triangular_cdf(min, mode, max, x),
        }
    }

    /// The mean E(X) (of the truncated distribution where truncated).
    pub fn mean(&self) -> f64 {
        match *self {
            Distribution::Normal { mean, sd: 0.0, .. } => mean,
            Distribution::Normal { mean, sd, min, max } => {
                let (a, b) = standard_bounds(mean, sd, min, max);
                mean + sd * truncated_standard_moments(a, b).0
            }
            Distribution::Uniform { min, max } => 0.5 * (min + max),
            Distribution::LogNormal { median, gsd } => {
                let s = log(gsd);
                median * exp(0.5 * s * s)
            }
            Distribution::Triangular { min, mode, max } => (min + mode + max) / 3.0,
        }
    }

    /// The variance Var(X) (of the truncated distribution where truncated).
    pub fn variance(&self) -> f64 {
        match *self {
            Distribution::Normal { sd: 0.0, .. } => 0.0,
            Distribution::Normal { mean, sd, min, max } => {
                let (a, b) = standard_bounds(mean, sd, min, max);
                sd * sd * truncated_standard_moments(a, b).1
            }
            Distribution::Uniform { min, max } => (max - min) * (max - min) / 12.0,
            Distribution::LogNormal { median, gsd } => {
                let s2 = log(gsd) * log(gsd);
                median * median * exp(s2) * expm1(s2)
            }
            Distribution::Triangular { min, mode, max } => {
                let (a, c, b) = (min, mode, max);
                (a * a + b * b + c * c - a * b - a * c - b * c) / 18.0
            }
        }
    }

    /// The smallest and largest values the distribution can take (±∞ where unbounded).
    pub fn support(&self) -> (f64, f64) {
        match *self {
            Distribution::Normal { mean, sd: 0.0, .. } => (mean, mean),
            Distribution::Normal { min, max, .. } => (min.unwrap_or(f64::NEG_INFINITY), max.unwrap_or(f64::INFINITY)),
            Distribution::Uniform { min, max } | Distribution::Triangular { min, max, .. } => (min, max),
            Distribution::LogNormal { .. } => (0.0, f64::INFINITY),
        }
    }

    /// Checks the parameters of the distribution of `field`, and that it cannot take values
    /// below `physical_min` (pass `f64::NEG_INFINITY` where there is none).
    ///
    /// Errors name the field, the offending value and what is allowed: sd < 0, gsd ≤ 1,
    /// median ≤ 0, min ≥ max, normal bounds that exclude the mean, a mode outside [min, max],
    /// non-finite parameters, and a support reaching below `physical_min` (e.g. an untruncated
    /// normal for a positive quantity).
    pub fn validate(&self, field: &str, physical_min: f64) -> Result<(), String> {
        self.check_parameters()
            .map_err(|problem| format!("{field}: {problem}"))?;
        let (lowest, _) = self.support();
        require(lowest >= physical_min, || {
            format!(
                "{field}: {self} can take values down to {lowest}, below the physical minimum \
                 {physical_min}; allowed: a distribution whose smallest value is ≥ {physical_min} \
                 (for a normal, a min ≥ {physical_min})"
            )
        })
    }

    /// The parameter checks of [`Distribution::validate`], without the field name.
    fn check_parameters(&self) -> Result<(), String> {
        match *self {
            Distribution::Normal { mean, sd, min, max } => check_normal(mean, sd, min, max),
            Distribution::Uniform { min, max } => {
                check_finite("uniform", &[("min", min), ("max", max)])?;
                check_ordered("uniform", min, max)
            }
            Distribution::LogNormal { median, gsd } => {
                check_finite("lognormal", &[("median", median), ("gsd", gsd)])?;
                require(median > 0.0, || {
                    format!("lognormal median = {median}; allowed: median > 0")
                })?;
                require(gsd > 1.0, || {
                    format!("lognormal gsd = {gsd}; allowed: gsd > 1 (geometric sd, 1 is constant)")
                })
            }
            Distribution::Triangular { min, mode, max } => {
                check_finite("triangular", &[("min", min), ("mode", mode), ("max", max)])?;
                check_ordered("triangular", min, max)?;
                require(min <= mode && mode <= max, || {
                    format!("triangular mode = {mode}; allowed: min ({min}) ≤ mode ≤ max ({max})")
                })
            }
        }
    }
}

impl fmt::Display for Distribution {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Distribution::Normal { mean, sd, min, max } => {
                write!(f, "normal(mean = {mean}, sd = {sd}")?;
                if let Some(min) = min {
                    write!(f, ", min = {min}")?;
                }
                if let Some(max) = max {
                    write!(f, ", max = {max}")?;
                }
                write!(f, ")")
            }
            Distribution::Uniform { min, max } => write!(f, "uniform(min = {min}, max = {max})"),
            Distribution::LogNormal { median, gsd } => {
                write!(f, "lognormal(median = {median}, gsd = {gsd})")
            }
            Distribution::Triangular { min, mode, max } => {
                write!(f, "triangular(min = {min}, mode = {mode}, max = {max})")
            }
        }
    }
}

/// `Ok(())` if `ok`, else the error `message()`.
fn require(ok: bool, message: impl FnOnce() -> String) -> Result<(), String> {
    if ok {
        Ok(())
    } else {
        Err(message())
    }
}

/// Every named value must be finite.
fn check_finite(kind: &str, values: &[(&str, f64)]) -> Result<(), String> {
    values.iter().try_for_each(|&(name, value)| {
        require(value.is_finite(), || {
            format!("{kind} {name} = {value}; allowed: a finite number")
        })
    })
}

/// min < max.
fn check_ordered(kind: &str, min: f64, max: f64) -> Result<(), String> {
    require(min < max, || {
        format!("{kind} min = {min} is not below max = {max}; allowed: min < max")
    })
}

/// sd ≥ 0 (sd = 0 is the point mass at the mean: a study without spread), finite values,
/// min < max, and bounds that contain the mean.
fn check_normal(mean: f64, sd: f64, min: Option<f64>, max: Option<f64>) -> Result<(), String> {
    check_finite("normal", &[("mean", mean), ("sd", sd)])?;
    require(sd >= 0.0, || format!("normal sd = {sd}; allowed: sd ≥ 0"))?;
    if let Some(min) = min {
        check_finite("normal", &[("min", min)])?;
        require(min <= mean, || {
            format!("normal min = {min} is above the mean {mean}; allowed: min ≤ mean")
        })?;
    }
    if let Some(max) = max {
        check_finite("normal", &[("max", max)])?;
        require(max >= mean, || {
            format!("normal max = {max} is below the mean {mean}; allowed: max ≥ mean")
        })?;
    }
    match (min, max) {
        (Some(min), Some(max)) => check_ordered("normal", min, max),
        _ => Ok(()),
    }
}

/// The truncation bounds in standard units, ((min - mean)/sd, (max - mean)/sd); ±∞ if absent.
fn standard_bounds(mean: f64, sd: f64, min: Option<f64>, max: Option<f64>) -> (f64, f64) {
    let a = min.map_or(f64::NEG_INFINITY, |m| (m - mean) / sd);
    let b = max.map_or(f64::INFINITY, |m| (m - mean) / sd);
    (a, b)
}

/// P(a < Z < b) for standard normal Z, from the tails that need no cancellation.
fn normal_mass(a: f64, b: f64) -> f64 {
    if b <= 0.0 {
        normal::cdf(b) - normal::cdf(a)
    } else if a >= 0.0 {
        normal::cdf(-a) - normal::cdf(-b)
    } else {
        1.0 - normal::cdf(a) - normal::cdf(-b)
    }
}

/// Quantile of the standard normal truncated to [a, b].
///
/// The target has lower-tail probability P(Z < z) = Φ(a) + u·m and upper-tail probability
/// P(Z > z) = Q(b) + (1 - u)·m, with m = P(a < Z < b) and Q(x) = Φ(-x). The smaller of the two
/// is inverted (Φ⁻¹ of the lower tail, or -Φ⁻¹ of the upper), so z keeps its full relative
/// precision in both far tails; 1 - u is exact where it is used with u ≥ 1/2. The result is
/// clamped into [a, b] against rounding.
fn truncated_standard_quantile(a: f64, b: f64, u: f64) -> f64 {
    let mass = normal_mass(a, b);
    let below = normal::cdf(a) + u * mass;
    let z = if below <= 0.5 {
        normal::quantile(below)
    } else {
        -normal::quantile(normal::cdf(-b) + (1.0 - u) * mass)
    };
    z.max(a).min(b)
}

/// CDF of the standard normal truncated to [a, b], at z.
fn truncated_standard_cdf(a: f64, b: f64, z: f64) -> f64 {
    if z <= a {
        0.0
    } else if z >= b {
        1.0
    } else {
        (normal_mass(a, z) / normal_mass(a, b)).min(1.0)
    }
}

/// Mean and variance of the standard normal truncated to [a, b]: with m = P(a < Z < b),
/// E = (φ(a) - φ(b))/m, Var = 1 + (aφ(a) - bφ(b))/m - E².
fn truncated_standard_moments(a: f64, b: f64) -> (f64, f64) {
    let mass = normal_mass(a, b);
    let (pa, pb) = (normal::pdf(a), normal::pdf(b));
    let mean = (pa - pb) / mass;
    let variance = 1.0 + (bound_times_pdf(a, pa) - bound_times_pdf(b, pb)) / mass - mean * mean;
    (mean, variance)
}

/// x·φ(x), taken as 0 at an infinite bound (its limit) rather than ∞·0 = NaN.
fn bound_times_pdf(x: f64, pdf: f64) -> f64 {
    if x.is_finite() {
        x * pdf
    } else {
        0.0
    }
}

/// Inverse CDF of the triangular distribution on [a, b] with mode c.
fn triangular_quantile(a: f64, c: f64, b: f64, u: f64) -> f64 {
    let width = b - a;
    if u * width < c - a {
        a + (u * width * (c - a)).sqrt()
    } else {
        b - ((1.0 - u) * width * (b - c)).sqrt()
    }
}

/// CDF of the triangular distribution on [a, b] with mode c.
fn triangular_cdf(a: f64, c: f64, b: f64, x: f64) -> f64 {
    if x <= a {
        0.0
    } else if x <= c {
        (x - a) * (x - a) / ((b - a) * (c - a))
    } else if x < b {
        1.0 - (b - x) * (b - x) / ((b - a) * (b - c))
    } else {
        1.0
    }
}
