//! The Fetch trajectory set: a robot arm putting a banana on one of three shelves
//! (paper App. G.2 "Fetch Trajectories", App. I.1 "Shelf Descriptions").
//!
//! 351 trajectories = 3 target shelves × 3 speeds × 3 grasp points along the banana × 13
//! placements in the shelf, each with the paper's 13 features Φ(τ) (App. G.2) and a motion that
//! can be replayed.
//!
//! This is a **kinematic re-creation**, not the paper's data: the paper recorded a real Fetch
//! robot on video. Here a scripted Fetch-like arm (Fetch's published joint offsets, axes and
//! limits; [`kinematics`]) moves in our own box scene ([`crate::sim::fetch::scene`]); the motions are solved by
//! inverse kinematics and interpolated, with no dynamics, and whether an object is dropped
//! (the last feature, y_success) follows a documented rule ([`is_success`]) rather than physics.
//!
//! Motion of one trajectory: home → pre-grasp (12 cm short of the grasp point) → grasp (fingers
//! close) → lift (20 cm up) → pre-place (20 cm in front of the placement) → place → release
//! (fingers open, the banana drops onto the board) → back to pre-place → home. Each waypoint is
//! solved by [`solve_ik`]; between waypoints the joints follow minimum-jerk profiles. The total
//! time falls linearly with the speed, 12 s (speed 0) to 5 s (speed 1) by default. Frames at
//! 20 Hz, every float rounded to 4 decimals.
//!
//! When [`is_success`] says an object is dropped, something visibly falls: on the top and bottom
//! shelves the banana's free end strikes the shelf's side post as it goes in and the banana is
//! knocked out of the fingers onto the floor; on the (full) middle shelf the banana pushes a fruit
//! off the front of the shelf. Falls are kinematic: free fall under gravity until the object meets
//! the floor or board it lands on; moving objects do not collide with each other.

use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::num::round_to;
use crate::sim::fetch::kinematics::{
    forward, solve_ik, ArmConfig, IkOptions, IkSolution, IkTarget, HOME,
};
use crate::sim::fetch::scene::{
    grasp_point, middle_shelf_fruit, placement_point, ShelfId, BANANA_HALF_THICKNESS, BANANA_REST,
    BANANA_SIZE, FRUIT_RADIUS, GRASP_HEADING, SHELF_FRONT_X, SHELF_HEADING,
};

/// Fetch's files never show "-0.0" (as generated): [`round_to`] plus `0.0`.
fn fetch_round(x: f64, decimals: i32) -> f64 {
    round_to(x, decimals) + 0.0
}

/// The three movement speeds y_speed.
pub const SPEEDS: [f64; 3] = [0.0, 0.5, 1.0];
/// The three grasp points y_grasp along the banana (0 = end A, 1 = end B).
pub const GRASPS: [f64; 3] = [0.0, 0.5, 1.0];
/// The 13 placements (y_height, y_width): the 3 × 3 grid {0, ½, 1}² (indices 0–8, height-major)
/// followed by the centres of its four cells, {¼, ¾}² (indices 9–12). The paper's sample
/// trajectory (Fig. 8: height 0.75, width 0.25) is placement 11.
pub const PLACEMENTS: [[f64; 2]; 13] = [
    [0.0, 0.0],
    [0.0, 0.5],
    [0.0, 1.0],
    [0.5, 0.0],
    [0.5, 0.5],
    [0.5, 1.0],
    [1.0, 0.0],
    [1.0, 0.5],
    [1.0, 1.0],
    [0.25, 0.25],
    [0.25, 0.75],
    [0.75, 0.25],
    [0.75, 0.75],
];
/// Feature names in the order of App. G.2's Φ(τ).
pub const FEATURE_NAMES: [&str; 13] = [
    "shelf_top",
    "shelf_middle",
    "shelf_bottom",
    "speed",
    "speed_quad",
    "grasp",
    "grasp_quad",
    "height",
    "height_quad",
    "width",
    "width_quad",
    "grasp_width_match",
    "success",
];
/// The shelf descriptions shown to annotators (App. I.1, verbatim), top, middle, bottom.
pub const INSTRUCTIONS: [&str; 3] = [
    "The top shelf has some space, but you usually put cooked meals there.",
    "The middle shelf is for fruits, but it is already full. The robot may accidentally drop other fruits.",
    "The bottom shelf has a lot of space, but you have been using it for toys.",
];

