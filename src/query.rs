//! Choosing the next query (paper Sec. 4.2–4.3, App. A, D, F): information gain (Eq. 5) or volume
//! removal, optimised by simulated annealing over queries; and random queries.

mod anneal;
mod objective;

use std::collections::HashSet;
use std::fmt;
use std::str::FromStr;

use rand::Rng;
use serde::{Deserialize, Serialize};

pub use anneal::{anneal, AnnealParams, Annealed};
pub use objective::{Objective, ObjectiveKind, Scratch};

use crate::inference::{Cancelled, Posterior};
use crate::model::Features;
use crate::{Error, Result};

/// How the next query is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Maximise the estimated mutual information I(X; Θ | Q, D) (Eq. 5).
    #[serde(rename = "ig")]
    #[value(name = "ig", aliases = ["infogain", "info-gain", "information-gain"])]
    InfoGain,
    /// Minimise the expected posterior predictive probability of the answer (App. F.2).
    #[value(aliases = ["volume-removal", "vr"])]
    Volume,
    /// K distinct items uniformly at random (App. F.1).
    Random,
}

impl Method {
    /// Every method, in the order tables list them.
    pub const ALL: [Method; 3] = [Method::InfoGain, Method::Random, Method::Volume];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Method::InfoGain => "ig",
            Method::Volume => "volume",
            Method::Random => "random",
        }
    }
}

/// How a learner with no answers yet chooses its first query.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum FirstQuery {
    /// At random, whatever the method (mixrank's default; the paper does not say).
    #[default]
    Random,
    /// By the learner's own method (information gain or volume removal) against samples of
    /// the prior, as the paper's companion code does; random queries stay random.
    Prior,
}

impl FirstQuery {
    /// Whether this is the default, random first query.
    pub fn is_random(&self) -> bool {
        *self == FirstQuery::Random
    }

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            FirstQuery::Random => "random",
            FirstQuery::Prior => "prior",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "ig" | "infogain" | "info-gain" | "information-gain" => Ok(Method::InfoGain),
            "volume" | "volume-removal" | "vr" => Ok(Method::Volume),
            "random" => Ok(Method::Random),
            other => Err(Error::UnknownName {
                kind: "method",
                name: other.to_string(),
                expected: "ig, random or volume".into(),
            }),
        }
    }
}

/// The queries asked so far, as sorted item sets, so none is asked twice.
#[derive(Debug, Clone, Default)]
pub struct AskedQueries(HashSet<Vec<usize>>);

impl AskedQueries {
    /// Records a query.
    pub fn insert(&mut self, query: &[usize]) {
        self.0.insert(key(query));
    }

    /// Whether a query with these items was asked.
    pub fn contains(&self, query: &[usize]) -> bool {
        !self.0.is_empty() && self.0.contains(&key(query))
    }

    /// How many queries were asked.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether none was asked.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

fn key(query: &[usize]) -> Vec<usize> {
    let mut k = query.to_vec();
    k.sort_unstable();
    k
}

/// A chosen query.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Selection {
    /// Item indices, in display order.
    pub query: Vec<usize>,
    /// The method that chose it.
    pub method: Method,
    /// Estimated information of the query about Θ in nats (None before any posterior exists).
    pub information: Option<f64>,
}

/// Chooses the next query. Without a posterior (no answers yet) every method asks at random, as
/// the paper does. Never returns a query in `asked`.
///
/// ```
/// use mixrank::model::Features;
/// use mixrank::query::{select_query, AnnealParams, AskedQueries, Method};
///
/// let features = Features::new(5, 1, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
/// let mut asked = AskedQueries::default();
/// let mut rng = mixrank::rng::seeded(3);
/// let s = select_query(Method::Random, None, &features, 2, &asked,
///                      &AnnealParams::default(), &mut rng).unwrap();
/// assert_eq!(s.query.len(), 2);
/// assert_eq!(s.information, None); // nothing is known before the first answer
/// asked.insert(&s.query);
/// assert!(asked.contains(&s.query));
/// ```
pub fn select_query<R: Rng + ?Sized>(
    method: Method,
    posterior: Option<&Posterior>,
    features: &Features,
    query_size: usize,
    asked: &AskedQueries,
    anneal: &AnnealParams,
    rng: &mut R,
) -> Result<Selection> {
    select_query_until(
        method,
        posterior,
        features,
        query_size,
        asked,
        anneal,
        rng,
        &|| false,
    )?
    .ok_or_else(|| Error::invariant("a query search that is never cancelled stopped"))
}

