//! What the world is built from: the agent's body, time stepping, the
//! baseline reward, the start rule, the goal and the walls. A scenario file
//! carries these sections; [`WorldSpec`] gathers them for [`Env`](super::Env).

use std::sync::Arc;

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::pace::PaceModel;
use super::state::AgentState;
use crate::geometry::path_field::PathField;
use crate::geometry::{segments_distance, Disc, Point, Wall};

/// The pedestrian agent's body and limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AgentConfig {
    /// Radius of the circular body, metres.
    #[serde(default = "defaults::agent_radius")]
    pub radius: f64,
    /// Maximum walking speed, m/s (humans walk freely at about 1.34 m/s).
    #[serde(default = "defaults::max_speed")]
    pub max_speed: f64,
    /// Speed at the start of an episode, m/s.
    #[serde(default)]
    pub initial_speed: f64,
}

impl Default for AgentConfig {
    fn default() -> Self {
        Self { radius: defaults::agent_radius(), max_speed: defaults::max_speed(), initial_speed: 0.0 }
    }
}

/// Time stepping and episode limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationConfig {
    /// Control time step, seconds: one action per step.
    pub dt: f64,
    /// Physics sub-steps per control step.
    #[serde(default = "defaults::substeps")]
    pub substeps: u32,
    /// Episode step limit.
    pub max_steps: u32,
    /// Number of nearest walls the agent senses (k).
    #[serde(default = "defaults::nearest_walls")]
    pub nearest_walls: usize,
    /// A step ends in wall contact when the body's edge is within this
    /// distance of a wall, metres.
    #[serde(default = "defaults::contact_distance")]
    pub contact_distance: f64,
    /// Which way the agent senses the goal: along the straight line to its
    /// centre (the reference study) or along the shortest walkable path.
    #[serde(default, skip_serializing_if = "GoalSensing::is_straight_line")]
    pub goal_sensing: GoalSensing,
}

/// How the goal's direction and distance are sensed (the state's goal
/// angle and goal distance, and the frame of the wall angles).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GoalSensing {
    /// The straight line to the goal centre, through walls (the reference
    /// study's features).
    #[default]
    StraightLine,
    /// The shortest path a body of the agent's radius can walk to the goal
    /// centre ([`PathField`], on a
    /// grid of [`PATH_FIELD_CELL`]): the straight line where the goal is
    /// in sight, round the walls' ends where it is not.
    WalkablePath,
}

/// Grid cell of the walkable-path field, metres: a quarter of the
/// narrowest HERMES entrance's slack and small against a body.
pub const PATH_FIELD_CELL: f64 = 0.05;

impl GoalSensing {
    /// Whether this is the default, straight-line sensing (left out of a
    /// serialised scenario so its fingerprint stays as before).
    pub fn is_straight_line(&self) -> bool {
        *self == GoalSensing::StraightLine
    }
}

/// The baseline's reward: only reaching the goal pays.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RewardConfig {
    /// Reward for the step that reaches the goal.
    #[serde(default = "defaults::goal_reward")]
    pub goal: f64,
    /// Reward added for each step that ends touching a wall (use a small
    /// negative number to penalise contacts; 0 disables it).
    #[serde(default)]
    pub wall_contact: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self { goal: defaults::goal_reward(), wall_contact: 0.0 }
    }
}

/// Where an episode starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum Region {
    /// A single point.
    Point {
        /// The point, metres.
        at: Point,
    },
    /// An axis-aligned box sampled uniformly.
    Box {
        /// Lower-left corner.
        min: Point,
        /// Upper-right corner.
        max: Point,
    },
    /// A disc sampled uniformly by area.
    Disc {
        /// Centre.
        center: Point,
        /// Radius.
        radius: f64,
    },
}

/// How the initial heading is chosen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "rule", rename_all = "snake_case", deny_unknown_fields)]
pub enum HeadingRule {
    /// Face the goal centre, plus uniform jitter in [-jitter, jitter] rad.
    TowardsGoal {
        /// Half-width of the uniform jitter, radians.
        #[serde(default)]
        jitter: f64,
    },
    /// A fixed heading, radians (0 = +x, counter-clockwise positive).
    Fixed {
        /// The heading, radians.
        angle: f64,
    },
    /// Uniform over (-pi, pi].
    Uniform,
}

/// Start region and heading rule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartConfig {
    /// Region the start position is drawn from.
    pub region: Region,
    /// Initial heading rule.
    pub heading: HeadingRule,
}

