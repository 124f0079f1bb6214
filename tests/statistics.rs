//! Long statistical checks, ignored by default. Run them with
//! `cargo test --release --test statistics -- --ignored` (about 2 minutes on 2 cores).

use std::sync::Arc;

use mixrank::dataset;
use mixrank::engine::EngineConfig;
use mixrank::experiment::{simulate, Arm, SimConfig};
use mixrank::query::Method;

/// The acceptance run: on the synthetic set, information gain beats random querying on
/// the AUC of log-likelihood with paired p < 0.05 (50 runs, 15 queries, M = 2 = true M, seed 1).
#[test]
#[ignore]
fn information_gain_beats_random_on_synthetic() {
    let set = dataset::load("synthetic").unwrap();
    let features = Arc::new(set.features(&set.standardizer()));
    let config = SimConfig {
        dataset: set.name.clone(),
        dataset_hash: set.content_hash(),
        arms: vec![
            Arm::method(Method::InfoGain, EngineConfig::with_modes(2)),
            Arm::method(Method::Random, EngineConfig::with_modes(2)),
        ],
        runs: 50,
        queries: 15,
        true_modes: 2,
        eval_queries: 20,
        seed: 1,
        query_size: 6,
        truth_prior: EngineConfig::default().prior,
        top_k: None,
        stop_below: None,
        tie_below: None,
    };
    let results = simulate(features, &config, &|| {}).unwrap();
    let cmp = &results.comparisons()[0];
    let ll = cmp.auc_ll.unwrap();
    assert!(ll.mean_difference > 0.0 && ll.p < 0.05, "{ll:?}");
    let mse = cmp.auc_mse.unwrap();
    assert!(mse.mean_difference < 0.0 && mse.p < 0.05, "{mse:?}");
}

/// The LunarLander port's fidelity: Gymnasium's heuristic over 1000 seeded episodes has mean
/// return 235 ± 10 and at least 85% of episodes ≥ 200 (Gymnasium here: 234.7 and 89.3%).
#[test]
#[ignore]
fn lunar_lander_heuristic_matches_gymnasium() {
    let check = mixrank::sim::lunar_lander::check(1000, 0);
    assert!((check.mean_return - 235.0).abs() <= 10.0, "{check:?}");
    assert!(check.success_rate >= 0.85, "{check:?}");
}
