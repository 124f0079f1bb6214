//! Importing robot data: LeRobot (v3.0 and v2.1) and Minari (HDF5) datasets written here in the
//! layouts those libraries write (no download), the set folder they become, features from a
//! spec, the Rerun recording of imported motion, and bad input named with its file and episode.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::builder::{Float32Builder, ListBuilder, StringBuilder};
use arrow_array::{
    Array, ArrayRef, FixedSizeListArray, Float32Array, Float64Array, Int64Array, RecordBatch,
    StringArray,
};
use arrow_schema::{DataType, Field, Schema};
use assert_cmd::Command;
use hdf5_pure::MaxExtent::{Fixed, Unlimited};
use hdf5_pure::{AttrValue, FileBuilder};
use mixrank::dataset::{self, generic::Series, MotionSet};
use mixrank::viz::Recorder;
use serde_json::json;

fn mixrank() -> Command {
    Command::cargo_bin("mixrank").expect("the binary is built")
}

fn write_parquet(path: &Path, batch: &RecordBatch) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    let file = std::fs::File::create(path).unwrap();
    let props = parquet::file::properties::WriterProperties::builder()
        .set_compression(parquet::basic::Compression::SNAPPY)
        .build();
    let mut w = parquet::arrow::ArrowWriter::try_new(file, batch.schema(), Some(props)).unwrap();
    w.write(batch).unwrap();
    w.close().unwrap();
}

/// How a test dataset is spoiled.
#[derive(Default, Clone, Copy)]
struct Spoil {
    drop_action: bool,
    ragged_action: bool,
    null_action: bool,
    nan_reward: bool,
    wrong_length: bool,
}

const FPS: f64 = 10.0;
const STATE_NAMES: [&str; 3] = ["x", "y", "gripper"];

/// One episode's frames: timestamps, state (3), action (2), reward.
type Frames = (Vec<f32>, Vec<[f32; 3]>, Vec<Vec<f32>>, Vec<f32>);

/// The frames of episode `e` of `n` frames.
fn episode_frames(e: usize, n: usize) -> Frames {
    let t: Vec<f32> = (0..n).map(|k| (k as f64 / FPS) as f32).collect();
    let state = (0..n)
        .map(|k| {
            let s = k as f32 / n as f32;
            [e as f32 + s, (s * 3.0).sin(), s]
        })
        .collect();
    let action = (0..n).map(|k| vec![0.1 * k as f32, -(e as f32)]).collect();
    let reward = (0..n)
        .map(|k| if k + 1 == n { e as f32 } else { 0.0 })
        .collect();
    (t, state, action, reward)
}

