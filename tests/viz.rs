//! Rerun recordings: content read back from the SDK's in-memory sink, files for `.ci/run` to
//! check with the real `rerun rrd verify`, the cache, bad input and the viewer launcher.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use mixrank::dataset::{self, Dataset};
use mixrank::viz::{self, OpenOutcome, Recorder};

fn recorder(name: &str, cache: &Path) -> Recorder {
    let set = Arc::new(dataset::load(name).unwrap());
    Recorder::new(set, Some(cache.to_path_buf())).unwrap()
}

/// The trajectory with the most frames (the slowest to record).
fn longest(rec: &Recorder) -> String {
    let set = rec.dataset();
    let motion = set.motion().unwrap().unwrap();
    set.trajectories
        .iter()
        .max_by(|a, b| {
            let d = |id: &str| motion.get(id).map_or(0.0, |m| m.duration());
            d(&a.id).total_cmp(&d(&b.id))
        })
        .map(|t| t.id.clone())
        .unwrap()
}

fn duration(set: &Dataset, id: &str) -> f64 {
    set.motion().unwrap().unwrap().get(id).unwrap().duration()
}

fn assert_paths(summary: &viz::RecordingSummary, paths: &[&str]) {
    for p in paths {
        assert!(
            summary.entity_paths.contains(*p),
            "missing entity path {p}; have {:?}",
            summary.entity_paths
        );
    }
}

fn assert_span(summary: &viz::RecordingSummary, seconds: f64) {
    let (lo, hi) = summary.time_span_secs().expect("a time timeline");
    assert!(lo.abs() < 1e-9, "starts at {lo}");
    assert!(
        (hi - seconds).abs() < 1e-6,
        "ends at {hi}, expected {seconds}"
    );
}

#[test]
fn lunar_lander_recording_has_scene_lander_path_and_series() {
    let cache = tempfile::tempdir().unwrap();
    let rec = recorder("lunar_lander", cache.path());
    let id = longest(&rec);
    let summary = rec.summarize_trajectory(&id).unwrap();
    assert_paths(
        &summary,
        &[
            "trajectory/scene/terrain",
            "trajectory/scene/helipad",
            "trajectory/lander/body",
            "trajectory/lander/legs",
            "trajectory/lander/flame",
            "trajectory/path",
            "trajectory/series/altitude",
            "trajectory/series/speed",
            "trajectory/series/angle",
            "trajectory/features",
        ],
    );
    assert!(summary.static_paths.contains("trajectory/scene/terrain"));
    assert!(summary.static_paths.contains("trajectory/features"));
    assert!(summary.has_blueprint);
    assert_eq!(summary.note, None);
    assert_span(&summary, duration(rec.dataset(), &id));
}

#[test]
fn fetch_recording_has_scene_arm_banana_and_path() {
    let cache = tempfile::tempdir().unwrap();
    let rec = recorder("fetch", cache.path());
    let id = rec.dataset().trajectories[0].id.clone();
    let summary = rec.summarize_trajectory(&id).unwrap();
    assert_paths(
        &summary,
        &[
            "trajectory",
            "trajectory/scene/table_top",
            "trajectory/scene/shelf_board_top",
            "trajectory/arm/links",
            "trajectory/arm/fingers",
            "trajectory/gripper_path",
            "trajectory/banana",
            "trajectory/series/gripper_height",
            "trajectory/features",
        ],
    );
    assert!(!summary.static_paths.contains("trajectory/banana"));
    // Names float above their objects, apart from the boxes, so none covers the banana.
    for label in ["meal_container", "toy_truck"] {
        let path = format!("trajectory/scene/{label}/label");
        assert!(summary.static_paths.contains(&path), "{path}");
    }
    assert_span(&summary, duration(rec.dataset(), &id));
}

#[test]
fn fetch_with_a_falling_fruit_moves_that_fruit() {
    let cache = tempfile::tempdir().unwrap();
    let rec = recorder("fetch", cache.path());
    let motion = rec.dataset().motion().unwrap().unwrap();
    let Some((id, fruit)) =
        rec.dataset()
            .trajectories
            .iter()
            .find_map(|t| match motion.get(&t.id) {
                Some(dataset::Motion::Fetch(m)) => m
                    .falling_object
                    .as_ref()
                    .map(|f| (t.id.clone(), f.name.clone())),
                _ => None,
            })
    else {
        panic!("the bundled Fetch set has a trajectory that knocks a fruit off");
    };
    let summary = rec.summarize_trajectory(&id).unwrap();
    let path = format!("trajectory/scene/{fruit}");
    assert!(summary.entity_paths.contains(&path));
    assert!(!summary.static_paths.contains(&path), "{path} must move");
}

