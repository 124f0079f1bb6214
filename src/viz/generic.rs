//! Generic motion in Rerun: a user's own robot data ([`crate::dataset::generic`]).
//!
//! Under each trajectory's prefix: the static scene (`scene/`), each point track as its whole
//! path in a pale shade with a marker at the current time (`tracks/<name>/`), each pose as a
//! moving transform with axes and its trail (`poses/<name>`, `trails/<name>`), each series as
//! one time series per dimension (`series/<name>/<dimension>`), and each linked video as a frame
//! reference per frame, so it plays in sync with `t` (`video/<name>`), into the video file
//! embedded once per recording under [`MEDIA`]. 3D data is shown Z-up, as ROS and most robot
//! stacks write it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rerun::{
    Boxes3D, Color, LineStrips2D, LineStrips3D, Points2D, Points3D, RecordingStream,
    RecordingStreamResult, Scalars, SeriesLines, Transform3D, TransformAxes3D, ViewCoordinates,
};

use super::TIMELINE;
use crate::dataset::generic::{media_path, GenericMotion, Scene};

/// Where a recording keeps its embedded video files (`media/0`, `media/1`, …), apart from the
/// views, which show them through frame references.
pub const MEDIA: &str = "media";

/// Videos larger than this are not embedded in a recording (a note says so instead).
pub const MAX_VIDEO_BYTES: u64 = 512 * 1024 * 1024;

/// In a query, a series of up to this many dimensions (a position, a velocity) gets one plot
/// per dimension, its curves in the trajectories' colours; a longer one (a whole joint state)
/// stays one plot, each trajectory's dimensions in shades of its colour.
pub const MAX_SPLIT_DIMS: usize = 3;

/// Which spatial view a set's motion needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Space {
    /// Nothing to place in space (series and videos only).
    None,
    /// 2D tracks and scene only.
    TwoD,
    /// Some 3D track, pose or scene item.
    ThreeD,
}

/// The space the motions and the scene need.
pub fn space<'a>(motions: impl IntoIterator<Item = &'a GenericMotion>, scene: &Scene) -> Space {
    let mut space = Space::None;
    let mut see = |dims: usize| {
        space = match (space, dims) {
            (_, 3) | (Space::ThreeD, _) => Space::ThreeD,
            _ => Space::TwoD,
        }
    };
    for m in motions {
        for t in m.tracks.values() {
            see(t.first().map_or(3, Vec::len));
        }
        if !m.poses.is_empty() {
            see(3);
        }
    }
    if !scene.boxes.is_empty() {
        see(3);
    }
    for p in &scene.points {
        see(p.positions.first().map_or(3, Vec::len));
    }
    for g in &scene.goals {
        see(g.position.len());
    }
    space
}

/// The box around every track, pose and scene item (for a shared scale across a query).
pub fn bounds<'a>(
    motions: impl IntoIterator<Item = &'a GenericMotion>,
    scene: &Scene,
) -> [[f32; 3]; 2] {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    let mut add = |p: &[f64]| {
        for (i, x) in p.iter().take(3).enumerate() {
            lo[i] = lo[i].min(*x as f32);
            hi[i] = hi[i].max(*x as f32);
        }
        if p.len() == 2 {
            lo[2] = lo[2].min(0.0);
            hi[2] = hi[2].max(0.0);
        }
    };
    for m in motions {
        m.tracks.values().flatten().for_each(|p| add(p));
        m.poses
            .values()
            .flat_map(|p| &p.position)
            .for_each(|p| add(p));
    }
    for b in &scene.boxes {
        add(&[0, 1, 2].map(|i| b.center[i] - b.half_size[i]));
        add(&[0, 1, 2].map(|i| b.center[i] + b.half_size[i]));
    }
    scene
        .points
        .iter()
        .flat_map(|p| &p.positions)
        .for_each(|p| add(p));
    scene.goals.iter().for_each(|g| add(&g.position));
    if lo[0] > hi[0] {
        return [[-1.0; 3], [1.0; 3]];
    }
    // A margin, and never a flat box.
    let size = (0..3)
        .map(|i| hi[i] - lo[i])
        .fold(0.0f32, f32::max)
        .max(1e-3);
    for i in 0..3 {
        lo[i] -= 0.05 * size;
        hi[i] += 0.05 * size;
    }
    [lo, hi]
}

