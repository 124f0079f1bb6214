//! Whole-screen snapshots of the main states at 80×24, 100×30, 120×36 and 200×60, driven through
//! the real event loop by scripted keys and the seeded synchronous worker; and no panic at any
//! size.

mod common;

use common::{
    keys, new_session, new_session_with, run_script, run_script_on, stable_screen, Bundled, Drive,
};
use ratatui::backend::TestBackend;
use ratatui::Terminal;

const SIZES: [(u16, u16); 4] = [(100, 30), (80, 24), (120, 36), (200, 60)];

fn snapshot(name: &str, script: &str, study: bool) {
    for (w, h) in SIZES {
        let dir = tempfile::tempdir().expect("tempdir");
        let mut store = new_session(dir.path(), "s.json", study, 7);
        let (mut app, mut terminal, _) = run_script(&mut store, w, h, keys(script), Drive::Sync);
        let screen = stable_screen(&mut app, &mut terminal);
        insta::assert_snapshot!(format!("{name}_{w}x{h}"), screen);
    }
}

#[test]
fn first_query() {
    snapshot("first_query", "", false);
}

#[test]
fn partial_ranking() {
    snapshot("partial_ranking", "31^", false);
}

/// `=`: the second pick ties with the first (shown as `=` in place of its number), and a
/// pending tie says so.
#[test]
fn tied_ranking() {
    snapshot("tied_ranking", "3=15=", false);
}

#[test]
fn complete_ranking() {
    snapshot("complete_ranking", "31524", false);
}

#[test]
fn after_three_answers() {
    snapshot("after_three_answers", "12345\n65432\n21\n2j", false);
}

/// `--modes auto`: the posterior panel says how many modes are in use and how sure it is.
#[test]
fn modes_in_use() {
    for (w, h) in SIZES {
        let dir = tempfile::tempdir().expect("tempdir");
        let engine = mixrank::engine::EngineConfig::auto_modes(5);
        let mut store = new_session_with(dir.path(), "s.json", false, 7, engine);
        let script = keys("12345\n65432\n21\n");
        let (mut app, mut terminal, _) = run_script(&mut store, w, h, script, Drive::Sync);
        let screen = stable_screen(&mut app, &mut terminal);
        assert!(screen.contains("modes in use: "), "{screen}");
        insta::assert_snapshot!(format!("modes_in_use_{w}x{h}"), screen);
    }
}

/// `c`: the features as rows, the trajectories as columns, highest and lowest marked; a
/// ranking made meanwhile shows in the column heads.
#[test]
fn comparison_view() {
    snapshot("compare", "31c", false);
}

/// The comparison marks a tied place as the ranking panel does, and where the lines of what
/// each row did do not fit (Fetch at 80×24), it counts the ones left out.
#[test]
fn comparison_shows_ties_and_counts_what_does_not_fit() {
    let set = Bundled::load("fetch");
    let dir = tempfile::tempdir().expect("tempdir");
    let mut store = set.new_session(dir.path(), "s.json", 7);
    let (mut app, mut terminal, _) =
        run_script_on(&set, &mut store, 80, 24, keys("1=2c"), Drive::Sync);
    let screen = stable_screen(&mut app, &mut terminal);
    assert!(
        screen.contains("[1] #1") && screen.contains("[2] =#2"),
        "{screen}"
    );
    assert!(
        screen.contains("more did: a taller terminal shows it"),
        "{screen}"
    );
    let (mut app, mut terminal, _) =
        run_script_on(&set, &mut store, 120, 50, keys("c"), Drive::Sync);
    let tall = stable_screen(&mut app, &mut terminal);
    assert!(!tall.contains("more did"), "{tall}");
}

/// The other bundled kinds: Fetch (its gripper path from the side and from above) and the
/// generic `reach` set (what imported data looks like: headline features, the track's
/// projections with the scene), and the synthetic set (no motion: no preview panel).
#[test]
fn other_kinds() {
    for name in ["fetch", "reach", "synthetic"] {
        let set = Bundled::load(name);
        for (w, h) in SIZES {
            let dir = tempfile::tempdir().expect("tempdir");
            let mut store = set.new_session(dir.path(), "s.json", 7);
            let (mut app, mut terminal, _) =
                run_script_on(&set, &mut store, w, h, keys("2"), Drive::Sync);
            let screen = stable_screen(&mut app, &mut terminal);
            insta::assert_snapshot!(format!("{name}_first_query_{w}x{h}"), screen);
        }
    }
}