#[test]
fn synthetic_item_is_a_point_among_the_set_with_a_note() {
    let cache = tempfile::tempdir().unwrap();
    let rec = recorder("synthetic", cache.path());
    assert!(!rec.has_motion());
    let summary = rec.summarize_trajectory("g1_0005").unwrap();
    assert_paths(
        &summary,
        &["set/points", "trajectory/item", "trajectory/features"],
    );
    assert!(summary
        .note
        .as_deref()
        .is_some_and(|n| n.contains("no motion")));
    let recording = rec.record_trajectory("g1_0005").unwrap();
    assert!(recording
        .note
        .as_deref()
        .is_some_and(|n| n.contains("point")));
}

#[test]
fn user_csv_set_with_two_features_falls_back_to_points() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("mine.csv");
    std::fs::write(&csv, "id,speed,comfort\na,1.0,2.0\nb,0.5,-1.0\nc,2.0,0.0\n").unwrap();
    let rec = recorder(csv.to_str().unwrap(), &dir.path().join("cache"));
    let summary = rec
        .summarize_query(&["c".to_string(), "a".to_string()])
        .unwrap();
    assert_paths(&summary, &["set/points", "query/1/item", "query/2/item"]);
    assert!(summary.time_span_secs().is_none());
    let recording = rec.record_trajectory("b").unwrap();
    assert!(recording.path.is_file() && recording.note.is_some());
}

/// The viewer keeps one layout per application id: recordings of one set and kind share it (and
/// the same entity paths, so a later recording's layout never empties an earlier one's views),
/// others do not; each recording is listed under a name that says what it shows.
#[test]
fn recordings_are_named_and_filed_by_set_and_kind() {
    let cache = tempfile::tempdir().unwrap();
    let rec = recorder("lunar_lander", cache.path());
    let query = |ids: &[&str]| -> Vec<String> { ids.iter().map(|s| s.to_string()).collect() };
    let a = rec
        .summarize_query(&query(&["p3_r010", "p0_r000"]))
        .unwrap();
    let b = rec
        .summarize_query(&query(&["p7_r099", "p1_r001"]))
        .unwrap();
    let one = rec.summarize_trajectory("p3_r010").unwrap();
    assert_eq!(a.application_id, "mixrank_lunar_lander_query_of_2");
    assert_eq!(a.application_id, b.application_id);
    assert_eq!(a.entity_paths, b.entity_paths);
    assert_eq!(one.application_id, "mixrank_lunar_lander_trajectory");
    assert_eq!(
        a.recording_name.as_deref(),
        Some("lunar_lander query: p3_r010, p0_r000")
    );
    assert_eq!(one.recording_name.as_deref(), Some("lunar_lander: p3_r010"));
    let fetch = recorder("fetch", cache.path());
    let id = fetch.dataset().trajectories[0].id.clone();
    let f = fetch.summarize_trajectory(&id).unwrap();
    assert_eq!(f.application_id, "mixrank_fetch_trajectory");
}

/// An id the set does not have is named with what the set does have.
#[test]
fn an_unknown_id_is_named_with_the_ids_the_set_has() {
    let cache = tempfile::tempdir().unwrap();
    let rec = recorder("lunar_lander", cache.path());
    let t = &rec.dataset().trajectories;
    let err = rec.summarize_trajectory("nope").unwrap_err().to_string();
    let want = format!(
        "has no trajectory `nope` (it has {} trajectories: `{}`, `{}`, `{}`, …)",
        t.len(),
        t[0].id,
        t[1].id,
        t[2].id
    );
    assert!(err.contains(&want), "{err}");
}