/// The series shown as views, in order: every series of the motions, names sorted, those
/// that only flag (every value 0 or 1, like `next.done` or `terminations`) last, so the layout's
/// few plots go to the signals.
pub fn series_names<'a>(
    motions: impl IntoIterator<Item = &'a GenericMotion> + Clone,
) -> Vec<String> {
    let mut names: Vec<String> = motions
        .clone()
        .into_iter()
        .flat_map(|m| m.series.keys().cloned())
        .collect();
    names.sort();
    names.dedup();
    let flag = |name: &String| {
        motions.clone().into_iter().all(|m| {
            m.series
                .get(name)
                .is_none_or(|s| s.values().all(|x| x == 0.0 || x == 1.0))
        })
    };
    let (flags, signals): (Vec<String>, Vec<String>) = names.into_iter().partition(flag);
    signals.into_iter().chain(flags).collect()
}

/// The name of dimension `d` of a series: from the set's names, else its index.
pub fn dimension(names: Option<&Vec<String>>, d: usize, dims: usize) -> String {
    match names.and_then(|n| n.get(d)) {
        Some(n) => n.clone(),
        None if dims == 1 => "value".into(),
        None => d.to_string(),
    }
}

/// A colour's paler shade, for a whole path behind its moving marker.
fn pale(c: [u8; 4]) -> [u8; 4] {
    let mix = |x: u8| ((u16::from(x) + 2 * 255) / 3) as u8;
    [mix(c[0]), mix(c[1]), mix(c[2]), 200]
}

/// Entity-path-safe name (Rerun splits paths at `/`).
pub fn part(name: &str) -> String {
    name.replace('/', ".")
}

/// What one trajectory's recording could not show, for the note.
#[derive(Debug, Default)]
pub struct Skipped {
    /// Videos not embedded (too large or unreadable), with why.
    pub videos: Vec<String>,
}