/// At the narrowest accepted width every row keeps its whole key: what each did, then the
/// replay link, then the ids give way (the keys were cut to `[1` at 40 columns); and the
/// header keeps the answer count.
#[test]
fn narrow_rows_keep_their_keys() {
    for name in ["lunar_lander", "fetch", "reach"] {
        let set = Bundled::load(name);
        for w in [40, 52, 64] {
            let dir = tempfile::tempdir().expect("tempdir");
            let mut store = set.new_session(dir.path(), "s.json", 7);
            let (mut app, mut terminal, _) =
                run_script_on(&set, &mut store, w, 24, keys(""), Drive::Sync);
            let screen = stable_screen(&mut app, &mut terminal);
            for key in 1..=6 {
                assert!(
                    screen.contains(&format!("│[{key}]  ")),
                    "{name} at {w}×24, key {key}:\n{screen}"
                );
            }
            assert!(screen.contains("│key #  id"), "{name} at {w}×24:\n{screen}");
            // The header gives up the program's name before the answer count.
            let header = screen.lines().next().expect("a header");
            assert!(header.contains("0 answers"), "{name} at {w}×24:\n{screen}");
        }
    }
    // The replay links' escape sequences go only where the link column is: at 40 columns
    // Fetch's rows have none, and the links would cover the bars.
    let set = Bundled::load("fetch");
    for (w, column) in [(40, false), (100, true)] {
        let dir = tempfile::tempdir().expect("tempdir");
        let mut store = set.new_session(dir.path(), "s.json", 7);
        let (mut app, mut terminal, _) =
            run_script_on(&set, &mut store, w, 24, keys(""), Drive::Sync);
        let _ = stable_screen(&mut app, &mut terminal);
        assert!(app
            .query
            .as_ref()
            .expect("a query")
            .links
            .iter()
            .any(Option::is_some));
        app.hyperlinks = true;
        terminal
            .draw(|f| f.render_widget(&app, f.area()))
            .expect("draw");
        let cells: String = terminal
            .backend()
            .buffer()
            .content()
            .iter()
            .map(|c| c.symbol())
            .collect();
        assert_eq!(cells.contains("\x1b]8;;"), column, "at {w} columns");
    }
    // A study's longer method, and a skip's longer count.
    for (study, script, count) in [
        (true, "", "0 answers"),
        (false, "x", "0 answers, 1 skipped"),
    ] {
        let dir = tempfile::tempdir().expect("tempdir");
        let mut store = new_session(dir.path(), "s.json", study, 7);
        let (mut app, mut terminal, _) = run_script(&mut store, 40, 24, keys(script), Drive::Sync);
        let screen = stable_screen(&mut app, &mut terminal);
        let header = screen.lines().next().expect("a header");
        assert!(header.contains(count), "{screen}");
        assert!(header.contains("query "), "{screen}");
    }
}

