//! Session files: crash safety, and clear errors (never an overwrite) for truncated, corrupt,
//! foreign, future-version and mismatched-set files; export, study and report end to end.

mod common;

use std::path::Path;

use assert_cmd::Command;
use common::{lunar, new_session, new_session_with};
use mixrank::dataset;
use mixrank::model::Answer;
use mixrank::session::{QueryRecord, SessionEngines, SessionStore};
use predicates::prelude::*;
use serde_json::json;

/// Answers `n` queries of `store` with a fixed simulated expert, recording each durably.
fn answer(store: &mut SessionStore, n: usize) {
    let mut learner = SessionEngines::from_file(lunar(), store.file()).expect("learner");
    let truth = mixrank::model::Params {
        alpha: vec![0.6, 0.4],
        omega: vec![
            0.0, 0.0, -1.0, 0.0, 0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0, 0.0, 0.5, 0.0, 1.0, 0.0,
        ],
        d: 8,
    };
    let mut rng = mixrank::rng::seeded(99);
    for _ in 0..n {
        let Some(step) = learner.step(&|| false, &mut |_| {}).expect("step") else {
            break;
        };
        let query = step.selection.query.clone();
        let ranking = truth.sample_ranking(learner.features(), &query, &mut rng);
        let id = |i: &usize| lunar().trajectories[*i].id.clone();
        store
            .record(QueryRecord {
                index: step.index,
                role: step.role,
                method: step.selection.method,
                items: query.iter().map(id).collect(),
                instruction: step.instruction.clone(),
                information: step.selection.information,
                ranking: ranking.iter().map(id).collect(),
                ties: Vec::new(),
                seconds: 1.0,
                timestamp: "2025-01-01T00:00:00+00:00".into(),
            })
            .expect("record");
        learner
            .add(
                step.role,
                Answer {
                    query,
                    ranking,
                    ties: Vec::new(),
                },
            )
            .expect("add");
    }
}

/// Skips the session's next query ("can't tell").
fn skip(store: &mut SessionStore) {
    let mut learner = SessionEngines::from_file(lunar(), store.file()).expect("learner");
    let step = learner
        .step(&|| false, &mut |_| {})
        .expect("step")
        .expect("a query");
    let id = |i: &usize| lunar().trajectories[*i].id.clone();
    store
        .record(QueryRecord {
            index: step.index,
            role: step.role,
            method: step.selection.method,
            items: step.selection.query.iter().map(id).collect(),
            instruction: step.instruction.clone(),
            information: step.selection.information,
            ranking: Vec::new(),
            ties: Vec::new(),
            seconds: 1.0,
            timestamp: "2025-01-01T00:00:00+00:00".into(),
        })
        .expect("record");
}

fn mixrank() -> Command {
    Command::cargo_bin("mixrank").expect("binary")
}

/// `annotate --session path` fails naming `what`, and leaves the file byte for byte.
fn refuses(path: &Path, what: &str) {
    let before = std::fs::read(path).expect("read");
    let err = SessionStore::open(path, &lunar())
        .expect_err("must not open")
        .to_string();
    assert!(err.contains(what), "{err}");
    mixrank()
        .args(["annotate", "--session"])
        .arg(path)
        .assert()
        .failure()
        .stderr(predicate::str::contains(what));
    assert_eq!(
        std::fs::read(path).expect("read"),
        before,
        "file was modified"
    );
}

