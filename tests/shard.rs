//! Sweeps spread over machines: `--shard I/N` runs a share of the runs, `merge` joins the parts
//! into the very bytes one machine writes.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use predicates::prelude::*;

fn mixrank() -> Command {
    let mut c = Command::cargo_bin("mixrank").unwrap();
    // The tests choose their shards themselves, whatever batch system runs them.
    for var in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_STEP",
        "JOB_COMPLETION_INDEX",
    ] {
        c.env_remove(var);
    }
    c
}

const SIMULATE: [&str; 11] = [
    "simulate",
    "--dataset",
    "synthetic",
    "--methods",
    "ig,random",
    "--runs",
    "5",
    "--queries",
    "3",
    "--seed",
    "3",
];

fn simulate_to(out: &Path, extra: &[&str]) -> assert_cmd::assert::Assert {
    mixrank()
        .args(SIMULATE)
        .args(extra)
        .arg("--out")
        .arg(out)
        .assert()
}

#[test]
fn simulate_parts_merge_into_the_bytes_of_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole.json");
    simulate_to(&whole, &[]).success();
    let parts: Vec<PathBuf> = (0..3)
        .map(|i| dir.path().join(format!("part{i}.json")))
        .collect();
    for (i, part) in parts.iter().enumerate() {
        simulate_to(part, &["--shard", &format!("{i}/3")])
            .success()
            .stdout(predicate::str::contains(format!("shard {i}/3")));
    }
    let merged = dir.path().join("merged.json");
    // In any order.
    mixrank()
        .arg("merge")
        .arg(&merged)
        .args([&parts[2], &parts[0], &parts[1]])
        .assert()
        .success()
        .stdout(predicate::str::contains("paired t-test ig vs random"));
    assert_eq!(
        std::fs::read(&whole).unwrap(),
        std::fs::read(&merged).unwrap(),
        "the merged results differ from one machine's"
    );

    // A part missing, one given twice, or one of another sweep: refused, naming what.
    mixrank()
        .arg("merge")
        .arg(dir.path().join("m2.json"))
        .args([&parts[0], &parts[1]])
        .assert()
        .failure()
        .stderr(predicate::str::contains("shard 2/3 missing"));
    mixrank()
        .arg("merge")
        .arg(dir.path().join("m3.json"))
        .args([&parts[0], &parts[1], &parts[1], &parts[2]])
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("given twice").and(predicate::str::contains("part1.json")),
        );
    // A part edited out of shape (a run's values, or a whole method, gone): refused by name,
    // not a panic.
    let part: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&parts[1]).unwrap()).unwrap();
    type Edit = fn(&mut serde_json::Value);
    let edits: [(&str, Edit, &str); 3] = [
        (
            "fewer_runs.json",
            |d| {
                d["methods"]["ig"]["mse"].as_array_mut().unwrap().pop();
            },
            "method `ig`: `mse` holds",
        ),
        (
            "short_curve.json",
            |d| {
                d["methods"]["ig"]["ll"][0].as_array_mut().unwrap().pop();
            },
            "`ll` of its run 1 holds",
        ),
        (
            "no_method.json",
            |d| {
                d["methods"].as_object_mut().unwrap().remove("random");
            },
            "method `random` is missing",
        ),
    ];
    for (name, edit, says) in edits {
        let mut bad = part.clone();
        edit(&mut bad);
        let path = dir.path().join(name);
        std::fs::write(&path, serde_json::to_vec(&bad).unwrap()).unwrap();
        mixrank()
            .arg("merge")
            .arg(dir.path().join("m_bad.json"))
            .args([&parts[0], &path, &parts[2]])
            .assert()
            .failure()
            .stderr(predicate::str::contains(name).and(predicate::str::contains(says)));
    }
    let other = dir.path().join("other.json");
    simulate_to(&other, &["--shard", "1/3", "--eval-queries", "5"]).success();
    mixrank()
        .arg("merge")
        .arg(dir.path().join("m4.json"))
        .args([&parts[0], &other, &parts[2]])
        .assert()
        .failure()
        .stderr(predicate::str::contains("other.json").and(predicate::str::contains("differ")))
        .stderr(predicate::str::contains("eval_queries: 5 against"));
    mixrank()
        .arg("merge")
        .arg(dir.path().join("m5.json"))
        .arg(&whole)
        .assert()
        .failure()
        .stderr(predicate::str::contains("whole.json").and(predicate::str::contains("not a part")));
    // OUT is one of the parts: refused before anything is overwritten.
    let before = std::fs::read(&parts[0]).unwrap();
    mixrank()
        .arg("merge")
        .arg(&parts[0])
        .args([&parts[0], &parts[1], &parts[2]])
        .assert()
        .failure()
        .stderr(predicate::str::contains("OUT is one of the parts"));
    assert_eq!(std::fs::read(&parts[0]).unwrap(), before);
    // OUT is some other file (a set, a session, a spec): refused, left as it was. An
    // earlier result may be replaced.
    for (name, text) in [
        ("set.csv", "id,a\nx,1\n"),
        (
            "session.json",
            r#"{"format": "mixrank-session", "queries": []}"#,
        ),
        ("spec.toml", "[[feature]]\n"),
    ] {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        mixrank()
            .arg("merge")
            .arg(&path)
            .args(&parts)
            .assert()
            .failure()
            .stderr(predicate::str::contains(name));
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text, "{name}");
    }
    for _ in 0..2 {
        mixrank()
            .arg("merge")
            .arg(dir.path().join("again.json"))
            .args(&parts)
            .assert()
            .success();
    }
}

