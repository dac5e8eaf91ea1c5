//! The standard normal distribution: CDF Φ, density φ, inverse CDF Φ⁻¹, and erfc.
//!
//! - Φ⁻¹ is algorithm AS 241, PPND16: M. J. Wichura, "The percentage points of the normal
//!   distribution", Applied Statistics 37(3), 477-484 (1988). Relative accuracy about 1e-16.
//! - erfc is W. J. Cody's rational Chebyshev approximations, "Rational Chebyshev approximations
//!   for the error function", Math. Comp. 23, 631-637 (1969), as in his SPECFUN routine CALERF
//!   (1990 revision): relative accuracy about 1e-16 (exactly: below 6e-19 in the approximations
//!   themselves).
//!
//! Transcendental functions come from the pure-Rust `libm`, so results are bit-identical on
//! every platform.

// The coefficients are quoted with all the digits their authors published.
#![allow(clippy::excessive_precision)]

use libm::{exp, log};

/// 1/√(2π).
const FRAC_1_SQRT_2PI: f64 = 0.398_942_280_401_432_7;

/// AS 241 coefficients, central region |p - 0.5| ≤ 0.425: numerator (a) and denominator (b),
/// lowest degree first.
const A: [f64; 8] = [
    3.387_132_872_796_366_608,
    1.331_416_678_917_843_774_5e2,
    1.971_590_950_306_551_442_7e3,
    1.373_169_376_550_946_112_5e4,
    4.592_195_393_154_987_145_7e4,
    6.726_577_092_700_870_085_3e4,
    3.343_057_558_358_812_810_5e4,
    2.509_080_928_730_122_672_7e3,
];
const B: [f64; 8] = [
    1.0,
    4.231_333_070_160_091_125_2e1,
    6.871_870_074_920_579_083e2,
    5.394_196_021_424_751_107_7e3,
    2.121_379_430_158_659_586_7e4,
    3.930_789_580_009_271_061e4,
    2.872_908_573_572_194_267_4e4,
    5.226_495_278_852_854_561e3,
];
/// AS 241, intermediate tail r = √(-ln min(p, 1-p)) ≤ 5.
const C: [f64; 8] = [
    1.423_437_110_749_683_577_34,
    4.630_337_846_156_545_295_9,
    5.769_497_221_460_691_405_5,
    3.647_848_324_763_204_605_04,
    1.270_458_252_452_368_382_58,
    2.417_807_251_774_506_117_7e-1,
    2.272_384_498_926_918_458_33e-2,
    7.745_450_142_783_414_076_4e-4,
];
const D: [f64; 8] = [
    1.0,
    2.053_191_626_637_758_821_87,
    1.676_384_830_183_803_849_4,
    6.897_673_349_851_000_045_5e-1,
    1.481_039_764_274_800_745_9e-1,
    1.519_866_656_361_645_719_66e-2,
    5.475_938_084_995_344_946e-4,
    1.050_750_071_644_416_843_24e-9,
];
/// AS 241, far tail r > 5.
const E: [f64; 8] = [
    6.657_904_643_501_103_777_2,
    5.463_784_911_164_114_369_9,
    1.784_826_539_917_291_335_8,
    2.965_605_718_285_048_912_3e-1,
    2.653_218_952_657_612_309_3e-2,
    1.242_660_947_388_078_438_6e-3,
    2.711_555_568_743_487_578_15e-5,
    2.010_334_399_292_288_132_65e-7,
];
const F: [f64; 8] = [
    1.0,
    5.998_322_065_558_879_376_9e-1,
    1.369_298_809_227_358_053_1e-1,
    1.487_536_129_085_061_485_25e-2,
    7.868_691_311_456_132_591e-4,
    1.846_318_317_510_054_681_8e-5,
    1.421_511_758_316_445_888_7e-7,
    2.044_263_103_389_939_785_64e-15,
];

/// Horner evaluation of a polynomial with coefficients lowest degree first.
fn horner(coefficients: &[f64], x: f64) -> f64 {
    coefficients.iter().rev().fold(0.0, |acc, &c| acc * x + c)
}

/// Φ⁻¹(p), the standard normal quantile (AS 241 PPND16).
///
/// Φ⁻¹(0) = -∞, Φ⁻¹(1) = +∞, NaN outside [0, 1]. Symmetric: Φ⁻¹(1 - p) = -Φ⁻¹(p) exactly
/// whenever 1 - p is exact. For p > 0.5 the tail uses 1 - p, so values of p near 1 carry only
/// the absolute precision of p; pass the smaller tail probability and negate where it matters.
pub fn quantile(p: f64) -> f64 {
    if !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    let q = p - 0.5;
    if q.abs() <= 0.425 {
        let r = 0.180_625 - q * q;
        return q * horner(&A, r) / horner(&B, r);
    }
    let tail = if q < 0.0 { p } else { 1.0 - p };
    if tail == 0.0 {
        return if q < 0.0 { f64::NEG_INFINITY } else { f64::INFINITY };
    }
    let magnitude = tail_quantile(tail);
    if q < 0.0 {
        -magnitude
    } else {
        magnitude
    }
}

/// |Φ⁻¹(tail)| for a tail probability 0 < tail < 0.075 (AS 241, the two tail regions).
fn tail_quantile(tail: f64) -> f64 {
    let r = (-log(tail)).sqrt();
    if r <= 5.0 {
        let s = r - 1.6;
        horner(&C, s) / horner(&D, s)
    } else {
        let s = r - 5.0;
        horner(&E, s) / horner(&F, s)
    }
}

