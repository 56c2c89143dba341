//! Round trips and failure modes of the MCAP trajectory files.

use std::collections::BTreeMap;
use std::fs;
use std::io::BufWriter;
use std::path::Path;

use mcap::records::{MessageHeader, Metadata};
use pedirl::geometry::{Disc, Wall};
use pedirl::store::mcap::{
    read_trajectories, read_trajectories_from_bytes, write_trajectories, McapError, Scene, TrajectorySetMeta,
    TrajectoryWriter, AGENT_TOPIC, EPISODE_GAP_NS, SCENE_TOPIC, TRAJECTORY_INFO_TOPIC, TRAJECTORY_TOPIC,
};
use pedirl::trajectory::{Trajectory, TrajectorySample, TrajectorySet, TrajectorySource};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// Any finite f64, drawn from raw bits so odd values (subnormals, huge
/// exponents, negative zero) turn up.
fn any_finite(rng: &mut Pcg64) -> f64 {
    loop {
        let x = f64::from_bits(rng.random::<u64>());
        if x.is_finite() {
            return x;
        }
    }
}

/// Values that have tripped float printers and parsers before.
const AWKWARD: [f64; 8] =
    [-0.0, 5e-324, 2.2250738585072014e-308, f64::MAX, f64::MIN, 0.1, 1.0 / 3.0, 9007199254740993.0];

fn random_sample(rng: &mut Pcg64, time: f64, all_optional: Option<bool>) -> TrajectorySample {
    let pick = |rng: &mut Pcg64| all_optional.unwrap_or_else(|| rng.random_bool(0.5));
    let value = |rng: &mut Pcg64| {
        if rng.random_bool(0.1) {
            AWKWARD[rng.random_range(0..AWKWARD.len())]
        } else {
            any_finite(rng)
        }
    };
    TrajectorySample {
        time,
        position: [value(rng), value(rng)],
        velocity: pick(rng).then(|| [value(rng), value(rng)]),
        heading: pick(rng).then(|| value(rng)),
        action: pick(rng).then(|| rng.random()),
        reward: pick(rng).then(|| value(rng)),
        wall_contacts: pick(rng).then(|| rng.random()),
    }
}

/// A set with many trajectories: some with every optional field, some with
/// none, most mixed; some empty; repeated ids; non-ASCII provenance.
fn random_set(seed: u64) -> TrajectorySet {
    let mut rng = Pcg64::seed_from_u64(seed);
    let trajectories = (0..40)
        .map(|k| {
            let all_optional = match k % 4 {
                0 => Some(true),
                1 => Some(false),
                _ => None,
            };
            let len = if k % 9 == 5 { 0 } else { rng.random_range(1..120) };
            let start: f64 = rng.random_range(-5.0..100.0);
            let mut time = start;
            let samples = (0..len)
                .map(|_| {
                    let s = random_sample(&mut rng, time, all_optional);
                    time += rng.random_range(0.001..0.5);
                    s
                })
                .collect();
            Trajectory {
                id: if k == 7 { 3 } else { k * 1_000_003 },
                samples,
                source: TrajectorySource {
                    origin: format!("run-{k}/Jülich ✓.txt"),
                    kind: if k % 2 == 0 { "simulation" } else { "juelich" }.to_string(),
                },
            }
        })
        .collect();
    TrajectorySet {
        trajectories,
        frame_rate: Some(1.0 / 3.0),
        description: "random set with \"quotes\", newlines\nand ünïcödé".to_string(),
    }
}

fn scene_walls() -> Vec<Wall> {
    vec![
        Wall { a: [0.0, 0.0], b: [10.0, 0.0], thickness: 0.2 },
        Wall { a: [10.0, 0.0], b: [10.0, 5.0], thickness: 0.2 },
        Wall { a: [3.0, 3.0], b: [3.0, 3.0], thickness: 0.1 },
    ]
}

