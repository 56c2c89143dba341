//! `pedirl run` and `pedirl report` end to end: a tiny study writes the
//! report, every figure with its series, summary.json with the headline
//! numbers and readable rollouts; `report` reproduces the report and names
//! the file it cannot use.

use std::path::Path;

use assert_cmd::Command;

use pedirl::report::FIGURES;
use pedirl::store::mcap::read_trajectories;

fn pedirl() -> Command {
    Command::cargo_bin("pedirl").expect("binary is built")
}

/// Rollouts of the final comparison in the tiny study.
const COMPARE_ROLLOUTS: usize = 6;

/// A study small enough for a test: 2 iterations, a few hundred episodes.
const TINY_STUDY: [&str; 16] = [
    "--iterations",
    "2",
    "--first-episodes",
    "150",
    "--episodes",
    "60",
    "--rollouts",
    "6",
    "--baseline-episodes",
    "200",
    "--compare-rollouts",
    "6",
    "--prototypes",
    "12",
    "--seed",
    "3",
];

/// Trimmed text of every `<text>` element of an SVG file, which must parse.
fn svg_texts(path: &Path) -> (Vec<String>, String) {
    let svg = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let doc = roxmltree::Document::parse(&svg).unwrap_or_else(|e| panic!("{} is not XML: {e}", path.display()));
    assert!(doc.root_element().has_tag_name("svg"), "{}", path.display());
    let texts = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text())
        .map(|t| t.trim().to_string())
        .collect();
    (texts, svg)
}

fn count(svg: &str, tag: &str) -> usize {
    roxmltree::Document::parse(svg).unwrap().descendants().filter(|n| n.has_tag_name(tag)).count()
}

fn has(texts: &[String], wanted: &str) -> bool {
    texts.iter().any(|t| t.starts_with(wanted))
}

#[test]
fn run_writes_the_report_figures_summary_and_rollouts_and_report_reproduces_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    let run = pedirl().arg("run").args(TINY_STUDY).arg("--out").arg(&out).assert().success();
    let stdout = String::from_utf8_lossy(&run.get_output().stdout).into_owned();
    assert!(stdout.contains("P_random") && stdout.contains("report.md"), "{stdout}");

    let report = std::fs::read_to_string(out.join("report/report.md")).unwrap();
    for figure in FIGURES {
        assert!(report.contains(&format!("(figures/{figure})")), "report.md links {figure}");
    }
    assert!(report.contains("## Metrics") && report.contains("| Procrustes to nearest real"), "{report}");

    let figures = out.join("report/figures");
    let (texts, svg) = svg_texts(&figures.join("paths.svg"));
    for label in ["start", "goal", "real (", "Sarsa baseline (greedy) (6)", "IRL (soft policy) (6)"] {
        assert!(has(&texts, label), "paths.svg: {label} in {texts:?}");
    }
    // Every drawn path is a polyline: 6 + 6 rollouts plus the real traces.
    assert!(count(&svg, "polyline") > 2 * COMPARE_ROLLOUTS, "paths.svg polylines");
    let (texts, _) = svg_texts(&figures.join("convergence-gradient.svg"));
    assert!(has(&texts, "||f_demo - f_pi||") && has(&texts, "standard error of f_pi"), "{texts:?}");
    let (texts, svg) = svg_texts(&figures.join("convergence-behaviour.svg"));
    assert!(has(&texts, "success rate") && has(&texts, "route `corridor` to the goal"), "{texts:?}");
    assert!(count(&svg, "circle") >= 4, "one marker per iteration and series");
    let (texts, _) = svg_texts(&figures.join("feature-curves.svg"));
    assert!(
        has(&texts, "f_demo") && has(&texts, "f_pi (fitted)") && texts.iter().any(|t| t.contains("P_random")),
        "{texts:?}"
    );
    let (texts, svg) = svg_texts(&figures.join("reward.svg"));
    assert!(has(&texts, "R_theta") && has(&texts, "Learned reward"), "{texts:?}");
    // 0.1 m cells over the 14 x 8 m maze, and grey cells inside its walls.
    assert!(count(&svg, "rect") > 140 * 80, "reward.svg cells");
    assert!(svg.contains("#C8C8C8"), "reward.svg marks cells inside walls");
    let (texts, svg) = svg_texts(&figures.join("speeds.svg"));
    assert!(has(&texts, "real") && has(&texts, "IRL (soft policy)"), "{texts:?}");
    assert!(count(&svg, "rect") >= 2 * 30, "speeds.svg bars");

    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let h = &summary["headline"];
    for field in [
        "route_share_baseline",
        "route_share_irl",
        "success_baseline",
        "success_irl",
        "p",
        "p_random",
        "procrustes_real_vs_real",
        "procrustes_irl_vs_real",
        "procrustes_baseline_vs_real",
    ] {
        let v = h[field].as_f64().unwrap_or_else(|| panic!("headline.{field} in {h}"));
        assert!((0.0..=1.0).contains(&v), "headline.{field} = {v}");
    }
    assert_eq!(h["route"], "corridor");
    // The headline is the comparison's evaluation, not a second estimate.
    assert_eq!(h["success_baseline"], summary["baseline"]["success_rate"]);
    assert_eq!(h["success_irl"], summary["irl_best"]["success_rate"]);
    assert!(h["p"].as_f64().unwrap() < h["p_random"].as_f64().unwrap() * 10.0, "P is a disparity like P_random");

    for file in ["baseline/rollouts.mcap", "best/rollouts.mcap"] {
        let set = read_trajectories(&out.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(set.trajectories.len(), COMPARE_ROLLOUTS, "{file}");
        assert!(set.trajectories.iter().all(|t| t.len() >= 2), "{file}");
    }

    // `pedirl report` on the run directory writes the same report, byte
    // for byte (the baseline's rollouts are re-run from the same seeds).
    let again = dir.path().join("again");
    pedirl().arg("report").arg(&out).arg("--out").arg(&again).assert().success();
    assert_eq!(std::fs::read_to_string(again.join("report.md")).unwrap(), report);
    for figure in FIGURES {
        let a = std::fs::read(out.join("report/figures").join(figure)).unwrap();
        let b = std::fs::read(again.join("figures").join(figure)).unwrap();
        assert!(a == b, "{figure} differs between run and report");
    }

    // A run directory missing a file: the error names it.
    std::fs::remove_file(out.join("iterations.jsonl")).unwrap();
    let failed = pedirl().arg("report").arg(&out).arg("--out").arg(dir.path().join("x")).assert().failure();
    let err = String::from_utf8_lossy(&failed.get_output().stderr).into_owned();
    assert!(err.contains("iterations.jsonl"), "{err}");
}

#[test]
fn report_on_a_missing_or_garbage_directory_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nothing-here");
    let failed = pedirl().arg("report").arg(&missing).assert().failure();
    let err = String::from_utf8_lossy(&failed.get_output().stderr).into_owned();
    assert!(err.contains("summary.json") && err.contains("nothing-here"), "{err}");
    assert!(!missing.exists(), "no report directory for a missing run");

    let garbage = dir.path().join("garbage");
    std::fs::create_dir(&garbage).unwrap();
    std::fs::write(garbage.join("summary.json"), "{ \"irl\": 3 ").unwrap();
    let failed = pedirl().arg("report").arg(&garbage).assert().failure();
    let err = String::from_utf8_lossy(&failed.get_output().stderr).into_owned();
    assert!(err.contains("summary.json") && err.contains("not the summary of an IRL run"), "{err}");
    assert!(!garbage.join("report").exists(), "nothing written for a garbage run");
}
