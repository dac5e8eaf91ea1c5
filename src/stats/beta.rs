//! The regularised incomplete beta function I_x(a, b) and its inverse.
//!
//! - I_x(a, b) by its continued fraction (Abramowitz and Stegun 26.5.8), evaluated with the
//!   modified Lentz algorithm (Lentz, Applied Optics 15, 1976; Thompson and Barnett,
//!   J. Comput. Phys. 64, 1986) as in Press et al., "Numerical Recipes", 3rd ed., §6.4
//!   (`betacf`): the fraction converges fast for x < (a+1)/(a+b+2), and the symmetry
//!   I_x(a, b) = 1 - I_{1-x}(b, a) covers the rest.
//! - ln B(a, b) from `libm::lgamma` for small arguments and from Stirling's series, arranged so
//!   that the large terms cancel analytically, for large ones.
//! - The inverse by bisection on the IEEE-754 bit patterns of x (or of 1 - x): at most 62
//!   halvings reach the adjacent floats around the root, whatever its magnitude, with no
//!   tuning and no convergence failure (I_x is monotone in x).
//!
//! The functions take x and y = 1 - x separately where both matter, so that whichever of the
//! two is small keeps its full relative precision (as in Didonato and Morris, ACM TOMS 708).

use libm::{exp, lgamma, log, log1p};

/// ½ ln(2π).
const HALF_LN_2PI: f64 = 0.918_938_533_204_672_8;
/// Arguments from which Stirling's series is used for ln Γ.
const STIRLING_MIN: f64 = 10.0;
/// B_{2k}/(2k(2k-1)), k = 1..8: the coefficients of Stirling's series in 1/x, 1/x³, ...
const STIRLING: [f64; 8] = [
    1.0 / 12.0,
    -1.0 / 360.0,
    1.0 / 1260.0,
    -1.0 / 1680.0,
    1.0 / 1188.0,
    -691.0 / 360_360.0,
    1.0 / 156.0,
    -3617.0 / 122_400.0,
];
/// Iteration limit of the continued fraction; it needs O(√max(a, b)) terms.
const MAX_TERMS: u32 = 1_000_000;
/// Lentz's guard against zero denominators.
const TINY: f64 = 1e-300;

/// ω(x) = ln Γ(x) - ((x - ½) ln x - x + ½ ln 2π), Stirling's correction, for x ≥ 10
/// (error below 2e-18 there).
fn stirling_correction(x: f64) -> f64 {
    let z = 1.0 / (x * x);
    STIRLING.iter().rev().fold(0.0, |acc, &c| acc * z + c) / x
}

/// ln Γ(q) - ln Γ(q + p) for q ≥ 10, without the cancellation of the two logarithms:
/// -p ln q - (q + p - ½) ln(1 + p/q) + p + ω(q) - ω(q + p).
fn ln_gamma_ratio(q: f64, p: f64) -> f64 {
    -p * log(q) - (q + p - 0.5) * log1p(p / q) + p + (stirling_correction(q) - stirling_correction(q + p))
}

/// ln B(a, b) = ln Γ(a) + ln Γ(b) - ln Γ(a + b) for a, b > 0.
pub fn ln_beta(a: f64, b: f64) -> f64 {
    let (p, q) = if a <= b { (a, b) } else { (b, a) };
    if q < STIRLING_MIN {
        lgamma(p) + lgamma(q) - lgamma(p + q)
    } else if p < STIRLING_MIN {
        lgamma(p) + ln_gamma_ratio(q, p)
    } else {
        // ½ ln 2π + (p - ½) ln(p/(p+q)) + q ln(q/(p+q)) - ½ ln q + ω(p) + ω(q) - ω(p+q).
        let s = p + q;
        HALF_LN_2PI + (p - 0.5) * log(p / s) + q * log1p(-p / s) - 0.5 * log(q)
            + (stirling_correction(p) + stirling_correction(q) - stirling_correction(s))
    }
}

/// ln x, from whichever of x and y = 1 - x is the accurate one.
fn ln_of(x: f64, y: f64) -> f64 {
    if x < 0.5 {
        log(x)
    } else {
        log1p(-y)
    }
}

