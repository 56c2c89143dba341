//! Scenarios: the walls, start region, goal and parameters of one task.
//!
//! A scenario file is an aggregate of sections each owned by the module it
//! configures: the world's (`agent`, `simulation`, `reward`, `start`,
//! `goal`, `walls`; [`crate::world::spec`]), the Q-function's
//! (`tile_coding`; [`crate::qfunction::config`]), the routes'
//! ([`crate::geometry::routes`]) and the demonstrations' (`demo_transform`,
//! `demo_selection`; [`crate::trajectory`]). It is read from TOML (see
//! `docs/scenario.md`), checked by [`Scenario::validate`] and then handed,
//! immutable, to every later stage. All numbers that shape a run live here
//! or in a learner's config, never in the code that uses them.

mod validate;
mod walkable;

use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::geometry::path_field::{PathField, PathFieldError};
use crate::geometry::{Disc, Route, RouteSpec, Wall};
use crate::qfunction::{QFunctionSpec, TileCodingConfig};
use crate::trajectory::select::TrajectoryFilter;
use crate::trajectory::DatasetTransform;
use crate::world::spec::{
    AgentConfig, GoalSensing, RewardConfig, SimulationConfig, StartConfig, StartDistribution, WallSpec, WorldSpec,
    PATH_FIELD_CELL,
};

pub use validate::{ScenarioSummary, MAX_AGENT_SPEED, MAX_COORDINATE, MAX_DT, MAX_REWARD, MIN_DT};
pub use walkable::WalkableArea;

/// The default scenario (`assets/maze.toml`), embedded so the binary runs
/// without any file.
pub const DEFAULT_SCENARIO_TOML: &str = include_str!("../../assets/maze.toml");

/// The scenarios shipped in `assets/`, embedded by file stem, so that
/// `--scenario NAME` works from any directory.
pub const SHIPPED_SCENARIOS: [(&str, &str); 12] = [
    ("maze", DEFAULT_SCENARIO_TOML),
    ("hermes-uo", include_str!("../../assets/hermes-uo.toml")),
    ("hermes-uo-060", include_str!("../../assets/hermes-uo-060.toml")),
    ("hermes-uo-100", include_str!("../../assets/hermes-uo-100.toml")),
    ("hermes-bo", include_str!("../../assets/hermes-bo.toml")),
    ("hermes-bo-075", include_str!("../../assets/hermes-bo-075.toml")),
    ("hermes-boa", include_str!("../../assets/hermes-boa.toml")),
    ("hermes-bo-opposite", include_str!("../../assets/hermes-bo-opposite.toml")),
    ("hermes-bo-075-opposite", include_str!("../../assets/hermes-bo-075-opposite.toml")),
    ("hermes-boa-opposite", include_str!("../../assets/hermes-boa-opposite.toml")),
    ("eth-univ", include_str!("../../assets/eth-univ.toml")),
    ("eth-univ-out", include_str!("../../assets/eth-univ-out.toml")),
];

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

/// Merges `over` into `base`: tables key by key, anything else replaced.
fn merge_tables(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(into)), toml::Value::Table(from)) => merge_tables(into, from),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

fn is_default<T: Default + PartialEq>(value: &T) -> bool {
    *value == T::default()
}

impl Scenario {
    /// Parses and validates TOML text; `origin` names the source in errors.
    ///
    /// A text whose top-level `extends` names a shipped scenario is a
    /// variant of it: its tables are merged key by key over the shipped
    /// one's (values and arrays replace, tables merge), e.g. the shipped
    /// geometry with `[simulation] goal_sensing = "walkable_path"`.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        let parse_error =
            |e: toml::de::Error| ScenarioError::Parse { file: origin.to_string(), message: e.to_string() };
        let mut table: toml::Table = toml::from_str(text).map_err(parse_error)?;
        let scenario: Scenario = match table.remove("extends") {
            None => toml::from_str(text).map_err(parse_error)?,
            Some(base) => {
                let invalid = |reason: String| ScenarioError::Invalid {
                    file: origin.to_string(),
                    field: "extends".into(),
                    reason,
                };
                let name = base.as_str().ok_or_else(|| invalid("must be the name of a shipped scenario".into()))?;
                let (_, base_text) = SHIPPED_SCENARIOS.iter().find(|(n, _)| *n == name).ok_or_else(|| {
                    let names: Vec<&str> = SHIPPED_SCENARIOS.iter().map(|(n, _)| *n).collect();
                    invalid(format!("no shipped scenario `{name}` (shipped: {})", names.join(", ")))
                })?;
                let mut merged: toml::Table = toml::from_str(base_text).map_err(parse_error)?;
                merge_tables(&mut merged, table);
                toml::Value::Table(merged).try_into().map_err(parse_error)?
            }
        };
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

