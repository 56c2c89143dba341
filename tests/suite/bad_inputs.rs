//! The bad-input catalogue (issue 8): one test per class of bad input. Each
//! checks the exact error variant at library level and, through the CLI, a
//! non-zero exit, a message naming the file and the line or field, and that
//! no output (nor a stray temporary file) is left behind.

use crate::common;

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use assert_cmd::Command;
use mcap::records::{MessageHeader, Metadata};

use pedirl::demos::import::{import_file, ImportError, ImportOptions, RepairKind, TraceFormat, MAX_LINE_BYTES};
use pedirl::irl::{Demonstrations, IrlConfig, IrlError, IrlModel, Prototypes};
use pedirl::learners::session::{train_sarsa, SessionError, TrainingOptions};
use pedirl::qfunction::QFunction;
use pedirl::scenario::{Scenario, ScenarioError};
use pedirl::store::checkpoint::{Checkpoint, CheckpointError};
use pedirl::store::lock::{DirLock, LockError};
use pedirl::store::mcap::{read_trajectories, McapError};
use pedirl::world::StateVector;

fn pedirl() -> Command {
    Command::cargo_bin("pedirl").expect("binary is built")
}

/// Names of the entries of `dir` (empty when it does not exist).
fn entries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|e| e.filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).collect())
        .unwrap_or_default()
}

/// Runs `cmd`, expects a non-zero exit and returns stderr.
fn fails(cmd: &mut Command) -> String {
    let out = cmd.assert().failure();
    String::from_utf8_lossy(&out.get_output().stderr).into_owned()
}

fn import_fixture(name: &str, format: TraceFormat) -> ImportError {
    import_file(&common::fixture(&format!("import/{name}")), format, &ImportOptions::default())
        .expect_err("the fixture is malformed")
}

/// `pedirl import` of `input` fails, names the file and `place`, and leaves
/// the output directory empty.
fn cli_import_fails(input: &Path, format: &str, place: &str) {
    let out = tempfile::tempdir().unwrap();
    let err =
        fails(pedirl().args(["import", "--format", format]).arg(input).arg("--out").arg(out.path().join("out.mcap")));
    let name = input.file_name().unwrap().to_string_lossy();
    assert!(err.contains(name.as_ref()) && err.contains(place), "`{name}` / `{place}` missing: {err}");
    assert!(entries(out.path()).is_empty(), "left behind: {:?}", entries(out.path()));
}

mod traces {
    use super::*;

    #[test]
    fn empty_file() {
        let err = import_fixture("empty.txt", TraceFormat::Juelich);
        assert!(matches!(err, ImportError::Empty { .. }), "{err:?}");
        cli_import_fails(&common::fixture("import/empty.txt"), "juelich", "no data rows");
    }

    #[test]
    fn header_only() {
        let err = import_fixture("header_only.csv", TraceFormat::Csv);
        assert!(matches!(err, ImportError::Empty { .. }), "{err:?}");
        cli_import_fails(&common::fixture("import/header_only.csv"), "csv", "no data rows");
    }

    #[test]
    fn missing_columns() {
        let err = import_fixture("missing_column.csv", TraceFormat::Csv);
        assert!(matches!(err, ImportError::MissingColumn { line: 1, .. }), "{err:?}");
        cli_import_fails(&common::fixture("import/missing_column.csv"), "csv", "line 1");
    }

    #[test]
    fn non_numeric_field() {
        let err = import_fixture("not_numeric.txt", TraceFormat::Juelich);
        assert!(matches!(err, ImportError::NotNumeric { line: 2, .. }), "{err:?}");
        cli_import_fails(&common::fixture("import/not_numeric.txt"), "juelich", "line 2");
    }

    #[test]
    fn nan_and_infinity() {
        let err = import_fixture("not_finite.txt", TraceFormat::Juelich);
        assert!(matches!(err, ImportError::NotFinite { line: 2, .. }), "{err:?}");
        cli_import_fails(&common::fixture("import/not_finite.txt"), "juelich", "line 2");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("inf.txt");
        std::fs::write(&path, "1 10 100.0 500.0 175.0\n1 11 inf 490.0 175.0\n").unwrap();
        let err = import_file(&path, TraceFormat::Juelich, &ImportOptions::default()).unwrap_err();
        assert!(matches!(err, ImportError::NotFinite { line: 2, .. }), "{err:?}");
        cli_import_fails(&path, "juelich", "line 2");
    }

    #[test]
    fn frames_going_backwards() {
        let err = import_fixture("backwards.txt", TraceFormat::Juelich);
        assert!(matches!(err, ImportError::FramesBackwards { line: 3, .. }), "{err:?}");
        cli_import_fails(&common::fixture("import/backwards.txt"), "juelich", "line 3");
    }