/// Every view of a query frames the same fixed box (set in the layout), names its trajectory
/// where it hides nothing, and marks how the episode ended; the query's features are one table.
#[test]
fn query_views_share_bounds_and_mark_endings() {
    let cache = tempfile::tempdir().unwrap();
    let rec = recorder("lunar_lander", cache.path());
    let ids: Vec<String> = ["p3_r010", "p0_r000"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let summary = rec.summarize_query(&ids).unwrap();
    for i in 1..=2 {
        for part in ["scene/name", "ended/ring", "ended/note"] {
            assert_paths(&summary, &[&format!("query/{i}/{part}")]);
        }
    }
    assert_paths(&summary, &["query/compared"]);
    let bounds: Vec<&String> = summary
        .blueprint_paths
        .iter()
        .filter(|p| p.ends_with("/VisualBounds2D"))
        .collect();
    assert_eq!(bounds.len(), 2, "{:?}", summary.blueprint_paths);
    // The side panels are set (collapsed), so the views get the window.
    for panel in ["blueprint_panel", "selection_panel", "time_panel"] {
        assert!(
            summary.blueprint_paths.contains(panel),
            "{panel}: {:?}",
            summary.blueprint_paths
        );
    }
    let legends = summary
        .blueprint_paths
        .iter()
        .filter(|p| p.ends_with("/PlotLegend"))
        .count();
    assert_eq!(legends, viz::lunar::SERIES.len());
    let fetch = recorder("fetch", cache.path());
    let id = fetch.dataset().trajectories[0].id.clone();
    let f = fetch.summarize_trajectory(&id).unwrap();
    assert_eq!(
        f.blueprint_paths
            .iter()
            .filter(|p| p.ends_with("/EyeControls3D"))
            .count(),
        1
    );
}

/// A query's vector series of up to three dimensions gets one plot per dimension (six
/// trajectories' vx, vy and vz in one plot were eighteen curves); one trajectory keeps one plot
/// per series, its dimensions named in the legend.
#[test]
fn a_query_plots_each_dimension_of_a_short_vector_series_apart() {
    let cache = tempfile::tempdir().unwrap();
    let rec = recorder("reach", cache.path());
    let ids: Vec<String> = rec
        .dataset()
        .trajectories
        .iter()
        .take(3)
        .map(|t| t.id.clone())
        .collect();
    let plots = |summary: &viz::RecordingSummary| {
        summary
            .blueprint_paths
            .iter()
            .filter(|p| p.ends_with("/PlotLegend"))
            .count()
    };
    // reach has `velocity` (vx, vy, vz) and `gripper_closed`.
    assert_eq!(plots(&rec.summarize_trajectory(&ids[0]).unwrap()), 2);
    assert_eq!(plots(&rec.summarize_query(&ids).unwrap()), 4);
}

#[test]
fn query_of_three_shares_one_timeline_in_the_given_order() {
    let cache = tempfile::tempdir().unwrap();
    let rec = recorder("lunar_lander", cache.path());
    let ids: Vec<String> = ["p3_r010", "p0_r000", "p7_r099"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let summary = rec.summarize_query(&ids).unwrap();
    for i in 1..=3 {
        assert_paths(
            &summary,
            &[
                &format!("query/{i}/lander/body"),
                &format!("query/{i}/scene/terrain"),
                &format!("query/{i}/series/altitude"),
                &format!("query/{i}/features"),
            ],
        );
    }
    assert!(!summary
        .entity_paths
        .iter()
        .any(|p| p.starts_with("trajectory")));
    assert_eq!(summary.timelines.len(), 1, "{:?}", summary.timelines);
    let longest = ids
        .iter()
        .map(|id| duration(rec.dataset(), id))
        .fold(0.0, f64::max);
    assert_span(&summary, longest);
}

/// Writes a single-trajectory and a query recording of every bundled set into
/// `target/recordings/` for `.ci/run` (`rerun rrd verify`), timing each.
#[test]
fn writes_recordings_of_every_bundled_set_for_ci() {
    let out = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target")
        .join("recordings");
    std::fs::create_dir_all(&out).unwrap();
    let cache = tempfile::tempdir().unwrap();
    let names = dataset::bundled_names();
    assert!(names.len() >= 3, "bundled sets: {names:?}");
    for name in names {
        let started = Instant::now();
        let rec = recorder(&name, cache.path());
        let load_ms = started.elapsed().as_secs_f64() * 1e3;
        let ids: Vec<String> = rec
            .dataset()
            .trajectories
            .iter()
            .step_by((rec.dataset().len() / 4).max(1))
            .take(4)
            .map(|t| t.id.clone())
            .collect();
        let single = if rec.has_motion() {
            longest(&rec)
        } else {
            ids[0].clone()
        };
        let t = Instant::now();
        let one = rec.record_trajectory(&single).unwrap();
        let one_ms = t.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        let query = rec.record_query(&ids).unwrap();
        let query_ms = t.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        let again = rec.record_query(&ids).unwrap();
        let cached_ms = t.elapsed().as_secs_f64() * 1e3;
        assert_eq!(again, query);
        for (from, to) in [(&one.path, "single"), (&query.path, "query")] {
            let dest: PathBuf = out.join(format!("{name}-{to}.rrd"));
            std::fs::copy(from, &dest).unwrap();
            assert!(std::fs::metadata(&dest).unwrap().len() > 1000);
        }
        println!(
            "{name}: load {load_ms:.0} ms; trajectory {single} {one_ms:.0} ms ({} KiB); \
             query of {} {query_ms:.0} ms ({} KiB); cached {cached_ms:.1} ms",
            std::fs::metadata(&one.path).unwrap().len() / 1024,
            ids.len(),
            std::fs::metadata(&query.path).unwrap().len() / 1024,
        );
    }
}

#[test]
fn cache_is_reused_and_a_changed_set_gets_a_new_file() {
    let cache = tempfile::tempdir().unwrap();
    let set = dataset::load("synthetic").unwrap();
    let rec = Recorder::new(Arc::new(set.clone()), Some(cache.path().to_path_buf())).unwrap();
    let a = rec.record_trajectory("g0_0001").unwrap();
    let modified = std::fs::metadata(&a.path).unwrap().modified().unwrap();
    let b = rec.record_trajectory("g0_0001").unwrap();
    assert_eq!(a.path, b.path);
    assert_eq!(
        std::fs::metadata(&b.path).unwrap().modified().unwrap(),
        modified
    );
    let mut changed = set;
    changed.trajectories[1].features[0] += 1.0;
    let rec2 = Recorder::new(Arc::new(changed), Some(cache.path().to_path_buf())).unwrap();
    let c = rec2.record_trajectory("g0_0001").unwrap();
    assert_ne!(a.path, c.path);
    // No temporary files are left behind.
    let leftovers: Vec<_> = std::fs::read_dir(cache.path())
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn unknown_id_and_bad_queries_are_named_errors() {
    let cache = tempfile::tempdir().unwrap();
    let rec = recorder("fetch", cache.path());
    let err = rec.record_trajectory("no_such_id").unwrap_err().to_string();
    assert!(err.contains("no_such_id") && err.contains("fetch"), "{err}");
    let id = rec.dataset().trajectories[0].id.clone();
    let err = rec
        .record_query(&[id.clone(), "nope".into()])
        .unwrap_err()
        .to_string();
    assert!(err.contains("nope"), "{err}");
    let err = rec.record_query(&[id.clone(), id]).unwrap_err().to_string();
    assert!(err.contains("twice"), "{err}");
    assert!(rec.record_query(&[]).is_err());
}

#[test]
fn unwritable_cache_folder_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    // A regular file where a folder should be: unwritable even for root.
    let blocker = dir.path().join("not-a-folder");
    std::fs::write(&blocker, b"x").unwrap();
    let set = Arc::new(dataset::load("synthetic").unwrap());
    let rec = Recorder::new(set, Some(blocker.join("recordings"))).unwrap();
    let err = rec.record_trajectory("g0_0000").unwrap_err().to_string();
    assert!(
        err.contains("not-a-folder") && err.contains("cache"),
        "{err}"
    );
}

#[cfg(unix)]
fn script(dir: &Path, name: &str, body: &str) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let p = dir.join(name);
    std::fs::write(&p, format!("#!/bin/sh\n{body}\n")).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    p
}

#[cfg(unix)]
#[test]
fn viewer_that_exits_at_once_is_reported_without_blocking() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("x.rrd");
    std::fs::write(&file, b"").unwrap();
    // A viewer without a display takes a moment to fail (0.17 s here when idle, more under
    // load): still "at once", not "opened".
    let bad = script(
        dir.path(),
        "rerun",
        "sleep 0.4; echo 'no display found' >&2; exit 1",
    );
    let outcome = viz::open_in_viewer_with(&bad, &file);
    let OpenOutcome::NoViewer { message } = outcome else {
        panic!("expected NoViewer, got {outcome:?}");
    };
    assert!(
        message.contains("no display here, so no viewer"),
        "{message}"
    );
    assert!(message.contains("x.rrd"), "{message}");
}

