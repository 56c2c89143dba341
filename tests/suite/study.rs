//! The study as a library type: `Study::run` on a tiny protocol, its
//! summary written and read back by one type, and `StudyRun::open` finding
//! everything (the recorded scenario, the comparison rollouts, the learned
//! policy with its temperature) without being told again.

use std::path::{Path, PathBuf};

use pedirl::irl::{BestIteration, IrlConfig};
use pedirl::study::{OpenOptions, Protocol, ReplayedDemonstrations, Study, StudyConfig, StudyRun, StudySummary};

/// A study small enough for a test on `scenario` (None: the default maze)
/// with the shipped maze demonstrations.
fn tiny(scenario: Option<&Path>) -> StudyConfig {
    tiny_with_seed(scenario, 4)
}

/// [`tiny`] with another seed.
fn tiny_with_seed(scenario: Option<&Path>, seed: u64) -> StudyConfig {
    let file = format!(
        "seed = {seed}\ncompare_rollouts = 5\n[irl]\niterations = 2\nfirst_episodes = 120\nepisodes = 40\nrollouts = 4\n\
         [irl.prototypes]\ncount = 10\n[baseline.training]\nepisodes = 150\n"
    );
    let mut config =
        StudyConfig::layered(Some(Protocol::Fast), Some((&file, "tiny.toml")), toml::Table::new()).unwrap();
    config.scenario = scenario.map(Path::to_path_buf);
    config.demos = Some(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/maze-demos.mcap"));
    config
}

#[test]
fn a_study_runs_writes_its_summary_and_opens_again() {
    let dir = tempfile::tempdir().unwrap();
    // The maze under another name: a run must come back with this scenario
    // (from summary.json), not the embedded default.
    let scenario_file = dir.path().join("renamed.toml");
    let text = pedirl::scenario::DEFAULT_SCENARIO_TOML.replacen("name = \"maze\"", "name = \"maze-renamed\"", 1);
    assert!(text.contains("maze-renamed"), "the maze's name line changed");
    std::fs::write(&scenario_file, text).unwrap();
    let config = tiny(Some(&scenario_file));
    let study = Study::new(config.clone(), false).unwrap();
    let out = dir.path().join("study");
    let mut iterations = 0;
    let (summary, lock) = study
        .run(&out, false, &mut |e| {
            if let pedirl::study::StudyEvent::Iteration { .. } = e {
                iterations += 1;
            }
        })
        .unwrap();
    drop(lock);
    assert_eq!(iterations, 2);
    assert_eq!(summary.irl.config, config.irl);
    assert_eq!(summary.baseline.episodes, 5);

    // One type writes and reads summary.json.
    let read = StudySummary::read(&out.join("summary.json")).unwrap();
    assert_eq!(read, summary);

    let run = StudyRun::open(&out, &OpenOptions::default()).unwrap();
    assert_eq!(run.scenario.name, "maze-renamed");
    assert_eq!(run.baseline_paths.trajectories.len(), 5);
    assert_eq!(run.irl_paths.trajectories.len(), 5);
    let policy = run.learned_policy().unwrap();
    assert_eq!(policy.settings.temperature, config.irl.soft_q.temperature);
    assert_eq!(policy.settings.iteration, summary.irl.best.iteration);
    // The run kept the iteration the documented rule picks from its
    // records, and the report and `compare` read that one back.
    assert_eq!(BestIteration::select(&run.records, summary.irl.pick_rule()), Some(summary.irl.best.clone()));
    assert_eq!(run.reward.iteration, summary.irl.best.iteration);
    run.baseline_q().unwrap();
    let real = run.real().unwrap();
    assert!(!real.set.trajectories.is_empty());

    // The IRL pedestrian starts where a demonstration starts (the fast
    // protocol's demonstrated starts); the baseline from the scenario's
    // start rule it was trained from.
    assert_eq!(config.irl.episode_start, pedirl::irl::EpisodeStart::Demonstrated);
    let starts = run.replayed_demonstrations().unwrap().demonstrations(&run.scenario).starts();
    assert!(!starts.is_empty());
    let first = |t: &pedirl::trajectory::Trajectory| t.samples[0].position;
    for path in &run.irl_paths.trajectories {
        assert!(
            starts.iter().any(|s| s.position == first(path)),
            "IRL path {} starts at a demonstration's start",
            path.id
        );
    }
    for path in &run.baseline_paths.trajectories {
        assert!(starts.iter().all(|s| s.position != first(path)), "baseline path {} starts by the rule", path.id);
    }
}

#[test]
fn a_missing_study_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let err = StudyRun::open(dir.path(), &OpenOptions::default()).unwrap_err().to_string();
    assert!(err.contains("summary.json") && err.contains("pedirl run"), "{err}");
}

#[test]
fn unchecked_settings_do_not_make_a_study() {
    let mut config = tiny(None);
    config.irl.rollouts = 1;
    let err = Study::new(config, false).unwrap_err().to_string();
    assert!(err.contains("rollouts must be at least 2"), "{err}");
}

