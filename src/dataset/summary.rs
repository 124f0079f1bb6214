//! The text of `mixrank datasets show`: what a set holds, with each feature's statistics.

use super::Dataset;
use crate::experiment::stats::quantile;

/// A statistic in an 11-character column: four decimals, or scientific notation where that
/// would not fit.
fn table_number(v: f64) -> String {
    let fixed = format!("{v:.4}");
    if fixed.len() <= 11 {
        fixed
    } else {
        format!("{v:.4e}")
    }
}

/// The text of `mixrank datasets show`: size, source, description, instructions, each
/// feature's statistics, and the motion file.
pub fn summary(set: &Dataset) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} ({} items, {})",
        set.name,
        set.len(),
        crate::text::count(set.dim(), "feature")
    );
    let _ = writeln!(s, "source: {}", set.source.display());
    if !set.description.is_empty() {
        let _ = writeln!(s, "\n{}", set.description.trim_end());
    }
    if !set.instructions.is_empty() {
        let _ = writeln!(s, "\ninstructions:");
        for i in &set.instructions {
            let _ = writeln!(s, "  {:>4.0}%  {}", i.probability * 100.0, i.text);
        }
    }
    // The name column fits the longest name (imported names such as
    // `observation.state.shoulder.final` run long), so the numbers stay in line; a name longer
    // than any screen is printed whole and pushes its own line's numbers along.
    let width = set
        .feature_names
        .iter()
        .map(|n| crate::text::display_width(&crate::text::escape_control(n)))
        .max()
        .unwrap_or(0)
        .clamp(26, 96);
    let _ = writeln!(
        s,
        "\n{:<width$} {:>11} {:>11} {:>11} {:>11} {:>11}",
        "feature", "mean", "std", "min", "median", "max"
    );
    // The model's own statistics, which stay finite for values near the largest double. The
    // std is the one the model z-scores by (over the n items, not n − 1), so the σ the
    // annotator shows beside a value reads off this table.
    let stats = set.standardizer();
    for (f, name) in set.feature_names.iter().enumerate() {
        let col: Vec<f64> = set.trajectories.iter().map(|t| t.features[f]).collect();
        let name = crate::text::escape_control(name);
        let _ = writeln!(
            s,
            "{} {:>11} {:>11} {:>11} {:>11} {:>11}",
            crate::text::pad_to_width(&name, width),
            table_number(stats.mean[f]),
            table_number(stats.std[f]),
            table_number(quantile(&col, 0.0)),
            table_number(quantile(&col, 0.5)),
            table_number(quantile(&col, 1.0))
        );
    }
    // Read and checked here, as replaying reads it, so a broken file shows now rather than at
    // the first replay.
    let motion = match (&set.motion_path, set.motion_and_missing()) {
        (None, _) => "motion: none (items can be shown as points only)".into(),
        (Some(p), Ok((_, missing))) if missing.is_empty() => format!("motion: {}", p.display()),
        (Some(p), Ok((_, missing))) => format!(
            "motion: {} (media files of {} are missing; replays leave them out)",
            p.display(),
            crate::text::count(missing.len(), "trajectory")
        ),
        // The error names the file.
        (Some(_), Err(e)) => format!("motion: cannot be replayed: {e}"),
    };
    let _ = writeln!(s, "\n{motion}");
    s
}
