//! Inverse RL: prototypes, features, feature expectations and the loop's
//! reproducibility and resume, on the small open room.

use crate::common;

use pedirl::actions::Action;
use pedirl::irl::{
    estimate_policy, EpisodeStart, EpisodeWorld, FeatureExpectations, IrlError, IrlModel, PrototypeConfig, Prototypes,
    RewardFeatures, ACTION_FEATURES, DEFAULT_SIGMA_PER_SPACING,
};
use pedirl::irl::{run_irl, Demonstration, Demonstrations, HoldOut, IrlConfig, IrlRunError};
use pedirl::irl::{speed_agreement, BestIteration, IrlSummary, IterationRecord, PickRule, TieBreak};
use pedirl::irl::{LearnedPolicy, PolicySettings, POLICY_FILE, POLICY_Q_FILE};
use pedirl::qfunction::QFunction;
use pedirl::scenario::Scenario;
use pedirl::world::{
    AgentState, Env, LaneModel, LaneSensing, OwnDimension, PaceModel, PaceSensing, PreferenceLine, Sensor, StateVector,
    WalkPreference,
};

/// Straight walks from near the start to the goal at 1.2 m/s, sensed in
/// the scenario: stand-ins for replayed demonstrations.
fn straight_demos(scenario: &Scenario, count: usize) -> Demonstrations {
    straight_demos_at(scenario, count, |_| 1.2)
}

/// Straight walks as [`straight_demos`], walk `k` at `speed_of(k)` m/s.
fn straight_demos_at(scenario: &Scenario, count: usize, speed_of: impl Fn(usize) -> f64) -> Demonstrations {
    let walls = scenario.wall_segments();
    let mut sensor = Sensor::new(&walls, scenario.goal, scenario.agent.radius, scenario.simulation.nearest_walls);
    let goal = scenario.goal.center;
    let mut demos = Demonstrations::default();
    for k in 0..count {
        let start = [1.0 + 0.05 * k as f64, 1.3 - 0.04 * k as f64];
        let (dx, dy) = (goal[0] - start[0], goal[1] - start[1]);
        let len = dx.hypot(dy);
        let heading = dy.atan2(dx);
        let speed = speed_of(k);
        let step = speed * scenario.simulation.dt;
        let visited: Vec<AgentState> = (0..)
            .map(|i| i as f64 * step)
            .take_while(|d| *d < len - scenario.goal.radius)
            .map(|d| AgentState {
                position: [start[0] + d * heading.cos(), start[1] + d * heading.sin()],
                speed,
                heading,
            })
            .collect();
        let states: Vec<StateVector> = visited.iter().map(|agent| sensor.observe(agent)).collect();
        // The walked path ends with the first step into the goal.
        let last = visited.last().map_or(start, |a| a.position);
        let into_goal = [last[0] + step * heading.cos(), last[1] + step * heading.sin()];
        let path: Vec<[f64; 2]> = visited.iter().map(|a| a.position).chain([into_goal]).collect();
        // Actions that differ from step to step, so every action feature
        // has something to count; the last one steps into the goal.
        let actions = (0..states.len()).map(|t| Action::from_index((7 * t + k) % 81).unwrap()).collect();
        demos.demos.push(Demonstration {
            trajectory_id: k as u64,
            states,
            actions,
            route: None,
            reached_goal: true,
            path_length: None,
            start: Some(AgentState { position: start, speed, heading }),
            visited,
            path,
        });
    }
    demos
}

fn small_config() -> IrlConfig {
    IrlConfig {
        iterations: 3,
        first_episodes: 150,
        episodes: 50,
        rollouts: 20,
        prototypes: PrototypeConfig { count: 16, ..PrototypeConfig::default() },
        ..IrlConfig::fast()
    }
}

#[test]
fn more_prototypes_than_distinct_states_is_an_error_that_says_so() {
    let scenario = common::open_room();
    let demos = straight_demos(&scenario, 2);
    let states: Vec<StateVector> = demos.all_states().copied().collect();
    let n = states.len();
    let err = Prototypes::fit(&states, &PrototypeConfig { count: n + 1, ..Default::default() }).unwrap_err();
    match &err {
        IrlError::TooManyPrototypes { requested, distinct } => {
            assert_eq!(*requested, n + 1);
            assert_eq!(*distinct, n);
        }
        other => panic!("unexpected {other:?}"),
    }
    assert!(err.to_string().contains(&format!("only {n} distinct states")), "{err}");
}

#[test]
fn prototypes_find_well_separated_clusters() {
    // Two tight clusters of states: K-means with 2 prototypes must put one
    // prototype on each.
    let mut states = Vec::new();
    for i in 0..50 {
        let e = i as f32 * 1e-3;
        states.push(StateVector::from_slice(&[0.2 + e, -1.0, 2.0]).unwrap());
        states.push(StateVector::from_slice(&[1.5 - e, 1.0, 8.0]).unwrap());
    }
    let p = Prototypes::fit(&states, &PrototypeConfig { count: 2, ..Default::default() }).unwrap();
    let features = RewardFeatures::new(p, None, false);
    let a = features.phi(&states[0], None);
    let b = features.phi(&states[1], None);
    // Each cluster lights up a different feature.
    let top = |v: &[f64]| if v[0] > v[1] { 0 } else { 1 };
    assert_ne!(top(&a), top(&b));
    assert!(a[top(&a)] > 0.99 && b[top(&b)] > 0.99, "{a:?} {b:?}");
}

#[test]
fn demonstration_expectations_are_discounted_sums() {
    let scenario = common::open_room();
    let demos = straight_demos(&scenario, 3);
    let states: Vec<StateVector> = demos.all_states().copied().collect();
    let p = Prototypes::fit(&states, &PrototypeConfig { count: 4, ..Default::default() }).unwrap();
    let features = RewardFeatures::new(p, None, true).with_goal_feature(true).with_action_features(true);
    let f = FeatureExpectations::of_demonstrations(&demos, &features, 0.9);
    // The bias feature sums gamma^t over each demonstration's length.
    let expected: f64 =
        demos.demos.iter().map(|d| (0..d.states.len()).map(|t| 0.9f64.powi(t as i32)).sum::<f64>()).sum::<f64>() / 3.0;
    assert!((f.mean[4] - expected).abs() < 1e-12, "{} vs {expected}", f.mean[4]);
    assert_eq!(f.samples, 3);
    assert!(f.mean[..4].iter().all(|v| *v > 0.0));
    // The goal feature is the discounted time after arriving,
    // gamma^len / (1 - gamma).
    let expected: f64 = demos.demos.iter().map(|d| 0.9f64.powi(d.states.len() as i32) / 0.1).sum::<f64>() / 3.0;
    assert!((f.mean[5] - expected).abs() < 1e-12, "{} vs {expected}", f.mean[5]);
    // Each action feature sums gamma^t over the steps whose action lights
    // it (the demonstrations' actions, the same way a rollout's count).
    assert_eq!(f.mean.len(), 6 + ACTION_FEATURES);
    let mut expected = vec![0.0; ACTION_FEATURES];
    for demo in &demos.demos {
        for (t, (state, &action)) in demo.states.iter().zip(&demo.actions).enumerate() {
            let phi = features.phi(state, Some(action));
            for (e, p) in expected.iter_mut().zip(&phi[6..]) {
                *e += 0.9f64.powi(t as i32) * p / 3.0;
            }
        }
    }
    for (k, (got, want)) in f.mean[6..].iter().zip(&expected).enumerate() {
        assert!((got - want).abs() < 1e-12, "action feature {k}: {got} vs {want}");
    }
    assert!(f.mean[6..].iter().all(|&v| v > 0.0), "every action feature counted: {:?}", &f.mean[6..]);
}

