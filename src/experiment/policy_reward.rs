//! Learned policy rewards (Fig. 5, App. H.3): after some queries, each mode's MAP reward gets a
//! policy from the same search that generated the LunarLander set — the cross-entropy method over
//! the heuristic controller's constants (the paper trained a DQN) — and that policy is scored under
//! the true reward it was matched to (Hungarian matching of the weights).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::shard::Shard;
use super::simulate::SimResults;
use super::stats::{format_p, mean, paired_t_test, std_err, TTest};
use crate::dataset::{Dataset, Standardizer};
use crate::model::Params;
use crate::num::hungarian;
use crate::sim::lunar_lander::{self, policy, CemConfig};
use crate::{rng, Error, Result};

/// Settings of the evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyRewardConfig {
    /// Query counts after which policies are learned.
    pub checkpoints: Vec<usize>,
    /// The policy search.
    pub cem: CemConfig,
    /// Episodes scoring each found policy.
    pub eval_episodes: usize,
}

impl Default for PolicyRewardConfig {
    fn default() -> Self {
        PolicyRewardConfig {
            checkpoints: vec![5, 10, 15],
            cem: CemConfig {
                population: 12,
                elites: 3,
                iterations: 6,
                episodes: 2,
                ..CemConfig::DEFAULT
            },
            eval_episodes: 10,
        }
    }
}

impl PolicyRewardConfig {
    /// A small budget for `--quick`.
    pub fn quick() -> Self {
        PolicyRewardConfig {
            checkpoints: vec![5, 10, 15],
            cem: CemConfig {
                population: 8,
                elites: 2,
                iterations: 3,
                episodes: 1,
                ..CemConfig::DEFAULT
            },
            eval_episodes: 3,
        }
    }
}

/// The checkpoints (the paper's 5, 10, 15 queries) that a budget of `queries` reaches, and the
/// budget itself where it is not one of them: no row is labelled with queries never asked, and
/// the last queries asked are always scored (7 gives 5 and 7; 20 gives 5, 10, 15 and 20).
pub fn checkpoints_within(checkpoints: &[usize], queries: usize) -> Vec<usize> {
    let mut within: Vec<usize> = checkpoints
        .iter()
        .copied()
        .filter(|&c| c <= queries)
        .collect();
    if within.last() != Some(&queries) {
        within.push(queries);
    }
    within
}

/// Progress ticks of [`evaluate`] for `runs` runs of `queries` queries: 2 arms × 2 modes × the
/// checkpoints within the budget, plus the oracle's 2 searches per run.
pub fn ticks(runs: usize, queries: usize) -> u64 {
    let checkpoints = checkpoints_within(&PolicyRewardConfig::default().checkpoints, queries);
    (runs * (2 * 2 * checkpoints.len() + 2)) as u64
}

/// The scores: per arm and checkpoint, one value per (run, true mode).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyRewards {
    /// The settings.
    pub config: PolicyRewardConfig,
    /// `rewards[arm][checkpoint][run * M + mode]`.
    pub rewards: Vec<(String, Vec<Vec<f64>>)>,
    /// Policies searched on the true reward itself: an upper reference, per (run, mode).
    pub oracle: Vec<f64>,
    /// Paired t-test of the first arm against the second, per checkpoint.
    pub tests: Vec<Option<TTest>>,
    /// Set when these are one shard's runs only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
}

/// The true reward ω*ᵀ z(φ) of a policy's mean standardised features over episodes.
fn score(
    params: &lunar_lander::HeuristicParams,
    omega: &[f64],
    standardizer: &Standardizer,
    seeds: &[u64],
) -> f64 {
    let values: Vec<f64> = seeds
        .iter()
        .map(|&s| {
            let phi = policy::features(&policy::run_episode(params, s));
            let z = standardizer.apply(&phi);
            z.iter().zip(omega).map(|(a, b)| a * b).sum()
        })
        .collect();
    mean(&values)
}

/// Weights for the policy search (which rewards wᵀ(φ / FEATURE_SCALES)) equal to a reward ωᵀz on
/// standardised features z = (φ − μ)/σ, up to a constant.
fn search_weights(omega: &[f64], standardizer: &Standardizer) -> policy::Phi {
    let mut w = [0.0; policy::N_FEATURES];
    for (f, wf) in w.iter_mut().enumerate() {
        let s = standardizer.std[f];
        *wf = if s > 0.0 {
            omega[f] * policy::FEATURE_SCALES[f] / s
        } else {
            0.0
        };
    }
    w
}

/// Matches learned modes to true modes by the Hungarian algorithm: `result[true mode] = learned`.
fn match_modes(truth: &Params, estimate: &Params) -> Vec<usize> {
    let cost: Vec<Vec<f64>> = (0..truth.modes())
        .map(|i| {
            (0..estimate.modes())
                .map(|j| {
                    truth
                        .omega(i)
                        .iter()
                        .zip(estimate.omega(j))
                        .map(|(a, b)| (a - b) * (a - b))
                        .sum()
                })
                .collect()
        })
        .collect();
    hungarian(&cost)
}

