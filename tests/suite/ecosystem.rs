//! The pedestrian-dynamics ecosystem: exports PedPy loads (checked with
//! PedPy itself: its individual speeds against pedirl's), JuPedSim SQLite
//! round trips and errors, walkable areas as WKT, the explicit import
//! frame, and `compare --irl DIR` without --learned.

use std::path::{Path, PathBuf};
use std::process::Command as Process;

use assert_cmd::Command;

use pedirl::analysis::metrics::individual_speeds;
use pedirl::demos::import::{import_file, ImportOptions, TraceFormat};
use pedirl::geometry::walkable::parse_walkable_area;
use pedirl::geometry::{segment_distance, Wall};
use pedirl::scenario::Scenario;
use pedirl::store::ecosystem::{read_jupedsim_sqlite, JUPEDSIM_DB_VERSION};
use pedirl::store::mcap::read_trajectories;
use pedirl::trajectory::TrajectorySet;

use crate::common::TRAIN_OPEN_ROOM;

const OPEN: &str = "tests/fixtures/scenarios/open.toml";
/// PedPy's speeds and pedirl's agree to this, m/s.
const SPEED_TOLERANCE: f64 = 1e-6;
/// Frame steps checked: 1 and 2 samples each side (0.5 s and 1 s at the
/// open room's 4 Hz).
const FRAME_STEPS: [usize; 2] = [1, 2];

