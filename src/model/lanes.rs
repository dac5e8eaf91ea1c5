//! W instances side by side: the f64 vector the lane form of the model computes in (issue 12
//! items 1 and 2), and the model's sine over it.
//!
//! Vector twin of [`super::real`].
//!
//! # Same bits as the scalar reference
//! Every operation of [`Wide`] is the scalar IEEE operation applied lane by lane
//! (`+ − × ÷`, negation as a sign flip, selects on masks): Rust never fuses or reassociates
//! floating-point operations, so the compiler may put lanes in SSE2, AVX2 or AVX-512
//! registers, and lane `l` of a result has the bits the scalar code computes from lane `l` of
//! its inputs, for any width. The lane code keeps the scalar code's order of operations
//! term by term (`tests/lanes.rs` compares every field bit for bit).
//!
//! The vectors are plain arrays the compiler vectorises, not a SIMD crate's types: `wide`
//! and simba fix the width at compile time and `pulp` the instruction set at its own level,
//! while here the width is the backend's choice at run time (`backends::cpu::lanes`) and the
//! instruction set is picked per width by `#[target_feature]` functions there.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// W f64 values, one per instance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wide<const W: usize>(pub [f64; W]);

/// W lane conditions, all ones (true) or all zeros (false) per lane, as comparisons give
/// them in vector registers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mask<const W: usize>(pub [u64; W]);

impl<const W: usize> Wide<W> {
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        Wide([x; W])
    }

    #[inline(always)]
    pub fn zero() -> Self {
        Wide([0.0; W])
    }

    /// Lane `l` is `f(l)`.
    #[inline(always)]
    pub fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        Wide(std::array::from_fn(f))
    }

    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Wide(std::array::from_fn(|l| f(self.0[l], o.0[l])))
    }

    #[inline(always)]
    fn test(self, o: Self, f: impl Fn(f64, f64) -> bool) -> Mask<W> {
        Mask(std::array::from_fn(|l| if f(self.0[l], o.0[l]) { !0 } else { 0 }))
    }

    /// `self > o` lane by lane.
    #[inline(always)]
    pub fn gt(self, o: Self) -> Mask<W> {
        self.test(o, |a, b| a > b)
    }

    /// `self ≥ o` lane by lane.
    #[inline(always)]
    pub fn ge(self, o: Self) -> Mask<W> {
        self.test(o, |a, b| a >= b)
    }

    /// `self < o` lane by lane.
    #[inline(always)]
    pub fn lt(self, o: Self) -> Mask<W> {
        self.test(o, |a, b| a < b)
    }

    /// `self ≤ o` lane by lane.
    #[inline(always)]
    pub fn le(self, o: Self) -> Mask<W> {
        self.test(o, |a, b| a <= b)
    }

    /// Set where the lane is finite.
    #[inline(always)]
    pub fn finite(self) -> Mask<W> {
        Mask::from_fn(|l| self.0[l].is_finite())
    }

    /// The bits of every lane, as `u64`.
    #[inline(always)]
    fn bits(self) -> [u64; W] {
        self.0.map(f64::to_bits)
    }

    /// `-self` where `flip` is set (a sign flip: the scalar code's negation).
    #[inline(always)]
    pub fn negated_if(self, flip: Mask<W>) -> Self {
        let b = self.bits();
        Wide(std::array::from_fn(|l| f64::from_bits(b[l] ^ (flip.0[l] & (1 << 63)))))
    }
}

impl<const W: usize> Mask<W> {
    /// Lane `l` set where `f(l)`.
    #[inline(always)]
    pub fn from_fn(mut f: impl FnMut(usize) -> bool) -> Self {
        Mask(std::array::from_fn(|l| if f(l) { !0 } else { 0 }))
    }

    /// `a` where set, else `b`, lane by lane (the bits of one or the other).
    #[inline(always)]
    pub fn select(self, a: Wide<W>, b: Wide<W>) -> Wide<W> {
        let (a, b) = (a.bits(), b.bits());
        Wide(std::array::from_fn(|l| {
            f64::from_bits((a[l] & self.0[l]) | (b[l] & !self.0[l]))
        }))
    }

    /// Whether lane `l` is set.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> bool {
        self.0[l] != 0
    }
}

impl<const W: usize> BitOr for Mask<W> {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        Mask(std::array::from_fn(|l| self.0[l] | o.0[l]))
    }
}

impl<const W: usize> BitAnd for Mask<W> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        Mask(std::array::from_fn(|l| self.0[l] & o.0[l]))
    }
}

impl<const W: usize> Not for Mask<W> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        Mask(self.0.map(|m| !m))
    }
}

impl<const W: usize> Add for Wide<W> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        self.zip(o, |a, b| a + b)
    }
}

impl<const W: usize> Sub for Wide<W> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        self.zip(o, |a, b| a - b)
    }
}

impl<const W: usize> Mul for Wide<W> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        self.zip(o, |a, b| a * b)
    }
}

impl<const W: usize> Div for Wide<W> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        self.zip(o, |a, b| a / b)
    }
}