/// Logs one generic motion under `prefix`. `set_dir` resolves media paths; `dimension_names`
/// names the dimensions of vector series; `scene` is drawn under the prefix too, so each view
/// of a query has its own copy. `assets` holds the video files already embedded in this
/// recording, with their entities: a file that several trajectories show (LeRobot v3 keeps many
/// episodes in one) is embedded once and referenced by each.
#[allow(clippy::too_many_arguments)]
pub fn log(
    rec: &RecordingStream,
    assets: &mut BTreeMap<PathBuf, String>,
    prefix: &str,
    m: &GenericMotion,
    dimension_names: &BTreeMap<String, Vec<String>>,
    scene: &Scene,
    set_dir: &Path,
    color: [u8; 4],
    label: &str,
    box_size: f32,
    alone: bool,
) -> RecordingStreamResult<Skipped> {
    let mut skipped = Skipped::default();
    rec.log_static(prefix.to_string(), &ViewCoordinates::RIGHT_HAND_Z_UP())?;
    let grey = Color::from_unmultiplied_rgba(150, 150, 150, 255);
    // Labels only where they can be read: a query's views are small, and their labels piled
    // up. A box under other boxes (a table under cups) goes unnamed: its label, at its
    // centre, sat beside a cup and read as the cup's name.
    let holds_another = |b: &crate::dataset::generic::SceneBox| {
        scene.boxes.iter().any(|o| {
            !std::ptr::eq(o, b)
                && (0..2).all(|i| (o.center[i] - b.center[i]).abs() <= b.half_size[i])
        })
    };
    for b in &scene.boxes {
        let label = (alone && !holds_another(b)).then(|| b.name.clone());
        rec.log_static(
            format!("{prefix}/scene/{}", part(&b.name)),
            &Boxes3D::from_centers_and_half_sizes(
                [b.center.map(|x| x as f32)],
                [b.half_size.map(|x| x as f32)],
            )
            .with_colors([grey])
            .with_labels(label),
        )?;
    }
    for p in &scene.points {
        let entity = format!("{prefix}/scene/{}", part(&p.name));
        if p.positions.first().is_some_and(|x| x.len() == 2) {
            let pts = p.positions.iter().map(|x| [x[0] as f32, x[1] as f32]);
            rec.log_static(entity, &Points2D::new(pts).with_colors([grey]))?;
        } else {
            let pts = p
                .positions
                .iter()
                .map(|x| [x[0] as f32, x[1] as f32, x[2] as f32]);
            rec.log_static(entity, &Points3D::new(pts).with_colors([grey]))?;
        }
    }
    let gold = Color::from_unmultiplied_rgba(255, 193, 7, 255);
    // A goal on a labelled box (a cup's rim) needs no label of its own over the box's.
    let on_a_box = |p: &[f64]| {
        scene.boxes.iter().filter(|b| !holds_another(b)).any(|b| {
            (0..3).all(|i| {
                (p.get(i).copied().unwrap_or(0.0) - b.center[i]).abs() <= b.half_size[i] * 1.5
            })
        })
    };
    for g in &scene.goals {
        let labels = (alone && !on_a_box(&g.position)).then(|| g.name.clone());
        let entity = format!("{prefix}/scene/{}", part(&g.name));
        let radius = 0.02 * box_size;
        if g.position.len() == 2 {
            let p = [g.position[0] as f32, g.position[1] as f32];
            rec.log_static(
                entity,
                &Points2D::new([p])
                    .with_colors([gold])
                    .with_radii([radius])
                    .with_labels(labels),
            )?;
        } else {
            let p = [0, 1, 2].map(|i| g.position[i] as f32);
            rec.log_static(
                entity,
                &Points3D::new([p])
                    .with_colors([gold])
                    .with_radii([radius])
                    .with_labels(labels),
            )?;
        }
    }
    let c = Color::from_unmultiplied_rgba(color[0], color[1], color[2], color[3]);
    let p = pale(color);
    let pale = Color::from_unmultiplied_rgba(p[0], p[1], p[2], p[3]);
    for (name, track) in &m.tracks {
        let entity = format!("{prefix}/tracks/{}/path", part(name));
        if track.first().is_some_and(|x| x.len() == 2) {
            let strip: Vec<[f32; 2]> = track.iter().map(|x| [x[0] as f32, x[1] as f32]).collect();
            rec.log_static(entity, &LineStrips2D::new([strip]).with_colors([pale]))?;
        } else {
            let strip: Vec<[f32; 3]> = track
                .iter()
                .map(|x| [x[0] as f32, x[1] as f32, x[2] as f32])
                .collect();
            rec.log_static(entity, &LineStrips3D::new([strip]).with_colors([pale]))?;
        }
    }
    for (name, pose) in &m.poses {
        let strip: Vec<[f32; 3]> = pose.position.iter().map(|x| x.map(|v| v as f32)).collect();
        rec.log_static(
            format!("{prefix}/trails/{}", part(name)),
            &LineStrips3D::new([strip]).with_colors([pale]),
        )?;
        rec.log_static(
            format!("{prefix}/poses/{}", part(name)),
            &TransformAxes3D::new(0.08 * box_size),
        )?;
    }
    for (name, s) in &m.series {
        let names = dimension_names.get(name);
        let dims = s.dims();
        for d in 0..dims {
            let dim = dimension(names, d, dims);
            rec.log_static(
                format!("{prefix}/series/{}/{}", part(name), part(&dim)),
                &SeriesLines::new()
                    .with_colors([series_color(color, d, dims, alone)])
                    // Alone, the legend names dimensions; in a query, hovering names the
                    // trajectory too.
                    .with_names([if alone {
                        dim.clone()
                    } else {
                        format!("{label} {dim}")
                    }]),
            )?;
        }
    }
    let mut videos = Vec::new();
    for v in &m.videos {
        let path = media_path(set_dir, &v.path);
        let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        if size > MAX_VIDEO_BYTES {
            skipped.videos.push(format!(
                "{}: {} is {} MB, more than a recording embeds ({} MB)",
                v.name,
                path.display(),
                size / (1024 * 1024),
                MAX_VIDEO_BYTES / (1024 * 1024)
            ));
            continue;
        }
        let entity = format!("{prefix}/video/{}", part(&v.name));
        let asset_entity = match assets.get(&path) {
            Some(asset) => asset.clone(),
            None => match rerun::AssetVideo::from_file_path(&path) {
                Ok(asset) => {
                    let asset_entity = format!("{MEDIA}/{}", assets.len());
                    rec.log_static(asset_entity.clone(), &asset)?;
                    assets.insert(path, asset_entity.clone());
                    asset_entity
                }
                Err(e) => {
                    skipped
                        .videos
                        .push(format!("{}: cannot read {}: {e}", v.name, path.display()));
                    continue;
                }
            },
        };
        if !alone {
            // A query's video views have no other cue to which trajectory (and which curves)
            // they show: its label in its colour, in the frame's top left corner (pixels).
            rec.log_static(
                format!("{entity}/label"),
                &Points2D::new([[14.0, 14.0]])
                    .with_colors([c])
                    .with_radii([rerun::Radius::new_ui_points(6.0)])
                    .with_labels([label.to_string()]),
            )?;
        }
        videos.push((entity, asset_entity, v.start_s));
    }

    let t0 = m.t.first().copied().unwrap_or(0.0);
    let marker = 0.015 * box_size;
    for (k, &t) in m.t.iter().enumerate() {
        rec.set_duration_secs(TIMELINE, t - t0);
        for (name, track) in &m.tracks {
            let entity = format!("{prefix}/tracks/{}/now", part(name));
            let x = &track[k];
            if x.len() == 2 {
                rec.log(
                    entity,
                    &Points2D::new([[x[0] as f32, x[1] as f32]])
                        .with_colors([c])
                        .with_radii([marker]),
                )?;
            } else {
                rec.log(
                    entity,
                    &Points3D::new([[x[0] as f32, x[1] as f32, x[2] as f32]])
                        .with_colors([c])
                        .with_radii([marker]),
                )?;
            }
        }
        for (name, pose) in &m.poses {
            let q = pose
                .rotation
                .get(k)
                .copied()
                .unwrap_or([0.0, 0.0, 0.0, 1.0]);
            rec.log(
                format!("{prefix}/poses/{}", part(name)),
                &Transform3D::from_translation_rotation(
                    pose.position[k].map(|v| v as f32),
                    rerun::Quaternion::from_xyzw(q.map(|v| v as f32)),
                ),
            )?;
        }
        for (name, s) in &m.series {
            let names = dimension_names.get(name);
            let dims = s.dims();
            for d in 0..dims {
                rec.log(
                    format!(
                        "{prefix}/series/{}/{}",
                        part(name),
                        part(&dimension(names, d, dims))
                    ),
                    &Scalars::single(s.at(k, d)),
                )?;
            }
        }
        for (entity, asset, start) in &videos {
            rec.log(
                entity.clone(),
                &rerun::VideoFrameReference::new(rerun::components::VideoTimestamp::from_secs(
                    start + (t - t0),
                ))
                .with_video_reference(asset.clone()),
            )?;
        }
    }
    Ok(skipped)
}

