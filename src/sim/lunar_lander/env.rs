//! The LunarLander environment (discrete actions), rebuilt from the facts in
//! `SIMULATORS.md` (Gymnasium `envs/box2d/lunar_lander.py`, LunarLander-v2/v3 without wind).
//!
//! The physics engine (`box2d-rs`, a port of Box2D 2.4.1) stays private to this file: the rest of
//! the tree only sees [`LunarLander`], [`Action`], [`Step`], [`Terrain`] and plain numbers, so the
//! engine can be swapped without touching the policies or the data-set generator.
//!
//! Determinism: every random number (terrain, initial push, engine dispersion) comes from one
//! `ChaCha8Rng` seeded in [`LunarLander::new`], and Box2D itself is deterministic, so the same
//! seed and the same actions always give the same episode on any machine and thread.

use std::cell::RefCell;
use std::rc::Rc;

use box2d_rs::b2_body::{B2body, B2bodyDef, B2bodyType, BodyPtr};
use box2d_rs::b2_contact::B2contactDynTrait;
use box2d_rs::b2_fixture::{B2filter, B2fixtureDef, FixturePtr};
use box2d_rs::b2_joint::B2JointDefEnum;
use box2d_rs::b2_math::B2vec2;
use box2d_rs::b2_world::{B2world, B2worldPtr};
use box2d_rs::b2_world_callbacks::B2contactListener;
use box2d_rs::b2rs_common::UserDataType;
use box2d_rs::joints::b2_revolute_joint::B2revoluteJointDef;
use box2d_rs::shapes::b2_edge_shape::B2edgeShape;
use box2d_rs::shapes::b2_polygon_shape::B2polygonShape;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Physics steps per second (dt = 1/FPS).
pub const FPS: f64 = 50.0;
/// Pixels per metre; every pixel constant below is divided by it.
pub const SCALE: f64 = 30.0;
/// Viewport width in metres (600 px).
pub const W: f64 = 600.0 / SCALE;
/// Viewport height in metres (400 px).
pub const H: f64 = 400.0 / SCALE;
/// Impulse scale of the main engine.
pub const MAIN_ENGINE_POWER: f64 = 13.0;
/// Impulse scale of each side engine.
pub const SIDE_ENGINE_POWER: f64 = 0.6;
/// Bound of the uniform random force applied to the lander at reset (per axis, newtons).
pub const INITIAL_RANDOM: f64 = 1000.0;
/// Main engine nozzle offset below the body origin (px).
const MAIN_ENGINE_Y_LOCATION: f64 = 4.0;
/// Side engine height above the body origin (px).
const SIDE_ENGINE_HEIGHT: f64 = 14.0;
/// Side engine lateral offset (px).
const SIDE_ENGINE_AWAY: f64 = 12.0;
/// Gymnasium uses 17 px (not SIDE_ENGINE_AWAY) for the lateral part of the side impulse point.
const SIDE_ENGINE_POINT_AWAY: f64 = 17.0;
/// Lateral distance of each leg from the body origin (px).
pub const LEG_AWAY: f64 = 20.0;
/// How far below the body origin the legs reach (px); also used by the observation.
pub const LEG_DOWN: f64 = 18.0;
/// Leg half-width (px).
pub const LEG_W: f64 = 2.0;
/// Leg half-height (px).
pub const LEG_H: f64 = 8.0;
/// Maximum torque of each leg's spring motor.
const LEG_SPRING_TORQUE: f64 = 40.0;
/// Lander hull polygon (px, before dividing by SCALE).
pub const LANDER_POLY: [(f64, f64); 6] = [
    (-14.0, 17.0),
    (-17.0, 0.0),
    (-17.0, -10.0),
    (17.0, -10.0),
    (17.0, 0.0),
    (14.0, 17.0),
];
/// Number of terrain chunks (11 x-positions, 10 edges).
pub const CHUNKS: usize = 11;
/// Episode time limit in steps (Gymnasium's TimeLimit wrapper); the no-op step done by reset
/// does not count.
pub const MAX_STEPS: usize = 1000;
/// Box2D solver iterations used by Gymnasium.
const VELOCITY_ITERATIONS: i32 = 6 * 30;
const POSITION_ITERATIONS: i32 = 2 * 30;
/// Collision categories (Gymnasium's): the ground keeps Box2D's default category 0x0001.
const LANDER_CATEGORY: u16 = 0x0010;
const LEG_CATEGORY: u16 = 0x0020;
const GROUND_MASK_ONLY: u16 = 0x0001;