    /// A shipped scenario by name (see [`SHIPPED_SCENARIOS`]); `None` for
    /// an unknown name.
    pub fn shipped(name: &str) -> Option<Result<Self, ScenarioError>> {
        SHIPPED_SCENARIOS
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(n, text)| Self::from_toml_str(text, &format!("<embedded assets/{n}.toml>")))
    }

    /// Loads `spec`: a scenario file, or, when no such file exists and it is
    /// a bare name, the shipped scenario of that name. An unknown name is
    /// refused with the list of shipped ones.
    /// A missing file that is not a bare name is refused naming the
    /// directory it was looked for in and the shipped names.
    pub fn load_file_or_shipped(spec: &Path) -> Result<Self, ScenarioError> {
        let bare = spec.components().count() == 1 && spec.extension().is_none();
        let missing = matches!(spec.try_exists(), Ok(false));
        let names = || SHIPPED_SCENARIOS.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ");
        let not_found = |message: String| ScenarioError::Read {
            file: spec.display().to_string(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, message),
        };
        if bare && missing {
            let name = spec.to_string_lossy();
            return Self::shipped(&name).unwrap_or_else(|| {
                Err(not_found(format!("no such file, and no shipped scenario of that name (shipped: {})", names())))
            });
        }
        if missing {
            let place = match std::env::current_dir() {
                Ok(cwd) if spec.is_relative() => format!(" in {}", cwd.display()),
                _ => String::new(),
            };
            return Err(not_found(format!(
                "no such file{place}; the shipped scenarios load by name from any directory: {}",
                names()
            )));
        }
        Self::load(spec)
    }

    /// The embedded default maze.
    pub fn default_maze() -> Result<Self, ScenarioError> {
        Self::from_toml_str(DEFAULT_SCENARIO_TOML, DEFAULT_SCENARIO_ORIGIN)
    }

    /// All wall segments, polylines split into their pieces, in file order.
    pub fn wall_segments(&self) -> Vec<Wall> {
        self.walls
            .iter()
            .flat_map(|spec| spec.points.windows(2).map(move |w| Wall { a: w[0], b: w[1], thickness: spec.thickness }))
            .collect()
    }

    /// The world's sections, gathered for [`Env::new`](crate::world::Env::new).
    pub fn world(&self) -> WorldSpec {
        let walls = self.wall_segments();
        WorldSpec {
            agent: self.agent.clone(),
            simulation: self.simulation.clone(),
            reward: self.reward.clone(),
            start: StartDistribution::Rule(self.start.clone()),
            goal: self.goal,
            // Validation has built the field once already, so it builds
            // here too (a scenario made by hand and never validated senses
            // along the straight line if it does not).
            goal_paths: self.goal_paths(&walls).ok().flatten().map(Arc::new),
            walls,
            pace: None,
        }
    }

    /// The walkable-path field of [`GoalSensing::WalkablePath`] (None with
    /// straight-line sensing).
    pub fn goal_paths(&self, walls: &[Wall]) -> Result<Option<PathField>, PathFieldError> {
        match self.simulation.goal_sensing {
            GoalSensing::StraightLine => Ok(None),
            GoalSensing::WalkablePath => {
                PathField::build(walls, self.goal, self.agent.radius, PATH_FIELD_CELL).map(Some)
            }
        }
    }

    /// The shape and owner of this scenario's Q-functions.
    pub fn q_spec(&self) -> QFunctionSpec {
        QFunctionSpec::new(&self.tile_coding, self.simulation.nearest_walls, self.fingerprint(), &self.name)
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
        crate::seeds::fingerprint_bytes(canonical.as_bytes())
    }
}
