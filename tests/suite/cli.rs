//! The `pedirl` binary end to end: exit codes, outputs and error messages.

use crate::common;

use assert_cmd::Command;

fn pedirl() -> Command {
    Command::cargo_bin("pedirl").expect("binary is built")
}

#[test]
fn scenario_check_accepts_the_default_maze() {
    let out = pedirl().args(["scenario", "check", "assets/maze.toml"]).assert().success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    assert!(text.contains("scenario `maze` is valid"), "{text}");
    assert!(text.contains("6 segments"), "{text}");
}

#[test]
fn scenario_check_rejects_a_bad_file_naming_it_and_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    let text =
        std::fs::read_to_string(common::fixture("scenarios/open.toml")).unwrap().replace("dt = 0.25", "dt = -0.1");
    std::fs::write(&bad, text).unwrap();
    let out = pedirl().args(["scenario", "check"]).arg(&bad).assert().failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains("bad.toml") && err.contains("simulation.dt"), "{err}");
}

#[test]
fn train_writes_its_outputs_and_prints_a_json_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = pedirl()
        .args(["train", "--scenario", "tests/fixtures/scenarios/open.toml", "--episodes", "150", "--seed", "2"])
        .args(["--eval-episodes", "10", "--json", "--out"])
        .arg(dir.path())
        .assert()
        .success();
    let summary: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(summary["episodes"], 150);
    assert_eq!(summary["algo"], "sarsa");
    assert!(summary["env_steps"].as_u64().unwrap() > 150);
    assert!(summary["steps_per_second"].as_f64().unwrap() > 0.0);
    for file in ["q.bin", "curve.csv", "summary.json"] {
        assert!(dir.path().join(file).exists(), "{file} missing");
    }
    let curve = std::fs::read_to_string(dir.path().join("curve.csv")).unwrap();
    assert_eq!(curve.lines().count(), 1 + 2, "header plus two windows of 100 and 50:\n{curve}");
}

#[test]
fn rollout_records_episodes_that_read_back_from_mcap() {
    let dir = tempfile::tempdir().unwrap();
    pedirl()
        .args([
            "train",
            "--scenario",
            "tests/fixtures/scenarios/open.toml",
            "--episodes",
            "100",
            "--eval-episodes",
            "1",
            "--out",
        ])
        .arg(dir.path())
        .assert()
        .success();
    let mcap = dir.path().join("rollout.mcap");
    pedirl()
        .args(["rollout", "--scenario", "tests/fixtures/scenarios/open.toml", "--episodes", "5", "--policy"])
        .arg(dir.path().join("q.bin"))
        .arg("--out")
        .arg(&mcap)
        .assert()
        .success();
    let set = pedirl::store::mcap::read_trajectories(&mcap).unwrap();
    assert_eq!(set.trajectories.len(), 5);
    for t in &set.trajectories {
        assert!(t.len() >= 2);
        assert!(t.samples[1..].iter().all(|s| s.action.is_some() && s.reward.is_some() && s.heading.is_some()));
    }
}

/// `rollout --starts DEMOS` starts every episode where a demonstration
/// starts; without it, by the scenario's start rule.
#[test]
fn rollout_starts_from_the_demonstrations_first_states_when_told() {
    let dir = tempfile::tempdir().unwrap();
    pedirl().args(["train", "--episodes", "30", "--eval-episodes", "1", "--out"]).arg(dir.path()).assert().success();
    let demos = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/maze-demos.mcap");
    let starts = maze_demo_starts();
    assert!(!starts.is_empty());
    let firsts = |extra: &[&std::ffi::OsStr]| {
        let mcap = dir.path().join("rollout.mcap");
        let _ = std::fs::remove_file(&mcap);
        pedirl()
            .args(["rollout", "--episodes", "8", "--policy"])
            .arg(dir.path().join("q.bin"))
            .arg("--out")
            .arg(&mcap)
            .args(extra)
            .assert()
            .success();
        let set = pedirl::store::mcap::read_trajectories(&mcap).unwrap();
        set.trajectories.iter().map(|t| t.samples[0].position).collect::<Vec<_>>()
    };
    let demonstrated = firsts(&["--starts".as_ref(), demos.as_os_str()]);
    assert!(demonstrated.iter().all(|p| starts.contains(p)), "{demonstrated:?}");
    let by_rule = firsts(&[]);
    assert!(by_rule.iter().all(|p| !starts.contains(p)), "{by_rule:?}");
}