    #[test]
    fn duplicate_id_and_frame_with_conflicting_values() {
        let err = import_fixture("conflicting_duplicate.txt", TraceFormat::Juelich);
        assert!(matches!(err, ImportError::ConflictingDuplicate { line: 4, first_line: 2, .. }), "{err:?}");
        cli_import_fails(&common::fixture("import/conflicting_duplicate.txt"), "juelich", "line 4");
    }

    #[test]
    fn single_sample_pedestrian_is_a_counted_drop() {
        let path = common::fixture("import/juelich_good.txt");
        let (set, report) = import_file(&path, TraceFormat::Juelich, &ImportOptions::default()).unwrap();
        let single = report.repair(RepairKind::SingleSampleDropped).expect("the drop is reported");
        assert_eq!((single.count, single.pedestrians.clone()), (1, vec![3]));
        assert!(set.trajectories.iter().all(|t| t.id != 3));
        let dir = tempfile::tempdir().unwrap();
        let out = pedirl()
            .args(["import", "--format", "juelich", "--json"])
            .arg(&path)
            .arg("--out")
            .arg(dir.path().join("out.mcap"))
            .assert()
            .success();
        let json: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
        let repairs = json["repairs"].as_array().expect("repairs listed");
        assert!(
            repairs.iter().any(|r| r["kind"] == "single_sample_dropped" && r["pedestrians"] == serde_json::json!([3])),
            "{json}"
        );
    }

    #[test]
    fn implausible_speed_means_wrong_units() {
        let err = import_fixture("speed_in_centimetres.csv", TraceFormat::Csv);
        assert!(matches!(err, ImportError::ImplausibleSpeed { line: 3, .. }), "{err:?}");
        cli_import_fails(&common::fixture("import/speed_in_centimetres.csv"), "csv", "unit scale");
    }

    #[test]
    fn non_utf8_bytes() {
        let err = import_fixture("bad_utf8.txt", TraceFormat::Juelich);
        assert!(matches!(err, ImportError::InvalidUtf8 { line: 3, .. }), "{err:?}");
        cli_import_fails(&common::fixture("import/bad_utf8.txt"), "juelich", "line 3");
        let err = import_fixture("bad_utf8.csv", TraceFormat::Csv);
        assert!(matches!(err, ImportError::InvalidUtf8 { line: 4, .. }), "{err:?}");
    }

    #[test]
    fn a_line_just_over_the_limit() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("long.txt");
        let mut text = b"1 10 100.0 500.0 175.0\n1 11 ".to_vec();
        text.resize(text.len() - 5 + MAX_LINE_BYTES + 1, b'9');
        text.push(b'\n');
        std::fs::write(&path, &text).unwrap();
        // The CSV reader needs its header first (a header line is line 1).
        let csv = dir.path().join("long.csv");
        let mut csv_text = b"id,time,x,y\n1,0.1,1.0,1.0\n1,0.2,".to_vec();
        csv_text.resize(csv_text.len() + MAX_LINE_BYTES, b'9');
        csv_text.push(b'\n');
        std::fs::write(&csv, &csv_text).unwrap();
        // ETH files have 4 or 8 columns (errors come in file order).
        let eth = dir.path().join("long-eth.txt");
        let mut eth_text = b"10 1 100.0 500.0\n11 1 ".to_vec();
        eth_text.resize(eth_text.len() + MAX_LINE_BYTES, b'9');
        eth_text.push(b'\n');
        std::fs::write(&eth, &eth_text).unwrap();
        for (file, format, line) in
            [(&path, TraceFormat::Juelich, 2), (&csv, TraceFormat::Csv, 3), (&eth, TraceFormat::Eth, 2)]
        {
            let err = import_file(file, format, &ImportOptions::default()).unwrap_err();
            assert!(
                matches!(err, ImportError::LineTooLong { line: l, limit: MAX_LINE_BYTES, .. } if l == line),
                "{err:?}"
            );
        }
        cli_import_fails(&path, "juelich", "line 2");
    }
}