#[test]
fn bad_files_get_clear_errors_and_are_never_overwritten() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut store = new_session(dir.path(), "good.json", false, 1);
    answer(&mut store, 3);
    let good = std::fs::read(store.path()).expect("read");
    let text = String::from_utf8(good.clone()).expect("utf8");

    let truncated = dir.path().join("truncated.json");
    std::fs::write(&truncated, &good[..good.len() / 2]).expect("write");
    refuses(&truncated, "truncated");

    let empty = dir.path().join("empty.json");
    std::fs::write(&empty, b"").expect("write");
    refuses(&empty, "empty");

    let corrupt = dir.path().join("corrupt.json");
    std::fs::write(&corrupt, text.replacen("\"queries\"", "\"queries\" ]", 1)).expect("write");
    refuses(&corrupt, "not valid JSON");

    let foreign = dir.path().join("foreign.json");
    std::fs::write(&foreign, br#"{"name": "lunar_lander", "trajectories": []}"#).expect("write");
    refuses(&foreign, "not a mixrank session");

    let future = dir.path().join("future.json");
    std::fs::write(
        &future,
        text.replacen("\"version\": 1", "\"version\": 7", 1),
    )
    .expect("write");
    refuses(&future, "newer mixrank");

    let other = dataset::load("synthetic").expect("synthetic");
    let mismatched = dir.path().join("mismatched.json");
    std::fs::write(
        &mismatched,
        text.replacen(&lunar().content_hash(), &other.content_hash(), 1),
    )
    .expect("write");
    refuses(&mismatched, "refusing to mix sets");

    let bad_ranking = dir.path().join("bad_ranking.json");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
    v["queries"][1]["ranking"][0] = v["queries"][1]["ranking"][1].clone();
    std::fs::write(&bad_ranking, serde_json::to_vec(&v).expect("json")).expect("write");
    refuses(&bad_ranking, "queries[1]");
    // A field of the wrong type is placed by line and column.
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
    v["queries"][1]["seconds"] = json!("x");
    let typed = dir.path().join("typed.json");
    std::fs::write(&typed, serde_json::to_vec_pretty(&v).expect("json")).expect("write");
    refuses(&typed, "expected f64 at line ");
    // An id that is not in the query is named.
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
    v["queries"][1]["ranking"][0] = json!("p0_r000_typo");
    let stranger = dir.path().join("stranger.json");
    std::fs::write(&stranger, serde_json::to_vec(&v).expect("json")).expect("write");
    refuses(
        &stranger,
        "the ranking names `p0_r000_typo`, which is not one of the query's items",
    );
}

#[test]
fn a_crash_mid_write_loses_nothing_submitted() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut store = new_session(dir.path(), "s.json", false, 2);
    for n in 1..=3 {
        answer(&mut store, 1);
        // After each record() returns, the file on disk holds every submitted answer.
        let on_disk = SessionStore::open(store.path(), &lunar()).expect("reopen");
        assert_eq!(on_disk.file().queries.len(), n);
    }
    // A writer killed between creating and renaming its temporary file leaves only that
    // temporary file behind; the session itself is the previous complete version.
    let tmp = dir.path().join(".s.json.tmp-4242");
    std::fs::write(&tmp, b"{\"format\": \"mixrank-se").expect("write");
    let on_disk = SessionStore::open(store.path(), &lunar()).expect("reopen");
    assert_eq!(on_disk.file().queries.len(), 3);
    assert_eq!(on_disk.file().queries.len(), store.file().queries.len());
    assert_eq!(
        on_disk.file().queries[2].ranking,
        store.file().queries[2].ranking
    );
}

/// A read-only session (one kept as it is on purpose) is not resumed: resuming would replace
/// it at the first answer. Any file that mixrank does replace keeps its permissions.
#[cfg(unix)]
#[test]
fn a_read_only_session_is_refused_and_replaced_files_keep_their_mode() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().expect("tempdir");
    let mut store = new_session(dir.path(), "kept.json", false, 3);
    answer(&mut store, 2);
    let path = store.path().to_path_buf();
    let before = std::fs::read(&path).expect("read");
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o444)).expect("chmod");
    mixrank()
        .args(["annotate", "--session"])
        .arg(&path)
        .assert()
        .failure()
        .stderr(predicate::str::contains("kept.json"))
        .stderr(predicate::str::contains("the session file is read-only"));
    assert_eq!(std::fs::read(&path).expect("read"), before);
    let mode = |p: &Path| std::fs::metadata(p).expect("stat").permissions().mode() & 0o777;
    assert_eq!(mode(&path), 0o444);

    let shared = dir.path().join("shared.json");
    std::fs::write(&shared, b"{}").expect("write");
    std::fs::set_permissions(&shared, std::fs::Permissions::from_mode(0o640)).expect("chmod");
    mixrank::fsutil::write_atomic(&shared, b"{\"a\": 1}").expect("write");
    assert_eq!(mode(&shared), 0o640);
}

/// A session path under a file (`a.json/s.json`) is named as such, not as a folder that could
/// not be made.
#[test]
fn a_session_path_under_a_file_says_so() {
    use mixrank::engine::EngineConfig;
    use mixrank::query::Method;
    use mixrank::session::SessionConfig;
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("a.json");
    std::fs::write(&file, b"{}").expect("write");
    let config = SessionConfig {
        method: Method::InfoGain,
        study: false,
        seed: 1,
        engine: EngineConfig::default(),
    };
    let Err(err) = SessionStore::create(&file.join("s.json"), &lunar(), "lunar_lander", config)
    else {
        panic!("a session under a file is refused");
    };
    let err = err.to_string();
    assert!(
        err.contains("a.json is a file, so it cannot hold the session"),
        "{err}"
    );
}