fn pedirl() -> Command {
    Command::cargo_bin("pedirl").expect("binary is built")
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// Five rollouts of a briefly trained policy in the open room, in `dir`.
fn rollouts(dir: &Path) -> PathBuf {
    pedirl().args(TRAIN_OPEN_ROOM).args(["--eval-episodes", "1", "--out"]).arg(dir).assert().success();
    let mcap = dir.join("rollouts.mcap");
    pedirl()
        .args(["rollout", "--scenario", OPEN, "--episodes", "5", "--kind", "soft", "--policy"])
        .arg(dir.join("q.bin"))
        .arg("--out")
        .arg(&mcap)
        .assert()
        .success();
    mcap
}

fn export(format: &str, input: &Path, out: &Path, extra: &[&str]) -> String {
    let run =
        pedirl().args(["export", "--format", format]).arg(input).arg("--out").arg(out).args(extra).assert().success();
    String::from_utf8_lossy(&run.get_output().stdout).into_owned()
}

/// The Python with PedPy: `PEDIRL_PEDPY_PYTHON`, else the venv .ci/run
/// makes (target/pedpy-venv), else `python3`; `None` (after printing why)
/// when none imports pedpy, unless `PEDIRL_REQUIRE_PEDPY=1` (CI) makes
/// that a failure.
fn pedpy_python() -> Option<PathBuf> {
    let venv = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/pedpy-venv/bin/python");
    let candidates: Vec<PathBuf> = match std::env::var_os("PEDIRL_PEDPY_PYTHON") {
        Some(p) => vec![PathBuf::from(p)],
        None => vec![venv, PathBuf::from("python3")],
    };
    for python in &candidates {
        let ok = Process::new(python).args(["-c", "import pedpy"]).output().is_ok_and(|o| o.status.success());
        if ok {
            return Some(python.clone());
        }
    }
    let why = format!("no Python with PedPy among {candidates:?}");
    assert!(
        std::env::var("PEDIRL_REQUIRE_PEDPY").as_deref() != Ok("1"),
        "{why}, and PEDIRL_REQUIRE_PEDPY=1 requires one (pip install pedpy, see .ci/run)"
    );
    println!("skipping the PedPy checks: {why} (pip install pedpy, or set PEDIRL_PEDPY_PYTHON)");
    None
}

/// PedPy's view of an exported file (tests/peer/pedpy_check_export.py).
fn pedpy_load(python: &Path, kind: &str, file: &Path) -> serde_json::Value {
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/peer/pedpy_check_export.py");
    let out = Process::new(python)
        .arg(script)
        .arg(kind)
        .arg(file)
        .args(FRAME_STEPS.map(|n| n.to_string()))
        .output()
        .expect("python runs");
    assert!(out.status.success(), "PedPy failed on {}: {}", file.display(), String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("the script prints JSON")
}

/// pedirl's individual speeds of every trajectory with frame step `n`, as
/// (id, frame, speed) on the `fps` grid, sorted like PedPy's.
fn pedirl_speeds(set: &TrajectorySet, n: usize, fps: f64) -> Vec<(i64, i64, f64)> {
    let mut out = Vec::new();
    for t in &set.trajectories {
        for (k, v) in individual_speeds(t, n).unwrap().into_iter().enumerate() {
            out.push((t.id as i64, (t.samples[n + k].time * fps).round() as i64, v));
        }
    }
    out.sort_by_key(|&(id, frame, _)| (id, frame));
    out
}

#[test]
fn pedpy_loads_both_exports_of_a_rollout_with_pedirls_individual_speeds() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = rollouts(dir.path());
    let set = read_trajectories(&mcap).unwrap();
    let txt = dir.path().join("rollouts.txt");
    let sqlite = dir.path().join("rollouts.sqlite");
    export("pedpy-txt", &mcap, &txt, &[]);
    export("jupedsim-sqlite", &mcap, &sqlite, &["--scenario", OPEN]);
    let Some(python) = pedpy_python() else { return };
    let fps = 4.0;
    let area = Scenario::load(Path::new(OPEN)).unwrap().walkable_area().unwrap().area;
    for (kind, file) in [("pedpy-txt", &txt), ("jupedsim-sqlite", &sqlite)] {
        let loaded = pedpy_load(&python, kind, file);
        assert_eq!(loaded["frame_rate"].as_f64(), Some(fps), "{kind}: {loaded}");
        assert_eq!(loaded["rows"].as_u64(), Some(set.sample_count() as u64), "{kind}");
        if kind == "jupedsim-sqlite" {
            let pedpy_area = loaded["walkable_area"].as_f64().unwrap();
            assert!((pedpy_area - area).abs() < 1e-6, "PedPy's walkable area {pedpy_area} m^2, pedirl's {area}");
        }
        for n in FRAME_STEPS {
            let theirs = loaded["speeds"][n.to_string()].as_array().unwrap();
            let ours = pedirl_speeds(&set, n, fps);
            assert!(!ours.is_empty(), "no speeds to compare at frame step {n}");
            assert_eq!(
                theirs.len(),
                ours.len(),
                "{kind}, frame step {n}: PedPy has {} speeds, pedirl {}",
                theirs.len(),
                ours.len()
            );
            for (t, &(id, frame, v)) in theirs.iter().zip(&ours) {
                let (tid, tframe, tv) = (t[0].as_i64().unwrap(), t[1].as_i64().unwrap(), t[2].as_f64().unwrap());
                assert_eq!((tid, tframe), (id, frame), "{kind}, frame step {n}");
                assert!(
                    (tv - v).abs() <= SPEED_TOLERANCE,
                    "{kind}, n {n}, id {id}, frame {frame}: PedPy {tv}, pedirl {v}"
                );
            }
        }
        println!("PedPy {} read {kind} with pedirl's speeds ({} rows)", loaded["pedpy"], set.sample_count());
    }
}

#[test]
fn jupedsim_sqlite_export_imports_back_to_the_same_trajectories() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = rollouts(dir.path());
    let set = read_trajectories(&mcap).unwrap();
    let sqlite = dir.path().join("r.sqlite");
    let printed = export("jupedsim-sqlite", &mcap, &sqlite, &["--scenario", OPEN]);
    assert!(printed.contains("at 4 fps") && printed.contains("walkable area of scenario `open`"), "{printed}");
    let file = read_jupedsim_sqlite(&sqlite).unwrap();
    assert_eq!((file.version, file.fps, file.rows.len()), (Some(JUPEDSIM_DB_VERSION), 4.0, set.sample_count()));
    assert_eq!(file.geometry.len(), 1);
    parse_walkable_area(&file.geometry[0]).unwrap();

    let (back, report) = import_file(&sqlite, TraceFormat::JupedsimSqlite, &ImportOptions::default()).unwrap();
    assert_eq!(report.repairs, vec![]);
    assert!(report.transform.is_identity());
    let mut back = back.trajectories;
    back.sort_by_key(|t| t.id);
    let mut orig = set.trajectories.clone();
    orig.sort_by_key(|t| t.id);
    assert_eq!(back.len(), orig.len());
    for (b, o) in back.iter().zip(&orig) {
        assert_eq!(b.id, o.id);
        let positions = |t: &pedirl::trajectory::Trajectory| t.samples.iter().map(|s| s.position).collect::<Vec<_>>();
        assert_eq!(positions(b), positions(o), "positions of trajectory {} come back bit for bit", o.id);
        for (sb, so) in b.samples.iter().zip(&o.samples) {
            assert!((sb.time - so.time).abs() < 1e-12, "time {} vs {}", sb.time, so.time);
        }
    }

    // Through the command line, into the scenario's frame by default.
    let imported = dir.path().join("back.mcap");
    let run = pedirl()
        .args(["import", "--format", "jupedsim-sqlite"])
        .arg(&sqlite)
        .args(["--scenario", OPEN, "--json", "--out"])
        .arg(&imported)
        .assert()
        .success();
    let json: serde_json::Value = serde_json::from_slice(&run.get_output().stdout).unwrap();
    assert_eq!(json["frame"], "scenario");
    assert_eq!(json["format"], "jupedsim-sqlite");
    assert_eq!(json["transform"]["steps"].as_array().unwrap().len(), 0);
    assert_eq!(read_trajectories(&imported).unwrap().trajectories.len(), set.trajectories.len());
}