/// A generated trace whose third data line puts pedestrian 1
/// at `(x, y)` metres (the first two walk near the origin), as the format
/// writes it: Juelich in centimetres, CSV and ETH in metres.
fn trace_with_position(dir: &Path, format: TraceFormat, x: f64, y: f64) -> PathBuf {
    let (name, text) = match format {
        TraceFormat::Juelich => {
            ("trace.txt", format!("1 0 0.0 0.0 175.0\n1 1 5.0 0.0 175.0\n1 2 {:e} {:e} 175.0\n", x * 100.0, y * 100.0))
        }
        TraceFormat::Csv => ("trace.csv", format!("id,time,x,y\n1,0.0,0.0,0.0\n1,0.1,0.05,0.0\n1,0.2,{x:e},{y:e}\n")),
        TraceFormat::Eth => {
            ("trace.txt", format!("0.0\t1.0\t0.0\t0.0\n10.0\t1.0\t0.1\t0.0\n20.0\t1.0\t{x:e}\t{y:e}\n"))
        }
        TraceFormat::Mcap | TraceFormat::JupedsimSqlite => unreachable!("text formats only"),
    };
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

mod trace_limits {
    use super::*;
    use pedirl::scenario::MAX_COORDINATE;

    /// The class: any position beyond the simulator's coordinate range, in
    /// x or y, of either sign, just past the limit or absurdly far, in every
    /// text format, is refused naming the file and line; the CLI writes
    /// nothing.
    #[test]
    fn positions_beyond_the_coordinate_limit_are_refused_in_every_format() {
        let dir = tempfile::tempdir().unwrap();
        for format in [TraceFormat::Juelich, TraceFormat::Csv, TraceFormat::Eth] {
            for far in [MAX_COORDINATE * 1.001, 1e8, 1e39, 1e300] {
                for (x, y) in [(far, 0.0), (0.0, far), (-far, 0.0), (0.0, -far)] {
                    let path = trace_with_position(dir.path(), format, x, y);
                    // The CSV's header is line 1.
                    let line = if format == TraceFormat::Csv { 4 } else { 3 };
                    let err = import_file(&path, format, &ImportOptions::default()).unwrap_err();
                    assert!(
                        matches!(err, ImportError::CoordinateOutOfRange { line: l, .. } if l == line),
                        "{format:?} at ({x}, {y}): {err:?}"
                    );
                    assert!(err.to_string().contains(&format!("line {line}")), "{err}");
                }
            }
        }
        let path = trace_with_position(dir.path(), TraceFormat::Csv, 1e300, 0.0);
        cli_import_fails(&path, "csv", "line 4");
    }

    /// Positions up to the limit itself are imported (the check is not
    /// tighter than documented); the walk stays slow enough to pass the
    /// speed check.
    #[test]
    fn positions_at_the_limit_are_accepted() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("far.csv");
        let edge = MAX_COORDINATE;
        std::fs::write(&path, format!("id,time,x,y\n1,0.0,{},{edge}\n1,0.1,{edge},{edge}\n", edge - 0.1)).unwrap();
        let (set, _) = import_file(&path, TraceFormat::Csv, &ImportOptions::default()).unwrap();
        assert_eq!(set.trajectories.len(), 1);
    }

    /// The class: a file whose every pedestrian has a single sample (any
    /// number of them, in every text format) leaves no trajectory, which
    /// is an error naming the file, not an empty set written with exit 0.
    #[test]
    fn files_of_single_sample_pedestrians_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        for pedestrians in [1usize, 2, 17] {
            let files = [
                (
                    TraceFormat::Juelich,
                    "single.txt",
                    (0..pedestrians).map(|i| format!("{i} 0 1.0 2.0 175.0\n")).collect(),
                ),
                (
                    TraceFormat::Csv,
                    "single.csv",
                    std::iter::once("id,time,x,y\n".to_string())
                        .chain((0..pedestrians).map(|i| format!("{i},{}.0,1.0,2.0\n", i)))
                        .collect::<String>(),
                ),
                (
                    TraceFormat::Eth,
                    "single_eth.txt",
                    (0..pedestrians).map(|i| format!("{}.0\t{i}.0\t1.0\t2.0\n", 10 * i)).collect(),
                ),
            ];
            for (format, name, text) in files {
                let path = dir.path().join(name);
                std::fs::write(&path, text).unwrap();
                let err = import_file(&path, format, &ImportOptions::default()).unwrap_err();
                assert!(
                    matches!(err, ImportError::NoTrajectories { pedestrians: p, .. } if p == pedestrians),
                    "{format:?}, {pedestrians} pedestrians: {err:?}"
                );
            }
        }
        let path = dir.path().join("single.csv");
        cli_import_fails(&path, "csv", "two or more samples");
    }

    /// The class: a CSV header naming any column twice (the id, a
    /// coordinate, the time or an ignored extra, in any letter case) is
    /// refused naming the header line and both positions; empty names (a
    /// trailing comma) are not repeats.
    #[test]
    fn a_csv_header_naming_a_column_twice_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        for (header, first, second) in [
            ("id,time,x,y,x", 3, 5),
            ("id,time,x,Y,y", 4, 5),
            ("ID,time,x,y,id", 1, 5),
            ("id,time,time,x,y", 2, 3),
            ("id,time,x,y,note,NOTE", 5, 6),
        ] {
            let path = dir.path().join("repeated.csv");
            let row = vec!["1"; header.split(',').count()].join(",");
            std::fs::write(&path, format!("{header}\n{row}\n{row}\n")).unwrap();
            let err = import_file(&path, TraceFormat::Csv, &ImportOptions::default()).unwrap_err();
            assert!(
                matches!(err, ImportError::RepeatedColumn { line: 1, first: f, second: s, .. } if f == first && s == second),
                "{header}: {err:?}"
            );
        }
        let path = dir.path().join("trailing.csv");
        std::fs::write(&path, "id,time,x,y,,\n1,0.0,1.0,2.0,,\n1,0.1,1.1,2.0,,\n").unwrap();
        assert!(import_file(&path, TraceFormat::Csv, &ImportOptions::default()).is_ok());
        let path = dir.path().join("repeated.csv");
        std::fs::write(&path, "id,time,x,y,x\n1,0.0,1.0,2.0,3.0\n").unwrap();
        cli_import_fails(&path, "csv", "line 1");
    }
}