/// A study into a folder whose baseline was trained with another seed (or
/// budget) is refused before anything is trained or overwritten, naming
/// what differs; the same settings reuse it.
#[test]
fn a_folder_holding_another_seeds_baseline_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    let config = tiny(None);
    let (_, lock) = Study::new(config.clone(), false).unwrap().run(&out, false, &mut |_| {}).unwrap();
    drop(lock);
    let q_before = std::fs::read(out.join("baseline/q.bin")).unwrap();

    let mut reused = false;
    let (_, lock) = Study::new(config.clone(), false)
        .unwrap()
        .run(&out, false, &mut |e| reused |= matches!(e, pedirl::study::StudyEvent::BaselineReused { .. }))
        .unwrap();
    drop(lock);
    assert!(reused, "the same settings reuse the folder's baseline");

    let mut other_seed = config.clone();
    other_seed.baseline.training.seed += 1;
    let err = Study::new(other_seed, false).unwrap().run(&out, false, &mut |_| {}).unwrap_err().to_string();
    assert!(err.contains("baseline trained with other settings") && err.contains("seed 4, asked for 5"), "{err}");
    let mut other_budget = config;
    other_budget.baseline.training.episodes += 10;
    let err = Study::new(other_budget, false).unwrap().run(&out, false, &mut |_| {}).unwrap_err().to_string();
    assert!(err.contains("150 episodes, asked for 160"), "{err}");
    assert_eq!(std::fs::read(out.join("baseline/q.bin")).unwrap(), q_before, "the baseline is untouched");
}

/// With `irl.walk_score_noise_tolerance`, the best iteration's tolerance is
/// the held-out walks' noise where that is larger than
/// `walk_score_tolerance`: on the maze's synthetic walks, seed 0 holds out
/// six whose mean length is known to within 1.4%, seed 4 six known to
/// within 0.6%. Off (the default), it is `walk_score_tolerance`.
#[test]
fn the_pick_tolerance_is_the_noise_of_the_held_out_walks_where_it_is_larger() {
    let demos_file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/maze-demos.mcap");
    let scenario = pedirl::scenario::Scenario::default_maze().unwrap();
    let demos = ReplayedDemonstrations::load(&scenario, &demos_file).unwrap().demonstrations(&scenario);
    for (seed, widened) in [(0, true), (4, false)] {
        let off = tiny_with_seed(None, seed);
        let config =
            StudyConfig { irl: IrlConfig { walk_score_noise_tolerance: true, ..off.irl.clone() }, ..off.clone() };
        let (_, held_out) = demos.split(config.irl.holdout, config.irl.seed);
        let noise = held_out.mean_path_length_relative_error().unwrap();
        assert_eq!(noise > config.irl.walk_score_tolerance, widened, "seed {seed}: {noise}");
        let dir = tempfile::tempdir().unwrap();
        let (summary, _lock) =
            Study::new(config.clone(), false).unwrap().run(&dir.path().join("study"), false, &mut |_| {}).unwrap();
        assert_eq!(summary.irl.pick_tolerance, Some(noise.max(config.irl.walk_score_tolerance)), "seed {seed}");
        let dir = tempfile::tempdir().unwrap();
        let (summary, _lock) =
            Study::new(off, false).unwrap().run(&dir.path().join("study"), false, &mut |_| {}).unwrap();
        assert_eq!(summary.irl.pick_tolerance, Some(0.01), "seed {seed}, off");
    }
}

/// `iteration_fidelity` compares every iteration's policy with the real
/// traces as the final comparison compares the best one: one line per
/// iteration, the best iteration's line the study's own measures, and the
/// run itself as without it.
#[test]
fn iteration_fidelity_measures_every_iteration_as_the_best_one_is_measured() {
    use pedirl::study::{read_iteration_fidelity, AnalysisConfig, FidelityMeasures, StudyAnalysis};
    let plain = StudyConfig { irl: IrlConfig { iterations: 3, ..tiny(None).irl }, ..tiny(None) };
    let observed = StudyConfig { iteration_fidelity: true, ..plain.clone() };
    let dir = tempfile::tempdir().unwrap();
    let run = |config: &StudyConfig, name: &str| {
        let out = dir.path().join(name);
        let (summary, _lock) = Study::new(config.clone(), false).unwrap().run(&out, false, &mut |_| {}).unwrap();
        (out, summary)
    };
    let (plain_dir, plain_summary) = run(&plain, "plain");
    let (out, summary) = run(&observed, "observed");
    assert!(read_iteration_fidelity(&plain_dir.join("iteration-fidelity.jsonl")).unwrap().is_none());
    let rows = read_iteration_fidelity(&out.join("iteration-fidelity.jsonl")).unwrap().expect("written");
    assert_eq!(rows.iter().map(|r| r.iteration).collect::<Vec<_>>(), vec![0, 1, 2]);

    // The run is the same.
    let opened = StudyRun::open(&out, &OpenOptions::default()).unwrap();
    let plain_run = StudyRun::open(&plain_dir, &OpenOptions::default()).unwrap();
    let without_time = |run: &StudyRun| {
        run.records.iter().cloned().map(|r| pedirl::irl::IterationRecord { wall_time_s: 0.0, ..r }).collect::<Vec<_>>()
    };
    assert_eq!(without_time(&opened), without_time(&plain_run));
    assert_eq!(summary.irl.best, plain_summary.irl.best);
    assert_eq!(summary.irl_best, plain_summary.irl_best);

    // The best iteration's line is the final comparison's measures.
    let real = opened.real().unwrap();
    let analysis = StudyAnalysis::compute(&opened.results(&real.set), &AnalysisConfig::default()).unwrap();
    let best = &rows[summary.irl.best.iteration as usize];
    assert_eq!(best.paths, FidelityMeasures::of(&analysis.irl_vs_real));
    assert_eq!(best.procrustes, analysis.headline.procrustes_irl_vs_real);
    assert_eq!(best.success, analysis.headline.success_irl);
    assert_eq!(best.route, analysis.headline.route_share_irl);
    // The iterations differ (the lines are not one measurement repeated).
    assert!(rows.windows(2).any(|w| w[0].paths != w[1].paths), "{rows:?}");
}
