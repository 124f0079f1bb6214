//! The command line: bad input gets a clear message naming the file and the problem and a
//! non-zero exit, never a panic; simulate's results do not depend on the thread count.

use std::path::Path;

use assert_cmd::Command;
use predicates::prelude::*;

fn mixrank() -> Command {
    Command::cargo_bin("mixrank").expect("the binary is built")
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("temp file");
    p.to_string_lossy().into_owned()
}

/// A small valid CSV set of `n` items with 3 features.
fn small_csv(dir: &Path, n: usize) -> String {
    let mut text = String::from("id,a,b,c\n");
    for i in 0..n {
        let x = i as f64;
        text.push_str(&format!(
            "t{i},{},{},{}\n",
            (x * 0.37).sin(),
            (x * 0.11).cos(),
            x % 5.0
        ));
    }
    write(dir, "small.csv", &text)
}

#[test]
fn outputs_never_replace_the_set_they_read() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = small_csv(dir.path(), 8);
    let json = dir.path().join("small.json").to_string_lossy().into_owned();
    mixrank()
        .args(["datasets", "export", &p, "--out", &json])
        .assert()
        .success();
    let before = (std::fs::read(&p).unwrap(), std::fs::read(&json).unwrap());
    let simulate = [
        "simulate",
        "--dataset",
        &p,
        "--runs",
        "1",
        "--queries",
        "1",
        "--out",
        &p,
    ];
    for args in [
        &simulate[..],
        &["datasets", "export", &json, "--out", &json],
    ] {
        mixrank()
            .args(args)
            .assert()
            .failure()
            .stderr(predicate::str::contains("names the input"));
    }
    // The single-file set format is JSON: a CSV name would hold JSON nothing reads as CSV.
    mixrank()
        .args(["datasets", "export", &json, "--out"])
        .arg(dir.path().join("copy.csv"))
        .assert()
        .failure()
        .stderr(predicate::str::contains("ending in .json"));
    let after = (std::fs::read(&p).unwrap(), std::fs::read(&json).unwrap());
    assert_eq!(after, before);
}

#[test]
fn generate_replaces_only_an_earlier_set() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("mine");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let generate = |force: bool| {
        let mut cmd = mixrank();
        cmd.args(["generate", "synthetic", "--out"]).arg(&out);
        if force {
            cmd.arg("--force");
        }
        cmd.assert()
    };
    generate(false)
        .failure()
        .stderr(predicate::str::contains("already exists"));
    generate(true)
        .failure()
        .stderr(predicate::str::contains("not a set folder"));
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    std::fs::remove_file(out.join("notes.txt")).unwrap();
    generate(false).success();
    // A file left in the set is gone after --force: the folder is replaced whole.
    std::fs::write(out.join("stale.json.gz"), "old").unwrap();
    generate(true).success();
    assert!(!out.join("stale.json.gz").exists());
    mixrank::dataset::load_path(&out).expect("the set loads");
}

#[test]
fn names_mixrank_chooses_mean_the_bundled_sets_whatever_is_here() {
    let dir = tempfile::tempdir().expect("tempdir");
    for name in ["lunar_lander", "fetch", "reach"] {
        std::fs::write(dir.path().join(name), "not a set").unwrap();
    }
    mixrank()
        .current_dir(dir.path())
        .arg("datasets")
        .assert()
        .success()
        .stdout(predicate::str::contains("lunar_lander"))
        .stdout(predicate::str::contains("reach"));
    // A name the user types is still refused as ambiguous.
    mixrank()
        .current_dir(dir.path())
        .args(["datasets", "show", "fetch"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("here and the bundled set"));
}

#[test]
fn control_characters_from_a_set_never_reach_the_terminal() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut text = String::from("id,sp\u{1b}[2Jeed,b\n");
    for i in 0..8 {
        text.push_str(&format!("t{i},{},{}\n", (i as f64 * 0.7).sin(), i % 3));
    }
    let p = write(dir.path(), "e\u{1b}]0;x\u{7}vil.csv", &text);
    for args in [
        vec!["datasets", "show", &p],
        vec![
            "simulate",
            "--dataset",
            &p,
            "--runs",
            "1",
            "--queries",
            "1",
            "--query-size",
            "3",
        ],
    ] {
        let output = mixrank()
            .args(&args)
            .assert()
            .success()
            .get_output()
            .clone();
        let out = String::from_utf8_lossy(&output.stdout);
        assert!(
            !out.contains('\u{1b}') && !out.contains('\u{7}'),
            "{args:?}: {out:?}"
        );
        assert!(out.contains("\\x1b"), "{args:?}: {out:?}");
    }
}

