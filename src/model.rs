//! The mixture of Plackett–Luce models over linear rewards (paper Sec. 3, Eq. 2).
//!
//! A trajectory ξ has a standardised feature vector φ(ξ) ∈ R^d; mode m rewards it with
//! R_m(ξ) = ω_mᵀφ(ξ); an answer to a query of K items is a ranking, best first, whose probability
//! is P(x | Q, Θ) = Σ_m α_m Π_i exp(R_m(ξ_ai)) / Σ_{j≥i} exp(R_m(ξ_aj)). Everything is computed in
//! log space with log-sum-exp, so it stays finite for any finite input.

pub(crate) mod fast_exp;
pub(crate) mod features;
mod order_blocks;
mod params;
mod plackett_luce;

pub use fast_exp::{exp_nonpositive, exp_nonpositive_in_place};
pub use features::{Answer, Features};
pub use params::{identifiable_modes, Params, Prior};
pub(crate) use plackett_luce::sample_index;
pub use plackett_luce::{
    ln_mixture, ln_plackett_luce, ln_sum_exp, sample_plackett_luce, LikelihoodScratch, LnLikelihood,
};
