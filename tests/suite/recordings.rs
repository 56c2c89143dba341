//! The scenarios of the further real recordings (issue 13): four HERMES
//! runs and the ETH univ scene, and the opposite flows of the three
//! bi-directional HERMES runs and of the ETH scene. For each, the checks `replay.rs` makes of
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
    // The opposite flows: the other direction of travel of each
    // bi-directional run, in its arena turned by a half turn. They keep to
    // their right-hand lane as the first flows do.
    Recording {
        scenario: "assets/hermes-bo-opposite.toml",
        source: Source::Hermes("bo-360-050-050.txt"),
        pedestrians: 118,
        selected: 57,
        route: ("right_lane", 0.9),
    },
    Recording {
        scenario: "assets/hermes-bo-075-opposite.toml",
        source: Source::Hermes("bo-360-075-075.txt"),
        pedestrians: 136,
        selected: 56,
        route: ("right_lane", 0.9),
    },
    // boa's other right-hand stream: 31 of its 35 walks keep the right-hand
    // lane, 4 change sides.
    Recording {
        scenario: "assets/hermes-boa-opposite.toml",
        source: Source::Hermes("boa-300-050-070.txt"),
        pedestrians: 135,
        selected: 35,
        route: ("right_lane", 0.85),
    },
    // Walks from the open left-hand side to the building's entrance.
    Recording {
        scenario: "assets/eth-univ.toml",
        source: Source::Eth("obsmat.txt"),
        pedestrians: 360,
        selected: 144,
        route: ("to_entrance", 0.95),
    },
    // Its other main flow, out of the entrance and across the open
    // left-hand side (added after the defaults were chosen).
    Recording {
        scenario: "assets/eth-univ-out.toml",
        source: Source::Eth("obsmat.txt"),
        pedestrians: 360,
        selected: 81,
        route: ("out_of_scene", 0.95),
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

/// Each opposite-flow scenario is its first flow's arena turned by a half
/// turn about the corridor's centre: the same walls, body, control step,
/// tile coding and lane test, and a frame in which every recorded position
/// lands on the half turn of where the first flow's frame puts it.
#[test]
fn the_opposite_flows_walk_in_their_first_flows_arena_turned_by_a_half_turn() {
    // (first flow, opposite flow, the corridor's centre)
    let pairs = [
        ("assets/hermes-bo.toml", "assets/hermes-bo-opposite.toml", [8.6, 3.7]),
        ("assets/hermes-bo-075.toml", "assets/hermes-bo-075-opposite.toml", [8.6, 3.7]),
        ("assets/hermes-boa.toml", "assets/hermes-boa-opposite.toml", [8.6, 3.6]),
    ];
    let close = |p: [f64; 2], q: [f64; 2]| (p[0] - q[0]).abs() < 1e-9 && (p[1] - q[1]).abs() < 1e-9;
    for (first, opposite, [cx, cy]) in pairs {
        let (a, b) = (load(first), load(opposite));
        let turned = |p: [f64; 2]| [2.0 * cx - p[0], 2.0 * cy - p[1]];
        assert_eq!(a.walls.len(), b.walls.len(), "{opposite}");
        for (wa, wb) in a.walls.iter().zip(&b.walls) {
            assert_eq!(wa.thickness, wb.thickness, "{opposite}");
            assert_eq!(wa.points.len(), wb.points.len(), "{opposite}");
            for (&p, &q) in wa.points.iter().zip(&wb.points) {
                assert!(close(turned(p), q), "{opposite}: wall point {q:?} is not {p:?} turned");
            }
        }
        // The lanes are the flow's own: right-hand is right-hand again.
        assert_eq!(a.routes, b.routes, "{opposite}");
        assert_eq!(a.goal.radius, b.goal.radius, "{opposite}");
        assert_eq!(a.agent, b.agent, "{opposite}");
        assert_eq!(a.simulation, b.simulation, "{opposite}");
        assert_eq!(a.tile_coding, b.tile_coding, "{opposite}");
        assert_eq!(a.reward, b.reward, "{opposite}");
        // Centimetres, as in the Juelich files.
        for recorded in [[0.0, 0.0], [150.0, -700.0], [297.0, 650.0]] {
            let p = a.demo_transform.apply_point(recorded, 0.01);
            let q = b.demo_transform.apply_point(recorded, 0.01);
            assert!(close(turned(p), q), "{opposite}: {recorded:?} lands at {q:?}, not at {p:?} turned");
        }
    }
}