/// Runs `simulate` with a dataset argument and extra flags, expecting failure with `message`.
fn simulate_fails(dataset: &str, extra: &[&str], message: &str) {
    let mut cmd = mixrank();
    cmd.args([
        "simulate",
        "--dataset",
        dataset,
        "--runs",
        "1",
        "--queries",
        "1",
    ])
    .args(extra);
    cmd.assert()
        .failure()
        .stderr(predicate::str::contains(message))
        .stderr(predicate::str::contains("panicked").not());
}

#[test]
fn missing_file() {
    simulate_fails(
        "/nonexistent/set.json",
        &[],
        "/nonexistent/set.json: no such file",
    );
    simulate_fails(
        "no_such_bundled_set",
        &[],
        "unknown dataset `no_such_bundled_set`",
    );
}

#[test]
fn unreadable_json_names_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "bad.json", "{\n  \"feature_names\": [\"a\"],\n  \"trajectories\": [\n    {\"id\": \"x\", \"features\": [1.0,]}\n  ]\n}\n");
    simulate_fails(&p, &[], "line 4");
    simulate_fails(&p, &[], "bad.json");
}

#[test]
fn ragged_csv_row() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "ragged.csv", "id,a,b\nx,1,2\ny,3\nz,4,5\n");
    simulate_fails(&p, &[], "line 3 (id `y`): 2 values, expected 3");
}

#[test]
fn ragged_json_row() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "ragged.json",
        r#"{"feature_names": ["a", "b"], "trajectories": [{"id": "x", "features": [1, 2]}, {"id": "y", "features": [1]}]}"#,
    );
    simulate_fails(&p, &[], "trajectory 1 (id `y`): 1 features, expected 2");
}

#[test]
fn nan_and_inf_in_csv() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "nan.csv", "id,a,b\nx,1,2\ny,NaN,2\n");
    simulate_fails(&p, &[], "line 3 (id `y`), column `a`: NaN is not finite");
    let p = write(dir.path(), "inf.csv", "id,a,b\nx,1,2\ny,3,inf\n");
    simulate_fails(&p, &[], "column `b`: inf is not finite");
    let p = write(dir.path(), "text.csv", "id,a,b\nx,1,2\ny,3,fast\n");
    simulate_fails(&p, &[], "`fast` is not a number");
}

/// Finite values near the largest double: the table's statistics stay finite and fit their
/// columns (it printed `inf` and 300-digit numbers).
#[test]
fn huge_features_are_described_in_scientific_notation() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "huge.csv",
        "id,a,b\nx,1,2\ny,3,-1e308\nz,2,1e308\n",
    );
    let shown = mixrank()
        .args(["datasets", "show"])
        .arg(&p)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let shown = String::from_utf8(shown).unwrap();
    let b = shown.lines().find(|l| l.starts_with("b ")).expect("row b");
    assert!(b.contains("1.0000e308") && b.contains("-1.0000e308"), "{b}");
    assert!(!b.contains("inf") && b.len() < 100, "{b}");

    // A name longer than a format width may be (65 535) is shown whole, not a panic.
    let long = "n".repeat(70_000);
    let p = write(
        dir.path(),
        "long.csv",
        &format!("id,{long},b\nx,1,2\ny,3,4\n"),
    );
    let shown = mixrank()
        .args(["datasets", "show"])
        .arg(&p)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let shown = String::from_utf8(shown).unwrap();
    assert!(
        shown.lines().any(|l| l.starts_with(&long)),
        "the long name's row"
    );
    let b = shown.lines().find(|l| l.starts_with("b ")).expect("row b");
    assert!(b.len() < 170, "{b}");
}

#[test]
fn out_of_range_json_number() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "inf.json",
        r#"{"feature_names": ["a"], "trajectories": [{"id": "x", "features": [1e999]}, {"id": "y", "features": [1]}]}"#,
    );
    simulate_fails(&p, &[], "inf.json: invalid JSON set");
}

#[test]
fn duplicate_ids() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "dup.csv", "id,a\nx,1\ny,2\nx,3\n");
    simulate_fails(&p, &[], "dup.csv: line 4: duplicate id `x`");
}

#[test]
fn fewer_items_than_query_size() {
    let dir = tempfile::tempdir().unwrap();
    let p = small_csv(dir.path(), 4);
    simulate_fails(
        &p,
        &[],
        "query size: 6 is more than the 4 items of the set: a query's items are distinct",
    );
}

