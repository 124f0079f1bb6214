//! The LunarLander trajectory set of the paper's App. G.1: random linear rewards
//! `w_p ~ N(0, I_8)`, one policy per reward (here: the cross-entropy method over the
//! heuristic's constants, see [`super::policy`]), and 100 rollouts of each policy.
//!
//! Everything is a pure function of the seed: the policies are searched one after the other
//! (each search is parallel but thread-count independent) and rollout `r` of policy `p` uses
//! the episode seed `derive_seed(seed, ROLLOUT_STREAM, 100·p + r)`. Motion floats are rounded
//! to 4 decimals and features to 6, so regenerated output is bit-stable across runs.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::json;

use super::round_to;

use super::env::FPS;
use super::heuristic::HeuristicParams;
use super::policy::{
    features, landed_on_pad, run_episode, search, CemConfig, EpisodeRecord, Features, Outcome,
    FEATURE_NAMES, FEATURE_SCALES, N_FEATURES,
};

/// Rate of the stored motion: every second physics step.
pub const MOTION_RATE_HZ: f64 = FPS / 2.0;

/// The whole trajectory set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LunarSet {
    pub feature_names: Vec<String>,
    /// Human-readable summary, one line per policy.
    pub description: String,
    /// Seed, CEM settings, feature scales, reward weights and policy constants.
    pub parameters: serde_json::Value,
    pub trajectories: Vec<LunarTrajectory>,
}

/// One rollout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LunarTrajectory {
    /// `p{policy}_r{rollout:03}`, e.g. `p0_r000`.
    pub id: String,
    pub policy: usize,
    /// Environment seed of the episode ([`super::env::LunarLander::new`]).
    pub seed: u64,
    /// The eight features ([`FEATURE_NAMES`]), rounded to 6 decimals.
    pub features: Vec<f64>,
    pub landed_on_pad: bool,
    /// The environment's return (equal to the `score` feature), rounded to 6 decimals.
    pub episode_return: f64,
    pub motion: LunarMotion,
}

/// The motion of one rollout at 25 Hz, for display. All floats rounded to 4 decimals.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LunarMotion {
    /// 25: frame k is the state after physics step 2k (frame 0: the state after reset).
    pub rate_hz: f64,
    /// x of the 11 terrain points (m).
    pub terrain_x: Vec<f64>,
    /// The 11 smoothed terrain heights (m).
    pub terrain_y: Vec<f64>,
    /// Pad left edge x, right edge x, and nominal height y (m).
    pub helipad: [f64; 3],
    /// Lander body origin (m).
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Lander angle (rad, anticlockwise positive).
    pub angle: Vec<f64>,
    /// Lander velocity (m/s).
    pub vx: Vec<f64>,
    pub vy: Vec<f64>,
    /// Whether the leg on the −x side of the hull (Gymnasium's `legs[1]`, `obs[7]`) touches
    /// the ground (real contact, see [`super::env::LunarLander::legs_touching`]).
    pub leg_left: Vec<bool>,
    /// Same for the leg on the +x side (Gymnasium's `legs[0]`, `obs[6]`).
    pub leg_right: Vec<bool>,
    /// Action that led to the frame's state: 0 none, 1 left, 2 main, 3 right engine.
    pub engine: Vec<u8>,
}

/// Size of a generated set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GenerateConfig {
    pub policies: usize,
    pub rollouts_per_policy: usize,
    pub cem: CemConfig,
}

impl GenerateConfig {
    /// The paper's set: 10 policies × 100 rollouts.
    pub const DEFAULT: GenerateConfig = GenerateConfig {
        policies: 10,
        rollouts_per_policy: 100,
        cem: CemConfig::DEFAULT,
    };
}

impl Default for GenerateConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

fn round4(x: f64) -> f64 {
    round_to(x, 4)
}

/// Every second entry (frames at 25 Hz), starting with the reset state.
fn every_second<T: Copy>(v: &[T]) -> Vec<T> {
    v.iter().step_by(2).copied().collect()
}