fn float_bits(set: &TrajectorySet) -> Vec<u64> {
    let mut bits = vec![set.frame_rate.map_or(0, f64::to_bits)];
    for t in &set.trajectories {
        for s in &t.samples {
            bits.extend([s.time, s.position[0], s.position[1]].map(f64::to_bits));
            bits.extend(s.velocity.into_iter().flatten().map(f64::to_bits));
            bits.extend(s.heading.map(f64::to_bits));
            bits.extend(s.reward.map(f64::to_bits));
        }
    }
    bits
}

fn assert_same(read: &TrajectorySet, written: &TrajectorySet) {
    assert_eq!(read, written);
    // PartialEq treats 0.0 and -0.0 alike; the bits must match too.
    assert_eq!(float_bits(read), float_bits(written));
}

#[test]
fn round_trip_is_exact_with_and_without_optional_fields() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("set.mcap");
    let walls = scene_walls();
    let scene = Scene { walls: &walls, goal: Some(Disc { center: [9.0, 4.0], radius: 0.5 }), agent_radius: 0.25 };
    for seed in 0..3 {
        let set = random_set(seed);
        let scene = (seed != 1).then_some(&scene);
        write_trajectories(&path, &set, scene).expect("write");
        let read = read_trajectories(&path).expect("read");
        assert_same(&read, &set);
    }
}

#[test]
fn round_trip_of_empty_and_minimal_sets() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("empty.mcap");
    let empty = TrajectorySet::default();
    write_trajectories(&path, &empty, None).expect("write");
    assert_same(&read_trajectories(&path).expect("read"), &empty);

    let one = TrajectorySet {
        trajectories: vec![Trajectory {
            id: u64::MAX,
            samples: vec![TrajectorySample::at(0.0, [1.5, -2.5])],
            source: TrajectorySource::default(),
        }],
        frame_rate: Some(25.0),
        description: String::new(),
    };
    write_trajectories(&path, &one, None).expect("write");
    assert_same(&read_trajectories(&path).expect("read"), &one);
}

#[test]
fn streaming_writer_matches_the_batch_writer() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("stream.mcap");
    let set = random_set(11);
    let mut writer = TrajectoryWriter::create(&path, TrajectorySetMeta::of(&set), None).expect("create");
    for t in &set.trajectories {
        writer.write_trajectory(t).expect("write trajectory");
    }
    assert!(!path.exists(), "nothing is visible before finish");
    writer.finish().expect("finish");
    assert_same(&read_trajectories(&path).expect("read"), &set);
}

/// Messages of one topic as (log_time, JSON value), read with the mcap crate.
fn messages(path: &Path, topic: &str) -> Vec<(u64, serde_json::Value)> {
    let bytes = fs::read(path).expect("read file");
    mcap::MessageStream::new(&bytes)
        .expect("stream")
        .map(|m| m.expect("message"))
        .filter(|m| m.channel.topic == topic)
        .map(|m| {
            assert_eq!(m.log_time, m.publish_time);
            (m.log_time, serde_json::from_slice(&m.data).expect("json"))
        })
        .collect()
}

