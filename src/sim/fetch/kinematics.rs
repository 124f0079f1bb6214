//! Kinematics of a Fetch-like arm: a prismatic torso lift and seven revolute joints on a fixed
//! mobile base, with Fetch's published joint offsets, axes and limits.
//!
//! Frames: the base frame is the world frame, on the floor under the robot's centre, x forward,
//! y to the robot's left, z up. Every joint offset is expressed in the frame of the previous link,
//! and all joints have zero rest rotation, so the zero configuration is the arm stretched straight
//! forward.
//!
//! The inverse kinematics is damped least squares on the gripper position plus its full
//! orientation ([`gripper_rotation_for_heading`]: pointing horizontally along a heading, fingers
//! closing vertically), with joint limits enforced by clamping and a weak pull towards the seed
//! posture in the null space. It is deterministic: same target and seed, same answer.

use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};

/// Names of the seven arm joints, in the order of [`ArmConfig::joints`].
pub const JOINT_NAMES: [&str; 7] = [
    "shoulder_pan",
    "shoulder_lift",
    "upperarm_roll",
    "elbow_flex",
    "forearm_roll",
    "wrist_flex",
    "wrist_roll",
];

/// Where the torso lift joint sits on the base (at zero extension), metres.
pub const TORSO_OFFSET: [f64; 3] = [-0.087, 0.0, 0.377];
/// Travel of the torso lift along z, metres.
pub const TORSO_LIMITS: [f64; 2] = [0.0386, 0.386];

/// A joint's rotation axis in its own link frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    /// The axis as a unit vector.
    pub fn unit(self) -> [f64; 3] {
        match self {
            Axis::X => [1.0, 0.0, 0.0],
            Axis::Y => [0.0, 1.0, 0.0],
            Axis::Z => [0.0, 0.0, 1.0],
        }
    }
}

/// Rotation axis of each arm joint.
pub const JOINT_AXES: [Axis; 7] = [
    Axis::Z,
    Axis::Y,
    Axis::X,
    Axis::Y,
    Axis::X,
    Axis::Y,
    Axis::X,
];
/// Offset of each arm joint from the previous link (the torso link for `shoulder_pan`), metres.
pub const JOINT_OFFSETS: [[f64; 3]; 7] = [
    [0.1195, 0.0, 0.3486],
    [0.117, 0.0, 0.06],
    [0.219, 0.0, 0.0],
    [0.133, 0.0, 0.0],
    [0.197, 0.0, 0.0],
    [0.1245, 0.0, 0.0],
    [0.1385, 0.0, 0.0],
];
/// Limits of each arm joint, radians; `None` for the continuous roll joints.
pub const JOINT_LIMITS: [Option<[f64; 2]>; 7] = [
    Some([-1.606, 1.606]),
    Some([-1.221, 1.518]),
    None,
    Some([-2.251, 2.251]),
    None,
    Some([-2.16, 2.16]),
    None,
];
/// Offset of the gripper link (the grasp centre between the fingers) from the wrist roll link.
pub const GRIPPER_OFFSET: [f64; 3] = [0.1664, 0.0, 0.0];
/// Opening of each finger, metres.
pub const GRIPPER_LIMITS: [f64; 2] = [0.0, 0.05];

/// A full configuration: torso lift (m), seven arm joints (rad), finger opening (m, each).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmConfig {
    pub torso: f64,
    pub joints: [f64; 7],
    pub gripper: f64,
}

/// The ready posture the motions start and end in: torso half up, upper arm raised, elbow bent,
/// gripper horizontal and turned a little to the right (towards the table), fingers open.
pub const HOME: ArmConfig = ArmConfig {
    torso: 0.2,
    joints: [-0.5, -1.0, 0.0, 2.2, 0.0, -1.2, std::f64::consts::FRAC_PI_2],
    gripper: 0.05,
};

impl ArmConfig {
    /// All joints at zero, torso fully down, gripper closed (zero is outside the torso's travel,
    /// which is fine for forward kinematics).
    pub const ZERO: ArmConfig = ArmConfig {
        torso: 0.0,
        joints: [0.0; 7],
        gripper: 0.0,
    };