fn motion_of(rec: &EpisodeRecord) -> LunarMotion {
    let t = &rec.terrain;
    let floats = |v: &[f64]| every_second(v).into_iter().map(round4).collect::<Vec<_>>();
    LunarMotion {
        rate_hz: MOTION_RATE_HZ,
        terrain_x: t.chunk_x.iter().copied().map(round4).collect(),
        terrain_y: t.smooth_y.iter().copied().map(round4).collect(),
        helipad: [
            round4(t.helipad_x1),
            round4(t.helipad_x2),
            round4(t.helipad_y),
        ],
        x: floats(&rec.x),
        y: floats(&rec.y),
        angle: floats(&rec.angle),
        vx: floats(&rec.vx),
        vy: floats(&rec.vy),
        leg_left: every_second(&rec.legs_touching)
            .iter()
            .map(|l| l[1])
            .collect(),
        leg_right: every_second(&rec.legs_touching)
            .iter()
            .map(|l| l[0])
            .collect(),
        engine: every_second(&rec.actions)
            .iter()
            .map(|a| a.index())
            .collect(),
    }
}

/// Runs one episode of the heuristic with `params` on the environment seeded with
/// `episode_seed`. `id` is left empty and `policy` 0: [`generate`] fills them in.
pub fn rollout(params: &HeuristicParams, episode_seed: u64) -> LunarTrajectory {
    rollout_with_outcome(params, episode_seed).0
}

fn rollout_with_outcome(params: &HeuristicParams, episode_seed: u64) -> (LunarTrajectory, Outcome) {
    let rec = run_episode(params, episode_seed);
    let phi = features(&rec);
    let trajectory = LunarTrajectory {
        id: String::new(),
        policy: 0,
        seed: episode_seed,
        features: phi.iter().map(|&f| round_to(f, 6)).collect(),
        landed_on_pad: landed_on_pad(&rec),
        episode_return: round_to(rec.episode_return, 6),
        motion: motion_of(&rec),
    };
    (trajectory, rec.outcome)
}

/// The paper's set (10 policies × 100 rollouts) for `seed`.
pub fn generate(seed: u64) -> LunarSet {
    generate_with(seed, &GenerateConfig::DEFAULT)
}

/// The reward weights `w_p ~ N(0, I_8)` of a set, drawn in policy order and rounded to 6
/// decimals (so the weights stored in JSON are exactly the ones searched with).
pub fn reward_weights(seed: u64, policies: usize) -> Vec<Features> {
    let mut rng = ChaCha8Rng::seed_from_u64(super::derive_seed(seed, super::REWARD_STREAM, 0));
    (0..policies)
        .map(|_| {
            let mut w = [0.0; N_FEATURES];
            for v in w.iter_mut() {
                *v = round_to(StandardNormal.sample(&mut rng), 6);
            }
            w
        })
        .collect()
}

/// Episode seed of rollout `r` of policy `p`.
pub fn episode_seed(seed: u64, rollouts_per_policy: usize, p: usize, r: usize) -> u64 {
    super::derive_seed(
        seed,
        super::ROLLOUT_STREAM,
        (p * rollouts_per_policy + r) as u64,
    )
}

