//! Replaying demonstrations, the synthetic reference walks and the HERMES
//! scenarios.

use crate::common;

use std::path::{Path, PathBuf};

use pedirl::actions::Action;
use pedirl::demos::import::{import_file, ImportError, ImportOptions, OptionsError, TraceFormat};
use pedirl::demos::replay::{replay_trajectories, ReplayError, ReplayOptions, ReplaySet, REPLAY_FILE, SUMMARY_FILE};
use pedirl::demos::synth::{synthesize, WalkerConfig, SYNTH_KIND};
use pedirl::scenario::{Scenario, ScenarioError};
use pedirl::store::mcap::{read_trajectories, write_trajectories};
use pedirl::trajectory::DatasetTransform;
use pedirl::trajectory::{Trajectory, TrajectorySet, TrajectorySource};
use pedirl::world::Sensor;

/// The committed synthetic walks and how data/README.md says they were made.
const MAZE_DEMOS: &str = "data/maze-demos.mcap";
const MAZE_DEMOS_WALKERS: usize = 30;
const MAZE_DEMOS_SEED: u64 = 0;

fn repo_file(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// A walk at constant velocity, sampled at 16 Hz like a recording.
fn straight(id: u64, from: [f64; 2], velocity: [f64; 2], seconds: f64) -> Trajectory {
    let source = TrajectorySource { origin: "test".into(), kind: "test".into() };
    Trajectory::straight(id, from, velocity, seconds, 16.0, source)
}

fn set_of(trajectories: Vec<Trajectory>) -> TrajectorySet {
    TrajectorySet { trajectories, frame_rate: Some(16.0), description: "test walks".into() }
}

mod straight_walks {
    use super::*;

    #[test]
    fn constant_speed_replays_to_constant_speed_and_the_keep_action() {
        let maze = common::maze();
        // Along y = 2 (below the corridor) and diagonally up, both clear.
        for (velocity, heading) in [([1.2, 0.0], 0.0), ([0.6, 0.5], 0.5f64.atan2(0.6))] {
            let set = set_of(vec![straight(1, [2.0, 1.5], velocity, 4.0)]);
            let replay = replay_trajectories(&maze, &set, &ReplayOptions::default()).unwrap();
            assert!(replay.skipped.is_empty());
            let demo = &replay.demos[0];
            let speed = velocity[0].hypot(velocity[1]);
            let steps = (4.0 / maze.simulation.dt).round() as usize;
            assert_eq!(demo.len(), steps + 1, "4 s at dt {}", maze.simulation.dt);
            assert_eq!(demo.actions.len(), steps);
            for a in &demo.agents {
                assert!((a.speed - speed).abs() < 1e-9, "{}", a.speed);
                assert!((a.heading - heading).abs() < 1e-9, "{}", a.heading);
            }
            assert!(demo.actions.iter().all(|&a| a == Action::KEEP), "{:?}", demo.actions);
            assert!(demo.residuals.iter().all(|r| r[0].abs() < 1e-9 && r[1].abs() < 1e-9));
            let first = demo.state_vector(0).unwrap();
            assert!((f64::from(first.speed()) - speed).abs() < 1e-6);
            assert_eq!(first.len(), maze.state_len());
            assert!(demo.penetrations.iter().all(|&p| p == 0.0));
            assert!(!demo.stats.flagged && demo.stats.samples_outside_walls == 0);
            let summary = replay.summary();
            assert_eq!(summary.penetration_free_share, 1.0);
            assert!(summary.residuals.speed_max < 1e-9 && summary.residuals.heading_max < 1e-9);
        }
    }

    #[test]
    fn walking_through_a_wall_is_flagged_with_its_depth_and_time() {
        let maze = common::maze();
        // Straight up through both corridor walls (y = 4.0 and 5.6) at x = 5.
        let through = straight(7, [5.0, 3.0], [0.0, 1.0], 3.5);
        let clear = straight(8, [2.0, 1.5], [1.2, 0.0], 4.0);
        let replay = replay_trajectories(&maze, &set_of(vec![through, clear]), &ReplayOptions::default()).unwrap();
        let flagged: Vec<u64> = replay.flagged().map(|d| d.trajectory_id).collect();
        assert_eq!(flagged, vec![7]);
        let stats = &replay.demos[0].stats;
        // Centre on the wall's centre line: body radius 0.3 + half the 0.2 m wall.
        assert!((stats.max_penetration - 0.4).abs() < 1e-5, "{}", stats.max_penetration);
        assert_eq!(stats.max_penetration_time, Some(1.0));
        assert!(stats.min_clearance < -0.39);
        let summary = replay.summary();
        assert_eq!((summary.replayed, summary.penetration_free), (2, 1));
        assert_eq!(summary.penetration_free_share, 0.5);
        assert_eq!(summary.flagged.len(), 1);
        assert_eq!(summary.flagged[0].trajectory_id, 7);
        // A tolerance above the depth accepts it.
        let lenient = ReplayOptions::default().with_penetration_tolerance(0.5);
        let replay =
            replay_trajectories(&maze, &set_of(vec![straight(7, [5.0, 3.0], [0.0, 1.0], 3.5)]), &lenient).unwrap();
        assert_eq!(replay.flagged().count(), 0);
    }
}

mod files {
    use super::*;

    fn maze_replay() -> ReplaySet {
        let demos = read_trajectories(&repo_file(MAZE_DEMOS)).unwrap();
        replay_trajectories(&common::maze(), &demos, &ReplayOptions::default()).unwrap()
    }

    #[test]
    fn replay_file_round_trips_exactly_and_summary_is_written() {
        let replay = maze_replay();
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("replay-out");
        let summary = replay.write(&out).unwrap();
        let back = ReplaySet::load(&out).unwrap();
        assert_eq!(back, replay, "every float must come back bit for bit");
        back.check_fits(&common::maze()).unwrap();
        let on_disk: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join(SUMMARY_FILE)).unwrap()).unwrap();
        assert_eq!(on_disk["replayed"], summary.replayed);
        assert_eq!(on_disk["trajectories"].as_array().unwrap().len(), summary.replayed);
        assert!(on_disk["residuals"]["heading_mean"].as_f64().is_some());
    }

    #[test]
    fn loading_names_what_is_wrong() {
        let dir = tempfile::tempdir().unwrap();
        let missing = ReplaySet::load(dir.path()).unwrap_err();
        assert!(matches!(missing, ReplayError::Io { .. }));
        assert!(missing.to_string().contains(REPLAY_FILE), "{missing}");

        let file = dir.path().join(REPLAY_FILE);
        std::fs::write(&file, "{\n  \"format_version\": 1,\n  \"scenario\": oops\n}").unwrap();
        let err = ReplaySet::load(dir.path()).unwrap_err();
        assert!(matches!(err, ReplayError::Parse { .. }), "{err}");
        assert!(err.to_string().contains("line 3"), "{err}");

        let replay = maze_replay();
        let mut newer = serde_json::to_value(&replay).unwrap();
        newer["format_version"] = 2.into();
        std::fs::write(&file, serde_json::to_vec(&newer).unwrap()).unwrap();
        assert!(matches!(ReplaySet::load(dir.path()), Err(ReplayError::UnsupportedVersion { found: 2, .. })));

        let mut broken = replay.clone();
        broken.demos[3].actions.pop();
        std::fs::write(&file, serde_json::to_vec(&broken).unwrap()).unwrap();
        let err = ReplaySet::load(dir.path()).unwrap_err();
        assert!(matches!(err, ReplayError::Inconsistent { index: 3, .. }), "{err}");
        assert!(err.to_string().contains("actions"), "{err}");

        let other = common::open_room();
        assert!(matches!(replay.check_fits(&other), Err(ReplayError::ScenarioMismatch { .. })));
    }
}