/// Runs the evaluation over a LunarLander simulation whose arms learned M = true M modes.
pub fn evaluate(
    set: &Dataset,
    results: &SimResults,
    config: &PolicyRewardConfig,
    progress: &(dyn Fn() + Sync),
) -> Result<PolicyRewards> {
    if set.dim() != policy::N_FEATURES || set.name != "lunar_lander" {
        return Err(Error::param(
            "dataset",
            "the policy-reward experiment needs the lunar_lander set",
        ));
    }
    let standardizer = set.standardizer();
    let sim = &results.config;
    let modes = sim.true_modes;
    let seed = sim.seed;
    // Episode seeds per run, shared by every arm (a paired comparison).
    let eval_seeds = |run: usize| -> Vec<u64> {
        (0..config.eval_episodes as u64)
            .map(|e| rand::Rng::gen(&mut rng::derive(seed ^ 0x5EED, (run as u64) << 16 | e)))
            .collect()
    };
    // The runs these results hold: every run, or one shard's (position `at` holds run `runs[at]`).
    let runs: Vec<usize> = results
        .shard
        .map_or_else(|| (0..sim.runs).collect(), |s| s.runs(sim.runs));
    let mut tasks = Vec::new();
    for (a, arm) in sim.arms.iter().enumerate() {
        for (c, &checkpoint) in config.checkpoints.iter().enumerate() {
            for (at, &run) in runs.iter().enumerate() {
                for mode in 0..modes {
                    tasks.push((a, arm.name.clone(), c, checkpoint, at, run, mode));
                }
            }
        }
    }
    let scores: Vec<((usize, usize, usize, usize), f64)> = tasks
        .into_par_iter()
        .map(|(a, name, c, checkpoint, at, run, mode)| {
            let curves = &results.methods[&name];
            let estimate = curves.map[at]
                .get(checkpoint.min(sim.queries) - 1)
                .cloned()
                .flatten()
                .ok_or_else(|| {
                    Error::invariant(format!(
                        "run {run} of {name} has no MAP after {checkpoint} queries"
                    ))
                })?;
            let truth = &results.truths[at];
            let learned = match_modes(truth, &estimate)[mode];
            let w = search_weights(estimate.omega(learned), &standardizer);
            let search_seed =
                rand::Rng::gen(&mut rng::derive(seed, (run * 1000 + c * 10 + mode) as u64));
            let found = policy::search(&w, &config.cem, search_seed);
            let value = score(
                &found.params,
                truth.omega(mode),
                &standardizer,
                &eval_seeds(run),
            );
            progress();
            Ok(((a, c, at, mode), value))
        })
        .collect::<Result<_>>()?;
    let oracle: Vec<f64> = (0..runs.len() * modes)
        .into_par_iter()
        .map(|slot| {
            let (at, mode) = (slot / modes, slot % modes);
            let run = runs[at];
            // Seeded by the run index, so a run scores the same in a shard as in the whole.
            let k = run * modes + mode;
            let truth = &results.truths[at];
            let w = search_weights(truth.omega(mode), &standardizer);
            let found = policy::search(
                &w,
                &config.cem,
                rand::Rng::gen(&mut rng::derive(seed ^ 0x0AC1E, k as u64)),
            );
            progress();
            score(
                &found.params,
                truth.omega(mode),
                &standardizer,
                &eval_seeds(run),
            )
        })
        .collect();
    let mut rewards: Vec<(String, Vec<Vec<f64>>)> = sim
        .arms
        .iter()
        .map(|arm| {
            (
                arm.name.clone(),
                vec![vec![0.0; runs.len() * modes]; config.checkpoints.len()],
            )
        })
        .collect();
    for ((a, c, at, mode), v) in scores {
        rewards[a].1[c][at * modes + mode] = v;
    }
    Ok(PolicyRewards::with_tests(
        config.clone(),
        rewards,
        oracle,
        results.shard,
    ))
}

impl PolicyRewards {
    fn with_tests(
        config: PolicyRewardConfig,
        rewards: Vec<(String, Vec<Vec<f64>>)>,
        oracle: Vec<f64>,
        shard: Option<Shard>,
    ) -> Self {
        let tests = (0..config.checkpoints.len())
            .map(|c| match rewards.as_slice() {
                [first, second, ..] => paired_t_test(&first.1[c], &second.1[c]),
                _ => None,
            })
            .collect();
        PolicyRewards {
            config,
            rewards,
            oracle,
            tests,
            shard,
        }
    }

