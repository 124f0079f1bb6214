//! One learner as one object: the standardised features, the answers so far, the posterior, and
//! the next query under one configuration. `simulate`, `bench` and the tests drive it directly;
//! an annotation session holds one or more of them ([`crate::session::SessionEngines`]).

use std::sync::Arc;

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::inference::{
    map_estimate, map_estimate_sparse, most_probable_modes, posterior_mean,
    sample_allocations_until, sample_posterior_until, Cancelled, Estimate, MapParams, MhParams,
    Posterior, SparseModes,
};
use crate::model::{identifiable_modes, Answer, Features, LnLikelihood, Params, Prior};
use crate::query::{select_query_until, AnnealParams, AskedQueries, FirstQuery, Method, Selection};
use crate::{Error, Result};

/// The most modes a learner holds ([`EngineConfig::validate`]).
pub const MAX_MODES: usize = 100;

/// Everything that configures learning; the defaults are the paper's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EngineConfig {
    /// Number of mixture components M the learner fits (M_max with `auto_modes`).
    pub modes: usize,
    /// Learn the number of components in use from the answers (`--modes auto`): `modes`
    /// components under a sparse Dirichlet prior on α. `None`: exactly `modes`, the paper's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub auto_modes: Option<SparseModes>,
    /// Items per query K.
    pub query_size: usize,
    /// The prior over Θ.
    pub prior: Prior,
    /// Metropolis–Hastings settings.
    pub mh: MhParams,
    /// Simulated-annealing settings.
    pub anneal: AnnealParams,
    /// MAP search settings.
    pub map: MapParams,
    /// The point estimate that stands for the posterior in the MSE metric (the MAP, the
    /// paper's, or the posterior mean).
    #[serde(skip_serializing_if = "Estimate::is_map")]
    pub estimate: Estimate,
    /// How the first query, before any answer, is chosen (random, or by the method against
    /// samples of the prior).
    #[serde(skip_serializing_if = "FirstQuery::is_random")]
    pub first_query: FirstQuery,
}

impl Default for EngineConfig {
    fn default() -> Self {
        EngineConfig {
            modes: 2,
            auto_modes: None,
            query_size: 6,
            prior: Prior::default(),
            mh: MhParams::default(),
            anneal: AnnealParams::default(),
            map: MapParams::default(),
            estimate: Estimate::Map,
            first_query: FirstQuery::Random,
        }
    }
}

impl EngineConfig {
    /// The paper's defaults with `modes` mixture components.
    pub fn with_modes(modes: usize) -> Self {
        EngineConfig {
            modes,
            ..Default::default()
        }
    }

    /// The paper's defaults, learning the number of components in use up to `max_modes`.
    pub fn auto_modes(max_modes: usize) -> Self {
        EngineConfig {
            modes: max_modes,
            auto_modes: Some(SparseModes::default()),
            ..Default::default()
        }
    }

    /// "2", or "auto (up to 5)": the components as a person reads them (with the sparse
    /// prior's settings where they are not the defaults).
    pub fn modes_label(&self) -> String {
        match self.auto_modes {
            Some(sparse) if sparse == SparseModes::default() => {
                format!("auto (up to {})", self.modes)
            }
            Some(sparse) => format!(
                "auto (up to {}, e0 = {}, threshold {})",
                self.modes, sparse.concentration, sparse.threshold
            ),
            None => self.modes.to_string(),
        }
    }

    /// The learner's choices that are not the paper's, as a person reads them ("sampler
    /// elliptical", "warm starts", "estimate: posterior mean"); empty for the paper's learner.
    pub fn departures(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !self.mh.sampler.is_paper() {
            out.push(format!("sampler {}", self.mh.sampler.name()));
        }
        if self.mh.warm_start {
            out.push("warm starts".into());
        }
        if self.estimate == Estimate::Mean {
            out.push("estimate: posterior mean".into());
        }
        if self.first_query == FirstQuery::Prior {
            out.push("first query from the prior".into());
        }
        if !self.anneal.common_random_numbers {
            out.push("fresh answers per annealing move".into());
        }
        out
    }

