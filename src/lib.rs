//! mixrank: learn multimodal reward functions from rankings of robot trajectories.
//!
//! Implements "Learning Multimodal Rewards from Rankings" (Myers, Bıyık, Anari, Sadigh, CoRL 2021):
//! a mixture of Plackett–Luce models over linear rewards ([`model`]), a multi-chain
//! Metropolis–Hastings posterior ([`inference`]), information-gain queries found by simulated
//! annealing ([`query`]), the trajectory sets ([`dataset`]) and the simulators that generate them ([`sim`]), the paper's simulated experiments
//! ([`experiment`]) and Rerun replays of trajectories ([`viz`]). The engine is synchronous and
//! every stochastic function takes `&mut R: Rng`, so all results follow from a seed.

pub mod bench;
pub mod dataset;
pub mod diagnose;
pub mod engine;
pub mod error;
pub mod experiment;
pub mod fit;
pub mod fsutil;
pub mod import;
pub mod inference;
pub mod model;
pub mod num;
pub mod plot;
pub mod query;
pub mod read;
pub mod rng;
pub mod session;
pub mod sim;
pub mod simd;
pub mod text;
pub mod tui;
pub mod viz;
pub mod worker;

pub use error::{Error, Result};