impl<const W: usize> Neg for Wide<W> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Wide(self.0.map(|a| -a))
    }
}

/// `1.5·2⁵²`, [`super::real::Real::round_even`]'s shifter for f64.
const SHIFTER: f64 = 6755399441055744.0;

/// [`super::real::sin_cos_turns`] in lanes, the same operations: `q = (4x + S) − S` rounds
/// `4x` to the nearest integer as `round_even` does, and the quadrant `q mod 4` is read from
/// the low mantissa bits of `4x + S` (which hold `q` in two's complement for |4x| < 2⁵¹), so
/// the swaps and sign flips are selects instead of a `match`. Non-finite inputs give NaN in
/// both forms (possibly of another sign); the lane step hands such lanes to the scalar code.
#[inline(always)]
pub fn sin_cos_turns<const W: usize>(x: Wide<W>) -> (Wide<W>, Wide<W>) {
    use super::real::{COS, SIN, TWO_PI};
    let shifted = Wide::splat(4.0) * x + Wide::splat(SHIFTER);
    let quarter = shifted - Wide::splat(SHIFTER);
    let a = Wide::splat(TWO_PI) * (x - Wide::splat(0.25) * quarter);
    let a2 = a * a;
    let mut s = Wide::splat(SIN[0]);
    for &k in &SIN[1..] {
        s = s * a2 + Wide::splat(k);
    }
    let s = a + a * a2 * s;
    let mut c = Wide::splat(COS[0]);
    for &k in &COS[1..] {
        c = c * a2 + Wide::splat(k);
    }
    let c = Wide::splat(1.0) + a2 * c;
    let q = shifted.bits();
    let odd = Mask(std::array::from_fn(|l| 0u64.wrapping_sub(q[l] & 1)));
    let sin_flip = Mask(std::array::from_fn(|l| 0u64.wrapping_sub((q[l] >> 1) & 1)));
    let cos_flip = Mask(std::array::from_fn(|l| {
        0u64.wrapping_sub((q[l].wrapping_add(1) >> 1) & 1)
    }));
    (
        odd.select(c, s).negated_if(sin_flip),
        odd.select(s, c).negated_if(cos_flip),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::real::sin_cos_turns as scalar;

    #[test]
    fn sin_cos_turns_in_lanes_has_the_scalar_bits() {
        // Pair positions, pick angles up to ±64 turns, the quarter turns and their ties.
        let mut xs: Vec<f64> = (0..4000).map(|i| i as f64 / 4000.0).collect();
        xs.extend((0..4000).map(|i| 128.0 * (i as f64 / 4000.0) - 64.0 + 1e-7 * i as f64));
        xs.extend([
            0.0, -0.0, 0.125, 0.375, -0.125, -0.375, 0.25, 0.5, 0.75, -0.25, 1.0, 63.875,
        ]);
        for chunk in xs.chunks_exact(4) {
            let (s, c) = sin_cos_turns(Wide([chunk[0], chunk[1], chunk[2], chunk[3]]));
            for (l, &x) in chunk.iter().enumerate() {
                let (rs, rc) = scalar(x);
                assert_eq!(
                    (s.0[l].to_bits(), c.0[l].to_bits()),
                    (rs.to_bits(), rc.to_bits()),
                    "x = {x:e}"
                );
            }
        }
    }

    #[test]
    fn select_and_sign_flip_keep_the_bits() {
        let a = Wide([1.5, -0.0, f64::INFINITY, 3.0]);
        let b = Wide([2.0, 0.0, -1.0, f64::MIN_POSITIVE]);
        let m = Mask::from_fn(|l| l % 2 == 0);
        assert_eq!(m.select(a, b).0, [1.5, 0.0, f64::INFINITY, f64::MIN_POSITIVE]);
        assert_eq!(m.select(a, b).0[1].to_bits(), 0.0_f64.to_bits());
        let flipped = a.negated_if(m);
        assert_eq!(
            flipped.0.map(f64::to_bits),
            [-1.5_f64, -0.0, f64::NEG_INFINITY, 3.0].map(f64::to_bits)
        );
        assert_eq!(a.gt(b), Mask([0, 0, !0, !0]));
        assert_eq!(
            Wide([1.0, f64::NAN, f64::INFINITY, -0.0]).finite(),
            Mask([!0, 0, 0, !0])
        );
        assert_eq!(a.ge(b), Mask([0, !0, !0, !0]));
        assert_eq!(a.lt(b), Mask([!0, 0, 0, 0]));
        assert_eq!(a.le(b), Mask([!0, !0, 0, 0]));
        let (x, y) = (Mask([0, 0, !0, !0]), Mask([0, !0, 0, !0]));
        assert_eq!(
            ((x | y).0, (x & y).0, (!x).0),
            ([0, !0, !0, !0], [0, 0, 0, !0], [!0, !0, 0, 0])
        );
        let nan = Wide([f64::NAN; 4]);
        assert_eq!(
            (nan.gt(b), nan.ge(b), nan.lt(b), nan.le(b)),
            (Mask([0; 4]), Mask([0; 4]), Mask([0; 4]), Mask([0; 4]))
        );
    }
}
