//! `reach`: a small bundled set in the generic motion format, the example of what a user's own
//! data looks like once imported. A gripper reaches from its home pose for one of two cups on
//! a table, fast or slow, high or low, steady or shaky, and stops on the cup or short of it.
//! Its features come from motion through a feature spec ([`spec`], shipped as
//! `features.toml`), exactly as they would for imported data. Two instructions ("the left
//! cup", "the right cup") make the preferences bimodal.

use std::collections::BTreeMap;

use rand::Rng;
use serde_json::{json, Map};

use super::feature_spec::{Dim, FeatureDef, FeatureSpec, Reducer};
use super::generic::{GenericMotion, Goal, PoseTrack, Scene, SceneBox, Series};
use super::{Dataset, Instruction, Trajectory};
use crate::num::round_to;

/// Trajectories in the set.
pub const COUNT: usize = 24;
/// Frames per second.
pub const RATE_HZ: f64 = 20.0;
/// Where the gripper starts.
pub const HOME: [f64; 3] = [0.15, 0.0, 0.35];
/// The cups' rims: left, right.
pub const CUPS: [(&str, [f64; 3]); 2] = [
    ("left cup", [0.55, 0.25, 0.12]),
    ("right cup", [0.55, -0.25, 0.12]),
];

/// The static scene: the table and the two cups (boxes), their rims as goals.
pub fn scene() -> Scene {
    let mut boxes = vec![SceneBox {
        name: "table".into(),
        center: [0.45, 0.0, -0.02],
        half_size: [0.4, 0.5, 0.02],
    }];
    let mut goals = Vec::new();
    for (name, rim) in CUPS {
        boxes.push(SceneBox {
            name: name.into(),
            center: [rim[0], rim[1], rim[2] / 2.0],
            half_size: [0.04, 0.04, rim[2] / 2.0],
        });
        goals.push(Goal {
            name: format!("{name} rim"),
            position: rim.to_vec(),
        });
    }
    Scene {
        boxes,
        points: Vec::new(),
        goals,
    }
}

fn def(name: &str, reducer: Reducer, of: &str) -> FeatureDef {
    FeatureDef::new(name, reducer, (!of.is_empty()).then_some(of))
}

/// The set's feature spec: how close it came to each cup, where it stopped, how long, how far,
/// how high, how fast and how smoothly.
pub fn spec() -> FeatureSpec {
    let at = |name: &str, reducer, cup: usize| FeatureDef {
        point: Some(CUPS[cup].1.to_vec()),
        ..def(name, reducer, "end_effector")
    };
    let features = vec![
        at("closest_left", Reducer::MinDistance, 0),
        at("closest_right", Reducer::MinDistance, 1),
        at("final_left", Reducer::FinalDistance, 0),
        at("final_right", Reducer::FinalDistance, 1),
        def("duration", Reducer::Duration, ""),
        def("path_length", Reducer::PathLength, "end_effector"),
        FeatureDef {
            dim: Some(Dim::Name("z".into())),
            ..def("height", Reducer::Max, "end_effector")
        },
        def("max_speed", Reducer::MaxSpeed, "end_effector"),
        def("jerk", Reducer::MeanSquaredJerk, "end_effector"),
    ];
    FeatureSpec {
        extra_columns: None,
        headline: vec!["final_left".into(), "final_right".into()],
        features,
    }
}

/// One reach: its parameters and motion.
struct Reach {
    cup: usize,
    duration: f64,
    arc: f64,
    shake: f64,
    short_by: f64,
}