/// A LeRobot data batch of `episodes` (index, length), `first_index` the global index of its
/// first row. State is a fixed-size list (as the recorder writes), action a variable list (as
/// converted datasets store it).
fn data_batch(episodes: &[(usize, usize)], first_index: i64, spoil: Spoil) -> RecordBatch {
    let (mut ts, mut fi, mut ei, mut idx, mut ti, mut state, mut rew) =
        (vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
    let mut action = ListBuilder::new(Float32Builder::new());
    let mut index = first_index;
    for &(e, n) in episodes {
        let (t, s, a, r) = episode_frames(e, n);
        for k in 0..n {
            ts.push(t[k]);
            fi.push(k as i64);
            ei.push(e as i64);
            idx.push(index);
            index += 1;
            ti.push((e % 2) as i64);
            state.extend(s[k]);
            let mut r = r[k];
            if spoil.nan_reward && e == 1 && k == 2 {
                r = f32::NAN;
            }
            rew.push(r);
            let mut a = a[k].clone();
            if spoil.ragged_action && e == 1 && k == 3 {
                a.push(9.0);
            }
            if spoil.null_action && e == 1 && k == 2 {
                action.append(false);
                continue;
            }
            for v in a {
                action.values().append_value(v);
            }
            action.append(true);
        }
    }
    let state_field = Arc::new(Field::new("item", DataType::Float32, true));
    let state = FixedSizeListArray::try_new(
        state_field.clone(),
        3,
        Arc::new(Float32Array::from(state)),
        None,
    )
    .unwrap();
    let mut fields = vec![
        Field::new("observation.state", state.data_type().clone(), true),
        Field::new("next.reward", DataType::Float32, true),
        Field::new("timestamp", DataType::Float32, true),
        Field::new("frame_index", DataType::Int64, true),
        Field::new("episode_index", DataType::Int64, true),
        Field::new("index", DataType::Int64, true),
        Field::new("task_index", DataType::Int64, true),
    ];
    let mut columns: Vec<ArrayRef> = vec![
        Arc::new(state),
        Arc::new(Float32Array::from(rew)),
        Arc::new(Float32Array::from(ts)),
        Arc::new(Int64Array::from(fi)),
        Arc::new(Int64Array::from(ei)),
        Arc::new(Int64Array::from(idx)),
        Arc::new(Int64Array::from(ti)),
    ];
    if !spoil.drop_action {
        let action = action.finish();
        fields.insert(1, Field::new("action", action.data_type().clone(), true));
        columns.insert(1, Arc::new(action));
    }
    RecordBatch::try_new(Arc::new(Schema::new(fields)), columns).unwrap()
}

fn info(version: &str, video: bool) -> serde_json::Value {
    let (data_path, video_path) = if version == "v3.0" {
        (
            "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet",
            "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4",
        )
    } else {
        (
            "data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet",
            "videos/chunk-{episode_chunk:03d}/{video_key}/episode_{episode_index:06d}.mp4",
        )
    };
    let mut features = json!({
        "observation.state": {"dtype": "float32", "shape": [3], "names": {"motors": STATE_NAMES}},
        "action": {"dtype": "float32", "shape": [2], "names": ["vx", "vy"]},
        "next.reward": {"dtype": "float32", "shape": [1], "names": null},
        "timestamp": {"dtype": "float32", "shape": [1], "names": null},
        "frame_index": {"dtype": "int64", "shape": [1], "names": null},
        "episode_index": {"dtype": "int64", "shape": [1], "names": null},
        "index": {"dtype": "int64", "shape": [1], "names": null},
        "task_index": {"dtype": "int64", "shape": [1], "names": null},
    });
    if video {
        features["observation.images.top"] = json!({
            "dtype": "video", "shape": [48, 64, 3], "names": ["height", "width", "channels"],
            "info": {"video.codec": "av1", "video.fps": 10}
        });
    }
    json!({
        "codebase_version": version,
        "robot_type": "so100",
        "fps": FPS,
        "total_episodes": 5,
        "chunks_size": 1000,
        "data_path": data_path,
        "video_path": if video { json!(video_path) } else { json!(null) },
        "features": features,
    })
}

const TASKS: [&str; 2] = ["pick the cube", "push the cube"];
/// Episode lengths (0..5).
const LENGTHS: [usize; 5] = [6, 8, 5, 7, 9];

/// A v3.0 dataset: episodes 0–2 in data file 0, 3–4 in file 1; one video file for all,
/// episodes at cumulative offsets (with the float noise real files carry).
fn lerobot_v3(dir: &Path, spoil: Spoil) {
    std::fs::create_dir_all(dir.join("meta")).unwrap();
    std::fs::write(
        dir.join("meta/info.json"),
        serde_json::to_vec_pretty(&info("v3.0", true)).unwrap(),
    )
    .unwrap();
    let eps: Vec<(usize, usize)> = LENGTHS.iter().copied().enumerate().collect();
    write_parquet(
        &dir.join("data/chunk-000/file-000.parquet"),
        &data_batch(&eps[..3], 0, spoil),
    );
    let first: i64 = LENGTHS[..3].iter().sum::<usize>() as i64;
    write_parquet(
        &dir.join("data/chunk-000/file-001.parquet"),
        &data_batch(&eps[3..], first, spoil),
    );
    let video = dir.join("videos/observation.images.top/chunk-000/file-000.mp4");
    std::fs::create_dir_all(video.parent().unwrap()).unwrap();
    std::fs::write(&video, b"\0\0\0\x1cftypisom not a real video").unwrap();
    // Tasks: pandas writes the index (the task) after the data column.
    let tasks = RecordBatch::try_from_iter([
        (
            "task_index",
            Arc::new(Int64Array::from(vec![0, 1])) as ArrayRef,
        ),
        (
            "task",
            Arc::new(StringArray::from(TASKS.to_vec())) as ArrayRef,
        ),
    ])
    .unwrap();
    write_parquet(&dir.join("meta/tasks.parquet"), &tasks);
    let mut task_lists = ListBuilder::new(StringBuilder::new());
    let (mut from, mut starts, mut ends) = (0i64, vec![], vec![]);
    let mut offset = 0.0f64;
    let (mut v_from, mut v_to) = (vec![], vec![]);
    for (e, &n) in LENGTHS.iter().enumerate() {
        task_lists.values().append_value(TASKS[e % 2]);
        task_lists.append(true);
        starts.push(from);
        from += n as i64;
        ends.push(from);
        v_from.push(offset);
        offset += n as f64 * 0.104; // durations that do not add up exactly
        v_to.push(offset);
    }
    let length = if spoil.wrong_length {
        vec![6, 9, 5, 7, 9]
    } else {
        LENGTHS.iter().map(|&n| n as i64).collect()
    };
    let meta = RecordBatch::try_from_iter([
        (
            "episode_index",
            Arc::new(Int64Array::from(vec![0, 1, 2, 3, 4])) as ArrayRef,
        ),
        ("tasks", Arc::new(task_lists.finish()) as ArrayRef),
        ("length", Arc::new(Int64Array::from(length)) as ArrayRef),
        (
            "data/chunk_index",
            Arc::new(Int64Array::from(vec![0; 5])) as ArrayRef,
        ),
        (
            "data/file_index",
            Arc::new(Int64Array::from(vec![0, 0, 0, 1, 1])) as ArrayRef,
        ),
        (
            "dataset_from_index",
            Arc::new(Int64Array::from(starts)) as ArrayRef,
        ),
        (
            "dataset_to_index",
            Arc::new(Int64Array::from(ends)) as ArrayRef,
        ),
        (
            "videos/observation.images.top/chunk_index",
            Arc::new(Int64Array::from(vec![0; 5])) as ArrayRef,
        ),
        (
            "videos/observation.images.top/file_index",
            Arc::new(Int64Array::from(vec![0; 5])) as ArrayRef,
        ),
        (
            "videos/observation.images.top/from_timestamp",
            Arc::new(Float64Array::from(v_from)) as ArrayRef,
        ),
        (
            "videos/observation.images.top/to_timestamp",
            Arc::new(Float64Array::from(v_to)) as ArrayRef,
        ),
    ])
    .unwrap();
    write_parquet(&dir.join("meta/episodes/chunk-000/file-000.parquet"), &meta);
}

/// A v2.1 dataset: one parquet per episode, `episodes.jsonl`, `tasks.jsonl`, no videos.
fn lerobot_v21(dir: &Path) {
    std::fs::create_dir_all(dir.join("meta")).unwrap();
    std::fs::write(
        dir.join("meta/info.json"),
        serde_json::to_vec_pretty(&info("v2.1", false)).unwrap(),
    )
    .unwrap();
    let mut episodes = String::new();
    let mut index = 0;
    for (e, &n) in LENGTHS.iter().enumerate() {
        write_parquet(
            &dir.join(format!("data/chunk-000/episode_{e:06}.parquet")),
            &data_batch(&[(e, n)], index, Spoil::default()),
        );
        index += n as i64;
        episodes.push_str(&format!(
            "{}\n",
            json!({"episode_index": e, "tasks": [TASKS[e % 2]], "length": n})
        ));
    }
    std::fs::write(dir.join("meta/episodes.jsonl"), episodes).unwrap();
    std::fs::write(
        dir.join("meta/tasks.jsonl"),
        format!(
            "{}\n{}\n",
            json!({"task_index": 0, "task": TASKS[0]}),
            json!({"task_index": 1, "task": TASKS[1]})
        ),
    )
    .unwrap();
}

fn import(format: &str, src: &Path, out: &Path, extra: &[&str]) -> assert_cmd::assert::Assert {
    mixrank()
        .args(["import", format])
        .arg(src)
        .arg("--out")
        .arg(out)
        .args(extra)
        .assert()
}

fn generic(set: &dataset::Dataset) -> MotionSet {
    let motion = set.motion().unwrap().expect("an imported set has motion");
    assert!(matches!(motion, MotionSet::Generic { .. }));
    motion
}

#[test]
fn lerobot_v3_becomes_a_set_with_named_series_tasks_and_videos() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("so100_pick");
    lerobot_v3(&src, Spoil::default());
    let out = dir.path().join("sets").join("pick");
    import("lerobot", &src, &out, &[]).success();

    let set = dataset::load(&out.to_string_lossy()).unwrap();
    assert_eq!(set.name, "pick");
    let ids: Vec<&str> = set.trajectories.iter().map(|t| t.id.as_str()).collect();
    assert_eq!(ids, ["0", "1", "2", "3", "4"]);
    // Duration; final value and mean absolute change of 3 state and 2 action dimensions; return.
    assert_eq!(set.dim(), 1 + 2 * 3 + 2 * 2 + 1, "{:?}", set.feature_names);
    for name in [
        "duration",
        "observation.state.gripper.final",
        "action.vy.change",
        "return",
    ] {
        assert!(set.feature_names.iter().any(|n| n == name), "{name}");
    }
    let col = |name: &str| set.feature_names.iter().position(|n| n == name).unwrap();
    for (e, t) in set.trajectories.iter().enumerate() {
        assert_eq!(t.features[col("return")], e as f64);
        let duration = (LENGTHS[e] - 1) as f64 / FPS;
        assert!((t.features[col("duration")] - duration).abs() < 1e-6);
        assert_eq!(t.features[col("action.vy.final")], -(e as f64));
        assert_eq!(t.metadata["task"], TASKS[e % 2]);
    }
    let texts: Vec<&str> = set.instructions.iter().map(|i| i.text.as_str()).collect();
    assert_eq!(texts, TASKS);

    let MotionSet::Generic {
        dimension_names,
        trajectories,
        ..
    } = generic(&set)
    else {
        unreachable!()
    };
    assert_eq!(dimension_names["observation.state"], STATE_NAMES);
    assert_eq!(dimension_names["action"], ["vx", "vy"]);
    let m = &trajectories["3"];
    assert_eq!(m.t.len(), LENGTHS[3]);
    assert!(matches!(&m.series["observation.state"], Series::Vector(v) if v[0].len() == 3));
    assert!(matches!(&m.series["next.reward"], Series::Scalar(_)));
    // The video of episode 3 starts where episodes 0–2 end in the shared file.
    let video = &m.videos[0];
    assert_eq!(video.name, "observation.images.top");
    let expected: f64 = LENGTHS[..3].iter().map(|&n| n as f64 * 0.104).sum();
    assert!((video.start_s - expected).abs() < 1e-9, "{}", video.start_s);
    // Stored relative to the set folder, with where the import found it beside (loading
    // resolves the path, so read the file as written).
    let written: serde_json::Value = serde_json::from_reader(flate2::read::GzDecoder::new(
        std::fs::File::open(out.join("motion.json.gz")).unwrap(),
    ))
    .unwrap();
    let link = &written["trajectories"]["3"]["videos"][0];
    let stored = link["path"].as_str().unwrap();
    assert!(!Path::new(stored).is_absolute(), "{stored}");
    assert!(Path::new(link["source"].as_str().unwrap()).is_absolute());
    assert_eq!(
        std::fs::canonicalize(&video.path).unwrap(),
        std::fs::canonicalize(out.join(stored)).unwrap()
    );

    // The spec it used is beside the set, ready to edit.
    assert!(out.join("features.toml").is_file());

    // Only some episodes.
    let some = dir.path().join("sets").join("some");
    import("lerobot", &src, &some, &["--episodes", "1..3"]).success();
    let set = dataset::load(&some.to_string_lossy()).unwrap();
    let ids: Vec<&str> = set.trajectories.iter().map(|t| t.id.as_str()).collect();
    assert_eq!(ids, ["1", "2"]);
    // Episodes the dataset lacks are refused by number, not silently dropped.
    let e = import_fails("lerobot", &src, dir.path(), &["--episodes", "1,99,4..9"]);
    assert!(
        e.contains("this dataset lacks: 5, 6, 7, 8, 99, … (it has 5 episodes, 0 to 4)"),
        "{e}"
    );
    // A missing video that holds every episode is one note, not one per episode.
    std::fs::remove_file(src.join("videos/observation.images.top/chunk-000/file-000.mp4")).unwrap();
    let no_video = dir.path().join("sets").join("no_video");
    import("lerobot", &src, &no_video, &[])
        .success()
        .stderr(predicates::str::contains(
            "note: video videos/observation.images.top/chunk-000/file-000.mp4 is missing \
             (episodes 0, 1, 2, 3, 4)",
        ));
    let set = dataset::load(&no_video.to_string_lossy()).unwrap();
    assert_eq!(
        set.description.matches("is missing").count(),
        1,
        "{}",
        set.description
    );
    assert!(
        set.description
            .contains("file-000.mp4 is missing (episodes 0, 1, 2, 3, 4)"),
        "{}",
        set.description
    );
}

