//! Simulated experts, the paper's metrics (App. H), statistics, and the simulated experiments
//! (Sec. 5, App. J, K).

pub mod baseline;
pub mod metrics;
mod output;
pub mod paper;
pub mod part;
pub mod policy_reward;
pub mod shard;
pub mod simulate;
pub mod stats;

pub use shard::Shard;
pub use simulate::{simulate, simulate_shard, Arm, Metric, SimConfig, SimResults};
