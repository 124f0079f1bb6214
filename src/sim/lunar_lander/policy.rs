//! Trajectory features and the policy search.
//!
//! # Features
//!
//! The paper (App. G.1 and the table of its LunarLander figure) describes each trajectory by
//! eight features. They are computed here from the states recorded after every physics step,
//! `t = 0..=T` (`t = 0` is the state returned by reset, `T` the number of steps taken),
//! with `dt = 1/50 s`, body position `p_t = (x_t, y_t)` (m) and angle `θ_t` (rad):
//!
//! | index | name                      | definition                                            |
//! |-------|---------------------------|-------------------------------------------------------|
//! | 0     | `mean_angle`              | mean of θ_t over t = 0..=T (signed, rad)              |
//! | 1     | `total_angle`             | Σ_{t=1..T} abs(θ_t)·dt: accumulated absolute heading (rad·s) |
//! | 2     | `distance_to_goal`        | final distance ‖p_T − g‖ to the pad's landing point g = (pad centre x, helipad_y + 18/30) (m); g is the origin of Gymnasium's observation, where the body rests after a centred landing |
//! | 3     | `total_rotation`          | Σ_{t=1..T} abs(θ_t − θ_{t−1}) (rad)                   |
//! | 4     | `path_length`             | Σ_{t=1..T} ‖p_t − p_{t−1}‖ (m)                        |
//! | 5     | `final_vertical_velocity` | vy_T (m/s, negative when falling)                     |
//! | 6     | `completion_time`         | T·dt: when the episode ended, by crash, landing or time limit (s); the paper's "crash time" |
//! | 7     | `score`                   | the environment's return Σ r_t                        |
//!
//! The paper's eighth raw quantity "landed on the pad without the body touching the ground" is
//! kept as the separate flag [`landed_on_pad`].
//!
//! # Policy search
//!
//! [`search`] runs the cross-entropy method over the heuristic's ten constants
//! ([`HeuristicParams`]) to maximise the mean over episodes of `wᵀ (φ / FEATURE_SCALES)`.
//! Dividing by fixed rough scales makes every feature count about equally, so a random
//! `w ~ N(0, I)` is a meaningful reward; centring is not needed because a constant shift does
//! not change which policy is best.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::env::{Action, LunarLander, Terrain, FPS, LEG_DOWN, SCALE};
use super::heuristic::{HeuristicParams, N_CONSTANTS};

/// Number of trajectory features.
pub const N_FEATURES: usize = 8;

/// The eight features of one trajectory, in [`FEATURE_NAMES`] order.
pub type Phi = [f64; N_FEATURES];

/// Feature names, snake_case, in feature order.
pub const FEATURE_NAMES: [&str; N_FEATURES] = [
    "mean_angle",
    "total_angle",
    "distance_to_goal",
    "total_rotation",
    "path_length",
    "final_vertical_velocity",
    "completion_time",
    "score",
];

/// Rough spread of each feature, used only to put the features on comparable scales inside
/// [`search`]. Measured once over 400 episodes of heuristics whose constants were perturbed by
/// `N(0, c²)` (the search's initial distribution) as the robust spread (p90 − p10) / 2.56 and
/// rounded: mean angle 0.23 rad, total angle 0.65 rad·s, distance 8.3 m, rotation 1.2 rad,
/// path 6.2 m, final vy 5.3 m/s, time 4.2 s, score 330. Those episodes crashed (49%), left the
/// screen (33%), came to rest (12%; 7% on the pad) or hit the time limit (6%).
pub const FEATURE_SCALES: Phi = [0.2, 0.5, 5.0, 1.0, 5.0, 5.0, 5.0, 200.0];

/// How an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Outcome {
    /// The lander came to rest (Box2D sleep): the +100 end.
    Rested,
    /// The hull touched the ground.
    Crashed,
    /// |x| left the screen.
    OutOfBounds,
    /// 1000 steps without any of the above.
    TimeLimit,
}

