//! `pedirl grid lp-irl | max-margin | projection-32x32 | birl-vs-al |
//! learned-model` from the command line: each experiment's claim, its
//! files, reproducibility and bad input.

use assert_cmd::Command;
use serde_json::Value;

fn pedirl() -> Command {
    Command::cargo_bin("pedirl").expect("binary is built")
}

fn summary(dir: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// The data of the report's first extra section.
fn section(s: &Value) -> &Vec<Value> {
    s["sections"][0]["data"].as_array().expect("section data")
}

#[test]
fn lp_irl_larger_lambda_gives_a_sparser_reward_and_is_reproducible() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    for dir in [&a, &b] {
        pedirl()
            .args(["grid", "lp-irl", "--lambdas", "0,0.5,1.05", "--demos", "50", "--out"])
            .arg(dir)
            .assert()
            .success();
    }
    for f in ["report.md", "summary.json", "curves.csv", "reward_true_0.svg", "reward_recovered_3.svg"] {
        assert!(a.join(f).is_file(), "{f} missing");
    }
    let s = summary(&a);
    let rows = section(&s);
    let nonzero: Vec<u64> = rows.iter().map(|r| r["nonzero_states"].as_u64().unwrap()).collect();
    assert!(nonzero.windows(2).all(|w| w[1] <= w[0]) && nonzero[2] < nonzero[0], "{nonzero:?}");
    // The recovered rewards keep the expert optimal.
    assert!(rows.iter().all(|r| r["policy_loss"].as_f64().unwrap() < 1e-3), "{rows:?}");
    assert_eq!(std::fs::read(a.join("summary.json")).unwrap(), std::fs::read(b.join("summary.json")).unwrap());
}

#[test]
fn max_margin_margin_falls_below_epsilon_and_the_mixture_is_optimal() {
    let tmp = tempfile::tempdir().unwrap();
    pedirl().args(["grid", "max-margin", "--out"]).arg(tmp.path()).assert().success();
    let s = summary(tmp.path());
    for trace in section(&s) {
        let n = trace["iterations_to_epsilon"].as_u64().expect("reached epsilon") as usize;
        let margins = trace["margins"].as_array().unwrap();
        assert!(margins[n - 1].as_f64().unwrap() <= 0.01);
        assert!(trace["mixture_policy_loss"].as_f64().unwrap() < 1e-3);
    }
}

#[test]
fn projection_distance_never_grows() {
    let tmp = tempfile::tempdir().unwrap();
    pedirl()
        .args(["grid", "projection-32x32", "--seeds", "2", "--iterations", "8", "--out"])
        .arg(tmp.path())
        .assert()
        .success();
    assert!(tmp.path().join("projection_spread.svg").is_file());
    let s = summary(tmp.path());
    let rows = section(&s);
    assert_eq!(rows.len(), 9);
    let max: Vec<f64> = rows.iter().map(|r| r["distance"]["max"].as_f64().unwrap()).collect();
    let mean: Vec<f64> = rows.iter().map(|r| r["distance"]["mean"].as_f64().unwrap()).collect();
    assert!(mean.windows(2).all(|w| w[1] <= w[0] + 1e-12), "{mean:?}");
    assert!(max[8] < max[0] / 5.0, "{max:?}");
}

#[test]
fn birl_beats_apprenticeship_learning_on_the_chaotic_world() {
    let tmp = tempfile::tempdir().unwrap();
    pedirl()
        .args(["grid", "birl-vs-al", "--runs", "3", "--samples", "20000", "--burn-in", "8000", "--out"])
        .arg(tmp.path())
        .assert()
        .success();
    let s = summary(tmp.path());
    let score = |world: &str, method: &str| {
        section(&s)
            .iter()
            .find(|r| r["world"] == world && r["method"] == method)
            .map(|r| r["policy_loss"]["mean"].as_f64().unwrap())
            .expect("score present")
    };
    assert!(score("chaotic", "birl") < score("chaotic", "projection (mixture)"));
}

#[test]
fn learned_model_reaches_the_expert_with_enough_trials() {
    let tmp = tempfile::tempdir().unwrap();
    pedirl()
        .args(["grid", "learned-model", "--trials", "1,30", "--seeds", "2", "--out"])
        .arg(tmp.path())
        .assert()
        .success();
    assert!(tmp.path().join("value_vs_trials.svg").is_file());
    let s = summary(tmp.path());
    let rows = section(&s);
    assert_eq!(rows[1]["converged"].as_f64(), Some(1.0));
    assert!(rows[0]["final_value"]["mean"].as_f64().unwrap() <= rows[1]["final_value"]["mean"].as_f64().unwrap());
}

#[test]
fn a_bad_setting_fails_naming_it_and_writes_no_report() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let assert = pedirl().args(["grid", "max-margin", "--epsilon=-1", "--out"]).arg(&out).assert().failure();
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    assert!(stderr.contains("epsilon"), "{stderr}");
    assert!(!out.exists());
    let assert = pedirl()
        .args(["grid", "birl-vs-al", "--samples", "10", "--burn-in", "20", "--out"])
        .arg(&out)
        .assert()
        .failure();
    assert!(String::from_utf8_lossy(&assert.get_output().stderr).contains("burn_in"));
    assert!(!out.exists());
}