#[test]
fn trajectories_follow_each_other_on_the_time_line() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("timeline.mcap");
    let walk = |id: u64, start: f64| Trajectory {
        id,
        samples: (0..5)
            .map(|i| {
                let mut s = TrajectorySample::at(start + 0.25 * i as f64, [i as f64, 0.0]);
                s.heading = Some(std::f64::consts::FRAC_PI_2);
                s
            })
            .collect(),
        source: TrajectorySource::default(),
    };
    let set = TrajectorySet {
        trajectories: vec![walk(1, 0.0), walk(2, 10.0), walk(3, -3.0)],
        frame_rate: Some(4.0),
        description: "timeline".to_string(),
    };
    let walls = scene_walls();
    let scene = Scene { walls: &walls, goal: Some(Disc { center: [9.0, 4.0], radius: 0.5 }), agent_radius: 0.25 };
    write_trajectories(&path, &set, Some(&scene)).expect("write");

    let infos = messages(&path, TRAJECTORY_INFO_TOPIC);
    let samples = messages(&path, TRAJECTORY_TOPIC);
    let poses = messages(&path, AGENT_TOPIC);
    assert_eq!(infos.len(), 3);
    assert_eq!(samples.len(), 15);
    assert_eq!(poses.len(), 15);

    // Each trajectory starts one gap after the previous one ended, and its
    // samples are 0.25 s apart whatever its own clock's origin.
    let quarter = 250_000_000;
    let mut expected_start = 0;
    for (k, (info_time, info)) in infos.iter().enumerate() {
        assert_eq!(*info_time, expected_start);
        assert_eq!(info["sample_count"], 5);
        for i in 0..5 {
            let (t, _) = &samples[k * 5 + i];
            assert_eq!(*t, expected_start + i as u64 * quarter);
        }
        expected_start += 4 * quarter + EPISODE_GAP_NS;
    }
    // The sample's own time field is untouched.
    assert_eq!(samples[10].1["time"], -3.0);

    // Poses mirror the samples, facing the heading (+90 degrees about z).
    let (t, pose) = &poses[6];
    assert_eq!(*t, samples[6].0);
    assert_eq!(pose["frame_id"], "world");
    assert_eq!(pose["timestamp"]["sec"], t / 1_000_000_000);
    assert_eq!(pose["timestamp"]["nsec"], t % 1_000_000_000);
    assert_eq!(pose["pose"]["position"]["x"], 1.0);
    let q = &pose["pose"]["orientation"];
    let z = q["z"].as_f64().expect("z");
    let w = q["w"].as_f64().expect("w");
    assert!((z - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
    assert!((w - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);

    let scene_msgs = messages(&path, SCENE_TOPIC);
    assert_eq!(scene_msgs.len(), 1);
    let entity = &scene_msgs[0].1["entities"][0];
    let cubes = entity["cubes"].as_array().expect("cubes");
    assert_eq!(cubes.len(), walls.len());
    // First wall: 10 m along x, box extended by the thickness to cover the
    // capsule's ends, centred at (5, 0).
    assert_eq!(cubes[0]["size"]["x"], 10.2);
    assert_eq!(cubes[0]["size"]["y"], 0.2);
    assert_eq!(cubes[0]["pose"]["position"]["x"], 5.0);
    let cylinders = entity["cylinders"].as_array().expect("cylinders");
    assert_eq!(cylinders.len(), 1);
    assert_eq!(cylinders[0]["size"]["x"], 1.0);
    for unused in ["arrows", "spheres", "lines", "triangles", "texts", "models"] {
        assert_eq!(entity[unused], serde_json::json!([]));
    }

    // The set metadata record.
    let bytes = fs::read(&path).expect("read");
    let summary = mcap::Summary::read(&bytes).expect("summary").expect("has summary");
    let index = summary.metadata_indexes.iter().find(|i| i.name == "pedirl.trajectory_set").expect("metadata index");
    let meta = mcap::read::metadata(&bytes, index).expect("metadata");
    let expected: BTreeMap<String, String> =
        [("format_version", "1"), ("frame_rate", "4"), ("description", "timeline"), ("trajectory_count", "3")]
            .into_iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
    assert_eq!(meta.metadata, expected);
}

fn dir_entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .expect("read dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn missing_directory_is_an_error_and_creates_nothing() {
    let dir = tempfile::tempdir().expect("temp dir");
    let missing = dir.path().join("no/such/dir");
    let path = missing.join("out.mcap");
    let err = write_trajectories(&path, &random_set(1), None).expect_err("must fail");
    assert!(matches!(err, McapError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("out.mcap"), "{err}");
    assert!(!missing.exists());
    assert!(dir_entries(dir.path()).is_empty());
}

#[test]
fn dropping_the_writer_without_finish_leaves_nothing() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("dropped.mcap");
    let set = random_set(2);
    let mut writer = TrajectoryWriter::create(&path, TrajectorySetMeta::of(&set), None).expect("create");
    writer.write_trajectory(&set.trajectories[0]).expect("write");
    assert_eq!(dir_entries(dir.path()).len(), 1, "only the temporary file");
    drop(writer);
    assert!(dir_entries(dir.path()).is_empty());
}

#[test]
fn invalid_data_mid_way_leaves_no_file_and_keeps_an_old_one() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("set.mcap");
    let mut set = random_set(3);
    set.trajectories[6].samples[0].velocity = Some([1.0, f64::NAN]);

    let err = write_trajectories(&path, &set, None).expect_err("NaN cannot be stored");
    let text = err.to_string();
    assert!(matches!(err, McapError::InvalidInput { .. }), "{err:?}");
    assert!(text.contains("set.mcap") && text.contains("`vy`"), "{text}");
    assert!(dir_entries(dir.path()).is_empty());

    // An existing file survives a failed overwrite.
    let good = random_set(4);
    write_trajectories(&path, &good, None).expect("write good");
    write_trajectories(&path, &set, None).expect_err("still fails");
    assert_eq!(dir_entries(dir.path()), ["set.mcap"]);
    assert_same(&read_trajectories(&path).expect("read"), &good);
}

#[test]
fn streaming_writer_goes_on_after_a_rejected_trajectory() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("set.mcap");
    let set = random_set(5);
    let mut bad = set.trajectories[1].clone();
    bad.samples[0].time = f64::INFINITY;
    let mut writer = TrajectoryWriter::create(&path, TrajectorySetMeta::of(&set), None).expect("create");
    writer.write_trajectory(&set.trajectories[0]).expect("first");
    assert!(matches!(writer.write_trajectory(&bad), Err(McapError::InvalidInput { .. })));
    writer.write_trajectory(&set.trajectories[2]).expect("third");
    writer.finish().expect("finish");
    let read = read_trajectories(&path).expect("read");
    assert_eq!(read.trajectories, [set.trajectories[0].clone(), set.trajectories[2].clone()]);
}

