//! Opening a recording in the Rerun viewer without ever blocking the caller, and terminal
//! hyperlinks to the file.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// How to get the viewer: the Python package whose version matches the SDK that writes the files.
pub const VIEWER_INSTALL: &str = "pip install rerun-sdk==0.36.3";

/// How long [`open_in_viewer`] watches a fresh viewer for an immediate exit. Without a display
/// the viewer fails after 0.17 s on an idle 2-core machine and later under load, so 200 ms
/// reported failures as "opened"; the TUI waits in a background thread, so a second costs
/// nothing there.
const EARLY_EXIT_WINDOW: Duration = Duration::from_millis(1000);

/// What [`open_in_viewer`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OpenOutcome {
    /// The viewer runs in the background.
    Spawned {
        /// Its process id.
        pid: u32,
    },
    /// A viewer was already running: the one started handed the file to it and exited at once
    /// with success (Rerun's "Another viewer is already running, streaming data to it").
    SentToRunningViewer,
    /// No viewer is running: none is on `PATH`, it could not be started, or it exited within
    /// a second (e.g. no display). The message says which, names the file and how to get or run
    /// the viewer.
    NoViewer {
        /// One paragraph for the user.
        message: String,
    },
}

/// The `rerun` executable on `PATH`, if any.
pub fn viewer_on_path() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join("rerun"))
        .find(|p| is_executable(p))
}

#[cfg(unix)]
fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    p.metadata()
        .is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

#[cfg(not(unix))]
fn is_executable(p: &Path) -> bool {
    p.is_file() || p.with_extension("exe").is_file()
}

/// What to do when no viewer is on `PATH`: short enough for the annotator's three status lines
/// at 80 columns, with the recording's path once.
pub fn no_viewer_message(path: &Path) -> String {
    format!(
        "no Rerun viewer (`rerun`) on PATH: `{VIEWER_INSTALL}` (the version that wrote the file), \
         then `rerun {}`",
        crate::text::shell_word(&path.display().to_string())
    )
}

/// Opens `path` in the viewer found on `PATH` (see [`open_in_viewer_with`]).
pub fn open_in_viewer(path: &Path) -> OpenOutcome {
    match viewer_on_path() {
        Some(viewer) => open_in_viewer_with(&viewer, path),
        None => OpenOutcome::NoViewer {
            message: no_viewer_message(path),
        },
    }
}

/// Starts `viewer FILE` in the background with no terminal input and output, so it can never
/// take over the caller's terminal, and returns after at most about a second. A viewer that exits
/// with success within that time handed the file to a viewer already running
/// ([`OpenOutcome::SentToRunningViewer`]); one that fails is reported as
/// [`OpenOutcome::NoViewer`] with the end of its error output (kept in `FILE.viewer.log`). A background thread reaps the process when it ends.
pub fn open_in_viewer_with(viewer: &Path, path: &Path) -> OpenOutcome {
    let log_path = {
        let mut s = path.as_os_str().to_owned();
        s.push(".viewer.log");
        PathBuf::from(s)
    };
    let stderr = std::fs::File::create(&log_path)
        .map(Stdio::from)
        .unwrap_or_else(|_| Stdio::null());
    let mut command = Command::new(viewer);
    command
        .arg(path)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(stderr);
    // Its own process group: Ctrl-C in the caller's terminal does not reach the viewer.
    #[cfg(unix)]
    std::os::unix::process::CommandExt::process_group(&mut command, 0);
    let child = command.spawn();
    let mut child = match child {
        Ok(c) => c,
        Err(e) => {
            return OpenOutcome::NoViewer {
                message: format!(
                    "cannot start the viewer {}: {e}. The recording is {}; get the viewer with \
                     `{VIEWER_INSTALL}`.",
                    viewer.display(),
                    path.display()
                ),
            }
        }
    };
    let started = Instant::now();
    while started.elapsed() < EARLY_EXIT_WINDOW {
        match child.try_wait() {
            Ok(Some(status)) if status.success() => return OpenOutcome::SentToRunningViewer,
            Ok(Some(status)) => {
                let log = std::fs::read_to_string(&log_path).unwrap_or_default();
                let tail = complaint(&log);
                // The usual case over ssh or in a container: say that, not the stack of
                // windowing errors (the status line has room for a sentence or two).
                let message = if lacks_display(&log) {
                    // Short and the path once: the status line shows all of it.
                    format!(
                        "no display here, so no viewer: open {} with `rerun` where there is one",
                        path.display()
                    )
                } else {
                    let said = if tail.is_empty() {
                        String::new()
                    } else {
                        format!(" It said: {tail}")
                    };
                    format!(
                        "the viewer {} exited at once ({status}).{said} The recording is {}; \
                         open it on a machine with a display (`rerun {}`), or reinstall the \
                         viewer with `{VIEWER_INSTALL}`.",
                        viewer.display(),
                        path.display(),
                        path.display()
                    )
                };
                return OpenOutcome::NoViewer { message };
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(20)),
            Err(_) => break,
        }
    }
    let pid = child.id();
    // Reap it whenever it ends, so no zombie is left behind.
    std::thread::spawn(move || {
        let _ = child.wait();
    });
    OpenOutcome::Spawned { pid }
}

