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

/// `pedirl rollout` of `policy` with its soft policy, `episodes` episodes
/// recorded into `out`.
fn soft_rollout(policy: &Path, episodes: u32, out: &Path) -> Command {
    let mut command = pedirl();
    command
        .args(["rollout", "--kind", "soft", "--episodes", &episodes.to_string(), "--policy"])
        .arg(policy)
        .arg("--out")
        .arg(out);
    command
}

/// A `pedirl rollout` of `policy` that must be refused: it fails, writes
/// nothing to `out`, and its stderr is returned.
fn refused_rollout(policy: &Path, out: &Path) -> String {
    let refused = soft_rollout(policy, 2, out).assert().failure();
    assert!(!out.exists(), "nothing written for a refused policy");
    String::from_utf8_lossy(&refused.get_output().stderr).to_string()
}

/// A study's saved `best/policy.json`, as JSON.
fn read_policy(file: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap()
}

/// `pedirl run` of the tiny study into `out`, with each of `settings`
/// (`KEY=VALUE`) as a `--set`; it must succeed.
fn run_tiny_study(out: &Path, settings: &[&str]) {
    let sets = settings.iter().flat_map(|setting| ["--set", setting]);
    pedirl().arg("run").args(TINY_STUDY).args(sets).arg("--out").arg(out).assert().success();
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

/// The points of every `tag` element (`points="x,y x,y ..."`) of an SVG.
fn shape_points(svg: &str, tag: &str) -> Vec<Vec<[f64; 2]>> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name(tag))
        .map(|n| {
            let points = n.attribute("points").unwrap_or_default().split_whitespace();
            points
                .map(|p| {
                    let (x, y) = p.split_once(',').unwrap();
                    [x.parse().unwrap(), y.parse().unwrap()]
                })
                .collect()
        })
        .collect()
}

/// The `y` of the `<text>` whose content starts with `wanted`.
fn text_y(svg: &str, wanted: &str) -> f64 {
    let doc = roxmltree::Document::parse(svg).unwrap();
    let node =
        doc.descendants().find(|n| n.has_tag_name("text") && n.text().is_some_and(|t| t.trim().starts_with(wanted)));
    node.and_then(|n| n.attribute("y")?.parse().ok()).unwrap_or_else(|| panic!("no text {wanted}"))
}

/// The tick labels of the x axis (plotters centres them; the y axis's are
/// right-aligned).
fn x_ticks(svg: &str) -> Vec<String> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("text") && n.attribute("text-anchor") == Some("middle"))
        .filter_map(|n| Some(n.text()?.trim().to_string()))
        .filter(|t| t.parse::<f64>().is_ok())
        .collect()
}

/// The points of the data lines of a chart: coloured polylines above the
/// x axis's description `axis` (axes and ticks are black, legend samples
/// below the plot).
fn data_lines(svg: &str, axis: &str) -> Vec<Vec<[f64; 2]>> {
    let below = text_y(svg, axis);
    let doc = roxmltree::Document::parse(svg).unwrap();
    let coloured: Vec<bool> = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .map(|n| n.attribute("stroke") != Some("#000000"))
        .collect();
    shape_points(svg, "polyline")
        .into_iter()
        .zip(coloured)
        .filter(|(line, coloured)| *coloured && line.iter().all(|p| p[1] < below))
        .map(|(line, _)| line)
        .collect()
}