#[test]
fn conflicting_flags_on_resume_are_named() {
    let dir = tempfile::tempdir().expect("tempdir");
    let store = new_session(dir.path(), "s.json", false, 3);
    mixrank()
        .args([
            "annotate",
            "--method",
            "random",
            "--query-size",
            "5",
            "--sampler",
            "elliptical",
            "--warm-start",
            "--first-query",
            "prior",
            "--session",
        ])
        .arg(store.path())
        .assert()
        .failure()
        .stderr(predicate::str::contains(
            "--method random (the session uses ig)",
        ))
        .stderr(predicate::str::contains(
            "--sampler elliptical (the session uses paper)",
        ))
        .stderr(predicate::str::contains(
            "--warm-start (the session starts its chains from the prior)",
        ))
        .stderr(predicate::str::contains(
            "--first-query prior (the session uses random)",
        ))
        .stderr(predicate::str::contains(
            "--query-size 5 (the session uses 6)",
        ));
    // A study session follows its protocol: the message says so, not "uses ig".
    let study = new_session(dir.path(), "study.json", true, 3);
    mixrank()
        .args(["annotate", "--method", "random", "--session"])
        .arg(study.path())
        .assert()
        .failure()
        .stderr(predicate::str::contains(
            "--method random (a study session asks ig and random queries by its protocol)",
        ));
}

/// The settings of `--modes auto` are compared one by one on resume, each named; given to a
/// session of a fixed M they are refused, not silently dropped.
#[test]
fn auto_mode_settings_on_resume_are_named() {
    let dir = tempfile::tempdir().expect("tempdir");
    let engine = mixrank::engine::EngineConfig::auto_modes(5);
    let auto = new_session_with(dir.path(), "auto.json", false, 3, engine);
    let fixed = new_session(dir.path(), "fixed.json", false, 3);
    let resume = |path: &Path, flags: &[&str]| {
        mixrank()
            .arg("annotate")
            .args(flags)
            .arg("--session")
            .arg(path)
            .assert()
            .failure()
    };
    resume(auto.path(), &["--modes", "auto", "--max-modes", "3"]).stderr(
        predicate::str::contains("--max-modes 3 (the session uses 5)")
            .and(predicate::str::contains("--modes auto (").not()),
    );
    resume(auto.path(), &["--modes-concentration", "0.5"]).stderr(predicate::str::contains(
        "--modes-concentration 0.5 (the session uses 0.05)",
    ));
    resume(fixed.path(), &["--max-modes", "3"]).stderr(predicate::str::contains(
        "--max-modes 3 (a setting of --modes auto; the session learns M = 2)",
    ));
    // --modes auto runs its allocation sweeps whatever --sampler says: the command line that
    // made the session resumes it, and only a sampler auto cannot run is named.
    resume(
        auto.path(),
        &["--modes", "auto", "--sampler", "allocations", "--seed", "3"],
    )
    .stderr(predicate::str::contains("conflict").not());
    resume(auto.path(), &["--sampler", "elliptical"]).stderr(predicate::str::contains(
        "--sampler elliptical (the session learns --modes auto, which runs its own allocation \
         sweeps)",
    ));
}

/// Flags that a new session could not use are refused before the terminal is asked for: the
/// stopping rule of a study or of random queries, a method beside --study, a first query from
/// the prior for random queries, the settings of --modes auto without it.
#[test]
fn flags_a_session_would_not_use_are_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let new = dir.path().join("new.json");
    for (flags, message) in [
        (
            &["--study", "--stop-below", "1"][..],
            "a study asks all of its queries",
        ),
        (
            &["--method", "random", "--stop-below", "1"][..],
            "this session's queries are random",
        ),
        (&["--study", "--method", "volume"][..], "drop --method"),
        (
            &["--method", "random", "--first-query", "prior"][..],
            "random queries are not chosen",
        ),
        (
            &["--max-modes", "3"][..],
            "--max-modes is a setting of --modes auto",
        ),
    ] {
        mixrank()
            .arg("annotate")
            .args(flags)
            .arg("--session")
            .arg(&new)
            .assert()
            .failure()
            .stderr(predicate::str::contains(message));
        assert!(!new.exists());
    }
    // ...and a resumed study or random session is not stopped early either.
    let study = new_session(dir.path(), "study.json", true, 3);
    mixrank()
        .args(["annotate", "--stop-below", "1", "--session"])
        .arg(study.path())
        .assert()
        .failure()
        .stderr(predicate::str::contains("a study asks all of its queries"));
}

