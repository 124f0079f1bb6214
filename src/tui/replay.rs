//! Replaying trajectories in the Rerun viewer, behind a small trait so the interface does not
//! depend on `viz` and tests use a fake.
//!
//! THE ONE PLACE for the real implementation over `crate::viz` (`Recorder::record_trajectory`,
//! `record_query`, `open_in_viewer`, `hyperlink`): add a `VizReplay` here when `viz` is merged
//! and construct it in `commands::annotate_command` instead of [`NoReplay`].
//!
//! The event loop calls `open_*` on a short-lived background thread, so an implementation may
//! record (slow) without blocking the terminal; `link` is called on the UI thread when a query
//! is shown and must be fast (no recording: return the path a recording has or will have).

use std::sync::Mutex;

/// Opens recordings and names their files.
pub trait Replay: Send + Sync {
    /// Records (if needed) and opens one trajectory; returns a one-line status message.
    fn open_trajectory(&self, id: &str) -> String;
    /// Records (if needed) and opens the whole query on one timeline; returns a status message.
    fn open_query(&self, ids: &[String]) -> String;
    /// The link target (a `file://` URL) of a trajectory's recording, if there is one.
    fn link(&self, id: &str) -> Option<String>;
}

/// No viewer: says so.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoReplay;

impl Replay for NoReplay {
    fn open_trajectory(&self, id: &str) -> String {
        format!("replay is not available in this build (trajectory {id})")
    }
    fn open_query(&self, ids: &[String]) -> String {
        format!(
            "replay is not available in this build ({} trajectories)",
            ids.len()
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