#[test]
fn bad_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let p = small_csv(dir.path(), 20);
    simulate_fails(
        &p,
        &["--modes", "0"],
        "'--modes <MODES>': must be at least 1",
    );
    simulate_fails(
        &p,
        &["--query-size", "1"],
        "must be 2 to 9 (one digit key per item)",
    );
    simulate_fails(&p, &["--query-size", "10"], "must be 2 to 9");
    simulate_fails(
        &p,
        &["--methods", "ig,dqn"],
        "invalid value 'dqn' for '--methods",
    );
    simulate_fails(&p, &["--methods", "ig,ig"], "method `ig` is listed twice");
    // Counts too large to allocate are refused, not an aborted allocation.
    for (flag, says) in [
        ("--runs", "invalid runs: 100000000000 is more than"),
        ("--queries", "invalid queries"),
        ("--samples", "invalid mh chains"),
    ] {
        mixrank()
            .args(["simulate", "--dataset", &p, flag, "100000000000"])
            .assert()
            .failure()
            .stderr(predicate::str::contains(says));
    }
    // Settings of how queries are chosen, with only random queries: refused, not ignored.
    simulate_fails(
        &p,
        &["--methods", "random", "--first-query", "prior"],
        "--first-query prior: random queries are not chosen",
    );
    simulate_fails(
        &p,
        &["--methods", "random", "--fresh-answers"],
        "--fresh-answers: random queries are not searched for",
    );
    // The results are JSON whatever --out is named: a name that says otherwise is refused.
    mixrank()
        .args(["simulate", "--dataset", &p, "--out", "results.csv"])
        .assert()
        .failure()
        .stderr(predicate::str::contains(
            "results.csv: --out writes the results as JSON",
        ));
    mixrank()
        .args(["bench", "--dataset", &p, "--history", "100000000000"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("invalid history"));
    // A thread count far beyond the cores is refused before any thread starts.
    simulate_fails(&p, &["--threads", "10000"], "must be 1 to 256");
    simulate_fails(&p, &["--threads", "0"], "must be 1 to 256");
    simulate_fails(
        &p,
        &["--modes", "auto", "--estimate", "mean"],
        "the posterior mean needs a fixed number of modes",
    );
    simulate_fails(
        &p,
        &["--modes", "auto", "--sampler", "elliptical"],
        "--sampler elliptical has no effect with --modes auto",
    );
    simulate_fails(
        &p,
        &["--max-modes", "3"],
        "--max-modes is a setting of --modes auto, and no learner here learns its modes",
    );
    // Flags an experiment command would ignore are refused.
    for (args, message) in [
        (
            &["experiment", "list", "--quick"][..],
            "`experiment list` only lists the experiments",
        ),
        (
            &["experiment", "synthetic-m5", "--sessions", "s.json"][..],
            "--sessions is read only by unimodal-baseline",
        ),
    ] {
        mixrank()
            .args(args)
            .assert()
            .failure()
            .stderr(predicate::str::contains(message));
    }
    // A stopping threshold information never falls below is refused before anything starts.
    mixrank()
        .args(["annotate", "--stop-below", "-1"])
        .assert()
        .failure()
        .stderr(predicate::str::contains(
            "must be a positive, finite number of nats",
        ));
    // diagnose's --dataset settings make no sense with a session.
    mixrank()
        .args(["diagnose", "--session", "s.json", "--history", "3"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("cannot be used with"));
    mixrank()
        .args(["simulate", "--dataset", &p, "--runs", "0"])
        .assert()
        .failure()
        .stderr(predicate::str::contains(
            "'--runs <RUNS>': must be at least 1",
        ));
}

#[test]
fn beyond_identifiability_warns_but_runs() {
    let dir = tempfile::tempdir().unwrap();
    let p = small_csv(dir.path(), 20);
    mixrank()
        .args([
            "simulate",
            "--dataset",
            &p,
            "--runs",
            "1",
            "--queries",
            "1",
            "--modes",
            "3",
        ])
        .args(["--methods", "random", "--eval-queries", "2"])
        .assert()
        .success()
        .stderr(predicate::str::contains(
            "beyond the identifiability bound M <= floor((K-2)/2)! = 2! = 2",
        ));
}

/// `simulate` on `dataset` with ig and random, two runs, three evaluation queries and seed 5,
/// plus `flags`, its JSON written to `dir/<name>.json`: the printed table and the JSON.
fn simulate_ig_random(
    dir: &Path,
    dataset: &str,
    queries: &str,
    flags: &[&str],
    name: &str,
) -> (String, serde_json::Value) {
    let out = dir.join(format!("{name}.json"));
    let assert = mixrank()
        .args([
            "simulate",
            "--dataset",
            dataset,
            "--runs",
            "2",
            "--queries",
            queries,
        ])
        .args([
            "--methods",
            "ig,random",
            "--eval-queries",
            "3",
            "--seed",
            "5",
        ])
        .args(flags)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8(assert.get_output().stdout.clone()).unwrap();
    let v = serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap();
    (stdout, v)
}

/// `--estimate mean` changes what the MSE scores and nothing else: the same seed asks the same
/// queries and gets the same log-likelihoods, and the table names the learner's departures.
#[test]
fn the_estimate_changes_only_the_mse() {
    let dir = tempfile::tempdir().unwrap();
    let p = small_csv(dir.path(), 40);
    let run = |estimate: &str| {
        let flags = [
            "--sampler",
            "elliptical",
            "--warm-start",
            "--estimate",
            estimate,
        ];
        simulate_ig_random(dir.path(), &p, "4", &flags, estimate)
    };
    let (map_table, map) = run("map");
    let (mean_table, mean) = run("mean");
    assert!(
        map_table.contains("learner: sampler elliptical · warm starts\n"),
        "{map_table}"
    );
    assert!(
        mean_table.contains("learner: sampler elliptical · warm starts · estimate: posterior mean"),
        "{mean_table}"
    );
    for method in ["ig", "random"] {
        let (a, b) = (&map["methods"][method], &mean["methods"][method]);
        assert_eq!(a["ll"], b["ll"]);
        assert_eq!(a["answers"], b["answers"]);
        assert_ne!(a["mse"], b["mse"]);
    }
    assert_eq!(mean["config"]["arms"][0]["engine"]["estimate"], "mean");
    assert_eq!(
        mean["config"]["arms"][0]["engine"]["mh"]["warm_start"],
        true
    );
    assert!(map["config"]["arms"][0]["engine"].get("estimate").is_none());
}

/// `--samples` and `--mh-steps` set the chains: the table names them, the JSON stores them, and
/// with the paper's values given explicitly the run is the default run.
#[test]
fn simulate_sets_the_chains_and_names_them() {
    let dir = tempfile::tempdir().unwrap();
    let p = small_csv(dir.path(), 40);
    let (table, short) = simulate_ig_random(
        dir.path(),
        &p,
        "3",
        &["--samples", "20", "--mh-steps", "30"],
        "short",
    );
    assert!(table.contains("learner: 20 chains × 30 steps\n"), "{table}");
    let mh = &short["config"]["arms"][0]["engine"]["mh"];
    assert_eq!(
        (mh["chains"].as_u64(), mh["steps"].as_u64()),
        (Some(20), Some(30))
    );
    let (paper_table, paper) = simulate_ig_random(
        dir.path(),
        &p,
        "3",
        &["--samples", "100", "--mh-steps", "200"],
        "paper",
    );
    let (_, default) = simulate_ig_random(dir.path(), &p, "3", &[], "default");
    assert!(!paper_table.contains("learner:"), "{paper_table}");
    assert_eq!(paper["methods"], default["methods"]);
    assert_ne!(short["methods"]["ig"]["ll"], default["methods"]["ig"]["ll"]);
}

/// When no MSE can be shown (learner M ≠ true M), the table says that the estimate chosen has
/// nothing to score; when one is shown, it does not.
#[test]
fn an_estimate_without_an_mse_is_said_to_score_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let p = small_csv(dir.path(), 30);
    let table = |true_modes: &str| {
        let assert = mixrank()
            .args(["simulate", "--dataset", &p, "--runs", "1", "--queries", "2"])
            .args(["--methods", "random", "--eval-queries", "2", "--seed", "3"])
            .args(["--modes", "2", "--true-modes", true_modes])
            .args(["--estimate", "mean"])
            .assert()
            .success();
        String::from_utf8(assert.get_output().stdout.clone()).unwrap()
    };
    let note = "the estimate is scored by the MSE only, and there is none here";
    let without = table("3");
    assert!(without.contains(note), "{without}");
    let with = table("2");
    assert!(!with.contains(note), "{with}");
}