#[test]
fn lerobot_v21_imports_the_same_as_v3() {
    let dir = tempfile::tempdir().unwrap();
    let (v2, v3) = (dir.path().join("v2"), dir.path().join("v3"));
    lerobot_v21(&v2);
    lerobot_v3(&v3, Spoil::default());
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    import("lerobot", &v2, &a, &[]).success();
    import("lerobot", &v3, &b, &[]).success();
    let a = dataset::load(&a.to_string_lossy()).unwrap();
    let b = dataset::load(&b.to_string_lossy()).unwrap();
    assert_eq!(a.feature_names, b.feature_names);
    for (x, y) in a.trajectories.iter().zip(&b.trajectories) {
        assert_eq!(x.features, y.features, "{}", x.id);
    }
    // Fetched without its videos (v2.x keeps one file an episode): one note for them all.
    std::fs::write(
        v2.join("meta/info.json"),
        serde_json::to_vec_pretty(&info("v2.1", true)).unwrap(),
    )
    .unwrap();
    let c = dir.path().join("c");
    import("lerobot", &v2, &c, &[])
        .success()
        .stderr(predicates::str::contains(
            "note: 5 video files are missing (episodes 0, 1, 2, 3, 4), the first \
             videos/chunk-000/observation.images.top/episode_000000.mp4",
        ));
    let c = dataset::load(&c.to_string_lossy()).unwrap();
    assert_eq!(
        c.description.matches("missing").count(),
        1,
        "{}",
        c.description
    );
}

/// Metadata as editors and users leave it: byte-order marks in info.json and episodes.jsonl are
/// read past, a blank dimension name is its index, and the path of info.json itself names the
/// folder to give instead.
#[test]
fn lerobot_metadata_as_users_leave_it() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("src");
    lerobot_v21(&src);
    let plain = dir.path().join("plain");
    import("lerobot", &src, &plain, &[]).success();
    let mut i = info("v2.1", false);
    i["features"]["observation.state"]["names"] = json!({"motors": ["x", " ", "gripper"]});
    let mut info_bytes = b"\xef\xbb\xbf".to_vec();
    info_bytes.extend(serde_json::to_vec_pretty(&i).unwrap());
    std::fs::write(src.join("meta/info.json"), info_bytes).unwrap();
    let episodes = std::fs::read(src.join("meta/episodes.jsonl")).unwrap();
    std::fs::write(
        src.join("meta/episodes.jsonl"),
        [b"\xef\xbb\xbf".as_slice(), &episodes].concat(),
    )
    .unwrap();
    let edited = dir.path().join("edited");
    import("lerobot", &src, &edited, &[]).success();
    let (plain, edited) = (
        dataset::load(&plain.to_string_lossy()).unwrap(),
        dataset::load(&edited.to_string_lossy()).unwrap(),
    );
    let renamed: Vec<String> = plain
        .feature_names
        .iter()
        .map(|n| n.replace("observation.state.y.", "observation.state.1."))
        .collect();
    assert!(renamed
        .iter()
        .any(|n| n.starts_with("observation.state.1.")));
    assert_eq!(edited.feature_names, renamed);
    assert_eq!(edited.trajectories, plain.trajectories);

    // A blank name whose index another dimension is called by: said so, not "named twice".
    i["features"]["observation.state"]["names"] = json!(["x", " ", "1"]);
    let clash = dir.path().join("clash");
    lerobot_v21(&clash);
    std::fs::write(
        clash.join("meta/info.json"),
        serde_json::to_vec(&i).unwrap(),
    )
    .unwrap();
    let e = import_fails("lerobot", &clash, dir.path(), &[]);
    assert!(
        e.contains("dimension 1 has no name, and its index `1`"),
        "{e}"
    );
    let e = import_fails("lerobot", &src.join("meta/info.json"), dir.path(), &[]);
    assert!(
        e.contains("info.json: is a file")
            && e.contains(&format!("give the dataset's folder, {}", src.display())),
        "{e}"
    );
}

/// Runs an import that must fail; returns its message and checks nothing was written.
fn import_fails(format: &str, src: &Path, dir: &Path, extra: &[&str]) -> String {
    let out = dir.join("out");
    let output = import(format, src, &out, extra)
        .failure()
        .get_output()
        .clone();
    assert!(!out.exists(), "a failed import left {}", out.display());
    let leftovers: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains(".new-"))
        .collect();
    assert!(
        leftovers.is_empty(),
        "temporary folders left: {leftovers:?}"
    );
    String::from_utf8_lossy(&output.stderr).into_owned()
}

