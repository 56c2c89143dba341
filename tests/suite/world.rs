//! Physics and sensing against hand-computed values.

use crate::common;

use std::f64::consts::{FRAC_PI_2, PI};

use pedirl::actions::Action;
use pedirl::scenario::Scenario;
use pedirl::world::{AgentState, Env, Termination};

/// A 10 m x 4 m box with a wall thickness of 0.2 m; the agent walks along
/// +x from (2, 2). The right wall's inner surface is at x = 9.9.
fn corridor(max_speed: f64, dt: f64) -> Scenario {
    let text = format!(
        r#"
name = "box"
[agent]
max_speed = {max_speed}
[simulation]
dt = {dt}
max_steps = 1000
nearest_walls = 3
[start]
region = {{ shape = "point", at = [2.0, 2.0] }}
heading = {{ rule = "fixed", angle = 0.0 }}
[goal]
center = [2.0, 3.2]
radius = 0.3
[[walls]]
points = [[0.0, 0.0], [10.0, 0.0], [10.0, 4.0], [0.0, 4.0], [0.0, 0.0]]
thickness = 0.2
[tile_coding]
tilings = 8
table_rows = 1024
widths = {{ speed = 0.5, goal_angle = 0.5, goal_distance = 1.0, wall_distance = 1.0, wall_angle = 1.0 }}
"#
    );
    Scenario::from_toml_str(&text, "box.toml").unwrap()
}

fn full_speed_ahead() -> Action {
    Action::from_parts(8, 4).unwrap()
}

#[test]
fn agent_driven_into_a_wall_stops_at_it_and_never_crosses() {
    let scenario = corridor(1.8, 0.25);
    let mut env = Env::new(&scenario.world());
    env.reset(0);
    let mut contacts = 0;
    for _ in 0..200 {
        let out = env.step(full_speed_ahead());
        let x = out.info.agent.position[0];
        assert!(x <= 9.9 - 0.3 + 0.02, "agent centre at x = {x} crossed into the wall");
        contacts += u32::from(out.info.wall_contact);
    }
    let x = env.agent().position[0];
    assert!((x - 9.6).abs() < 0.02, "agent should rest against the wall at x = 9.6, is at {x}");
    assert!(contacts > 150, "pressing into the wall counts contacts, got {contacts}");
}

#[test]
fn fast_agent_does_not_tunnel_through_a_wall() {
    // 40 m/s with 0.25 s steps moves 10 m per step, far more than the
    // wall's thickness: only continuous collision detection stops it.
    let scenario = corridor(40.0, 0.25);
    let mut env = Env::new(&scenario.world());
    env.reset_to(AgentState { position: [2.0, 2.0], speed: 40.0, heading: 0.0 });
    for _ in 0..20 {
        let out = env.step(Action::KEEP);
        let x = out.info.agent.position[0];
        assert!(x < 9.9, "agent tunnelled to x = {x}");
    }
}

#[test]
fn agent_slides_along_a_wall_it_meets_at_an_angle() {
    let scenario = corridor(1.0, 0.25);
    let mut env = Env::new(&scenario.world());
    // Heading 45 degrees up and right from near the top wall.
    env.reset_to(AgentState { position: [2.0, 3.4], speed: 1.0, heading: PI / 4.0 });
    for _ in 0..8 {
        env.step(Action::KEEP);
    }
    let [x, y] = env.agent().position;
    assert!(y <= 3.9 - 0.3 + 0.02, "crossed the top wall: y = {y}");
    assert!(x > 2.0 + 8.0 * 0.25 * 0.7 * 0.9, "did not slide along the wall: x = {x}");
}

#[test]
fn sensed_features_match_hand_computed_values() {
    let scenario = corridor(1.8, 0.25);
    let mut env = Env::new(&scenario.world());
    // Agent at (1.5, 1.8) heading +x at 0.7 m/s; goal centre at (2, 3.2).
    let state = env.reset_to(AgentState { position: [1.5, 1.8], speed: 0.7, heading: 0.0 });
    let s: Vec<f64> = state.as_slice().iter().map(|&v| f64::from(v)).collect();
    assert_eq!(s.len(), 9);
    let goal_dir = (1.4f64).atan2(0.5);
    assert!((s[0] - 0.7).abs() < 1e-6, "speed {}", s[0]);
    assert!((s[1] + goal_dir).abs() < 1e-5, "goal angle {}", s[1]);
    assert!((s[2] - 0.5f64.hypot(1.4)).abs() < 1e-5, "goal distance {}", s[2]);
    // Inner wall surfaces: left x = 0.1, bottom y = 0.1, top y = 3.9;
    // distances are from the body's edge (radius 0.3), angles of the
    // nearest wall point relative to the goal line, nearest wall first.
    let expected = [
        (1.5 - 0.1 - 0.3, PI - goal_dir),         // left, nearest point due -x
        (1.8 - 0.1 - 0.3, -FRAC_PI_2 - goal_dir), // bottom, due -y
        (3.9 - 1.8 - 0.3, FRAC_PI_2 - goal_dir),  // top, due +y
    ];
    for (i, (d, a)) in expected.iter().enumerate() {
        let (got_d, got_a) = (s[3 + 2 * i], s[4 + 2 * i]);
        assert!((got_d - d).abs() < 1e-5, "wall {i}: distance {got_d}, expected {d}");
        assert!((got_a - a).abs() < 1e-5, "wall {i}: angle {got_a}, expected {a}");
    }
}