    /// Checks the configuration against a set of `n_items`; returns warnings that do not stop a
    /// run (a mixture beyond the identifiability bound).
    pub fn validate(&self, n_items: usize) -> Result<Vec<String>> {
        if self.modes == 0 {
            return Err(Error::param("modes", "must be at least 1"));
        }
        // Far beyond what rankings of a few items tell apart; more would only run on and on
        // (a hand-edited session of a million modes never finished loading).
        if self.modes > MAX_MODES {
            return Err(Error::param(
                "modes",
                format!(
                    "{} is more than the {MAX_MODES} a learner holds",
                    self.modes
                ),
            ));
        }
        if let Some(sparse) = &self.auto_modes {
            if self.modes < 2 {
                return Err(Error::param(
                    "max modes",
                    "learning the number of modes needs at least 2 components",
                ));
            }
            sparse.validate()?;
            if !self.estimate.is_map() {
                return Err(Error::param(
                    "estimate",
                    "the posterior mean needs a fixed number of modes for every learner, \
                     not --modes auto",
                ));
            }
        }
        if self.query_size < 2 {
            return Err(Error::param(
                "query size",
                format!(
                    "{} is too small: a query ranks at least 2 items",
                    self.query_size
                ),
            ));
        }
        if self.query_size > n_items {
            return Err(Error::param(
                "query size",
                format!(
                    "{} is more than the {n_items} items of the set: a query's items are \
                     distinct (choose a --query-size of {n_items} or less)",
                    self.query_size
                ),
            ));
        }
        self.prior.validate()?;
        self.mh.validate()?;
        self.anneal.validate()?;
        self.map.validate()?;
        let warning = match self.auto_modes {
            Some(_) => auto_identifiability_warning(self.modes, self.query_size),
            None => identifiability_warning(self.modes, self.query_size),
        };
        Ok(warning.into_iter().collect())
    }
}

/// With `--modes auto`: the warning that counts above the bound may not be identifiable.
fn auto_identifiability_warning(max_modes: usize, query_size: usize) -> Option<String> {
    let bound = identifiable_modes(query_size);
    (max_modes > bound).then(|| {
        format!(
            "warning: --modes auto may use up to {max_modes} modes, but with queries of \
             {query_size} items a mixture is identifiable only up to M <= floor((K-2)/2)! = \
             {h}! = {bound}; a count above {bound} may not be identifiable",
            h = query_size.saturating_sub(2) / 2
        )
    })
}

/// The warning for a mixture beyond M ≤ ⌊(K−2)/2⌋! (paper Sec. 4.4), if any.
pub fn identifiability_warning(modes: usize, query_size: usize) -> Option<String> {
    let bound = identifiable_modes(query_size);
    (modes > bound).then(|| {
        format!(
            "warning: {modes} modes with queries of {query_size} items is beyond the \
             identifiability bound M <= floor((K-2)/2)! = {h}! = {bound}; the mixture may not \
             be identifiable",
            h = query_size.saturating_sub(2) / 2
        )
    })
}

/// One learner's state: answers, posterior samples, and the queries already asked.
///
/// ```
/// use std::sync::Arc;
/// use mixrank::engine::{Engine, EngineConfig};
/// use mixrank::model::{Answer, Features};
/// use mixrank::query::Method;
///
/// // Eight items with two features each.
/// let data: Vec<f64> = (0..16).map(|i| (i as f64 * 0.37).sin()).collect();
/// let features = Arc::new(Features::new(8, 2, data));
/// let config = EngineConfig { query_size: 3, ..EngineConfig::default() };
/// let mut engine = Engine::new(features, config).unwrap();
/// let mut rng = mixrank::rng::seeded(7);
///
/// // The first query is random (no posterior yet); the person ranks item 2 first.
/// let first = engine.next_query(Method::InfoGain, &mut rng).unwrap();
/// assert_eq!(first.query.len(), 3);
/// let mut ranking = first.query.clone();
/// ranking.sort();
/// engine.add_answer(Answer { query: first.query, ranking, ties: Vec::new() }).unwrap();
/// engine.update_posterior(&mut rng);
///
/// // Now information gain chooses, and reports what it expects to learn.
/// let next = engine.next_query(Method::InfoGain, &mut rng).unwrap();
/// assert!(next.information.unwrap() >= 0.0);
/// let (map, _ln_posterior) = engine.map().unwrap();
/// assert_eq!(map.modes(), 2);
/// ```
#[derive(Debug, Clone)]
pub struct Engine {
    features: Arc<Features>,
    config: EngineConfig,
    answers: Vec<Answer>,
    likelihood: LnLikelihood,
    asked: AskedQueries,
    posterior: Option<Posterior>,
}

