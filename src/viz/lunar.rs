//! A LunarLander episode as a 2D recording (paper App. G.1), drawn like Gymnasium's renderer.
//!
//! Rerun's 2D views put y downwards (image convention), so world height `y` is drawn at
//! `H − y` ([`crate::sim::lunar_lander::env::H`]); the time series carry the true values.
//! The motion stores the hull's pose and each leg's ground contact, not the legs' angles, so the
//! legs are drawn at their spring's rest angle and turn green while they touch the ground.

use rerun::{Color, LineStrips2D, Points2D, RecordingStream, RecordingStreamResult, Scalars};

use super::TIMELINE;
use crate::dataset::lunar_lander::{Ending, LunarMotion};
use crate::sim::lunar_lander::env::H;
use crate::sim::lunar_lander::env::{LANDER_POLY, LEG_AWAY, LEG_DOWN, LEG_H, LEG_W, SCALE, W};

/// The time series under `<prefix>/series/`: entity name and view title.
pub const SERIES: [(&str, &str); 3] = [
    ("altitude", "altitude above the pad (m)"),
    ("speed", "speed (m/s)"),
    ("angle", "angle (deg)"),
];

/// Rest angle of each leg relative to the hull: the joint limit its spring motor pushes to.
const LEG_REST_ANGLE: f64 = 0.4;
/// Gymnasium's flag pole height and flag size (px).
const FLAG_POLE: f64 = 50.0;

const GROUND: [u8; 4] = [200, 200, 200, 255];
const PAD: [u8; 4] = [230, 200, 60, 255];
const CONTACT: [u8; 4] = [60, 220, 90, 255];
const FLAME: [u8; 4] = [255, 140, 30, 255];
const FRAME: [u8; 4] = [90, 90, 90, 255];
/// Lighter than the frame, so the time limit's ring and note read on the dark background.
const TIME_LIMIT: [u8; 4] = [190, 190, 190, 255];

/// A point in hull coordinates (px) to the screen, for a hull at `(x, y)` turned by `angle`.
fn hull_to_screen(x: f64, y: f64, angle: f64, (px, py): (f64, f64)) -> [f32; 2] {
    let (s, c) = angle.sin_cos();
    let (lx, ly) = (px / SCALE, py / SCALE);
    screen(x + c * lx - s * ly, y + s * lx + c * ly)
}

fn screen(x: f64, y: f64) -> [f32; 2] {
    [x as f32, (H - y) as f32]
}

/// The hull outline, closed.
pub fn hull(x: f64, y: f64, angle: f64) -> Vec<[f32; 2]> {
    let mut pts: Vec<[f32; 2]> = LANDER_POLY
        .iter()
        .map(|&p| hull_to_screen(x, y, angle, p))
        .collect();
    pts.push(pts[0]);
    pts
}

/// Both legs as closed rectangles: the +x leg first, then the −x leg.
pub fn legs(x: f64, y: f64, angle: f64) -> [Vec<[f32; 2]>; 2] {
    [1.0, -1.0].map(|side: f64| {
        // The leg's centre hangs below the hull origin at the joint's rest angle.
        let rel = side * LEG_REST_ANGLE;
        let (s, c) = (angle + rel).sin_cos();
        let (ax, ay) = (side * LEG_AWAY, -LEG_DOWN);
        let (cx, cy) = (c * ax - s * ay, s * ax + c * ay);
        let corner = |u: f64, v: f64| {
            let (ux, uy) = (u * LEG_W, v * LEG_H);
            let (wx, wy) = (cx + c * ux - s * uy, cy + s * ux + c * uy);
            screen(x + wx / SCALE, y + wy / SCALE)
        };
        vec![
            corner(-1.0, -1.0),
            corner(1.0, -1.0),
            corner(1.0, 1.0),
            corner(-1.0, 1.0),
            corner(-1.0, -1.0),
        ]
    })
}

/// The flame of `engine` (1 left, 2 main, 3 right; anything else: none), as a triangle.
/// The left engine (action 1) pushes the lander left, so its exhaust leaves on the +x side.
pub fn flame(x: f64, y: f64, angle: f64, engine: u8) -> Option<Vec<[f32; 2]>> {
    let tri: [(f64, f64); 3] = match engine {
        2 => [(-5.0, -10.0), (0.0, -28.0), (5.0, -10.0)],
        1 => [(15.0, 10.0), (27.0, 14.0), (15.0, 18.0)],
        3 => [(-15.0, 10.0), (-27.0, 14.0), (-15.0, 18.0)],
        _ => return None,
    };
    let mut pts: Vec<[f32; 2]> = tri
        .iter()
        .map(|&p| hull_to_screen(x, y, angle, p))
        .collect();
    pts.push(pts[0]);
    Some(pts)
}

