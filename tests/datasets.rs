//! The bundled trajectory sets: they load through the one loader, their motion validates, the
//! generators reproduce what is shipped, export round-trips, and bad sets get clear errors.

use std::path::Path;

use assert_cmd::Command;
use mixrank::dataset::{self, lunar_lander, Motion};
use predicates::prelude::*;

fn mixrank() -> Command {
    Command::cargo_bin("mixrank").expect("the binary is built")
}

#[test]
fn bundled_sets_load_with_motion() {
    for (name, items, features, has_motion) in [
        ("lunar_lander", 1000, 8, true),
        ("fetch", 351, 13, true),
        ("synthetic", 1110, 3, false),
        ("reach", 24, 9, true),
    ] {
        let set = dataset::load(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!((set.len(), set.dim()), (items, features), "{name}");
        let motion = set.motion().unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(motion.is_some(), has_motion, "{name}");
        if let Some(m) = motion {
            assert_eq!(m.len(), items);
        }
    }
    mixrank()
        .arg("datasets")
        .assert()
        .success()
        .stdout(predicate::str::contains("lunar_lander"))
        .stdout(predicate::str::contains("fetch"))
        .stdout(predicate::str::contains("synthetic"));
}

#[test]
fn lunar_lander_set_is_varied() {
    let set = dataset::load("lunar_lander").unwrap();
    let landed = set
        .trajectories
        .iter()
        .filter(|t| t.metadata["landed_on_pad"] == true)
        .count();
    assert!(landed > 20 && landed < 900, "{landed} landed on the pad");
    let motion = set.motion().unwrap().unwrap();
    let durations: Vec<f64> = set
        .trajectories
        .iter()
        .map(|t| match motion.get(&t.id) {
            Some(m) => m.duration(),
            None => panic!("no motion for {}", t.id),
        })
        .collect();
    assert!(
        durations.iter().any(|&d| d < 3.0),
        "some episodes crash fast"
    );
    assert!(
        durations.iter().any(|&d| d > 19.0),
        "some hover to the time limit"
    );
    assert_eq!(set.instructions.len(), 2);
}

/// The ending read off the stored motion agrees with the generator's own record of landing on
/// the pad, and every kind of ending occurs in the shipped set.
#[test]
fn lunar_lander_endings_match_the_generator() {
    use lunar_lander::Ending;
    let set = dataset::load("lunar_lander").unwrap();
    let motion = set.motion().unwrap().unwrap();
    let mut seen = std::collections::BTreeMap::new();
    let mut disagree = Vec::new();
    for t in &set.trajectories {
        let Some(Motion::LunarLander(m)) = motion.get(&t.id) else {
            panic!("no LunarLander motion for {}", t.id);
        };
        let (ending, at) = m.ending().unwrap();
        assert!((at - m.x.len().saturating_sub(1) as f64 / m.rate_hz).abs() < 1e-9);
        *seen.entry(format!("{ending:?}")).or_insert(0) += 1;
        if (ending == Ending::LandedOnPad) != (t.metadata["landed_on_pad"] == true) {
            disagree.push(t.id.clone());
        }
    }
    eprintln!("endings {seen:?}; disagreeing with landed_on_pad: {disagree:?}");
    assert!(
        disagree.is_empty(),
        "{} disagree: {disagree:?}",
        disagree.len()
    );
    for kind in ["LandedOnPad", "Crashed", "LeftScreen", "TimeLimit"] {
        assert!(seen.contains_key(kind), "no {kind} in {seen:?}");
    }
}

/// The shipped policies pass the generator's look-alike rule pairwise, and between them show at
/// four different main behaviours (falls, hovers, leaves the screen, lands on the pad).
#[test]
fn lunar_lander_policies_look_different() {
    let set = dataset::load("lunar_lander").unwrap();
    let params = &set.generator.as_ref().unwrap()["parameters"];
    let signatures: Vec<lunar_lander::Signature> =
        serde_json::from_value(params["signatures"].clone()).unwrap();
    assert_eq!(signatures.len(), 10);
    for (i, a) in signatures.iter().enumerate() {
        for (j, b) in signatures.iter().enumerate().skip(i + 1) {
            assert!(!a.looks_like(b), "p{i} looks like p{j}: {a:?} {b:?}");
        }
    }
    let mut main: Vec<_> = signatures.iter().map(|s| s.dominant()).collect();
    main.sort_by_key(|b| format!("{b:?}"));
    main.dedup();
    assert!(main.len() >= 4, "main behaviours {main:?}");
    // The stored signature of a policy is what its shipped rollouts show.
    for (p, sig) in signatures.iter().enumerate() {
        let landed = set
            .trajectories
            .iter()
            .filter(|t| t.metadata["policy"] == p && t.metadata["landed_on_pad"] == true)
            .count();
        assert_eq!(landed as f64 / 100.0, sig.shares[4], "p{p}");
    }
}

/// A few LunarLander trajectories regenerated from their stored policy and episode seed give the
/// shipped features exactly.
#[test]
fn lunar_lander_trajectories_regenerate() {
    let set = dataset::load("lunar_lander").unwrap();
    let constants = &set.generator.as_ref().unwrap()["parameters"]["policy_constants"];
    for id in ["p0_r000", "p3_r017", "p6_r042", "p8_r099"] {
        let t = &set.trajectories[set.index_of(id).unwrap()];
        let policy = t.metadata["policy"].as_u64().unwrap() as usize;
        let c: Vec<f64> = serde_json::from_value(constants[policy].clone()).unwrap();
        let params = mixrank::sim::lunar_lander::HeuristicParams {
            c: c.try_into().expect("ten constants"),
        };
        let again = lunar_lander::rollout(&params, t.metadata["seed"].as_u64().unwrap());
        assert_eq!(again.features, t.features, "{id}");
        assert_eq!(
            again.landed_on_pad,
            t.metadata["landed_on_pad"] == true,
            "{id}"
        );
    }
}

/// The Fetch, synthetic and reach generators reproduce the shipped files byte for byte.
#[test]
fn fetch_synthetic_and_reach_regenerate_exactly() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["fetch", "synthetic", "reach"] {
        let out = dir.path().join(name);
        let generated = dataset::bundle::generate(name, 0).unwrap();
        dataset::bundle::write(&out, &generated).unwrap();
        let shipped = dataset::bundled_dir().join(name);
        for file in [
            "manifest.json",
            "trajectories.json",
            "motion.json.gz",
            "features.toml",
        ] {
            let a = std::fs::read(shipped.join(file)).ok();
            let b = std::fs::read(out.join(file)).ok();
            assert!(a == b, "{name}/{file} differs from the shipped one");
        }
    }
}

