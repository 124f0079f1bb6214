//! One line of what each trajectory did, for the annotator's rows: from the motion for
//! LunarLander ("lands on pad, 5.2 s"), from the generator's record for Fetch ("dropped,
//! top shelf, fast, middle grasp"); for generic motion, the duration and the spec's
//! headline columns ("4.2 s, return 12.5"); nothing for sets that carry none of these.

use serde_json::Value;

use super::{Dataset, Motion, MotionSet};
use crate::dataset::lunar_lander::Ending;
use crate::Result;

/// Per trajectory of `set` (in its order), a few words, or `None` when nothing is known.
/// Reads the set's motion file when it has one.
pub fn describe(set: &Dataset) -> Result<Vec<Option<String>>> {
    let motion = set.motion()?;
    Ok(describe_with(set, motion.as_ref()))
}

/// [`describe`] with the set's motion already read.
pub fn describe_with(set: &Dataset, motion: Option<&MotionSet>) -> Vec<Option<String>> {
    let headline: Vec<usize> = match motion {
        Some(MotionSet::Generic { .. }) => {
            let spec = super::feature_spec::FeatureSpec::read(
                &set.source.join(super::feature_spec::SPEC_FILE),
            );
            spec.map(|s| s.headline)
                .unwrap_or_default()
                .iter()
                .filter_map(|h| set.feature_names.iter().position(|n| n == h))
                .collect()
        }
        _ => Vec::new(),
    };
    set.trajectories
        .iter()
        .map(|t| match motion.and_then(|m| m.get(&t.id)) {
            Some(Motion::LunarLander(m)) => m.ending().map(|(ending, at)| match ending {
                Ending::LandedOnPad => format!("lands on pad, {at:.1} s"),
                Ending::LandedOffPad => format!("lands off pad, {at:.1} s"),
                Ending::Crashed => format!("crashes, {at:.1} s"),
                Ending::LeftScreen => format!("leaves screen, {at:.1} s"),
                Ending::TimeLimit => format!("hovers to {at:.0} s limit"),
            }),
            Some(Motion::Fetch(_)) => fetch_words(&t.metadata),
            Some(Motion::Generic(m)) => {
                let mut words = format!("{:.1} s", m.duration());
                for &f in &headline {
                    words.push_str(&format!(
                        ", {} {}",
                        set.feature_names[f],
                        short(t.features[f])
                    ));
                }
                Some(words)
            }
            None => match motion {
                Some(MotionSet::Fetch { .. }) => fetch_words(&t.metadata),
                _ => None,
            },
        })
        .collect()
}

/// A number in a few characters: 3 significant digits.
fn short(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e4 || x.abs() < 1e-2 {
        format!("{x:.2e}")
    } else {
        let digits = (2 - x.abs().log10().floor() as i32).clamp(0, 3) as usize;
        format!("{x:.digits$}")
    }
}

/// "dropped, top shelf, fast, middle grasp" from a Fetch trajectory's record.
fn fetch_words(meta: &serde_json::Map<String, Value>) -> Option<String> {
    let shelf = meta.get("shelf")?.as_str()?;
    let level = |key: &str, words: [&'static str; 3]| -> Option<&'static str> {
        let v = meta.get(key)?.as_f64()?;
        Some(words[((v * 2.0).round().clamp(0.0, 2.0)) as usize])
    };
    let speed = level("speed", ["slow", "medium", "fast"])?;
    let grasp = level("grasp", ["end", "middle", "other end"])?;
    // The outcome first, as LunarLander's "crashes, 1.6 s": a narrow column keeps it.
    let outcome = match meta.get("success").and_then(Value::as_bool) {
        Some(true) => "placed, ",
        Some(false) => "dropped, ",
        None => "",
    };
    Some(format!("{outcome}{shelf} shelf, {speed}, {grasp} grasp"))
}
