//! The LunarLander trajectory set of the paper's App. G.1: random linear rewards
//! `w ~ N(0, I_8)`, one policy per reward (here: the cross-entropy method over the
//! heuristic's constants, see [`crate::sim::lunar_lander::policy`]), and 100 rollouts of each policy.
//!
//! Most random rewards are best served by a few behaviours (fall at once, hover to the time
//! limit), so ten independent draws gave look-alike policies: in our first set three of ten
//! fell and crashed within 1.5 s. The set is for people to rank, who must see a difference,
//! so a reward draw whose policy [`Signature::looks_like`] an accepted policy, or would be the
//! fourth policy with the same dominant [`Behaviour`], is rejected and the next reward drawn.
//! Rejected draws are listed in the manifest's generator parameters.
//!
//! Everything is a pure function of the seed: rewards are drawn one after the other from one
//! generator, draw `d` is searched with seed `derive_seed(seed, CEM_SEED_STREAM, d)` (each
//! search is parallel but thread-count independent), and rollout `r` of policy `p` uses the
//! episode seed `derive_seed(seed, ROLLOUT_STREAM, 100·p + r)`. Motion floats are rounded to 4
//! decimals and features to 6, so regenerated output is bit-stable across runs.
//!
//! The paper trained one DQN per reward; we search the heuristic's constants instead
//! ([`crate::sim::lunar_lander`]), which is fast and deterministic.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::num::round_to;
use crate::rng::derive_seed;

use crate::sim::lunar_lander::env::{FPS, MAX_STEPS, W};
use crate::sim::lunar_lander::heuristic::HeuristicParams;
use crate::sim::lunar_lander::policy::{
    features, landed_on_pad, run_episode, search, CemConfig, EpisodeRecord, Outcome, Phi,
    SearchResult, FEATURE_NAMES, FEATURE_SCALES, N_FEATURES, TARGET_RANGE,
};

/// Seed stream of the random reward weights.
const REWARD_STREAM: u64 = 4;
/// Seed stream of each policy's CEM search seed.
const CEM_SEED_STREAM: u64 = 6;
/// Seed stream of the data set's rollouts.
const ROLLOUT_STREAM: u64 = 5;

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
    /// Environment seed of the episode ([`crate::sim::lunar_lander::LunarLander::new`]).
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
    /// the ground (real contact, see [`crate::sim::lunar_lander::LunarLander::legs_touching`]).
    pub leg_left: Vec<bool>,
    /// Same for the leg on the +x side (Gymnasium's `legs[0]`, `obs[6]`).
    pub leg_right: Vec<bool>,
    /// Action that led to the frame's state: 0 none, 1 left, 2 main, 3 right engine.
    pub engine: Vec<u8>,
}

/// How an episode ended, read off its last stored frame (for the viewer and the annotator).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// Came to rest on both legs between the flags.
    LandedOnPad,
    /// Came to rest on both legs elsewhere.
    LandedOffPad,
    /// The hull hit the ground (or the lander ended its episode on its side).
    Crashed,
    /// Flew off the left or right edge of the screen.
    LeftScreen,
    /// Still flying at the 1000-step limit.
    TimeLimit,
}

impl Ending {
    /// A few words, e.g. "landed on the pad".
    pub fn words(self) -> &'static str {
        match self {
            Ending::LandedOnPad => "landed on the pad",
            Ending::LandedOffPad => "landed off the pad",
            Ending::Crashed => "crashed",
            Ending::LeftScreen => "left the screen",
            Ending::TimeLimit => "reached the time limit",
        }
    }
}

