//! The synthetic set of App. J.1: 1110 items in R³ — 10 from N(0, I), 100 with standard
//! deviation 0.1 and 1000 with standard deviation 0.01 (the companion code's values), seeded.

use rand_distr::{Distribution, Normal};
use serde_json::{json, Map};

use super::{Dataset, Trajectory};
use crate::num::round_to;

/// The seed of the built-in and shipped synthetic set.
pub const DEFAULT_SEED: u64 = 0;

/// Group sizes and standard deviations.
pub const GROUPS: [(usize, f64); 3] = [(10, 1.0), (100, 0.1), (1000, 0.01)];

/// Generates the set.
pub fn generate(seed: u64) -> Dataset {
    let mut rng = crate::rng::seeded(seed);
    let mut trajectories = Vec::new();
    for (group, &(count, std)) in GROUPS.iter().enumerate() {
        let normal = Normal::new(0.0, std).expect("positive standard deviation");
        for i in 0..count {
            let features: Vec<f64> = (0..3)
                .map(|_| round_to(normal.sample(&mut rng), 6))
                .collect();
            let mut metadata = Map::new();
            metadata.insert("group".into(), json!(group));
            trajectories.push(Trajectory {
                id: format!("g{group}_{i:04}"),
                features,
                metadata,
            });
        }
    }
    Dataset {
        name: "synthetic".into(),
        description:
            "Synthetic set of the paper's App. J.1: 1110 points in R^3 from N(0, I) (10), \
                      std 0.1 (100) and std 0.01 (1000)."
                .into(),
        feature_names: vec!["x1".into(), "x2".into(), "x3".into()],
        trajectories,
        instructions: Vec::new(),
        generator: Some(json!({"generator": "synthetic", "seed": seed, "groups": GROUPS})),
        motion_path: None,
        source: "built-in synthetic".into(),
        ids: Default::default(),
    }
}
