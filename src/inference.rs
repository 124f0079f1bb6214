//! Posterior inference over Θ (paper Sec. 4.1, App. C): multi-chain Metropolis–Hastings keeping
//! only the last state of each chain (the paper's moves, or Gibbs sweeps over the answers'
//! allocations to components, which also learn the number of modes in use), and a maximum a
//! posteriori estimate (or the posterior mean).

mod elliptical;
mod estimate;
mod map;
mod metropolis;
mod sparse;

pub use estimate::{mode_matching, posterior_mean, Estimate};
pub use map::{map_estimate, map_estimate_sparse, MapParams};
pub use metropolis::{
    sample_posterior, sample_posterior_until, trace_chains, Cancelled, MhParams, Posterior, Sampler,
};
pub use sparse::{most_probable_modes, sample_allocations_until, SparseModes, DEFAULT_MAX_MODES};