/// `rerun FILE` with a viewer already running streams the file to it and exits with 0 at once:
/// that is success, not a broken install.
#[cfg(unix)]
#[test]
fn viewer_that_hands_the_file_to_a_running_one_is_success() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("x.rrd");
    std::fs::write(&file, b"").unwrap();
    let forwarding = script(
        dir.path(),
        "rerun",
        "echo 'INFO Another viewer is already running, streaming data to it.' >&2; exit 0",
    );
    let outcome = viz::open_in_viewer_with(&forwarding, &file);
    assert_eq!(outcome, OpenOutcome::SentToRunningViewer);
}

#[cfg(unix)]
#[test]
fn running_viewer_is_spawned_in_the_background() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("x.rrd");
    std::fs::write(&file, b"").unwrap();
    let slow = script(dir.path(), "rerun", "sleep 5");
    let outcome = viz::open_in_viewer_with(&slow, &file);
    let OpenOutcome::Spawned { pid } = outcome else {
        panic!("expected Spawned, got {outcome:?}");
    };
    // It returned while the viewer still runs: it did not wait for it (the time it takes is
    // measured by `cargo bench --bench viewer`).
    let alive = std::process::Command::new("kill")
        .args(["-0", &pid.to_string()])
        .status()
        .unwrap();
    assert!(
        alive.success(),
        "the viewer process {pid} is no longer running"
    );
    // Stop the process this test started, by its id.
    let _ = std::process::Command::new("kill")
        .arg(pid.to_string())
        .status();
}