/// A shipped set with a feature spec recomputes to itself: `mixrank features` with the spec
/// unchanged rewrites nothing, so the sessions recorded on it stay valid (the reach table
/// was rounded to six decimals, and a recompute changed its content hash).
#[test]
fn recomputing_a_shipped_set_from_its_own_spec_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let copy = copy_set("reach", dir.path());
    let before: Vec<(std::ffi::OsString, Vec<u8>)> = std::fs::read_dir(&copy)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (e.file_name(), std::fs::read(e.path()).unwrap())
        })
        .collect();
    mixrank()
        .args(["features", "--dataset"])
        .arg(&copy)
        .assert()
        .success()
        .stderr(predicate::str::contains("the features changed").not());
    for (name, bytes) in before {
        assert!(
            std::fs::read(copy.join(&name)).unwrap() == bytes,
            "{name:?} changed"
        );
    }
}

#[test]
fn fetch_features_follow_the_paper() {
    let set = dataset::load("fetch").unwrap();
    for t in &set.trajectories {
        let f = &t.features;
        assert_eq!(f[0] + f[1] + f[2], 1.0, "one-hot shelf of {}", t.id);
        let (speed, grasp, height, width) = (f[3], f[5], f[7], f[9]);
        assert!((f[4] - speed * (1.0 - speed)).abs() < 1e-9);
        assert!((f[6] - grasp * (1.0 - grasp)).abs() < 1e-9);
        assert!((f[8] - height * (1.0 - height)).abs() < 1e-9);
        assert!((f[10] - width * (1.0 - width)).abs() < 1e-9);
        assert!((f[11] - (1.0 - (grasp - width).powi(2))).abs() < 1e-9);
        assert!(f[12] == 0.0 || f[12] == 1.0);
    }
}

