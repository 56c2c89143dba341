//! Scenario files: the default maze is valid and every class of bad
//! scenario is rejected with an error naming the file and field.

use crate::common;

use pedirl::scenario::{Scenario, ScenarioError, DEFAULT_SCENARIO_TOML};

const ORIGIN: &str = "test.toml";

fn open_toml() -> String {
    std::fs::read_to_string(common::fixture("scenarios/open.toml")).unwrap()
}

/// Parses `text`, expecting an `Invalid` error on `field`.
fn expect_invalid(text: &str, field: &str, reason_part: &str) {
    match Scenario::from_toml_str(text, ORIGIN) {
        Err(ScenarioError::Invalid { file, field: f, reason }) => {
            assert_eq!(file, ORIGIN);
            assert!(f.starts_with(field), "field `{f}`, expected `{field}` ({reason})");
            assert!(reason.contains(reason_part), "reason `{reason}` lacks `{reason_part}`");
        }
        other => panic!("expected Invalid on {field}, got {other:?}"),
    }
}

#[test]
fn default_maze_is_valid_and_has_the_corridor_layout() {
    let maze = Scenario::from_toml_str(DEFAULT_SCENARIO_TOML, ORIGIN).unwrap();
    let summary = maze.summary(ORIGIN).unwrap();
    assert_eq!(summary.wall_segments, 6);
    assert_eq!(summary.state_len, 9);
    assert_eq!(maze.routes[0].name, "corridor");
    // Straight shortcut below the walls is about 11 m minus the goal radius.
    assert!(summary.shortest_path > 9.5 && summary.shortest_path < 11.5, "{}", summary.shortest_path);
}

#[test]
fn unknown_keys_are_rejected_with_their_name() {
    let text = open_toml().replace("max_steps = 200", "max_steps = 200\nmax_stepz = 3");
    match Scenario::from_toml_str(&text, ORIGIN) {
        Err(ScenarioError::Parse { file, message }) => {
            assert_eq!(file, ORIGIN);
            assert!(message.contains("max_stepz"), "{message}");
            assert!(message.contains("line"), "{message}");
        }
        other => panic!("expected Parse error, got {other:?}"),
    }
}

#[test]
fn missing_fields_are_rejected() {
    let text = open_toml().replace("dt = 0.25\n", "");
    let err = Scenario::from_toml_str(&text, ORIGIN).unwrap_err();
    assert!(err.to_string().contains("dt"), "{err}");
}

#[test]
fn non_positive_dt_is_rejected() {
    expect_invalid(&open_toml().replace("dt = 0.25", "dt = 0.0"), "simulation.dt", "positive");
    expect_invalid(&open_toml().replace("dt = 0.25", "dt = -1.0"), "simulation.dt", "positive");
}

#[test]
fn zero_tile_width_is_rejected() {
    expect_invalid(&open_toml().replace("speed = 0.45", "speed = 0.0"), "tile_coding.widths.speed", "positive");
}

#[test]
fn degenerate_wall_is_rejected() {
    let text = open_toml() + "\n[[walls]]\npoints = [[2.0, 2.0], [2.0, 2.0]]\n";
    expect_invalid(&text, "walls[1].points", "degenerate");
}

#[test]
fn start_inside_a_wall_is_rejected() {
    let text = open_toml().replace("center = [1.2, 1.2], radius = 0.3", "center = [0.2, 1.2], radius = 0.1");
    expect_invalid(&text, "start.region", "wall segment");
}

#[test]
fn goal_overlapping_a_wall_is_rejected() {
    let text = open_toml().replace("center = [4.5, 4.5]", "center = [5.8, 4.5]");
    expect_invalid(&text, "goal", "overlaps wall");
}

#[test]
fn unreachable_goal_is_rejected() {
    // A wall across the room with a gap narrower than the agent.
    let text = open_toml()
        + "\n[[walls]]\npoints = [[0.0, 3.0], [2.9, 3.0]]\n\n[[walls]]\npoints = [[3.3, 3.0], [6.0, 3.0]]\n";
    expect_invalid(&text, "goal", "cannot be reached");
}

