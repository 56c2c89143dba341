//! The simulated world: rapier2d physics, the agent's senses and a
//! gymnasium-like `reset` / `step` interface that learners and tests share.

pub mod destination;
pub mod lane;
pub mod pace;
pub mod physics;
pub mod preference;
pub mod sensing;
pub mod spec;
pub mod state;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

pub use destination::DestinationModel;
pub use lane::{LaneModel, LaneSensing};
pub use pace::{OwnDimension, PaceModel, PaceSensing, WalkerSenses};
pub use physics::{Physics, PhysicsStep};
pub use preference::{PreferenceLine, WalkPreference};
pub use sensing::{Sensor, WallReading};
pub use spec::WorldSpec;
pub use state::{feature_names, state_len, AgentState, StateVector, MAX_SENSED_WALLS};

use crate::actions::{wrap_angle, Action};
use spec::{HeadingRule, Region, StartConfig, StartDistribution};

/// Why an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// The agent's centre entered the goal disc.
    Goal,
    /// The step limit was reached.
    StepLimit,
}

/// What happened during one step besides the observation and reward.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Steps taken in this episode, including this one.
    pub step: u32,
    /// The agent after the step.
    pub agent: AgentState,
    /// Velocity after contact resolution, m/s.
    pub velocity: [f64; 2],
    /// True when the step ended with the agent touching a wall.
    pub wall_contact: bool,
}

/// The result of [`Env::step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// State features after the step.
    pub state: StateVector,
    /// The baseline reward: goal reward on arrival, plus the per-contact
    /// reward when the step ended touching a wall.
    pub reward: f64,
    /// `Some` when the episode is over.
    pub done: Option<Termination>,
    /// Details.
    pub info: StepInfo,
}

/// One episode-based environment for one agent in one scenario.
pub struct Env {
    spec: WorldSpec,
    physics: Physics,
    sensor: Sensor,
    agent: AgentState,
    steps: u32,
    // Wall clearance at the agent's current position (the sensor's own
    // value may belong to another query since).
    clearance: f64,
    glide: bool,
}

impl Env {
    /// Builds the world of a validated scenario's [`WorldSpec`].
    pub fn new(spec: &WorldSpec) -> Self {
        let substep_dt = spec.simulation.dt / f64::from(spec.simulation.substeps);
        let physics = Physics::new(&spec.walls, spec.agent.radius, substep_dt);
        let sensor = Sensor::of_world(spec);
        let agent = AgentState { position: spec.goal.center, speed: 0.0, heading: 0.0 };
        Self { spec: spec.clone(), physics, sensor, agent, steps: 0, clearance: f64::INFINITY, glide: true }
    }

    /// Turns gliding off (`false`) so that every step runs rapier's whole
    /// pipeline; on by default. Free moves are the same either way, bit for
    /// bit; later wall contacts may differ in the last bits (see
    /// [`physics::Physics::glide`]; tests/world.rs compares the two).
    pub fn set_gliding(&mut self, glide: bool) {
        self.glide = glide;
    }

    /// What this world simulates.
    pub fn spec(&self) -> &WorldSpec {
        &self.spec
    }

    /// The agent now.
    pub fn agent(&self) -> &AgentState {
        &self.agent
    }

    /// Steps taken in the current episode.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// The sensor, for queries such as wall readings.
    pub fn sensor_mut(&mut self) -> &mut Sensor {
        &mut self.sensor
    }

    /// Starts an episode: draws the start from the world's
    /// [`StartDistribution`] with an RNG seeded by `seed`.
    pub fn reset(&mut self, seed: u64) -> StateVector {
        let mut rng = Pcg64::seed_from_u64(seed);
        let agent = self.draw_start(&self.spec.start, &mut rng);
        // Drawn after the start, so worlds without paces draw as before;
        // the lane after the pace, so worlds without lanes too.
        let senses = match self.spec.pace.as_deref() {
            None => WalkerSenses::PLAIN,
            Some(model) => {
                let pace = model.draw(agent.speed, rng.random::<f64>());
                let clearance = model.lane.as_ref().map(|lane| {
                    let entry = self.sensor.wall_readings(agent.position).first().map_or(f64::INFINITY, |r| r.distance);
                    lane.draw(entry.max(0.0), rng.random::<f64>())
                });
                let mut senses = model.senses(pace, clearance);
                // Drawn last, so worlds without destinations draw as before.
                senses.destination = model.destination.as_ref().map(|d| d.draw(agent.position, rng.random::<f64>()));
                senses
            }
        };
        self.start_episode(agent, senses)
    }

