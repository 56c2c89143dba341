//! The `pedirl` binary end to end: exit codes, outputs and error messages.

mod common;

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
    let text = std::fs::read_to_string(common::fixture("scenarios/open.toml")).unwrap().replace("dt = 0.25", "dt = -0.1");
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
        .args(["train", "--scenario", "tests/fixtures/scenarios/open.toml", "--episodes", "100", "--eval-episodes", "1", "--out"])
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
    let set = pedirl::output::mcap::read_trajectories(&mcap).unwrap();
    assert_eq!(set.trajectories.len(), 5);
    for t in &set.trajectories {
        assert!(t.len() >= 2);
        assert!(t.samples[1..].iter().all(|s| s.action.is_some() && s.reward.is_some() && s.heading.is_some()));
    }
}

#[test]
fn rollout_refuses_a_policy_from_another_scenario_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    pedirl()
        .args(["train", "--scenario", "tests/fixtures/scenarios/open.toml", "--episodes", "10", "--eval-episodes", "1", "--out"])
        .arg(dir.path())
        .assert()
        .success();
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
