//! The scenarios of the further real recordings (issue 13): four HERMES
//! runs and the ETH univ scene. For each, the checks `replay.rs` makes of
//! the first two HERMES scenarios: the scenario validates, the import and
//! the scenario's `[demo_selection]` keep the expected walks, no recorded
//! position lies inside a wall, no selected walk penetrates a wall by more
//! than the replay tolerance (0.05 m), and the routes classify the walks as
//! the recording shows. Tests whose data is absent print why and pass.

use crate::common::{self, assert_no_trace_inside_walls, import_demonstrations, print_replay_summary};

use std::path::{Path, PathBuf};

use pedirl::demos::import::TraceFormat;
use pedirl::demos::replay::{replay_trajectories, ReplayOptions};
use pedirl::scenario::Scenario;

/// Where a recording is read from.
#[derive(Clone, Copy)]
enum Source {
    /// A file of `PEDIRL_HERMES_DIR`.
    Hermes(&'static str),
    /// A file of `PEDIRL_ETH_DIR`.
    Eth(&'static str),
}

impl Source {
    fn path(self) -> Option<PathBuf> {
        match self {
            Source::Hermes(name) => common::hermes_file(name),
            Source::Eth(name) => common::eth_file(name),
        }
    }

    fn format(self) -> TraceFormat {
        match self {
            Source::Hermes(_) => TraceFormat::Juelich,
            Source::Eth(_) => TraceFormat::Eth,
        }
    }
}

/// One recording, its scenario and what the recording says about it.
struct Recording {
    scenario: &'static str,
    source: Source,
    /// Pedestrians in the file.
    pedestrians: usize,
    /// Walks the scenario's `[demo_selection]` keeps.
    selected: usize,
    /// The route the walks take, and the share of them that must take it.
    route: (&'static str, f64),
}

const RECORDINGS: &[Recording] = &[
    Recording {
        scenario: "assets/hermes-uo-060.toml",
        source: Source::Hermes("uo-060-180-180.txt"),
        pedestrians: 66,
        selected: 66,
        route: ("corridor", 1.0),
    },
    Recording {
        scenario: "assets/hermes-uo-100.toml",
        source: Source::Hermes("uo-100-300-300.txt"),
        pedestrians: 100,
        selected: 100,
        route: ("corridor", 1.0),
    },
    // The flow towards +x forms the lane on its right-hand side.
    Recording {
        scenario: "assets/hermes-bo-075.toml",
        source: Source::Hermes("bo-360-075-075.txt"),
        pedestrians: 136,
        selected: 80,
        route: ("right_lane", 0.9),
    },
    // The stream of the flow towards +x that leaves by its right-hand
    // corner (36 of 63) keeps to the right-hand half of the corridor.
    Recording {
        scenario: "assets/hermes-boa.toml",
        source: Source::Hermes("boa-300-050-070.txt"),
        pedestrians: 135,
        selected: 36,
        route: ("right_lane", 0.9),
    },
    // Walks from the open left-hand side to the building's entrance.
    Recording {
        scenario: "assets/eth-univ.toml",
        source: Source::Eth("obsmat.txt"),
        pedestrians: 360,
        selected: 144,
        route: ("to_entrance", 0.95),
    },
];

fn load(rel: &str) -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn every_recording_scenario_validates() {
    for r in RECORDINGS {
        let scenario = load(r.scenario);
        assert!(!scenario.routes.is_empty(), "{}: no routes", r.scenario);
        assert!(scenario.routes.iter().any(|route| route.name == r.route.0), "{}: no route {}", r.scenario, r.route.0);
    }
}

/// Import, selection and replay of one recording in its scenario.
fn check(r: &Recording) {
    let scenario = load(r.scenario);
    let Some(path) = r.source.path() else {
        return;
    };
    let (all, selected) = import_demonstrations(&path, r.source.format(), &scenario);
    assert_eq!(all.trajectories.len(), r.pedestrians, "{}", scenario.name);
    assert_no_trace_inside_walls(&scenario, &all);
    assert_eq!(selected.trajectories.len(), r.selected, "{}", scenario.name);

    let options = ReplayOptions::default();
    let replay = replay_trajectories(&scenario, &selected, &options).unwrap();
    let summary = replay.summary();
    print_replay_summary(&scenario, &all, &selected, &summary);
    assert!(summary.skipped.is_empty(), "{}: {:?}", scenario.name, summary.skipped);
    assert_eq!(summary.replayed, r.selected);
    // No selected walk goes through a wall: none is flagged, i.e. none
    // overlaps one by more than the tolerance.
    assert!(summary.flagged.is_empty(), "{}: {:?}", scenario.name, summary.flagged);
    assert!(summary.max_penetration <= options.penetration_tolerance);
    assert_eq!(summary.samples_outside_walls, 0, "{}", scenario.name);

    let (route, share) = r.route;
    let taking = summary.routes.get(route).copied().unwrap_or(0);
    assert!(
        taking as f64 >= share * summary.replayed as f64,
        "{}: {taking} of {} take `{route}`: {:?}",
        scenario.name,
        summary.replayed,
        summary.routes
    );
    // The goal is where the selected walks end: nearly all of them enter it.
    assert!(
        summary.reached_goal * 10 >= summary.replayed * 9,
        "{}: {} reach the goal",
        scenario.name,
        summary.reached_goal
    );
}

#[test]
fn every_recording_replays_in_its_scenario_without_penetration() {
    for r in RECORDINGS {
        check(r);
    }
}