#[test]
fn heuristic_check_runs_small() {
    let out = mixrank()
        .args(["generate", "lunar_lander", "--check", "--episodes", "40"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    assert_eq!(v["episodes"], 40);
    assert!(v["heuristic_mean_return"].as_f64().unwrap() > 150.0);
    assert!(v["heuristic_success_rate"].as_f64().unwrap() > 0.6);
}

#[test]
fn export_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["lunar_lander", "fetch", "synthetic"] {
        let out = dir.path().join(format!("{name}.json"));
        mixrank()
            .args(["datasets", "export", name, "--out"])
            .arg(&out)
            .assert()
            .success();
        let original = dataset::load(name).unwrap();
        let back = dataset::load(&out.to_string_lossy()).unwrap();
        assert_eq!(back.trajectories, original.trajectories, "{name}");
        assert_eq!(back.feature_names, original.feature_names);
        assert_eq!(back.instructions, original.instructions);
    }
    let lunar = dataset::load(&dir.path().join("lunar_lander.json").to_string_lossy()).unwrap();
    for key in ["policy", "seed", "landed_on_pad"] {
        assert!(
            lunar.trajectories[0].metadata.contains_key(key),
            "{key} kept"
        );
    }
}

#[test]
fn show_prints_statistics() {
    mixrank()
        .args(["datasets", "show", "lunar_lander"])
        .assert()
        .success()
        .stdout(predicate::str::contains("distance_to_goal"))
        .stdout(predicate::str::contains("Land softly on the landing pad"))
        .stdout(predicate::str::contains("median"));
}

/// `datasets list` prints what plain `datasets` does: every bundled set.
#[test]
fn list_names_every_bundled_set() {
    let plain = mixrank().arg("datasets").assert().success();
    let list = mixrank().args(["datasets", "list"]).assert().success();
    let (plain, list) = (&plain.get_output().stdout, &list.get_output().stdout);
    assert_eq!(plain, list);
    let text = String::from_utf8_lossy(list);
    for name in dataset::bundled_names() {
        assert!(text.contains(&name), "{name}: {text}");
    }
}

/// Copies a bundled set into a temp folder so a test can break it.
fn copy_set(name: &str, dir: &Path) -> std::path::PathBuf {
    let src = dataset::bundled_dir().join(name);
    let dst = dir.join(name);
    std::fs::create_dir_all(&dst).unwrap();
    for e in std::fs::read_dir(src).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), dst.join(e.file_name())).unwrap();
    }
    dst
}