/// The committed reference walks of data/maze-demos.mcap.
mod maze_demos {
    use super::*;

    #[test]
    fn committed_walks_read_back_take_the_corridor_and_replay_cleanly() {
        let maze = common::maze();
        let set = read_trajectories(&repo_file(MAZE_DEMOS)).unwrap();
        assert_eq!(set.trajectories.len(), MAZE_DEMOS_WALKERS);
        assert_eq!(set.frame_rate, Some(16.0));
        assert!(set.description.contains("synthetic"), "{}", set.description);
        let corridor = &maze.routes()[0];
        assert_eq!(corridor.name, "corridor");
        for t in &set.trajectories {
            assert_eq!(t.source.kind, SYNTH_KIND);
            let path: Vec<[f64; 2]> = t.samples.iter().map(|s| s.position).collect();
            assert!(corridor.taken_by(&path), "walk {} misses the corridor", t.id);
        }
        let replay = replay_trajectories(&maze, &set, &ReplayOptions::default()).unwrap();
        let summary = replay.summary();
        println!(
            "maze demos: {} replayed, {} states, penetration-free {:.3}, residuals speed mean {:.4} max {:.4} v_max, heading mean {:.4} max {:.4} rad",
            summary.replayed,
            summary.states,
            summary.penetration_free_share,
            summary.residuals.speed_mean,
            summary.residuals.speed_max,
            summary.residuals.heading_mean,
            summary.residuals.heading_max
        );
        assert_eq!(summary.replayed, MAZE_DEMOS_WALKERS);
        assert_eq!(summary.max_penetration, 0.0);
        assert_eq!(summary.routes.get("corridor"), Some(&MAZE_DEMOS_WALKERS));
        assert_eq!(summary.reached_goal, MAZE_DEMOS_WALKERS);
    }

