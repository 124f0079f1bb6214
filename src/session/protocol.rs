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
