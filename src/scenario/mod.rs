//! Scenarios: the walls, start region, goal and parameters of one task.
//!
//! A scenario is read from TOML (see `docs/scenario.md`), checked by
//! [`Scenario::validate`] and then handed, immutable, to every later stage.
//! All numbers that shape a run live here or in a learner's config, never
//! in the code that uses them.

pub mod geometry;
pub mod routes;
mod validate;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::demos::select::TrajectoryFilter;
use crate::demos::DatasetTransform;

pub use geometry::{Disc, Point, Wall};
pub use routes::{Gate, Route, RouteSpec};
pub use validate::ScenarioSummary;

/// The default scenario (`assets/maze.toml`), embedded so the binary runs
/// without any file.
pub const DEFAULT_SCENARIO_TOML: &str = include_str!("../../assets/maze.toml");

/// Name used in messages for the embedded default scenario.
pub const DEFAULT_SCENARIO_ORIGIN: &str = "<embedded assets/maze.toml>";
/// Largest scenario file read (16 MiB): scenarios are a few kB, so a
/// bigger file is not one, and reading stops there instead of taking in,
/// say, 2 GB.
pub const MAX_SCENARIO_BYTES: u64 = 16 << 20;

/// Errors from reading or validating a scenario.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario {file}: {source}")]
    Read {
        /// Path of the file.
        file: String,
        /// Underlying I/O error.
        source: std::io::Error,
    },
    /// The TOML does not parse or does not match the schema (unknown keys
    /// are rejected here). The message carries line and column.
    #[error("scenario {file}: {message}")]
    Parse {
        /// Path of the file.
        file: String,
        /// Parser message including line, column and key.
        message: String,
    },
    /// The file parses but describes an impossible task.
    #[error("scenario {file}: field `{field}`: {reason}")]
    Invalid {
        /// Path of the file.
        file: String,
        /// Dotted path of the offending field, e.g. `walls[2].points`.
        field: String,
        /// What is wrong and, where possible, how to fix it.
        reason: String,
    },
}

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
        Self {
            radius: defaults::agent_radius(),
            max_speed: defaults::max_speed(),
            initial_speed: 0.0,
        }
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
        Self {
            goal: defaults::goal_reward(),
            wall_contact: 0.0,
        }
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

/// Tile widths per state feature (one tile of one tiling spans this much).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureWidths {
    /// Own speed, m/s.
    pub speed: f64,
    /// Heading relative to the goal line, radians.
    pub goal_angle: f64,
    /// Distance to the goal, metres.
    pub goal_distance: f64,
    /// Distance to a nearest wall, metres.
    pub wall_distance: f64,
    /// Angle of a nearest wall point relative to the goal line, radians.
    pub wall_angle: f64,
}

/// Tile coding of the Q-function.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TileCodingConfig {
    /// Number of tilings.
    #[serde(default = "defaults::tilings")]
    pub tilings: usize,
    /// Rows of the hashed table (each row holds the 81 action values).
    #[serde(default = "defaults::table_rows")]
    pub table_rows: usize,
    /// Tile widths.
    pub widths: FeatureWidths,
}

/// A complete, validated task description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name.
    pub name: String,
    /// What the scenario represents.
    #[serde(default)]
    pub description: String,
    /// Agent body and limits.
    #[serde(default)]
    pub agent: AgentConfig,
    /// Time stepping.
    pub simulation: SimulationConfig,
    /// Baseline reward.
    #[serde(default)]
    pub reward: RewardConfig,
    /// Start region.
    pub start: StartConfig,
    /// Goal disc: an episode ends when the agent's centre enters it.
    pub goal: Disc,
    /// Walls.
    pub walls: Vec<WallSpec>,
    /// Tile coding.
    pub tile_coding: TileCodingConfig,
    /// Named routes, tested in order; the first whose gates a trajectory
    /// crosses in order is the route it took.
    #[serde(default)]
    pub routes: Vec<RouteSpec>,
    /// How recorded traces map into this scenario's frame (unit scale,
    /// axis swaps and flips, offset); `pedirl import --scenario` applies
    /// it. Absent: the identity (the format's native unit, no offset).
    // Left out of the serialised form when it is the identity, so that
    // fingerprints of scenarios without it (and the models saved against
    // them) stay what they were.
    #[serde(default, skip_serializing_if = "is_default")]
    pub demo_transform: DatasetTransform,
    /// Which imported trajectories demonstrate this scenario's task
    /// (direction of travel, start and end regions, ...); `pedirl replay`
    /// applies it unless told otherwise. Absent: every trajectory.
    #[serde(default, skip_serializing_if = "is_default")]
    pub demo_selection: TrajectoryFilter,
}

fn is_default<T: Default + PartialEq>(value: &T) -> bool {
    *value == T::default()
}

impl Scenario {
    /// Parses and validates TOML text; `origin` names the source in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        let scenario: Scenario = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            file: origin.to_string(),
            message: e.to_string(),
        })?;
        scenario.validate(origin)?;
        Ok(scenario)
    }

    /// Reads, parses and validates a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let origin = path.display().to_string();
        let read = |source| ScenarioError::Read { file: origin.clone(), source };
        let invalid = |reason: String| read(std::io::Error::new(std::io::ErrorKind::InvalidData, reason));
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .and_then(|f| std::io::Read::read_to_end(&mut std::io::Read::take(f, MAX_SCENARIO_BYTES + 1), &mut bytes))
            .map_err(read)?;
        if bytes.len() as u64 > MAX_SCENARIO_BYTES {
            return Err(invalid(format!("larger than {MAX_SCENARIO_BYTES} bytes, too large for a scenario")));
        }
        let text = String::from_utf8(bytes).map_err(|e| invalid(format!("not UTF-8 text ({e})")))?;
        Self::from_toml_str(&text, &origin)
    }

    /// The embedded default maze.
    pub fn default_maze() -> Result<Self, ScenarioError> {
        Self::from_toml_str(DEFAULT_SCENARIO_TOML, DEFAULT_SCENARIO_ORIGIN)
    }

    /// All wall segments, polylines split into their pieces, in file order.
    pub fn wall_segments(&self) -> Vec<Wall> {
        self.walls
            .iter()
            .flat_map(|spec| {
                spec.points.windows(2).map(move |w| Wall {
                    a: w[0],
                    b: w[1],
                    thickness: spec.thickness,
                })
            })
            .collect()
    }

    /// Routes with their gates, ready for [`Route::taken_by`].
    pub fn routes(&self) -> Vec<Route> {
        self.routes.iter().map(Route::from_spec).collect()
    }

    /// Length of the state vector: speed, goal angle, goal distance and a
    /// (distance, angle) pair per sensed wall.
    pub fn state_len(&self) -> usize {
        crate::world::state_len(self.simulation.nearest_walls)
    }

    /// A stable 64-bit fingerprint of the scenario's content, stored in
    /// saved models so they are not loaded against another scenario.
    pub fn fingerprint(&self) -> u64 {
        // serde_json of the parsed struct is canonical (field order fixed),
        // so formatting or comments in the TOML do not change it.
        let canonical = serde_json::to_string(self).unwrap_or_default();
        crate::qfunction::hash::fingerprint_bytes(canonical.as_bytes())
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
    /// Tilings.
    pub fn tilings() -> usize {
        64
    }
    /// Hashed table rows: 2^17 rows x 81 actions x 4 bytes = 42.5 MB.
    pub fn table_rows() -> usize {
        1 << 17
    }
}