#[test]
fn a_walker_with_a_destination_senses_the_goal_line_and_the_walls_towards_it() {
    use pedirl::world::{StateVector, WalkerSenses};
    let scenario = corridor(1.8, 0.25);
    let mut env = Env::new(&scenario.world());
    let agent = AgentState { position: [1.5, 1.8], speed: 0.7, heading: 0.3 };
    let plain = env.reset_to(agent);
    let destination = [2.6, 3.3];
    env.sensor_mut().set_pace(WalkerSenses { destination: Some(destination), ..WalkerSenses::PLAIN });
    let sensed = env.sensor_mut().observe(&agent);
    let s: Vec<f64> = sensed.as_slice().iter().map(|&v| f64::from(v)).collect();
    let direction = (3.3f64 - 1.8).atan2(2.6 - 1.5);
    assert!((s[1] - (0.3 - direction)).abs() < 1e-5, "goal angle {}", s[1]);
    assert!((s[2] - 1.1f64.hypot(1.5)).abs() < 1e-5, "goal distance {}", s[2]);
    // The nearest wall (the left one, due -x) now lies at its angle from the new goal line.
    assert!((s[4] - (PI - direction)).abs() < 1e-5, "wall angle {}", s[4]);
    // A demonstration's state, sensed towards the goal's centre, turned towards the
    // destination, is what the walker heading there senses.
    let turned: StateVector = plain.towards(agent.heading, direction, 1.1f64.hypot(1.5));
    for (a, b) in turned.as_slice().iter().zip(sensed.as_slice()) {
        assert!((a - b).abs() < 1e-5, "{:?} against {:?}", turned.as_slice(), sensed.as_slice());
    }
    assert_eq!(plain.as_slice()[0], sensed.as_slice()[0]);
    assert_eq!(plain.as_slice()[3], sensed.as_slice()[3], "wall distances do not depend on the goal");
}

#[test]
fn episode_ends_at_the_goal_with_the_goal_reward() {
    let scenario = corridor(1.0, 0.25);
    let mut env = Env::new(&scenario.world());
    env.reset_to(AgentState { position: [2.0, 2.0], speed: 1.0, heading: FRAC_PI_2 });
    let mut last = None;
    for _ in 0..10 {
        let out = env.step(Action::KEEP);
        if out.done.is_some() {
            last = Some(out);
            break;
        }
        assert_eq!(out.reward, 0.0);
    }
    let out = last.expect("walking straight at the goal reaches it");
    assert_eq!(out.done, Some(Termination::Goal));
    assert_eq!(out.reward, 100.0);
    // 0.9 m to the goal disc edge at 0.25 m per step: 4 steps.
    assert_eq!(out.info.step, 4);
}

#[test]
fn episode_ends_at_the_step_limit() {
    let mut scenario = corridor(1.0, 0.25);
    scenario.simulation.max_steps = 5;
    let mut env = Env::new(&scenario.world());
    env.reset(1);
    let ends: Vec<_> = (0..5).map(|_| env.step(Action::KEEP).done).collect();
    assert_eq!(ends[..4], [None; 4]);
    assert_eq!(ends[4], Some(Termination::StepLimit));
}

#[test]
fn same_seed_same_start_and_same_steps() {
    let scenario = common::maze();
    let (mut a, mut b) = (Env::new(&scenario.world()), Env::new(&scenario.world()));
    assert_eq!(a.reset(42).as_slice(), b.reset(42).as_slice());
    for i in 0..50 {
        let action = Action::from_index((i * 7) % 81).unwrap();
        assert_eq!(a.step(action), b.step(action));
    }
    assert_ne!(a.reset(43).as_slice(), b.reset(42).as_slice());
}