/// [`select_query`] that gives up (`Ok(None)`) soon after `cancelled` turns true; uncancelled,
/// it returns exactly what [`select_query`] does.
#[allow(clippy::too_many_arguments)]
pub fn select_query_until<R: Rng + ?Sized>(
    method: Method,
    posterior: Option<&Posterior>,
    features: &Features,
    query_size: usize,
    asked: &AskedQueries,
    anneal: &AnnealParams,
    rng: &mut R,
    cancelled: Cancelled<'_>,
) -> Result<Option<Selection>> {
    let posterior = match posterior {
        Some(p) if method != Method::Random => p,
        _ => {
            let query = random_query(features.n(), query_size, asked, rng)?;
            let information = posterior.map(|p| {
                Objective::new(features, p, ObjectiveKind::InfoGain).information(&query, rng)
            });
            return Ok(Some(Selection {
                query,
                method,
                information,
            }));
        }
    };
    let kind = match method {
        Method::Volume => ObjectiveKind::Volume,
        _ => ObjectiveKind::InfoGain,
    };
    let objective = Objective::new(features, posterior, kind);
    let Some(annealed) = anneal::anneal_until(
        &objective,
        features.n(),
        query_size,
        asked,
        anneal,
        false,
        rng,
        cancelled,
    )?
    else {
        return Ok(None);
    };
    let query = annealed.query;
    let information = Some(objective.information(&query, rng));
    Ok(Some(Selection {
        query,
        method,
        information,
    }))
}

/// K distinct items uniformly at random, not asked before.
pub fn random_query<R: Rng + ?Sized>(
    n: usize,
    query_size: usize,
    asked: &AskedQueries,
    rng: &mut R,
) -> Result<Vec<usize>> {
    if query_size > n {
        return Err(Error::param(
            "query size",
            format!(
                "{query_size} is more than the {n} items of the set: a query's items are distinct"
            ),
        ));
    }
    for _ in 0..10_000 {
        let q = rand::seq::index::sample(rng, n, query_size).into_vec();
        if !asked.contains(&q) {
            return Ok(q);
        }
    }
    Err(Error::QueriesExhausted(binomial(n, query_size)))
}

/// C(n, k), saturating.
pub fn binomial(n: usize, k: usize) -> u128 {
    let k = k.min(n - k.min(n));
    (0..k).fold(1u128, |acc, i| {
        acc.saturating_mul((n - i) as u128) / (i as u128 + 1)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn method_names_round_trip() {
        for m in Method::ALL {
            assert_eq!(m.name().parse::<Method>().ok(), Some(m));
        }
        assert!("dqn".parse::<Method>().is_err());
    }

    #[test]
    fn binomial_values() {
        assert_eq!(binomial(6, 6), 1);
        assert_eq!(binomial(10, 3), 120);
        assert_eq!(binomial(1000, 6), 1_368_173_298_991_500);
    }

    #[test]
    fn random_query_exhausts() {
        let mut rng = crate::rng::seeded(1);
        let mut asked = AskedQueries::default();
        let q = random_query(3, 3, &asked, &mut rng).unwrap();
        asked.insert(&q);
        assert!(matches!(
            random_query(3, 3, &asked, &mut rng),
            Err(Error::QueriesExhausted(1))
        ));
    }
}
