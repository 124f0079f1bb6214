//! Our own simulators, the ground floor under the bundled trajectory sets' generators.
//!
//! * [`lunar_lander`]: the LunarLander environment, Gymnasium's heuristic controller and a
//!   policy search over its constants (paper App. G.1).
//! * [`fetch`]: a Fetch-like arm's kinematics and the shelf scene (paper App. G.2).
//!
//! Nothing here knows about trajectory sets: [`crate::dataset`] calls these to generate them,
//! [`crate::viz`] draws their bodies.

pub mod fetch;
pub mod lunar_lander;
