//! Replaying trajectories in the Rerun viewer, behind a small trait so the interface does not
//! depend on `viz` and tests use a fake.
//!
//! [`VizReplay`] is the real implementation over `crate::viz`; [`NoReplay`] and [`FakeReplay`]
//! serve sets that cannot be recorded and the tests.
//!
//! The event loop calls `open_*` on a short-lived background thread, so an implementation may
//! record (slow) without blocking the terminal; `link` is called on the UI thread when a query
//! is shown and must be fast (no recording: return the path a recording has or will have).

use std::sync::{Arc, Mutex};

use crate::viz::{self, OpenOutcome, Recorder};

/// Opens recordings and names their files.
pub trait Replay: Send + Sync {
    /// Records (if needed) and opens one trajectory; returns a one-line status message.
    fn open_trajectory(&self, id: &str) -> String;
    /// Records (if needed) and opens the whole query on one timeline; returns a status message.
    fn open_query(&self, ids: &[String]) -> String;
    /// The link target (a `file://` URL) of a trajectory's recording, if there is one.
    fn link(&self, id: &str) -> Option<String>;
}

/// Replay through Rerun recordings made on demand in the cache folder.
pub struct VizReplay {
    recorder: Arc<Recorder>,
}

impl VizReplay {
    /// Wraps a recorder (build it once: it reads the set's motion file).
    pub fn new(recorder: Recorder) -> Self {
        VizReplay {
            recorder: Arc::new(recorder),
        }
    }

    fn open(&self, made: crate::Result<viz::Recording>) -> String {
        let recording = match made {
            Ok(r) => r,
            Err(e) => return format!("cannot make the recording: {e}"),
        };
        let note = recording
            .note
            .map(|n| format!(" ({n})"))
            .unwrap_or_default();
        match viz::open_in_viewer(&recording.path) {
            OpenOutcome::Spawned { pid } => format!(
                "opened {} in Rerun (pid {pid}){note}",
                recording.path.display()
            ),
            OpenOutcome::SentToRunningViewer => format!(
                "sent {} to the Rerun viewer already running{note}",
                recording.path.display()
            ),
            // The status line has one line: keep the message's first sentence-line.
            OpenOutcome::NoViewer { message } => {
                let first = message
                    .lines()
                    .next()
                    .unwrap_or("no Rerun viewer")
                    .to_string();
                format!("{first}{note}")
            }
        }
    }
}

impl Replay for VizReplay {
    fn open_trajectory(&self, id: &str) -> String {
        self.open(self.recorder.record_trajectory(id))
    }

    fn open_query(&self, ids: &[String]) -> String {
        self.open(self.recorder.record_query(ids))
    }

    fn link(&self, id: &str) -> Option<String> {
        let path = self.recorder.trajectory_cache_path(id).ok()?;
        if !path.exists() {
            // Make it in the background (tens of ms) so the link works by the time it is clicked.
            let recorder = Arc::clone(&self.recorder);
            let id = id.to_string();
            std::thread::Builder::new()
                .name("mixrank-record".into())
                .spawn(move || {
                    let _ = recorder.record_trajectory(&id);
                })
                .ok()?;
        }
        Some(viz::file_url(&path))
    }
}

/// No viewer (the set's motion could not be read): says why.
#[derive(Debug, Default, Clone)]
pub struct NoReplay {
    /// What stopped the replay, as the status line shows it.
    pub reason: String,
}

impl Replay for NoReplay {
    fn open_trajectory(&self, id: &str) -> String {
        format!("replay is off (trajectory {id}): {}", self.reason)
    }
    fn open_query(&self, ids: &[String]) -> String {
        format!(
            "replay is off ({} trajectories): {}",
            ids.len(),
            self.reason
        )
    }
    fn link(&self, _id: &str) -> Option<String> {
        None
    }
}

/// A fake for tests: records what was asked and answers with fixed messages and links.
#[derive(Debug, Default)]
pub struct FakeReplay {
    /// Every call, as `trajectory ID` or `query ID,ID,..`.
    pub calls: Mutex<Vec<String>>,
}

impl Replay for FakeReplay {
    fn open_trajectory(&self, id: &str) -> String {
        if let Ok(mut calls) = self.calls.lock() {
            calls.push(format!("trajectory {id}"));
        }
        format!("opened {id} in Rerun")
    }
    fn open_query(&self, ids: &[String]) -> String {
        if let Ok(mut calls) = self.calls.lock() {
            calls.push(format!("query {}", ids.join(",")));
        }
        format!("opened {} trajectories in Rerun", ids.len())
    }
    fn link(&self, id: &str) -> Option<String> {
        Some(format!("file:///tmp/mixrank-recordings/{id}.rrd"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A replay that is off says why, for one trajectory and for a query, and links nothing.
    #[test]
    fn no_replay_gives_its_reason() {
        let off = NoReplay {
            reason: "set/motion.json: no motion for trajectory 'ep5'".into(),
        };
        let one = off.open_trajectory("ep0");
        assert!(
            one.starts_with("replay is off (trajectory ep0): set/motion.json"),
            "{one}"
        );
        let all = off.open_query(&["a".into(), "b".into()]);
        assert!(
            all.contains("(2 trajectories)") && all.ends_with("'ep5'"),
            "{all}"
        );
        assert_eq!(off.link("ep0"), None);
    }
}
