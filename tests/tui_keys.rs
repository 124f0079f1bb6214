//! Key handling of the state machine as tables: (picks so far, action) → (picks, effect).

mod common;

use common::{keys, new_session, run_script, Drive};
use mixrank::tui::{Action, App, Effect};

/// An app showing its first query, with nothing picked.
fn ready_app() -> App {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut store = new_session(dir.path(), "s.json", false, 11);
    let (app, _, _) = run_script(&mut store, 80, 24, keys(""), Drive::Sync);
    assert_eq!(app.rows(), 6);
    app
}

#[derive(Debug, PartialEq)]
enum Kind {
    None,
    Submit,
    Open(usize),
    OpenQuery,
    Quit,
}

fn kind(app: &App, e: &Effect) -> Kind {
    match e {
        Effect::None => Kind::None,
        Effect::Submit(_) => Kind::Submit,
        Effect::OpenTrajectory(id) => Kind::Open(
            app.query
                .as_ref()
                .and_then(|q| q.ids.iter().position(|x| x == id))
                .unwrap_or(99),
        ),
        Effect::OpenQuery(_) => Kind::OpenQuery,
        Effect::Quit => Kind::Quit,
        Effect::StoreStudy(_) => Kind::None,
    }
}

#[test]
fn transitions() {
    use Action::*;
    let base = ready_app();
    // (actions before, the action, picks after, effect)
    let table: Vec<(Vec<Action>, Action, Vec<usize>, Kind)> = vec![
        (vec![], Pick(2), vec![2], Kind::None),
        // Top-k: the picks so far are submitted (and stay until the loop has stored them).
        (vec![Pick(3), Pick(1)], SubmitTop, vec![3, 1], Kind::Submit),
        // Nothing picked: top-k only says how it works.
        (vec![], SubmitTop, vec![], Kind::None),
        // Skip submits an empty ranking; with picks, the first `x` asks, the second drops them.
        (vec![], Skip, vec![], Kind::Submit),
        (vec![Pick(4)], Skip, vec![4], Kind::None),
        (vec![Pick(4), Skip], Skip, vec![], Kind::Submit),
        (vec![Pick(4), Skip, Down], Skip, vec![4], Kind::None),
        (vec![Pick(2)], Pick(2), vec![2], Kind::None),
        (vec![], Pick(6), vec![], Kind::None),
        (
            vec![Pick(0), Pick(1), Pick(2)],
            Pick(3),
            vec![0, 1, 2, 3],
            Kind::None,
        ),
        // The fifth pick implies the sixth.
        (
            vec![Pick(0), Pick(1), Pick(2), Pick(3)],
            Pick(5),
            vec![0, 1, 2, 3, 5, 4],
            Kind::None,
        ),
        (
            vec![Pick(0), Pick(1), Pick(2), Pick(3), Pick(5)],
            Confirm,
            vec![0, 1, 2, 3, 5, 4],
            Kind::Submit,
        ),
        // Undo of a complete ranking takes back the implied place too.
        (
            vec![Pick(0), Pick(1), Pick(2), Pick(3), Pick(5)],
            Undo,
            vec![0, 1, 2, 3],
            Kind::None,
        ),
        (vec![Pick(4)], Undo, vec![], Kind::None),
        (vec![], Undo, vec![], Kind::None),
        // Enter on an incomplete ranking picks the highlighted row.
        (vec![], Confirm, vec![0], Kind::None),
        (vec![Down, Down], Confirm, vec![2], Kind::None),
        (vec![Pick(0)], Confirm, vec![0, 1], Kind::None),
        (vec![Up, Up], Confirm, vec![0], Kind::None),
        (
            vec![Down, Down, Down, Down, Down, Down, Down],
            Confirm,
            vec![5],
            Kind::None,
        ),
        // `o` then a digit opens instead of picking.
        (vec![OpenPrefix], Pick(3), vec![], Kind::Open(3)),
        (vec![OpenPrefix, Back], Pick(3), vec![3], Kind::None),
        (vec![], Open(1), vec![], Kind::Open(1)),
        (vec![Pick(1)], OpenQuery, vec![1], Kind::OpenQuery),
        // Help swallows the next key.
        (vec![Help], Pick(0), vec![], Kind::None),
        (vec![Help], Quit, vec![], Kind::Quit),
        // With picks not yet submitted, the first `q` asks and the second quits.
        (vec![Pick(0)], Quit, vec![0], Kind::None),
        (vec![Pick(0), Quit], Quit, vec![0], Kind::Quit),
    ];
    for (before, action, picks, effect) in table {
        let mut app = base.clone();
        for a in &before {
            app.update(*a);
        }
        let e = app.update(action);
        assert_eq!(app.picks, picks, "{before:?} then {action:?}");
        assert_eq!(kind(&app, &e), effect, "{before:?} then {action:?}");
    }
}