impl LunarMotion {
    /// How the episode ended and when (seconds); `None` for an empty motion. Frames hold every
    /// second physics step, so the last frame can be one step before the end: the edges and
    /// the time limit are judged with one frame of slack.
    pub fn ending(&self) -> Option<(Ending, f64)> {
        let last = self.x.len().checked_sub(1)?;
        let at = last as f64 / self.rate_hz;
        let (x, vx) = (self.x[last], self.vx[last]);
        let step = 1.0 / self.rate_hz;
        let ending = if !(0.0..=W).contains(&(x + vx * step)) {
            Ending::LeftScreen
        } else if (last + 1) as f64 * 2.0 >= MAX_STEPS as f64 {
            Ending::TimeLimit
        } else if self.leg_left[last]
            && self.leg_right[last]
            && self.angle[last].abs() < 0.5
            && self.touchdown_speed() < CRASH_SPEED
        {
            let [pad_l, pad_r, _] = self.helipad;
            if (pad_l..=pad_r).contains(&x) {
                Ending::LandedOnPad
            } else {
                Ending::LandedOffPad
            }
        } else {
            Ending::Crashed
        };
        Some((ending, at))
    }

    /// The highest speed from just before the legs last came down to the end (m/s).
    fn touchdown_speed(&self) -> f64 {
        let n = self.x.len();
        let mut first = n.saturating_sub(1);
        while first > 0 && (self.leg_left[first - 1] || self.leg_right[first - 1]) {
            first -= 1;
        }
        (first.saturating_sub(2)..n)
            .map(|k| self.vx[k].hypot(self.vy[k]))
            .fold(0.0, f64::max)
    }
}

/// A touchdown faster than this smashes the hull into the ground: on the shipped set every
/// landing the generator counted as on the pad came down at ≤ 4.3 m/s, every crash onto the pad
/// at ≥ 12.9 m/s.
const CRASH_SPEED: f64 = 6.0;

/// Size of a generated set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GenerateConfig {
    pub policies: usize,
    pub rollouts_per_policy: usize,
    pub cem: CemConfig,
    /// Reward draws after which the look-alike rule is dropped and every draw is kept, so
    /// generation always ends (each draw costs one policy search, about 4 s on 2 cores).
    pub max_reward_draws: usize,
}

impl GenerateConfig {
    /// The paper's set: 10 policies × 100 rollouts.
    pub const DEFAULT: GenerateConfig = GenerateConfig {
        policies: 10,
        rollouts_per_policy: 100,
        cem: CemConfig::DEFAULT,
        max_reward_draws: 80,
    };
}

impl Default for GenerateConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// What a viewer sees one episode do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Behaviour {
    /// The hull hits the ground within [`Behaviour::FALL_SECONDS`]: little or no thrust.
    Falls,
    /// The hull hits the ground later, after flying.
    CrashesLater,
    /// Leaves the screen sideways.
    LeavesScreen,
    /// Still in the air (or not at rest) at the 20 s limit.
    Hovers,
    LandsOnPad,
    /// Comes to rest beside the pad, or astride its edge with one leg off it.
    LandsOffPad,
}

impl Behaviour {
    /// Every behaviour, in declaration order.
    pub const ALL: [Behaviour; 6] = [
        Behaviour::Falls,
        Behaviour::CrashesLater,
        Behaviour::LeavesScreen,
        Behaviour::Hovers,
        Behaviour::LandsOnPad,
        Behaviour::LandsOffPad,
    ];

    /// A free fall from the start height takes about 1.4 s.
    pub const FALL_SECONDS: f64 = 3.0;

    fn of(trajectory: &LunarTrajectory, outcome: Outcome) -> Behaviour {
        match outcome {
            Outcome::Crashed if trajectory.features[6] < Self::FALL_SECONDS => Behaviour::Falls,
            Outcome::Crashed => Behaviour::CrashesLater,
            Outcome::OutOfBounds => Behaviour::LeavesScreen,
            Outcome::TimeLimit => Behaviour::Hovers,
            Outcome::Rested if trajectory.landed_on_pad => Behaviour::LandsOnPad,
            Outcome::Rested => Behaviour::LandsOffPad,
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Behaviour::Falls => "falls",
            Behaviour::CrashesLater => "crashes later",
            Behaviour::LeavesScreen => "leaves the screen",
            Behaviour::Hovers => "hovers",
            Behaviour::LandsOnPad => "lands on the pad",
            Behaviour::LandsOffPad => "lands off the pad",
        }
    }
}