    #[test]
    fn committed_walks_are_what_the_documented_command_generates() {
        let maze = common::maze();
        let committed = read_trajectories(&repo_file(MAZE_DEMOS)).unwrap();
        let regenerated = synthesize(&maze, MAZE_DEMOS_WALKERS, MAZE_DEMOS_SEED, &WalkerConfig::default()).unwrap();
        assert_eq!(
            committed.trajectories, regenerated.set.trajectories,
            "data/maze-demos.mcap is stale: regenerate it with the command in data/README.md"
        );
    }

    #[test]
    fn mcap_imports_back_unchanged_and_can_be_moved() {
        let path = repo_file(MAZE_DEMOS);
        let written = read_trajectories(&path).unwrap();
        let (set, report) = import_file(&path, TraceFormat::Mcap, &ImportOptions::default()).unwrap();
        assert_eq!(set, written);
        assert_eq!(
            (report.pedestrians_kept, report.samples_kept),
            (written.trajectories.len(), written.sample_count())
        );
        assert!(report.repairs.is_empty());

        let shift =
            ImportOptions::default().with_transform(DatasetTransform { offset: [1.0, -2.0], ..Default::default() });
        let (moved, _) = import_file(&path, TraceFormat::Mcap, &shift).unwrap();
        let (a, b) = (&written.trajectories[0].samples[5], &moved.trajectories[0].samples[5]);
        assert_eq!(b.position, [a.position[0] + 1.0, a.position[1] - 2.0]);
        assert_eq!(b.velocity, a.velocity);

        let framed = ImportOptions::default().with_frame_rate(16.0);
        let err = import_file(&path, TraceFormat::Mcap, &framed).unwrap_err();
        assert!(matches!(err, ImportError::InvalidOptions { source: OptionsError::NotForFormat { .. }, .. }), "{err}");
        let not_mcap = common::fixture("scenarios/open.toml");
        let err = import_file(&not_mcap, TraceFormat::Mcap, &ImportOptions::default()).unwrap_err();
        assert!(err.to_string().contains("open.toml"), "{err}");
    }
}

mod synth {
    use super::*;

    #[test]
    fn same_seed_same_bytes_other_seed_other_walks() {
        let maze = common::maze();
        let config = WalkerConfig::default();
        let a = synthesize(&maze, 5, 42, &config).unwrap();
        let b = synthesize(&maze, 5, 42, &config).unwrap();
        assert_eq!(a, b);
        let dir = tempfile::tempdir().unwrap();
        let (pa, pb) = (dir.path().join("a.mcap"), dir.path().join("b.mcap"));
        write_trajectories(&pa, &a.set, None).unwrap();
        write_trajectories(&pb, &b.set, None).unwrap();
        assert_eq!(std::fs::read(&pa).unwrap(), std::fs::read(&pb).unwrap());

        let c = synthesize(&maze, 5, 43, &config).unwrap();
        assert_ne!(a.set.trajectories, c.set.trajectories);
        // Walker i does not depend on how many walkers are drawn.
        let more = synthesize(&maze, 8, 42, &config).unwrap();
        assert_eq!(a.set.trajectories[..], more.set.trajectories[..5]);
    }