/// Everything recorded over one episode, one entry per physics step (index 0: after reset).
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRecord {
    pub terrain: Terrain,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub angle: Vec<f64>,
    pub vx: Vec<f64>,
    pub vy: Vec<f64>,
    /// Leg contact flags as the observation reports them (Gymnasium's, see
    /// [`LunarLander::leg_contacts`]); leg 0 is on the +x side, leg 1 on the −x side.
    pub legs: Vec<[bool; 2]>,
    /// Whether each leg really touches the ground ([`LunarLander::legs_touching`]).
    pub legs_touching: Vec<[bool; 2]>,
    /// `actions[t]` is the action that led to state t (`actions[0]`: the reset's no-op).
    pub actions: Vec<Action>,
    pub episode_return: f64,
    pub outcome: Outcome,
    /// Whether the hull touched the ground at any time.
    pub hull_contact: bool,
}

impl EpisodeRecord {
    /// Number of steps taken (T).
    pub fn steps(&self) -> usize {
        self.x.len().saturating_sub(1)
    }
}

/// Runs the heuristic with `params` for one episode on an environment seeded with
/// `episode_seed` and records it.
pub fn run_episode(params: &HeuristicParams, episode_seed: u64) -> EpisodeRecord {
    let mut env = LunarLander::new(episode_seed);
    let mut obs = env.reset();
    let mut rec = EpisodeRecord {
        terrain: env.terrain().clone(),
        x: Vec::new(),
        y: Vec::new(),
        angle: Vec::new(),
        vx: Vec::new(),
        vy: Vec::new(),
        legs: Vec::new(),
        legs_touching: Vec::new(),
        actions: Vec::new(),
        episode_return: 0.0,
        outcome: Outcome::TimeLimit,
        hull_contact: false,
    };
    let record = |rec: &mut EpisodeRecord, env: &LunarLander, action: Action| {
        let p = env.position();
        let v = env.velocity();
        rec.x.push(p[0]);
        rec.y.push(p[1]);
        rec.angle.push(env.angle());
        rec.vx.push(v[0]);
        rec.vy.push(v[1]);
        rec.legs.push(env.leg_contacts());
        rec.legs_touching.push(env.legs_touching());
        rec.actions.push(action);
    };
    record(&mut rec, &env, Action::Noop);
    loop {
        let action = params.action(&obs);
        let step = env.step(action);
        rec.episode_return += step.reward;
        obs = step.obs;

        record(&mut rec, &env, action);
        if step.terminated || step.truncated {
            // Same precedence as the environment's reward: crash / out of bounds first.
            rec.outcome = if env.hull_contact() {
                Outcome::Crashed
            } else if obs[0].abs() >= 1.0 {
                Outcome::OutOfBounds
            } else if step.terminated {
                Outcome::Rested
            } else {
                Outcome::TimeLimit
            };
            rec.hull_contact = env.hull_contact();
            return rec;
        }
    }
}

/// The eight features of a recorded episode (definitions in the module docs).
pub fn features(rec: &EpisodeRecord) -> Phi {
    let dt = 1.0 / FPS;
    let n = rec.x.len();
    if n == 0 {
        return [0.0; N_FEATURES];
    }
    let last = n - 1;
    let mean_angle = rec.angle.iter().sum::<f64>() / n as f64;
    let total_angle = rec.angle.iter().skip(1).map(|a| a.abs() * dt).sum::<f64>();
    let t = &rec.terrain;
    let goal = (
        0.5 * (t.helipad_x1 + t.helipad_x2),
        t.helipad_y + LEG_DOWN / SCALE,
    );
    let distance_to_goal = (rec.x[last] - goal.0).hypot(rec.y[last] - goal.1);
    let total_rotation = rec
        .angle
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .sum::<f64>();
    let path_length = (1..n)
        .map(|i| (rec.x[i] - rec.x[i - 1]).hypot(rec.y[i] - rec.y[i - 1]))
        .sum::<f64>();
    [
        mean_angle,
        total_angle,
        distance_to_goal,
        total_rotation,
        path_length,
        rec.vy[last],
        last as f64 * dt,
        rec.episode_return,
    ]
}

