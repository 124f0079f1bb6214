//! `--modes auto`: the number of modes learned from the answers by an over-sized mixture under
//! a sparse Dirichlet prior. Seeded: each check is one fixed draw; the rates over many runs are
//! measured by `mixrank simulate --modes auto` (README).

use std::sync::Arc;

use assert_cmd::Command;
use mixrank::engine::{Engine, EngineConfig};
use mixrank::fit::{
    modes_posterior, random_truth, simulated_annotators, AutoModesConfig, PoolModel,
};
use mixrank::inference::most_probable_modes;
use mixrank::model::{Answer, Features, LikelihoodScratch, LnLikelihood, Params, Prior};
use mixrank::query::Method;
use mixrank::rng;
use rand::Rng;
use rand_distr::StandardNormal;

fn gaussian_features(n: usize, d: usize, seed: u64) -> Features {
    let mut r = rng::seeded(seed);
    let data = (0..n * d)
        .map(|_| r.sample::<f64, _>(StandardNormal))
        .collect();
    Features::new(n, d, data)
}

/// A learner with `--modes auto` after `answers` random queries answered by `truth`, and the
/// posterior over the number of modes in use.
fn learn(features: Arc<Features>, truth: &Params, answers: usize, seed: u64) -> (Engine, Vec<f64>) {
    let mut engine = Engine::new(features.clone(), EngineConfig::auto_modes(5)).unwrap();
    let mut r = rng::seeded(seed);
    for _ in 0..answers {
        let selection = engine.next_query(Method::Random, &mut r).unwrap();
        let (_, ranking) = truth.sample_answer(&features, &selection.query, &mut r);
        engine
            .add_answer(Answer::strict(selection.query, ranking))
            .unwrap();
    }
    engine.update_posterior(&mut r);
    let posterior = engine
        .modes_posterior()
        .expect("auto modes report a posterior");
    (engine, posterior)
}