/// A JuPedSim-shaped database at `path` built by `sql`.
fn sqlite_with(path: &Path, sql: &str) {
    let con = rusqlite::Connection::open(path).unwrap();
    con.execute_batch(sql).unwrap();
}

const GOOD_TABLES: &str = "CREATE TABLE trajectory_data (frame INTEGER NOT NULL, id INTEGER NOT NULL, \
     pos_x REAL NOT NULL, pos_y REAL NOT NULL, ori_x REAL NOT NULL, ori_y REAL NOT NULL);
     CREATE TABLE metadata(key TEXT NOT NULL UNIQUE PRIMARY KEY, value TEXT NOT NULL);
     INSERT INTO metadata VALUES('version', '2'), ('fps', '10.0');
     INSERT INTO trajectory_data VALUES (0, 1, 1.0, 1.0, 1.0, 0.0), (1, 1, 1.1, 1.0, 1.0, 0.0), (2, 1, 1.2, 1.0, 1.0, 0.0);";

fn import_error(file: &Path, out: &Path) -> String {
    let run =
        pedirl().args(["import", "--format", "jupedsim-sqlite"]).arg(file).arg("--out").arg(out).assert().failure();
    assert!(!out.exists(), "nothing is written on error");
    String::from_utf8_lossy(&run.get_output().stderr).into_owned()
}

