//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use pedirl::demos::import::{import_file, ImportOptions, TraceFormat};
use pedirl::demos::replay::ReplaySummary;
use pedirl::scenario::Scenario;
use pedirl::trajectory::TrajectorySet;
use pedirl::world::Sensor;

/// Waits until no one holds `dir`'s run lock, after a run "killed" by a
/// panic inside this test process (or any run that ended in it): its lock
/// file was closed by the unwinding, but another test of this binary that
/// spawns a process at that moment forks a child that shares the open file
/// (and so the lock) until the child's exec closes it. A resumed run
/// started in that window would find the directory held; a real resume, a
/// new process, cannot.
pub fn wait_until_unlocked(dir: &Path) {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    while pedirl::store::lock::DirLock::is_held(dir) {
        assert!(std::time::Instant::now() < deadline, "{}: still locked 30 s after the simulated kill", dir.display());
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
}

/// A tiny finished study on the default maze in `dir/irl` (`pedirl irl`
/// with the fast protocol's features: walkers with paces, the goal,
/// action and wall features; a few seconds).
pub fn tiny_irl_run(dir: &Path) -> PathBuf {
    let out = dir.join("irl");
    assert_cmd::Command::cargo_bin("pedirl")
        .expect("binary is built")
        .args(["irl", "--iterations", "2", "--first-episodes", "40", "--episodes", "20", "--rollouts", "4"])
        .args(["--baseline-episodes", "40", "--compare-rollouts", "2", "--prototypes", "16"])
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    out
}

/// Path of a file under tests/fixtures.
pub fn fixture(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join(rel)
}

/// The small open room scenario.
pub fn open_room() -> Scenario {
    Scenario::load(&fixture("scenarios/open.toml")).expect("open room fixture is valid")
}

/// The default maze.
pub fn maze() -> Scenario {
    Scenario::default_maze().expect("default maze is valid")
}

/// Name of the HERMES uni-directional recording.
pub const HERMES_UO: &str = "uo-050-180-180.txt";
/// Name of the HERMES bi-directional recording.
pub const HERMES_BO: &str = "bo-360-050-050.txt";

/// Set to 1, a missing recording fails the test that needs it instead of
/// skipping it (CI sets it: libtest hides a passing test's "skipping" line,
/// so a skip would otherwise go unseen).
pub const REQUIRE_DATA_VAR: &str = "PEDIRL_REQUIRE_DATA";

/// A file of a recording folder: `$var` if set, else `default` relative to
/// the package; `None` after printing why the calling test skips (a panic
/// under [`REQUIRE_DATA_VAR`]).
fn data_file(var: &str, default: &str, what: &str, name: &str) -> Option<PathBuf> {
    let dir = std::env::var_os(var)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(default));
    let path = dir.join(name);
    if path.is_file() {
        return Some(path);
    }
    let why = format!("{what} file {} not found (set {var})", path.display());
    assert!(std::env::var(REQUIRE_DATA_VAR).as_deref() != Ok("1"), "{why}, and {REQUIRE_DATA_VAR}=1 requires it");
    println!("skipping: {why}");
    None
}

/// A HERMES recording from `PEDIRL_HERMES_DIR` (default
/// `../shared/data/hermes` from the package), or `None` after printing why
/// the calling test skips.
pub fn hermes_file(name: &str) -> Option<PathBuf> {
    data_file("PEDIRL_HERMES_DIR", "../shared/data/hermes", "HERMES", name)
}

/// A file of the ETH univ scene from `PEDIRL_ETH_DIR` (default
/// `../shared/data/eth-univ` from the package), or `None` after printing
/// why the calling test skips.
pub fn eth_file(name: &str) -> Option<PathBuf> {
    data_file("PEDIRL_ETH_DIR", "../shared/data/eth-univ", "ETH", name)
}

/// Imports a recording into a scenario's frame and selects its
/// demonstrations, as `pedirl import --scenario` and `pedirl replay` do:
/// (everything imported, the selection).
pub fn import_demonstrations(path: &Path, format: TraceFormat, scenario: &Scenario) -> (TrajectorySet, TrajectorySet) {
    let options = ImportOptions::default().with_transform(scenario.demo_transform);
    let (all, report) = import_file(path, format, &options).unwrap_or_else(|e| panic!("{e}"));
    println!(
        "{}: {} pedestrians, {} samples read; {} and {} kept; repairs: {:?}",
        path.display(),
        report.pedestrians_read,
        report.samples_read,
        report.pedestrians_kept,
        report.samples_kept,
        report.repairs
    );
    let selected = scenario.demo_selection.select(&all).unwrap().set;
    (all, selected)
}

/// No recorded position may lie inside a wall. HERMES samples are at most
/// 0.13 m apart (2 m/s at 16 fps), so a sample pair can only straddle a
/// wall if one of them lies within 0.065 m of its centre line; the margin
/// asserted below rules that out. (ETH samples are 0.4 s apart; there the
/// replay's penetration check, on the resampled path, covers the gaps.)
pub fn assert_no_trace_inside_walls(scenario: &Scenario, set: &TrajectorySet) {
    let mut point = Sensor::new(&scenario.wall_segments(), scenario.goal, 0.0, 1);
    let mut closest = f64::INFINITY;
    for t in &set.trajectories {
        for s in &t.samples {
            point.wall_readings(s.position);
            closest = closest.min(point.clearance());
        }
    }
    println!("{}: closest recorded position to a wall face: {closest:.3} m", scenario.name);
    assert!(closest > 0.1, "{}: a trace comes within {closest} m of a wall face", scenario.name);
}

/// Prints the replay numbers docs/replay.md tabulates.
pub fn print_replay_summary(
    scenario: &Scenario,
    all: &TrajectorySet,
    selected: &TrajectorySet,
    summary: &ReplaySummary,
) {
    println!(
        "{}: selected {} of {}, replayed {}; penetration-free {} ({:.3}), deepest {:.3} m; \
         residuals speed mean {:.4} max {:.4} v_max, heading mean {:.4} max {:.4} rad; routes {:?}; goal {}",
        scenario.name,
        selected.trajectories.len(),
        all.trajectories.len(),
        summary.replayed,
        summary.penetration_free,
        summary.penetration_free_share,
        summary.max_penetration,
        summary.residuals.speed_mean,
        summary.residuals.speed_max,
        summary.residuals.heading_mean,
        summary.residuals.heading_max,
        summary.routes,
        summary.reached_goal
    );
}

/// `pedirl train` for 10 episodes in the open-room fixture (add `--out`).
pub const TRAIN_OPEN_ROOM: [&str; 5] =
    ["train", "--scenario", "tests/fixtures/scenarios/open.toml", "--episodes", "10"];

/// A study small enough for a test (a few seconds).
pub const TINY_STUDY: [&str; 14] = [
    "--iterations",
    "2",
    "--first-episodes",
    "40",
    "--episodes",
    "20",
    "--rollouts",
    "4",
    "--baseline-episodes",
    "40",
    "--compare-rollouts",
    "2",
    "--prototypes",
    "16",
];