    #[test]
    fn speeds_follow_free_walking_and_every_walk_is_clear_of_walls() {
        let maze = common::maze();
        let config = WalkerConfig::default();
        let walkers = 2000;
        let out = synthesize(&maze, walkers, 7, &config).unwrap();
        let s = &out.summary;
        println!(
            "{walkers} walkers: preferred speed mean {:.4} sd {:.4}, walked mean {:.4} m/s, min clearance {:.3} m",
            s.mean_preferred_speed, s.sd_preferred_speed, s.mean_speed, s.min_clearance
        );
        // Standard error of the mean 0.26 / sqrt(2000) = 0.006; clipping to
        // [0.7, 1.8] lowers the mean by about 0.004 and the spread a little.
        assert!((s.mean_preferred_speed - 1.34).abs() < 0.02, "{}", s.mean_preferred_speed);
        assert!((s.sd_preferred_speed - 0.26).abs() < 0.02, "{}", s.sd_preferred_speed);
        assert!(s.per_walker.iter().all(|w| (config.speed_min..=config.speed_max).contains(&w.preferred_speed)));
        // Starting from rest, turning and stopping cost some speed.
        assert!(s.mean_speed > 1.0 && s.mean_speed < s.mean_preferred_speed, "{}", s.mean_speed);
        assert!(s.min_clearance >= config.min_clearance);
        let mut sensor = Sensor::new(&maze.wall_segments(), maze.goal, maze.agent.radius, 3);
        let corridor = &maze.routes()[0];
        for t in &out.set.trajectories {
            assert!(t.samples.iter().all(|x| sensor.penetration(x.position) == 0.0));
            let path: Vec<[f64; 2]> = t.samples.iter().map(|x| x.position).collect();
            assert!(corridor.taken_by(&path));
            assert!(maze.goal.contains(path[path.len() - 1]));
        }
    }

    #[test]
    fn impossible_configs_are_refused() {
        let maze = common::maze();
        // A scenario without routes gives the walker nothing to follow.
        let open = common::open_room();
        assert!(synthesize(&open, 1, 0, &WalkerConfig::default()).is_err());
        let config: WalkerConfig = toml::from_str("lateral_spread = 1.5").unwrap();
        assert!(synthesize(&maze, 1, 0, &config).is_err());
        assert!(toml::from_str::<WalkerConfig>("speed = 1.0").is_err());
    }
}

mod scenario_fields {
    use super::*;

    fn maze_with(extra: &str) -> Result<Scenario, ScenarioError> {
        let text = format!("{}\n{extra}", pedirl::scenario::DEFAULT_SCENARIO_TOML);
        Scenario::from_toml_str(&text, "maze-variant.toml")
    }

    #[test]
    fn demo_transform_and_selection_parse_and_are_checked() {
        let maze = common::maze();
        assert_eq!(maze.demo_transform, DatasetTransform::default());
        // An explicit identity leaves the fingerprint (and saved models) alone.
        let identity = maze_with("[demo_transform]\n").unwrap();
        assert_eq!(identity.fingerprint(), maze.fingerprint());

        let moved = maze_with("[demo_transform]\nunit_scale = 0.01\nflip_y = true\noffset = [1.0, 2.0]\n").unwrap();
        assert_eq!(moved.demo_transform.unit_scale, Some(0.01));
        assert!(moved.demo_transform.flip_y);
        assert_ne!(moved.fingerprint(), maze.fingerprint());

        let selecting = maze_with("[demo_selection]\nmin_duration = 2.0\n").unwrap();
        assert_eq!(selecting.demo_selection.min_duration, Some(2.0));

        let unknown = maze_with("[demo_transform]\nscale = 2.0\n").unwrap_err();
        assert!(matches!(unknown, ScenarioError::Parse { .. }) && unknown.to_string().contains("scale"), "{unknown}");
        let negative = maze_with("[demo_transform]\nunit_scale = -1.0\n").unwrap_err();
        assert!(matches!(&negative, ScenarioError::Invalid { field, .. } if field == "demo_transform"), "{negative}");
        let bad =
            maze_with("[demo_selection]\ndirection = { direction = [0.0, 0.0], min_cosine = 0.5 }\n").unwrap_err();
        assert!(matches!(&bad, ScenarioError::Invalid { field, .. } if field == "demo_selection"), "{bad}");
    }

    #[test]
    fn hermes_scenarios_are_valid() {
        for name in ["assets/hermes-uo.toml", "assets/hermes-bo.toml"] {
            let scenario = Scenario::load(&repo_file(name)).unwrap();
            let summary = scenario.summary(name).unwrap();
            assert!(summary.shortest_path > 12.0, "{name}: {}", summary.shortest_path);
            assert_ne!(scenario.demo_transform, DatasetTransform::default());
        }
    }
}