#[test]
fn malformed_jupedsim_files_are_refused_naming_file_table_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.mcap");

    let good = dir.path().join("good.sqlite");
    sqlite_with(&good, GOOD_TABLES);
    let (set, report) = import_file(&good, TraceFormat::JupedsimSqlite, &ImportOptions::default()).unwrap();
    assert_eq!((set.trajectories.len(), report.samples_kept, report.frame_rate), (1, 3, Some(10.0)));
    assert!((set.trajectories[0].samples[2].time - 0.2).abs() < 1e-12);

    let cases: [(&str, &str, &[&str]); 6] = [
        (
            "no_trajectories.sqlite",
            "CREATE TABLE metadata(key TEXT, value TEXT);",
            &["no table `trajectory_data`", "tables: metadata"],
        ),
        (
            "no_metadata.sqlite",
            "CREATE TABLE trajectory_data (frame INTEGER, id INTEGER, pos_x REAL, pos_y REAL);",
            &["no table `metadata`"],
        ),
        (
            "renamed_column.sqlite",
            "CREATE TABLE trajectory_data (frame INTEGER, id INTEGER, x REAL, pos_y REAL);
             CREATE TABLE metadata(key TEXT, value TEXT); INSERT INTO metadata VALUES('fps', '10');",
            &["table `trajectory_data` has no column `pos_x`", "columns: frame, id, x, pos_y"],
        ),
        (
            "no_fps.sqlite",
            "CREATE TABLE trajectory_data (frame INTEGER, id INTEGER, pos_x REAL, pos_y REAL);
             CREATE TABLE metadata(key TEXT, value TEXT); INSERT INTO trajectory_data VALUES (0, 1, 0.0, 0.0);",
            &["table `metadata` has no key `fps`"],
        ),
        (
            "text_position.sqlite",
            "CREATE TABLE trajectory_data (frame INTEGER, id INTEGER, pos_x REAL, pos_y REAL);
             CREATE TABLE metadata(key TEXT, value TEXT); INSERT INTO metadata VALUES('fps', '10');
             INSERT INTO trajectory_data VALUES (0, 1, 0.0, 0.0), (1, 1, 'left', 0.0);",
            &["table `trajectory_data`, column `pos_x`, row 2", "text \"left\""],
        ),
        (
            "empty.sqlite",
            "CREATE TABLE trajectory_data (frame INTEGER, id INTEGER, pos_x REAL, pos_y REAL);
             CREATE TABLE metadata(key TEXT, value TEXT); INSERT INTO metadata VALUES('fps', '10');",
            &["table `trajectory_data` has no rows"],
        ),
    ];
    for (name, sql, wanted) in cases {
        let file = dir.path().join(name);
        sqlite_with(&file, sql);
        let err = import_error(&file, &out);
        assert!(err.contains(name), "{name}: the error names the file: {err}");
        for w in wanted {
            assert!(err.contains(w), "{name}: expected {w:?} in: {err}");
        }
    }

    // A file cut short, and a file that is no database at all.
    let bytes = std::fs::read(&good).unwrap();
    let truncated = dir.path().join("truncated.sqlite");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let err = import_error(&truncated, &out);
    assert!(err.contains("truncated.sqlite") && err.contains("table"), "{err}");
    let text = dir.path().join("text.sqlite");
    std::fs::write(&text, "id frame x y\n1 0 0 0\n").unwrap();
    let err = import_error(&text, &out);
    assert!(err.contains("text.sqlite") && err.contains("not an SQLite database"), "{err}");
    let err = import_error(&dir.path().join("missing.sqlite"), &out);
    assert!(err.contains("missing.sqlite") && err.contains("cannot open"), "{err}");
    assert!(!dir.path().join("missing.sqlite").exists(), "a missing file is not created");
}

#[test]
fn exports_refuse_off_grid_times_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = rollouts(dir.path());
    let out = dir.path().join("x.txt");
    // 3 fps does not hold 0.25 s steps.
    let run = pedirl()
        .args(["export", "--format", "pedpy-txt", "--frame-rate", "3"])
        .arg(&mcap)
        .arg("--out")
        .arg(&out)
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&run.get_output().stderr).into_owned();
    assert!(err.contains("not on the 3 fps frame grid") && err.contains("x.txt"), "{err}");
    assert!(!out.exists());
    // A multiple of the rate is a finer grid and fine.
    let ok = export("pedpy-txt", &mcap, &out, &["--frame-rate", "8"]);
    assert!(ok.contains("at 8 fps"), "{ok}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("# framerate: 8 fps\n") && text.contains("x/m"), "{}", &text[..200.min(text.len())]);
}

/// Distance from `p` to the nearest wall centre line.
fn nearest_centre_line(walls: &[Wall], p: [f64; 2]) -> f64 {
    walls.iter().map(|w| segment_distance(w.a, w.b, p)).fold(f64::INFINITY, f64::min)
}