mod step_sizes {
    use super::*;
    use pedirl::learners::{SarsaConfig, SoftQConfig, MAX_STEP_SIZE};

    /// The class: a step size past the limit (just past, absurd, infinite,
    /// NaN, zero, negative) is refused by both learners' settings naming
    /// the field, and `pedirl train --alpha` exits non-zero writing nothing
    /// (`--alpha 1e30` used to train to NaN and exit 0).
    #[test]
    fn step_sizes_outside_zero_to_one_are_refused_naming_the_field() {
        for alpha in [MAX_STEP_SIZE * 1.0001, 2.0, 1e30, f64::INFINITY, f64::NAN, 0.0, -0.1] {
            let sarsa = SarsaConfig { alpha, ..SarsaConfig::default() }.validate().unwrap_err();
            assert!(sarsa.contains("sarsa.alpha"), "{alpha}: {sarsa}");
            let soft = SoftQConfig { alpha, ..SoftQConfig::default() }.validate().unwrap_err();
            assert!(soft.contains("soft_q.alpha"), "{alpha}: {soft}");
        }
        for alpha in [1e-6, 0.15, MAX_STEP_SIZE] {
            assert!(SarsaConfig { alpha, ..SarsaConfig::default() }.validate().is_ok(), "{alpha}");
            assert!(SoftQConfig { alpha, ..SoftQConfig::default() }.validate().is_ok(), "{alpha}");
        }
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("run");
        let err = fails(pedirl().args(common::TRAIN_OPEN_ROOM).args(["--alpha", "1e30"]).arg("--out").arg(&out));
        assert!(err.contains("alpha"), "{err}");
        assert!(!out.join("q.bin").exists(), "nothing trained is written");
    }
}

/// Writes an MCAP by hand: `channels` are (topic, schema name), `messages`
/// (channel index, JSON text); as in tests/mcap_roundtrip.rs.
fn write_by_hand(path: &Path, channels: &[(&str, &str)], messages: &[(usize, &str)]) {
    let mut w = mcap::Writer::new(BufWriter::new(std::fs::File::create(path).unwrap())).unwrap();
    let ids: Vec<u16> = channels
        .iter()
        .map(|(topic, schema)| {
            let schema_id = w.add_schema(schema, "jsonschema", b"{}").unwrap();
            w.add_channel(schema_id, topic, "json", &BTreeMap::new()).unwrap()
        })
        .collect();
    for (i, (channel, data)) in messages.iter().enumerate() {
        let header =
            MessageHeader { channel_id: ids[*channel], sequence: i as u32, log_time: i as u64, publish_time: i as u64 };
        w.write_to_known_channel(&header, data.as_bytes()).unwrap();
    }
    let metadata = [("format_version", "1"), ("description", "hand made"), ("trajectory_count", "1")];
    w.write_metadata(&Metadata {
        name: "pedirl.trajectory_set".into(),
        metadata: metadata.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect(),
    })
    .unwrap();
    w.finish().unwrap();
}

const INFO: &str = r#"{"trajectory_id":4,"origin":"o","kind":"k","sample_count":2}"#;
const SAMPLE_0: &str = r#"{"trajectory_id":4,"step":0,"time":0.0,"x":1.0,"y":2.0}"#;

mod mcap_files {
    use super::*;

    /// The MCAP error inside an import of `path`.
    fn import_mcap(path: &Path) -> McapError {
        match import_file(path, TraceFormat::Mcap, &ImportOptions::default()) {
            Err(ImportError::Mcap(e)) => *e,
            other => panic!("expected an MCAP error, got {other:?}"),
        }
    }