#[test]
fn speed_bands_are_fitted_on_the_demonstrated_speeds_and_counted_in_f_demo() {
    let scenario = common::open_room();
    // Without paces: with them each walker senses their own steady speed
    // as the reference pace, and the sensed speeds would not spread.
    let config = IrlConfig {
        speed_bands: 3,
        pace: false,
        prototypes: PrototypeConfig { count: 4, ..PrototypeConfig::default() },
        ..small_config()
    };
    // Six walkers at 0.9 to 1.65 m/s.
    let demos = straight_demos_at(&scenario, 6, |k| 0.9 + 0.15 * k as f64);
    let model = IrlModel::fit(&demos, 0, &config).expect("fits");
    let bands = model.features.speed_bands.as_ref().expect("the speeds spread");
    assert_eq!(bands.len(), 3);
    assert!(bands.centres.windows(2).all(|w| w[0] < w[1]), "{:?}", bands.centres);
    assert!(bands.centres[0] > 0.9 - 1e-6 && bands.centres[2] < 1.65 + 1e-6, "{:?}", bands.centres);
    let indices = model.features.speed_band_indices();
    assert_eq!(indices.end, model.features.len(), "the bands come last");
    assert_eq!(model.f_demo.mean.len(), model.features.len());
    assert!(model.f_demo.mean[indices].iter().all(|&f| f > 0.0), "{:?}", model.f_demo.mean);
    // Without them, and with walkers that all keep one speed, none.
    let none = IrlModel::fit(&demos, 0, &IrlConfig { speed_bands: 0, ..config.clone() }).expect("fits");
    assert_eq!(none.features.speed_bands, None);
    assert_eq!(none.features.len() + 3, model.features.len());
    let one_speed = IrlModel::fit(&straight_demos(&scenario, 6), 0, &config).expect("fits");
    assert_eq!(one_speed.features.speed_bands, None);
}

#[test]
fn the_rbf_width_follows_the_prototype_spacing_by_the_multiple_given_up_to_its_cap() {
    let scenario = common::open_room();
    let demos = straight_demos_at(&scenario, 6, |k| 0.9 + 0.15 * k as f64);
    let config = IrlConfig { prototypes: PrototypeConfig { count: 4, ..PrototypeConfig::default() }, ..small_config() };
    let default = IrlModel::fit(&demos, 0, &config).expect("fits");
    let spacing = default.features.prototypes.mean_nearest_distance();
    assert!(spacing > 0.0);
    assert_eq!(default.features.sigma, DEFAULT_SIGMA_PER_SPACING * spacing);
    // The same multiple written out is the default, bit for bit.
    let pinned = IrlConfig { sigma_per_spacing: Some(DEFAULT_SIGMA_PER_SPACING), ..config.clone() };
    assert_eq!(IrlModel::fit(&demos, 0, &pinned).expect("fits"), default);
    let narrow = IrlModel::fit(&demos, 0, &IrlConfig { sigma_per_spacing: Some(1.5), ..config.clone() }).expect("fits");
    assert_eq!(narrow.features.prototypes, default.features.prototypes);
    assert_eq!(narrow.features.sigma, 1.5 * spacing);
    assert_ne!(narrow.f_demo, default.f_demo, "a narrower width changes the features");
    // A cap above the derived width changes nothing; below it, it is the width.
    let above = IrlConfig { sigma_max: Some(2.0 * default.features.sigma), ..config.clone() };
    assert_eq!(IrlModel::fit(&demos, 0, &above).expect("fits"), default);
    let capped =
        IrlModel::fit(&demos, 0, &IrlConfig { sigma_max: Some(0.5 * default.features.sigma), ..config.clone() })
            .expect("fits");
    assert_eq!(capped.features.sigma, 0.5 * default.features.sigma);
    // Absent, neither is written, so run files keep their fingerprint.
    let json = serde_json::to_value(&config).unwrap();
    assert!(json.get("sigma_per_spacing").is_none() && json.get("sigma_max").is_none(), "{json}");
    // A width and a multiple at once, or a multiple that is not positive, are refused.
    let both = IrlConfig { sigma: Some(1.0), sigma_per_spacing: Some(1.5), ..config.clone() };
    assert!(both.check().unwrap_err().to_string().contains("sigma and sigma_per_spacing both set"));
    let both = IrlConfig { sigma: Some(1.0), sigma_max: Some(1.5), ..config.clone() };
    assert!(both.check().unwrap_err().to_string().contains("sigma and sigma_max both set"));
    for bad in [0.0, -1.0, f64::NAN] {
        let err = IrlConfig { sigma_per_spacing: Some(bad), ..config.clone() }.check().unwrap_err();
        assert!(err.to_string().contains("sigma_per_spacing must be positive"), "{err}");
        let err = IrlConfig { sigma_max: Some(bad), ..config.clone() }.check().unwrap_err();
        assert!(err.to_string().contains("sigma_max must be positive"), "{err}");
    }
}

/// Speed of the paced test walkers: six at 0.9 to 1.65 m/s.
fn paced_speed(k: usize) -> f64 {
    0.9 + 0.15 * k as f64
}

/// Settings with paces sensed as `sensing` and four prototypes, and six
/// straight walks at [`paced_speed`], each keeping their speed.
fn paced_walkers(scenario: &Scenario, sensing: PaceSensing) -> (IrlConfig, Demonstrations) {
    let config = IrlConfig {
        pace: true,
        pace_sensing: sensing,
        prototypes: PrototypeConfig { count: 4, ..PrototypeConfig::default() },
        ..small_config()
    };
    (config, straight_demos_at(scenario, 6, paced_speed))
}

/// With `irl.pace`, each demonstrated walker senses their speed against
/// their own pace (all at the population's reference), and the simulated
/// walkers of the run's world draw a pace from the fitted ones.
#[test]
fn paces_are_fitted_on_the_demonstrated_walks_and_drawn_by_simulated_walkers() {
    let scenario = common::open_room();
    let (config, demos) = paced_walkers(&scenario, PaceSensing::Speed);
    let model = IrlModel::fit(&demos, 0, &config).expect("fits");
    let pace = model.pace.clone().expect("the walkers keep paces");
    let mean = (0..6).map(paced_speed).sum::<f64>() / 6.0;
    assert!((pace.reference() - mean).abs() < 1e-9, "{pace:?}");
    assert!((pace.line.range[0] - 0.9).abs() < 1e-9 && (pace.line.range[1] - 1.65).abs() < 1e-9, "{pace:?}");
    // Entering at their pace: the line is the identity, no residual.
    assert!((pace.line.slope - 1.0).abs() < 1e-9 && pace.line.intercept.abs() < 1e-9, "{pace:?}");
    // Every demonstrated state is sensed at the reference pace.
    let sensed = demos.sensed_by(Some(&pace));
    assert!(sensed.all_states().all(|s| (f64::from(s.speed()) - mean).abs() < 1e-5));
    assert_eq!(*demos.sensed_by(None), demos);
    // Without paces, states keep their speeds and the model has none.
    let plain = IrlModel::fit(&demos, 0, &IrlConfig { pace: false, ..config.clone() }).expect("fits");
    assert_eq!(plain.pace, None);
    assert_ne!(plain.f_demo, model.f_demo);

    // A simulated walker entering at 1.2 m/s keeps the pace 1.2 m/s (the
    // line, no residual) and senses its speed times reference / 1.2.
    let start = AgentState { position: [1.0, 1.0], speed: 1.2, heading: 0.0 };
    let world = scenario.world().starting_from(&[start]);
    let mut paced = Env::new(&world.clone().with_pace(Some(&pace)));
    let sensed = paced.reset(7);
    assert!((f64::from(sensed.speed()) - 1.2 * mean / 1.2).abs() < 1e-5, "{sensed:?}");
    let mut plain = Env::new(&world);
    assert!((f64::from(plain.reset(7).speed()) - 1.2).abs() < 1e-6);
    // The scale lasts the episode and only it: a reset_to senses plainly.
    let step = paced.step(Action::from_index(40).unwrap());
    assert!((f64::from(step.state.speed()) - paced.agent().speed * mean / 1.2).abs() < 1e-5);
    assert!((f64::from(paced.reset_to(start).speed()) - 1.2).abs() < 1e-6);
}

/// The median nearest-wall distance over a walk's states.
fn kept_clearance(demo: &Demonstration) -> f64 {
    let mut distances: Vec<f64> = demo.states.iter().filter_map(|s| s.nearest_wall_distance().map(f64::from)).collect();
    distances.sort_by(f64::total_cmp);
    let n = distances.len();
    if n % 2 == 1 {
        distances[n / 2]
    } else {
        (distances[n / 2 - 1] + distances[n / 2]) / 2.0
    }
}