#[test]
fn annotate_without_a_terminal_fails_cleanly() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("new.json");
    mixrank()
        .args(["annotate", "--seed", "1", "--session"])
        .arg(&path)
        .assert()
        .failure()
        .stdout(predicate::str::is_empty())
        .stderr(predicate::str::contains("interactive terminal"));
    assert!(
        !path.exists(),
        "a session file was created without a terminal"
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

/// A lock file removed by hand while its session is open: a second mixrank can then open the
/// session, but the first one's next save is refused (its answer is not written over the
/// second one's), and with no second one the first takes its lock anew and saves.
#[test]
fn a_removed_lock_file_never_lets_two_writers_overwrite_each_other() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut first = new_session(dir.path(), "s.json", false, 1);
    let lock = first.lock().expect("lock");
    first.keep_lock(lock);
    let lock_file = dir.path().join(".s.json.lock");
    std::fs::remove_file(&lock_file).unwrap();
    answer(&mut first, 1);
    assert!(lock_file.exists(), "taken anew on the save");
    assert_eq!(SessionStore::read(first.path()).unwrap().queries.len(), 1);

    std::fs::remove_file(&lock_file).unwrap();
    let mut second = SessionStore::open(first.path(), &lunar()).expect("open");
    let lock = second
        .lock()
        .expect("the lock file is gone, so the second opener locks");
    second.keep_lock(lock);
    answer(&mut second, 1);
    let record = first.file().queries[0].clone();
    let err = first.record(record).expect_err("the first may not save");
    let err = err.to_string();
    assert!(
        err.contains("not saved") && err.contains("another mixrank"),
        "{err}"
    );
    assert_eq!(SessionStore::read(first.path()).unwrap().queries.len(), 2);
    // Once the second has quit, the lock is free, but the file is no longer what the first
    // saved: its retry is refused too, and the second's answer stays.
    drop(second);
    let record = first.file().queries[0].clone();
    let err = first
        .record(record)
        .expect_err("the file changed since")
        .to_string();
    assert!(err.contains("the file changed since"), "{err}");
    assert_eq!(SessionStore::read(first.path()).unwrap().queries.len(), 2);
    // ...and the first's answers, the refused one too, are kept beside the file, not lost.
    let kept = first.kept_aside_path();
    assert!(err.contains(&kept.display().to_string()), "{err}");
    assert_eq!(SessionStore::read(&kept).unwrap().queries.len(), 2);
    assert!(first.changed_on_disk());
    drop(first);
    std::fs::remove_file(&kept).unwrap();

    // An output written over a session (open or not) is refused before anything is written.
    let before = std::fs::read(dir.path().join("s.json")).unwrap();
    mixrank()
        .args(["datasets", "export", "synthetic", "--out"])
        .arg(dir.path().join("s.json"))
        .assert()
        .failure()
        .stderr(predicate::str::contains("is a mixrank session file"));
    assert_eq!(std::fs::read(dir.path().join("s.json")).unwrap(), before);
}

#[test]
fn a_session_is_locked_while_open() {
    let dir = tempfile::tempdir().expect("tempdir");
    let store = new_session(dir.path(), "s.json", false, 1);
    let held = store.lock().expect("first lock");
    let other = SessionStore::open(store.path(), &lunar()).expect("open");
    let err = other.lock().expect_err("second lock").to_string();
    assert!(
        err.contains("s.json") && err.contains("another mixrank"),
        "{err}"
    );
    assert!(err.contains(&std::process::id().to_string()), "{err}");
    // The binary refuses too, naming the holder, and changes nothing.
    let before = std::fs::read(store.path()).unwrap();
    mixrank()
        .args(["annotate", "--session"])
        .arg(store.path())
        .assert()
        .failure()
        .stderr(predicate::str::contains("another mixrank"));
    assert_eq!(std::fs::read(store.path()).unwrap(), before);
    // A lock ends with its holder (the kernel drops it for a killed process too). A child that
    // another test spawns in these moments shares the lock's file until its exec closes it,
    // so the second lock may take a few tries.
    let lock_file = dir.path().join(".s.json.lock");
    assert!(lock_file.exists());
    // Nothing is written over the lock of an open session.
    mixrank()
        .args(["export", "--session"])
        .arg(store.path())
        .arg("--out")
        .arg(&lock_file)
        .assert()
        .failure()
        .stderr(predicate::str::contains("is the lock file of session"));
    drop(held);
    // A clean release leaves no lock file behind.
    assert!(!lock_file.exists());
    let mut tries = 0;
    let again = loop {
        match other.lock() {
            Ok(lock) => break lock,
            Err(e) => {
                tries += 1;
                assert!(tries < 200, "lock after release: {e}");
                std::thread::sleep(std::time::Duration::from_millis(10));
            }
        }
    };
    assert!(lock_file.exists());
    drop(again);
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("s.json")]);
}

