//! LunarLander trajectories for reward learning from rankings.
//!
//! * [`env`]: our own LunarLander environment, rebuilt from the facts of Gymnasium's
//!   `gymnasium/envs/box2d/lunar_lander.py` (identical in gym 0.21 / LunarLander-v2), with the
//!   Box2D port `box2d-rs` hidden inside it.
//! * [`heuristic`]: Gymnasium's built-in heuristic controller, with its nine constants exposed
//!   and a tenth, the x it steers to.
//! * [`policy`]: the eight trajectory features of the paper (App. G.1, "LunarLander
//!   Trajectories", and its Fig. 7) and a cross-entropy-method search over the heuristic's
//!   constants that maximises a linear reward of those features.
//! * [`generate`]: the data set of App. G.1: 10 random linear rewards, one policy per reward,
//!   100 rollouts per policy, 1000 trajectories in all.
//!
//! The paper trained one DQN per reward; we search the heuristic's constants instead, which is
//! fast and deterministic, and redraw a reward whose policy looks like an earlier one, so the
//! ten policies visibly differ (they fall, hover, wander, leave the screen, land on the pad).

pub mod env;
pub mod generate;
pub mod heuristic;
pub mod policy;

pub use env::{Action, LunarLander, Obs, Step, Terrain};
pub use generate::{
    generate, generate_with, rollout, GenerateConfig, LunarMotion, LunarSet, LunarTrajectory,
};
pub use heuristic::{check, HeuristicCheck, HeuristicParams, N_CONSTANTS};
pub use policy::{CemConfig, EpisodeRecord, Features, Outcome, FEATURE_NAMES};

/// Seed stream of [`heuristic::check`]'s episodes.
const CHECK_STREAM: u64 = 1;
/// Seed stream of the CEM's sampling of candidate constants.
const CEM_SAMPLING_STREAM: u64 = 2;
/// Seed stream of the CEM's evaluation episodes.
const CEM_EPISODE_STREAM: u64 = 3;
/// Seed stream of the random reward weights.
const REWARD_STREAM: u64 = 4;
/// Seed stream of each policy's CEM search seed.
const CEM_SEED_STREAM: u64 = 6;
/// Seed stream of the data set's rollouts.
const ROLLOUT_STREAM: u64 = 5;

/// SplitMix64 finaliser: a well-mixed 64-bit value from a 64-bit value.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A seed for item `index` of stream `stream` under the master `seed`. Pure function, so a
/// parallel loop gets the same seeds whatever the scheduling.
pub fn derive_seed(seed: u64, stream: u64, index: u64) -> u64 {
    mix(mix(mix(seed) ^ stream.wrapping_mul(0xD6E8_FEB8_6659_FD93)) ^ index)
}

/// `x` rounded to `decimals` decimals: the nearest double to the short decimal, which JSON
/// writes and reads back exactly.
fn round_to(x: f64, decimals: i32) -> f64 {
    let f = 10f64.powi(decimals);
    (x * f).round() / f
}