/// Landed on the pad: the episode ended by the lander coming to rest, with both legs down
/// (really touching, not Gymnasium's flags),
/// the body's x between the pad's edges, and the hull never having touched the ground.
pub fn landed_on_pad(rec: &EpisodeRecord) -> bool {
    let (Some(&x), Some(legs)) = (rec.x.last(), rec.legs_touching.last()) else {
        return false;
    };
    rec.outcome == Outcome::Rested
        && legs[0]
        && legs[1]
        && x >= rec.terrain.helipad_x1
        && x <= rec.terrain.helipad_x2
        && !rec.hull_contact
}

/// The linear reward `wᵀ (φ / FEATURE_SCALES)` that [`search`] maximises.
pub fn scaled_reward(weights: &Phi, phi: &Phi) -> f64 {
    weights
        .iter()
        .zip(phi.iter().zip(FEATURE_SCALES.iter()))
        .map(|(w, (f, s))| w * f / s)
        .sum()
}

/// Settings of the cross-entropy method.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CemConfig {
    /// Candidates sampled per iteration.
    pub population: usize,
    /// Best candidates kept to refit the sampling distribution.
    pub elites: usize,
    pub iterations: usize,
    /// Episodes per candidate; all candidates of one iteration share the same episode seeds
    /// (common random numbers), so they are compared on the same terrains.
    pub episodes: usize,
    /// Initial standard deviation of each log-factor `u_k` (see [`search`]).
    pub init_log_std: f64,
    /// Extra exploration noise on `u_k`, added at the first iteration and decaying linearly to
    /// zero, so the distribution does not collapse before the last iterations.
    pub extra_log_noise: f64,
}

impl CemConfig {
    /// The budget measured in SIMULATORS.md: 24 × 12 × 4 = 1152 episodes per policy.
    pub const DEFAULT: CemConfig = CemConfig {
        population: 24,
        elites: 6,
        iterations: 12,
        episodes: 4,
        init_log_std: 1.0,
        extra_log_noise: 0.2,
    };
}