/// Where the shipped maze demonstrations start, as the simulator replays
/// them (the starts `rollout --starts` uses).
fn maze_demo_starts() -> Vec<[f64; 2]> {
    let demos = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/maze-demos.mcap");
    let scenario = pedirl::scenario::Scenario::default_maze().unwrap();
    let replayed = pedirl::study::ReplayedDemonstrations::load(&scenario, &demos).unwrap();
    replayed.demonstrations(&scenario).starts().iter().map(|s| s.position).collect()
}

#[test]
fn rollout_refuses_a_policy_from_another_scenario_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    pedirl().args(common::TRAIN_OPEN_ROOM).args(["--eval-episodes", "1", "--out"]).arg(dir.path()).assert().success();
    let mcap = dir.path().join("rollout.mcap");
    let out = pedirl()
        .args(["rollout", "--episodes", "2", "--policy"])
        .arg(dir.path().join("q.bin"))
        .arg("--out")
        .arg(&mcap)
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains("q.bin") && err.contains("another scenario"), "{err}");
    assert!(!mcap.exists());
}

#[test]
fn import_writes_a_readable_mcap_and_reports_repairs() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = dir.path().join("good.mcap");
    let out = pedirl()
        .args(["import", "--format", "juelich", "tests/fixtures/import/juelich_good.txt", "--out"])
        .arg(&mcap)
        .assert()
        .success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    assert!(text.contains("pedestrians: 3 read, 2 kept"), "{text}");
    assert!(text.contains("duplicate_removed") && text.contains("gap_interpolated"), "{text}");
    let set = pedirl::store::mcap::read_trajectories(&mcap).unwrap();
    assert_eq!(set.trajectories.len(), 2);

    // --json prints the report itself.
    let out = pedirl()
        .args(["import", "--format", "juelich", "tests/fixtures/import/juelich_good.txt", "--json", "--out"])
        .arg(&mcap)
        .assert()
        .success();
    let report: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(report["pedestrians_kept"], 2);
    assert_eq!(report["format"], "juelich");
}

#[test]
fn import_applies_the_scenarios_transform_and_round_trips_mcap() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("shifted.toml");
    let text = std::fs::read_to_string(common::fixture("scenarios/open.toml")).unwrap();
    std::fs::write(&scenario, format!("{text}\n[demo_transform]\noffset = [3.0, 1.0]\n")).unwrap();
    let (plain, shifted) = (dir.path().join("plain.mcap"), dir.path().join("shifted.mcap"));
    for (out, with_scenario) in [(&plain, false), (&shifted, true)] {
        let mut cmd = pedirl();
        cmd.args(["import", "--format", "juelich", "tests/fixtures/import/juelich_4col.txt", "--out"]).arg(out);
        if with_scenario {
            cmd.arg("--scenario").arg(&scenario);
        }
        cmd.assert().success();
    }
    let (a, b) = (
        pedirl::store::mcap::read_trajectories(&plain).unwrap(),
        pedirl::store::mcap::read_trajectories(&shifted).unwrap(),
    );
    let (p, q) = (a.trajectories[0].samples[0].position, b.trajectories[0].samples[0].position);
    assert!((q[0] - p[0] - 3.0).abs() < 1e-12 && (q[1] - p[1] - 1.0).abs() < 1e-12, "{p:?} {q:?}");

    // MCAP in, MCAP out: the same trajectories.
    let again = dir.path().join("again.mcap");
    pedirl().args(["import", "--format", "mcap"]).arg(&shifted).arg("--out").arg(&again).assert().success();
    assert_eq!(pedirl::store::mcap::read_trajectories(&again).unwrap(), b);
}

