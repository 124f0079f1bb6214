//! Crash-safety soak test: the real binary in a pseudo-terminal (tmux), killed with SIGKILL at
//! random moments while a ranking is typed and saved. After every kill the session file must
//! read back, hold every answer the screen had confirmed ("saved ranking N"), and hold each
//! query once; at the end a resume shows the next query. Ignored by default (minutes):
//!
//! ```sh
//! MIXRANK_SOAK_KILLS=200 cargo test --release --test soak -- --ignored --nocapture
//! ```

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use mixrank::session::SessionStore;
use rand::{Rng, SeedableRng};

const TMUX: &str = "mixrank-soak";

fn tmux(args: &[&str]) -> String {
    let out = Command::new("tmux").args(args).output().expect("tmux runs");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn screen() -> String {
    tmux(&["capture-pane", "-p", "-t", TMUX])
}

/// Waits until the screen shows `what` (or the time runs out); returns the last screen.
fn wait_for(what: &str, limit: Duration) -> Option<String> {
    let start = Instant::now();
    while start.elapsed() < limit {
        let s = screen();
        if s.contains(what) {
            return Some(s);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    None
}

/// The process id of the mixrank running under the tmux pane's shell.
fn mixrank_pid() -> Option<u32> {
    let shell = tmux(&["list-panes", "-t", TMUX, "-F", "#{pane_pid}"]);
    let out = Command::new("pgrep")
        .args(["-P", shell.trim(), "-x", "mixrank"])
        .output()
        .ok()?;
    String::from_utf8_lossy(&out.stdout).trim().parse().ok()
}

/// The largest N of a "saved ranking N" on the screen.
fn confirmed(screen: &str) -> usize {
    screen
        .split("saved ranking ")
        .skip(1)
        .filter_map(|rest| {
            rest.split(|c: char| !c.is_ascii_digit())
                .next()?
                .parse()
                .ok()
        })
        .max()
        .unwrap_or(0)
}

fn check_file(path: &Path, at_least: usize) -> usize {
    let file = SessionStore::read(path).expect("the session reads back after a kill");
    let n = file.queries.len();
    assert!(
        n >= at_least,
        "{n} answers stored, {at_least} were confirmed"
    );
    for (i, q) in file.queries.iter().enumerate() {
        assert_eq!(
            q.index, i,
            "query {i} stored as index {} (duplicate or gap)",
            q.index
        );
    }
    n
}

#[test]
#[ignore]
fn kill_9_never_loses_a_confirmed_answer() {
    let kills: usize = std::env::var("MIXRANK_SOAK_KILLS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(50);
    let bin = env!("CARGO_BIN_EXE_mixrank");
    let dir = tempfile::tempdir().unwrap();
    let session = dir.path().join("soak.json");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let (mut stored, mut confirmed_total, mut before_saved) = (0, 0, 0);
    for round in 0..kills {
        // The shell stays after mixrank ends, so an error it printed stays on the screen.
        let cmd = format!(
            "{bin} annotate --seed 1 --session {}; sleep 30",
            session.display()
        );
        tmux(&["kill-session", "-t", TMUX]);
        tmux(&[
            "new-session",
            "-d",
            "-s",
            TMUX,
            "-x",
            "100",
            "-y",
            "30",
            &cmd,
        ]);
        let Some(_) = wait_for("● ready", Duration::from_secs(20)) else {
            let ps = Command::new("ps")
                .args(["-eo", "pid,stat,etime,args"])
                .output()
                .unwrap();
            let ps = String::from_utf8_lossy(&ps.stdout);
            let ours: Vec<&str> = ps.lines().filter(|l| l.contains("annotate")).collect();
            panic!("round {round}: no query shown:\n{}\n{ours:#?}", screen());
        };
        // Type a ranking; kill while typing (a quarter of the rounds) or at a random moment
        // in the few milliseconds after Enter, where the save happens.
        let typing = rng.gen_bool(0.25);
        let stop_after = if typing { rng.gen_range(0..5) } else { 5 };
        for key in ["3", "1", "2", "6", "4"].into_iter().take(stop_after) {
            tmux(&["send-keys", "-t", TMUX, key]);
            std::thread::sleep(Duration::from_millis(rng.gen_range(0..15)));
        }
        if !typing {
            tmux(&["send-keys", "-t", TMUX, "Enter"]);
            std::thread::sleep(Duration::from_micros(rng.gen_range(0..8_000)));
        }
        let seen = confirmed(&screen());
        let pid = mixrank_pid().expect("pane pid");
        Command::new("kill")
            .args(["-9", &pid.to_string()])
            .status()
            .unwrap();
        // SIGKILL lands when the process leaves the kernel (an fsync may finish first); its
        // lock ends with it, so wait for it to be gone before the next start.
        let gone = Instant::now();
        while Path::new(&format!("/proc/{pid}")).exists() && gone.elapsed().as_secs() < 10 {
            std::thread::sleep(Duration::from_millis(5));
        }
        let n = check_file(&session, seen.max(stored));
        if n == stored {
            before_saved += 1;
        }
        confirmed_total += usize::from(seen > stored);
        stored = n;
    }
    // Resume once more: the next query is the one after the stored answers.
    tmux(&["kill-session", "-t", TMUX]);
    let cmd = format!("{bin} annotate --session {}; sleep 30", session.display());
    tmux(&[
        "new-session",
        "-d",
        "-s",
        TMUX,
        "-x",
        "100",
        "-y",
        "30",
        &cmd,
    ]);
    let want = format!("query {}", stored + 1);
    let shown = wait_for(&want, Duration::from_secs(20));
    tmux(&["send-keys", "-t", TMUX, "q"]);
    std::thread::sleep(Duration::from_millis(300));
    tmux(&["kill-session", "-t", TMUX]);
    assert!(shown.is_some(), "resume did not show `{want}`");
    println!(
        "{kills} kills: {stored} answers stored, {confirmed_total} confirmed on screen before \
         their kill, {before_saved} kills before an answer was stored; none lost, no duplicate"
    );
}

/// SIGTERM, SIGHUP and SIGINT sent to the process (not typed): it exits with 128 + the signal,
/// the pane is back on the normal screen with the cursor shown, and the ranking submitted before
/// is kept. Ignored by default (needs tmux): `cargo test --release --test soak -- --ignored`.
#[test]
#[ignore]
fn signals_save_and_restore_the_terminal() {
    let bin = env!("CARGO_BIN_EXE_mixrank");
    let dir = tempfile::tempdir().unwrap();
    let session = dir.path().join("sig.json");
    for (answers, (name, number)) in [("TERM", 15), ("HUP", 1), ("INT", 2)]
        .into_iter()
        .enumerate()
    {
        let rc = dir.path().join(format!("rc-{name}"));
        let cmd = format!(
            "{bin} annotate --seed 1 --session {}; echo $? > {}; sleep 30",
            session.display(),
            rc.display()
        );
        tmux(&["kill-session", "-t", TMUX]);
        tmux(&[
            "new-session",
            "-d",
            "-s",
            TMUX,
            "-x",
            "100",
            "-y",
            "30",
            &cmd,
        ]);
        assert!(
            wait_for("● ready", Duration::from_secs(20)).is_some(),
            "{}",
            screen()
        );
        for key in ["3", "1", "2", "6", "4", "Enter"] {
            tmux(&["send-keys", "-t", TMUX, key]);
        }
        let saved = format!("saved ranking {}", answers + 1);
        assert!(
            wait_for(&saved, Duration::from_secs(10)).is_some(),
            "{}",
            screen()
        );
        let pid = mixrank_pid().expect("mixrank runs");
        Command::new("kill")
            .args([&format!("-{name}"), &pid.to_string()])
            .status()
            .unwrap();
        let start = Instant::now();
        while !rc.exists() && start.elapsed().as_secs() < 10 {
            std::thread::sleep(Duration::from_millis(20));
        }
        let status = std::fs::read_to_string(&rc).expect("mixrank exited");
        assert_eq!(status.trim(), (128 + number).to_string(), "SIG{name}");
        let flags = tmux(&[
            "display",
            "-p",
            "-t",
            TMUX,
            "#{alternate_on} #{cursor_flag}",
        ]);
        assert_eq!(
            flags.trim(),
            "0 1",
            "SIG{name}: alternate screen / cursor left as is"
        );
        let file = SessionStore::read(&session).unwrap();
        assert_eq!(file.queries.len(), answers + 1, "SIG{name}");
    }
    tmux(&["kill-session", "-t", TMUX]);
}
