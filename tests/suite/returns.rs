//! `pedirl returns`: each demonstrated walk's return under the learned
//! reward against the learned pedestrian's walks from its start, checked
//! against IRL's own f_demo and against the rewards the rerun view draws
//! along the demonstrations.

use std::path::Path;

use assert_cmd::Command;
use serde_json::Value;

use pedirl::study::paths::demonstration_paths;
use pedirl::study::{OpenOptions, StudyRun};

use crate::common::tiny_irl_run;

fn pedirl() -> Command {
    Command::cargo_bin("pedirl").expect("binary is built")
}

fn read_json(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).expect("readable")).expect("JSON")
}

fn returns_json(run: &Path, extra: &[&str]) -> Value {
    let out = pedirl().arg("returns").arg(run).args(["--json"]).args(extra).assert().success();
    serde_json::from_slice(&out.get_output().stdout).expect("JSON on stdout")
}

fn number(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("a number, got {v}"))
}

#[test]
fn the_fitted_walks_returns_average_to_the_learned_reward_of_f_demo() {
    let dir = tempfile::tempdir().expect("temp dir");
    let run = tiny_irl_run(dir.path());
    let json = returns_json(&run, &["--rollouts-per-start", "3"]);
    let model = read_json(&run.join("model.json"));
    let reward = read_json(&run.join("best/reward.json"));
    assert!(model["pace"].is_object(), "the fast protocol's walkers keep paces: the test covers their sensing");
    let theta: Vec<f64> = reward["theta"].as_array().expect("theta").iter().map(number).collect();
    let f_demo: Vec<f64> = model["f_demo"]["mean"].as_array().expect("f_demo").iter().map(number).collect();
    let of_f_demo: f64 = theta.iter().zip(&f_demo).map(|(t, f)| t * f).sum();

    let walks = json["walks"].as_array().expect("walks");
    let held = model["held_out"].as_u64().expect("held_out") as usize;
    let fitted = model["demonstrations"].as_u64().expect("demonstrations") as usize;
    assert_eq!(walks.len(), fitted + held, "one entry per demonstration");
    assert_eq!(walks.iter().filter(|w| w["held_out"] == true).count(), held, "the fit's own hold-out");
    let fitted_returns: Vec<f64> =
        walks.iter().filter(|w| w["held_out"] == false).map(|w| number(&w["real"])).collect();
    let mean = fitted_returns.iter().sum::<f64>() / fitted_returns.len() as f64;
    assert!((mean - of_f_demo).abs() <= 1e-9 * of_f_demo.abs().max(1.0), "{mean} against theta . f_demo {of_f_demo}");

    let part_sum = |parts: &Value| -> f64 {
        ["places", "time", "actions", "walls", "speeds"].iter().map(|k| number(&parts[k])).sum()
    };
    for walk in walks {
        let real = number(&walk["real"]);
        assert!((real - part_sum(&walk["real_parts"])).abs() < 1e-9, "{walk}");
        let learned = number(&walk["policy"]["mean"]);
        assert!((learned - part_sum(&walk["policy_parts"])).abs() < 1e-9 * learned.abs().max(1.0), "{walk}");
        assert_eq!(walk["policy"]["n"], 3, "{walk}");
        let at_least = number(&walk["policy_at_least_real"]);
        let (min, max) = (number(&walk["policy"]["min"]), number(&walk["policy"]["max"]));
        // The share of walks at or above the real one agrees with their range.
        assert!(at_least == 0.0 || max >= real, "{walk}");
        assert!(at_least == 1.0 || min < real, "{walk}");
        assert!(number(&walk["log_likelihood_per_step"]) < 0.0, "{walk}");
    }

    // The same seed gives the same walks; another seed other walks.
    assert_eq!(returns_json(&run, &["--rollouts-per-start", "3"]), json);
    assert_ne!(returns_json(&run, &["--rollouts-per-start", "3", "--seed", "1"])["walks"], json["walks"]);

    // --out onto a file the comparison is read from is refused before any
    // work, and the file is left as it was.
    for input in ["model.json", "best/q.bin", "baseline/q.bin"] {
        let file = run.join(input);
        let before = std::fs::read(&file).expect("the run's file");
        let out = pedirl().arg("returns").arg(&run).arg("--out").arg(&file).assert().failure();
        let err = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
        assert!(err.contains(&file.display().to_string()), "{input}: {err}");
        assert_eq!(std::fs::read(&file).expect("still there"), before, "{input} untouched");
    }

    // The table names every walk and sums them up.
    let out = pedirl().arg("returns").arg(&run).args(["--rollouts-per-start", "2"]).assert().success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
    assert!(text.contains("the reward rates ") && text.contains(&format!(" of {} real walks", walks.len())), "{text}");
    assert!(text.contains("real less learned by part (median over the walks): places "), "{text}");
    for walk in walks {
        let id = walk["trajectory_id"].as_u64().expect("id");
        assert!(text.lines().any(|l| l.split_whitespace().next() == Some(&id.to_string())), "walk {id} in\n{text}");
    }
}

