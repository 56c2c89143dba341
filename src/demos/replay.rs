//! Replaying demonstrations in a scenario: what did the walker sense, and
//! which of the 81 actions explains each of its steps?
//!
//! Inverse RL needs demonstrations in the simulator's own terms: the state
//! vector the agent would sense at each control step and the action it took.
//! A recorded walk has neither, only positions. [`replay_trajectories`]
//! derives both, per trajectory:
//!
//! 1. **Resample** to the scenario's control step `dt` with
//!    [`resample`] (smoothing as in
//!    [`ReplayOptions::smoothing`]). Trajectories shorter than one step (or
//!    with a single sample) cannot be replayed; they are listed as
//!    [`SkippedTrajectory`] rather than failing the whole set.
//! 2. **Place the agent kinematically** on every resampled sample: position
//!    as recorded, speed the length of the resampled velocity (the central
//!    difference around the step), heading its direction. Below
//!    [`ReplayOptions::still_speed`] the direction of the velocity is
//!    tracking noise, so the previous heading is kept (before the first step
//!    that moves, the heading of that first moving step is used; a walk that
//!    never moves faces the goal). No physics runs: the walk is recorded,
//!    not simulated, and must not be pushed out of walls.
//! 3. **Sense** with the scenario's [`Sensor`]: the state vector and the
//!    depth by which the agent's body (the scenario's agent radius) overlaps
//!    a wall ([`Sensor::penetration`]). A trajectory whose penetration ever
//!    exceeds [`ReplayOptions::penetration_tolerance`] is *flagged*: the
//!    walls or the transform into the scenario frame do not fit the traces,
//!    or the body is too wide for the recorded walk.
//! 4. **Explain each step by an action**: between consecutive samples the
//!    change of speed and of heading is matched to the nearest of the 81
//!    actions with [`Action::nearest`], which also gives the residual
//!    (speed in units of the scenario's `max_speed`, heading in radians).
//!    A trajectory of `n` states has `n - 1` actions; action `k` leads from
//!    state `k` to state `k + 1`.
//!
//! [`ReplaySet::write`] stores the result as `DIR/replay.json` (everything,
//! for IRL) and `DIR/summary.json` (counts and statistics); IRL reads the
//! former back with [`ReplaySet::load`]. See `docs/replay.md`.

use std::collections::BTreeMap;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::actions::{wrap_angle, Action};
use crate::demos::resample::{resample, ResampleError, ResampleOptions, Smoothing};
use crate::geometry::routes::classify;
use crate::geometry::Point;
use crate::scenario::Scenario;
use crate::store::atomic::write_atomically;
use crate::trajectory::select::{Rejection, Selection};
use crate::trajectory::{Trajectory, TrajectorySet, TrajectorySource};
use crate::world::{feature_names, AgentState, Sensor, StateVector};

/// File holding the replayed demonstrations.
pub const REPLAY_FILE: &str = "replay.json";
/// File holding the replay's counts and statistics.
pub const SUMMARY_FILE: &str = "summary.json";
/// Layout version of [`REPLAY_FILE`] this build writes and reads.
pub const REPLAY_FORMAT_VERSION: u32 = 1;

/// Default penetration tolerance, metres. Positions are heads tracked from
/// above (PeTrack is accurate to a few centimetres) and heads sway and lean
/// past the body's centre, so a disc body brushing a wall by a few
/// centimetres is a person walking close to it, not a wall in the wrong
/// place; a misplaced wall shows up as decimetres.
pub const DEFAULT_PENETRATION_TOLERANCE: f64 = 0.05;

/// Default speed below which a velocity has no trustworthy direction, m/s.
/// After smoothing, position noise of about half a centimetre makes
/// velocity noise of about 0.015 m/s, i.e. heading noise of about 0.15 rad
/// at this speed; walkers move at 1 to 1.5 m/s.
pub const DEFAULT_STILL_SPEED: f64 = 0.1;

/// How trajectories are replayed. Every field has a default, so a file needs
/// only the ones it changes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReplayOptions {
    /// Smoothing before resampling to the scenario's control step
    /// (default: Savitzky-Golay over 0.5 s, see
    /// [`resample`](crate::demos::resample)).
    pub smoothing: Smoothing,
    /// Penetration of the body into a wall above which a trajectory is
    /// flagged, metres (default [`DEFAULT_PENETRATION_TOLERANCE`]).
    pub penetration_tolerance: f64,
    /// Speed below which the previous heading is kept, m/s (default
    /// [`DEFAULT_STILL_SPEED`]).
    pub still_speed: f64,
}

