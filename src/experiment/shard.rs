//! Spreading a sweep's runs over machines: shard `I/N` runs the runs `r` with `r mod N = I`.
//!
//! Every run is seeded by its index alone ([`crate::rng::derive`]), so a run gives the same
//! result on whichever machine it runs, and the parts of a sweep join into exactly what one
//! machine would have written ([`crate::experiment::SimResults::merge`]). There is no scheduler
//! here: the index comes from the command line or from the batch system's environment
//! ([`Shard::from_env`]).

use serde::{Deserialize, Serialize};

/// One machine's share of the runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This share's index, `0..count`.
    pub index: usize,
    /// Shares in all.
    pub count: usize,
}

/// Where a shard came from, for the message that says so.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ShardSource {
    /// `--shard I/N`.
    Flag,
    /// A Slurm job array (`SLURM_ARRAY_TASK_ID`, `…_COUNT`, `…_MIN`, `…_STEP`).
    Slurm,
    /// A Kubernetes Indexed Job (`JOB_COMPLETION_INDEX`) with `--shards N`.
    Kubernetes,
}

impl Shard {
    /// A shard, checked: `count ≥ 1` and `index < count`.
    pub fn new(index: usize, count: usize) -> Result<Shard, String> {
        if count == 0 {
            return Err("the number of shards must be at least 1".into());
        }
        if index >= count {
            return Err(format!(
                "shard index {index} is not below the number of shards {count} \
                 (indices count from 0: 0/{count} to {}/{count})",
                count - 1
            ));
        }
        Ok(Shard { index, count })
    }

