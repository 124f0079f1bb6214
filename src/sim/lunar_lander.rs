//! LunarLander: the environment, its heuristic controller, and a policy search.
//!
//! * [`env`]: our own LunarLander environment, rebuilt from the facts of Gymnasium's
//!   `gymnasium/envs/box2d/lunar_lander.py` (identical in gym 0.21 / LunarLander-v2), with the
//!   Box2D port `box2d-rs` hidden inside it.
//! * [`heuristic`]: Gymnasium's built-in heuristic controller, with its nine constants exposed
//!   and a tenth, the x it steers to.
//! * [`policy`]: the eight trajectory features of the paper (App. G.1, "LunarLander
//!   Trajectories", and its Fig. 7) and a cross-entropy-method search over the heuristic's
//!   constants that maximises a linear reward of those features.
//!
//! The paper trained one DQN per reward; we search the heuristic's constants instead, which is
//! fast and deterministic. The trajectory set built from these is [`crate::dataset::lunar_lander`].

pub mod env;
pub mod heuristic;
pub mod policy;

pub use env::{Action, LunarLander, Obs, Step, Terrain};
pub use heuristic::{check, HeuristicCheck, HeuristicParams, N_CONSTANTS};
pub use policy::{CemConfig, EpisodeRecord, Outcome, Phi, FEATURE_NAMES};

/// Seed stream of [`heuristic::check`]'s episodes.
const CHECK_STREAM: u64 = 1;
/// Seed stream of the CEM's sampling of candidate constants.
const CEM_SAMPLING_STREAM: u64 = 2;
/// Seed stream of the CEM's evaluation episodes.
const CEM_EPISODE_STREAM: u64 = 3;
