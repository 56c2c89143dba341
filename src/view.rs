//! A run as a rerun recording (`.rrd`, viewed with the `rerun` viewer of
//! the same version as the crate, PyPI `rerun-sdk==0.36.3`).
//!
//! The recording holds, under `/world`, the scenario's walls (line strips as
//! thick as the walls), the goal disc and the start region, and every
//! walked path as a static line strip plus the agent as a disc of the
//! scenario's agent radius animated on the `time` timeline (seconds since
//! the path's start, so all paths walk side by side); under `/plots`, the
//! per-step speed and reward of every path. Each walker (demonstrations,
//! baseline, IRL) has its own colour.
//!
//! It also carries its layout ([`blueprint`], sent with rerun's blueprint
//! API and activated when the file is opened): one large 2-D map of
//! `/world` (all paths, the agents on the time line), and the speed and
//! reward plots as two time-series views of all paths each. rerun's 2-D
//! views draw y downwards whatever the data's convention, so `/world` is
//! logged with a static transform (a half turn about the x axis, which maps
//! (x, y) to (x, -y)) into the map view's space: the map appears the right
//! way up (y up, as in the scenario sketches) while every entity keeps the
//! scenario's coordinates.
//!
//! The recording is built in memory, encoded with rerun's own encoder and
//! written atomically, so a failed run leaves no half-written `.rrd`;
//! [`read_summary`] decodes a file again with rerun's decoder.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use ::rerun::blueprint::{Blueprint, Horizontal, Spatial2DView, TimeSeriesView, Vertical};
use ::rerun::log::{Chunk, ChunkError, LogMsg};
use ::rerun::sink::SinkFlushError;
use ::rerun::{
    Boxes2D, Color, Ellipses2D, LineStrips2D, Points2D, RecordingStream, RecordingStreamBuilder, RecordingStreamError,
    RotationAxisAngle, Scalars, SeriesLines, Transform3D,
};
use re_log_encoding::{DecoderApp, EncodeError, Encoder};

use crate::irl::{EpisodeStart, EpisodeWorld};
use crate::learners::Greedy;
use crate::scenario::Scenario;
use crate::store::atomic::write_bytes_atomically;
use crate::study::paths::{demonstration_paths, RewardedEpisodes};
use crate::study::{ReplayedDemonstrations, StudyRun};
use crate::trajectory::Trajectory;
use crate::world::spec::Region;

/// The version of the rerun crate pedirl logs with; the viewer must be the
/// same version (PyPI `rerun-sdk==<this>`).
pub fn viewer_version() -> String {
    ::rerun::build_info().version.to_string()
}

/// Who walked a path; each walker is drawn in its own colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Walker {
    /// Real (or reference) traces the IRL run learned from.
    Demonstration,
    /// The Sarsa(lambda) baseline, rewarded only for reaching the goal.
    Baseline,
    /// The IRL pedestrian (best iteration, soft policy).
    Irl,
}

impl Walker {
    /// Every walker, in drawing order.
    pub const ALL: [Walker; 3] = [Walker::Demonstration, Walker::Baseline, Walker::Irl];

    /// The entity-path segment of this walker.
    pub fn name(self) -> &'static str {
        match self {
            Walker::Demonstration => "demos",
            Walker::Baseline => "baseline",
            Walker::Irl => "irl",
        }
    }
}

/// Entity paths of a recording, one function per kind of entity, so the
/// writer, the tests and the docs agree.
pub mod entity {
    use super::Walker;

    /// The scene and every path; carries the transform that shows it y up.
    pub const WORLD: &str = "/world";
    /// The walls (line strips).
    pub const WALLS: &str = "/world/walls";
    /// The goal disc (outline).
    pub const GOAL: &str = "/world/goal";
    /// The start region (box, disc or point).
    pub const START: &str = "/world/start";

    /// The whole path of trajectory `id` (static line strip).
    pub fn path(walker: Walker, id: u64) -> String {
        format!("/world/{}/{id}/path", walker.name())
    }