    /// This configuration with every limited joint clamped into its limits.
    pub fn clamped(&self) -> ArmConfig {
        let mut c = *self;
        c.torso = c.torso.clamp(TORSO_LIMITS[0], TORSO_LIMITS[1]);
        for (q, lim) in c.joints.iter_mut().zip(JOINT_LIMITS) {
            if let Some([lo, hi]) = lim {
                *q = q.clamp(lo, hi);
            }
        }
        c.gripper = c.gripper.clamp(GRIPPER_LIMITS[0], GRIPPER_LIMITS[1]);
        c
    }

    /// Whether every limited joint is inside its limits (with a tolerance of `eps`).
    pub fn within_limits(&self, eps: f64) -> bool {
        let inside = |q: f64, lo: f64, hi: f64| q >= lo - eps && q <= hi + eps;
        inside(self.torso, TORSO_LIMITS[0], TORSO_LIMITS[1])
            && inside(self.gripper, GRIPPER_LIMITS[0], GRIPPER_LIMITS[1])
            && self
                .joints
                .iter()
                .zip(JOINT_LIMITS)
                .all(|(&q, lim)| lim.is_none_or(|[lo, hi]| inside(q, lo, hi)))
    }
}

/// World positions of the arm for one configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmPose {
    /// Origin of the torso link (moves up with the lift).
    pub torso: [f64; 3],
    /// Origin of each arm joint, in [`JOINT_NAMES`] order.
    pub joints: [[f64; 3]; 7],
    /// World direction of each arm joint's axis.
    pub axes: [[f64; 3]; 7],
    /// The gripper tip: the gripper link origin, the grasp centre between the fingers.
    pub tip: [f64; 3],
    /// World-from-gripper rotation, row-major; its columns are the gripper's x axis (pointing
    /// direction), y axis (the direction the fingers open along) and z axis.
    pub gripper_rotation: [[f64; 3]; 3],
    /// The two finger pads, `tip ± gripper_y · opening`.
    pub fingers: [[f64; 3]; 2],
}

impl ArmPose {
    /// Column `i` of the gripper rotation (0 = pointing, 1 = finger axis, 2 = third axis).
    pub fn gripper_axis(&self, i: usize) -> [f64; 3] {
        let r = &self.gripper_rotation;
        [r[0][i], r[1][i], r[2][i]]
    }
}

/// The chain in nalgebra types, shared by forward kinematics and the Jacobian.
struct Chain {
    torso: Vector3<f64>,
    origins: [Vector3<f64>; 7],
    axes: [Vector3<f64>; 7],
    tip: Vector3<f64>,
    rotation: Rotation3<f64>,
}

fn chain(c: &ArmConfig) -> Chain {
    let torso = Vector3::from(TORSO_OFFSET) + Vector3::z() * c.torso;
    let mut p = torso;
    let mut rot = Rotation3::identity();
    let mut origins = [Vector3::zeros(); 7];
    let mut axes = [Vector3::zeros(); 7];
    for i in 0..7 {
        p += rot * Vector3::from(JOINT_OFFSETS[i]);
        let local = Vector3::from(JOINT_AXES[i].unit());
        origins[i] = p;
        axes[i] = rot * local;
        rot *= Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(local), c.joints[i]);
    }
    let tip = p + rot * Vector3::from(GRIPPER_OFFSET);
    Chain {
        torso,
        origins,
        axes,
        tip,
        rotation: rot,
    }
}

fn to_rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

/// Forward kinematics: world positions of every joint origin and the gripper tip.
pub fn forward(c: &ArmConfig) -> ArmPose {
    let ch = chain(c);
    let finger_axis = ch.rotation * Vector3::y();
    let opening = c.gripper.clamp(GRIPPER_LIMITS[0], GRIPPER_LIMITS[1]);
    ArmPose {
        torso: ch.torso.into(),
        joints: ch.origins.map(Into::into),
        axes: ch.axes.map(Into::into),
        tip: ch.tip.into(),
        gripper_rotation: to_rows(ch.rotation.matrix()),
        fingers: [
            (ch.tip + finger_axis * opening).into(),
            (ch.tip - finger_axis * opening).into(),
        ],
    }
}

