//! The engines of one session: one [`Engine`] for an ordinary session, one per method for a
//! study (with the study's schedule of roles), and the deterministic step that chooses the next
//! query.

use std::sync::Arc;
use std::time::Instant;

use crate::dataset::Dataset;
use crate::engine::Engine;
use crate::inference::Cancelled;
use crate::model::{Answer, Features, Params};
use crate::query::{random_query, AskedQueries, Method, Selection};
use crate::{rng, Error, Result};

use super::format::{InstructionRecord, QueryRecord, SessionConfig, SessionFile};
use super::protocol::{self, Role, StudyResult};
use super::study;

/// Salt of the instruction stream, so drawing instructions never shifts the query stream.
const INSTRUCTION_SALT: u64 = 0x1257_7AC7_0000_0001;

/// What a step is doing, for the status line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Metropolis–Hastings over the answers.
    Sampling,
    /// Simulated annealing over queries.
    Choosing,
    /// The study's final evaluation.
    Evaluating,
}

/// The query to show next and what the learner knows.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Answers before this query (the query's index in the session).
    pub index: usize,
    /// What the query is for.
    pub role: Role,
    /// The items and how they were chosen.
    pub selection: Selection,
    /// The instruction drawn for this query.
    pub instruction: Option<InstructionRecord>,
    /// Time of the posterior update, ms.
    pub posterior_ms: f64,
    /// Time of choosing the query, ms.
    pub query_ms: f64,
}

/// The engines of one session and, for a study, its schedule of roles.
#[derive(Debug, Clone)]
pub struct SessionEngines {
    dataset: Arc<Dataset>,
    features: Arc<Features>,
    config: SessionConfig,
    /// (role it learns from, method it asks with, engine).
    engines: Vec<(Role, Method, Engine)>,
    all_asked: AskedQueries,
    answers: Vec<(Role, Answer)>,
    schedule: Option<Vec<Role>>,
}

impl SessionEngines {
    /// A learner with no answers. The features are standardised with statistics fitted to
    /// `dataset` afresh, not with the stored copy: JSON does not round-trip every f64 to the
    /// last bit, and resuming must see bit-identical features to repeat the same queries. (The
    /// stored copy is checked to agree, see [`SessionFile::check_against`].)
    pub fn new(dataset: Arc<Dataset>, config: SessionConfig) -> Result<Self> {
        let features = Arc::new(dataset.features(&dataset.standardizer()));
        let roles: Vec<(Role, Method)> = if config.study {
            vec![(Role::Ig, Method::InfoGain), (Role::Random, Method::Random)]
        } else {
            vec![(Role::Learn, config.method)]
        };
        let engines = roles
            .into_iter()
            .map(|(r, m)| Ok((r, m, Engine::new(features.clone(), config.engine.clone())?)))
            .collect::<Result<Vec<_>>>()?;
        let schedule = config.study.then(|| protocol::schedule(config.seed));
        Ok(SessionEngines {
            dataset,
            features,
            config,
            engines,
            all_asked: AskedQueries::default(),
            answers: Vec::new(),
            schedule,
        })
    }

    /// Rebuilds the learner of a (checked) session file from its stored answers.
    pub fn from_file(dataset: Arc<Dataset>, file: &SessionFile) -> Result<Self> {
        let mut learner = SessionEngines::new(dataset, file.config.clone())?;
        for record in &file.queries {
            let answer = learner.answer_of(record)?;
            learner.add(record.role, answer)?;
        }
        Ok(learner)
    }

    /// The answer a stored record holds, as item indices.
    pub fn answer_of(&self, record: &QueryRecord) -> Result<Answer> {
        record.answer_in(&self.dataset)
    }

    /// The set.
    pub fn dataset(&self) -> &Arc<Dataset> {
        &self.dataset
    }

    /// The standardised features the learner sees.
    pub fn features(&self) -> &Arc<Features> {
        &self.features
    }

    /// The configuration.
    pub fn config(&self) -> &SessionConfig {
        &self.config
    }

    /// The answers so far with their roles.
    pub fn answers(&self) -> &[(Role, Answer)] {
        &self.answers
    }

    /// The number of queries of the whole session, when it has an end (a study).
    pub fn total(&self) -> Option<usize> {
        self.schedule.as_ref().map(Vec::len)
    }

    /// Whether the session has ended: every query of a study answered, or every distinct query
    /// of the set asked.
    pub fn is_complete(&self) -> bool {
        match self.total() {
            Some(total) => self.answers.len() >= total,
            // An ordinary session ends when every distinct query of the set has been asked.
            None => {
                let k = self.config.engine.query_size;
                self.all_asked.len() as u128 >= crate::query::binomial(self.features.n(), k)
            }
        }
    }

    /// The role of query `index`.
    pub fn role_at(&self, index: usize) -> Role {
        self.schedule
            .as_ref()
            .and_then(|s| s.get(index).copied())
            .unwrap_or(Role::Learn)
    }

    /// The engines with the role whose answers each learns from.
    pub fn engines(&self) -> impl Iterator<Item = (Role, Method, &Engine)> {
        self.engines.iter().map(|(r, m, e)| (*r, *m, e))
    }