/// A set of many features (an import's default spec makes two per dimension) opens on a wide
/// screen too: the pane beside the rows shows the features that fit and counts the rest, and so
/// does the comparison (it once asked for one line per feature, 68 lines for 58 features).
#[test]
fn many_features_open_at_any_accepted_width() {
    let dir = tempfile::tempdir().expect("tempdir");
    let csv = dir.path().join("wide.csv");
    let mut text = String::from("id");
    for f in 0..58 {
        text.push_str(&format!(",f{f:02}"));
    }
    for i in 0..30 {
        text.push_str(&format!("\nt{i:02}"));
        for f in 0..58 {
            text.push_str(&format!(",{}", ((i * 7 + f * 3) % 11) as f64 / 10.0));
        }
    }
    std::fs::write(&csv, text).expect("write");
    let set = Bundled::load(csv.to_str().expect("utf-8"));
    for (w, h) in [(160, 45), (100, 24), (99, 24), (200, 60)] {
        let mut store = set.new_session(dir.path(), &format!("s{w}x{h}.json"), 7);
        let (mut app, mut terminal, _) =
            run_script_on(&set, &mut store, w, h, keys(""), Drive::Sync);
        let screen = stable_screen(&mut app, &mut terminal);
        assert!(!screen.contains("too small"), "{w}×{h}:\n{screen}");
        let ids = app.query.as_ref().expect("a query").ids.clone();
        for id in &ids {
            assert!(
                screen.contains(id.as_str()),
                "{id} missing at {w}×{h}:\n{screen}"
            );
        }
        if w >= 100 {
            assert!(
                screen.contains("more (c: side by side)"),
                "{w}×{h}:\n{screen}"
            );
        }
        // The comparison pages through all 58 features with PgDn, each shown on some page,
        // and says which it shows; PgUp goes back to the first.
        app.compare = true;
        let mut seen = std::collections::BTreeSet::new();
        for page in 0..10 {
            terminal
                .draw(|f| f.render_widget(&app, f.area()))
                .expect("draw");
            let compared = terminal.backend().to_string();
            assert!(
                compared.contains(" of 58: PgDn / PgUp show the others"),
                "{w}×{h}, page {page}:\n{compared}"
            );
            seen.extend((0..58).filter(|f| compared.contains(&format!("│f{f:02} "))));
            app.unbound_key(crossterm::event::KeyCode::PageDown);
        }
        assert_eq!(seen.len(), 58, "{w}×{h}: features never shown");
        app.unbound_key(crossterm::event::KeyCode::Home);
        app.unbound_key(crossterm::event::KeyCode::PageUp);
        terminal
            .draw(|f| f.render_widget(&app, f.area()))
            .expect("draw");
        let first = terminal.backend().to_string();
        assert!(first.contains("features 1–"), "{w}×{h}:\n{first}");
    }
    // Short screens page by what they show: PgDn from the first page starts right after its
    // last row, and PgUp comes back to it.
    let mut store = set.new_session(dir.path(), "short.json", 7);
    let (mut app, mut terminal, _) =
        run_script_on(&set, &mut store, 100, 20, keys(""), Drive::Sync);
    app.compare = true;
    let shown = |app: &mixrank::tui::App, terminal: &mut Terminal<TestBackend>| {
        terminal
            .draw(|f| f.render_widget(app, f.area()))
            .expect("draw");
        let screen = terminal.backend().to_string();
        (0..58)
            .filter(|f| screen.contains(&format!("│f{f:02} ")))
            .collect::<Vec<usize>>()
    };
    let first = shown(&app, &mut terminal);
    app.unbound_key(crossterm::event::KeyCode::PageDown);
    let second = shown(&app, &mut terminal);
    assert_eq!(
        second[0],
        first[first.len() - 1] + 1,
        "{first:?} then {second:?}"
    );
    app.unbound_key(crossterm::event::KeyCode::PageUp);
    assert_eq!(shown(&app, &mut terminal), first);
}

/// Ids and names in a wide script (two columns a character) are cut by their width, keeping
/// both ends, so ids that differ only at the end stay apart: counted in characters, a
/// 12-character id of 22 columns got a 12-column cell and lost its end without a mark.
#[test]
fn wide_characters_are_cut_by_their_width() {
    let dir = tempfile::tempdir().expect("tempdir");
    let csv = dir.path().join("着陆轨迹集.csv");
    let mut text = String::from("id,速度,角度,燃料");
    for i in 0..30 {
        let row = [i % 7, (i * 3) % 5, (i * 5) % 11].map(|v| v as f64 / 10.0);
        text.push_str(&format!(
            "\n着陆轨迹左侧成功第{i:02}号,{},{},{}",
            row[0], row[1], row[2]
        ));
    }
    std::fs::write(&csv, text).expect("write");
    let set = Bundled::load(csv.to_str().expect("utf-8"));
    for w in [40, 64, 100, 160] {
        let mut store = set.new_session(dir.path(), &format!("s{w}.json"), 7);
        let (mut app, mut terminal, _) =
            run_script_on(&set, &mut store, w, 24, keys("21"), Drive::Sync);
        let screen = stable_screen(&mut app, &mut terminal);
        let ids = app.query.as_ref().expect("a query").ids.clone();
        let end = |id: &str| id.rsplit('第').next().expect("an end").to_string();
        // The ranking so far names its picks by id too, cut the same way.
        for (place, row) in [(1, 2), (2, 1)] {
            let line = screen
                .lines()
                .find(|l| l.contains(&format!("{place}. [{row}] ")))
                .unwrap_or_else(|| panic!("place {place} missing at {w} columns:\n{screen}"));
            assert!(
                line.contains(&end(&ids[row - 1])),
                "place {place} lost its id's end at {w} columns:\n{screen}"
            );
        }
        for id in &ids {
            let end = end(id);
            let end = end.as_str();
            let row = screen
                .lines()
                .find(|l| l.contains(end))
                .unwrap_or_else(|| panic!("the end of {id} missing at {w} columns:\n{screen}"));
            assert!(
                row.contains(id.as_str()) || row.contains('…'),
                "{id} cut without a mark at {w} columns:\n{screen}"
            );
        }
        for key in 1..=6 {
            assert!(
                screen.contains(&format!("[{key}]")),
                "{w} columns:\n{screen}"
            );
        }
    }
}