/// Radius of the ring drawn where an episode ended.
const END_RING: f32 = 1.2;

/// The screen-space box (min corner, max corner) a LunarLander view frames, fixed while it
/// plays: the screen of Gymnasium's renderer with a small margin, grown to hold the whole path
/// of `m` and the ring where it ended. A third of the bundled landers fly above the screen's top
/// at some point (and some end there), which Gymnasium's screen would not show; the others keep
/// the screen's frame. A position farther than ten screens away is a broken sample, not a
/// flight, and is left out, so that it cannot shrink the picture to nothing.
pub fn bounds(m: Option<&LunarMotion>) -> [[f32; 2]; 2] {
    let margin = 0.5;
    let screen_lo = [-margin as f32, -margin as f32];
    let screen_hi = [(W + margin) as f32, (H + margin) as f32];
    let far = 10.0 * W.max(H) as f32;
    let (mut lo, mut hi) = (screen_lo, screen_hi);
    let mut hold = |p: [f32; 2], room: f32| {
        if !(0..2).all(|i| p[i].is_finite() && p[i].abs() <= far) {
            return;
        }
        for i in 0..2 {
            lo[i] = lo[i].min(p[i] - room);
            hi[i] = hi[i].max(p[i] + room);
        }
    };
    let path = m.into_iter().flat_map(|m| m.x.iter().zip(&m.y));
    for p in path.clone().map(|(&x, &y)| screen(x, y)) {
        // Past the screen's edge, a position gets room for the hull (and a ring) around it.
        if (0..2).any(|i| p[i] < screen_lo[i] || p[i] > screen_hi[i]) {
            hold(p, END_RING + 0.3);
        }
    }
    if let Some((&x, &y)) = path.last() {
        hold(screen(x, y), END_RING + 0.1);
    }
    [lo, hi]
}

/// The box every view of a query frames: the smallest that holds each lander's [`bounds`], so
/// that the views keep one scale and can be compared side by side (a lander that flies above the
/// screen grows every view, not only its own).
pub fn shared_bounds<'a>(ms: impl IntoIterator<Item = Option<&'a LunarMotion>>) -> [[f32; 2]; 2] {
    ms.into_iter()
        .map(bounds)
        .reduce(|[lo, hi], [l, h]| {
            [
                [lo[0].min(l[0]), lo[1].min(l[1])],
                [hi[0].max(h[0]), hi[1].max(h[1])],
            ]
        })
        .unwrap_or_else(|| bounds(None))
}

/// A closed circle of `radius` around `(cx, cy)` in screen space.
fn ring([cx, cy]: [f32; 2], radius: f32) -> Vec<[f32; 2]> {
    (0..=24)
        .map(|i| {
            let a = i as f32 / 24.0 * std::f32::consts::TAU;
            [cx + radius * a.cos(), cy + radius * a.sin()]
        })
        .collect()
}