#[test]
fn submission_ranks_items_best_first() {
    let mut app = ready_app();
    for a in [
        Action::Pick(4),
        Action::Pick(0),
        Action::Pick(1),
        Action::Pick(2),
        Action::Pick(3),
    ] {
        app.update(a);
    }
    let items = app
        .query
        .as_ref()
        .map(|q| q.step.selection.query.clone())
        .unwrap_or_default();
    match app.update(Action::Confirm) {
        Effect::Submit(s) => {
            assert_eq!(s.answer.query, items);
            let expect: Vec<usize> = [4, 0, 1, 2, 3, 5].iter().map(|&p| items[p]).collect();
            assert_eq!(s.answer.ranking, expect);
            assert_eq!(s.index, 0);
        }
        other => panic!("expected a submission, got {other:?}"),
    }
}

#[test]
fn nothing_to_pick_before_the_first_query() {
    let mut app = ready_app();
    app.query = None;
    for a in [
        Action::Pick(0),
        Action::Confirm,
        Action::Undo,
        Action::OpenPrefix,
        Action::OpenQuery,
    ] {
        assert_eq!(app.update(a), Effect::None);
        assert!(app.picks.is_empty());
    }
}

#[test]
fn quitting_with_an_unsaved_ranking_asks_first() {
    let mut app = ready_app();
    app.quit = false; // the script that drew the first query ended the loop
    app.unsaved = true;
    let first = app.update(Action::Quit);
    assert_eq!(kind(&app, &first), Kind::None);
    assert!(!app.quit);
    assert!(
        app.status.as_deref().unwrap_or("").contains("NOT SAVED"),
        "{:?}",
        app.status
    );
    // Another key in between withdraws the question.
    app.update(Action::Down);
    let asked_again = app.update(Action::Quit);
    assert_eq!(kind(&app, &asked_again), Kind::None);
    let second = app.update(Action::Quit);
    assert_eq!(kind(&app, &second), Kind::Quit);
    assert!(app.quit);
}

/// Picks not yet submitted are not dropped by one `q`: it says so, and a second quits.
#[test]
fn quitting_with_picks_in_progress_asks_first() {
    let mut app = ready_app();
    app.quit = false;
    app.update(Action::Pick(2));
    app.update(Action::Pick(0));
    let first = app.update(Action::Quit);
    assert_eq!(kind(&app, &first), Kind::None);
    assert!(
        app.status
            .as_deref()
            .unwrap_or("")
            .contains("2 picks not submitted: q again quits without them, t submits them"),
        "{:?}",
        app.status
    );
    assert_eq!(app.picks, [2, 0], "asking keeps the picks");
    let second = app.update(Action::Quit);
    assert_eq!(kind(&app, &second), Kind::Quit);

    // Another key answers the question: the prompt goes, and the next `q` asks afresh.
    let mut app = ready_app();
    app.update(Action::Pick(2));
    app.update(Action::Quit);
    app.update(Action::Down);
    assert_eq!(app.status, None);
    // A complete ranking is submitted by Enter, and the prompt says so.
    for p in [0, 1, 3, 4] {
        app.update(Action::Pick(p));
    }
    assert!(app.complete());
    app.update(Action::Quit);
    assert!(
        app.status
            .as_deref()
            .unwrap_or("")
            .ends_with("Enter submits"),
        "{:?}",
        app.status
    );
}

/// `=` on a complete ranking ties the implied last place with the one before (the two worst
/// are equally bad); again unties; undo takes the tie back with its places.
#[test]
fn the_implied_last_place_can_tie() {
    let mut app = ready_app();
    for p in [0, 1, 2, 3, 5] {
        app.update(Action::Pick(p));
    }
    assert!(app.complete());
    app.update(Action::Tie);
    assert_eq!(app.ties, [5]);
    assert_eq!(app.status.as_deref(), Some("places 5 and 6 tie"));
    let Effect::Submit(s) = app.clone().update(Action::Confirm) else {
        panic!("a complete ranking submits");
    };
    assert_eq!(s.answer.ties, [5]);
    app.update(Action::Tie);
    assert!(app.ties.is_empty());
    app.update(Action::Tie);
    app.update(Action::Undo);
    assert_eq!(app.picks, [0, 1, 2, 3]);
    assert!(app.ties.is_empty());
    assert_eq!(app.status, None, "the tie's message goes with it");
}