#[test]
fn simulate_is_independent_of_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let p = small_csv(dir.path(), 40);
    let run = |threads: &str, out: &str| {
        let out = dir.path().join(out);
        mixrank()
            .args(["simulate", "--dataset", &p, "--runs", "3", "--queries", "3"])
            .args([
                "--methods",
                "ig,random,volume",
                "--eval-queries",
                "3",
                "--seed",
                "4",
            ])
            .args(["--threads", threads, "--out"])
            .arg(&out)
            .assert()
            .success()
            .stdout(predicate::str::contains("paired t-test ig vs random"));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap();
        v
    };
    let one = run("1", "one.json");
    let two = run("2", "two.json");
    assert_eq!(one, two);
    // The JSON holds the curves [run][query] and per-run AUCs.
    let ig = &one["methods"]["ig"];
    assert_eq!(ig["mse"].as_array().unwrap().len(), 3);
    assert_eq!(ig["ll"][0].as_array().unwrap().len(), 3);
    assert_eq!(ig["auc_ll"].as_array().unwrap().len(), 3);
    assert_eq!(one["config"]["runs"], 3);
}

#[test]
fn bench_prints_json() {
    let out = mixrank()
        .args([
            "bench",
            "--dataset",
            "synthetic",
            "--repeats",
            "2",
            "--samples",
            "20",
            "--json",
        ])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    for key in ["posterior_ms", "query_ms", "total_ms"] {
        assert!(v[key]["median"].as_f64().unwrap() > 0.0);
        assert!(v[key]["p95"].as_f64().unwrap() >= v[key]["median"].as_f64().unwrap());
    }
    assert_eq!(v["samples"], 20);
    assert_eq!(v["modes_label"], "2");
    assert_eq!(v["learner"], serde_json::json!([]));
    let vectors = v["vectors"].as_str().unwrap();
    assert!(
        ["avx512", "avx2", "baseline"].contains(&vectors),
        "{vectors}"
    );
    // With no answers the first query is drawn, not searched: no IG time in either output.
    let none = |json: bool| {
        let mut cmd = mixrank();
        cmd.args([
            "bench",
            "--dataset",
            "synthetic",
            "--repeats",
            "2",
            "--history",
            "0",
        ]);
        if json {
            cmd.arg("--json");
        }
        cmd.assert().success().get_output().stdout.clone()
    };
    let v: serde_json::Value = serde_json::from_slice(&none(true)).unwrap();
    assert!(v["query_ms"].is_null(), "{}", v["query_ms"]);
    assert!(v["posterior_ms"]["median"].as_f64().unwrap() > 0.0);
    let text = String::from_utf8(none(false)).unwrap();
    assert!(text.contains("next IG query     none: "), "{text}");
    // A learner other than the paper's is named with its timings.
    mixrank()
        .args([
            "bench",
            "--dataset",
            "synthetic",
            "--repeats",
            "2",
            "--samples",
            "20",
        ])
        .args(["--sampler", "elliptical", "--warm-start"])
        .assert()
        .success()
        .stdout(predicate::str::contains(
            "learner: sampler elliptical · warm starts",
        ));
}