impl Default for CemConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Result of one [`search`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SearchResult {
    /// The constants at the final mean of the sampling distribution, rounded to 9 decimals.
    pub params: HeuristicParams,
    /// Best mean scaled reward of each iteration's candidates (rounded to 6 decimals).
    pub best_per_iteration: Vec<f64>,
}

/// How far from the pad's centre the search may put the controller's target `c9`, in
/// observation units (the screen spans ±1, the pad about ±0.2).
pub const TARGET_RANGE: f64 = 0.7;

/// Cross-entropy method over the heuristic's ten constants, maximising the mean over episodes
/// of [`scaled_reward`].
///
/// Search space: `c_k = g_k · exp(u_k)` for Gymnasium's nine constants `g` and
/// `c9 = TARGET_RANGE · tanh(u_9)` for the target, with `u ~ N(m, diag σ²)`, starting at
/// `m = 0` (Gymnasium's controller), `σ = init_log_std`. Searching the log of the
/// magnitudes keeps each constant's sign, i.e. the controller's structure (steer towards the
/// target, damp, descend), while letting any gain shrink towards zero or grow by large factors:
/// that is enough to crash (no thrust), hover (high target), spin, drift, land off the pad (a
/// target beside it), or land well. A search in the raw constants mostly found sign flips that
/// fire the main engine for ever and fly off the top of the screen, since distances and path
/// lengths then grow without bound and dominate any reward that values them.
///
/// Deterministic in `seed`, whatever the number of rayon threads: all candidates are drawn
/// sequentially from one generator and episode seeds are pure functions of
/// (seed, iteration, episode).
pub fn search(weights: &Phi, config: &CemConfig, seed: u64) -> SearchResult {
    const DIM: usize = N_CONSTANTS;
    let base = HeuristicParams::GYMNASIUM.c;
    let to_params = |u: &[f64; DIM]| {
        let mut c = [0.0; DIM];
        for k in 0..DIM - 1 {
            c[k] = base[k] * u[k].exp();
        }
        c[DIM - 1] = TARGET_RANGE * u[DIM - 1].tanh();
        HeuristicParams { c }
    };
    let mut mean = [0.0f64; DIM];
    let mut std = [config.init_log_std; DIM];
    let mut rng =
        ChaCha8Rng::seed_from_u64(crate::rng::derive_seed(seed, super::CEM_SAMPLING_STREAM, 0));
    let population = config.population.max(1);
    let elites = config.elites.clamp(1, population);
    let episodes = config.episodes.max(1);
    let mut best_per_iteration = Vec::with_capacity(config.iterations);

    for iteration in 0..config.iterations {
        let samples: Vec<[f64; DIM]> = (0..population)
            .map(|_| {
                let mut u = [0.0; DIM];
                for k in 0..DIM {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    u[k] = mean[k] + std[k] * z;
                }
                u
            })
            .collect();
        let candidates: Vec<HeuristicParams> = samples.iter().map(to_params).collect();
        let episode_seeds: Vec<u64> = (0..episodes)
            .map(|e| {
                let index = (iteration * episodes + e) as u64;
                crate::rng::derive_seed(seed, super::CEM_EPISODE_STREAM, index)
            })
            .collect();
        // One parallel task per (candidate, episode); collected in order.
        let scores: Vec<f64> = (0..population * episodes)
            .into_par_iter()
            .map(|job| {
                let rec = run_episode(&candidates[job / episodes], episode_seeds[job % episodes]);
                scaled_reward(weights, &features(&rec))
            })
            .collect();
        let objective: Vec<f64> = scores
            .chunks(episodes)
            .map(|s| s.iter().sum::<f64>() / episodes as f64)
            .collect();
        // Rank best first; a stable sort keeps ties in candidate order (deterministic).
        let mut order: Vec<usize> = (0..population).collect();
        order.sort_by(|&a, &b| objective[b].total_cmp(&objective[a]));
        best_per_iteration.push(objective[order[0]]);

        let decay = 1.0 - iteration as f64 / config.iterations as f64;
        let extra = config.extra_log_noise * decay;
        for k in 0..DIM {
            let values: Vec<f64> = order[..elites].iter().map(|&i| samples[i][k]).collect();
            let m = values.iter().sum::<f64>() / elites as f64;
            let var = values.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / elites as f64;
            mean[k] = m;
            std[k] = (var + extra * extra).sqrt();
        }
    }
    // Rounded so that the constants written to JSON are exactly the ones the rollouts use.
    SearchResult {
        params: HeuristicParams {
            c: to_params(&mean).c.map(|v| crate::num::round_to(v, 9)),
        },
        best_per_iteration: best_per_iteration
            .into_iter()
            .map(|v| crate::num::round_to(v, 6))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn features_are_finite() {
        let params = [
            HeuristicParams::GYMNASIUM,
            HeuristicParams {
                c: [0.0; N_CONSTANTS],
            },
            HeuristicParams {
                c: [-1.0, 2.0, -0.4, 3.0, 0.5, -1.0, 2.0, 0.5, -0.05, 0.5],
            },
        ];
        for p in &params {
            for seed in 0..3 {
                let rec = run_episode(p, seed);
                let phi = features(&rec);
                assert!(phi.iter().all(|v| v.is_finite()), "{phi:?}");
                assert!(phi[2] >= 0.0 && phi[3] >= 0.0 && phi[4] >= 0.0 && phi[6] > 0.0);
                assert!((phi[7] - rec.episode_return).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn gymnasium_heuristic_lands_on_pad() {
        let landed = (0..20)
            .filter(|&s| landed_on_pad(&run_episode(&HeuristicParams::GYMNASIUM, s)))
            .count();
        assert!(landed >= 12, "only {landed}/20 landings on the pad");
    }

    #[test]
    fn search_is_deterministic_across_thread_counts() {
        let config = CemConfig {
            population: 4,
            elites: 2,
            iterations: 2,
            episodes: 2,
            ..CemConfig::DEFAULT
        };
        let w = [0.3, -1.0, 0.5, 0.2, -0.7, 1.1, 0.4, -0.2];
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map(|pool| pool.install(|| search(&w, &config, 7)))
        };
        match (run(1), run(2)) {
            (Ok(a), Ok(b)) => assert_eq!(a, b),
            (a, b) => panic!("thread pool failed: {:?} {:?}", a.err(), b.err()),
        }
    }
}