#[test]
fn broken_sets_get_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    // Motion file missing.
    let set = copy_set("fetch", dir.path());
    std::fs::remove_file(set.join("motion.json.gz")).unwrap();
    let err = dataset::load(&set.to_string_lossy())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("manifest.json") && err.contains("motion file motion.json.gz is missing"),
        "{err}"
    );

    // Motion that lacks an id.
    let set = copy_set("fetch", dir.path().join("b").as_path());
    let gen = dataset::bundle::generate("fetch", 0).unwrap();
    let mut motion = gen.motion.unwrap();
    if let dataset::MotionSet::Fetch { trajectories } = &mut motion {
        trajectories.remove("top_s0_g0_p00");
    }
    std::fs::write(set.join("motion.json.gz"), motion.to_gzip().unwrap()).unwrap();
    let loaded = dataset::load(&set.to_string_lossy()).unwrap();
    let err = loaded.motion().unwrap_err().to_string();
    assert!(
        err.contains("motion.json.gz") && err.contains("no motion for trajectory `top_s0_g0_p00`"),
        "{err}"
    );
    // `datasets show` says so at once, rather than the first replay.
    let shown = dataset::summary::summary(&loaded);
    assert!(
        shown.contains("motion: cannot be replayed: ")
            && shown.contains("no motion for trajectory `top_s0_g0_p00`"),
        "{shown}"
    );
    let intact = dataset::summary::summary(&dataset::load("fetch").unwrap());
    assert!(!intact.contains("cannot be replayed"), "{intact}");

    // A motion whose series disagree in length.
    if let dataset::MotionSet::Fetch { trajectories } = &mut motion {
        let m = trajectories.values_mut().next().unwrap();
        m.torso.pop();
        let err = Motion::Fetch(m).check().unwrap_err();
        assert!(err.contains("torso"), "{err}");
    }

    // A manifest from the future.
    let set = copy_set("synthetic", dir.path());
    let text = std::fs::read_to_string(set.join("manifest.json")).unwrap();
    std::fs::write(
        set.join("manifest.json"),
        text.replace("\"format_version\": 1", "\"format_version\": 99"),
    )
    .unwrap();
    let err = dataset::load(&set.to_string_lossy())
        .unwrap_err()
        .to_string();
    assert!(err.contains("format_version 99 is newer"), "{err}");

    // A set without a name: sessions could not say which set they belong to.
    std::fs::write(
        set.join("manifest.json"),
        text.replace("\"name\": \"synthetic\"", "\"name\": \"\""),
    )
    .unwrap();
    let err = dataset::load(&set.to_string_lossy())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("manifest.json") && err.contains("`name` is empty"),
        "{err}"
    );

    // Fewer than two items.
    let one = dir.path().join("one.csv");
    std::fs::write(&one, "id,a\nx,1\n").unwrap();
    let err = dataset::load(&one.to_string_lossy())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("one.csv") && err.contains("at least 2"),
        "{err}"
    );
}

#[test]
fn simulate_runs_on_bundled_sets() {
    for name in ["lunar_lander", "fetch"] {
        mixrank()
            .args([
                "simulate",
                "--dataset",
                name,
                "--runs",
                "2",
                "--queries",
                "2",
            ])
            .args(["--methods", "ig,random", "--eval-queries", "2"])
            .assert()
            .success()
            .stdout(predicate::str::contains(format!("dataset {name}")));
    }
}

#[test]
fn bad_text_gets_a_line_and_blank_names_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let bad = |name: &str, bytes: &[u8], want: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        let err = dataset::load_file(&p).unwrap_err().to_string();
        assert!(err.contains(name) && err.contains(want), "{err}");
    };
    bad(
        "latin1.csv",
        b"id,a\nx,1\ny\xe9,2\n",
        "line 3, column 2: not UTF-8 text (byte 0xe9)",
    );
    bad("blank.csv", b"id,a\n   ,1\ny,2\n", "line 2: empty id");
    bad(
        "noname.json",
        br#"{"feature_names":["a"," "],"trajectories":[{"id":"x","features":[1,2]},{"id":"y","features":[3,4]}]}"#,
        "feature 1: empty name",
    );
}

