//! A keyed bijection on [0, n), computed without storage.
//!
//! A balanced Feistel network on 2·h bits, with 2^(2h) the smallest power of four ≥ n, is a
//! permutation of [0, 4^h) for any round function (Luby and Rackoff, "How to construct
//! pseudorandom permutations from pseudorandom functions", SIAM J. Comput. 17(2), 1988: four
//! rounds of a pseudorandom function give a strong pseudorandom permutation). Cycle-walking
//! (Black and Rogaway, "Ciphers with arbitrary finite domains", CT-RSA 2002) restricts it to
//! [0, n): re-encrypt until the value falls below n. Since 4^h < 4n, fewer than four steps are
//! needed on average. The round function is Philox4x32-10 under the key.

use super::philox::{philox4x32_10, split};

/// Feistel rounds.
const ROUNDS: u32 = 4;
/// Fourth counter word of the round function: separates these Philox blocks from the uniforms
/// of a [`Stream`](super::philox::Stream) with the same key, whose fourth word is 0.
const FEISTEL_DOMAIN: u32 = 0x5045_524D; // ASCII "PERM"

/// π_key(i): the image of `i` under the keyed permutation of [0, n).
///
/// A bijection of [0, n) for every `key` and `n ≥ 1`; different keys give unrelated
/// permutations. Panics if `i ≥ n`.
pub fn permute(key: u64, n: u64, i: u64) -> u64 {
    assert!(i < n, "permute: index {i} is outside [0, {n})");
    let half = half_bits(n);
    let mut x = i;
    loop {
        x = feistel(key, half, x);
        if x < n {
            return x;
        }
    }
}

/// h such that 4^h is the smallest power of four ≥ n (at least 1, so the halves are nonempty).
fn half_bits(n: u64) -> u32 {
    let bits = u64::BITS - (n - 1).leading_zeros();
    bits.div_ceil(2).max(1)
}

/// One pass of the balanced Feistel network on 2·`half` bits: (L, R) ↦ (R, L ⊕ F(R)).
fn feistel(key: u64, half: u32, x: u64) -> u64 {
    let mask = (1u64 << half) - 1;
    let (mut left, mut right) = (x >> half, x & mask);
    for round in 0..ROUNDS {
        let f = u64::from(round_function(key, half, round, right)) & mask;
        (left, right) = (right, left ^ f);
    }
    (left << half) | right
}

/// The round function: word 0 of Philox4x32-10 at counter (R, round, half, "PERM").
///
/// R < 2^32 since half ≤ 32. Including `half` makes the permutations of different domain sizes
/// independent.
fn round_function(key: u64, half: u32, round: u32, right: u64) -> u32 {
    let (k0, k1) = split(key);
    philox4x32_10([right as u32, round, half, FEISTEL_DOMAIN], [k0, k1])[0]
}
