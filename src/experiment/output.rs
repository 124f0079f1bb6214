//! What an experiment writes beside its `results.json`: the summary text (tables of final and
//! AUC values, t-tests, data efficiency) and the PNG figures it links to.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::simulate::{Metric, SimResults};
use super::stats::{format_p, mean, quantile, std_err, TTest};
use crate::plot::{line_chart_at, Series};
use crate::Result;

/// Collects the summary text and the files written.
pub struct Output {
    dir: PathBuf,
    /// The text of `summary.md` so far.
    pub summary: String,
    /// The files written so far, in writing order.
    pub files: Vec<PathBuf>,
}

impl Output {
    /// An empty summary for files in `dir`.
    pub fn new(dir: &Path) -> Self {
        Output {
            dir: dir.to_path_buf(),
            summary: String::new(),
            files: Vec::new(),
        }
    }

    /// A figure whose points sit at query counts 1, 2, ….
    pub fn figure(
        &mut self,
        series: Vec<Series>,
        file: &str,
        title: &str,
        y_label: &str,
    ) -> Result<()> {
        let n = series.iter().map(|s| s.center.len()).max().unwrap_or(1);
        let at: Vec<f64> = (1..n + 1).map(|x| x as f64).collect();
        self.figure_at(series, &at, file, title, y_label)
    }

    /// A figure whose points sit at the query counts `at`.
    pub fn figure_at(
        &mut self,
        series: Vec<Series>,
        at: &[f64],
        file: &str,
        title: &str,
        y_label: &str,
    ) -> Result<()> {
        let path = self.dir.join(file);
        line_chart_at(&path, title, "number of queries", y_label, at, &series)?;
        let _ = writeln!(self.summary, "\n![{title}]({file})\n");
        self.files.push(path);
        Ok(())
    }

    /// Mean ± s.e. curves of one metric, one series per arm.
    pub fn metric_figure(
        &mut self,
        results: &SimResults,
        metric: Metric,
        file: &str,
        title: &str,
        y_label: &str,
    ) -> Result<()> {
        let series = results
            .config
            .arms
            .iter()
            .enumerate()
            .map(|(i, arm)| {
                let c = &results.methods[&arm.name];
                let cols: Vec<Vec<f64>> = (0..results.config.queries)
                    .map(|t| c.column(metric, t))
                    .collect();
                let m: Vec<f64> = cols.iter().map(|v| mean(v)).collect();
                let se: Vec<f64> = cols.iter().map(|v| std_err(v)).collect();
                Series {
                    label: arm.name.clone(),
                    lower: m.iter().zip(&se).map(|(a, b)| a - b).collect(),
                    upper: m.iter().zip(&se).map(|(a, b)| a + b).collect(),
                    center: m,
                    dashed: false,
                    color: crate::plot::method_color(&arm.name, i),
                }
            })
            .collect();
        self.figure(series, file, title, y_label)
    }

    /// Mean ± s.e. figures of MSE and log-likelihood, `<prefix>_mse.png` and `<prefix>_ll.png`.
    pub fn mean_figures(&mut self, results: &SimResults, prefix: &str) -> Result<()> {
        let set = &results.config.dataset;
        self.metric_figure(
            results,
            Metric::Mse,
            &format!("{prefix}_mse.png"),
            &format!("MSE ({set}, mean ± s.e.)"),
            "MSE",
        )?;
        self.metric_figure(
            results,
            Metric::Ll,
            &format!("{prefix}_ll.png"),
            &format!("Log-likelihood ({set}, mean ± s.e.)"),
            "log-likelihood",
        )
    }