/// Files as other tools write them: a byte-order mark (Windows editors, Excel) is read past in
/// every format, and what Python's json and pandas write by default gets an error in their terms.
#[test]
fn files_as_other_tools_write_them() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    };
    let json = br#"{"feature_names":["a","b"],"trajectories":[{"id":"x","features":[1,2]},{"id":"y","features":[3,5]}]}"#;
    let bom = [b"\xef\xbb\xbf".as_slice(), json].concat();
    let set = dataset::load_file(&write("bom.json", &bom)).unwrap();
    assert_eq!(set.feature_names, ["a", "b"]);
    let set = dataset::load_file(&write("bom.csv", b"\xef\xbb\xbfid,a\r\nx,1\r\ny,2\r\n")).unwrap();
    assert_eq!(set.feature_names, ["a"]);
    // A set folder whose manifest has one.
    let folder = dir.path().join("folder");
    std::fs::create_dir(&folder).unwrap();
    std::fs::write(folder.join("table.json"), json).unwrap();
    std::fs::write(
        folder.join("manifest.json"),
        b"\xef\xbb\xbf{\"format_version\": 1, \"name\": \"f\", \"feature_names\": [\"a\", \"b\"], \
          \"features\": \"table.json\"}",
    )
    .unwrap();
    assert_eq!(dataset::load(&folder.to_string_lossy()).unwrap().len(), 2);

    let bad = |name: &str, bytes: &[u8], want: &str| {
        let err = dataset::load_file(&write(name, bytes))
            .unwrap_err()
            .to_string();
        assert!(err.contains(name) && err.contains(want), "{err}");
    };
    bad(
        "nan.json",
        br#"{"feature_names":["a","b"],"trajectories":[{"id":"x","features":[1,2]},{"id":"y","features":[NaN,5]}]}"#,
        "(trajectory `y`) is NaN or Infinity, which JSON does not allow",
    );
    bad("empty.csv", b"", "the file is empty");
    bad(
        "semicolons.csv",
        b"id;a;b\nx;1,5;2\ny;3;4\n",
        "the header is one column, `id;a;b`: mixrank reads comma-separated values",
    );
    bad(
        "pandas_index.csv",
        b",id,a\n0,x,1\n1,y,2\n",
        "pandas writes its index there unless told `to_csv(..., index=False)`",
    );
    bad(
        "pandas_nan.csv",
        b"id,a\nx,1\ny,\n",
        "line 3 (id `y`), column `a`: is empty (a missing value?",
    );
    bad(
        "null.json",
        br#"{"feature_names":["a","b"],"trajectories":[{"id":"x","features":[1,2]},{"id":"y","features":[null,5]}]}"#,
        "(trajectory `y`) is null (Python's json writes None as null)",
    );
    bad(
        "array.json",
        br#"[{"id":"x","features":[1,2]}]"#,
        "the file holds a JSON array, not an object: a JSON set is an object",
    );
    bad(
        "blank.json",
        b"  \n",
        "the file is empty: a JSON set is an object",
    );
    bad(
        "number.json",
        b"42\n",
        "the file holds a number, not an object",
    );
    bad(
        "table.txt",
        b"id,a\nx,1\n",
        "reads like CSV, and a file is read as CSV only when it ends in .csv",
    );
    bad(
        "trailing_comma.csv",
        b"id,speed,\na,1,\nb,2,\n",
        "line 1: header column 3 has no name (a trailing comma?)",
    );
    bad(
        "other.csv",
        b"name,a\nx,1\ny,2\n",
        "the header starts with `name`, not `id`",
    );
    // A single-file set has no motion to recompute features from: said so, not "no spec".
    let csv = write("table.csv", b"id,a\nx,1\ny,2\n");
    mixrank()
        .args(["features", "--dataset"])
        .arg(&csv)
        .assert()
        .failure()
        .stderr(predicate::str::contains(
            "a single-file set holds only its feature table",
        ));
}

/// One line of what each trajectory did: from the motion for LunarLander, from the generator's
/// record for Fetch, nothing for a set with neither.
#[test]
fn trajectories_are_described_in_a_few_words() {
    use mixrank::dataset::describe::describe;
    let fetch = dataset::load("fetch").unwrap();
    let words = describe(&fetch).unwrap();
    let at = fetch.index_of("top_s0_g0_p00").unwrap();
    assert_eq!(
        words[at].as_deref(),
        Some("placed, top shelf, slow, end grasp")
    );
    assert!(words.iter().all(Option::is_some));
    let lunar = dataset::load("lunar_lander").unwrap();
    let words = describe(&lunar).unwrap();
    let on_pad = lunar
        .trajectories
        .iter()
        .zip(&words)
        .filter(|(t, w)| {
            t.metadata["landed_on_pad"] == true
                && w.as_deref()
                    .is_some_and(|w| w.starts_with("lands on pad, "))
        })
        .count();
    let landed = lunar
        .trajectories
        .iter()
        .filter(|t| t.metadata["landed_on_pad"] == true)
        .count();
    assert_eq!(on_pad, landed);
    assert!(
        words.iter().flatten().all(|w| w.chars().count() <= 22),
        "short enough for a row"
    );
    let synthetic = dataset::load("synthetic").unwrap();
    assert!(describe(&synthetic).unwrap().iter().all(Option::is_none));
}

