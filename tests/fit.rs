//! `mixrank fit`: many annotators' sessions pooled into one mixture, each annotator assigned to a
//! mode; simulated annotators with known modes say whether the assignment is right.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use mixrank::dataset;
use mixrank::engine::EngineConfig;
use mixrank::fit::{assignment_accuracy, fit, random_truth, simulated_annotators, FitConfig};
use mixrank::model::Answer;
use mixrank::query::Method;
use mixrank::session::{QueryRecord, Role, SessionConfig, SessionStore};

fn mixrank() -> Command {
    Command::cargo_bin("mixrank").expect("the binary is built")
}

/// Writes one session file per simulated annotator, as `annotate` stores its answers.
fn write_sessions(dir: &Path, set_name: &str, annotators: &[Vec<Answer>]) -> Vec<PathBuf> {
    write_sessions_as(dir, set_name, annotators, false)
}

/// [`write_sessions`], as study sessions when `study` (their queries in the study's roles).
fn write_sessions_as(
    dir: &Path,
    set_name: &str,
    annotators: &[Vec<Answer>],
    study: bool,
) -> Vec<PathBuf> {
    let set = dataset::load(set_name).unwrap();
    annotators
        .iter()
        .enumerate()
        .map(|(a, answers)| {
            let path = dir.join(format!("annotator_{a:02}.json"));
            let config = SessionConfig {
                method: Method::Random,
                study,
                seed: a as u64,
                engine: EngineConfig::default(),
            };
            let mut store = SessionStore::create(&path, &set, set_name, config).unwrap();
            let id = |i: &usize| set.trajectories[*i].id.clone();
            for (index, answer) in answers.iter().enumerate() {
                store
                    .record(QueryRecord {
                        index,
                        // A study session's roles follow the protocol's seeded schedule.
                        role: if study {
                            mixrank::session::protocol::schedule(a as u64)[index]
                        } else {
                            Role::Learn
                        },
                        method: Method::Random,
                        items: answer.query.iter().map(id).collect(),
                        instruction: None,
                        information: None,
                        ranking: answer.ranking.iter().map(id).collect(),
                        ties: answer.ties.clone(),
                        seconds: 3.0,
                        timestamp: "2026-12-18T00:00:00+00:00".into(),
                    })
                    .unwrap();
            }
            path
        })
        .collect()
}

/// Answers that tie every trajectory shown say nothing: `fit` refuses sessions of only those
/// at once (each once cost all 720 orders of its tier, 99 s for two sessions of 40).
#[test]
fn sessions_of_only_full_ties_are_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let tied: Vec<Vec<Answer>> = (0..2)
        .map(|a| {
            (0..40)
                .map(|t| {
                    let query: Vec<usize> = (0..6).map(|i| (a * 400 + t * 6 + i) % 1000).collect();
                    Answer {
                        ranking: query.clone(),
                        query,
                        ties: vec![1, 2, 3, 4, 5],
                    }
                })
                .collect()
        })
        .collect();
    let paths = write_sessions(dir.path(), "lunar_lander", &tied);
    mixrank()
        .arg("fit")
        .arg("--sessions")
        .args(&paths)
        .timeout(std::time::Duration::from_secs(60))
        .assert()
        .failure()
        .stderr(predicates::str::contains("no ranking to learn from"))
        .stderr(predicates::str::contains("tie every trajectory shown"));
}

/// 12 annotators from 2 modes, 15 rankings each, on the bundled LunarLander set.
fn twelve_annotators(seed: u64) -> (mixrank::model::Features, Vec<Vec<Answer>>, Vec<usize>) {
    let set = dataset::load("lunar_lander").unwrap();
    let features = set.features(&set.standardizer());
    let mut rng = mixrank::rng::seeded(seed);
    let truth = random_truth(2, features.d(), &mut rng);
    let (answers, modes) = simulated_annotators(&features, &truth, 12, 15, 6, &mut rng);
    (features, answers, modes)
}

