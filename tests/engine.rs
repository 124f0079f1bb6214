//! Properties and recovery of the engine: Plackett–Luce normalisation and shift invariance, the
//! range of the information estimate, annealing returning its best scored query, recovery of a
//! known expert, and seeded value stability.

use std::sync::Arc;

use mixrank::engine::{Engine, EngineConfig};
use mixrank::experiment::metrics::permutations;
use mixrank::inference::{sample_posterior, MhParams};
use mixrank::model::{ln_mixture, ln_plackett_luce, Answer, Features, LnLikelihood, Params, Prior};
use mixrank::query::{
    anneal, AnnealParams, AskedQueries, FirstQuery, Method, Objective, ObjectiveKind,
};
use mixrank::rng;
use proptest::prelude::*;
use rand::Rng;

fn gaussian_features(n: usize, d: usize, seed: u64) -> Features {
    let mut r = rng::seeded(seed);
    let data = (0..n * d)
        .map(|_| r.sample::<f64, _>(rand_distr::StandardNormal))
        .collect();
    Features::new(n, d, data)
}

/// `count` answers of `truth` to queries of `k` items drawn uniformly from the whole set.
fn expert_answers(
    features: &Features,
    truth: &Params,
    count: usize,
    k: usize,
    r: &mut rng::Rng,
) -> Vec<Answer> {
    (0..count)
        .map(|_| {
            let query: Vec<usize> = rand::seq::index::sample(r, features.n(), k).into_vec();
            let ranking = truth.sample_ranking(features, &query, r);
            Answer::strict(query, ranking)
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Σ over all K! orderings of P(x) is 1 for one component.
    #[test]
    fn plackett_luce_sums_to_one(rewards in prop::collection::vec(-20.0f64..20.0, 2..=5)) {
        let k = rewards.len();
        let total: f64 = permutations(k)
            .iter()
            .map(|perm| {
                let r: Vec<f64> = perm.iter().map(|&p| rewards[p]).collect();
                ln_plackett_luce(&r, k - 1).exp()
            })
            .sum();
        prop_assert!((total - 1.0).abs() < 1e-9, "sum {total}");
    }

    /// Σ over all K! orderings of the mixture probability is 1.
    #[test]
    fn mixture_sums_to_one(seed in 0u64..10_000, k in 2usize..=5, modes in 1usize..=3) {
        let features = gaussian_features(k, 3, seed);
        let params = Prior::default().sample(modes, 3, &mut rng::seeded(seed + 1));
        let query: Vec<usize> = (0..k).collect();
        let total: f64 = permutations(k)
            .into_iter()
            .map(|ranking| ln_mixture(&params, &features, &Answer { query: query.clone(), ranking, ties: Vec::new() }).exp())
            .sum();
        prop_assert!((total - 1.0).abs() < 1e-9, "sum {total}");
    }

    /// Adding a constant to all rewards of a component changes nothing.
    #[test]
    fn constant_shift_changes_nothing(
        rewards in prop::collection::vec(-30.0f64..30.0, 2..=7),
        shift in -500.0f64..500.0,
        factors in 1usize..=6,
    ) {
        let shifted: Vec<f64> = rewards.iter().map(|r| r + shift).collect();
        let a = ln_plackett_luce(&rewards, factors);
        let b = ln_plackett_luce(&shifted, factors);
        prop_assert!((a - b).abs() < 1e-9 * (1.0 + a.abs()), "{a} vs {b}");
    }

    /// The estimated information of a query lies in [0, ln K!] up to Monte-Carlo error.
    #[test]
    fn information_is_in_range(seed in 0u64..1000) {
        let features = gaussian_features(30, 4, seed);
        let mut r = rng::seeded(seed);
        let samples = (0..100).map(|_| Prior::default().sample(2, 4, &mut r)).collect();
        let posterior = mixrank::inference::Posterior { samples, ln_posterior: vec![0.0; 100], acceptance: 1.0 };
        let objective = Objective::new(&features, &posterior, ObjectiveKind::InfoGain);
        let query: Vec<usize> = rand::seq::index::sample(&mut r, 30, 6).into_vec();
        let info = objective.information(&query, &mut r);
        let upper = (720f64).ln();
        prop_assert!(info > -0.15 && info <= upper + 1e-9, "information {info}");
    }
}

/// Annealing returns the query with the lowest score among all it scored, under both noise modes.
#[test]
fn annealing_returns_its_best_scored_query() {
    let features = gaussian_features(200, 4, 3);
    let mut r = rng::seeded(5);
    let samples = (0..50)
        .map(|_| Prior::default().sample(2, 4, &mut r))
        .collect();
    let posterior = mixrank::inference::Posterior {
        samples,
        ln_posterior: vec![0.0; 50],
        acceptance: 1.0,
    };
    for crn in [true, false] {
        for kind in [ObjectiveKind::InfoGain, ObjectiveKind::Volume] {
            let objective = Objective::new(&features, &posterior, kind);
            let params = AnnealParams {
                common_random_numbers: crn,
                ..Default::default()
            };
            let result = anneal(
                &objective,
                200,
                6,
                &AskedQueries::default(),
                &params,
                true,
                &mut r,
            )
            .expect("annealing runs");
            assert_eq!(
                result.scored.len(),
                10 * 31,
                "10 chains × (start + 30 proposals)"
            );
            let best = result
                .scored
                .iter()
                .map(|s| s.1)
                .fold(f64::INFINITY, f64::min);
            assert_eq!(result.loss, best);
            assert!(result
                .scored
                .iter()
                .any(|s| s.0 == result.query && s.1 == best));
        }
    }
}

/// A query already asked is never proposed again.
#[test]
fn asked_queries_are_not_asked_again() {
    // 7 items, K = 6: only 7 distinct queries exist.
    let features = Arc::new(gaussian_features(7, 2, 1));
    let config = EngineConfig {
        modes: 1,
        mh: MhParams {
            chains: 20,
            steps: 20,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut engine = Engine::new(features.clone(), config).unwrap();
    let truth = Prior::default().sample(1, 2, &mut rng::seeded(2));
    let mut r = rng::seeded(3);
    let mut seen = std::collections::HashSet::new();
    for _ in 0..7 {
        let q = engine
            .next_query(Method::InfoGain, &mut r)
            .expect("a query is left");
        let mut key = q.query.clone();
        key.sort_unstable();
        assert!(seen.insert(key), "query asked twice");
        let ranking = truth.sample_ranking(&features, &q.query, &mut r);
        engine
            .add_answer(Answer {
                query: q.query,
                ranking,
                ties: Vec::new(),
            })
            .unwrap();
        engine.update_posterior(&mut r);
    }
    assert!(
        engine.next_query(Method::InfoGain, &mut r).is_err(),
        "all 7 queries asked"
    );
}

fn cosine(a: &[f64], b: &[f64]) -> f64 {
    let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    let na: f64 = a.iter().map(|x| x * x).sum::<f64>().sqrt();
    let nb: f64 = b.iter().map(|x| x * x).sum::<f64>().sqrt();
    dot / (na * nb)
}

/// A simulated unimodal expert with known ω is recovered (cosine > 0.9) after 40 IG queries.
#[test]
fn recovers_a_unimodal_expert() {
    let d = 4;
    let features = Arc::new(gaussian_features(300, d, 11));
    let truth = Params {
        alpha: vec![1.0],
        omega: vec![1.2, -0.8, 0.5, 0.3],
        d,
    };
    let config = EngineConfig {
        modes: 1,
        ..Default::default()
    };
    let mut engine = Engine::new(features.clone(), config).unwrap();
    let mut r = rng::seeded(12);
    for _ in 0..40 {
        let q = engine.next_query(Method::InfoGain, &mut r).unwrap();
        let ranking = truth.sample_ranking(&features, &q.query, &mut r);
        engine
            .add_answer(Answer {
                query: q.query,
                ranking,
                ties: Vec::new(),
            })
            .unwrap();
        engine.update_posterior(&mut r);
    }
    let (map, _) = engine.map().expect("a MAP estimate");
    let c = cosine(map.omega(0), truth.omega(0));
    assert!(c > 0.9, "cosine {c}, estimate {:?}", map.omega);
    // The posterior mean points the same way.
    let post = engine.posterior().unwrap();
    let mean: Vec<f64> = (0..d)
        .map(|f| post.samples.iter().map(|s| s.omega[f]).sum::<f64>() / post.samples.len() as f64)
        .collect();
    assert!(cosine(&mean, truth.omega(0)) > 0.9);
}

/// The multi-chain sampler finds the likelihood peak of a clear unimodal expert.
#[test]
fn sampler_finds_a_likelihood_peak() {
    let features = gaussian_features(100, 2, 21);
    let truth = Params {
        alpha: vec![1.0],
        omega: vec![2.0, 0.0],
        d: 2,
    };
    let mut r = rng::seeded(22);
    let answers = expert_answers(&features, &truth, 30, 6, &mut r);
    let lik = LnLikelihood::new(&features, &answers);
    let post = sample_posterior(
        &lik,
        &Prior::default(),
        1,
        2,
        &MhParams::default(),
        None,
        &mut r,
    );
    assert_eq!(post.samples.len(), 100);
    assert!(
        post.acceptance > 0.05 && post.acceptance < 0.9,
        "acceptance {}",
        post.acceptance
    );
    let mean_w0 = post.samples.iter().map(|s| s.omega[0]).sum::<f64>() / 100.0;
    assert!(mean_w0 > 1.0, "posterior mean of ω_0 = {mean_w0}");
}

/// A warm start runs each chain on from the previous posterior's sample of the same index: with
/// one short step each new sample lies next to its predecessor, while a cold start lies near a
/// fresh prior draw, far from it.
#[test]
fn warm_starts_run_on_from_the_previous_samples() {
    let features = gaussian_features(100, 3, 31);
    let truth = Params {
        alpha: vec![0.5, 0.5],
        omega: vec![2.0, 0.0, 0.0, 0.0, -2.0, 1.0],
        d: 3,
    };
    let mut r = rng::seeded(32);
    let answers = expert_answers(&features, &truth, 10, 6, &mut r);
    let lik = LnLikelihood::new(&features, &answers);
    let prior = Prior::default();
    let previous = sample_posterior(&lik, &prior, 2, 3, &MhParams::default(), None, &mut r);
    let one_step = |warm_start| MhParams {
        steps: 1,
        step_size: 0.01,
        warm_start,
        ..MhParams::default()
    };
    let largest_move = |posterior: &mixrank::inference::Posterior| {
        posterior
            .samples
            .iter()
            .zip(&previous.samples)
            .map(|(new, old)| {
                new.omega
                    .iter()
                    .zip(&old.omega)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    };
    let warm = sample_posterior(&lik, &prior, 2, 3, &one_step(true), Some(&previous), &mut r);
    let cold = sample_posterior(
        &lik,
        &prior,
        2,
        3,
        &one_step(false),
        Some(&previous),
        &mut r,
    );
    // One step of σ = 0.01 moves a coordinate by more than 0.06 with probability below 1e-8.
    assert!(largest_move(&warm) < 0.06, "warm: {}", largest_move(&warm));
    assert!(largest_move(&cold) > 1.0, "cold: {}", largest_move(&cold));
    // `diagnose` traces the chains from the same starts as the update.
    let traced = mixrank::inference::trace_chains(
        &lik,
        &prior,
        2,
        3,
        &one_step(true),
        Some(&previous),
        &mut r,
    );
    let ends = mixrank::inference::Posterior {
        samples: traced.iter().map(|(states, _)| states[0].clone()).collect(),
        ln_posterior: vec![0.0; traced.len()],
        acceptance: 0.0,
    };
    assert!(
        largest_move(&ends) < 0.06,
        "traced: {}",
        largest_move(&ends)
    );
}

/// Elliptical slice sampling draws from the exact posterior: on a one-feature problem, the
/// mean and standard deviation of its chains' end states match those of the posterior computed
/// on a grid; with two modes every sample's weights stay on the simplex.
#[test]
fn elliptical_slice_sampling_matches_the_grid_posterior() {
    let features = gaussian_features(50, 1, 31);
    let truth = Params {
        alpha: vec![1.0],
        omega: vec![1.5],
        d: 1,
    };
    let mut r = rng::seeded(32);
    let answers = expert_answers(&features, &truth, 8, 4, &mut r);
    let lik = LnLikelihood::new(&features, &answers);
    let prior = Prior::default();
    // The posterior of ω on a fine grid over ±8 prior standard deviations.
    let grid: Vec<f64> = (0..16_001).map(|i| -8.0 + i as f64 * 0.001).collect();
    let ln_p: Vec<f64> = grid
        .iter()
        .map(|&w| {
            let p = Params {
                alpha: vec![1.0],
                omega: vec![w],
                d: 1,
            };
            lik.ln_likelihood(&p) + prior.ln_omega(&p.omega)
        })
        .collect();
    let top = ln_p.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let weights: Vec<f64> = ln_p.iter().map(|l| (l - top).exp()).collect();
    let total: f64 = weights.iter().sum();
    let mean: f64 = grid.iter().zip(&weights).map(|(w, p)| w * p).sum::<f64>() / total;
    let var: f64 = grid
        .iter()
        .zip(&weights)
        .map(|(w, p)| (w - mean).powi(2) * p)
        .sum::<f64>()
        / total;
    let params = MhParams {
        chains: 2000,
        steps: 50,
        sampler: mixrank::inference::Sampler::Elliptical,
        ..MhParams::default()
    };
    let post = sample_posterior(&lik, &prior, 1, 1, &params, None, &mut r);
    let n = post.samples.len() as f64;
    let s_mean = post.samples.iter().map(|s| s.omega[0]).sum::<f64>() / n;
    let s_var = post
        .samples
        .iter()
        .map(|s| (s.omega[0] - s_mean).powi(2))
        .sum::<f64>()
        / (n - 1.0);
    // 2000 draws: the mean's standard error is sd/45, so these bounds hold with room.
    assert!(
        (s_mean - mean).abs() < 0.1 * var.sqrt(),
        "sampled mean {s_mean}, grid mean {mean} (sd {})",
        var.sqrt()
    );
    assert!(
        (s_var / var - 1.0).abs() < 0.15,
        "sampled variance {s_var}, grid variance {var}"
    );
    assert_eq!(post.acceptance, 1.0, "with one mode every step moves ω");

    let two = sample_posterior(
        &lik,
        &prior,
        2,
        1,
        &MhParams {
            chains: 50,
            ..params
        },
        None,
        &mut r,
    );
    for (s, l) in two.samples.iter().zip(&two.ln_posterior) {
        assert_eq!(s.modes(), 2);
        assert!((s.alpha.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        assert!(l.is_finite());
    }
    assert!(two.acceptance > 0.0 && two.acceptance < 1.0);
}

/// Seeded results do not change between builds or thread counts (value stability).
#[test]
fn value_stability() {
    let features = Arc::new(gaussian_features(50, 3, 7));
    let params = Prior::default().sample(2, 3, &mut rng::seeded(8));
    let answer = Answer {
        query: vec![0, 1, 2, 3, 4, 5],
        ranking: vec![3, 1, 4, 0, 5, 2],
        ties: Vec::new(),
    };
    let ll = ln_mixture(&params, &features, &answer);
    let lik = LnLikelihood::new(&features, std::slice::from_ref(&answer));
    assert!((lik.ln_likelihood(&params) - ll).abs() < 1e-12);

    let run = || {
        let mut engine = Engine::new(features.clone(), EngineConfig::default()).unwrap();
        let mut r = rng::seeded(9);
        let mut queries = Vec::new();
        for _ in 0..3 {
            let q = engine.next_query(Method::InfoGain, &mut r).unwrap();
            queries.push(q.query.clone());
            let ranking = params.sample_ranking(&features, &q.query, &mut r);
            engine
                .add_answer(Answer {
                    query: q.query,
                    ranking,
                    ties: Vec::new(),
                })
                .unwrap();
            engine.update_posterior(&mut r);
        }
        (
            queries,
            engine.posterior().unwrap().samples[0].omega.clone(),
        )
    };
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(run);
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(run);
    assert_eq!(one, two, "results depend on the thread count");
    insta::assert_debug_snapshot!("value_stability", (ll, &one.0, &one.1));
}

/// The cancellable steps return what the plain ones do when never cancelled (looking at the
/// flag draws nothing), and give up, keeping the previous posterior, when cancelled.
#[test]
fn cancelled_steps_stop_and_uncancelled_ones_match() {
    let features = Arc::new(gaussian_features(60, 3, 5));
    let truth = Prior::default().sample(2, 3, &mut rng::seeded(6));
    let config = EngineConfig {
        query_size: 4,
        ..EngineConfig::default()
    };
    let mut plain = Engine::new(features.clone(), config.clone()).unwrap();
    let mut r = rng::seeded(7);
    for _ in 0..3 {
        let q = plain.next_query(Method::Random, &mut r).unwrap().query;
        let ranking = truth.sample_ranking(&features, &q, &mut r);
        plain
            .add_answer(Answer {
                query: q,
                ranking,
                ties: Vec::new(),
            })
            .unwrap();
    }
    let mut cancellable = plain.clone();
    let a = plain.update_posterior(&mut rng::seeded(8)).clone();
    let b = cancellable
        .update_posterior_until(&mut rng::seeded(8), &|| false)
        .unwrap()
        .clone();
    assert_eq!(a, b);
    let qa = plain
        .next_query(Method::InfoGain, &mut rng::seeded(9))
        .unwrap();
    let qb = cancellable
        .next_query_until(Method::InfoGain, &mut rng::seeded(9), &|| false)
        .unwrap()
        .unwrap();
    assert_eq!(qa, qb);

    assert!(cancellable
        .update_posterior_until(&mut rng::seeded(10), &|| true)
        .is_none());
    assert_eq!(
        cancellable.posterior(),
        Some(&a),
        "the previous posterior stays"
    );
    assert_eq!(
        cancellable
            .next_query_until(Method::InfoGain, &mut rng::seeded(11), &|| true)
            .unwrap(),
        None
    );
}

/// Both log-likelihood definitions against brute force over a small posterior: the paper's is
/// the log of the mean probability, the companion code's the mean of the logs (never larger);
/// for a single sample they agree.
#[test]
fn both_log_likelihoods_match_brute_force() {
    use mixrank::experiment::metrics::EvalSet;
    use mixrank::inference::Posterior;
    use mixrank::model::ln_sum_exp;
    let features = gaussian_features(30, 3, 21);
    let mut r = rng::seeded(22);
    let truth = Prior::default().sample(2, 3, &mut r);
    let answers: Vec<Answer> = (0..4)
        .map(|i| {
            let query: Vec<usize> = (0..5).map(|k| (i * 7 + k * 3) % 30).collect();
            let ranking = truth.sample_ranking(&features, &query, &mut r);
            Answer {
                query,
                ranking,
                ties: Vec::new(),
            }
        })
        .collect();
    let eval = EvalSet::from_answers(&answers).unwrap();
    let samples: Vec<Params> = (0..3)
        .map(|_| Prior::default().sample(2, 3, &mut r))
        .collect();
    let posterior = Posterior {
        ln_posterior: vec![0.0; samples.len()],
        samples: samples.clone(),
        acceptance: 1.0,
    };
    let both = eval.ln_likelihoods(&features, &posterior);
    let n = samples.len() as f64;
    let (mut paper, mut logs) = (0.0, 0.0);
    for a in &answers {
        let per: Vec<f64> = samples
            .iter()
            .map(|s| ln_mixture(s, &features, a))
            .collect();
        paper += ln_sum_exp(&per) - n.ln();
        logs += per.iter().sum::<f64>() / n;
    }
    let k = answers.len() as f64;
    assert!(
        (both.paper - paper / k).abs() < 1e-9,
        "{} vs {}",
        both.paper,
        paper / k
    );
    assert!((both.mean_of_logs - logs / k).abs() < 1e-9);
    assert!(both.mean_of_logs <= both.paper);
    assert!((both.paper - eval.ln_likelihood(&features, &posterior)).abs() < 1e-12);
    let point = eval.ln_likelihoods(&features, &Posterior::point(samples[0].clone()));
    assert!((point.paper - point.mean_of_logs).abs() < 1e-9);
}

/// `FirstQuery::Prior`: before any answer, information gain searches against draws of the
/// prior, so its first query carries an estimate and beats random queries scored against the
/// same draws; random queries stay random, and the default first query has no estimate.
#[test]
fn the_first_query_can_be_chosen_against_the_prior() {
    let features = Arc::new(gaussian_features(200, 4, 31));
    let config = |first_query| EngineConfig {
        first_query,
        ..EngineConfig::default()
    };
    let engine = Engine::new(features.clone(), config(FirstQuery::Prior)).expect("engine");
    let chosen = engine
        .next_query(Method::InfoGain, &mut rng::seeded(5))
        .expect("query");
    let information = chosen.information.expect("an estimate against the prior");

    // The same prior draws the engine made, and random queries scored against them.
    let mut r = rng::seeded(5);
    let samples: Vec<Params> = (0..EngineConfig::default().mh.chains)
        .map(|_| Prior::default().sample(2, 4, &mut r))
        .collect();
    let prior = mixrank::inference::Posterior {
        ln_posterior: vec![0.0; samples.len()],
        samples,
        acceptance: 1.0,
    };
    let objective = Objective::new(&features, &prior, ObjectiveKind::InfoGain);
    let mut scores: Vec<f64> = (0..20)
        .map(|_| {
            let query = rand::seq::index::sample(&mut r, features.n(), 6).into_vec();
            objective.information(&query, &mut r)
        })
        .collect();
    scores.sort_by(f64::total_cmp);
    assert!(
        information > scores[scores.len() - 1],
        "chosen {information} against random queries up to {:?}",
        scores.last()
    );

    let random = engine
        .next_query(Method::Random, &mut rng::seeded(5))
        .expect("query");
    assert_eq!(random.information, None);
    let default = Engine::new(features, config(FirstQuery::Random)).expect("engine");
    let first = default
        .next_query(Method::InfoGain, &mut rng::seeded(5))
        .expect("query");
    assert_eq!(first.information, None);
}