/// Φ(x) = erfc(-x/√2)/2, the standard normal CDF.
///
/// Accurate in relative terms in the lower tail (to about 2·x²·1e-16 for x ≪ 0, from the
/// rounding of x/√2); use `cdf(-x)` for the upper tail 1 - Φ(x). Underflows to 0 below
/// x ≈ -37.5.
pub fn cdf(x: f64) -> f64 {
    0.5 * erfc(-x * std::f64::consts::FRAC_1_SQRT_2)
}

/// φ(x) = exp(-x²/2)/√(2π), the standard normal density (0 at ±∞).
pub fn pdf(x: f64) -> f64 {
    FRAC_1_SQRT_2PI * exp(-0.5 * x * x)
}

/// Cody, erf for |x| ≤ 0.46875: numerator and denominator (`A`, `B` of CALERF).
const ERF_P: [f64; 5] = [
    3.161_123_743_870_565_6,
    1.138_641_541_510_501_56e2,
    3.774_852_376_853_020_21e2,
    3.209_377_589_138_469_47e3,
    1.857_777_061_846_031_53e-1,
];
const ERF_Q: [f64; 4] = [
    2.360_129_095_234_412_09e1,
    2.440_246_379_344_441_73e2,
    1.282_616_526_077_372_28e3,
    2.844_236_833_439_170_62e3,
];
/// Cody, erfc for 0.46875 < |x| ≤ 4 (`C`, `D` of CALERF).
const ERFC_P: [f64; 9] = [
    5.641_884_969_886_700_89e-1,
    8.883_149_794_388_375_94,
    6.611_919_063_714_162_95e1,
    2.986_351_381_974_001_31e2,
    8.819_522_212_417_690_9e2,
    1.712_047_612_634_070_58e3,
    2.051_078_377_826_071_47e3,
    1.230_339_354_797_997_25e3,
    2.153_115_354_744_038_46e-8,
];
const ERFC_Q: [f64; 8] = [
    1.574_492_611_070_983_47e1,
    1.176_939_508_913_124_99e2,
    5.371_811_018_620_098_58e2,
    1.621_389_574_566_690_19e3,
    3.290_799_235_733_459_63e3,
    4.362_619_090_143_247_16e3,
    3.439_367_674_143_721_64e3,
    1.230_339_354_803_749_42e3,
];
/// Cody, erfc for |x| > 4, in 1/x² (`P`, `Q` of CALERF).
const ERFC_ASYMPTOTIC_P: [f64; 6] = [
    3.053_266_349_612_323_44e-1,
    3.603_448_999_498_044_39e-1,
    1.257_817_261_112_292_46e-1,
    1.608_378_514_874_227_66e-2,
    6.587_491_615_298_378_03e-4,
    1.631_538_713_730_209_78e-2,
];
const ERFC_ASYMPTOTIC_Q: [f64; 5] = [
    2.568_520_192_289_822_42,
    1.872_952_849_923_460_47,
    5.279_051_029_514_284_12e-1,
    6.051_834_131_244_131_91e-2,
    2.335_204_976_268_691_85e-3,
];
/// 1/√π.
const FRAC_1_SQRT_PI: f64 = 0.564_189_583_547_756_286_95;
/// Above this erfc(x) underflows to 0 (CALERF's XBIG for IEEE double).
const ERFC_XBIG: f64 = 26.543;

/// Cody's rational approximation loop: `(((c[last]·y + c[0])·y + c[1])·y ...)`, i.e. the
/// numerator and denominator as CALERF writes them (leading coefficient stored last, the
/// denominator monic), evaluated to `num / den`.
fn cody_ratio(p: &[f64], q: &[f64], y: f64) -> f64 {
    let n = q.len();
    let mut num = p[n] * y;
    let mut den = y;
    for i in 0..n - 1 {
        num = (num + p[i]) * y;
        den = (den + q[i]) * y;
    }
    (num + p[n - 1]) / (den + q[n - 1])
}

/// exp(-y²) computed as exp(-t²)·exp(-(y-t)(y+t)) with t = y rounded down to 1/16: Cody's
/// splitting, which keeps the relative error of the Gaussian factor near 1 ulp for large y.
fn exp_minus_square(y: f64) -> f64 {
    let t = (y * 16.0).trunc() / 16.0;
    let del = (y - t) * (y + t);
    exp(-t * t) * exp(-del)
}

/// erfc(x) = 1 - erf(x), complementary error function (Cody, CALERF with JINT = 1).
///
/// Relative accuracy about 1e-16 over the whole line; 0 above x ≈ 26.5, 2 below x ≈ -6.
pub fn erfc(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    let y = x.abs();
    if y <= 0.468_75 {
        let ysq = y * y;
        return 1.0 - x * cody_ratio(&ERF_P, &ERF_Q, ysq);
    }
    let upper = if y <= 4.0 {
        exp_minus_square(y) * cody_ratio(&ERFC_P, &ERFC_Q, y)
    } else if y >= ERFC_XBIG {
        0.0
    } else {
        let ysq = 1.0 / (y * y);
        let r = ysq * cody_ratio(&ERFC_ASYMPTOTIC_P, &ERFC_ASYMPTOTIC_Q, ysq);
        exp_minus_square(y) * ((FRAC_1_SQRT_PI - r) / y)
    };
    if x < 0.0 {
        2.0 - upper
    } else {
        upper
    }
}
