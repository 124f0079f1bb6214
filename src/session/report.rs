//! A study result for people: a text table (`mixrank report`, the TUI) and a PNG of its curves.

use std::fmt::Write as _;
use std::path::Path;

use super::protocol::StudyResult;
use crate::plot::{line_chart, Series};
use crate::Result;

/// The result as a text table: one row per number of queries, one column per method.
pub fn table(result: &StudyResult) -> String {
    let mut s = String::new();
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
    s
}

/// Writes the curves (one line per method) as a PNG.
pub fn plot(result: &StudyResult, path: &Path) -> Result<()> {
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
            color: i,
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