/// Parts computed on different data (the same set name, its features changed between them)
/// are refused: the config keeps the set's content hash.
#[test]
fn parts_of_different_data_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let set = dir.path().join("set.csv");
    let rows: String = (0..30)
        .map(|i| format!("i{i},{},{}\n", i % 7, (i * 3) % 11))
        .collect();
    std::fs::write(&set, format!("id,a,b\n{rows}")).unwrap();
    let run = |shard: &str, out: &Path| {
        mixrank()
            .args(["simulate", "--dataset"])
            .arg(&set)
            .args(["--methods", "random", "--runs", "2", "--queries", "2"])
            .args(["--eval-queries", "2", "--shard", shard, "--out"])
            .arg(out)
            .assert()
            .success();
    };
    let (p0, p1) = (dir.path().join("p0.json"), dir.path().join("p1.json"));
    run("0/2", &p0);
    std::fs::write(&set, format!("id,a,b\n{}", rows.replace(",1,", ",2,"))).unwrap();
    run("1/2", &p1);
    mixrank()
        .arg("merge")
        .arg(dir.path().join("m.json"))
        .args([&p0, &p1])
        .assert()
        .failure()
        .stderr(predicate::str::contains(
            "p1.json: it ran on other data than",
        ));
}

#[test]
fn shards_come_from_the_batch_system_and_bad_ones_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let part = dir.path().join("slurm.json");
    mixrank()
        .env("SLURM_ARRAY_TASK_ID", "2")
        .env("SLURM_ARRAY_TASK_MIN", "1")
        .env("SLURM_ARRAY_TASK_COUNT", "4")
        .args(SIMULATE)
        .arg("--out")
        .arg(&part)
        .assert()
        .success()
        .stderr(predicate::str::contains(
            "shard 1/4 (from the Slurm job array)",
        ));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&part).unwrap()).unwrap();
    assert_eq!(json["shard"], serde_json::json!({"index": 1, "count": 4}));
    assert_eq!(
        json["truths"].as_array().unwrap().len(),
        1,
        "runs 1 of 0..5"
    );

    // Inside a job array that sweeps something else (seeds), `--shard 0/1` is the whole sweep.
    let full = dir.path().join("full.json");
    mixrank()
        .env("SLURM_ARRAY_TASK_ID", "2")
        .env("SLURM_ARRAY_TASK_COUNT", "4")
        .args(SIMULATE)
        .args(["--shard", "0/1", "--out"])
        .arg(&full)
        .assert()
        .success()
        .stderr(predicate::str::contains("is the whole sweep"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&full).unwrap()).unwrap();
    assert!(json.get("shard").is_none());
    assert_eq!(json["truths"].as_array().unwrap().len(), 5);

    // A bad index from the batch system names the variables it came from.
    mixrank()
        .env("SLURM_ARRAY_TASK_ID", "7")
        .env("SLURM_ARRAY_TASK_COUNT", "3")
        .args(SIMULATE)
        .arg("--out")
        .arg(dir.path().join("bad.json"))
        .assert()
        .failure()
        .stderr(predicate::str::contains(
            "from SLURM_ARRAY_TASK_ID=7 (MIN 0, STEP 1) and SLURM_ARRAY_TASK_COUNT=3",
        ));

    let k8s = dir.path().join("k8s.json");
    mixrank()
        .env("JOB_COMPLETION_INDEX", "0")
        .args(SIMULATE)
        .args(["--shards", "2", "--out"])
        .arg(&k8s)
        .assert()
        .success()
        .stderr(predicate::str::contains(
            "shard 0/2 (from the Kubernetes Indexed Job)",
        ));
    mixrank()
        .env("JOB_COMPLETION_INDEX", "0")
        .args(SIMULATE)
        .arg("--out")
        .arg(dir.path().join("x.json"))
        .assert()
        .failure()
        .stderr(predicate::str::contains("--shards N"));
    mixrank()
        .args(SIMULATE)
        .args(["--shard", "3/3"])
        .arg("--out")
        .arg(dir.path().join("y.json"))
        .assert()
        .failure()
        .stderr(predicate::str::contains("0/3 to 2/3"));
    mixrank()
        .args(SIMULATE)
        .args(["--shard", "0/2"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("--out"));
}