/// Colours of the `attribute` of every `tag` element.
fn colours(svg: &str, tag: &str, attribute: &str) -> std::collections::BTreeSet<String> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name(tag))
        .filter_map(|n| Some(n.attribute(attribute)?.to_string()))
        .collect()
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
    assert!(report.contains("## Metrics") && report.contains("| Procrustes to nearest synthetic"), "{report}");
    // It names how the best iteration was picked, as the run was set up
    // (the fast protocol: walls counted, averaged over 3 iterations, near
    // ties to the path shape).
    assert!(
        report.contains(
            "times the share of their steps clear of walls, averaged over the 3 iterations ending at each; walk \
             scores within 0.01 of the highest"
        ),
        "{report}"
    );
    assert!(report.contains("which the rollouts' path shape (mean Procrustes distance"), "{report}");

    // The default maze's demonstrations are `demos synth` walks: the
    // report says so and never calls them real.
    assert!(report.contains("synthetic walks") && report.contains("**The demonstrations are synthetic**"), "{report}");
    assert!(report.contains("| metric | Sarsa baseline | IRL | synthetic |"), "{report}");
    assert!(!report.contains("real trace") && !report.contains("| real |"), "{report}");
    // Figure 7 lists the features after the RBFs.
    assert!(report.contains("| bias | 12 |") && report.contains("| goal | 13 |"), "{report}");

    let figures = out.join("report/figures");
    let (texts, svg) = svg_texts(&figures.join("paths.svg"));
    for label in ["start", "goal", "synthetic (", "Sarsa baseline (greedy) (6)", "IRL (soft policy) (6)"] {
        assert!(has(&texts, label), "paths.svg: {label} in {texts:?}");
    }
    // Every drawn path is a translucent polyline: 6 + 6 rollouts plus the
    // demonstrations (wall centre lines, region outlines and legend samples
    // are opaque).
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let paths: Vec<_> =
        doc.descendants().filter(|n| n.has_tag_name("polyline") && n.attribute("opacity") != Some("1")).collect();
    assert!(paths.len() > 2 * COMPARE_ROLLOUTS, "paths.svg paths");
    // Walls are capsules (round ends: many points), regions discs.
    let shapes = shape_points(&svg, "polygon");
    assert!(shapes.len() >= 6 + 2 && shapes.iter().all(|p| p.len() > 4), "walls and discs as outlines");
    // The legend lies below the plot: below the x axis's description,
    // which is below the arena.
    let axis = text_y(&svg, "x (m)");
    assert!(shapes.iter().flatten().all(|p| p[1] < axis), "the arena above the x axis description");
    for entry in ["start", "goal", "synthetic (", "Sarsa baseline", "IRL (soft policy)"] {
        assert!(text_y(&svg, entry) > axis, "paths.svg: legend entry {entry} over the plot");
    }
    // The demonstrations are drawn last (on top), the learned paths thinner.
    let last = paths.last().unwrap();
    assert_eq!(last.attribute("stroke-width"), Some("2"), "the demonstrations at full width");
    let demo_colour = last.attribute("stroke").unwrap();
    let learned = &paths[..2 * COMPARE_ROLLOUTS];
    assert!(learned
        .iter()
        .all(|n| n.attribute("stroke") != Some(demo_colour) && n.attribute("stroke-width") == Some("1")));
    // No region is filled in a path group's colour.
    let path_colours: std::collections::BTreeSet<&str> = paths.iter().filter_map(|n| n.attribute("stroke")).collect();
    let fills = colours(&svg, "polygon", "fill");
    assert!(path_colours.iter().all(|c| !fills.contains(*c)), "{path_colours:?} vs {fills:?}");

    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let best = summary["headline"]["best_iteration"].as_u64().unwrap();
    // The fidelity criteria it meets or misses, as the numbers say.
    let line = report.lines().find(|l| l.starts_with("Fidelity criteria: the IRL pedestrian **")).expect(&report);
    let verdict = &line[line.find("**").unwrap() + 2..line.rfind("**").unwrap()];
    let arrived = summary["headline"]["success_irl"].as_f64().unwrap() >= 0.98;
    assert_eq!(verdict.contains("arrival"), !arrived, "{line}");
    let shape = |key: &str| summary["headline"][key].as_f64().unwrap();
    let closer = shape("procrustes_irl_vs_real") <= shape("procrustes_baseline_vs_real");
    assert_eq!(verdict.contains("shape"), !closer, "{line}");
    assert!(verdict == "meets every one" || verdict.starts_with("misses "), "{line}");
    let (texts, svg) = svg_texts(&figures.join("convergence-gradient.svg"));
    assert!(has(&texts, "||f_demo - f_pi||") && has(&texts, "standard error of f_pi"), "{texts:?}");
    assert!(texts.contains(&format!("best iteration {best}")), "{texts:?}");
    assert_eq!(x_ticks(&svg), ["0", "1"], "iteration ticks");
    let (texts, svg) = svg_texts(&figures.join("convergence-behaviour.svg"));
    assert!(has(&texts, "success rate") && has(&texts, "route `corridor` to the goal"), "{texts:?}");
    assert!(texts.contains(&format!("best iteration {best}")), "{texts:?}");
    assert!(count(&svg, "circle") >= 4, "one marker per iteration and series");
    assert_eq!(x_ticks(&svg), ["0", "1"], "iteration ticks");

    // The baseline's learning curve: one point per row of its curve.csv.
    let curve = std::fs::read_to_string(out.join("baseline/curve.csv")).unwrap();
    let windows = curve.lines().count() - 1;
    let (texts, svg) = svg_texts(&figures.join("baseline-curve.svg"));
    assert!(has(&texts, "Sarsa(lambda) baseline: learning curve") && has(&texts, "success rate"), "{texts:?}");
    let curves = data_lines(&svg, "episodes trained");
    assert!(windows >= 2 && curves.len() == 2 && curves.iter().all(|c| c.len() == windows), "{windows} windows");
    assert!(x_ticks(&svg).iter().all(|t| t.parse::<u64>().is_ok()), "{:?}", x_ticks(&svg));

    // Distributions: three quantities, three groups, counts under the boxes.
    let (texts, _) = svg_texts(&figures.join("distributions.svg"));
    for label in ["path length", "time to goal", "smallest wall clearance", "synthetic", "Sarsa baseline", "IRL"] {
        assert!(has(&texts, label), "distributions.svg: {label} in {texts:?}");
    }
    let per_path = format!("n = {COMPARE_ROLLOUTS}");
    assert!(texts.iter().filter(|t| **t == per_path).count() >= 4, "{texts:?}");

    // Figure 7: the 12 RBF features on whole-number indices.
    let (texts, svg) = svg_texts(&figures.join("feature-curves.svg"));
    assert!(
        has(&texts, "f_demo") && has(&texts, "f_pi (fitted") && texts.iter().any(|t| t.contains("P_random")),
        "{texts:?}"
    );
    assert!(has(&texts, "RBF feature index (0..11)"), "{texts:?}");
    let curves = data_lines(&svg, "RBF feature index");
    assert!(curves.len() == 2 && curves.iter().all(|c| c.len() == 12), "12 RBF points per curve");
    assert!(x_ticks(&svg).iter().all(|t| t.parse::<u64>().is_ok()), "{:?}", x_ticks(&svg));

    let (texts, svg) = svg_texts(&figures.join("reward.svg"));
    assert!(
        has(&texts, "R_theta")
            && has(&texts, "Learned reward")
            && texts.iter().any(|t| t.contains("walking the demonstrations' way"))
    );
    // 0.1 m cells over the 14 x 8 m maze, and grey cells inside its walls.
    assert!(count(&svg, "rect") > 140 * 80, "reward.svg cells");
    assert!(svg.contains("#C8C8C8"), "reward.svg marks cells inside walls");
    let (texts, svg) = svg_texts(&figures.join("speeds.svg"));
    assert!(has(&texts, "synthetic") && has(&texts, "Sarsa baseline (greedy)") && has(&texts, "IRL (soft policy)"));
    assert!(count(&svg, "rect") >= 3 * 30, "speeds.svg bars");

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
        "unlike_any_real_irl",
        "unlike_any_real_baseline",
    ] {
        let v = h[field].as_f64().unwrap_or_else(|| panic!("headline.{field} in {h}"));
        assert!((0.0..=1.0).contains(&v), "headline.{field} = {v}");
    }
    assert_eq!(h["route"], "corridor");
    // The headline is the comparison's evaluation, not a second estimate.
    assert_eq!(h["success_baseline"], summary["baseline"]["success_rate"]);
    assert_eq!(h["success_irl"], summary["irl_best"]["success_rate"]);
    assert!(h["p"].as_f64().unwrap() < h["p_random"].as_f64().unwrap() * 10.0, "P is a disparity like P_random");
    // The paths unlike any real walk are `pedirl compare`'s count on the
    // same rollouts, for both learners.
    assert!(stdout.contains("paths unlike any real walk"), "{stdout}");
    assert!(report.contains("| paths unlike any synthetic walk (share) |"), "{report}");
    for (file, field) in
        [("best/rollouts.mcap", "unlike_any_real_irl"), ("baseline/rollouts.mcap", "unlike_any_real_baseline")]
    {
        let compared = pedirl()
            .args(["compare", "--json", "--real", "data/maze-demos.mcap", "--learned"])
            .arg(out.join(file))
            .assert()
            .success();
        let compared: serde_json::Value = serde_json::from_slice(&compared.get_output().stdout).unwrap();
        assert_eq!(h[field], compared["paths"]["learned"]["unlike_any_real_share"], "{file}");
    }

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