/// Logs one episode under `prefix`: static scene, then one frame per stored state at
/// `k / rate_hz` seconds on [`TIMELINE`], then a ring and a note where and how it ended.
/// `bounds` ([`bounds`] of `m`) is the view's extent; the label (the trajectory's name) sits in
/// its sky, at the top of the view.
pub fn log(
    rec: &RecordingStream,
    prefix: &str,
    m: &LunarMotion,
    color: [u8; 4],
    label: &str,
    bounds: [[f32; 2]; 2],
) -> RecordingStreamResult<()> {
    let terrain: Vec<[f32; 2]> = m
        .terrain_x
        .iter()
        .zip(&m.terrain_y)
        .map(|(&x, &y)| screen(x, y))
        .collect();
    rec.log_static(
        format!("{prefix}/scene/terrain"),
        &LineStrips2D::new([terrain])
            .with_colors([GROUND])
            .with_radii([0.04]),
    )?;
    let [pad_l, pad_r, pad_y] = m.helipad;
    let pole = FLAG_POLE / SCALE;
    let flags = [pad_l, pad_r].map(|fx| {
        vec![
            screen(fx, pad_y),
            screen(fx, pad_y + pole),
            screen(fx + 25.0 / SCALE, pad_y + pole - 5.0 / SCALE),
            screen(fx, pad_y + pole - 10.0 / SCALE),
        ]
    });
    rec.log_static(
        format!("{prefix}/scene/helipad"),
        &LineStrips2D::new([
            vec![screen(pad_l, pad_y), screen(pad_r, pad_y)],
            flags[0].clone(),
            flags[1].clone(),
        ])
        .with_colors([PAD])
        .with_radii([0.06, 0.03, 0.03]),
    )?;
    // The screen's edges, so a view grown past them still shows where the screen was.
    rec.log_static(
        format!("{prefix}/scene/frame"),
        &LineStrips2D::new([vec![
            [0.0, 0.0],
            [W as f32, 0.0],
            [W as f32, H as f32],
            [0.0, H as f32],
            [0.0, 0.0],
        ]])
        .with_colors([FRAME])
        .with_radii([0.02]),
    )?;
    // The name and, at the end, how it ended: in the sky, one above the other (labels are
    // centred on their point, and side by side they overlapped in a query's small views).
    let [lo, hi] = bounds;
    let centre = lo[0] + 0.5 * (hi[0] - lo[0]);
    // Labels keep their place on the screen: a box grown for a lander that flew high (and
    // shared by the query's views) moves them apart in proportion, or they would overlap.
    let sky = |offset: f32| lo[1] + offset * ((hi[1] - lo[1]) / (H as f32 + 1.0)).max(1.0);
    rec.log_static(
        format!("{prefix}/scene/name"),
        &Points2D::new([[centre, sky(1.0)]])
            .with_colors([color])
            .with_radii([0.15])
            .with_labels([label]),
    )?;
    super::log_series_styles(rec, prefix, color, label, &SERIES)?;

    let mut path: Vec<[f32; 2]> = Vec::with_capacity(m.x.len());
    for k in 0..m.x.len() {
        let (x, y, a) = (m.x[k], m.y[k], m.angle[k]);
        rec.set_duration_secs(TIMELINE, k as f64 / m.rate_hz);
        rec.log(
            format!("{prefix}/lander/body"),
            &LineStrips2D::new([hull(x, y, a)])
                .with_colors([color])
                .with_radii([0.05]),
        )?;
        let contact = [m.leg_right[k], m.leg_left[k]];
        rec.log(
            format!("{prefix}/lander/legs"),
            &LineStrips2D::new(legs(x, y, a))
                .with_colors(contact.map(|c| Color::from(if c { CONTACT } else { color })))
                .with_radii([0.04]),
        )?;
        match flame(x, y, a, m.engine[k]) {
            Some(f) => rec.log(
                format!("{prefix}/lander/flame"),
                &LineStrips2D::new([f])
                    .with_colors([FLAME])
                    .with_radii([0.05]),
            )?,
            None => rec.log(
                format!("{prefix}/lander/flame"),
                &LineStrips2D::clear_fields(),
            )?,
        }
        path.push(screen(x, y));
        rec.log(
            format!("{prefix}/path"),
            &LineStrips2D::new([path.clone()])
                .with_colors([[color[0], color[1], color[2], 140]])
                .with_radii([0.02]),
        )?;
        let speed = m.vx[k].hypot(m.vy[k]);
        for (entity, value) in [
            ("altitude", y - pad_y),
            ("speed", speed),
            ("angle", a.to_degrees()),
        ] {
            rec.log(format!("{prefix}/series/{entity}"), &Scalars::single(value))?;
        }
    }
    if let (Some((ending, at)), Some(&end)) = (m.ending(), path.last()) {
        let mark = match ending {
            Ending::LandedOnPad | Ending::LandedOffPad => CONTACT,
            Ending::Crashed | Ending::LeftScreen => FLAME,
            Ending::TimeLimit => TIME_LIMIT,
        };
        rec.log(
            format!("{prefix}/ended/ring"),
            &LineStrips2D::new([ring(end, END_RING)])
                .with_colors([mark])
                .with_radii([0.05]),
        )?;
        rec.log(
            format!("{prefix}/ended/note"),
            &Points2D::new([[centre, sky(2.8)]])
                .with_colors([mark])
                .with_radii([0.15])
                .with_labels([format!("ended: {} at {at:.1} s", ending.words())]),
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn upright_hull_is_drawn_above_its_origin() {
        let pts = hull(10.0, 5.0, 0.0);
        assert_eq!(pts.len(), LANDER_POLY.len() + 1);
        // Screen y grows downwards: the top of the hull (+17 px) has the smallest screen y.
        let top = pts.iter().map(|p| p[1]).fold(f32::MAX, f32::min);
        assert!((f64::from(top) - (H - 5.0 - 17.0 / SCALE)).abs() < 1e-5);
    }

    #[test]
    fn legs_hang_below_and_to_either_side() {
        let [right, left] = legs(10.0, 5.0, 0.0);
        let mean_x = |l: &[[f32; 2]]| l[..4].iter().map(|p| f64::from(p[0])).sum::<f64>() / 4.0;
        assert!(mean_x(&right) > 10.0 && mean_x(&left) < 10.0);
        assert!(right.iter().all(|p| f64::from(p[1]) > H - 5.0));
    }

    /// The bundled lunar_lander set's motions, by id.
    fn bundled_landers() -> std::collections::BTreeMap<String, LunarMotion> {
        let set = crate::dataset::load("lunar_lander").unwrap();
        let Some(crate::dataset::MotionSet::LunarLander { trajectories, .. }) =
            set.motion().unwrap()
        else {
            panic!("lunar_lander has LunarLander motion");
        };
        trajectories
    }

    #[test]
    fn a_view_grows_to_hold_a_lander_that_leaves_the_screen() {
        let trajectories = bundled_landers();
        let screen_box = bounds(None);
        let (mut grown, mut kept) = (0, 0);
        for m in trajectories.values() {
            let [lo, hi] = bounds(Some(m));
            // Every position of the path lies inside, and the whole ring where it ended.
            let last = screen(m.x[m.x.len() - 1], m.y[m.y.len() - 1]);
            let r = END_RING;
            assert!(
                (0..2).all(|i| lo[i] <= last[i] - r && last[i] + r <= hi[i]),
                "{last:?}"
            );
            for (&x, &y) in m.x.iter().zip(&m.y) {
                let p = screen(x, y);
                assert!(
                    (0..2).all(|i| lo[i] <= p[i] && p[i] <= hi[i]),
                    "{p:?} outside"
                );
            }
            // The screen is always framed.
            assert!((0..2).all(|i| lo[i] <= screen_box[0][i] && hi[i] >= screen_box[1][i]));
            if [lo, hi] == screen_box {
                kept += 1;
            } else {
                grown += 1;
            }
        }
        // Both kinds are in the bundled set: the frame grows only where it must.
        assert!(grown > 0 && kept > 0, "grown {grown}, kept {kept}");
        // A broken sample far away (a hand-edited motion) is not framed.
        let mut broken = trajectories.values().next().unwrap().clone();
        let before = bounds(Some(&broken));
        broken.y[1] = 1e30;
        assert_eq!(bounds(Some(&broken)), before);
    }

    #[test]
    fn the_views_of_a_query_share_the_box_of_all_its_landers() {
        let trajectories = bundled_landers();
        let screen_box = bounds(None);
        let kept = trajectories
            .values()
            .find(|m| bounds(Some(m)) == screen_box)
            .expect("a lander that stays on the screen");
        let grown = trajectories
            .values()
            .find(|m| bounds(Some(m))[0][1] < screen_box[0][1])
            .expect("a lander that flies above the screen");
        let shared = shared_bounds([Some(kept), Some(grown)]);
        // The lander that stayed on the screen is shown at the scale of the one that left it.
        assert_eq!(shared, bounds(Some(grown)));
        assert_ne!(shared, bounds(Some(kept)));
        for m in [kept, grown] {
            let [lo, hi] = bounds(Some(m));
            assert!((0..2).all(|i| shared[0][i] <= lo[i] && hi[i] <= shared[1][i]));
        }
        // A view without motion, or no view at all, keeps the screen.
        assert_eq!(shared_bounds([None, Some(kept)]), screen_box);
        assert_eq!(shared_bounds(std::iter::empty()), screen_box);
    }

    #[test]
    fn only_engines_have_flames() {
        assert!(flame(0.0, 0.0, 0.0, 0).is_none());
        for e in 1..=3 {
            assert!(flame(0.0, 0.0, 0.0, e).is_some());
        }
    }
}