/// Where the episodes of an [`Env`](super::Env) start.
#[derive(Debug, Clone, PartialEq)]
pub enum StartDistribution {
    /// The scenario's start rule: a position drawn from its region, its
    /// heading rule and the agent's `initial_speed`.
    Rule(StartConfig),
    /// One of these agent states, drawn uniformly by the episode's seed.
    /// IRL starts from the demonstrations' first states, so that the
    /// policy's feature expectations come from the initial-state
    /// distribution the demonstrations came from (people enter a recorded
    /// corridor walking; the start rule's agent stands still).
    States(StartStates),
    /// Exploring starts: with probability `share` an
    /// [`ExploringStarts`] draw near a visited state, otherwise one of the
    /// start states as [`Self::States`] draws them. Only the forward
    /// learner's episodes start so; f_pi and the comparison keep
    /// [`Self::States`].
    Exploring(ExploringStarts),
    /// Revisiting: with probability `share` one of `stuck` (where rollouts
    /// of the policy stood when their episodes ran out), otherwise a draw
    /// from `others`. Only the forward learner's episodes start so.
    Revisiting {
        /// Where rollouts got stuck.
        stuck: StartStates,
        /// Share of the episodes that start at one of them, in (0, 1].
        share: f64,
        /// The distribution of the other episodes.
        others: Box<StartDistribution>,
    },
}

/// Starts spread around the states demonstrations visit, so that a forward
/// learner also learns its values where its policy may drift and no
/// demonstration goes.
#[derive(Debug, Clone, PartialEq)]
pub struct ExploringStarts {
    /// The starts of the other episodes (the demonstrations' first states).
    pub starts: StartStates,
    /// The states the demonstrations visit: an exploring start is one of
    /// them, moved.
    pub visited: StartStates,
    /// Share of the episodes that start exploring, in (0, 1].
    pub share: f64,
    /// An exploring start lies uniformly (by area) within this distance of
    /// the visited state it is drawn around, metres.
    pub radius: f64,
}

/// Candidate positions an exploring start tries before it keeps the
/// visited state's own position.
pub const EXPLORING_TRIES: usize = 16;

impl ExploringStarts {
    /// The start drawn by `rng` in a world with `walls`, `goal` and an agent
    /// of radius `agent_radius`: with probability `share` a visited state
    /// moved by up to `radius` in a uniform direction, facing a uniform
    /// heading, at the visited state's speed (the first of
    /// [`EXPLORING_TRIES`] candidates whose body is clear of every wall,
    /// outside the goal, and reachable from the visited state in a straight
    /// line through no wall; the visited position if none is); otherwise
    /// one of `starts`.
    pub fn draw(&self, rng: &mut impl Rng, walls: &[Wall], goal: &Disc, agent_radius: f64) -> AgentState {
        if rng.random::<f64>() >= self.share {
            return self.starts.pick(rng.random::<f64>());
        }
        let from = self.visited.pick(rng.random::<f64>());
        let heading = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let position = (0..EXPLORING_TRIES)
            .map(|_| {
                let r = self.radius * rng.random::<f64>().sqrt();
                let phi = rng.random_range(0.0..std::f64::consts::TAU);
                [from.position[0] + r * phi.cos(), from.position[1] + r * phi.sin()]
            })
            .find(|&p| {
                !goal.contains(p)
                    && walls.iter().all(|w| {
                        w.surface_distance(p) >= agent_radius
                            && segments_distance(w.a, w.b, from.position, p) > w.thickness / 2.0
                    })
            })
            .unwrap_or(from.position);
        AgentState { position, speed: from.speed, heading: crate::actions::wrap_angle(heading) }
    }
}

/// A non-empty list of start states, drawn uniformly or, balanced, each
/// with its own weight.
#[derive(Debug, Clone, PartialEq)]
pub struct StartStates {
    states: Arc<[AgentState]>,
    /// Running sums of the weights, the last 1 (`None`: uniform).
    cumulative: Option<Arc<[f64]>>,
}

impl StartStates {
    /// The list, or `None` when it is empty.
    pub fn new(states: &[AgentState]) -> Option<Self> {
        (!states.is_empty()).then(|| Self { states: states.into(), cumulative: None })
    }

    /// The state drawn by `draw`, a uniform number in `[0, 1)`.
    pub fn pick(&self, draw: f64) -> AgentState {
        let last = self.states.len() - 1;
        match &self.cumulative {
            None => self.states[((draw * self.states.len() as f64) as usize).min(last)],
            Some(cumulative) => self.states[cumulative.partition_point(|&c| c <= draw).min(last)],
        }
    }