/// A ranking whose one tier holds every trajectory says nothing: Enter does not submit it and
/// says why; untying one place lets it go.
#[test]
fn a_ranking_that_ties_everything_is_not_submitted() {
    let mut app = ready_app();
    app.update(Action::Pick(0));
    for p in [1, 2, 3, 4] {
        app.update(Action::Tie);
        app.update(Action::Pick(p));
    }
    assert!(app.complete());
    assert!(!app.all_tied(), "the last place is still apart");
    app.update(Action::Tie);
    assert_eq!(app.ties, [1, 2, 3, 4, 5]);
    // The ranking panel offers no Enter for it, nor does a further digit's note.
    assert!(app.all_tied());
    app.update(Action::Pick(5));
    let status = app.status.clone().unwrap_or_default();
    assert!(status.starts_with("every trajectory ties"), "{status}");
    assert_eq!(app.update(Action::Confirm), Effect::None);
    let status = app.status.clone().unwrap_or_default();
    assert!(status.starts_with("every trajectory ties"), "{status}");
    app.update(Action::Tie);
    assert_eq!(app.ties, [1, 2, 3, 4]);
    assert!(!app.all_tied());
    let Effect::Submit(s) = app.update(Action::Confirm) else {
        panic!("a ranking with a last place apart submits");
    };
    assert_eq!(s.answer.ties, [1, 2, 3, 4]);
}

/// `annotate --stop-below`: a next query whose estimated information is below the threshold
/// ends the session instead of being shown; above it, the query is shown as usual.
#[test]
fn stopping_rule_ends_the_session_on_an_uninformative_query() {
    use mixrank::worker::WorkerEvent;
    let base = ready_app();
    let mut step = base.query.as_ref().expect("a query").step.clone();
    step.selection.information = Some(0.3);
    let event = |step: &mixrank::session::Step, generation| WorkerEvent::Ready {
        generation,
        step: Box::new(step.clone()),
    };
    let now = std::time::Instant::now();

    let mut stops = base.clone();
    stops.stop_below = Some(0.5);
    stops.apply(event(&step, stops.generation), now);
    assert!(stops.query.is_none());
    assert_eq!(stops.worker, mixrank::tui::WorkerState::Done);
    assert!(stops
        .status
        .as_deref()
        .unwrap_or("")
        .contains("below --stop-below 0.5"));
    // The reason stays on screen after a key replaces the status.
    stops.update(Action::Down);
    let mut t =
        ratatui::Terminal::new(ratatui::backend::TestBackend::new(100, 30)).expect("terminal");
    t.draw(|f| f.render_widget(&stops, f.area())).expect("draw");
    let screen = t.backend().to_string();
    assert!(
        screen.contains("Stopped: the next query carries 0.30 nats, below --stop-below"),
        "{screen}"
    );
    // The header numbers no query, and the footer offers only the keys that still work.
    let lines: Vec<&str> = screen.lines().collect();
    assert!(lines[0].contains("· stopped ·"), "{}", lines[0]);
    let footer = lines[lines.len() - 1];
    assert!(
        footer.contains("? help") && footer.contains("q quit"),
        "{footer}"
    );
    assert!(
        !footer.contains("rank") && !footer.contains("skip"),
        "{footer}"
    );

    let mut goes_on = base.clone();
    goes_on.stop_below = Some(0.2);
    goes_on.apply(event(&step, goes_on.generation), now);
    assert!(goes_on.query.is_some());
}

/// `p` plays the highlighted row's motion in the preview (the loop then redraws by itself) and
/// stops it; the preview follows the highlight.
#[test]
fn play_starts_and_stops_the_motion_preview() {
    let mut app = ready_app();
    assert!(!app.animating());
    // Drawn at 80 × 24 there is no preview to play in: `p` says where it shows instead.
    app.update(Action::Play);
    assert!(!app.animating());
    assert!(
        app.status.as_deref().unwrap_or("").contains("120 × 36"),
        "{:?}",
        app.status
    );
    let mut t =
        ratatui::Terminal::new(ratatui::backend::TestBackend::new(120, 36)).expect("terminal");
    t.draw(|f| f.render_widget(&app, f.area())).expect("draw");
    let first = app.preview().expect("the LunarLander set has motion");
    assert_eq!(app.update(Action::Play), Effect::None);
    assert!(app.animating());
    let t = app.playback_secs(first.duration()).expect("playing");
    assert!(t >= 0.0 && t <= first.duration() + 1.0);
    app.update(Action::Down);
    let second = app.preview().expect("every row has motion");
    assert_ne!(first, second, "the preview follows the highlight");
    app.update(Action::Play);
    assert!(!app.animating());
}