#[test]
fn the_view_pays_the_demonstrations_the_reward_of_their_sensed_states() {
    let dir = tempfile::tempdir().expect("temp dir");
    let run_dir = tiny_irl_run(dir.path());
    let run = StudyRun::open(&run_dir, &OpenOptions::default()).expect("a finished run");
    let demos = run.replayed_demonstrations().expect("demonstrations");
    let pace = run.model.pace.as_ref();
    assert!(pace.is_some(), "walkers keep paces");
    let json = returns_json(&run_dir, &["--rollouts-per-start", "1"]);
    let gamma = run.summary.irl.config.soft_q.gamma;
    let goal = run.reward.features.goal_index().map_or(0.0, |i| run.reward.theta.0[i]);
    let demonstrations = demos.demonstrations(&run.scenario);
    let paths = demonstration_paths(&demos.replay, &demonstrations, &run.scenario, &run.reward, pace);
    let plain = demonstration_paths(&demos.replay, &demonstrations, &run.scenario, &run.reward, None);
    let mut compared = 0;
    for walk in json["walks"].as_array().expect("walks") {
        let id = walk["trajectory_id"].as_u64().expect("id");
        let path = paths.iter().find(|p| p.id == id).expect("the walk is drawn");
        // The view's step rewards, discounted, with the goal feature's time
        // in the goal that it does not draw, are the walk's return.
        let rewards: Vec<f64> = path.samples.iter().filter_map(|s| s.reward).collect();
        let discounted: f64 = rewards.iter().enumerate().map(|(k, r)| gamma.powi(k as i32) * r).sum();
        let in_goal =
            if walk["reached_goal"] == true { goal * gamma.powi(rewards.len() as i32) / (1.0 - gamma) } else { 0.0 };
        let real = number(&walk["real"]);
        assert!(
            (discounted + in_goal - real).abs() < 1e-6 * real.abs().max(1.0),
            "walk {id}: {} against {real}",
            discounted + in_goal
        );
        compared += 1;
    }
    assert!(compared > 0);
    // Sensed against their paces, the walks are paid otherwise than plainly.
    let rewards = |paths: &[pedirl::trajectory::Trajectory]| -> Vec<f64> {
        paths.iter().flat_map(|p| p.samples.iter().filter_map(|s| s.reward)).collect()
    };
    assert_ne!(rewards(&paths), rewards(&plain));
}

#[test]
fn returns_refuses_no_rollouts_and_a_directory_without_a_study() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = pedirl().arg("returns").arg(dir.path()).args(["--rollouts-per-start", "0"]).assert().failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    assert!(err.contains("--rollouts-per-start") && err.contains("outside [1, 10000]"), "{err}");
    let out = pedirl().arg("returns").arg(dir.path()).assert().failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    assert!(err.contains("summary.json"), "{err}");
}
