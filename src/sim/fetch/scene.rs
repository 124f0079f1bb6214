//! Our own scene for the Fetch set, as axis-aligned boxes: the robot base, a table on the robot's
//! right with the banana on it, and a three-compartment shelf unit straight ahead (App. I.1: the
//! top shelf holds a cooked meal, the middle one is full of fruit, the bottom one holds toys).
//!
//! World frame as in [`super::kinematics`]: floor at z = 0, the robot's base centred at the
//! origin, x forward, y to the robot's left. Lengths in metres.

use serde::{Deserialize, Serialize};

/// An axis-aligned box.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneBox {
    pub name: String,
    pub center: [f64; 3],
    pub half_size: [f64; 3],
}

impl SceneBox {
    fn new(name: &str, center: [f64; 3], half_size: [f64; 3]) -> SceneBox {
        SceneBox {
            name: name.to_string(),
            center,
            half_size,
        }
    }
}

/// The three target shelves (x₁, x₂, x₃ of App. G.2, in this order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShelfId {
    Top,
    Middle,
    Bottom,
}

impl ShelfId {
    pub const ALL: [ShelfId; 3] = [ShelfId::Top, ShelfId::Middle, ShelfId::Bottom];

    /// `"top"`, `"middle"` or `"bottom"`.
    pub fn name(self) -> &'static str {
        match self {
            ShelfId::Top => "top",
            ShelfId::Middle => "middle",
            ShelfId::Bottom => "bottom",
        }
    }

    /// Position in [`ShelfId::ALL`] (the one-hot feature index).
    pub fn index(self) -> usize {
        match self {
            ShelfId::Top => 0,
            ShelfId::Middle => 1,
            ShelfId::Bottom => 2,
        }
    }

    /// Height of the top surface of the board the banana is put on.
    pub fn floor_z(self) -> f64 {
        SHELF_BOARD_TOPS[2 - self.index()]
    }
}

/// Banana bounding box: length (along its axis), width, thickness.
pub const BANANA_SIZE: [f64; 3] = [0.19, 0.04, 0.04];
/// Half the banana's thickness: how far its centre rests above a surface.
pub const BANANA_HALF_THICKNESS: f64 = BANANA_SIZE[2] / 2.0;
/// Table top surface height.
pub const TABLE_TOP_Z: f64 = 0.72;
/// The banana's centre as it lies on the table before the grasp.
pub const BANANA_REST: [f64; 3] = [0.45, -0.80, TABLE_TOP_Z + BANANA_HALF_THICKNESS];
/// Direction from the banana's end A (grasp point 0) to end B (grasp point 1) on the table.
/// Held with [`GRASP_HEADING`], it ends up along −y on the shelf, so end A is the robot's left end.
pub const BANANA_REST_AXIS: [f64; 3] = [-1.0, 0.0, 0.0];
/// Gripper heading (yaw) for grasping: pointing to the robot's right, across the banana.
pub const GRASP_HEADING: f64 = -std::f64::consts::FRAC_PI_2;
/// Gripper heading for placing: straight ahead, into the shelf.
pub const SHELF_HEADING: f64 = 0.0;

/// Front face of the shelf unit (x).
pub const SHELF_FRONT_X: f64 = 0.90;
/// Depth of the compartments, front to back panel.
pub const SHELF_DEPTH: f64 = 0.32;
/// Half of the clear width between the side walls (centred on y = 0).
pub const SHELF_INNER_HALF_WIDTH: f64 = 0.30;
/// Thickness of boards, walls and back panel.
pub const BOARD_THICKNESS: f64 = 0.02;
/// Top surfaces of the boards, bottom to top: bottom shelf, middle shelf, top shelf, roof.
pub const SHELF_BOARD_TOPS: [f64; 4] = [0.42, 0.74, 1.06, 1.38];
/// How far behind the front face the banana's centre line is put.
pub const PLACE_DEPTH: f64 = 0.07;
/// Lateral travel of the gripper over y_width ∈ [0, 1]. With the banana's length, this is the
/// widest span for which every grasp point keeps the banana between the side walls: with
/// grasp 0 placed at width 1 (or grasp 1 at width 0) its free end just touches a wall.
pub const PLACE_LATERAL_SPAN: f64 = 2.0 * (SHELF_INNER_HALF_WIDTH - BANANA_SIZE[0]);
/// Gap between the banana's underside and the board at release, for y_height = 0 and 1: the
/// banana is let go at this height and drops onto the board.
pub const RELEASE_CLEARANCE: [f64; 2] = [0.01, 0.11];