impl Default for ReplayOptions {
    fn default() -> Self {
        Self {
            smoothing: Smoothing::default(),
            penetration_tolerance: DEFAULT_PENETRATION_TOLERANCE,
            still_speed: DEFAULT_STILL_SPEED,
        }
    }
}

impl ReplayOptions {
    /// Sets the penetration tolerance, metres.
    pub fn with_penetration_tolerance(mut self, metres: f64) -> Self {
        self.penetration_tolerance = metres;
        self
    }

    /// Sets the smoothing.
    pub fn with_smoothing(mut self, smoothing: Smoothing) -> Self {
        self.smoothing = smoothing;
        self
    }

    /// Checks the options.
    pub fn validate(&self) -> Result<(), ReplayError> {
        let bad = |field: &'static str, value: f64| ReplayError::InvalidOptions {
            field,
            reason: format!("must be finite and >= 0, got {value}"),
        };
        if !(self.penetration_tolerance.is_finite() && self.penetration_tolerance >= 0.0) {
            return Err(bad("penetration_tolerance", self.penetration_tolerance));
        }
        if !(self.still_speed.is_finite() && self.still_speed >= 0.0) {
            return Err(bad("still_speed", self.still_speed));
        }
        if let Smoothing::SavitzkyGolay { window } = self.smoothing {
            if !(window.is_finite() && window >= 0.0) {
                return Err(bad("smoothing.window", window));
            }
        }
        Ok(())
    }
}