#[test]
fn fit_assigns_session_files_to_their_modes() {
    let dir = tempfile::tempdir().unwrap();
    let (_, answers, modes) = twelve_annotators(1);
    let paths = write_sessions(dir.path(), "lunar_lander", &answers);
    let out = dir.path().join("pooled.json");
    let assert = mixrank()
        .arg("fit")
        .arg("--sessions")
        .args(&paths)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8_lossy(&assert.get_output().stdout).into_owned();
    assert!(
        stdout
            .contains("12 sessions of `lunar_lander`, 180 rankings, M = 2, one mode per annotator"),
        "{stdout}"
    );
    assert!(stdout.contains("annotator_00.json: mode "), "{stdout}");
    assert!(stdout.contains("mode 2: α = "), "{stdout}");
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let assigned: Vec<usize> = doc["sessions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            let r: Vec<f64> = serde_json::from_value(s["responsibilities"].clone()).unwrap();
            if r[0] >= r[1] {
                0
            } else {
                1
            }
        })
        .collect();
    assert!(
        assignment_accuracy(&assigned, &modes, 2) >= 11.0 / 12.0,
        "{assigned:?} vs {modes:?}"
    );
    assert_eq!(doc["modes"].as_array().unwrap().len(), 2);
    // Each session's state when pooled, so that a fit can be matched to it later.
    let first = &doc["sessions"][0];
    let file = mixrank::session::SessionStore::read(&paths[0]).unwrap();
    assert_eq!(first["created"], serde_json::json!(file.created));
    assert_eq!(first["seed"], serde_json::json!(file.config.seed));
    assert_eq!(first["queries"], serde_json::json!(15));
    assert_eq!(first["sha256"].as_str().map(str::len), Some(64));

    // A session open in annotate (its lock held) is pooled as saved so far, and said so.
    let store = mixrank::session::SessionStore::read(&paths[1]).unwrap();
    let open = mixrank::session::SessionStore::from_parts(paths[1].clone(), store);
    let held = open.lock().unwrap();
    mixrank()
        .arg("fit")
        .arg("--sessions")
        .args(&paths[..2])
        .assert()
        .success()
        .stderr(predicates::str::contains(format!(
            "annotator_01.json is open in mixrank annotate (process {}): fitting the 15 \
             queries saved so far",
            std::process::id()
        )));
    drop(held);

    // The per-ranking model runs on the same files, and the name its output gives it is
    // accepted back on the command line.
    let out = dir.path().join("per_ranking.json");
    mixrank()
        .arg("fit")
        .arg("--model")
        .arg("ranking")
        .arg("--sessions")
        .args(&paths[..4])
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let name = doc["model"].as_str().unwrap().to_string();
    assert_eq!(name, "per_ranking");
    mixrank()
        .args(["fit", "--model", &name, "--sessions"])
        .args(&paths[..4])
        .assert()
        .success();
}

/// Study sessions (`annotate --study`) pool the same way: every ranking they hold, whatever its
/// role, is the annotator's.
#[test]
fn study_sessions_are_pooled_too() {
    let dir = tempfile::tempdir().unwrap();
    let (_, answers, modes) = twelve_annotators(3);
    let paths = write_sessions_as(dir.path(), "lunar_lander", &answers, true);
    let out = dir.path().join("pooled.json");
    mixrank()
        .arg("fit")
        .arg("--sessions")
        .args(&paths)
        .arg("--out")
        .arg(&out)
        .assert()
        .success()
        .stdout(predicates::str::contains("180 rankings"));
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let assigned: Vec<usize> = doc["sessions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| usize::from(s["responsibilities"][1].as_f64() > s["responsibilities"][0].as_f64()))
        .collect();
    assert!(assignment_accuracy(&assigned, &modes, 2) >= 11.0 / 12.0);
}

#[test]
fn sessions_of_different_sets_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let (_, answers, _) = twelve_annotators(2);
    let lunar = write_sessions(dir.path(), "lunar_lander", &answers[..2]);
    let other_dir = dir.path().join("fetch");
    std::fs::create_dir_all(&other_dir).unwrap();
    let fetch_set = dataset::load("fetch").unwrap();
    let fetch_answer = vec![vec![Answer {
        query: vec![0, 1, 2, 3, 4, 5],
        ranking: vec![5, 4, 3, 2, 1, 0],
        ties: Vec::new(),
    }]];
    assert!(fetch_set.len() > 6);
    let fetch = write_sessions(&other_dir, "fetch", &fetch_answer);
    mixrank()
        .arg("fit")
        .arg("--sessions")
        .arg(&lunar[0])
        .arg(&fetch[0])
        .assert()
        .failure()
        .stderr(predicates::str::contains("annotator_00.json"))
        .stderr(predicates::str::contains("set `fetch`"))
        .stderr(predicates::str::contains("one set"));
    // The same file twice, by another path or a hard link, would count one annotator twice.
    let again = dir.path().join(".").join(lunar[0].file_name().unwrap());
    let linked = dir.path().join("hard_link.json");
    std::fs::hard_link(&lunar[0], &linked).unwrap();
    for other in [&again, &linked] {
        mixrank()
            .arg("fit")
            .arg("--sessions")
            .arg(&lunar[0])
            .arg(other)
            .assert()
            .failure()
            .stderr(predicates::str::contains("are the same session file"));
    }
    // ...and so would a copy: another file, the same answers.
    let copy = dir.path().join("copy.json");
    std::fs::copy(&lunar[0], &copy).unwrap();
    mixrank()
        .arg("fit")
        .arg("--sessions")
        .arg(&lunar[0])
        .arg(&lunar[1])
        .arg(&copy)
        .assert()
        .failure()
        .stderr(predicates::str::contains("copy.json hold the same answers"));
    // A copy that one of the two went on from (here: the earlier state, one answer short) is
    // the same annotator too.
    let mut short: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&lunar[0]).unwrap()).unwrap();
    short["queries"].as_array_mut().unwrap().pop();
    let earlier = dir.path().join("earlier.json");
    std::fs::write(&earlier, serde_json::to_vec(&short).unwrap()).unwrap();
    mixrank()
        .arg("fit")
        .arg("--sessions")
        .arg(&earlier)
        .arg(&lunar[0])
        .assert()
        .failure()
        .stderr(predicates::str::contains("began as one session"));
    // ...and so is a copy resumed apart (restored from a backup, or one file given to two
    // people): the same first answers, then others.
    let mut fork = short.clone();
    let last = fork["queries"].as_array().unwrap().len() - 1;
    let ranking = fork["queries"][last]["ranking"].as_array_mut().unwrap();
    ranking.reverse();
    let forked = dir.path().join("forked.json");
    std::fs::write(&forked, serde_json::to_vec(&fork).unwrap()).unwrap();
    mixrank()
        .arg("fit")
        .arg("--sessions")
        .arg(&lunar[0])
        .arg(&forked)
        .assert()
        .failure()
        .stderr(predicates::str::contains(format!(
            "share their first {last} answers (then differ)"
        )));
    // A session made where its set is at another place: the set is found through the other
    // sessions, whichever comes first; alone, the session and the way out are named.
    let mut moved: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&lunar[1]).unwrap()).unwrap();
    moved["dataset"]["source"] = serde_json::json!("/nowhere/lunar_lander");
    let elsewhere = dir.path().join("elsewhere.json");
    std::fs::write(&elsewhere, serde_json::to_vec(&moved).unwrap()).unwrap();
    for pair in [[&elsewhere, &lunar[0]], [&lunar[0], &elsewhere]] {
        mixrank()
            .arg("fit")
            .arg("--sessions")
            .args(pair)
            .assert()
            .success();
    }
    mixrank()
        .arg("fit")
        .arg("--sessions")
        .arg(&elsewhere)
        .assert()
        .failure()
        .stderr(predicates::str::contains(
            "elsewhere.json: cannot load its set",
        ))
        .stderr(predicates::str::contains("mixrank rebase --sessions"));
}