/// `bench --modes auto` times the sparse mixture's step; it has no fixed labels to diagnose.
#[test]
fn bench_times_auto_modes() {
    let out = mixrank()
        .args([
            "bench",
            "--dataset",
            "synthetic",
            "--modes",
            "auto",
            "--repeats",
            "2",
            "--samples",
            "20",
            "--json",
        ])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    assert!(v["total_ms"]["median"].as_f64().unwrap() > 0.0);
    assert_eq!(v["modes"], 5);
    assert_eq!(v["modes_label"], "auto (up to 5)");
    assert!(v["diagnostics"].is_null());
    // The table says auto, and why there are no diagnostics.
    mixrank()
        .args(["bench", "--dataset", "synthetic", "--modes", "auto"])
        .args(["--repeats", "2", "--samples", "20"])
        .assert()
        .success()
        .stdout(predicate::str::contains("M = auto (up to 5)"))
        .stdout(predicate::str::contains("diagnostics       none"));
    // Its sweeps go on from the previous update with --warm-start (once refused), and the
    // table names the departure.
    mixrank()
        .args([
            "bench",
            "--dataset",
            "synthetic",
            "--modes",
            "auto",
            "--warm-start",
        ])
        .args(["--repeats", "2", "--samples", "20"])
        .assert()
        .success()
        .stdout(predicate::str::contains("learner: warm starts"));
}

