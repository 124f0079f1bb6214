//! Random bytes and random damage to valid files, fed to every reader of user files: the set
//! loader (JSON and CSV), the session reader and the motion reader. Never a panic; a refusal
//! always names the file.

use std::io::Write as _;
use std::path::Path;

use mixrank::dataset;
use mixrank::engine::EngineConfig;
use mixrank::query::Method;
use mixrank::session::{SessionConfig, SessionStore};
use proptest::prelude::*;

/// One damage to `bytes`: cut at a point, flip a byte, insert bytes, or drop a span.
#[derive(Debug, Clone)]
enum Damage {
    Truncate(usize),
    Flip(usize, u8),
    Insert(usize, Vec<u8>),
    Remove(usize, usize),
}

fn damage() -> impl Strategy<Value = Vec<Damage>> {
    let one = prop_oneof![
        any::<usize>().prop_map(Damage::Truncate),
        (any::<usize>(), 1..=255u8).prop_map(|(i, x)| Damage::Flip(i, x)),
        (any::<usize>(), prop::collection::vec(any::<u8>(), 1..8))
            .prop_map(|(i, b)| Damage::Insert(i, b)),
        (any::<usize>(), 1..64usize).prop_map(|(i, n)| Damage::Remove(i, n)),
    ];
    prop::collection::vec(one, 1..4)
}

fn apply(mut bytes: Vec<u8>, damage: &[Damage]) -> Vec<u8> {
    for d in damage {
        let n = bytes.len().max(1);
        match d {
            Damage::Truncate(i) => bytes.truncate(i % n),
            Damage::Flip(i, x) => {
                if let Some(b) = bytes.get_mut(i % n) {
                    *b ^= x;
                }
            }
            Damage::Insert(i, b) => {
                let at = (i % n).min(bytes.len());
                bytes.splice(at..at, b.iter().copied());
            }
            Damage::Remove(i, len) => {
                let at = (i % n).min(bytes.len());
                let end = (at + len).min(bytes.len());
                bytes.drain(at..end);
            }
        }
    }
    bytes
}

/// Loading `bytes` as the set file `name` either works or fails naming the file.
fn load_never_panics(dir: &Path, name: &str, bytes: &[u8]) {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    if let Err(e) = dataset::load_file(&path) {
        assert!(e.to_string().contains(name), "{e}");
    }
}

const CSV: &str = "id,speed,height\na,1.5,2\nb,-0.25,3e2\nc,7,0\n";
const JSON: &str = r#"{"name":"s","feature_names":["x","y"],"instructions":[{"text":"go","probability":1}],
"trajectories":[{"id":"a","features":[1,2]},{"id":"b","features":[3,4.5]},{"id":"c","features":[0,-1]}]}"#;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn random_bytes_as_a_set(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        let dir = tempfile::tempdir().unwrap();
        load_never_panics(dir.path(), "random.csv", &bytes);
        load_never_panics(dir.path(), "random.json", &bytes);
    }

    #[test]
    fn damaged_sets(d in damage()) {
        let dir = tempfile::tempdir().unwrap();
        load_never_panics(dir.path(), "set.csv", &apply(CSV.as_bytes().to_vec(), &d));
        load_never_panics(dir.path(), "set.json", &apply(JSON.as_bytes().to_vec(), &d));
    }

    #[test]
    fn damaged_sessions(d in damage()) {
        let dir = tempfile::tempdir().unwrap();
        let set = dataset::load("synthetic").unwrap();
        let config = SessionConfig {
            method: Method::InfoGain,
            study: false,
            seed: 5,
            engine: EngineConfig::default(),
        };
        let path = dir.path().join("s.json");
        SessionStore::create(&path, &set, "synthetic", config).unwrap();
        let bytes = apply(std::fs::read(&path).unwrap(), &d);
        std::fs::write(&path, &bytes).unwrap();
        match SessionStore::read(&path) {
            Ok(file) => {
                if let Err(e) = file.check_against(&path, &set) {
                    prop_assert!(e.to_string().contains("s.json"), "{}", e);
                }
            }
            Err(e) => prop_assert!(e.to_string().contains("s.json"), "{}", e),
        }
    }
}

proptest! {
    // Each case decompresses and parses a motion file of 351 trajectories: fewer cases.
    #![proptest_config(ProptestConfig::with_cases(12))]

    #[test]
    fn damaged_motion_files(d in damage(), inside in any::<bool>()) {
        let set = dataset::load("fetch").unwrap();
        let original = set.source.join("motion.json.gz");
        let gz = std::fs::read(&original).unwrap();
        let bytes = if inside {
            // Damage the JSON inside a well-formed gzip stream.
            let mut text = Vec::new();
            std::io::Read::read_to_end(&mut flate2::read::GzDecoder::new(&gz[..]), &mut text)
                .unwrap();
            let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
            enc.write_all(&apply(text, &d)).unwrap();
            enc.finish().unwrap()
        } else {
            apply(gz, &d)
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("motion.json.gz");
        std::fs::write(&path, &bytes).unwrap();
        if let Err(e) = dataset::MotionSet::read(&path, &set) {
            prop_assert!(e.to_string().contains("motion.json.gz"), "{}", e);
        }
    }
}