/// One annotator cannot fill two modes when each annotator has one: the empty mode is named
/// as such (not shown with the prior's zero weights as if they were learned), and a note says
/// what to pass instead.
#[test]
fn one_session_leaves_the_second_mode_empty_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let (_, answers, _) = twelve_annotators(3);
    let one = write_sessions(dir.path(), "lunar_lander", &answers[..1]);
    mixrank()
        .arg("fit")
        .arg("--sessions")
        .arg(&one[0])
        .assert()
        .success()
        .stdout(predicates::str::contains(
            "note: 1 session with rankings can fill at most 1 of the M = 2 modes",
        ))
        .stdout(predicates::str::contains(
            "mode 2: α = 0.00; empty, no session's rankings come from it",
        ))
        .stdout(predicates::str::contains(
            "mode 1: α = 1.00; strongest weights",
        ));
}

/// A few seeds in the fast suite; the 50 of the target run with `--ignored`.
fn mean_accuracy(seeds: std::ops::Range<u64>) -> f64 {
    let n = seeds.end - seeds.start;
    seeds
        .map(|seed| {
            let (features, answers, modes) = twelve_annotators(100 + seed);
            let result = fit(
                &features,
                &answers,
                &FitConfig {
                    seed,
                    ..FitConfig::default()
                },
            )
            .expect("fits");
            assignment_accuracy(&result.assignments(), &modes, 2)
        })
        .sum::<f64>()
        / n as f64
}

#[test]
fn twelve_annotators_of_two_modes_are_assigned_right() {
    let accuracy = mean_accuracy(0..5);
    assert!(
        accuracy >= 0.9,
        "mean assignment accuracy {accuracy:.3} over 5 seeds"
    );
}

/// The target: 12 simulated annotators from 2 true modes, 15 rankings each, the
/// annotator-to-mode assignment right for ≥ 90% of annotators averaged over 50 seeds.
/// `cargo test --release --test fit -- --ignored --nocapture`
#[test]
#[ignore]
fn twelve_annotators_over_fifty_seeds() {
    let started = std::time::Instant::now();
    let accuracy = mean_accuracy(0..50);
    println!(
        "mean assignment accuracy over 50 seeds: {accuracy:.4} ({:.1} s)",
        started.elapsed().as_secs_f64()
    );
    assert!(accuracy >= 0.9, "{accuracy}");
}

/// Writes the 12 simulated annotators' session files to `target/annotators/` for the example in
/// docs/annotating.md: `cargo test --release --test fit -- --ignored writes` then
/// `target/release/mixrank fit --sessions target/annotators/*.json`.
#[test]
#[ignore]
fn writes_twelve_simulated_sessions() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target")
        .join("annotators");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (_, answers, modes) = twelve_annotators(1);
    write_sessions(&dir, "lunar_lander", &answers);
    println!("true modes: {modes:?}");
}
