//! Quantiles of Student's t distribution.
//!
//! - For ν < 10⁴: with T ~ t(ν), P(|T| > t) = I_{ν/(ν+t²)}(ν/2, ½) (the t density integrated
//!   after the substitution x = ν/(ν+t²)), so x = I⁻¹(2·min(p, 1-p); ν/2, ½) from the inverse
//!   regularised incomplete beta function and t = √(ν(1-x)/x), with 1 - x taken from the
//!   inverse itself. The continued fraction of I_x loses relative precision of order ε·ν
//!   (x lies within O(1/ν) of 1): the relative error is about 1e-15 for ν ≤ 100, 3e-15 at
//!   ν = 1000 and below 1e-13 up to 10⁴.
//! - For ν ≥ 10⁴ the quantile is instead Fisher's expansion in powers of 1/ν
//!   around the normal quantile z = Φ⁻¹(p) (Abramowitz and Stegun 26.7.5, terms to ν⁻⁴):
//!   its truncation error, of order z¹¹/ν⁵, is below 1e-15 relative there for
//!   1e-15 < p < 1 - 1e-15.

use super::beta::inverse_regularized_beta_xy;
use crate::sampling::normal;

/// Degrees of freedom from which Fisher's expansion replaces the incomplete beta inversion.
const EXPANSION_MIN_DF: f64 = 1e4;

/// The p-quantile of Student's t with `df` > 0 degrees of freedom (real `df` allowed).
///
/// Returns ∓∞ at p = 0, 1, and NaN for p outside [0, 1] or `df` ≤ 0.
pub fn student_t_quantile(p: f64, df: f64) -> f64 {
    if !(0.0..=1.0).contains(&p) || df.is_nan() || df <= 0.0 {
        return f64::NAN;
    }
    if p == 0.5 {
        return 0.0;
    }
    let upper = if df >= EXPANSION_MIN_DF {
        fisher_expansion(-normal::quantile(p.min(1.0 - p)), df)
    } else {
        beta_inversion(2.0 * p.min(1.0 - p), df)
    };
    if p < 0.5 {
        -upper
    } else {
        upper
    }
}

/// The t > 0 with P(|T| > t) = `two_sided_tail`, by the inverse incomplete beta function.
fn beta_inversion(two_sided_tail: f64, df: f64) -> f64 {
    let (x, y) = inverse_regularized_beta_xy(0.5 * df, 0.5, two_sided_tail);
    (df * y / x).sqrt()
}

/// Fisher's expansion (A&S 26.7.5): t = z + g₁/ν + g₂/ν² + g₃/ν³ + g₄/ν⁴ with
/// g₁ = (z³ + z)/4, g₂ = (5z⁵ + 16z³ + 3z)/96, g₃ = (3z⁷ + 19z⁵ + 17z³ - 15z)/384,
/// g₄ = (79z⁹ + 776z⁷ + 1482z⁵ - 1920z³ - 945z)/92160.
fn fisher_expansion(z: f64, df: f64) -> f64 {
    let z2 = z * z;
    let poly = |c: &[f64]| z * c.iter().rev().fold(0.0, |acc, &k| acc * z2 + k);
    let g = [
        poly(&[1.0, 1.0]) / 4.0,
        poly(&[3.0, 16.0, 5.0]) / 96.0,
        poly(&[-15.0, 17.0, 19.0, 3.0]) / 384.0,
        poly(&[-945.0, -1920.0, 1482.0, 776.0, 79.0]) / 92160.0,
    ];
    let inv = 1.0 / df;
    z + inv * (g[0] + inv * (g[1] + inv * (g[2] + inv * g[3])))
}