/// Why a replay failed, or a replay file cannot be read or written.
#[derive(Debug, Error)]
pub enum ReplayError {
    /// An option is out of range.
    #[error("replay option `{field}` {reason}")]
    InvalidOptions {
        /// The option.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A trajectory is broken (times not increasing); trajectories that are
    /// merely too short are skipped, not errors.
    #[error("cannot replay trajectory {trajectory_id} ({origin}): {source}")]
    Resample {
        /// Trajectory id.
        trajectory_id: u64,
        /// Where it came from.
        origin: String,
        /// The resampler's error.
        #[source]
        source: ResampleError,
    },
    /// A file or directory could not be created, read or written.
    #[error("{}: {action}: {source}", .path.display())]
    Io {
        /// File or directory concerned.
        path: PathBuf,
        /// What was attempted.
        action: &'static str,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The replay file is not valid JSON of the expected layout; serde_json's
    /// message gives line and column.
    #[error("{}: not a pedirl replay file: {source}", .path.display())]
    Parse {
        /// File concerned.
        path: PathBuf,
        /// serde_json's error (with line and column).
        #[source]
        source: serde_json::Error,
    },
    /// The replay file was written in another layout version.
    #[error("{}: unsupported format_version {found} (this build reads version {REPLAY_FORMAT_VERSION}); run `pedirl replay` again", .path.display())]
    UnsupportedVersion {
        /// File concerned.
        path: PathBuf,
        /// Version found.
        found: u32,
    },
    /// The replay file parses but its parts do not fit together.
    #[error("{}: demonstration {index} (trajectory {trajectory_id}): {reason}", .path.display())]
    Inconsistent {
        /// File concerned.
        path: PathBuf,
        /// Position of the demonstration in the file.
        index: usize,
        /// Its trajectory id.
        trajectory_id: u64,
        /// What does not fit.
        reason: String,
    },
    /// The replay was made in another scenario (or another version of it).
    #[error("the replay was made in scenario `{found_name}` (fingerprint {found}), not in `{expected_name}` (fingerprint {expected}); run `pedirl replay` with this scenario")]
    ScenarioMismatch {
        /// Name of the scenario asked for.
        expected_name: String,
        /// Its fingerprint (hex).
        expected: String,
        /// Name recorded in the replay.
        found_name: String,
        /// Fingerprint recorded in the replay (hex).
        found: String,
    },
    /// A value could not be encoded (e.g. a NaN, which JSON cannot hold).
    #[error("{}: cannot encode the replay as JSON: {source}", .path.display())]
    Encode {
        /// File concerned.
        path: PathBuf,
        /// serde_json's error.
        #[source]
        source: serde_json::Error,
    },
}

/// Per-trajectory statistics of a replay.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemoStats {
    /// States (resampled samples).
    pub steps: usize,
    /// Time from the first to the last state, seconds.
    pub duration: f64,
    /// Length of the resampled path, metres.
    pub path_length: f64,
    /// Mean of the observed speeds, m/s.
    pub mean_speed: f64,
    /// Largest observed speed, m/s.
    pub max_speed: f64,
    /// States whose observed speed exceeds the scenario's `max_speed` (the
    /// simulator cannot walk that fast).
    pub steps_above_max_speed: usize,
    /// Deepest penetration of the body into a wall, metres (0: none).
    pub max_penetration: f64,
    /// Time of the deepest penetration, seconds on the trajectory's clock
    /// (`None` when the body never touches a wall).
    pub max_penetration_time: Option<f64>,
    /// Smallest distance from the body's edge to a wall, metres (negative
    /// when penetrating).
    pub min_clearance: f64,
    /// True when `max_penetration` exceeds the tolerance.
    pub flagged: bool,
    /// Samples outside the bounding box of the scenario's walls: a sign
    /// that the traces are not in the scenario's frame.
    pub samples_outside_walls: usize,
    /// Mean absolute speed residual of the fitted actions, units of
    /// `max_speed`.
    pub mean_speed_residual: f64,
    /// Largest absolute speed residual, units of `max_speed`.
    pub max_speed_residual: f64,
    /// Mean absolute heading residual of the fitted actions, radians.
    pub mean_heading_residual: f64,
    /// Largest absolute heading residual, radians.
    pub max_heading_residual: f64,
    /// First of the scenario's routes the resampled path takes, if any.
    pub route: Option<String>,
    /// True when some state lies inside the goal disc.
    pub reached_goal: bool,
}

/// One trajectory replayed in the scenario.
///
/// The per-step vectors `times`, `agents`, `states` and `penetrations` have
/// one entry per state; `actions` and `residuals` one fewer (action `k`
/// leads from state `k` to state `k + 1`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReplayedDemo {
    /// Id of the replayed trajectory.
    pub trajectory_id: u64,
    /// Where the trajectory came from.
    pub source: TrajectorySource,
    /// Time of each state, seconds on the trajectory's clock.
    pub times: Vec<f64>,
    /// The agent placed on each resampled sample: position, observed speed
    /// and heading.
    pub agents: Vec<AgentState>,
    /// The sensed state vector at each state, laid out as named by
    /// [`ReplaySet::feature_names`].
    pub states: Vec<Vec<f32>>,
    /// The nearest action explaining each step.
    pub actions: Vec<Action>,
    /// Residual of each action: (speed change error in units of
    /// `max_speed`, heading change error in radians).
    pub residuals: Vec<[f64; 2]>,
    /// Penetration of the body into a wall at each state, metres (0: none).
    pub penetrations: Vec<f64>,
    /// Statistics.
    pub stats: DemoStats,
}

impl ReplayedDemo {
    /// State `k` as a [`StateVector`], `None` past the end (or for a state of
    /// an impossible length, which [`ReplaySet::load`] rules out).
    pub fn state_vector(&self, k: usize) -> Option<StateVector> {
        self.states.get(k).and_then(|s| StateVector::from_slice(s))
    }

    /// Number of states.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// True when the demonstration has no states.
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }
}

/// A trajectory that could not be replayed, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkippedTrajectory {
    /// Trajectory id.
    pub trajectory_id: u64,
    /// Where it came from.
    pub origin: String,
    /// Why, e.g. "lasts 0.19 s, shorter than dt = 0.25 s".
    pub reason: String,
}

/// How many trajectories a selection looked at, kept and rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SelectionCounts {
    /// Trajectories looked at.
    pub considered: usize,
    /// Trajectories kept.
    pub selected: usize,
    /// Rejections per reason (first failing criterion), by reason name.
    pub rejected: BTreeMap<String, usize>,
}

impl SelectionCounts {
    /// The counts of `selection`.
    pub fn of(selection: &Selection) -> Self {
        Self {
            considered: selection.considered,
            selected: selection.set.trajectories.len(),
            rejected: selection.rejected.iter().map(|(reason, count)| (rejection_name(*reason), *count)).collect(),
        }
    }
}

