//! Simulated experts, the paper's metrics (App. H), statistics, and the simulated experiments
//! (Sec. 5, App. J, K).

pub mod baseline;
pub mod metrics;
mod output;
pub mod paper;
pub mod policy_reward;
pub mod simulate;
pub mod stats;

pub use simulate::{simulate, Arm, Metric, SimConfig, SimResults};