/// Observation: `[x, y, vx, vy, angle, angular velocity, leg 0 contact, leg 1 contact]`, scaled
/// as in Gymnasium (x and y relative to the pad's landing point, see [`LunarLander::step`]).
pub type Obs = [f64; 8];

/// The four discrete actions, numbered as in Gymnasium.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Action {
    /// 0: do nothing.
    Noop = 0,
    /// 1: fire the left orientation engine.
    Left = 1,
    /// 2: fire the main engine.
    Main = 2,
    /// 3: fire the right orientation engine.
    Right = 3,
}

impl Action {
    /// The Gymnasium action number (0..=3).
    pub fn index(self) -> u8 {
        self as u8
    }
}

/// Result of one [`LunarLander::step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    pub obs: Obs,
    pub reward: f64,
    /// Crash (body touched the ground), out of bounds (|obs[0]| ≥ 1) or asleep (landed).
    pub terminated: bool,
    /// Time limit of [`MAX_STEPS`] steps reached without termination.
    pub truncated: bool,
}

/// The terrain of the current episode, in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Terrain {
    /// x of the 11 terrain points: `W/10 · i`.
    pub chunk_x: [f64; CHUNKS],
    /// Smoothed heights at `chunk_x`; the 10 ground edges join consecutive points.
    pub smooth_y: [f64; CHUNKS],
    /// Left edge of the helipad (`chunk_x[4]`).
    pub helipad_x1: f64,
    /// Right edge of the helipad (`chunk_x[6]`).
    pub helipad_x2: f64,
    /// Nominal pad height H/4 used by the observation (the smoothed surface is 0.99 of it).
    pub helipad_y: f64,
}

/// Which fixture a contact involves; stored as Box2D fixture user data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
enum Part {
    #[default]
    Ground,
    Lander,
    /// Gymnasium's `legs[k]` (k = 0 is the leg built with i = −1).
    Leg(usize),
}

/// Box2D user-data configuration: only fixtures carry data.
#[derive(Debug, Clone, Default)]
struct Ud;

impl UserDataType for Ud {
    type Fixture = Part;
    type Body = ();
    type Joint = ();
}

/// Gymnasium's `ContactDetector`: any contact involving the hull sets `game_over` (sticky);
/// a leg contact sets that leg's flag, cleared when the contact ends.
///
/// Gymnasium's flag is a boolean, not a count: when a leg slides across a terrain vertex it
/// begins touching the next edge before it stops touching the previous one, and the flag then
/// reads "up" although the leg is down. The observation keeps that behaviour (the heuristic and
/// the reward were tuned with it); `leg_touching` counts touching contacts and is exact.
#[derive(Debug, Default)]
struct Detector {
    game_over: bool,
    leg_contact: [bool; 2],
    leg_touching: [u32; 2],
}

/// The part a fixture belongs to. `try_borrow` because Box2D may hold a fixture borrowed while
/// it reports a contact during body destruction; a busy fixture is then simply ignored.
fn part_of(fixture: &FixturePtr<Ud>) -> Option<Part> {
    fixture.try_borrow().ok().and_then(|f| f.get_user_data())
}

impl Detector {
    fn parts(contact: &dyn B2contactDynTrait<Ud>) -> [Option<Part>; 2] {
        let base = contact.get_base();
        [
            part_of(&base.get_fixture_a()),
            part_of(&base.get_fixture_b()),
        ]
    }
}

impl B2contactListener<Ud> for Detector {
    fn begin_contact(&mut self, contact: &mut dyn B2contactDynTrait<Ud>) {
        for part in Self::parts(contact).into_iter().flatten() {
            match part {
                Part::Lander => self.game_over = true,
                Part::Leg(k) => {
                    self.leg_contact[k] = true;
                    self.leg_touching[k] += 1;
                }
                Part::Ground => {}
            }
        }
    }

    fn end_contact(&mut self, contact: &mut dyn B2contactDynTrait<Ud>) {
        for part in Self::parts(contact).into_iter().flatten() {
            if let Part::Leg(k) = part {
                self.leg_contact[k] = false;
                self.leg_touching[k] = self.leg_touching[k].saturating_sub(1);
            }
        }
    }
}