    /// These states, each drawn in proportion to one over the number of
    /// them (itself included) within `radius` metres: starts where few
    /// walks began are drawn as often as a whole crowd's. Unchanged (drawn
    /// uniformly, as before) for a radius that is not positive or when
    /// every weight is the same.
    pub fn balanced(&self, radius: f64) -> Self {
        if radius.is_nan() || radius <= 0.0 {
            return self.clone();
        }
        let weights: Vec<f64> = self
            .states
            .iter()
            .map(|a| {
                let near = self.states.iter().filter(|b| crate::geometry::bearing(a.position, b.position).1 <= radius);
                1.0 / near.count() as f64
            })
            .collect();
        // Equal weights are the uniform draw; keeping it (rather than
        // cumulative sums that round at the boundaries) makes runs whose
        // starts all lie within the radius those without balancing, by
        // construction.
        if weights.iter().all(|&w| w == weights[0]) {
            return self.clone();
        }
        let total: f64 = weights.iter().sum();
        let mut sum = 0.0;
        let cumulative: Arc<[f64]> = weights
            .iter()
            .map(|w| {
                sum += w / total;
                sum
            })
            .collect();
        Self { states: self.states.clone(), cumulative: Some(cumulative) }
    }
}

/// One wall polyline: consecutive points are joined by wall segments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// At least two points, metres.
    pub points: Vec<Point>,
    /// Wall thickness, metres.
    #[serde(default = "defaults::wall_thickness")]
    pub thickness: f64,
}

/// Everything [`Env`](super::Env) needs to simulate one task.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldSpec {
    /// Agent body and limits.
    pub agent: AgentConfig,
    /// Time stepping.
    pub simulation: SimulationConfig,
    /// Baseline reward.
    pub reward: RewardConfig,
    /// Where episodes start.
    pub start: StartDistribution,
    /// Goal disc: an episode ends when the agent's centre enters it.
    pub goal: Disc,
    /// Wall segments (polylines split into their pieces).
    pub walls: Vec<Wall>,
    /// The walkable paths to the goal, with
    /// [`GoalSensing::WalkablePath`]; shared by every environment of the
    /// world.
    pub goal_paths: Option<Arc<PathField>>,
    /// Walkers' paces (`None`: every walker senses their plain speed); see
    /// [`PaceModel`].
    pub pace: Option<Arc<PaceModel>>,
}

impl WorldSpec {
    /// This world with each episode's walker drawing a pace from `pace`
    /// and sensing their speed against it; `None` keeps plain speeds.
    pub fn with_pace(mut self, pace: Option<&PaceModel>) -> Self {
        self.pace = pace.cloned().map(Arc::new);
        self
    }

    /// This world with episodes starting from one of `states` instead of
    /// its start rule; an empty list keeps the rule.
    pub fn starting_from(mut self, states: &[AgentState]) -> Self {
        if let Some(states) = StartStates::new(states) {
            self.start = StartDistribution::States(states);
        }
        self
    }

    /// This world with its start states balanced (see
    /// [`StartStates::balanced`]); unchanged without start states or a
    /// positive radius.
    pub fn balancing_starts(mut self, radius: f64) -> Self {
        if let StartDistribution::States(starts) = &self.start {
            self.start = StartDistribution::States(starts.balanced(radius));
        }
        self
    }

    /// This world with exploring starts (see [`ExploringStarts`]): a share
    /// `share` of the episodes start within `radius` metres of one of
    /// `visited`, the others as before (one of its start states). Without
    /// start states, visited states or a positive share it is unchanged.
    pub fn exploring(mut self, visited: &[AgentState], share: f64, radius: f64) -> Self {
        if let (StartDistribution::States(starts), Some(visited)) = (&self.start, StartStates::new(visited)) {
            if share > 0.0 {
                self.start =
                    StartDistribution::Exploring(ExploringStarts { starts: starts.clone(), visited, share, radius });
            }
        }
        self
    }

    /// This world with a share `share` of its episodes starting at one of
    /// `stuck` ([`StartDistribution::Revisiting`]); unchanged without such
    /// states or a positive share.
    pub fn revisiting(mut self, stuck: &[AgentState], share: f64) -> Self {
        if let Some(stuck) = StartStates::new(stuck).filter(|_| share > 0.0) {
            self.start = StartDistribution::Revisiting { stuck, share, others: Box::new(self.start) };
        }
        self
    }
}