#[test]
fn unenclosed_arena_is_rejected() {
    let text = open_toml().replace(
        "points = [[0.0, 0.0], [6.0, 0.0], [6.0, 6.0], [0.0, 6.0], [0.0, 0.0]]",
        "points = [[0.0, 0.0], [6.0, 0.0], [6.0, 6.0], [0.0, 6.0]]",
    );
    expect_invalid(&text, "walls", "not enclosed");
}

#[test]
fn more_nearest_walls_than_walls_is_rejected() {
    let text = open_toml().replace("nearest_walls = 2", "nearest_walls = 5");
    expect_invalid(&text, "simulation.nearest_walls", "wall segments");
}

#[test]
fn load_names_the_missing_file() {
    let err = Scenario::load(std::path::Path::new("/nonexistent/maze.toml")).unwrap_err();
    assert!(err.to_string().contains("/nonexistent/maze.toml"), "{err}");
}

#[test]
fn oversized_tile_coding_is_rejected_before_any_allocation() {
    expect_invalid(
        &open_toml().replace("table_rows = 16384", "table_rows = 4000000000"),
        "tile_coding.table_rows",
        "GB",
    );
    expect_invalid(&open_toml().replace("tilings = 16", "tilings = 100000"), "tile_coding.tilings", "must lie in");
}

/// A file far larger than any scenario is refused after the limit, without
/// being read whole; non-UTF-8 bytes are refused with the file's name.
#[test]
fn an_oversized_or_binary_scenario_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("big.toml");
    let mut text = open_toml();
    text.push_str(&"#".repeat(pedirl::scenario::MAX_SCENARIO_BYTES as usize));
    std::fs::write(&big, text).unwrap();
    let err = Scenario::load(&big).unwrap_err();
    assert!(matches!(err, ScenarioError::Read { .. }), "{err:?}");
    assert!(err.to_string().contains("big.toml") && err.to_string().contains("too large for a scenario"), "{err}");

    let binary = dir.path().join("binary.toml");
    std::fs::write(&binary, b"name = \"\xff\"\n").unwrap();
    let err = Scenario::load(&binary).unwrap_err();
    assert!(err.to_string().contains("binary.toml") && err.to_string().contains("not UTF-8"), "{err}");
}

/// A 60 m x 60 m room with `segments` wall segments: the outer walls and a
/// serrated inner wall across it (one polyline), leaving the way round it.
fn room_with_segments(segments: usize) -> String {
    let inner = segments.saturating_sub(4).max(2);
    let points: Vec<String> = (0..=inner)
        .map(|i| {
            let x = 5.0 + 50.0 * i as f64 / inner as f64;
            let y = if i % 2 == 0 { 30.0 } else { 30.2 };
            format!("[{x}, {y}]")
        })
        .collect();
    open_toml()
        .replace("center = [1.2, 1.2], radius = 0.3", "center = [30.0, 10.0], radius = 0.3")
        .replace("center = [4.5, 4.5]", "center = [30.0, 50.0]")
        .replace(
            "points = [[0.0, 0.0], [6.0, 0.0], [6.0, 6.0], [0.0, 6.0], [0.0, 0.0]]",
            &format!(
                "points = [[0.0, 0.0], [60.0, 0.0], [60.0, 60.0], [0.0, 60.0], [0.0, 0.0]]\n\n[[walls]]\npoints = [{}]",
                points.join(", ")
            ),
        )
}

