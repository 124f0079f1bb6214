//! A study result for people: a text table (`mixrank report`, the TUI) and a PNG of its curves.

use std::fmt::Write as _;
use std::path::Path;

use super::protocol::StudyResult;
use crate::plot::{line_chart, Series};
use crate::Result;

/// The result as a text table: one row per number of queries, one column per method.
pub fn table(result: &StudyResult) -> String {
    let mut s = String::new();
    if result.eval_queries == 0 {
        // The mean over no rankings would print as 0, the best possible score.
        let _ = writeln!(
            s,
            "no evaluation ranking to score the learners on: every evaluation query was skipped"
        );
        return s;
    }
    let _ = writeln!(
        s,
        "ln-likelihood of {} evaluation rankings, mean of ln E_post P(x|Q,θ) (higher is better)",
        result.eval_queries
    );
    let _ = write!(s, "{:>8}", "queries");
    for c in &result.curves {
        let _ = write!(s, " {:>10}", c.method.name());
    }
    let _ = writeln!(s);
    let rows = result
        .curves
        .iter()
        .map(|c| c.ln_likelihood.len())
        .max()
        .unwrap_or(0);
    for t in 0..rows {
        let _ = write!(s, "{:>8}", t + 1);
        for c in &result.curves {
            match c.ln_likelihood.get(t) {
                Some(v) => {
                    let _ = write!(s, " {v:>10.4}");
                }
                None => {
                    let _ = write!(s, " {:>10}", "-");
                }
            }
        }
        let _ = writeln!(s);
    }
    for c in &result.curves {
        if !c.skipped.is_empty() {
            let listed: Vec<String> = c.skipped.iter().map(usize::to_string).collect();
            let _ = writeln!(
                s,
                "{}: queries {} of its {} were skipped (no answer, so those rows differ from \
                 the row before by sampling alone)",
                c.method.name(),
                listed.join(", "),
                c.ln_likelihood.len()
            );
        }
    }
    s
}

/// Writes the curves (one line per method) as a PNG.
pub fn plot(result: &StudyResult, path: &Path) -> Result<()> {
    if result.eval_queries == 0 {
        return Err(crate::Error::data(
            path,
            "not drawn: every evaluation query of the study was skipped, so there is nothing \
             to score",
        ));
    }
    let series: Vec<Series> = result
        .curves
        .iter()
        .enumerate()
        .map(|(i, c)| Series {
            label: c.method.name().to_string(),
            center: c.ln_likelihood.clone(),
            lower: c.ln_likelihood.clone(),
            upper: c.ln_likelihood.clone(),
            dashed: false,
            color: crate::plot::method_color(c.method.name(), i),
        })
        .collect();
    line_chart(
        path,
        "Study: log-likelihood of evaluation rankings",
        "queries of the method",
        "log-likelihood",
        &series,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::query::Method;
    use crate::session::protocol::StudyCurve;

    #[test]
    fn a_study_with_no_evaluation_ranking_scores_nothing() {
        // What the learners compute when every evaluation query was skipped: means over none.
        let result = StudyResult {
            eval_queries: 0,
            samples: 100,
            curves: vec![StudyCurve {
                method: Method::InfoGain,
                ln_likelihood: vec![0.0; 15],
                skipped: Vec::new(),
            }],
        };
        let text = table(&result);
        assert!(
            text.contains("every evaluation query was skipped"),
            "{text}"
        );
        assert!(!text.contains("0.0000"), "{text}");
        let path = std::env::temp_dir().join(format!("mixrank-no-eval-{}.png", std::process::id()));
        assert!(plot(&result, &path).is_err());
        assert!(!path.exists());
    }

    /// Skipped learning queries are named under the table: their rows carry no answer.
    #[test]
    fn skipped_learning_queries_are_named() {
        let result = StudyResult {
            eval_queries: 10,
            samples: 100,
            curves: vec![StudyCurve {
                method: Method::InfoGain,
                ln_likelihood: vec![-7.0; 15],
                skipped: vec![1, 2, 5],
            }],
        };
        let text = table(&result);
        assert!(
            text.contains("ig: queries 1, 2, 5 of its 15 were skipped"),
            "{text}"
        );
    }
}