/// Default values, named so the TOML documentation can point at them.
pub mod defaults {
    /// Agent radius, metres.
    pub fn agent_radius() -> f64 {
        0.3
    }
    /// Maximum speed, m/s.
    pub fn max_speed() -> f64 {
        1.8
    }
    /// Physics sub-steps per control step.
    pub fn substeps() -> u32 {
        1
    }
    /// Sensed walls.
    pub fn nearest_walls() -> usize {
        3
    }
    /// Wall contact distance, metres.
    pub fn contact_distance() -> f64 {
        0.01
    }
    /// Goal reward of the baseline.
    pub fn goal_reward() -> f64 {
        100.0
    }
    /// Wall thickness, metres.
    pub fn wall_thickness() -> f64 {
        0.2
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_pcg::Pcg64;

    use super::*;

    fn wall(a: Point, b: Point) -> Wall {
        Wall { a, b, thickness: 0.1 }
    }

    /// Balanced starts: three starts within a metre of each other and one
    /// alone; the lone one is drawn as often as the three together.
    #[test]
    fn balanced_starts_draw_a_lone_start_as_often_as_a_crowd() {
        let at = |x: f64| AgentState { position: [x, 0.0], speed: 1.0, heading: 0.0 };
        let starts = StartStates::new(&[at(0.0), at(0.5), at(0.9), at(5.0)]).unwrap();
        let draws = 10_000;
        let lone = |states: &StartStates| {
            (0..draws).filter(|&k| states.pick((k as f64 + 0.5) / draws as f64).position[0] == 5.0).count()
        };
        assert_eq!(lone(&starts), draws / 4, "uniform");
        assert_eq!(lone(&starts.balanced(1.0)), draws / 2, "balanced");
        // Each of the crowd's three gets a third of the other half.
        let balanced = starts.balanced(1.0);
        let first = (0..draws).filter(|&k| balanced.pick((k as f64 + 0.5) / draws as f64).position[0] == 0.0).count();
        assert!((first as f64 - draws as f64 / 6.0).abs() <= 1.0, "{first}");
        // A radius below every spacing is uniform again; none is off.
        assert_eq!(lone(&starts.balanced(0.1)), draws / 4);
        assert_eq!(starts.balanced(0.1), starts, "equal weights stay the uniform draw");
        assert_eq!(starts.balanced(0.0), starts);
        assert_eq!(balanced.pick(0.0).position[0], 0.0);
        assert_eq!(balanced.pick(0.999_999).position[0], 5.0);
    }

    /// Exploring starts: drawn by the seed, in their share of the episodes,
    /// within the radius of a visited state, clear of the walls, outside
    /// the goal and never through a wall (here a divider the visited state
    /// is left of); the other episodes start at a start state.
    #[test]
    fn exploring_starts_lie_near_a_visited_state_on_its_side_of_every_wall() {
        // A room 0..6 x 0..2 split by a divider at x = 2 (open above y = 1.6),
        // the goal in the right half.
        let walls = [
            wall([0.0, 0.0], [6.0, 0.0]),
            wall([6.0, 0.0], [6.0, 2.0]),
            wall([6.0, 2.0], [0.0, 2.0]),
            wall([0.0, 2.0], [0.0, 0.0]),
            wall([2.0, 0.0], [2.0, 1.6]),
        ];
        let goal = Disc { center: [1.0, 1.0], radius: 0.3 };
        let start = AgentState { position: [0.5, 0.5], speed: 1.3, heading: 0.0 };
        let visited = [AgentState { position: [1.5, 1.0], speed: 0.7, heading: 0.2 }];
        let exploring = ExploringStarts {
            starts: StartStates::new(&[start]).unwrap(),
            visited: StartStates::new(&visited).unwrap(),
            share: 0.3,
            radius: 1.0,
        };
        let agent_radius = 0.2;
        let (mut explored, mut moved) = (0, 0);
        for seed in 0..2_000u64 {
            let draw = |seed| exploring.draw(&mut Pcg64::seed_from_u64(seed), &walls, &goal, agent_radius);
            let agent = draw(seed);
            assert_eq!(agent, draw(seed), "the same seed draws the same start");
            if agent == start {
                continue;
            }
            explored += 1;
            assert_eq!(agent.speed, 0.7, "at the visited state's speed");
            assert!(agent.heading > -std::f64::consts::PI && agent.heading <= std::f64::consts::PI);
            let p = agent.position;
            if p == visited[0].position {
                continue;
            }
            moved += 1;
            assert!((p[0] - 1.5).hypot(p[1] - 1.0) <= 1.0, "within the radius: {p:?}");
            assert!(walls.iter().all(|w| w.surface_distance(p) >= agent_radius), "clear of the walls: {p:?}");
            assert!(!goal.contains(p), "outside the goal: {p:?}");
            assert!(p[0] < 2.0, "not through the divider: {p:?}");
        }
        assert!((500..700).contains(&explored), "about 30% of 2,000 explore: {explored}");
        assert!(moved > explored * 9 / 10, "nearly all of them move: {moved} of {explored}");
    }
}
