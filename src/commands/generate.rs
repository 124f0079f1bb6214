//! `mixrank generate`: a shipped trajectory set made again.

use anyhow::{bail, Result};

use crate::cli::GenerateArgs;
use mixrank::dataset;

use super::out;

pub(super) fn generate_command(args: GenerateArgs) -> Result<()> {
    if args.check {
        if args.name != "lunar_lander" {
            bail!("--check is the LunarLander fidelity check; it needs `generate lunar_lander`");
        }
        let check = mixrank::sim::lunar_lander::check(args.episodes, args.seed);
        out!(
            "{}",
            serde_json::json!({
                "episodes": check.episodes,
                "heuristic_mean_return": check.mean_return,
                "heuristic_success_rate": check.success_rate,
            })
        );
        return Ok(());
    }
    let started = std::time::Instant::now();
    let generated = dataset::bundle::generate(&args.name, args.seed)?;
    let dir = match args.out {
        Some(out) => {
            mixrank::fsutil::check_replaceable_set(&out, args.force)?;
            out
        }
        None => dataset::bundled_dir().join(&args.name),
    };
    // Read back through the one loader before it replaces anything, so what was written is
    // known to load.
    mixrank::fsutil::replace_folder(&dir, |tmp| {
        dataset::bundle::write(tmp, &generated)?;
        dataset::load_path(tmp)?.motion()?;
        Ok(())
    })?;
    let set = dataset::load_path(&dir)?;
    eprintln!(
        "wrote {} ({} trajectories) in {:.1} s",
        dir.display(),
        set.len(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