fn rejection_name(reason: Rejection) -> String {
    // The serde name (snake_case), so the file reads like the filter keys.
    serde_json::to_value(reason)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_else(|| format!("{reason:?}"))
}

/// Every replayed demonstration of one set in one scenario: what
/// `DIR/replay.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReplaySet {
    /// Layout version, [`REPLAY_FORMAT_VERSION`].
    pub format_version: u32,
    /// Name of the scenario replayed in.
    pub scenario: String,
    /// Its fingerprint ([`Scenario::fingerprint`], hex), checked by
    /// [`ReplaySet::check_fits`].
    pub scenario_fingerprint: String,
    /// Control step, seconds (the scenario's `simulation.dt`).
    pub dt: f64,
    /// The scenario's maximum speed, m/s: the unit of speed residuals.
    pub max_speed: f64,
    /// The scenario's agent radius, metres: the body used for penetration.
    pub agent_radius: f64,
    /// Names of the state features, in layout order.
    pub feature_names: Vec<String>,
    /// The options used.
    pub options: ReplayOptions,
    /// Description of the replayed trajectory set.
    pub traces: String,
    /// The selection that chose the replayed trajectories, when one ran.
    pub selection: Option<SelectionCounts>,
    /// The replayed demonstrations, in the set's order.
    pub demos: Vec<ReplayedDemo>,
    /// Trajectories that could not be replayed.
    pub skipped: Vec<SkippedTrajectory>,
}

/// Pooled residual statistics over every fitted action.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResidualStats {
    /// Actions fitted.
    pub actions: usize,
    /// Mean absolute speed residual, units of `max_speed`.
    pub speed_mean: f64,
    /// Largest absolute speed residual, units of `max_speed`.
    pub speed_max: f64,
    /// Mean absolute heading residual, radians.
    pub heading_mean: f64,
    /// Largest absolute heading residual, radians.
    pub heading_max: f64,
}

/// A flagged trajectory, for the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlaggedTrajectory {
    /// Trajectory id.
    pub trajectory_id: u64,
    /// Deepest penetration, metres.
    pub max_penetration: f64,
    /// When, seconds on the trajectory's clock.
    pub time: f64,
}

/// One row of the summary's per-trajectory table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectorySummary {
    /// Trajectory id.
    pub trajectory_id: u64,
    /// Its statistics.
    #[serde(flatten)]
    pub stats: DemoStats,
}

/// What `DIR/summary.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplaySummary {
    /// Scenario name.
    pub scenario: String,
    /// Description of the replayed set.
    pub traces: String,
    /// The selection, when one ran.
    pub selection: Option<SelectionCounts>,
    /// Trajectories replayed.
    pub replayed: usize,
    /// Trajectories skipped (too short to resample), with reasons.
    pub skipped: Vec<SkippedTrajectory>,
    /// States over all replayed trajectories.
    pub states: usize,
    /// The penetration tolerance, metres.
    pub penetration_tolerance: f64,
    /// Replayed trajectories never penetrating a wall beyond the tolerance.
    pub penetration_free: usize,
    /// `penetration_free / replayed` (1 when nothing was replayed).
    pub penetration_free_share: f64,
    /// The flagged trajectories.
    pub flagged: Vec<FlaggedTrajectory>,
    /// Deepest penetration over all trajectories, metres.
    pub max_penetration: f64,
    /// Action-fit residuals over all actions.
    pub residuals: ResidualStats,
    /// States whose observed speed exceeds the scenario's `max_speed`.
    pub steps_above_max_speed: usize,
    /// Samples outside the bounding box of the walls.
    pub samples_outside_walls: usize,
    /// Trajectories per route taken (`none` for no route).
    pub routes: BTreeMap<String, usize>,
    /// Trajectories with a state inside the goal disc.
    pub reached_goal: usize,
    /// Per-trajectory statistics, in replay order.
    pub trajectories: Vec<TrajectorySummary>,
}

/// Key of [`ReplaySummary::routes`] for trajectories that take no route.
pub const NO_ROUTE: &str = "none";

/// Replays every trajectory of `set` in `scenario` (see the module docs).
pub fn replay_trajectories(
    scenario: &Scenario,
    set: &TrajectorySet,
    options: &ReplayOptions,
) -> Result<ReplaySet, ReplayError> {
    replay_trajectories_with_progress(scenario, set, options, |_| {})
}