#[test]
fn import_of_a_malformed_file_fails_naming_file_and_line_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = dir.path().join("bad.mcap");
    let out = pedirl()
        .args(["import", "--format", "juelich", "tests/fixtures/import/not_numeric.txt", "--out"])
        .arg(&mcap)
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains("not_numeric.txt") && err.contains("line 2"), "{err}");
    assert!(!mcap.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "no temporary file left");

    // A broken options file names itself.
    let options = dir.path().join("options.toml");
    std::fs::write(&options, "frame_rate = 16.0\nframe_rat = 2\n").unwrap();
    let out = pedirl()
        .args(["import", "--format", "juelich", "tests/fixtures/import/juelich_4col.txt", "--options"])
        .arg(&options)
        .arg("--out")
        .arg(&mcap)
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains("options.toml") && err.contains("frame_rat"), "{err}");
    assert!(!mcap.exists());
}

#[test]
fn replay_writes_its_files_and_warns_about_walks_through_walls() {
    use pedirl::trajectory::{Trajectory, TrajectorySample, TrajectorySet, TrajectorySource};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("replay");
    let run = pedirl()
        .args(["replay", "--scenario", "assets/maze.toml", "--traces", "data/maze-demos.mcap", "--json", "--out"])
        .arg(&out)
        .assert()
        .success();
    let summary: serde_json::Value = serde_json::from_slice(&run.get_output().stdout).unwrap();
    assert_eq!(summary["replayed"], 30);
    assert_eq!(summary["penetration_free_share"], 1.0);
    assert!(out.join("summary.json").exists());
    let replay = pedirl::demos::replay::ReplaySet::load(&out).unwrap();
    assert_eq!(replay.demos.len(), 30);

    // A walk straight up through the corridor's walls.
    let through = Trajectory {
        id: 42,
        samples: (0..=56).map(|i| TrajectorySample::at(i as f64 / 16.0, [5.0, 3.0 + i as f64 / 16.0])).collect(),
        source: TrajectorySource { origin: "test".into(), kind: "test".into() },
    };
    let traces = dir.path().join("through.mcap");
    let set = TrajectorySet { trajectories: vec![through], frame_rate: Some(16.0), description: "test".into() };
    pedirl::store::mcap::write_trajectories(&traces, &set, None).unwrap();
    let run = pedirl()
        .args(["replay", "--all", "--traces"])
        .arg(&traces)
        .arg("--out")
        .arg(dir.path().join("through"))
        .assert()
        .success();
    let err = String::from_utf8_lossy(&run.get_output().stderr).to_string();
    assert!(err.contains("warning: trajectory 42") && err.contains("t = 1.00 s"), "{err}");
    let text = String::from_utf8_lossy(&run.get_output().stdout).to_string();
    assert!(text.contains("0 of 1 (0.0%)"), "{text}");
}

#[test]
fn demos_synth_is_seeded_and_writes_mcap() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.mcap"), dir.path().join("b.mcap"));
    for out in [&a, &b] {
        pedirl()
            .args(["demos", "synth", "--scenario", "assets/maze.toml", "--walkers", "3", "--seed", "9", "--out"])
            .arg(out)
            .assert()
            .success();
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let set = pedirl::store::mcap::read_trajectories(&a).unwrap();
    assert_eq!(set.trajectories.len(), 3);
    // A scenario without a route is refused, and nothing is written.
    let c = dir.path().join("c.mcap");
    let out = pedirl()
        .args(["demos", "synth", "--scenario", "tests/fixtures/scenarios/open.toml", "--out"])
        .arg(&c)
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains("routes"), "{err}");
    assert!(!c.exists());
}

