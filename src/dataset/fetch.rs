//! The Fetch trajectory set: a robot arm putting a banana on one of three shelves
//! (paper App. G.2 "Fetch Trajectories", App. I.1 "Shelf Descriptions").
//!
//! 351 trajectories = 3 target shelves × 3 speeds × 3 grasp points along the banana × 13
//! placements in the shelf, each with the paper's 13 features Φ(τ) (App. G.2) and a motion that
//! can be replayed.
//!
//! This is a **kinematic re-creation**, not the paper's data: the paper recorded a real Fetch
//! robot on video. Here a scripted Fetch-like arm (Fetch's published joint offsets, axes and
//! limits; [`kinematics`]) moves in our own box scene ([`scene`]); the motions are solved by
//! inverse kinematics and interpolated, with no dynamics, and whether an object is dropped
//! (the last feature, y_success) follows a documented rule ([`is_success`]) rather than physics.
//!
//! - [`kinematics`]: forward kinematics, link polyline, damped-least-squares IK.
//! - [`scene`]: the base, table, banana, shelf unit and the objects on the shelves.
//! - [`generate`]: the design grid, features, success rule and motions.

pub mod generate;
pub mod kinematics;
pub mod scene;

pub use generate::{
    features, generate, generate_with, is_success, FallingObject, FetchMotion, FetchParams,
    FetchSet, FetchTrajectory, FEATURE_NAMES, INSTRUCTIONS, PLACEMENTS,
};
pub use kinematics::{forward, link_points, solve_ik, ArmConfig, ArmPose, IkTarget, JOINT_NAMES};
pub use scene::{scene, SceneBox, ShelfId};