    /// Adds an answer: the engine of its role learns it, every other engine only marks it
    /// asked, so no query is shown twice in a session.
    pub fn add(&mut self, role: Role, answer: Answer) -> Result<()> {
        let expected = self.role_at(self.answers.len());
        if role != expected {
            return Err(Error::answer(format!(
                "query {} is a {expected:?} query, not {role:?}",
                self.answers.len()
            )));
        }
        for (r, _, engine) in &mut self.engines {
            if *r == role {
                engine.add_answer(answer.clone())?;
            } else {
                engine.mark_asked(&answer.query);
            }
        }
        self.all_asked.insert(&answer.query);
        self.answers.push((role, answer));
        Ok(())
    }

    /// Brings the learner to exactly `answers`: appends when they extend the current ones,
    /// rebuilds otherwise.
    pub fn sync(&mut self, answers: &[(Role, Answer)]) -> Result<()> {
        let n = self.answers.len();
        if answers.len() < n || answers[..n] != self.answers[..] {
            *self = self.clone_empty()?;
        }
        for (role, answer) in &answers[self.answers.len()..] {
            self.add(*role, answer.clone())?;
        }
        Ok(())
    }

    fn clone_empty(&self) -> Result<SessionEngines> {
        let engines = self
            .engines
            .iter()
            .map(|(r, m, _)| {
                Ok((
                    *r,
                    *m,
                    Engine::new(self.features.clone(), self.config.engine.clone())?,
                ))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(SessionEngines {
            dataset: self.dataset.clone(),
            features: self.features.clone(),
            config: self.config.clone(),
            engines,
            all_asked: AskedQueries::default(),
            answers: Vec::new(),
            schedule: self.schedule.clone(),
        })
    }

    /// Chooses query number `answers().len()`, from `rng::derive(seed, index)` only. Returns
    /// `None` when `cancelled` turns true (it is asked inside the sampler's and the annealing's
    /// loops), or when a study is complete.
    pub fn step(
        &mut self,
        cancelled: Cancelled<'_>,
        progress: &mut dyn FnMut(Stage),
    ) -> Result<Option<Step>> {
        let index = self.answers.len();
        if self.is_complete() {
            return Ok(None);
        }
        let role = self.role_at(index);
        let mut rng = rng::derive(self.config.seed, index as u64);
        let instruction = self.draw_instruction(index);
        let k = self.config.engine.query_size;
        if role == Role::Eval {
            let query = random_query(self.features.n(), k, &self.all_asked, &mut rng)?;
            return Ok(Some(Step {
                index,
                role,
                selection: Selection {
                    query,
                    method: Method::Random,
                    information: None,
                },
                instruction,
                posterior_ms: 0.0,
                query_ms: 0.0,
            }));
        }
        let Some((_, method, engine)) = self.engines.iter_mut().find(|(r, _, _)| *r == role) else {
            return Err(Error::invariant(format!("no learner for {role:?} queries")));
        };
        let t0 = Instant::now();
        if !engine.answers().is_empty() {
            progress(Stage::Sampling);
            if engine.update_posterior_until(&mut rng, cancelled).is_none() {
                return Ok(None);
            }
        }
        let t1 = Instant::now();
        if cancelled() {
            return Ok(None);
        }
        progress(Stage::Choosing);
        let Some(selection) = engine.next_query_until(*method, &mut rng, cancelled)? else {
            return Ok(None);
        };
        let t2 = Instant::now();
        if cancelled() {
            return Ok(None);
        }
        Ok(Some(Step {
            index,
            role,
            selection,
            instruction,
            posterior_ms: (t1 - t0).as_secs_f64() * 1e3,
            query_ms: (t2 - t1).as_secs_f64() * 1e3,
        }))
    }

    /// The MAP estimate of the learner that asks `role` queries, from its latest posterior
    /// (None before it has answers). Deterministic: no randomness.
    pub fn map_for(&self, role: Role) -> Option<Params> {
        let (_, _, engine) = self.engines.iter().find(|(r, _, _)| *r == role)?;
        if engine.answers().is_empty() {
            return None;
        }
        engine.map().map(|(p, _)| p)
    }

    /// With `--modes auto`: the most probable number of modes in use by the learner that asks
    /// `role` queries, and its posterior probability.
    pub fn modes_in_use_for(&self, role: Role) -> Option<(usize, f64)> {
        let (_, _, engine) = self.engines.iter().find(|(r, _, _)| *r == role)?;
        if engine.answers().is_empty() {
            return None;
        }
        engine.modes_in_use()
    }

    /// The instruction of query `index`, drawn by its probability from its own stream.
    fn draw_instruction(&self, index: usize) -> Option<InstructionRecord> {
        let instructions = &self.dataset.instructions;
        if instructions.is_empty() {
            return None;
        }
        let mut rng = rng::derive(self.config.seed ^ INSTRUCTION_SALT, index as u64);
        let weights: Vec<f64> = instructions
            .iter()
            .map(|i| i.probability.max(0.0))
            .collect();
        let chosen = &instructions[crate::model::sample_index(&weights, &mut rng)];
        Some(InstructionRecord {
            text: chosen.text.clone(),
            probability: chosen.probability,
        })
    }

    /// The study's evaluation (None for an ordinary or unfinished session, or when cancelled).
    pub fn study_result(&self, cancelled: &dyn Fn() -> bool) -> Result<Option<StudyResult>> {
        // An ordinary session that has asked every distinct query is complete, with no study
        // to evaluate.
        if self.total().is_none() || !self.is_complete() {
            return Ok(None);
        }
        study::evaluate(&self.features, &self.config, &self.answers, cancelled)
    }
}
