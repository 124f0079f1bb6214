//! `mixrank record`: a Rerun recording of trajectories, opened in the viewer.

use std::sync::Arc;

use anyhow::{bail, Context, Result};

use crate::cli::RecordArgs;
use mixrank::dataset;
use mixrank::fsutil::{check_writable_file, write_atomic};

use super::refuse_writing_over_the_set;

pub(super) fn record_command(args: RecordArgs) -> Result<()> {
    use mixrank::viz::{self, OpenOutcome, Recorder};
    if let Some(out) = &args.out {
        // The viewer opens a recording by its name's ending.
        if out.extension().is_none_or(|e| e != "rrd") {
            bail!(
                "{}: --out writes a Rerun recording, which the viewer opens as FILE.rrd; name a \
                 file ending in .rrd",
                out.display()
            );
        }
        check_writable_file(out)?;
    }
    let set = Arc::new(dataset::load(&args.set.dataset)?);
    if let Some(out) = &args.out {
        refuse_writing_over_the_set("--out", out, &set.source)?;
    }
    let loaded = std::time::Instant::now();
    let recorder = Recorder::new(set, args.cache_dir.clone())?;
    let motion_s = loaded.elapsed().as_secs_f64();
    let started = std::time::Instant::now();
    let (recording, cached, what) = match (&args.id, &args.query) {
        (Some(id), None) => {
            let cached = recorder.trajectory_cache_path(id)?.is_file();
            (
                recorder.record_trajectory(id)?,
                cached,
                format!("trajectory `{id}`"),
            )
        }
        (None, Some(ids)) => {
            let ids: Vec<String> = ids.iter().map(|s| s.trim().to_string()).collect();
            if ids.iter().any(String::is_empty) {
                // `a,,b` is a typo, not a query of two.
                bail!(
                    "--query {}: an id is empty; give ids separated by single commas",
                    ids.join(",")
                );
            }
            let cached = recorder.query_cache_path(&ids)?.is_file();
            let what = format!("query of {} ({})", ids.len(), ids.join(", "));
            (recorder.record_query(&ids)?, cached, what)
        }
        _ => bail!("give exactly one of --id or --query"),
    };
    let made_ms = started.elapsed().as_secs_f64() * 1e3;
    if let Some(note) = &recording.note {
        eprintln!("note: {}", mixrank::text::escape_control(note));
    }
    let path = match &args.out {
        Some(out) => {
            let bytes = std::fs::read(&recording.path)
                .with_context(|| format!("cannot read {}", recording.path.display()))?;
            write_atomic(out, &bytes)?;
            out.clone()
        }
        None => recording.path.clone(),
    };
    let text = mixrank::text::escape_control(&path.display().to_string()).into_owned();
    let shown = if viz::terminal_supports_hyperlinks() {
        viz::hyperlink(&path, &text)
    } else {
        text
    };
    let how = if cached {
        format!("reused from the cache in {made_ms:.0} ms")
    } else {
        format!("made in {made_ms:.0} ms")
    };
    // Written as it is: a hyperlink is an escape sequence (the path was escaped inside it).
    {
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), "{shown}")?;
    }
    eprintln!(
        "{} of `{}`: {how} (set and motion loaded in {motion_s:.2} s)",
        mixrank::text::escape_control(&what),
        mixrank::text::escape_control(&recorder.dataset().name)
    );
    if args.open {
        match viz::open_in_viewer(&path) {
            OpenOutcome::Spawned { pid } => eprintln!("opened in the Rerun viewer (pid {pid})"),
            OpenOutcome::SentToRunningViewer => {
                eprintln!("sent to the Rerun viewer already running")
            }
            OpenOutcome::NoViewer { message } => eprintln!("{message}"),
        }
    }
    Ok(())
}