    /// Parses `I/N` (0-based `I`).
    pub fn parse(s: &str) -> Result<Shard, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("`{s}` is not I/N (e.g. 0/4: the first of four shards)"))?;
        let number = |t: &str| {
            t.trim()
                .parse::<usize>()
                .map_err(|_| format!("`{t}` in `{s}` is not a whole number"))
        };
        Shard::new(number(i)?, number(n)?)
    }

    /// The shard a batch system gives this process, if any: a Slurm job array, or a Kubernetes
    /// Indexed Job when `shards` (`--shards N`) says how many there are. `lookup` reads an
    /// environment variable (`std::env::var` in the binary; a map in tests).
    pub fn from_env(
        shards: Option<usize>,
        lookup: impl Fn(&str) -> Option<String>,
    ) -> Result<Option<(Shard, ShardSource)>, String> {
        let number = |name: &str| -> Result<Option<usize>, String> {
            lookup(name)
                .map(|v| {
                    v.trim()
                        .parse::<usize>()
                        .map_err(|_| format!("{name}={v} is not a whole number"))
                })
                .transpose()
        };
        if lookup("SLURM_ARRAY_TASK_ID").is_some() && lookup("JOB_COMPLETION_INDEX").is_some() {
            // Taking either one silently could run the wrong share of the runs.
            return Err(
                "both SLURM_ARRAY_TASK_ID (a Slurm job array) and JOB_COMPLETION_INDEX \
                        (a Kubernetes Indexed Job) are set: say which shard with --shard I/N"
                    .into(),
            );
        }
        if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
            let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let step = number("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
            if step == 0 {
                return Err("SLURM_ARRAY_TASK_STEP=0: a job array's step is at least 1".into());
            }
            let count = match (number("SLURM_ARRAY_TASK_COUNT")?, shards) {
                (Some(c), Some(s)) if c != s => {
                    return Err(format!(
                        "--shards {s} disagrees with SLURM_ARRAY_TASK_COUNT={c}"
                    ))
                }
                (Some(c), _) | (None, Some(c)) => c,
                (None, None) => {
                    return Err(
                        "SLURM_ARRAY_TASK_ID is set but not SLURM_ARRAY_TASK_COUNT: \
                                say how many shards with --shards N"
                            .into(),
                    )
                }
            };
            let offset = id.checked_sub(min).ok_or_else(|| {
                format!("SLURM_ARRAY_TASK_ID={id} is below SLURM_ARRAY_TASK_MIN={min}")
            })?;
            if offset % step != 0 {
                // Such a task is not one of the array's: taking it as a neighbour's shard
                // would run that shard twice.
                return Err(format!(
                    "SLURM_ARRAY_TASK_ID={id} is not MIN {min} plus a multiple of STEP {step}"
                ));
            }
            let shard = Shard::new(offset / step, count).map_err(|e| {
                format!(
                    "from SLURM_ARRAY_TASK_ID={id} (MIN {min}, STEP {step}) and \
                     SLURM_ARRAY_TASK_COUNT={count}: {e}"
                )
            })?;
            return Ok(Some((shard, ShardSource::Slurm)));
        }
        if let Some(index) = number("JOB_COMPLETION_INDEX")? {
            let count = shards.ok_or(
                "JOB_COMPLETION_INDEX is set (a Kubernetes Indexed Job): say how many shards \
                 with --shards N (the Job's completions)",
            )?;
            let shard = Shard::new(index, count).map_err(|e| {
                format!("from JOB_COMPLETION_INDEX={index} and --shards {count}: {e}")
            })?;
            return Ok(Some((shard, ShardSource::Kubernetes)));
        }
        match shards {
            Some(_) => Err(
                "--shards N needs a shard index: --shard I/N, a Slurm job array, \
                            or a Kubernetes Indexed Job"
                    .into(),
            ),
            None => Ok(None),
        }
    }

    /// The runs of `total` that this shard runs, in increasing order.
    pub fn runs(&self, total: usize) -> Vec<usize> {
        (self.index..total).step_by(self.count).collect()
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let map: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k| map.get(k).cloned()
    }

    #[test]
    fn parses_and_checks_i_of_n() {
        assert_eq!(Shard::parse("1/4"), Ok(Shard { index: 1, count: 4 }));
        assert!(Shard::parse("4/4").unwrap_err().contains("0/4 to 3/4"));
        assert!(Shard::parse("0/0").is_err());
        assert!(Shard::parse("a/2").unwrap_err().contains("`a`"));
        assert!(Shard::parse("2").unwrap_err().contains("I/N"));
    }

    #[test]
    fn shards_split_the_runs_exactly() {
        let total = 10;
        let mut all: Vec<usize> = (0..3)
            .flat_map(|i| Shard::new(i, 3).unwrap().runs(total))
            .collect();
        all.sort_unstable();
        assert_eq!(all, (0..total).collect::<Vec<_>>());
        assert_eq!(Shard::new(2, 3).unwrap().runs(total), vec![2, 5, 8]);
        assert!(Shard::new(3, 4).unwrap().runs(2).is_empty());
    }

    #[test]
    fn batch_systems_give_the_shard() {
        let slurm = env(&[
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "8"),
        ]);
        assert_eq!(
            Shard::from_env(None, slurm),
            Ok(Some((Shard { index: 4, count: 8 }, ShardSource::Slurm)))
        );
        let stepped = env(&[
            ("SLURM_ARRAY_TASK_ID", "8"),
            ("SLURM_ARRAY_TASK_STEP", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(
            Shard::from_env(None, stepped).unwrap().unwrap().0,
            Shard { index: 2, count: 4 }
        );
        let k8s = env(&[("JOB_COMPLETION_INDEX", "3")]);
        assert_eq!(
            Shard::from_env(Some(5), &k8s),
            Ok(Some((
                Shard { index: 3, count: 5 },
                ShardSource::Kubernetes
            )))
        );
        assert!(Shard::from_env(None, &k8s)
            .unwrap_err()
            .contains("--shards"));
        for (id, step) in [("9", "4"), ("8", "0")] {
            let off = env(&[
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_STEP", step),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ]);
            assert!(
                Shard::from_env(None, off).unwrap_err().contains("STEP"),
                "id {id}, step {step}"
            );
        }
        let both = env(&[
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("JOB_COMPLETION_INDEX", "2"),
        ]);
        let refused = Shard::from_env(Some(4), both).unwrap_err();
        assert!(
            refused.contains("SLURM_ARRAY_TASK_ID") && refused.contains("JOB_COMPLETION_INDEX"),
            "{refused}"
        );
        assert_eq!(Shard::from_env(None, env(&[])), Ok(None));
        assert!(Shard::from_env(Some(2), env(&[])).is_err());
        let bad = env(&[
            ("SLURM_ARRAY_TASK_ID", "x"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
        ]);
        assert!(Shard::from_env(None, bad)
            .unwrap_err()
            .contains("SLURM_ARRAY_TASK_ID=x"));
    }
}
