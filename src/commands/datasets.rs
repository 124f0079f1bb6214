//! `mixrank datasets`: the sets found, one described, one exported.

use anyhow::{bail, Result};

use crate::cli::{DatasetsAction, DatasetsArgs};
use mixrank::dataset::{self, Dataset};
use mixrank::experiment::stats::quantile;
use mixrank::fsutil::{check_writable_file, write_atomic};

use super::{out, out_text, refuse_writing_over_the_set};

pub(super) fn datasets_command(args: DatasetsArgs) -> Result<()> {
    match args.action {
        None | Some(DatasetsAction::List) => {
            // A mistyped folder in the variable would otherwise be passed over unseen.
            let dirs = dataset::bundled_dirs();
            // The last is this checkout's own `trajectories/`.
            for dir in &dirs[..dirs.len() - 1] {
                if !dir.is_dir() {
                    eprintln!(
                        "note: {} (from MIXRANK_TRAJECTORIES) is not a folder; no sets are \
                         found there",
                        dir.display()
                    );
                }
            }
            let names = dataset::bundled_names();
            if names.is_empty() {
                let dirs: Vec<String> = dataset::bundled_dirs()
                    .iter()
                    .map(|d| d.display().to_string())
                    .collect();
                out!("no bundled sets under {}", dirs.join(", "));
            }
            out!(
                "{:<14} {:>6} {:>9}  description",
                "name",
                "items",
                "features"
            );
            // The name to type is the folder's; a copied folder keeps its manifest's name.
            let mut unreadable = 0;
            for name in names {
                // One broken set is flagged in its row; the others are still listed.
                let set = match dataset::load_bundled(&name) {
                    Ok(set) => set,
                    Err(e) => {
                        unreadable += 1;
                        out!("{name:<14} {:>6} {:>9}  cannot be read: {e}", "-", "-");
                        continue;
                    }
                };
                let first_line = set.description.lines().next().unwrap_or("");
                let manifest = if set.name == name {
                    String::new()
                } else {
                    format!("(its manifest names it `{}`) ", set.name)
                };
                out!(
                    "{:<14} {:>6} {:>9}  {manifest}{}",
                    name,
                    set.len(),
                    set.dim(),
                    first_line
                );
            }
            if unreadable > 0 {
                bail!("{unreadable} of the sets listed cannot be read (see their rows)");
            }
            Ok(())
        }
        Some(DatasetsAction::Show { name }) => {
            let set = dataset::load(&name)?;
            out_text!("{}", describe(&set));
            Ok(())
        }
        Some(DatasetsAction::Export { name, out }) => {
            if let Some(path) = out
                .as_ref()
                .filter(|p| p.extension().is_none_or(|e| e != "json"))
            {
                bail!(
                    "{}: --out writes the single-file JSON set format; name a file ending in .json",
                    path.display()
                );
            }
            let set = dataset::load(&name)?;
            if let Some(path) = &out {
                refuse_writing_over_the_set("--out", path, &set.source)?;
                check_writable_file(path)?;
            }
            let json = serde_json::to_vec_pretty(&set.to_json())?;
            match out {
                Some(path) => {
                    write_atomic(&path, &json)?;
                    eprintln!("wrote {} ({} trajectories)", path.display(), set.len());
                }
                None => out!("{}", String::from_utf8_lossy(&json)),
            }
            Ok(())
        }
    }
}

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

/// The text of `mixrank datasets show`.
pub fn describe(set: &Dataset) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} ({} items, {})",
        set.name,
        set.len(),
        mixrank::text::count(set.dim(), "feature")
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
        .map(|n| mixrank::text::escape_control(n).chars().count())
        .max()
        .unwrap_or(0)
        .clamp(26, 96);
    let _ = writeln!(
        s,
        "\n{:<width$} {:>11} {:>11} {:>11} {:>11} {:>11}",
        "feature", "mean", "std", "min", "median", "max"
    );
    // The model's own statistics, which stay finite for values near the largest double; the
    // table gives the sample standard deviation (the model z-scores by the population one).
    let stats = set.standardizer();
    let n = set.len() as f64;
    let sample = if n > 1.0 { (n / (n - 1.0)).sqrt() } else { 0.0 };
    for (f, name) in set.feature_names.iter().enumerate() {
        let col: Vec<f64> = set.trajectories.iter().map(|t| t.features[f]).collect();
        let name = mixrank::text::escape_control(name);
        let _ = writeln!(
            s,
            "{:<width$} {:>11} {:>11} {:>11} {:>11} {:>11}",
            name,
            table_number(stats.mean[f]),
            table_number(stats.std[f] * sample),
            table_number(quantile(&col, 0.0)),
            table_number(quantile(&col, 0.5)),
            table_number(quantile(&col, 1.0))
        );
    }
    let motion = match &set.motion_path {
        Some(p) => format!("motion: {}", p.display()),
        None => "motion: none (items can be shown as points only)".into(),
    };
    let _ = writeln!(s, "\n{motion}");
    s
}