#[test]
fn import_takes_csv_columns_and_frame_rate_from_flags_or_an_options_file() {
    let dir = tempfile::tempdir().unwrap();
    let by_flags = dir.path().join("flags.mcap");
    pedirl()
        .args(["import", "--format", "csv", "tests/fixtures/import/tracks_custom.csv", "--frame-rate", "10"])
        .args(["--csv-delimiter", ";", "--csv-id", "person", "--csv-frame", "frame_no", "--csv-x", "pos_x"])
        .args(["--csv-y", "pos_y", "--out"])
        .arg(&by_flags)
        .assert()
        .success();
    let options = dir.path().join("options.toml");
    std::fs::write(
        &options,
        "frame_rate = 10.0\n[csv]\ndelimiter = ';'\nid = 'person'\nframe = 'frame_no'\nx = 'pos_x'\ny = 'pos_y'\n",
    )
    .unwrap();
    let by_file = dir.path().join("file.mcap");
    pedirl()
        .args(["import", "--format", "csv", "tests/fixtures/import/tracks_custom.csv", "--options"])
        .arg(&options)
        .arg("--out")
        .arg(&by_file)
        .assert()
        .success();
    let a = pedirl::store::mcap::read_trajectories(&by_flags).unwrap();
    let b = pedirl::store::mcap::read_trajectories(&by_file).unwrap();
    assert_eq!(a.trajectories, b.trajectories);
    assert_eq!(a.trajectories[0].id, 7);
    assert!((a.trajectories[0].samples[2].time - 10.2).abs() < 1e-12);
}

#[test]
fn irl_runs_end_to_end_on_the_default_maze_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let small = [
        "--iterations",
        "2",
        "--first-episodes",
        "100",
        "--episodes",
        "40",
        "--rollouts",
        "10",
        "--prototypes",
        "16",
        "--baseline-episodes",
        "200",
        "--compare-rollouts",
        "5",
        "--json",
    ];
    let out = pedirl().arg("irl").args(small).arg("--out").arg(dir.path()).assert().success();
    let summary: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(summary["irl"]["iterations"], 2);
    assert_eq!(summary["irl"]["prototypes"], 16);
    assert_eq!(summary["irl"]["demonstrated_route"], "corridor");
    assert_eq!(summary["demonstrations"], 30);
    assert_eq!(summary["baseline"]["episodes"], 5);
    for file in [
        "summary.json",
        "iterations.csv",
        "iterations.jsonl",
        "model.json",
        "best/q.bin",
        "best/reward.json",
        "best/rollouts.mcap",
        "baseline/q.bin",
    ] {
        assert!(dir.path().join(file).exists(), "{file} missing");
    }
    assert_eq!(std::fs::read_to_string(dir.path().join("iterations.csv")).unwrap().lines().count(), 3);
    let rollouts = pedirl::store::mcap::read_trajectories(&dir.path().join("best/rollouts.mcap")).unwrap();
    assert_eq!(rollouts.trajectories.len(), 5);

    // `pedirl compare` reads the run: P of the best iteration, P_random,
    // and the best rollouts against the demonstrations.
    let out = pedirl()
        .args(["compare", "--real", "data/maze-demos.mcap", "--random-draws", "50", "--json", "--irl"])
        .arg(dir.path())
        .arg("--learned")
        .arg(dir.path().join("best/rollouts.mcap"))
        .assert()
        .success();
    let report: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(report["features"]["iteration"], summary["irl"]["best"]["iteration"]);
    assert_eq!(
        report["features"]["features"],
        16 + 1 + 1 + pedirl::irl::ACTION_FEATURES + 1 + 1,
        "16 prototypes, the bias and goal features, the action features, the wall and contact features"
    );
    let p = report["features"]["p"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&p), "{p}");
    assert!(report["features"]["p_random"].as_f64().unwrap() > 0.0);
    assert_eq!(report["paths"]["learned_paths"], 5);

    // Without --real, from another folder: the run recorded the shipped
    // demonstrations by name, which the binary embeds.
    let elsewhere = tempfile::tempdir().unwrap();
    let out = pedirl()
        .current_dir(elsewhere.path())
        .args(["compare", "--random-draws", "50", "--json", "--irl"])
        .arg(dir.path())
        .assert()
        .success();
    let embedded: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(embedded["paths"]["real_traces"], report["paths"]["real_traces"]);

    // A finished run resumes to itself: its loop is not run again
    // (irl-finished.json holds its summary, wall time included).
    let again = pedirl().arg("irl").args(small).arg("--resume").arg("--out").arg(dir.path()).assert().success();
    let resumed: serde_json::Value = serde_json::from_slice(&again.get_output().stdout).unwrap();
    assert_eq!(resumed["irl"], summary["irl"]);
}

