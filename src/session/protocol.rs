//! The paper's user-study protocol (Sec. 6, Fig. 6) as data: 15 information-gain and 15 random
//! queries in a shuffled order, each method learning only from its own answers, then 10 random
//! evaluation queries; and the shape of its result. Scored by [`super::study`], shown by
//! [`super::report`].

use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use crate::query::Method;
use crate::rng;

/// What a query was for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// A query of an ordinary session.
    Learn,
    /// A study query chosen by information gain for the information-gain learner.
    Ig,
    /// A study query chosen at random for the random learner.
    Random,
    /// A study evaluation query (random, learned by neither).
    Eval,
}

impl Role {
    /// A short label for the screen.
    pub fn label(self) -> &'static str {
        match self {
            Role::Learn => "learn",
            Role::Ig => "study: ig",
            Role::Random => "study: random",
            Role::Eval => "study: evaluation",
        }
    }
}

/// Learning queries per method.
pub const PER_METHOD: usize = 15;
/// Evaluation queries at the end.
pub const EVAL: usize = 10;

const SCHEDULE_SALT: u64 = 0x5747_D1E5_0000_0002;

/// Why a set of `items` cannot hold a study with queries of `query_size` (the protocol asks
/// [`PER_METHOD`] × 2 + [`EVAL`] distinct queries), with the query size up to `max_query_size`
/// nearest the one asked for that would; `None` when it can.
pub fn too_few_queries(items: usize, query_size: usize, max_query_size: usize) -> Option<String> {
    let needed = (2 * PER_METHOD + EVAL) as u128;
    let distinct = crate::query::binomial(items, query_size);
    if distinct >= needed {
        return None;
    }
    let fits = (2..=max_query_size.min(items))
        .filter(|&q| crate::query::binomial(items, q) >= needed)
        .min_by_key(|&q| q.abs_diff(query_size));
    let way = match fits {
        Some(q) => format!("--query-size {q} makes enough, or a larger set"),
        None => "no query size makes enough: it needs a larger set".to_string(),
    };
    Some(format!(
        "its protocol asks {needed} distinct queries, and {items} items make only {} of \
         {query_size} ({way})",
        crate::text::count(distinct as usize, "distinct query")
    ))
}

/// The roles of the study's queries, in order: a seeded shuffle of the learning queries, then
/// the evaluation queries.
pub fn schedule(seed: u64) -> Vec<Role> {
    let mut roles: Vec<Role> = [Role::Ig; PER_METHOD]
        .into_iter()
        .chain([Role::Random; PER_METHOD])
        .collect();
    roles.shuffle(&mut rng::derive(seed ^ SCHEDULE_SALT, 0));
    roles.extend([Role::Eval; EVAL]);
    roles
}

/// One method's curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyCurve {
    /// The method.
    pub method: Method,
    /// Mean log-likelihood of the evaluation rankings after 1..=15 of the method's queries.
    pub ln_likelihood: Vec<f64>,
    /// Which of those queries (1-based) the annotator skipped: the learner got nothing there,
    /// so such a point differs from the one before by sampling alone.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub skipped: Vec<usize>,
}

/// The study's result (the paper's Fig. 6 for one annotator).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyResult {
    /// How many evaluation rankings were scored.
    pub eval_queries: usize,
    /// Posterior samples per point.
    pub samples: usize,
    /// One curve per method.
    pub curves: Vec<StudyCurve>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_set_too_small_for_a_study_is_named_with_the_query_size_that_fits() {
        // 8 items of 6 make 28 queries; of 5, 56: the nearest size that reaches 40.
        let why = too_few_queries(8, 6, 9).expect("28 < 40");
        assert!(why.contains("make only 28 distinct queries of 6"), "{why}");
        assert!(why.contains("--query-size 5 makes enough"), "{why}");
        // Below half the set a larger query makes more: 8 items of 2 make 28, of 3 make 56.
        assert!(too_few_queries(8, 2, 9).unwrap().contains("--query-size 3"));
        // No size of 7 items reaches 40 (35 at most).
        let none = too_few_queries(7, 3, 9).unwrap();
        assert!(none.contains("no query size makes enough"), "{none}");
        assert!(too_few_queries(1000, 6, 9).is_none());
        assert_eq!(schedule(0).len(), 2 * PER_METHOD + EVAL);
    }

    #[test]
    fn schedule_is_shuffled_and_complete() {
        let s = schedule(3);
        assert_eq!(s.len(), 2 * PER_METHOD + EVAL);
        assert_eq!(s.iter().filter(|r| **r == Role::Ig).count(), PER_METHOD);
        assert_eq!(s.iter().filter(|r| **r == Role::Random).count(), PER_METHOD);
        assert!(s[2 * PER_METHOD..].iter().all(|r| *r == Role::Eval));
        assert_eq!(s, schedule(3));
        assert_ne!(s, schedule(4));
    }
}