/// A pick that cannot be taken says why; the tie prompt of `=` goes once its tie is used or
/// undone, so it never describes a tie that no longer exists; a message goes once another key
/// changes the ranking; a key without a binding says so.
#[test]
fn refused_picks_say_why_and_the_tie_prompt_does_not_outlive_its_tie() {
    let mut app = ready_app();
    app.update(Action::Pick(2));
    app.update(Action::Pick(2));
    assert_eq!(app.status.as_deref(), Some("row 3 is ranked already"));
    app.update(Action::Pick(8));
    assert_eq!(app.status.as_deref(), Some("no row 9 (the rows are 1-6)"));
    assert_eq!(app.picks, vec![2]);

    app.update(Action::Tie);
    assert_eq!(
        app.status.as_deref(),
        Some("the next pick ties with place 1")
    );
    // Undo takes back the last thing asked for: the pending tie, then the pick.
    app.update(Action::Undo);
    assert_eq!(app.status.as_deref(), Some("no tie"));
    assert!(!app.tie_next);
    assert_eq!(app.picks, vec![2]);
    app.update(Action::Undo);
    assert_eq!(app.status, None, "undone: nothing is pending");
    assert!(app.picks.is_empty());

    app.update(Action::Pick(0));
    app.update(Action::Tie);
    // Moving the highlight keeps the pending tie in view.
    app.update(Action::Down);
    assert_eq!(
        app.status.as_deref(),
        Some("the next pick ties with place 1")
    );
    app.update(Action::Pick(1));
    assert_eq!(app.status, None, "the tie is used");
    assert_eq!((app.picks.clone(), app.ties.clone()), (vec![0, 1], vec![1]));

    // "nothing to undo" no longer stands once picks are made.
    app.update(Action::Undo);
    app.update(Action::Undo);
    app.update(Action::Undo);
    assert_eq!(app.status.as_deref(), Some("nothing to undo: no pick yet"));
    app.update(Action::Pick(3));
    assert_eq!(app.status, None);
    // A refusal stays until something changes.
    app.update(Action::Pick(3));
    assert_eq!(app.status.as_deref(), Some("row 4 is ranked already"));
    app.update(Action::Down);
    assert_eq!(app.status, None, "the highlight moved");
    app.unbound_key(ratatui::crossterm::event::KeyCode::Char('z'));
    assert_eq!(
        app.status.as_deref(),
        Some("`z` does nothing here: ? lists the keys")
    );
    // On a complete ranking a digit says what is left to do.
    for r in [0, 1, 2, 4] {
        app.update(Action::Pick(r));
    }
    assert!(app.complete());
    app.update(Action::Pick(5));
    assert!(
        app.status
            .as_deref()
            .is_some_and(|s| s.starts_with("the ranking is complete (row 6 last, implied)")),
        "{:?}",
        app.status
    );
}

/// While the terminal is too small to show the query, digits pick nothing (the annotator could
/// not see what they picked); at a size that shows it, the same keys pick.
#[test]
fn a_terminal_too_small_takes_no_picks() {
    for ((w, h), expected) in [((40, 10), vec![]), ((80, 24), vec![0, 1])] {
        let dir = tempfile::tempdir().expect("tempdir");
        let mut store = new_session(dir.path(), "s.json", false, 11);
        let (app, _, _) = run_script(&mut store, w, h, keys("12"), Drive::Sync);
        assert!(app.query.is_some(), "{w}×{h}: the query is there");
        assert_eq!(app.picks, expected, "{w}×{h}");
    }
}

/// A skip teaches nothing, so the header does not count it as an answer; a resume counts the
/// same from the file.
#[test]
fn skips_are_counted_apart_from_answers() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut store = new_session(dir.path(), "s.json", false, 11);
    let (app, terminal, _) = run_script(&mut store, 100, 30, keys("x123456\n"), Drive::Sync);
    assert_eq!((app.answers, app.skipped), (2, 1));
    let header: String = (0..100)
        .map(|x| terminal.backend().buffer()[(x, 0)].symbol().to_string())
        .collect();
    assert!(header.contains("1 answer, 1 skipped"), "{header}");
    let (resumed, _, _) = run_script(&mut store, 100, 30, keys(""), Drive::Sync);
    assert_eq!((resumed.answers, resumed.skipped), (2, 1));
}