/// With `irl.lane`, each demonstrated walker senses the walls against the
/// clearance they keep (all at the population's reference), contact still
/// reads as 0, and a simulated walker senses them scaled by the reference
/// over a clearance drawn for it within the demonstrated ones.
/// With `irl.destination_neighbours`, each demonstration senses the goal
/// line towards where it entered the goal, and a simulated walker heads for
/// where a walk that passed near their start went.
#[test]
fn destinations_are_where_the_walks_entered_the_goal_and_drawn_from_the_walks_near_the_start() {
    let scenario = common::open_room();
    let (config, demos) = paced_walkers(&scenario, PaceSensing::Speed);
    let config = IrlConfig { destination_neighbours: 2, ..config };
    let model = IrlModel::fit(&demos, 0, &config).expect("fits");
    let pace = model.pace.clone().expect("the walkers keep paces");
    let destinations = pace.destination.clone().expect("and destinations");
    assert_eq!(destinations.neighbours, 2);
    assert_eq!(destinations.places.len(), demos.visited().len());
    // Each demonstrated state now heads for its walk's own end: towards
    // it the goal angle is 0 (they walk straight at it) and the distance
    // to it is the rest of the walk.
    let sensed = demos.sensed_by(Some(&pace));
    for (plain, sensed) in demos.demos.iter().zip(&sensed.demos) {
        let end = *plain.path.last().unwrap();
        for (agent, state) in plain.visited.iter().zip(&sensed.states) {
            let rest = (end[0] - agent.position[0]).hypot(end[1] - agent.position[1]);
            assert!(f64::from(state.goal_angle()).abs() < 1e-4, "{state:?}");
            assert!((f64::from(state.goal_distance()) - rest).abs() < 1e-4, "{state:?} {rest}");
        }
    }
    // With `destination_beyond` the destination lies that far on along
    // the walk's last step: straight ahead still, and further.
    let beyond = IrlModel::fit(&demos, 0, &IrlConfig { destination_beyond: 0.5, ..config.clone() }).expect("fits");
    let pace_beyond = beyond.pace.clone().expect("paces");
    assert_eq!(pace_beyond.destination.as_ref().map(|d| d.beyond), Some(0.5));
    let sensed_beyond = demos.sensed_by(Some(&pace_beyond));
    for (plain, sensed) in demos.demos.iter().zip(&sensed_beyond.demos) {
        let end = *plain.path.last().unwrap();
        for (agent, state) in plain.visited.iter().zip(&sensed.states) {
            let rest = (end[0] - agent.position[0]).hypot(end[1] - agent.position[1]) + 0.5;
            assert!(f64::from(state.goal_angle()).abs() < 1e-3, "{state:?}");
            assert!((f64::from(state.goal_distance()) - rest).abs() < 1e-3, "{state:?} {rest}");
        }
    }
    // The walks start 6 cm apart and head for the goal's centre from
    // different sides, so their ends differ: each walker of one start
    // heads for the end of one of the two walks that passed nearest.
    let start = demos.demos[0].visited[0];
    let ends: Vec<[f64; 2]> = demos.demos.iter().map(|d| *d.path.last().unwrap()).collect();
    let world = scenario.world().starting_from(&[start]).with_pace(Some(&pace));
    let mut env = Env::new(&world);
    let mut drawn = Vec::new();
    for seed in 0..16 {
        let state = env.reset(seed);
        let goal_distance = f64::from(state.goal_distance());
        let end = ends
            .iter()
            .position(|e| ((e[0] - start.position[0]).hypot(e[1] - start.position[1]) - goal_distance).abs() < 1e-4)
            .expect("a walk's end");
        drawn.push(end);
    }
    drawn.sort_unstable();
    drawn.dedup();
    assert_eq!(drawn, vec![0, 1], "the ends of the two walks nearest to the first one's start");
    // Without destinations, the goal line runs to the centre.
    let central = IrlModel::fit(&demos, 0, &IrlConfig { destination_neighbours: 0, ..config.clone() }).expect("fits");
    assert_eq!(central.pace.as_ref().and_then(|p| p.destination.as_ref()), None);
    assert_ne!(central.f_demo, model.f_demo);
    let bad = IrlConfig { pace: false, destination_neighbours: 2, ..config.clone() };
    assert!(bad.validate().unwrap_err().to_string().contains("destination_neighbours needs pace"));
    let bad = IrlConfig { destination_neighbours: 0, destination_beyond: 1.0, ..config.clone() };
    assert!(bad.validate().unwrap_err().to_string().contains("destination_beyond needs destination_neighbours"));
    let bad = IrlConfig { destination_beyond: -1.0, ..config };
    assert!(bad.validate().unwrap_err().to_string().contains("destination_beyond must be a distance"));
}

