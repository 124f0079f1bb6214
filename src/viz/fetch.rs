//! A Fetch motion as a 3D recording (paper App. G.2): our own box scene, the arm from forward
//! kinematics of the stored joints, the gripper path, and the banana.
//!
//! The motion stores the banana's centre, not its orientation. While held it lies along the
//! gripper's z axis ([`crate::sim::fetch::kinematics::gripper_rotation_for_heading`]); once let
//! go (placed or knocked out) it keeps the orientation it last had in the gripper, and before
//! the grasp it lies on the table along x.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion};
use rerun::{
    Boxes3D, FillMode, LineStrips3D, Points3D, Quaternion, RecordingStream, RecordingStreamResult,
    Scalars, ViewCoordinates,
};

use super::TIMELINE;
use crate::dataset::fetch::FetchMotion;
use crate::sim::fetch::kinematics::{forward, link_points, ArmConfig};
use crate::sim::fetch::scene::{scene, SceneBox, BANANA_SIZE};

/// The time series under `<prefix>/series/`: entity name and view title.
pub const SERIES: [(&str, &str); 2] = [
    ("gripper_height", "gripper height (m)"),
    ("gripper_speed", "gripper speed (m/s)"),
];

const BANANA: [u8; 4] = [250, 215, 60, 255];
/// Dark, so the fingers stand out against the grey table and the light shelves.
const FINGERS: [u8; 4] = [25, 25, 30, 255];

fn box_color(name: &str) -> [u8; 4] {
    match name {
        n if n.starts_with("shelf") => [170, 130, 90, 255],
        n if n.starts_with("table") => [140, 100, 70, 255],
        "base" => [80, 80, 90, 255],
        "meal_container" => [230, 120, 60, 255],
        n if n.starts_with("fruit") => [200, 70, 60, 255],
        n if n.starts_with("toy") => [80, 120, 220, 255],
        _ => [180, 180, 180, 255],
    }
}

fn f32x3(p: [f64; 3]) -> [f32; 3] {
    [p[0] as f32, p[1] as f32, p[2] as f32]
}

fn half(b: &SceneBox) -> [f32; 3] {
    f32x3(b.half_size)
}

/// The banana's orientation while held in a gripper with world-from-gripper rotation `r`
/// (row-major): its length along the gripper's z axis.
pub fn held_banana_rotation(r: &[[f64; 3]; 3]) -> Quaternion {
    let g = Matrix3::from_fn(|i, j| r[i][j]);
    let (gx, gy, gz) = (g.column(0), g.column(1), g.column(2));
    // Columns: banana x (length) = gripper z, banana y = gripper y, banana z = x × y = −gripper x.
    let m = Matrix3::from_columns(&[gz.into_owned(), gy.into_owned(), -gx.into_owned()]);
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
    Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32])
}

/// The objects worth naming in the view (shelves, table and base explain themselves). The five
/// fruits sit 11 cm apart, too close for five labels: the middle one names the row. The two toys
/// sit as close, and their two labels overlapped: one names both. Each name floats
/// [`LABEL_LIFT`] above its object, not on it: there, the meal container's label covered the
/// banana put down beside it.
/// How far above an object's top its name floats: into the empty upper part of its shelf
/// compartment (30 cm high), above anything put in front of the object.
const LABEL_LIFT: f32 = 0.12;

fn shown_name(name: &str) -> Option<String> {
    match name {
        "fruit_pear" => Some("fruit".into()),
        "toy_truck" => Some("toys".into()),
        "meal_container" => Some("meal container".into()),
        _ => None,
    }
}