/// One episode's Box2D world. Bodies are destroyed explicitly on drop, because the box2d-rs
/// object graph (bodies ↔ joints ↔ contacts) is made of `Rc`s that would otherwise leak.
struct Sim {
    world: B2worldPtr<Ud>,
    detector: Rc<RefCell<Detector>>,
    ground: BodyPtr<Ud>,
    lander: BodyPtr<Ud>,
    legs: [BodyPtr<Ud>; 2],
    terrain: Terrain,
}

impl Drop for Sim {
    fn drop(&mut self) {
        // Destroying a body also destroys its joints, contacts and fixtures.
        if let Ok(mut world) = self.world.try_borrow_mut() {
            for body in [&self.legs[0], &self.legs[1], &self.lander, &self.ground] {
                world.destroy_body(body.clone());
            }
        }
    }
}

fn v2(x: f64, y: f64) -> B2vec2 {
    B2vec2::new(x as f32, y as f32)
}

/// A fixture definition with the given shape and material.
fn fixture_def(
    shape: Rc<RefCell<dyn box2d_rs::b2_shape::B2shapeDynTrait>>,
    part: Part,
    density: f64,
    friction: f64,
    filter: Option<B2filter>,
) -> B2fixtureDef<Ud> {
    let mut def = B2fixtureDef::<Ud> {
        shape: Some(shape),
        user_data: Some(part),
        density: density as f32,
        friction: friction as f32,
        restitution: 0.0,
        ..Default::default()
    };
    if let Some(filter) = filter {
        def.filter = filter;
    }
    def
}

