//! `pedirl grid ...` from the command line: the experiments' claims, their
//! files, reproducibility and bad input.

use assert_cmd::Command;
use serde_json::Value;

fn pedirl() -> Command {
    Command::cargo_bin("pedirl").expect("binary is built")
}

fn summary(dir: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn maxent_5x5_puts_the_largest_recovered_reward_on_the_goal_and_is_reproducible() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    for dir in [&a, &b] {
        pedirl().args(["grid", "maxent-5x5", "--seed", "3", "--out"]).arg(dir).assert().success();
    }
    for f in
        ["report.md", "summary.json", "curves.csv", "convergence.svg", "reward_true_0.svg", "reward_recovered_0.svg"]
    {
        assert!(a.join(f).is_file(), "{f} missing");
    }
    let s = summary(&a);
    let run = &s["runs"][0];
    assert_eq!(run["recovered_peak"]["cell"], serde_json::json!({"x": 4, "y": 4}));
    assert_eq!(run["true_peak"]["cell"], run["recovered_peak"]["cell"]);
    assert_eq!(run["demos"], 150);
    assert_eq!(run["iterations"], 750);
    assert_eq!(std::fs::read(a.join("summary.json")).unwrap(), std::fs::read(b.join("summary.json")).unwrap());
    let svg = std::fs::read_to_string(a.join("reward_recovered_0.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("recovered reward"));
}

#[test]
fn maxent_scale_recovers_the_structure_but_not_the_scale() {
    let tmp = tempfile::tempdir().unwrap();
    pedirl().args(["grid", "maxent-scale", "--out"]).arg(tmp.path()).assert().success();
    let s = summary(tmp.path());
    let reward = |i: usize, key: &str| -> Vec<f64> {
        s["runs"][i][key].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect()
    };
    let spread = |r: &[f64]| r.iter().copied().fold(f64::MIN, f64::max) - r.iter().copied().fold(f64::MAX, f64::min);
    let (small, large) = (reward(0, "recovered_reward"), reward(1, "recovered_reward"));
    assert!((spread(&reward(1, "true_reward")) / spread(&reward(0, "true_reward")) - 10.0).abs() < 1e-12);
    // Same expert behaviour at both scales: the same recovered reward.
    assert!((spread(&large) / spread(&small) - 1.0).abs() < 1e-9);
    for i in 0..2 {
        assert_eq!(s["runs"][i]["recovered_peak"]["cell"], serde_json::json!({"x": 2, "y": 2}));
    }
}

#[test]
fn a_bad_setting_fails_naming_it_and_writes_no_report() {
    let tmp = tempfile::tempdir().unwrap();
    let out = pedirl()
        .args(["grid", "maxent-5x5", "--learning-rate=-1", "--out"])
        .arg(tmp.path().join("r"))
        .assert()
        .failure();
    let stderr = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(stderr.contains("learning_rate"), "{stderr}");
    assert!(!tmp.path().join("r").join("report.md").exists());
}