/// `scenario check` grew with walls x grid cells (606 segments took 158 s,
/// 20,000 never ended); each wall now visits only the cells along it. The
/// bound on the work is a unit test of `scenario::validate`; here
/// scenarios of thousands of segments validate (and route the shortest path
/// round the inner wall).
#[test]
fn scenarios_with_thousands_of_wall_segments_validate() {
    for segments in [600, 5_000, 20_000] {
        let text = room_with_segments(segments);
        let scenario = Scenario::from_toml_str(&text, ORIGIN).unwrap();
        let summary = scenario.summary(ORIGIN).unwrap();
        assert!(summary.wall_segments >= segments, "{} segments", summary.wall_segments);
        assert!(summary.shortest_path > 40.0, "goes round the inner wall: {}", summary.shortest_path);
    }
}

/// The maze with `key = value` set in `[section]` (replacing the line that
/// sets it).
fn maze_with(section_key: &str, value: &str) -> String {
    let (section, key) = section_key.split_once('.').unwrap();
    let mut in_section = false;
    DEFAULT_SCENARIO_TOML
        .lines()
        .map(|line| {
            if line.starts_with('[') {
                in_section = line.trim() == format!("[{section}]");
            }
            if in_section && line.split('=').next().is_some_and(|k| k.trim() == key) {
                format!("{key} = {value}")
            } else {
                line.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Physical plausibility limits (docs/robustness.md, "Limits"): values that
/// are finite but absurd are refused naming the field and the limit, at
/// every magnitude beyond it, not only at the reported ones.
#[test]
fn implausible_time_steps_speeds_and_rewards_are_refused_naming_field_and_limit() {
    use pedirl::scenario::{MAX_AGENT_SPEED, MAX_DT, MAX_REWARD, MIN_DT};
    let cases: Vec<(&str, Vec<f64>, &str)> = vec![
        ("simulation.dt", vec![1e-12, 1e-6, MIN_DT / 2.0, MAX_DT * 1.5, 1e300], "outside"),
        ("agent.max_speed", vec![MAX_AGENT_SPEED * 1.01, 1e3, 1e300], "faster than any pedestrian"),
        ("reward.goal", vec![MAX_REWARD * 2.0, 1e300, -1e300, -MAX_REWARD * 2.0], "exceeds"),
        ("reward.wall_contact", vec![-1e300, MAX_REWARD * 10.0], "exceeds"),
    ];
    for (field, values, reason) in cases {
        for value in values {
            expect_invalid(&maze_with(field, &format!("{value:e}")), field, reason);
        }
    }
    // At the limits themselves the maze still validates.
    for (field, value) in [("simulation.dt", MIN_DT), ("simulation.dt", MAX_DT), ("reward.goal", MAX_REWARD)] {
        Scenario::from_toml_str(&maze_with(field, &format!("{value:e}")), ORIGIN)
            .unwrap_or_else(|e| panic!("{field} = {value}: {e}"));
    }
}

#[test]
fn coordinates_beyond_the_f32_safe_range_are_refused_for_that_reason_in_every_point_field() {
    use pedirl::scenario::MAX_COORDINATE;
    // 1e39 is a finite f64 but an infinite f32.
    for far in [MAX_COORDINATE * 1.5, 1e10, 1e39, -1e39, 1e300] {
        let cases = [
            ("goal.center", maze_with("goal.center", &format!("[{far:e}, 2.0]"))),
            (
                "start.region",
                maze_with("start.region", &format!("{{ shape = \"disc\", center = [1.5, {far:e}], radius = 0.4 }}")),
            ),
            ("walls[0].points[1]", open_toml().replace("[6.0, 0.0]", &format!("[{far:e}, 0.0]"))),
        ];
        for (field, text) in cases {
            expect_invalid(&text, field, "beyond");
        }
    }
}

#[test]
fn a_goal_that_contains_or_touches_the_start_is_refused() {
    let shapes = [
        "{ shape = \"point\", at = [4.5, 4.5] }",
        "{ shape = \"point\", at = [4.9, 4.5] }",
        "{ shape = \"disc\", center = [3.6, 4.5], radius = 0.4 }",
        "{ shape = \"box\", min = [1.0, 1.0], max = [4.0, 4.2] }",
    ];
    for shape in shapes {
        let text = open_toml().replace("{ shape = \"disc\", center = [1.2, 1.2], radius = 0.3 }", shape);
        expect_invalid(&text, "goal", "overlaps the start region");
    }
}

/// Every shipped scenario loads by name from any directory (it is
/// embedded), equals its file in assets/, and an unknown name is refused
/// with the list of names.
#[test]
fn shipped_scenarios_load_by_name_and_an_unknown_name_lists_them() {
    use pedirl::scenario::SHIPPED_SCENARIOS;
    let assets = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets");
    let mut files: Vec<String> = std::fs::read_dir(&assets)
        .unwrap()
        .filter_map(|e| e.ok()?.path().file_stem().map(|s| s.to_string_lossy().into_owned()))
        .collect();
    files.sort();
    let mut names: Vec<String> = SHIPPED_SCENARIOS.iter().map(|(n, _)| n.to_string()).collect();
    names.sort();
    assert_eq!(names, files, "every file in assets/ is shipped, and only those");
    for (name, _) in SHIPPED_SCENARIOS {
        let by_name = Scenario::load_file_or_shipped(std::path::Path::new(name)).unwrap();
        let by_file = Scenario::load(&assets.join(format!("{name}.toml"))).unwrap();
        assert_eq!(by_name, by_file, "{name}");
    }
    let err = Scenario::load_file_or_shipped(std::path::Path::new("hermes-xx")).unwrap_err().to_string();
    assert!(err.contains("hermes-xx") && err.contains("hermes-bo") && err.contains("eth-univ"), "{err}");
    let dir = tempfile::tempdir().unwrap();
    let out = assert_cmd::Command::cargo_bin("pedirl")
        .unwrap()
        .current_dir(dir.path())
        .args(["scenario", "check", "hermes-bo"])
        .assert()
        .success();
    assert!(String::from_utf8_lossy(&out.get_output().stdout).contains("hermes-bo"));
}

#[test]
fn a_variant_extends_a_shipped_scenario_key_by_key() {
    let variant = "extends = \"hermes-uo-060\"\nname = \"uo-060-variant\"\n[simulation]\nmax_steps = 300\n";
    let scenario = Scenario::from_toml_str(variant, ORIGIN).unwrap();
    let base = Scenario::shipped("hermes-uo-060").unwrap().unwrap();
    assert_eq!(scenario.name, "uo-060-variant");
    assert_eq!(scenario.simulation.max_steps, 300);
    // The rest of [simulation] and every other table is the shipped one's.
    assert_eq!(scenario.simulation.dt, base.simulation.dt);
    assert_eq!(scenario.simulation.nearest_walls, base.simulation.nearest_walls);
    assert_eq!(scenario.walls, base.walls);
    assert_eq!(scenario.demo_selection, base.demo_selection);
    // The walkable-path variants the docs sweep over are such files.
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/sweeps/walkable-path/hermes-boa.toml");
    let boa = Scenario::load(std::path::Path::new(file)).unwrap();
    assert_eq!(boa.simulation.goal_sensing, pedirl::world::spec::GoalSensing::WalkablePath);
    assert_eq!(boa.walls, Scenario::shipped("hermes-boa").unwrap().unwrap().walls);

    expect_invalid("extends = \"hermes-nowhere\"\n", "extends", "shipped: ");
    expect_invalid("extends = 3\n", "extends", "name of a shipped scenario");
    // The merged scenario is validated like any other.
    expect_invalid("extends = \"hermes-uo-060\"\n[simulation]\nmax_steps = 0\n", "simulation.max_steps", "");
    // And an unknown key is still refused by name.
    let err = Scenario::from_toml_str("extends = \"maze\"\n[agent]\nradiuz = 1.0\n", ORIGIN).unwrap_err().to_string();
    assert!(err.contains("radiuz") && err.contains(ORIGIN), "{err}");
}