    /// Fig. 3's style: the median with its quartile band (solid) and the mean (dashed).
    pub fn quantile_figure(&mut self, results: &SimResults, file: &str, title: &str) -> Result<()> {
        let mut series = Vec::new();
        for (i, arm) in results.config.arms.iter().enumerate() {
            let c = &results.methods[&arm.name];
            let cols: Vec<Vec<f64>> = (0..results.config.queries)
                .map(|t| c.column(Metric::Mse, t))
                .collect();
            series.push(Series {
                label: format!("{} median (quartiles)", arm.name),
                center: cols.iter().map(|v| quantile(v, 0.5)).collect(),
                lower: cols.iter().map(|v| quantile(v, 0.25)).collect(),
                upper: cols.iter().map(|v| quantile(v, 0.75)).collect(),
                dashed: false,
                color: crate::plot::method_color(&arm.name, i),
            });
            let m: Vec<f64> = cols.iter().map(|v| mean(v)).collect();
            series.push(Series {
                label: format!("{} mean", arm.name),
                lower: m.clone(),
                upper: m.clone(),
                center: m,
                dashed: true,
                color: crate::plot::method_color(&arm.name, i),
            });
        }
        self.figure(series, file, title, "MSE")
    }

    /// The per-arm table of final and AUC values, the t-tests, and IG's data efficiency.
    pub fn curves_table(&mut self, results: &SimResults, efficiency: bool) {
        let s = &mut self.summary;
        let c = &results.config;
        let _ = writeln!(s, "Set `{}`, {}, {}, K = {}, true M = {}, seed {}. Mean ± s.e. over runs; AUC is the trapezoidal area over queries 1..{}.\n", c.dataset, crate::text::count(c.runs, "run"), crate::text::count(c.queries, "query"), c.query_size, c.true_modes, c.seed, c.queries);
        let _ = writeln!(s, "LL is the paper's log-likelihood (ln of the posterior-mean probability of the evaluation answers); LL m.o.l. the companion code's (the posterior mean of the log-probability).\n");
        let _ = writeln!(s, "| arm | learner M | final MSE | final LL | final LL m.o.l. | AUC MSE | AUC LL | AUC LL m.o.l. |\n| --- | --- | --- | --- | --- | --- | --- | --- |");
        let na = || "n/a".to_string();
        for (m, arm) in results.summaries().iter().zip(&c.arms) {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} |",
                m.method,
                arm.modes(),
                m.final_mse.map_or_else(na, |v| v.to_string()),
                m.final_ll,
                m.final_ll_mean_of_logs,
                m.auc_mse.map_or_else(na, |v| v.to_string()),
                m.auc_ll,
                m.auc_ll_mean_of_logs
            );
        }
        let _ = writeln!(
            s,
            "\n| paired t-test | AUC MSE p | AUC LL p | AUC LL m.o.l. p | final LL p |\n| --- | --- | --- | --- | --- |"
        );
        let fmt =
            |t: Option<TTest>| t.map_or_else(na, |t| format!("{} (t = {:.2})", format_p(t.p), t.t));
        for cmp in results.comparisons() {
            let _ = writeln!(
                s,
                "| {} vs {} | {} | {} | {} | {} |",
                cmp.reference,
                cmp.against,
                fmt(cmp.auc_mse),
                fmt(cmp.auc_ll),
                fmt(cmp.auc_ll_mean_of_logs),
                fmt(cmp.final_ll)
            );
        }
        if efficiency {
            if let Some(reference) = c.reference_arm() {
                let _ = writeln!(s, "\nData efficiency: queries {} needs to reach each other arm's final mean log-likelihood (after {} queries).\n", reference.name, c.queries);
                let _ = writeln!(
                    s,
                    "| against | queries needed | fewer queries |\n| --- | --- | --- |"
                );
                for arm in c.arms.iter().filter(|a| a.name != reference.name) {
                    match results.queries_to_match(&arm.name) {
                        Some(q) => {
                            let _ = writeln!(
                                s,
                                "| {} | {q:.1} | {:.0}% |",
                                arm.name,
                                100.0 * (1.0 - q / c.queries as f64)
                            );
                        }
                        None => {
                            let _ =
                                writeln!(s, "| {} | not reached in {} | — |", arm.name, c.queries);
                        }
                    }
                }
            }
        }
        s.push('\n');
    }
}