/// [`replay_trajectories`], calling `progress` with the number of
/// trajectories done after each one.
pub fn replay_trajectories_with_progress(
    scenario: &Scenario,
    set: &TrajectorySet,
    options: &ReplayOptions,
    mut progress: impl FnMut(usize),
) -> Result<ReplaySet, ReplayError> {
    options.validate()?;
    let mut replayer = Replayer::new(scenario, options);
    let mut demos = Vec::with_capacity(set.trajectories.len());
    let mut skipped = Vec::new();
    for (done, trajectory) in set.trajectories.iter().enumerate() {
        match replayer.replay(trajectory)? {
            Ok(demo) => demos.push(demo),
            Err(skip) => skipped.push(skip),
        }
        progress(done + 1);
    }
    Ok(ReplaySet {
        format_version: REPLAY_FORMAT_VERSION,
        scenario: scenario.name.clone(),
        scenario_fingerprint: fingerprint_hex(scenario),
        dt: scenario.simulation.dt,
        max_speed: scenario.agent.max_speed,
        agent_radius: scenario.agent.radius,
        feature_names: feature_names(scenario.simulation.nearest_walls),
        options: *options,
        traces: set.description.clone(),
        selection: None,
        demos,
        skipped,
    })
}

fn fingerprint_hex(scenario: &Scenario) -> String {
    format!("{:016x}", scenario.fingerprint())
}

/// The per-scenario machinery, reused across trajectories.
struct Replayer<'a> {
    scenario: &'a Scenario,
    options: &'a ReplayOptions,
    sensor: Sensor,
    routes: Vec<crate::geometry::Route>,
    /// Bounding box of the walls: [min x, min y, max x, max y].
    extent: [f64; 4],
}

impl<'a> Replayer<'a> {
    fn new(scenario: &'a Scenario, options: &'a ReplayOptions) -> Self {
        let walls = scenario.wall_segments();
        let extent = crate::geometry::walls_extent(&walls);
        Self { scenario, options, sensor: Sensor::of_world(&scenario.world()), routes: scenario.routes(), extent }
    }

    /// The replayed demonstration, or why the trajectory is skipped; an
    /// error only for broken input.
    fn replay(&mut self, trajectory: &Trajectory) -> Result<Result<ReplayedDemo, SkippedTrajectory>, ReplayError> {
        let resample_options = ResampleOptions::new(self.scenario.simulation.dt).with_smoothing(self.options.smoothing);
        let resampled = match resample(trajectory, &resample_options) {
            Ok(r) => r,
            Err(e @ (ResampleError::TooShort { .. } | ResampleError::TooFewSamples { .. })) => {
                return Ok(Err(SkippedTrajectory {
                    trajectory_id: trajectory.id,
                    origin: trajectory.source.origin.clone(),
                    reason: e.to_string(),
                }));
            }
            Err(source) => {
                return Err(ReplayError::Resample {
                    trajectory_id: trajectory.id,
                    origin: trajectory.source.origin.clone(),
                    source,
                })
            }
        };
        let samples = &resampled.samples;
        let times: Vec<f64> = samples.iter().map(|s| s.time).collect();
        let positions: Vec<Point> = samples.iter().map(|s| s.position).collect();
        // The resampler sets every velocity; a missing one would be a zero.
        let speeds_and_directions: Vec<(f64, f64)> = samples
            .iter()
            .map(|s| {
                let v = s.velocity.unwrap_or([0.0, 0.0]);
                (v[0].hypot(v[1]), v[1].atan2(v[0]))
            })
            .collect();
        let headings = self.headings(&speeds_and_directions, positions[0]);

        let max_speed = self.scenario.agent.max_speed;
        let mut agents = Vec::with_capacity(samples.len());
        let mut states = Vec::with_capacity(samples.len());
        let mut penetrations = Vec::with_capacity(samples.len());
        let mut min_clearance = f64::INFINITY;
        for ((&position, &(speed, _)), &heading) in positions.iter().zip(&speeds_and_directions).zip(&headings) {
            let agent = AgentState { position, speed, heading };
            let state = self.sensor.observe(&agent);
            min_clearance = min_clearance.min(self.sensor.clearance());
            penetrations.push(self.sensor.penetration(position));
            states.push(state.as_slice().to_vec());
            agents.push(agent);
        }
        let (actions, residuals): (Vec<Action>, Vec<[f64; 2]>) = agents
            .windows(2)
            .map(|w| Action::nearest(w[1].speed - w[0].speed, wrap_angle(w[1].heading - w[0].heading), max_speed))
            .unzip();

        let stats = self.stats(&times, &agents, &penetrations, &residuals, min_clearance, &resampled);
        Ok(Ok(ReplayedDemo {
            trajectory_id: trajectory.id,
            source: trajectory.source.clone(),
            times,
            agents,
            states,
            actions,
            residuals,
            penetrations,
            stats,
        }))
    }