/// The regularised incomplete beta function I_x(a, b), a, b > 0, 0 ≤ x ≤ 1.
///
/// Relative error near 1e-15 for moderate a and b. The continued fraction loses precision of
/// order ε·max(a, b) when one parameter dwarfs the other and x lies within O(1/max(a, b)) of
/// the end the large one favours (e.g. 5e-13 for a = 10⁶, b = 4, 1 - x ≈ 9e-6).
pub fn regularized_beta(a: f64, b: f64, x: f64) -> f64 {
    regularized_beta_xy(a, b, x, 1.0 - x)
}

/// I_x(a, b) given both x and y = 1 - x (whichever is small should be exact).
pub(crate) fn regularized_beta_xy(a: f64, b: f64, x: f64, y: f64) -> f64 {
    if x <= 0.0 {
        0.0
    } else if y <= 0.0 {
        1.0
    } else if x < (a + 1.0) / (a + b + 2.0) {
        beta_series(a, b, x, y)
    } else {
        1.0 - beta_series(b, a, y, x)
    }
}

/// x^a y^b / (a B(a, b)) times the continued fraction: I_x(a, b) where the fraction converges.
fn beta_series(a: f64, b: f64, x: f64, y: f64) -> f64 {
    let front = exp(a * ln_of(x, y) + b * ln_of(y, x) - ln_beta(a, b));
    front * continued_fraction(a, b, x) / a
}

/// Replaces a value too close to 0 by `TINY` (modified Lentz).
fn guard(v: f64) -> f64 {
    if v.abs() < TINY {
        TINY
    } else {
        v
    }
}

/// The continued fraction of I_x(a, b) (A&S 26.5.8) by the modified Lentz method
/// (Numerical Recipes `betacf`): terms d_{2m+1} = -(a+m)(a+b+m)x/((a+2m)(a+2m+1)),
/// d_{2m} = m(b-m)x/((a+2m-1)(a+2m)).
fn continued_fraction(a: f64, b: f64, x: f64) -> f64 {
    let mut c = 1.0;
    let mut d = 1.0 / guard(1.0 - (a + b) * x / (a + 1.0));
    let mut h = d;
    for m in 1..=MAX_TERMS {
        let m = f64::from(m);
        let even = m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m));
        d = 1.0 / guard(1.0 + even * d);
        c = guard(1.0 + even / c);
        h *= d * c;
        let odd = -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0));
        d = 1.0 / guard(1.0 + odd * d);
        c = guard(1.0 + odd / c);
        let delta = d * c;
        h *= delta;
        if (delta - 1.0).abs() <= f64::EPSILON {
            break;
        }
    }
    h
}

/// The x with I_x(a, b) = p, for a, b > 0 and 0 ≤ p ≤ 1.
pub fn inverse_regularized_beta(a: f64, b: f64, p: f64) -> f64 {
    inverse_regularized_beta_xy(a, b, p).0
}

/// The root (x, y = 1 - x) of I_x(a, b) = p, the smaller of the two found by bisection and so
/// accurate to 1 ulp of the root given the accuracy of I.
pub(crate) fn inverse_regularized_beta_xy(a: f64, b: f64, p: f64) -> (f64, f64) {
    if p <= 0.0 {
        return (0.0, 1.0);
    }
    if p >= 1.0 {
        return (1.0, 0.0);
    }
    if p <= regularized_beta_xy(a, b, 0.5, 0.5) {
        let x = bisect_bits(0.5, |x| regularized_beta_xy(a, b, x, 1.0 - x) >= p);
        (x, 1.0 - x)
    } else {
        let y = bisect_bits(0.5, |y| regularized_beta_xy(a, b, 1.0 - y, y) <= p);
        (1.0 - y, y)
    }
}

/// The smallest positive f64 t ≤ `hi` with `holds(t)`, for `holds` monotone (false, then
/// true) and `holds(hi)` true: bisection on the bit patterns, which order positive floats.
fn bisect_bits(hi: f64, holds: impl Fn(f64) -> bool) -> f64 {
    let (mut lo_bits, mut hi_bits) = (0u64, hi.to_bits());
    while hi_bits - lo_bits > 1 {
        let mid = lo_bits + (hi_bits - lo_bits) / 2;
        if holds(f64::from_bits(mid)) {
            hi_bits = mid;
        } else {
            lo_bits = mid;
        }
    }
    f64::from_bits(hi_bits)
}