#[test]
fn lanes_are_fitted_on_the_demonstrated_walks_and_drawn_by_simulated_walkers() {
    let scenario = common::open_room();
    let (config, demos) = paced_walkers(&scenario, PaceSensing::Speed);
    let config = IrlConfig { lane: true, ..config };
    let model = IrlModel::fit(&demos, 0, &config).expect("fits");
    let pace = model.pace.clone().expect("the walkers keep paces");
    let lane = pace.lane.clone().expect("and lanes");
    let kept: Vec<f64> = demos.demos.iter().map(kept_clearance).collect();
    let reference = kept.iter().sum::<f64>() / kept.len() as f64;
    assert!((lane.line.reference - reference).abs() < 1e-6, "{lane:?}");
    assert!(kept.iter().any(|&c| (c - reference).abs() > 0.01), "the walks keep different clearances: {kept:?}");
    // Every demonstrated walk keeps the reference clearance as sensed,
    // each of its wall distances scaled alike.
    let sensed = demos.sensed_by(Some(&pace));
    for (plain, sensed) in demos.demos.iter().zip(&sensed.demos) {
        assert!((kept_clearance(sensed) - reference).abs() < 1e-5, "{sensed:?}");
        let scale = reference / kept_clearance(plain);
        for (p, s) in plain.states.iter().zip(&sensed.states) {
            let (p, s) = (p.as_slice(), s.as_slice());
            for k in [3, 5] {
                assert!((f64::from(s[k]) - scale * f64::from(p[k])).abs() < 1e-5, "{p:?} {s:?}");
            }
            assert_eq!((p[4], p[6]), (s[4], s[6]), "angles are not scaled");
        }
    }
    assert_eq!(StateVector::new(1.0, 0.0, 2.0).with_walls_scaled(2.0).as_slice(), &[1.0, 0.0, 2.0]);
    let mut touching = StateVector::new(1.0, 0.0, 2.0);
    touching.push_wall(0.0, 0.5);
    assert_eq!(touching.with_walls_scaled(3.0).nearest_wall_distance(), Some(0.0), "contact reads as 0");
    // Lanes change what the reward is fitted on; without them there is none.
    let unlaned = IrlModel::fit(&demos, 0, &IrlConfig { lane: false, ..config.clone() }).expect("fits");
    assert_eq!(unlaned.pace.as_ref().and_then(|p| p.lane.as_ref()), None);
    assert_ne!(unlaned.f_demo, model.f_demo);

    // Simulated walkers from one start sense its walls scaled by the
    // reference over a clearance drawn within the demonstrated ones, not
    // all the same one, and plainly without lanes.
    let start = AgentState { position: [1.0, 1.0], speed: 1.2, heading: 0.0 };
    let world = scenario.world().starting_from(&[start]);
    let plain_distance = f64::from(Env::new(&world.clone().with_pace(unlaned.pace.as_ref())).reset(7).as_slice()[3]);
    let mut laned = Env::new(&world.with_pace(Some(&pace)));
    let mut scales = Vec::new();
    for seed in 0..12 {
        let scale = f64::from(laned.reset(seed).as_slice()[3]) / plain_distance;
        let clearance = reference / scale;
        assert!(clearance > lane.line.range[0] - 1e-4 && clearance < lane.line.range[1] + 1e-4, "{clearance}");
        // The scale lasts the episode.
        let step = laned.step(Action::from_index(40).unwrap());
        let plain_now = Sensor::new(&scenario.wall_segments(), scenario.goal, scenario.agent.radius, 2)
            .wall_readings(laned.agent().position)[0]
            .distance;
        assert!((f64::from(step.state.as_slice()[3]) - scale * plain_now).abs() < 1e-4);
        scales.push(scale);
    }
    assert!(scales.iter().any(|s| (s - scales[0]).abs() > 1e-3), "one lane for every walker: {scales:?}");

    // Sensed as an offset, the walls are plain and the nearest one's
    // distance minus the walk's clearance comes last, seen by the reward
    // (normalised by its own spread, the rest by the plain states') and
    // tiled by the Q-function at the wall distance's width.
    let offset_config = IrlConfig { lane_sensing: LaneSensing::Offset, ..config.clone() };
    let offset = IrlModel::fit(&demos, 0, &offset_config).expect("fits");
    let offset_pace = offset.pace.clone().unwrap();
    assert_eq!(offset_pace.own_dimension(), Some(OwnDimension::LaneOffset));
    assert!(offset_pace.in_reward() && offset_pace.in_q());
    let plain_len = scenario.state_len();
    let sensed = demos.sensed_by(Some(&offset_pace));
    for (plain, sensed) in demos.demos.iter().zip(&sensed.demos) {
        let kept = kept_clearance(plain);
        for (p, s) in plain.states.iter().zip(&sensed.states) {
            assert_eq!(s.len(), plain_len + 1);
            assert_eq!(&s.as_slice()[1..plain_len], &p.as_slice()[1..plain_len], "walls plain");
            let want = f64::from(p.nearest_wall_distance().unwrap()) - kept;
            assert!((f64::from(s.as_slice()[plain_len]) - want).abs() < 1e-5, "{s:?}");
        }
    }
    let normaliser = &offset.features.prototypes.normaliser;
    assert_eq!(normaliser.dims(), plain_len + 1);
    assert_eq!(&normaliser.scale[..plain_len], &unlaned.features.prototypes.normaliser.scale[..]);
    let widths = scenario.q_spec().for_pace(Some(&offset_pace)).coder.widths().to_vec();
    assert_eq!((widths.len(), widths[plain_len]), (plain_len + 1, widths[3]));
    let start_world = scenario.world().starting_from(&[start]).with_pace(Some(&offset_pace));
    let mut env = Env::new(&start_world);
    let state = env.reset(3);
    assert_eq!(state.len(), plain_len + 1);
    assert_eq!(&state.as_slice()[3..plain_len], &Env::new(&scenario.world()).reset_to(start).as_slice()[3..]);
    let clearance = f64::from(state.nearest_wall_distance().unwrap()) - f64::from(state.as_slice()[plain_len]);
    assert!(clearance > lane.line.range[0] - 1e-4 && clearance < lane.line.range[1] + 1e-4, "{clearance}");
    let dimension = IrlConfig { pace_sensing: PaceSensing::Dimension, ..offset_config };
    let err = dimension.validate().unwrap_err().to_string();
    assert!(err.contains("lane_sensing") && err.contains("pace_sensing"), "{err}");

    // Lanes are sensed with paces, and a share of them in (0, 1].
    let err = IrlConfig { pace: false, ..config.clone() }.validate().unwrap_err().to_string();
    assert!(err.contains("lane") && err.contains("pace = true"), "{err}");
    for share in [0.0, 1.5, f64::NAN] {
        let err = IrlConfig { lane_share: share, ..config.clone() }.validate().unwrap_err().to_string();
        assert!(err.contains("lane_share"), "{share}: {err}");
    }
    let err = IrlConfig { lane: false, lane_share: 0.5, ..config.clone() }.validate().unwrap_err().to_string();
    assert!(err.contains("lane_share") && err.contains("lane = true"), "{err}");
    let unlaned_offset = IrlConfig { lane: false, lane_sensing: LaneSensing::Offset, ..config.clone() };
    let err = unlaned_offset.validate().unwrap_err().to_string();
    assert!(err.contains("lane_sensing") && err.contains("lane = true"), "{err}");
    let half = IrlModel::fit(&demos, 0, &IrlConfig { lane_share: 0.5, ..config }).expect("fits");
    assert_eq!(half.pace.and_then(|p| p.lane).map(|l| l.share), Some(0.5));
}

/// With a pace dimension the walker's pace is the state's last value: the
/// demonstrations carry their walk's, a simulated walker the one drawn, the
/// learned Q-function tiles one more dimension than the baseline's and
/// loads back with the policy's paces; the reward's prototypes see it only
/// where speeds are sensed plainly (`dimension`, `reward_dimension`), and
/// with `reward_dimension` only they do.
#[test]
fn a_pace_dimension_is_sensed_by_every_walker_and_tiled_by_the_learned_q() {
    let scenario = common::open_room();
    let (config, demos) = paced_walkers(&scenario, PaceSensing::SpeedAndDimension);
    let model = IrlModel::fit(&demos, 0, &config).expect("fits");
    let pace = model.pace.clone().expect("the walkers keep paces");
    assert!(pace.in_state() && !pace.in_reward());
    let plain_len = scenario.state_len();
    assert!(model.features.prototypes.centres.iter().all(|c| c.len() == plain_len));
    // Each demonstration ends its states with its own pace.
    let mean = (0..6).map(paced_speed).sum::<f64>() / 6.0;
    let sensed = demos.sensed_by(Some(&pace));
    for (k, demo) in sensed.demos.iter().enumerate() {
        for s in &demo.states {
            assert_eq!(s.len(), plain_len + 1);
            assert!((f64::from(s.as_slice()[plain_len]) - paced_speed(k)).abs() < 1e-5, "{s:?}");
            assert!((f64::from(s.speed()) - mean).abs() < 1e-5, "{s:?}");
        }
    }
    // The same prototypes and f_demo as with the pace sensed in the speed alone.
    let speed_only =
        IrlModel::fit(&demos, 0, &IrlConfig { pace_sensing: PaceSensing::Speed, ..config.clone() }).expect("fits");
    assert_eq!(speed_only.features, model.features);
    assert_eq!(speed_only.f_demo, model.f_demo);
    // Sensing plainly, the reward's prototypes see the pace too.
    let in_reward =
        IrlModel::fit(&demos, 0, &IrlConfig { pace_sensing: PaceSensing::Dimension, ..config.clone() }).expect("fits");
    let reward_pace = in_reward.pace.clone().unwrap();
    assert!(reward_pace.in_reward());
    assert!(in_reward.features.prototypes.centres.iter().all(|c| c.len() == plain_len + 1));
    for (k, demo) in demos.sensed_by(Some(&reward_pace)).demos.iter().enumerate() {
        assert!(demo.states.iter().all(|s| (f64::from(s.speed()) - paced_speed(k)).abs() < 1e-5));
    }
    assert_eq!(scenario.q_spec().for_pace(Some(&reward_pace)).coder.dims(), plain_len + 1);
    let reward_only = reward_pace.clone().sensed_as(PaceSensing::RewardDimension);
    assert!(reward_only.in_state() && reward_only.in_reward() && !reward_only.in_q());
    assert_eq!(scenario.q_spec().for_pace(Some(&reward_only)), scenario.q_spec());
    assert_eq!(reward_only.speed_scale(0.9), 1.0);

    // A simulated walker entering at 1.2 m/s senses the pace 1.2 last.
    let start = AgentState { position: [1.0, 1.0], speed: 1.2, heading: 0.0 };
    let world = scenario.world().starting_from(&[start]).with_pace(Some(&pace));
    let mut env = Env::new(&world);
    let state = env.reset(7);
    assert_eq!(state.len(), plain_len + 1);
    assert!((f64::from(state.as_slice()[plain_len]) - 1.2).abs() < 1e-6, "{state:?}");
    let step = env.step(Action::from_index(40).unwrap());
    assert!((f64::from(step.state.as_slice()[plain_len]) - 1.2).abs() < 1e-6);
    assert_eq!(env.reset_to(start).len(), plain_len);

    // The learned Q-function has one more dimension, at the speed's width.
    let spec = scenario.q_spec().for_pace(Some(&pace));
    let widths = spec.coder.widths();
    assert_eq!(widths.len(), plain_len + 1);
    assert_eq!(widths[plain_len], widths[0]);
    assert_eq!(scenario.q_spec().for_pace(Some(&pace.clone().sensed_as(PaceSensing::Speed))), scenario.q_spec());
    // Walkers of different paces in one sensed state read different values.
    let mut q = QFunction::new(&spec);
    let slow = StateVector::new(1.0, 0.0, 3.0).with_pace(0.9);
    let fast = StateVector::new(1.0, 0.0, 3.0).with_pace(1.65);
    let mut tiles = Vec::new();
    q.tiles_into(&slow, &mut tiles);
    q.table_mut().add(&tiles, 0, 1.0);
    assert!(q.action_values(&slow)[0] > q.action_values(&fast)[0] + 0.5);
    // It loads back with the policy's paces, and not as the baseline's.
    let dir = tempfile::tempdir().unwrap();
    let settings = PolicySettings { iteration: 1, temperature: 1.0, pace: Some(pace) };
    LearnedPolicy::save(dir.path(), &q, &settings).unwrap();
    let loaded = LearnedPolicy::load(dir.path(), &scenario.q_spec()).expect("loads with its paces");
    assert_eq!(loaded.q, q);
    assert!(QFunction::load_fitting(&dir.path().join(POLICY_Q_FILE), &scenario.q_spec()).is_err());
    // Sensing a pace without paces is refused.
    let err = IrlConfig { pace: false, ..config.clone() }.validate().unwrap_err().to_string();
    assert!(err.contains("pace_sensing"), "{err}");
    // A pace share must be a share, and needs paces.
    for share in [0.0, -0.5, 1.5, f64::NAN] {
        let err = IrlConfig { pace_share: share, ..config.clone() }.validate().unwrap_err().to_string();
        assert!(err.contains("pace_share"), "{share}: {err}");
    }
    let plain = IrlConfig { pace: false, pace_sensing: PaceSensing::Speed, pace_share: 0.5, ..config };
    let err = plain.validate().unwrap_err().to_string();
    assert!(err.contains("pace_share") && err.contains("pace = true"), "{err}");
}