/// Where the gripper tip goes to release the banana on `shelf` for a placement
/// (y_height, y_width) ∈ [0, 1]²: y_height raises the release point inside the compartment,
/// y_width moves it from the robot's left (0, +y) to its right (1, −y). Inputs are clamped.
pub fn placement_point(shelf: ShelfId, height: f64, width: f64) -> [f64; 3] {
    let h = height.clamp(0.0, 1.0);
    let w = width.clamp(0.0, 1.0);
    let clearance = RELEASE_CLEARANCE[0] + h * (RELEASE_CLEARANCE[1] - RELEASE_CLEARANCE[0]);
    [
        SHELF_FRONT_X + PLACE_DEPTH,
        (0.5 - w) * PLACE_LATERAL_SPAN,
        shelf.floor_z() + BANANA_HALF_THICKNESS + clearance,
    ]
}

/// Where the gripper tip grasps the banana on the table for grasp point y_grasp ∈ [0, 1]
/// (0 = end A, 1 = end B, see [`BANANA_REST_AXIS`]). Input is clamped.
pub fn grasp_point(grasp: f64) -> [f64; 3] {
    let g = grasp.clamp(0.0, 1.0);
    let off = (g - 0.5) * BANANA_SIZE[0];
    [
        BANANA_REST[0] + off * BANANA_REST_AXIS[0],
        BANANA_REST[1] + off * BANANA_REST_AXIS[1],
        BANANA_REST[2] + off * BANANA_REST_AXIS[2],
    ]
}

/// Radius (half size) of the fruit on the middle shelf.
pub const FRUIT_RADIUS: f64 = 0.04;

/// The fruit filling the middle shelf's back row (the banana goes in the front row).
pub fn middle_shelf_fruit() -> Vec<SceneBox> {
    let names = [
        "fruit_apple",
        "fruit_orange",
        "fruit_pear",
        "fruit_lemon",
        "fruit_peach",
    ];
    let z = ShelfId::Middle.floor_z() + FRUIT_RADIUS;
    let x = SHELF_FRONT_X + 0.22;
    names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let y = 0.22 - 0.11 * i as f64;
            SceneBox::new(n, [x, y, z], [FRUIT_RADIUS; 3])
        })
        .collect()
}

