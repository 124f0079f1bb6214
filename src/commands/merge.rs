//! `mixrank merge`: the parts of a sharded sweep joined into what one machine would write.

use anyhow::{bail, Context, Result};

use crate::cli::MergeArgs;
use mixrank::experiment::paper::{self, ExperimentPart};
use mixrank::experiment::part::{read_part, Part};
use mixrank::experiment::SimResults;
use mixrank::fsutil::{check_writable_file, check_writable_folder, folder_of};

use super::simulate::{is_simulation_result, write_simulation};
use super::{out, out_text};

pub(super) fn merge_command(args: MergeArgs) -> Result<()> {
    // Writing over a part would lose it (and a second merge would read the merge as a part).
    let out = std::fs::canonicalize(&args.out).ok();
    if let Some(part) = args
        .parts
        .iter()
        .find(|p| out.is_some() && std::fs::canonicalize(p).ok() == out)
    {
        bail!(
            "{}: OUT is one of the parts; name a new file or folder to merge into",
            part.display()
        );
    }
    let mut simulations = Vec::new();
    let mut experiments: Vec<(std::path::PathBuf, ExperimentPart)> = Vec::new();
    for path in &args.parts {
        match read_part(path)? {
            Part::Simulation(part) => simulations.push((path.clone(), part)),
            Part::Experiment(part) => experiments.push((path.clone(), part)),
        }
    }
    if !simulations.is_empty() && !experiments.is_empty() {
        bail!("the parts mix `simulate` and `experiment` parts: merge each kind on its own");
    }
    if !simulations.is_empty() {
        // As `simulate --out`: a results JSON, written over an earlier one at most.
        if args.out.extension().is_none_or(|e| e != "json") {
            bail!(
                "{}: OUT of `simulate` parts is a results JSON; name a file ending in .json",
                args.out.display()
            );
        }
        if args.out.is_file() && !is_simulation_result(&args.out) {
            bail!(
                "{}: exists and is not a `simulate` or `merge` result, which merging would \
                 replace; name a new file",
                args.out.display()
            );
        }
        check_writable_file(&args.out)?;
        let results = SimResults::merge(simulations)?;
        out_text!("{}", results.table());
        return write_simulation(&results, &args.out);
    }
    let mut names: Vec<String> = experiments
        .iter()
        .map(|(_, p)| p.experiment.clone())
        .collect();
    names.sort();
    names.dedup();
    if args.out.is_file() || args.out.join("manifest.json").is_file() {
        bail!(
            "{}: OUT of `experiment` parts is a folder of results, and this is a file or a \
             trajectory set; name a new folder",
            args.out.display()
        );
    }
    // Every experiment is merged into a copy of OUT made beside it (hard links of what OUT
    // already holds), which then replaces OUT: a part missing from any of them, a full disk
    // or a kill leaves OUT as it was, never half merged (nor created empty).
    check_writable_folder(folder_of(&args.out))?;
    let mut staged: Vec<(String, mixrank::experiment::paper::Written)> = Vec::new();
    let mut staging_root = std::path::PathBuf::new();
    let mut merging = String::new();
    let merge_into = |root: &std::path::Path| -> mixrank::Result<()> {
        staging_root = root.to_path_buf();
        for name in &names {
            merging.clone_from(name);
            let out = if names.len() == 1 {
                root.to_path_buf()
            } else {
                root.join(name)
            };
            mixrank::fsutil::check_writable_folder(&out)?;
            let parts: Vec<_> = experiments
                .iter()
                .filter(|(_, p)| &p.experiment == name)
                .cloned()
                .collect();
            let written = paper::Experiment::merge(parts, &out)?;
            staged.push((name.clone(), written));
        }
        Ok(())
    };
    let merged = if args.out.is_dir() {
        mixrank::fsutil::update_folder(&args.out, merge_into)
    } else {
        mixrank::fsutil::replace_folder(&args.out, merge_into)
    };
    merged.with_context(|| {
        format!(
            "experiment {merging}: nothing was written ({} is as it was)",
            args.out.display()
        )
    })?;
    for (name, written) in staged {
        let files: Vec<String> = written
            .files
            .iter()
            .map(|file| {
                let relative = file.strip_prefix(&staging_root).unwrap_or(file);
                args.out.join(relative).display().to_string()
            })
            .collect();
        out!("{}", written.summary);
        eprintln!("{name}: merged; wrote {}", files.join(", "));
    }
    Ok(())
}