/// A learned policy keeps its walkers' paces in `best/policy.json`, and a
/// file whose paces make no sense is refused with its name.
#[test]
fn a_learned_policy_saves_its_paces_and_refuses_broken_ones() {
    let scenario = common::open_room();
    let dir = tempfile::tempdir().unwrap();
    let q = QFunction::new(&scenario.q_spec());
    let walks = [WalkPreference { entry: 1.0, preferred: 1.1 }, WalkPreference { entry: 1.4, preferred: 1.5 }];
    let pace = PaceModel::fit(&walks).unwrap();
    let settings = PolicySettings { iteration: 3, temperature: 1.0, pace: Some(pace.clone()) };
    LearnedPolicy::save(dir.path(), &q, &settings).unwrap();
    let loaded = LearnedPolicy::load(dir.path(), &scenario.q_spec()).unwrap();
    assert_eq!(loaded.settings, settings);
    assert!(!std::fs::read_to_string(dir.path().join(POLICY_FILE)).unwrap().contains("share"));
    // Without paces the file has no such field.
    let plain = PolicySettings { pace: None, ..settings.clone() };
    LearnedPolicy::save(dir.path(), &q, &plain).unwrap();
    let text = std::fs::read_to_string(dir.path().join(POLICY_FILE)).unwrap();
    assert!(!text.contains("pace"), "{text}");
    assert_eq!(LearnedPolicy::load(dir.path(), &scenario.q_spec()).unwrap().settings.pace, None);
    // A shared pace is saved with its share (a full one without, above).
    let shared = PolicySettings { pace: Some(pace.clone().sharing(0.5)), ..settings.clone() };
    LearnedPolicy::save(dir.path(), &q, &shared).unwrap();
    assert_eq!(LearnedPolicy::load(dir.path(), &scenario.q_spec()).unwrap().settings, shared);
    // Lanes are saved with the paces, and a broken one is refused too.
    let lanes = [WalkPreference { entry: 0.2, preferred: 0.3 }, WalkPreference { entry: 0.5, preferred: 0.6 }];
    let lane = LaneModel::fit(&lanes).unwrap().sharing(0.5);
    let laned = PolicySettings { pace: Some(pace.clone().with_lane(Some(lane.clone()))), ..settings.clone() };
    LearnedPolicy::save(dir.path(), &q, &laned).unwrap();
    assert!(std::fs::read_to_string(dir.path().join(POLICY_FILE)).unwrap().contains("lane"));
    assert_eq!(LearnedPolicy::load(dir.path(), &scenario.q_spec()).unwrap().settings, laned);
    let broken_lane = LaneModel { line: PreferenceLine { range: [-0.1, 0.6], ..lane.line.clone() }, ..lane };
    let broken = PolicySettings { pace: Some(pace.clone().with_lane(Some(broken_lane))), ..settings.clone() };
    LearnedPolicy::save(dir.path(), &q, &broken).unwrap();
    let err = LearnedPolicy::load(dir.path(), &scenario.q_spec()).unwrap_err().to_string();
    assert!(err.contains(POLICY_FILE) && err.contains("pace"), "{err}");
    let broken = PolicySettings {
        pace: Some(PaceModel { line: PreferenceLine { reference: -1.0, ..pace.line }, ..pace }),
        ..settings
    };
    LearnedPolicy::save(dir.path(), &q, &broken).unwrap();
    let err = LearnedPolicy::load(dir.path(), &scenario.q_spec()).unwrap_err().to_string();
    assert!(err.contains(POLICY_FILE) && err.contains("pace"), "{err}");
}

/// f_pi does not depend on how rayon spreads the rollouts over threads:
/// with 1, 2 and 3 threads (each thread reusing one world for the rollouts
/// it happens to get), in the open room and in the HERMES corridor, where
/// an untrained soft policy walks into the walls often.
#[test]
fn policy_estimate_does_not_depend_on_the_thread_count() {
    let hermes = Scenario::load(&std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/hermes-bo.toml"));
    for scenario in [common::open_room(), hermes.unwrap()] {
        let demos = straight_demos(&scenario, 3);
        let states: Vec<StateVector> = demos.all_states().copied().collect();
        let prototypes = Prototypes::fit(&states, &PrototypeConfig { count: 4, ..Default::default() }).unwrap();
        let features = RewardFeatures::new(prototypes, None, true);
        let q = QFunction::new(&scenario.q_spec());
        let world = EpisodeWorld::new(&scenario, EpisodeStart::Demonstrated, &demos);
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| estimate_policy(&world, &q, 1.0, &features, 0.9, 48, 5))
        };
        let one = run(1);
        assert_eq!(one, run(2), "{}: 1 vs 2 threads", scenario.name);
        assert_eq!(one, run(3), "{}: 1 vs 3 threads", scenario.name);
        assert_eq!(one.expectations.samples, 48);
        assert!(one.expectations.std_error.iter().all(|s| s.is_finite()));
    }
}

#[test]
fn irl_runs_reproducibly_and_resumes_bit_identically() {
    runs_reproducibly_and_resumes_bit_identically(small_config());
}

/// The same with exploring starts: the forward learner's starts are drawn
/// by each episode's seed, so a resumed run draws the same ones.
#[test]
fn irl_with_exploring_starts_runs_reproducibly_and_resumes_bit_identically() {
    let config = IrlConfig { exploring_starts: 0.3, ..small_config() };
    let scenario = common::open_room();
    let demos = straight_demos(&scenario, 4);
    let (explored, plain) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let run = |config: IrlConfig, dir: &std::path::Path| {
        run_irl(&scenario, &demos, &config.check().unwrap(), dir, false, &mut |_, _, _| {}).unwrap()
    };
    let (with, without) = (run(config.clone(), explored.path()), run(small_config(), plain.path()));
    let q = |dir: &std::path::Path| std::fs::read(dir.join("best/q.bin")).unwrap();
    assert!(with.best != without.best || q(explored.path()) != q(plain.path()), "exploring starts change the learner");
    runs_reproducibly_and_resumes_bit_identically(config);
}