impl Engine {
    /// A learner with no answers. Fails on an invalid configuration.
    pub fn new(features: Arc<Features>, config: EngineConfig) -> Result<Self> {
        config.validate(features.n())?;
        let likelihood = LnLikelihood::new(&features, &[]);
        Ok(Engine {
            features,
            config,
            answers: Vec::new(),
            likelihood,
            asked: AskedQueries::default(),
            posterior: None,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &EngineConfig {
        &self.config
    }

    /// The features the learner sees.
    pub fn features(&self) -> &Features {
        &self.features
    }

    /// The answers so far.
    pub fn answers(&self) -> &[Answer] {
        &self.answers
    }

    /// The compiled likelihood of the answers.
    pub fn likelihood(&self) -> &LnLikelihood {
        &self.likelihood
    }

    /// The latest posterior, if [`Engine::update_posterior`] ran.
    pub fn posterior(&self) -> Option<&Posterior> {
        self.posterior.as_ref()
    }

    /// Marks a query as asked without an answer (so it is not asked again).
    pub fn mark_asked(&mut self, query: &[usize]) {
        self.asked.insert(query);
    }

    /// Adds an answer after checking it: items in range and distinct, ranking within the query.
    pub fn add_answer(&mut self, answer: Answer) -> Result<()> {
        let n = self.features.n();
        let k = answer.query.len();
        if k < 2 {
            return Err(Error::answer("a query holds at least 2 items"));
        }
        if let Some(&bad) = answer.query.iter().find(|&&i| i >= n) {
            return Err(Error::answer(format!(
                "item {bad} is not in the set of {n}"
            )));
        }
        let mut seen = answer.query.clone();
        seen.sort_unstable();
        seen.dedup();
        if seen.len() != k {
            return Err(Error::answer("a query lists an item twice"));
        }
        let mut ranked = answer.ranking.clone();
        ranked.sort_unstable();
        ranked.dedup();
        if ranked.len() != answer.ranking.len()
            || answer.ranking.iter().any(|r| !answer.query.contains(r))
        {
            return Err(Error::answer(
                "the ranking must list distinct items of its query",
            ));
        }
        answer.check_ties().map_err(Error::answer)?;
        self.asked.insert(&answer.query);
        self.likelihood.push(&self.features, &answer);
        self.answers.push(answer);
        Ok(())
    }

    /// Resamples the posterior from all answers.
    pub fn update_posterior<R: Rng + ?Sized>(&mut self, rng: &mut R) -> &Posterior {
        self.update_posterior_until(rng, &|| false)
            .expect("sampling that is never cancelled finishes")
    }

    /// [`Engine::update_posterior`] that stops soon after `cancelled` turns true, returning
    /// `None` and keeping the previous posterior.
    pub fn update_posterior_until<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
        cancelled: Cancelled<'_>,
    ) -> Option<&Posterior> {
        let c = &self.config;
        // A fixed M goes to `sample_posterior_until` whatever the sampler (it runs the
        // allocation sweeps too); `--modes auto` needs their sparse prior.
        let posterior = match &c.auto_modes {
            Some(sparse) => sample_allocations_until(
                &self.likelihood,
                &c.prior,
                sparse.concentration,
                c.modes,
                self.features.d(),
                &c.mh,
                None,
                self.posterior.as_ref(),
                rng,
                cancelled,
            ),
            None => sample_posterior_until(
                &self.likelihood,
                &c.prior,
                c.modes,
                self.features.d(),
                &c.mh,
                self.posterior.as_ref(),
                rng,
                cancelled,
            ),
        }?;
        Some(self.posterior.insert(posterior))
    }

    /// With `--modes auto`, the posterior over the number of components in use: entry m is
    /// the probability that m + 1 are in use. `None` without auto modes or a posterior.
    pub fn modes_posterior(&self) -> Option<Vec<f64>> {
        let sparse = self.config.auto_modes.as_ref()?;
        Some(sparse.modes_posterior(self.posterior.as_ref()?, self.config.modes))
    }

    /// With `--modes auto`, the most probable number of components in use and its probability.
    pub fn modes_in_use(&self) -> Option<(usize, f64)> {
        let posterior = self.modes_posterior()?;
        let m = most_probable_modes(&posterior);
        Some((m, posterior[m - 1]))
    }

    /// Chooses the next query with `method` from the current posterior (random while there is
    /// none). The query is not marked as asked until it is answered.
    pub fn next_query<R: Rng + ?Sized>(&self, method: Method, rng: &mut R) -> Result<Selection> {
        self.next_query_until(method, rng, &|| false)?
            .ok_or_else(|| Error::invariant("a query search that is never cancelled stopped"))
    }

    /// [`Engine::next_query`] that gives up (`Ok(None)`) soon after `cancelled` turns true.
    pub fn next_query_until<R: Rng + ?Sized>(
        &self,
        method: Method,
        rng: &mut R,
        cancelled: Cancelled<'_>,
    ) -> Result<Option<Selection>> {
        let from_prior;
        let posterior = if !self.answers.is_empty() {
            self.posterior.as_ref()
        } else if self.config.first_query == FirstQuery::Prior && method != Method::Random {
            from_prior = self.prior_samples(rng);
            Some(&from_prior)
        } else {
            None
        };
        select_query_until(
            method,
            posterior,
            &self.features,
            self.config.query_size,
            &self.asked,
            &self.config.anneal,
            rng,
            cancelled,
        )
    }

    /// As many independent draws of the prior as the posterior has samples: the posterior
    /// before any answer (with `--modes auto`, α under its sparse Dirichlet).
    fn prior_samples<R: Rng + ?Sized>(&self, rng: &mut R) -> Posterior {
        let prior = match &self.config.auto_modes {
            Some(sparse) => Prior {
                concentration: sparse.concentration,
                ..self.config.prior
            },
            None => self.config.prior,
        };
        let samples: Vec<Params> = (0..self.config.mh.chains)
            .map(|_| prior.sample(self.config.modes, self.features.d(), rng))
            .collect();
        Posterior {
            // With no answers the log posterior is the log prior. Only ω's part is kept (a
            // sparse Dirichlet's density is unbounded); nothing reads it, since the MAP needs
            // an answer and then starts from the chains' samples.
            ln_posterior: samples.iter().map(|s| prior.ln_omega(&s.omega)).collect(),
            samples,
            acceptance: 1.0,
        }
    }

    /// The MAP estimate from the current posterior (modes sorted by decreasing α).
    /// With `--modes auto`, the estimate has the most probable number of components in use
    /// ([`map_estimate_sparse`]).
    pub fn map(&self) -> Option<(Params, f64)> {
        let posterior = self.posterior.as_ref()?;
        match &self.config.auto_modes {
            Some(sparse) => map_estimate_sparse(
                &self.likelihood,
                &self.config.prior,
                sparse,
                posterior,
                &self.config.map,
            ),
            None => map_estimate(
                &self.likelihood,
                &self.config.prior,
                posterior,
                &self.config.map,
            ),
        }
    }

    /// The point estimate that `EngineConfig::estimate` names: the MAP, or the posterior mean
    /// with each sample's modes matched to the MAP's ([`posterior_mean`]).
    pub fn estimate(&self) -> Option<Params> {
        let (map, _) = self.map()?;
        Some(match (self.config.estimate, &self.posterior) {
            (Estimate::Mean, Some(posterior)) => posterior_mean(&map, posterior),
            _ => map,
        })
    }
}