/// The box (min corner, max corner) that holds the scene and every arm point of `motions`, with
/// a margin: every view of a query gets the same camera on it ([`eye`]), fixed while they play.
pub fn bounds<'a>(motions: impl IntoIterator<Item = &'a FetchMotion>) -> [[f32; 3]; 2] {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut take = |p: [f64; 3]| {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    };
    for b in scene() {
        for sign in [-1.0, 1.0] {
            take([0, 1, 2].map(|i| b.center[i] + sign * b.half_size[i]));
        }
    }
    for m in motions {
        for k in 0..m.joints.len() {
            let config = ArmConfig {
                torso: m.torso[k],
                joints: m.joints[k],
                gripper: m.gripper[k],
            };
            link_points(&config).into_iter().for_each(&mut take);
        }
    }
    let margin = 0.1;
    [
        lo.map(|v| (v - margin) as f32),
        hi.map(|v| (v + margin) as f32),
    ]
}

/// A fixed camera for the box of [`bounds`]: from behind the robot's left shoulder and above,
/// looking at the box's centre, so the shelf, the table and the arm between them all show.
pub fn eye(
    bounds: [[f32; 3]; 2],
) -> rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D {
    super::fixed_eye(bounds, [-0.75, 0.6, 0.5])
}

/// Logs one motion under `prefix`: static scene, then one frame per stored state at
/// `k / rate_hz` seconds on [`TIMELINE`]. The label (the trajectory's name) floats above the
/// box `bounds` ([`bounds`]), where it hides nothing.
pub fn log(
    rec: &RecordingStream,
    prefix: &str,
    m: &FetchMotion,
    color: [u8; 4],
    label: &str,
    bounds: [[f32; 3]; 2],
) -> RecordingStreamResult<()> {
    rec.log_static(prefix.to_string(), &ViewCoordinates::RIGHT_HAND_Z_UP())?;
    let falling = m.falling_object.as_ref();
    let boxes = scene();
    let mut moving_fruit = None;
    for b in &boxes {
        if b.name == "banana" {
            continue;
        }
        if falling.is_some_and(|f| f.name == b.name) {
            moving_fruit = Some(b);
            continue;
        }
        let fill = if b.name.starts_with("shelf") || b.name.starts_with("table_leg") {
            FillMode::MajorWireframe
        } else {
            FillMode::Solid
        };
        let boxes = Boxes3D::from_centers_and_half_sizes([f32x3(b.center)], [half(b)])
            .with_colors([box_color(&b.name)])
            .with_fill_mode(fill);
        rec.log_static(format!("{prefix}/scene/{}", b.name), &boxes)?;
        if let Some(name) = shown_name(&b.name) {
            let [x, y, z] = f32x3(b.center);
            let above = z + half(b)[2] + LABEL_LIFT;
            rec.log_static(
                format!("{prefix}/scene/{}/label", b.name),
                &Points3D::new([[x, y, above]])
                    .with_colors([box_color(&b.name)])
                    .with_radii([0.004])
                    .with_labels([name]),
            )?;
        }
    }
    // The name floats above the scene's centre.
    let [lo, hi] = bounds;
    rec.log_static(
        format!("{prefix}/scene/name"),
        &Points3D::new([[(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, hi[2]]])
            .with_colors([color])
            .with_radii([0.02])
            .with_labels([label]),
    )?;
    super::log_series_styles(rec, prefix, color, label, &SERIES)?;

    let banana_half = [
        (BANANA_SIZE[0] / 2.0) as f32,
        (BANANA_SIZE[1] / 2.0) as f32,
        (BANANA_SIZE[2] / 2.0) as f32,
    ];
    let mut banana_rotation = Quaternion::from_xyzw([0.0, 0.0, 0.0, 1.0]);
    // The path in a paler shade of the arm's colour, so the two do not merge.
    let pale = |c: u8| c + (255 - c) / 2;
    let path_color = [pale(color[0]), pale(color[1]), pale(color[2]), 200];
    let mut path: Vec<[f32; 3]> = Vec::with_capacity(m.joints.len());
    let mut last_tip: Option<[f64; 3]> = None;
    for k in 0..m.joints.len() {
        rec.set_duration_secs(TIMELINE, k as f64 / m.rate_hz);
        let config = ArmConfig {
            torso: m.torso[k],
            joints: m.joints[k],
            gripper: m.gripper[k],
        };
        let pose = forward(&config);
        let links: Vec<[f32; 3]> = link_points(&config).into_iter().map(f32x3).collect();
        rec.log(
            format!("{prefix}/arm/links"),
            &LineStrips3D::new([links.clone()])
                .with_colors([color])
                .with_radii([0.03]),
        )?;
        rec.log(
            format!("{prefix}/arm/joints"),
            &Points3D::new(links)
                .with_colors([[60, 60, 60, 255]])
                .with_radii([0.04]),
        )?;
        // Each finger: a short bar along the gripper's pointing axis through its pad.
        let ax = pose.gripper_axis(0);
        let finger = |p: [f64; 3]| {
            vec![
                f32x3([
                    p[0] - 0.04 * ax[0],
                    p[1] - 0.04 * ax[1],
                    p[2] - 0.04 * ax[2],
                ]),
                f32x3([
                    p[0] + 0.02 * ax[0],
                    p[1] + 0.02 * ax[1],
                    p[2] + 0.02 * ax[2],
                ]),
            ]
        };
        let base = |p: [f64; 3]| {
            f32x3([
                p[0] - 0.04 * ax[0],
                p[1] - 0.04 * ax[1],
                p[2] - 0.04 * ax[2],
            ])
        };
        rec.log(
            format!("{prefix}/arm/fingers"),
            &LineStrips3D::new([
                finger(pose.fingers[0]),
                finger(pose.fingers[1]),
                vec![base(pose.fingers[0]), base(pose.fingers[1])],
            ])
            .with_colors([FINGERS])
            .with_radii([0.015]),
        )?;
        path.push(f32x3(pose.tip));
        rec.log(
            format!("{prefix}/gripper_path"),
            &LineStrips3D::new([path.clone()])
                .with_colors([path_color])
                .with_radii([0.008]),
        )?;
        if m.banana_held[k] {
            banana_rotation = held_banana_rotation(&pose.gripper_rotation);
        }
        rec.log(
            format!("{prefix}/banana"),
            &Boxes3D::from_centers_and_half_sizes([f32x3(m.banana[k])], [banana_half])
                .with_quaternions([banana_rotation])
                .with_colors([BANANA])
                .with_fill_mode(FillMode::Solid),
        )?;
        if let (Some(f), Some(b)) = (falling, moving_fruit) {
            rec.log(
                format!("{prefix}/scene/{}", f.name),
                &Boxes3D::from_centers_and_half_sizes([f32x3(f.positions[k])], [half(b)])
                    .with_colors([box_color(&f.name)])
                    .with_fill_mode(FillMode::Solid),
            )?;
        }
        let speed = last_tip.map_or(0.0, |p: [f64; 3]| {
            let d: f64 = (0..3).map(|i| (pose.tip[i] - p[i]).powi(2)).sum();
            d.sqrt() * m.rate_hz
        });
        last_tip = Some(pose.tip);
        rec.log(
            format!("{prefix}/series/gripper_height"),
            &Scalars::single(pose.tip[2]),
        )?;
        rec.log(
            format!("{prefix}/series/gripper_speed"),
            &Scalars::single(speed),
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::fetch::kinematics::gripper_rotation_for_heading;

    #[test]
    fn held_banana_lies_along_the_gripper_z_axis() {
        let r = gripper_rotation_for_heading(0.3);
        let q = held_banana_rotation(&r).xyzw();
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            f64::from(q[3]),
            f64::from(q[0]),
            f64::from(q[1]),
            f64::from(q[2]),
        ));
        let along = q * nalgebra::Vector3::x();
        let gz = nalgebra::Vector3::new(r[0][2], r[1][2], r[2][2]);
        assert!((along - gz).norm() < 1e-5, "{along:?} vs {gz:?}");
    }
}