#[test]
fn non_finite_scene_is_rejected_before_any_file_exists() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("scene.mcap");
    let walls = [Wall { a: [0.0, 0.0], b: [f64::NAN, 1.0], thickness: 0.1 }];
    let scene = Scene { walls: &walls, goal: None, agent_radius: 0.3 };
    let err = write_trajectories(&path, &TrajectorySet::default(), Some(&scene)).expect_err("NaN wall");
    assert!(err.to_string().contains("wall 0"), "{err}");
    assert!(dir_entries(dir.path()).is_empty());
}

fn write_good_file(path: &Path) -> TrajectorySet {
    let set = random_set(6);
    write_trajectories(path, &set, None).expect("write");
    set
}

#[test]
fn truncated_file_is_reported_as_corrupt() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("whole.mcap");
    write_good_file(&path);
    let bytes = fs::read(&path).expect("read");

    let cut = dir.path().join("cut.mcap");
    fs::write(&cut, &bytes[..bytes.len() / 2]).expect("write half");
    let err = read_trajectories(&cut).expect_err("half a file");
    assert!(matches!(err, McapError::Corrupt { .. }), "{err:?}");
    assert!(err.to_string().contains("cut.mcap"), "{err}");

    // Whatever the cut, the reader reports corruption and never panics.
    let step = (bytes.len() / 97).max(1);
    for len in (0..bytes.len()).step_by(step).chain([1, 7, 8, bytes.len() - 1]) {
        fs::write(&cut, &bytes[..len]).expect("write prefix");
        let err = read_trajectories(&cut).expect_err("prefix");
        assert!(matches!(err, McapError::Corrupt { .. }), "cut at {len}: {err:?}");
    }
}