/// The arm as a polyline for drawing: base origin, torso joint (at zero lift), torso link,
/// the seven joint origins, the gripper tip.
pub fn link_points(c: &ArmConfig) -> Vec<[f64; 3]> {
    let pose = forward(c);
    let mut pts = Vec::with_capacity(11);
    pts.push([0.0, 0.0, 0.0]);
    pts.push(TORSO_OFFSET);
    pts.push(pose.torso);
    pts.extend_from_slice(&pose.joints);
    pts.push(pose.tip);
    pts
}

/// Gripper orientation used for every grasp and placement: pointing horizontally along
/// `heading` (yaw about world z, 0 = straight ahead), rolled a quarter turn so the fingers close
/// vertically (the banana is pinched from above and below and lies along the gripper's z axis).
/// Row-major world-from-gripper rotation.
pub fn gripper_rotation_for_heading(heading: f64) -> [[f64; 3]; 3] {
    to_rows(heading_rotation(heading).matrix())
}

fn heading_rotation(heading: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), heading)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2)
}

/// A gripper goal: tip position and horizontal heading.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct IkTarget {
    pub position: [f64; 3],
    pub heading: f64,
}

/// Settings of the damped-least-squares solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkOptions {
    pub max_iterations: usize,
    /// Damping λ of (J Jᵀ + λ² I); keeps steps bounded near singularities.
    pub damping: f64,
    /// Metres per radian of orientation error, so position dominates.
    pub orientation_weight: f64,
    pub position_tolerance: f64,
    pub orientation_tolerance: f64,
    /// Largest change of any joint in one iteration (rad, or m for the torso).
    pub max_step: f64,
    /// Gain of the null-space pull towards the seed posture (keeps solutions near the seed,
    /// so consecutive waypoints interpolate smoothly).
    pub posture_gain: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            max_iterations: 300,
            damping: 0.03,
            orientation_weight: 0.3,
            position_tolerance: 1e-4,
            orientation_tolerance: 1e-3,
            max_step: 0.2,
            posture_gain: 0.02,
        }
    }
}

/// Result of [`solve_ik`]: the best configuration found (always within limits) and its errors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkSolution {
    pub config: ArmConfig,
    /// Distance from the tip to the target, metres.
    pub position_error: f64,
    /// Angle between the gripper orientation and the target orientation, radians.
    pub orientation_error: f64,
    pub iterations: usize,
    pub converged: bool,
}

type Q = SVector<f64, 8>;

fn to_q(c: &ArmConfig) -> Q {
    let mut q = Q::zeros();
    q[0] = c.torso;
    for i in 0..7 {
        q[i + 1] = c.joints[i];
    }
    q
}

fn from_q(q: &Q, gripper: f64) -> ArmConfig {
    let mut joints = [0.0; 7];
    for (i, j) in joints.iter_mut().enumerate() {
        *j = q[i + 1];
    }
    ArmConfig {
        torso: q[0],
        joints,
        gripper,
    }
    .clamped()
}

/// Whether variable `col` of the IK vector (0 = torso, 1..8 = arm joints) sits at a limit and
/// `dq` would push it further out.
fn pushes_past_limit(col: usize, q: f64, dq: f64) -> bool {
    let lim = if col == 0 {
        Some(TORSO_LIMITS)
    } else {
        JOINT_LIMITS[col - 1]
    };
    match lim {
        Some([lo, hi]) => (q <= lo + 1e-9 && dq < 0.0) || (q >= hi - 1e-9 && dq > 0.0),
        None => false,
    }
}

/// Position and orientation error of `c` against the target (world frame).
fn errors(
    c: &ArmConfig,
    target: &Vector3<f64>,
    goal: &Rotation3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let ch = chain(c);
    let e_pos = target - ch.tip;
    let e_rot = (goal * ch.rotation.inverse()).scaled_axis();
    (e_pos, e_rot)
}

