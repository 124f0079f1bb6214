//! `mixrank import`: a LeRobot or Minari dataset made into a set folder.

use anyhow::{bail, Result};

use crate::cli::{ImportArgs, ImportFormat};

use super::dataset_arg;

pub(super) fn import_command(args: ImportArgs) -> Result<()> {
    use mixrank::import;
    let started = std::time::Instant::now();
    // Before the reading, which can take a while.
    mixrank::fsutil::check_names_a_folder(&args.out)?;
    let imported = match args.format {
        ImportFormat::Lerobot => {
            if args.fps.is_some() {
                bail!("--fps is for Minari; a LeRobot dataset has its own rate in meta/info.json");
            }
            import::lerobot::read(&args.path, args.episodes.as_ref())?
        }
        ImportFormat::Minari => import::minari::read(&args.path, args.episodes.as_ref(), args.fps)?,
    };
    let read_s = started.elapsed().as_secs_f64();
    let summary = import::write_set(imported, args.spec.as_deref(), &args.out, args.force)?;
    for note in &summary.notes {
        eprintln!("note: {}", mixrank::text::escape_control(note));
    }
    eprintln!(
        "wrote {} ({} trajectories, {}) in {:.2} s (reading {:.2} s)\n\
         features from {}: edit it and run `mixrank features --dataset {}` to recompute\n\
         next: mixrank annotate --dataset {}{}",
        summary.out.display(),
        summary.trajectories,
        mixrank::text::count(summary.feature_names.len(), "feature"),
        started.elapsed().as_secs_f64(),
        read_s,
        summary.spec.display(),
        mixrank::text::shell_word(&dataset_arg(&summary.out)),
        mixrank::text::shell_word(&dataset_arg(&summary.out)),
        // A query of the default 6 needs 6 trajectories.
        if summary.trajectories < 6 {
            format!(" --query-size {}", summary.trajectories)
        } else {
            String::new()
        },
    );
    Ok(())
}