#[test]
fn flipped_bytes_are_reported_as_corrupt() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("whole.mcap");
    let set = write_good_file(&path);
    let bytes = fs::read(&path).expect("read");
    let damaged = dir.path().join("damaged.mcap");
    // Skip the magic so the damage is inside the records.
    let step = (bytes.len() / 31).max(1);
    for at in (8..bytes.len() - 8).step_by(step) {
        let mut copy = bytes.clone();
        copy[at] ^= 0x5a;
        fs::write(&damaged, &copy).expect("write");
        // Either the damage is detected, or it hit a byte the data does not
        // depend on (e.g. the opcode of the data end record) and the data
        // read is still exactly right.
        match read_trajectories(&damaged) {
            Err(McapError::Corrupt { .. }) => {}
            Ok(read) => assert_same(&read, &set),
            Err(other) => panic!("flip at {at}: {other:?}"),
        }
    }
}

#[test]
fn wrong_magic_is_not_mcap() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("notes.mcap");
    fs::write(&path, "time,x,y\n0,1,2\n").expect("write");
    let err = read_trajectories(&path).expect_err("not mcap");
    assert!(matches!(err, McapError::NotMcap { .. }), "{err:?}");
    assert!(err.to_string().contains("notes.mcap"), "{err}");
}

#[test]
fn missing_file_is_an_io_error() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("absent.mcap");
    let err = read_trajectories(&path).expect_err("absent");
    assert!(matches!(err, McapError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("absent.mcap"), "{err}");
}

/// Metadata of a well-formed file with `count` trajectories.
fn good_metadata(count: u64) -> Vec<(String, String)> {
    vec![
        ("format_version".into(), "1".into()),
        ("description".into(), "hand made".into()),
        ("trajectory_count".into(), count.to_string()),
    ]
}

/// Writes an MCAP by hand: `channels` are (topic, schema name), `messages`
/// are (channel index, JSON text).
fn write_by_hand(
    path: &Path,
    channels: &[(&str, &str)],
    messages: &[(usize, &str)],
    metadata: Option<Vec<(String, String)>>,
) {
    let file = fs::File::create(path).expect("create");
    let mut w = mcap::Writer::new(BufWriter::new(file)).expect("writer");
    let ids: Vec<u16> = channels
        .iter()
        .map(|(topic, schema)| {
            let schema_id = w.add_schema(schema, "jsonschema", b"{}").expect("schema");
            w.add_channel(schema_id, topic, "json", &BTreeMap::new()).expect("channel")
        })
        .collect();
    for (i, (channel, data)) in messages.iter().enumerate() {
        let header =
            MessageHeader { channel_id: ids[*channel], sequence: i as u32, log_time: i as u64, publish_time: i as u64 };
        w.write_to_known_channel(&header, data.as_bytes()).expect("message");
    }
    if let Some(metadata) = metadata {
        w.write_metadata(&Metadata { name: "pedirl.trajectory_set".into(), metadata: metadata.into_iter().collect() })
            .expect("metadata");
    }
    w.finish().expect("finish");
}

const PEDIRL_CHANNELS: [(&str, &str); 2] =
    [("/pedirl/trajectory_info", "pedirl.TrajectoryInfo"), ("/pedirl/trajectory", "pedirl.TrajectorySample")];
const INFO_2: &str = r#"{"trajectory_id":4,"origin":"o","kind":"k","sample_count":2}"#;
const SAMPLE_0: &str = r#"{"trajectory_id":4,"step":0,"time":0.0,"x":1.0,"y":2.0}"#;
const SAMPLE_1: &str = r#"{"trajectory_id":4,"step":1,"time":0.1,"x":1.5,"y":2.0}"#;