#[test]
fn irl_refuses_more_prototypes_than_demonstration_states() {
    let dir = tempfile::tempdir().unwrap();
    let out = pedirl()
        .args(["irl", "--prototypes", "5000", "--baseline-episodes", "10", "--out"])
        .arg(dir.path())
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains("5000 prototypes") && err.contains("701 distinct states"), "{err}");
    assert!(!dir.path().join("baseline").exists(), "nothing is trained before the settings are checked");
}

#[test]
fn compare_of_the_demonstrations_with_themselves_finds_zero_distances() {
    let dir = tempfile::tempdir().unwrap();
    let out_file = dir.path().join("compare.json");
    let out = pedirl()
        .args(["compare", "--real", "data/maze-demos.mcap", "--learned", "data/maze-demos.mcap", "--points", "40"])
        .arg("--out")
        .arg(&out_file)
        .assert()
        .success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    assert!(
        text.contains("Procrustes to nearest real") && text.contains("30 learned paths vs 30 real traces"),
        "{text}"
    );
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&out_file).unwrap()).unwrap();
    let paths = &report["paths"];
    assert_eq!(paths["points"], 40);
    assert_eq!(paths["paths"].as_array().unwrap().len(), 30);
    for p in paths["paths"].as_array().unwrap() {
        for key in ["procrustes_nearest_real", "frechet_nearest_real", "dtw_nearest_real"] {
            assert!(p[key].as_f64().unwrap().abs() < 1e-9, "{key}: {p}");
        }
        assert_eq!(p["nearest_real_id"], p["id"]);
    }
    let learned = &paths["learned"];
    assert!((learned["path_length_ratio"]["mean"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    assert_eq!(learned["speed_ks_pooled"].as_f64().unwrap(), 0.0);
    assert_eq!(learned["clearance_ks_pooled"].as_f64().unwrap(), 0.0);
    assert_eq!(learned["mean_speed_ratio"].as_f64().unwrap(), 1.0);
    assert_eq!(learned["goal_share"].as_f64().unwrap(), 1.0);
    // Beside them, the real traces against their nearest other: not zero.
    let spread = &paths["real_spread"];
    for key in ["procrustes_nearest_other", "frechet_nearest_other", "dtw_nearest_other"] {
        assert!(spread[key]["min"].as_f64().unwrap() > 0.0, "{key}: {spread}");
    }
    assert!(text.contains("real traces, each against its nearest other"), "{text}");
    // Two halves of the demonstrations keep different distances from the
    // walls by chance, and the table says how far.
    assert!(spread["clearance_ks_halves"].as_f64().unwrap() > 0.0, "{spread}");
    assert!(text.contains("pooled clearance KS (real: halves)"), "{text}");
    // Each copy lies on its real walk, so none is unlike every real walk;
    // the threshold is ten times the farthest real walk's disparity.
    assert_eq!(learned["unlike_any_real_share"].as_f64(), Some(0.0));
    let threshold = spread["unlike_threshold"].as_f64().unwrap();
    assert!((threshold - 10.0 * spread["procrustes_nearest_other"]["max"].as_f64().unwrap()).abs() < 1e-15);
    assert!(text.contains("unlike any real walk (real: halves)"), "{text}");
    let below = pedirl()
        .args([
            "compare",
            "--real",
            "data/maze-demos.mcap",
            "--learned",
            "data/maze-demos.mcap",
            "--unlike-factor",
            "0.5",
        ])
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&below.get_output().stderr).to_string();
    assert!(err.contains("--unlike-factor") && err.contains("at least 1"), "{err}");
}

/// A barely trained policy's paths are unlike any real walk, and
/// `compare` names each one with where it started, in the text as in the
/// JSON.
#[test]
fn compare_lists_the_paths_unlike_any_real_walk_with_their_starts() {
    let dir = tempfile::tempdir().unwrap();
    pedirl().args(["train", "--episodes", "30", "--eval-episodes", "1", "--out"]).arg(dir.path()).assert().success();
    let mcap = dir.path().join("rollout.mcap");
    pedirl()
        .args(["rollout", "--episodes", "12", "--starts", "data/maze-demos.mcap", "--policy"])
        .arg(dir.path().join("q.bin"))
        .arg("--out")
        .arg(&mcap)
        .assert()
        .success();
    let json = dir.path().join("compare.json");
    let out = pedirl()
        .args(["compare", "--real", "data/maze-demos.mcap", "--learned"])
        .arg(&mcap)
        .arg("--out")
        .arg(&json)
        .assert()
        .success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let paths = report["paths"]["paths"].as_array().unwrap();
    let unlike: Vec<&serde_json::Value> = paths.iter().filter(|p| p["unlike_any_real"] == true).collect();
    assert!(!unlike.is_empty(), "a policy of 30 episodes walks like nobody: {text}");
    let share = report["paths"]["learned"]["unlike_any_real_share"].as_f64().unwrap();
    assert_eq!(share, unlike.len() as f64 / paths.len() as f64);
    let threshold = report["paths"]["real_spread"]["unlike_threshold"].as_f64().unwrap();
    for p in paths {
        let beyond = p["procrustes_nearest_real"].as_f64().unwrap() > threshold;
        assert_eq!(p["unlike_any_real"], beyond, "{p}");
    }
    assert!(text.contains(&format!("paths unlike any real walk: {} of {}", unlike.len(), paths.len())), "{text}");
    // Each listed with its start, where the demonstrations start.
    let starts = maze_demo_starts();
    for p in unlike.iter().take(10) {
        let (x, y) = (p["start"][0].as_f64().unwrap(), p["start"][1].as_f64().unwrap());
        assert!(text.contains(&format!("    {}: {x:.2}, {y:.2}; ", p["id"])), "{p} in {text}");
        assert!(starts.iter().any(|s| (s[0] - x).abs() < 1e-6 && (s[1] - y).abs() < 1e-6), "{p}");
    }
}

#[test]
fn compare_needs_learned_paths_or_an_irl_run_and_reads_an_irl_run() {
    pedirl().args(["compare"]).assert().failure();
    pedirl().args(["compare", "--real", "data/maze-demos.mcap"]).assert().failure();
    let dir = tempfile::tempdir().unwrap();
    let err = pedirl().args(["compare", "--irl"]).arg(dir.path()).assert().failure();
    let err = String::from_utf8_lossy(&err.get_output().stderr).to_string();
    assert!(err.contains("model.json"), "{err}");
}

#[test]
fn an_error_names_its_cause_once() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.mcap");
    let out =
        pedirl().args(["irl", "--demos"]).arg(&missing).arg("--out").arg(dir.path().join("out")).assert().failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains("missing.mcap"), "{err}");
    assert_eq!(err.matches("No such file or directory").count(), 1, "{err}");
}