/// The real HERMES walks in the HERMES scenarios (skipped without the files).
mod hermes {
    use super::*;
    use crate::common::{
        assert_no_trace_inside_walls, hermes_file, import_demonstrations, print_replay_summary, HERMES_BO, HERMES_UO,
    };

    /// The recording `file` imported into `scenario`'s frame: (everything, the selection).
    fn demonstrations(file: &str, scenario: &Scenario) -> Option<(TrajectorySet, TrajectorySet)> {
        Some(import_demonstrations(&hermes_file(file)?, TraceFormat::Juelich, scenario))
    }

    fn check(file: &str, scenario_file: &str, expected_selected: usize) {
        let scenario = Scenario::load(&repo_file(scenario_file)).unwrap();
        let Some((all, selected)) = demonstrations(file, &scenario) else {
            return;
        };
        assert_no_trace_inside_walls(&scenario, &all);
        assert_eq!(selected.trajectories.len(), expected_selected);
        let replay = replay_trajectories(&scenario, &selected, &ReplayOptions::default()).unwrap();
        let summary = replay.summary();
        print_replay_summary(&scenario, &all, &selected, &summary);
        assert!(summary.skipped.is_empty());
        assert!(summary.penetration_free_share >= 0.95, "{}", summary.penetration_free_share);
        assert_eq!(summary.samples_outside_walls, 0);
    }

    #[test]
    fn uo_replays_in_its_scenario_without_penetration() {
        check(HERMES_UO, "assets/hermes-uo.toml", 61);
    }

    #[test]
    fn bo_replays_in_its_scenario_without_penetration() {
        check(HERMES_BO, "assets/hermes-bo.toml", 61);
    }

    #[test]
    fn bo_lanes_walkers_keep_right() {
        let scenario = Scenario::load(&repo_file("assets/hermes-bo.toml")).unwrap();
        let Some((_, selected)) = demonstrations(HERMES_BO, &scenario) else {
            return;
        };
        let replay = replay_trajectories(&scenario, &selected, &ReplayOptions::default()).unwrap();
        let routes = replay.summary().routes;
        // In the recording this flow forms the lane on its right-hand side.
        let right = routes.get("right_lane").copied().unwrap_or(0);
        assert!(right * 10 >= selected.trajectories.len() * 9, "{routes:?}");
    }
}

/// A valid recording with a time jump (or any trace lasting longer than
/// `MAX_RESAMPLED_SAMPLES` steps) is refused by resampling before it
/// allocates, naming the trajectory (a 1e9 s jump asked for 8e18 bytes).
#[test]
fn time_jumps_of_any_size_are_refused_before_resampling_allocates() {
    use pedirl::demos::resample::{resample, ResampleError, ResampleOptions, Smoothing, MAX_RESAMPLED_SAMPLES};
    use pedirl::trajectory::{Trajectory, TrajectorySample, TrajectorySource};
    // At dt = 0.5 s, MAX_RESAMPLED_SAMPLES steps span 5e5 s.
    for jump in [6e5, 1e7, 1e9, 1e15, 1e300] {
        let times = [0.0, 0.0625, 0.125, 0.125 + jump];
        let samples = times.iter().enumerate().map(|(i, &t)| TrajectorySample::at(t, [i as f64, 1.0])).collect();
        let t = Trajectory { id: 7, samples, source: TrajectorySource::default() };
        for smoothing in [Smoothing::None, Smoothing::default()] {
            let Err(err) = resample(&t, &ResampleOptions::new(0.5).with_smoothing(smoothing)) else {
                panic!("a jump of {jump} s was resampled");
            };
            assert!(matches!(err, ResampleError::TooManySamples { id: 7, limit: MAX_RESAMPLED_SAMPLES, .. }), "{err}");
            assert!(err.to_string().contains("trajectory 7"), "{err}");
        }
    }
    // A tiny step on an ordinary walk too.
    let walk = Trajectory::straight(3, [0.0, 0.0], [1.0, 0.0], 60.0, 16.0, TrajectorySource::default());
    let Err(err) = resample(&walk, &ResampleOptions::new(1e-12)) else { panic!("dt = 1e-12 s was resampled") };
    assert!(matches!(err, ResampleError::TooManySamples { id: 3, .. }), "{err}");
}