/// Where the help does not fit (Fetch's long task at 80×24), ↑ and ↓ scroll it, to its last
/// line and no further; any other key closes it without acting; the main screen cuts the task
/// and says where the rest is.
#[test]
fn a_long_help_scrolls() {
    let set = Bundled::load("fetch");
    let dir = tempfile::tempdir().expect("tempdir");
    let mut store = set.new_session(dir.path(), "s.json", 7);
    let screen_after = |script: &str| {
        let mut store = set.new_session(dir.path(), &format!("{}.json", script.len()), 7);
        let (mut app, mut terminal, _) =
            run_script_on(&set, &mut store, 80, 24, keys(script), Drive::Sync);
        stable_screen(&mut app, &mut terminal)
    };
    let (mut app, mut terminal, _) = run_script_on(&set, &mut store, 80, 24, keys(""), Drive::Sync);
    let main = stable_screen(&mut app, &mut terminal);
    assert!(main.contains("(? shows it all)"), "{main}");
    let top = screen_after("?");
    assert!(
        top.contains("↑↓ PgUp PgDn scroll (lines 1–22 of") && top.contains("Bottom: The"),
        "{top}"
    );
    assert!(!top.contains("q/Ctrl-C"), "{top}");
    let end = screen_after(&format!("?{}", "^".repeat(40)));
    assert!(
        end.contains("q/Ctrl-C") && end.contains("resume later"),
        "{end}"
    );
    let back = screen_after(&format!("?{}~", "^".repeat(40)));
    assert!(
        !back.contains("resume later"),
        "one line up from the end:\n{back}"
    );
    // `x` closes the help; it does not skip the query.
    let closed = screen_after("?x");
    assert!(
        closed.contains("0 answers") && !closed.contains("Help"),
        "{closed}"
    );
}

#[test]
fn help_screen() {
    snapshot("help", "?", false);
}

#[test]
fn study_first_query() {
    snapshot("study_first_query", "", true);
}

/// A study keeps its two learners' estimates and the queries' information off the screen until
/// it ends: how they moved would tell the annotator which method chose each query.
#[test]
fn a_study_hides_its_learners_until_it_ends() {
    for (w, h) in SIZES {
        let dir = tempfile::tempdir().expect("tempdir");
        let mut store = new_session(dir.path(), "s.json", true, 7);
        let script = keys("12345\n65432\n21436\n");
        let (mut app, mut terminal, _) = run_script(&mut store, w, h, script, Drive::Sync);
        let screen = stable_screen(&mut app, &mut terminal);
        assert_eq!(store.file().queries.len(), 3, "three answers stored");
        assert!(app.map.is_none(), "no estimate reaches the screen");
        let flat: String = screen.split_whitespace().collect::<Vec<_>>().join(" ");
        assert!(flat.contains("hidden during a study"), "{screen}");
        assert!(!flat.contains("information (nats)"), "{screen}");
        // Nor the update times: a learner whose posterior did not change answered at once.
        assert!(!flat.contains("last update"), "{screen}");
        insta::assert_snapshot!(format!("study_after_answers_{w}x{h}"), screen);
    }
}

#[test]
fn no_panic_at_any_size() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut store = new_session(dir.path(), "s.json", false, 3);
    let (app, _, _) = run_script(&mut store, 80, 24, keys("12345\n31"), Drive::Sync);
    let mut help = app.clone();
    help.help = true;
    let mut waiting = app.clone();
    waiting.query = None;
    let mut compare = app.clone();
    compare.compare = true;
    for w in (0..=130).step_by(3).chain([20, 39, 40, 99, 100]) {
        for h in (0..=40).step_by(2).chain([5, 11, 12]) {
            let mut t = Terminal::new(TestBackend::new(w, h)).expect("terminal");
            for a in [&app, &help, &waiting, &compare] {
                t.draw(|f| f.render_widget(a, f.area())).expect("draw");
            }
        }
    }
    let mut t = Terminal::new(TestBackend::new(20, 5)).expect("terminal");
    t.draw(|f| f.render_widget(&app, f.area())).expect("draw");
    assert!(t.backend().to_string().contains("too small"));
}

#[test]
fn hyperlinks_are_osc8() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut store = new_session(dir.path(), "s.json", false, 3);
    let (mut app, mut terminal, _) = run_script(&mut store, 100, 30, keys(""), Drive::Sync);
    app.hyperlinks = true;
    terminal
        .draw(|f| f.render_widget(&app, f.area()))
        .expect("draw");
    let id = app
        .query
        .as_ref()
        .map(|q| q.ids[0].clone())
        .unwrap_or_default();
    let buf = terminal.backend().buffer();
    let found = buf.content.iter().any(|c| {
        c.symbol()
            .starts_with("\x1b]8;;file:///tmp/mixrank-recordings/")
            && c.symbol().contains(&id)
    });
    assert!(found, "no OSC 8 link for {id}");
}