#[test]
fn bad_lerobot_datasets_are_named_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let case = |name: &str, spoil: Spoil| -> PathBuf {
        let p = d.join(name);
        lerobot_v3(&p, spoil);
        p
    };

    let empty = d.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let e = import_fails("lerobot", &empty, d, &[]);
    assert!(
        e.contains("empty") && e.contains("not a LeRobot dataset"),
        "{e}"
    );
    let e = import_fails("lerobot", &d.join("nowhere"), d, &[]);
    assert!(e.contains("nowhere: no such folder"), "{e}");

    // A data file cut short (a copy that stopped) is said to be, naming the file.
    let cut = case("cut", Spoil::default());
    let file = cut.join("data/chunk-000/file-000.parquet");
    let bytes = std::fs::read(&file).unwrap();
    std::fs::write(&file, &bytes[..300.min(bytes.len() / 2)]).unwrap();
    let e = import_fails("lerobot", &cut, d, &[]);
    assert!(
        e.contains("file-000.parquet: cut short, or not a parquet file"),
        "{e}"
    );

    let old = case("old", Spoil::default());
    let mut i = info("v1.6", true);
    i["codebase_version"] = json!("v1.6");
    std::fs::write(old.join("meta/info.json"), i.to_string()).unwrap();
    let e = import_fails("lerobot", &old, d, &[]);
    assert!(
        e.contains("info.json") && e.contains("`v1.6` is not supported"),
        "{e}"
    );
    // meta/info.json a folder: said so, not "there is no meta/info.json".
    let folder_info = case("folder_info", Spoil::default());
    std::fs::remove_file(folder_info.join("meta/info.json")).unwrap();
    std::fs::create_dir_all(folder_info.join("meta/info.json")).unwrap();
    let e = import_fails("lerobot", &folder_info, d, &[]);
    assert!(e.contains("info.json: is a folder"), "{e}");
    // --out reached through `..` or `.` is refused before anything is read or moved.
    let good = case("good_for_out", Spoil::default());
    for out in [d.join("x").join(".."), d.join("y").join(".")] {
        let e = import("lerobot", &good, &out, &[])
            .failure()
            .get_output()
            .clone();
        let e = String::from_utf8_lossy(&e.stderr).into_owned();
        assert!(e.contains("give the folder's own name"), "{e}");
    }
    // A number where the version string goes, and no version at all, are named as such.
    i["codebase_version"] = json!(2.1);
    std::fs::write(old.join("meta/info.json"), i.to_string()).unwrap();
    let e = import_fails("lerobot", &old, d, &[]);
    assert!(e.contains("codebase_version is 2.1, not a string"), "{e}");
    i.as_object_mut().unwrap().remove("codebase_version");
    std::fs::write(old.join("meta/info.json"), i.to_string()).unwrap();
    let e = import_fails("lerobot", &old, d, &[]);
    assert!(e.contains("has no codebase_version"), "{e}");

    // Metadata that names more dimensions than the data hold: an error naming the source and
    // the episode (it was a panic when a spec picked the dimension by name).
    let wide = case("wide_names", Spoil::default());
    let mut i = info("v3.0", true);
    i["features"]["observation.state"] =
        json!({"dtype": "float32", "shape": [4], "names": ["x", "y", "gripper", "wrist"]});
    std::fs::write(wide.join("meta/info.json"), i.to_string()).unwrap();
    let wrist = d.join("wrist.toml");
    std::fs::write(
        &wrist,
        "[[feature]]\nname = \"wrist\"\nreducer = \"final\"\nof = \"observation.state\"\n\
         dim = \"wrist\"\n",
    )
    .unwrap();
    for spec in [&[][..], &["--spec", wrist.to_str().unwrap()][..]] {
        let e = import_fails("lerobot", &wide, d, spec);
        assert!(
            e.contains("wide_names")
                && e.contains("episode `0`")
                && e.contains("`observation.state` has 3 values per frame")
                && e.contains("names 4 dimensions"),
            "{e}"
        );
    }

    // Names that disagree with the shape itself (2 names, shape [3], 3 values): refused at
    // info.json, where before the names were dropped without a word.
    let short = case("short_names", Spoil::default());
    let mut i = info("v3.0", true);
    i["features"]["observation.state"] =
        json!({"dtype": "float32", "shape": [3], "names": ["x", "y"]});
    std::fs::write(short.join("meta/info.json"), i.to_string()).unwrap();
    let e = import_fails("lerobot", &short, d, &[]);
    assert!(
        e.contains("info.json")
            && e.contains(
                "feature `observation.state` names 2 dimensions (x, y) but its shape is [3]"
            ),
        "{e}"
    );

    // One name for two dimensions: refused at info.json, naming the dimension (it was named
    // as a duplicate feature in a temporary folder that no longer exists).
    let twice = case("twice_named", Spoil::default());
    let mut i = info("v3.0", true);
    i["features"]["observation.state"] =
        json!({"dtype": "float32", "shape": [3], "names": ["x", "y", "x"]});
    std::fs::write(twice.join("meta/info.json"), i.to_string()).unwrap();
    let e = import_fails("lerobot", &twice, d, &[]);
    assert!(
        e.contains("info.json") && e.contains("names dimension `x` twice") && !e.contains(".new-"),
        "{e}"
    );

    let p = case(
        "no_action",
        Spoil {
            drop_action: true,
            ..Default::default()
        },
    );
    let e = import_fails("lerobot", &p, d, &[]);
    assert!(
        e.contains("file-000.parquet") && e.contains("missing column `action`"),
        "{e}"
    );

    let p = case(
        "ragged",
        Spoil {
            ragged_action: true,
            ..Default::default()
        },
    );
    let e = import_fails("lerobot", &p, d, &[]);
    assert!(
        e.contains("file-000.parquet") && e.contains("ragged"),
        "{e}"
    );

    let p = case(
        "null",
        Spoil {
            null_action: true,
            ..Default::default()
        },
    );
    let e = import_fails("lerobot", &p, d, &[]);
    assert!(
        e.contains("file-000.parquet") && e.contains("`action`: row 8 is null"),
        "{e}"
    );

    let p = case(
        "nan",
        Spoil {
            nan_reward: true,
            ..Default::default()
        },
    );
    let e = import_fails("lerobot", &p, d, &[]);
    assert!(
        e.contains("episode `1`") && e.contains("next.reward") && e.contains("frame 2"),
        "{e}"
    );
    // A spec that does not read the spoiled series imports, and leaves the series out of the
    // replay with a note.
    let spec = d.join("spec.toml");
    std::fs::write(
        &spec,
        "[[feature]]\nname = \"duration\"\nreducer = \"duration\"\n\n\
         [[feature]]\nname = \"travel\"\nreducer = \"path_length\"\nof = \"observation.state\"\n\
         dims = [\"x\", \"y\"]\n",
    )
    .unwrap();
    let out = d.join("nan_ok");
    import("lerobot", &p, &out, &["--spec", spec.to_str().unwrap()])
        .success()
        .stderr(predicates::str::contains("series `next.reward`"));

    let p = case(
        "length",
        Spoil {
            wrong_length: true,
            ..Default::default()
        },
    );
    let e = import_fails("lerobot", &p, d, &[]);
    assert!(
        e.contains("episode 1") && e.contains("says 9 frames"),
        "{e}"
    );

    // An episode listed twice in the v2.x episode table is named as such.
    let twice = d.join("twice");
    lerobot_v21(&twice);
    let table = twice.join("meta/episodes.jsonl");
    let mut lines = std::fs::read_to_string(&table).unwrap();
    let second = lines.lines().nth(1).unwrap().to_string();
    lines.push_str(&format!("{second}\n"));
    std::fs::write(&table, lines).unwrap();
    let e = import_fails("lerobot", &twice, d, &[]);
    assert!(
        e.contains("episodes.jsonl") && e.contains("episode 1 is listed twice"),
        "{e}"
    );

    // An existing --out is never overwritten without --force, and --force replaces only an
    // earlier set: never a folder of anything else, a file, the dataset being imported or a
    // folder that holds it.
    let good = case("good", Spoil::default());
    let out = d.join("taken");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "mine").unwrap();
    import("lerobot", &good, &out, &[])
        .failure()
        .stderr(predicates::str::contains("--force"));
    import("lerobot", &good, &out, &["--force"])
        .failure()
        .stderr(predicates::str::contains("not a set folder"));
    assert_eq!(
        std::fs::read_to_string(out.join("keep.txt")).unwrap(),
        "mine"
    );
    let file = d.join("notes.json");
    std::fs::write(&file, "mine").unwrap();
    import("lerobot", &good, &file, &["--force"])
        .failure()
        .stderr(predicates::str::contains("is a file"));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine");
    let listing = |p: &Path| {
        let mut names: Vec<_> = walk(p).collect();
        names.sort();
        names
    };
    let before = listing(&good);
    for out in [good.clone(), d.to_path_buf(), good.join("data")] {
        let e = import("lerobot", &good, &out, &["--force"])
            .failure()
            .get_output()
            .stderr
            .clone();
        let e = String::from_utf8_lossy(&e);
        assert!(
            e.contains("the dataset being imported") || e.contains("not a set folder"),
            "{}: {e}",
            out.display()
        );
    }
    assert_eq!(listing(&good), before, "the source was changed");
    let set = d.join("set");
    import("lerobot", &good, &set, &[]).success();
    std::fs::write(set.join("old.txt"), "from before").unwrap();
    import("lerobot", &good, &set, &["--force"]).success();
    assert!(
        !set.join("old.txt").exists(),
        "--force did not replace the set"
    );
}

/// Every file under `dir`, recursively.
fn walk(dir: &Path) -> impl Iterator<Item = PathBuf> {
    let mut files = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                todo.push(p);
            } else {
                files.push(p);
            }
        }
    }
    files.into_iter()
}

/// h5py's boolean type: an enum over int8.
fn h5py_bool() -> hdf5_pure::Datatype {
    hdf5_pure::EnumTypeBuilder::with_base(hdf5_pure::make_i8_type())
        .value("FALSE", 0)
        .value("TRUE", 1)
        .build()
        .unwrap()
}

/// A Minari dataset as its HDF5 storage writes it: `episode_N` groups (12 of them, so name
/// order differs from number order), N + 1 observations, chunked resizable datasets, booleans
/// as h5py's int8 enum, an `infos` group whose reset row holds NaN, and `metadata.json` beside it.
/// A Minari dataset of 12 episodes; `ragged`: episode 3 has an action short; `empty`: episode 1
/// has no steps.
fn minari(dir: &Path, dict_obs: bool, ragged: bool) -> PathBuf {
    minari_with(dir, dict_obs, ragged, false, None)
}

