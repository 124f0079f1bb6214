//! Seeded random number generation.
//!
//! Every parallel task gets its own generator derived from a parent seed and the task's index, so
//! results do not depend on the number of threads or on scheduling.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The generator used throughout mixrank.
pub type Rng = ChaCha8Rng;

/// A generator for sub-task `index` of the stream `seed` (SplitMix64 mixing of the pair).
pub fn derive(seed: u64, index: u64) -> Rng {
    Rng::seed_from_u64(mix(seed ^ mix(index.wrapping_add(0x9E37_79B9_7F4A_7C15))))
}

/// A generator seeded directly.
pub fn seeded(seed: u64) -> Rng {
    Rng::seed_from_u64(seed)
}

/// A seed for item `index` of stream `stream` under the master `seed`. Pure function, so a
/// parallel loop gets the same seeds whatever the scheduling.
pub fn derive_seed(seed: u64, stream: u64, index: u64) -> u64 {
    mix(mix(mix(seed) ^ stream.wrapping_mul(0xD6E8_FEB8_6659_FD93)) ^ index)
}

/// SplitMix64 finaliser: a well-mixed 64-bit value from a 64-bit value.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