    /// Headings from (speed, velocity direction) pairs: the direction while
    /// moving, the previous heading while (nearly) still.
    fn headings(&self, motion: &[(f64, f64)], start: Point) -> Vec<f64> {
        let still = self.options.still_speed;
        let first_moving = motion.iter().find(|(speed, _)| *speed >= still).map(|&(_, dir)| dir);
        let mut heading = first_moving.unwrap_or_else(|| self.sensor.goal_direction(start));
        motion
            .iter()
            .map(|&(speed, direction)| {
                if speed >= still {
                    heading = direction;
                }
                wrap_angle(heading)
            })
            .collect()
    }

    fn stats(
        &self,
        times: &[f64],
        agents: &[AgentState],
        penetrations: &[f64],
        residuals: &[[f64; 2]],
        min_clearance: f64,
        resampled: &Trajectory,
    ) -> DemoStats {
        let n = agents.len();
        let (deepest_index, max_penetration) = penetrations
            .iter()
            .copied()
            .enumerate()
            .fold((0, 0.0), |best, (i, p)| if p > best.1 { (i, p) } else { best });
        let max_speed_limit = self.scenario.agent.max_speed;
        let mean = |values: &mut dyn Iterator<Item = f64>| {
            let (sum, count) = values.fold((0.0, 0usize), |(s, c), v| (s + v, c + 1));
            if count == 0 {
                0.0
            } else {
                sum / count as f64
            }
        };
        let largest = |values: &mut dyn Iterator<Item = f64>| values.fold(0.0, f64::max);
        let [x0, y0, x1, y1] = self.extent;
        let path: Vec<Point> = agents.iter().map(|a| a.position).collect();
        DemoStats {
            steps: n,
            duration: resampled.duration(),
            path_length: resampled.path_length(),
            mean_speed: mean(&mut agents.iter().map(|a| a.speed)),
            max_speed: largest(&mut agents.iter().map(|a| a.speed)),
            steps_above_max_speed: agents.iter().filter(|a| a.speed > max_speed_limit).count(),
            max_penetration,
            max_penetration_time: if max_penetration > 0.0 { times.get(deepest_index).copied() } else { None },
            min_clearance,
            flagged: max_penetration > self.options.penetration_tolerance,
            samples_outside_walls: path
                .iter()
                .filter(|p| !(x0..=x1).contains(&p[0]) || !(y0..=y1).contains(&p[1]))
                .count(),
            mean_speed_residual: mean(&mut residuals.iter().map(|r| r[0].abs())),
            max_speed_residual: largest(&mut residuals.iter().map(|r| r[0].abs())),
            mean_heading_residual: mean(&mut residuals.iter().map(|r| r[1].abs())),
            max_heading_residual: largest(&mut residuals.iter().map(|r| r[1].abs())),
            route: classify(&self.routes, &path).map(str::to_string),
            reached_goal: path.iter().any(|&p| self.scenario.goal.contains(p)),
        }
    }
}

impl ReplaySet {
    /// Sets the selection counts reported with the replay.
    pub fn with_selection(mut self, selection: &Selection) -> Self {
        self.selection = Some(SelectionCounts::of(selection));
        self
    }

    /// The flagged demonstrations (penetration above the tolerance).
    pub fn flagged(&self) -> impl Iterator<Item = &ReplayedDemo> {
        self.demos.iter().filter(|d| d.stats.flagged)
    }