/// [`minari`], with episode 1 empty when `empty`, and its total_steps attribute `claimed` in
/// place of the true count when given.
fn minari_with(
    dir: &Path,
    dict_obs: bool,
    ragged: bool,
    empty: bool,
    claimed: Option<i64>,
) -> PathBuf {
    let data = dir.join("data");
    std::fs::create_dir_all(&data).unwrap();
    let mut b = FileBuilder::new();
    for e in 0..12u64 {
        let n = if empty && e == 1 { 0 } else { 4 + e as usize }; // steps
        let mut g = b.create_group(&format!("episode_{e}"));
        g.set_attr("id", AttrValue::I64(e as i64));
        let total = claimed.filter(|_| e == 1).unwrap_or(n as i64);
        g.set_attr("total_steps", AttrValue::I64(total));
        g.set_attr("seed", AttrValue::I64(100 + e as i64));
        let obs: Vec<f64> = (0..=n)
            .flat_map(|k| [k as f64, e as f64, (k * k) as f64, 1.0])
            .collect();
        if dict_obs {
            let mut o = g.create_group("observations");
            o.create_dataset("achieved_goal")
                .with_f64_data(&obs[..(n + 1) * 2])
                .with_shape(&[(n + 1) as u64, 2])
                .with_chunks(&[4, 2])
                .with_maxshape(&[Unlimited, Fixed(2)]);
            o.create_dataset("observation")
                .with_f64_data(&obs)
                .with_shape(&[(n + 1) as u64, 4])
                .with_chunks(&[4, 4])
                .with_maxshape(&[Unlimited, Fixed(4)]);
            g.add_group(o.finish());
        } else {
            g.create_dataset("observations")
                .with_f64_data(&obs)
                .with_shape(&[(n + 1) as u64, 4])
                .with_chunks(&[4, 4])
                .with_maxshape(&[Unlimited, Fixed(4)]);
        }
        let steps = if ragged && e == 3 { n - 1 } else { n };
        let actions: Vec<f32> = (0..steps).flat_map(|k| [k as f32, -1.0]).collect();
        g.create_dataset("actions")
            .with_f32_data(&actions)
            .with_shape(&[steps as u64, 2])
            .with_chunks(&[4, 2])
            .with_maxshape(&[Unlimited, Fixed(2)]);
        let rewards: Vec<f64> = (0..n)
            .map(|k| if k + 1 == n { 1.0 + e as f64 } else { 0.5 })
            .collect();
        g.create_dataset("rewards")
            .with_f64_data(&rewards)
            .with_chunks(&[4])
            .with_maxshape(&[Unlimited]);
        // Booleans as h5py writes numpy bools: an enum over int8, FALSE = 0, TRUE = 1.
        let done: Vec<u8> = (0..n).map(|k| u8::from(k + 1 == n)).collect();
        g.create_dataset("terminations")
            .with_enum_u8_data(h5py_bool(), &done)
            .with_chunks(&[4])
            .with_maxshape(&[Unlimited]);
        g.create_dataset("truncations")
            .with_enum_u8_data(h5py_bool(), &vec![0; n])
            .with_chunks(&[4])
            .with_maxshape(&[Unlimited]);
        let mut infos = g.create_group("infos");
        let dist: Vec<f64> = (0..=n)
            .flat_map(|k| {
                if k == 0 {
                    [f64::NAN, f64::NAN]
                } else {
                    [k as f64, 0.0]
                }
            })
            .collect();
        infos
            .create_dataset("distance")
            .with_f64_data(&dist)
            .with_shape(&[(n + 1) as u64, 2])
            .with_chunks(&[4, 2])
            .with_maxshape(&[Unlimited, Fixed(2)]);
        g.add_group(infos.finish());
        b.add_group(g.finish());
    }
    let hdf5 = data.join("main_data.hdf5");
    b.write(&hdf5).unwrap();
    std::fs::write(
        data.join("metadata.json"),
        json!({
            "dataset_id": "mixrank/pointmaze-test-v0",
            "total_episodes": 12,
            "data_format": "hdf5",
            "minari_version": "0.5.3",
            "observation_space": "{\"type\": \"Box\"}",
        })
        .to_string(),
    )
    .unwrap();
    hdf5
}

#[test]
fn minari_becomes_a_set_in_episode_order_with_returns() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("pointmaze-test-v0");
    minari(&src, false, false);
    let out = dir.path().join("maze");
    import("minari", &src, &out, &["--fps", "50"])
        .success()
        .stderr(predicates::str::contains("infos/distance"));
    let set = dataset::load(&out.to_string_lossy()).unwrap();
    let ids: Vec<String> = set.trajectories.iter().map(|t| t.id.clone()).collect();
    let expected: Vec<String> = (0..12).map(|e| e.to_string()).collect();
    assert_eq!(ids, expected, "episodes sorted by number, not name");
    let col = |name: &str| set.feature_names.iter().position(|n| n == name).unwrap();
    for (e, t) in set.trajectories.iter().enumerate() {
        let n = 4 + e;
        let ret = 0.5 * (n - 1) as f64 + 1.0 + e as f64;
        assert!((t.features[col("return")] - ret).abs() < 1e-9, "{e}");
        assert!((t.features[col("duration")] - n as f64 / 50.0).abs() < 1e-9);
        assert_eq!(t.metadata["terminated"], true);
        assert_eq!(t.metadata["seed"], 100 + e as u64);
    }
    // infos hold NaN at the reset, which is normal: not a feature, and not in the replay.
    assert!(!set.feature_names.iter().any(|n| n.starts_with("infos")));
    let MotionSet::Generic { trajectories, .. } = generic(&set) else {
        unreachable!()
    };
    let m = &trajectories["11"];
    assert_eq!(m.t.len(), 4 + 11 + 1, "one frame per observation");
    let Series::Scalar(r) = &m.series["rewards"] else {
        panic!("rewards are scalars")
    };
    assert_eq!(r[0], 0.0, "no reward at the reset");
    assert!(!m.series.contains_key("infos/distance"));

    // Dict observations become one series per key; --episodes picks by number.
    let dict = dir.path().join("dict");
    let hdf5 = minari(&dict, true, false);
    let out = dir.path().join("dict_set");
    import("minari", &hdf5, &out, &["--episodes", "2,10..12"]).success();
    let set = dataset::load(&out.to_string_lossy()).unwrap();
    let ids: Vec<&str> = set.trajectories.iter().map(|t| t.id.as_str()).collect();
    assert_eq!(ids, ["2", "10", "11"]);
    assert!(set
        .feature_names
        .iter()
        .any(|n| n == "observations/achieved_goal.1.final"));
}

#[test]
fn bad_minari_datasets_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ragged = d.join("ragged");
    minari(&ragged, false, true);
    let e = import_fails("minari", &ragged, d, &[]);
    assert!(
        e.contains("main_data.hdf5") && e.contains("episode_3") && e.contains("actions"),
        "{e}"
    );

    let empty = d.join("empty_episode");
    minari_with(&empty, false, false, true, None);
    let e = import_fails("minari", &empty, d, &[]);
    assert!(
        e.contains("main_data.hdf5") && e.contains("episode_1: has no steps"),
        "{e}"
    );

    // A total_steps that the data do not have is named, not allocated (10^12 steps aborted
    // the process) nor taken (a negative one was).
    for claimed in [1_000_000_000_000, -3] {
        let wrong = d.join(format!("claims_{claimed}"));
        minari_with(&wrong, false, false, false, Some(claimed));
        let e = import_fails("minari", &wrong, d, &[]);
        assert!(
            e.contains(&format!(
                "episode_1: total_steps is {claimed}, but actions has 5 rows"
            )),
            "{e}"
        );
    }

    let broken = d.join("broken").join("data");
    std::fs::create_dir_all(&broken).unwrap();
    std::fs::write(broken.join("main_data.hdf5"), b"this is not HDF5").unwrap();
    let e = import_fails("minari", &broken, d, &[]);
    assert!(
        e.contains("main_data.hdf5") && e.contains("not a readable HDF5 file"),
        "{e}"
    );

    let arrow = d.join("arrow").join("data");
    std::fs::create_dir_all(&arrow).unwrap();
    std::fs::write(arrow.join("metadata.json"), r#"{"data_format": "arrow"}"#).unwrap();
    let e = import_fails("minari", &d.join("arrow"), d, &[]);
    assert!(
        e.contains("metadata.json") && e.contains("hdf5 storage only"),
        "{e}"
    );

    // A path that is not there is said to be missing, not to be the wrong kind of dataset.
    let e = import_fails("minari", &d.join("nowhere"), d, &[]);
    assert!(e.contains("nowhere: no such file or folder"), "{e}");
    let empty = d.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let e = import_fails("minari", &empty, d, &[]);
    assert!(e.contains("not a Minari dataset"), "{e}");
}