/// The same with balanced starts: the forward learner draws each
/// demonstrated start by one over the starts near it, which changes the
/// learner only where the starts are unevenly crowded.
#[test]
fn irl_with_balanced_starts_runs_reproducibly_and_resumes_bit_identically() {
    let scenario = common::open_room();
    // Starts 6.4 cm apart along a line.
    let demos = straight_demos(&scenario, 4);
    let run = |radius: f64| {
        let dir = tempfile::tempdir().unwrap();
        let config = IrlConfig { start_balance_radius: radius, ..small_config() };
        let summary =
            run_irl(&scenario, &demos, &config.check().unwrap(), dir.path(), false, &mut |_, _, _| {}).unwrap();
        (summary.best, std::fs::read(dir.path().join("best/q.bin")).unwrap())
    };
    let plain = run(0.0);
    // Within a metre every start has all the others near it: equal weights,
    // the plain run bit for bit.
    assert_eq!(run(1.0), plain, "evenly crowded starts train as before");
    // Within 10 cm the fitted starts at the ends of the line have one
    // neighbour fewer than those between them.
    assert_ne!(run(0.1), plain, "uneven starts change the learner");
    runs_reproducibly_and_resumes_bit_identically(IrlConfig { start_balance_radius: 0.1, ..small_config() });
}

/// The same with revisiting where rollouts got stuck: the stuck states are
/// part of the checkpoint, so a resumed run starts the same episodes from
/// them.
#[test]
fn irl_revisiting_stuck_rollouts_runs_reproducibly_and_resumes_bit_identically() {
    let config = IrlConfig { revisit_stuck: 0.3, ..small_config() };
    let scenario = common::open_room();
    let demos = straight_demos(&scenario, 4);
    let (revisited, plain) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let mut checkpointed_stuck = 0;
    let params = config.clone().check().unwrap();
    run_irl(&scenario, &demos, &params, revisited.path(), false, &mut |done, _, _| {
        if done == 2 {
            let text = std::fs::read_to_string(revisited.path().join("checkpoint.json")).unwrap();
            let checkpoint: serde_json::Value = serde_json::from_str(&text).unwrap();
            checkpointed_stuck = checkpoint["state"]["stuck"].as_array().map_or(0, Vec::len);
        }
    })
    .unwrap();
    // This small a learner leaves some rollouts short of the goal.
    assert!(checkpointed_stuck > 0, "the checkpoint after iteration 1 holds where rollouts got stuck");
    run_irl(&scenario, &demos, &small_config().check().unwrap(), plain.path(), false, &mut |_, _, _| {}).unwrap();
    let q = |dir: &std::path::Path| std::fs::read(dir.join("best/q.bin")).unwrap();
    let jsonl = |dir: &std::path::Path| std::fs::read_to_string(dir.join("iterations.jsonl")).unwrap();
    let first_line =
        |dir: &std::path::Path| jsonl(dir).lines().next().unwrap().split("wall_time_s").next().unwrap().to_string();
    assert_eq!(first_line(revisited.path()), first_line(plain.path()), "iteration 0 has nothing to revisit yet");
    assert!(
        q(revisited.path()) != q(plain.path()) || jsonl(revisited.path()) != jsonl(plain.path()),
        "revisiting changes the learner"
    );
    runs_reproducibly_and_resumes_bit_identically(config);
}

/// With ties going to the path shape, every iteration whose rollouts
/// arrive records their shape distance to the held-out walks, the run
/// keeps the iteration the rule picks from those records, and it resumes
/// bit-identically.
#[test]
fn irl_with_the_path_shape_tie_break_picks_by_the_held_out_shape_and_resumes_bit_identically() {
    let config = IrlConfig { walk_score_tie_break: TieBreak::PathShape, ..small_config() };
    let scenario = common::open_room();
    let demos = straight_demos(&scenario, 4);
    let (fitted, held_out) = demos.split(config.holdout, config.seed);
    assert!(!fitted.demos.is_empty() && !held_out.demos.is_empty());
    // A held-out walk is at shape distance 0 from itself, and a fitted
    // straight walk at almost 0.
    let shape = held_out.shape_reference(50).unwrap();
    assert_eq!(shape.len(), held_out.demos.len());
    assert!(shape.nearest(&held_out.demos[0].path).unwrap() < 1e-12);
    assert!(shape.nearest(&fitted.demos[0].path).unwrap() < 1e-6);
    let (_dir, summary, records) = run_recorded(&scenario, &demos, &config);
    for r in &records {
        let shape = r.holdout_procrustes;
        assert_eq!(shape.is_some(), r.success_rate > 0.0, "iteration {}: {shape:?}", r.iteration);
        assert!(shape.is_none_or(|d| (0.0..=1.0).contains(&d)), "iteration {}: {shape:?}", r.iteration);
    }
    assert!(records.iter().any(|r| r.holdout_procrustes.is_some()), "some iteration arrives");
    assert_picked_by_its_rule(&config, &held_out, summary, &records);
    runs_reproducibly_and_resumes_bit_identically(config);
}

/// With a window the pick compares walk scores averaged over the
/// iterations before: the run keeps what the rule picks from its records,
/// and a resumed run, whose earlier records come from iterations.jsonl,
/// picks as an uninterrupted one.
#[test]
fn irl_with_a_walk_score_window_picks_by_its_rule_and_resumes_bit_identically() {
    let config = IrlConfig { walk_score_window: 2, ..small_config() };
    let scenario = common::open_room();
    let mut demos = straight_demos(&scenario, 4);
    // Walk scores need the demonstrated lengths.
    for d in &mut demos.demos {
        d.path_length = Some(d.path.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).sum());
    }
    let (_, held_out) = demos.split(config.holdout, config.seed);
    let (_dir, summary, records) = run_recorded(&scenario, &demos, &config);
    let walks: Vec<_> = records.iter().map(|r| (r.holdout_walk_score, r.success_rate)).collect();
    assert!(walks.iter().filter(|w| w.0.is_some()).count() >= 2, "walk scores to average: {walks:?}");
    assert_picked_by_its_rule(&config, &held_out, summary, &records);
    runs_reproducibly_and_resumes_bit_identically_on(config, &scenario, &demos);
}

/// With `irl.walk_score_held_out_starts` the training is the same, and what
/// is rated against the held-out walks comes from other rollouts (from the
/// held-out walks' starts): the held-out shape differs in some iteration,
/// and the run keeps the iteration the rule picks from its records.
#[test]
fn irl_rated_from_the_held_out_starts_trains_alike_and_rates_other_rollouts() {
    let plain_config = small_config();
    let config = IrlConfig { walk_score_held_out_starts: true, ..small_config() };
    let scenario = common::open_room();
    let demos = straight_demos(&scenario, 4);
    let (_, held_out) = demos.split(config.holdout, config.seed);
    let (_, _, plain) = run_recorded(&scenario, &demos, &plain_config);
    let (_, summary, rated) = run_recorded(&scenario, &demos, &config);
    assert_eq!(plain.len(), rated.len());
    for (p, r) in plain.iter().zip(&rated) {
        assert_eq!((p.theta.clone(), p.f_pi.clone()), (r.theta.clone(), r.f_pi.clone()), "the same training");
        assert_eq!((p.success_rate, p.mean_path_length), (r.success_rate, r.mean_path_length), "f_pi's rollouts");
    }
    assert!(
        plain.iter().zip(&rated).any(|(p, r)| p.holdout_procrustes != r.holdout_procrustes),
        "other rollouts are rated: {:?} against {:?}",
        plain.iter().map(|r| r.holdout_procrustes).collect::<Vec<_>>(),
        rated.iter().map(|r| r.holdout_procrustes).collect::<Vec<_>>()
    );
    assert_picked_by_its_rule(&config, &held_out, summary, &rated);
    runs_reproducibly_and_resumes_bit_identically(config);
}

