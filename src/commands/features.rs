//! `mixrank features`: a set's feature table recomputed from its motion by a spec.

use anyhow::{bail, Result};

use crate::cli::FeaturesArgs;
use mixrank::dataset;
use mixrank::fsutil::{check_not_an_input, check_writable_file, write_atomic};

use super::refuse_writing_over_the_set;

pub(super) fn features_command(mut args: FeaturesArgs) -> Result<()> {
    // A bundled set may be named like everywhere else (`--dataset reach`), by the same rule.
    if let Some(bundled) = dataset::bundled_folder(&args.dataset.to_string_lossy())? {
        args.dataset = bundled;
    }
    if args.dataset.is_file() {
        // A file of a set folder (its manifest, motion or table): the folder is what to give.
        if let Some(folder) = args
            .dataset
            .parent()
            .filter(|d| d.join("manifest.json").is_file())
        {
            let folder = if folder.as_os_str().is_empty() {
                std::path::Path::new(".")
            } else {
                folder
            };
            bail!(
                "{}: a file of the set folder {}; give the folder: `mixrank features --dataset {}`",
                args.dataset.display(),
                folder.display(),
                mixrank::text::shell_word(&folder.display().to_string())
            );
        }
        // A single-file set (CSV or JSON) has features and no motion to compute them from.
        bail!(
            "{}: a single-file set holds only its feature table, no motion to recompute \
             features from; `mixrank features` works on a set folder with a motion file (an \
             imported LeRobot or Minari set, a bundled one)",
            args.dataset.display()
        );
    }
    let spec_path = args
        .spec
        .clone()
        .unwrap_or_else(|| args.dataset.join(dataset::feature_spec::SPEC_FILE));
    if !spec_path.is_file() {
        if args.spec.is_some() {
            bail!(
                "{}: the feature spec given by --spec is not a file",
                spec_path.display()
            );
        }
        bail!(
            "{}: no feature spec (pass --spec FILE; the README's \"Your own data\" documents the format)",
            spec_path.display()
        );
    }
    let recomputed = dataset::feature_spec::recompute(&args.dataset, &spec_path)?;
    let spec = &recomputed.spec;
    let spec_dir = spec_path.parent().unwrap_or(std::path::Path::new("."));
    // What the table was computed from: the spec and the CSV of extra columns it names.
    let mut inputs = vec![spec_path.clone()];
    inputs.extend(
        spec.extra_columns
            .as_ref()
            .map(|p| dataset::generic::media_path(spec_dir, p)),
    );
    let table = &recomputed.set;
    for note in &recomputed.notes {
        eprintln!("note: {}", mixrank::text::escape_control(note));
    }
    match &args.out {
        Some(out) => {
            if !out.extension().is_some_and(|e| e == "csv" || e == "json") {
                bail!(
                    "{}: --out writes a feature table as TABLE.json or TABLE.csv; name a file \
                     ending in one of those",
                    out.display()
                );
            }
            refuse_writing_over_the_set("--out", out, &args.dataset)?;
            check_not_an_input("--out", out, &inputs)?;
            let bytes = if out.extension().is_some_and(|e| e == "csv") {
                table.to_csv().into_bytes()
            } else {
                let mut v = serde_json::to_vec_pretty(&table.to_json())?;
                v.push(b'\n');
                v
            };
            check_writable_file(out)?;
            write_atomic(out, &bytes)?;
            eprintln!(
                "wrote {} ({} trajectories, {})",
                out.display(),
                table.len(),
                mixrank::text::count(table.dim(), "feature")
            );
        }
        None => {
            // The set's own spec is the one its table came from: settled (its CSV copied
            // beside the set, which may refuse) before anything of the set is replaced.
            let own = args.dataset.join(dataset::feature_spec::SPEC_FILE);
            let same = std::fs::canonicalize(&spec_path).ok() == std::fs::canonicalize(&own).ok();
            // Table, manifest, spec and CSV change together: a kill or a full disk midway
            // leaves the set as it was, never a table that its manifest does not describe.
            let inside = super::working_inside(&args.dataset);
            // The CSV the set's spec named until now, to tell the user when it falls out of use.
            let earlier_csv = dataset::feature_spec::FeatureSpec::read(&own)
                .ok()
                .and_then(|s| s.extra_columns);
            mixrank::fsutil::update_folder(&args.dataset, |copy| {
                let settled = if same {
                    None
                } else {
                    Some(spec.settle_into(spec_dir, copy)?)
                };
                dataset::bundle::write_table(copy, table, &recomputed.notes)?;
                if let Some(settled) = settled {
                    // A TOML spec that settling left as it was is kept word for word, its
                    // comments with it; one whose CSV path changed (or a JSON one) is written
                    // afresh.
                    let toml = spec_path
                        .extension()
                        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
                    let text = match std::fs::read_to_string(&spec_path) {
                        Ok(text) if toml && settled == *spec => text,
                        _ => settled.to_toml()?,
                    };
                    write_atomic(
                        &copy.join(dataset::feature_spec::SPEC_FILE),
                        text.as_bytes(),
                    )?;
                }
                Ok(())
            })?;
            if inside {
                super::note_replaced_around_the_shell(&args.dataset);
            }
            let now_csv = dataset::feature_spec::FeatureSpec::read(&own)
                .ok()
                .and_then(|s| s.extra_columns);
            if let Some(earlier) = earlier_csv.filter(|e| Some(e) != now_csv.as_ref()) {
                let left = args.dataset.join(&earlier);
                if left.is_file() {
                    // Never deleted here: it may be the user's own file.
                    eprintln!(
                        "note: {} is no longer named by the set's spec; delete it if nothing \
                         else uses it",
                        left.display()
                    );
                }
            }
            if table.content_hash() != recomputed.previous_hash {
                eprintln!(
                    "note: the features changed, so sessions recorded on this set before now \
                     are refused with it until moved onto the new features: `mixrank rebase \
                     --sessions FILE...`"
                );
            }
            eprintln!(
                "updated {} ({} trajectories, {} from {})",
                args.dataset.display(),
                table.len(),
                mixrank::text::count(table.dim(), "feature"),
                spec_path.display()
            );
        }
    }
    Ok(())
}