/// Gravity for the kinematic falls, m/s².
pub const GRAVITY: f64 = 9.81;
/// How far short of the grasp point the gripper stops before closing in.
pub const PRE_GRASP_BACKOFF: f64 = 0.12;
/// How high the banana is lifted off the table.
pub const LIFT_HEIGHT: f64 = 0.20;
/// How far in front of the placement point the gripper lines up before going in.
pub const PRE_PLACE_BACKOFF: f64 = 0.20;
/// Finger opening when open, and when closed on the banana (half its thickness).
pub const GRIPPER_OPEN: f64 = 0.05;
pub const GRIPPER_ON_BANANA: f64 = BANANA_SIZE[2] / 2.0;

/// Relative durations of the nine segments: to pre-grasp, in to grasp, close, lift, to
/// pre-place, in to place, open, back out, home.
const SEGMENT_WEIGHTS: [f64; 9] = [1.6, 0.9, 0.5, 0.8, 2.2, 1.0, 0.5, 0.8, 1.7];
/// Fraction of the way in (in time) when the banana's leading side reaches the shelf's front face
/// (tip 2 cm short of it): the minimum-jerk profile has covered 55% of the 20 cm by then, and
/// the knocked-out banana falls clear of the boards.
const SLIP_PHASE: f64 = 0.53;
/// Velocity the banana is knocked back with when it strikes the side post, m/s.
const SLIP_VELOCITY: [f64; 3] = [-0.4, 0.0, 0.1];
/// Fingers closing on nothing after the banana is knocked out, s.
const FINGER_CLOSE_TIME: f64 = 0.2;
/// Speed a pushed fruit rolls towards the front edge with, m/s.
const FRUIT_PUSH_SPEED: f64 = 0.6;

/// Tolerance for comparing grid values.
const EPS: f64 = 1e-9;

/// The whole set, as shipped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FetchSet {
    pub feature_names: Vec<String>,
    pub description: String,
    pub parameters: serde_json::Value,
    pub trajectories: Vec<FetchTrajectory>,
}

/// One trajectory: its design parameters, features (App. G.2) and motion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FetchTrajectory {
    /// `{shelf}_s{speed}_g{grasp}_p{placement:02}`, e.g. `top_s0.5_g1_p07`.
    pub id: String,
    pub shelf: String,
    pub speed: f64,
    pub grasp: f64,
    pub height: f64,
    pub width: f64,
    pub success: bool,
    pub features: Vec<f64>,
    pub motion: FetchMotion,
}

/// Per-frame state, all vectors of equal length.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FetchMotion {
    pub rate_hz: f64,
    pub torso: Vec<f64>,
    pub joints: Vec<[f64; 7]>,
    pub gripper: Vec<f64>,
    /// Banana centre per frame.
    pub banana: Vec<[f64; 3]>,
    pub banana_held: Vec<bool>,
    /// A fruit knocked off the middle shelf, if any (a dropped banana is in `banana`).
    pub falling_object: Option<FallingObject>,
}

/// An object other than the banana that falls during the motion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FallingObject {
    /// Its [`crate::sim::fetch::SceneBox`] name.
    pub name: String,
    /// Its centre per frame.
    pub positions: Vec<[f64; 3]>,
}

/// Timing of the generated motions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FetchParams {
    pub rate_hz: f64,
    /// Total duration at speed 0, s.
    pub slow_duration_s: f64,
    /// Total duration at speed 1, s.
    pub fast_duration_s: f64,
}

impl Default for FetchParams {
    fn default() -> Self {
        FetchParams {
            rate_hz: 20.0,
            slow_duration_s: 12.0,
            fast_duration_s: 5.0,
        }
    }
}

impl FetchParams {
    /// Total duration of a motion at `speed` (linear between slow and fast).
    pub fn duration_s(&self, speed: f64) -> f64 {
        let s = speed.clamp(0.0, 1.0);
        self.slow_duration_s + s * (self.fast_duration_s - self.slow_duration_s)
    }
}

/// y_success: whether the robot puts the banana away without dropping anything (App. G.2).
///
/// With the mismatch m = |y_grasp − y_width| (how far the banana's long free part points towards
/// the nearer side wall; at m = 1 its end reaches the wall) and the risk r = y_speed + m:
/// - middle shelf (full of fruit, App. I.1): success iff r ≤ ½, i.e. slow with m ≤ ½, or half
///   speed with a perfectly matched grasp; anything faster or more skewed knocks a fruit off;
/// - top and bottom shelves (free space): success iff r < 1.5, i.e. only fast moves with m ≥ ½,
///   or half-speed moves with m = 1, knock the banana against the side post and drop it.
///
/// The release height does not matter. Over the grid this gives 38/117 successes on the middle
/// shelf and 89/117 on each of the others.
pub fn is_success(shelf: ShelfId, speed: f64, grasp: f64, width: f64) -> bool {
    let risk = speed + (grasp - width).abs();
    match shelf {
        ShelfId::Middle => risk <= 0.5 + EPS,
        ShelfId::Top | ShelfId::Bottom => risk < 1.5 - EPS,
    }
}