#[test]
fn experiments_list_and_run() {
    mixrank()
        .args(["experiment", "list"])
        .assert()
        .success()
        .stdout(predicate::str::contains("unimodal-vs-bimodal"))
        .stdout(predicate::str::contains("policy-reward"));
    mixrank()
        .args(["experiment", "fig-99"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("invalid value 'fig-99'"))
        .stderr(predicate::str::contains("unimodal-vs-bimodal"));
    let dir = tempfile::tempdir().unwrap();
    for name in ["unimodal-vs-bimodal", "unimodal-baseline"] {
        let out = dir.path().join(name);
        mixrank()
            .args(["experiment", name, "--runs", "2", "--queries", "3", "--out"])
            .arg(&out)
            .assert()
            .success()
            .stdout(predicate::str::contains("paired t"));
        let results: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap())
                .unwrap();
        assert!(results.as_object().is_some_and(|o| !o.is_empty()));
        assert!(std::fs::read_to_string(out.join("summary.md"))
            .unwrap()
            .contains(&format!("# {name}")));
    }
    let png = std::fs::read(dir.path().join("unimodal-vs-bimodal/mse.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn small_set_names_the_file_and_the_real_constraint() {
    let dir = tempfile::tempdir().unwrap();
    let p = small_csv(dir.path(), 7);
    simulate_fails(
        &p,
        &["--methods", "random"],
        "20 evaluation queries need 20 distinct queries of 6 items, but a set of 7 items has only 7",
    );
    simulate_fails(&p, &["--methods", "random"], "small.csv");
}

/// `bench` and `diagnose` on a set too small for their queries name the file and the flag that
/// fits it.
#[test]
fn bench_and_diagnose_on_a_small_set_name_the_file_and_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let three = small_csv(dir.path(), 3);
    for command in ["bench", "diagnose"] {
        let out = mixrank()
            .args([command, "--dataset", three.as_str()])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{command}: {err}");
        for part in [
            "small.csv",
            "more than the 3 items",
            "--query-size of 3 or less",
        ] {
            assert!(
                err.contains(part),
                "{command}: `{part}` missing from: {err}"
            );
        }
    }
    // Seven items make seven distinct queries of 6: fifteen answered ones cannot be drawn.
    let seven = small_csv(dir.path(), 7);
    let out = mixrank()
        .args(["bench", "--dataset", seven.as_str(), "--repeats", "1"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    for part in ["small.csv with --history 15", "a smaller --history fits"] {
        assert!(err.contains(part), "`{part}` missing from: {err}");
    }
}

#[test]
fn unwritable_outputs_are_refused_before_the_work() {
    let dir = tempfile::tempdir().unwrap();
    let p = small_csv(dir.path(), 20);
    let missing = dir.path().join("no").join("such").join("out.json");
    // 10000 runs would take minutes: failing at once shows the check comes first.
    mixrank()
        .args(["simulate", "--dataset", &p, "--runs", "10000", "--out"])
        .arg(&missing)
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("out.json: its folder ").and(predicate::str::contains(
                "no/such does not exist; create it first",
            )),
        );
    mixrank()
        .args(["simulate", "--dataset", &p, "--runs", "10000", "--out"])
        .arg(dir.path())
        .assert()
        .failure()
        .stderr(predicate::str::contains("is a folder"));
    let file = dir.path().join("a-file");
    std::fs::write(&file, b"x").unwrap();
    mixrank()
        .args(["experiment", "querying", "--out"])
        .arg(&file)
        .assert()
        .failure()
        .stderr(predicate::str::contains("a-file: is a file"));
}

#[test]
fn io_errors_print_their_cause_once() {
    // A "folder" that is a file: writing into it fails with the system's ENOTDIR.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let out = mixrank()
        .args(["simulate", "--dataset", "synthetic", "--out"])
        .arg(file.join("out.json"))
        .assert()
        .failure()
        .get_output()
        .stderr
        .clone();
    let text = String::from_utf8_lossy(&out);
    assert_eq!(text.matches("os error 20").count(), 1, "{text}");
}

#[test]
fn control_characters_in_ids_never_reach_the_terminal() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("evil.csv");
    std::fs::write(&p, "id,a\nx\x1b]2;pwned\x07,1\nx\x1b]2;pwned\x07,2\n").unwrap();
    let out = mixrank()
        .args(["simulate", "--dataset"])
        .arg(&p)
        .assert()
        .failure()
        .get_output()
        .stderr
        .clone();
    let text = String::from_utf8_lossy(&out);
    assert!(!text.contains('\x1b') && !text.contains('\x07'), "{text:?}");
    assert!(text.contains("\\x1b]2;pwned\\x07"), "{text}");
}

#[test]
fn method_names_keep_their_aliases() {
    let dir = tempfile::tempdir().unwrap();
    let p = small_csv(dir.path(), 20);
    mixrank()
        .args(["simulate", "--dataset", &p, "--runs", "1", "--queries", "1"])
        .args(["--eval-queries", "2", "--methods", "VR,Info-Gain"])
        .assert()
        .success()
        .stdout(predicate::str::contains("volume"));
}

/// `diagnose` reports the sampler's convergence, the MAP against a long search and the query
/// against random ones, as JSON; it needs a session or a set.
#[test]
fn diagnose_reports_sampler_map_and_query_checks() {
    let diagnose = |dir: Option<&std::path::Path>, args: &[&str]| -> String {
        let mut command = Command::cargo_bin("mixrank").unwrap();
        if let Some(dir) = dir {
            command.current_dir(dir);
        }
        let out = command.arg("diagnose").args(args).assert().success();
        String::from_utf8(out.get_output().stdout.clone()).unwrap()
    };
    let synthetic = [
        "--dataset",
        "synthetic",
        "--history",
        "4",
        "--samples",
        "20",
    ];
    let out = diagnose(
        None,
        &[&synthetic[..], &["--random-queries", "50", "--json"]].concat(),
    );
    let d: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(d["answers"], 4);
    let params = d["parameters"].as_array().unwrap();
    assert_eq!(
        params.len(),
        2 * 3 + 2,
        "ω of 2 modes × 3 features, and 2 α"
    );
    assert!(params
        .iter()
        .all(|p| p["split_rhat"].as_f64().unwrap() > 0.9));
    let acceptance = d["acceptance"]["overall"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&acceptance));
    assert!(d["map"]["shortfall"].as_f64().unwrap() > -1e-6);
    let share = d["query"]["share_below_chosen"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&share));
    assert_eq!(d["query"]["random_queries"], 50);
    assert_eq!(d["blind_directions"], serde_json::json!([]));
    // The text says how to read an R̂ above 1.1 (the paper's chains never mix), and a chosen
    // query that most random ones beat, exactly when the numbers call for it.
    let text = diagnose(
        None,
        &[&synthetic[..], &["--random-queries", "50"]].concat(),
    );
    let worst = d["worst_split_rhat"].as_f64().unwrap();
    assert_eq!(
        text.contains("R̂ above 1.1: each chain stays"),
        worst > 1.1,
        "{text}"
    );
    let beaten =
        d["query"]["random_best"].as_f64().unwrap() > d["query"]["chosen"].as_f64().unwrap();
    assert_eq!(
        text.contains("most random queries score above the chosen one"),
        share < 0.5 && beaten,
        "{text}"
    );
    // Items that all look alike: every query scores 0, which is said as such, not as a poor
    // search (none of the random queries scores above the chosen one either).
    let dir = tempfile::tempdir().unwrap();
    let rows: String = (0..12).map(|i| format!("r{i},0.5,10\n")).collect();
    std::fs::write(dir.path().join("same.csv"), format!("id,a,b\n{rows}")).unwrap();
    let same = diagnose(
        Some(dir.path()),
        &[
            "--dataset",
            "same.csv",
            "--history",
            "2",
            "--samples",
            "20",
            "--random-queries",
            "20",
        ],
    );
    assert!(same.contains("no query carries information"), "{same}");
    assert!(!same.contains("most random queries score above"), "{same}");
    // The learner's sampler is a flag of --dataset (and named), not of a session's own learner.
    let elliptical = diagnose(
        None,
        &[
            &synthetic[..],
            &[
                "--random-queries",
                "50",
                "--sampler",
                "elliptical",
                "--warm-start",
            ],
        ]
        .concat(),
    );
    assert!(
        elliptical.contains("learner: sampler elliptical · warm starts"),
        "{elliptical}"
    );
    assert!(!text.contains("learner:"), "{text}");
    assert_ne!(
        elliptical.lines().nth(2),
        text.lines().nth(1),
        "another sampler, other chains"
    );
    Command::cargo_bin("mixrank")
        .unwrap()
        .args(["diagnose", "--session", "s.json", "--sampler", "elliptical"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("cannot be used with"));
    // A one-hot group of columns: their sum is the same for every item.
    let dir = tempfile::tempdir().unwrap();
    let mut csv = String::from("id,left,right,speed\n");
    for i in 0..30 {
        let left = i % 2;
        csv.push_str(&format!(
            "t{i},{left},{},{}\n",
            1 - left,
            (i * 7 % 11) as f64 / 3.0
        ));
    }
    let one_hot = write(dir.path(), "one_hot.csv", &csv);
    mixrank()
        .args([
            "diagnose",
            "--dataset",
            &one_hot,
            "--history",
            "3",
            "--samples",
            "10",
        ])
        .args(["--random-queries", "10"])
        .assert()
        .success()
        .stdout(predicate::str::contains(
            "blind direction   0.707 left + 0.707 right (standardised features)\n                  every item has the same value along these",
        ));
    // Fewer items than features: the first three are listed, then a count.
    let mut csv = String::from("id,a,b,c,d,e,f,g,h\n");
    for i in 0..4 {
        let row: Vec<String> = (0..8).map(|f| ((i * 5 + f * 3) % 7).to_string()).collect();
        csv.push_str(&format!("t{i},{}\n", row.join(",")));
    }
    let wide = write(dir.path(), "wide.csv", &csv);
    let out = mixrank()
        .args(["diagnose", "--dataset", &wide, "--history", "2"])
        .args([
            "--samples",
            "10",
            "--random-queries",
            "5",
            "--query-size",
            "3",
        ])
        .assert()
        .success();
    let stdout = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    assert_eq!(stdout.matches("blind direction   ").count(), 3, "{stdout}");
    assert!(
        stdout.contains("and 2 more blind directions (all in --json)"),
        "{stdout}"
    );
    Command::cargo_bin("mixrank")
        .unwrap()
        .arg("diagnose")
        .assert()
        .failure()
        .stderr(predicates::str::contains("--session"));
}