#[test]
fn stray_temporaries_of_an_interrupted_save_are_removed() {
    let dir = tempfile::tempdir().expect("tempdir");
    let store = new_session(dir.path(), "s.json", false, 1);
    let stray = dir.path().join(".s.json.tmp-4242-0");
    std::fs::write(&stray, b"{}").unwrap();
    let unrelated = dir.path().join(".other.json.tmp-4242-0");
    std::fs::write(&unrelated, b"{}").unwrap();
    assert_eq!(store.remove_stray_temporaries(), vec![stray.clone()]);
    assert!(!stray.exists() && unrelated.exists());
}

#[test]
fn a_bad_stored_configuration_names_the_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let store = new_session(dir.path(), "s.json", false, 1);
    let path = store.path().to_path_buf();
    // A million modes or 10^12 steps per chain are named too (they ran on without an end).
    for (field, bad) in [
        ("modes", "0"),
        ("modes", "1000000"),
        ("chains", "0"),
        ("steps", "1000000000000"),
        ("cooling", "5"),
        ("omega_std", "0"),
    ] {
        let text = std::fs::read_to_string(&path).unwrap();
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let engine = &mut v["config"]["engine"];
        let slot = match field {
            "modes" => &mut engine["modes"],
            "chains" => &mut engine["mh"]["chains"],
            "steps" => &mut engine["mh"]["steps"],
            "cooling" => &mut engine["anneal"]["cooling"],
            _ => &mut engine["prior"]["omega_std"],
        };
        *slot = serde_json::from_str(bad).unwrap();
        let bad_path = dir.path().join(format!("bad-{field}.json"));
        std::fs::write(&bad_path, serde_json::to_vec(&v).unwrap()).unwrap();
        mixrank()
            .args(["export", "--session"])
            .arg(&bad_path)
            .assert()
            .failure()
            .stderr(predicate::str::contains(format!("bad-{field}.json")))
            .stderr(predicate::str::contains("stored configuration"));
    }
}

#[test]
fn export_writes_the_model() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut store = new_session(dir.path(), "s.json", false, 4);
    answer(&mut store, 4);
    skip(&mut store);
    let out = dir.path().join("model.json");
    mixrank()
        .args(["export", "--session"])
        .arg(store.path())
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&out).expect("read")).expect("json");
    let model = &v["models"][0];
    // A skipped query is no answer.
    assert_eq!(model["answers"], 4);
    assert_eq!(model["skipped"], 1);
    let modes = model["map"]["modes"].as_array().expect("modes");
    assert_eq!(modes.len(), 2);
    assert!(modes[0]["omega"]["score"].is_number());
    assert_eq!(
        model["posterior_samples"].as_array().map(Vec::len),
        Some(100)
    );
    // Every query, the skipped one too.
    assert_eq!(v["queries"].as_array().map(Vec::len), Some(5));

    // A session of no answer, or of skips only, has no learned model: refused, as `fit` does.
    let mut empty = new_session(dir.path(), "empty.json", false, 4);
    for skips in [0, 1] {
        if skips > 0 {
            skip(&mut empty);
        }
        mixrank()
            .args(["export", "--session"])
            .arg(empty.path())
            .assert()
            .failure()
            .stderr(predicate::str::contains(
                "empty.json: holds no ranking to learn from",
            ));
    }
}

#[test]
fn an_output_naming_the_session_is_refused_and_the_session_kept() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut store = new_session(dir.path(), "s.json", false, 4);
    answer(&mut store, 2);
    let path = store.path().to_path_buf();
    let before = std::fs::read(&path).expect("read");
    // The same file by another name.
    let other_name = dir.path().join(".").join("s.json");
    mixrank()
        .args(["export", "--session"])
        .arg(&path)
        .arg("--out")
        .arg(&other_name)
        .assert()
        .failure()
        .stderr(predicate::str::contains("names the input"));
    mixrank()
        .args(["fit", "--sessions"])
        .arg(&path)
        .arg("--out")
        .arg(&path)
        .assert()
        .failure()
        .stderr(predicate::str::contains("names the input"));
    assert_eq!(std::fs::read(&path).expect("read"), before);

    // Fields a session cannot hold are named the way the file spells them.
    for (field, value, message) in [
        ("seconds", json!(-3.0), "queries[0]: seconds is -3"),
        (
            "role",
            json!("eval"),
            "queries[0]: role is \"eval\", expected \"learn\"",
        ),
    ] {
        let mut v: serde_json::Value = serde_json::from_slice(&before).expect("json");
        v["queries"][0][field] = value;
        let bad = dir.path().join(format!("bad-{field}.json"));
        std::fs::write(&bad, serde_json::to_vec(&v).expect("json")).expect("write");
        mixrank()
            .args(["export", "--session"])
            .arg(&bad)
            .assert()
            .failure()
            .stderr(predicate::str::contains(message));
    }
}

