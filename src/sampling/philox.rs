//! Counter-based random numbers: Philox4x32-10 and keyed uniform streams.
//!
//! Philox is from J. K. Salmon, M. A. Moraes, R. O. Dror and D. E. Shaw, "Parallel random
//! numbers: as easy as 1, 2, 3", SC'11 (2011), as implemented in the Random123 library
//! (`philox.h`). A counter-based generator has no state: the block for (key, counter) is a pure
//! function, so any draw of any instance can be computed on any thread, in any order, and gives
//! the same bits on every platform (only integer arithmetic is involved).

/// Multipliers of the two Philox4x32 S-boxes (Random123 `PHILOX_M4x32_0`, `PHILOX_M4x32_1`).
const M0: u32 = 0xD251_1F53;
const M1: u32 = 0xCD9E_8D57;
/// Weyl key increments (Random123 `PHILOX_W32_0`, `PHILOX_W32_1`: golden ratio, sqrt(3) - 1).
const W0: u32 = 0x9E37_79B9;
const W1: u32 = 0xBB67_AE85;
/// Rounds: the Random123 default, a safety margin over the fewest that pass TestU01's BigCrush.
const ROUNDS: usize = 10;

/// Key used only to compress (seed, path id) into a stream key (ASCII "drum", "driv").
const KEY_DERIVATION: [u32; 2] = [0x6472_756D, 0x6472_6976];

/// The Philox4x32-10 block function: 128-bit counter, 64-bit key, 128-bit output.
///
/// Checked against the Random123 known-answer vectors (`tests/kat_vectors`).
pub fn philox4x32_10(counter: [u32; 4], key: [u32; 2]) -> [u32; 4] {
    let mut ctr = counter;
    let mut k = key;
    for round in 0..ROUNDS {
        if round > 0 {
            k = [k[0].wrapping_add(W0), k[1].wrapping_add(W1)];
        }
        ctr = philox_round(ctr, k);
    }
    ctr
}

/// One Philox4x32 round: two 32x32 -> 64 multiplications, then xor with the other words.
fn philox_round(ctr: [u32; 4], key: [u32; 2]) -> [u32; 4] {
    let p0 = u64::from(M0) * u64::from(ctr[0]);
    let p1 = u64::from(M1) * u64::from(ctr[2]);
    let (hi0, lo0) = ((p0 >> 32) as u32, p0 as u32);
    let (hi1, lo1) = ((p1 >> 32) as u32, p1 as u32);
    [hi1 ^ ctr[1] ^ key[0], lo1, hi0 ^ ctr[3] ^ key[1], lo0]
}

/// Splits a `u64` into its (low, high) 32-bit words.
pub(crate) fn split(x: u64) -> (u32, u32) {
    (x as u32, (x >> 32) as u32)
}

/// FNV-1a, 64-bit (Fowler, Noll, Vo; offset basis `0xcbf29ce484222325`, prime `0x100000001b3`).
///
/// A fixed, documented hash: the stable id of a parameter path. Unlike `std`'s `RandomState` it
/// never changes between runs, builds or platforms.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    const OFFSET_BASIS: u64 = 0xCBF2_9CE4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01B3;
    bytes
        .iter()
        .fold(OFFSET_BASIS, |h, &b| (h ^ u64::from(b)).wrapping_mul(PRIME))
}

/// Scale of a 53-bit integer to [0, 1): 2^-53.
const TWO_POW_M53: f64 = 1.0 / 9_007_199_254_740_992.0;

/// Maps the low 53 bits `m` of `bits` to a uniform strictly inside (0, 1).
///
/// The result is `m * 2^-53` (the 2^53 equally spaced values of [0, 1), all exact), except that
/// `m = 0` gives half a grid step, `2^-54`. The largest value is `1 - 2^-53`. So inverse CDFs
/// never see 0 or 1, and the bias (one value in 2^53 moved by 2^-54) is far below resolution.
pub fn uniform_from_bits(bits: u64) -> f64 {
    let m = bits & ((1 << 53) - 1);
    if m == 0 {
        0.5 * TWO_POW_M53
    } else {
        m as f64 * TWO_POW_M53
    }
}

/// A keyed stream of uniforms: one independent stream per (seed, parameter path).
///
/// The 64-bit Philox key is derived from the seed and the path's FNV-1a id by one Philox block:
/// `key = first two words of philox4x32_10((seed lo, seed hi, id lo, id hi), KEY_DERIVATION)`.
/// Distinct (seed, path) pairs thus get unrelated keys; two collide only by chance (2^-64).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stream {
    key: [u32; 2],
}

impl Stream {
    /// The stream of parameter `path` (e.g. `"design.mesh.stiffness"`) under `seed`.
    pub fn new(seed: u64, path: &str) -> Stream {
        let (s0, s1) = split(seed);
        let (p0, p1) = split(fnv1a64(path.as_bytes()));
        let block = philox4x32_10([s0, s1, p0, p1], KEY_DERIVATION);
        Stream {
            key: [block[0], block[1]],
        }
    }

    /// The Philox key as one `u64` (low word first); also keys this stream's permutations.
    pub fn key(&self) -> u64 {
        u64::from(self.key[0]) | (u64::from(self.key[1]) << 32)
    }

    /// The Philox block for counter (instance low, instance high, draw, 0).
    fn block(&self, instance: u64, draw: u32) -> [u32; 4] {
        let (i0, i1) = split(instance);
        philox4x32_10([i0, i1, draw, 0], self.key)
    }

    /// Uniform number `draw` of `instance`, strictly inside (0, 1).
    ///
    /// Built from 53 bits of the block (word 0, then the top 21 bits of word 1) by
    /// [`uniform_from_bits`]. A pure function of (key, instance, draw).
    pub fn uniform(&self, instance: u64, draw: u32) -> f64 {
        let b = self.block(instance, draw);
        let m = (u64::from(b[0]) << 21) | u64::from(b[1] >> 11);
        uniform_from_bits(m)
    }
}