    /// Import, replay and IRL all refuse `path`, naming it and `what`, and
    /// write nothing.
    fn cli_refuses(path: &Path, what: &str) {
        cli_import_fails(path, "mcap", what);
        let out = tempfile::tempdir().unwrap();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let err = fails(
            pedirl()
                .args(["replay", "--scenario", "assets/maze.toml", "--traces"])
                .arg(path)
                .arg("--out")
                .arg(out.path().join("r.mcap")),
        );
        assert!(err.contains(&name) && err.contains(what), "{err}");
        let irl_out = out.path().join("irl");
        let err = fails(pedirl().args(["irl", "--iterations", "1", "--demos"]).arg(path).arg("--out").arg(&irl_out));
        assert!(err.contains(&name) && err.contains(what), "{err}");
        assert!(entries(out.path()).is_empty(), "left behind: {:?}", entries(out.path()));
    }

    fn good_file(dir: &Path) -> PathBuf {
        let path = dir.join("good.mcap");
        let set = read_trajectories(Path::new("data/maze-demos.mcap")).unwrap();
        pedirl::store::mcap::write_trajectories(&path, &set, None).unwrap();
        path
    }

    #[test]
    fn truncated() {
        let dir = tempfile::tempdir().unwrap();
        let bytes = std::fs::read(good_file(dir.path())).unwrap();
        let cut = dir.path().join("cut.mcap");
        std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
        assert!(matches!(import_mcap(&cut), McapError::Corrupt { .. }));
        cli_refuses(&cut, "truncated or corrupt");
    }

    #[test]
    fn wrong_magic() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("notes.mcap");
        std::fs::write(&path, "time,x,y\n0,1,2\n").unwrap();
        assert!(matches!(import_mcap(&path), McapError::NotMcap { .. }));
        cli_refuses(&path, "not an MCAP file");
    }

    #[test]
    fn unknown_schema() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("foreign.mcap");
        let channels = [("/pedirl/trajectory_info", "pedirl.TrajectoryInfo"), ("/pedirl/trajectory", "other.Point")];
        write_by_hand(&path, &channels, &[(0, INFO), (1, SAMPLE_0), (1, SAMPLE_0)]);
        assert!(matches!(import_mcap(&path), McapError::UnsupportedSchema { .. }));
        cli_refuses(&path, "other.Point");
    }

    #[test]
    fn message_not_matching_its_schema() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.mcap");
        let bad = r#"{"trajectory_id":4,"step":1,"time":"soon","x":1.5,"y":2.0}"#;
        let channels =
            [("/pedirl/trajectory_info", "pedirl.TrajectoryInfo"), ("/pedirl/trajectory", "pedirl.TrajectorySample")];
        write_by_hand(&path, &channels, &[(0, INFO), (1, SAMPLE_0), (1, bad)]);
        assert!(matches!(import_mcap(&path), McapError::BadMessage { .. }));
        cli_refuses(&path, "/pedirl/trajectory");
    }
}

mod scenarios {
    use super::*;

    fn open_toml() -> String {
        std::fs::read_to_string(common::fixture("scenarios/open.toml")).unwrap()
    }

    /// `text` fails `Scenario::load` and `pedirl scenario check`, both naming
    /// the file and `field`; returns the library error.
    fn refused(text: &str, field: &str) -> ScenarioError {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.toml");
        std::fs::write(&path, text).unwrap();
        let err = Scenario::load(&path).unwrap_err();
        let message = fails(pedirl().args(["scenario", "check"]).arg(&path));
        assert!(message.contains("bad.toml") && message.contains(field), "{message}");
        assert_eq!(entries(dir.path()), vec!["bad.toml".to_string()]);
        err
    }

    fn invalid_field(err: ScenarioError) -> String {
        match err {
            ScenarioError::Invalid { field, .. } => field,
            other => panic!("expected Invalid, got {other:?}"),
        }
    }

    #[test]
    fn unknown_keys() {
        let err = refused(&open_toml().replace("max_steps = 200", "max_steps = 200\nmax_stepz = 3"), "max_stepz");
        assert!(matches!(&err, ScenarioError::Parse { message, .. } if message.contains("line")), "{err:?}");
    }

    #[test]
    fn missing_fields() {
        let err = refused(&open_toml().replace("dt = 0.25\n", ""), "dt");
        assert!(matches!(err, ScenarioError::Parse { .. }), "{err:?}");
    }

    #[test]
    fn start_inside_a_wall() {
        let text = open_toml().replace("center = [1.2, 1.2], radius = 0.3", "center = [0.2, 1.2], radius = 0.1");
        assert_eq!(invalid_field(refused(&text, "start.region")), "start.region");
    }