#[test]
fn hand_made_file_in_the_format_reads() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("hand.mcap");
    // Foreign topics are ignored.
    let channels = [PEDIRL_CHANNELS[0], PEDIRL_CHANNELS[1], ("/camera", "other.Image")];
    write_by_hand(
        &path,
        &channels,
        &[(0, INFO_2), (2, "not json at all"), (1, SAMPLE_0), (1, SAMPLE_1)],
        Some(good_metadata(1)),
    );
    let set = read_trajectories(&path).expect("read");
    assert_eq!(set.trajectories.len(), 1);
    assert_eq!(set.trajectories[0].samples[1].position, [1.5, 2.0]);
    assert_eq!(set.frame_rate, None);
    assert_eq!(set.description, "hand made");
}

#[test]
fn unknown_schema_on_a_pedirl_topic() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("foreign.mcap");
    write_by_hand(
        &path,
        &[PEDIRL_CHANNELS[0], ("/pedirl/trajectory", "other.Point")],
        &[(0, INFO_2), (1, SAMPLE_0), (1, SAMPLE_1)],
        Some(good_metadata(1)),
    );
    let err = read_trajectories(&path).expect_err("foreign schema");
    let text = err.to_string();
    assert!(matches!(err, McapError::UnsupportedSchema { .. }), "{err:?}");
    assert!(
        text.contains("foreign.mcap") && text.contains("other.Point") && text.contains("/pedirl/trajectory"),
        "{text}"
    );
}

#[test]
fn message_not_matching_its_schema() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("bad.mcap");
    let bad = r#"{"trajectory_id":4,"step":1,"time":"soon","x":1.5,"y":2.0}"#;
    write_by_hand(&path, &PEDIRL_CHANNELS, &[(0, INFO_2), (1, SAMPLE_0), (1, bad)], Some(good_metadata(1)));
    let err = read_trajectories(&path).expect_err("bad message");
    let text = err.to_string();
    match &err {
        McapError::BadMessage { topic, index, sequence, .. } => {
            assert_eq!(*topic, "/pedirl/trajectory");
            assert_eq!(*index, 1);
            assert_eq!(*sequence, 2);
        }
        other => panic!("{other:?}"),
    }
    assert!(text.contains("bad.mcap") && text.contains("invalid type"), "{text}");

    // Unknown fields and half a velocity are rejected too.
    for bad in [
        r#"{"trajectory_id":4,"step":1,"time":0.1,"x":1.5,"y":2.0,"z":0.0}"#,
        r#"{"trajectory_id":4,"step":1,"time":0.1,"x":1.5,"y":2.0,"vx":0.0}"#,
        r#"{"trajectory_id":4,"step":1,"time":0.1,"x":1.5}"#,
    ] {
        write_by_hand(&path, &PEDIRL_CHANNELS, &[(0, INFO_2), (1, SAMPLE_0), (1, bad)], Some(good_metadata(1)));
        let err = read_trajectories(&path).expect_err(bad);
        assert!(matches!(err, McapError::BadMessage { .. }), "{bad}: {err:?}");
    }
}

#[test]
fn missing_samples_are_detected() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("short.mcap");
    write_by_hand(&path, &PEDIRL_CHANNELS, &[(0, INFO_2), (1, SAMPLE_0)], Some(good_metadata(1)));
    let err = read_trajectories(&path).expect_err("one sample missing");
    match err {
        McapError::SampleCountMismatch { trajectory_id: 4, expected: 2, found: 1, .. } => {}
        other => panic!("{other:?}"),
    }

    // A gap in the steps is caught where it happens.
    write_by_hand(&path, &PEDIRL_CHANNELS, &[(0, INFO_2), (1, SAMPLE_1)], Some(good_metadata(1)));
    let err = read_trajectories(&path).expect_err("step 0 missing");
    assert!(matches!(err, McapError::Inconsistent { .. }), "{err:?}");

    // A sample before any info.
    write_by_hand(&path, &PEDIRL_CHANNELS, &[(1, SAMPLE_0)], Some(good_metadata(0)));
    let err = read_trajectories(&path).expect_err("orphan sample");
    assert!(matches!(err, McapError::Inconsistent { .. }), "{err:?}");

    // A whole trajectory missing.
    write_by_hand(&path, &PEDIRL_CHANNELS, &[(0, INFO_2), (1, SAMPLE_0), (1, SAMPLE_1)], Some(good_metadata(2)));
    let err = read_trajectories(&path).expect_err("trajectory missing");
    assert!(matches!(err, McapError::TrajectoryCountMismatch { expected: 2, found: 1, .. }), "{err:?}");
}