#[test]
fn study_protocol_and_report() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut store = new_session(dir.path(), "study.json", true, 5);
    answer(&mut store, 100);
    let file = store.file();
    assert_eq!(file.queries.len(), 40);
    let count = |r| file.queries.iter().filter(|q| q.role == r).count();
    use mixrank::session::Role;
    assert_eq!(
        (count(Role::Ig), count(Role::Random), count(Role::Eval)),
        (15, 15, 10)
    );
    assert!(file.queries[30..].iter().all(|q| q.role == Role::Eval));
    let png = dir.path().join("study.png");
    mixrank()
        .args(["report", "--session"])
        .arg(store.path())
        .arg("--plot")
        .arg(&png)
        .assert()
        .success()
        .stdout(predicate::str::contains("queries         ig     random"))
        .stdout(predicate::str::contains("\n      15 "));
    assert!(std::fs::metadata(&png)
        .map(|m| m.len() > 1000)
        .unwrap_or(false));
    // diagnose says which of the study's learners it checked.
    mixrank()
        .args(["diagnose", "--session"])
        .arg(store.path())
        .assert()
        .success()
        .stdout(predicate::str::contains(
            "15 answers · the study's ig learner (its own answers, of 40 rankings in the session)",
        ));
    // The result was stored in the session.
    let stored = SessionStore::read(store.path()).expect("read");
    let result = stored.study_result.expect("stored result");
    assert_eq!(result.curves.len(), 2);
    assert!(result.curves.iter().all(|c| c.ln_likelihood.len() == 15));
    assert!(result
        .curves
        .iter()
        .flat_map(|c| &c.ln_likelihood)
        .all(|v| v.is_finite() && *v < 0.0));

    // App. K on study sessions: the baseline and the mixture MAP scored on their evaluation rankings.
    let mut second = new_session(dir.path(), "study2.json", true, 6);
    answer(&mut second, 100);
    let out = dir.path().join("baseline");
    mixrank()
        .args([
            "experiment",
            "unimodal-baseline",
            "--runs",
            "2",
            "--queries",
            "3",
            "--out",
        ])
        .arg(&out)
        .arg("--sessions")
        .arg(store.path())
        .arg(second.path())
        .assert()
        .success()
        .stdout(predicate::str::contains(
            "| lunar_lander | study sessions (2) |",
        ));
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains(" --sessions /"), "{summary}");
    // Ties in the learning rankings are learnt from: the same session with every random
    // query's ranking tied into pairs scores otherwise.
    let mut tied: serde_json::Value =
        serde_json::from_slice(&std::fs::read(store.path()).unwrap()).unwrap();
    for q in tied["queries"].as_array_mut().unwrap() {
        if q["role"] == "random" {
            q["ties"] = serde_json::json!([1, 3, 5]);
        }
    }
    let tied_dir = dir.path().join("tied");
    std::fs::create_dir_all(&tied_dir).unwrap();
    let tied_path = tied_dir.join("study.json");
    std::fs::write(&tied_path, serde_json::to_vec(&tied).unwrap()).unwrap();
    let row = |session: &Path, to: &str| {
        let output = mixrank()
            .args([
                "experiment",
                "unimodal-baseline",
                "--runs",
                "2",
                "--queries",
                "3",
            ])
            .arg("--out")
            .arg(dir.path().join(to))
            .arg("--sessions")
            .arg(session)
            .output()
            .unwrap();
        assert!(output.status.success(), "{output:?}");
        String::from_utf8(output.stdout)
            .unwrap()
            .lines()
            .find(|l| l.contains("study sessions (1)"))
            .map(str::to_string)
            .expect("a row of the sessions")
    };
    assert_ne!(row(store.path(), "plain"), row(&tied_path, "with_ties"));

    // In shards, named by relative paths: the parts keep the sessions' absolute paths and
    // fingerprints, so a merge run elsewhere reads the same files, and refuses a changed one.
    let shards = dir.path().join("shards");
    for i in 0..2 {
        mixrank()
            .current_dir(dir.path())
            .args([
                "experiment",
                "unimodal-baseline",
                "--runs",
                "2",
                "--queries",
                "3",
                "--sessions",
                "study.json",
                "study2.json",
                "--shard",
                &format!("{i}/2"),
                "--out",
            ])
            .arg(&shards)
            .assert()
            .success();
    }
    let parts: Vec<_> = (0..2)
        .map(|i| shards.join(format!("part-{i}-of-2.json")))
        .collect();
    let elsewhere = tempfile::tempdir().unwrap();
    let merge = |into: &str| {
        mixrank()
            .current_dir(elsewhere.path())
            .arg("merge")
            .arg(dir.path().join(into))
            .args(&parts)
            .assert()
    };
    merge("merged").success();
    assert_eq!(
        std::fs::read(dir.path().join("merged/results.json")).unwrap(),
        std::fs::read(out.join("results.json")).unwrap()
    );
    let mut changed = std::fs::read(second.path()).unwrap();
    changed.push(b'\n');
    std::fs::write(second.path(), changed).unwrap();
    merge("merged-after")
        .failure()
        .stderr(predicate::str::contains("study2.json"))
        .stderr(predicate::str::contains("changed since the experiment ran"));
}