    fn draw_start(&self, start: &StartDistribution, rng: &mut Pcg64) -> AgentState {
        match start {
            StartDistribution::Rule(rule) => self.draw_from_rule(rule, rng),
            StartDistribution::States(states) => states.pick(rng.random::<f64>()),
            StartDistribution::Exploring(exploring) => {
                exploring.draw(rng, &self.spec.walls, &self.spec.goal, self.spec.agent.radius)
            }
            StartDistribution::Revisiting { stuck, share, others } => {
                if rng.random::<f64>() < *share {
                    stuck.pick(rng.random::<f64>())
                } else {
                    self.draw_start(others, rng)
                }
            }
        }
    }

    /// A start position from the rule's region, its heading rule and the
    /// agent's initial speed.
    fn draw_from_rule(&self, rule: &StartConfig, rng: &mut Pcg64) -> AgentState {
        let position = sample_region(&rule.region, rng);
        let heading = match rule.heading {
            HeadingRule::TowardsGoal { jitter } => {
                let towards = self.sensor.goal_direction(position);
                let noise = if jitter > 0.0 { rng.random_range(-jitter..=jitter) } else { 0.0 };
                wrap_angle(towards + noise)
            }
            HeadingRule::Fixed { angle } => wrap_angle(angle),
            HeadingRule::Uniform => wrap_angle(rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)),
        };
        AgentState { position, speed: self.spec.agent.initial_speed, heading }
    }

    /// Starts an episode from a given agent state (tests, replays), the
    /// walker sensing their plain speed and no pace.
    pub fn reset_to(&mut self, agent: AgentState) -> StateVector {
        self.start_episode(agent, WalkerSenses::PLAIN)
    }

    /// Starts an episode from `agent`, the walker sensing their pace as
    /// `senses` says (see [`PaceModel`]).
    fn start_episode(&mut self, agent: AgentState, senses: WalkerSenses) -> StateVector {
        self.sensor.set_pace(senses);
        self.physics.reset(agent.position);
        self.agent = agent;
        self.steps = 0;
        let state = self.sensor.observe(&self.agent);
        self.clearance = self.sensor.clearance();
        state
    }

    /// Applies `action` for one control step.
    pub fn step(&mut self, action: Action) -> StepOutcome {
        let (speed, heading) = action.apply(self.agent.speed, self.agent.heading, self.spec.agent.max_speed);
        self.agent.speed = speed;
        self.agent.heading = heading;
        let sim = &self.spec.simulation;
        // Far from every wall, the ball moves freely: skip rapier's pipeline.
        let moved = if self.glide && self.physics.is_free_move(self.clearance, speed, sim.dt) {
            self.physics.glide(self.agent.desired_velocity(), sim.substeps)
        } else {
            self.physics.drive(self.agent.desired_velocity(), sim.substeps)
        };
        self.agent.position = moved.position;
        self.steps += 1;

        let state = self.sensor.observe(&self.agent);
        self.clearance = self.sensor.clearance();
        let wall_contact = self.clearance <= self.spec.simulation.contact_distance;
        let reached = self.spec.goal.contains(self.agent.position);
        let mut reward = if reached { self.spec.reward.goal } else { 0.0 };
        if wall_contact {
            reward += self.spec.reward.wall_contact;
        }
        let done = if reached {
            Some(Termination::Goal)
        } else if self.steps >= self.spec.simulation.max_steps {
            Some(Termination::StepLimit)
        } else {
            None
        };
        StepOutcome {
            state,
            reward,
            done,
            info: StepInfo { step: self.steps, agent: self.agent, velocity: moved.velocity, wall_contact },
        }
    }
}

/// Draws a point from a start region (uniform by area).
pub(crate) fn sample_region(region: &Region, rng: &mut Pcg64) -> [f64; 2] {
    match *region {
        Region::Point { at } => at,
        Region::Box { min, max } => [sample_interval(rng, min[0], max[0]), sample_interval(rng, min[1], max[1])],
        Region::Disc { center, radius } => {
            // Square root of a uniform variate makes the draw uniform by area.
            let r = radius * rng.random::<f64>().sqrt();
            let phi = rng.random_range(0.0..std::f64::consts::TAU);
            [center[0] + r * phi.cos(), center[1] + r * phi.sin()]
        }
    }
}

fn sample_interval(rng: &mut Pcg64, lo: f64, hi: f64) -> f64 {
    if hi > lo {
        rng.random_range(lo..=hi)
    } else {
        lo
    }
}