#[test]
fn unsupported_format_version_and_missing_metadata() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("future.mcap");
    let mut metadata = good_metadata(1);
    metadata[0].1 = "2".into();
    // Version 2 messages might look different; the version error comes first.
    write_by_hand(&path, &PEDIRL_CHANNELS, &[(0, "{\"v2\":true}")], Some(metadata));
    let err = read_trajectories(&path).expect_err("version 2");
    assert!(matches!(err, McapError::UnsupportedVersion { ref found, .. } if found == "2"), "{err:?}");
    assert!(err.to_string().contains("future.mcap"), "{err}");

    write_by_hand(&path, &PEDIRL_CHANNELS, &[(0, INFO_2)], None);
    let err = read_trajectories(&path).expect_err("no metadata");
    assert!(matches!(err, McapError::MissingMetadata { .. }), "{err:?}");

    let mut metadata = good_metadata(1);
    metadata.retain(|(k, _)| k != "trajectory_count");
    write_by_hand(&path, &PEDIRL_CHANNELS, &[], Some(metadata));
    let err = read_trajectories(&path).expect_err("no count");
    assert!(matches!(err, McapError::BadMetadata { field: "trajectory_count", .. }), "{err:?}");
}

/// The file is read in pieces as the reader asks (never whole): for the
/// whole file, every cut and flipped bytes it gives exactly what reading
/// the same bytes from memory gives, set or error.
#[test]
fn reading_a_file_in_pieces_equals_reading_its_bytes() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("whole.mcap");
    write_good_file(&path);
    let bytes = fs::read(&path).expect("read");
    let probe = dir.path().join("probe.mcap");
    let outcome = |r: Result<TrajectorySet, McapError>| match r {
        Ok(set) => format!("{set:?}"),
        Err(e) => format!("{e:?}"),
    };
    let step = (bytes.len() / 53).max(1);
    let mut variants: Vec<Vec<u8>> = vec![bytes.clone()];
    for at in (0..bytes.len()).step_by(step).chain([1, 7, 8, bytes.len() - 1]) {
        variants.push(bytes[..at].to_vec());
        let mut flipped = bytes.clone();
        flipped[at] ^= 0x5a;
        variants.push(flipped);
    }
    for variant in &variants {
        fs::write(&probe, variant).expect("write");
        assert_eq!(
            outcome(read_trajectories(&probe)),
            outcome(read_trajectories_from_bytes(&probe, variant)),
            "{} bytes",
            variant.len()
        );
    }
}

/// Trajectories are handed on as they are read: an error from the first
/// one ends the read there.
#[test]
fn trajectories_are_handed_on_one_at_a_time() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("whole.mcap");
    let set = write_good_file(&path);
    assert!(set.trajectories.len() > 1);
    let (mut began, mut seen) = (false, Vec::new());
    let result = pedirl::store::mcap::read_trajectories_with(
        &path,
        |meta| {
            assert_eq!((meta.frame_rate, meta.description.as_str()), (set.frame_rate, set.description.as_str()));
            began = true;
            Ok(())
        },
        |t| {
            seen.push(t.id);
            Err(McapError::NotMcap { path: "stop".into() })
        },
    );
    assert!(began);
    assert!(matches!(result, Err(McapError::NotMcap { .. })), "{result:?}");
    assert_eq!(seen, [set.trajectories[0].id]);
}