#[test]
fn features_are_recomputed_from_an_edited_spec() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("src");
    lerobot_v3(&src, Spoil::default());
    // A folder name with a space: the commands printed to paste quote it.
    let set_dir = dir.path().join("pick it");
    let printed = import("lerobot", &src, &set_dir, &[]).success();
    let stderr = String::from_utf8_lossy(&printed.get_output().stderr).into_owned();
    assert!(stderr.contains("pick it'` to recompute"), "{stderr}");
    // Five episodes of many features: the description notes the blind directions.
    let blind = "features: rankings can inform at most 4 directions";
    let imported = dataset::load(&set_dir.to_string_lossy()).unwrap();
    assert!(
        imported.description.contains(blind),
        "{}",
        imported.description
    );
    // Five episodes: the suggested annotation asks queries of five.
    assert!(
        stderr.contains("next: mixrank annotate --dataset '")
            && stderr.contains("pick it' --query-size 5\n"),
        "{stderr}"
    );
    // A --spec that is not there is named as such (not as a missing spec).
    mixrank()
        .args(["features", "--dataset"])
        .arg(&set_dir)
        .args(["--spec", "missing.toml"])
        .assert()
        .failure()
        .stderr(predicates::str::contains(
            "missing.toml: the feature spec given by --spec is not a file",
        ));
    std::fs::write(
        set_dir.join("features.toml"),
        "headline = [\"reach\"]\n\n\
         [[feature]]\nname = \"reach\"\nreducer = \"max\"\nof = \"observation.state\"\ndim = \"x\"\n\n\
         [[feature]]\nname = \"time to grip\"\nreducer = \"time_until\"\nof = \"observation.state\"\n\
         dim = \"gripper\"\nabove = 0.5\n",
    )
    .unwrap();
    // A table written elsewhere describes its own features, not the import's.
    let table = dir.path().join("two.json");
    mixrank()
        .args(["features", "--dataset"])
        .arg(&set_dir)
        .arg("--out")
        .arg(&table)
        .assert()
        .success();
    let two = dataset::load(&table.to_string_lossy()).unwrap();
    assert_eq!(two.dim(), 2);
    assert!(!two.description.contains(blind), "{}", two.description);
    assert!(two
        .description
        .starts_with("Imported from the LeRobot dataset"));
    // Changed features: sessions of the old table will be refused, and the user is told.
    let changed = "the features changed, so sessions recorded on this set before";
    mixrank()
        .args(["features", "--dataset"])
        .arg(&set_dir)
        .assert()
        .success()
        .stderr(predicates::str::contains(changed));
    let set = dataset::load(&set_dir.to_string_lossy()).unwrap();
    assert_eq!(set.feature_names, ["reach", "time to grip"]);
    // Two features of five episodes leave no direction blind: the old note is gone, the rest
    // of the description stays.
    assert!(!set.description.contains(blind), "{}", set.description);
    assert!(set
        .description
        .starts_with("Imported from the LeRobot dataset"));
    // The same spec again changes nothing, and says nothing of sessions.
    mixrank()
        .args(["features", "--dataset"])
        .arg(&set_dir)
        .assert()
        .success()
        .stderr(predicates::prelude::PredicateBooleanExt::not(
            predicates::str::contains(changed),
        ));
    let t = &set.trajectories[2];
    let n = LENGTHS[2];
    assert!((t.features[0] - (2.0 + (n - 1) as f64 / n as f64)).abs() < 1e-6);
    // The gripper value k / n first exceeds 0.5 at frame floor(n / 2) + 1.
    let k = n / 2 + 1;
    assert!(
        (t.features[1] - k as f64 / FPS).abs() < 1e-6,
        "{}",
        t.features[1]
    );
    assert_eq!(t.metadata["task"], TASKS[0], "metadata kept");
    // The headline column is what the annotator reads in each row.
    let words = dataset::describe::describe(&set).unwrap();
    assert!(
        words[2].as_deref().unwrap().contains("reach 2.8"),
        "{:?}",
        words[2]
    );

    let csv = dir.path().join("table.csv");
    mixrank()
        .args(["features", "--dataset"])
        .arg(&set_dir)
        .arg("--out")
        .arg(&csv)
        .assert()
        .success();
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("id,reach,time to grip\n0,"), "{text}");
    // The table never goes over one of the set's own files, nor into a file of another kind.
    let motion_before = std::fs::read(set_dir.join("motion.json.gz")).unwrap();
    for (out, message) in [
        (set_dir.join("motion.json.gz"), "TABLE.json or TABLE.csv"),
        (set_dir.join("trajectories.json"), "names the input"),
        (dir.path().join("table.txt"), "TABLE.json or TABLE.csv"),
    ] {
        mixrank()
            .args(["features", "--dataset"])
            .arg(&set_dir)
            .arg("--out")
            .arg(&out)
            .assert()
            .failure()
            .stderr(predicates::str::contains(message));
    }
    assert_eq!(
        std::fs::read(set_dir.join("motion.json.gz")).unwrap(),
        motion_before
    );
    dataset::load(&set_dir.to_string_lossy()).expect("the set still loads");

    // Recomputing with a spec written to `name`.
    let with_spec = |name: &str, spec: &str| {
        std::fs::write(set_dir.join(name), spec).unwrap();
        mixrank()
            .args(["features", "--dataset"])
            .arg(&set_dir)
            .arg("--spec")
            .arg(set_dir.join(name))
            .assert()
    };
    // A spec naming a dimension the data lacks is refused with the trajectory named.
    with_spec(
        "bad.toml",
        "[[feature]]\nname = \"z\"\nreducer = \"final\"\nof = \"observation.state\"\ndim = \"z\"\n",
    )
    .failure()
    .stderr(predicates::str::contains("trajectory `0`"))
    .stderr(predicates::str::contains("no dimension `z`"));
    // A headline naming no column of the spec is refused, naming the columns it could name.
    with_spec(
        "headline.toml",
        "headline = [\"grip\"]\n\n[[feature]]\nname = \"reach\"\nreducer = \"max\"\n\
         of = \"observation.state\"\ndim = \"x\"\n",
    )
    .failure()
    .stderr(predicates::str::contains(
        "headline.toml: headline names `grip`, which is none of the spec's columns (reach)",
    ));
}

#[test]
fn imported_motion_records_for_rerun_and_ci_verifies_it() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("src");
    lerobot_v3(&src, Spoil::default());
    let set_dir = dir.path().join("pick");
    import("lerobot", &src, &set_dir, &[]).success();
    let set = Arc::new(dataset::load(&set_dir.to_string_lossy()).unwrap());
    let rec = Recorder::new(set, Some(dir.path().join("cache"))).unwrap();
    let one = rec.summarize_trajectory("1").unwrap();
    for path in [
        "trajectory/series/observation.state/gripper",
        "trajectory/series/action/vx",
        "trajectory/series/next.reward/value",
        "trajectory/video/observation.images.top",
    ] {
        assert!(
            one.entity_paths.contains(path),
            "{path}: {:?}",
            one.entity_paths
        );
    }
    assert_eq!(one.application_id, "mixrank_pick_trajectory");
    let ids: Vec<String> = ["0", "2", "4"].map(String::from).to_vec();
    let query = rec.summarize_query(&ids).unwrap();
    assert!(query.entity_paths.contains("query/3/series/action/vy"));
    assert!(query.has_blueprint);
    // One video file holds every episode: the query embeds it once, each view refers to it.
    assert!(
        query.static_paths.contains("media/0"),
        "{:?}",
        query.static_paths
    );
    assert!(!query.static_paths.iter().any(|p| p.starts_with("media/1")));
    for view in 1..=3 {
        let path = format!("query/{view}/video/observation.images.top");
        assert!(query.entity_paths.contains(&path), "{path}");
        // Its trajectory's label, in its colour, tells the views apart.
        assert!(
            query.static_paths.contains(&format!("{path}/label")),
            "{path}"
        );
    }
    assert!(!one.entity_paths.iter().any(|p| p.ends_with("/label")));

    // A set named by a path relative to where mixrank runs still finds its video.
    let cwd = std::fs::canonicalize(std::env::current_dir().unwrap()).unwrap();
    let mut relative = PathBuf::new();
    for _ in cwd.components().skip(1) {
        relative.push("..");
    }
    relative.extend(
        std::fs::canonicalize(&set_dir)
            .unwrap()
            .components()
            .skip(1),
    );
    assert!(relative.is_relative());
    let set = Arc::new(dataset::load(&relative.to_string_lossy()).unwrap());
    let rec = Recorder::new(set, Some(dir.path().join("cache-relative"))).unwrap();
    let by_relative = rec.summarize_trajectory("1").unwrap();
    assert!(by_relative
        .entity_paths
        .contains("trajectory/video/observation.images.top"));
    assert_eq!(by_relative.note, None);

    // A set folder moved without its media finds them where the import did...
    let moved = dir.path().join("elsewhere").join("deeper").join("pick");
    std::fs::create_dir_all(&moved).unwrap();
    for entry in std::fs::read_dir(&set_dir).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), moved.join(entry.file_name())).unwrap();
    }
    let record_moved = |cache: &str| {
        let set = Arc::new(dataset::load(&moved.to_string_lossy()).unwrap());
        let rec = Recorder::new(set, Some(dir.path().join(cache))).unwrap();
        rec.summarize_trajectory("1").unwrap()
    };
    let one = record_moved("cache3");
    assert!(one
        .entity_paths
        .contains("trajectory/video/observation.images.top"));
    assert_eq!(one.note, None);
    // ...and with the media gone too, replays the rest and says what it left out.
    std::fs::rename(src.join("videos"), dir.path().join("videos-gone")).unwrap();
    let one = record_moved("cache4");
    assert!(one.entity_paths.contains("trajectory/series/action/vx"));
    assert!(!one
        .entity_paths
        .contains("trajectory/video/observation.images.top"));
    let note = one.note.expect("a note names the missing video");
    assert!(
        note.contains("video `observation.images.top` left out: file")
            && note.contains("file-000.mp4 is missing"),
        "{note}"
    );

    // Minari (no video: a real file the viewer can verify) into target/recordings for CI.
    let maze = dir.path().join("maze_src");
    minari(&maze, true, false);
    let maze_set = dir.path().join("imported_maze");
    import("minari", &maze, &maze_set, &[]).success();
    let set = Arc::new(dataset::load(&maze_set.to_string_lossy()).unwrap());
    let rec = Recorder::new(set, Some(dir.path().join("cache2"))).unwrap();
    let out = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target")
        .join("recordings");
    std::fs::create_dir_all(&out).unwrap();
    let one = rec.record_trajectory("5").unwrap();
    std::fs::copy(&one.path, out.join("imported_minari_trajectory.rrd")).unwrap();
    let ids: Vec<String> = (0..6).map(|i| i.to_string()).collect();
    let q = rec.record_query(&ids).unwrap();
    std::fs::copy(&q.path, out.join("imported_minari_query.rrd")).unwrap();
}