/// A set of any size (tests use small ones).
pub fn generate_with(seed: u64, config: &GenerateConfig) -> LunarSet {
    let weights = reward_weights(seed, config.policies);
    // Policies one after the other; each search parallelises its episodes internally.
    let searches: Vec<_> = weights
        .iter()
        .enumerate()
        .map(|(p, w)| {
            let search_seed = super::derive_seed(seed, super::CEM_SEED_STREAM, p as u64);
            search(w, &config.cem, search_seed)
        })
        .collect();

    let n = config.rollouts_per_policy;
    let rolled: Vec<(LunarTrajectory, Outcome)> = (0..config.policies * n)
        .into_par_iter()
        .map(|job| {
            let (p, r) = (job / n, job % n);
            let (mut tr, outcome) =
                rollout_with_outcome(&searches[p].params, episode_seed(seed, n, p, r));
            tr.id = format!("p{p}_r{r:03}");
            tr.policy = p;
            (tr, outcome)
        })
        .collect();

    let mut description = format!(
        "LunarLander trajectories (paper App. G.1): {} random linear rewards w ~ N(0, I_8) over \
         the features scaled by {:?}, one policy per reward found by the cross-entropy method \
         over Gymnasium's heuristic constants, {} rollouts each; seed {seed}.\n\
         Per policy: outcome rates, then mean features ({}).\n",
        config.policies,
        FEATURE_SCALES,
        n,
        FEATURE_NAMES.join(", ")
    );
    for p in 0..config.policies {
        let group: Vec<&(LunarTrajectory, Outcome)> =
            rolled.iter().filter(|(t, _)| t.policy == p).collect();
        let count = group.len().max(1) as f64;
        let rate = |f: &dyn Fn(&(LunarTrajectory, Outcome)) -> bool| {
            100.0 * group.iter().filter(|g| f(g)).count() as f64 / count
        };
        let mut mean = [0.0; N_FEATURES];
        for (t, _) in &group {
            for (m, f) in mean.iter_mut().zip(&t.features) {
                *m += f / count;
            }
        }
        let mean_text: Vec<String> = mean.iter().map(|m| format!("{m:.3}")).collect();
        description.push_str(&format!(
            "p{p}: landed on pad {:.0}%, rested {:.0}%, crashed {:.0}%, out of bounds {:.0}%, \
             time limit {:.0}%; mean features [{}]\n",
            rate(&|g| g.0.landed_on_pad),
            rate(&|g| g.1 == Outcome::Rested),
            rate(&|g| g.1 == Outcome::Crashed),
            rate(&|g| g.1 == Outcome::OutOfBounds),
            rate(&|g| g.1 == Outcome::TimeLimit),
            mean_text.join(", ")
        ));
    }

    let parameters = json!({
        "seed": seed,
        "policies": config.policies,
        "rollouts_per_policy": n,
        "cem": config.cem,
        "feature_scales": FEATURE_SCALES,
        "reward_weights": weights,
        "search_space": "c_k = gymnasium_k * exp(u_k), CEM over u",
        "heuristic_constant_order": "c0 angle_targ·s0, c1 angle_targ·s2, c2 angle clip, \
            c3 hover_targ·|s0|, c4 angle gain, c5 angular-velocity damping, c6 hover gain, \
            c7 vertical-velocity damping, c8 action threshold",
        "policy_constants": searches.iter().map(|s| s.params.c).collect::<Vec<_>>(),
        "cem_best_per_iteration": searches
            .iter()
            .map(|s| s.best_per_iteration.clone())
            .collect::<Vec<_>>(),
        "motion_rate_hz": MOTION_RATE_HZ,
    });

    LunarSet {
        feature_names: FEATURE_NAMES.iter().map(|s| s.to_string()).collect(),
        description,
        parameters,
        trajectories: rolled.into_iter().map(|(t, _)| t).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rollout_is_reproducible() {
        let a = rollout(&HeuristicParams::GYMNASIUM, 42);
        let b = rollout(&HeuristicParams::GYMNASIUM, 42);
        assert_eq!(a, b);
        let m = &a.motion;
        let frames = m.x.len();
        assert!(frames > 10);
        for len in [
            m.y.len(),
            m.angle.len(),
            m.vx.len(),
            m.vy.len(),
            m.engine.len(),
        ] {
            assert_eq!(len, frames);
        }
        assert_eq!(m.leg_left.len(), frames);
        assert_eq!(m.terrain_x.len(), 11);
        assert!(a.features.iter().all(|f| f.is_finite()));
        assert_eq!(a.features.len(), FEATURE_NAMES.len());
    }

    #[test]
    fn small_set_regenerates() {
        let config = GenerateConfig {
            policies: 2,
            rollouts_per_policy: 3,
            cem: CemConfig {
                population: 4,
                elites: 2,
                iterations: 1,
                episodes: 1,
                ..CemConfig::DEFAULT
            },
        };
        let set = generate_with(5, &config);
        assert_eq!(set.trajectories.len(), 6);
        assert_eq!(set.trajectories[4].id, "p1_r001");
        assert_eq!(set.description.lines().count(), 2 + 2);
        let constants = &set.parameters["policy_constants"][1];
        let mut c = [0.0; 9];
        for (k, v) in c.iter_mut().enumerate() {
            *v = constants[k].as_f64().unwrap_or(f64::NAN);
        }
        let mut again = rollout(&HeuristicParams { c }, set.trajectories[4].seed);
        again.id = "p1_r001".into();
        again.policy = 1;
        assert_eq!(again, set.trajectories[4]);
        // And the JSON round trip keeps everything.
        let text = serde_json::to_string(&set).unwrap_or_default();
        let back: Result<LunarSet, _> = serde_json::from_str(&text);
        assert!(matches!(back, Ok(ref b) if *b == set));
    }
}
