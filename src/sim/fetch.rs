//! A Fetch-like arm and its scene (paper App. G.2 "Fetch Trajectories").
//!
//! A kinematic re-creation, not the paper's robot: Fetch's published joint offsets, axes and
//! limits, no dynamics. The trajectory set built from these is [`crate::dataset::fetch`].
//!
//! - [`kinematics`]: forward kinematics, link polyline, damped-least-squares IK.
//! - [`scene`]: the base, table, banana, shelf unit and the objects on the shelves.

pub mod kinematics;
pub mod scene;

pub use kinematics::{forward, link_points, solve_ik, ArmConfig, ArmPose, IkTarget, JOINT_NAMES};
pub use scene::{scene, SceneBox, ShelfId};
