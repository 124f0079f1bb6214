//! `mixrank datasets`: the sets found, one described, one exported.

use anyhow::{bail, Result};

use crate::cli::{DatasetsAction, DatasetsArgs};
use mixrank::dataset;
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
                        out!(
                            "{} {:>6} {:>9}  cannot be read: {e}",
                            mixrank::text::pad_to_width(&name, 14),
                            "-",
                            "-"
                        );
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
                    "{} {:>6} {:>9}  {manifest}{}",
                    mixrank::text::pad_to_width(&name, 14),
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
            out_text!("{}", dataset::summary::summary(&set));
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
