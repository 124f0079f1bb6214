//! What a trajectory's motion looks like in the terminal: flat projections of its scene and
//! path, drawn by the preview panel in braille. LunarLander: terrain, pad flags and the flight
//! path on the screen; Fetch: the gripper's path seen from the side and from above, with the
//! shelves and table; generic motion: the first point track (or pose) from above and from the
//! side, with the scene; or, without any, its first series as a chart over time.

use std::collections::BTreeMap;

use crate::dataset::generic::{GenericMotion, Scene, Series};
use crate::dataset::{Motion, MotionSet};

/// One flat view: scenery lines, the path frame by frame, and the box that holds them.
#[derive(Debug, Clone, PartialEq)]
pub struct Projection {
    /// What the axes are ("side: x, z").
    pub title: String,
    /// Horizontal range.
    pub x: [f64; 2],
    /// Vertical range.
    pub y: [f64; 2],
    /// Static lines (terrain, shelves, boxes).
    pub scenery: Vec<Vec<(f64, f64)>>,
    /// The moving point, one position per frame.
    pub path: Vec<(f64, f64)>,
    /// The body's outline per frame, where the kind has one (the lander's hull): drawn at the
    /// frame shown instead of a marker, so the final pose shows.
    pub body: Vec<Vec<(f64, f64)>>,
}

/// A trajectory's preview: its views and the time of each frame, from 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Preview {
    /// The views, side by side.
    pub projections: Vec<Projection>,
    /// Seconds of each frame since the start.
    pub times: Vec<f64>,
}

impl Preview {
    /// Duration in seconds.
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// The frame shown `t` seconds into the motion (the last once it has ended).
    pub fn frame_at(&self, t: f64) -> usize {
        self.times
            .partition_point(|&x| x <= t)
            .saturating_sub(1)
            .min(self.times.len().saturating_sub(1))
    }
}

fn rect(lo: (f64, f64), hi: (f64, f64)) -> Vec<(f64, f64)> {
    vec![
        (lo.0, lo.1),
        (hi.0, lo.1),
        (hi.0, hi.1),
        (lo.0, hi.1),
        (lo.0, lo.1),
    ]
}

/// The box around `points` and `scenery`, with a margin; never empty.
fn fit(points: &[(f64, f64)], scenery: &[Vec<(f64, f64)>]) -> ([f64; 2], [f64; 2]) {
    let mut x = [f64::INFINITY, f64::NEG_INFINITY];
    let mut y = x;
    for &(a, b) in points.iter().chain(scenery.iter().flatten()) {
        x = [x[0].min(a), x[1].max(a)];
        y = [y[0].min(b), y[1].max(b)];
    }
    if x[0] > x[1] {
        return ([-1.0, 1.0], [-1.0, 1.0]);
    }
    let pad = |r: [f64; 2]| {
        let m = ((r[1] - r[0]) * 0.06).max(1e-3);
        [r[0] - m, r[1] + m]
    };
    (pad(x), pad(y))
}

/// Projects 3D boxes onto two axes.
fn boxes(
    items: impl Iterator<Item = ([f64; 3], [f64; 3])>,
    (a, b): (usize, usize),
) -> Vec<Vec<(f64, f64)>> {
    items
        .map(|(c, h)| rect((c[a] - h[a], c[b] - h[b]), (c[a] + h[a], c[b] + h[b])))
        .collect()
}

/// The preview of one trajectory; `set` supplies a generic set's scene.
pub fn preview(motion: Motion<'_>, set: &MotionSet) -> Preview {
    match motion {
        Motion::LunarLander(m) => {
            let mut scenery = vec![m
                .terrain_x
                .iter()
                .copied()
                .zip(m.terrain_y.iter().copied())
                .collect()];
            let [x1, x2, y] = m.helipad;
            for x in [x1, x2] {
                scenery.push(vec![
                    (x, y),
                    (x, y + 0.8),
                    (x + 0.5, y + 0.65),
                    (x, y + 0.5),
                ]);
            }
            // The replay's frame, and the hull, come in screen space (y down): flipped back to
            // the world's y up.
            let [lo, hi] = crate::viz::lunar::bounds(Some(m));
            let h = crate::sim::lunar_lander::env::H;
            let body = (0..m.x.len())
                .map(|k| {
                    crate::viz::lunar::hull(m.x[k], m.y[k], m.angle[k])
                        .into_iter()
                        .map(|p| (f64::from(p[0]), h - f64::from(p[1])))
                        .collect()
                })
                .collect();
            Preview {
                projections: vec![Projection {
                    title: "screen".into(),
                    x: [f64::from(lo[0]), f64::from(hi[0])],
                    y: [h - f64::from(hi[1]), h - f64::from(lo[1])],
                    scenery,
                    path: m.x.iter().copied().zip(m.y.iter().copied()).collect(),
                    body,
                }],
                times: (0..m.x.len()).map(|k| k as f64 / m.rate_hz).collect(),
            }
        }
        Motion::Fetch(m) => {
            use crate::sim::fetch::kinematics::{forward, ArmConfig};
            let tips: Vec<[f64; 3]> = (0..m.joints.len())
                .map(|k| {
                    forward(&ArmConfig {
                        torso: m.torso[k],
                        joints: m.joints[k],
                        gripper: m.gripper[k],
                    })
                    .tip
                })
                .collect();
            let scene = crate::sim::fetch::scene::scene();
            let view = |title: &str, axes: (usize, usize)| {
                let scenery = boxes(scene.iter().map(|b| (b.center, b.half_size)), axes);
                let path: Vec<(f64, f64)> = tips.iter().map(|p| (p[axes.0], p[axes.1])).collect();
                let (x, y) = fit(&path, &scenery);
                Projection {
                    title: title.into(),
                    x,
                    y,
                    scenery,
                    path,
                    body: Vec::new(),
                }
            };
            Preview {
                projections: vec![view("side: x, z", (0, 2)), view("top: x, y", (0, 1))],
                times: (0..m.joints.len()).map(|k| k as f64 / m.rate_hz).collect(),
            }
        }
        Motion::Generic(m) => {
            let empty = BTreeMap::new();
            let (scene, names) = match set {
                MotionSet::Generic {
                    scene,
                    dimension_names,
                    ..
                } => (scene.clone(), dimension_names),
                _ => (Scene::default(), &empty),
            };
            generic(m, &scene, names)
        }
    }
}

