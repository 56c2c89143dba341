//! k-fold cross-validation (`pedirl crossval`, `study::CrossValidation`):
//! every demonstration is held out by exactly one fold, the pooled
//! likelihoods weight the folds by their held-out steps, the baseline is
//! trained once, a fold is the same study as one run on its own, and a
//! resumed cross-validation comes back with the same result.

use std::path::{Path, PathBuf};

use pedirl::irl::HoldOut;
use pedirl::study::{CrossValidation, CrossValidationEvent, CrossValidationSummary, Protocol, Study, StudyConfig};

use assert_cmd::Command;

use crate::common;

fn pedirl() -> Command {
    Command::cargo_bin("pedirl").expect("binary is built")
}

/// A study small enough for a test, on the default maze with the shipped
/// maze demonstrations (30 walks).
fn tiny() -> StudyConfig {
    let file =
        "seed = 2\ncompare_rollouts = 5\n[irl]\niterations = 2\nfirst_episodes = 120\nepisodes = 40\nrollouts = 4\n\
         [irl.prototypes]\ncount = 10\n[baseline.training]\nepisodes = 150\n";
    let mut config = StudyConfig::layered(Some(Protocol::Fast), Some((file, "tiny.toml")), toml::Table::new()).unwrap();
    config.demos = Some(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/maze-demos.mcap"));
    config
}

fn run_crossval(study: &Study, folds: usize, out: &Path, resume: bool) -> (CrossValidationSummary, usize) {
    let mut reused = 0;
    let summary = CrossValidation::new(study, folds)
        .unwrap()
        .run(out, resume, &mut |e| {
            if let CrossValidationEvent::Study(pedirl::study::StudyEvent::IrlReused { .. }) = e {
                reused += 1;
            }
        })
        .unwrap();
    (summary, reused)
}

#[test]
fn every_demonstration_is_held_out_once_and_the_folds_pool_by_steps() {
    let dir = tempfile::tempdir().unwrap();
    let study = Study::new(tiny(), false).unwrap();
    let out = dir.path().join("cv");
    let (summary, _) = run_crossval(&study, 3, &out, false);

    let demonstrations = study.irl_demonstrations();
    assert_eq!(summary.folds, 3);
    assert_eq!(summary.demonstrations, demonstrations.len());
    let held: usize = summary.per_fold.iter().map(|f| f.fidelity.held_out_demonstrations).sum();
    assert_eq!(held, demonstrations.len(), "the folds partition the demonstrations");
    assert_eq!(summary.held_out_steps, demonstrations.steps().count(), "every demonstrated step held out once");
    for fold in &summary.per_fold {
        let size = fold.fidelity.held_out_demonstrations;
        assert!((9..=11).contains(&size), "fold {}: {size} of 30 held out", fold.fold);
    }
    let weighted: f64 = summary
        .per_fold
        .iter()
        .map(|f| f.fidelity.irl_calibrated.unwrap().per_step * f.fidelity.held_out_steps as f64)
        .sum::<f64>()
        / summary.held_out_steps as f64;
    assert!((summary.irl_calibrated.unwrap() - weighted).abs() < 1e-12, "pooled by held-out steps");
    assert!((summary.uniform + 81f64.ln()).abs() < 1e-12);
    assert_eq!(CrossValidationSummary::read(&out.join("crossval.json")).unwrap(), summary);

    // The baseline learns from no trace: trained once, in the first fold.
    assert!(out.join("fold-0/baseline/q.bin").is_file());
    for fold in 1..3 {
        assert!(!out.join(format!("fold-{fold}/baseline/q.bin")).exists(), "fold {fold} trained its own baseline");
        let text = std::fs::read_to_string(out.join(format!("fold-{fold}/summary.json"))).unwrap();
        let recorded: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(
            recorded["baseline_dir"].as_str().map(PathBuf::from),
            Some(out.join("fold-0/baseline")),
            "fold {fold}"
        );
    }

    // A fold is the same study as one run on its own with that hold-out.
    let alone = dir.path().join("alone");
    let fold_1 = study.with_hold_out(HoldOut::Fold { fold: 1, folds: 3 }, Some(out.join("fold-0/baseline"))).unwrap();
    fold_1.run(&alone, false, &mut |_| {}).unwrap();
    let q = |d: &Path| std::fs::read(d.join("best/q.bin")).unwrap();
    assert_eq!(q(&alone), q(&out.join("fold-1")), "fold 1 run alone learns the same Q-function");

    // Resumed with the last fold gone (interrupted before it started): the
    // finished folds' IRL is reused, the missing fold runs, and the result
    // is the same.
    std::fs::remove_dir_all(out.join("fold-2")).unwrap();
    std::fs::remove_file(out.join("crossval.json")).unwrap();
    let (again, reused) = run_crossval(&study, 3, &out, true);
    assert_eq!(reused, 2, "the finished folds' IRL loops are reused");
    assert_eq!(again, summary);
}

#[test]
fn impossible_fold_counts_are_refused_naming_the_count() {
    let study = Study::new(tiny(), false).unwrap();
    let err = CrossValidation::new(&study, 31).unwrap_err().to_string();
    assert!(err.contains("31 folds") && err.contains("only 30 demonstrations"), "{err}");
    assert!(err.contains("maze-demos.mcap"), "names the demonstrations file: {err}");
    let err = CrossValidation::new(&study, 1).unwrap_err().to_string();
    assert!(err.contains("holdout.folds must be at least 2"), "{err}");
    // The same hold-out set by hand is refused the same way.
    let mut config = tiny();
    config.irl.holdout = HoldOut::Fold { fold: 0, folds: 40 };
    let err = Study::new(config, false).unwrap_err().to_string();
    assert!(err.contains("40 folds"), "{err}");
}

#[test]
fn the_crossval_command_writes_its_page_leading_with_the_verdict() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cv");
    let done =
        pedirl().args(["crossval", "--folds", "2"]).args(common::TINY_STUDY).arg("--out").arg(&out).assert().success();
    let stdout = String::from_utf8_lossy(&done.get_output().stdout).into_owned();
    assert!(stdout.starts_with("2-fold cross-validation on `maze` (30 demonstrations"), "{stdout}");
    let page = std::fs::read_to_string(out.join("crossval.md")).unwrap();
    let first_section = page.lines().find(|l| l.starts_with("## ")).unwrap_or_default();
    assert_eq!(first_section, "## Did IRL learn from the demonstrations?", "{page}");
    assert!(page.contains("| fold | folder | held out |"), "{page}");
    // A later fold finds the first fold's baseline after the whole folder
    // is moved (the summary records it relative to the fold as well).
    let moved = dir.path().join("moved");
    std::fs::rename(&out, &moved).unwrap();
    let report = dir.path().join("fold-1-report");
    pedirl().arg("report").arg(moved.join("fold-1")).arg("--out").arg(&report).assert().success();
    assert!(report.join("report.md").is_file());
    // The folds can be set through --set as well, e.g. for a sweep.
    let fold =
        pedirl().args(["irl", "--set", "irl.holdout={ fold = 1, folds = 2 }", "--print-config"]).assert().success();
    let printed = String::from_utf8_lossy(&fold.get_output().stdout).into_owned();
    assert!(printed.contains("fold = 1") && printed.contains("folds = 2"), "{printed}");
}