    /// The agent disc of trajectory `id`, one position per sample.
    pub fn agent(walker: Walker, id: u64) -> String {
        format!("/world/{}/{id}/agent", walker.name())
    }

    /// Every speed plot.
    pub const SPEEDS: &str = "/plots/speed";
    /// Every reward plot.
    pub const REWARDS: &str = "/plots/reward";

    /// The speed plot of trajectory `id`.
    pub fn speed(walker: Walker, id: u64) -> String {
        format!("{SPEEDS}/{}/{id}", walker.name())
    }

    /// The reward plot of trajectory `id`.
    pub fn reward(walker: Walker, id: u64) -> String {
        format!("{REWARDS}/{}/{id}", walker.name())
    }
}

/// An sRGB colour with alpha.
pub type Rgba = [u8; 4];

/// Colours, sizes and names of a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingConfig {
    /// Application id shown in the viewer.
    pub application_id: &'static str,
    /// Name of the timeline the agents move on (seconds since each path's
    /// start).
    pub timeline: &'static str,
    /// Colour of the demonstrations.
    pub demonstration_colour: Rgba,
    /// Colour of the baseline's paths.
    pub baseline_colour: Rgba,
    /// Colour of the IRL pedestrian's paths.
    pub irl_colour: Rgba,
    /// Colour of the walls.
    pub wall_colour: Rgba,
    /// Colour of the goal outline.
    pub goal_colour: Rgba,
    /// Colour of the start region.
    pub start_colour: Rgba,
    /// Half width of the path lines, metres.
    pub path_radius: f32,
    /// Half width of the goal and start outlines, metres.
    pub outline_radius: f32,
    /// Width of the map view against the plots' column.
    pub map_share: f32,
}

impl Default for RecordingConfig {
    fn default() -> Self {
        Self {
            application_id: "pedirl",
            timeline: "time",
            // Semi-transparent paths, so overlapping ones stay readable.
            demonstration_colour: [40, 160, 60, 160],
            baseline_colour: [220, 110, 30, 200],
            irl_colour: [50, 110, 220, 200],
            wall_colour: [90, 90, 90, 255],
            goal_colour: [200, 40, 40, 255],
            start_colour: [120, 120, 120, 255],
            path_radius: 0.02,
            outline_radius: 0.02,
            map_share: 2.0,
        }
    }
}

impl RecordingConfig {
    /// The colour of `walker`.
    pub fn colour(&self, walker: Walker) -> Rgba {
        match walker {
            Walker::Demonstration => self.demonstration_colour,
            Walker::Baseline => self.baseline_colour,
            Walker::Irl => self.irl_colour,
        }
    }
}

/// The paths of one walker.
#[derive(Debug, Clone, Copy)]
pub struct PathGroup<'a> {
    /// Who walked them.
    pub walker: Walker,
    /// The paths: positions over time, with velocity (for the speed plot)
    /// and reward (for the reward plot) where the samples have them.
    pub trajectories: &'a [Trajectory],
}