    #[test]
    fn goal_unreachable() {
        let text = open_toml()
            + "\n[[walls]]\npoints = [[0.0, 3.0], [2.9, 3.0]]\n\n[[walls]]\npoints = [[3.3, 3.0], [6.0, 3.0]]\n";
        assert_eq!(invalid_field(refused(&text, "cannot be reached")), "goal");
    }

    #[test]
    fn dt_not_positive() {
        for dt in ["0.0", "-0.1"] {
            let text = open_toml().replace("dt = 0.25", &format!("dt = {dt}"));
            assert_eq!(invalid_field(refused(&text, "simulation.dt")), "simulation.dt");
        }
    }

    #[test]
    fn tile_width_zero() {
        let text = open_toml().replace("speed = 0.45", "speed = 0.0");
        assert!(invalid_field(refused(&text, "tile_coding.widths.speed")).starts_with("tile_coding.widths.speed"));
    }

    #[test]
    fn more_nearest_walls_than_walls() {
        let text = open_toml().replace("nearest_walls = 2", "nearest_walls = 5");
        assert_eq!(invalid_field(refused(&text, "simulation.nearest_walls")), "simulation.nearest_walls");
    }
}

/// Tiny IRL budgets for commands that are expected to fail early.
const TINY_IRL: [&str; 12] = [
    "--iterations",
    "1",
    "--first-episodes",
    "20",
    "--episodes",
    "10",
    "--rollouts",
    "4",
    "--baseline-episodes",
    "20",
    "--compare-rollouts",
    "2",
];

mod irl_options {
    use super::*;

    /// `pedirl irl` with `extra` fails naming `what` and writes nothing.
    fn irl_refuses(extra: &[&str], what: &str) {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("irl");
        let err = fails(pedirl().arg("irl").args(TINY_IRL).args(extra).arg("--out").arg(&out));
        assert!(err.contains(what), "`{what}` missing: {err}");
        assert!(!out.exists(), "left behind: {:?}", entries(&out));
    }

    #[test]
    fn more_prototypes_than_states() {
        let states = [StateVector::new(0.1, 0.0, 1.0), StateVector::new(0.2, 0.0, 1.0)];
        let err = Prototypes::check_count(&states, 5).unwrap_err();
        assert!(matches!(err, IrlError::TooManyPrototypes { requested: 5, distinct: 2 }), "{err:?}");
        irl_refuses(&["--prototypes", "5000"], "5000 prototypes");
        irl_refuses(&["--prototypes", "5000"], "demonstrations data/maze-demos.mcap");
    }

    #[test]
    fn zero_demonstrations_after_filtering() {
        let err = IrlModel::fit(&Demonstrations::default(), 0, &IrlConfig::fast()).unwrap_err();
        assert!(matches!(err, IrlError::NoDemonstrations), "{err:?}");
        let dir = tempfile::tempdir().unwrap();
        let empty = dir.path().join("none.mcap");
        pedirl::store::mcap::write_trajectories(&empty, &Default::default(), None).unwrap();
        let demos = empty.display().to_string();
        irl_refuses(&["--demos", &demos], "no demonstrations");
        irl_refuses(&["--demos", &demos], "none.mcap");
    }

    #[test]
    fn learning_rate_not_positive() {
        let err = IrlConfig { learning_rate: 0.0, ..IrlConfig::fast() }.validate().unwrap_err();
        assert!(matches!(err, IrlError::Config(_)), "{err:?}");
        irl_refuses(&["--lr", "0"], "learning rate must be positive");
        irl_refuses(&["--lr=-1"], "learning rate must be positive");
    }

    #[test]
    fn weight_decay_negative_or_not_finite_and_shared_update_outside_zero_to_one() {
        for weight_decay in [-0.1, f64::NAN, f64::INFINITY] {
            let err = IrlConfig { weight_decay, ..IrlConfig::fast() }.validate().unwrap_err();
            assert!(err.to_string().contains("weight_decay"), "{weight_decay}: {err}");
        }
        irl_refuses(&["--set", "irl.weight_decay=-1.0"], "weight_decay must be non-negative");
        for decay in [-0.1, f64::NAN, f64::INFINITY] {
            let err = IrlConfig { wall_weight_decay: Some(decay), ..IrlConfig::fast() }.validate().unwrap_err();
            assert!(err.to_string().contains("wall_weight_decay must be non-negative"), "{decay}: {err}");
        }
        irl_refuses(&["--set", "irl.wall_weight_decay=-1.0"], "wall_weight_decay must be non-negative");
        for decay in [-0.1, f64::NAN, f64::INFINITY] {
            let err = IrlConfig { action_weight_decay: Some(decay), ..IrlConfig::fast() }.validate().unwrap_err();
            assert!(err.to_string().contains("action_weight_decay must be non-negative"), "{decay}: {err}");
        }
        irl_refuses(&["--set", "irl.action_weight_decay=-1.0"], "action_weight_decay must be non-negative");
        irl_refuses(&["--set", "irl.walk_score_tie_break=bogus"], "irl.walk_score_tie_break");
        for shared_update in [-0.5, 1.5, f64::NAN] {
            let mut config = IrlConfig::fast();
            config.soft_q.shared_update = shared_update;
            let err = config.validate().unwrap_err();
            assert!(err.to_string().contains("soft_q.shared_update"), "{shared_update}: {err}");
        }
        irl_refuses(&["--set", "irl.soft_q.shared_update=2.0"], "soft_q.shared_update must lie in [0, 1]");
    }

