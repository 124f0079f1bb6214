//! A scripted whole session through the real event loop and the real worker thread: pick, undo,
//! submit, quit, resume; the resumed session shows the query the original would have shown.

mod common;

use common::{keys, lunar, new_session, run_script, Drive};
use mixrank::session::{SessionEngines, SessionStore};
use mixrank::tui::WorkerState;

#[test]
fn pick_undo_submit_quit_resume() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut store = new_session(dir.path(), "s.json", false, 5);
    let path = store.path().to_path_buf();
    // Query 1: pick 3,1, undo, pick 2,6,4,5 (1 implied), submit. Query 2: full ranking via
    // Enter on highlighted rows after an undo, submit. Query 3: open row 2, pick one, quit.
    let script = "|31u2645\n|\n\n\x08\n\n\n\n\n|o2s4q";
    let (app, _, replay) = run_script(&mut store, 100, 30, keys(script), Drive::Thread);
    assert!(app.quit);
    let file = SessionStore::read(&path).expect("session reads back");
    assert_eq!(file.queries.len(), 2);
    let q0 = &file.queries[0];
    let pos = |id: &String| q0.items.iter().position(|x| x == id).map(|p| p + 1);
    let order: Vec<_> = q0
        .ranking
        .iter()
        .map(pos)
        .map(Option::unwrap_or_default)
        .collect();
    assert_eq!(order, vec![3, 2, 6, 4, 5, 1]);
    // Rows picked by Enter follow the highlight: 1, 2, (undo of 2 re-highlights 2) 2, 3, 4, 5.
    let q1 = &file.queries[1];
    let pos1 = |id: &String| q1.items.iter().position(|x| x == id).map(|p| p + 1);
    let order1: Vec<_> = q1
        .ranking
        .iter()
        .map(pos1)
        .map(Option::unwrap_or_default)
        .collect();
    assert_eq!(order1, vec![1, 2, 3, 4, 5, 6]);
    assert!(q0.instruction.is_some() && q0.seconds >= 0.0 && !q0.timestamp.is_empty());
    assert_eq!(app.worker, WorkerState::Ready);
    let shown_before_quit = app
        .query
        .as_ref()
        .map(|q| q.ids.clone())
        .expect("query 3 shown");
    assert_eq!(app.query.as_ref().map(|q| q.step.index), Some(2));
    // The replay ran on its own thread; it may or may not have reported before quitting.
    let _ = replay;

    // Resume: the same third query, from the stored answers alone.
    let mut resumed = SessionStore::open(&path, &lunar()).expect("resume");
    let (app2, _, _) = run_script(&mut resumed, 80, 24, keys("|q"), Drive::Thread);
    let shown_after_resume = app2
        .query
        .as_ref()
        .map(|q| q.ids.clone())
        .expect("query shown");
    assert_eq!(shown_after_resume, shown_before_quit);
    assert_eq!(app2.answers, 2);
    assert_eq!(SessionStore::read(&path).expect("reads").queries.len(), 2);
}

#[test]
fn resume_reproduces_the_next_query_for_every_prefix() {
    // The original learner answers 4 queries; a learner rebuilt from each stored prefix chooses
    // the same next query.
    let dir = tempfile::tempdir().expect("tempdir");
    let store = new_session(dir.path(), "s.json", false, 9);
    let mut original = SessionEngines::from_file(lunar(), store.file()).expect("learner");
    let never = || false;
    let mut steps = Vec::new();
    for _ in 0..4 {
        let step = original
            .step(&never, &mut |_| {})
            .expect("step")
            .expect("a query");
        let mut ranking = step.selection.query.clone();
        ranking.reverse();
        steps.push(step.clone());
        original
            .add(
                step.role,
                mixrank::model::Answer {
                    query: step.selection.query,
                    ranking,
                    ties: Vec::new(),
                },
            )
            .expect("add");
    }
    for (n, expected) in steps.iter().enumerate() {
        let mut rebuilt = SessionEngines::from_file(lunar(), store.file()).expect("learner");
        rebuilt.sync(&original.answers()[..n]).expect("sync");
        let step = rebuilt
            .step(&never, &mut |_| {})
            .expect("step")
            .expect("a query");
        assert_eq!(step.selection.query, expected.selection.query, "query {n}");
        assert_eq!(step.instruction, expected.instruction, "instruction {n}");
    }
}