/// Whether the viewer failed for want of a display: its log says so (winit names the
/// variables it looked for), or, on Linux, neither variable is set.
fn lacks_display(log: &str) -> bool {
    let unset = |v: &str| std::env::var_os(v).is_none_or(|x| x.is_empty());
    let said = log.contains("WAYLAND_DISPLAY") || log.contains("no display");
    said || (cfg!(target_os = "linux") && unset("DISPLAY") && unset("WAYLAND_DISPLAY"))
}

/// The viewer's last error line (else its last line), without colour codes or the source
/// locations a Rust panic or error names (`at /…/src/file.rs:12:5`), at most 300 chars.
fn complaint(log: &str) -> String {
    let plain = strip_ansi(log);
    let lines: Vec<&str> = plain
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    let pick = lines
        .iter()
        .rev()
        .find(|l| l.to_ascii_lowercase().contains("error"))
        .or(lines.last())
        .copied()
        .unwrap_or("");
    let words: Vec<&str> = pick.split(' ').collect();
    let mut kept: Vec<&str> = Vec::new();
    for (i, w) in words.iter().enumerate() {
        let location = w.starts_with('/') && w.contains(".rs");
        if location || (*w == "at" && words.get(i + 1).is_some_and(|n| n.starts_with('/'))) {
            continue;
        }
        kept.push(w);
    }
    kept.join(" ").chars().take(300).collect()
}

/// Removes ANSI CSI escape sequences (`ESC [ ... letter`).
fn strip_ansi(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut chars = s.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '\x1b' && chars.peek() == Some(&'[') {
            chars.next();
            for d in chars.by_ref() {
                if d.is_ascii_alphabetic() {
                    break;
                }
            }
        } else {
            out.push(c);
        }
    }
    out
}

/// The `file://` URL of `path` made absolute (against the current folder), percent-encoded.
pub fn file_url(path: &Path) -> String {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    url::Url::from_file_path(&absolute)
        .map(String::from)
        .unwrap_or_else(|()| format!("file://{}", absolute.display()))
}

/// `text` as an OSC 8 terminal hyperlink to `path` ([`file_url`]). Terminals without OSC 8
/// support show just `text`; see [`terminal_supports_hyperlinks`].
pub fn hyperlink(path: &Path, text: &str) -> String {
    format!("\x1b]8;;{}\x1b\\{text}\x1b]8;;\x1b\\", file_url(path))
}

/// A best guess whether standard output is a terminal that understands OSC 8 hyperlinks
/// (the `supports-hyperlinks` crate's; `FORCE_HYPERLINK=1` or `=0` overrides it).
pub fn terminal_supports_hyperlinks() -> bool {
    supports_hyperlinks::on(supports_hyperlinks::Stream::Stdout)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hyperlink_wraps_text_in_osc8_with_an_encoded_url() {
        let s = hyperlink(Path::new("/tmp/a b.rrd"), "open");
        assert_eq!(s, "\x1b]8;;file:///tmp/a%20b.rrd\x1b\\open\x1b]8;;\x1b\\");
    }

    #[test]
    fn complaint_prefers_the_error_line_without_colours() {
        let log = "\x1b[2mINFO\x1b[0m started\nError: no display\nbye\n";
        assert_eq!(complaint(log), "Error: no display");
        assert_eq!(complaint("a\n\nb\n"), "b");
        // Source locations go; the reason stays.
        let winit = "Error: winit EventLoopError: os error at \
                     /usr/local/cargo/registry/src/winit-0.30.13/src/platform_impl/linux/mod.rs:\
                     764:9: neither WAYLAND_DISPLAY nor WAYLAND_SOCKET nor DISPLAY is set\n";
        assert_eq!(
            complaint(winit),
            "Error: winit EventLoopError: os error neither WAYLAND_DISPLAY nor WAYLAND_SOCKET \
             nor DISPLAY is set"
        );
        assert!(lacks_display(winit));
    }
}
