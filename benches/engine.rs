//! Criterion benches of the hot loops: the mixture likelihood of 15 answers, one
//! Metropolis–Hastings sweep (every one of the N = 100 chains takes one step), and one information-gain
//! evaluation of a query over 100 posterior samples. Run with `cargo bench --bench engine`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use mixrank::inference::{sample_posterior, MhParams, Posterior};
use mixrank::model::{Answer, Features, LikelihoodScratch, LnLikelihood, Prior};
use mixrank::query::{Objective, ObjectiveKind, Scratch};
use mixrank::rng;
use rand::Rng;

fn setup() -> (Features, LnLikelihood, Posterior) {
    let (n, d) = (1000, 8);
    let mut r = rng::seeded(0);
    let features = Features::new(
        n,
        d,
        (0..n * d)
            .map(|_| r.sample(rand_distr::StandardNormal))
            .collect(),
    );
    let truth = Prior::default().sample(2, d, &mut r);
    let answers: Vec<Answer> = (0..15)
        .map(|_| {
            let query = rand::seq::index::sample(&mut r, n, 6).into_vec();
            let ranking = truth.sample_ranking(&features, &query, &mut r);
            Answer {
                query,
                ranking,
                ties: Vec::new(),
            }
        })
        .collect();
    let lik = LnLikelihood::new(&features, &answers);
    let posterior = sample_posterior(
        &lik,
        &Prior::default(),
        2,
        d,
        &MhParams::default(),
        None,
        &mut r,
    );
    (features, lik, posterior)
}

fn benches(c: &mut Criterion) {
    let (features, lik, posterior) = setup();
    let params = posterior.samples[0].clone();
    let mut scratch = LikelihoodScratch::default();
    c.bench_function("likelihood_15_answers_m2_k6_d8", |b| {
        b.iter(|| lik.ln_likelihood_with(black_box(&params), &mut scratch))
    });
    let sweep = MhParams {
        steps: 1,
        ..Default::default()
    };
    let mut r = rng::seeded(1);
    c.bench_function("mh_sweep_100_chains_one_step", |b| {
        b.iter(|| sample_posterior(&lik, &Prior::default(), 2, 8, &sweep, None, &mut r))
    });
    let objective = Objective::new(&features, &posterior, ObjectiveKind::InfoGain);
    let query = vec![1, 50, 300, 420, 777, 901];
    let noise: Vec<f64> = (0..objective.noise_len(6)).map(|_| r.gen()).collect();
    let mut qs = Scratch::default();
    c.bench_function("ig_evaluation_n100_m2_k6", |b| {
        b.iter(|| objective.loss(black_box(&query), &noise, &mut qs))
    });
}

criterion_group!(engine, benches);
criterion_main!(engine);
