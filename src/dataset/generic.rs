//! Generic motion: what any robot's trajectory fits, for sets a user brings (the `generic` kind
//! of the motion file, version 2; documented with an example in docs/own-data.md).
//!
//! Per trajectory: a time axis `t` in seconds, named series (a scalar per frame, or a vector per
//! frame), point tracks (2D or 3D), poses of named bodies, linked videos and an existing Rerun
//! recording. Per set: names for the dimensions of vector series, and static scene items.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// A named series: one number per frame, or one vector per frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Series {
    /// A scalar per frame (`"gripper": [0.0, 0.1, ...]`).
    Scalar(Vec<f64>),
    /// A vector per frame (`"observation.state": [[...], ...]`), all of one length.
    Vector(Vec<Vec<f64>>),
}

impl Series {
    /// Frames in the series.
    pub fn len(&self) -> usize {
        match self {
            Series::Scalar(v) => v.len(),
            Series::Vector(v) => v.len(),
        }
    }

    /// Whether the series has no frames.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Dimensions per frame (1 for a scalar series; 0 for an empty vector series).
    pub fn dims(&self) -> usize {
        match self {
            Series::Scalar(_) => 1,
            Series::Vector(v) => v.first().map_or(0, Vec::len),
        }
    }

    /// Whether every value is a finite number.
    pub fn all_finite(&self) -> bool {
        self.values().all(f64::is_finite)
    }

    /// Every value, frame by frame.
    pub fn values(&self) -> Box<dyn Iterator<Item = f64> + '_> {
        match self {
            Series::Scalar(v) => Box::new(v.iter().copied()),
            Series::Vector(v) => Box::new(v.iter().flatten().copied()),
        }
    }

    /// Value of dimension `d` at frame `i`.
    pub fn at(&self, i: usize, d: usize) -> f64 {
        match self {
            Series::Scalar(v) => v[i],
            Series::Vector(v) => v[i][d],
        }
    }
}

/// The pose of a named body over time: a position and a unit quaternion (x, y, z, w) per frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseTrack {
    /// Position per frame, 3D.
    pub position: Vec<[f64; 3]>,
    /// Orientation per frame as a quaternion (x, y, z, w); identity when absent.
    #[serde(default)]
    pub rotation: Vec<[f64; 4]>,
}

/// A video of the trajectory, shown in sync with `t`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VideoLink {
    /// The camera's name (e.g. `observation.images.top`).
    pub name: String,
    /// The file, relative to the set folder (or absolute).
    pub path: String,
    /// Time in the video, seconds, that `t = 0` of the trajectory shows.
    #[serde(default)]
    pub start_s: f64,
    /// Where `mixrank import` found the file (absolute), tried when `path` does not resolve:
    /// the set folder was moved or copied without its media.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
}

impl VideoLink {
    /// The file to play, as an absolute path: `path` under `set_dir`, else `source`; `None`
    /// when neither exists. (Absolute, because `set_dir` may be relative to where mixrank
    /// runs, and the result is joined to it again by [`media_path`].)
    pub fn locate(&self, set_dir: &Path) -> Option<PathBuf> {
        let at = media_path(set_dir, &self.path);
        if at.is_file() {
            return Some(std::path::absolute(&at).unwrap_or(at));
        }
        self.source
            .as_deref()
            .map(PathBuf::from)
            .filter(|p| p.is_file())
    }
}

/// One trajectory's generic motion.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GenericMotion {
    /// Time of each frame, seconds, strictly increasing.
    pub t: Vec<f64>,
    /// Named series, each with one entry per frame.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub series: BTreeMap<String, Series>,
    /// Named point tracks (2D or 3D), one point per frame, e.g. an end effector's path.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub tracks: BTreeMap<String, Vec<Vec<f64>>>,
    /// Named body poses, one per frame.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub poses: BTreeMap<String, PoseTrack>,
    /// Videos of this trajectory.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub videos: Vec<VideoLink>,
    /// An existing Rerun recording of this trajectory, opened as it is (relative to the set
    /// folder, or absolute).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rrd: Option<String>,
}

/// A static box of the scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneBox {
    /// Label.
    pub name: String,
    /// Centre (3D).
    pub center: [f64; 3],
    /// Half the size along each axis.
    pub half_size: [f64; 3],
}

/// Static points of the scene (2D or 3D).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenePoints {
    /// Label.
    pub name: String,
    /// The points, all of one dimension (2 or 3).
    pub positions: Vec<Vec<f64>>,
}

/// A goal marker (2D or 3D).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    /// Label.
    pub name: String,
    /// Where it is.
    pub position: Vec<f64>,
}

/// Static items shared by every trajectory of a set.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Boxes (tables, shelves, obstacles).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub boxes: Vec<SceneBox>,
    /// Point sets.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub points: Vec<ScenePoints>,
    /// Goal markers.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub goals: Vec<Goal>,
}

