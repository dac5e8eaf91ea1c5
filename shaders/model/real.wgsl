// CPU twin: src/model/real.rs — the precision the shaders run in (MODEL.md §6: the same
// equations as the CPU reference, differing by precision alone), and the numeric helpers both
// precisions share.
//
// The host builds the f64 module from this same source by swapping the alias below for
// `alias real = f64;`, so every literal is written `real(…)`. f64 arithmetic is kept to
// `+ - * /`, `sqrt`, `fma`, comparisons, `abs`, `min`, `max`, `floor`, `round` and
// conversions: SPIR-V has no f64 sin, cos, exp or pow.

alias real = f32;

const TWO_PI: real = real(6.283185307179586);
const INV_TWO_PI: real = real(0.15915494309189535);

// Exponent bits of an f32: all set for ±inf and NaN.
const F32_EXPONENT: u32 = 0x7f800000u;

/// Whether `x` is infinite or NaN, tested on the bits of its f32 rounding (`x != x` may be
/// folded away by the driver). In f64 a magnitude beyond 3.4e38 also counts: such a state
/// has long diverged.
fn is_nonfinite(x: real) -> bool {
    return (bitcast<u32>(f32(x)) & F32_EXPONENT) == F32_EXPONENT;
}

/// Whether any component of `v` is infinite or NaN (see `is_nonfinite`).
fn any_nonfinite(v: vec4<real>) -> bool {
    let exponent = bitcast<vec4<u32>>(vec4<f32>(v)) & vec4<u32>(F32_EXPONENT);
    return any(exponent == vec4<u32>(F32_EXPONENT));
}

/// `(sin 2πx, cos 2πx)` for `x` in turns: reduced to the nearest quarter turn (exactly: the
/// subtraction is exact by Sterbenz's lemma), then Taylor polynomials on [−π/4, π/4] whose
/// truncation error (5e-17) is below an f64 ulp. One fixed polynomial for both precisions: f64
/// has no sine in SPIR-V, and Vulkan only bounds f32 `sin` to 2⁻¹¹ absolute.
fn sin_cos_turns(x: real) -> vec2<real> {
    let quarter = round(real(4) * x);
    let a = TWO_PI * (x - real(0.25) * quarter);
    let a2 = a * a;
    var s = real(-7.647163731819816e-13);
    s = s * a2 + real(1.6059043836821613e-10);
    s = s * a2 + real(-2.505210838544172e-8);
    s = s * a2 + real(2.7557319223985893e-6);
    s = s * a2 + real(-1.984126984126984e-4);
    s = s * a2 + real(8.333333333333333e-3);
    s = s * a2 + real(-0.16666666666666666);
    s = a + a * a2 * s;
    var c = real(4.779477332387385e-14);
    c = c * a2 + real(-1.1470745597729725e-11);
    c = c * a2 + real(2.08767569878681e-9);
    c = c * a2 + real(-2.755731922398589e-7);
    c = c * a2 + real(2.48015873015873e-5);
    c = c * a2 + real(-1.388888888888889e-3);
    c = c * a2 + real(4.1666666666666664e-2);
    c = c * a2 + real(-0.5);
    c = real(1) + a2 * c;
    switch i32(quarter) & 3 {
        case 0: {
            return vec2<real>(s, c);
        }
        case 1: {
            return vec2<real>(c, -s);
        }
        case 2: {
            return vec2<real>(-s, -c);
        }
        default: {
            return vec2<real>(-c, s);
        }
    }
}