    #[test]
    fn sigma_not_positive() {
        let err = IrlConfig { sigma: Some(0.0), ..IrlConfig::fast() }.validate().unwrap_err();
        assert!(matches!(err, IrlError::Config(_)), "{err:?}");
        irl_refuses(&["--sigma", "0"], "sigma must be positive");
    }
}

mod checkpoints {
    use super::*;

    /// Writes a checkpoint of `kind` and `version` for `fingerprint` into `dir`.
    fn fake_checkpoint(dir: &Path, kind: &'static str, version: u32, scenario: &Scenario, fingerprint: u64) {
        std::fs::create_dir_all(dir).unwrap();
        let q = QFunction::new(&scenario.q_spec());
        Checkpoint::new(dir, kind, version).save(1, fingerprint, &serde_json::json!({}), &q).unwrap();
    }

    fn refusal(dir: &Path, kind: &'static str, fingerprint: u64) -> String {
        match Checkpoint::new(dir, kind, 1).load::<serde_json::Value, QFunction>(fingerprint) {
            Err(CheckpointError::Refused { reason, .. }) => reason,
            other => panic!("expected a refusal, got {:?}", other.map(|(step, _, _)| step)),
        }
    }

    #[test]
    fn train_resume_refuses_another_scenario_and_another_version() {
        let open = common::open_room();
        let dir = tempfile::tempdir().unwrap();
        for (version, fingerprint, why) in [
            (1, open.fingerprint() ^ 1, "belongs to another scenario"),
            (99, open.fingerprint(), "version 99 is not supported"),
        ] {
            let out = dir.path().join(format!("v{version}"));
            fake_checkpoint(&out, "train", version, &open, fingerprint);
            assert!(refusal(&out, "train", open.fingerprint()).contains(why));
            let err = fails(pedirl().args(common::TRAIN_OPEN_ROOM).args(["--resume", "--out"]).arg(&out));
            assert!(err.contains("checkpoint.json") && err.contains(why), "{err}");
            for file in ["q.bin", "curve.csv", "summary.json"] {
                assert!(!out.join(file).exists(), "{file} written");
            }
            assert!(!entries(&out).iter().any(|e| e.ends_with(".tmp")), "{:?}", entries(&out));
        }
    }

    #[test]
    fn irl_resume_refuses_another_scenario_and_another_version() {
        let maze = common::maze();
        let dir = tempfile::tempdir().unwrap();
        for (version, fingerprint, why) in [
            (1, maze.fingerprint() ^ 1, "belongs to another scenario"),
            (99, maze.fingerprint(), "version 99 is not supported"),
        ] {
            let out = dir.path().join(format!("v{version}"));
            fake_checkpoint(&out, "irl", version, &maze, fingerprint);
            assert!(refusal(&out, "irl", maze.fingerprint()).contains(why));
            let err = fails(pedirl().arg("irl").args(TINY_IRL).arg("--resume").arg("--out").arg(&out));
            assert!(err.contains("checkpoint.json") && err.contains(why), "{err}");
            // Refused before the baseline is trained or anything is written.
            for file in ["baseline", "summary.json", "model.json", "iterations.csv", "best"] {
                assert!(!out.join(file).exists(), "{file} written");
            }
        }
    }
}

mod lock {
    use super::*;