#[test]
fn huge_finite_features_make_a_session_that_reads_back() {
    use mixrank::engine::EngineConfig;
    use mixrank::query::Method;
    use mixrank::session::SessionConfig;
    let dir = tempfile::tempdir().expect("tempdir");
    let csv = dir.path().join("huge.csv");
    let rows: String = (0..8)
        .map(|i| format!("t{i},{}e154,{}\n", if i % 2 == 0 { 2 } else { -2 }, i))
        .collect();
    std::fs::write(&csv, format!("id,big,small\n{rows}t8,1.7e308,9\n")).unwrap();
    let set = dataset::load_file(&csv).unwrap();
    assert!(set
        .standardizer()
        .std
        .iter()
        .all(|s| s.is_finite() && *s > 0.0));
    let config = SessionConfig {
        method: Method::InfoGain,
        study: false,
        seed: 1,
        engine: EngineConfig::default(),
    };
    let path = dir.path().join("s.json");
    let mut store = SessionStore::create(&path, &set, csv.to_str().unwrap(), config).unwrap();
    // One answer, so that there is a model to export.
    let ids: Vec<String> = (0..6).map(|i| format!("t{i}")).collect();
    store
        .record(QueryRecord {
            index: 0,
            role: mixrank::session::Role::Learn,
            method: Method::InfoGain,
            items: ids.clone(),
            instruction: None,
            information: None,
            ranking: ids.iter().rev().cloned().collect(),
            ties: Vec::new(),
            seconds: 2.0,
            timestamp: "2026-12-18T00:00:00+00:00".into(),
        })
        .unwrap();
    drop(store);
    let store = SessionStore::open(&path, &set).expect("resumes");
    let model = mixrank::session::export_json(&store, std::sync::Arc::new(set)).expect("exports");
    assert!(
        model["standardizer"]["std"][0].is_f64(),
        "{}",
        model["standardizer"]
    );
}