/// Writes a LeRobot v3.0 dataset of 50 episodes × 500 frames × 14-dimensional state and action
/// to `target/lerobot-50x500` for the import timing in docs/own-data.md:
/// `cargo test --release --test import -- --ignored` then
/// `time target/release/mixrank import lerobot target/lerobot-50x500 --out /tmp/big --force`.
#[test]
#[ignore]
fn writes_a_large_lerobot_dataset_for_timing() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target")
        .join("lerobot-50x500");
    let _ = std::fs::remove_dir_all(&dir);
    let (episodes, frames, dims) = (50usize, 500usize, 14usize);
    let mut i = info("v3.0", false);
    let names: Vec<String> = (0..dims).map(|d| format!("joint_{d}")).collect();
    i["features"]["observation.state"] =
        json!({"dtype": "float32", "shape": [dims], "names": names});
    i["features"]["action"] = json!({"dtype": "float32", "shape": [dims], "names": names});
    std::fs::create_dir_all(dir.join("meta")).unwrap();
    std::fs::write(dir.join("meta/info.json"), i.to_string()).unwrap();
    let field = Arc::new(Field::new("item", DataType::Float32, true));
    // Each joint a slow wave of its own frequency and phase, different per episode.
    let vectors = |seed: f32| {
        let values: Vec<f32> = (0..episodes * frames * dims)
            .map(|j| {
                let (e, k, d) = (j / (frames * dims), (j / dims) % frames, j % dims);
                let t = k as f32 / FPS as f32;
                let w = 0.1 + 0.03 * d as f32 + 0.01 * e as f32;
                (0.3 + 0.05 * d as f32) * (w * t + seed + d as f32 + 0.3 * e as f32).sin()
            })
            .collect();
        FixedSizeListArray::try_new(
            field.clone(),
            dims as i32,
            Arc::new(Float32Array::from(values)),
            None,
        )
        .unwrap()
    };
    let n = episodes * frames;
    let batch = RecordBatch::try_from_iter([
        ("observation.state", Arc::new(vectors(0.0)) as ArrayRef),
        ("action", Arc::new(vectors(1.0)) as ArrayRef),
        (
            "next.reward",
            Arc::new(Float32Array::from(vec![0.1f32; n])) as ArrayRef,
        ),
        (
            "timestamp",
            Arc::new(Float32Array::from_iter_values(
                (0..n).map(|r| ((r % frames) as f64 / FPS) as f32),
            )) as ArrayRef,
        ),
        (
            "frame_index",
            Arc::new(Int64Array::from_iter_values(
                (0..n).map(|r| (r % frames) as i64),
            )) as ArrayRef,
        ),
        (
            "episode_index",
            Arc::new(Int64Array::from_iter_values(
                (0..n).map(|r| (r / frames) as i64),
            )) as ArrayRef,
        ),
        (
            "index",
            Arc::new(Int64Array::from_iter_values(0..n as i64)) as ArrayRef,
        ),
        (
            "task_index",
            Arc::new(Int64Array::from(vec![0i64; n])) as ArrayRef,
        ),
    ])
    .unwrap();
    write_parquet(&dir.join("data/chunk-000/file-000.parquet"), &batch);
    let mut tasks = ListBuilder::new(StringBuilder::new());
    for _ in 0..episodes {
        tasks.values().append_value("move");
        tasks.append(true);
    }
    let meta = RecordBatch::try_from_iter([
        (
            "episode_index",
            Arc::new(Int64Array::from_iter_values(0..episodes as i64)) as ArrayRef,
        ),
        ("tasks", Arc::new(tasks.finish()) as ArrayRef),
        (
            "length",
            Arc::new(Int64Array::from(vec![frames as i64; episodes])) as ArrayRef,
        ),
        (
            "data/chunk_index",
            Arc::new(Int64Array::from(vec![0i64; episodes])) as ArrayRef,
        ),
        (
            "data/file_index",
            Arc::new(Int64Array::from(vec![0i64; episodes])) as ArrayRef,
        ),
    ])
    .unwrap();
    write_parquet(&dir.join("meta/episodes/chunk-000/file-000.parquet"), &meta);
}