impl Sim {
    /// Builds a new episode: terrain (12 heights), then the initial push (x then y).
    fn build(rng: &mut ChaCha8Rng) -> Sim {
        let world = B2world::<Ud>::new(v2(0.0, -10.0));
        let detector = Rc::new(RefCell::new(Detector::default()));
        world.borrow_mut().set_contact_listener(detector.clone());

        // Terrain: 12 raw heights, the pad flattens indices 3..=7, then a 3-point smoothing
        // whose left neighbour of index 0 wraps to the last height (Python's height[-1]).
        let mut height = [0.0f64; CHUNKS + 1];
        for h in height.iter_mut() {
            *h = rng.gen_range(0.0..H / 2.0);
        }
        let helipad_y = H / 4.0;
        let mut chunk_x = [0.0f64; CHUNKS];
        for (i, x) in chunk_x.iter_mut().enumerate() {
            *x = W / (CHUNKS - 1) as f64 * i as f64;
        }
        for h in height.iter_mut().take(CHUNKS / 2 + 3).skip(CHUNKS / 2 - 2) {
            *h = helipad_y;
        }
        let mut smooth_y = [0.0f64; CHUNKS];
        for (i, y) in smooth_y.iter_mut().enumerate() {
            let left = if i == 0 {
                height[CHUNKS]
            } else {
                height[i - 1]
            };
            *y = 0.33 * (left + height[i] + height[i + 1]);
        }
        let terrain = Terrain {
            chunk_x,
            smooth_y,
            helipad_x1: chunk_x[CHUNKS / 2 - 1],
            helipad_x2: chunk_x[CHUNKS / 2 + 1],
            helipad_y,
        };

        let ground = B2world::create_body(
            world.clone(),
            &B2bodyDef {
                body_type: B2bodyType::B2StaticBody,
                ..Default::default()
            },
        );
        let mut edges = vec![((0.0, 0.0), (W, 0.0))];
        for i in 0..CHUNKS - 1 {
            edges.push(((chunk_x[i], smooth_y[i]), (chunk_x[i + 1], smooth_y[i + 1])));
        }
        for ((x1, y1), (x2, y2)) in edges {
            let mut edge = B2edgeShape::default();
            edge.set_two_sided(v2(x1, y1), v2(x2, y2));
            let def = fixture_def(Rc::new(RefCell::new(edge)), Part::Ground, 0.0, 0.1, None);
            B2body::create_fixture(ground.clone(), &def);
        }

        let start = (W / 2.0, H);
        let lander = B2world::create_body(
            world.clone(),
            &B2bodyDef {
                body_type: B2bodyType::B2DynamicBody,
                position: v2(start.0, start.1),
                angle: 0.0,
                ..Default::default()
            },
        );
        let mut hull = B2polygonShape::default();
        let points: Vec<B2vec2> = LANDER_POLY
            .iter()
            .map(|&(x, y)| v2(x / SCALE, y / SCALE))
            .collect();
        hull.set(&points);
        let hull_filter = B2filter {
            category_bits: LANDER_CATEGORY,
            mask_bits: GROUND_MASK_ONLY,
            group_index: 0,
        };
        let def = fixture_def(
            Rc::new(RefCell::new(hull)),
            Part::Lander,
            5.0,
            0.1,
            Some(hull_filter),
        );
        B2body::create_fixture(lander.clone(), &def);
        let fx = rng.gen_range(-INITIAL_RANDOM..INITIAL_RANDOM);
        let fy = rng.gen_range(-INITIAL_RANDOM..INITIAL_RANDOM);
        lander.borrow_mut().apply_force_to_center(v2(fx, fy), true);

        // Legs: k = 0 ↔ i = −1 (placed on the +x side), k = 1 ↔ i = +1 (on the −x side).
        let make_leg = |k: usize| -> BodyPtr<Ud> {
            let i = if k == 0 { -1.0 } else { 1.0 };
            let leg = B2world::create_body(
                world.clone(),
                &B2bodyDef {
                    body_type: B2bodyType::B2DynamicBody,
                    position: v2(start.0 - i * LEG_AWAY / SCALE, start.1),
                    angle: (i * 0.05) as f32,
                    ..Default::default()
                },
            );
            let mut shape = B2polygonShape::default();
            shape.set_as_box((LEG_W / SCALE) as f32, (LEG_H / SCALE) as f32);
            let leg_filter = B2filter {
                category_bits: LEG_CATEGORY,
                mask_bits: GROUND_MASK_ONLY,
                group_index: 0,
            };
            let def = fixture_def(
                Rc::new(RefCell::new(shape)),
                Part::Leg(k),
                1.0,
                0.2,
                Some(leg_filter),
            );
            B2body::create_fixture(leg.clone(), &def);

            let mut joint = B2revoluteJointDef::<Ud>::default();
            joint.base.body_a = Some(lander.clone());
            joint.base.body_b = Some(leg.clone());
            joint.local_anchor_a = v2(0.0, 0.0);
            joint.local_anchor_b = v2(i * LEG_AWAY / SCALE, LEG_DOWN / SCALE);
            joint.enable_motor = true;
            joint.enable_limit = true;
            joint.max_motor_torque = LEG_SPRING_TORQUE as f32;
            joint.motor_speed = (0.3 * i) as f32;
            // The legs start at ±0.05 rad, outside these limits; the solver pushes them in.
            let (lower, upper) = if k == 0 { (0.4, 0.9) } else { (-0.9, -0.4) };
            joint.lower_angle = lower;
            joint.upper_angle = upper;
            world
                .borrow_mut()
                .create_joint(&B2JointDefEnum::RevoluteJoint(joint));
            leg
        };
        let legs = [make_leg(0), make_leg(1)];

        Sim {
            world,
            detector,
            ground,
            lander,
            legs,
            terrain,
        }
    }
}

/// The LunarLander environment. See the module docs and `SIMULATORS.md`.
pub struct LunarLander {
    rng: ChaCha8Rng,
    sim: Sim,
    prev_shaping: Option<f64>,
    steps: usize,
    last_obs: Obs,
}

impl LunarLander {
    /// A new environment whose random numbers all come from `seed`. It already holds an
    /// episode (built as by [`LunarLander::reset`]) so that every accessor is valid; call
    /// `reset` to start the episode you use (it draws a fresh terrain).
    pub fn new(seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let sim = Sim::build(&mut rng);
        let mut env = LunarLander {
            rng,
            sim,
            prev_shaping: None,
            steps: 0,
            last_obs: [0.0; 8],
        };
        env.last_obs = env.physics_step(Action::Noop).obs;
        env
    }

    /// Starts a new episode (new terrain and initial push) and returns the observation after
    /// one no-op step, as Gymnasium does. That step neither counts towards the time limit nor
    /// towards the return, but it sets the reward shaping baseline.
    pub fn reset(&mut self) -> Obs {
        // Drop the old world first (destroys its bodies) so that only one exists at a time.
        self.sim = Sim::build(&mut self.rng);
        self.prev_shaping = None;
        self.steps = 0;
        self.last_obs = self.physics_step(Action::Noop).obs;
        self.last_obs
    }