/// After a set's features change (`mixrank features`), its sessions are refused until `rebase`
/// moves them onto the new features: answers kept, the file before kept beside it; refused for
/// another set or when an answered id is gone.
#[test]
fn rebase_moves_a_session_onto_recomputed_features() {
    use mixrank::engine::EngineConfig;
    use mixrank::query::Method;
    use mixrank::session::{Role, SessionConfig};
    let dir = tempfile::tempdir().unwrap();
    let table = |scale: i32| -> String {
        let rows: String = (0..12)
            .map(|i| format!("t{i},{},{}\n", i % 5, (i * scale) % 7))
            .collect();
        format!("id,a,b\n{rows}")
    };
    let set_path = dir.path().join("own.csv");
    std::fs::write(&set_path, table(3)).unwrap();
    let set = dataset::load(&set_path.to_string_lossy()).unwrap();
    let session = dir.path().join("s.json");
    let config = SessionConfig {
        method: Method::Random,
        study: false,
        seed: 1,
        engine: EngineConfig::default(),
    };
    let source = set_path.to_string_lossy().into_owned();
    let mut store = SessionStore::create(&session, &set, &source, config).unwrap();
    let ids: Vec<String> = (0..6).map(|i| format!("t{i}")).collect();
    store
        .record(QueryRecord {
            index: 0,
            role: Role::Learn,
            method: Method::Random,
            items: ids.clone(),
            instruction: None,
            information: None,
            ranking: ids.iter().rev().cloned().collect(),
            ties: Vec::new(),
            seconds: 2.0,
            timestamp: "2026-12-18T00:00:00+00:00".into(),
        })
        .unwrap();
    drop(store);
    let export = || {
        mixrank()
            .args(["export", "--session"])
            .arg(&session)
            .assert()
    };
    export().success();

    // New features: refused, naming the way out; then moved.
    std::fs::write(&set_path, table(4)).unwrap();
    export()
        .failure()
        .stderr(predicate::str::contains("mixrank rebase"));
    let before = std::fs::read(&session).unwrap();
    mixrank()
        .args(["rebase", "--sessions"])
        .arg(&session)
        .assert()
        .success()
        .stdout(predicate::str::contains("moved onto the features of"))
        .stdout(predicate::str::contains("1 ranking kept"));
    let backups: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().contains("s.features-"))
        .collect();
    assert_eq!(backups.len(), 1, "{backups:?}");
    assert_eq!(std::fs::read(&backups[0]).unwrap(), before);
    export().success();
    let moved = SessionStore::read(&session).unwrap();
    assert_eq!(moved.queries.len(), 1);
    assert_eq!(moved.queries[0].ranking[0], "t5");
    mixrank()
        .args(["rebase", "--sessions"])
        .arg(&session)
        .assert()
        .success()
        .stdout(predicate::str::contains("already on the features"));

    // Moved onto new features somewhere else, then onto the same features found at a third
    // place: each time the session finds its set there afterwards, without --dataset.
    let stored_source = || SessionStore::read(&session).unwrap().dataset.source;
    for (folder, features, says) in [
        ("elsewhere", table(6), "moved onto the features of"),
        ("again", table(6), "the set is now found at"),
    ] {
        let place = dir.path().join(folder);
        std::fs::create_dir(&place).unwrap();
        let new_set = place.join("own.csv");
        std::fs::write(&new_set, &features).unwrap();
        mixrank()
            .args(["rebase", "--sessions"])
            .arg(&session)
            .arg("--dataset")
            .arg(&new_set)
            .assert()
            .success()
            .stdout(predicate::str::contains(says));
        assert_eq!(
            std::path::PathBuf::from(stored_source()),
            new_set.canonicalize().unwrap()
        );
        export().success();
    }

    // An answered id gone, or another set: refused, the session untouched.
    let fewer = dir.path().join("fewer.csv");
    let five = table(5);
    let kept: Vec<&str> = five.lines().filter(|l| !l.starts_with("t2,")).collect();
    std::fs::write(&fewer, kept.join("\n") + "\n").unwrap();
    let now = std::fs::read(&session).unwrap();
    mixrank()
        .args(["rebase", "--sessions"])
        .arg(&session)
        .arg("--dataset")
        .arg(&fewer)
        .assert()
        .failure()
        .stderr(predicate::str::contains("not `fewer`"));
    std::fs::write(&set_path, kept.join("\n") + "\n").unwrap();
    mixrank()
        .args(["rebase", "--sessions"])
        .arg(&session)
        .arg("--dataset")
        .arg(&set_path)
        .assert()
        .failure()
        .stderr(predicate::str::contains("item `t2` is not in set"));
    assert_eq!(std::fs::read(&session).unwrap(), now);
}

/// A session opened through a symbolic link is locked and written where it lives: a second
/// mixrank on the real name is refused, and saving keeps the link a link.
#[test]
fn a_session_opened_through_a_link_is_the_real_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = new_session(dir.path(), "real.json", false, 1);
    answer(&mut store, 1);
    let real = store.path().to_path_buf();
    drop(store);
    let link = dir.path().join("link.json");
    std::os::unix::fs::symlink(&real, &link).unwrap();

    let mut through_link = SessionStore::open(&link, &lunar()).unwrap();
    assert_eq!(
        through_link.path().canonicalize().unwrap(),
        real.canonicalize().unwrap()
    );
    let _lock = through_link.lock().unwrap();
    let by_name = SessionStore::open(&real, &lunar()).unwrap();
    let refused = by_name.lock().unwrap_err().to_string();
    assert!(refused.contains("open in another mixrank"), "{refused}");

    answer(&mut through_link, 1);
    assert!(link.is_symlink());
    assert_eq!(SessionStore::read(&real).unwrap().queries.len(), 2);
}