/// A user's own columns (a CSV keyed by id) join the features from motion; a missing id is named.
#[test]
fn extra_columns_join_by_id() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("src");
    lerobot_v3(&src, Spoil::default());
    let set_dir = dir.path().join("pick");
    import("lerobot", &src, &set_dir, &[]).success();
    std::fs::write(
        dir.path().join("labels.csv"),
        "id,success,smoothness rating\n0,1,4\n1,0,2\n2,1,5\n3,1,3\n4,0,1\n",
    )
    .unwrap();
    let spec = dir.path().join("spec.toml");
    std::fs::write(
        &spec,
        "# labels from the lab's review\nextra_columns = \"labels.csv\"\n\n[[feature]]\nname = \
         \"duration\"  # seconds\nreducer = \"duration\"\n",
    )
    .unwrap();
    mixrank()
        .args(["features", "--dataset"])
        .arg(&set_dir)
        .arg("--spec")
        .arg(&spec)
        .assert()
        .success();
    // The spec is kept word for word, its comments with it.
    assert_eq!(
        std::fs::read_to_string(set_dir.join("features.toml")).unwrap(),
        std::fs::read_to_string(&spec).unwrap()
    );
    let set = dataset::load(&set_dir.to_string_lossy()).unwrap();
    assert_eq!(
        set.feature_names,
        ["duration", "success", "smoothness rating"]
    );
    assert_eq!(set.trajectories[2].features[1..], [1.0, 5.0]);
    // The set keeps the spec its table came from, with its CSV beside it: its own spec
    // recomputes the same table.
    assert!(set_dir.join("labels.csv").is_file());
    let own = std::fs::read_to_string(set_dir.join("features.toml")).unwrap();
    assert!(own.contains("extra_columns = \"labels.csv\""), "{own}");
    mixrank()
        .args(["features", "--dataset"])
        .arg(&set_dir)
        .assert()
        .success();
    let again = dataset::load(&set_dir.to_string_lossy()).unwrap();
    assert_eq!(again.trajectories, set.trajectories);
    let recompute_with = |labels: &str| {
        std::fs::write(dir.path().join("labels.csv"), labels).unwrap();
        mixrank()
            .args(["features", "--dataset"])
            .arg(&set_dir)
            .arg("--spec")
            .arg(&spec)
            .assert()
    };
    // An id without a row is refused, naming the CSV and the trajectory.
    recompute_with("id,success,smoothness rating\n0,1,4\n1,0,2\n")
        .failure()
        .stderr(predicates::str::contains("trajectory `2`"))
        .stderr(predicates::str::contains("labels.csv"));
    // A row for an id the set lacks (a typo, or labels of episodes not imported) is left
    // out, and said.
    recompute_with("id,success,smoothness rating\n0,1,4\n1,0,2\n2,1,5\n3,1,3\n4,0,1\n40,1,1\n")
        .success()
        .stderr(predicates::str::contains(
            "labels.csv: 1 row for ids the set does not have, left out: `40`",
        ));
    // ...as an import with the same spec says too.
    import(
        "lerobot",
        &src,
        &dir.path().join("pick_again"),
        &["--spec", spec.to_str().unwrap()],
    )
    .success()
    .stderr(predicates::str::contains(
        "labels.csv: 1 row for ids the set does not have, left out: `40`",
    ));
    // A column named twice, in the CSV or as one of the spec's features, is named there.
    recompute_with("id,success,success\n0,1,4\n1,0,2\n2,1,5\n3,1,3\n4,0,1\n")
        .failure()
        .stderr(predicates::str::contains(
            "labels.csv: the header names column `success` twice",
        ));
    recompute_with("id,success,duration\n0,1,4\n1,0,2\n2,1,5\n3,1,3\n4,0,1\n")
        .failure()
        .stderr(predicates::str::contains(
            "labels.csv: column `duration` is also a feature of the spec",
        ));

    // A CSV named like one of the set's own files is refused before anything is replaced:
    // copied beside the set, it would have overwritten the motion (or the manifest).
    recompute_with(
        "id,success,smoothness rating
0,1,4
1,0,2
2,1,5
3,1,3
4,0,1
",
    )
    .success();
    let before: Vec<(std::path::PathBuf, Vec<u8>)> = mixrank::fsutil::set_files(&set_dir)
        .into_iter()
        .map(|p| (p.clone(), std::fs::read(&p).unwrap()))
        .collect();
    let other = dir.path().join("other");
    std::fs::create_dir_all(&other).unwrap();
    for name in ["motion.json.gz", "manifest.json"] {
        std::fs::copy(dir.path().join("labels.csv"), other.join(name)).unwrap();
        let bad = other.join("spec.toml");
        std::fs::write(
            &bad,
            format!("extra_columns = \"{name}\"\n\n[[feature]]\nname = \"duration\"\nreducer = \"duration\"\n"),
        )
        .unwrap();
        mixrank()
            .args(["features", "--dataset"])
            .arg(&set_dir)
            .arg("--spec")
            .arg(&bad)
            .assert()
            .failure()
            .stderr(predicates::str::contains(format!("other/{name}")))
            .stderr(predicates::str::contains(
                "would replace the set's own file",
            ));
        for (path, bytes) in &before {
            assert!(
                std::fs::read(path).unwrap() == *bytes,
                "{} changed",
                path.display()
            );
        }
    }
    // A CSV the spec names but that is not there says where it was looked for and why.
    let missing = other.join("spec.toml");
    std::fs::write(
        &missing,
        "extra_columns = \"nope.csv\"\n\n[[feature]]\nname = \"duration\"\nreducer = \"duration\"\n",
    )
    .unwrap();
    mixrank()
        .args(["features", "--dataset"])
        .arg(&set_dir)
        .arg("--spec")
        .arg(&missing)
        .assert()
        .failure()
        .stderr(predicates::str::contains("other/nope.csv: no such file"))
        .stderr(predicates::str::contains(
            "the spec's extra_columns names it",
        ));
    // `--out` never writes over what the table is computed from: the spec or its CSV.
    let spec_json = dir.path().join("spec.json");
    std::fs::write(
        &spec_json,
        r#"{"extra_columns": "labels.csv", "feature": [{"name": "duration", "reducer": "duration"}]}"#,
    )
    .unwrap();
    for (spec_arg, out) in [
        (&spec, dir.path().join("labels.csv")),
        (&spec_json, spec_json.clone()),
    ] {
        let kept = std::fs::read(&out).unwrap();
        mixrank()
            .args(["features", "--dataset"])
            .arg(&set_dir)
            .arg("--spec")
            .arg(spec_arg)
            .arg("--out")
            .arg(&out)
            .assert()
            .failure()
            .stderr(predicates::str::contains("--out names the input"));
        assert_eq!(std::fs::read(&out).unwrap(), kept, "{}", out.display());
    }
    // A spec without the CSV leaves the copy the set kept (it may be the user's own file) and
    // says it is no longer used.
    let plain = dir.path().join("plain.toml");
    std::fs::write(
        &plain,
        "[[feature]]\nname = \"duration\"\nreducer = \"duration\"\n",
    )
    .unwrap();
    mixrank()
        .args(["features", "--dataset"])
        .arg(&set_dir)
        .arg("--spec")
        .arg(&plain)
        .assert()
        .success()
        .stderr(predicates::str::contains(
            "labels.csv is no longer named by the set's spec",
        ));
    assert!(set_dir.join("labels.csv").is_file());
}

/// `simulate` and `experiment` need nothing special for an imported set; a trajectory whose
/// motion links its own Rerun recording opens that file as it is.
#[test]
fn imported_sets_simulate_and_linked_recordings_open_as_they_are() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("maze_src");
    minari(&src, false, false);
    let set_dir = dir.path().join("maze");
    import("minari", &src, &set_dir, &[]).success();
    mixrank()
        .args(["simulate", "--dataset"])
        .arg(&set_dir)
        .args([
            "--runs",
            "2",
            "--queries",
            "3",
            "--eval-queries",
            "3",
            "--methods",
            "ig,random",
        ])
        .assert()
        .success()
        .stdout(predicates::str::contains("paired t-test"));

    // Link an existing recording to trajectory 4 in the motion file (plain JSON, as a user
    // might write it by hand).
    let motion_path = set_dir.join("motion.json.gz");
    let text = {
        use std::io::Read;
        let mut s = String::new();
        flate2::read::GzDecoder::new(std::fs::File::open(&motion_path).unwrap())
            .read_to_string(&mut s)
            .unwrap();
        s
    };
    let mut motion: serde_json::Value = serde_json::from_str(&text).unwrap();
    let own = set_dir.join("own.rrd");
    std::fs::write(&own, b"a recording made elsewhere").unwrap();
    motion["trajectories"]["4"]["rrd"] = json!("own.rrd");
    std::fs::write(set_dir.join("motion.json"), motion.to_string()).unwrap();
    std::fs::remove_file(&motion_path).unwrap();
    let manifest_path = set_dir.join("manifest.json");
    let mut manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&manifest_path).unwrap()).unwrap();
    manifest["motion"] = json!("motion.json");
    std::fs::write(&manifest_path, manifest.to_string()).unwrap();
    let set = Arc::new(dataset::load(&set_dir.to_string_lossy()).unwrap());
    let rec = Recorder::new(set, Some(dir.path().join("cache"))).unwrap();
    let linked = rec.record_trajectory("4").unwrap();
    assert_eq!(linked.path, own);
    assert!(linked.note.unwrap().contains("opened as it is"));
    // The others are made from their motion. A missing linked file is named on load, and
    // the trajectory is then made from its motion.
    assert_ne!(rec.record_trajectory("3").unwrap().path, own);
    std::fs::remove_file(&own).unwrap();
    let set = Arc::new(dataset::load(&set_dir.to_string_lossy()).unwrap());
    let (_, missing) = set.motion_and_missing().unwrap();
    assert_eq!(missing.keys().collect::<Vec<_>>(), ["4"]);
    assert!(
        missing["4"][0].contains("own.rrd is missing"),
        "{missing:?}"
    );
    let rec = Recorder::new(set, Some(dir.path().join("cache-gone"))).unwrap();
    let made = rec.record_trajectory("4").unwrap();
    assert_ne!(made.path, own);
    assert!(made.note.unwrap().contains("linked recording left out"));

    // Values that are not numbers, as a hand-written file or Python's json.dump may hold them,
    // are named by trajectory and series; an empty trajectory is named as such.
    motion["trajectories"]["4"]
        .as_object_mut()
        .unwrap()
        .remove("rrd");
    let series = motion["trajectories"]["3"]["series"]
        .as_object()
        .unwrap()
        .keys()
        .next()
        .unwrap()
        .clone();
    let spoilt = |value: serde_json::Value| {
        let mut m = motion.clone();
        let first = &mut m["trajectories"]["3"]["series"][&series][0];
        if first.is_array() {
            first[0] = value;
        } else {
            *first = value;
        }
        m.to_string()
    };
    let load_err = |text: String| {
        std::fs::write(set_dir.join("motion.json"), text).unwrap();
        dataset::load(&set_dir.to_string_lossy())
            .unwrap()
            .motion()
            .unwrap_err()
            .to_string()
    };
    let err = load_err(spoilt(serde_json::Value::Null));
    assert!(
        err.contains(&format!("trajectory `3`, series `{series}`: holds null")),
        "{err}"
    );
    let err = load_err(spoilt(json!("__nan__")).replace("\"__nan__\"", "NaN"));
    assert!(
        err.contains("NaN or Infinity, which JSON does not allow"),
        "{err}"
    );
    let mut empty = motion.clone();
    empty["trajectories"]["3"]["t"] = json!([]);
    for (_, v) in empty["trajectories"]["3"]["series"]
        .as_object_mut()
        .unwrap()
        .iter_mut()
    {
        *v = json!([]);
    }
    let err = load_err(empty.to_string());
    assert!(err.contains("trajectory `3` has no frames"), "{err}");
}