    /// Counts and statistics over the whole set.
    pub fn summary(&self) -> ReplaySummary {
        let replayed = self.demos.len();
        let penetration_free = self.demos.iter().filter(|d| !d.stats.flagged).count();
        let all_residuals = || self.demos.iter().flat_map(|d| d.residuals.iter());
        let actions = all_residuals().count();
        let pooled_mean = |i: usize| {
            if actions == 0 {
                0.0
            } else {
                all_residuals().map(|r| r[i].abs()).sum::<f64>() / actions as f64
            }
        };
        let pooled_max = |i: usize| all_residuals().map(|r| r[i].abs()).fold(0.0, f64::max);
        let mut routes = BTreeMap::new();
        for d in &self.demos {
            let name = d.stats.route.clone().unwrap_or_else(|| NO_ROUTE.to_string());
            *routes.entry(name).or_insert(0) += 1;
        }
        ReplaySummary {
            scenario: self.scenario.clone(),
            traces: self.traces.clone(),
            selection: self.selection.clone(),
            replayed,
            skipped: self.skipped.clone(),
            states: self.demos.iter().map(ReplayedDemo::len).sum(),
            penetration_tolerance: self.options.penetration_tolerance,
            penetration_free,
            penetration_free_share: if replayed == 0 { 1.0 } else { penetration_free as f64 / replayed as f64 },
            flagged: self
                .flagged()
                .map(|d| FlaggedTrajectory {
                    trajectory_id: d.trajectory_id,
                    max_penetration: d.stats.max_penetration,
                    time: d.stats.max_penetration_time.unwrap_or(0.0),
                })
                .collect(),
            max_penetration: self.demos.iter().map(|d| d.stats.max_penetration).fold(0.0, f64::max),
            residuals: ResidualStats {
                actions,
                speed_mean: pooled_mean(0),
                speed_max: pooled_max(0),
                heading_mean: pooled_mean(1),
                heading_max: pooled_max(1),
            },
            steps_above_max_speed: self.demos.iter().map(|d| d.stats.steps_above_max_speed).sum(),
            samples_outside_walls: self.demos.iter().map(|d| d.stats.samples_outside_walls).sum(),
            routes,
            reached_goal: self.demos.iter().filter(|d| d.stats.reached_goal).count(),
            trajectories: self
                .demos
                .iter()
                .map(|d| TrajectorySummary { trajectory_id: d.trajectory_id, stats: d.stats.clone() })
                .collect(),
        }
    }

    /// Writes `dir/replay.json` (compact) and `dir/summary.json` (indented),
    /// each atomically, creating `dir` if needed; returns the summary.
    pub fn write(&self, dir: &Path) -> Result<ReplaySummary, ReplayError> {
        std::fs::create_dir_all(dir).map_err(|source| ReplayError::Io {
            path: dir.to_path_buf(),
            action: "cannot create the output directory",
            source,
        })?;
        let summary = self.summary();
        write_json(&dir.join(REPLAY_FILE), self, false)?;
        write_json(&dir.join(SUMMARY_FILE), &summary, true)?;
        Ok(summary)
    }

    /// Reads `dir/replay.json` written by [`write`](Self::write) and checks
    /// that its parts fit together.
    pub fn load(dir: &Path) -> Result<Self, ReplayError> {
        let path = dir.join(REPLAY_FILE);
        let bytes = std::fs::read(&path).map_err(|source| ReplayError::Io {
            path: path.clone(),
            action: "cannot read the replay file (written by `pedirl replay --out DIR`)",
            source,
        })?;
        // The version first, so an old or newer layout is named as such
        // instead of failing on its first unknown field.
        #[derive(Deserialize)]
        struct Version {
            format_version: u32,
        }
        let version: Version =
            serde_json::from_slice(&bytes).map_err(|source| ReplayError::Parse { path: path.clone(), source })?;
        if version.format_version != REPLAY_FORMAT_VERSION {
            return Err(ReplayError::UnsupportedVersion { path, found: version.format_version });
        }
        let set: ReplaySet =
            serde_json::from_slice(&bytes).map_err(|source| ReplayError::Parse { path: path.clone(), source })?;
        set.check_consistent(&path)?;
        Ok(set)
    }

    /// [`load`](Self::load), then [`check_fits`](Self::check_fits).
    pub fn load_for(dir: &Path, scenario: &Scenario) -> Result<Self, ReplayError> {
        let set = Self::load(dir)?;
        set.check_fits(scenario)?;
        Ok(set)
    }