    #[test]
    fn a_held_lock_stops_a_second_train_or_irl_in_the_same_directory() {
        let dir = tempfile::tempdir().unwrap();
        let held = DirLock::acquire(dir.path()).unwrap();

        let options = TrainingOptions { episodes: 1, eval_episodes: 1, ..Default::default() };
        let err = train_sarsa(&common::open_room(), &options, dir.path(), false, &mut |_, _, _| {}).unwrap_err();
        assert!(matches!(err, SessionError::Lock(LockError::Held { .. })), "{err:?}");

        let shown = dir.path().display().to_string();
        let err = fails(pedirl().args(common::TRAIN_OPEN_ROOM).args(["--out"]).arg(dir.path()));
        assert!(err.contains(&shown) && err.contains("another run holds this directory"), "{err}");
        let err = fails(pedirl().arg("irl").args(TINY_IRL).arg("--out").arg(dir.path()));
        assert!(err.contains(&shown) && err.contains("another run holds this directory"), "{err}");
        assert_eq!(entries(dir.path()), vec![".lock".to_string()], "nothing but the lock file");

        // Released on drop: the next run goes ahead. A child that another
        // test spawns while the lock is held carries a copy of its file
        // descriptor (and so the lock) from fork until exec closes it, which
        // under load can outlast the drop: a refusal is retried a few times.
        drop(held);
        let mut tries = 0;
        loop {
            let output = pedirl()
                .args(common::TRAIN_OPEN_ROOM)
                .args(["--eval-episodes", "1", "--out"])
                .arg(dir.path())
                .output()
                .unwrap();
            let stderr = String::from_utf8_lossy(&output.stderr);
            if output.status.success() {
                break;
            }
            tries += 1;
            assert!(tries < 20 && stderr.contains("another run holds this directory"), "{stderr}");
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
    }
}

/// Count and duration flags outside their documented limits
/// (docs/robustness.md, "Limits") fail at once naming the flag, at every
/// magnitude (0, just past the limit, 1e8, u64::MAX, float spellings), never
/// by a panic, a hang or an allocation failure.
mod limits {
    use super::*;

    fn refused(args: &[&str], flag: &str) {
        let out = pedirl().args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && out.status.code() != Some(101), "pedirl {args:?}: {}", out.status);
        assert!(!err.contains("panicked") && err.contains(flag), "pedirl {args:?}: {err}");
    }

    #[test]
    fn count_and_duration_flags_beyond_their_limits_are_refused_naming_the_flag() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out.mcap").display().to_string();
        let huge = ["0", "10001", "100000000", "1e8", "18446744073709551615"];
        for v in huge {
            refused(&["demos", "synth", "--walkers", v, "--out", &out], "--walkers");
        }
        for v in ["0", "1", "1001", "1e9", "18446744073709551615"] {
            let real = ["compare", "--real", "data/maze-demos.mcap", "--learned", "data/maze-demos.mcap"];
            refused(&[&real[..], &["--points", v]].concat(), "--points");
        }
        for v in ["0", "3601", "1e20", "inf", "NaN"] {
            refused(&["bench", "--seconds", v], "--seconds");
        }
        let grid = dir.path().join("grid").display().to_string();
        for (flag, v) in [("--iterations", "0"), ("--iterations", "1000000000000"), ("--demos", "100000000000")] {
            refused(&["grid", "maxent-5x5", flag, v, "--out", &grid], flag);
        }
        for (cmd, flag) in [("max-margin", "--runs"), ("projection-32x32", "--seeds"), ("learned-model", "--seeds")] {
            for v in ["0", "1001", "18446744073709551615"] {
                refused(&["grid", cmd, flag, v, "--out", &grid], flag);
            }
        }
        for v in ["1001", "4294967295"] {
            let input = "tests/fixtures/import/juelich_good.txt";
            refused(&["import", "--format", "juelich", input, "--max-gap-frames", v, "--out", &out], "max-gap-frames");
        }
        assert!(entries(dir.path()).is_empty(), "left behind: {:?}", entries(dir.path()));
    }

    #[test]
    fn library_limits_on_points_and_gaps_are_typed_errors() {
        use pedirl::analysis::compare::compare_paths;
        use pedirl::analysis::metrics::MAX_PATH_POINTS;
        use pedirl::analysis::AnalysisError;
        use pedirl::demos::import::MAX_GAP_FRAMES_LIMIT;
        let set = read_trajectories(&common::fixture("../../data/maze-demos.mcap")).unwrap();
        for points in [MAX_PATH_POINTS + 1, usize::MAX] {
            let err = compare_paths(&common::maze(), &set, &set, points).unwrap_err();
            assert!(matches!(err, AnalysisError::TooManyPoints { got, .. } if got == points), "{err}");
        }
        let mut options = ImportOptions::default();
        options.repair.max_gap_frames = MAX_GAP_FRAMES_LIMIT + 1;
        let err = import_file(&common::fixture("import/juelich_good.txt"), TraceFormat::Juelich, &options).unwrap_err();
        assert!(err.to_string().contains("max_gap_frames"), "{err}");
    }
}