/// A study with `irl.pace` saves the walkers' paces with its policy, says
/// so in the report, and `pedirl rollout` of its `best/q.bin` walks with
/// them (the same Q-function copied away from its `policy.json` walks
/// otherwise).
#[test]
fn a_study_with_paces_keeps_them_in_its_policy_report_and_rollouts() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    run_tiny_study(&out, &["irl.pace=true"]);
    let policy = read_policy(&out.join("best/policy.json"));
    let pace = &policy["pace"];
    let (reference, lo, hi) =
        (pace["reference"].as_f64().unwrap(), pace["range"][0].as_f64().unwrap(), pace["range"][1].as_f64().unwrap());
    // The synthetic maze walkers prefer 0.7-1.8 m/s.
    assert!(0.7 <= lo && lo < reference && reference < hi && hi <= 1.8, "{pace}");
    let report = std::fs::read_to_string(out.join("report/report.md")).unwrap();
    assert!(report.contains("Walkers keep a pace (`irl.pace`"), "{report}");

    let alone = dir.path().join("alone");
    std::fs::create_dir(&alone).unwrap();
    std::fs::copy(out.join("best/q.bin"), alone.join("q.bin")).unwrap();
    let rollout = |policy: &Path, name: &str| {
        let run = soft_rollout(policy, 20, &dir.path().join(name)).arg("--json").assert().success();
        let json: serde_json::Value = serde_json::from_slice(&run.get_output().stdout).unwrap();
        let paths = read_trajectories(&dir.path().join(name)).unwrap();
        (json["mean_wall_contacts"].as_f64().unwrap(), paths.trajectories)
    };
    let (paced_contacts, paced) = rollout(&out.join("best/q.bin"), "paced.mcap");
    let (plain_contacts, plain) = rollout(&alone.join("q.bin"), "plain.mcap");
    assert_eq!(paced.len(), plain.len());
    let positions = |t: &[pedirl::trajectory::Trajectory]| -> Vec<Vec<[f64; 2]>> {
        t.iter().map(|t| t.samples.iter().map(|s| s.position).collect()).collect()
    };
    assert_ne!(positions(&paced), positions(&plain), "contacts {paced_contacts} / {plain_contacts}");
}