#[test]
fn missing_viewer_names_the_file_and_the_install_command() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("x.rrd");
    let outcome = viz::open_in_viewer_with(&dir.path().join("no-such-rerun"), &file);
    let OpenOutcome::NoViewer { message } = outcome else {
        panic!("expected NoViewer");
    };
    assert!(
        message.contains("x.rrd") && message.contains(viz::VIEWER_INSTALL),
        "{message}"
    );
}

#[test]
fn record_command_writes_and_reports() {
    let cache = tempfile::tempdir().unwrap();
    let out = cache.path().join("copy.rrd");
    let assert = assert_cmd::Command::cargo_bin("mixrank")
        .unwrap()
        .env("MIXRANK_CACHE_DIR", cache.path())
        .args([
            "record",
            "--dataset",
            "synthetic",
            "--id",
            "g0_0003",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    assert!(stderr.contains("no motion"), "{stderr}");
    assert!(out.is_file());
    assert_cmd::Command::cargo_bin("mixrank")
        .unwrap()
        .env("MIXRANK_CACHE_DIR", cache.path())
        .args(["record", "--dataset", "synthetic", "--id", "nope"])
        .assert()
        .failure()
        .stderr(predicates::str::contains("no trajectory `nope`"));
    assert_cmd::Command::cargo_bin("mixrank")
        .unwrap()
        .args(["record", "--dataset", "synthetic"])
        .assert()
        .failure();
    // An empty id in a query (`a,,b`) is a typo, refused rather than dropped.
    assert_cmd::Command::cargo_bin("mixrank")
        .unwrap()
        .env("MIXRANK_CACHE_DIR", cache.path())
        .args([
            "record",
            "--dataset",
            "synthetic",
            "--query",
            "g0_0003,,g0_0004",
        ])
        .assert()
        .failure()
        .stderr(predicates::str::contains("an id is empty"));
    // The viewer opens recordings by their ending: another is refused before any work.
    let txt = cache.path().join("copy.txt");
    assert_cmd::Command::cargo_bin("mixrank")
        .unwrap()
        .env("MIXRANK_CACHE_DIR", cache.path())
        .args([
            "record",
            "--dataset",
            "synthetic",
            "--id",
            "g0_0003",
            "--out",
        ])
        .arg(&txt)
        .assert()
        .failure()
        .stderr(predicates::str::contains("name a file ending in .rrd"));
    assert!(!txt.exists());
}