/// `names`: the set's dimension names of vector series, by series, to title a series' first
/// dimension by its name (`action: shoulder_pan.pos`) rather than its index.
fn generic(m: &GenericMotion, scene: &Scene, names: &BTreeMap<String, Vec<String>>) -> Preview {
    let t0 = m.t.first().copied().unwrap_or(0.0);
    let times: Vec<f64> = m.t.iter().map(|t| t - t0).collect();
    let points: Option<(String, Vec<Vec<f64>>)> = m
        .tracks
        .iter()
        .next()
        .map(|(n, t)| (n.clone(), t.clone()))
        .or_else(|| {
            m.poses
                .iter()
                .next()
                .map(|(n, p)| (n.clone(), p.position.iter().map(|x| x.to_vec()).collect()))
        });
    let Some((_, points)) = points else {
        // No spatial data: the first series' first dimension over time.
        let (title, path) = match m.series.iter().next() {
            Some((name, s)) => {
                let v: Vec<f64> = (0..s.len()).map(|k| s.at(k, 0)).collect();
                let dim = match (s, names.get(name).and_then(|n| n.first())) {
                    (Series::Vector(_), Some(first)) => format!(": {first}"),
                    (Series::Vector(_), None) => " [0]".to_string(),
                    _ => String::new(),
                };
                (
                    format!("{name}{dim} over time"),
                    times.iter().copied().zip(v).collect(),
                )
            }
            None => ("no series".to_string(), Vec::new()),
        };
        let (x, y) = fit(&path, &[]);
        return Preview {
            projections: vec![Projection {
                title,
                x,
                y,
                scenery: Vec::new(),
                path,
                body: Vec::new(),
            }],
            times,
        };
    };
    let three = points.first().is_some_and(|p| p.len() == 3);
    let mut views = vec![("top: x, y", (0, 1))];
    if three {
        views.push(("side: x, z", (0, 2)));
    }
    let projections = views
        .into_iter()
        .map(|(title, axes)| {
            let mut scenery = if three {
                boxes(scene.boxes.iter().map(|b| (b.center, b.half_size)), axes)
            } else {
                Vec::new()
            };
            let at = |p: &[f64]| (p[axes.0], p.get(axes.1).copied().unwrap_or(0.0));
            for g in &scene.goals {
                let (a, b) = at(&g.position);
                let r = 0.01;
                scenery.push(vec![(a - r, b), (a + r, b)]);
                scenery.push(vec![(a, b - r), (a, b + r)]);
            }
            let path: Vec<(f64, f64)> = points.iter().map(|p| at(p)).collect();
            let (x, y) = fit(&path, &scenery);
            Projection {
                title: title.into(),
                x,
                y,
                scenery,
                path,
                body: Vec::new(),
            }
        })
        .collect();
    Preview { projections, times }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_follow_time_and_stop_at_the_end() {
        let p = Preview {
            projections: Vec::new(),
            times: vec![0.0, 0.5, 1.0],
        };
        assert_eq!(p.frame_at(0.0), 0);
        assert_eq!(p.frame_at(0.7), 1);
        assert_eq!(p.frame_at(9.0), 2);
    }

    #[test]
    fn a_series_over_time_is_titled_by_its_first_dimension_name() {
        let m = GenericMotion {
            t: vec![0.0, 0.1],
            series: BTreeMap::from([(
                "action".to_string(),
                Series::Vector(vec![vec![1.0, 2.0], vec![3.0, 4.0]]),
            )]),
            tracks: BTreeMap::new(),
            poses: BTreeMap::new(),
            videos: Vec::new(),
            rrd: None,
        };
        let names = BTreeMap::from([(
            "action".to_string(),
            vec!["shoulder_pan.pos".to_string(), "elbow.pos".to_string()],
        )]);
        let title = |names| {
            generic(&m, &Scene::default(), names).projections[0]
                .title
                .clone()
        };
        assert_eq!(title(&names), "action: shoulder_pan.pos over time");
        assert_eq!(title(&BTreeMap::new()), "action [0] over time");
    }
}