/// The tolerance the best iteration was picked with is in `summary.json`
/// and the report: `walk_score_tolerance` as it is, and with
/// `irl.walk_score_noise_tolerance` the held-out walks' noise where that is
/// larger (the tiny study's six held-out maze walks give their mean length
/// to within 0.85%, above a tolerance of 0.005).
#[test]
fn the_report_names_the_tolerance_the_best_iteration_was_picked_with() {
    let read_json =
        |file: &Path| -> serde_json::Value { serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap() };
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain");
    run_tiny_study(&plain, &["irl.walk_score_tolerance=0.005"]);
    let summary = read_json(&plain.join("summary.json"));
    assert_eq!(summary["irl"]["pick_tolerance"].as_f64(), Some(0.005));
    let report = std::fs::read_to_string(plain.join("report/report.md")).unwrap();
    assert!(report.contains("walk scores within 0.005 of the highest count as a tie"), "{report}");
    let noisy = dir.path().join("noisy");
    run_tiny_study(&noisy, &["irl.walk_score_tolerance=0.005", "irl.walk_score_noise_tolerance=true"]);
    let summary = read_json(&noisy.join("summary.json"));
    let tolerance = summary["irl"]["pick_tolerance"].as_f64().unwrap();
    assert!(tolerance > 0.005 && tolerance < 0.02, "{tolerance}");
    let report = std::fs::read_to_string(noisy.join("report/report.md")).unwrap();
    let said = format!(
        "walk scores within {tolerance:.4} (the relative standard error of the held-out demonstrations' mean path \
         length, larger than `walk_score_tolerance` = 0.005) of the highest"
    );
    assert!(report.contains(&said), "{said}\n{report}");
}