impl Scene {
    /// Whether the scene has no item.
    pub fn is_empty(&self) -> bool {
        self.boxes.is_empty() && self.points.is_empty() && self.goals.is_empty()
    }
}

/// Resolves a media path of a set: relative to the set folder unless absolute.
pub fn media_path(set_dir: &Path, path: &str) -> PathBuf {
    let p = Path::new(path);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        set_dir.join(p)
    }
}

type Check = std::result::Result<(), String>;

fn finite_all(what: &str, xs: impl IntoIterator<Item = f64>) -> Check {
    for (i, x) in xs.into_iter().enumerate() {
        if !x.is_finite() {
            return Err(format!("{what}: value {i} is not finite"));
        }
    }
    Ok(())
}

fn same_len(what: &str, len: usize, frames: usize) -> Check {
    if len == frames {
        Ok(())
    } else {
        Err(format!("{what} has {len} frames, `t` has {frames}"))
    }
}

/// Points of one dimension, 2 or 3.
fn point_dims(what: &str, points: &[Vec<f64>]) -> std::result::Result<usize, String> {
    let d = points.first().map_or(3, Vec::len);
    if !(2..=3).contains(&d) {
        return Err(format!(
            "{what}: points must be 2D or 3D, the first has {d} values"
        ));
    }
    if let Some(i) = points.iter().position(|p| p.len() != d) {
        return Err(format!(
            "{what}: point {i} has {} values, the first has {d}",
            points[i].len()
        ));
    }
    finite_all(what, points.iter().flatten().copied())?;
    Ok(d)
}