/// `--config FILE` sets the study, the flags override it, `--set` reaches
/// keys no flag has, and `--print-config` shows the result as a file that
/// loads again.
#[test]
fn study_settings_come_from_the_file_then_the_flags_then_set() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("study.toml");
    std::fs::write(&file, "protocol = \"full\"\nseed = 7\n[irl]\niterations = 9\nlearning_rate = 0.3\n").unwrap();
    let printed = pedirl()
        .args(["irl", "--config"])
        .arg(&file)
        .args(["--iterations", "4", "--set", "irl.soft_q.gamma=0.95", "--set", "baseline.training.sarsa.lambda=0.5"])
        .arg("--print-config")
        .assert()
        .success();
    let text = String::from_utf8_lossy(&printed.get_output().stdout).into_owned();
    let config: toml::Table = text.parse().unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(config["protocol"].as_str(), Some("full"));
    assert_eq!(config["seed"].as_integer(), Some(7));
    assert_eq!(config["irl"]["iterations"].as_integer(), Some(4), "the flag wins over the file");
    assert_eq!(config["irl"]["learning_rate"].as_float(), Some(0.3));
    assert_eq!(config["irl"]["first_episodes"].as_integer(), Some(20_000), "the full protocol's default");
    assert_eq!(config["irl"]["soft_q"]["gamma"].as_float(), Some(0.95));
    assert_eq!(config["baseline"]["training"]["sarsa"]["lambda"].as_float(), Some(0.5));
    assert_eq!(config["irl"]["seed"].as_integer(), Some(7));

    // What it printed loads again to the same settings.
    let again = dir.path().join("again.toml");
    std::fs::write(&again, &text).unwrap();
    let reprinted = pedirl().args(["irl", "--config"]).arg(&again).arg("--print-config").assert().success();
    assert_eq!(String::from_utf8_lossy(&reprinted.get_output().stdout), text);

    // Unknown keys are refused before anything runs, naming file and key.
    std::fs::write(&file, "[irl]\nlearning_rat = 0.3\n").unwrap();
    let out = dir.path().join("never");
    let failed = pedirl().args(["run", "--config"]).arg(&file).arg("--out").arg(&out).assert().failure();
    let err = String::from_utf8_lossy(&failed.get_output().stderr).into_owned();
    assert!(err.contains("study.toml") && err.contains("learning_rat"), "{err}");
    assert!(!out.exists(), "nothing is written for a refused config");
    let failed = pedirl().args(["irl", "--set", "irl.gama=0.9", "--print-config"]).assert().failure();
    let err = String::from_utf8_lossy(&failed.get_output().stderr).into_owned();
    assert!(err.contains("gama"), "{err}");
}