/// `irl.pace_share` is kept with the policy's paces, said in the report,
/// and applied when `pedirl rollout` walks the policy: the same Q-function
/// with the share set back to 1 walks differently.
#[test]
fn a_study_with_a_pace_share_keeps_and_applies_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    run_tiny_study(&out, &["irl.pace=true", "irl.pace_share=0.5"]);
    let policy_file = out.join("best/policy.json");
    let mut policy = read_policy(&policy_file);
    assert_eq!(policy["pace"]["share"].as_f64(), Some(0.5), "{policy}");
    let report = std::fs::read_to_string(out.join("report/report.md")).unwrap();
    assert!(report.contains("plus 0.5 of its difference from it (`irl.pace_share`)"), "{report}");

    let full = dir.path().join("full");
    std::fs::create_dir(&full).unwrap();
    std::fs::copy(out.join("best/q.bin"), full.join("q.bin")).unwrap();
    policy["pace"]["share"] = serde_json::json!(1.0);
    std::fs::write(full.join("policy.json"), policy.to_string()).unwrap();
    let rollout = |policy: &Path, name: &str| {
        soft_rollout(policy, 20, &dir.path().join(name)).assert().success();
        let paths = read_trajectories(&dir.path().join(name)).unwrap().trajectories;
        paths.iter().map(|t| t.samples.iter().map(|s| s.position).collect::<Vec<_>>()).collect::<Vec<_>>()
    };
    assert_ne!(rollout(&out.join("best/q.bin"), "half.mcap"), rollout(&full.join("q.bin"), "full.mcap"));
    // A share outside (0, 1] in the file is refused, naming it.
    policy["pace"]["share"] = serde_json::json!(2.0);
    std::fs::write(full.join("policy.json"), policy.to_string()).unwrap();
    let stderr = refused_rollout(&full.join("q.bin"), &dir.path().join("bad.mcap"));
    assert!(stderr.contains("policy.json"), "{stderr}");
}

/// A study whose walkers keep lanes (`irl.lane`) saves them with the
/// paces, says so in its report, and `pedirl rollout` walks its policy with
/// them: sensing the lane offset, the Q-function tiles one more dimension,
/// and the same Q-function without the lanes in its `policy.json` is
/// refused.
#[test]
fn a_study_with_lanes_keeps_them_in_its_policy_report_and_rollouts() {
    let dir = tempfile::tempdir().unwrap();
    for (name, sensing) in [("scale", "scale"), ("offset", "offset")] {
        let out = dir.path().join(name);
        let sensing_key = format!("irl.lane_sensing=\"{sensing}\"");
        run_tiny_study(&out, &["irl.pace=true", "irl.lane=true", &sensing_key]);
        let policy_file = out.join("best/policy.json");
        let mut policy = read_policy(&policy_file);
        assert!(policy["pace"]["lane"]["line"]["reference"].as_f64().is_some_and(|c| c > 0.0), "{policy}");
        let report = std::fs::read_to_string(out.join("report/report.md")).unwrap();
        assert!(report.contains("Walkers keep a lane (`irl.lane`"), "{report}");
        assert_eq!(report.contains("`irl.lane_sensing = \"offset\"`"), sensing == "offset", "{report}");
        soft_rollout(&out.join("best/q.bin"), 4, &dir.path().join(format!("{name}.mcap"))).assert().success();
        if sensing == "offset" {
            policy["pace"].as_object_mut().unwrap().remove("lane");
            std::fs::write(&policy_file, policy.to_string()).unwrap();
            let stderr = refused_rollout(&out.join("best/q.bin"), &dir.path().join("bad.mcap"));
            assert!(stderr.contains("q.bin"), "{stderr}");
        }
    }
}

