//! Events: keys from the terminal (an input thread), worker results and status messages, all on
//! one channel; and a scripted source that injects keys for tests.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender};
use std::sync::Arc;
use std::time::{Duration, Instant};

use ratatui::crossterm::event::{self as ct, KeyEvent};

use crate::worker::WorkerEvent;

/// Anything the loop reacts to.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// A key press.
    Key(KeyEvent),
    /// The terminal was resized (the next draw adapts).
    Resize,
    /// The worker reported.
    Worker(WorkerEvent),
    /// A one-line message (from a replay thread).
    Status(String),
    /// No more events will come.
    Closed,
}

/// Where the loop gets its events.
pub trait EventSource {
    /// The next event, or `None` when `timeout` passed without one.
    fn next(&mut self, timeout: Duration) -> Option<Event>;
}

/// The real source: one channel fed by the input thread, the worker and replay threads.
pub struct ChannelEvents {
    rx: Receiver<Event>,
    /// Whether the controlling terminal opened at the start, and when it was last looked at.
    had_terminal: bool,
    looked: Instant,
}

/// How often an idle loop checks that its terminal is still there.
const TERMINAL_CHECK_EVERY: Duration = Duration::from_secs(1);

/// Whether this process's controlling terminal can be opened. A terminal that hung up (its
/// window closed, its tmux server killed) cannot, and crossterm's reader does not notice: on a
/// gone terminal its poll spins forever without returning (crossterm-rs/crossterm#793), so the
/// input thread never reports it.
fn controlling_terminal() -> bool {
    std::fs::OpenOptions::new()
        .read(true)
        .open("/dev/tty")
        .is_ok()
}

impl ChannelEvents {
    /// Wraps the receiving end.
    pub fn new(rx: Receiver<Event>) -> Self {
        ChannelEvents {
            rx,
            had_terminal: cfg!(unix) && controlling_terminal(),
            looked: Instant::now(),
        }
    }
}

impl EventSource for ChannelEvents {
    fn next(&mut self, timeout: Duration) -> Option<Event> {
        match self.rx.recv_timeout(timeout) {
            Ok(e) => Some(e),
            Err(RecvTimeoutError::Timeout) => {
                // A terminal that went away ends the loop as `q` would: every answer is saved.
                if self.had_terminal && self.looked.elapsed() >= TERMINAL_CHECK_EVERY {
                    self.looked = Instant::now();
                    if !controlling_terminal() {
                        return Some(Event::Closed);
                    }
                }
                None
            }
            Err(RecvTimeoutError::Disconnected) => Some(Event::Closed),
        }
    }
}

/// Joins `thread` if it ends within `wait`; otherwise leaves it running, to end with the
/// process. The input thread can be stuck for good inside crossterm's poll once the terminal is
/// gone, and joining it would then hang the exit (and keep the session's lock) forever.
pub fn join_within(thread: std::thread::JoinHandle<()>, wait: Duration) -> bool {
    let start = Instant::now();
    while !thread.is_finished() {
        if start.elapsed() >= wait {
            return false;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let _ = thread.join();
    true
}

/// Reads terminal input on a named thread until `stop` is set (polling so it can notice).
pub fn spawn_input(
    tx: Sender<Event>,
    stop: Arc<AtomicBool>,
) -> std::io::Result<std::thread::JoinHandle<()>> {
    std::thread::Builder::new()
        .name("mixrank-input".into())
        .spawn(move || {
            while !stop.load(Ordering::SeqCst) {
                match ct::poll(Duration::from_millis(50)) {
                    Ok(true) => {
                        let event = match ct::read() {
                            Ok(ct::Event::Key(k)) if k.kind == ct::KeyEventKind::Press => {
                                Event::Key(k)
                            }
                            Ok(ct::Event::Resize(..)) => Event::Resize,
                            Ok(_) => continue,
                            Err(_) => Event::Closed,
                        };
                        let closed = event == Event::Closed;
                        if tx.send(event).is_err() || closed {
                            return;
                        }
                    }
                    Ok(false) => {}
                    Err(_) => {
                        let _ = tx.send(Event::Closed);
                        return;
                    }
                }
            }
        })
}

/// One step of a script.
#[derive(Debug, Clone, PartialEq)]
pub enum Scripted {
    /// Press a key.
    Key(KeyEvent),
    /// Deliver worker events until one ends a step (ready, complete or failed).
    WaitWorker,
}

/// Injected input for tests: worker events already waiting come first, then the script; when
/// the script ends, [`Event::Closed`].
pub struct ScriptedEvents {
    rx: Receiver<Event>,
    script: VecDeque<Scripted>,
}

impl ScriptedEvents {
    /// A script over the loop's channel.
    pub fn new(rx: Receiver<Event>, script: impl IntoIterator<Item = Scripted>) -> Self {
        ScriptedEvents {
            rx,
            script: script.into_iter().collect(),
        }
    }
}

impl EventSource for ScriptedEvents {
    fn next(&mut self, _timeout: Duration) -> Option<Event> {
        if let Ok(e) = self.rx.try_recv() {
            if ends_step(&e) && self.script.front() == Some(&Scripted::WaitWorker) {
                self.script.pop_front();
            }
            return Some(e);
        }
        match self.script.front() {
            None => Some(Event::Closed),
            Some(Scripted::Key(k)) => {
                let k = *k;
                self.script.pop_front();
                Some(Event::Key(k))
            }
            Some(Scripted::WaitWorker) => match self.rx.recv_timeout(Duration::from_secs(30)) {
                Ok(e) => {
                    if ends_step(&e) {
                        self.script.pop_front();
                    }
                    Some(e)
                }
                Err(_) => Some(Event::Closed),
            },
        }
    }
}

/// Whether a worker event ends a step (what [`Scripted::WaitWorker`] waits for).
fn ends_step(e: &Event) -> bool {
    matches!(
        e,
        Event::Worker(
            WorkerEvent::Ready { .. } | WorkerEvent::Complete { .. } | WorkerEvent::Failed { .. }
        )
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_thread_that_does_not_end_is_left_behind() {
        let quick = std::thread::spawn(|| {});
        assert!(join_within(quick, Duration::from_secs(5)));
        let stuck = std::thread::spawn(|| std::thread::sleep(Duration::from_secs(30)));
        let start = Instant::now();
        assert!(!join_within(stuck, Duration::from_millis(50)));
        assert!(start.elapsed() < Duration::from_secs(5));
    }
}
