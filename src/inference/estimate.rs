//! Which point estimate of Θ stands for the posterior: the MAP (the paper's) or the posterior
//! mean with the modes' labels fixed by the MAP.

use serde::{Deserialize, Serialize};

use super::Posterior;
use crate::model::Params;
use crate::num::{hungarian, squared_distance};

/// The point estimate that the MSE metric scores.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Estimate {
    /// The maximum a posteriori Θ̂ (the paper's).
    #[default]
    Map,
    /// The posterior mean, each sample's modes matched to the MAP's: under squared error the
    /// best estimate once the labels are fixed, if the samples are the posterior's.
    Mean,
}

impl Estimate {
    /// Whether this is the paper's estimate (the default, left out of stored files).
    pub fn is_map(&self) -> bool {
        *self == Estimate::Map
    }
}

/// How often each sample's modes are matched again to the running mean after the first
/// matching to the MAP (the mean moves a little from the MAP, and a sample near the boundary
/// between two labellings may change sides).
const REMATCHES: usize = 3;

/// The posterior mean of Θ: each sample's modes matched by the Hungarian algorithm (squared
/// distance of ω) to `reference`'s, usually the MAP, then to the mean itself [`REMATCHES`]
/// times; modes sorted by decreasing α. `reference` when the posterior is empty or its samples
/// have another number of modes.
pub fn posterior_mean(reference: &Params, posterior: &Posterior) -> Params {
    let modes = reference.modes();
    let d = reference.d;
    let usable = !posterior.samples.is_empty()
        && posterior
            .samples
            .iter()
            .all(|s| s.modes() == modes && s.d == d);
    if !usable {
        return reference.clone();
    }
    let n = posterior.samples.len() as f64;
    let mut centre = reference.clone();
    for _ in 0..=REMATCHES {
        let mut omega = vec![0.0; modes * d];
        let mut alpha = vec![0.0; modes];
        for sample in &posterior.samples {
            for (i, &j) in mode_matching(&centre, sample).iter().enumerate() {
                for (sum, &w) in omega[i * d..(i + 1) * d].iter_mut().zip(sample.omega(j)) {
                    *sum += w;
                }
                alpha[i] += sample.alpha[j];
            }
        }
        centre = Params {
            alpha: alpha.iter().map(|a| a / n).collect(),
            omega: omega.iter().map(|w| w / n).collect(),
            d,
        };
    }
    centre.sorted_by_weight()
}

/// The modes of `other` matched to those of `reference` (same count) by the Hungarian algorithm
/// on the squared distance of their ω: entry i is the mode of `other` that plays mode i.
pub fn mode_matching(reference: &Params, other: &Params) -> Vec<usize> {
    let cost: Vec<Vec<f64>> = (0..reference.modes())
        .map(|i| {
            (0..other.modes())
                .map(|j| squared_distance(reference.omega(i), other.omega(j)))
                .collect()
        })
        .collect();
    hungarian(&cost)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(alpha: [f64; 2], omega: [f64; 4]) -> Params {
        Params {
            alpha: alpha.to_vec(),
            omega: omega.to_vec(),
            d: 2,
        }
    }

    #[test]
    fn the_mean_undoes_label_switching() {
        // Two samples of the same two modes, the second with its labels swapped: averaging
        // without matching would give (0.5, 0.5) for both modes.
        let posterior = Posterior::from_chains(
            vec![
                (params([0.625, 0.375], [1.0, 0.0, 0.0, 1.0]), 0.0, 0),
                (params([0.125, 0.875], [0.0, 3.0, 3.0, 0.0]), 0.0, 0),
            ],
            2,
        );
        let reference = params([0.6, 0.4], [1.5, 0.0, 0.0, 1.5]);
        let mean = posterior_mean(&reference, &posterior);
        assert_eq!(mean.alpha, vec![0.75, 0.25]);
        assert_eq!(mean.omega, vec![2.0, 0.0, 0.0, 2.0]);
    }

    #[test]
    fn an_unusable_posterior_gives_the_reference() {
        let reference = params([0.5, 0.5], [1.0, 2.0, 3.0, 4.0]);
        let empty = Posterior::from_chains(Vec::new(), 0);
        assert_eq!(posterior_mean(&reference, &empty), reference);
    }
}