#[test]
fn the_documented_wkt_walkable_area_reproduces_hermes_bo_walls() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("from-wkt.toml");
    pedirl()
        .args(["scenario", "from-wkt", "docs/examples/hermes-bo-walkable.wkt", "--base", "hermes-bo", "--out"])
        .arg(&out)
        .assert()
        .success();
    let built = Scenario::load(&out).unwrap();
    let shipped = Scenario::load(Path::new("assets/hermes-bo.toml")).unwrap();
    let (a, b) = (built.wall_segments(), shipped.wall_segments());
    assert!(a.iter().all(|w| w.thickness == 0.1));
    // The same solid: every point of the floor plan is as far from the
    // walls of one as from those of the other (capsules of one thickness
    // around the same set of centre lines).
    let mut checked = 0;
    for i in 0..=360 {
        for j in 0..=150 {
            let p = [i as f64 * 0.05, j as f64 * 0.05];
            let (da, db) = (nearest_centre_line(&a, p), nearest_centre_line(&b, p));
            assert!((da - db).abs() < 1e-9, "at {p:?}: {da} m from the WKT's walls, {db} m from hermes-bo's");
            checked += 1;
        }
    }
    assert_eq!(checked, 361 * 151);
    assert_eq!((built.goal, &built.start, &built.routes), (shipped.goal, &shipped.start, &shipped.routes));
}

#[test]
fn a_scenario_s_walkable_area_as_wkt_is_its_free_floor() {
    let run = pedirl().args(["scenario", "wkt", "hermes-bo"]).assert().success();
    let wkt = String::from_utf8_lossy(&run.get_output().stdout).into_owned();
    assert!(wkt.starts_with("POLYGON"), "{wkt}");
    let area = parse_walkable_area(&wkt).unwrap();
    use geo::Contains;
    let inside = |p: [f64; 2]| area.contains(&geo::Point::new(p[0], p[1]));
    let scenario = Scenario::load(Path::new("assets/hermes-bo.toml")).unwrap();
    // The start, the goal, the corridor, both entrances and holding areas.
    for p in [[1.6, 3.6], scenario.goal.center, [8.6, 3.7], [1.15, 3.57], [15.95, 3.87], [0.6, 3.6], [16.5, 3.9]] {
        assert!(inside(p), "{p:?} is on the floor");
    }
    // Wall centre lines and the space behind the walls are not; a point
    // 0.06 m from a face is.
    for p in [[8.6, 1.85], [8.6, 5.55], [1.15, 2.9], [8.6, 1.0], [3.0, 7.35]] {
        assert!(!inside(p), "{p:?} is not on the floor");
    }
    assert!(inside([8.6, 1.96]) && inside([8.6, 5.44]));
    // Written to a file too.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("area.wkt");
    pedirl().args(["scenario", "wkt", "hermes-bo", "--out"]).arg(&file).assert().success();
    assert_eq!(std::fs::read_to_string(&file).unwrap().trim(), wkt.trim());
}

#[test]
fn walkable_areas_that_are_no_polygons_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.toml");
    for (text, wanted) in [
        ("LINESTRING (0 0, 1 1)", "expected a POLYGON or MULTIPOLYGON"),
        ("POLYGON ((0 0, 4 0, 0 4, 4 4, 0 0))", "not a valid polygon"),
        ("POLYGON ((0 0, 4 0", "not WKT"),
    ] {
        let wkt = dir.path().join("area.wkt");
        std::fs::write(&wkt, text).unwrap();
        let run = pedirl()
            .args(["scenario", "from-wkt"])
            .arg(&wkt)
            .args(["--base", OPEN, "--out"])
            .arg(&out)
            .assert()
            .failure();
        let err = String::from_utf8_lossy(&run.get_output().stderr).into_owned();
        assert!(err.contains(wanted) && err.contains("area.wkt"), "{text}: {err}");
        assert!(!out.exists());
    }
}