/// A policy as a viewer sees it, over its rollouts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Signature {
    /// Share of rollouts with each behaviour, in [`Behaviour::ALL`] order.
    pub shares: [f64; 6],
    /// Mean over rollouts of the mean absolute angle, `total_angle / completion_time` (rad).
    pub tilt: f64,
    /// Mean final distance to the pad's landing point (m).
    pub distance: f64,
    /// Mean path length (m).
    pub path: f64,
    /// Mean episode duration (s).
    pub duration: f64,
}

impl Signature {
    /// How far apart two policies must be, in at least one respect, to look different:
    /// a quarter of the episodes ending differently (total variation 0.5 would be half), a
    /// lean of 43°, 3 m of final position, 30 m of path (a steady hover flies 7–15 m, a
    /// wobbling drift 30–60 m) or 6 s of duration. Chosen by eye on 70 reward draws.
    const SHARES_TV: f64 = 0.5;
    const TILT_RAD: f64 = 0.75;
    const DISTANCE_M: f64 = 3.0;
    const PATH_M: f64 = 30.0;
    const DURATION_S: f64 = 6.0;

    fn of(rollouts: &[(LunarTrajectory, Outcome)]) -> Signature {
        let n = rollouts.len().max(1) as f64;
        let mut sig = Signature {
            shares: [0.0; 6],
            tilt: 0.0,
            distance: 0.0,
            path: 0.0,
            duration: 0.0,
        };
        for (t, outcome) in rollouts {
            // The enum's order is `ALL`'s, so its discriminant is the index.
            sig.shares[Behaviour::of(t, *outcome) as usize] += 1.0 / n;
            let f = &t.features;
            sig.tilt += f[1] / f[6].max(1.0 / FPS) / n;
            sig.distance += f[2] / n;
            sig.path += f[4] / n;
            sig.duration += f[6] / n;
        }
        // Rounded like the rest of the manifest; the comparisons use the rounded values.
        sig.shares = sig.shares.map(|v| round_to(v, 4));
        for v in [
            &mut sig.tilt,
            &mut sig.distance,
            &mut sig.path,
            &mut sig.duration,
        ] {
            *v = round_to(*v, 4);
        }
        sig
    }

    /// The most common behaviour (the first of equals).
    pub fn dominant(&self) -> Behaviour {
        let mut best = 0;
        for k in 1..self.shares.len() {
            if self.shares[k] > self.shares[best] {
                best = k;
            }
        }
        Behaviour::ALL[best]
    }

    /// Whether a viewer would hardly tell the two policies apart: close in every respect.
    pub fn looks_like(&self, other: &Signature) -> bool {
        let tv: f64 = self
            .shares
            .iter()
            .zip(&other.shares)
            .map(|(a, b)| (a - b).abs())
            .sum::<f64>()
            / 2.0;
        tv < Self::SHARES_TV
            && (self.tilt - other.tilt).abs() < Self::TILT_RAD
            && (self.distance - other.distance).abs() < Self::DISTANCE_M
            && (self.path - other.path).abs() < Self::PATH_M
            && (self.duration - other.duration).abs() < Self::DURATION_S
    }
}

/// At most this many policies of a set share one dominant behaviour (the description calls
/// the next one "the fourth").
const MAX_POLICIES_PER_BEHAVIOUR: usize = 3;

/// Every second entry (frames at 25 Hz), starting with the reset state.
fn every_second<T: Copy>(v: &[T]) -> Vec<T> {
    v.iter().step_by(2).copied().collect()
}

