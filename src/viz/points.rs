//! Sets without motion (the synthetic set of App. J.1, user sets): the item as a big point
//! among the whole set in feature space, the set coloured by its `group` field when it has one.
//!
//! Axes are the first three standardised features (a set with fewer gets zeros), the same
//! standardisation the model sees ([`crate::dataset::Standardizer`]).

use rerun::{Color, Points3D, Radius, RecordingStream, RecordingStreamResult};

use crate::dataset::Dataset;

/// Group colours of the cloud (dimmed, so the shown items stand out).
const GROUP_COLORS: [[u8; 4]; 6] = [
    [120, 144, 156, 200],
    [161, 136, 127, 200],
    [129, 199, 132, 200],
    [149, 117, 205, 200],
    [77, 182, 172, 200],
    [240, 98, 146, 200],
];

/// The item's position in the view: its first three standardised features.
pub fn position(dataset: &Dataset, standardized: &[f64]) -> [f32; 3] {
    let mut p = [0.0f32; 3];
    for (slot, v) in p.iter_mut().zip(standardized).take(dataset.dim()) {
        *slot = *v as f32;
    }
    p
}

/// The colour index of a trajectory's `group` metadata (a number, or any other value hashed).
fn group_index(value: Option<&serde_json::Value>) -> usize {
    match value {
        None => 0,
        Some(serde_json::Value::Number(n)) => n.as_u64().map_or(0, |g| g as usize),
        Some(other) => other
            .to_string()
            .bytes()
            .fold(0usize, |h, b| h.wrapping_mul(31).wrapping_add(b as usize)),
    }
}

/// The box (min corner, max corner) that holds every item of the set at [`position`].
pub fn set_bounds(dataset: &Dataset) -> [[f32; 3]; 2] {
    let standardizer = dataset.standardizer();
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for t in &dataset.trajectories {
        let p = position(dataset, &standardizer.apply(&t.features));
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    if lo[0] > hi[0] {
        // No items: the unit box around the origin.
        return [[-1.0; 3], [1.0; 3]];
    }
    [lo, hi]
}

/// Logs the whole set once, static, under `set/points`.
pub fn log_set(rec: &RecordingStream, dataset: &Dataset) -> RecordingStreamResult<()> {
    let standardizer = dataset.standardizer();
    let positions: Vec<[f32; 3]> = dataset
        .trajectories
        .iter()
        .map(|t| position(dataset, &standardizer.apply(&t.features)))
        .collect();
    let colors: Vec<Color> = dataset
        .trajectories
        .iter()
        .map(|t| {
            Color::from(GROUP_COLORS[group_index(t.metadata.get("group")) % GROUP_COLORS.len()])
        })
        .collect();
    rec.log_static(
        "set/points",
        &Points3D::new(positions)
            .with_colors(colors)
            .with_radii([Radius::new_ui_points(2.0)]),
    )?;
    rec.log_static(ABOUT, &rerun::TextDocument::from_markdown(about(dataset)))
}

/// Entity of the text that explains the view.
pub const ABOUT: &str = "set/about";

/// What the point view shows, since a set without motion has nothing to play.
fn about(dataset: &Dataset) -> String {
    let axis = |i: usize| {
        dataset
            .feature_names
            .get(i)
            .map_or("0 (the set has fewer features)".to_string(), |n| {
                format!("`{}`", crate::text::escape_control(n))
            })
    };
    let grouped = dataset
        .trajectories
        .iter()
        .any(|t| t.metadata.contains_key("group"));
    format!(
        "## set `{}` has no motion\n\nNothing plays: each point is one item at its standardised \
         features, x = {}, y = {}, z = {}.\n\n- small dim points: the whole set{}\n- large \
         bright points: the items shown, labelled with their names\n",
        crate::text::escape_control(&dataset.name),
        axis(0),
        axis(1),
        axis(2),
        if grouped {
            ", coloured by their `group` field"
        } else {
            ""
        }
    )
}

/// Logs one item, static, under `<prefix>/item`.
pub fn log_item(
    rec: &RecordingStream,
    prefix: &str,
    dataset: &Dataset,
    id: &str,
    color: [u8; 4],
    label: &str,
) -> RecordingStreamResult<()> {
    let Some(t) = dataset.index_of(id).map(|i| &dataset.trajectories[i]) else {
        return Ok(());
    };
    let p = position(dataset, &dataset.standardizer().apply(&t.features));
    rec.log_static(
        format!("{prefix}/item"),
        &Points3D::new([p])
            .with_colors([color])
            .with_radii([Radius::new_ui_points(9.0)])
            .with_labels([label]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_map_to_colours() {
        assert_eq!(group_index(None), 0);
        assert_eq!(group_index(Some(&serde_json::json!(2))), 2);
        let a = group_index(Some(&serde_json::json!("left")));
        assert_eq!(a, group_index(Some(&serde_json::json!("left"))));
    }
}