/// The stopping rule: a threshold no query reaches stops every run after its first query (the
/// curves keep their last values); one every query passes asks the whole budget.
#[test]
fn simulate_stops_below_a_threshold() {
    let dir = tempfile::tempdir().unwrap();
    let run = |threshold: &str, out: &Path| {
        Command::cargo_bin("mixrank")
            .unwrap()
            .args([
                "simulate",
                "--dataset",
                "synthetic",
                "--methods",
                "ig,random",
                "--runs",
                "3",
                "--queries",
                "4",
                "--seed",
                "2",
                "--stop-below",
                threshold,
                "--out",
            ])
            .arg(out)
            .assert()
            .success()
            .stdout(predicates::str::contains("queries asked"));
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap();
        // The rule reads the best query's information: random queries never stop it.
        assert_eq!(
            json["methods"]["random"]["queries_asked"],
            serde_json::json!([4, 4, 4])
        );
        json["methods"]["ig"].clone()
    };
    let stopped = run("1000", &dir.path().join("a.json"));
    assert_eq!(stopped["queries_asked"], serde_json::json!([1, 1, 1]));
    for curve in stopped["ll"].as_array().unwrap() {
        let c = curve.as_array().unwrap();
        assert_eq!(c.len(), 4);
        assert!(
            c.iter().all(|v| v == &c[0]),
            "stays at its last value: {c:?}"
        );
    }
    let full = run("1e-12", &dir.path().join("b.json"));
    assert_eq!(full["queries_asked"], serde_json::json!([4, 4, 4]));
    // A threshold information never falls below would never stop: refused.
    simulate_fails("synthetic", &["--stop-below", "-1"], "must be a positive");
}