fn motion_of(rec: &EpisodeRecord) -> LunarMotion {
    let t = &rec.terrain;
    let floats = |v: &[f64]| {
        every_second(v)
            .into_iter()
            .map(|v| round_to(v, 4))
            .collect::<Vec<_>>()
    };
    LunarMotion {
        rate_hz: MOTION_RATE_HZ,
        terrain_x: t.chunk_x.iter().copied().map(|v| round_to(v, 4)).collect(),
        terrain_y: t.smooth_y.iter().copied().map(|v| round_to(v, 4)).collect(),
        helipad: [
            round_to(t.helipad_x1, 4),
            round_to(t.helipad_x2, 4),
            round_to(t.helipad_y, 4),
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

/// The stream of reward weights `w ~ N(0, I_8)` of a set, each rounded to 6 decimals (so the
/// weights stored in JSON are exactly the ones searched with).
fn reward_draws(seed: u64) -> impl Iterator<Item = Phi> {
    let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, REWARD_STREAM, 0));
    std::iter::repeat_with(move || {
        let mut w = [0.0; N_FEATURES];
        for v in w.iter_mut() {
            *v = round_to(StandardNormal.sample(&mut rng), 6);
        }
        w
    })
}

/// Episode seed of rollout `r` of policy `p`.
pub fn episode_seed(seed: u64, rollouts_per_policy: usize, p: usize, r: usize) -> u64 {
    derive_seed(seed, ROLLOUT_STREAM, (p * rollouts_per_policy + r) as u64)
}

/// One accepted policy of a set.
struct Policy {
    draw: usize,
    weights: Phi,
    search: SearchResult,
    signature: Signature,
    rollouts: Vec<(LunarTrajectory, Outcome)>,
}

/// A set of any size (tests use small ones).
pub fn generate_with(seed: u64, config: &GenerateConfig) -> LunarSet {
    let n = config.rollouts_per_policy;
    let mut policies: Vec<Policy> = Vec::with_capacity(config.policies);
    let mut rejected = Vec::new();
    for (draw, weights) in reward_draws(seed).enumerate() {
        if policies.len() == config.policies {
            break;
        }
        let p = policies.len();
        let search_seed = derive_seed(seed, CEM_SEED_STREAM, draw as u64);
        let found = search(&weights, &config.cem, search_seed);
        let rollouts: Vec<(LunarTrajectory, Outcome)> = (0..n)
            .into_par_iter()
            .map(|r| {
                let (mut tr, outcome) =
                    rollout_with_outcome(&found.params, episode_seed(seed, n, p, r));
                tr.id = format!("p{p}_r{r:03}");
                tr.policy = p;
                (tr, outcome)
            })
            .collect();
        let signature = Signature::of(&rollouts);
        let twin = policies
            .iter()
            .position(|q| q.signature.looks_like(&signature));
        let same_behaviour = policies
            .iter()
            .filter(|q| q.signature.dominant() == signature.dominant())
            .count();
        let reason = match twin {
            Some(q) => Some(format!("looks like p{q}")),
            None if same_behaviour >= MAX_POLICIES_PER_BEHAVIOUR => Some(format!(
                "would be policy {} that mostly {}",
                same_behaviour + 1,
                signature.dominant().label()
            )),
            None => None,
        };
        match reason {
            Some(reason) if draw + 1 < config.max_reward_draws => rejected.push(json!({
                "draw": draw,
                "reward_weights": weights,
                "reason": reason,
                "signature": signature,
            })),
            _ => policies.push(Policy {
                draw,
                weights,
                search: found,
                signature,
                rollouts,
            }),
        }
    }
    let draws = policies.last().map_or(0, |p| p.draw + 1);

    let mut description = format!(
        "LunarLander trajectories (paper App. G.1): {} random linear rewards w ~ N(0, I_8) over \
         the features scaled by {:?}, one policy per reward found by the cross-entropy method \
         over Gymnasium's heuristic constants and a target x, {} rollouts each; seed {seed}. \
         {} reward draws, {} rejected because their policy looked like an earlier one or would \
         have been the fourth to share its main behaviour.\n\
         Per policy: behaviour shares, then mean features ({}).\n",
        config.policies,
        FEATURE_SCALES,
        n,
        draws,
        rejected.len(),
        FEATURE_NAMES.join(", ")
    );
    for (p, policy) in policies.iter().enumerate() {
        let count = policy.rollouts.len().max(1) as f64;
        let mut mean = [0.0; N_FEATURES];
        for (t, _) in &policy.rollouts {
            for (m, f) in mean.iter_mut().zip(&t.features) {
                *m += f / count;
            }
        }
        let shares: Vec<String> = Behaviour::ALL
            .iter()
            .zip(&policy.signature.shares)
            .map(|(b, s)| format!("{} {:.0}%", b.label(), 100.0 * s))
            .collect();
        let mean_text: Vec<String> = mean.iter().map(|m| format!("{m:.3}")).collect();
        description.push_str(&format!(
            "p{p}: mostly {}; {}; mean features [{}]\n",
            policy.signature.dominant().label(),
            shares.join(", "),
            mean_text.join(", ")
        ));
    }

    let parameters = json!({
        "seed": seed,
        "policies": config.policies,
        "rollouts_per_policy": n,
        "cem": config.cem,
        "max_reward_draws": config.max_reward_draws,
        "feature_scales": FEATURE_SCALES,
        "reward_weights": policies.iter().map(|p| p.weights).collect::<Vec<_>>(),
        "reward_draw_of_policy": policies.iter().map(|p| p.draw).collect::<Vec<_>>(),
        "rejected_draws": rejected,
        "signatures": policies.iter().map(|p| &p.signature).collect::<Vec<_>>(),
        "search_space": format!(
            "c_k = gymnasium_k * exp(u_k) for k < 9, c9 = {TARGET_RANGE} tanh(u_9); CEM over u"
        ),
        "heuristic_constant_order": "c0 angle_targ·(s0 − c9), c1 angle_targ·s2, c2 angle clip, \
            c3 hover_targ·|s0 − c9|, c4 angle gain, c5 angular-velocity damping, c6 hover gain, \
            c7 vertical-velocity damping, c8 action threshold, c9 target x",
        "policy_constants": policies.iter().map(|p| p.search.params.c).collect::<Vec<_>>(),
        "cem_best_per_iteration": policies
            .iter()
            .map(|p| p.search.best_per_iteration.clone())
            .collect::<Vec<_>>(),
        "motion_rate_hz": MOTION_RATE_HZ,
    });

    LunarSet {
        feature_names: FEATURE_NAMES.iter().map(|s| s.to_string()).collect(),
        description,
        parameters,
        trajectories: policies
            .into_iter()
            .flat_map(|p| p.rollouts.into_iter().map(|(t, _)| t))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::lunar_lander::heuristic::N_CONSTANTS;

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
            max_reward_draws: 6,
        };
        let set = generate_with(5, &config);
        assert_eq!(set.trajectories.len(), 6);
        assert_eq!(set.trajectories[4].id, "p1_r001");
        assert_eq!(set.description.lines().count(), 2 + 2);
        let constants = &set.parameters["policy_constants"][1];
        let mut c = [0.0; N_CONSTANTS];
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

    fn signature(shares: [f64; 6], tilt: f64, path: f64) -> Signature {
        Signature {
            shares,
            tilt,
            distance: 2.5,
            path,
            duration: 10.0,
        }
    }

    #[test]
    fn look_alike_rule() {
        let falls = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let straight = signature(falls, 0.0, 10.0);
        assert!(straight.looks_like(&signature(falls, 0.4, 12.0)));
        // Falling upside down is a different sight.
        assert!(!straight.looks_like(&signature(falls, 1.6, 10.0)));
        // As is a quarter of the episodes ending another way (total variation 0.5).
        let mixed = [0.5, 0.0, 0.0, 0.5, 0.0, 0.0];
        assert!(!straight.looks_like(&signature(mixed, 0.0, 10.0)));
        assert!(straight.looks_like(&signature([0.6, 0.0, 0.0, 0.4, 0.0, 0.0], 0.0, 10.0)));
        assert_eq!(signature(mixed, 0.0, 10.0).dominant(), Behaviour::Falls);
        let hovers = signature([0.0, 0.0, 0.1, 0.9, 0.0, 0.0], 0.0, 10.0);
        assert_eq!(hovers.dominant(), Behaviour::Hovers);
        assert!(!hovers.looks_like(&signature(hovers.shares, 0.0, 45.0)));
    }
}