#[test]
fn study_done() {
    for (w, h) in SIZES {
        let dir = tempfile::tempdir().expect("tempdir");
        let mut store = new_session(dir.path(), "s.json", true, 7);
        // 40 rankings: each is five picks (the sixth implied) and Enter.
        let script = "12345\n".repeat(40);
        let (mut app, mut terminal, _) = run_script(&mut store, w, h, keys(&script), Drive::Sync);
        assert_eq!(store.file().queries.len(), 40);
        assert!(store.file().study_result.is_some());
        let screen = stable_screen(&mut app, &mut terminal);
        insta::assert_snapshot!(format!("study_done_{w}x{h}"), screen);
    }
}

#[test]
fn every_row_shows_at_the_smallest_accepted_size() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut store = new_session(dir.path(), "s.json", false, 3);
    let (app, _, _) = run_script(&mut store, 80, 24, keys(""), Drive::Sync);
    let ids = app.query.as_ref().expect("a query").ids.clone();
    for w in [40, 60, 99] {
        let mut t = Terminal::new(TestBackend::new(w, 19)).expect("terminal");
        t.draw(|f| f.render_widget(&app, f.area())).expect("draw");
        assert!(t.backend().to_string().contains("too small"), "{w}×19");
        let mut t = Terminal::new(TestBackend::new(w, 20)).expect("terminal");
        t.draw(|f| f.render_widget(&app, f.area())).expect("draw");
        let screen = t.backend().to_string();
        for (r, id) in ids.iter().enumerate() {
            let shown: String = id.chars().take(6).collect();
            assert!(
                screen.contains(&shown),
                "row {r} ({id}) missing at {w}×20:\n{screen}"
            );
        }
    }
}

#[test]
fn a_long_status_wraps_instead_of_being_cut() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut store = new_session(dir.path(), "s.json", false, 3);
    let (mut app, _, _) = run_script(&mut store, 80, 24, keys(""), Drive::Sync);
    app.status = Some(format!(
        "no Rerun viewer (`rerun`) on PATH. The recording is /home/someone/.cache/mixrank/\
         recordings/{}/p9_r099.rrd. Get the viewer with `pip install rerun-sdk==0.36.3` END",
        "0123456789abcdef".repeat(2)
    ));
    for (w, h) in [(80, 24), (120, 36)] {
        let mut t = Terminal::new(TestBackend::new(w, h)).expect("terminal");
        t.draw(|f| f.render_widget(&app, f.area())).expect("draw");
        let screen = t.backend().to_string();
        assert!(
            screen.contains("END"),
            "{w}×{h}: the message's end is cut:\n{screen}"
        );
        let ids = &app.query.as_ref().unwrap().ids;
        let last: String = ids[ids.len() - 1].chars().take(6).collect();
        assert!(
            screen.contains(&last),
            "{w}×{h}: the last row is gone:\n{screen}"
        );
    }
    // The real message, for a recording in the cache as long as its names get: the command to
    // run is whole at 80×24, the path on one line.
    let path = "/root/.cache/mixrank/recordings/maze-637c93d1bec90e1a-t-8-0c59629d8180-r6.rrd";
    app.status = Some(mixrank::viz::no_viewer_message(std::path::Path::new(path)));
    let mut t = Terminal::new(TestBackend::new(80, 24)).expect("terminal");
    t.draw(|f| f.render_widget(&app, f.area())).expect("draw");
    let screen = t.backend().to_string();
    for whole in ["pip install rerun-sdk==0.36.3", path] {
        assert!(screen.contains(whole), "80×24: `{whole}` is cut:\n{screen}");
    }
    // After an update the status also carries its times; the message still comes to its end
    // (the times give way where both do not fit), wrapped at spaces.
    (app.latency_ms, app.compute_ms) = (Some(123.0), Some(98.0));
    let words = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ");
    let message = words(app.status.as_deref().unwrap());
    for (w, h) in [(80, 24), (100, 30), (120, 36)] {
        let mut t = Terminal::new(TestBackend::new(w, h)).expect("terminal");
        t.draw(|f| f.render_widget(&app, f.area())).expect("draw");
        let rows: Vec<String> = (0..h)
            .map(|y| {
                (0..w)
                    .map(|x| t.backend().buffer()[(x, y)].symbol().to_string())
                    .collect()
            })
            .collect();
        let shown = words(&rows.join(" "));
        assert!(
            shown.contains(&message),
            "{w}×{h}: the message is cut:\n{}",
            rows.join("\n")
        );
    }
}