fn smoothstep(s: f64) -> f64 {
    // Minimum-jerk profile: 0 → 1 with zero velocity and acceleration at both ends.
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

impl Reach {
    fn motion(&self, phase: f64) -> GenericMotion {
        let rim = CUPS[self.cup].1;
        // Stops `short_by` metres before the rim, along the approach from home.
        let dir: Vec<f64> = (0..3).map(|i| rim[i] - HOME[i]).collect();
        let len = dir.iter().map(|x| x * x).sum::<f64>().sqrt();
        let end: Vec<f64> = (0..3)
            .map(|i| rim[i] - dir[i] / len * self.short_by + if i == 2 { 0.02 } else { 0.0 })
            .collect();
        let frames = (self.duration * RATE_HZ).round() as usize + 1;
        let mut m = GenericMotion::default();
        let mut track = Vec::with_capacity(frames);
        let mut position = Vec::with_capacity(frames);
        let mut rotation = Vec::with_capacity(frames);
        let mut gripper = Vec::with_capacity(frames);
        for k in 0..frames {
            let t = k as f64 / RATE_HZ;
            let s = smoothstep(t / self.duration);
            let shake = self.shake * (1.0 - s) * s * 4.0;
            let mut p: Vec<f64> = (0..3).map(|i| HOME[i] + s * (end[i] - HOME[i])).collect();
            p[2] += self.arc * 4.0 * s * (1.0 - s);
            p[1] += shake * (23.0 * t + phase).sin();
            p[2] += shake * (17.0 * t + 2.0 * phase).cos();
            // The gripper turns to point down as it arrives, and closes in the last fifth.
            let pitch = std::f64::consts::FRAC_PI_2 * s;
            rotation
                .push([0.0, (pitch / 2.0).sin(), 0.0, (pitch / 2.0).cos()].map(|x| round_to(x, 5)));
            gripper.push(round_to(((s - 0.8) / 0.2).clamp(0.0, 1.0), 4));
            let p: Vec<f64> = p.into_iter().map(|x| round_to(x, 5)).collect();
            position.push([p[0], p[1], p[2]]);
            track.push(p);
            m.t.push(round_to(t, 4));
        }
        let speed: Vec<Vec<f64>> = (0..frames)
            .map(|k| {
                let (a, b) = (k.saturating_sub(1), (k + 1).min(frames - 1));
                let dt = (b - a) as f64 / RATE_HZ;
                (0..3)
                    .map(|i| round_to((track[b][i] - track[a][i]) / dt, 4))
                    .collect()
            })
            .collect();
        m.tracks.insert("end_effector".into(), track);
        m.poses
            .insert("gripper".into(), PoseTrack { position, rotation });
        m.series
            .insert("gripper_closed".into(), Series::Scalar(gripper));
        m.series.insert("velocity".into(), Series::Vector(speed));
        m
    }
}

/// Generates the set (features from [`spec`]) and its motion.
pub fn generate(
    seed: u64,
) -> (
    Dataset,
    BTreeMap<String, Vec<String>>,
    Scene,
    BTreeMap<String, GenericMotion>,
) {
    let mut rng = crate::rng::seeded(seed);
    let spec = spec();
    let names = BTreeMap::from([(
        "velocity".to_string(),
        vec!["vx".to_string(), "vy".to_string(), "vz".to_string()],
    )]);
    let mut trajectories = Vec::with_capacity(COUNT);
    let mut motions = BTreeMap::new();
    for i in 0..COUNT {
        let reach = Reach {
            cup: i % 2,
            duration: (rng.gen_range(1.5..5.0) * RATE_HZ).round() / RATE_HZ,
            arc: round_to(rng.gen_range(0.0..0.3), 3),
            shake: round_to(
                if rng.gen_bool(0.4) {
                    rng.gen_range(0.01..0.04)
                } else {
                    0.0
                },
                3,
            ),
            short_by: round_to(
                if rng.gen_bool(0.5) {
                    0.0
                } else {
                    rng.gen_range(0.03..0.2)
                },
                3,
            ),
        };
        let motion = reach.motion(rng.gen_range(0.0..std::f64::consts::TAU));
        let id = format!("r{i:02}");
        // Exactly what its spec computes, so `mixrank features` on the set changes nothing.
        let features = spec
            .row(&id, &motion, &names, None)
            .expect("the reach spec reads only what the generator writes");
        let mut metadata = Map::new();
        metadata.insert("cup".into(), json!(CUPS[reach.cup].0));
        metadata.insert("duration_s".into(), json!(reach.duration));
        metadata.insert("arc_m".into(), json!(reach.arc));
        metadata.insert("shake_m".into(), json!(reach.shake));
        metadata.insert("short_by_m".into(), json!(reach.short_by));
        trajectories.push(Trajectory {
            id: id.clone(),
            features,
            metadata,
        });
        motions.insert(id, motion);
    }
    let dataset = Dataset {
        name: "reach".into(),
        description: format!(
            "A gripper reaching for one of two cups ({COUNT} trajectories at {RATE_HZ} Hz): the \
             example of the generic motion format, features from motion by features.toml."
        ),
        feature_names: spec.names(None),
        trajectories,
        instructions: vec![
            Instruction {
                text: "Put the gripper into the left cup".into(),
                probability: 0.5,
            },
            Instruction {
                text: "Put the gripper into the right cup".into(),
                probability: 0.5,
            },
        ],
        generator: Some(json!({"generator": "reach", "seed": seed, "rate_hz": RATE_HZ})),
        motion_path: None,
        source: "generated".into(),
        ids: Default::default(),
    };
    (dataset, names, scene(), motions)
}