impl GenericMotion {
    /// Duration in seconds (last time minus first).
    pub fn duration(&self) -> f64 {
        match (self.t.first(), self.t.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// Frames.
    pub fn frames(&self) -> usize {
        self.t.len()
    }

    /// Checks the motion: `t` strictly increasing and finite, every series, track and pose one
    /// entry per frame, finite values, vectors of one length, quaternions of non-zero norm.
    /// The message names the field and what is wrong. Missing media are not an error here:
    /// [`Self::drop_missing_media`] leaves them out.
    pub fn check(&self) -> Check {
        let n = self.t.len();
        if n == 0 {
            return Err("`t` has no frames".into());
        }
        finite_all("`t`", self.t.iter().copied())?;
        if let Some(i) = self.t.windows(2).position(|w| w[1] <= w[0]) {
            return Err(format!(
                "`t` must increase strictly: frame {} ({}) does not come after frame {i} ({})",
                i + 1,
                self.t[i + 1],
                self.t[i]
            ));
        }
        for (name, series) in &self.series {
            let what = format!("series `{name}`");
            same_len(&what, series.len(), n)?;
            match series {
                Series::Scalar(v) => finite_all(&what, v.iter().copied())?,
                Series::Vector(v) => {
                    let d = series.dims();
                    if d == 0 {
                        return Err(format!("{what}: vectors must not be empty"));
                    }
                    if let Some(i) = v.iter().position(|x| x.len() != d) {
                        return Err(format!(
                            "{what}: frame {i} has {} values, frame 0 has {d}",
                            v[i].len()
                        ));
                    }
                    finite_all(&what, v.iter().flatten().copied())?;
                }
            }
        }
        for (name, points) in &self.tracks {
            let what = format!("track `{name}`");
            same_len(&what, points.len(), n)?;
            point_dims(&what, points)?;
        }
        for (name, pose) in &self.poses {
            let what = format!("pose `{name}`");
            same_len(&format!("{what} position"), pose.position.len(), n)?;
            finite_all(&what, pose.position.iter().flatten().copied())?;
            if !pose.rotation.is_empty() {
                same_len(&format!("{what} rotation"), pose.rotation.len(), n)?;
                finite_all(&what, pose.rotation.iter().flatten().copied())?;
                if let Some(i) = pose
                    .rotation
                    .iter()
                    .position(|q| q.iter().map(|x| x * x).sum::<f64>() < 1e-12)
                {
                    return Err(format!("{what}: rotation {i} is not a quaternion (norm 0)"));
                }
            }
        }
        for video in &self.videos {
            if !video.start_s.is_finite() {
                return Err(format!("video `{}`: start_s is not finite", video.name));
            }
        }
        Ok(())
    }

    /// Resolves every video to the file found ([`VideoLink::locate`]) and leaves out videos and
    /// a linked recording whose files are missing, so the rest still replays; returns one line
    /// per file left out.
    pub fn drop_missing_media(&mut self, set_dir: &Path) -> Vec<String> {
        let mut missing = Vec::new();
        self.videos.retain_mut(|v| match v.locate(set_dir) {
            Some(p) => {
                v.path = p.to_string_lossy().into_owned();
                true
            }
            None => {
                let also = v
                    .source
                    .as_deref()
                    .map_or(String::new(), |s| format!(" (and so is {s})"));
                missing.push(format!(
                    "video `{}` left out: file {} is missing{also}",
                    v.name,
                    media_path(set_dir, &v.path).display()
                ));
                false
            }
        });
        if let Some(rrd) = &self.rrd {
            let p = media_path(set_dir, rrd);
            if !p.is_file() {
                missing.push(format!(
                    "linked recording left out: file {} is missing",
                    p.display()
                ));
                self.rrd = None;
            }
        }
        missing
    }
}

/// The first series of `motion` whose dimensions `dimension_names` miscounts: the series, its
/// dimensions and the names given for it.
pub fn miscounted_dimensions<'a>(
    dimension_names: &'a BTreeMap<String, Vec<String>>,
    motion: &GenericMotion,
) -> Option<(&'a str, usize, &'a [String])> {
    dimension_names.iter().find_map(|(series, names)| {
        let s = motion.series.get(series)?;
        (s.dims() != names.len() && !s.is_empty()).then_some((
            series.as_str(),
            s.dims(),
            &names[..],
        ))
    })
}

/// Checks the set-wide parts of a generic motion file: dimension names and the scene.
pub fn check_set(
    dimension_names: &BTreeMap<String, Vec<String>>,
    scene: &Scene,
    motions: &BTreeMap<String, GenericMotion>,
) -> Check {
    // An empty trajectory first: its empty series would otherwise be blamed on their shape.
    if let Some((id, _)) = motions.iter().find(|(_, m)| m.t.is_empty()) {
        return Err(format!(
            "trajectory `{id}` has no frames (its `t` is empty)"
        ));
    }
    for (id, m) in motions {
        if let Some((series, dims, names)) = miscounted_dimensions(dimension_names, m) {
            return Err(format!(
                "dimension_names of `{series}` has {} names, but trajectory `{id}`'s series has \
                 {dims} dimensions",
                names.len()
            ));
        }
    }
    for b in &scene.boxes {
        let what = format!("scene box `{}`", b.name);
        finite_all(&what, b.center.iter().chain(&b.half_size).copied())?;
        if b.half_size.iter().any(|h| *h < 0.0) {
            return Err(format!("{what}: half_size must not be negative"));
        }
    }
    for p in &scene.points {
        point_dims(&format!("scene points `{}`", p.name), &p.positions)?;
    }
    for g in &scene.goals {
        point_dims(
            &format!("scene goal `{}`", g.name),
            std::slice::from_ref(&g.position),
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motion() -> GenericMotion {
        let mut m = GenericMotion {
            t: vec![0.0, 0.1, 0.2],
            ..Default::default()
        };
        m.series
            .insert("gripper".into(), Series::Scalar(vec![0.0, 0.5, 1.0]));
        m.series.insert(
            "state".into(),
            Series::Vector(vec![vec![0.0, 1.0], vec![0.1, 1.1], vec![0.2, 1.2]]),
        );
        m.tracks.insert(
            "ee".into(),
            vec![
                vec![0.0, 0.0, 0.0],
                vec![0.1, 0.0, 0.0],
                vec![0.2, 0.0, 0.0],
            ],
        );
        m
    }

    #[test]
    fn a_good_motion_passes_and_round_trips() {
        let m = motion();
        m.check().unwrap();
        let json = serde_json::to_string(&m).unwrap();
        let back: GenericMotion = serde_json::from_str(&json).unwrap();
        assert_eq!(back, m);
        assert!((m.duration() - 0.2).abs() < 1e-12);
    }

    #[test]
    fn each_problem_is_named() {
        let dir = Path::new(".");
        let mut m = motion();
        m.t[2] = 0.1;
        assert!(m.check().unwrap_err().contains("increase strictly"));
        let mut m = motion();
        m.series
            .insert("short".into(), Series::Scalar(vec![1.0, 2.0]));
        let e = m.check().unwrap_err();
        assert!(e.contains("series `short` has 2 frames"), "{e}");
        let mut m = motion();
        if let Some(Series::Vector(v)) = m.series.get_mut("state") {
            v[1].push(3.0);
        }
        let e = m.check().unwrap_err();
        assert!(e.contains("frame 1 has 3 values"), "{e}");
        let mut m = motion();
        m.tracks.get_mut("ee").unwrap()[1][0] = f64::NAN;
        assert!(m.check().unwrap_err().contains("track `ee`"));
        let mut m = motion();
        m.videos.push(VideoLink {
            name: "cam".into(),
            path: "no/such/video.mp4".into(),
            start_s: 0.0,
            source: None,
        });
        m.check().unwrap();
        let missing = m.drop_missing_media(dir);
        assert_eq!(missing.len(), 1);
        assert!(missing[0].contains("video `cam` left out") && missing[0].contains("missing"));
        assert!(m.videos.is_empty(), "a missing video is left out");
    }

    #[test]
    fn dimension_names_must_match_the_series() {
        let motions = BTreeMap::from([("a".to_string(), motion())]);
        let names = BTreeMap::from([("state".to_string(), vec!["x".to_string()])]);
        let e = check_set(&names, &Scene::default(), &motions).unwrap_err();
        assert!(
            e.contains("has 1 names") && e.contains("2 dimensions"),
            "{e}"
        );
    }
}
