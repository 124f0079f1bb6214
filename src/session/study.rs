//! The paper's user-study protocol (Sec. 6, Fig. 6): 15 information-gain and 15 random queries
//! in a shuffled order, each method learning only from its own answers, then 10 random
//! evaluation queries; reported is the log-likelihood of the evaluation rankings under each
//! method's posterior after 1..15 of its queries.

use std::path::Path;

use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use crate::engine::Engine;
use crate::model::{ln_mixture, ln_sum_exp, Answer, Features};
use crate::query::Method;
use crate::{rng, Error, Result};

use super::format::{Role, SessionConfig};

/// Learning queries per method.
pub const PER_METHOD: usize = 15;
/// Evaluation queries at the end.
pub const EVAL: usize = 10;

const SCHEDULE_SALT: u64 = 0x5747_D1E5_0000_0002;
const EVAL_SALT: u64 = 0xE7A1_0000_0000_0003;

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

/// Scores the evaluation answers under each method's posterior after 1..=n of its answers:
/// the mean over evaluation rankings x of ln E_{θ ~ P(θ | D_t)} P(x | Q, θ).
pub fn evaluate(
    features: &std::sync::Arc<Features>,
    config: &SessionConfig,
    answers: &[(Role, Answer)],
    cancelled: &dyn Fn() -> bool,
) -> Result<Option<StudyResult>> {
    let eval: Vec<&Answer> = answers
        .iter()
        .filter(|(r, _)| *r == Role::Eval)
        .map(|(_, a)| a)
        .collect();
    let mut curves = Vec::new();
    for (m, (role, method)) in [(Role::Ig, Method::InfoGain), (Role::Random, Method::Random)]
        .into_iter()
        .enumerate()
    {
        let own: Vec<&Answer> = answers
            .iter()
            .filter(|(r, _)| *r == role)
            .map(|(_, a)| a)
            .collect();
        let mut engine = Engine::new(features.clone(), config.engine.clone())?;
        let mut curve = Vec::new();
        for (t, answer) in own.iter().enumerate() {
            if cancelled() {
                return Ok(None);
            }
            engine.add_answer((*answer).clone())?;
            let mut rng = rng::derive(config.seed ^ EVAL_SALT, (m * 1000 + t) as u64);
            let posterior = engine.update_posterior(&mut rng);
            let n = posterior.samples.len().max(1) as f64;
            let mut total = 0.0;
            for x in &eval {
                let terms: Vec<f64> = posterior
                    .samples
                    .iter()
                    .map(|s| ln_mixture(s, features, x))
                    .collect();
                total += ln_sum_exp(&terms) - n.ln();
            }
            curve.push(total / eval.len().max(1) as f64);
        }
        curves.push(StudyCurve {
            method,
            ln_likelihood: curve,
        });
    }
    Ok(Some(StudyResult {
        eval_queries: eval.len(),
        samples: config.engine.mh.chains,
        curves,
    }))
}

/// The result as a text table: one row per number of queries, one column per method.
pub fn table(result: &StudyResult) -> String {
    use std::fmt::Write as _;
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

/// Font files tried for the plot's text, in order.
const FONTS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/Library/Fonts/Arial.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// Writes the curves as a PNG. Text (title, axis labels) needs a system font; without one the
/// plot has axes and curves only, and the returned note says so.
pub fn plot(result: &StudyResult, path: &Path) -> Result<Option<String>> {
    use plotters::prelude::*;
    let font = FONTS
        .iter()
        .find_map(|p| std::fs::read(p).ok())
        .map(|bytes| {
            // plotters keeps fonts for the life of the process; one leak per plot is fine.
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok()
        })
        .unwrap_or(false);
    let err = |e: &dyn std::fmt::Display| Error::data(path, format!("cannot draw the plot: {e}"));
    let values: Vec<f64> = result
        .curves
        .iter()
        .flat_map(|c| c.ln_likelihood.iter().copied())
        .filter(|v| v.is_finite())
        .collect();
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let (lo, hi) = if lo.is_finite() && hi > lo {
        (lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
    } else if lo.is_finite() {
        (lo - 1.0, lo + 1.0)
    } else {
        (-1.0, 0.0)
    };
    let n = result
        .curves
        .iter()
        .map(|c| c.ln_likelihood.len())
        .max()
        .unwrap_or(1)
        .max(2);
    let root = BitMapBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut builder = ChartBuilder::on(&root);
    builder.margin(20);
    if font {
        builder
            .caption(
                "Study: log-likelihood of evaluation rankings",
                ("sans-serif", 22),
            )
            .x_label_area_size(40)
            .y_label_area_size(60);
    }
    let mut chart = builder
        .build_cartesian_2d(1f64..n as f64, lo..hi)
        .map_err(|e| err(&e))?;
    let mut mesh = chart.configure_mesh();
    if font {
        mesh.x_desc("queries of the method")
            .y_desc("log-likelihood");
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(|e| err(&e))?;
    let colors = [
        RGBColor(200, 60, 40),
        RGBColor(40, 90, 200),
        RGBColor(40, 150, 60),
    ];
    for (c, curve) in result.curves.iter().enumerate() {
        let color = colors[c % colors.len()];
        let points: Vec<(f64, f64)> = curve
            .ln_likelihood
            .iter()
            .enumerate()
            .map(|(t, &v)| ((t + 1) as f64, v))
            .collect();
        let series = chart
            .draw_series(LineSeries::new(points, color.stroke_width(2)))
            .map_err(|e| err(&e))?;
        if font {
            let label = curve.method.name().to_string();
            series
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
    }
    if font {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok((!font).then(|| {
        "no system font found: the plot has axes and curves only (red = ig, blue = random)"
            .to_string()
    }))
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