/// Solves for a configuration putting the gripper tip at `target.position` with the orientation
/// [`gripper_rotation_for_heading`]`(target.heading)`, starting from `seed` (the gripper opening
/// is kept from the seed). Returns the best iterate seen.
pub fn solve_ik(target: &IkTarget, seed: &ArmConfig, options: &IkOptions) -> IkSolution {
    let goal_p = Vector3::from(target.position);
    let goal_r = heading_rotation(target.heading);
    let w = options.orientation_weight;
    let start = seed.clamped();
    let rest = to_q(&start);
    let mut q = rest;
    let cost = |ep: &Vector3<f64>, er: &Vector3<f64>| ep.norm() + w * er.norm();

    let (ep, er) = errors(&start, &goal_p, &goal_r);
    let mut best = (start, ep.norm(), er.norm(), cost(&ep, &er));
    let mut iterations = 0;
    let mut converged = false;
    for it in 0..options.max_iterations {
        let c = from_q(&q, seed.gripper);
        let ch = chain(&c);
        let e_pos = goal_p - ch.tip;
        let e_rot = (goal_r * ch.rotation.inverse()).scaled_axis();
        let cur = cost(&e_pos, &e_rot);
        if cur < best.3 {
            best = (c, e_pos.norm(), e_rot.norm(), cur);
        }
        iterations = it;
        if e_pos.norm() < options.position_tolerance && e_rot.norm() < options.orientation_tolerance
        {
            converged = true;
            break;
        }
        // Geometric Jacobian; the rotation rows are weighted like the error.
        let mut j = SMatrix::<f64, 6, 8>::zeros();
        j[(2, 0)] = 1.0;
        for i in 0..7 {
            let lin = ch.axes[i].cross(&(ch.tip - ch.origins[i]));
            for r in 0..3 {
                j[(r, i + 1)] = lin[r];
                j[(r + 3, i + 1)] = w * ch.axes[i][r];
            }
        }
        let mut e = SVector::<f64, 6>::zeros();
        for r in 0..3 {
            e[r] = e_pos[r];
            e[r + 3] = w * e_rot[r];
        }
        // Joints pinned at a limit and pushed outwards are frozen (their column removed) and
        // the step recomputed, so clamping does not stall the others.
        let mut frozen = [false; 8];
        let mut dq = Q::zeros();
        for _ in 0..8 {
            let mut jf = j;
            for (col, f) in frozen.iter().enumerate() {
                if *f {
                    jf.set_column(col, &SVector::<f64, 6>::zeros());
                }
            }
            let a = jf * jf.transpose()
                + SMatrix::<f64, 6, 6>::identity() * (options.damping * options.damping);
            let Some(a_inv) = a.cholesky().map(|ch| ch.inverse()) else {
                break; // cannot happen for damping > 0
            };
            let j_pinv = jf.transpose() * a_inv;
            let mut null = SMatrix::<f64, 8, 8>::identity() - j_pinv * jf;
            for (col, f) in frozen.iter().enumerate() {
                if *f {
                    null.set_row(col, &SVector::<f64, 8>::zeros().transpose());
                }
            }
            dq = j_pinv * e + null * ((rest - q) * options.posture_gain);
            let mut changed = false;
            for (col, f) in frozen.iter_mut().enumerate() {
                if !*f && pushes_past_limit(col, q[col], dq[col]) {
                    *f = true;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let largest = dq.amax();
        if largest > options.max_step {
            dq *= options.max_step / largest;
        }
        q = to_q(&from_q(&(q + dq), seed.gripper));
    }
    let c = from_q(&q, seed.gripper);
    let (ep, er) = errors(&c, &goal_p, &goal_r);
    if cost(&ep, &er) < best.3 {
        best = (c, ep.norm(), er.norm(), cost(&ep, &er));
    }
    IkSolution {
        config: best.0,
        position_error: best.1,
        orientation_error: best.2,
        iterations,
        converged,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3], eps: f64) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < eps)
    }

    #[test]
    fn zero_configuration_is_the_sum_of_offsets() {
        let pose = forward(&ArmConfig::ZERO);
        let mut p = TORSO_OFFSET;
        assert!(close(pose.torso, p, 1e-12));
        for (i, off) in JOINT_OFFSETS.iter().enumerate() {
            for k in 0..3 {
                p[k] += off[k];
            }
            assert!(close(pose.joints[i], p, 1e-12), "joint {i}");
            assert!(close(pose.axes[i], JOINT_AXES[i].unit(), 1e-12));
        }
        for k in 0..3 {
            p[k] += GRIPPER_OFFSET[k];
        }
        assert!(close(pose.tip, p, 1e-12));
        assert!(close(pose.tip, [1.1279, 0.0, 0.7856], 1e-9));
        assert!(close(pose.gripper_axis(0), [1.0, 0.0, 0.0], 1e-12));
    }

    #[test]
    fn torso_lifts_everything_and_pan_turns_about_z() {
        let mut c = ArmConfig::ZERO;
        c.torso = 0.3;
        assert!(close(forward(&c).tip, [1.1279, 0.0, 1.0856], 1e-9));
        c.joints[0] = std::f64::consts::FRAC_PI_2;
        // Pan axis passes through (-0.087 + 0.1195, 0); the rest of the arm swings to +y.
        let tip = forward(&c).tip;
        assert!(
            close(tip, [0.0325, 1.1279 - 0.0325, 1.0856], 1e-9),
            "{tip:?}"
        );
    }

    #[test]
    fn positive_shoulder_lift_points_down() {
        let mut c = ArmConfig::ZERO;
        c.joints[1] = 0.5;
        assert!(forward(&c).tip[2] < forward(&ArmConfig::ZERO).tip[2]);
    }

    #[test]
    fn link_points_run_from_base_to_tip() {
        let pts = link_points(&HOME);
        assert_eq!(pts.len(), 11);
        assert_eq!(pts[0], [0.0, 0.0, 0.0]);
        assert_eq!(pts[10], forward(&HOME).tip);
    }

    #[test]
    fn clamping_respects_limits() {
        let c = ArmConfig {
            torso: 1.0,
            joints: [9.0, -9.0, 9.0, 9.0, 9.0, -9.0, 9.0],
            gripper: -1.0,
        }
        .clamped();
        assert!(c.within_limits(0.0));
        assert_eq!(c.joints[2], 9.0); // continuous joints are left alone
    }

    #[test]
    fn ik_reaches_a_forward_target_with_the_requested_orientation() {
        let target = IkTarget {
            position: [0.7, 0.1, 0.9],
            heading: 0.0,
        };
        let sol = solve_ik(&target, &HOME, &IkOptions::default());
        // Near the elbow limit the last tenth of a millimetre can take more than the budget.
        assert!(sol.position_error < 1e-3, "{sol:?}");
        assert!(sol.orientation_error < 1e-2, "{sol:?}");
        assert!(sol.config.within_limits(1e-12));
        let pose = forward(&sol.config);
        let r = gripper_rotation_for_heading(0.0);
        for (row, want) in pose.gripper_rotation.iter().zip(r) {
            for (got, want) in row.iter().zip(want) {
                assert!((got - want).abs() < 1e-2);
            }
        }
    }

    #[test]
    fn ik_is_deterministic() {
        let target = IkTarget {
            position: [0.4, -0.6, 0.8],
            heading: -std::f64::consts::FRAC_PI_2,
        };
        let a = solve_ik(&target, &HOME, &IkOptions::default());
        let b = solve_ik(&target, &HOME, &IkOptions::default());
        assert_eq!(a, b);
    }

    #[test]
    fn unreachable_target_returns_best_effort_within_limits() {
        let target = IkTarget {
            position: [3.0, 0.0, 1.0],
            heading: 0.0,
        };
        let sol = solve_ik(&target, &HOME, &IkOptions::default());
        assert!(!sol.converged);
        assert!(sol.config.within_limits(1e-12));
        assert!(sol.position_error > 1.5);
    }
}