/// Gliding (skipping rapier's pipeline far from walls) moves the agent as
/// rapier would: the same random walks with and without it, in the maze
/// and in a box at two speeds, step by step. Free moves are bit-identical
/// (see the unit test in world/physics.rs); at a wall, rapier's contact
/// order may differ in the last bits, so positions are compared to 1e-5 m.
#[test]
fn gliding_far_from_walls_moves_the_agent_as_rapier_does() {
    use rand::{Rng, SeedableRng};
    for scenario in [common::maze(), corridor(2.0, 0.5), corridor(20.0, 0.1)] {
        let (mut gliding, mut stepping) = (Env::new(&scenario.world()), Env::new(&scenario.world()));
        stepping.set_gliding(false);
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        let (mut steps, mut exact, mut worst) = (0, 0, 0.0f64);
        for episode in 0..60 {
            assert_eq!(gliding.reset(episode).as_slice(), stepping.reset(episode).as_slice());
            loop {
                let action = Action::from_index(rng.random_range(0..81)).unwrap();
                let (a, b) = (gliding.step(action), stepping.step(action));
                let (pa, pb) = (a.info.agent.position, b.info.agent.position);
                let gap = (pa[0] - pb[0]).hypot(pa[1] - pb[1]);
                worst = worst.max(gap);
                exact += usize::from(a == b);
                assert!(gap < 1e-5, "{} episode {episode} step {}: {pa:?} vs {pb:?}", scenario.name, a.info.step);
                assert_eq!((a.done, a.info.wall_contact), (b.done, b.info.wall_contact));
                steps += 1;
                if a.done.is_some() {
                    break;
                }
            }
        }
        println!("{}: {steps} steps, {exact} bit-identical, largest gap {worst:e} m", scenario.name);
        assert!(steps > 1000, "{steps} steps");
    }
}