/// A study whose walkers head for destinations of their own
/// (`irl.destination_neighbours`) saves them with the paces, says so in its
/// report, and `pedirl rollout` walks its policy towards them: the same
/// Q-function without them in its `policy.json` walks other paths.
#[test]
fn a_study_with_destinations_keeps_them_in_its_policy_report_and_rollouts() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    run_tiny_study(&out, &["irl.pace=true", "irl.destination_neighbours=3", "irl.destination_beyond=0.5"]);
    let policy_file = out.join("best/policy.json");
    let mut policy = read_policy(&policy_file);
    let destination = &policy["pace"]["destination"];
    assert_eq!(destination["neighbours"].as_u64(), Some(3), "{policy}");
    assert_eq!(destination["beyond"].as_f64(), Some(0.5), "{policy}");
    let places = destination["places"].as_array().map_or(0, Vec::len);
    assert!(places > 10 && destination["ends"].as_array().map(Vec::len) == Some(places), "{destination}");
    let report = std::fs::read_to_string(out.join("report/report.md")).unwrap();
    assert!(report.contains("Walkers head for a destination of their own"), "{report}");
    assert!(report.contains("0.5 m past where it entered the goal"), "{report}");
    assert!(report.contains("shape energy distance"), "{report}");
    let rollouts = |name: &str| {
        let file = dir.path().join(name);
        soft_rollout(&out.join("best/q.bin"), 4, &file).assert().success();
        std::fs::read(file).unwrap()
    };
    let towards_destinations = rollouts("destinations.mcap");
    assert_eq!(rollouts("again.mcap"), towards_destinations, "the same seed walks the same paths");
    policy["pace"].as_object_mut().unwrap().remove("destination");
    std::fs::write(&policy_file, policy.to_string()).unwrap();
    assert_ne!(rollouts("centre.mcap"), towards_destinations, "without destinations the walkers head elsewhere");
}

/// With the pace a state dimension (`irl.pace_sensing`, every kind) the
/// saved policy's paces say so, the report too, and `pedirl rollout` of its
/// `best/q.bin` senses the pace (the same
/// Q-function away from its `policy.json` is refused where it tiles one
/// more dimension than the scenario's states).
#[test]
fn a_study_with_a_pace_dimension_rolls_out_with_it_and_only_with_it() {
    for sensing in ["speed_and_dimension", "dimension", "reward_dimension"] {
        pace_dimension_study(sensing);
    }
}

fn pace_dimension_study(sensing: &str) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    let setting = format!("irl.pace_sensing={sensing}");
    run_tiny_study(&out, &["irl.pace=true", &setting]);
    let policy = read_policy(&out.join("best/policy.json"));
    assert_eq!(policy["pace"]["sensing"], serde_json::Value::String(sensing.into()), "{policy}");
    let report = std::fs::read_to_string(out.join("report/report.md")).unwrap();
    assert!(report.contains(&format!("(`irl.pace_sensing = \"{sensing}\"`)")), "{report}");
    soft_rollout(&out.join("best/q.bin"), 5, &dir.path().join("paced.mcap")).assert().success();
    let alone = dir.path().join("alone");
    std::fs::create_dir(&alone).unwrap();
    std::fs::copy(out.join("best/q.bin"), alone.join("q.bin")).unwrap();
    let lone = soft_rollout(&alone.join("q.bin"), 5, &dir.path().join("plain.mcap")).assert();
    if sensing == "reward_dimension" {
        // Its Q-function does not tile the pace: it fits the scenario.
        lone.success();
        return;
    }
    let refused = lone.failure();
    let err = String::from_utf8_lossy(&refused.get_output().stderr).to_string();
    assert!(err.contains("q.bin") && err.contains("tile coding"), "{err}");
    assert!(!dir.path().join("plain.mcap").exists(), "nothing written for a refused policy");
}

/// A study whose best iteration is iteration 0 (here the only one: theta
/// = 0, before any step towards the demonstrations) learned nothing from
/// them, whatever its likelihood calibrated: the verdict says so.
#[test]
fn a_best_iteration_0_is_reported_as_not_learned() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let mut args = TINY_STUDY;
    args[1] = "1";
    pedirl().arg("run").args(args).arg("--out").arg(&out).assert().success();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["fidelity"]["best_is_iteration_0"].as_bool(), Some(true), "{summary}");
    let report = std::fs::read_to_string(out.join("report/report.md")).unwrap();
    assert!(report.contains("**No**: the best iteration is iteration 0 (theta = 0)"), "{report}");
}