#[test]
fn one_mode_is_found_and_the_estimate_has_one() {
    let features = Arc::new(gaussian_features(200, 4, 1));
    let truth = Params {
        alpha: vec![1.0],
        omega: vec![2.0, -1.5, 1.0, 0.5],
        d: 4,
    };
    let (engine, posterior) = learn(features, &truth, 30, 2);
    assert_eq!(posterior.len(), 5);
    assert!((posterior.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    assert_eq!(most_probable_modes(&posterior), 1, "{posterior:?}");
    let (map, _) = engine.map().unwrap();
    assert_eq!(map.modes(), 1);
    let (m, p) = engine.modes_in_use().unwrap();
    assert_eq!((m, p), (1, posterior[0]));
}

#[test]
fn two_distinct_modes_are_found() {
    let features = Arc::new(gaussian_features(200, 4, 3));
    let truth = Params {
        alpha: vec![0.5, 0.5],
        omega: vec![3.0, 0.0, 0.0, 1.0, -3.0, 0.0, 0.0, 1.0],
        d: 4,
    };
    let (engine, posterior) = learn(features, &truth, 30, 4);
    assert_eq!(most_probable_modes(&posterior), 2, "{posterior:?}");
    let (map, _) = engine.map().unwrap();
    assert_eq!(map.modes(), 2);
    // The estimate's modes point the truth's ways (either order).
    let agree = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>() > 0.0;
    assert!(
        agree(map.omega(0), truth.omega(0)) != agree(map.omega(0), truth.omega(1)),
        "{map:?}"
    );
}

#[test]
fn a_fixed_learner_reports_no_modes_posterior() {
    let features = Arc::new(gaussian_features(50, 3, 5));
    let mut engine = Engine::new(features, EngineConfig::default()).unwrap();
    assert_eq!(engine.modes_posterior(), None);
    let mut r = rng::seeded(1);
    let q = engine.next_query(Method::Random, &mut r).unwrap().query;
    engine.add_answer(Answer::strict(q.clone(), q)).unwrap();
    engine.update_posterior(&mut r);
    assert_eq!(engine.modes_posterior(), None);
    assert_eq!(engine.modes_in_use(), None);
}

#[test]
fn auto_modes_are_validated_and_warned_about_honestly() {
    let one = EngineConfig {
        modes: 1,
        ..EngineConfig::auto_modes(5)
    };
    assert!(one.validate(100).is_err());
    let warnings = EngineConfig::auto_modes(5).validate(100).unwrap();
    assert_eq!(warnings.len(), 1);
    assert!(warnings[0].contains("up to 5 modes"), "{}", warnings[0]);
    assert!(warnings[0].contains("= 2"), "{}", warnings[0]);
    // K = 8 identifies up to 6: no warning for M_max = 5.
    let wide = EngineConfig {
        query_size: 8,
        ..EngineConfig::auto_modes(5)
    };
    assert!(wide.validate(100).unwrap().is_empty());
}

#[test]
fn per_answer_likelihoods_sum_to_the_one_mode_likelihood() {
    let features = gaussian_features(40, 3, 7);
    let mut r = rng::seeded(8);
    let answers: Vec<Answer> = (0..12)
        .map(|a| {
            let query: Vec<usize> = (0..5).map(|i| (a * 3 + i * 7) % 40).collect();
            let mut ranking = query.clone();
            ranking.reverse();
            ranking.truncate(if a % 3 == 0 { 2 } else { 5 });
            let ties = if a % 4 == 1 { vec![1] } else { Vec::new() };
            Answer {
                query,
                ranking,
                ties,
            }
        })
        .collect();
    let likelihood = LnLikelihood::new(&features, &answers);
    for scale in [0.5, 5.0, 400.0] {
        let omega: Vec<f64> = (0..3)
            .map(|_| scale * r.sample::<f64, _>(StandardNormal))
            .collect();
        let mut per_answer = vec![0.0; answers.len()];
        likelihood.ln_answers_one_mode(&omega, &mut LikelihoodScratch::default(), &mut per_answer);
        let one = Params {
            alpha: vec![1.0],
            omega: omega.clone(),
            d: 3,
        };
        let total = likelihood.ln_likelihood(&one);
        let sum: f64 = per_answer.iter().sum();
        assert!(
            (sum - total).abs() < 1e-9 * total.abs().max(1.0),
            "{sum} vs {total}"
        );
        for (a, answer) in answers.iter().enumerate() {
            let alone =
                LnLikelihood::new(&features, std::slice::from_ref(answer)).ln_likelihood(&one);
            assert!((per_answer[a] - alone).abs() < 1e-9 * alone.abs().max(1.0));
        }
    }
}

#[test]
fn pooled_annotators_from_two_modes_use_two() {
    let set = mixrank::dataset::load("lunar_lander").unwrap();
    let features = set.features(&set.standardizer());
    let mut r = rng::seeded(11);
    let truth = random_truth(2, features.d(), &mut r);
    let (annotators, _) = simulated_annotators(&features, &truth, 12, 15, 6, &mut r);
    let config = AutoModesConfig::default();
    let posterior = modes_posterior(
        &features,
        &annotators,
        PoolModel::PerAnnotator,
        &Prior::default(),
        &config,
        0,
    )
    .unwrap();
    assert_eq!(most_probable_modes(&posterior), 2, "{posterior:?}");
    // One annotator alone cannot show two modes.
    let alone = modes_posterior(
        &features,
        &annotators[..1],
        PoolModel::PerAnnotator,
        &Prior::default(),
        &config,
        0,
    )
    .unwrap();
    assert_eq!(most_probable_modes(&alone), 1, "{alone:?}");
}

fn mixrank() -> Command {
    Command::cargo_bin("mixrank").expect("the binary is built")
}

#[test]
fn simulate_reports_the_modes_posterior_of_auto_learners_only() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sim.json");
    let run = mixrank()
        .args([
            "simulate",
            "--dataset",
            "synthetic",
            "--methods",
            "random",
            "--modes",
            "auto,2",
            "--runs",
            "2",
            "--queries",
            "3",
            "--seed",
            "5",
            "--threads",
            "1",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8(run.get_output().stdout.clone()).unwrap();
    assert!(
        stdout.contains("random-auto modes in use after query 3"),
        "{stdout}"
    );
    assert!(stdout.contains("learner M = auto (up to 5)/2"), "{stdout}");
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let auto = &json["methods"]["random-auto"]["modes_posterior"];
    let runs = auto.as_array().unwrap();
    assert_eq!(runs.len(), 2);
    for run in runs {
        let queries = run.as_array().unwrap();
        assert_eq!(queries.len(), 3);
        for q in queries {
            let p: Vec<f64> = serde_json::from_value(q.clone()).unwrap();
            assert_eq!(p.len(), 5);
            assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        }
    }
    assert!(json["methods"]["random-m2"]
        .get("modes_posterior")
        .is_none());
    // Which true mode gave each answer, for every learner; the table's grouping of the runs by
    // the answers of the rarest true mode (of 2, the default) follows from it.
    let true_modes = json["config"]["true_modes"].as_u64().unwrap() as usize;
    assert_eq!(true_modes, 2);
    let mut groups = [0usize; 3];
    for method in ["random-auto", "random-m2"] {
        let modes: Vec<Vec<usize>> =
            serde_json::from_value(json["methods"][method]["answer_modes"].clone()).unwrap();
        assert_eq!(modes.len(), 2, "{method}");
        for run in &modes {
            assert_eq!(run.len(), 3);
            assert!(run.iter().all(|&m| m < true_modes), "{run:?}");
            if method == "random-auto" {
                let rarest = (0..true_modes)
                    .map(|m| run.iter().filter(|&&a| a == m).count())
                    .min()
                    .unwrap();
                groups[[0, 1, 1, 2][rarest.min(3)]] += 1;
            }
        }
    }
    let runs_of = |label: &str| -> usize {
        let after =
            &stdout[stdout.find(label).unwrap_or_else(|| panic!("{stdout}")) + label.len()..];
        let fraction = after.trim_start().split([',', ')']).next().unwrap();
        fraction.split('/').nth(1).unwrap().trim().parse().unwrap()
    };
    assert_eq!(
        [
            runs_of("rarest true mode: none"),
            runs_of("one or two"),
            runs_of("three or more")
        ],
        groups,
        "{stdout}"
    );
}

#[test]
fn bad_modes_flags_are_named() {
    for (args, says) in [
        (vec!["--modes", "0"], "must be at least 1"),
        (vec!["--modes", "many"], "not a whole number"),
        (
            vec!["--modes", "auto", "--max-modes", "1"],
            "must be 2 to 9",
        ),
        (vec!["--modes", "2,2"], "names a value twice"),
        (
            vec!["--modes", "auto", "--modes-concentration", "0"],
            "must be a positive, finite number",
        ),
        (
            vec!["--modes", "auto", "--modes-concentration", "x"],
            "is not a number",
        ),
        (
            vec!["--modes", "auto", "--modes-threshold", "0.5"],
            "strictly between 0 and 0.5",
        ),
    ] {
        let run = mixrank()
            .args([
                "simulate",
                "--dataset",
                "synthetic",
                "--runs",
                "1",
                "--queries",
                "1",
            ])
            .args(&args)
            .assert()
            .failure();
        let stderr = String::from_utf8(run.get_output().stderr.clone()).unwrap();
        assert!(stderr.contains(says), "{args:?}: {stderr}");
    }
}

/// `--modes-concentration` and `--modes-threshold` reach the learner: they are stored with the
/// run, named in its table, and change what it learns.
#[test]
fn the_sparse_prior_settings_reach_the_learner() {
    let dir = tempfile::tempdir().unwrap();
    let run = |extra: &[&str], name: &str| {
        let out = dir.path().join(name);
        let done = mixrank()
            .args([
                "simulate",
                "--dataset",
                "synthetic",
                "--methods",
                "random",
                "--modes",
                "auto",
                "--runs",
                "2",
                "--queries",
                "4",
                "--seed",
                "3",
                "--out",
            ])
            .arg(&out)
            .args(extra)
            .assert()
            .success();
        let stdout = String::from_utf8(done.get_output().stdout.clone()).unwrap();
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
        (stdout, json)
    };
    let (plain_out, plain) = run(&[], "plain.json");
    let (set_out, set) = run(
        &["--modes-concentration", "0.5", "--modes-threshold", "0.2"],
        "set.json",
    );
    assert!(
        plain_out.contains("learner M = auto (up to 5) "),
        "{plain_out}"
    );
    assert!(
        set_out.contains("learner M = auto (up to 5, e0 = 0.5, threshold 0.2)"),
        "{set_out}"
    );
    let sparse = &set["config"]["arms"][0]["engine"]["auto_modes"];
    assert_eq!(sparse["concentration"], 0.5);
    assert_eq!(sparse["threshold"], 0.2);
    assert_eq!(
        plain["config"]["arms"][0]["engine"]["auto_modes"]["concentration"],
        0.05
    );
    assert_ne!(
        plain["methods"]["random"]["modes_posterior"],
        set["methods"]["random"]["modes_posterior"]
    );
}

/// `--sampler allocations` with a fixed M: every sample keeps M components on the simplex, and
/// a single clear mode is found (the heavier component points its way).
#[test]
fn the_allocation_sampler_serves_a_fixed_number_of_modes_too() {
    let features = Arc::new(gaussian_features(200, 4, 9));
    let truth = Params {
        alpha: vec![1.0],
        omega: vec![2.0, -1.5, 1.0, 0.5],
        d: 4,
    };
    let mut config = EngineConfig::default();
    config.mh.sampler = mixrank::inference::Sampler::Allocations;
    let mut engine = Engine::new(features.clone(), config).unwrap();
    let mut r = rng::seeded(10);
    for _ in 0..25 {
        let q = engine.next_query(Method::Random, &mut r).unwrap().query;
        let (_, ranking) = truth.sample_answer(&features, &q, &mut r);
        engine.add_answer(Answer::strict(q, ranking)).unwrap();
    }
    let posterior = engine.update_posterior(&mut r).clone();
    // The library's sampler entry point runs the same sweeps for this setting.
    let direct = mixrank::inference::sample_posterior(
        engine.likelihood(),
        &engine.config().prior,
        2,
        4,
        &engine.config().mh,
        None,
        &mut rng::seeded(3),
    );
    let via_engine = engine.clone().update_posterior(&mut rng::seeded(3)).clone();
    assert_eq!(direct, via_engine);
    // Its sweeps keep no trace, so there are no chain diagnostics to give.
    let refused = mixrank::diagnose::diagnose(
        &engine,
        &["a".into(), "b".into(), "c".into(), "d".into()],
        &mixrank::diagnose::DiagnoseConfig::default(),
        &mut r,
    )
    .unwrap_err();
    assert!(
        refused.to_string().contains("not --sampler allocations"),
        "{refused}"
    );
    assert_eq!(posterior.samples.len(), 100);
    for (s, l) in posterior.samples.iter().zip(&posterior.ln_posterior) {
        assert_eq!(s.modes(), 2);
        assert!((s.alpha.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        assert!(l.is_finite());
    }
    assert!(posterior.acceptance > 0.0 && posterior.acceptance < 1.0);
    assert_eq!(engine.modes_posterior(), None);
    let (map, _) = engine.map().unwrap();
    let w = map.omega(0);
    let cos = w.iter().zip(&truth.omega).map(|(a, b)| a * b).sum::<f64>()
        / (w.iter().map(|a| a * a).sum::<f64>().sqrt()
            * truth.omega.iter().map(|b| b * b).sum::<f64>().sqrt());
    assert!(cos > 0.9, "cosine {cos}: {map:?}");
}