/// Errors of building, writing or reading a recording.
#[derive(Debug, thiserror::Error)]
pub enum RerunError {
    /// The rerun SDK refused to create or log to the recording.
    #[error("rerun recording: {0}")]
    Stream(#[from] RecordingStreamError),
    /// The recording could not be flushed into memory.
    #[error("flushing the rerun recording: {0}")]
    Flush(#[from] SinkFlushError),
    /// A logged message is not a valid chunk.
    #[error("rerun chunk: {0}")]
    Chunk(#[from] ChunkError),
    /// Encoding the `.rrd` stream failed.
    #[error("encoding the rerun recording: {0}")]
    Encode(#[from] EncodeError),
    /// Reading or writing a file.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// Cause.
        source: std::io::Error,
    },
    /// A file is not a valid `.rrd` recording.
    #[error("{file}: not a valid rerun recording: {message}")]
    Decode {
        /// The file.
        file: String,
        /// What the decoder said.
        message: String,
    },
    /// The study's files (boxed: the error is large).
    #[error(transparent)]
    Study(Box<crate::study::StudyError>),
    /// A path sample cannot be drawn.
    #[error("{walker} path {id}, sample {sample}: {problem}")]
    BadSample {
        /// Walker name.
        walker: &'static str,
        /// Trajectory id.
        id: u64,
        /// Sample index.
        sample: usize,
        /// What is wrong.
        problem: &'static str,
    },
}

impl From<crate::study::StudyError> for RerunError {
    fn from(e: crate::study::StudyError) -> Self {
        Self::Study(Box::new(e))
    }
}

/// What a recording holds: rows per entity path, static and on a timeline,
/// and the entities of its layout.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RecordingSummary {
    /// Rows logged per entity path (e.g. `/world/walls`).
    pub entities: BTreeMap<String, EntityRows>,
    /// Rows per entity path of the blueprint store (the layout: `/viewport`,
    /// `/container/<id>`, `/view/<id>`, ...).
    pub blueprint_entities: BTreeMap<String, usize>,
    /// The file tells the viewer to activate the blueprint when it opens.
    pub blueprint_activated: bool,
}

/// Rows logged to one entity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EntityRows {
    /// Static rows (walls, goal, paths, series styles).
    pub static_rows: usize,
    /// Rows on a timeline (agent positions, plotted values).
    pub temporal_rows: usize,
}

impl RecordingSummary {
    /// The rows of `entity` (zero when absent).
    pub fn rows(&self, entity: &str) -> EntityRows {
        self.entities.get(entity).copied().unwrap_or_default()
    }

    /// The rows of the recording's own data and, apart, of its blueprint
    /// (a store of its own).
    fn of_messages<'m>(messages: impl IntoIterator<Item = &'m LogMsg>) -> Result<Self, ChunkError> {
        let mut summary = Self::default();
        for message in messages {
            if let LogMsg::BlueprintActivationCommand(command) = message {
                summary.blueprint_activated |= command.make_active;
            }
            if let LogMsg::ArrowMsg(store, arrow) = message {
                if store.is_blueprint() {
                    let chunk = Chunk::from_arrow_msg(arrow)?;
                    *summary.blueprint_entities.entry(chunk.entity_path().to_string()).or_default() += chunk.num_rows();
                    continue;
                }
                let chunk = Chunk::from_arrow_msg(arrow)?;
                let rows = summary.entities.entry(chunk.entity_path().to_string()).or_default();
                if chunk.is_static() {
                    rows.static_rows += chunk.num_rows();
                } else {
                    rows.temporal_rows += chunk.num_rows();
                }
            }
        }
        Ok(summary)
    }
}

/// A recording built in memory, ready to be saved.
#[derive(Debug)]
pub struct Recording {
    messages: Vec<LogMsg>,
}

/// The viewer layout of a recording: the map of `/world` on the left (all
/// paths, walls, start and goal, the agents on the time line), on the right
/// the speed plot above the reward plot, each with every path's series.
/// No views are added automatically, so no other panel appears.
pub fn blueprint(config: &RecordingConfig) -> Blueprint {
    // The map's space is the root, so that the transform of `/world` (the
    // y flip) applies.
    let map = Spatial2DView::new("map (x right, y up; metres)")
        .with_origin("/")
        .with_contents([format!("{}/**", entity::WORLD)]);
    let speed = TimeSeriesView::new("walking speed (m/s)").with_origin(entity::SPEEDS);
    let reward = TimeSeriesView::new("learned reward per step").with_origin(entity::REWARDS);
    let plots = Vertical::new([speed.into(), reward.into()]);
    Blueprint::new(Horizontal::new([map.into(), plots.into()]).with_column_shares([config.map_share, 1.0]))
        .with_auto_views(false)
        .with_auto_layout(false)
}

