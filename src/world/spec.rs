//! What the world is built from: the agent's body, time stepping, the
//! baseline reward, the start rule, the goal and the walls. A scenario file
//! carries these sections; [`WorldSpec`] gathers them for [`Env`](super::Env).

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::state::AgentState;
use crate::geometry::{Disc, Point, Wall};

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
}

/// A non-empty list of start states.
#[derive(Debug, Clone, PartialEq)]
pub struct StartStates(Arc<[AgentState]>);

impl StartStates {
    /// The list, or `None` when it is empty.
    pub fn new(states: &[AgentState]) -> Option<Self> {
        (!states.is_empty()).then(|| Self(states.into()))
    }

    /// The state drawn by `draw`, a uniform number in `[0, 1)`.
    pub fn pick(&self, draw: f64) -> AgentState {
        let last = self.0.len() - 1;
        self.0[((draw * self.0.len() as f64) as usize).min(last)]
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
}

impl WorldSpec {
    /// This world with episodes starting from one of `states` instead of
    /// its start rule; an empty list keeps the rule.
    pub fn starting_from(mut self, states: &[AgentState]) -> Self {
        if let Some(states) = StartStates::new(states) {
            self.start = StartDistribution::States(states);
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