/// Output into a pipe that the reader has closed (`mixrank datasets export ... | head -1`) ends
/// the run quietly with SIGPIPE's status 141, not with a panic.
#[test]
fn a_closed_pipe_ends_the_run_quietly() {
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("mixrank"))
        .args(["datasets", "export", "lunar_lander"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The reader goes away before reading anything: the export (far more than a pipe holds)
    // then meets a closed pipe.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(141), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// A note on stderr into a closed pipe (`mixrank merge ... 2>&1 | head`) ends the run like a
/// closed stdout does: status 141, not a panic (101).
#[test]
fn a_closed_stderr_ends_the_run_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let parts: Vec<_> = (0..2)
        .map(|i| {
            let part = dir.path().join(format!("p{i}.json"));
            mixrank()
                .env_remove("SLURM_ARRAY_TASK_ID")
                .env_remove("JOB_COMPLETION_INDEX")
                .args(["simulate", "--dataset", "synthetic", "--methods", "random"])
                .args(["--runs", "2", "--queries", "2", "--eval-queries", "2"])
                .args(["--shard", &format!("{i}/2"), "--out"])
                .arg(&part)
                .assert()
                .success();
            part
        })
        .collect();
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("mixrank"))
        .arg("merge")
        .arg(dir.path().join("merged.json"))
        .args(&parts)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    drop(child.stderr.take());
    assert_eq!(child.wait().unwrap().code(), Some(141));
}

/// `--first-query prior` changes only the learners that search (random's curves stay the same),
/// gives their first query an information estimate, and is named in the table and the JSON.
#[test]
fn the_first_query_from_the_prior_changes_only_searching_learners() {
    let dir = tempfile::tempdir().unwrap();
    let p = small_csv(dir.path(), 40);
    let run =
        |first: &str| simulate_ig_random(dir.path(), &p, "3", &["--first-query", first], first);
    let (random_table, random_first) = run("random");
    let (prior_table, prior_first) = run("prior");
    assert!(!random_table.contains("learner:"), "{random_table}");
    assert!(
        prior_table.contains("learner: first query from the prior\n"),
        "{prior_table}"
    );
    let (a, b) = (&random_first["methods"], &prior_first["methods"]);
    assert_eq!(a["random"]["answers"], b["random"]["answers"]);
    assert_eq!(a["random"]["ll"], b["random"]["ll"]);
    assert_ne!(a["ig"]["answers"], b["ig"]["answers"]);
    assert!(a["ig"]["info"][0][0].is_null());
    assert!(b["ig"]["info"][0][0].as_f64().is_some_and(|i| i > 0.0));
    assert_eq!(
        prior_first["config"]["arms"][0]["engine"]["first_query"],
        "prior"
    );
    assert!(random_first["config"]["arms"][0]["engine"]
        .get("first_query")
        .is_none());
}

/// Experts who rank only their best k, or tie close rewards, change every number of the table,
/// so the table names them, and the answers are what was asked for.
#[test]
fn simulate_names_how_the_experts_answer() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sim.json");
    let run = mixrank()
        .args([
            "simulate",
            "--dataset",
            "synthetic",
            "--methods",
            "random",
            "--runs",
            "2",
            "--queries",
            "3",
            "--top-k",
            "3",
            "--tie-below",
            "0.3",
            "--threads",
            "1",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8(run.get_output().stdout.clone()).unwrap();
    assert!(
        stdout.contains(
            "experts: rank only their best 3 of each query · tie items whose rewards differ by \
             less than 0.3"
        ),
        "{stdout}"
    );
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let answers = json["methods"]["random"]["answers"].as_array().unwrap();
    for answer in answers.iter().flat_map(|run| run.as_array().unwrap()) {
        assert_eq!(answer["ranking"].as_array().unwrap().len(), 3, "{answer}");
    }
}