/// `datasets` lists the name to type (the folder's), and says so when a copied folder's manifest
/// still carries another name (both copies listed as `reach` before).
#[test]
fn the_listing_names_sets_as_they_are_typed() {
    let dir = tempfile::tempdir().unwrap();
    let copy = copy_set("reach", dir.path());
    std::fs::rename(&copy, dir.path().join("reach2")).unwrap();
    copy_set("reach", dir.path());
    let listed = mixrank()
        .env("MIXRANK_TRAJECTORIES", dir.path())
        .arg("datasets")
        .assert()
        .success();
    let out = String::from_utf8_lossy(&listed.get_output().stdout).into_owned();
    let line = |name: &str| {
        out.lines()
            .find(|l| l.starts_with(&format!("{name} ")))
            .unwrap_or("")
    };
    assert!(
        line("reach2").contains("(its manifest names it `reach`)"),
        "{out}"
    );
    assert!(!line("reach").contains("manifest"), "{out}");
    mixrank()
        .env("MIXRANK_TRAJECTORIES", dir.path())
        .args(["datasets", "show", "reach2"])
        .assert()
        .success();
    // The shipped sets stay available by name beside the folder's own, so the experiments
    // and sessions that name them still run.
    assert!(line("lunar_lander").contains("1000"), "{out}");
    mixrank()
        .env("MIXRANK_TRAJECTORIES", dir.path())
        .args(["datasets", "show", "fetch"])
        .assert()
        .success();
    // A folder in the variable that is not there is named (a typo was passed over unseen).
    let missing = dir.path().join("no-such-folder");
    let paths = std::env::join_paths([missing.as_path(), dir.path()]).unwrap();
    mixrank()
        .env("MIXRANK_TRAJECTORIES", &paths)
        .arg("datasets")
        .assert()
        .success()
        .stderr(predicate::str::contains(format!(
            "note: {} (from MIXRANK_TRAJECTORIES) is not a folder",
            missing.display()
        )));
    // A set that cannot be read is flagged in its row; the others are still listed.
    let broken = dir.path().join("broken");
    std::fs::create_dir_all(&broken).unwrap();
    std::fs::write(broken.join("manifest.json"), "{ not json").unwrap();
    let listed = mixrank()
        .env("MIXRANK_TRAJECTORIES", dir.path())
        .arg("datasets")
        .assert()
        .failure()
        .stderr(predicate::str::contains(
            "1 of the sets listed cannot be read",
        ));
    let out = String::from_utf8_lossy(&listed.get_output().stdout).into_owned();
    assert!(
        out.contains("reach2") && out.contains("lunar_lander"),
        "{out}"
    );
    assert!(
        out.lines()
            .any(|l| l.starts_with("broken ") && l.contains("cannot be read:")),
        "{out}"
    );
    // An unknown name says where it was looked for.
    mixrank()
        .env("MIXRANK_TRAJECTORIES", dir.path())
        .args(["datasets", "show", "no_such_set"])
        .assert()
        .failure()
        .stderr(predicate::str::contains(
            dir.path().to_string_lossy().as_ref(),
        ));
}

/// A folder here named like a bundled set is never silently replaced by the bundled one: the
/// bare name is refused, naming both, `./name` loads the folder, and `features` (which rewrites
/// a set's table) refuses the bare name too instead of writing the bundled set's rows into it.
#[test]
fn a_local_set_named_like_a_bundled_one_is_not_shadowed() {
    let dir = tempfile::tempdir().unwrap();
    let own = copy_set("reach", dir.path());
    let table = own.join("trajectories.json");
    let before = std::fs::read(&table).unwrap();

    mixrank()
        .current_dir(dir.path())
        .args(["datasets", "show", "reach"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("here and the bundled set"))
        .stderr(predicate::str::contains("write ./reach"));
    mixrank()
        .current_dir(dir.path())
        .args(["datasets", "show", "./reach"])
        .assert()
        .success()
        .stdout(predicate::str::contains("source: ./reach"));
    mixrank()
        .current_dir(dir.path())
        .args(["features", "--dataset", "reach"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("here and the bundled set"));
    assert_eq!(
        std::fs::read(&table).unwrap(),
        before,
        "the table was rewritten"
    );
}