impl Recording {
    /// Logs the scenario and every path group.
    pub fn build(
        scenario: &Scenario,
        groups: &[PathGroup<'_>],
        config: &RecordingConfig,
        name: &str,
    ) -> Result<Self, RerunError> {
        let (rec, storage) = RecordingStreamBuilder::new(config.application_id)
            // Regardless of the RERUN environment variable: the user asked
            // for the file.
            .enabled(true)
            .recording_name(name)
            // Sent first, and activated when the viewer opens the file.
            .with_blueprint(blueprint(config))
            .memory()?;
        log_scenario(&rec, scenario, config)?;
        for group in groups {
            for trajectory in group.trajectories {
                log_path(&rec, scenario, group.walker, trajectory, config)?;
            }
        }
        rec.flush_blocking()?;
        let messages = storage.take();
        Ok(Self { messages })
    }

    /// What the recording holds.
    pub fn summary(&self) -> Result<RecordingSummary, RerunError> {
        Ok(RecordingSummary::of_messages(&self.messages)?)
    }

    /// The recording as `.rrd` bytes (rerun's encoder, with its footer).
    pub fn encode(&self) -> Result<Vec<u8>, RerunError> {
        Ok(Encoder::encode(self.messages.iter().map(Ok))?)
    }

    /// Writes the recording to `path` atomically; returns the bytes written.
    pub fn save(&self, path: &Path) -> Result<usize, RerunError> {
        let bytes = self.encode()?;
        write_bytes_atomically(path, &bytes)
            .map_err(|source| RerunError::Io { file: path.display().to_string(), source })?;
        Ok(bytes.len())
    }
}

/// Decodes the `.rrd` file at `path` with rerun's decoder and summarises it.
pub fn read_summary(path: &Path) -> Result<RecordingSummary, RerunError> {
    let file = File::open(path).map_err(|source| RerunError::Io { file: path.display().to_string(), source })?;
    let decode_error = |message: String| RerunError::Decode { file: path.display().to_string(), message };
    let mut decoder = DecoderApp::decode_eager(BufReader::new(file)).map_err(|e| decode_error(e.to_string()))?;
    let mut messages = Vec::new();
    for message in decoder.by_ref() {
        messages.push(message.map_err(|e| decode_error(e.to_string()))?);
    }
    // Every recording pedirl writes ends with a footer (its chunk
    // manifest); a stream that stops without one was cut short.
    let footers = decoder.rrd_manifests().map_err(|e| decode_error(e.to_string()))?;
    if footers.is_empty() {
        return Err(decode_error("no RRD footer: the file is truncated or was not finished".into()));
    }
    RecordingSummary::of_messages(&messages).map_err(|e| decode_error(e.to_string()))
}

fn colour(rgba: Rgba) -> Color {
    Color::from_unmultiplied_rgba(rgba[0], rgba[1], rgba[2], rgba[3])
}

fn point(p: [f64; 2]) -> [f32; 2] {
    // The viewer works in f32; metres in a room lose nothing visible.
    [p[0] as f32, p[1] as f32]
}

fn log_scenario(rec: &RecordingStream, scenario: &Scenario, config: &RecordingConfig) -> Result<(), RerunError> {
    // A half turn about x maps (x, y, 0) to (x, -y, 0): the 2-D view, which
    // draws y downwards, then shows the scenario y up. A rotation, not a
    // mirror, so nothing is drawn inside out.
    rec.log_static(
        entity::WORLD,
        &Transform3D::from_rotation(RotationAxisAngle::new([1.0, 0.0, 0.0], ::rerun::Angle::from_degrees(180.0))),
    )?;
    let walls = scenario.wall_segments();
    let strips: Vec<Vec<[f32; 2]>> = walls.iter().map(|w| vec![point(w.a), point(w.b)]).collect();
    let radii: Vec<f32> = walls.iter().map(|w| (w.thickness / 2.0) as f32).collect();
    rec.log_static(
        entity::WALLS,
        &LineStrips2D::new(strips).with_radii(radii).with_colors([colour(config.wall_colour)]),
    )?;
    let goal = scenario.goal;
    let r = goal.radius as f32;
    rec.log_static(
        entity::GOAL,
        &Ellipses2D::from_centers_and_half_sizes([point(goal.center)], [[r, r]])
            .with_colors([colour(config.goal_colour)])
            .with_line_radii([config.outline_radius])
            .with_labels(["goal"]),
    )?;
    let start_colour = colour(config.start_colour);
    match scenario.start.region {
        Region::Point { at } => rec.log_static(
            entity::START,
            &Points2D::new([point(at)])
                .with_radii([scenario.agent.radius as f32])
                .with_colors([start_colour])
                .with_labels(["start"]),
        )?,
        Region::Box { min, max } => rec.log_static(
            entity::START,
            &Boxes2D::from_mins_and_sizes([point(min)], [[(max[0] - min[0]) as f32, (max[1] - min[1]) as f32]])
                .with_colors([start_colour])
                .with_radii([config.outline_radius])
                .with_labels(["start"]),
        )?,
        Region::Disc { center, radius } => rec.log_static(
            entity::START,
            &Ellipses2D::from_centers_and_half_sizes([point(center)], [[radius as f32, radius as f32]])
                .with_colors([start_colour])
                .with_line_radii([config.outline_radius])
                .with_labels(["start"]),
        )?,
    }
    Ok(())
}

fn log_path(
    rec: &RecordingStream,
    scenario: &Scenario,
    walker: Walker,
    trajectory: &Trajectory,
    config: &RecordingConfig,
) -> Result<(), RerunError> {
    let id = trajectory.id;
    let c = colour(config.colour(walker));
    // The series' name in the plots' legends; the paths on the map carry no
    // label (dozens of them would pile up in the middle of the map).
    let label = format!("{} {id}", walker.name());
    let bad =
        |sample: usize, problem: &'static str| RerunError::BadSample { walker: walker.name(), id, sample, problem };
    let Some(first) = trajectory.samples.first() else {
        return Ok(());
    };
    // Checked before anything of the path is logged.
    for (k, sample) in trajectory.samples.iter().enumerate() {
        if !(sample.position[0].is_finite() && sample.position[1].is_finite()) {
            return Err(bad(k, "position is not finite"));
        }
        if !(sample.time - first.time).is_finite() {
            return Err(bad(k, "time is not finite"));
        }
    }
    let positions: Vec<[f32; 2]> = trajectory.samples.iter().map(|s| point(s.position)).collect();
    rec.log_static(
        entity::path(walker, id),
        &LineStrips2D::new([positions]).with_colors([c]).with_radii([config.path_radius]),
    )?;
    let style = SeriesLines::new().with_colors([c]).with_names([label.as_str()]);
    rec.log_static(entity::speed(walker, id), &style)?;
    rec.log_static(entity::reward(walker, id), &style)?;

    let agent = entity::agent(walker, id);
    let speed = entity::speed(walker, id);
    let reward = entity::reward(walker, id);
    let radius = scenario.agent.radius as f32;
    for sample in &trajectory.samples {
        rec.set_duration_secs(config.timeline, sample.time - first.time);
        rec.log(agent.as_str(), &Points2D::new([point(sample.position)]).with_radii([radius]).with_colors([c]))?;
        if let Some(v) = sample.velocity {
            rec.log(speed.as_str(), &Scalars::single(v[0].hypot(v[1])))?;
        }
        if let Some(r) = sample.reward {
            rec.log(reward.as_str(), &Scalars::single(r))?;
        }
    }
    rec.reset_time();
    Ok(())
}

/// What [`record_study`] wrote.
#[derive(Debug)]
pub struct RecordedStudy {
    /// The `.rrd` file.
    pub path: PathBuf,
    /// Its size.
    pub bytes: usize,
    /// Scenario name.
    pub scenario: String,
    /// Demonstrations drawn.
    pub demonstrations: usize,
    /// Baseline episodes drawn.
    pub baseline_episodes: usize,
    /// IRL episodes drawn.
    pub irl_episodes: usize,
    /// Rows per entity of the recording.
    pub summary: RecordingSummary,
}

/// Writes the rerun recording of the finished study `run` to `out`
/// (default `RUN_DIR/replay.rrd`): the demonstrations `demos` (replayed in
/// the run's scenario, see [`StudyRun::replayed_demonstrations`]), and `episodes` fresh
/// episodes each of the baseline (greedy) and of the best IRL iteration
/// (its learned soft policy), all with the learned reward `R_theta` along
/// the path; the episodes' start draws and choices come from `seed`.
pub fn record_study(
    run: &StudyRun,
    demos: &ReplayedDemonstrations,
    out: Option<&Path>,
    episodes: u64,
    seed: u64,
) -> Result<RecordedStudy, RerunError> {
    let scenario = &run.scenario;
    let learned = run.learned_policy()?;
    let baseline_q = run.baseline_q()?;
    let demonstrations = demos.demonstrations(scenario);
    let pace = learned.settings.pace.as_ref();
    let demo_paths = demonstration_paths(&demos.replay, &demonstrations, scenario, &run.reward, pace);
    // The episodes start as the study's comparison rollouts did.
    let rule = EpisodeWorld::new(scenario, EpisodeStart::Scenario, &demonstrations);
    let world = EpisodeWorld::new(scenario, run.summary.irl.config.episode_start, &demonstrations).with_pace(pace);
    let baseline_runner = RewardedEpisodes { world: &rule, reward: &run.reward, episodes, seed };
    let irl_runner = RewardedEpisodes { world: &world, ..baseline_runner };
    let baseline = baseline_runner.paths(&baseline_q, &Greedy, "baseline (greedy)");
    let irl = irl_runner.paths(&learned.q, &learned.policy(), "irl best (soft policy)");
    let groups = [
        PathGroup { walker: Walker::Demonstration, trajectories: &demo_paths },
        PathGroup { walker: Walker::Baseline, trajectories: &baseline },
        PathGroup { walker: Walker::Irl, trajectories: &irl },
    ];
    let dir = run.files.dir.path();
    let name = format!("pedirl view {}", dir.display());
    let recording = Recording::build(scenario, &groups, &RecordingConfig::default(), &name)?;
    let path = out.map_or_else(|| run.files.replay(), Path::to_path_buf);
    let bytes = recording.save(&path)?;
    Ok(RecordedStudy {
        path,
        bytes,
        scenario: scenario.name.clone(),
        demonstrations: demo_paths.len(),
        baseline_episodes: baseline.len(),
        irl_episodes: irl.len(),
        summary: recording.summary()?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{TrajectorySample, TrajectorySource};

    fn sample(time: f64, x: f64, velocity: Option<[f64; 2]>, reward: Option<f64>) -> TrajectorySample {
        TrajectorySample { velocity, reward, ..TrajectorySample::at(time, [x, 1.0]) }
    }

    fn path(id: u64, samples: Vec<TrajectorySample>) -> Trajectory {
        Trajectory { id, samples, source: TrajectorySource::default() }
    }

    /// An IRL episode with speed and reward on every step, and a bare
    /// demonstration with positions only.
    fn recording() -> Recording {
        let scenario = Scenario::default_maze().unwrap();
        let irl = [path(
            7,
            vec![
                sample(0.0, 1.0, Some([0.0, 0.0]), None),
                sample(0.5, 1.5, Some([1.0, 0.0]), Some(-0.5)),
                sample(1.0, 2.0, Some([0.6, 0.8]), Some(0.25)),
            ],
        )];
        let demos = [path(2, (0..4).map(|k| sample(10.0 + f64::from(k), 1.0, None, None)).collect())];
        let groups = [
            PathGroup { walker: Walker::Demonstration, trajectories: &demos },
            PathGroup { walker: Walker::Irl, trajectories: &irl },
        ];
        Recording::build(&scenario, &groups, &RecordingConfig::default(), "test").unwrap()
    }

    fn rows(static_rows: usize, temporal_rows: usize) -> EntityRows {
        EntityRows { static_rows, temporal_rows }
    }

    #[test]
    fn logs_the_scenario_once_and_every_sample_of_every_path() {
        let summary = recording().summary().unwrap();
        for scene in [entity::WALLS, entity::GOAL, entity::START] {
            assert_eq!(summary.rows(scene), rows(1, 0), "{scene}");
        }
        let irl = Walker::Irl;
        assert_eq!(summary.rows(&entity::path(irl, 7)), rows(1, 0));
        assert_eq!(summary.rows(&entity::agent(irl, 7)), rows(0, 3));
        assert_eq!(summary.rows(&entity::speed(irl, 7)), rows(1, 3));
        assert_eq!(summary.rows(&entity::reward(irl, 7)), rows(1, 2));
        let demo = Walker::Demonstration;
        assert_eq!(summary.rows(&entity::agent(demo, 2)), rows(0, 4));
        // No velocity or reward: only the series style, no values.
        assert_eq!(summary.rows(&entity::speed(demo, 2)), rows(1, 0));
        assert_eq!(summary.rows(&entity::reward(demo, 2)), rows(1, 0));
        let drawn: Vec<&String> =
            summary.entities.keys().filter(|e| e.starts_with("/world") || e.starts_with("/plots")).collect();
        // The world's transform, the scene, and 4 entities per path.
        assert_eq!(summary.rows(entity::WORLD), rows(1, 0));
        assert_eq!(drawn.len(), 1 + 3 + 2 * 4, "{drawn:?}");
        assert!(summary.rows(&entity::agent(Walker::Baseline, 7)) == EntityRows::default());
    }

    #[test]
    fn carries_an_active_layout_of_one_map_and_two_plots() {
        let summary = recording().summary().unwrap();
        assert!(summary.blueprint_activated);
        let layout = &summary.blueprint_entities;
        assert!(layout.contains_key("/viewport"), "{layout:?}");
        let under =
            |prefix: &str| layout.keys().filter(|e| e.strip_prefix(prefix).is_some_and(|id| !id.contains('/'))).count();
        assert_eq!(under("/view/"), 3, "map, speed and reward views: {layout:?}");
        assert_eq!(under("/container/"), 2, "the map beside a column of the two plots: {layout:?}");
        // None of the layout is counted as the recording's data.
        assert!(summary.entities.keys().all(|e| !layout.contains_key(e)), "{:?}", summary.entities.keys());
    }

    #[test]
    fn the_saved_file_decodes_to_what_was_logged() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("run.rrd");
        let recording = recording();
        let bytes = recording.save(&file).unwrap();
        assert_eq!(std::fs::metadata(&file).unwrap().len() as usize, bytes);
        assert_eq!(read_summary(&file).unwrap(), recording.summary().unwrap());
        // Only the file itself: the temporary file was renamed.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_truncated_or_foreign_file_is_refused_with_its_name() {
        let dir = tempfile::tempdir().unwrap();
        let bytes = recording().encode().unwrap();
        let cut = dir.path().join("cut.rrd");
        std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
        let foreign = dir.path().join("notes.rrd");
        std::fs::write(&foreign, b"not a recording at all").unwrap();
        for file in [cut, foreign] {
            let err = read_summary(&file).unwrap_err();
            assert!(matches!(err, RerunError::Decode { .. }), "{err:?}");
            assert!(err.to_string().contains(&file.display().to_string()), "{err}");
        }
    }

    #[test]
    fn a_failed_save_leaves_nothing_behind() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("no-such-dir").join("run.rrd");
        let err = recording().save(&missing).unwrap_err();
        assert!(matches!(err, RerunError::Io { .. }), "{err:?}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn a_non_finite_position_names_the_path_and_sample() {
        let scenario = Scenario::default_maze().unwrap();
        let bad = [path(3, vec![sample(0.0, 1.0, None, None), sample(0.5, f64::NAN, None, None)])];
        let groups = [PathGroup { walker: Walker::Baseline, trajectories: &bad }];
        let err = Recording::build(&scenario, &groups, &RecordingConfig::default(), "bad").unwrap_err();
        assert_eq!(err.to_string(), "baseline path 3, sample 1: position is not finite");
    }
}