/// Every iteration whose rollouts arrive records their speed KS against
/// the held-out walks; with speeds in the walk score the training is the
/// same and each walk score is the plain one times `1 - KS`, and the run
/// keeps the iteration the rule picks from those records.
#[test]
fn irl_with_speeds_in_the_walk_score_scales_it_by_the_held_out_speed_agreement() {
    let plain_config = small_config();
    let config = IrlConfig { walk_score_speed: true, ..small_config() };
    let scenario = common::open_room();
    let demos = straight_demos(&scenario, 4);
    let (_, held_out) = demos.split(config.holdout, config.seed);
    // A held-out walk's speeds are at KS 0 from their own pool.
    let speeds = held_out.speed_reference(scenario.simulation.dt, 1.0).unwrap();
    let own: Vec<&[[f64; 2]]> = held_out.demos.iter().map(|d| d.path.as_slice()).collect();
    assert_eq!(speeds.ks(own), Some(0.0));
    let run = |config: &IrlConfig| {
        let (dir, summary, records) = run_recorded(&scenario, &demos, config);
        let csv = std::fs::read_to_string(dir.path().join("iterations.csv")).unwrap();
        assert!(csv.lines().next().unwrap().ends_with(",holdout_procrustes,holdout_speed_ks"), "{csv}");
        (summary, records)
    };
    let (_, plain) = run(&plain_config);
    let (summary, scaled) = run(&config);
    assert_eq!(plain.len(), scaled.len());
    for (p, s) in plain.iter().zip(&scaled) {
        assert_eq!((p.theta.clone(), p.f_pi.clone()), (s.theta.clone(), s.f_pi.clone()), "the same training");
        assert_eq!(p.holdout_speed_ks, s.holdout_speed_ks);
        let ks = s.holdout_speed_ks;
        assert_eq!(ks.is_some(), s.success_rate > 0.0, "iteration {}: {ks:?}", s.iteration);
        assert!(ks.is_none_or(|d| (0.0..=1.0).contains(&d)), "iteration {}: {ks:?}", s.iteration);
        let expected = p.holdout_walk_score.map(|w| w * speed_agreement(ks));
        assert_eq!(s.holdout_walk_score, expected, "iteration {}", s.iteration);
    }
    assert!(scaled.iter().any(|r| r.holdout_speed_ks.is_some_and(|ks| ks > 0.0)), "speeds differ somewhere");
    assert_picked_by_its_rule(&config, &held_out, summary, &scaled);
}

/// The run kept the iteration the documented rule picks from its
/// `records`, the rule of `config` for its `held_out` walks, and recorded
/// that rule's tolerance where walk scores pick.
fn assert_picked_by_its_rule(
    config: &IrlConfig,
    held_out: &Demonstrations,
    summary: IrlSummary,
    records: &[IterationRecord],
) {
    assert_eq!(summary.pick_tolerance.is_some(), records.iter().any(|r| r.holdout_walk_score.is_some()));
    let rule = PickRule::of(config, held_out.mean_path_length_relative_error());
    assert_eq!(summary.pick_rule(), rule);
    assert_eq!(BestIteration::select(records, rule), Some(summary.best));
}