/// The colour of dimension `d` of `dims`: alone in its recording, a trajectory's dimensions
/// get the palette's distinct colours (the legend names them); in a query, the trajectory's
/// colour (each dimension in its own plot, up to [`MAX_SPLIT_DIMS`]), or for longer series in
/// shades from dark to light, so the colour still says which trajectory it is.
fn series_color(color: [u8; 4], d: usize, dims: usize, alone: bool) -> Color {
    if alone && dims > 1 {
        let c = super::PALETTE[d % super::PALETTE.len()];
        return Color::from_unmultiplied_rgba(c[0], c[1], c[2], 255);
    }
    if dims <= 1 || (!alone && dims <= MAX_SPLIT_DIMS) {
        return Color::from_unmultiplied_rgba(color[0], color[1], color[2], 255);
    }
    let f = 0.45 + 0.55 * d as f32 / (dims - 1) as f32;
    let shade = |x: u8| (f32::from(x) * f + 255.0 * (1.0 - f) * 0.4).min(255.0) as u8;
    Color::from_unmultiplied_rgba(shade(color[0]), shade(color[1]), shade(color[2]), 255)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::generic::Series;

    #[test]
    fn flags_give_their_plots_to_the_signals() {
        let mut a = GenericMotion {
            t: vec![0.0, 1.0],
            ..Default::default()
        };
        a.series
            .insert("a.done".into(), Series::Scalar(vec![0.0, 1.0]));
        a.series
            .insert("b.state".into(), Series::Scalar(vec![0.0, 0.3]));
        a.series
            .insert("c.success".into(), Series::Scalar(vec![0.0, 0.0]));
        let mut b = a.clone();
        // A series that is a flag in one trajectory but not in another is a signal.
        b.series
            .insert("c.success".into(), Series::Scalar(vec![0.0, 2.0]));
        assert_eq!(series_names([&a]), ["b.state", "a.done", "c.success"]);
        assert_eq!(series_names([&a, &b]), ["b.state", "c.success", "a.done"]);
    }
}