    /// The scores of every run from the parts of every shard, as one machine computes them.
    /// `sim` is the merged simulation (for the run count and the true modes); the parts were
    /// checked to be one sweep's when their simulations merged.
    pub fn merge(parts: &[PolicyRewards], sim: &SimResults) -> Result<PolicyRewards> {
        let by_index: std::collections::BTreeMap<usize, &PolicyRewards> = parts
            .iter()
            .filter_map(|p| p.shard.map(|s| (s.index, p)))
            .collect();
        let count = parts.first().and_then(|p| p.shard).map_or(0, |s| s.count);
        let first = parts
            .first()
            .filter(|_| by_index.len() == count && count > 0);
        let Some(first) = first else {
            return Err(Error::param(
                "parts",
                "the policy-reward parts do not cover every shard once",
            ));
        };
        let modes = sim.config.true_modes;
        let slot =
            |run: usize, mode: usize| (by_index[&(run % count)], (run / count) * modes + mode);
        let every = |value: &dyn Fn(&PolicyRewards, usize) -> f64| -> Vec<f64> {
            (0..sim.config.runs)
                .flat_map(|run| (0..modes).map(move |mode| (run, mode)))
                .map(|(run, mode)| {
                    let (part, at) = slot(run, mode);
                    value(part, at)
                })
                .collect()
        };
        let rewards = first
            .rewards
            .iter()
            .enumerate()
            .map(|(a, (name, checkpoints))| {
                let per_checkpoint = (0..checkpoints.len())
                    .map(|c| every(&|p: &PolicyRewards, at| p.rewards[a].1[c][at]))
                    .collect();
                (name.clone(), per_checkpoint)
            })
            .collect();
        let oracle = every(&|p: &PolicyRewards, at| p.oracle[at]);
        Ok(PolicyRewards::with_tests(
            first.config.clone(),
            rewards,
            oracle,
            None,
        ))
    }

    /// The summary section.
    pub fn summary(&self) -> String {
        let mut s = String::from(
            "Policy search: the cross-entropy method over the heuristic controller's ten constants, Gymnasium's nine and a target x \
             (the generator of the lunar_lander set; the paper trained a DQN), maximising each mode's MAP reward; \
             each policy is scored by the mean true reward ω*ᵀz(φ) of its matched true mode over fixed episodes \
             (the same for every arm). Values are mean ± s.e. over runs × true modes.\n\n",
        );
        let _ = std::fmt::Write::write_fmt(&mut s, format_args!("CEM: population {}, elites {}, iterations {}, episodes per candidate {}; {} scoring episodes.\n\n| after queries | {} | paired t-test p |\n| --- |{}--- |\n",
            self.config.cem.population, self.config.cem.elites, self.config.cem.iterations, self.config.cem.episodes, self.config.eval_episodes,
            self.rewards.iter().map(|r| r.0.as_str()).collect::<Vec<_>>().join(" | "),
            " --- |".repeat(self.rewards.len())));
        for (c, checkpoint) in self.config.checkpoints.iter().enumerate() {
            let cells: Vec<String> = self
                .rewards
                .iter()
                .map(|r| format!("{:.3} ± {:.3}", mean(&r.1[c]), std_err(&r.1[c])))
                .collect();
            let p = self.tests[c].map_or("n/a".to_string(), |t| {
                format!("{} (t = {:.2})", format_p(t.p), t.t)
            });
            let _ = std::fmt::Write::write_fmt(
                &mut s,
                format_args!("| {checkpoint} | {} | {p} |\n", cells.join(" | ")),
            );
        }
        let _ = std::fmt::Write::write_fmt(
            &mut s,
            format_args!(
                "\nReference: a policy searched on the true reward itself scores {:.3} ± {:.3}.\n",
                mean(&self.oracle),
                std_err(&self.oracle)
            ),
        );
        s
    }

    /// One series per arm over the checkpoints, mean ± s.e.
    pub fn figure_series(&self) -> Vec<crate::plot::Series> {
        self.rewards
            .iter()
            .enumerate()
            .map(|(i, (name, per_checkpoint))| {
                let m: Vec<f64> = per_checkpoint.iter().map(|v| mean(v)).collect();
                let se: Vec<f64> = per_checkpoint.iter().map(|v| std_err(v)).collect();
                crate::plot::Series {
                    label: name.clone(),
                    lower: m.iter().zip(&se).map(|(a, b)| a - b).collect(),
                    upper: m.iter().zip(&se).map(|(a, b)| a + b).collect(),
                    center: m,
                    dashed: false,
                    color: crate::plot::method_color(name, i),
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checkpoints_stay_within_the_budget_and_the_ticks_follow() {
        let paper = [5, 10, 15];
        assert_eq!(checkpoints_within(&paper, 3), [3]);
        assert_eq!(checkpoints_within(&paper, 7), [5, 7]);
        assert_eq!(checkpoints_within(&paper, 12), [5, 10, 12]);
        assert_eq!(checkpoints_within(&paper, 15), [5, 10, 15]);
        assert_eq!(checkpoints_within(&paper, 20), [5, 10, 15, 20]);
        // 2 arms × 2 modes per checkpoint, and the oracle's 2 searches, per run.
        assert_eq!(ticks(4, 3), 4 * (4 + 2));
        assert_eq!(ticks(4, 15), 4 * (12 + 2));
    }
}