/// Where stderr is no terminal (a log file, a batch job), long work still
/// reports progress, as plain lines, ending with how far it got.
#[test]
fn progress_shows_as_plain_lines_when_stderr_is_not_a_terminal() {
    let dir = tempfile::tempdir().unwrap();
    let out = pedirl().args(["train", "--episodes", "300", "--out"]).arg(dir.path().join("train")).assert().success();
    let stderr = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    assert!(stderr.lines().any(|l| l.starts_with("progress: 300/300 episodes after ")), "{stderr}");
}

/// `pedirl` outside the repository: `run` learns from the shipped
/// demonstrations embedded in the binary, prints its summary as JSON with
/// `--json`, and `report` and `view` open the run again from there; a rerun
/// into the folder with another seed is refused, naming what differs.
#[test]
fn run_report_and_view_work_outside_the_repository() {
    let dir = tempfile::tempdir().unwrap();
    let run = |extra: &[&str]| {
        pedirl().current_dir(dir.path()).arg("run").args(common::TINY_STUDY).args(extra).args(["--out", "study"]).ok()
    };
    let out = run(&["--json"]).unwrap_or_else(|e| panic!("{e}"));
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {stderr}"));
    assert_eq!(summary["demos_file"], "data/maze-demos.mcap", "{summary}");
    assert_eq!(summary["demonstrations"], 30, "the 30 shipped walks: {summary}");
    assert!(summary["headline"].is_object(), "the JSON carries the headline: {summary}");
    assert!(dir.path().join("study/report/report.md").is_file());
    assert!(!dir.path().join("data").exists(), "nothing is read from or written to data/");

    pedirl().current_dir(dir.path()).args(["report", "study"]).assert().success();
    #[cfg(feature = "rerun")]
    pedirl().current_dir(dir.path()).args(["view", "--episodes", "1", "study", "--out", "v.rrd"]).assert().success();

    let refused = run(&["--seed", "1"]).unwrap_err();
    let err = refused.to_string();
    assert!(err.contains("baseline trained with other settings") && err.contains("asked for 1"), "{err}");
    assert!(err.contains("use a new --out"), "{err}");
}