/// The whole static scene (the banana at its rest pose on the table). The arm is not included:
/// draw it from [`super::kinematics::link_points`].
pub fn scene() -> Vec<SceneBox> {
    let t = BOARD_THICKNESS;
    let back_x = SHELF_FRONT_X + SHELF_DEPTH;
    let mid_x = SHELF_FRONT_X + SHELF_DEPTH / 2.0;
    let outer_half_width = SHELF_INNER_HALF_WIDTH + t;
    let roof = SHELF_BOARD_TOPS[3];
    let mut boxes = vec![
        // Fetch's round base, as its bounding box.
        SceneBox::new("base", [0.0, 0.0, 0.18], [0.28, 0.28, 0.18]),
        SceneBox::new(
            "table_top",
            [0.45, -0.85, TABLE_TOP_Z - t / 2.0],
            [0.30, 0.25, t / 2.0],
        ),
    ];
    for (i, (x, y)) in [(0.18, -0.63), (0.72, -0.63), (0.18, -1.07), (0.72, -1.07)]
        .iter()
        .enumerate()
    {
        boxes.push(SceneBox::new(
            &format!("table_leg_{}", i + 1),
            [*x, *y, (TABLE_TOP_Z - t) / 2.0],
            [0.02, 0.02, (TABLE_TOP_Z - t) / 2.0],
        ));
    }
    for (name, y) in [
        ("shelf_side_left", SHELF_INNER_HALF_WIDTH + t / 2.0),
        ("shelf_side_right", -SHELF_INNER_HALF_WIDTH - t / 2.0),
    ] {
        boxes.push(SceneBox::new(
            name,
            [mid_x, y, roof / 2.0],
            [SHELF_DEPTH / 2.0, t / 2.0, roof / 2.0],
        ));
    }
    boxes.push(SceneBox::new(
        "shelf_back",
        [back_x + t / 2.0, 0.0, roof / 2.0],
        [t / 2.0, outer_half_width, roof / 2.0],
    ));
    // The bottom shelf board sits on a plinth that closes the space under it.
    boxes.push(SceneBox::new(
        "shelf_plinth",
        [mid_x, 0.0, (SHELF_BOARD_TOPS[0] - t) / 2.0],
        [
            SHELF_DEPTH / 2.0,
            SHELF_INNER_HALF_WIDTH,
            (SHELF_BOARD_TOPS[0] - t) / 2.0,
        ],
    ));
    for (name, top) in [
        ("shelf_board_bottom", SHELF_BOARD_TOPS[0]),
        ("shelf_board_middle", SHELF_BOARD_TOPS[1]),
        ("shelf_board_top", SHELF_BOARD_TOPS[2]),
        ("shelf_roof", SHELF_BOARD_TOPS[3]),
    ] {
        boxes.push(SceneBox::new(
            name,
            [mid_x, 0.0, top - t / 2.0],
            [SHELF_DEPTH / 2.0, SHELF_INNER_HALF_WIDTH, t / 2.0],
        ));
    }
    // What makes the shelves differ (App. I.1): a cooked meal on top, fruit in the middle,
    // toys at the bottom, all in the back row.
    let top = ShelfId::Top.floor_z();
    boxes.push(SceneBox::new(
        "meal_container",
        [SHELF_FRONT_X + 0.22, 0.15, top + 0.04],
        [0.07, 0.10, 0.04],
    ));
    boxes.extend(middle_shelf_fruit());
    let bottom = ShelfId::Bottom.floor_z();
    boxes.push(SceneBox::new(
        "toy_block",
        [SHELF_FRONT_X + 0.24, -0.18, bottom + 0.04],
        [0.04, 0.04, 0.04],
    ));
    boxes.push(SceneBox::new(
        "toy_truck",
        [SHELF_FRONT_X + 0.24, 0.12, bottom + 0.035],
        [0.05, 0.09, 0.035],
    ));
    boxes.push(SceneBox::new(
        "banana",
        BANANA_REST,
        [
            BANANA_SIZE[0] / 2.0,
            BANANA_SIZE[1] / 2.0,
            BANANA_SIZE[2] / 2.0,
        ],
    ));
    boxes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placement_stays_inside_the_compartment() {
        for shelf in ShelfId::ALL {
            let ceiling = SHELF_BOARD_TOPS[3 - shelf.index()] - BOARD_THICKNESS;
            for (h, w) in [(0.0, 0.0), (1.0, 1.0), (0.0, 1.0), (1.0, 0.0)] {
                let p = placement_point(shelf, h, w);
                assert!(p[0] > SHELF_FRONT_X && p[0] < SHELF_FRONT_X + SHELF_DEPTH);
                assert!(p[1].abs() <= SHELF_INNER_HALF_WIDTH - BANANA_SIZE[0] + 1e-12);
                assert!(p[2] - BANANA_HALF_THICKNESS > shelf.floor_z());
                assert!(p[2] + BANANA_HALF_THICKNESS < ceiling);
            }
        }
    }

    #[test]
    fn width_zero_is_the_robots_left() {
        let l = placement_point(ShelfId::Top, 0.5, 0.0);
        let r = placement_point(ShelfId::Top, 0.5, 1.0);
        assert!(l[1] > 0.0 && r[1] < 0.0);
        assert!((l[1] - r[1] - PLACE_LATERAL_SPAN).abs() < 1e-12);
    }

    #[test]
    fn shelves_are_stacked_in_order() {
        assert!(ShelfId::Top.floor_z() > ShelfId::Middle.floor_z());
        assert!(ShelfId::Middle.floor_z() > ShelfId::Bottom.floor_z());
    }

    #[test]
    fn grasp_points_span_the_banana() {
        let a = grasp_point(0.0);
        let b = grasp_point(1.0);
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        assert!((d - BANANA_SIZE[0]).abs() < 1e-12);
        assert_eq!(grasp_point(0.5), BANANA_REST);
    }

    #[test]
    fn scene_names_are_unique_and_the_banana_is_on_the_table() {
        let s = scene();
        let mut names: Vec<&str> = s.iter().map(|b| b.name.as_str()).collect();
        names.sort_unstable();
        let n = names.len();
        names.dedup();
        assert_eq!(names.len(), n);
        let banana = s.iter().find(|b| b.name == "banana");
        let table = s.iter().find(|b| b.name == "table_top");
        let (Some(banana), Some(table)) = (banana, table) else {
            panic!("banana and table missing");
        };
        let table_top = table.center[2] + table.half_size[2];
        assert!((banana.center[2] - banana.half_size[2] - table_top).abs() < 1e-12);
    }
}