fn folder_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            !p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("part-")
        })
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    files.sort();
    files
}

/// An experiment's parts, merged, write the same results, summary and figures as one machine.
fn experiment_merges_exactly(name: &str, flags: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    mixrank()
        .args(["experiment", name])
        .args(flags)
        .arg("--out")
        .arg(&whole)
        .assert()
        .success();
    let mut parts = Vec::new();
    for i in 0..2 {
        let out = dir.path().join(format!("shard{i}"));
        mixrank()
            .args(["experiment", name])
            .args(flags)
            .args(["--shard", &format!("{i}/2"), "--out"])
            .arg(&out)
            .assert()
            .success()
            .stderr(predicate::str::contains("mixrank merge"));
        parts.push(out.join(format!("part-{i}-of-2.json")));
    }
    let merged = dir.path().join("merged");
    // With a part missing, nothing is written: not a partial merge, not even an empty folder.
    mixrank()
        .arg("merge")
        .arg(&merged)
        .arg(&parts[0])
        .assert()
        .failure()
        .stderr(predicate::str::contains(format!("experiment {name}")))
        .stderr(predicate::str::contains("missing"));
    assert!(
        !merged.exists(),
        "a failed merge created {}",
        merged.display()
    );
    let leftovers = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains(".merging-"))
        .count();
    assert_eq!(leftovers, 0, "a failed merge left its staging folder");
    mixrank()
        .arg("merge")
        .arg(&merged)
        .args(&parts)
        .assert()
        .success();
    let (a, b) = (folder_files(&whole), folder_files(&merged));
    assert_eq!(
        a.iter().map(|f| &f.0).collect::<Vec<_>>(),
        b.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    assert!(a.iter().any(|f| f.0.ends_with(".png")));
    for (x, y) in a.iter().zip(&b) {
        assert!(x.1 == y.1, "{name}: {} differs after merging", x.0);
    }
}

#[test]
fn experiment_parts_merge_into_the_files_of_one_run() {
    experiment_merges_exactly("synthetic-m5", &["--runs", "3", "--queries", "2"]);
}

#[test]
fn policy_reward_parts_merge_into_the_files_of_one_run() {
    experiment_merges_exactly(
        "policy-reward",
        &["--quick", "--runs", "3", "--queries", "2"],
    );
}

/// A sweep with a `--modes auto` learner merges exactly too, its `modes_posterior` included.
#[test]
fn auto_modes_parts_merge_into_the_bytes_of_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let flags = ["--modes", "auto,2"];
    let whole = dir.path().join("whole.json");
    simulate_to(&whole, &flags).success();
    let parts: Vec<PathBuf> = (0..2)
        .map(|i| dir.path().join(format!("part{i}.json")))
        .collect();
    for (i, part) in parts.iter().enumerate() {
        let shard = format!("{i}/2");
        let mut args = flags.to_vec();
        args.extend(["--shard", &shard]);
        simulate_to(part, &args).success();
    }
    let merged = dir.path().join("merged.json");
    mixrank()
        .arg("merge")
        .arg(&merged)
        .args([&parts[1], &parts[0]])
        .assert()
        .success();
    let bytes = std::fs::read(&whole).unwrap();
    assert!(String::from_utf8_lossy(&bytes).contains("modes_posterior"));
    assert_eq!(bytes, std::fs::read(&merged).unwrap());
}

/// A budget below the paper's checkpoints (5, 10, 15 queries) is its own only checkpoint: no
/// row or figure is labelled with queries that were never asked.
#[test]
fn policy_reward_checkpoints_stay_within_the_budget() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pr");
    mixrank()
        .args(["experiment", "policy-reward", "--quick", "--runs", "2"])
        .args(["--queries", "3", "--out"])
        .arg(&out)
        .assert()
        .success();
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    let rows: Vec<&str> = summary
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| after") && !l.starts_with("| ---"))
        .collect();
    assert_eq!(rows.len(), 1, "{summary}");
    assert!(rows[0].starts_with("| 3 |"), "{summary}");
}
