//! Entering and always leaving the terminal's raw, alternate-screen mode: a guard restores it on
//! every return path (errors included) and a panic hook restores it before a panic message is
//! printed.

use std::io::{self, Write};
use std::sync::OnceLock;
use std::thread::ThreadId;

use ratatui::crossterm::{
    cursor, execute,
    terminal::{disable_raw_mode, enable_raw_mode, EnterAlternateScreen, LeaveAlternateScreen},
};

/// How a terminal is put into and out of the interface's mode (a trait so tests can count).
pub trait TerminalMode {
    /// Raw mode, alternate screen, hidden cursor.
    fn enter(&mut self) -> io::Result<()>;
    /// Back to how it was.
    fn leave(&mut self) -> io::Result<()>;
}

/// The real terminal on standard output.
#[derive(Debug, Default, Clone, Copy)]
pub struct Crossterm;

impl TerminalMode for Crossterm {
    fn enter(&mut self) -> io::Result<()> {
        enable_raw_mode()?;
        execute!(io::stdout(), EnterAlternateScreen, cursor::Hide)
    }
    fn leave(&mut self) -> io::Result<()> {
        restore_stdout()
    }
}

/// Leaves raw mode and the alternate screen of standard output (safe to call twice).
pub fn restore_stdout() -> io::Result<()> {
    // Raw mode first: it has the most visible side effects if left on.
    let raw = disable_raw_mode();
    let screen = execute!(io::stdout(), LeaveAlternateScreen, cursor::Show);
    let _ = io::stdout().flush();
    raw.and(screen)
}

/// Holds the terminal in the interface's mode; dropping it restores the terminal.
pub struct TerminalGuard<M: TerminalMode> {
    mode: M,
    active: bool,
}

impl<M: TerminalMode> TerminalGuard<M> {
    /// Enters the mode; on failure leaves whatever part was entered.
    pub fn enter(mut mode: M) -> io::Result<Self> {
        if let Err(e) = mode.enter() {
            let _ = mode.leave();
            return Err(e);
        }
        Ok(TerminalGuard { mode, active: true })
    }

    /// Restores now and reports an error (dropping does the same silently).
    pub fn leave(mut self) -> io::Result<()> {
        self.active = false;
        self.mode.leave()
    }
}

impl<M: TerminalMode> Drop for TerminalGuard<M> {
    fn drop(&mut self) {
        if self.active {
            let _ = self.mode.leave();
        }
    }
}

static UI_THREAD: OnceLock<ThreadId> = OnceLock::new();

/// Installs (once per process) a panic hook that calls `restore` before the previous hook
/// prints the message, when the panicking thread is the one that installed it (a panic on a
/// helper thread must not tear the screen from under a still running interface).
pub fn install_panic_hook(restore: fn()) {
    if UI_THREAD.set(std::thread::current().id()).is_err() {
        return;
    }
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if UI_THREAD.get() == Some(&std::thread::current().id()) {
            restore();
        }
        previous(info);
    }));
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Arc;

    #[derive(Clone, Default)]
    struct Counting {
        entered: Arc<AtomicUsize>,
        left: Arc<AtomicUsize>,
    }

    impl TerminalMode for Counting {
        fn enter(&mut self) -> io::Result<()> {
            self.entered.fetch_add(1, Ordering::SeqCst);
            Ok(())
        }
        fn leave(&mut self) -> io::Result<()> {
            self.left.fetch_add(1, Ordering::SeqCst);
            Ok(())
        }
    }

    fn failing_session(mode: Counting) -> io::Result<()> {
        let _guard = TerminalGuard::enter(mode)?;
        Err(io::Error::other("boom"))
    }

    #[test]
    fn restored_after_an_error() {
        let mode = Counting::default();
        assert!(failing_session(mode.clone()).is_err());
        assert_eq!(mode.entered.load(Ordering::SeqCst), 1);
        assert_eq!(mode.left.load(Ordering::SeqCst), 1);
    }

    #[test]
    fn restored_after_a_panic() {
        let mode = Counting::default();
        let m = mode.clone();
        let result = std::panic::catch_unwind(move || {
            let _guard = TerminalGuard::enter(m);
            panic!("boom");
        });
        assert!(result.is_err());
        assert_eq!(mode.left.load(Ordering::SeqCst), 1);
    }

    #[test]
    fn left_once_when_left_explicitly() {
        let mode = Counting::default();
        let guard = TerminalGuard::enter(mode.clone()).map_err(|e| e.to_string());
        assert!(guard.map(|g| g.leave().is_ok()).unwrap_or(false));
        assert_eq!(mode.left.load(Ordering::SeqCst), 1);
    }
}