    /// Advances the episode by 1/50 s. Stepping after `terminated`/`truncated` keeps
    /// simulating (and keeps reporting the flags); callers should reset instead.
    pub fn step(&mut self, action: Action) -> Step {
        self.steps += 1;
        let mut out = self.physics_step(action);
        out.truncated = !out.terminated && self.steps >= MAX_STEPS;
        self.last_obs = out.obs;
        out
    }

    /// Engine impulses, one Box2D step, observation, reward and termination.
    fn physics_step(&mut self, action: Action) -> Step {
        // Two dispersion draws every step, whatever the action (keeps the random stream
        // independent of the policy's choices).
        let d0 = self.rng.gen_range(-1.0..1.0) / SCALE;
        let d1 = self.rng.gen_range(-1.0..1.0) / SCALE;
        {
            let mut lander = self.sim.lander.borrow_mut();
            let angle = f64::from(lander.get_angle());
            let pos = lander.get_position();
            let (px, py) = (f64::from(pos.x), f64::from(pos.y));
            let tip = (angle.sin(), angle.cos());
            let side = (-tip.1, tip.0);
            match action {
                Action::Main => {
                    let reach = MAIN_ENGINE_Y_LOCATION / SCALE + 2.0 * d0;
                    let ox = tip.0 * reach + side.0 * d1;
                    let oy = -tip.1 * reach - side.1 * d1;
                    lander.apply_linear_impulse(
                        v2(-ox * MAIN_ENGINE_POWER, -oy * MAIN_ENGINE_POWER),
                        v2(px + ox, py + oy),
                        true,
                    );
                }
                Action::Left | Action::Right => {
                    let dir = f64::from(action.index()) - 2.0;
                    let lateral = 3.0 * d1 + dir * SIDE_ENGINE_AWAY / SCALE;
                    let ox = tip.0 * d0 + side.0 * lateral;
                    let oy = -tip.1 * d0 - side.1 * lateral;
                    let point = v2(
                        px + ox - tip.0 * SIDE_ENGINE_POINT_AWAY / SCALE,
                        py + oy + tip.1 * SIDE_ENGINE_HEIGHT / SCALE,
                    );
                    lander.apply_linear_impulse(
                        v2(-ox * SIDE_ENGINE_POWER, -oy * SIDE_ENGINE_POWER),
                        point,
                        true,
                    );
                }
                Action::Noop => {}
            }
        }

        self.sim.world.borrow_mut().step(
            (1.0 / FPS) as f32,
            VELOCITY_ITERATIONS,
            POSITION_ITERATIONS,
        );

        let (game_over, legs) = {
            let d = self.sim.detector.borrow();
            (d.game_over, d.leg_contact)
        };
        let (pos, vel, angle, omega, awake) = {
            let l = self.sim.lander.borrow();
            (
                l.get_position(),
                l.get_linear_velocity(),
                f64::from(l.get_angle()),
                f64::from(l.get_angular_velocity()),
                l.is_awake(),
            )
        };
        let t = &self.sim.terrain;
        let obs: Obs = [
            (f64::from(pos.x) - W / 2.0) / (W / 2.0),
            (f64::from(pos.y) - (t.helipad_y + LEG_DOWN / SCALE)) / (H / 2.0),
            f64::from(vel.x) * (W / 2.0) / FPS,
            f64::from(vel.y) * (H / 2.0) / FPS,
            angle,
            20.0 * omega / FPS,
            if legs[0] { 1.0 } else { 0.0 },
            if legs[1] { 1.0 } else { 0.0 },
        ];

        let shaping =
            -100.0 * obs[0].hypot(obs[1]) - 100.0 * obs[2].hypot(obs[3]) - 100.0 * obs[4].abs()
                + 10.0 * obs[6]
                + 10.0 * obs[7];
        let mut reward = match self.prev_shaping {
            Some(prev) => shaping - prev,
            None => 0.0,
        };
        self.prev_shaping = Some(shaping);
        reward -= match action {
            Action::Main => 0.30,
            Action::Left | Action::Right => 0.03,
            Action::Noop => 0.0,
        };

        let mut terminated = false;
        if game_over || obs[0].abs() >= 1.0 {
            terminated = true;
            reward = -100.0;
        } else if !awake {
            terminated = true;
            reward = 100.0;
        }
        Step {
            obs,
            reward,
            terminated,
            truncated: false,
        }
    }