/// Runs IRL into a fresh directory and reads back its iteration records.
fn run_recorded(
    scenario: &Scenario,
    demos: &Demonstrations,
    config: &IrlConfig,
) -> (tempfile::TempDir, IrlSummary, Vec<IterationRecord>) {
    let dir = tempfile::tempdir().unwrap();
    let summary =
        run_irl(scenario, demos, &config.clone().check().unwrap(), dir.path(), false, &mut |_, _, _| {}).unwrap();
    let records = std::fs::read_to_string(dir.path().join("iterations.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (dir, summary, records)
}

fn runs_reproducibly_and_resumes_bit_identically(config: IrlConfig) {
    let scenario = common::open_room();
    runs_reproducibly_and_resumes_bit_identically_on(config, &scenario, &straight_demos(&scenario, 4));
}

/// [`runs_reproducibly_and_resumes_bit_identically`] on `demos` in `scenario`.
fn runs_reproducibly_and_resumes_bit_identically_on(config: IrlConfig, scenario: &Scenario, demos: &Demonstrations) {
    let params = config.check().unwrap();

    let straight = tempfile::tempdir().unwrap();
    let full = run_irl(scenario, demos, &params, straight.path(), false, &mut |_, _, _| {}).unwrap();
    assert_eq!(full.iterations, 3);

    let broken = tempfile::tempdir().unwrap();
    let dir = broken.path().to_path_buf();
    let killed = std::panic::catch_unwind(|| {
        let _ = run_irl(scenario, demos, &params, &dir, false, &mut |done, _, _| {
            if done == 2 {
                panic!("simulated kill after iteration 2");
            }
        });
    });
    assert!(killed.is_err());
    common::wait_until_unlocked(broken.path());
    assert!(broken.path().join("checkpoint.json").exists());
    let resumed = run_irl(scenario, demos, &params, broken.path(), true, &mut |_, _, _| {}).unwrap();
    assert_eq!(resumed.resumed_from, 1, "the kill came before iteration 2's checkpoint");

    // Everything but wall-clock times is identical.
    let records = |dir: &std::path::Path| -> Vec<serde_json::Value> {
        std::fs::read_to_string(dir.join("iterations.jsonl"))
            .unwrap()
            .lines()
            .map(|l| {
                let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
                v.as_object_mut().unwrap().remove("wall_time_s");
                v
            })
            .collect()
    };
    assert_eq!(records(straight.path()), records(broken.path()));
    for file in ["model.json", "best/q.bin", "best/reward.json"] {
        assert!(
            std::fs::read(straight.path().join(file)).unwrap() == std::fs::read(broken.path().join(file)).unwrap(),
            "{file} differs after resume"
        );
    }
    assert_eq!(full.best, resumed.best);
    assert!(!broken.path().join("checkpoint.json").exists());
}

#[test]
fn invalid_irl_settings_are_refused() {
    let scenario = common::open_room();
    let dir = tempfile::tempdir().unwrap();
    // Unchecked settings cannot reach a run: checking refuses them.
    let bad_lr = IrlConfig { learning_rate: 0.0, ..small_config() };
    let err = bad_lr.check().unwrap_err();
    assert!(err.to_string().contains("learning rate must be positive"), "{err}");
    let bad_sigma = IrlConfig { sigma: Some(-1.0), ..small_config() };
    let err = bad_sigma.check().unwrap_err();
    assert!(err.to_string().contains("sigma must be positive"), "{err}");
    for share in [-0.1, 1.5, f64::NAN] {
        let err = IrlConfig { revisit_stuck: share, ..small_config() }.check().unwrap_err();
        assert!(err.to_string().contains("revisit_stuck must be a share in [0, 1]"), "{err}");
    }
    let err = IrlConfig { speed_bands: 1, ..small_config() }.check().unwrap_err();
    assert!(err.to_string().contains("speed_bands must be 0 (none) or at least 2"), "{err}");
    let params = small_config().check().unwrap();
    let err =
        run_irl(&scenario, &Demonstrations::default(), &params, dir.path(), false, &mut |_, _, _| {}).unwrap_err();
    assert!(err.to_string().contains("no demonstrations"), "{err}");
}

/// Runs `config` and returns the iteration, quantity and message of the
/// `Diverged` error it must end with.
fn divergence(config: &IrlConfig) -> (u32, &'static str, String) {
    let scenario = common::open_room();
    let demos = straight_demos(&scenario, 4);
    let dir = tempfile::tempdir().unwrap();
    match run_irl(&scenario, &demos, &config.clone().check().unwrap(), dir.path(), false, &mut |_, _, _| {}) {
        Err(err @ IrlRunError::Diverged { iteration, quantity, .. }) => (iteration, quantity, err.to_string()),
        other => panic!("expected a divergence, got {other:?}"),
    }
}

/// Divergence stops the run with the iteration, the quantity and a hint:
/// lr = f64::MAX makes `lr * gradient` overflow f64 in the first step; with
/// lr = 1e200 theta stays finite, but rewards of order 1e200 overflow the
/// f32 Q table in the next iteration's training.
#[test]
fn diverging_reward_weights_and_q_functions_stop_with_iteration_quantity_and_hint() {
    for (learning_rate, iteration, quantity) in
        [(f64::MAX, 0, "the reward weights theta"), (1e200, 1, "the Q-function")]
    {
        let config = IrlConfig { learning_rate, learning_rate_decay: 0.0, ..small_config() };
        let (found_iteration, found_quantity, message) = divergence(&config);
        assert_eq!((found_iteration, found_quantity), (iteration, quantity), "lr {learning_rate}");
        let head = format!("iteration {iteration}: {quantity} diverged (NaN or infinite)");
        assert!(message.starts_with(&head), "{message}");
        assert!(message.contains("smaller learning rate (--lr)") && message.contains("larger sigma"), "{message}");
    }
}

/// A run directory whose IRL run was killed (a panic in its progress
/// callback) after iteration 2, leaving that iteration's checkpoint.
fn killed_after_two_iterations(
    scenario: &Scenario,
    demos: &Demonstrations,
    params: &pedirl::irl::IrlParams,
) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().to_path_buf();
    let killed = std::panic::catch_unwind(|| {
        let _ = run_irl(scenario, demos, params, &path, false, &mut |done, _, _| {
            assert!(done < 2, "simulated kill after iteration 2");
        });
    });
    assert!(killed.is_err());
    common::wait_until_unlocked(dir.path());
    dir
}

/// A checkpoint whose parts do not fit together (here: one reward weight
/// missing, as a hand edit or damage would leave it) is refused on resume
/// with the file and the reason, instead of being run.
#[test]
fn an_inconsistent_checkpoint_state_is_refused() {
    let scenario = common::open_room();
    let demos = straight_demos(&scenario, 4);
    let params = small_config().check().unwrap();
    let dir = killed_after_two_iterations(&scenario, &demos, &params);
    let state_path = dir.path().join("checkpoint.json");
    let mut state: serde_json::Value = serde_json::from_slice(&std::fs::read(&state_path).unwrap()).unwrap();
    state["state"]["theta"].as_array_mut().unwrap().pop();
    std::fs::write(&state_path, serde_json::to_vec(&state).unwrap()).unwrap();
    let err = run_irl(&scenario, &demos, &params, dir.path(), true, &mut |_, _, _| {}).unwrap_err();
    let message = err.to_string();
    assert!(message.contains("checkpoint.json") && message.contains("one value per feature"), "{message}");
}

/// Resuming with other demonstrations than the run started from (another
/// `--demos` file, one demonstration fewer, or a changed one) is refused,
/// naming the checkpoint; the same demonstrations resume.
#[test]
fn resuming_with_other_demonstrations_is_refused() {
    let scenario = common::open_room();
    let demos = straight_demos(&scenario, 4);
    let params = small_config().check().unwrap();
    let dir = killed_after_two_iterations(&scenario, &demos, &params);
    let fewer = demos.subset(&[0, 1, 2]);
    let mut changed = demos.clone();
    changed.demos[1].actions[0] = Action::KEEP;
    changed.demos[1].actions[1] = Action::from_index(0).unwrap();
    let other = straight_demos(&scenario, 5);
    for (what, other) in [("fewer", &fewer), ("changed", &changed), ("other", &other)] {
        // Each refused resume closes its lock in this process: the same
        // window as after the kill (see `wait_until_unlocked`).
        common::wait_until_unlocked(dir.path());
        let err = run_irl(&scenario, other, &params, dir.path(), true, &mut |_, _, _| {}).unwrap_err().to_string();
        assert!(err.contains("checkpoint.json") && err.contains("demonstrations differ"), "{what}: {err}");
    }
    common::wait_until_unlocked(dir.path());
    run_irl(&scenario, &demos, &params, dir.path(), true, &mut |_, _, _| {}).unwrap();
}

/// The held-out split is drawn from the seed, keeps every demonstration in
/// exactly one part, and holds out the asked share (at least one, never
/// all).
#[test]
fn demonstrations_split_into_fitted_and_held_out_parts_by_seed() {
    let scenario = common::open_room();
    let demos = straight_demos(&scenario, 10);
    let (fitted, held_out) = demos.split(HoldOut::Share(0.2), 7);
    assert_eq!((fitted.len(), held_out.len()), (8, 2));
    let mut all: Vec<_> = fitted.demos.iter().chain(&held_out.demos).cloned().collect();
    let mut original = demos.demos.clone();
    let key = |d: &Demonstration| format!("{:?}", d.states);
    all.sort_by_key(key);
    original.sort_by_key(key);
    assert_eq!(all, original, "every demonstration in exactly one part");
    assert_eq!(demos.split(HoldOut::Share(0.2), 7), (fitted.clone(), held_out.clone()), "same seed, same split");
    assert_ne!(demos.split(HoldOut::Share(0.2), 8).1, held_out, "another seed draws another split");
    assert_eq!(demos.split(HoldOut::Share(0.0), 7).1.len(), 0);
    assert_eq!(demos.split(HoldOut::Share(0.01), 7).1.len(), 1, "a positive share holds out at least one");
}

/// The k folds partition the demonstrations: each is held out by exactly
/// one fold, fold sizes differ by at most one, each fold's fitted part is
/// the rest, and the partition is drawn from the seed.
#[test]
fn cross_validation_folds_partition_the_demonstrations() {
    let scenario = common::open_room();
    let demos = straight_demos(&scenario, 11);
    let key = |d: &Demonstration| format!("{:?}", d.states);
    let k = 4;
    let mut held_by_fold = Vec::new();
    for fold in 0..k {
        let (fitted, held_out) = demos.split(HoldOut::Fold { fold, folds: k }, 3);
        assert_eq!(fitted.len() + held_out.len(), 11);
        assert!((2..=3).contains(&held_out.len()), "fold {fold}: {} held out", held_out.len());
        let held: Vec<String> = held_out.demos.iter().map(key).collect();
        assert!(fitted.demos.iter().all(|d| !held.contains(&key(d))), "fold {fold}: a demonstration in both parts");
        held_by_fold.extend(held);
    }
    let mut all: Vec<String> = demos.demos.iter().map(key).collect();
    all.sort();
    held_by_fold.sort();
    assert_eq!(held_by_fold, all, "every demonstration held out by exactly one fold");
    let fold = HoldOut::Fold { fold: 1, folds: k };
    assert_eq!(demos.split(fold, 3), demos.split(fold, 3), "same seed, same partition");
    assert_ne!(demos.split(fold, 4).1, demos.split(fold, 3).1, "another seed, another partition");
}

/// Hold-outs that cannot be used are refused naming the key.
#[test]
fn unusable_hold_outs_are_refused() {
    for (holdout, key) in [
        (HoldOut::Share(0.95), "holdout must be a share"),
        (HoldOut::Fold { fold: 0, folds: 1 }, "holdout.folds must be at least 2"),
        (HoldOut::Fold { fold: 5, folds: 5 }, "holdout.fold counts from 0"),
    ] {
        let config = IrlConfig { holdout, ..IrlConfig::fast() };
        let err = config.check().unwrap_err().to_string();
        assert!(err.contains(key), "{holdout:?}: {err}");
    }
}

/// The log-likelihood per step is exact on known policies: a constant
/// Q-function is uniform choice (-ln 81), and the soft policy of a
/// Q-function that prefers the demonstrated action by `d` scores
/// `d - ln(e^d + 80)`; the baseline's search over temperatures finds the
/// sharpest it offers.
#[test]
fn log_likelihood_of_demonstrated_actions_is_exact_on_known_policies() {
    use pedirl::actions::Action;
    use pedirl::irl::{best_log_likelihood, log_likelihood, uniform_per_step};

    let scenario = common::open_room();
    let mut demos = straight_demos(&scenario, 2);
    let keep = Action::from_parts(4, 4).unwrap();
    for demo in &mut demos.demos {
        demo.actions = vec![keep; demo.states.len()];
    }
    let flat = QFunction::filled(&scenario.q_spec(), 3.0);
    let uniform = log_likelihood(&flat, 1.0, &demos).unwrap();
    assert!((uniform.per_step - uniform_per_step()).abs() < 1e-6, "{uniform:?}");
    assert_eq!(uniform.steps, demos.all_states().count());

    // Raise Q(s, keep) by d = 2 everywhere the demonstrations go.
    let mut q = QFunction::new(&scenario.q_spec());
    let d = 2.0f32;
    let tilings = q.coder().tilings();
    let mut tiles = Vec::new();
    let mut touched = std::collections::HashSet::new();
    for (state, _) in demos.steps() {
        q.tiles_into(state, &mut tiles);
        for &row in &tiles {
            if touched.insert(row) {
                q.table_mut().add(&[row], keep.index(), d / tilings as f32);
            }
        }
    }
    // Rows shared between demonstrated states were raised once, so the
    // preference is at most d; where the states' tiles are all distinct it
    // is exactly d.
    let ll = log_likelihood(&q, 1.0, &demos).unwrap().per_step;
    let exact = f64::from(d) - (f64::from(d).exp() + 80.0).ln();
    assert!(ll > uniform_per_step() && ll <= exact + 1e-6, "{ll} vs {exact}");
    let best = best_log_likelihood(&q, &demos).unwrap();
    assert!(best.per_step >= ll && best.temperature < 1.0, "{best:?}");
}