    /// Fails unless the replay was made in `scenario` (same fingerprint).
    pub fn check_fits(&self, scenario: &Scenario) -> Result<(), ReplayError> {
        let expected = fingerprint_hex(scenario);
        if expected == self.scenario_fingerprint {
            Ok(())
        } else {
            Err(ReplayError::ScenarioMismatch {
                expected_name: scenario.name.clone(),
                expected,
                found_name: self.scenario.clone(),
                found: self.scenario_fingerprint.clone(),
            })
        }
    }

    fn check_consistent(&self, path: &Path) -> Result<(), ReplayError> {
        let features = self.feature_names.len();
        if StateVector::from_slice(&vec![0.0; features]).is_none() {
            return Err(ReplayError::Inconsistent {
                path: path.to_path_buf(),
                index: 0,
                trajectory_id: self.demos.first().map_or(0, |d| d.trajectory_id),
                reason: format!("{features} feature names is not a state vector length (3 + 2k)"),
            });
        }
        for (index, d) in self.demos.iter().enumerate() {
            let fail = |reason: String| ReplayError::Inconsistent {
                path: path.to_path_buf(),
                index,
                trajectory_id: d.trajectory_id,
                reason,
            };
            let n = d.states.len();
            if n == 0 {
                return Err(fail("no states".into()));
            }
            for (name, len) in
                [("times", d.times.len()), ("agents", d.agents.len()), ("penetrations", d.penetrations.len())]
            {
                if len != n {
                    return Err(fail(format!("{len} {name} for {n} states")));
                }
            }
            for (name, len) in [("actions", d.actions.len()), ("residuals", d.residuals.len())] {
                if len != n - 1 {
                    return Err(fail(format!("{len} {name} for {n} states (expected {})", n - 1)));
                }
            }
            if let Some((k, s)) = d.states.iter().enumerate().find(|(_, s)| s.len() != features) {
                return Err(fail(format!("state {k} has {} features, expected {features}", s.len())));
            }
        }
        Ok(())
    }
}

fn write_json<T: Serialize>(path: &Path, value: &T, pretty: bool) -> Result<(), ReplayError> {
    // Encode first, so an unencodable value leaves no file behind.
    let bytes = if pretty { serde_json::to_vec_pretty(value) } else { serde_json::to_vec(value) }
        .map_err(|source| ReplayError::Encode { path: path.to_path_buf(), source })?;
    write_atomically(path, |file| {
        let mut w = BufWriter::new(file);
        w.write_all(&bytes)?;
        w.write_all(b"\n")?;
        w.flush()
    })
    .map_err(|source| ReplayError::Io { path: path.to_path_buf(), action: "cannot write", source })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walk(id: u64, from: Point, velocity: [f64; 2], seconds: f64) -> Trajectory {
        let source = TrajectorySource { origin: "test".into(), kind: "test".into() };
        Trajectory::straight(id, from, velocity, seconds, 16.0, source)
    }

    #[test]
    fn still_walker_keeps_facing_the_goal_and_short_walks_are_skipped() {
        let scenario = Scenario::default_maze().unwrap();
        let still = walk(1, [2.0, 2.0], [0.0, 0.0], 2.0);
        let short = walk(2, [2.0, 2.0], [1.0, 0.0], 0.125);
        let set = TrajectorySet { trajectories: vec![still, short], ..Default::default() };
        let replay = replay_trajectories(&scenario, &set, &ReplayOptions::default()).unwrap();
        assert_eq!(replay.demos.len(), 1);
        assert_eq!(replay.skipped.len(), 1);
        assert_eq!(replay.skipped[0].trajectory_id, 2);
        let demo = &replay.demos[0];
        // The goal (12.5, 2) lies straight ahead along +x.
        assert!(demo.agents.iter().all(|a| a.heading.abs() < 1e-12 && a.speed < 1e-9));
        assert!(demo.actions.iter().all(|&a| a == Action::KEEP));
    }

    #[test]
    fn options_are_validated() {
        let scenario = Scenario::default_maze().unwrap();
        let bad = ReplayOptions::default().with_penetration_tolerance(-1.0);
        assert!(matches!(
            replay_trajectories(&scenario, &TrajectorySet::default(), &bad),
            Err(ReplayError::InvalidOptions { field: "penetration_tolerance", .. })
        ));
    }
}
