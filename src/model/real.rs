//! The floating-point type the model is generic over: `f64` for the CPU reference, `f32` for
//! the form the GPU runs (MODEL.md §6: the same equations, differing by precision alone), and
//! the transcendental functions the model calls.
//!
//! CPU twin of `shaders/model/real.wgsl`.
//!
//! # Same bits on every platform (issue 12 item 2)
//! `f64::sin_cos` and `f64::powf` call the platform's libm, whose last bits differ between
//! C libraries and CPUs (glibc picks an FMA variant at run time), so the rows of two shards
//! computed on different nodes could differ. The model therefore calls only:
//! - [`sin_cos_turns`], the project's own polynomial, the same one the WGSL twin evaluates
//!   (Rust has no portable vector sine whose bits a scalar can reproduce, so the polynomial is
//!   ours; it uses `+ − ×` and one rounding, no fused operations);
//! - [`Real::pow`], the `libm` crate's pure-Rust port of musl's `pow`, which gives the same
//!   bits on every platform and is called lane by lane where instances share a vector.

use super::equations::Number;
use num_traits::{Float, FloatConst};
use std::fmt::Debug;
use std::ops::{AddAssign, MulAssign, SubAssign};

/// `f32` or `f64`.
pub trait Real:
    Number + Float + FloatConst + AddAssign + SubAssign + MulAssign + Debug + Default + Send + Sync + 'static
{
    /// Rounds an `f64` to this type.
    fn of(x: f64) -> Self;
    /// Widens to `f64` (exact).
    fn f64(self) -> f64;
    /// `self^e` by the `libm` crate (the same bits on every platform).
    fn pow(self, e: Self) -> Self;
    /// Rounds to the nearest integer, ties to even (WGSL's `round`; −0 comes out +0), for |x| below 2⁵¹ in
    /// f64 and 2²² in f32: `(x + 1.5·2^p) − 1.5·2^p` with `p` the mantissa bits, which rounds
    /// in the default rounding mode with two additions (the baseline x86-64 target has no
    /// rounding instruction, and `round_ties_even` became a call to `rint`).
    fn round_even(self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn of(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn pow(self, e: Self) -> Self {
        libm::pow(self, e)
    }
    #[inline(always)]
    fn round_even(self) -> Self {
        const SHIFTER: f64 = 6755399441055744.0;
        (self + SHIFTER) - SHIFTER
    }
}

impl Real for f32 {
    #[inline(always)]
    fn of(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn pow(self, e: Self) -> Self {
        libm::powf(self, e)
    }
    #[inline(always)]
    fn round_even(self) -> Self {
        const SHIFTER: f32 = 12582912.0;
        (self + SHIFTER) - SHIFTER
    }
}

/// Taylor coefficients of `sin a = a + a³·S(a²)` on [−π/4, π/4], highest first
/// (`(−1)^k/(2k+1)!`, k = 8 … 1). The truncation error, π/4 to the 19th over 19!, is 5e-17.
pub(crate) const SIN: [f64; 7] = [
    -7.647163731819816e-13,
    1.6059043836821613e-10,
    -2.505210838544172e-8,
    2.7557319223985893e-6,
    -1.984126984126984e-4,
    8.333333333333333e-3,
    -0.16666666666666666,
];

/// Taylor coefficients of `cos a = 1 + a²·C(a²)` on [−π/4, π/4], highest first
/// (`(−1)^k/(2k)!`, k = 8 … 1); truncation error 6e-17.
pub(crate) const COS: [f64; 8] = [
    4.779477332387385e-14,
    -1.1470745597729725e-11,
    2.08767569878681e-9,
    -2.755731922398589e-7,
    2.48015873015873e-5,
    -1.388888888888889e-3,
    4.1666666666666664e-2,
    -0.5,
];

/// The transcendental functions of the model, as the CPU backend's provenance names them.
pub const MATH: &str = "sin_cos_turns (Taylor, degree 15/16), libm pow";

/// `2π` and `1/(2π)` rounded to f64.
pub const TWO_PI: f64 = std::f64::consts::TAU;
pub const INV_TWO_PI: f64 = 0.15915494309189535;

/// `(sin 2πx, cos 2πx)` for `x` in turns, WGSL `sin_cos_turns`: `x` is reduced to the nearest
/// quarter turn `q/4` (`x − q/4` is exact by Sterbenz's lemma), `a = 2π(x − q/4)` lies in
/// [−π/4, π/4], and the Taylor polynomials `SIN` and `COS` are evaluated by Horner's rule
/// in `T`; the quadrant `q mod 4` swaps and negates them.
///
/// Accuracy in f64 (`sin_cos_turns_is_within_2_ulp`): within 2 ulp of `sin 2πx` and `cos 2πx`
/// for |x| ≤ 64 turns (the model calls it on pair positions ξ ∈ [0, 1) and on pick angles of a
/// few dozen turns).
#[inline(always)]
pub fn sin_cos_turns<T: Real>(x: T) -> (T, T) {
    let quarter = (T::of(4.0) * x).round_even();
    let a = T::of(TWO_PI) * (x - T::of(0.25) * quarter);
    let a2 = a * a;
    let mut s = T::of(SIN[0]);
    for &k in &SIN[1..] {
        s = s * a2 + T::of(k);
    }
    let s = a + a * a2 * s;
    let mut c = T::of(COS[0]);
    for &k in &COS[1..] {
        c = c * a2 + T::of(k);
    }
    let c = T::one() + a2 * c;
    match quarter.to_i64().unwrap_or(0) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `(sin 2πx, cos 2πx)` to about 1 ulp: the argument `2π(x − q/4)` in double-double, then
    /// `libm`'s sine and cosine (within 1 ulp) with the first-order correction for its low part.
    fn reference(x: f64) -> (f64, f64) {
        const TWO_PI_LO: f64 = 2.4492935982947064e-16;
        let q = (4.0 * x).round_ties_even();
        let r = x - 0.25 * q;
        let hi = TWO_PI * r;
        let lo = TWO_PI.mul_add(r, -hi) + TWO_PI_LO * r;
        let (s, c) = libm::sincos(hi);
        let (s, c) = (s + c * lo, c - s * lo);
        match (q as i64) & 3 {
            0 => (s, c),
            1 => (c, -s),
            2 => (-s, -c),
            _ => (-c, s),
        }
    }

    /// Distance in units in the last place of `want`.
    fn ulps(got: f64, want: f64) -> f64 {
        if got == want {
            return 0.0;
        }
        let ulp = f64::from_bits(want.abs().to_bits() + 1) - want.abs();
        (got - want).abs() / ulp
    }

    #[test]
    fn sin_cos_turns_is_within_2_ulp() {
        let mut worst = (0.0_f64, 0.0);
        let n = 400_000;
        for i in 0..=n {
            // Dense on [0, 1) (pair positions), then spread out to ±64 turns.
            let x = if i % 2 == 0 {
                i as f64 / n as f64
            } else {
                128.0 * (i as f64 / n as f64) - 64.0 + 1e-7 * i as f64
            };
            let (s, c) = sin_cos_turns(x);
            let (rs, rc) = reference(x);
            for e in [ulps(s, rs), ulps(c, rc)] {
                if e > worst.0 {
                    worst = (e, x);
                }
            }
        }
        assert!(worst.0 <= 2.0, "{} ulp at x = {:e}", worst.0, worst.1);
    }

    #[test]
    fn sin_cos_turns_is_exact_at_the_quarter_turns() {
        assert_eq!(sin_cos_turns(0.0_f64), (0.0, 1.0));
        assert_eq!(sin_cos_turns(0.25_f64), (1.0, -0.0));
        assert_eq!(sin_cos_turns(0.5_f64), (-0.0, -1.0));
        assert_eq!(sin_cos_turns(-0.25_f64), (-1.0, 0.0));
    }

    #[test]
    fn round_even_is_round_ties_even() {
        // Equal as values: a negative x that rounds to zero gives +0 instead of −0.
        for x in [
            0.5_f64,
            1.5,
            2.5,
            -0.5,
            -1.5,
            0.49999999999999994,
            3.7,
            -3.7,
            1e15 + 0.5,
            0.0,
        ] {
            assert_eq!(Real::round_even(x), f64::round_ties_even(x), "{x}");
        }
        for x in [0.5_f32, 1.5, 2.5, -2.5, 3.7, -3.7, 1e6 + 0.5] {
            assert_eq!(Real::round_even(x), f32::round_ties_even(x), "{x}");
        }
    }

    #[test]
    fn pow_is_libm() {
        assert_eq!(Real::pow(20.0_f64, 0.7).to_bits(), libm::pow(20.0, 0.7).to_bits());
        assert_eq!(Real::pow(1.3_f32, 0.5).to_bits(), libm::powf(1.3, 0.5).to_bits());
    }
}