/// The text summary says what its times cover: the whole command, and the
/// IRL loop within it.
#[test]
fn run_prints_its_total_time_and_the_irl_loops() {
    let dir = tempfile::tempdir().unwrap();
    let out = pedirl().arg("run").args(common::TINY_STUDY).arg("--out").arg(dir.path()).assert().success();
    let stdout = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
    let first = stdout.lines().next().unwrap_or_default();
    assert!(first.contains(" s in all, of which IRL ") && first.contains(" s (the rest: "), "{stdout}");
}

/// Missing input files are named with the directory they were looked for
/// in and what to do instead.
#[test]
fn missing_demonstrations_and_scenarios_are_named_with_a_hint() {
    let dir = tempfile::tempdir().unwrap();
    let failed =
        pedirl().current_dir(dir.path()).args(["irl", "--demos", "walks.mcap", "--out", "x"]).assert().failure();
    let err = String::from_utf8_lossy(&failed.get_output().stderr).into_owned();
    let cwd = dir.path().canonicalize().unwrap();
    assert!(err.contains(&format!("walks.mcap (in {}): No such file", cwd.display())), "{err}");
    assert!(err.contains("`data/maze-demos.mcap` names the shipped maze demonstrations from any directory"), "{err}");

    let failed =
        pedirl().current_dir(dir.path()).args(["run", "--scenario", "corridor.toml", "--out", "x"]).assert().failure();
    let err = String::from_utf8_lossy(&failed.get_output().stderr).into_owned();
    assert!(err.contains(&format!("corridor.toml: no such file in {};", cwd.display())), "{err}");
    assert!(err.contains("shipped scenarios load by name") && err.contains("hermes-bo"), "{err}");
    assert!(!dir.path().join("x").exists(), "nothing is written");
}

/// `import --scenario NAME` takes a shipped scenario by name, from any
/// directory, as the other commands do.
#[test]
fn import_takes_a_shipped_scenario_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let input = common::fixture("import/juelich_good.txt");
    pedirl()
        .current_dir(dir.path())
        .args(["import", "--format", "juelich"])
        .arg(&input)
        .args(["--scenario", "hermes-bo", "--out", "t.mcap"])
        .assert()
        .success();
    let set = pedirl::store::mcap::read_trajectories(&dir.path().join("t.mcap")).unwrap();
    assert!(set.description.ends_with("in the frame of scenario `hermes-bo`"), "{}", set.description);
}

/// What reading the demonstrations has to say (the selection, walks into a
/// wall) is printed once per command, not once per stage.
#[test]
fn demonstration_notes_print_once() {
    let Some(recording) = common::hermes_file("boa-300-050-070.txt") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let demos = dir.path().join("boa.mcap");
    pedirl()
        .args(["import", "--format", "juelich"])
        .arg(&recording)
        .args(["--scenario", "hermes-boa", "--out"])
        .arg(&demos)
        .assert()
        .success();
    let out = pedirl()
        .args(["run", "--scenario", "hermes-boa", "--demos"])
        .arg(&demos)
        .args(common::TINY_STUDY)
        .arg("--out")
        .arg(dir.path().join("study"))
        .assert()
        .success();
    let stderr = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    let notes: Vec<&str> =
        stderr.lines().filter(|l| l.starts_with("selected ") || l.starts_with("warning: ")).collect();
    assert!(notes.iter().any(|l| l.starts_with("selected ")), "boa's selection drops traces: {stderr}");
    let unique: std::collections::BTreeSet<&&str> = notes.iter().collect();
    assert_eq!(unique.len(), notes.len(), "a note printed twice:\n{stderr}");
}