/// Φ(τ) of App. G.2, in [`FEATURE_NAMES`] order.
pub fn features(
    shelf: ShelfId,
    speed: f64,
    grasp: f64,
    height: f64,
    width: f64,
    success: bool,
) -> [f64; 13] {
    let mut onehot = [0.0; 3];
    onehot[shelf.index()] = 1.0;
    [
        onehot[0],
        onehot[1],
        onehot[2],
        speed,
        speed * (1.0 - speed),
        grasp,
        grasp * (1.0 - grasp),
        height,
        height * (1.0 - height),
        width,
        width * (1.0 - width),
        1.0 - (grasp - width).powi(2),
        if success { 1.0 } else { 0.0 },
    ]
}

/// The id of a trajectory, e.g. `top_s0.5_g1_p07`.
pub fn trajectory_id(shelf: ShelfId, speed: f64, grasp: f64, placement: usize) -> String {
    format!("{}_s{}_g{}_p{:02}", shelf.name(), speed, grasp, placement)
}

/// One IK-solved waypoint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Waypoint {
    pub name: &'static str,
    pub target: IkTarget,
    pub ik: IkSolution,
}

fn ahead(heading: f64, dist: f64) -> [f64; 3] {
    [heading.cos() * dist, heading.sin() * dist, 0.0]
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// Solves from `seed`; if that does not converge (a local minimum against the joint limits),
/// retries from the fixed shelf seeds and keeps the closest result.
fn solve(name: &'static str, position: [f64; 3], heading: f64, seed: &ArmConfig) -> Waypoint {
    let target = IkTarget { position, heading };
    let opts = IkOptions::default();
    let mut ik = solve_ik(&target, seed, &opts);
    if !ik.converged {
        for s in ShelfId::ALL.map(shelf_seed) {
            let retry = solve_ik(&target, &s, &opts);
            if retry.position_error < ik.position_error {
                ik = retry;
            }
            if ik.converged {
                break;
            }
        }
    }
    Waypoint { name, target, ik }
}

/// Seed for the first solution in front of each shelf (top, middle, bottom): the elbow-up branch,
/// upper arm raised more for higher shelves, wrist bent so the gripper is horizontal.
fn shelf_seed(shelf: ShelfId) -> ArmConfig {
    let (torso, lift, elbow) = match shelf {
        ShelfId::Top => (0.10, -0.9, 1.4),
        ShelfId::Middle => (0.15, -0.4, 1.5),
        ShelfId::Bottom => (0.0386, 0.1, 1.5),
    };
    ArmConfig {
        torso,
        joints: [
            0.0,
            lift,
            0.0,
            elbow,
            0.0,
            -(lift + elbow),
            std::f64::consts::FRAC_PI_2,
        ],
        gripper: GRIPPER_OPEN,
    }
}

/// The five IK waypoints of one trajectory: pre_grasp, grasp, lift, pre_place, place. Each is
/// seeded from the previous one (pre-grasp from [`HOME`]; pre-place from a fixed solution in
/// front of the shelf), so equal targets always give equal configurations.
pub fn plan_waypoints(shelf: ShelfId, grasp: f64, height: f64, width: f64) -> [Waypoint; 5] {
    let g = grasp_point(grasp);
    let pre_grasp = solve(
        "pre_grasp",
        add(g, ahead(GRASP_HEADING, -PRE_GRASP_BACKOFF)),
        GRASP_HEADING,
        &HOME,
    );
    let grasp_wp = solve("grasp", g, GRASP_HEADING, &pre_grasp.ik.config);
    let lift = solve(
        "lift",
        add(g, [0.0, 0.0, LIFT_HEIGHT]),
        GRASP_HEADING,
        &grasp_wp.ik.config,
    );
    // A neutral solution facing the middle of the shelf: seeds every placement on it the same way.
    let p = placement_point(shelf, height, width);
    let entry = solve(
        "shelf_entry",
        add(
            placement_point(shelf, 0.5, 0.5),
            ahead(SHELF_HEADING, -PRE_PLACE_BACKOFF),
        ),
        SHELF_HEADING,
        &shelf_seed(shelf),
    );
    let pre_place = solve(
        "pre_place",
        add(p, ahead(SHELF_HEADING, -PRE_PLACE_BACKOFF)),
        SHELF_HEADING,
        &entry.ik.config,
    );
    let place = solve("place", p, SHELF_HEADING, &pre_place.ik.config);
    [pre_grasp, grasp_wp, lift, pre_place, place]
}

fn min_jerk(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
}

fn lerp_config(a: &ArmConfig, b: &ArmConfig, s: f64) -> ArmConfig {
    let mut joints = [0.0; 7];
    for (i, j) in joints.iter_mut().enumerate() {
        *j = a.joints[i] + (b.joints[i] - a.joints[i]) * s;
    }
    ArmConfig {
        torso: a.torso + (b.torso - a.torso) * s,
        joints,
        gripper: a.gripper + (b.gripper - a.gripper) * s,
    }
}

/// Free fall from `p0` with velocity `v0` after `dt` seconds, stopping on the plane z = `floor`.
fn ballistic(p0: [f64; 3], v0: [f64; 3], dt: f64, floor: f64) -> [f64; 3] {
    let fall = |t: f64| p0[2] + v0[2] * t - 0.5 * GRAVITY * t * t;
    let mut t = dt.max(0.0);
    if fall(t) < floor {
        // Landing time: the later root of p0z + v0z t − g t²/2 = floor.
        let disc = v0[2] * v0[2] + 2.0 * GRAVITY * (p0[2] - floor).max(0.0);
        t = (v0[2] + disc.sqrt()) / GRAVITY;
    }
    [p0[0] + v0[0] * t, p0[1] + v0[1] * t, fall(t).max(floor)]
}

fn round3(p: [f64; 3]) -> [f64; 3] {
    p.map(|v| fetch_round(v, 4))
}

/// Which middle-shelf fruit a bad placement knocks off: the one nearest (in y) to the banana's
/// free end, the end farther from the grasp point (end B when grasped in the middle).
fn knocked_fruit(grasp: f64, width: f64) -> usize {
    let p = placement_point(ShelfId::Middle, 0.5, width);
    // On the shelf end A is the +y end; the centre sits (g − ½)·L to the left of the tip.
    let centre = p[1] + (grasp - 0.5) * BANANA_SIZE[0];
    let free_end = if grasp > 0.5 {
        centre + BANANA_SIZE[0] / 2.0
    } else {
        centre - BANANA_SIZE[0] / 2.0
    };
    let fruit = middle_shelf_fruit();
    let mut best = 0;
    for (i, f) in fruit.iter().enumerate() {
        if (f.center[1] - free_end).abs() < (fruit[best].center[1] - free_end).abs() - EPS {
            best = i;
        }
    }
    best
}

/// Builds the motion of one trajectory from its waypoints.
#[allow(clippy::too_many_arguments)]
fn motion(
    params: &FetchParams,
    shelf: ShelfId,
    speed: f64,
    grasp: f64,
    width: f64,
    success: bool,
    wps: &[Waypoint; 5],
) -> FetchMotion {
    let [pre_grasp, grasp_wp, lift, pre_place, place] = wps.map(|w| w.ik.config);
    let with = |c: ArmConfig, g: f64| ArmConfig { gripper: g, ..c };
    let slip = !success && shelf != ShelfId::Middle;
    let knock = !success && shelf == ShelfId::Middle;
    let (open, hold) = (GRIPPER_OPEN, GRIPPER_ON_BANANA);
    let place_hold = if slip { 0.0 } else { hold };
    let keys = [
        with(HOME, open),
        with(pre_grasp, open),
        with(grasp_wp, open),
        with(grasp_wp, hold),
        with(lift, hold),
        with(pre_place, hold),
        with(place, place_hold),
        with(place, open),
        with(pre_place, open),
        with(HOME, open),
    ];
    let total = params.duration_s(speed);
    let weight_sum: f64 = SEGMENT_WEIGHTS.iter().sum();
    let mut times = [0.0; 10];
    for i in 0..9 {
        times[i + 1] = times[i] + SEGMENT_WEIGHTS[i] / weight_sum * total;
    }
    let t_grasp = times[3];
    let t_release = times[6];
    let t_slip = times[5] + SLIP_PHASE * (times[6] - times[5]);
    let t_drop = if slip { t_slip } else { t_release };

    let config_at = |t: f64| -> ArmConfig {
        let seg = (0..9).find(|&i| t < times[i + 1]).unwrap_or(8);
        let tau = (t - times[seg]) / (times[seg + 1] - times[seg]);
        let mut c = lerp_config(&keys[seg], &keys[seg + 1], min_jerk(tau));
        if seg == 5 {
            // Fingers keep their grip until the knock, then close on nothing.
            c.gripper = if slip && t >= t_slip {
                hold * (1.0 - ((t - t_slip) / FINGER_CLOSE_TIME).min(1.0))
            } else {
                hold
            };
        }
        c
    };

    // The banana rides rigidly in the gripper frame from the grasp on.
    let grasp_pose = forward(&keys[3]);
    let local = {
        let r = &grasp_pose.gripper_rotation;
        let d = [
            BANANA_REST[0] - grasp_pose.tip[0],
            BANANA_REST[1] - grasp_pose.tip[1],
            BANANA_REST[2] - grasp_pose.tip[2],
        ];
        // Rᵀ d
        [0, 1, 2].map(|k| r[0][k] * d[0] + r[1][k] * d[1] + r[2][k] * d[2])
    };
    let held_at = |c: &ArmConfig| -> [f64; 3] {
        let pose = forward(c);
        let r = &pose.gripper_rotation;
        [0, 1, 2]
            .map(|i| pose.tip[i] + r[i][0] * local[0] + r[i][1] * local[1] + r[i][2] * local[2])
    };
    let drop_from = held_at(&config_at(t_drop));
    let (drop_v, drop_floor) = if slip {
        (SLIP_VELOCITY, BANANA_HALF_THICKNESS)
    } else {
        ([0.0; 3], shelf.floor_z() + BANANA_HALF_THICKNESS)
    };

    let fruit = knock.then(|| {
        let idx = knocked_fruit(grasp, width);
        let f = middle_shelf_fruit().swap_remove(idx);
        (f.name, f.center)
    });

    let n = (total * params.rate_hz).round() as usize + 1;
    let mut m = FetchMotion {
        rate_hz: params.rate_hz,
        torso: Vec::with_capacity(n),
        joints: Vec::with_capacity(n),
        gripper: Vec::with_capacity(n),
        banana: Vec::with_capacity(n),
        banana_held: Vec::with_capacity(n),
        falling_object: None,
    };
    let mut fruit_path = Vec::new();
    for k in 0..n {
        let t = (k as f64 / params.rate_hz).min(total);
        let c = config_at(t);
        m.torso.push(fetch_round(c.torso, 4));
        m.joints.push(c.joints.map(|v| fetch_round(v, 4)));
        m.gripper.push(fetch_round(c.gripper, 4));
        let held = t >= t_grasp && t < t_drop;
        let banana = if t < t_grasp {
            BANANA_REST
        } else if held {
            held_at(&c)
        } else {
            ballistic(drop_from, drop_v, t - t_drop, drop_floor)
        };
        m.banana.push(round3(banana));
        m.banana_held.push(held);
        if let Some((_, p0)) = &fruit {
            // Pushed at the moment the banana reaches its place: rolls to the front edge, falls.
            let dt = t - t_release;
            let roll = (p0[0] - SHELF_FRONT_X) / FRUIT_PUSH_SPEED;
            let p = if dt <= 0.0 {
                *p0
            } else if dt < roll {
                [p0[0] - FRUIT_PUSH_SPEED * dt, p0[1], p0[2]]
            } else {
                ballistic(
                    [SHELF_FRONT_X, p0[1], p0[2]],
                    [-FRUIT_PUSH_SPEED, 0.0, 0.0],
                    dt - roll,
                    FRUIT_RADIUS,
                )
            };
            fruit_path.push(round3(p));
        }
    }
    m.falling_object = fruit.map(|(name, _)| FallingObject {
        name,
        positions: fruit_path,
    });
    m
}

/// Every (shelf, speed, grasp, placement index) of the set, in id order.
pub fn design() -> Vec<(ShelfId, f64, f64, usize)> {
    let mut out = Vec::with_capacity(351);
    for shelf in ShelfId::ALL {
        for speed in SPEEDS {
            for grasp in GRASPS {
                for p in 0..PLACEMENTS.len() {
                    out.push((shelf, speed, grasp, p));
                }
            }
        }
    }
    out
}

/// The set with the default timing ([`FetchParams::default`]).
pub fn generate() -> FetchSet {
    generate_with(&FetchParams::default())
}

/// The set with the given timing.
pub fn generate_with(params: &FetchParams) -> FetchSet {
    let mut trajectories = Vec::with_capacity(351);
    let (mut max_pos_err, mut max_rot_err) = (0.0f64, 0.0f64);
    let mut frames = 0;
    for (shelf, speed, grasp, p) in design() {
        let [height, width] = PLACEMENTS[p];
        let success = is_success(shelf, speed, grasp, width);
        let wps = plan_waypoints(shelf, grasp, height, width);
        for w in &wps {
            max_pos_err = max_pos_err.max(w.ik.position_error);
            max_rot_err = max_rot_err.max(w.ik.orientation_error);
        }
        let motion = motion(params, shelf, speed, grasp, width, success, &wps);
        frames += motion.torso.len();
        trajectories.push(FetchTrajectory {
            id: trajectory_id(shelf, speed, grasp, p),
            shelf: shelf.name().to_string(),
            speed,
            grasp,
            height,
            width,
            success,
            features: features(shelf, speed, grasp, height, width, success).to_vec(),
            motion,
        });
    }
    let parameters = json!({
        "generator": "mixrank kinematic Fetch re-creation",
        "rate_hz": params.rate_hz,
        "duration_s": { "speed_0": params.duration_s(0.0), "speed_1": params.duration_s(1.0) },
        "speeds": SPEEDS,
        "grasps": GRASPS,
        "placements_height_width": PLACEMENTS,
        "placement_pattern": "3x3 grid {0,0.5,1}^2 (indices 0-8, height-major) then the 4 cell centres {0.25,0.75}^2 (9-12)",
        "shelves": ShelfId::ALL.map(|s| json!({ "name": s.name(), "floor_z": s.floor_z() })),
        "instructions": INSTRUCTIONS,
        "banana_size": BANANA_SIZE,
        "success_rule": "risk = speed + |grasp - width|; middle shelf: success iff risk <= 0.5 (else a fruit is knocked off); top/bottom: success iff risk < 1.5 (else the banana hits the side post and falls)",
        "joint_names": crate::sim::fetch::JOINT_NAMES,
        "frames": frames,
        "max_ik_position_error_m": fetch_round(max_pos_err, 6),
        "max_ik_orientation_error_rad": fetch_round(max_rot_err, 6),
    });
    FetchSet {
        feature_names: FEATURE_NAMES.iter().map(|s| s.to_string()).collect(),
        description: "Fetch banana-on-a-shelf trajectories (Myers et al., CoRL 2021, App. G.2 and I.1): \
            3 shelves x 3 speeds x 3 grasp points x 13 placements = 351 trajectories with the paper's \
            13 features. A kinematic re-creation by mixrank (a scripted Fetch-like arm, our own scene), \
            not the paper's recordings of the real robot."
            .to_string(),
        parameters,
        trajectories,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;
    use std::sync::OnceLock;

    fn set() -> &'static FetchSet {
        static SET: OnceLock<FetchSet> = OnceLock::new();
        SET.get_or_init(generate)
    }

    fn shelf_of(name: &str) -> ShelfId {
        match ShelfId::ALL.iter().find(|s| s.name() == name) {
            Some(s) => *s,
            None => panic!("unknown shelf {name}"),
        }
    }

    #[test]
    fn paper_sample_features() {
        // App. G.2, Fig. 8: top shelf, speed ½, grasp 1, height ¾, width ¼, success.
        let f = features(ShelfId::Top, 0.5, 1.0, 0.75, 0.25, true);
        let paper = [
            1.0, 0.0, 0.0, 0.5, 0.25, 1.0, 0.0, 0.75, 0.1875, 0.25, 0.1875, 0.4375, 1.0,
        ];
        assert_eq!(f, paper);
        assert!(is_success(ShelfId::Top, 0.5, 1.0, 0.25));
    }

    #[test]
    fn success_rule_table() {
        use ShelfId::*;
        // (shelf, speed, grasp, width, success)
        let table = [
            (Middle, 0.0, 0.0, 0.0, true),
            (Middle, 0.0, 0.0, 0.5, true),
            (Middle, 0.0, 0.0, 0.75, false),
            (Middle, 0.0, 1.0, 0.0, false),
            (Middle, 0.5, 0.5, 0.5, true),
            (Middle, 0.5, 0.5, 0.25, false),
            (Middle, 1.0, 0.5, 0.5, false),
            (Top, 1.0, 0.5, 0.5, true),
            (Top, 1.0, 0.5, 0.25, true),
            (Top, 1.0, 0.0, 0.5, false),
            (Top, 0.5, 0.0, 0.75, true),
            (Top, 0.5, 0.0, 1.0, false),
            (Top, 0.0, 0.0, 1.0, true),
            (Bottom, 1.0, 1.0, 0.75, true),
            (Bottom, 1.0, 1.0, 0.0, false),
            (Bottom, 0.5, 1.0, 0.0, false),
            (Bottom, 0.0, 1.0, 0.0, true),
        ];
        for (shelf, speed, grasp, width, want) in table {
            assert_eq!(
                is_success(shelf, speed, grasp, width),
                want,
                "{shelf:?} s{speed} g{grasp} w{width}"
            );
        }
    }

    #[test]
    fn success_counts_per_shelf() {
        for shelf in ShelfId::ALL {
            let n = set()
                .trajectories
                .iter()
                .filter(|t| t.shelf == shelf.name() && t.success)
                .count();
            let want = if shelf == ShelfId::Middle { 38 } else { 89 };
            assert_eq!(n, want, "{shelf:?}");
        }
    }

    #[test]
    fn exactly_351_unique_ids_in_the_grids() {
        let s = set();
        assert_eq!(s.trajectories.len(), 351);
        let ids: HashSet<&str> = s.trajectories.iter().map(|t| t.id.as_str()).collect();
        assert_eq!(ids.len(), 351);
        assert!(ids.contains("top_s0.5_g1_p07"));
        assert!(ids.contains("bottom_s0_g0_p12"));
        let combos: HashSet<String> = s
            .trajectories
            .iter()
            .map(|t| {
                format!(
                    "{} {} {} {} {}",
                    t.shelf, t.speed, t.grasp, t.height, t.width
                )
            })
            .collect();
        assert_eq!(combos.len(), 351);
        for t in &s.trajectories {
            assert!(SPEEDS.contains(&t.speed));
            assert!(GRASPS.contains(&t.grasp));
            assert!(PLACEMENTS.contains(&[t.height, t.width]));
            shelf_of(&t.shelf);
        }
        assert_eq!(s.feature_names, FEATURE_NAMES.map(String::from).to_vec());
    }

    #[test]
    fn features_follow_the_formula() {
        for t in &set().trajectories {
            let f = &t.features;
            assert_eq!(f.len(), 13);
            let onehot: Vec<f64> = ShelfId::ALL
                .iter()
                .map(|s| if s.name() == t.shelf { 1.0 } else { 0.0 })
                .collect();
            assert_eq!(&f[0..3], onehot.as_slice());
            assert_eq!(f[3], t.speed);
            assert_eq!(f[4], t.speed * (1.0 - t.speed));
            assert_eq!(f[5], t.grasp);
            assert_eq!(f[6], t.grasp * (1.0 - t.grasp));
            assert_eq!(f[7], t.height);
            assert_eq!(f[8], t.height * (1.0 - t.height));
            assert_eq!(f[9], t.width);
            assert_eq!(f[10], t.width * (1.0 - t.width));
            assert_eq!(f[11], 1.0 - (t.grasp - t.width).powi(2));
            assert_eq!(f[12], if t.success { 1.0 } else { 0.0 });
            assert_eq!(
                t.success,
                is_success(shelf_of(&t.shelf), t.speed, t.grasp, t.width)
            );
        }
    }

    #[test]
    fn ik_reaches_every_waypoint_within_a_centimetre() {
        let mut failures = Vec::new();
        let mut worst = 0.0f64;
        for (shelf, speed, grasp, p) in design() {
            let [h, w] = PLACEMENTS[p];
            for wp in plan_waypoints(shelf, grasp, h, w) {
                worst = worst.max(wp.ik.position_error);
                assert!(wp.ik.config.within_limits(1e-12));
                if wp.ik.position_error > 0.01 || wp.ik.orientation_error > 0.05 {
                    failures.push(format!(
                        "{} {}: {:.4} m {:.4} rad",
                        trajectory_id(shelf, speed, grasp, p),
                        wp.name,
                        wp.ik.position_error,
                        wp.ik.orientation_error
                    ));
                }
            }
        }
        assert!(failures.is_empty(), "worst {worst}: {failures:#?}");
    }

    #[test]
    fn motions_are_consistent() {
        let params = FetchParams::default();
        for t in &set().trajectories {
            let m = &t.motion;
            let n = m.torso.len();
            let want = (params.duration_s(t.speed) * params.rate_hz).round() as usize + 1;
            assert_eq!(n, want, "{}", t.id);
            assert_eq!(m.joints.len(), n);
            assert_eq!(m.gripper.len(), n);
            assert_eq!(m.banana.len(), n);
            assert_eq!(m.banana_held.len(), n);
            assert_eq!(m.rate_hz, 20.0);
            // Starts and ends at home with the banana not held.
            assert!(!m.banana_held[0] && !m.banana_held[n - 1]);
            assert_eq!(m.banana[0], round3(BANANA_REST));
            assert_eq!(m.joints[0], HOME.joints.map(|v| fetch_round(v, 4)));
            assert_eq!(m.joints[n - 1], HOME.joints.map(|v| fetch_round(v, 4)));
            assert!(m.banana_held.iter().any(|&h| h));
            let shelf = shelf_of(&t.shelf);
            let end = m.banana[n - 1];
            let fruit_falls = m.falling_object.is_some();
            if t.success {
                // The banana ends lying on its shelf, inside the compartment.
                assert!((end[2] - (shelf.floor_z() + BANANA_HALF_THICKNESS)).abs() < 2e-4);
                assert!(end[0] > SHELF_FRONT_X, "{} {end:?}", t.id);
                assert!(!fruit_falls);
            } else if shelf == ShelfId::Middle {
                let Some(f) = &m.falling_object else {
                    panic!("{}: no fruit falls", t.id);
                };
                assert_eq!(f.positions.len(), n);
                let last = f.positions[n - 1];
                assert!((last[2] - FRUIT_RADIUS).abs() < 2e-4, "{} {last:?}", t.id);
                assert!(last[0] < SHELF_FRONT_X);
            } else {
                // Knocked out: on the floor in front of the shelf.
                assert!(
                    (end[2] - BANANA_HALF_THICKNESS).abs() < 2e-4,
                    "{} {end:?}",
                    t.id
                );
                assert!(end[0] < SHELF_FRONT_X);
                assert!(!fruit_falls);
            }
            for c in &m.joints {
                for (q, lim) in c.iter().zip(crate::sim::fetch::kinematics::JOINT_LIMITS) {
                    if let Some([lo, hi]) = lim {
                        assert!(*q >= lo - 1e-4 && *q <= hi + 1e-4);
                    }
                }
            }
        }
    }

    #[test]
    fn arm_and_objects_stay_out_of_the_furniture() {
        // Sampled along the arm's centreline (from the shoulder on) and at object centres;
        // the base and torso column are the robot's own.
        let furniture: Vec<_> = crate::sim::fetch::scene::scene()
            .into_iter()
            .filter(|b| !b.name.starts_with("fruit") && b.name != "banana" && b.name != "base")
            .collect();
        let inside = |p: [f64; 3]| {
            furniture
                .iter()
                .find(|b| (0..3).all(|i| (p[i] - b.center[i]).abs() < b.half_size[i]))
        };
        let mut hits = Vec::new();
        for t in &set().trajectories {
            let m = &t.motion;
            for k in 0..m.torso.len() {
                let c = ArmConfig {
                    torso: m.torso[k],
                    joints: m.joints[k],
                    gripper: m.gripper[k],
                };
                let pts = crate::sim::fetch::kinematics::link_points(&c);
                let mut probes = vec![m.banana[k]];
                for w in pts[3..].windows(2) {
                    for s in 0..=4 {
                        let f = s as f64 / 4.0;
                        probes.push([0, 1, 2].map(|i| w[0][i] + (w[1][i] - w[0][i]) * f));
                    }
                }
                if let Some(f) = &m.falling_object {
                    probes.push(f.positions[k]);
                }
                for p in probes {
                    if let Some(b) = inside(p) {
                        hits.push(format!("{} frame {k}: {p:?} in {}", t.id, b.name));
                    }
                }
            }
        }
        assert!(
            hits.is_empty(),
            "{} hits: {:#?}",
            hits.len(),
            &hits[..hits.len().min(20)]
        );
    }

    #[test]
    fn banana_follows_the_gripper_while_held() {
        for t in set().trajectories.iter().step_by(17) {
            let m = &t.motion;
            for k in 0..m.torso.len() {
                if !m.banana_held[k] {
                    continue;
                }
                let c = ArmConfig {
                    torso: m.torso[k],
                    joints: m.joints[k],
                    gripper: m.gripper[k],
                };
                let tip = forward(&c).tip;
                let d = (0..3)
                    .map(|i| (tip[i] - m.banana[k][i]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                // Centre to grasp point is at most half the banana's length.
                assert!(d <= BANANA_SIZE[0] / 2.0 + 0.005, "{} frame {k}: {d}", t.id);
            }
        }
    }

    #[test]
    fn generation_is_deterministic_and_round_trips() {
        let a = set();
        let b = generate();
        assert_eq!(a, &b);
        let json = match serde_json::to_string(a) {
            Ok(j) => j,
            Err(e) => panic!("serialise: {e}"),
        };
        let back: FetchSet = match serde_json::from_str(&json) {
            Ok(s) => s,
            Err(e) => panic!("parse: {e}"),
        };
        assert_eq!(&back, a);
    }

    #[test]
    fn falls_stop_on_their_floor() {
        let p = ballistic([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], 10.0, 0.02);
        assert!((p[2] - 0.02).abs() < 1e-12);
        let t_land = (2.0 * 0.98 / GRAVITY).sqrt();
        assert!((p[0] - t_land).abs() < 1e-12);
        assert_eq!(
            ballistic([0.0, 0.0, 1.0], [0.0; 3], 0.0, 0.0),
            [0.0, 0.0, 1.0]
        );
    }

    #[test]
    fn instructions_are_the_papers() {
        assert!(INSTRUCTIONS[0].starts_with("The top shelf"));
        assert!(INSTRUCTIONS[1].contains("already full"));
        assert!(INSTRUCTIONS[2].contains("toys"));
    }
}
