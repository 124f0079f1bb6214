//! Gymnasium's built-in LunarLander heuristic controller, with its nine constants exposed so
//! that a policy search can move them (see [`super::policy`]), plus a tenth of ours: the x the
//! controller steers to, which Gymnasium fixes at the pad's centre (0).
//!
//! With the constants `c[0..10]` (Gymnasium's values in brackets), and the observation `s`:
//!
//! ```text
//! angle_targ = clip(c0·(s0 − c9) + c1·s2, −c2, +c2)  c0 = 0.5, c1 = 1.0, c2 = 0.4, c9 = 0
//! hover_targ = c3·|s0 − c9|                          c3 = 0.55
//! angle_todo = c4·(angle_targ − s4) − c5·s5          c4 = 0.5, c5 = 1.0
//! hover_todo = c6·(hover_targ − s1) − c7·s3          c6 = 0.5, c7 = 0.5
//! if a leg touches: angle_todo = 0, hover_todo = −c7·s3
//! action = main  if hover_todo > |angle_todo| and hover_todo > c8      c8 = 0.05
//!          right if angle_todo < −c8
//!          left  if angle_todo > +c8
//!          none  otherwise
//! ```
//!
//! The order is the order in which the constants appear in `SIMULATORS.md`; `c9` comes last.
//! With `c9 = 0` the arithmetic is Gymnasium's exactly. A nonzero `c9` (in observation units,
//! where the pad spans about ±0.2 and the screen ±1) lets a policy land off the pad on purpose,
//! which the paper's DQN policies could and the nine constants alone cannot. Gymnasium writes
//! the leg-contact damping as a literal 0.5; here it shares `c7` (the same role: damping of
//! vertical speed), so the Gymnasium values reproduce Gymnasium's controller exactly.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::env::{Action, LunarLander, Obs};

/// Number of constants of [`HeuristicParams`].
pub const N_CONSTANTS: usize = 10;

/// The ten constants of the heuristic, in the order documented in the module docs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HeuristicParams {
    pub c: [f64; N_CONSTANTS],
}

/// Outcome of [`check`]: how well a controller does on the original task.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HeuristicCheck {
    pub episodes: usize,
    pub mean_return: f64,
    /// Fraction of episodes with a return of at least 200 ("solved").
    pub success_rate: f64,
}

impl HeuristicParams {
    /// Gymnasium's constants (and the pad's centre as the target).
    pub const GYMNASIUM: HeuristicParams = HeuristicParams {
        c: [0.5, 1.0, 0.4, 0.55, 0.5, 1.0, 0.5, 0.5, 0.05, 0.0],
    };

    /// The action for observation `obs`.
    pub fn action(&self, obs: &Obs) -> Action {
        let c = &self.c;
        let s = obs;
        // Written with max/min rather than clamp: clamp panics when the search proposes a
        // negative bound c2, whereas this form simply yields −c2 (a legal, odd controller).
        let dx = s[0] - c[9];
        let angle_targ = (c[0] * dx + c[1] * s[2]).min(c[2]).max(-c[2]);
        let hover_targ = c[3] * dx.abs();
        let mut angle_todo = c[4] * (angle_targ - s[4]) - c[5] * s[5];
        let mut hover_todo = c[6] * (hover_targ - s[1]) - c[7] * s[3];
        if s[6] > 0.5 || s[7] > 0.5 {
            angle_todo = 0.0;
            hover_todo = -c[7] * s[3];
        }
        if hover_todo > angle_todo.abs() && hover_todo > c[8] {
            Action::Main
        } else if angle_todo < -c[8] {
            Action::Right
        } else if angle_todo > c[8] {
            Action::Left
        } else {
            Action::Noop
        }
    }
}

impl Default for HeuristicParams {
    fn default() -> Self {
        Self::GYMNASIUM
    }
}

/// Return of one episode of `params` on a fresh environment seeded with `episode_seed`.
pub fn episode_return(params: &HeuristicParams, episode_seed: u64) -> f64 {
    let mut env = LunarLander::new(episode_seed);
    let mut obs = env.reset();
    let mut total = 0.0;
    loop {
        let step = env.step(params.action(&obs));
        total += step.reward;
        obs = step.obs;
        if step.terminated || step.truncated {
            return total;
        }
    }
}

/// Runs Gymnasium's heuristic for `episodes` episodes; episode `i` uses the environment seed
/// `derive_seed(seed, CHECK_STREAM, i)`, so the result does not depend on the thread count.
pub fn check(episodes: usize, seed: u64) -> HeuristicCheck {
    let returns: Vec<f64> = (0..episodes)
        .into_par_iter()
        .map(|i| {
            let episode_seed = crate::rng::derive_seed(seed, super::CHECK_STREAM, i as u64);
            episode_return(&HeuristicParams::GYMNASIUM, episode_seed)
        })
        .collect();
    // Sequential sums over the ordered vector: bit-identical for any thread count.
    let n = episodes.max(1) as f64;
    HeuristicCheck {
        episodes,
        mean_return: returns.iter().sum::<f64>() / n,
        success_rate: returns.iter().filter(|&&r| r >= 200.0).count() as f64 / n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heuristic_solves_the_task() {
        let result = check(50, 1);
        assert_eq!(result.episodes, 50);
        assert!(
            result.mean_return > 150.0,
            "mean return {}",
            result.mean_return
        );
    }

    #[test]
    fn check_is_deterministic() {
        assert_eq!(check(6, 9), check(6, 9));
    }
}