/// An episode does not depend on the episodes the same world ran before
/// it: rapier keeps broad-phase, contact and island state between steps,
/// so a reused world must start every episode afresh, or a rollout's result
/// depends on which rollouts a rayon worker ran before it (and a resumed
/// run on where it restarted). Random walks in the maze touch walls often.
#[test]
fn an_episode_is_the_same_in_a_fresh_world_and_after_others() {
    use rand::{Rng, SeedableRng};

    for scenario in [
        Scenario::default_maze().unwrap(),
        Scenario::load(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/hermes-bo.toml"))).unwrap(),
    ] {
        let walk = |env: &mut Env, episode: u64| -> Vec<[f64; 2]> {
            let mut rng = rand_pcg::Pcg64::seed_from_u64(episode);
            env.reset(1000 + episode);
            (0..600)
                .map(|_| {
                    let action = Action::from_index(rng.random_range(0..pedirl::actions::NUM_ACTIONS)).unwrap();
                    env.step(action).info.agent.position
                })
                .collect()
        };
        let mut reused = Env::new(&scenario.world());
        for episode in 0..40 {
            let after_others = walk(&mut reused, episode);
            let fresh = walk(&mut Env::new(&scenario.world()), episode);
            assert!(after_others == fresh, "{}: episode {episode} depends on the episodes before it", scenario.name);
        }
    }
}

/// A world starting from given states starts every episode in one of them
/// (the seed picks which, the same one for the same seed) and draws each
/// of them over many seeds; an empty list keeps the scenario's start rule.
#[test]
fn a_world_starting_from_given_states_draws_them_by_seed() {
    let scenario = common::maze();
    let starts = [
        AgentState { position: [1.0, 1.0], speed: 1.2, heading: 0.3 },
        AgentState { position: [1.5, 1.2], speed: 0.8, heading: -0.2 },
        AgentState { position: [1.2, 0.9], speed: 1.5, heading: 0.0 },
    ];
    let mut env = Env::new(&scenario.world().starting_from(&starts));
    let mut seen = [0usize; 3];
    for seed in 0..300 {
        env.reset(seed);
        let agent = *env.agent();
        let k = starts.iter().position(|s| *s == agent).expect("the episode starts in one of the given states");
        seen[k] += 1;
        env.reset(seed);
        assert_eq!(*env.agent(), agent, "the same seed picks the same state");
    }
    assert!(seen.iter().all(|&n| n > 60), "all three are drawn about equally often: {seen:?}");

    let (mut rule, mut empty) = (Env::new(&scenario.world()), Env::new(&scenario.world().starting_from(&[])));
    for seed in 0..20 {
        assert_eq!(rule.reset(seed).as_slice(), empty.reset(seed).as_slice());
        assert_eq!(rule.agent().speed, scenario.agent.initial_speed);
    }
}

/// Without a positive share, visited states or start states the world
/// is unchanged, so runs without exploring starts draw what they drew.
#[test]
fn a_world_without_a_share_of_exploring_starts_is_unchanged() {
    let spec = Scenario::default_maze().unwrap().world();
    let start = AgentState { position: [1.0, 1.0], speed: 1.2, heading: 0.3 };
    let states = spec.clone().starting_from(&[start]);
    assert_eq!(states.clone().exploring(&[start], 0.0, 1.0), states);
    assert_eq!(states.clone().exploring(&[], 0.5, 1.0), states);
    assert_eq!(spec.clone().exploring(&[start], 0.5, 1.0), spec, "the start rule stays");
    assert!(matches!(states.exploring(&[start], 0.5, 1.0).start, pedirl::world::spec::StartDistribution::Exploring(_)));
}

/// Revisiting starts a share of the episodes at the stuck states (the
/// seed decides which episodes, the same for the same seed) and the others
/// as before; without stuck states or a share the world is unchanged.
#[test]
fn a_revisiting_world_starts_its_share_of_episodes_where_rollouts_got_stuck() {
    let scenario = common::maze();
    let start = AgentState { position: [1.0, 1.0], speed: 1.2, heading: 0.3 };
    let stuck = AgentState { position: [7.0, 6.5], speed: 0.0, heading: -2.0 };
    let states = scenario.world().starting_from(&[start]);
    assert_eq!(states.clone().revisiting(&[], 0.5), states);
    assert_eq!(states.clone().revisiting(&[stuck], 0.0), states);
    let mut env = Env::new(&states.revisiting(&[stuck], 0.25));
    let mut revisits = 0;
    for seed in 0..400 {
        env.reset(seed);
        let agent = *env.agent();
        assert!(agent == stuck || agent == start, "{agent:?}");
        revisits += usize::from(agent == stuck);
        env.reset(seed);
        assert_eq!(*env.agent(), agent, "the same seed starts the same way");
    }
    assert!((70..=130).contains(&revisits), "a quarter of 400 episodes revisit: {revisits}");
}

/// The pocket of uo-060's holding area beside the corridor's entrance,
/// where a learned pedestrian once stood pressed against the end wall for
/// 590 steps, the goal straight ahead through the wall (docs/irl.md).
const POCKET: AgentState = AgentState { position: [5.4, 0.82], speed: 1.375, heading: 0.112 };

fn uo_060(sensing: pedirl::world::spec::GoalSensing) -> Scenario {
    let mut scenario = Scenario::shipped("hermes-uo-060").unwrap().unwrap();
    scenario.simulation.goal_sensing = sensing;
    scenario
}

#[test]
fn walkable_path_sensing_points_round_the_wall_and_agrees_with_the_line_in_sight_of_the_goal() {
    use pedirl::world::spec::GoalSensing;
    let mut line = Env::new(&uo_060(GoalSensing::StraightLine).world());
    let mut path = Env::new(&uo_060(GoalSensing::WalkablePath).world());
    let (through, round) = (line.reset_to(POCKET), path.reset_to(POCKET));
    // Along the line the goal lies dead ahead, through the end wall.
    assert!(through.as_slice()[1].abs() < 0.01, "{through:?}");
    // Along the floor it lies to the left, through the corridor's mouth
    // (the state's goal angle is heading minus goal direction), and further.
    assert!(round.as_slice()[1] < -0.5, "{round:?}");
    assert!(round.as_slice()[2] > through.as_slice()[2], "{round:?} against {through:?}");
    // The wall angles turn with the goal's frame: same walls, same distances.
    assert_eq!(round.as_slice()[3], through.as_slice()[3]);
    // In the corridor, in sight of the goal, the two are the same.
    let in_corridor = AgentState { position: [9.0, 1.9], speed: 1.3, heading: 0.05 };
    assert_eq!(line.reset_to(in_corridor), path.reset_to(in_corridor));
    // A walkable-path scenario is another scenario to a saved Q-function.
    assert_ne!(uo_060(GoalSensing::WalkablePath).fingerprint(), uo_060(GoalSensing::StraightLine).fingerprint());
    // And the default keeps the scenario's fingerprint of before.
    assert_eq!(
        uo_060(GoalSensing::StraightLine).fingerprint(),
        Scenario::shipped("hermes-uo-060").unwrap().unwrap().fingerprint()
    );
}

#[test]
fn goal_sensing_is_read_from_the_scenario_file_and_a_typo_names_the_field() {
    let base = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/hermes-uo-060.toml")).unwrap();
    let with = |value: &str| base.replacen("[simulation]\n", &format!("[simulation]\ngoal_sensing = \"{value}\"\n"), 1);
    let scenario = Scenario::from_toml_str(&with("walkable_path"), "uo-060-path.toml").unwrap();
    assert_eq!(scenario.simulation.goal_sensing, pedirl::world::spec::GoalSensing::WalkablePath);
    assert!(scenario.world().goal_paths.is_some());
    let err = Scenario::from_toml_str(&with("shortest"), "uo-060-path.toml").unwrap_err().to_string();
    assert!(err.contains("goal_sensing") && err.contains("walkable_path") && err.contains("uo-060-path.toml"), "{err}");
}