#[test]
fn the_import_frame_is_explicit_and_every_transform_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    let input = "tests/fixtures/import/juelich_good.txt";
    let out = dir.path().join("o.mcap");
    let import = |extra: &[&str]| {
        let mut cmd = pedirl();
        cmd.args(["import", "--format", "juelich", input, "--scenario", "assets/hermes-bo.toml"])
            .args(extra)
            .arg("--out")
            .arg(&out);
        cmd
    };
    // The old trap: a unit scale with a scenario whose transform also
    // swaps, mirrors and shifts is refused until the frame is said.
    let run = import(&["--unit-scale", "1"]).assert().failure();
    let err = String::from_utf8_lossy(&run.get_output().stderr).into_owned();
    assert!(err.contains("--frame recording") && err.contains("--frame scenario"), "{err}");
    assert!(!out.exists());

    let json = |extra: &[&str]| -> serde_json::Value {
        let run = import(&[extra, &["--json"]].concat()).assert().success();
        serde_json::from_slice(&run.get_output().stdout).unwrap()
    };
    let recording = json(&[]);
    assert_eq!(recording["frame"], "recording");
    let steps: Vec<&str> =
        recording["transform"]["steps"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert_eq!(
        steps,
        ["scale by 0.01 m per file unit", "swap x and y", "mirror y (y -> -y)", "add offset (8.6, 5.5) m"]
    );
    assert!(recording["transform_from"].as_str().unwrap().contains("[demo_transform]"));
    let moved = read_trajectories(&out).unwrap();

    let scenario_frame = json(&["--frame", "scenario", "--unit-scale", "0.01"]);
    assert_eq!(scenario_frame["frame"], "scenario");
    assert_eq!(scenario_frame["transform"]["steps"], serde_json::json!(["scale by 0.01 m per file unit"]));
    let kept = read_trajectories(&out).unwrap();
    // Pedestrian 1's first sample, (100, 500) cm: swapped, mirrored and
    // shifted in the recording frame, only scaled in the scenario's.
    let first = |set: &TrajectorySet| set.trajectories[0].samples[0].position;
    assert_eq!(first(&kept), [1.0, 5.0]);
    let [x, y] = first(&moved);
    assert!((x - 13.6).abs() < 1e-12 && (y - 4.5).abs() < 1e-12, "{x} {y}");

    // The text report says it too.
    let run = import(&[]).assert().success();
    let text = String::from_utf8_lossy(&run.get_output().stdout).into_owned();
    assert!(text.contains("frame: recording") && text.contains("swap x and y, then mirror y"), "{text}");
}

#[test]
fn compare_with_irl_dir_alone_compares_its_rollouts_with_its_real_traces() {
    let dir = tempfile::tempdir().unwrap();
    let run_dir = dir.path().join("run");
    pedirl().arg("run").args(crate::common::TINY_STUDY).arg("--out").arg(&run_dir).assert().success();
    let run = pedirl().args(["compare", "--json", "--irl"]).arg(&run_dir).assert().success();
    let json: serde_json::Value = serde_json::from_slice(&run.get_output().stdout).unwrap();
    assert_eq!(json["learned_file"].as_str().unwrap(), s(&run_dir.join("best").join("rollouts.mcap")));
    assert!(json["real_file"].as_str().is_some_and(|f| f.ends_with("maze-demos.mcap")), "{json}");
    assert!(json["paths"]["learned_paths"].as_u64().unwrap() > 0);
    assert!(json["features"]["p"].as_f64().is_some());
    // --learned still needs real traces from somewhere.
    let run = pedirl().args(["compare", "--learned"]).arg(run_dir.join("best/rollouts.mcap")).assert().failure();
    let err = String::from_utf8_lossy(&run.get_output().stderr).into_owned();
    assert!(err.contains("--learned needs --real"), "{err}");
}

/// The Python with JuPedSim: `PEDIRL_JUPEDSIM_PYTHON`; `None` (after
/// printing why) without it. JuPedSim is not installed by .ci/run.
fn jupedsim_python() -> Option<PathBuf> {
    let Some(python) = std::env::var_os("PEDIRL_JUPEDSIM_PYTHON").map(PathBuf::from) else {
        println!("skipping the JuPedSim round trip: set PEDIRL_JUPEDSIM_PYTHON to a Python with jupedsim and pedpy");
        return None;
    };
    let ok = Process::new(&python).args(["-c", "import jupedsim, pedpy"]).output().is_ok_and(|o| o.status.success());
    assert!(ok, "PEDIRL_JUPEDSIM_PYTHON={} does not import jupedsim and pedpy", python.display());
    Some(python)
}