/// A short ranking panel still shows the best pick: the hint moves into its border, and the
/// picks go into two columns when one is too short (before, it scrolled place 1 away just when
/// the person checks the ranking before submitting).
#[test]
fn a_short_ranking_panel_keeps_every_pick_in_view() {
    let mut app = ready_app();
    for p in [2, 0, 4, 1, 3] {
        app.update(Action::Pick(p));
    }
    assert!(app.complete());
    for height in [20, 21, 22, 24] {
        let mut t = ratatui::Terminal::new(ratatui::backend::TestBackend::new(80, height))
            .expect("terminal");
        t.draw(|f| f.render_widget(&app, f.area())).expect("draw");
        let screen = t.backend().to_string();
        for place in 1..=6 {
            assert!(
                screen.contains(&format!("{place}. [")),
                "80×{height}:\n{screen}"
            );
        }
        assert!(screen.contains("Enter submits"), "80×{height}:\n{screen}");
    }
}

/// While the next query is computed, the panel and the status name the same stage, the motion
/// panel blames no row, and the footer offers only the keys that do something.
#[test]
fn the_waiting_screen_agrees_with_itself() {
    let mut app = ready_app();
    for p in [0, 1, 2, 3, 4] {
        app.update(Action::Pick(p));
    }
    assert_eq!(
        kind(&app, &app.clone().update(Action::Confirm)),
        Kind::Submit
    );
    app.submitted(app.generation + 1, std::time::Instant::now());
    let mut t =
        ratatui::Terminal::new(ratatui::backend::TestBackend::new(120, 36)).expect("terminal");
    t.draw(|f| f.render_widget(&app, f.area())).expect("draw");
    let screen = t.backend().to_string();
    assert!(screen.contains("updating the posterior"), "{screen}");
    assert!(screen.contains("sampling"), "{screen}");
    assert!(!screen.contains("no motion for this row"), "{screen}");
    let footer = screen.lines().last().expect("a footer");
    assert!(
        footer.contains("? help") && !footer.contains("rank"),
        "{footer}"
    );
}

/// `u` with nothing picked says so (an old status such as "opened …" stayed on screen).
#[test]
fn undo_with_nothing_to_undo_says_so() {
    let mut app = ready_app();
    app.status = Some("opened p1 in Rerun".into());
    app.update(Action::Undo);
    assert_eq!(app.status.as_deref(), Some("nothing to undo: no pick yet"));
}

/// A tier of more than 6 trajectories (at K = 9) stands for more orders than the likelihood
/// sums over: `=` says so instead of building an answer that the session could not read back.
#[test]
fn a_tie_beyond_six_in_one_tier_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let engine = mixrank::engine::EngineConfig {
        query_size: 9,
        ..Default::default()
    };
    let mut store = common::new_session_with(dir.path(), "k9.json", false, 5, engine);
    let (mut app, _, _) = run_script(&mut store, 120, 36, keys(""), Drive::Sync);
    assert_eq!(app.rows(), 9);
    app.update(Action::Pick(0));
    for p in 1..6 {
        app.update(Action::Tie);
        app.update(Action::Pick(p));
    }
    assert_eq!(app.ties, [1, 2, 3, 4, 5], "a tier of six is fine");
    app.update(Action::Tie);
    assert!(!app.tie_next);
    assert!(
        app.status
            .as_deref()
            .unwrap_or("")
            .contains("no tie: ties stand for 5040 orders"),
        "{:?}",
        app.status
    );

    // A last tier holding every item left costs no orders, whatever its size: the last seven
    // of nine equally bad.
    let (mut app, _, _) = run_script(&mut store, 120, 36, keys(""), Drive::Sync);
    app.update(Action::Pick(0));
    app.update(Action::Pick(1));
    app.update(Action::Pick(2));
    for p in 3..8 {
        app.update(Action::Tie);
        app.update(Action::Pick(p));
    }
    assert!(app.complete());
    app.update(Action::Tie);
    assert_eq!(app.ties, [3, 4, 5, 6, 7, 8], "{:?}", app.status);
    assert_eq!(app.status.as_deref(), Some("places 8 and 9 tie"));
}