    /// The latest observation.
    pub fn obs(&self) -> Obs {
        self.last_obs
    }

    /// Steps taken since the last reset (the reset's no-op step excluded).
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Lander body origin (x, y) in metres.
    pub fn position(&self) -> [f64; 2] {
        let p = self.sim.lander.borrow().get_position();
        [f64::from(p.x), f64::from(p.y)]
    }

    /// Lander angle in radians (anticlockwise positive, unwrapped).
    pub fn angle(&self) -> f64 {
        f64::from(self.sim.lander.borrow().get_angle())
    }

    /// Lander linear velocity (vx, vy) in m/s.
    pub fn velocity(&self) -> [f64; 2] {
        let v = self.sim.lander.borrow().get_linear_velocity();
        [f64::from(v.x), f64::from(v.y)]
    }

    /// Lander angular velocity in rad/s.
    pub fn angular_velocity(&self) -> f64 {
        f64::from(self.sim.lander.borrow().get_angular_velocity())
    }

    /// Leg ground contacts in Gymnasium's order (`obs[6]`, `obs[7]`). Leg 0 sits on the +x
    /// side of the hull, leg 1 on the −x side.
    pub fn leg_contacts(&self) -> [bool; 2] {
        self.sim.detector.borrow().leg_contact
    }

    /// Whether each leg really touches the ground (counted contacts; same order as
    /// [`LunarLander::leg_contacts`], which reproduces Gymnasium's flags and can miss a contact
    /// after a leg slides across a terrain vertex).
    pub fn legs_touching(&self) -> [bool; 2] {
        let n = self.sim.detector.borrow().leg_touching;
        [n[0] > 0, n[1] > 0]
    }

    /// Whether the hull has touched the ground this episode (Gymnasium's `game_over`).
    pub fn hull_contact(&self) -> bool {
        self.sim.detector.borrow().game_over
    }

    /// Whether Box2D still simulates the lander; `false` means it came to rest (the +100 end).
    pub fn awake(&self) -> bool {
        self.sim.lander.borrow().is_awake()
    }

    /// The current episode's terrain.
    pub fn terrain(&self) -> &Terrain {
        &self.sim.terrain
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hovering controller (Gymnasium's heuristic with a fixed altitude target instead of
    /// a descent): it never lands, so the episode must end by the time limit.
    fn hover(s: &Obs) -> Action {
        let angle_targ = (0.5 * s[0] + 1.0 * s[2]).clamp(-0.4, 0.4);
        let angle_todo = 0.5 * (angle_targ - s[4]) - 1.0 * s[5];
        let hover_todo = 0.5 * (0.4 - s[1]) - 0.5 * s[3];
        if hover_todo > angle_todo.abs() && hover_todo > 0.05 {
            Action::Main
        } else if angle_todo < -0.05 {
            Action::Right
        } else if angle_todo > 0.05 {
            Action::Left
        } else {
            Action::Noop
        }
    }

    #[test]
    fn truncates_at_time_limit() {
        let mut env = LunarLander::new(5);
        let mut obs = env.reset();
        for n in 1..=MAX_STEPS {
            let s = env.step(hover(&obs));
            obs = s.obs;
            assert!(obs.iter().all(|v| v.is_finite()));
            assert!(!s.terminated, "hovering lander terminated at step {n}");
            assert_eq!(s.truncated, n == MAX_STEPS, "step {n}");
        }
        assert_eq!(env.steps(), MAX_STEPS);
    }

    #[test]
    fn terrain_and_pad() {
        let mut env = LunarLander::new(3);
        env.reset();
        let t = env.terrain().clone();
        assert!((t.helipad_x1 - 8.0).abs() < 1e-9 && (t.helipad_x2 - 12.0).abs() < 1e-9);
        for i in 4..=6 {
            assert!((t.smooth_y[i] - 0.99 * t.helipad_y).abs() < 1e-9);
        }
        assert!(!env.hull_contact());
    }

    #[test]
    fn same_seed_same_episode() {
        let run = |seed| {
            let mut env = LunarLander::new(seed);
            let mut obs = vec![env.reset()];
            for k in 0..200 {
                let a = [Action::Noop, Action::Left, Action::Main, Action::Right][k % 4];
                obs.push(env.step(a).obs);
            }
            obs
        };
        assert_eq!(run(11), run(11));
        assert_ne!(run(11), run(12));
    }
}