/// A set of exactly K items has one distinct query: after it the session is complete, not failed.
#[test]
fn a_set_of_k_items_completes_after_its_only_query() {
    use mixrank::engine::EngineConfig;
    use mixrank::model::Answer;
    use mixrank::query::Method;
    use mixrank::session::SessionConfig;
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("six.csv");
    let rows: String = (0..6)
        .map(|i| format!("t{i},{}\n", i as f64 * 0.5))
        .collect();
    std::fs::write(&csv, format!("id,a\n{rows}")).unwrap();
    let set = std::sync::Arc::new(mixrank::dataset::load_file(&csv).unwrap());
    let config = SessionConfig {
        method: Method::InfoGain,
        study: false,
        seed: 1,
        engine: EngineConfig::default(),
    };
    let mut engines = SessionEngines::new(set, config).unwrap();
    assert!(!engines.is_complete());
    let step = engines
        .step(&|| false, &mut |_| {})
        .unwrap()
        .expect("the only query");
    let query = step.selection.query.clone();
    engines
        .add(
            step.role,
            Answer {
                ranking: query.clone(),
                query,
                ties: Vec::new(),
            },
        )
        .unwrap();
    assert!(engines.is_complete());
    assert!(engines.step(&|| false, &mut |_| {}).unwrap().is_none());
    // Complete, but not a study: nothing to evaluate, so no study result is stored or shown.
    assert!(engines.study_result(&|| false).unwrap().is_none());
}

/// Honest answers: `t` submits the picks so far as the best ones (top-k), `x` skips a query
/// ("can't tell"); both are stored, survive a resume (the same next query), and export.
#[test]
fn top_k_and_skipped_answers_are_stored_resumed_and_exported() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut store = new_session(dir.path(), "s.json", false, 9);
    let path = store.path().to_path_buf();
    // Query 1: the best two, then t. Query 2: skipped. Query 3: a full ranking. Then quit.
    let script = "|42t|x|12345\n|q";
    let (app, _, _) = run_script(&mut store, 100, 30, keys(script), Drive::Thread);
    assert!(app.quit);
    let file = SessionStore::read(&path).expect("session reads back");
    assert_eq!(file.queries.len(), 3);
    let q0 = &file.queries[0];
    assert_eq!(q0.ranking, vec![q0.items[3].clone(), q0.items[1].clone()]);
    assert!(file.queries[1].ranking.is_empty(), "skipped");
    assert_eq!(file.queries[2].ranking.len(), 6);
    // The skipped query is never asked again.
    let skipped = &file.queries[1].items;
    assert!(file.queries[2].items != *skipped);
    let shown_before_quit = app.query.as_ref().map(|q| q.ids.clone()).expect("query 4");

    let mut resumed = SessionStore::open(&path, &lunar()).expect("resume");
    let (app2, _, _) = run_script(&mut resumed, 80, 24, keys("|q"), Drive::Thread);
    assert_eq!(
        app2.query.as_ref().map(|q| q.ids.clone()),
        Some(shown_before_quit)
    );
    assert_eq!(app2.answers, 3);

    let out = dir.path().join("model.json");
    assert_cmd::Command::cargo_bin("mixrank")
        .unwrap()
        .args(["export", "--session"])
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let model: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let text = model.to_string();
    assert!(text.contains(&q0.ranking[0]), "{text:.200}");
}

/// Ties: `=` joins the next pick to the previous one's tier; the tie is stored in the session,
/// survives a resume (the same next query: the learner saw the same tied answer) and export,
/// and `u` takes a tied pick back with its tie.
#[test]
fn tied_answers_are_stored_resumed_and_exported() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut store = new_session(dir.path(), "s.json", false, 13);
    let path = store.path().to_path_buf();
    // Query 1: 3 = 1, then 5, 2, 4 (6 implied). Query 2: 2 = 6 picked, taken back with u,
    // then 2, 6 strict and the rest. Then quit.
    let script = "|3=1524\n|2=6u6134\n|q";
    let (app, _, _) = run_script(&mut store, 100, 30, keys(script), Drive::Thread);
    assert!(app.quit);
    let file = SessionStore::read(&path).expect("session reads back");
    assert_eq!(file.queries.len(), 2);
    let q0 = &file.queries[0];
    assert_eq!(q0.ranking[..2], [q0.items[2].clone(), q0.items[0].clone()]);
    assert_eq!(q0.ties, vec![1], "place 2 ties with place 1");
    assert!(
        file.queries[1].ties.is_empty(),
        "the tie went with its undone pick"
    );
    let shown_before_quit = app.query.as_ref().map(|q| q.ids.clone()).expect("query 3");

    let mut resumed = SessionStore::open(&path, &lunar()).expect("resume");
    let (app2, _, _) = run_script(&mut resumed, 80, 24, keys("|q"), Drive::Thread);
    assert_eq!(
        app2.query.as_ref().map(|q| q.ids.clone()),
        Some(shown_before_quit)
    );

    let out = dir.path().join("model.json");
    assert_cmd::Command::cargo_bin("mixrank")
        .unwrap()
        .args(["export", "--session"])
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let model: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(model["queries"][0]["ties"], serde_json::json!([1]));
}