/// docs/ecosystem.md's round trip: JuPedSim's CollisionFreeSpeedModel in
/// hermes-bo's WKT geometry, imported and compared with the real traces.
#[test]
fn a_jupedsim_run_in_the_exported_geometry_imports_and_compares() {
    let Some(recording) = crate::common::hermes_file("bo-360-050-050.txt") else { return };
    let Some(python) = jupedsim_python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let f = |name: &str| dir.path().join(name);
    pedirl()
        .args(["import", "--format", "juelich"])
        .arg(&recording)
        .args(["--scenario", "assets/hermes-bo.toml", "--out"])
        .arg(f("real.mcap"))
        .assert()
        .success();
    pedirl().args(["scenario", "wkt", "hermes-bo", "--out"]).arg(f("area.wkt")).assert().success();
    export("pedpy-txt", &f("real.mcap"), &f("starts.txt"), &["--scenario", "hermes-bo", "--selected"]);
    let run = Process::new(&python)
        .arg("tests/peer/jupedsim_hermes_bo.py")
        .arg("--wkt")
        .arg(f("area.wkt"))
        .arg("--starts")
        .arg(f("starts.txt"))
        .args(["--goal", "14.95", "1.2", "0.8", "--model", "cfsm", "--out"])
        .arg(f("cfsm.sqlite"))
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    pedirl()
        .args(["import", "--format", "jupedsim-sqlite"])
        .arg(f("cfsm.sqlite"))
        .args(["--scenario", "hermes-bo", "--out"])
        .arg(f("cfsm.mcap"))
        .assert()
        .success();
    let out = pedirl()
        .args(["compare", "--json", "--scenario", "assets/hermes-bo.toml", "--real"])
        .arg(f("real.mcap"))
        .arg("--learned")
        .arg(f("cfsm.mcap"))
        .assert()
        .success();
    let json: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    let paths = &json["paths"];
    assert_eq!((paths["learned_paths"].as_u64(), paths["real_traces"].as_u64()), (Some(61), Some(61)));
    let learned = &paths["learned"];
    assert!(learned["goal_share"].as_f64().unwrap() > 0.9, "{learned}");
    let procrustes = learned["procrustes_nearest_real"]["median"].as_f64().unwrap();
    assert!(procrustes < 1e-3, "JuPedSim's paths follow the corridor: Procrustes {procrustes}");
    println!("JuPedSim CollisionFreeSpeedModel on bo-360-050-050: Procrustes to nearest real, median {procrustes:.2e}");
}

#[test]
fn every_ring_of_a_walkable_area_becomes_a_wall_whose_face_is_the_ring() {
    use pedirl::geometry::walkable::walls_from_wkt;
    // A room with a pillar, drawn either way round: the exterior's wall
    // lies outside it, the hole's inside the hole.
    for wkt in [
        "POLYGON ((0 0, 10 0, 10 10, 0 10, 0 0), (4 4, 6 4, 6 6, 4 6, 4 4))",
        "POLYGON ((0 0, 0 10, 10 10, 10 0, 0 0), (4 4, 4 6, 6 6, 6 4, 4 4))",
    ] {
        let walls = walls_from_wkt(wkt, 0.2).unwrap();
        assert_eq!(walls.len(), 2, "{wkt}");
        let corners = |ring: &[[f64; 2]]| {
            let mut c: Vec<[i64; 2]> = ring[..ring.len() - 1]
                .iter()
                .map(|p| [(p[0] * 1e6).round() as i64, (p[1] * 1e6).round() as i64])
                .collect();
            c.sort();
            c
        };
        assert_eq!(walls[0].first(), walls[0].last(), "closed");
        let m = 1_000_000;
        assert_eq!(
            corners(&walls[0]),
            vec![
                [-m / 10, -m / 10],
                [-m / 10, 10 * m + m / 10],
                [10 * m + m / 10, -m / 10],
                [10 * m + m / 10, 10 * m + m / 10]
            ]
        );
        let (a, b) = (4 * m + m / 10, 6 * m - m / 10);
        assert_eq!(corners(&walls[1]), vec![[a, a], [a, b], [b, a], [b, b]]);
    }
    // Every part of a MULTIPOLYGON; a wall of no thickness is refused.
    let two = "MULTIPOLYGON (((0 0, 1 0, 1 1, 0 1, 0 0)), ((5 5, 6 5, 6 6, 5 6, 5 5)))";
    assert_eq!(walls_from_wkt(two, 0.1).unwrap().len(), 2);
    assert!(walls_from_wkt(two, 0.0).unwrap_err().to_string().contains("thickness"));
}
